//! What a study writes: CSV with units in the headers, figures (PNG and SVG), `summary.json`.
//!
//! Every result is computed before anything is written. A study's files are written into a
//! staging folder beside the output folder (`.NAME.new-PID`), and only when every file is
//! written does the staging folder replace the old output folder as a whole (two renames: the
//! old folder is moved aside as `.NAME.old-PID`, the new one moved in, the old one removed). A
//! failed or interrupted run leaves the old folder as it was, never new files beside old ones;
//! what an interruption leaves beside it is named by the next run ([`destination`]). Files are
//! created with the user's umask, as any other program's.

pub mod csv;
pub mod destination;
mod legend;
pub mod page;
pub mod plot;
pub mod ticks;
pub mod vtk;

use crate::case::Case;
use crate::consistency::ConsistencyRow;
use crate::study::{Run, SummaryRow};
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Everything one `study` produced.
pub struct StudyOutput<'a> {
    pub case: &'a Case,
    pub command: String,
    /// The `--param` overrides the study ran with (a `check --from` refuses a summary with any).
    pub overrides: Vec<String>,
    pub runs: Vec<Run>,
    pub summary: Vec<SummaryRow>,
    pub consistency: Option<Vec<ConsistencyRow>>,
    /// What `summary.json` records as the study's fingerprint ([`crate::fingerprint`]).
    pub fingerprint: crate::fingerprint::Record,
}

/// Write `bytes` to `path` atomically (a temporary file in the same folder, then a rename).
/// The file is created as any other (mode 0666 less the umask), so the results can be read by
/// whoever may read the folder.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".tmp-{}-{n}", std::process::id()));
    let written = (|| -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all().ok();
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        std::fs::remove_file(&tmp).ok();
        anyhow::bail!("cannot write {}: {e}", path.display());
    }
    Ok(())
}

/// Write the study's files into `out`, replacing what was there as a whole; returns the paths
/// written. Refuses to replace a folder that holds files but no `summary.json` (not a study).
pub fn write_study(out: &Path, s: &StudyOutput) -> Result<Vec<PathBuf>> {
    replace_folder(out, |dir| write_files(dir, s))
}

/// Write a results folder `out` as a whole: `write` fills an empty staging folder beside it
/// (`.NAME.new-PID`), which then replaces `out` (what was there is removed only after the new
/// folder is in place). Refuses to replace a folder that holds files but no `summary.json`
/// (whether a study may replace a study is [`destination::check`]'s, asked before the work).
/// When the final rename fails, the complete results stay in the staging folder and the error
/// names it. Returns the paths written.
pub fn replace_folder(out: &Path, write: impl FnOnce(&Path) -> Result<Vec<PathBuf>>) -> Result<Vec<PathBuf>> {
    let name = out.file_name().ok_or_else(|| anyhow::anyhow!("--out {}: not a folder name", out.display()))?;
    let parent = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent).with_context(|| format!("cannot create {}", parent.display()))?;
    if out.exists() {
        let is_study = out.join("summary.json").is_file();
        let empty = std::fs::read_dir(out).with_context(|| format!("cannot read {}", out.display()))?.next().is_none();
        if !is_study && !empty {
            anyhow::bail!(
                "{}: holds files but no summary.json, so it is not a study folder: refusing to replace it (choose another --out)",
                out.display()
            );
        }
    }
    let staged = parent.join(format!(".{}.new-{}", name.to_string_lossy(), std::process::id()));
    if staged.exists() {
        std::fs::remove_dir_all(&staged).with_context(|| format!("cannot clear {}", staged.display()))?;
    }
    std::fs::create_dir(&staged).with_context(|| format!("cannot create a staging folder in {}", parent.display()))?;
    let files = match write(&staged) {
        Ok(f) => f,
        Err(e) => {
            std::fs::remove_dir_all(&staged).ok();
            return Err(e);
        }
    };
    let aside = parent.join(format!(".{}.old-{}", name.to_string_lossy(), std::process::id()));
    let had_old = out.exists();
    if had_old {
        std::fs::rename(out, &aside).with_context(|| {
            format!("cannot move {} aside; the new results are complete in {}", out.display(), staged.display())
        })?;
    }
    if let Err(e) = std::fs::rename(&staged, out) {
        let old = if had_old && std::fs::rename(&aside, out).is_err() {
            format!("; the old results are in {}", aside.display())
        } else {
            String::new()
        };
        return Err(anyhow::anyhow!(
            "cannot move the new results into {}: {e}; they are complete in {}{old}",
            out.display(),
            staged.display()
        ));
    }
    if had_old {
        std::fs::remove_dir_all(&aside)
            .with_context(|| format!("cannot remove the old results {}", aside.display()))?;
    }
    Ok(files.iter().map(|f| out.join(f.strip_prefix(&staged).unwrap_or(f))).collect())
}

/// Write every file of the study into `out` (an empty folder).
fn write_files(out: &Path, s: &StudyOutput) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let phase_names = s.case.kind.phase_names();
    let mut put = |name: &str, bytes: Vec<u8>| -> Result<()> {
        let p = out.join(name);
        if let Some(dir) = p.parent() {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        write_atomic(&p, &bytes)?;
        written.push(p);
        Ok(())
    };
    put("series.csv", csv::series(&s.runs)?)?;
    put("outputs.csv", csv::outputs(&s.runs, &phase_names)?)?;
    if s.case.kind.has_reference() {
        put("profiles.csv", csv::profiles(&s.runs)?)?;
    }
    if s.runs.iter().any(|r| !r.flow_rows.is_empty()) {
        put("flow.csv", csv::flow(&s.runs)?)?;
    }
    if s.case.kind.mesh_fields() {
        let at = plot::figure_resolution(s);
        let runs: Vec<&Run> = s.runs.iter().filter(|r| Some(r.resolution) == at).collect();
        put("fields.csv", csv::fields(&runs)?)?;
        put("pdf.csv", csv::pdf(&s.runs, s.runs[0].bounds)?)?;
    }
    put("summary.csv", csv::summary(&s.summary, &phase_names)?)?;
    put("timing.csv", csv::timing(&s.runs)?)?;
    if let Some(c) = &s.consistency {
        put("operator_consistency.csv", csv::consistency(c)?)?;
    }
    if s.runs.iter().any(|r| !r.consistency.is_empty()) {
        put("consistency.csv", csv::consistency_series(&s.runs)?)?;
    }
    let mut json = serde_json::json!({
        "case": s.case.name,
        "title": s.case.meta.title,
        "kind": s.case.meta.kind,
        "citation": s.case.meta.citation,
        "case_file": s.case.path.display().to_string(),
        "command": s.command,
        "overrides": s.overrides,
        "build": crate::build::identity()?,
        "summary": s.summary.iter().map(SummaryRow::to_json).collect::<Vec<_>>(),
    });
    if let Some(f) = s.fingerprint.entry(&json) {
        json["fingerprint"] = f;
    }
    put("summary.json", serde_json::to_vec_pretty(&json)?)?;
    if s.case.output.vtk {
        let particles =
            |r: &Run| schemes::entry(&r.scheme).is_ok_and(|e| matches!(e.samples, schemes::SampleKind::Particles));
        vtk::write(&s.runs, &particles, &mut put)?;
    }
    written.extend(plot::study_figures(out, s)?);
    let names: Vec<String> = written
        .iter()
        .filter_map(|p| p.strip_prefix(out).ok())
        .map(|p| p.to_string_lossy().replace(std::path::MAIN_SEPARATOR, "/"))
        .collect();
    let case_text = std::fs::read_to_string(&s.case.path)
        .with_context(|| format!("cannot read {} for the report page", s.case.path.display()))?;
    let index = out.join("index.html");
    write_atomic(&index, page::index(s, &case_text, &names).as_bytes())?;
    written.push(index);
    Ok(written)
}
