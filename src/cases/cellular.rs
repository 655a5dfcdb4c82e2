//! # Particle consistency in a steady cellular (straining) flow
//!
//! Ours; it tests the residual-velocity closure (paper Eq. 4, docs/paper-notes.md §14). A periodic square
//! `L x L` (Nz = 3 cells) holds the cellular flow of stream function
//! `psi = (U L / 2 pi) sin(2 pi x / L) sin(2 pi y / L)`, four counter-rotating cells whose
//! hyperbolic points stretch the particle arrangement: followed with the interpolated velocity
//! alone, particles clump along the separatrices and leave voids, and their SPH density drifts
//! from the Eulerian one. The face velocities are differences of `psi` at cell corners, so
//! they are discretely divergence-free.
//!
//! The scalar is passive (k = 0): `T = t_high` inside a disk (`blob` = centre x, y and radius)
//! that the flow winds around a cell centre, `t_low` outside, so boundedness is tested against a
//! discontinuous field. Reference: `T(x, t) = T(X(0), 0)` with `X` traced back
//! along the exact flow by RK4 (at output times only).
//!
//! ## Invariants the study checks
//! - consistency error `|rho_SPH / rho_Euler - 1|` (mean, max) against time, with and without the
//!   closure;
//! - energy constant to round-off and no sample outside `[t_low, t_high]` at every step.

use super::parse::{self, Parsed};
use super::{FlowKind, GivenFlow, Loaded, Reference};
use crate::cases::keys::{Key, KeyTable};
use anyhow::{bail, Result};
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Problem};
use serde::Deserialize;
use std::f64::consts::PI;
use std::path::Path;
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    /// Box side [m].
    length: f64,
    cells_z: usize,
    /// Peak speed [m/s].
    speed: f64,
    /// [K] outside the blob
    t_low: f64,
    /// [K] inside the blob
    t_high: f64,
    /// Blob centre [m] and radius [m].
    blob: [f64; 3],
    fluid: String,
}

pub struct Cellular {
    l: f64,
    nz: usize,
    u: f64,
    t_low: f64,
    t_high: f64,
    blob: [f64; 3],
    fluid: Material,
}

pub fn load(path: &Path, text: &str) -> Result<Loaded> {
    let (Parsed { setup: s, materials }, common) = parse::parse::<Setup>(path, text)?;
    let file = path.display();
    for (key, v) in [("length", s.length), ("speed", s.speed)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{file}: key `setup.{key}` = {v}: must be positive");
        }
    }
    if !(s.t_low.is_finite() && s.t_high.is_finite() && s.t_high > s.t_low) {
        bail!("{file}: keys `setup.t_low`, `setup.t_high` must be finite with t_high > t_low");
    }
    if s.cells_z == 0 {
        bail!("{file}: key `setup.cells_z` must be at least 1");
    }
    let fluid = materials.get(&s.fluid).cloned().ok_or_else(|| {
        anyhow::anyhow!("{file}: key `setup.fluid` = `{}` has no `[materials.{}]` table", s.fluid, s.fluid)
    })?;
    if !(s.blob.iter().all(|v| v.is_finite()) && s.blob[2] > 0.0 && s.blob[2] < 0.5 * s.length) {
        bail!(
            "{file}: key `setup.blob` = {:?}: entries must be finite and the radius (third entry) lie in (0, L/2)",
            s.blob
        );
    }
    Ok((
        common,
        Box::new(Cellular {
            l: s.length,
            nz: s.cells_z,
            u: s.speed,
            t_low: s.t_low,
            t_high: s.t_high,
            blob: s.blob,
            fluid,
        }),
    ))
}

impl Cellular {
    fn psi(&self, x: f64, y: f64) -> f64 {
        let k = 2.0 * PI / self.l;
        self.u / k * (k * x).sin() * (k * y).sin()
    }

    fn velocity(&self, x: f64, y: f64) -> [f64; 2] {
        let k = 2.0 * PI / self.l;
        [self.u * (k * x).sin() * (k * y).cos(), -self.u * (k * x).cos() * (k * y).sin()]
    }

    fn initial(&self, x: f64, y: f64) -> f64 {
        blob(self.blob, self.l, x, y, self.t_low, self.t_high)
    }

    /// Trace back along the exact flow for time `t` (RK4, 400 substeps per unit `L/U`).
    fn origin(&self, x: f64, y: f64, t: f64) -> [f64; 2] {
        let n = ((t.abs() * self.u / self.l) * 400.0).ceil().max(1.0) as usize;
        let h = -t / n as f64;
        let mut p = [x, y];
        for _ in 0..n {
            let k1 = self.velocity(p[0], p[1]);
            let k2 = self.velocity(p[0] + 0.5 * h * k1[0], p[1] + 0.5 * h * k1[1]);
            let k3 = self.velocity(p[0] + 0.5 * h * k2[0], p[1] + 0.5 * h * k2[1]);
            let k4 = self.velocity(p[0] + h * k3[0], p[1] + h * k3[1]);
            p[0] += h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
            p[1] += h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
        }
        p
    }
}

/// `hi` inside the (periodic) disk `b = [x, y, r]`, `lo` outside.
fn blob(b: [f64; 3], l: f64, x: f64, y: f64, lo: f64, hi: f64) -> f64 {
    let dx = (x - b[0] + 0.5 * l).rem_euclid(l) - 0.5 * l;
    let dy = (y - b[1] + 0.5 * l).rem_euclid(l) - 0.5 * l;
    if dx * dx + dy * dy < b[2] * b[2] {
        hi
    } else {
        lo
    }
}

impl super::CaseKind for Cellular {
    fn min_resolution(&self) -> (usize, String) {
        (super::cells_for(1.0, self.l, self.blob[2]), "one cell per blob radius".into())
    }

    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
        let dx = self.l / n as f64;
        let mesh = Mesh::new([n, n, self.nz], [self.l, self.l, self.nz as f64 * dx], [Boundary::Periodic; 3])?;
        let (lo, hi, l, b) = (self.t_low, self.t_high, self.l, self.blob);
        Ok(Problem {
            mesh,
            materials: vec![self.fluid.clone()],
            phase: Arc::new(|_| 0),
            initial_t: Arc::new(move |p| blob(b, l, p[0], p[1], lo, hi)),
            n_pc,
            bounds: (self.t_low, self.t_high),
            vof: None,
        })
    }

    fn flow(&self) -> FlowKind<'_> {
        FlowKind::Given(self)
    }

    fn reference(&self) -> Option<&dyn Reference> {
        Some(self)
    }

    fn advective_speed(&self) -> f64 {
        self.u
    }

    fn delta_t(&self) -> f64 {
        self.t_high - self.t_low
    }

    fn phase_names(&self) -> Vec<String> {
        vec![self.fluid.name.clone()]
    }
}

impl GivenFlow for Cellular {
    fn at(&self, mesh: &Mesh, t: f64, _dt: f64) -> Flow {
        let mut f = Flow::at_rest(mesh);
        f.time = t;
        let (dx, dy) = (mesh.dx(0), mesh.dx(1));
        for ((i, j, _), u) in f.u.indexed_iter_mut() {
            let x = i as f64 * dx;
            *u = (self.psi(x, (j + 1) as f64 * dy) - self.psi(x, j as f64 * dy)) / dy;
        }
        for ((i, j, _), v) in f.v.indexed_iter_mut() {
            let y = j as f64 * dy;
            *v = -(self.psi((i + 1) as f64 * dx, y) - self.psi(i as f64 * dx, y)) / dx;
        }
        f.enforce_periodic_faces();
        f
    }
}

impl Reference for Cellular {
    fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
        if t == 0.0 {
            return Ok(self.initial(p[0], p[1]));
        }
        let o = self.origin(p[0], p[1], t);
        Ok(self.initial(o[0], o[1]))
    }

    fn every_step(&self) -> bool {
        false
    }
}

/// `[setup]` of a `cellular` case file, for the case-file reference ([`super::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable { table: "[setup]", kinds: "cellular", fields: super::keys::fields::<Setup>(), keys: SETUP_KEYS }
}

// src/cases/cellular.rs: Setup ([setup] of a case with case.kind = "cellular"); deny_unknown_fields, no renames, no flatten.
const SETUP_KEYS: &[Key] = &[
    Key { name: "length", unit: "m", default: "required", meaning: "side of the periodic square box L holding four flow cells; must be finite and positive" },
    Key { name: "cells_z", unit: "-", default: "required", meaning: "cells along z (periodic, box depth cells_z dx); must be at least 1" },
    Key { name: "speed", unit: "m/s", default: "required", meaning: "peak speed U of the cellular flow psi = (U L / 2 pi) sin(2 pi x/L) sin(2 pi y/L); must be finite and positive" },
    Key { name: "t_low", unit: "K", default: "required", meaning: "temperature outside the blob; must be finite and below t_high" },
    Key { name: "t_high", unit: "K", default: "required", meaning: "temperature inside the blob; must be finite and above t_low" },
    Key { name: "blob", unit: "m", default: "required", meaning: "blob centre x, y and radius as three numbers; all finite, radius in (0, L/2)" },
    Key { name: "fluid", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the fluid; must exist" },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::CaseKind;

    fn c() -> Cellular {
        Cellular {
            l: 1.0,
            nz: 3,
            u: 1.0,
            t_low: 300.0,
            t_high: 400.0,
            blob: [0.25, 0.4, 0.1],
            fluid: Material { name: "f".into(), rho: 1.0, k: 0.0, c: 1.0 },
        }
    }

    /// Face velocities from corner stream-function differences are divergence-free to round-off,
    /// and periodic faces agree.
    #[test]
    fn flow_is_discretely_divergence_free() {
        let case = c();
        let p = case.problem(32, 1).unwrap();
        let f = case.at(&p.mesh, 0.0, 0.01);
        assert!(f.max_divergence() < 1e-13, "{}", f.max_divergence());
        assert!(f.u.index_axis(ndarray::Axis(0), 0) == f.u.index_axis(ndarray::Axis(0), 32));
    }

    /// Tracing back and forth returns to the start (the reference's tracer is accurate).
    #[test]
    fn tracer_is_reversible() {
        let case = c();
        let o = case.origin(0.3, 0.2, 2.0);
        // forward again: trace back with negative time is the same integrator run forwards
        let back = case.origin(o[0], o[1], -2.0);
        assert!((back[0] - 0.3).abs() < 1e-8 && (back[1] - 0.2).abs() < 1e-8, "{back:?}");
    }
}
