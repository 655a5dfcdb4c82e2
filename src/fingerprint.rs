//! Committed results that cannot go stale: every study records the untimed values of a short
//! study of the same case (its fingerprint), made by the same build in the same process; `check
//! --fingerprints` runs each committed summary's short study again and fails, naming the
//! command that regenerates the summary, when a value differs by a bit.
//!
//! The short study is the case file's `study.short` variant (with the same schemes), run first,
//! or else the same study at its coarsest resolution, whose rows the study itself computes: it
//! records them, and the check's run of the short study on its own tells whether a row depends
//! on the resolutions beside it. A change that moves a number of the full study moves
//! one of the short study's too wherever the short study runs the same code (each scheme, the
//! case's set-up, the flow); one that moves only what the coarsest resolution does not reach
//! (a finer grid's own code path) goes unseen, and that is the check's limit.

use serde_json::Value;

/// The summary keys a run writes differently from another run of the same study: wall time
/// and what is computed from it (as `workflow/timed-fields.json` lists them for `summary.json`;
/// a test holds the two equal).
pub const TIMED: &[&str] = &[
    "wall_s",
    "ms_per_step",
    "seconds_per_step",
    "cells_per_s",
    "vof_s",
    "curvature_s",
    "momentum_s",
    "viscous_s",
    "pressure_s",
];

/// `v` without its [`TIMED`] keys, at any depth (an object left empty goes too).
fn untimed(v: &Value) -> Option<Value> {
    match v {
        Value::Object(o) => {
            let kept: serde_json::Map<String, Value> = o
                .iter()
                .filter(|(k, _)| !TIMED.contains(&k.as_str()))
                .filter_map(|(k, x)| untimed(x).map(|x| (k.clone(), x)))
                .collect();
            (!kept.is_empty()).then_some(Value::Object(kept))
        }
        Value::Array(a) => Some(Value::Array(a.iter().filter_map(untimed).collect())),
        x => Some(x.clone()),
    }
}

/// The fingerprint of a study from its `summary.json`: every row of its summary, its timed
/// keys left out.
pub fn values(summary_json: &Value) -> Value {
    summary_json.get("summary").and_then(untimed).unwrap_or(Value::Array(Vec::new()))
}

/// What a study records as its fingerprint.
pub enum Record {
    /// Nothing (a study that is itself a fingerprint's, or one `check --live` wrote).
    None,
    /// Its own rows (at `resolution`, or all): the short study `command` is the study itself
    /// or its coarsest resolution.
    Own { command: String, resolution: Option<usize> },
    /// The short study's, run before it: `{command, values}`.
    Of(Value),
}

impl Record {
    /// The `fingerprint` entry of a `summary.json` whose text is `summary_json` (without it).
    pub fn entry(&self, summary_json: &Value) -> Option<Value> {
        match self {
            Record::None => None,
            Record::Own { command, resolution } => {
                let mut v = values(summary_json);
                if let (Some(n), Some(rows)) = (resolution, v.as_array_mut()) {
                    rows.retain(|r| r.get("resolution").and_then(|x| x.as_u64()) == Some(*n as u64));
                }
                Some(serde_json::json!({"command": command, "values": v}))
            }
            Record::Of(v) => Some(v.clone()),
        }
    }
}

/// The short study of a study (`study` arguments after `study`): `spec` the case as given
/// (`FILE` or `FILE:VARIANT`), `short` its case file's `study.short` variant if any, `schemes`
/// the labels the study ran (none where the case has no schemes to choose), `resolutions` those
/// it ran, `params` its `--param`s.
pub fn short_args(
    spec: &str,
    short: Option<&str>,
    schemes: Option<&[String]>,
    resolutions: &[usize],
    params: &[String],
) -> Vec<String> {
    let mut a = Vec::new();
    match short {
        Some(v) => {
            let file = spec.rsplit_once(':').map_or(spec, |(f, _)| f);
            a.push(format!("{file}:{v}"));
        }
        None => {
            a.push(spec.to_string());
            let coarsest = resolutions.iter().min().map_or(String::new(), |n| n.to_string());
            a.extend(["--resolutions".to_string(), coarsest]);
        }
    }
    if let Some(s) = schemes {
        a.extend(["--schemes".to_string(), s.join(",")]);
    }
    for p in params {
        a.extend(["--param".to_string(), p.clone()]);
    }
    a
}

/// The values at which two fingerprints differ, as `ROW KEY: recorded R, now N` (at most
/// `limit`, then a count of the rest); empty when they are the same bit for bit.
pub fn differences(recorded: &Value, now: &Value, limit: usize) -> Vec<String> {
    let mut out = Vec::new();
    let (Some(a), Some(b)) = (recorded.as_array(), now.as_array()) else {
        return vec!["the fingerprint is not a list of summary rows".into()];
    };
    let row_name = |r: &Value| {
        let s = r.get("scheme").and_then(|s| s.as_str()).unwrap_or("?");
        let n = r.get("resolution").map_or("?".to_string(), |n| n.to_string());
        format!("{s} N={n}")
    };
    if a.len() != b.len() {
        out.push(format!("{} rows recorded, {} now", a.len(), b.len()));
    }
    for (x, y) in a.iter().zip(b) {
        let (Some(ox), Some(oy)) = (x.as_object(), y.as_object()) else { continue };
        let mut keys: Vec<&String> = ox.keys().chain(oy.keys()).collect();
        keys.sort();
        keys.dedup();
        for k in keys {
            let (p, q) = (ox.get(k), oy.get(k));
            if p != q {
                let show = |v: Option<&Value>| v.map_or("absent".to_string(), |v| v.to_string());
                out.push(format!("{} {k}: recorded {}, now {}", row_name(x), show(p), show(q)));
            }
        }
    }
    if out.len() > limit {
        let rest = out.len() - limit;
        out.truncate(limit);
        out.push(format!("and {rest} more"));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn timed_keys_are_those_the_workflow_drops() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("workflow/timed-fields.json");
        let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let listed: Vec<&str> =
            v["fields"]["summary.json"].as_array().unwrap().iter().map(|x| x.as_str().unwrap()).collect();
        assert_eq!(listed, TIMED);
    }

    #[test]
    fn the_fingerprint_is_the_untimed_rows_and_any_bit_tells() {
        let s = json!({"case": "x", "summary": [
            {"scheme": "flow", "resolution": 20, "a": 0.1, "wall_s": 3.0, "times": {"vof_s": 1.0, "wall_s": 2.0}},
            {"scheme": "elpmp", "resolution": 20, "b": null, "seconds_per_step": 0.5},
        ]});
        let f = values(&s);
        assert_eq!(
            f,
            json!([{"scheme": "flow", "resolution": 20, "a": 0.1}, {"scheme": "elpmp", "resolution": 20, "b": null}])
        );
        assert!(differences(&f, &f, 10).is_empty());
        let mut g = f.clone();
        g[0]["a"] = json!(f64::from_bits(0.1f64.to_bits() + 1));
        let d = differences(&f, &g, 10);
        assert_eq!(d, ["flow N=20 a: recorded 0.1, now 0.10000000000000002"]);
        g[1]["c"] = json!(1.0);
        assert_eq!(differences(&f, &g, 1), ["flow N=20 a: recorded 0.1, now 0.10000000000000002", "and 1 more"]);
        assert_eq!(differences(&f, &json!([]), 10)[0], "2 rows recorded, 0 now");
    }

    #[test]
    fn the_short_study_is_the_short_variant_or_the_coarsest_resolution() {
        let s = |v: &[String]| v.join(" ");
        assert_eq!(s(&short_args("slab", None, None, &[60, 30, 120], &[])), "slab --resolutions 30");
        let schemes = ["elpmp".to_string(), "bquick".to_string()];
        let params = ["schemes.elpmp.c_n=1.0".to_string()];
        assert_eq!(
            s(&short_args("gaussian:high", None, Some(&schemes), &[45, 90], &params)),
            "gaussian:high --resolutions 45 --schemes elpmp,bquick --param schemes.elpmp.c_n=1.0"
        );
        assert_eq!(s(&short_args("bubble", Some("tiny"), None, &[8], &[])), "bubble:tiny");
        assert_eq!(s(&short_args("mixing_layer:full", Some("coarse"), None, &[192], &[])), "mixing_layer:coarse");
    }
}
