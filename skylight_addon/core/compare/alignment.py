"""A residual misregistration between a captured picture and a render, by image correlation.

A matched render shares the photograph's header geometry, but the photograph may not: its lens
centre can be a few pixels off the calibration's, the camera turned a little about its axis. A
wrong circle or rotation alone moves the statistics of every region. The misregistration is
modelled as a rotation by ``rotation_deg`` about the image-circle centre followed by a shift of
``(shift_x_px, shift_y_px)``: the captured picture shows the render's content so moved.

It is measured on the logarithm of luminance (what the eye compares, and what keeps a window's
edge from outweighing everything else), weighted to nothing toward the image circle (whose edge
is the same in both pictures and would pin the shift to zero):

1. a first estimate by phase correlation: of the pictures in Cartesian coordinates for the
   shift, then of the pictures resampled in polar coordinates about the centre for the
   rotation (a circular shift along the angle there; the cross-power spectra of every radius
   summed); each peak located to a fraction of a sample by a parabola through its neighbours;
2. the estimate refined by maximising the correlation of the two pictures (Gauss-Newton on the
   weighted squared difference of the logarithms, with a gain and an offset between them, the
   luminance blurred by 2, then 1, then half a pixel): phase correlation alone is biased
   toward the pixel grid's own whole steps by up to a sample on pictures as smooth as rooms,
   and unblurred pictures toward fractional shifts (resampling smooths a render's noise at
   those only), the refinement on blurred pictures is neither.

``correlation`` is the weighted correlation coefficient of the two logarithms once aligned: near
1 where the pictures agree but for the motion, low where they do not (then the figures mean
little). Numpy's FFT and SciPy's interpolation only.

References
----------
1. C. D. Kuglin, D. C. Hines, "The phase correlation image alignment method", Proc. IEEE
   Conf. on Cybernetics and Society (1975) 163-165.
2. B. S. Reddy, B. N. Chatterji, "An FFT-based technique for translation, rotation, and
   scale-invariant image registration", IEEE Trans. Image Processing 5 (1996) 1266-1271.
3. B. D. Lucas, T. Kanade, "An iterative image registration technique with an application to
   stereo vision", Proc. 7th IJCAI (1981) 674-679.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..errors import SkylightError

#: Part of the circle's radius [1] where the weights fall from 1 to 0.
TAPER = (0.6, 0.85)
#: Radii of the polar resampling [fractions of the circle radius].
POLAR_RADII = (0.1, 0.9)
#: Frequency where the phase correlation's weights fall to 1/e [cycles per sample].
LOW_PASS = 0.125
#: Blur of the refinement's passes, coarse to fine [px].
BLURS_PX = (2.0, 1.0, 0.5)
#: Gauss-Newton steps per pass at most; a pass ends when a step moves less than STEP_PX.
STEPS = 12
STEP_PX = 1e-3
#: A motion beyond this part of the circle's radius is no residual misregistration: the
#: pictures do not correlate (a measurement that gets there stops, unmeasured) [1].
MAX_MOTION = 0.15
#: Aligned pictures whose logarithms correlate less than this are too noisy or too unlike
#: for the motion found to mean anything: unmeasured [1].
MIN_CORRELATION = 0.8


@dataclass(frozen=True)
class Misregistration:
    """How far a render's content is from the captured picture's (module doc).

    Attributes
    ----------
    shift_x_px, shift_y_px : float
        Shift of the content to the right and down [px].
    rotation_deg : float
        Rotation about ``centre_px``, counter-clockwise as the picture is seen [deg].
    centre_px : (float, float)
        The image-circle centre [px from the left / top edges].
    radius_px : float
        The image-circle radius [px].
    correlation : float
        Weighted correlation coefficient of the two pictures' logarithms once aligned [1].

    The motion is NaN when the pictures do not correlate enough to be aligned (the motion
    found runs beyond ``MAX_MOTION`` of the radius, or the aligned pictures' correlation is
    below ``MIN_CORRELATION``): :attr:`measured` is False.
    """

    shift_x_px: float
    shift_y_px: float
    rotation_deg: float
    centre_px: tuple
    radius_px: float
    correlation: float = 1.0

    @property
    def measured(self):
        """False when the pictures did not correlate enough to measure a motion."""
        return bool(np.isfinite(self.rotation_deg))

    @property
    def largest_px(self):
        """The largest displacement inside the image circle [px]: the shift plus the rotation's
        arc at the circle."""
        return math.hypot(self.shift_x_px, self.shift_y_px) + \
            abs(math.radians(self.rotation_deg)) * self.radius_px

    def as_dict(self):
        return {"shift_x_px": self.shift_x_px, "shift_y_px": self.shift_y_px,
                "rotation_deg": self.rotation_deg, "largest_displacement_px": self.largest_px,
                "centre_px": list(self.centre_px), "correlation": self.correlation}

    def then(self, shift_x_px, shift_y_px, rotation_deg):
        """This motion followed by a rotation about the centre and then a shift."""
        c, s = math.cos(math.radians(rotation_deg)), math.sin(math.radians(rotation_deg))
        sx, sy = self.shift_x_px, self.shift_y_px
        # turning the moved content about the centre also turns the shift so far
        return Misregistration(c * sx + s * sy + shift_x_px, -s * sx + c * sy + shift_y_px,
                               self.rotation_deg + rotation_deg, self.centre_px, self.radius_px,
                               self.correlation)

    def source_positions(self, shape):
        """For each pixel (row, column) of a picture of ``shape`` (H, W), where its content
        lies in the render (float row, column indices, pixel centres at integers)."""
        rows, cols = np.mgrid[0:shape[0], 0:shape[1]].astype(np.float64) + 0.5
        cx, cy = self.centre_px
        a = cols - cx - self.shift_x_px
        b = cy - rows + self.shift_y_px
        c, s = math.cos(math.radians(self.rotation_deg)), math.sin(math.radians(self.rotation_deg))
        a0, b0 = c * a + s * b, -s * a + c * b
        return cy - b0 - 0.5, cx + a0 - 0.5

    def apply(self, values, order=1, fill=np.nan):
        """``values`` (H, W) or (H, W, C) of the render, moved onto the captured picture
        (bilinear, or nearest with ``order`` 0); ``fill`` where they come from outside it."""
        from scipy.ndimage import map_coordinates  # optional wheel (core.optional)

        data = np.asarray(values)
        row, col = self.source_positions(data.shape[:2])
        planes = data[..., None] if data.ndim == 2 else data
        out = np.stack([map_coordinates(planes[..., k].astype(np.float64), [row, col],
                                        order=order, mode="constant", cval=np.nan)
                        for k in range(planes.shape[-1])], axis=-1)
        out = np.where(np.isfinite(out), out, fill)
        return out[..., 0] if data.ndim == 2 else out


def _floored(luminance, inside):
    """Luminance [cd/m2] no lower than a thousandth of the circle's median (the logarithm of
    a black pixel would outweigh everything), NaN as that floor."""
    values = np.asarray(luminance, dtype=np.float64)
    lit = values[inside & np.isfinite(values) & (values > 0)]
    if lit.size < 64:
        raise SkylightError("too few lit pixels in the image circle to align the pictures")
    floor = 1e-3 * float(np.median(lit))
    return np.maximum(np.nan_to_num(values, nan=floor), floor)


def _weights(model):
    a, b = model.pixel_coords()
    rho = np.hypot(a, b)
    lo, hi = TAPER
    t = np.clip((hi - rho) / (hi - lo), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * t)


def _peak(corr):
    """(offset along each axis [samples], height) of the largest value of a circular
    correlation, refined by a parabola through it and its two neighbours on each axis."""
    index = np.unravel_index(int(np.argmax(corr)), corr.shape)
    offsets = []
    for axis, i in enumerate(index):
        n = corr.shape[axis]
        at = list(index)
        values = []
        for step in (-1, 0, 1):
            at[axis] = (i + step) % n
            values.append(corr[tuple(at)])
        left, mid, right = values
        denom = left - 2 * mid + right
        frac = 0.5 * (left - right) / denom if denom < 0 else 0.0
        offset = i + float(np.clip(frac, -0.5, 0.5))
        offsets.append(offset - n if offset > n / 2 else offset)
    return offsets, float(corr[index])


def _phase_correlation(a, b, axes):
    """Normalised cross-power correlation of ``a`` against ``b`` over ``axes`` (the other axis,
    if any, summed before normalising): its peak is where ``a`` shows ``b`` moved.

    The normalised spectrum is weighted by a Gaussian falling to 1/e at an eighth of the
    sampling frequency: the highest frequencies hold the pixel grid, which both pictures share
    unmoved (and resampling imprints on both alike), and noise."""
    fa = np.fft.fftn(a, axes=axes)
    fb = np.fft.fftn(b, axes=axes)
    cross = fa * np.conj(fb)
    if len(axes) < cross.ndim:
        cross = cross.sum(axis=tuple(k for k in range(cross.ndim) if k not in axes))
    cross /= np.maximum(np.abs(cross), 1e-30)
    band = np.ones(cross.shape)
    for axis, n in enumerate(cross.shape):
        freq = np.fft.fftfreq(n)
        shape = [1] * cross.ndim
        shape[axis] = n
        band = band * np.exp(-(freq / LOW_PASS) ** 2).reshape(shape)
    corr = np.real(np.fft.ifftn(cross * band))
    return corr / band.mean()


def _polar(values, model, n_angles, n_radii):
    from scipy.ndimage import map_coordinates  # optional wheel (core.optional)

    radii = np.linspace(*POLAR_RADII, n_radii)
    angles = 2 * np.pi * np.arange(n_angles) / n_angles
    a = radii[:, None] * np.cos(angles)[None, :]
    b = radii[:, None] * np.sin(angles)[None, :]
    cols = model.cx + a * model.rx - 0.5
    rows = model.cy - b * model.ry - 0.5
    return map_coordinates(values, [rows, cols], order=1, mode="nearest")


def measure_misregistration(captured_cd_m2, simulated_cd_m2, model, progress=None):
    """The :class:`Misregistration` of a render against a captured picture (module doc).

    Parameters
    ----------
    captured_cd_m2, simulated_cd_m2 : array_like (H, W)
        The two pictures' luminance [cd/m2] (NaN where a picture has none).
    model : core.fisheye.FisheyeModel
        Their geometry (the image circle, centre and radius).
    progress : callable, optional
        ``progress(fraction)`` after each stage; an exception it raises cancels.

    Returns
    -------
    Misregistration
    """
    step = progress or (lambda fraction: None)
    inside = model.inside_mask()
    reference = _floored(captured_cd_m2, inside)
    moving = _floored(simulated_cd_m2, inside)
    weights = _weights(model)
    estimate = _first_estimate(np.log10(reference), np.log10(moving), weights, model)
    step(0.25)
    for k, blur in enumerate(BLURS_PX):
        if estimate.largest_px > MAX_MOTION * estimate.radius_px:
            return Misregistration(math.nan, math.nan, math.nan, estimate.centre_px,
                                   estimate.radius_px, math.nan)
        estimate = _refined(reference, moving, weights, estimate, blur)
        step(0.25 + 0.75 * (k + 1) / len(BLURS_PX))
    if estimate.largest_px > MAX_MOTION * estimate.radius_px:
        return Misregistration(math.nan, math.nan, math.nan, estimate.centre_px,
                               estimate.radius_px, math.nan)
    reference, moved = np.log10(reference), np.log10(estimate.apply(moving))
    keep = np.isfinite(moved) & (weights > 0)
    w = weights[keep]
    x, y = reference[keep], moved[keep]
    x, y = x - np.sum(w * x) / w.sum(), y - np.sum(w * y) / w.sum()
    r = float(np.sum(w * x * y) / math.sqrt(np.sum(w * x * x) * np.sum(w * y * y) + 1e-300))
    if r < MIN_CORRELATION:
        return Misregistration(math.nan, math.nan, math.nan, estimate.centre_px,
                               estimate.radius_px, r)
    return Misregistration(estimate.shift_x_px, estimate.shift_y_px, estimate.rotation_deg,
                           estimate.centre_px, estimate.radius_px, r)


def _first_estimate(reference, moving, weights, model):
    """Step 1 of the module doc: the shift, then the rotation, by phase correlation."""
    radius = 0.5 * (model.rx + model.ry)
    estimate = Misregistration(0.0, 0.0, 0.0, (model.cx, model.cy), radius)

    def centred(values):
        return (values - np.sum(values * weights) / np.sum(weights)) * weights

    (dy, dx), _ = _peak(_phase_correlation(centred(reference), centred(moving), axes=(0, 1)))
    estimate = estimate.then(dx, dy, 0.0)
    n_angles = int(2 ** math.ceil(math.log2(max(64.0, 2 * math.pi * radius))))
    n_radii = max(8, int(radius * (POLAR_RADII[1] - POLAR_RADII[0])))
    radial = np.hanning(n_radii + 2)[1:-1, None]
    moved = estimate.apply(moving)
    polar = []
    for values in (reference, np.where(np.isfinite(moved), moved, reference)):
        p = _polar(values, model, n_angles, n_radii)
        polar.append((p - p.mean(axis=1, keepdims=True)) * radial)
    (offset,), _ = _peak(_phase_correlation(*polar, axes=(1,)))
    return estimate.then(0.0, 0.0, 360.0 * offset / n_angles)


def _refined(reference, moving, weights, estimate, blur_px):
    """Step 2 of the module doc at one blur: Gauss-Newton steps on the shift, the rotation,
    and a gain and offset between the logarithms, until a step moves less than STEP_PX. The
    luminance is blurred and moved as it is (linear), as a lens and a pixel integrate it, and
    compared in logarithms."""
    from scipy.ndimage import gaussian_filter  # optional wheel (core.optional)

    ref = np.log10(gaussian_filter(reference, blur_px) if blur_px else reference)
    mov = gaussian_filter(moving, blur_px) if blur_px else moving
    rows, cols = np.mgrid[0:ref.shape[0], 0:ref.shape[1]].astype(np.float64) + 0.5
    cx, cy = estimate.centre_px
    gain = 1.0
    for _ in range(STEPS):
        moved = np.log10(estimate.apply(mov))
        grad_y, grad_x = np.gradient(np.where(np.isfinite(moved), moved, ref))
        keep = np.isfinite(moved) & (weights > 0)
        w = np.sqrt(weights[keep])
        gx, gy = grad_x[keep], grad_y[keep]
        # the content displaced by (dx + phi (y - cy), dy - phi (x - cx)) [px; phi in rad]
        turn = gx * (rows[keep] - cy) - gy * (cols[keep] - cx)
        basis = np.stack([-gain * gx, -gain * gy, -gain * turn, moved[keep],
                          np.ones_like(gx)], axis=1)
        solution, *_ = np.linalg.lstsq(basis * w[:, None], ref[keep] * w, rcond=None)
        dx, dy, phi, gain = (float(v) for v in solution[:4])
        estimate = estimate.then(dx, dy, math.degrees(phi))
        moved_px = math.hypot(dx, dy) + abs(phi) * estimate.radius_px
        if moved_px < STEP_PX or estimate.largest_px > MAX_MOTION * estimate.radius_px:
            break
    return estimate
