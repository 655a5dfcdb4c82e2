//! Checkpoints of the two-phase runs: the flow benchmarks (`studies/flow/`) and the hot bubble
//! ([`crate::flow_bench`], [`crate::hot_bubble`]), whose runs last up to hours and do not go
//! through the scalar studies' runner ([`crate::resume`]).
//!
//! # What is kept
//! A [`RunState`] per resolution: everything that the later steps of the run read, so that a
//! run started from it writes the numbers of the run never interrupted, bit for bit:
//! - the two-phase solver ([`schemes::flow::two_phase::solver::TwoPhaseState`]): its grid
//!   (refined or not, `flow.refine_at`), fractions, face velocities, pressure (the next
//!   projection's first guess), reference density, time, step count, last curvature;
//! - the time loop's own (the flow benchmark's `Progress`, any serde type here): the series so far, the snapshots,
//!   the snapshot and refinement times not yet reached, the step it was refined at, the next
//!   progress line, the step times and wall time so far;
//! - the hot bubble's schemes ([`crate::hot_bubble::LockstepState`]): each scheme's own state
//!   ([`schemes::State`]: particles in their order with what they carry, or the cell
//!   temperatures) and what was measured of it.
//!
//! What a run builds anew from the case file (parameters, kernels, meshes) or at every step
//! (neighbour lists, solver work arrays) is not kept. Wall times (`wall_s`, `seconds_per_step`,
//! `cells_per_s`, the step times) go on from what the interrupted run had measured.
//!
//! # When and where
//! Every `study --checkpoint-every SECONDS` of wall time (default 300; 0: after every step),
//! after the step that passes it, and once more when a resolution's run has finished, into
//! `.NAME.resume/flow@N.checkpoint` beside the output folder `NAME`
//! ([`crate::resume::folder_beside`], the scalar studies' resume folder), written aside and
//! renamed, so that a kill leaves the last whole checkpoint.
//!
//! # Taken up
//! A study started again with the same build ([`crate::build::identity`]), case file text,
//! case (variant included), resolutions and VTK option takes each resolution's checkpoint: a
//! finished run whole, an unfinished one at its step, and says so. A checkpoint of another
//! study is noted (`note:`, naming what differs), moved aside (`flow@N.checkpoint.other-PID`,
//! nothing is lost) and the run starts anew; one that cannot be read is refused naming it. A
//! checkpoint that cannot be written (a full disk) is warned of once and the run goes on
//! without; the time spent writing checkpoints is not counted in the run's wall times. The
//! folder is removed once the study's results are written.

use crate::hot_bubble::{Lockstep, LockstepState};
use anyhow::{anyhow, bail, Context, Result};
use schemes::flow::two_phase::solver::{TwoPhase, TwoPhaseParams, TwoPhaseState};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What the first field of every checkpoint says (one of another format is not taken). 3: the
/// hot bubble's finite volumes keep their state as every scheme does (with the fraction it
/// belongs to).
pub const FORMAT: &str = "elpmp-bench checkpoint 3";

/// The study a checkpoint belongs to: a run is taken up only by the same.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Study {
    /// The build ([`crate::build::identity`]).
    pub binary: String,
    /// The case (variant included), and the text of its file.
    pub case: String,
    pub case_text: String,
    /// The `--param` overrides and the schemes run (the summary's labels).
    pub overrides: Vec<String>,
    pub schemes: Vec<String>,
    pub resolutions: Vec<usize>,
    pub vtk: bool,
}

/// One resolution's run at a step: the solver, the time loop's own state `P`, the schemes.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunState<P> {
    pub solver: TwoPhaseState,
    pub progress: P,
    pub heat: Option<LockstepState>,
}

impl<P> RunState<P> {
    /// The state of a run: its solver, loop and schemes.
    pub fn of(solver: &TwoPhase, progress: P, heat: Option<&Lockstep>) -> Result<Self> {
        Ok(RunState { solver: solver.state(), progress, heat: heat.map(Lockstep::state).transpose()? })
    }

    /// The solver of `params` and the loop this state holds, and the schemes of `heat` (built
    /// as the run built them) set to it; `path` names the checkpoint in a refusal.
    pub fn restore(self, params: TwoPhaseParams, heat: Option<&mut Lockstep>, path: &Path) -> Result<(TwoPhase, P)> {
        let at = |e: &dyn std::fmt::Display| anyhow!("{}: cannot take up the checkpoint: {e}", path.display());
        let solver = TwoPhase::from_state(params, self.solver).map_err(|e| at(&e))?;
        match (heat, self.heat) {
            (Some(h), Some(s)) => h.restore(s).map_err(|e| at(&e))?,
            (None, None) => {}
            (h, _) => {
                let (run, kept) = if h.is_some() { ("carries", "none") } else { ("carries none", "some") };
                return Err(at(&format!("this run {run} heat, the checkpoint {kept}")));
            }
        }
        Ok((solver, self.progress))
    }
}

#[derive(serde::Serialize, serde::Deserialize)]
struct File<P> {
    format: String,
    study: Study,
    resolution: usize,
    state: RunState<P>,
}

/// What a checkpoint says of the run it keeps: the study it belongs to and its resolution
/// (the part file of a split flow study is a finished run's checkpoint).
#[derive(Clone, Debug, PartialEq)]
pub struct Head {
    /// The build that wrote it ([`crate::build::identity`]).
    pub binary: String,
    pub case: String,
    pub overrides: Vec<String>,
    /// The summary's labels: `flow`, then the hot bubble's schemes.
    pub schemes: Vec<String>,
    pub resolutions: Vec<usize>,
    pub vtk: bool,
    pub resolution: usize,
}

/// The head of the checkpoint `path` ([`Head`]); refused naming the file when it is not one of
/// this build's format.
pub fn read_head(path: &Path) -> Result<Head> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    #[derive(serde::Deserialize)]
    struct Tagged {
        format: String,
        study: Study,
        resolution: usize,
    }
    let t: Tagged = ciborium::from_reader(&bytes[..]).map_err(|e| {
        anyhow!("{}: not a part file of a split flow study ({})", path.display(), crate::part::cbor_error(e))
    })?;
    if t.format != FORMAT {
        bail!("{}: a part of format `{}`; this build reads `{FORMAT}`", path.display(), t.format);
    }
    let s = t.study;
    Ok(Head {
        binary: s.binary,
        case: s.case,
        overrides: s.overrides,
        schemes: s.schemes,
        resolutions: s.resolutions,
        vtk: s.vtk,
        resolution: t.resolution,
    })
}

/// The checkpoints of one study.
pub struct Checkpoints {
    pub dir: PathBuf,
    /// Seconds of wall time between two checkpoints of a run.
    every: f64,
    study: Study,
}

impl Checkpoints {
    /// The checkpoints of `study` whose results go to `out`, one every `every` seconds [s] of
    /// a run.
    pub fn beside(out: &Path, study: Study, every: f64) -> Result<Self> {
        if !(every.is_finite() && every >= 0.0) {
            bail!("--checkpoint-every: {every} is not a number of seconds >= 0");
        }
        Ok(Checkpoints { dir: crate::resume::folder_beside(out), every, study })
    }

    /// The checkpoint of resolution `n`.
    pub fn path(&self, n: usize) -> PathBuf {
        self.dir.join(format!("flow@{n}.checkpoint"))
    }

    /// Whether a run whose last checkpoint (or start) was at `since` is due one.
    pub fn due(&self, since: Instant) -> bool {
        since.elapsed().as_secs_f64() >= self.every
    }

    /// Keep resolution `n`'s run at `state` (written aside, then renamed over the last).
    pub fn keep<P: Serialize>(&self, n: usize, state: RunState<P>) -> Result<()> {
        std::fs::create_dir_all(&self.dir).with_context(|| format!("cannot create {}", self.dir.display()))?;
        let path = self.path(n);
        let file = File { format: FORMAT.into(), study: self.study.clone(), resolution: n, state };
        let mut bytes = Vec::new();
        ciborium::into_writer(&file, &mut bytes)
            .map_err(|e| anyhow!("{}: cannot encode the checkpoint: {e}", path.display()))?;
        crate::report::write_atomic(&path, &bytes)
    }

    /// Resolution `n`'s run as an interrupted run of this same study kept it, if it did. A
    /// checkpoint of another study is noted and left (the run's own replaces it); one that
    /// cannot be read is refused naming it.
    pub fn take<P: DeserializeOwned>(&self, n: usize) -> Result<Option<RunState<P>>> {
        let path = self.path(n);
        if !path.exists() {
            return Ok(None);
        }
        let bytes = std::fs::read(&path).with_context(|| format!("cannot read checkpoint {}", path.display()))?;
        let damaged = |e: ciborium::de::Error<std::io::Error>| {
            anyhow!(
                "{}: not a readable checkpoint ({}); remove it to run resolution {n} anew",
                path.display(),
                crate::part::cbor_error(e)
            )
        };
        #[derive(serde::Deserialize)]
        struct Tag {
            format: String,
        }
        let tag: Tag = ciborium::from_reader(&bytes[..]).map_err(damaged)?;
        let note = |why: &str| {
            eprintln!("note: {} is {why}: running resolution {n} anew", path.display());
            Ok(None)
        };
        if tag.format != FORMAT {
            return note(&format!("a checkpoint of format `{}` (this build writes `{FORMAT}`)", tag.format));
        }
        #[derive(serde::Deserialize)]
        struct Head {
            study: Study,
            resolution: usize,
        }
        let head: Head = ciborium::from_reader(&bytes[..]).map_err(damaged)?;
        if head.study != self.study || head.resolution != n {
            let (a, b) = (&head.study, &self.study);
            let differs: Vec<&str> = [
                (a.binary != b.binary, "the build"),
                (a.case != b.case, "the case or variant"),
                (a.case_text != b.case_text, "the case file's text"),
                (a.overrides != b.overrides, "--param"),
                (a.schemes != b.schemes, "the schemes"),
                (a.resolutions != b.resolutions, "the resolutions"),
                (a.vtk != b.vtk, "--vtk"),
                (head.resolution != n, "the resolution"),
            ]
            .into_iter()
            .filter_map(|(d, what)| d.then_some(what))
            .collect();
            // nothing is lost: the other study's checkpoint is moved aside, not replaced
            let aside = path.with_extension(format!("checkpoint.other-{}", std::process::id()));
            let kept = match std::fs::rename(&path, &aside) {
                Ok(()) => format!("moved to {} (remove it when it is not needed)", aside.display()),
                Err(e) => format!("left where it is ({e}); this run's checkpoint will replace it"),
            };
            return note(&format!("not of this study (it differs in {}); it is {kept}", differs.join(", ")));
        }
        let file: File<P> = ciborium::from_reader(&bytes[..]).map_err(damaged)?;
        Ok(Some(file.state))
    }

    /// The study's results are written: its checkpoints, and what an interrupted write of one
    /// left (`.tmp-*`), are no longer needed; the folder goes too unless it keeps another
    /// study's checkpoint moved aside ([`Self::take`]).
    pub fn finish(&self) {
        for n in &self.study.resolutions {
            std::fs::remove_file(self.path(*n)).ok();
        }
        if let Ok(entries) = std::fs::read_dir(&self.dir) {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(".tmp-") {
                    std::fs::remove_file(e.path()).ok();
                }
            }
        }
        if std::fs::remove_dir(&self.dir).is_err() && self.dir.exists() {
            eprintln!("note: {} is kept: it holds another study's checkpoint", self.dir.display());
        }
    }
}
