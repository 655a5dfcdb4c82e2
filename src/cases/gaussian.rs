//! # Gaussian advection–diffusion in a periodic tube
//!
//! Wenzel, Kaddoura & Garrick, Sec. 3.2, Figs. 4–5. A 1 m periodic tube (Ny = Nz = 3 cells),
//! rho = c = 1, uniform u0 = 1 m/s in x plus the shear v(x) of Eq. (13) with x_m = L/2, and
//! `T = T0 + A exp(-((x - x0)/(sigma L))^2)`. Two variants: `high` (k = 0.002 W/(m K)) and
//! `zero` (k = 0, ten flow-through times; docs/paper-notes.md §3).
//!
//! ## Reference (docs/paper-notes.md §5)
//! The 1D heat equation with diffusivity `alpha = k/(rho c)` advected at u0, with every periodic
//! image summed (the nearest image alone is 0.33 K off at t = 10 s):
//!
//! ```text
//! T = T0 + A (sigma/s) sum_n exp(-(x - u0 t - x0 - n L)^2 / s^2),   s^2 = sigma^2 + 4 alpha t
//! ```
//!
//! ## Invariants the study checks
//! - energy `sum w T` constant to round-off; no sample outside `[T0, T0 + A]`;
//! - `zero`: L_inf <= 0.5 K (1 % of A) and the scalar variance kept >= 0.99 of the exact one
//!   after ten flow-through times (the dissipation claim);
//! - `high`: L_inf <= 0.5 K at t = 0.622 s and its observed order.

use super::parse::{self, Parsed};
use super::{FlowKind, GivenFlow, Loaded, Reference};
use crate::cases::keys::{Key, KeyTable};
use anyhow::{bail, Result};
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Problem};
use serde::Deserialize;
use std::path::Path;
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    /// Tube length [m].
    length: f64,
    /// Cells across (y and z).
    cells_across: usize,
    /// [m/s]
    u0: f64,
    /// [K]
    t0: f64,
    /// [K]
    amplitude: f64,
    /// Centre at t = 0 [m].
    x0: f64,
    /// Width relative to the length (Eq. 15).
    sigma: f64,
    fluid: String,
    /// Eq. (13) shear in y.
    shear: bool,
}

pub struct Gaussian {
    l: f64,
    n_across: usize,
    u0: f64,
    t0: f64,
    a: f64,
    x0: f64,
    sigma: f64,
    fluid: Material,
    shear: bool,
}

pub fn load(path: &Path, text: &str) -> Result<Loaded> {
    let (Parsed { setup: s, materials }, common) = parse::parse::<Setup>(path, text)?;
    let file = path.display();
    for (key, v) in [("length", s.length), ("sigma", s.sigma), ("amplitude", s.amplitude)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{file}: key `setup.{key}` = {v}: must be positive");
        }
    }
    for (key, v) in [("u0", s.u0), ("t0", s.t0), ("x0", s.x0)] {
        if !v.is_finite() {
            bail!("{file}: key `setup.{key}` = {v}: must be finite");
        }
    }
    if s.cells_across == 0 {
        bail!("{file}: key `setup.cells_across` must be at least 1");
    }
    let fluid = materials.get(&s.fluid).cloned().ok_or_else(|| {
        anyhow::anyhow!("{file}: key `setup.fluid` = `{}` has no `[materials.{}]` table", s.fluid, s.fluid)
    })?;
    Ok((
        common,
        Box::new(Gaussian {
            l: s.length,
            n_across: s.cells_across,
            u0: s.u0,
            t0: s.t0,
            a: s.amplitude,
            x0: s.x0,
            sigma: s.sigma * s.length,
            fluid,
            shear: s.shear,
        }),
    ))
}

impl Gaussian {
    fn solution(&self, x: f64, t: f64) -> f64 {
        let s2 = self.sigma * self.sigma + 4.0 * self.fluid.alpha() * t;
        let s = s2.sqrt();
        // centre offset wrapped into [-L/2, L/2), then the images on both sides
        let xi = (x - self.u0 * t - self.x0 + 0.5 * self.l).rem_euclid(self.l) - 0.5 * self.l;
        let reach = (8.0 * s / self.l).ceil() as i64 + 1;
        let sum: f64 = (-reach..=reach)
            .map(|n| {
                let d = xi - n as f64 * self.l;
                (-d * d / s2).exp()
            })
            .sum();
        self.t0 + self.a * (self.sigma / s) * sum
    }
}

impl super::CaseKind for Gaussian {
    fn min_resolution(&self) -> (usize, String) {
        (super::cells_for(1.0, self.l, self.sigma), "one cell per half-width sigma L of the pulse".into())
    }

    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
        let dx = self.l / n as f64;
        let w = self.n_across as f64 * dx;
        let mesh = Mesh::new([n, self.n_across, self.n_across], [self.l, w, w], [Boundary::Periodic; 3])?;
        let (t0, a, x0, sig, l) = (self.t0, self.a, self.x0, self.sigma, self.l);
        Ok(Problem {
            mesh,
            materials: vec![self.fluid.clone()],
            phase: Arc::new(|_| 0),
            // the profile of Eq. (15), periodic images included so it is smooth across x = 0
            initial_t: Arc::new(move |p| {
                let xi = (p[0] - x0 + 0.5 * l).rem_euclid(l) - 0.5 * l;
                t0 + a * (-1..=1).map(|k| (-(xi - k as f64 * l).powi(2) / (sig * sig)).exp()).sum::<f64>()
            }),
            n_pc,
            bounds: (self.t0.min(self.t0 + self.a), self.t0.max(self.t0 + self.a)),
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
        self.u0.abs()
    }

    fn delta_t(&self) -> f64 {
        self.a.abs()
    }

    fn phase_names(&self) -> Vec<String> {
        vec![self.fluid.name.clone()]
    }
}

impl GivenFlow for Gaussian {
    fn at(&self, mesh: &Mesh, t: f64, dt: f64) -> Flow {
        let (u0, l, dx) = (self.u0, self.l, mesh.dx(0));
        let shear = self.shear;
        Flow::from_fn(mesh, t, move |p| [u0, if shear { (l - p[0]) / l * dx / dt } else { 0.0 }, 0.0])
    }
}

impl Reference for Gaussian {
    fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
        Ok(self.solution(p[0], t))
    }
}

/// `[setup]` of a `gaussian` case file, for the case-file reference ([`super::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable { table: "[setup]", kinds: "gaussian", fields: super::keys::fields::<Setup>(), keys: SETUP_KEYS }
}

// src/cases/gaussian.rs: Setup ([setup] of a case with case.kind = "gaussian"); deny_unknown_fields, no renames, no flatten.
const SETUP_KEYS: &[Key] = &[
    Key {
        name: "length",
        unit: "m",
        default: "required",
        meaning: "periodic tube length along x; must be finite and positive",
    },
    Key {
        name: "cells_across",
        unit: "-",
        default: "required",
        meaning: "cells across the tube in y and z; must be at least 1",
    },
    Key { name: "u0", unit: "m/s", default: "required", meaning: "uniform advection speed along x; must be finite" },
    Key {
        name: "t0",
        unit: "K",
        default: "required",
        meaning: "background temperature T0 of the Gaussian profile; must be finite",
    },
    Key {
        name: "amplitude",
        unit: "K",
        default: "required",
        meaning: "pulse amplitude A above t0; must be finite and positive",
    },
    Key { name: "x0", unit: "m", default: "required", meaning: "pulse centre at t = 0; must be finite" },
    Key {
        name: "sigma",
        unit: "-",
        default: "required",
        meaning: "pulse width relative to the tube length (Eq. 15); must be finite and positive",
    },
    Key {
        name: "fluid",
        unit: "",
        default: "required",
        meaning: "name of the [materials.NAME] table of the fluid; must exist",
    },
    Key {
        name: "shear",
        unit: "",
        default: "required",
        meaning: "whether the Eq. (13) shear v(x) in y is added to the uniform flow",
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::CaseKind;

    fn g(k: f64) -> Gaussian {
        Gaussian {
            l: 1.0,
            n_across: 3,
            u0: 1.0,
            t0: 300.0,
            a: 50.0,
            x0: 0.125,
            sigma: 0.04,
            fluid: Material { name: "f".into(), rho: 1.0, k, c: 1.0 },
            shear: true,
        }
    }

    /// With k = 0 the profile returns after every flow-through time; the initial field equals
    /// the reference at t = 0.
    #[test]
    fn pure_advection_is_periodic() {
        let c = g(0.0);
        let p = c.problem(90, 1).unwrap();
        for x in [0.0, 0.1, 0.125, 0.5, 0.97] {
            assert!((c.solution(x, 10.0) - c.solution(x, 0.0)).abs() < 1e-9);
            assert!(((p.initial_t)([x, 0.0, 0.0]) - c.solution(x, 0.0)).abs() < 1e-12);
        }
    }

    /// docs/paper-notes.md §5: at t = 10 s with k = 0.002 the images matter (the nearest alone is 0.33 K off),
    /// and the summed solution conserves the integral of T - T0.
    #[test]
    fn images_matter_and_the_integral_is_kept() {
        let c = g(0.002);
        let t = 10.0;
        let s = (c.sigma * c.sigma + 4.0 * c.fluid.alpha() * t).sqrt();
        let x = c.x0 + 0.5; // half a period from the centre
        let nearest = c.t0 + c.a * (c.sigma / s) * (-(0.5f64).powi(2) / (s * s)).exp();
        let d = (c.solution(x, t) - nearest).abs();
        assert!(d > 0.3 && d < 0.36, "images add {d} K");
        let n = 20_000;
        let integral =
            |t: f64| (0..n).map(|i| c.solution((i as f64 + 0.5) / n as f64, t) - c.t0).sum::<f64>() / n as f64;
        assert!((integral(0.0) - integral(10.0)).abs() < 1e-9 * integral(0.0));
    }
}
