//! Uniform Cartesian mesh, boundary kinds per axis, and staggered (MAC) face velocities.
//!
//! Units: lengths in m, velocities in m/s. The mesh spans `[0, len[a]]` along each axis `a`
//! (x = 0, y = 1, z = 2) with `n[a]` cells. Cell `(i, j, k)` has its centre at
//! `((i + 1/2) dx, (j + 1/2) dy, (k + 1/2) dz)`.
//!
//! Face velocities live on the faces normal to their component: `u` on x-faces at
//! `(i dx, (j + 1/2) dy, (k + 1/2) dz)` for `i = 0..=nx`, and likewise `v`, `w`. On a periodic
//! axis face `n` is the same face as face `0` and holds the same value. Analytic fields are
//! sampled onto the faces; particles see the trilinear interpolant of the face values, which is
//! the same path a flow solver feeds.

use crate::flow::two_phase::vof::Sweep;
use crate::SchemeError;
use ndarray::Array3;
use std::sync::Arc;

/// What happens at both ends of an axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Boundary {
    /// The axis wraps around.
    Periodic,
    /// Adiabatic, impermeable walls at `0` and `len`.
    Wall,
}

/// A uniform Cartesian mesh.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Mesh {
    /// Cells per axis.
    pub n: [usize; 3],
    /// Domain length per axis [m].
    pub len: [f64; 3],
    /// Boundary kind per axis.
    pub bc: [Boundary; 3],
}

impl Mesh {
    pub fn new(n: [usize; 3], len: [f64; 3], bc: [Boundary; 3]) -> Result<Self, SchemeError> {
        for a in 0..3 {
            if n[a] == 0 {
                return Err(SchemeError::Setup(format!("mesh axis {a} has no cells")));
            }
            if !(len[a].is_finite() && len[a] > 0.0) {
                return Err(SchemeError::Setup(format!(
                    "mesh axis {a} length must be positive and finite, got {}",
                    len[a]
                )));
            }
        }
        Ok(Self { n, len, bc })
    }

    /// Cell size along axis `a` [m].
    pub fn dx(&self, a: usize) -> f64 {
        self.len[a] / self.n[a] as f64
    }

    /// Cell volume [m^3].
    pub fn cell_volume(&self) -> f64 {
        self.dx(0) * self.dx(1) * self.dx(2)
    }

    pub fn n_cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Centre of cell `(i, j, k)` [m].
    pub fn cell_centre(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [(i as f64 + 0.5) * self.dx(0), (j as f64 + 0.5) * self.dx(1), (k as f64 + 0.5) * self.dx(2)]
    }

    /// Linear index of cell `(i, j, k)`, z fastest (the layout of `Array3` indexed `[i, j, k]`).
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (i * self.n[1] + j) * self.n[2] + k
    }

    /// The cell containing point `p` (clamped into the mesh).
    pub fn cell_of(&self, p: [f64; 3]) -> [usize; 3] {
        let mut c = [0; 3];
        for a in 0..3 {
            let f = (p[a] / self.dx(a)).floor();
            c[a] = if f < 0.0 { 0 } else { (f as usize).min(self.n[a] - 1) };
        }
        c
    }

    /// Wrap a coordinate into `[0, len)` on a periodic axis; reflect it on a wall axis.
    pub fn wrap(&self, a: usize, x: f64) -> f64 {
        let l = self.len[a];
        match self.bc[a] {
            Boundary::Periodic => {
                // one period out (what a step moves), without the remainder's libm call: for
                // `x` in `(-l, 0)` `x % l` is `x` and for `x` in `[l, 2l)` it is `x - l`
                // exactly (Sterbenz), so these are `rem_euclid`'s bits (`-l` itself gives -0)
                let w = if (0.0..l).contains(&x) {
                    x
                } else if x > -l && x < 0.0 {
                    x + l
                } else if (l..2.0 * l).contains(&x) {
                    x - l
                } else {
                    x.rem_euclid(l)
                };
                // rem_euclid can round up to exactly l for tiny negative x
                if w >= l {
                    0.0
                } else {
                    w
                }
            }
            Boundary::Wall => {
                let mut w = x;
                if w < 0.0 {
                    w = -w;
                }
                if w > l {
                    w = 2.0 * l - w;
                }
                w.clamp(0.0, l)
            }
        }
    }
}

/// `s.floor()` without the libm call the baseline x86_64 target makes of it: the cast
/// truncates toward zero, one less below zero where it truncated up; the same value for every
/// `|s| < 2^52` (whole numbers above that are their own floor, as are NaN and infinities).
#[inline(always)]
fn floor(s: f64) -> f64 {
    if s.abs() < 4_503_599_627_370_496.0 {
        let t = s as i64 as f64;
        if t > s {
            t - 1.0
        } else {
            // the sign of a zero kept: floor(-0.0) is -0.0
            t.copysign(s)
        }
    } else {
        s.floor()
    }
}

/// Interpolation weights along one axis for nodes at `(i + offset) * dx`.
/// Returns the two node indices and the weight of the upper one.
#[inline(always)]
fn stencil(x: f64, dx: f64, n_nodes: usize, offset: f64, periodic: bool) -> (usize, usize, f64) {
    let s = x / dx - offset;
    let f = floor(s);
    let w = s - f;
    if periodic {
        let n = n_nodes as i64;
        // `rem_euclid` without the division for the points of the box and its neighbours
        let wrap = |i: i64| -> usize {
            if (0..n).contains(&i) {
                i as usize
            } else if (-n..0).contains(&i) {
                (i + n) as usize
            } else if (n..2 * n).contains(&i) {
                (i - n) as usize
            } else {
                i.rem_euclid(n) as usize
            }
        };
        (wrap(f as i64), wrap(f as i64 + 1), w)
    } else if f < 0.0 {
        (0, 0, 0.0)
    } else if f as usize >= n_nodes - 1 {
        (n_nodes - 1, n_nodes - 1, 0.0)
    } else {
        let i0 = f as usize;
        (i0, i0 + 1, w)
    }
}

/// The face velocities and the mesh's spacings, read once for interpolating at many points
/// ([`Flow::sampler`]).
pub struct Sampler<'a> {
    /// Cell size per axis [m].
    dx: [f64; 3],
    periodic: [bool; 3],
    n: [usize; 3],
    u: &'a Array3<f64>,
    v: &'a Array3<f64>,
    w: &'a Array3<f64>,
}

impl Sampler<'_> {
    /// [`Flow::velocity_at`]: trilinear interpolation of the face velocities at `p` [m/s].
    #[inline]
    pub fn velocity_at(&self, p: [f64; 3]) -> [f64; 3] {
        let mut face = [(0usize, 0usize, 0.0f64); 3];
        let mut centre = face;
        for a in 0..3 {
            let (periodic, dx, n) = (self.periodic[a], self.dx[a], self.n[a]);
            // faces: n + 1 nodes on walls, n distinct nodes when periodic
            face[a] = stencil(p[a], dx, if periodic { n } else { n + 1 }, 0.0, periodic);
            centre[a] = stencil(p[a], dx, n, 0.5, periodic);
        }
        #[inline(always)]
        fn comp(
            arr: &Array3<f64>,
            c: usize,
            face: &[(usize, usize, f64); 3],
            centre: &[(usize, usize, f64); 3],
        ) -> f64 {
            let idx: [(usize, usize, f64); 3] = std::array::from_fn(|a| if a == c { face[a] } else { centre[a] });
            let corners = |(i0, i1, w): (usize, usize, f64)| [(i0, 1.0 - w), (i1, w)];
            let (cx, cy, cz) = (corners(idx[0]), corners(idx[1]), corners(idx[2]));
            let mut s = 0.0;
            match arr.as_slice() {
                Some(flat) => {
                    let (_, n1, n2) = arr.dim();
                    for (ia, wa) in cx {
                        for (ib, wb) in cy {
                            let row = &flat[(ia * n1 + ib) * n2..][..n2];
                            for (ic, wc) in cz {
                                s += wa * wb * wc * row[ic];
                            }
                        }
                    }
                }
                None => {
                    for (ia, wa) in cx {
                        for (ib, wb) in cy {
                            for (ic, wc) in cz {
                                s += wa * wb * wc * arr[[ia, ib, ic]];
                            }
                        }
                    }
                }
            }
            s
        }
        [comp(self.u, 0, &face, &centre), comp(self.v, 1, &face, &centre), comp(self.w, 2, &face, &centre)]
    }

    /// Along each axis, the stencil between the faces normal to it around `p` (first face,
    /// second face, weight of the second) and the index of the cell holding `p`: the cell
    /// above the stencil's first face (the last cell where the stencil stops on a wall's last
    /// face).
    #[inline(always)]
    fn cell_at(&self, p: [f64; 3]) -> ([(usize, usize, f64); 3], [usize; 3]) {
        let mut face = [(0usize, 0usize, 0.0f64); 3];
        let mut cell = [0usize; 3];
        for a in 0..3 {
            let (periodic, dx, n) = (self.periodic[a], self.dx[a], self.n[a]);
            face[a] = stencil(p[a], dx, if periodic { n } else { n + 1 }, 0.0, periodic);
            cell[a] = face[a].0.min(n - 1);
        }
        (face, cell)
    }

    /// The lowest-order Raviart–Thomas interpolant of the face velocities at `p` [m/s]
    /// (Raviart & Thomas 1977; RT0 on a box cell): in the cell holding `p` each component is
    /// linear along its own axis between the cell's two faces normal to it and constant across
    /// the cell, `u(x) = (1 - s) u_{i-1/2} + s u_{i+1/2}` with `s` the fraction of the cell
    /// crossed along `x`. Its divergence inside the cell is the cell's discrete divergence
    /// `sum_a (u_a+ - u_a-) / dx_a` (zero for a solenoidal face field, to the solver's
    /// tolerance), and its normal component is continuous across every face, so the field
    /// keeps volumes where the trilinear one ([`Self::velocity_at`]) does not. The tangential
    /// components jump across faces: first order in the directions across each component.
    #[inline]
    pub fn raviart_thomas_at(&self, p: [f64; 3]) -> [f64; 3] {
        let (face, cell) = self.cell_at(p);
        let comp = |arr: &Array3<f64>, c: usize| {
            let (i0, i1, w) = face[c];
            let at = |i: usize| {
                let mut ix = cell;
                ix[c] = i;
                arr[ix]
            };
            (1.0 - w) * at(i0) + w * at(i1)
        };
        [comp(self.u, 0), comp(self.v, 1), comp(self.w, 2)]
    }

    /// The second-order divergence-free reconstruction of the face velocities at `p` [m/s]
    /// (Balsara 2001, J. Comput. Phys. 174, 614; Balsara 2004, ApJS 151, 149). On each
    /// face the normal velocity is taken linear, its value the face's and its transverse slopes
    /// the central differences of the neighbouring faces of the same orientation (one-sided at
    /// a wall). In the cell holding `p`, with `x, y, z` in `[-1/2, 1/2]` the cell's scaled
    /// coordinates,
    /// `u = a0 + ax x + ay y + az z + axx x^2 + axy x y + axz x z` (and `v`, `w` alike): the
    /// linear terms match the two faces normal to each component, and the quadratic ones
    /// `axx = -(dx/2) (bxy/dy + cxz/dz)`, `byy = -(dy/2) (axy/dx + cyz/dz)`,
    /// `czz = -(dz/2) (axz/dx + byz/dy)` cancel the divergence's linear part. So the
    /// divergence inside the cell is the cell's discrete divergence (zero for a solenoidal
    /// face field), the normal component is continuous across every face, and the field is
    /// exact for linear velocities: the order of [`Self::velocity_at`] with the volume
    /// keeping of [`Self::raviart_thomas_at`].
    #[inline]
    pub fn solenoidal_at(&self, p: [f64; 3]) -> [f64; 3] {
        let (face, cell) = self.cell_at(p);
        // scaled coordinates in the cell: the face stencil's weight less 1/2 (1/2 on the last
        // face of a wall, where the stencil stops on that face)
        let x: [f64; 3] = std::array::from_fn(|a| if face[a].0 > cell[a] { 0.5 } else { face[a].2 - 0.5 });
        // the two faces of the cell normal to each axis
        let faces: [(usize, usize); 3] =
            std::array::from_fn(|a| (cell[a], if self.periodic[a] { (cell[a] + 1) % self.n[a] } else { cell[a] + 1 }));
        let arrs = [self.u, self.v, self.w];
        // the value of component `c` on its face `i` (index along `c`), at the cell's other indices
        let at = |c: usize, i: usize, t: Option<(usize, usize)>| {
            let mut ix = cell;
            ix[c] = i;
            if let Some((axis, j)) = t {
                ix[axis] = j;
            }
            arrs[c][ix]
        };
        // the slope along `t` (per cell) of component `c` on its face `i`
        let slope = |c: usize, i: usize, t: usize| {
            let (j, n) = (cell[t], self.n[t]);
            let (lo, hi) = if self.periodic[t] {
                (Some((j + n - 1) % n), Some((j + 1) % n))
            } else {
                (j.checked_sub(1), (j + 1 < n).then_some(j + 1))
            };
            match (lo, hi) {
                (Some(l), Some(h)) => 0.5 * (at(c, i, Some((t, h))) - at(c, i, Some((t, l)))),
                (Some(l), None) => at(c, i, None) - at(c, i, Some((t, l))),
                (None, Some(h)) => at(c, i, Some((t, h))) - at(c, i, None),
                (None, None) => 0.0,
            }
        };
        // per component c: the linear coefficients [along 0, 1, 2], the mean of the faces, and
        // the cross terms x_c x_t ([t] for t != c)
        let mut lin = [[0.0; 3]; 3];
        let mut mean = [0.0; 3];
        let mut cross = [[0.0; 3]; 3];
        for c in 0..3 {
            let (i0, i1) = faces[c];
            let (bm, bp) = (at(c, i0, None), at(c, i1, None));
            mean[c] = 0.5 * (bm + bp);
            lin[c][c] = bp - bm;
            for t in (0..3).filter(|&t| t != c) {
                let (sm, sp) = (slope(c, i0, t), slope(c, i1, t));
                lin[c][t] = 0.5 * (sm + sp);
                cross[c][t] = sp - sm;
            }
        }
        let h = self.dx;
        std::array::from_fn(|c| {
            let (t1, t2) = ((c + 1) % 3, (c + 2) % 3);
            // the x_c^2 coefficient cancels the divergence's term in x_c
            let q = -0.5 * h[c] * (cross[t1][c] / h[t1] + cross[t2][c] / h[t2]);
            let mut u = mean[c] - 0.25 * q + q * x[c] * x[c];
            for a in 0..3 {
                u += lin[c][a] * x[a];
            }
            u + cross[c][t1] * x[c] * x[t1] + cross[c][t2] * x[c] * x[t2]
        })
    }
}

/// Staggered face velocities on a mesh at one instant.
#[derive(Clone, Debug)]
pub struct Flow {
    pub mesh: Mesh,
    /// x-velocity on x-faces, shape `(nx + 1, ny, nz)` [m/s].
    pub u: Array3<f64>,
    /// y-velocity on y-faces, shape `(nx, ny + 1, nz)` [m/s].
    pub v: Array3<f64>,
    /// z-velocity on z-faces, shape `(nx, ny, nz + 1)` [m/s].
    pub w: Array3<f64>,
    /// Time these velocities belong to [s].
    pub time: f64,
    /// Where the flow is two-phase and its phase moves: what the step these velocities belong
    /// to did to it; `None` where the phase does not move with the flow.
    pub phase: Option<Arc<PhaseStep>>,
}

/// What one step of a two-phase flow did to its phase, for the schemes that carry heat with
/// it (the finite volumes' `form = "vof"`, [`crate::finite_volume::two_phase`]): the VOF volume
/// fraction of phase 0 per cell before and after the step, in the flow grid's cell order
/// (`i + nx (j + ny k)`, [`crate::flow::two_phase::grid`]), the step's sweeps in the order
/// swept, and its length. The step's face velocities are the [`Flow`]'s.
#[derive(Clone, Debug, PartialEq)]
pub struct PhaseStep {
    pub before: Vec<f64>,
    pub after: Vec<f64>,
    pub sweeps: Vec<Sweep>,
    /// [s]
    pub dt: f64,
}

impl Flow {
    /// Fluid at rest.
    pub fn at_rest(mesh: &Mesh) -> Self {
        let [nx, ny, nz] = mesh.n;
        Self {
            mesh: mesh.clone(),
            u: Array3::zeros((nx + 1, ny, nz)),
            v: Array3::zeros((nx, ny + 1, nz)),
            w: Array3::zeros((nx, ny, nz + 1)),
            time: 0.0,
            phase: None,
        }
    }

    /// Whether every face velocity is zero (either sign): a flow that moves nothing.
    pub fn is_at_rest(&self) -> bool {
        [&self.u, &self.v, &self.w].iter().all(|a| a.iter().all(|&v| v == 0.0))
    }

    /// Sample an analytic velocity field onto the faces (each component at its own face centre).
    pub fn from_fn(mesh: &Mesh, time: f64, f: impl Fn([f64; 3]) -> [f64; 3]) -> Self {
        let mut flow = Self::at_rest(mesh);
        flow.time = time;
        let d = [mesh.dx(0), mesh.dx(1), mesh.dx(2)];
        for ((i, j, k), u) in flow.u.indexed_iter_mut() {
            *u = f([i as f64 * d[0], (j as f64 + 0.5) * d[1], (k as f64 + 0.5) * d[2]])[0];
        }
        for ((i, j, k), v) in flow.v.indexed_iter_mut() {
            *v = f([(i as f64 + 0.5) * d[0], j as f64 * d[1], (k as f64 + 0.5) * d[2]])[1];
        }
        for ((i, j, k), w) in flow.w.indexed_iter_mut() {
            *w = f([(i as f64 + 0.5) * d[0], (j as f64 + 0.5) * d[1], k as f64 * d[2]])[2];
        }
        flow.enforce_periodic_faces();
        flow
    }

    /// On periodic axes the last face is the first one: copy it so both agree exactly.
    pub fn enforce_periodic_faces(&mut self) {
        let [nx, ny, nz] = self.mesh.n;
        if self.mesh.bc[0] == Boundary::Periodic {
            for j in 0..ny {
                for k in 0..nz {
                    self.u[[nx, j, k]] = self.u[[0, j, k]];
                }
            }
        }
        if self.mesh.bc[1] == Boundary::Periodic {
            for i in 0..nx {
                for k in 0..nz {
                    self.v[[i, ny, k]] = self.v[[i, 0, k]];
                }
            }
        }
        if self.mesh.bc[2] == Boundary::Periodic {
            for i in 0..nx {
                for j in 0..ny {
                    self.w[[i, j, nz]] = self.w[[i, j, 0]];
                }
            }
        }
    }

    /// Trilinear interpolation of the face velocities at point `p` [m/s].
    ///
    /// Each axis has two stencils, on its faces (for the velocity normal to them) and on the
    /// cell centres (for the other two): six, shared by the three components.
    #[inline]
    pub fn velocity_at(&self, p: [f64; 3]) -> [f64; 3] {
        self.sampler().velocity_at(p)
    }

    /// What [`Self::velocity_at`] reads, the mesh's spacings among it, taken once for many
    /// points.
    pub fn sampler(&self) -> Sampler<'_> {
        let m = &self.mesh;
        Sampler {
            dx: std::array::from_fn(|a| m.dx(a)),
            periodic: std::array::from_fn(|a| m.bc[a] == Boundary::Periodic),
            n: m.n,
            u: &self.u,
            v: &self.v,
            w: &self.w,
        }
    }

    /// Largest face speed [m/s].
    pub fn max_speed(&self) -> [f64; 3] {
        let m = |a: &Array3<f64>| a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        [m(&self.u), m(&self.v), m(&self.w)]
    }

    /// Largest discrete divergence of the face velocities times dx / max speed (dimensionless).
    pub fn max_divergence(&self) -> f64 {
        let [nx, ny, nz] = self.mesh.n;
        let d = [self.mesh.dx(0), self.mesh.dx(1), self.mesh.dx(2)];
        let mut worst = 0.0f64;
        for i in 0..nx {
            for j in 0..ny {
                for k in 0..nz {
                    let div = (self.u[[i + 1, j, k]] - self.u[[i, j, k]]) / d[0]
                        + (self.v[[i, j + 1, k]] - self.v[[i, j, k]]) / d[1]
                        + (self.w[[i, j, k + 1]] - self.w[[i, j, k]]) / d[2];
                    worst = worst.max(div.abs());
                }
            }
        }
        let umax = self.max_speed().iter().cloned().fold(0.0, f64::max);
        if umax == 0.0 {
            0.0
        } else {
            worst * d[0].min(d[1]).min(d[2]) / umax
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The floor and the periodic wrap without libm calls give the bits of `f64::floor` and
    /// `rem_euclid` (with its round-up to `l` mapped to 0), on the edges and on a sweep of
    /// points within and beyond one period of the box.
    #[test]
    fn fast_floor_and_wrap_are_the_library_bits() {
        let mut xs = vec![0.0, -0.0, 1.0, -1.0, 0.5, -0.5, 1e-300, -1e-300, 4.5e15, -4.5e15, 1e300, -1e300];
        xs.extend([f64::INFINITY, f64::NEG_INFINITY, 2f64.powi(52) - 0.5, -(2f64.powi(52) - 0.5)]);
        let mut r = 0x2545_f491_4f6c_dd1du64;
        for _ in 0..100_000 {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            xs.push(((r >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 7.0);
        }
        for &x in &xs {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "floor({x:e})");
        }
        assert!(floor(f64::NAN).is_nan());
        let m = Mesh::new([4, 4, 4], [0.3, 1.0, 1.0], [Boundary::Periodic; 3]).unwrap();
        let l = m.len[0];
        xs.extend([l, -l, 2.0 * l, -2.0 * l, l - 1e-17, -1e-17, 2.0 * l - 1e-16]);
        for &x in xs.iter().filter(|x| x.is_finite()) {
            let lib = x.rem_euclid(l);
            let lib = if lib >= l { 0.0 } else { lib };
            assert_eq!(m.wrap(0, x).to_bits(), lib.to_bits(), "wrap({x:e})");
        }
    }

    fn mesh() -> Mesh {
        Mesh::new([6, 4, 3], [1.5, 1.0, 0.75], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap()
    }

    /// A field linear in every coordinate is reproduced exactly by the trilinear interpolant
    /// between faces (away from clamped wall ends).
    #[test]
    fn interpolation_is_exact_for_linear_fields() {
        let m = mesh();
        let f = |p: [f64; 3]| [1.0 + 2.0 * p[0], 3.0 - p[0], 0.5 * p[0]];
        let flow = Flow::from_fn(&m, 0.0, f);
        for p in [[0.3, 0.37, 0.4], [1.1, 0.9, 0.1], [0.76, 0.01, 0.7]] {
            let u = flow.velocity_at(p);
            let e = f(p);
            for a in 0..3 {
                assert!((u[a] - e[a]).abs() < 1e-13, "component {a} at {p:?}: {} vs {}", u[a], e[a]);
            }
        }
    }

    #[test]
    fn periodic_interpolation_wraps() {
        let m = mesh();
        // v varies periodically in y: sample near y = 0 and y = L must agree
        let flow = Flow::from_fn(&m, 0.0, |p| [0.0, (2.0 * std::f64::consts::PI * p[1]).cos(), 0.0]);
        let a = flow.velocity_at([0.4, 1e-12, 0.3])[1];
        let b = flow.velocity_at([0.4, 1.0 - 1e-12, 0.3])[1];
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }

    #[test]
    fn uniform_flow_is_divergence_free() {
        let m = mesh();
        let flow = Flow::from_fn(&m, 0.0, |p| [1.0, 1.0 - p[0], 0.0]);
        assert!(flow.max_divergence() < 1e-14);
        let bad = Flow::from_fn(&m, 0.0, |p| [p[0], 0.0, 0.0]);
        assert!(bad.max_divergence() > 0.1);
    }

    /// A solenoidal face field built from two discrete stream functions (random vertex
    /// values in the x-y and y-z planes): the Raviart–Thomas interpolant's and the
    /// second-order solenoidal reconstruction's divergence, by
    /// central differences at points inside cells, is round-off; the trilinear interpolant's
    /// is of the order of the field over a cell (what makes particle clouds change volume).
    #[test]
    fn raviart_thomas_interpolant_is_solenoidal_inside_cells() {
        let m = Mesh::new([5, 4, 3], [1.0, 0.8, 0.6], [Boundary::Wall; 3]).unwrap();
        let [nx, ny, nz] = m.n;
        let d = [m.dx(0), m.dx(1), m.dx(2)];
        let mut r = 0x9e37_79b9_7f4a_7c15u64;
        let mut rand = move || {
            r ^= r << 13;
            r ^= r >> 7;
            r ^= r << 17;
            (r >> 11) as f64 / (1u64 << 53) as f64
        };
        let psi1: Vec<Vec<f64>> = (0..=nx).map(|_| (0..=ny).map(|_| rand()).collect()).collect();
        let psi2: Vec<Vec<f64>> = (0..=ny).map(|_| (0..=nz).map(|_| rand()).collect()).collect();
        let mut flow = Flow::at_rest(&m);
        for ((i, j, _k), u) in flow.u.indexed_iter_mut() {
            *u = (psi1[i][j + 1] - psi1[i][j]) / d[1];
        }
        for ((i, j, k), v) in flow.v.indexed_iter_mut() {
            *v = -(psi1[i + 1][j] - psi1[i][j]) / d[0] + (psi2[j][k + 1] - psi2[j][k]) / d[2];
        }
        for ((_i, j, k), w) in flow.w.indexed_iter_mut() {
            *w = -(psi2[j + 1][k] - psi2[j][k]) / d[1];
        }
        assert!(flow.max_divergence() < 1e-12, "{}", flow.max_divergence());
        let scale =
            [&flow.u, &flow.v, &flow.w].iter().flat_map(|a| a.iter()).fold(0.0f64, |s, v| s.max(v.abs())) / d[0];
        let s = flow.sampler();
        let div = |f: &dyn Fn([f64; 3]) -> [f64; 3], p: [f64; 3]| {
            (0..3)
                .map(|a| {
                    let e = 1e-6 * d[a];
                    let (mut lo, mut hi) = (p, p);
                    lo[a] -= e;
                    hi[a] += e;
                    (f(hi)[a] - f(lo)[a]) / (2.0 * e)
                })
                .sum::<f64>()
        };
        let (mut rt, mut sol, mut tri) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..2000 {
            // inside a cell, clear of its faces by more than the difference step
            let p: [f64; 3] = std::array::from_fn(|a| {
                let c = (rand() * m.n[a] as f64).floor();
                (c + 0.01 + 0.98 * rand()) * d[a]
            });
            rt = rt.max(div(&|q| s.raviart_thomas_at(q), p).abs());
            sol = sol.max(div(&|q| s.solenoidal_at(q), p).abs());
            tri = tri.max(div(&|q| s.velocity_at(q), p).abs());
        }
        assert!(rt < 1e-6 * scale, "Raviart-Thomas divergence {rt:e} against the field's scale {scale:e}");
        assert!(sol < 1e-6 * scale, "solenoidal reconstruction's divergence {sol:e} against {scale:e}");
        assert!(tri > 1e-2 * scale, "trilinear divergence {tri:e}: the test should tell the two apart");
    }

    /// The Raviart–Thomas interpolant takes each face's own velocity on that face, and a
    /// uniform flow everywhere, walls and periodic wraps included.
    #[test]
    fn raviart_thomas_interpolant_matches_faces_and_uniform_flow() {
        let m = mesh();
        let flow = Flow::from_fn(&m, 0.0, |p| [1.0 + p[1], 2.0 - p[0], 0.5 + p[0] * p[1]]);
        let s = flow.sampler();
        let d = [m.dx(0), m.dx(1), m.dx(2)];
        for ((i, j, k), &u) in flow.u.indexed_iter() {
            let p = [i as f64 * d[0], (j as f64 + 0.5) * d[1], (k as f64 + 0.5) * d[2]];
            assert_eq!(s.raviart_thomas_at(p)[0], u, "x-face {i} {j} {k}");
        }
        let uniform = Flow::from_fn(&m, 0.0, |_| [0.3, -1.1, 0.7]);
        let s = uniform.sampler();
        for p in [[0.3, 0.37, 0.4], [1.5, 0.0, 0.75], [0.0, 1.0 - 1e-12, 0.1], [0.76, 0.01, 0.7]] {
            let u = s.raviart_thomas_at(p);
            for (a, e) in [0.3, -1.1, 0.7].iter().enumerate() {
                assert!((u[a] - e).abs() < 1e-15, "component {a} at {p:?}: {}", u[a]);
            }
        }
    }

    /// The second-order solenoidal reconstruction is exact for a linear solenoidal velocity,
    /// walls and periodic wraps included (the trilinear interpolant is too; the Raviart–Thomas
    /// one is not), takes each face's own normal velocity on the face, and converges at second
    /// order on a smooth solenoidal field where the Raviart–Thomas interpolant converges at
    /// first.
    #[test]
    fn solenoidal_reconstruction_is_exact_for_linear_fields_and_second_order() {
        let m = Mesh::new([6, 5, 4], [1.5, 1.0, 0.8], [Boundary::Wall; 3]).unwrap();
        let f = |p: [f64; 3]| [0.4 + p[0] - 0.3 * p[1] + 0.2 * p[2], -0.1 - 2.0 * p[1] + 0.5 * p[2], 0.3 + p[2] + p[0]];
        let flow = Flow::from_fn(&m, 0.0, f);
        let s = flow.sampler();
        let mut worst_rt = 0.0f64;
        for p in
            [[0.3, 0.37, 0.4], [1.1, 0.9, 0.1], [0.76, 0.01, 0.7], [1.5, 1.0, 0.8], [0.0, 0.0, 0.0], [0.25, 0.6, 0.8]]
        {
            let (u, rt) = (s.solenoidal_at(p), s.raviart_thomas_at(p));
            let e = f(p);
            for a in 0..3 {
                assert!((u[a] - e[a]).abs() < 1e-13, "component {a} at {p:?}: {} vs {}", u[a], e[a]);
                worst_rt = worst_rt.max((rt[a] - e[a]).abs());
            }
        }
        assert!(worst_rt > 1e-3, "the Raviart-Thomas interpolant is first order: {worst_rt:e}");
        for ((i, j, k), &u) in flow.u.indexed_iter() {
            let d = [m.dx(0), m.dx(1), m.dx(2)];
            let p = [i as f64 * d[0], (j as f64 + 0.5) * d[1], (k as f64 + 0.5) * d[2]];
            assert!((s.solenoidal_at(p)[0] - u).abs() < 1e-14, "x-face {i} {j} {k}");
        }
        // a periodic cellular flow u = (sin x cos y, -cos x sin y, 0) on 2 pi boxes
        let error = |n: usize, rt: bool| {
            let l = 2.0 * std::f64::consts::PI;
            let m = Mesh::new([n, n, 2], [l, l, l], [Boundary::Periodic; 3]).unwrap();
            let g = |p: [f64; 3]| [p[0].sin() * p[1].cos(), -p[0].cos() * p[1].sin(), 0.0];
            let flow = Flow::from_fn(&m, 0.0, g);
            let s = flow.sampler();
            let mut e = 0.0f64;
            for a in 0..997 {
                let p = [l * ((a as f64 * 0.618_034) % 1.0), l * ((a as f64 * 0.414_214) % 1.0), 0.3];
                let u = if rt { s.raviart_thomas_at(p) } else { s.solenoidal_at(p) };
                let x = g(p);
                e = e.max((u[0] - x[0]).abs().max((u[1] - x[1]).abs()));
            }
            e
        };
        let order = |rt: bool| (error(16, rt) / error(32, rt)).log2();
        let (sol, rt) = (order(false), order(true));
        assert!(sol > 1.8, "solenoidal reconstruction's order {sol}");
        assert!(rt < 1.2, "Raviart-Thomas order {rt}");
    }

    #[test]
    fn wrap_and_reflect() {
        let m = mesh();
        assert_eq!(m.wrap(1, 1.25), 0.25);
        assert_eq!(m.wrap(1, -0.25), 0.75);
        assert!(m.wrap(1, -1e-300) < 1.0);
        assert_eq!(m.wrap(0, -0.1), 0.1);
        assert_eq!(m.wrap(0, 1.6), 1.4);
    }

    #[test]
    fn rejects_bad_mesh() {
        assert!(Mesh::new([0, 1, 1], [1.0; 3], [Boundary::Periodic; 3]).is_err());
        assert!(Mesh::new([1, 1, 1], [1.0, f64::NAN, 1.0], [Boundary::Periodic; 3]).is_err());
    }
}
