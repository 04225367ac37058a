"""Imageless annual glare: the daylight glare probability of every hour at each view, from the
annual coefficients and a map of what the eye sees of the sky, without a picture per hour.

DGP [1] (``core.glare.indices``)::

    DGP = 5.87e-5 E_v + 9.18e-2 log10(1 + sum_s L_s^2 omega_s / (E_v^1.87 P_s^2)) + 0.16

* E_v [lx], the vertical illuminance at the eye, is a sensor of the annual job at the eye
  facing the line of sight: its sky, direct sun and interreflected sun coefficients give it for
  every hour (``illuminance``), light from every surface included;
* the sources are what the eye sees directly of the sky and the sun, as the two-phase imageless
  methods take them [2]: the front hemisphere is split into ``rings`` x ``sectors`` cells of
  equal solid angle (rings of equal cos(sigma) about the line of sight), and for each cell the
  job's rays give its transmittance T (1 in the open, the glazing's through a window, 0 behind
  anything opaque) and the sky patch its direction falls in. A cell is a source in an hour when
  its luminance T L_patch >= ``threshold_cd_m2`` (evalglare's fixed threshold, -b 2000 [3]),
  adding (T L_patch)^2 omega / P^2 with P the cell's position index (Guth above the line of
  sight, Iwata below: ``core.glare.position``). The sun, when in front of the eye and seen
  through T_sun, adds (T_sun E_n / omega_sun)^2 omega_sun / P_sun^2, with
  omega_sun the 0.533-degree disk's solid angle and T_sun from the direct coefficient of the
  eye's sensor (E_n cos(i) T_sun).

Surfaces seen by the eye are not sources here (their luminance is in E_v, not in the contrast
term): a sunlit floor above the threshold in view is the method's known omission [2].

Of a year [4]: the share of occupied hours with DGP >= 0.35, 0.40 and 0.45 per view, and EN
17037's glare protection class, the highest whose DGP threshold (0.35 high, 0.40 medium, 0.45
minimum) is exceeded in no more than 5 % of the occupied hours.

References
----------
.. [1] J. Wienold, J. Christoffersen, "Evaluation methods and development of a new glare
   prediction model for daylight environments with the use of CCD cameras", Energy and
   Buildings 38(7), 743-757, 2006.
.. [2] N. L. Jones, "Fast climate-based glare analysis and spatial mapping", Proceedings of
   Building Simulation 2019 (dcglare: E_v and direct-view sources from daylight coefficients).
.. [3] J. Wienold, evalglare(1), Radiance 5: -b threshold in cd/m2 when above 100.
.. [4] EN 17037:2018, "Daylight in buildings", CEN, clause 5.5 and Annex C (DGP exceeded in no
   more than 5 % of the occupied time).
"""

import numpy as np

from ..constants import K_LM_PER_W, SUN_ANGULAR_DIAMETER_DEG
from ..errors import SkylightError
from ..glare.indices import DGP_C1, DGP_C2, DGP_C3
from ..glare.position import position_index
from ..sun_path import world_to_site
from . import reinhart

#: Shares reported: DGP at or above these [-].
DGP_LEVELS = (0.35, 0.40, 0.45)
#: EN 17037's glare protection levels, best first: (name, DGP threshold).
EN17037_GLARE_LEVELS = (("high", 0.35), ("medium", 0.40), ("minimum", 0.45))
#: Share of occupied hours the threshold may be exceeded in [-].
EN17037_GLARE_TIME_FRACTION = 0.05
#: evalglare's fixed source threshold [cd/m2].
DEFAULT_THRESHOLD_CD_M2 = 2000.0
#: The sun disk's solid angle [sr].
SUN_SOLID_ANGLE_SR = 2.0 * np.pi * (1.0 - np.cos(np.radians(SUN_ANGULAR_DIAMETER_DEG / 2.0)))
#: Hours per block of the contrast sum (memory: block x cells floats).
_BLOCK = 256


def view_cells(line_of_sight, up, rings=32, sectors=128):
    """The front hemisphere's cells of equal solid angle around a line of sight.

    Rings of equal steps in cos(sigma) and sectors of equal azimuth about the line of sight.

    Parameters
    ----------
    line_of_sight : array_like (3,)
        The view direction (world axes).
    up : array_like (3,)
        Toward the top of the view, not along the line of sight.
    rings, sectors : int
        Cells across the angle from the line of sight and around it.

    Returns
    -------
    directions : ndarray (rings * sectors, 3)
        Unit vectors to the cells' centres.
    solid_angle_sr : ndarray (rings * sectors,)
        Each cell's solid angle, 2 pi / (rings * sectors) [sr].

    Raises
    ------
    SkylightError
        For an up direction along the line of sight.

    Examples
    --------
    >>> import math
    >>> directions, omega = view_cells([0.0, 1.0, 0.0], [0.0, 0.0, 1.0], rings=4, sectors=8)
    >>> directions.shape, round(float(omega.sum()) / math.pi, 12)
    ((32, 3), 2.0)
    """
    v = np.asarray(line_of_sight, dtype=np.float64)
    u = np.asarray(up, dtype=np.float64)
    v = v / np.linalg.norm(v)
    u = u - (u @ v) * v
    if np.linalg.norm(u) < 1e-9:
        raise SkylightError("a view's up direction is along its line of sight; tilt the camera "
                            "or give another up")
    u = u / np.linalg.norm(u)
    side = np.cross(v, u)
    cos_sigma = 1.0 - (np.arange(rings) + 0.5) / rings
    phi = 2.0 * np.pi * (np.arange(sectors) + 0.5) / sectors
    c, p = np.meshgrid(cos_sigma, phi, indexing="ij")
    s = np.sqrt(1.0 - c ** 2)
    directions = (c[..., None] * v + (s * np.cos(p))[..., None] * u
                  + (s * np.sin(p))[..., None] * side).reshape(-1, 3)
    return directions, np.full(len(directions), 2.0 * np.pi / (rings * sectors))


def annual_dgp(ev_lux, sky_luminance_cd_m2, cell_patches, cell_transmittance, cell_solid_angle_sr,
               cell_position_index, sun_normal_lux, sun_transmittance, sun_position_index,
               threshold_cd_m2=DEFAULT_THRESHOLD_CD_M2):
    """DGP of every hour at one view (module docstring).

    Parameters
    ----------
    ev_lux : array (hours,)
        Vertical illuminance at the eye [lx].
    sky_luminance_cd_m2 : array (hours, patches)
        Each Reinhart patch's luminance [cd/m2] (ground included, patch 0).
    cell_patches, cell_transmittance, cell_solid_angle_sr, cell_position_index : array (cells,)
        Each view cell's patch, transmittance [-], solid angle [sr] and position index [-].
    sun_normal_lux, sun_transmittance, sun_position_index : array (hours,)
        The sun's normal illuminance [lx], its transmittance to the eye [-] (0 where it is not
        in front or is hidden) and its position index [-].
    threshold_cd_m2 : float
        Source threshold [cd/m2].

    Returns
    -------
    ndarray (hours,)
        DGP [-], held at 1; hours without light (E_v <= 0) give 0.

    References
    ----------
    .. [1] J. Wienold, J. Christoffersen, Energy and Buildings 38 (2006) 743-757.
    """
    ev = np.asarray(ev_lux, dtype=np.float64)
    sky = np.asarray(sky_luminance_cd_m2, dtype=np.float64)
    seen = np.asarray(cell_transmittance, dtype=np.float64) > 0.0
    patches = np.asarray(cell_patches, dtype=int)[seen]
    t = np.asarray(cell_transmittance, dtype=np.float64)[seen]
    weight = (np.asarray(cell_solid_angle_sr, dtype=np.float64)
              / np.asarray(cell_position_index, dtype=np.float64) ** 2)[seen]
    contrast = np.zeros(len(ev))
    for start in range(0, len(ev), _BLOCK):
        luminance = sky[start:start + _BLOCK][:, patches] * t  # (block, cells) [cd/m2]
        bright = luminance >= threshold_cd_m2
        contrast[start:start + _BLOCK] = np.sum(np.where(bright, luminance ** 2, 0.0) * weight,
                                                axis=1)
    sun_luminance = (np.asarray(sun_transmittance, dtype=np.float64)
                     * np.asarray(sun_normal_lux, dtype=np.float64) / SUN_SOLID_ANGLE_SR)
    sun_term = np.where(sun_luminance >= threshold_cd_m2,
                        sun_luminance ** 2 * SUN_SOLID_ANGLE_SR
                        / np.asarray(sun_position_index, dtype=np.float64) ** 2, 0.0)
    contrast += sun_term
    lit = ev > 0.0
    dgp = np.zeros(len(ev))
    dgp[lit] = (DGP_C1 * ev[lit] + DGP_C2 * np.log10(1.0 + contrast[lit] / ev[lit] ** 1.87)
                + DGP_C3)
    return np.minimum(dgp, 1.0)


def sun_view_terms(sun_directions, direct_coefficient, line_of_sight, up):
    """The sun's transmittance to the eye and position index for each hour with sun.

    ``direct_coefficient`` is the eye sensor's E_n cos(i) T_sun per lx of E_n, so
    T_sun = it / cos(i) in front of the eye (cos(i) > 0.01), else 0.

    Parameters
    ----------
    sun_directions : array_like (hours, 3)
        Unit vectors to the suns (world axes).
    direct_coefficient : array_like (hours,)
        The eye sensor's direct-sun coefficient [lx per lx].
    line_of_sight : array_like (3,)
        The view direction.
    up : array_like (3,)
        Toward the top of the view.

    Returns
    -------
    transmittance : ndarray (hours,)
        T_sun [-], 0..1.
    position_index : ndarray (hours,)
        P [-] (`core.glare.position.position_index`), 1 where the sun is not in front.
    """
    d = np.asarray(sun_directions, dtype=np.float64).reshape(-1, 3)
    v = np.asarray(line_of_sight, dtype=np.float64)
    v = v / np.linalg.norm(v)
    cosine = d @ v
    front = cosine > 0.01
    transmittance = np.where(front, np.asarray(direct_coefficient) / np.where(front, cosine, 1.0),
                             0.0)
    index = np.ones(len(d))
    if front.any():
        index[front] = position_index(d[front], v, _up(v, up))
    return np.clip(transmittance, 0.0, 1.0), index


def _up(v, up):
    u = np.asarray(up, dtype=np.float64)
    u = u - (u @ v) * v
    return u / np.linalg.norm(u)


def cell_terms(cells, line_of_sight, up, mf, north_offset_deg=0.0):
    """Each view cell's sky patch and position index.

    Parameters
    ----------
    cells : ndarray (cells, 3)
        The cells' unit directions in world axes (`view_cells`).
    line_of_sight : array_like (3,)
        The view direction.
    up : array_like (3,)
        Toward the top of the view.
    mf : int
        The Reinhart subdivision.
    north_offset_deg : float
        The angle from the world's +Y to true north, counter-clockwise seen from above [deg];
        the cells are turned back by it to site axes.

    Returns
    -------
    patches : ndarray of int (cells,)
        Reinhart patches (`core.annual.reinhart.patch_of_direction`).
    position_index : ndarray (cells,)
        P [-].
    """
    v = np.asarray(line_of_sight, dtype=np.float64)
    v = v / np.linalg.norm(v)
    patches = reinhart.patch_of_direction(world_to_site(cells, north_offset_deg), mf)
    return patches, position_index(cells, v, _up(v, up))


def glare_summary(dgp, occupied):
    """The shares of the occupied hours at each DGP level, and EN 17037's glare protection class.

    Parameters
    ----------
    dgp : array_like (hours,)
        DGP of every hour [-] (`annual_dgp`).
    occupied : array_like of bool (hours,)
        The occupied hours.

    Returns
    -------
    dict
        ``dgp_0.35_share``, ``dgp_0.40_share``, ``dgp_0.45_share`` [-],
        ``en17037_glare_protection`` (``high``, ``medium``, ``minimum``: the DGP exceeded in no
        more than 5 % of the hours; else ``not met``) and ``dgp_95th_percentile`` [-].

    References
    ----------
    .. [1] EN 17037:2018, "Daylight in buildings", CEN, protection from glare (DGP 0.35, 0.40,
       0.45 exceeded in no more than 5 % of the occupied hours).

    Examples
    --------
    >>> summary = glare_summary([0.30, 0.36, 0.42, 0.50], [True] * 4)
    >>> summary["dgp_0.40_share"], summary["en17037_glare_protection"]
    (0.5, 'not met')
    """
    values = np.asarray(dgp, dtype=np.float64)[np.asarray(occupied, dtype=bool)]
    hours = max(len(values), 1)
    shares = {f"dgp_{level:.2f}_share": float(np.sum(values >= level) / hours)
              for level in DGP_LEVELS}
    level = next((name for name, threshold in EN17037_GLARE_LEVELS
                  if np.sum(values > threshold) / hours <= EN17037_GLARE_TIME_FRACTION),
                 "not met")
    return {**shares, "en17037_glare_protection": level,
            "dgp_95th_percentile": float(np.percentile(values, 95)) if len(values) else 0.0}


def sky_luminance(sky):
    """The sky matrix's patch luminances [cd/m2].

    Parameters
    ----------
    sky : SkyMatrix
        The year's sky vectors (radiance per patch [W/(sr m2)]).

    Returns
    -------
    ndarray (records, patches)
        179 lm/W times the sky vectors [cd/m2].
    """
    return K_LM_PER_W * np.asarray(sky.sky, dtype=np.float64)
