//! What a case-file table's keys are, for the case-file reference: every table's keys are the
//! field names serde's derive declares for the struct that reads it ([`fields`]), and each
//! struct carries beside it the unit, default and meaning of each key (`KEYS`). The reference
//! made of them is [`crate::case_reference`], whose test holds the two equal, so a key added to
//! a struct without its line, or a line left for a key that is gone, fails.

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

#[cfg(test)]
mod tests {
    use super::*;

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
