//! The heat transport against what it must keep: the total heat, the bounds of the initial
//! temperatures, a uniform temperature while the interface moves, the face rules' orders, the
//! equilibrium of a closed box, and its refusals. Properties are the hot-bubble case's: gas `rho c` = 1014 J/(m^3 K) at 500 K
//! inside, liquid 875.5 x 1900 J/(m^3 K) at 300 K outside.

use super::*;
use crate::finite_volume::Variant;
use crate::flow::two_phase::grid::Boundary;
use crate::flow::two_phase::shapes::ball_fraction;
use crate::flow::two_phase::solver::tests::hysing_coarse;
use crate::flow::two_phase::step::{mesh_of, scheme_step};
use crate::flow::two_phase::vof;
use crate::{Material, VofStart};
use std::sync::Arc;

const GAS: Thermal = Thermal { rho_c: 1014.0, k: 0.0338 };
const LIQUID: Thermal = Thermal { rho_c: 875.5 * 1900.0, k: 0.13 };
const T_GAS: f64 = 500.0;
const T_LIQUID: f64 = 300.0;

/// Temperatures tied to the phase: `T_GAS` where `f > 1/2`, else `T_LIQUID`, and the cells'
/// capacity-weighted mix in between (the heat content of the two phases in the cell).
fn tied(f: &[f64]) -> Vec<f64> {
    f.iter()
        .map(|&x| {
            let (a, b) = (GAS.rho_c * x, LIQUID.rho_c * (1.0 - x));
            (a * T_GAS + b * T_LIQUID) / (a + b)
        })
        .collect()
}

/// Runs `steps` steps of the VOF and the heat together in the fixed face velocities `u`;
/// returns the largest excursion past `[T_LIQUID, T_GAS]` [K] and the largest relative heat
/// change over the run.
fn run(g: &Grid, f: &mut [f64], heat: &mut Heat, u: &[Vec<f64>; 3], dt: f64, steps: usize) -> (f64, f64) {
    let e0 = heat.energy(g, f);
    let (mut excursion, mut drift) = (0.0f64, 0.0f64);
    for s in 0..steps {
        let start = f.to_vec();
        let mut sweeps = Vec::new();
        vof::advect(g, f, u, dt, s, Some(&mut sweeps)).unwrap();
        heat.advance(g, &start, f, u, &sweeps, dt).unwrap();
        for &t in heat.temperature() {
            excursion = excursion.max(T_LIQUID - t).max(t - T_GAS);
        }
        drift = drift.max(((heat.energy(g, f) - e0) / e0).abs());
    }
    (excursion, drift)
}

/// Face velocities of the stream function `psi` sampled at the cell corners: `u = d psi/dy`,
/// `v = -d psi/dx` by differences, so the discrete divergence is zero to round-off.
fn from_stream(g: &Grid, psi: impl Fn(f64, f64) -> f64) -> [Vec<f64>; 3] {
    let h = g.h;
    let mut u = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
    for c in 0..g.len() {
        let [i, j, _] = g.cell(c);
        let (x, y) = (i as f64 * h, j as f64 * h);
        u[0][c] = (psi(x, y + h) - psi(x, y)) / h;
        u[1][c] = -(psi(x + h, y) - psi(x, y)) / h;
    }
    u
}

/// A hot gas disc carried diagonally across a periodic box for one period, without
/// conduction, with each face rule. Invariants: the total heat to round-off (the fluxes
/// telescope and the flow is uniform); for `upwind` and `bquick` the temperature inside
/// `[300, 500]` K (a uniform flow makes every sweep divergence free, so each donor-cell update
/// is a convex combination). Measured besides, not claimed: `vanleer` leaves the bounds by
/// 29.8 K, `quick` diverges (4.5e93 K outside them after the 160 steps: module docs, so it is
/// not run here), and every rule cools the gas by mixing alone (module docs):
/// its coolest full cell ends at 303.0 (upwind), 307.8 (bquick), 303.9 (vanleer) K from 500 K
/// (R = 12.8 cells, Courant number 0.4).
#[test]
fn a_translated_hot_disc_keeps_its_heat_and_bounds() {
    for variant in [Variant::Upwind, Variant::Bquick, Variant::VanLeer] {
        let n = 64;
        let g = Grid::new([n, n, 1], 0.02 / n as f64, [Boundary::Periodic; 3]).unwrap();
        let mut f = ball_fraction(&g, [0.0071, 0.0093, 0.0], 0.004, true);
        let mut heat =
            Heat::new(variant, &g, Thermal { k: 0.0, ..GAS }, Thermal { k: 0.0, ..LIQUID }, tied(&f)).unwrap();
        let (vx, vy) = (0.2, 0.1);
        let u = [vec![vx; g.len()], vec![vy; g.len()], vec![0.0; g.len()]];
        let steps = 160;
        let dt = 0.02 / vx / steps as f64; // Courant number 0.4 in x
        let (excursion, drift) = run(&g, &mut f, &mut heat, &u, dt, steps);
        let t = heat.temperature();
        let gas = (0..g.len()).filter(|&c| f[c] == 1.0).map(|c| t[c]).fold(f64::INFINITY, f64::min);
        let liquid = (0..g.len()).filter(|&c| f[c] == 0.0).map(|c| t[c]).fold(0.0, f64::max);
        eprintln!(
            "translation, {}: excursion {excursion:e} K, heat drift {drift:e}, coolest gas {gas} K, warmest liquid {liquid} K",
            variant.name()
        );
        assert!(drift < 1e-13, "{}: heat changed by {drift}", variant.name());
        if variant == Variant::VanLeer {
            // no bounds claimed with a capacity that jumps (module docs): measured
            eprintln!("{}: {excursion:e} K outside [300, 500] K", variant.name());
        } else {
            assert!(excursion < 1e-9, "{}: outside [300, 500] K by {excursion} K", variant.name());
        }
    }
}

/// LeVeque's single vortex on the unit square (free-slip walls, 64^2): the grid, a disc of
/// R = 0.15 at (0.5, 0.75) and the face velocities (largest speed 1).
fn vortex() -> (Grid, Vec<f64>, [Vec<f64>; 3]) {
    use std::f64::consts::PI;
    let n = 64;
    let g = Grid::new([n, n, 1], 1.0 / n as f64, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let f = ball_fraction(&g, [0.5, 0.75, 0.0], 0.15, true);
    let u = from_stream(&g, |x, y| (PI * x).sin().powi(2) * (PI * y).sin().powi(2) / PI);
    (g, f, u)
}

/// One temperature everywhere stays that temperature to round-off while the interface moves
/// and the cells' capacities change (LeVeque's vortex, whose sweeps compress and expand):
/// the heat fluxes are the capacity fluxes times the temperature, so the heat and the capacity
/// of every cell move together. A flux that gave the gas's volume the donor cell's mixed
/// capacity would fail this.
#[test]
fn a_uniform_temperature_stays_uniform_while_the_interface_moves() {
    let (g, mut f, u) = vortex();
    let mut heat =
        Heat::new(Variant::Upwind, &g, Thermal { k: 0.0, ..GAS }, Thermal { k: 0.0, ..LIQUID }, vec![400.0; g.len()])
            .unwrap();
    run(&g, &mut f, &mut heat, &u, 0.4 * g.h, 64);
    let worst = heat.temperature().iter().map(|t| (t - 400.0).abs()).fold(0.0, f64::max);
    eprintln!("uniform temperature: largest departure {worst:e} K");
    assert!(worst < 1e-9, "a uniform 400 K departed by {worst} K");
}

/// LeVeque's single vortex, out for half a period and back: the split sweeps compress and
/// expand the cells, so the dilatation term works. Invariants: the total heat to the
/// divergence's round-off; the bounds (the one weight that can go negative, module docs, was
/// measured not to: the excursion is 2.3e-13 K, round-off).
#[test]
fn the_single_vortex_keeps_the_heat_and_the_bounds() {
    let (g, mut f, out) = vortex();
    let mut heat =
        Heat::new(Variant::Upwind, &g, Thermal { k: 0.0, ..GAS }, Thermal { k: 0.0, ..LIQUID }, tied(&f)).unwrap();
    let back = out.clone().map(|c| c.into_iter().map(|v| -v).collect::<Vec<f64>>());
    let dt = 0.4 * g.h; // Courant number 0.4 at the largest speed, 1
    let steps = 128;
    let (e1, d1) = run(&g, &mut f, &mut heat, &out, dt, steps);
    let (e2, d2) = run(&g, &mut f, &mut heat, &back, dt, steps);
    eprintln!("single vortex: excursion {:e} K, heat drift {:e}", e1.max(e2), d1.max(d2));
    assert!(d1.max(d2) < 1e-12, "heat changed by {}", d1.max(d2));
    assert!(e1.max(e2) < 1e-9, "outside [300, 500] K by {} K", e1.max(e2));
}

/// A closed box, fluids at rest, gas in the left half at 500 K and liquid in the right at
/// 300 K: conduction alone keeps the total heat and tends to the one temperature that holds
/// it, `sum C T / sum C` (300.12 K: the gas holds 1/1640 of the liquid's capacity). The liquid is
/// made a hundred times more conductive than the case's, so that the box settles within the
/// run (about four of the liquid's diffusion times across it).
#[test]
fn a_closed_box_relaxes_to_the_equilibrium_temperature() {
    let n = 16;
    let g =
        Grid::new([n, 4, 1], 0.01 / n as f64, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let f: Vec<f64> = (0..g.len()).map(|c| if g.cell(c)[0] < n / 2 { 1.0 } else { 0.0 }).collect();
    let mut heat = Heat::new(Variant::Upwind, &g, GAS, Thermal { k: 13.0, ..LIQUID }, tied(&f)).unwrap();
    let e0 = heat.energy(&g, &f);
    let total_c: f64 = f.iter().map(|&x| heat.capacity(x)).sum::<f64>() * g.cell_volume();
    let t_eq = e0 / total_c;
    let u = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
    let dt = 0.9 * heat.stable_dt(&g, &f);
    let mut ff = f.clone();
    let steps = 20000;
    let (excursion, drift) = run(&g, &mut ff, &mut heat, &u, dt, steps);
    let spread = heat.temperature().iter().map(|t| (t - t_eq).abs()).fold(0.0, f64::max);
    eprintln!("closed box: T_eq {t_eq} K, spread {spread:e} K, drift {drift:e}, excursion {excursion:e}");
    assert!(drift < 1e-13 && excursion < 1e-9);
    assert!(spread < 1e-3 * (T_GAS - T_LIQUID), "{spread} K from the equilibrium {t_eq} K");
}

/// A step is refused when its sweeps are another step's, when the conduction step is above
/// the stable limit and when it is not a number; the temperature is unchanged.
#[test]
fn foreign_sweeps_and_unstable_steps_are_refused() {
    let n = 32;
    let g =
        Grid::new([n, n, 1], 0.01 / n as f64, [Boundary::Periodic, Boundary::Periodic, Boundary::Periodic]).unwrap();
    let f0 = ball_fraction(&g, [0.005, 0.005, 0.0], 0.002, true);
    let mut heat = Heat::new(Variant::Upwind, &g, GAS, LIQUID, tied(&f0)).unwrap();
    let u = [vec![0.2; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
    let dt = 0.3 * g.h / 0.2;
    assert!(dt < heat.stable_dt(&g, &f0));
    let mut f1 = f0.clone();
    let mut sweeps = Vec::new();
    vof::advect(&g, &mut f1, &u, dt, 0, Some(&mut sweeps)).unwrap();
    let mut f2 = f1.clone();
    let mut other = Vec::new();
    vof::advect(&g, &mut f2, &u, dt, 1, Some(&mut other)).unwrap();
    let before = heat.temperature().to_vec();
    let e = heat.advance(&g, &f0, &f1, &u, &other, dt).unwrap_err();
    assert!(e.to_string().contains("do not reproduce"), "{e}");
    assert_eq!(heat.temperature(), &before[..]);
    let big = 2.0 * heat.stable_dt(&g, &f1);
    let ur = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
    let mut fr = f0.clone();
    let mut rest = Vec::new();
    vof::advect(&g, &mut fr, &ur, big, 0, Some(&mut rest)).unwrap();
    let e = heat.advance(&g, &f0, &fr, &ur, &rest, big).unwrap_err();
    assert!(matches!(e, SchemeError::Unstable { .. }), "{e}");
    assert_eq!(heat.temperature(), &before[..]);
    let e = heat.advance(&g, &f0, &f1, &u, &sweeps, f64::NAN).unwrap_err();
    assert!(e.to_string().contains("must be finite"), "{e}");
    assert_eq!(heat.temperature(), &before[..]);
    assert!(Heat::new(Variant::Upwind, &g, Thermal { rho_c: 0.0, k: 1.0 }, LIQUID, before.clone()).is_err());
    assert!(Heat::new(Variant::Upwind, &g, GAS, LIQUID, vec![f64::NAN; g.len()]).is_err());
}

/// L1 error [K] of a sine wave (cell averages, 400 +- 100 K, one fluid) carried once across
/// a periodic box of `n` cells at Courant number 0.5 with the face temperatures of `variant`.
fn sine_error(variant: Variant, n: usize) -> f64 {
    use std::f64::consts::TAU;
    let g = Grid::new([n, 2, 1], 1.0 / n as f64, [Boundary::Periodic; 3]).unwrap();
    let avg = |c: usize| {
        let x = g.cell(c)[0] as f64 * g.h;
        400.0 + 100.0 * ((TAU * x).cos() - (TAU * (x + g.h)).cos()) / (TAU * g.h)
    };
    let exact: Vec<f64> = (0..g.len()).map(avg).collect();
    let mut f = vec![0.0; g.len()];
    let mut heat =
        Heat::new(variant, &g, Thermal { k: 0.0, ..GAS }, Thermal { k: 0.0, ..LIQUID }, exact.clone()).unwrap();
    let u = [vec![1.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
    let mut switched = 0;
    for _ in 0..2 * n {
        run(&g, &mut f, &mut heat, &u, 0.5 * g.h, 1);
        switched += heat.switched_faces();
    }
    if variant == Variant::Bquick {
        eprintln!("bquick at n = {n}: {switched} faces switched");
    }
    heat.temperature().iter().zip(&exact).map(|(a, b)| (a - b).abs()).sum::<f64>() / g.len() as f64
}

/// The observed order of each face rule on a smooth wave, n = 32 -> 64 -> 128 (one fluid, so
/// this is the face rule alone). Measured L1 errors [K] and the order of the last doubling:
/// upwind 16.9 / 9.10 / 4.72 (0.95), quick 1.41e-1 / 1.77e-2 / 2.22e-3 (3.00), vanleer
/// 1.59 / 3.66e-1 / 8.62e-2 (2.09). Each formal order (1, 3, 2) is checked to 0.15. BQUICK
/// switches faces at the wave's crests and troughs (96 / 176 / 304 over the runs), where the
/// averages over cells shifted by part of a cell exceed the initial cells' range, its bounds:
/// 1.41e-1 / 2.07e-2 / 3.48e-3 (2.57), checked above 2.4 and not above QUICK's 3.15.
#[test]
fn face_rules_converge_at_their_orders() {
    for (variant, lo, hi) in [
        (Variant::Upwind, 0.85, 1.15),
        (Variant::Quick, 2.85, 3.15),
        (Variant::VanLeer, 1.85, 2.15),
        (Variant::Bquick, 2.4, 3.15),
    ] {
        let e: Vec<f64> = [32, 64, 128].iter().map(|&n| sine_error(variant, n)).collect();
        let observed = (e[1] / e[2]).log2();
        eprintln!("{}: errors {e:?}, order {observed:.2}", variant.name());
        assert!((lo..=hi).contains(&observed), "{}: order {observed} outside [{lo}, {hi}]", variant.name());
    }
}

/// The same invariants on a 3D grid, whose step sweeps z as well: a hot gas ball carried
/// along a diagonal of a periodic 16^3 box for 40 steps with conduction, and a uniform
/// temperature carried the same way. Measured: heat drift 1.3e-16 and 0, excursion 0 and
/// 4.5e-13 K (upwind, bquick); the uniform 400 K kept to 5.9e-11 K.
#[test]
fn a_hot_ball_in_3d_keeps_its_heat_and_bounds() {
    let n = 16;
    let g = Grid::new([n, n, n], 0.01 / n as f64, [Boundary::Periodic; 3]).unwrap();
    let u = [vec![0.2; g.len()], vec![0.1; g.len()], vec![-0.16; g.len()]];
    let dt = 0.4 * g.h / 0.2;
    for variant in [Variant::Upwind, Variant::Bquick] {
        let mut f = ball_fraction(&g, [0.0051, 0.0047, 0.0049], 0.003, true);
        let mut heat = Heat::new(variant, &g, GAS, LIQUID, tied(&f)).unwrap();
        assert!(dt < heat.stable_dt(&g, &f));
        let (excursion, drift) = run(&g, &mut f, &mut heat, &u, dt, 40);
        eprintln!("3D ball, {}: excursion {excursion:e} K, heat drift {drift:e}", variant.name());
        assert!(drift < 1e-13, "{}: heat changed by {drift}", variant.name());
        assert!(excursion < 1e-9, "{}: outside [300, 500] K by {excursion} K", variant.name());
    }
    let mut f = ball_fraction(&g, [0.0051, 0.0047, 0.0049], 0.003, true);
    let mut heat = Heat::new(Variant::Bquick, &g, GAS, LIQUID, vec![400.0; g.len()]).unwrap();
    run(&g, &mut f, &mut heat, &u, dt, 40);
    let worst = heat.temperature().iter().map(|t| (t - 400.0).abs()).fold(0.0, f64::max);
    eprintln!("3D uniform temperature: largest departure {worst:e} K");
    assert!(worst < 1e-9, "a uniform 400 K departed by {worst} K");
}

/// A problem whose phase moves with a flow on `g`: the hot-bubble case's two fluids
/// ([`GAS`] inside, [`LIQUID`] outside, as materials of density 1 and their `rho c` as specific
/// heat), starting from the fraction `f` and the temperatures `t`.
fn vof_problem(g: &Grid, f: &[f64], t: Vec<f64>) -> Problem {
    let material = |name: &str, th: Thermal| Material { name: name.into(), rho: 1.0, k: th.k, c: th.rho_c };
    Problem {
        mesh: mesh_of(g).unwrap(),
        materials: vec![material("gas", GAS), material("liquid", LIQUID)],
        phase: Arc::new(|_| 0),
        initial_t: Arc::new(|_| T_GAS),
        n_pc: 1,
        bounds: (T_LIQUID, T_GAS),
        vof: Some(Arc::new(VofStart { grid: g.clone(), fraction: f.to_vec(), t })),
    }
}

/// The heat of a hot bubble rising on the solver (Hysing's case 1 at h = 1/20, with the
/// hot-bubble case's capacities and conductivities), built from the registry as every scheme
/// is (`upwind` on a problem whose phase moves with the flow: its `form = "vof"`) and stepped by
/// the solver's steps as the schemes read them ([`scheme_step`]): the recorded sweeps
/// reproduce the solver's new fractions bit for bit (or the step is refused), the total heat
/// changes only by what the projection leaves of the divergence (measured 9.8e-13 relative
/// over 40 steps, tolerance `|D u| dt` <= 1e-10), and the temperature stays in `[300, 500]` K.
#[test]
fn a_hot_bubble_rising_on_the_solver_keeps_its_heat() {
    let (g, mut s) = hysing_coarse();
    let mesh = mesh_of(&g).unwrap();
    let t0: Vec<f64> = s.fraction().iter().map(|&x| if x > 0.5 { T_GAS } else { T_LIQUID }).collect();
    let mut heat = crate::build("upwind", &vof_problem(&g, s.fraction(), t0), &Params::new()).unwrap();
    assert_eq!(heat.phase_fractions(), Some(s.fraction()));
    let energy = |h: &dyn Transport| {
        let p = h.samples();
        compensated_sum(p.w.iter().zip(p.t).map(|(w, t)| w * t))
    };
    let e0 = energy(heat.as_ref());
    let (mut drift, mut excursion) = (0.0f64, 0.0f64);
    for _ in 0..40 {
        let (start, u) = (s.fraction().to_vec(), s.velocity().clone());
        let mut sweeps = Vec::new();
        let dt = s.stable_dt().min(0.9 * heat.stable_dt(&Flow::at_rest(&mesh)));
        s.step_recording(dt, Some(&mut sweeps)).unwrap();
        let phase = PhaseStep { before: start, after: s.fraction().to_vec(), sweeps, dt };
        heat.advance(&scheme_step(&g, &mesh, &u, phase, s.time()), dt).unwrap();
        assert_eq!(heat.phase_fractions(), Some(s.fraction()));
        drift = drift.max(((energy(heat.as_ref()) - e0) / e0).abs());
        for &t in heat.samples().t {
            excursion = excursion.max(T_LIQUID - t).max(t - T_GAS);
        }
    }
    eprintln!("hot bubble on the solver: heat drift {drift:e}, excursion {excursion:e} K");
    assert!(drift < 1e-11, "heat changed by {drift}");
    assert!(excursion < 1e-9, "outside [300, 500] K by {excursion} K");
}

/// The form's refusals, each naming what is wrong: `vof` where the phase does not move,
/// another form where it does, another parameter, a flow step without a phase step, a part
/// of the flow's step, a step that does not start from the scheme's fraction, and a state of
/// another scheme; a state taken and restored steps on bit for bit.
#[test]
fn the_vof_form_refuses_what_is_not_the_flows_step() {
    let (g, mut s) = hysing_coarse();
    let mesh = mesh_of(&g).unwrap();
    let problem = vof_problem(&g, s.fraction(), tied(s.fraction()));
    let vof_param = Params::from([("form".to_string(), Param::Text("vof".into()))]);
    let fixed = Problem { vof: None, ..problem.clone() };
    let err = |r: Result<Box<dyn Transport>, SchemeError>| r.err().expect("refused").to_string();
    let e = err(crate::build("bquick", &fixed, &vof_param));
    assert!(e.contains("`form`") && e.contains("does not move"), "{e}");
    for form in ["conservative", "advective"] {
        let p = Params::from([("form".to_string(), Param::Text(form.into()))]);
        let e = err(crate::build("bquick", &problem, &p));
        assert!(e.contains("`form`") && e.contains(form), "{e}");
    }
    let p = Params::from([("interface".to_string(), Param::Text("fractions".into()))]);
    assert!(err(crate::build("bquick", &problem, &p)).contains("`interface`"));

    let mut heat = crate::build("bquick", &problem, &vof_param).unwrap();
    let (start, u) = (s.fraction().to_vec(), s.velocity().clone());
    let mut sweeps = Vec::new();
    let dt = s.stable_dt();
    s.step_recording(dt, Some(&mut sweeps)).unwrap();
    let phase = PhaseStep { before: start.clone(), after: s.fraction().to_vec(), sweeps, dt };
    let flow = scheme_step(&g, &mesh, &u, phase.clone(), s.time());
    let before = heat.samples().t.to_vec();
    let no_phase = Flow { phase: None, ..flow.clone() };
    assert!(heat.advance(&no_phase, dt).unwrap_err().to_string().contains("no phase step"));
    assert!(heat.advance(&flow, 0.5 * dt).unwrap_err().to_string().contains("cannot be split"));
    let mut shifted = phase.clone();
    shifted.before[0] += 1e-3;
    let shifted = Flow { phase: Some(Arc::new(shifted)), ..flow.clone() };
    assert!(heat.advance(&shifted, dt).unwrap_err().to_string().contains("does not start from"));
    assert_eq!(heat.samples().t, before.as_slice(), "a refused step changes nothing");

    let state = heat.state().unwrap();
    heat.advance(&flow, dt).unwrap();
    let mut again = crate::build("bquick", &problem, &vof_param).unwrap();
    let mut upwind = crate::build("upwind", &problem, &Params::new()).unwrap();
    assert!(upwind.restore(state.clone()).is_err(), "a state of bquick restores upwind");
    again.restore(state).unwrap();
    again.advance(&flow, dt).unwrap();
    let bits = |h: &dyn Transport| h.samples().t.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(again.as_ref()), bits(heat.as_ref()));
    assert_eq!(again.phase_fractions(), Some(s.fraction()));
}
