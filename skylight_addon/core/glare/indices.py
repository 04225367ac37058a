"""Glare indices from the glare sources and the illuminance at the eye.

Every function takes the sources as arrays (one entry per source): luminance L_s [cd/m2], solid
angle omega_s [sr] and position index P_s [-] (``core.glare.position``). With no source the sums
are empty: DGP and DGPs keep their illuminance term; the logarithmic indices (DGI, UGR, CGI)
would be minus infinity and are returned as 0 and VCP as 100, as evalglare reports them [9].

References
----------
1. J. Wienold, J. Christoffersen, "Evaluation methods and development of a new glare prediction
   model for daylight environments with the use of CCD cameras", Energy and Buildings 38 (2006)
   743-757 (DGP).
2. J. Wienold, "Dynamic simulation of blind control strategies for visual comfort and energy
   balance analysis", Proc. Building Simulation 2007, Beijing, 1197-1204 (DGPs).
3. R. G. Hopkinson, "Glare from daylighting in buildings", Applied Ergonomics 3 (1972) 206-215;
   P. Chauvel, J. B. Collins, R. Dogniaux, J. Longmore, "Glare from windows: current views of
   the problem", Lighting Res. Technol. 14 (1982) 31-46 (DGI).
4. CIE 117-1995, "Discomfort glare in interior lighting", Commission Internationale de
   l'Eclairage, Vienna (UGR).
5. H. D. Einhorn, "Discomfort glare: a formula to bridge differences", Lighting Res. Technol. 11
   (1979) 90-94; CIE 55-1983 (CGI).
6. S. K. Guth, "A method for the evaluation of discomfort glare", Illuminating Engineering 58
   (1963) 351-364 (DGR and VCP).
7. IES Lighting Handbook, Reference Volume (1984), section 9 (VCP from DGR through the normal
   distribution).
8. J. Wienold, "Daylight glare in offices", PhD thesis, Fraunhofer ISE (2009) (the indices on
   fisheye pictures, background luminance (E_v - E_dir) / pi).
9. J. Wienold, evalglare (Radiance ``src/util/evalglare.c``), version 3.
"""

import math

import numpy as np

#: DGP coefficients of Wienold and Christoffersen [1]: c1 [1/lx], c2 [-], c3 [-], and the
#: exponents of L_s (a1), omega_s (a2), E_v (a3), P (a4).
DGP_C1, DGP_C2, DGP_C3 = 5.87e-5, 9.18e-2, 0.16
DGP_A1, DGP_A2, DGP_A3, DGP_A4 = 2.0, 1.0, 1.87, 2.0


def _arrays(luminance_cd_m2, solid_angle_sr, position_index):
    return (np.asarray(luminance_cd_m2, dtype=np.float64).reshape(-1),
            np.asarray(solid_angle_sr, dtype=np.float64).reshape(-1),
            np.asarray(position_index, dtype=np.float64).reshape(-1))


def dgp(ev_lux, luminance_cd_m2, solid_angle_sr, position_index):
    """Daylight glare probability of Wienold and Christoffersen [1]_.

    ::

        DGP = 5.87e-5 E_v + 9.18e-2 log10(1 + sum(L_s^2 omega_s / (E_v^1.87 P^2))) + 0.16

    Parameters
    ----------
    ev_lux : float
        Vertical illuminance at the eye E_v [lx], > 0.
    luminance_cd_m2, solid_angle_sr, position_index : array_like (n,)
        The sources' L_s [cd/m2], omega_s [sr] and P [-].

    Returns
    -------
    float
        DGP in [0, 1] (values above 1 are held at 1) [-]; below 0.35 imperceptible, 0.35-0.40
        perceptible, 0.40-0.45 disturbing, above 0.45 intolerable glare [2]_.

    References
    ----------
    .. [1] J. Wienold, J. Christoffersen, Energy and Buildings 38 (2006) 743-757.
    .. [2] J. Wienold, "Daylight glare in offices", PhD thesis, Fraunhofer ISE, 2009.

    Examples
    --------
    Without a source only the illuminance term is left, 5.87e-5 E_v + 0.16:

    >>> round(dgp(2000.0, [], [], []), 4)
    0.2774
    """
    lum, omega, p = _arrays(luminance_cd_m2, solid_angle_sr, position_index)
    ev = float(ev_lux)
    total = float(np.sum(lum ** DGP_A1 * omega ** DGP_A2 / p ** DGP_A4)) / ev ** DGP_A3
    return min(1.0, DGP_C1 * ev + DGP_C2 * math.log10(1.0 + total) + DGP_C3)


#: The DGP classes' upper bounds [-] and names (Wienold 2009, as ``dgp``'s docstring gives).
DGP_CLASSES = ((0.35, "imperceptible"), (0.40, "perceptible"), (0.45, "disturbing"),
               (float("inf"), "intolerable"))


def dgp_class(value):
    """The name of the DGP class a value falls in.

    Parameters
    ----------
    value : float
        DGP [-].

    Returns
    -------
    str
        ``imperceptible`` (< 0.35), ``perceptible`` (< 0.40), ``disturbing`` (< 0.45) or
        ``intolerable`` [1]_.

    References
    ----------
    .. [1] J. Wienold, "Daylight glare in offices", PhD thesis, Fraunhofer ISE, 2009.

    Examples
    --------
    >>> dgp_class(0.34), dgp_class(0.35), dgp_class(0.5)
    ('imperceptible', 'perceptible', 'intolerable')
    """
    return next(name for bound, name in DGP_CLASSES if value < bound)


def dgp_simplified(ev_lux):
    """Simplified daylight glare probability, DGPs = 6.22e-5 E_v + 0.184 [-].

    Valid without direct sun or specular reflections in view (it has no source term).

    Parameters
    ----------
    ev_lux : float
        Vertical illuminance at the eye E_v [lx].

    Returns
    -------
    float
        DGPs [-], held at 1 at most.

    References
    ----------
    .. [1] J. Wienold, "Dynamic simulation of blind control strategies for visual comfort and
       energy balance analysis", Proc. Building Simulation 2007, Beijing, 1197-1204.

    Examples
    --------
    >>> round(dgp_simplified(2000.0), 4)
    0.3084
    """
    return min(1.0, 6.22e-5 * float(ev_lux) + 0.184)


def dgi(luminance_cd_m2, solid_angle_sr, position_index, background_cd_m2):
    """Daylight glare index (Hopkinson, Cornell formula).

    ::

        DGI = 10 log10 sum(0.478 L_s^1.6 Omega_s^0.8 / (L_b + 0.07 omega_s^0.5 L_s))

    with Omega_s = omega_s / P^2 the solid angle modified for position.

    Parameters
    ----------
    luminance_cd_m2, solid_angle_sr, position_index : array_like (n,)
        The sources' L_s [cd/m2], omega_s [sr] and P [-].
    background_cd_m2 : float
        Background luminance L_b [cd/m2].

    Returns
    -------
    float
        DGI [-]; 0 with no source.

    References
    ----------
    .. [1] R. G. Hopkinson, "Glare from daylighting in buildings", Applied Ergonomics 3 (1972)
       206-215; P. Chauvel et al., Lighting Res. Technol. 14 (1982) 31-46.
    """
    lum, omega, p = _arrays(luminance_cd_m2, solid_angle_sr, position_index)
    if lum.size == 0:
        return 0.0
    modified = omega / p ** 2
    g = 0.478 * lum ** 1.6 * modified ** 0.8 / (background_cd_m2 + 0.07 * np.sqrt(omega) * lum)
    return 10.0 * math.log10(float(np.sum(g)))


def ugr(luminance_cd_m2, solid_angle_sr, position_index, background_cd_m2):
    """Unified glare rating of CIE 117.

    ::

        UGR = 8 log10(0.25 / L_b sum(L_s^2 omega_s / P^2))

    Parameters
    ----------
    luminance_cd_m2, solid_angle_sr, position_index : array_like (n,)
        The sources' L_s [cd/m2], omega_s [sr] and P [-].
    background_cd_m2 : float
        Background luminance L_b [cd/m2] (the indirect vertical illuminance at the eye / pi).

    Returns
    -------
    float
        UGR [-]; 0 with no source. 10 is imperceptible, 19 the usual limit for offices, 28
        intolerable.

    References
    ----------
    .. [1] CIE 117-1995, "Discomfort glare in interior lighting", CIE, Vienna.

    Examples
    --------
    One source of 10 000 cd/m2 and 1 msr on the line of sight (P = 1) against 100 cd/m2:
    8 log10(0.25 / 100 x 10^8 x 10^-3) = 8 log10(250).

    >>> round(ugr([1e4], [1e-3], [1.0], 100.0), 2)
    19.18
    """
    lum, omega, p = _arrays(luminance_cd_m2, solid_angle_sr, position_index)
    if lum.size == 0:
        return 0.0
    total = float(np.sum(lum ** 2 * omega / p ** 2))
    return 8.0 * math.log10(0.25 / background_cd_m2 * total)


def cgi(luminance_cd_m2, solid_angle_sr, position_index, ev_lux, ev_direct_lux):
    """CIE glare index (Einhorn).

    ::

        CGI = 8 log10(2 (1 + E_d / 500) / (E_d + E_i) sum(L_s^2 omega_s / P^2))

    Parameters
    ----------
    luminance_cd_m2, solid_angle_sr, position_index : array_like (n,)
        The sources' L_s [cd/m2], omega_s [sr] and P [-].
    ev_lux : float
        The whole vertical illuminance at the eye E_v = E_d + E_i [lx].
    ev_direct_lux : float
        The direct vertical illuminance at the eye from the sources E_d [lx].

    Returns
    -------
    float
        CGI [-]; 0 with no source.

    References
    ----------
    .. [1] H. D. Einhorn, "Discomfort glare: a formula to bridge differences", Lighting Res.
       Technol. 11 (1979) 90-94; CIE 55-1983.
    """
    lum, omega, p = _arrays(luminance_cd_m2, solid_angle_sr, position_index)
    if lum.size == 0:
        return 0.0
    total = float(np.sum(lum ** 2 * omega / p ** 2))
    return 8.0 * math.log10(2.0 * (1.0 + ev_direct_lux / 500.0) / ev_lux * total)


def dgr(luminance_cd_m2, solid_angle_sr, position_index, mean_luminance_cd_m2):
    """Discomfort glare rating (Guth).

    ::

        DGR = (sum M_s)^(n^-0.0914),  M_s = 0.5 L_s Q_s / (P F^0.44),
        Q_s = 20.4 omega_s + 1.52 omega_s^0.2 - 0.075

    Parameters
    ----------
    luminance_cd_m2, solid_angle_sr, position_index : array_like (n,)
        The sources' L_s [cd/m2], omega_s [sr] and P [-].
    mean_luminance_cd_m2 : float
        The mean luminance of the whole field of view F [cd/m2].

    Returns
    -------
    float
        DGR [-]; 0 with no source.

    References
    ----------
    .. [1] S. K. Guth, "A method for the evaluation of discomfort glare", Illuminating Engineering
       58 (1963) 351-364.
    """
    lum, omega, p = _arrays(luminance_cd_m2, solid_angle_sr, position_index)
    if lum.size == 0:
        return 0.0
    q = 20.4 * omega + 1.52 * omega ** 0.2 - 0.075
    m = 0.5 * lum * q / (p * mean_luminance_cd_m2 ** 0.44)
    return float(np.sum(m)) ** (lum.size ** -0.0914)


def vcp(luminance_cd_m2, solid_angle_sr, position_index, mean_luminance_cd_m2):
    """Visual comfort probability: the share of observers in comfort [%].

    ::

        VCP = 50 erf((6.374 - 1.3227 ln DGR) / sqrt(2)) + 50

    held at 100 for DGR < 20 and at 0 for DGR > 750 (the range of the data).

    Parameters
    ----------
    luminance_cd_m2, solid_angle_sr, position_index : array_like (n,)
        The sources' L_s [cd/m2], omega_s [sr] and P [-].
    mean_luminance_cd_m2 : float
        The mean luminance of the whole field of view F [cd/m2] (`dgr`).

    Returns
    -------
    float
        VCP [%]; 100 with no source.

    References
    ----------
    .. [1] S. K. Guth, Illuminating Engineering 58 (1963) 351-364.
    .. [2] IES Lighting Handbook, Reference Volume (1984), section 9.

    Examples
    --------
    With no source every observer is in comfort:

    >>> vcp([], [], [], 100.0)
    100.0
    """
    rating = dgr(luminance_cd_m2, solid_angle_sr, position_index, mean_luminance_cd_m2)
    if rating < 20.0:
        return 100.0
    if rating > 750.0:
        return 0.0
    return 50.0 * math.erf((6.374 - 1.3227 * math.log(rating)) / math.sqrt(2.0)) + 50.0
