"""The second implementation of the particle schemes on the cylinder
(reference/particles_cylinder.py): the `verify` thresholds of studies/cylinder.toml are what it
computes, and its step counts are the study's."""

import json
import tomllib
from pathlib import Path

import pytest

import fv_cylinder
import particles_cylinder as pc
import verify_toml

REPORTS = Path(__file__).resolve().parents[2] / "reports"


@pytest.fixture(scope="module")
def computed():
    """{(variant, scheme, n): result} for every variant, scheme and resolution (~6 s)."""
    out = {}
    for v in pc.VARIANTS:
        g = fv_cylinder.load(v)
        for s in pc.SCHEMES:
            for n in g.resolutions:
                out[(v, s, n)] = pc.run(g, n, s)
    return out


def test_the_case_files_verify_thresholds_are_the_scripts(computed):
    """Every (variant, scheme, resolution) has one `verify` threshold on each of L_inf and L_2,
    and its bounds are the script's value -+ TOL_PCT as written (9 decimals)."""
    with pc.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    for v in pc.VARIANTS:
        expected = {(s, n, m): r[k] for (w, s, n), r in computed.items() if w == v for m, k in pc.METRICS}
        assert verify_toml.mismatches(doc["variants"][v].get("threshold", []), expected) == [], v


@pytest.mark.parametrize("variant", pc.VARIANTS)
def test_the_steps_are_the_studys(computed, variant):
    """The step counts the script takes are those the committed study took, with one diffusion
    step a case step (reports/cylinder-<variant>/summary.json)."""
    rows = json.loads((REPORTS / f"cylinder-{variant}" / "summary.json").read_text())["summary"]
    seen = 0
    for r in rows:
        key = (variant, r["scheme"], r["resolution"])
        if key in computed:
            assert (computed[key]["steps"], r["substeps"]) == (r["steps"], 1), key
            seen += 1
    assert seen == sum(1 for k in computed if k[0] == variant)


def test_the_stencil_counts_both_images_of_the_thin_axis():
    """With three cells along z and a support of 2.4 Dx, the offsets c = 1 and c = -2 are the
    same neighbour through two images; both are in the stencil, as the particles' neighbour
    search counts every image: 56 offsets, the pairs per particle `bench cylinder` reports
    (2 752 512 pairs a step for 49 152 particles at N = 128), 10 of them at |c| = 2."""
    offs = pc.offsets(1.0, 1.2)
    assert len(offs) == 56
    assert sum(1 for a, b, r2 in offs if r2 - a * a - b * b > 3.5) == 10
