//! What a flow study will cost, said before it runs: the wall time of a committed run of the
//! same benchmark file, scaled to the resolution, box and end time asked.
//!
//! A run costs its steps times its cost per step. The cost per step grows with the cells (the
//! pressure's multigrid and the viscous conjugate gradients about linearly in them), the steps
//! with the resolution (the convective limit `dt ~ h`; where the capillary limit
//! `dt ~ h^(3/2)` binds they grow faster) and with the time simulated. From a committed run at
//! resolution `n0` of `cells0` cells to `t_end0` that took `T0` seconds:
//!
//! ```text
//! T ~ T0 (cells / cells0) (n / n0) (t_end / t_end0)
//! ```
//!
//! No constant is fitted: `T0` is a measured wall time (of the machine and threads that made
//! it), the exponents are those of the two limits above. The committed run is, of every
//! summary in `reports/` made from the same file (any of its variants: the law scales the box
//! and end time), the one of the same dimension at the largest resolution up to `n` (the
//! case's own folder first at a tie), else the smallest above it; its hot-bubble schemes that this study
//! does not run are taken out at their own measured wall time, and the schemes it runs that
//! the committed run lacks are named as not counted. Tested against every committed flow
//! study of more than one resolution, each finer run predicted from the coarser one: within a
//! factor 4 (measured 0.37 to 3.2; 0.43 to 1.84 from bases of 10 s and more).

use super::{find, Benchmark, SOLVER};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// An estimate of one resolution's wall time, and what it rests on.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// [s]
    pub seconds: f64,
    /// The committed run it is scaled from, and what it leaves out.
    pub basis: String,
}

/// A committed run: its resolution, its wall time [s] (the flow's row: the whole run), and
/// each hot-bubble scheme's own share [s].
#[derive(Clone, Debug)]
struct Committed {
    n: usize,
    wall_s: f64,
    schemes: BTreeMap<String, f64>,
}

/// The committed results folder (`reports/` beside `studies/`).
fn reports_root() -> PathBuf {
    let studies = crate::case::studies_dir();
    studies.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new(".")).join("reports")
}

/// The benchmark a committed summary ran (from its command and overrides) and its runs.
fn read_committed(dir: &Path) -> Option<(Benchmark, Vec<Committed>)> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let s: serde_json::Value = serde_json::from_str(&text).ok()?;
    let spec = s.get("command")?.as_str()?.split_whitespace().nth(2)?.to_string();
    let overrides: Vec<String> = s
        .get("overrides")
        .and_then(|o| o.as_array())
        .map(|a| a.iter().filter_map(|v| v.as_str().map(str::to_string)).collect())
        .unwrap_or_default();
    let (path, variant) = find(&spec)?;
    let b = Benchmark::load_with(&path, variant.as_deref(), &overrides).ok()?;
    let mut runs: BTreeMap<usize, Committed> = BTreeMap::new();
    for row in s.get("summary")?.as_array()? {
        let n = row.get("resolution")?.as_u64()? as usize;
        let scheme = row.get("scheme")?.as_str()?;
        let wall = row.get("wall_s")?.as_f64()?;
        let r = runs.entry(n).or_insert(Committed { n, wall_s: f64::NAN, schemes: BTreeMap::new() });
        if scheme == SOLVER {
            r.wall_s = wall;
        } else {
            r.schemes.insert(scheme.to_string(), wall);
        }
    }
    let runs: Vec<Committed> = runs.into_values().filter(|r| r.wall_s.is_finite() && r.wall_s > 0.0).collect();
    (!runs.is_empty()).then_some((b, runs))
}

impl Benchmark {
    /// Cells of the box at resolution `n`.
    pub fn cells(&self, n: usize) -> f64 {
        self.flow.size.iter().map(|l| l / self.flow.length * n as f64).product()
    }
}

/// `T0` of `from` at `n0` scaled to `b` at `n` (the module's law).
fn scale(b: &Benchmark, n: usize, from: &Benchmark, n0: usize, t0: f64) -> f64 {
    t0 * (b.cells(n) / from.cells(n0)) * (n as f64 / n0 as f64) * (b.flow.t_end / from.flow.t_end)
}

/// The estimate of `b` at resolution `n`, or None where no committed run of its file exists.
pub fn estimate(b: &Benchmark, n: usize) -> Option<Estimate> {
    let root = reports_root();
    let own = root.join(&b.name);
    let same_file = |p: &Path| std::fs::canonicalize(p).ok() == std::fs::canonicalize(&b.path).ok();
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root).ok()?.filter_map(|e| e.ok().map(|e| e.path())).collect();
    dirs.sort();
    // every committed run of the same file: of the same dimension, the largest resolution up
    // to `n` (the case's own folder first at a tie), else the smallest above it
    let key = |f: &Benchmark, r: &Committed, d: &Path| {
        let below = r.n <= n;
        (f.flow.size.len() == b.flow.size.len(), below, if below { r.n as i64 } else { -(r.n as i64) }, d == own)
    };
    let mut best: Option<(Benchmark, Committed, PathBuf)> = None;
    for d in &dirs {
        let Some((f, runs)) = read_committed(d).filter(|(f, _)| same_file(&f.path)) else { continue };
        let Some(r) = runs.into_iter().max_by_key(|r| key(&f, r, d)) else { continue };
        if best.as_ref().is_none_or(|(bf, br, bd)| key(&f, &r, d) > key(bf, br, bd)) {
            best = Some((f, r, d.clone()));
        }
    }
    let (from, run, dir) = best?;
    let run = &run;
    let labels = b.labels();
    let dropped: f64 = run.schemes.iter().filter(|(l, _)| !labels.contains(&l.as_str())).map(|(_, w)| w).sum();
    let uncounted: Vec<&str> =
        labels.iter().copied().filter(|l| *l != SOLVER && !run.schemes.contains_key(*l)).collect();
    let t0 = run.wall_s - dropped;
    let mut basis = format!("{} s of {} at {}, scaled by cells x steps", fmt_g(t0), dir.display(), run.n);
    if !uncounted.is_empty() {
        basis += &format!("; {} not in that run: not counted", uncounted.join(", "));
    }
    Some(Estimate { seconds: scale(b, n, &from, run.n, t0), basis })
}

fn fmt_g(s: f64) -> String {
    if s < 10.0 {
        format!("{s:.1}")
    } else {
        format!("{s:.0}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every committed flow study of more than one resolution: each finer run's wall time
    /// predicted from the one before it is within a factor 4 of what it took. Measured over
    /// the 9 committed pairs: 0.37 to 3.2 (predicted / taken), the extremes from runs of under
    /// 3 s (Hysing at h = 1/40 and 1/20; why those scale worst was not located); 0.43 to
    /// 1.84 from bases of 10 s and more. The law has no fitted constant, so this is no calibration. A
    /// change that drops a factor of the law (the steps' `n / n0`, or the cells) fails here.
    #[test]
    fn the_estimate_predicts_each_committed_finer_run_within_a_factor_4() {
        let mut pairs = 0;
        let mut ratios = Vec::new();
        for e in std::fs::read_dir(reports_root()).unwrap() {
            let dir = e.unwrap().path();
            let Some((b, runs)) = read_committed(&dir) else { continue };
            for w in runs.windows(2) {
                let predicted = scale(&b, w[1].n, &b, w[0].n, w[0].wall_s);
                let ratio = predicted / w[1].wall_s;
                ratios.push(format!("{} {}->{}: {ratio:.2}", dir.display(), w[0].n, w[1].n));
                assert!((0.25..=4.0).contains(&ratio), "{}", ratios.last().unwrap());
                pairs += 1;
            }
        }
        eprintln!("{}", ratios.join("\n"));
        assert!(pairs >= 6, "only {pairs} committed pairs: {ratios:?}");
    }

    /// The hot bubble at 16 cells per radius is estimated from its committed run at 8, at 4
    /// from the committed run of its `coarse` variant at 4 (another folder of the same file),
    /// and a study without the particle schemes costs less than one with them.
    #[test]
    fn the_hot_bubble_at_16_is_estimated_from_its_run_at_8() {
        let (p, v) = find("bubble").unwrap();
        let mut b = Benchmark::load(&p, v.as_deref()).unwrap();
        let all = estimate(&b, 16).unwrap();
        assert!(all.basis.contains("bubble at 8"), "{}", all.basis);
        // 8 times the cells and twice the steps: 16 times the committed wall time
        assert!(all.seconds > 10.0 * 2000.0, "{}", all.seconds);
        let at4 = estimate(&b, 4).unwrap();
        assert!(at4.basis.contains("bubble-coarse at 4"), "{}", at4.basis);
        b.select_schemes(&["bquick".to_string()]).unwrap();
        let fewer = estimate(&b, 16).unwrap();
        assert!(fewer.seconds < all.seconds, "{} against {}", fewer.seconds, all.seconds);
    }
}
