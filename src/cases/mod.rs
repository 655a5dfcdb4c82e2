//! Case modules: one file per case kind. Each builds the problem at a resolution, the
//! velocity field, and the reference solution that sits beside the case.
//!
//! Adding a case: one file here, one line in [`KINDS`], one TOML in `studies/`.

pub mod cellular;
pub mod cylinder;
pub mod gaussian;
pub mod mixing_layer;
pub mod slab;

use crate::case::Case;
use anyhow::{bail, Result};
use schemes::mesh::{Flow, Mesh};
use schemes::Problem;
use std::path::Path;

/// A verification case: problem, flow and reference solution.
pub trait CaseKind: Send + Sync {
    /// The problem at resolution `n` (cells along the case's main axis), `n_pc` particles per cell.
    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem>;
    /// Face velocities at time `t` [s] for a run with step `dt` [s].
    fn flow(&self, mesh: &Mesh, t: f64, dt: f64) -> Flow;
    /// Whether [`CaseKind::flow`] is the same at every time (computed once per run).
    fn steady_flow(&self) -> bool {
        true
    }
    /// A flow solved step by step (instead of [`CaseKind::flow`]) on `mesh` with step `dt` [s];
    /// `None` for a case whose flow is given in closed form. Every scheme of a resolution is
    /// then advanced by the same solved velocities, in lockstep.
    fn solved_flow(&self, _mesh: &Mesh, _dt: f64) -> Result<Option<Box<dyn FlowSource>>> {
        Ok(None)
    }
    /// Whether the case solves its flow ([`CaseKind::solved_flow`] returns `Some`).
    fn solves_flow(&self) -> bool {
        false
    }
    /// Whether the case has a reference solution ([`CaseKind::exact`]); without one, error
    /// norms are not measured and the variance is compared with the initial variance.
    fn has_reference(&self) -> bool {
        true
    }
    /// Whether output times record the temperature on the mesh (for field figures).
    fn mesh_fields(&self) -> bool {
        false
    }
    /// Speed for the advective time-step rule [m/s].
    fn advective_speed(&self) -> f64 {
        0.0
    }
    /// Whether the reference is cheap enough to evaluate at every step (else: at outputs only).
    fn reference_every_step(&self) -> bool {
        true
    }
    /// Reference temperature at `p` and time `t` [K].
    fn exact(&self, p: [f64; 3], t: f64) -> f64;
    /// The reference with every diffusivity multiplied by `scale`, where the case has one in
    /// closed form (used to predict the error of an operator with a wrong diffusivity).
    fn exact_scaled(&self, _p: [f64; 3], _t: f64, _scale: f64) -> Option<f64> {
        None
    }
    /// Name of the second, independent reference (e.g. `fem`), if the case has one.
    fn second_reference_name(&self) -> Option<&str> {
        None
    }
    /// Fail early when the second reference lacks resolution `n` at one of `steps`.
    fn check_second_reference(&self, _n: usize, _steps: &[usize]) -> Result<()> {
        Ok(())
    }
    /// The second reference at the samples `x` of resolution `n` at `step` [K].
    fn second_reference(&self, _n: usize, _step: usize, _x: &[f64]) -> Result<Option<Vec<f64>>> {
        Ok(None)
    }
    /// Distance of `p` from the phase interface [m], for cases that report the error there.
    fn interface_distance(&self, _p: [f64; 3]) -> Option<f64> {
        None
    }
    /// Temperature difference errors are expressed in percent of [K].
    fn delta_t(&self) -> f64;
    /// Names of the phases, by phase index.
    fn phase_names(&self) -> Vec<String>;
    /// What a resolution counts, for axis labels ("Nx").
    fn resolution_name(&self) -> &'static str {
        "Nx"
    }
}

/// The rows of a reference CSV (its leading `#` lines are its provenance); `regenerate` is the
/// command that writes it, named in the error when the file cannot be read.
pub fn reference_rows(path: &Path, regenerate: &str) -> Result<Vec<Vec<String>>> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        anyhow::anyhow!(
            "{}: cannot read the reference ({e}); regenerate it with `{regenerate}` (reference/README.md)",
            path.display()
        )
    })?;
    let body: String = text.lines().filter(|l| !l.starts_with('#')).map(|l| format!("{l}\n")).collect();
    let mut r = csv::Reader::from_reader(body.as_bytes());
    let rows = r
        .records()
        .enumerate()
        .map(|(i, rec)| {
            rec.map(|rec| rec.iter().map(String::from).collect())
                .map_err(|e| anyhow::anyhow!("{}: row {}: {e}", path.display(), i + 1))
        })
        .collect::<Result<Vec<Vec<String>>>>()?;
    if rows.is_empty() {
        bail!("{}: the reference holds no rows", path.display());
    }
    Ok(rows)
}

/// Column `k` of row `i` of a reference CSV as a number.
pub fn reference_number(path: &Path, i: usize, row: &[String], k: usize) -> Result<f64> {
    row.get(k)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| anyhow::anyhow!("{}: row {}: column {} is not a number", path.display(), i + 1, k + 1))
}

/// What a solved flow reports after each step.
#[derive(Clone, Copy, Debug, Default, serde::Serialize)]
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

/// A closed-form flow: [`CaseKind::flow`] at the middle of each step (once if steady).
struct ClosedForm<'a> {
    kind: &'a dyn CaseKind,
    mesh: Mesh,
    dt: f64,
    flow: Flow,
}

impl FlowSource for ClosedForm<'_> {
    fn initial(&self) -> &Flow {
        &self.flow
    }
    fn next(&mut self, step: usize) -> Result<&Flow> {
        if !self.kind.steady_flow() {
            self.flow = self.kind.flow(&self.mesh, (step as f64 - 0.5) * self.dt, self.dt);
        }
        Ok(&self.flow)
    }
}

/// The flow of `kind` on `mesh` for step `dt` [s]: solved, or in closed form.
pub fn flow_source<'a>(kind: &'a dyn CaseKind, mesh: &Mesh, dt: f64) -> Result<Box<dyn FlowSource + 'a>> {
    Ok(match kind.solved_flow(mesh, dt)? {
        Some(s) => s,
        None => Box::new(ClosedForm { kind, mesh: mesh.clone(), dt, flow: kind.flow(mesh, 0.5 * dt, dt) }),
    })
}

type Loader = fn(&Path, &str) -> Result<Case>;

/// The case kinds: name, description, loader.
pub const KINDS: &[(&str, &str, Loader)] = &[
    ("slab", "multiphase slab conduction (paper Sec. 3.1)", slab::load),
    ("gaussian", "Gaussian advection-diffusion in a periodic tube (paper Sec. 3.2)", gaussian::load),
    ("cellular", "particle consistency in a steady cellular straining flow (ours)", cellular::load),
    ("cylinder", "conduction across a curved interface against an axisymmetric FEM reference (ours)", cylinder::load),
    (
        "mixing-layer",
        "scalar in a high-Reynolds temporal mixing layer, one solved flow for every scheme (paper Sec. 3.4)",
        mixing_layer::load,
    ),
];

pub fn load(kind: &str, path: &Path, text: &str) -> Result<Case> {
    match KINDS.iter().find(|(k, _, _)| *k == kind) {
        Some((_, _, l)) => l(path, text),
        None => bail!(
            "{}: key `case.kind` = `{kind}` is not a known case kind ({})",
            path.display(),
            KINDS.iter().map(|(k, _, _)| *k).collect::<Vec<_>>().join(", ")
        ),
    }
}
