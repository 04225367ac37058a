"""A captured picture against one or more renders, written into a folder (``skylight
compare``).

:func:`compare_steps` does it in steps, yielding ``(fraction, message)`` between them (a caller
that stops iterating cancels it, and nothing is left); :func:`compare_pictures` runs it to the
end. The steps:

1. the pictures read onto the captured picture's grid (``pictures``), with their geometry;
2. the misregistration of the captured picture against the first render (the one most like
   it: the camera that made every render is matched to the photograph once, so one
   measurement holds for all, and content a render gets wrong, a sun patch elsewhere, would
   only mislead it) measured (``alignment``) and, with ``align``, corrected: every render moved
   onto the captured picture (bilinear), with the regions seen from the camera (scene
   objects);
3. the pixels compared: inside the captured picture's image circle and held by every picture
   (after the correction), in each region;
4. Table 1, the regions' means and their ratios to the captured picture's, the illuminance at
   the lens of each picture (on its own pixels);
5. the outputs, written into a hidden staging folder inside the output folder and moved into
   place when all exist: ``table1.csv``, ``table1.json``, ``table1.png``, ``falsecolor.png``,
   ``ratio.png``, ``distributions.png``, ``regions.csv`` and ``regions.png`` (with regions),
   and ``compare.json`` (everything, and how it was made).
"""

import csv
import io
from dataclasses import dataclass, replace

import numpy as np

from ..atomic import (check_free, output_folder, staging_folder, write_failure, write_json,
                      write_text)
from ..errors import SkylightError
from ..imageio.png import write_png
from ..pictures.draw import Scale, auto_range, check_range, format_value
from ..provenance import Provenance, plain
from .alignment import measure_misregistration
from .figures import distribution_figure, falsecolor_figure, ratio_figure, regions_figure
from .pictures import read_pictures
from .table import WHOLE, table_one, write_table

#: Every file a comparison can write.
OUTPUT_FILES = ("table1.csv", "table1.json", "table1.png", "falsecolor.png", "ratio.png",
                "distributions.png", "regions.csv", "regions.png", "compare.json")
#: Those written only with regions.
REGION_FILES = ("regions.csv", "regions.png")
#: A misregistration larger than this inside the circle gets a note [px].
NOTE_PX = 0.5


@dataclass
class CompareOptions:
    """How to compare (``skylight compare``'s options).

    Attributes
    ----------
    labels : sequence of str, optional
        One per picture, the captured one's first (default: the files' names).
    geometry : core.fisheye.LensGeometry, optional
        The captured picture's lens options (default: its header).
    align : bool
        Correct each render's measured misregistration before comparing pixels.
    falsecolor_log : bool
        The false colour on a log scale (True) or a linear one.
    falsecolor_range : (float, float), optional
        Its range [cd/m2]; from every picture's pixels when None.
    ratio_factor : float
        The ratio picture spans 1 / factor to factor [1].
    overwrite : bool
        Replace outputs already in the folder.
    command : str
        The command line, for the record.
    """

    labels: tuple = None
    geometry: object = None
    align: bool = False
    falsecolor_log: bool = True
    falsecolor_range: tuple = None
    ratio_factor: float = 4.0
    overwrite: bool = False
    command: str = ""


def compare_steps(captured, simulated, out_dir, regions=(), options=None, result=None):
    """Compare a captured picture with simulated ones into a folder, step by step.

    A generator: each step's progress is yielded; ``result`` gets what ``compare.json`` holds at
    the end. The folder made here is removed again when the comparison fails.

    Parameters
    ----------
    captured : str or path-like
        The captured (photographed) picture, calibrated [cd/m2 through its calibration].
    simulated : sequence of str or path-like
        The renders of the same view.
    out_dir : str or path-like
        The output folder.
    regions : sequence of regions.Region
        Regions to compare by (names unique).
    options : CompareOptions or None
        How to compare; None: the defaults.
    result : dict or None
        Receives ``out_dir``, ``files`` and ``summary`` at the end.

    Yields
    ------
    fraction : float
        The share done, 0..1.
    message : str
        One line of progress.

    Raises
    ------
    SkylightError
        For a ratio factor of 1 or less, a false-colour range that cannot be a scale, pictures
        that do not read or differ in geometry, outputs that exist (without ``overwrite``), or a
        write that fails.

    References
    ----------
    .. [1] The seed paper's comparison of captured and simulated luminance (its table 1:
       minimum, maximum, mean, median and standard deviation).
    """
    options = options or CompareOptions()
    if not options.ratio_factor > 1:
        raise SkylightError(f"the ratio picture's range factor must exceed 1, got "
                            f"{options.ratio_factor:g}")
    if options.falsecolor_range is not None:
        check_range(*options.falsecolor_range, log=options.falsecolor_log)
    names = [n for n in OUTPUT_FILES if regions or n not in REGION_FILES]
    # the folder made here is removed again when the comparison fails (nothing left behind)
    with output_folder(out_dir) as out:
        out = check_free(out, names, options.overwrite)
        for step in _compare_into(out, names, captured, simulated, regions, options, result):
            yield step


def _compare_into(out, names, captured, simulated, regions, options, result):
    """:func:`compare_steps` in the output folder ``out`` (made and checked)."""
    yield 0.02, "reading the pictures"
    pictures = read_pictures(captured, simulated, options.labels, options.geometry)
    model = pictures[0].model
    _check_region_sizes(regions, (model.height, model.width))
    luminance = {p.label: p.luminance for p in pictures}
    reference = pictures[1].label
    yield 0.05, f"measuring the misregistration of {reference}"
    found = measure_misregistration(luminance[pictures[0].label], luminance[reference], model)
    if options.align and found.measured:
        for picture in pictures[1:]:   # one camera made them all: one correction
            luminance[picture.label] = found.apply(luminance[picture.label])
        regions = [replace(r, mask=found.apply(r.mask.astype(np.float64), order=0,
                                               fill=0.0) > 0.5)
                   if r.frame == "camera" else r for r in regions]
    yield 0.5, "statistics"
    masks = _compared_masks(model, luminance, regions)
    compared = masks[WHOLE]
    table = table_one(luminance, masks)
    means = {name: {p.label: table.value(p.label, name, "mean_cd_m2") for p in pictures}
             for name in masks}
    first = pictures[0].label
    ratios = {name: {label: (mean / row[first] if row[first] > 0 else None)
                     for label, mean in row.items() if label != first}
              for name, row in means.items()}
    illuminance = {p.label: p.illuminance_at_lens_lux() for p in pictures}
    notes = [note for p in pictures for note in p.notes]
    notes.extend(_alignment_notes(found, reference, options.align))
    provenance = _compare_provenance(options, pictures, regions, model)
    summary = {
        "pictures": [{"label": p.label, "path": p.path, "captured": p.captured,
                      "illuminance_at_lens_lux": illuminance[p.label],
                      "geometry": p.model.describe()} for p in pictures],
        "pixels_compared": int(compared.sum()),
        "table1": table.as_dict(),
        "region_means_cd_m2": means, "ratio_of_means": ratios,
        "illuminance_at_lens_lux": illuminance,
        "alignment": {"measured_on": reference, **found.as_dict(),
                      "corrected": bool(options.align and found.measured)},
        "regions": [{"name": r.name, "source": r.source, "pixels": int(masks[r.name].sum())}
                    for r in regions],
        "notes": notes}
    with staging_folder(out, ".skylight-compare-") as folder:
        staging = folder.path
        yield 0.6, "writing the table and figures"
        try:
            _write_outputs(staging, pictures, luminance, masks, regions, table, means, ratios,
                           illuminance, options, provenance)
            write_json(staging / "compare.json", summary, provenance=provenance)
        except OSError as err:  # a full disk, a folder made read-only (PIL's and ours)
            raise write_failure(err, out, "the comparison's outputs") from None
        yield 0.97, "moving the outputs into place"
        try:
            written = folder.move_into(out, names, options.overwrite)
        except OSError as err:
            raise write_failure(err, out, "the comparison's outputs") from None
    if result is not None:
        result.update({"out_dir": str(out), "files": written,
                       "summary": plain({**provenance.as_record(), **summary})})
    yield 1.0, f"done: {len(written)} files in {out}"


def _check_region_sizes(regions, shape):
    """Refuse a region mask of another size than the pictures' ``shape`` (H, W) [px]."""
    for region in regions:
        if region.mask.shape != shape:
            raise SkylightError(f"region {region.name!r} is {region.mask.shape[1]} x "
                                f"{region.mask.shape[0]} pixels, the pictures {shape[1]} x "
                                f"{shape[0]}")


def _compared_masks(model, luminance, regions):
    """The pixels compared: inside the image circle and finite in every picture (``WHOLE``),
    and that within each region (refused when it has none)."""
    compared = model.inside_mask()
    for lum in luminance.values():
        compared &= np.isfinite(lum)
    masks = {WHOLE: compared}
    for region in regions:
        masks[region.name] = compared & region.mask
        if not masks[region.name].any():
            raise SkylightError(f"region {region.name!r} ({region.source}) has no pixel inside "
                                "the image circle; check its mask, rectangle or objects")
    return masks


def _alignment_notes(found, reference, align):
    """What to tell of the misregistration ``found`` of the ``reference`` render: that it could
    not be measured, or that it is large and was not corrected (``align`` off)."""
    if not found.measured:
        note = (f"{reference} does not correlate with the captured picture well enough to "
                "measure a misregistration (too noisy, or not a render of the same view?); "
                "the pictures are compared as they are")
        return [note]
    if found.largest_px > NOTE_PX and not align:
        note = (f"{reference} is up to {found.largest_px:.2f} px off the captured picture "
                f"(shift {found.shift_x_px:+.2f}, {found.shift_y_px:+.2f} px, rotation "
                f"{found.rotation_deg:+.3f} deg); check the lens centre and the camera's "
                "roll, or correct it with --align")
        return [note]
    return []


def _compare_provenance(options, pictures, regions, model):
    """How the comparison was made (``core.provenance``)."""
    return Provenance.of(options.command or "compare_pictures",
                         inputs=[p.path for p in pictures],
                         settings={"compare": {
                             "labels": [p.label for p in pictures],
                             "align": bool(options.align),
                             "regions": [{"name": r.name, "source": r.source}
                                         for r in regions],
                             "statistics": "per pixel, over the image circle",
                             "geometry": model.describe()}})


def compare_pictures(captured, simulated, out_dir, regions=(), options=None, progress=None):
    """Run `compare_steps` to the end and return its result.

    Parameters
    ----------
    captured : str or path-like
        The captured picture.
    simulated : sequence of str or path-like
        The renders.
    out_dir : str or path-like
        The output folder.
    regions : sequence of regions.Region
        Regions to compare by.
    options : CompareOptions or None
        How to compare.
    progress : callable or None
        ``progress(fraction, message)`` at each step; an exception it raises cancels, leaving
        nothing.

    Returns
    -------
    dict
        ``out_dir``, ``files`` and ``summary`` (what ``compare.json`` holds).

    Raises
    ------
    SkylightError
        For what `compare_steps` refuses.
    """
    result = {}
    for fraction, message in compare_steps(captured, simulated, out_dir, regions, options,
                                           result):
        if progress is not None:
            progress(fraction, message)
    return result


def _write_outputs(folder, pictures, luminance, masks, regions, table, means, ratios,
                   illuminance, options, provenance):
    """Every output but compare.json into ``folder``."""
    compared = masks[WHOLE]
    first = pictures[0].label
    shown = {label: np.where(compared, lum, np.nan) for label, lum in luminance.items()}
    log = options.falsecolor_log
    if options.falsecolor_range is not None:
        low, high = options.falsecolor_range
    else:
        low, high = auto_range(np.concatenate([v[compared] for v in luminance.values()]), log)
    scale = Scale(low, high, log)
    record = provenance.with_settings(falsecolor={"scale": "log" if log else "linear",
                                                  "range_cd_m2": [low, high]})
    write_table(folder, table, provenance, "Table 1: descriptive statistics [cd/m2]")
    write_png(folder / "falsecolor.png", falsecolor_figure(
        shown, scale, regions=regions, title="Luminance [cd/m2], one scale"), record)
    write_png(folder / "ratio.png", ratio_figure(
        shown[first], {k: v for k, v in shown.items() if k != first}, regions,
        options.ratio_factor, title="Simulated / captured, per pixel (log scale)"),
        provenance.with_settings(ratio_range=[1 / options.ratio_factor, options.ratio_factor]))
    labels = [p.label for p in pictures]
    rows = [["region"] + labels + [f"{k} / {first}" for k in labels[1:]]]
    for name in masks:
        rows.append([name] + [format_value(means[name][k]) for k in labels]
                    + [_ratio_text(ratios[name][k]) for k in labels[1:]])
    rows.append(["E at the lens [lx]"] + [format_value(illuminance[k]) for k in labels]
                + [_ratio_text(illuminance[k] / illuminance[first]
                               if illuminance[first] > 0 else None) for k in labels[1:]])
    write_png(folder / "distributions.png", distribution_figure(
        {k: v[compared] for k, v in luminance.items()}, rows), provenance)
    if regions:
        write_text(folder / "regions.csv", _regions_csv(masks, means, ratios, labels,
                                                        provenance))
        write_png(folder / "regions.png", regions_figure(
            np.where(compared[..., None], pictures[0].rgb, 0.0), regions,
            title=f"Regions on {first}"), provenance)


def _ratio_text(value):
    return "n/a" if value is None else f"{value:.3f}"


def _regions_csv(masks, means, ratios, labels, provenance):
    out = io.StringIO()
    out.writelines(line + "\n" for line in provenance.comment_lines())
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["region", "pixels"] + [f"mean_cd_m2 {k}" for k in labels]
                    + [f"ratio {k} / {labels[0]}" for k in labels[1:]])
    for name, mask in masks.items():
        writer.writerow([name, int(mask.sum())] + [f"{means[name][k]:.6g}" for k in labels]
                        + ["" if ratios[name][k] is None else f"{ratios[name][k]:.6g}"
                           for k in labels[1:]])
    return out.getvalue()
