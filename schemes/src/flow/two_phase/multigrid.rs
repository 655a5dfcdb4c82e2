//! Variable-density pressure Poisson equation: conjugate gradients preconditioned by one
//! geometric multigrid V-cycle, on the grid of [`super::grid`].
//!
//! # The discrete problem
//!
//! Cell-centred `p`, face coefficients `beta_a(c)` [m^3/kg] (`1 / rho` on the low face of
//! cell `c` along axis `a`), cell edge `h` [m]:
//!
//! ```text
//! (L p)_c = sum_{a < dims} [ F_a(c + e_a) - F_a(c) ] / h,   F_a(c) = beta_a(c) (p_c - p_{c - e_a}) / h
//! ```
//!
//! A periodic axis wraps; on a wall axis `F_a` is zero on both walls (homogeneous Neumann).
//! `L` is symmetric, negative semi-definite, and its null space is the constants (every
//! `beta > 0` connects all cells), so `L p = rhs` is solvable only for `sum rhs = 0`: the
//! solver removes the mean of `rhs` (and reports it) and returns the zero-mean solution. With
//! `p` in Pa and `beta` in m^3/kg, `rhs` is in 1/s^2 (for instance `div u* / dt`).
//!
//! # Preconditioned conjugate gradients
//!
//! CG (Hestenes & Stiefel 1952, J. Res. Nat. Bur. Stand. 49, 409) runs on `A = -L`, which is
//! symmetric positive definite on zero-mean fields; the preconditioner is `P V P`, with `V` one
//! V-cycle and `P` the removal of the mean. CG stays valid because `V` is symmetric positive
//! definite (Tatebe 1993, Copper Mountain Conf. on Multigrid Methods, NASA CP-3224, 621, for
//! the conditions):
//!
//! ```text
//! V = S' + (I - S^T A) Pr A_c^+ R (I - A S),   R = Pr^T / 2^dims,
//! ```
//!
//! where `S` is the pre-smoother, `S^T` the post-smoother, `S' = S + S^T - S^T A S` (symmetric
//! positive definite for Gauss–Seidel: `S' = S^T D S` with `D` the diagonal), and
//! `A_c^+` the (recursively applied) coarse inverse, symmetric positive semi-definite. Red-black
//! Gauss–Seidel (red: `i + j + k` even) pre-smooths red then black and post-smooths black then
//! red, [`SWEEPS`] times each: on every level but the coarsest the counts are even, so red
//! cells only touch black ones and the post-smoother is the exact adjoint of the pre-smoother.
//!
//! # Hierarchy
//!
//! Cell-centred coarsening by 2 on every active axis while all active counts are even and
//! greater than 2 (40 x 80 -> 20 x 40 -> 10 x 20 -> 5 x 10; 64 x 64 x 128 -> ... -> 2 x 2 x 4).
//! Prolongation `Pr` is piecewise constant (each fine cell takes the value of its parent),
//! restriction the average of the `2^dims` children. The coarse operator is the same
//! finite-volume formula on cells of edge `2h` with coefficients built from the fine faces each
//! coarse face covers ([`CoarseAverage`]). The default, [`CoarseAverage::Arithmetic`], is the
//! arithmetic mean of the fine faces lying on the coarse face: for cells of edge `2h` this is
//! half the Galerkin operator `R A Pr` of the piecewise constant prolongation, i.e. the
//! Galerkin coarse correction doubled, the classical over-correction that compensates the
//! too-rough constant interpolation of smooth errors (see Wesseling 1992, An Introduction to
//! Multigrid Methods, Wiley, for cell-centred coarsening and its transfer operators). The flux-conserving alternative, [`CoarseAverage::HarmonicNormal`] (series
//! conductance along the normal between the two coarse centres, parallel across; Alcouffe,
//! Brandt, Dendy & Painter 1981, SIAM J. Sci. Stat. Comput. 2, 430, for vertex-centred
//! grids), lowers the coarse conductance at every jump and, with this prolongation, needs more
//! than twice the iterations at a density ratio of 1000 (measured in the test
//! `arithmetic_average_beats_harmonic_at_ratio_1000`: 14 vs 35 on 128^2, 15 vs 50 on 32^3).
//!
//! The coarsest level is solved exactly by a dense Cholesky factorisation of `A` with cell 0
//! pinned (`p_0 = 0`; the dropped row is implied by the zero sum), the mean removed afterwards,
//! while it has at most [`DENSE_MAX`] cells; a larger coarsest level (a count with a large odd
//! factor) gets [`COARSE_SWEEPS`] symmetric lexicographic Gauss–Seidel sweeps instead, still a
//! symmetric positive definite approximation, so CG converges, in more iterations.
//!
//! # Determinism
//!
//! Every cell update reads only values of the previous half-sweep (the colour update writes a
//! second array), and every sum runs over fixed chunks of [`CHUNK`] cells added in order, so
//! the result is the same bits for any rayon thread count.

use super::grid::{Boundary, Grid};
use super::pcg::{self, CHUNK};
use crate::SchemeError;
use rayon::prelude::*;

/// Red-black Gauss–Seidel sweeps before and after each coarse-grid correction.
pub const SWEEPS: usize = 2;

/// Largest coarsest level solved by dense Cholesky [cells].
pub const DENSE_MAX: usize = 1024;

/// Symmetric Gauss–Seidel sweeps on a coarsest level larger than [`DENSE_MAX`].
pub const COARSE_SWEEPS: usize = 40;

/// How the coefficient of a coarse face is built from the fine faces it covers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CoarseAverage {
    /// Arithmetic mean of the `2^(dims-1)` fine faces lying on the coarse face (the default).
    Arithmetic,
    /// Along the normal, `4 / (1/b_{2I-1} + 2/b_{2I} + 1/b_{2I+1})` (the fine faces between
    /// the two coarse centres in series); across the normal, the arithmetic mean.
    HarmonicNormal,
}

/// Outcome of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoissonStats {
    /// CG iterations (one V-cycle each).
    pub iterations: usize,
    /// `max_c |rhs_c - (L p)_c|` at exit, `rhs` after mean removal [units of `rhs`].
    pub residual: f64,
    /// Mean removed from `rhs` [units of `rhs`].
    pub rhs_mean: f64,
}

/// One level of the hierarchy: counts, face weights `beta / h^2` and work arrays.
struct Level {
    n: [usize; 3],
    periodic: [bool; 3],
    three: bool,
    /// Weight of the low face of each cell along each axis, `beta / h^2` [m/kg]; zero on wall
    /// faces (and unused for axis 2 in 2D).
    w: [Vec<f64>; 3],
    /// Sum of the weights of the faces of each cell.
    diag: Vec<f64>,
    /// Solution of the level equation.
    x: Vec<f64>,
    /// Right-hand side of the level equation.
    b: Vec<f64>,
    /// Residual `b - L x`.
    r: Vec<f64>,
    /// Second array of the colour updates.
    t: Vec<f64>,
}

/// Lower and upper neighbour of `i` on an axis of `n` cells, and 1 if the upper face is not
/// a wall (0 if it is; the neighbour index is then `i` itself, with zero weight).
#[inline(always)]
fn lohi(i: usize, n: usize, periodic: bool) -> (usize, usize, f64) {
    let lo = if i > 0 {
        i - 1
    } else if periodic {
        n - 1
    } else {
        i
    };
    if i + 1 < n {
        (lo, i + 1, 1.0)
    } else if periodic {
        (lo, 0, 1.0)
    } else {
        (lo, i, 0.0)
    }
}

/// Offsets of one row `(j, k)` of cells: its first index, the first indices of the rows below
/// and above in y and z, and the wall masks of the upper y and z faces.
#[derive(Clone, Copy)]
struct Row {
    base: usize,
    ylo: usize,
    yhi: usize,
    my: f64,
    zlo: usize,
    zhi: usize,
    mz: f64,
}

impl Level {
    fn new(n: [usize; 3], bc: [Boundary; 3]) -> Self {
        let len = n[0] * n[1] * n[2];
        let three = n[2] > 1;
        let z = || vec![0.0; len];
        Level {
            n,
            periodic: bc.map(|b| b == Boundary::Periodic),
            three,
            w: [z(), z(), if three { z() } else { Vec::new() }],
            diag: z(),
            x: z(),
            b: z(),
            r: z(),
            t: z(),
        }
    }

    fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    fn dims(&self) -> usize {
        if self.three {
            3
        } else {
            2
        }
    }

    /// Rows per parallel chunk (at least [`CHUNK`] cells when the level has them).
    fn rows_per_chunk(&self) -> usize {
        CHUNK.div_ceil(self.n[0]).max(1)
    }

    #[inline(always)]
    fn row(&self, row: usize) -> Row {
        let [n0, n1, n2] = self.n;
        let (j, k) = (row % n1, row / n1);
        let (jl, jh, my) = lohi(j, n1, self.periodic[1]);
        let (zlo, zhi, mz) = if self.three {
            let (kl, kh, mz) = lohi(k, n2, self.periodic[2]);
            (n0 * (j + n1 * kl), n0 * (j + n1 * kh), mz)
        } else {
            (0, 0, 0.0)
        };
        Row { base: row * n0, ylo: n0 * (jl + n1 * k), yhi: n0 * (jh + n1 * k), my, zlo, zhi, mz }
    }

    /// `sum over faces of weight * p(neighbour)` for cell `i` of row `r`.
    #[inline(always)]
    fn neighbour_sum(&self, r: &Row, i: usize, p: &[f64]) -> f64 {
        let (il, ih, mx) = lohi(i, self.n[0], self.periodic[0]);
        let c = r.base + i;
        let [w0, w1, w2] = &self.w;
        let mut s = w0[c] * p[r.base + il]
            + mx * w0[r.base + ih] * p[r.base + ih]
            + w1[c] * p[r.ylo + i]
            + r.my * w1[r.yhi + i] * p[r.yhi + i];
        if self.three {
            s += w2[c] * p[r.zlo + i] + r.mz * w2[r.zhi + i] * p[r.zhi + i];
        }
        s
    }

    /// `out = L p` on this level.
    fn apply(&self, p: &[f64], out: &mut [f64]) {
        let n0 = self.n[0];
        let rpc = self.rows_per_chunk();
        out.par_chunks_mut(n0 * rpc).enumerate().for_each(|(ch, block)| {
            for (q, o) in block.chunks_mut(n0).enumerate() {
                let r = self.row(ch * rpc + q);
                for (i, v) in o.iter_mut().enumerate() {
                    *v = self.neighbour_sum(&r, i, p) - self.diag[r.base + i] * p[r.base + i];
                }
            }
        });
    }

    /// `r = b - L x`.
    fn residual(&mut self) {
        let n0 = self.n[0];
        let rpc = self.rows_per_chunk();
        let mut res = std::mem::take(&mut self.r);
        res.par_chunks_mut(n0 * rpc).enumerate().for_each(|(ch, block)| {
            for (q, o) in block.chunks_mut(n0).enumerate() {
                let r = self.row(ch * rpc + q);
                for (i, v) in o.iter_mut().enumerate() {
                    let c = r.base + i;
                    *v = self.b[c] - (self.neighbour_sum(&r, i, &self.x) - self.diag[c] * self.x[c]);
                }
            }
        });
        self.r = res;
    }

    /// One Gauss–Seidel half-sweep over the cells of `colour` (`(i + j + k) % 2`).
    fn smooth(&mut self, colour: usize) {
        let [n0, n1, _] = self.n;
        let rpc = self.rows_per_chunk();
        let mut t = std::mem::take(&mut self.t);
        t.par_chunks_mut(n0 * rpc).enumerate().for_each(|(ch, block)| {
            for (q, o) in block.chunks_mut(n0).enumerate() {
                let row = ch * rpc + q;
                let r = self.row(row);
                let first = (row % n1 + row / n1 + colour) % 2;
                o.copy_from_slice(&self.x[r.base..r.base + n0]);
                for i in (first..n0).step_by(2) {
                    let c = r.base + i;
                    o[i] = (self.neighbour_sum(&r, i, &self.x) - self.b[c]) / self.diag[c];
                }
            }
        });
        self.t = std::mem::replace(&mut self.x, t);
    }

    /// `sweeps` symmetric lexicographic Gauss–Seidel sweeps (forward then backward) from
    /// `x = 0`.
    fn symmetric_gauss_seidel(&mut self, sweeps: usize) {
        let [n0, n1, n2] = self.n;
        self.x.fill(0.0);
        let mut x = std::mem::take(&mut self.x);
        let visit = |row: usize, i: usize, x: &mut Vec<f64>| {
            let r = self.row(row);
            let c = r.base + i;
            x[c] = (self.neighbour_sum(&r, i, x) - self.b[c]) / self.diag[c];
        };
        for _ in 0..sweeps {
            for row in 0..n1 * n2 {
                for i in 0..n0 {
                    visit(row, i, &mut x);
                }
            }
            for row in (0..n1 * n2).rev() {
                for i in (0..n0).rev() {
                    visit(row, i, &mut x);
                }
            }
        }
        self.x = x;
    }

    /// `diag` from the weights (the neighbour sum of a field of ones, in the same order).
    fn update_diag(&mut self) {
        let ones = vec![1.0; self.len()];
        let mut out = vec![0.0; self.len()];
        // with diag = 0, apply(ones) is the neighbour sum of ones
        self.diag.fill(0.0);
        self.apply(&ones, &mut out);
        self.diag = out;
    }

    /// Coefficients of this (coarse) level from the `fine` one.
    fn coarsen_weights(&mut self, fine: &Level, avg: CoarseAverage) {
        let [n0, n1, n2] = self.n;
        let dims = self.dims();
        let fidx = |i: usize, j: usize, k: usize| i + fine.n[0] * (j + fine.n[1] * k);
        for a in 0..dims {
            let mut w = std::mem::take(&mut self.w[a]);
            for kk in 0..n2 {
                for jj in 0..n1 {
                    for ii in 0..n0 {
                        let cc = [ii, jj, kk];
                        let c = ii + n0 * (jj + n1 * kk);
                        if !self.periodic[a] && cc[a] == 0 {
                            w[c] = 0.0;
                            continue;
                        }
                        let mut sum = 0.0;
                        let mut count = 0.0;
                        let ranges: [usize; 3] = std::array::from_fn(|t| if t == a || t >= dims { 1 } else { 2 });
                        for oz in 0..ranges[2] {
                            for oy in 0..ranges[1] {
                                for ox in 0..ranges[0] {
                                    let mut f = [2 * ii + ox, 2 * jj + oy, if dims == 3 { 2 * kk + oz } else { 0 }];
                                    f[a] = 2 * cc[a];
                                    let on = fine.w[a][fidx(f[0], f[1], f[2])];
                                    sum += match avg {
                                        CoarseAverage::Arithmetic => on,
                                        CoarseAverage::HarmonicNormal => {
                                            let mut fm = f;
                                            fm[a] = (f[a] + fine.n[a] - 1) % fine.n[a];
                                            let mut fp = f;
                                            fp[a] = f[a] + 1;
                                            let wm = fine.w[a][fidx(fm[0], fm[1], fm[2])];
                                            let wp = fine.w[a][fidx(fp[0], fp[1], fp[2])];
                                            4.0 / (1.0 / wm + 2.0 / on + 1.0 / wp)
                                        }
                                    };
                                    count += 1.0;
                                }
                            }
                        }
                        // cells of edge 2h: the weight beta / (2h)^2 is a quarter of the mean
                        w[c] = 0.25 * sum / count;
                    }
                }
            }
            self.w[a] = w;
        }
        self.update_diag();
    }
}

/// Exact solve of the coarsest level.
enum Coarse {
    /// Lower Cholesky factor (row-major, `m x m`) of `-L` without the row and column of cell 0.
    Dense { m: usize, l: Vec<f64> },
    /// [`COARSE_SWEEPS`] symmetric Gauss–Seidel sweeps.
    Sweeps,
}

/// Variable-coefficient Poisson solver: PCG with a multigrid V-cycle preconditioner.
pub struct VariablePoisson {
    grid: Grid,
    average: CoarseAverage,
    levels: Vec<Level>,
    coarse: Coarse,
    /// Right-hand side after mean removal.
    rhs: Vec<f64>,
    work: pcg::Work,
}

/// Mean over fixed chunks added in order.
fn mean(a: &[f64]) -> f64 {
    let parts: Vec<f64> = a.par_chunks(CHUNK).map(|x| x.iter().sum()).collect();
    parts.iter().sum::<f64>() / a.len() as f64
}

fn remove_mean(a: &mut [f64]) {
    let m = mean(a);
    a.par_iter_mut().for_each(|v| *v -= m);
}

impl VariablePoisson {
    /// The hierarchy for `grid` with the default [`CoarseAverage::Arithmetic`]; the
    /// coefficients start at `beta = 1` (the plain Laplacian).
    pub fn new(grid: &Grid) -> Result<Self, SchemeError> {
        Self::with_average(grid, CoarseAverage::Arithmetic)
    }

    /// The hierarchy for `grid`, coarse coefficients by `average`; `beta = 1` to start.
    pub fn with_average(grid: &Grid, average: CoarseAverage) -> Result<Self, SchemeError> {
        let g = Grid::new(grid.n, grid.h, grid.bc)?;
        let dims = g.dims();
        let mut levels = vec![Level::new(g.n, g.bc)];
        loop {
            let n = levels.last().map_or(g.n, |l| l.n);
            if (0..dims).any(|a| n[a] % 2 == 1 || n[a] <= 2) {
                break;
            }
            let mut c = n;
            for m in c.iter_mut().take(dims) {
                *m /= 2;
            }
            levels.push(Level::new(c, g.bc));
        }
        let len = g.len();
        let mut s = VariablePoisson {
            grid: g,
            average,
            levels,
            coarse: Coarse::Sweeps,
            rhs: vec![0.0; len],
            work: pcg::Work::new(len),
        };
        let ones = vec![1.0; len];
        let beta = [ones.clone(), ones.clone(), ones];
        s.set_coefficients(&beta)?;
        Ok(s)
    }

    /// Counts of every level, finest first.
    pub fn level_counts(&self) -> Vec<[usize; 3]> {
        self.levels.iter().map(|l| l.n).collect()
    }

    /// Sets `beta_a` [m^3/kg] on the low face of every cell along every active axis (`beta[2]`
    /// is ignored in 2D), rebuilds the coarse coefficients and the coarsest factorisation.
    /// Values on wall faces are ignored; every other value must be finite and positive.
    pub fn set_coefficients(&mut self, beta: &[Vec<f64>; 3]) -> Result<(), SchemeError> {
        let g = &self.grid;
        let dims = g.dims();
        for (a, b) in beta.iter().enumerate().take(dims) {
            if b.len() != g.len() {
                return Err(SchemeError::Setup(format!(
                    "variable Poisson: beta[{a}] has {} values, the grid has {} cells",
                    b.len(),
                    g.len()
                )));
            }
            for (c, &v) in b.iter().enumerate() {
                if !(g.is_wall_face(g.cell(c), a) || v.is_finite() && v > 0.0) {
                    return Err(SchemeError::Setup(format!(
                        "variable Poisson: beta[{a}] at cell {:?} must be finite and positive, got {v}",
                        g.cell(c)
                    )));
                }
            }
        }
        let h2 = g.h * g.h;
        let fine = &mut self.levels[0];
        for (a, b) in beta.iter().enumerate().take(dims) {
            for (c, w) in fine.w[a].iter_mut().enumerate() {
                *w = if g.is_wall_face(g.cell(c), a) { 0.0 } else { b[c] / h2 };
            }
        }
        fine.update_diag();
        for l in 1..self.levels.len() {
            let (f, c) = self.levels.split_at_mut(l);
            c[0].coarsen_weights(&f[l - 1], self.average);
        }
        self.coarse = Self::factor(self.levels.last().expect("the hierarchy has a level"))?;
        Ok(())
    }

    /// Cholesky factor of the pinned coarsest system, or [`Coarse::Sweeps`] if it is too large.
    fn factor(lev: &Level) -> Result<Coarse, SchemeError> {
        let n = lev.len();
        if n > DENSE_MAX {
            return Ok(Coarse::Sweeps);
        }
        let m = n - 1;
        let mut a = vec![0.0; m * m];
        let mut e = vec![0.0; n];
        let mut col = vec![0.0; n];
        for j in 1..n {
            e[j] = 1.0;
            lev.apply(&e, &mut col);
            e[j] = 0.0;
            for i in 1..n {
                a[(i - 1) * m + (j - 1)] = -col[i];
            }
        }
        for j in 0..m {
            let mut d = a[j * m + j];
            for k in 0..j {
                d -= a[j * m + k] * a[j * m + k];
            }
            if !(d > 0.0 && d.is_finite()) {
                return Err(SchemeError::Setup(format!(
                    "variable Poisson: coarsest level ({:?} cells) is not positive definite (pivot {d})",
                    lev.n
                )));
            }
            let d = d.sqrt();
            a[j * m + j] = d;
            for i in j + 1..m {
                let mut s = a[i * m + j];
                for k in 0..j {
                    s -= a[i * m + k] * a[j * m + k];
                }
                a[i * m + j] = s / d;
            }
        }
        Ok(Coarse::Dense { m, l: a })
    }

    /// `out = L p` on the finest level (`p`, `out`: one value per cell).
    pub fn apply(&self, p: &[f64], out: &mut [f64]) {
        self.levels[0].apply(p, out);
    }

    /// Solves the coarsest level: `x = A_c^+ b` (zero mean).
    fn coarse_solve(&mut self) {
        let last = self.levels.len() - 1;
        let lev = &mut self.levels[last];
        remove_mean(&mut lev.b);
        match &self.coarse {
            Coarse::Dense { m, l } => {
                let m = *m;
                // -L x = -b with x_0 = 0: forward then backward substitution
                let x = &mut lev.x;
                x[0] = 0.0;
                for i in 0..m {
                    let mut s = -lev.b[i + 1];
                    for k in 0..i {
                        s -= l[i * m + k] * x[k + 1];
                    }
                    x[i + 1] = s / l[i * m + i];
                }
                for i in (0..m).rev() {
                    let mut s = x[i + 1];
                    for k in i + 1..m {
                        s -= l[k * m + i] * x[k + 1];
                    }
                    x[i + 1] = s / l[i * m + i];
                }
            }
            Coarse::Sweeps => lev.symmetric_gauss_seidel(COARSE_SWEEPS),
        }
        remove_mean(&mut lev.x);
    }

    /// One V-cycle on `levels[0].b` into `levels[0].x`, from zero.
    fn v_cycle(&mut self) {
        let last = self.levels.len() - 1;
        for l in 0..last {
            let lev = &mut self.levels[l];
            lev.x.fill(0.0);
            for _ in 0..SWEEPS {
                lev.smooth(0);
                lev.smooth(1);
            }
            lev.residual();
            let (f, c) = self.levels.split_at_mut(l + 1);
            restrict(&f[l], &mut c[0]);
        }
        self.coarse_solve();
        for l in (0..last).rev() {
            let (f, c) = self.levels.split_at_mut(l + 1);
            prolong_add(&c[0], &mut f[l]);
            let lev = &mut self.levels[l];
            for _ in 0..SWEEPS {
                lev.smooth(1);
                lev.smooth(0);
            }
        }
    }

    /// Solves `L p = rhs - mean(rhs)` with `p` as the initial guess (warm start); on success
    /// `p` is the zero-mean solution with `max_c |rhs_c - (L p)_c| <= tol` (`rhs` after mean
    /// removal). Refuses wrong lengths, non-finite values and a negative or non-finite `tol`;
    /// returns `Err` naming the iterations and the residual if `max_iter` iterations do not
    /// reach `tol`.
    pub fn solve(
        &mut self,
        rhs: &[f64],
        p: &mut [f64],
        tol: f64,
        max_iter: usize,
    ) -> Result<PoissonStats, SchemeError> {
        let len = self.grid.len();
        if rhs.len() != len || p.len() != len {
            return Err(SchemeError::Setup(format!(
                "variable Poisson: expected {len} values, got rhs {} and p {}",
                rhs.len(),
                p.len()
            )));
        }
        if let Some(c) = rhs.iter().position(|v| !v.is_finite()) {
            return Err(SchemeError::Setup(format!("variable Poisson: rhs at cell {c} is not finite")));
        }
        if let Some(c) = p.iter().position(|v| !v.is_finite()) {
            return Err(SchemeError::Setup(format!("variable Poisson: initial p at cell {c} is not finite")));
        }
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(SchemeError::Setup(format!("variable Poisson: tolerance must be finite and >= 0, got {tol}")));
        }
        let rhs_mean = mean(rhs);
        self.rhs.par_iter_mut().zip(rhs).for_each(|(b, r)| *b = r - rhs_mean);
        let (b, mut work) = (std::mem::take(&mut self.rhs), std::mem::take(&mut self.work));
        let out = pcg::solve(self, &b, p, tol, max_iter, &mut work);
        (self.rhs, self.work) = (b, work);
        match out {
            Ok(s) => Ok(PoissonStats { iterations: s.iterations, residual: s.residual, rhs_mean }),
            Err(pcg::Failure::Breakdown(s)) => Err(SchemeError::Setup(format!(
                "variable Poisson: CG broke down after {} iterations (residual {:e})",
                s.iterations, s.residual
            ))),
            Err(pcg::Failure::NoConvergence(s)) => Err(SchemeError::Setup(format!(
                "variable Poisson: no convergence in {} iterations: residual {:e} > tolerance {tol:e}",
                s.iterations, s.residual
            ))),
        }
    }
}

/// `A = L` on cells, preconditioned by `P V P` (`V` one V-cycle, `P` the removal of the mean);
/// `x` is kept at zero mean.
impl pcg::System for VariablePoisson {
    fn apply(&mut self, p: &[f64], q: &mut [f64]) {
        self.levels[0].apply(p, q);
    }

    fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        self.levels[0].b.copy_from_slice(r);
        remove_mean(&mut self.levels[0].b);
        self.v_cycle();
        remove_mean(&mut self.levels[0].x);
        z.copy_from_slice(&self.levels[0].x);
    }

    fn project(&self, x: &mut [f64]) {
        remove_mean(x);
    }
}

/// `coarse.b` = average of the children of each coarse cell in `fine.r`.
fn restrict(fine: &Level, coarse: &mut Level) {
    let [n0, n1, _] = coarse.n;
    let dims = coarse.dims();
    let scale = 1.0 / (1usize << dims) as f64;
    let (f0, f1) = (fine.n[0], fine.n[1]);
    let rpc = coarse.rows_per_chunk();
    coarse.b.par_chunks_mut(n0 * rpc).enumerate().for_each(|(ch, block)| {
        for (q, o) in block.chunks_mut(n0).enumerate() {
            let row = ch * rpc + q;
            let (j, k) = (row % n1, row / n1);
            let kz: &[usize] = if dims == 3 { &[0, 1] } else { &[0] };
            for (i, v) in o.iter_mut().enumerate() {
                let mut s = 0.0;
                for &dz in kz {
                    for dy in 0..2 {
                        let base = f0 * (2 * j + dy + f1 * (2 * k + dz)) + 2 * i;
                        s += fine.r[base] + fine.r[base + 1];
                    }
                }
                *v = scale * s;
            }
        }
    });
}

/// `fine.x += coarse.x` of the parent of each fine cell.
fn prolong_add(coarse: &Level, fine: &mut Level) {
    let [f0, f1, _] = fine.n;
    let (c0, c1) = (coarse.n[0], coarse.n[1]);
    let three = fine.three;
    let rpc = fine.rows_per_chunk();
    fine.x.par_chunks_mut(f0 * rpc).enumerate().for_each(|(ch, block)| {
        for (q, o) in block.chunks_mut(f0).enumerate() {
            let row = ch * rpc + q;
            let (j, k) = (row % f1, row / f1);
            let cbase = c0 * (j / 2 + c1 * if three { k / 2 } else { 0 });
            for (i, v) in o.iter_mut().enumerate() {
                *v += coarse.x[cbase + i / 2];
            }
        }
    });
}

#[cfg(test)]
mod tests;
