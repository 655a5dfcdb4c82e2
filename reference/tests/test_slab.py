"""The FEM reference of the slab: conservation, agreement with the analytic solution, the
contact temperature, and reproduction of the committed reference/data/slab_fem.csv."""

import numpy as np
import pytest

import case_file
import fem_slab
import slab_case

CASE = slab_case.load()


@pytest.fixture(scope="module")
def run():
    """One level-0 run to the last output time, recording the energy at every step."""
    p = fem_slab.Params()
    fem = fem_slab.SlabFEM(CASE, p)
    times = fem_slab.time_grid(CASE, p)
    marks = CASE.all_output_times()
    idx = {int(np.argmin(np.abs(times - t))): t for t in marks}
    energy = []
    fem_state = fem.run(times, set(idx), on_step=lambda n, th: energy.append(fem.energy(th)))
    sol = {idx[i]: th for i, th in fem_state.items()}
    return fem, times, sol, np.array(energy)


def test_output_times_are_the_rust_study_times():
    # docs/paper-notes.md §1 and §4: dt from air's diffusivity; Nx = 60 reaches 5, 15, 55, 200 steps
    assert CASE.output_steps(60) == [5, 15, 55, 200]
    assert CASE.output_steps(120) == [20, 60, 220, 800]
    assert CASE.output_steps(30) == [1, 4, 14, 50]
    expect = [15.9239, 47.7718, 175.1634, 636.9579]
    assert np.allclose(CASE.output_times(60), expect, atol=1e-4)
    assert len(CASE.all_output_times()) == 7


def test_mesh_has_a_node_on_the_interface(run):
    fem = run[0]
    assert fem.x[fem.i_interface] == CASE.x_i
    assert fem.x[0] == 0.0 and fem.x[-1] == CASE.length


def test_energy_conserved(run):
    """int rho c T is constant to round-off (adiabatic ends, BE and BDF2 both conserve it)."""
    fem, _, _, energy = run
    e0 = fem.energy(fem.initial_theta())
    exact0 = (CASE.t_gas * CASE.gas.rho * CASE.gas.c * CASE.x_i
              + CASE.t_liquid * CASE.liquid.rho * CASE.liquid.c * (CASE.length - CASE.x_i))
    assert abs(e0 - exact0) <= 1e-12 * exact0  # the projection keeps the exact energy
    drift = np.max(np.abs(energy - e0)) / e0
    assert drift <= 1e-12, drift
    # stricter: the excess energy int rho c (T - T_g), about 3.1e6 J/m^2
    excess0 = e0 - CASE.t_gas * fem.heat_capacity
    excess = energy - CASE.t_gas * fem.heat_capacity
    assert np.max(np.abs(excess - excess0)) <= 1e-12 * excess0


# Tolerances: the convergence check (fem_slab.py --check-convergence) measures the level-0
# error below 1e-7 K at every output time (max 8.8e-8 K at t = 51 s, 9.6e-9 K at 637 s).
TOL_FINAL = 1e-7  # K, at t = 636.96 s
TOL_ALL = 2e-7  # K, at every output time


def test_fem_matches_analytic(run):
    fem, _, sol, _ = run
    xs = np.concatenate([CASE.particle_x(n) for n in CASE.resolutions])
    P = fem.probe(xs)
    for t, th in sol.items():
        d = np.max(np.abs(CASE.t_gas + P @ th - CASE.exact(xs, t)))
        assert d < (TOL_FINAL if t > 600 else TOL_ALL), (t, d)
    t_end = max(sol)
    assert abs(t_end - 636.9579) < 1e-4


def test_contact_temperature():
    """docs/paper-notes.md §7: T_c = 300.99693 K; the analytic solution takes it on both sides of x_i."""
    assert abs(CASE.contact_temperature - 300.99693) < 5e-6
    for t in CASE.all_output_times():
        l = CASE.exact(CASE.x_i - 1e-12, t)
        r = CASE.exact(CASE.x_i + 1e-12, t)
        assert abs(l - CASE.contact_temperature) < 1e-9
        assert abs(r - CASE.contact_temperature) < 1e-9


def test_fem_interface_temperature(run):
    fem, _, sol, _ = run
    for t, th in sol.items():
        ti = CASE.t_gas + th[fem.i_interface]
        assert abs(ti - 300.99693) < 5e-6
        # measured within 2e-13 K of T_c at every output time
        assert abs(ti - CASE.contact_temperature) < 1e-10, (t, ti - CASE.contact_temperature)


def test_wall_image_size():
    """docs/paper-notes.md §8 / src/cases/slab.rs: the wall image is 7.7e-5 K at x = 0, t = 637 s."""
    from scipy.special import erf
    t = 637.0
    tc = CASE.contact_temperature
    no_image = tc + (CASE.t_gas - tc) * erf(CASE.x_i / (2 * np.sqrt(CASE.gas.alpha * t)))
    d = abs(float(CASE.exact(0.0, t)) - no_image)
    assert 7.6e-5 < d < 7.8e-5


# K. Round-off: two runs that differ only in round-off (unknown T - T_g against T - T_c) agree
# to 6e-15 K. A 10 % change of one grading parameter moves T by 1e-8 to 6e-8 K.
REPRO_TOL = 1e-9


def test_committed_csv_is_reproduced(run):
    """Regenerate the rows of reference/data/slab_fem.csv and compare (catches a changed
    library version, script or case file). A regression test: the FEM against its own committed
    output; the FEM's accuracy is what the analytic comparisons check, not this."""
    fem, _, sol, _ = run
    committed = fem_slab.read_csv(fem_slab.DATA)
    assert len(committed) == sum(n * len(CASE.outputs) for n in CASE.resolutions)
    fresh = fem_slab.rows(CASE, fem, sol, CASE.resolutions)
    assert len(fresh) == len(committed)
    worst = 0.0
    for a, b in zip(committed, fresh):
        assert a[:2] == b[:2]
        assert a[2] == b[2] and a[3] == b[3]  # n dt and (i + 1/2) dx: bit for bit
        worst = max(worst, abs(a[4] - b[4]))
    assert worst < REPRO_TOL, worst


# The data file names the case-file parameters it was computed from (`# param` lines, see
# reference/case_file.py); the Rust loader checks them too. A case-file change without a
# regeneration of reference/data/slab_fem.csv fails here, before any FEM run.


def test_header_params_match_the_case_file():
    lines = CASE.param_lines()
    bad = case_file.header_mismatch(lines, fem_slab.DATA)
    assert not bad, "regenerate with `python reference/fem_slab.py`:\n" + "\n".join(bad)
    assert lines[0] == "# param setup.length_x = 1.5"
    assert "# param materials.water.rho = 1000.0" in lines


@pytest.mark.parametrize("old,new,key", [
    ("t_liquid = 301.0", "t_liquid = 302.0", "setup.t_liquid"),
    ("k = 0.598", "k = 0.6", "materials.water.k"),
    ("factor = 0.144", "factor = 0.12", "time.factor"),
])
def test_header_check_catches_a_changed_case_file(tmp_path, old, new, key):
    """A changed parameter in a copy of studies/slab.toml makes the header comparison fail."""
    text = slab_case.CASE_FILE.read_text(encoding="utf-8")
    assert text.count(old) == 1, old
    changed = tmp_path / "slab.toml"
    changed.write_text(text.replace(old, new), encoding="utf-8")
    bad = case_file.header_mismatch(slab_case.load(changed).param_lines(), fem_slab.DATA)
    assert bad and any(key in b for b in bad), bad
