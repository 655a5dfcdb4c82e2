//! The tests of [`super`] (`solver.rs`).

use super::*;
use crate::flow::two_phase::diagnostics::cell_velocity;
use crate::flow::two_phase::grid::Boundary;
use crate::flow::two_phase::shapes::ball_fraction;

/// The parameters of a run without gravity: two fluids and the surface tension, the
/// Courant number 0.3, no largest step, the solvers' tolerances 1e-10, the default curvature
/// cells and capillary step. A test changes what it needs with `..`.
fn no_gravity(inner: Fluid, outer: Fluid, sigma: f64) -> TwoPhaseParams {
    TwoPhaseParams {
        inner,
        outer,
        sigma,
        gravity: [0.0; 3],
        cfl: 0.3,
        dt_max: f64::INFINITY,
        divergence_tol: 1e-10,
        viscous_tol: 1e-10,
        curvature_cells: CurvatureCells::Neighbours,
        capillary_factor: 1.0,
        phase: Default::default(),
    }
}

/// Static drop: (max |u| mu / sigma, pressure jump / (sigma (d - 1) / R), steps).
/// In a periodic box of 5 R, or with `walled` in a box of 4 R with free-slip walls (the
/// `static_drop` benchmark's).
fn static_drop(dims: usize, ratio: f64, per_radius: usize, capillary_times: f64, walled: bool) -> (f64, f64, usize) {
    static_drop_on(Phase::Vof, dims, ratio, per_radius, capillary_times, walled)
}

/// [`static_drop`] with the phase carried by `phase`.
fn static_drop_on(
    phase: Phase,
    dims: usize,
    ratio: f64,
    per_radius: usize,
    capillary_times: f64,
    walled: bool,
) -> (f64, f64, usize) {
    let r = 0.2;
    let h = r / per_radius as f64;
    let side = if walled { 4.0 * r } else { 1.0 };
    let n = (side / h).round() as usize;
    let shape = if dims == 2 { [n, n, 1] } else { [n, n, n] };
    let wall_z = if dims == 2 { Boundary::Periodic } else { Boundary::FreeSlip };
    let bc = if walled { [Boundary::FreeSlip, Boundary::FreeSlip, wall_z] } else { [Boundary::Periodic; 3] };
    let g = Grid::new(shape, h, bc).unwrap();
    let (rho, sigma) = (1.0, 1.0);
    // Laplace number La = sigma rho D / mu^2 = 12000
    let mu = (sigma * rho * 2.0 * r / 12000.0f64).sqrt();
    let params =
        TwoPhaseParams { phase, ..no_gravity(Fluid { rho, mu }, Fluid { rho: rho / ratio, mu: mu / ratio }, sigma) };
    let c = if walled {
        [0.4131, 0.3887, if dims == 2 { 0.0 } else { 0.4053 }]
    } else {
        [0.5 + 0.013, 0.5 - 0.007, if dims == 2 { 0.0 } else { 0.5 + 0.003 }]
    };
    let f = ball_fraction(&g, c, r, true);
    let mut s = TwoPhase::new(&g, params, f).unwrap();
    let t_sigma = (rho * (2.0 * r).powi(3) / sigma).sqrt();
    let mut steps = 0;
    while s.time() < capillary_times * t_sigma {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
        steps += 1;
    }
    let umax = (0..g.len())
        .map(|c| cell_velocity(&g, s.velocity(), c).iter().map(|v| v * v).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    // mean pressure inside r < R/2 and outside r > 1.5 R
    let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0, 0.0, 0);
    for cell in 0..g.len() {
        let x = g.centre(g.cell(cell));
        let d = (0..dims).map(|a| (x[a] - c[a]).powi(2)).sum::<f64>().sqrt();
        if d < 0.5 * r {
            pin += s.pressure()[cell];
            nin += 1;
        } else if d > 1.5 * r {
            pout += s.pressure()[cell];
            nout += 1;
        }
    }
    let jump = pin / nin as f64 - pout / nout as f64;
    (umax * mu / sigma, jump / (sigma * (dims - 1) as f64 / r), steps)
}

/// Balanced force with height-function curvature, 2D, 16 cells per radius, La = 12000,
/// 0.1 capillary times: the Laplace jump sigma / R within 1 % (measured +0.19 % at density
/// ratio 1 and 1000) and spurious currents max|u| mu / sigma below 2e-5 (measured 2.6e-6
/// and 4.9e-6). The longer runs are the `static_drop` flow benchmark.
#[test]
fn static_drop_keeps_the_laplace_jump() {
    for ratio in [1.0, 1000.0] {
        let (ca, jump, _) = static_drop(2, ratio, 16, 0.1, false);
        assert!((jump - 1.0).abs() < 0.01, "ratio {ratio}: jump {jump} of sigma / R");
        assert!(ca < 2e-5, "ratio {ratio}: capillary number {ca:e}");
    }
}

/// The same in 3D at 8 cells per radius over one capillary time, density ratio 1: the jump
/// 2 sigma / R within 1 % (measured +0.31 %) and max|u| mu / sigma at the end below 1e-4
/// (measured 1.8e-5). This is the test of the curvature's 3D fallback order (neighbours'
/// mean before the facet fit): with the fit first the same run gave -1.37 % and 6.6e-3.
#[test]
fn static_drop_3d_keeps_the_laplace_jump() {
    let (ca, jump, steps) = static_drop(3, 1.0, 8, 1.0, false);
    println!("3D static drop, 8 cells per radius, 1 capillary time: Ca {ca:.3e}, jump {jump:.5}, {steps} steps");
    assert!((jump - 1.0).abs() < 0.01, "jump {jump} of 2 sigma / R");
    assert!(ca < 1e-4, "capillary number {ca:e}");
}

/// 2D at 8 cells per radius and density ratio 1000 in the benchmark's walled 4R box over 20
/// capillary times: max|u| mu / sigma at the end below 5e-4 (measured 1.0e-4) and the jump
/// within 1.2 % (measured +0.80 %). This is the test of the curvature's 2D fallback order
/// (an uncut cell takes its neighbours' mean before the facet fit): with the fit first the
/// same run gave 5.4e-3 and +1.19 %.
#[test]
fn static_drop_2d_coarse_keeps_the_currents_small() {
    let (ca, jump, steps) = static_drop(2, 1000.0, 8, 20.0, true);
    println!("2D static drop, 8 cells per radius, ratio 1000, 20 capillary times: Ca {ca:.3e}, jump {jump:.5}, {steps} steps");
    assert!((jump - 1.0).abs() < 0.012, "jump {jump} of sigma / R");
    assert!(ca < 5e-4, "capillary number {ca:e}");
}

/// The particle phase's static drop, 2D, 16 cells per radius, La = 12000, 0.1 capillary
/// times, in the benchmark's walled box: the Laplace jump sigma / R within 1 % (measured
/// +0.16 % at density ratio 1, +0.11 % at 1000) and max|u| mu / sigma below 2e-3 (measured
/// 6.5e-4 and 6.9e-4, some 200 times the VOF's: the curvature of the particles' colour is
/// noisier, `particle_phase` module docs). The longer runs are the `static_drop` flow
/// benchmark with `flow.phase = "particles"`.
#[test]
fn particle_phase_static_drop_keeps_the_laplace_jump() {
    for ratio in [1.0, 1000.0] {
        let (ca, jump, steps) = static_drop_on(Phase::Particles(Default::default()), 2, ratio, 16, 0.1, true);
        println!("particle phase, ratio {ratio}: Ca {ca:.3e}, jump {jump:.5}, {steps} steps");
        assert!((jump - 1.0).abs() < 0.01, "ratio {ratio}: jump {jump} of sigma / R");
        assert!(ca < 2e-3, "ratio {ratio}: capillary number {ca:e}");
    }
}

/// A particle-phase solver restored from its state takes the steps it would have taken, bit
/// for bit; a state whose particles do not match the parameters' phase is refused.
#[test]
fn particle_phase_state_round_trips() {
    let g = Grid::new([24, 24, 1], 1.0 / 24.0, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let params = TwoPhaseParams {
        phase: Phase::Particles(Default::default()),
        ..no_gravity(Fluid { rho: 1.0, mu: 0.01 }, Fluid { rho: 0.1, mu: 0.001 }, 1.0)
    };
    let f = ball_fraction(&g, [0.52, 0.47, 0.0], 0.25, true);
    let mut a = TwoPhase::new(&g, params.clone(), f).unwrap();
    for _ in 0..3 {
        let dt = a.stable_dt();
        a.step(dt).unwrap();
    }
    let mut b = TwoPhase::from_state(params.clone(), a.state()).unwrap();
    for _ in 0..3 {
        let dt = a.stable_dt();
        a.step(dt).unwrap();
        b.step(dt).unwrap();
    }
    assert!(a.fraction().iter().zip(b.fraction()).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert!(a.velocity()[0].iter().zip(&b.velocity()[0]).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(a.particle_phase(), b.particle_phase());
    let vof = TwoPhaseParams { phase: Phase::Vof, ..params.clone() };
    assert!(TwoPhase::from_state(vof.clone(), a.state()).is_err());
    let plain = TwoPhase::new(&g, vof, ball_fraction(&g, [0.5, 0.5, 0.0], 0.25, true)).unwrap();
    let e = TwoPhase::from_state(params, plain.state()).err().unwrap().to_string();
    assert!(e.contains("holds none"), "{e}");
}

/// A drop of density ratio 1000 carried by a uniform flow through a periodic box without
/// surface tension keeps the flow uniform: the momentum is advected with the mass fluxes
/// of the density it belongs to (measured deviation 0 m/s after 40 steps).
#[test]
fn uniform_flow_carries_a_heavy_drop_unchanged() {
    let g = Grid::new([32, 32, 1], 1.0 / 32.0, [Boundary::Periodic; 3]).unwrap();
    let params = TwoPhaseParams {
        divergence_tol: 1e-12,
        viscous_tol: 1e-12,
        ..no_gravity(Fluid { rho: 1000.0, mu: 1e-3 }, Fluid { rho: 1.0, mu: 1e-5 }, 0.0)
    };
    let f = ball_fraction(&g, [0.5, 0.5, 0.0], 0.2, true);
    let mut s = TwoPhase::new(&g, params, f).unwrap();
    s.u[0].fill(0.6);
    s.u[1].fill(-0.3);
    for _ in 0..40 {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
    }
    let dev = s.u[0].iter().map(|v| (v - 0.6).abs()).chain(s.u[1].iter().map(|v| (v + 0.3).abs())).fold(0.0, f64::max);
    assert!(dev < 1e-9, "uniform flow changed by {dev:e} m/s");
}

/// Hysing's case 1 at h = 1/20: its grid and the solver at rest (the heat's tests ride on it too).
pub(crate) fn hysing_coarse() -> (Grid, TwoPhase) {
    let g = Grid::new([20, 40, 1], 1.0 / 20.0, [Boundary::FreeSlip, Boundary::NoSlip, Boundary::Periodic]).unwrap();
    let params = TwoPhaseParams {
        inner: Fluid { rho: 100.0, mu: 1.0 },
        outer: Fluid { rho: 1000.0, mu: 10.0 },
        sigma: 24.5,
        gravity: [0.0, -0.98, 0.0],
        cfl: 0.25,
        dt_max: 0.01,
        divergence_tol: 1e-10,
        viscous_tol: 1e-10,
        curvature_cells: CurvatureCells::Neighbours,
        capillary_factor: 1.0,
        phase: Default::default(),
    };
    let f = ball_fraction(&g, [0.5, 0.5, 0.0], 0.25, true);
    let s = TwoPhase::new(&g, params, f).unwrap();
    (g, s)
}

/// Same bits whatever the thread count: a rising bubble between walls, 10 steps.
#[test]
fn same_bits_on_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let (_, mut s) = hysing_coarse();
            for _ in 0..10 {
                let dt = s.stable_dt();
                s.step(dt).unwrap();
            }
            (s.f.clone(), s.u.clone(), s.p.clone())
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.0.iter().zip(&b.0).all(|(x, y)| x.to_bits() == y.to_bits()), "fractions differ");
    for k in 0..2 {
        assert!(a.1[k].iter().zip(&b.1[k]).all(|(x, y)| x.to_bits() == y.to_bits()), "velocity {k} differs");
    }
    assert!(a.2.iter().zip(&b.2).all(|(x, y)| x.to_bits() == y.to_bits()), "pressure differs");
}

/// Bad parameters and fields are refused with a message.
#[test]
fn bad_input_is_refused() {
    let g = Grid::new([8, 8, 1], 0.125, [Boundary::Periodic; 3]).unwrap();
    let ok =
        TwoPhaseParams { dt_max: 1.0, ..no_gravity(Fluid { rho: 1.0, mu: 0.1 }, Fluid { rho: 1.0, mu: 0.1 }, 1.0) };
    let f = vec![0.0; g.len()];
    assert!(TwoPhase::new(&g, ok.clone(), f.clone()).is_ok());
    assert!(TwoPhase::new(&g, ok.clone(), vec![0.0; 3]).is_err());
    let mut bad = f.clone();
    bad[3] = 1.5;
    assert!(TwoPhase::new(&g, ok.clone(), bad).is_err());
    assert!(TwoPhase::new(&g, TwoPhaseParams { cfl: 0.7, ..ok.clone() }, f.clone()).is_err());
    assert!(TwoPhase::new(&g, TwoPhaseParams { inner: Fluid { rho: -1.0, mu: 0.1 }, ..ok.clone() }, f.clone()).is_err());
    assert!(TwoPhase::new(&g, TwoPhaseParams { gravity: [0.0, 0.0, 1.0], ..ok.clone() }, f.clone()).is_err());
    let mut s = TwoPhase::new(&g, ok, f).unwrap();
    assert!(s.step(f64::NAN).is_err());
}

/// The drop of Gerris's static-drop test (D = 0.4, D / h = 25.6, La = 1200, density ratio 1,
/// free-slip box 2.5 D wide) centred on a cell centre instead of a vertex, to t = 1.5 s (tau =
/// 0.17): with `Neighbours` the largest face speed holds at about 2.5e-6 m/s, driven by an
/// empty cell beside a sliver (f = 0.0027) near the diagonal whose own heights give a
/// curvature 0.3 % above the cut cells' (5.0305 against 5.0148 /m); with `Interfacial` that
/// cell has no curvature, the face takes the cut cell's value and the speed falls below 1e-7.
#[test]
fn uncut_cells_curvature_holds_currents_that_interfacial_cells_remove() {
    let n = 64;
    let h = 1.0 / n as f64;
    let g = Grid::new([n, n, 1], h, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let mu = (0.4f64 / 1200.0).sqrt();
    let speed = |cells: CurvatureCells| {
        let params = TwoPhaseParams {
            divergence_tol: 1e-12,
            viscous_tol: 1e-12,
            curvature_cells: cells,
            ..no_gravity(Fluid { rho: 1.0, mu }, Fluid { rho: 1.0, mu }, 1.0)
        };
        let f = ball_fraction(&g, [0.5 + 0.5 * h, 0.5 + 0.5 * h, 0.0], 0.2, true);
        let mut s = TwoPhase::new(&g, params, f).unwrap();
        while s.time() < 1.5 {
            let dt = s.stable_dt();
            s.step(dt).unwrap();
        }
        (0..2).flat_map(|a| s.velocity()[a].iter()).fold(0.0f64, |m, v| m.max(v.abs()))
    };
    let (all, pairs) = (speed(CurvatureCells::Neighbours), speed(CurvatureCells::Interfacial));
    println!("cell-centred static drop, La = 1200, t = 1.5 s: max face speed {all:.3e} (neighbours), {pairs:.3e} (interfacial) m/s");
    assert!(all > 1e-6, "neighbours: {all:e}");
    assert!(pairs < 1e-7, "interfacial: {pairs:e}");
}

/// At rest the step is the capillary limit `sqrt((rho_1 + rho_2) h^3 / (4 pi sigma))` times
/// `capillary_factor`, to the bit for the factor 1 and to round-off for another.
#[test]
fn capillary_factor_scales_the_capillary_step() {
    let g = Grid::new([16, 16, 1], 0.05, [Boundary::Periodic; 3]).unwrap();
    let dt = |factor: f64| {
        let params = TwoPhaseParams {
            capillary_factor: factor,
            phase: Default::default(),
            ..no_gravity(Fluid { rho: 1.0, mu: 0.01 }, Fluid { rho: 3.0, mu: 0.01 }, 0.7)
        };
        TwoPhase::new(&g, params, ball_fraction(&g, [0.4, 0.4, 0.0], 0.2, true)).unwrap().stable_dt()
    };
    let brackbill = (4.0 * 0.05f64.powi(3) / (4.0 * std::f64::consts::PI * 0.7)).sqrt();
    assert_eq!(dt(1.0).to_bits(), brackbill.to_bits());
    let basilisk = dt(std::f64::consts::SQRT_2);
    assert!((basilisk / brackbill - std::f64::consts::SQRT_2).abs() < 1e-15, "{basilisk} / {brackbill}");
}
