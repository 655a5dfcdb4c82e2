//! Conservation and boundedness at every step, for every case and scheme the studies run
//! (each case at its coarse resolutions), and the closure's consistency claim.

mod common;
use common::*;

/// (case, resolutions): every scheme each case file lists, with the closure on where it is.
const RUNS: &[(&str, &str)] = &[
    ("gaussian:zero", "45"),
    ("gaussian:high", "45,90"),
    ("slab-cantera", "30"),
    ("cellular", "16"),
    ("cylinder:water-in-air", "32"),
    ("cylinder:air-in-water", "32"),
];

#[test]
fn every_case_conserves_energy_and_stays_bounded_at_every_step() {
    let d = tmp();
    for (case, res) in RUNS {
        let out = d.path().join(case.replace(':', "-"));
        let o = run(&["study", case, "--resolutions", res, "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{case}: {}", stderr(&o));
        assert!(assert_every_step_conserves_and_bounds(&out) > 10, "{case}: too few steps recorded");
    }
}

/// Ten flow-through times of the zero-diffusivity Gaussian at Nx = 90: L_inf <= 0.5 K and the
/// variance kept >= 0.99, with the closure on. On this case the particle lattice maps onto
/// itself every step (Courant 1) and the closure never pushes, so the particles keep the field
/// by construction: the test guards that mapping and the closure's rest; it is no evidence
/// about dissipation where particles move off their lattice (`gaussian:disordered` is).
#[test]
fn zero_diffusivity_gaussian_keeps_its_variance() {
    let o = run(&["check", "gaussian:zero", "--live"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let d = tmp();
    let o = run(&[
        "study",
        "gaussian:zero",
        "--resolutions",
        "90",
        "--schemes",
        "elpmp",
        "--out",
        d.path().to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&d.path().join("summary.csv"));
    let linf: f64 = rows[0][column(&h, "linf_final_pct")].parse().unwrap();
    let var: f64 = rows[0][column(&h, "variance_ratio_final")].parse().unwrap();
    assert!(linf / 100.0 * 50.0 <= 0.5, "L_inf {linf} % of 50 K");
    assert!(var >= 0.99, "variance ratio {var}");
}

#[test]
fn high_diffusivity_gaussian_thresholds_hold() {
    let o = run(&["check", "gaussian:high", "--live"]);
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
}

/// The residual-velocity closure keeps the particles consistent with the Eulerian density in
/// a straining flow where particles following u_bar alone are not (cellular case, Nx = 32).
#[test]
fn closure_keeps_particles_consistent_in_a_straining_flow() {
    let d = tmp();
    let o = run(&["study", "cellular", "--resolutions", "32", "--out", d.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_csv(&d.path().join("summary.csv"));
    let c = column(&h, "consistency_max");
    let get = |label: &str| -> f64 { rows.iter().find(|r| r[0] == label).unwrap()[c].parse().unwrap() };
    let (closure, ubar) = (get("elpmp"), get("elpmp-ubar"));
    assert!(closure < 0.05, "closure: max consistency error {closure}");
    assert!(ubar > 0.20, "u_bar only: max consistency error {ubar} (the case should distort them)");
}

/// Every committed case file loads (a malformed one would show in `list`).
#[test]
fn every_case_file_loads() {
    let o = run(&["list"]);
    assert!(o.status.success());
    let s = stdout(&o);
    assert!(!s.contains("does not load"), "{s}");
    for c in [
        "slab ",
        "slab-cantera",
        "gaussian:high",
        "gaussian:zero",
        "cellular",
        "cylinder:air-in-water",
        "mixing_layer ",
        "mixing_layer:coarse",
    ] {
        assert!(s.contains(c), "{c} missing from list: {s}");
    }
}
