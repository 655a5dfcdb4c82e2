"""The second implementation of the finite volumes' upwind and QUICK steps on the Gaussian
(reference/fv_gaussian.py): the `verify` thresholds of studies/gaussian.toml are what it
computes, and its step sizes are the study's."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import fv_gaussian as fg
import verify_toml

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def computed():
    """{(variant, scheme, n): result} for every variant, scheme and resolution (~4 s)."""
    out = {}
    for v in fg.VARIANTS:
        g = fg.load(v)
        for s in fg.SCHEMES:
            for n in g.resolutions:
                out[(v, s, n)] = fg.linf(g, n, s)
    return out


def test_the_case_files_verify_thresholds_are_the_scripts(computed):
    """Every (variant, scheme, resolution) has one `verify` threshold on linf_final_pct, and
    its bounds are the script's value -+ TOL_PCT as written (9 decimals): a change of the case
    file, the script or the scheme's definition there without the other fails here."""
    with fg.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    for v in fg.VARIANTS:
        expected = {(s, n, "linf_final_pct"): r["linf_pct"] for (w, s, n), r in computed.items() if w == v}
        assert verify_toml.mismatches(doc["variants"][v].get("threshold", []), expected) == [], v


@pytest.mark.parametrize("variant", fg.VARIANTS)
def test_the_steps_are_the_studys(computed, variant):
    """The case steps and substeps the script takes are those the committed study took
    (reports/gaussian-<variant>/summary.json), scheme by scheme and resolution by resolution."""
    rows = json.loads((REPORTS / f"gaussian-{variant}" / "summary.json").read_text())["summary"]
    seen = 0
    for r in rows:
        key = (variant, r["scheme"], r["resolution"])
        if key in computed:
            assert (computed[key]["steps"], computed[key]["substeps"]) == (r["steps"], r["substeps"]), key
            seen += 1
    assert seen == sum(1 for k in computed if k[0] == variant)


def test_a_second_order_quick_is_told_apart(computed):
    """The threshold's bound separates the scheme from a near one: Leonard's point-value QUICK
    weights (6/8, 3/8, -1/8), second order in this conservative form, move L_inf on
    `gaussian:high` at Nx = 90 by far more than TOL_PCT."""
    g = fg.load("high")
    n = 90
    dt, sub, steps = g.steps(n)
    dx = g.length / n
    a, b = g.u0 / dx, g.alpha / (dx * dx)

    def leonard(T):
        Tm, Tp = np.roll(T, 1), np.roll(T, -1)
        q = (-np.roll(T, 2) + 6.0 * Tm + 3.0 * T) / 8.0
        return -a * (np.roll(q, -1) - q) + b * (Tp - 2.0 * T + Tm)

    x = (np.arange(n) + 0.5) * g.length / n
    T = g.exact(x, 0.0)
    for _ in range(steps * sub):
        T = fg.rk3(leonard, T, dt / sub)
    other = 100.0 * float(np.max(np.abs(T - g.exact(x, steps * dt)))) / g.amplitude
    assert abs(other - computed[("high", "quick", n)]["linf_pct"]) > 1e3 * fg.TOL_PCT
