//! Numerics of elpmp-bench: the [`Transport`] trait every scheme implements, the problem
//! description schemes are built from, and [`build`], the one registry of schemes.
//!
//! This crate does no I/O: it knows nothing of case files, CSV, figures or the command line.
//!
//! Units throughout: SI. Lengths m, time s, temperature K, density kg/m^3, specific heat
//! J/(kg K), conductivity W/(m K), heat capacity J/K, velocity m/s.

pub mod elpmp;
pub mod finite_volume;
pub mod flow;
pub mod kernel;
pub mod mesh;
pub mod neighbours;
pub mod pair_conductivity;
pub mod particles;
pub mod phase_interface;
pub mod profile;
pub mod sph;
pub mod sph_conduction;
pub mod state;

pub use state::State;

/// The guide to adding a scheme (`docs/adding-a-scheme.md`): its example is run as a doctest,
/// so the guide cannot fall behind the trait.
#[cfg(doctest)]
#[doc = include_str!("../../docs/adding-a-scheme.md")]
pub struct AddingAScheme;

use mesh::{Flow, Mesh};
use ndarray::Array3;
use std::collections::BTreeMap;
use std::sync::Arc;

/// Errors a scheme can report. Messages name the parameter or the step.
#[derive(Debug, thiserror::Error)]
pub enum SchemeError {
    #[error("unknown scheme `{name}`; known schemes: {known}")]
    UnknownScheme { name: String, known: String },
    #[error("scheme `{scheme}`: unknown parameter `{key}`; accepted: {accepted}")]
    UnknownParam { scheme: String, key: String, accepted: String },
    #[error("scheme `{scheme}`: parameter `{key}`: {msg}")]
    BadParam { scheme: String, key: String, msg: String },
    #[error("{0}")]
    Setup(String),
    #[error("time step {dt:.6e} s exceeds the stable limit {limit:.6e} s of scheme `{scheme}`")]
    Unstable { scheme: String, dt: f64, limit: f64 },
}

/// A fluid's properties.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Density [kg/m^3].
    pub rho: f64,
    /// Thermal conductivity [W/(m K)].
    pub k: f64,
    /// Specific heat [J/(kg K)].
    pub c: f64,
}

impl Material {
    /// Thermal diffusivity `k / (rho c)` [m^2/s].
    pub fn alpha(&self) -> f64 {
        self.k / (self.rho * self.c)
    }
}

/// Function of position, shared between threads.
pub type Field<T> = Arc<dyn Fn([f64; 3]) -> T + Send + Sync>;

/// What a scheme is built from: mesh, materials, phase and initial temperature fields.
#[derive(Clone)]
pub struct Problem {
    pub mesh: Mesh,
    pub materials: Vec<Material>,
    /// Phase index (into `materials`) at a point.
    pub phase: Field<usize>,
    /// Initial temperature at a point [K].
    pub initial_t: Field<f64>,
    /// Particles per cell, for particle schemes.
    pub n_pc: usize,
    /// Physical bounds of the temperature `[T_min, T_max]` [K] (for bounded schemes).
    pub bounds: (f64, f64),
    /// Where the phase moves with a two-phase flow's VOF: its start on the flow's cells. Every
    /// step of such a flow carries a [`mesh::PhaseStep`], which the finite volumes follow
    /// (`form = "vof"`); particle schemes take their phase from `phase` at the start and keep
    /// it. `None` where the phase stays where `phase` puts it.
    pub vof: Option<Arc<VofStart>>,
}

/// The start of a phase that moves with a two-phase flow's VOF, per cell of the flow's grid in
/// its order ([`mesh::PhaseStep`]).
#[derive(Clone, Debug, PartialEq)]
pub struct VofStart {
    /// The flow's grid.
    pub grid: flow::two_phase::grid::Grid,
    /// Volume fraction of phase 0.
    pub fraction: Vec<f64>,
    /// The cell's temperature: the mean of its two phases' weighted by heat capacity [K].
    pub t: Vec<f64>,
}

impl Problem {
    pub fn phase_at(&self, p: [f64; 3]) -> Result<usize, SchemeError> {
        let ph = (self.phase)(p);
        if ph >= self.materials.len() {
            return Err(SchemeError::Setup(format!(
                "phase {ph} at {p:?} has no material (only {} defined)",
                self.materials.len()
            )));
        }
        Ok(ph)
    }

    /// Largest thermal diffusivity present [m^2/s].
    pub fn alpha_max(&self) -> f64 {
        self.materials.iter().map(Material::alpha).fold(0.0, f64::max)
    }
}

/// A scheme's native sample points: where it stores temperature, and the heat capacity each
/// sample carries (`M c` for a particle, `rho c V` for a cell), so every metric is computed by
/// the same code for every scheme.
#[derive(Clone, Copy, Debug)]
pub struct Samples<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
    /// Temperature [K].
    pub t: &'a [f64],
    /// Heat capacity [J/K].
    pub w: &'a [f64],
    /// Phase index.
    pub phase: &'a [u8],
}

impl Samples<'_> {
    pub fn len(&self) -> usize {
        self.t.len()
    }
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Work done in the last step, for throughput figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Work {
    /// Particle-pair interactions evaluated (each ordered pair, each image).
    pub pairs: u64,
    /// Cell updates (cells times stages).
    pub cell_updates: u64,
}

/// How far particles are from the consistency constraint (Eq. 2):
/// `|rho_SPH(X_i) / rho_Euler(X_i) - 1|`, in the volume form `|sum_j V_j W_ij - 1|` (the two are
/// the same for one phase).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Consistency {
    pub mean: f64,
    pub max: f64,
}

impl Consistency {
    /// From the volume sums `phi_i`.
    pub fn of(phi: &[f64]) -> Self {
        let n = phi.len().max(1) as f64;
        let e = phi.iter().map(|v| (v - 1.0).abs());
        // a NaN volume sum makes `max` NaN (`f64::max` would drop it)
        let max = e.clone().fold(0.0, |m: f64, v| if m.is_nan() || v.is_nan() { f64::NAN } else { m.max(v) });
        Self { mean: compensated_sum(e) / n, max }
    }
}

/// One scalar-transport scheme.
pub trait Transport: Send {
    /// Registry name of the scheme.
    fn name(&self) -> &'static str;
    /// Spatial order claimed in smooth regions; the convergence studies check it.
    fn formal_order(&self) -> f64;
    /// Whether the scheme claims to keep every sample inside the physical bounds (under its
    /// stable step). The studies check the claim; a scheme that makes none is still measured.
    fn claims_bounded(&self) -> bool {
        true
    }
    /// Largest stable explicit step for this state and flow [s].
    fn stable_dt(&self, flow: &Flow) -> f64;
    /// Advance by `dt` [s]: advection and diffusion, operator-split as the scheme defines.
    fn advance(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError>;
    /// Native sample points.
    fn samples(&self) -> Samples<'_>;
    /// Explicit diffusion steps the last [`Self::advance`] split its step into to stay within
    /// the bounded limit; `None` for a scheme that never splits (it refuses a longer step).
    fn diffusion_substeps(&self) -> Option<usize> {
        None
    }
    /// Work done in the last step.
    fn work(&self) -> Work {
        Work::default()
    }
    /// Where the steps' time goes, phase by phase ([`profile::Profile`]; started by the caller,
    /// off by default); `None` for a scheme whose step has no phases to time.
    fn profile(&mut self) -> Option<&mut profile::Profile> {
        None
    }
    /// Every sample's volume sum `phi_i = sum_j V_j W_ij` (particle schemes; 1 is consistent
    /// with the Eulerian density, see [`Consistency`]).
    fn volume_sums(&mut self) -> Option<Vec<f64>> {
        None
    }
    /// Consistency of the sample distribution with the Eulerian density (particle schemes),
    /// from [`Self::volume_sums`].
    fn consistency(&mut self) -> Option<Consistency> {
        self.volume_sums().map(|phi| Consistency::of(&phi))
    }
    /// Each sample's volume [m^3] and smoothing length [m], in the order of [`Self::samples`]
    /// (particle schemes, for fields drawn with the scheme's own kernel); `None` for a mesh
    /// scheme.
    fn kernel_support(&self) -> Option<(&[f64], &[f64])> {
        None
    }
    /// Heat-capacity-weighted mean temperature of the samples in each mesh cell [K]
    /// (NaN in a cell with no sample).
    fn to_mesh(&self, mesh: &Mesh) -> Array3<f64> {
        let s = self.samples();
        let mut num = Array3::<f64>::zeros((mesh.n[0], mesh.n[1], mesh.n[2]));
        let mut den = Array3::<f64>::zeros((mesh.n[0], mesh.n[1], mesh.n[2]));
        for i in 0..s.len() {
            let c = mesh.cell_of([s.x[i], s.y[i], s.z[i]]);
            num[c] += s.w[i] * s.t[i];
            den[c] += s.w[i];
        }
        num.zip_mut_with(&den, |a, &b| *a = if b > 0.0 { *a / b } else { f64::NAN });
        num
    }
    /// Each sample's volume fraction of phase 0 where a sample holds both phases (the finite
    /// volumes on a two-phase flow, `form = "vof"`); `None` where every sample is wholly of its
    /// [`Samples::phase`].
    fn phase_fractions(&self) -> Option<&[f64]> {
        None
    }
    /// Everything the scheme keeps between steps that its later steps read ([`state`]), for a
    /// checkpoint; `None` where the scheme cannot be checkpointed.
    fn state(&self) -> Option<State> {
        None
    }
    /// Take up `state` ([`Self::state`] of a scheme built from the same problem and parameters):
    /// the steps after it are those the scheme that made it would have taken, bit for bit.
    /// Refuses a state of another scheme or of another size.
    fn restore(&mut self, state: State) -> Result<(), SchemeError> {
        let _ = state;
        Err(SchemeError::Setup(format!("scheme `{}` cannot be restored from a checkpoint", self.name())))
    }
}

/// A scheme parameter value from a case file.
#[derive(Clone, Debug, PartialEq)]
pub enum Param {
    Num(f64),
    Text(String),
    Bool(bool),
}

/// A parameter as a user reads it in a message: "the number 1.5", "the text `abc`".
impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Param::Num(v) => write!(f, "the number {v}"),
            Param::Text(s) => write!(f, "the text `{s}`"),
            Param::Bool(b) => write!(f, "the boolean {b}"),
        }
    }
}

/// Scheme parameters by name.
pub type Params = BTreeMap<String, Param>;

/// Reads parameters for one scheme, and rejects the ones it did not read.
pub struct ParamReader<'a> {
    scheme: &'static str,
    params: &'a Params,
    accepted: Vec<&'static str>,
}

impl<'a> ParamReader<'a> {
    pub fn new(scheme: &'static str, params: &'a Params) -> Self {
        Self { scheme, params, accepted: Vec::new() }
    }

    fn bad(&self, key: &str, msg: String) -> SchemeError {
        SchemeError::BadParam { scheme: self.scheme.into(), key: key.into(), msg }
    }

    /// A number; `check` names the admissible range.
    pub fn num(
        &mut self,
        key: &'static str,
        default: f64,
        ok: impl Fn(f64) -> bool,
        what: &str,
    ) -> Result<f64, SchemeError> {
        self.accepted.push(key);
        match self.params.get(key) {
            None => Ok(default),
            Some(Param::Num(v)) if v.is_finite() && ok(*v) => Ok(*v),
            Some(Param::Num(v)) => Err(self.bad(key, format!("must be {what}, got {v}"))),
            Some(other) => Err(self.bad(key, format!("must be a number ({what}), got {other}"))),
        }
    }

    pub fn has(&self, key: &str) -> bool {
        self.params.contains_key(key)
    }

    /// One of a fixed set of words; returns its index in `choices`.
    pub fn choice(&mut self, key: &'static str, choices: &[&str], default: usize) -> Result<usize, SchemeError> {
        self.accepted.push(key);
        match self.params.get(key) {
            None => Ok(default),
            Some(Param::Text(s)) => choices
                .iter()
                .position(|c| c == s)
                .ok_or_else(|| self.bad(key, format!("`{s}` is not one of {}", choices.join(", ")))),
            Some(other) => Err(self.bad(key, format!("must be one of {}, got {other}", choices.join(", ")))),
        }
    }

    /// Fails on any parameter that was not read.
    pub fn finish(self) -> Result<(), SchemeError> {
        for key in self.params.keys() {
            if !self.accepted.contains(&key.as_str()) {
                return Err(SchemeError::UnknownParam {
                    scheme: self.scheme.into(),
                    key: key.clone(),
                    accepted: self.accepted.join(", "),
                });
            }
        }
        Ok(())
    }
}

type Builder = fn(&Problem, &Params) -> Result<Box<dyn Transport>, SchemeError>;

/// Where a scheme keeps its temperature.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleKind {
    /// `N_pc` particles per mesh cell.
    Particles,
    /// One value per mesh cell.
    Cells,
}

/// A registered scheme.
pub struct Entry {
    pub name: &'static str,
    /// One line for `list`.
    pub description: &'static str,
    pub samples: SampleKind,
    /// Resident memory per sample of a scheme and the face velocities it reads [bytes], an
    /// upper estimate from the resident-set growth of `bench slab` between Nx = 120 and 360
    /// (14 400 and 129 600 samples): 274 bytes per particle (`elpmp` and `sph` alike) and 206
    /// per cell (`bquick`), with 10 % on top. A study refuses what cannot fit before it starts.
    /// A scheme that keeps a pass's neighbour lists ([`Self::keeps_lists`]) needs at most
    /// [`sph_conduction::KEEP_BYTES`] (64 MiB) more, whatever the size.
    pub bytes_per_sample: u64,
    /// Memory per sample beyond [`Self::bytes_per_sample`] with these parameters [bytes]
    /// (ELPMP's `normalisation = "moments"` lists every pair: [`MOMENT_BYTES`]).
    pub extra_bytes: fn(&Params) -> u64,
    /// Cost of one case step per sample on one core [ns], a typical value measured with
    /// `bench --sweep` (ELPMP 261-313 ns per particle-step on 2 threads; BQUICK 12-25 ns per
    /// cell and RK3 step on 2 threads, up to three substeps a case step), for the study's time
    /// estimate; plain SPH runs two pair passes.
    pub ns_per_sample_step: u64,
    /// Pair passes a step of this scheme makes beyond its own with these parameters (ELPMP's
    /// `normalisation = "current"` or `interface = "series"` add one, the two together share
    /// it; measured at Nx = 120 on one thread, medians of five alternated runs: 12.4, 21.8 and
    /// 24.2 ms a step for the paper's, the current and the series variant), each costing
    /// [`EXTRA_PASS_NS`] per sample.
    pub extra_passes: fn(&Params) -> u64,
    /// Pair passes the particles' motion adds to a step, on a flow that `strains` the
    /// particles' arrangement or not (ELPMP's residual-velocity closure: a volume sum and a
    /// push for each of its `closure_iterations`, at most, where the flow strains the particles
    /// or they start jittered; else one volume sum, which finds nothing to push), each costing
    /// [`EXTRA_PASS_NS`] per sample. Counted at the most pushes, the estimate is high where the
    /// closure stops early.
    pub motion_passes: fn(&Params, bool) -> u64,
    /// Whether a step with these parameters may keep one pass's neighbour lists for the next
    /// (every particle scheme, [`particles_keep_lists`]), at most
    /// [`sph_conduction::KEEP_BYTES`] more than [`Self::bytes_per_sample`] counts.
    pub keeps_lists: fn(&Params) -> bool,
    /// Whether a step with these parameters may split its diffusion into more steps than one
    /// (ELPMP's `over_limit = "subcycle"`): how many, the state decides, so the time estimate
    /// ([`Self::ns_per_sample_step_with`]) counts one and says so.
    pub subcycles: fn(&Params) -> bool,
    pub build: Builder,
}

impl Entry {
    /// Memory per sample with `params` [bytes].
    pub fn bytes_per_sample_with(&self, params: &Params) -> u64 {
        self.bytes_per_sample + (self.extra_bytes)(params)
    }

    /// Typical cost of one case step per sample on one core with `params` [ns], on a flow
    /// that `strains` the particles' arrangement or not ([`Self::motion_passes`]).
    pub fn ns_per_sample_step_with(&self, params: &Params, strains: bool) -> u64 {
        self.ns_per_sample_step + ((self.extra_passes)(params) + (self.motion_passes)(params, strains)) * EXTRA_PASS_NS
    }

    /// The samples of this scheme on `cells` mesh cells with `n_pc` particles per cell.
    pub fn sample_count(&self, cells: u64, n_pc: u64) -> u64 {
        match self.samples {
            SampleKind::Particles => cells * n_pc,
            SampleKind::Cells => cells,
        }
    }
}

const PARTICLE_BYTES: u64 = 300;
const CELL_BYTES: u64 = 230;
const PARTICLE_NS: u64 = 600;
const CELL_NS: u64 = 150;
/// Cost of one more particle pair pass per sample [ns], about 1.3 times a step's (the extra
/// pass takes the general gather, not the step's lane exchange: 650 and 820 ns measured).
pub const EXTRA_PASS_NS: u64 = 800;

fn no_extra_pass(_: &Params) -> u64 {
    0
}

fn no_extra_bytes(_: &Params) -> u64 {
    0
}

/// Memory per particle of the pair lists of `normalisation = "moments"` [bytes]: 48 bytes a
/// listed pair ([`sph_conduction::moment_weights`]), about 58 pairs a particle at
/// `h_factor = 1.2` and one particle per cell (`(4/3) pi 2.4^3`), twice over while the lists
/// are built (the per-particle lists and the flat copy), rounded up.
pub const MOMENT_BYTES: u64 = 2 * 48 * 64;

/// ELPMP's pair lists of the moment-corrected weights.
fn elpmp_extra_bytes(params: &Params) -> u64 {
    let is = |key: &str, value: &str| matches!(params.get(key), Some(Param::Text(v)) if v == value);
    if is("normalisation", "moments") {
        MOMENT_BYTES
    } else {
        0
    }
}

/// ELPMP's extra pass: to renormalise on the current arrangement, to locate the interface, or
/// both at once; with `normalisation = "moments"` the solve of the weights instead, counted as
/// [`MOMENT_PASSES`] passes.
fn elpmp_extra_passes(params: &Params) -> u64 {
    let is = |key: &str, value: &str| matches!(params.get(key), Some(Param::Text(v)) if v == value);
    if is("normalisation", "moments") {
        return MOMENT_PASSES;
    }
    u64::from(is("normalisation", "current") || is("interface", "series"))
}

/// The solve of `normalisation = "moments"` in [`EXTRA_PASS_NS`] passes (160 us per
/// particle-step): measured 111 us per particle-step on the sheared slab lattice at Nx = 120 on
/// one thread alone (`bench slab --scheme elpmp-moments`, about 170 conjugate-gradient
/// iterations a step), and 235 us on two threads beside another study with the particles
/// jittered (`study slab:disordered`); the iterations grow with the resolution, so this is a
/// typical value at Nx = 120, low above it.
pub const MOMENT_PASSES: u64 = 200;

/// ELPMP's closure ([`elpmp`]): a volume sum and a push for each of `closure_iterations`
/// (default 8) where the flow strains the arrangement or the particles start jittered, one
/// volume sum where neither; nothing without it (`motion = "interpolated"`).
fn elpmp_motion_passes(params: &Params, strains: bool) -> u64 {
    if matches!(params.get("motion"), Some(Param::Text(v)) if v == "interpolated") {
        return 0;
    }
    let jittered = matches!(params.get("jitter"), Some(Param::Num(v)) if *v > 0.0);
    if !strains && !jittered {
        return 1;
    }
    let iterations = match params.get("closure_iterations") {
        Some(Param::Num(v)) if *v >= 1.0 => *v as u64,
        _ => 8,
    };
    2 * iterations
}

fn no_motion_pass(_: &Params, _: bool) -> u64 {
    0
}

fn keeps_no_lists(_: &Params) -> bool {
    false
}

/// Every particle scheme: its exchange keeps its lists for the next step on an arrangement
/// that did not move ([`elpmp`], [`sph`]), and ELPMP's current normalisation (without the series
/// interface) and its subcycles keep them within a step.
fn particles_keep_lists(_: &Params) -> bool {
    true
}

/// ELPMP splitting its diffusion where the step passes the bounded limit ([`elpmp`]).
fn elpmp_subcycles(params: &Params) -> bool {
    matches!(params.get("over_limit"), Some(Param::Text(v)) if v == "subcycle")
}

fn never_subcycles(_: &Params) -> bool {
    false
}

/// The one registry of schemes.
pub const REGISTRY: &[Entry] = &[
    Entry {
        name: "elpmp",
        description: "Eulerian mesh + Lagrangian point-mass particles, Cleary-Monaghan diffusion (paper Sec. 2)",
        samples: SampleKind::Particles,
        bytes_per_sample: PARTICLE_BYTES,
        extra_bytes: elpmp_extra_bytes,
        ns_per_sample_step: PARTICLE_NS,
        extra_passes: elpmp_extra_passes,
        motion_passes: elpmp_motion_passes,
        keeps_lists: particles_keep_lists,
        subcycles: elpmp_subcycles,
        build: |p, q| Ok(Box::new(elpmp::Elpmp::new(p, q)?)),
    },
    Entry {
        name: "sph",
        description:
            "plain SPH: the same particles and operator in textbook form, no correction (Cleary & Monaghan 1999)",
        samples: SampleKind::Particles,
        bytes_per_sample: PARTICLE_BYTES,
        extra_bytes: no_extra_bytes,
        ns_per_sample_step: 2 * PARTICLE_NS,
        extra_passes: no_extra_pass,
        motion_passes: no_motion_pass,
        keeps_lists: particles_keep_lists,
        subcycles: never_subcycles,
        build: |p, q| Ok(Box::new(sph::Sph::new(p, q)?)),
    },
    Entry {
        name: "upwind",
        description: "finite volume, first-order upwind faces, SSP-RK3",
        samples: SampleKind::Cells,
        bytes_per_sample: CELL_BYTES,
        extra_bytes: no_extra_bytes,
        ns_per_sample_step: CELL_NS,
        extra_passes: no_extra_pass,
        motion_passes: no_motion_pass,
        keeps_lists: keeps_no_lists,
        subcycles: never_subcycles,
        build: |p, q| finite_volume::build(finite_volume::Variant::Upwind, p, q),
    },
    Entry {
        name: "quick",
        description: "finite volume, QUICK faces (cell-average form, 3rd order, unbounded), SSP-RK3",
        samples: SampleKind::Cells,
        bytes_per_sample: CELL_BYTES,
        extra_bytes: no_extra_bytes,
        ns_per_sample_step: CELL_NS,
        extra_passes: no_extra_pass,
        motion_passes: no_motion_pass,
        keeps_lists: keeps_no_lists,
        subcycles: never_subcycles,
        build: |p, q| finite_volume::build(finite_volume::Variant::Quick, p, q),
    },
    Entry {
        name: "bquick",
        description: "finite volume, QUICK with out-of-bounds cells switched to upwind (Herrmann et al. 2006)",
        samples: SampleKind::Cells,
        bytes_per_sample: CELL_BYTES,
        extra_bytes: no_extra_bytes,
        ns_per_sample_step: CELL_NS,
        extra_passes: no_extra_pass,
        motion_passes: no_motion_pass,
        keeps_lists: keeps_no_lists,
        subcycles: never_subcycles,
        build: |p, q| finite_volume::build(finite_volume::Variant::Bquick, p, q),
    },
    Entry {
        name: "vanleer",
        description: "finite volume, MUSCL faces with van Leer's limiter (TVD baseline), SSP-RK3",
        samples: SampleKind::Cells,
        bytes_per_sample: CELL_BYTES,
        extra_bytes: no_extra_bytes,
        ns_per_sample_step: CELL_NS,
        extra_passes: no_extra_pass,
        motion_passes: no_motion_pass,
        keeps_lists: keeps_no_lists,
        subcycles: never_subcycles,
        build: |p, q| finite_volume::build(finite_volume::Variant::VanLeer, p, q),
    },
];

/// The registered scheme `name`.
pub fn entry(name: &str) -> Result<&'static Entry, SchemeError> {
    REGISTRY.iter().find(|e| e.name == name).ok_or_else(|| SchemeError::UnknownScheme {
        name: name.into(),
        known: REGISTRY.iter().map(|e| e.name).collect::<Vec<_>>().join(", "),
    })
}

/// Build scheme `name` for `problem` with `params`.
pub fn build(name: &str, problem: &Problem, params: &Params) -> Result<Box<dyn Transport>, SchemeError> {
    (entry(name)?.build)(problem, params)
}

/// The vector extensions the hot loops may use, detected once: AVX2 with FMA, and AVX-512 F
/// with VL, capped by `ELPMP_SIMD` ([`simd_cap`]: `portable`, `avx2` or `avx512`, the widest
/// build allowed; unset, the widest the CPU has). Every build gives the same bits; the tests
/// compare them.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Cpu {
    pub avx2: bool,
    pub avx512: bool,
}

/// The widest build `ELPMP_SIMD` allows: 0 portable, 1 AVX2, 2 AVX-512 (unset: 2); an
/// error naming the variable and its value otherwise (the program checks it at its start).
pub fn simd_cap() -> Result<u8, String> {
    match std::env::var("ELPMP_SIMD") {
        Err(std::env::VarError::NotPresent) => Ok(2),
        Ok(v) if v == "portable" => Ok(0),
        Ok(v) if v == "avx2" => Ok(1),
        Ok(v) if v == "avx512" => Ok(2),
        Ok(v) => Err(format!("ELPMP_SIMD={v}: give portable, avx2 or avx512 (the widest build the hot loops may use)")),
        Err(e) => Err(format!("ELPMP_SIMD: {e}")),
    }
}

pub(crate) fn cpu() -> Cpu {
    #[cfg(target_arch = "x86_64")]
    {
        static CPU: std::sync::OnceLock<Cpu> = std::sync::OnceLock::new();
        *CPU.get_or_init(|| {
            // a bad value is refused by the program before any step; here it means portable
            let cap = simd_cap().unwrap_or(0);
            Cpu {
                avx2: cap >= 1
                    && std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma"),
                avx512: cap >= 2
                    && std::arch::is_x86_feature_detected!("avx512f")
                    && std::arch::is_x86_feature_detected!("avx512vl"),
            }
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    Cpu { avx2: false, avx512: false }
}

/// The build the pair passes and the finite-volume stages take on this CPU under
/// `ELPMP_SIMD`: `avx512`, `avx2` or `portable`.
pub fn simd_build() -> &'static str {
    neighbours::lists::Build::of_cpu().name()
}

/// The wide builds a bit-identity test compares with the portable one: of the test's own
/// `builds` (`avx2`, `avx512`), every one this CPU can run, read from its feature flags at run
/// time (not [`cpu`], so `ELPMP_SIMD` cannot hide one): on x86_64 AVX2 with FMA and
/// AVX-512 F with VL, elsewhere none (none is compiled there). A build the CPU lacks cannot be run, so it is not compared, and the test
/// says so: it prints one line, `simd: TEST compared portable with [..]; not on this CPU:
/// [..]`, which `.ci/run` reads to check that every build the CPU has was compared.
#[cfg(test)]
pub(crate) fn wide_builds_to_compare(test: &str, builds: &[&str]) -> Cpu {
    #[cfg(target_arch = "x86_64")]
    let found = {
        use std::arch::is_x86_feature_detected as has;
        Cpu { avx2: has!("avx2") && has!("fma"), avx512: has!("avx512f") && has!("avx512vl") }
    };
    #[cfg(not(target_arch = "x86_64"))]
    let found = Cpu { avx2: false, avx512: false };
    let (mut with, mut without) = (Vec::new(), Vec::new());
    for (name, present) in
        [("avx2", found.avx2), ("avx512", found.avx512)].into_iter().filter(|(n, _)| builds.contains(n))
    {
        if present {
            with.push(name);
        } else {
            without.push(name);
        }
    }
    eprintln!("simd: {test} compared portable with [{}]; not on this CPU: [{}]", with.join(","), without.join(","));
    found
}

/// Run `f` on a worker of rayon's current pool (in place when already on one). A step forks
/// and joins several parallel loops; called from outside the pool, every loop would hand its
/// work to the pool and park the caller until it ends, waking sleeping workers each time (at
/// 1e4 cells that costs more than the loop). Inside the pool the loops join without sleeping.
pub(crate) fn in_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        f()
    } else {
        rayon::scope(|_| f())
    }
}

/// Sum with Neumaier compensation, in index order (reproducible, accurate to ~1 ulp).
pub fn compensated_sum(values: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut c) = (0.0f64, 0.0f64);
    for v in values {
        let t = s + v;
        if s.abs() >= v.abs() {
            c += (s - t) + v;
        } else {
            c += (v - t) + s;
        }
        s = t;
    }
    s + c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The time estimate counts ELPMP's extra pair passes from its parameters, and its
    /// closure's where the flow strains the particles or they start jittered (one volume sum
    /// where neither), and nothing for a parameter the scheme does not read that way.
    #[test]
    fn estimate_counts_the_extra_passes() {
        let text = |pairs: &[(&str, &str)]| -> Params {
            pairs.iter().map(|(k, v)| (k.to_string(), Param::Text(v.to_string()))).collect()
        };
        let still = |p: &[(&str, &str)]| text(&[p, &[("motion", "interpolated")]].concat());
        let e = entry("elpmp").unwrap();
        for strains in [false, true] {
            assert_eq!(e.ns_per_sample_step_with(&still(&[]), strains), PARTICLE_NS);
            assert_eq!(e.ns_per_sample_step_with(&still(&[("normalisation", "computed")]), strains), PARTICLE_NS);
            let current = still(&[("normalisation", "current")]);
            assert_eq!(e.ns_per_sample_step_with(&current, strains), PARTICLE_NS + EXTRA_PASS_NS);
            let series = still(&[("normalisation", "current"), ("interface", "series")]);
            assert_eq!(e.ns_per_sample_step_with(&series, strains), PARTICLE_NS + EXTRA_PASS_NS);
            let series = still(&[("interface", "series")]);
            assert_eq!(e.ns_per_sample_step_with(&series, strains), PARTICLE_NS + EXTRA_PASS_NS);
            assert_eq!(entry("bquick").unwrap().ns_per_sample_step_with(&series, strains), CELL_NS);
        }
        // the closure: one volume sum on a flow at rest, a sum and a push per iteration else
        assert_eq!(e.ns_per_sample_step_with(&Params::new(), false), PARTICLE_NS + EXTRA_PASS_NS);
        assert_eq!(e.ns_per_sample_step_with(&Params::new(), true), PARTICLE_NS + 16 * EXTRA_PASS_NS);
        let mut three = text(&[("normalisation", "current")]);
        three.insert("closure_iterations".into(), Param::Num(3.0));
        assert_eq!(e.ns_per_sample_step_with(&three, true), PARTICLE_NS + 7 * EXTRA_PASS_NS);
        let mut jittered = Params::new();
        jittered.insert("jitter".into(), Param::Num(0.2));
        assert_eq!(e.ns_per_sample_step_with(&jittered, false), PARTICLE_NS + 16 * EXTRA_PASS_NS);
    }

    #[test]
    fn unknown_scheme_names_the_known_ones() {
        let mesh = Mesh::new([3, 3, 3], [1.0; 3], [mesh::Boundary::Periodic; 3]).unwrap();
        let p = Problem {
            mesh,
            materials: vec![Material { name: "m".into(), rho: 1.0, k: 1.0, c: 1.0 }],
            phase: Arc::new(|_| 0),
            initial_t: Arc::new(|_| 1.0),
            n_pc: 1,
            bounds: (1.0, 1.0),
            vof: None,
        };
        let e = build("nope", &p, &Params::new()).err().unwrap().to_string();
        assert!(e.contains("nope") && e.contains("elpmp"), "{e}");
    }

    #[test]
    fn compensated_sum_recovers_small_terms() {
        let v = [1e16, 1.0, -1e16, 1.0];
        assert_eq!(compensated_sum(v.iter().cloned()), 2.0);
    }
}
