//! A study split into independent jobs: `study CASE --plan` lists them, `study CASE --only JOB`
//! runs one into a part file ([`crate::part`]), `merge` ([`crate::merge`]) builds the study from
//! the parts.
//!
//! A job ([`crate::study::jobs`]) is what [`crate::study::run_all`] runs on its own: one scheme at one resolution
//! (`LABEL@N`), or, for a case that solves its flow, every scheme of the study at one resolution
//! in lockstep on that flow (`@N`).

use crate::case::{Case, SchemeRun};
use crate::part::Part;
use crate::study::{job_id, jobs};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// Every job's name, in [`jobs`] order.
pub fn job_ids(case: &Case, runs: &[SchemeRun], resolutions: &[usize]) -> Vec<String> {
    jobs(case, runs, resolutions).iter().map(|(g, n)| job_id(case, g, *n)).collect()
}

/// The job `--only ID` names: its scheme runs and resolution.
pub fn find_job(case: &Case, runs: &[SchemeRun], resolutions: &[usize], id: &str) -> Result<(Vec<SchemeRun>, usize)> {
    for (group, n) in jobs(case, runs, resolutions) {
        if job_id(case, &group, n) == id {
            return Ok((group.into_iter().cloned().collect(), n));
        }
    }
    let ids = job_ids(case, runs, resolutions);
    let how = if case.kind.solves_flow() {
        "the schemes of this case share a solved flow, so a job is one resolution, `@N`"
    } else {
        "a job is one scheme at one resolution, `LABEL@N`"
    };
    bail!("--only `{id}`: no such job in this study of {} ({how}; jobs: {})", case.path.display(), ids.join(", "))
}

/// The single-process study command these runs reproduce (`summary.json`'s `command`), the same
/// whether the study ran in one process or was merged from parts: the case as given, the
/// resolutions and schemes in full, the overrides, and `--vtk` when the study writes VTK files
/// (`vtk`, from the flag or the case file: harmless twice). Thread count, output folder and time
/// limit do not change a result and are left out.
pub fn study_command(
    case_spec: &str,
    runs: &[SchemeRun],
    resolutions: &[usize],
    params: &[String],
    vtk: bool,
) -> String {
    let mut argv = vec!["elpmp-bench".to_string()];
    argv.extend(study_args(case_spec, runs, resolutions, params, vtk));
    shell_join(&argv)
}

/// `study CASE --resolutions .. --schemes .. [--param ..] [--vtk]`.
fn study_args(case_spec: &str, runs: &[SchemeRun], resolutions: &[usize], params: &[String], vtk: bool) -> Vec<String> {
    let mut a = vec![
        "study".to_string(),
        case_spec.to_string(),
        "--resolutions".into(),
        resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(","),
        "--schemes".into(),
        runs.iter().map(|r| r.label.as_str()).collect::<Vec<_>>().join(","),
    ];
    for p in params {
        a.extend(["--param".to_string(), p.clone()]);
    }
    if vtk {
        a.push("--vtk".into());
    }
    a
}

/// Resolutions as `--resolutions` takes them: `30,60,120`.
pub fn join_resolutions(resolutions: &[usize]) -> String {
    resolutions.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(",")
}

/// The part file of job `id` in folder `parts`.
pub fn part_path(parts: &Path, id: &str) -> PathBuf {
    parts.join(format!("{id}.part"))
}

/// A study to split: the case as given and loaded, its scheme runs, resolutions and overrides.
pub struct Split<'a> {
    pub case_spec: &'a str,
    pub case: &'a Case,
    pub runs: &'a [SchemeRun],
    pub resolutions: &'a [usize],
    pub params: &'a [String],
}

impl Split<'_> {
    /// `study --plan` (print the plan: parts into `parts`, merged into `out`) or `study --only
    /// ID` (run the job, its part file into `parts`).
    pub fn cli(&self, only: Option<&str>, parts: Option<PathBuf>, out: Option<PathBuf>, max_hours: f64) -> Result<()> {
        self.case.check_resolutions("--resolutions", self.resolutions)?;
        let parts = parts.unwrap_or_else(|| PathBuf::from("parts").join(&self.case.name));
        match only {
            None => {
                let program = std::env::args().next().unwrap_or_else(|| "elpmp-bench".into());
                let out = out.unwrap_or_else(|| crate::report::destination::default_out(&self.case.name));
                println!("{}", serde_json::to_string_pretty(&self.plan_json(&program, &parts, &out))?);
            }
            Some(id) => {
                let path = part_path(&parts, id);
                self.run_job(id, &path, max_hours)?;
                println!("wrote job {id} to {}", path.display());
            }
        }
        Ok(())
    }

    /// Run job `id` and write its part file.
    pub fn run_job(&self, id: &str, path: &Path, max_hours: f64) -> Result<()> {
        let (group, n) = find_job(self.case, self.runs, self.resolutions, id)?;
        let runs = crate::study::run_all(self.case, &group, &[n], max_hours, None)?;
        crate::part::write(path, &self.part(id, runs)?)
    }

    /// The part file's content for job `id` with its `runs`.
    pub fn part(&self, id: &str, runs: Vec<crate::study::Run>) -> Result<Part> {
        let case_text = std::fs::read_to_string(&self.case.path)
            .with_context(|| format!("cannot read {}", self.case.path.display()))?;
        Ok(Part {
            format: crate::part::FORMAT.into(),
            binary: crate::build::identity()?,
            case: self.case.name.clone(),
            case_spec: self.case_spec.into(),
            case_text,
            schemes: self.runs.iter().map(|r| r.label.clone()).collect(),
            resolutions: self.resolutions.to_vec(),
            params: self.params.to_vec(),
            job: id.into(),
            runs,
        })
    }

    /// The plan: the jobs with their command lines (as argument lists and as shell text), the
    /// part file each writes into `parts`, and the merge command into `out`; the commands start
    /// with `program`.
    pub fn plan_json(&self, program: &str, parts_dir: &Path, out: &Path) -> serde_json::Value {
        let args = study_args(self.case_spec, self.runs, self.resolutions, self.params, self.case.output.vtk);
        let mut parts = Vec::new();
        let jobs: Vec<serde_json::Value> = jobs(self.case, self.runs, self.resolutions)
            .iter()
            .map(|(group, n)| {
                let id = job_id(self.case, group, *n);
                let part = part_path(parts_dir, &id).display().to_string();
                let mut argv = vec![program.to_string()];
                argv.extend(args.iter().cloned());
                argv.extend(["--only".to_string(), id.clone(), "--parts".into(), parts_dir.display().to_string()]);
                parts.push(part.clone());
                // as the study says it before it starts ([`crate::study::estimate`])
                let group_runs: Vec<SchemeRun> = group.iter().map(|r| (*r).clone()).collect();
                let threads = rayon::current_num_threads();
                let estimated_s =
                    crate::study::estimate(self.case, &group_runs, &[*n]).ok().map(|(_, core_s)| core_s / threads as f64);
                serde_json::json!({
                    "id": id,
                    "schemes": group.iter().map(|r| r.label.as_str()).collect::<Vec<_>>(),
                    "resolution": n,
                    "part": part,
                    "argv": argv,
                    "command": shell_join(&argv),
                    "estimated_s": estimated_s,
                    "estimate_basis": format!("the schemes' typical cost per sample-step, on {threads} thread{}", if threads == 1 { "" } else { "s" }),
                })
            })
            .collect();
        let mut merge = vec![program.to_string(), "merge".into(), self.case_spec.to_string()];
        merge.extend(parts.iter().cloned());
        merge.extend(["--out".to_string(), out.display().to_string()]);
        serde_json::json!({
            "case": self.case.name,
            "case_file": self.case.path.display().to_string(),
            "shared_flow": self.case.kind.solves_flow(),
            "study_command": study_command(self.case_spec, self.runs, self.resolutions, self.params, self.case.output.vtk),
            "parts": parts_dir.display().to_string(),
            "out": out.display().to_string(),
            "jobs": jobs,
            "merge": { "argv": merge, "command": shell_join(&merge) },
        })
    }
}

/// Arguments as one line of POSIX shell: an argument with anything but letters, digits and
/// `@%+=:,./_-` goes in single quotes.
pub fn shell_join(argv: &[String]) -> String {
    argv.iter()
        .map(|a| {
            let plain = !a.is_empty() && a.chars().all(|c| c.is_ascii_alphanumeric() || "@%+=:,./_-".contains(c));
            if plain {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', "'\\''"))
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job per scheme and resolution for a closed-form flow; a job per resolution, carrying
    /// every scheme, where the flow is solved (the mixing layer).
    #[test]
    fn jobs_follow_the_sharing_of_the_flow() {
        let slab = crate::case::load("slab").unwrap();
        let runs = slab.select_schemes(Some(&["bquick".to_string(), "upwind".to_string()])).unwrap();
        assert_eq!(job_ids(&slab, &runs, &[30, 60]), ["bquick@30", "bquick@60", "upwind@30", "upwind@60"]);
        let mixing = crate::case::load("mixing_layer").unwrap();
        let runs = mixing.select_schemes(None).unwrap();
        assert!(runs.len() > 1);
        assert_eq!(job_ids(&mixing, &runs, &[16, 32]), ["@16", "@32"]);
        let (group, n) = find_job(&mixing, &runs, &[16, 32], "@32").unwrap();
        assert_eq!((group.len(), n), (runs.len(), 32));
        let e = find_job(&mixing, &runs, &[16, 32], &format!("{}@32", runs[0].label)).unwrap_err().to_string();
        assert!(e.contains("share a solved flow") && e.contains("@16, @32"), "{e}");
    }

    /// Shell text quotes what the shell would split or expand, and only that.
    #[test]
    fn shell_join_quotes_only_what_needs_it() {
        let a: Vec<String> =
            ["x/elpmp-bench", "elpmp.c_n=1.1", "a b", "it's", ""].iter().map(|s| s.to_string()).collect();
        assert_eq!(shell_join(&a), r#"x/elpmp-bench elpmp.c_n=1.1 'a b' 'it'\''s' ''"#);
    }
}
