//! Committed results that cannot go stale: a study records its fingerprint (its short study's
//! values, made by the same build), and `check --fingerprints` runs the short study again and
//! fails, naming the command that regenerates the study, when a value differs by a bit.

mod common;
use common::*;
use std::path::Path;

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn put(dir: &Path, v: &serde_json::Value) {
    std::fs::write(dir.join("summary.json"), serde_json::to_string_pretty(v).unwrap()).unwrap();
}

#[test]
fn a_value_moved_by_a_bit_or_a_missing_fingerprint_fails_naming_the_command() {
    let d = tmp();
    let root = d.path().join("reports");
    let slab = root.join("slab");
    let o =
        run(&["study", "slab", "--resolutions", "30,60", "--schemes", "elpmp,bquick", "--out", slab.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // a copy of the Hysing file, so that the test can change the problem after the study
    let case = d.path().join("hysing.toml");
    std::fs::copy(studies("flow/hysing"), &case).unwrap();
    let spec = format!("{}:coarse", case.display());
    let flow = root.join("hysing-coarse");
    let o = run(&["study", &spec, "--out", flow.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // the short study: the same study at its coarsest resolution, the schemes it ran
    let s = summary(&slab);
    assert_eq!(s["fingerprint"]["command"], "elpmp-bench study slab --resolutions 30 --schemes elpmp,bquick");
    let rows = s["fingerprint"]["values"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert!(rows
        .iter()
        .all(|r| r["resolution"] == 30 && r.get("wall_s").is_none() && r.get("linf_final_pct").is_some()));
    let f = summary(&flow);
    assert_eq!(f["fingerprint"]["command"], format!("elpmp-bench study {spec} --resolutions 20"));
    let check = || run(&["check", "--fingerprints", "--from", root.to_str().unwrap()]);
    let o = check();
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("2 reproduced bit for bit, 0 stale"), "{}", stdout(&o));

    // a recorded value one bit away: stale, with the value and the command that regenerates
    let mut t = s.clone();
    let x = t["fingerprint"]["values"][1]["linf_final_pct"].as_f64().unwrap();
    t["fingerprint"]["values"][1]["linf_final_pct"] = f64::from_bits(x.to_bits() + 1).into();
    put(&slab, &t);
    let o = check();
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    let text = stdout(&o);
    assert!(text.contains("fingerprint slab: FAIL") && text.contains("bquick N=30 linf_final_pct: recorded"), "{text}");
    assert!(
        text.contains(&format!(
            "regenerate them: elpmp-bench study slab --resolutions 30,60 --schemes elpmp,bquick --out {} --force",
            slab.display()
        )),
        "{text}"
    );
    put(&slab, &s);

    // the problem changed after the study (surface tension 1 % up): the short study no longer
    // gives what the committed study recorded
    let text = std::fs::read_to_string(&case).unwrap();
    assert!(text.contains("sigma = 24.5"));
    std::fs::write(&case, text.replace("sigma = 24.5", "sigma = 24.745")).unwrap();
    let o = check();
    assert_eq!(o.status.code(), Some(1), "{}", stdout(&o));
    assert!(stdout(&o).contains("fingerprint hysing-coarse: FAIL") && stdout(&o).contains("1 stale"), "{}", stdout(&o));
    std::fs::write(&case, text).unwrap();

    // a summary without a fingerprint fails, unless its folder is listed as made before them
    let mut t = f.clone();
    t.as_object_mut().unwrap().remove("fingerprint");
    put(&flow, &t);
    let o = check();
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("records no fingerprint: regenerate it"), "{}", stdout(&o));
    std::fs::write(root.join("not-fingerprinted"), "# made before fingerprints\nhysing-coarse  about 5 s\n").unwrap();
    let o = check();
    assert!(o.status.success(), "{}", stdout(&o));
    assert!(stdout(&o).contains("1 reproduced bit for bit, 0 stale, 1 listed without one"), "{}", stdout(&o));
    // a listed folder that has one is a list to mend
    put(&flow, &f);
    let o = check();
    assert_eq!(o.status.code(), Some(1));
    assert!(stdout(&o).contains("but has a fingerprint: remove it from the list"), "{}", stdout(&o));
}
