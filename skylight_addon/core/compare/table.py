"""Table 1 of the seed paper: descriptive statistics of each picture, in its layout.

Rows: minimum, maximum, mean, median and standard deviation of the luminance [cd/m2] over the
pixels of the image circle (every pixel counts once, as in the paper's table and in a render's
summary, ``core.pictures.statistics.luminance_statistics``); a column per picture, and per
picture and region. Written as CSV (``#`` lines first recording how it was made), JSON and a
PNG of the table.

References
----------
1. M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
   simulation", LEUKOS 7 (2010) 69-84, Table 1.
"""

from dataclasses import dataclass, field
import csv
import io

from PIL import Image, ImageDraw

from ..atomic import write_json, write_text
from ..finite import cell
from ..imageio.png import write_png
from ..pictures.draw import font, format_value
from ..pictures.statistics import luminance_statistics

#: (key of luminance_statistics, the row's name), in the paper's order.
ROWS = (("min_cd_m2", "Minimum"), ("max_cd_m2", "Maximum"), ("mean_cd_m2", "Mean"),
        ("median_cd_m2", "Median"), ("std_cd_m2", "Std"))
#: The whole picture's region name.
WHOLE = "image circle"


@dataclass
class Column:
    """One column of the table: a picture, a region and its statistics [cd/m2]."""

    picture: str
    region: str
    statistics: dict

    @property
    def heading(self):
        return self.picture if self.region == WHOLE else f"{self.picture}: {self.region}"


@dataclass
class Table:
    """Table 1: its columns, the image circle's first, then each region's (every picture)."""

    columns: list = field(default_factory=list)

    def value(self, picture, region, key):
        """A statistic (``ROWS``' keys) of one picture over one region [cd/m2]."""
        for column in self.columns:
            if column.picture == picture and column.region == region:
                return column.statistics[key]
        raise KeyError((picture, region))

    def as_dict(self):
        return {"unit": "cd/m2", "rows": [name for _, name in ROWS],
                "columns": [{"picture": c.picture, "region": c.region, **c.statistics}
                            for c in self.columns]}

    def csv_text(self, provenance):
        """The table as CSV (rows the statistics, a column per picture and region)."""
        out = io.StringIO()
        out.writelines(line + "\n" for line in provenance.comment_lines())
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(["statistic [cd/m2]"] + [c.heading for c in self.columns])
        for key, name in ROWS:
            writer.writerow([name] + [cell(c.statistics[key]) for c in self.columns])
        writer.writerow(["pixels"] + [c.statistics["pixels"] for c in self.columns])
        return out.getvalue()

    def image(self, title=None):
        """The table drawn as the paper prints it (values to 3 significant figures)."""
        cells = [["[cd/m2]"] + [c.heading for c in self.columns]]
        cells += [[name] + [format_value(c.statistics[key]) for c in self.columns]
                  for key, name in ROWS]
        return table_image(cells, title)


def table_one(luminance, masks):
    """The Table of the pictures' ``luminance`` over ``masks``.

    Parameters
    ----------
    luminance : dict
        Picture label -> luminance (H, W) [cd/m2], in the table's column order.
    masks : dict
        Region name -> (H, W) bool, the image circle under ``WHOLE`` first: the pixels every
        picture counts in each region.

    Returns
    -------
    Table
        A column per picture and region: minimum, maximum, mean, median and standard deviation
        [cd/m2], as the seed paper's table 1 gives them.
    """
    table = Table()
    for region, mask in masks.items():
        for label, values in luminance.items():
            table.columns.append(Column(label, region, luminance_statistics(values, mask)))
    return table


def table_image(cells, title=None):
    """A grid of text cells as a PIL picture on white.

    Parameters
    ----------
    cells : sequence of sequence of str
        Rows of cells, the first row the headings (shaded).
    title : str or None
        A line above the table.

    Returns
    -------
    PIL.Image.Image
        RGB; the first column left-aligned, the others right-aligned.
    """
    face, bold = font(15), font(16)
    draw = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    widths = [max(draw.textlength(str(row[k]), font=bold) for row in cells) + 24
              for k in range(len(cells[0]))]
    row_h, top = 28, 40 if title else 8
    width = max(sum(widths), draw.textlength(title, font=bold) if title else 0)
    picture = Image.new("RGB", (int(width) + 16, top + row_h * len(cells) + 12), "white")
    draw = ImageDraw.Draw(picture)
    if title:
        draw.text((8, 10), title, fill=(0, 0, 0), font=bold)
    y = top
    for r, row in enumerate(cells):
        x = 8
        if r == 0:
            draw.rectangle([8, y, 8 + sum(widths), y + row_h], fill=(230, 230, 230))
        for k, text in enumerate(row):
            width = draw.textlength(str(text), font=bold if r == 0 else face)
            left = x + 12 if k == 0 else x + widths[k] - 12 - width
            draw.text((left, y + 6), str(text), fill=(0, 0, 0), font=bold if r == 0 else face)
            x += widths[k]
        y += row_h
        draw.line([(8, y), (8 + sum(widths), y)], fill=(160, 160, 160))
    return picture


def write_table(folder, table, provenance, title=None):
    """Write Table 1 of a comparison as CSV, JSON and PNG into a folder.

    Parameters
    ----------
    folder : pathlib.Path
        Where to write (``core.atomic``: each file whole or not at all).
    table : Table
        The statistics [cd/m2] of each picture and region.
    provenance : core.provenance.Provenance
        How the comparison was made, recorded in each file.
    title : str, optional
        A title above the PNG's table.

    Returns
    -------
    list of pathlib.Path
        ``table1.csv``, ``table1.json`` and ``table1.png`` in ``folder``.

    References
    ----------
    1. M. Inanici, "Evaluation of high dynamic range image-based sky models in lighting
       simulation", LEUKOS 7 (2010) 69-84, Table 1 (the layout).
    """
    write_text(folder / "table1.csv", table.csv_text(provenance))
    write_json(folder / "table1.json", table.as_dict(), provenance=provenance)
    write_png(folder / "table1.png", table.image(title), provenance)
    return [folder / "table1.csv", folder / "table1.json", folder / "table1.png"]
