"""The second implementation of the finite volumes on the slab (reference/fv_slab.py): the
`verify` thresholds of studies/slab.toml are what it computes, and its step sizes are the
study's."""

import json
import tomllib
from pathlib import Path

import pytest

import fv_slab as fs
import slab_case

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
    found = {}
    for th in doc.get("threshold", []):
        if th["kind"] == "verify" and th["scheme"] in fs.SCHEMES and th["metric"] in dict(fs.METRICS):
            key = (th["scheme"], th["resolution"], th["metric"])
            assert key not in found, f"two verify thresholds for {key}"
            found[key] = (th["min"], th["max"])
    assert set(found) == {(*k, m) for k in computed for m, _ in fs.METRICS}
    for (s, n, metric), (lo, hi) in found.items():
        value = computed[(s, n)][dict(fs.METRICS)[metric]]
        assert abs(lo - (value - fs.TOL_PCT)) < 1e-9 and abs(hi - (value + fs.TOL_PCT)) < 1e-9, (s, n, metric)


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

