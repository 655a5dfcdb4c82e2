//! `index.html`: one page per study, self-contained (inline style, no script, nothing from the
//! network; the figures beside it by relative links): the case's description (the comment
//! that opens its case file) and citation, the command that regenerates the study, the
//! summary table, every threshold of the case file with its verdict against the summary just
//! produced ([`crate::check::evaluate`], as `check` judges it), the figures, and the VTK time
//! series when there are any. It is well-formed XML as well as HTML.

use super::StudyOutput;
use crate::check::{self, Verdict};
use crate::metrics::Metric;
use std::fmt::Write as _;

/// Text safe in XML content and double-quoted attributes.
fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A number for a table: four significant digits, as people write them.
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if !v.is_finite() {
        format!("{v}")
    } else if (1e-3..1e5).contains(&v.abs()) {
        let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        let e = v.abs().log10().floor() as i32;
        let m = format!("{:.3}", v / 10f64.powi(e));
        let m = m.trim_end_matches('0').trim_end_matches('.');
        format!("{m}e{e}")
    }
}

/// The opening comment of a case file, without its `#` marks (the case's description), in
/// paragraphs: a blank comment line ends one, and each `- ` item of a list is one.
pub fn description(case_text: &str) -> Vec<String> {
    let mut paragraphs = vec![String::new()];
    for line in case_text.lines() {
        let Some(rest) = line.strip_prefix('#') else { break };
        let rest = rest.trim();
        if rest.is_empty() {
            if !paragraphs.last().is_some_and(|p| p.is_empty()) {
                paragraphs.push(String::new());
            }
            continue;
        }
        if rest.starts_with("- ") && !paragraphs.last().is_some_and(|p| p.is_empty()) {
            paragraphs.push(String::new());
        }
        let p = paragraphs.last_mut().expect("one paragraph");
        if !p.is_empty() {
            p.push(' ');
        }
        p.push_str(rest);
    }
    paragraphs.retain(|p| !p.is_empty());
    paragraphs
}

/// The command that regenerates the study, the program named `elpmp-bench` whatever the path
/// it ran from.
fn regenerate(command: &str) -> String {
    std::iter::once("elpmp-bench").chain(command.split_whitespace().skip(1)).collect::<Vec<_>>().join(" ")
}

/// A number as a case file would write it: `1`, `0.5`, `1e-12`, `2.2`.
fn written(v: f64) -> String {
    let plain = format!("{v}");
    let sci = format!("{v:e}");
    if plain.len() <= sci.len() {
        plain
    } else {
        sci
    }
}

fn bound_text(v: &Verdict) -> String {
    match (v.bound.min, v.bound.max) {
        (Some(lo), Some(hi)) => format!("in [{}, {}]", written(lo), written(hi)),
        (None, Some(m)) => format!("≤ {}", written(m)),
        (Some(m), None) => format!("≥ {}", written(m)),
        (None, None) => "none".into(),
    }
}

const STYLE: &str = "div.wide{overflow-x:auto}body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;font-size:0.85em;margin:1em 0}th,td{border:1px solid #bbb;padding:0.25em 0.5em;text-align:right}\
th{background:#eee}td{white-space:nowrap}td.l{text-align:left;white-space:normal}tr.pass td.status{background:#d8f0d8}tr.fail td.status{background:#f6d0d0;font-weight:bold}\
tr.missing td.status{background:#f3e6c4}code,pre{background:#f4f4f4;padding:0.2em 0.4em}\
figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:0.9em;color:#555}";

/// A study's summary as the page shows it: the columns every row has (the scheme first, then
/// its description: resolution, steps, ...), as text, and the metrics that some row measured.
pub struct Summary {
    /// The leading columns' headers; the first is the scheme's.
    pub head: Vec<String>,
    /// Each metric column: (name as `summary.json` has it, what it measures).
    pub metrics: Vec<(String, String)>,
    /// Each row: its leading cells, then one value per metric column (None: not measured).
    pub rows: Vec<(Vec<String>, Vec<Option<f64>>)>,
}

/// What a study's page shows, whatever ran it (the scheme cases' runner or the two-phase
/// solver's).
pub struct Page<'a> {
    pub title: &'a str,
    /// The case's name (its report folder's) and kind, and the file it came from.
    pub name: &'a str,
    pub kind: &'a str,
    pub path: &'a std::path::Path,
    /// The case file's text (its opening comment is the description) and citation.
    pub case_text: &'a str,
    pub citation: &'a str,
    pub command: &'a str,
    pub overrides: &'a [String],
    pub summary: Summary,
    /// The data files beside the page that the summary's note links to.
    pub data: &'a [&'a str],
    /// Every threshold of the case, judged against this study's summary.
    pub verdicts: Vec<Verdict>,
    /// Whether this study ran (scheme, resolution).
    pub ran: &'a dyn Fn(&str, usize) -> bool,
    /// The names of the files written beside the page (figures `fig*.png` and `.svg`, VTK
    /// collections `vtk/*.pvd`), relative to the study folder, in the order they were written.
    pub files: &'a [String],
}

/// The page of study `s`: the scheme cases' [`Page`].
pub fn index(s: &StudyOutput, case_text: &str, files: &[String]) -> String {
    let case = s.case;
    let summary = &s.summary;
    let verdicts = check::evaluate(&case.thresholds, &|scheme, n, m| {
        summary.iter().find(|r| r.scheme == scheme && r.resolution == n).and_then(|r| r.measure(m))
    });
    let ran = |scheme: &str, n: usize| summary.iter().any(|r| r.scheme == scheme && r.resolution == n);
    // every metric that some run measured
    let metrics: Vec<Metric> =
        Metric::ALL.iter().copied().filter(|&m| summary.iter().any(|r| r.get(m).is_some())).collect();
    let head = ["scheme", "N", "dx [m]", "dt [s]", "steps", "substeps", "Courant", "t end [s]"];
    let rows = summary
        .iter()
        .map(|r| {
            let lead = vec![
                r.scheme.clone(),
                r.resolution.to_string(),
                num(r.dx),
                num(r.dt),
                r.steps.to_string(),
                r.substeps_text(),
                num(r.courant),
                num(r.t_final),
            ];
            (lead, metrics.iter().map(|&m| r.get(m)).collect())
        })
        .collect();
    render(&Page {
        title: &case.meta.title,
        name: &case.name,
        kind: &case.meta.kind,
        path: &case.path,
        case_text,
        citation: &case.meta.citation,
        command: &s.command,
        overrides: &s.overrides,
        summary: Summary {
            head: head.iter().map(|h| h.to_string()).collect(),
            metrics: metrics.iter().map(|m| (m.name().to_string(), m.doc().to_string())).collect(),
            rows,
        },
        data: &["summary.csv", "summary.json", "outputs.csv", "series.csv"],
        verdicts,
        ran: &ran,
        files,
    })
}

/// The page.
pub fn render(p: &Page) -> String {
    let files = p.files;
    // a figure's number, `fig12_...`; unnumbered figures after the numbered ones
    let fig_number = |f: &str| f.strip_prefix("fig").and_then(|r| r.split('_').next()?.parse::<u32>().ok());
    let mut figures: Vec<&String> =
        files.iter().filter(|f| f.ends_with(".png") && f.starts_with("fig") && !f.contains('/')).collect();
    // by figure number; within one, in the order the study wrote them (its schemes' order)
    figures.sort_by_key(|f| fig_number(f).unwrap_or(u32::MAX));
    let vtk: Vec<&String> = files.iter().filter(|f| f.starts_with("vtk") && f.ends_with(".pvd")).collect();
    let verdicts = &p.verdicts;
    let ran = p.ran;
    let path = p.path.display().to_string();
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n\
         <title>{} — elpmp-bench</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n",
        esc(p.title),
        esc(p.title)
    );
    let _ = writeln!(
        h,
        "<p>Case <code>{}</code> from <code>{}</code> (kind <code>{}</code>).</p>",
        esc(p.name),
        esc(&path),
        esc(p.kind)
    );
    h.push_str("<h2>Description</h2>\n");
    for para in description(p.case_text) {
        let _ = writeln!(h, "<p class=\"description\">{}</p>", esc(&para));
    }
    if !p.citation.is_empty() {
        let _ = writeln!(h, "<p class=\"citation\"><strong>Citation:</strong> {}</p>", esc(p.citation));
    }
    h.push_str("<h2>Regenerate</h2>\n");
    let _ = writeln!(h, "<pre class=\"command\">{}</pre>", esc(&regenerate(p.command)));
    if !p.overrides.is_empty() {
        let _ = writeln!(
            h,
            "<p><strong>Run with --param {}</strong>: its numbers are not the case file's, and the thresholds below do not apply to them.</p>",
            esc(&p.overrides.join(" "))
        );
    }
    h.push_str("<h2>Summary</h2>\n<div class=\"wide\"><table class=\"summary\">\n<tr>");
    for c in &p.summary.head {
        let _ = write!(h, "<th>{}</th>", esc(c));
    }
    for (name, doc) in &p.summary.metrics {
        // a metric's name may break after each underscore
        let _ = write!(h, "<th title=\"{}\">{}</th>", esc(doc), esc(name).replace('_', "_<wbr/>"));
    }
    // no wall time: it is the one thing two runs of the same study write differently, and the
    // page must be the same whichever way the study ran (one process or merged jobs); the
    // timings are in the data files
    h.push_str("</tr>\n");
    for (lead, values) in &p.summary.rows {
        h.push_str("<tr>");
        for (i, c) in lead.iter().enumerate() {
            let class = if i == 0 { " class=\"l\"" } else { "" };
            let _ = write!(h, "<td{class}>{}</td>", esc(c));
        }
        for v in values {
            let _ = write!(h, "<td>{}</td>", v.map_or("–".to_string(), num));
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</table></div>\n");
    let links: Vec<String> = p.data.iter().map(|f| format!("<a href=\"{f}\">{f}</a>")).collect();
    let _ = writeln!(
        h,
        "<p>Metrics as <code>summary.json</code> names them; hover a column for what it measures. \
         The data: {}.</p>",
        links.join(", ")
    );
    // the case as the command named it (`mixing-layer:coarse`), which `check` takes too
    let words: Vec<&str> = p.command.split_whitespace().collect();
    let spec = words.iter().position(|w| *w == "study").and_then(|i| words.get(i + 1)).copied().unwrap_or(p.name);
    let (ok, failed) = check::counts(verdicts);
    let missing = verdicts.iter().filter(|v| !ran(&v.bound.scheme, v.bound.resolution)).count();
    let _ = writeln!(
        h,
        "<h2>Thresholds</h2>\n<p class=\"counts\">{} thresholds of {}: {ok} within bounds, {} exceeded, {missing} not run by this study \
         (as <code>elpmp-bench check {} --from</code> this folder judges them). By kind: {}; <code>verify</code> \
         is against a reference independent of the code, <code>claim</code> a law, <code>regress</code> a band around \
         the code's own value (it guards change and proves nothing).</p>",
        verdicts.len(),
        esc(&path),
        failed - missing,
        esc(spec),
        check::kind_counts(verdicts.iter().map(|v| (v.bound.kind, v.pass)))
    );
    h.push_str("<table class=\"thresholds\">\n<tr><th>kind</th><th>scheme</th><th>N</th><th>metric</th><th>value</th><th>bound</th><th>status</th><th>where the bound comes from</th></tr>\n");
    for v in verdicts {
        let b = &v.bound;
        let (class, status) = if v.pass {
            ("pass", "pass")
        } else if !ran(&b.scheme, b.resolution) {
            ("missing", "FAIL: not run")
        } else if v.value.is_none() {
            ("fail", "FAIL: not measured")
        } else {
            ("fail", "FAIL")
        };
        let _ = writeln!(
            h,
            "<tr class=\"{class}\" data-kind=\"{}\" data-scheme=\"{}\" data-resolution=\"{}\" data-metric=\"{}\"><td class=\"l\">{}</td><td class=\"l\">{}</td><td>{}</td>\
             <td class=\"l\" title=\"{}\">{}</td><td>{}</td><td>{}</td><td class=\"status\">{status}</td><td class=\"l\">{}</td></tr>",
            b.kind.name(),
            esc(&b.scheme),
            b.resolution,
            b.metric.name(),
            b.kind.name(),
            esc(&b.scheme),
            b.resolution,
            esc(b.metric.doc()),
            b.metric.name(),
            v.value.map_or("missing".to_string(), num),
            esc(&bound_text(v)),
            esc(&b.why)
        );
    }
    h.push_str("</table>\n");
    if !figures.is_empty() {
        h.push_str("<h2>Figures</h2>\n");
    }
    for f in figures {
        let stem = f.trim_end_matches(".png");
        let _ = write!(h, "<figure><img src=\"{}\" alt=\"{}\"/><figcaption>{}", esc(f), esc(stem), esc(stem));
        let svg = format!("{stem}.svg");
        if files.contains(&svg) {
            let _ = write!(h, " (<a href=\"{}\">SVG</a>)", esc(&svg));
        }
        h.push_str("</figcaption></figure>\n");
    }
    if !vtk.is_empty() {
        h.push_str("<h2>VTK time series</h2>\n<p>One collection per run; open it in ParaView.</p>\n<ul>\n");
        for p in vtk {
            let _ = writeln!(h, "<li><a href=\"{}\">{}</a></li>", esc(p), esc(p));
        }
        h.push_str("</ul>\n");
    }
    h.push_str("</body>\n</html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_description_is_the_opening_comment_in_paragraphs() {
        let text = "# Title line\n#\n# first para\n# continues\n#\n# second:\n# - one\n#   more\n# - two\n\n[case]\n# not this\n";
        assert_eq!(description(text), ["Title line", "first para continues", "second:", "- one more", "- two"]);
    }

    #[test]
    fn table_numbers_read_as_written() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.7399), "1.740");
        assert_eq!(num(636.9578), "637.0");
        assert_eq!(num(2.02), "2.020");
        assert_eq!(num(3.2e-16), "3.2e-16");
        assert_eq!(num(-0.04), "-0.04000");
    }

    #[test]
    fn bounds_read_as_a_case_file_writes_them() {
        assert_eq!(written(1.0), "1");
        assert_eq!(written(1e-12), "1e-12");
        assert_eq!(written(0.001), "1e-3");
        assert_eq!(written(2.2), "2.2");
        assert_eq!(written(1e-5), "1e-5");
        assert_eq!(written(0.05), "0.05");
    }

    #[test]
    fn the_command_names_the_program_as_installed() {
        assert_eq!(regenerate("/tmp/x/target/release/elpmp-bench study slab"), "elpmp-bench study slab");
        assert_eq!(regenerate("./eb study gaussian:high --vtk"), "elpmp-bench study gaussian:high --vtk");
    }
}
