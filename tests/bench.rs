//! `bench`: the step phase by phase (`profile.csv`), two builds in one sitting (`--against`),
//! the cap on the vector build (`ELPMP_SIMD`).

mod common;
use common::*;

/// A particle scheme's bench writes its profile: every phase of the step with its share of the
/// profiled steps' wall time, none negative (the time in no phase included) and the phases
/// holding most of the step (a pass left out of the profile would fall in no phase), the pair
/// passes with their pairs, and the vector build the passes took.
#[test]
fn bench_profiles_the_particle_step() {
    let d = tmp();
    let out = d.path().to_str().unwrap();
    let o = run(&[
        "--threads",
        "1",
        "bench",
        "slab",
        "--resolutions",
        "30",
        "--steps",
        "3",
        "--scheme",
        "elpmp-current",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&d.path().join("profile.csv"));
    let label = |r: &Vec<String>| {
        let part = &r[column(&h, "part")];
        if part.is_empty() {
            r[column(&h, "phase")].clone()
        } else {
            format!("{}: {part}", r[column(&h, "phase")])
        }
    };
    let labels: Vec<String> = rows.iter().map(label).collect();
    for want in [
        "motion",
        "second moment: lists",
        "second moment: pairs",
        "exchange: bin",
        "exchange: lists",
        "exchange: pairs",
        "update",
        "(not in a phase)",
    ] {
        assert!(labels.iter().any(|l| l == want), "no `{want}` in {labels:?}");
    }
    let share = |l: &str| -> f64 { rows.iter().find(|r| label(r) == l).unwrap()[column(&h, "share")].parse().unwrap() };
    assert!(labels.iter().all(|l| share(l) >= 0.0), "a negative share in {labels:?}");
    // measured 1-7 % in no phase on this project's machine
    assert!(share("(not in a phase)") < 0.5, "{} of the step in no phase", share("(not in a phase)"));
    let pairs = |l: &str| -> u64 {
        rows.iter().find(|r| label(r) == l).unwrap()[column(&h, "pairs_per_step")].parse().unwrap()
    };
    assert!(pairs("exchange: pairs") > 0 && pairs("second moment: pairs") == pairs("exchange: pairs"));
    assert_eq!(pairs("motion"), 0);
    let simd = &rows[0][column(&h, "simd")];
    assert!(["portable", "avx2", "avx512"].contains(&simd.as_str()), "simd `{simd}`");
    // a finite-volume scheme has no phases: no profile
    let d = tmp();
    let o = run(&[
        "bench",
        "slab",
        "--resolutions",
        "30",
        "--steps",
        "2",
        "--scheme",
        "bquick",
        "--out",
        d.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!d.path().join("profile.csv").exists());
}

/// `ELPMP_SIMD` caps the build the passes take (`portable` here on any CPU) and a value it
/// does not know is refused before any work, exit 2, naming the variable.
#[test]
fn simd_cap_is_recorded_and_checked() {
    let d = tmp();
    let o = bin()
        .env("ELPMP_SIMD", "portable")
        .args(["bench", "slab", "--resolutions", "30", "--steps", "1", "--out", d.path().to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&d.path().join("profile.csv"));
    assert!(rows.iter().all(|r| r[column(&h, "simd")] == "portable"));
    let o = bin().env("ELPMP_SIMD", "sse9").args(["list"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("ELPMP_SIMD=sse9"), "{}", stderr(&o));
}

/// `--against` runs both builds in turn and writes each one's median and range per
/// resolution and per phase, and their ratio: the binary against itself gives a row for the
/// whole step and for every phase both profile, every number positive. A missing binary is
/// refused, exit 2, naming it.
#[test]
fn against_alternates_two_builds() {
    let d = tmp();
    let me = env!("CARGO_BIN_EXE_elpmp-bench");
    let out = d.path().to_str().unwrap();
    let o = run(&[
        "--threads",
        "1",
        "bench",
        "slab",
        "--resolutions",
        "30",
        "--steps",
        "2",
        "--against",
        me,
        "--rounds",
        "2",
        "--out",
        out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = stderr(&o);
    let order: Vec<&str> =
        log.lines().filter_map(|l| l.split(": ").nth(1)).map(|s| s.split(' ').next().unwrap()).collect();
    assert_eq!(order, ["this", "other", "other", "this"], "not alternated: {log}");
    let (h, rows) = read_csv(&d.path().join("against.csv"));
    let phases: Vec<&str> = rows.iter().map(|r| r[column(&h, "phase")].as_str()).collect();
    assert!(phases.contains(&"") && phases.contains(&"exchange: pairs"), "{phases:?}");
    for r in &rows {
        for c in ["this_median_ms", "this_min_ms", "this_max_ms", "other_median_ms", "ratio"] {
            let v: f64 = r[column(&h, c)].parse().unwrap();
            assert!(v.is_finite() && v > 0.0, "{c} = {v} in {r:?}");
        }
        let (lo, med, hi): (f64, f64, f64) = (
            r[column(&h, "this_min_ms")].parse().unwrap(),
            r[column(&h, "this_median_ms")].parse().unwrap(),
            r[column(&h, "this_max_ms")].parse().unwrap(),
        );
        assert!(lo <= med && med <= hi, "{r:?}");
        assert_eq!(r[column(&h, "rounds")], "2");
    }
    let o = run(&["bench", "slab", "--against", "/no/such/elpmp-bench", "--out", out]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("/no/such/elpmp-bench"), "{}", stderr(&o));
}

/// `--param` sets a key over the case file, as `study --param` does: a good value runs and is
/// printed with the results, a bad one is refused, exit 2, naming the key, before any timing.
#[test]
fn bench_takes_params_over_the_case_file() {
    let d = tmp();
    let out = d.path().to_str().unwrap();
    let args = |p: &'static str| {
        ["bench", "slab", "--resolutions", "30", "--steps", "1", "--scheme", "elpmp", "--param", p, "--out"]
            .into_iter()
            .chain([out])
            .collect::<Vec<_>>()
    };
    let o = run(&args("schemes.elpmp.interpolation=\"solenoidal\""));
    assert!(o.status.success(), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(said.contains("over the case file: schemes.elpmp.interpolation=\"solenoidal\""), "{said}");
    let o = run(&args("schemes.elpmp.interpolation=\"cubic\""));
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("interpolation") && stderr(&o).contains("cubic"), "{}", stderr(&o));
}
