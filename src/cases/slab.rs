//! # Multiphase slab conduction
//!
//! Wenzel, Kaddoura & Garrick, Sec. 3.1, Figs. 1–3, after Cleary & Monaghan (1999, Sec. 6).
//! Air (left half) at `t_gas` and water (right half) at `t_liquid` in a box
//! `length_x x length_y x (cells_z dx)`, adiabatic walls in x, periodic in y and z. A shear
//! `v(x) = (2 x_m - x) / (2 x_m) dx/dt` in y (Eq. 13, `x_m` the domain centre) keeps the
//! particles off a steady lattice without changing the solution.
//!
//! ## Reference (docs/paper-notes.md §8: our reading of "the analytical solution provided in [10]")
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
//!   moves: docs/paper-notes.md §7).

use super::parse::{self, Parsed};
use super::reference_csv::Table;
use super::{FlowKind, GivenFlow, Loaded, Reference, SecondReference};
use crate::cases::keys::{Key, KeyTable};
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

/// The command that writes the FEM reference.
const REGENERATE: &str = "python reference/fem_slab.py";

/// The finite-element reference of reference/fem_slab.py, by resolution and step.
pub struct Fem {
    path: PathBuf,
    table: FemTable,
}

/// Read the FEM reference at `path`; its `# param` lines must match `case` (the case file's
/// table, read from `case_file`) for the keys that determine it.
fn read_fem(path: &Path, case: &toml::Table, case_file: &Path, s: &Setup) -> Result<Fem> {
    let csv = Table::read(path, REGENERATE, &["resolution", "step", "time_s", "x_m", "t_K"])?;
    let mut required: Vec<String> = ["length_x", "interface_x", "gas", "liquid", "t_gas", "t_liquid"]
        .iter()
        .map(|k| format!("setup.{k}"))
        .collect();
    for m in [&s.gas, &s.liquid] {
        required.extend(["rho", "k", "c"].iter().map(|k| format!("materials.{m}.{k}")));
    }
    required.extend(["time.rule".to_string(), "time.factor".to_string()]);
    csv.check_params(case, case_file, None, &required)?;
    // (x, T, line) by (Nx, step)
    type Rows = Vec<(f64, f64, usize)>;
    let mut by_key: BTreeMap<(usize, usize), Rows> = BTreeMap::new();
    for i in 0..csv.rows.len() {
        csv.number(i, 2)?;
        let (n, step) = (csv.count(i, 0)?, csv.count(i, 1)?);
        by_key.entry((n, step)).or_default().push((csv.number(i, 3)?, csv.number(i, 4)?, csv.line(i)));
    }
    let mut table = FemTable::new();
    for ((n, step), mut v) in by_key {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some(w) = v.windows(2).find(|w| w[0].0 == w[1].0) {
            bail!(
                "{}: lines {} and {}: x = {} m is given twice (Nx = {n}, step {step})",
                path.display(),
                w[0].2,
                w[1].2,
                w[0].0
            );
        }
        table.insert((n, step), v.into_iter().map(|(x, t, _)| (x, t)).collect());
    }
    Ok(Fem { path: path.to_path_buf(), table })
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
    fem: Option<Fem>,
}

pub fn load(path: &Path, text: &str) -> Result<Loaded> {
    let (Parsed { setup: s, materials }, common) = parse::parse::<Setup>(path, text)?;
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
        fem: match s.fem_reference.as_deref() {
            // a variant whose particles sit off the lattice's x (the table's) sets "none"
            None | Some("none") => None,
            Some(rel) => {
                let p = path.parent().unwrap_or(Path::new(".")).join(rel);
                let case: toml::Table = text.parse().map_err(|e| anyhow::anyhow!("{file}: {e}"))?;
                Some(
                    read_fem(&p, &case, path, &s)
                        .map_err(|e| anyhow::anyhow!("{file}: key `setup.fem_reference`: {e}"))?,
                )
            }
        },
    };
    for m in [&slab.gas, &slab.liquid] {
        if m.k == 0.0 {
            bail!("{file}: key `materials.{}.k` = 0: the slab needs both phases to conduct", m.name);
        }
    }
    Ok((common, Box::new(slab)))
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
    fn min_resolution(&self) -> (usize, String) {
        let thinnest = self.x_i.min(self.lx - self.x_i);
        (super::cells_for(4.0, self.lx, thinnest), "4 cells across the thinner phase layer".into())
    }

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
            vof: None,
        })
    }

    fn flow(&self) -> FlowKind<'_> {
        FlowKind::Given(self)
    }

    fn reference(&self) -> Option<&dyn Reference> {
        Some(self)
    }

    fn second_reference(&self) -> Option<&dyn SecondReference> {
        self.fem.as_ref().map(|f| f as &dyn SecondReference)
    }

    fn delta_t(&self) -> f64 {
        (self.t_l - self.t_g).abs()
    }

    fn phase_names(&self) -> Vec<String> {
        vec![self.gas.name.clone(), self.liquid.name.clone()]
    }
}

impl GivenFlow for Slab {
    fn at(&self, mesh: &Mesh, t: f64, dt: f64) -> Flow {
        if !self.shear {
            return Flow::at_rest(mesh);
        }
        let x_m = 0.5 * self.lx;
        let dx = mesh.dx(0);
        Flow::from_fn(mesh, t, |p| [0.0, (2.0 * x_m - p[0]) / (2.0 * x_m) * dx / dt, 0.0])
    }
}

impl Reference for Slab {
    fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
        Ok(self.solution(p[0], t, 1.0))
    }

    fn scaled(&self, p: [f64; 3], t: f64, scale: f64) -> Option<f64> {
        Some(self.solution(p[0], t, scale))
    }
}

impl SecondReference for Fem {
    fn name(&self) -> &str {
        "fem"
    }

    fn check(&self, n: usize, steps: &[usize]) -> Result<()> {
        if let Some(s) = steps.iter().find(|s| !self.table.contains_key(&(n, **s))) {
            let have: Vec<usize> =
                self.table.keys().map(|k| k.0).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
            bail!(
                "{} has no Nx = {n} at step {s} (it holds Nx = {have:?}); regenerate it for these resolutions \
                 with `{REGENERATE}` (reference/README.md) or remove `setup.fem_reference`",
                self.path.display()
            );
        }
        Ok(())
    }

    fn values(&self, n: usize, step: usize, x: &[f64]) -> Result<Vec<f64>> {
        let p = &self.path;
        let rows = self
            .table
            .get(&(n, step))
            .ok_or_else(|| anyhow::anyhow!("{} has no Nx = {n} at step {step}", p.display()))?;
        x.iter()
            .map(|&xi| {
                let k = rows.partition_point(|r| r.0 < xi);
                let best = [k.saturating_sub(1), k.min(rows.len() - 1)]
                    .into_iter()
                    .min_by(|&a, &b| (rows[a].0 - xi).abs().total_cmp(&(rows[b].0 - xi).abs()))
                    .unwrap_or(0);
                if (rows[best].0 - xi).abs() > 1e-9 {
                    bail!(
                        "{}: no FEM value at x = {xi} m (Nx = {n}, step {step}): the reference is at the particles' \
                         initial x",
                        p.display()
                    );
                }
                Ok(rows[best].1)
            })
            .collect()
    }
}

/// `[setup]` of a `slab` case file, for the case-file reference ([`super::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable { table: "[setup]", kinds: "slab", fields: super::keys::fields::<Setup>(), keys: SETUP_KEYS }
}

// src/cases/slab.rs: Setup ([setup] of a case with case.kind = "slab"); deny_unknown_fields, no renames, no flatten.
const SETUP_KEYS: &[Key] = &[
    Key { name: "length_x", unit: "m", default: "required", meaning: "box length along x; adiabatic walls at x = 0 and x = length_x; must be finite and positive" },
    Key { name: "length_y", unit: "m", default: "required", meaning: "box length along y (periodic); must be finite and positive; Nx length_y/length_x must be a whole number of cells at each resolution" },
    Key { name: "cells_z", unit: "-", default: "required", meaning: "cells along z (periodic, box depth cells_z dx); must be at least 1" },
    Key { name: "interface_x", unit: "m", default: "required", meaning: "x of the gas-liquid interface, gas on the left; must lie inside (0, length_x)" },
    Key { name: "gas", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the left phase; must exist and have k > 0" },
    Key { name: "liquid", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the right phase; must exist and have k > 0" },
    Key { name: "t_gas", unit: "K", default: "required", meaning: "initial temperature of the gas phase; must be finite and differ from t_liquid" },
    Key { name: "t_liquid", unit: "K", default: "required", meaning: "initial temperature of the liquid phase; must be finite and differ from t_gas" },
    Key { name: "shear", unit: "", default: "required", meaning: "whether the Eq. (13) shear v(x) in y is on; it does not change the solution" },
    Key { name: "fem_reference", unit: "", default: "none", meaning: "path of the FEM reference CSV (reference/fem_slab.py) relative to the case file; its param lines must match the case; none (or \"none\", which a variant sets): no second reference" },
];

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

    /// docs/paper-notes.md §7: the contact temperature is 300.99693 K.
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
        // = 7.7e-5 K at x = 0, t = 637 s; the wall itself rises twice that, 1.5e-4 K above T_g
        // (docs/paper-notes.md §8)
        let tc = s.contact_temperature();
        let no_image = tc + (s.t_g - tc) * erf(s.x_i / (2.0 * (s.gas.alpha() * t).sqrt()));
        let d = (s.solution(0.0, t, 1.0) - no_image).abs();
        assert!(d > 7.6e-5 && d < 7.8e-5, "image term {d}");
    }

    /// The closed form and the finite-element reference of reference/fem_slab.py agree within
    /// 1e-5 K at every row of the committed table (every resolution and step it holds, the
    /// study's outputs among them); measured max 8.3e-8 K (Nx = 30, in the air), so the
    /// bound has a margin of 120. The table's times are the case's n dt.
    #[test]
    fn analytic_solution_matches_the_fem_table() {
        let fx = crate::cases::fixture::Fixture::new(|_, t| t);
        let case = fx.load("slab.toml", None).unwrap();
        let fem = case.kind.second_reference().expect("slab.toml names the FEM reference");
        let reference = case.kind.reference().unwrap();
        let csv = Table::read(
            &fx.reference_path("slab_fem.csv"),
            REGENERATE,
            &["resolution", "step", "time_s", "x_m", "t_K"],
        )
        .unwrap();
        let mut worst = (0.0f64, 0);
        let mut resolutions = std::collections::BTreeSet::new();
        for i in 0..csv.rows.len() {
            let (n, step, x, t_fem) = (
                csv.count(i, 0).unwrap(),
                csv.count(i, 1).unwrap(),
                csv.number(i, 3).unwrap(),
                csv.number(i, 4).unwrap(),
            );
            let problem = case.kind.problem(n, case.n_pc).unwrap();
            let dt = case.dt(problem.mesh.dx(0), problem.alpha_max(), 0.0).unwrap();
            let t = step as f64 * dt;
            assert!((t - csv.number(i, 2).unwrap()).abs() <= 1e-9 * t, "line {}: t = {t} s", csv.line(i));
            assert_eq!(fem.values(n, step, &[x]).unwrap(), vec![t_fem]);
            let d = (reference.exact([x, 0.0, 0.0], t).unwrap() - t_fem).abs();
            if d > worst.0 {
                worst = (d, csv.line(i));
            }
            resolutions.insert(n);
        }
        eprintln!("slab: max |analytic - FEM| = {:.3e} K (line {}), Nx = {resolutions:?}", worst.0, worst.1);
        assert!(worst.0 < 1e-5, "max |analytic - FEM| = {} K at line {}", worst.0, worst.1);
        // every output of the case is in the table at every resolution the table holds
        for &n in &resolutions {
            let problem = case.kind.problem(n, case.n_pc).unwrap();
            let dt = case.dt(problem.mesh.dx(0), problem.alpha_max(), 0.0).unwrap();
            fem.check(n, &crate::study::output_steps(&case.time.outputs, dt)).unwrap();
        }
    }

    /// A table made with another parameter is refused, naming the key; so is a NaN.
    #[test]
    fn fem_table_made_otherwise_or_holding_nan_is_refused() {
        let fx = crate::cases::fixture::Fixture::new(|name, t| {
            if name == "slab_fem.csv" {
                t.replace("# param materials.air.k = 0.02587", "# param materials.air.k = 0.026")
            } else {
                t
            }
        });
        let e = format!("{:#}", fx.load("slab.toml", None).err().expect("refused"));
        assert!(e.contains("slab_fem.csv") && e.contains("`materials.air.k` = 0.026") && e.contains("0.02587"), "{e}");
        let fx = crate::cases::fixture::Fixture::new(|name, t| {
            if name == "slab_fem.csv" {
                t.replacen("30,1,12.739157325086973,0.025,300.0", "30,1,12.739157325086973,0.025,NaN", 1)
            } else {
                t
            }
        });
        let e = format!("{:#}", fx.load("slab.toml", None).err().expect("refused"));
        assert!(e.contains("slab_fem.csv") && e.contains("line 33:") && e.contains("`t_K`"), "{e}");
    }

    #[test]
    fn resolution_must_give_whole_ny() {
        let s = slab();
        assert!(s.mesh(60).is_ok());
        let e = s.mesh(31).unwrap_err().to_string();
        assert!(e.contains("Nx = 31") && e.contains("whole number"), "{e}");
    }
}
