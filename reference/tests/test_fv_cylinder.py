"""The second implementation of the finite volumes on the cylinder (reference/fv_cylinder.py): the
`verify` thresholds of studies/cylinder.toml are what it computes, and its step sizes are the
study's."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import fv_cylinder as fc
import verify_toml

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def computed():
    """{(variant, scheme, n): result} for every variant, scheme and resolution (~2 s)."""
    out = {}
    for v in fc.VARIANTS:
        g = fc.load(v)
        for s, how in fc.SCHEMES.items():
            for n in g.resolutions:
                out[(v, s, n)] = fc.run(g, n, how)
    return out


def test_the_case_files_verify_thresholds_are_the_scripts(computed):
    """Every (variant, scheme, resolution) has one `verify` threshold on each of L_inf and L_2,
    and its bounds are the script's value -+ TOL_PCT as written (9 decimals): a change of the
    case file, the script or the scheme's definition there without the other fails here."""
    with fc.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    for v in fc.VARIANTS:
        expected = {(s, n, m): r[k] for (w, s, n), r in computed.items() if w == v for m, k in fc.METRICS}
        assert verify_toml.mismatches(doc["variants"][v].get("threshold", []), expected) == [], v


@pytest.mark.parametrize("variant", fc.VARIANTS)
def test_the_steps_are_the_studys(computed, variant):
    """The case steps, substeps and dt the script takes are those the committed study took
    (reports/cylinder-<variant>/summary.json), scheme by scheme and resolution by resolution."""
    rows = json.loads((REPORTS / f"cylinder-{variant}" / "summary.json").read_text())["summary"]
    seen = 0
    for r in rows:
        key = (variant, r["scheme"], r["resolution"])
        if key in computed:
            c = computed[key]
            assert (c["steps"], c["substeps"]) == (r["steps"], r["substeps"]), key
            assert c["dt"] == pytest.approx(r["dt_s"], rel=1e-15), key
            seen += 1
    assert seen == sum(1 for k in computed if k[0] == variant)


def test_the_fractions_and_the_centres_differ_only_where_the_interface_cuts():
    """The two ways of taking a cell agree on every cell that the circle does not cut, and the
    fractions' heat capacity lies between the two phases' on the cut ones: the sampling is the
    one described, not a copy of the centre rule."""
    g = fc.load("water-in-air")
    n = 32
    rc_c, k_c, t_c = g.cells(n, "centre")
    rc_f, k_f, t_f = g.cells(n, "fractions")
    lo, hi = sorted((g.inside.rc, g.outside.rc))
    cut = (rc_f > lo) & (rc_f < hi)
    assert 0 < cut.sum() < n * n // 4
    assert np.array_equal(rc_c[~cut], rc_f[~cut]) and np.array_equal(t_c[~cut], t_f[~cut])
    assert np.allclose(k_c[~cut], k_f[~cut], rtol=1e-15, atol=0.0)
