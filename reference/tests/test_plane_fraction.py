"""The own-phase fraction table and the series conductivity that the second implementations of
`elpmp-series` use (reference/plane_fraction.py)."""

import numpy as np

import plane_fraction as pf


def test_the_fraction_runs_from_one_half_to_one():
    """At the interface half the kernel is on each side; at the kernel's reach all of it is on
    the particle's side (the M4 spline integrates to one), and the fraction rises in between
    (strictly on [0, 1.5]; near 2 its slope, of order (2 - s)^4, is below round-off)."""
    assert pf.PHI[0] == 0.5
    assert abs(pf.PHI[-1] - 1.0) < 1e-14
    assert np.all(np.diff(pf.PHI[: 3 * pf.TABLE // 4]) > 0.0)
    assert np.all(np.diff(pf.PHI) > -1e-15)


def test_the_depth_inverts_the_fraction():
    """depth(fraction(s)) = s to round-off where the fraction's slope is not itself at round-off
    (measured 4.4e-15 on [2e-3, 1.5]; the inverse of the interpolated table is exact to it);
    below MIN_DEPTH the least depth."""
    s = np.linspace(2e-3, 1.5, 997)
    back = pf.depth(np.array([pf.fraction(v) for v in s]))
    assert np.max(np.abs(back - s)) < 1e-13
    assert pf.depth(np.array([0.5]))[0] == pf.MIN_DEPTH


def test_the_series_conductivity_is_the_harmonic_form_at_the_midpoint():
    """With the interface half way (d_i = d_j) the series conductivity is 4 k_i k_j / (k_i + k_j);
    with all of the pair in one phase it is that phase's 2 k."""
    ki, kj = 0.02587, 0.598
    assert abs(pf.series_conductivity(ki, kj, 0.3, 0.3) - 4.0 * ki * kj / (ki + kj)) < 1e-15
    assert abs(pf.series_conductivity(ki, kj, 1.0, 0.0) - 2.0 * ki) < 1e-15
