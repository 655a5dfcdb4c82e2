//! The tests of [`super`] (`flow_bench.rs`).

use super::*;

/// Every committed benchmark and variant loads.
#[test]
fn committed_benchmarks_load() {
    let specs = specs().unwrap();
    assert!(specs.iter().any(|s| s == "hysing") && specs.iter().any(|s| s == "hysing:case2"), "{specs:?}");
    for spec in specs {
        let (p, v) = find(&spec).unwrap();
        Benchmark::load(&p, v.as_deref()).unwrap_or_else(|e| panic!("{spec}: {e}"));
    }
}

/// A bad key or value is refused naming it.
#[test]
fn bad_files_are_refused_naming_the_key() {
    let base = std::fs::read_to_string(dir().join("hysing.toml")).unwrap();
    let d = tempfile::tempdir().unwrap();
    for (from, to, says) in [
        ("radius = 0.25", "radius = -0.25", "flow.radius"),
        ("boundaries = [\"free-slip\", \"no-slip\"]", "boundaries = [\"free-slip\", \"sticky\"]", "flow.boundaries[1]"),
        ("size = [1.0, 2.0]", "size = [1.0, 2.01]", "whole number of cells"),
        ("kind = \"hysing\"", "kind = \"nope\"", "case.kind"),
        ("circularity_min = 0.9013", "circularity_mean = 0.9013", "reference.circularity_mean"),
        ("t_end = 3.0", "t_end = 3.0\nspeed = 2", "speed"),
        ("t_end = 3.0", "t_end = 3.0\nrefine_at = 3.5", "flow.refine_at"),
        ("t_end = 3.0", "t_end = 3.0\nrefine_at = -1.0", "flow.refine_at"),
        ("t_end = 3.0", "t_end = 3.0\ncapillary_factor = 2.5", "flow.capillary_factor"),
        ("t_end = 3.0", "t_end = 3.0\ncapillary_factor = 0.0", "flow.capillary_factor"),
        ("t_end = 3.0", "t_end = 3.0\nphase = \"markers\"", "phase"),
        ("t_end = 3.0", "t_end = 3.0\nparticles_per_axis = 2", "needs flow.phase = \"particles\""),
        ("t_end = 3.0", "t_end = 3.0\nphase = \"particles\"\nparticles_per_axis = 5", "flow.particles_per_axis"),
        (
            "t_end = 3.0",
            "t_end = 3.0\nphase = \"particles\"\nparticle_interpolation = \"cubic\"",
            "particle_interpolation",
        ),
        ("t_end = 3.0", "t_end = 3.0\nphase = \"particles\"\nrefine_at = 1.0", "a particle phase cannot be refined"),
        (
            "t_end = 3.0",
            "t_end = 3.0\nphase = \"particles\"\nparticle_curvature_smoothing = 0.5",
            "flow.particle_curvature_smoothing",
        ),
        (
            "[[threshold]]\nkind = \"verify\"\n",
            "[[threshold]]\n",
            "): key `kind` is missing: say what the bound proves",
        ),
        ("[[threshold]]\nkind = \"verify\"\n", "[[threshold]]\nkind = \"proof\"\n", "kind"),
    ] {
        assert!(base.contains(from), "{from}");
        let p = d.path().join("hysing.toml");
        std::fs::write(&p, base.replace(from, to)).unwrap();
        let e = Benchmark::load(&p, None).err().unwrap_or_else(|| panic!("{to}: accepted")).to_string();
        assert!(e.contains(says), "{to}: {e}");
    }
    let p = d.path().join("hysing.toml");
    std::fs::write(&p, &base).unwrap();
    assert!(Benchmark::load(&p, Some("no-such")).err().is_some_and(|e| e.to_string().contains("no-such")));
}

/// The hot bubble's `[heat]` table: a bad key or value is refused naming it.
#[test]
fn bad_heat_tables_are_refused_naming_the_key() {
    let (p, _) = find("bubble").expect("studies/bubble.toml is found as `bubble`");
    let base = std::fs::read_to_string(&p).unwrap();
    let d = tempfile::tempdir().unwrap();
    for (from, to, says) in [
        ("cool = 0.95", "cool = 1.5", "heat.cool"),
        ("t_end = 0.24", "t_end = 0.24\nphase = \"particles\"", "the hot bubble runs on the VOF only"),
        ("t_inner = 500.0", "t_inner = 300.0", "heat.t_inner"),
        ("k_outer = 0.13", "k_outer = -0.13", "heat.k_outer"),
        ("particles_per_cell = 1", "particles_per_cell = 0", "heat.particles_per_cell"),
        ("outputs = [0.0, 2.4, 6.0, 8.4]", "outputs = [0.0, 6.0, 2.4]", "heat.outputs"),
        ("run = [\"elpmp\",", "run = [\"nosuch\", \"elpmp\",", "heat.schemes.nosuch"),
        (
            "[heat.schemes.bquick]\nscheme = \"bquick\"",
            "[heat.schemes.bquick]\nscheme = \"bquick\"\nform = \"advective\"",
            "heat.schemes.bquick.form",
        ),
        ("[heat.schemes.sph]\nscheme = \"sph\"", "[heat.schemes.sph]\nscheme = \"nosuch\"", "heat.schemes.sph.scheme"),
        ("kind = \"hot-bubble\"", "kind = \"bubble-rise\"", "[heat]"),
        ("cool = 0.95", "cool = 0.95\nspeed_of_light = 1", "speed_of_light"),
    ] {
        assert!(base.contains(from), "{from}");
        let q = d.path().join("bubble.toml");
        std::fs::write(&q, base.replace(from, to)).unwrap();
        let e = Benchmark::load(&q, None).err().unwrap_or_else(|| panic!("{to}: accepted")).to_string();
        assert!(e.contains(says), "{to}: {e}");
    }
    // a threshold on a scheme's metric names a scheme of `heat.run` and one of its metrics
    let q = d.path().join("bubble.toml");
    for (scheme, metric, refused) in [
        ("elpmp", "gas_t_star@2.4", None),
        ("elpmp", "gas_t_star@3", Some("key `metric`: `gas_t_star@3` is not a metric of a scheme's temperature")),
        ("elpmp", "centroid_final", Some("key `metric`: `centroid_final` is not a metric")),
        ("flow", "gas_t_star@2.4", Some("key `metric`: unknown metric `gas_t_star@2.4` of scheme `flow`")),
        ("flow", "centroid_final", None),
        ("nosuch", "wall_s", Some("key `scheme` = `nosuch` is not one of this case's schemes (flow, elpmp,")),
    ] {
        let t = format!(
                "{base}\n[[threshold]]\nkind = \"claim\"\nscheme = \"{scheme}\"\nmetric = \"{metric}\"\nresolution = 8\nmax = 1.0\nwhy = \"test\"\n"
            );
        std::fs::write(&q, t).unwrap();
        match (Benchmark::load(&q, None), refused) {
            (Ok(_), None) => {}
            (Err(e), Some(says)) => assert!(e.to_string().contains(says), "{scheme} {metric}: {e}"),
            (r, _) => panic!("{scheme} {metric}: {:?}", r.err()),
        }
    }
}

/// `flow.refine_at` needs even resolutions whose half is at least the least (the run
/// starts on N / 2).
#[test]
fn refining_needs_an_even_resolution() {
    let base = std::fs::read_to_string(dir().join("hysing.toml")).unwrap();
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("hysing.toml");
    // 6 is even but below Hysing's least (16: 4 cells per radius), refused for that first
    for (res, refused_by) in [
        ("[40, 80, 160]", None),
        ("[40, 80, 160, 42]", None),
        ("[40, 80, 160, 81]", Some("flow.refine_at")),
        ("[6, 40, 80, 160]", Some("below the least, 16")),
    ] {
        let text = base
            .replace("t_end = 3.0", "t_end = 3.0\nrefine_at = 1.0")
            .replace("resolutions = [40, 80, 160]", &format!("resolutions = {res}"))
            .replace("study.resolutions = [20, 40]", "study.resolutions = [40]");
        std::fs::write(&p, text).unwrap();
        let r = Benchmark::load(&p, None);
        assert_eq!(r.is_ok(), refused_by.is_none(), "{res}: {:?}", r.err());
        if let Some(why) = refused_by {
            let e = r.err().unwrap().to_string();
            assert!(e.contains(why), "{res}: {e}");
        }
    }
}

/// A run refined on the way (`flow.refine_at`) carries the volume across the refinement
/// as a step does, ends on its own grid, and comes back to the run from rest's rise velocity:
/// Hysing's case 1 at h = 1/40 refined from 1/20 at t = 0.5 against 1/40 from rest, at t = 1
/// (measured: 0.24356 against 0.24215, 0.58 %; the volume changed by 1.5e-13 across the
/// refinement, where a step from rest changes it by up to 8.7e-13).
#[test]
fn a_refined_run_continues_on_the_fine_grid() {
    let b = Benchmark::load(&dir().join("hysing.toml"), None).unwrap();
    let mut short = Benchmark { flow: b.flow.clone(), ..b };
    short.flow.t_end = 1.0;
    short.flow.velocity_window = [0.0, 1.0];
    short.flow.snapshot_times = Some(vec![0.25, 1.0]);
    let direct = run_one(&short, 40, false, None).unwrap();
    short.flow.refine_at = Some(0.5);
    let seq = run_one(&short, 40, false, None).unwrap();
    assert_eq!(seq.grid.n, direct.grid.n);
    let k = seq.metrics["refined_at_step"] as usize;
    assert!(seq.rows[k].time == 0.5 && k > 0 && k + 1 < seq.rows.len());
    // the first snapshot is on the coarse grid, the last on the fine one
    assert_eq!(seq.snapshots[0].1.n[0], 20);
    assert_eq!(seq.snapshots[1].1.n[0], 40);
    // across the refinement (one fine step) to round-off; over the run as the VOF keeps it
    let change = |r: &RunOut, i: usize| (r.rows[i + 1].volume_change - r.rows[i].volume_change).abs();
    let jump = change(&seq, k);
    let step_max = (0..direct.rows.len() - 1).map(|i| change(&direct, i)).fold(0.0, f64::max);
    assert!(jump <= step_max, "{jump} against {step_max}");
    assert!(seq.metrics["volume_drift_max"] < 1e-10, "{}", seq.metrics["volume_drift_max"]);
    let (vs, vd) = (seq.rows.last().unwrap().rise_velocity, direct.rows.last().unwrap().rise_velocity);
    assert!((vs - vd).abs() < 0.01 * vd, "refined {vs} against from rest {vd}");
}

/// `flow.phase = "particles"` reaches the solver: the run reports its colour voids, which a
/// VOF run does not, and measures the 2D circularity on the colour's contour (at seeding
/// within 2 % of 1 on Hysing's disc at h = 1/20, measured 0.9886: the particles' staircase), where the VOF
/// run's PLIC perimeter gives 1 to 1e-2 (measured 1.0042); the volume drifts as the colour's does, more than the
/// VOF's round-off.
#[test]
fn a_particle_phase_run_reports_its_own_measures() {
    let b = Benchmark::load(&dir().join("hysing.toml"), Some("particles")).unwrap();
    assert_eq!(b.flow.phase, Some(PhaseKind::Particles));
    let mut short = Benchmark { flow: b.flow.clone(), ..b };
    short.flow.t_end = 0.3;
    short.flow.velocity_window = [0.0, 0.3];
    short.flow.snapshot_times = Some(vec![0.3]);
    let part = run_one(&short, 20, false, None).unwrap();
    short.flow.phase = None;
    let vof = run_one(&short, 20, false, None).unwrap();
    assert!(part.metrics["colour_voids"] >= 0.0 && !vof.metrics.contains_key("colour_voids"));
    let (cp, cv) = (part.rows[0].shape, vof.rows[0].shape);
    println!("circularity at seeding: particles {cp}, VOF {cv}");
    assert!((cp - 1.0).abs() < 0.02 && cp != cv, "particles {cp}, VOF {cv}");
    assert!((cv - 1.0).abs() < 1e-2, "VOF {cv}");
    assert!(part.metrics["volume_drift_max"] > 1e-6 && vof.metrics["volume_drift_max"] < 1e-10);
}

/// A flow benchmark's thresholds are judged by the one `check`: a missing value or a NaN
/// fails; the committed summary passes, and one value moved by 1 % fails its bound.
#[test]
fn missing_or_nan_values_fail() {
    use crate::check::{evaluate, lookup_json};
    let (p, v) = find("hysing").unwrap();
    let b = Benchmark::load(&p, v.as_deref()).unwrap();
    assert!(!b.thresholds.is_empty());
    assert!(b.thresholds.iter().all(|t| t.scheme == SOLVER));
    assert!(evaluate(&b.thresholds, &|_, _, _| None).iter().all(|v| !v.pass));
    assert!(evaluate(&b.thresholds, &|_, _, _| Some(f64::NAN)).iter().all(|v| !v.pass));
    let json =
        crate::check::read_summary(&Path::new(env!("CARGO_MANIFEST_DIR")).join("reports/hysing"), "hysing").unwrap();
    let ok = evaluate(&b.thresholds, &|s, n, m| lookup_json(&json, s, n, m));
    assert!(ok.iter().all(|v| v.pass), "the committed summary fails its own thresholds");
    let shifted = evaluate(&b.thresholds, &|s, n, m| {
        lookup_json(&json, s, n, m).map(|x| if m.name() == "centroid_final" { x * 1.01 } else { x })
    });
    assert!(shifted.iter().any(|v| !v.pass && v.bound.metric.name() == "centroid_final"));
    let x = crate::check::junit(&[("hysing".into(), crate::check::junit_cases("hysing", &ok))]);
    assert!(x.contains(r#"<testcase classname="hysing.flow" name="regress: flow N=40 centroid_final"/>"#), "{x}");
}

/// The parabola through the extreme sample and its neighbours finds the vertex of a
/// parabola exactly, and an extreme at the window's end is the sample itself.
#[test]
fn extremum_refines_with_a_parabola() {
    let row = |t: f64, v: f64| Row {
        step: 0,
        time: t,
        dt: 0.0,
        centroid: 0.0,
        rise_velocity: v,
        shape: 0.0,
        volume_change: 0.0,
        speed_max: 0.0,
        divergence: 0.0,
        pressure_iterations: 0,
        viscous_iterations: 0,
    };
    let rows: Vec<Row> = (0..20).map(|i| i as f64 * 0.1).map(|t| row(t, 1.0 - (t - 0.737).powi(2))).collect();
    let (v, t) = extremum(&rows, |r| r.rise_velocity, [0.0, 2.0], true);
    assert!((t - 0.737).abs() < 1e-12 && (v - 1.0).abs() < 1e-12, "{v} at {t}");
    let (v, t) = extremum(&rows, |r| r.rise_velocity, [0.0, 0.35], true);
    assert_eq!((v, t), (rows[3].rise_velocity, rows[3].time));
    // the window ends between the last sample in it and the true maximum: the parabola would
    // need the sample after the window, and would put the maximum outside it
    let (v, t) = extremum(&rows, |r| r.rise_velocity, [0.0, 0.72], true);
    assert_eq!((v, t), (rows[7].rise_velocity, rows[7].time));
}
