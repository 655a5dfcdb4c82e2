//! `merge CASE PARTS.. --out DIR`: a study rebuilt from the part files of its jobs
//! ([`crate::plan`], [`crate::part`]). The runs come back bit for bit, in the order one process
//! puts them, and go through the same summary and the same writer, so every file is the one a
//! single-process study writes from the same runs.
//!
//! The parts must make one study: every part made by this build, of case CASE, from the same case file text, with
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
    let case = case::load_with(case_spec, &parts[0].1.params)
        .with_context(|| format!("{}: key `params`", parts[0].0.display()))?;
    let text = std::fs::read_to_string(&case.path).with_context(|| format!("cannot read {}", case.path.display()))?;
    let first_file = parts[0].0;
    // the first part's study, without its runs
    let first = parts[0].1.clone_header();
    let binary = crate::build::identity()?;
    for (file, p) in &parts {
        let file = file.display();
        if p.binary != binary {
            bail!("{file}: made by another build of elpmp-bench ({}; this one: {binary}): run its job again", p.binary);
        }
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
    let runs = case.select_schemes(Some(&first.schemes)).with_context(|| format!("{}", first_file.display()))?;
    let resolutions = &first.resolutions;
    let expected = study::jobs(&case, &runs, resolutions);
    let mut taken: Vec<Option<&Path>> = vec![None; expected.len()];
    for (file, p) in &parts {
        let Some(i) = expected.iter().position(|(g, n)| study::job_id(&case, g, *n) == p.job) else {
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
        .map(|((g, n), _)| study::job_id(&case, g, *n))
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
    // the parts hold mesh states exactly when their study wrote VTK files (flag or case file)
    let mut case = case;
    case.output.vtk |= all.iter().any(|r| r.outputs.iter().any(|o| o.mesh.is_some()));
    let command = plan::study_command(&first.case_spec, &runs, resolutions, &first.params, case.output.vtk);
    let overrides = first.params.clone();
    Ok(Merged { case, command, overrides, runs: all, summary, consistency })
}

impl Part {
    fn clone_header(&self) -> Part {
        Part {
            format: self.format.clone(),
            binary: self.binary.clone(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::{write_study, StudyOutput};

    /// The study of `schemes` at `resolutions` of the slab, run in this process, and its jobs'
    /// part files (made from those same runs) in `dir`.
    fn study_and_parts(schemes: &[&str], resolutions: &[usize], dir: &Path) -> (Case, Vec<Run>, Vec<PathBuf>) {
        let case = case::load("slab").unwrap();
        let labels: Vec<String> = schemes.iter().map(|s| s.to_string()).collect();
        let runs = case.select_schemes(Some(&labels)).unwrap();
        let all = study::run_all(&case, &runs, resolutions, 24.0, None).unwrap();
        let split = plan::Split { case_spec: "slab", case: &case, runs: &runs, resolutions, params: &[] };
        let mut files = Vec::new();
        for (group, n) in study::jobs(&case, &runs, resolutions) {
            let id = study::job_id(&case, &group, n);
            let mine: Vec<Run> =
                all.iter().filter(|r| r.resolution == n && group.iter().any(|g| g.label == r.label)).cloned().collect();
            let path = plan::part_path(dir, &id);
            part::write(&path, &split.part(&id, mine).unwrap()).unwrap();
            files.push(path);
        }
        (case, all, files)
    }

    /// Every file the writer makes, by name, with its bytes.
    fn files_of(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| (p.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&p).unwrap()))
            .collect();
        v.sort();
        v
    }

    /// Merged from parts that hold the same runs, a study writes every file, wall times,
    /// thread counts and command included, byte for byte as the process that ran them; the
    /// parts are given in shuffled order.
    #[test]
    fn a_merged_study_is_the_single_process_study_byte_for_byte() {
        let dir = tempfile::tempdir().unwrap();
        let (case, all, mut files) = study_and_parts(&["elpmp", "bquick"], &[30, 60], &dir.path().join("parts"));
        files.reverse();
        files.swap(0, 1);
        let runs = case.select_schemes(Some(&["elpmp".to_string(), "bquick".to_string()])).unwrap();
        let single = StudyOutput {
            case: &case,
            command: plan::study_command("slab", &runs, &[30, 60], &[], false),
            overrides: Vec::new(),
            summary: study::summarise(&all, &case.kind.phase_names()).unwrap(),
            consistency: Some(consistency::run(&case, &[30, 60]).unwrap()),
            fingerprint: crate::fingerprint::Record::None,
            runs: all,
        };
        write_study(&dir.path().join("single"), &single).unwrap();
        let m = merge("slab", &files).unwrap();
        let merged = StudyOutput {
            case: &m.case,
            command: m.command,
            overrides: m.overrides,
            runs: m.runs,
            summary: m.summary,
            consistency: m.consistency,
            fingerprint: crate::fingerprint::Record::None,
        };
        write_study(&dir.path().join("merged"), &merged).unwrap();
        let (a, b) = (files_of(&dir.path().join("single")), files_of(&dir.path().join("merged")));
        assert!(a.len() > 20 && a.iter().any(|(n, _)| n == "timing.csv") && a.iter().any(|(n, _)| n.ends_with(".png")));
        assert_eq!(a.iter().map(|f| &f.0).collect::<Vec<_>>(), b.iter().map(|f| &f.0).collect::<Vec<_>>());
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            assert!(x == y, "{name} differs");
        }
    }

    fn refusal(files: &[PathBuf]) -> String {
        format!("{:#}", merge("slab", files).map(|_| ()).unwrap_err())
    }

    /// A part of another build, of another case, from another case file, of another study (schemes,
    /// resolutions, overrides), a job twice, a job missing, a job not in the plan: each
    /// refused, naming the file (or the missing job).
    #[test]
    fn parts_that_do_not_make_one_study_are_refused_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let (_, _, files) = study_and_parts(&["bquick", "upwind"], &[30], dir.path());
        assert!(merge("slab", &files).is_ok());
        let edited = |name: &str, edit: &dyn Fn(&mut Part)| {
            let mut p = part::read(&files[1]).unwrap();
            edit(&mut p);
            let path = dir.path().join(name);
            part::write(&path, &p).unwrap();
            vec![files[0].clone(), path]
        };
        let e = refusal(&edited("build.part", &|p| p.binary = "1 bytes, hash 0".into()));
        assert!(e.contains("build.part: made by another build of elpmp-bench (1 bytes, hash 0; this one: "), "{e}");
        let e = refusal(&edited("other-case.part", &|p| p.case = "gaussian".into()));
        assert!(e.contains("other-case.part: a part of case `gaussian`, not of `slab`"), "{e}");
        let e = refusal(&edited("old-text.part", &|p| p.case_text.push_str("\n# edited\n")));
        assert!(e.contains("old-text.part: made from another version of"), "{e}");
        let e = refusal(&edited("params.part", &|p| p.params = vec!["bquick.x=1".into()]));
        assert!(e.contains("params.part: made with --param `bquick.x=1`"), "{e}");
        let e = refusal(&edited("res.part", &|p| p.resolutions = vec![30, 60]));
        assert!(e.contains("res.part: made with --resolutions `30,60`"), "{e}");
        let e = refusal(&edited("schemes.part", &|p| p.schemes = vec!["upwind".into(), "bquick".into()]));
        assert!(e.contains("schemes.part: made with --schemes `upwind,bquick`"), "{e}");
        let e = refusal(&edited("stranger.part", &|p| p.job = "quick@30".into()));
        assert!(e.contains("stranger.part: job `quick@30` is not one of this study's (bquick@30, upwind@30)"), "{e}");
        let e = refusal(&edited("wrong-runs.part", &|p| p.job = "bquick@30".into()));
        assert!(e.contains("wrong-runs.part: job `bquick@30` again (already in"), "{e}");
        let e = refusal(&edited("mislabelled.part", &|p| p.runs[0].resolution = 60));
        assert!(e.contains("mislabelled.part: job `upwind@30` holds runs"), "{e}");
        let e = refusal(&files[..1]);
        assert!(e.contains("1 of 2 jobs missing: upwind@30"), "{e}");
        let e = refusal(&[]);
        assert!(e.contains("no part files"), "{e}");
    }
}
