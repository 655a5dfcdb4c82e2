//! The study runner: every scheme × resolution of a case, with the time series, output-time
//! norms and snapshots that the convergence, boundedness, conservation and dissipation studies
//! read. Nothing here knows a scheme's internals: it sees [`Transport`] and [`Samples`] only.

use crate::case::{Case, SchemeRun};
use crate::cases::{self, FlowKind, FlowRow};
use crate::metrics::{self, Metric, Norms};
use crate::reference_view::{self, ReferenceView};
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ndarray::{Array2, Array3};
use rayon::prelude::*;
use schemes::mesh::Flow;
use schemes::{Problem, Samples, Transport};
use std::io::IsTerminal;
use std::time::Instant;

/// One step of one run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct StepRow {
    pub step: usize,
    /// [s]
    pub time: f64,
    /// [K]
    pub t_min: f64,
    /// [K]
    pub t_max: f64,
    /// sum w T [J]
    pub energy: f64,
    /// |E - E_0| / |E_0|
    pub energy_drift: f64,
    /// [K]
    pub overshoot: f64,
    /// [% of delta T]
    pub linf_pct: f64,
    /// [% of delta T]
    pub l2_pct: f64,
    /// Heat-capacity-weighted variance of T [K^2].
    pub variance: f64,
    /// Heat-capacity fraction with `0.05 < Z < 0.95`, `Z` the temperature scaled to the bounds.
    pub mixed_fraction: f64,
    /// Fraction of the samples whose own phase differs from the case's phase at their place.
    #[serde(default)]
    pub phase_leak: f64,
    /// Heat-capacity-weighted mean temperature of the samples of phase 0 [K] (NaN without any).
    #[serde(default)]
    pub mean_phase0: f64,
}

/// Sample points at one output time.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Snapshot {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
    /// Heat capacity [J/K].
    pub w: Vec<f64>,
    pub exact: Vec<f64>,
    pub phase: Vec<u8>,
    /// Each sample's `|phi_i - 1|`, its volume sum's departure from consistency (particle
    /// schemes, and only for the VTK files; else empty).
    pub consistency: Vec<f64>,
}

/// What a run records at an output time.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct OutputRow {
    /// The output time the case asked for [s].
    pub target: f64,
    pub step: usize,
    /// The time reached, n dt [s].
    pub time: f64,
    pub norms: Norms,
    /// Against the case's second reference: (L_inf [% of delta T], max |reference - second|
    /// [% of delta T]); NaN without one.
    pub second: (f64, f64),
    /// `|mean T of phase 0 - the reference's|` [% of delta T]; NaN where the case has no
    /// reference mean.
    #[serde(default = "nan")]
    pub mean_phase0_error_pct: f64,
    pub snapshot: Snapshot,
    /// Temperature on the mesh, averaged over z, `[nx, ny]` [K] (cases with mesh fields).
    pub field: Option<Array2<f64>>,
    /// The whole mesh state, for the VTK files (only when the case asks for them).
    pub mesh: Option<MeshState>,
    /// The case's reference where the figures draw it (cases with a reference).
    pub reference: Option<ReferenceView>,
}

/// A run's state on the mesh at an output time, as the VTK files show it.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct MeshState {
    pub mesh: schemes::mesh::Mesh,
    /// The scheme's temperature on the mesh, `[nx, ny, nz]` [K] (NaN in a cell without a sample).
    pub t: Array3<f64>,
    /// Cell-centre velocity (u, v, w), each the mean of its cell's two faces, of the face
    /// velocities that advanced the run to this step [m/s]; None where the fluid is at rest.
    pub velocity: Option<[Array3<f64>; 3]>,
}

impl MeshState {
    fn capture(scheme: &dyn Transport, mesh: &schemes::mesh::Mesh, flow: &Flow) -> Self {
        let [nx, ny, nz] = mesh.n;
        let moving = [&flow.u, &flow.v, &flow.w].iter().any(|f| f.iter().any(|&v| v != 0.0));
        let velocity = moving.then(|| {
            [
                Array3::from_shape_fn((nx, ny, nz), |(i, j, k)| 0.5 * (flow.u[[i, j, k]] + flow.u[[i + 1, j, k]])),
                Array3::from_shape_fn((nx, ny, nz), |(i, j, k)| 0.5 * (flow.v[[i, j, k]] + flow.v[[i, j + 1, k]])),
                Array3::from_shape_fn((nx, ny, nz), |(i, j, k)| 0.5 * (flow.w[[i, j, k]] + flow.w[[i, j, k + 1]])),
            ]
        });
        MeshState { mesh: mesh.clone(), t: scheme.to_mesh(mesh), velocity }
    }
}

/// One scheme at one resolution.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Run {
    pub label: String,
    pub scheme: String,
    pub formal_order: f64,
    pub claims_bounded: bool,
    pub resolution: usize,
    /// The box's lengths (L_x, L_y, L_z) [m].
    pub extent: [f64; 3],
    /// Physical bounds of the temperature `[T_min, T_max]` [K], as the case gives them.
    pub bounds: (f64, f64),
    /// [m]
    pub dx: f64,
    /// [s]
    pub dt: f64,
    pub stable_dt: f64,
    /// Scheme steps per case step.
    pub substeps: usize,
    /// Advective Courant number of a scheme step, `sum_axes max|u| dt / dx`.
    pub courant: f64,
    pub steps: usize,
    pub rows: Vec<StepRow>,
    /// The initial state (step 0) first, then one per output time.
    pub outputs: Vec<OutputRow>,
    /// Wall time of this scheme's own steps [s].
    pub wall_s: f64,
    /// Worker threads the run had.
    pub threads: usize,
    pub pairs: u64,
    pub cell_updates: u64,
    /// The most explicit diffusion steps one scheme step took (a scheme that subcycles to stay
    /// within its bounded limit, [`schemes::Transport::diffusion_substeps`]; `None` for one that
    /// never splits a step).
    #[serde(default)]
    pub diffusion_substeps_max: Option<usize>,
    pub samples: usize,
    /// (step, time [s], consistency) for particle schemes.
    #[serde(with = "consistency_serde")]
    pub consistency: Vec<(usize, f64, schemes::Consistency)>,
    /// The solved flow's diagnostics, step 0 first (empty for a closed-form flow); the same
    /// for every scheme of a resolution.
    pub flow_rows: Vec<FlowRow>,
}

impl Run {
    pub fn final_output(&self) -> &OutputRow {
        self.outputs.last().expect("a run has outputs")
    }
    /// Largest energy drift over every step (NaN if one step's is).
    pub fn energy_drift_max(&self) -> Option<f64> {
        metrics::max_of(self.rows.iter().map(|r| r.energy_drift))
    }
    /// Largest overshoot over every step [K].
    pub fn overshoot_max(&self) -> Option<f64> {
        metrics::max_of(self.rows.iter().map(|r| r.overshoot))
    }
    /// Largest variance over every step, over the initial one (None for a uniform initial
    /// field, whose variance is 0).
    pub fn variance_kept_max(&self) -> Option<f64> {
        let v0 = self.rows.first()?.variance;
        if v0 == 0.0 {
            return None;
        }
        metrics::max_of(self.rows.iter().map(|r| r.variance / v0))
    }
    /// Largest consistency error over the run (None for a scheme without particles).
    pub fn consistency_max(&self) -> Option<f64> {
        metrics::max_of(self.consistency.iter().map(|c| c.2.max))
    }
    /// Largest fraction of samples away from their own phase over every step.
    pub fn phase_leak_max(&self) -> Option<f64> {
        metrics::max_of(self.rows.iter().map(|r| r.phase_leak))
    }
    /// Largest scaled divergence of the face velocities the scheme was given (None for a
    /// closed-form flow).
    pub fn flow_divergence_max(&self) -> Option<f64> {
        metrics::max_of(self.flow_rows.iter().map(|r| r.flow_divergence))
    }
}

fn nan() -> f64 {
    f64::NAN
}

/// Output steps: the step nearest each output time (at least 1).
pub fn output_steps(outputs: &[f64], dt: f64) -> Vec<usize> {
    outputs.iter().map(|t| ((t / dt).round() as usize).max(1)).collect()
}

fn snapshot(s: &Samples, exact: Vec<f64>, consistency: Vec<f64>) -> Snapshot {
    Snapshot {
        x: s.x.to_vec(),
        y: s.y.to_vec(),
        z: s.z.to_vec(),
        t: s.t.to_vec(),
        w: s.w.to_vec(),
        exact,
        phase: s.phase.to_vec(),
        consistency,
    }
}

fn exact_at(case: &Case, s: &Samples, t: f64) -> Result<Vec<f64>> {
    let Some(r) = case.kind.reference() else { return Ok(Vec::new()) };
    (0..s.len()).map(|i| r.exact([s.x[i], s.y[i], s.z[i]], t)).collect()
}

/// Samples within two cells of the case's interface (None when the case has none).
fn near(case: &Case, s: &Samples, dx: f64) -> Option<Vec<bool>> {
    (0..s.len()).map(|i| case.kind.interface_distance([s.x[i], s.y[i], s.z[i]]).map(|d| d < 2.0 * dx)).collect()
}

/// A mesh scheme's temperature on the plane `y = L_y / 2`, `[nx, nz]`: the mean of the two
/// cell layers beside it (of one where the other holds no value; the middle layer for an odd
/// `ny`). A particle scheme's is drawn with its kernel ([`crate::kernel_field`]).
fn mid_plane(scheme: &dyn Transport, mesh: &schemes::mesh::Mesh) -> Array2<f64> {
    let t = scheme.to_mesh(mesh);
    let ny = mesh.n[1];
    let layers = if ny.is_multiple_of(2) { vec![ny / 2 - 1, ny / 2] } else { vec![ny / 2] };
    Array2::from_shape_fn((mesh.n[0], mesh.n[2]), |(i, k)| {
        let vals: Vec<f64> = layers.iter().map(|&j| t[[i, j, k]]).filter(|v| v.is_finite()).collect();
        if vals.is_empty() {
            f64::NAN
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        }
    })
}

/// The z-average of a scheme's mesh temperature, over the cells that hold a value.
fn mesh_field(scheme: &dyn Transport, mesh: &schemes::mesh::Mesh) -> Array2<f64> {
    let t = scheme.to_mesh(mesh);
    Array2::from_shape_fn((mesh.n[0], mesh.n[1]), |(i, j)| {
        let vals: Vec<f64> = (0..mesh.n[2]).map(|k| t[[i, j, k]]).filter(|v| v.is_finite()).collect();
        if vals.is_empty() {
            f64::NAN
        } else {
            vals.iter().sum::<f64>() / vals.len() as f64
        }
    })
}

/// One scheme's run in progress: the scheme and what it has recorded so far.
struct Runner<'a> {
    case: &'a Case,
    run: &'a SchemeRun,
    n: usize,
    mesh: schemes::mesh::Mesh,
    scheme: Box<dyn Transport>,
    dt: f64,
    dt_sub: f64,
    substeps: usize,
    stable: f64,
    courant: f64,
    out_steps: &'a [usize],
    bounds: (f64, f64),
    n_phase: usize,
    /// The case's phase at a point.
    phase_of: schemes::Field<usize>,
    e0: f64,
    variance0: f64,
    rows: Vec<StepRow>,
    outputs: Vec<OutputRow>,
    consistency: Vec<(usize, f64, schemes::Consistency)>,
    pairs: u64,
    cells: u64,
    diffusion_substeps_max: Option<usize>,
    wall_s: f64,
}

impl<'a> Runner<'a> {
    /// Build the scheme, fix its substeps against `flow0` and record step 0.
    fn new(
        case: &'a Case,
        run: &'a SchemeRun,
        problem: &Problem,
        dt: f64,
        flow0: &Flow,
        out_steps: &'a [usize],
    ) -> Result<Self> {
        let file = case.path.display().to_string();
        let n = problem.mesh.n[0];
        let scheme: Box<dyn Transport> = schemes::build(&run.scheme, problem, &run.params)
            .map_err(|e| anyhow!("{file}: table `schemes.{}`: {e}", run.label))?;
        let stable = scheme.stable_dt(flow0);
        let substeps = run.substeps_for(dt, stable);
        let dt_sub = dt / substeps as f64;
        if dt_sub > stable {
            bail!(
                "{file}: key `time.factor` = {}: dt = {dt_sub:.6e} s at {} = {n} exceeds the stable limit \
                 {stable:.6e} s of scheme `{}` (largest stable factor {:.4}; or set `substeps` in \
                 `[schemes.{}]`)",
                case.time.factor,
                case.kind.resolution_name(),
                run.label,
                case.time.factor * stable / dt_sub,
                run.label
            );
        }
        let mesh = problem.mesh.clone();
        let speed = flow0.max_speed();
        let courant = (0..3).map(|a| speed[a] * dt_sub / mesh.dx(a)).sum::<f64>();
        let s0 = scheme.samples();
        let e0 = metrics::energy(&s0);
        let variance0 = metrics::weighted_variance(s0.w, s0.t);
        let mut r = Runner {
            scheme,
            case,
            run,
            n,
            mesh,
            dt,
            dt_sub,
            substeps,
            stable,
            courant,
            out_steps,
            bounds: problem.bounds,
            n_phase: problem.materials.len(),
            phase_of: problem.phase.clone(),
            e0,
            variance0,
            rows: Vec::new(),
            outputs: Vec::new(),
            consistency: Vec::new(),
            pairs: 0,
            cells: 0,
            diffusion_substeps_max: None,
            wall_s: 0.0,
        };
        r.record(0, flow0)?;
        if let Some(c) = r.scheme.consistency() {
            r.consistency.push((0, 0.0, c));
        }
        Ok(r)
    }

    fn name(&self) -> String {
        format!("scheme `{}` at {} = {}", self.run.label, self.case.kind.resolution_name(), self.n)
    }

    /// Advance from step `step - 1` to `step` with the face velocities `flow`.
    fn step(&mut self, step: usize, flow: &Flow) -> Result<()> {
        let time = step as f64 * self.dt;
        let start = Instant::now();
        for _ in 0..self.substeps {
            self.scheme
                .advance(flow, self.dt_sub)
                .map_err(|e| anyhow!("{}, step {step} (t = {time:.6e} s): {e}", self.name()))?;
            let w = self.scheme.work();
            self.pairs += w.pairs;
            self.cells += w.cell_updates;
            if let Some(n) = self.scheme.diffusion_substeps() {
                self.diffusion_substeps_max = Some(self.diffusion_substeps_max.map_or(n, |m| m.max(n)));
            }
        }
        self.wall_s += start.elapsed().as_secs_f64();
        self.record(step, flow)?;
        let every = self.case.study.consistency_every;
        if self.out_steps.contains(&step) || (every > 0 && step.is_multiple_of(every)) {
            if let Some(c) = self.scheme.consistency() {
                self.consistency.push((step, time, c));
            }
        }
        Ok(())
    }

    /// The step's row, and the output's norms and snapshot at an output step (and step 0).
    fn record(&mut self, step: usize, flow: &Flow) -> Result<()> {
        let case = self.case;
        let time = step as f64 * self.dt;
        let delta_t = case.kind.delta_t();
        let s = self.scheme.samples();
        if let Some(i) = s.t.iter().position(|t| !t.is_finite()) {
            bail!(
                "{}: temperature became {} at step {step} (t = {time:.6e} s), sample {i} at ({:.4}, {:.4}, {:.4}) m",
                self.name(),
                s.t[i],
                s.x[i],
                s.y[i],
                s.z[i]
            );
        }
        let is_output = step == 0 || self.out_steps.contains(&step);
        let referenced = case.kind.has_reference();
        let exact = if referenced && (case.kind.reference().is_some_and(|r| r.every_step()) || is_output) {
            exact_at(case, &s, time)?
        } else {
            Vec::new()
        };
        if let Some(i) = exact.iter().position(|t| !t.is_finite()) {
            bail!(
                "{}: the reference of case `{}` is {} at step {step} (t = {time:.6e} s), sample {i} at ({:.4}, {:.4}, {:.4}) m",
                self.name(),
                case.name,
                exact[i],
                s.x[i],
                s.y[i],
                s.z[i]
            );
        }
        let (mn, mx) = metrics::min_max(s.t);
        let e = metrics::energy(&s);
        let (linf, l2) = if exact.is_empty() { (f64::NAN, f64::NAN) } else { metrics::error_pct(&s, &exact, delta_t) };
        let variance = metrics::weighted_variance(s.w, s.t);
        let mixed_fraction = metrics::mixed_fraction(&s, self.bounds);
        let phase_leak = metrics::phase_leak(&s, self.phase_of.as_ref());
        let mean_phase0 = metrics::phase_mean(&s, 0);
        // the errors are measured only where the reference was evaluated
        let measured =
            [("energy", e), ("variance", variance), ("mixed fraction", mixed_fraction), ("L_inf", linf), ("L_2", l2)];
        let n = if exact.is_empty() { 3 } else { 5 };
        if let Some((what, v)) = measured.into_iter().take(n).find(|(_, v)| !v.is_finite()) {
            bail!("{}: {what} is {v} at step {step} (t = {time:.6e} s)", self.name());
        }
        self.rows.push(StepRow {
            step,
            time,
            t_min: mn,
            t_max: mx,
            energy: e,
            energy_drift: ((e - self.e0) / self.e0).abs(),
            overshoot: metrics::overshoot(mn, mx, self.bounds),
            linf_pct: linf,
            l2_pct: l2,
            variance,
            mixed_fraction,
            phase_leak,
            mean_phase0,
        });
        if !is_output {
            return Ok(());
        }
        let targets: Vec<f64> = if step == 0 {
            vec![0.0]
        } else {
            self.out_steps.iter().zip(&case.time.outputs).filter(|(&os, _)| os == step).map(|(_, &t)| t).collect()
        };
        let second = if step == 0 {
            None
        } else {
            case.kind.second_reference().map(|r| r.values(self.n, step, s.x)).transpose()?.map(|r| {
                let d = metrics::max_of(exact.iter().zip(&r).map(|(a, b)| (a - b).abs())).unwrap_or(0.0);
                (metrics::error_pct(&s, &r, delta_t).0, 100.0 * d / delta_t)
            })
        };
        let norms = if referenced {
            let near = if step == 0 { None } else { near(case, &s, self.mesh.dx(0)) };
            metrics::norms(&s, &exact, delta_t, self.n_phase, near.as_deref())
        } else {
            metrics::Norms::unreferenced(variance, self.variance0, self.n_phase)
        };
        // NaN stands only for what is not measured (no reference, a phase without samples, no
        // sample near an interface); every measured value is finite, or the run ends here
        let mut measured = vec![("the reference's variance", norms.variance_exact)];
        if let Some((linf2, diff)) = second {
            measured.push(("L_inf against the second reference", linf2));
            measured.push(("|reference - second reference|", diff));
        }
        if referenced {
            measured.push(("L_inf", norms.linf_pct));
            measured.push(("L_2", norms.l2_pct));
            let mut present = vec![false; self.n_phase];
            s.phase.iter().for_each(|&p| present[p as usize] = true);
            measured.extend(
                (0..self.n_phase).filter(|&p| present[p]).map(|p| ("a phase's L_inf", norms.linf_phase_pct[p])),
            );
        }
        if let Some((what, v)) = measured.into_iter().find(|(_, v)| !v.is_finite()) {
            bail!("{}: {what} is {v} at output step {step} (t = {time:.6e} s)", self.name());
        }
        let second = second.unwrap_or((f64::NAN, f64::NAN));
        let mean_phase0_error_pct = match case.kind.phase0_mean_reference(time) {
            None => f64::NAN,
            Some(m) => {
                let e = 100.0 * (mean_phase0 - m?).abs() / delta_t;
                if !e.is_finite() {
                    bail!(
                        "{}: the mean temperature of phase 0 is {mean_phase0} at step {step} (t = {time:.6e} s)",
                        self.name()
                    );
                }
                e
            }
        };
        let field = if case.kind.mid_plane() {
            // a particle scheme's drawn with its kernel, a mesh scheme's from its cells
            Some(
                crate::kernel_field::mid_plane(self.scheme.as_ref(), &self.mesh, &self.phase_of)
                    .unwrap_or_else(|| mid_plane(self.scheme.as_ref(), &self.mesh)),
            )
        } else {
            case.kind.mesh_fields().then(|| mesh_field(self.scheme.as_ref(), &self.mesh))
        };
        let reference = case
            .kind
            .reference()
            .map(|r| reference_view::at(r, &self.mesh, case.kind.mid_plane(), time))
            .transpose()
            .map_err(|e| anyhow!("{}: step {step}: {e}", self.name()))?;
        let mesh = case.output.vtk.then(|| MeshState::capture(self.scheme.as_ref(), &self.mesh, flow));
        let consistency = if case.output.vtk { self.scheme.volume_sums().unwrap_or_default() } else { Vec::new() };
        let s = self.scheme.samples();
        let snap = snapshot(&s, exact, consistency.iter().map(|phi| (phi - 1.0).abs()).collect());
        for target in targets {
            self.outputs.push(OutputRow {
                target,
                step,
                time,
                norms: norms.clone(),
                second,
                mean_phase0_error_pct,
                snapshot: snap.clone(),
                field: field.clone(),
                mesh: mesh.clone(),
                reference: reference.clone(),
            });
        }
        Ok(())
    }

    fn finish(self, flow_rows: Vec<FlowRow>) -> Run {
        let samples = self.scheme.samples().len();
        Run {
            label: self.run.label.clone(),
            scheme: self.run.scheme.clone(),
            formal_order: self.scheme.formal_order(),
            claims_bounded: self.scheme.claims_bounded(),
            resolution: self.n,
            extent: self.mesh.len,
            bounds: self.bounds,
            dx: self.mesh.dx(0),
            dt: self.dt,
            stable_dt: self.stable,
            substeps: self.substeps,
            courant: self.courant,
            steps: self.rows.len() - 1,
            samples,
            rows: self.rows,
            outputs: self.outputs,
            wall_s: self.wall_s,
            threads: rayon::current_num_threads(),
            pairs: self.pairs,
            cell_updates: self.cells,
            diffusion_substeps_max: self.diffusion_substeps_max,
            consistency: self.consistency,
            flow_rows,
        }
    }
}

/// Several schemes at one resolution, in lockstep on one flow: each step the flow advances
/// once and every scheme is advanced by the same face velocities (the schemes side by side).
/// Results in the order of `runs`; the first failure in that order.
/// Where a study stands, for its progress: the bar (scheme-steps), when it started, and which
/// job of how many a [`run_group`] is.
pub struct Progress<'a> {
    pub bar: &'a ProgressBar,
    pub started: Instant,
    pub job: usize,
    pub jobs: usize,
}

impl Progress<'_> {
    /// The study's share done and the time left at the rate measured so far.
    fn study_line(&self) -> String {
        let (done, total) = (self.bar.position(), self.bar.length().unwrap_or(0).max(1));
        let elapsed = self.started.elapsed().as_secs_f64();
        let left = if done == 0 { f64::NAN } else { elapsed * (total - done.min(total)) as f64 / done as f64 };
        let fmt = |s: f64| {
            if s.is_nan() {
                "?".into()
            } else if s < 120.0 {
                format!("{s:.0} s")
            } else {
                format!("{:.1} min", s / 60.0)
            }
        };
        format!(
            "study {:.0} % done, {} elapsed, about {} left",
            100.0 * done as f64 / total as f64,
            fmt(elapsed),
            fmt(left)
        )
    }
}

pub fn run_group(case: &Case, runs: &[&SchemeRun], n: usize, progress: &Progress) -> Result<Vec<Run>> {
    let file = case.path.display().to_string();
    let problem = case.kind.problem(n, case.n_pc).with_context(|| format!("{file}: resolution {n}"))?;
    let mesh = problem.mesh.clone();
    let dt = case.dt(mesh.dx(0), problem.alpha_max(), case.kind.advective_speed())?;
    let out_steps = output_steps(&case.time.outputs, dt);
    if let Some(r) = case.kind.second_reference() {
        r.check(n, &out_steps).with_context(|| format!("{file}: key `time.outputs`"))?;
    }
    let last = *out_steps.iter().max().unwrap();
    let mut source =
        cases::flow_source(case.kind.as_ref(), &mesh, dt).with_context(|| format!("{file}: resolution {n}"))?;
    let mut runners = runs
        .iter()
        .map(|run| Runner::new(case, run, &problem, dt, source.initial(), &out_steps))
        .collect::<Result<Vec<_>>>()?;
    let mut flow_rows: Vec<FlowRow> = source.diagnostics().into_iter().collect();
    // without a terminal the bar is hidden: a line at the tenths of a long run instead (at
    // most one per 10 s, so short runs print none)
    let log_every = (!std::io::stderr().is_terminal()).then_some((last / 10).max(1));
    let started = Instant::now();
    let mut logged = 0.0;
    for step in 1..=last {
        let flow = source.next(step).with_context(|| format!("{file}: {} = {n}", case.kind.resolution_name()))?;
        let done: Vec<Result<()>> = if runners.len() > 1 {
            runners.par_iter_mut().map(|r| r.step(step, flow)).collect()
        } else {
            runners.iter_mut().map(|r| r.step(step, flow)).collect()
        };
        done.into_iter().collect::<Result<()>>()?;
        flow_rows.extend(source.diagnostics());
        progress.bar.inc(runners.len() as u64);
        let elapsed = started.elapsed().as_secs_f64();
        if log_every.is_some_and(|k| step.is_multiple_of(k) || step == last) && elapsed - logged >= 10.0 {
            logged = elapsed;
            let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
            eprintln!(
                "job {}/{}: {} at {} = {n}: step {step}/{last} (t = {:.4e} s), {:.1} s; {}",
                progress.job,
                progress.jobs,
                labels.join(", "),
                case.kind.resolution_name(),
                step as f64 * dt,
                elapsed,
                progress.study_line()
            );
        }
    }
    Ok(runners.into_iter().map(|r| r.finish(flow_rows.clone())).collect())
}

/// The steps a run at resolution `n` will take (for the progress bar).
fn planned_steps(case: &Case, n: usize) -> Result<u64> {
    let problem = case.kind.problem(n, case.n_pc)?;
    let dt = case.dt(problem.mesh.dx(0), problem.alpha_max(), case.kind.advective_speed())?;
    Ok(*output_steps(&case.time.outputs, dt).iter().max().unwrap() as u64)
}

/// Memory a study will hold at its peak [bytes], estimated before anything is allocated: every
/// run's scheme (the registry's bytes per sample), its snapshots at the outputs (x, y, z, T,
/// heat capacity, reference: six numbers and a phase byte per sample, at step 0 and each
/// output) and its per-step rows (about 500 bytes a step with the CSV text they become), and
/// with VTK output its mesh state at each output (T and three velocity components a cell), and
/// the neighbour lists a scheme keeps between two passes ([`schemes::Entry::keeps_lists`]).
/// All runs are counted at once: the study keeps every run until it writes.
/// Also the study's core-seconds from the registry's typical cost per sample-step.
pub fn estimate(case: &Case, runs: &[SchemeRun], resolutions: &[usize]) -> Result<(u64, f64)> {
    const SNAPSHOT_BYTES: u64 = 6 * 8 + 1;
    const ROW_BYTES: u64 = 500;
    let mut total: u64 = 0;
    let mut core_s = 0.0;
    // whether the flow strains the particles, read on the case's own coarsest mesh: never on
    // the mesh of a run being estimated, which may be one that cannot fit
    let coarsest = case.study.resolutions.iter().min().copied().unwrap_or(8);
    let strains = flow_strains(case, &case.kind.problem(coarsest, case.n_pc)?.mesh);
    for &n in resolutions {
        let problem = case.kind.problem(n, case.n_pc)?;
        let cells = problem.mesh.n.iter().map(|&c| c as u64).product::<u64>();
        let steps = planned_steps(case, n)?;
        let snapshots = case.time.outputs.len() as u64 + 1;
        for run in runs {
            let entry = schemes::entry(&run.scheme)?;
            let samples = entry.sample_count(cells, case.n_pc as u64);
            let mesh_state = if case.output.vtk { snapshots * cells * 4 * 8 } else { 0 };
            let kept = if (entry.keeps_lists)(&run.params) { schemes::sph_conduction::KEEP_BYTES } else { 0 };
            let bytes = samples
                .saturating_mul(entry.bytes_per_sample_with(&run.params) + snapshots * SNAPSHOT_BYTES)
                .saturating_add(steps.saturating_mul(ROW_BYTES))
                .saturating_add(mesh_state)
                .saturating_add(kept);
            total = total.saturating_add(bytes);
            core_s += samples as f64 * steps as f64 * entry.ns_per_sample_step_with(&run.params, strains) as f64 * 1e-9;
        }
    }
    Ok((total, core_s))
}

/// Whether the case's flow strains the particles' arrangement (for the cost of ELPMP's
/// closure, [`schemes::Entry::motion_passes`]): a solved flow, or a given one whose face
/// velocities at the start are not one uniform velocity (a component differing between two of
/// its faces).
fn flow_strains(case: &Case, mesh: &schemes::mesh::Mesh) -> bool {
    match case.kind.flow() {
        FlowKind::Solved(_) => true,
        FlowKind::Given(f) => {
            // a flow given per step scales with 1/dt; whether it is uniform does not depend on dt
            let flow = f.at(mesh, 0.0, 1.0);
            [&flow.u, &flow.v, &flow.w].iter().any(|a| a.iter().any(|&v| Some(&v) != a.iter().next()))
        }
    }
}

/// A duration of `s` seconds for a person: seconds under 2 min, minutes under 2 h, else hours.
pub fn human_duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// What a study will run and about how long it will take on this machine's threads, from the
/// schemes' typical cost per sample-step ([`estimate`]), for the line printed before it starts.
pub fn estimate_line(case: &Case, runs: &[SchemeRun], resolutions: &[usize]) -> Result<String> {
    let (_, core_s) = estimate(case, runs, resolutions)?;
    let threads = rayon::current_num_threads();
    let s = core_s / threads as f64;
    let time = human_duration(s);
    let mut subcycled = Vec::new();
    for r in runs {
        if (schemes::entry(&r.scheme)?.subcycles)(&r.params) {
            subcycled.push(r.label.as_str());
        }
    }
    let uncounted = if subcycled.is_empty() {
        String::new()
    } else {
        format!(
            "; more for the diffusion steps {} adds where a step passes its bounded limit, which the state decides",
            subcycled.join(", ")
        )
    };
    Ok(format!(
        "{} at {} {}: about {time} on {threads} thread{} (estimated from the schemes' typical cost{uncounted})",
        runs.iter().map(|r| r.label.as_str()).collect::<Vec<_>>().join(", "),
        case.kind.resolution_name(),
        resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", "),
        if threads == 1 { "" } else { "s" }
    ))
}

/// Memory this machine has available now [bytes] (`MemAvailable` of `/proc/meminfo`; None where
/// it cannot be read).
pub fn memory_available() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Refuse a `--max-hours` that is not a positive number of hours.
pub fn check_max_hours(max_hours: f64) -> Result<()> {
    if max_hours.is_nan() || max_hours <= 0.0 {
        bail!("--max-hours must be a positive number of hours, got {max_hours}");
    }
    Ok(())
}

/// Refuse a study whose estimated memory ([`estimate`]) exceeds what is available, or whose
/// estimated time on this machine's threads exceeds `max_hours`.
fn refuse_what_cannot_fit(case: &Case, runs: &[SchemeRun], resolutions: &[usize], max_hours: f64) -> Result<()> {
    check_max_hours(max_hours)?;
    let (need, core_s) = estimate(case, runs, resolutions)?;
    if let Some(have) = memory_available() {
        if need > have {
            let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
            bail!(
                "{}: --resolutions {}: the study would need about {:.1} GiB ({} runs), and this machine has {:.1} GiB available: \
                 choose smaller resolutions or fewer schemes",
                case.path.display(),
                resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(","),
                gib(need),
                runs.len() * resolutions.len(),
                gib(have)
            );
        }
    }
    let hours = core_s / rayon::current_num_threads() as f64 / 3600.0;
    if hours > max_hours {
        bail!(
            "{}: --resolutions {}: the study would take about {hours:.1} h on {} threads (from the schemes' typical cost \
             per sample-step), more than --max-hours {max_hours}: raise --max-hours to run it anyway",
            case.path.display(),
            resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(","),
            rayon::current_num_threads()
        );
    }
    Ok(())
}

/// The independent jobs of a study, in a fixed order: one per scheme and resolution
/// (scheme-major, coarse to fine), or one per resolution when the schemes share a solved flow.
pub fn jobs<'a>(case: &Case, runs: &'a [SchemeRun], resolutions: &[usize]) -> Vec<(Vec<&'a SchemeRun>, usize)> {
    if case.kind.solves_flow() {
        resolutions.iter().map(|&n| (runs.iter().collect(), n)).collect()
    } else {
        runs.iter().flat_map(|r| resolutions.iter().map(move |&n| (vec![r], n))).collect()
    }
}

/// A job's name: `LABEL@N`, or `@N` for every scheme of a shared flow.
pub fn job_id(case: &Case, group: &[&SchemeRun], n: usize) -> String {
    if case.kind.solves_flow() {
        format!("@{n}")
    } else {
        format!("{}@{n}", group.first().map_or("", |r| r.label.as_str()))
    }
}

/// Where a study's finished jobs are kept as they finish and taken from when it is run again
/// (a resumed study, [`crate::resume`]).
pub trait KeptJobs: Sync {
    /// The runs of job `id` ([`job_id`]) that an interrupted run of this same study finished.
    fn take(&self, id: &str) -> Option<Vec<Run>>;
    /// Keep job `id`'s finished runs.
    fn keep(&self, id: &str, runs: &[Run]) -> Result<()>;
    /// Where the finished jobs are kept, for the message of a study that fails.
    fn place(&self) -> String;
}

/// Every scheme at every resolution, in a fixed order (scheme-major, coarse to fine). The runs
/// go in parallel; their results do not depend on it (each run's wall time does). For a case
/// that solves its flow, the schemes of a resolution run in lockstep on one solved flow. With
/// `resume`, a job that an interrupted run of the same study finished is taken from there, and
/// each job is kept there once it finishes.
pub fn run_all(
    case: &Case,
    runs: &[SchemeRun],
    resolutions: &[usize],
    max_hours: f64,
    resume: Option<&dyn KeptJobs>,
) -> Result<Vec<Run>> {
    case.check_resolutions("--resolutions", resolutions)?;
    refuse_what_cannot_fit(case, runs, resolutions, max_hours)?;
    eprintln!("{}: running {}", case.name, estimate_line(case, runs, resolutions)?);
    let mut total = 0;
    for &n in resolutions {
        total += planned_steps(case, n).with_context(|| format!("{}: resolution {n}", case.path.display()))?
            * runs.len() as u64;
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{msg:24} [{bar:40}] {pos}/{len} scheme-steps, {elapsed} elapsed, ~{eta} to go")
            .expect("valid template")
            .progress_chars("=> "),
    );
    // independent jobs side by side (each one's own loops share the same thread pool): one per
    // scheme and resolution, or one per resolution when the schemes share a solved flow
    let jobs = jobs(case, runs, resolutions);
    pb.set_message(format!("{} runs", runs.len() * resolutions.len()));
    let (count, started) = (jobs.len(), Instant::now());
    let out: Vec<Result<Vec<Run>>> = jobs
        .into_par_iter()
        .enumerate()
        .map(|(i, (group, n))| {
            let id = job_id(case, &group, n);
            if let Some(kept) = resume.and_then(|r| r.take(&id)) {
                pb.inc(planned_steps(case, n)? * group.len() as u64);
                eprintln!("job {}/{count} ({id}): taken from an interrupted run of this study", i + 1);
                return Ok(kept);
            }
            let done = run_group(case, &group, n, &Progress { bar: &pb, started, job: i + 1, jobs: count })?;
            if let Some(r) = resume {
                r.keep(&id, &done)?;
            }
            Ok(done)
        })
        .collect();
    pb.finish_and_clear();
    let finished = out.iter().filter(|r| r.is_ok()).count();
    // the first failure in that order, whichever finished first
    let mut all: Vec<Run> = match out.into_iter().collect::<Result<Vec<Vec<Run>>>>() {
        Ok(all) => all.into_iter().flatten().collect(),
        Err(e) => match resume {
            Some(r) if finished > 0 => {
                return Err(anyhow!(
                    "{e:#}\n{finished} of {count} jobs had finished and are kept in {}: the same command again runs only the others",
                    r.place()
                ))
            }
            _ => return Err(e),
        },
    };
    // scheme-major, coarse to fine, whatever the grouping
    let order = |r: &Run| {
        (
            runs.iter().position(|s| s.label == r.label).unwrap_or(usize::MAX),
            resolutions.iter().position(|&n| n == r.resolution),
        )
    };
    all.sort_by_key(order);
    Ok(all)
}

/// One line of the summary: what the run was, and its metrics ([`Metric`]) at the last output
/// and over the whole run.
#[derive(Clone, Debug)]
pub struct SummaryRow {
    pub scheme: String,
    pub resolution: usize,
    pub formal_order: f64,
    pub claims_bounded: bool,
    /// [m]
    pub dx: f64,
    /// [s]
    pub dt: f64,
    pub steps: usize,
    pub substeps: usize,
    /// [`Run::diffusion_substeps_max`] (written only where the scheme subcycles).
    pub diffusion_substeps_max: Option<usize>,
    pub courant: f64,
    /// The time reached at the last output, n dt [s].
    pub t_final: f64,
    /// L_inf per phase at the last output [% of delta T], by phase name (None: no sample of
    /// that phase, or no reference).
    pub linf_phase_final_pct: Vec<(String, Option<f64>)>,
    /// Each metric of [`Metric::ALL`], in that order (None: not measured for this run).
    values: Vec<Option<f64>>,
    /// Cost: wall time of the run and per case step [s, ms] (these vary from run to run).
    pub wall_s: f64,
    pub ms_per_step: f64,
}

impl SummaryRow {
    /// A metric's value; None where the run does not measure it (an order at the coarsest
    /// resolution, a consistency without particles, an error without a reference).
    pub fn get(&self, m: Metric) -> Option<f64> {
        self.values[m as usize]
    }

    /// The scheme steps per case step, and where the scheme subcycles its diffusion the most
    /// diffusion steps it took in one: `1 (diffusion <= 6)`.
    pub fn substeps_text(&self) -> String {
        match self.diffusion_substeps_max {
            Some(n) => format!("{} (diffusion <= {n})", self.substeps),
            None => self.substeps.to_string(),
        }
    }

    /// What a bound measures, if it is one of this row's metrics.
    pub fn measure(&self, m: &crate::check::Measure) -> Option<f64> {
        match m {
            crate::check::Measure::Metric(m) => self.get(*m),
            crate::check::Measure::Named { .. } => None,
        }
    }

    /// The row as JSON: its description, then every metric by name (null: not measured).
    pub fn to_json(&self) -> serde_json::Value {
        let mut o = serde_json::json!({
            "scheme": self.scheme,
            "resolution": self.resolution,
            "formal_order": self.formal_order,
            "claims_bounded": self.claims_bounded,
            "dx_m": self.dx,
            "dt_s": self.dt,
            "steps": self.steps,
            "substeps": self.substeps,
            "courant": self.courant,
            "t_final_s": self.t_final,
            "linf_phase_final_pct": self
                .linf_phase_final_pct
                .iter()
                .map(|(name, v)| (name.clone(), serde_json::Value::from(*v)))
                .collect::<serde_json::Map<_, _>>(),
        });
        let map = o.as_object_mut().expect("an object");
        if let Some(n) = self.diffusion_substeps_max {
            map.insert("diffusion_substeps_max".into(), n.into());
        }
        for &m in Metric::ALL {
            map.insert(m.name().into(), self.get(m).into());
        }
        map.insert("wall_s".into(), self.wall_s.into());
        map.insert("ms_per_step".into(), self.ms_per_step.into());
        o
    }
}

/// The summary of every run, with observed orders between successive resolutions. Every
/// measured value is finite, or the summary fails naming the run and the metric.
pub fn summarise(runs: &[Run], phase_names: &[String]) -> Result<Vec<SummaryRow>> {
    let mut rows: Vec<SummaryRow> = Vec::new();
    for r in runs {
        let f = r.final_output();
        let prev =
            runs.iter().filter(|q| q.label == r.label && q.resolution < r.resolution).max_by_key(|q| q.resolution);
        let known = |v: f64| (!v.is_nan()).then_some(v);
        let order = |get: fn(&Norms) -> f64| {
            let p = prev?;
            let (coarse, fine) = (known(get(&p.final_output().norms))?, known(get(&f.norms))?);
            Some(metrics::observed_order(coarse, fine, p.dx, r.dx))
        };
        let mut values = vec![None; Metric::ALL.len()];
        let mut set = |m: Metric, v: Option<f64>| values[m as usize] = v;
        set(Metric::LinfFinal, known(f.norms.linf_pct));
        set(Metric::L2Final, known(f.norms.l2_pct));
        set(Metric::OrderLinf, order(|n| n.linf_pct));
        set(Metric::OrderL2, order(|n| n.l2_pct));
        set(Metric::EnergyDriftMax, r.energy_drift_max());
        set(Metric::OvershootMax, r.overshoot_max());
        // a uniform reference has no variance to compare with
        let ratio = (f.norms.variance_exact != 0.0).then(|| f.norms.variance / f.norms.variance_exact);
        set(Metric::VarianceRatioFinal, ratio.and_then(known));
        set(Metric::VarianceKeptMax, r.variance_kept_max());
        set(Metric::ConsistencyMax, r.consistency_max());
        set(Metric::LinfSecondFinal, known(f.second.0));
        set(Metric::ReferenceDiffFinal, known(f.second.1));
        set(Metric::LinfInterfaceFinal, known(f.norms.linf_interface_pct));
        set(Metric::FlowDivergenceMax, r.flow_divergence_max());
        set(Metric::PhaseLeakMax, r.phase_leak_max());
        set(Metric::MeanPhase0ErrorFinal, known(f.mean_phase0_error_pct));
        if let Some(m) = Metric::ALL.iter().find(|&&m| values[m as usize].is_some_and(|v| !v.is_finite())) {
            bail!(
                "scheme `{}` at resolution {}: metric `{}` is {} ({})",
                r.label,
                r.resolution,
                m.name(),
                values[*m as usize].unwrap_or(f64::NAN),
                m.doc()
            );
        }
        rows.push(SummaryRow {
            scheme: r.label.clone(),
            resolution: r.resolution,
            formal_order: r.formal_order,
            claims_bounded: r.claims_bounded,
            dx: r.dx,
            dt: r.dt,
            steps: r.steps,
            substeps: r.substeps,
            diffusion_substeps_max: r.diffusion_substeps_max,
            courant: r.courant,
            t_final: f.time,
            linf_phase_final_pct: phase_names
                .iter()
                .cloned()
                .zip(f.norms.linf_phase_pct.iter().map(|&v| known(v)))
                .collect(),
            values,
            wall_s: r.wall_s,
            ms_per_step: 1e3 * r.wall_s / r.steps.max(1) as f64,
        });
    }
    Ok(rows)
}

/// Serde for `Vec<(step, time, schemes::Consistency)>` (the scheme crate's type has no serde).
mod consistency_serde {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    type Entry = (usize, f64, schemes::Consistency);

    pub fn serialize<S: Serializer>(v: &[Entry], s: S) -> Result<S::Ok, S::Error> {
        v.iter().map(|(step, t, c)| (*step, *t, c.mean, c.max)).collect::<Vec<_>>().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Entry>, D::Error> {
        let raw: Vec<(usize, f64, f64, f64)> = Vec::deserialize(d)?;
        Ok(raw.into_iter().map(|(step, t, mean, max)| (step, t, schemes::Consistency { mean, max })).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::{CaseKind, FlowKind, Reference, SecondReference};

    /// The slab, with its reference replaced by one that is NaN where `x < nan_below` [m] from
    /// time `from_time` [s] on, and no second reference.
    struct BrokenReference {
        slab: Box<dyn CaseKind>,
        nan_below: f64,
        from_time: f64,
    }

    impl Reference for BrokenReference {
        fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
            let good = self.slab.reference().expect("the slab has a reference").exact(p, t)?;
            Ok(if p[0] < self.nan_below && t >= self.from_time { f64::NAN } else { good })
        }
    }

    impl CaseKind for BrokenReference {
        fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
            self.slab.problem(n, n_pc)
        }
        fn flow(&self) -> FlowKind<'_> {
            self.slab.flow()
        }
        fn min_resolution(&self) -> (usize, String) {
            self.slab.min_resolution()
        }
        fn reference(&self) -> Option<&dyn Reference> {
            Some(self)
        }
        fn second_reference(&self) -> Option<&dyn SecondReference> {
            None
        }
        fn delta_t(&self) -> f64 {
            self.slab.delta_t()
        }
        fn phase_names(&self) -> Vec<String> {
            self.slab.phase_names()
        }
    }

    fn broken_slab(nan_below: f64, from_time: f64) -> Case {
        let mut case = crate::case::load("slab").expect("the committed slab case loads");
        case.kind = Box::new(BrokenReference { slab: crate::case::load("slab").unwrap().kind, nan_below, from_time });
        case
    }

    /// A reference that is NaN at one sample or at every sample ends the run naming the
    /// scheme, the resolution and the step: it never turns into an error of 0 % (`f64::max`
    /// drops a NaN), which would pass every `max` threshold.
    #[test]
    fn a_nan_reference_ends_the_run_naming_scheme_resolution_and_step() {
        for (nan_below, from_time, step) in [(10.0, 0.0, "step 0"), (0.03, 40.0, "step 4 ")] {
            let case = broken_slab(nan_below, from_time);
            let runs = case.select_schemes(Some(&["bquick".to_string()])).unwrap();
            let e = run_all(&case, &runs, &[30], 24.0, None).map(|_| ()).unwrap_err().to_string();
            assert!(e.contains("scheme `bquick` at Nx = 30") && e.contains(step) && e.contains("NaN"), "{e}");
        }
    }

    /// With VTK output the memory estimate counts each output's mesh state: T and three
    /// velocity components a cell, at step 0 and every output, for every run.
    #[test]
    fn the_memory_estimate_counts_the_vtk_mesh_state() {
        let mut case = crate::case::load("slab").unwrap();
        let runs = case.select_schemes(Some(&["bquick".to_string(), "elpmp".to_string()])).unwrap();
        let (without, _) = estimate(&case, &runs, &[30]).unwrap();
        case.output.vtk = true;
        let (with, _) = estimate(&case, &runs, &[30]).unwrap();
        let cells = 30 * 10 * 3;
        let outputs = case.time.outputs.len() as u64 + 1;
        assert_eq!(with - without, 2 * outputs * cells * 4 * 8);
    }

    /// The neighbour lists a particle scheme may keep are counted, once per run (the slab at
    /// Nx = 30 needs far less than them otherwise), and no finite volume counts them.
    #[test]
    fn the_memory_estimate_counts_the_kept_lists() {
        let case = crate::case::load("slab").unwrap();
        let one = |label: &str| {
            let runs = case.select_schemes(Some(&[label.to_string()])).unwrap();
            estimate(&case, &runs, &[30]).unwrap().0
        };
        let kept = schemes::sph_conduction::KEEP_BYTES;
        assert!(one("elpmp") > kept && one("elpmp") < 2 * kept, "{}", one("elpmp"));
        for same in ["elpmp-current", "elpmp-series", "sph"] {
            assert_eq!(one(same), one("elpmp"), "{same}");
        }
        assert!(one("bquick") < kept, "{}", one("bquick"));
    }

    /// The time estimate counts one diffusion step a case step; where a run may take more (a
    /// subcycled run) the line says so, naming it, and says nothing of the others.
    #[test]
    fn the_time_estimate_names_what_it_does_not_count() {
        let case = crate::case::load("hill_sphere").unwrap();
        let line = |labels: &[&str]| {
            let labels: Vec<String> = labels.iter().map(|l| l.to_string()).collect();
            let runs = case.select_schemes(Some(&labels)).unwrap();
            estimate_line(&case, &runs, &[24]).unwrap()
        };
        let both = line(&["elpmp", "elpmp-series"]);
        assert!(both.contains("the diffusion steps elpmp-series adds"), "{both}");
        let paper = line(&["elpmp"]);
        assert!(!paper.contains("diffusion steps"), "{paper}");
    }

    /// The summary refuses a non-finite measured metric, naming run and metric.
    #[test]
    fn a_non_finite_metric_ends_the_summary() {
        let case = crate::case::load("slab").unwrap();
        let runs = case.select_schemes(Some(&["bquick".to_string()])).unwrap();
        let mut r = run_all(&case, &runs, &[30], 24.0, None).unwrap();
        assert!(summarise(&r, &case.kind.phase_names()).is_ok());
        r[0].rows[3].energy_drift = f64::NAN;
        let e = summarise(&r, &case.kind.phase_names()).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("`bquick` at resolution 30") && e.contains("energy_drift_max") && e.contains("NaN"), "{e}");
    }
}
