"""Device simulators for tests and for trying the tools by hand.

- ``pty_device``: a serial device on a pseudo-terminal pair (POSIX), the base of the meters.
- ``t10``: Konica Minolta T-10A illuminance meter (``python -m tests.simulators.t10``).
- ``ls100``: Konica Minolta LS-100 luminance meter (``python -m tests.simulators.ls100``).
- ``canon``: a Canon EOS widget tree behind the python-gphoto2 interface the camera driver uses.
- ``vcamera``: switching libgphoto2 to its own virtual camera (vusb) with a folder of JPEGs.
"""
