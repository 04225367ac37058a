"""Light portals for a building's glazing: a portal per pane, or many panes merged into few, none
left out.

A portal is a rectangle through which Cycles aims the shadow rays of the sky. A portal per pane
samples the sky best (none of its rays is aimed at a mullion), but each one costs every light
sample a little, in every bake. So each pane is its own portal up to ``MAX_PORTALS`` panes (and
while none is under ``MIN_PORTAL_AREA_M2``); a facade of more panes gets few portals: the panes
are grouped by plane (normals within ``PLANE_ANGLE_DEG``, offsets within ``PLANE_OFFSET_M``),
the panes of a plane that touch or lie within ``GAP_M`` of each other are joined, and each group
becomes the rectangle that bounds it in its plane. Where that still leaves more than
``MAX_PORTALS`` rectangles, each plane becomes one rectangle; more planes than that keep one
each (no window is left without a portal), and the plan says so. Measured in a room lit through
a grid of panes (benchmarks/bench_window_portals.py, docs/window-portals.md): a portal per pane
reaches 2 % 3.4 times sooner than one portal over 20 or 64 panes, though its light samples cost
1.4 and 2.2 times as much; that cost, paid by every sample of every bake, keeps growing with
the panes, hence the merging beyond 64. A portal over a mullion or a pier between panes changes nothing but time:
Cycles weighs the portal's samples against the BSDF's by multiple importance sampling, so the
light arriving is the same with or without it (the sensors' bake, ``blender.bake_portals``).

A rectangle is (centre (3,), u (3,), v (3,), normal (3,), width, height) in metres, u and v the
unit axes of its sides in its plane, width along u and height along v.
"""

import math

import numpy as np

#: Most portal rectangles: panes each their own up to this, merged beyond (module doc; each is
#: two lamps, one facing each way).
MAX_PORTALS = 64
#: Panes whose normals differ by less than this share a plane [deg] ...
PLANE_ANGLE_DEG = 2.0
#: ... when their planes are also this close [m].
PLANE_OFFSET_M = 0.05
#: Panes of one plane this close to each other are one portal [m] (a mullion, a frame).
GAP_M = 0.3
#: Most panes of one plane joined pair by pair (more: the plane is one portal).
MAX_PAIRED_BOXES = 2000
#: Smallest portal kept [m2].
MIN_PORTAL_AREA_M2 = 0.05


def _plane_groups(rectangles):
    """Indices of the rectangles in each plane (module doc), the first one's normal leading."""
    cos_limit = math.cos(math.radians(PLANE_ANGLE_DEG))
    groups = []
    for i, (centre, _, _, normal, _, _) in enumerate(rectangles):
        for group in groups:
            lead_centre, lead_normal = rectangles[group[0]][0], rectangles[group[0]][3]
            if (abs(float(normal @ lead_normal)) >= cos_limit
                    and abs(float((centre - lead_centre) @ lead_normal)) <= PLANE_OFFSET_M):
                group.append(i)
                break
        else:
            groups.append([i])
    return groups


def _corners(rectangle):
    centre, u, v, _, width, height = rectangle
    return np.array([centre + su * 0.5 * width * u + sv * 0.5 * height * v
                     for su in (-1, 1) for sv in (-1, 1)])


def _boxes(rectangles, members, origin, u, v):
    """Each member's bounding box (a0, a1, b0, b1) [m] along the plane's axes u and v."""
    boxes = []
    for i in members:
        rel = _corners(rectangles[i]) - origin
        a, b = rel @ u, rel @ v
        boxes.append([a.min(), a.max(), b.min(), b.max()])
    return np.array(boxes)


def _join_touching(boxes, gap):
    """Boxes (a0, a1, b0, b1) that overlap when grown by ``gap`` joined into their bounding
    boxes, until no two of the results do; a plane of more than ``MAX_PAIRED_BOXES`` boxes
    becomes one box (a curtain wall of many faces is one facade)."""
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    if len(boxes) > MAX_PAIRED_BOXES or math.isinf(gap):
        return [[boxes[:, 0].min(), boxes[:, 1].max(), boxes[:, 2].min(), boxes[:, 3].max()]]
    while len(boxes) > 1:
        a0, a1, b0, b1 = (boxes[:, k] for k in range(4))
        touch = ((a0[:, None] - gap <= a1[None, :]) & (a0[None, :] - gap <= a1[:, None])
                 & (b0[:, None] - gap <= b1[None, :]) & (b0[None, :] - gap <= b1[:, None]))
        labels = np.arange(len(boxes))
        while True:  # each box takes the smallest label it touches, until none changes
            joined = np.where(touch, labels[None, :], len(boxes)).min(axis=1)
            if np.array_equal(joined, labels):
                break
            labels = joined
        groups = np.unique(labels)
        if len(groups) == len(boxes):
            break
        boxes = np.array([[boxes[labels == g, 0].min(), boxes[labels == g, 1].max(),
                           boxes[labels == g, 2].min(), boxes[labels == g, 3].max()]
                          for g in groups])
    return boxes.tolist()


def _rectangle(box, origin, u, v, normal):
    a0, a1, b0, b1 = box
    centre = origin + u * 0.5 * (a0 + a1) + v * 0.5 * (b0 + b1)
    return centre, u, v, normal, float(a1 - a0), float(b1 - b0)


def plan_portals(rectangles, max_portals=MAX_PORTALS, gap_m=GAP_M):
    """Few portal rectangles covering every glazing rectangle (module doc).

    Parameters
    ----------
    rectangles : list of tuple
        The glazing faces' bounding rectangles (module doc) [m].
    max_portals : int
        Most rectangles: each pane its own up to this, adjacent panes merged beyond, each
        plane merged into one where that still leaves more.
    gap_m : float
        Panes of a plane this close are joined [m].

    Returns
    -------
    portals : list of tuple
        The portal rectangles [m].
    report : dict
        ``glazing_faces``, ``planes``, ``portals`` (rectangles), ``portal_lamps`` (two each),
        ``merge`` ("none", "adjacent panes", "whole planes"), ``dropped_small`` (portals under
        ``MIN_PORTAL_AREA_M2``, with their area [m2]) and ``text``, one sentence.
    """
    groups = _plane_groups(rectangles)
    planes = []
    for members in groups:
        origin, u, v, normal = (np.asarray(x, dtype=np.float64)
                                for x in rectangles[members[0]][:4])
        planes.append((origin, u, v, normal, _boxes(rectangles, members, origin, u, v)))
    small = any(r[4] * r[5] < MIN_PORTAL_AREA_M2 for r in rectangles)
    if len(rectangles) <= max_portals and not small:
        merge, portals = "none", list(rectangles)
    else:
        merge = "adjacent panes"
        boxes = [_join_touching(p[4], gap_m) for p in planes]
        if sum(len(b) for b in boxes) > max_portals:
            merge = "whole planes"
            boxes = [_join_touching(p[4], math.inf) for p in planes]
        portals = [_rectangle(box, *plane[:4]) for plane, group in zip(planes, boxes)
                   for box in group]
    small = [p for p in portals if p[4] * p[5] < MIN_PORTAL_AREA_M2]
    portals = [p for p in portals if p[4] * p[5] >= MIN_PORTAL_AREA_M2]
    report = {"glazing_faces": len(rectangles), "planes": len(groups),
              "portals": len(portals), "portal_lamps": 2 * len(portals), "merge": merge,
              "dropped_small": {"count": len(small),
                                "area_m2": float(sum(p[4] * p[5] for p in small))}}
    report["text"] = _text(report, max_portals)
    return portals, report


def _text(report, max_portals):
    faces, portals = report["glazing_faces"], report["portals"]
    if faces == 0:
        return "no glazing: no window portals"
    text = (f"window portals: {faces} glazing face{'s' if faces != 1 else ''} in "
            f"{report['planes']} plane{'s' if report['planes'] != 1 else ''} -> {portals} "
            f"portal{'s' if portals != 1 else ''} ({2 * portals} lamps)")
    text += {"none": ", one per pane", "adjacent panes": ", adjacent panes merged",
             "whole planes": ", each plane's panes merged into one"}[report["merge"]]
    if portals > max_portals:
        text += f"; more than {max_portals}, so each light sample costs a little more"
    dropped = report["dropped_small"]
    if dropped["count"]:
        text += (f"; {dropped['count']} portal{'s' if dropped['count'] != 1 else ''} under "
                 f"{MIN_PORTAL_AREA_M2:g} m2 ({dropped['area_m2']:.3f} m2 in all) left out")
    return text
