//! Pressure (projection potential) solvers for the MAC grid of [`super::Ns2d`].
//!
//! # The discrete problem
//!
//! Cell-centred potential `phi_{i,j}` (`i = 0..nx` periodic in x, `j = 0..ny` between walls),
//! the MAC gradient `G` onto faces and the MAC divergence `D` back onto cells:
//!
//! ```text
//! (G phi)^x_{i,j}   = (phi_{i,j} - phi_{i-1,j}) / dx                    (x-face i, periodic)
//! (G phi)^y_{i,j}   = (phi_{i,j} - phi_{i,j-1}) / dy   for j = 1..ny-1  (interior y-faces)
//! (G phi)^y_{i,0}   = (G phi)^y_{i,ny} = 0                              (walls: v is fixed)
//! (D u)_{i,j}       = (u_{i+1,j} - u_{i,j}) / dx + (v_{i,j+1} - v_{i,j}) / dy
//! L = D G:  (L phi)_{i,j} = (phi_{i+1,j} - 2 phi_{i,j} + phi_{i-1,j}) / dx^2
//!                         + (F_{j+1} - F_j) / dy,  F_j = (phi_{i,j} - phi_{i,j-1}) / dy, F_0 = F_ny = 0
//! ```
//!
//! so `L` is the 5-point Laplacian with homogeneous Neumann rows at the walls. Because `L` is
//! exactly `D G`, the corrected field `u - G phi` with `L phi = D u` has `D (u - G phi) = 0` up
//! to the round-off of the solve. `L` is singular (constants); `D u` always has zero sum (the
//! flux through the walls is zero and x is periodic), so the problem is consistent and the
//! solution is fixed by zero mean.
//!
//! # FFT + tridiagonal solver
//!
//! A discrete Fourier transform in x diagonalises the periodic second difference:
//! `e^{i 2 pi m i / nx}` has the eigenvalue `lambda_m = -(4 / dx^2) sin^2(pi m / nx)`
//! (Schumann & Sweet 1988, J. Comput. Phys. 75, 123, for the family of such direct solvers).
//! Each wavenumber `m` then leaves a real symmetric tridiagonal system in y,
//! `(phi_{j+1} - 2 phi_j + phi_{j-1}) / dy^2 + lambda_m phi_j = rhs_j` with the Neumann rows
//! `(phi_1 - phi_0) / dy^2 + lambda_m phi_0` and `(phi_{ny-2} - phi_{ny-1}) / dy^2 + lambda_m phi_{ny-1}`,
//! solved by the Thomas algorithm on complex right-hand sides (diagonally dominant for
//! `m != 0`, no pivoting needed). For `m = 0` the system is singular: `phi_0 = 0` is imposed,
//! the `j = 0` row (implied by the others through the zero sum) is dropped, the remaining rows
//! `j = 1..ny-1` are nonsingular, and the mean is removed afterwards. Cost `O(nx ny log nx)`,
//! exact to round-off; all loops run in a fixed order, so results do not depend on threads.

use crate::SchemeError;
use rustfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Solves `L phi = rhs` for the MAC Laplacian `L = D B G` of [`super::Ns2d`], with `B` the
/// identity here (constant density); a variable-density solver (for instance multigrid-
/// preconditioned conjugate gradients) would hold `B = 1 / rho` on the faces and implement the
/// same trait. Arrays are cell-centred, index `i * ny + j` (x outer, y inner). `rhs` has zero
/// sum; the solver returns the zero-mean solution.
pub trait PressureSolver: Send {
    /// Short name for logs.
    fn name(&self) -> &'static str;
    /// Solve `L phi = rhs` (`rhs` in 1/s when `phi` is the potential of a velocity in m^2/s).
    fn solve(&mut self, rhs: &[f64], phi: &mut [f64]) -> Result<(), SchemeError>;
}

/// Direct solver: FFT in the periodic x direction, Thomas algorithm in y for each wavenumber.
pub struct FftTridiagonal {
    nx: usize,
    ny: usize,
    dy2: f64,
    /// `lambda_m` per wavenumber [1/m^2].
    lambda: Vec<f64>,
    forward: Arc<dyn Fft<f64>>,
    inverse: Arc<dyn Fft<f64>>,
    /// Transformed field, index `m * ny + j`.
    hat: Vec<Complex64>,
    row: Vec<Complex64>,
    scratch: Vec<Complex64>,
    /// Thomas work array (modified super-diagonal).
    cp: Vec<f64>,
}

impl FftTridiagonal {
    /// For `nx` x `ny` cells of size `dx` x `dy` [m].
    pub fn new(nx: usize, ny: usize, dx: f64, dy: f64) -> Result<Self, SchemeError> {
        if nx == 0 || ny == 0 || !(dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()) {
            return Err(SchemeError::Setup(format!(
                "pressure solver needs cells and positive sizes, got {nx} x {ny}, dx = {dx}, dy = {dy}"
            )));
        }
        let mut planner = FftPlanner::new();
        let forward = planner.plan_fft_forward(nx);
        let inverse = planner.plan_fft_inverse(nx);
        let scratch_len = forward.get_inplace_scratch_len().max(inverse.get_inplace_scratch_len());
        let lambda = (0..nx)
            .map(|m| {
                let s = (std::f64::consts::PI * m as f64 / nx as f64).sin();
                -4.0 * s * s / (dx * dx)
            })
            .collect();
        Ok(Self {
            nx,
            ny,
            dy2: dy * dy,
            lambda,
            forward,
            inverse,
            hat: vec![Complex64::new(0.0, 0.0); nx * ny],
            row: vec![Complex64::new(0.0, 0.0); nx],
            scratch: vec![Complex64::new(0.0, 0.0); scratch_len],
            cp: vec![0.0; ny],
        })
    }

    /// Thomas algorithm for rows `j0..ny` of wavenumber `m` (in place on `hat`), with the
    /// value at `j0 - 1` taken as zero when `j0 > 0` (the pinned `m = 0` system).
    fn tridiagonal(&mut self, m: usize, j0: usize) {
        let ny = self.ny;
        let off = 1.0 / self.dy2;
        let lam = self.lambda[m];
        let diag = |j: usize| -> f64 {
            // the pinned row j0 = 1 keeps its lower neighbour (phi_0 = 0) in the diagonal
            let lower = if j == 0 { 0.0 } else { off };
            let upper = if j + 1 == ny { 0.0 } else { off };
            lam - lower - upper
        };
        let d = &mut self.hat[m * ny..(m + 1) * ny];
        let cp = &mut self.cp;
        // forward sweep
        let mut b = diag(j0);
        cp[j0] = if j0 + 1 < ny { off / b } else { 0.0 };
        d[j0] /= b;
        for j in j0 + 1..ny {
            b = diag(j) - off * cp[j - 1];
            cp[j] = if j + 1 < ny { off / b } else { 0.0 };
            d[j] = (d[j] - d[j - 1] * off) / b;
        }
        // back substitution
        for j in (j0..ny - 1).rev() {
            let next = d[j + 1];
            d[j] -= next * cp[j];
        }
        for v in d[..j0].iter_mut() {
            *v = Complex64::new(0.0, 0.0);
        }
    }
}

impl PressureSolver for FftTridiagonal {
    fn name(&self) -> &'static str {
        "fft-tridiagonal"
    }

    fn solve(&mut self, rhs: &[f64], phi: &mut [f64]) -> Result<(), SchemeError> {
        let (nx, ny) = (self.nx, self.ny);
        if rhs.len() != nx * ny || phi.len() != nx * ny {
            return Err(SchemeError::Setup(format!(
                "pressure solve: expected {} values, got rhs {} and phi {}",
                nx * ny,
                rhs.len(),
                phi.len()
            )));
        }
        for j in 0..ny {
            for i in 0..nx {
                self.row[i] = Complex64::new(rhs[i * ny + j], 0.0);
            }
            self.forward.process_with_scratch(&mut self.row, &mut self.scratch);
            for m in 0..nx {
                self.hat[m * ny + j] = self.row[m];
            }
        }
        for m in 0..nx {
            if m == 0 {
                if ny > 1 {
                    self.tridiagonal(0, 1);
                } else {
                    self.hat[0] = Complex64::new(0.0, 0.0);
                }
                // zero mean
                let mean = self.hat[..ny].iter().fold(Complex64::new(0.0, 0.0), |s, v| s + v) / ny as f64;
                for v in self.hat[..ny].iter_mut() {
                    *v -= mean;
                }
            } else {
                self.tridiagonal(m, 0);
            }
        }
        let scale = 1.0 / nx as f64;
        for j in 0..ny {
            for m in 0..nx {
                self.row[m] = self.hat[m * ny + j];
            }
            self.inverse.process_with_scratch(&mut self.row, &mut self.scratch);
            for i in 0..nx {
                phi[i * ny + j] = self.row[i].re * scale;
            }
        }
        if phi.iter().any(|v| !v.is_finite()) {
            return Err(SchemeError::Setup("pressure solve produced a non-finite value".into()));
        }
        Ok(())
    }
}

/// `L phi` of the module docs, for tests and residual checks.
pub fn apply_laplacian(nx: usize, ny: usize, dx: f64, dy: f64, phi: &[f64], out: &mut [f64]) {
    for i in 0..nx {
        let ip = (i + 1) % nx;
        let im = (i + nx - 1) % nx;
        for j in 0..ny {
            let c = phi[i * ny + j];
            let mut s = (phi[ip * ny + j] - 2.0 * c + phi[im * ny + j]) / (dx * dx);
            if j + 1 < ny {
                s += (phi[i * ny + j + 1] - c) / (dy * dy);
            }
            if j > 0 {
                s -= (c - phi[i * ny + j - 1]) / (dy * dy);
            }
            out[i * ny + j] = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1).
    pub(crate) fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    /// A random zero-mean field is recovered from its Laplacian to round-off, for odd and even
    /// sizes and one-cell strips.
    #[test]
    fn recovers_random_potential() {
        for &(nx, ny) in &[(16, 12), (15, 7), (1, 9), (8, 1), (2, 2)] {
            let (dx, dy) = (0.3, 0.17);
            let mut seed = 7u64;
            let mut p: Vec<f64> = (0..nx * ny).map(|_| lcg(&mut seed)).collect();
            let mean = p.iter().sum::<f64>() / p.len() as f64;
            p.iter_mut().for_each(|v| *v -= mean);
            let mut rhs = vec![0.0; nx * ny];
            apply_laplacian(nx, ny, dx, dy, &p, &mut rhs);
            let mut s = FftTridiagonal::new(nx, ny, dx, dy).unwrap();
            let mut q = vec![0.0; nx * ny];
            s.solve(&rhs, &mut q).unwrap();
            let err = p.iter().zip(&q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(err < 1e-12, "{nx} x {ny}: max error {err:e}");
        }
    }
}
