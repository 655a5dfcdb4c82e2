//! The README's table of cases names exactly what `elpmp-bench list` prints, so a case added,
//! renamed or removed cannot leave the README behind.

mod common;
use common::*;
use std::collections::BTreeSet;

#[test]
fn the_readme_lists_every_case_by_its_list_name() {
    let o = run(&["list"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // the indented names before the line that starts the schemes
    let listed: BTreeSet<String> = stdout(&o)
        .lines()
        .take_while(|l| !l.starts_with("schemes:"))
        .filter(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect();
    assert!(listed.contains("slab") && listed.contains("hysing:case2"), "{listed:?}");
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = readme.split("\n## Cases\n").nth(1).expect("a `## Cases` section");
    let section = section.split("\n## ").next().unwrap();
    let mut named = BTreeSet::new();
    // the rows below the header (whose first cell is "`list` name")
    for row in section.lines().filter(|l| l.starts_with("| `") && !l.starts_with("| `list` name")) {
        let first = row.split('|').nth(1).unwrap();
        named.extend(first.split('`').skip(1).step_by(2).map(String::from));
    }
    let missing: Vec<_> = listed.difference(&named).collect();
    let extra: Vec<_> = named.difference(&listed).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "README lacks {missing:?}; README names {extra:?}, which `list` does not"
    );
}
