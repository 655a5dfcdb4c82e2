//! Where a study's results may go: checked before any work starts.
//!
//! A results folder is replaced only by a study of the same case that writes the same runs
//! (scheme labels and resolutions) as the one it holds; other runs replace it only with
//! `--force`, a study of another case never does, and a folder with files but no
//! `summary.json` is never replaced. Staging and aside folders left by an interrupted run
//! (`.NAME.new-PID`, `.NAME.old-PID`) are found and named, with what to do about them.
//!
//! The default output is `runs/CASE` (ignored by git); the curated, committed results in
//! `reports/` are written only when `--out` names them.

use anyhow::{anyhow, bail, Context, Result};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The folder a study writes when `--out` is not given: `runs/NAME`.
pub fn default_out(name: &str) -> PathBuf {
    PathBuf::from("runs").join(name)
}

/// The runs a summary holds, as `LABEL@N` (`flow@N` for the rows of a flow benchmark, which
/// name no scheme).
pub fn runs_of(summary: &serde_json::Value) -> BTreeSet<String> {
    summary
        .get("summary")
        .and_then(|s| s.as_array())
        .map(|rows| {
            rows.iter()
                .map(|r| {
                    let scheme = r.get("scheme").and_then(|s| s.as_str()).unwrap_or("?");
                    let n = r.get("resolution").and_then(|n| n.as_u64()).map_or("?".to_string(), |n| n.to_string());
                    format!("{scheme}@{n}")
                })
                .collect()
        })
        .unwrap_or_default()
}

/// The runs of a study of `labels` at `resolutions`, as [`runs_of`] names them.
pub fn runs_named<'a>(labels: impl IntoIterator<Item = &'a str>, resolutions: &[usize]) -> BTreeSet<String> {
    labels.into_iter().flat_map(|l| resolutions.iter().map(move |n| format!("{l}@{n}"))).collect()
}

/// Compress a run set for a message: `elpmp@30,60 bquick@30`.
fn show(runs: &BTreeSet<String>) -> String {
    let mut by: Vec<(String, Vec<String>)> = Vec::new();
    for r in runs {
        let (l, n) = r.rsplit_once('@').unwrap_or((r, ""));
        match by.iter_mut().find(|(k, _)| k == l) {
            Some((_, v)) => v.push(n.to_string()),
            None => by.push((l.to_string(), vec![n.to_string()])),
        }
    }
    by.iter().map(|(l, v)| format!("{l}@{}", v.join(","))).collect::<Vec<_>>().join(" ")
}

/// Whether a study of `case` writing `runs` may write `out`: refused (naming both) when `out`
/// holds files but no study, a study of another case, or, without `force`, other runs.
/// Leftovers of interrupted runs beside `out` are named on stderr. Call it before the work.
pub fn check(out: &Path, case: &str, runs: &BTreeSet<String>, force: bool) -> Result<()> {
    for note in leftovers(out) {
        eprintln!("note: {note}");
    }
    if !out.exists() {
        return Ok(());
    }
    if !out.is_dir() {
        bail!("--out {}: exists and is not a folder", out.display());
    }
    let empty = std::fs::read_dir(out).with_context(|| format!("cannot read {}", out.display()))?.next().is_none();
    if empty {
        return Ok(());
    }
    let summary = out.join("summary.json");
    if !summary.is_file() {
        bail!(
            "{}: holds files but no summary.json, so it is not a study folder: refusing to replace it (choose another --out)",
            out.display()
        );
    }
    let text = std::fs::read_to_string(&summary).with_context(|| format!("cannot read {}", summary.display()))?;
    let old: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        anyhow!("{}: not a summary written by `study` ({e}): refusing to replace it", summary.display())
    })?;
    let old_case = old.get("case").and_then(|c| c.as_str()).unwrap_or("(none)");
    if old_case != case {
        bail!(
            "{}: holds a study of case `{old_case}`, and this is a study of `{case}`: refusing to replace it (choose another --out)",
            out.display()
        );
    }
    let old_runs = runs_of(&old);
    if &old_runs != runs && !force {
        bail!(
            "{}: holds a study of `{case}` with other runs ({}) than this one ({}): refusing to replace it; \
             give --force to replace it, or choose another --out",
            out.display(),
            show(&old_runs),
            show(runs)
        );
    }
    Ok(())
}

/// Folders an interrupted run left beside `out`: its staging folder (`.NAME.new-PID`,
/// incomplete) and the old results moved aside (`.NAME.old-PID`), each unless its process is
/// still running.
pub fn leftovers(out: &Path) -> Vec<String> {
    let Some(name) = out.file_name().map(|n| n.to_string_lossy().into_owned()) else { return Vec::new() };
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let Ok(rd) = std::fs::read_dir(parent) else { return Vec::new() };
    let mut found: Vec<(PathBuf, bool)> = rd
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let f = e.file_name().to_string_lossy().into_owned();
            let rest = f.strip_prefix(&format!(".{name}."))?;
            let (staging, pid) =
                if let Some(p) = rest.strip_prefix("new-") { (true, p) } else { (false, rest.strip_prefix("old-")?) };
            let pid = pid.split('-').next()?;
            let running = pid.parse::<u32>().is_ok_and(|p| p == std::process::id() || process_runs(p));
            (!running && e.path().is_dir()).then(|| (e.path(), staging))
        })
        .collect();
    found.sort();
    found
        .into_iter()
        .map(|(p, staging)| {
            if staging {
                format!(
                    "{} is the staging folder of an interrupted run of `{name}`: its files are incomplete; remove it (rm -r '{}')",
                    p.display(),
                    p.display()
                )
            } else {
                format!(
                    "{} holds the results that an interrupted run moved aside from {}: move it back if {} is missing, else remove it",
                    p.display(),
                    out.display(),
                    out.display()
                )
            }
        })
        .collect()
}

/// Whether process `pid` is running (Linux: /proc; elsewhere assumed not).
fn process_runs(pid: u32) -> bool {
    Path::new("/proc").join(pid.to_string()).exists()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study(dir: &Path, case: &str, rows: &[(&str, usize)]) {
        std::fs::create_dir_all(dir).unwrap();
        let rows: Vec<_> = rows.iter().map(|(s, n)| serde_json::json!({"scheme": s, "resolution": n})).collect();
        let json = serde_json::json!({"case": case, "overrides": [], "summary": rows});
        std::fs::write(dir.join("summary.json"), json.to_string()).unwrap();
    }

    /// The same case and runs replace; another case never does; other runs only with force;
    /// a folder of other files never.
    #[test]
    fn only_the_same_study_is_replaced() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("slab");
        let runs = runs_named(["elpmp", "bquick"], &[30, 60]);
        assert!(check(&out, "slab", &runs, false).is_ok(), "a new folder");
        study(&out, "slab", &[("elpmp", 30), ("elpmp", 60), ("bquick", 30), ("bquick", 60)]);
        assert!(check(&out, "slab", &runs, false).is_ok(), "the same runs");
        let e = check(&out, "gaussian-high", &runs, true).unwrap_err().to_string();
        assert!(e.contains("`slab`") && e.contains("`gaussian-high`"), "{e}");
        let fewer = runs_named(["bquick"], &[30]);
        let e = check(&out, "slab", &fewer, false).unwrap_err().to_string();
        assert!(e.contains("--force") && e.contains("bquick@30,60 elpmp@30,60") && e.contains("(bquick@30)"), "{e}");
        assert!(check(&out, "slab", &fewer, true).is_ok());
        let other = d.path().join("notes");
        std::fs::create_dir_all(&other).unwrap();
        std::fs::write(other.join("a.txt"), "x").unwrap();
        let e = check(&other, "slab", &runs, true).unwrap_err().to_string();
        assert!(e.contains("no summary.json"), "{e}");
    }

    /// A staging folder and an aside folder of a process that is gone are named; one of this
    /// process is not.
    #[test]
    fn leftovers_of_dead_runs_are_named() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("slab");
        // pid 4194304 is above Linux's largest (2^22), so no process has it
        std::fs::create_dir_all(d.path().join(".slab.new-4194304")).unwrap();
        std::fs::create_dir_all(d.path().join(".slab.old-4194304")).unwrap();
        std::fs::create_dir_all(d.path().join(format!(".slab.new-{}", std::process::id()))).unwrap();
        std::fs::create_dir_all(d.path().join(".other.new-4194304")).unwrap();
        let l = leftovers(&out);
        assert_eq!(l.len(), 2, "{l:?}");
        assert!(l[0].contains(".slab.new-4194304") && l[0].contains("incomplete"), "{l:?}");
        assert!(l[1].contains(".slab.old-4194304") && l[1].contains("moved aside"), "{l:?}");
    }

    /// When the old results cannot be moved aside, the old folder stays as it was and the
    /// error names the staging folder, which holds the complete new results.
    #[test]
    fn a_failed_swap_names_where_the_results_are() {
        let d = tempfile::tempdir().unwrap();
        let out = d.path().join("slab");
        study(&out, "slab", &[("elpmp", 30)]);
        let before = std::fs::read(out.join("summary.json")).unwrap();
        let aside = d.path().join(format!(".slab.old-{}", std::process::id()));
        let e = super::super::replace_folder(&out, |dir| {
            // a folder with files where the old results would be moved: the rename fails
            std::fs::create_dir_all(aside.join("x")).unwrap();
            std::fs::write(dir.join("summary.json"), "{}").unwrap();
            Ok(vec![dir.join("summary.json")])
        })
        .unwrap_err()
        .to_string();
        let staged = d.path().join(format!(".slab.new-{}", std::process::id()));
        assert!(e.contains(&staged.display().to_string()) && e.contains("complete"), "{e}");
        assert_eq!(std::fs::read(staged.join("summary.json")).unwrap(), b"{}");
        assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before, "the old results stay");
    }
}
