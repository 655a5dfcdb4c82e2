//! The tests of [`super`] (`viscosity.rs`).

use super::*;
use std::f64::consts::PI;
use Boundary::{FreeSlip, NoSlip, Periodic};

/// SplitMix64 in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

const BCS: [Boundary; 3] = [Periodic, FreeSlip, NoSlip];

fn zeros(g: &Grid) -> [Vec<f64>; 3] {
    [0, 1, 2].map(|_| vec![0.0; g.len()])
}

/// Random values on the unknowns, zero on wall faces and the 2D z field.
fn random_faces(g: &Grid, rng: &mut Rng, lo: f64, hi: f64) -> [Vec<f64>; 3] {
    let mut f = zeros(g);
    for a in 0..g.dims() {
        for c in 0..g.len() {
            if !g.is_wall_face(g.cell(c), a) {
                f[a][c] = lo + (hi - lo) * rng.next();
            }
        }
    }
    f
}

/// Log-uniform viscosity over a factor 100.
fn random_mu(g: &Grid, rng: &mut Rng) -> Vec<f64> {
    (0..g.len()).map(|_| 1e-3 * 100f64.powf(rng.next())).collect()
}

fn v_of(g: &Grid, mu: &[f64], u: &[Vec<f64>; 3]) -> [Vec<f64>; 3] {
    let mut out = zeros(g);
    stress_divergence(g, mu, u, &mut out).unwrap();
    out
}

fn dot3(a: &[Vec<f64>; 3], b: &[Vec<f64>; 3]) -> f64 {
    (0..3).map(|x| a[x].iter().zip(&b[x]).map(|(p, q)| p * q).sum::<f64>()).sum()
}

fn all_bcs(dims: usize) -> Vec<[Boundary; 3]> {
    let mut v = Vec::new();
    for &b0 in &BCS {
        for &b1 in &BCS {
            if dims == 2 {
                v.push([b0, b1, Periodic]);
            } else {
                for &b2 in &BCS {
                    v.push([b0, b1, b2]);
                }
            }
        }
    }
    v
}

#[test]
fn operator_is_symmetric_positive() {
    let mut rng = Rng(7);
    let mut worst: f64 = 0.0;
    for (n, dims) in [([7, 6, 1], 2), ([5, 4, 6], 3)] {
        for bc in all_bcs(dims) {
            let g = Grid::new(n, 0.1, bc).unwrap();
            let mu = random_mu(&g, &mut rng);
            let v = random_faces(&g, &mut rng, -1.0, 1.0);
            let w = random_faces(&g, &mut rng, -1.0, 1.0);
            let (av, aw) = (v_of(&g, &mu, &v), v_of(&g, &mu, &w));
            let scale: f64 = (0..3).map(|x| w[x].iter().zip(&av[x]).map(|(p, q)| (p * q).abs()).sum::<f64>()).sum();
            let rel = (dot3(&w, &av) - dot3(&aw, &v)).abs() / scale;
            worst = worst.max(rel);
            assert!(rel < 1e-13, "{bc:?}: <w, Vv> - <Vw, v> relative {rel:e}");
            // -V is positive semi-definite, definite off rigid motions: so A = rho/dt - V is SPD
            assert!(-dot3(&v, &av) > 0.0, "{bc:?}: <v, -Vv> = {}", -dot3(&v, &av));
        }
    }
    // measured: worst relative asymmetry 1.4e-16 (margin ~700)
    println!("worst relative asymmetry {worst:.2e}");
}

/// `-<v, V v> = 2 Phi(v) / h^d` with the dissipation of the module doc, its weights included.
#[test]
fn operator_is_minus_the_gradient_of_the_dissipation() {
    let mut rng = Rng(11);
    for (n, dims) in [([6, 5, 1], 2), ([4, 5, 3], 3)] {
        for bc in all_bcs(dims) {
            let g = Grid::new(n, 0.2, bc).unwrap();
            let mu = random_mu(&g, &mut rng);
            let v = random_faces(&g, &mut rng, -1.0, 1.0);
            let mut st = Stress::new(&g);
            st.set_mu(&mu);
            let mut out = zeros(&g);
            let [o0, o1, o2] = &mut out;
            st.apply([&v[0], &v[1], &v[2]], [o0, o1, o2]);
            let mut phi = 0.0;
            for a in 0..dims {
                for c in 0..g.len() {
                    phi += st.tn[a][c] * st.tn[a][c] / (4.0 * mu[c]);
                }
            }
            for (p, &(a, b)) in PAIRS.iter().enumerate() {
                if b >= dims {
                    continue;
                }
                let e = st.ext[p];
                for (q, &t) in st.ts[p].iter().enumerate() {
                    let x = [q % e[0], (q / e[0]) % e[1], q / (e[0] * e[1])];
                    let mut w = 1.0;
                    for y in [a, b] {
                        if g.bc[y].is_wall() && (x[y] == 0 || x[y] == g.n[y]) {
                            w *= 0.5;
                        }
                    }
                    phi += w * t * t / (2.0 * st.mu_e[p][q]);
                }
            }
            let lhs = -dot3(&v, &out);
            assert!((lhs - 2.0 * phi).abs() <= 1e-13 * lhs, "{bc:?}: -<v,Vv> = {lhs}, 2 Phi = {}", 2.0 * phi);
        }
    }
}

/// The Jacobi diagonal equals `-(V e_f)_f` probed face by face.
#[test]
fn diagonal_matches_probing() {
    let mut rng = Rng(3);
    for (n, dims) in [([5, 4, 1], 2), ([3, 4, 3], 3)] {
        for bc in all_bcs(dims) {
            let g = Grid::new(n, 0.3, bc).unwrap();
            let mu = random_mu(&g, &mut rng);
            let mut st = Stress::new(&g);
            st.set_mu(&mu);
            let mut diag = vec![0.0; dims * g.len()];
            st.diagonal(&mut diag);
            for a in 0..dims {
                for c in 0..g.len() {
                    if g.is_wall_face(g.cell(c), a) {
                        continue;
                    }
                    let mut e = zeros(&g);
                    e[a][c] = 1.0;
                    let d = -v_of(&g, &mu, &e)[a][c];
                    let got = diag[a * g.len() + c];
                    assert!((d - got).abs() <= 1e-12 * d, "{bc:?} face {a} {c}: probed {d}, diagonal {got}");
                }
            }
        }
    }
}

#[test]
fn rigid_motion_has_no_stress() {
    let mut rng = Rng(5);
    // uniform velocity on a periodic box: exactly zero
    for n in [[8, 6, 1], [6, 5, 4]] {
        let g = Grid::new(n, 0.1, [Periodic; 3]).unwrap();
        let mu = random_mu(&g, &mut rng);
        let mut u = zeros(&g);
        for a in 0..g.dims() {
            u[a].fill(0.3 + a as f64);
        }
        let v = v_of(&g, &mu, &u);
        assert!(v.iter().flatten().all(|&x| x == 0.0));
    }
    // solid rotation u = Omega x (x - x0), checked two cells away from the periodic seams;
    // with variable mu the Laplacian form d_b(mu d_b u_a) would give (d_b mu)(d_b u_a) != 0
    for (n, om) in [([12, 10, 1], [0.0, 0.0, 2.0]), ([10, 9, 8], [0.7, -1.1, 2.0])] {
        let g = Grid::new(n, 0.1, [Periodic; 3]).unwrap();
        let mu = random_mu(&g, &mut rng);
        let x0 = [0.37, 0.41, 0.29];
        let mut u = zeros(&g);
        for c in 0..g.len() {
            let cc = g.cell(c);
            for a in 0..g.dims() {
                let mut x = g.centre(cc);
                x[a] -= 0.5 * g.h;
                let r = [x[0] - x0[0], x[1] - x0[1], x[2] - x0[2]];
                let cross = [om[1] * r[2] - om[2] * r[1], om[2] * r[0] - om[0] * r[2], om[0] * r[1] - om[1] * r[0]];
                u[a][c] = cross[a];
            }
        }
        let v = v_of(&g, &mu, &u);
        let scale = 0.1 * 2.0 / g.h; // max mu * |Omega| / h [N/m^3]
        let mut worst: f64 = 0.0;
        for a in 0..g.dims() {
            for c in 0..g.len() {
                let cc = g.cell(c);
                if (0..g.dims()).all(|x| cc[x] >= 2 && cc[x] + 2 < g.n[x]) {
                    worst = worst.max(v[a][c].abs() / scale);
                }
            }
        }
        // measured 3.4e-16 (2D) and 7.4e-16 (3D)
        println!("{:?}: rotation stress / (mu Omega / h) = {worst:.2e}", g.n);
        assert!(worst < 1e-13, "rotation stress {worst:e}");
    }
}

/// `amp prod_d sin(k_d x_d + ph_d)` and its derivatives.
#[derive(Clone, Copy)]
struct Sep {
    amp: f64,
    k: [f64; 3],
    ph: [f64; 3],
}
impl Sep {
    /// Derivative of order `o[d]` (0, 1 or 2) along each axis.
    fn d(&self, x: [f64; 3], o: [usize; 3]) -> f64 {
        let mut v = self.amp;
        for y in 0..3 {
            let t = self.k[y] * x[y] + self.ph[y];
            v *= match o[y] {
                0 => t.sin(),
                1 => self.k[y] * t.cos(),
                _ => -self.k[y] * self.k[y] * t.sin(),
            };
        }
        v
    }
}

/// Order of one derivative `e_b` (+ `e_c`).
fn ord(b: usize, c: Option<usize>) -> [usize; 3] {
    let mut o = [0; 3];
    o[b] += 1;
    if let Some(c) = c {
        o[c] += 1;
    }
    o
}

/// Max error of V relative to max |V| on the unknowns, for `mu = m0 + fm`, `u_a = fu[a]`,
/// on the unit box with `n` cells per moving axis.
fn v_error(n: usize, dims: usize, bc: [Boundary; 3], m0: f64, fm: Sep, fu: [Sep; 3]) -> f64 {
    let nn = [n, n, if dims == 2 { 1 } else { n }];
    let g = Grid::new(nn, 1.0 / n as f64, bc).unwrap();
    let mu: Vec<f64> = (0..g.len()).map(|c| m0 + fm.d(g.centre(g.cell(c)), [0; 3])).collect();
    let mut u = zeros(&g);
    let mut exact = zeros(&g);
    for c in 0..g.len() {
        let cc = g.cell(c);
        for a in 0..dims {
            if g.is_wall_face(cc, a) {
                continue;
            }
            let mut x = g.centre(cc);
            x[a] -= 0.5 * g.h;
            u[a][c] = fu[a].d(x, [0; 3]);
            // V_a = sum_b (d_b mu)(d_b u_a + d_a u_b) + mu (d_b d_b u_a + d_a d_b u_b)
            let m = m0 + fm.d(x, [0; 3]);
            let mut v = 0.0;
            for b in 0..dims {
                let strain = fu[a].d(x, ord(b, None)) + fu[b].d(x, ord(a, None));
                v += fm.d(x, ord(b, None)) * strain + m * (fu[a].d(x, ord(b, Some(b))) + fu[b].d(x, ord(a, Some(b))));
            }
            exact[a][c] = v;
        }
    }
    let vh = v_of(&g, &mu, &u);
    let err = (0..3).flat_map(|a| vh[a].iter().zip(&exact[a]).map(|(p, q)| (p - q).abs())).fold(0.0, f64::max);
    let scale = exact.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    err / scale
}

/// Fields for `bc`: along a periodic axis `k = 2 pi m`, along a wall axis `k = pi m` with
/// `sin` for the normal velocity and for no-slip tangential velocities (zero on the wall,
/// and so is their second normal derivative), `cos` for free-slip tangential velocities and
/// for `mu` (zero normal derivative).
fn fields(bc: [Boundary; 3], dims: usize) -> (Sep, [Sep; 3]) {
    let pick = |a: Option<usize>, m: [f64; 3], ph: [f64; 3], amp: f64| {
        let mut s = Sep { amp, k: [0.0; 3], ph: [PI / 2.0; 3] };
        for y in 0..dims {
            match bc[y] {
                Periodic => {
                    s.k[y] = 2.0 * PI * m[y];
                    s.ph[y] = ph[y];
                }
                FreeSlip | NoSlip => {
                    s.k[y] = PI * m[y];
                    let zero_on_wall = a == Some(y) || (a.is_some() && bc[y] == NoSlip);
                    s.ph[y] = if zero_on_wall { 0.0 } else { PI / 2.0 };
                }
            }
        }
        s
    };
    let fm = pick(None, [1.0, 1.0, 1.0], [0.3, 1.1, 0.7], 0.6);
    let fu = [
        pick(Some(0), [1.0, 2.0, 1.0], [0.2, 0.9, 1.4], 1.0),
        pick(Some(1), [2.0, 1.0, 1.0], [1.3, 0.4, 0.1], 0.8),
        pick(Some(2), [1.0, 1.0, 2.0], [0.5, 2.1, 0.8], if dims == 3 { 0.7 } else { 0.0 }),
    ];
    (fm, fu)
}

#[test]
fn stress_divergence_is_second_order() {
    // measured relative max errors and orders:
    // 2D periodic            5.3e-2, 1.4e-2, 3.5e-3: 1.95, 1.99
    // 2D free slip / no slip 1.1e-2, 2.8e-3, 7.1e-4: 1.96, 2.00
    // 3D periodic            1.8e-1, 5.0e-2, 1.3e-2: 1.87, 1.96
    // 3D periodic / no slip / free slip 1.5e-1, 4.1e-2, 1.1e-2: 1.90, 1.92
    // accepted: every order > 1.8, the finest > 1.9
    let cases: [(usize, [Boundary; 3], [usize; 3]); 4] = [
        (2, [Periodic; 3], [16, 32, 64]),
        (2, [FreeSlip, NoSlip, Periodic], [16, 32, 64]),
        (3, [Periodic; 3], [8, 16, 32]),
        (3, [Periodic, NoSlip, FreeSlip], [8, 16, 32]),
    ];
    for (dims, bc, ns) in cases {
        let (fm, fu) = fields(bc, dims);
        let e: Vec<f64> = ns.iter().map(|&n| v_error(n, dims, bc, 1.0, fm, fu)).collect();
        let orders: Vec<f64> = e.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        println!("{dims}D {bc:?}: relative max errors {e:.3?}, orders {orders:.3?}");
        assert!(orders.iter().all(|&o| o > 1.8) && orders[1] > 1.9, "{dims}D {bc:?}: orders {orders:?}");
    }
}

/// Backward Euler factor of a periodic shear wave with constant mu.
#[test]
fn shear_wave_decays_by_the_discrete_backward_euler_factor() {
    for (n, dims, a, b) in [([32, 32, 1], 2, 0, 1), ([8, 16, 24], 3, 1, 2)] {
        let g = Grid::new(n, 1.0 / n[b] as f64, [Periodic; 3]).unwrap();
        let (mu0, rho0, dt, tol) = (1e-3, 1.0, 10.0, 1e-12);
        let l = g.extent()[b];
        let mut u = zeros(&g);
        for c in 0..g.len() {
            u[a][c] = (2.0 * PI * g.centre(g.cell(c))[b] / l).sin();
        }
        let lambda = 4.0 / (g.h * g.h) * (PI * g.h / l).sin().powi(2);
        let factor = 1.0 / (1.0 + dt * mu0 / rho0 * lambda);
        let rhs = [0, 1, 2].map(|x| u[x].iter().map(|v| rho0 / dt * v).collect::<Vec<f64>>());
        let rho = [0, 1, 2].map(|_| vec![rho0; g.len()]);
        let expected = [0, 1, 2].map(|x| u[x].iter().map(|v| factor * v).collect::<Vec<f64>>());
        let mut s = ViscousSolver::new(&g);
        let st = s.solve(&vec![mu0; g.len()], &rho, dt, &rhs, &mut u, tol, 200).unwrap();
        let err = (0..dims).flat_map(|x| u[x].iter().zip(&expected[x]).map(|(p, q)| (p - q).abs())).fold(0.0, f64::max);
        // measured: 1 iteration (an eigenvector of the Jacobi-scaled operator), error 5.0e-15 (2D), 7.1e-15 (3D)
        println!(
            "{dims}D shear wave: factor {factor:.6}, {} iterations, residual {:.1e}, error {err:.1e}",
            st.iterations, st.residual
        );
        assert!(err <= 10.0 * tol, "{dims}D: error {err:e}");
    }
}

/// Plane Poiseuille flow between no-slip walls (y), periodic in x (and z): the steady state
/// of the discrete operator is the exact parabola plus the offset `G h^2 / (8 mu)` of the
/// ghost `-interior` (its parabola takes `u(-h/2) = -u(h/2)`).
#[test]
fn poiseuille_steady_state_is_reproduced() {
    for n in [[4, 32, 1], [4, 24, 3]] {
        let bc = [Periodic, NoSlip, Periodic];
        let g = Grid::new(n, 0.01, bc).unwrap();
        let (mu0, rho0, dt, force) = (0.5, 2.0, 1e-2, 3.0);
        let l = g.extent()[1];
        let profile = |y: f64| force / (2.0 * mu0) * y * (l - y) + force * g.h * g.h / (8.0 * mu0);
        let steady: Vec<f64> = (0..g.len()).map(|c| profile(g.centre(g.cell(c))[1])).collect();
        let mut rhs = zeros(&g);
        for c in 0..g.len() {
            rhs[0][c] = rho0 / dt * steady[c] + force;
        }
        let rho = [0, 1, 2].map(|_| vec![rho0; g.len()]);
        let mut u = zeros(&g);
        let mut s = ViscousSolver::new(&g);
        let st = s.solve(&vec![mu0; g.len()], &rho, dt, &rhs, &mut u, 1e-14, 500).unwrap();
        let umax = steady.iter().fold(0.0f64, |m, x| m.max(*x));
        let err = u[0].iter().zip(&steady).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max) / umax;
        let others = u[1].iter().chain(&u[2]).fold(0.0f64, |m, x| m.max(x.abs()));
        // measured relative error 3.6e-16 (2D, 16 iterations), 1.3e-15 (3D, 12 iterations)
        println!("Poiseuille {n:?}: {} iterations, relative error {err:.1e}", st.iterations);
        assert!(err < 1e-10 && others < 1e-12, "error {err:e}, cross velocity {others:e}");
    }
}

/// A sphere (3D) or circle (2D) of fluid 1 in fluid 2: cell mu, face rho (mean of the two
/// cells), and a right-hand side from a velocity `w` along the last axis inside.
fn drop_case(
    g: &Grid,
    centre: [f64; 3],
    r: f64,
    rho12: [f64; 2],
    mu12: [f64; 2],
    dt: f64,
    w: f64,
) -> (Vec<f64>, [Vec<f64>; 3], [Vec<f64>; 3]) {
    let inside = |c: usize| {
        let x = g.centre(g.cell(c));
        (0..g.dims()).map(|a| (x[a] - centre[a]).powi(2)).sum::<f64>() < r * r
    };
    let rho_c: Vec<f64> = (0..g.len()).map(|c| if inside(c) { rho12[0] } else { rho12[1] }).collect();
    let mu: Vec<f64> = (0..g.len()).map(|c| if inside(c) { mu12[0] } else { mu12[1] }).collect();
    let mut rho = [0, 1, 2].map(|_| vec![rho12[1]; g.len()]);
    let mut rhs = zeros(g);
    let up = g.dims() - 1;
    for a in 0..g.dims() {
        for c in 0..g.len() {
            let lo = g.neighbour(c, a, -1).unwrap_or(c);
            rho[a][c] = 0.5 * (rho_c[c] + rho_c[lo]);
            if a == up && inside(c) && inside(lo) && !g.is_wall_face(g.cell(c), a) {
                rhs[a][c] = rho[a][c] / dt * w;
            }
        }
    }
    (mu, rho, rhs)
}

fn timed_solves(
    g: &Grid,
    mu: &[f64],
    rho: &[Vec<f64>; 3],
    dt: f64,
    rhs: &[Vec<f64>; 3],
    tol: f64,
) -> (ViscousStats, f64) {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| {
        let mut s = ViscousSolver::new(g);
        let mut u = zeros(g);
        let t = std::time::Instant::now();
        let st = s.solve(mu, rho, dt, rhs, &mut u, tol, 1000).unwrap();
        (st, t.elapsed().as_secs_f64())
    })
}

/// Iterations and time for the 3D production case (2 threads; a measurement, printed).
/// Ignored by default (18.6 s per solve measured on a 2-core machine shared with other builds): run with
/// `--ignored`.
#[test]
#[ignore]
fn iterations_on_the_3d_production_grid() {
    // 3D: 64 x 64 x 128, sphere of diameter 0.61 cm = 8 cells, mu 0.118 / 0.001 Pa s,
    // rho 875.5 / 1 kg/m^3, dt = 1e-3 s, drop moving at 0.1 m/s along z, no-slip box
    let h = 0.0061 / 8.0;
    let g = Grid::new([64, 64, 128], h, [NoSlip; 3]).unwrap();
    let (mu, rho, rhs) =
        drop_case(&g, [32.0 * h, 32.0 * h, 40.0 * h], 4.0 * h, [875.5, 1.0], [0.118, 0.001], 1e-3, 0.1);
    let (st, t) = timed_solves(&g, &mu, &rho, 1e-3, &rhs, 1e-8);
    println!(
        "3D 64x64x128: {} iterations, residual {:.1e} m/s, {t:.2} s per solve (2 threads)",
        st.iterations, st.residual
    );
    // measured 60 iterations; bound = measured + 50 %
    assert!(st.iterations <= 90, "3D: {} iterations", st.iterations);
}

/// Iterations and time for the 2D production case (2 threads; a measurement, printed).
#[test]
fn iterations_on_the_2d_production_grid() {
    // 2D: Hysing et al. (2009) test 1, 160 x 320 on [0,1] x [0,2], h = 1/160, bubble radius
    // 0.25 at (0.5, 0.5), rho 100 / 1000, mu 1 / 10, dt = 2e-3; free slip x, no slip y
    let g = Grid::new([160, 320, 1], 1.0 / 160.0, [FreeSlip, NoSlip, Periodic]).unwrap();
    let (mu, rho, rhs) = drop_case(&g, [0.5, 0.5, 0.0], 0.25, [100.0, 1000.0], [1.0, 10.0], 2e-3, 0.1);
    let (st, t) = timed_solves(&g, &mu, &rho, 2e-3, &rhs, 1e-8);
    println!(
        "2D 160x320: {} iterations, residual {:.1e} m/s, {t:.3} s per solve (2 threads)",
        st.iterations, st.residual
    );
    // measured 24 iterations; bound = measured + 50 %
    assert!(st.iterations <= 36, "2D: {} iterations", st.iterations);
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let g = Grid::new([24, 20, 16], 0.01, [Periodic, NoSlip, FreeSlip]).unwrap();
    let mut rng = Rng(19);
    let mu = random_mu(&g, &mut rng);
    let rho = random_faces(&g, &mut rng, 1.0, 1000.0);
    let rhs = random_faces(&g, &mut rng, -1.0, 1.0);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut u = zeros(&g);
            let st = ViscousSolver::new(&g).solve(&mu, &rho, 1e-3, &rhs, &mut u, 1e-13, 500).unwrap();
            (st, u, v_of(&g, &mu, &rhs))
        })
    };
    let (s1, u1, v1) = run(1);
    let (s2, u2, v2) = run(2);
    assert!(s1.iterations > 5, "too easy a solve to test reductions: {} iterations", s1.iterations);
    assert_eq!(s1.iterations, s2.iterations);
    assert_eq!(s1.residual.to_bits(), s2.residual.to_bits());
    let bits = |f: &[Vec<f64>; 3]| f.iter().flatten().map(|x| x.to_bits()).collect::<Vec<u64>>();
    assert_eq!(bits(&u1), bits(&u2));
    assert_eq!(bits(&v1), bits(&v2));
}

#[test]
fn bad_input_is_refused() {
    let g = Grid::new([6, 5, 1], 0.1, [Periodic, NoSlip, Periodic]).unwrap();
    let n = g.len();
    let mu = vec![1e-3; n];
    let rho = [0, 1, 2].map(|_| vec![1.0; n]);
    let rhs = [0, 1, 2].map(|_| vec![0.5; n]);
    let err = |r: Result<ViscousStats, SchemeError>, what: &str| match r {
        Err(SchemeError::Setup(m)) => assert!(m.contains(what), "message `{m}` should name `{what}`"),
        other => panic!("expected a setup error naming {what}, got {other:?}"),
    };
    let mut s = ViscousSolver::new(&g);
    let mut u = zeros(&g);
    err(s.solve(&mu[1..], &rho, 0.1, &rhs, &mut u, 1e-10, 100), "mu");
    err(s.solve(&vec![-1.0; n], &rho, 0.1, &rhs, &mut u, 1e-10, 100), "mu[0]");
    err(s.solve(&vec![f64::NAN; n], &rho, 0.1, &rhs, &mut u, 1e-10, 100), "mu[0]");
    let mut bad = rho.clone();
    bad[1][7] = 0.0;
    err(s.solve(&mu, &bad, 0.1, &rhs, &mut u, 1e-10, 100), "rho[1][7]");
    bad[1].pop();
    err(s.solve(&mu, &bad, 0.1, &rhs, &mut u, 1e-10, 100), "rho[1]");
    let mut bad = rhs.clone();
    bad[0][3] = f64::INFINITY;
    err(s.solve(&mu, &rho, 0.1, &bad, &mut u, 1e-10, 100), "rhs[0][3]");
    err(s.solve(&mu, &rho, 0.0, &rhs, &mut u, 1e-10, 100), "dt");
    err(s.solve(&mu, &rho, 0.1, &rhs, &mut u, f64::NAN, 100), "tol");
    let mut bad_u = zeros(&g);
    bad_u[1][9] = f64::NAN;
    err(s.solve(&mu, &rho, 0.1, &rhs, &mut bad_u, 1e-10, 100), "u[1][9]");
    err(s.solve(&vec![10.0; n], &rho, 10.0, &rhs, &mut u, 1e-15, 1), "no convergence");
    // a wall face with rho = 0 is not an unknown: accepted
    let mut wall = rho.clone();
    wall[1][0] = 0.0;
    assert!(s.solve(&mu, &wall, 0.1, &rhs, &mut u, 1e-12, 100).is_ok());
    let mut out = zeros(&g);
    out[2].pop();
    assert!(matches!(stress_divergence(&g, &mu, &u, &mut out), Err(SchemeError::Setup(m)) if m.contains("out[2]")));
    let mut out = zeros(&g);
    assert!(matches!(stress_divergence(&g, &mu[..3], &u, &mut out), Err(SchemeError::Setup(m)) if m.contains("mu")));
}
