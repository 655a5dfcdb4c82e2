//! A case file's `[variants.NAME]` tables: one syntax for every case file, the scalar cases'
//! and the flow benchmarks' alike.
//!
//! Each key of a variant is a path into the base file, written as a quoted dotted key
//! (`"setup.radius" = 0.02`), as TOML's own dotted key (`setup.radius = 0.02`) or as a
//! sub-table (`[variants.NAME.setup]` with `radius = 0.02`); the three are the same:
//!
//! - the value at the end of the path replaces the base's value there (tables on the way that
//!   the base lacks are made);
//! - a table merges key by key into the base's table of that name, except a `reference` table,
//!   which replaces the base's whole (a variant is another problem, whose reference values are
//!   its own);
//! - an array, a `[[threshold]]` list among them, replaces the base's whole.

use anyhow::{anyhow, bail, Result};
use std::path::Path;

/// Set each `--param KEY=VALUE` over the table of the case file at `path`, after its variant:
/// `KEY` a dotted path of the file's tables whose tables exist (`schemes.elpmp.c_n`,
/// `time.factor`, `flow.sigma`), `VALUE` a TOML value (a number, a boolean, an array, a quoted
/// string) or else a bare string; the value replaces the one there. One syntax for every case
/// file, as for a variant's keys.
pub fn set_params(path: &Path, table: &mut toml::Table, params: &[String]) -> Result<()> {
    for p in params {
        set_param(table, p).map_err(|e| anyhow!("--param {p}: {e} ({})", path.display()))?;
    }
    Ok(())
}

fn set_param(table: &mut toml::Table, param: &str) -> std::result::Result<(), String> {
    let (key, value) = param.split_once('=').ok_or("give KEY=VALUE, KEY a dotted key of the case file")?;
    let path: Vec<&str> = key.trim().split('.').collect();
    if path.iter().any(|k| k.is_empty()) {
        return Err(format!("`{key}` is not a dotted key"));
    }
    let value = match format!("v = {value}").parse::<toml::Table>() {
        Ok(mut t) => t.remove("v").expect("parsed v"),
        Err(_) => toml::Value::String(value.trim().to_string()),
    };
    let (last, parents) = path.split_last().expect("a key");
    let mut t = table;
    for (i, k) in parents.iter().enumerate() {
        t = match t.get_mut(*k) {
            Some(toml::Value::Table(inner)) => inner,
            Some(_) => return Err(format!("`{}` is not a table", path[..=i].join("."))),
            None => return Err(format!("no table `{}` in the file", path[..=i].join("."))),
        };
    }
    t.insert(last.to_string(), value);
    Ok(())
}

/// The base table of the file at `path` with its variant `v` applied, the `variants` table
/// removed. An unknown variant is refused, listing the file's variants; a path through a
/// value that is not a table is refused, naming the key.
pub fn apply(path: &Path, mut table: toml::Table, v: &str) -> Result<toml::Table> {
    let file = path.display();
    let all = match table.remove("variants") {
        Some(toml::Value::Table(t)) => t,
        Some(_) => bail!("{file}: key `variants` must be a table of tables"),
        None => bail!("{file}: no table `variants`, so `:{v}` names nothing"),
    };
    let chosen = match all.get(v) {
        Some(toml::Value::Table(t)) => t,
        Some(_) => bail!("{file}: key `variants.{v}` must be a table"),
        None => bail!(
            "{file}: table `variants` has no `{v}` (variants: {})",
            all.keys().cloned().collect::<Vec<_>>().join(", ")
        ),
    };
    for (key, value) in chosen {
        set(&mut table, key, value).map_err(|e| anyhow!("{file}: key `variants.{v}.\"{key}\"`: {e}"))?;
    }
    Ok(table)
}

/// Set the dotted `key` of `table` to `value` by the rules above.
fn set(table: &mut toml::Table, key: &str, value: &toml::Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        bail!("`{key}` is not a dotted key");
    }
    let (last, parents) = parts.split_last().expect("split gives one part at least");
    let mut t = table;
    for (i, p) in parents.iter().enumerate() {
        t = t
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| anyhow!("`{}` is not a table", parts[..=i].join(".")))?;
    }
    match (t.get_mut(*last), value) {
        (Some(toml::Value::Table(base)), toml::Value::Table(over)) if *last != "reference" => {
            for (k, v) in over {
                set(base, k, v)?;
            }
        }
        _ => {
            t.insert(last.to_string(), value.clone());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn apply_text(text: &str, v: &str) -> Result<toml::Table> {
        apply(Path::new("f.toml"), text.parse().unwrap(), v)
    }

    const BASE: &str = r#"
[setup]
radius = 0.01
inside = "air"
[reference]
speed = 0.2
width = 0.5
[[threshold]]
metric = "a"
[[threshold]]
metric = "b"
"#;

    /// A quoted dotted key, TOML's dotted key and a sub-table set the same value and keep the
    /// rest of the base's table.
    #[test]
    fn the_three_spellings_of_a_key_are_one() {
        let spellings = [
            "[variants.v]\n\"setup.radius\" = 0.02\n",
            "[variants.v]\nsetup.radius = 0.02\n",
            "[variants.v.setup]\nradius = 0.02\n",
        ];
        let got: Vec<toml::Table> = spellings.iter().map(|s| apply_text(&format!("{BASE}{s}"), "v").unwrap()).collect();
        let setup = got[0]["setup"].as_table().unwrap();
        assert_eq!(setup["radius"].as_float(), Some(0.02));
        assert_eq!(setup["inside"].as_str(), Some("air"));
        assert!(got[0].get("variants").is_none());
        assert_eq!(got[0], got[1]);
        assert_eq!(got[0], got[2]);
    }

    /// A `reference` table and a threshold list replace the base's whole; a path the base
    /// lacks is made.
    #[test]
    fn a_reference_table_and_a_list_replace_the_base_whole() {
        let t = apply_text(
            &format!("{BASE}[variants.v]\nstudy.resolutions = [4]\n[variants.v.reference]\nspeed = 0.3\n[[variants.v.threshold]]\nmetric = \"c\"\n"),
            "v",
        )
        .unwrap();
        let r = t["reference"].as_table().unwrap();
        assert_eq!(r.len(), 1, "{r:?}");
        assert_eq!(r["speed"].as_float(), Some(0.3));
        let th = t["threshold"].as_array().unwrap();
        assert_eq!(th.len(), 1);
        assert_eq!(t["study"]["resolutions"].as_array().unwrap().len(), 1);
    }

    /// An unknown variant lists the known ones; a path through a value is refused naming the key.
    #[test]
    fn bad_variants_are_refused_naming_the_key() {
        let e = apply_text(&format!("{BASE}[variants.a]\n[variants.b]\n"), "c").unwrap_err().to_string();
        assert!(e.contains("f.toml") && e.contains("has no `c`") && e.contains("a, b"), "{e}");
        let e = apply_text(&format!("{BASE}[variants.v]\n\"setup.radius.x\" = 1\n"), "v").unwrap_err().to_string();
        assert!(e.contains("variants.v.\"setup.radius.x\"") && e.contains("`setup.radius` is not a table"), "{e}");
        let e = apply_text(BASE, "v").unwrap_err().to_string();
        assert!(e.contains("no table `variants`"), "{e}");
    }
}
