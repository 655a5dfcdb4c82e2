//! `study` and `merge` of a flow benchmark (`studies/flow/`) and of the hot bubble: the
//! two-phase solver with the schemes that ride on it, run in one process, or planned as one
//! job per resolution (`--plan`, `--only`) and merged from the jobs' parts.

use crate::fingerprint_run::record_fingerprint;
use crate::report::destination;
use crate::{build, checkpoint, flow_bench, plan, resume, MergeArgs, Outcome, StudyArgs};
use anyhow::{anyhow, Context, Result};
use std::path::PathBuf;

/// `study` of a flow benchmark (`studies/flow/`, and the hot bubble): the two-phase solver,
/// and the hot bubble's schemes on it.
pub(crate) fn run_flow_study(a: &StudyArgs, path: &std::path::Path, variant: Option<&str>) -> Result<Outcome> {
    let mut b = flow_bench::Benchmark::load_with(path, variant, &a.params)?;
    if let Some(s) = &a.schemes {
        b.select_schemes(s)?;
    }
    let resolutions = a.resolutions.clone().unwrap_or_else(|| b.resolutions.clone());
    if a.plan || a.only.is_some() {
        return flow_split(a, &b, &resolutions);
    }
    if a.parts.is_some() {
        return Err(anyhow!("--parts is the folder of the part files of --plan or --only: give one of them"));
    }
    let out = a.out.clone().unwrap_or_else(|| destination::default_out(&b.name));
    let planned = destination::runs_named(b.labels(), &resolutions);
    destination::check(&out, &b.name, &planned, a.force)?;
    b.check_resolutions(&resolutions)?;
    flow_bench::refuse_what_takes_too_long(&b, &resolutions, a.max_hours)?;
    let mut command = format!("elpmp-bench study {}", a.case);
    if resolutions != b.resolutions {
        command +=
            &format!(" --resolutions {}", resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(","));
    }
    if let Some(s) = &a.schemes {
        command += &format!(" --schemes {}", s.join(","));
    }
    for p in &a.params {
        command += &format!(" --param {p}");
    }
    let keep = checkpoint::Checkpoints::beside(&out, b.checkpoint_study(&resolutions, a.vtk)?, a.checkpoint_every)?;
    let heat_labels: Option<Vec<String>> = b.heat.as_ref().map(|h| h.run.clone());
    let fingerprint = record_fingerprint(
        !a.as_fingerprint,
        &a.case,
        b.short.as_deref(),
        heat_labels.as_deref(),
        (&resolutions, resolutions == b.resolutions),
        &a.params,
    )?;
    let summary = flow_bench::study(&b, &resolutions, &out, &command, a.vtk, Some(&keep), &fingerprint)?;
    if !a.as_fingerprint {
        for (n, scheme, m) in &summary {
            let show: Vec<String> = m.iter().map(|(k, v)| format!("{k} = {v:.5e}")).collect();
            println!("{scheme} N = {n}: {}", show.join(", "));
        }
        println!("wrote {}", out.display());
    }
    Ok(Outcome::Ok)
}

/// `study FLOW --plan` (print the jobs) or `--only @N` (run one): a job is one resolution with
/// every scheme, which ride on its one flow; its part file is the finished run's checkpoint,
/// which `merge` takes up as a resumed study does.
pub(crate) fn flow_split(a: &StudyArgs, b: &flow_bench::Benchmark, resolutions: &[usize]) -> Result<Outcome> {
    b.check_resolutions(resolutions)?;
    let parts = a.parts.clone().unwrap_or_else(|| PathBuf::from("parts").join(&b.name));
    let mut args =
        vec!["study".to_string(), a.case.clone(), "--resolutions".into(), plan::join_resolutions(resolutions)];
    if let Some(s) = &a.schemes {
        args.extend(["--schemes".to_string(), s.join(",")]);
    }
    for p in &a.params {
        args.extend(["--param".to_string(), p.clone()]);
    }
    if a.vtk {
        args.push("--vtk".into());
    }
    let ids: Vec<String> = resolutions.iter().map(|n| format!("@{n}")).collect();
    let Some(id) = &a.only else {
        let program = std::env::args().next().unwrap_or_else(|| "elpmp-bench".into());
        let out = a.out.clone().unwrap_or_else(|| destination::default_out(&b.name));
        let mut part_files = Vec::new();
        let jobs: Vec<serde_json::Value> = resolutions
            .iter()
            .zip(&ids)
            .map(|(n, id)| {
                let part = plan::part_path(&parts, id).display().to_string();
                let mut argv = vec![program.clone()];
                argv.extend(args.iter().cloned());
                argv.extend(["--only".to_string(), id.clone(), "--parts".into(), parts.display().to_string()]);
                part_files.push(part.clone());
                let e = flow_bench::estimate(b, *n);
                serde_json::json!({
                    "id": id, "schemes": b.labels(), "resolution": n, "part": part,
                    "argv": argv, "command": plan::shell_join(&argv),
                    "estimated_s": e.as_ref().map(|e| e.seconds), "estimate_basis": e.map(|e| e.basis),
                })
            })
            .collect();
        let mut merge = vec![program.clone(), "merge".into(), a.case.clone()];
        merge.extend(part_files.iter().cloned());
        merge.extend(["--out".to_string(), out.display().to_string()]);
        let mut study = vec!["elpmp-bench".to_string()];
        study.extend(args.iter().cloned());
        let plan = serde_json::json!({
            "case": b.name, "case_file": b.path.display().to_string(), "shared_flow": true,
            "study_command": plan::shell_join(&study), "parts": parts.display().to_string(),
            "out": out.display().to_string(), "jobs": jobs,
            "merge": { "argv": merge, "command": plan::shell_join(&merge) },
        });
        println!("{}", serde_json::to_string_pretty(&plan)?);
        return Ok(Outcome::Ok);
    };
    let Some(n) = resolutions.iter().zip(&ids).find(|(_, i)| *i == id).map(|(n, _)| *n) else {
        return Err(anyhow!(
            "--only `{id}`: no such job in this study of {} (the schemes ride on one flow, so a job is one resolution, `@N`; jobs: {})",
            b.path.display(),
            ids.join(", ")
        ));
    };
    std::fs::create_dir_all(&parts).with_context(|| format!("cannot create {}", parts.display()))?;
    let keep = checkpoint::Checkpoints::beside(
        &parts.join(format!("{id}.run")),
        b.checkpoint_study(resolutions, a.vtk)?,
        a.checkpoint_every,
    )?;
    flow_bench::refuse_what_takes_too_long(b, &[n], a.max_hours)?;
    flow_bench::run_job(b, resolutions, n, a.vtk, &keep)?;
    let part = plan::part_path(&parts, id);
    std::fs::rename(keep.path(n), &part)
        .with_context(|| format!("cannot move {} to {}", keep.path(n).display(), part.display()))?;
    keep.finish();
    println!("wrote job {id} to {}", part.display());
    Ok(Outcome::Ok)
}

/// `merge FLOW PARTS...`: the parts (finished runs' checkpoints, [`flow_split`]) become the
/// checkpoints of the study written into `--out`, which takes each up as a resumed study does:
/// the same files as the study run in one process.
pub(crate) fn flow_merge(a: &MergeArgs, path: &std::path::Path, variant: Option<&str>) -> Result<Outcome> {
    let this = build::identity()?;
    let heads: Vec<checkpoint::Head> = a.parts.iter().map(|p| checkpoint::read_head(p)).collect::<Result<_>>()?;
    let first = &heads[0];
    for (p, h) in a.parts.iter().zip(&heads) {
        if h.binary != this {
            return Err(anyhow!(
                "{}: written by another build ({}; this is {this}): run its job again",
                p.display(),
                h.binary
            ));
        }
        let same = (&h.case, &h.overrides, &h.schemes, &h.resolutions, h.vtk)
            == (&first.case, &first.overrides, &first.schemes, &first.resolutions, first.vtk);
        if !same {
            return Err(anyhow!("{}: a part of another study than {}", p.display(), a.parts[0].display()));
        }
    }
    let mut got: Vec<usize> = heads.iter().map(|h| h.resolution).collect();
    got.sort_unstable();
    if got.windows(2).any(|w| w[0] == w[1]) {
        return Err(anyhow!("merge: a resolution is given twice ({got:?})"));
    }
    let missing: Vec<String> = first.resolutions.iter().filter(|n| !got.contains(n)).map(|n| format!("@{n}")).collect();
    if !missing.is_empty() {
        return Err(anyhow!("merge: the plan's jobs {} are missing", missing.join(", ")));
    }
    let b = flow_bench::Benchmark::load_with(path, variant, &first.overrides)?;
    if b.name != first.case {
        return Err(anyhow!("{}: a part of `{}`, not of `{}`", a.parts[0].display(), first.case, b.name));
    }
    // the schemes as `study` was given them: none where the plan ran the file's own
    let chosen: Vec<String> = first.schemes.iter().filter(|l| *l != flow_bench::SOLVER).cloned().collect();
    let default: Vec<String> = b.heat.as_ref().map_or(Vec::new(), |h| h.run.clone());
    let schemes = (chosen != default).then_some(chosen);
    let out = a.out.clone().unwrap_or_else(|| destination::default_out(&b.name));
    let resume = resume::folder_beside(&out);
    if resume.exists() {
        return Err(anyhow!(
            "{} holds the checkpoints of an interrupted study of {}: finish or remove it before merging into it",
            resume.display(),
            out.display()
        ));
    }
    std::fs::create_dir_all(&resume).with_context(|| format!("cannot create {}", resume.display()))?;
    for (p, h) in a.parts.iter().zip(&heads) {
        let to = resume.join(format!("flow@{}.checkpoint", h.resolution));
        std::fs::copy(p, &to).with_context(|| format!("cannot copy {} to {}", p.display(), to.display()))?;
    }
    let args = StudyArgs {
        case: a.case.clone(),
        resolutions: (first.resolutions != b.resolutions).then(|| first.resolutions.clone()),
        schemes,
        out: Some(out),
        force: a.force,
        plan: false,
        only: None,
        parts: None,
        params: first.overrides.clone(),
        max_hours: 24.0,
        vtk: first.vtk,
        // the runs are taken up finished: nothing steps, nothing is kept
        checkpoint_every: 300.0,
        as_fingerprint: false,
    };
    let done = run_flow_study(&args, path, variant);
    if done.is_err() {
        std::fs::remove_dir_all(&resume).ok();
    }
    done
}
