//! Each particle scheme declares its formal order; the observed order on a smooth single-phase
//! problem must match it. (The finite-volume orders are checked on smooth periodic advection
//! in `schemes/src/finite_volume/tests.rs`.)
//!
//! The problem: the slab with air on both sides (a diffusing step, smooth at t = 637 s), no
//! shear. With the computed normalisation the operator is exact for quadratics on the lattice
//! and dt ~ dx^2, so the error falls as dx^2 (and so with the moment-corrected weights, which
//! on a lattice meet the same conditions); with the paper's fixed c_n = 1.1 (8 % too much
//! diffusivity) and plain SPH (2.7 % too little) it stalls at a floor: order 0. The tolerance
//! 0.1 on order 2 fails a first-order scheme; 0.35 on order 0 fails anything that converges.

mod common;
use common::*;
use toml::Value;

#[test]
fn particle_schemes_converge_at_their_formal_order() {
    let d = tmp();
    let case = derived_case(d.path(), "slab", |t| {
        set(t, "setup", "liquid", Value::String("air2".into()));
        set(t, "setup", "shear", Value::Boolean(false));
        t["setup"].as_table_mut().unwrap().remove("fem_reference");
        let air = t["materials"]["air"].clone();
        t["materials"].as_table_mut().unwrap().insert("air2".into(), air);
        t.remove("threshold");
        set(t, "study", "operator_consistency", Value::Boolean(false));
    });
    let out = d.path().join("out");
    let o = run(&[
        "study",
        case.to_str().unwrap(),
        "--resolutions",
        "30,60,120",
        "--schemes",
        "elpmp,elpmp-computed,elpmp-moments,sph",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&out.join("summary.csv"));
    let (formal, order, res) = (column(&h, "formal_order"), column(&h, "order_linf"), column(&h, "resolution"));
    let mut checked = 0;
    for r in rows.iter().filter(|r| r[res] != "30") {
        let f: f64 = r[formal].parse().unwrap();
        let o: f64 = r[order].parse().unwrap();
        let tol = if f > 0.0 { 0.1 } else { 0.35 };
        assert!((o - f).abs() <= tol, "{} at Nx = {}: observed order {o:.3}, formal {f}", r[0], r[res]);
        checked += 1;
    }
    assert_eq!(checked, 8);
}
