//! `elpmp-bench`: verification and benchmarking of scalar-transport schemes.
//!
//! Exit codes: 0 success; 1 `check` found a threshold exceeded or missing; 2 bad input or a
//! failed run (the message names the file, key or step).

mod against;
mod bench;
mod build;
mod case;
mod case_reference;
mod cases;
mod check;
mod checkpoint;
mod consistency;
mod fingerprint;
mod fingerprint_run;
mod flow_bench;
mod flow_study;
mod hot_bubble;
mod kernel_field;
mod merge;
mod metrics;
mod part;
mod plan;
mod reference_view;
mod report;
mod resume;
mod study;
mod variant;

use anyhow::{anyhow, Context, Result};
use clap::{Parser, Subcommand};
use fingerprint_run::{check_fingerprints, record_fingerprint};
use flow_study::{flow_merge, run_flow_study};
use metrics::Metric;
use report::destination;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "elpmp-bench",
    version,
    about = "Which scalar-transport scheme is bounded, conservative and \
low-dissipation, at what error and what cost: verification studies against analytic and \
finite-element references."
)]
struct Cli {
    /// Worker threads for the pair loops [default: all cores]. Results are bit-identical
    /// whatever the count.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case's convergence, boundedness, conservation and dissipation studies; write CSV,
    /// figures (PNG + SVG) and summary.json.
    Study(StudyArgs),
    /// Compare a study against the error-norm thresholds kept in the case file; exit 1 when
    /// one is exceeded or missing.
    Check(CheckArgs),
    /// Time scheme steps and print throughput (particle-pair interactions/s, ns per
    /// particle-step).
    Bench(BenchArgs),
    /// Build a study from the part files of its jobs (`study --plan`, `study --only`): the
    /// same files as one `study` process writes from the same runs.
    Merge(MergeArgs),
    /// List the cases in studies/ and the registered schemes.
    List,
    /// Print every key of every case file with its unit, default and meaning (Markdown, as
    /// docs/case-files.md), from this build's loader.
    Keys,
}

#[derive(clap::Args)]
struct StudyArgs {
    /// A case name from studies/ (e.g. `slab`) or the path of a case file.
    case: String,
    /// Resolutions to run, comma-separated (cells along the case's main axis, e.g. Nx for the
    /// slab) [default: the case file's `study.resolutions`].
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true, value_parser = resolution)]
    resolutions: Option<Vec<usize>>,
    /// Schemes to run, comma-separated: labels of the case file's `[schemes.*]` tables or
    /// registered scheme names [default: the case file's `study.schemes`].
    #[arg(long, value_delimiter = ',')]
    schemes: Option<Vec<String>>,
    /// Output folder [default: runs/<case>, which git ignores; the committed results in
    /// reports/ are written only when --out names them].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an output folder that holds a study of the same case with other schemes or
    /// resolutions (a study of another case is never replaced).
    #[arg(long)]
    force: bool,
    /// Print the study's independent jobs as JSON, each with its command line and part file,
    /// and the command that merges them into `--out`.
    #[arg(long, conflicts_with = "only")]
    plan: bool,
    /// Run one job of the plan and write its part file, `--parts`/JOB.part: `LABEL@N`, or `@N`
    /// where the schemes share a solved flow.
    #[arg(long, conflicts_with = "out")]
    only: Option<String>,
    /// With `--plan` or `--only`: the folder of the part files [default: parts/<case>].
    #[arg(long)]
    parts: Option<PathBuf>,
    /// Set KEY=VALUE over the case file (repeatable): KEY a dotted key of its tables, e.g.
    /// `schemes.elpmp.c_n=1.0` or `time.factor=0.05` (`flow.sigma=0.05` in a two-phase case),
    /// VALUE as TOML writes it. The study records them.
    #[arg(long = "param")]
    params: Vec<String>,
    /// Refuse a study estimated to take longer than this on the threads given [hours]
    /// (the estimate is printed in the refusal; memory that cannot fit is always refused).
    #[arg(long, default_value_t = 24.0)]
    max_hours: f64,
    /// Also write VTK files of every output time (particles, mesh fields, a `.pvd` time series
    /// per run) under OUT/vtk, as `[output] vtk = true` in the case file does.
    #[arg(long)]
    vtk: bool,
    /// Two-phase cases (the flow benchmarks, the hot bubble): keep the state of the run in
    /// `.OUT.resume/` beside the output folder every this many seconds of wall time (0: after
    /// every step), so that the same study started again after an interruption goes on from
    /// there and writes the same results, bit for bit (wall times aside); finished resolutions
    /// are kept too. The folder is removed once the results are written.
    #[arg(long, value_name = "SECONDS", default_value_t = 300.0)]
    checkpoint_every: f64,
    /// The run of a fingerprint's short study: it records no fingerprint and prints no table.
    #[arg(long, hide = true)]
    as_fingerprint: bool,
}

#[derive(clap::Args)]
struct MergeArgs {
    /// The case the parts belong to (as for `study`).
    case: String,
    /// The part files, one per job of the plan.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output folder [default: runs/<case>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an output folder that holds a study of the same case with other runs.
    #[arg(long)]
    force: bool,
}

#[derive(clap::Args)]
struct CheckArgs {
    /// A case name from studies/ or the path of a case file.
    #[arg(required_unless_present_any = ["all", "fingerprints"], conflicts_with_all = ["all", "fingerprints"])]
    case: Option<String>,
    /// Check every case and variant in studies/ that has thresholds, each against its study
    /// in the `--from` folder (default: reports/<case>), and print the total.
    #[arg(long)]
    all: bool,
    /// Run each committed study's short study again (its fingerprint, recorded in its
    /// summary.json) and fail, naming the command that regenerates the study, where a value
    /// differs by a bit: results the code no longer reproduces. Reads every study folder of
    /// `--from` [default: reports]; a summary without a fingerprint fails unless the folder is
    /// listed in `ROOT/not-fingerprinted`.
    #[arg(long, conflicts_with_all = ["all", "live"])]
    fingerprints: bool,
    /// Run the study the thresholds need (their schemes and resolutions) now, instead of
    /// reading a finished one; with `--all`, every case's. Without it, `check CASE` reads the
    /// study this build wrote to runs/<case> or reports/<case>, and refuses when there is none.
    #[arg(long, conflicts_with = "from")]
    live: bool,
    /// With `--all --live`: a case not to run (repeatable); it is still listed as skipped.
    #[arg(long, requires = "live")]
    skip: Vec<String>,
    /// Also write the verdicts as JUnit XML to this file (one test case per threshold and
    /// resolution; a failure names the measured value, the bound and where it comes from).
    #[arg(long)]
    junit: Option<PathBuf>,
    /// Read the study in this folder (its summary.json) instead of running it; with `--all`,
    /// the folder that holds one study folder per case [default with --all: reports].
    #[arg(long)]
    from: Option<PathBuf>,
    /// With `--live`: also write the study that `check` runs into this folder.
    #[arg(long, requires = "live")]
    out: Option<PathBuf>,
    /// With `--out`: replace a folder that holds a study of the same case with other runs.
    #[arg(long, requires = "out")]
    force: bool,
    /// With --live: set KEY=VALUE over the case file, as `study --param` (repeatable).
    #[arg(long = "param")]
    params: Vec<String>,
    /// Refuse a run estimated to take longer than this [hours] (see `study --help`).
    #[arg(long, default_value_t = 24.0)]
    max_hours: f64,
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Case to build the particles from.
    #[arg(default_value = "slab")]
    case: String,
    /// Resolutions to time, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "30,60,120", allow_hyphen_values = true, value_parser = resolution)]
    resolutions: Vec<usize>,
    /// Scheme label or registered name.
    #[arg(long, default_value = "elpmp")]
    scheme: String,
    /// Timed steps per resolution (after one untimed warm-up step).
    #[arg(long, default_value_t = 20)]
    steps: usize,
    /// Output folder for bench.csv [default: runs/bench; the committed sweep is reports/bench].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Instead: the scaling sweep, 1e3 to 1e6 particles and cells (scaling.csv, fig_scaling).
    #[arg(long)]
    sweep: bool,
    /// With --sweep: redraw fig_scaling from the folder's scaling.csv, measuring nothing.
    #[arg(long, requires = "sweep")]
    replot: bool,
    /// Instead: this build against another `elpmp-bench` binary, the two run in turn
    /// `--rounds` times on the same bench (against.csv: medians, ranges, the ratio).
    #[arg(long, conflicts_with = "sweep", value_name = "OTHER_BINARY")]
    against: Option<PathBuf>,
    /// With --against: the folder OTHER_BINARY runs in (its own checkout, whose case files it
    /// reads) [default: this one].
    #[arg(long, requires = "against", value_name = "DIR")]
    against_in: Option<PathBuf>,
    /// With --against: runs of each binary, alternated (the first in each pair alternates).
    #[arg(long, default_value_t = 5, requires = "against")]
    rounds: usize,
    /// Set KEY=VALUE over the case file, as `study --param` (repeatable), e.g.
    /// `schemes.elpmp.interpolation="solenoidal"`; with --against both builds get it.
    #[arg(long = "param", conflicts_with = "sweep")]
    params: Vec<String>,
}

/// One entry of `--resolutions`, in the user's words when it is not a resolution.
fn resolution(s: &str) -> std::result::Result<usize, String> {
    s.trim()
        .parse::<usize>()
        .map_err(|_| format!("`{s}` is not a resolution: give positive whole numbers of cells, e.g. 30,60,120"))
}

/// What `main` maps to an exit code.
enum Outcome {
    Ok,
    ThresholdsFailed,
}

/// The command line as a user would type it: the program as installed, `elpmp-bench`,
/// whatever path it was started from.
fn command_line() -> String {
    let argv: Vec<String> = std::iter::once("elpmp-bench".to_string()).chain(std::env::args().skip(1)).collect();
    plan::shell_join(&argv)
}

fn run_study(a: StudyArgs) -> Result<Outcome> {
    if let Some((path, variant)) = flow_bench::find(&a.case) {
        return run_flow_study(&a, &path, variant.as_deref());
    }
    let mut case = case::load_with(&a.case, &a.params)?;
    case.output.vtk |= a.vtk;
    let runs = case.select_schemes(a.schemes.as_deref())?;
    let resolutions = a.resolutions.unwrap_or_else(|| case.study.resolutions.clone());
    if a.plan || a.only.is_some() {
        let split =
            plan::Split { case_spec: &a.case, case: &case, runs: &runs, resolutions: &resolutions, params: &a.params };
        return split.cli(a.only.as_deref(), a.parts, a.out, a.max_hours).map(|_| Outcome::Ok);
    }
    if a.parts.is_some() {
        return Err(anyhow!("--parts is the folder of the part files of --plan or --only: give one of them"));
    }
    case.check_resolutions("--resolutions", &resolutions)?;
    let out = a.out.unwrap_or_else(|| destination::default_out(&case.name));
    let planned = destination::runs_named(runs.iter().map(|r| r.label.as_str()), &resolutions);
    destination::check(&out, &case.name, &planned, a.force)?;
    let split =
        plan::Split { case_spec: &a.case, case: &case, runs: &runs, resolutions: &resolutions, params: &a.params };
    let resume = resume::Resume::beside(&out, split);
    let labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
    let fingerprint = record_fingerprint(
        !a.as_fingerprint,
        &a.case,
        case.study.short.as_deref(),
        Some(&labels),
        (&resolutions, resolutions == case.study.resolutions),
        &a.params,
    )?;
    let results = study::run_all(&case, &runs, &resolutions, a.max_hours, Some(&resume))?;
    let summary = study::summarise(&results, &case.kind.phase_names())?;
    let consistency = if case.study.operator_consistency { Some(consistency::run(&case, &resolutions)?) } else { None };
    let output = report::StudyOutput {
        case: &case,
        command: plan::study_command(&a.case, &runs, &resolutions, &a.params, case.output.vtk),
        overrides: a.params.clone(),
        runs: results,
        summary,
        consistency,
        fingerprint,
    };
    let shown = if a.as_fingerprint {
        report::write_study(&out, &output).map(|_| Outcome::Ok)?
    } else {
        write_and_show(&out, &output)?
    };
    resume.finish();
    Ok(shown)
}

fn write_and_show(out: &std::path::Path, output: &report::StudyOutput) -> Result<Outcome> {
    let written = report::write_study(out, output)?;
    print!("{}", summary_table(output));
    println!("wrote {} files to {}", written.len(), out.display());
    Ok(Outcome::Ok)
}

fn run_merge(a: MergeArgs) -> Result<Outcome> {
    if let Some((path, variant)) = flow_bench::find(&a.case) {
        return flow_merge(&a, &path, variant.as_deref());
    }
    let m = merge::merge(&a.case, &a.parts)?;
    let out = a.out.unwrap_or_else(|| destination::default_out(&m.case.name));
    let planned = m.summary.iter().map(|r| format!("{}@{}", r.scheme, r.resolution)).collect();
    destination::check(&out, &m.case.name, &planned, a.force)?;
    let mut labels: Vec<String> = Vec::new();
    let mut resolutions: Vec<usize> = Vec::new();
    for r in &m.summary {
        if !labels.contains(&r.scheme) {
            labels.push(r.scheme.clone());
        }
        if !resolutions.contains(&r.resolution) {
            resolutions.push(r.resolution);
        }
    }
    let fingerprint = record_fingerprint(
        true,
        &a.case,
        m.case.study.short.as_deref(),
        Some(&labels),
        (&resolutions, resolutions == m.case.study.resolutions),
        &m.overrides,
    )?;
    let output = report::StudyOutput {
        case: &m.case,
        command: m.command,
        overrides: m.overrides,
        runs: m.runs,
        summary: m.summary,
        consistency: m.consistency,
        fingerprint,
    };
    write_and_show(&out, &output)
}

fn summary_table(s: &report::StudyOutput) -> String {
    let phases = s.case.kind.phase_names();
    let mut t = format!("{} — {}\n", s.case.meta.title, s.case.path.display());
    t += &format!(
        "{:<16} {:>5} {:>10} {:>6} {:>4} {:>6} {:>10} {:>10} {:>7} {:>22} {:>10} {:>10} {:>8}\n",
        "scheme",
        "N",
        "dt [s]",
        "steps",
        "sub",
        "C",
        "t_end [s]",
        "Linf [%]",
        "order",
        format!("Linf {} [%]", phases.join("/")),
        "dE/E max",
        "over [K]",
        "wall [s]"
    );
    for (r, run) in s.summary.iter().zip(&s.runs) {
        let per = r
            .linf_phase_final_pct
            .iter()
            .map(|(_, v)| v.map_or("-".to_string(), |v| format!("{v:.3e}")))
            .collect::<Vec<_>>()
            .join("/");
        let num = |m: Metric| r.get(m).unwrap_or(f64::NAN);
        t += &format!(
            "{:<16} {:>5} {:>10.4e} {:>6} {:>4} {:>6.3} {:>10.4} {:>10.4e} {:>7.3} {:>22} {:>10.2e} {:>10.2e} {:>8.2}\n",
            r.scheme,
            r.resolution,
            r.dt,
            r.steps,
            r.substeps_text(),
            r.courant,
            r.t_final,
            num(Metric::LinfFinal),
            num(Metric::OrderLinf),
            per,
            num(Metric::EnergyDriftMax),
            num(Metric::OvershootMax),
            run.wall_s
        );
    }
    if !s.case.kind.has_reference() {
        t += "no reference solution: variance kept (of the initial) and mixed fraction at the last output:\n";
        for (r, run) in s.summary.iter().zip(&s.runs) {
            let last = run.rows.last().expect("a run has rows");
            t += &format!(
                "  {:<16} N={:<5} variance kept {:.5}   mixed fraction {:.4e}   flow divergence max {:.2e}\n",
                r.scheme,
                r.resolution,
                r.get(Metric::VarianceRatioFinal).unwrap_or(f64::NAN),
                last.mixed_fraction,
                r.get(Metric::FlowDivergenceMax).unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(name) = s.case.kind.second_reference().map(|r| r.name()) {
        t += &format!("against the second reference ({name}) at the last output:\n");
        for r in &s.summary {
            t += &format!(
                "  {:<16} N={:<5} L_inf vs {name} {:.4e} %   |analytic - {name}| {:.3e} %\n",
                r.scheme,
                r.resolution,
                r.get(Metric::LinfSecondFinal).unwrap_or(f64::NAN),
                r.get(Metric::ReferenceDiffFinal).unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(c) = &s.consistency {
        t += "operator consistency (discrete / exact Laplacian; predicted L_inf from that alone):\n";
        for r in c {
            t += &format!(
                "  N={:<4} h={:.1}dx {:<8} c_n={:<4} moment {:.4}  quadratic {:.4}  cosine {:.4}  -> {:.3} % at {:.1} s\n",
                r.resolution,
                r.h_factor,
                r.normalisation,
                if r.c_n.is_nan() { "-".to_string() } else { format!("{}", r.c_n) },
                r.moment_ratio,
                r.ratio_quadratic,
                r.ratio_cosine,
                r.predicted_linf_pct,
                r.t_final
            );
        }
    }
    t
}

fn run_check(a: CheckArgs) -> Result<Outcome> {
    if a.all {
        return check_all(&a);
    }
    if a.fingerprints {
        return check_fingerprints(&a.from.clone().unwrap_or_else(|| PathBuf::from("reports")));
    }
    let spec = a.case.as_deref().expect("clap requires a case without --all");
    if let Some((path, variant)) = flow_bench::find(spec) {
        if !a.params.is_empty() || a.out.is_some() {
            return Err(anyhow!(
                "check {spec}: a flow benchmark takes --from, --live and --junit only (not --param or --out)"
            ));
        }
        let from = match (&a.from, a.live) {
            (Some(d), _) => Some(d.clone()),
            (None, true) => None,
            (None, false) => {
                Some(check::own_study(&flow_bench::Benchmark::load(&path, variant.as_deref())?.name, spec)?)
            }
        };
        let (verdicts, source) = flow_bench::check(spec, from.as_deref())?;
        eprintln!("check {spec}: judged {source}");
        print!("{}", check::table(&format!("{spec} ({})", path.display()), &verdicts));
        if let Some(f) = &a.junit {
            report::write_atomic(
                f,
                check::junit(&[(spec.to_string(), check::junit_cases(spec, &verdicts))]).as_bytes(),
            )?;
        }
        return Ok(if verdicts.iter().all(|v| v.pass) { Outcome::Ok } else { Outcome::ThresholdsFailed });
    }
    let case = case::load_with(spec, &a.params)?;
    if case.thresholds.is_empty() {
        return Err(anyhow!("{}: no [[threshold]] entries to check", case.path.display()));
    }
    let (verdicts, source) = if !a.live {
        if !a.params.is_empty() {
            return Err(anyhow!("--param changes a run; without --live check reads a finished one: add --live"));
        }
        let dir = match &a.from {
            Some(d) => d.clone(),
            None => check::own_study(&case.name, spec)?,
        };
        let json = check::read_summary(&dir, &case.name)?;
        (
            check::evaluate(&case.thresholds, &|s, n, m| check::lookup_json(&json, s, n, m)),
            format!("from {}", dir.display()),
        )
    } else {
        let (verdicts, study) = check_live(&case, a.max_hours, a.out.as_deref().map(|o| (o, a.force)))?;
        if let Some(out) = &a.out {
            let output = report::StudyOutput {
                case: &case,
                command: command_line(),
                overrides: a.params.clone(),
                runs: study.0,
                summary: study.1,
                consistency: None,
                fingerprint: fingerprint::Record::None,
            };
            report::write_study(out, &output)?;
        }
        (verdicts, "run now".to_string())
    };
    eprintln!("check {spec}: judged {source}");
    print!("{}", check::table(&format!("{} ({})", case.name, case.path.display()), &verdicts));
    if let Some(f) = &a.junit {
        report::write_atomic(f, check::junit(&[(spec.to_string(), check::junit_cases(spec, &verdicts))]).as_bytes())?;
    }
    Ok(if verdicts.iter().all(|v| v.pass) { Outcome::Ok } else { Outcome::ThresholdsFailed })
}

/// A finished study: its runs and their summary.
type Finished = (Vec<study::Run>, Vec<study::SummaryRow>);

/// Run what a case's thresholds need (their schemes, their resolutions and the next coarser
/// one of an order) and judge it; returns the verdicts and the runs with their summary.
fn check_live(
    case: &case::Case,
    max_hours: f64,
    out: Option<(&std::path::Path, bool)>,
) -> Result<(Vec<check::Verdict>, Finished)> {
    let mut labels: Vec<String> = Vec::new();
    let mut resolutions: Vec<usize> = Vec::new();
    for t in &case.thresholds {
        if !labels.contains(&t.scheme) {
            labels.push(t.scheme.clone());
        }
        let mut need = vec![t.resolution];
        if t.metric.is_order() {
            need.extend(case.study.resolutions.iter().filter(|&&r| r < t.resolution).max());
        }
        for r in need {
            if !resolutions.contains(&r) {
                resolutions.push(r);
            }
        }
    }
    resolutions.sort();
    let runs = case.select_schemes(Some(&labels))?;
    if let Some((out, force)) = out {
        let planned = destination::runs_named(runs.iter().map(|r| r.label.as_str()), &resolutions);
        destination::check(out, &case.name, &planned, force)?;
    }
    let results = study::run_all(case, &runs, &resolutions, max_hours, None)?;
    let summary = study::summarise(&results, &case.kind.phase_names())?;
    let verdicts = check::evaluate(&case.thresholds, &|s, n, m| {
        summary.iter().find(|r| r.scheme == s && r.resolution == n).and_then(|r| r.measure(m))
    });
    Ok((verdicts, (results, summary)))
}

/// `check --all`: every case with thresholds against its committed (or `--from`) study, or
/// run anew with `--live`.
fn check_all(a: &CheckArgs) -> Result<Outcome> {
    if !a.params.is_empty() || a.out.is_some() {
        return Err(anyhow!("--all reads finished studies: --param and --out do not apply"));
    }
    let root = a.from.clone().unwrap_or_else(|| PathBuf::from("reports"));
    let (mut checked, mut failed, mut cases) = (0, 0, 0);
    let mut suites: Vec<(String, Vec<check::JunitCase>)> = Vec::new();
    // every verdict's kind and whether it holds, for the closing line
    let mut kinds: Vec<(check::Kind, bool)> = Vec::new();
    // a JUnit suite says whether its verdicts come from a run made now or a committed summary
    let suite = |name: &str| format!("{name} ({})", if a.live { "run now" } else { "committed summary" });
    let specs = case_specs()?;
    let flow_specs = flow_bench::specs()?;
    if let Some(k) = a.skip.iter().find(|k| !specs.iter().any(|(shown, _)| shown == *k) && !flow_specs.contains(k)) {
        return Err(anyhow!("--skip {k}: no such case in {} (see `list`)", case::studies_dir().display()));
    }
    for (shown, spec) in specs {
        let case = case::load(&spec).with_context(|| format!("case `{shown}`"))?;
        if case.thresholds.is_empty() {
            continue;
        }
        let (verdicts, source) = if a.live {
            if a.skip.contains(&shown) {
                println!("check {shown}: skipped (--skip): {} thresholds not run", case.thresholds.len());
                continue;
            }
            (check_live(&case, a.max_hours, None)?.0, "run now".to_string())
        } else {
            let dir = root.join(&case.name);
            let json = check::read_summary(&dir, &case.name)?;
            (
                check::evaluate(&case.thresholds, &|s, n, m| check::lookup_json(&json, s, n, m)),
                format!("from {}", dir.display()),
            )
        };
        print!("{}", check::table(&format!("{shown} ({source})"), &verdicts));
        let (_, f) = check::counts(&verdicts);
        checked += verdicts.len();
        failed += f;
        cases += 1;
        kinds.extend(verdicts.iter().map(|v| (v.bound.kind, v.pass)));
        suites.push((suite(&shown), check::junit_cases(&shown, &verdicts)));
    }
    for spec in &flow_specs {
        if a.live && a.skip.contains(spec) {
            println!("check {spec}: skipped (--skip)");
            continue;
        }
        let name = flow_bench::find(spec).map(|(p, v)| flow_bench::Benchmark::load(&p, v.as_deref())).transpose()?;
        let Some(b) = name else { continue };
        if b.thresholds.is_empty() {
            continue;
        }
        let from = root.join(&b.name);
        let (verdicts, source) = flow_bench::check(spec, (!a.live).then_some(from.as_path()))?;
        print!("{}", check::table(&format!("{spec} ({source})"), &verdicts));
        checked += verdicts.len();
        failed += check::counts(&verdicts).1;
        cases += 1;
        kinds.extend(verdicts.iter().map(|v| (v.bound.kind, v.pass)));
        suites.push((suite(spec), check::junit_cases(spec, &verdicts)));
    }
    if let Some(f) = &a.junit {
        report::write_atomic(f, check::junit(&suites).as_bytes())?;
    }
    let how = if a.live { "run now" } else { "from their studies" };
    println!("all cases ({how}): {checked} thresholds of {cases} cases checked, {failed} exceeded or missing");
    println!("by kind ({how}): {}", check::kind_counts(kinds.into_iter()));
    Ok(if failed == 0 { Outcome::Ok } else { Outcome::ThresholdsFailed })
}

/// Every case in studies/ as (shown name, what `case::load` takes): a file's variants as
/// `FILE:VARIANT`, and the file itself where it has no variants or its base runs.
fn case_specs() -> Result<Vec<(String, String)>> {
    let dir = case::studies_dir();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().and_then(|x| x.to_str()) == Some("toml"))
        .collect();
    entries.sort();
    let mut specs = Vec::new();
    for p in entries {
        let stem = p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let table = std::fs::read_to_string(&p).ok().and_then(|t| t.parse::<toml::Table>().ok());
        let kind = table.as_ref().and_then(|t| t.get("case").and_then(|c| c.get("kind")).and_then(|k| k.as_str()));
        if kind.is_some_and(|k| flow_bench::KINDS.contains(&k)) {
            continue; // a flow benchmark (the hot bubble): `flow_bench::specs` lists it
        }
        let variants: Vec<String> = table
            .as_ref()
            .and_then(|t| t.get("variants").and_then(|v| v.as_table()).map(|v| v.keys().cloned().collect()))
            .unwrap_or_default();
        let base_runs = table
            .as_ref()
            .and_then(|t| t.get("case").and_then(|c| c.get("base_runs")).and_then(|b| b.as_bool()))
            .unwrap_or(false);
        if variants.is_empty() || base_runs {
            specs.push((stem.clone(), p.display().to_string()));
        }
        specs.extend(variants.iter().map(|v| (format!("{stem}:{v}"), format!("{}:{v}", p.display()))));
    }
    Ok(specs)
}

fn list() -> Result<Outcome> {
    println!("cases in {}:", case::studies_dir().display());
    for (shown, spec) in case_specs()? {
        match case::load(&spec) {
            Ok(c) => println!("  {shown:<22} {}", c.meta.title),
            Err(e) => println!("  {shown:<22} (does not load: {e})"),
        }
    }
    println!(
        "flow benchmarks in {} (the two-phase solver), and beside the cases in {} the ones whose schemes ride on it:",
        flow_bench::dir().display(),
        case::studies_dir().display()
    );
    for spec in flow_bench::specs()? {
        println!("  {spec}");
    }
    println!("schemes:");
    for e in schemes::REGISTRY {
        println!("  {:<16} {}", e.name, e.description);
    }
    Ok(Outcome::Ok)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    if let Some(n) = cli.threads {
        if n == 0 {
            eprintln!("error: --threads must be at least 1");
            return ExitCode::from(2);
        }
        if let Err(e) = rayon::ThreadPoolBuilder::new().num_threads(n).build_global() {
            eprintln!("error: cannot start {n} threads: {e}");
            return ExitCode::from(2);
        }
    }
    if let Err(e) = schemes::simd_cap() {
        eprintln!("error: {e}");
        return ExitCode::from(2);
    }
    let result = match cli.command {
        Command::Study(a) => run_study(a),
        Command::Check(a) => run_check(a),
        Command::Bench(a) if a.replot => bench::replot(a.out).map(|_| Outcome::Ok),
        Command::Bench(a) if a.sweep => bench::sweep(a.out).map(|_| Outcome::Ok),
        Command::Bench(a) if a.against.is_some() => against::run(
            a.against.as_deref().unwrap_or_else(|| unreachable!()),
            a.against_in.as_deref(),
            &against::Args {
                case: a.case,
                resolutions: a.resolutions,
                scheme: a.scheme,
                steps: a.steps,
                params: a.params,
            },
            a.rounds,
            cli.threads,
            a.out,
        )
        .map(|_| Outcome::Ok),
        Command::Bench(a) => {
            bench::run(a.case, &a.params, a.resolutions, a.scheme, a.steps, a.out).map(|_| Outcome::Ok)
        }
        Command::Merge(a) => run_merge(a),
        Command::List => list(),
        Command::Keys => {
            print!("{}", case_reference::markdown());
            Ok(Outcome::Ok)
        }
    };
    match result {
        Ok(Outcome::Ok) => ExitCode::SUCCESS,
        Ok(Outcome::ThresholdsFailed) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
