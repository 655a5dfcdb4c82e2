//! # The hot rising bubble (paper Sec. 3.3, Figs. 6–7)
//!
//! A gas bubble at `t_inner` rises through liquid at `t_outer` on the two-phase solver (the
//! flow benchmark `bubble_rise`'s set-up, [`crate::flow_bench`]); every scheme carries the
//! temperature on the same flow, step for step. The case file is `studies/bubble.toml`: the
//! flow benchmark's tables plus `[heat]` (this module's [`HeatTable`]).
//!
//! ## How each kind of scheme is carried
//! Every scheme is built from the registry ([`schemes::build`]) on a problem whose phase moves
//! with the flow's VOF ([`schemes::Problem::vof`]), and every one takes each flow step as the
//! same typed step ([`schemes::flow::two_phase::step`]: the face velocities that moved the VOF
//! in the step, the solver's at its start, with the fractions before and after it and the VOF's
//! sweeps):
//! - **Finite volumes** (`upwind`, `quick`, `bquick`, `vanleer`) take their `form = "vof"`
//!   ([`schemes::finite_volume::two_phase`]): one temperature per cell, the heat capacity from
//!   the VOF fraction, `rho c T` carried with the VOF's own phase-volume fluxes of the step
//!   (the recorded sweeps replayed bit for bit), conduction explicit; the whole flow step, which
//!   they cannot split.
//! - **Particles** (`elpmp`, `sph`, with their parameters): seeded once, each with the phase of
//!   its position in the initial sphere and that phase's material, moved by the step's face
//!   velocities in as many equal substeps as their stable step needs.
//!
//! ## What is measured (every step, every scheme)
//! With `T* = (T - t_inner) / (t_outer - t_inner)` (paper Eq. 19: 0 in the hot gas at the start,
//! 1 at the liquid's temperature) and `t* = speed t / length`:
//! - `gas`: the gas's mean `T*`, weighted by heat capacity (by mass: one specific heat per
//!   fluid). Finite volumes: every cell weighted by its gas fraction `f`; particles: the gas
//!   particles;
//! - `bottom`, `top`: the same over the gas below and above the bubble's centroid (nearest
//!   periodic image);
//! - `interface`: the gas-side temperature of the bubble's surface: the mean `T*` of the cut
//!   cells weighted by their PLIC facets' areas
//!   ([`schemes::flow::two_phase::diagnostics::interface_facets`]), and `interface_min` the
//!   least of them. A cut cell's `T` is the finite volume's (its one temperature, which is
//!   nearly the liquid's: the cell's heat capacity is mostly the liquid's), or the
//!   heat-capacity-weighted mean of the gas particles in it (a cut cell without one is left
//!   out). The interface is **uniformly cool** from the first step at which
//!   `interface_min > cool`;
//! - the bounds: `T` of every sample inside `[min, max]` of the initial temperatures, the
//!   excursion in K;
//! - the heat: `(E - E_0) / (E_0 - t_outer C)`, the change of the total heat content over the
//!   bubble's initial excess heat (`C` the total heat capacity, constant);
//! - particles only: the fraction of particles whose own phase disagrees with the VOF at their
//!   cell, per gas particle at the start: `phase_wrong` where the cell is wholly of the other
//!   fluid (`f` within 1e-6 of 0 or 1), `phase_mixed` where only `f < 1/2` or `f > 1/2` says so.
//!
//! A scheme whose temperature stops being finite, or leaves the bounds by more than their range
//! a thousand times over, is recorded as diverged at that step and carried no further; its
//! later metrics are missing (a threshold on them fails).

use crate::cases::keys::{Key, KeyTable};
use crate::report::{self, plot, vtk};
use anyhow::{anyhow, bail, Result};
use ndarray::Array2;
use schemes::finite_volume::{two_phase, Variant};
use schemes::flow::two_phase::diagnostics::{centroid, interface_facets, Facet3};
use schemes::flow::two_phase::step::mesh_of;
use schemes::flow::two_phase::Grid;
use schemes::mesh::{Flow, Mesh};
use schemes::{compensated_sum, Material, Params, Problem, SampleKind, SchemeError, Transport, VofStart};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// `[heat]`: the temperature problem on the flow, SI units.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatTable {
    /// Initial temperature of the bubble (fluid 1) and of the liquid [K].
    pub t_inner: f64,
    pub t_outer: f64,
    /// Conductivity [W/(m K)] and specific heat [J/(kg K)] of the bubble's gas and of the
    /// liquid; their densities are the flow's.
    pub k_inner: f64,
    pub c_inner: f64,
    pub k_outer: f64,
    pub c_outer: f64,
    /// `t* = speed t / length`: speed [m/s] and length [m].
    pub speed: f64,
    pub length: f64,
    /// Output times in `t*` (sections, facets, VTK, the metrics at a time).
    pub outputs: Vec<f64>,
    /// The interface is uniformly cool once every facet's `T*` exceeds this.
    pub cool: f64,
    /// Particles per cell of the particle schemes.
    pub particles_per_cell: usize,
    /// The schemes to run, by label, in this order.
    pub run: Vec<String>,
    /// Each label's scheme (`scheme = NAME`) and its parameters.
    pub schemes: BTreeMap<String, toml::Table>,
}

/// The metrics of one scheme (with `@t*` for those taken at each output time), what they mean.
pub const METRICS: &[(&str, &str)] = &[
    ("gas_t_star", "mass-weighted mean T* of the gas at an output time (@t*)"),
    ("bottom_t_star", "the same over the gas below the bubble's centroid (@t*)"),
    ("top_t_star", "the same over the gas above it (@t*)"),
    ("interface_t_star", "facet-area-weighted mean gas-side T* of the cut cells (@t*)"),
    ("interface_min_t_star", "least gas-side T* of a cut cell (@t*)"),
    ("cool_t_star", "t* from which every cut cell's T* exceeds `heat.cool` (missing if never)"),
    ("excursion_max", "largest distance of a sample's T outside the initial range over the run [K]"),
    ("energy_drift_max", "largest |E - E_0| over the bubble's initial excess heat"),
    ("phase_wrong_max", "largest fraction (per gas particle) of particles in a cell wholly of the other fluid"),
    ("phase_mixed_max", "the same where f < 1/2 or f > 1/2 disagrees with the particle's phase"),
    ("diverged_t_star", "t* at which the temperature diverged (missing if it did not)"),
    ("wall_s", "wall time of the scheme's steps over the run [s]"),
    ("seconds_per_step", "its mean per flow step [s]"),
];

/// What `name` (`METRIC`, or `METRIC@T` at an output time `T` of `heat.outputs`), a metric of
/// each scheme's temperature, means, if it names one.
pub fn metric_doc(heat: &HeatTable, name: &str) -> Option<String> {
    let (base, at) = match name.split_once('@') {
        Some((b, t)) => (b, Some(t.parse::<f64>().ok().filter(|t| heat.outputs.contains(t))?)),
        None => (name, None),
    };
    let doc = METRICS.iter().find(|(m, _)| *m == base)?.1;
    Some(match at {
        Some(t) => format!("{doc}, at t* = {t}"),
        None => doc.to_string(),
    })
}

/// The metric names of a scheme's temperature, for messages.
pub fn metric_names(heat: &HeatTable) -> String {
    let outputs = heat.outputs.iter().map(|t| t.to_string()).collect::<Vec<_>>().join(", ");
    format!(
        "{}, those of them marked @T* at an output time T* of heat.outputs ({outputs})",
        METRICS.iter().map(|(m, _)| *m).collect::<Vec<_>>().join(", ")
    )
}

/// The `f = 1/2` contour of a fraction field on the section of the figures [m] (segments
/// separated by a non-finite point).
pub type Outline<'a> = &'a dyn Fn(&[f64]) -> Vec<(f64, f64)>;

/// One curve per scheme of `g` against `t*`, each named by its label and `suffix`.
fn series(members: &[&Member], suffix: &str, g: &dyn Fn(&Member, &HeatRow) -> f64) -> Vec<plot::Series> {
    members
        .iter()
        .map(|m| (format!("{}{suffix}", m.label), m.rows.iter().map(|r| (r.t_star, g(m, r))).collect()))
        .collect()
}

/// Check `[heat]` against the flow's fluids; `at` names the file.
pub fn validate(h: &HeatTable, at: &str) -> Result<()> {
    for (key, v) in [
        ("t_inner", h.t_inner),
        ("t_outer", h.t_outer),
        ("c_inner", h.c_inner),
        ("c_outer", h.c_outer),
        ("speed", h.speed),
        ("length", h.length),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{at}: key `heat.{key}` must be a positive number, got {v}");
        }
    }
    for (key, v) in [("k_inner", h.k_inner), ("k_outer", h.k_outer)] {
        if !(v.is_finite() && v >= 0.0) {
            bail!("{at}: key `heat.{key}` must be a number >= 0, got {v}");
        }
    }
    if h.t_inner == h.t_outer {
        bail!("{at}: keys `heat.t_inner` and `heat.t_outer` must differ (T* divides by their difference)");
    }
    if !(h.cool.is_finite() && h.cool > 0.0 && h.cool < 1.0) {
        bail!("{at}: key `heat.cool` must lie in (0, 1), got {}", h.cool);
    }
    if h.particles_per_cell == 0 {
        bail!("{at}: key `heat.particles_per_cell` must be at least 1");
    }
    if h.outputs.iter().any(|t| !(t.is_finite() && *t >= 0.0)) || h.outputs.windows(2).any(|w| w[1] <= w[0]) {
        bail!("{at}: key `heat.outputs` must be increasing times t* >= 0");
    }
    if h.run.is_empty() {
        bail!("{at}: key `heat.run` names no scheme");
    }
    for l in &h.run {
        if l.contains('.') || l.contains('@') {
            bail!("{at}: key `heat.run`: label `{l}` may not hold `.` or `@` (metric names use them)");
        }
        let spec =
            h.schemes.get(l).ok_or_else(|| anyhow!("{at}: key `heat.run`: `{l}` has no `[heat.schemes.{l}]`"))?;
        let name = spec
            .get("scheme")
            .and_then(|v| v.as_str())
            .ok_or_else(|| anyhow!("{at}: key `heat.schemes.{l}.scheme` must name a scheme"))?;
        if let Err(e) = schemes::entry(name) {
            bail!("{at}: key `heat.schemes.{l}.scheme`: {e}");
        }
        if let Some(v) = Variant::named(name) {
            let params = params_of(spec, &format!("{at}: key `heat.schemes.{l}`"))?;
            two_phase::check_params(v, &params).map_err(|e| match &e {
                SchemeError::BadParam { key, .. } | SchemeError::UnknownParam { key, .. } => {
                    anyhow!("{at}: key `heat.schemes.{l}.{key}`: {e}")
                }
                _ => anyhow!("{at}: key `heat.schemes.{l}`: {e}"),
            })?;
        }
    }
    Ok(())
}

fn params_of(spec: &toml::Table, at: &str) -> Result<Params> {
    spec.iter()
        .filter(|(k, _)| *k != "scheme")
        .map(|(k, v)| crate::cases::parse::to_param(v).map(|p| (k.clone(), p)).map_err(|e| anyhow!("{at}.{k}: {e}")))
        .collect()
}

/// The flow's state a step's measures share.
struct Frame<'a> {
    f: &'a [f64],
    facets: Vec<Facet3>,
    /// Centroid height of fluid 1 [m].
    zc: f64,
}

/// One step's measures of one scheme.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct HeatRow {
    pub step: usize,
    /// [s]
    pub time: f64,
    pub t_star: f64,
    pub gas: f64,
    pub bottom: f64,
    pub top: f64,
    pub interface: f64,
    pub interface_min: f64,
    /// [K]
    pub t_min: f64,
    pub t_max: f64,
    pub energy_drift: f64,
    /// Particles only (NaN for the finite volumes).
    pub phase_wrong: f64,
    pub phase_mixed: f64,
}

/// What a scheme looked like at one output time.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Snapshot {
    pub t_star: f64,
    /// `T` [K] on the section through the grid's middle across y, `[nx, nz]`.
    pub section: Array2<f64>,
    /// The cut cells: centre and `T` [m, m, m, K].
    pub facets: Vec<([f64; 3], f64)>,
}

/// One scheme on the flow.
pub struct Member {
    pub label: String,
    scheme: Box<dyn Transport>,
    /// Whether its samples are particles (else the flow's cells, [`Transport::phase_fractions`]).
    particles: bool,
    pub rows: Vec<HeatRow>,
    pub snapshots: Vec<Snapshot>,
    /// Step and message where it diverged.
    pub diverged: Option<(usize, f64, String)>,
    e0: f64,
    excess0: f64,
    bounds: (f64, f64),
    gas0: f64,
    pub wall: f64,
    /// The most explicit diffusion steps a particle scheme took in one flow step: the substeps
    /// its stable step asks, times those it subcycles within one (`over_limit = "subcycle"`).
    pub substeps_max: usize,
}

/// Every scheme of a resolution, carried in lockstep by the flow.
pub struct Lockstep {
    pub heat: HeatTable,
    pub grid: Grid,
    mesh: Mesh,
    pub members: Vec<Member>,
    up: usize,
    /// Output times [s], the next first.
    pending: Vec<f64>,
    /// VTK files (name, contents) when asked for.
    pub vtk: Option<Vec<(String, String)>>,
    /// (time, fraction) at the outputs, for the sections' outline.
    pub fractions: Vec<(f64, Vec<f64>)>,
}

/// What a [`Lockstep`] carries from one step to the next, for a checkpoint
/// ([`crate::checkpoint`]): each scheme's own state ([`schemes::State`]) and what was measured
/// of it, the output times not yet reached, the outputs' fractions and VTK files. The grid, the
/// mesh and the problem are the construction's.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct LockstepState {
    members: Vec<MemberState>,
    pending: Vec<f64>,
    vtk: Option<Vec<(String, String)>>,
    fractions: Vec<(f64, Vec<f64>)>,
}

#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct MemberState {
    label: String,
    scheme: schemes::State,
    rows: Vec<HeatRow>,
    snapshots: Vec<Snapshot>,
    diverged: Option<(usize, f64, String)>,
    e0: f64,
    excess0: f64,
    bounds: (f64, f64),
    gas0: f64,
    wall: f64,
    substeps_max: usize,
}

/// A scheme's `T` per cell: the finite volume's (its samples are the grid's cells, in order),
/// or the heat-capacity-weighted mean of the particles in each cell (of its gas particles only
/// with `gas_only`), NaN in a cell without one.
fn cell_temperatures(grid: &Grid, scheme: &dyn Transport, gas_only: bool) -> Vec<f64> {
    match scheme.phase_fractions() {
        Some(_) => scheme.samples().t.to_vec(),
        None => {
            let p = scheme.samples();
            let (mut num, mut den) = (vec![0.0; grid.len()], vec![0.0; grid.len()]);
            for i in (0..p.len()).filter(|&i| !gas_only || p.phase[i] == 0) {
                let c = cell_at(grid, [p.x[i], p.y[i], p.z[i]]);
                num[c] += p.w[i] * p.t[i];
                den[c] += p.w[i];
            }
            num.iter().zip(&den).map(|(a, b)| if *b > 0.0 { a / b } else { f64::NAN }).collect()
        }
    }
}

fn cell_at(grid: &Grid, x: [f64; 3]) -> usize {
    let mut c = [0usize; 3];
    for a in 0..3 {
        c[a] = ((x[a] / grid.h).floor().max(0.0) as usize).min(grid.n[a] - 1);
    }
    grid.idx_of(c)
}

impl Lockstep {
    /// Build every scheme of `heat` on `grid` with the bubble fraction `f` (fluid 1 inside)
    /// of the sphere (`centre`, `radius`) [m] and the fluids' densities `rho` (inner, outer)
    /// [kg/m^3]; `vtk` keeps VTK files of every output.
    pub fn new(
        heat: &HeatTable,
        grid: &Grid,
        f: &[f64],
        (centre, radius): ([f64; 3], f64),
        rho: (f64, f64),
        vtk: bool,
        at: &str,
    ) -> Result<Self> {
        if grid.dims() != 3 {
            bail!("{at}: the hot bubble is three-dimensional");
        }
        let mesh = mesh_of(grid).map_err(|e| anyhow!("{at}: {e}"))?;
        let (rc_inner, rc_outer) = (rho.0 * heat.c_inner, rho.1 * heat.c_outer);
        let (ti, to) = (heat.t_inner, heat.t_outer);
        // each cell's heat content over its heat capacity
        let t0: Vec<f64> =
            f.iter().map(|&x| to + (ti - to) * (x * rc_inner) / (x * rc_inner + (1.0 - x) * rc_outer)).collect();
        let bounds = (ti.min(to), ti.max(to));
        let materials = vec![
            Material { name: "gas".into(), rho: rho.0, k: heat.k_inner, c: heat.c_inner },
            Material { name: "liquid".into(), rho: rho.1, k: heat.k_outer, c: heat.c_outer },
        ];
        let inside = move |p: [f64; 3]| (0..3).map(|a| (p[a] - centre[a]).powi(2)).sum::<f64>() < radius * radius;
        let problem = Problem {
            mesh: mesh.clone(),
            materials,
            phase: Arc::new(move |p| usize::from(!inside(p))),
            initial_t: Arc::new(move |p| if inside(p) { ti } else { to }),
            n_pc: heat.particles_per_cell,
            bounds,
            vof: Some(Arc::new(VofStart { grid: grid.clone(), fraction: f.to_vec(), t: t0 })),
        };
        let mut members = Vec::new();
        for label in &heat.run {
            let spec = &heat.schemes[label];
            let name = spec["scheme"].as_str().expect("validated");
            let params = params_of(spec, &format!("{at}: key `heat.schemes.{label}`"))?;
            let scheme = schemes::build(name, &problem, &params).map_err(|e| anyhow!("{at}: scheme `{label}`: {e}"))?;
            members.push(Member {
                label: label.clone(),
                particles: schemes::entry(name)?.samples == SampleKind::Particles,
                scheme,
                rows: Vec::new(),
                snapshots: Vec::new(),
                diverged: None,
                e0: 0.0,
                excess0: 0.0,
                bounds,
                gas0: 0.0,
                wall: 0.0,
                substeps_max: 0,
            });
        }
        let pending = heat.outputs.iter().map(|t| t * heat.length / heat.speed).collect();
        let mut l = Lockstep {
            heat: heat.clone(),
            grid: grid.clone(),
            mesh,
            members,
            up: 2,
            pending,
            vtk: vtk.then(Vec::new),
            fractions: Vec::new(),
        };
        let frame = l.frame(f);
        for k in 0..l.members.len() {
            let (e, cap) = (l.energy(k), l.capacity(k));
            let m = &mut l.members[k];
            m.e0 = e;
            m.excess0 = e - to * cap;
            if m.particles {
                m.gas0 = m.scheme.samples().phase.iter().filter(|&&p| p == 0).count() as f64;
            }
            let row = l.measure(k, 0, 0.0, &frame);
            l.members[k].rows.push(row);
        }
        l.output_if_due(0.0, f, &frame.facets)?;
        Ok(l)
    }

    /// Everything the schemes carry from one step to the next ([`LockstepState`]).
    pub fn state(&self) -> Result<LockstepState> {
        let mut members = Vec::new();
        for m in &self.members {
            let scheme = m
                .scheme
                .state()
                .ok_or_else(|| anyhow!("scheme `{}`: `{}` keeps no checkpoint", m.label, m.scheme.name()))?;
            members.push(MemberState {
                label: m.label.clone(),
                scheme,
                rows: m.rows.clone(),
                snapshots: m.snapshots.clone(),
                diverged: m.diverged.clone(),
                e0: m.e0,
                excess0: m.excess0,
                bounds: m.bounds,
                gas0: m.gas0,
                wall: m.wall,
                substeps_max: m.substeps_max,
            });
        }
        Ok(LockstepState {
            members,
            pending: self.pending.clone(),
            vtk: self.vtk.clone(),
            fractions: self.fractions.clone(),
        })
    }

    /// Take up a [`Self::state`] of the lockstep built as this one was (same `[heat]`, grid
    /// and `vtk`): every scheme then steps on as the one that made it would have.
    pub fn restore(&mut self, s: LockstepState) -> Result<()> {
        let labels = |v: Vec<&str>| v.join(", ");
        if s.members.len() != self.members.len()
            || s.members.iter().zip(&self.members).any(|(a, b)| a.label != b.label)
            || s.vtk.is_some() != self.vtk.is_some()
        {
            bail!(
                "the checkpoint carries the schemes {} (VTK {}), this run {} (VTK {})",
                labels(s.members.iter().map(|m| m.label.as_str()).collect()),
                s.vtk.is_some(),
                labels(self.members.iter().map(|m| m.label.as_str()).collect()),
                self.vtk.is_some()
            );
        }
        for (m, k) in self.members.iter_mut().zip(s.members) {
            m.scheme.restore(k.scheme).map_err(|e| anyhow!("scheme `{}`: {e}", m.label))?;
            m.rows = k.rows;
            m.snapshots = k.snapshots;
            m.diverged = k.diverged;
            (m.e0, m.excess0, m.bounds, m.gas0, m.wall, m.substeps_max) =
                (k.e0, k.excess0, k.bounds, k.gas0, k.wall, k.substeps_max);
        }
        (self.pending, self.vtk, self.fractions) = (s.pending, s.vtk, s.fractions);
        Ok(())
    }

    /// The schemes' mesh: the grid's cells ([`mesh_of`]).
    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Output times [s] not yet reached, the next first (the flow lands its steps on them).
    pub fn output_times(&self) -> &[f64] {
        &self.pending
    }

    /// `T*` of `t` [K].
    fn star(&self, t: f64) -> f64 {
        (t - self.heat.t_inner) / (self.heat.t_outer - self.heat.t_inner)
    }

    /// Scheme `k`'s heat content [J].
    fn energy(&self, k: usize) -> f64 {
        crate::metrics::energy(&self.members[k].scheme.samples())
    }

    /// Scheme `k`'s total heat capacity [J/K] (constant: the volumes and masses are kept).
    fn capacity(&self, k: usize) -> f64 {
        compensated_sum(self.members[k].scheme.samples().w.iter().copied())
    }

    /// What every scheme's measures of one step share: the fraction, its facets, its centroid
    /// height.
    fn frame<'a>(&self, f: &'a [f64]) -> Frame<'a> {
        Frame { f, facets: interface_facets(&self.grid, f), zc: centroid(&self.grid, f)[self.up] }
    }

    /// Signed distance along `up` from the centroid height `zc`, nearest periodic image [m].
    fn above(&self, z: f64, zc: f64) -> f64 {
        let l = self.grid.extent()[self.up];
        let d = z - zc;
        if self.grid.bc[self.up].is_wall() {
            d
        } else {
            d - l * (d / l).round()
        }
    }

    fn measure(&self, k: usize, step: usize, time: f64, frame: &Frame) -> HeatRow {
        let (f, facets, zc) = (frame.f, &frame.facets, frame.zc);
        let m = &self.members[k];
        let g = &self.grid;
        let (mut gas, mut bottom, mut top) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        // `f64::min` drops a NaN: a non-finite sample makes both bounds NaN below
        let (mut t_min, mut t_max, mut finite) = (f64::INFINITY, f64::NEG_INFINITY, true);
        let (mut wrong, mut mixed) = (f64::NAN, f64::NAN);
        let mut add = |w: f64, t: f64, z: f64| {
            gas[0] += w * t;
            gas[1] += w;
            let half = if self.above(z, zc) < 0.0 { &mut bottom } else { &mut top };
            half[0] += w * t;
            half[1] += w;
        };
        let p = m.scheme.samples();
        match m.scheme.phase_fractions() {
            // each cell's gas by its gas volume
            Some(fraction) => {
                let height = [p.x, p.y, p.z][self.up];
                for ((&t, &x), &z) in p.t.iter().zip(fraction).zip(height) {
                    if x > 0.0 {
                        add(x, t, z);
                    }
                    t_min = t_min.min(t);
                    t_max = t_max.max(t);
                    finite &= t.is_finite();
                }
            }
            None => {
                let (mut nw, mut nm) = (0usize, 0usize);
                for i in 0..p.len() {
                    let t = p.t[i];
                    t_min = t_min.min(t);
                    t_max = t_max.max(t);
                    finite &= t.is_finite();
                    let x = f[cell_at(g, [p.x[i], p.y[i], p.z[i]])];
                    let is_gas = p.phase[i] == 0;
                    if is_gas {
                        add(p.w[i], t, p.z[i]);
                    }
                    if (is_gas && x < 1e-6) || (!is_gas && x > 1.0 - 1e-6) {
                        nw += 1;
                    }
                    if (is_gas && x < 0.5) || (!is_gas && x > 0.5) {
                        nm += 1;
                    }
                }
                wrong = nw as f64 / m.gas0.max(1.0);
                mixed = nm as f64 / m.gas0.max(1.0);
            }
        }
        if !finite {
            (t_min, t_max) = (f64::NAN, f64::NAN);
        }
        let cells = cell_temperatures(g, m.scheme.as_ref(), true);
        let (mut ia, mut iw, mut imin) = (0.0, 0.0, f64::INFINITY);
        for fc in facets {
            // a cut cell without a gas particle has no gas-side temperature: left out
            let t = self.star(cells[fc.cell]);
            if t.is_finite() {
                ia += fc.area * t;
                iw += fc.area;
                imin = imin.min(t);
            }
        }
        let e = self.energy(k);
        let mean = |a: [f64; 2]| if a[1] > 0.0 { self.star(a[0] / a[1]) } else { f64::NAN };
        HeatRow {
            step,
            time,
            t_star: time * self.heat.speed / self.heat.length,
            gas: mean(gas),
            bottom: mean(bottom),
            top: mean(top),
            interface: if iw > 0.0 { ia / iw } else { f64::NAN },
            interface_min: if imin.is_finite() { imin } else { f64::NAN },
            t_min,
            t_max,
            energy_drift: if m.excess0 != 0.0 { (e - m.e0) / m.excess0 } else { f64::NAN },
            phase_wrong: wrong,
            phase_mixed: mixed,
        }
    }

    /// Carry every scheme through the flow's step `flow` ([`schemes::flow::two_phase::step`]:
    /// its face velocities and its [`schemes::mesh::PhaseStep`]); `step` and `time` [s] are the
    /// flow's after it.
    pub fn step(&mut self, step: usize, time: f64, flow: &Flow) -> Result<()> {
        let phase = flow.phase.as_deref().ok_or_else(|| anyhow!("the hot bubble's flow step carries no phase step"))?;
        let (f_end, dt) = (phase.after.as_slice(), phase.dt);
        let frame = self.frame(f_end);
        for k in 0..self.members.len() {
            if self.members[k].diverged.is_some() {
                continue;
            }
            let clock = Instant::now();
            let m = &mut self.members[k];
            let s = &mut m.scheme;
            let limit = s.stable_dt(flow);
            let n = if limit.is_finite() && limit > 0.0 { (dt / limit).ceil().max(1.0) as usize } else { 1 };
            let mut inner = 1;
            let done = (0..n).try_for_each(|_| {
                s.advance(flow, dt / n as f64)?;
                inner = inner.max(s.diffusion_substeps().unwrap_or(1));
                Ok::<(), schemes::SchemeError>(())
            });
            m.substeps_max = m.substeps_max.max(n * inner);
            let done = done.map_err(|e| e.to_string());
            m.wall += clock.elapsed().as_secs_f64();
            match done {
                Ok(()) => {
                    let row = self.measure(k, step, time, &frame);
                    let m = &mut self.members[k];
                    let range = m.bounds.1 - m.bounds.0;
                    let far = !(row.t_min.is_finite() && row.t_max.is_finite())
                        || row.t_max - m.bounds.1 > 1e3 * range
                        || m.bounds.0 - row.t_min > 1e3 * range;
                    m.rows.push(row);
                    if far {
                        m.diverged = Some((step, row.t_star, format!("T in [{:e}, {:e}] K", row.t_min, row.t_max)));
                    }
                }
                Err(e) => {
                    let t_star = time * self.heat.speed / self.heat.length;
                    self.members[k].diverged = Some((step, t_star, e));
                }
            }
        }
        self.output_if_due(time, f_end, &frame.facets)
    }

    fn output_if_due(&mut self, time: f64, f: &[f64], facets: &[Facet3]) -> Result<()> {
        let Some(&next) = self.pending.first() else { return Ok(()) };
        if time < next * (1.0 - 1e-9) - 1e-15 {
            return Ok(());
        }
        self.pending.remove(0);
        let t_star = time * self.heat.speed / self.heat.length;
        let g = &self.grid;
        let [nx, ny, nz] = g.n;
        let (j0, j1) = if ny % 2 == 0 { (ny / 2 - 1, ny / 2) } else { (ny / 2, ny / 2) };
        self.fractions.push((time, f.to_vec()));
        let index = self.fractions.len() - 1;
        let mut vtk_cells: Vec<(String, Vec<f64>)> = Vec::new();
        for m in &mut self.members {
            let cells = cell_temperatures(g, m.scheme.as_ref(), false);
            let surface = cell_temperatures(g, m.scheme.as_ref(), true);
            // the two rows of cells beside the plane; one without a particle gives way to the other
            let section = Array2::from_shape_fn((nx, nz), |(i, k)| {
                let (a, b) = (cells[g.idx(i, j0, k)], cells[g.idx(i, j1, k)]);
                match (a.is_finite(), b.is_finite()) {
                    (true, true) => 0.5 * (a + b),
                    (true, false) => a,
                    _ => b,
                }
            });
            let fac = facets
                .iter()
                .filter(|fc| surface[fc.cell].is_finite())
                .map(|fc| (g.centre(g.cell(fc.cell)), surface[fc.cell]))
                .collect();
            m.snapshots.push(Snapshot { t_star, section, facets: fac });
            if let (Some(files), true) = (self.vtk.as_mut(), m.particles) {
                let p = m.scheme.samples();
                let xyz: Vec<f64> = (0..p.len()).flat_map(|i| [p.x[i], p.y[i], p.z[i]]).collect();
                let body = vtk::poly_points(
                    &xyz,
                    &[("TIME", time), ("T_STAR_TIME", t_star)],
                    &[
                        vtk::Array { name: "T", components: 1, values: vtk::Values::F64(p.t) },
                        vtk::Array { name: "phase", components: 1, values: vtk::Values::U8(p.phase) },
                    ],
                );
                files.push((format!("particles_{}_{index}.vtp", m.label), body));
            }
            vtk_cells.push((format!("T_{}", m.label), cells));
        }
        if let Some(files) = self.vtk.as_mut() {
            let mut arrays = vec![vtk::Array { name: "f", components: 1, values: vtk::Values::F64(f) }];
            arrays.extend(vtk_cells.iter().map(|(n, v)| vtk::Array {
                name: n,
                components: 1,
                values: vtk::Values::F64(v),
            }));
            let body = vtk::image_data(g.n, [g.h; 3], &[("TIME", time), ("T_STAR_TIME", t_star)], &arrays);
            files.push((format!("mesh_{index}.vti"), body));
        }
        Ok(())
    }

    /// The metrics of every scheme (`METRIC[@T]`), by label in the order of `heat.run`.
    pub fn metrics(&self, steps: usize) -> Vec<(String, BTreeMap<String, f64>)> {
        let mut all = Vec::new();
        for m in &self.members {
            let mut out = BTreeMap::new();
            for &ts in &self.heat.outputs {
                // the row at the output (the flow lands a step on it); missing if it diverged before
                let row = m.rows.iter().find(|r| (r.t_star - ts).abs() <= 1e-9 * ts.max(1.0));
                let v = |g: fn(&HeatRow) -> f64| row.map_or(f64::NAN, g);
                out.insert(format!("gas_t_star@{ts}"), v(|r| r.gas));
                out.insert(format!("bottom_t_star@{ts}"), v(|r| r.bottom));
                out.insert(format!("top_t_star@{ts}"), v(|r| r.top));
                out.insert(format!("interface_t_star@{ts}"), v(|r| r.interface));
                out.insert(format!("interface_min_t_star@{ts}"), v(|r| r.interface_min));
            }
            let cool = m.rows.iter().find(|r| r.interface_min > self.heat.cool).map_or(f64::NAN, |r| r.t_star);
            out.insert("cool_t_star".into(), cool);
            let exc = m
                .rows
                .iter()
                .map(|r| (m.bounds.0 - r.t_min).max(r.t_max - m.bounds.1).max(0.0))
                .fold(0.0, |a: f64, b| if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) });
            out.insert("excursion_max".into(), exc);
            let drift =
                m.rows
                    .iter()
                    .map(|r| r.energy_drift.abs())
                    .fold(0.0, |a: f64, b| if b.is_nan() { f64::NAN } else { a.max(b) });
            out.insert("energy_drift_max".into(), drift);
            if m.particles {
                out.insert("phase_wrong_max".into(), m.rows.iter().map(|r| r.phase_wrong).fold(0.0, f64::max));
                out.insert("phase_mixed_max".into(), m.rows.iter().map(|r| r.phase_mixed).fold(0.0, f64::max));
            }
            out.insert("diverged_t_star".into(), m.diverged.as_ref().map_or(f64::NAN, |d| d.1));
            out.insert("wall_s".into(), m.wall);
            out.insert("seconds_per_step".into(), m.wall / steps.max(1) as f64);
            all.push((m.label.clone(), out));
        }
        all
    }

    /// Write the series, figures and (when kept) VTK files of resolution `n` into `dir`;
    /// `outline` gives the `f = 1/2` contour on the section of a fraction field.
    pub fn write(&self, dir: &Path, n: usize, name: &str, outline: Outline) -> Result<Vec<PathBuf>> {
        let mut files = Vec::new();
        for m in &self.members {
            let mut w = csv::Writer::from_writer(Vec::new());
            w.write_record([
                "step",
                "time_s",
                "t_star",
                "gas_t_star",
                "bottom_t_star",
                "top_t_star",
                "interface_t_star",
                "interface_min_t_star",
                "t_min_K",
                "t_max_K",
                "energy_drift",
                "phase_wrong",
                "phase_mixed",
            ])?;
            for r in &m.rows {
                let e = |v: f64| format!("{v:.8e}");
                w.write_record([
                    r.step.to_string(),
                    e(r.time),
                    e(r.t_star),
                    e(r.gas),
                    e(r.bottom),
                    e(r.top),
                    e(r.interface),
                    e(r.interface_min),
                    e(r.t_min),
                    e(r.t_max),
                    format!("{:.3e}", r.energy_drift),
                    e(r.phase_wrong),
                    e(r.phase_mixed),
                ])?;
            }
            let p = dir.join(format!("heat_{}_{n}.csv", m.label));
            report::write_atomic(&p, &w.into_inner()?)?;
            files.push(p);
        }
        // cooling curves: a scheme that left the bounds by more than 1 % of their range is named, not drawn
        let slack = 0.01;
        let (kept, left): (Vec<&Member>, Vec<&Member>) = self.members.iter().partition(|m| {
            m.diverged.is_none()
                && m.rows.iter().all(|r| r.gas >= -slack && r.gas <= 1.0 + slack && r.interface.is_finite())
        });
        let outside = if left.is_empty() {
            String::new()
        } else {
            format!(
                " ({}: left T* in [0, 1] by over 1 % or diverged, not drawn)",
                left.iter().map(|m| m.label.as_str()).collect::<Vec<_>>().join(", ")
            )
        };
        let curves = |g: fn(&HeatRow) -> f64| series(&kept, "", &|_, r| g(r));
        files.extend(plot::panels_figure(
            dir,
            &format!("fig_cooling_{n}"),
            &format!("{name}: the bubble's cooling, R/h = {n}{outside}"),
            "t* = v t / R [-]",
            vec![
                ("mean T* of the gas [-]".into(), curves(|r| r.gas)),
                ("interface T* (facet-area mean) [-]".into(), curves(|r| r.interface)),
                ("least T* of a cut cell [-]".into(), curves(|r| r.interface_min)),
                ("gas T* of the bottom half (legend \"bottom\") and the top [-]".into(), {
                    let mut s = series(&kept, " bottom", &|_, r| r.bottom);
                    s.extend(series(&kept, " top", &|_, r| r.top));
                    s
                }),
            ],
        )?);
        // bounds and heat on a log scale, every scheme (the diverged ones to their last finite step)
        let lg = |v: f64| if v.is_finite() { v.max(1e-16).log10() } else { f64::NAN };
        let all: Vec<&Member> = self.members.iter().collect();
        let every = |g: &dyn Fn(&Member, &HeatRow) -> f64| series(&all, "", g);
        files.extend(plot::panels_figure(
            dir,
            &format!("fig_bounds_{n}"),
            &format!("{name}: bounds and heat, every scheme, R/h = {n}"),
            "t* = v t / R [-]",
            vec![
                (
                    format!(
                        "log10 of how far T leaves {}-{} K [log10 K] (-16: inside)",
                        self.heat.t_outer.min(self.heat.t_inner),
                        self.heat.t_outer.max(self.heat.t_inner)
                    ),
                    every(&|m, r| lg((m.bounds.0 - r.t_min).max(r.t_max - m.bounds.1))),
                ),
                (
                    "log10 |heat change| / initial excess heat [-] (-16: none)".into(),
                    every(&|_, r| lg(r.energy_drift.abs())),
                ),
            ],
        )?);
        let particles: Vec<&Member> = self.members.iter().filter(|m| m.particles).collect();
        if !particles.is_empty() {
            let s = |g: fn(&HeatRow) -> f64| series(&particles, "", &|_, r| g(r));
            files.extend(plot::panels_figure(
                dir,
                &format!("fig_phase_{n}"),
                &format!("{name}: particles whose phase disagrees with the VOF, R/h = {n}"),
                "t* = v t / R [-]",
                vec![
                    ("in a cell wholly of the other fluid, per gas particle [-]".into(), s(|r| r.phase_wrong)),
                    ("where f on the other side of 1/2, per gas particle [-]".into(), s(|r| r.phase_mixed)),
                ],
            )?);
        }
        let g = &self.grid;
        let ext = g.extent();
        let range = (self.heat.t_inner.min(self.heat.t_outer), self.heat.t_inner.max(self.heat.t_outer));
        for (k, (_, fr)) in self.fractions.iter().enumerate() {
            let t_star = self.members.first().and_then(|m| m.snapshots.get(k)).map_or(f64::NAN, |s| s.t_star);
            let panels: Vec<(String, &Array2<f64>)> = self
                .members
                .iter()
                .filter(|m| m.diverged.as_ref().is_none_or(|d| d.1 > t_star))
                .filter_map(|m| m.snapshots.get(k).map(|s| (m.label.clone(), &s.section)))
                .collect();
            let map_range = plot::fitted_range(panels.iter().flat_map(|(_, f)| f.iter().copied()), range);
            files.extend(plot::maps_figure(
                dir,
                &format!("fig_midplane_{n}_{k}"),
                &format!("{name}: T on the section y = Ly/2 at t* = {t_star}, R/h = {n} (white: f = 1/2)"),
                panels,
                (ext[0], ext[2]),
                map_range,
                "z [m]",
                outline(fr),
            )?);
            // the surface seen from -y: the cut cells of the near half, coloured by T
            let yc = centroid(g, fr)[1];
            let zc = centroid(g, fr)[2];
            let surf: Vec<plot::PointsPanel> = self
                .members
                .iter()
                .filter(|m| m.diverged.as_ref().is_none_or(|d| d.1 > t_star))
                .filter_map(|m| {
                    m.snapshots.get(k).map(|s| {
                        let mut pts: Vec<([f64; 3], f64)> =
                            s.facets.iter().filter(|(x, _)| x[1] <= yc).copied().collect();
                        // far ones first, so the near ones are drawn over them
                        pts.sort_by(|a, b| b.0[1].total_cmp(&a.0[1]));
                        (m.label.clone(), pts.into_iter().map(|(x, t)| (x[0], x[2], t)).collect())
                    })
                })
                .collect();
            let surf_range = plot::fitted_range(surf.iter().flat_map(|(_, pts)| pts.iter().map(|p| p.2)), range);
            let w = 1.6 * self.heat.length.max(g.h) * 2.0;
            let cx = centroid(g, fr)[0];
            files.extend(plot::points_figure(
                dir,
                &format!("fig_surface_{n}_{k}"),
                &format!("{name}: T of the cut cells, near half seen from -y, t* = {t_star}, R/h = {n}"),
                surf,
                ((cx - w, cx + w), (zc - w, zc + w)),
                surf_range,
                "z [m]",
            )?);
        }
        if let Some(v) = &self.vtk {
            let sub = dir.join(format!("vtk_{n}"));
            std::fs::create_dir_all(&sub)?;
            let mut entries = Vec::new();
            for (file, body) in v {
                let p = sub.join(file);
                report::write_atomic(&p, body.as_bytes())?;
                files.push(p);
                if let Some(k) = file
                    .strip_prefix("mesh_")
                    .and_then(|r| r.strip_suffix(".vti"))
                    .and_then(|k| k.parse::<usize>().ok())
                {
                    entries.push((self.fractions[k].0, 0usize, file.clone()));
                }
            }
            let p = sub.join("mesh.pvd");
            report::write_atomic(&p, vtk::collection(&entries).as_bytes())?;
            files.push(p);
        }
        Ok(files)
    }
}

/// `[heat]` of the hot bubble's file, for the case-file reference ([`crate::cases::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable {
        table: "[heat]",
        kinds: "hot-bubble",
        fields: crate::cases::keys::fields::<HeatTable>(),
        keys: HEAT_KEYS,
    }
}

// src/hot_bubble.rs: HeatTable (the [heat] table of a kind = "hot-bubble" flow benchmark file); deny_unknown_fields, no renames, no flatten.
// No nested Deserialize struct. Map with no fixed field list:
//   schemes: BTreeMap<String, toml::Table>, [heat.schemes.LABEL] tables of free keys: "scheme" (registry name,
//     required) plus that scheme's parameters (number, boolean or string); the finite volumes
//     upwind, quick, bquick, vanleer take their form = "vof" (the default here) and no other.
// The densities are the flow's rho_inner / rho_outer.
const HEAT_KEYS: &[Key] = &[
    Key { name: "t_inner", unit: "K", default: "required", meaning: "initial temperature of the bubble (fluid 1); must be finite, positive and differ from t_outer" },
    Key { name: "t_outer", unit: "K", default: "required", meaning: "initial temperature of the liquid; must be finite, positive and differ from t_inner" },
    Key { name: "k_inner", unit: "W/(m K)", default: "required", meaning: "conductivity of the bubble's gas; must be finite and >= 0" },
    Key { name: "c_inner", unit: "J/(kg K)", default: "required", meaning: "specific heat of the bubble's gas; must be finite and positive" },
    Key { name: "k_outer", unit: "W/(m K)", default: "required", meaning: "conductivity of the liquid; must be finite and >= 0" },
    Key { name: "c_outer", unit: "J/(kg K)", default: "required", meaning: "specific heat of the liquid; must be finite and positive" },
    Key { name: "speed", unit: "m/s", default: "required", meaning: "velocity scale of t* = speed t / length; must be finite and positive" },
    Key { name: "length", unit: "m", default: "required", meaning: "length scale of t* = speed t / length; must be finite and positive" },
    Key { name: "outputs", unit: "-", default: "required", meaning: "output times in t*, for sections, facets, VTK and metrics @t*; finite, >= 0, strictly increasing, and not after flow.t_end" },
    Key { name: "cool", unit: "-", default: "required", meaning: "T* that every interface facet must exceed for the interface to count as uniformly cool; must lie in (0, 1)" },
    Key { name: "particles_per_cell", unit: "-", default: "required", meaning: "particles per cell of the particle schemes; must be at least 1" },
    Key { name: "run", unit: "", default: "required", meaning: "scheme labels to run, in order; non-empty, no . or @ in a label, each with a [heat.schemes.LABEL] table" },
    Key { name: "schemes", unit: "", default: "required", meaning: "the [heat.schemes.LABEL] tables: scheme names a scheme of the registry (a finite volume takes its form = \"vof\" here, the default, and no other parameter), plus its parameters" },
];

#[cfg(test)]
mod tests {
    use super::*;
    use schemes::flow::two_phase::curvature::CurvatureCells;
    use schemes::flow::two_phase::shapes::ball_fraction;
    use schemes::flow::two_phase::solver::{Fluid, TwoPhase, TwoPhaseParams};
    use schemes::flow::two_phase::step::scheme_step;
    use schemes::flow::two_phase::Boundary;
    use schemes::mesh::PhaseStep;

    /// The `[heat]` table of the committed case.
    fn committed() -> HeatTable {
        let p = crate::case::studies_dir().join("bubble.toml");
        let t: toml::Table = std::fs::read_to_string(&p).unwrap().parse().unwrap();
        t["heat"].clone().try_into().unwrap()
    }

    /// Six steps of a small hot bubble (R = 4 cells, box 4R x 4R x 8R) with every scheme of the
    /// committed case: the particle schemes keep the heat to round-off, the finite volumes to
    /// the projection's tolerance; upwind, van Leer and the particles stay inside [300, 500] K,
    /// BQUICK within 1e-4 K of them (its unresolved cells, schemes/src/finite_volume/two_phase.rs),
    /// and QUICK, which claims no bound, leaves them; the
    /// particles start with the gas at T* = 0 and every particle in a cell of its own phase or
    /// a cut cell. Measured: |heat change| 0 (particles) and 2.7e-10 (finite volumes) of the
    /// bubble's excess heat.
    #[test]
    fn a_small_hot_bubble_keeps_heat_and_bounds_in_every_scheme() {
        let heat = committed();
        let r = heat.length;
        let h = r / 4.0;
        let g = Grid::new([16, 16, 32], h, [Boundary::Periodic; 3]).unwrap();
        let centre = [8.0 * h, 8.0 * h, 8.0 * h];
        let params = TwoPhaseParams {
            inner: Fluid { rho: 1.0, mu: 0.001 },
            outer: Fluid { rho: 875.5, mu: 0.118 },
            sigma: 0.0322,
            gravity: [0.0, 0.0, -9.81],
            cfl: 0.3,
            dt_max: 0.002,
            divergence_tol: 1e-10,
            viscous_tol: 1e-8,
            curvature_cells: CurvatureCells::Neighbours,
            capillary_factor: 1.0,
            phase: Default::default(),
        };
        let f = ball_fraction(&g, centre, r, true);
        let mut solver = TwoPhase::new(&g, params, f).unwrap();
        let mut l = Lockstep::new(&heat, &g, solver.fraction(), (centre, r), (1.0, 875.5), true, "test").unwrap();
        for m in l.members.iter().filter(|m| m.particles) {
            let r0 = m.rows[0];
            assert!(r0.gas.abs() < 1e-12 && r0.phase_wrong == 0.0, "{}: {r0:?}", m.label);
        }
        for _ in 0..6 {
            let (f0, u0) = (solver.fraction().to_vec(), solver.velocity().clone());
            let mut sweeps = Vec::new();
            let dt = solver.stable_dt();
            solver.step_recording(dt, Some(&mut sweeps)).unwrap();
            let phase = PhaseStep { before: f0, after: solver.fraction().to_vec(), sweeps, dt };
            l.step(solver.steps(), solver.time(), &scheme_step(&g, l.mesh(), &u0, phase, solver.time())).unwrap();
        }
        let metrics = l.metrics(6);
        for (m, (label, metrics)) in l.members.iter().zip(&metrics) {
            assert_eq!(&m.label, label);
            let particles = m.particles;
            let drift = metrics["energy_drift_max"];
            let exc = metrics["excursion_max"];
            eprintln!("{}: heat change {drift:e}, excursion {exc:e} K", m.label);
            assert!(m.diverged.is_none() && m.rows.len() == 7, "{}: {:?}", m.label, m.diverged);
            assert!(drift < if particles { 1e-13 } else { 1e-9 }, "{}: heat change {drift:e}", m.label);
            // claims: the particles, upwind and van Leer (TVD under its stable step) stay inside
            // the initial range to round-off (1e-12 K, about 9 ulps of 500 K; measured 5.7e-14 K
            // for both finite volumes); BQUICK within 1e-4 K; QUICK claims no bound and leaves
            // the range (measured 349 K), which shows the check can tell them apart
            match m.label.as_str() {
                "quick" => assert!(exc > 1.0, "quick: {exc:e} K outside: QUICK is unbounded here"),
                "bquick" => assert!(exc <= 1e-4, "bquick: {exc:e} K outside"),
                _ => assert!(exc <= 1e-12, "{}: {exc:e} K outside", m.label),
            }
        }
        // the files: a series per scheme, the figures, and VTK of the output at t* = 0 (the
        // mesh with f and every scheme's T, each particle scheme's particles)
        let d = tempfile::tempdir().unwrap();
        let files = l.write(d.path(), 4, "test", &|_| Vec::new()).unwrap();
        let names: Vec<String> =
            files.iter().map(|p| p.strip_prefix(d.path()).unwrap().display().to_string()).collect();
        for want in [
            "heat_elpmp_4.csv",
            "heat_bquick_4.csv",
            "fig_cooling_4.png",
            "fig_bounds_4.png",
            "fig_midplane_4_0.png",
            "vtk_4/mesh_0.vti",
            "vtk_4/particles_sph_0.vtp",
            "vtk_4/mesh.pvd",
        ] {
            assert!(names.iter().any(|n| n == want), "{want} not in {names:?}");
        }
        let vti = std::fs::read_to_string(d.path().join("vtk_4/mesh_0.vti")).unwrap();
        assert!(
            vti.contains("Name=\"f\"") && vti.contains("Name=\"T_bquick\"") && vti.contains("Name=\"T_elpmp\""),
            "{}",
            &vti[..400]
        );
        let csv = std::fs::read_to_string(d.path().join("heat_upwind_4.csv")).unwrap();
        assert_eq!(csv.lines().count(), 8, "a header and a row per step");
    }

    /// Metric names: a metric of [`METRICS`], `@` an output time where it is taken at one.
    #[test]
    fn metric_names_name_a_metric_and_an_output() {
        let h = committed();
        assert!(metric_doc(&h, "gas_t_star@2.4").is_some_and(|d| d.ends_with("at t* = 2.4")));
        assert!(metric_doc(&h, "excursion_max").is_some());
        assert!(metric_doc(&h, "gas_t_star@2.5").is_none(), "not an output time");
        assert!(metric_doc(&h, "gas_t_star@soon").is_none());
        assert!(metric_doc(&h, "nosuch").is_none());
        assert!(metric_doc(&h, "elpmp.excursion_max").is_none(), "a scheme is a row of the summary, not a prefix");
    }
}
