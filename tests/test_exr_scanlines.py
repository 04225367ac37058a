"""The uncompressed scanline EXR reader (``core.imageio.exr_scanlines``) against OpenImageIO,
which writes the files (one part and several, half and float channels) and reads them back as
the reference; damaged and compressed files are refused with a SkylightError."""

import numpy as np
import pytest

oiio = pytest.importorskip("OpenImageIO")

from skylight_addon.core.errors import SkylightError
from skylight_addon.core.imageio.exr import read_exr
from skylight_addon.core.imageio.exr_scanlines import read_scanline_exr


def _spec(width, height, names, kind, compression="none", part=None):
    spec = oiio.ImageSpec(width, height, len(names), kind)
    spec.channelnames = tuple(names)
    spec.attribute("compression", compression)
    if part is not None:
        spec.attribute("name", part)
    return spec


def _write(path, parts):
    """Write ``parts``: a list of (spec, pixels (H, W, C)) as one file of as many parts."""
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), [spec for spec, _ in parts]), oiio.geterror()
    for index, (spec, pixels) in enumerate(parts):
        if index:
            assert out.open(str(path), spec, "AppendSubimage"), out.geterror()
        assert out.write_image(pixels), out.geterror()
    out.close()


@pytest.mark.parametrize("kind", ["float", "half"])
def test_one_part_as_openimageio_reads_it(tmp_path, kind):
    """Every channel of a 7 x 5 picture of 300 channels equal to OpenImageIO's reading."""
    rng = np.random.default_rng(1)
    names = [f"group{i:03d}.{c}" for i in range(100) for c in "RGB"]
    pixels = rng.random((5, 7, len(names))).astype(np.float32)
    path = tmp_path / "one.exr"
    _write(path, [(_spec(7, 5, names, kind), pixels)])
    ours, (theirs, _) = read_scanline_exr(path), read_exr(path)
    assert set(ours) == set(theirs)
    for name in ours:
        assert ours[name].shape == (5, 7)
        np.testing.assert_array_equal(ours[name], theirs[name])


def test_several_parts_as_openimageio_reads_them(tmp_path):
    """Two parts of different channels: keys ``PART.CHANNEL`` and values as OpenImageIO's."""
    rng = np.random.default_rng(2)
    first, second = rng.random((4, 6, 3)).astype(np.float32), rng.random((4, 6, 6))
    path = tmp_path / "parts.exr"
    _write(path, [(_spec(6, 4, list("RGB"), "float", part="ViewLayer.Combined"), first),
                  (_spec(6, 4, [f"s{i}.{c}" for i in range(2) for c in "RGB"], "float",
                         part="ViewLayer.Groups"), second.astype(np.float32))])
    ours, (theirs, _) = read_scanline_exr(path), read_exr(path)
    assert set(ours) == set(theirs) and len(ours) == 9
    for name in ours:
        np.testing.assert_array_equal(ours[name], theirs[name])


def test_compressed_and_damaged_files_are_refused(tmp_path):
    """A ZIP-compressed file and a truncated one each raise a SkylightError naming the file."""
    pixels = np.ones((4, 4, 3), np.float32)
    zipped = tmp_path / "zip.exr"
    _write(zipped, [(_spec(4, 4, list("RGB"), "float", compression="zip"), pixels)])
    with pytest.raises(SkylightError, match="compressed"):
        read_scanline_exr(zipped)
    whole = tmp_path / "whole.exr"
    _write(whole, [(_spec(4, 4, list("RGB"), "float"), pixels)])
    cut = tmp_path / "cut.exr"
    cut.write_bytes(whole.read_bytes()[:-20])
    with pytest.raises(SkylightError, match="cut.exr"):
        read_scanline_exr(cut)
