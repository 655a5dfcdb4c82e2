//! The flow solvers whose face velocities carry the transport schemes. None is a transport
//! scheme: the schemes see a flow only as the face velocities of a [`crate::mesh::Flow`] and,
//! where the flow is two-phase, the [`crate::mesh::PhaseStep`] of its step.
//!
//! - [`ns2d`]: two-dimensional single-phase incompressible Navier–Stokes, the temporal mixing
//!   layer's flow (paper Sec. 3.4);
//! - [`two_phase`]: the 2D/3D two-phase solver (VOF, surface tension, variable density), the
//!   hot bubble's flow and the flow benchmarks';
//! - [`plic`]: the plane–cell geometry of the VOF.

pub mod ns2d;
pub mod plic;
pub mod two_phase;
