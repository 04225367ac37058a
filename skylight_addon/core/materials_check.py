"""The daylight-materials check: each material's visible reflectance and transmittance as the
renderer will use it, what a daylight study would question, and IES LM-83's default
reflectances.

A material is described by :class:`MaterialFacts` (read from Blender's nodes by
``blender.materials_check``) and the surfaces that use it by :class:`SurfaceFacts`. For each:

* the **reflectance** under diffuse light (the hemispherical-hemispherical albedo, what a
  surface reflects of a sky's or a room's light):

  - a Diffuse BSDF reflects its colour c;
  - a Principled BSDF (Blender 4 and later) lays a dielectric specular coat of index n over
    its diffuse base, which gets what the coat does not reflect:
    rho = E + (1 - E) c (1 - m) (1 - t) + m c, with E the coat's hemispherical albedo
    (:func:`coat_albedo`: single-scattering GGX microfacets of alpha = roughness^2 with the
    unpolarised Fresnel reflectance at n; 0.091 for a smooth coat at n = 1.5, the
    hemispherical Fresnel average, against 0.04 at normal incidence, and 0.059 at roughness
    0.5) at the index its Specular IOR Level makes (that level scales the normal-incidence
    reflectance by twice itself: 0.5 keeps n), m its Metallic and t its Transmission Weight.
    Cycles' own furnace (a sensor over an endless floor under a uniform sky) reads the same
    within 1 % (tests/test_materials_check.py);
  - a Glossy (metal) BSDF reflects its colour.

* the **transmittance**: a Transparent BSDF passes its colour straight through; a Principled
  BSDF's transmission t c (refracting, rough where its roughness is), and an alpha below 1 lets
  1 - alpha through unchanged; a Glass or Refraction BSDF refracts its colour.

* skylight's Radiance node groups (``blender.materials``) by Radiance's own arguments (ref. 4):

  - plastic and metal of colour C, specularity r_s and roughness alpha reflect
    C (1 - r_s') + E_b r_s' (plastic) or C (1 - r_s') + E_b (f + C r_s (1 - f)) (metal), where
    r_s' = r_s + f (1 - r_s) and f = 0.0544 (:func:`radiance_fresnel_mean`, the hemispherical
    mean of Radiance's Fresnel estimate exp(-5.85 cos) - 0.0029) for a pure specular surface
    with r_s > 0.018, else 0; E_b (:func:`beckmann_albedo`) is the albedo of the Cycles
    Beckmann lobe of slope alpha the group renders the specular part with (1 sharp, 0.98 at
    alpha 0.2: a single-scattering lobe loses what Radiance's Ward lobe keeps);
  - trans transmits t = C t_d (1 - r_s') (its specular part t_s straight through, the rest
    diffuse) and reflects C (1 - r_s' - t_d (1 - r_s')) + E_b r_s';
  - glass of transmissivity t_n and index n transmits and reflects Radiance's thin pane at
    normal incidence (``core.radiance.glass_transmittance``: both faces and the
    inter-reflections between them; t_n 0.96 at n = 1.52 gives 0.88);
  - mirror reflects C; light emits its radiance C.

  Radiance glass and trans are glazing; only plastic takes LM-83's defaults, through its
  colour, c = (rho - E_b r_s') / (1 - r_s').

Each as a number by two weightings of its RGB: Blender's luminance Y = 0.2126 R + 0.7152 G +
0.0722 B (Rec.709 primaries, Blender's working space: what the render's cd/m2 and lux use) and
Radiance's 0.265 R + 0.670 G + 0.065 B (``rgb_bright`` of its standard primaries: the number a
Radiance modeller computes from the same RGB; the two differ for saturated colours only).

Flags, one phrase each: light emitted (a daylight study's light comes from the sky); a
reflectance above ``HIGH_REFLECTANCE`` (0.9: no building surface reflects that much); glossy
glass (a transmitting surface that is rough, so the sun's beam is spread like frosted glass's,
or that refracts, so the sun and sky reach the room through it only by refracted paths, slow
and noisy: a thin pane, a Transparent BSDF, is what a window is); textured or procedural
colours (their mean is used, or their default value where it cannot be read); glazing that is
missing (no material transmits: windows opaque or left as holes) or a material named like glass
that does not transmit.

IES LM-83-12 (section 2.2.3) sets default reflectances for a model whose materials are not
known: 80 % ceilings, 50 % walls, 20 % floors. :func:`lm83_role` tells a material's role from
its name (IFC class names such as IfcWall, IfcSlab, IfcCovering, and plain words) or else from
the surfaces that use it (the area-weighted share facing down, up or sideways), and
:func:`lm83_colour` gives the grey base colour that makes the material's reflectance that
default (under a Principled BSDF's specular coat, a darker base), which both weightings read
alike. Glazing, emitters and metals keep theirs.

References
----------
1. IES LM-83-12, Approved Method: IES Spatial Daylight Autonomy (sDA) and Annual Sunlight
   Exposure (ASE), Illuminating Engineering Society, 2012 (section 2.2.3, default
   reflectances).
2. G. Ward, Radiance ``src/common/color.h`` (``CIE_rf``, ``CIE_gf``, ``CIE_bf`` = 0.265, 0.670,
   0.065 for its standard primaries).
3. Blender manual, "Principled BSDF" (the specular layer over the diffuse base, energy
   conserving, Specular IOR Level 0.5 = the IOR's own Fresnel).
4. G. Ward, Radiance reference manual (``ray.html``): plastic, metal, trans, glass, mirror,
   light; the Fresnel estimate of ``src/rt/normal.c``.
5. B. Walter et al., "Microfacet models for refraction through rough surfaces", EGSR 2007
   (the Beckmann and GGX distributions, Smith's shadowing and its rational approximation).
"""

import functools
import re
from dataclasses import dataclass, field

import numpy as np

from .constants import LUMINANCE_WEIGHTS
from .radiance.materials import (FRESNEL_OFFSET, FRESNEL_THRESHOLD, glass_reflectance,
                                 glass_transmittance)

#: Radiance's luminance weights of its standard primaries (reference 2).
RADIANCE_WEIGHTS = (0.265, 0.670, 0.065)
#: IES LM-83's default reflectances by role [-] (reference 1).
LM83_REFLECTANCE = {"ceiling": 0.8, "wall": 0.5, "floor": 0.2}
#: A reflectance above this is flagged [-].
HIGH_REFLECTANCE = 0.9
#: A transmitting surface rougher than this is glossy glass [-].
GLOSSY_ROUGHNESS = 0.05
#: Share of a material's area that decides its role from its surfaces' orientation [-].
ROLE_SHARE = 0.6
#: |normal z| below this is a wall, above ``1 - WALL_NZ`` a floor or a ceiling.
WALL_NZ = 0.3

_GLASS_NAME = re.compile(r"glass|glaz|window|pane|fenster|vitr|verre|ifcwindow", re.I)
_ROLE_NAMES = (("ceiling", re.compile(r"ceil|plafond|decke|ifccovering.*ceiling|soffit", re.I)),
               ("floor", re.compile(r"floor|ifcslab|slab|boden|sol\b|ground|deck", re.I)),
               ("wall", re.compile(r"wall|ifcwall|mur\b|wand|partition|column|ifccolumn", re.I)))


@dataclass
class MaterialFacts:
    """What the renderer does with one material (read from its nodes).

    Attributes
    ----------
    name : str
    shader : str
        ``principled``, ``diffuse``, ``glossy``, ``transparent``, ``glass``, ``refraction``,
        ``translucent``, ``emission`` or ``unknown`` (the node feeding the output's Surface),
        or one of skylight's Radiance node groups: ``radiance plastic``, ``radiance metal``,
        ``radiance trans``, ``radiance glass``, ``radiance mirror``, ``radiance light``.
    colour : tuple of float
        Base colour, linear Rec.709 RGB [-] (an image texture's mean); for a Radiance group
        its colour as Radiance defines it (a glass's transmissivity, a light's radiance).
    metallic, transmission, roughness : float
        Principled weights [-] (0 for the other shaders; roughness of any BSDF).
    alpha : float
        Principled alpha [-] (1 opaque).
    ior : float
        Index of refraction of the specular coat or the glass [-].
    specular_level : float
        Principled Specular IOR Level [-] (0.5: the IOR's own Fresnel).
    specularity, transmissivity, transmitted_specular : float
        A Radiance plastic's, metal's or trans's specular fraction, and trans's transmitted
        fraction of what is not reflected specularly and the specular part of that [-]; a
        Radiance group's roughness is Radiance's (the facets' rms slope).
    emission : tuple of float
        Emitted colour times strength, linear RGB [W/(sr m2) per K] (0 for none).
    colour_source : str
        ``value``, ``image`` (the mean of the image) or ``not read`` (a procedural or other
        link: the default value used).
    notes : list of str
        What the reader could not follow (a mixed shader's parts, a node group).
    """

    name: str
    shader: str = "principled"
    colour: tuple = (0.8, 0.8, 0.8)
    metallic: float = 0.0
    transmission: float = 0.0
    roughness: float = 0.5
    alpha: float = 1.0
    ior: float = 1.5
    specular_level: float = 0.5
    specularity: float = 0.0
    transmissivity: float = 0.0
    transmitted_specular: float = 0.0
    emission: tuple = (0.0, 0.0, 0.0)
    colour_source: str = "value"
    notes: list = field(default_factory=list)


@dataclass
class SurfaceFacts:
    """The faces that use one material: their area [m2] and the area-weighted shares facing
    down (normal z < -0.7), up (> 0.7) and sideways (|z| < 0.3); ``objects`` their names."""

    area_m2: float = 0.0
    down_share: float = 0.0
    up_share: float = 0.0
    side_share: float = 0.0
    objects: tuple = ()


def weighted(rgb, weights):
    """The dot product of RGB with channel weights [-].

    Parameters
    ----------
    rgb : array_like (3,)
        Linear RGB [-].
    weights : sequence of float (3,)
        ``LUMINANCE_WEIGHTS`` (Rec.709) or ``RADIANCE_WEIGHTS``.

    Returns
    -------
    float
        weights . rgb [-].

    Examples
    --------
    Both weightings sum to 1, so a grey reads its own value:

    >>> round(weighted((0.5, 0.5, 0.5), RADIANCE_WEIGHTS), 6)
    0.5
    """
    return float(np.dot(np.asarray(rgb, dtype=np.float64), weights))


def fresnel_hemispherical(ior):
    """The cosine-weighted hemispherical average of a dielectric's unpolarised Fresnel reflectance.

    2 int_0^1 F(mu) mu d mu [-] for light from air onto index ``ior``, by Gauss-Legendre (64
    nodes).

    Parameters
    ----------
    ior : float
        Refractive index [-]; below 1, total internal reflection counts as 1.

    Returns
    -------
    float
        The diffuse-light reflectance of the smooth interface [-].

    References
    ----------
    .. [1] M. Born, E. Wolf, *Principles of Optics*, section 1.5 (the Fresnel equations).

    Examples
    --------
    Glass of n = 1.5 reflects 4 % at normal incidence but 9.2 % of diffuse light:

    >>> round(fresnel_hemispherical(1.5), 4)
    0.0918
    """
    n = float(ior)
    if abs(n - 1.0) < 1e-9:
        return 0.0
    x, w = np.polynomial.legendre.leggauss(64)
    mu = 0.5 * (x + 1.0)
    sin_t2 = (1.0 - mu ** 2) / n ** 2
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin_t2))
    rs = ((mu - n * cos_t) / (mu + n * cos_t)) ** 2
    rp = ((n * mu - cos_t) / (n * mu + cos_t)) ** 2
    if n < 1.0:
        rs = np.where(sin_t2 >= 1.0, 1.0, rs)
        rp = np.where(sin_t2 >= 1.0, 1.0, rp)
    return float(np.sum(0.5 * (rs + rp) * 2.0 * mu * 0.5 * w))


def _fresnel(cos_h, ior):
    """Unpolarised Fresnel reflectance of a dielectric of index ``ior`` at cosines ``cos_h``."""
    g = np.sqrt(np.maximum(ior * ior - 1.0 + cos_h * cos_h, 0.0))
    return 0.5 * ((g - cos_h) / (g + cos_h)) ** 2 * (
        1.0 + ((cos_h * (g + cos_h) - 1.0) / (cos_h * (g - cos_h) + 1.0)) ** 2)


def _microfacet_albedo(alpha, ior, beckmann, nodes):
    """Hemispherical-hemispherical albedo of single-scattering microfacets of slope ``alpha``
    (GGX, or Beckmann where ``beckmann``) with Smith's separable shadowing and the Fresnel
    reflectance at ``ior`` (1 everywhere where ``ior`` is None), over cosine-weighted
    directions: Gauss-Legendre in the outgoing cosine and the half vector's slope (sampled by
    the inverse CDF of D(h) cos(h)), the trapezoidal rule in its azimuth."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    s = 0.5 * (x + 1.0)  # [0, 1]
    ws = 0.5 * w
    mu_o = np.sqrt(s)[:, None, None]  # cosine-weighted outgoing directions
    v = s[None, :, None]
    if beckmann:  # tan^2 h = -alpha^2 ln(1 - v)
        cos_h = 1.0 / np.sqrt(1.0 - alpha * alpha * np.log1p(-v))
    else:  # tan^2 h = alpha^2 v / (1 - v)
        cos_h = 1.0 / np.sqrt(1.0 + alpha * alpha * v / np.maximum(1.0 - v, 1e-12))
    sin_h = np.sqrt(1.0 - cos_h ** 2)
    phi = (np.arange(2 * nodes) + 0.5) * np.pi / nodes
    sin_o = np.sqrt(1.0 - mu_o ** 2)
    o_h = sin_o * sin_h * np.cos(phi)[None, None, :] + mu_o * cos_h
    mu_i = 2.0 * o_h * cos_h - mu_o
    ok = (o_h > 0.0) & (mu_i > 0.0)

    def smith(mu):
        mu = np.clip(mu, 1e-9, 1.0)
        if not beckmann:
            return 0.5 * (-1.0 + np.sqrt(1.0 + alpha * alpha * (1.0 - mu * mu) / (mu * mu)))
        a = mu / (alpha * np.sqrt(np.maximum(1.0 - mu * mu, 1e-18)))  # Walter et al. (27)
        return np.where(a < 1.6, (1.0 - 1.259 * a + 0.396 * a * a)
                        / (3.535 * a + 2.181 * a * a), 0.0)

    shadowing = 1.0 / (1.0 + smith(mu_o) + smith(mu_i))
    fresnel = 1.0 if ior is None else _fresnel(np.clip(o_h, 0.0, 1.0), ior)
    value = np.where(ok, fresnel * shadowing * o_h / (mu_o * cos_h), 0.0)
    return float(np.einsum("i,j,ijk->", ws, ws, value) / phi.size)


@functools.lru_cache(maxsize=256)
def coat_albedo(roughness, ior, nodes=48):
    """The hemispherical-hemispherical albedo of a dielectric GGX coat [-].

    Single-scattering microfacets (Walter et al. 2007 [1]_, Smith's separable shadowing) of
    alpha = roughness^2 with the Fresnel reflectance at ``ior``, averaged over cosine-weighted
    directions.

    Parameters
    ----------
    roughness : float
        Principled roughness [-]; alpha = roughness^2 (at least 1e-4).
    ior : float
        The coat's refractive index [-]; 1 or less gives 0.
    nodes : int
        Gauss-Legendre nodes per dimension.

    Returns
    -------
    float
        The albedo E [-].

    References
    ----------
    .. [1] B. Walter et al., "Microfacet models for refraction through rough surfaces", EGSR 2007.

    Examples
    --------
    A smooth coat reflects the hemispherical Fresnel average (`fresnel_hemispherical`):

    >>> round(coat_albedo(0.0, 1.5), 3), round(fresnel_hemispherical(1.5), 3)
    (0.092, 0.092)
    """
    n = float(ior)
    if n <= 1.0:
        return 0.0
    return _microfacet_albedo(max(float(roughness) ** 2, 1e-4), n, False, nodes)


@functools.lru_cache(maxsize=256)
def beckmann_albedo(alpha, nodes=48):
    """The hemispherical-hemispherical albedo of a white Beckmann lobe of slope ``alpha`` [-].

    Cycles' Glossy BSDF, Beckmann, of roughness sqrt(alpha): single scattering, so a rough lobe
    loses some energy; 1 for a sharp one. Smith shadowing after Walter et al. 2007 [1]_.

    Parameters
    ----------
    alpha : float
        The facets' rms slope [-]; at most 1e-4 is sharp.
    nodes : int
        Gauss-Legendre nodes per dimension.

    Returns
    -------
    float
        The albedo [-], 1 for a sharp lobe.

    References
    ----------
    .. [1] B. Walter et al., "Microfacet models for refraction through rough surfaces", EGSR 2007.

    Examples
    --------
    >>> beckmann_albedo(0.0), round(beckmann_albedo(0.2), 2)
    (1.0, 0.98)
    """
    if alpha <= 1e-4:
        return 1.0
    return _microfacet_albedo(float(alpha), None, True, nodes)


def _coat(facts):
    """The albedo of a Principled BSDF's specular coat [-]: its Specular IOR Level scales the
    normal-incidence reflectance F0 of its IOR by 2 level (0.5: none), which sets the coat's
    own index (1 + sqrt F0) / (1 - sqrt F0) (Blender manual, reference 3)."""
    n = float(facts.ior)
    f0 = min(((n - 1.0) / (n + 1.0)) ** 2 * 2.0 * float(facts.specular_level), 0.999)
    if f0 <= 0.0:
        return 0.0
    root = f0 ** 0.5
    return coat_albedo(round(float(facts.roughness), 4), round((1.0 + root) / (1.0 - root), 6))


def radiance_fresnel_mean():
    """The cosine-weighted mean of Radiance's Fresnel estimate for pure specular materials.

    2 int_0^1 (exp(-5.85 mu) - 0.0029) mu d mu [-] in closed form, the estimate of Radiance's
    ``src/rt/normal.c`` [1]_ for plastic, metal and trans.

    Returns
    -------
    float
        The mean [-].

    References
    ----------
    .. [1] G. Ward, Radiance ``src/rt/normal.c`` and reference manual (``ray.html``).

    Examples
    --------
    >>> round(float(radiance_fresnel_mean()), 4)
    0.0544
    """
    a = 5.85
    return 2.0 * (1.0 - np.exp(-a) * (1.0 + a)) / a ** 2 - FRESNEL_OFFSET


def _radiance_specular(facts):
    """(r_s, f, lobe) of a Radiance plastic, metal or trans group as its Cycles nodes make it,
    averaged over diffuse light: the specular fraction with Radiance's Fresnel estimate
    r_s + f (1 - r_s) (f its hemispherical mean where the surface is pure specular and
    r_s > 0.018, else 0), and the albedo of the specular lobe (a Beckmann lobe of slope the
    roughness, :func:`beckmann_albedo`)."""
    r_s, rough = float(facts.specularity), abs(float(facts.roughness))
    pure = rough < 1e-6 and r_s > FRESNEL_THRESHOLD
    f = radiance_fresnel_mean() if pure else 0.0
    return r_s + f * (1.0 - r_s), f, beckmann_albedo(round(rough, 4))


def _radiance_reflectance(facts, c):
    """A Radiance group's reflectance per channel (module doc)."""
    kind = facts.shader.split()[-1]
    if kind == "mirror":
        return c
    if kind == "glass":
        return glass_reflectance(1.0, np.clip(c, 0.0, 1.0), facts.ior)
    if kind == "light":
        return np.zeros(3)
    r_eff, f, lobe = _radiance_specular(facts)
    if kind == "metal":  # the lobe's colour leans to white by the Fresnel estimate
        return c * (1.0 - r_eff) + lobe * (f + c * facts.specularity * (1.0 - f))
    through = facts.transmissivity * (1.0 - r_eff) if kind == "trans" else 0.0
    return c * (1.0 - r_eff - through) + lobe * r_eff


def _radiance_transmittance(facts, c):
    """A Radiance group's transmittance per channel: a glass's at normal incidence (Radiance's
    thin pane, ``core.radiance.glass_transmittance``), a trans's t_d (1 - r_s) c, its
    specular (straight through) and diffuse parts together."""
    kind = facts.shader.split()[-1]
    if kind == "glass":
        return glass_transmittance(1.0, np.clip(c, 0.0, 1.0), facts.ior)
    if kind == "trans":
        r_eff, _, _ = _radiance_specular(facts)
        return c * facts.transmissivity * (1.0 - r_eff)
    return np.zeros(3)


def is_radiance(facts):
    """Whether the material is one of skylight's Radiance node groups.

    Parameters
    ----------
    facts : MaterialFacts
        The material.

    Returns
    -------
    bool
        True for a ``radiance ...`` shader.
    """
    return facts.shader.startswith("radiance ")


def reflectance_rgb(facts):
    """The material's reflectance under diffuse light per channel (module docstring) [-].

    Parameters
    ----------
    facts : MaterialFacts
        The material.

    Returns
    -------
    ndarray (3,)
        Linear RGB reflectance [-].

    Examples
    --------
    A Principled BSDF of base 0.5 reflects its coat plus the rest of its base,
    E + (1 - E) 0.5, E = `coat_albedo` (0.059 at roughness 0.5, n = 1.5):

    >>> rho = reflectance_rgb(MaterialFacts("wall", colour=(0.5, 0.5, 0.5)))
    >>> round(float(rho[1]), 3)
    0.53
    """
    c = np.clip(np.asarray(facts.colour, dtype=np.float64), 0.0, None)
    if is_radiance(facts):
        return np.asarray(_radiance_reflectance(facts, c), dtype=np.float64)
    if facts.shader in ("diffuse", "glossy"):
        return c
    if facts.shader == "principled":
        coat = _coat(facts)
        m, t = facts.metallic, facts.transmission
        base = coat + (1.0 - coat) * c * (1.0 - m) * (1.0 - t) + m * c
        return base * facts.alpha
    if facts.shader in ("glass", "refraction"):
        return np.full(3, fresnel_hemispherical(facts.ior))
    return np.zeros(3)


def transmittance_rgb(facts):
    """The material's transmittance per channel (module docstring) [-].

    Parameters
    ----------
    facts : MaterialFacts
        The material.

    Returns
    -------
    ndarray (3,)
        Linear RGB transmittance [-].

    Examples
    --------
    Radiance glass of transmissivity 0.96 transmits the common 88 % at normal incidence:

    >>> tau = transmittance_rgb(MaterialFacts("pane", shader="radiance glass",
    ...                                       colour=(0.96, 0.96, 0.96), ior=1.52))
    >>> round(float(tau[0]), 2)
    0.88
    """
    c = np.clip(np.asarray(facts.colour, dtype=np.float64), 0.0, None)
    if is_radiance(facts):
        return np.asarray(_radiance_transmittance(facts, c), dtype=np.float64)
    if facts.shader in ("transparent", "translucent"):
        return c
    if facts.shader in ("glass", "refraction"):
        return c * (1.0 - fresnel_hemispherical(facts.ior))
    if facts.shader == "principled":
        coat = _coat(facts)
        through = (1.0 - coat) * c * facts.transmission * (1.0 - facts.metallic)
        return facts.alpha * through + (1.0 - facts.alpha) * np.ones(3)
    return np.zeros(3)


def transmits(facts):
    """Whether light passes the material (a window's glazing).

    Parameters
    ----------
    facts : MaterialFacts
        The material.

    Returns
    -------
    bool
        True when any channel of `transmittance_rgb` is positive.
    """
    return bool(np.any(transmittance_rgb(facts) > 0.0))


def lm83_role(name, surface):
    """The LM-83 role of a material: ``ceiling``, ``wall``, ``floor`` or None.

    From the material's name (module docstring), or else its surfaces' orientation (a
    ``ROLE_SHARE`` of its area facing down, sideways or up).

    Parameters
    ----------
    name : str
        The material's name.
    surface : SurfaceFacts or None
        The faces that use it.

    Returns
    -------
    str or None
        The role, or None when neither tells.

    References
    ----------
    .. [1] IES LM-83-12, Illuminating Engineering Society, 2012, section 2.2.3.

    Examples
    --------
    >>> lm83_role("IfcWall concrete", None), lm83_role("Plafond", None), lm83_role("Oak", None)
    ('wall', 'ceiling', None)
    """
    for role, pattern in _ROLE_NAMES:
        if pattern.search(str(name)):
            return role
    if surface is None or surface.area_m2 <= 0.0:
        return None
    for role, share in (("ceiling", surface.down_share), ("floor", surface.up_share),
                        ("wall", surface.side_share)):
        if share >= ROLE_SHARE:
            return role
    return None


def lm83_colour(facts, role):
    """The grey base colour that gives a material LM-83's default reflectance of a role.

    As `reflectance_rgb` reads it: the reflectance itself for a Diffuse BSDF; for a Principled BSDF
    the base under its specular coat, c = (rho - E) / ((1 - E) (1 - m) + m); for a Radiance plastic
    its colour under its specular part, c = (rho - r_s E_lobe) / (1 - r_s). Grey, so both
    weightings read the default.

    Parameters
    ----------
    facts : MaterialFacts
        The material.
    role : str
        ``ceiling`` (0.8), ``wall`` (0.5) or ``floor`` (0.2).

    Returns
    -------
    tuple of float
        Linear RGB (c, c, c) [-].

    References
    ----------
    .. [1] IES LM-83-12, Illuminating Engineering Society, 2012, section 2.2.3.

    Examples
    --------
    >>> lm83_colour(MaterialFacts("wall", shader="diffuse"), "wall")
    (0.5, 0.5, 0.5)
    >>> facts = MaterialFacts("wall")
    >>> facts.colour = lm83_colour(facts, "wall")
    >>> round(float(reflectance_rgb(facts)[0]), 6)
    0.5
    """
    rho = LM83_REFLECTANCE[role]
    if facts.shader == "radiance plastic":  # rho = c (1 - r_s) + lobe r_s
        r_eff, _, lobe = _radiance_specular(facts)
        rho = max(0.0, float((rho - lobe * r_eff) / max(1.0 - r_eff, 1e-9)))
    elif facts.shader == "principled":
        coat = _coat(facts)
        m = facts.metallic
        rho = max(0.0, (rho - coat) / ((1.0 - coat) * (1.0 - m) + m))
    return (rho, rho, rho)


def lm83_applies(facts):
    """Whether LM-83's defaults replace this material's colour.

    Parameters
    ----------
    facts : MaterialFacts
        The material.

    Returns
    -------
    bool
        True for an opaque, non-emitting, non-metal Principled, Diffuse or Radiance plastic
        material.
    """
    return (not transmits(facts) and not any(v > 0 for v in facts.emission)
            and facts.metallic < 0.5
            and facts.shader in ("principled", "diffuse", "radiance plastic"))


def check_material(facts, surface=None):
    """One material's record: reflectance and transmittance (both weightings), role, flags.

    Parameters
    ----------
    facts : MaterialFacts
        The material.
    surface : SurfaceFacts or None
        The faces that use it.

    Returns
    -------
    dict
        ``name``, ``shader``, ``reflectance`` and ``transmittance`` ({"blender_rec709",
        "radiance"} [-]), ``glazing``, ``role``, ``lm83_reflectance`` [-], ``area_m2`` [m2],
        ``objects`` and ``flags`` (one phrase each, module docstring).
    """
    rho, tau = reflectance_rgb(facts), transmittance_rgb(facts)
    flags = []
    emitted = weighted(facts.emission, LUMINANCE_WEIGHTS)
    if emitted > 0.0:
        flags.append(f"emits light ({emitted * 179.0:.3g} cd/m2): a daylight study's light "
                     "comes from the sky; remove the emission or keep it on purpose")
    if max(weighted(rho, LUMINANCE_WEIGHTS), weighted(rho, RADIANCE_WEIGHTS)) > HIGH_REFLECTANCE:
        flags.append(f"reflectance above {HIGH_REFLECTANCE:g}: no building surface reflects that "
                     "much; check the colour (an sRGB value taken as linear?)")
    if transmits(facts) and facts.shader in ("glass", "refraction"):
        flags.append("glossy glass: it refracts, so the sun and sky reach the room through it "
                     "only by refracted paths (slow, noisy, no light portals); a window is a "
                     "thin pane: a Transparent BSDF of the glass's transmittance")
    elif transmits(facts) and facts.transmission > 0 and facts.roughness > GLOSSY_ROUGHNESS:
        flags.append(f"glossy glass: transmission with roughness {facts.roughness:.2f} spreads "
                     "the sun's beam as frosted glass does; clear glazing has roughness 0")
    if facts.alpha < 1.0 and facts.shader == "principled":
        flags.append(f"alpha {facts.alpha:.2f}: {1 - facts.alpha:.2f} of the light passes "
                     "straight through (a cut-out, not glass), and skylight's light portals "
                     "do not count it as glazing")
    if _GLASS_NAME.search(facts.name) and not transmits(facts):
        flags.append("named like glazing but opaque: no daylight passes it")
    if facts.colour_source == "image":
        flags.append("textured: the image's mean colour is used")
    elif facts.colour_source == "not read":
        flags.append("colour from a node that is not read: its default value is used")
    flags.extend(facts.notes)
    role = lm83_role(facts.name, surface) if lm83_applies(facts) else None
    return {"name": facts.name, "shader": facts.shader,
            "reflectance": {"blender_rec709": weighted(rho, LUMINANCE_WEIGHTS),
                            "radiance": weighted(rho, RADIANCE_WEIGHTS)},
            "transmittance": {"blender_rec709": weighted(tau, LUMINANCE_WEIGHTS),
                              "radiance": weighted(tau, RADIANCE_WEIGHTS)},
            "glazing": transmits(facts), "role": role,
            "lm83_reflectance": LM83_REFLECTANCE.get(role),
            "area_m2": None if surface is None else round(surface.area_m2, 4),
            "objects": [] if surface is None else list(surface.objects),
            "flags": flags}


def check_materials(materials, surfaces=None):
    """The scene's check: every material's record, the scene's own flags and the counts.

    Each record is `check_material`'s; the scene's flag is missing glazing.

    Parameters
    ----------
    materials : list of MaterialFacts
        The scene's materials.
    surfaces : dict of str -> SurfaceFacts, optional
        The faces of each material, by its name.

    Returns
    -------
    dict
        ``materials`` (records), ``flags`` (the scene's), ``flagged`` (how many materials have
        flags), ``glazing`` (names), ``weights`` (both weightings, stated).
    """
    surfaces = surfaces or {}
    records = [check_material(m, surfaces.get(m.name)) for m in materials]
    scene_flags = []
    glazing = [r["name"] for r in records if r["glazing"]]
    if records and not glazing:
        scene_flags.append("missing glazing: no material transmits light, so the windows are "
                           "opaque or open holes; give the panes a Transparent BSDF")
    return {"materials": records, "flags": scene_flags,
            "flagged": sum(1 for r in records if r["flags"]), "glazing": glazing,
            "weights": {"blender_rec709": list(LUMINANCE_WEIGHTS),
                        "radiance": list(RADIANCE_WEIGHTS)},
            "lm83_defaults": dict(LM83_REFLECTANCE)}


def role_shares(normals_z, areas):
    """The area shares of faces facing down, up and sideways.

    Parameters
    ----------
    normals_z : array_like (F,)
        The z of each face's unit normal [-].
    areas : array_like (F,)
        Each face's area [m2].

    Returns
    -------
    tuple of float
        (down, up, side) [-]: z < -0.7, z > 0.7, |z| < 0.3; zeros without area.

    Examples
    --------
    >>> role_shares([-1.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0])
    (0.25, 0.25, 0.5)
    """
    z = np.asarray(normals_z, dtype=np.float64)
    a = np.asarray(areas, dtype=np.float64)
    total = float(a.sum())
    if total <= 0.0:
        return 0.0, 0.0, 0.0
    return (float(a[z < -(1.0 - WALL_NZ)].sum() / total), float(a[z > 1.0 - WALL_NZ].sum() / total),
            float(a[np.abs(z) < WALL_NZ].sum() / total))
