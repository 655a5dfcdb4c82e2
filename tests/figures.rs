//! The figures read as a paper's do: tick labels as people write numbers, the convergence
//! figure's log axes labelled at decades only, coinciding curves told apart in the legend, and
//! units in the axis labels. Read from the SVG text of a real study.

mod common;
use common::*;
use std::path::Path;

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

/// One drawn element of an SVG: its tag and attributes, in drawing order.
struct Element {
    tag: String,
    attrs: std::collections::HashMap<String, String>,
}

fn elements(svg: &Path) -> Vec<Element> {
    let s = std::fs::read_to_string(svg).unwrap_or_else(|e| panic!("{}: {e}", svg.display()));
    s.split('<')
        .skip(1)
        .filter(|e| !e.starts_with('/'))
        .map(|e| {
            let head = e.split('>').next().unwrap_or_default();
            let tag = head.split_whitespace().next().unwrap_or_default().to_string();
            let mut attrs = std::collections::HashMap::new();
            for part in head.split("\" ") {
                if let Some((k, v)) = part.split_once("=\"") {
                    let k = k.split_whitespace().last().unwrap_or_default();
                    attrs.insert(k.to_string(), v.trim_end_matches(['"', '/']).trim_end_matches('"').to_string());
                }
            }
            Element { tag, attrs }
        })
        .collect()
}

fn num(e: &Element, k: &str) -> f64 {
    e.attrs.get(k).and_then(|v| v.parse().ok()).unwrap_or(f64::NAN)
}

/// Whether the segment `a`–`b` passes through the box (grown by `r`): sampled finely enough for
/// pixels.
fn crosses(a: (f64, f64), b: (f64, f64), (x0, y0, x1, y1): (f64, f64, f64, f64), r: f64) -> bool {
    let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) as usize).max(1);
    (0..=n).any(|k| {
        let t = k as f64 / n as f64;
        let (x, y) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        x > x0 - r && x < x1 + r && y > y0 - r && y < y1 + r
    })
}

/// Every legend box of `svg` (plotters draws it as a translucent white rectangle, then its
/// border, labels and samples) and the data drawn before it: lines (stroke width 2 or 3) and
/// markers (circles). A legend covers no piece of data, not even by a pixel. The number of
/// legends checked.
fn legends_cover_no_data(svg: &Path) -> usize {
    let els = elements(svg);
    let is_legend = |e: &Element| {
        e.tag == "rect"
            && e.attrs.get("opacity").is_some_and(|o| o == "0.85")
            && e.attrs.get("fill").is_some_and(|f| f == "#FFFFFF")
    };
    let mut boxes = Vec::new();
    let mut data: Vec<(Vec<(f64, f64)>, f64)> = Vec::new();
    let mut in_legend = false;
    for e in &els {
        if is_legend(e) {
            let (x, y) = (num(e, "x"), num(e, "y"));
            boxes.push((x, y, x + num(e, "width"), y + num(e, "height")));
            in_legend = true;
            continue;
        }
        if e.tag == "line" {
            in_legend = false; // the next panel's mesh
        }
        if in_legend {
            continue;
        }
        match e.tag.as_str() {
            "polyline" if e.attrs.get("stroke-width").is_some_and(|w| w == "2" || w == "3") => {
                let pts: Vec<(f64, f64)> = e.attrs["points"]
                    .split_whitespace()
                    .filter_map(|p| p.split_once(',').and_then(|(x, y)| Some((x.parse().ok()?, y.parse().ok()?))))
                    .collect();
                data.push((pts, 0.0));
            }
            "circle" => data.push((vec![(num(e, "cx"), num(e, "cy"))], num(e, "r"))),
            _ => {}
        }
    }
    for b in &boxes {
        for (pts, r) in &data {
            let hit = if pts.len() == 1 {
                crosses(pts[0], pts[0], *b, *r)
            } else {
                pts.windows(2).any(|w| crosses(w[0], w[1], *b, 0.0))
            };
            assert!(!hit, "{}: the legend at {b:?} covers data at {pts:?}", svg.display());
        }
    }
    boxes.len()
}

/// The axis titles (plotters writes the vertical one rotated, the horizontal one raised above
/// its baseline) each carry a unit in brackets, `[-]` for a pure number.
fn axes_have_units(svg: &Path) {
    let s = std::fs::read_to_string(svg).unwrap();
    let mut n = 0;
    for t in s.split("<text").skip(1) {
        let (head, body) = t.split_once('>').unwrap();
        let label = body.split("</text>").next().unwrap().trim();
        if head.contains("transform=\"rotate(270") || head.contains("dy=\"-0.5ex\"") {
            n += 1;
            assert!(
                label.contains('[') && label.ends_with(']') || label.contains("] ("),
                "{}: axis `{label}` has no unit",
                svg.display()
            );
        }
    }
    assert!(n >= 2, "{}: {n} axis titles found", svg.display());
}

/// Every SVG figure of a study of the Gaussian (profiles, norms, variance), the Hill sphere
/// (the cooling panels) and Hysing (rise velocity with its reference point, shapes): no legend
/// covers data, every axis has its unit.
#[test]
fn legends_leave_data_free_and_axes_carry_units() {
    let d = tmp();
    let studies: [&[&str]; 3] = [
        &["gaussian:high", "--resolutions", "45,90", "--schemes", "elpmp,bquick,upwind"],
        &["hill_sphere:coarse", "--resolutions", "24", "--schemes", "elpmp,bquick"],
        &["hysing:coarse", "--resolutions", "20"],
    ];
    let (mut checked, mut legends) = (0, 0);
    for (k, args) in studies.iter().enumerate() {
        let out = d.path().join(format!("s{k}"));
        let o = run(&[&["study"], *args, &["--out", out.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        for f in std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().path()) {
            if f.extension().is_some_and(|x| x == "svg") {
                legends += legends_cover_no_data(&f);
                axes_have_units(&f);
                checked += 1;
            }
        }
    }
    assert!(checked >= 15 && legends >= 12, "{checked} figures, {legends} legends checked");
}
