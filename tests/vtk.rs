//! `[output] vtk = true` in a case file writes the VTK files as `--vtk` does; without either a
//! study writes none. (What the files hold is read back by VTK itself in
//! reference/tests/test_vtk.py.)

mod common;
use common::*;

/// The `file="..."` entries of a `.pvd` collection.
fn collection_files(pvd: &std::path::Path) -> Vec<String> {
    let text = std::fs::read_to_string(pvd).unwrap_or_else(|e| panic!("{}: {e}", pvd.display()));
    text.split("file=\"").skip(1).map(|s| s.split('"').next().unwrap().to_string()).collect()
}

#[test]
fn the_case_file_key_writes_vtk_files_and_their_absence_writes_none() {
    let d = tmp();
    let with = derived_case(d.path(), "slab", |t| {
        let mut o = toml::Table::new();
        o.insert("vtk".into(), toml::Value::Boolean(true));
        t.insert("output".into(), toml::Value::Table(o));
    });
    let out = d.path().join("with");
    let args = ["study", with.to_str().unwrap(), "--resolutions", "30", "--schemes", "elpmp,bquick", "--out"];
    let o = run(&[&args[..], &[out.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    // the initial state and four outputs: a mesh for both schemes, particles for elpmp only
    let elpmp = collection_files(&out.join("vtk/elpmp-30.pvd"));
    let bquick = collection_files(&out.join("vtk/bquick-30.pvd"));
    assert_eq!(elpmp.len(), 10, "{elpmp:?}");
    assert_eq!(bquick.len(), 5, "{bquick:?}");
    assert!(bquick.iter().all(|f| f.ends_with(".vti")), "{bquick:?}");
    for f in elpmp.iter().chain(&bquick) {
        assert!(out.join("vtk").join(f).is_file(), "{f} is listed but missing");
    }
    let without = d.path().join("without");
    let o = run(&["study", "slab", "--resolutions", "30", "--schemes", "bquick", "--out", without.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(without.join("summary.json").is_file() && !without.join("vtk").exists());
}
