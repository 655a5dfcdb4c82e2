//! `elpmp-bench bench`: wall-clock throughput of whole scheme steps on a case's problem (a
//! scheme step is one of the study's substeps where the case file asks for them).
//! (Criterion benches in `benches/` time the same step under a statistics harness.)

use crate::case;
use crate::report::write_atomic;
use anyhow::{anyhow, bail, Context, Result};
use schemes::mesh::Flow;
use schemes::{SchemeError, Transport};
use std::path::PathBuf;
use std::time::Instant;

pub fn run(
    case_name: String,
    params: &[String],
    resolutions: Vec<usize>,
    scheme: String,
    steps: usize,
    out: Option<PathBuf>,
) -> Result<()> {
    let case = case::load_with(&case_name, params)?;
    case.check_resolutions("--resolutions", &resolutions)?;
    if steps == 0 {
        return Err(anyhow!("--steps must be at least 1"));
    }
    let run = case.select_schemes(Some(std::slice::from_ref(&scheme)))?.remove(0);
    let threads = rayon::current_num_threads();
    let mut profiles = Vec::new();
    let mut csv = String::from(
        "scheme,resolution,samples,substeps,steps,ms_per_step,pairs_per_step,pairs_per_s,pairs_per_s_per_core,\
         cell_updates_per_s,cell_updates_per_s_per_core,ns_per_sample_step,threads\n",
    );
    println!(
        "{:<12} {:>6} {:>9} {:>4} {:>11} {:>13} {:>12} {:>14} {:>14} {:>16} {:>16}",
        "scheme",
        "N",
        "samples",
        "sub",
        "ms/step",
        "pairs/step",
        "pairs/s",
        "pairs/s/core",
        "cells/s",
        "cells/s/core",
        "ns/sample-step"
    );
    for n in resolutions {
        let problem = case.kind.problem(n, case.n_pc)?;
        let dt = case.dt(problem.mesh.dx(0), problem.alpha_max(), case.kind.advective_speed())?;
        // the velocities of the study's first step (for a solved flow: its initial field)
        let source = crate::cases::flow_source(case.kind.as_ref(), &problem.mesh, dt)?;
        let flow = source.initial().clone();
        let mut s = schemes::build(&run.scheme, &problem, &run.params).map_err(|e| anyhow!("{e}"))?;
        // the study's step: the case's dt in the scheme's substeps (a step below is one of them)
        let sub = run.substeps_for(dt, s.stable_dt(&flow));
        let dt_sub = dt / sub as f64;
        s.advance(&flow, dt_sub).map_err(|e| anyhow!("{}: {e}", run.label))?;
        let np = s.samples().len();
        let (wall, pairs, cells) =
            timed(s.as_mut(), &flow, dt_sub, steps).map_err(|e| anyhow!("{}: {e}", run.label))?;
        // the same number of steps again, phase by phase (not in the timing above)
        if s.profile().map(|p| p.start()).is_some() {
            let (pwall, ..) = timed(s.as_mut(), &flow, dt_sub, steps).map_err(|e| anyhow!("{}: {e}", run.label))?;
            let p = s.profile().context("the profile went missing")?;
            p.stop();
            profiles.push((run.label.clone(), n, pwall, p.clone()));
        }
        let (pps, cps) = (pairs as f64 / wall, cells as f64 / wall);
        let ns = 1e9 * wall / (np * steps) as f64;
        let per_core = |v: f64| v / threads as f64;
        println!(
            "{:<12} {:>6} {:>9} {:>4} {:>11.3} {:>13} {:>12.4e} {:>14.4e} {:>14.4e} {:>16.4e} {:>16.1}",
            run.label,
            n,
            np,
            sub,
            1e3 * wall / steps as f64,
            pairs / steps as u64,
            pps,
            per_core(pps),
            cps,
            per_core(cps),
            ns
        );
        csv += &format!(
            "{},{n},{np},{sub},{steps},{:e},{},{:e},{:e},{:e},{:e},{:e},{threads}\n",
            run.label,
            1e3 * wall / steps as f64,
            pairs / steps as u64,
            pps,
            per_core(pps),
            cps,
            per_core(cps),
            ns
        );
    }
    let dir = out.unwrap_or_else(|| crate::report::destination::default_out("bench"));
    std::fs::create_dir_all(&dir)?;
    write_atomic(&dir.join("bench.csv"), csv.as_bytes())?;
    if !params.is_empty() {
        println!("over the case file: {}", params.join(" "));
    }
    println!("threads: {threads}; wrote {}", dir.join("bench.csv").display());
    if !profiles.is_empty() {
        let simd = schemes::simd_build();
        let mut pcsv = String::from(PROFILE_HEADER);
        for (label, n, wall, p) in &profiles {
            println!("\n{label} at {n}, phase by phase ({steps} more steps, {:.3} ms a step; pair passes on the {simd} build; {threads} threads):", 1e3 * wall / steps as f64);
            println!("  {:<34} {:>10} {:>7} {:>13} {:>10}", "phase", "ms/step", "share", "pairs/step", "ns/pair");
            let per_step = |v: f64| 1e3 * v / steps as f64;
            for r in p.rows() {
                let ns_pair = if r.pairs > 0 { format!("{:.2}", 1e9 * r.secs / r.pairs as f64) } else { String::new() };
                println!(
                    "  {:<34} {:>10.3} {:>6.1}% {:>13} {:>10}",
                    r.label(),
                    per_step(r.secs),
                    100.0 * r.secs / wall,
                    if r.pairs > 0 { (r.pairs / steps as u64).to_string() } else { String::new() },
                    ns_pair
                );
                pcsv += &format!(
                    "{label},{n},{},{},{:e},{:e},{},{simd},{threads}\n",
                    r.phase,
                    r.part.name(),
                    per_step(r.secs),
                    r.secs / wall,
                    r.pairs / steps as u64
                );
            }
            let rest = wall - p.total();
            println!("  {:<34} {:>10.3} {:>6.1}%", "(not in a phase)", per_step(rest), 100.0 * rest / wall);
            pcsv +=
                &format!("{label},{n},(not in a phase),,{:e},{:e},0,{simd},{threads}\n", per_step(rest), rest / wall);
        }
        write_atomic(&dir.join("profile.csv"), pcsv.as_bytes())?;
        println!("wrote {}", dir.join("profile.csv").display());
    }
    Ok(())
}

/// The columns of `profile.csv`: a row per phase and part of the profiled steps; `share` is
/// of the profiled steps' wall time ([`schemes::profile`]).
pub const PROFILE_HEADER: &str = "scheme,resolution,phase,part,ms_per_step,share,pairs_per_step,simd,threads\n";

/// `steps` steps of `dt` [s]: (wall time [s], pairs, cell updates). The loop runs on a worker of
/// rayon's pool, as the study runs its schemes, so the parallel loops inside each step fork and
/// join there (and the time includes no hand-over from the calling thread).
fn timed(s: &mut dyn Transport, flow: &Flow, dt: f64, steps: usize) -> Result<(f64, u64, u64), SchemeError> {
    rayon::scope(|_| {
        let (mut pairs, mut cells) = (0u64, 0u64);
        let t0 = Instant::now();
        for _ in 0..steps {
            s.advance(flow, dt)?;
            pairs += s.work().pairs;
            cells += s.work().cell_updates;
        }
        Ok((t0.elapsed().as_secs_f64(), pairs, cells))
    })
}

/// Resident memory of this process [bytes] (Linux `/proc/self/statm`; 0 where unavailable).
fn resident_bytes() -> usize {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|v| v.parse::<usize>().ok()))
        .map_or(0, |pages| pages * 4096)
}

/// One row of the scaling sweep.
pub struct SweepRow {
    pub scheme: &'static str,
    pub samples: usize,
    pub steps: usize,
    pub ns_per_sample_step: f64,
    pub pairs_per_s: f64,
    pub cell_updates_per_s: f64,
    pub bytes_per_sample: f64,
}

/// Cost against size: a periodic cube of air, one particle (or cell) per cell, from 1e3 to 1e6
/// samples, for ELPMP (fixed c_n) and BQUICK, in a uniform flow of a tenth of a cell a step
/// along x, so that every step is the whole one: ELPMP's motion, neighbour lists, pair pass and
/// update (a still arrangement would keep its lists), BQUICK's advection and diffusion.
pub fn sweep(out: Option<PathBuf>) -> Result<()> {
    use schemes::mesh::{Boundary, Mesh};
    use schemes::{Material, Param, Params, Problem};
    use std::sync::Arc;
    let air = Material { name: "air".into(), rho: 1.275, k: 0.02587, c: 718.0 };
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    println!(
        "{:<8} {:>9} {:>6} {:>16} {:>12} {:>16} {:>12}",
        "scheme", "samples", "steps", "ns/sample-step", "pairs/s", "cell-updates/s", "bytes/sample"
    );
    for n in [10usize, 22, 46, 100] {
        let dx = 0.01;
        let mesh = Mesh::new([n, n, n], [n as f64 * dx; 3], [Boundary::Periodic; 3])?;
        let l = n as f64 * dx;
        let problem = Problem {
            mesh: mesh.clone(),
            materials: vec![air.clone()],
            phase: Arc::new(|_| 0),
            initial_t: Arc::new(move |p| 300.0 + (2.0 * std::f64::consts::PI * p[0] / l).sin()),
            n_pc: 1,
            bounds: (299.0, 301.0),
            vof: None,
        };
        let dt = 0.144 * dx * dx / air.alpha();
        let flow = Flow::from_fn(&mesh, 0.0, |_| [0.1 * dx / dt, 0.0, 0.0]);
        let samples = n * n * n;
        for scheme in ["elpmp", "bquick"] {
            let mut params = Params::new();
            if scheme == "elpmp" {
                params.insert("motion".into(), Param::Text("interpolated".into()));
            }
            let before = resident_bytes();
            let mut s = schemes::build(scheme, &problem, &params).map_err(|e| anyhow!("{e}"))?;
            s.advance(&flow, dt).map_err(|e| anyhow!("{e}"))?;
            let bytes = resident_bytes().saturating_sub(before) as f64 / samples as f64;
            let steps = (2_000_000 / samples).clamp(5, 200);
            let (wall, pairs, cells) = timed(s.as_mut(), &flow, dt, steps)?;
            let row = SweepRow {
                scheme: if scheme == "elpmp" { "elpmp" } else { "bquick" },
                samples,
                steps,
                ns_per_sample_step: 1e9 * wall / (samples * steps) as f64,
                pairs_per_s: pairs as f64 / wall,
                cell_updates_per_s: cells as f64 / wall,
                bytes_per_sample: bytes,
            };
            println!(
                "{:<8} {:>9} {:>6} {:>16.1} {:>12.4e} {:>16.4e} {:>12.0}",
                row.scheme,
                row.samples,
                row.steps,
                row.ns_per_sample_step,
                row.pairs_per_s,
                row.cell_updates_per_s,
                row.bytes_per_sample
            );
            rows.push(row);
        }
    }
    let dir = out.unwrap_or_else(|| crate::report::destination::default_out("bench"));
    std::fs::create_dir_all(&dir)?;
    let mut csv = String::from(
        "scheme,samples,steps,ns_per_sample_step,pairs_per_s,cell_updates_per_s,bytes_per_sample,threads\n",
    );
    for r in &rows {
        csv += &format!(
            "{},{},{},{:e},{:e},{:e},{:e},{threads}\n",
            r.scheme, r.samples, r.steps, r.ns_per_sample_step, r.pairs_per_s, r.cell_updates_per_s, r.bytes_per_sample
        );
    }
    write_atomic(&dir.join("scaling.csv"), csv.as_bytes())?;
    let points: Vec<(String, f64, f64)> =
        rows.iter().map(|r| (r.scheme.to_string(), r.samples as f64, r.ns_per_sample_step)).collect();
    crate::report::plot::scaling_figure(&dir, by_scheme(&points), threads)?;
    println!("threads: {threads}; wrote {} and fig_scaling.png/.svg", dir.join("scaling.csv").display());
    Ok(())
}

/// (scheme, samples, ns per sample-step) points as one series per scheme, in first-seen order.
fn by_scheme(points: &[(String, f64, f64)]) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for (scheme, n, ns) in points {
        match series.iter_mut().find(|s| &s.0 == scheme) {
            Some(s) => s.1.push((*n, *ns)),
            None => series.push((scheme.clone(), vec![(*n, *ns)])),
        }
    }
    series
}

/// `bench --sweep --replot`: fig_scaling drawn again from `scaling.csv` in `out` (default
/// `runs/bench`), with the thread count it records; nothing is measured.
pub fn replot(out: Option<PathBuf>) -> Result<()> {
    let dir = out.unwrap_or_else(|| crate::report::destination::default_out("bench"));
    let path = dir.join("scaling.csv");
    let mut reader = csv::Reader::from_path(&path).with_context(|| format!("cannot read {}", path.display()))?;
    let headers = reader.headers().with_context(|| format!("{}: no header", path.display()))?.clone();
    let col = |name: &str| {
        headers.iter().position(|h| h == name).ok_or_else(|| anyhow!("{}: no column `{name}`", path.display()))
    };
    let (cs, cn, cns, ct) = (col("scheme")?, col("samples")?, col("ns_per_sample_step")?, col("threads")?);
    let (mut points, mut threads) = (Vec::new(), None);
    for (line, rec) in reader.records().enumerate() {
        let rec = rec.with_context(|| format!("{}: row {}", path.display(), line + 2))?;
        let num = |c: usize| -> Result<f64> {
            let v: f64 = rec[c]
                .parse()
                .map_err(|_| anyhow!("{}: row {}: `{}` is not a number", path.display(), line + 2, &rec[c]))?;
            if !v.is_finite() || v <= 0.0 {
                bail!("{}: row {}: `{}` must be positive and finite", path.display(), line + 2, &rec[c]);
            }
            Ok(v)
        };
        points.push((rec[cs].to_string(), num(cn)?, num(cns)?));
        threads = Some(num(ct)? as usize);
    }
    let threads = threads.ok_or_else(|| anyhow!("{}: no rows", path.display()))?;
    crate::report::plot::scaling_figure(&dir, by_scheme(&points), threads)?;
    println!("redrew fig_scaling.png/.svg from {}", path.display());
    Ok(())
}
