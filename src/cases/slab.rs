//! # Multiphase slab conduction
//!
//! Wenzel, Kaddoura & Garrick, Sec. 3.1, Figs. 1–3, after Cleary & Monaghan (1999, Sec. 6).
//! Air (left half) at `t_gas` and water (right half) at `t_liquid` in a box
//! `length_x x length_y x (cells_z dx)`, adiabatic walls in x, periodic in y and z. A shear
//! `v(x) = (2 x_m - x) / (2 x_m) dx/dt` in y (Eq. 13, `x_m` the domain centre) keeps the
//! particles off a steady lattice without changing the solution.
//!
//! ## Reference (ERRATA 8: our reading of "the analytical solution provided in [10]")
//! Two semi-infinite media in contact at `x_i = interface_x`; with effusivity
//! `e = sqrt(k rho c)` the contact temperature is `T_c = (e_g T_g + e_l T_l) / (e_g + e_l)` and
//!
//! ```text
//! x < x_i:  T = T_c + (T_g - T_c) [erf((x_i - x) / (2 sqrt(a_g t))) - erfc((x_i + x) / (2 sqrt(a_g t)))]
//! x >= x_i: T = T_c + (T_l - T_c) [erf((x - x_i) / (2 sqrt(a_l t))) - erfc((2L - x_i - x) / (2 sqrt(a_l t)))]
//! ```
//!
//! The `erfc` terms are the images of the adiabatic walls at `x = 0` and `x = L`; the first is
//! 7.7e-5 K at `x = 0` by t = 637 s, the second is below 1e-300 K here.
//!
//! ## Invariants the study checks
//! - energy `sum M c T` constant to round-off (walls adiabatic, exchanges antisymmetric);
//! - every particle inside `[T_g, T_l]` (the explicit step is a convex combination);
//! - L_inf in % of `|T_l - T_g|`, for the whole domain and for each phase apart (water barely
//!   moves: ERRATA 7).

use crate::case::{self, Case, Parsed};
use anyhow::{bail, Result};
use libm::{erf, erfc};
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Problem};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    /// [m]
    length_x: f64,
    /// [m]
    length_y: f64,
    cells_z: usize,
    /// [m]
    interface_x: f64,
    gas: String,
    liquid: String,
    /// [K]
    t_gas: f64,
    /// [K]
    t_liquid: f64,
    /// Eq. (13) on or off.
    shear: bool,
    /// Finite-element reference (reference/fem_slab.py), relative to the case file's folder.
    #[serde(default)]
    fem_reference: Option<String>,
}

/// FEM temperatures by (Nx, step): particle x [m] and T [K], sorted by x.
type FemTable = BTreeMap<(usize, usize), Vec<(f64, f64)>>;

fn read_fem(path: &Path) -> Result<FemTable> {
    let mut t = FemTable::new();
    for (i, row) in super::reference_rows(path, "python reference/fem_slab.py")?.iter().enumerate() {
        let num = |k| super::reference_number(path, i, row, k);
        t.entry((num(0)? as usize, num(1)? as usize)).or_default().push((num(3)?, num(4)?));
    }
    for v in t.values_mut() {
        v.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    }
    Ok(t)
}

/// The slab case, validated.
pub struct Slab {
    lx: f64,
    ly: f64,
    nz: usize,
    x_i: f64,
    gas: Material,
    liquid: Material,
    t_g: f64,
    t_l: f64,
    shear: bool,
    fem: Option<(PathBuf, FemTable)>,
}

pub fn load(path: &Path, text: &str) -> Result<Case> {
    let (Parsed { setup: s, materials }, common) = case::parse::<Setup>(path, text)?;
    let file = path.display();
    for (key, v) in [("length_x", s.length_x), ("length_y", s.length_y)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{file}: key `setup.{key}` = {v}: must be a positive length [m]");
        }
    }
    if !(s.interface_x > 0.0 && s.interface_x < s.length_x) {
        bail!("{file}: key `setup.interface_x` = {}: must lie inside (0, {}) m", s.interface_x, s.length_x);
    }
    if s.cells_z == 0 {
        bail!("{file}: key `setup.cells_z` must be at least 1");
    }
    for (key, v) in [("t_gas", s.t_gas), ("t_liquid", s.t_liquid)] {
        if !v.is_finite() {
            bail!("{file}: key `setup.{key}` = {v}: must be a finite temperature [K]");
        }
    }
    if s.t_gas == s.t_liquid {
        bail!("{file}: keys `setup.t_gas` and `setup.t_liquid` are equal: errors are in % of their difference");
    }
    let mat = |key: &str, name: &str| -> Result<Material> {
        materials.get(name).cloned().ok_or_else(|| {
            anyhow::anyhow!(
                "{file}: key `setup.{key}` = `{name}` has no `[materials.{name}]` table (materials: {})",
                materials.keys().cloned().collect::<Vec<_>>().join(", ")
            )
        })
    };
    let slab = Slab {
        lx: s.length_x,
        ly: s.length_y,
        nz: s.cells_z,
        x_i: s.interface_x,
        gas: mat("gas", &s.gas)?,
        liquid: mat("liquid", &s.liquid)?,
        t_g: s.t_gas,
        t_l: s.t_liquid,
        shear: s.shear,
        fem: match &s.fem_reference {
            None => None,
            Some(rel) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(rel);
                let table = read_fem(&p).map_err(|e| anyhow::anyhow!("{file}: key `setup.fem_reference`: {e}"))?;
                Some((p, table))
            }
        },
    };
    for m in [&slab.gas, &slab.liquid] {
        if m.k == 0.0 {
            bail!("{file}: material `{}` has k = 0: the slab needs both phases to conduct", m.name);
        }
    }
    Ok(common.into_case(Box::new(slab)))
}

impl Slab {
    fn contact_temperature(&self) -> f64 {
        let e = |m: &Material| (m.k * m.rho * m.c).sqrt();
        let (eg, el) = (e(&self.gas), e(&self.liquid));
        (eg * self.t_g + el * self.t_l) / (eg + el)
    }

    fn solution(&self, x: f64, t: f64, scale: f64) -> f64 {
        if t <= 0.0 {
            return if x < self.x_i { self.t_g } else { self.t_l };
        }
        let tc = self.contact_temperature();
        if x < self.x_i {
            let s = 2.0 * (scale * self.gas.alpha() * t).sqrt();
            tc + (self.t_g - tc) * (erf((self.x_i - x) / s) - erfc((self.x_i + x) / s))
        } else {
            let s = 2.0 * (scale * self.liquid.alpha() * t).sqrt();
            tc + (self.t_l - tc) * (erf((x - self.x_i) / s) - erfc((2.0 * self.lx - self.x_i - x) / s))
        }
    }

    fn mesh(&self, n: usize) -> Result<Mesh> {
        let ny = n as f64 * self.ly / self.lx;
        if (ny - ny.round()).abs() > 1e-9 || ny.round() < 1.0 {
            bail!(
                "resolution Nx = {n}: Ny = Nx length_y/length_x = {ny} must be a whole number of cells \
                 (use a multiple of {})",
                (self.lx / self.ly).round()
            );
        }
        let dx = self.lx / n as f64;
        Ok(Mesh::new(
            [n, ny.round() as usize, self.nz],
            [self.lx, self.ly, self.nz as f64 * dx],
            [Boundary::Wall, Boundary::Periodic, Boundary::Periodic],
        )?)
    }
}

impl super::CaseKind for Slab {
    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
        let mesh = self.mesh(n)?;
        let x_i = self.x_i;
        let (tg, tl) = (self.t_g, self.t_l);
        Ok(Problem {
            mesh,
            materials: vec![self.gas.clone(), self.liquid.clone()],
            phase: Arc::new(move |p| usize::from(p[0] >= x_i)),
            initial_t: Arc::new(move |p| if p[0] < x_i { tg } else { tl }),
            n_pc,
            bounds: (tg.min(tl), tg.max(tl)),
        })
    }

    fn flow(&self, mesh: &Mesh, t: f64, dt: f64) -> Flow {
        if !self.shear {
            return Flow::at_rest(mesh);
        }
        let x_m = 0.5 * self.lx;
        let dx = mesh.dx(0);
        Flow::from_fn(mesh, t, |p| [0.0, (2.0 * x_m - p[0]) / (2.0 * x_m) * dx / dt, 0.0])
    }

    fn exact(&self, p: [f64; 3], t: f64) -> f64 {
        self.solution(p[0], t, 1.0)
    }

    fn exact_scaled(&self, p: [f64; 3], t: f64, scale: f64) -> Option<f64> {
        Some(self.solution(p[0], t, scale))
    }

    fn second_reference_name(&self) -> Option<&str> {
        self.fem.as_ref().map(|_| "fem")
    }

    fn check_second_reference(&self, n: usize, steps: &[usize]) -> Result<()> {
        if let Some((p, t)) = &self.fem {
            if let Some(s) = steps.iter().find(|s| !t.contains_key(&(n, **s))) {
                let have: Vec<usize> =
                    t.keys().map(|k| k.0).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
                bail!(
                    "{} has no Nx = {n} at step {s} (it holds Nx = {have:?}); regenerate it for these resolutions \
                     with `python reference/fem_slab.py` (reference/README.md) or remove `setup.fem_reference`",
                    p.display()
                );
            }
        }
        Ok(())
    }

    fn second_reference(&self, n: usize, step: usize, x: &[f64]) -> Result<Option<Vec<f64>>> {
        let Some((p, t)) = &self.fem else {
            return Ok(None);
        };
        if step == 0 {
            return Ok(None);
        }
        let rows =
            t.get(&(n, step)).ok_or_else(|| anyhow::anyhow!("{} has no Nx = {n} at step {step}", p.display()))?;
        x.iter()
            .map(|&xi| {
                let k = rows.partition_point(|r| r.0 < xi);
                let best = [k.saturating_sub(1), k.min(rows.len() - 1)]
                    .into_iter()
                    .min_by(|&a, &b| (rows[a].0 - xi).abs().partial_cmp(&(rows[b].0 - xi).abs()).unwrap())
                    .unwrap();
                if (rows[best].0 - xi).abs() > 1e-9 {
                    bail!(
                        "{}: no FEM value at x = {xi} m (Nx = {n}): the reference is at the particles' initial x",
                        p.display()
                    );
                }
                Ok(rows[best].1)
            })
            .collect::<Result<Vec<f64>>>()
            .map(Some)
    }

    fn delta_t(&self) -> f64 {
        (self.t_l - self.t_g).abs()
    }

    fn phase_names(&self) -> Vec<String> {
        vec![self.gas.name.clone(), self.liquid.name.clone()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slab() -> Slab {
        Slab {
            lx: 1.5,
            ly: 0.5,
            nz: 3,
            x_i: 0.75,
            gas: Material { name: "air".into(), rho: 1.275, k: 0.02587, c: 718.0 },
            liquid: Material { name: "water".into(), rho: 1000.0, k: 0.598, c: 4181.3 },
            t_g: 300.0,
            t_l: 301.0,
            shear: true,
            fem: None,
        }
    }

    /// ERRATA 7: the contact temperature is 300.99693 K.
    #[test]
    fn contact_temperature() {
        assert!((slab().contact_temperature() - 300.99693).abs() < 5e-6);
    }

    /// The reference is continuous at the interface, has zero gradient at the wall x = 0
    /// and continuous heat flux k dT/dx across the interface.
    #[test]
    fn reference_satisfies_interface_and_wall_conditions() {
        let s = slab();
        let t = 637.0;
        let e = 1e-7;
        let l = s.solution(s.x_i - 1e-12, t, 1.0);
        let r = s.solution(s.x_i + 1e-12, t, 1.0);
        assert!((l - r).abs() < 1e-9);
        let g0 = (s.solution(e, t, 1.0) - s.solution(0.0, t, 1.0)) / e;
        assert!(g0.abs() < 1e-8, "wall gradient {g0}");
        let gl = (s.solution(s.x_i - 1e-9, t, 1.0) - s.solution(s.x_i - 1e-9 - e, t, 1.0)) / e;
        let gr = (s.solution(s.x_i + 1e-9 + e, t, 1.0) - s.solution(s.x_i + 1e-9, t, 1.0)) / e;
        let (fl, fr) = (s.gas.k * gl, s.liquid.k * gr);
        assert!((fl - fr).abs() < 1e-4 * fl.abs(), "flux {fl} vs {fr}");
        // the wall image matters only at late times: (T_g - T_c) erfc(x_i / (2 sqrt(a_g t)))
        // = 7.7e-5 K at x = 0, t = 637 s (ERRATA 8 quotes 1.5e-4 K, twice this)
        let tc = s.contact_temperature();
        let no_image = tc + (s.t_g - tc) * erf(s.x_i / (2.0 * (s.gas.alpha() * t).sqrt()));
        let d = (s.solution(0.0, t, 1.0) - no_image).abs();
        assert!(d > 7.6e-5 && d < 7.8e-5, "image term {d}");
    }

    #[test]
    fn resolution_must_give_whole_ny() {
        let s = slab();
        assert!(s.mesh(60).is_ok());
        let e = s.mesh(31).unwrap_err().to_string();
        assert!(e.contains("Nx = 31") && e.contains("whole number"), "{e}");
    }
}
