//! The study tools work on the flow benchmarks and the hot bubble as on the scheme cases:
//! `--schemes` (the hot bubble's), `--param` (recorded, and refused by `check`), `--vtk` (the
//! fraction field), and `check --junit` through the one `check`.

mod common;
use common::*;

/// `--param` changes the run, is recorded in the summary and on the page, and `check`
/// refuses the summary; `--vtk` writes the fraction at each snapshot, listed on the page.
#[test]
fn a_flow_study_takes_param_and_vtk() {
    let d = tmp();
    let out = d.path().join("h");
    let o = run(&[
        "study",
        "hysing:coarse",
        "--resolutions",
        "20",
        "--param",
        "flow.sigma=20.0",
        "--vtk",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["overrides"], serde_json::json!(["flow.sigma=20.0"]));
    assert_eq!(json["command"], "elpmp-bench study hysing:coarse --resolutions 20 --param flow.sigma=20.0");
    assert_eq!(json["summary"][0]["scheme"], "flow");
    // the committed summary of the case file's sigma (24.5) at the same resolution differs
    let committed: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/hysing-coarse/summary.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let at20 = |v: &serde_json::Value| {
        v["summary"].as_array().unwrap().iter().find(|r| r["resolution"] == 20).unwrap()["circularity_min"]
            .as_f64()
            .unwrap()
    };
    assert_ne!(at20(&json), at20(&committed), "--param did not reach the solver");
    let c = run(&["check", "hysing:coarse", "--from", out.to_str().unwrap()]);
    assert_eq!(c.status.code(), Some(2), "{}", stderr(&c));
    assert!(stderr(&c).contains("--param flow.sigma=20.0"), "{}", stderr(&c));
    assert!(out.join("vtk_20/f_0.vti").is_file() && out.join("vtk_20/f.pvd").is_file());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("href=\"vtk_20/f.pvd\"") && html.contains("Run with --param flow.sigma=20.0"));
    // a bad key is refused naming it, before anything runs
    for (param, says) in
        [("flow.sigmaa=3", "unknown field `sigmaa`"), ("nosuch.x=1", "no table `nosuch`"), ("flow.sigma", "KEY=VALUE")]
    {
        let o = run(&["study", "hysing:coarse", "--param", param, "--out", d.path().join("x").to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{param}");
        assert!(stderr(&o).contains(says), "{param}: {}", stderr(&o));
    }
}

/// `--schemes` runs a subset of the hot bubble's schemes, whose rows alone the summary holds
/// beside the solver's; a benchmark without schemes takes none but `flow`.
#[test]
fn a_hot_bubble_study_takes_schemes() {
    let d = tmp();
    let out = d.path().join("b");
    let o = run(&["study", "bubble:tiny", "--schemes", "bquick,upwind", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rows: Vec<&str> = json["summary"].as_array().unwrap().iter().map(|r| r["scheme"].as_str().unwrap()).collect();
    assert_eq!(rows, ["flow", "bquick", "upwind"]);
    let o = run(&["study", "bubble:tiny", "--schemes", "bquick,nosuch", "--out", d.path().join("x").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--schemes nosuch: not a scheme of"), "{}", stderr(&o));
    let o = run(&["study", "hysing:coarse", "--schemes", "elpmp", "--out", d.path().join("y").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("runs the two-phase solver alone"), "{}", stderr(&o));
}

/// A flow study estimated to take longer than `--max-hours` is refused before anything runs
/// (not even its fingerprint's short study), naming the estimate and the committed run it is
/// scaled from; `--plan` gives each job's estimate.
#[test]
fn a_flow_study_that_would_take_too_long_is_refused_before_it_starts() {
    let d = tmp();
    let out = d.path().join("b");
    let o = run(&["study", "bubble", "--resolutions", "16", "--max-hours", "1", "--out", out.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("would take about") && e.contains("reports/bubble at 8") && e.contains("--max-hours 1"), "{e}");
    assert!(!e.contains("fingerprint"), "it ran something first: {e}");
    assert!(!out.exists());
    let o = run(&["study", "bubble", "--resolutions", "8,16", "--plan"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let plan: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let jobs = plan["jobs"].as_array().unwrap();
    let s: Vec<f64> = jobs.iter().map(|j| j["estimated_s"].as_f64().unwrap()).collect();
    // the committed run at 8 itself, and from it 16 with 8 times the cells and twice the steps
    assert!((s[1] / s[0] - 16.0).abs() < 1e-9, "{s:?}");
    assert!(jobs[1]["estimate_basis"].as_str().unwrap().contains("bubble at 8"), "{plan}");
}
