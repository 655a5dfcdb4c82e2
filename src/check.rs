//! `elpmp-bench check`: every threshold of a case against a study's summary. A threshold
//! whose run is missing from the summary fails; it is never skipped.

use crate::case::{Case, Threshold};
use anyhow::{anyhow, Context, Result};
use std::path::Path;

/// One threshold's verdict.
#[derive(Debug)]
pub struct Verdict {
    pub threshold: Threshold,
    pub value: Option<f64>,
    pub pass: bool,
}

/// A metric value of (scheme, resolution), or None when absent or not a number.
pub type Lookup<'a> = dyn Fn(&str, usize, &str) -> Option<f64> + 'a;

pub fn evaluate(thresholds: &[Threshold], lookup: &Lookup) -> Vec<Verdict> {
    thresholds
        .iter()
        .map(|t| {
            let value = lookup(&t.scheme, t.resolution, &t.metric).filter(|v| v.is_finite());
            let pass = match value {
                None => false,
                Some(v) => t.max.is_none_or(|m| v <= m) && t.min.is_none_or(|m| v >= m),
            };
            Verdict { threshold: t.clone(), value, pass }
        })
        .collect()
}

/// Read the metrics of a `summary.json` written by `study`.
pub fn read_summary(dir: &Path) -> Result<serde_json::Value> {
    let p = dir.join("summary.json");
    let text =
        std::fs::read_to_string(&p).with_context(|| format!("cannot read {} (run `study` first)", p.display()))?;
    serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", p.display()))
}

pub fn lookup_json(v: &serde_json::Value, scheme: &str, resolution: usize, metric: &str) -> Option<f64> {
    v.get("summary")?
        .as_array()?
        .iter()
        .find(|r| {
            r.get("scheme").and_then(|s| s.as_str()) == Some(scheme)
                && r.get("resolution").and_then(|n| n.as_u64()) == Some(resolution as u64)
        })?
        .get(metric)?
        .as_f64()
}

/// The table `check` prints.
pub fn table(case: &Case, verdicts: &[Verdict]) -> String {
    let mut s = format!("check {} ({})\n", case.name, case.path.display());
    s += &format!("{:<18} {:>6} {:<22} {:>12} {:>14}  {}\n", "scheme", "N", "metric", "value", "bound", "status");
    for v in verdicts {
        let t = &v.threshold;
        let bound = match (t.max, t.min) {
            (Some(m), _) => format!("<= {m:.4e}"),
            (_, Some(m)) => format!(">= {m:.4e}"),
            _ => unreachable!("validated when the case was read"),
        };
        let value = v.value.map(|x| format!("{x:.4e}")).unwrap_or_else(|| "missing".into());
        s += &format!(
            "{:<18} {:>6} {:<22} {:>12} {:>14}  {}\n",
            t.scheme,
            t.resolution,
            t.metric,
            value,
            bound,
            if v.pass { "ok" } else { "FAIL" }
        );
    }
    let failed = verdicts.iter().filter(|v| !v.pass).count();
    s += &format!("thresholds: {} within bounds, {} exceeded or missing\n", verdicts.len() - failed, failed);
    s
}
