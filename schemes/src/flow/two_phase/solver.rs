//! The two-phase incompressible step: VOF transport, mass-consistent momentum, implicit
//! viscosity, balanced-force surface tension and gravity, variable-density projection.
//!
//! # Equations
//!
//! ```text
//! d(rho u)/dt + div(rho u u) = -grad p + div(mu (grad u + grad u^T)) + sigma kappa grad f + (rho - rho_ref) g
//! div u = 0,    df/dt + u . grad f = 0,
//! rho = f rho_1 + (1 - f) rho_2,    mu = f mu_1 + (1 - f) mu_2,
//! ```
//!
//! `f` the volume fraction of fluid 1 (the drop or bubble), `rho` [kg/m^3], `mu` [Pa s],
//! `sigma` [N/m], `kappa` [1/m] (positive where fluid 1 is convex), `g` [m/s^2] and `p` [Pa]
//! the pressure less the hydrostatic `rho_ref g . x`. `rho_ref` is the volume mean of `rho`
//! (constant, since the volume of each fluid is): on a periodic box the body force
//! `(rho - rho_ref) g` then has zero sum, the only way gravity can act there; between walls it
//! is gravity with a hydrostatic part moved into `p`. The viscosity is the arithmetic mean of
//! the fractions, the face density the arithmetic mean of the two cells'.
//!
//! # One step `dt` from `(f^n, u^n)`, `D u^n = 0`
//!
//! 1. `f^{n+1}`: Weymouth–Yue geometric VOF advection in `u^n` ([`super::vof`]); with the
//!    particle phase ([`Phase::Particles`]), the particles moved in `u^n` and `f^{n+1}` their
//!    colour function ([`super::particle_phase`]).
//! 2. Momentum: the face densities of `f^n` and the face velocities advected together with the
//!    same mass fluxes in `u^n` ([`super::momentum`]): `u^a = (rho u)^* / rho^*`.
//! 3. Viscosity, backward Euler with the densities and viscosities of `f^{n+1}`
//!    ([`super::viscosity`]): `rho^{n+1} (u^v - u^a) / dt = V(u^v)`.
//! 4. Forces on the faces, both in the projection so that they meet the pressure gradient on
//!    the same stencil (balanced force; Francois et al. 2006, "A balanced-force algorithm for
//!    continuous and sharp interfacial surface tension models within a volume tracking
//!    framework", J. Comput. Phys. 213, 141–173):
//!    `u^* = u^v + dt [sigma kappa_f (f_c - f_{c - e_a}) / h + (rho_f - rho_ref) g_a] / rho_f`,
//!    `kappa_f` the mean of the two cells' height-function curvatures ([`super::curvature`];
//!    one of them where only one is defined); with the particle phase, the curvature of their
//!    colour smoothed over `h_k` ([`super::colour_curvature`]).
//! 5. Projection: `D (G p / rho_f) = D u^* / dt` by multigrid-preconditioned CG
//!    ([`super::multigrid`]), `u^{n+1} = u^* - dt G p / rho_f`; wall faces stay zero.
//!
//! A static drop whose height-function curvature is exact is in discrete equilibrium: `p =
//! sigma kappa f` makes `G p / rho_f` cancel the surface-tension term face by face, so spurious
//! currents come only from the curvature's error (the static-drop test measures them).
//!
//! # Time step
//!
//! [`TwoPhase::stable_dt`]: the least of the Courant limit `cfl h / sum_a max|u_a|` (which
//! keeps every face's VOF Courant number `|u| dt / h <= cfl <= 1/2` and the momentum's
//! density positive) and the capillary limit `sqrt((rho_1 + rho_2) h^3 / (4 pi sigma))`
//! (Brackbill, Kothe & Zemach 1992, J. Comput. Phys. 100, 335–354), times `capillary_factor`
//! (default 1); viscosity is implicit and sets no limit.

use super::colour_curvature::colour_curvature;
use super::curvature::{curvature_on, CurvatureCells, CurvatureField};
use super::grid::Grid;
use super::multigrid::VariablePoisson;
use super::particle_phase::{ParticlePhase, ParticlePhaseOptions};
use super::viscosity::ViscousSolver;
use super::{momentum, refine, vof};
use crate::SchemeError;
use std::time::Instant;

/// One fluid's properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluid {
    /// Density [kg/m^3].
    pub rho: f64,
    /// Dynamic viscosity [Pa s].
    pub mu: f64,
}

/// What carries the phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Phase {
    /// The geometric VOF ([`super::vof`]) and height-function curvature ([`super::curvature`]).
    #[default]
    Vof,
    /// Particles with a phase indicator ([`super::particle_phase`]): `f` is their colour
    /// function, the curvature that of the smoothed colour ([`super::colour_curvature`]).
    Particles(ParticlePhaseOptions),
}

/// The physical and numerical parameters of a two-phase run.
#[derive(Clone, Debug, PartialEq)]
pub struct TwoPhaseParams {
    /// Fluid 1 (`f = 1`: the drop or bubble).
    pub inner: Fluid,
    /// Fluid 2 (`f = 0`).
    pub outer: Fluid,
    /// Surface tension [N/m].
    pub sigma: f64,
    /// Gravity [m/s^2].
    pub gravity: [f64; 3],
    /// Courant number of [`TwoPhase::stable_dt`] (at most 1/2).
    pub cfl: f64,
    /// Largest step [s] (`f64::INFINITY` for none).
    pub dt_max: f64,
    /// Pressure solve: largest residual of `D u^{n+1}` [1/s] accepted, relative to `1 / dt`.
    pub divergence_tol: f64,
    /// Viscous solve: largest velocity residual accepted [m/s].
    pub viscous_tol: f64,
    /// The uncut cells that get a curvature ([`CurvatureCells`]).
    pub curvature_cells: CurvatureCells,
    /// The capillary limit of [`TwoPhase::stable_dt`] times this (1: Brackbill's; `sqrt 2`:
    /// Basilisk's `sqrt(rho_m h^3 / (pi sigma))` with `rho_m` the mean density), in `(0, 2]`.
    pub capillary_factor: f64,
    /// What carries the phase (default the VOF).
    pub phase: Phase,
}

/// Wall time of each part of a step [s].
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepTimes {
    pub vof: f64,
    pub curvature: f64,
    pub momentum: f64,
    pub viscous: f64,
    pub pressure: f64,
}

impl StepTimes {
    /// Sum of the parts [s].
    pub fn total(&self) -> f64 {
        self.vof + self.curvature + self.momentum + self.viscous + self.pressure
    }
    /// Add another step's times.
    pub fn add(&mut self, o: &StepTimes) {
        self.vof += o.vof;
        self.curvature += o.curvature;
        self.momentum += o.momentum;
        self.viscous += o.viscous;
        self.pressure += o.pressure;
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Step [s].
    pub dt: f64,
    /// Time after the step [s].
    pub time: f64,
    /// Conjugate-gradient iterations of the pressure solve.
    pub pressure_iterations: usize,
    /// Conjugate-gradient iterations of the viscous solve.
    pub viscous_iterations: usize,
    /// Largest `|D u| dt` after the projection (a Courant-like number).
    pub divergence: f64,
    /// Volume fraction clipped by the VOF step, in cell volumes.
    pub clipped: f64,
    /// With the particle phase: cells no particle's support reached, given the curvature's
    /// colour ([`super::particle_phase`]).
    pub voids: usize,
    /// Faces with a jump in `f` but no defined curvature on either side.
    pub unsupported_faces: usize,
    /// Wall time of each part.
    pub times: StepTimes,
}

/// What a [`TwoPhase`] carries from one step to the next, for a checkpoint: its grid (refined
/// or not), the fractions, face velocities and pressure (the next projection's first guess),
/// the reference density, time and step count, and the last step's curvature. The solvers'
/// work arrays and coefficients are set anew at every step, the parameters are the run's.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct TwoPhaseState {
    pub grid: Grid,
    pub f: Vec<f64>,
    pub u: [Vec<f64>; 3],
    pub p: Vec<f64>,
    pub rho_ref: f64,
    pub time: f64,
    pub steps: usize,
    pub kappa: Vec<f64>,
    pub kappa_defined: Vec<bool>,
    /// The particles that carry the phase, with `phase = "particles"`.
    #[serde(default)]
    pub particles: Option<ParticlePhase>,
}

/// The two-phase solver's state.
pub struct TwoPhase {
    grid: Grid,
    params: TwoPhaseParams,
    f: Vec<f64>,
    u: [Vec<f64>; 3],
    p: Vec<f64>,
    rho_ref: f64,
    time: f64,
    steps: usize,
    poisson: VariablePoisson,
    viscous: ViscousSolver,
    kappa: CurvatureField,
    particles: Option<ParticlePhase>,
}

impl TwoPhase {
    /// Fluids at rest with volume fraction `f` (fluid 1) on `grid`. With the particle phase
    /// the particles are seeded from `f` and the fraction becomes their colour function.
    pub fn new(grid: &Grid, params: TwoPhaseParams, f: Vec<f64>) -> Result<Self, SchemeError> {
        let n = grid.len();
        if f.len() != n {
            return Err(SchemeError::Setup(format!("two-phase: {} volume fractions for {n} cells", f.len())));
        }
        if let Some(c) = f.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Err(SchemeError::Setup(format!(
                "two-phase: volume fraction {} at cell {:?} is not in [0, 1]",
                f[c],
                grid.cell(c)
            )));
        }
        for (name, fl) in [("inner", params.inner), ("outer", params.outer)] {
            if !(fl.rho.is_finite() && fl.rho > 0.0 && fl.mu.is_finite() && fl.mu >= 0.0) {
                return Err(SchemeError::Setup(format!(
                    "two-phase: {name} fluid needs rho > 0 and mu >= 0, got {fl:?}"
                )));
            }
        }
        if !(params.sigma.is_finite() && params.sigma >= 0.0) || params.gravity.iter().any(|g| !g.is_finite()) {
            return Err(SchemeError::Setup("two-phase: sigma must be >= 0 and gravity finite".into()));
        }
        if !(params.cfl > 0.0 && params.cfl <= 0.5) {
            return Err(SchemeError::Setup(format!("two-phase: cfl must be in (0, 1/2], got {}", params.cfl)));
        }
        if [params.dt_max, params.divergence_tol, params.viscous_tol].iter().any(|v| v.is_nan() || *v <= 0.0) {
            return Err(SchemeError::Setup("two-phase: dt_max and the tolerances must be positive".into()));
        }
        for a in grid.dims()..3 {
            if params.gravity[a] != 0.0 {
                return Err(SchemeError::Setup(format!("two-phase: gravity along axis {a}, which a 2D grid lacks")));
            }
        }
        let (f, particles) = match params.phase {
            Phase::Vof => (f, None),
            Phase::Particles(opts) => {
                let pp = ParticlePhase::seed(grid, &f, opts)?;
                (pp.colour(grid)?.0, Some(pp))
            }
        };
        let rho_ref = f.iter().map(|&v| v * params.inner.rho + (1.0 - v) * params.outer.rho).sum::<f64>() / n as f64;
        Ok(TwoPhase {
            grid: grid.clone(),
            params,
            f,
            u: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            p: vec![0.0; n],
            rho_ref,
            time: 0.0,
            steps: 0,
            poisson: VariablePoisson::new(grid)?,
            viscous: ViscousSolver::new(grid),
            kappa: CurvatureField::new(grid),
            particles,
        })
    }

    /// The state refined by 2 in every moving axis ([`super::refine`]): same parameters,
    /// time and step count, the fractions split by their PLIC planes, the face velocities
    /// carried so that each fine cell keeps its parent's divergence.
    pub fn refined(&self) -> Result<Self, SchemeError> {
        if self.particles.is_some() {
            return Err(SchemeError::Setup("two-phase: a particle-phase state cannot be refined".into()));
        }
        let grid = refine::refined_grid(&self.grid)?;
        let f = refine::refine_fraction(&self.grid, &self.f)?;
        let mut next = TwoPhase::new(&grid, self.params.clone(), f)?;
        next.u = refine::refine_velocity(&self.grid, &self.u)?;
        next.p = refine::inject(&self.grid, &self.p)?;
        next.time = self.time;
        next.steps = self.steps;
        Ok(next)
    }

    /// The state a checkpoint keeps ([`TwoPhaseState`]).
    pub fn state(&self) -> TwoPhaseState {
        TwoPhaseState {
            grid: self.grid.clone(),
            f: self.f.clone(),
            u: self.u.clone(),
            p: self.p.clone(),
            rho_ref: self.rho_ref,
            time: self.time,
            steps: self.steps,
            kappa: self.kappa.kappa.clone(),
            kappa_defined: self.kappa.defined.clone(),
            particles: self.particles.clone(),
        }
    }

    /// The solver of `params` that [`Self::state`] gave `s`: its later steps are those the
    /// solver would have taken, bit for bit. Refuses a bad grid or arrays of another size.
    pub fn from_state(params: TwoPhaseParams, s: TwoPhaseState) -> Result<Self, SchemeError> {
        let grid = Grid::new(s.grid.n, s.grid.h, s.grid.bc)?;
        let n = grid.len();
        let sizes =
            [("f", s.f.len()), ("p", s.p.len()), ("kappa", s.kappa.len()), ("kappa_defined", s.kappa_defined.len())];
        for (name, len) in sizes.into_iter().chain(s.u.iter().map(|u| ("u", u.len()))) {
            if len != n {
                return Err(SchemeError::Setup(format!("two-phase state: `{name}` holds {len} values for {n} cells")));
            }
        }
        match (&params.phase, &s.particles) {
            (Phase::Vof, None) => {}
            (Phase::Particles(_), Some(pp)) => pp.check(&grid)?,
            (Phase::Vof, Some(_)) => {
                return Err(SchemeError::Setup("two-phase state: it holds particles but the phase is the VOF".into()))
            }
            (Phase::Particles(_), None) => {
                return Err(SchemeError::Setup("two-phase state: the phase is the particles' but it holds none".into()))
            }
        }
        Ok(TwoPhase {
            particles: s.particles,
            poisson: VariablePoisson::new(&grid)?,
            viscous: ViscousSolver::new(&grid),
            kappa: CurvatureField { kappa: s.kappa, defined: s.kappa_defined },
            grid,
            params,
            f: s.f,
            u: s.u,
            p: s.p,
            rho_ref: s.rho_ref,
            time: s.time,
            steps: s.steps,
        })
    }

    pub fn grid(&self) -> &Grid {
        &self.grid
    }
    pub fn params(&self) -> &TwoPhaseParams {
        &self.params
    }
    /// The particles that carry the phase (`phase = "particles"`).
    pub fn particle_phase(&self) -> Option<&ParticlePhase> {
        self.particles.as_ref()
    }
    /// Volume fraction of fluid 1 per cell (the particles' colour with the particle phase).
    pub fn fraction(&self) -> &[f64] {
        &self.f
    }
    /// Face velocities [m/s] (grid layout).
    pub fn velocity(&self) -> &[Vec<f64>; 3] {
        &self.u
    }
    /// Pressure less the hydrostatic part of `rho_ref` [Pa], zero mean.
    pub fn pressure(&self) -> &[f64] {
        &self.p
    }
    /// The curvature of the last step [1/m].
    pub fn curvature(&self) -> &CurvatureField {
        &self.kappa
    }
    /// Time [s].
    pub fn time(&self) -> f64 {
        self.time
    }
    /// Steps taken.
    pub fn steps(&self) -> usize {
        self.steps
    }
    /// The reference density of the body force [kg/m^3].
    pub fn rho_ref(&self) -> f64 {
        self.rho_ref
    }

    /// Density of a cell with fraction `f` [kg/m^3].
    #[inline]
    fn rho_of(&self, f: f64) -> f64 {
        f * self.params.inner.rho + (1.0 - f) * self.params.outer.rho
    }

    /// Face densities of the fractions `f`: the mean of the two cells' (a wall face takes its
    /// one cell's; no solve uses it).
    fn face_density(&self, f: &[f64]) -> [Vec<f64>; 3] {
        let g = &self.grid;
        let mut rho = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
        for (a, r) in rho.iter_mut().enumerate().take(g.dims()) {
            for (c, out) in r.iter_mut().enumerate() {
                let fl = g.neighbour(c, a, -1).map_or(f[c], |l| 0.5 * (f[l] + f[c]));
                *out = self.rho_of(fl);
            }
        }
        if g.dims() == 2 {
            rho[2] = vec![self.rho_of(0.5); g.len()];
        }
        rho
    }

    /// The largest stable step [s] (module docs), at most `dt_max`.
    pub fn stable_dt(&self) -> f64 {
        let h = self.grid.h;
        let speed: f64 = (0..self.grid.dims()).map(|a| self.u[a].iter().fold(0.0f64, |m, v| m.max(v.abs()))).sum();
        let conv = if speed > 0.0 { self.params.cfl * h / speed } else { f64::INFINITY };
        let cap = if self.params.sigma > 0.0 {
            self.params.capillary_factor
                * ((self.params.inner.rho + self.params.outer.rho) * h.powi(3)
                    / (4.0 * std::f64::consts::PI * self.params.sigma))
                    .sqrt()
        } else {
            f64::INFINITY
        };
        conv.min(cap).min(self.params.dt_max)
    }

    /// Largest `|D u|` over the cells [1/s].
    pub fn max_divergence(&self) -> f64 {
        let g = &self.grid;
        (0..g.len()).map(|c| divergence(g, &self.u, c).abs()).fold(0.0, f64::max)
    }

    /// Advance by `dt` [s] (module docs).
    pub fn step(&mut self, dt: f64) -> Result<StepReport, SchemeError> {
        self.step_recording(dt, None)
    }

    /// [`Self::step`], appending the VOF's sweeps of the step to `sweeps` (in the order swept)
    /// for what moves with the interface ([`crate::mesh::PhaseStep`]): the step's fractions moved from
    /// [`Self::fraction`] before it to [`Self::fraction`] after it in the face velocities
    /// [`Self::velocity`] had before it.
    pub fn step_recording(&mut self, dt: f64, sweeps: Option<&mut Vec<vof::Sweep>>) -> Result<StepReport, SchemeError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SchemeError::Setup(format!("two-phase: step {dt} must be positive")));
        }
        let g = self.grid.clone();
        let n = g.len();
        let dims = g.dims();
        let mut times = StepTimes::default();
        let adv = self.u.clone();
        let rho_old = self.face_density(&self.f);

        // 1. interface
        let t0 = Instant::now();
        let mut voids = 0;
        let clipped = match &mut self.particles {
            None => vof::advect(&g, &mut self.f, &adv, dt, self.steps, sweeps)?.clipped,
            Some(pp) => {
                if sweeps.is_some() {
                    return Err(SchemeError::Setup("two-phase: the particle phase has no VOF sweeps to record".into()));
                }
                pp.advance(&g, &adv, dt)?;
                (self.f, voids) = pp.colour(&g)?;
                0.0
            }
        };
        times.vof = t0.elapsed().as_secs_f64();

        // 2. momentum with the mass fluxes of the old densities
        let t0 = Instant::now();
        let mut rho_t = rho_old;
        momentum::advect(&g, &mut rho_t, &mut self.u, &adv, dt)?;
        times.momentum = t0.elapsed().as_secs_f64();

        // 3. implicit viscosity with the new densities and viscosities
        let t0 = Instant::now();
        let rho = self.face_density(&self.f);
        let mu: Vec<f64> =
            self.f.iter().map(|&v| v * self.params.inner.mu + (1.0 - v) * self.params.outer.mu).collect();
        let mut rhs = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for a in 0..dims {
            for c in 0..n {
                rhs[a][c] = rho[a][c] / dt * self.u[a][c];
            }
        }
        let vstats = self.viscous.solve(&mu, &rho, dt, &rhs, &mut self.u, self.params.viscous_tol, 500)?;
        times.viscous = t0.elapsed().as_secs_f64();

        // 4. surface tension and gravity on the faces
        let t0 = Instant::now();
        let mut unsupported = 0;
        if self.params.sigma > 0.0 {
            if let Some(pp) = &self.particles {
                colour_curvature(&g, &pp.curvature_colour(&g)?, &mut self.kappa);
            } else {
                curvature_on(&g, &self.f, self.params.curvature_cells, &mut self.kappa)?;
            }
        }
        times.curvature = t0.elapsed().as_secs_f64();
        let t0 = Instant::now();
        let h = g.h;
        for a in 0..dims {
            for c in 0..n {
                let cc = g.cell(c);
                let Some(l) = g.offset(cc, a, -1).map(|x| g.idx_of(x)) else {
                    continue; // a wall face
                };
                let mut force = (rho[a][c] - self.rho_ref) * self.params.gravity[a];
                let df = self.f[c] - self.f[l];
                if self.params.sigma > 0.0 && df != 0.0 {
                    let (dl, dr) = (self.kappa.defined[l], self.kappa.defined[c]);
                    let k = match (dl, dr) {
                        (true, true) => 0.5 * (self.kappa.kappa[l] + self.kappa.kappa[c]),
                        (true, false) => self.kappa.kappa[l],
                        (false, true) => self.kappa.kappa[c],
                        (false, false) => {
                            unsupported += 1;
                            0.0
                        }
                    };
                    force += self.params.sigma * k * df / h;
                }
                self.u[a][c] += dt * force / rho[a][c];
            }
        }

        // 5. projection
        let beta: [Vec<f64>; 3] = [0, 1, 2].map(|a| rho[a].iter().map(|r| 1.0 / r).collect());
        self.poisson.set_coefficients(&beta)?;
        let div: Vec<f64> = (0..n).map(|c| divergence(&g, &self.u, c) / dt).collect();
        let pstats = self.poisson.solve(&div, &mut self.p, self.params.divergence_tol / (dt * dt), 500)?;
        for a in 0..dims {
            for c in 0..n {
                if let Some(l) = g.neighbour(c, a, -1) {
                    self.u[a][c] -= dt * beta[a][c] * (self.p[c] - self.p[l]) / h;
                }
            }
        }
        times.pressure = t0.elapsed().as_secs_f64();
        self.time += dt;
        self.steps += 1;
        let divergence = (0..n).map(|c| divergence(&g, &self.u, c).abs()).fold(0.0, f64::max) * dt;
        if !divergence.is_finite() {
            return Err(SchemeError::Setup(format!("two-phase: the velocity is not finite after step {}", self.steps)));
        }
        Ok(StepReport {
            dt,
            time: self.time,
            pressure_iterations: pstats.iterations,
            viscous_iterations: vstats.iterations,
            divergence,
            clipped,
            voids,
            unsupported_faces: unsupported,
            times,
        })
    }
}

/// `(D u)_c = sum_a (u_a(c + e_a) - u_a(c)) / h` [1/s]; the high wall face is zero.
pub fn divergence(g: &Grid, u: &[Vec<f64>; 3], c: usize) -> f64 {
    let mut d = 0.0;
    for (a, ua) in u.iter().enumerate().take(g.dims()) {
        let hi = g.neighbour(c, a, 1).map_or(0.0, |r| ua[r]);
        d += hi - ua[c];
    }
    d / g.h
}

#[cfg(test)]
pub(crate) mod tests;
