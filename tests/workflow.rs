//! A study split into jobs (`study --plan`, `study --only`), each job its own process, then
//! `merge`: the same files as one `study` process, byte for byte, but for what measures the
//! run itself (`timed`); the same `check` verdicts.

mod common;

use common::{run, stderr, stdout, tmp};
use std::path::Path;

/// What differs between two processes running the same study: wall time, what is computed
/// from it, and the thread count the runs had, as (file, columns or JSON keys), from
/// workflow/timed-fields.json (which workflow/compare.py reads too). Nothing else may differ.
fn timed() -> Vec<(String, Vec<String>)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("workflow/timed-fields.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let fields = v["fields"].as_object().unwrap();
    fields
        .iter()
        .map(|(f, c)| (f.clone(), c.as_array().unwrap().iter().map(|s| s.as_str().unwrap().to_string()).collect()))
        .collect()
}

/// A file's bytes without the [`timed`] fields: those CSV columns dropped, those JSON keys'
/// lines dropped (the writer puts one key on a line).
fn untimed(name: &str, bytes: &[u8]) -> Vec<u8> {
    let timed = timed();
    let Some((_, fields)) = timed.iter().find(|(n, _)| n == name) else { return bytes.to_vec() };
    let text = String::from_utf8(bytes.to_vec()).expect("UTF-8");
    let kept: Vec<String> = if name.ends_with(".json") {
        text.split('\n')
            .filter(|l| !fields.iter().any(|f| l.trim_start().starts_with(&format!("\"{f}\":"))))
            .map(String::from)
            .collect()
    } else {
        let header: Vec<&str> = text.split('\n').next().unwrap_or("").split(',').collect();
        let drop: Vec<usize> =
            fields.iter().map(|f| header.iter().position(|h| h == f).expect("a timed column")).collect();
        text.split('\n')
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| !drop.contains(i))
                    .map(|(_, c)| c)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    kept.join("\n").into_bytes()
}

/// Every file under `dir` (sub-folders such as `vtk/` included), as paths relative to it.
fn listing(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_string_lossy().into_owned());
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// The files of `a` and `b` that differ beyond the [`timed`] fields (and names in one only).
fn differences(a: &Path, b: &Path) -> Vec<String> {
    let (la, lb) = (listing(a), listing(b));
    let mut d: Vec<String> =
        la.iter().filter(|n| !lb.contains(n)).chain(lb.iter().filter(|n| !la.contains(n))).cloned().collect();
    for name in la.iter().filter(|n| lb.contains(n)) {
        let (x, y) = (std::fs::read(a.join(name)).unwrap(), std::fs::read(b.join(name)).unwrap());
        if untimed(name, &x) != untimed(name, &y) {
            d.push(name.clone());
        }
    }
    d
}

fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    stdout(&o)
}

/// `study` with `args` in one process on 2 threads, and as its plan's jobs (`ids`) on 1
/// thread each, merged: every file is the same but for the [`timed`] fields (which are there and
/// differ, so dropping them is what makes them equal); `check` gives the same verdicts.
fn split_equals_single(args: &[&str], ids: &[&str], command: &str) {
    let dir = tmp();
    let (single, parts, merged) = (dir.path().join("single"), dir.path().join("parts"), dir.path().join("merged"));
    let (single_s, parts_s, merged_s) = (single.to_str().unwrap(), parts.to_str().unwrap(), merged.to_str().unwrap());
    let study = [&["study"], args].concat();
    ok(&[&["--threads", "2"], &study[..], &["--out", single_s]].concat());
    let plan: serde_json::Value =
        serde_json::from_str(&ok(&[&study[..], &["--plan", "--parts", parts_s, "--out", merged_s]].concat())).unwrap();
    let jobs = plan["jobs"].as_array().unwrap();
    assert_eq!(jobs.iter().map(|j| j["id"].as_str().unwrap()).collect::<Vec<_>>(), ids);
    assert_eq!(plan["study_command"], command);
    // each job as the plan says (less the program, which the test's binary stands for)
    for j in jobs {
        let argv: Vec<&str> = j["argv"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
        ok(&[&["--threads", "1"], &argv[1..]].concat());
        assert!(Path::new(j["part"].as_str().unwrap()).is_file());
    }
    let merge: Vec<&str> = plan["merge"]["argv"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
    ok(&merge[1..]);
    assert!(listing(&single).len() > 15);
    // a --vtk study's files reach the merged folder too
    assert_eq!(listing(&single).iter().any(|n| n.ends_with(".pvd")), args.contains(&"--vtk"));
    assert_eq!(differences(&single, &merged), Vec::<String>::new());
    let raw = |n: &str| std::fs::read(single.join(n)).unwrap() != std::fs::read(merged.join(n)).unwrap();
    assert!(raw("timing.csv") && raw("summary.json"));
    let case = args[0];
    let check = |from: &str| run(&["check", case, "--from", from]);
    let (a, b) = (check(single_s), check(merged_s));
    assert_eq!((a.status.code(), stdout(&a)), (b.status.code(), stdout(&b)));
    assert!(stdout(&a).contains("bquick"), "{}", stdout(&a));
}

/// The slab: a job per scheme and resolution.
#[test]
fn a_planned_slab_study_merged_equals_the_single_process_study() {
    split_equals_single(
        &["slab", "--resolutions", "30,60", "--schemes", "elpmp,bquick"],
        &["elpmp@30", "elpmp@60", "bquick@30", "bquick@60"],
        "elpmp-bench study slab --resolutions 30,60 --schemes elpmp,bquick",
    );
}

/// With `--vtk` the jobs carry the flag and their mesh states, and the merged study writes the
/// same VTK files, byte for byte.
#[test]
fn a_planned_study_with_vtk_merged_writes_the_same_vtk_files() {
    split_equals_single(
        &["slab", "--resolutions", "30", "--schemes", "elpmp,bquick", "--vtk"],
        &["elpmp@30", "bquick@30"],
        "elpmp-bench study slab --resolutions 30 --schemes elpmp,bquick --vtk",
    );
}

/// The mixing layer: its schemes share the solved flow, a job per resolution (flow and mesh
/// fields come through the parts too).
#[test]
fn a_planned_mixing_layer_study_merged_equals_the_single_process_study() {
    split_equals_single(
        &["mixing_layer:coarse", "--resolutions", "16,24"],
        &["@16", "@24"],
        "elpmp-bench study mixing_layer:coarse --resolutions 16,24 --schemes elpmp,sph,bquick,quick,upwind",
    );
}

/// A part merged as another case, an unknown job, `--parts` without a plan: exit 2 with
/// the file, job or flag named.
#[test]
fn split_study_misuse_exits_2_naming_what() {
    let dir = tmp();
    let parts = dir.path().join("p");
    let p = parts.to_str().unwrap();
    let study = ["study", "slab", "--resolutions", "30", "--schemes", "upwind"];
    ok(&[&study[..], &["--only", "upwind@30", "--parts", p]].concat());
    let part = parts.join("upwind@30.part");
    let o = run(&["merge", "cellular", part.to_str().unwrap(), "--out", dir.path().join("m").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("upwind@30.part: a part of case `slab`, not of `cellular`"), "{}", stderr(&o));
    let o = run(&[&study[..], &["--only", "upwind@90", "--parts", p]].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--only `upwind@90`: no such job") && stderr(&o).contains("jobs: upwind@30"),
        "{}",
        stderr(&o)
    );
    let o = run(&[&study[..], &["--parts", p]].concat());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--parts"), "{}", stderr(&o));
}

/// A study killed after some of its jobs finished, started again, takes those jobs from its
/// resume folder and writes the files of the study never interrupted, but for the [`timed`]
/// fields; the resume folder is gone once the results are written.
#[test]
fn an_interrupted_study_resumed_equals_the_uninterrupted_one() {
    let dir = tmp();
    let (whole, resumed) = (dir.path().join("whole"), dir.path().join("resumed"));
    let args = ["study", "slab", "--resolutions", "30,60", "--schemes", "upwind,bquick,elpmp", "--threads", "1"];
    fn out<'a>(args: &[&'a str], p: &'a Path) -> Vec<&'a str> {
        [args, &["--out", p.to_str().unwrap()]].concat()
    }
    ok(&out(&args, &whole));
    let keep = dir.path().join(".resumed.resume");
    let mut child = common::bin()
        .args(out(&args, &resumed))
        .stderr(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // kill it as soon as its first job is kept (a part file written whole: written aside, renamed)
    let parts = |d: &Path| {
        std::fs::read_dir(d)
            .map(|r| r.filter_map(|e| e.ok()).filter(|e| e.path().extension().is_some_and(|x| x == "part")).count())
            .unwrap_or(0)
    };
    let started = std::time::Instant::now();
    while parts(&keep) == 0 {
        assert!(child.try_wait().unwrap().is_none(), "the study ended before a job was kept");
        assert!(started.elapsed().as_secs() < 120, "no job kept in 2 min");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let kept = parts(&keep);
    assert!(!resumed.exists(), "a killed study wrote results");
    assert!(kept < 6, "every job was kept before the kill ({kept})");
    let o = run(&out(&args, &resumed));
    assert!(o.status.success(), "{}", stderr(&o));
    let taken = stderr(&o).lines().filter(|l| l.contains("taken from an interrupted run")).count();
    assert!(taken >= 1 && taken == kept, "{kept} kept, {taken} taken: {}", stderr(&o));
    assert!(differences(&whole, &resumed).is_empty(), "{:?}", differences(&whole, &resumed));
    assert!(!keep.exists(), "the resume folder is left after the results were written");
}
