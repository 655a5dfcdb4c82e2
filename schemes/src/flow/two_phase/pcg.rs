//! Preconditioned conjugate gradients (Hestenes & Stiefel 1952, J. Res. Nat. Bur. Standards 49,
//! 409–436; the preconditioned form as in Saad 2003, Iterative Methods for Sparse Linear
//! Systems, Alg. 9.1) for the two-phase solver's systems: the viscous step (diagonal
//! preconditioner, [`super::viscosity`]) and the pressure Poisson equation (one multigrid
//! V-cycle, [`super::multigrid`]).
//!
//! For `A x = b` with `A` symmetric and definite (positive or negative: the signs cancel in
//! `alpha` and `beta`) and a preconditioner `M` of the same sign:
//!
//! ```text
//! r = b - A x,  z = M r,  d = z
//! repeat:  q = A d,  alpha = (r . z) / (d . q),  x += alpha d,  r -= alpha q
//!          stop test on r;  z = M r,  beta = (r . z)_new / (r . z),  d = z + beta d
//! ```
//!
//! The stop test is `max |r_i| s_i <= tol` (`s` the operator's scale, 1 without one). When the
//! recurrence residual meets it, the true residual `b - A x` is computed anew (after the
//! operator's projection of `x`, the removal of the mean for the singular Poisson operator) and
//! CG restarts from it if it does not.
//!
//! Threads: every inner product sums fixed chunks of [`CHUNK`] values, each in order, then the
//! chunks in order, so the result is the same bits whatever the rayon thread count.

use rayon::prelude::*;

/// Values per chunk of the inner products (fixed, so sums do not depend on the thread count).
pub const CHUNK: usize = 4096;

/// `sum a_i b_i` over fixed chunks added in order.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let parts: Vec<f64> =
        a.par_chunks(CHUNK).zip(b.par_chunks(CHUNK)).map(|(x, y)| x.iter().zip(y).map(|(u, v)| u * v).sum()).collect();
    parts.iter().sum()
}

/// A system for [`solve`]: the operator, its preconditioner and its stop test's scale.
pub trait System {
    /// `q = A p`.
    fn apply(&mut self, p: &[f64], q: &mut [f64]);

    /// `z = M r`.
    fn precondition(&mut self, r: &[f64], z: &mut [f64]);

    /// `q = A p` and `p . q` (as [`dot`] sums it); a system may fuse the two passes.
    fn apply_dot(&mut self, p: &[f64], q: &mut [f64]) -> f64 {
        self.apply(p, q);
        dot(p, q)
    }

    /// `z = M r` and `r . z` (as [`dot`] sums it); a system may fuse the two passes.
    fn precondition_dot(&mut self, r: &[f64], z: &mut [f64]) -> f64 {
        self.precondition(r, z);
        dot(r, z)
    }

    /// The scale `s` of the stop test `max |r_i| s_i` (none: `max |r_i|`).
    fn scale(&self) -> Option<&[f64]> {
        None
    }

    /// Remove from `x` what `A` does not see (the mean, for a singular operator); none by
    /// default.
    fn project(&self, _x: &mut [f64]) {}
}

/// The work arrays of a solve of `len` unknowns.
#[derive(Clone, Debug, Default)]
pub struct Work {
    r: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    q: Vec<f64>,
}

impl Work {
    pub fn new(len: usize) -> Self {
        Work { r: vec![0.0; len], z: vec![0.0; len], d: vec![0.0; len], q: vec![0.0; len] }
    }
}

/// What a solve did: the iterations (operator applications after a residual) and the final
/// stop-test residual.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stats {
    pub iterations: usize,
    pub residual: f64,
}

/// Why a solve stopped without meeting its tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Failure {
    /// `max_iter` iterations did not reach it.
    NoConvergence(Stats),
    /// `alpha` came out zero, negative or not finite (an operator that is not definite).
    Breakdown(Stats),
}

/// `max |r_i| s_i` (max is exact in any order).
fn measure(r: &[f64], s: Option<&[f64]>) -> f64 {
    match s {
        Some(s) => r.par_iter().zip(s.par_iter()).map(|(&r, &s)| (r * s).abs()).reduce(|| 0.0, f64::max),
        None => r.par_chunks(CHUNK).map(|x| x.iter().fold(0.0, |m: f64, v| m.max(v.abs()))).reduce(|| 0.0, f64::max),
    }
}

/// Solve `A x = b` from the initial guess `x` until the stop-test residual is at most `tol`,
/// in at most `max_iter` iterations (module doc).
pub fn solve<S: System>(
    sys: &mut S,
    b: &[f64],
    x: &mut [f64],
    tol: f64,
    max_iter: usize,
    w: &mut Work,
) -> Result<Stats, Failure> {
    let Work { r, z, d, q } = w;
    let mut iterations = 0;
    loop {
        // the true residual
        sys.project(x);
        sys.apply(x, q);
        r.par_iter_mut().zip(b.par_iter()).zip(q.par_iter()).for_each(|((r, &b), &q)| *r = b - q);
        let res = measure(r, sys.scale());
        let stats = Stats { iterations, residual: res };
        if res <= tol {
            return Ok(stats);
        }
        if iterations >= max_iter {
            return Err(Failure::NoConvergence(stats));
        }
        let mut rz = sys.precondition_dot(r, z);
        d.copy_from_slice(z);
        while iterations < max_iter {
            let dq = sys.apply_dot(d, q);
            let alpha = rz / dq;
            if !(alpha.is_finite() && alpha > 0.0) {
                return Err(Failure::Breakdown(Stats { iterations, residual: measure(r, sys.scale()) }));
            }
            step(x, r, d, q, alpha);
            iterations += 1;
            if measure(r, sys.scale()) <= tol {
                break;
            }
            let rz_new = sys.precondition_dot(r, z);
            let beta = rz_new / rz;
            rz = rz_new;
            d.par_iter_mut().zip(z.par_iter()).for_each(|(d, &z)| *d = z + beta * *d);
        }
    }
}

/// `x += alpha d`, `r -= alpha q`.
fn step(x: &mut [f64], r: &mut [f64], d: &[f64], q: &[f64], alpha: f64) {
    x.par_chunks_mut(CHUNK).zip(r.par_chunks_mut(CHUNK)).zip(d.par_chunks(CHUNK)).zip(q.par_chunks(CHUNK)).for_each(
        |(((x, r), d), q)| {
            for i in 0..x.len() {
                x[i] += alpha * d[i];
                r[i] -= alpha * q[i];
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1D Laplacian with Dirichlet ends, `-u'' = f`, Jacobi-preconditioned.
    struct Laplace {
        n: usize,
    }

    impl System for Laplace {
        fn apply(&mut self, p: &[f64], q: &mut [f64]) {
            for i in 0..self.n {
                let l = if i > 0 { p[i - 1] } else { 0.0 };
                let r = if i + 1 < self.n { p[i + 1] } else { 0.0 };
                q[i] = 2.0 * p[i] - l - r;
            }
        }
        fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
            z.iter_mut().zip(r).for_each(|(z, r)| *z = r / 2.0);
        }
    }

    /// CG solves an SPD system to its tolerance within `n` iterations (exact arithmetic needs
    /// at most `n`), and `max_iter` below that is refused naming the iterations.
    #[test]
    fn solves_a_laplacian_and_refuses_too_few_iterations() {
        let n = 50;
        let b: Vec<f64> = (0..n).map(|i| ((i as f64) * 0.3).sin()).collect();
        let mut x = vec![0.0; n];
        let mut w = Work::new(n);
        let s = solve(&mut Laplace { n }, &b, &mut x, 1e-12, 200, &mut w).unwrap();
        assert!(s.residual <= 1e-12 && s.iterations <= n + 2, "{s:?}");
        let mut q = vec![0.0; n];
        Laplace { n }.apply(&x, &mut q);
        assert!(q.iter().zip(&b).all(|(q, b)| (q - b).abs() <= 1e-12));
        let mut x = vec![0.0; n];
        match solve(&mut Laplace { n }, &b, &mut x, 1e-12, 5, &mut w) {
            Err(Failure::NoConvergence(s)) => assert_eq!(s.iterations, 5),
            other => panic!("{other:?}"),
        }
    }

    /// An indefinite operator is a breakdown, not a loop.
    #[test]
    fn an_indefinite_operator_breaks_down() {
        struct Neg;
        impl System for Neg {
            fn apply(&mut self, p: &[f64], q: &mut [f64]) {
                q[0] = p[0];
                q[1] = -p[1];
            }
            fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
                z.copy_from_slice(r);
            }
        }
        let mut x = vec![0.0; 2];
        let r = solve(&mut Neg, &[1.0, 1.0], &mut x, 1e-12, 10, &mut Work::new(2));
        assert!(matches!(r, Err(Failure::Breakdown(_))), "{r:?}");
    }
}
