"""HDR merge against synthetic truth: a known radiance map through a known response curve.

The brackets carry photon and read noise, 8-bit quantisation and clipping; the truth is the
radiance map that made them. OpenCV's CalibrateDebevec + MergeDebevec run on the same frames as
the peer.
"""

import numpy as np
import pytest

from skylight_addon.core.hdr import response as resp
from skylight_addon.core.hdr.merge import merge_bracket

from hdr_synthetic import SUN, bracket, covered, inverse_log_response, radiance_map

TIMES = 2.0 ** np.arange(-2, 13, 2) / 1000.0  # 1/4 ms .. 4 s in two-stop steps


@pytest.fixture(scope="module")
def scene():
    e = radiance_map()
    br, reader, codes = bracket(e, TIMES)
    response = resp.recover_response(br, "debevec", reader=reader)
    return e, br, reader, codes, response


def _relative_errors(rgb, truth, mask):
    scale = np.median(rgb[mask] / truth[mask])  # uncalibrated: one unknown factor
    return np.abs(rgb / scale / truth - 1.0)[mask], scale


def test_recovered_response_matches_the_true_curve(scene):
    """Debevec-Malik on Grossberg samples vs the exact inverse of the response that made the frames:
    within 0.05 in ln (5 %) over codes 20..250 and 0.01 median, after the free offset."""
    _, _, _, _, response = scene
    for c in range(3):
        truth = inverse_log_response(channel=c)
        diff = response.log_response[:, c] - truth
        diff -= np.median(diff[20:251])
        assert np.abs(diff[20:251]).max() < 0.05, c
        assert np.median(np.abs(diff[20:251])) < 0.01, c


def test_merge_within_one_percent_and_tail_well_below_opencv(scene):
    """Merged radiance vs the truth: median error < 1 % over the covered range; 95th percentile
    below half of OpenCV's CalibrateDebevec + MergeDebevec on the same bracket (and < 10 %)."""
    cv2 = pytest.importorskip("cv2")
    e, br, reader, codes, response = scene
    mask = covered(e, TIMES)
    result = merge_bracket(br, response, reader=reader)
    err, _ = _relative_errors(result.rgb, e, np.repeat(mask[..., None], 3, -1))
    imgs = [c[..., ::-1].copy() for c in codes]
    times = TIMES.astype(np.float32)
    crf = cv2.createCalibrateDebevec().process(imgs, times)
    hdr = cv2.createMergeDebevec().process(imgs, times, crf)[..., ::-1]
    cv_err, _ = _relative_errors(hdr, e, np.repeat(mask[..., None], 3, -1))
    median, p95, cv_p95 = np.median(err), np.percentile(err, 95), np.percentile(cv_err, 95)
    print(f"skylight median {median:.4f} p95 {p95:.4f}; OpenCV median {np.median(cv_err):.4f} "
          f"p95 {cv_p95:.4f}")
    assert median < 0.01
    assert p95 < 0.10
    assert p95 < 0.5 * cv_p95


def test_clipped_region_flagged_exactly_with_lower_bound(scene):
    """The saturation mask equals the synthetic sun (saturated in every frame) pixel for pixel, and
    the value there is the shortest exposure's full scale, 1 / H_0 (the response is 1 at the
    highest trusted code and constant above): a lower bound far below the true radiance."""
    e, br, reader, _, response = scene
    result = merge_bracket(br, response, reader=reader)
    truth = np.zeros(e.shape[:2], dtype=bool)
    truth[SUN] = True
    assert np.array_equal(result.saturated, truth)
    assert np.all(reader(br.frames[0])[SUN] == 255)
    np.testing.assert_allclose(result.rgb[SUN], 1.0 / br.frames[0].relative_exposure, rtol=1e-5)
    assert np.all(result.rgb[SUN] < e[SUN])


def test_deghosting_falls_back_to_best_exposed_frame():
    """A cloud (3x brighter) present in one short frame only: with deghosting the block's merged
    value stays within 5 % of the static truth; the plain average is pulled off by it."""
    e = radiance_map()
    block = (slice(60, 100), slice(150, 190))

    def cloud(j, x):
        if j == 3:
            x = x.copy()
            x[block] *= 3.0
        return x

    br, reader, _ = bracket(e, TIMES, modify=cloud)
    response = resp.recover_response(br, "debevec", reader=reader)
    mask = covered(e, TIMES)
    region = np.zeros(mask.shape, dtype=bool)
    region[block] = True
    region &= mask
    sel = np.repeat(region[..., None], 3, -1)
    static = np.repeat((mask & ~region)[..., None], 3, -1)
    on = merge_bracket(br, response, deghost=True, reader=reader)
    off = merge_bracket(br, response, deghost=False, reader=reader)
    _, scale_on = _relative_errors(on.rgb, e, static)
    _, scale_off = _relative_errors(off.rgb, e, static)
    err_on = np.median(np.abs(on.rgb[sel] / scale_on / e[sel] - 1))
    err_off = np.median(np.abs(off.rgb[sel] / scale_off / e[sel] - 1))
    assert on.ghost[region].mean() > 0.5
    assert err_on < 0.05
    assert err_off > 2 * err_on


def test_robertson_agrees_with_the_true_curve(scene):
    """Robertson et al. 2003 vs the exact inverse response: within 0.08 ln over codes 30..245."""
    _, br, reader, _, _ = scene
    response = resp.recover_response(br, "robertson", reader=reader)
    truth = inverse_log_response(channel=1)
    diff = response.log_response[:, 1] - truth
    diff -= np.median(diff[30:246])
    assert np.abs(diff[30:246]).max() < 0.08


def test_alignment_finds_known_shifts_and_merge_uses_them():
    """Frames of a textured scene shifted by known whole pixels (hand-held): median threshold
    bitmaps find each shift, and the aligned merge is within 1 % (median) of the static truth
    (the unaligned one, even deghosted, is about 1.7 % off)."""
    from skylight_addon.core.hdr.align import find_shift, _grey

    from scipy import ndimage

    rng = np.random.default_rng(7)
    texture = ndimage.gaussian_filter(rng.standard_normal((200, 260)), 4.0)
    base = np.exp(texture / texture.std())[..., None] * np.linspace(1.0, 8.0, 260)[None, :, None]
    base = base * np.array([0.9, 1.0, 1.2])
    shifts = [(3, -5), (0, 0), (0, 0), (-4, 2)]

    def moved(j, x):
        dy, dx = shifts[j]
        return np.roll(x, (-dy, -dx), axis=(0, 1))

    times = np.array([1 / 400, 1 / 100, 1 / 25, 1 / 6])
    br, reader, codes = bracket(base, times, modify=moved)
    ref = _grey(codes[2])
    assert [find_shift(ref, _grey(c)) for c in codes] == shifts
    response = resp.ResponseCurve(np.stack([inverse_log_response(channel=c) for c in range(3)], 1),
                                  "true")
    merged = merge_bracket(br, response, align=True, reader=reader)
    inner = (slice(10, -10), slice(10, -10))
    err, _ = _relative_errors(merged.rgb[inner], base[inner], np.ones(base[inner].shape, bool))
    assert np.median(err) < 0.01
