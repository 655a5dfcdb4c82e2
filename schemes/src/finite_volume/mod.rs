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
//! # Face reconstructions
//!
//! Face `f` lies between cells `i-1` and `i`; each reconstruction gives `q_f` from
//! `q_{i-2} .. q_{i+1}` and the sign of `u_f`, one file each, with its equations and
//! citation: `upwind.rs` (order 1), `quick.rs` (order 3), `van_leer.rs` (order 2, TVD);
//! `bquick` is QUICK with faces switched to upwind (`bquick.rs`).
//!
//! # Time integration
//!
//! Three-stage SSP Runge–Kutta of Shu & Osher (1988, J. Comput. Phys. 77, 439):
//! `T1 = T0 + dt L(T0)`, `T2 = 3/4 T0 + 1/4 (T1 + dt L(T1))`, `T3 = 1/3 T0 + 2/3 (T2 + dt L(T2))`.
//! Each stage is a convex combination of `T0` and a forward-Euler step, so any bound that the
//! Euler step keeps is kept by the step.
//!
//! The stage sweep over the mesh, shared by every reconstruction, is in `sweep.rs`.
//!
//! # Stable step
//!
//! [`Transport::stable_dt`] returns `1 / max_c s_c`, the step under which the forward-Euler
//! step, and so every stage, is a convex combination: `s_c` sums the outflow rates
//! `|u_f| A / V` and the conduction rates `k_f A / (dx (rho c)_c V)` of cell `c`, with the
//! outflow part doubled for van Leer, whose limited faces can weigh the cell behind by twice
//! the upwind weight (Courant 1/2; `stable_step.rs` gives the analysis). `advance` refuses a
//! larger step. Upwind, BQUICK and van Leer are bounded under it; QUICK makes no claim.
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
//! [`Work::cell_updates`] counts the cell values computed: cells times 3 stages, plus the cells
//! BQUICK re-evaluates.
//!
//! # Interface
//!
//! By default every cell takes the phase at its centre (a staircase interface). With the
//! parameter `interface = "fractions"` (ours) each cell takes its `rho c`, `k` and initial `T`
//! from the phase fractions inside it (`fractions.rs`), the same knowledge of the interface as
//! a particle scheme's.
//!
//! # Form
//!
//! `rho c` is fixed per cell, so where a discrete flux crosses faces between cells of two
//! phases (a flow along a curved interface, whose staircase the face fluxes do not follow)
//! the conservative form above carries the heat content of one phase into a cell of the
//! other: a face bringing water's `rho c T` into an air cell raises its `T` by the ratio of the
//! heat capacities (3530 for water and air), conservative but unbounded. The parameter
//! `form = "advective"` (ours) solves instead the advective form of the same equation,
//! `rho c (dT/dt + u . grad T) = div(k grad T)`, the one two-phase codes with a fixed or
//! transported `rho c` field commonly solve for the temperature, by Strang splitting:
//!
//! ```text
//! T* = C(dt/2) T^n,   T** = A(dt) T*,   T^{n+1} = C(dt/2) T**,
//! ```
//!
//! `C` the conduction of the module's scheme with the fluid at rest, `A` the transport of `T`
//! as a passive scalar (`rho c = 1`, no conduction) with the same reconstruction. For a
//! divergence-free flow `A` is `dT_c/dt = -sum_f u_f A T_f / V`, bounded under the Courant
//! limit with upwind, BQUICK or van Leer faces, and it keeps `sum V T`, not `sum rho c V T`:
//! the heat content then changes by `sum_f u_f A T_f ((rho c)_R - (rho c)_L)` over the faces
//! between phases, which the study reports as the energy drift. Where one material fills the
//! mesh, both forms solve the same equation, the split one to second order in `dt`.
//! A step costs three RK3 steps.
//!
//! Where the phase moves with a two-phase flow's VOF ([`Problem::vof`], the hot bubble), the
//! cells' capacities move with it and the variants take `form = "vof"` instead, the default
//! there and the only form allowed ([`two_phase`]): the heat carried with the VOF's own
//! phase-volume fluxes, read from each step's [`crate::mesh::PhaseStep`]. No other parameter:
//! each variant rejects any other.

mod bquick;
mod fractions;
mod quick;
mod stable_step;
mod sweep;
pub mod two_phase;
mod upwind;
mod van_leer;

#[cfg(test)]
mod tests;

use crate::mesh::{Flow, Mesh};
use crate::{ParamReader, Params, Problem, Samples, SchemeError, Transport, Work};
use quick::Quick;
use sweep::{Axis, Isa};
use upwind::Upwind;
use van_leer::VanLeer;

/// Meshes with at least this many cells run their loops over x-planes in parallel.
pub const PARALLEL_MIN_CELLS: usize = 1 << 14;

/// The four finite-volume variants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Upwind,
    Quick,
    Bquick,
    VanLeer,
}

impl Variant {
    pub const ALL: [Variant; 4] = [Variant::Upwind, Variant::Quick, Variant::Bquick, Variant::VanLeer];

    /// The variant of registry name `name`.
    pub fn named(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Registry name.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Upwind => "upwind",
            Variant::Quick => "quick",
            Variant::Bquick => "bquick",
            Variant::VanLeer => "vanleer",
        }
    }

    /// Spatial order of the variant's faces in smooth regions.
    pub fn formal_order(self) -> f64 {
        match self {
            Variant::Upwind => 1.0,
            Variant::Quick | Variant::Bquick => 3.0,
            Variant::VanLeer => 2.0,
        }
    }
}

/// Build `variant` for `problem` with `params`: on a problem whose phase moves with a two-phase
/// flow's VOF ([`Problem::vof`]), or with `form = "vof"`, the two-phase heat
/// ([`two_phase::VofForm`]); otherwise [`FiniteVolume`].
pub fn build(variant: Variant, problem: &Problem, params: &Params) -> Result<Box<dyn Transport>, SchemeError> {
    let vof_form = matches!(params.get("form"), Some(crate::Param::Text(f)) if f == "vof");
    if problem.vof.is_some() || vof_form {
        Ok(Box::new(two_phase::VofForm::new(variant, problem, params)?))
    } else {
        Ok(Box::new(FiniteVolume::new(variant, problem, params)?))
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
pub(crate) trait Recon: Send + Sync {
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64;
}

/// The weights of one RK3 stage, `out = alpha t0 + beta (ts + dt L(ts))`.
#[derive(Clone, Copy, Debug)]
struct Rk {
    alpha: f64,
    beta: f64,
    dt: f64,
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
    /// With `form = "advective"`, the stand-ins of the transport half of the split ([`Split`]).
    split: Option<Box<Split>>,
}

/// What the transport step `A` of the advective form (module doc, Form) runs with, swapped
/// into the scheme for that step and back: `rho c = 1`, `1 / (rho c V) = 1 / V`, no
/// conductance and no conduction rate; and the fluid at rest that the conduction half-steps
/// see.
struct Split {
    rc: Vec<f64>,
    inv_cap: Vec<f64>,
    g: [Vec<f64>; 3],
    conduction: [Vec<f64>; 2],
    rest: Flow,
}

impl Split {
    fn new(fv: &FiniteVolume) -> Self {
        let nc = fv.rc.len();
        Split {
            rc: vec![1.0; nc],
            inv_cap: vec![1.0 / fv.mesh.cell_volume(); nc],
            g: std::array::from_fn(|a| vec![0.0; fv.g[a].len()]),
            conduction: std::array::from_fn(|a| vec![0.0; fv.conduction[a].len()]),
            rest: Flow::at_rest(&fv.mesh),
        }
    }

    /// Exchange the stand-ins with the scheme's own arrays (twice: back as they were).
    fn swap(&mut self, fv: &mut FiniteVolume) {
        std::mem::swap(&mut self.rc, &mut fv.rc);
        std::mem::swap(&mut self.inv_cap, &mut fv.inv_cap);
        std::mem::swap(&mut self.g, &mut fv.g);
        std::mem::swap(&mut self.conduction, &mut fv.conduction);
    }
}

impl FiniteVolume {
    /// Build `variant` for `problem` with `params`: `interface` (`staircase`, `fractions`) and
    /// `form` (`conservative`, `advective`; `vof` is [`two_phase::VofForm`], [`build`]).
    pub fn new(variant: Variant, problem: &Problem, params: &Params) -> Result<Self, SchemeError> {
        let mut reader = ParamReader::new(variant.name(), params);
        let use_fractions = reader.choice("interface", &["staircase", "fractions"], 0)? == 1;
        let advective = reader.choice("form", &["conservative", "advective"], 0)? == 1;
        reader.finish()?;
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
        if use_fractions {
            let cells = fractions::from_fractions(problem, &mesh)?;
            (rc, kc, t) = (cells.rc, cells.k, cells.t);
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
            split: None,
        })
        .map(|mut fv| {
            if advective {
                fv.split = Some(Box::new(Split::new(&fv)));
            }
            fv
        })
    }

    /// One step of `dt` [s]: one RK3 step, or with the advective form the split of the module
    /// doc (Form), the work of its three RK3 steps summed.
    fn step(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        let Some(mut sp) = self.split.take() else { return self.rk3_step(flow, dt) };
        let mut work = Work::default();
        let mut add = |w: Work| work.cell_updates += w.cell_updates;
        let mut r = self.rk3_step(&sp.rest, 0.5 * dt);
        add(self.work);
        if r.is_ok() {
            sp.swap(self);
            r = self.rk3_step(flow, dt);
            sp.swap(self);
            add(self.work);
        }
        if r.is_ok() {
            r = self.rk3_step(&sp.rest, 0.5 * dt);
            add(self.work);
        }
        self.split = Some(sp);
        self.work = work;
        r
    }

    /// One RK3 step of `dt` [s] with the variant's reconstruction (module doc).
    fn rk3_step(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        match self.variant {
            Variant::Upwind => self.rk3::<Upwind, false>(flow, dt),
            Variant::Quick => self.rk3::<Quick, false>(flow, dt),
            Variant::Bquick => self.rk3::<Quick, true>(flow, dt),
            Variant::VanLeer => self.rk3::<VanLeer, false>(flow, dt),
        }
    }

    /// One SSP-RK3 step of `dt` [s], every face reconstructed with `R`, refused above the
    /// variant's stable step; with `CHECK`, BQUICK's switch after every stage.
    fn rk3<R: Recon, const CHECK: bool>(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        let mut ua = std::mem::take(&mut self.ua);
        let r = self.face_velocities(flow, &mut ua);
        self.ua = ua;
        r?;
        let limit = self.limit(&self.ua, &self.conduction);
        let ok = dt >= 0.0 && dt <= limit;
        if !ok {
            return Err(SchemeError::Unstable { scheme: self.variant.name().into(), dt, limit });
        }
        self.switching = Switching::default();
        let t0 = std::mem::take(&mut self.t);
        let mut s1 = std::mem::take(&mut self.s1);
        let mut s2 = std::mem::take(&mut self.s2);
        self.stage::<R, CHECK>(&t0, &t0, &mut s1, Rk { alpha: 0.0, beta: 1.0, dt });
        self.stage::<R, CHECK>(&t0, &s1, &mut s2, Rk { alpha: 0.75, beta: 0.25, dt });
        // the third stage reads t0 and s2 only: s1 takes the result. Its weights must sum to
        // exactly 1: the rounded 1/3 and 2/3 sum to 1 - 2^-54, which would drain the heat
        // content by 6e-17 of itself every step.
        let beta = 2.0 / 3.0;
        self.stage::<R, CHECK>(&t0, &s2, &mut s1, Rk { alpha: 1.0 - beta, beta, dt });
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

    /// One stage: `out = alpha t0 + beta (ts + dt L(ts))`, then BQUICK's switch where `CHECK`
    /// finds cells outside the bounds.
    fn stage<R: Recon, const CHECK: bool>(&mut self, t0: &[f64], ts: &[f64], out: &mut [f64], rk: Rk) {
        self.switching.passes += 1;
        self.switching.evaluated += out.len() as u64;
        if self.sweep::<R, CHECK>(t0, ts, out, rk) {
            self.switch_faces(t0, ts, out, rk);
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
    /// Plain QUICK makes no boundedness claim; the others are bounded under their
    /// [`Transport::stable_dt`] (module doc).
    fn claims_bounded(&self) -> bool {
        self.variant != Variant::Quick
    }

    fn formal_order(&self) -> f64 {
        self.variant.formal_order()
    }

    /// The convex-combination limit `1 / max_c s_c` of the variant (module doc: the
    /// upwind one, with the advective part doubled for van Leer); 0 for a flow on another mesh
    /// or with a non-finite face velocity.
    fn stable_dt(&self, flow: &Flow) -> f64 {
        let mut ua = std::array::from_fn(|a| vec![0.0; self.axes[a].n_faces()]);
        if self.face_velocities(flow, &mut ua).is_err() {
            return 0.0;
        }
        match &self.split {
            None => self.limit(&ua, &self.conduction),
            // the transport step with no conduction, each conduction half-step at rest
            Some(sp) => {
                let rest = std::array::from_fn(|a| vec![0.0; self.axes[a].n_faces()]);
                self.limit(&ua, &sp.conduction).min(2.0 * self.limit(&rest, &self.conduction))
            }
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
