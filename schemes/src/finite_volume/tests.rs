use super::*;
use crate::mesh::Boundary;
use crate::{compensated_sum, Field, Material, Param};
use std::f64::consts::PI;
use std::sync::Arc;

const ALL: [Variant; 4] = [Variant::Upwind, Variant::Quick, Variant::Bquick, Variant::VanLeer];

fn mat(rho: f64, c: f64, k: f64) -> Material {
    Material { name: format!("rho{rho}-c{c}-k{k}"), rho, k, c }
}

fn problem(
    mesh: Mesh,
    materials: Vec<Material>,
    phase: Field<usize>,
    initial_t: Field<f64>,
    bounds: (f64, f64),
) -> Problem {
    Problem { mesh, materials, phase, initial_t, n_pc: 1, bounds, vof: None }
}

fn fv(v: Variant, p: &Problem) -> FiniteVolume {
    FiniteVolume::new(v, p, &Params::new()).unwrap()
}

fn energy(s: &FiniteVolume) -> f64 {
    let smp = s.samples();
    compensated_sum(smp.w.iter().zip(smp.t).map(|(w, t)| w * t))
}

/// Deterministic pseudo-random numbers in [0, 1) from a position.
fn noise(p: [f64; 3]) -> f64 {
    let mut h = (p[0] * 1e4) as u64 ^ ((p[1] * 1e4) as u64).rotate_left(21) ^ ((p[2] * 1e4) as u64).rotate_left(42);
    h = h.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 32;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Advance `steps` steps of `dt` and return the extreme values met after any step.
fn run(s: &mut FiniteVolume, flow: &Flow, dt: f64, steps: usize) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for _ in 0..steps {
        s.advance(flow, dt).unwrap();
        for &t in s.samples().t {
            lo = lo.min(t);
            hi = hi.max(t);
        }
    }
    (lo, hi)
}

/// Random field, two materials, uniform flow and diffusion: the heat content
/// `sum rho c V T` changes by round-off only, on periodic axes and with walls.
#[test]
fn conserves_energy() {
    for bc in [[Boundary::Periodic; 3], [Boundary::Wall, Boundary::Periodic, Boundary::Wall]] {
        let mesh = Mesh::new([12, 10, 3], [1.2, 1.0, 0.3], bc).unwrap();
        let vel = if bc[0] == Boundary::Wall { [0.0, -0.4, 0.0] } else { [0.7, -0.4, 0.2] };
        let flow = Flow::from_fn(&mesh, 0.0, |_| vel);
        let p = problem(
            mesh,
            vec![mat(1.0, 1.0, 2e-3), mat(2.0, 3.0, 5e-2)],
            Arc::new(|p| usize::from(p[0] > 0.6)),
            Arc::new(noise),
            (0.0, 1.0),
        );
        for v in ALL {
            let mut s = fv(v, &p);
            let e0 = energy(&s);
            let dt = 0.9 * s.stable_dt(&flow);
            run(&mut s, &flow, dt, 25);
            let rel = (energy(&s) - e0).abs() / e0;
            assert!(rel <= 1e-13, "{bc:?} {}: relative energy change {rel:e}", v.name());
            // no drift either: RK3 weights that summed to 1 - 2^-54 lost 6e-17 per step,
            // 6e-14 over these 1000 steps
            run(&mut s, &flow, dt, 975);
            let rel_long = (energy(&s) - e0).abs() / e0;
            eprintln!(
                "{bc:?} {}: relative energy change {rel:.1e} after 25 steps, {rel_long:.1e} after 1000",
                v.name()
            );
            assert!(rel_long <= 1e-14, "{bc:?} {}: relative energy change {rel_long:e} after 1000 steps", v.name());
        }
    }
}

/// QUICK with Leonard's point-value weights 6/8, 3/8, -1/8 (second order in the conservative
/// form, module doc of [`super::quick`]): a reconstruction the order test must tell apart from
/// QUICK's. Run through the generic sweep ([`FiniteVolume::rk3`]) of a `quick` scheme.
struct Leonard;

impl Recon for Leonard {
    #[inline(always)]
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
        if u >= 0.0 {
            0.75 * b + 0.375 * c - 0.125 * a
        } else {
            0.75 * c + 0.375 * b - 0.125 * d
        }
    }
}

/// What a sine or square-wave run advances with: a registered variant through
/// [`Transport::advance`], or a reconstruction through the generic sweep of a scheme built as
/// another variant (whose stable step it is then held to).
#[derive(Clone, Copy, Debug)]
enum Stepper {
    Scheme(Variant),
    /// Leonard's weights, with the limit of `quick`.
    Leonard,
    /// Van Leer's reconstruction held only to the upwind limit (what `vanleer`'s stable step
    /// was before it was halved).
    VanLeerAtUpwindLimit,
}

impl Stepper {
    fn build(self, p: &Problem) -> FiniteVolume {
        fv(
            match self {
                Stepper::Scheme(v) => v,
                Stepper::Leonard => Variant::Quick,
                Stepper::VanLeerAtUpwindLimit => Variant::Upwind,
            },
            p,
        )
    }

    fn step(self, s: &mut FiniteVolume, flow: &Flow, dt: f64) {
        match self {
            Stepper::Scheme(_) => s.advance(flow, dt).unwrap(),
            Stepper::Leonard => s.rk3::<Leonard, false>(flow, dt).unwrap(),
            Stepper::VanLeerAtUpwindLimit => s.rk3::<VanLeer, false>(flow, dt).unwrap(),
        }
    }

    /// Advance `steps` steps of `dt` and return the extreme values met after any step.
    fn run(self, s: &mut FiniteVolume, flow: &Flow, dt: f64, steps: usize) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..steps {
            self.step(s, flow, dt);
            for &t in s.samples().t {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
        (lo, hi)
    }
}

/// rms error of `sin(2 pi x)` advected one period at `u = 1` on `n` cells (a power of two, so
/// `dx` and the steps are exact), at the Courant number `courant = dt u / dx`, which must lie
/// within the scheme's stable step.
fn sine_error(v: Stepper, n: usize, courant: f64) -> f64 {
    let dx = 1.0 / n as f64;
    let mesh = Mesh::new([n, 1, 1], [1.0, dx, dx], [Boundary::Periodic; 3]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.0, 0.0]);
    let exact = |p: [f64; 3]| (2.0 * PI * p[0]).sin();
    let p = problem(mesh, vec![mat(1.0, 1.0, 0.0)], Arc::new(|_| 0), Arc::new(exact), (-1.0, 1.0));
    let mut s = v.build(&p);
    let steps = (1.0 / (courant * dx)).round() as usize;
    let dt = 1.0 / steps as f64;
    assert!(dt <= s.stable_dt(&flow), "{v:?}: Courant {courant} beyond the stable step");
    v.run(&mut s, &flow, dt, steps);
    let smp = s.samples();
    let e2: f64 = smp.x.iter().zip(smp.t).map(|(&x, &t)| (t - exact([x, 0.0, 0.0])).powi(2)).sum();
    (e2 / n as f64).sqrt()
}

fn orders(v: Stepper, ns: &[usize], courant: f64) -> (Vec<f64>, Vec<f64>) {
    let e: Vec<f64> = ns.iter().map(|&n| sine_error(v, n, courant)).collect();
    let o =
        e.windows(2).zip(ns.windows(2)).map(|(e, n)| (e[0] / e[1]).ln() / (n[1] as f64 / n[0] as f64).ln()).collect();
    (e, o)
}

/// Observed order of advection of a sine at Courant number 0.5 (dt ~ dx, so RK3's
/// O(dt^3) time error does not hide a third-order space error). Upwind's error is
/// `1 - exp(-2 pi^2 dx)` of the amplitude, whose local order is `1 - pi^2 dx`
/// (0.95 between n = 128 and 256, 0.97 between 256 and 512): tolerance 0.1. QUICK's
/// leading error is the `dx^3 / 12 q''''` dissipation plus RK3's dispersion, both O(dx^3),
/// with O(dx) relative corrections (measured: within 0.01 of 3 from n = 32): tolerance
/// 0.05, which Leonard's point-value weights (second order in this conservative form) fail.
///
/// Van Leer is second order where the sine is monotone and first order at its two extrema,
/// where the limiter clips the slope: measured rms orders 1.729 (n = 32 to 64) and 1.756
/// (64 to 128), rising slowly towards 2 as the clipped cells' share shrinks. BQUICK with the
/// bounds at the sine's extrema is QUICK (order 3) except in the cells at the extrema whose
/// stage values would cross a bound, where it switches to upwind: measured 2.799 and 2.610,
/// falling as those cells' share of the error grows. Both are asserted within
/// [`ORDER_MARGIN`] = 0.03 of the measured values: van Leer without its limiter (Leonard-like
/// second order, 2.02-2.07 above) or with the limiter stuck on (upwind, 0.95) fails, and so
/// does BQUICK switching everywhere or nowhere (QUICK, 3.00).
#[test]
fn observed_order_of_advection() {
    let (e, o) = orders(Stepper::Scheme(Variant::Upwind), &[128, 256, 512], 0.5);
    eprintln!("upwind: errors {e:?}, orders {o:?}");
    for &oi in &o {
        assert!((oi - 1.0).abs() <= 0.1, "upwind order {oi}");
    }
    let (e, o) = orders(Stepper::Scheme(Variant::Quick), &[32, 64, 128], 0.5);
    eprintln!("quick: errors {e:?}, orders {o:?}");
    for &oi in &o {
        assert!((oi - 3.0).abs() <= 0.05, "quick order {oi}");
    }
    // the test can fail: the point-value weights are second order here
    let (e, o) = orders(Stepper::Leonard, &[32, 64, 128], 0.5);
    eprintln!("quick, Leonard's weights: errors {e:?}, orders {o:?}");
    assert!(o.iter().all(|oi| (oi - 2.0).abs() <= 0.1), "{o:?}");
    let (e, o) = orders(Stepper::Scheme(Variant::VanLeer), &[32, 64, 128], 0.5);
    eprintln!("vanleer: errors {e:?}, orders {o:?}");
    assert_near_orders("vanleer", &o, &[1.729, 1.756]);
    let (e, o) = orders(Stepper::Scheme(Variant::Bquick), &[32, 64, 128], 0.5);
    eprintln!("bquick (bounds = extrema): errors {e:?}, orders {o:?}");
    assert_near_orders("bquick", &o, &[2.799, 2.610]);
}

/// Each observed order within [`ORDER_MARGIN`] of the one measured.
fn assert_near_orders(name: &str, observed: &[f64], measured: &[f64]) {
    assert_eq!(observed.len(), measured.len());
    for (o, m) in observed.iter().zip(measured) {
        assert!((o - m).abs() <= ORDER_MARGIN, "{name}: order {o}, measured before {m}: {observed:?}");
    }
}

/// Margin on an observed order that is a measurement rather than a formal value. The runs are
/// deterministic, so the margin only has to absorb last-bit changes (the platform's `sin` in
/// the initial field, a reordered sum), which move these orders by less than 1e-6 (or, where a
/// BQUICK switching decision flips, by one cell's share of the error); 0.03 is tight enough
/// that a first-order fallback or an unlimited reconstruction lands far outside it.
const ORDER_MARGIN: f64 = 0.03;

/// Square wave of jump 1 advected one period at `courant` times the stable step of the scheme
/// `v` is built as; returns the largest excursion beyond [0, 1] after any step.
fn square_wave(v: Stepper, courant: f64) -> (f64, FiniteVolume) {
    let n = 64;
    let dx = 1.0 / n as f64;
    let mesh = Mesh::new([n, 1, 1], [1.0, dx, dx], [Boundary::Periodic; 3]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.0, 0.0]);
    let init = |p: [f64; 3]| {
        if (0.25..0.75).contains(&p[0]) {
            1.0
        } else {
            0.0
        }
    };
    let p = problem(mesh, vec![mat(1.0, 1.0, 0.0)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
    let mut s = v.build(&p);
    let dt = courant * s.stable_dt(&flow);
    let (lo, hi) = v.run(&mut s, &flow, dt, (1.0 / dt).round() as usize);
    ((hi - 1.0).max(-lo).max(0.0), s)
}

/// Upwind, BQUICK and van Leer stay inside the bounds (to 1e-12 K of a jump of 1 K: the
/// measured excursion is 0, or a few ulps) at 0.5 and 1.0 of their own
/// [`Transport::stable_dt`]; QUICK does not. Van Leer's reconstruction held only to the upwind
/// limit, twice its own, overshoots by more than 1e-3 (measured 5.9e-3): the halved limit is what
/// keeps it bounded.
#[test]
fn boundedness_of_a_square_wave() {
    for courant in [0.5, 1.0] {
        for v in [Variant::Upwind, Variant::Bquick, Variant::VanLeer, Variant::Quick] {
            let (over, s) = square_wave(Stepper::Scheme(v), courant);
            eprintln!(
                "{} at {courant} of its stable step: overshoot {over:e}, last step {:?}",
                v.name(),
                s.switched_last_step()
            );
            if v == Variant::Quick {
                assert!(over > 1e-3, "quick should overshoot, got {over:e}");
            } else {
                assert!(over <= 1e-12, "{} at {courant} of its stable step: overshoot {over:e}", v.name());
            }
            let sw = s.switched_last_step();
            if v == Variant::Bquick {
                assert!(sw.faces > 0 && sw.cells > 0 && sw.passes > 3 && sw.unresolved == 0, "{sw:?}");
                assert!(sw.evaluated > 64 * 3 && sw.evaluated <= 64 * 3 + 2 * sw.faces, "{sw:?}");
            } else {
                assert_eq!(sw, Switching { passes: 3, evaluated: 64 * 3, ..Switching::default() });
            }
            assert_eq!(s.work().cell_updates, sw.evaluated);
        }
    }
    let (over, _) = square_wave(Stepper::VanLeerAtUpwindLimit, 1.0);
    eprintln!("van Leer's faces at the upwind limit: overshoot {over:e}");
    assert!(over > 1e-3, "van Leer at the upwind limit: overshoot {over:e}");
}

/// A block advected diagonally on a periodic 2D mesh: BQUICK bounded in several dimensions.
#[test]
fn bquick_bounded_in_2d() {
    let mesh = Mesh::new([40, 40, 3], [1.0, 1.0, 0.075], [Boundary::Periodic; 3]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.6, 0.0]);
    let init = |p: [f64; 3]| {
        if (0.2..0.5).contains(&p[0]) && (0.3..0.6).contains(&p[1]) {
            1.0
        } else {
            0.0
        }
    };
    let p = problem(mesh, vec![mat(1.0, 1.0, 1e-4)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
    for v in [Variant::Bquick, Variant::Upwind] {
        let mut s = fv(v, &p);
        let dt = s.stable_dt(&flow);
        let (lo, hi) = run(&mut s, &flow, dt, 60);
        assert!(lo >= -1e-12 && hi <= 1.0 + 1e-12, "{}: [{lo:e}, {hi}]", v.name());
    }
    let mut s = fv(Variant::Quick, &p);
    let dt = s.stable_dt(&flow);
    let (lo, hi) = run(&mut s, &flow, dt, 60);
    assert!(lo < -1e-3 && hi > 1.0 + 1e-3, "quick: [{lo:e}, {hi}]");
}

/// A closed box (walls in x and y) stirred by a discretely divergence-free vortex, from a
/// streamfunction at the cell corners, with no flow through the walls: the mirrored
/// stencils next to the walls keep upwind, BQUICK and van Leer bounded at their stable steps,
/// energy conserved; QUICK leaves the bounds.
#[test]
fn closed_box_with_walls() {
    let n = 32;
    let dx = 1.0 / n as f64;
    let mesh = Mesh::new([n, n, 1], [1.0, 1.0, dx], [Boundary::Wall, Boundary::Wall, Boundary::Periodic]).unwrap();
    let psi = |i: usize, j: usize| (PI * i as f64 * dx).sin() * (PI * j as f64 * dx).sin() / PI;
    let mut flow = Flow::at_rest(&mesh);
    for i in 0..=n {
        for j in 0..n {
            flow.u[[i, j, 0]] = (psi(i, j + 1) - psi(i, j)) / dx;
        }
    }
    for i in 0..n {
        for j in 0..=n {
            flow.v[[i, j, 0]] = -(psi(i + 1, j) - psi(i, j)) / dx;
        }
    }
    assert!(flow.max_divergence() < 1e-12);
    let init = |p: [f64; 3]| {
        if (0.1..0.4).contains(&p[0]) && (0.3..0.6).contains(&p[1]) {
            1.0
        } else {
            0.0
        }
    };
    let p = problem(mesh, vec![mat(1.0, 1.0, 1e-5)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
    for v in [Variant::Upwind, Variant::Bquick, Variant::VanLeer, Variant::Quick] {
        let mut s = fv(v, &p);
        let e0 = energy(&s);
        let dt = s.stable_dt(&flow);
        let (lo, hi) = run(&mut s, &flow, dt, 150);
        let over = (hi - 1.0).max(-lo);
        let rel = (energy(&s) - e0).abs() / e0;
        eprintln!("{} in a closed box at its stable step: overshoot {over:e}, energy change {rel:e}", v.name());
        assert!(rel <= 1e-13, "{}: energy {rel:e}", v.name());
        if v == Variant::Quick {
            assert!(over > 1e-3, "quick: {over:e}");
        } else {
            assert!(over <= 1e-12, "{}: {over:e}", v.name());
        }
    }
}

/// With bounds the field never reaches, BQUICK is QUICK, bit for bit.
#[test]
fn bquick_with_loose_bounds_is_quick() {
    let n = 32;
    let dx = 1.0 / n as f64;
    let mesh =
        Mesh::new([n, 4, 1], [1.0, 4.0 * dx, dx], [Boundary::Periodic, Boundary::Wall, Boundary::Periodic]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.0, 0.0]);
    let p = problem(
        mesh,
        vec![mat(1.0, 1.0, 1e-3)],
        Arc::new(|_| 0),
        Arc::new(|p| (2.0 * PI * p[0]).sin() + 0.1 * p[1]),
        (-2.0, 2.0),
    );
    let (mut a, mut b) = (fv(Variant::Quick, &p), fv(Variant::Bquick, &p));
    let dt = a.stable_dt(&flow);
    run(&mut a, &flow, dt, 40);
    run(&mut b, &flow, dt, 40);
    assert!(a.samples().t.iter().zip(b.samples().t).all(|(x, y)| x.to_bits() == y.to_bits()));
    assert_eq!(b.switched_last_step(), Switching { passes: 3, evaluated: 3 * 128, ..Switching::default() });
}

/// erf by its Taylor series (|x| < 3) and asymptotic tail (error below 1e-6 there).
fn erf(x: f64) -> f64 {
    let ax = x.abs();
    let v = if ax < 3.0 {
        let (mut term, mut sum, mut k) = (ax, ax, 0.0);
        while term.abs() > 1e-17 * sum.abs() {
            k += 1.0;
            term *= -ax * ax / k;
            sum += term / (2.0 * k + 1.0);
        }
        2.0 / PI.sqrt() * sum
    } else {
        1.0 - (-ax * ax).exp() / (ax * PI.sqrt()) * (1.0 - 0.5 / (ax * ax) + 0.75 / ax.powi(4))
    };
    v.copysign(x)
}

/// Semi-infinite media in contact (walls in x far away, no flow), `rho c` 1000 : 1 and
/// `k` 100 : 1: the profile follows the erf solution with the contact temperature
/// `T_i = (e_A T_A + e_B T_B) / (e_A + e_B)`, `e = sqrt(k rho c)`; the heat flux
/// `k dT/dx` is continuous across the interface and equals the exact one at the faces
/// either side of it and at the interface face (where the arithmetic mean of `k` would
/// put 25 times the harmonic conductance); energy is conserved.
#[test]
fn two_materials_flux_is_continuous() {
    let n = 200;
    let dx = 1.0 / n as f64;
    let mesh = Mesh::new([n, 1, 1], [1.0, dx, dx], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
    let (ma, mb) = (mat(1.0, 1000.0, 1.0), mat(1.0, 1.0, 0.01));
    let (ta, tb) = (1.0, 0.0);
    let p = problem(
        mesh,
        vec![ma.clone(), mb.clone()],
        Arc::new(|p| usize::from(p[0] > 0.5)),
        Arc::new(move |p| if p[0] < 0.5 { ta } else { tb }),
        (0.0, 1.0),
    );
    let flow = Flow::at_rest(&p.mesh);
    let (ea, eb) = ((ma.k * ma.rho * ma.c).sqrt(), (mb.k * mb.rho * mb.c).sqrt());
    let ti = (ea * ta + eb * tb) / (ea + eb);
    for v in ALL {
        let mut s = fv(v, &p);
        let e0 = energy(&s);
        let limit = s.stable_dt(&flow);
        // the limit is set by the first cell of B: (k_f + k_B) / (rho c dx^2)
        let kf = 2.0 * ma.k * mb.k / (ma.k + mb.k);
        assert!((limit * (kf + mb.k) / (mb.rho * mb.c * dx * dx) - 1.0).abs() < 1e-12);
        let dt = 0.9 * limit;
        let steps = 800;
        run(&mut s, &flow, dt, steps);
        let time = steps as f64 * dt;
        let rel = (energy(&s) - e0).abs() / e0;
        assert!(rel <= 1e-13, "{}: energy {rel:e}", v.name());
        let t = s.samples().t;
        let exact = |x: f64| {
            if x < 0.5 {
                ti + (ta - ti) * erf((0.5 - x) / (2.0 * (ma.alpha() * time).sqrt()))
            } else {
                ti + (tb - ti) * erf((x - 0.5) / (2.0 * (mb.alpha() * time).sqrt()))
            }
        };
        let err = (0..n).map(|i| (t[i] - exact((i as f64 + 0.5) * dx)).abs()).fold(0.0, f64::max);
        // fluxes [W/m^2] through the face inside A next to the interface, the interface
        // face and the face inside B next to it
        let m = n / 2;
        let fa = ma.k * (t[m - 2] - t[m - 1]) / dx;
        let fi = kf * (t[m - 1] - t[m]) / dx;
        let fb = mb.k * (t[m] - t[m + 1]) / dx;
        // exact flux at the interface, and at the faces one cell into A and into B
        let fexact = ea * (ta - ti) / (PI * time).sqrt();
        let (ea_face, eb_face) = (
            fexact * (-dx * dx / (4.0 * ma.alpha() * time)).exp(),
            fexact * (-dx * dx / (4.0 * mb.alpha() * time)).exp(),
        );
        eprintln!(
            "{}: t = {time:.4} s, max error {err:.2e}; fluxes [W/m^2] A {fa:.5e} ({ea_face:.5e}), \
             interface {fi:.5e} ({fexact:.5e}), B {fb:.5e} ({eb_face:.5e})",
            v.name()
        );
        // O(dx^2 / (alpha t)) ~ 1e-3 central-difference and time errors: 5e-4 of Delta T
        // in T, 0.5 % in the fluxes
        assert!(err < 5e-4, "{}: max error {err:e}", v.name());
        for (f, e) in [(fa, ea_face), (fi, fexact), (fb, eb_face)] {
            assert!((f / e - 1.0).abs() < 5e-3, "{}: flux {f:e} vs {e:e}", v.name());
        }
    }
}

/// A step above the limit is refused, one at or below it is taken; a flow on another mesh
/// is refused.
#[test]
fn refuses_unstable_step() {
    let mesh =
        Mesh::new([8, 6, 3], [1.0, 0.75, 0.375], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |p| [0.0, 1.0 + p[0], 0.3]);
    let p = problem(mesh, vec![mat(2.0, 3.0, 0.05)], Arc::new(|_| 0), Arc::new(noise), (0.0, 1.0));
    let other = Flow::at_rest(&Mesh::new([8, 6, 4], [1.0; 3], [Boundary::Periodic; 3]).unwrap());
    for v in ALL {
        let mut s = fv(v, &p);
        let lim = s.stable_dt(&flow);
        // by hand: the cell at the largest v (next to the wall at x = 1) has outflow
        // through one y-face and one z-face and conducts through 5 faces (not the wall)
        let dx = 0.125;
        let vmax = 1.0 + 7.5 * dx;
        let rc = 6.0;
        // van Leer's advective part counts twice (module doc of `stable_step`)
        let adv = if v == Variant::VanLeer { 2.0 } else { 1.0 };
        let s_max = adv * (vmax + 0.3) / dx + 0.05 * 5.0 / (rc * dx * dx);
        assert!((lim * s_max - 1.0).abs() < 1e-12, "{} limit {lim} vs {}", v.name(), 1.0 / s_max);
        assert!(matches!(s.advance(&flow, 1.01 * lim), Err(SchemeError::Unstable { .. })));
        assert!(s.advance(&flow, lim).is_ok());
        assert!(s.advance(&flow, 0.5 * lim).is_ok());
        assert!(matches!(s.advance(&other, 0.5 * lim), Err(SchemeError::Setup(_))));
        assert_eq!(s.stable_dt(&other), 0.0);
    }
}

/// A face velocity that is not finite is refused on every axis, on a wall face too (the
/// short z-lines' face layout included): `stable_dt` is 0 and `advance` names it.
#[test]
fn refuses_non_finite_velocity() {
    let mesh = Mesh::new([5, 4, 3], [1.0, 0.8, 0.6], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
    let p = problem(mesh, vec![mat(1.0, 1.0, 0.01)], Arc::new(|_| 0), Arc::new(noise), (0.0, 1.0));
    let base = Flow::from_fn(&p.mesh, 0.0, |_| [0.1, 0.2, 0.3]);
    for (a, bad, at) in [(0, f64::NAN, [0, 1, 1]), (1, f64::INFINITY, [2, 3, 1]), (2, f64::NEG_INFINITY, [4, 2, 3])] {
        let mut flow = base.clone();
        match a {
            0 => flow.u[at] = bad,
            1 => flow.v[at] = bad,
            _ => flow.w[at] = bad,
        }
        let mut s = fv(Variant::Bquick, &p);
        assert_eq!(s.stable_dt(&flow), 0.0);
        let e = s.advance(&flow, 1e-3).unwrap_err().to_string();
        assert!(e.contains(&format!("face velocity {bad} on axis {a} is not finite")), "{e}");
        assert!(s.advance(&base, 1e-3).is_ok());
    }
}

/// The same 1D problem along x, y or z (with walls or periodic), and along x on a mesh
/// with 3 cells in y and z, gives the same bits: every axis path agrees.
#[test]
fn axes_agree_bit_for_bit() {
    let n = 24;
    let dx = 1.0 / n as f64;
    for bc in [Boundary::Periodic, Boundary::Wall] {
        let init = |x: f64| {
            if (0.3..0.6).contains(&x) {
                1.0
            } else {
                0.2 * x
            }
        };
        let runs: Vec<Vec<f64>> = (0..4)
            .map(|a: usize| {
                let ax = a.min(2);
                let mut cells = if a == 3 { [3, 3, 3] } else { [1, 1, 1] };
                let ax = if a == 3 { 0 } else { ax };
                cells[ax] = n;
                let mut len = [cells[0] as f64 * dx, cells[1] as f64 * dx, cells[2] as f64 * dx];
                len[ax] = 1.0;
                let mut bcs = [Boundary::Periodic; 3];
                bcs[ax] = bc;
                let mesh = Mesh::new(cells, len, bcs).unwrap();
                let speed = if bc == Boundary::Wall { 0.0 } else { 0.8 };
                let flow = Flow::from_fn(&mesh, 0.0, |_| {
                    let mut u = [0.0; 3];
                    u[ax] = speed;
                    u
                });
                let p = problem(
                    mesh,
                    vec![mat(1.0, 1.0, 2e-3), mat(3.0, 1.0, 1e-2)],
                    Arc::new(move |p| usize::from(p[ax] > 0.5)),
                    Arc::new(move |p| init(p[ax])),
                    (0.0, 1.0),
                );
                let mut out = vec![];
                for v in ALL {
                    let mut s = fv(v, &p);
                    // the same step for all (the 3 x 3 cross-section conducts through more
                    // faces, so its limit is lower)
                    let dt = 0.4 * dx;
                    assert!(dt < s.stable_dt(&flow));
                    run(&mut s, &flow, dt, 30);
                    // one line along the axis
                    let t = s.samples().t;
                    out.extend((0..n).map(|i| {
                        let mut c = [0; 3];
                        c[ax] = i;
                        t[p.mesh.index(c[0], c[1], c[2])]
                    }));
                }
                out
            })
            .collect();
        for (a, r) in runs.iter().enumerate().skip(1) {
            assert!(r.iter().zip(&runs[0]).all(|(x, y)| x.to_bits() == y.to_bits()), "{bc:?}: run {a}");
        }
    }
}

/// Axes of one and two cells, walls and periodic: steps run and conserve energy.
#[test]
fn small_axes_work() {
    for cells in [[1, 1, 1], [2, 1, 2], [5, 2, 1], [3, 2, 3]] {
        for bc in
            [[Boundary::Wall; 3], [Boundary::Periodic; 3], [Boundary::Periodic, Boundary::Wall, Boundary::Periodic]]
        {
            let mesh = Mesh::new(cells, [1.0, 0.7, 0.4], bc).unwrap();
            let vel = |a: usize| {
                if bc[a] == Boundary::Periodic {
                    0.3 + 0.1 * a as f64
                } else {
                    0.0
                }
            };
            let flow = Flow::from_fn(&mesh, 0.0, |_| [vel(0), vel(1), vel(2)]);
            let p = problem(mesh, vec![mat(1.0, 2.0, 0.01)], Arc::new(|_| 0), Arc::new(noise), (0.0, 1.0));
            for v in ALL {
                let mut s = fv(v, &p);
                let e0 = energy(&s);
                let dt = s.stable_dt(&flow).min(1.0);
                let (lo, hi) = run(&mut s, &flow, dt, 5);
                assert!(lo.is_finite() && hi.is_finite());
                assert!((energy(&s) - e0).abs() <= 1e-13 * e0, "{cells:?} {bc:?} {}", v.name());
            }
        }
    }
}

/// Parallel loops: the same bits on 1 and 2 threads, switching counts included.
#[test]
fn bit_identical_across_thread_counts() {
    let mesh = Mesh::new([64, 64, 4], [1.0, 1.0, 1.0 / 16.0], [Boundary::Periodic; 3]).unwrap();
    assert!(mesh.n_cells() >= PARALLEL_MIN_CELLS);
    let flow = Flow::from_fn(&mesh, 0.0, |p| [(2.0 * PI * p[1]).sin(), (2.0 * PI * p[0]).sin(), 0.0]);
    let init = |p: [f64; 3]| {
        if (0.2..0.6).contains(&p[0]) && (0.3..0.5).contains(&p[1]) {
            1.0
        } else {
            noise(p) * 0.1
        }
    };
    let p = problem(mesh, vec![mat(1.0, 1.0, 1e-4)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
    for v in ALL {
        let go = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut s = fv(v, &p);
                let dt = s.stable_dt(&flow);
                run(&mut s, &flow, dt, 6);
                (s.samples().t.to_vec(), s.switched_last_step())
            })
        };
        let (a, sa) = go(1);
        let (b, sb) = go(2);
        assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "{}", v.name());
        assert_eq!(sa, sb);
        if v == Variant::Bquick {
            assert!(sa.faces > 0, "{sa:?}");
        }
    }
}

/// The sweep compiled for each vector width gives the portable sweep's bits: every variant,
/// short and long z-lines, walls, the parallel path, BQUICK's switching. A width this CPU
/// lacks cannot run and is not compared, and the test says so ([`crate::wide_builds_to_compare`]).
#[test]
fn vector_widths_agree_bit_for_bit() {
    let wide = crate::wide_builds_to_compare("vector_widths_agree_bit_for_bit", &["avx2", "avx512"]);
    #[allow(unused_mut)]
    let mut isas = vec![Isa::Portable];
    #[cfg(target_arch = "x86_64")]
    {
        if wide.avx2 {
            isas.push(Isa::Avx2);
        }
        if wide.avx512 {
            isas.push(Isa::Avx512);
        }
    }
    let _ = wide;
    let mut compared = vec![0usize; isas.len()];
    let (p, w) = (Boundary::Periodic, Boundary::Wall);
    for (cells, bc) in [([13, 10, 3], [p; 3]), ([9, 7, 11], [w, p, w]), ([10, 9, 2], [p, w, p]), ([64, 64, 4], [p; 3])]
    {
        let mesh = Mesh::new(cells, [1.0, 0.8, 0.6], bc).unwrap();
        let vel = |a: usize, s: f64| if bc[a] == w { 0.0 } else { s };
        let flow = Flow::from_fn(&mesh, 0.0, |x| {
            [vel(0, (2.0 * PI * x[1]).sin() + 0.3), vel(1, (2.0 * PI * x[0]).sin() - 0.2), vel(2, 0.4)]
        });
        let init = |x: [f64; 3]| {
            if (0.2..0.6).contains(&x[0]) && (0.3..0.5).contains(&x[1]) {
                1.0
            } else {
                0.3 * noise(x)
            }
        };
        let p = problem(
            mesh,
            vec![mat(1.0, 1.0, 1e-3), mat(2.0, 1.5, 4e-3)],
            Arc::new(|x| usize::from(x[2] > 0.3)),
            Arc::new(init),
            (0.0, 1.0),
        );
        for v in ALL {
            let runs: Vec<_> = isas
                .iter()
                .map(|&isa| {
                    let mut s = fv(v, &p);
                    s.isa = isa;
                    let dt = s.stable_dt(&flow);
                    let mut faces = 0;
                    for _ in 0..8 {
                        s.advance(&flow, dt).unwrap();
                        faces += s.switched_last_step().faces;
                    }
                    (s.samples().t.to_vec(), faces)
                })
                .collect();
            if v == Variant::Bquick {
                assert!(runs[0].1 > 0, "{cells:?}: no switching");
            }
            for ((isa, r), n) in isas.iter().zip(&runs).zip(&mut compared).skip(1) {
                *n += 1;
                assert!(
                    r.0.iter().zip(&runs[0].0).all(|(a, b)| a.to_bits() == b.to_bits()),
                    "{cells:?} {} {isa:?}",
                    v.name()
                );
                assert_eq!(r.1, runs[0].1);
            }
        }
    }
    eprintln!("runs compared with the portable build: {:?}", isas.iter().zip(&compared).skip(1).collect::<Vec<_>>());
    // every wide build the CPU has, on all 4 meshes for all 4 variants
    assert!(compared.iter().skip(1).all(|&n| n == 16), "{compared:?}");
}

#[test]
fn registry_samples_and_params() {
    let mesh = Mesh::new([4, 3, 2], [2.0, 1.5, 1.0], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
    let p = problem(
        mesh,
        vec![mat(1.0, 2.0, 0.1), mat(3.0, 5.0, 0.2)],
        Arc::new(|p| usize::from(p[1] > 0.75)),
        Arc::new(|p| 300.0 + p[0]),
        (300.0, 302.0),
    );
    for v in ALL {
        let s = crate::build(v.name(), &p, &Params::new()).unwrap();
        assert_eq!(s.name(), v.name());
        let smp = s.samples();
        assert_eq!(smp.len(), 24);
        let c = p.mesh.index(3, 2, 1);
        assert_eq!([smp.x[c], smp.y[c], smp.z[c]], p.mesh.cell_centre(3, 2, 1));
        assert_eq!(smp.t[c], 300.0 + 3.5 * 0.5);
        assert_eq!(smp.phase[c], 1);
        assert_eq!(smp.w[c], 15.0 * 0.125);
        assert_eq!(smp.w[p.mesh.index(0, 0, 0)], 2.0 * 0.125);
        let mut q = Params::new();
        q.insert("limiter".into(), Param::Text("minmod".into()));
        let e = crate::build(v.name(), &p, &q).err().unwrap().to_string();
        assert!(e.contains("unknown parameter `limiter`"), "{e}");
    }
    // bquick needs the initial field inside the bounds
    let bad = Problem { bounds: (300.0, 301.0), ..p };
    assert!(FiniteVolume::new(Variant::Bquick, &bad, &Params::new()).is_err());
    assert!(FiniteVolume::new(Variant::Quick, &bad, &Params::new()).is_ok());
}

/// Throughput on a 96 x 96 x 3 periodic mesh on one thread (run with `--ignored --nocapture`).
#[test]
#[ignore]
fn throughput() {
    let mesh = Mesh::new([96, 96, 3], [1.0, 1.0, 3.0 / 96.0], [Boundary::Periodic; 3]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |p| [(2.0 * PI * p[1]).sin(), (2.0 * PI * p[0]).sin(), 0.0]);
    let init = |p: [f64; 3]| {
        if (0.2..0.6).contains(&p[0]) && (0.3..0.5).contains(&p[1]) {
            1.0
        } else {
            0.0
        }
    };
    let p = problem(mesh, vec![mat(1.0, 1.0, 1e-4)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    pool.install(|| {
        for v in ALL {
            let mut s = fv(v, &p);
            let dt = 0.8 * s.stable_dt(&flow);
            run(&mut s, &flow, dt, 20);
            let steps = 400;
            let mut updates = 0u64;
            let start = std::time::Instant::now();
            for _ in 0..steps {
                s.advance(&flow, dt).unwrap();
                updates += s.work().cell_updates;
            }
            let secs = start.elapsed().as_secs_f64();
            eprintln!(
                "{:8}: {:.3} ms/step, {:.3e} cell-updates/s on one thread; last step {:?}",
                v.name(),
                1e3 * secs / steps as f64,
                updates as f64 / secs,
                s.switched_last_step()
            );
        }
    });
}

fn advective(v: Variant, p: &Problem) -> FiniteVolume {
    let mut params = Params::new();
    params.insert("form".into(), Param::Text("advective".into()));
    FiniteVolume::new(v, p, &params).unwrap()
}

/// A uniform flow across the faces between two materials (rho c 1 and 1000) at one uniform
/// temperature: the conservative form carries one material's heat content into the other's
/// cells and leaves the bounds by far; the advective form keeps the temperature uniform to
/// round-off, bounded variants and QUICK alike, and its heat content changes.
#[test]
fn advective_form_keeps_a_uniform_temperature_across_materials() {
    let mesh = Mesh::new([16, 4, 3], [1.6, 0.4, 0.3], [Boundary::Periodic; 3]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |_| [0.5, 0.1, 0.0]);
    let p = problem(
        mesh,
        vec![mat(1.0, 1.0, 1e-3), mat(1000.0, 1.0, 2e-2)],
        Arc::new(|p| usize::from(p[0] > 0.8)),
        Arc::new(|_| 300.0),
        (300.0, 300.0),
    );
    for v in ALL {
        let mut s = fv(v, &p);
        let dt = 0.9 * s.stable_dt(&flow);
        let (lo, hi) = run(&mut s, &flow, dt, 10);
        assert!(hi - lo > 100.0, "{}: conservative form stayed in [{lo}, {hi}]", v.name());
        let mut a = advective(v, &p);
        let dt = 0.9 * a.stable_dt(&flow);
        let (lo, hi) = run(&mut a, &flow, dt, 10);
        assert!(lo >= 300.0 - 1e-12 && hi <= 300.0 + 1e-12, "{}: advective form left [{lo}, {hi}]", v.name());
    }
    // a step across a material face: the heat content changes, and is not the conservative one's
    let p = problem(
        p.mesh.clone(),
        p.materials.clone(),
        p.phase.clone(),
        Arc::new(|x| if x[0] < 0.4 { 400.0 } else { 300.0 }),
        (300.0, 400.0),
    );
    let mut a = advective(Variant::Bquick, &p);
    let e0 = energy(&a);
    let dt = 0.9 * a.stable_dt(&flow);
    let (lo, hi) = run(&mut a, &flow, dt, 40);
    assert!(lo >= 300.0 - 1e-12 && hi <= 400.0 + 1e-12, "bquick advective left [{lo}, {hi}]");
    assert!((energy(&a) - e0).abs() / e0 > 1e-3, "the heat content should change where T crosses a material face");
}

/// In one material both forms solve the same equation: after the same steps of advection and
/// diffusion of a smooth field they differ by the splitting error only, which falls as dt^2.
#[test]
fn advective_form_matches_the_conservative_one_in_one_material() {
    let mesh = Mesh::new([32, 4, 3], [1.0, 0.125, 0.1], [Boundary::Periodic; 3]).unwrap();
    let flow = Flow::from_fn(&mesh, 0.0, |_| [0.6, 0.0, 0.0]);
    let p = problem(
        mesh,
        vec![mat(2.0, 3.0, 3e-2)],
        Arc::new(|_| 0),
        Arc::new(|x| 300.0 + 10.0 * (2.0 * PI * x[0]).sin()),
        (290.0, 310.0),
    );
    let mut diffs = Vec::new();
    for steps in [20, 40] {
        let mut c = fv(Variant::Quick, &p);
        let mut a = advective(Variant::Quick, &p);
        let dt = 0.4 / steps as f64;
        assert!(dt <= a.stable_dt(&flow) && dt <= c.stable_dt(&flow));
        run(&mut c, &flow, dt, steps);
        run(&mut a, &flow, dt, steps);
        let d = c.samples().t.iter().zip(a.samples().t).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
        diffs.push(d);
    }
    let order = (diffs[0] / diffs[1]).log2();
    assert!(diffs[1] < 1e-3 && order > 1.8, "{diffs:?}: order {order}");
}
