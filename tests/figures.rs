//! The figures read as a paper's do: tick labels as people write numbers, the convergence
//! figure's log axes labelled at decades only, coinciding curves told apart in the legend, and
//! units in the axis labels. Read from the SVG text of a real study.

mod common;
use common::*;

/// Every `<text>` of an SVG file.
fn texts(svg: &std::path::Path) -> Vec<String> {
    let s = std::fs::read_to_string(svg).unwrap_or_else(|e| panic!("{}: {e}", svg.display()));
    s.split("<text")
        .skip(1)
        .filter_map(|t| Some(t.split_once('>')?.1.split("</text>").next()?.trim().to_string()))
        .collect()
}

/// A label in the machine's exponent form: `1.000e0`, `2.50e-1`.
fn machine_exponent(l: &str) -> bool {
    l.split(|c: char| c.is_whitespace() || c == '(' || c == ')').any(|w| {
        w.split_once('e').is_some_and(|(m, e)| {
            m.contains('.') && m.ends_with('0') && m.parse::<f64>().is_ok() && e.parse::<i32>().is_ok()
        }) || w.ends_with("e0")
    })
}

#[test]
fn slab_figures_have_human_ticks_decades_and_told_apart_curves() {
    let d = tmp();
    let out = d.path().join("slab");
    let o = run(&[
        "study",
        "slab",
        "--resolutions",
        "30,60",
        "--schemes",
        "elpmp,bquick,quick",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for fig in ["fig4_convergence", "fig7_linf_time_schemes", "fig8_variance_schemes", "fig2_profiles_elpmp"] {
        let t = texts(&out.join(format!("{fig}.svg")));
        assert!(!t.is_empty(), "{fig}: no text");
        for l in &t {
            assert!(!machine_exponent(l), "{fig}: label `{l}`");
        }
    }
    let t = texts(&out.join("fig4_convergence.svg"));
    // dx 0.025 and 0.05 m, L_inf between 0.1 and 2 %: the enclosing decades, and nothing else
    let numbers: Vec<&String> = t.iter().filter(|l| l.parse::<f64>().is_ok()).collect();
    assert!(!numbers.is_empty());
    for n in &numbers {
        let v: f64 = n.parse().unwrap();
        assert!((v.log10() - v.log10().round()).abs() < 1e-9, "convergence tick `{n}` is not a decade");
    }
    assert!(t.iter().any(|l| l == "0.01") && t.iter().any(|l| l == "0.1"), "{t:?}");
    assert!(t.iter().any(|l| l.starts_with("quick (order") && l.ends_with(", on bquick")), "{t:?}");
    assert!(t.iter().any(|l| l == "dx [m]") && t.iter().any(|l| l.contains("L_inf [% of")), "{t:?}");
    let t = texts(&out.join("fig8_variance_schemes.svg"));
    assert!(t.iter().any(|l| l == "variance ratio [-]") && t.iter().any(|l| l == "t [s]"), "{t:?}");
}
