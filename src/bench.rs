//! `elpmp-bench bench`: wall-clock throughput of whole scheme steps on a case's problem.
//! (Criterion benches in `benches/` time the same step under a statistics harness.)

use crate::case;
use crate::report::write_atomic;
use anyhow::{anyhow, Result};
use std::path::PathBuf;
use std::time::Instant;

pub fn run(
    case_name: String,
    resolutions: Vec<usize>,
    scheme: String,
    steps: usize,
    out: Option<PathBuf>,
) -> Result<()> {
    let case = case::load(&case_name)?;
    case::validate_resolutions(&resolutions).map_err(|e| anyhow!("--resolutions: {e}"))?;
    if steps == 0 {
        return Err(anyhow!("--steps must be at least 1"));
    }
    let run = case.select_schemes(Some(std::slice::from_ref(&scheme)))?.remove(0);
    let threads = rayon::current_num_threads();
    let mut csv = String::from(
        "scheme,resolution,samples,steps,ms_per_step,pairs_per_step,pairs_per_s,pairs_per_s_per_core,ns_per_sample_step,threads\n",
    );
    println!(
        "{:<12} {:>6} {:>9} {:>11} {:>13} {:>12} {:>16} {:>16}",
        "scheme", "N", "samples", "ms/step", "pairs/step", "pairs/s", "pairs/s/core", "ns/sample-step"
    );
    for n in resolutions {
        let problem = case.kind.problem(n, case.n_pc)?;
        let dt = case.dt(problem.mesh.dx(0), problem.alpha_max(), case.kind.advective_speed())?;
        let flow = case.kind.flow(&problem.mesh, 0.5 * dt, dt);
        let mut s = schemes::build(&run.scheme, &problem, &run.params).map_err(|e| anyhow!("{e}"))?;
        s.advance(&flow, dt).map_err(|e| anyhow!("{e}"))?;
        let np = s.samples().len();
        let mut pairs = 0u64;
        let t0 = Instant::now();
        for _ in 0..steps {
            s.advance(&flow, dt).map_err(|e| anyhow!("{e}"))?;
            pairs += s.work().pairs;
        }
        let wall = t0.elapsed().as_secs_f64();
        let pps = pairs as f64 / wall;
        let ns = 1e9 * wall / (np * steps) as f64;
        println!(
            "{:<12} {:>6} {:>9} {:>11.3} {:>13} {:>12.4e} {:>16.4e} {:>16.1}",
            run.label,
            n,
            np,
            1e3 * wall / steps as f64,
            pairs / steps as u64,
            pps,
            pps / threads as f64,
            ns
        );
        csv += &format!(
            "{},{n},{np},{steps},{:e},{},{:e},{:e},{:e},{threads}\n",
            run.label,
            1e3 * wall / steps as f64,
            pairs / steps as u64,
            pps,
            pps / threads as f64,
            ns
        );
    }
    let dir = out.unwrap_or_else(|| PathBuf::from("reports/bench"));
    std::fs::create_dir_all(&dir)?;
    write_atomic(&dir.join("bench.csv"), csv.as_bytes())?;
    println!("threads: {threads}; wrote {}", dir.join("bench.csv").display());
    Ok(())
}
