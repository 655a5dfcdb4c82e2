//! `merge CASE PARTS.. --out DIR`: a study rebuilt from the part files of its jobs
//! ([`crate::plan`], [`crate::part`]). The runs come back bit for bit, in the order one process
//! puts them, and go through the same summary and the same writer, so every file is the one a
//! single-process study writes from the same runs.
//!
//! The parts must make one study: every part of case CASE, from the same case file text, with
//! the same schemes, resolutions and overrides; each job of that study exactly once. A part
//! that breaks this is refused naming its file.

use crate::case::{self, Case};
use crate::consistency::{self, ConsistencyRow};
use crate::part::{self, Part};
use crate::plan;
use crate::study::{self, Run, SummaryRow};
use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

/// A study rebuilt from its parts: what [`crate::report::StudyOutput`] is made of.
pub struct Merged {
    pub case: Case,
    pub command: String,
    pub overrides: Vec<String>,
    pub runs: Vec<Run>,
    pub summary: Vec<SummaryRow>,
    pub consistency: Option<Vec<ConsistencyRow>>,
}

/// Read the parts and rebuild the study of case `case_spec`.
pub fn merge(case_spec: &str, files: &[PathBuf]) -> Result<Merged> {
    if files.is_empty() {
        bail!("merge: no part files given (they are what `study {case_spec} --only JOB` writes)");
    }
    let parts: Vec<(&Path, Part)> = files.iter().map(|f| Ok((f.as_path(), part::read(f)?))).collect::<Result<_>>()?;
    let mut case = case::load(case_spec)?;
    let text = std::fs::read_to_string(&case.path).with_context(|| format!("cannot read {}", case.path.display()))?;
    let first_file = parts[0].0;
    // the first part's study, without its runs
    let first = parts[0].1.clone_header();
    for (file, p) in &parts {
        let file = file.display();
        if p.case != case.name {
            bail!("{file}: a part of case `{}`, not of `{}`", p.case, case.name);
        }
        if p.case_text != text {
            bail!(
                "{file}: made from another version of {} (the case file changed since): run its job again",
                case.path.display()
            );
        }
        let differs = [
            ("--schemes", p.schemes.join(","), first.schemes.join(",")),
            ("--resolutions", join(&p.resolutions), join(&first.resolutions)),
            ("--param", p.params.join(" "), first.params.join(" ")),
        ];
        if let Some((what, mine, theirs)) = differs.iter().find(|(_, a, b)| a != b) {
            bail!(
                "{file}: made with {what} `{mine}`, but {} with {what} `{theirs}`: parts of different studies",
                first_file.display()
            );
        }
    }
    case.apply_overrides(&first.params).with_context(|| format!("{}: key `params`", first_file.display()))?;
    let runs = case.select_schemes(Some(&first.schemes)).with_context(|| format!("{}", first_file.display()))?;
    let resolutions = &first.resolutions;
    let expected = plan::jobs(&case, &runs, resolutions);
    let mut taken: Vec<Option<&Path>> = vec![None; expected.len()];
    for (file, p) in &parts {
        let Some(i) = expected.iter().position(|(g, n)| plan::job_id(&case, g, *n) == p.job) else {
            bail!(
                "{}: job `{}` is not one of this study's ({})",
                file.display(),
                p.job,
                plan::job_ids(&case, &runs, resolutions).join(", ")
            );
        };
        if let Some(earlier) = taken[i] {
            bail!("{}: job `{}` again (already in {})", file.display(), p.job, earlier.display());
        }
        taken[i] = Some(file);
        let (group, n) = &expected[i];
        let want: Vec<(&str, usize)> = group.iter().map(|r| (r.label.as_str(), *n)).collect();
        let got: Vec<(&str, usize)> = p.runs.iter().map(|r| (r.label.as_str(), r.resolution)).collect();
        if want != got {
            bail!("{}: job `{}` holds runs {got:?}, not {want:?}", file.display(), p.job);
        }
    }
    let missing: Vec<String> = expected
        .iter()
        .zip(&taken)
        .filter(|(_, t)| t.is_none())
        .map(|((g, n), _)| plan::job_id(&case, g, *n))
        .collect();
    if !missing.is_empty() {
        bail!(
            "merge: {} of {} jobs missing: {} (`study {case_spec} --plan` lists their commands)",
            missing.len(),
            expected.len(),
            missing.join(", ")
        );
    }
    // one process's order: scheme-major, coarse to fine
    let mut all: Vec<Run> = parts.into_iter().flat_map(|(_, p)| p.runs).collect();
    let order =
        |r: &Run| (runs.iter().position(|s| s.label == r.label), resolutions.iter().position(|&n| n == r.resolution));
    all.sort_by_key(order);
    let summary = study::summarise(&all, &case.kind.phase_names())?;
    let consistency = if case.study.operator_consistency { Some(consistency::run(&case, resolutions)?) } else { None };
    let command = plan::study_command(&first.case_spec, &runs, resolutions, &first.params);
    let overrides = first.params.clone();
    Ok(Merged { case, command, overrides, runs: all, summary, consistency })
}

impl Part {
    fn clone_header(&self) -> Part {
        Part {
            format: self.format.clone(),
            case: self.case.clone(),
            case_spec: self.case_spec.clone(),
            case_text: self.case_text.clone(),
            schemes: self.schemes.clone(),
            resolutions: self.resolutions.clone(),
            params: self.params.clone(),
            job: self.job.clone(),
            runs: Vec::new(),
        }
    }
}

fn join(v: &[usize]) -> String {
    v.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(",")
}
