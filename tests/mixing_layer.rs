//! The temporal mixing layer (paper Sec. 3.4), short version `mixing-layer:coarse` (Nx = 48,
//! the full times): one solved flow for every scheme.

mod common;
use common::*;

/// Last-output variance ratio of each scheme, from summary.csv.
fn variance_kept(dir: &std::path::Path) -> Vec<(String, f64)> {
    let (h, rows) = read_csv(&dir.join("summary.csv"));
    let v = column(&h, "variance_ratio_final");
    rows.iter().map(|r| (r[0].clone(), r[v].parse().unwrap())).collect()
}

/// The paper's claim, in the order the study must see it: both particle schemes keep more of
/// the scalar variance than any finite-volume scheme, and the bounded third-order BQUICK keeps
/// more than first-order upwind. `Err` names the first pair out of order.
fn dissipation_order(kept: &[(String, f64)]) -> Result<(), String> {
    let get = |l: &str| kept.iter().find(|k| k.0 == l).map(|k| k.1).ok_or(format!("no scheme `{l}`"));
    let pairs = [
        ("elpmp", "bquick"),
        ("elpmp", "quick"),
        ("elpmp", "upwind"),
        ("sph", "bquick"),
        ("sph", "quick"),
        ("sph", "upwind"),
        ("bquick", "upwind"),
    ];
    for (more, less) in pairs {
        let (a, b) = (get(more)?, get(less)?);
        if a <= b {
            return Err(format!("`{more}` keeps {a} of the variance, `{less}` {b}"));
        }
    }
    Ok(())
}

/// Every step: the face velocities handed to the schemes are divergence-free to round-off
/// (scaled, <= 1e-12), the same for every scheme; energy is conserved to round-off by every
/// scheme and BQUICK, ELPMP and SPH stay inside [300, 400] K while QUICK overshoots; and the
/// dissipation order holds at the last output.
#[test]
fn coarse_mixing_layer_is_bounded_conservative_and_ordered() {
    let d = tmp();
    let out = d.path().join("ml");
    let o = run(&["study", "mixing-layer:coarse", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(assert_every_step_conserves_and_bounds(&out) > 5 * 80, "too few steps recorded");
    let (h, rows) = read_csv(&out.join("flow.csv"));
    let div = column(&h, "flow_divergence");
    assert!(rows.len() > 80, "flow.csv: {} steps", rows.len());
    for r in &rows {
        let v: f64 = r[div].parse().unwrap();
        assert!(v <= 1e-12, "flow.csv: step {}: scaled divergence {v}", r[1]);
    }
    let kept = variance_kept(&out);
    dissipation_order(&kept).unwrap();
    // the check must be able to fail: swap two schemes' results and it does
    let mut swapped = kept.clone();
    let (e, u) =
        (swapped.iter().position(|k| k.0 == "elpmp").unwrap(), swapped.iter().position(|k| k.0 == "upwind").unwrap());
    let (ve, vu) = (swapped[e].1, swapped[u].1);
    swapped[e].1 = vu;
    swapped[u].1 = ve;
    assert!(dissipation_order(&swapped).is_err());
    // the case's own thresholds pass on the same run
    let c = run(&["check", "mixing-layer:coarse", "--live"]);
    assert_eq!(c.status.code(), Some(0), "{}{}", stdout(&c), stderr(&c));
}

/// A step beyond the flow solver's stable limit is refused with the step named; a scalar
/// diffusivity that disagrees with Re and Pr is refused with the key named.
#[test]
fn mixing_layer_bad_input_is_named() {
    let d = tmp();
    let fast = derived_case(d.path(), "mixing_layer", |t| {
        set(t, "time", "factor", toml::Value::Float(4.0));
        set(t, "study", "resolutions", toml::Value::Array(vec![toml::Value::Integer(24)]));
    });
    let o =
        run(&["study", fast.to_str().unwrap(), "--schemes", "upwind", "--out", d.path().join("a").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("flow solver, step 1"), "{}", stderr(&o));
    let wrong_k = derived_case(d.path(), "mixing_layer", |t| {
        let m = t.get_mut("materials").and_then(|m| m.get_mut("fluid")).and_then(|f| f.as_table_mut()).unwrap();
        m.insert("k".into(), toml::Value::Float(1e-3));
    });
    let o = run(&["study", wrong_k.to_str().unwrap(), "--out", d.path().join("b").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("materials.fluid.k"), "{}", stderr(&o));
}
