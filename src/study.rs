//! The study runner: every scheme × resolution of a case, with the time series, output-time
//! norms and snapshots that the convergence, boundedness, conservation and dissipation studies
//! read. Nothing here knows a scheme's internals: it sees [`Transport`] and [`Samples`] only.

use crate::case::{Case, SchemeRun, Substeps};
use crate::metrics::{self, Norms};
use anyhow::{anyhow, bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use schemes::{Samples, Transport};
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
}

/// Sample points at one output time.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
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
    pub wall_s: f64,
    pub pairs: u64,
    pub cell_updates: u64,
    pub samples: usize,
    /// (step, time [s], consistency) for particle schemes.
    pub consistency: Vec<(usize, f64, schemes::Consistency)>,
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
}

/// Output steps: the step nearest each output time (at least 1).
pub fn output_steps(outputs: &[f64], dt: f64) -> Vec<usize> {
    outputs.iter().map(|t| ((t / dt).round() as usize).max(1)).collect()
}

fn snapshot(s: &Samples, exact: Vec<f64>) -> Snapshot {
    Snapshot { x: s.x.to_vec(), y: s.y.to_vec(), z: s.z.to_vec(), t: s.t.to_vec(), exact, phase: s.phase.to_vec() }
}

fn exact_at(case: &Case, s: &Samples, t: f64) -> Vec<f64> {
    (0..s.len()).map(|i| case.kind.exact([s.x[i], s.y[i], s.z[i]], t)).collect()
}

/// Samples within two cells of the case's interface (None when the case has none).
fn near(case: &Case, s: &Samples, dx: f64) -> Option<Vec<bool>> {
    (0..s.len()).map(|i| case.kind.interface_distance([s.x[i], s.y[i], s.z[i]]).map(|d| d < 2.0 * dx)).collect()
}

/// Run one scheme at one resolution.
pub fn run_one(case: &Case, run: &SchemeRun, n: usize, progress: &ProgressBar) -> Result<Run> {
    let file = case.path.display().to_string();
    let problem = case.kind.problem(n, case.n_pc).with_context(|| format!("{file}: resolution {n}"))?;
    let mesh = problem.mesh.clone();
    let dx = mesh.dx(0);
    let dt = case.dt(dx, problem.alpha_max(), case.kind.advective_speed())?;
    let mut scheme: Box<dyn Transport> = schemes::build(&run.scheme, &problem, &run.params)
        .map_err(|e| anyhow!("{file}: table `schemes.{}`: {e}", run.label))?;
    let mut flow = case.kind.flow(&mesh, 0.5 * dt, dt);
    let stable = scheme.stable_dt(&flow);
    let substeps = match run.substeps {
        Substeps::Fixed(k) => k,
        Substeps::Auto { fraction } => ((dt / (fraction * stable)) * (1.0 - 1e-12)).ceil().max(1.0) as usize,
    };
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
    let speed = flow.max_speed();
    let courant = (0..3).map(|a| speed[a] * dt_sub / mesh.dx(a)).sum::<f64>();
    let out_steps = output_steps(&case.time.outputs, dt);
    case.kind.check_second_reference(n, &out_steps).with_context(|| format!("{file}: key `time.outputs`"))?;
    let last = *out_steps.iter().max().unwrap();
    let delta_t = case.kind.delta_t();
    let bounds = problem.bounds;
    let n_phase = problem.materials.len();

    let s0 = scheme.samples();
    let e0 = metrics::energy(&s0);
    let exact0 = exact_at(case, &s0, 0.0);
    let (mn, mx) = metrics::min_max(s0.t);
    let (linf, l2) = metrics::error_pct(&s0, &exact0, delta_t);
    let mut rows = vec![StepRow {
        step: 0,
        time: 0.0,
        t_min: mn,
        t_max: mx,
        energy: e0,
        energy_drift: 0.0,
        overshoot: metrics::overshoot(mn, mx, bounds),
        linf_pct: linf,
        l2_pct: l2,
    }];
    let mut outputs = vec![OutputRow {
        target: 0.0,
        step: 0,
        time: 0.0,
        norms: metrics::norms(&s0, &exact0, delta_t, n_phase, None),
        second: (f64::NAN, f64::NAN),
        snapshot: snapshot(&s0, exact0),
    }];
    let samples = s0.len();
    let mut consistency = Vec::new();
    if let Some(c) = scheme.consistency() {
        consistency.push((0, 0.0, c));
    }
    let every = case.study.consistency_every;
    let every_step = case.kind.reference_every_step();
    let (mut pairs, mut cells) = (0u64, 0u64);
    let start = Instant::now();
    for step in 1..=last {
        let time = step as f64 * dt;
        if !case.kind.steady_flow() {
            flow = case.kind.flow(&mesh, time - 0.5 * dt, dt);
        }
        for _ in 0..substeps {
            scheme.advance(&flow, dt_sub).map_err(|e| {
                anyhow!(
                    "scheme `{}` at {} = {n}, step {step} (t = {time:.6e} s): {e}",
                    run.label,
                    case.kind.resolution_name()
                )
            })?;
            let w = scheme.work();
            pairs += w.pairs;
            cells += w.cell_updates;
        }
        let s = scheme.samples();
        if let Some(i) = s.t.iter().position(|t| !t.is_finite()) {
            bail!(
                "scheme `{}` at {} = {n}: temperature became {} at step {step} (t = {time:.6e} s), sample {i} at \
                 ({:.4}, {:.4}, {:.4}) m",
                run.label,
                case.kind.resolution_name(),
                s.t[i],
                s.x[i],
                s.y[i],
                s.z[i]
            );
        }
        let is_output = out_steps.contains(&step);
        let exact = if every_step || is_output { exact_at(case, &s, time) } else { Vec::new() };
        let (mn, mx) = metrics::min_max(s.t);
        let e = metrics::energy(&s);
        let (linf, l2) = if exact.is_empty() { (f64::NAN, f64::NAN) } else { metrics::error_pct(&s, &exact, delta_t) };
        rows.push(StepRow {
            step,
            time,
            t_min: mn,
            t_max: mx,
            energy: e,
            energy_drift: ((e - e0) / e0).abs(),
            overshoot: metrics::overshoot(mn, mx, bounds),
            linf_pct: linf,
            l2_pct: l2,
        });
        for (k, &os) in out_steps.iter().enumerate() {
            if os == step {
                let second = match case.kind.second_reference(n, step, s.x)? {
                    None => (f64::NAN, f64::NAN),
                    Some(r) => (metrics::error_pct(&s, &r, delta_t).0, {
                        let d = exact.iter().zip(&r).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                        100.0 * d / delta_t
                    }),
                };
                outputs.push(OutputRow {
                    target: case.time.outputs[k],
                    step,
                    time,
                    norms: metrics::norms(&s, &exact, delta_t, n_phase, near(case, &s, dx).as_deref()),
                    second,
                    snapshot: snapshot(&s, exact.clone()),
                });
            }
        }
        if is_output || (every > 0 && step % every == 0) {
            if let Some(c) = scheme.consistency() {
                consistency.push((step, time, c));
            }
        }
        progress.inc(1);
    }
    Ok(Run {
        label: run.label.clone(),
        scheme: run.scheme.clone(),
        formal_order: scheme.formal_order(),
        claims_bounded: scheme.claims_bounded(),
        resolution: n,
        dx,
        dt,
        stable_dt: stable,
        substeps,
        courant,
        steps: last,
        rows,
        outputs,
        wall_s: start.elapsed().as_secs_f64(),
        pairs,
        cell_updates: cells,
        samples,
        consistency,
    })
}

/// The steps a run at resolution `n` will take (for the progress bar).
fn planned_steps(case: &Case, n: usize) -> Result<u64> {
    let problem = case.kind.problem(n, case.n_pc)?;
    let dt = case.dt(problem.mesh.dx(0), problem.alpha_max(), case.kind.advective_speed())?;
    Ok(*output_steps(&case.time.outputs, dt).iter().max().unwrap() as u64)
}

/// Every scheme at every resolution, in a fixed order (scheme-major, coarse to fine). The runs
/// go in parallel; their results do not depend on it (each run's wall time does).
pub fn run_all(case: &Case, runs: &[SchemeRun], resolutions: &[usize]) -> Result<Vec<Run>> {
    crate::case::validate_resolutions(resolutions).map_err(|e| anyhow!("--resolutions: {e}"))?;
    let mut total = 0;
    for &n in resolutions {
        total += planned_steps(case, n).with_context(|| format!("{}: resolution {n}", case.path.display()))?
            * runs.len() as u64;
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template("{msg:24} [{bar:40}] {pos}/{len} steps, {elapsed} elapsed, ~{eta} to go")
            .expect("valid template")
            .progress_chars("=> "),
    );
    // every (scheme, resolution) run is independent: run them side by side (each one's own pair
    // loops share the same thread pool), and collect them in the fixed scheme-major order
    let jobs: Vec<(&SchemeRun, usize)> = runs.iter().flat_map(|r| resolutions.iter().map(move |&n| (r, n))).collect();
    pb.set_message(format!("{} runs", jobs.len()));
    let out: Vec<Result<Run>> = jobs.into_par_iter().map(|(run, n)| run_one(case, run, n, &pb)).collect();
    pb.finish_and_clear();
    // the first failure in that order, whichever finished first
    out.into_iter().collect()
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
            wall_s: r.wall_s,
            ms_per_step: 1e3 * r.wall_s / r.steps.max(1) as f64,
        });
    }
    rows
}
