//! `elpmp-bench bench --against OTHER_BINARY`: this build and another timed in one sitting.
//!
//! Two builds timed minutes apart on a shared machine differ by as much as the machine varies
//! (1.5-2x here). So the two run in turn: `rounds` pairs of runs of the same `bench` (case,
//! resolutions, scheme, steps, threads), the first of each pair alternating, each run its own
//! process writing its own `bench.csv` (and `profile.csv` where the build writes one). Per
//! resolution, and per phase where both builds profile their steps, `against.csv` holds each
//! build's median, least and largest milliseconds per step and the ratio of the medians
//! (other over this: above 1, this build is faster). Only the `scheme`, `resolution` and
//! `ms_per_step` columns of the other build's files are read, by name, so a build from before
//! the profile existed can be compared.

use crate::report::write_atomic;
use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What both builds are asked to time.
pub struct Args {
    pub case: String,
    pub resolutions: Vec<usize>,
    pub scheme: String,
    pub steps: usize,
    /// `--param KEY=VALUE` over the case file, given to both builds.
    pub params: Vec<String>,
}

/// The two builds, in the order `against.csv` names them.
const BUILDS: [&str; 2] = ["this", "other"];

/// `other` runs in `other_dir` (its own checkout, whose case files it reads; default: here),
/// this build here.
pub fn run(
    other: &Path,
    other_dir: Option<&Path>,
    args: &Args,
    rounds: usize,
    threads: Option<usize>,
    out: Option<PathBuf>,
) -> Result<()> {
    if rounds == 0 {
        bail!("--rounds must be at least 1");
    }
    let other = other.canonicalize().with_context(|| format!("--against {}: no such binary", other.display()))?;
    if !other.is_file() {
        bail!("--against {}: not a file", other.display());
    }
    let this = std::env::current_exe().context("cannot find this program's own binary")?;
    if let Some(d) = other_dir {
        if !d.is_dir() {
            bail!("--against-in {}: not a folder", d.display());
        }
    }
    let here = std::env::current_dir().context("cannot read the working folder")?;
    let cwd = [here.clone(), other_dir.map_or(here.clone(), Path::to_path_buf)];
    let dir = out.unwrap_or_else(|| crate::report::destination::default_out("bench"));
    // absolute: the other build may run elsewhere
    let dir = if dir.is_absolute() { dir } else { here.join(dir) };
    let runs = dir.join("against-runs");
    std::fs::create_dir_all(&runs).with_context(|| format!("cannot create {}", runs.display()))?;
    let bins = [this.as_path(), other.as_path()];
    // per build: (resolution, phase) -> ms per step of every run; phase "" is the whole step
    let mut ms: [BTreeMap<(usize, String), Vec<f64>>; 2] = [BTreeMap::new(), BTreeMap::new()];
    for round in 0..rounds {
        let order = if round % 2 == 0 { [0, 1] } else { [1, 0] };
        for b in order {
            let folder = runs.join(format!("{}-{}", BUILDS[b], round + 1));
            eprintln!("round {}/{rounds}: {} ({})", round + 1, BUILDS[b], bins[b].display());
            run_one(bins[b], &cwd[b], args, threads, &folder)?;
            read_times(&folder, &mut ms[b])?;
        }
    }
    for (b, m) in ms.iter().enumerate() {
        for &n in &args.resolutions {
            if !m.contains_key(&(n, String::new())) {
                bail!(
                    "{} build ({}): its bench.csv has no row for {} at {n}",
                    BUILDS[b],
                    bins[b].display(),
                    args.scheme
                );
            }
        }
    }
    let mut csv = String::from(
        "scheme,resolution,phase,this_median_ms,this_min_ms,this_max_ms,other_median_ms,other_min_ms,other_max_ms,ratio,rounds\n",
    );
    println!(
        "{} against {} ({rounds} runs each, alternated; ms per step; ratio = other / this)",
        this.display(),
        other.display()
    );
    println!(
        "{:>6} {:<34} {:>22} {:>22} {:>7}",
        "N", "phase", "this: median [range]", "other: median [range]", "ratio"
    );
    for (key, a) in &ms[0] {
        let Some(o) = ms[1].get(key) else { continue };
        let (sa, so) = (stats(a), stats(o));
        let ratio = so.0 / sa.0;
        let phase = if key.1.is_empty() { "(whole step)" } else { key.1.as_str() };
        println!(
            "{:>6} {:<34} {:>9.3} [{:.3}-{:.3}] {:>9.3} [{:.3}-{:.3}] {:>7.3}",
            key.0, phase, sa.0, sa.1, sa.2, so.0, so.1, so.2, ratio
        );
        csv += &format!(
            "{},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{rounds}\n",
            args.scheme, key.0, key.1, sa.0, sa.1, sa.2, so.0, so.1, so.2, ratio
        );
    }
    write_atomic(&dir.join("against.csv"), csv.as_bytes())?;
    println!("wrote {} (each run's files under {})", dir.join("against.csv").display(), runs.display());
    Ok(())
}

/// One `bench` of `bin` into `folder`.
fn run_one(bin: &Path, cwd: &Path, args: &Args, threads: Option<usize>, folder: &Path) -> Result<()> {
    let mut c = Command::new(bin);
    c.current_dir(cwd);
    if let Some(t) = threads {
        c.arg("--threads").arg(t.to_string());
    }
    let res: Vec<String> = args.resolutions.iter().map(|n| n.to_string()).collect();
    c.args(["bench", &args.case, "--resolutions", &res.join(","), "--scheme", &args.scheme]);
    for p in &args.params {
        c.args(["--param", p]);
    }
    c.args(["--steps", &args.steps.to_string(), "--out"]).arg(folder);
    let o = c.output().with_context(|| format!("cannot run {}", bin.display()))?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        let tail: Vec<&str> = err.lines().rev().take(5).collect();
        bail!(
            "{} bench failed ({}): {}",
            bin.display(),
            o.status,
            tail.into_iter().rev().collect::<Vec<_>>().join(" / ")
        );
    }
    Ok(())
}

/// The whole step's and (where written) each phase's ms per step from `folder`'s files.
fn read_times(folder: &Path, into: &mut BTreeMap<(usize, String), Vec<f64>>) -> Result<()> {
    let bench = folder.join("bench.csv");
    // one scheme per file: every row is one of its resolutions
    for row in rows(&bench, &["resolution", "ms_per_step"])? {
        into.entry((parse(&bench, "resolution", &row[0])? as usize, String::new())).or_default().push(parse(
            &bench,
            "ms_per_step",
            &row[1],
        )?);
    }
    let profile = folder.join("profile.csv");
    if profile.exists() {
        for row in rows(&profile, &["resolution", "phase", "part", "ms_per_step"])? {
            let phase = if row[2].is_empty() { row[1].clone() } else { format!("{}: {}", row[1], row[2]) };
            into.entry((parse(&profile, "resolution", &row[0])? as usize, phase)).or_default().push(parse(
                &profile,
                "ms_per_step",
                &row[3],
            )?);
        }
    }
    Ok(())
}

/// The named columns of every row of a CSV file.
fn rows(path: &Path, cols: &[&str]) -> Result<Vec<Vec<String>>> {
    let mut r = csv::Reader::from_path(path).with_context(|| format!("cannot read {}", path.display()))?;
    let head = r.headers().with_context(|| format!("{}: no header", path.display()))?.clone();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| head.iter().position(|h| h == *c).with_context(|| format!("{}: no column `{c}`", path.display())))
        .collect::<Result<_>>()?;
    let mut out = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        out.push(idx.iter().map(|&i| rec.get(i).unwrap_or("").to_string()).collect());
    }
    Ok(out)
}

fn parse(path: &Path, col: &str, v: &str) -> Result<f64> {
    let x: f64 = v.parse().with_context(|| format!("{}: `{col}` = `{v}` is not a number", path.display()))?;
    if !x.is_finite() {
        bail!("{}: `{col}` = {v} is not finite", path.display());
    }
    Ok(x)
}

/// (median, least, largest) of a non-empty list.
fn stats(v: &[f64]) -> (f64, f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    let median = if s.len() % 2 == 1 { s[m] } else { 0.5 * (s[m - 1] + s[m]) };
    (median, s[0], s[s.len() - 1])
}

#[cfg(test)]
mod tests {
    use super::stats;

    #[test]
    fn median_and_range() {
        assert_eq!(stats(&[3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
        assert_eq!(stats(&[4.0, 1.0, 2.0, 3.0]), (2.5, 1.0, 4.0));
    }
}
