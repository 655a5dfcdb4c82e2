"""The axisymmetric FEM reference of the hot sphere in Hill's vortex (reference/fem_hill_sphere.py):
the velocity field, the mesh and the time grid, the heat balance, the bounds, the table and its
interpolation error, the limits of the inner mean, reproduction of the committed
reference/data/hill_sphere_fem.csv and hill_sphere_cooling.csv, and convergence."""

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest

import fem_hill_sphere as fh

CASE = fh.load()
P0 = fh.Params()


@pytest.fixture(scope="module")
def sol():
    """The level-0 run the committed files come from (~20 s)."""
    return fh.solve(CASE, P0)


@pytest.fixture(scope="module")
def measured(sol):
    return fh.summary(sol)


def test_case_follows_the_case_file():
    """Every parameter comes from studies/hill_sphere.toml (read again here with tomllib)."""
    with fh.CASE_FILE.open("rb") as f:
        doc = tomllib.load(f)
    s = doc["setup"]
    assert (CASE.radius, CASE.speed, CASE.length) == (s["radius"], s["speed"], s["length"])
    assert CASE.window == tuple(s["window"])
    assert (CASE.t_inner, CASE.t_outer) == (s["t_inside"], s["t_outside"])
    assert (CASE.inner.name, CASE.outer.name) == (s["inside"], s["outside"])
    for m in (CASE.inner, CASE.outer):
        assert (m.rho, m.k, m.c) == tuple(doc["materials"][m.name][q] for q in ("rho", "k", "c"))
    assert CASE.outputs == tuple(doc["time"]["outputs"])
    # the table reaches the cube's corners and lies in the FEM's domain
    assert CASE.half_diagonal <= CASE.r_table <= CASE.r_domain


# The data files name the case-file parameters their rows were computed from (`# param` lines,
# reference/case_file.py); the Rust loader checks them too. A case-file change without a
# regeneration fails here, before any FEM run.


@pytest.mark.parametrize("path", [fh.DATA, fh.COOLING], ids=["fem", "cooling"])
def test_header_params_match_the_case_file(path):
    lines = fh.header_lines(CASE)
    bad = fh.case_file.header_mismatch(lines, path)
    assert not bad, "regenerate with `python reference/fem_hill_sphere.py`:\n" + "\n".join(bad)
    assert "# param setup.window = [0.02, 0.03]" in lines
    assert '# param setup.inside = "air"' in lines
    assert len(lines) == 14


@pytest.mark.parametrize("old,new,key", [
    ("speed = 0.035 ", "speed = 0.036 ", "setup.speed"),
    ("window = [0.02, 0.03]", "window = [0.02, 0.031]", "setup.window"),
    ("k = 0.6102819711942518", "k = 0.61", "materials.water.k"),
])
def test_header_check_catches_a_changed_case_file(tmp_path, old, new, key):
    text = fh.CASE_FILE.read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    changed = tmp_path / "hill_sphere.toml"
    changed.write_text(text.replace(old, new), encoding="utf-8")
    bad = fh.case_file.header_mismatch(fh.header_lines(fh.load(changed)), fh.DATA)
    assert bad and any(key in b for b in bad), bad


# -- the velocity ------------------------------------------------------------------------------


def test_velocity_continuous_and_tangent_at_the_sphere():
    """u is continuous across r = R (Hill's vortex inside, the potential flow outside) and
    tangent to the sphere: |u.n| and the jump below 1e-9 U (measured 3e-12 U and 6e-12 U)."""
    U, R = CASE.speed, CASE.radius
    th = np.linspace(0.0, math.pi, 721)
    s, c = np.sin(th), np.cos(th)
    u_in = np.array(CASE.velocity(R * (1 - 1e-12) * s, R * (1 - 1e-12) * c))
    u_out = np.array(CASE.velocity(R * (1 + 1e-12) * s, R * (1 + 1e-12) * c))
    assert np.max(np.abs(u_in - u_out)) < 1e-9 * U
    for u in (u_in, u_out):
        assert np.max(np.abs(u[0] * s + u[1] * c)) < 1e-9 * U
    # the surface speed is Hill's 3/2 U sin(theta), against the stream's direction
    assert np.allclose(u_in[0] * c - u_in[1] * s, -1.5 * U * s, rtol=0, atol=1e-9 * U)


def test_velocity_formulas():
    """G = -(3/4) U (1 - r^2/R^2) inside, U/2 (1 - R^3/r^3) outside up to window[0], and the
    uniform stream (0, U) where the window is 0; the centre's u = (0, -3/2 U)."""
    U, R = CASE.speed, CASE.radius
    r1, r2 = CASE.window
    r = np.linspace(0.0, R, 50, endpoint=False)
    assert np.allclose(CASE.g(r)[0], -0.75 * U * (1 - (r / R) ** 2), rtol=0, atol=1e-15)
    r = np.linspace(R, r1, 50)
    assert np.allclose(CASE.g(r)[0], 0.5 * U * (1 - (R / r) ** 3), rtol=0, atol=1e-15)
    rng = np.random.default_rng(3)
    rr, th = rng.uniform(r2, 0.06, 500), rng.uniform(0, math.pi, 500)
    ur, uz = CASE.velocity(rr * np.sin(th), rr * np.cos(th))
    assert np.all(ur == 0.0) and np.all(uz == U)
    ur, uz = CASE.velocity(0.0, 0.0)
    assert ur == 0.0 and uz == pytest.approx(-1.5 * U, rel=1e-15)
    # within the window W decreases from 1 to 0 with zero slope at both ends
    w, dw = CASE.window_w(np.array([r1, 0.5 * (r1 + r2), r2]))
    assert np.allclose(w, [1.0, 0.5, 0.0]) and dw[0] == 0.0 and dw[2] == 0.0


def _div(varpi, z, h):
    ur = lambda a, b: CASE.velocity(a, b)[0]  # noqa: E731
    uz = lambda a, b: CASE.velocity(a, b)[1]  # noqa: E731
    d1 = ((varpi + h) * ur(varpi + h, z) - (varpi - h) * ur(varpi - h, z)) / (2 * h * varpi)
    d2 = (uz(varpi, z + h) - uz(varpi, z - h)) / (2 * h)
    return d1 + d2


def test_velocity_divergence_free():
    """(1/varpi) d(varpi u_varpi)/d varpi + du_z/dz = 0 by central differences (h = 1e-6 m) at
    random points of both phases and of the window: below 1e-6 U/R (measured 2.2e-7 U/R,
    the differences' truncation and round-off error)."""
    U, R = CASE.speed, CASE.radius
    rng = np.random.default_rng(5)
    r = rng.uniform(0.05 * R, 0.05, 4000)
    th = rng.uniform(0.02, math.pi - 0.02, 4000)
    keep = np.abs(r - R) > 1e-5  # G'' jumps at R: the difference stencil must not straddle it
    varpi, z = (r * np.sin(th))[keep], (r * np.cos(th))[keep]
    d = _div(varpi, z, 1e-6)
    assert np.max(np.abs(d)) < 1e-6 * U / R
    # and it sees a field that is not divergence-free: u_varpi scaled by 1.001
    bad = _div(varpi, z, 1e-6) + 0.001 * (
        (varpi + 1e-6) * CASE.velocity(varpi + 1e-6, z)[0]
        - (varpi - 1e-6) * CASE.velocity(varpi - 1e-6, z)[0]) / (2e-6 * varpi)
    assert np.max(np.abs(bad)) > 1e-4 * U / R


def test_velocity_from_the_stream_function():
    """u_z = (1/varpi) dpsi/dvarpi and u_varpi = -(1/varpi) dpsi/dz by central differences:
    within 1e-6 U (measured 3e-10 U)."""
    U = CASE.speed
    rng = np.random.default_rng(7)
    r, th = rng.uniform(0.002, 0.04, 2000), rng.uniform(0.05, math.pi - 0.05, 2000)
    keep = np.abs(r - CASE.radius) > 1e-5
    varpi, z = (r * np.sin(th))[keep], (r * np.cos(th))[keep]
    h = 1e-7
    psi = CASE.stream_function
    uz = (psi(varpi + h, z) - psi(varpi - h, z)) / (2 * h * varpi)
    ur = -(psi(varpi, z + h) - psi(varpi, z - h)) / (2 * h * varpi)
    a, b = CASE.velocity(varpi, z)
    assert np.max(np.abs(ur - a)) < 1e-6 * U and np.max(np.abs(uz - b)) < 1e-6 * U


# -- mesh, time grid, conservation ----------------------------------------------------------------


def test_mesh_and_time_grid(sol):
    fem = sol.fem
    pm = fem.pm
    R = CASE.radius
    assert pm.r[pm.jR] == R and pm.r[0] == 0.0 and pm.r[-1] == CASE.r_domain
    assert pm.th[0] == 0.0 and pm.th[-1] == math.pi
    # every element lies in one phase: the inner ones' nodes at r <= R, the outer ones' >= R
    rn = np.hypot(*fem.mesh.doflocs)[fem.basis.element_dofs]
    inner = pm.inner
    assert np.all(rn[:, inner] <= R * (1 + 1e-14)) and np.all(rn[:, ~inner] >= R * (1 - 1e-14))
    # the quadratic geometry: the interface is the circle at every node, the sphere's volume
    # 2 pi int varpi over the inner elements within 1e-7 of 4/3 pi R^3 (measured 7e-9)
    assert abs(2 * math.pi * fem.vol_inner / (4 / 3 * math.pi * R**3) - 1) < 1e-7
    # the time grid lands on the outputs, and level 1 nests level 0 in space and time
    t0 = fh.step_times(CASE, P0)
    assert t0[0] == 0.0 and np.all(np.diff(t0) > 0) and np.array_equal(t0, sol.times)
    for t in CASE.outputs:
        assert t in t0
    t1 = fh.step_times(CASE, replace(P0, level=1))
    assert len(t1) == 2 * len(t0) - 1 and np.allclose(t1[::2], t0, rtol=1e-12, atol=0)
    r1, _ = fh.radii(CASE, replace(P0, level=1))
    assert np.allclose(r1[::2], pm.r, rtol=1e-13, atol=0)
    assert np.allclose(fh.angles(replace(P0, level=1))[::2], pm.th, rtol=1e-13, atol=0)


def test_heat_balance(sol):
    """Conservative advection: every column of K and C sums to 0, so the heat changes only by
    what the edge r = r_domain exchanges (outflow and inflow rows); per step the balance
    a dE_n - c dE_n-1 = edge exchange holds to 1e-13 of the initial excess heat (measured
    2e-16). The edge sees the Galerkin scheme's small ripples only: the total excess heat
    stays within 1e-6 of its initial value (measured 3.9e-7); the initial projection gives
    the exact excess 4/3 pi R^3 rho c (t_inside - t_outside) to 1e-7 (the quadratic
    geometry's sphere)."""
    fem = sol.fem
    scale_k = abs(fem.K).sum(axis=0).max()
    scale_c = abs(fem.C).sum(axis=0).max()
    assert np.max(np.abs(fem.K.sum(axis=0))) < 1e-12 * scale_k
    assert np.max(np.abs(fem.C.sum(axis=0))) < 1e-12 * scale_c
    e0 = sol.heat[0]
    ci = CASE.inner
    exact = 4 / 3 * math.pi * CASE.radius**3 * ci.rho * ci.c * (CASE.t_inner - CASE.t_outer)
    assert abs(e0 / exact - 1) < 1e-7
    assert np.max(np.abs(sol.balance)) < 1e-13 * e0
    assert np.max(np.abs(sol.heat - e0)) < 1e-6 * e0
    assert np.max(np.abs(np.cumsum(sol.edge_heat))) < 1e-6 * e0


def test_bounds(sol, measured):
    """Maximum principle: from 1 ms on, T over the dofs stays within [300 - 2e-4, 500 + 1e-8] K
    (measured 299.999893 and 500 + 1e-10); at the outputs, over the dofs and the table, within
    [300 - 2e-4, 500] K. The initial projection of the step overshoots (300 - 0.21 and
    500 + 120 K next to R, the step's Gibbs oscillation); the backward-Euler start removes it
    within the first steps."""
    lo, hi = measured["after"]
    assert lo > CASE.t_outer - 2e-4 and hi < CASE.t_inner + 1e-8
    for t in CASE.outputs:
        for a, b in (measured["dofs"][t], measured["table"][t]):
            assert a > CASE.t_outer - 2e-4 and b < CASE.t_inner
    assert measured["start"][1] > CASE.t_inner + 100  # the projection's overshoot, as stated
    # the sphere's mean cools monotonically after the start-up steps
    m = sol.mean_inner[sol.times >= 1e-4]
    assert np.all(np.diff(m) < 0)


def test_table_grid_and_size():
    """The table: r = R in both phases' r-lists, the outer one to r_table >= the cube's
    half-diagonal, theta 0..pi; a full tensor grid per (time, phase), rows by time, phase, r,
    theta; the file at most 3 MB."""
    rows = fh.read_csv(fh.DATA)
    assert fh.DATA.stat().st_size < 3e6
    n = 0
    for t in CASE.outputs:
        for ph in (0, 1):
            r, th = fh.table_grid(CASE, ph)
            assert r[-1 if ph == 0 else 0] == CASE.radius
            assert th[0] == 0.0 and abs(th[-1] - math.pi) < 1e-8
            blk = rows[n:n + len(r) * len(th)]
            n += len(r) * len(th)
            assert np.all(blk[:, 0] == t) and np.all(blk[:, 1] == ph)
            rg, tg = np.meshgrid(r, th, indexing="ij")
            assert np.array_equal(blk[:, 2], rg.ravel()) and np.array_equal(blk[:, 3], tg.ravel())
    assert n == len(rows)
    assert fh.table_grid(CASE, 1)[0][-1] >= CASE.half_diagonal


def test_interpolation_error(measured):
    """Bilinear interpolation of the table in (r, theta), as the Rust side reads it, against
    the FEM at 100000 random points per phase and time (half of them within 2 mm of R):
    below 0.05 K (measured 2.2e-2 K in the inner phase at 0.3 s, 5.8e-3 K in the outer)."""
    worst = max(v[0] for v in measured["interpolation"].values())
    assert worst < 0.05, measured["interpolation"]
    assert worst > 1e-3  # the check measures something


def test_interpolation_is_exact_at_the_nodes(sol):
    for ph in (0, 1):
        r, th = fh.table_grid(CASE, ph)
        v = fh.table_values(sol, 0.3, ph)
        rg, tg = np.meshgrid(r, th, indexing="ij")
        assert np.max(np.abs(fh.bilinear(r, th, v, rg.ravel(), tg.ravel()) - v.ravel())) < 1e-12


def test_heat_does_not_reach_the_cube(measured):
    """max |T - 300| on the Rust cube's faces: at most 1e-5 K at every output (measured 1e-9,
    3e-7, 4e-6 K: ripples of the Galerkin scheme; the wake's front, 0.017 K at z = 2.2 cm at
    0.6 s, is below 1e-13 K at z = 3 cm)."""
    for t in CASE.outputs:
        assert measured["faces"][t][0] < 1e-5, (t, measured["faces"][t])


def test_surface_between_outside_and_contact_temperature(measured):
    """The area-mean T at r = R lies between t_outside and the planar contact temperature
    (e_i T_i + e_o T_o)/(e_i + e_o), e = sqrt(k rho c), and falls with time (measured
    300.534, 300.442, 300.227 K)."""
    ei, eo = CASE.inner.effusivity, CASE.outer.effusivity
    tc = (ei * CASE.t_inner + eo * CASE.t_outer) / (ei + eo)
    s = [measured["surface"][t] for t in CASE.outputs]
    assert all(CASE.t_outer < x < tc for x in s) and s[0] > s[1] > s[2]
    assert np.allclose(s, [300.534, 300.442, 300.227], rtol=0, atol=2e-3)


def test_limits():
    """The two limits' own checks: the conduction series against its short-time form; the
    Kronig-Brink eigenproblem (the shells' volumes sum to 4/3 pi; lambda_1 = 1.678, the value
    behind the long-time Sherwood number 32 lambda_1/3 = 17.9; Kronig & Brink's own estimate
    1.656 is 1.3 % lower) and the weights sum to 1 at Fo = 0 within 1e-5."""
    fo = 0.02
    n = np.arange(1, 201)
    series = 6 / math.pi**2 * np.sum(np.exp(-n * n * math.pi**2 * fo) / (n * n))
    short = 1 - 6 * math.sqrt(fo / math.pi) + 3 * fo
    assert abs(series - short) < 1e-14
    assert fh.conduction_fraction(0.0)[0] == 1.0
    lam, c = fh.kronig_brink_modes()
    assert abs(lam[0] - 1.678) < 1e-3 and abs(lam[0] - 1.656) > 0.02
    assert np.allclose(lam[1:3], [8.599, 20.965], rtol=1e-3)
    assert abs(c.sum() - 1) < 1e-5
    a, vp = fh._hill_streamline_integrals(np.array([1e-4, 0.5, 1 - 1e-9]))
    assert abs(a[2]) < 1e-6 and abs(vp[2] - math.pi**2 * math.sqrt(2) / 4) < 1e-6
    assert abs(a[0] - 64 * math.pi / 3) < 0.01  # the sphere: oint 8 sin^2 dS


def test_limits_bracket_the_fem(measured):
    """The FEM's inner mean lies between the Kronig-Brink limit (infinitely fast circulation)
    and pure conduction, both with the surface at 300 K: measured 393.898, 355.263, 314.076 K
    against conduction 396.152, 364.920, 332.518 K and Kronig-Brink 353.803, 321.768,
    303.598 K at 0.15, 0.3, 0.6 s (internal Peclet number 15.7: closer to conduction early,
    moving towards the circulating limit)."""
    want = {0.15: 393.898, 0.3: 355.263, 0.6: 314.076}
    for t in CASE.outputs:
        m = measured["mean"][t]
        cond, kb = measured["limits"][t]
        assert kb < m < cond, (t, kb, m, cond)
        assert abs(m - want[t]) < 0.02, (t, m)
    # the FEM leaves conduction behind as the circulation sets in
    gap = [(measured["limits"][t][0] - measured["mean"][t])
           / (measured["limits"][t][0] - measured["limits"][t][1]) for t in CASE.outputs]
    assert gap[0] < gap[1] < gap[2]


# K. Round-off: the FEM reproduces bit for bit on this machine; the CSVs hold 9 (table) and 10
# (cooling) significant digits, 1e-6 K and 1e-7 K; a 10 % change of one grading parameter moves
# T by more than 1e-4 K (see reference/README.md). 5e-6 K separates the two.
REPRO_TOL = 5e-6


def test_committed_csv_is_reproduced(sol):
    """Regenerate reference/data/hill_sphere_fem.csv and compare.
    A regression test: the FEM against its own committed output. It guards the committed file
    against drift (a change of solver, library or grading) and proves nothing about the FEM's
    accuracy, which the other tests here check (convergence, balances, limits)."""
    committed = fh.read_csv(fh.DATA)
    fresh = fh.fresh_rows(sol)
    assert committed.shape == fresh.shape
    assert np.array_equal(committed[:, :4], fresh[:, :4])
    worst = float(np.max(np.abs(committed[:, 4] - fresh[:, 4])))
    assert worst < REPRO_TOL, worst


def test_committed_cooling_is_reproduced(sol):
    """Regenerate reference/data/hill_sphere_cooling.csv and compare.
    A regression test: the FEM against its own committed output. It guards the committed file
    against drift (a change of solver, library or grading) and proves nothing about the FEM's
    accuracy, which the other tests here check (convergence, balances, limits)."""
    committed = fh.read_csv(fh.COOLING)
    fresh = np.array(fh.cooling_rows(sol), dtype=float)
    assert committed.shape == fresh.shape
    assert np.array_equal(committed[:, 0], fresh[:, 0])
    worst = float(np.max(np.abs(committed[:, 1:] - fresh[:, 1:])))
    assert worst < REPRO_TOL, worst
    assert len(committed) <= 400
    for t in CASE.outputs:
        assert t in committed[:, 0]


@pytest.mark.slow
def test_convergence(sol):
    """Halving every element and every step changes T by less than 0.2 K (1e-3 of 200 K) at
    every table node and output time (measured: see reference/README.md, ~5e-3 K)."""
    fine = fh.solve(CASE, replace(P0, level=1))
    for t, (d, r, th, ph) in fh.compare(sol, fine).items():
        assert d < fh.CONVERGENCE_TOL, (t, d, r, th, ph)
        assert d < 0.02, (t, d, r, th, ph)  # as measured, with a margin of 4
