"""Messages in a panel as whole lines: a long text wrapped at word boundaries to the width a
panel gives it, instead of one label that Blender cuts with an ellipsis."""

import blf
import bpy

#: What a panel's content loses to the region's tabs, scroll bar, margins and a box [px at UI
#: scale 1], and the room of a label's icon.
INSET_PX = 48.0
ICON_PX = 22.0
#: Blender's UI text size [points at UI scale 1] and a margin for its drawing's extra width.
UI_TEXT_POINTS = 11.0
TEXT_MARGIN = 1.1


def text_width_px(text):
    """Width of ``text`` in Blender's UI font at the current UI scale [px]."""
    scale = bpy.context.preferences.view.ui_scale
    blf.size(0, UI_TEXT_POINTS * scale)
    return TEXT_MARGIN * blf.dimensions(0, text)[0]


def _pieces(word, room):
    """``word`` cut into pieces that each fit ``room`` [px] (a long path, after its separators
    where it can be)."""
    pieces, piece = [], ""
    for part in word.replace("/", "/\0").replace("\\", "\\\0").split("\0"):
        for char in part if text_width_px(part) > room else [part]:
            if piece and text_width_px(piece + char) > room:
                pieces.append(piece)
                piece = ""
            piece += char
    return pieces + ([piece] if piece else [])


def wrap(text, width_px, icon=False):
    """The lines of ``text`` that each fit ``width_px`` of a panel region (each leaving room
    for an icon, or for the blank that indents the lines after one); a word longer than a line
    is cut (after a path's separators where it can be)."""
    scale = bpy.context.preferences.view.ui_scale
    room = width_px - scale * (INSET_PX + (ICON_PX if icon else 0.0))
    lines, line = [], ""
    for word in str(text).split():
        candidate = f"{line} {word}".strip()
        if text_width_px(candidate) <= room:
            line = candidate
            continue
        if line:
            lines.append(line)
        *full, line = _pieces(word, room)
        lines += full
    return lines + ([line] if line else [])


def wrapped_labels(layout, text, width_px, icon="NONE"):
    """``text`` as labels in a column of ``layout``, wrapped to a region ``width_px`` wide."""
    column = layout.column(align=True)
    for number, line in enumerate(wrap(text, width_px, icon != "NONE")):
        column.label(text=line, icon=icon if number == 0 or icon == "NONE" else "BLANK1")
