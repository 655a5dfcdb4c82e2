//! Pair weights corrected so that the conduction operator is consistent on any particle
//! arrangement, and stays conservative, pairwise symmetric and bounded (ours).
//!
//! The Cleary–Monaghan operator of [`super`] gives every pair the symmetric weight
//! `g_ab = -F_ab >= 0` [1/m^5] and reads `lap T(x_a) ~ 2 sum_b V_b w_ab (T_b - T_a)` with
//! `w_ab = g_ab`. Expanding `T_b - T_a` about `x_a` (`r_ab = x_a - x_b`, the displacement from
//! the image of `b` to `a`) gives what the weights need at every particle:
//!
//! ```text
//! m_a = sum_b V_b w_ab r_ab              = 0    (first moment, 3 conditions)
//! M_a = sum_b V_b w_ab |r_ab|^2          = 3    (trace of the second moment, 1 condition)
//! ```
//!
//! On a lattice `m_a` vanishes by symmetry and a scalar normalisation fixes `M_a`
//! (`normalisation = "current"`); on a disordered arrangement `m_a` is of order
//! `disorder / h` and the operator returns a gradient term of order one that does not fall with
//! the spacing. With both conditions the operator is exact for linear fields and for isotropic
//! quadratics; the anisotropic part of the second moment is left (the nine conditions of the
//! full second moment make the solve below ill-conditioned: smooth multiplier fields whose
//! first- and second-moment parts cancel leave the weights nearly unchanged).
//!
//! The weights are those nearest the kernel's in the relative entropy
//! `sum_pairs w log(w / g) - w + g` that meet the four conditions at every particle. The
//! minimiser has the form
//!
//! ```text
//! w_ab = g_ab exp(s_ab),    s_ab = V_b phi(r_ab) . mu_a + V_a phi(r_ba) . mu_b,
//! phi(r) = (r_x, r_y, r_z, |r|^2),
//! ```
//!
//! positive whatever the multipliers, so the explicit step stays a convex combination below
//! [`PairSums::bounded_dt`]. `mu_a` are the four Lagrange multipliers of particle `a` and
//! `r_ba` the same pair's displacement seen from `b`: `-r_ab` through a periodic image, while
//! through a mirror image (an adiabatic wall) the mirrored components keep their sign.
//! `s_ab = s_ba` bit for bit (the same two products, added in the other order), so
//! `Q_ab = -Q_ba` as with the kernel's weights: energy is conserved to round-off. The
//! multipliers minimise the convex dual `sum_pairs w_ab(mu) - sum_a mu_a . target`: Newton
//! steps, each solving `J d = target - moments` with `J = C W C^T` (C the conditions' pair
//! coefficients, W the current weights; symmetric, positive semi-definite) by conjugate
//! gradients preconditioned by each particle's own 4 x 4 block, started from the last
//! solve's multipliers, until the largest residual is below `tolerance` (first moments scaled
//! by `h_a`, so all four are dimensionless).
//!
//! The pairs of one arrangement are listed once ([`Pairs`]) and every pass of the solve and
//! the exchange runs over the lists, particle by particle in a fixed order: the same bits
//! whatever the number of threads.
//!
//! Deriving pairwise-symmetric weights from one global algebraic problem follows the idea of
//! Trask, Bochev & Perego's virtual face moments (A conservative, consistent, and scalable
//! meshfree mimetic method, arXiv:1903.04621); the conditions, the entropy form (as in the
//! local maximum-entropy approximants of Arroyo & Ortiz, Int. J. Numer. Meth. Engng 65, 2006)
//! and the solver are ours.

// the 4 x 4 blocks and the four moments read as the formulas with indices
#![allow(clippy::needless_range_loop)]

use super::{Operator, PairSums, ParticleView, Workspace};
use crate::kernel::pair_h;
use crate::mesh::Boundary;
use crate::neighbours::image_displacement;
use crate::profile::{Part, Stamp};
use crate::SchemeError;
use rayon::prelude::*;
use std::sync::Mutex;

/// Conditions (and multipliers) per particle.
pub const K: usize = 4;

/// What the moments of a particle must be: `m = 0`, `M = 3`.
const TARGET: [f64; K] = [0.0, 0.0, 0.0, 3.0];

/// Entries of a symmetric 4 x 4 block (upper triangle).
const BLOCK: usize = K * (K + 1) / 2;

/// The Newton steps one solve takes at most.
const NEWTON_STEPS: usize = 50;

/// The moment functions of a displacement `r` [m, m^2].
#[inline(always)]
fn phi(r: [f64; 3]) -> [f64; K] {
    [r[0], r[1], r[2], r[0] * r[0] + r[1] * r[1] + r[2] * r[2]]
}

#[inline(always)]
fn dot(a: &[f64; K], b: &[f64; K]) -> f64 {
    let mut s = 0.0;
    for k in 0..K {
        s += a[k] * b[k];
    }
    s
}

/// The axes through which the displacement `d` from the image of `b` to `a` passes a mirror
/// (`walls[k]` and `d` is not the direct displacement), bit `k` for axis `k`. Seen from `b`
/// the pair's displacement keeps those components and negates the others (both exact, so
/// seen from `b` the same axes are mirrored and the reverse of the reverse is `d`, bit for bit).
#[inline(always)]
fn mirrored_axes(s: &ParticleView, a: usize, b: usize, d: [f64; 3], walls: [bool; 3]) -> u8 {
    let pos = [s.x, s.y, s.z];
    let mut m = 0;
    for k in 0..3 {
        let direct = image_displacement(pos[k][a], pos[k][b], -1.0, 0.0);
        if walls[k] && d[k].to_bits() != direct.to_bits() {
            m |= 1 << k;
        }
    }
    m
}

/// One listed pair of a particle `a`: the neighbour (original index), the axes through which
/// the image of `b` is a mirror (bit `k` for axis `k`), the kernel's `F_ab` [1/m^5] and the
/// moment functions of the pair seen from `a` (48 bytes).
#[derive(Clone, Copy, Debug)]
struct Pair {
    b: u32,
    mirrored: u8,
    f: f64,
    pa: [f64; K],
}

impl Pair {
    /// The moment functions seen from `b`, `phi(r_ba)`: the first moments negated except on
    /// the mirrored axes, `|r|^2` the same (a sign changes no bit of a square), so exactly
    /// `phi` of [`reverse`]'s displacement.
    #[inline(always)]
    fn pb(&self) -> [f64; K] {
        let s = |k: usize| if self.mirrored & (1 << k) != 0 { self.pa[k] } else { -self.pa[k] };
        [s(0), s(1), s(2), self.pa[3]]
    }
}

/// Every pair inside the support on one arrangement, particle by particle (original order):
/// particle `a`'s are `list[start[a]..start[a + 1]]`, in the neighbour search's order.
#[derive(Clone, Debug, Default)]
pub struct Pairs {
    start: Vec<usize>,
    list: Vec<Pair>,
    /// The positions the lists were built on (bits), so that a pass elsewhere builds anew.
    pos: [Vec<u64>; 3],
}

impl Pairs {
    fn build(op: &Operator, ws: &mut Workspace, p: &ParticleView, walls: [bool; 3]) -> Self {
        let n = p.x.len();
        let slots: Vec<Mutex<Vec<Pair>>> = (0..n).map(|_| Mutex::new(Vec::new())).collect();
        ws.gather_lists::<1, true, true, _>("moment lists", p, |s, a, nb| {
            let mut own = Vec::with_capacity(nb.b.len());
            for k in 0..nb.b.len() {
                let (b, r2) = (nb.b[k] as usize, nb.r2[k]);
                let h = pair_h(s.h[a], s.h[b]);
                if r2 >= 4.0 * h * h {
                    continue;
                }
                let d = [nb.d[0][k], nb.d[1][k], nb.d[2][k]];
                own.push(Pair {
                    b: b as u32,
                    mirrored: mirrored_axes(s, a, b, d, walls),
                    f: op.grad_over_r(r2, h),
                    pa: phi(d),
                });
            }
            let count = own.len() as u64;
            // each sorted particle is evaluated once, by one thread
            *slots[a].lock().unwrap() = own;
            ([0.0], count)
        });
        // sorted to original order
        let order = &ws.cells.order;
        let mut by_original: Vec<Vec<Pair>> = vec![Vec::new(); n];
        for (sorted, slot) in slots.into_iter().enumerate() {
            let mut l = slot.into_inner().unwrap();
            for e in &mut l {
                e.b = order[e.b as usize];
            }
            by_original[order[sorted] as usize] = l;
        }
        let mut start = Vec::with_capacity(n + 1);
        start.push(0);
        let mut list = Vec::with_capacity(by_original.iter().map(Vec::len).sum());
        for l in by_original {
            list.extend_from_slice(&l);
            start.push(list.len());
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect();
        Self { start, list, pos: [bits(p.x), bits(p.y), bits(p.z)] }
    }

    fn fits(&self, p: &ParticleView) -> bool {
        let same = |a: &[u64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| *x == y.to_bits());
        same(&self.pos[0], p.x) && same(&self.pos[1], p.y) && same(&self.pos[2], p.z)
    }

    /// The pairs listed (each unordered pair twice, once from each side).
    pub fn len(&self) -> usize {
        self.list.len()
    }

    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }

    /// `out[a] = sum over a's pairs of term(a, pair)`, in list order, particle by particle.
    fn per_particle<const N: usize>(&self, term: impl Fn(usize, &Pair) -> [f64; N] + Sync) -> Vec<[f64; N]> {
        (0..self.start.len() - 1)
            .into_par_iter()
            .map(|a| {
                let mut sum = [0.0; N];
                for e in &self.list[self.start[a]..self.start[a + 1]] {
                    let t = term(a, e);
                    for k in 0..N {
                        sum[k] += t[k];
                    }
                }
                sum
            })
            .collect()
    }
}

/// The multipliers of the corrected weights and the pairs of the arrangement they were solved on.
#[derive(Clone, Debug)]
pub struct MomentWeights {
    /// `mu_a`, original particle order (`[1/m]` for the first three, `[1/m^2]` the last, per
    /// `m^3` of volume: `s_ab` is dimensionless).
    pub mu: Vec<[f64; K]>,
    /// Which axes are walls (their images are mirrors).
    walls: [bool; 3],
    /// The largest scaled residual a solve stops at.
    pub tolerance: f64,
    /// The most conjugate-gradient iterations of one Newton step.
    pub max_iterations: usize,
    /// Conjugate-gradient iterations and Newton steps of the last solve.
    pub iterations: usize,
    pub newton_steps: usize,
    /// The largest scaled residual the last solve reached.
    pub residual: f64,
    pub(crate) pairs: Pairs,
}

/// `s_ab` of a listed pair of `a` with multipliers `mu` and volumes `v`.
#[inline(always)]
fn exponent(mu: &[[f64; K]], v: &[f64], a: usize, e: &Pair) -> f64 {
    let b = e.b as usize;
    v[b] * dot(&e.pa, &mu[a]) + v[a] * dot(&e.pb(), &mu[b])
}

impl MomentWeights {
    /// No correction yet (`mu = 0`: the kernel's weights) for `n` particles in a box with
    /// boundaries `bc`.
    pub fn new(n: usize, bc: [Boundary; 3], tolerance: f64, max_iterations: usize) -> Self {
        Self {
            mu: vec![[0.0; K]; n],
            walls: bc.map(|b| b == Boundary::Wall),
            tolerance,
            max_iterations,
            iterations: 0,
            newton_steps: 0,
            residual: f64::NAN,
            pairs: Pairs::default(),
        }
    }

    /// The pairs of `p`, listed anew unless they are those of the last pass.
    fn list(&mut self, op: &Operator, ws: &mut Workspace, p: &ParticleView) {
        if !(self.pairs.fits(p) && self.pairs.start.len() == p.x.len() + 1) {
            self.pairs = Pairs::build(op, ws, p, self.walls);
        }
    }

    /// The moments `(m_a, M_a)` of the corrected weights at every particle (original order):
    /// `TARGET` when exact.
    pub fn moments(&mut self, op: &Operator, ws: &mut Workspace, p: &ParticleView) -> Vec<[f64; K]> {
        self.list(op, ws, p);
        self.moments_listed(p.volume)
    }

    fn moments_listed(&self, v: &[f64]) -> Vec<[f64; K]> {
        let mu = &self.mu;
        self.pairs.per_particle::<K>(|a, e| {
            let w = v[e.b as usize] * (-e.f) * exponent(mu, v, a, e).exp();
            e.pa.map(|x| w * x)
        })
    }

    /// The full second moment `S_a = sum_b V_b w_ab r_ab r_ab^T` of the corrected weights at
    /// every particle (original order), as `[xx, yy, zz, xy, xz, yz]`: the weights hold its
    /// trace at 3, not its anisotropic part (the identity when the operator is exact for every
    /// quadratic).
    pub fn second_moments(&mut self, op: &Operator, ws: &mut Workspace, p: &ParticleView) -> Vec<[f64; 6]> {
        self.list(op, ws, p);
        let (mu, v) = (&self.mu, p.volume);
        self.pairs.per_particle::<6>(|a, e| {
            let w = v[e.b as usize] * (-e.f) * exponent(mu, v, a, e).exp();
            let r = [e.pa[0], e.pa[1], e.pa[2]];
            [r[0] * r[0], r[1] * r[1], r[2] * r[2], r[0] * r[1], r[0] * r[2], r[1] * r[2]].map(|x| w * x)
        })
    }

    /// The least and largest weight factor `exp(s_ab)` over the pairs the kernel weighs.
    pub fn factor_range(&mut self, op: &Operator, ws: &mut Workspace, p: &ParticleView) -> (f64, f64) {
        self.list(op, ws, p);
        let (mu, v) = (&self.mu, p.volume);
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        for a in 0..self.pairs.start.len() - 1 {
            for e in &self.pairs.list[self.pairs.start[a]..self.pairs.start[a + 1]] {
                if e.f < 0.0 && e.b as usize != a {
                    let x = exponent(mu, v, a, e).exp();
                    range = (range.0.min(x), range.1.max(x));
                }
            }
        }
        range
    }

    /// Solve for the multipliers on the arrangement `p` (smoothing lengths `p.h`), from the
    /// last ones. Fails where a particle's neighbours cannot carry the conditions, or where
    /// the solve does not reach the tolerance.
    pub fn solve(&mut self, op: &Operator, ws: &mut Workspace, p: &ParticleView) -> Result<(), SchemeError> {
        let n = p.x.len();
        if self.mu.len() != n {
            self.mu = vec![[0.0; K]; n];
        }
        self.list(op, ws, p);
        let v = p.volume;
        let scale: Vec<[f64; K]> = p.h.iter().map(|&h| [h, h, h, 1.0]).collect();
        let worst = |r: &[[f64; K]]| {
            r.iter().zip(&scale).fold(0.0f64, |m, (r, s)| (0..K).fold(m, |m, k| m.max((r[k] * s[k]).abs())))
        };
        let residual_of = |w: &Self| -> Vec<[f64; K]> {
            w.moments_listed(v).iter().map(|m| std::array::from_fn(|k| TARGET[k] - m[k])).collect()
        };
        let inner = |a: &[[f64; K]], b: &[[f64; K]]| a.iter().zip(b).map(|(a, b)| dot(a, b)).sum::<f64>();
        // the solve's passes over the listed pairs, each timed with the pairs it visited
        let pairs_listed = self.pairs.len() as u64;
        let timed = |ws: &mut Workspace, phase: &'static str, t: Stamp, passes: u64| {
            if let Some(secs) = t.elapsed() {
                ws.profile.add(phase, Part::Pairs, secs, passes * pairs_listed);
            }
        };
        let t0 = ws.profile.stamp();
        let mut r = residual_of(self);
        timed(ws, "moment residual", t0, 1);
        let mut res = worst(&r);
        let (mut iterations, mut steps) = (0, 0);
        while res > self.tolerance {
            if !res.is_finite() {
                return Err(SchemeError::Setup("moment-corrected weights: a moment is not finite".into()));
            }
            if steps == NEWTON_STEPS {
                break;
            }
            steps += 1;
            let t0 = ws.profile.stamp();
            // the weights of this Newton step, and each particle's own block of J
            let (mu, pairs) = (&self.mu, &self.pairs);
            let w: Vec<f64> = (0..n)
                .into_par_iter()
                .flat_map_iter(|a| {
                    pairs.list[pairs.start[a]..pairs.start[a + 1]]
                        .iter()
                        .map(move |e| -e.f * exponent(mu, v, a, e).exp())
                })
                .collect();
            let blocks: Vec<[f64; BLOCK]> = (0..n)
                .into_par_iter()
                .map(|a| {
                    let mut out = [0.0; BLOCK];
                    for (j, e) in pairs.list[pairs.start[a]..pairs.start[a + 1]].iter().enumerate() {
                        let vb = v[e.b as usize];
                        let c = vb * vb * w[pairs.start[a] + j];
                        let mut q = 0;
                        for i in 0..K {
                            for k in i..K {
                                out[q] += c * e.pa[i] * e.pa[k];
                                q += 1;
                            }
                        }
                    }
                    out
                })
                .collect();
            let mut factors = Vec::with_capacity(n);
            for (i, b) in blocks.iter().enumerate() {
                factors.push(cholesky(b).ok_or_else(|| {
                    SchemeError::Setup(format!(
                        "moment-corrected weights: the neighbours of particle {i} do not span the moments \
                         (too few neighbours, or an axis without any)"
                    ))
                })?);
            }
            let apply = |x: &[[f64; K]]| -> Vec<[f64; K]> {
                (0..n)
                    .into_par_iter()
                    .map(|a| {
                        let mut sum = [0.0; K];
                        for (j, e) in pairs.list[pairs.start[a]..pairs.start[a + 1]].iter().enumerate() {
                            let b = e.b as usize;
                            let c =
                                v[b] * w[pairs.start[a] + j] * (v[b] * dot(&e.pa, &x[a]) + v[a] * dot(&e.pb(), &x[b]));
                            for k in 0..K {
                                sum[k] += c * e.pa[k];
                            }
                        }
                        sum
                    })
                    .collect()
            };
            let precondition =
                |r: &[[f64; K]]| -> Vec<[f64; K]> { r.iter().zip(&factors).map(|(r, l)| chol_solve(l, r)).collect() };
            timed(ws, "moment Newton weights and blocks", t0, 2);
            let t0 = ws.profile.stamp();
            // conjugate gradients for J d = r, to a hundredth of the Newton residual
            let mut d = vec![[0.0; K]; n];
            let mut rc = r.clone();
            let mut z = precondition(&rc);
            let mut dir = z.clone();
            let mut rz = inner(&rc, &z);
            let goal = (0.01 * res).max(0.5 * self.tolerance);
            let mut cg = 0;
            while worst(&rc) > goal && cg < self.max_iterations {
                let q = apply(&dir);
                let alpha = rz / inner(&dir, &q);
                for ((d, p), (r, q)) in d.iter_mut().zip(&dir).zip(rc.iter_mut().zip(&q)) {
                    for k in 0..K {
                        d[k] += alpha * p[k];
                        r[k] -= alpha * q[k];
                    }
                }
                z = precondition(&rc);
                let rz_new = inner(&rc, &z);
                let beta = rz_new / rz;
                rz = rz_new;
                for (p, z) in dir.iter_mut().zip(&z) {
                    for k in 0..K {
                        p[k] = z[k] + beta * p[k];
                    }
                }
                cg += 1;
            }
            iterations += cg;
            timed(ws, "moment conjugate gradients", t0, cg as u64);
            // the Newton step, halved until the residual falls
            let old = self.mu.clone();
            let mut t = 1.0;
            loop {
                let t0 = ws.profile.stamp();
                for ((m, o), d) in self.mu.iter_mut().zip(&old).zip(&d) {
                    for k in 0..K {
                        m[k] = o[k] + t * d[k];
                    }
                }
                let r_new = residual_of(self);
                timed(ws, "moment residual", t0, 1);
                let res_new = worst(&r_new);
                if res_new < res || t < 1e-3 {
                    r = r_new;
                    res = res_new;
                    break;
                }
                t *= 0.5;
            }
        }
        self.iterations = iterations;
        self.newton_steps = steps;
        self.residual = res;
        if res > self.tolerance {
            // where it is, and which condition: the first moment's (scaled by h) or the trace's
            let (at, k) = (0..n)
                .flat_map(|a| (0..K).map(move |k| (a, k)))
                .max_by(|&(a, k), &(b, j)| (r[a][k] * scale[a][k]).abs().total_cmp(&(r[b][j] * scale[b][j]).abs()))
                .expect("at least one particle");
            let what = if k < 3 { "first moment" } else { "second moment's trace" };
            let links = self.pairs.start[at + 1] - self.pairs.start[at];
            return Err(SchemeError::Setup(format!(
                "moment-corrected weights: the solve stopped at {steps} Newton steps ({iterations} iterations) with a \
                 largest residual of {res:.3e} (tolerance {:.1e}), in the {what} of particle {at} at ({:.6e}, {:.6e}, \
                 {:.6e}) m, {links} pairs listed",
                self.tolerance, p.x[at], p.y[at], p.z[at]
            )));
        }
        Ok(())
    }

    /// Heat received by every particle and its conductance (as [`Operator::pair_sums`]) with
    /// the corrected weights.
    pub fn pair_sums(&mut self, op: &Operator, ws: &mut Workspace, p: &ParticleView) -> PairSums {
        self.list(op, ws, p);
        let t0 = ws.profile.stamp();
        let (mu, v) = (&self.mu, p.volume);
        let sums = self.pairs.per_particle::<2>(|a, e| {
            let b = e.b as usize;
            let w = (v[a] * v[b]) * op.pair_conductivity_of(p, a, b) * (e.f * exponent(mu, v, a, e).exp());
            // an image of the particle itself exchanges nothing and adds no conductance
            [w * (p.t[a] - p.t[b]), if a == b { 0.0 } else { -w }]
        });
        if let Some(secs) = t0.elapsed() {
            ws.profile.add("moment exchange", Part::Pairs, secs, self.pairs.len() as u64);
        }
        PairSums {
            heat: sums.iter().map(|q| q[0]).collect(),
            conductance: sums.iter().map(|q| q[1]).collect(),
            pairs: self.pairs.len() as u64,
        }
    }
}

/// The lower Cholesky factor (row-major, full 4 x 4) of a symmetric block given by its upper
/// triangle; `None` where it is not positive definite.
fn cholesky(u: &[f64; BLOCK]) -> Option<[[f64; K]; K]> {
    let mut a = [[0.0; K]; K];
    let mut e = 0;
    for i in 0..K {
        for j in i..K {
            a[i][j] = u[e];
            a[j][i] = u[e];
            e += 1;
        }
    }
    let mut l = [[0.0; K]; K];
    for j in 0..K {
        let mut d = a[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if d.is_nan() || d <= 1e-12 * a[j][j].abs() || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..K {
            let mut v = a[i][j];
            for k in 0..j {
                v -= l[i][k] * l[j][k];
            }
            l[i][j] = v / d;
        }
    }
    Some(l)
}

/// `x` with `L L^T x = r`.
fn chol_solve(l: &[[f64; K]; K], r: &[f64; K]) -> [f64; K] {
    let mut y = [0.0; K];
    for i in 0..K {
        let mut v = r[i];
        for k in 0..i {
            v -= l[i][k] * y[k];
        }
        y[i] = v / l[i][i];
    }
    let mut x = [0.0; K];
    for i in (0..K).rev() {
        let mut v = y[i];
        for k in i + 1..K {
            v -= l[k][i] * x[k];
        }
        x[i] = v / l[i][i];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::ThermalKernel;
    use crate::sph_conduction::{CloseRange, ConductivityMean};

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A listed pair takes the 48 bytes the memory estimate counts (`schemes::MOMENT_BYTES`).
    #[test]
    fn a_listed_pair_takes_48_bytes() {
        assert_eq!(std::mem::size_of::<Pair>(), 48);
    }

    /// Unequal volumes and smoothing lengths, jittered, two phases, walls in x: the solve meets
    /// the four conditions at every particle, every weight stays positive, and the corrected
    /// exchange conserves heat (the pair terms cancel to round-off).
    /// Jittered particles of unequal volumes and smoothing lengths (10 x 10 x 3), two phases,
    /// walls in x, and the operator and workspace the tests solve them with.
    struct Jittered {
        x: Vec<f64>,
        y: Vec<f64>,
        z: Vec<f64>,
        v: Vec<f64>,
        t: Vec<f64>,
        ph: Vec<u8>,
        h: Vec<f64>,
        c: Vec<f64>,
    }

    const WALLS_IN_X: [Boundary; 3] = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];

    impl Jittered {
        fn new() -> Self {
            let n = 10;
            let dx = 1.0 / n as f64;
            let (mut x, mut y, mut z, mut v, mut t, mut ph) = (vec![], vec![], vec![], vec![], vec![], vec![]);
            let mut seed = 3;
            for i in 0..n {
                for j in 0..n {
                    for k in 0..3 {
                        x.push((i as f64 + 0.5 + 0.4 * (lcg(&mut seed) - 0.5)) * dx);
                        y.push((j as f64 + 0.5 + 0.4 * (lcg(&mut seed) - 0.5)) * dx);
                        z.push((k as f64 + 0.5 + 0.4 * (lcg(&mut seed) - 0.5)) * dx);
                        v.push(dx * dx * dx * (0.8 + 0.4 * lcg(&mut seed)));
                        t.push(300.0 + 20.0 * lcg(&mut seed));
                        ph.push(u8::from(i >= n / 2));
                    }
                }
            }
            let h: Vec<f64> = v.iter().map(|v| 1.2 * v.cbrt()).collect();
            let c = vec![1.0; x.len()];
            Self { x, y, z, v, t, ph, h, c }
        }

        fn view(&self) -> ParticleView<'_> {
            let (x, y, z, t, volume, h, cn, phase) =
                (&self.x, &self.y, &self.z, &self.t, &self.v, &self.h, &self.c, &self.ph);
            ParticleView { x, y, z, t, volume, h, cn, phase, depth: &[] }
        }

        fn operator_and_workspace(&self) -> (Operator, Workspace) {
            let op = Operator::new(
                ThermalKernel { c_n: 1.0, q_cut: 0.1 },
                CloseRange::Cut,
                &[0.3, 2.0],
                ConductivityMean::Harmonic,
            );
            let hmax = self.h.iter().cloned().fold(0.0, f64::max);
            (op, Workspace::new([1.0, 1.0, 0.3], WALLS_IN_X, ThermalKernel::support(hmax)).unwrap())
        }
    }

    #[test]
    fn solve_meets_the_conditions_and_the_exchange_conserves() {
        let p = Jittered::new();
        let (view, h, np) = (p.view(), &p.h, p.x.len());
        let (op, mut ws) = p.operator_and_workspace();
        let mut w = MomentWeights::new(np, WALLS_IN_X, 1e-10, 500);
        w.solve(&op, &mut ws, &view).unwrap();
        let m = w.moments(&op, &mut ws, &view);
        for (a, m) in m.iter().enumerate() {
            let first = m[0].abs().max(m[1].abs()).max(m[2].abs()) * h[a];
            assert!(first <= 1e-10 && (m[3] - 3.0).abs() <= 1e-10, "particle {a}: moments {m:?}");
        }
        let (lo, hi) = w.factor_range(&op, &mut ws, &view);
        // positive by construction; how far they move from the kernel's is the check
        // (measured 0.414 to 2.79; bounds with a factor of about 2 on each side)
        assert!(lo > 0.2 && hi < 5.0, "factors {lo} to {hi}");
        let sums = w.pair_sums(&op, &mut ws, &view);
        let total: f64 = sums.heat.iter().sum();
        let scale: f64 = sums.heat.iter().map(|q| q.abs()).sum();
        assert!(total.abs() <= 1e-13 * scale, "net heat {total:.3e} of {scale:.3e}");
    }

    /// A solve that cannot reach its tolerance fails naming the particle with the largest
    /// scaled residual, the condition it is in and where the particle is.
    #[test]
    fn a_solve_that_stops_short_names_the_particle_and_the_condition() {
        let p = Jittered::new();
        let (view, h, x, np) = (p.view(), &p.h, &p.x, p.x.len());
        let (op, mut ws) = p.operator_and_workspace();
        // one conjugate-gradient iteration per Newton step cannot reach 1e-14
        let mut w = MomentWeights::new(np, WALLS_IN_X, 1e-14, 1);
        let msg = w.solve(&op, &mut ws, &view).unwrap_err().to_string();
        let at: usize = msg
            .split("of particle ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|s| s.parse().ok())
            .unwrap_or_else(|| panic!("no particle named: {msg}"));
        // the named particle holds the largest scaled residual of the multipliers the solve stopped at
        let m = w.moments(&op, &mut ws, &view);
        let scaled = |a: usize| {
            let r: [f64; K] = std::array::from_fn(|k| (TARGET[k] - m[a][k]) * if k < 3 { h[a] } else { 1.0 });
            r.iter().fold(0.0f64, |s, x| s.max(x.abs()))
        };
        let largest = (0..np).map(scaled).fold(0.0f64, f64::max);
        assert_eq!(scaled(at), largest, "{msg}");
        // and the condition named is the one that holds it at that particle
        let k = (0..K)
            .max_by(|&i, &j| {
                let r = |k: usize| ((TARGET[k] - m[at][k]) * if k < 3 { h[at] } else { 1.0 }).abs();
                r(i).total_cmp(&r(j))
            })
            .unwrap();
        let what = if k < 3 { "in the first moment of" } else { "in the second moment's trace of" };
        assert!(msg.contains(what) && msg.contains(&format!("({:.6e}, ", x[at])), "{msg}");
    }
}
