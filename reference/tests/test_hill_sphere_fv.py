"""The Hill sphere's second reference (reference/fv_hill_sphere.py: finite volumes on a spherical
grid with r = R a face, SDIRK3 in time) against the committed FEM table and cooling curve
(reference/data/hill_sphere_fem.csv, hill_sphere_cooling.csv), which it confirms by a
discretisation that shares nothing with the FEM but the problem, and its own invariants."""

import numpy as np
import pytest

import fem_hill_sphere as fh
import fv_hill_sphere as fv

CASE = fh.load()
P0 = fv.Params()


@pytest.fixture(scope="module")
def model():
    return fv.HillFV(CASE, P0)


@pytest.fixture(scope="module")
def run(model):
    """The level-0 run to t = 0.6 s (~50 s), with the heat and the inner mean at every step."""
    g = model.grid
    inner = np.zeros((g.nr, g.nt), dtype=bool)
    inner[: g.iR] = True
    cap_in = np.where(inner.ravel(), model.cap, 0.0)
    trace = []

    def on_step(n, t, theta):
        trace.append((t, model.heat(theta), float(cap_in @ theta / cap_in.sum())))

    sol = model.run(on_step)
    return sol, np.array(trace)


def test_discrete_flow_is_divergence_free_and_tangent_to_the_sphere(model):
    """The stream-function fluxes: every cell's net outflow below 1e-13 of the largest face
    flux (measured 0 to a few ulps), no flux through r = R or the axes, and the flux
    through each radial face equal to the quadrature of u.n over it (Hill's formulas,
    fem_hill_sphere.HillSphere.velocity), which catches a sign or factor in the flux."""
    q_r, q_t = model.q_r, model.q_t
    net = (q_r[1:] - q_r[:-1]) + (q_t[:, 1:] - q_t[:, :-1])
    scale = max(np.abs(q_r).max(), np.abs(q_t).max())
    assert np.abs(net).max() < 1e-13 * scale
    assert np.all(q_r[model.grid.iR] == 0.0) and np.all(q_t[:, [0, -1]] == 0.0)
    g = model.grid
    i = g.iR + 40  # a face in the water, where the potential flow is analytic
    r = g.rf[i]
    th = np.linspace(g.tf[0], g.tf[-1], 200001)
    ur, uz = CASE.velocity(r * np.sin(th), r * np.cos(th))
    un = ur * np.sin(th) + uz * np.cos(th)
    dens = 2 * np.pi * r * r * np.sin(th) * un
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (dens[1:] + dens[:-1]) * np.diff(th))])
    exact = np.diff(np.interp(g.tf, th, cum))
    assert np.abs(q_r[i] - exact).max() < 1e-6 * np.abs(exact).max()


def test_conduction_and_advection_keep_the_heat(model):
    """Every column of L sums to zero but those of the outer sphere's outflow cells: the
    interior faces move heat between cells and lose none (to 1e-12 of the column's size)."""
    L = model.L.tocsc()
    col = np.asarray(L.sum(axis=0)).ravel()
    size = np.asarray(abs(L).sum(axis=0)).ravel()
    g = model.grid
    edge = np.zeros((g.nr, g.nt), dtype=bool)
    edge[-1] = True
    assert np.all(np.abs(col[~edge.ravel()]) <= 1e-12 * size[~edge.ravel()])


@pytest.mark.slow
def test_heat_kept_and_temperatures_bounded(model, run):
    """Nothing reaches the outer sphere by 0.6 s (the FEM: 4e-6 K on the cube's faces), so the
    excess heat int rho c (T - t_outside) dV stays its initial value: within 1e-9 relative at
    every step (measured 1.4e-14). The central scheme has no limiter, yet T stays within
    [t_outside, t_inside] to 1e-9 K at the outputs (measured 1.8e-12 K below t_outside, and the
    maximum below t_inside from 0.15 s on)."""
    sol, trace = run
    q0 = model.heat(model.initial())
    assert np.abs(trace[:, 1] / q0 - 1.0).max() < 1e-9
    d = CASE.t_inner - CASE.t_outer
    for t, th in sol.items():
        assert th.min() > -1e-9 and th.max() < d + 1e-9, (t, th.min(), th.max() - d)


@pytest.mark.slow
def test_fem_table_agrees_with_the_finite_volumes(model, run):
    """Every node of the committed FEM table (both phases, 0.15, 0.3, 0.6 s) against the finite
    volumes at the same (r, theta).

    The bound is the accuracy the FEM reference is required to have, 0.2 K (1e-3 of the 200 K
    difference, fem_hill_sphere.CONVERGENCE_TOL), fixed before this comparison existed.
    Measured (gas / water): 9.3e-3 / 5.0e-4 K at 0.15 s, 8.9e-3 / 1.9e-3 K at 0.3 s,
    4.1e-3 / 5.2e-3 K at 0.6 s. Where the gas's difference peaks at 0.15 s (0.2 R on the
    downstream axis), the FEM with its time step halved moves 5.1e-3 K towards the finite
    volumes, its mesh halved as well 7e-5 K more: that part is the FEM's BDF2 step
    (reference/README.md)."""
    sol, _ = run
    worst = fv.compare_with_table(model, sol)
    assert set(worst) == {(t, ph) for t in CASE.outputs for ph in (0, 1)}
    bad = {k: v for k, v in worst.items() if not v[0] < fh.CONVERGENCE_TOL}
    assert not bad, bad
    # Closer: within the sum of the two methods' own error estimates at the table nodes (the
    # FEM's level-0 to level-1 change, 5.2e-3 K; the finite volumes' change with the gas cells
    # halved, 7.1e-3 K) times 1.6. The gas side of the series resistance at r = R taken with
    # the water's k moves the finite volumes by 0.16 K: inside 0.2 K, caught here.
    bad = {k: v for k, v in worst.items() if not v[0] < 2e-2}
    assert not bad, bad


@pytest.mark.slow
def test_fem_cooling_curve_agrees_with_the_finite_volumes(run):
    """The gas's volume mean temperature against the FEM's cooling curve at every row after
    t = 0 (the finite volumes' steps interpolated linearly between), within the same 0.2 K.
    Measured: 1.9e-2 K at the FEM's first row (4.4 us, where the gas's layer is a few cells of
    either grid thick), 1.5e-3, 1.3e-3, 1.1e-3 K at 0.15, 0.3, 0.6 s."""
    _, trace = run
    rows = fh.read_csv(fh.COOLING)
    t, fem = rows[1:, 0], rows[1:, 1]
    assert t[-1] == CASE.outputs[-1] and len(t) > 100
    mean = CASE.t_outer + np.interp(t, trace[:, 0], trace[:, 2])
    assert np.abs(mean - fem).max() < fh.CONVERGENCE_TOL
