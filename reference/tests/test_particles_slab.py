"""The second implementation of the particle schemes on the slab (reference/particles_slab.py):
the `verify` thresholds of studies/slab.toml are what it computes, its step counts are the
study's, and the walls' mirror images are what it needs to agree."""

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

import particles_slab as ps
import slab_case
import verify_toml

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def computed():
    """{(scheme, n): result} for every scheme and resolution (~6 s)."""
    slab, shear = slab_case.load(), ps.shear_of()
    return {(s, n): ps.run(slab, n, s, shear) for s in ps.SCHEMES for n in slab.resolutions}


def test_the_case_files_verify_thresholds_are_the_scripts(computed):
    """Every (scheme, resolution) has one `verify` threshold on each of L_inf and L_2 in the
    base study, and its bounds are the script's value -+ TOL_PCT as written (9 decimals)."""
    with slab_case.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    expected = {(s, n, m): r[k] for (s, n), r in computed.items() for m, k in ps.METRICS}
    assert verify_toml.mismatches(doc.get("threshold", []), expected) == []


def test_the_steps_are_the_studys(computed):
    """The step counts the script takes are those the committed study took
    (reports/slab/summary.json)."""
    rows = json.loads((REPORTS / "slab" / "summary.json").read_text())["summary"]
    seen = 0
    for r in rows:
        key = (r["scheme"], r["resolution"])
        if key in computed:
            assert computed[key]["steps"] == r["steps"], key
            seen += 1
    assert seen == len(computed)


def test_without_the_walls_mirror_images_the_l2_parts(computed, monkeypatch):
    """Leaving out the mirror images across the adiabatic walls moves elpmp-computed's L_2 at
    Nx = 30 by more than the thresholds allow (measured 3.4e-6 %, the thresholds 1e-6 %): the
    agreement depends on the wall treatment, so it is not an accident of the bulk."""
    real = ps.Columns.pairs

    def pairs_without_mirrors(self):
        out = []
        for offset, (i, j, r2) in zip(range(-2, 3), real(self)):  # pairs() lists -2..2 in order
            mirrored = (i + offset < 0) | (i + offset >= self.n)
            out.append((i, j, np.where(mirrored[:, None, None], np.inf, r2)))
        return out

    monkeypatch.setattr(ps.Columns, "pairs", pairs_without_mirrors)
    r = ps.run(slab_case.load(), 30, "elpmp-computed", ps.shear_of())
    assert abs(r["l2_pct"] - computed[("elpmp-computed", 30)]["l2_pct"]) > ps.TOL_PCT
