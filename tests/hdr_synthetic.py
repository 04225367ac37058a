"""Synthetic exposure brackets with a known radiance map and a known camera response (test helper)."""

from pathlib import Path

import numpy as np

from skylight_addon.core.hdr.frames import Bracket, Frame

SUN = (slice(10, 30), slice(200, 230))


def camera_response(x, channel):
    """A non-trivial display response: gamma 2.2 blended with an S-curve, different per channel."""
    y = np.clip(x, 0.0, 1.0) ** (1.0 / (2.0 + 0.2 * channel))
    return 0.65 * y + 0.35 * (3.0 * y ** 2 - 2.0 * y ** 3)


def inverse_log_response(levels=256, channel=1):
    """ln of the exposure x that gives each code (the response's exact inverse), normalised at 255."""
    xs = np.linspace(0.0, 1.0, 400001)
    f = camera_response(xs, channel)
    inv = np.interp(np.arange(levels) / (levels - 1.0), f, xs)
    return np.log(np.maximum(inv, 1e-12)) - np.log(inv[-1])


def radiance_map(height=160, width=240):
    """Relative radiance: a log ramp over five decades with texture and colour, plus a 'sun'."""
    xs = np.linspace(0.0, 1.0, width)[None, :]
    ys = np.linspace(0.0, 1.0, height)[:, None]
    log_e = -3.0 + 5.0 * xs + 0.3 * np.sin(ys * 20.0)
    e = np.stack([0.8 * 10 ** log_e, 10 ** log_e, 1.3 * 10 ** log_e], axis=-1)
    e[SUN] = 1e5
    return e


def bracket(radiance, times, seed=1, read_noise=1e-3, full_well=4e4, modify=None):
    """8-bit frames of ``radiance`` at exposure ``times`` [s]: photon + read noise, quantised, clipped.

    Noise: a full well of 4e4 electrons at full scale (a full-frame DSLR at base ISO) and read
    noise of 0.1 % of full scale.

    ``modify(j, x)`` may change frame j's exposure x (e.g. a moving cloud). Returns
    (Bracket, reader, codes list).
    """
    rng = np.random.default_rng(seed)
    h, w = radiance.shape[:2]
    codes, frames = [], []
    for j, t in enumerate(times):
        x = radiance * t
        if modify is not None:
            x = modify(j, x)
        x = x + np.sqrt(np.clip(x, 0, None) / full_well) * rng.standard_normal(x.shape)
        x = x + read_noise * rng.standard_normal(x.shape)
        z = np.stack([camera_response(x[..., c], c) for c in range(3)], axis=-1)
        codes.append(np.clip(np.round(255.0 * z), 0, 255).astype(np.uint8))
        frames.append(Frame(path=Path(f"synthetic_{j:02d}.png"), exposure_time_s=float(t),
                            f_number=None, iso=None, width=w, height=h, bit_depth=8))
    table = {f.path: c for f, c in zip(frames, codes)}
    return Bracket(frames), (lambda f: table[f.path]), codes


def covered(radiance, times, low=0.01, high=0.9):
    """Pixels some frame exposes between ``low`` and ``high`` of full scale in every channel."""
    mask = np.zeros(radiance.shape[:2], dtype=bool)
    for t in times:
        x = radiance * t
        mask |= (x.max(axis=-1) < high) & (x.min(axis=-1) > low)
    return mask
