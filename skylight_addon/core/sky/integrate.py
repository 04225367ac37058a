"""Numerical integration over the sky hemisphere of luminances that depend on (cos Z, cos chi).

Every sky model here is a function of the element's zenith angle Z and of its angle chi to the
sun only, so it is symmetric about the sun's vertical plane. The horizontal illuminance

    E = integral over the upper hemisphere of L cos Z d omega [lx]

is computed with product Gauss-Legendre rules in mu = cos Z (panels split at the sun's mu, where
the circumsolar peak has a kink) and in the azimuth difference to the sun on [0, pi] (doubled).
With the default orders the rule is exact to better than 1e-5 relative for the CIE and gensky
skies (checked against scipy's adaptive quadrature in tests/test_sky_cie.py).
"""

import numpy as np

_N_MU = 64
_N_PHI = 96


def _gauss_panel(lo, hi, n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (hi - lo) * x + 0.5 * (hi + lo), 0.5 * (hi - lo) * w


def _nodes(breaks, n):
    pts, wts = zip(*(_gauss_panel(lo, hi, n) for lo, hi in zip(breaks[:-1], breaks[1:]) if hi > lo))
    return np.concatenate(pts), np.concatenate(wts)


def hemisphere_illuminance(luminance_of, cos_sun_zenith, n_mu=_N_MU, n_phi=_N_PHI):
    """Horizontal illuminance from the sky hemisphere [lx] (or [L unit * sr]).

    Parameters
    ----------
    luminance_of : callable
        ``luminance_of(cos_zenith, cos_to_sun)`` -> luminance [cd/m2], broadcasting numpy arrays.
    cos_sun_zenith : float
        Cosine of the sun's zenith angle [-] (the sun may be below the horizon).
    n_mu : int
        Gauss-Legendre nodes per panel in cos Z.
    n_phi : int
        Gauss-Legendre nodes in the azimuth difference to the sun, over three panels.

    Returns
    -------
    float
        The integral of L cos Z d omega over the upper hemisphere [lx].

    Examples
    --------
    A uniform sky of 1 cd/m2 gives pi lx on a horizontal plane:

    >>> round(hemisphere_illuminance(lambda cos_z, cos_chi: 1.0 + 0.0 * cos_z, 0.5), 6)
    3.141593
    """
    mu_s = float(np.clip(cos_sun_zenith, -1.0, 1.0))
    sin_s = np.sqrt(max(0.0, 1.0 - mu_s * mu_s))
    mu_breaks = [0.0, 1.0] if not 0.0 < mu_s < 1.0 else [0.0, mu_s, 1.0]
    mu, w_mu = _nodes(mu_breaks, n_mu)
    phi, w_phi = _nodes([0.0, np.pi / 16.0, np.pi / 4.0, np.pi], n_phi // 3)
    sin_z = np.sqrt(1.0 - mu * mu)
    cos_chi = mu[:, None] * mu_s + (sin_z * sin_s)[:, None] * np.cos(phi)[None, :]
    lum = luminance_of(mu[:, None], cos_chi)
    return 2.0 * float(np.einsum("ij,i,j->", lum, w_mu * mu, w_phi))
