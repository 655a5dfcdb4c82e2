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
/// lines dropped (the writer puts one key on a line), a field matching a key or column of its
/// name; nothing of a file timed as a whole (`*`).
fn untimed(name: &str, bytes: &[u8]) -> Vec<u8> {
    let timed = timed();
    let Some((_, fields)) = timed.iter().find(|(n, _)| n == name) else { return bytes.to_vec() };
    if fields == &["*"] {
        return Vec::new(); // drawn from wall times as a whole: compared for its presence only
    }
    let is_timed = |k: &str| fields.iter().any(|f| k == f);
    let text = String::from_utf8(bytes.to_vec()).expect("UTF-8");
    let kept: Vec<String> = if name.ends_with(".json") {
        let key =
            |l: &str| l.trim_start().strip_prefix('"').and_then(|k| k.split_once("\":")).map(|(k, _)| k.to_string());
        text.split('\n').filter(|l| !key(l).is_some_and(|k| is_timed(&k))).map(String::from).collect()
    } else {
        let header: Vec<&str> = text.split('\n').next().unwrap_or("").split(',').collect();
        let drop: Vec<usize> = (0..header.len()).filter(|&i| is_timed(header[i])).collect();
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
/// `study` with `args` in one process on 2 threads into `DIR/single`, then its plan (parts in
/// `DIR/parts`, merged into `DIR/merged`), whose jobs must be `ids`, each run as the plan says
/// on 1 thread: the folder and the plan.
fn single_and_jobs(args: &[&str], ids: &[&str]) -> (tempfile::TempDir, serde_json::Value) {
    let dir = tmp();
    let (single, parts, merged) = (dir.path().join("single"), dir.path().join("parts"), dir.path().join("merged"));
    let (single_s, parts_s, merged_s) = (single.to_str().unwrap(), parts.to_str().unwrap(), merged.to_str().unwrap());
    let study = [&["study"], args].concat();
    ok(&[&["--threads", "2"], &study[..], &["--out", single_s]].concat());
    let plan: serde_json::Value =
        serde_json::from_str(&ok(&[&study[..], &["--plan", "--parts", parts_s, "--out", merged_s]].concat())).unwrap();
    let jobs = plan["jobs"].as_array().unwrap();
    assert_eq!(jobs.iter().map(|j| j["id"].as_str().unwrap()).collect::<Vec<_>>(), ids);
    // each job as the plan says (less the program, which the test's binary stands for)
    for j in jobs {
        let argv: Vec<&str> = j["argv"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
        ok(&[&["--threads", "1"], &argv[1..]].concat());
        assert!(Path::new(j["part"].as_str().unwrap()).is_file());
        // and carries the time it was estimated to take
        assert!(j["estimated_s"].as_f64().is_some_and(|s| s > 0.0), "{j}");
    }
    (dir, plan)
}

/// The plan's merge command as arguments, less the program.
fn merge_args(plan: &serde_json::Value) -> Vec<&str> {
    plan["merge"]["argv"].as_array().unwrap().iter().skip(1).map(|a| a.as_str().unwrap()).collect()
}

fn split_equals_single(args: &[&str], ids: &[&str], command: &str) {
    let (dir, plan) = single_and_jobs(args, ids);
    let (single, merged) = (dir.path().join("single"), dir.path().join("merged"));
    let (single_s, merged_s) = (single.to_str().unwrap(), merged.to_str().unwrap());
    assert_eq!(plan["study_command"], command);
    ok(&merge_args(&plan));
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

/// A flow benchmark or the hot bubble: a job per resolution (its schemes ride on the one
/// flow), each its own process, merged: the files of the study run in one process but for the
/// [`timed`] fields, and the same `check` verdicts.
fn flow_split_equals_single(args: &[&str], ids: &[&str]) {
    let (dir, plan) = single_and_jobs(args, ids);
    let (single, merged) = (dir.path().join("single"), dir.path().join("merged"));
    let (single_s, merged_s) = (single.to_str().unwrap(), merged.to_str().unwrap());
    assert_eq!(plan["shared_flow"], true);
    let merge = merge_args(&plan);
    // a part missing is refused naming the job, before anything is written
    let o = run(&merge[..merge.len() - 3].iter().copied().chain(["--out", merged_s]).collect::<Vec<_>>());
    if ids.len() > 1 {
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains(&format!("the plan's jobs {} are missing", ids[ids.len() - 1])), "{}", stderr(&o));
        assert!(!merged.exists());
    }
    std::fs::remove_dir_all(&merged).ok();
    ok(&merge);
    assert!(!dir.path().join(".merged.resume").exists(), "the merge leaves its checkpoints");
    assert!(listing(&single).len() >= 10 && listing(&single).contains(&"index.html".to_string()));
    assert_eq!(differences(&single, &merged), Vec::<String>::new());
    let raw = |n: &str| std::fs::read(single.join(n)).unwrap() != std::fs::read(merged.join(n)).unwrap();
    assert!(raw("summary.json"), "the wall times are there and differ");
    let check = |from: &str| run(&["check", args[0], "--from", from]);
    let (a, b) = (check(single_s), check(merged_s));
    assert_eq!((a.status.code(), stdout(&a)), (b.status.code(), stdout(&b)));
}

/// Hysing's coarse variant: two jobs, one per resolution.
#[test]
fn a_planned_flow_study_merged_equals_the_single_process_study() {
    flow_split_equals_single(&["hysing:coarse"], &["@20", "@40"]);
}

/// The hot bubble: the flow and every scheme's temperature come through the part.
#[test]
fn a_planned_hot_bubble_study_merged_equals_the_single_process_study() {
    flow_split_equals_single(&["bubble:tiny", "--schemes", "elpmp,bquick"], &["@4"]);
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

/// A study whose last job fails keeps the jobs that finished, says where and that the same
/// command runs only the others, and the same command takes them from there: the jittered
/// slab's series variant meets a bounded step below the case's at Nx = 60, step 143, after
/// BQUICK at 30 and 60 and the variant at 30 have finished (one thread: in that order).
#[test]
fn a_failing_job_keeps_the_finished_ones_and_says_where() {
    let dir = tmp();
    let out = dir.path().join("jittered");
    let args = [
        "study",
        "slab:disordered",
        "--resolutions",
        "30,60",
        "--schemes",
        "bquick,elpmp-series",
        "--param",
        "schemes.elpmp-series.jitter=0.2",
        "--threads",
        "1",
        "--out",
        out.to_str().unwrap(),
    ];
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let keep = dir.path().join(".jittered.resume");
    let e = stderr(&o);
    assert!(e.contains("step 143") && e.contains("exceeds the stable limit"), "{e}");
    assert!(
        e.contains(&format!("3 of 4 jobs had finished and are kept in {}", keep.display()))
            && e.contains("the same command again runs only the others"),
        "{e}"
    );
    assert!(!out.exists(), "a failed study wrote results");
    let o = run(&args);
    assert_eq!(o.status.code(), Some(2));
    let taken = stderr(&o).lines().filter(|l| l.contains("taken from an interrupted run")).count();
    assert_eq!(taken, 3, "{}", stderr(&o));
}

/// Run the two-phase study `args`, checkpointed after every step, and kill it at the first
/// progress line on stderr for which `kill_at` holds once `checkpoint` exists; the lines it
/// printed.
fn interrupt(args: &[&str], checkpoint: &Path, kill_at: impl Fn(&str) -> bool) -> Vec<String> {
    use std::io::BufRead;
    let mut child = common::bin()
        .args([args, &["--checkpoint-every", "0"]].concat())
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut seen = Vec::new();
    for line in std::io::BufReader::new(child.stderr.take().unwrap()).lines() {
        let line = line.unwrap();
        let stop = kill_at(&line) && checkpoint.is_file();
        seen.push(line);
        if stop {
            child.kill().unwrap();
            child.wait().unwrap();
            return seen;
        }
    }
    child.wait().unwrap();
    panic!("the study ended before it was killed: {}", seen.join("\n"));
}

/// The step a resumed run says it went on from (`... resumed at step K (t = ...`).
fn resumed_at(stderr: &str) -> Vec<usize> {
    stderr
        .lines()
        .filter_map(|l| l.split_once("resumed at step ").and_then(|(_, r)| r.split(' ').next()?.parse().ok()))
        .collect()
}

/// The hot bubble (the two-phase flow with a particle scheme of each kind and BQUICK carried in
/// lockstep) killed mid-run, started again, goes on from its last checkpoint and writes the
/// files of the run never interrupted, but for the wall times ([`timed`]); the resume
/// folder is gone once the results are written.
#[test]
fn an_interrupted_hot_bubble_resumed_equals_the_uninterrupted_one() {
    let dir = tmp();
    let (whole, resumed) = (dir.path().join("whole"), dir.path().join("resumed"));
    let (w, r) = (whole.to_str().unwrap(), resumed.to_str().unwrap());
    ok(&["study", "bubble:tiny", "--out", w]);
    let keep = dir.path().join(".resumed.resume");
    let steps: usize = {
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(whole.join("summary.json")).unwrap()).unwrap();
        json["summary"][0]["steps"].as_f64().unwrap() as usize
    };
    // killed once 5 steps are done: its last checkpoint is of step 4 or 5, at or after the
    // first output time (t* = 0.2, step 4), before the second
    let seen = interrupt(&["study", "bubble:tiny", "--out", r], &keep.join("flow@4.checkpoint"), |l| {
        l.split_once(" steps, ").and_then(|(a, _)| a.rsplit(' ').next()?.parse::<usize>().ok()).is_some_and(|k| k >= 5)
    });
    assert!(!resumed.exists(), "a killed study wrote results: {seen:?}");
    let o = run(&["study", "bubble:tiny", "--out", r]);
    assert!(o.status.success(), "{}", stderr(&o));
    let at = resumed_at(&stderr(&o));
    assert!(at.len() == 1 && at[0] >= 4 && at[0] < steps, "resumed at {at:?} of {steps} steps: {}", stderr(&o));
    assert_eq!(differences(&whole, &resumed), Vec::<String>::new());
    assert!(!keep.exists(), "the resume folder is left after the results were written");
}

/// A flow benchmark refined on the way (`flow.refine_at`) at two resolutions, killed after the
/// refinement of the second: started again, it takes the first resolution's finished run and
/// goes on with the second on its fine grid, and writes the files of the study never
/// interrupted, but for the wall times; a checkpoint of another study is noted, kept aside and
/// run anew.
#[test]
fn an_interrupted_refined_flow_study_resumed_equals_the_uninterrupted_one() {
    let dir = tmp();
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/flow/hysing.toml")).unwrap();
    assert!(text.contains("\nt_end = 3.0\n"));
    let case = dir.path().join("hysing_refined.toml");
    std::fs::write(&case, text.replace("\nt_end = 3.0\n", "\nt_end = 1.2\nrefine_at = 0.5\n")).unwrap();
    let c = case.to_str().unwrap();
    let (whole, resumed) = (dir.path().join("whole"), dir.path().join("resumed"));
    let (w, r) = (whole.to_str().unwrap(), resumed.to_str().unwrap());
    ok(&["study", c, "--resolutions", "32,40", "--out", w]);
    let keep = dir.path().join(".resumed.resume");
    let seen = interrupt(&["study", c, "--resolutions", "32,40", "--out", r], &keep.join("flow@40.checkpoint"), |l| {
        l.contains("resolution 40: t = ") && l.contains("(6")
    });
    assert!(seen.iter().any(|l| l.contains("resolution 40: refined from 20")), "{seen:?}");
    assert!(keep.join("flow@32.checkpoint").is_file(), "the finished resolution is not kept");
    let o = run(&["study", c, "--resolutions", "32,40", "--out", r]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("resolution 32: taken from an interrupted run"), "{e}");
    let at = resumed_at(&e);
    assert!(at.len() == 1 && at[0] > 50, "resumed at {at:?} (refined after step 50): {e}");
    assert!(!e.contains("refined from"), "the resumed run was refined again: {e}");
    assert_eq!(differences(&whole, &resumed), Vec::<String>::new());
    assert!(!keep.exists(), "the resume folder is left after the results were written");
    // a checkpoint of another study (here: other resolutions) is noted, and the run starts anew
    interrupt(&["study", c, "--resolutions", "32,40", "--out", r, "--force"], &keep.join("flow@32.checkpoint"), |l| {
        l.contains("resolution 32: t = ")
    });
    let o = run(&["study", c, "--resolutions", "32", "--out", r, "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("note: ") && e.contains("flow@32.checkpoint is not of this study"), "{e}");
    assert!(e.contains("(it differs in the resolutions)"), "{e}");
    assert!(resumed_at(&e).is_empty(), "{e}");
    // and kept aside, not replaced: nothing is lost
    let aside: Vec<String> = std::fs::read_dir(&keep)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.file_name().to_string_lossy().into_owned()).collect())
        .unwrap_or_default();
    assert!(aside.iter().any(|n| n.starts_with("flow@32.checkpoint.other-")), "{aside:?}: {e}");
    assert!(!keep.join("flow@32.checkpoint").exists(), "this study's own checkpoint is left: {aside:?}");
    // one that cannot be read is refused naming it
    std::fs::create_dir_all(&keep).unwrap();
    std::fs::write(keep.join("flow@32.checkpoint"), b"not a checkpoint").unwrap();
    let o = run(&["study", c, "--resolutions", "32", "--out", r, "--force"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("flow@32.checkpoint: not a readable checkpoint"), "{}", stderr(&o));
}
