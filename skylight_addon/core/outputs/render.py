"""The outputs of a calibrated render, written from plain arrays: what a render job measured.

A render job (``blender/render_job.py``) produces a :class:`CameraImage` (the camera's
scene-linear RGB and its view) and :class:`SensorSet` readings; :func:`write_render_outputs`
turns them into the files of ``skylight render`` in a folder, each recording the job's
:class:`core.provenance.Provenance`:

- ``luminance.exr``: float32 R, G, B, ``Y`` [cd/m2] and ``Illuminance`` [lx] on sensor faces;
- ``luminance.hdr``: Radiance RGBE (pixel x K = cd/m2) with ``VIEW=`` (or skylight's
  ``FISHEYE=`` where Radiance has no view type) and ``SKYLIGHT_PROJECTION=``;
- ``falsecolor.png``: the luminance in false colour;
- ``illuminance.csv`` and ``illuminance.png``: the sensors' table (with each reading's standard
  error) and a plan-view heat map; ``illuminance_error.png``: the relative standard errors
  on the same plan;
- ``summary.json``: the record, the statistics and the view.

Pixels outside a fisheye's image circle hold no ray: they are 0 in the .hdr, left out of the
false colour and of the statistics. ``core.atomic.move_into_place`` then moves the files from the
staging folder they were written in to the output folder, never replacing a user's file
unless asked to.

View of a camera (``CameraImage.view``): ``projection`` ("perspective", "fisheye-equidistant",
"fisheye-equisolid" or "matched"), ``position_m``, ``direction`` and ``up`` (world axes),
``hfov_deg`` and ``vfov_deg`` [deg] and, for perspective cameras, the lens shift ``shift_x``,
``shift_y`` [fractions of the image width and height, Radiance's -vs and -vl]. A camera matched
to a photograph (``core.compare.match``) has its ``match`` record: the photograph's geometry as
a ``FISHEYE=`` line and the Cycles lens; its picture has the photograph's geometry.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..atomic import write_json
from ..camera_view import camera_model
from ..constants import K_LM_PER_W
from ..errors import SkylightError
from ..fisheye import fisheye_header_line
from ..glare import evaluate_glare
from ..imageio import write_exr, write_hdr
from ..photometry import luminance_cd_m2
from ..pictures.falsecolor import write_falsecolor
from ..pictures.heatmap import write_error_heatmap, write_heatmap
from ..pictures.statistics import illuminance_statistics, luminance_statistics
from ..sensor_batches import relative_error_figures
from .sensor_table import write_illuminance_csv

#: The files a render can write into its output folder.
OUTPUT_FILES = ("luminance.exr", "luminance.hdr", "falsecolor.png", "illuminance.csv",
                "illuminance.png", "illuminance_error.png", "summary.json")
#: Those that only a camera image makes.
IMAGE_FILES = ("luminance.exr", "luminance.hdr", "falsecolor.png")
#: Those that only sensors make.
SENSOR_FILES = ("illuminance.csv", "illuminance.png", "illuminance_error.png")


@dataclass
class CameraImage:
    """A camera's render: scene-linear RGB (H, W, 3) [W/(sr m2)], row 0 at the top, its view
    (module doc) and the Illuminance pass (H, W) [lx] where sensor faces are in sight."""

    rgb: np.ndarray
    view: dict
    illuminance_pass: np.ndarray = None
    seconds: float = 0.0


@dataclass
class SensorSet:
    """One set of sensors and their readings: positions (N, 3) [m], unit normals (N, 3),
    illuminance (N,) [lx] and its standard error (N,) [lx] (NaN where unknown)."""

    label: str
    points: np.ndarray
    normals: np.ndarray
    lux: np.ndarray = None
    lux_stderr: np.ndarray = None

    @property
    def relative_error(self):
        """stderr / lux [1]; 0 for a reading of 0 +- 0, NaN where the error is unknown."""
        lux = np.asarray(self.lux, dtype=np.float64)
        stderr = (np.full(lux.shape, np.nan) if self.lux_stderr is None
                  else np.asarray(self.lux_stderr, dtype=np.float64))
        with np.errstate(invalid="ignore", divide="ignore"):
            relative = np.where(stderr > 0.0, stderr / lux, 0.0)
        return np.where(np.isnan(stderr), np.nan, relative)


@dataclass
class SensorReadings:
    """Every sensor set of a job, measured together in ``seconds``; ``sampling`` says how
    (``core.sensor_batches.SensorSampling.as_record``)."""

    sets: list = field(default_factory=list)
    seconds: float = 0.0
    sampling: dict = None

    @property
    def points(self):
        return np.concatenate([s.points for s in self.sets])

    @property
    def normals(self):
        return np.concatenate([s.normals for s in self.sets])

    @property
    def lux(self):
        return np.concatenate([s.lux for s in self.sets])

    @property
    def lux_stderr(self):
        return np.concatenate([np.full(len(s.points), np.nan) if s.lux_stderr is None
                               else s.lux_stderr for s in self.sets])

    @property
    def relative_error(self):
        return np.concatenate([s.relative_error for s in self.sets])


def output_names(image, sensors):
    """The files a render writes.

    Parameters
    ----------
    image : bool
        Whether it has a camera image.
    sensors : bool
        Whether it has sensors.

    Returns
    -------
    list of str
        Those of ``OUTPUT_FILES`` it writes, in that order.
    """
    return [n for n in OUTPUT_FILES if (image or n not in IMAGE_FILES)
            and (sensors or n not in SENSOR_FILES)]


def write_render_outputs(folder, provenance, image=None, sensors=None, falsecolor_log=True,
                         falsecolor_range=None, summary=None, glare=False):
    """Write a render's outputs (module doc) into ``folder``; returns the summary written.

    Parameters
    ----------
    folder : path
        Where to write (a staging folder: see ``core.atomic.move_into_place``).
    provenance : core.provenance.Provenance
        How the render was made.
    image : CameraImage, optional
        The camera's picture [W/(sr m2)] and view.
    sensors : SensorReadings, optional
        The sensor sets' readings [lx] and their standard errors.
    falsecolor_log : bool
        falsecolor.png on a log scale (True) or a linear one.
    falsecolor_range : (float, float) or None
        The false colour's range [cd/m2]; from the image when None.
    summary : dict, optional
        More for summary.json (timings, notes, versions).
    glare : bool
        Add the picture's glare indices (``core.glare.evaluate_glare``: DGP, DGPs, DGI, UGR,
        VCP, CGI, E_v and the sources) under ``glare``; the view must be a fisheye.

    Returns
    -------
    dict
        summary.json's document (without the provenance record at its top).

    Raises
    ------
    SkylightError
        For glare of a view that is not a fisheye, or a file that cannot be written.
    """
    folder = Path(folder)
    summary = dict(summary or {})
    title = f"{provenance.sky or ''}  {provenance.time or ''}"
    if sensors is not None and sensors.sets:
        summary["illuminance"] = _write_sensors(folder, provenance, sensors, title)
    if image is not None:
        summary.update(_write_image(folder, provenance, image, falsecolor_log,
                                    falsecolor_range, title))
        if glare:
            summary["glare"] = glare_of(image)
    write_json(folder / "summary.json", summary, provenance=provenance)
    return summary


def grid_statistics(sensor_sets):
    """Each sensor set's figures by its name.

    A name given twice gets `` (2)``, `` (3)`` ...

    Parameters
    ----------
    sensor_sets : iterable of SensorSet
        The render's sensor sets (``label``, ``lux``, ``relative_error``).

    Returns
    -------
    dict
        {name: ``mean_lux``, ``min_lux``, ``max_lux`` [lx], ``uniformity_min_mean`` [-],
        ``sensors``, ``median_relative_error`` and ``max_relative_error`` [-]}.
    """
    grids = {}
    for s in sensor_sets:
        name, copy = s.label, 1
        while name in grids:
            copy += 1
            name = f"{s.label} ({copy})"
        grids[name] = {**illuminance_statistics(s.lux), **relative_error_figures(s.relative_error)}
    return grids


def _write_sensors(folder, provenance, sensors, title):
    """illuminance.csv, illuminance.png and illuminance_error.png; returns the summary's
    illuminance figures: the plan-view grid's (the first set facing up, the workplane; else all
    sensors together), each set's by name under ``grids`` (:func:`grid_statistics`), all
    sensors' relative errors under ``all``, and how they were sampled."""
    points, normals, lux = sensors.points, sensors.normals, sensors.lux
    write_illuminance_csv(folder / "illuminance.csv", points, normals, lux,
                          stderr_lux=sensors.lux_stderr)
    grids = grid_statistics(sensors.sets)
    plan = [s for s in sensors.sets if np.all(s.normals[:, 2] > 0.9)]
    chosen = plan[0] if plan else SensorSet("all sensors", points, normals, lux,
                                            sensors.lux_stderr)
    write_heatmap(folder / "illuminance.png", chosen.points, chosen.lux,
                  title=f"{chosen.label}: {title}", provenance=provenance)
    write_error_heatmap(folder / "illuminance_error.png", chosen.points, chosen.relative_error,
                        title=f"{chosen.label}: {title}", provenance=provenance)
    figures = {"grid": chosen.label, **illuminance_statistics(chosen.lux),
               **relative_error_figures(chosen.relative_error), "grids": grids,
               "all": relative_error_figures(sensors.relative_error),
               "seconds": sensors.seconds}
    if sensors.sampling is not None:
        figures["sampling"] = sensors.sampling
    return figures


def _write_image(folder, provenance, image, falsecolor_log, falsecolor_range, title):
    """luminance.exr, luminance.hdr and falsecolor.png; returns the summary's luminance part."""
    rgb, view = image.rgb, image.view
    height, width = rgb.shape[:2]
    model = camera_model(view, width, height)
    inside = model.inside_mask()
    luminance = luminance_cd_m2(rgb)
    channels = {"R": rgb[..., 0], "G": rgb[..., 1], "B": rgb[..., 2],
                "Y": luminance.astype(np.float32)}
    if image.illuminance_pass is not None:
        channels["Illuminance"] = image.illuminance_pass  # lux on sensor faces, 0 elsewhere
    radiance_view = model.radiance_view(position=view["position_m"])
    record = provenance.with_settings(camera_view=view)
    attributes = {"skylight:view": radiance_view} if radiance_view else {}
    write_exr(folder / "luminance.exr", channels, attributes, provenance=record)
    lines = [f"SKYLIGHT_PROJECTION= {view['projection']} fov {view['hfov_deg']:.6g} x "
             f"{view['vfov_deg']:.6g} deg"]
    if radiance_view is None:
        lines.append(fisheye_header_line(model, view["position_m"]))
    if "match" in view:
        lines.append(f"SKYLIGHT_MATCHED_TO= {view['match']['photograph']}")
    write_hdr(folder / "luminance.hdr", np.where(inside[..., None], rgb, 0.0),
              header_lines=lines, view=radiance_view, exposure=1.0, provenance=provenance)
    write_falsecolor(folder / "falsecolor.png", np.where(inside, luminance, np.nan),
                     log=falsecolor_log, value_range=falsecolor_range,
                     title=f"Luminance [cd/m2], {title}  (K = {K_LM_PER_W:g} lm/W)",
                     provenance=provenance)
    return {"luminance": luminance_statistics(luminance, inside), "view": view,
            "image_seconds": image.seconds}


def glare_of(image):
    """The glare indices of a fisheye camera's picture, along the camera's direction and up.

    As ``skylight glare`` evaluates a picture (``core.glare.evaluate_glare``).

    Parameters
    ----------
    image : CameraImage
        The render [W/(sr m2)] and its view (module doc): ``projection``, ``direction`` and
        ``up`` (world axes).

    Returns
    -------
    dict
        ``core.glare.GlareResult.as_dict``: DGP, DGPs, DGI, UGR, CGI [-], VCP [%], the
        illuminances (E_v at the eye [lx]) and luminances [cd/m2], and the glare sources.

    Raises
    ------
    SkylightError
        For a perspective camera's picture (glare needs a fisheye's).

    References
    ----------
    1. J. Wienold, J. Christoffersen, "Evaluation methods and development of a new glare
       prediction model for daylight environments with the use of CCD cameras", Energy and
       Buildings 38 (2006) 743-757.
    """
    view = image.view
    if view["projection"] == "perspective":
        raise SkylightError("glare indices need a fisheye camera's picture: render with "
                            "--camera-projection fisheye-equidistant, or from an eye camera")
    height, width = image.rgb.shape[:2]
    model = camera_model(view, width, height)
    return evaluate_glare(image.rgb, model, tuple(view["direction"]),
                          tuple(view["up"])).as_dict()


#: Name prefix of a render's hidden staging folder inside its output folder.
STAGING_PREFIX = ".skylight-render-"
