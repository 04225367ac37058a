"""Drawing over the 3D View: a pair of draw handlers (one in the view's space, one in pixels)
held in a list so they can be removed, and the redraw of every 3D View."""

import bpy


def add_view_handlers(handles, draw_view, draw_pixels):
    """Add ``draw_view`` (POST_VIEW, scene axes) and ``draw_pixels`` (POST_PIXEL, region pixels)
    to every 3D View's window region, once: nothing is added while ``handles`` holds some.

    Parameters
    ----------
    handles : list
        The module's handles; the two new ones are appended.
    draw_view, draw_pixels : callable
        Drawing callbacks without arguments.
    """
    if handles:
        return
    space = bpy.types.SpaceView3D
    handles.append(space.draw_handler_add(draw_view, (), "WINDOW", "POST_VIEW"))
    handles.append(space.draw_handler_add(draw_pixels, (), "WINDOW", "POST_PIXEL"))


def remove_view_handlers(handles):
    """Remove the draw handlers ``add_view_handlers`` put in ``handles``, emptying it.

    Parameters
    ----------
    handles : list
        The module's handles.
    """
    while handles:
        bpy.types.SpaceView3D.draw_handler_remove(handles.pop(), "WINDOW")


def redraw_views():
    """Ask every open 3D View to draw again (after a setting its drawing shows has changed)."""
    for window in getattr(bpy.context.window_manager, "windows", ()):
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()
