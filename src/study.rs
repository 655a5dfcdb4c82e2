//! The study runner: every scheme × resolution of a case, with the time series, output-time
//! norms and snapshots that the convergence, boundedness, conservation and dissipation studies
//! read. Nothing here knows a scheme's internals: it sees [`Transport`] and [`Samples`] only.

use crate::case::{Case, SchemeRun};
use crate::cases::{self, FlowRow};
use crate::metrics::{self, Norms};
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use ndarray::Array2;
use rayon::prelude::*;
use schemes::mesh::Flow;
use schemes::{Problem, Samples, Transport};
use std::io::IsTerminal;
use std::time::Instant;

/// One step of one run.
#[derive(Clone, Debug, serde::Serialize)]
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
}

/// Sample points at one output time.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
    /// Heat capacity [J/K].
    pub w: Vec<f64>,
    pub exact: Vec<f64>,
    pub phase: Vec<u8>,
}

/// What a run records at an output time.
#[derive(Clone, Debug)]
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
    pub snapshot: Snapshot,
    /// Temperature on the mesh, averaged over z, `[nx, ny]` [K] (cases with mesh fields).
    pub field: Option<Array2<f64>>,
}

/// One scheme at one resolution.
#[derive(Clone, Debug)]
pub struct Run {
    pub label: String,
    pub scheme: String,
    pub formal_order: f64,
    pub claims_bounded: bool,
    pub resolution: usize,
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
    pub pairs: u64,
    pub cell_updates: u64,
    pub samples: usize,
    /// (step, time [s], consistency) for particle schemes.
    pub consistency: Vec<(usize, f64, schemes::Consistency)>,
    /// The solved flow's diagnostics, step 0 first (empty for a closed-form flow); the same
    /// for every scheme of a resolution.
    pub flow_rows: Vec<FlowRow>,
}

impl Run {
    pub fn final_output(&self) -> &OutputRow {
        self.outputs.last().expect("a run has outputs")
    }
    pub fn energy_drift_max(&self) -> f64 {
        self.rows.iter().map(|r| r.energy_drift).fold(0.0, f64::max)
    }
    pub fn overshoot_max(&self) -> f64 {
        self.rows.iter().map(|r| r.overshoot).fold(0.0, f64::max)
    }
    /// Largest consistency error over the run (NaN for a scheme without particles).
    pub fn consistency_max(&self) -> f64 {
        self.consistency.iter().map(|c| c.2.max).fold(f64::NAN, f64::max)
    }
    /// Largest scaled divergence of the face velocities the scheme was given (NaN for a
    /// closed-form flow).
    pub fn flow_divergence_max(&self) -> f64 {
        self.flow_rows.iter().map(|r| r.flow_divergence).fold(f64::NAN, f64::max)
    }
}

/// Output steps: the step nearest each output time (at least 1).
pub fn output_steps(outputs: &[f64], dt: f64) -> Vec<usize> {
    outputs.iter().map(|t| ((t / dt).round() as usize).max(1)).collect()
}

fn snapshot(s: &Samples, exact: Vec<f64>) -> Snapshot {
    Snapshot {
        x: s.x.to_vec(),
        y: s.y.to_vec(),
        z: s.z.to_vec(),
        t: s.t.to_vec(),
        w: s.w.to_vec(),
        exact,
        phase: s.phase.to_vec(),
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
    e0: f64,
    variance0: f64,
    rows: Vec<StepRow>,
    outputs: Vec<OutputRow>,
    consistency: Vec<(usize, f64, schemes::Consistency)>,
    pairs: u64,
    cells: u64,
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
            e0,
            variance0,
            rows: Vec::new(),
            outputs: Vec::new(),
            consistency: Vec::new(),
            pairs: 0,
            cells: 0,
            wall_s: 0.0,
        };
        r.record(0)?;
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
        }
        self.wall_s += start.elapsed().as_secs_f64();
        self.record(step)?;
        let every = self.case.study.consistency_every;
        if self.out_steps.contains(&step) || (every > 0 && step.is_multiple_of(every)) {
            if let Some(c) = self.scheme.consistency() {
                self.consistency.push((step, time, c));
            }
        }
        Ok(())
    }

    /// The step's row, and the output's norms and snapshot at an output step (and step 0).
    fn record(&mut self, step: usize) -> Result<()> {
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
        let (mn, mx) = metrics::min_max(s.t);
        let e = metrics::energy(&s);
        let (linf, l2) = if exact.is_empty() { (f64::NAN, f64::NAN) } else { metrics::error_pct(&s, &exact, delta_t) };
        let variance = metrics::weighted_variance(s.w, s.t);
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
            mixed_fraction: metrics::mixed_fraction(&s, self.bounds),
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
            (f64::NAN, f64::NAN)
        } else {
            match case.kind.second_reference().map(|r| r.values(self.n, step, s.x)).transpose()? {
                None => (f64::NAN, f64::NAN),
                Some(r) => (metrics::error_pct(&s, &r, delta_t).0, {
                    let d = exact.iter().zip(&r).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                    100.0 * d / delta_t
                }),
            }
        };
        let norms = if referenced {
            let near = if step == 0 { None } else { near(case, &s, self.mesh.dx(0)) };
            metrics::norms(&s, &exact, delta_t, self.n_phase, near.as_deref())
        } else {
            metrics::Norms::unreferenced(variance, self.variance0, self.n_phase)
        };
        let field = case.kind.mesh_fields().then(|| mesh_field(self.scheme.as_ref(), &self.mesh));
        let snap = snapshot(&s, exact);
        for target in targets {
            self.outputs.push(OutputRow {
                target,
                step,
                time,
                norms: norms.clone(),
                second,
                snapshot: snap.clone(),
                field: field.clone(),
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
            pairs: self.pairs,
            cell_updates: self.cells,
            consistency: self.consistency,
            flow_rows,
        }
    }
}

/// Several schemes at one resolution, in lockstep on one flow: each step the flow advances
/// once and every scheme is advanced by the same face velocities (the schemes side by side).
/// Results in the order of `runs`; the first failure in that order.
pub fn run_group(case: &Case, runs: &[&SchemeRun], n: usize, progress: &ProgressBar) -> Result<Vec<Run>> {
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
        progress.inc(runners.len() as u64);
        let elapsed = started.elapsed().as_secs_f64();
        if log_every.is_some_and(|k| step.is_multiple_of(k) || step == last) && elapsed - logged >= 10.0 {
            logged = elapsed;
            let labels: Vec<&str> = runs.iter().map(|r| r.label.as_str()).collect();
            eprintln!(
                "{}: {} = {n}: step {step}/{last} (t = {:.4e} s), {:.1} s elapsed",
                labels.join(", "),
                case.kind.resolution_name(),
                step as f64 * dt,
                elapsed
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

/// Every scheme at every resolution, in a fixed order (scheme-major, coarse to fine). The runs
/// go in parallel; their results do not depend on it (each run's wall time does). For a case
/// that solves its flow, the schemes of a resolution run in lockstep on one solved flow.
pub fn run_all(case: &Case, runs: &[SchemeRun], resolutions: &[usize]) -> Result<Vec<Run>> {
    crate::case::validate_resolutions(resolutions).map_err(|e| anyhow!("--resolutions: {e}"))?;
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
    let jobs: Vec<(Vec<&SchemeRun>, usize)> = if case.kind.solves_flow() {
        resolutions.iter().map(|&n| (runs.iter().collect(), n)).collect()
    } else {
        runs.iter().flat_map(|r| resolutions.iter().map(move |&n| (vec![r], n))).collect()
    };
    pb.set_message(format!("{} runs", runs.len() * resolutions.len()));
    let out: Vec<Result<Vec<Run>>> = jobs.into_par_iter().map(|(group, n)| run_group(case, &group, n, &pb)).collect();
    pb.finish_and_clear();
    // the first failure in that order, whichever finished first
    let mut all: Vec<Run> = out.into_iter().collect::<Result<Vec<Vec<Run>>>>()?.into_iter().flatten().collect();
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

/// One line of the summary: the final-time norms and whole-run extremes of one run.
#[derive(Clone, Debug, serde::Serialize)]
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
    pub courant: f64,
    /// The time reached at the last output, n dt [s].
    pub t_final: f64,
    pub linf_final_pct: f64,
    pub l2_final_pct: f64,
    /// L_inf per phase at the last output [% of delta T], by phase name.
    pub linf_phase_final_pct: Vec<(String, f64)>,
    /// Observed order of L_inf against the next coarser resolution (NaN for the coarsest).
    pub order_linf: f64,
    pub order_l2: f64,
    pub energy_drift_max: f64,
    pub overshoot_max_k: f64,
    pub variance_ratio_final: f64,
    /// Largest consistency error of the particles over the run (NaN without particles).
    pub consistency_max: f64,
    /// L_inf against the second reference at the last output (NaN without one).
    pub linf_second_final_pct: f64,
    /// max |reference - second reference| at the last output [% of delta T].
    pub reference_diff_final_pct: f64,
    /// L_inf near the interface at the last output (NaN where not measured).
    pub linf_interface_final_pct: f64,
    /// Largest scaled divergence of the solved face velocities over the run (NaN for a
    /// closed-form flow).
    pub flow_divergence_max: f64,
    /// Cost: wall time of the run and per case step [s, ms] (these vary from run to run).
    pub wall_s: f64,
    pub ms_per_step: f64,
}

impl SummaryRow {
    /// A metric by its threshold name ([`crate::metrics::SUMMARY_METRICS`]).
    pub fn metric(&self, name: &str) -> Option<f64> {
        Some(match name {
            "linf_final_pct" => self.linf_final_pct,
            "l2_final_pct" => self.l2_final_pct,
            "energy_drift_max" => self.energy_drift_max,
            "overshoot_max_k" => self.overshoot_max_k,
            "order_linf" => self.order_linf,
            "variance_ratio_final" => self.variance_ratio_final,
            "consistency_max" => self.consistency_max,
            "linf_second_final_pct" => self.linf_second_final_pct,
            "linf_interface_final_pct" => self.linf_interface_final_pct,
            "flow_divergence_max" => self.flow_divergence_max,
            _ => return None,
        })
    }
}

/// The summary of every run, with observed orders between successive resolutions.
pub fn summarise(runs: &[Run], phase_names: &[String]) -> Vec<SummaryRow> {
    let mut rows: Vec<SummaryRow> = Vec::new();
    for r in runs {
        let f = r.final_output();
        let prev =
            runs.iter().filter(|q| q.label == r.label && q.resolution < r.resolution).max_by_key(|q| q.resolution);
        let order = |get: fn(&Norms) -> f64| {
            prev.map(|p| metrics::observed_order(get(&p.final_output().norms), get(&f.norms), p.dx, r.dx))
                .unwrap_or(f64::NAN)
        };
        rows.push(SummaryRow {
            scheme: r.label.clone(),
            resolution: r.resolution,
            formal_order: r.formal_order,
            claims_bounded: r.claims_bounded,
            dx: r.dx,
            dt: r.dt,
            steps: r.steps,
            substeps: r.substeps,
            courant: r.courant,
            t_final: f.time,
            linf_final_pct: f.norms.linf_pct,
            l2_final_pct: f.norms.l2_pct,
            linf_phase_final_pct: phase_names.iter().cloned().zip(f.norms.linf_phase_pct.iter().cloned()).collect(),
            order_linf: order(|n| n.linf_pct),
            order_l2: order(|n| n.l2_pct),
            energy_drift_max: r.energy_drift_max(),
            overshoot_max_k: r.overshoot_max(),
            variance_ratio_final: f.norms.variance / f.norms.variance_exact,
            consistency_max: r.consistency_max(),
            linf_second_final_pct: f.second.0,
            reference_diff_final_pct: f.second.1,
            linf_interface_final_pct: f.norms.linf_interface_pct,
            flow_divergence_max: r.flow_divergence_max(),
            wall_s: r.wall_s,
            ms_per_step: 1e3 * r.wall_s / r.steps.max(1) as f64,
        });
    }
    rows
}
