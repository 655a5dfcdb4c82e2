//! Resuming an interrupted study. While a study runs, each finished job ([`crate::plan`]) is
//! kept as a part file in `.NAME.resume/` beside the output folder `NAME`. A study started
//! again with the same build, case file, schemes, resolutions and overrides takes those jobs
//! from there instead of running them again: a part holds every float bit for bit, so the
//! study writes the files of a run never interrupted, wall times aside (exactly what `merge`
//! guarantees for the same parts). The folder is removed once the results are written; a part
//! of another study there is run anew and replaced.

use crate::part::{self, Part};
use crate::plan::{self, Split};
use crate::study::{KeptJobs, Run};
use anyhow::Result;
use std::path::{Path, PathBuf};

/// The resume folder of a study whose results go to `out`: `.NAME.resume` beside it (the
/// flow benchmarks keep their checkpoints there too, [`crate::checkpoint`]).
pub fn folder_beside(out: &Path) -> PathBuf {
    let name = out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    parent.join(format!(".{name}.resume"))
}

pub struct Resume<'a> {
    pub dir: PathBuf,
    split: Split<'a>,
}

impl<'a> Resume<'a> {
    /// The resume folder of a study whose results go to `out`.
    pub fn beside(out: &Path, split: Split<'a>) -> Self {
        Resume { dir: folder_beside(out), split }
    }

    /// The study's results are written: what was kept for a resume is no longer needed.
    pub fn finish(&self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}

impl KeptJobs for Resume<'_> {
    fn place(&self) -> String {
        self.dir.display().to_string()
    }

    /// The runs of job `id` that an interrupted run of this same study finished, if it did.
    fn take(&self, id: &str) -> Option<Vec<Run>> {
        let path = plan::part_path(&self.dir, id);
        if !path.is_file() {
            return None;
        }
        let kept = part::read(&path).ok();
        let want = self.split.part(id, Vec::new()).ok()?;
        let same = |p: &Part| {
            p.binary == want.binary
                && p.case == want.case
                && p.case_text == want.case_text
                && p.schemes == want.schemes
                && p.resolutions == want.resolutions
                && p.params == want.params
                && p.job == want.job
        };
        // VTK output needs the mesh states, which a part holds only when its run wrote them
        let vtk =
            |p: &Part| !self.split.case.output.vtk || p.runs.iter().all(|r| r.outputs.iter().all(|o| o.mesh.is_some()));
        match kept {
            Some(p) if same(&p) && vtk(&p) => Some(p.runs),
            _ => {
                eprintln!(
                    "note: {} is not of this study (another build, case file or set of runs): running its job anew",
                    path.display()
                );
                None
            }
        }
    }

    /// Keep job `id`'s finished runs.
    fn keep(&self, id: &str, runs: &[Run]) -> Result<()> {
        part::write(&plan::part_path(&self.dir, id), &self.split.part(id, runs.to_vec())?)
    }
}
