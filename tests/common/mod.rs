//! Helpers for the end-to-end tests: run the CLI, derive case files from the committed ones.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_elpmp-bench"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("the binary runs")
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A fresh temporary folder that lives as long as the returned guard.
pub fn tmp() -> tempfile::TempDir {
    tempfile::Builder::new().prefix("elpmp-test-").tempdir().expect("temp dir")
}

pub fn studies(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("studies").join(format!("{name}.toml"))
}

/// The committed case file `name` with `edit` applied to its TOML table, written into `dir`.
pub fn derived_case(dir: &Path, name: &str, edit: impl FnOnce(&mut toml::Table)) -> PathBuf {
    let text = std::fs::read_to_string(studies(name)).expect("case file");
    let mut table: toml::Table = text.parse().expect("case file parses");
    absolutise(&mut table, studies(name).parent().unwrap());
    edit(&mut table);
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, toml::to_string(&table).expect("serialises")).expect("write case");
    p
}

/// Paths in a case file are relative to its folder: make them absolute for a copy elsewhere.
fn absolutise(t: &mut toml::Table, dir: &Path) {
    for (_, v) in t.iter_mut() {
        match v {
            toml::Value::String(s) if s.starts_with("../") => *s = dir.join(&*s).display().to_string(),
            toml::Value::Table(inner) => absolutise(inner, dir),
            _ => {}
        }
    }
}

/// Keep only the thresholds for which `keep` holds.
pub fn filter_thresholds(t: &mut toml::Table, keep: impl Fn(&toml::Table) -> bool) {
    if let Some(toml::Value::Array(a)) = t.get_mut("threshold") {
        a.retain(|v| v.as_table().is_some_and(&keep));
    }
}

pub fn set(t: &mut toml::Table, section: &str, key: &str, v: toml::Value) {
    t.get_mut(section).and_then(|s| s.as_table_mut()).expect("section").insert(key.into(), v);
}

/// Read a CSV file into header + rows.
pub fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let h = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r.records().map(|x| x.unwrap().iter().map(String::from).collect()).collect();
    (h, rows)
}

pub fn column(h: &[String], name: &str) -> usize {
    h.iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name} in {h:?}"))
}

/// Every row of series.csv: relative energy drift <= 1e-12 for every scheme, overshoot
/// <= 1e-12 K for every scheme that claims boundedness (summary.csv says which). A scheme that
/// makes no claim must be seen to overshoot somewhere, or the case does not test boundedness.
pub fn assert_every_step_conserves_and_bounds(dir: &std::path::Path) -> usize {
    let (hs, summary) = read_csv(&dir.join("summary.csv"));
    let claim = column(&hs, "claims_bounded");
    let bounded = |label: &str| summary.iter().any(|r| r[0] == label && r[claim] == "true");
    let (h, rows) = read_csv(&dir.join("series.csv"));
    let (drift, over, step) = (column(&h, "energy_rel_drift"), column(&h, "overshoot_K"), column(&h, "step"));
    let mut unbounded_overshoot = 0.0f64;
    for r in &rows {
        let (d, o): (f64, f64) = (r[drift].parse().unwrap(), r[over].parse().unwrap());
        let at = format!("{}: step {} of {} {}", dir.display(), r[step], r[0], r[1]);
        assert!(d <= 1e-12, "{at}: energy drift {d}");
        if bounded(&r[0]) {
            assert!(o <= 1e-12, "{at}: overshoot {o} K");
        } else {
            unbounded_overshoot = unbounded_overshoot.max(o);
        }
    }
    if summary.iter().any(|r| r[claim] == "false") {
        assert!(unbounded_overshoot > 1e-6, "{}: the unbounded scheme never overshot", dir.display());
    }
    rows.len()
}
