//! The case-file reference (`docs/case-files.md`): every table of every case kind, each made
//! from its loader's own schema ([`crate::cases::keys`]), so the reference and the loader
//! cannot disagree; a test compares the committed file with what [`markdown`] makes.

use crate::cases::keys::KeyTable;
use crate::cases::{cellular, cylinder, gaussian, hill_sphere, mixing_layer, parse, slab};

/// Every table of every case kind, in the order of the reference.
pub fn tables() -> Vec<KeyTable> {
    let mut t = parse::keys_tables();
    t.extend([
        slab::keys_table(),
        gaussian::keys_table(),
        cylinder::keys_table(),
        cellular::keys_table(),
        hill_sphere::keys_table(),
        mixing_layer::keys_table(),
    ]);
    t.extend(crate::flow_bench::keys_tables());
    t
}

/// The reference as Markdown: a section per table, a row per key.
pub fn markdown() -> String {
    let mut s = String::from(
        "# Case files: every key\n\n\
         Made from the loader's own schema by `src/case_reference.rs` (a test fails when this file and \
         the loader disagree; `ELPMP_WRITE_DOCS=1 cargo test --release case_file_reference` \
         rewrites it). A case file is TOML: `studies/NAME.toml` for a scalar case, \
         `studies/flow/NAME.toml` for a flow benchmark. Units are SI; `-` marks a ratio or a \
         count. A key the loader does not know is refused, naming it. `[variants.NAME]` tables, \
         in every case file alike, hold what `CASE:NAME` changes in the base file: a key is a \
         path into it, written `\"setup.radius\" = 0.02`, `setup.radius = 0.02` or as a \
         sub-table `[variants.NAME.setup]`, all three the same; a value replaces the base's, a \
         table merges key by key into the base's (a `reference` table replaces it whole), a \
         list (`[[variants.NAME.threshold]]`) replaces the base's list. A `[schemes.LABEL]` table names its registry scheme (`scheme = \"elpmp\"`, \
         `elpmp-bench list` shows them) and takes that scheme's own parameters (an unknown one \
         is refused, naming those the scheme reads), and `substeps` (a whole number, or \
         `\"auto\"` with `stable_fraction` in (0, 1]) for every scheme.\n",
    );
    for t in tables() {
        s += &format!("\n## {} ({})\n\n| key | unit | default | meaning |\n|---|---|---|---|\n", t.table, t.kinds);
        // the loader's fields, in its order, each with its description
        for name in t.fields {
            match t.keys.iter().find(|k| k.name == *name) {
                Some(k) => {
                    s += &format!("| `{name}` | {} | {} | {} |\n", k.unit, k.default, k.meaning.replace('|', "\\|"))
                }
                None => s += &format!("| `{name}` | ? | ? | (not described) |\n"),
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each table's described keys are exactly its struct's fields.
    #[test]
    fn every_key_of_the_loader_is_described_and_nothing_else() {
        for t in tables() {
            assert!(!t.fields.is_empty(), "{} ({}): the probe found no fields", t.table, t.kinds);
            let mut have: Vec<&str> = t.keys.iter().map(|k| k.name).collect();
            let mut want: Vec<&str> = t.fields.to_vec();
            have.sort_unstable();
            want.sort_unstable();
            assert_eq!(have, want, "{} ({}): described keys against the loader's fields", t.table, t.kinds);
        }
    }

    /// The committed reference is what [`markdown`] makes.
    #[test]
    fn case_file_reference_is_current() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/case-files.md");
        let made = markdown();
        if std::env::var_os("ELPMP_WRITE_DOCS").is_some() {
            std::fs::write(&path, &made).unwrap();
        }
        let committed = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            committed == made,
            "{} is not what the loader's schema makes: run ELPMP_WRITE_DOCS=1 cargo test --release case_file_reference",
            path.display()
        );
    }
}
