//! The tables of a case file, parsed and checked; a case module reads its own `[setup]`
//! through [`parse`] and adds its own checks. Every refusal names the file and the key (or the
//! TOML line and column).
//!
//! A case file has these tables (every key is checked; an unknown key is an error that names
//! the file, line and column):
//!
//! - `[case]`: `kind` (which case module builds it), `title`, `citation`, `base_runs` (the
//!   base tables of a file with `[variants.*]` run as a case of their own).
//! - `[setup]`: the case kind's own parameters (geometry, temperatures, flow), with units.
//! - `[materials.<name>]`: `rho` [kg/m^3], `k` [W/(m K)], `c` [J/(kg K)].
//! - `[time]`: `rule` (`"diffusive"`: dt = factor dx^2 / alpha_max; `"advective"`:
//!   dt = factor dx / u_max), `factor`, `outputs` [s] (the run stops at the step nearest each
//!   and reports the time it reached, n dt).
//! - `[particles]`: `per_cell` (N_pc, default 1).
//! - `[study]`: `resolutions` (cells along the case's main axis), `schemes` (labels),
//!   `figure_resolution`, `operator_consistency` (run the discrete-Laplacian study), the figure
//!   times (`particle_figure_times`, `profile_figure_times`, `field_figure_times`) and, for
//!   cases with mesh fields, `compare_schemes` drawn side by side at `compare_time`.
//! - `[schemes.<label>]`: `scheme` (registry name) and that scheme's parameters.
//! - `[output]`: `vtk` (also write the particles and mesh fields at every output time as VTK
//!   files, [`crate::report::vtk`]; `study --vtk` sets it too).
//! - `[[threshold]]`: `kind` (`verify`, `claim` or `regress`), `scheme`, `resolution`
//!   (absent: every resolution), `metric`, `max` and/or `min`, `why` ([`crate::check`]).

use crate::cases::keys::{Key, KeyTable};
use crate::check::{Bound, Threshold};
use anyhow::{anyhow, bail, Context, Result};
use schemes::{Material, Param, Params};
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseMeta {
    pub kind: String,
    pub title: String,
    #[serde(default)]
    pub citation: String,
    /// Whether the base tables of a file with `[variants.*]` are a case of their own (run by
    /// naming no variant); otherwise a variant must be named. Read by `crate::case` from the raw
    /// table, before the variant is chosen; declared here so the key is known.
    #[serde(default)]
    #[allow(dead_code)]
    pub base_runs: bool,
}

/// A material: numbers, or `from` a table of the case's `materials_file` (properties from
/// cantera, `reference/materials.py`) with `specific_heat` naming `c_p` or `c_v`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub rho: Option<f64>,
    pub k: Option<f64>,
    pub c: Option<f64>,
    pub from: Option<String>,
    pub specific_heat: Option<String>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum DtRule {
    Diffusive,
    Advective,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    pub rule: DtRule,
    pub factor: f64,
    pub outputs: Vec<f64>,
    /// Shorten dt so that every output time is reached exactly (for references tabulated at
    /// those times); the outputs must then be whole multiples of the first.
    #[serde(default)]
    pub exact_outputs: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleSpec {
    #[serde(default = "one")]
    pub per_cell: usize,
}

fn one() -> usize {
    1
}

/// What a study writes beyond CSV, figures and the summary.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// VTK files of every output time (particles, mesh fields, a `.pvd` per run).
    #[serde(default)]
    pub vtk: bool,
}

impl Default for ParticleSpec {
    fn default() -> Self {
        Self { per_cell: 1 }
    }
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    pub resolutions: Vec<usize>,
    pub schemes: Vec<String>,
    pub figure_resolution: Option<usize>,
    #[serde(default)]
    pub operator_consistency: bool,
    /// Times [s] of the particle-map panels (the output nearest each; default: all outputs).
    #[serde(default)]
    pub particle_figure_times: Vec<f64>,
    /// Times [s] of the profile panels (the output nearest each; default: all outputs).
    #[serde(default)]
    pub profile_figure_times: Vec<f64>,
    /// Measure the particles' consistency error every this many steps (0: at outputs only).
    #[serde(default)]
    pub consistency_every: usize,
    /// Times [s] of the mesh-temperature panels, cases with mesh fields (default: all outputs).
    #[serde(default)]
    pub field_figure_times: Vec<f64>,
    /// Schemes (labels) drawn side by side at `compare_time` on the mesh (cases with mesh fields).
    #[serde(default)]
    pub compare_schemes: Vec<String>,
    /// Time [s] of that comparison (the output nearest it; default: the last output).
    pub compare_time: Option<f64>,
    /// The variant of this file whose study is the fingerprint of this one's
    /// ([`crate::fingerprint`]; default: this study at its coarsest resolution).
    pub short: Option<String>,
}

#[derive(Debug, Deserialize)]
pub struct SchemeSpec {
    pub scheme: String,
    #[serde(flatten)]
    pub params: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseFile<S> {
    case: CaseMeta,
    /// Materials table that `[materials.*] from = ...` reads, relative to the case file.
    materials_file: Option<String>,
    setup: S,
    #[serde(default)]
    materials: BTreeMap<String, MaterialSpec>,
    time: TimeSpec,
    #[serde(default)]
    particles: ParticleSpec,
    study: StudySpec,
    #[serde(default)]
    output: OutputSpec,
    schemes: BTreeMap<String, SchemeSpec>,
    #[serde(default)]
    threshold: Vec<Threshold>,
}

struct MaterialValues {
    rho: f64,
    k: f64,
    c: f64,
}

/// How many scheme steps a case step takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Substeps {
    /// Exactly this many (default 1: the case's dt).
    Fixed(usize),
    /// The fewest that keep each substep within `fraction` of the scheme's stable limit.
    Auto { fraction: f64 },
}

/// A scheme as a study runs it: the label reports use, the registry name, its parameters and
/// its substeps per case step (`substeps = N` or `"auto"`, `stable_fraction`, both read here and
/// not passed to the scheme).
#[derive(Clone, Debug)]
pub struct SchemeRun {
    pub label: String,
    pub scheme: String,
    pub params: Params,
    pub substeps: Substeps,
}

impl SchemeRun {
    /// Scheme steps per case step `dt` [s] for a scheme whose stable limit is `stable` [s].
    pub fn substeps_for(&self, dt: f64, stable: f64) -> usize {
        match self.substeps {
            Substeps::Fixed(k) => k,
            Substeps::Auto { fraction } => ((dt / (fraction * stable)) * (1.0 - 1e-12)).ceil().max(1.0) as usize,
        }
    }
}

fn scheme_run(label: &str, spec: &SchemeSpec) -> std::result::Result<SchemeRun, String> {
    let mut params = spec.params.clone();
    let substeps = params.remove("substeps");
    let fraction = params.remove("stable_fraction");
    let substeps = match (substeps, fraction) {
        (None, None) => Substeps::Fixed(1),
        (Some(toml::Value::Integer(n)), None) if n >= 1 => Substeps::Fixed(n as usize),
        (Some(toml::Value::String(s)), f) if s == "auto" => {
            let fraction = match f {
                None => 1.0,
                Some(toml::Value::Float(v)) if v > 0.0 && v <= 1.0 => v,
                Some(other) => return Err(format!("key `stable_fraction` = {other}: must be a number in (0, 1]")),
            };
            Substeps::Auto { fraction }
        }
        (None, Some(_)) => return Err("key `stable_fraction` needs `substeps = \"auto\"`".into()),
        (Some(other), _) => return Err(format!("key `substeps` = {other}: must be a whole number >= 1 or \"auto\"")),
    };
    Ok(SchemeRun { label: label.to_string(), scheme: spec.scheme.clone(), params: to_params(&params)?, substeps })
}

/// Everything the case module's `[setup]` can refer to.
pub struct Parsed<S> {
    pub setup: S,
    pub materials: BTreeMap<String, Material>,
}

/// Parse the whole file for a case kind whose `[setup]` is `S`; the case module then checks
/// the values and builds its [`CaseKind`].
pub fn parse<S: DeserializeOwned>(path: &Path, text: &str) -> Result<(Parsed<S>, CaseCommon)> {
    let f: CaseFile<S> = toml::from_str(text).map_err(|e| anyhow!("{}: {}", path.display(), e))?;
    let file = path.display().to_string();
    let mut materials = BTreeMap::new();
    let library: Option<(PathBuf, toml::Table)> = match &f.materials_file {
        None => None,
        Some(rel) => {
            let p = path.parent().unwrap_or(Path::new(".")).join(rel);
            let text = std::fs::read_to_string(&p)
                .with_context(|| format!("{file}: key `materials_file`: cannot read {}", p.display()))?;
            let t: toml::Table = text.parse().map_err(|e| anyhow!("{}: {e}", p.display()))?;
            Some((p, t))
        }
    };
    for (name, m) in f.materials {
        let (rho, k, c) = match (&m.from, m.rho, m.k, m.c) {
            (None, Some(rho), Some(k), Some(c)) => (rho, k, c),
            (None, ..) => {
                bail!("{file}: table `materials.{name}` needs `rho`, `k` and `c`, or `from`")
            }
            (Some(src), None, None, None) => {
                let (lp, lib) = library
                    .as_ref()
                    .ok_or_else(|| anyhow!("{file}: key `materials.{name}.from` needs a top-level `materials_file`"))?;
                let t = lib.get(src).and_then(|v| v.as_table()).ok_or_else(|| {
                    anyhow!("{file}: key `materials.{name}.from` = `{src}`: no table `[{src}]` in {}", lp.display())
                })?;
                let which = m.specific_heat.as_deref().ok_or_else(|| {
                    anyhow!(
                        "{file}: table `materials.{name}` reads `{src}`: say `specific_heat = \"c_p\"` or `\"c_v\"`"
                    )
                })?;
                if which != "c_p" && which != "c_v" {
                    bail!("{file}: key `materials.{name}.specific_heat` = `{which}`: must be `c_p` or `c_v`");
                }
                let get = |key: &str| -> Result<f64> {
                    t.get(key)
                        .and_then(|v| v.as_float())
                        .ok_or_else(|| anyhow!("{file}: material `{name}`: {} has no `{src}.{key}`", lp.display()))
                };
                (get("rho")?, get("k")?, get(which)?)
            }
            (Some(_), ..) => {
                bail!("{file}: table `materials.{name}`: give `from` or numbers, not both")
            }
        };
        if m.from.is_none() && m.specific_heat.is_some() {
            bail!("{file}: key `materials.{name}.specific_heat` only goes with `from`");
        }
        let m = MaterialValues { rho, k, c };
        for (key, v, ok) in [("rho", m.rho, m.rho > 0.0), ("k", m.k, m.k >= 0.0), ("c", m.c, m.c > 0.0)] {
            if !(v.is_finite() && ok) {
                bail!(
                    "{file}: key `materials.{name}.{key}` = {v}: must be finite and {}",
                    if key == "k" { "non-negative" } else { "positive" }
                );
            }
        }
        materials.insert(name.clone(), Material { name, rho: m.rho, k: m.k, c: m.c });
    }
    if !(f.time.factor.is_finite() && f.time.factor > 0.0) {
        bail!("{file}: key `time.factor` = {}: must be positive", f.time.factor);
    }
    if f.particles.per_cell == 0 {
        bail!("{file}: key `particles.per_cell` = 0: give at least one particle per cell");
    }
    if f.time.outputs.is_empty() {
        bail!("{file}: key `time.outputs` is empty: give at least one output time [s]");
    }
    for w in f.time.outputs.windows(2) {
        if w[0].is_nan() || w[1].is_nan() || w[1] <= w[0] {
            bail!("{file}: key `time.outputs` must increase, got {} then {}", w[0], w[1]);
        }
    }
    if let Some(t) = f.time.outputs.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        bail!("{file}: key `time.outputs` holds {t}: output times must be positive [s]");
    }
    if f.study.schemes.is_empty() {
        bail!("{file}: key `study.schemes` is empty: name at least one `[schemes.*]` label");
    }
    if let Some(label) =
        f.study.schemes.iter().enumerate().find_map(|(i, l)| f.study.schemes[..i].contains(l).then_some(l))
    {
        bail!("{file}: key `study.schemes` names `{label}` twice");
    }
    for (key, times) in [
        ("particle_figure_times", &f.study.particle_figure_times),
        ("profile_figure_times", &f.study.profile_figure_times),
        ("field_figure_times", &f.study.field_figure_times),
    ] {
        if let Some(t) = times.iter().find(|t| !(t.is_finite() && **t >= 0.0)) {
            bail!("{file}: key `study.{key}` holds {t}: figure times must be finite and non-negative [s]");
        }
    }
    if let Some(t) = f.study.compare_time.filter(|t| !(t.is_finite() && *t >= 0.0)) {
        bail!("{file}: key `study.compare_time` = {t}: must be finite and non-negative [s]");
    }
    validate_resolutions(&f.study.resolutions).map_err(|e| anyhow!("{file}: key `study.resolutions`: {e}"))?;
    let mut schemes = Vec::new();
    for label in &f.study.schemes {
        let spec = f.schemes.get(label).ok_or_else(|| {
            anyhow!(
                "{file}: key `study.schemes` names `{label}`, which has no `[schemes.{label}]` table (tables: {})",
                f.schemes.keys().cloned().collect::<Vec<_>>().join(", ")
            )
        })?;
        schemes.push(scheme_run(label, spec).map_err(|e| anyhow!("{file}: table `schemes.{label}`: {e}"))?);
    }
    for (label, spec) in &f.schemes {
        if !f.study.schemes.contains(label) {
            schemes.push(scheme_run(label, spec).map_err(|e| anyhow!("{file}: table `schemes.{label}`: {e}"))?);
        }
    }
    if let Some(label) = f.study.compare_schemes.iter().find(|l| !f.schemes.contains_key(*l)) {
        bail!("{file}: key `study.compare_schemes` names `{label}`, which has no `[schemes.{label}]` table");
    }
    let labels: Vec<&str> = f.schemes.keys().map(String::as_str).collect();
    let thresholds =
        crate::check::expand(&file, &f.threshold, &labels, &f.study.resolutions, &crate::check::scheme_metric)?;
    Ok((
        Parsed { setup: f.setup, materials },
        CaseCommon {
            path: path.to_path_buf(),
            meta: f.case,
            time: f.time,
            n_pc: f.particles.per_cell,
            study: f.study,
            output: f.output,
            schemes,
            thresholds,
        },
    ))
}

/// The parts of a case every kind shares.
pub struct CaseCommon {
    pub path: PathBuf,
    pub meta: CaseMeta,
    pub time: TimeSpec,
    pub n_pc: usize,
    pub study: StudySpec,
    pub output: OutputSpec,
    pub schemes: Vec<SchemeRun>,
    pub thresholds: Vec<Bound>,
}

pub fn validate_resolutions(r: &[usize]) -> std::result::Result<(), String> {
    if r.is_empty() {
        return Err("no resolutions given".into());
    }
    if let Some(z) = r.iter().find(|n| **n == 0) {
        return Err(format!("a resolution must be a positive number of cells, got {z}"));
    }
    if let Some((i, n)) = r.iter().enumerate().find(|(i, n)| r[..*i].contains(n)) {
        return Err(format!(
            "{n} is given twice (entries {} and {}): each resolution runs once",
            r.iter().position(|m| m == n).unwrap() + 1,
            i + 1
        ));
    }
    Ok(())
}

/// A scheme parameter from its TOML value: a finite number, a boolean or a text.
pub fn to_param(v: &toml::Value) -> std::result::Result<Param, String> {
    match v {
        toml::Value::Float(f) if f.is_finite() => Ok(Param::Num(*f)),
        toml::Value::Float(f) => Err(format!("parameter value {f} must be finite")),
        toml::Value::Integer(i) => Ok(Param::Num(*i as f64)),
        toml::Value::Boolean(b) => Ok(Param::Bool(*b)),
        toml::Value::String(s) => Ok(Param::Text(s.clone())),
        other => Err(format!("parameter value {other} must be a number, a boolean or a string")),
    }
}

fn to_params(m: &BTreeMap<String, toml::Value>) -> std::result::Result<Params, String> {
    m.iter().map(|(k, v)| to_param(v).map(|p| (k.clone(), p)).map_err(|e| format!("key `{k}`: {e}"))).collect()
}

/// The tables every scalar case file shares, for the case-file reference ([`super::keys`]).
pub fn keys_tables() -> Vec<KeyTable> {
    use super::keys::fields;
    let every = "every scalar case";
    vec![
        KeyTable { table: "top level", kinds: every, fields: fields::<CaseFile<toml::Table>>(), keys: FILE_KEYS },
        KeyTable { table: "[case]", kinds: every, fields: fields::<CaseMeta>(), keys: CASE_KEYS },
        KeyTable { table: "[materials.NAME]", kinds: every, fields: fields::<MaterialSpec>(), keys: MATERIAL_KEYS },
        KeyTable { table: "[time]", kinds: every, fields: fields::<TimeSpec>(), keys: TIME_KEYS },
        KeyTable { table: "[particles]", kinds: every, fields: fields::<ParticleSpec>(), keys: PARTICLE_KEYS },
        KeyTable { table: "[study]", kinds: every, fields: fields::<StudySpec>(), keys: STUDY_KEYS },
        KeyTable { table: "[output]", kinds: every, fields: fields::<OutputSpec>(), keys: OUTPUT_KEYS },
        crate::check::keys_table(),
    ]
}

// src/cases/parse.rs: CaseFile<S> (the top level of a case file); deny_unknown_fields, no renames, no flatten.
// Maps with no fixed field list:
//   materials: BTreeMap<String, MaterialSpec>, one [materials.NAME] table per material (see parse__MaterialSpec.rs).
//   schemes: BTreeMap<String, SchemeSpec>, one [schemes.LABEL] table per scheme; SchemeSpec is
//     { scheme: String (registry name, required), #[serde(flatten)] params: BTreeMap<String, toml::Value> }
//     (no deny_unknown_fields): every other key is a free scheme parameter (finite number, boolean or string);
//     "substeps" (whole number >= 1 or "auto", default 1) and "stable_fraction" (in (0, 1], default 1, only
//     with substeps = "auto") are taken out by parse.rs and not passed to the scheme.
//   setup: S, the case kind's own Setup struct (see <kind>__Setup.rs).
// Not a CaseFile field: a top-level [variants.NAME] table is applied or removed by crate::case before this parse.
const FILE_KEYS: &[Key] = &[
    Key { name: "case", unit: "", default: "required", meaning: "the [case] table: kind, title, citation, base_runs" },
    Key { name: "materials_file", unit: "", default: "none", meaning: "TOML materials table, relative to the case file, that [materials.NAME] from = ... reads; must be readable when given" },
    Key { name: "setup", unit: "", default: "required", meaning: "the [setup] table of the case kind's own parameters, parsed by that kind's Setup struct" },
    Key { name: "materials", unit: "", default: "none", meaning: "the [materials.NAME] tables, each rho, k, c or from a materials_file table" },
    Key { name: "time", unit: "", default: "required", meaning: "the [time] table: rule, factor, outputs, exact_outputs" },
    Key { name: "particles", unit: "", default: "per_cell = 1", meaning: "the [particles] table: per_cell" },
    Key { name: "study", unit: "", default: "required", meaning: "the [study] table: resolutions, schemes, figure and consistency options" },
    Key { name: "output", unit: "", default: "vtk = false", meaning: "the [output] table: vtk" },
    Key { name: "schemes", unit: "", default: "required", meaning: "the [schemes.LABEL] tables: scheme registry name plus free parameters; every study.schemes label must have one" },
    Key { name: "threshold", unit: "", default: "none", meaning: "the [[threshold]] array of bounds on metrics that check evaluates" },
];

// src/cases/parse.rs: CaseMeta (the [case] table); deny_unknown_fields, no renames, no flatten.
// base_runs is #[allow(dead_code)] here: it is read by crate::case from the raw TOML table before the
// variant is chosen, and is declared only so the key is accepted.
const CASE_KEYS: &[Key] = &[
    Key { name: "kind", unit: "", default: "required", meaning: "case module that builds the case; one of \"slab\", \"gaussian\", \"cellular\", \"cylinder\", \"hill-sphere\", \"mixing-layer\"" },
    Key { name: "title", unit: "", default: "required", meaning: "case title shown in the report page and figure titles" },
    Key { name: "citation", unit: "", default: "empty", meaning: "source the case follows, shown in the report page when not empty and written to summary.json" },
    Key { name: "base_runs", unit: "", default: "false", meaning: "whether the base tables of a file with [variants.*] run as a case of their own when no variant is named; otherwise a variant must be named" },
];

// src/cases/parse.rs: MaterialSpec (one [materials.NAME] table; the name is a free map key of CaseFile.materials);
// deny_unknown_fields, no renames, no flatten.
const MATERIAL_KEYS: &[Key] = &[
    Key { name: "rho", unit: "kg/m^3", default: "none", meaning: "density; give rho, k and c together or use from instead (not both); must be finite and positive" },
    Key { name: "k", unit: "W/(m K)", default: "none", meaning: "thermal conductivity; give rho, k and c together or use from instead (not both); must be finite and non-negative" },
    Key { name: "c", unit: "J/(kg K)", default: "none", meaning: "specific heat; give rho, k and c together or use from instead (not both); must be finite and positive" },
    Key { name: "from", unit: "", default: "none", meaning: "name of a table in the top-level materials_file to read rho, k and c from; needs materials_file and specific_heat, and no numbers" },
    Key { name: "specific_heat", unit: "", default: "none", meaning: "which table entry gives c when reading from; one of \"c_p\", \"c_v\"; required with from and refused without it" },
];

// src/cases/parse.rs: TimeSpec (the [time] table); deny_unknown_fields, no renames, no flatten.
// rule is the enum DtRule with #[serde(rename_all = "lowercase")]: values "diffusive", "advective".
const TIME_KEYS: &[Key] = &[
    Key { name: "rule", unit: "", default: "required", meaning: "time-step rule; one of \"diffusive\" (dt = factor dx^2 / alpha_max) or \"advective\" (dt = factor dx / u_max, refused if the flow is at rest)" },
    Key { name: "factor", unit: "-", default: "required", meaning: "factor of the time-step rule; must be finite and positive, and give a positive finite dt" },
    Key { name: "outputs", unit: "s", default: "required", meaning: "output times; the run stops at the step nearest each; must be non-empty, finite, positive and strictly increasing" },
    Key { name: "exact_outputs", unit: "", default: "false", meaning: "shorten dt so every output is reached exactly; outputs must then be whole multiples of the first; the cylinder and hill-sphere cases require true" },
];

// src/cases/parse.rs: ParticleSpec (the [particles] table); deny_unknown_fields, no renames, no flatten.
// per_cell default comes from fn one() -> 1 (and the whole table defaults via impl Default, per_cell = 1).
const PARTICLE_KEYS: &[Key] =
    &[Key { name: "per_cell", unit: "-", default: "1", meaning: "particles per mesh cell N_pc; must be at least 1" }];

// src/cases/parse.rs: StudySpec (the [study] table); deny_unknown_fields, no renames, no flatten.
const STUDY_KEYS: &[Key] = &[
    Key { name: "resolutions", unit: "-", default: "required", meaning: "cells along the case's main axis, one run each; non-empty, positive, none twice, and none below the case kind's least resolution" },
    Key { name: "schemes", unit: "", default: "required", meaning: "scheme labels to run, each naming a [schemes.LABEL] table; must be non-empty with no label twice" },
    Key { name: "figure_resolution", unit: "-", default: "the middle resolution", meaning: "resolution the figures show if it was run; otherwise the middle one of those run" },
    Key { name: "operator_consistency", unit: "", default: "false", meaning: "also run the discrete-Laplacian operator consistency study" },
    Key { name: "particle_figure_times", unit: "s", default: "all outputs", meaning: "times of the particle-map panels, the output nearest each; must be finite and non-negative" },
    Key { name: "profile_figure_times", unit: "s", default: "all outputs", meaning: "times of the profile panels, the output nearest each; must be finite and non-negative" },
    Key { name: "consistency_every", unit: "-", default: "0", meaning: "measure the particles' consistency error every this many steps; 0: at outputs only" },
    Key { name: "field_figure_times", unit: "s", default: "all outputs", meaning: "times of the mesh-temperature panels, cases with mesh fields; must be finite and non-negative" },
    Key { name: "compare_schemes", unit: "", default: "none", meaning: "scheme labels drawn side by side on the mesh at compare_time, cases with mesh fields; each must name a [schemes.LABEL] table" },
    Key { name: "compare_time", unit: "s", default: "the last output", meaning: "time of the compare_schemes comparison, the output nearest it; must be finite and non-negative" },
    Key { name: "short", unit: "", default: "this study at its coarsest resolution", meaning: "a variant of this file (with the same scheme labels) whose study, run with the same schemes, is the fingerprint every study of this case records and check --fingerprints runs again" },
];

// src/cases/parse.rs: OutputSpec (the [output] table); deny_unknown_fields, no renames, no flatten.
const OUTPUT_KEYS: &[Key] = &[
    Key { name: "vtk", unit: "", default: "false", meaning: "also write particles and mesh fields at every output time as VTK files with a .pvd per run; study --vtk sets it too" },
];
