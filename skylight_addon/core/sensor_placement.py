"""Sensors on surfaces: a sensor lying on a surface is lifted off it, one inside a solid refused.

A sensor is measured by a tiny patch at its point, facing along its normal, whose rays start on
the patch (``blender/sensor_bake.py``). A patch lying in a surface (where daylighting tests put their
points: on the floor, on a wall) has every ray stopped by that surface at once and reads 0 lx.
So before measuring:

- a sensor whose normal line crosses a surface within ``SURFACE_TOLERANCE_M`` of its point, on
  either side, is moved along its normal to ``SURFACE_OFFSET_M`` above the topmost such surface
  (a sensor on the floor facing up is measured 1 mm above the floor; one 0.4 mm under the
  floor's top face, 1 mm above it); each move is reported in a note;
- a sensor inside a solid is an error that names it. A point is inside a solid when every one of
  14 probe rays from it (the six axes and the eight diagonals) meets the inside of a face first:
  faces point out of solids (Blender's convention for closed meshes, and the sample office's
  walls, desk and slabs). Rays that escape, or meet the front of a face, show the point is out.
  Transmitting faces (glazing) do not close a solid: probe rays pass them. A room drawn as a
  closed box with its faces pointing outwards is such a solid; its faces must point into the
  room (Mesh > Normals > Flip), as the error says.

Geometry comes in as a ray caster (``blender/scene_rays.py`` builds one from the scene's render
geometry, sensor grids left out): ``cast(origin, direction, distance)`` -> None or
(distance [m], face normal, surface name, transmits).
"""

from dataclasses import dataclass, field

import numpy as np

from .errors import SkylightError

#: How far above a surface a sensor on it is measured [m].
SURFACE_OFFSET_M = 0.001
#: Distance from a surface, along the sensor's normal, within which a sensor counts as on it [m].
SURFACE_TOLERANCE_M = 0.001
#: Probe directions of the inside test: the six axes and the eight diagonals.
PROBE_DIRECTIONS = np.vstack([np.eye(3), -np.eye(3),
                              np.array([(x, y, z) for x in (-1, 1) for y in (-1, 1)
                                        for z in (-1, 1)]) / np.sqrt(3.0)])
#: Longest probe ray [m].
PROBE_DISTANCE_M = 1.0e6
#: Step past a transmitting face before casting on [m].
_PASS_M = 1.0e-6


@dataclass
class Placement:
    """Where sensors are measured: ``points`` (N, 3) [m], and the ones moved off a surface."""

    points: np.ndarray
    lifted: list = field(default_factory=list)

    def notes(self, labels):
        """One note per sensor set with moved sensors; ``labels`` name each sensor's set."""
        by_set = {}
        for move in self.lifted:
            by_set.setdefault(labels[move["sensor"]][0], []).append(move)
        notes = []
        for label, moves in by_set.items():
            surfaces = sorted({m["surface"] for m in moves})
            largest = max(m["lift_m"] for m in moves)
            notes.append(f"{len(moves)} sensor{'s' if len(moves) > 1 else ''} of {label!r} "
                         f"lie on a surface ({', '.join(repr(s) for s in surfaces)}): measured "
                         f"{1000 * SURFACE_OFFSET_M:g} mm above it along the normal (moved "
                         f"{1000 * largest:.3g} mm at most)")
        return notes


def place_sensors(points_m, normals, cast, labels):
    """Lift sensors lying on surfaces and refuse sensors inside solids (module docstring).

    Parameters
    ----------
    points_m, normals : array (N, 3)
        Sensor points [m] and unit normals.
    cast : callable
        The scene's ray caster (module docstring).
    labels : sequence of (str, int)
        Each sensor's set and its number in the set (from 1), for the messages.

    Returns
    -------
    Placement
        The points after lifting, with the sensors lifted and the notes on them.

    Raises
    ------
    SkylightError
        For a sensor inside a closed solid, naming it and its position.
    """
    points = np.array(points_m, dtype=np.float64).reshape(-1, 3)
    normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)
    placement = Placement(points)
    for index, (point, normal) in enumerate(zip(points, normals)):
        lift, surface = _lift(point, normal, cast)
        if lift > 1e-9:
            points[index] = point + lift * normal
            placement.lifted.append({"sensor": index, "set": labels[index][0],
                                     "number": labels[index][1], "lift_m": float(lift),
                                     "surface": surface})
        solid = _enclosing_solid(points[index], cast)
        if solid is not None:
            label, number = labels[index]
            x, y, z = points[index]
            raise SkylightError(
                f"sensor {number} of {label!r} at ({x:.4g}, {y:.4g}, {z:.4g}) m is inside the "
                f"solid {solid!r}: move it out (a room drawn as a closed box needs its faces "
                f"pointing into the room: select {solid!r}, Mesh > Normals > Flip)")
    return placement


def _lift(point, normal, cast):
    """How far to move a sensor along its normal [m] (0 when no surface is near) and the
    surface's name."""
    window = 2.0 * SURFACE_TOLERANCE_M
    hit = cast(point + SURFACE_TOLERANCE_M * normal, -normal, window)
    if hit is None:
        return 0.0, None
    distance, _, name, _ = hit
    height = SURFACE_TOLERANCE_M - distance  # the surface's place along the normal from the point
    return max(height + SURFACE_OFFSET_M, 0.0), name


def _enclosing_solid(point, cast):
    """The name of the solid that holds ``point``, or None (module docstring)."""
    names = set()
    for direction in PROBE_DIRECTIONS:
        origin, travelled = point, 0.0
        while True:
            hit = cast(origin, direction, PROBE_DISTANCE_M - travelled)
            if hit is None:
                return None
            distance, face_normal, name, transmits = hit
            if not transmits:
                break
            travelled += distance + _PASS_M
            origin = origin + (distance + _PASS_M) * direction
        if float(np.dot(face_normal, direction)) <= 0.0:
            return None
        names.add(name)
    return ", ".join(sorted(names))
