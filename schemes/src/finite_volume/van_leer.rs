//! MUSCL faces with van Leer's limiter (van Leer 1974, J. Comput. Phys. 14, 361; MUSCL:
//! van Leer 1979, J. Comput. Phys. 32, 101), the TVD baseline.
//!
//! For face `f` with upwind cell `U`, the cell behind it `UU` and the downwind cell `D`:
//!
//! ```text
//! q_f = q_U + a b / (a + b)   if a b > 0,     q_f = q_U   otherwise,
//! a = q_U - q_UU,   b = q_D - q_U,
//! ```
//!
//! that is `q_U + psi(r) b / 2` with `psi(r) = (r + |r|) / (1 + |r|)` and `r = a / b`. Order 2
//! in smooth monotone regions (first order at extrema). The limiter satisfies `0 <= psi <= 2`
//! and `0 <= psi / r <= 2`, the TVD region of Sweby (1984, SIAM J. Numer. Anal. 21, 995), which
//! makes the forward-Euler step a convex combination only up to **half** the upwind limit
//! (Courant number 1/2; see [`super::stable_step`]).

use super::Recon;

/// MUSCL faces limited with van Leer's limiter.
pub(super) struct VanLeer;

/// `psi(r) b / 2` of van Leer's limiter with `r = a / b`, without the division by `b`.
#[inline(always)]
fn limited_slope(a: f64, b: f64) -> f64 {
    let p = a * b;
    let s = a + b;
    if p > 0.0 {
        p / s
    } else {
        0.0
    }
}

impl Recon for VanLeer {
    #[inline(always)]
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
        let pos = b + limited_slope(b - a, c - b);
        let neg = c + limited_slope(c - d, b - c);
        if u >= 0.0 {
            pos
        } else {
            neg
        }
    }
}
