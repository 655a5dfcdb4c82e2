//! The verdict path end to end: `check` fails a threshold whose value is exceeded, missing or
//! not a number, refuses a summary that is not of the case it checks, and `study` replaces its
//! output folder as a whole.

mod common;
use common::*;
use std::path::Path;

/// `reports/<case>/summary.json` copied into `root/<case>/`, with `edit` applied to its JSON.
fn copy_summary(root: &Path, case: &str, edit: impl FnOnce(&mut serde_json::Value)) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports").join(case).join("summary.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(src).unwrap()).unwrap();
    edit(&mut v);
    std::fs::create_dir_all(root.join(case)).unwrap();
    std::fs::write(root.join(case).join("summary.json"), serde_json::to_string(&v).unwrap()).unwrap();
}

/// The row of (scheme, resolution) in a summary.
fn row<'a>(v: &'a mut serde_json::Value, scheme: &str, n: u64) -> &'a mut serde_json::Value {
    v["summary"].as_array_mut().unwrap().iter_mut().find(|r| r["scheme"] == scheme && r["resolution"] == n).unwrap()
}

/// The committed slab summary passes its thresholds; the same with one value beyond its bound,
/// or with the value missing (`null`, which is also what a NaN becomes in JSON), fails with
/// exit 1 and the count says so.
#[test]
fn check_fails_an_exceeded_or_missing_value() {
    let d = tmp();
    let root = d.path();
    let from = root.join("slab");
    copy_summary(root, "slab", |_| {});
    let o = run(&["check", "slab", "--from", from.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains(" 0 exceeded or missing"), "{}", stdout(&o));

    // the value is held by a regression band and by the second implementation's verify bound
    copy_summary(root, "slab", |v| row(v, "bquick", 120)["linf_final_pct"] = 1.0.into());
    let o = run(&["check", "slab", "--from", from.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    for kind in ["verify", "regress"] {
        assert!(
            stdout(&o)
                .lines()
                .any(|l| l.starts_with(kind) && l.contains("bquick") && l.contains("120") && l.ends_with("FAIL")),
            "{kind}: {}",
            stdout(&o)
        );
    }
    assert!(stdout(&o).contains(" 2 exceeded or missing"), "{}", stdout(&o));

    copy_summary(root, "slab", |v| row(v, "elpmp", 60)["energy_drift_max"] = serde_json::Value::Null);
    let o = run(&["check", "slab", "--from", from.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).lines().any(|l| l.contains("energy_drift_max") && l.contains("missing")), "{}", stdout(&o));

    // a run the thresholds name is absent from the summary
    copy_summary(root, "slab", |v| v["summary"].as_array_mut().unwrap().retain(|r| r["resolution"] != 30));
    let o = run(&["check", "slab", "--from", from.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
}

/// `check --all` counts every threshold of every case, and fails when one case's does.
#[test]
fn check_all_counts_and_fails_with_one_case() {
    let o = run(&["check", "--all"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    let total = out.lines().find(|l| l.starts_with("all cases (")).unwrap_or_default().to_string();
    assert!(
        total.starts_with("all cases (from their studies): ") && total.ends_with(", 0 exceeded or missing"),
        "{total}"
    );
    // and the same verdicts by kind, each kind judged apart: every one holds
    let kinds = out.lines().last().unwrap_or_default();
    assert!(kinds.starts_with("by kind (from their studies): verify "), "{kinds}");
    assert!(!kinds.contains("FAILED") && kinds.contains("claim ") && kinds.contains("regress "), "{kinds}");

    let d = tmp();
    let root = d.path().join("reports");
    for e in std::fs::read_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("reports")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if Path::new(env!("CARGO_MANIFEST_DIR")).join("reports").join(&name).join("summary.json").is_file() {
            copy_summary(&root, &name, |_| {});
        }
    }
    copy_summary(&root, "cellular", |v| row(v, "elpmp", 64)["consistency_max"] = 0.5.into());
    let o = run(&["check", "--all", "--from", root.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let out = stdout(&o);
    let total = out.lines().find(|l| l.starts_with("all cases (")).unwrap_or_default();
    assert!(total.ends_with(", 1 exceeded or missing"), "{total}");
    // the failure is counted under its kind
    let kinds = out.lines().last().unwrap_or_default();
    assert_eq!(kinds.matches("FAILED").count(), 1, "{kinds}");
    let o = run(&["check", "--all", "--live", "--skip", "no-such-case"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-case"), "{}", stderr(&o));
}

/// A summary of another case, or of a run with `--param` overrides, is refused naming both.
#[test]
fn check_refuses_a_summary_of_another_case_or_run() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports");
    let o = run(&["check", "gaussian:high", "--from", committed.join("gaussian-zero").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}{}", stdout(&o), stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("`gaussian-zero`") && e.contains("`gaussian-high`"), "{e}");

    let d = tmp();
    copy_summary(d.path(), "slab", |v| v["overrides"] = serde_json::json!(["schemes.elpmp.c_n=1.0"]));
    let o = run(&["check", "slab", "--from", d.path().join("slab").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}{}", stdout(&o), stderr(&o));
    assert!(stderr(&o).contains("--param schemes.elpmp.c_n=1.0"), "{}", stderr(&o));
}

/// A study replaces its output folder as a whole: nothing of an earlier study stays beside the
/// new files; a folder that is not a study's is never replaced.
#[test]
fn a_study_replaces_its_folder_as_a_whole() {
    let d = tmp();
    let out = d.path().join("slab");
    let o = run(&["study", "slab", "--resolutions", "30", "--schemes", "elpmp,bquick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("fig3_linf_time_bquick.png").is_file());
    // fewer schemes than the folder holds: a replacement asked for with --force
    let o =
        run(&["study", "slab", "--resolutions", "30", "--schemes", "elpmp", "--out", out.to_str().unwrap(), "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.join("fig3_linf_time_elpmp.png").is_file());
    assert!(
        !out.join("fig3_linf_time_bquick.png").exists(),
        "a figure of the earlier study was left beside the new one"
    );
    let left: Vec<_> = std::fs::read_dir(d.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left, vec![std::ffi::OsString::from("slab")], "staging or old folders left behind: {left:?}");

    let mine = d.path().join("notes");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("todo.txt"), "mine").unwrap();
    let o = run(&["study", "slab", "--resolutions", "30", "--schemes", "elpmp", "--out", mine.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("not a study folder"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(mine.join("todo.txt")).unwrap(), "mine");
}

/// `check --junit` writes JUnit XML a parser reads: one test case per bound, and the failing
/// bound of a tampered summary as a failure with the measured value and its bound.
#[test]
fn check_writes_junit_a_parser_reads() {
    let d = tmp();
    copy_summary(d.path(), "slab", |v| row(v, "bquick", 120)["linf_final_pct"] = 1.0.into());
    let xml = d.path().join("check.xml");
    let from = d.path().join("slab");
    let o = run(&["check", "slab", "--from", from.to_str().unwrap(), "--junit", xml.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    let text = std::fs::read_to_string(&xml).unwrap();
    let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    let cases: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("testcase")).collect();
    let bounds = stdout(&o).lines().filter(|l| l.ends_with(" ok") || l.ends_with(" FAIL")).count();
    assert_eq!(cases.len(), bounds);
    assert_eq!(root.attribute("tests"), Some(bounds.to_string().as_str()));
    // the tampered value fails its regression band and its verify bound
    assert_eq!(root.attribute("failures"), Some("2"));
    let failed: Vec<_> = cases.iter().filter(|c| c.children().any(|n| n.has_tag_name("failure"))).collect();
    let names: Vec<_> = failed.iter().filter_map(|c| c.attribute("name")).collect();
    assert_eq!(names, ["regress: bquick N=120 linf_final_pct", "verify: bquick N=120 linf_final_pct"]);
    let f = failed[0].children().find(|n| n.has_tag_name("failure")).unwrap();
    assert_eq!(f.attribute("message"), Some("measured 1e0, bound <= 4.794e-2"));
    assert!(f.text().unwrap_or_default().contains("+5 %"), "{:?}", f.text());
    let f = failed[1].children().find(|n| n.has_tag_name("failure")).unwrap();
    assert!(
        f.attribute("message").unwrap_or_default().starts_with("measured 1e0, bound"),
        "{:?}",
        f.attribute("message")
    );
    assert!(f.text().unwrap_or_default().contains("fv_slab.py"), "{:?}", f.text());
}
