"""Hostile pictures and options, run as the CLI runs (``skylight_addon.cli.main`` in-process,
a subprocess where a crash would take the test process with it): each is refused with exit
status 2 and one line on stderr, nothing is written and the inputs are untouched byte for byte.

What each test compares to: the limits and messages against the manual's "Reliability" table
(the documented limit must be the one the message names and the one the code applies);
Cycles' own limits against bpy's properties; sizes declared by crafted files against what the
files hold; the OpenImageIO crash against a subprocess's exit status."""

import hashlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import reliability_images_corpus as corpus
from skylight_addon.cli import main
from skylight_addon.core import image_limits

ROOT = Path(__file__).resolve().parent.parent
RELIABILITY_PAGE = ROOT / "docs" / "reliability.md"


def readme_limit(name):
    """The value the manual's Reliability table (docs/reliability.md) gives for the limit ``name``."""
    section = RELIABILITY_PAGE.read_text(encoding="utf-8")
    match = re.search(rf"`{name}`\s*\|\s*([^|]+?)\s*\|", section)
    assert match, f"{name} is not in the manual's Reliability table"
    value = match.group(1).replace(" ", "").replace("`", "")  # "2^28", "16384", "1e15"
    if "^" in value:
        base, power = value.split("^")
        return int(base) ** int(power)
    return int(value) if value.isdigit() else float(value)


def digest(paths):
    return {str(p): hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths}


def refused(capsys, argv, inputs=(), outputs=()):
    """Run ``argv``; assert exit 2, one error line (after any progress lines), no output
    written, inputs unchanged; return the error line."""
    before = digest(inputs)
    status = main([str(a) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    lines = [line for line in err if not re.match(r"\[\s*\d+%\]", line)]
    assert status == 2, err
    assert len(lines) == 1 and lines[0].startswith(f"skylight {argv[0]}: error: "), err
    assert "Traceback" not in "\n".join(err)
    for out in outputs:
        assert not Path(out).exists(), f"{out} was written"
    assert digest(inputs) == before
    return lines[0]


@pytest.fixture(scope="module")
def sky_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sky")
    return {suffix: corpus.fisheye_sky(folder, suffix) for suffix in corpus.FISHEYE_SUFFIXES}


def test_readme_states_the_limits_the_code_applies():
    """Each limit of core.image_limits is the manual's table value, and Cycles' own maxima
    (samples, seed) are bpy's property limits."""
    for name in ("MAX_IMAGE_SIDE_PX", "MAX_IMAGE_PIXELS", "MAX_TEXTURE_WIDTH_PX",
                 "MAX_RENDER_SIDE_PX", "MAX_SAMPLES", "MAX_SEED", "MAX_PIXEL_RADIANCE",
                 "MAX_ILLUMINANCE_LUX", "MAX_LUMINANCE_CD_M2", "MAX_CALIBRATION_FACTOR"):
        assert readme_limit(name) == getattr(image_limits, name), name
    bpy = pytest.importorskip("bpy")
    cycles = bpy.context.scene.cycles.bl_rna.properties
    assert cycles["samples"].hard_max == image_limits.MAX_SAMPLES
    assert cycles["seed"].hard_max == image_limits.MAX_SEED


LENS = ["--projection", "equidistant", "--fov", "180", "--centre", "24,16", "--radius", "15"]


def runs_without_crash(argv):
    """Run the CLI in a subprocess (a crash is then an exit status): exit 0, or 2 with one
    error line; never a traceback. Returns the run."""
    run = subprocess.run([sys.executable, str(ROOT / "scripts" / "skylight.py"),
                          *map(str, argv)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert run.returncode in (0, 2), (argv[0], run.returncode, run.stderr[-400:])
    assert "Traceback" not in run.stderr
    if run.returncode == 2:
        errors = [line for line in run.stderr.strip().splitlines()
                  if not re.match(r"\[\s*\d+%\]", line)]
        assert len(errors) == 1, run.stderr
    return run


@pytest.mark.parametrize("crafted", ["icc_float_tiff", "icc_jpeg_as_exr"])
def test_icc_profile_pictures_do_not_crash(tmp_path, crafted):
    """A float TIFF carrying an ICC profile of an unknown platform (oiiotool's -d float of such
    a JPEG), and that JPEG named .exr: reading ``ICCProfile:platform_signature``'s value
    crashes OpenImageIO 3.0 (exit 139); skylight reads neither and exits 0 or 2 with one line
    under glare and import-hdr; the JPEG named .exr is refused for what it is."""
    if crafted == "icc_float_tiff":
        picture = corpus.icc_float_tiff(tmp_path)
    else:
        picture = tmp_path / "icc.exr"
        picture.write_bytes(corpus.icc_jpeg())
    before = digest([picture])
    runs_without_crash(["glare", picture, *LENS])
    run = runs_without_crash(["import-hdr", picture, "--width", "64", *LENS, "--out",
                              tmp_path / "imported"])
    if crafted == "icc_jpeg_as_exr":
        assert run.returncode == 2 and "is a jpeg file, not openexr" in run.stderr
    assert digest([picture]) == before


@pytest.mark.slow
@pytest.mark.blender
def test_render_with_an_icc_profile_sky_does_not_crash(tmp_path):
    """``render --sky hdr:x.tif`` of that float TIFF (exit 139 before): a 16 x 16 render that
    exits 0 or 2 with one line."""
    pytest.importorskip("bpy")
    picture = corpus.icc_float_tiff(tmp_path)
    keys = "projection=equidistant,fov=180,centre=24:16,radius=15"
    runs_without_crash(["render", "--blend", ROOT / "sample_blends" / "office.blend", "--sky",
                        f"hdr:{picture},{keys}", "--width", "64", "--resolution", "16x16",
                        "--samples", "1", "--sensor-samples", "16", "--out", tmp_path / "out"])


def test_jpegs_declaring_40000_px_are_refused_before_reading(capsys, tmp_path):
    """Two 630-byte JPEGs whose headers declare 40000 x 40000 px (17.9 GiB to merge): merge
    refuses them naming the manual's limit of a side."""
    frames = []
    for name in ("a.jpg", "b.jpg"):
        frames.append(tmp_path / name)
        frames[-1].write_bytes(corpus.jpeg_declaring(40000, 40000))
    (tmp_path / "t.txt").write_text("a.jpg 0.01\nb.jpg 0.04\n")
    out = tmp_path / "out" / "m.hdr"
    line = refused(capsys, ["merge", *frames, "--exposures", tmp_path / "t.txt", "--recover",
                            "--out", out], frames, [out, out.parent])
    assert f"limit of {readme_limit('MAX_IMAGE_SIDE_PX')} px a side" in line


@pytest.mark.parametrize("command", ["import-hdr", "glare", "illuminance"])
def test_rgbe_declaring_more_than_it_holds(capsys, tmp_path, command):
    """A 380 KB Radiance picture declaring 32000 x 32000 px (over the manual's pixel limit) and
    one declaring 16000 x 16000 px (under it, but more than 380 KB of run-length scanlines can
    hold: at least 4 + 8 ceil(16000 / 127) bytes a scanline)."""
    big = tmp_path / "big.hdr"
    big.write_bytes(corpus.rgbe_declaring(32000, 32000))
    extra = ["--out", tmp_path / "out"] if command == "import-hdr" else []
    line = refused(capsys, [command, big, *extra], [big], [tmp_path / "out"])
    assert f"limit of {readme_limit('MAX_IMAGE_PIXELS')} pixels" in line
    short = tmp_path / "short.hdr"
    short.write_bytes(corpus.rgbe_declaring(16000, 16000))
    line = refused(capsys, [command, short, *extra], [short], [tmp_path / "out"])
    least = len(short.read_bytes().split(b"+X 16000\n")[0]) + len("+X 16000\n") \
        + 16000 * (4 + 8 * -(-16000 // 127))
    assert f"at least {least} bytes" in line


@pytest.mark.parametrize("primaries, reason", [
    ("0 0 0 0 0 0 0 0", "chromaticity y of zero"),
    ("0.1 0.1 0.2 0.2 0.3 0.3 0.33 0.33", "on one line"),
    ("nan 0.33 0.3 0.6 0.15 0.06 0.3127 0.329", "finite"),
    ("0.64 0.33 0.30 0.60 0.15 0.06 0.9 0.05", "white outside")])
def test_primaries_that_define_no_colour_space(capsys, tmp_path, sky_files, primaries, reason):
    """PRIMARIES= all zero (ZeroDivisionError before), collinear (LinAlgError), NaN, or with
    the white outside the triangle: refused naming why. ACES AP0 (a primary of negative y,
    SMPTE ST 2065-1) is still read."""
    picture = tmp_path / "p.hdr"
    picture.write_bytes(corpus.with_header_line(sky_files[".hdr"].read_bytes(),
                                                f"PRIMARIES={primaries}"))
    assert reason in refused(capsys, ["glare", picture], [picture])
    aces = tmp_path / "aces.hdr"
    aces.write_bytes(corpus.with_header_line(
        sky_files[".hdr"].read_bytes(), "PRIMARIES=0.7347 0.2653 0 1 0.0001 -0.077 0.32168 0.33767"))
    assert main(["illuminance", str(aces)]) == 0


def test_pixels_of_3e38_are_refused(capsys, tmp_path, sky_files):
    """An EXR of 3e38 W/(sr m2) pixels (finite in float32, infinite once multiplied by K): glare
    and import-hdr refuse it naming the manual's pixel limit, instead of Inf texels."""
    picture = corpus.exr_of_value(tmp_path / "huge.exr", 3e38, sky_files[".exr"])
    limit = f"{readme_limit('MAX_PIXEL_RADIANCE'):.0e}"
    for argv in (["glare", picture], ["import-hdr", picture, "--out", tmp_path / "out"]):
        assert limit in refused(capsys, argv, [picture], [tmp_path / "out"])


@pytest.mark.parametrize("argv, expected", [
    (["import-hdr", "SKY", "--width", "65536"], "8 to 16,384 px"),
    (["import-hdr", "SKY", "--calibrate-lux", "inf"], "meter reading (in lx) inf: give a positive"),
    (["import-hdr", "SKY", "--calibrate-lux", "1e300"], "over 1e+06 lx"),
    (["import-hdr", "SKY", "--north", "nan"], "give a finite number"),
    (["import-hdr", "SKY", "--centre", "nan,3"], "give a finite number"),
    (["sky", "--sky", "cie:overcast", "--dv", "10000", "--width", "1000000"], "8 to 16,384 px"),
    (["sky", "--sky", "cie:overcast", "--dv", "10000", "--north", "nan"], "finite"),
    (["sky", "--sky", "cie:overcast", "--dv", "10000", "--format", "fisheye", "--width", "64",
      "--north", "nan"], "give a finite number"),
    (["render", "--sky", "cie:overcast", "--dv", "10000", "--width", "1000000"], "8 to 16,384"),
    (["render", "--sky", "cie:overcast", "--resolution", "1000000x1000000"], "1 to 16,384 px"),
    (["render", "--sky", "cie:overcast", "--seed", "99999999999999"], "0 to 2,147,483,647"),
    (["render", "--sky", "cie:overcast", "--samples", "99999999999"], "1 to 16,777,216"),
    (["render", "--sky", "cie:overcast", "--sensor-samples", "99999999999"], "1 to 16,777,216"),
    (["render", "--sky", "cie:overcast", "--north", "nan"], "give a finite number"),
])
def test_options_out_of_range(capsys, tmp_path, sky_files, argv, expected):
    """Sizes, counts and angles given as options: refused before anything is allocated (the
    texture of --width 65536 alone would be 48 GiB), naming the manual's limit."""
    argv = [str(sky_files[".hdr"]) if a == "SKY" else a for a in argv]
    out = tmp_path / ("out.exr" if argv[0] == "sky" else "out")
    if argv[0] == "sky" and "fisheye" in argv:
        out = tmp_path / "out.hdr"
    line = refused(capsys, [*argv, "--out", out], [sky_files[".hdr"]], [out])
    assert expected in line


def test_sky_from_a_fisheye_picture_works(tmp_path, sky_files):
    """``sky --sky hdr:fish.hdr`` (a KeyError 'sun_zenith_deg' before) writes its texture, whose
    record has no sun: the picture's sky has none."""
    out = tmp_path / "s.exr"
    assert main(["sky", "--sky", f"hdr:{sky_files['.hdr']}", "--width", "64", "--out",
                 str(out)]) == 0
    assert out.is_file()


def test_merge_inputs_that_are_not_what_they_claim(capsys, tmp_path, shared_data):
    """A PNG given as the camera profile (UnicodeDecodeError before), a JSON profile nested
    100,000 deep (RecursionError), and a reading time that is not ISO 8601 (recorded as given
    before): refused before anything is merged."""
    frames = sorted((shared_data / "brackets" / "frobisher_001").glob("IMG_*.jpg"))
    profile = tmp_path / "x.png"
    profile.write_bytes(b"x\x89PNG\r\n\x1a\n\xff\xfe")
    out = tmp_path / "m.hdr"
    assert "not a JSON camera profile" in refused(
        capsys, ["merge", *frames, "--profile", profile, "--out", out], [*frames, profile], [out])
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    assert "not a JSON camera profile" in refused(
        capsys, ["merge", *frames, "--profile", deep, "--out", out], [*frames, deep], [out])
    assert "reading time 'garbage' is not an ISO 8601 time" in refused(
        capsys, ["merge", *frames, "--recover", "--scale", "2", "--reading-time", "garbage",
                 "--out", out], frames, [out])


@pytest.mark.parametrize("suffix", [".exr", ".tif"])
def test_mislabelled_pictures(capsys, tmp_path, sky_files, suffix):
    """A Radiance picture named .exr or .tif: refused naming the format found (OpenImageIO reads
    the Radiance file, which would have lost its exposure and primaries)."""
    picture = tmp_path / f"sky{suffix}"
    picture.write_bytes(sky_files[".hdr"].read_bytes())
    line = refused(capsys, ["glare", picture], [picture])
    assert "is a hdr file" in line


#: The address space the refusals below run in [bytes]: far less than the 11.4 GiB, 17.9 GiB
#: the hostile files asked for before their sizes were checked.
ADDRESS_SPACE = 1 << 30

_MEASURED = """
import resource, subprocess, sys
limit = int(sys.argv[1])
def cap():
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
run = subprocess.run(sys.argv[2:], capture_output=True, text=True, preexec_fn=cap)
sys.stderr.write(run.stderr)
print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
sys.exit(run.returncode)
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS and ru_maxrss in KiB")
def test_hostile_sizes_refused_within_a_small_address_space(tmp_path):
    """The 32000 x 32000 RGBE and the 40000 x 40000 JPEGs, run in a process capped at 1 GiB of
    address space (the operating system's limit, RLIMIT_AS): refused in one line, with a peak
    resident size (the kernel's ru_maxrss) under 300 MB."""
    big = tmp_path / "big.hdr"
    big.write_bytes(corpus.rgbe_declaring(32000, 32000))
    frames = [tmp_path / "a.jpg", tmp_path / "b.jpg"]
    for frame in frames:
        frame.write_bytes(corpus.jpeg_declaring(40000, 40000))
    (tmp_path / "t.txt").write_text("a.jpg 0.01\nb.jpg 0.04\n")
    script = str(ROOT / "scripts" / "skylight.py")
    for argv in (["import-hdr", big, "--out", tmp_path / "out"],
                 ["merge", *frames, "--exposures", tmp_path / "t.txt", "--recover", "--out",
                  tmp_path / "m.hdr"]):
        run = subprocess.run([sys.executable, "-c", _MEASURED, str(ADDRESS_SPACE),
                              sys.executable, script, *map(str, argv)],
                             capture_output=True, text=True, cwd=ROOT, timeout=120)
        assert run.returncode == 2, run.stderr
        lines = run.stderr.strip().splitlines()
        assert len(lines) == 1 and "over skylight's limit" in lines[0], lines
        assert int(run.stdout) < 300_000, f"peak resident size {run.stdout} KiB"
