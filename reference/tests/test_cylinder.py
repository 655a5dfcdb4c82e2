"""The axisymmetric FEM reference of the cylinder (curved interface): mesh, conservation of
int rho c T 2 pi r dr, the adiabatic edge, the interface temperature against the planar contact
temperature, reproduction of the committed reference/data/cylinder_fem.csv and convergence."""

import tomllib
from dataclasses import replace

import numpy as np
import pytest

import fem_cylinder as fc

P0 = fc.Params()


@pytest.fixture(scope="module")
def runs():
    """One level-0 run per variant to t = 180 s, recording the energy at every step."""
    out = {}
    for v, cy in fc.VARIANTS.items():
        fem = fc.CylinderFEM(cy, P0)
        times = fc.time_grid(cy, P0)
        idx = {int(np.flatnonzero(times == t)[0]): t for t in cy.outputs}
        energy = []
        res = fem.run(times, set(idx), on_step=lambda n, th, f=fem: energy.append(f.energy(th)))
        out[v] = (cy, fem, {idx[i]: th for i, th in res.items()}, np.array(energy))
    return out


def test_variants_follow_the_case_file():
    """The variants are those of studies/cylinder.toml, resolved as the Rust side does (the
    variant's dotted keys over the base tables), read here independently with tomllib."""
    with fc.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    assert list(fc.VARIANTS) == list(doc["variants"])
    for name, cy in fc.VARIANTS.items():
        v, s = doc["variants"][name], doc["setup"]
        inside = v.get("setup.inside", s["inside"])
        outside = v.get("setup.outside", s["outside"])
        assert (cy.inner.name, cy.outer.name) == (inside, outside)
        for m in (cy.inner, cy.outer):
            assert (m.rho, m.k, m.c) == tuple(doc["materials"][m.name][p] for p in ("rho", "k", "c"))
        assert (cy.t_inner, cy.t_outer, cy.radius) == (s["t_inside"], s["t_outside"], s["radius"])
        assert cy.outputs == tuple(doc["time"]["outputs"])
    wia, aiw = fc.VARIANTS["water-in-air"], fc.VARIANTS["air-in-water"]
    assert (wia.inner, wia.outer) == (fc.WATER, fc.AIR)
    assert (aiw.inner, aiw.outer) == (fc.AIR, fc.WATER)


# The data file names, per variant, the case-file parameters its rows were computed from
# (`# param` lines, reference/case_file.py); the Rust loader checks them too. A case-file change
# without a regeneration of reference/data/cylinder_fem.csv fails here, before any FEM run.


def expected_header(variants):
    return fc.header_lines(variants)


def test_header_params_match_the_case_file():
    lines = expected_header(fc.VARIANTS)
    bad = fc.case_file.header_mismatch(lines, fc.DATA)
    assert not bad, "regenerate with `python reference/fem_cylinder.py`:\n" + "\n".join(bad)
    assert lines[0] == '# param setup.length = 1.2'
    assert '# param materials.water.rho = 1000.0' in lines
    assert '# param variants.air-in-water.setup.inside = "air"' in lines


@pytest.mark.parametrize("old,new,key", [
    ("radius = 0.15 ", "radius = 0.16 ", "setup.radius"),
    ("k = 0.598\n", "k = 0.61\n", "materials.water.k"),
    ('"setup.outside" = "water"', '"setup.outside" = "air"', "setup.outside"),
])
def test_header_check_catches_a_changed_case_file(tmp_path, old, new, key):
    """A changed parameter in a copy of studies/cylinder.toml (a base key or one variant's)
    makes the header comparison fail, naming the key."""
    text = fc.CASE_FILE.read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    changed = tmp_path / "cylinder.toml"
    changed.write_text(text.replace(old, new), encoding="utf-8")
    bad = fc.case_file.header_mismatch(expected_header(fc.load(changed)), fc.DATA)
    assert bad and any(key in b for b in bad), bad


def test_mesh_and_time_grid(runs):
    for cy, fem, _, _ in runs.values():
        assert fem.x[fem.i_interface] == cy.radius
        assert fem.x[0] == 0.0 and fem.x[-1] == cy.r_max
        mid = fem.mesh.p[0, fem.mesh.t].mean(axis=0)
        lo, hi = fem.mesh.p[0, fem.mesh.t].min(axis=0), fem.mesh.p[0, fem.mesh.t].max(axis=0)
        inside = mid < cy.radius
        assert np.all(hi[inside] <= cy.radius) and np.all(lo[~inside] >= cy.radius)
        times = fc.time_grid(cy, P0)
        assert times[0] == 0.0 and np.all(np.diff(times) > 0)
        for t in cy.outputs:
            assert t in times
    # level 1 nests level 0 in space and time
    cy = fc.VARIANTS["water-in-air"]
    r0, r1 = fc.mesh_points(cy, 0), fc.mesh_points(cy, 1)
    assert len(r1) == 2 * len(r0) - 1 and np.allclose(r1[::2], r0, rtol=1e-13, atol=0)
    t0, t1 = fc.time_grid(cy, P0), fc.time_grid(cy, replace(P0, level=1))
    assert len(t1) == 2 * len(t0) - 1 and np.allclose(t1[::2], t0, rtol=1e-13, atol=0)


def test_energy_conserved(runs):
    """int rho c T 2 pi r dr is constant to round-off (adiabatic edge; the r weight makes the
    axis a no-flux point); the projection gives the exact initial energy."""
    for v, (cy, fem, _, energy) in runs.items():
        e0 = fem.energy(fem.initial_theta())
        exact0 = cy.exact_energy()
        assert abs(e0 - exact0) <= 1e-12 * exact0, v
        drift = np.max(np.abs(energy - e0)) / e0
        assert drift <= 1e-12, (v, drift)
        # stricter: the excess int rho c (T - T_outer) 2 pi r dr (the heat of the column)
        excess0 = e0 - cy.t_outer * fem.heat_capacity
        excess = energy - cy.t_outer * fem.heat_capacity
        assert np.max(np.abs(excess - excess0)) <= 1e-12 * excess0, v


def test_profile_bounded_and_monotone(runs):
    """Maximum principle: 300 <= T <= 301 and T non-increasing in r (warm column), to 1e-9 K."""
    for v, (cy, fem, sol, _) in runs.items():
        r = fc.table_radii(cy)
        for t, th in sol.items():
            T = fem.temperature(th, r)
            assert T.min() >= cy.t_outer - 1e-9 and T.max() <= cy.t_inner + 1e-9, (v, t)
            assert np.all(np.diff(T) <= 1e-9), (v, t)


def test_interface_temperature_below_planar_contact(runs):
    """T(R) sits below the planar T_c (the outer phase has more volume per unit r, so the
    interface cools faster than in the slab), by more at later times; measured
    -2.9e-4, -4.9e-4, -8.3e-4 K (water-in-air), -3.0e-4, -5.4e-4, -1.03e-3 K (air-in-water)."""
    expect = {"water-in-air": (-2.86e-4, -4.88e-4, -8.26e-4),
              "air-in-water": (-3.02e-4, -5.40e-4, -1.03e-3)}
    for v, (cy, fem, sol, _) in runs.items():
        d = [cy.t_outer + sol[t][fem.i_interface] - cy.contact_temperature for t in cy.outputs]
        assert all(x < 0 for x in d) and d[0] > d[1] > d[2], (v, d)
        assert np.allclose(d, expect[v], rtol=0.01, atol=0), (v, d)
    assert abs(fc.VARIANTS["water-in-air"].contact_temperature - 300.99693) < 5e-6
    assert abs(fc.VARIANTS["air-in-water"].contact_temperature - 300.00307) < 5e-6


@pytest.mark.parametrize("material", [fc.AIR, fc.WATER], ids=["air", "water"])
def test_uniform_material_matches_exact(material):
    """One material inside and out: the FEM against the exact axisymmetric solution (Bessel
    I_0 integral), which checks the 2 pi r weighting independently of the two-phase case.
    Measured 6.1e-8 K (air) and 4.8e-8 K (water) at worst; 1e-7 K at every output time."""
    for t, d in fc.uniform_error(material, P0).items():
        assert d < 1e-7, (material.name, t, d)
    # the exact solution on the axis: 1 - exp(-R^2/(4 a t))
    a, R, t = material.alpha, 0.15, 60.0
    assert abs(fc.exact_uniform(0.0, t, a, R, 1.0)[0] - (-np.expm1(-R * R / (4 * a * t)))) < 1e-13


def test_edge_does_not_matter(runs):
    """r_max = 1.2 m against 2.4 m, water-in-air (air outside: the longer diffusion length;
    water outside reaches ~1 cm by 180 s): < 1e-7 K at every table radius and output time.
    (Measured: 0, bit for bit; r_max = 0.6 m would give 4.3e-6 K at r = 0.6 m, 180 s.)"""
    cy, fem, sol, _ = runs["water-in-air"]
    fb, _, sb = fc.solve(replace(cy, r_max=2 * cy.r_max), P0)
    r = fc.table_radii(cy)
    Pa, Pb = fem.probe(r), fb.probe(r)
    for t in cy.outputs:
        d = float(np.max(np.abs(Pa @ sol[t] - Pb @ sb[t])))
        assert d < 1e-7, (t, d)


# K. Round-off: the committed file reproduces bit for bit on this machine (the slab's two
# round-off variants differ by 6e-15 K); a 10 % change of one grading parameter moves T by
# 4e-10 K (water h0) to 2e-7 K (air g), see reference/README.md; 1e-10 K separates the two.
REPRO_TOL = 1e-10


def test_committed_csv_is_reproduced(runs):
    """Regenerate every row of reference/data/cylinder_fem.csv and compare.
    A regression test: the FEM against its own committed output. It guards the committed file
    against drift (a change of solver, library or grading) and proves nothing about the FEM's
    accuracy, which the other tests here check (convergence, balances, limits)."""
    committed = fc.read_csv(fc.DATA)
    fresh = [row for cy, fem, sol, _ in runs.values() for row in fc.rows(cy, fem, sol)]
    assert len(fresh) == len(committed)
    worst = 0.0
    for a, b in zip(committed, fresh):
        assert a[0] == b[0] and a[1] == b[1] and a[2] == b[2]
        worst = max(worst, abs(a[3] - b[3]))
    assert worst < REPRO_TOL, worst


def test_table_interpolation_error(runs):
    """Linear interpolation of the table is within 2e-5 K of the FEM (measured 1.5e-5 K at
    20 s, water-in-air; the header of the CSV lists every case)."""
    for v, (cy, fem, sol, _) in runs.items():
        r = fc.table_radii(cy)
        for t, th in sol.items():
            assert fc.interpolation_error(fem, th, r) < 2e-5, (v, t)


@pytest.mark.slow
def test_convergence(runs):
    """Halving h and dt changes T by < 1e-6 K at every table radius, level-0 dof and output
    time (measured: see reference/README.md)."""
    for v, (cy, fem, sol, _) in runs.items():
        fb, _, sb = fc.solve(cy, replace(P0, level=1))
        r = fc.table_radii(cy)
        Pa, Pb, Pn = fem.probe(r), fb.probe(r), fb.probe(fem.x)
        for t in cy.outputs:
            dp = float(np.max(np.abs(Pa @ sol[t] - Pb @ sb[t])))
            dn = float(np.max(np.abs(sol[t] - Pn @ sb[t])))
            assert max(dp, dn) < 1e-6, (v, t, dp, dn)
