//! Results are never replaced by surprise: the default output is `runs/CASE` (ignored by git),
//! a folder is replaced only by a study of the same case and runs (other runs need `--force`),
//! leftovers of an interrupted run are named, files are readable as the umask allows, and
//! `check CASE` reads the study this build wrote instead of running one unasked.

mod common;
use common::*;
use std::os::unix::fs::PermissionsExt;
use std::path::Path;

/// The binary run in `cwd` (the case files are found beside the binary's sources).
fn run_in(cwd: &Path, args: &[&str]) -> std::process::Output {
    bin().current_dir(cwd).args(args).output().expect("the binary runs")
}

const QUICK: [&str; 6] = ["study", "slab", "--resolutions", "30", "--schemes", "upwind"];

#[test]
fn the_default_output_is_runs_and_check_reads_it() {
    let d = tmp();
    let o = run_in(d.path(), &QUICK);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.path().join("runs/slab/summary.json").is_file(), "{}", stdout(&o));
    assert!(!d.path().join("reports").exists(), "a study wrote reports/ unasked");
    // `check slab` reads what this build just wrote (its Nx = 60 and 120 thresholds have no
    // run there: missing, exit 1), and says which file it read
    let o = run_in(d.path(), &["check", "slab"]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stderr(&o).contains("reading runs/slab/summary.json (written by this build)"), "{}", stderr(&o));
    assert!(stdout(&o).contains("upwind") && stdout(&o).contains("missing"), "{}", stdout(&o));
    // a summary written by another build is not read without --from
    let p = d.path().join("runs/slab/summary.json");
    let mut json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
    json["build"] = "elpmp-bench 0.0.0 (executable 0000000000000000)".into();
    std::fs::write(&p, json.to_string()).unwrap();
    let o = run_in(d.path(), &["check", "slab"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("written by elpmp-bench 0.0.0") && e.contains("--live") && e.contains("--from"), "{e}");
}

#[test]
fn a_folder_of_another_case_or_other_runs_is_not_replaced() {
    let d = tmp();
    let out = d.path().join("results");
    let o =
        run(&["study", "slab", "--resolutions", "30", "--schemes", "upwind,bquick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(out.join("summary.json")).unwrap();
    // another case: refused, both named, even with --force
    let o = run(&["study", "cellular", "--schemes", "upwind", "--out", out.to_str().unwrap(), "--force"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("case `slab`") && e.contains("`cellular`"), "{e}");
    // fewer runs of the same case: refused without --force, naming both sets
    let mut fewer = QUICK.to_vec();
    fewer.extend(["--out", out.to_str().unwrap()]);
    let o = run(&fewer);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("bquick@30 upwind@30") && e.contains("(upwind@30)") && e.contains("--force"), "{e}");
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before, "a refused run changed the results");
    // the same runs replace, and --force replaces with other runs
    let o =
        run(&["study", "slab", "--resolutions", "30", "--schemes", "upwind,bquick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    fewer.push("--force");
    let o = run(&fewer);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["summary"].as_array().unwrap().len(), 1);
}

/// A staging folder of a run that is gone is named by the next run; files are created with
/// the umask (0644 under 022), CSV and JSON as the PNGs.
#[test]
fn leftovers_are_named_and_files_follow_the_umask() {
    let d = tmp();
    let out = d.path().join("results");
    // 4194304 is above Linux's largest process id, so no running process has it
    std::fs::create_dir_all(d.path().join(".results.new-4194304")).unwrap();
    let cmd = format!(
        "umask 022; exec '{}' study slab --resolutions 30 --schemes upwind --out '{}'",
        env!("CARGO_BIN_EXE_elpmp-bench"),
        out.display()
    );
    let o =
        std::process::Command::new("sh").arg("-c").arg(&cmd).current_dir(env!("CARGO_MANIFEST_DIR")).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains(".results.new-4194304") && e.contains("interrupted run") && e.contains("rm -r"), "{e}");
    for f in ["summary.csv", "summary.json", "index.html", "series.csv"] {
        let mode = std::fs::metadata(out.join(f)).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "{f}: mode {mode:o}");
    }
    let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o755, "the folder: mode {mode:o}");
}
