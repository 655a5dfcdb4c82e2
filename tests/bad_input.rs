//! Bad input gets one clear error naming the file, key or step, exit code 2, no panic, and
//! never replaces good results.

mod common;
use common::*;
use toml::Value;

/// How a bad case is made: an edit of the committed slab case, or raw text.
enum Bad {
    Edit(fn(&mut toml::Table)),
    Text(&'static str),
}

/// (what, how, extra CLI args, substrings the error must contain)
fn cases() -> Vec<(&'static str, Bad, Vec<&'static str>, Vec<&'static str>)> {
    vec![
        ("malformed TOML", Bad::Text("[case\nkind = \"slab\"\n"), vec![], vec!["slab.toml", "line"]),
        (
            "unknown key",
            Bad::Edit(|t| set(t, "setup", "lenght_x", Value::Float(1.5))),
            vec![],
            vec!["slab.toml", "lenght_x"],
        ),
        (
            "negative conductivity",
            Bad::Edit(|t| {
                let m = t["materials"].as_table_mut().unwrap()["air"].as_table_mut().unwrap();
                m.insert("k".into(), Value::Float(-0.02587));
            }),
            vec![],
            vec!["slab.toml", "materials.air.k"],
        ),
        (
            "time step above the stable limit",
            // without the FEM table, which was made with the committed factor and would be refused first
            Bad::Edit(|t| {
                set(t, "time", "factor", Value::Float(0.5));
                t["setup"].as_table_mut().unwrap().remove("fem_reference");
            }),
            vec![],
            vec!["slab.toml", "time.factor", "stable limit"],
        ),
        (
            "temperatures whose heat content overflows",
            Bad::Edit(|t| {
                set(t, "setup", "t_gas", Value::Float(-1.7e308));
                set(t, "setup", "t_liquid", Value::Float(1.7e308));
                t["setup"].as_table_mut().unwrap().remove("fem_reference");
            }),
            vec![],
            vec!["scheme `elpmp` at Nx = 30", "energy is", "step 0"],
        ),
        (
            "unknown case kind",
            Bad::Edit(|t| set(t, "case", "kind", Value::String("slap".into()))),
            vec![],
            vec!["case.kind", "slap"],
        ),
        (
            "scheme label without a table",
            Bad::Edit(|t| set(t, "study", "schemes", Value::Array(vec![Value::String("nope".into())]))),
            vec![],
            vec!["study.schemes", "nope"],
        ),
        (
            "VTK output not a boolean",
            Bad::Edit(|t| {
                let mut o = toml::Table::new();
                o.insert("vtk".into(), Value::String("yes".into()));
                t.insert("output".into(), Value::Table(o));
            }),
            vec![],
            vec!["slab.toml", "vtk"],
        ),
        (
            "unknown key in [output]",
            Bad::Edit(|t| {
                let mut o = toml::Table::new();
                o.insert("vkt".into(), Value::Boolean(true));
                t.insert("output".into(), Value::Table(o));
            }),
            vec![],
            vec!["slab.toml", "vkt"],
        ),
        (
            "unknown scheme on the command line",
            Bad::Edit(|_| {}),
            vec!["--schemes", "bquik"],
            vec!["unknown scheme `bquik`"],
        ),
        (
            "unknown scheme parameter",
            Bad::Edit(|_| {}),
            vec!["--param", "schemes.elpmp.bogus=1"],
            vec!["bogus", "elpmp"],
        ),
        ("resolution of zero", Bad::Edit(|_| {}), vec!["--resolutions", "0"], vec!["--resolutions", "positive"]),
        ("resolution not a number", Bad::Edit(|_| {}), vec!["--resolutions", "sixty"], vec!["sixty"]),
        (
            "a study that cannot fit in memory",
            Bad::Edit(|_| {}),
            vec!["--resolutions", "30000"],
            vec!["--resolutions 30000", "GiB", "available"],
        ),
        (
            "a study that would run for days",
            Bad::Edit(|_| {}),
            vec!["--resolutions", "1500"],
            vec!["--resolutions 1500", "--max-hours 24"],
        ),
        ("a time limit that is not positive", Bad::Edit(|_| {}), vec!["--max-hours", "0"], vec!["--max-hours"]),
        ("resolution given twice", Bad::Edit(|_| {}), vec!["--resolutions", "30,60,30"], vec!["30 is given twice"]),
        ("negative resolution", Bad::Edit(|_| {}), vec!["--resolutions", "-30"], vec!["`-30` is not a resolution"]),
        (
            "resolution below the case's least",
            Bad::Edit(|_| {}),
            vec!["--resolutions", "6"],
            vec!["Nx = 6", "least, 8", "4 cells across the thinner phase layer"],
        ),
        (
            "a parameter that is not a number",
            Bad::Edit(|_| {}),
            vec!["--param", "schemes.elpmp.c_n=abc", "--schemes", "elpmp"],
            vec!["c_n", "must be a number", "got the text `abc`"],
        ),
        (
            "resolution without whole Ny",
            Bad::Edit(|_| {}),
            vec!["--resolutions", "31"],
            vec!["Nx = 31", "whole number"],
        ),
    ]
}

/// Every file in a folder with its bytes, sorted by name.
fn dir_contents(dir: &std::path::Path) -> Vec<(std::ffi::OsString, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (e.file_name(), std::fs::read(e.path()).unwrap())
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_bad_input_is_a_clear_error_and_keeps_good_results() {
    let d = tmp();
    let out = d.path().join("results");
    // good results first
    let o = run(&["study", "slab", "--resolutions", "30", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = dir_contents(&out);
    for (what, bad, args, want) in cases() {
        let dir = d.path().join(what.replace(' ', "_"));
        std::fs::create_dir_all(&dir).unwrap();
        let case = match bad {
            Bad::Edit(f) => derived_case(&dir, "slab", f),
            Bad::Text(t) => {
                let p = dir.join("slab.toml");
                std::fs::write(&p, t).unwrap();
                p
            }
        };
        // --force: not even a study allowed to replace the good results touches them when it fails
        let mut a = vec!["study", case.to_str().unwrap(), "--out", out.to_str().unwrap(), "--force"];
        if !args.contains(&"--resolutions") {
            a.extend(["--resolutions", "30"]);
        }
        a.extend(args.iter());
        let o = run(&a);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{what}: exit {:?}, stderr {e}", o.status.code());
        assert!(!e.contains("panicked"), "{what}: panicked: {e}");
        // the user's words, not the program's debug output
        for debug in ["Text(", "Num(", "Some(", "Semantic(", "Syntax("] {
            assert!(!e.contains(debug), "{what}: debug output `{debug}` in {e}");
        }
        for w in want {
            assert!(e.contains(w), "{what}: error should mention `{w}`: {e}");
        }
        assert!(e.lines().filter(|l| !l.trim().is_empty()).count() <= 8, "{what}: one clear error, got {e}");
    }
    let after = dir_contents(&out);
    assert!(before == after, "a failed run changed the good results");
}

#[test]
fn unknown_case_names_the_known_ones() {
    let o = run(&["study", "slabb"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("unknown case `slabb`") && e.contains("slab") && e.contains("hysing"), "{e}");
}

#[test]
fn help_explains_flags_with_defaults_and_units() {
    let o = run(&["study", "--help"]);
    assert!(o.status.success());
    let s = stdout(&o);
    for w in ["--resolutions", "--schemes", "--out", "default", "runs/<case>", "--param"] {
        assert!(s.contains(w), "help lacks {w}: {s}");
    }
}

/// Resolutions below what a case can mean are refused before any work, naming the case's
/// least and why, for a scalar case and for the two-phase benchmarks; a geometry that cannot
/// fit blames the key that is wrong.
#[test]
fn meaningless_resolutions_and_geometry_are_refused() {
    let d = tmp();
    let out = d.path().join("out");
    for (case, n, want) in [
        ("hill_sphere", "1", "4 cells per sphere radius"),
        ("bubble", "1", "4 cells per bubble radius"),
        ("hysing", "3", "least, 16 (4 cells per bubble radius"),
        // a flow benchmark's name with `-` for `_`, as the scalar cases take it
        ("static-drop", "2", "least, 4 (4 cells per bubble radius"),
        ("cylinder:water-in-air", "16", "4 cells per cylinder radius"),
    ] {
        let o = run(&["study", case, "--resolutions", n, "--out", out.to_str().unwrap()]);
        let e = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{case} at {n}: {e}");
        assert!(e.contains(want), "{case} at {n}: {e}");
        assert!(!out.exists(), "{case} at {n}: wrote {}", out.display());
    }
    let big = derived_case(d.path(), "hill_sphere", |t| set(t, "setup", "radius", Value::Float(0.04)));
    let o = run(&["study", &format!("{}:coarse", big.display()), "--out", out.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("setup.radius") && e.contains("fit in the box") && !e.contains("setup.window"), "{e}");
}

/// A part file that is not one is refused in words, naming the file.
#[test]
fn a_garbage_part_file_is_named_in_words() {
    let d = tmp();
    let part = d.path().join("job.part");
    std::fs::write(&part, b"this is not a part file\n").unwrap();
    let o = run(&["merge", "slab", part.to_str().unwrap(), "--out", d.path().join("m").to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("job.part") && e.contains("not a part file"), "{e}");
    for debug in ["Semantic(", "Syntax(", "Some(", "None"] {
        assert!(!e.contains(debug), "debug output `{debug}` in {e}");
    }
}
