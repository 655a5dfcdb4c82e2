//! Flow benchmarks: the two-phase flow solver verified on its own, without a scalar.
//!
//! A benchmark file lives in `studies/flow/` (`studies/flow/hysing.toml`); `study NAME` runs it
//! and writes `runs/NAME/` (or `--out`: a series CSV per resolution, `summary.csv`, `summary.json`,
//! figures), `check NAME` compares the summary with the file's `[[threshold]]` entries, and
//! `check --all` includes every benchmark. A metric that is missing or not a number fails its
//! threshold.
//!
//! # The Hysing rising bubble (`kind = "hysing"`)
//!
//! Hysing et al. 2009, "Quantitative benchmark computations of two-dimensional bubble
//! dynamics", Int. J. Numer. Meth. Fluids 60, 1259–1288: a bubble of radius 0.25 at (0.5, 0.5)
//! in a 1 x 2 box, no-slip walls at the bottom and top, free-slip sides, rising from rest. Its
//! quantities (Sec. 4): the centroid height `y_c`, the rise velocity `v_c` (the bubble's mean
//! vertical velocity) and the circularity `2 sqrt(pi A) / P`, against time; the file holds the
//! reference values of the benchmark's TP2D code. Resolutions are cells per unit length
//! (`h = 1 / N`).

use crate::cases::keys::{Key, KeyTable};
use crate::check::Measure;
use crate::checkpoint::{self, Checkpoints, RunState};
use crate::hot_bubble::{HeatTable, Lockstep};
use crate::report::{self, plot, vtk};
use anyhow::{anyhow, bail, Context, Result};
use schemes::flow::two_phase::curvature::CurvatureCells;
use schemes::flow::two_phase::diagnostics::{
    cell_velocity, centroid, circularity_2d, contour_circularity_2d, extents, mean_velocity, volume,
};
use schemes::flow::two_phase::particle_phase::ParticlePhaseOptions;
use schemes::flow::two_phase::shapes::ball_fraction;
use schemes::flow::two_phase::solver::{Fluid, Phase, StepTimes, TwoPhase, TwoPhaseParams};
use schemes::flow::two_phase::step::scheme_step;
use schemes::flow::two_phase::{Boundary, Grid};
use schemes::mesh::PhaseStep;
use schemes::particles::Interpolation;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The folder of the benchmark files.
pub fn dir() -> PathBuf {
    crate::case::studies_dir().join("flow")
}

/// The benchmark file of `spec` (`NAME`, `PATH`, either with `:VARIANT`), if the case file that
/// [`crate::case::locate`] finds for it is a flow benchmark's (its `case.kind` one of [`KINDS`]).
pub fn find(spec: &str) -> Option<(PathBuf, Option<String>)> {
    let (name, variant) = crate::case::split_spec(spec);
    let path = crate::case::locate(name).ok()?;
    is_flow_file(&path).then(|| (path, variant.map(str::to_string)))
}

/// Whether `p` is a TOML file whose `case.kind` is a flow benchmark's.
fn is_flow_file(p: &Path) -> bool {
    std::fs::read_to_string(p)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .and_then(|t| t.get("case").and_then(|c| c.get("kind")).and_then(|k| k.as_str()).map(str::to_string))
        .is_some_and(|k| KINDS.contains(&k.as_str()))
}

/// Every benchmark and variant: (shown name, spec).
pub fn specs() -> Result<Vec<String>> {
    let d = dir();
    if !d.is_dir() {
        return Ok(Vec::new());
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(&d)
        .with_context(|| format!("cannot read {}", d.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .collect();
    let beside = crate::case::studies_dir();
    if let Ok(rd) = std::fs::read_dir(&beside) {
        files.extend(
            rd.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml") && is_flow_file(p)),
        );
    }
    files.sort_by_key(|p| p.file_stem().map(|s| s.to_os_string()));
    let mut out = Vec::new();
    for p in files {
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        out.push(stem.clone());
        let text = std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
        let t: toml::Table = text.parse().map_err(|e| anyhow!("{}: {e}", p.display()))?;
        if let Some(v) = t.get("variants").and_then(|v| v.as_table()) {
            out.extend(v.keys().map(|k| format!("{stem}:{k}")));
        }
    }
    Ok(out)
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseTable {
    kind: String,
    description: String,
}

/// `[flow]`: the physical set-up, SI units. Gravity points down the last axis (y in 2D, z
/// in 3D); the bubble is fluid 1.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FlowTable {
    /// Box [m], one length per axis (2 or 3).
    size: Vec<f64>,
    /// Boundary per axis: `periodic`, `free-slip` or `no-slip`.
    boundaries: Vec<String>,
    /// Bubble centre [m] and radius [m].
    centre: Vec<f64>,
    radius: f64,
    /// The length that `N` cells resolve (`h = length / N`) [m].
    length: f64,
    /// Bubble (inner) and surrounding (outer) fluid: density [kg/m^3], viscosity [Pa s].
    rho_inner: f64,
    rho_outer: f64,
    mu_inner: f64,
    mu_outer: f64,
    /// Surface tension [N/m], gravity [m/s^2].
    sigma: f64,
    gravity: f64,
    /// End time [s].
    t_end: f64,
    /// Courant number and largest step [s].
    cfl: f64,
    dt_max: f64,
    /// The velocity maximum is searched in this window [s].
    velocity_window: [f64; 2],
    /// The terminal rise velocity is the mean over this window [s].
    terminal_window: Option<[f64; 2]>,
    /// Times of the shape figures [s] (default: `t_end`).
    snapshot_times: Option<Vec<f64>>,
    /// Pressure solve: largest `|D u| dt` accepted (default 1e-10).
    divergence_tol: Option<f64>,
    /// Viscous solve: largest velocity residual accepted [m/s] (default 1e-10).
    viscous_tol: Option<f64>,
    /// The uncut cells that get a curvature (default `neighbours`).
    curvature_cells: Option<CurvatureCells>,
    /// The capillary step limit's factor over Brackbill's (default 1), in `(0, 2]`.
    capillary_factor: Option<f64>,
    /// What carries the phase: `vof` (default) or `particles`.
    phase: Option<PhaseKind>,
    /// With `phase = "particles"`: particles per cell along each axis (default 2).
    particles_per_axis: Option<usize>,
    /// With `phase = "particles"`: how the particles read the face velocities (default `trilinear`).
    particle_interpolation: Option<ParticleInterpolation>,
    /// With `phase = "particles"`: the curvature colour's smoothing length in cells (default 3).
    particle_curvature_smoothing: Option<f64>,
    /// Grid sequencing [s]: each resolution `N` (even) runs on the grid of `N / 2` from rest to
    /// this time, is refined by 2 (`two_phase::refine`) and runs on to `t_end` on its own grid.
    /// The series then holds both parts; the wall time per step, its breakdown and the
    /// cell-updates per second are the fine grid's.
    refine_at: Option<f64>,
}

/// What carries the phase (`flow.phase`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
enum PhaseKind {
    #[default]
    Vof,
    Particles,
}

/// How the phase's particles read the face velocities (`flow.particle_interpolation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
enum ParticleInterpolation {
    #[default]
    Trilinear,
    RaviartThomas,
    Solenoidal,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyTable {
    resolutions: Vec<usize>,
    /// The variant whose study is the fingerprint of this one's ([`crate::fingerprint`]).
    short: Option<String>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    case: CaseTable,
    flow: FlowTable,
    study: StudyTable,
    /// Reference values of the metrics (by metric name).
    reference: BTreeMap<String, f64>,
    #[serde(default)]
    threshold: Vec<crate::check::Threshold>,
    #[serde(default)]
    variants: toml::Table,
    /// The temperature every scheme carries (`kind = "hot-bubble"` only).
    heat: Option<HeatTable>,
}

/// A loaded benchmark.
pub struct Benchmark {
    /// `hysing` or `hysing-case2` (the report folder's name).
    pub name: String,
    pub path: PathBuf,
    flow: FlowTable,
    pub resolutions: Vec<usize>,
    reference: BTreeMap<String, f64>,
    /// Its `[[threshold]]` entries, one bound per resolution each holds at.
    pub thresholds: Vec<crate::check::Bound>,
    description: String,
    kind: String,
    /// The hot bubble's temperature problem.
    pub heat: Option<HeatTable>,
    /// The `--param` overrides it was loaded with.
    pub overrides: Vec<String>,
    /// Its `study.short` variant.
    pub short: Option<String>,
}

/// The least resolution of a benchmark whose resolution counts cells per `length` [m], with a
/// bubble or drop of `radius` [m]: 4 cells per radius (below it the interface's curvature
/// cannot be estimated from its neighbourhood).
fn min_resolution(length: f64, radius: f64) -> usize {
    crate::cases::cells_for(4.0, length, radius)
}

impl Benchmark {
    /// Refuse resolutions that cannot mean anything: none, zero, one given twice, fewer than 4
    /// cells per radius, or a box that is not a whole number of cells.
    pub fn check_resolutions(&self, r: &[usize]) -> Result<()> {
        crate::case::validate_resolutions(r).map_err(|e| anyhow!("--resolutions: {e}"))?;
        let least = min_resolution(self.flow.length, self.flow.radius);
        if let Some(n) = r.iter().find(|&&n| n < least) {
            bail!(
                "--resolutions: {n} is below this benchmark's least, {least} (4 cells per bubble radius; {})",
                self.path.display()
            );
        }
        if self.flow.refine_at.is_some() {
            if let Some(n) = r.iter().find(|&&n| n % 2 != 0 || n / 2 < least) {
                bail!(
                    "--resolutions: {n}: `flow.refine_at` starts the run on N / 2, so N must be even and N / 2 at \
                     least {least} ({})",
                    self.path.display()
                );
            }
        }
        for n in r {
            for (a, l) in self.flow.size.iter().enumerate() {
                let cells = l / self.flow.length * *n as f64;
                if (cells - cells.round()).abs() > 1e-9 {
                    bail!(
                        "--resolutions: {n}: flow.size[{a}] = {l} is not a whole number of cells ({})",
                        self.path.display()
                    );
                }
            }
        }
        Ok(())
    }
}

/// The benchmark kinds: a bubble rising between walls (Hysing), one rising in a periodic box,
/// a drop at rest (no gravity),
/// and the hot bubble that every scheme's temperature rides on ([`crate::hot_bubble`]).
pub const KINDS: &[&str] = &["hysing", "bubble-rise", "static-drop", "hot-bubble"];

/// Metrics every run reports, with what they mean.
pub const METRICS: &[(&str, &str)] = &[
    ("centroid_final", "bubble centroid height at t_end [m]"),
    ("rise_velocity_max", "largest rise velocity in the velocity window [m/s]"),
    ("rise_velocity_max_time", "its time [s]"),
    ("circularity_min", "least circularity over the run (2D)"),
    ("circularity_min_time", "its time [s] (2D)"),
    ("rise_velocity_terminal", "mean rise velocity over the terminal window [m/s]"),
    ("rise_velocity_terminal_drift", "(mean over the window's second half - first half) / terminal velocity"),
    ("aspect_final", "bubble width / height at t_end"),
    ("seconds_per_step", "wall time per step [s]"),
    ("capillary_number_max", "largest max|u| mu_inner / sigma over the run (spurious currents)"),
    ("capillary_number_final", "max|u| mu_inner / sigma at t_end"),
    (
        "pressure_jump",
        "mean p inside r < R/2 less outside r > 3R/2 about the centroid, over sigma (d - 1) / R, at t_end",
    ),
    ("centroid_drift", "distance the centroid moved by t_end, over R"),
    ("volume_drift_max", "largest |V - V0| / V0 over every step"),
    ("divergence_max", "largest |D u| dt after a projection"),
    ("pressure_iterations_mean", "mean CG iterations of the pressure solve"),
    ("viscous_iterations_mean", "mean CG iterations of the viscous solve"),
    ("steps", "time steps"),
    ("refined_at_step", "with `flow.refine_at`: the last step on the grid of N / 2"),
    (
        "colour_voids",
        "with flow.phase = \"particles\": cell-steps whose centre no particle's support reached (given the curvature's colour)",
    ),
    ("wall_s", "wall time of the run [s]"),
    ("cells_per_s", "cell-updates per second of wall time"),
];

impl Benchmark {
    /// Load `path`, with its `[variants.VARIANT]` table applied ([`crate::variant`]).
    pub fn load(path: &Path, variant: Option<&str>) -> Result<Benchmark> {
        Self::load_with(path, variant, &[])
    }

    /// Load `path` with its variant, then each `--param KEY=VALUE` set over it (`KEY` a dotted
    /// path of the file's tables, `flow.sigma` or `heat.schemes.elpmp.c_n`; `VALUE` as TOML
    /// writes it). The study records them, and `check` refuses its summary.
    pub fn load_with(path: &Path, variant: Option<&str>, params: &[String]) -> Result<Benchmark> {
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
        let mut table: toml::Table = text.parse().map_err(|e| anyhow!("{}: {e}", path.display()))?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let name = match variant {
            Some(v) => {
                // the file's variants stay known to the variant (`study.short` names one)
                let variants = table.get("variants").cloned();
                table = crate::variant::apply(path, table, v)?;
                table.extend(variants.map(|t| ("variants".to_string(), t)));
                format!("{stem}-{v}")
            }
            None => stem,
        };
        crate::variant::set_params(path, &mut table, params)?;
        let file: File = table.try_into().map_err(|e| {
            let with = if params.is_empty() { String::new() } else { format!(" (with --param {})", params.join(" ")) };
            anyhow!("{}{with}: {e}", path.display())
        })?;
        let _ = &file.variants;
        if !KINDS.contains(&file.case.kind.as_str()) {
            bail!(
                "{}: key `case.kind` = `{}`: the flow benchmarks know {}",
                path.display(),
                file.case.kind,
                KINDS.join(", ")
            );
        }
        let f = &file.flow;
        let d = f.size.len();
        if !(d == 2 || d == 3) || f.boundaries.len() != d || f.centre.len() != d {
            bail!(
                "{}: keys `flow.size`, `flow.boundaries` and `flow.centre` need one entry per axis (2 or 3)",
                path.display()
            );
        }
        for (a, b) in f.boundaries.iter().enumerate() {
            if boundary(b).is_none() {
                bail!("{}: key `flow.boundaries[{a}]` = `{b}`: one of periodic, free-slip, no-slip", path.display());
            }
        }
        let positive = [
            ("flow.radius", f.radius),
            ("flow.rho_inner", f.rho_inner),
            ("flow.rho_outer", f.rho_outer),
            ("flow.t_end", f.t_end),
            ("flow.cfl", f.cfl),
            ("flow.dt_max", f.dt_max),
            ("flow.length", f.length),
        ];
        for (key, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                bail!("{}: key `{key}` must be a positive number, got {v}", path.display());
            }
        }
        for (key, v) in [
            ("flow.mu_inner", f.mu_inner),
            ("flow.mu_outer", f.mu_outer),
            ("flow.sigma", f.sigma),
            ("flow.gravity", f.gravity),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{}: key `{key}` must be a number >= 0, got {v}", path.display());
            }
        }
        if f.phase != Some(PhaseKind::Particles) {
            for (key, given) in [
                ("particles_per_axis", f.particles_per_axis.is_some()),
                ("particle_interpolation", f.particle_interpolation.is_some()),
                ("particle_curvature_smoothing", f.particle_curvature_smoothing.is_some()),
            ] {
                if given {
                    bail!("{}: key `flow.{key}` needs flow.phase = \"particles\"; remove it", path.display());
                }
            }
        }
        if let Some(s) = f.particles_per_axis {
            if !(1..=4).contains(&s) {
                bail!("{}: key `flow.particles_per_axis` must be 1 to 4, got {s}", path.display());
            }
        }
        if let Some(k) = f.particle_curvature_smoothing {
            if !(k.is_finite() && (1.0..=4.0).contains(&k)) {
                bail!("{}: key `flow.particle_curvature_smoothing` must be in [1, 4] cells, got {k}", path.display());
            }
        }
        if f.phase == Some(PhaseKind::Particles) && file.heat.is_some() {
            bail!(
                "{}: key `flow.phase`: the hot bubble runs on the VOF only (its finite volumes replay the VOF's \
                 sweeps); remove it",
                path.display()
            );
        }
        if f.phase == Some(PhaseKind::Particles) && f.refine_at.is_some() {
            bail!("{}: key `flow.refine_at`: a particle phase cannot be refined; remove it", path.display());
        }
        if let Some(c) = f.capillary_factor {
            if !(c > 0.0 && c <= 2.0) {
                bail!("{}: key `flow.capillary_factor` must be in (0, 2], got {c}", path.display());
            }
        }
        let least = min_resolution(f.length, f.radius);
        crate::case::validate_resolutions(&file.study.resolutions)
            .map_err(|e| anyhow!("{}: key `study.resolutions`: {e}", path.display()))?;
        if let Some(n) = file.study.resolutions.iter().find(|&&n| n < least) {
            bail!(
                "{}: key `study.resolutions`: {n} is below the least, {least} (4 cells per bubble radius)",
                path.display()
            );
        }
        for (a, l) in f.size.iter().enumerate() {
            if !(l.is_finite() && *l > 0.0) {
                bail!("{}: key `flow.size[{a}]` must be a positive number, got {l}", path.display());
            }
        }
        for n in &file.study.resolutions {
            for (a, l) in f.size.iter().enumerate() {
                let cells = l / f.length * *n as f64;
                if (cells - cells.round()).abs() > 1e-9 {
                    bail!("{}: resolution {n}: flow.size[{a}] = {l} is not a whole number of cells", path.display());
                }
            }
        }
        if let Some(tr) = f.refine_at {
            if !(tr.is_finite() && tr > 0.0 && tr < f.t_end) {
                bail!(
                    "{}: key `flow.refine_at` = {tr}: needs 0 < refine_at < flow.t_end = {}",
                    path.display(),
                    f.t_end
                );
            }
            if file.heat.is_some() {
                bail!(
                    "{}: key `flow.refine_at`: the hot bubble's schemes cannot be refined; remove it",
                    path.display()
                );
            }
            if let Some(n) = file.study.resolutions.iter().find(|&&n| n % 2 != 0 || n / 2 < least) {
                bail!(
                    "{}: key `flow.refine_at`: resolution {n} must be even and N / 2 at least the least, {least} \
                     (the run starts on N / 2)",
                    path.display()
                );
            }
            for n in &file.study.resolutions {
                for (a, l) in f.size.iter().enumerate() {
                    let cells = l / f.length * (*n / 2) as f64;
                    if (cells - cells.round()).abs() > 1e-9 {
                        bail!(
                            "{}: key `flow.refine_at`: resolution {}: flow.size[{a}] = {l} is not a whole number of cells",
                            path.display(),
                            n / 2
                        );
                    }
                }
            }
        }
        match (&file.heat, file.case.kind == "hot-bubble") {
            (Some(h), true) => {
                crate::hot_bubble::validate(h, &path.display().to_string())?;
                if d != 3 {
                    bail!("{}: the hot bubble is three-dimensional: `flow.size` needs 3 entries", path.display());
                }
            }
            (None, true) => bail!("{}: `kind = \"hot-bubble\"` needs a `[heat]` table", path.display()),
            (Some(_), false) => bail!("{}: a `[heat]` table belongs to `kind = \"hot-bubble\"` only", path.display()),
            (None, false) => {}
        }
        for k in file.reference.keys() {
            if !METRICS.iter().any(|(m, _)| m == k) {
                bail!("{}: key `reference.{k}` is not a metric ({})", path.display(), metric_names());
            }
        }
        let mut labels = vec![SOLVER];
        labels.extend(file.heat.iter().flat_map(|h| h.run.iter().map(String::as_str)));
        let resolve = |scheme: &str, metric: &str| -> std::result::Result<Measure, String> {
            if scheme != SOLVER {
                let h = file.heat.as_ref().expect("a label besides the solver's is a heat.run scheme");
                return crate::hot_bubble::metric_doc(h, metric)
                    .map(|doc| Measure::Named { name: metric.to_string(), doc })
                    .ok_or_else(|| {
                        format!(
                            "`{metric}` is not a metric of a scheme's temperature ({})",
                            crate::hot_bubble::metric_names(h)
                        )
                    });
            }
            let known = || format!("{} and each with `_err_pct` where [reference] has it", metric_names());
            let base = metric.strip_suffix("_err_pct");
            let doc = match base {
                Some(b) if !file.reference.contains_key(b) => return Err(format!("`{b}` has no `[reference]` value")),
                Some(b) => metric_doc(b).map(|d| format!("{d}, relative to the [reference] value [%]")),
                None => metric_doc(metric).map(str::to_string),
            };
            doc.map(|doc| Measure::Named { name: metric.to_string(), doc })
                .ok_or_else(|| format!("unknown metric `{metric}` of scheme `{SOLVER}`; known: {}", known()))
        };
        if let Some(v) = &file.study.short {
            if !file.variants.contains_key(v) {
                bail!(
                    "{}: key `study.short` = `{v}` is not a variant of the file (variants: {})",
                    path.display(),
                    file.variants.keys().cloned().collect::<Vec<_>>().join(", ")
                );
            }
        }
        let thresholds = crate::check::expand(
            &path.display().to_string(),
            &file.threshold,
            &labels,
            &file.study.resolutions,
            &resolve,
        )?;
        Ok(Benchmark {
            name,
            path: path.to_path_buf(),
            flow: file.flow,
            resolutions: file.study.resolutions,
            reference: file.reference,
            thresholds,
            description: file.case.description,
            kind: file.case.kind,
            heat: file.heat,
            overrides: params.to_vec(),
            short: file.study.short,
        })
    }

    /// Run only the hot bubble's schemes `labels` (of `heat.schemes`), in that order; its
    /// thresholds on the others stay, failing as not run. A benchmark without `[heat]` runs the
    /// solver alone: only `flow` is accepted.
    pub fn select_schemes(&mut self, labels: &[String]) -> Result<()> {
        if labels.is_empty() {
            bail!("--schemes: name at least one scheme");
        }
        let Some(h) = self.heat.as_mut() else {
            if labels.iter().all(|l| l == SOLVER) {
                return Ok(());
            }
            bail!(
                "--schemes {}: {} runs the two-phase solver alone (scheme `{SOLVER}`); only the hot bubble carries schemes",
                labels.join(","),
                self.path.display()
            );
        };
        let mut run = Vec::new();
        for l in labels.iter().filter(|l| *l != SOLVER) {
            if !h.schemes.contains_key(l) {
                bail!(
                    "--schemes {l}: not a scheme of {} (heat.schemes: {})",
                    self.path.display(),
                    h.schemes.keys().cloned().collect::<Vec<_>>().join(", ")
                );
            }
            if run.contains(l) {
                bail!("--schemes: `{l}` is named twice");
            }
            run.push(l.clone());
        }
        if run.is_empty() {
            bail!(
                "--schemes: name at least one of heat.schemes ({})",
                h.schemes.keys().cloned().collect::<Vec<_>>().join(", ")
            );
        }
        h.run = run;
        Ok(())
    }

    /// The summary's scheme labels: the solver's, then the hot bubble's schemes.
    pub fn labels(&self) -> Vec<&str> {
        std::iter::once(SOLVER).chain(self.heat.iter().flat_map(|h| h.run.iter().map(String::as_str))).collect()
    }

    /// The study its checkpoints belong to ([`crate::checkpoint`]) at `resolutions`, with VTK
    /// files or not.
    pub fn checkpoint_study(&self, resolutions: &[usize], vtk: bool) -> Result<checkpoint::Study> {
        let case_text =
            std::fs::read_to_string(&self.path).with_context(|| format!("cannot read {}", self.path.display()))?;
        Ok(checkpoint::Study {
            binary: crate::build::identity()?,
            case: self.name.clone(),
            case_text,
            overrides: self.overrides.clone(),
            schemes: self.labels().into_iter().map(String::from).collect(),
            resolutions: resolutions.to_vec(),
            vtk,
        })
    }
}

fn boundary(name: &str) -> Option<Boundary> {
    match name {
        "periodic" => Some(Boundary::Periodic),
        "free-slip" => Some(Boundary::FreeSlip),
        "no-slip" => Some(Boundary::NoSlip),
        _ => None,
    }
}

fn metric_names() -> String {
    METRICS.iter().map(|(m, _)| *m).collect::<Vec<_>>().join(", ")
}

/// What the solver's metric `name` means, if it is one.
fn metric_doc(name: &str) -> Option<&'static str> {
    METRICS.iter().find(|(m, _)| *m == name).map(|(_, d)| *d)
}

/// The scheme label of the two-phase solver's own metrics in a summary and a `[[threshold]]`
/// (beside the hot bubble's schemes, whose temperatures ride on it).
pub const SOLVER: &str = "flow";

/// One row of a run's series.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Row {
    step: usize,
    time: f64,
    dt: f64,
    centroid: f64,
    rise_velocity: f64,
    /// Circularity (2D) or width / height (3D).
    shape: f64,
    volume_change: f64,
    /// Largest cell-centre speed [m/s].
    speed_max: f64,
    divergence: f64,
    pressure_iterations: usize,
    viscous_iterations: usize,
}

/// What the time loop of [`run_one`] carries from one step to the next besides the solver and
/// the schemes; a checkpoint keeps it ([`crate::checkpoint`]).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Progress {
    rows: Vec<Row>,
    /// The fraction field at the snapshot times: (time, its grid, f).
    snapshots: Vec<(f64, Grid, Vec<f64>)>,
    /// Snapshot times [s] not yet reached, the next first.
    snap_at: Vec<f64>,
    /// The time of the grid sequencing's refinement [s] while not yet reached.
    refine_at: Option<f64>,
    /// The last step on the grid of N / 2.
    refined_at_step: Option<usize>,
    /// With the particle phase: the cell-steps whose colour came from the curvature's
    /// (`StepReport::voids` summed).
    #[serde(default)]
    voids: usize,
    /// The time of the next progress line [s].
    next_line: f64,
    /// Step times and wall time [s] of the run's own grid, and the run's wall time, before the
    /// process that goes on from a checkpoint.
    times: StepTimes,
    wall_s: f64,
    run_wall_s: f64,
    /// The initial volume of fluid 1 [m^3 or m^2].
    v0: f64,
}

/// One resolution's run.
struct RunOut {
    n: usize,
    rows: Vec<Row>,
    grid: Grid,
    /// The fraction field at the snapshot times: (time, its grid, f).
    snapshots: Vec<(f64, Grid, Vec<f64>)>,
    times: StepTimes,
    wall: f64,
    /// The solver's metrics (the summary row of scheme [`SOLVER`]).
    metrics: BTreeMap<String, f64>,
    /// Each scheme's metrics (the hot bubble), by label in the order of `heat.run`.
    scheme_metrics: Vec<(String, BTreeMap<String, f64>)>,
    /// The schemes' temperatures (the hot bubble).
    heat: Option<Lockstep>,
}

impl RunOut {
    /// The run's rows of the summary: the solver's, then each scheme's.
    fn summary_rows(&self) -> impl Iterator<Item = (&str, &BTreeMap<String, f64>)> {
        std::iter::once((SOLVER, &self.metrics)).chain(self.scheme_metrics.iter().map(|(l, m)| (l.as_str(), m)))
    }
}

/// A flow study's summary: (resolution, scheme label, its metrics) for every row.
pub type Summary = Vec<(usize, String, BTreeMap<String, f64>)>;

/// The maximum (or minimum) of `y(t)` over rows in `[t0, t1]`, refined by the parabola through
/// the extreme sample and its neighbours when both lie in the window too (an extreme at the
/// window's edge is the sample itself: no sample outside the window is used): (value, time).
fn extremum(rows: &[Row], y: impl Fn(&Row) -> f64, window: [f64; 2], max: bool) -> (f64, f64) {
    let s = if max { 1.0 } else { -1.0 };
    let idx: Vec<usize> = (0..rows.len()).filter(|&i| rows[i].time >= window[0] && rows[i].time <= window[1]).collect();
    let Some(&k) = idx.iter().max_by(|&&a, &&b| (s * y(&rows[a])).total_cmp(&(s * y(&rows[b])))) else {
        return (f64::NAN, f64::NAN);
    };
    let inside = |i: usize| rows[i].time >= window[0] && rows[i].time <= window[1];
    if k == 0 || k + 1 >= rows.len() || !inside(k - 1) || !inside(k + 1) {
        return (y(&rows[k]), rows[k].time);
    }
    let (t0, t1, t2) = (rows[k - 1].time, rows[k].time, rows[k + 1].time);
    let (y0, y1, y2) = (y(&rows[k - 1]), y(&rows[k]), y(&rows[k + 1]));
    // Lagrange parabola through the three samples; its vertex
    let d0 = (y1 - y0) / (t1 - t0);
    let d1 = (y2 - y1) / (t2 - t1);
    let a = (d1 - d0) / (t2 - t0);
    if a == 0.0 || !a.is_finite() {
        return (y1, t1);
    }
    let tv = 0.5 * (t0 + t1) - d0 / (2.0 * a);
    if tv < t0 || tv > t2 {
        return (y1, t1);
    }
    let yv = y1 + d0 * (tv - t1) + a * (tv - t0) * (tv - t1);
    (yv, tv)
}

fn run_one(b: &Benchmark, n: usize, vtk: bool, keep: Option<&Checkpoints>) -> Result<RunOut> {
    let f = &b.flow;
    let d = f.size.len();
    let up = d - 1;
    let mut bc = [Boundary::Periodic; 3];
    for (kind, name) in bc.iter_mut().zip(&f.boundaries) {
        *kind = boundary(name).expect("checked by load");
    }
    let grid_at = |n: usize| {
        let h = f.length / n as f64;
        let mut cells = [1usize; 3];
        for (c, l) in cells.iter_mut().zip(&f.size) {
            *c = (l / h).round() as usize;
        }
        Grid::new(cells, h, bc).map_err(|e| anyhow!("{}: resolution {n}: {e}", b.path.display()))
    };
    // grid sequencing: the start on the grid of n / 2, refined at `refine_at`
    let refine_at = f.refine_at;
    let grid = grid_at(if refine_at.is_some() { n / 2 } else { n })?;
    let mut g3 = [0.0; 3];
    g3[up] = -f.gravity;
    let mut c3 = [0.0; 3];
    c3[..d].copy_from_slice(&f.centre);
    // a smoothed colour has no PLIC segments to measure: its contour at 1/2 instead
    let particle_phase = f.phase == Some(PhaseKind::Particles);
    let shape_of = |grid: &Grid, fr: &[f64]| {
        if d == 2 && particle_phase {
            contour_circularity_2d(grid, fr)
        } else if d == 2 {
            circularity_2d(grid, fr)
        } else {
            let (hg, w) = extents(grid, fr, up);
            w / hg
        }
    };
    let rise = |grid: &Grid, fr: &[f64], u: &[Vec<f64>; 3]| {
        let v = mean_velocity(grid, fr, u, true)[up];
        if bc[up] == Boundary::Periodic {
            v - mean_velocity(grid, fr, u, false)[up]
        } else {
            v
        }
    };
    let params = TwoPhaseParams {
        inner: Fluid { rho: f.rho_inner, mu: f.mu_inner },
        outer: Fluid { rho: f.rho_outer, mu: f.mu_outer },
        sigma: f.sigma,
        gravity: g3,
        cfl: f.cfl,
        dt_max: f.dt_max,
        divergence_tol: f.divergence_tol.unwrap_or(1e-10),
        viscous_tol: f.viscous_tol.unwrap_or(1e-10),
        curvature_cells: f.curvature_cells.unwrap_or_default(),
        capillary_factor: f.capillary_factor.unwrap_or(1.0),
        phase: match f.phase.unwrap_or_default() {
            PhaseKind::Vof => Phase::Vof,
            PhaseKind::Particles => Phase::Particles(ParticlePhaseOptions {
                per_axis: f.particles_per_axis.unwrap_or(2),
                interpolation: match f.particle_interpolation.unwrap_or_default() {
                    ParticleInterpolation::Trilinear => Interpolation::Trilinear,
                    ParticleInterpolation::RaviartThomas => Interpolation::RaviartThomas,
                    ParticleInterpolation::Solenoidal => Interpolation::Solenoidal,
                },
                curvature_smoothing: f.particle_curvature_smoothing.unwrap_or(3.0),
                ..Default::default()
            }),
        },
    };
    let frac = ball_fraction(&grid, c3, f.radius, true);
    let mut solver =
        TwoPhase::new(&grid, params.clone(), frac).map_err(|e| anyhow!("{}: resolution {n}: {e}", b.path.display()))?;
    let v0 = volume(&grid, solver.fraction());
    let rows = vec![Row {
        step: 0,
        time: 0.0,
        dt: 0.0,
        centroid: centroid(&grid, solver.fraction())[up],
        rise_velocity: 0.0,
        shape: shape_of(&grid, solver.fraction()),
        volume_change: 0.0,
        speed_max: 0.0,
        divergence: 0.0,
        pressure_iterations: 0,
        viscous_iterations: 0,
    }];
    let mut heat = match &b.heat {
        Some(h) => Some(Lockstep::new(
            h,
            &grid,
            solver.fraction(),
            (c3, f.radius),
            (f.rho_inner, f.rho_outer),
            vtk,
            &format!("{}: resolution {n}", b.path.display()),
        )?),
        None => None,
    };
    let mut snap_at: Vec<f64> = f.snapshot_times.clone().unwrap_or_else(|| vec![f.t_end]);
    if let Some(h) = &heat {
        if let Some(late) = h.output_times().iter().find(|&&t| t > f.t_end) {
            bail!("{}: key `heat.outputs`: t = {late:.6} s lies after `flow.t_end` = {} s", b.path.display(), f.t_end);
        }
        snap_at.extend(h.output_times());
    }
    snap_at.sort_by(f64::total_cmp);
    snap_at.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-300));
    let mut snapshots = Vec::new();
    if snap_at.first() == Some(&0.0) {
        snapshots.push((0.0, grid.clone(), solver.fraction().to_vec()));
        snap_at.remove(0);
    }
    let mut pr = Progress {
        rows,
        snapshots,
        snap_at,
        refine_at,
        refined_at_step: None,
        voids: 0,
        next_line: 0.1 * f.t_end,
        times: StepTimes::default(),
        wall_s: 0.0,
        run_wall_s: 0.0,
        v0,
    };
    // an interrupted run of this study goes on from its checkpoint
    let kept = match keep {
        Some(k) => k.take(n)?,
        None => None,
    };
    if let Some(state) = kept {
        (solver, pr) = state.restore(params, heat.as_mut(), &keep.expect("taken from it").path(n))?;
        if solver.time() < f.t_end * (1.0 - 1e-12) {
            eprintln!(
                "{}: resolution {n}: resumed at step {} (t = {:.4e} s) from an interrupted run",
                b.name,
                solver.steps(),
                solver.time()
            );
        } else {
            eprintln!("{}: resolution {n}: taken from an interrupted run ({} steps)", b.name, solver.steps());
        }
    }
    let mut start = std::time::Instant::now();
    let mut run_start = start;
    let mut kept_at = start;
    // a checkpoint that cannot be written is said once and the run goes on without checkpoints
    let mut keep = keep;
    let mut stepped = false;
    // without a terminal the bar hides itself: a line at every tenth of the run instead
    let lines = !std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = indicatif::ProgressBar::new(((f.t_end / solver.stable_dt()).ceil() as u64).max(1));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:24} [{bar:40}] {pos}/{len} steps (estimated), {elapsed} elapsed")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} h=1/{n}", b.name));
    while solver.time() < f.t_end * (1.0 - 1e-12) {
        let target =
            pr.snap_at.first().copied().unwrap_or(f.t_end).min(f.t_end).min(pr.refine_at.unwrap_or(f64::INFINITY));
        let remaining = target - solver.time();
        let mut dt = solver.stable_dt();
        if dt >= remaining {
            dt = remaining;
        } else if dt > 0.5 * remaining {
            dt = 0.5 * remaining; // two even steps rather than a sliver at the end
        }
        let before = heat.as_ref().map(|_| (solver.fraction().to_vec(), solver.velocity().clone()));
        let mut sweeps = Vec::new();
        let rep = solver
            .step_recording(dt, heat.is_some().then_some(&mut sweeps))
            .map_err(|e| anyhow!("{}: resolution {n}: step {}: {e}", b.path.display(), solver.steps() + 1))?;
        pr.times.add(&rep.times);
        pr.voids += rep.voids;
        stepped = true;
        if let (Some(h), Some((f0, u0))) = (heat.as_mut(), before) {
            let phase = PhaseStep { before: f0, after: solver.fraction().to_vec(), sweeps, dt };
            let flow = scheme_step(solver.grid(), h.mesh(), &u0, phase, solver.time());
            h.step(solver.steps(), solver.time(), &flow)
                .map_err(|e| anyhow!("{}: resolution {n}: step {}: {e}", b.path.display(), solver.steps()))?;
        }
        let grid = solver.grid();
        let fr = solver.fraction();
        pr.rows.push(Row {
            step: solver.steps(),
            time: solver.time(),
            dt,
            centroid: centroid(grid, fr)[up],
            rise_velocity: rise(grid, fr, solver.velocity()),
            shape: shape_of(grid, fr),
            volume_change: (volume(grid, fr) - pr.v0) / pr.v0,
            speed_max: (0..grid.len())
                .map(|c| cell_velocity(grid, solver.velocity(), c).iter().map(|v| v * v).sum::<f64>().sqrt())
                .fold(0.0, f64::max),
            divergence: rep.divergence,
            pressure_iterations: rep.pressure_iterations,
            viscous_iterations: rep.viscous_iterations,
        });
        if let Some(&ts) = pr.snap_at.first() {
            if solver.time() >= ts * (1.0 - 1e-12) {
                pr.snapshots.push((ts, solver.grid().clone(), solver.fraction().to_vec()));
                pr.snap_at.remove(0);
            }
        }
        if let Some(tr) = pr.refine_at {
            if solver.time() >= tr * (1.0 - 1e-12) {
                eprintln!(
                    "{}: resolution {n}: refined from {} at t = {:.4e} s after {} steps, {:.0} s",
                    b.name,
                    n / 2,
                    solver.time(),
                    solver.steps(),
                    start.elapsed().as_secs_f64()
                );
                solver = solver.refined().map_err(|e| {
                    anyhow!("{}: resolution {n}: refining at step {}: {e}", b.path.display(), solver.steps())
                })?;
                pr.refine_at = None;
                pr.refined_at_step = Some(solver.steps());
                // the cost reported is the fine grid's
                pr.times = StepTimes::default();
                pr.wall_s = 0.0;
                start = std::time::Instant::now();
            }
        }
        if lines && solver.time() >= pr.next_line * (1.0 - 1e-12) {
            eprintln!(
                "{}: resolution {n}: t = {:.4e} s ({:.0} %), {} steps, {:.0} s",
                b.name,
                solver.time(),
                100.0 * solver.time() / f.t_end,
                solver.steps(),
                pr.wall_s + start.elapsed().as_secs_f64()
            );
            pr.next_line += 0.1 * f.t_end;
        }
        bar.inc(1);
        bar.set_length(bar.position() + ((f.t_end - solver.time()) / solver.stable_dt()).ceil() as u64);
        if let Some(k) = keep.filter(|k| k.due(kept_at)) {
            let writing = std::time::Instant::now();
            let mut now = pr.clone();
            now.wall_s += start.elapsed().as_secs_f64();
            now.run_wall_s += run_start.elapsed().as_secs_f64();
            if let Err(e) = RunState::of(&solver, now, heat.as_ref()).and_then(|st| k.keep(n, st)) {
                eprintln!(
                    "warning: {}: resolution {n}: step {}: no checkpoint: {e:#}; the run goes on without",
                    b.name,
                    solver.steps()
                );
                keep = None;
            }
            // the time spent writing is not the run's
            let spent = writing.elapsed();
            start += spent;
            run_start += spent;
            kept_at = std::time::Instant::now();
        }
    }
    bar.finish_and_clear();
    pr.wall_s += start.elapsed().as_secs_f64();
    pr.run_wall_s += run_start.elapsed().as_secs_f64();
    // the finished run is kept until the study's results are written
    if let Some(k) = keep.filter(|_| stepped) {
        if let Err(e) = RunState::of(&solver, pr.clone(), heat.as_ref()).and_then(|st| k.keep(n, st)) {
            eprintln!("warning: {}: resolution {n}: its finished run is not kept for a resume: {e:#}", b.name);
        }
    }
    let Progress { rows, snapshots, times, refined_at_step, voids, wall_s: wall, run_wall_s, .. } = pr;
    let grid = solver.grid().clone();
    let last = *rows.last().expect("at least the initial row");
    let mut m = BTreeMap::new();
    let (vmax, tvmax) = extremum(&rows, |r| r.rise_velocity, f.velocity_window, true);
    let steps = rows.len() - 1;
    // the steps on the run's own grid
    let fine_steps = steps - refined_at_step.unwrap_or(0);
    if let Some(k) = refined_at_step {
        m.insert("refined_at_step".into(), k as f64);
    }
    if particle_phase {
        m.insert("colour_voids".into(), voids as f64);
    }
    if d == 2 {
        let (cmin, tcmin) = extremum(&rows, |r| r.shape, [0.0, f.t_end], false);
        m.insert("circularity_min".into(), cmin);
        m.insert("circularity_min_time".into(), tcmin);
    } else {
        m.insert("aspect_final".into(), last.shape);
    }
    if let Some([t0, t1]) = f.terminal_window {
        let mean_over = |a: f64, z: f64| {
            let sel: Vec<f64> = rows.iter().filter(|r| r.time >= a && r.time <= z).map(|r| r.rise_velocity).collect();
            if sel.is_empty() {
                f64::NAN
            } else {
                sel.iter().sum::<f64>() / sel.len() as f64
            }
        };
        let vt = mean_over(t0, t1);
        let mid = 0.5 * (t0 + t1);
        m.insert("rise_velocity_terminal".into(), vt);
        m.insert("rise_velocity_terminal_drift".into(), (mean_over(mid, t1) - mean_over(t0, mid)) / vt);
    }
    m.insert("seconds_per_step".into(), wall / fine_steps.max(1) as f64);
    if b.kind == "static-drop" {
        let ca = f.mu_inner / f.sigma;
        m.insert("capillary_number_max".into(), rows.iter().map(|r| r.speed_max).fold(0.0, f64::max) * ca);
        m.insert("capillary_number_final".into(), last.speed_max * ca);
        // about the drop's centroid at t_end (a drop that drifts is still measured across its interface)
        let xc = centroid(&grid, solver.fraction());
        let (mut pin, mut nin, mut pout, mut nout) = (0.0, 0usize, 0.0, 0usize);
        for c in 0..grid.len() {
            let x = grid.centre(grid.cell(c));
            let r = (0..d).map(|a| (x[a] - xc[a]).powi(2)).sum::<f64>().sqrt();
            if r < 0.5 * f.radius {
                pin += solver.pressure()[c];
                nin += 1;
            } else if r > 1.5 * f.radius {
                pout += solver.pressure()[c];
                nout += 1;
            }
        }
        let jump = pin / nin as f64 - pout / nout as f64;
        m.insert("pressure_jump".into(), jump / (f.sigma * (d - 1) as f64 / f.radius));
        m.insert("centroid_drift".into(), (0..d).map(|a| (xc[a] - c3[a]).powi(2)).sum::<f64>().sqrt() / f.radius);
    }
    m.insert("centroid_final".into(), last.centroid);
    m.insert("rise_velocity_max".into(), vmax);
    m.insert("rise_velocity_max_time".into(), tvmax);
    m.insert("volume_drift_max".into(), rows.iter().map(|r| r.volume_change.abs()).fold(0.0, f64::max));
    m.insert("divergence_max".into(), rows.iter().map(|r| r.divergence).fold(0.0, f64::max));
    let mean = |g: fn(&Row) -> usize| {
        rows[rows.len() - fine_steps..].iter().map(|r| g(r) as f64).sum::<f64>() / fine_steps.max(1) as f64
    };
    m.insert("pressure_iterations_mean".into(), mean(|r| r.pressure_iterations));
    m.insert("viscous_iterations_mean".into(), mean(|r| r.viscous_iterations));
    m.insert("steps".into(), steps as f64);
    m.insert("wall_s".into(), run_wall_s);
    m.insert("cells_per_s".into(), (grid.len() * fine_steps) as f64 / wall);
    let refs: Vec<(String, f64)> = b.reference.iter().map(|(k, v)| (k.clone(), *v)).collect();
    for (k, r) in refs {
        let v = m.get(&k).copied().unwrap_or(f64::NAN);
        m.insert(format!("{k}_err_pct"), 100.0 * (v - r).abs() / r.abs());
    }
    let scheme_metrics = heat.as_ref().map_or(Vec::new(), |h| h.metrics(steps));
    Ok(RunOut { n, rows, grid, snapshots, times, wall, metrics: m, scheme_metrics, heat })
}

/// Outline of fluid 1 for a figure: the `f = 1/2` contour by marching squares on the cell
/// centres of the x–up plane (in 3D the plane of cells through the middle of y), as segments
/// separated by a non-finite point.
fn outline(g: &Grid, f: &[f64]) -> Vec<(f64, f64)> {
    let h = g.h;
    let up = g.dims() - 1;
    let mid = if g.dims() == 3 { g.n[1] / 2 } else { 0 };
    let at = |i: usize, j: usize| if up == 1 { f[g.idx(i, j, 0)] } else { f[g.idx(i, mid, j)] };
    let mut pts = Vec::new();
    for j in 0..g.n[up] - 1 {
        for i in 0..g.n[0] - 1 {
            let v = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            let p = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                .map(|(a, b)| ((a as f64 + 0.5) * h, (b as f64 + 0.5) * h));
            let mut cross = Vec::new();
            for e in 0..4 {
                let (a, bb) = (e, (e + 1) % 4);
                if (v[a] - 0.5) * (v[bb] - 0.5) < 0.0 {
                    let t = (0.5 - v[a]) / (v[bb] - v[a]);
                    cross.push((p[a].0 + t * (p[bb].0 - p[a].0), p[a].1 + t * (p[bb].1 - p[a].1)));
                }
            }
            for pair in cross.chunks(2) {
                if pair.len() == 2 {
                    pts.extend([pair[0], pair[1], (f64::NAN, f64::NAN)]);
                }
            }
        }
    }
    pts
}

/// Run the benchmark at `resolutions`, write `out`, and return the summary. With `keep`, each
/// run is checkpointed there and an interrupted run of the same study goes on from its
/// checkpoint ([`crate::checkpoint`]); they are removed once `out` is written.
pub fn study(
    b: &Benchmark,
    resolutions: &[usize],
    out: &Path,
    command: &str,
    vtk: bool,
    keep: Option<&Checkpoints>,
    fingerprint: &crate::fingerprint::Record,
) -> Result<Summary> {
    b.check_resolutions(resolutions)?;
    refuse_what_cannot_fit(b, resolutions)?;
    let mut runs = Vec::new();
    for &n in resolutions {
        eprintln!("{}: resolution {n}: {} ...", b.name, estimate_line(b, n));
        let r = run_one(b, n, vtk, keep)?;
        say_done(b, &r);
        runs.push(r);
    }
    write(b, &runs, out, command, vtk, fingerprint)?;
    if let Some(k) = keep {
        k.finish();
    }
    Ok(runs.iter().flat_map(|r| r.summary_rows().map(|(l, m)| (r.n, l.to_string(), m.clone()))).collect())
}

/// One job of a split study: resolution `n` of the study at `resolutions`, its finished run
/// kept as the checkpoint `keep.path(n)` (the job's part file).
pub fn run_job(b: &Benchmark, resolutions: &[usize], n: usize, vtk: bool, keep: &Checkpoints) -> Result<()> {
    b.check_resolutions(resolutions)?;
    refuse_what_cannot_fit(b, &[n])?;
    eprintln!("{}: resolution {n}: {} ...", b.name, estimate_line(b, n));
    let r = run_one(b, n, vtk, Some(keep))?;
    say_done(b, &r);
    if !keep.path(n).is_file() {
        bail!("{}: resolution {n}: the finished run could not be kept as {}", b.name, keep.path(n).display());
    }
    Ok(())
}

/// What resolution `n` will take, for the line printed before it runs ([`estimate`]).
fn estimate_line(b: &Benchmark, n: usize) -> String {
    match estimate(b, n) {
        Some(e) => format!("about {} ({})", crate::study::human_duration(e.seconds), e.basis),
        None => "its time is not estimated (no committed run of this file to scale from)".to_string(),
    }
}

/// Refuse a study whose estimated time ([`estimate`], summed over `resolutions`) passes
/// `max_hours`; resolutions without an estimate are not counted (their line says so).
pub fn refuse_what_takes_too_long(b: &Benchmark, resolutions: &[usize], max_hours: f64) -> Result<()> {
    crate::study::check_max_hours(max_hours)?;
    let parts: Vec<(usize, cost::Estimate)> =
        resolutions.iter().filter_map(|&n| estimate(b, n).map(|e| (n, e))).collect();
    let hours = parts.iter().map(|(_, e)| e.seconds).sum::<f64>() / 3600.0;
    if hours > max_hours {
        bail!(
            "{}: --resolutions {}: the study would take about {hours:.1} h ({}), more than --max-hours {max_hours}: \
             raise --max-hours to run it anyway, or run its resolutions as jobs (--plan)",
            b.path.display(),
            resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(","),
            parts
                .iter()
                .map(|(n, e)| format!("{n}: {}, {}", crate::study::human_duration(e.seconds), e.basis))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    Ok(())
}

/// Refuse resolutions whose memory would pass 16 GiB.
fn refuse_what_cannot_fit(b: &Benchmark, resolutions: &[usize]) -> Result<()> {
    for n in resolutions {
        let cells = b.flow.size.iter().map(|l| l / b.flow.length * *n as f64).product::<f64>() as usize;
        // about 40 f64 arrays per cell (fields, solver work, multigrid levels); each scheme of
        // the hot bubble about 6 more per cell, and its particles' own memory
        let mut bytes = cells.saturating_mul(40 * 8);
        if let Some(h) = &b.heat {
            for label in &h.run {
                let name = h.schemes[label]["scheme"].as_str().unwrap_or_default();
                let per = schemes::entry(name).map_or(6 * 8, |e| e.bytes_per_sample as usize * h.particles_per_cell);
                bytes = bytes.saturating_add(cells.saturating_mul(per.max(6 * 8)));
            }
        }
        if bytes > (16usize << 30) {
            bail!(
                "{}: resolution {n}: {cells} cells would need about {:.1} GiB, more than 16 GiB: refused",
                b.path.display(),
                bytes as f64 / (1u64 << 30) as f64
            );
        }
    }
    Ok(())
}

/// The lines a finished resolution prints: its steps, time and breakdown, and each scheme's.
fn say_done(b: &Benchmark, r: &RunOut) {
    let n = r.n;
    let fine_steps = r.rows.len() - 1 - r.metrics.get("refined_at_step").map_or(0, |k| *k as usize);
    eprintln!(
        "{}: resolution {n}: {fine_steps} steps{} in {:.1} s (vof {:.1}, curvature {:.1}, momentum {:.1}, viscous {:.1}, pressure {:.1})",
        b.name,
        if fine_steps + 1 < r.rows.len() { " on its own grid" } else { "" },
        r.wall,
        r.times.vof,
        r.times.curvature,
        r.times.momentum,
        r.times.viscous,
        r.times.pressure
    );
    for m in r.heat.iter().flat_map(|h| &h.members) {
        let how = m
            .diverged
            .as_ref()
            .map_or(String::new(), |(k, ts, e)| format!(", diverged at step {k} (t* = {ts:.3}): {e}"));
        let sub =
            if m.substeps_max > 1 { format!(", up to {} substeps a step", m.substeps_max) } else { String::new() };
        eprintln!("{}: resolution {n}: scheme {}: {:.1} s{sub}{how}", b.name, m.label, m.wall);
    }
}

fn write(
    b: &Benchmark,
    runs: &[RunOut],
    out: &Path,
    command: &str,
    vtk: bool,
    fingerprint: &crate::fingerprint::Record,
) -> Result<()> {
    report::replace_folder(out, |dir| write_files(b, runs, dir, command, vtk, fingerprint)).map(|_| ())
}

/// The fraction field at every snapshot time of each run as VTK image data, `vtk_N/f_K.vti`,
/// with the collection `vtk_N/f.pvd` (the hot bubble writes its own, with every scheme's T).
fn write_fraction_vtk(runs: &[RunOut], dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for r in runs {
        let sub = dir.join(format!("vtk_{}", r.n));
        std::fs::create_dir_all(&sub).with_context(|| format!("cannot create {}", sub.display()))?;
        let mut entries = Vec::new();
        for (k, (t, g, fr)) in r.snapshots.iter().enumerate() {
            let name = format!("f_{k}.vti");
            let f = vtk::Array { name: "f", components: 1, values: vtk::Values::F64(fr) };
            let p = sub.join(&name);
            report::write_atomic(&p, vtk::image_data(g.n, [g.h; 3], &[("TIME", *t)], &[f]).as_bytes())?;
            files.push(p);
            entries.push((*t, 0usize, name));
        }
        let p = sub.join("f.pvd");
        report::write_atomic(&p, vtk::collection(&entries).as_bytes())?;
        files.push(p);
    }
    Ok(files)
}

fn write_files(
    b: &Benchmark,
    runs: &[RunOut],
    dir: &Path,
    command: &str,
    vtk: bool,
    fingerprint: &crate::fingerprint::Record,
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    if vtk && b.heat.is_none() {
        files.extend(write_fraction_vtk(runs, dir)?);
    }
    for r in runs {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record([
            "step",
            "time_s",
            "dt_s",
            "centroid_m",
            "rise_velocity_m_s",
            "shape",
            "volume_change",
            "speed_max_m_s",
            "divergence",
            "pressure_iterations",
            "viscous_iterations",
        ])?;
        for x in &r.rows {
            w.write_record([
                x.step.to_string(),
                format!("{:.10e}", x.time),
                format!("{:.6e}", x.dt),
                format!("{:.10e}", x.centroid),
                format!("{:.10e}", x.rise_velocity),
                format!("{:.10e}", x.shape),
                format!("{:.3e}", x.volume_change),
                format!("{:.6e}", x.speed_max),
                format!("{:.3e}", x.divergence),
                x.pressure_iterations.to_string(),
                x.viscous_iterations.to_string(),
            ])?;
        }
        let p = dir.join(format!("series_{}.csv", r.n));
        report::write_atomic(&p, &w.into_inner()?)?;
        files.push(p);
    }
    for r in runs {
        if let Some(h) = &r.heat {
            files.extend(h.write(dir, r.n, &b.name, &|fr| outline(&r.grid, fr))?);
        }
    }
    // summary: one row per (scheme, resolution), the solver's first; a column that a row does
    // not measure is empty
    let mut keys: Vec<&String> = runs.iter().flat_map(|r| r.summary_rows().flat_map(|(_, m)| m.keys())).collect();
    keys.sort();
    keys.dedup();
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(["scheme", "resolution"].into_iter().chain(keys.iter().map(|k| k.as_str())))?;
    for r in runs {
        for (label, m) in r.summary_rows() {
            let mut row = vec![label.to_string(), r.n.to_string()];
            row.extend(keys.iter().map(|k| m.get(*k).map_or(String::new(), |v| format!("{v:.6e}"))));
            w.write_record(&row)?;
        }
    }
    files.push(dir.join("summary.csv"));
    report::write_atomic(&dir.join("summary.csv"), &w.into_inner()?)?;
    let value = |v: f64| if v.is_finite() { v.into() } else { serde_json::Value::Null };
    let json = serde_json::json!({
        "case": b.name,
        "description": b.description,
        "command": command,
        "overrides": b.overrides,
        "build": crate::build::identity()?,
        "reference": b.reference,
        "summary": runs.iter().flat_map(|r| r.summary_rows().map(move |(label, m)| {
            let mut o = serde_json::Map::new();
            o.insert("scheme".into(), label.into());
            o.insert("resolution".into(), r.n.into());
            for (k, v) in m {
                o.insert(k.clone(), value(*v));
            }
            if label == SOLVER {
                o.insert("times".into(), serde_json::json!({
                    "vof_s": r.times.vof, "curvature_s": r.times.curvature, "momentum_s": r.times.momentum,
                    "viscous_s": r.times.viscous, "pressure_s": r.times.pressure, "wall_s": r.wall,
                }));
            }
            serde_json::Value::Object(o)
        })).collect::<Vec<_>>(),
    });
    let mut json = json;
    if let Some(f) = fingerprint.entry(&json) {
        json["fingerprint"] = f;
    }
    files.push(dir.join("summary.json"));
    report::write_atomic(&dir.join("summary.json"), serde_json::to_string_pretty(&json)?.as_bytes())?;
    // figures
    // the resolution counts cells per `flow.length`: per radius where that is the radius
    let label = |n: usize| {
        if b.kind == "hysing" {
            format!("h = 1/{n}")
        } else if b.flow.length == b.flow.radius {
            format!("R/h = {n}")
        } else {
            let per_radius = format!("{:.3}", b.flow.radius / b.flow.length * n as f64);
            format!("R/h = {}", per_radius.trim_end_matches('0').trim_end_matches('.'))
        }
    };
    let series = |g: fn(&Row) -> f64| -> Vec<plot::Series> {
        runs.iter().map(|r| (label(r.n), r.rows.iter().map(|x| (x.time, g(x))).collect())).collect()
    };
    // a published value beside the curves: the case file's `[reference]` of a metric taken at
    // a time (a maximum or minimum and its time, or a value at the end)
    let reference = |metric: &str, at: Option<&str>| -> Option<plot::Series> {
        let v = *b.reference.get(metric)?;
        let t = match at {
            Some(k) => *b.reference.get(k)?,
            None => b.flow.t_end,
        };
        Some(("reference (the case file's [reference])".to_string(), vec![(t, v)]))
    };
    let with = |mut s: Vec<plot::Series>, r: Option<plot::Series>| {
        s.extend(r);
        s
    };
    if b.kind == "static-drop" {
        let ca = b.flow.mu_inner / b.flow.sigma;
        let curves: Vec<plot::Series> = runs
            .iter()
            .map(|r| (label(r.n), r.rows.iter().skip(1).map(|x| (x.time, x.speed_max * ca)).collect()))
            .collect();
        files.extend(plot::curves_figure(
            dir,
            "fig_spurious_currents",
            &format!("{}: spurious currents", b.name),
            ("t [s]", "Ca = max|u| mu / sigma [-]"),
            curves,
            true,
        )?);
    } else {
        files.extend(plot::curves_figure(
            dir,
            "fig_rise_velocity",
            &format!("{}: rise velocity", b.name),
            ("t [s]", "rise velocity [m/s]"),
            with(series(|r| r.rise_velocity), reference("rise_velocity_max", Some("rise_velocity_max_time"))),
            false,
        )?);
        let up = if b.flow.size.len() == 2 { "y_c [m]" } else { "z_c [m]" };
        files.extend(plot::curves_figure(
            dir,
            "fig_centroid",
            &format!("{}: centroid height", b.name),
            ("t [s]", up),
            with(series(|r| r.centroid), reference("centroid_final", None)),
            false,
        )?);
    }
    let shape_name = if b.flow.size.len() == 2 { "circularity [-]" } else { "width / height [-]" };
    files.extend(plot::curves_figure(
        dir,
        "fig_shape",
        &format!("{}: {}", b.name, shape_name.trim_end_matches(" [-]")),
        ("t [s]", shape_name),
        with(series(|r| r.shape), reference("circularity_min", Some("circularity_min_time"))),
        false,
    )?);
    let up = if b.flow.size.len() == 2 { "y [m]" } else { "z [m] (section y = Ly/2)" };
    if b.kind == "hysing" {
        let shapes: Vec<plot::Series> =
            runs.iter().filter_map(|r| r.snapshots.last().map(|(_, g, fr)| (label(r.n), outline(g, fr)))).collect();
        files.extend(plot::shapes_figure(
            dir,
            "fig_shapes",
            &format!("{}: bubble at t = {} s (f = 1/2)", b.name, b.flow.t_end),
            ("x [m]", up),
            shapes,
        )?);
    } else {
        for r in runs {
            let shapes: Vec<plot::Series> =
                r.snapshots.iter().map(|(t, g, fr)| (format!("t = {t} s"), outline(g, fr))).collect();
            files.extend(plot::shapes_figure(
                dir,
                &format!("fig_sections_{}", r.n),
                &format!("{}: {} (f = 1/2)", b.name, label(r.n)),
                ("x [m]", up),
                shapes,
            )?);
        }
    }
    let page = page(b, runs, dir, &files, command)?;
    files.push(page);
    Ok(files)
}

/// Whether a summary metric is a wall time or computed from one (what two runs of the same
/// study write differently, which the page leaves out).
fn is_wall_time(name: &str) -> bool {
    matches!(name, "wall_s" | "seconds_per_step" | "cells_per_s")
}

/// `index.html` of the study: its summary and its thresholds judged as `check` judges them.
fn page(b: &Benchmark, runs: &[RunOut], dir: &Path, files: &[PathBuf], command: &str) -> Result<PathBuf> {
    let mut names: Vec<&String> = runs.iter().flat_map(|r| r.summary_rows().flat_map(|(_, m)| m.keys())).collect();
    names.sort();
    names.dedup();
    names.retain(|n| !is_wall_time(n));
    let doc = |name: &str| {
        let solver = metric_doc(name.strip_suffix("_err_pct").unwrap_or(name)).map(str::to_string);
        solver.or_else(|| b.heat.as_ref().and_then(|h| crate::hot_bubble::metric_doc(h, name))).unwrap_or_default()
    };
    let rows = runs
        .iter()
        .flat_map(|r| {
            r.summary_rows().map(|(label, m)| {
                (vec![label.to_string(), r.n.to_string()], names.iter().map(|k| m.get(*k).copied()).collect())
            })
        })
        .collect();
    let verdicts = crate::check::evaluate(&b.thresholds, &|scheme, n, m| {
        let r = runs.iter().find(|r| r.n == n)?;
        r.summary_rows().find(|(l, _)| *l == scheme).and_then(|(_, s)| s.get(m.name()).copied())
    });
    let ran = |scheme: &str, n: usize| runs.iter().any(|r| r.n == n && r.summary_rows().any(|(l, _)| l == scheme));
    let series: Vec<String> = runs.iter().map(|r| format!("series_{}.csv", r.n)).collect();
    let mut data = vec!["summary.csv", "summary.json"];
    data.extend(series.iter().map(String::as_str));
    let names_written: Vec<String> = files
        .iter()
        .filter_map(|p| p.strip_prefix(dir).ok())
        .map(|p| p.to_string_lossy().replace(std::path::MAIN_SEPARATOR, "/"))
        .collect();
    let case_text = std::fs::read_to_string(&b.path)
        .with_context(|| format!("cannot read {} for the report page", b.path.display()))?;
    let html = crate::report::page::render(&crate::report::page::Page {
        title: &b.description,
        name: &b.name,
        kind: &b.kind,
        path: &b.path,
        case_text: &case_text,
        citation: "",
        command,
        overrides: &b.overrides,
        summary: crate::report::page::Summary {
            head: vec!["scheme".into(), "N".into()],
            metrics: names.iter().map(|n| (n.to_string(), doc(n))).collect(),
            rows,
        },
        data: &data,
        verdicts,
        ran: &ran,
        files: &names_written,
    });
    let p = dir.join("index.html");
    report::write_atomic(&p, html.as_bytes())?;
    Ok(p)
}

/// Judge benchmark `spec` against the study in folder `from`, or, with none, run what its
/// thresholds need now: the verdicts and where they come from.
pub fn check(spec: &str, from: Option<&Path>) -> Result<(Vec<crate::check::Verdict>, String)> {
    let (path, variant) = find(spec).ok_or_else(|| anyhow!("no flow benchmark `{spec}` in {}", dir().display()))?;
    let b = Benchmark::load(&path, variant.as_deref())?;
    if b.thresholds.is_empty() {
        bail!("{}: no [[threshold]] entries to check", path.display());
    }
    let Some(d) = from else {
        let mut need: Vec<usize> = b.thresholds.iter().map(|t| t.resolution).collect();
        need.sort_unstable();
        need.dedup();
        eprintln!(
            "check {spec}: running the two-phase solver at resolution{} {}",
            if need.len() > 1 { "s" } else { "" },
            need.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(", ")
        );
        let tmp = tempfile::tempdir()?;
        let out = tmp.path().join(&b.name);
        let summary = study(&b, &need, &out, "check --live", false, None, &crate::fingerprint::Record::None)?;
        let v = crate::check::evaluate(&b.thresholds, &|scheme, n, m| {
            summary.iter().find(|(r, l, _)| *r == n && l == scheme).and_then(|(_, _, s)| s.get(m.name()).copied())
        });
        return Ok((v, "run now".into()));
    };
    let json = crate::check::read_summary(d, &b.name)?;
    let v = crate::check::evaluate(&b.thresholds, &|s, n, m| crate::check::lookup_json(&json, s, n, m));
    Ok((v, format!("from {}", d.display())))
}

/// The tables of a flow benchmark file, for the case-file reference ([`crate::cases::keys`]).
pub fn keys_tables() -> Vec<KeyTable> {
    use crate::cases::keys::fields;
    let every = "every flow benchmark";
    vec![
        KeyTable { table: "top level (flow benchmark)", kinds: every, fields: fields::<File>(), keys: FILE_KEYS },
        KeyTable { table: "[case] (flow benchmark)", kinds: every, fields: fields::<CaseTable>(), keys: CASE_KEYS },
        KeyTable { table: "[flow]", kinds: every, fields: fields::<FlowTable>(), keys: FLOW_KEYS },
        KeyTable { table: "[study] (flow benchmark)", kinds: every, fields: fields::<StudyTable>(), keys: STUDY_KEYS },
        crate::hot_bubble::keys_table(),
    ]
}

// src/flow_bench.rs: File (the top level of a flow benchmark file, studies/flow/*.toml); deny_unknown_fields, no renames, no flatten.
// Maps with no fixed field list:
//   reference: BTreeMap<String, f64>, [reference] metric name = value; each key must be a benchmark metric name.
//   variants: toml::Table, [variants.NAME] tables of free keys applied to the base (crate::variant) by Benchmark::load from the
//     raw table before this parse; the parsed field itself is unused (let _ = &file.variants).
const FILE_KEYS: &[Key] = &[
    Key { name: "case", unit: "", default: "required", meaning: "the [case] table: kind and description" },
    Key { name: "flow", unit: "", default: "required", meaning: "the [flow] table: box, boundaries, bubble, fluids, surface tension, gravity and time stepping" },
    Key { name: "study", unit: "", default: "required", meaning: "the [study] table: resolutions" },
    Key { name: "reference", unit: "", default: "required", meaning: "the [reference] table of reference metric values by metric name; each key must be a known metric" },
    Key { name: "threshold", unit: "", default: "none", meaning: "the [[threshold]] array of bounds on summary metrics that check evaluates" },
    Key { name: "variants", unit: "", default: "none", meaning: "the [variants.NAME] tables applied to the base when NAME:VARIANT is run, as in every case file (see above)" },
    Key { name: "heat", unit: "", default: "none", meaning: "the [heat] table of the temperature every scheme carries; required for kind hot-bubble and refused otherwise" },
];

// src/flow_bench.rs: CaseTable (the [case] table of a flow benchmark file); deny_unknown_fields, no renames, no flatten.
const CASE_KEYS: &[Key] = &[
    Key { name: "kind", unit: "", default: "required", meaning: "benchmark kind; one of \"hysing\", \"bubble-rise\", \"static-drop\", \"hot-bubble\"; hot-bubble needs a [heat] table and only it may have one" },
    Key { name: "description", unit: "", default: "required", meaning: "description of the benchmark, written to summary.json" },
];

// src/flow_bench.rs: FlowTable (the [flow] table: the two-phase set-up, SI units; gravity down the last axis; the bubble is fluid 1);
// deny_unknown_fields, no renames, no flatten.
const FLOW_KEYS: &[Key] = &[
    Key { name: "size", unit: "m", default: "required", meaning: "box length per axis, 2 or 3 entries; each finite and positive and a whole number of cells at every resolution" },
    Key { name: "boundaries", unit: "", default: "required", meaning: "boundary per axis, one entry per size entry; each one of \"periodic\", \"free-slip\", \"no-slip\"" },
    Key { name: "centre", unit: "m", default: "required", meaning: "bubble centre, one entry per size entry" },
    Key { name: "radius", unit: "m", default: "required", meaning: "bubble radius; must be finite and positive; resolutions need at least 4 cells per radius" },
    Key { name: "length", unit: "m", default: "required", meaning: "length that N cells resolve, h = length / N; must be finite and positive" },
    Key { name: "rho_inner", unit: "kg/m^3", default: "required", meaning: "density of the bubble (inner) fluid; must be finite and positive" },
    Key { name: "rho_outer", unit: "kg/m^3", default: "required", meaning: "density of the surrounding (outer) fluid; must be finite and positive" },
    Key { name: "mu_inner", unit: "Pa s", default: "required", meaning: "viscosity of the bubble (inner) fluid; must be finite and >= 0" },
    Key { name: "mu_outer", unit: "Pa s", default: "required", meaning: "viscosity of the surrounding (outer) fluid; must be finite and >= 0" },
    Key { name: "sigma", unit: "N/m", default: "required", meaning: "surface tension coefficient; must be finite and >= 0" },
    Key { name: "gravity", unit: "m/s^2", default: "required", meaning: "gravitational acceleration, pointing down the last axis; must be finite and >= 0" },
    Key { name: "t_end", unit: "s", default: "required", meaning: "end time of the run; must be finite and positive" },
    Key { name: "cfl", unit: "-", default: "required", meaning: "Courant number of the time step; must be finite and positive" },
    Key { name: "dt_max", unit: "s", default: "required", meaning: "largest time step; must be finite and positive" },
    Key { name: "velocity_window", unit: "s", default: "required", meaning: "time window [start, end] in which the rise velocity maximum is searched" },
    Key { name: "terminal_window", unit: "s", default: "none", meaning: "time window [start, end] over which the terminal rise velocity is the mean; none: no terminal velocity metrics" },
    Key { name: "snapshot_times", unit: "s", default: "t_end", meaning: "times of the shape figures; for hot-bubble the heat.outputs times are added" },
    Key { name: "divergence_tol", unit: "-", default: "1e-10", meaning: "pressure solve: largest |D u| dt accepted" },
    Key { name: "viscous_tol", unit: "m/s", default: "1e-10", meaning: "viscous solve: largest velocity residual accepted" },
    Key { name: "curvature_cells", unit: "", default: "\"neighbours\"", meaning: "uncut cells that get a curvature: \"neighbours\" (every one whose fraction differs from a face neighbour's) or \"interfacial\" (a full cell beside an empty one and an empty beside a full one, as Basilisk's curvature.h)" },
    Key { name: "capillary_factor", unit: "-", default: "1", meaning: "the capillary time-step limit sqrt((rho_inner + rho_outer) h^3 / (4 pi sigma)) (Brackbill et al. 1992) times this, in (0, 2]; sqrt(2) is Basilisk's sqrt(rho_mean h^3 / (pi sigma))" },
    Key { name: "phase", unit: "", default: "\"vof\"", meaning: "what carries the phase: \"vof\" (geometric PLIC VOF, height-function curvature) or \"particles\" (particles with a phase indicator, the colour function their Shepard-normalised M4 kernel sum at the cell centres, the curvature that of the smoothed colour; no checkpoint grid sequencing)" },
    Key { name: "particles_per_axis", unit: "-", default: "2", meaning: "with phase = \"particles\": particles per cell along each axis, 1 to 4" },
    Key { name: "particle_interpolation", unit: "", default: "\"trilinear\"", meaning: "with phase = \"particles\": how the particles read the face velocities: \"trilinear\", \"raviart-thomas\" or \"solenoidal\"" },
    Key { name: "particle_curvature_smoothing", unit: "cells", default: "3", meaning: "with phase = \"particles\": the smoothing length of the colour the curvature is taken from, in cells, in [1, 4]" },
    Key { name: "refine_at", unit: "s", default: "none", meaning: "grid sequencing: run on N / 2 until this time, then refine by 2; needs 0 < refine_at < t_end, even N whose half is at least 4 cells per radius, no [heat]" },
];

// src/flow_bench.rs: StudyTable (the [study] table of a flow benchmark file); deny_unknown_fields, no renames, no flatten.
const STUDY_KEYS: &[Key] = &[
    Key { name: "resolutions", unit: "-", default: "required", meaning: "cells per flow.length, one run each; non-empty, positive, none twice, at least 4 cells per radius, whole cells along every size" },
    Key { name: "short", unit: "", default: "this study at its coarsest resolution", meaning: "a variant of this file (with the same heat.run labels) whose study is the fingerprint every study of this benchmark records and check --fingerprints runs again" },
];

mod cost;
pub use cost::estimate;

#[cfg(test)]
mod tests;
