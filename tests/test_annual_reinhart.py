"""The Reinhart sky subdivision against Radiance's own reinhart.cal, run by rcalc (pyradiance).

rcalc evaluates reinhart.cal's ``rbin`` for 200 000 directions spread over the sphere; every
direction must fall in the patch that ``patch_of_direction`` gives, for MF 1, 2 and 4. The
patch counts are reinhart.cal's ``Nrbins``. The solid angles are checked against the share of
a million uniformly random directions that rcalc puts in each patch (a Monte Carlo estimate
independent of the formula), and the centres against the patch rcalc finds for them.
"""

import subprocess

import numpy as np
import pytest

from skylight_addon.core.annual import reinhart
from skylight_addon.core.equirect import texel_solid_angles_sr

from scripts.validation.radiance import fibonacci_directions, radiance_env, radiance_tool


def rcalc_bins(directions, mf, expression="rbin"):
    """reinhart.cal's value of ``expression`` for each direction (rcalc -e MF:mf)."""
    text = "\n".join(f"{x:.12f} {y:.12f} {z:.12f}" for x, y, z in directions) + "\n"
    out = subprocess.run([radiance_tool("rcalc"), "-e", f"MF:{mf}", "-f", "reinhart.cal", "-e",
                          "Dx=$1;Dy=$2;Dz=$3", "-e", f"$1={expression}"], input=text,
                         capture_output=True, text=True, check=True, env=radiance_env()).stdout
    return np.array(out.split(), dtype=np.float64)


@pytest.mark.parametrize("mf", reinhart.SUBDIVISIONS)
def test_patch_numbers_are_reinhart_cal_rbin(mf):
    """200 000 directions over the sphere: the same patch as rcalc's rbin, every one."""
    directions = fibonacci_directions(200_000)
    theirs = rcalc_bins(directions, mf).astype(int)
    ours = reinhart.patch_of_direction(directions, mf)
    assert np.array_equal(ours, theirs)


@pytest.mark.parametrize("mf", reinhart.SUBDIVISIONS)
def test_patch_count_and_centres(mf):
    """The count is reinhart.cal's Nrbins (ground included); each centre lies in its own
    patch by rcalc's rbin."""
    nrbins = rcalc_bins([(0.0, 0.0, 1.0)], mf, "Nrbins")[0]
    assert reinhart.patch_count(mf) == int(nrbins)
    assert reinhart.patch_count(mf) == {1: 146, 2: 578, 4: 2306}[mf]
    centres = reinhart.patch_directions(mf)
    assert np.array_equal(rcalc_bins(centres, mf).astype(int), np.arange(len(centres)))


def test_solid_angles_against_monte_carlo_counts():
    """Patch solid angles (MF 1) equal 4 pi times the share of 300 000 random directions that
    rcalc bins into each patch, within 4 standard errors; the sky's add up to 2 pi."""
    rng = np.random.default_rng(1)
    d = rng.normal(size=(300_000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    counts = np.bincount(rcalc_bins(d, 1).astype(int), minlength=146)
    p = counts / counts.sum()
    estimate, error = 4 * np.pi * p, 4 * np.pi * np.sqrt(p * (1 - p) / counts.sum())
    omega = reinhart.patch_solid_angles_sr(1)
    assert np.all(np.abs(omega - estimate) < 4 * error)
    assert omega[1:].sum() == pytest.approx(2 * np.pi, rel=1e-12)


def test_patch_textures_cover_their_patches_exactly():
    """The texture of a patch (MF 2, 720 px) integrates to the patch's solid angle with the
    texels' exact solid angles, and all patches' textures add up to 1 everywhere."""
    width = 720
    omega = texel_solid_angles_sr(width, width // 2)
    total = np.zeros((width // 2, width))
    for patch in range(reinhart.patch_count(2)):
        texture = reinhart.patch_texture(2, patch, width)
        assert (texture * omega).sum() == pytest.approx(reinhart.patch_solid_angles_sr(2)[patch],
                                                        rel=1e-9)
        total += texture
    assert np.allclose(total, 1.0, atol=1e-12)
