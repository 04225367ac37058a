"""Radiance surfaces as polygon meshes, curved ones tessellated to a chord tolerance.

Each curved surface (``ring``, ``cone``, ``cup``, ``cylinder``, ``tube``, ``sphere``,
``bubble``) is cut into n segments per circle with n the smallest for which the sagitta
r (1 - cos(pi / n)) stays within the tolerance [m] (at least 8, at most ``MAX_SEGMENTS``; half
the tolerance along each of a sphere's two directions), so no point of the facets lies further
than the tolerance from the true surface. Faces keep
Radiance's orientation: a polygon's vertices counter-clockwise about its front, a ring's front
along its normal, cones, cylinders and spheres facing out, cups, tubes and bubbles facing in.
Radiance's cones and cylinders have no end caps, and neither do these.
"""

import math

import numpy as np

from ..errors import SkylightError

#: Default chord tolerance [m]: 5 mm.
DEFAULT_TOLERANCE_M = 0.005
#: Fewest and most segments per circle.
MIN_SEGMENTS, MAX_SEGMENTS = 8, 1024


def segments_for(radius_m, tolerance_m):
    """Segments per full circle for a chord's sagitta within a tolerance.

    Parameters
    ----------
    radius_m : float
        The circle's radius [m, or scene units].
    tolerance_m : float
        Largest sagitta r (1 - cos(pi / n)) [same unit].

    Returns
    -------
    int
        The smallest such n, within ``MIN_SEGMENTS``..``MAX_SEGMENTS``.

    Examples
    --------
    A 1 m circle to 5 mm: 1 - cos(pi / n) <= 0.005 first holds for n = 32.

    >>> segments_for(1.0, 0.005)
    32
    """
    if radius_m <= tolerance_m:
        return MIN_SEGMENTS
    n = math.ceil(math.pi / math.acos(1.0 - tolerance_m / radius_m))
    return int(min(max(n, MIN_SEGMENTS), MAX_SEGMENTS))


def _frame(axis):
    """Unit vectors u, v with u x v = axis / |axis|."""
    w = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(helper, w)
    u /= np.linalg.norm(u)
    return u, np.cross(w, u)


def _circle(centre, u, v, radius, n):
    phi = 2.0 * math.pi * np.arange(n) / n
    return centre + radius * (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v)


def _band(a, b, inward):
    """Faces joining two circles of n vertices (indices 0..n-1 and n..2n-1), a point-like
    circle (radius 0) collapsing to triangles."""
    n = len(a)
    faces = []
    for k in range(n):
        k1 = (k + 1) % n
        face = [k, k1, n + k1, n + k]
        faces.append(face[::-1] if inward else face)
    return faces


def _cone(p0, p1, r0, r1, tolerance, inward):
    axis = p1 - p0
    if np.linalg.norm(axis) == 0.0:
        return np.zeros((0, 3)), []
    u, v = _frame(axis)
    n = segments_for(max(r0, r1), tolerance)
    vertices = np.vstack((_circle(p0, u, v, r0, n), _circle(p1, u, v, r1, n)))
    return vertices, _band(vertices[:n], vertices[n:], inward)


def _ring(centre, normal, r0, r1, tolerance):
    if np.linalg.norm(normal) == 0.0:
        return np.zeros((0, 3)), []
    inner, outer = sorted((r0, r1))
    u, v = _frame(normal)
    n = segments_for(outer, tolerance)
    if inner == 0.0:
        return _circle(centre, u, v, outer, n), [list(range(n))]
    vertices = np.vstack((_circle(centre, u, v, inner, n), _circle(centre, u, v, outer, n)))
    faces = [[k, n + k, n + (k + 1) % n, (k + 1) % n] for k in range(n)]
    return vertices, faces


def _sphere(centre, radius, tolerance, inward):
    # Half the tolerance each way: a facet's centre sags by the sum of its two sagittas.
    n = segments_for(radius, 0.5 * tolerance)
    rings = max(n // 2, 4)
    theta = math.pi * np.arange(1, rings) / rings
    phi = 2.0 * math.pi * np.arange(n) / n
    body = np.stack((np.sin(theta)[:, None] * np.cos(phi), np.sin(theta)[:, None] * np.sin(phi),
                     np.repeat(np.cos(theta)[:, None], n, axis=1)), axis=-1).reshape(-1, 3)
    vertices = centre + radius * np.vstack(([0.0, 0.0, 1.0], body, [0.0, 0.0, -1.0]))
    top, bottom = 0, len(vertices) - 1
    faces = []
    for k in range(n):
        k1 = (k + 1) % n
        faces.append([top, 1 + k, 1 + k1])
        for ring in range(rings - 2):
            a, b = 1 + ring * n, 1 + (ring + 1) * n
            faces.append([a + k, b + k, b + k1, a + k1])
        last = 1 + (rings - 2) * n
        faces.append([last + k, bottom, last + k1])
    if inward:
        faces = [f[::-1] for f in faces]
    return vertices, faces


def surface_polygons(surface, tolerance_m=DEFAULT_TOLERANCE_M):
    """The polygon mesh of one Radiance surface, curved ones tessellated.

    Parameters
    ----------
    surface : core.radiance.scene.Surface
        A polygon, ring, cone, cup, cylinder, tube, sphere or bubble.
    tolerance_m : float
        Largest distance of a facet from the curved surface [scene units].

    Returns
    -------
    vertices : ndarray
        (V, 3) [scene units].
    faces : list of list of int
        Vertex indices, counter-clockwise about the front (module docstring).

    Raises
    ------
    SkylightError
        For another surface type.

    References
    ----------
    .. [1] G. Ward, Radiance reference manual (``ray.html``), "Surfaces".
    """
    r = surface.reals
    kind = surface.type
    if kind == "polygon":
        points = r.reshape(-1, 3)
        return points, [list(range(len(points)))]
    if kind in ("sphere", "bubble"):
        return _sphere(r[:3], abs(r[3]), tolerance_m, inward=(kind == "bubble") != (r[3] < 0))
    if kind == "ring":
        return _ring(r[:3], r[3:6], abs(r[6]), abs(r[7]), tolerance_m)
    if kind in ("cone", "cup"):
        return _cone(r[:3], r[3:6], abs(r[6]), abs(r[7]), tolerance_m, inward=kind == "cup")
    if kind in ("cylinder", "tube"):
        return _cone(r[:3], r[3:6], abs(r[6]), abs(r[6]), tolerance_m, inward=kind == "tube")
    raise SkylightError(f"{surface.where}: {kind} is not a surface skylight tessellates")


def meshes_by_material(surfaces, tolerance_m=DEFAULT_TOLERANCE_M, max_faces=20_000_000):
    """All surfaces' meshes joined per material name, in the order the materials are first used.

    Parameters
    ----------
    surfaces : iterable of core.radiance.scene.Surface
        The scene's surfaces.
    tolerance_m : float
        Largest distance of a facet from a curved surface [scene units].
    max_faces : int
        Most faces in all (a tolerance too fine for the model, or a hostile file, passes it).

    Returns
    -------
    dict
        {material name: (vertices (V, 3) [scene units], faces as lists of vertex indices)}.

    Raises
    ------
    SkylightError
        When the faces pass ``max_faces``, or for a surface `surface_polygons` refuses.
    """
    joined = {}
    count = 0
    for surface in surfaces:
        vertices, faces = surface_polygons(surface, tolerance_m)
        count += len(faces)
        if count > max_faces:
            raise SkylightError(f"{surface.where}: the scene passes {max_faces:,} faces at a "
                                f"{tolerance_m:g} m tolerance; give a coarser tolerance")
        parts = joined.setdefault(surface.material.name, ([], [], [0]))
        offset = parts[2][0]
        parts[0].append(np.asarray(vertices, dtype=np.float64))
        parts[1].extend([[offset + i for i in face] for face in faces])
        parts[2][0] += len(vertices)
    return {name: (np.concatenate(v) if v else np.zeros((0, 3)), f)
            for name, (v, f, _) in joined.items()}
