"""libgphoto2's own virtual camera (the ``vusb`` port driver shipped in the gphoto2 wheel).

After ``import gphoto2``, ``VCAMERADIR`` names a folder of JPEGs and ``IOLIBS`` points to the
``vusb`` driver folder instead of ``iolibs``; ``gp.Camera().init()`` then finds a virtual
"Nikon DSC D750" (f-number, shutterspeed, capturetarget; no iso). Every capture copies the first
JPEG of the folder (../shared/protocols.md).
"""

import contextlib
import os
from pathlib import Path


def make_jpegs(folder, count=1, exposure=(1, 250), f_number=8.0, iso=200, size=(64, 48)):
    """Write ``count`` small JPEGs with EXIF (ExposureTime, FNumber, ISO) into ``folder``."""
    from PIL import Image
    from PIL.TiffImagePlugin import IFDRational

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(count):
        image = Image.new("RGB", size, (40 + 50 * i, 120, 200))
        exif = Image.Exif()
        exif[0x010F], exif[0x0110] = "Nikon", "DSC D750"
        sub = exif.get_ifd(0x8769)
        sub[33434] = IFDRational(*exposure)
        sub[33437] = IFDRational(f_number)
        sub[34855] = iso
        path = folder / f"DSC_{i:04d}.jpg"
        image.save(path, exif=exif, quality=90)
        paths.append(path)
    return paths


@contextlib.contextmanager
def virtual_camera(folder):
    """Switch libgphoto2 to the virtual camera serving ``folder``; yields the gphoto2 module."""
    import gphoto2

    saved = {key: os.environ.get(key) for key in ("VCAMERADIR", "IOLIBS")}
    os.environ["VCAMERADIR"] = str(folder)
    iolibs = os.environ.get("IOLIBS", "")
    os.environ["IOLIBS"] = os.path.join(os.path.dirname(iolibs.rstrip("/")), "vusb")
    try:
        yield gphoto2
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def environment(folder):
    """Environment variables that make a fresh process use the virtual camera (gphoto2 reads
    VCAMERADIR at import and picks ``vusb`` itself)."""
    env = dict(os.environ, VCAMERADIR=str(folder))
    env.pop("IOLIBS", None)
    return env
