"""Grouping glare-source pixels: single linkage by angle on the sphere.

Two source pixels belong to the same glare source when a chain of source pixels joins them in
which each step is at most the merge angle (evalglare's rule [1]: its default search angle
-r 0.2 rad compares twice the angle between pixel directions with it, so pixels up to 0.1 rad,
5.73 degrees, apart are merged). The angle is measured between the pixels' mean directions on
the sphere, so the grouping does not depend on the lens projection or the resolution.

The work grows about linearly with the number of pixels: 8-connected pixels are joined first (neighbours are
closer than the merge angle whenever a pixel is smaller than it); the remaining joins can only be
made between the groups' outline pixels (the closest pair of two pixel sets lies on their
outlines), which are binned in a cubic grid on the unit vectors whose cells are small enough that
all points of a cell are within the merge angle. Only neighbouring cells of different groups are
compared, by k-d tree.

References
----------
1. J. Wienold, J. Christoffersen, "Evaluation methods and development of a new glare prediction
   model for daylight environments with the use of CCD cameras", Energy and Buildings 38 (2006)
   743-757 (glare source grouping in evalglare).
"""

import itertools
import math

import numpy as np

from ..optional import require

_EIGHT = np.ones((3, 3), dtype=bool)


def chord_of_angle(angle_rad):
    """Distance between unit vectors an angle apart, 2 sin(angle / 2) [-].

    Parameters
    ----------
    angle_rad : float
        The angle [rad]; above pi it is taken as pi.

    Returns
    -------
    float
        The chord [-] (unit sphere).

    Examples
    --------
    >>> import math
    >>> round(chord_of_angle(math.pi / 3), 6), chord_of_angle(4.0)
    (1.0, 2.0)
    """
    return 2.0 * math.sin(min(float(angle_rad), math.pi) / 2.0)


def link_pixels(mask, directions_of, merge_angle_rad):
    """Label the pixels of ``mask`` by single linkage at ``merge_angle_rad``.

    Parameters
    ----------
    mask : ndarray of bool (H, W)
        The pixels to group.
    directions_of : callable
        ``directions_of(rows, cols) -> (N, 3)`` unit directions of pixels.
    merge_angle_rad : float
        Largest angle between two pixels of one group's chain [rad].

    Returns
    -------
    labels : ndarray of int32 (H, W)
        0 outside ``mask``, 1..n for the groups (in order of their first pixel, row by row).
    n : int
        Number of groups.
    """
    require("scipy", "Glare source grouping")
    from scipy import ndimage  # optional wheel (core.optional)

    labels, n = ndimage.label(mask, structure=_EIGHT)
    if n <= 1:
        return labels.astype(np.int32), int(n)
    outline = mask & ~ndimage.binary_erosion(mask, structure=_EIGHT, border_value=0)
    rows, cols = np.nonzero(outline)
    points = directions_of(rows, cols)
    root = _join_within(points, labels[rows, cols] - 1, n, chord_of_angle(merge_angle_rad))
    # relabel: groups numbered in order of their first pixel
    flat = np.flatnonzero(mask)
    group = root[labels.ravel()[flat] - 1]
    unique, first = np.unique(group, return_index=True)
    number = np.empty(unique.size, dtype=np.int32)
    number[np.argsort(first)] = np.arange(1, unique.size + 1, dtype=np.int32)
    out = np.zeros(mask.shape, dtype=np.int32)
    out.ravel()[flat] = number[np.searchsorted(unique, group)]
    return out, int(unique.size)


def _join_within(points, groups, n_groups, chord):
    """Root group of each of ``n_groups`` groups after joining every two groups with points
    (N, 3) at most ``chord`` apart; ``groups`` (N,) gives each point's group (0-based)."""
    from scipy.sparse import coo_matrix  # optional wheel (core.optional)
    from scipy.sparse.csgraph import connected_components  # optional wheel (core.optional)
    from scipy.spatial import cKDTree  # optional wheel (core.optional)

    edge = chord / math.sqrt(3.0)        # a cell's diagonal is the chord: its points are linked
    keys = np.floor(points / edge).astype(np.int64)
    low = keys.min(axis=0) - 2
    span = keys.max(axis=0) - low + 3    # room for offsets of +-2 cells without carries
    digits = keys - low
    code = (digits[:, 0] * span[1] + digits[:, 1]) * span[2] + digits[:, 2]
    cells, cell_of = np.unique(code, return_inverse=True)
    cell_of = cell_of.ravel()
    n_cells = cells.size
    # groups sharing a cell are one group: components of the bipartite graph of groups and cells
    graph = coo_matrix((np.ones(groups.size), (groups, n_groups + cell_of)),
                       shape=(n_groups + n_cells,) * 2)
    _, component = connected_components(graph, directed=False)
    cell_component = component[n_groups:]
    # neighbouring cells of different components (points one chord apart are at most two cells
    # apart along each axis); each unordered pair once
    pairs = []
    for offset in itertools.product(range(-2, 3), repeat=3):
        if offset <= (0, 0, 0):
            continue
        target = cells + (offset[0] * span[1] + offset[1]) * span[2] + offset[2]
        at = np.minimum(np.searchsorted(cells, target), n_cells - 1)
        mine = np.flatnonzero(cells[at] == target)
        theirs = at[mine]
        differ = cell_component[mine] != cell_component[theirs]
        pairs.append(np.stack([mine[differ], theirs[differ]], axis=1))
    pairs = np.concatenate(pairs)
    parent = np.arange(component.max() + 1)

    def find(k):
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    if pairs.size:
        order = np.argsort(cell_of, kind="stable")
        starts = np.searchsorted(cell_of[order], np.arange(n_cells + 1))
        trees = {}

        def members(c):
            return points[order[starts[c]:starts[c + 1]]]

        for a, b in pairs.tolist():
            ra, rb = find(cell_component[a]), find(cell_component[b])
            if ra == rb:
                continue
            if starts[a + 1] - starts[a] > starts[b + 1] - starts[b]:
                a, b = b, a                # query the smaller cell against the larger's tree
            if b not in trees:
                trees[b] = cKDTree(members(b))
            near, _ = trees[b].query(members(a), k=1, distance_upper_bound=chord * (1 + 1e-12))
            if np.any(np.isfinite(near)):
                parent[max(ra, rb)] = min(ra, rb)
    root = np.array([find(k) for k in range(parent.size)])
    return root[component[:n_groups]]
