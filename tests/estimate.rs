//! A scalar study's time estimate (`study --plan`, `estimated_s` per job, on one thread) against
//! the wall time its committed run recorded, for the particle schemes whose residual-velocity
//! closure pushes at every step: the Hill sphere's strained two-phase arrangement and the
//! cellular flow. Each job of a committed study ran beside one other on the study's two
//! threads, so its wall time stands for about one core's seconds. Both numbers are fixed (the
//! estimate is the registry's constants, the wall time the committed one), so the test does not
//! depend on the machine it runs on; a rerun of the committed study on another machine moves it.

mod common;

use common::{run, stderr, stdout};
use std::path::Path;

/// Each named job's estimate over its committed wall time.
fn ratios(report: &str, schemes: &[&str]) -> Vec<(String, f64)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports").join(report).join("summary.json");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&root).unwrap()).unwrap();
    let command: Vec<&str> = summary["command"].as_str().unwrap().split_whitespace().skip(1).collect();
    let o = run(&[&["--threads", "1"], &command[..], &["--plan"]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let plan: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let mut out = Vec::new();
    for row in summary["summary"].as_array().unwrap() {
        let scheme = row["scheme"].as_str().unwrap();
        if !schemes.contains(&scheme) {
            continue;
        }
        let id = format!("{scheme}@{}", row["resolution"]);
        let job = plan["jobs"].as_array().unwrap().iter().find(|j| j["id"] == id.as_str()).unwrap();
        out.push((id, job["estimated_s"].as_f64().unwrap() / row["wall_s"].as_f64().unwrap()));
    }
    out
}

/// The closure's pushes are counted (a volume sum and a push per iteration where the flow
/// strains the particles): measured 0.69 to 2.36 on the Hill sphere at Nx = 36, 48, 72 and 0.90
/// to 1.04 on the cellular flow at 32 and 64. Before they were counted, 0.03 to 0.23 on the Hill
/// sphere and 0.04 on the cellular flow, which this test refuses.
#[test]
fn the_closure_schemes_estimates_are_within_a_factor_4_of_their_committed_runs() {
    let mut all = ratios("hill_sphere", &["elpmp", "elpmp-current", "elpmp-series"]);
    all.extend(ratios("cellular", &["elpmp"]));
    assert_eq!(all.len(), 11);
    for (id, r) in &all {
        assert!((0.25..=4.0).contains(r), "{id}: estimate {r:.2} times the committed wall time ({all:?})");
    }
}
