"""The seed paper's empirical evaluation (section 3.2, Table 1, Figs. 14 and 15) made without a
camera: Radiance is the camera.

    python scripts/validate_compare.py [--out out/validate_compare] [--size 320] [--samples 256]
        [--sky semi2] [--lux 50000] [--ab 6] [--ad 1024] [--overwrite]

The "captured" interior is the sample office (``core.office_model``, the polygons and
materials of ``scripts/validate_office.py``) rendered by Radiance's rpict through a 180-degree
angular fisheye at the office's eye point, looking at the window, under a real sky photograph
from ../shared/data/brackets/rpi_fisheye_sky:

1. the bracket merged by ``skylight merge --recover`` (the camera response recovered from the
   bracket) and calibrated through its lens calibration (OpenCV's Kannala-Brandt model,
   ``KB_opencv_180.txt``) to ``--lux`` of horizontal illuminance at the lens: the brackets come
   without a meter reading, and 50 klx is what a partly cloudy sky with the sun 65 degrees high
   gives; the picture carries its lens as a ``FISHEYE=`` line;
2. Radiance lights the room with the photograph as a light probe, as its users do: a ``glow``
   over the upper hemisphere patterned by ``colorpict`` with a function file that maps each
   direction through the same Kannala-Brandt calibration onto the photograph (written here from
   the calibration's K and D, independently of skylight's lens model), and the ground below the
   horizon a uniform glow of reflectance 0.2 lit by the photograph's horizontal illuminance (the
   ground skylight's importer fills a sky dome with);
3. rpict renders it (``-vta``, every pixel traced, an ambient cache filled by a quarter-size
   overture first), its picture's ``VIEW=`` recording where it was taken. The photograph's
   pixels are Rec.709 numbers and the room is grey, so rpict's pixels are Rec.709 numbers too:
   its picture's ``PRIMARIES=`` line (Radiance's own primaries, which rpict writes whatever
   its input) is replaced by Rec.709's.

skylight then renders the same room (``sample_blends/office.blend``) through a camera matched
to that picture (``render --match``) twice: under the same photograph imported as an image-based
sky (``hdr:SKY``: the world texture and the sources extracted as sun lamps), and under the CIE
clear sky (type 12) of that hour, its sun where the photograph's brightest source is and its
level gensky's for that sun (what a user gets from a CIE sky of the photograph's hour, Fig.
15). ``skylight compare`` puts the three side by side, with the desk, the window (the glazing)
and the walls as regions from the scene's objects.

Writes into ``--out``: the merged and calibrated sky (``sky.hdr``), the Radiance scene and its
picture (``radiance/interior.hdr``), the renders (``ibl/``, ``cie/``), the comparison
(``compare/``: Table 1 as CSV, JSON and PNG, the figures) and ``validate_compare.json``. The goal:
the IBL render's mean luminance within 5 % of Radiance's over the image circle; the CIE sky's
further off.
"""

import argparse
import json
import math
import shlex
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from scripts.validation.office import BLEND, RADIANCE_K, SPEC, scene_text  # noqa: E402
from scripts.validation.radiance import oconv, radiance_env, radiance_tool  # noqa: E402
from skylight_addon.core.atomic import write_json  # noqa: E402
from skylight_addon.core.calibration import calibrate_to_illuminance  # noqa: E402
from skylight_addon.core.equirect import angles_from_direction  # noqa: E402
from skylight_addon.core.fisheye import fisheye_header_line, oriented, read_kannala_brandt  # noqa: E402
from skylight_addon.core.ibl.importer import ImportOptions, import_fisheye  # noqa: E402
from skylight_addon.core.imageio import REC709_PRIMARIES  # noqa: E402
from skylight_addon.core.imageio import read_image, write_hdr  # noqa: E402
from skylight_addon.core.office_model import load_spec  # noqa: E402
from skylight_addon.core.provenance import Provenance  # noqa: E402
DATA = ROOT.parent / "shared" / "data" / "brackets" / "rpi_fisheye_sky"
LENS = DATA / "lens_calibration" / "KB_opencv_180.txt"
GROUND_REFLECTANCE = 0.2
GOAL_MEAN = 0.05
#: rpict's ambient cache: accuracy (-aa) and resolution (-ar, the room ~5 m across).
AMBIENT_ACCURACY = 0.1
AMBIENT_RESOLUTION = 128
REGIONS = ("desk", "window=glazing", "walls=west_wall+other_walls")


def _skylight(*args, log=print):
    """Run ``scripts/skylight.py`` as a user does; its last JSON line."""
    command = [sys.executable, str(ROOT / "scripts" / "skylight.py"), *map(str, args)]
    log("$ " + " ".join(shlex.quote(a) for a in command[1:]), flush=True)
    run = subprocess.run(command, capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"{' '.join(command[1:3])} failed: {run.stderr.strip()}")
    return json.loads(run.stdout.strip().splitlines()[-1])


def calibrated_sky(out, sky, lux, overwrite, log=print):
    """Merge the bracket and calibrate it through the lens calibration to ``lux`` horizontal;
    write ``sky.hdr`` with its FISHEYE= line. Returns (path, model, factor, merge summary)."""
    bracket = DATA / sky
    merged = Path(out) / f"{sky}_merged.hdr"
    merge = _skylight("merge", bracket, "--exposures", bracket / "image_list.txt", "--recover",
                      "--out", merged, *(["--overwrite"] if overwrite else []), log=log)
    picture = read_image(merged)
    model = oriented(read_kannala_brandt(LENS), "up")
    calibration = calibrate_to_illuminance(model, picture.rgb, lux, (0.0, 0.0, 1.0))

    path = Path(out) / "sky.hdr"
    record = Provenance.of("scripts/validate_compare.py", inputs=[merged, LENS], settings={
        "calibration": {"factor": calibration.factor, "horizontal_lux": lux,
                        "lens_calibration": LENS.name}})
    write_hdr(path, picture.rgb * calibration.factor, [fisheye_header_line(model)],
              overwrite=overwrite, provenance=record)
    return path, model, calibration.factor, merge


def kannala_brandt_cal(lens_file, width, height):
    """A Radiance function file mapping a direction (Dx, Dy, Dz: +X east, +Y north, +Z up) onto
    the picture coordinates (u, v) of an upward photograph with north at the top (east on the
    left) through an OpenCV fisheye calibration: theta_d = theta (1 + k1 theta^2 + k2 theta^4 +
    k3 theta^6 + k4 theta^8), pixel = f theta_d (cos psi, -sin psi) + c in OpenCV's pixels
    (centres at integers, rows down). Radiance puts a picture's pixel centres from 0 to its
    aspect ratio across and from 0 to 1 up (the shorter side 1)."""
    tokens = Path(lens_file).read_text().replace(":", " : ").split()
    k = [float(v) for v in tokens[tokens.index("K") + 2:tokens.index("K") + 11]]
    d = [float(v) for v in tokens[tokens.index("D") + 2:tokens.index("D") + 6]]
    short = min(width, height)
    return "\n".join([
        "{ the photograph's pixel of direction (Dx, Dy, Dz), Kannala-Brandt lens }",
        "th = acos(Dz);",
        f"thd = th*(1 + th*th*({d[0]:.9g} + th*th*({d[1]:.9g} + th*th*({d[2]:.9g} + "
        f"th*th*{d[3]:.9g}))));",
        "hyp = sqrt(Dx*Dx + Dy*Dy);",
        "ca = if(hyp - 1e-9, -Dx/hyp, 1);",
        "sa = if(hyp - 1e-9, Dy/hyp, 0);",
        f"px = {k[2]:.9g} + {k[0]:.9g}*thd*ca;",
        f"py = {k[5]:.9g} - {k[4]:.9g}*thd*sa;",
        f"u = px/({width} - 1)*{width / short:.9g};",
        f"v = ({height} - 1 - py)/({height} - 1)*{height / short:.9g};", ""])


def radiance_interior(out, sky_path, size, ab, ad, horizontal_lux, log=print):
    """The office under the photograph by rpict through the 180-degree angular fisheye at the
    eye point; returns the picture's path and rpict's seconds."""
    folder = Path(out) / "radiance"
    folder.mkdir(parents=True, exist_ok=True)
    spec = load_spec(SPEC)
    (folder / "room.rad").write_text(scene_text(spec))
    picture = read_image(sky_path)
    height, width = picture.rgb.shape[:2]
    (folder / "kb.cal").write_text(kannala_brandt_cal(LENS, width, height))
    ground = GROUND_REFLECTANCE * horizontal_lux / math.pi / RADIANCE_K
    (folder / "sky.rad").write_text(
        f"void colorpict skyphoto\n7 red green blue {Path(sky_path).resolve()} kb.cal u v\n0\n0\n\n"
        "skyphoto glow sky_glow\n0\n0\n4 1 1 1 0\n\nsky_glow source sky\n0\n0\n4 0 0 1 180\n\n"
        f"void glow ground_glow\n0\n0\n4 {ground:.6g} {ground:.6g} {ground:.6g} 0\n\n"
        "ground_glow source ground\n0\n0\n4 0 0 -1 180\n")
    octree = oconv([folder / "sky.rad", folder / "room.rad"], folder / "office.oct")
    camera = spec["camera"]
    position = " ".join(f"{v:g}" for v in camera["location"])
    direction = " ".join(f"{b - a:g}" for a, b in zip(camera["location"], camera["look_at"]))
    view = ["-vta", "-vp", *position.split(), "-vd", *direction.split(), "-vu", "0", "0", "1",
            "-vh", "180", "-vv", "180"]
    ambient = ["-ab", str(ab), "-ad", str(ad), "-as", str(ad // 2), "-aa", str(AMBIENT_ACCURACY),
               "-ar", str(AMBIENT_RESOLUTION), "-lw", "1e-4", "-af", str(folder / "ambient.amb")]
    started = time.time()
    picture = None
    for side in (max(16, size // 4), size):   # the overture fills the ambient cache
        args = [radiance_tool("rpict"), *view, "-x", str(side), "-y", str(side), "-ps", "1",
                "-pj", "0.67", *ambient, "-dj", "0", "-st", "0", str(octree)]
        log("$ " + " ".join(Path(a).name if i == 0 else a for i, a in enumerate(args)),
            flush=True)
        picture = subprocess.run(args, capture_output=True, check=True, env=radiance_env(),
                                 cwd=folder).stdout
    head, sep, pixels = picture.partition(b"\n\n")
    lines = [ln for ln in head.split(b"\n") if not ln.startswith(b"PRIMARIES=")]
    lines.append(b"PRIMARIES= " + " ".join(f"{v:.4f}" for v in REC709_PRIMARIES).encode())
    (folder / "interior.hdr").write_bytes(b"\n".join(lines) + sep + pixels)
    return folder / "interior.hdr", round(time.time() - started, 1)


def brightest_direction(sky_path):
    """(altitude, azimuth) [deg] of the photograph's brightest source (the importer's)."""
    result = import_fisheye(str(sky_path), ImportOptions(texture_width=256))
    lamp = max(result.lighting.suns, key=lambda s: s.normal_illuminance_lux)
    zenith, azimuth = angles_from_direction(np.asarray(lamp.direction, dtype=np.float64))
    return 90.0 - float(zenith), float(azimuth)


def skylight_render(out, name, sky, photograph, samples, overwrite, log=print):
    """``skylight render --match`` of the office under ``sky``; its luminance.hdr."""
    folder = Path(out) / name
    _skylight("render", "--blend", BLEND, "--sky", sky, "--match", photograph, "--samples",
              samples, "--sensor-samples", 16, "--seed", 1, "--out", folder,
              *(["--overwrite"] if overwrite else []), log=log)
    return folder / "luminance.hdr"


def run_validation(out, size=320, samples=256, sky="semi2", lux=50000.0, ab=6, ad=1024,
                   overwrite=False, log=print):
    """The whole validation into ``out``; returns its results (also validate_compare.json)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seconds = {}
    started = time.time()
    sky_path, model, factor, merge = calibrated_sky(out, sky, lux, overwrite, log)
    altitude, azimuth = brightest_direction(sky_path)
    log(f"sky {sky}: x{factor:.4g} to {lux:g} lx horizontal; brightest source at altitude "
        f"{altitude:.1f}, azimuth {azimuth:.1f} deg", flush=True)
    interior, seconds["rpict"] = radiance_interior(out, sky_path, size, ab, ad, lux, log)
    t0 = time.time()
    ibl = skylight_render(out, "ibl", f"hdr:{sky_path}", interior, samples, overwrite, log)
    seconds["skylight_ibl"] = round(time.time() - t0, 1)
    t0 = time.time()
    cie_spec = f"cie:12,sun={altitude:.3f},{azimuth:.3f}"
    cie = skylight_render(out, "cie", cie_spec, interior, samples, overwrite, log)
    seconds["skylight_cie"] = round(time.time() - t0, 1)
    line = _skylight("compare", interior, ibl, cie, "--labels", "HDR (Radiance),IBL,CIE",
                     "--blend", BLEND, "--regions", *REGIONS, "--out", out / "compare",
                     *(["--overwrite"] if overwrite else []), log=log)
    summary = json.loads((out / "compare" / "compare.json").read_text())
    ratio_ibl = summary["ratio_of_means"]["image circle"]["IBL"]
    ratio_cie = summary["ratio_of_means"]["image circle"]["CIE"]
    seconds["total"] = round(time.time() - started, 1)
    results = {"sky": sky, "horizontal_lux": lux, "calibration_factor": factor,
               "merge": merge, "cie_sky": cie_spec, "size_px": size, "samples": samples,
               "radiance": {"ab": ab, "ad": ad, "aa": AMBIENT_ACCURACY,
                            "ar": AMBIENT_RESOLUTION},
               "table1": summary["table1"], "region_means_cd_m2": summary["region_means_cd_m2"],
               "ratio_of_means": summary["ratio_of_means"],
               "illuminance_at_lens_lux": summary["illuminance_at_lens_lux"],
               "alignment": summary["alignment"], "compare": line, "seconds": seconds,
               "goal": {"ibl_mean_within": GOAL_MEAN,
                        "met": abs(ratio_ibl - 1) <= GOAL_MEAN < abs(ratio_cie - 1)}}
    write_json(out / "validate_compare.json", results, overwrite=overwrite,
               provenance=Provenance.of(" ".join(sys.argv), sky=f"hdr:{sky_path}",
                                        inputs=[BLEND, DATA / sky, LENS]))
    log(f"mean luminance over the image circle: Radiance {summary['region_means_cd_m2']['image circle']['HDR (Radiance)']:.1f}, "
        f"IBL {summary['region_means_cd_m2']['image circle']['IBL']:.1f} ({100 * (ratio_ibl - 1):+.1f} %), "
        f"CIE {summary['region_means_cd_m2']['image circle']['CIE']:.1f} ({100 * (ratio_cie - 1):+.1f} %) cd/m2; "
        f"goal (IBL within {100 * GOAL_MEAN:g} %, CIE further): {results['goal']['met']}; "
        f"{seconds['total']:.0f} s", flush=True)
    return results


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=ROOT / "out" / "validate_compare")
    parser.add_argument("--size", type=int, default=320, help="fisheye picture side [px]")
    parser.add_argument("--samples", type=int, default=256, help="skylight samples per pixel")
    parser.add_argument("--sky", default="semi2", choices=("nublado1", "semi2", "soleado2"),
                        help="the bracket of ../shared/data/brackets/rpi_fisheye_sky")
    parser.add_argument("--lux", type=float, default=50000.0,
                        help="horizontal illuminance the sky is calibrated to [lx]")
    parser.add_argument("--ab", type=int, default=6, help="rpict ambient bounces")
    parser.add_argument("--ad", type=int, default=1024, help="rpict ambient divisions")
    parser.add_argument("--overwrite", action="store_true", help="replace earlier outputs")
    args = parser.parse_args(argv)
    if not (DATA / args.sky).is_dir() or not LENS.is_file():
        print(f"validate_compare: error: the brackets are not at {DATA}", file=sys.stderr)
        return 2
    try:
        results = run_validation(args.out, args.size, args.samples, args.sky, args.lux,
                                 args.ab, args.ad, args.overwrite)
    except RuntimeError as err:
        print(f"validate_compare: error: {err}", file=sys.stderr)
        return 2
    return 0 if results["goal"]["met"] else 1


if __name__ == "__main__":
    sys.exit(main())
