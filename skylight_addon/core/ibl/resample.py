"""Fisheye picture -> equirectangular world texture (DESIGN.md's Cycles mapping), flux preserved.

Each texel holds the solid-angle-weighted mean luminance of the picture over the texel's
footprint: the footprint is supersampled (``s x s`` sub-samples weighted by their solid angle,
``sin(theta)``), each sub-sample taking the value of the picture's pixel it falls in (the
picture as the piecewise-constant function it is). Bright concentrated parts (above the top
0.2 percent of the sphere by solid angle) are not sampled but scattered: each of their pixels is
cut into sub-pixels carrying their exact share of its flux, and the texel that receives a
sub-pixel gains its flux on the reference sensor (horizontal for a sky dome, the axis for a
vertical view) over the texel's cosine-weighted solid angle, so that a sun of a few pixels keeps
its share of that illuminance exactly.

Directions the picture does not cover take the fill: a uniform ground of reflectance rho_g lit
by the picture's horizontal illuminance (L = rho_g E_h / pi; the default for sky domes), black
(the default for a vertical view: the building behind the camera), or a second picture.
"""

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..constants import K_LM_PER_W
from ..equirect import direction_to_pixel, row_solid_angles_sr
from ..errors import SkylightError
from ..fisheye import default_normal, illuminance_lux
from ..image_limits import check_texture_width
from ..photometry import relative_luminance
from .sources import percentile_threshold

#: Share of the sphere's solid angle above which pixels are scattered instead of sampled.
SCATTER_FRACTION = 0.002
#: Threads sampling blocks of texture rows at once.
THREADS = max(1, min(2, os.cpu_count() or 1))


@dataclass
class Fill:
    """What covers the directions outside the picture: 'ground', 'black' or 'image'."""

    kind: str = "ground"
    ground_reflectance: float = 0.2
    model: object = None
    rgb: np.ndarray = None

    def __post_init__(self):
        if self.kind not in ("ground", "black", "image"):
            raise SkylightError(f"fill must be 'ground', 'black' or 'image', got {self.kind!r}")
        if self.kind == "image" and (self.model is None or self.rgb is None):
            raise SkylightError("an 'image' fill needs a second picture and its geometry")
        if not 0.0 <= float(self.ground_reflectance) <= 1.0:
            raise SkylightError(f"ground reflectance must be in [0, 1], got "
                                f"{self.ground_reflectance}")


@dataclass
class Resampled:
    """The world texture and what went into it."""

    texture: np.ndarray
    fill_luminance_cd_m2: float
    info: dict = field(default_factory=dict)


def texel_moments(width, height):
    """Exact integral of the unit direction over each equirectangular texel [sr].

    Parameters
    ----------
    width, height : int
        The texture's size [texels] (Cycles' mapping, row 0 at the zenith).

    Returns
    -------
    ndarray (height, width, 3)
        The integral of (x, y, z) d omega over each texel; their dot product with a unit normal
        is the texel's projected solid angle on that side.

    Examples
    --------
    The upper half's z-moments sum to pi, the projected solid angle of the hemisphere:

    >>> import math
    >>> round(float(texel_moments(32, 16)[:8, :, 2].sum()) / math.pi, 12)
    1.0
    """
    t = np.pi * np.arange(height + 1) / height
    a = (t / 2 - np.sin(2 * t) / 4)
    a = a[1:] - a[:-1]                      # int sin^2
    bz = np.sin(t) ** 2 / 2
    bz = bz[1:] - bz[:-1]                   # int sin cos
    u = np.arange(width + 1) / width
    phi = np.pi - 2 * np.pi * u             # decreasing with u
    phi_b, phi_a = phi[:-1], phi[1:]        # phi_b > phi_a
    mx = a[:, None] * (np.sin(phi_b) - np.sin(phi_a))[None, :]
    my = a[:, None] * (np.cos(phi_a) - np.cos(phi_b))[None, :]
    mz = bz[:, None] * (phi_b - phi_a)[None, :]
    return np.stack([mx, my, mz], axis=-1)


def texture_illuminance_lux(texture, normal=(0.0, 0.0, 1.0)):
    """Illuminance on a sensor from an equirectangular texture of L / K.

    Parameters
    ----------
    texture : ndarray (H, W, 3)
        Radiance L / K [W/(sr m2)] (Cycles' mapping).
    normal : array_like (3,)
        The direction the sensor faces (world axes), not necessarily unit.

    Returns
    -------
    float
        E = K sum(Y max(0, m . n)) [lx] over the texels' moments m (`texel_moments`).

    Examples
    --------
    A uniform sky of 179 cd/m2 (L / K = 1) gives pi x 179 lx on a horizontal sensor:

    >>> import math, numpy as np
    >>> round(texture_illuminance_lux(np.ones((16, 32, 3))) / (math.pi * 179.0), 9)
    1.0
    """
    h, w = texture.shape[:2]
    m = texel_moments(w, h)
    y = relative_luminance(texture)
    n = np.asarray(normal, dtype=np.float64)
    return float(K_LM_PER_W * np.sum(y * np.clip(m @ (n / np.linalg.norm(n)), 0, None)))


def _lookup(model, img, dirs):
    """Values of ``img`` at world directions (N, 3) by the pixel they fall in; coverage mask
    (False outside the image circle or the frame)."""
    row, col = model.pixel_of_directions(dirs)
    # inside the image circle and inside the frame (a circle the frame crops covers less)
    ok = np.isfinite(row)
    r = np.floor(np.where(ok, row, 0)).astype(np.int64)
    c = np.floor(np.where(ok, col, 0)).astype(np.int64)
    ok &= (r >= 0) & (r < model.height) & (c >= 0) & (c < model.width)
    vals = img[np.clip(r, 0, model.height - 1), np.clip(c, 0, model.width - 1)]
    return np.where(ok[:, None], vals, 0.0), ok


def _lookup_upward(model, img, theta, phi):
    """``_lookup`` for a picture whose optical axis is the zenith, separably in (theta, phi).

    The image-plane radius depends on the polar angle alone and the image-plane angle on the
    azimuth alone (the image's right and up vectors are horizontal), so no per-sample
    trigonometry is needed. ``theta`` (R, s) and ``phi`` (W, s) [rad]; returns values and mask
    flattened in the order (R, W, s, s) like the generic path.
    """
    right, up, _ = model.frame
    tmax = model.projection.theta_max_rad
    inside = theta <= tmax + 1e-12
    rho = np.where(inside, model.projection.radius(np.minimum(theta, tmax)), 0.0)
    cos_psi = np.cos(phi) * right[0] + np.sin(phi) * right[1]
    sin_psi = np.cos(phi) * up[0] + np.sin(phi) * up[1]
    px = model.cx + model.rx * rho[:, None, :, None] * cos_psi[None, :, None, :]
    py = model.cy - model.ry * rho[:, None, :, None] * sin_psi[None, :, None, :]
    ok = np.broadcast_to(inside[:, None, :, None], px.shape).ravel()
    c = np.clip(np.floor(px).astype(np.int64), 0, model.width - 1).ravel()
    r = np.clip(np.floor(py).astype(np.int64), 0, model.height - 1).ravel()
    ok = ok & (np.floor(px).ravel() >= 0) & (np.floor(px).ravel() < model.width) & \
        (np.floor(py).ravel() >= 0) & (np.floor(py).ravel() < model.height)
    vals = img[r, c]
    return np.where(ok[:, None], vals, 0.0), ok


def to_equirect(model, rgb, width=2048, fill=None, supersample=None, horizontal_lux=None):
    """Resample a fisheye picture into an equirect world texture (module docstring).

    Parameters
    ----------
    model : FisheyeModel
    rgb : ndarray (H, W, 3)
        Scene-linear radiance L / K [W/(sr m2)].
    width : int
        Texture width [texels]; the height is width / 2.
    fill : Fill
        Uncovered directions (default: ground rho_g = 0.2 for an upward view, black otherwise).
    supersample : int, optional
        Sub-samples per texel along each axis (default: from the picture's and texture's
        resolutions, at least 2).
    horizontal_lux : float, optional
        E_h lighting the ground fill [lx] (default: the picture's own, Eq. 1).

    Returns
    -------
    Resampled
        The texture (width / 2, width, 3) of L / K [W/(sr m2)], the fill's luminance [cd/m2]
        and the resampling's record.

    Raises
    ------
    SkylightError
        For a texture width out of range or odd.
    """
    width = check_texture_width(width, "texture width")
    if width % 2:
        raise SkylightError(f"texture width must be an even number >= 8, got {width}")
    height = width // 2
    if fill is None:
        fill = Fill("ground" if model.axis[2] > 0.999 else "black")
    rgb = np.asarray(rgb, dtype=np.float64)
    omega, _ = model.geometry()
    lum = K_LM_PER_W * relative_luminance(rgb)
    e_h = illuminance_lux(model, rgb, (0, 0, 1)) if horizontal_lux is None else horizontal_lux
    fill_lum = fill.ground_reflectance * e_h / math.pi if fill.kind == "ground" else 0.0
    # split: bright concentrated parts are scattered, the rest sampled
    cap = percentile_threshold(np.where(omega > 0, lum, 0), omega, SCATTER_FRACTION)
    scale = np.where(lum > cap, cap / np.where(lum > 0, lum, 1), 1.0)
    base = rgb * scale[..., None]
    excess = rgb - base
    # sub-samples: fine enough that each is smaller than about half a picture pixel
    pixel_rad = model.projection.theta_max_rad / model.rx * 1.2
    texel_rad = math.pi / height
    s = supersample or int(min(8, max(2, math.ceil(2 * texel_rad / pixel_rad))))
    tex = np.zeros((height, width, 3))
    last_row = height
    if model.axis[2] > 1 - 1e-12 and fill.kind != "image":
        # a sky dome: rows wholly beyond the circle hold the fill only
        edge = model.projection.theta_max_rad + 2 * pixel_rad
        last_row = min(height, math.ceil(edge / texel_rad) + 1)
        below = np.arange(last_row, height)
        rows_fill = np.where(((below + 0.0) * texel_rad)[:, None] >= math.pi / 2,
                             fill_lum / K_LM_PER_W, 0.0)
        tex[last_row:] = rows_fill[:, :, None]
    sampler = _RowSampler(model, base, fill, fill_lum, tex, s, last_row)
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        list(pool.map(sampler.sample, range(0, last_row, sampler.block)))
    tex += _scatter(model, excess, omega, width, height, default_normal(model))
    info = {"texture_width": width, "supersample": s, "scatter_cap_cd_m2": float(cap),
            "fill": fill.kind, "ground_reflectance": fill.ground_reflectance,
            "fill_luminance_cd_m2": fill_lum, "image_horizontal_lux": e_h}
    return Resampled(tex.astype(np.float32), fill_lum, info)


class _RowSampler:
    """Samples the picture ``base`` (H, W, 3) [W/(sr m2)] into the texture ``tex`` (height,
    width, 3) rows up to ``last_row``, in blocks of rows that are independent (two at once):
    ``s`` x ``s`` sub-samples a texel, weighted by their solid angle, the ``fill`` where the
    picture does not look (``fill_lum`` [cd/m2] below the horizon for a ground fill)."""

    def __init__(self, model, base, fill, fill_lum, tex, s, last_row):
        self.model, self.base, self.fill, self.fill_lum = model, base, fill, fill_lum
        self.tex, self.s, self.last_row = tex, s, last_row
        self.height, self.width = tex.shape[:2]
        self.sub = (np.arange(s) + 0.5) / s
        self.block = max(1, 1_000_000 // (self.width * s * s))
        self.upward = model.axis[2] > 1 - 1e-12

    def sample(self, r0):
        """Texture rows r0 up to a block of them."""
        s, width, height, fill = self.s, self.width, self.height, self.fill
        r1 = min(self.last_row, r0 + self.block)
        rows = np.arange(r0, r1)
        theta = (np.pi / height) * (rows[:, None] + self.sub[None, :])          # (R, s)
        phi = np.pi - 2 * np.pi * ((np.arange(width)[:, None] + self.sub[None, :]) / width)
        st, ct = np.sin(theta), np.cos(theta)
        shape = (r1 - r0, width, s, s)
        flat = None
        if self.upward and fill.kind != "image":
            vals, ok = _lookup_upward(self.model, self.base, theta, phi)
        else:
            flat = np.stack(np.broadcast_arrays(
                st[:, None, :, None] * np.cos(phi)[None, :, None, :],
                st[:, None, :, None] * np.sin(phi)[None, :, None, :],
                ct[:, None, :, None] * np.ones_like(phi)[None, :, None, :]), axis=-1)
            flat = flat.reshape(-1, 3)
            vals, ok = _lookup(self.model, self.base, flat)
        if fill.kind == "image":
            v2, ok2 = _lookup(fill.model, np.asarray(fill.rgb, dtype=np.float64), flat)
            vals = np.where(ok[:, None], vals, np.where(ok2[:, None], v2, 0.0))
        elif fill.kind == "ground":
            below = np.broadcast_to((ct < 0)[:, None, :, None], shape).reshape(-1, 1)
            vals = np.where(ok[:, None], vals, np.where(below, self.fill_lum / K_LM_PER_W, 0.0))
        # sub-samples weighted by their solid angle, sin(theta): each sub-row's share
        share = st / (s * st.sum(axis=1, keepdims=True))
        self.tex[r0:r1] = np.einsum("rwklc,rk->rwc", vals.reshape(shape + (3,)), share)


def _scatter(model, excess, omega, width, height, normal, n_sub=4):
    """Texture of the excess's flux, each sub-pixel's exact share deposited into its texel."""
    out = np.zeros((height, width, 3))
    ey = relative_luminance(excess)
    rows, cols = np.nonzero((ey > 0) & (omega > 0))
    if rows.size == 0:
        return out
    d, w = model.pixel_subsamples(rows, cols, n_sub)
    wsum = w.sum(axis=1, keepdims=True)
    # sub-pixels share the pixel's exact solid angle in proportion to their density
    share = np.where(wsum > 0, w / np.where(wsum > 0, wsum, 1), 0.0)
    flux = excess[rows, cols][:, None, :] * (omega[rows, cols][:, None] * share)[..., None]
    dirs = d.reshape(-1, 3)
    tr, tc = direction_to_pixel(dirs, width, height)
    idx = tr * width + tc
    f = flux.reshape(-1, 3)
    # a sub-pixel moved to its texel keeps its flux on the reference sensor: weight by its own
    # cosine over the texel's cosine-weighted solid angle (solid angle where that is ~0)
    n = np.asarray(normal, dtype=np.float64)
    proj = np.clip(texel_moments(width, height) @ n, 0.0, None).reshape(-1)
    omega_t = np.broadcast_to(row_solid_angles_sr(width, height)[:, None],
                              (height, width)).reshape(-1)
    use_cos = proj[idx] > 1e-3 * omega_t[idx]
    cos_k = np.clip(dirs @ n, 0.0, None)
    weight = np.where(use_cos, cos_k / np.where(use_cos, proj[idx], 1.0), 1.0 / omega_t[idx])
    for c in range(3):
        out.reshape(-1, 3)[:, c] += np.bincount(idx, weights=f[:, c] * weight,
                                                minlength=width * height)
    return out
