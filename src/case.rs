//! Case files: `studies/<case>.toml` → [`Case`]: find the file, apply the chosen variant, and
//! hand the text to the case module of its `case.kind` ([`crate::cases`]). The tables a case
//! file holds are described in [`crate::cases::parse`].

use crate::cases::{self, CaseKind};
use anyhow::{anyhow, bail, Context, Result};
use schemes::Params;
use serde::Deserialize;
use std::path::{Path, PathBuf};

pub use crate::cases::parse::{
    validate_resolutions, CaseMeta, DtRule, OutputSpec, SchemeRun, StudySpec, Substeps, TimeSpec,
};

#[derive(Deserialize)]
struct KindOnly {
    case: KindMeta,
}
#[derive(Deserialize)]
struct KindMeta {
    kind: String,
}

/// A parsed, validated case.
pub struct Case {
    pub path: PathBuf,
    /// File stem: `slab` for `studies/slab.toml`.
    pub name: String,
    pub meta: CaseMeta,
    pub kind: Box<dyn CaseKind>,
    pub time: TimeSpec,
    pub n_pc: usize,
    pub study: StudySpec,
    pub output: OutputSpec,
    pub schemes: Vec<SchemeRun>,
    pub thresholds: Vec<crate::check::Bound>,
}

/// A case as the command line names it, `NAME`, `PATH`, or either with `:VARIANT`: the name or
/// path, and the variant (a colon followed by a path is part of the path).
pub fn split_spec(spec: &str) -> (&str, Option<&str>) {
    match spec.rsplit_once(':') {
        Some((a, v)) if !v.contains('/') && !v.is_empty() => (a, Some(v)),
        _ => (spec, None),
    }
}

/// Find a case file, a scalar case's or a flow benchmark's: an existing path, or a name in
/// `studies/` and then in `studies/flow/` (`-` and `_` alike: `mixing-layer` is
/// `studies/mixing_layer.toml`, `static-drop` is `studies/flow/static_drop.toml`).
pub fn locate(name_or_path: &str) -> Result<PathBuf> {
    let p = Path::new(name_or_path);
    if p.is_file() {
        return Ok(p.to_path_buf());
    }
    let dir = studies_dir();
    let candidate = dir.join(format!("{name_or_path}.toml"));
    for folder in [dir.clone(), dir.join("flow")] {
        for name in [name_or_path.to_string(), name_or_path.replace('-', "_")] {
            let p = folder.join(format!("{name}.toml"));
            if p.is_file() {
                return Ok(p);
            }
        }
    }
    // the case files and the flow benchmarks (`studies/flow/`)
    let stems = |d: &Path| -> Vec<String> {
        std::fs::read_dir(d)
            .map(|rd| {
                rd.filter_map(|e| e.ok())
                    .filter_map(|e| {
                        let p = e.path();
                        (p.extension().and_then(|x| x.to_str()) == Some("toml"))
                            .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
                    })
                    .filter(|s| s != "materials")
                    .collect()
            })
            .unwrap_or_default()
    };
    let mut known = stems(&dir);
    known.extend(stems(&dir.join("flow")));
    known.sort();
    bail!(
        "unknown case `{name_or_path}`: no such file, and no `{}`; cases in {}: {}",
        candidate.display(),
        dir.display(),
        if known.is_empty() { "none".into() } else { known.join(", ") }
    )
}

/// The `studies/` folder: beside the working directory, or the one this binary was built from.
pub fn studies_dir() -> PathBuf {
    let local = PathBuf::from("studies");
    if local.is_dir() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("studies")
    }
}

/// Read and validate a case: `NAME`, `PATH`, or either with `:VARIANT` for a file with
/// `[variants.*]` tables.
pub fn load(spec: &str) -> Result<Case> {
    load_with(spec, &[])
}

/// [`load`], then each `--param KEY=VALUE` set over the case file's tables
/// ([`crate::variant::set_params`]): `schemes.elpmp.c_n=1.0`, `time.factor=0.05`.
pub fn load_with(spec: &str, params: &[String]) -> Result<Case> {
    let (name_or_path, variant) = split_spec(spec);
    let path = locate(name_or_path)?;
    let text = std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))?;
    from_text(&path, &text, variant, params)
}

/// A case from the text of the case file at `path` (references are read relative to its
/// folder), with variant `variant` applied and `params` set over it.
pub fn from_text(path: &Path, text: &str, variant: Option<&str>, params: &[String]) -> Result<Case> {
    let path = path.to_path_buf();
    let mut text = text.to_string();
    let table: toml::Table = text.parse().map_err(|e| anyhow!("{}: {}", path.display(), e))?;
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let name = match (table.get("variants"), variant) {
        (Some(_), Some(v)) => {
            let resolved = crate::variant::apply(&path, table.clone(), v)?;
            text = toml::to_string(&resolved).map_err(|e| anyhow!("{}: variant `{v}`: {e}", path.display()))?;
            format!("{stem}-{v}")
        }
        (Some(_), None)
            if table.get("case").and_then(|c| c.get("base_runs")).and_then(|b| b.as_bool()) == Some(true) =>
        {
            let mut base = table.clone();
            base.remove("variants");
            text = toml::to_string(&base).map_err(|e| anyhow!("{}: {e}", path.display()))?;
            stem
        }
        (Some(vs), None) => bail!(
            "{}: case `{stem}` has a table `variants`; name one: {}",
            path.display(),
            vs.as_table()
                .map(|t| t.keys().map(|k| format!("{stem}:{k}")).collect::<Vec<_>>().join(", "))
                .unwrap_or_default()
        ),
        (None, Some(v)) => bail!("{}: case `{stem}` has no table `variants`, so `:{v}` names nothing", path.display()),
        (None, None) => stem,
    };
    if !params.is_empty() {
        let mut table: toml::Table = text.parse().map_err(|e| anyhow!("{}: {}", path.display(), e))?;
        crate::variant::set_params(&path, &mut table, params)?;
        text = toml::to_string(&table).map_err(|e| anyhow!("{}: {e}", path.display()))?;
    }
    let kind: KindOnly = toml::from_str(&text).map_err(|e| anyhow!("{}: {}", path.display(), e))?;
    let (common, kind) = cases::load(&kind.case.kind, &path, &text)?;
    let case = Case {
        path: common.path,
        name,
        meta: common.meta,
        kind,
        time: common.time,
        n_pc: common.n_pc,
        study: common.study,
        output: common.output,
        schemes: common.schemes,
        thresholds: common.thresholds,
    };
    case.check_resolutions(&format!("{}: key `study.resolutions`", case.path.display()), &case.study.resolutions)?;
    Ok(case)
}

impl Case {
    /// Refuse resolutions that cannot mean anything for this case: none, zero, one given twice,
    /// or one below the case's least ([`crate::cases::CaseKind::min_resolution`]); `what` names
    /// where they came from (`--resolutions`).
    pub fn check_resolutions(&self, what: &str, r: &[usize]) -> Result<()> {
        validate_resolutions(r).map_err(|e| anyhow!("{what}: {e}"))?;
        let (least, why) = self.kind.min_resolution();
        if let Some(n) = r.iter().find(|&&n| n < least) {
            bail!(
                "{what}: {} = {n} is below this case's least, {least} ({why}; {}): a run there would measure nothing",
                self.kind.resolution_name(),
                self.path.display()
            );
        }
        Ok(())
    }

    /// The scheme runs for `--schemes` (labels from the case file, or bare registry names).
    pub fn select_schemes(&self, wanted: Option<&[String]>) -> Result<Vec<SchemeRun>> {
        let Some(wanted) = wanted else {
            return Ok(self.schemes.iter().filter(|s| self.study.schemes.contains(&s.label)).cloned().collect());
        };
        wanted
            .iter()
            .map(|w| {
                if let Some(s) = self.schemes.iter().find(|s| &s.label == w) {
                    return Ok(s.clone());
                }
                if schemes::REGISTRY.iter().any(|e| e.name == w) {
                    return Ok(SchemeRun {
                        label: w.clone(),
                        scheme: w.clone(),
                        params: Params::new(),
                        substeps: Substeps::Auto { fraction: 1.0 },
                    });
                }
                bail!(
                    "unknown scheme `{w}`: not a label in {} ({}) nor a registered scheme ({})",
                    self.path.display(),
                    self.schemes.iter().map(|s| s.label.as_str()).collect::<Vec<_>>().join(", "),
                    schemes::REGISTRY.iter().map(|e| e.name).collect::<Vec<_>>().join(", ")
                )
            })
            .collect()
    }

    /// The time step for a mesh of cell size `dx` [s].
    pub fn dt(&self, dx: f64, alpha_max: f64, u_max: f64) -> Result<f64> {
        let dt = match self.time.rule {
            DtRule::Diffusive => {
                if alpha_max.is_nan() || alpha_max <= 0.0 {
                    bail!("{}: key `time.rule` = \"diffusive\" but no material conducts heat", self.path.display());
                }
                self.time.factor * dx * dx / alpha_max
            }
            DtRule::Advective => {
                if u_max.is_nan() || u_max <= 0.0 {
                    bail!("{}: key `time.rule` = \"advective\" but the flow is at rest", self.path.display());
                }
                self.time.factor * dx / u_max
            }
        };
        if !(dt.is_finite() && dt > 0.0) {
            bail!("{}: key `time.factor`: the time step {dt} s is not a positive number", self.path.display());
        }
        if !self.time.exact_outputs {
            return Ok(dt);
        }
        let t1 = self.time.outputs[0];
        let dt = t1 / (t1 / dt).ceil();
        for t in &self.time.outputs {
            let n = t / dt;
            if (n - n.round()).abs() > 1e-9 * n.max(1.0) {
                bail!(
                    "{}: key `time.exact_outputs`: output {t} s is not a whole multiple of the first ({t1} s)",
                    self.path.display()
                );
            }
        }
        Ok(dt)
    }
}

#[cfg(test)]
mod tests {
    use crate::cases::fixture::{committed, Fixture};

    fn refusal(name: &str, variant: Option<&str>, edit: impl Fn(String) -> String) -> String {
        let fx = Fixture::new(|_, t| t);
        let text = edit(committed(&format!("studies/{name}")));
        let r = super::from_text(&fx.case_path(name), &text, variant, &[]);
        format!("{:#}", r.err().expect("refused"))
    }

    /// `study.schemes = []` is refused at load, naming the key.
    #[test]
    fn empty_scheme_list_is_refused() {
        let e = refusal("gaussian.toml", Some("high"), |t| {
            let mut table: toml::Table = t.parse().unwrap();
            table["study"].as_table_mut().unwrap().insert("schemes".into(), toml::Value::Array(vec![]));
            toml::to_string(&table).unwrap()
        });
        assert!(e.contains("gaussian.toml") && e.contains("key `study.schemes` is empty"), "{e}");
    }

    /// Non-finite numbers are refused with the key named: a material, a factor, an output time
    /// and a scheme parameter.
    #[test]
    fn non_finite_values_are_refused() {
        for (from, to, key) in [
            ("k = 0.02587", "k = nan", "materials.air.k"),
            ("factor = 0.144", "factor = inf", "time.factor"),
            ("outputs = [15.9, 47.7, 175.0, 637.0]", "outputs = [15.9, 47.7, 175.0, nan]", "time.outputs"),
            ("length_x = 1.5", "length_x = -inf", "setup.length_x"),
            ("[schemes.elpmp]\nscheme = \"elpmp\"", "[schemes.elpmp]\nscheme = \"elpmp\"\nc_n = nan", "schemes.elpmp"),
        ] {
            let e = refusal("slab.toml", None, |t| {
                assert!(t.contains(from), "{from}");
                t.replacen(from, to, 1)
            });
            assert!(e.contains("slab.toml") && e.contains(key), "{to}: {e}");
        }
    }

    /// A `--param` sets a dotted key of the case file over it: a scheme's parameter as the
    /// file's own key would; a non-finite number, a key through a value that is not a table and
    /// a table the file lacks are refused, naming the parameter.
    #[test]
    fn params_set_the_case_files_keys() {
        let set = |p: &[&str]| super::load_with("slab", &p.iter().map(|s| s.to_string()).collect::<Vec<_>>());
        let c = set(&["schemes.elpmp.c_n=1.3", "study.figure_resolution=120"]).unwrap();
        let elpmp = c.schemes.iter().find(|s| s.label == "elpmp").unwrap();
        assert_eq!(elpmp.params.get("c_n"), Some(&schemes::Param::Num(1.3)));
        assert_eq!(c.study.figure_resolution, Some(120));
        assert_ne!(super::load("slab").unwrap().study.figure_resolution, Some(120));
        let e = format!("{:#}", set(&["schemes.elpmp.c_n=nan"]).err().expect("refused"));
        assert!(e.contains("c_n") && e.contains("finite"), "{e}");
        let e = format!("{:#}", set(&["schemes.elpmp.scheme.x=1"]).err().expect("refused"));
        assert!(e.contains("--param schemes.elpmp.scheme.x=1") && e.contains("not a table"), "{e}");
        let e = format!("{:#}", set(&["elpmp.c_n=1"]).err().expect("refused"));
        assert!(e.contains("no table `elpmp`") && e.contains("slab.toml"), "{e}");
    }
}
