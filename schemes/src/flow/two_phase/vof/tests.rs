//! The tests of [`super`] (`vof.rs`).

use super::*;
use crate::flow::two_phase::grid::Boundary;
use std::f64::consts::PI;
use std::time::Instant;

/// Fractions of the ball (disc in 2D) of radius `r` [m] about `centre` [m]: 0 or 1 for
/// cells clear of its surface, else the midpoint rule over `sub^(d-1)` columns along x,
/// each column's chord inside the ball exact.
fn ball(grid: &Grid, centre: [f64; 3], r: f64, sub: usize) -> Vec<f64> {
    let (d, h) = (grid.dims(), grid.h);
    (0..grid.len())
        .map(|c| {
            let lo = grid.cell(c).map(|x| x as f64 * h);
            let (mut near, mut far) = (0.0, 0.0);
            for a in 0..d {
                let (p, q) = (lo[a] - centre[a], lo[a] + h - centre[a]);
                near += if p > 0.0 {
                    p * p
                } else if q < 0.0 {
                    q * q
                } else {
                    0.0
                };
                far += (p * p).max(q * q);
            }
            if far <= r * r {
                return 1.0;
            }
            if near >= r * r {
                return 0.0;
            }
            let cols = if d == 2 { sub } else { sub * sub };
            let mut sum = 0.0;
            for col in 0..cols {
                let y = lo[1] + ((col % sub) as f64 + 0.5) * h / sub as f64 - centre[1];
                let z = if d == 2 { 0.0 } else { lo[2] + ((col / sub) as f64 + 0.5) * h / sub as f64 - centre[2] };
                let rho2 = y * y + z * z;
                if rho2 < r * r {
                    let half = (r * r - rho2).sqrt();
                    sum += ((centre[0] + half).min(lo[0] + h) - (centre[0] - half).max(lo[0])).max(0.0);
                }
            }
            (sum / (cols as f64 * h)).min(1.0)
        })
        .collect()
}

/// Face velocities `u = curl(psi e_z)` of a stream function `psi(x, y)` [m^2/s] at the cell
/// corners: `u = (psi(i, j+1) - psi(i, j)) / h`, `v = -(psi(i+1, j) - psi(i, j)) / h`.
fn curl_2d(grid: &Grid, psi: impl Fn(f64, f64) -> f64) -> [Vec<f64>; 3] {
    let h = grid.h;
    let mut u = [vec![0.0; grid.len()], vec![0.0; grid.len()], vec![0.0; grid.len()]];
    for c in 0..grid.len() {
        let [i, j, _] = grid.cell(c).map(|x| x as f64);
        let p = psi(i * h, j * h);
        u[0][c] = (psi(i * h, (j + 1.0) * h) - p) / h;
        u[1][c] = -(psi((i + 1.0) * h, j * h) - p) / h;
    }
    u
}

/// Face velocities `u = curl A` of a vector potential, `a(axis, x)` [m^2/s] the component
/// `axis` on the edge parallel to it (at `x`), by Stokes on each face, so the discrete
/// divergence cancels edge by edge.
fn curl_3d(grid: &Grid, a: impl Fn(usize, [f64; 3]) -> f64) -> [Vec<f64>; 3] {
    let h = grid.h;
    let mut u = [vec![0.0; grid.len()], vec![0.0; grid.len()], vec![0.0; grid.len()]];
    for c in 0..grid.len() {
        let p = grid.cell(c).map(|x| x as f64 * h);
        let edge = |axis: usize, shift: [f64; 3]| {
            let mut x = [p[0] + shift[0], p[1] + shift[1], p[2] + shift[2]];
            x[axis] += 0.5 * h;
            a(axis, x)
        };
        let z = [0.0; 3];
        let (ex, ey, ez) = ([h, 0.0, 0.0], [0.0, h, 0.0], [0.0, 0.0, h]);
        u[0][c] = (edge(2, ey) - edge(2, z)) / h - (edge(1, ez) - edge(1, z)) / h;
        u[1][c] = (edge(0, ez) - edge(0, z)) / h - (edge(2, ex) - edge(2, z)) / h;
        u[2][c] = (edge(1, ex) - edge(1, z)) / h - (edge(0, ey) - edge(0, z)) / h;
    }
    u
}

/// Largest `|div u| h / max|u|` (high wall faces zero).
fn divergence(grid: &Grid, u: &[Vec<f64>; 3]) -> f64 {
    let big = u.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for c in 0..grid.len() {
        let mut d = 0.0;
        for (a, ua) in u.iter().enumerate().take(grid.dims()) {
            let up = if grid.cell(c)[a] + 1 < grid.n[a] || !grid.bc[a].is_wall() {
                ua[grid.neighbour(c, a, 1).unwrap()]
            } else {
                0.0
            };
            d += up - ua[c];
        }
        worst = worst.max(d.abs());
    }
    worst / big
}

/// What a run did.
#[derive(Debug)]
struct Run {
    /// Largest `|V^n - V^0| / V^0` over the steps.
    volume: f64,
    /// Total clipped [cell volumes].
    clipped: f64,
    /// Largest Courant number.
    cfl: f64,
    /// Shape error `sum |f(T) - f(0)| h^d` [m^d].
    shape: f64,
}

/// Runs `steps` steps to `t_end` in the velocities `base * scale(t)` (`t` the middle of
/// each step) from `f0`; returns the final fractions and the statistics, and checks that
/// `f` stays in `[0, 1]` after every step.
fn run(
    grid: &Grid,
    f0: &[f64],
    base: &[Vec<f64>; 3],
    scale: impl Fn(f64) -> f64,
    t_end: f64,
    steps: usize,
) -> (Vec<f64>, Run) {
    let dt = t_end / steps as f64;
    let v0 = total_volume(grid, f0);
    let mut f = f0.to_vec();
    let mut out = Run { volume: 0.0, clipped: 0.0, cfl: 0.0, shape: 0.0 };
    for n in 0..steps {
        let s = scale((n as f64 + 0.5) * dt);
        let u = [0, 1, 2].map(|a| base[a].iter().map(|x| x * s).collect::<Vec<f64>>());
        let st = advect(grid, &mut f, &u, dt, n, None).unwrap();
        assert!(f.iter().all(|x| (0.0..=1.0).contains(x)), "step {n}: f left [0, 1]");
        out.clipped += st.clipped;
        out.cfl = out.cfl.max(st.max_cfl);
        out.volume = out.volume.max(((total_volume(grid, &f) - v0) / v0).abs());
    }
    out.shape = f.iter().zip(f0).map(|(a, b)| (a - b).abs()).sum::<f64>() * grid.cell_volume();
    (f, out)
}

fn periodic(n: [usize; 3], h: f64) -> Grid {
    Grid::new(n, h, [Boundary::Periodic; 3]).unwrap()
}

fn uniform(grid: &Grid, v: [f64; 3]) -> [Vec<f64>; 3] {
    v.map(|x| vec![x; grid.len()])
}

/// The LeVeque (1996) 3D deformation field at `t = 0` on an `n^3` unit box with free-slip
/// walls, from the vector potential
/// `A = (0, -S(x) s(y) S(z), S(x) S(y) s(z)) / pi`, `S = sin^2(pi .)`, `s = sin(2 pi .)`,
/// whose curl is `u = 2 S(x) s(y) s(z)`, `v = -s(x) S(y) s(z)`, `w = -s(x) s(y) S(z)`.
fn deformation_field(g: &Grid) -> [Vec<f64>; 3] {
    let s2 = |x: f64| (PI * x).sin().powi(2);
    let s = |x: f64| (2.0 * PI * x).sin();
    curl_3d(g, |axis, p| match axis {
        0 => 0.0,
        1 => -s2(p[0]) * s(p[1]) * s2(p[2]) / PI,
        _ => s2(p[0]) * s2(p[1]) * s(p[2]) / PI,
    })
}

/// The 3D deformation test at `n^3`, `T = 3`, Courant number 0.4 on the fastest face.
fn deformation(n: usize) -> Run {
    let t_end = 3.0;
    let g = Grid::new([n; 3], 1.0 / n as f64, [Boundary::FreeSlip; 3]).unwrap();
    let f0 = ball(&g, [0.35, 0.35, 0.35], 0.15, 16);
    let base = deformation_field(&g);
    let div = divergence(&g, &base);
    assert!(div < 1e-15, "discrete divergence {div:e}");
    let steps = (t_end * 2.0 * n as f64 / 0.4).ceil() as usize;
    let t0 = Instant::now();
    let (_, r) = run(&g, &f0, &base, |t| (PI * t / t_end).cos(), t_end, steps);
    println!("deformation {n}^3: {r:?}, div {div:.2e}, {steps} steps in {:.2?}", t0.elapsed());
    r
}

#[test]
fn translation_returns_after_one_period() {
    // The uniform fields are the curl of psi = U y - V x (2D) exactly, divergence zero.
    // Initial fractions: the column rule has relative area error -3.0e-6 (2D, 64 columns
    // a cell) and volume error 7.2e-6 (3D, 16^2 columns).
    // 2D: 64^2 periodic unit square, disc R = 0.2 at (0.4, 0.55), u = (1, 1), 160 steps.
    let g2 = periodic([64, 64, 1], 1.0 / 64.0);
    let f2 = ball(&g2, [0.4, 0.55, 0.0], 0.2, 64);
    let area = total_volume(&g2, &f2);
    assert!((area / (PI * 0.04) - 1.0).abs() < 1e-5);
    let (_, r2) = run(&g2, &f2, &uniform(&g2, [1.0, 1.0, 0.0]), |_| 1.0, 1.0, 160);
    // 3D: 32^3 periodic unit cube, ball R = 0.25 at (0.45, 0.5, 0.55), u = (1, 1, 1), 80 steps.
    let g3 = periodic([32, 32, 32], 1.0 / 32.0);
    let f3 = ball(&g3, [0.45, 0.5, 0.55], 0.25, 16);
    let vol = total_volume(&g3, &f3);
    assert!((vol / (4.0 / 3.0 * PI * 0.25f64.powi(3)) - 1.0).abs() < 2e-5);
    let (_, r3) = run(&g3, &f3, &uniform(&g3, [1.0, 1.0, 1.0]), |_| 1.0, 1.0, 80);
    println!("translation\n 2D {r2:?}\n 3D {r3:?}");
    // measured: |dV|/V = 0 in both, clipped 1.6e-13 (2D) and 4.9e-13 (3D) cell volumes,
    // E = 1.54e-3 and 1.79e-3
    for (r, shape) in [(&r2, 2e-3), (&r3, 2.5e-3)] {
        assert!(r.volume < 1e-14, "{r:?}");
        assert!(r.clipped < 1e-11, "{r:?}");
        assert!(r.shape < shape, "{r:?}");
        assert_eq!(r.cfl, 0.4);
    }
}

#[test]
fn single_vortex_converges() {
    // Rider & Kothe (1998): psi = sin^2(pi x) sin^2(pi y) cos(pi t / T) / pi, T = 8, disc
    // R = 0.15 at (0.5, 0.75) in the unit square with free-slip walls, Courant number 0.4.
    let t_end = 8.0;
    let mut errors = vec![];
    for n in [32, 64, 128] {
        let g =
            Grid::new([n, n, 1], 1.0 / n as f64, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
        let f0 = ball(&g, [0.5, 0.75, 0.0], 0.15, 64);
        let base = curl_2d(&g, |x, y| (PI * x).sin().powi(2) * (PI * y).sin().powi(2) / PI);
        let div = divergence(&g, &base);
        assert!(div < 1e-15, "discrete divergence {div:e}");
        let steps = (t_end * n as f64 / 0.4).ceil() as usize;
        let t0 = Instant::now();
        let (_, r) = run(&g, &f0, &base, |t| (PI * t / t_end).cos(), t_end, steps);
        println!("single vortex {n}^2: {r:?}, div {div:.2e}, {steps} steps in {:.2?}", t0.elapsed());
        // measured |dV|/V <= 3.9e-16, clipped 6.6e-13, 7.1e-12, 7.5e-11 cell volumes
        assert!(r.volume < 1e-14, "{r:?}");
        assert!(r.clipped < 1e-9, "{r:?}");
        errors.push(r.shape);
    }
    let orders: Vec<f64> = errors.windows(2).map(|p| (p[0] / p[1]).log2()).collect();
    println!("single vortex: E = {errors:?}, orders {orders:?}");
    // measured E = 6.49e-2, 1.16e-2, 2.29e-3, orders 2.48, 2.35
    assert!(errors[2] < 2.6e-3, "{errors:?}");
    assert!(orders.iter().all(|&p| p > 2.1), "{orders:?}");
}

#[test]
fn deformation_3d_at_32() {
    let r = deformation(32);
    // measured |dV|/V = 1.2e-16, clipped 3.2e-12 cell volumes, E = 7.83e-3 (1.8-2.7 s)
    assert!(r.volume < 1e-14, "{r:?}");
    assert!(r.clipped < 1e-10, "{r:?}");
    assert!(r.shape < 9e-3, "{r:?}");
}

#[test]
#[ignore = "about 30 s in release on a shared 2-core machine"]
fn deformation_3d_at_64() {
    let r = deformation(64);
    // measured |dV|/V = 0, clipped 8.8e-11 cell volumes, E = 2.94e-3 (17.7 s)
    assert!(r.volume < 1e-14, "{r:?}");
    assert!(r.shape < 3.5e-3, "{r:?}");
}

#[test]
fn throughput_on_two_threads() {
    // 64 x 64 x 128 periodic, ball R = 8 h, uniform diagonal flow at Courant number 0.4.
    let g = periodic([64, 64, 128], 1.0);
    let mut f = ball(&g, [30.3, 33.1, 60.7], 8.0, 16);
    let u = uniform(&g, [1.0, 1.0, 1.0]);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let v0 = total_volume(&g, &f);
    let steps = 10;
    let t0 = Instant::now();
    let clipped: f64 = pool.install(|| (0..steps).map(|n| advect(&g, &mut f, &u, 0.4, n, None).unwrap().clipped).sum());
    let t = t0.elapsed().as_secs_f64();
    let dv = total_volume(&g, &f) / v0 - 1.0;
    println!(
        "64x64x128, 2 threads: {:.1} ms a step, {:.3e} cells/s, volume change {dv:.2e}, clipped {clipped:.2e}",
        1e3 * t / steps as f64,
        (g.len() * steps) as f64 / t,
    );
    // measured: volume change 0, clipped 5.9e-14; 22-59 ms a step (2.4e7-8.8e6 cells/s)
    // on two threads of a shared, loaded 2-core machine
    assert!(dv.abs() < 1e-14 && clipped < 1e-12);
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let g = Grid::new([24, 24, 24], 1.0 / 24.0, [Boundary::FreeSlip, Boundary::Periodic, Boundary::NoSlip]).unwrap();
    let f0 = ball(&g, [0.4, 0.4, 0.35], 0.2, 8);
    let base = deformation_field(&Grid { bc: [Boundary::FreeSlip; 3], ..g.clone() });
    let run_on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut f = f0.clone();
            let mut sweeps = vec![];
            let stats: Vec<VofStats> =
                (0..12).map(|n| advect(&g, &mut f, &base, 0.004, n, Some(&mut sweeps)).unwrap()).collect();
            (f, sweeps, stats)
        })
    };
    let (one, two) = (run_on(1), run_on(2));
    assert!(one.0.iter().zip(&two.0).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(one.1, two.1);
    assert_eq!(format!("{:?}", one.2), format!("{:?}", two.2));
    assert!(one.0 != f0, "nothing moved");
}

/// Replays one step from the fractions `f` before it with the recorded sweeps: the update of
/// [`Sweep::flux`] with the indicator `f > 1/2`, then the clipping of round-off; returns
/// the fractions after each sweep.
fn replay(grid: &Grid, f: &mut [f64], u: &[Vec<f64>; 3], dt: f64, sweeps: &[Sweep]) -> Vec<Vec<f64>> {
    let full: Vec<bool> = f.iter().map(|&x| x > 0.5).collect();
    let mut states = vec![];
    for sw in sweeps {
        let ua = &u[sw.axis];
        for c in 0..grid.len() {
            let hi = grid
                .neighbour(c, sw.axis, 1)
                .filter(|_| grid.cell(c)[sw.axis] + 1 < grid.n[sw.axis] || !grid.bc[sw.axis].is_wall());
            let (phi, v) = hi.map_or((0.0, 0.0), |h| (sw.flux[h], ua[h]));
            let mut g = f[c] + (sw.flux[c] - phi);
            if full[c] {
                g += dt / grid.h * (v - ua[c]);
            }
            f[c] = if g < f64::EPSILON {
                0.0
            } else if g > 1.0 - f64::EPSILON {
                1.0
            } else {
                g
            };
        }
        states.push(f.to_vec());
    }
    states
}

#[test]
fn sweep_fluxes_reproduce_the_update_with_a_strict_indicator() {
    let g2 = periodic([32, 32, 1], 1.0 / 32.0);
    let u2 = curl_2d(&g2, |x, y| -(2.0 * PI * x).sin() * (2.0 * PI * y).sin() / (2.0 * PI));
    let g3 = periodic([16, 16, 16], 1.0 / 16.0);
    let u3 = deformation_field(&g3);
    for (g, u) in [(g2, u2), (g3, u3)] {
        let mut f = ball(&g, [0.45, 0.5, 0.5], 0.3, 8);
        // two cells inside the disc (3x3(x3) blocks of full cells), not neighbours, where the
        // first sweep compresses most get f = 1/2 (indicator 0) and the next float above
        // (indicator 1): the indicator term changes their fraction in that sweep and so their
        // outflow in the next
        let du = |c: usize| u[0][g.neighbour(c, 0, 1).unwrap()] - u[0][c];
        let interior = |c: usize| {
            let p = g.cell(c);
            (0..27).all(|o| {
                let q = [o % 3, (o / 3) % 3, o / 9].map(|d| d as isize - 1);
                let q = if g.dims() == 2 { [q[0], q[1], 0] } else { q };
                f[g.idx(g.clamped(p, 0, q[0])[0], g.clamped(p, 1, q[1])[1], g.clamped(p, 2, q[2])[2])] == 1.0
            })
        };
        let mut inside: Vec<usize> = (0..g.len()).filter(|&c| interior(c)).collect();
        inside.sort_by(|&a, &b| du(a).total_cmp(&du(b)));
        let half = inside[0];
        let far = |c: usize| (0..3).any(|a| g.cell(c)[a].abs_diff(g.cell(half)[a]) > 1);
        let above = *inside.iter().find(|&&c| far(c)).unwrap();
        let dt = 0.4 * g.h / 2.0;
        // the indicator term there is not negligible (measured 0.037 in 2D, 0.013 in 3D)
        let term = du(half).abs().min(du(above).abs()) * dt / g.h;
        println!("{}D: indicator term {term:.3}", g.dims());
        assert!(term > 0.01);
        f[half] = 0.5;
        f[above] = f64::from_bits(0.5f64.to_bits() + 1);
        for step in 0..3 {
            let mut expected = f.clone();
            let mut sweeps = vec![];
            advect(&g, &mut f, &u, dt, step, Some(&mut sweeps)).unwrap();
            let axes: Vec<usize> = sweeps.iter().map(|s| s.axis).collect();
            assert_eq!(axes, sweep_order(g.dims(), step));
            let states = replay(&g, &mut expected, &u, dt, &sweeps);
            assert!(f.iter().zip(&expected).all(|(a, b)| a.to_bits() == b.to_bits()), "step {step}, {}D", g.dims());
            if step > 0 {
                continue;
            }
            // In the first step both cells sit in blocks of full cells, so Youngs' gradient
            // vanishes and a later sweep's outflow is their fraction times the slab: it shows
            // the fraction after the first sweep, with the indicator term for `above` only.
            let mut seen = 0;
            for (s, sw) in sweeps.iter().enumerate().skip(1) {
                for c in [half, above] {
                    let v = u[sw.axis][c];
                    if v < 0.0 {
                        assert_eq!(sw.flux[c], -(states[s - 1][c] * (v.abs() * (dt / g.h))), "sweep {s}");
                        seen += 1;
                    }
                }
            }
            assert!(seen >= 2, "{seen} outflows seen");
        }
    }
}

#[test]
fn sweep_order_cycles() {
    assert_eq!([0, 1, 2, 3].map(|s| sweep_order(2, s)[0]), [0, 1, 0, 1]);
    assert_eq!(sweep_order(2, 1), [1, 0]);
    assert_eq!(
        [0, 1, 2, 3].map(|s| sweep_order(3, s).to_vec()),
        [vec![0, 1, 2], vec![1, 2, 0], vec![2, 0, 1], vec![0, 1, 2]]
    );
}

#[test]
fn courant_number_above_one_half_is_refused() {
    // h = 1/8, dt = 1/16, |u| = 1: Courant number exactly 1/2, accepted
    let g = periodic([16, 16, 1], 0.125);
    let f0 = ball(&g, [1.0, 1.0, 0.0], 0.5, 16);
    let u = uniform(&g, [1.0, -0.5, 0.0]);
    let mut f = f0.clone();
    let st = advect(&g, &mut f, &u, 0.0625, 0, None).unwrap();
    println!("Courant number 1/2: {st:?}");
    assert_eq!(st.max_cfl, 0.5);
    assert!(st.volume_change.abs() < 1e-15 && st.clipped < 1e-14, "{st:?}"); // measured 0, 6.1e-17
    let mut f = f0.clone();
    let e = advect(&g, &mut f, &u, 0.075, 0, None).unwrap_err();
    assert!(matches!(&e, SchemeError::Setup(m) if m.contains("= 0.6 exceeds")), "{e}");
    assert_eq!(f, f0);
    // the vortex at Courant number 1/2 on its fastest face stays bounded
    let g = Grid::new([32, 32, 1], 1.0 / 32.0, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let base = curl_2d(&g, |x, y| (PI * x).sin().powi(2) * (PI * y).sin().powi(2) / PI);
    let umax = base.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let dt = 0.5 * g.h / umax;
    let f0 = ball(&g, [0.5, 0.75, 0.0], 0.15, 64);
    let (_, r) = run(&g, &f0, &base, |_| 1.0, 200.0 * dt, 200);
    println!("vortex at Courant number 1/2: {r:?}");
    assert!(r.cfl <= 0.5 && r.cfl > 0.4999);
    // measured clipped 3.1e-13 cell volumes, |dV|/V = 2.0e-16
    assert!(r.clipped < 1e-12 && r.volume < 1e-14, "{r:?}");
}

#[test]
fn bad_input_is_refused() {
    let g = Grid::new([8, 8, 1], 0.125, [Boundary::Periodic, Boundary::NoSlip, Boundary::Periodic]).unwrap();
    let f0 = ball(&g, [0.5, 0.5, 0.0], 0.3, 8);
    let u0 = uniform(&g, [1.0, 0.0, 0.0]);
    let check = |f: Vec<f64>, u: [Vec<f64>; 3], dt: f64, word: &str| {
        let mut f1 = f.clone();
        let e = advect(&g, &mut f1, &u, dt, 0, None).unwrap_err();
        assert!(matches!(&e, SchemeError::Setup(m) if m.contains(word)), "{e} lacks {word}");
        assert!(f1.iter().zip(&f).all(|(a, b)| a.to_bits() == b.to_bits()));
    };
    check(f0[1..].to_vec(), u0.clone(), 0.01, "f has 63 values");
    let mut u = u0.clone();
    u[1].pop();
    check(f0.clone(), u, 0.01, "u[1] has 63 values");
    for (x, word) in [(f64::NAN, "f[5] = NaN"), (1.5, "f[5] = 1.5 is not in [0, 1]"), (-0.1, "f[5] = -0.1")] {
        let mut f = f0.clone();
        f[5] = x;
        check(f, u0.clone(), 0.01, word);
    }
    let mut u = u0.clone();
    u[0][7] = f64::INFINITY;
    check(f0.clone(), u, 0.01, "u[0][7] = inf is not finite");
    check(f0.clone(), u0.clone(), f64::NAN, "time step");
    check(f0.clone(), u0.clone(), -0.01, "time step");
    let mut u = u0.clone();
    u[1][3] = 0.1;
    check(f0.clone(), u, 0.01, "wall face u[1][3] = 0.1");
    let mut u = u0.clone();
    u[2][9] = 0.1;
    check(f0.clone(), u, 0.01, "2D grid needs u[2] = 0");
}

#[test]
fn a_blob_pushed_against_a_wall_loses_nothing() {
    // Stagnation-point flow onto the wall y = 0 of the unit square with no-slip walls:
    // psi = -sin(2 pi x) sin(pi y) / (2 pi), v = cos(2 pi x) sin(pi y) < 0 about x = 1/2,
    // zero normal velocity on every wall. Disc R = 0.15 at (0.5, 0.25), t = 1.
    let n = 64;
    let g = Grid::new([n, n, 1], 1.0 / n as f64, [Boundary::NoSlip, Boundary::NoSlip, Boundary::Periodic]).unwrap();
    let base = curl_2d(&g, |x, y| -(2.0 * PI * x).sin() * (PI * y).sin() / (2.0 * PI));
    assert!(divergence(&g, &base) < 1e-15);
    let f0 = ball(&g, [0.5, 0.25, 0.0], 0.15, 64);
    let (mut f, r) = run(&g, &f0, &base, |_| 1.0, 1.0, 160);
    let row0: f64 = f[..n].iter().sum();
    println!("blob on the wall: {r:?}, phase in the wall row {row0:.3} cells");
    // measured: 23.2 cells of phase in the wall row, |dV|/V = 0, clipped 7.8e-13
    assert!(row0 > 1.0, "the blob never reached the wall row");
    assert!(r.volume < 1e-14 && r.clipped < 1e-11, "{r:?}");
    let mut sweeps = vec![];
    advect(&g, &mut f, &base, 1.0 / 160.0, 160, Some(&mut sweeps)).unwrap();
    for sw in &sweeps {
        assert!((0..g.len()).filter(|&c| g.is_wall_face(g.cell(c), sw.axis)).all(|c| sw.flux[c] == 0.0));
    }
}
