"""Radiance materials as the parameters of skylight's equivalent Cycles materials.

``material_spec`` reads a material primitive into a ``MaterialSpec``: the kind of node group
(``plastic``, ``metal``, ``trans``, ``glass``, ``mirror``, ``light``) and its parameters in
Radiance's own terms, plus notes on what is approximated. ``glass_transmittance`` and
``glass_reflectance`` are Radiance's thin-glass formulas, which the ``glass`` node group
computes per shading point.

Radiance's ``glass`` (ref. 1, ``m_glass``) is a pane of two parallel faces with refractive index
n (1.52 by default) and transmissivity t_n (the fraction left after one pass at normal
incidence; 0.96 gives the common 88 % transmittance). For the angle of incidence theta, with
c = cos theta and c2 = sqrt(1 - (1 - c^2) / n^2) the cosine inside the glass, the pass
transmits d = t_n^(1 / c2), the faces reflect r_s = ((c - n c2) / (c + n c2))^2 and
r_p = ((c2 - n c) / (c2 + n c))^2, and the multiple reflections between the faces give, averaged
over the two polarisations,

    T = 1/2 sum_{r = r_s, r_p} (1 - r)^2 d / (1 - r^2 d^2)
    R = 1/2 sum_{r = r_s, r_p} r (1 + (1 - 2 r) d^2) / (1 - r^2 d^2)

References
----------
1. G. Ward, Radiance reference manual (``ray.html``): glass, plastic, metal, trans; the thin
   glass derivation in Ward Larson & Shakespeare, *Rendering with Radiance*, 1998, ch. 5.
"""

from dataclasses import dataclass, field

import numpy as np

from ..errors import SkylightError

#: Radiance's default refractive index of glass.
GLASS_INDEX = 1.52
#: Radiance's Fresnel estimate for pure specular plastic, metal and trans: exp(-5.85 c) - this.
FRESNEL_OFFSET = 0.00287989916
#: Smallest specularity that gets the Fresnel estimate (Radiance's FRESTHRESH).
FRESNEL_THRESHOLD = 0.017999
#: Pattern and texture types (modifiers of a material): ignored with a note, or refused.
PATTERN_TYPES = {"brightfunc", "colorfunc", "brightdata", "colordata", "brighttext",
                 "colortext", "colorpict", "texfunc", "texdata", "mixfunc", "mixdata",
                 "mixtext", "mixpict", "brightpict"}
#: What each refused material type is, for the message.
_REFUSED = {
    "mixfunc": "a mixture of two materials", "mixdata": "a mixture of two materials",
    "mixtext": "a mixture of two materials", "mixpict": "a mixture of two materials",
    "antimatter": "a subtraction of geometry", "BRTDfunc": "a function-defined BRDF",
    "BSDF": "a measured BSDF", "aBSDF": "a measured BSDF", "plasfunc": "a function BRDF",
    "metfunc": "a function BRDF", "transfunc": "a function BRDF", "plasdata": "a data BRDF",
    "metdata": "a data BRDF", "transdata": "a data BRDF", "interface": "a two-medium interface",
    "prism1": "a prism", "prism2": "a prism", "mist": "a participating medium",
    "ashik2": "an Ashikhmin-Shirley BRDF",
}
#: Real arguments each material type takes.
_REALS = {"plastic": (5,), "metal": (5,), "trans": (7,), "glass": (3, 4), "dielectric": (5,),
          "mirror": (3,), "glow": (4,), "light": (3,), "illum": (3,), "spotlight": (7,),
          "plastic2": (6,), "metal2": (6,), "trans2": (8,)}


@dataclass
class MaterialSpec:
    """A Radiance material as skylight builds it.

    Attributes
    ----------
    kind : {"plastic", "metal", "trans", "glass", "mirror", "light"}
    name : str
    color : tuple of 3 float
        Radiance's colour: reflectance (plastic, metal, trans, mirror), transmissivity (glass),
        radiance [W/(sr m2)] (light).
    specularity, roughness : float
        Radiance's specular fraction [1] and facet slope (rms, alpha) [1].
    transmissivity, transmitted_specular : float
        trans's fraction transmitted of what is not reflected specularly, and the specular part
        of that [1].
    index : float
        glass's refractive index.
    notes : list of str
    """

    kind: str
    name: str
    color: tuple
    specularity: float = 0.0
    roughness: float = 0.0
    transmissivity: float = 0.0
    transmitted_specular: float = 0.0
    index: float = GLASS_INDEX
    notes: list = field(default_factory=list)


def _check_range(values, low, high, what, modifier):
    for v in values:
        if not low <= v <= high:
            raise SkylightError(f"{modifier.where}: {modifier.type} {modifier.name}'s {what} "
                                f"{v:g} is outside {low:g} to {high:g}; fix the material")


def material_spec(modifier, patterns=(), emitters="refuse", on_pattern="ignore"):
    """The ``MaterialSpec`` of a material primitive (``core.radiance.scene.Modifier``).

    Parameters
    ----------
    modifier : Modifier
    patterns : sequence of str
        The patterns and textures that modify it ("type name").
    emitters : {"refuse", "emit", "skip"}
        glow, light, illum and spotlight: refused (a daylight study's light is the sky),
        imported as emitters, or skipped (None is returned).
    on_pattern : {"ignore", "refuse"}
        A pattern or texture: left out with a note, or refused.

    Returns
    -------
    MaterialSpec or None
        The node group's kind and parameters in Radiance's terms, with notes; None for an
        emitter skipped.

    Raises
    ------
    SkylightError
        A material type skylight has no equivalent of, bad arguments, a refused emitter or
        pattern.

    References
    ----------
    .. [1] G. Ward, Radiance reference manual (``ray.html``), "Materials".
    """
    kind, r, where, name = modifier.type, modifier.reals, modifier.where, modifier.name
    if kind in _REFUSED or kind not in _REALS:
        what = _REFUSED.get(kind, "not a material skylight knows")
        raise SkylightError(f"{where}: {kind} {name} is {what}, which skylight has no "
                            "equivalent of; replace it with plastic, metal, trans or glass")
    if len(r) not in _REALS[kind]:
        counts = " or ".join(str(c) for c in _REALS[kind])
        raise SkylightError(f"{where}: {kind} {name} has {len(r)} real arguments; it takes "
                            f"{counts}")
    notes = []
    if patterns:
        if on_pattern == "refuse":
            raise SkylightError(f"{where}: {kind} {name} is modified by {patterns[0]}; skylight "
                                "does not evaluate patterns or textures (import with patterns "
                                "ignored to use the plain material)")
        notes.append(f"{where}: {kind} {name}: {', '.join(patterns)} left out (patterns and "
                     "textures are not evaluated); the plain material is used")
    color = tuple(float(v) for v in r[:3])
    if kind in ("glow", "light", "illum", "spotlight"):
        return _emitter(modifier, color, emitters, notes)
    _check_range(color, 0.0, 1.0, "colour", modifier)
    if kind in ("plastic", "metal", "plastic2", "metal2"):
        spec = float(r[3])
        rough = float(r[4]) if kind in ("plastic", "metal") else float(np.sqrt(abs(r[4] * r[5])))
        if kind.endswith("2"):
            notes.append(f"{where}: {kind} {name} is anisotropic; imported as "
                         f"{kind[:-1]} with the mean roughness {rough:g}")
        _check_range((spec,), 0.0, 1.0, "specularity", modifier)
        return MaterialSpec(kind.rstrip("2"), name, color, spec, abs(rough), notes=notes)
    if kind in ("trans", "trans2"):
        spec, rough = float(r[3]), float(r[4])
        td, ts = float(r[5]), float(r[6])
        if kind == "trans2":
            rough, td, ts = float(np.sqrt(abs(r[4] * r[5]))), float(r[6]), float(r[7])
            notes.append(f"{where}: trans2 {name} is anisotropic; imported as trans with the "
                         f"mean roughness {rough:g}")
        _check_range((spec, td, ts), 0.0, 1.0, "specularity or transmission", modifier)
        if ts > 0 and rough > 0:
            notes.append(f"{where}: trans {name}'s transmitted specular part passes straight "
                         "through (its roughness spreads only the reflection)")
        return MaterialSpec("trans", name, color, spec, abs(rough), td, ts, notes=notes)
    if kind == "glass":
        index = float(r[3]) if len(r) == 4 else GLASS_INDEX
        if not 1.0 <= index <= 4.0:
            raise SkylightError(f"{where}: glass {name}'s refractive index {index:g} is outside "
                                "1 to 4; fix the material")
        return MaterialSpec("glass", name, color, index=index, notes=notes)
    if kind == "dielectric":
        index = float(r[3])
        if not 1.0 <= index <= 4.0:
            raise SkylightError(f"{where}: dielectric {name}'s refractive index {index:g} is "
                                "outside 1 to 4; fix the material")
        notes.append(f"{where}: dielectric {name} imported as thin glass (its colour as the "
                     "transmissivity of one pass, no refraction); a thick refracting body is "
                     "not modelled")
        return MaterialSpec("glass", name, color, index=index, notes=notes)
    if modifier.strings:
        notes.append(f"{where}: mirror {name}'s alternate material {modifier.strings[0]} is not "
                     "used (Cycles needs no virtual sources)")
    return MaterialSpec("mirror", name, color, specularity=1.0, notes=notes)


def _emitter(modifier, color, emitters, notes):
    kind, name, where = modifier.type, modifier.name, modifier.where
    if min(color) < 0.0:
        raise SkylightError(f"{where}: {kind} {name} has a negative radiance; fix the material")
    if emitters == "refuse":
        raise SkylightError(f"{where}: {kind} {name} is a light source; a daylight import "
                            "refuses light sources (import with emitters as 'emit' to make "
                            "them Cycles emitters, or 'skip' to leave them out)")
    if emitters == "skip":
        return None
    if kind == "spotlight":
        notes.append(f"{where}: spotlight {name} imported as a light of the same radiance in "
                     "every direction (its cone is not modelled)")
    if kind == "glow" and modifier.reals[3] != 0:
        notes.append(f"{where}: glow {name}'s maximum radius is not used")
    if kind == "illum" and modifier.strings:
        notes.append(f"{where}: illum {name}'s alternate material {modifier.strings[0]} is not "
                     "used; the surface emits as a light")
    return MaterialSpec("light", name, color, notes=notes)


# --- Radiance's thin glass ------------------------------------------------------------------

def _glass_terms(cos_theta, transmissivity, index):
    c = np.clip(np.abs(np.asarray(cos_theta, dtype=np.float64)), 1e-9, 1.0)
    c2 = np.sqrt(1.0 - 1.0 / index ** 2 + c * c / index ** 2)
    d = np.asarray(transmissivity, dtype=np.float64) ** (1.0 / c2)
    r_s = ((c - index * c2) / (c + index * c2)) ** 2
    r_p = ((c2 - index * c) / (c2 + index * c)) ** 2
    return d, r_s, r_p


def glass_transmittance(cos_theta, transmissivity, index=GLASS_INDEX):
    """Radiance glass's transmittance at incidence cosine ``cos_theta`` (module docstring).

    Parameters
    ----------
    cos_theta : array_like
        Cosine of the angle of incidence, either side (its absolute value is used).
    transmissivity : float or array_like
        Radiance's glass colour: one pass's transmission at normal incidence [-], 0 to 1.
    index : float
        Refractive index (Radiance's default 1.52).

    Returns
    -------
    ndarray
        T [-], the pane's transmittance with the reflections between its faces.

    References
    ----------
    .. [1] G. Ward, Radiance reference manual (``ray.html``), "Glass"; G. Ward Larson,
       R. Shakespeare, *Rendering with Radiance*, 1998, chapter 5.

    Examples
    --------
    A clear pane (t_n = 1, n = 1.52) at normal incidence: each face reflects
    r = (0.52 / 2.52)^2, and T = (1 - r) / (1 + r):

    >>> round(float(glass_transmittance(1.0, 1.0)), 4)
    0.9183
    """
    d, r_s, r_p = _glass_terms(cos_theta, transmissivity, index)
    return 0.5 * sum((1 - r) ** 2 * d / (1 - r * r * d * d) for r in (r_s, r_p))


def glass_reflectance(cos_theta, transmissivity, index=GLASS_INDEX):
    """Radiance glass's reflectance at incidence cosine ``cos_theta`` (module docstring).

    Parameters
    ----------
    cos_theta : array_like
        Cosine of the angle of incidence, either side (its absolute value is used).
    transmissivity : float or array_like
        Radiance's glass colour: one pass's transmission at normal incidence [-], 0 to 1.
    index : float
        Refractive index (Radiance's default 1.52).

    Returns
    -------
    ndarray
        R [-], the pane's reflectance with the reflections between its faces.

    References
    ----------
    .. [1] G. Ward, Radiance reference manual (``ray.html``), "Glass".

    Examples
    --------
    A clear pane at normal incidence reflects 2 r / (1 + r), r = (0.52 / 2.52)^2:

    >>> round(float(glass_reflectance(1.0, 1.0)), 4)
    0.0817
    """
    d, r_s, r_p = _glass_terms(cos_theta, transmissivity, index)
    d2 = d * d
    return 0.5 * sum(r * (1 + (1 - 2 * r) * d2) / (1 - r * r * d2) for r in (r_s, r_p))


def transmissivity_for(transmittance, index=GLASS_INDEX):
    """The glass colour (transmissivity) whose normal-incidence transmittance is given.

    Radiance's closed formula holds for n = 1.52; this solves `glass_transmittance` for any n by
    bisection.

    Parameters
    ----------
    transmittance : float
        Normal-incidence transmittance T_n [-], 0 to that of a clear pane.
    index : float
        Refractive index.

    Returns
    -------
    float
        Transmissivity t_n [-].

    Raises
    ------
    SkylightError
        For a transmittance outside 0 to a clear pane's.

    References
    ----------
    .. [1] G. Ward, Radiance reference manual (``ray.html``), "Glass": t_n = (sqrt(0.8402528435 +
       0.0072522239 T_n^2) - 0.9166530661) / 0.0036261119 / T_n for n = 1.52.

    Examples
    --------
    The manual's formula gives 0.9584 for the common 88 % transmittance:

    >>> round(transmissivity_for(0.88), 4)
    0.9584
    """
    target = float(transmittance)
    top = float(glass_transmittance(1.0, 1.0, index))
    if not 0.0 <= target <= top:
        raise SkylightError(f"transmittance {target:g} is outside 0 to {top:.4f} (a clear pane "
                            f"of index {index:g}); give a smaller one")
    low, high = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if glass_transmittance(1.0, mid, index) < target else (low, mid)
    return 0.5 * (low + high)
