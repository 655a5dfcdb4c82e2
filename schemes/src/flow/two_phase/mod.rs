//! Two-phase incompressible flow on a MAC grid: geometric VOF with PLIC, height-function
//! curvature, balanced-force surface tension, mass-consistent momentum, implicit viscosity and
//! a multigrid-preconditioned variable-density projection.
//!
//! One idea a file: [`grid`] (the MAC grid and its boundaries), [`vof`] (Weymouth–Yue PLIC
//! advection), [`curvature`] (height functions), [`momentum`] (mass-consistent momentum
//! advection), [`viscosity`] (the implicit stress operator), [`multigrid`] (the pressure
//! Poisson solver), [`solver`] (the step that joins them), [`refine`] (a state carried to a grid twice as fine), [`shapes`] (initial fractions), [`particle_phase`] (the phase carried by particles, the
//! colour function from them: `phase = "particles"`), [`colour_curvature`] (the curvature of
//! their smoothed colour),
//! [`diagnostics`] (volume, centroid, velocity, perimeter). [`step`] hands the schemes a step's velocities
//! and what it did to the phase ([`crate::mesh::PhaseStep`]: the fractions, the VOF's sweeps); the
//! heat carried by the VOF's fluxes is a transport scheme,
//! [`crate::finite_volume::two_phase`]. The flow benchmarks that verify it (Hysing's bubble, the static
//! drop, the 3D rising bubble) are `studies/flow/*.toml`.

// stencil code indexes several arrays by the same axis and cell: the index loops say it plainly
#![allow(clippy::needless_range_loop)]

pub mod colour_curvature;
pub mod curvature;
pub mod diagnostics;
pub mod grid;
pub mod momentum;
pub mod multigrid;
pub mod particle_phase;
pub mod pcg;
pub mod refine;
pub mod shapes;
pub mod solver;
pub mod step;
pub mod viscosity;
pub mod vof;

pub use grid::{Boundary, Grid};
pub use multigrid::{PoissonStats, VariablePoisson};
