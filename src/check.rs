//! `elpmp-bench check`: every threshold of a case against a study's summary.
//!
//! A threshold names a scheme (a `[schemes.*]` label), a [`Metric`], a bound (`max`, `min`, or
//! both for a band) and where the bound comes from (`why`). It holds at one `resolution`, or,
//! without one, at every resolution of the case's `study.resolutions` (an order: at every one
//! but the coarsest). A threshold whose value is missing, not measured or not a number fails:
//! it is never skipped.
//!
//! Every threshold says what its verdict proves ([`Kind`]): `verify` against a reference
//! independent of the code, `claim` of a law, or `regress`, a band around a value the code
//! itself produced, which guards change and proves nothing. `check` counts and judges each
//! kind apart.

use crate::cases::keys::{Key, KeyTable};
use crate::metrics::Metric;
use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use std::path::Path;

/// What a threshold's verdict proves.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// Against a reference independent of the code (analytic, FEM, a published benchmark, an
    /// experiment), the bound fixed from the reference's uncertainty and the discretisation
    /// error expected at that resolution, never from the measured value.
    Verify,
    /// A law the scheme must keep whatever it measures: conservation, bounds, variance, an
    /// order from theory with a stated margin, an unbounded scheme seen to overshoot.
    Claim,
    /// A band around a value the code itself produced: it guards change and proves nothing.
    Regress,
}

impl Kind {
    pub const ALL: [Kind; 3] = [Kind::Verify, Kind::Claim, Kind::Regress];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Verify => "verify",
            Kind::Claim => "claim",
            Kind::Regress => "regress",
        }
    }
}

/// How many verdicts of each kind there are and how many of them hold, in one line:
/// `verify 7 (7 ok), claim 12 (11 ok, 1 FAILED), regress 0`.
pub fn kind_counts(verdicts: impl Iterator<Item = (Kind, bool)>) -> String {
    let mut n = [(0usize, 0usize); 3];
    for (k, pass) in verdicts {
        let i = Kind::ALL.iter().position(|x| *x == k).expect("a kind of Kind::ALL");
        n[i].0 += 1;
        n[i].1 += usize::from(pass);
    }
    Kind::ALL
        .iter()
        .zip(n)
        .map(|(k, (all, ok))| match all {
            0 => format!("{} 0", k.name()),
            _ if ok == all => format!("{} {all} ({ok} ok)", k.name()),
            _ => format!("{} {all} ({ok} ok, {} FAILED)", k.name(), all - ok),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The message for a threshold without a `kind`.
pub fn kind_missing(at: &str) -> anyhow::Error {
    anyhow!(
        "{at}: key `kind` is missing: say what the bound proves: `verify` (against a reference independent of the code, \
         the bound fixed from the reference's uncertainty), `claim` (a law: conservation, bounds, an order from theory) \
         or `regress` (a band around the code's own value)"
    )
}

/// One `[[threshold]]` of a case file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Threshold {
    /// What the verdict proves (required; optional here so that its absence is refused in words).
    pub kind: Option<Kind>,
    pub scheme: String,
    /// The resolution it holds at; absent: every resolution the study runs.
    pub resolution: Option<usize>,
    pub metric: String,
    pub max: Option<f64>,
    pub min: Option<f64>,
    /// Where the bound comes from (measurement, margin).
    pub why: String,
}

/// What a bound measures: a [`Metric`] of a scheme's study, or a metric of a two-phase run
/// (the solver's, under scheme `flow`, or a scheme's temperature riding on it) by its name.
#[derive(Clone, Debug, PartialEq)]
pub enum Measure {
    Metric(Metric),
    Named { name: String, doc: String },
}

impl Measure {
    /// The summary key it is read from.
    pub fn name(&self) -> &str {
        match self {
            Measure::Metric(m) => m.name(),
            Measure::Named { name, .. } => name,
        }
    }

    /// What it means, with its unit.
    pub fn doc(&self) -> &str {
        match self {
            Measure::Metric(m) => m.doc(),
            Measure::Named { doc, .. } => doc,
        }
    }

    /// Whether it compares a resolution with the next coarser one (an observed order).
    pub fn is_order(&self) -> bool {
        matches!(self, Measure::Metric(m) if m.is_order())
    }
}

/// What a case's `[[threshold]]` may measure: the [`Measure`] that (`scheme`, `metric`) names,
/// or why it names none (the words after "key `metric`: ").
pub type Resolve<'a> = dyn Fn(&str, &str) -> std::result::Result<Measure, String> + 'a;

/// [`Resolve`] of a scheme case: a [`Metric`] of the summary, whatever the scheme.
pub fn scheme_metric(_scheme: &str, metric: &str) -> std::result::Result<Measure, String> {
    Metric::from_name(metric)
        .map(Measure::Metric)
        .ok_or_else(|| format!("unknown metric `{metric}`; known: {}", Metric::names()))
}

/// A threshold at one resolution, as `check` evaluates it.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    pub kind: Kind,
    pub scheme: String,
    pub resolution: usize,
    pub metric: Measure,
    pub max: Option<f64>,
    pub min: Option<f64>,
    pub why: String,
}

impl Bound {
    /// Whether `value` lies within the bound (a missing or non-finite value never does).
    pub fn holds(&self, value: Option<f64>) -> bool {
        match value {
            Some(v) if v.is_finite() => self.max.is_none_or(|m| v <= m) && self.min.is_none_or(|m| v >= m),
            _ => false,
        }
    }
}

/// Check the thresholds of a case file (`file`, for messages) against its scheme labels, what
/// each may measure (`resolve`) and its resolutions, and expand each into its bounds, one per
/// resolution it holds at.
pub fn expand(
    file: &str,
    thresholds: &[Threshold],
    labels: &[&str],
    resolutions: &[usize],
    resolve: &Resolve,
) -> Result<Vec<Bound>> {
    let mut sorted = resolutions.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    let mut bounds = Vec::new();
    for (i, t) in thresholds.iter().enumerate() {
        let at = format!("{file}: threshold {} ({} {})", i + 1, t.scheme, t.metric);
        let kind = t.kind.ok_or_else(|| kind_missing(&at))?;
        if !labels.contains(&t.scheme.as_str()) {
            bail!("{at}: key `scheme` = `{}` is not one of this case's schemes ({})", t.scheme, labels.join(", "));
        }
        let metric = resolve(&t.scheme, &t.metric).map_err(|e| anyhow!("{at}: key `metric`: {e}"))?;
        if t.max.is_none() && t.min.is_none() {
            bail!("{at}: give key `max`, key `min` or both");
        }
        for (key, v) in [("max", t.max), ("min", t.min)] {
            if v.is_some_and(|v| !v.is_finite()) {
                bail!("{at}: key `{key}` must be a finite number");
            }
        }
        if let (Some(lo), Some(hi)) = (t.min, t.max) {
            if lo > hi {
                bail!("{at}: key `min` = {lo} is above key `max` = {hi}");
            }
        }
        if t.why.trim().is_empty() {
            bail!("{at}: key `why` must say where the bound comes from");
        }
        let at_resolutions: Vec<usize> = match t.resolution {
            Some(n) if sorted.contains(&n) => vec![n],
            Some(n) => bail!(
                "{at}: key `resolution` = {n} is not one of `study.resolutions` ({sorted:?}): the study would never measure it"
            ),
            // an order compares a resolution with the next coarser one
            None if metric.is_order() => sorted.iter().skip(1).copied().collect(),
            None => sorted.clone(),
        };
        if at_resolutions.is_empty() {
            bail!(
                "{at}: key `metric` = `{}`: an order needs at least two resolutions in key `study.resolutions`",
                t.metric
            );
        }
        if metric.is_order() && at_resolutions.first() == sorted.first() {
            bail!("{at}: key `resolution`: an order is not defined at the coarsest resolution {}", sorted[0]);
        }
        bounds.extend(at_resolutions.into_iter().map(|n| Bound {
            kind,
            scheme: t.scheme.clone(),
            resolution: n,
            metric: metric.clone(),
            max: t.max,
            min: t.min,
            why: t.why.clone(),
        }));
    }
    Ok(bounds)
}

/// One bound's verdict.
#[derive(Debug)]
pub struct Verdict {
    pub bound: Bound,
    pub value: Option<f64>,
    pub pass: bool,
}

/// A metric value of (scheme, resolution), or None when absent or not measured.
pub type Lookup<'a> = dyn Fn(&str, usize, &Measure) -> Option<f64> + 'a;

pub fn evaluate(bounds: &[Bound], lookup: &Lookup) -> Vec<Verdict> {
    bounds
        .iter()
        .map(|b| {
            let value = lookup(&b.scheme, b.resolution, &b.metric);
            Verdict { bound: b.clone(), value, pass: b.holds(value) }
        })
        .collect()
}

/// Read the `summary.json` that `study` wrote into `dir`, refusing one of another case than
/// `case` or one made with `--param` overrides.
pub fn read_summary(dir: &Path, case: &str) -> Result<serde_json::Value> {
    let p = dir.join("summary.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {} (run `study` first)", p.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", p.display()))?;
    match v.get("case").and_then(|c| c.as_str()) {
        Some(c) if c == case => {}
        Some(c) => bail!("{}: a summary of case `{c}`, not of `{case}`: check `{c}` against it, or point --from at a study of `{case}`", p.display()),
        None => bail!("{}: key `case` is missing: not a summary written by `study`", p.display()),
    }
    match v.get("overrides").and_then(|o| o.as_array()) {
        Some(o) if o.is_empty() => {}
        Some(o) => bail!(
            "{}: the study ran with --param {}: its numbers are not the case file's, and its thresholds do not apply",
            p.display(),
            o.iter().filter_map(|x| x.as_str()).collect::<Vec<_>>().join(" ")
        ),
        None => bail!("{}: key `overrides` is missing (written by an older `study`): run the study again", p.display()),
    }
    if !v.get("summary").is_some_and(|s| s.is_array()) {
        bail!("{}: key `summary` is missing or not a list", p.display());
    }
    Ok(v)
}

/// The folder of the study of case `name` that this build wrote ([`crate::build::identity`]):
/// `runs/NAME`, else `reports/NAME`, whichever holds one, run with no `--param`. Refused,
/// naming what each folder holds and what to do, when neither does (`spec`: the case as the
/// user named it).
pub fn own_study(name: &str, spec: &str) -> Result<std::path::PathBuf> {
    let this = crate::build::identity()?;
    let mut seen = Vec::new();
    for dir in [crate::report::destination::default_out(name), Path::new("reports").join(name)] {
        let p = dir.join("summary.json");
        let Ok(text) = std::fs::read_to_string(&p) else {
            seen.push(format!("{}: none", p.display()));
            continue;
        };
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else {
            seen.push(format!("{}: not a summary", p.display()));
            continue;
        };
        let case = v.get("case").and_then(|c| c.as_str()).unwrap_or("(none)");
        let build = v.get("build").and_then(|b| b.as_str());
        let overrides = v.get("overrides").and_then(|o| o.as_array()).map_or(0, |o| o.len());
        if case != name {
            seen.push(format!("{}: a study of `{case}`", p.display()));
        } else if build != Some(this.as_str()) {
            seen.push(format!("{}: written by {}", p.display(), build.unwrap_or("a build that did not record itself")));
        } else if overrides > 0 {
            seen.push(format!("{}: run with --param", p.display()));
        } else {
            eprintln!("check {spec}: reading {} (written by this build)", p.display());
            return Ok(dir);
        }
    }
    bail!(
        "check {spec}: no study of `{name}` written by this build ({this}) to read ({}): run `elpmp-bench study {spec}` \
         first, give --from DIR to read a study written by any build, or --live to run what the thresholds need now",
        seen.join("; ")
    )
}

/// The value of `metric` for (`scheme`, `resolution`) in a summary read by [`read_summary`].
pub fn lookup_json(v: &serde_json::Value, scheme: &str, resolution: usize, metric: &Measure) -> Option<f64> {
    v.get("summary")?
        .as_array()?
        .iter()
        .find(|r| {
            r.get("scheme").and_then(|s| s.as_str()) == Some(scheme)
                && r.get("resolution").and_then(|n| n.as_u64()) == Some(resolution as u64)
        })?
        .get(metric.name())?
        .as_f64()
}

/// (within bounds, exceeded or missing).
pub fn counts(verdicts: &[Verdict]) -> (usize, usize) {
    let failed = verdicts.iter().filter(|v| !v.pass).count();
    (verdicts.len() - failed, failed)
}

/// Digits after the point that tell a band's two ends (and a value against them) apart: 4, or
/// more for a band narrow against its size (a `verify` band of round-off width), at most 15.
fn band_digits(min: Option<f64>, max: Option<f64>) -> usize {
    match (min, max) {
        (Some(lo), Some(hi)) if hi > lo && lo.is_finite() && hi.is_finite() => {
            let rel = hi.abs().max(lo.abs()) / (hi - lo);
            (rel.log10().ceil() as usize + 1).clamp(4, 15)
        }
        _ => 4,
    }
}

/// The table `check` prints, with its closing count line.
pub fn table(title: &str, verdicts: &[Verdict]) -> String {
    let mut s = format!("check {title}\n");
    s += &format!(
        "{:<8} {:<18} {:>6} {:<26} {:>12} {:>26}  {}\n",
        "kind", "scheme", "N", "metric", "value", "bound", "status"
    );
    for v in verdicts {
        let b = &v.bound;
        let p = band_digits(b.min, b.max);
        let bound = match (b.min, b.max) {
            (Some(lo), Some(hi)) => format!("in [{lo:.p$e}, {hi:.p$e}]"),
            (None, Some(m)) => format!("<= {m:.p$e}"),
            (Some(m), None) => format!(">= {m:.p$e}"),
            (None, None) => "none".into(),
        };
        let value = v.value.map(|x| format!("{x:.p$e}")).unwrap_or_else(|| "missing".into());
        s += &format!(
            "{:<8} {:<18} {:>6} {:<26} {:>12} {:>26}  {}\n",
            b.kind.name(),
            b.scheme,
            b.resolution,
            b.metric.name(),
            value,
            bound,
            if v.pass { "ok" } else { "FAIL" }
        );
    }
    let (ok, failed) = counts(verdicts);
    s += &format!("thresholds: {ok} within bounds, {failed} exceeded or missing\n");
    s += &format!("by kind: {}\n", kind_counts(verdicts.iter().map(|v| (v.bound.kind, v.pass))));
    s
}

/// `s` with the five XML special characters escaped.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;").replace('\'', "&apos;")
}

/// One bound as a JUnit test case: its class (`case.scheme`), its name, and for a bound that
/// does not hold the failure message and text.
#[derive(Clone, Debug, PartialEq)]
pub struct JunitCase {
    pub class: String,
    pub name: String,
    pub failure: Option<(String, String)>,
}

/// A scheme case's verdicts as JUnit test cases: one per bound (`kind: scheme N=resolution
/// metric`),
/// with the measured value, the bound and where the bound comes from for each that fails.
pub fn junit_cases(case: &str, verdicts: &[Verdict]) -> Vec<JunitCase> {
    verdicts
        .iter()
        .map(|v| {
            let b = &v.bound;
            let failure = (!v.pass).then(|| {
                let bound = match (b.min, b.max) {
                    (Some(lo), Some(hi)) => format!("in [{lo:e}, {hi:e}]"),
                    (None, Some(m)) => format!("<= {m:e}"),
                    (Some(m), None) => format!(">= {m:e}"),
                    (None, None) => "none".into(),
                };
                let value = v.value.map_or("missing".to_string(), |x| format!("{x:e}"));
                (format!("measured {value}, bound {bound}"), format!("{}: {}", b.metric.doc(), b.why))
            });
            JunitCase {
                class: format!("{case}.{}", b.scheme),
                name: format!("{}: {} N={} {}", b.kind.name(), b.scheme, b.resolution, b.metric.name()),
                failure,
            }
        })
        .collect()
}

/// Test cases as JUnit XML, for CI dashboards: one `testsuite` per case, one `testcase` per
/// bound, a `failure` for each bound that does not hold.
pub fn junit(suites: &[(String, Vec<JunitCase>)]) -> String {
    let total: usize = suites.iter().map(|(_, v)| v.len()).sum();
    let failures = |v: &[JunitCase]| v.iter().filter(|c| c.failure.is_some()).count();
    let failed: usize = suites.iter().map(|(_, v)| failures(v)).sum();
    let mut x = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    x += &format!("<testsuites name=\"elpmp-bench check\" tests=\"{total}\" failures=\"{failed}\">\n");
    for (case, cases) in suites {
        x += &format!(
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{}\">\n",
            xml_escape(case),
            cases.len(),
            failures(cases)
        );
        for c in cases {
            let (class, name) = (xml_escape(&c.class), xml_escape(&c.name));
            match &c.failure {
                None => x += &format!("    <testcase classname=\"{class}\" name=\"{name}\"/>\n"),
                Some((message, text)) => {
                    x += &format!(
                        "    <testcase classname=\"{class}\" name=\"{name}\">\n      <failure type=\"threshold\" message=\"{}\">{}</failure>\n    </testcase>\n",
                        xml_escape(message),
                        xml_escape(text)
                    )
                }
            }
        }
        x += "  </testsuite>\n";
    }
    x += "</testsuites>\n";
    x
}

/// `[[threshold]]` of a scalar case file, for the case-file reference ([`crate::cases::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable {
        table: "[[threshold]]",
        kinds: "every case and flow benchmark",
        fields: crate::cases::keys::fields::<Threshold>(),
        keys: THRESHOLD_KEYS,
    }
}

// src/check.rs: Threshold (one [[threshold]] entry of a case file or a flow benchmark file); deny_unknown_fields, no renames, no flatten.
// max/min carry the metric's own unit (% of delta T for *_pct, K for overshoot_max_k, SI for a flow metric); unit "-" below stands for that.
const THRESHOLD_KEYS: &[Key] = &[
    Key { name: "kind", unit: "", default: "required", meaning: "what the verdict proves: verify (against a reference independent of the code, bound from its uncertainty), claim (a law: conservation, bounds, an order from theory) or regress (a band around the code's own value)" },
    Key { name: "scheme", unit: "", default: "required", meaning: "scheme label the bound applies to: a [schemes.LABEL] label; in a flow benchmark `flow` (the two-phase solver's metrics) or, for hot-bubble, a heat.run label" },
    Key { name: "resolution", unit: "-", default: "every resolution", meaning: "resolution the bound holds at; must be one of study.resolutions; none: every resolution, or every but the coarsest for an order" },
    Key { name: "metric", unit: "", default: "required", meaning: "summary metric name of the scheme, e.g. linf_final_pct, order_linf; for `flow` a benchmark metric, or one with `_err_pct` whose base has a [reference] value; for a hot-bubble scheme METRIC or METRIC@T* at an output time; an order needs two resolutions and is not defined at the coarsest" },
    Key { name: "max", unit: "-", default: "none", meaning: "upper bound on the metric; must be finite and not below min; give max, min or both" },
    Key { name: "min", unit: "-", default: "none", meaning: "lower bound on the metric; must be finite and not above max; give max, min or both" },
    Key { name: "why", unit: "", default: "required", meaning: "where the bound comes from (measurement, margin); must not be blank" },
];

#[cfg(test)]
mod tests {
    use super::*;

    /// A narrow band prints with the digits that tell its ends apart; a wide one with 4.
    #[test]
    fn narrow_bands_print_their_ends_apart() {
        assert_eq!(band_digits(Some(27.503041880059), Some(27.503043880059)), 9);
        assert_eq!(band_digits(Some(1.0), Some(2.0)), 4);
        assert_eq!(band_digits(None, Some(1e-12)), 4);
        let (lo, hi) = (27.503041880059f64, 27.503043880059f64);
        let p = band_digits(Some(lo), Some(hi));
        assert_ne!(format!("{lo:.p$e}"), format!("{hi:.p$e}"));
    }

    fn t(scheme: &str, resolution: Option<usize>, metric: &str, min: Option<f64>, max: Option<f64>) -> Threshold {
        Threshold {
            kind: Some(Kind::Regress),
            scheme: scheme.into(),
            resolution,
            metric: metric.into(),
            max,
            min,
            why: "measured".into(),
        }
    }

    const LABELS: &[&str] = &["a", "b"];

    #[test]
    fn a_threshold_without_resolution_holds_at_every_resolution() {
        let b = expand("f", &[t("a", None, "linf_final_pct", None, Some(1.0))], LABELS, &[60, 30, 120], &scheme_metric)
            .unwrap();
        assert_eq!(b.iter().map(|b| b.resolution).collect::<Vec<_>>(), vec![30, 60, 120]);
        let o = expand("f", &[t("a", None, "order_linf", Some(1.0), None)], LABELS, &[60, 30, 120], &scheme_metric)
            .unwrap();
        assert_eq!(o.iter().map(|b| b.resolution).collect::<Vec<_>>(), vec![60, 120]);
        let one = expand("f", &[t("b", Some(60), "l2_final_pct", None, Some(1.0))], LABELS, &[30, 60], &scheme_metric)
            .unwrap();
        assert_eq!(one.len(), 1);
        assert_eq!(
            (one[0].resolution, &one[0].metric, one[0].scheme.as_str()),
            (60, &Measure::Metric(Metric::L2Final), "b")
        );
        assert_eq!(one[0].why, "measured");
        // a band may be a single value
        let exact =
            expand("f", &[t("a", Some(30), "order_linf", Some(2.0), Some(2.0))], LABELS, &[15, 30], &scheme_metric)
                .unwrap();
        assert_eq!((exact[0].min, exact[0].max), (Some(2.0), Some(2.0)));
    }

    #[test]
    fn bad_thresholds_are_refused_naming_the_key() {
        let err = |th: Threshold, res: &[usize]| {
            expand("case.toml", &[th], LABELS, res, &scheme_metric).unwrap_err().to_string()
        };
        assert!(err(t("a", None, "linf", None, Some(1.0)), &[30]).contains("unknown metric `linf`"));
        assert!(err(t("c", None, "linf_final_pct", None, Some(1.0)), &[30])
            .contains("key `scheme` = `c` is not one of this case's schemes (a, b)"));
        assert!(err(t("a", None, "linf_final_pct", None, None), &[30]).contains("give key `max`, key `min` or both"));
        assert!(err(t("a", None, "linf_final_pct", None, Some(f64::NAN)), &[30]).contains("key `max`"));
        assert!(err(t("a", None, "linf_final_pct", Some(f64::INFINITY), None), &[30]).contains("key `min`"));
        assert!(err(t("a", None, "linf_final_pct", Some(2.0), Some(1.0)), &[30]).contains("above key `max`"));
        assert!(err(t("a", Some(45), "linf_final_pct", None, Some(1.0)), &[30, 60]).contains("`resolution` = 45"));
        assert!(err(t("a", Some(30), "order_linf", Some(1.0), None), &[30, 60]).contains("coarsest"));
        assert!(err(t("a", None, "order_linf", Some(1.0), None), &[30]).contains("two resolutions"));
        let mut no_kind = t("a", None, "linf_final_pct", None, Some(1.0));
        no_kind.kind = None;
        assert!(err(no_kind, &[30]).contains("threshold 1 (a linf_final_pct): key `kind` is missing"));
        let mut no_why = t("a", None, "linf_final_pct", None, Some(1.0));
        no_why.why = " ".into();
        assert!(err(no_why, &[30]).contains("key `why`"));
        assert!(err(t("a", None, "linf", None, Some(1.0)), &[30]).starts_with("case.toml: threshold 1 (a linf)"));
    }

    #[test]
    fn a_bound_holds_only_for_a_finite_value_inside_it() {
        let b = |min, max| Bound {
            kind: Kind::Claim,
            scheme: "a".into(),
            resolution: 1,
            metric: Measure::Metric(Metric::LinfFinal),
            max,
            min,
            why: String::new(),
        };
        let upper = b(None, Some(1.0));
        assert!(upper.holds(Some(1.0)) && upper.holds(Some(-5.0)));
        assert!(!upper.holds(Some(1.0 + 1e-15)));
        let lower = b(Some(1.0), None);
        assert!(lower.holds(Some(1.0)) && !lower.holds(Some(1.0 - 1e-15)));
        let band = b(Some(1.0), Some(2.0));
        assert!(band.holds(Some(1.5)) && !band.holds(Some(0.5)) && !band.holds(Some(2.5)));
        for v in [None, Some(f64::NAN), Some(f64::INFINITY), Some(f64::NEG_INFINITY)] {
            assert!(!upper.holds(v) && !lower.holds(v) && !band.holds(v), "{v:?} must fail");
        }
    }

    #[test]
    fn junit_names_every_bound_and_each_failure() {
        let bounds = expand(
            "f",
            &[
                t("a", None, "linf_final_pct", None, Some(1.0)),
                t("b", Some(60), "energy_drift_max", Some(0.0), Some(1e-12)),
            ],
            LABELS,
            &[30, 60],
            &scheme_metric,
        )
        .unwrap();
        let lookup = |s: &str, n: usize, _: &Measure| {
            if s == "a" && n == 60 {
                Some(1.5)
            } else if s == "b" {
                None
            } else {
                Some(0.5)
            }
        };
        let v = evaluate(&bounds, &lookup);
        let x = junit(&[("slab<&>".to_string(), junit_cases("slab<&>", &v))]);
        assert!(x.contains(r#"<testsuites name="elpmp-bench check" tests="3" failures="2">"#), "{x}");
        assert!(x.contains(r#"<testsuite name="slab&lt;&amp;&gt;" tests="3" failures="2">"#), "{x}");
        assert!(
            x.contains(r#"<testcase classname="slab&lt;&amp;&gt;.a" name="regress: a N=30 linf_final_pct"/>"#),
            "{x}"
        );
        assert!(x.contains(r#"message="measured 1.5e0, bound &lt;= 1e0""#), "{x}");
        assert!(x.contains(r#"message="measured missing, bound in [0e0, 1e-12]""#), "{x}");
        assert_eq!(x.matches("<testcase ").count(), 3);
        assert_eq!(x.matches("<failure ").count(), 2);
    }

    #[test]
    fn evaluate_looks_up_each_bound_and_counts() {
        let bounds = expand(
            "f",
            &[t("a", None, "linf_final_pct", None, Some(1.0)), t("b", Some(60), "energy_drift_max", None, Some(1e-12))],
            LABELS,
            &[30, 60],
            &scheme_metric,
        )
        .unwrap();
        let lookup = |s: &str, n: usize, m: &Measure| match (s, n, m.name()) {
            ("a", 30, "linf_final_pct") => Some(0.5),
            ("a", 60, "linf_final_pct") => Some(1.5),
            ("b", 60, "energy_drift_max") => None,
            _ => Some(0.0),
        };
        let v = evaluate(&bounds, &lookup);
        assert_eq!(v.iter().map(|v| v.pass).collect::<Vec<_>>(), vec![true, false, false]);
        assert_eq!(v[0].value, Some(0.5));
        assert_eq!(counts(&v), (1, 2));
        let text = table("x", &v);
        assert!(text.contains("missing") && text.contains("FAIL") && text.contains(" ok\n"), "{text}");
        assert!(
            text.ends_with(
                "thresholds: 1 within bounds, 2 exceeded or missing\nby kind: verify 0, claim 0, regress 3 (1 ok, 2 FAILED)\n"
            ),
            "{text}"
        );
        let all_but_one =
            evaluate(&[bounds[0].clone(), bounds[0].clone(), bounds[0].clone(), bounds[1].clone()], &lookup);
        assert_eq!(counts(&all_but_one), (3, 1));
    }

    fn summary_dir(json: &str) -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        std::fs::write(d.path().join("summary.json"), json).unwrap();
        d
    }

    #[test]
    fn a_summary_of_another_case_or_with_overrides_is_refused() {
        let ok = r#"{"case": "slab", "overrides": [], "summary": [{"scheme": "a", "resolution": 30, "linf_final_pct": 0.25, "l2_final_pct": null}]}"#;
        let d = summary_dir(ok);
        let v = read_summary(d.path(), "slab").unwrap();
        assert_eq!(lookup_json(&v, "a", 30, &Measure::Metric(Metric::LinfFinal)), Some(0.25));
        assert_eq!(lookup_json(&v, "a", 30, &Measure::Metric(Metric::L2Final)), None);
        assert_eq!(lookup_json(&v, "a", 60, &Measure::Metric(Metric::LinfFinal)), None);
        assert_eq!(lookup_json(&v, "b", 30, &Measure::Metric(Metric::LinfFinal)), None);
        let e = read_summary(d.path(), "gaussian-high").unwrap_err().to_string();
        assert!(e.contains("case `slab`, not of `gaussian-high`"), "{e}");
        let d = summary_dir(&ok.replace("[]", r#"["schemes.elpmp.c_n=1.0"]"#));
        let e = read_summary(d.path(), "slab").unwrap_err().to_string();
        assert!(e.contains("--param schemes.elpmp.c_n=1.0"), "{e}");
        for bad in [
            r#"{"overrides": [], "summary": []}"#,
            r#"{"case": "slab", "summary": []}"#,
            r#"{"case": "slab", "overrides": []}"#,
        ] {
            assert!(read_summary(summary_dir(bad).path(), "slab").is_err(), "{bad}");
        }
        assert!(read_summary(summary_dir("{").path(), "slab").unwrap_err().to_string().contains("summary.json"));
    }
}
