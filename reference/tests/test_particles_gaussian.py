"""The second implementation of the particle schemes on the Gaussian
(reference/particles_gaussian.py): the `verify` thresholds of studies/gaussian.toml's `high`
variant are what it computes, and its step counts are the study's."""

import json
import tomllib
from pathlib import Path

import pytest

import fv_gaussian
import particles_gaussian as pg
import verify_toml

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def computed():
    """{(scheme, n): result} for every scheme and resolution (~15 s)."""
    g = fv_gaussian.load(pg.VARIANT)
    return {(s, n): pg.run(g, n, s, pg.shear_of()) for s in pg.SCHEMES for n in g.resolutions}


def test_the_case_files_verify_thresholds_are_the_scripts(computed):
    """Every (scheme, resolution) has one `verify` threshold on each of L_inf and L_2 in the
    variant, and its bounds are the script's value -+ TOL_PCT as written (9 decimals)."""
    with pg.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    expected = {(s, n, m): r[k] for (s, n), r in computed.items() for m, k in pg.METRICS}
    assert verify_toml.mismatches(doc["variants"][pg.VARIANT].get("threshold", []), expected) == []


def test_the_steps_are_the_studys(computed):
    """The step counts the script takes are those the committed study took
    (reports/gaussian-high/summary.json), and the study's largest |phi - 1| for `elpmp` stays
    far inside the closure's tolerance 0.03, as the script's taking no push assumes."""
    rows = json.loads((REPORTS / f"gaussian-{pg.VARIANT}" / "summary.json").read_text())["summary"]
    seen = 0
    for r in rows:
        key = (r["scheme"], r["resolution"])
        if key in computed:
            assert computed[key]["steps"] == r["steps"], key
            seen += 1
        if r["scheme"] == "elpmp":
            assert r["consistency_max"] < 0.03, r
    assert seen == len(computed)
