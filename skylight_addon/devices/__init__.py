"""Devices: the tethered camera (python-gphoto2), light meters (pyserial), bracket plans and
capture sessions. Pure Python; never imports bpy (the Blender panels call into this package)."""
