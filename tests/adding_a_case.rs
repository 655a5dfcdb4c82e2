//! `docs/adding-a-case.md` walked through: its case file, taken from the guide as it stands,
//! runs as a study and passes its own thresholds through `check`, with the guide's commands
//! (the study into `runs/NAME`, `check` reading it back).

mod common;
use common::*;

#[test]
fn the_guide_s_case_runs_and_passes_its_thresholds() {
    let guide = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/adding-a-case.md")).unwrap();
    let toml = guide.split("```toml\n").nth(1).and_then(|s| s.split("```").next()).expect("a toml block in the guide");
    let d = tmp();
    let case = d.path().join("narrow_pulse.toml");
    std::fs::write(&case, toml).unwrap();
    let case = case.to_str().unwrap();
    let o = bin().current_dir(d.path()).args(["study", case]).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.path().join("runs/narrow_pulse/index.html").is_file());
    let o = bin().current_dir(d.path()).args(["check", case]).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    // both thresholds at both resolutions of the study
    assert!(stdout(&o).contains("thresholds: 4 within bounds, 0 exceeded or missing"), "{}", stdout(&o));
    assert!(stderr(&o).contains("reading runs/narrow_pulse/summary.json"), "{}", stderr(&o));
}
