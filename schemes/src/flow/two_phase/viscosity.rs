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
mod tests {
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
                    v += fm.d(x, ord(b, None)) * strain
                        + m * (fu[a].d(x, ord(b, Some(b))) + fu[b].d(x, ord(a, Some(b))));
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
            let err =
                (0..dims).flat_map(|x| u[x].iter().zip(&expected[x]).map(|(p, q)| (p - q).abs())).fold(0.0, f64::max);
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
        assert!(
            matches!(stress_divergence(&g, &mu[..3], &u, &mut out), Err(SchemeError::Setup(m)) if m.contains("mu"))
        );
    }
}
