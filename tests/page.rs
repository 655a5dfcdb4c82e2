//! The report page of a study: well-formed, every image it shows exists beside it, every
//! threshold of the case file is on it with the verdict `check --from` gives, and the case's
//! citation and regenerating command are there.

mod common;
use common::*;

/// (scheme, resolution, metric, kind) of every bound the case file's thresholds expand to.
fn expected_bounds(case: &str) -> Vec<(String, usize, String, String)> {
    let t: toml::Table = std::fs::read_to_string(studies(case)).unwrap().parse().unwrap();
    let mut res: Vec<usize> =
        t["study"]["resolutions"].as_array().unwrap().iter().map(|v| v.as_integer().unwrap() as usize).collect();
    res.sort();
    let mut out = Vec::new();
    for th in t["threshold"].as_array().unwrap() {
        let scheme = th["scheme"].as_str().unwrap().to_string();
        let metric = th["metric"].as_str().unwrap().to_string();
        let kind = th["kind"].as_str().unwrap().to_string();
        let at: Vec<usize> = match th.get("resolution") {
            Some(n) => vec![n.as_integer().unwrap() as usize],
            None if metric.starts_with("order_") => res[1..].to_vec(),
            None => res.clone(),
        };
        out.extend(at.into_iter().map(|n| (scheme.clone(), n, metric.clone(), kind.clone())));
    }
    out
}

/// Every image and link of the page is a file beside it, by a relative link: the images.
fn images_and_links_are_beside<'a>(doc: &'a roxmltree::Document, out: &std::path::Path) -> Vec<&'a str> {
    let imgs: Vec<&str> =
        doc.descendants().filter(|n| n.has_tag_name("img")).filter_map(|n| n.attribute("src")).collect();
    for src in &imgs {
        assert!(!src.contains("://") && !src.starts_with('/'), "not relative: {src}");
        assert!(out.join(src).is_file(), "broken image {src}");
    }
    for n in doc.descendants().filter(|n| n.has_tag_name("a")) {
        let href = n.attribute("href").unwrap();
        assert!(out.join(href).is_file(), "broken link {href}");
    }
    imgs
}

#[test]
fn the_page_shows_existing_figures_and_every_threshold_with_checks_verdict() {
    let d = tmp();
    let out = d.path().join("slab");
    let o =
        run(&["study", "slab", "--resolutions", "30,60", "--schemes", "elpmp,bquick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(out.join("index.html")).expect("index.html");
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(&html, opts).expect("the page is well-formed");
    let imgs = images_and_links_are_beside(&doc, &out);
    assert!(imgs.len() >= 8, "{imgs:?}");
    // nothing from the network: no address but the XHTML namespace's
    let rest = html.replace("xmlns=\"http://www.w3.org/1999/xhtml\"", "");
    assert!(!rest.contains("http://") && !rest.contains("https://") && !rest.contains("<script"));
    // every threshold, with the verdict check gives from the same folder
    let check = run(&["check", "slab", "--from", out.to_str().unwrap()]);
    let table = stdout(&check);
    let rows: Vec<roxmltree::Node> =
        doc.descendants().filter(|n| n.has_tag_name("tr") && n.attribute("data-metric").is_some()).collect();
    let bounds = expected_bounds("slab");
    assert_eq!(rows.len(), bounds.len());
    for (scheme, n, metric, kind) in &bounds {
        let row = rows
            .iter()
            .find(|r| {
                r.attribute("data-scheme") == Some(scheme)
                    && r.attribute("data-resolution") == Some(&n.to_string())
                    && r.attribute("data-metric") == Some(metric)
                    && r.attribute("data-kind") == Some(kind.as_str())
            })
            .unwrap_or_else(|| panic!("{kind} threshold {scheme} {n} {metric} is not on the page"));
        let line = table
            .lines()
            .find(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                w.len() >= 4 && w[0] == kind && w[1] == scheme && w[2] == n.to_string() && w[3] == metric
            })
            .unwrap_or_else(|| panic!("check prints no {kind} {scheme} {n} {metric}: {table}"));
        let check_pass = line.trim_end().ends_with(" ok");
        assert_eq!(row.attribute("class") == Some("pass"), check_pass, "{scheme} {n} {metric}: {line}");
    }
    // thresholds at Nx = 120, which this study did not run, are failures that say so
    assert!(rows
        .iter()
        .any(|r| r.attribute("data-resolution") == Some("120") && r.attribute("class") == Some("missing")));
    assert!(rows.iter().any(|r| r.attribute("class") == Some("pass")));
    let text: String = doc.descendants().filter_map(|n| n.text()).collect();
    assert!(text.contains("Cleary & Monaghan"), "no citation");
    assert!(text.contains("elpmp-bench study slab --resolutions 30,60 --schemes elpmp,bquick"), "no command");
    assert!(text.contains("Air (left) at 300 K against water (right) at 301 K"), "no description");
}

/// A flow benchmark's page is the same page: its figures exist beside it, and every threshold
/// is on it with the verdict `check --from` gives (the solver's rows under scheme `flow`).
#[test]
fn a_flow_benchmark_page_shows_its_figures_and_checks_verdicts() {
    let d = tmp();
    let out = d.path().join("hysing-coarse");
    let o = run(&["study", "hysing:coarse", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(out.join("index.html")).expect("index.html");
    let opts = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(&html, opts).expect("the page is well-formed");
    let imgs = images_and_links_are_beside(&doc, &out);
    for want in ["fig_rise_velocity.png", "fig_centroid.png", "fig_shape.png", "fig_shapes.png"] {
        assert!(imgs.contains(&want), "{want} is not on the page: {imgs:?}");
    }
    // the verdicts: the rows of check's table, each on the page with its status
    let check = run(&["check", "hysing:coarse", "--from", out.to_str().unwrap()]);
    assert!(check.status.success(), "{}", stderr(&check));
    let table = stdout(&check);
    let lines: Vec<Vec<&str>> = table
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>())
        .filter(|w| w.len() >= 4 && ["verify", "claim", "regress"].contains(&w[0]))
        .collect();
    let rows: Vec<roxmltree::Node> =
        doc.descendants().filter(|n| n.has_tag_name("tr") && n.attribute("data-metric").is_some()).collect();
    assert!(!lines.is_empty());
    assert_eq!(rows.len(), lines.len(), "{table}");
    for w in &lines {
        let row = rows
            .iter()
            .find(|r| {
                r.attribute("data-kind") == Some(w[0])
                    && r.attribute("data-scheme") == Some(w[1])
                    && r.attribute("data-resolution") == Some(w[2])
                    && r.attribute("data-metric") == Some(w[3])
            })
            .unwrap_or_else(|| panic!("{w:?} is not on the page"));
        assert_eq!(row.attribute("class") == Some("pass"), w.last() == Some(&"ok"), "{w:?}");
        assert_eq!(w[1], "flow");
    }
    let text: String = doc.descendants().filter_map(|n| n.text()).collect();
    assert!(text.contains("elpmp-bench study hysing:coarse"), "no command");
    assert!(text.contains("Hysing et al. 2009"), "no description");
}
