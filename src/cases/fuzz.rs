//! Mutated inputs never panic the loader, and every refusal names the file and a key or line.
//!
//! Case files: every committed `studies/*.toml` (each variant, and the base where it runs),
//! with keys dropped, duplicated, retyped or set out of range, lines dropped or duplicated,
//! and random byte edits. Reference CSVs: the committed tables with fields replaced by
//! non-numbers, non-finite or empty values, `# param` values changed, lines dropped or
//! duplicated, and random byte edits, loaded by their committed case. Deterministic: the
//! generator's seed is fixed.

use super::fixture::{case_files, committed, Fixture};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// One edit; its numbers pick the key, line or byte (modulo how many there are) and the value.
type Op = (u8, u64, u64);

/// Values of other types and out of range, for retyped and out-of-range keys.
fn odd_value(pick: u64) -> toml::Value {
    use toml::Value::*;
    match pick % 16 {
        0 => Float(f64::NAN),
        1 => Float(f64::INFINITY),
        2 => Float(f64::NEG_INFINITY),
        3 => Float(0.0),
        4 => Float(-1.0),
        5 => Float(1e300),
        6 => Float(-1e-300),
        7 => Integer(0),
        8 => Integer(-1),
        9 => Integer(i64::MAX),
        10 => String("x".into()),
        11 => String(std::string::String::new()),
        12 => Boolean(true),
        13 => Array(vec![]),
        14 => Array(vec![Float(f64::NAN), Integer(2)]),
        _ => Table(toml::Table::new()),
    }
}

/// Every key path of `t`, tables included.
fn paths(t: &toml::Table, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    for (k, v) in t {
        prefix.push(k.clone());
        out.push(prefix.clone());
        if let Some(sub) = v.as_table() {
            paths(sub, prefix, out);
        }
        if let Some(arr) = v.as_array() {
            for (i, x) in arr.iter().enumerate() {
                if let Some(sub) = x.as_table() {
                    prefix.push(format!("#{i}"));
                    paths(sub, prefix, out);
                    prefix.pop();
                }
            }
        }
        prefix.pop();
    }
}

/// The table holding the last key of `path` (`#i` steps into an array of tables).
fn parent<'a>(t: &'a mut toml::Table, path: &[String]) -> Option<&'a mut toml::Table> {
    let mut t = t;
    let mut i = 0;
    while i + 1 < path.len() {
        let v = t.get_mut(&path[i])?;
        t = match path[i + 1].strip_prefix('#') {
            Some(k) if i + 2 < path.len() => {
                i += 1;
                v.as_array_mut()?.get_mut(k.parse::<usize>().ok()?)?.as_table_mut()?
            }
            _ => v.as_table_mut()?,
        };
        i += 1;
    }
    Some(t)
}

/// Text edits: drop or duplicate a line, or replace, insert or delete a byte.
fn edit_text(text: &str, (op, a, b): Op) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    match op % 5 {
        0 if !lines.is_empty() => {
            lines.remove(a as usize % lines.len());
            lines.join("\n")
        }
        1 if !lines.is_empty() => {
            let i = a as usize % lines.len();
            lines.insert(i, lines[i]);
            lines.join("\n")
        }
        _ => {
            let mut bytes = text.as_bytes().to_vec();
            let i = a as usize % (bytes.len() + 1);
            let alphabet = b"=[].\"#,-0123456789eE\n abcnif";
            let byte = alphabet[b as usize % alphabet.len()];
            match op % 5 {
                2 if i < bytes.len() => bytes[i] = byte,
                3 => bytes.insert(i, byte),
                _ if i < bytes.len() => {
                    bytes.remove(i);
                }
                _ => {}
            }
            String::from_utf8_lossy(&bytes).into_owned()
        }
    }
}

/// A case file with `ops` applied: structural edits on its table, then text edits.
fn mutate_case(text: &str, ops: &[Op]) -> String {
    let mut table: toml::Table = text.parse().expect("committed case files parse");
    let mut text_ops = Vec::new();
    for &(op, a, b) in ops {
        let mut all = Vec::new();
        paths(&table, &mut Vec::new(), &mut all);
        let path = &all[a as usize % all.len()];
        let key = path.last().unwrap().clone();
        match (op % 4, parent(&mut table, path)) {
            (0, Some(t)) => {
                t.remove(&key);
            }
            (1, Some(t)) => {
                // retyped or out of range; an array's entries too
                let v = odd_value(b);
                match t.get_mut(&key) {
                    Some(toml::Value::Array(arr)) if !arr.is_empty() && b % 3 == 0 => {
                        let i = (b / 3) as usize % arr.len();
                        arr[i] = v;
                    }
                    _ => {
                        t.insert(key, v);
                    }
                }
            }
            (2, Some(t)) => {
                // a scalar's value duplicated into a sibling: an unknown key, or the same key twice in the text
                if let Some(v) = t.get(&key).cloned() {
                    t.insert(format!("{key}_"), v);
                }
            }
            _ => text_ops.push((op, a, b)),
        }
    }
    let mut text = toml::to_string(&table).expect("a table serialises");
    for op in text_ops {
        if op.0 % 4 == 3 && op.1 % 2 == 0 {
            // the same key twice
            if let Some(l) = text.lines().find(|l| l.contains(" = ")).map(str::to_string) {
                text = text.replacen(&l, &format!("{l}\n{l}"), 1);
            }
        } else {
            text = edit_text(&text, op);
        }
    }
    text
}

/// A reference CSV with `ops` applied: fields replaced, `# param` values changed, text edits.
fn mutate_csv(text: &str, ops: &[Op]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let mut out_ops = Vec::new();
    for &(op, a, b) in ops {
        let i = a as usize % lines.len();
        match op % 3 {
            0 if !lines[i].starts_with('#') => {
                let mut fields: Vec<String> = lines[i].split(',').map(str::to_string).collect();
                let k = b as usize % fields.len();
                fields[k] = ["NaN", "inf", "-inf", "", "x", "1e400", "-1", "0", "3.5"][(b / 7) as usize % 9].into();
                lines[i] = fields.join(",");
            }
            1 => {
                let params: Vec<usize> = (0..lines.len()).filter(|&j| lines[j].starts_with("# param ")).collect();
                if !params.is_empty() {
                    let j = params[a as usize % params.len()];
                    let (k, _) = lines[j].split_once('=').unwrap();
                    let v = ["0.5", "\"air\"", "nan", "", "[1, 2]", "1.2.3", "301", "\"\""][b as usize % 8];
                    lines[j] = format!("{k}= {v}");
                }
            }
            _ => out_ops.push((op, a, b)),
        }
    }
    let mut text = lines.join("\n");
    for op in out_ops {
        text = edit_text(&text, op);
    }
    text
}

/// Load, catching a panic; a refusal must name `file` and a key, table or line.
fn check_load(
    case_path: &Path,
    text: &str,
    variant: Option<&str>,
    file: &str,
    input: &str,
) -> Result<(), TestCaseError> {
    QUIET.with(|q| q.set(true));
    let r = catch_unwind(AssertUnwindSafe(|| crate::case::from_text(case_path, text, variant, &[])));
    QUIET.with(|q| q.set(false));
    match r {
        Err(_) => Err(TestCaseError::fail(format!("the loader panicked on\n{input}"))),
        Ok(Ok(_)) => Ok(()),
        Ok(Err(e)) => {
            let m = format!("{e:#}");
            let names_file = m.contains(file);
            let names_key = ["key `", "keys `", "table `", "line "].iter().any(|k| m.contains(k));
            if names_file && names_key {
                Ok(())
            } else {
                Err(TestCaseError::fail(format!("refusal without file and key or line: {m}\ninput:\n{input}")))
            }
        }
    }
}

thread_local! {
    /// Whether a panic on this thread is caught by [`check_load`] (its message is then not printed).
    static QUIET: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Print panics as usual except those [`check_load`] catches.
fn quiet_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !QUIET.with(|q| q.get()) {
                default(info)
            }
        }));
    });
}

fn runner(cases: u32, seed: u8) -> TestRunner {
    let config = Config { cases, failure_persistence: None, max_shrink_iters: 200, ..Config::default() };
    TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]))
}

/// The loads a committed file runs: each variant, and the base where it runs or has none.
fn specs(text: &str) -> Vec<Option<String>> {
    let t: toml::Table = text.parse().unwrap();
    let base_runs = t.get("case").and_then(|c| c.get("base_runs")).and_then(|b| b.as_bool()) == Some(true);
    match t.get("variants").and_then(|v| v.as_table()) {
        None => vec![None],
        Some(vs) => base_runs.then_some(None).into_iter().chain(vs.keys().map(|k| Some(k.clone()))).collect(),
    }
}

/// The committed cylinder table, every tenth row kept (and the radii at the ends), so a load
/// is cheap.
fn thin_cylinder(text: String) -> String {
    let mut out = Vec::new();
    let mut k = 0;
    for l in text.lines() {
        let outer = l.split(',').nth(2).and_then(|r| r.parse::<f64>().ok()).is_some_and(|r| r <= 0.0 || r >= 0.849);
        if l.starts_with('#') || l.starts_with("variant,") || outer || k % 10 == 0 {
            out.push(l);
        }
        if !l.starts_with('#') {
            k += 1;
        }
    }
    out.join("\n") + "\n"
}

/// The committed Hill-sphere table on every fourth r and theta of each grid (and its last
/// ones, so theta still runs from 0 to pi and r reaches the table's ends), still a full grid per
/// time and phase, so a load is cheap (the whole table makes a load about 20 times slower).
fn thin_hill_sphere(text: String) -> String {
    use std::collections::BTreeMap;
    // per (time, phase): the distinct r and theta fields in their order
    let mut axes: BTreeMap<(String, String), (Vec<String>, Vec<String>)> = BTreeMap::new();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("time_s"))
        .map(|l| l.split(',').collect())
        .collect();
    for f in &rows {
        let (r, th) = axes.entry((f[0].into(), f[1].into())).or_default();
        if r.last().map(String::as_str) != Some(f[2]) {
            r.push(f[2].into());
        }
        if !th.iter().any(|t| t == f[3]) {
            th.push(f[3].into());
        }
    }
    let every_fourth = |v: &[String]| -> Vec<String> {
        v.iter().enumerate().filter(|(k, _)| k % 4 == 0 || k + 1 == v.len()).map(|(_, x)| x.clone()).collect()
    };
    let kept: BTreeMap<_, _> =
        axes.into_iter().map(|(k, (r, th))| (k, (every_fourth(&r), every_fourth(&th)))).collect();
    let mut out: Vec<&str> = text.lines().filter(|l| l.starts_with('#') || l.starts_with("time_s")).collect();
    let lines = text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("time_s"));
    for (l, f) in lines.zip(&rows) {
        let (r, th) = &kept[&(f[0].to_string(), f[1].to_string())];
        if r.iter().any(|x| x == f[2]) && th.iter().any(|x| x == f[3]) {
            out.push(l);
        }
    }
    out.join("\n") + "\n"
}

fn fixture() -> Fixture {
    Fixture::new(|name, text| match name {
        "cylinder_fem.csv" => thin_cylinder(text),
        "hill_sphere_fem.csv" => thin_hill_sphere(text),
        _ => text,
    })
}

const CASE_COUNT: u32 = 100_000;
const CSV_COUNT: u32 = 10_000;

#[test]
fn mutated_case_files_are_refused_by_name_never_by_panic() {
    let fx = fixture();
    let seeds: Vec<(String, String, Option<String>)> = case_files()
        .into_iter()
        .flat_map(|(name, text)| specs(&text).into_iter().map(move |v| (name.clone(), text.clone(), v)))
        .collect();
    // every seed loads unedited
    for (name, text, v) in &seeds {
        crate::case::from_text(&fx.case_path(name), text, v.as_deref(), &[])
            .unwrap_or_else(|e| panic!("{name} {v:?}: {e:#}"));
    }
    quiet_panics();
    let start = std::time::Instant::now();
    let strategy = (0..seeds.len(), prop::collection::vec(any::<Op>(), 1..4));
    let result = runner(CASE_COUNT, 1).run(&strategy, |(s, ops)| {
        let (name, text, v) = &seeds[s];
        let edited = mutate_case(text, &ops);
        let path = fx.case_path(name);
        check_load(&path, &edited, v.as_deref(), &path.display().to_string(), &edited)
    });
    eprintln!("{CASE_COUNT} mutated case files in {:.1} s", start.elapsed().as_secs_f64());
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn mutated_reference_tables_are_refused_by_name_never_by_panic() {
    let fx = fixture();
    let seeds = [("slab.toml", None, "slab_fem.csv"), ("cylinder.toml", Some("water-in-air"), "cylinder_fem.csv")];
    let originals: Vec<String> =
        seeds.iter().map(|(_, _, csv)| std::fs::read_to_string(fx.reference_path(csv)).unwrap()).collect();
    for (name, v, _) in seeds {
        fx.load(name, v).unwrap_or_else(|e| panic!("{name}: {e:#}"));
    }
    quiet_panics();
    let start = std::time::Instant::now();
    let strategy = (0..seeds.len(), prop::collection::vec(any::<Op>(), 1..4));
    let result = runner(CSV_COUNT, 2).run(&strategy, |(s, ops)| {
        let (name, v, csv) = seeds[s];
        let edited = mutate_csv(&originals[s], &ops);
        let csv_path = fx.reference_path(csv);
        std::fs::write(&csv_path, &edited).unwrap();
        let r = check_load(&fx.case_path(name), &committed(&format!("studies/{name}")), v, csv, &edited);
        std::fs::write(&csv_path, &originals[s]).unwrap();
        r
    });
    eprintln!("{CSV_COUNT} mutated reference tables in {:.1} s", start.elapsed().as_secs_f64());
    if let Err(e) = result {
        panic!("{e}");
    }
}
