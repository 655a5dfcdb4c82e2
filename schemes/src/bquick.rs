//! Finite-volume transport on the [`Mesh`]: first-order upwind, QUICK, BQUICK (bounded QUICK,
//! Herrmann, Blanquart & Raman 2006, AIAA J. 44(12) 2879–2886) and a van Leer TVD baseline.
//!
//! # Equations
//!
//! Each cell `c` (volume `V` [m^3]) stores its temperature `T_c` [K], sampled at the cell
//! centre at start (`problem.initial_t` at the centre, a point value), and carries
//! `rho_c c_c` [J/(m^3 K)], `k_c` [W/(m K)] and its phase from `problem.phase_at(centre)`. The
//! conserved variable is the heat content `E_c = (rho c)_c V T_c` [J] of
//!
//! ```text
//! d(rho c T)/dt + div(u rho c T) = div(k grad T),
//! V (rho c)_c dT_c/dt = sum_faces(in) F - sum_faces(out) F,
//! F = u_f A q_f - k_f A (T_R - T_L) / dx          (flux in +x_a through face f, [W])
//! ```
//!
//! with `q = rho c T` [J/m^3] reconstructed at the face from cell values of `q`, `A` the face
//! area, `L`/`R` the cells on the low/high side and `k_f = 2 k_L k_R / (k_L + k_R)` the harmonic
//! mean (exact for the series resistance of two half cells). Every face flux enters two cells
//! with opposite signs, so `sum E` changes only by round-off. For one material this is plain
//! `T` transport. `rho c` is fixed per cell for the whole run: the cases' flows do not move
//! material interfaces (they are at rest or run parallel to them); a flow that carried an
//! interface would need a moving phase field, which this scheme does not have.
//!
//! # Face reconstructions (`u_f >= 0`: upwind cell `i-1`; mirror image for `u_f < 0`)
//!
//! Face `f` lies between cells `i-1` and `i`.
//! - `upwind`: `q_f = q_{i-1}`. Order 1.
//! - `quick`: the cell-average form of QUICK used in NGA (Desjardins et al. 2008),
//!   `q_f = -1/6 q_{i-2} + 5/6 q_{i-1} + 1/3 q_i`: the value at the face of the parabola whose
//!   averages over cells `i-2, i-1, i` are the cell values. The flux difference it gives for
//!   constant `u`, `(q_{i+1/2} - q_{i-1/2}) / dx = (2 q_{i+1} + 3 q_i - 6 q_{i-1} + q_{i-2}) / (6 dx)`,
//!   equals `dq/dx + dx^3/12 q'''' + O(dx^4)` at the centre when the values are point values,
//!   and the same holds for the cell averages of `dq/dx` when they are averages (the face value
//!   is then third-order accurate and its error `C dx^3 q'''` differences to `C dx^3 q''''`).
//!   Either way the semi-discrete scheme is **third order**, so [`Transport::formal_order`]
//!   returns 3. (Leonard's point-value weights 6/8, 3/8, -1/8 give
//!   `dq/dx + dx^2/24 q''' + ...` in this conservative form: second order. They are not used.)
//! - `vanleer`: MUSCL linear reconstruction limited with van Leer's limiter,
//!   `q_f = q_U + a b / (a + b)` if `a b > 0` else `q_U`, with `a = q_U - q_UU`,
//!   `b = q_D - q_U` (that is `q_U + psi(r) b / 2`, `psi(r) = (r + |r|) / (1 + |r|)`,
//!   `r = a / b`). Order 2 in smooth monotone regions (first order at extrema).
//! - `bquick`: QUICK faces, bounded by switching faces to upwind (below).
//!
//! # Time integration
//!
//! Three-stage SSP Runge–Kutta of Shu & Osher (1988, J. Comput. Phys. 77, 439):
//! `T1 = T0 + dt L(T0)`, `T2 = 3/4 T0 + 1/4 (T1 + dt L(T1))`, `T3 = 1/3 T0 + 2/3 (T2 + dt L(T2))`.
//! Each stage is a convex combination of `T0` and a forward-Euler step, so any bound that the
//! Euler step keeps is kept by the step.
//!
//! # Stable step
//!
//! With upwind faces, a divergence-free flow and the same `rho c` on both sides of every face
//! that carries flow, the forward-Euler update is
//! `T_c' = T_c (1 - dt s_c) + sum_nb (non-negative weights) T_nb` with
//!
//! ```text
//! s_c = sum_faces(outflow) |u_f| A / V + sum_faces k_f A / (dx (rho c)_c V)   [1/s],
//! ```
//!
//! a convex combination while `dt s_c <= 1`. [`Transport::stable_dt`] returns
//! `1 / max_c s_c` for every variant (it is the bound BQUICK's claim rests on) and `advance`
//! refuses a larger step. Upwind and BQUICK are bounded up to that step. QUICK is not bounded
//! at any step; with RK3 it is linearly stable up to a Courant number of about 1.6 (Wicker &
//! Skamarock 2002, Mon. Weather Rev. 130, 2088). Van Leer's forward-Euler step is a convex
//! combination only while `dt (2 sum_faces(outflow) |u_f| A / V + diffusion part) <= 1`, half
//! the advective step: writing the limited face value as `q_U + psi/2 (q_D - q_U)` with
//! `0 <= psi <= 2`, `0 <= psi / r <= 2`, an outflow face can weigh the cell behind by up to
//! twice its upwind weight. That is not enforced here (all variants share one limit); the
//! square-wave test shows van Leer bounded at half the limit and overshooting at the limit.
//!
//! # BQUICK
//!
//! In every stage: compute the stage with QUICK faces; flag every cell whose stage value (the
//! value the next stage and the step go on with) lies outside
//! `problem.bounds = [T_min, T_max]`, beyond a round-off allowance of
//! `64 eps max(|T_min|, |T_max|, T_max - T_min)`; switch all faces of the flagged cells to
//! upwind, whatever the flow direction; recompute the stage; repeat until no cell is flagged.
//! A cell whose faces are all upwind has a bounded stage value (the convex combination above),
//! so each pass either switches a new face or ends: the loop ends after at most as many passes
//! as there are faces. Only the cells beside newly switched faces change, so a repeat pass
//! re-evaluates just those (with the arithmetic of the full pass: the same bits as recomputing
//! everything). Every stage starts from QUICK on all faces. [`FiniteVolume::switched_last_step`]
//! reports the switching of the last step. The initial field must lie inside the bounds.
//!
//! # Boundaries
//!
//! Periodic axes wrap (face `n` is face `0`, and its velocity is taken from face `0`). On a
//! wall axis the two wall faces carry no advective and no diffusive flux (impermeable,
//! adiabatic; a face velocity given there is ignored). A reconstruction whose stencil reaches
//! past a wall uses a mirrored ghost value, `q_{-1} = q_0` and `q_n = q_{n-1}` (the image of
//! the first cell in the adiabatic wall). A periodic axis of one cell has no net flux and is
//! skipped. Any number of cells per axis works.
//!
//! # Implementation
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
//! `(i (nz + 1) + f) ny + j`) and the plane's `q` and `T` are copied into it. BQUICK's
//! re-evaluation computes the six face fluxes of each cell it revisits again, with the same
//! arithmetic (upwind on the switched faces), so no flux array is kept. Meshes of at least
//! [`PARALLEL_MIN_CELLS`] cells are split into blocks of x-planes over rayon's threads; every
//! output element is written by one task with the same arithmetic and the only reductions are
//! a maximum and a logical or, so results do not depend on the thread count. The sweep is also
//! compiled for AVX2 and for AVX-512, and the widest the CPU has runs (`ELPMP_PORTABLE=1`
//! keeps the portable build): Rust never fuses a multiply and an add and each value goes
//! through the same operations in every vector width, so all give the same bits (a test
//! compares them). The conduction part of the stable-step rate `s_c` is fixed and summed once,
//! at construction; each step adds the advective part of its flow. [`Work::cell_updates`]
//! counts the cell values computed: cells times 3 stages, plus the cells BQUICK re-evaluates.
//!
//! No parameters: each variant rejects any.

use crate::mesh::{Boundary, Flow, Mesh};
use crate::{ParamReader, Params, Problem, Samples, SchemeError, Transport, Work};
use rayon::prelude::*;

/// Meshes with at least this many cells run their loops over x-planes in parallel.
pub const PARALLEL_MIN_CELLS: usize = 1 << 14;

/// The four finite-volume variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Upwind,
    Quick,
    Bquick,
    VanLeer,
    /// QUICK with Leonard's point-value weights, for the order test only.
    #[cfg(test)]
    Leonard,
}

impl Variant {
    /// Registry name.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Upwind => "upwind",
            Variant::Quick => "quick",
            Variant::Bquick => "bquick",
            Variant::VanLeer => "vanleer",
            #[cfg(test)]
            Variant::Leonard => "quick-leonard",
        }
    }
}

/// What BQUICK's switch did in one step (all zero for the other variants).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Switching {
    /// Faces switched to upwind, summed over the three stages (each physical face once).
    pub faces: u64,
    /// Cells flagged out of bounds whose faces were switched, summed over the stages.
    pub cells: u64,
    /// Stage evaluations, the first of each stage over all cells, the others over the cells
    /// beside newly switched faces (3 when nothing was switched).
    pub passes: u64,
    /// Cell values computed, over all passes (`3 n_cells` when nothing was switched).
    pub evaluated: u64,
    /// Cells still out of bounds with all their faces upwind (round-off beyond the allowance,
    /// or a flow that is not divergence free or crosses a material interface).
    pub unresolved: u64,
}

/// Face value of `q` from the four cells around face `f`: `a = q_{i-2}`, `b = q_{i-1}`,
/// `c = q_i`, `d = q_{i+1}`, for face velocity `u`.
trait Recon: Send + Sync {
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64;
}

struct Upwind;
struct Quick;
struct VanLeer;

impl Recon for Upwind {
    #[inline(always)]
    fn face(_a: f64, b: f64, c: f64, _d: f64, u: f64) -> f64 {
        if u >= 0.0 {
            b
        } else {
            c
        }
    }
}

#[cfg(test)]
struct Leonard;

#[cfg(test)]
impl Recon for Leonard {
    #[inline(always)]
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
        if u >= 0.0 {
            0.75 * b + 0.375 * c - 0.125 * a
        } else {
            0.75 * c + 0.375 * b - 0.125 * d
        }
    }
}

const SIXTH: f64 = 1.0 / 6.0;

impl Recon for Quick {
    #[inline(always)]
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
        let pos = (5.0 * b + 2.0 * c - a) * SIXTH;
        let neg = (5.0 * c + 2.0 * b - d) * SIXTH;
        if u >= 0.0 {
            pos
        } else {
            neg
        }
    }
}

/// `psi(r) b / 2` of van Leer's limiter with `r = a / b`, without the division by `b`.
#[inline(always)]
fn van_leer(a: f64, b: f64) -> f64 {
    let p = a * b;
    let s = a + b;
    if p > 0.0 {
        p / s
    } else {
        0.0
    }
}

impl Recon for VanLeer {
    #[inline(always)]
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
        let pos = b + van_leer(b - a, c - b);
        let neg = c + van_leer(c - d, b - c);
        if u >= 0.0 {
            pos
        } else {
            neg
        }
    }
}

/// Fluxes of a contiguous run of faces: `out = ua q_f - g (T_R - T_L)` [W], with `ua = u A`
/// [m^3/s] and `g = k_f A / dx` [W/K]. All slices are cut to the length of `out`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn face_run<R: Recon>(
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
struct Axis {
    n: usize,
    outer: usize,
    inner: usize,
    /// The z-axis of short lines, its faces in the order of the runs across lines (above).
    transposed: bool,
    periodic: bool,
    /// False for a periodic axis of one cell (no net flux): skipped.
    active: bool,
    /// Face area [m^2] and cell size [m] along the axis.
    area: f64,
    dx: f64,
    /// Cell positions `i-2, i-1, i, i+1` of face `f` (wrapped or mirrored); `None` on a wall
    /// face or an inactive axis.
    stencil: Vec<Option<[usize; 4]>>,
    /// Faces outside the contiguous interior range `2..=n-2`.
    edge: Vec<usize>,
}

impl Axis {
    fn new(mesh: &Mesh, a: usize) -> Self {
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
    fn resolve(&self, m: i64) -> usize {
        resolve(self.periodic, self.n, m)
    }

    fn n_faces(&self) -> usize {
        self.outer * (self.n + 1) * self.inner
    }

    /// Mesh index of cell `(o, s, r)`.
    fn cell(&self, o: usize, s: usize, r: usize) -> usize {
        if self.transposed {
            (o * self.inner + r) * self.n + s
        } else {
            (o * self.n + s) * self.inner + r
        }
    }

    /// Fluxes of the faces of one line block (`q`, `t`: `n inner` cells; the others
    /// `(n + 1) inner` faces).
    #[inline(always)]
    fn line<R: Recon>(&self, q: &[f64], t: &[f64], ua: &[f64], g: &[f64], out: &mut [f64]) {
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

/// The weights of one RK3 stage, `out = alpha t0 + beta (ts + dt L(ts))`.
#[derive(Clone, Copy, Debug)]
struct Rk {
    alpha: f64,
    beta: f64,
    dt: f64,
}

/// The vector instructions a stage's sweep is compiled for. Rust never fuses a multiply and
/// an add, and every value goes through the same operations in the same order in each lane
/// width, so all give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Isa {
    Portable,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    #[cfg(target_arch = "x86_64")]
    Avx512,
}

impl Isa {
    /// The widest this CPU has ([`crate::cpu`]; `ELPMP_PORTABLE=1` says portable).
    fn detect() -> Self {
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

/// The finite-volume scheme in one of its variants.
pub struct FiniteVolume {
    variant: Variant,
    mesh: Mesh,
    axes: [Axis; 3],
    parallel: bool,
    isa: Isa,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Temperature [K].
    t: Vec<f64>,
    /// `rho c` [J/(m^3 K)].
    rc: Vec<f64>,
    /// `rho c V` [J/K].
    cap: Vec<f64>,
    /// `1 / (rho c V)` [K/J].
    inv_cap: Vec<f64>,
    phase: Vec<u8>,
    /// Face conductance `k_f A / dx` [W/K] per axis, zero on faces without flux.
    g: [Vec<f64>; 3],
    /// The conduction part of `s_c`, `sum_faces k_f A / (dx (rho c)_c V)` [1/s], of the x- and
    /// y-faces (in the mesh's cell order) and of the z-faces (in the z-axis's layout).
    conduction: [Vec<f64>; 2],
    /// `[T_min, T_max]` widened by the round-off allowance [K].
    bounds: (f64, f64),
    // per-step buffers
    /// `u A` per face [m^3/s], zero on faces without flux.
    ua: [Vec<f64>; 3],
    s1: Vec<f64>,
    s2: Vec<f64>,
    seen: Vec<bool>,
    upwind: [Vec<bool>; 3],
    switched: Vec<(usize, usize)>,
    work: Work,
    switching: Switching,
}

impl FiniteVolume {
    /// Build `variant` for `problem`; no parameters are accepted.
    pub fn new(variant: Variant, problem: &Problem, params: &Params) -> Result<Self, SchemeError> {
        ParamReader::new(variant.name(), params).finish()?;
        let mesh = problem.mesh.clone();
        for m in &problem.materials {
            let ok = m.k >= 0.0 && m.rho > 0.0 && m.c > 0.0 && m.k.is_finite() && m.rho.is_finite() && m.c.is_finite();
            if !ok {
                return Err(SchemeError::Setup(format!(
                    "material `{}` needs rho > 0, c > 0, k >= 0 (got rho {}, c {}, k {})",
                    m.name, m.rho, m.c, m.k
                )));
            }
        }
        let (lo, hi) = problem.bounds;
        if variant == Variant::Bquick && !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(SchemeError::Setup(format!("bquick needs finite bounds T_min <= T_max, got [{lo}, {hi}]")));
        }
        // a few ulps of the bounds: the claim is boundedness to 1e-12 K at 300-400 K (ulp 5.7e-14)
        let tol = 4.0 * f64::EPSILON * lo.abs().max(hi.abs()).max(hi - lo);
        let nc = mesh.n_cells();
        let vol = mesh.cell_volume();
        let (mut x, mut y, mut z) = (Vec::with_capacity(nc), Vec::with_capacity(nc), Vec::with_capacity(nc));
        let (mut t, mut rc) = (Vec::with_capacity(nc), Vec::with_capacity(nc));
        let (mut kc, mut phase) = (Vec::with_capacity(nc), Vec::with_capacity(nc));
        for i in 0..mesh.n[0] {
            for j in 0..mesh.n[1] {
                for k in 0..mesh.n[2] {
                    let p = mesh.cell_centre(i, j, k);
                    let ph = problem.phase_at(p)?;
                    let ph8 =
                        u8::try_from(ph).map_err(|_| SchemeError::Setup(format!("phase {ph} does not fit in u8")))?;
                    let m = &problem.materials[ph];
                    let tv = (problem.initial_t)(p);
                    if !tv.is_finite() {
                        return Err(SchemeError::Setup(format!("initial temperature {tv} at {p:?} is not finite")));
                    }
                    if variant == Variant::Bquick && (tv < lo - tol || tv > hi + tol) {
                        return Err(SchemeError::Setup(format!(
                            "bquick: initial temperature {tv} at {p:?} lies outside the bounds [{lo}, {hi}]"
                        )));
                    }
                    x.push(p[0]);
                    y.push(p[1]);
                    z.push(p[2]);
                    t.push(tv);
                    rc.push(m.rho * m.c);
                    kc.push(m.k);
                    phase.push(ph8);
                }
            }
        }
        let cap: Vec<f64> = rc.iter().map(|r| r * vol).collect();
        let inv_cap: Vec<f64> = cap.iter().map(|c| 1.0 / c).collect();
        let axes = [Axis::new(&mesh, 0), Axis::new(&mesh, 1), Axis::new(&mesh, 2)];
        let g = std::array::from_fn(|a| {
            let ax = &axes[a];
            let mut g = vec![0.0; ax.n_faces()];
            for o in 0..ax.outer {
                for (f, st) in ax.stencil.iter().enumerate() {
                    let Some(st) = st else { continue };
                    for r in 0..ax.inner {
                        let (kl, kr) = (kc[ax.cell(o, st[1], r)], kc[ax.cell(o, st[2], r)]);
                        let kf = if kl + kr > 0.0 { 2.0 * kl * kr / (kl + kr) } else { 0.0 };
                        g[(o * (ax.n + 1) + f) * ax.inner + r] = kf * ax.area / ax.dx;
                    }
                }
            }
            g
        });
        // per cell, in its axis's layout: the conductances of its two faces summed
        let face_sums = |a: usize| -> Vec<f64> {
            let (ax, g) = (&axes[a], &g[a]);
            let (n, w) = (ax.n, ax.inner);
            let mut sum = Vec::with_capacity(nc);
            for o in 0..ax.outer {
                let line = &g[o * (n + 1) * w..(o + 1) * (n + 1) * w];
                sum.extend(line[..n * w].iter().zip(&line[w..]).map(|(g0, g1)| g0 + g1));
            }
            sum
        };
        let (sx, sy, sz) = (face_sums(0), face_sums(1), face_sums(2));
        let cxy = (0..nc).map(|c| (sx[c] + sy[c]) * inv_cap[c]).collect();
        let az = &axes[2];
        let mut cz = vec![0.0; nc];
        for o in 0..az.outer {
            for s in 0..az.n {
                for r in 0..az.inner {
                    let c = (o * az.n + s) * az.inner + r;
                    cz[c] = sz[c] * inv_cap[az.cell(o, s, r)];
                }
            }
        }
        let ua = std::array::from_fn(|a| vec![0.0; axes[a].n_faces()]);
        let upwind = std::array::from_fn(|a| vec![false; axes[a].n_faces()]);
        Ok(Self {
            variant,
            parallel: nc >= PARALLEL_MIN_CELLS,
            isa: Isa::detect(),
            mesh,
            axes,
            x,
            y,
            z,
            t,
            rc,
            cap,
            inv_cap,
            phase,
            g,
            conduction: [cxy, cz],
            bounds: (lo - tol, hi + tol),
            ua,
            s1: vec![0.0; nc],
            s2: vec![0.0; nc],
            seen: vec![false; nc],
            upwind,
            switched: Vec::new(),
            work: Work::default(),
            switching: Switching::default(),
        })
    }

    pub fn variant(&self) -> Variant {
        self.variant
    }

    /// One RK3 step of `dt` [s] (module doc), refused above the stable step.
    fn step(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        let mut ua = std::mem::take(&mut self.ua);
        let r = self.face_velocities(flow, &mut ua);
        self.ua = ua;
        r?;
        let limit = self.limit(&self.ua);
        let ok = dt >= 0.0 && dt <= limit;
        if !ok {
            return Err(SchemeError::Unstable { scheme: self.variant.name().into(), dt, limit });
        }
        self.switching = Switching::default();
        let t0 = std::mem::take(&mut self.t);
        let mut s1 = std::mem::take(&mut self.s1);
        let mut s2 = std::mem::take(&mut self.s2);
        self.stage(&t0, &t0, &mut s1, Rk { alpha: 0.0, beta: 1.0, dt });
        self.stage(&t0, &s1, &mut s2, Rk { alpha: 0.75, beta: 0.25, dt });
        // the third stage reads t0 and s2 only: s1 takes the result. Its weights must sum to
        // exactly 1: the rounded 1/3 and 2/3 sum to 1 - 2^-54, which would drain the heat
        // content by 6e-17 of itself every step.
        let beta = 2.0 / 3.0;
        self.stage(&t0, &s2, &mut s1, Rk { alpha: 1.0 - beta, beta, dt });
        self.t = s1;
        self.s1 = t0;
        self.s2 = s2;
        self.work = Work { pairs: 0, cell_updates: self.switching.evaluated };
        Ok(())
    }

    /// What BQUICK's switch did in the last step.
    pub fn switched_last_step(&self) -> Switching {
        self.switching
    }

    /// `u A` on every face from `flow` [m^3/s]: zero on walls and inactive axes, face `n` of a
    /// periodic axis taken from face `0`.
    fn face_velocities(&self, flow: &Flow, ua: &mut [Vec<f64>; 3]) -> Result<(), SchemeError> {
        if flow.mesh.n != self.mesh.n {
            return Err(SchemeError::Setup(format!(
                "flow on a {:?} mesh given to a scheme on a {:?} mesh",
                flow.mesh.n, self.mesh.n
            )));
        }
        for (a, vel) in [&flow.u, &flow.v, &flow.w].into_iter().enumerate() {
            let ax = &self.axes[a];
            let vel = vel.as_standard_layout();
            let vel = vel.as_slice().expect("standard layout");
            let (n, w) = (ax.n, ax.inner);
            let out = &mut ua[a];
            out.resize(vel.len(), 0.0);
            let mut finite = true;
            if ax.transposed {
                // face (i, j, f) of the flow to (i, f, j)
                for (src, dst) in vel.chunks_exact(w * (n + 1)).zip(out.chunks_exact_mut(w * (n + 1))) {
                    for (f, col) in dst.chunks_exact_mut(w).enumerate() {
                        for (d, line) in col.iter_mut().zip(src.chunks_exact(n + 1)) {
                            finite &= line[f].is_finite();
                            *d = line[f] * ax.area;
                        }
                    }
                }
            } else {
                for (d, v) in out.iter_mut().zip(vel) {
                    finite &= v.is_finite();
                    *d = v * ax.area;
                }
            }
            if !finite {
                let bad = vel.iter().find(|v| !v.is_finite()).expect("a velocity that is not finite");
                return Err(SchemeError::Setup(format!("face velocity {bad} on axis {a} is not finite")));
            }
            for o in 0..ax.outer {
                let line = &mut out[o * (n + 1) * w..(o + 1) * (n + 1) * w];
                if !ax.active {
                    line.fill(0.0);
                } else if ax.periodic {
                    let (first, rest) = line.split_at_mut(w);
                    rest[(n - 1) * w..].copy_from_slice(first);
                } else {
                    line[..w].fill(0.0);
                    line[n * w..].fill(0.0);
                }
            }
        }
        Ok(())
    }

    /// `1 / max_c s_c` for face velocities `ua` (module doc) [s]. Faces without flux have
    /// `ua = 0` and add nothing; the conduction part of `s_c` is fixed ([`Self::conduction`]).
    fn limit(&self, ua: &[Vec<f64>; 3]) -> f64 {
        let [nx, ny, nz] = self.mesh.n;
        let inv_v = 1.0 / self.mesh.cell_volume();
        let (ux, uy, uz) = (&ua[0], &ua[1], &ua[2]);
        let [cxy, cz] = &self.conduction;
        let p = ny * nz;
        let (fy, fz) = ((ny + 1) * nz, ny * (nz + 1));
        let transposed = self.axes[2].transposed;
        let out = |u0: f64, u1: f64| u1.max(0.0) + (-u0).max(0.0);
        // s_c of the cells of plane i into r (zt: scratch); returns their largest
        let body = |i: usize, r: &mut [f64], zt: &mut [f64]| -> f64 {
            let (ux0, ux1) = (&ux[i * p..][..p], &ux[(i + 1) * p..][..p]);
            let (uy0, uy1, c) = (&uy[i * fy..][..p], &uy[i * fy + nz..][..p], &cxy[i * p..][..p]);
            for m in 0..p {
                r[m] = (out(ux0[m], ux1[m]) + out(uy0[m], uy1[m])) * inv_v + c[m];
            }
            let (uzp, c) = (&uz[i * fz..][..fz], &cz[i * p..][..p]);
            if transposed {
                // the z part face position by face position across the lines, then added cell by cell
                let (u0, u1) = (&uzp[..p], &uzp[ny..][..p]);
                for m in 0..p {
                    zt[m] = out(u0[m], u1[m]) * inv_v + c[m];
                }
                for k in 0..nz {
                    for (rrow, z) in r.chunks_exact_mut(nz).zip(&zt[k * ny..][..ny]) {
                        rrow[k] += z;
                    }
                }
            } else {
                let rows = r.chunks_exact_mut(nz).zip(c.chunks_exact(nz));
                for ((rr, cr), u) in rows.zip(uzp.chunks_exact(nz + 1)) {
                    for k in 0..nz {
                        rr[k] += out(u[k], u[k + 1]) * inv_v + cr[k];
                    }
                }
            }
            // eight running maxima, so the loop vectorises (max is exact in any order)
            let mut acc = [0.0f64; 8];
            let chunks = r.chunks_exact(8);
            let tail = chunks.remainder().iter().fold(0.0f64, |a, &b| a.max(b));
            for c in chunks {
                for l in 0..8 {
                    acc[l] = if c[l] > acc[l] { c[l] } else { acc[l] };
                }
            }
            acc.iter().fold(tail, |a, &b| a.max(b))
        };
        let scratch = || (vec![0.0; p], vec![0.0; p]);
        let worst = if self.parallel {
            (0..nx).into_par_iter().map_init(scratch, |(r, zt), i| body(i, r, zt)).reduce(|| 0.0, f64::max)
        } else {
            let (mut r, mut zt) = scratch();
            (0..nx).map(|i| body(i, &mut r, &mut zt)).fold(0.0, f64::max)
        };
        if worst > 0.0 {
            1.0 / worst
        } else {
            f64::INFINITY
        }
    }

    /// Stage values of every cell into `out` from stage values `ts`, every face reconstructed
    /// with `R` (see [`Self::planes`]); with `CHECK`, whether any lies outside the bounds.
    fn sweep<R: Recon, const CHECK: bool>(&self, t0: &[f64], ts: &[f64], out: &mut [f64], rk: Rk) -> bool {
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

    /// Per axis, for cell `c`: its position along the axis, the first face and the face stride
    /// of its line, the first cell and the cell stride of its line.
    fn lines_of(&self, c: usize) -> [(usize, usize, usize, usize, usize); 3] {
        let [_, ny, nz] = self.mesh.n;
        let p = ny * nz;
        let (i, rem) = (c / p, c % p);
        let (j, k) = (rem / nz, rem % nz);
        let (zb, zs) = if self.axes[2].transposed { (i * (nz + 1) * ny + j, ny) } else { ((i * ny + j) * (nz + 1), 1) };
        [(i, rem, p, rem, p), (j, i * (ny + 1) * nz + k, nz, i * p + k, nz), (k, zb, zs, (i * ny + j) * nz, 1)]
    }

    /// Switch all faces of `cells` to upwind; the cells beside the newly switched faces go to
    /// `touched` (each once, marked in `self.seen`). Returns (faces newly switched, cells with
    /// a newly switched face, cells that had none left to switch).
    fn switch_cells(&mut self, cells: &[usize], touched: &mut Vec<usize>) -> (u64, u64, u64) {
        let (mut faces, mut switched_cells, mut stuck) = (0u64, 0u64, 0u64);
        for &c in cells {
            let mut any = false;
            for (a, (s, fb, fs, cb, cs)) in self.lines_of(c).into_iter().enumerate() {
                let ax = &self.axes[a];
                if !ax.active {
                    continue;
                }
                for f in [s, s + 1] {
                    // on a periodic axis faces 0 and n are one face
                    let twins: &[usize] = if ax.periodic && (f == 0 || f == ax.n) { &[0, ax.n] } else { &[f] };
                    let mut new = false;
                    for &ff in twins {
                        let Some(st) = ax.stencil[ff] else { continue };
                        let face = fb + ff * fs;
                        if self.upwind[a][face] {
                            continue;
                        }
                        self.upwind[a][face] = true;
                        self.switched.push((a, face));
                        for x in [cb + st[1] * cs, cb + st[2] * cs] {
                            if !self.seen[x] {
                                self.seen[x] = true;
                                touched.push(x);
                            }
                        }
                        new = true;
                    }
                    if new {
                        faces += 1;
                        any = true;
                    }
                }
            }
            if any {
                switched_cells += 1;
            } else {
                stuck += 1;
            }
        }
        (faces, switched_cells, stuck)
    }

    /// BQUICK's flux through face `f` of axis `a` on the line with first face `fb`, face stride
    /// `fs`, first cell `cb` and cell stride `cs` (see [`Self::lines_of`]): upwind where
    /// switched, QUICK elsewhere, with the arithmetic of [`face_run`].
    #[allow(clippy::too_many_arguments)]
    fn switched_flux(&self, a: usize, f: usize, fb: usize, fs: usize, cb: usize, cs: usize, ts: &[f64]) -> f64 {
        let Some(st) = self.axes[a].stencil[f] else { return 0.0 };
        let face = fb + f * fs;
        let [c0, c1, c2, c3] = st.map(|s| cb + s * cs);
        let q = |c: usize| self.rc[c] * ts[c];
        let u = self.ua[a][face];
        let qf = if self.upwind[a][face] {
            Upwind::face(q(c0), q(c1), q(c2), q(c3), u)
        } else {
            Quick::face(q(c0), q(c1), q(c2), q(c3), u)
        };
        u * qf - self.g[a][face] * (ts[c2] - ts[c1])
    }

    /// BQUICK's stage value of cell `c` with the faces switched so far: the arithmetic of
    /// [`Self::planes`], operation for operation, so either gives the same bits.
    fn cell_value(&self, c: usize, t0: &[f64], ts: &[f64], rk: Rk) -> f64 {
        let [x, y, z] = self.lines_of(c);
        let pair = |a: usize, (s, fb, fs, cb, cs): (usize, usize, usize, usize, usize)| {
            (self.switched_flux(a, s, fb, fs, cb, cs, ts), self.switched_flux(a, s + 1, fb, fs, cb, cs, ts))
        };
        let ((x0, x1), (y0, y1)) = (pair(0, x), pair(1, y));
        let mut r = (x0 - x1) + (y0 - y1);
        if self.axes[2].active {
            let (z0, z1) = pair(2, z);
            r += z0 - z1;
        }
        rk.alpha * t0[c] + rk.beta * (ts[c] + rk.dt * r * self.inv_cap[c])
    }

    /// One stage: `out = alpha t0 + beta (ts + dt L(ts))`.
    fn stage(&mut self, t0: &[f64], ts: &[f64], out: &mut [f64], rk: Rk) {
        self.switching.passes += 1;
        self.switching.evaluated += out.len() as u64;
        let outside = match self.variant {
            Variant::Upwind => self.sweep::<Upwind, false>(t0, ts, out, rk),
            Variant::Quick => self.sweep::<Quick, false>(t0, ts, out, rk),
            Variant::Bquick => self.sweep::<Quick, true>(t0, ts, out, rk),
            Variant::VanLeer => self.sweep::<VanLeer, false>(t0, ts, out, rk),
            #[cfg(test)]
            Variant::Leonard => self.sweep::<Leonard, false>(t0, ts, out, rk),
        };
        if !outside {
            return;
        }
        // Only the cells beside a newly switched face change: re-evaluate those.
        let (lo, hi) = self.bounds;
        let mut cells: Vec<usize> = (0..out.len()).filter(|&c| out[c] < lo || out[c] > hi).collect();
        let mut touched = Vec::new();
        while !cells.is_empty() {
            touched.clear();
            let (faces, switched, stuck) = self.switch_cells(&cells, &mut touched);
            // a stuck cell has all faces upwind: nothing can change it any more
            self.switching.unresolved += stuck;
            if faces == 0 {
                break;
            }
            self.switching.faces += faces;
            self.switching.cells += switched;
            self.switching.passes += 1;
            self.switching.evaluated += touched.len() as u64;
            cells.clear();
            for &c in &touched {
                self.seen[c] = false;
                let v = self.cell_value(c, t0, ts, rk);
                out[c] = v;
                if v < lo || v > hi {
                    cells.push(c);
                }
            }
        }
        for (a, face) in self.switched.drain(..) {
            self.upwind[a][face] = false;
        }
    }
}

impl Transport for FiniteVolume {
    fn name(&self) -> &'static str {
        self.variant.name()
    }

    /// Upwind 1, QUICK 3 (module doc), van Leer 2. BQUICK is QUICK wherever it does not switch,
    /// so 3 in smooth regions whose stage values stay inside the bounds; where a smooth extremum
    /// touches a bound the switch clips it and the order there drops.
    /// Plain QUICK makes no boundedness claim; the others are bounded under their limit
    /// (van Leer under half of [`Transport::stable_dt`]).
    fn claims_bounded(&self) -> bool {
        self.variant != Variant::Quick
    }

    fn formal_order(&self) -> f64 {
        match self.variant {
            Variant::Upwind => 1.0,
            Variant::Quick | Variant::Bquick => 3.0,
            Variant::VanLeer => 2.0,
            #[cfg(test)]
            Variant::Leonard => 2.0,
        }
    }

    /// The upwind + diffusion convex-combination limit `1 / max_c s_c` (module doc), the same
    /// for every variant; 0 for a flow on another mesh or with a non-finite face velocity.
    fn stable_dt(&self, flow: &Flow) -> f64 {
        let mut ua = std::array::from_fn(|a| vec![0.0; self.axes[a].n_faces()]);
        match self.face_velocities(flow, &mut ua) {
            Ok(()) => self.limit(&ua),
            Err(_) => 0.0,
        }
    }

    /// Small meshes run serially where they are; a parallel one runs in the pool (see
    /// [`crate::in_pool`]).
    fn advance(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        if self.parallel {
            crate::in_pool(|| self.step(flow, dt))
        } else {
            self.step(flow, dt)
        }
    }

    fn samples(&self) -> Samples<'_> {
        Samples { x: &self.x, y: &self.y, z: &self.z, t: &self.t, w: &self.cap, phase: &self.phase }
    }

    fn work(&self) -> Work {
        self.work
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{compensated_sum, Field, Material, Param};
    use std::f64::consts::PI;
    use std::sync::Arc;

    const ALL: [Variant; 4] = [Variant::Upwind, Variant::Quick, Variant::Bquick, Variant::VanLeer];

    fn mat(rho: f64, c: f64, k: f64) -> Material {
        Material { name: format!("rho{rho}-c{c}-k{k}"), rho, k, c }
    }

    fn problem(
        mesh: Mesh,
        materials: Vec<Material>,
        phase: Field<usize>,
        initial_t: Field<f64>,
        bounds: (f64, f64),
    ) -> Problem {
        Problem { mesh, materials, phase, initial_t, n_pc: 1, bounds }
    }

    fn fv(v: Variant, p: &Problem) -> FiniteVolume {
        FiniteVolume::new(v, p, &Params::new()).unwrap()
    }

    fn energy(s: &FiniteVolume) -> f64 {
        let smp = s.samples();
        compensated_sum(smp.w.iter().zip(smp.t).map(|(w, t)| w * t))
    }

    /// Deterministic pseudo-random numbers in [0, 1) from a position.
    fn noise(p: [f64; 3]) -> f64 {
        let mut h = (p[0] * 1e4) as u64 ^ ((p[1] * 1e4) as u64).rotate_left(21) ^ ((p[2] * 1e4) as u64).rotate_left(42);
        h = h.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        h ^= h >> 29;
        h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
        h ^= h >> 32;
        (h >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Advance `steps` steps of `dt` and return the extreme values met after any step.
    fn run(s: &mut FiniteVolume, flow: &Flow, dt: f64, steps: usize) -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for _ in 0..steps {
            s.advance(flow, dt).unwrap();
            for &t in s.samples().t {
                lo = lo.min(t);
                hi = hi.max(t);
            }
        }
        (lo, hi)
    }

    /// Random field, two materials, uniform flow and diffusion: the heat content
    /// `sum rho c V T` changes by round-off only, on periodic axes and with walls.
    #[test]
    fn conserves_energy() {
        for bc in [[Boundary::Periodic; 3], [Boundary::Wall, Boundary::Periodic, Boundary::Wall]] {
            let mesh = Mesh::new([12, 10, 3], [1.2, 1.0, 0.3], bc).unwrap();
            let vel = if bc[0] == Boundary::Wall { [0.0, -0.4, 0.0] } else { [0.7, -0.4, 0.2] };
            let flow = Flow::from_fn(&mesh, 0.0, |_| vel);
            let p = problem(
                mesh,
                vec![mat(1.0, 1.0, 2e-3), mat(2.0, 3.0, 5e-2)],
                Arc::new(|p| usize::from(p[0] > 0.6)),
                Arc::new(noise),
                (0.0, 1.0),
            );
            for v in ALL {
                let mut s = fv(v, &p);
                let e0 = energy(&s);
                let dt = 0.9 * s.stable_dt(&flow);
                run(&mut s, &flow, dt, 25);
                let rel = (energy(&s) - e0).abs() / e0;
                assert!(rel <= 1e-13, "{bc:?} {}: relative energy change {rel:e}", v.name());
                // no drift either: RK3 weights that summed to 1 - 2^-54 lost 6e-17 per step,
                // 6e-14 over these 1000 steps
                run(&mut s, &flow, dt, 975);
                let rel_long = (energy(&s) - e0).abs() / e0;
                eprintln!(
                    "{bc:?} {}: relative energy change {rel:.1e} after 25 steps, {rel_long:.1e} after 1000",
                    v.name()
                );
                assert!(rel_long <= 1e-14, "{bc:?} {}: relative energy change {rel_long:e} after 1000 steps", v.name());
            }
        }
    }

    /// rms error of `sin(2 pi x)` advected one period at `u = 1` on `n` cells, Courant number
    /// `courant` relative to the upwind limit `dx / u`.
    fn sine_error(v: Variant, n: usize, courant: f64) -> f64 {
        let dx = 1.0 / n as f64;
        let mesh = Mesh::new([n, 1, 1], [1.0, dx, dx], [Boundary::Periodic; 3]).unwrap();
        let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.0, 0.0]);
        let exact = |p: [f64; 3]| (2.0 * PI * p[0]).sin();
        let p = problem(mesh, vec![mat(1.0, 1.0, 0.0)], Arc::new(|_| 0), Arc::new(exact), (-1.0, 1.0));
        let mut s = fv(v, &p);
        let limit = s.stable_dt(&flow);
        assert!((limit - dx).abs() < 1e-12 * dx);
        let steps = (1.0 / (courant * limit)).round() as usize;
        run(&mut s, &flow, 1.0 / steps as f64, steps);
        let smp = s.samples();
        let e2: f64 = smp.x.iter().zip(smp.t).map(|(&x, &t)| (t - exact([x, 0.0, 0.0])).powi(2)).sum();
        (e2 / n as f64).sqrt()
    }

    fn orders(v: Variant, ns: &[usize], courant: f64) -> (Vec<f64>, Vec<f64>) {
        let e: Vec<f64> = ns.iter().map(|&n| sine_error(v, n, courant)).collect();
        let o = e
            .windows(2)
            .zip(ns.windows(2))
            .map(|(e, n)| (e[0] / e[1]).ln() / (n[1] as f64 / n[0] as f64).ln())
            .collect();
        (e, o)
    }

    /// Observed order of advection of a sine at Courant number 0.5 (dt ~ dx, so RK3's
    /// O(dt^3) time error does not hide a third-order space error). Upwind's error is
    /// `1 - exp(-2 pi^2 dx)` of the amplitude, whose local order is `1 - pi^2 dx`
    /// (0.95 between n = 128 and 256, 0.97 between 256 and 512): tolerance 0.1. QUICK's
    /// leading error is the `dx^3 / 12 q''''` dissipation plus RK3's dispersion, both O(dx^3),
    /// with O(dx) relative corrections (measured: within 0.01 of 3 from n = 32): tolerance
    /// 0.05, which Leonard's point-value weights (second order in this conservative form) fail.
    #[test]
    fn observed_order_of_advection() {
        let (e, o) = orders(Variant::Upwind, &[128, 256, 512], 0.5);
        eprintln!("upwind: errors {e:?}, orders {o:?}");
        for &oi in &o {
            assert!((oi - 1.0).abs() <= 0.1, "upwind order {oi}");
        }
        let (e, o) = orders(Variant::Quick, &[32, 64, 128], 0.5);
        eprintln!("quick: errors {e:?}, orders {o:?}");
        for &oi in &o {
            assert!((oi - 3.0).abs() <= 0.05, "quick order {oi}");
        }
        // the test can fail: the point-value weights are second order here
        let (e, o) = orders(Variant::Leonard, &[32, 64, 128], 0.5);
        eprintln!("quick, Leonard's weights: errors {e:?}, orders {o:?}");
        assert!(o.iter().all(|oi| (oi - 2.0).abs() <= 0.1), "{o:?}");
        let (e, o) = orders(Variant::VanLeer, &[32, 64, 128], 0.5);
        eprintln!("vanleer: errors {e:?}, orders {o:?}");
        let (e, o) = orders(Variant::Bquick, &[32, 64, 128], 0.5);
        eprintln!("bquick (bounds = extrema): errors {e:?}, orders {o:?}");
    }

    /// Square wave of jump 1 advected one period at Courant numbers 0.5 and 1.0 of the upwind
    /// limit; returns the largest excursion beyond [0, 1] after any step.
    fn square_wave(v: Variant, courant: f64) -> (f64, FiniteVolume) {
        let n = 64;
        let dx = 1.0 / n as f64;
        let mesh = Mesh::new([n, 1, 1], [1.0, dx, dx], [Boundary::Periodic; 3]).unwrap();
        let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.0, 0.0]);
        let init = |p: [f64; 3]| {
            if (0.25..0.75).contains(&p[0]) {
                1.0
            } else {
                0.0
            }
        };
        let p = problem(mesh, vec![mat(1.0, 1.0, 0.0)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
        let mut s = fv(v, &p);
        let dt = courant * s.stable_dt(&flow);
        let (lo, hi) = run(&mut s, &flow, dt, (1.0 / dt).round() as usize);
        ((hi - 1.0).max(-lo).max(0.0), s)
    }

    /// Upwind and BQUICK stay inside the bounds at Courant 0.5 and 1.0 of the upwind limit,
    /// QUICK does not. Van Leer's forward-Euler step is bounded up to Courant 0.5 only (module
    /// doc): bounded at 0.5, and it does overshoot at 1.0.
    #[test]
    fn boundedness_of_a_square_wave() {
        for courant in [0.5, 1.0] {
            for v in [Variant::Upwind, Variant::Bquick, Variant::VanLeer, Variant::Quick] {
                let (over, s) = square_wave(v, courant);
                eprintln!(
                    "{} at Courant {courant}: overshoot {over:e}, last step {:?}",
                    v.name(),
                    s.switched_last_step()
                );
                match v {
                    Variant::Quick => assert!(over > 1e-3, "quick should overshoot, got {over:e}"),
                    Variant::VanLeer if courant > 0.5 => {
                        assert!(over > 1e-3, "vanleer at {courant}: {over:e}")
                    }
                    _ => assert!(over <= 1e-12, "{} at Courant {courant}: overshoot {over:e}", v.name()),
                }
                let sw = s.switched_last_step();
                if v == Variant::Bquick {
                    assert!(sw.faces > 0 && sw.cells > 0 && sw.passes > 3 && sw.unresolved == 0, "{sw:?}");
                    assert!(sw.evaluated > 64 * 3 && sw.evaluated <= 64 * 3 + 2 * sw.faces, "{sw:?}");
                } else {
                    assert_eq!(sw, Switching { passes: 3, evaluated: 64 * 3, ..Switching::default() });
                }
                assert_eq!(s.work().cell_updates, sw.evaluated);
            }
        }
    }

    /// A block advected diagonally on a periodic 2D mesh: BQUICK bounded in several dimensions.
    #[test]
    fn bquick_bounded_in_2d() {
        let mesh = Mesh::new([40, 40, 3], [1.0, 1.0, 0.075], [Boundary::Periodic; 3]).unwrap();
        let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.6, 0.0]);
        let init = |p: [f64; 3]| {
            if (0.2..0.5).contains(&p[0]) && (0.3..0.6).contains(&p[1]) {
                1.0
            } else {
                0.0
            }
        };
        let p = problem(mesh, vec![mat(1.0, 1.0, 1e-4)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
        for v in [Variant::Bquick, Variant::Upwind] {
            let mut s = fv(v, &p);
            let dt = s.stable_dt(&flow);
            let (lo, hi) = run(&mut s, &flow, dt, 60);
            assert!(lo >= -1e-12 && hi <= 1.0 + 1e-12, "{}: [{lo:e}, {hi}]", v.name());
        }
        let mut s = fv(Variant::Quick, &p);
        let dt = s.stable_dt(&flow);
        let (lo, hi) = run(&mut s, &flow, dt, 60);
        assert!(lo < -1e-3 && hi > 1.0 + 1e-3, "quick: [{lo:e}, {hi}]");
    }

    /// A closed box (walls in x and y) stirred by a discretely divergence-free vortex, from a
    /// streamfunction at the cell corners, with no flow through the walls: the mirrored
    /// stencils next to the walls keep upwind and BQUICK bounded, van Leer bounded at half the
    /// limit, energy conserved; QUICK leaves the bounds.
    #[test]
    fn closed_box_with_walls() {
        let n = 32;
        let dx = 1.0 / n as f64;
        let mesh = Mesh::new([n, n, 1], [1.0, 1.0, dx], [Boundary::Wall, Boundary::Wall, Boundary::Periodic]).unwrap();
        let psi = |i: usize, j: usize| (PI * i as f64 * dx).sin() * (PI * j as f64 * dx).sin() / PI;
        let mut flow = Flow::at_rest(&mesh);
        for i in 0..=n {
            for j in 0..n {
                flow.u[[i, j, 0]] = (psi(i, j + 1) - psi(i, j)) / dx;
            }
        }
        for i in 0..n {
            for j in 0..=n {
                flow.v[[i, j, 0]] = -(psi(i + 1, j) - psi(i, j)) / dx;
            }
        }
        assert!(flow.max_divergence() < 1e-12);
        let init = |p: [f64; 3]| {
            if (0.1..0.4).contains(&p[0]) && (0.3..0.6).contains(&p[1]) {
                1.0
            } else {
                0.0
            }
        };
        let p = problem(mesh, vec![mat(1.0, 1.0, 1e-5)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
        for (v, courant) in
            [(Variant::Upwind, 1.0), (Variant::Bquick, 1.0), (Variant::VanLeer, 0.5), (Variant::Quick, 1.0)]
        {
            let mut s = fv(v, &p);
            let e0 = energy(&s);
            let dt = courant * s.stable_dt(&flow);
            let (lo, hi) = run(&mut s, &flow, dt, 150);
            let over = (hi - 1.0).max(-lo);
            let rel = (energy(&s) - e0).abs() / e0;
            eprintln!("{} in a closed box at Courant {courant}: overshoot {over:e}, energy change {rel:e}", v.name());
            assert!(rel <= 1e-13, "{}: energy {rel:e}", v.name());
            if v == Variant::Quick {
                assert!(over > 1e-3, "quick: {over:e}");
            } else {
                assert!(over <= 1e-12, "{}: {over:e}", v.name());
            }
        }
    }

    /// With bounds the field never reaches, BQUICK is QUICK, bit for bit.
    #[test]
    fn bquick_with_loose_bounds_is_quick() {
        let n = 32;
        let dx = 1.0 / n as f64;
        let mesh = Mesh::new([n, 4, 1], [1.0, 4.0 * dx, dx], [Boundary::Periodic, Boundary::Wall, Boundary::Periodic])
            .unwrap();
        let flow = Flow::from_fn(&mesh, 0.0, |_| [1.0, 0.0, 0.0]);
        let p = problem(
            mesh,
            vec![mat(1.0, 1.0, 1e-3)],
            Arc::new(|_| 0),
            Arc::new(|p| (2.0 * PI * p[0]).sin() + 0.1 * p[1]),
            (-2.0, 2.0),
        );
        let (mut a, mut b) = (fv(Variant::Quick, &p), fv(Variant::Bquick, &p));
        let dt = a.stable_dt(&flow);
        run(&mut a, &flow, dt, 40);
        run(&mut b, &flow, dt, 40);
        assert!(a.samples().t.iter().zip(b.samples().t).all(|(x, y)| x.to_bits() == y.to_bits()));
        assert_eq!(b.switched_last_step(), Switching { passes: 3, evaluated: 3 * 128, ..Switching::default() });
    }

    /// erf by its Taylor series (|x| < 3) and asymptotic tail (error below 1e-6 there).
    fn erf(x: f64) -> f64 {
        let ax = x.abs();
        let v = if ax < 3.0 {
            let (mut term, mut sum, mut k) = (ax, ax, 0.0);
            while term.abs() > 1e-17 * sum.abs() {
                k += 1.0;
                term *= -ax * ax / k;
                sum += term / (2.0 * k + 1.0);
            }
            2.0 / PI.sqrt() * sum
        } else {
            1.0 - (-ax * ax).exp() / (ax * PI.sqrt()) * (1.0 - 0.5 / (ax * ax) + 0.75 / ax.powi(4))
        };
        v.copysign(x)
    }

    /// Semi-infinite media in contact (walls in x far away, no flow), `rho c` 1000 : 1 and
    /// `k` 100 : 1: the profile follows the erf solution with the contact temperature
    /// `T_i = (e_A T_A + e_B T_B) / (e_A + e_B)`, `e = sqrt(k rho c)`; the heat flux
    /// `k dT/dx` is continuous across the interface and equals the exact one at the faces
    /// either side of it and at the interface face (where the arithmetic mean of `k` would
    /// put 25 times the harmonic conductance); energy is conserved.
    #[test]
    fn two_materials_flux_is_continuous() {
        let n = 200;
        let dx = 1.0 / n as f64;
        let mesh =
            Mesh::new([n, 1, 1], [1.0, dx, dx], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
        let (ma, mb) = (mat(1.0, 1000.0, 1.0), mat(1.0, 1.0, 0.01));
        let (ta, tb) = (1.0, 0.0);
        let p = problem(
            mesh,
            vec![ma.clone(), mb.clone()],
            Arc::new(|p| usize::from(p[0] > 0.5)),
            Arc::new(move |p| if p[0] < 0.5 { ta } else { tb }),
            (0.0, 1.0),
        );
        let flow = Flow::at_rest(&p.mesh);
        let (ea, eb) = ((ma.k * ma.rho * ma.c).sqrt(), (mb.k * mb.rho * mb.c).sqrt());
        let ti = (ea * ta + eb * tb) / (ea + eb);
        for v in ALL {
            let mut s = fv(v, &p);
            let e0 = energy(&s);
            let limit = s.stable_dt(&flow);
            // the limit is set by the first cell of B: (k_f + k_B) / (rho c dx^2)
            let kf = 2.0 * ma.k * mb.k / (ma.k + mb.k);
            assert!((limit * (kf + mb.k) / (mb.rho * mb.c * dx * dx) - 1.0).abs() < 1e-12);
            let dt = 0.9 * limit;
            let steps = 800;
            run(&mut s, &flow, dt, steps);
            let time = steps as f64 * dt;
            let rel = (energy(&s) - e0).abs() / e0;
            assert!(rel <= 1e-13, "{}: energy {rel:e}", v.name());
            let t = s.samples().t;
            let exact = |x: f64| {
                if x < 0.5 {
                    ti + (ta - ti) * erf((0.5 - x) / (2.0 * (ma.alpha() * time).sqrt()))
                } else {
                    ti + (tb - ti) * erf((x - 0.5) / (2.0 * (mb.alpha() * time).sqrt()))
                }
            };
            let err = (0..n).map(|i| (t[i] - exact((i as f64 + 0.5) * dx)).abs()).fold(0.0, f64::max);
            // fluxes [W/m^2] through the face inside A next to the interface, the interface
            // face and the face inside B next to it
            let m = n / 2;
            let fa = ma.k * (t[m - 2] - t[m - 1]) / dx;
            let fi = kf * (t[m - 1] - t[m]) / dx;
            let fb = mb.k * (t[m] - t[m + 1]) / dx;
            // exact flux at the interface, and at the faces one cell into A and into B
            let fexact = ea * (ta - ti) / (PI * time).sqrt();
            let (ea_face, eb_face) = (
                fexact * (-dx * dx / (4.0 * ma.alpha() * time)).exp(),
                fexact * (-dx * dx / (4.0 * mb.alpha() * time)).exp(),
            );
            eprintln!(
                "{}: t = {time:.4} s, max error {err:.2e}; fluxes [W/m^2] A {fa:.5e} ({ea_face:.5e}), \
                 interface {fi:.5e} ({fexact:.5e}), B {fb:.5e} ({eb_face:.5e})",
                v.name()
            );
            // O(dx^2 / (alpha t)) ~ 1e-3 central-difference and time errors: 5e-4 of Delta T
            // in T, 0.5 % in the fluxes
            assert!(err < 5e-4, "{}: max error {err:e}", v.name());
            for (f, e) in [(fa, ea_face), (fi, fexact), (fb, eb_face)] {
                assert!((f / e - 1.0).abs() < 5e-3, "{}: flux {f:e} vs {e:e}", v.name());
            }
        }
    }

    /// A step above the limit is refused, one at or below it is taken; a flow on another mesh
    /// is refused.
    #[test]
    fn refuses_unstable_step() {
        let mesh =
            Mesh::new([8, 6, 3], [1.0, 0.75, 0.375], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
        let flow = Flow::from_fn(&mesh, 0.0, |p| [0.0, 1.0 + p[0], 0.3]);
        let p = problem(mesh, vec![mat(2.0, 3.0, 0.05)], Arc::new(|_| 0), Arc::new(noise), (0.0, 1.0));
        let other = Flow::at_rest(&Mesh::new([8, 6, 4], [1.0; 3], [Boundary::Periodic; 3]).unwrap());
        for v in ALL {
            let mut s = fv(v, &p);
            let lim = s.stable_dt(&flow);
            // by hand: the cell at the largest v (next to the wall at x = 1) has outflow
            // through one y-face and one z-face and conducts through 5 faces (not the wall)
            let dx = 0.125;
            let vmax = 1.0 + 7.5 * dx;
            let rc = 6.0;
            let s_max = (vmax + 0.3) / dx + 0.05 * 5.0 / (rc * dx * dx);
            assert!((lim * s_max - 1.0).abs() < 1e-12, "{} limit {lim} vs {}", v.name(), 1.0 / s_max);
            assert!(matches!(s.advance(&flow, 1.01 * lim), Err(SchemeError::Unstable { .. })));
            assert!(s.advance(&flow, lim).is_ok());
            assert!(s.advance(&flow, 0.5 * lim).is_ok());
            assert!(matches!(s.advance(&other, 0.5 * lim), Err(SchemeError::Setup(_))));
            assert_eq!(s.stable_dt(&other), 0.0);
        }
    }

    /// A face velocity that is not finite is refused on every axis, on a wall face too (the
    /// short z-lines' face layout included): `stable_dt` is 0 and `advance` names it.
    #[test]
    fn refuses_non_finite_velocity() {
        let mesh =
            Mesh::new([5, 4, 3], [1.0, 0.8, 0.6], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
        let p = problem(mesh, vec![mat(1.0, 1.0, 0.01)], Arc::new(|_| 0), Arc::new(noise), (0.0, 1.0));
        let base = Flow::from_fn(&p.mesh, 0.0, |_| [0.1, 0.2, 0.3]);
        for (a, bad, at) in [(0, f64::NAN, [0, 1, 1]), (1, f64::INFINITY, [2, 3, 1]), (2, f64::NEG_INFINITY, [4, 2, 3])]
        {
            let mut flow = base.clone();
            match a {
                0 => flow.u[at] = bad,
                1 => flow.v[at] = bad,
                _ => flow.w[at] = bad,
            }
            let mut s = fv(Variant::Bquick, &p);
            assert_eq!(s.stable_dt(&flow), 0.0);
            let e = s.advance(&flow, 1e-3).unwrap_err().to_string();
            assert!(e.contains(&format!("face velocity {bad} on axis {a} is not finite")), "{e}");
            assert!(s.advance(&base, 1e-3).is_ok());
        }
    }

    /// The same 1D problem along x, y or z (with walls or periodic), and along x on a mesh
    /// with 3 cells in y and z, gives the same bits: every axis path agrees.
    #[test]
    fn axes_agree_bit_for_bit() {
        let n = 24;
        let dx = 1.0 / n as f64;
        for bc in [Boundary::Periodic, Boundary::Wall] {
            let init = |x: f64| {
                if (0.3..0.6).contains(&x) {
                    1.0
                } else {
                    0.2 * x
                }
            };
            let runs: Vec<Vec<f64>> = (0..4)
                .map(|a: usize| {
                    let ax = a.min(2);
                    let mut cells = if a == 3 { [3, 3, 3] } else { [1, 1, 1] };
                    let ax = if a == 3 { 0 } else { ax };
                    cells[ax] = n;
                    let mut len = [cells[0] as f64 * dx, cells[1] as f64 * dx, cells[2] as f64 * dx];
                    len[ax] = 1.0;
                    let mut bcs = [Boundary::Periodic; 3];
                    bcs[ax] = bc;
                    let mesh = Mesh::new(cells, len, bcs).unwrap();
                    let speed = if bc == Boundary::Wall { 0.0 } else { 0.8 };
                    let flow = Flow::from_fn(&mesh, 0.0, |_| {
                        let mut u = [0.0; 3];
                        u[ax] = speed;
                        u
                    });
                    let p = problem(
                        mesh,
                        vec![mat(1.0, 1.0, 2e-3), mat(3.0, 1.0, 1e-2)],
                        Arc::new(move |p| usize::from(p[ax] > 0.5)),
                        Arc::new(move |p| init(p[ax])),
                        (0.0, 1.0),
                    );
                    let mut out = vec![];
                    for v in ALL {
                        let mut s = fv(v, &p);
                        // the same step for all (the 3 x 3 cross-section conducts through more
                        // faces, so its limit is lower)
                        let dt = 0.4 * dx;
                        assert!(dt < s.stable_dt(&flow));
                        run(&mut s, &flow, dt, 30);
                        // one line along the axis
                        let t = s.samples().t;
                        out.extend((0..n).map(|i| {
                            let mut c = [0; 3];
                            c[ax] = i;
                            t[p.mesh.index(c[0], c[1], c[2])]
                        }));
                    }
                    out
                })
                .collect();
            for (a, r) in runs.iter().enumerate().skip(1) {
                assert!(r.iter().zip(&runs[0]).all(|(x, y)| x.to_bits() == y.to_bits()), "{bc:?}: run {a}");
            }
        }
    }

    /// Axes of one and two cells, walls and periodic: steps run and conserve energy.
    #[test]
    fn small_axes_work() {
        for cells in [[1, 1, 1], [2, 1, 2], [5, 2, 1], [3, 2, 3]] {
            for bc in
                [[Boundary::Wall; 3], [Boundary::Periodic; 3], [Boundary::Periodic, Boundary::Wall, Boundary::Periodic]]
            {
                let mesh = Mesh::new(cells, [1.0, 0.7, 0.4], bc).unwrap();
                let vel = |a: usize| {
                    if bc[a] == Boundary::Periodic {
                        0.3 + 0.1 * a as f64
                    } else {
                        0.0
                    }
                };
                let flow = Flow::from_fn(&mesh, 0.0, |_| [vel(0), vel(1), vel(2)]);
                let p = problem(mesh, vec![mat(1.0, 2.0, 0.01)], Arc::new(|_| 0), Arc::new(noise), (0.0, 1.0));
                for v in ALL {
                    let mut s = fv(v, &p);
                    let e0 = energy(&s);
                    let dt = s.stable_dt(&flow).min(1.0);
                    let (lo, hi) = run(&mut s, &flow, dt, 5);
                    assert!(lo.is_finite() && hi.is_finite());
                    assert!((energy(&s) - e0).abs() <= 1e-13 * e0, "{cells:?} {bc:?} {}", v.name());
                }
            }
        }
    }

    /// Parallel loops: the same bits on 1 and 2 threads, switching counts included.
    #[test]
    fn bit_identical_across_thread_counts() {
        let mesh = Mesh::new([64, 64, 4], [1.0, 1.0, 1.0 / 16.0], [Boundary::Periodic; 3]).unwrap();
        assert!(mesh.n_cells() >= PARALLEL_MIN_CELLS);
        let flow = Flow::from_fn(&mesh, 0.0, |p| [(2.0 * PI * p[1]).sin(), (2.0 * PI * p[0]).sin(), 0.0]);
        let init = |p: [f64; 3]| {
            if (0.2..0.6).contains(&p[0]) && (0.3..0.5).contains(&p[1]) {
                1.0
            } else {
                noise(p) * 0.1
            }
        };
        let p = problem(mesh, vec![mat(1.0, 1.0, 1e-4)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
        for v in ALL {
            let go = |threads: usize| {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| {
                    let mut s = fv(v, &p);
                    let dt = s.stable_dt(&flow);
                    run(&mut s, &flow, dt, 6);
                    (s.samples().t.to_vec(), s.switched_last_step())
                })
            };
            let (a, sa) = go(1);
            let (b, sb) = go(2);
            assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()), "{}", v.name());
            assert_eq!(sa, sb);
            if v == Variant::Bquick {
                assert!(sa.faces > 0, "{sa:?}");
            }
        }
    }

    /// The sweep compiled for each vector width the CPU has gives the portable sweep's bits:
    /// every variant, short and long z-lines, walls, the parallel path, BQUICK's switching.
    #[test]
    fn vector_widths_agree_bit_for_bit() {
        #[allow(unused_mut)]
        let mut isas = vec![Isa::Portable];
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2") {
                isas.push(Isa::Avx2);
            }
            if std::arch::is_x86_feature_detected!("avx512f") && std::arch::is_x86_feature_detected!("avx512vl") {
                isas.push(Isa::Avx512);
            }
        }
        eprintln!("vector widths compared: {isas:?}");
        let (p, w) = (Boundary::Periodic, Boundary::Wall);
        for (cells, bc) in
            [([13, 10, 3], [p; 3]), ([9, 7, 11], [w, p, w]), ([10, 9, 2], [p, w, p]), ([64, 64, 4], [p; 3])]
        {
            let mesh = Mesh::new(cells, [1.0, 0.8, 0.6], bc).unwrap();
            let vel = |a: usize, s: f64| if bc[a] == w { 0.0 } else { s };
            let flow = Flow::from_fn(&mesh, 0.0, |x| {
                [vel(0, (2.0 * PI * x[1]).sin() + 0.3), vel(1, (2.0 * PI * x[0]).sin() - 0.2), vel(2, 0.4)]
            });
            let init = |x: [f64; 3]| {
                if (0.2..0.6).contains(&x[0]) && (0.3..0.5).contains(&x[1]) {
                    1.0
                } else {
                    0.3 * noise(x)
                }
            };
            let p = problem(
                mesh,
                vec![mat(1.0, 1.0, 1e-3), mat(2.0, 1.5, 4e-3)],
                Arc::new(|x| usize::from(x[2] > 0.3)),
                Arc::new(init),
                (0.0, 1.0),
            );
            for v in ALL {
                let runs: Vec<_> = isas
                    .iter()
                    .map(|&isa| {
                        let mut s = fv(v, &p);
                        s.isa = isa;
                        let dt = s.stable_dt(&flow);
                        let mut faces = 0;
                        for _ in 0..8 {
                            s.advance(&flow, dt).unwrap();
                            faces += s.switched_last_step().faces;
                        }
                        (s.samples().t.to_vec(), faces)
                    })
                    .collect();
                if v == Variant::Bquick {
                    assert!(runs[0].1 > 0, "{cells:?}: no switching");
                }
                for (isa, r) in isas.iter().zip(&runs).skip(1) {
                    assert!(
                        r.0.iter().zip(&runs[0].0).all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{cells:?} {} {isa:?}",
                        v.name()
                    );
                    assert_eq!(r.1, runs[0].1);
                }
            }
        }
    }

    #[test]
    fn registry_samples_and_params() {
        let mesh =
            Mesh::new([4, 3, 2], [2.0, 1.5, 1.0], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
        let p = problem(
            mesh,
            vec![mat(1.0, 2.0, 0.1), mat(3.0, 5.0, 0.2)],
            Arc::new(|p| usize::from(p[1] > 0.75)),
            Arc::new(|p| 300.0 + p[0]),
            (300.0, 302.0),
        );
        for v in ALL {
            let s = crate::build(v.name(), &p, &Params::new()).unwrap();
            assert_eq!(s.name(), v.name());
            let smp = s.samples();
            assert_eq!(smp.len(), 24);
            let c = p.mesh.index(3, 2, 1);
            assert_eq!([smp.x[c], smp.y[c], smp.z[c]], p.mesh.cell_centre(3, 2, 1));
            assert_eq!(smp.t[c], 300.0 + 3.5 * 0.5);
            assert_eq!(smp.phase[c], 1);
            assert_eq!(smp.w[c], 15.0 * 0.125);
            assert_eq!(smp.w[p.mesh.index(0, 0, 0)], 2.0 * 0.125);
            let mut q = Params::new();
            q.insert("limiter".into(), Param::Text("minmod".into()));
            let e = crate::build(v.name(), &p, &q).err().unwrap().to_string();
            assert!(e.contains("unknown parameter `limiter`"), "{e}");
        }
        // bquick needs the initial field inside the bounds
        let bad = Problem { bounds: (300.0, 301.0), ..p };
        assert!(FiniteVolume::new(Variant::Bquick, &bad, &Params::new()).is_err());
        assert!(FiniteVolume::new(Variant::Quick, &bad, &Params::new()).is_ok());
    }

    /// Throughput on a 96 x 96 x 3 periodic mesh on one thread (run with `--ignored --nocapture`).
    #[test]
    #[ignore]
    fn throughput() {
        let mesh = Mesh::new([96, 96, 3], [1.0, 1.0, 3.0 / 96.0], [Boundary::Periodic; 3]).unwrap();
        let flow = Flow::from_fn(&mesh, 0.0, |p| [(2.0 * PI * p[1]).sin(), (2.0 * PI * p[0]).sin(), 0.0]);
        let init = |p: [f64; 3]| {
            if (0.2..0.6).contains(&p[0]) && (0.3..0.5).contains(&p[1]) {
                1.0
            } else {
                0.0
            }
        };
        let p = problem(mesh, vec![mat(1.0, 1.0, 1e-4)], Arc::new(|_| 0), Arc::new(init), (0.0, 1.0));
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        pool.install(|| {
            for v in ALL {
                let mut s = fv(v, &p);
                let dt = 0.8 * s.stable_dt(&flow);
                run(&mut s, &flow, dt, 20);
                let steps = 400;
                let mut updates = 0u64;
                let start = std::time::Instant::now();
                for _ in 0..steps {
                    s.advance(&flow, dt).unwrap();
                    updates += s.work().cell_updates;
                }
                let secs = start.elapsed().as_secs_f64();
                eprintln!(
                    "{:8}: {:.3} ms/step, {:.3e} cell-updates/s on one thread; last step {:?}",
                    v.name(),
                    1e3 * secs / steps as f64,
                    updates as f64 / secs,
                    s.switched_last_step()
                );
            }
        });
    }
}
