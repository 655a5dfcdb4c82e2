//! The case-file reference (`docs/case-files.md`), made from the loader's own schema: every
//! table's keys are the field names serde's derive declares for the struct that reads it
//! ([`fields`]), and each struct carries beside it the unit, default and meaning of each key
//! (`KEYS`). A test holds the two equal, so a key added to a struct without its line, or a
//! line left for a key that is gone, fails; a second test holds the committed reference equal
//! to [`markdown`] (`ELPMP_WRITE_DOCS=1 cargo test --release case_file_reference` rewrites it).
//! `elpmp-bench keys` prints the same reference from the running build.

use serde::de::{self, Deserialize, Deserializer, Visitor};

/// One key of a table.
pub struct Key {
    pub name: &'static str,
    /// SI unit; `-` for a ratio or a count, empty for text, a boolean or a table.
    pub unit: &'static str,
    /// `required`, or what applies when the key is left out.
    pub default: &'static str,
    /// What it is, with the limits the loader enforces.
    pub meaning: &'static str,
}

/// A table of a case file: where it sits, which case kinds read it, the struct's own field
/// names, and the description of each.
pub struct KeyTable {
    /// `[setup]`, `[flow]`, `top level`.
    pub table: &'static str,
    /// The `case.kind` values whose files hold it (`every scalar case`, `slab`).
    pub kinds: &'static str,
    pub fields: &'static [&'static str],
    pub keys: &'static [Key],
}

/// The field names that `T`'s derived `Deserialize` accepts (a struct with named fields).
pub fn fields<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("probe")
        }
    }
    impl std::error::Error for Stop {}
    impl de::Error for Stop {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    impl<'de> Deserializer<'de> for Probe<'_> {
        type Error = Stop;
        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            *self.0 = fields;
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut found: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut found));
    found
}

/// Every table of every case kind, in the order of the reference.
pub fn tables() -> Vec<KeyTable> {
    let mut t = super::parse::keys_tables();
    t.extend([
        super::slab::keys_table(),
        super::gaussian::keys_table(),
        super::cylinder::keys_table(),
        super::cellular::keys_table(),
        super::hill_sphere::keys_table(),
        super::mixing_layer::keys_table(),
    ]);
    t.extend(crate::flow_bench::keys_tables());
    t
}

/// The reference as Markdown: a section per table, a row per key.
pub fn markdown() -> String {
    let mut s = String::from(
        "# Case files: every key\n\n\
         Made from the loader's own schema by `src/cases/keys.rs` (a test fails when this file and \
         the loader disagree; `ELPMP_WRITE_DOCS=1 cargo test --release case_file_reference` \
         rewrites it). A case file is TOML: `studies/NAME.toml` for a scalar case, \
         `studies/flow/NAME.toml` for a flow benchmark. Units are SI; `-` marks a ratio or a \
         count. A key the loader does not know is refused, naming it. `[variants.NAME]` tables \
         hold dotted keys (`\"setup.radius\" = 0.02`) that replace the base file's values for \
         `CASE:NAME`. A `[schemes.LABEL]` table names its registry scheme (`scheme = \"elpmp\"`, \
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

    /// The probe reads a struct's fields, renamed ones under their TOML names.
    #[test]
    fn the_probe_reads_field_names() {
        #[derive(serde::Deserialize)]
        #[allow(dead_code)]
        struct S {
            a: f64,
            #[serde(rename = "b-c")]
            b: Option<String>,
        }
        assert_eq!(fields::<S>(), ["a", "b-c"]);
    }
}
