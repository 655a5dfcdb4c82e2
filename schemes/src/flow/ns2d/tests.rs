use super::*;
use std::f64::consts::PI;

/// Deterministic pseudo-random numbers in [-1, 1).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn channel(nx: usize, ny: usize, lx: f64, ly: f64, nz: usize) -> Mesh {
    Mesh::new([nx, ny, nz], [lx, ly, 0.1 * nz as f64], [Boundary::Periodic, Boundary::Wall, Boundary::Periodic])
        .unwrap()
}

/// A few smooth solenoidal modes that satisfy the wall conditions (psi = 0 on both walls).
fn smooth_psi(lx: f64, ly: f64) -> impl Fn(f64, f64) -> f64 {
    move |x, y| {
        let (kx, ky) = (2.0 * PI / lx, PI / ly);
        0.3 * (kx * x).cos() * (ky * y).sin()
            + 0.2 * (2.0 * kx * x + 0.4).sin() * (2.0 * ky * y).sin()
            + 0.1 * (3.0 * kx * x + 1.1).cos() * (ky * y).sin()
            + 0.15 * (2.0 * ky * y).cos()
    }
}

/// Max error of the Taylor–Green vortex `u = sin x cos y e^{-2 nu t}` on `[0, 2pi] x [0, pi]`
/// at `t_end`, with `ny` cells across and square cells.
fn taylor_green_error(ny: usize, nu: f64, dt: f64, t_end: f64) -> f64 {
    let mesh = channel(2 * ny, ny, 2.0 * PI, PI, 1);
    let mut s = Ns2d::new(&mesh, nu).unwrap();
    s.set_velocity(|x, y| (x.sin() * y.cos(), -x.cos() * y.sin())).unwrap();
    let n = (t_end / dt).round() as usize;
    for _ in 0..n {
        s.step(t_end / n as f64).unwrap();
    }
    let f = s.flow();
    let decay = (-2.0 * nu * s.time()).exp();
    let (dx, dy) = (mesh.dx(0), mesh.dx(1));
    let mut err: f64 = 0.0;
    for ((i, j, _), u) in f.u.indexed_iter() {
        let (x, y) = (i as f64 * dx, (j as f64 + 0.5) * dy);
        err = err.max((u - x.sin() * y.cos() * decay).abs());
    }
    for ((i, j, _), v) in f.v.indexed_iter() {
        let (x, y) = ((i as f64 + 0.5) * dx, j as f64 * dy);
        err = err.max((v + x.cos() * y.sin() * decay).abs());
    }
    err
}

/// Taylor–Green decay with free-slip walls: second-order convergence in space. The step is
/// the same on all meshes and small enough that the RK3 error (~dt^3) is far below the
/// spatial error of the finest mesh.
#[test]
fn taylor_green_second_order() {
    let (nu, dt, t_end) = (0.1, 0.004, 1.0);
    let e: Vec<f64> = [16, 32, 64].iter().map(|&n| taylor_green_error(n, nu, dt, t_end)).collect();
    let o: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    eprintln!("Taylor-Green max errors {e:?}, orders {o:?}");
    for order in &o {
        assert!((order - 2.0).abs() < 0.2, "observed order {order} (errors {e:?})");
    }
}

/// A random field is projected to a discretely divergence-free one, and every step keeps it so.
#[test]
fn divergence_after_every_projection() {
    let mesh = channel(24, 20, 1.3, 1.0, 3);
    let mut s = Ns2d::new(&mesh, 1e-3).unwrap();
    let mut seed = 11u64;
    let mut r = std::iter::repeat_with(move || lcg(&mut seed));
    let rand_u: Vec<f64> = (&mut r).take(s.u.len()).collect();
    let rand_v: Vec<f64> = (&mut r).take(s.v.len()).collect();
    s.u.copy_from_slice(&rand_u);
    s.v.copy_from_slice(&rand_v);
    for i in 0..s.nx {
        let (a, b) = (s.iv(i, 0), s.iv(i, s.ny));
        s.v[a] = 0.0;
        s.v[b] = 0.0;
    }
    let before = s.max_divergence();
    assert!(before > 0.1, "random field should be far from solenoidal: {before}");
    let after = s.project().unwrap();
    eprintln!("divergence before {before:e}, after projection {after:e}");
    assert!(after <= 1e-12, "after projection {after:e}");
    assert!(s.flow().max_divergence() <= 1e-12);
    let mut worst: f64 = 0.0;
    for _ in 0..20 {
        let dt = s.stable_dt(0.8);
        let st = s.step(dt).unwrap();
        worst = worst.max(st.max_divergence);
        assert!(st.max_divergence <= 1e-12, "step at t = {}: {:e}", st.time, st.max_divergence);
    }
    eprintln!("worst divergence over 20 steps: {worst:e}");
}

/// The advective term does no work on a solenoidal field: `sum u . C(u) = 0` to round-off.
#[test]
fn advection_is_energy_neutral() {
    let mesh = channel(20, 16, 2.0, 1.0, 1);
    let mut s = Ns2d::new(&mesh, 0.0).unwrap();
    let mut seed = 5u64;
    for k in 0..s.u.len() {
        s.u[k] = lcg(&mut seed);
    }
    for i in 0..s.nx {
        for j in 1..s.ny {
            let k = s.iv(i, j);
            s.v[k] = lcg(&mut seed);
        }
    }
    s.project().unwrap();
    s.rhs();
    let work = compensated_sum(s.u.iter().zip(&s.ru).chain(s.v.iter().zip(&s.rv)).map(|(a, b)| a * b));
    let scale = compensated_sum(s.u.iter().zip(&s.ru).chain(s.v.iter().zip(&s.rv)).map(|(a, b)| (a * b).abs()));
    eprintln!("advective work {work:e} relative to {scale:e}");
    assert!(scale > 1.0, "{scale}");
    assert!(work.abs() < 1e-13 * scale, "advective work {work:e} of {scale:e}");
    // a field that is not solenoidal does get work done on it (the identity needs D u = 0)
    s.u[3] += 0.5;
    s.rhs();
    let work = compensated_sum(s.u.iter().zip(&s.ru).chain(s.v.iter().zip(&s.rv)).map(|(a, b)| a * b));
    assert!(work.abs() > 1e-6 * scale, "{work:e}");
}

/// Inviscid kinetic energy changes only by the RK3 error: below 1e-6 relative over 40 steps at
/// Courant number 0.4, and at least 6 times smaller when the step is halved (third order
/// would give 8).
#[test]
fn energy_conserved_inviscid() {
    let mesh = channel(32, 24, 2.0, 1.0, 1);
    let run = |nsteps: usize, t_end: f64| -> f64 {
        let mut s = Ns2d::new(&mesh, 0.0).unwrap();
        s.set_stream_function(smooth_psi(2.0, 1.0)).unwrap();
        let e0 = s.kinetic_energy();
        for _ in 0..nsteps {
            s.step(t_end / nsteps as f64).unwrap();
        }
        (s.kinetic_energy() - e0) / e0
    };
    let probe = {
        let mut s = Ns2d::new(&mesh, 0.0).unwrap();
        s.set_stream_function(smooth_psi(2.0, 1.0)).unwrap();
        s.stable_dt(0.4)
    };
    let t_end = 40.0 * probe;
    let coarse = run(40, t_end);
    let fine = run(80, t_end);
    eprintln!("relative energy change over t = {t_end:.3}: dt {coarse:e}, dt/2 {fine:e}, ratio {}", coarse / fine);
    assert!(coarse.abs() < 1e-6, "{coarse:e}");
    assert!(coarse.abs() > 6.0 * fine.abs(), "coarse {coarse:e}, fine {fine:e}");
}

/// The tanh profile's thicknesses come out of the diagnostics.
#[test]
fn mixing_layer_thicknesses() {
    let mesh = channel(8, 200, 7.06, 20.0, 1);
    let mut s = Ns2d::new(&mesh, 0.0).unwrap();
    s.set_mixing_layer(1.0, 1.0, &[]).unwrap();
    let theta = s.momentum_thickness();
    let dw = s.vorticity_thickness();
    eprintln!("momentum thickness {theta}, vorticity thickness {dw}");
    assert!((theta - 0.25).abs() < 2e-3, "{theta}");
    // the cell-averaged u from the stream function and the one-cell difference of the mean
    // profile both err by O(dy^2): 0.7 % at dy = delta_w / 10
    assert!((dw - 1.0).abs() < 1e-2, "{dw}");
    // the base flow is an exact inviscid steady state of the discrete equations
    let m0 = s.mean_u();
    s.step(s.stable_dt(0.5)).unwrap();
    assert!(s.max_speed().1 < 1e-14);
    let m1 = s.mean_u();
    assert!(m0.iter().zip(&m1).all(|(a, b)| (a - b).abs() < 1e-14));
}

/// `flow()` hands the same faces to the scalar schemes, replicated in z, periodic faces equal.
#[test]
fn flow_matches_solver_state() {
    let mesh = channel(10, 8, 2.0, 1.0, 3);
    let mut s = Ns2d::new(&mesh, 0.01).unwrap();
    s.set_stream_function(smooth_psi(2.0, 1.0)).unwrap();
    s.step(s.stable_dt(0.5)).unwrap();
    let f = s.flow();
    assert_eq!(f.time, s.time());
    for k in 0..3 {
        for j in 0..8 {
            assert_eq!(f.u[[10, j, k]], f.u[[0, j, k]]);
            for i in 0..10 {
                assert_eq!(f.u[[i, j, k]], s.u[s.iu(i, j)]);
            }
        }
        for i in 0..10 {
            assert_eq!(f.v[[i, 0, k]], 0.0);
            assert_eq!(f.v[[i, 8, k]], 0.0);
        }
    }
    assert!(f.w.iter().all(|&w| w == 0.0));
    assert!(f.max_divergence() < 1e-12);
}

#[test]
fn rejects_bad_setup_and_steps() {
    let periodic = Mesh::new([4, 4, 1], [1.0; 3], [Boundary::Periodic; 3]).unwrap();
    assert!(Ns2d::new(&periodic, 0.1).is_err());
    let m = channel(4, 4, 1.0, 1.0, 1);
    assert!(Ns2d::new(&m, -1.0).is_err());
    assert!(Ns2d::new(&m, f64::NAN).is_err());
    let mut s = Ns2d::new(&m, 0.1).unwrap();
    s.set_velocity(|_, y| (y, 0.0)).unwrap();
    let lim = s.stable_dt(SQRT3);
    assert!(matches!(s.step(1.01 * lim), Err(SchemeError::Unstable { .. })));
    assert!(s.step(-1.0).is_err());
    assert!(s.step(0.5 * lim).is_ok());
    assert!(s.set_velocity(|_, _| (f64::NAN, 0.0)).is_err());
}

/// Growth rate of the Kelvin–Helmholtz mode `k delta_w = 2 pi / 7.06` of
/// `U = (dU/2) tanh(2 y / delta_w)`, inviscid. Returns `(times, amplitudes)` of mode 1 of `v`.
fn kelvin_helmholtz(nx: usize, ny: usize, ly: f64, nu: f64, t_end: f64, cfl: f64) -> (Vec<f64>, Vec<f64>) {
    let mesh = channel(nx, ny, 7.06, ly, 1);
    let mut s = Ns2d::new(&mesh, nu).unwrap();
    s.set_mixing_layer(1.0, 1.0, &[(1, 1e-7)]).unwrap();
    let (mut t, mut a) = (vec![0.0], vec![s.v_mode_amplitude(1)]);
    let dt = s.stable_dt(cfl);
    while s.time() < t_end {
        s.step(dt).unwrap();
        t.push(s.time());
        a.push(s.v_mode_amplitude(1));
    }
    (t, a)
}

/// Least-squares slope of `ln a` against `t` over `t0 <= t <= t1`.
fn log_slope(t: &[f64], a: &[f64], t0: f64, t1: f64) -> f64 {
    let pts: Vec<(f64, f64)> =
        t.iter().zip(a).filter(|(t, _)| **t >= t0 && **t <= t1).map(|(t, a)| (*t, a.ln())).collect();
    let n = pts.len() as f64;
    let (mt, ml) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mt) * (p.1 - ml)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mt) * (p.0 - mt)).sum();
    sxy / sxx
}

/// Inviscid Kelvin–Helmholtz growth (Michalke 1964: `0.1897 dU / delta_w` at the most unstable
/// wavelength `7.07 delta_w`). Box `7.06 delta_w x 16 delta_w` (walls 16 half-thicknesses from
/// the layer, where the eigenfunction has decayed by `e^-14`), 32 x 512 cells (`dy = delta_w / 32`),
/// Courant number 0.5, seed `1e-7` in the stream function; the rate is the log-linear fit of the
/// mode-1 amplitude of `v` over `t dU / delta_w` in `[30, 60]`, after the seed has settled on
/// the eigenmode and before the amplitude reaches 1e-3. Measured 0.1882 (-0.8 %, the second-order
/// discretisation error; see `kelvin_helmholtz_convergence`).
#[test]
fn kelvin_helmholtz_growth_rate() {
    let (t, a) = kelvin_helmholtz(32, 512, 16.0, 0.0, 62.0, 0.5);
    let rate = log_slope(&t, &a, 30.0, 60.0);
    let (early, late) = (log_slope(&t, &a, 30.0, 45.0), log_slope(&t, &a, 45.0, 60.0));
    eprintln!("growth rate {rate:.5} (fits over [30, 45]: {early:.5}, [45, 60]: {late:.5}); Michalke 0.1897");
    assert!((early / late - 1.0).abs() < 0.01, "not in the linear phase: {early} vs {late}");
    assert!((rate / 0.1897 - 1.0).abs() < 0.05, "{rate}");
}

/// Resolution study of the growth rate (about 15 s in release): the rate converges at second
/// order towards Michalke's value, and a viscous run at `Re = dU delta_w / nu = 1e4` is lower,
/// mostly because the mean profile thickens by diffusion (`delta_w^2` grows by about
/// `4 pi nu t`, ~3 % in `delta_w` by `t = 45`).
#[test]
#[ignore]
fn kelvin_helmholtz_convergence() {
    let rate = |nx, ny, nu| {
        let (t, a) = kelvin_helmholtz(nx, ny, 16.0, nu, 62.0, 0.5);
        log_slope(&t, &a, 30.0, 60.0)
    };
    let (r1, r2) = (rate(64, 256, 0.0), rate(64, 512, 0.0));
    let (c1, c2) = (rate(32, 512, 0.0), r2);
    let extrapolated = r2 + (r2 - r1) / 3.0 + (c2 - c1) / 3.0;
    let viscous = rate(64, 512, 1e-4);
    eprintln!(
        "inviscid: 64x256 {r1:.5}, 32x512 {c1:.5}, 64x512 {r2:.5}, Richardson {extrapolated:.5}; Re 1e4 64x512 {viscous:.5}"
    );
    assert!((extrapolated / 0.1897 - 1.0).abs() < 0.01, "{extrapolated}");
    assert!(viscous < r2);
}

/// Unpreconditioned conjugate gradients on `-L` (symmetric positive semi-definite, consistent
/// right-hand side): a stand-in for an iterative variable-density solver behind the same trait.
struct Cg {
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
}

impl PressureSolver for Cg {
    fn name(&self) -> &'static str {
        "cg"
    }
    fn solve(&mut self, rhs: &[f64], phi: &mut [f64]) -> Result<(), SchemeError> {
        let n = rhs.len();
        let lap = |x: &[f64], out: &mut [f64]| {
            pressure::apply_laplacian(self.nx, self.ny, self.dx, self.dy, x, out);
            out.iter_mut().for_each(|v| *v = -*v);
        };
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        phi.iter_mut().for_each(|v| *v = 0.0);
        let mut r: Vec<f64> = rhs.iter().map(|v| -v).collect();
        let mut p = r.clone();
        let mut ap = vec![0.0; n];
        let mut rr = dot(&r, &r);
        let stop = 1e-28 * rr;
        for _ in 0..10 * n {
            if rr <= stop {
                break;
            }
            lap(&p, &mut ap);
            let alpha = rr / dot(&p, &ap);
            for k in 0..n {
                phi[k] += alpha * p[k];
                r[k] -= alpha * ap[k];
            }
            let rr_new = dot(&r, &r);
            for k in 0..n {
                p[k] = r[k] + rr_new / rr * p[k];
            }
            rr = rr_new;
        }
        let mean = phi.iter().sum::<f64>() / n as f64;
        phi.iter_mut().for_each(|v| *v -= mean);
        Ok(())
    }
}

/// Another solver of the same operator plugs in through [`PressureSolver`] and gives the same
/// flow as the direct FFT solver.
#[test]
fn pressure_solver_is_replaceable() {
    let mesh = channel(12, 10, 1.2, 1.0, 1);
    let (dx, dy) = (mesh.dx(0), mesh.dx(1));
    let mut a = Ns2d::new(&mesh, 0.01).unwrap();
    let mut b = Ns2d::with_pressure_solver(&mesh, 0.01, Box::new(Cg { nx: 12, ny: 10, dx, dy })).unwrap();
    let f = |x: f64, y: f64| ((3.0 * x).sin() + y * y, (2.0 * x).cos() * (PI * y).sin() + 0.3 * x);
    a.set_velocity(f).unwrap();
    b.set_velocity(f).unwrap();
    for _ in 0..3 {
        let dt = a.stable_dt(0.5);
        a.step(dt).unwrap();
        let st = b.step(dt).unwrap();
        assert!(st.max_divergence < 1e-10, "{}", st.max_divergence);
    }
    let diff = a.u.iter().zip(&b.u).chain(a.v.iter().zip(&b.v)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    eprintln!("FFT vs CG projection: max face difference {diff:e}");
    assert!(diff < 1e-10, "{diff:e}");
}
