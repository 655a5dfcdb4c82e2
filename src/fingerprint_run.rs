//! Running fingerprints: what a study records of its short study, and `check --fingerprints`,
//! which runs every committed summary's short study again and compares ([`crate::fingerprint`]
//! holds what a fingerprint is).

use crate::{fingerprint, plan, run_study, Cli, Command, Outcome};
use anyhow::{anyhow, Context, Result};
use clap::Parser;
use std::path::PathBuf;

/// What a study of `spec` records as its fingerprint (`record` false: nothing): its rows at its
/// coarsest resolution, or with a short variant ([`fingerprint::short_args`]) that variant run
/// now in this process (its own rows when it is that variant).
pub(crate) fn record_fingerprint(
    record: bool,
    spec: &str,
    short: Option<&str>,
    schemes: Option<&[String]>,
    (resolutions, at_default): (&[usize], bool),
    params: &[String],
) -> Result<fingerprint::Record> {
    if !record {
        return Ok(fingerprint::Record::None);
    }
    let args = fingerprint::short_args(spec, short, schemes, resolutions, params);
    let command = plan::shell_join(
        &["elpmp-bench".to_string(), "study".to_string()].into_iter().chain(args.clone()).collect::<Vec<_>>(),
    );
    match short {
        None => return Ok(fingerprint::Record::Own { command, resolution: resolutions.iter().min().copied() }),
        // the short variant itself, at its own resolutions
        Some(_) if args[0].replace('-', "_") == spec.replace('-', "_") && at_default => {
            return Ok(fingerprint::Record::Own { command, resolution: None })
        }
        Some(_) => {}
    }
    fingerprint_of(&args).map(fingerprint::Record::Of)
}

/// The fingerprint of short study `args` (`study` arguments), run now in this process into a
/// folder removed after: `{command, values}`.
pub(crate) fn fingerprint_of(args: &[String]) -> Result<serde_json::Value> {
    let tmp = tempfile::tempdir().context("cannot make a folder for the fingerprint's study")?;
    let out = tmp.path().join("short");
    let mut argv: Vec<String> = vec!["elpmp-bench".into(), "study".into()];
    argv.extend(args.iter().cloned());
    let command = plan::shell_join(&argv);
    argv.extend(["--out".into(), out.display().to_string(), "--as-fingerprint".into()]);
    let cli = Cli::try_parse_from(&argv).map_err(|e| anyhow!("the fingerprint's study `{command}`: {e}"))?;
    let Command::Study(a) = cli.command else { unreachable!("parsed as `study`") };
    eprintln!("fingerprint: running its short study `{command}` first");
    run_study(a).with_context(|| format!("the fingerprint's study `{command}`"))?;
    eprintln!("fingerprint: recorded the values of `{command}`");
    let p = out.join("summary.json");
    let text = std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    let json: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", p.display()))?;
    Ok(serde_json::json!({"command": command, "values": fingerprint::values(&json)}))
}

/// The folders of `root` listed in `root/not-fingerprinted` (one per line, `#` a comment): the
/// committed studies made before fingerprints, each to be regenerated.
pub(crate) fn not_fingerprinted(root: &std::path::Path) -> Result<Vec<String>> {
    let p = root.join("not-fingerprinted");
    let Ok(text) = std::fs::read_to_string(&p) else { return Ok(Vec::new()) };
    Ok(text
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(|l| l.split_whitespace().next().unwrap_or(l).to_string())
        .collect())
}

/// `check --fingerprints`: every study folder of `root` against its fingerprint, its short
/// study run now.
pub(crate) fn check_fingerprints(root: &std::path::Path) -> Result<Outcome> {
    let listed = not_fingerprinted(root)?;
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .with_context(|| format!("cannot read {}", root.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    dirs.sort();
    let (mut same, mut stale, mut without, mut failed) = (0, 0, 0, 0);
    for dir in &dirs {
        let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let p = dir.join("summary.json");
        let text = std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| anyhow!("{}: {e}", p.display()))?;
        let command = v.get("command").and_then(|c| c.as_str()).unwrap_or("(no command)");
        let regenerate = format!("{command} --out {} --force", dir.display());
        let is_listed = listed.contains(&name);
        let Some(f) = v.get("fingerprint") else {
            if is_listed {
                println!("fingerprint {name}: none (made before fingerprints; listed in not-fingerprinted)");
                without += 1;
            } else {
                println!(
                    "fingerprint {name}: FAIL: {} records no fingerprint: regenerate it: {regenerate}",
                    p.display()
                );
                failed += 1;
            }
            continue;
        };
        if is_listed {
            println!(
                "fingerprint {name}: FAIL: listed in {} but has a fingerprint: remove it from the list",
                root.join("not-fingerprinted").display()
            );
            failed += 1;
            continue;
        }
        let short = f.get("command").and_then(|c| c.as_str()).unwrap_or_default();
        let words: Vec<String> = short.split_whitespace().map(String::from).collect();
        if words.len() < 3 || words[1] != "study" || words.iter().any(|w| w.starts_with('\'') || w.starts_with('"')) {
            return Err(anyhow!(
                "{}: key `fingerprint.command` = `{short}` is not a `study` command this check can run",
                p.display()
            ));
        }
        let now = fingerprint_of(&words[2..])?;
        let d = fingerprint::differences(&f["values"], &now["values"], 8);
        if d.is_empty() {
            println!("fingerprint {name}: ok ({short} gives every value recorded, bit for bit)");
            same += 1;
        } else {
            println!("fingerprint {name}: FAIL: `{short}` no longer gives the values the committed study recorded:");
            for line in &d {
                println!("    {line}");
            }
            println!("  the committed results are stale: regenerate them: {regenerate}");
            stale += 1;
        }
    }
    println!(
        "fingerprints of {}: {same} reproduced bit for bit, {stale} stale, {without} listed without one, {failed} failed otherwise",
        root.display()
    );
    Ok(if stale + failed == 0 { Outcome::Ok } else { Outcome::ThresholdsFailed })
}
