//! A temporary copy of the project's `studies/` and `reference/data/` folders, for tests that
//! load edited case files and references in process.

use std::path::{Path, PathBuf};

/// The text of a committed file, by path from the project root.
pub fn committed(rel: &str) -> String {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The committed case files of the scalar cases (not the flow benchmarks beside them, whose
/// `case.kind` is one of [`crate::flow_bench::KINDS`]): name and text, sorted by name.
pub fn case_files() -> Vec<(String, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut v: Vec<(String, String)> = std::fs::read_dir(&dir)
        .expect("studies/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read_to_string(&p).unwrap()))
        .filter(|(_, text)| {
            let kind = text
                .parse::<toml::Table>()
                .ok()
                .and_then(|t| t.get("case").and_then(|c| c.get("kind")).and_then(|k| k.as_str()).map(str::to_string));
            !kind.is_some_and(|k| crate::flow_bench::KINDS.contains(&k.as_str()))
        })
        .collect();
    v.sort();
    v
}

/// `studies/` and `reference/data/` in a temporary folder: case files are loaded from their
/// text with a path in its `studies/`, so their relative references resolve to its copies.
pub struct Fixture {
    pub dir: tempfile::TempDir,
}

impl Fixture {
    /// Copies of every file of `reference/data/`, `edit` applied to each (by name, text).
    pub fn new(edit: impl Fn(&str, String) -> String) -> Fixture {
        let dir = tempfile::tempdir().expect("temporary folder");
        std::fs::create_dir_all(dir.path().join("studies")).unwrap();
        let data = dir.path().join("reference/data");
        std::fs::create_dir_all(&data).unwrap();
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("reference/data");
        for e in std::fs::read_dir(src).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            std::fs::write(data.join(&name), edit(&name, std::fs::read_to_string(&p).unwrap())).unwrap();
        }
        Fixture { dir }
    }

    /// Where case file `name` (e.g. `cylinder.toml`) sits.
    pub fn case_path(&self, name: &str) -> PathBuf {
        self.dir.path().join("studies").join(name)
    }

    /// Where reference `name` (e.g. `cylinder_fem.csv`) sits.
    pub fn reference_path(&self, name: &str) -> PathBuf {
        self.dir.path().join("reference/data").join(name)
    }

    /// Load committed case `name` with `variant`, its references from this folder.
    pub fn load(&self, name: &str, variant: Option<&str>) -> anyhow::Result<crate::case::Case> {
        crate::case::from_text(&self.case_path(name), &committed(&format!("studies/{name}")), variant, &[])
    }
}
