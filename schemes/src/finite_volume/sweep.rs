//! The stage sweep: one evaluation of `out = alpha t0 + beta (ts + dt L(ts))` over every cell,
//! every face reconstructed with one [`Recon`].
//!
//! Flat `Vec<f64>` storage in the mesh's cell order (z fastest) and the flow's face order,
//! except the z-faces of short lines (below). A stage sweeps the x-planes once: per plane,
//! `q = rho c T` of the plane two ahead goes into a ring of the four planes the x-stencils
//! reach, the fluxes of its high x-face, its y-faces and its z-faces go to plane-sized buffers
//! (its low x-face is the previous plane's high one), and its cells' update reads them from
//! there while they are in cache. Every face flux is computed once per stage (the low face of
//! the first plane of a block twice, and the last face of a periodic line is copied from the
//! first). Face fluxes are computed in contiguous runs the compiler vectorises: an x-face
//! plane, the y-faces of a plane whose stencil is interior, and for short z-lines (fewer than
//! 8 cells, like the thin periodic direction) one face position across all lines of a plane:
//! their face arrays are kept in that order (face `f` of line `(i, j)` at
//! `(i (nz + 1) + f) ny + j`) and the plane's `q` and `T` are copied into it.
//!
//! Meshes of at least [`PARALLEL_MIN_CELLS`] cells are split into blocks of x-planes over
//! rayon's threads; every output element is written by one task with the same arithmetic and
//! the only reduction is a logical or, so results do not depend on the thread count. The sweep
//! is also compiled for AVX2 and for AVX-512, and the widest the CPU has runs
//! (`ELPMP_SIMD=portable` keeps the portable build): Rust never fuses a multiply and an add and
//! each value goes through the same operations in every vector width, so all give the same bits
//! (a test compares them).
//!
//! [`PARALLEL_MIN_CELLS`]: super::PARALLEL_MIN_CELLS

use super::{FiniteVolume, Recon, Rk};
use crate::mesh::{Boundary, Mesh};
use rayon::prelude::*;

/// Fluxes of a contiguous run of faces: `out = ua q_f - g (T_R - T_L)` [W], with `ua = u A`
/// [m^3/s] and `g = k_f A / dx` [W/K]. All slices are cut to the length of `out`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn face_run<R: Recon>(
    a: &[f64],
    b: &[f64],
    c: &[f64],
    d: &[f64],
    tl: &[f64],
    tr: &[f64],
    ua: &[f64],
    g: &[f64],
    out: &mut [f64],
) {
    let n = out.len();
    let (a, b, c, d, tl, tr, ua, g) = (&a[..n], &b[..n], &c[..n], &d[..n], &tl[..n], &tr[..n], &ua[..n], &g[..n]);
    for m in 0..n {
        let u = ua[m];
        out[m] = u * R::face(a[m], b[m], c[m], d[m], u) - g[m] * (tr[m] - tl[m]);
    }
}

/// The cell at position `m` of a line of `n` cells: wrapped on a periodic axis, else clamped
/// to the line (the mirrored ghost of a wall: -1 is 0, n is n - 1).
fn resolve(periodic: bool, n: usize, m: i64) -> usize {
    if periodic {
        m.rem_euclid(n as i64) as usize
    } else {
        m.clamp(0, n as i64 - 1) as usize
    }
}

/// One axis of the mesh, seen as `outer` lines of `n` cells, each cell a run of `inner`
/// contiguous values: cell `(o, s, r)` is at `(o n + s) inner + r`, face `(o, f, r)` at
/// `(o (n + 1) + f) inner + r` (the layouts of the mesh and of the flow's face arrays).
/// A z-axis of short lines (fewer than [`SHORT_LINE`] cells) is `transposed`: seen as `nx`
/// lines of `nz` runs of `ny` values, the layout of its face arrays here and of the per-plane
/// copies of the cell values its fluxes are computed from, so that each face position is one
/// contiguous run across the plane's lines.
#[derive(Clone, Debug)]
pub(super) struct Axis {
    pub(super) n: usize,
    pub(super) outer: usize,
    pub(super) inner: usize,
    /// The z-axis of short lines, its faces in the order of the runs across lines (above).
    pub(super) transposed: bool,
    pub(super) periodic: bool,
    /// False for a periodic axis of one cell (no net flux): skipped.
    pub(super) active: bool,
    /// Face area [m^2] and cell size [m] along the axis.
    pub(super) area: f64,
    pub(super) dx: f64,
    /// Cell positions `i-2, i-1, i, i+1` of face `f` (wrapped or mirrored); `None` on a wall
    /// face or an inactive axis.
    pub(super) stencil: Vec<Option<[usize; 4]>>,
    /// Faces outside the contiguous interior range `2..=n-2`.
    pub(super) edge: Vec<usize>,
}

impl Axis {
    pub(super) fn new(mesh: &Mesh, a: usize) -> Self {
        let [nx, ny, nz] = mesh.n;
        let n = mesh.n[a];
        let transposed = a == 2 && nz < SHORT_LINE;
        let (outer, inner) = match a {
            0 => (1, ny * nz),
            1 => (nx, nz),
            _ if transposed => (nx, ny),
            _ => (nx * ny, 1),
        };
        let periodic = mesh.bc[a] == Boundary::Periodic;
        let active = !(periodic && n == 1);
        let resolve = |m: i64| resolve(periodic, n, m);
        let stencil = (0..=n)
            .map(|f| {
                let wall = !periodic && (f == 0 || f == n);
                if wall || !active {
                    None
                } else {
                    let f = f as i64;
                    Some([resolve(f - 2), resolve(f - 1), resolve(f), resolve(f + 1)])
                }
            })
            .collect();
        let edge = (0..=n).filter(|&f| n < 4 || f < 2 || f > n - 2).collect();
        Self {
            n,
            outer,
            inner,
            transposed,
            periodic,
            active,
            area: mesh.cell_volume() / mesh.dx(a),
            dx: mesh.dx(a),
            stencil,
            edge,
        }
    }

    /// The cell at position `m` of a line, wrapped or mirrored (see [`resolve`]).
    pub(super) fn resolve(&self, m: i64) -> usize {
        resolve(self.periodic, self.n, m)
    }

    pub(super) fn n_faces(&self) -> usize {
        self.outer * (self.n + 1) * self.inner
    }

    /// Mesh index of cell `(o, s, r)`.
    pub(super) fn cell(&self, o: usize, s: usize, r: usize) -> usize {
        if self.transposed {
            (o * self.inner + r) * self.n + s
        } else {
            (o * self.n + s) * self.inner + r
        }
    }

    /// Fluxes of the faces of one line block (`q`, `t`: `n inner` cells; the others
    /// `(n + 1) inner` faces).
    #[inline(always)]
    pub(super) fn line<R: Recon>(&self, q: &[f64], t: &[f64], ua: &[f64], g: &[f64], out: &mut [f64]) {
        let (n, w) = (self.n, self.inner);
        if n >= 4 {
            // faces 2..=n-2: stencil cells f-2..f+1 are all inside
            let len = (n - 3) * w;
            let s = 2 * w;
            face_run::<R>(
                q,
                &q[w..],
                &q[2 * w..],
                &q[3 * w..],
                &t[w..],
                &t[2 * w..],
                &ua[s..],
                &g[s..],
                &mut out[s..s + len],
            );
        }
        for &f in &self.edge {
            if self.periodic && f == n {
                // face n is face 0 (done first): the same cells, velocity and conductance, so the
                // same flux
                out.copy_within(..w, n * w);
                continue;
            }
            let o = &mut out[f * w..(f + 1) * w];
            match self.stencil[f] {
                None => o.fill(0.0),
                Some(st) => face_run::<R>(
                    &q[st[0] * w..],
                    &q[st[1] * w..],
                    &q[st[2] * w..],
                    &q[st[3] * w..],
                    &t[st[1] * w..],
                    &t[st[2] * w..],
                    &ua[f * w..],
                    &g[f * w..],
                    o,
                ),
            }
        }
    }
}

/// z-lines of fewer cells than this are done face position by face position across the lines
/// of a plane ([`Axis::transposed`]).
const SHORT_LINE: usize = 8;

/// The vector instructions a stage's sweep is compiled for. Rust never fuses a multiply and
/// an add, and every value goes through the same operations in the same order in each lane
/// width, so all give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Isa {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The widest this CPU has ([`crate::cpu`]; `ELPMP_SIMD` caps it).
    pub(super) fn detect() -> Self {
        let cpu = crate::cpu();
        #[cfg(target_arch = "x86_64")]
        if cpu.avx512 {
            return Isa::Avx512;
        }
        #[cfg(target_arch = "x86_64")]
        if cpu.avx2 {
            return Isa::Avx2;
        }
        let _ = cpu;
        Isa::Portable
    }
}

/// [`FiniteVolume::planes`] compiled for AVX2.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn planes_avx2<R: Recon, const CHECK: bool>(
    fv: &FiniteVolume,
    first: usize,
    t0: &[f64],
    ts: &[f64],
    out: &mut [f64],
    rk: Rk,
) -> bool {
    fv.planes::<R, CHECK>(first, t0, ts, out, rk)
}

/// [`FiniteVolume::planes`] compiled for AVX-512.
///
/// # Safety
/// The CPU must have AVX-512 F and VL.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl")]
unsafe fn planes_avx512<R: Recon, const CHECK: bool>(
    fv: &FiniteVolume,
    first: usize,
    t0: &[f64],
    ts: &[f64],
    out: &mut [f64],
    rk: Rk,
) -> bool {
    fv.planes::<R, CHECK>(first, t0, ts, out, rk)
}

impl FiniteVolume {
    /// Stage values of every cell into `out` from stage values `ts`, every face reconstructed
    /// with `R` (see [`Self::planes`]); with `CHECK`, whether any lies outside the bounds.
    pub(super) fn sweep<R: Recon, const CHECK: bool>(&self, t0: &[f64], ts: &[f64], out: &mut [f64], rk: Rk) -> bool {
        let [nx, ny, nz] = self.mesh.n;
        let p = ny * nz;
        if self.parallel {
            // a few blocks of planes per thread; each block also computes its low x-face
            let block = nx.div_ceil(4 * rayon::current_num_threads());
            out.par_chunks_mut(block * p)
                .enumerate()
                .map(|(b, o)| self.planes_on::<R, CHECK>(b * block, t0, ts, o, rk))
                .reduce(|| false, |a, b| a | b)
        } else {
            self.planes_on::<R, CHECK>(0, t0, ts, out, rk)
        }
    }

    /// [`Self::planes`], compiled for the widest vector instructions the CPU has ([`Isa`]).
    fn planes_on<R: Recon, const CHECK: bool>(
        &self,
        first: usize,
        t0: &[f64],
        ts: &[f64],
        out: &mut [f64],
        rk: Rk,
    ) -> bool {
        match self.isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::Avx512` only where the CPU has AVX-512 F and VL ([`Isa::detect`])
            Isa::Avx512 => unsafe { planes_avx512::<R, CHECK>(self, first, t0, ts, out, rk) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Isa::Avx2` only where the CPU has AVX2 ([`Isa::detect`])
            Isa::Avx2 => unsafe { planes_avx2::<R, CHECK>(self, first, t0, ts, out, rk) },
            Isa::Portable => self.planes::<R, CHECK>(first, t0, ts, out, rk),
        }
    }

    /// Stage values of the cells of the x-planes from `first` on (as many as `out` holds, from
    /// `out[0]`): per plane, `q = rho c ts` of the plane two ahead into a ring of the four
    /// planes the x-stencils reach, the fluxes of its high x-face, its y-faces and its z-faces
    /// into plane-sized buffers, then its cells' update `alpha t0 + beta (ts + dt R / (rho c V))`
    /// (the low x-face is the previous plane's high one; the first plane computes its own).
    /// With `CHECK`, returns whether any of them lies outside the bounds.
    #[inline(always)]
    fn planes<R: Recon, const CHECK: bool>(
        &self,
        first: usize,
        t0: &[f64],
        ts: &[f64],
        out: &mut [f64],
        rk: Rk,
    ) -> bool {
        let [_, ny, nz] = self.mesh.n;
        let p = ny * nz;
        let (fyl, fzl) = ((ny + 1) * nz, ny * (nz + 1));
        let [ax, ay, az] = &self.axes;
        let (lo, hi) = self.bounds;
        let Rk { alpha, beta, dt } = rk;
        let (mut fx0, mut fx1) = (vec![0.0; p], vec![0.0; p]);
        let (mut fy, mut fz) = (vec![0.0; fyl], vec![0.0; fzl]);
        let mut r = vec![0.0; p];
        // a plane's q and ts with its z-lines across ([`Axis::transposed`])
        let (mut qt, mut tt) = if az.transposed { (vec![0.0; p], vec![0.0; p]) } else { (vec![], vec![]) };
        // q of the plane at stencil position m (wrapped or mirrored) in slot m mod 4
        let mut ring = vec![0.0; 4 * p];
        let slot = |m: i64| m.rem_euclid(4) as usize * p;
        let first = first as i64;
        for m in first - 2..first + 2 {
            self.fill_q(&mut ring[slot(m)..][..p], ax.resolve(m), ts);
        }
        self.x_faces::<R>(first, &ring, ts, &mut fx0);
        let mut outside = false;
        for (i, o) in (first..).zip(out.chunks_exact_mut(p)) {
            self.fill_q(&mut ring[slot(i + 2)..][..p], ax.resolve(i + 2), ts);
            self.x_faces::<R>(i + 1, &ring, ts, &mut fx1);
            let (qp, i) = (&ring[slot(i)..][..p], i as usize);
            let cells = i * p..(i + 1) * p;
            let tsp = &ts[cells.clone()];
            if ay.active {
                let faces = i * fyl..(i + 1) * fyl;
                ay.line::<R>(qp, tsp, &self.ua[1][faces.clone()], &self.g[1][faces], &mut fy);
            }
            for ((r, (x0, x1)), (yl, yr)) in r.iter_mut().zip(fx0.iter().zip(&fx1)).zip(fy.iter().zip(&fy[nz..])) {
                *r = (x0 - x1) + (yl - yr);
            }
            if az.active {
                let faces = i * fzl..(i + 1) * fzl;
                let (ua, g) = (&self.ua[2][faces.clone()], &self.g[2][faces]);
                if az.transposed {
                    for k in 0..nz {
                        let (qk, tk) = (&mut qt[k * ny..][..ny], &mut tt[k * ny..][..ny]);
                        for ((qv, tv), (qrow, trow)) in
                            qk.iter_mut().zip(tk).zip(qp.chunks_exact(nz).zip(tsp.chunks_exact(nz)))
                        {
                            *qv = qrow[k];
                            *tv = trow[k];
                        }
                    }
                    az.line::<R>(&qt, &tt, ua, g, &mut fz);
                    for k in 0..nz {
                        let (f0, f1) = (&fz[k * ny..][..ny], &fz[(k + 1) * ny..][..ny]);
                        for (rrow, (a, b)) in r.chunks_exact_mut(nz).zip(f0.iter().zip(f1)) {
                            rrow[k] += a - b;
                        }
                    }
                } else {
                    for j in 0..ny {
                        let (c, f) = (j * nz..(j + 1) * nz, j * (nz + 1)..(j + 1) * (nz + 1));
                        az.line::<R>(&qp[c.clone()], &tsp[c], &ua[f.clone()], &g[f.clone()], &mut fz[f]);
                    }
                    for (rrow, frow) in r.chunks_exact_mut(nz).zip(fz.chunks_exact(nz + 1)) {
                        for k in 0..nz {
                            rrow[k] += frow[k] - frow[k + 1];
                        }
                    }
                }
            }
            let (t0p, icp, o) = (&t0[cells.clone()], &self.inv_cap[cells], &mut o[..p]);
            for m in 0..p {
                let v = alpha * t0p[m] + beta * (tsp[m] + dt * r[m] * icp[m]);
                o[m] = v;
                if CHECK {
                    outside |= (v < lo) | (v > hi);
                }
            }
            std::mem::swap(&mut fx0, &mut fx1);
        }
        outside
    }

    /// `q = rho c ts` of x-plane `i` into `out`.
    #[inline(always)]
    fn fill_q(&self, out: &mut [f64], i: usize, ts: &[f64]) {
        let c = i * out.len();
        for ((q, r), t) in out.iter_mut().zip(&self.rc[c..]).zip(&ts[c..]) {
            *q = r * t;
        }
    }

    /// Fluxes of x-face plane `f` into `out`, with `ring` the `q` planes of [`Self::planes`].
    #[inline(always)]
    fn x_faces<R: Recon>(&self, f: i64, ring: &[f64], ts: &[f64], out: &mut [f64]) {
        let p = self.mesh.n[1] * self.mesh.n[2];
        let q = |m: i64| &ring[m.rem_euclid(4) as usize * p..][..p];
        let face = f as usize * p;
        match self.axes[0].stencil[f as usize] {
            None => out.fill(0.0),
            // the planes of s are those at stencil positions f - 2 ..= f + 1
            Some(s) => face_run::<R>(
                q(f - 2),
                q(f - 1),
                q(f),
                q(f + 1),
                &ts[s[1] * p..],
                &ts[s[2] * p..],
                &self.ua[0][face..],
                &self.g[0][face..],
                out,
            ),
        }
    }
}
