"""The second implementation of the finite volumes on the slab (reference/fv_slab.py): the
`verify` thresholds of studies/slab.toml are what it computes, and its step sizes are the
study's."""

import json
import tomllib
from pathlib import Path

import pytest

import fv_slab as fs
import slab_case
import verify_toml

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def computed():
    """{(scheme, n): result} for every scheme and resolution (~1 s)."""
    slab, shear = slab_case.load(), fs.shear_of()
    return {(s, n): fs.run(slab, n, shear) for s in fs.SCHEMES for n in slab.resolutions}


def test_the_case_files_verify_thresholds_are_the_scripts(computed):
    """Every (scheme, resolution) has one `verify` threshold on each of L_inf and L_2 in the
    base study, and its bounds are the script's value -+ TOL_PCT as written (9 decimals)."""
    with slab_case.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    expected = {(s, n, m): r[k] for (s, n), r in computed.items() for m, k in fs.METRICS}
    assert verify_toml.mismatches(doc.get("threshold", []), expected) == []


def test_the_steps_are_the_studys(computed):
    """The dt, case steps and substeps the script takes are those the committed study took
    (reports/slab/summary.json), scheme by scheme and resolution by resolution."""
    rows = json.loads((REPORTS / "slab" / "summary.json").read_text())["summary"]
    seen = 0
    for r in rows:
        key = (r["scheme"], r["resolution"])
        if key in computed:
            c = computed[key]
            assert (c["steps"], c["substeps"]) == (r["steps"], r["substeps"]), key
            assert c["dt"] == pytest.approx(r["dt_s"], rel=1e-15), key
            seen += 1
    assert seen == len(computed)

