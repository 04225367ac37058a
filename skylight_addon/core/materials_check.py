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
"""

import functools
import re
from dataclasses import dataclass, field

import numpy as np

from .constants import LUMINANCE_WEIGHTS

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
        ``translucent``, ``emission`` or ``unknown`` (the node feeding the output's Surface).
    colour : tuple of float
        Base colour, linear Rec.709 RGB [-] (an image texture's mean).
    metallic, transmission, roughness : float
        Principled weights [-] (0 for the other shaders; roughness of any BSDF).
    alpha : float
        Principled alpha [-] (1 opaque).
    ior : float
        Index of refraction of the specular coat or the glass [-].
    specular_level : float
        Principled Specular IOR Level [-] (0.5: the IOR's own Fresnel).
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
    """``weights`` . ``rgb`` [-]."""
    return float(np.dot(np.asarray(rgb, dtype=np.float64), weights))


def fresnel_hemispherical(ior):
    """The cosine-weighted hemispherical average of the unpolarised Fresnel reflectance of a
    dielectric of index ``ior`` seen from air, 2 int_0^1 F(mu) mu d mu [-] (Gauss-Legendre)."""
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


@functools.lru_cache(maxsize=256)
def coat_albedo(roughness, ior, nodes=48):
    """The hemispherical-hemispherical albedo of a dielectric GGX coat [-]: single-scattering
    microfacets (Walter et al. 2007, Smith's separable shadowing) of alpha = roughness^2 with
    the Fresnel reflectance at ``ior``, averaged over cosine-weighted directions, by
    Gauss-Legendre quadrature in the outgoing cosine and the half vector's slope, and the
    trapezoidal rule in its azimuth."""
    n = float(ior)
    if n <= 1.0:
        return 0.0
    alpha = max(float(roughness) ** 2, 1e-4)
    x, w = np.polynomial.legendre.leggauss(nodes)
    s = 0.5 * (x + 1.0)  # [0, 1]
    ws = 0.5 * w
    mu_o = np.sqrt(s)[:, None, None]  # cosine-weighted outgoing directions
    v = s[None, :, None]  # the half vector's slope by inverse CDF of D(h) cos(h)
    cos_h = 1.0 / np.sqrt(1.0 + alpha * alpha * v / np.maximum(1.0 - v, 1e-12))
    sin_h = np.sqrt(1.0 - cos_h ** 2)
    phi = (np.arange(2 * nodes) + 0.5) * np.pi / nodes
    sin_o = np.sqrt(1.0 - mu_o ** 2)
    o_h = sin_o * sin_h * np.cos(phi)[None, None, :] + mu_o * cos_h
    mu_i = 2.0 * o_h * cos_h - mu_o
    ok = (o_h > 0.0) & (mu_i > 0.0)

    def smith(mu):
        mu = np.clip(mu, 1e-9, 1.0)
        return 0.5 * (-1.0 + np.sqrt(1.0 + alpha * alpha * (1.0 - mu * mu) / (mu * mu)))

    shadowing = 1.0 / (1.0 + smith(mu_o) + smith(mu_i))
    value = np.where(ok, _fresnel(np.clip(o_h, 0.0, 1.0), n) * shadowing * o_h
                     / (mu_o * cos_h), 0.0)
    return float(np.einsum("i,j,ijk->", ws, ws, value) / phi.size)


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


def reflectance_rgb(facts):
    """The material's reflectance under diffuse light per channel (module doc) [-]."""
    c = np.clip(np.asarray(facts.colour, dtype=np.float64), 0.0, None)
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
    """The material's transmittance per channel (module doc) [-]."""
    c = np.clip(np.asarray(facts.colour, dtype=np.float64), 0.0, None)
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
    """Whether light passes the material (a window's glazing)."""
    return bool(np.any(transmittance_rgb(facts) > 0.0))


def lm83_role(name, surface):
    """``ceiling``, ``wall``, ``floor`` or None: from the material's name (module doc) or else
    its surfaces' orientation (a ``ROLE_SHARE`` of its area down, sideways or up)."""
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
    """The grey base colour (linear RGB) that gives ``facts`` LM-83's default reflectance of
    ``role`` as :func:`reflectance_rgb` reads it: the reflectance itself for a Diffuse BSDF,
    for a Principled BSDF the base under its specular coat, c = (rho - E) / ((1 - E)
    (1 - m) + m) (module doc); grey, so both weightings read the default."""
    rho = LM83_REFLECTANCE[role]
    if facts.shader == "principled":
        coat = _coat(facts)
        m = facts.metallic
        rho = max(0.0, (rho - coat) / ((1.0 - coat) * (1.0 - m) + m))
    return (rho, rho, rho)


def lm83_applies(facts):
    """Whether LM-83's defaults replace this material's colour: opaque, not emitting, not metal."""
    return (not transmits(facts) and not any(v > 0 for v in facts.emission)
            and facts.metallic < 0.5 and facts.shader in ("principled", "diffuse"))


def check_material(facts, surface=None):
    """One material's record: reflectance and transmittance (both weightings), role, flags."""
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
    """The scene's check: every material's record (:func:`check_material`), the scene's own
    flags (missing glazing) and the counts.

    Parameters
    ----------
    materials : list of MaterialFacts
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
    """(down, up, side) area shares of faces with unit normals' z ``normals_z`` and ``areas``."""
    z = np.asarray(normals_z, dtype=np.float64)
    a = np.asarray(areas, dtype=np.float64)
    total = float(a.sum())
    if total <= 0.0:
        return 0.0, 0.0, 0.0
    return (float(a[z < -(1.0 - WALL_NZ)].sum() / total), float(a[z > 1.0 - WALL_NZ].sum() / total),
            float(a[np.abs(z) < WALL_NZ].sum() / total))
