//! What a study writes: CSV with units in the headers, figures (PNG and SVG), `summary.json`.
//!
//! Every result is computed before anything is written, and each file is written to a
//! temporary file in the same folder and renamed over the old one, so a failed or interrupted
//! run never leaves a half-written file where a good one was.

pub mod csv;
pub mod plot;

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
}

/// Write `bytes` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let mut tmp = tempfile::Builder::new()
        .prefix(".tmp-")
        .tempfile_in(dir)
        .with_context(|| format!("cannot create a temporary file in {}", dir.display()))?;
    tmp.write_all(bytes).with_context(|| format!("cannot write {}", path.display()))?;
    tmp.as_file().sync_all().ok();
    tmp.persist(path).map_err(|e| anyhow::anyhow!("cannot replace {}: {}", path.display(), e.error))?;
    Ok(())
}

/// A temporary path with the right extension in `dir` (for backends that write by path).
pub fn temp_path(dir: &Path, name: &str) -> PathBuf {
    dir.join(format!(".tmp-{}-{}", std::process::id(), name))
}

/// Write the study's files into `out`; returns the paths written.
pub fn write_study(out: &Path, s: &StudyOutput) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    let phase_names = s.case.kind.phase_names();
    let mut put = |name: &str, bytes: Vec<u8>| -> Result<()> {
        let p = out.join(name);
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
        let bounds = s.case.kind.problem(s.runs[0].resolution, s.case.n_pc)?.bounds;
        put("pdf.csv", csv::pdf(&s.runs, bounds)?)?;
    }
    put("summary.csv", csv::summary(&s.summary, &phase_names)?)?;
    put("timing.csv", csv::timing(&s.runs)?)?;
    if let Some(c) = &s.consistency {
        put("operator_consistency.csv", csv::consistency(c)?)?;
    }
    if s.runs.iter().any(|r| !r.consistency.is_empty()) {
        put("consistency.csv", csv::consistency_series(&s.runs)?)?;
    }
    let json = serde_json::json!({
        "case": s.case.name,
        "title": s.case.meta.title,
        "kind": s.case.meta.kind,
        "citation": s.case.meta.citation,
        "case_file": s.case.path.display().to_string(),
        "command": s.command,
        "overrides": s.overrides,
        "summary": s.summary.iter().map(SummaryRow::to_json).collect::<Vec<_>>(),
    });
    put("summary.json", serde_json::to_vec_pretty(&json)?)?;
    written.extend(plot::study_figures(out, s)?);
    Ok(written)
}
