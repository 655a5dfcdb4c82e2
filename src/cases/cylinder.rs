//! # Conduction across a curved interface
//!
//! Ours (issue: curved-interface case). A cylinder of radius `radius` of one phase inside the
//! other, centred in a thin periodic box `L x L x (cells_z dx)`, with the slab's air and water;
//! variants both ways round (a warm water column in cool air; a warm air column in cool water).
//! No closed form exists: the reference is the axisymmetric finite-element solution of
//! `reference/fem_cylinder.py` (radial coordinate with the r weight, adiabatic edge far enough
//! away), tabulated at the output times and interpolated linearly in r. The periodic box is wide
//! enough that the images of the cylinder do not matter by the last output. The table is
//! confirmed by a second method that shares no discretisation with it, the exact
//! Laplace-domain solution of the composite cylinder inverted on a Talbot contour
//! (`reference/laplace_cylinder.py`): every row within 1.1e-7 K (its test bounds it by the
//! FEM's required 1e-6 K); linear interpolation between rows adds at most 1.5e-5 K.
//!
//! ## Invariants the study checks
//! - energy conserved to round-off, every sample inside `[t_outside, t_inside]`;
//! - L_inf against the FEM solution at each output, also at the interface (samples within two
//!   cells of r = R) and per phase.

use super::parse::{self, Parsed};
use super::reference_csv::Table;
use super::{FlowKind, GivenFlow, Loaded, Reference};
use crate::cases::keys::{Key, KeyTable};
use anyhow::{anyhow, bail, Result};
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Problem};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    /// Box side [m], periodic in x and y.
    length: f64,
    cells_z: usize,
    /// Cylinder radius [m].
    radius: f64,
    inside: String,
    outside: String,
    /// [K]
    t_inside: f64,
    /// [K]
    t_outside: f64,
    /// FEM reference file, relative to the case file's folder.
    fem_reference: String,
    /// The variant's name in the reference file.
    reference_variant: String,
}

pub struct Cylinder {
    l: f64,
    nz: usize,
    r0: f64,
    inside: Material,
    outside: Material,
    t_in: f64,
    t_out: f64,
    /// The FEM reference file.
    fem: PathBuf,
    /// time [s] -> (r [m], T [K]) sorted by r, r strictly increasing
    table: Vec<(f64, Vec<(f64, f64)>)>,
}

/// FEM temperatures by time [s]: (r [m], T [K]) sorted by r.
type ByTime = Vec<(f64, Vec<(f64, f64)>)>;

/// The command that writes the FEM reference.
const REGENERATE: &str = "python reference/fem_cylinder.py";

/// The rows of `variant` in the FEM reference at `path`, by time; its `# param` lines must
/// match `case` (the case file's table, read from `case_file`) for the keys that determine them.
fn read_table(path: &Path, case: &toml::Table, case_file: &Path, s: &Setup) -> Result<ByTime> {
    let csv = Table::read(path, REGENERATE, &["variant", "time_s", "r_m", "t_K"])?;
    let variant = s.reference_variant.as_str();
    let mut required: Vec<String> = ["radius", "length", "inside", "outside", "t_inside", "t_outside"]
        .iter()
        .map(|k| format!("setup.{k}"))
        .collect();
    for m in [&s.inside, &s.outside] {
        required.extend(["rho", "k", "c"].iter().map(|k| format!("materials.{m}.{k}")));
    }
    csv.check_params(case, case_file, Some(variant), &required)?;
    let mut by_time: BTreeMap<u64, Vec<(f64, f64, usize)>> = BTreeMap::new();
    for i in 0..csv.rows.len() {
        if csv.text(i, 0) != variant {
            continue;
        }
        by_time.entry(csv.number(i, 1)?.to_bits()).or_default().push((
            csv.number(i, 2)?,
            csv.number(i, 3)?,
            csv.line(i),
        ));
    }
    if by_time.is_empty() {
        bail!("{}: no rows for variant `{variant}` (key `setup.reference_variant`)", path.display());
    }
    let mut out = Vec::with_capacity(by_time.len());
    for (t, mut v) in by_time {
        let t = f64::from_bits(t);
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        if let Some(w) = v.windows(2).find(|w| w[0].0 == w[1].0) {
            bail!("{}: lines {} and {}: r = {} m is given twice at t = {t} s", path.display(), w[0].2, w[1].2, w[0].0);
        }
        out.push((t, v.into_iter().map(|(r, tk, _)| (r, tk)).collect::<Vec<_>>()));
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

pub fn load(path: &Path, text: &str) -> Result<Loaded> {
    let (Parsed { setup: s, materials }, common) = parse::parse::<Setup>(path, text)?;
    let file = path.display();
    if !(s.length.is_finite() && s.radius > 0.0 && 2.0 * s.radius < s.length) {
        bail!("{file}: keys `setup.length`, `setup.radius`: need 0 < 2 radius < length");
    }
    if s.cells_z == 0 {
        bail!("{file}: key `setup.cells_z` must be at least 1");
    }
    if !(s.t_inside.is_finite() && s.t_outside.is_finite() && s.t_inside != s.t_outside) {
        bail!("{file}: keys `setup.t_inside`, `setup.t_outside` must be finite and differ");
    }
    let mat = |key: &str, name: &str| -> Result<Material> {
        materials
            .get(name)
            .cloned()
            .ok_or_else(|| anyhow!("{file}: key `setup.{key}` = `{name}` has no `[materials.{name}]` table"))
    };
    let p = path.parent().unwrap_or(Path::new(".")).join(&s.fem_reference);
    let case: toml::Table = text.parse().map_err(|e| anyhow!("{file}: {e}"))?;
    let table = read_table(&p, &case, path, &s).map_err(|e| anyhow!("{file}: key `setup.fem_reference`: {e}"))?;
    // every sample of the box lies within its half-diagonal of the axis
    let reach = 0.5 * s.length * std::f64::consts::SQRT_2;
    for (t, rows) in &table {
        let (first, last) = (rows[0].0, rows[rows.len() - 1].0);
        if !(first <= 0.0 && last >= reach) {
            bail!(
                "{file}: key `setup.fem_reference`: {} at t = {t} s covers r = {first} to {last} m, the box needs \
                 0 to {reach} m (key `setup.length`)",
                p.display()
            );
        }
    }
    for t in &common.time.outputs {
        if !table.iter().any(|(tt, _)| (tt - t).abs() <= 1e-9 * t) {
            bail!(
                "{file}: key `time.outputs`: the FEM reference {} has no t = {t} s for `{}` (it holds {:?})",
                p.display(),
                s.reference_variant,
                table.iter().map(|x| x.0).collect::<Vec<_>>()
            );
        }
    }
    if !common.time.exact_outputs {
        bail!("{file}: key `time.exact_outputs` must be true: the reference is tabulated at the output times");
    }
    Ok((
        common,
        Box::new(Cylinder {
            l: s.length,
            nz: s.cells_z,
            r0: s.radius,
            inside: mat("inside", &s.inside)?,
            outside: mat("outside", &s.outside)?,
            t_in: s.t_inside,
            t_out: s.t_outside,
            fem: p,
            table,
        }),
    ))
}

impl Cylinder {
    fn r(&self, p: [f64; 3]) -> f64 {
        let c = 0.5 * self.l;
        ((p[0] - c).powi(2) + (p[1] - c).powi(2)).sqrt()
    }
}

/// Linear interpolation in a table sorted by its first entry (clamped at the ends).
fn interpolate(rows: &[(f64, f64)], x: f64) -> f64 {
    let k = rows.partition_point(|r| r.0 < x);
    if k == 0 {
        return rows[0].1;
    }
    if k == rows.len() {
        return rows[rows.len() - 1].1;
    }
    let (a, b) = (rows[k - 1], rows[k]);
    a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0)
}

impl super::CaseKind for Cylinder {
    fn min_resolution(&self) -> (usize, String) {
        (super::cells_for(4.0, self.l, self.r0), "4 cells per cylinder radius".into())
    }

    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
        let dx = self.l / n as f64;
        let mesh = Mesh::new([n, n, self.nz], [self.l, self.l, self.nz as f64 * dx], [Boundary::Periodic; 3])?;
        let (c, r0, ti, to) = (0.5 * self.l, self.r0, self.t_in, self.t_out);
        let inside = move |p: [f64; 3]| (p[0] - c).powi(2) + (p[1] - c).powi(2) < r0 * r0;
        Ok(Problem {
            mesh,
            materials: vec![self.inside.clone(), self.outside.clone()],
            phase: Arc::new(move |p| usize::from(!inside(p))),
            initial_t: Arc::new(move |p| if inside(p) { ti } else { to }),
            n_pc,
            bounds: (ti.min(to), ti.max(to)),
            vof: None,
        })
    }

    fn flow(&self) -> FlowKind<'_> {
        FlowKind::Given(self)
    }

    fn reference(&self) -> Option<&dyn Reference> {
        Some(self)
    }

    fn interface_distance(&self, p: [f64; 3]) -> Option<f64> {
        Some((self.r(p) - self.r0).abs())
    }

    fn delta_t(&self) -> f64 {
        (self.t_in - self.t_out).abs()
    }

    fn phase_names(&self) -> Vec<String> {
        vec![format!("{}_inside", self.inside.name), format!("{}_outside", self.outside.name)]
    }
}

impl GivenFlow for Cylinder {
    fn at(&self, mesh: &Mesh, t: f64, _dt: f64) -> Flow {
        let mut f = Flow::at_rest(mesh);
        f.time = t;
        f
    }
}

impl Reference for Cylinder {
    fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
        let r = self.r(p);
        if t == 0.0 {
            return Ok(if r < self.r0 { self.t_in } else { self.t_out });
        }
        match self.table.iter().find(|(tt, _)| (tt - t).abs() <= 1e-9 * t) {
            Some((_, rows)) => Ok(interpolate(rows, r)),
            None => bail!(
                "{}: no FEM solution at t = {t} s (it holds t = {:?} s; key `time.outputs`)",
                self.fem.display(),
                self.table.iter().map(|x| x.0).collect::<Vec<_>>()
            ),
        }
    }

    fn every_step(&self) -> bool {
        false
    }
}

/// `[setup]` of a `cylinder` case file, for the case-file reference ([`super::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable { table: "[setup]", kinds: "cylinder", fields: super::keys::fields::<Setup>(), keys: SETUP_KEYS }
}

// src/cases/cylinder.rs: Setup ([setup] of a case with case.kind = "cylinder"); deny_unknown_fields, no renames, no flatten.
const SETUP_KEYS: &[Key] = &[
    Key { name: "length", unit: "m", default: "required", meaning: "side of the square box, periodic in x and y; must be finite with 0 < 2 radius < length" },
    Key { name: "cells_z", unit: "-", default: "required", meaning: "cells along z (periodic, box depth cells_z dx); must be at least 1" },
    Key { name: "radius", unit: "m", default: "required", meaning: "radius of the cylinder centred in the box; need 0 < 2 radius < length" },
    Key { name: "inside", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the cylinder phase; must exist" },
    Key { name: "outside", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the surrounding phase; must exist" },
    Key { name: "t_inside", unit: "K", default: "required", meaning: "initial temperature inside the cylinder; must be finite and differ from t_outside" },
    Key { name: "t_outside", unit: "K", default: "required", meaning: "initial temperature outside the cylinder; must be finite and differ from t_inside" },
    Key { name: "fem_reference", unit: "", default: "required", meaning: "FEM reference CSV (reference/fem_cylinder.py) relative to the case file; params must match, cover r = 0 to the half-diagonal, and hold every output time" },
    Key { name: "reference_variant", unit: "", default: "required", meaning: "name of this variant's rows in the FEM reference file; it must have rows there" },
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cases::fixture::Fixture;

    fn edited(edit: impl Fn(String) -> String) -> Fixture {
        Fixture::new(move |name, t| if name == "cylinder_fem.csv" { edit(t) } else { t })
    }

    fn refusal(fx: &Fixture, variant: &str) -> String {
        format!("{:#}", fx.load("cylinder.toml", Some(variant)).err().expect("refused"))
    }

    /// A time the table does not hold is an error naming the file and the time, not a number.
    #[test]
    fn lookup_at_an_untabulated_time_is_an_error() {
        let fx = Fixture::new(|_, t| t);
        let case = fx.load("cylinder.toml", Some("water-in-air")).unwrap();
        let r = case.kind.reference().unwrap();
        assert!((r.exact([0.6, 0.6, 0.0], 20.0).unwrap() - 301.0).abs() < 1e-3);
        let e = r.exact([0.6, 0.6, 0.0], 30.0).expect_err("no t = 30 s in the table").to_string();
        assert!(e.contains("cylinder_fem.csv") && e.contains("t = 30 s"), "{e}");
    }

    /// An output time the table lacks is refused at load, naming `time.outputs`.
    #[test]
    fn output_time_missing_from_the_table_is_refused_at_load() {
        let fx = Fixture::new(|_, t| t);
        let text = crate::cases::fixture::committed("studies/cylinder.toml")
            .replace("outputs = [20.0, 60.0, 180.0]", "outputs = [20.0, 60.0, 120.0]");
        let e = crate::case::from_text(&fx.case_path("cylinder.toml"), &text, Some("air-in-water"), &[])
            .err()
            .expect("refused");
        let e = format!("{e:#}");
        assert!(e.contains("time.outputs") && e.contains("t = 120 s"), "{e}");
    }

    /// A table made with other parameters is refused, naming the key, for both variants; a
    /// table that does not record a parameter is refused too.
    #[test]
    fn table_made_with_other_parameters_is_refused() {
        let fx = edited(|t| t.replace("# param materials.water.k = 0.598", "# param materials.water.k = 0.6"));
        for v in ["water-in-air", "air-in-water"] {
            let e = refusal(&fx, v);
            assert!(
                e.contains("cylinder_fem.csv was made with `materials.water.k` = 0.6") && e.contains("0.598"),
                "{e}"
            );
        }
        let fx = edited(|t| {
            t.replace(
                "# param variants.air-in-water.setup.inside = \"air\"",
                "# param variants.air-in-water.setup.inside = \"water\"",
            )
        });
        assert!(fx.load("cylinder.toml", Some("water-in-air")).is_ok());
        let e = refusal(&fx, "air-in-water");
        assert!(e.contains("`setup.inside` = \"water\""), "{e}");
        let fx = edited(|t| t.replace("# param setup.radius = 0.15\n", ""));
        let e = refusal(&fx, "water-in-air");
        assert!(e.contains("does not record key `setup.radius`"), "{e}");
    }

    /// NaN, infinite and empty values are errors naming the file, the line and the column.
    #[test]
    fn non_finite_or_empty_values_are_refused() {
        for bad in ["NaN", "inf", ""] {
            let fx = edited(move |t| {
                t.replacen("water-in-air,20,0.0005,301.0", &format!("water-in-air,20,0.0005,{bad}"), 1)
            });
            let e = refusal(&fx, "water-in-air");
            let line = crate::cases::fixture::committed("reference/data/cylinder_fem.csv")
                .lines()
                .position(|l| l == "water-in-air,20,0.0005,301.0")
                .unwrap()
                + 1;
            assert!(
                e.contains("cylinder_fem.csv") && e.contains(&format!("line {line}:")) && e.contains("`t_K`"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let rows = [(0.0, 1.0), (1.0, 3.0), (2.0, 2.0)];
        assert_eq!(interpolate(&rows, 0.5), 2.0);
        assert_eq!(interpolate(&rows, 1.5), 2.5);
        assert_eq!(interpolate(&rows, -1.0), 1.0);
        assert_eq!(interpolate(&rows, 3.0), 2.0);
    }
}
