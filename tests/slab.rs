//! End-to-end: the slab study through the CLI, its invariants, reproducibility and `check`.

mod common;
use common::*;

/// Energy is conserved to 1e-12 relative and no particle leaves [300, 301] K by more than
/// 1e-12 K at any step, for every scheme and resolution the study runs; every file a user
/// reads is there.
#[test]
fn slab_study_conserves_bounds_and_writes_everything() {
    let d = tmp();
    let out = d.path().join("slab");
    let o = run(&["study", "slab", "--resolutions", "30,60", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("elpmp-computed"), "summary table: {}", stdout(&o));

    let (h, rows) = read_csv(&out.join("series.csv"));
    let (drift, over, step) = (column(&h, "energy_rel_drift"), column(&h, "overshoot_K"), column(&h, "step"));
    // every step of every run: (50 + 1) and (200 + 1) rows per scheme
    let n_schemes = rows.iter().map(|r| r[0].as_str()).collect::<std::collections::BTreeSet<_>>().len();
    assert!(n_schemes >= 6, "{n_schemes} schemes");
    assert_eq!(rows.len(), n_schemes * (51 + 201));
    for r in &rows {
        let (d, o): (f64, f64) = (r[drift].parse().unwrap(), r[over].parse().unwrap());
        assert!(d <= 1e-12, "energy drift {d} at step {} of {} {}", r[step], r[0], r[1]);
        assert!(o <= 1e-12, "overshoot {o} K at step {} of {} {}", r[step], r[0], r[1]);
    }

    // outputs at the steps nearest 15.9, 47.7, 175, 637 s: at Nx = 60 these are n = 5, 15, 55, 200
    let (h, rows) = read_csv(&out.join("outputs.csv"));
    let steps: Vec<&str> =
        rows.iter().filter(|r| r[0] == "elpmp" && r[1] == "60").map(|r| r[column(&h, "step")].as_str()).collect();
    assert_eq!(steps, ["0", "5", "15", "55", "200"]);
    assert!(h.contains(&"linf_air_pct".to_string()) && h.contains(&"linf_water_pct".to_string()));

    let (h, rows) = read_csv(&out.join("summary.csv"));
    let order = column(&h, "order_linf");
    assert_eq!(rows.len(), 2 * n_schemes);
    assert!(rows.iter().filter(|r| r[1] == "60").all(|r| r[order].parse::<f64>().unwrap().is_finite()));

    for f in [
        "profiles.csv",
        "timing.csv",
        "summary.json",
        "operator_consistency.csv",
        "fig1_particles_elpmp.png",
        "fig1_particles_elpmp.svg",
        "fig2_profiles_elpmp-computed.png",
        "fig3_linf_time_elpmp.svg",
        "fig4_convergence.png",
        "fig4_convergence.svg",
    ] {
        let m = std::fs::metadata(out.join(f)).unwrap_or_else(|_| panic!("{f} missing"));
        assert!(m.len() > 200, "{f} is nearly empty");
    }
    // nothing temporary left behind
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

/// The same run on 1 and 2 threads writes bit-identical tables.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let d = tmp();
    let mut outs = Vec::new();
    for threads in ["1", "2"] {
        let out = d.path().join(format!("t{threads}"));
        let o = run(&["--threads", threads, "study", "slab", "--resolutions", "30,60", "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        outs.push(out);
    }
    for f in ["series.csv", "outputs.csv", "profiles.csv", "operator_consistency.csv"] {
        let a = std::fs::read(outs[0].join(f)).unwrap();
        let b = std::fs::read(outs[1].join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 2 threads");
    }
    // the summary too, but for its two cost columns
    let strip = |p: &std::path::Path| {
        let (h, rows) = read_csv(p);
        let drop = [column(&h, "wall_s"), column(&h, "ms_per_step")];
        rows.into_iter()
            .map(|r| r.into_iter().enumerate().filter(|(i, _)| !drop.contains(i)).map(|(_, v)| v).collect::<Vec<_>>())
            .collect::<Vec<_>>()
    };
    assert_eq!(strip(&outs[0].join("summary.csv")), strip(&outs[1].join("summary.csv")));
}

/// The committed thresholds hold for the committed case, and a deliberately wrong operator
/// makes `check` fail: c_n = 1.0 with exit code 1, the arithmetic conductivity mean with 2.
#[test]
fn check_passes_and_catches_a_wrong_operator() {
    let d = tmp();
    // the study at Nx = 30 and 60 with the thresholds there keeps the test short; the full set
    // runs in CI (`check --all --live`)
    let case = derived_case(d.path(), "slab", |t| {
        t["study"].as_table_mut().unwrap().insert("resolutions".into(), toml::Value::Array(vec![30.into(), 60.into()]));
        filter_thresholds(t, |th| th.get("resolution").and_then(|r| r.as_integer()).unwrap_or(0) <= 60)
    });
    let case = case.to_str().unwrap();
    let good = run(&["check", case, "--live"]);
    assert_eq!(good.status.code(), Some(0), "{}{}", stdout(&good), stderr(&good));
    assert!(stdout(&good).contains("0 exceeded"));

    // c_n = 1.0 leaves the paper's reproduction band: a regression, exit 1
    let o = run(&["check", case, "--live", "--param", "schemes.elpmp.c_n=1.0"]);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).lines().any(|l| l.contains("elpmp ") && l.contains("in [") && l.ends_with("FAIL")),
        "{}",
        stdout(&o)
    );
    // the arithmetic mean makes the interface pairs six times too conductive: the bounded
    // step limit drops below the case's dt and the run is refused (exit 2, not a pass)
    for label in ["elpmp", "elpmp-computed"] {
        let o = run(&["check", case, "--live", "--param", &format!("schemes.{label}.conductivity_mean=arithmetic")]);
        assert_eq!(o.status.code(), Some(2), "{label}: {}{}", stdout(&o), stderr(&o));
        assert!(stderr(&o).contains("stable limit"), "{}", stderr(&o));
    }
}

/// `check --from` reads a finished study; a threshold whose run is missing fails.
#[test]
fn check_from_a_study_and_missing_runs_fail() {
    let d = tmp();
    let out = d.path().join("s");
    let o = run(&["study", "slab", "--resolutions", "30,60", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = run(&["check", "slab", "--from", out.to_str().unwrap()]);
    // the Nx = 120 thresholds have no run in this study: missing, hence failed
    assert_eq!(o.status.code(), Some(1));
    let s = stdout(&o);
    assert!(s.contains("missing") && s.contains("FAIL"), "{s}");
    assert!(s.lines().filter(|l| l.contains(" 60 ") && l.ends_with("ok")).count() >= 3, "{s}");
}

/// The full committed check (every resolution, every threshold).
#[test]
fn committed_slab_thresholds_hold() {
    let o = run(&["check", "slab", "--live"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

#[test]
fn list_and_bench_smoke() {
    let o = run(&["list"]);
    assert!(o.status.success());
    assert!(stdout(&o).contains("slab") && stdout(&o).contains("elpmp"));
    let d = tmp();
    let o = run(&["bench", "slab", "--resolutions", "30", "--steps", "2", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&d.path().join("bench.csv"));
    let pps: f64 = rows[0][column(&h, "pairs_per_s")].parse().unwrap();
    assert!(pps > 0.0);
}
