//! # Heat carried along a moving interface: a hot sphere in Hill's vortex
//!
//! Ours (issue: multiphase convection case). A sphere of radius `R` of one phase (the gas) at
//! `t_inside`, centred in a periodic cube of side `L`, in the other phase at `t_outside`,
//! held in a steady axisymmetric flow about the z axis through its centre, in the sphere's
//! frame: Hill's spherical vortex inside (Hill 1894, Phil. Trans. R. Soc. A 185, 213) and the
//! potential flow past a sphere outside (Lamb 1932, *Hydrodynamics*, art. 97), the uniform
//! stream `U` along +z far away. With `varpi` the distance from the axis, `r` from the centre
//! and the Stokes stream function `psi = varpi^2 G(r)`,
//!
//! ```text
//! G = -(3/4) U (1 - r^2/R^2)        r < R,
//! G = (U/2) (1 - R^3/r^3)           r >= R,
//! u_z = 2 G + G' varpi^2 / r,   u_varpi = -G' varpi z / r.
//! ```
//!
//! The velocity is continuous at `r = R` (both sides `(3/2) U sin(theta)` along the surface)
//! and tangent to it, so each phase stays where it is. The disturbance `G_d = G - U/2` is
//! multiplied by a window `W(r)`: 1 for `r <= window[0]`, 0 for `r >= window[1]`, the quintic
//! smoothstep between, so that the flow is the uniform stream at the box faces and the box can
//! be periodic. A window on the stream function keeps the flow divergence-free.
//!
//! The face velocities are the uniform stream on the z faces plus the discrete curl of the edge
//! vector potential `A = W G_d (-(y - c), x - c, 0)` (`A_phi = psi_d / varpi`), each edge value
//! the 3-point Gauss mean of `A` along the edge, so each face's flux is the circulation of `A`
//! round its edges and every cell's net flux is zero to round-off.
//!
//! The reference is the axisymmetric finite-element solution of `reference/fem_hill_sphere.py`
//! (scikit-fem, P2, the same windowed velocity and properties), tabulated at the output times
//! on a polar grid `(r, theta)` per phase (theta from +z) and interpolated bilinearly within
//! the phase a point lies in, so the kink of T at `r = R` is not smeared. Its cooling curve
//! (the sphere's mean temperature) is tabulated beside it. Finite volumes on a spherical grid
//! with `r = R` a face and another time integrator (`reference/fv_hill_sphere.py`) agree with
//! every table node to 9.3e-3 K and with the cooling curve to 1.5e-3 K at the outputs; the
//! bilinear lookup adds up to 2.2e-2 K in the gas. As used here the reference is therefore
//! accurate to about 3e-2 K (1.5e-4 of the 200 K difference).
//!
//! ## Invariants the study checks
//! - energy conserved to round-off and every sample inside `[t_outside, t_inside]`;
//! - L_inf and L_2 against the FEM solution at each output, per phase and within two cells
//!   of `r = R`;
//! - the mean temperature of the inside phase against the FEM's (the cooling curve);
//! - the fraction of samples whose own phase differs from the phase of the place they are at.

use super::parse::{self, Parsed};
use super::reference_csv::Table;
use super::{FlowKind, GivenFlow, Loaded, Reference};
use crate::cases::keys::{Key, KeyTable};
use anyhow::{anyhow, bail, Result};
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Problem};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Setup {
    /// Side of the periodic cube [m]; the sphere sits at its centre.
    length: f64,
    /// Sphere radius [m].
    radius: f64,
    /// Uniform stream along +z far from the sphere [m/s].
    speed: f64,
    /// Radii [m] where the disturbance's window starts to fall from 1 and reaches 0.
    window: [f64; 2],
    inside: String,
    outside: String,
    /// [K]
    t_inside: f64,
    /// [K]
    t_outside: f64,
    /// FEM reference file, relative to the case file's folder.
    fem_reference: String,
    /// FEM cooling curve (the sphere's mean temperature), relative to the case file's folder.
    fem_cooling: String,
}

/// The flow's geometry and stream function.
#[derive(Clone, Copy, Debug)]
pub struct Vortex {
    /// Sphere radius [m].
    pub r0: f64,
    /// Uniform stream [m/s].
    pub u: f64,
    /// Window radii [m].
    pub window: [f64; 2],
}

impl Vortex {
    /// The window `W(r)` and `dW/dr` [1/m].
    fn window(&self, r: f64) -> (f64, f64) {
        let [a, b] = self.window;
        if r <= a {
            return (1.0, 0.0);
        }
        if r >= b {
            return (0.0, 0.0);
        }
        let x = (r - a) / (b - a);
        let s = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
        let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / (b - a);
        (1.0 - s, -ds)
    }

    /// The unwindowed disturbance `f = G - U/2` [m/s] and `df/dr` [1/s].
    fn disturbance(&self, r: f64) -> (f64, f64) {
        let (u, r0) = (self.u, self.r0);
        if r < r0 {
            (-0.75 * u * (1.0 - r * r / (r0 * r0)) - 0.5 * u, 1.5 * u * r / (r0 * r0))
        } else {
            let q = r0 / r;
            (-0.5 * u * q * q * q, 1.5 * u * q * q * q / r)
        }
    }

    /// The windowed disturbance `G_d = W f` [m/s] and `dG_d/dr` [1/s].
    pub fn g_d(&self, r: f64) -> (f64, f64) {
        let (w, dw) = self.window(r);
        let (f, df) = self.disturbance(r);
        (w * f, dw * f + w * df)
    }

    /// The velocity at `d` from the centre [m/s] in closed form, windowed (`windowed = false`: the exact
    /// Hill vortex and potential flow everywhere).
    #[cfg(test)]
    pub fn velocity(&self, d: [f64; 3], windowed: bool) -> [f64; 3] {
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let (g, dg) = if windowed { self.g_d(r) } else { self.disturbance(r) };
        if r == 0.0 {
            return [0.0, 0.0, 2.0 * g + self.u];
        }
        let s = dg / r;
        let w2 = d[0] * d[0] + d[1] * d[1];
        [-s * d[0] * d[2], -s * d[1] * d[2], 2.0 * g + self.u + s * w2]
    }

    /// The disturbance's edge vector potential `G_d(r) (-y, x, 0)` at `d` from the centre [m^2/s].
    fn potential(&self, d: [f64; 3]) -> [f64; 2] {
        let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let g = self.g_d(r).0;
        [-g * d[1], g * d[0]]
    }
}

/// 3-point Gauss–Legendre nodes on [-1/2, 1/2] and weights summing to 1.
const GAUSS3: [(f64, f64); 3] =
    [(-0.387_298_334_620_741_7, 5.0 / 18.0), (0.0, 8.0 / 18.0), (0.387_298_334_620_741_7, 5.0 / 18.0)];

pub struct HillSphere {
    l: f64,
    vortex: Vortex,
    inside: Material,
    outside: Material,
    t_in: f64,
    t_out: f64,
    fem: PathBuf,
    table: Polar,
    /// (time [s], FEM mean, conduction limit, Kronig–Brink limit [K])
    cooling: Vec<[f64; 4]>,
}

/// The FEM temperatures on a polar grid per output time and phase.
#[derive(Debug, Default)]
struct Polar {
    /// time [s] bits -> per phase (r nodes [m], theta nodes [rad], T [K] r-major)
    by_time: BTreeMap<u64, [Grid; 2]>,
}

#[derive(Debug, Default, Clone)]
struct Grid {
    r: Vec<f64>,
    theta: Vec<f64>,
    t: Vec<f64>,
}

impl Grid {
    /// Bilinear in (r, theta), clamped to the grid.
    fn at(&self, r: f64, th: f64) -> f64 {
        let (i, a) = cell(&self.r, r);
        let (j, b) = cell(&self.theta, th);
        let n = self.theta.len();
        let v = |i: usize, j: usize| self.t[i * n + j];
        (1.0 - a) * ((1.0 - b) * v(i, j) + b * v(i, j + 1)) + a * ((1.0 - b) * v(i + 1, j) + b * v(i + 1, j + 1))
    }
}

/// The interval of the sorted nodes `x` holding `v` (clamped) and the fraction along it.
fn cell(x: &[f64], v: f64) -> (usize, f64) {
    let k = x.partition_point(|&n| n <= v).clamp(1, x.len() - 1);
    let a = ((v - x[k - 1]) / (x[k] - x[k - 1])).clamp(0.0, 1.0);
    (k - 1, a)
}

/// The commands that write the FEM reference and its cooling curve.
const REGENERATE: &str = "python reference/fem_hill_sphere.py";

/// The case-file keys the FEM data depends on.
fn required(s: &Setup) -> Vec<String> {
    let mut keys: Vec<String> = ["length", "radius", "speed", "window", "inside", "outside", "t_inside", "t_outside"]
        .iter()
        .map(|k| format!("setup.{k}"))
        .collect();
    for m in [&s.inside, &s.outside] {
        keys.extend(["rho", "k", "c"].iter().map(|k| format!("materials.{m}.{k}")));
    }
    keys
}

fn read_table(path: &Path, case: &toml::Table, case_file: &Path, s: &Setup) -> Result<Polar> {
    let csv = Table::read(path, REGENERATE, &["time_s", "phase", "r_m", "theta_rad", "t_K"])?;
    csv.check_params(case, case_file, None, &required(s))?;
    let file = path.display();
    // (time bits, phase) -> rows (r, theta, T, line)
    type Rows = Vec<(f64, f64, f64, usize)>;
    let mut rows: BTreeMap<(u64, usize), Rows> = BTreeMap::new();
    for i in 0..csv.rows.len() {
        let ph = csv.number(i, 1)?;
        if ph != 0.0 && ph != 1.0 {
            bail!("{file}: line {}: column `phase` is {ph}, expected 0 (inside) or 1 (outside)", csv.line(i));
        }
        rows.entry((csv.number(i, 0)?.to_bits(), ph as usize)).or_default().push((
            csv.number(i, 2)?,
            csv.number(i, 3)?,
            csv.number(i, 4)?,
            csv.line(i),
        ));
    }
    let mut polar = Polar::default();
    for ((t, ph), v) in rows {
        // a full tensor grid, ordered r-major then theta, both strictly increasing
        let theta: Vec<f64> = v.iter().take_while(|row| row.0 == v[0].0).map(|row| row.1).collect();
        let nt = theta.len();
        if nt < 2 || !v.len().is_multiple_of(nt) {
            bail!(
                "{file}: t = {} s, phase {ph}: {} rows are not a grid of r by {nt} theta values",
                f64::from_bits(t),
                v.len()
            );
        }
        let mut grid = Grid { r: Vec::new(), theta, t: Vec::with_capacity(v.len()) };
        for (k, chunk) in v.chunks(nt).enumerate() {
            let r = chunk[0].0;
            for (j, row) in chunk.iter().enumerate() {
                if row.0 != r || row.1 != grid.theta[j] {
                    bail!(
                        "{file}: line {}: (r, theta) = ({}, {}) breaks the grid (expected r = {r}, theta = {})",
                        row.3,
                        row.0,
                        row.1,
                        grid.theta[j]
                    );
                }
                grid.t.push(row.2);
            }
            if k > 0 && r <= grid.r[k - 1] {
                bail!("{file}: line {}: r = {r} m does not increase", chunk[0].3);
            }
            grid.r.push(r);
        }
        if grid.theta.windows(2).any(|w| w[1] <= w[0]) || grid.theta[0] > 1e-7 || grid.theta[nt - 1] < PI - 1e-7 {
            bail!("{file}: t = {} s, phase {ph}: theta must increase from 0 to pi (to 1e-7 rad)", f64::from_bits(t));
        }
        polar.by_time.entry(t).or_insert_with(|| [Grid::default(), Grid::default()])[ph] = grid;
    }
    for (t, g) in &polar.by_time {
        let t = f64::from_bits(*t);
        let (r0, reach) = (s.radius, 0.5 * s.length * 3f64.sqrt());
        let [inner, outer] = g;
        if inner.r.is_empty() || outer.r.is_empty() {
            bail!("{file}: t = {t} s lacks the rows of one phase");
        }
        let ok_inner = inner.r[0] <= 0.0 && inner.r[inner.r.len() - 1] >= r0;
        let ok_outer = outer.r[0] <= r0 && outer.r[outer.r.len() - 1] >= reach;
        if !(ok_inner && ok_outer) {
            bail!(
                "{file}: t = {t} s: phase 0 must cover r = 0 to {r0} m and phase 1 r = {r0} to {reach} m (the cube's \
                 half-diagonal, key `setup.length`)"
            );
        }
    }
    Ok(polar)
}

fn read_cooling(path: &Path, case: &toml::Table, case_file: &Path, s: &Setup) -> Result<Vec<[f64; 4]>> {
    let csv = Table::read(path, REGENERATE, &["time_s", "mean_inside_K", "conduction_K", "kronig_brink_K"])?;
    csv.check_params(case, case_file, None, &required(s))?;
    let mut out = Vec::with_capacity(csv.rows.len());
    for i in 0..csv.rows.len() {
        out.push([csv.number(i, 0)?, csv.number(i, 1)?, csv.number(i, 2)?, csv.number(i, 3)?]);
    }
    if out.windows(2).any(|w| w[1][0] <= w[0][0]) {
        bail!("{}: column `time_s` must increase", path.display());
    }
    Ok(out)
}

pub fn load(path: &Path, text: &str) -> Result<Loaded> {
    let (Parsed { setup: s, materials }, common) = parse::parse::<Setup>(path, text)?;
    let file = path.display();
    for (key, v) in [("length", s.length), ("radius", s.radius), ("speed", s.speed)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{file}: key `setup.{key}` = {v}: must be a positive number");
        }
    }
    if s.radius >= 0.5 * s.length {
        bail!(
            "{file}: key `setup.radius` = {} m: the sphere must fit in the box, radius < length / 2 = {} m",
            s.radius,
            0.5 * s.length
        );
    }
    let [a, b] = s.window;
    if !(a.is_finite() && b.is_finite() && s.radius <= a && a < b && b <= 0.5 * s.length) {
        bail!(
            "{file}: key `setup.window` = {:?}: need radius <= window[0] < window[1] <= length / 2 (so the flow is \
             exact on the sphere and uniform at the box faces)",
            s.window
        );
    }
    if !(s.t_inside.is_finite() && s.t_outside.is_finite() && s.t_inside != s.t_outside) {
        bail!("{file}: keys `setup.t_inside`, `setup.t_outside` must be finite and differ");
    }
    if !common.time.exact_outputs {
        bail!("{file}: key `time.exact_outputs` must be true: the reference is tabulated at the output times");
    }
    let mat = |key: &str, name: &str| -> Result<Material> {
        materials
            .get(name)
            .cloned()
            .ok_or_else(|| anyhow!("{file}: key `setup.{key}` = `{name}` has no `[materials.{name}]` table"))
    };
    let dir = path.parent().unwrap_or(Path::new("."));
    let case: toml::Table = text.parse().map_err(|e| anyhow!("{file}: {e}"))?;
    let fem = dir.join(&s.fem_reference);
    let table = read_table(&fem, &case, path, &s).map_err(|e| anyhow!("{file}: key `setup.fem_reference`: {e}"))?;
    let cooling = read_cooling(&dir.join(&s.fem_cooling), &case, path, &s)
        .map_err(|e| anyhow!("{file}: key `setup.fem_cooling`: {e}"))?;
    for t in &common.time.outputs {
        let near = |tt: f64| (tt - t).abs() <= 1e-9 * t;
        if !table.by_time.keys().any(|k| near(f64::from_bits(*k))) {
            bail!("{file}: key `time.outputs`: the FEM reference {} has no t = {t} s", fem.display());
        }
        if !cooling.iter().any(|c| near(c[0])) {
            bail!("{file}: key `time.outputs`: the FEM cooling curve (key `setup.fem_cooling`) has no t = {t} s");
        }
    }
    Ok((
        common,
        Box::new(HillSphere {
            l: s.length,
            vortex: Vortex { r0: s.radius, u: s.speed, window: s.window },
            inside: mat("inside", &s.inside)?,
            outside: mat("outside", &s.outside)?,
            t_in: s.t_inside,
            t_out: s.t_outside,
            fem,
            table,
            cooling,
        }),
    ))
}

impl HillSphere {
    /// `(r, theta)` of `p` about the sphere's centre, theta from +z in [0, pi].
    fn polar(&self, p: [f64; 3]) -> (f64, f64) {
        let c = 0.5 * self.l;
        let d = [p[0] - c, p[1] - c, p[2] - c];
        let varpi = d[0].hypot(d[1]);
        (varpi.hypot(d[2]), varpi.atan2(d[2]))
    }

    /// The face velocities: U on the z faces plus the discrete curl of the edge potential.
    pub fn faces(&self, mesh: &Mesh) -> Flow {
        let [nx, ny, nz] = mesh.n;
        let d = [mesh.dx(0), mesh.dx(1), mesh.dx(2)];
        let c = 0.5 * self.l;
        let v = self.vortex;
        // A_x on x-edges (x centred, y and z nodes); A_y on y-edges (y centred)
        let edge = |a: usize, i: usize, j: usize, k: usize| -> f64 {
            let base = [i as f64 * d[0] - c, j as f64 * d[1] - c, k as f64 * d[2] - c];
            GAUSS3
                .iter()
                .map(|&(s, w)| {
                    let mut q = base;
                    q[a] += (0.5 + s) * d[a];
                    w * v.potential(q)[a]
                })
                .sum()
        };
        let ax = ndarray::Array3::from_shape_fn((nx, ny + 1, nz + 1), |(i, j, k)| edge(0, i, j, k));
        let ay = ndarray::Array3::from_shape_fn((nx + 1, ny, nz + 1), |(i, j, k)| edge(1, i, j, k));
        let mut f = Flow::at_rest(mesh);
        // (curl A)_x = dA_z/dy - dA_y/dz, A_z = 0
        for ((i, j, k), u) in f.u.indexed_iter_mut() {
            *u = -(ay[[i, j, k + 1]] - ay[[i, j, k]]) / d[2];
        }
        // (curl A)_y = dA_x/dz - dA_z/dx
        for ((i, j, k), u) in f.v.indexed_iter_mut() {
            *u = (ax[[i, j, k + 1]] - ax[[i, j, k]]) / d[2];
        }
        // (curl A)_z = dA_y/dx - dA_x/dy, plus the stream
        for ((i, j, k), u) in f.w.indexed_iter_mut() {
            *u = (ay[[i + 1, j, k]] - ay[[i, j, k]]) / d[0] - (ax[[i, j + 1, k]] - ax[[i, j, k]]) / d[1] + v.u;
        }
        f.enforce_periodic_faces();
        f
    }

    /// The sphere's mean temperature from the FEM cooling curve at an output time [K].
    fn fem_mean(&self, t: f64) -> Result<f64> {
        self.cooling.iter().find(|c| (c[0] - t).abs() <= 1e-9 * t).map(|c| c[1]).ok_or_else(|| {
            anyhow!("{}: the FEM cooling curve holds no t = {t} s (key `setup.fem_cooling`)", self.fem.display())
        })
    }
}

impl super::CaseKind for HillSphere {
    fn min_resolution(&self) -> (usize, String) {
        (super::cells_for(4.0, self.l, self.vortex.r0), "4 cells per sphere radius".into())
    }

    fn problem(&self, n: usize, n_pc: usize) -> Result<Problem> {
        let mesh = Mesh::new([n, n, n], [self.l; 3], [Boundary::Periodic; 3])?;
        let (c, r0, ti, to) = (0.5 * self.l, self.vortex.r0, self.t_in, self.t_out);
        let inside = move |p: [f64; 3]| (p[0] - c).powi(2) + (p[1] - c).powi(2) + (p[2] - c).powi(2) < r0 * r0;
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

    fn advective_speed(&self) -> f64 {
        1.5 * self.vortex.u
    }

    fn interface_distance(&self, p: [f64; 3]) -> Option<f64> {
        Some((self.polar(p).0 - self.vortex.r0).abs())
    }

    fn delta_t(&self) -> f64 {
        (self.t_in - self.t_out).abs()
    }

    fn phase_names(&self) -> Vec<String> {
        vec![format!("{}_inside", self.inside.name), format!("{}_outside", self.outside.name)]
    }

    fn phase0_mean_reference(&self, t: f64) -> Option<Result<f64>> {
        Some(if t == 0.0 { Ok(self.t_in) } else { self.fem_mean(t) })
    }

    fn mid_plane(&self) -> bool {
        true
    }

    fn phase0_mean_curves(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        ["FEM (reference)", "conduction, surface at T_out", "Kronig-Brink, surface at T_out"]
            .iter()
            .enumerate()
            .map(|(k, name)| (name.to_string(), self.cooling.iter().map(|c| (c[0], c[k + 1])).collect()))
            .collect()
    }
}

impl GivenFlow for HillSphere {
    fn at(&self, mesh: &Mesh, t: f64, _dt: f64) -> Flow {
        let mut f = self.faces(mesh);
        f.time = t;
        f
    }
}

impl Reference for HillSphere {
    fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
        let (r, th) = self.polar(p);
        let ph = usize::from(r >= self.vortex.r0);
        if t == 0.0 {
            return Ok(if ph == 0 { self.t_in } else { self.t_out });
        }
        let Some(grids) = self.table.by_time.iter().find(|(k, _)| (f64::from_bits(**k) - t).abs() <= 1e-9 * t) else {
            bail!(
                "{}: no FEM solution at t = {t} s (it holds t = {:?} s; key `time.outputs`)",
                self.fem.display(),
                self.table.by_time.keys().map(|k| f64::from_bits(*k)).collect::<Vec<_>>()
            );
        };
        Ok(grids.1[ph].at(r, th))
    }

    fn every_step(&self) -> bool {
        false
    }
}

/// `[setup]` of a `hill-sphere` case file, for the case-file reference ([`super::keys`]).
pub fn keys_table() -> KeyTable {
    KeyTable { table: "[setup]", kinds: "hill-sphere", fields: super::keys::fields::<Setup>(), keys: SETUP_KEYS }
}

// src/cases/hill_sphere.rs: Setup ([setup] of a case with case.kind = "hill-sphere"); deny_unknown_fields, no renames, no flatten.
const SETUP_KEYS: &[Key] = &[
    Key { name: "length", unit: "m", default: "required", meaning: "side of the periodic cube with the sphere at its centre; must be finite and positive" },
    Key { name: "radius", unit: "m", default: "required", meaning: "sphere radius R; must be finite, positive and below length / 2" },
    Key { name: "speed", unit: "m/s", default: "required", meaning: "uniform stream U along +z far from the sphere (Hill vortex inside, potential flow outside); must be finite and positive" },
    Key { name: "window", unit: "m", default: "required", meaning: "two radii where the disturbance window starts to fall from 1 and reaches 0; finite with radius <= window[0] < window[1] <= length / 2" },
    Key { name: "inside", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the sphere phase; must exist" },
    Key { name: "outside", unit: "", default: "required", meaning: "name of the [materials.NAME] table of the surrounding phase; must exist" },
    Key { name: "t_inside", unit: "K", default: "required", meaning: "initial temperature inside the sphere; must be finite and differ from t_outside" },
    Key { name: "t_outside", unit: "K", default: "required", meaning: "initial temperature outside the sphere; must be finite and differ from t_inside" },
    Key { name: "fem_reference", unit: "", default: "required", meaning: "FEM polar-grid reference CSV (reference/fem_hill_sphere.py) relative to the case file; params must match, cover both phases, and hold every output time" },
    Key { name: "fem_cooling", unit: "", default: "required", meaning: "FEM cooling-curve CSV (sphere mean temperature) relative to the case file; params must match, times increasing, holding every output time" },
];

#[cfg(test)]
mod tests {
    use super::*;

    fn vortex() -> Vortex {
        Vortex { r0: 0.01, u: 0.035, window: [0.02, 0.03] }
    }

    fn case() -> HillSphere {
        let m = |name: &str, rho, k, c| Material { name: name.into(), rho, k, c };
        HillSphere {
            l: 0.06,
            vortex: vortex(),
            inside: m("air", 1.2, 0.026, 1000.0),
            outside: m("water", 1000.0, 0.6, 4200.0),
            t_in: 500.0,
            t_out: 300.0,
            fem: PathBuf::from("none"),
            table: Polar::default(),
            cooling: Vec::new(),
        }
    }

    /// Hill's vortex meets the potential flow continuously, tangent to the sphere; at the
    /// centre the gas runs back at 3U/2, on the equator at 3U/2 forwards.
    #[test]
    fn velocity_is_continuous_and_tangent_on_the_sphere() {
        let v = vortex();
        for k in 0..40 {
            let th = PI * (k as f64 + 0.5) / 40.0;
            let n = [th.sin() * 0.6, th.sin() * 0.8, th.cos()];
            let at = |r: f64| v.velocity([r * n[0], r * n[1], r * n[2]], true);
            let (a, b) = (at(0.01 * (1.0 - 1e-12)), at(0.01 * (1.0 + 1e-12)));
            for c in 0..3 {
                assert!((a[c] - b[c]).abs() < 1e-9, "{th}: {a:?} {b:?}");
            }
            let un = a[0] * n[0] + a[1] * n[1] + a[2] * n[2];
            assert!(un.abs() < 1e-12, "u.n = {un}");
            let speed = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            assert!((speed - 1.5 * 0.035 * th.sin()).abs() < 1e-12, "{speed}");
        }
        assert!((v.velocity([0.0; 3], true)[2] + 1.5 * 0.035).abs() < 1e-15);
        assert!((v.velocity([0.01 - 1e-13, 0.0, 0.0], true)[2] - 1.5 * 0.035).abs() < 1e-9);
    }

    /// The window leaves the flow exact inside `window[0]` and uniform beyond `window[1]`.
    #[test]
    fn window_is_exact_inside_and_uniform_outside() {
        let v = vortex();
        for p in [[0.015, 0.0, 0.01], [0.0, 0.005, -0.019], [0.002, 0.003, 0.0]] {
            assert_eq!(v.velocity(p, true), v.velocity(p, false));
        }
        for p in [[0.03, 0.0, 0.0], [0.02, 0.02, 0.02], [0.0, 0.0, -0.031]] {
            assert_eq!(v.velocity(p, true), [0.0, 0.0, 0.035]);
        }
    }

    /// Every cell's net face flux is zero to round-off, the periodic faces agree, no flux
    /// crosses the x faces (the stream is along z), and each z face's flux converges to the
    /// closed-form velocity's mean over that face (composite 3-point Gauss, 4 x 4 squares).
    #[test]
    fn faces_are_divergence_free_and_converge() {
        use crate::cases::CaseKind;
        let hs = case();
        let mut errors = Vec::new();
        for n in [12, 24, 48] {
            let p = hs.problem(n, 1).unwrap();
            let f = hs.faces(&p.mesh);
            assert!(f.max_divergence() < 1e-12, "n = {n}: {}", f.max_divergence());
            assert!(f.u.index_axis(ndarray::Axis(0), 0).iter().all(|&u| u.abs() < 1e-15));
            let h = p.mesh.dx(0);
            let mut e: f64 = 0.0;
            for ((i, j, k), w) in f.w.indexed_iter() {
                let mut mean = 0.0;
                for (a, b) in (0..4).flat_map(|a| (0..4).map(move |b| (a, b))) {
                    for &(sx, wx) in &GAUSS3 {
                        for &(sy, wy) in &GAUSS3 {
                            let x = (i as f64 + (a as f64 + 0.5 + sx) / 4.0) * h - 0.03;
                            let y = (j as f64 + (b as f64 + 0.5 + sy) / 4.0) * h - 0.03;
                            mean += wx * wy / 16.0 * hs.vortex.velocity([x, y, k as f64 * h - 0.03], true)[2];
                        }
                    }
                }
                e = e.max((w - mean).abs());
            }
            errors.push(e);
        }
        // measured 4.9e-5, 3.1e-5, 1.1e-5 m/s (order 1.46 from 24 to 48; where the largest
        // difference sits was not located)
        let order = (errors[1] / errors[2]).log2();
        assert!(order > 1.2 && errors[2] < 5e-4 * 0.035, "{errors:?}: order {order}");
    }

    use crate::cases::fixture::{committed, Fixture};

    fn refusal(edit: impl Fn(&str, String) -> String + 'static) -> String {
        let fx = Fixture::new(edit);
        format!("{:#}", fx.load("hill_sphere.toml", None).err().expect("refused"))
    }

    /// The committed reference loads; its values at the sphere's centre and far outside are
    /// those of the FEM table, and a time it lacks is an error naming the file and the time.
    #[test]
    fn committed_reference_loads_and_refuses_an_untabulated_time() {
        let fx = Fixture::new(|_, t| t);
        let case = fx.load("hill_sphere.toml", None).unwrap();
        let r = case.kind.reference().unwrap();
        // the table's own rows at t = 0.6 s: T = 308.782477 K at r = 0 (phase 0), and the
        // cooling curve's mean 314.0755591 K (reference/data/hill_sphere_*.csv)
        let centre = r.exact([0.03, 0.03, 0.03], 0.6).unwrap();
        assert!((centre - 308.782477).abs() < 1e-6, "{centre}");
        assert!((r.exact([0.001, 0.001, 0.001], 0.6).unwrap() - 300.0).abs() < 1e-3);
        let e = r.exact([0.03, 0.03, 0.03], 0.45).expect_err("no t = 0.45 s").to_string();
        assert!(e.contains("hill_sphere_fem.csv") && e.contains("t = 0.45 s"), "{e}");
        let m = case.kind.phase0_mean_reference(0.6).unwrap().unwrap();
        assert!((m - 314.0755591).abs() < 1e-6, "{m}");
    }

    /// A table made with other parameters, or that does not record one, is refused naming the
    /// key; so is a cooling curve made with other parameters.
    #[test]
    fn tables_made_with_other_parameters_are_refused() {
        let e = refusal(|name, t| {
            if name == "hill_sphere_fem.csv" {
                t.replace("# param setup.speed = 0.035", "# param setup.speed = 0.04")
            } else {
                t
            }
        });
        assert!(e.contains("hill_sphere_fem.csv was made with `setup.speed` = 0.04"), "{e}");
        let e =
            refusal(
                |name, t| {
                    if name == "hill_sphere_cooling.csv" {
                        t.replace("# param setup.radius = 0.01\n", "")
                    } else {
                        t
                    }
                },
            );
        assert!(e.contains("hill_sphere_cooling.csv") && e.contains("does not record key `setup.radius`"), "{e}");
    }

    /// A row that breaks the polar grid, or a value that is not a number, is refused naming the
    /// file and the line.
    #[test]
    fn broken_tables_are_refused() {
        let text = committed("reference/data/hill_sphere_fem.csv");
        // a row of the second radius of a block: the first radius's rows set the theta grid
        let first = text.lines().position(|l| l.starts_with("0.3,1,")).unwrap();
        let (no, line) = text.lines().enumerate().skip(first).filter(|(_, l)| l.starts_with("0.3,1,")).nth(45).unwrap();
        let fields: Vec<&str> = line.split(',').collect();
        let moved = format!("{},{},{},{},{}", fields[0], fields[1], fields[2], "0.5", fields[4]);
        let (line, moved) = (line.to_string(), moved.clone());
        let e = refusal(move |name, t| if name == "hill_sphere_fem.csv" { t.replacen(&line, &moved, 1) } else { t });
        assert!(e.contains(&format!("line {}:", no + 1)) && e.contains("breaks the grid"), "{e}");
        let line = text.lines().find(|l| l.starts_with("0.6,0,")).unwrap().to_string();
        let nan = format!("{},NaN", line.rsplit_once(',').unwrap().0);
        let e = refusal(move |name, t| if name == "hill_sphere_fem.csv" { t.replacen(&line, &nan, 1) } else { t });
        assert!(e.contains("hill_sphere_fem.csv") && e.contains("`t_K`"), "{e}");
    }

    #[test]
    fn polar_grid_interpolates_bilinearly_and_clamps() {
        let g = Grid { r: vec![0.0, 1.0], theta: vec![0.0, PI], t: vec![1.0, 2.0, 3.0, 5.0] };
        assert_eq!(g.at(0.5, 0.0), 2.0);
        assert_eq!(g.at(1.0, PI), 5.0);
        assert_eq!(g.at(0.5, 0.5 * PI), 2.75);
        assert_eq!(g.at(2.0, PI), 5.0);
    }
}
