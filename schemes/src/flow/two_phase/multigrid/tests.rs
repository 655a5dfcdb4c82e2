//! The tests of [`super`] (`multigrid.rs`).

use super::*;
use crate::flow::ns2d::pressure::{FftTridiagonal, PressureSolver};
use faer::prelude::*;
use faer::sparse::{SparseColMat, Triplet};
use std::time::Instant;

const P: Boundary = Boundary::Periodic;
const W: Boundary = Boundary::FreeSlip;

/// Deterministic pseudo-random numbers in [-1, 1).
fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn random_zero_mean(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    let mut v: Vec<f64> = (0..n).map(|_| lcg(&mut s)).collect();
    let m = v.iter().sum::<f64>() / n as f64;
    v.iter_mut().for_each(|x| *x -= m);
    v
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// `beta = 1 / rho` with `rho = ratio` outside and 1 inside a ball of radius 0.2 L_x
/// centred at (0.45, 0.55, 0.5) of the extent, sampled at each face centre (sharp jumps).
fn bubble(g: &Grid, ratio: f64) -> [Vec<f64>; 3] {
    let ext = g.extent();
    let centre = [0.45 * ext[0], 0.55 * ext[1], 0.5 * ext[2]];
    let radius = 0.2 * ext[0];
    std::array::from_fn(|a| {
        (0..g.len())
            .map(|c| {
                let mut x = g.centre(g.cell(c));
                x[a] -= 0.5 * g.h;
                let r2: f64 = (0..g.dims()).map(|t| (x[t] - centre[t]).powi(2)).sum();
                if r2 < radius * radius {
                    1.0
                } else {
                    1.0 / ratio
                }
            })
            .collect()
    })
}

/// Zero-mean solution of `L p = rhs` by faer's sparse LU of `-L` assembled face by face
/// from the grid, cell 0 pinned.
fn direct(g: &Grid, beta: &[Vec<f64>; 3], rhs: &[f64]) -> Vec<f64> {
    let n = g.len();
    let w = 1.0 / (g.h * g.h);
    let mut trip = Vec::new();
    let mut add = |i: usize, j: usize, v: f64| {
        if i > 0 && j > 0 {
            trip.push(Triplet::new(i - 1, j - 1, v));
        }
    };
    for c in 0..n {
        for a in 0..g.dims() {
            if g.is_wall_face(g.cell(c), a) {
                continue;
            }
            let m = g.neighbour(c, a, -1).unwrap();
            let k = beta[a][c] * w;
            add(c, c, k);
            add(m, m, k);
            add(c, m, -k);
            add(m, c, -k);
        }
    }
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n - 1, n - 1, &trip).unwrap();
    let lu = a.sp_lu().unwrap();
    let mut x = Mat::<f64>::from_fn(n - 1, 1, |i, _| -rhs[i + 1]);
    lu.solve_in_place(x.as_mut());
    let mut p: Vec<f64> = std::iter::once(0.0).chain((0..n - 1).map(|i| x[(i, 0)])).collect();
    let m = p.iter().sum::<f64>() / n as f64;
    p.iter_mut().for_each(|v| *v -= m);
    p
}

/// Solves with relative tolerance `rel` of max |rhs| from p = 0.
fn solve_rel(s: &mut VariablePoisson, rhs: &[f64], rel: f64) -> (Vec<f64>, PoissonStats) {
    let mut p = vec![0.0; rhs.len()];
    let tol = rel * rhs.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let st = s.solve(rhs, &mut p, tol, 500).unwrap();
    (p, st)
}

#[test]
fn hierarchy_halves_even_counts_and_stops_at_odd_or_two() {
    let g = Grid::new([40, 80, 1], 0.1, [P, W, P]).unwrap();
    let s = VariablePoisson::new(&g).unwrap();
    assert_eq!(s.level_counts(), vec![[40, 80, 1], [20, 40, 1], [10, 20, 1], [5, 10, 1]]);
    let g = Grid::new([64, 64, 128], 0.1, [P, P, W]).unwrap();
    let s = VariablePoisson::new(&g).unwrap();
    assert_eq!(s.level_counts().last(), Some(&[2, 2, 4]));
    assert_eq!(s.level_counts().len(), 6);
    let g = Grid::new([15, 16, 1], 0.1, [P, W, P]).unwrap();
    assert_eq!(VariablePoisson::new(&g).unwrap().level_counts().len(), 1);
}

/// Constant coefficients, x periodic, y walls: the FFT + tridiagonal direct solver.
#[test]
fn matches_fft_tridiagonal_for_constant_coefficients() {
    let (nx, ny, h) = (48, 32, 0.07);
    let g = Grid::new([nx, ny, 1], h, [P, W, P]).unwrap();
    let rhs = random_zero_mean(g.len(), 3);
    let mut s = VariablePoisson::new(&g).unwrap();
    let (p, st) = solve_rel(&mut s, &rhs, 1e-13);
    let mut fft = FftTridiagonal::new(nx, ny, h, h).unwrap();
    let rhs_t: Vec<f64> = (0..nx * ny).map(|m| rhs[m / ny + nx * (m % ny)]).collect();
    let mut q_t = vec![0.0; nx * ny];
    fft.solve(&rhs_t, &mut q_t).unwrap();
    let q: Vec<f64> = (0..nx * ny).map(|c| q_t[(c % nx) * ny + c / nx]).collect();
    let scale = q.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    let err = max_abs_diff(&p, &q) / scale;
    println!("fft comparison: {} iterations, relative max difference {err:.2e}", st.iterations);
    // measured 1.6e-15
    assert!(err < 1e-12, "relative difference {err:e}");
}

/// Density ratio 1000 (sharp jumps): faer's sparse LU, every boundary combination, 2D and 3D,
/// including a coarsest level too large for the dense factorisation (sweeps).
#[test]
fn matches_sparse_direct_solve_at_ratio_1000() {
    let cases = [
        ([16, 16, 1], [P, P, P]),
        ([16, 16, 1], [P, W, P]),
        ([16, 32, 1], [W, W, P]),
        ([8, 8, 8], [P, W, W]),
        ([70, 70, 1], [W, P, P]),
    ];
    for (k, (n, bc)) in cases.into_iter().enumerate() {
        let g = Grid::new(n, 0.05, bc).unwrap();
        let beta = bubble(&g, 1000.0);
        let rhs = random_zero_mean(g.len(), 11 + k as u64);
        let mut s = VariablePoisson::new(&g).unwrap();
        s.set_coefficients(&beta).unwrap();
        let (p, st) = solve_rel(&mut s, &rhs, 1e-10);
        let q = direct(&g, &beta, &rhs);
        let scale = q.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        let err = max_abs_diff(&p, &q) / scale;
        println!("{n:?} {bc:?}: {} iterations, relative max difference {err:.2e}", st.iterations);
        // measured <= 1.9e-11 (wall/wall 16 x 32: 1.5e-11; 70 x 70 with sweeps: 1.9e-11)
        assert!(err < 1e-9, "{n:?} {bc:?}: relative difference {err:e}");
    }
}

/// `<q, L p> = <L q, p>` and `L 1 = 0` to round-off for random coefficients.
#[test]
fn apply_is_symmetric_and_annihilates_constants() {
    for (k, (n, bc)) in [([6, 4, 5], [P, W, W]), ([5, 6, 1], [W, P, P]), ([4, 4, 4], [P, P, P])].into_iter().enumerate()
    {
        let g = Grid::new(n, 0.3, bc).unwrap();
        let mut seed = 5 + k as u64;
        let beta: [Vec<f64>; 3] =
            std::array::from_fn(|_| (0..g.len()).map(|_| 10f64.powf(-3.0 * (0.5 + 0.5 * lcg(&mut seed)))).collect());
        let mut s = VariablePoisson::new(&g).unwrap();
        s.set_coefficients(&beta).unwrap();
        let p = random_zero_mean(g.len(), 21);
        let q = random_zero_mean(g.len(), 22);
        let (mut lp, mut lq) = (vec![0.0; g.len()], vec![0.0; g.len()]);
        s.apply(&p, &mut lp);
        s.apply(&q, &mut lq);
        let a: f64 = q.iter().zip(&lp).map(|(x, y)| x * y).sum();
        let b: f64 = lq.iter().zip(&p).map(|(x, y)| x * y).sum();
        let rel = (a - b).abs() / a.abs();
        s.apply(&vec![1.0; g.len()], &mut lp);
        let ones = lp.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        println!("{n:?}: symmetry {rel:.2e}, |L 1| {ones:.2e}");
        // measured <= 4e-16 and 0
        assert!(rel < 1e-13, "{n:?}: <q,Lp> = {a}, <Lq,p> = {b}");
        assert!(ones < 1e-12, "{n:?}: |L 1| = {ones:e}");
    }
}

/// Iterations to 1e-10 relative, density ratio 1 and 1000, per grid; also the time per cell.
fn iteration_counts(sizes: &[[usize; 3]], ratio: f64, avg: CoarseAverage) -> Vec<usize> {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| {
        sizes
            .iter()
            .map(|&n| {
                let g = Grid::new(n, 1.0 / n[0] as f64, [P, W, if n[2] == 1 { P } else { W }]).unwrap();
                let mut s = VariablePoisson::with_average(&g, avg).unwrap();
                s.set_coefficients(&bubble(&g, ratio)).unwrap();
                let rhs = random_zero_mean(g.len(), 7);
                let t = Instant::now();
                let (_, st) = solve_rel(&mut s, &rhs, 1e-10);
                let dt = t.elapsed().as_secs_f64();
                println!(
                    "{n:?} ratio {ratio} {avg:?}: {} iterations, {:.3} s, {:.2e} cells/s (2 threads)",
                    st.iterations,
                    dt,
                    g.len() as f64 / dt
                );
                st.iterations
            })
            .collect()
    })
}

/// The iteration count to a fixed relative tolerance stays bounded under refinement.
#[test]
fn iterations_stay_bounded_under_refinement() {
    let two = [[32, 32, 1], [64, 64, 1], [128, 128, 1], [256, 256, 1]];
    let three = [[16, 16, 16], [32, 32, 32], [64, 64, 64]];
    for ratio in [1.0, 1000.0] {
        for sizes in [&two[..], &three[..]] {
            let its = iteration_counts(sizes, ratio, CoarseAverage::Arithmetic);
            let (first, last) = (its[0], *its.last().unwrap());
            // measured: ratio 1: 8, 8, 8, 8 and 8, 8, 8; ratio 1000: 12, 13, 14, 15 and 13, 15, 17
            assert!(last <= first + 6 && last <= 25, "ratio {ratio}: iterations {its:?}");
        }
    }
}

/// With jumps of 1000 the arithmetic coarse coefficients need fewer iterations than the
/// harmonic-along-normal ones.
#[test]
fn arithmetic_average_beats_harmonic_at_ratio_1000() {
    let sizes = [[128, 128, 1], [32, 32, 32]];
    let a = iteration_counts(&sizes, 1000.0, CoarseAverage::Arithmetic);
    let h = iteration_counts(&sizes, 1000.0, CoarseAverage::HarmonicNormal);
    // measured: arithmetic 14, 15; harmonic 35, 50
    for k in 0..sizes.len() {
        assert!(2 * a[k] < h[k], "{:?}: arithmetic {} vs harmonic {}", sizes[k], a[k], h[k]);
    }
}

/// One solve on 64 x 64 x 128 with a sphere of density ratio 875 (a measurement).
#[test]
fn time_one_solve_64x64x128_ratio_875() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    pool.install(|| {
        let g = Grid::new([64, 64, 128], 1.0 / 64.0, [P, P, W]).unwrap();
        let t = Instant::now();
        let mut s = VariablePoisson::new(&g).unwrap();
        s.set_coefficients(&bubble(&g, 875.0)).unwrap();
        let setup = t.elapsed().as_secs_f64();
        let rhs = random_zero_mean(g.len(), 9);
        let t = Instant::now();
        let (_, st) = solve_rel(&mut s, &rhs, 1e-10);
        let dt = t.elapsed().as_secs_f64();
        println!(
            "64x64x128 ratio 875: setup {setup:.3} s, solve {dt:.3} s, {} iterations, {:.2e} cells/s (2 threads)",
            st.iterations,
            g.len() as f64 / dt
        );
        assert!(st.residual <= 1e-10 * rhs.iter().fold(0.0, |m: f64, v| m.max(v.abs())));
    });
}

/// The same bits with 1 and 2 rayon threads.
#[test]
fn bitwise_identical_for_one_and_two_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let g = Grid::new([32, 16, 24], 0.1, [P, W, W]).unwrap();
            let mut s = VariablePoisson::new(&g).unwrap();
            s.set_coefficients(&bubble(&g, 1000.0)).unwrap();
            let rhs: Vec<f64> = random_zero_mean(g.len(), 4).iter().map(|v| v + 0.3).collect();
            let mut p = vec![0.0; g.len()];
            let st = s.solve(&rhs, &mut p, 1e-9, 200).unwrap();
            (p.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), st.iterations, st.residual.to_bits())
        })
    };
    assert_eq!(run(1), run(2));
}

/// A warm start from the solution takes no iteration; a constant added to `rhs` is removed
/// and reported.
#[test]
fn warm_start_and_mean_removal() {
    let g = Grid::new([32, 32, 1], 0.1, [W, W, P]).unwrap();
    let mut s = VariablePoisson::new(&g).unwrap();
    s.set_coefficients(&bubble(&g, 1000.0)).unwrap();
    let rhs = random_zero_mean(g.len(), 8);
    let (p, st) = solve_rel(&mut s, &rhs, 1e-10);
    assert!(st.iterations > 0 && st.rhs_mean.abs() < 1e-15);
    let mut q = p.clone();
    let st2 = s.solve(&rhs, &mut q, st.residual * 1.0001, 100).unwrap();
    assert_eq!(st2.iterations, 0);
    let shifted: Vec<f64> = rhs.iter().map(|v| v + 2.5).collect();
    let mut q = vec![1.0; g.len()];
    let st3 = s.solve(&shifted, &mut q, 1e-10, 100).unwrap();
    assert!((st3.rhs_mean - 2.5).abs() < 1e-14, "removed mean {}", st3.rhs_mean);
    let err = max_abs_diff(&p, &q) / p.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
    println!("shifted rhs, p0 = 1: relative difference {err:.2e}, mean {:.2e}", mean(&q));
    // measured 3.0e-14 and 3.0e-16
    assert!(err < 1e-8 && mean(&q).abs() < 1e-12, "difference {err:e}, mean {}", mean(&q));
}

#[test]
fn bad_input_is_refused_and_non_convergence_is_an_error() {
    let g = Grid::new([8, 8, 1], 0.1, [P, W, P]).unwrap();
    let mut s = VariablePoisson::new(&g).unwrap();
    let ok = || -> [Vec<f64>; 3] { std::array::from_fn(|_| vec![1.0; 64]) };
    let mut b = ok();
    b[1].pop();
    assert!(s.set_coefficients(&b).is_err());
    for bad in [f64::NAN, -1.0, 0.0, f64::INFINITY] {
        let mut b = ok();
        b[0][9] = bad;
        let e = s.set_coefficients(&b).unwrap_err().to_string();
        assert!(e.contains("beta[0]"), "{e}");
    }
    // wall faces (low y face of row j = 0) and beta[2] in 2D are ignored
    let mut b = ok();
    b[1][3] = f64::NAN;
    b[2] = vec![];
    assert!(s.set_coefficients(&b).is_ok());
    let rhs = random_zero_mean(64, 1);
    let mut p = vec![0.0; 64];
    assert!(s.solve(&rhs[..63], &mut p, 1e-10, 10).is_err());
    assert!(s.solve(&rhs, &mut p[..63], 1e-10, 10).is_err());
    let mut nan = rhs.clone();
    nan[5] = f64::NAN;
    assert!(s.solve(&nan, &mut p, 1e-10, 10).is_err());
    assert!(s.solve(&rhs, &mut p, -1.0, 10).is_err());
    let mut p = vec![f64::NAN; 64];
    assert!(s.solve(&rhs, &mut p, 1e-10, 10).is_err());
    let mut p = vec![0.0; 64];
    let e = s.solve(&rhs, &mut p, 0.0, 3).unwrap_err().to_string();
    assert!(e.contains("3 iterations") && e.contains("residual"), "{e}");
    let g3 = Grid::new([8, 8, 8], 0.1, [P, W, W]).unwrap();
    let mut s3 = VariablePoisson::new(&g3).unwrap();
    let mut b: [Vec<f64>; 3] = std::array::from_fn(|_| vec![1.0; 512]);
    b[2][100] = -2.0;
    assert!(s3.set_coefficients(&b).unwrap_err().to_string().contains("beta[2]"));
}
