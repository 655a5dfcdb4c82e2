//! # Temporal mixing layer (paper Sec. 3.4, Figs. 8–9)
//!
//! A periodic-in-x shear layer `U = (dU/2) tanh(2 (y - Ly/2) / delta_w)` between free-slip
//! walls, perturbed by its fundamental and subharmonic modes (Metcalfe et al. 1987, J. Fluid
//! Mech. 184, 207) so that it rolls up into two vortices that then pair. The flow is solved by
//! [`schemes::flow::ns2d::Ns2d`] (MAC grid, energy-conserving advection, RK3, exact projection) at
//! `Re = dU delta_w / nu`, on the same mesh as the scalar, once per resolution: every scheme of
//! the resolution is advanced in lockstep by the same face velocities, the average of the
//! solver's fields at the two ends of the step, so differences between schemes are due to the
//! schemes alone.
//!
//! The scalar is temperature with `Pr = nu / alpha`: `t_bottom` below `y = Ly/2` and `t_top`
//! above, discontinuous. The flow is under-resolved on purpose (paper Sec. 3.4.1): the case
//! measures numerical dissipation and boundedness, not a converged solution, so it has no
//! reference solution and the variance is compared with the initial one.
//!
//! Units: `delta_w` [m] and `dU` [m/s] set the scales; with both 1 the times of the case file
//! are in `delta_w / dU`.
//!
//! ## Invariants the study checks
//! - the face velocities given to the schemes are divergence-free to round-off at every step
//!   (`flow_divergence_max`);
//! - bounded schemes stay inside `[t_top, t_bottom]` at every step; QUICK is measured, not
//!   required to;
//! - every scheme here is conservative: energy constant to round-off;
//! - scalar variance kept, ELPMP against the finite-volume schemes.

use super::parse::{self, Parsed};
use super::{FlowKind, FlowRow, FlowSource, Loaded, Reference, SolvedFlow};
use crate::cases::keys::{Key, KeyTable};
use anyhow::{anyhow, bail, Result};
use schemes::flow::ns2d::Ns2d;
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Problem};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    /// Initial vorticity thickness [m].
    delta_w: f64,
    /// Free-stream velocity difference [m/s].
    delta_u: f64,
    /// `dU delta_w / nu`.
    reynolds: f64,
    /// `nu / alpha`.
    prandtl: f64,
    /// Box length in units of `delta_w`.
    length_x: f64,
    /// Box height over box length.
    aspect: f64,
    cells_z: usize,
    /// Perturbations `[m, eps]`: x wavenumber index in the box and stream-function amplitude
    /// in units of `dU delta_w`.
    modes: Vec<(usize, f64)>,
    /// [K] above y = Ly/2
    t_top: f64,
    /// [K] below y = Ly/2
    t_bottom: f64,
    fluid: String,
}

pub struct MixingLayer {
    delta_w: f64,
    du: f64,
    nu: f64,
    lx: f64,
    aspect: f64,
    nz: usize,
    modes: Vec<(usize, f64)>,
    t_top: f64,
    t_bottom: f64,
    fluid: Material,
}

pub fn load(path: &Path, text: &str) -> Result<Loaded> {
    let (Parsed { setup: s, materials }, common) = parse::parse::<Setup>(path, text)?;
    let file = path.display();
    for (key, v) in [
        ("delta_w", s.delta_w),
        ("delta_u", s.delta_u),
        ("reynolds", s.reynolds),
        ("prandtl", s.prandtl),
        ("length_x", s.length_x),
        ("aspect", s.aspect),
    ] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{file}: key `setup.{key}` = {v}: must be positive");
        }
    }
    if s.cells_z == 0 {
        bail!("{file}: key `setup.cells_z` must be at least 1");
    }
    if !(s.t_top.is_finite() && s.t_bottom.is_finite() && s.t_top != s.t_bottom) {
        bail!("{file}: keys `setup.t_top`, `setup.t_bottom` must be finite and differ");
    }
    for (k, &(m, eps)) in s.modes.iter().enumerate() {
        if m == 0 || !eps.is_finite() {
            bail!(
                "{file}: key `setup.modes`, entry {}: [{m}, {eps}]: the index must be >= 1, the amplitude finite",
                k + 1
            );
        }
    }
    let fluid = materials
        .get(&s.fluid)
        .cloned()
        .ok_or_else(|| anyhow!("{file}: key `setup.fluid` = `{}` has no `[materials.{}]` table", s.fluid, s.fluid))?;
    let nu = s.delta_u * s.delta_w / s.reynolds;
    // the scalar's diffusivity follows from Re and Pr; the material must agree with them
    let alpha = nu / s.prandtl;
    if ((fluid.alpha() - alpha) / alpha).abs() > 1e-9 {
        bail!(
            "{file}: key `materials.{}.k` = {:e}: k / (rho c) = {:e} m^2/s, but Re and Pr of `[setup]` give \
             alpha = nu / Pr = {alpha:e} m^2/s (k = {:e})",
            s.fluid,
            fluid.k,
            fluid.alpha(),
            alpha * fluid.rho * fluid.c
        );
    }
    Ok((
        common,
        Box::new(MixingLayer {
            delta_w: s.delta_w,
            du: s.delta_u,
            nu,
            lx: s.length_x * s.delta_w,
            aspect: s.aspect,
            nz: s.cells_z,
            modes: s.modes,
            t_top: s.t_top,
            t_bottom: s.t_bottom,
            fluid,
        }),
    ))
}

/// The solved flow of one resolution.
struct Solved {
    solver: Ns2d,
    dt: f64,
    /// Solver field at the start of the step.
    start: Flow,
    /// Solver field at the end of the step (scratch).
    end: Flow,
    /// What the schemes get: the average of the two.
    flow: Flow,
    last: FlowRow,
}

/// The diagnostics of `solver` after step `step`: `divergence` after its projections, and the
/// divergence of `given`, the velocities the schemes get.
fn row(solver: &Ns2d, step: usize, divergence: f64, given: &Flow, courant: f64) -> FlowRow {
    FlowRow {
        step,
        time: solver.time(),
        solver_divergence: divergence,
        flow_divergence: given.max_divergence(),
        kinetic_energy: solver.kinetic_energy(),
        momentum_thickness: solver.momentum_thickness(),
        vorticity_thickness: solver.vorticity_thickness(),
        courant,
    }
}

impl FlowSource for Solved {
    fn initial(&self) -> &Flow {
        &self.start
    }

    fn next(&mut self, step: usize) -> Result<&Flow> {
        let t0 = self.solver.time();
        let stats = self
            .solver
            .step(self.dt)
            .map_err(|e| anyhow!("flow solver, step {step} (t = {t0:.6e} s to {:.6e} s): {e}", t0 + self.dt))?;
        self.solver.write_into(&mut self.end);
        let (start, end) = (&self.start, &self.end);
        ndarray::Zip::from(&mut self.flow.u).and(&start.u).and(&end.u).for_each(|f, a, b| *f = 0.5 * (a + b));
        ndarray::Zip::from(&mut self.flow.v).and(&start.v).and(&end.v).for_each(|f, a, b| *f = 0.5 * (a + b));
        self.flow.w.fill(0.0);
        self.flow.time = t0 + 0.5 * self.dt;
        std::mem::swap(&mut self.start, &mut self.end);
        self.last = row(&self.solver, step, stats.max_divergence, &self.flow, stats.courant);
        Ok(&self.flow)
    }

    fn diagnostics(&self) -> Option<FlowRow> {
        Some(self.last)
    }
}

impl super::CaseKind for MixingLayer {
    fn min_resolution(&self) -> (usize, String) {
        (super::cells_for(1.0, self.lx, self.delta_w), "one cell per initial vorticity thickness".into())
    }

    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
        let dx = self.lx / n as f64;
        let ny = (self.aspect * n as f64).round() as usize;
        if ny < 2 || ((ny as f64 * dx) / (self.aspect * self.lx) - 1.0).abs() > 1e-12 {
            bail!("key `setup.aspect` = {}: needs a whole number of square cells in y at Nx = {n}", self.aspect);
        }
        if !ny.is_multiple_of(2) {
            bail!("Nx = {n} gives Ny = {ny}: Ny must be even so that the initial interface lies on cell faces");
        }
        let ly = ny as f64 * dx;
        let mesh = Mesh::new(
            [n, ny, self.nz],
            [self.lx, ly, self.nz as f64 * dx],
            [Boundary::Periodic, Boundary::Wall, Boundary::Periodic],
        )?;
        let (top, bottom, yc) = (self.t_top, self.t_bottom, 0.5 * ly);
        Ok(Problem {
            mesh,
            materials: vec![self.fluid.clone()],
            phase: Arc::new(|_| 0),
            initial_t: Arc::new(move |p| if p[1] < yc { bottom } else { top }),
            n_pc,
            bounds: (top.min(bottom), top.max(bottom)),
            vof: None,
        })
    }

    fn flow(&self) -> FlowKind<'_> {
        FlowKind::Solved(self)
    }

    fn reference(&self) -> Option<&dyn Reference> {
        None
    }

    fn mesh_fields(&self) -> bool {
        true
    }

    fn advective_speed(&self) -> f64 {
        // the free streams move at +-dU/2; the rolled-up vortices stay below dU
        self.du
    }

    fn delta_t(&self) -> f64 {
        (self.t_bottom - self.t_top).abs()
    }

    fn phase_names(&self) -> Vec<String> {
        vec![self.fluid.name.clone()]
    }
}

impl SolvedFlow for MixingLayer {
    fn start(&self, mesh: &Mesh, dt: f64) -> Result<Box<dyn FlowSource>> {
        let mut solver = Ns2d::new(mesh, self.nu)?;
        let div = solver.set_mixing_layer(self.du, self.delta_w, &self.modes)?;
        let start = solver.flow();
        let last = row(&solver, 0, div, &start, 0.0);
        Ok(Box::new(Solved { solver, dt, end: start.clone(), flow: start.clone(), start, last }))
    }
}

/// `[setup]` of a `mixing-layer` case file, for the case-file reference ([`super::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable { table: "[setup]", kinds: "mixing-layer", fields: super::keys::fields::<Setup>(), keys: SETUP_KEYS }
}

// src/cases/mixing_layer.rs: Setup ([setup] of a case with case.kind = "mixing-layer"); deny_unknown_fields, no renames, no flatten.
// modes is Vec<(usize, f64)>: a TOML array of [m, eps] pairs (may be empty).
const SETUP_KEYS: &[Key] = &[
    Key { name: "delta_w", unit: "m", default: "required", meaning: "initial vorticity thickness of the tanh shear layer; must be finite and positive" },
    Key { name: "delta_u", unit: "m/s", default: "required", meaning: "free-stream velocity difference dU; must be finite and positive" },
    Key { name: "reynolds", unit: "-", default: "required", meaning: "Re = dU delta_w / nu of the solved flow; must be finite and positive" },
    Key { name: "prandtl", unit: "-", default: "required", meaning: "Pr = nu / alpha; must be finite and positive, and the fluid's k / (rho c) must equal nu / Pr to 1e-9" },
    Key { name: "length_x", unit: "-", default: "required", meaning: "periodic box length in units of delta_w; must be finite and positive" },
    Key { name: "aspect", unit: "-", default: "required", meaning: "box height over box length; must be finite and positive, giving a whole even number (>= 2) of square cells in y" },
    Key { name: "cells_z", unit: "-", default: "required", meaning: "cells along z (box depth cells_z dx); must be at least 1" },
    Key { name: "modes", unit: "-", default: "required", meaning: "perturbations as [m, eps] pairs: x wavenumber index in the box (>= 1) and stream-function amplitude in units of dU delta_w (finite)" },
    Key { name: "t_top", unit: "K", default: "required", meaning: "initial temperature above y = Ly/2; must be finite and differ from t_bottom" },
    Key { name: "t_bottom", unit: "K", default: "required", meaning: "initial temperature below y = Ly/2; must be finite and differ from t_top" },
    Key { name: "fluid", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the fluid; must exist and agree with reynolds and prandtl" },
];
