//! First-order upwind faces (Courant, Isaacson & Rees 1952, Comm. Pure Appl. Math. 5, 243).
//!
//! ```text
//! q_f = q_{i-1}   (u_f >= 0),      q_f = q_i   (u_f < 0)
//! ```
//!
//! for face `f` between cells `i-1` and `i`. Order 1. With a divergence-free flow its
//! forward-Euler step is a convex combination of the cell and its upwind neighbours up to the
//! limit of [`super::stable_step`], so it is bounded there; BQUICK falls back to it.

use super::Recon;

/// First-order upwind faces.
pub(super) struct Upwind;

impl Recon for Upwind {
    #[inline(always)]
    fn face(_a: f64, b: f64, c: f64, _d: f64, u: f64) -> f64 {
        if u >= 0.0 {
            b
        } else {
            c
        }
    }
}
