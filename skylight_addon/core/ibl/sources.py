"""Concentrated sources pulled out of a fisheye picture, like Radiance's mksource, but exact.

1. Threshold: by default the luminance above which the brightest pixels fill the top 2 percent
   of the environment's solid angle (4 pi sr, mksource's default; directions the picture does not
   cover count at the fill luminance), or a luminance given in cd/m2.
2. Over-threshold pixels are grouped greedily: the brightest unassigned pixel seeds a source,
   which takes every unassigned over-threshold pixel within half the maximum angular diameter of
   its luminance-weighted centroid (5 degrees by default, as in the seed paper; mksource's own
   default is 15), so no source is wider than that diameter.
3. The texture keeps the threshold (or the source's local background, if lower) in each source
   pixel, with the pixel's colour; the rest becomes the lamp. With m_i the exact direction moment
   of pixel i (its integral of the unit direction, ``FisheyeModel.geometry``) and Y_i the excess
   luminance, the lamp's vector V = K sum_i Y_i m_i gives direction V/|V| (the luminance-weighted
   centroid) and normal illuminance |V|, so the lamp's illuminance on any sensor in front of it
   equals the excess's exactly: texture plus lamps conserve the picture's illuminance.
4. The lamp's angular diameter is that of the uniform disk as concentrated as the excess: with
   S = K sum_i Y_i omega_i, |V| / S is the flux-weighted mean cosine from the centroid, which for
   a uniform disk of half-angle a is (1 + cos a) / 2, so cos a = 2 |V| / S - 1. A clear sky's sun
   group holds the 0.5 degree sun and up to 5 degrees of circumsolar sky above the threshold;
   the group's solid angle (``diameter_deg``) would make a 5 degree lamp that blurs the sun
   patches (-4 % on the sample office's workplane), the moment rule gives about the sun's own.

References
----------
1. Radiance ``mksource(1)`` manual page (percentile, maximum source diameter).
2. M. Inanici, LEUKOS 7 (2010) 69-84, section 3.1 (top 2 percentile, 5 degree sources).
"""

import math
from dataclasses import dataclass, field

import numpy as np

from ..constants import K_LM_PER_W
from ..equirect import angles_from_direction
from ..errors import SkylightError
from ..fisheye import default_normal
from ..limits import require_between, require_number, require_positive
from ..optional import require
from ..photometry import relative_luminance
from ..world import SunLamp

#: mksource's default share of the environment's solid angle taken as sources.
DEFAULT_PERCENTILE = 0.02
#: The seed paper's largest source [degrees] (mksource's own default: 15).
DEFAULT_MAX_DIAMETER_DEG = 5.0
#: Sources below this share of the picture's illuminance stay in the texture: the top 2 % of a
#: clear sky otherwise makes dozens of lamps of about 0.02 % each, which change the result by
#: about 0.01 % and make renders several times slower and noisier.
DEFAULT_MIN_SHARE = 0.001


@dataclass
class Source:
    """One extracted concentrated source."""

    direction: np.ndarray
    normal_illuminance_lux: float
    solid_angle_sr: float
    color: tuple
    pixels: int
    peak_luminance_cd_m2: float
    kept_luminance_cd_m2: float
    share_of_illuminance: float = 0.0
    mask_index: int = 0
    lamp_diameter_deg: float = None

    @property
    def diameter_deg(self):
        """Angular diameter of a disk of the source's solid angle [degrees]."""
        return math.degrees(2.0 * math.acos(max(-1.0, 1.0 - self.solid_angle_sr / (2 * math.pi))))

    def lamp(self, name):
        """The source as a SunLamp (strength = normal irradiance E_n / K; diameter: the
        moment rule of the module docstring, the solid angle's when not known)."""
        diameter = self.diameter_deg if self.lamp_diameter_deg is None else self.lamp_diameter_deg
        return SunLamp(name, np.asarray(self.direction, dtype=np.float64),
                       float(self.normal_illuminance_lux),
                       angular_diameter_deg=float(diameter), color=tuple(self.color))

    def as_dict(self):
        zen, az = angles_from_direction(self.direction)
        return {"zenith_deg": round(float(zen), 6), "azimuth_deg": round(float(az), 6),
                "direction": [round(float(v), 9) for v in self.direction],
                "solid_angle_sr": float(self.solid_angle_sr),
                "diameter_deg": float(self.diameter_deg),
                "lamp_diameter_deg": float(self.lamp_diameter_deg if self.lamp_diameter_deg
                                           is not None else self.diameter_deg),
                "normal_illuminance_lux": float(self.normal_illuminance_lux),
                "share_of_image_illuminance": float(self.share_of_illuminance),
                "pixels": int(self.pixels), "color": [float(c) for c in self.color],
                "peak_luminance_cd_m2": float(self.peak_luminance_cd_m2),
                "kept_luminance_cd_m2": float(self.kept_luminance_cd_m2)}


@dataclass
class Extraction:
    """Result of ``extract_sources``: the residual picture, the sources and the threshold."""

    residual: np.ndarray
    sources: list
    threshold_cd_m2: float
    image_illuminance_lux: float
    labels: np.ndarray = None
    settings: dict = field(default_factory=dict)

    def lamps(self, prefix="source"):
        return [s.lamp(f"{prefix} {i + 1}") for i, s in enumerate(self.sources)]


def percentile_threshold(lum_cd_m2, omega_sr, fraction=DEFAULT_PERCENTILE,
                         fill_luminance_cd_m2=0.0, total_sr=4 * math.pi):
    """Luminance above which the brightest pixels fill ``fraction`` of ``total_sr`` [cd/m2].

    Directions outside the picture (``total_sr`` minus the pixels' solid angle) count at
    ``fill_luminance_cd_m2``. Exact: the brightest pixels are partitioned out (O(n)) and only
    they are sorted.

    Parameters
    ----------
    lum_cd_m2 : array_like
        The pixels' luminance [cd/m2].
    omega_sr : array_like
        Their solid angles [sr]; pixels of 0 sr are left out.
    fraction : float
        The share of ``total_sr`` the brightest directions fill, in (0, 1).
    fill_luminance_cd_m2 : float
        Luminance of the directions the picture does not cover [cd/m2].
    total_sr : float
        The whole environment [sr].

    Returns
    -------
    float
        The threshold [cd/m2]; infinity for a black picture.

    Raises
    ------
    SkylightError
        For a fraction outside (0, 1).

    Examples
    --------
    Two pixels of 1 sr at 5000 and 100 cd/m2 and the rest of the sphere at 10 cd/m2: 1 sr
    (8 % of 4 pi) is filled at 5000 cd/m2:

    >>> percentile_threshold([5000.0, 100.0], [1.0, 1.0], 0.05, fill_luminance_cd_m2=10.0)
    5000.0
    """
    fraction = require_between(fraction, "the source percentile", 0.0, 1.0)
    lum = np.asarray(lum_cd_m2, dtype=np.float64).ravel()
    om = np.asarray(omega_sr, dtype=np.float64).ravel()
    keep = om > 0
    lum, om = lum[keep], om[keep]
    if lum.size == 0 or not lum.max() > 0:
        return float("inf")
    target = float(fraction) * total_sr
    fill_sr = max(0.0, total_sr - float(om.sum()))
    if fill_luminance_cd_m2 > 0 and fill_sr > 0:
        lum = np.append(lum, float(fill_luminance_cd_m2))
        om = np.append(om, fill_sr)
    k = min(lum.size, int(1.5 * target / float(np.median(om))) + 16)
    while True:
        top = np.argpartition(-lum, k - 1)[:k] if k < lum.size else np.arange(lum.size)
        order = top[np.argsort(-lum[top], kind="stable")]
        cum = np.cumsum(om[order])
        if cum[-1] >= target or k >= lum.size:
            break
        k = min(lum.size, 4 * k)
    i = int(np.searchsorted(cum, target))
    return float(lum[order[min(i, order.size - 1)]])


def extract_sources(model, rgb, threshold_cd_m2=None, percentile=DEFAULT_PERCENTILE,
                    max_diameter_deg=DEFAULT_MAX_DIAMETER_DEG, fill_luminance_cd_m2=0.0,
                    keep="threshold", normal=None, min_share=DEFAULT_MIN_SHARE):
    """Pull concentrated sources out of a fisheye picture (module docstring).

    Parameters
    ----------
    model : FisheyeModel
        The picture's lens geometry.
    rgb : ndarray (H, W, 3)
        Scene-linear radiance L / K [W/(sr m2)].
    threshold_cd_m2 : float, optional
        Source threshold luminance [cd/m2]; default: the ``percentile`` rule.
    percentile : float
        Share of the environment (4 pi sr) above the threshold (0.02).
    max_diameter_deg : float
        Largest source [degrees].
    fill_luminance_cd_m2 : float
        Luminance of the directions the picture does not cover (for the percentile).
    keep : {'threshold', 'background'}
        What the texture keeps in source pixels: the threshold, or the median luminance of the
        under-threshold pixels around the source when that is lower.
    normal : (3,), optional
        Sensor normal for ``share_of_illuminance`` (default: zenith for a sky dome, else axis).
    min_share : float
        Sources whose share of the picture's illuminance is below this stay in the texture.

    Returns
    -------
    Extraction
        The sources (direction, solid angle [sr], luminance [cd/m2], share of the picture's
        illuminance), the threshold [cd/m2], the picture's illuminance [lx] and the texture
        with the sources taken out.

    Raises
    ------
    SkylightError
        For an option out of range, an unknown ``keep``, or no scipy.
    """
    max_diameter_deg = require_positive(max_diameter_deg, "maximum source diameter [deg]",
                                       high=360.0)
    min_share = require_number(min_share, "minimum share of a source", 0.0, 1.0)
    if threshold_cd_m2 is not None:
        threshold_cd_m2 = require_positive(threshold_cd_m2, "source threshold [cd/m2]")
    if keep not in ("threshold", "background"):
        raise SkylightError(f"keep must be 'threshold' or 'background', got {keep!r}")
    omega, moment = model.geometry()
    y = relative_luminance(rgb)
    lum = K_LM_PER_W * y
    valid = omega > 0
    if threshold_cd_m2 is None:
        threshold = percentile_threshold(np.where(valid, lum, 0), omega, percentile,
                                         fill_luminance_cd_m2)
    else:
        threshold = threshold_cd_m2  # checked above
    n = default_normal(model) if normal is None else np.asarray(normal, dtype=np.float64)
    e_image = K_LM_PER_W * float(np.sum(y * np.clip(moment @ n, 0, None)))
    over = valid & (lum > threshold)
    labels = np.zeros(y.shape, dtype=np.int32)
    residual = np.array(rgb, dtype=np.float32, copy=True)
    sources = []
    idx = np.flatnonzero(over.ravel())
    if idx.size:
        flat_rgb = residual.reshape(-1, 3)
        background = valid & ~over
        found = []
        for members in _clusters(moment.reshape(-1, 3)[idx], lum.ravel()[idx], threshold,
                                 max_diameter_deg):
            pix = idx[members]
            keep_cd = threshold
            if keep == "background":
                keep_cd = min(threshold, _surround_background(lum, background, pix))
            measured = _measured_source(pix, flat_rgb, y, lum, (omega, moment), keep_cd, n,
                                        e_image)
            if measured is None or measured[0].share_of_illuminance < min_share:
                continue            # too weak to be worth a lamp: stays in the texture
            src, ratio = measured
            flat_rgb[pix] = flat_rgb[pix] * ratio[:, None]
            found.append((src, pix))
        sources = _numbered(found, labels)
    return Extraction(residual=residual.astype(np.float32), sources=sources,
                      threshold_cd_m2=float(threshold), image_illuminance_lux=e_image,
                      labels=labels,
                      settings={"threshold_cd_m2": float(threshold),
                                "threshold_rule": ("given" if threshold_cd_m2 is not None else
                                                   f"top {percentile * 100:g} % of 4 pi sr"),
                                "max_diameter_deg": float(max_diameter_deg), "keep": keep})


def _clusters(moments, lum_over, threshold, max_diameter_deg):
    """The over-threshold pixels grouped into sources: index arrays into ``moments`` (n, 3)
    (the pixels' direction moments) and ``lum_over`` (n,) [cd/m2].

    Greedy, brightest pixel first: a seed's group is the unassigned pixels within half the
    largest diameter of a centre that moves to their excess-weighted mean direction (three
    steps at most), then cut to that diameter around the final centre.
    """
    require("scipy", "Source extraction")
    from scipy.spatial import cKDTree  # optional wheel (core.optional)

    dirs = moments / np.linalg.norm(moments, axis=1, keepdims=True)
    tree = cKDTree(dirs)
    radius = math.radians(max_diameter_deg) / 2
    chord = 2 * math.sin(radius / 2)
    assigned = np.full(lum_over.size, -1, dtype=np.int64)
    excess_w = lum_over - threshold
    groups = []
    for seed in np.argsort(-lum_over, kind="stable"):
        if assigned[seed] >= 0:
            continue
        centre, members = dirs[seed], None
        for _ in range(3):
            cand = np.asarray(tree.query_ball_point(centre, chord), dtype=np.int64)
            cand = cand[assigned[cand] < 0]
            if cand.size == 0:
                break
            members = cand
            c = (excess_w[cand, None] * moments[cand]).sum(axis=0)
            new_centre = c / np.linalg.norm(c)
            converged = np.dot(new_centre, centre) > math.cos(1e-6)
            centre = new_centre
            if converged:
                break
        members = np.array([seed]) if members is None else np.union1d(members, [seed])
        # keep the diameter bound around the final centre
        ang_ok = dirs[members] @ centre >= math.cos(radius) - 1e-12
        members = members[ang_ok | (members == seed)]
        assigned[members] = len(groups)
        groups.append(members)
    return groups


def _measured_source(pix, flat_rgb, y, lum, geometry, keep_cd, n, e_image):
    """The ``Source`` of the pixels ``pix`` (flat indices) with ``keep_cd`` [cd/m2] left in
    the texture, and each pixel's kept ratio [0..1]; None when what is taken out has no
    illuminance. ``geometry`` is the picture's (solid angles [sr], direction moments)."""
    omega, moment = geometry
    flat_y = y.ravel()
    ratio = np.clip((keep_cd / K_LM_PER_W) / flat_y[pix], 0.0, 1.0)
    ex_rgb = flat_rgb[pix] * (1.0 - ratio)[:, None]
    ex_y = flat_y[pix] * (1.0 - ratio)
    vec = K_LM_PER_W * (ex_y[:, None] * moment.reshape(-1, 3)[pix]).sum(axis=0)
    e_n = float(np.linalg.norm(vec))
    if not e_n > 0:
        return None
    direction = vec / e_n
    om = omega.ravel()[pix]
    intensity = K_LM_PER_W * float(np.sum(ex_y * om))    # S [lx], >= |V|
    cos_half = min(1.0, max(-1.0, 2.0 * e_n / intensity - 1.0))
    col = (ex_rgb * om[:, None]).sum(axis=0)
    col_y = float(relative_luminance(col))
    color = tuple((col / col_y).tolist()) if col_y > 0 else (1.0, 1.0, 1.0)
    share = e_n * max(0.0, float(direction @ n)) / e_image if e_image > 0 else 0.0
    src = Source(direction=direction, normal_illuminance_lux=e_n,
                 solid_angle_sr=float(om.sum()), color=color, pixels=int(pix.size),
                 peak_luminance_cd_m2=float(lum.ravel()[pix].max()),
                 kept_luminance_cd_m2=float(keep_cd), share_of_illuminance=share,
                 lamp_diameter_deg=math.degrees(2.0 * math.acos(cos_half)))
    return src, ratio


def _numbered(found, labels):
    """The sources of ``found`` ((Source, flat pixels) pairs), brightest first, numbered from 1
    in their ``mask_index`` and in ``labels`` (H, W) at their pixels."""
    found = sorted(found, key=lambda t: -t[0].normal_illuminance_lux)
    sources = []
    for k, (src, pix) in enumerate(found):
        src.mask_index = k + 1
        labels.ravel()[pix] = k + 1
        sources.append(src)
    return sources


def _surround_background(lum, candidates, pix):
    """Median luminance [cd/m2] of the ``candidates`` pixels (inside the circle, under the
    threshold) in the source's bounding box widened by 2 % of the picture (3 pixels at least)."""
    h, w = lum.shape
    rows, cols = np.divmod(pix, w)
    pad = max(3, int(0.02 * max(h, w)))
    r0, r1 = max(rows.min() - pad, 0), min(rows.max() + pad + 1, h)
    c0, c1 = max(cols.min() - pad, 0), min(cols.max() + pad + 1, w)
    window = candidates[r0:r1, c0:c1]
    vals = lum[r0:r1, c0:c1][window]
    return float(np.median(vals)) if vals.size else float("inf")
