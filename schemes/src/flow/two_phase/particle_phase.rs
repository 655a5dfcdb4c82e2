//! The phase carried by point-mass particles: the two-phase flow's colour function from
//! particles that each carry a phase indicator `chi_i`, as the method paper's Sec. 2.1 (after
//! Wenzel & Garrick 2019, J. Comput. Phys. 387, 108835) proposes, beside the VOF of
//! [`super::vof`]. Parameter `phase = "particles"` of the flow ([`super::solver::Phase`]).
//!
//! # Seeding
//!
//! `s^d` particles per cell (`s = per_axis`, `d` the grid's dimension) on the sub-lattice at
//! `(m + 1/2) h / s`, `m = 0..s`, each of volume `V = h^d / s^d` [m^d]. A particle is of fluid 1
//! (`chi = 1`) where it lies in the part of its cell that the initial fraction's PLIC plane
//! gives fluid 1 (Youngs' normal of the 3x3(x3) block, the plane constant of the cell's
//! fraction, as [`super::vof`] reconstructs a donor); full and empty cells give all or none,
//! and a mixed cell with no normal gives all where `f >= 1/2`. So the particles' fluid-1 volume
//! is the fraction's to within a sub-cell per cut cell.
//!
//! # Colour function
//!
//! ```text
//! C_c = sum_i W(|x_c - X_i|, h_p) V chi_i  /  sum_i W(|x_c - X_i|, h_p) V            (1)
//! ```
//!
//! at every cell centre `x_c`, `W` the M4 spline ([`crate::kernel::ThermalKernel::TEXTBOOK`];
//! its normalisation cancels), `h_p = h_factor V^(1/d)` (`h_factor` 1.2 as the transport
//! scheme's), support `2 h_p`. The numerator is the paper's Eq. 2 with the phase indicator.
//! Dividing it by the same sum without the indicator (Shepard's normalisation; our choice)
//! makes `C` a convex combination of the `chi_i`: `0 <= C <= 1` exactly, and `C` is exactly 0
//! or 1 wherever the support holds one phase only. The numerator alone is `C` times the
//! particles' volume sum `phi_c = sum_i W V`, which moves with the particles' clumping (the
//! transport scheme's closure holds it within 3 % of its mean; without the closure it drifts
//! further) and would put density ripples of that size into the bulk of each fluid. A cell
//! that no particle's support reaches (a void the particles have opened: they follow the
//! interpolated velocity, which is not solenoidal inside a cell) takes the curvature's colour
//! (below), and the step reports how many did; a cell that no particle within `2 h_k` reaches
//! is an error.
//!
//! # The curvature's colour
//!
//! The particles' `chi` is a sampling of the phase at their spacing `h / s`, so (1) with `h_p`
//! is a staircase of that step, smoothed over about one spacing, and the curvature (a second
//! derivative, [`super::colour_curvature`]) of it is noise: on the static drop's disc at
//! seeding, with `s = 2`, its RMS error over the band `0.1 < C < 0.9` is 2.5 / R at 16 cells per
//! radius and 4.9 / R at 32. The curvature is therefore taken from (1) with a wider smoothing
//! length `h_k = curvature_smoothing h` (default 3 cells, our choice: of 0.6, 1, 1.5, 2 and 3 the
//! least RMS error of the seeded disc at 16 and 32 cells per radius, 0.16 / R and 0.32 / R;
//! 0.18 / R at 8, where 2 gives 0.15 / R). The error of a fixed `h_k / h` still grows with the
//! resolution (the staircase's step over `h_k^2`, relative to `1 / R`: `R / (s h)` over
//! `(h_k / h)^2`), so this curvature does not converge; docs/paper-notes.md §37 has the
//! measurements. The surface force takes the curvature of `h_k` and the jump of (1) with `h_p`
//! across each face.
//!
//! With `2 h_p > sqrt(d) h / 2` (`s <= 3` in 2D, `s <= 2` in 3D, with `h_factor = 1.2`) every
//! particle lies inside the support of its own cell's centre, so a particle of one fluid can
//! never sit in a cell wholly (`C = 0` or `1`) of the other: the particles' phase and the
//! flow's agree by construction ([`ParticlePhase::misplaced`] counts the exceptions).
//!
//! # Motion
//!
//! Eq. 3: `X += dt u_bar(X_mid)`, the explicit midpoint rule in the face velocities the step
//! starts from (those the VOF would move in), read by `interpolation`
//! ([`crate::particles::advect_midpoint`]), reflected at walls and wrapped on periodic axes.
//! The residual-velocity closure of Eq. 4 is not applied here: the particles follow the
//! interpolated flow.
//!
//! Mass: a particle's mass `rho_phase V` never changes and particles are neither made nor
//! lost, so each fluid's particle mass is kept exactly. The colour function's volume
//! `sum_c C_c h^d` is not a conserved quantity of (1); the flow benchmarks report its drift.
//!
//! # Cost and reproducibility
//!
//! The particles are binned by cell with a stable counting sort (cell order, then particle
//! order), and each cell centre gathers from the bins within `r = ceil(2 h_p / h + 1/2)` cells,
//! in a fixed order, in parallel over the cells: the bits do not depend on the thread count.

use super::grid::{Boundary, Grid};
use super::step::{flow_of, mesh_of};
use crate::flow::plic;
use crate::kernel::ThermalKernel;
use crate::particles::{advect_midpoint, Interpolation, Particles};
use crate::SchemeError;
use rayon::prelude::*;

/// The options of the particle phase.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticlePhaseOptions {
    /// Particles per cell along each axis `s` (1 to 4).
    pub per_axis: usize,
    /// Smoothing length over the particle spacing, `h_p / V^(1/d)`.
    pub h_factor: f64,
    /// How the particles read the face velocities.
    pub interpolation: Interpolation,
    /// Smoothing length of the curvature's colour over the cell size, `h_k / h` (module docs).
    pub curvature_smoothing: f64,
}

impl Default for ParticlePhaseOptions {
    fn default() -> Self {
        Self { per_axis: 2, h_factor: 1.2, interpolation: Interpolation::Trilinear, curvature_smoothing: 3.0 }
    }
}

/// Particles carrying the phase of a two-phase flow.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParticlePhase {
    /// Positions [m].
    pub x: Vec<[f64; 3]>,
    /// `chi_i`: 1 for fluid 1, 0 for fluid 2.
    pub chi: Vec<u8>,
    /// Particles per cell along each axis.
    pub per_axis: usize,
    /// Smoothing length [m].
    pub h_p: f64,
    /// Smoothing length of the curvature's colour [m].
    pub h_k: f64,
    /// How the particles read the face velocities (`"trilinear"`, `"raviart-thomas"`, `"solenoidal"`).
    pub interpolation: String,
}

fn interpolation_name(i: Interpolation) -> &'static str {
    match i {
        Interpolation::Trilinear => "trilinear",
        Interpolation::RaviartThomas => "raviart-thomas",
        Interpolation::Solenoidal => "solenoidal",
    }
}

fn interpolation_of(name: &str) -> Result<Interpolation, SchemeError> {
    match name {
        "trilinear" => Ok(Interpolation::Trilinear),
        "raviart-thomas" => Ok(Interpolation::RaviartThomas),
        "solenoidal" => Ok(Interpolation::Solenoidal),
        other => Err(SchemeError::Setup(format!("particle phase: unknown interpolation `{other}`"))),
    }
}

impl ParticlePhase {
    /// Particles seeded on `grid` with the phase of the fractions `f` (module docs).
    pub fn seed(grid: &Grid, f: &[f64], opts: ParticlePhaseOptions) -> Result<Self, SchemeError> {
        let s = opts.per_axis;
        if !(1..=4).contains(&s) {
            return Err(SchemeError::Setup(format!("particle phase: per_axis must be 1 to 4, got {s}")));
        }
        if !(opts.h_factor.is_finite() && opts.h_factor >= 0.5 && opts.h_factor <= 3.0) {
            return Err(SchemeError::Setup(format!(
                "particle phase: h_factor must be in [0.5, 3], got {}",
                opts.h_factor
            )));
        }
        if f.len() != grid.len() {
            return Err(SchemeError::Setup(format!("particle phase: {} fractions for {} cells", f.len(), grid.len())));
        }
        if !(opts.curvature_smoothing.is_finite() && (1.0..=4.0).contains(&opts.curvature_smoothing)) {
            return Err(SchemeError::Setup(format!(
                "particle phase: curvature_smoothing must be in [1, 4] cells, got {}",
                opts.curvature_smoothing
            )));
        }
        let d = grid.dims();
        let h = grid.h;
        let h_p = opts.h_factor * h / s as f64;
        let h_k = opts.curvature_smoothing * h;
        let reach = reach(grid, h_p.max(h_k));
        for a in 0..d {
            if grid.bc[a] == Boundary::Periodic && grid.n[a] < 2 * reach + 1 {
                return Err(SchemeError::Setup(format!(
                    "particle phase: periodic axis {a} has {} cells, fewer than the kernel's reach needs ({})",
                    grid.n[a],
                    2 * reach + 1
                )));
            }
        }
        let sub: Vec<[usize; 3]> = (0..s.pow(d as u32))
            .map(|m| {
                let mut o = [0; 3];
                let mut r = m;
                for oa in o.iter_mut().take(d) {
                    *oa = r % s;
                    r /= s;
                }
                o
            })
            .collect();
        let mut x = Vec::with_capacity(grid.len() * sub.len());
        let mut chi = Vec::with_capacity(x.capacity());
        for c in 0..grid.len() {
            let cell = grid.cell(c);
            let plane = plane_of(grid, f, cell);
            for o in &sub {
                let mut local = [0.5; 3];
                let mut p = grid.centre(cell);
                for a in 0..d {
                    local[a] = (o[a] as f64 + 0.5) / s as f64;
                    p[a] = (cell[a] as f64 + local[a]) * h;
                }
                chi.push(u8::from(plane.contains(local, d)));
                x.push(p);
            }
        }
        Ok(Self { x, chi, per_axis: s, h_p, h_k, interpolation: interpolation_name(opts.interpolation).into() })
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether there are no particles (never, once seeded).
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Volume of one particle [m^d] on `grid`.
    pub fn volume(&self, grid: &Grid) -> f64 {
        grid.cell_volume() / self.per_axis.pow(grid.dims() as u32) as f64
    }

    /// The particles' fluid-1 volume [m^d]: their number with `chi = 1` times their volume,
    /// constant by construction.
    pub fn inner_volume(&self, grid: &Grid) -> f64 {
        self.chi.iter().filter(|&&c| c == 1).count() as f64 * self.volume(grid)
    }

    /// Checks that these particles belong to `grid` (a restored state's).
    pub fn check(&self, grid: &Grid) -> Result<(), SchemeError> {
        interpolation_of(&self.interpolation)?;
        let per_cell = self.per_axis.pow(grid.dims() as u32);
        if self.x.len() != self.chi.len() || self.x.len() != grid.len() * per_cell {
            return Err(SchemeError::Setup(format!(
                "particle phase: {} positions and {} indicators for {} cells of {per_cell} particles",
                self.x.len(),
                self.chi.len(),
                grid.len()
            )));
        }
        let ext = grid.extent();
        if let Some(i) = self.x.iter().position(|p| (0..grid.dims()).any(|a| !(p[a] >= 0.0 && p[a] <= ext[a]))) {
            return Err(SchemeError::Setup(format!(
                "particle phase: particle {i} at {:?} is outside the grid",
                self.x[i]
            )));
        }
        Ok(())
    }

    /// Moves the particles by `dt` [s] in the face velocities `u` [m/s] (grid layout) (module
    /// docs, Motion).
    pub fn advance(&mut self, grid: &Grid, u: &[Vec<f64>; 3], dt: f64) -> Result<(), SchemeError> {
        let mesh = mesh_of(grid)?;
        let flow = flow_of(grid, &mesh, u, 0.0);
        let n = self.len();
        let mut p = Particles {
            x: self.x.iter().map(|p| p[0]).collect(),
            y: self.x.iter().map(|p| p[1]).collect(),
            z: self.x.iter().map(|p| p[2]).collect(),
            t: Vec::new(),
            volume: Vec::new(),
            heat_capacity: Vec::new(),
            phase: Vec::new(),
        };
        let mut residual = vec![[0.0; 3]; n];
        advect_midpoint(&mesh, &flow, dt, &mut p, &mut residual, 0.0, interpolation_of(&self.interpolation)?);
        for (i, x) in self.x.iter_mut().enumerate() {
            *x = [p.x[i], p.y[i], p.z[i]];
        }
        Ok(())
    }

    /// The colour function (1) at every cell centre of `grid`, and the number of cells that no
    /// particle's support reaches, which take the curvature's colour instead (module docs).
    pub fn colour(&self, grid: &Grid) -> Result<(Vec<f64>, usize), SchemeError> {
        let bins = Bins::new(grid, &self.x);
        let out: Vec<Option<f64>> =
            (0..grid.len()).into_par_iter().map(|c| self.gather(grid, &bins, grid.cell(c), self.h_p)).collect();
        let mut voids = 0;
        let mut colour = Vec::with_capacity(out.len());
        for (c, v) in out.into_iter().enumerate() {
            let v = match v {
                Some(v) => v,
                None => {
                    voids += 1;
                    self.gather(grid, &bins, grid.cell(c), self.h_k).ok_or_else(|| void(grid, c, self.h_k))?
                }
            };
            colour.push(v);
        }
        Ok((colour, voids))
    }

    /// The colour function (1) with the curvature's smoothing length `h_k` (module docs).
    pub fn curvature_colour(&self, grid: &Grid) -> Result<Vec<f64>, SchemeError> {
        self.smoothed(grid, self.h_k)
    }

    /// The colour function (1) with the smoothing length `h_s` [m] (at most `h_k`, the
    /// farthest the periodic axes were checked for at seeding); a cell no particle within
    /// `2 h_s` reaches is an error.
    pub fn smoothed(&self, grid: &Grid, h_s: f64) -> Result<Vec<f64>, SchemeError> {
        if !(h_s > 0.0 && h_s <= self.h_k.max(self.h_p)) {
            return Err(SchemeError::Setup(format!(
                "particle phase: smoothing length {h_s} m is not in (0, {}]",
                self.h_k.max(self.h_p)
            )));
        }
        let bins = Bins::new(grid, &self.x);
        let out: Vec<Option<f64>> =
            (0..grid.len()).into_par_iter().map(|c| self.gather(grid, &bins, grid.cell(c), h_s)).collect();
        out.into_iter().enumerate().map(|(c, v)| v.ok_or_else(|| void(grid, c, h_s))).collect()
    }

    /// (1) at the centre of `cell` with the smoothing length `h_s` [m]; `None` where no
    /// particle is within `2 h_s`.
    fn gather(&self, grid: &Grid, bins: &Bins, cell: [usize; 3], h_s: f64) -> Option<f64> {
        let d = grid.dims();
        let ext = grid.extent();
        let reach = reach(grid, h_s) as isize;
        let support2 = 4.0 * h_s * h_s;
        let xc = grid.centre(cell);
        let (mut num, mut den) = (0.0, 0.0);
        let w = 2 * reach + 1;
        for m in 0..w.pow(d as u32) {
            let mut o = [0isize; 3];
            let mut r = m;
            for oa in o.iter_mut().take(d) {
                *oa = r % w - reach;
                r /= w;
            }
            let Some(nb) = neighbour_cell(grid, cell, o) else { continue };
            for &i in bins.of(grid.idx_of(nb)) {
                let xi = self.x[i as usize];
                let mut r2 = 0.0;
                for a in 0..d {
                    let mut dx = xc[a] - xi[a];
                    if grid.bc[a] == Boundary::Periodic {
                        dx -= ext[a] * (dx / ext[a]).round();
                    }
                    r2 += dx * dx;
                }
                if r2 < support2 {
                    let wt = ThermalKernel::TEXTBOOK.w(r2.sqrt(), h_s);
                    den += wt;
                    if self.chi[i as usize] == 1 {
                        num += wt;
                    }
                }
            }
        }
        (den > 0.0).then(|| num / den)
    }

    /// Particles in a cell wholly of the other fluid by the colour `colour` (`C = 0` for a
    /// fluid-1 particle, `C = 1` for a fluid-2 one): zero by construction (module docs).
    pub fn misplaced(&self, grid: &Grid, colour: &[f64]) -> usize {
        self.x
            .iter()
            .zip(&self.chi)
            .filter(|(p, &chi)| {
                let cell: [usize; 3] =
                    std::array::from_fn(|a| ((p[a] / grid.h).floor().max(0.0) as usize).min(grid.n[a] - 1));
                let cv = colour[grid.idx_of(cell)];
                (chi == 1 && cv == 0.0) || (chi == 0 && cv == 1.0)
            })
            .count()
    }
}

/// The error of a cell `c` that no particle within `2 h_s` [m] reaches.
fn void(grid: &Grid, c: usize, h_s: f64) -> SchemeError {
    SchemeError::Setup(format!(
        "particle phase: no particle within {} m of cell {:?} (the particles left a void)",
        2.0 * h_s,
        grid.cell(c)
    ))
}

/// Cells the colour's gather reaches along each axis.
fn reach(grid: &Grid, h_p: f64) -> usize {
    (2.0 * h_p / grid.h + 0.5).ceil() as usize
}

/// The cell at offset `o` from `cell`: wrapped on periodic axes, `None` past a wall.
fn neighbour_cell(grid: &Grid, cell: [usize; 3], o: [isize; 3]) -> Option<[usize; 3]> {
    let mut out = cell;
    for a in 0..3 {
        let m = grid.n[a] as isize;
        let x = cell[a] as isize + o[a];
        out[a] = if grid.bc[a] == Boundary::Periodic {
            x.rem_euclid(m) as usize
        } else if (0..m).contains(&x) {
            x as usize
        } else {
            return None;
        };
    }
    Some(out)
}

/// The particles of each cell, in particle order (a stable counting sort).
struct Bins {
    start: Vec<usize>,
    order: Vec<u32>,
}

impl Bins {
    fn new(grid: &Grid, x: &[[f64; 3]]) -> Self {
        let cell_of = |p: &[f64; 3]| {
            let c: [usize; 3] = std::array::from_fn(|a| ((p[a] / grid.h).floor().max(0.0) as usize).min(grid.n[a] - 1));
            grid.idx_of(c)
        };
        let cells: Vec<usize> = x.iter().map(cell_of).collect();
        let mut start = vec![0usize; grid.len() + 1];
        for &c in &cells {
            start[c + 1] += 1;
        }
        for c in 0..grid.len() {
            start[c + 1] += start[c];
        }
        let mut next = start.clone();
        let mut order = vec![0u32; x.len()];
        for (i, &c) in cells.iter().enumerate() {
            order[next[c]] = i as u32;
            next[c] += 1;
        }
        Self { start, order }
    }

    fn of(&self, c: usize) -> &[u32] {
        &self.order[self.start[c]..self.start[c + 1]]
    }
}

/// The fluid-1 part of a cell at seeding: all, none, or the PLIC half-space.
enum Plane {
    All,
    None,
    Cut { m: [f64; 3], alpha: f64 },
}

impl Plane {
    /// Whether the point at `local` (cell units) is of fluid 1.
    fn contains(&self, local: [f64; 3], d: usize) -> bool {
        match self {
            Plane::All => true,
            Plane::None => false,
            Plane::Cut { m, alpha } => (0..d).map(|a| m[a] * local[a]).sum::<f64>() <= *alpha,
        }
    }
}

fn plane_of(grid: &Grid, f: &[f64], cell: [usize; 3]) -> Plane {
    let fc = f[grid.idx_of(cell)];
    if fc >= 1.0 {
        return Plane::All;
    }
    if fc <= 0.0 {
        return Plane::None;
    }
    let b = grid.block(f, cell);
    let half = if fc >= 0.5 { Plane::All } else { Plane::None };
    if grid.dims() == 2 {
        let b2: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| b[i][j][1]));
        let m = plic::youngs_normal_2d(&b2);
        if m == [0.0; 2] {
            return half;
        }
        Plane::Cut { m: [m[0], m[1], 0.0], alpha: plic::alpha_2d(m, fc) }
    } else {
        let m = plic::youngs_normal(&b);
        if m == [0.0; 3] {
            return half;
        }
        Plane::Cut { m, alpha: plic::alpha(m, fc) }
    }
}

#[cfg(test)]
mod tests;
