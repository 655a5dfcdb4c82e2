//! Case modules: one file per case kind. Each builds the problem at a resolution, the
//! velocity field, and the reference solution that sits beside the case.
//!
//! Adding a case: one file here, one line in [`KINDS`], one TOML in `studies/`.

pub mod cellular;
pub mod cylinder;
#[cfg(test)]
pub mod fixture;
#[cfg(test)]
mod fuzz;
pub mod gaussian;
pub mod hill_sphere;
pub mod keys;
pub mod mixing_layer;
pub mod parse;
pub mod reference_csv;
pub mod slab;

use anyhow::{bail, Result};
use parse::CaseCommon;
use schemes::mesh::{Flow, Mesh};
use schemes::Problem;
use std::path::Path;

/// A verification case: problem, flow and reference solution.
pub trait CaseKind: Send + Sync {
    /// The problem at resolution `n` (cells along the case's main axis), `n_pc` particles per cell.
    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem>;
    /// How the velocities are given.
    fn flow(&self) -> FlowKind<'_>;
    /// The reference solution; without one, error norms are not measured and the variance is
    /// compared with the initial variance.
    fn reference(&self) -> Option<&dyn Reference>;
    /// A second, independent reference (e.g. `fem`), if the case has one.
    fn second_reference(&self) -> Option<&dyn SecondReference> {
        None
    }
    /// Whether output times record the temperature on the mesh (for field figures).
    fn mesh_fields(&self) -> bool {
        false
    }
    /// Whether output times record the temperature on the mid-plane `y = L_y / 2` (x against z),
    /// for the section figures of a three-dimensional case.
    fn mid_plane(&self) -> bool {
        false
    }
    /// Reference curves of the mean temperature of phase 0 against time [s, K] (name, points),
    /// for the cooling figure.
    fn phase0_mean_curves(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        Vec::new()
    }
    /// Speed for the advective time-step rule [m/s].
    fn advective_speed(&self) -> f64 {
        0.0
    }
    /// Distance of `p` from the phase interface [m], for cases that report the error there.
    fn interface_distance(&self, _p: [f64; 3]) -> Option<f64> {
        None
    }
    /// The reference's mean temperature of phase 0 at output time `t` [s] [K], where the case
    /// has one (an error where it holds no value at `t`).
    fn phase0_mean_reference(&self, _t: f64) -> Option<Result<f64>> {
        None
    }
    /// Temperature difference errors are expressed in percent of [K].
    fn delta_t(&self) -> f64;
    /// Names of the phases, by phase index.
    fn phase_names(&self) -> Vec<String>;
    /// The least resolution at which the case means anything, and why (e.g. "4 cells per
    /// sphere radius"): a smaller one is refused before any work.
    fn min_resolution(&self) -> (usize, String);
    /// What a resolution counts, for axis labels ("Nx").
    fn resolution_name(&self) -> &'static str {
        "Nx"
    }
}

impl dyn CaseKind {
    /// Whether the case has a reference solution ([`CaseKind::reference`]).
    pub fn has_reference(&self) -> bool {
        self.reference().is_some()
    }
    /// Whether the case solves its flow step by step ([`FlowKind::Solved`]).
    pub fn solves_flow(&self) -> bool {
        matches!(self.flow(), FlowKind::Solved(_))
    }
}

/// The cells along a box of `length` that put `per` cells across a feature of size `feature`
/// (rounded up; a ratio within 1e-9 of a whole number is that number).
pub fn cells_for(per: f64, length: f64, feature: f64) -> usize {
    (per * length / feature - 1e-9).ceil().max(1.0) as usize
}

/// How a case gives its velocities.
pub enum FlowKind<'a> {
    /// In closed form.
    Given(&'a dyn GivenFlow),
    /// Solved step by step: every scheme of a resolution is then advanced by the same solved
    /// velocities, in lockstep.
    Solved(&'a dyn SolvedFlow),
}

/// A flow in closed form.
pub trait GivenFlow: Sync {
    /// Face velocities at time `t` [s] for a run with step `dt` [s].
    fn at(&self, mesh: &Mesh, t: f64, dt: f64) -> Flow;
    /// Whether [`GivenFlow::at`] is the same at every time (computed once per run).
    fn steady(&self) -> bool {
        true
    }
}

/// A flow solved step by step.
pub trait SolvedFlow: Sync {
    /// The solver on `mesh` with step `dt` [s], at its initial state.
    fn start(&self, mesh: &Mesh, dt: f64) -> Result<Box<dyn FlowSource>>;
}

/// A reference solution.
pub trait Reference: Sync {
    /// Temperature at `p` and time `t` [K]; an error where the reference holds no value.
    fn exact(&self, p: [f64; 3], t: f64) -> Result<f64>;
    /// The reference with every diffusivity multiplied by `scale`, where the case has one in
    /// closed form (used to predict the error of an operator with a wrong diffusivity).
    fn scaled(&self, _p: [f64; 3], _t: f64, _scale: f64) -> Option<f64> {
        None
    }
    /// Whether the reference is cheap enough to evaluate at every step (else: at outputs only).
    fn every_step(&self) -> bool {
        true
    }
}

/// A second reference, tabulated at the samples of each resolution.
pub trait SecondReference: Sync {
    /// Its name in reports (`fem`).
    fn name(&self) -> &str;
    /// Fail early when it lacks resolution `n` at one of `steps`.
    fn check(&self, n: usize, steps: &[usize]) -> Result<()>;
    /// Its values at the samples `x` of resolution `n` at `step` >= 1 [K].
    fn values(&self, n: usize, step: usize, x: &[f64]) -> Result<Vec<f64>>;
}

/// What a solved flow reports after each step.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FlowRow {
    pub step: usize,
    /// [s]
    pub time: f64,
    /// Largest scaled divergence `max|D u| dx / max|u|` after the solver's projections.
    pub solver_divergence: f64,
    /// The same of the face velocities handed to the schemes for this step.
    pub flow_divergence: f64,
    /// Domain-averaged kinetic energy [m^2/s^2].
    pub kinetic_energy: f64,
    /// Momentum thickness of the mean profile [m].
    pub momentum_thickness: f64,
    /// Vorticity thickness of the mean profile [m].
    pub vorticity_thickness: f64,
    /// Courant number of the flow step.
    pub courant: f64,
}

/// The face velocities of one resolution's runs, step by step.
pub trait FlowSource: Send {
    /// Velocities for the stable-step estimate before the first step.
    fn initial(&self) -> &Flow;
    /// The velocities that carry the scalar from step `step - 1` to `step`.
    fn next(&mut self, step: usize) -> Result<&Flow>;
    /// What the last [`FlowSource::next`] did (solved flows only).
    fn diagnostics(&self) -> Option<FlowRow> {
        None
    }
}

/// A closed-form flow: [`GivenFlow::at`] at the middle of each step (once if steady).
struct ClosedForm<'a> {
    given: &'a dyn GivenFlow,
    mesh: Mesh,
    dt: f64,
    flow: Flow,
}

impl FlowSource for ClosedForm<'_> {
    fn initial(&self) -> &Flow {
        &self.flow
    }
    fn next(&mut self, step: usize) -> Result<&Flow> {
        if !self.given.steady() {
            self.flow = self.given.at(&self.mesh, (step as f64 - 0.5) * self.dt, self.dt);
        }
        Ok(&self.flow)
    }
}

/// The flow of `kind` on `mesh` for step `dt` [s]: solved, or in closed form.
pub fn flow_source<'a>(kind: &'a dyn CaseKind, mesh: &Mesh, dt: f64) -> Result<Box<dyn FlowSource + 'a>> {
    Ok(match kind.flow() {
        FlowKind::Solved(s) => s.start(mesh, dt)?,
        FlowKind::Given(given) => {
            Box::new(ClosedForm { given, mesh: mesh.clone(), dt, flow: given.at(mesh, 0.5 * dt, dt) })
        }
    })
}

/// What a case module's loader returns: the tables every case shares, and the case kind.
pub type Loaded = (CaseCommon, Box<dyn CaseKind>);

type Loader = fn(&Path, &str) -> Result<Loaded>;

/// The case kinds: name, description, loader.
pub const KINDS: &[(&str, &str, Loader)] = &[
    ("slab", "multiphase slab conduction (paper Sec. 3.1)", slab::load),
    ("gaussian", "Gaussian advection-diffusion in a periodic tube (paper Sec. 3.2)", gaussian::load),
    ("cellular", "particle consistency in a steady cellular straining flow (ours)", cellular::load),
    ("cylinder", "conduction across a curved interface against an axisymmetric FEM reference (ours)", cylinder::load),
    (
        "hill-sphere",
        "heat carried along a moving interface: a hot sphere in Hill's vortex against an axisymmetric FEM reference (ours)",
        hill_sphere::load,
    ),
    (
        "mixing-layer",
        "scalar in a high-Reynolds temporal mixing layer, one solved flow for every scheme (paper Sec. 3.4)",
        mixing_layer::load,
    ),
];

pub fn load(kind: &str, path: &Path, text: &str) -> Result<Loaded> {
    match KINDS.iter().find(|(k, _, _)| *k == kind) {
        Some((_, _, l)) => l(path, text),
        None => bail!(
            "{}: key `case.kind` = `{kind}` is not a known case kind ({})",
            path.display(),
            KINDS.iter().map(|(k, _, _)| *k).collect::<Vec<_>>().join(", ")
        ),
    }
}
