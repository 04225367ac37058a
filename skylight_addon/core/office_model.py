"""The sample office as planar polygons, from its spec (``scripts/office_spec.json``).

One geometry for both renderers: ``scripts/build_sample_office.py`` turns the polygons into
Blender meshes and ``scripts/validate_office.py`` into Radiance ``polygon`` primitives, so the
comparison between Cycles and rtrace sees the same room.

The room's interior box is ``room.x`` x ``room.y`` x ``room.z`` [m]; walls, floor and ceiling are
``wall_thickness`` thick, so the outer shell is the box grown by that much, and the window is a
hole through the west wall whose four reveal faces (sill, head, jambs) span the wall's thickness.
The glazing is one rectangle in the opening at ``glazing.plane_x``. The desk is a box. Every
polygon's vertices run counter-clockwise seen from the side its normal points to: into the room
for interior surfaces, outward for the outer shell.
"""

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Which spec material each surface group uses.
MATERIAL_OF = {
    "floor": "floor",
    "ceiling": "ceiling_tiles",
    "west_wall": "west_wall_concrete",
    "reveal": "west_wall_concrete",
    "other_walls": "other_walls_plaster",
    "desk": "desk",
    "exterior": "west_wall_concrete",
    "glazing": "glazing",
}


@dataclass
class Polygon:
    """A planar polygon: its surface group (``MATERIAL_OF`` key) and vertices (M, 3) [m]."""

    group: str
    vertices: np.ndarray

    @property
    def normal(self):
        """Unit normal from the vertex order (right-hand rule)."""
        v = self.vertices
        n = np.cross(v[1] - v[0], v[2] - v[0])
        return n / np.linalg.norm(n)

    @property
    def material(self):
        return MATERIAL_OF[self.group]


def load_spec(path):
    """The office spec as a dict.

    Parameters
    ----------
    path : str or path-like
        ``scripts/office_spec.json`` or another spec of its form.

    Returns
    -------
    dict
        ``room``, ``window``, ``desk``, ``sensors`` and the materials (lengths [m]).
    """
    return json.loads(Path(path).read_text(encoding="utf-8"))


def _rect(group, origin, edge_u, edge_v):
    """Rectangle origin, origin+u, origin+u+v, origin+v (normal = u x v)."""
    o, u, v = (np.asarray(a, dtype=np.float64) for a in (origin, edge_u, edge_v))
    return Polygon(group, np.array([o, o + u, o + u + v, o + v]))


def _box_faces(group, lo, hi, inward):
    """The six faces of an axis-aligned box, normals inward (room) or outward (solids)."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
    faces = {
        "-z": _rect(group, (x0, y0, z0), (0, dy, 0), (dx, 0, 0)),   # normal -z
        "+z": _rect(group, (x0, y0, z1), (dx, 0, 0), (0, dy, 0)),   # normal +z
        "-y": _rect(group, (x0, y0, z0), (dx, 0, 0), (0, 0, dz)),   # normal -y
        "+y": _rect(group, (x0, y1, z0), (0, 0, dz), (dx, 0, 0)),   # normal +y
        "-x": _rect(group, (x0, y0, z0), (0, 0, dz), (0, dy, 0)),   # normal -x
        "+x": _rect(group, (x1, y0, z0), (0, dy, 0), (0, 0, dz)),   # normal +x
    }
    if inward:
        for face in faces.values():
            face.vertices = face.vertices[::-1].copy()
    return faces


def _wall_with_hole(group, x, y_range, z_range, hole_y, hole_z, normal_sign):
    """The plane x = const minus the window hole, as four rectangles facing ``normal_sign`` * x."""
    (y0, y1), (z0, z1), (hy0, hy1), (hz0, hz1) = y_range, z_range, hole_y, hole_z
    pieces = [((y0, y1), (z0, hz0)), ((y0, y1), (hz1, z1)), ((y0, hy0), (hz0, hz1)),
              ((hy1, y1), (hz0, hz1))]
    out = []
    for (a0, a1), (b0, b1) in pieces:
        if normal_sign > 0:
            out.append(_rect(group, (x, a0, b0), (0, a1 - a0, 0), (0, 0, b1 - b0)))
        else:
            out.append(_rect(group, (x, a0, b0), (0, 0, b1 - b0), (0, a1 - a0, 0)))
    return out


def office_polygons(spec):
    """All polygons of the office: interior, reveal, outer shell, desk and glazing.

    Parameters
    ----------
    spec : dict
        The office spec (`load_spec`).

    Returns
    -------
    list of Polygon
        Counter-clockwise about their normals: into the room for the interior, outward for the
        shell and the desk (module docstring).
    """
    room, window, desk = spec["room"], spec["window"], spec["desk"]
    (x0, x1), (y0, y1), (z0, z1) = room["x"], room["y"], room["z"]
    t = float(room["wall_thickness"])
    wy, wz = window["y"], window["z"]
    polys = []
    inner = _box_faces("interior", (x0, y0, z0), (x1, y1, z1), inward=True)
    polys.append(Polygon("floor", inner["-z"].vertices))
    polys.append(Polygon("ceiling", inner["+z"].vertices))
    for key in ("+x", "-y", "+y"):
        polys.append(Polygon("other_walls", inner[key].vertices))
    polys += _wall_with_hole("west_wall", x0, (y0, y1), (z0, z1), wy, wz, +1)
    # Reveal: the opening's four faces through the wall (x from x0 - t to x0), facing the hole.
    depth = (-t, 0, 0)
    polys.append(_rect("reveal", (x0, wy[0], wz[0]), depth, (0, wy[1] - wy[0], 0)))      # sill, +z
    polys.append(_rect("reveal", (x0, wy[0], wz[1]), (0, wy[1] - wy[0], 0), depth))      # head, -z
    polys.append(_rect("reveal", (x0, wy[0], wz[0]), (0, 0, wz[1] - wz[0]), depth))      # jamb, +y
    polys.append(_rect("reveal", (x0, wy[1], wz[0]), depth, (0, 0, wz[1] - wz[0])))      # jamb, -y
    # Outer shell (walls, roof and floor slab are t thick), the west face with the same hole.
    outer = _box_faces("exterior", (x0 - t, y0 - t, z0 - t), (x1 + t, y1 + t, z1 + t), inward=False)
    for key in ("-z", "+z", "+x", "-y", "+y"):
        polys.append(outer[key])
    polys += _wall_with_hole("exterior", x0 - t, (y0 - t, y1 + t), (z0 - t, z1 + t), wy, wz, -1)
    for face in _box_faces("desk", (desk["x"][0], desk["y"][0], desk["z"][0]),
                           (desk["x"][1], desk["y"][1], desk["z"][1]), inward=False).values():
        polys.append(face)
    gx = float(window["glazing"]["plane_x"])
    polys.append(_rect("glazing", (gx, wy[0], wz[0]), (0, wy[1] - wy[0], 0), (0, 0, wz[1] - wz[0])))
    return polys


def workplane_points(spec):
    """The workplane grid's points and normals.

    Parameters
    ----------
    spec : dict
        The office spec (`load_spec`): ``sensors.workplane`` gives ``x``, ``y``, ``z`` and
        ``normal``.

    Returns
    -------
    points : ndarray (N, 3)
        Every x with every y, x fastest [m].
    normals : ndarray (N, 3)
        The workplane's normal for each.

    Examples
    --------
    >>> spec = {"sensors": {"workplane": {"x": [1.0, 2.0], "y": [0.5], "z": 0.8,
    ...                                   "normal": [0, 0, 1]}}}
    >>> points, normals = workplane_points(spec)
    >>> points.tolist(), normals.shape
    ([[1.0, 0.5, 0.8], [2.0, 0.5, 0.8]], (2, 3))
    """
    grid = spec["sensors"]["workplane"]
    xs, ys, z = grid["x"], grid["y"], float(grid["z"])
    points = np.array([(x, y, z) for y in ys for x in xs], dtype=np.float64)
    normals = np.tile(np.asarray(grid["normal"], dtype=np.float64), (len(points), 1))
    return points, normals
