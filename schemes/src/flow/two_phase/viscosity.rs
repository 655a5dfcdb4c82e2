//! The variable-viscosity stress divergence on the MAC grid and its implicit (backward Euler)
//! solve by Jacobi-preconditioned conjugate gradients.
//!
//! # Equations
//!
//! With face velocities `u_a` [m/s] (layout of [`Grid`]), cell-centred dynamic viscosity `mu`
//! [Pa s] and face densities `rho_a` [kg/m^3], the viscous force per volume [N/m^3] in the
//! full stress (divergence) form is
//!
//! ```text
//! V_a(u) = sum_b d_b [ mu (d_b u_a + d_a u_b) ]
//! ```
//!
//! and one backward Euler viscous step of length `dt` [s] solves
//!
//! ```text
//! A u = (rho_a / dt) u_a - V_a(u) = rhs_a      on every non-wall face.
//! ```
//!
//! # Discretisation
//!
//! Cell `c` holds the normal stress, edge `(a, b)` at `x_a = i_a h, x_b = i_b h` (other
//! coordinates at the cell centre) the shear stress:
//!
//! ```text
//! tau_aa(c)    = 2 mu_c (u_a(c + e_a) - u_a(c)) / h
//! tau_ab(edge) = mu_e [ (u_a(i_b) - u_a(i_b - 1)) + (u_b(i_a) - u_b(i_a - 1)) ] / h
//! mu_e         = (mu of the 4 cells around the edge) / 4          (arithmetic mean)
//! V_a(face c)  = [tau_aa(c) - tau_aa(c - e_a)] / h + sum_{b != a} [tau_ab(c + e_b) - tau_ab(c)] / h
//! ```
//!
//! The harmonic mean `4 / sum(1 / mu)` is the other usual choice for `mu_e`; it weights the
//! less viscous fluid and suits a shear stress continuous across an interface aligned with the
//! edge; the arithmetic mean is kept here. Beyond a wall the edge takes the two interior cells
//! twice (zero-gradient extension of `mu`).
//!
//! Boundaries, per axis, both ends alike: periodic (wrap); free slip (ghost tangential velocity
//! `= +interior`, so the wall shear stress is zero; normal velocity 0); no slip (ghost
//! `= -interior`, so the wall shear stress is `mu_e 2 u / h`; normal velocity 0). Wall faces
//! ([`Grid::is_wall_face`]) and the z field of a 2D grid are not unknowns: they are read as
//! zero and written as zero.
//!
//! # Symmetry
//!
//! `-V` is the gradient, divided by the face volume `h^d`, of the discrete dissipation
//!
//! ```text
//! Phi(u) = h^d [ sum_cells sum_a mu_c 2 (d_a u_a)^2 / 2 + sum_edges w_e mu_e gamma_ab^2 / 2 ],
//! gamma_ab = d_b u_a + d_a u_b,   w_e = 1 inside, 1/2 on a no-slip wall (half control volume),
//! ```
//!
//! (the edge term counts each unordered pair `a < b` once; free-slip wall edges have
//! `gamma = 0`). The stress is `S u`, the divergence is `-S^T`, so `A = diag(rho / dt) + S^T W S`
//! is symmetric positive definite; the test `operator_is_symmetric_positive` checks it.
//!
//! Accuracy: second order for smooth `mu` and `u`. At a no-slip wall the ghost `-interior`
//! is a linear extrapolation: the wall stress is second order only where `d^2 u_t / dn^2 = 0`
//! on the wall, and the wall `mu_e` only where `d mu / dn = 0`; otherwise the truncation error
//! of the first face row is O(1) while the solution stays second order (a parabolic Poiseuille
//! profile is reproduced with a uniform offset `G h^2 / (8 mu)`).
//!
//! # Solver
//!
//! Conjugate gradients ([`super::pcg`]) preconditioned by the diagonal of `A`. The stop test is
//! a velocity: `max |rhs - A u| dt / rho <= tol` [m/s] over the unknowns, the change of `u`
//! that the residual would make in one step of the mass term alone.
//!
//! Threads: every value is computed by one task from fixed inputs; inner products sum fixed
//! chunks of [`pcg::CHUNK`] values in order, so results are identical bit for bit whatever the
//! rayon thread count (test `same_bits_on_one_and_two_threads`).

use super::pcg::{self, CHUNK};
use super::{Boundary, Grid};
use crate::SchemeError;
use rayon::prelude::*;

/// The axis pairs `(a, b)`, `a < b`, that carry shear stress.
const PAIRS: [(usize, usize); 3] = [(0, 1), (0, 2), (1, 2)];

/// `V(u)` [N/m^3] into `out` for cell viscosity `mu` [Pa s] and face velocities `u` [m/s].
/// Wall faces and the z field of a 2D grid are read as zero and set to zero. Refuses arrays
/// whose length is not the cell count, non-finite or non-positive `mu`, non-finite `u`.
pub fn stress_divergence(
    grid: &Grid,
    mu: &[f64],
    u: &[Vec<f64>; 3],
    out: &mut [Vec<f64>; 3],
) -> Result<(), SchemeError> {
    check_cells(grid, "mu", mu, true)?;
    check_faces(grid, "u", u)?;
    check_lengths(grid, "out", out)?;
    let mut st = Stress::new(grid);
    st.set_mu(mu);
    let [o0, o1, o2] = out;
    st.apply([&u[0], &u[1], &u[2]], [o0, o1, o2]);
    Ok(())
}

/// What a viscous solve did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViscousStats {
    /// Conjugate-gradient iterations (operator applications after the initial residual).
    pub iterations: usize,
    /// Final `max |rhs - A u| dt / rho` over the unknowns [m/s].
    pub residual: f64,
}

/// Backward Euler viscous step solver (Jacobi-preconditioned CG) with its work arrays.
pub struct ViscousSolver {
    st: Stress,
    /// `rho / dt` on unknowns, 0 elsewhere [kg/(m^3 s)], flat `a * N + c`.
    mass: Vec<f64>,
    /// `1 / diag(A)` on unknowns, 0 elsewhere.
    inv_diag: Vec<f64>,
    /// `dt / rho` on unknowns, 0 elsewhere: turns a residual into a velocity.
    scale: Vec<f64>,
    x: Vec<f64>,
    b: Vec<f64>,
    work: pcg::Work,
    /// A zero z field for 2D grids.
    zero: Vec<f64>,
}

impl ViscousSolver {
    /// Work arrays for `grid`.
    pub fn new(grid: &Grid) -> Self {
        let n = grid.len();
        let m = grid.dims() * n;
        ViscousSolver {
            st: Stress::new(grid),
            mass: vec![0.0; m],
            inv_diag: vec![0.0; m],
            scale: vec![0.0; m],
            x: vec![0.0; m],
            b: vec![0.0; m],
            work: pcg::Work::new(m),
            zero: vec![0.0; n],
        }
    }

    /// Solves `(rho_a / dt) u_a - V_a(u) = rhs_a` on the non-wall faces; `u` is the initial
    /// guess in and the solution out (wall faces and the 2D z field set to zero). `mu` [Pa s]
    /// per cell, `rho` [kg/m^3] and `rhs` [N/m^3] per face, `dt` [s], `tol` [m/s]. Stops when
    /// `max |rhs - A u| dt / rho <= tol`; `Err` if that takes more than `max_iter` iterations,
    /// on lengths other than the cell count, on non-finite values, or on non-positive `mu`,
    /// `rho` (on the unknowns), `dt` or `tol`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        mu: &[f64],
        rho: &[Vec<f64>; 3],
        dt: f64,
        rhs: &[Vec<f64>; 3],
        u: &mut [Vec<f64>; 3],
        tol: f64,
        max_iter: usize,
    ) -> Result<ViscousStats, SchemeError> {
        let g = self.st.grid.clone();
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SchemeError::Setup(format!("viscous solve: dt must be positive and finite, got {dt}")));
        }
        if !(tol.is_finite() && tol > 0.0) {
            return Err(SchemeError::Setup(format!("viscous solve: tol must be positive and finite, got {tol}")));
        }
        check_cells(&g, "mu", mu, true)?;
        check_faces(&g, "rho", rho)?;
        check_faces(&g, "rhs", rhs)?;
        check_faces(&g, "u", u)?;
        let n = g.len();
        for a in 0..g.dims() {
            for c in 0..n {
                let cc = g.cell(c);
                if !g.is_wall_face(cc, a) && rho[a][c] <= 0.0 {
                    return Err(SchemeError::Setup(format!(
                        "viscous solve: rho[{a}][{c}] must be positive, got {}",
                        rho[a][c]
                    )));
                }
            }
        }
        self.st.set_mu(mu);
        self.st.diagonal(&mut self.inv_diag);
        for a in 0..g.dims() {
            for c in 0..n {
                let f = a * n + c;
                if g.is_wall_face(g.cell(c), a) {
                    self.mass[f] = 0.0;
                    self.inv_diag[f] = 0.0;
                    self.scale[f] = 0.0;
                    self.x[f] = 0.0;
                    self.b[f] = 0.0;
                } else {
                    self.mass[f] = rho[a][c] / dt;
                    self.inv_diag[f] = 1.0 / (self.mass[f] + self.inv_diag[f]);
                    self.scale[f] = dt / rho[a][c];
                    self.x[f] = u[a][c];
                    self.b[f] = rhs[a][c];
                }
            }
        }
        let (b, mut x, mut work) =
            (std::mem::take(&mut self.b), std::mem::take(&mut self.x), std::mem::take(&mut self.work));
        let stats = pcg::solve(self, &b, &mut x, tol, max_iter, &mut work)
            .map(|s| ViscousStats { iterations: s.iterations, residual: s.residual })
            .map_err(|f| {
                let (pcg::Failure::NoConvergence(s) | pcg::Failure::Breakdown(s)) = f;
                let how = match f {
                    pcg::Failure::NoConvergence(_) => format!("no convergence in {max_iter} iterations"),
                    pcg::Failure::Breakdown(_) => format!("CG broke down after {} iterations", s.iterations),
                };
                SchemeError::Setup(format!("viscous solve: {how}, residual {:.3e} m/s > tol {tol:.3e} m/s", s.residual))
            });
        (self.b, self.x, self.work) = (b, x, work);
        for a in 0..3 {
            if a < g.dims() {
                u[a].copy_from_slice(&self.x[a * n..(a + 1) * n]);
            } else {
                u[a].fill(0.0);
            }
        }
        stats
    }
}

impl ViscousSolver {
    /// The stress part `V(p)` into `q` (flat unknowns).
    fn stress(&mut self, p: &[f64], q: &mut [f64]) {
        let n = self.zero.len();
        let d = self.st.grid.dims();
        let (o01, o2) = q.split_at_mut(2 * n);
        let (o0, o1) = o01.split_at_mut(n);
        // in 2D `o2` is empty: the z field is not stored
        let p2: &[f64] = if d == 3 { &p[2 * n..] } else { &self.zero };
        self.st.apply([&p[..n], &p[n..2 * n], p2], [o0, o1, o2]);
    }
}

/// `A = rho / dt - V` on the flat unknowns, preconditioned by `1 / diag(A)`.
impl pcg::System for ViscousSolver {
    fn apply(&mut self, p: &[f64], q: &mut [f64]) {
        self.stress(p, q);
        q.par_iter_mut().zip(p.par_iter()).zip(self.mass.par_iter()).for_each(|((o, &vi), &m)| *o = m * vi - *o);
    }

    /// `q = A p` and `p . q` in one pass after the stress (the same bits as `apply` then
    /// [`pcg::dot`]).
    fn apply_dot(&mut self, p: &[f64], q: &mut [f64]) -> f64 {
        self.stress(p, q);
        let parts: Vec<f64> = q
            .par_chunks_mut(CHUNK)
            .zip(p.par_chunks(CHUNK))
            .zip(self.mass.par_chunks(CHUNK))
            .map(|((q, p), m)| {
                q.iter_mut()
                    .zip(p)
                    .zip(m)
                    .map(|((q, &p), &m)| {
                        *q = m * p - *q;
                        p * *q
                    })
                    .sum::<f64>()
            })
            .collect();
        parts.iter().sum()
    }

    fn precondition(&mut self, r: &[f64], z: &mut [f64]) {
        precondition_dot(z, r, &self.inv_diag);
    }

    fn precondition_dot(&mut self, r: &[f64], z: &mut [f64]) -> f64 {
        precondition_dot(z, r, &self.inv_diag)
    }

    fn scale(&self) -> Option<&[f64]> {
        Some(&self.scale)
    }
}

/// `z = r / diag(A)` and the inner product `r . z` in one pass (chunked as [`CHUNK`] says).
fn precondition_dot(z: &mut [f64], r: &[f64], inv_diag: &[f64]) -> f64 {
    let parts: Vec<f64> = z
        .par_chunks_mut(CHUNK)
        .zip(r.par_chunks(CHUNK))
        .zip(inv_diag.par_chunks(CHUNK))
        .map(|((z, r), d)| {
            z.iter_mut()
                .zip(r)
                .zip(d)
                .map(|((z, &r), &d)| {
                    *z = r * d;
                    r * *z
                })
                .sum::<f64>()
        })
        .collect();
    parts.iter().sum()
}

/// `x` wrapped into `0..m` for `-m <= x < 2 m` (the stencils reach one cell beyond an end).
#[inline]
fn wrap(x: isize, m: isize) -> usize {
    (if x < 0 {
        x + m
    } else if x >= m {
        x - m
    } else {
        x
    }) as usize
}

/// Refuses a cell array of the wrong length or with non-finite (or, if `positive`, non-positive) values.
fn check_cells(g: &Grid, name: &str, v: &[f64], positive: bool) -> Result<(), SchemeError> {
    if v.len() != g.len() {
        return Err(SchemeError::Setup(format!(
            "viscosity: {name} has {} values, the grid {} cells",
            v.len(),
            g.len()
        )));
    }
    if let Some((c, x)) = v.iter().enumerate().find(|(_, x)| !x.is_finite() || (positive && **x <= 0.0)) {
        let what = if positive { "positive and finite" } else { "finite" };
        return Err(SchemeError::Setup(format!("viscosity: {name}[{c}] = {x} must be {what}")));
    }
    Ok(())
}

/// Refuses face arrays of the wrong length.
fn check_lengths(g: &Grid, name: &str, v: &[Vec<f64>; 3]) -> Result<(), SchemeError> {
    for (a, f) in v.iter().enumerate() {
        if f.len() != g.len() {
            return Err(SchemeError::Setup(format!(
                "viscosity: {name}[{a}] has {} values, the grid {} cells",
                f.len(),
                g.len()
            )));
        }
    }
    Ok(())
}

/// Refuses face arrays of the wrong length or with non-finite values on the axes that move.
fn check_faces(g: &Grid, name: &str, v: &[Vec<f64>; 3]) -> Result<(), SchemeError> {
    check_lengths(g, name, v)?;
    for (a, f) in v.iter().enumerate().take(g.dims()) {
        if let Some((c, x)) = f.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SchemeError::Setup(format!("viscosity: {name}[{a}][{c}] = {x} must be finite")));
        }
    }
    Ok(())
}

/// The stress operator on one grid: edge viscosities and the stress work arrays.
struct Stress {
    grid: Grid,
    /// Per pair of [`PAIRS`]: edge extents (`n + 1` along a wall axis of the pair).
    ext: [[usize; 3]; 3],
    /// Per pair: `mu_e` on the edges [Pa s].
    mu_e: [Vec<f64>; 3],
    /// Cell viscosity [Pa s].
    mu: Vec<f64>,
    /// Normal stresses per axis at cell centres [Pa].
    tn: [Vec<f64>; 3],
    /// Shear stresses per pair on the edges [Pa].
    ts: [Vec<f64>; 3],
}

impl Stress {
    fn new(g: &Grid) -> Self {
        let d = g.dims();
        let ext = PAIRS.map(|(a, b)| {
            let mut e = g.n;
            for x in [a, b] {
                e[x] += g.bc[x].is_wall() as usize;
            }
            e
        });
        let edge_len = |p: usize| if PAIRS[p].1 < d { ext[p].iter().product() } else { 0 };
        let n = g.len();
        Stress {
            grid: g.clone(),
            ext,
            mu_e: [0, 1, 2].map(|p| vec![0.0; edge_len(p)]),
            mu: vec![0.0; n],
            tn: [0, 1, 2].map(|a| vec![0.0; if a < d { n } else { 0 }]),
            ts: [0, 1, 2].map(|p| vec![0.0; edge_len(p)]),
        }
    }

    /// Cell index along `axis` of a possibly out-of-range coordinate `x`: wrapped on a periodic
    /// axis, clamped at a wall.
    #[inline]
    fn cell_along(&self, axis: usize, x: isize) -> usize {
        let m = self.grid.n[axis] as isize;
        if self.grid.bc[axis] == Boundary::Periodic {
            wrap(x, m)
        } else {
            x.clamp(0, m - 1) as usize
        }
    }

    /// Stores `mu` and the arithmetic edge means.
    fn set_mu(&mut self, mu: &[f64]) {
        self.mu.copy_from_slice(mu);
        let mut mu_e = std::mem::take(&mut self.mu_e);
        let this = &*self;
        let g = &this.grid;
        for (p, &(a, b)) in PAIRS.iter().enumerate() {
            if b >= g.dims() {
                continue;
            }
            let e = this.ext[p];
            mu_e[p].par_chunks_mut(e[0]).enumerate().for_each(|(row, o)| {
                let q1 = row % e[1];
                let q2 = row / e[1];
                for (q0, v) in o.iter_mut().enumerate() {
                    let q = [q0 as isize, q1 as isize, q2 as isize];
                    let mut s = 0.0;
                    for da in [-1, 0] {
                        for db in [-1, 0] {
                            let mut c = [0usize; 3];
                            for x in 0..3 {
                                let off = if x == a {
                                    da
                                } else if x == b {
                                    db
                                } else {
                                    0
                                };
                                c[x] = this.cell_along(x, q[x] + off);
                            }
                            s += mu[g.idx(c[0], c[1], c[2])];
                        }
                    }
                    *v = 0.25 * s;
                }
            });
        }
        self.mu_e = mu_e;
    }

    /// Velocity of axis `x` at face index `q[x]` and cell indices `q[y]` for `y != x`, with
    /// the wall and ghost rules of the module doc.
    #[inline]
    fn face(&self, u: &[f64], x: usize, q: [isize; 3]) -> f64 {
        let g = &self.grid;
        // inside the grid and not a wall face: the stored value itself (the common case)
        let lo_x = (g.bc[x] != Boundary::Periodic) as isize;
        if q[0] >= if x == 0 { lo_x } else { 0 }
            && q[1] >= if x == 1 { lo_x } else { 0 }
            && q[2] >= if x == 2 { lo_x } else { 0 }
            && q[0] < g.n[0] as isize
            && q[1] < g.n[1] as isize
            && q[2] < g.n[2] as isize
        {
            return u[q[0] as usize + g.n[0] * (q[1] as usize + g.n[1] * q[2] as usize)];
        }
        let mut c = [0usize; 3];
        let mut sign = 1.0;
        for y in 0..3 {
            let m = g.n[y] as isize;
            let bc = g.bc[y];
            if bc == Boundary::Periodic {
                c[y] = wrap(q[y], m);
            } else if y == x {
                if q[y] <= 0 || q[y] >= m {
                    return 0.0;
                }
                c[y] = q[y] as usize;
            } else if q[y] < 0 || q[y] >= m {
                c[y] = q[y].clamp(0, m - 1) as usize;
                if bc == Boundary::NoSlip {
                    sign = -sign;
                }
            } else {
                c[y] = q[y] as usize;
            }
        }
        sign * u[g.idx(c[0], c[1], c[2])]
    }

    /// Whether the row of cells (or edges) with indices `j`, `k` along axes 1 and 2 lies at
    /// least one cell inside the grid on both axes that move (axis 2 only in 3D). On such a
    /// row every stencil of [`Stress::apply`] at `1 <= i <= n0 - 2` reads stored values only
    /// (no wrap, ghost or wall face), so the passes index the arrays directly there, with the
    /// same operands in the same order as [`Stress::face`] gives.
    #[inline]
    fn interior_row(&self, j: usize, k: usize) -> bool {
        let n = self.grid.n;
        n[0] >= 3 && j >= 1 && j + 2 <= n[1] && (self.grid.dims() == 2 || (k >= 1 && k + 2 <= n[2]))
    }

    /// `out = V(u)`; wall faces and the z field of a 2D grid get zero.
    fn apply(&mut self, u: [&[f64]; 3], out: [&mut [f64]; 3]) {
        let g = self.grid.clone();
        let d = g.dims();
        let h = g.h;
        let [n0, n1, _] = g.n;
        let mut tn = std::mem::take(&mut self.tn);
        let mut ts = std::mem::take(&mut self.ts);
        let this = &*self;
        // normal stresses at cell centres
        for (a, t) in tn.iter_mut().enumerate().take(d) {
            let ua = u[a];
            let sa = g.stride(a);
            t.par_chunks_mut(n0).enumerate().for_each(|(row, o)| {
                let j = row % n1;
                let k = row / n1;
                let generic = |i: usize| {
                    let c = [i as isize, j as isize, k as isize];
                    let mut hi = c;
                    hi[a] += 1;
                    2.0 * this.mu[i + n0 * row] * (this.face(ua, a, hi) - this.face(ua, a, c)) / h
                };
                if this.interior_row(j, k) {
                    o[0] = generic(0);
                    for i in 1..n0 - 1 {
                        let ci = i + n0 * row;
                        o[i] = 2.0 * this.mu[ci] * (ua[ci + sa] - ua[ci]) / h;
                    }
                    o[n0 - 1] = generic(n0 - 1);
                } else {
                    for (i, v) in o.iter_mut().enumerate() {
                        *v = generic(i);
                    }
                }
            });
        }
        // shear stresses on the edges
        for (p, &(a, b)) in PAIRS.iter().enumerate() {
            if b >= d {
                continue;
            }
            let e = this.ext[p];
            let mu_e = &this.mu_e[p];
            let (ua, ub) = (u[a], u[b]);
            let (sa, sb) = (g.stride(a), g.stride(b));
            ts[p].par_chunks_mut(e[0]).enumerate().for_each(|(row, o)| {
                let q1 = row % e[1];
                let q2 = row / e[1];
                let generic = |q0: usize| {
                    let q = [q0 as isize, q1 as isize, q2 as isize];
                    let mut qb = q;
                    qb[b] -= 1;
                    let mut qa = q;
                    qa[a] -= 1;
                    let gamma =
                        (this.face(ua, a, q) - this.face(ua, a, qb) + this.face(ub, b, q) - this.face(ub, b, qa)) / h;
                    mu_e[q0 + e[0] * row] * gamma
                };
                if this.interior_row(q1, q2) {
                    o[0] = generic(0);
                    let cell_row = n0 * (q1 + n1 * q2);
                    for q0 in 1..n0 - 1 {
                        let cq = q0 + cell_row;
                        let gamma = (ua[cq] - ua[cq - sb] + ub[cq] - ub[cq - sa]) / h;
                        o[q0] = mu_e[q0 + e[0] * row] * gamma;
                    }
                    for (q0, v) in o.iter_mut().enumerate().skip(n0 - 1) {
                        *v = generic(q0);
                    }
                } else {
                    for (q0, v) in o.iter_mut().enumerate() {
                        *v = generic(q0);
                    }
                }
            });
        }
        // divergence back onto the faces
        for (a, o) in out.into_iter().enumerate() {
            if a >= d {
                o.fill(0.0);
                continue;
            }
            let tn_a = &tn[a];
            let ts = &ts;
            let sa = g.stride(a);
            o.par_chunks_mut(n0).enumerate().for_each(|(row, o)| {
                let j = row % n1;
                let k = row / n1;
                let generic = |i: usize| {
                    let c = [i, j, k];
                    if g.is_wall_face(c, a) {
                        return 0.0;
                    }
                    let ci = i + n0 * row;
                    // a non-wall face has a low cell: wrapped only on a periodic axis
                    let lo = if c[a] == 0 { ci + (g.n[a] - 1) * sa } else { ci - sa };
                    let mut s = tn_a[ci] - tn_a[lo];
                    for (p, &(pa, pb)) in PAIRS.iter().enumerate() {
                        if pb >= d || (pa != a && pb != a) {
                            continue;
                        }
                        let b = if pa == a { pb } else { pa };
                        let e = this.ext[p];
                        let at = |x: [usize; 3]| x[0] + e[0] * (x[1] + e[1] * x[2]);
                        let mut hi = c;
                        hi[b] += 1;
                        if hi[b] == g.n[b] && g.bc[b] == Boundary::Periodic {
                            hi[b] = 0;
                        }
                        s += ts[p][at(hi)] - ts[p][at(c)];
                    }
                    s / h
                };
                if this.interior_row(j, k) {
                    // per pair holding `a`, in the order of PAIRS: (shear array, edge stride
                    // along the other axis, edge index of (0, j, k))
                    let mut pairs: [(&[f64], usize, usize); 2] = [(&[], 0, 0); 2];
                    let mut m = 0;
                    for (p, &(pa, pb)) in PAIRS.iter().enumerate() {
                        if pb >= d || (pa != a && pb != a) {
                            continue;
                        }
                        let b = if pa == a { pb } else { pa };
                        let e = this.ext[p];
                        let es = [1, e[0], e[0] * e[1]][b];
                        pairs[m] = (&ts[p][..], es, e[0] * (j + e[1] * k));
                        m += 1;
                    }
                    let pairs = &pairs[..m];
                    o[0] = generic(0);
                    for i in 1..n0 - 1 {
                        let ci = i + n0 * row;
                        let mut s = tn_a[ci] - tn_a[ci - sa];
                        for &(t, es, base) in pairs {
                            let at = base + i;
                            s += t[at + es] - t[at];
                        }
                        o[i] = s / h;
                    }
                    o[n0 - 1] = generic(n0 - 1);
                } else {
                    for (i, v) in o.iter_mut().enumerate() {
                        *v = generic(i);
                    }
                }
            });
        }
        self.tn = tn;
        self.ts = ts;
    }

    /// The stress part of `diag(A)` = `-dV_a(face) / du_a(face)` on the unknowns of axes
    /// `0..dims`, flat `a * N + c` (values on wall faces are left as computed and unused).
    fn diagonal(&self, out: &mut [f64]) {
        let g = &self.grid;
        let n = g.len();
        let h2 = g.h * g.h;
        for a in 0..g.dims() {
            for c in 0..n {
                let cc = g.cell(c);
                if g.is_wall_face(cc, a) {
                    out[a * n + c] = 0.0;
                    continue;
                }
                let lo = g.neighbour(c, a, -1).expect("a non-wall face has a low cell");
                let mut s = 2.0 * (self.mu[c] + self.mu[lo]);
                for (p, &(pa, pb)) in PAIRS.iter().enumerate() {
                    if pb >= g.dims() || (pa != a && pb != a) {
                        continue;
                    }
                    let b = if pa == a { pb } else { pa };
                    let e = self.ext[p];
                    let at = |x: [usize; 3]| x[0] + e[0] * (x[1] + e[1] * x[2]);
                    // a wall edge: no slip doubles the weight, free slip removes it
                    let wall = match g.bc[b] {
                        Boundary::Periodic => 1.0,
                        Boundary::NoSlip => 2.0,
                        Boundary::FreeSlip => 0.0,
                    };
                    let mut hi = cc;
                    hi[b] += 1;
                    let w_hi = if hi[b] == g.n[b] {
                        if g.bc[b] == Boundary::Periodic {
                            hi[b] = 0;
                        }
                        wall
                    } else {
                        1.0
                    };
                    let w_lo = if cc[b] == 0 { wall } else { 1.0 };
                    s += w_hi * self.mu_e[p][at(hi)] + w_lo * self.mu_e[p][at(cc)];
                }
                out[a * n + c] = s / h2;
            }
        }
    }
}

#[cfg(test)]
mod tests;
