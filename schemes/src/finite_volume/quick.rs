//! QUICK faces in the cell-average form used in NGA (Desjardins, Blanquart, Balarac & Pitsch
//! 2008, J. Comput. Phys. 227, 7125; after Leonard 1979, Comput. Methods Appl. Mech. Eng. 19,
//! 59).
//!
//! For face `f` between cells `i-1` and `i` with `u_f >= 0` (mirror image for `u_f < 0`):
//!
//! ```text
//! q_f = -1/6 q_{i-2} + 5/6 q_{i-1} + 1/3 q_i,
//! ```
//!
//! the value at the face of the parabola whose averages over cells `i-2, i-1, i` are the cell
//! values. The flux difference it gives for constant `u`,
//! `(q_{i+1/2} - q_{i-1/2}) / dx = (2 q_{i+1} + 3 q_i - 6 q_{i-1} + q_{i-2}) / (6 dx)`,
//! equals `dq/dx + dx^3/12 q'''' + O(dx^4)` at the centre when the values are point values,
//! and the same holds for the cell averages of `dq/dx` when they are averages (the face value
//! is then third-order accurate and its error `C dx^3 q'''` differences to `C dx^3 q''''`).
//! Either way the semi-discrete scheme is **third order**. (Leonard's point-value weights
//! 6/8, 3/8, -1/8 give `dq/dx + dx^2/24 q''' + ...` in this conservative form: second order;
//! they are not used, and the order test shows the difference.) QUICK is not bounded at any
//! step; with SSP-RK3 it is linearly stable up to a Courant number of about 1.6 (Wicker &
//! Skamarock 2002, Mon. Weather Rev. 130, 2088).

use super::Recon;

/// QUICK faces, cell-average weights.
pub(super) struct Quick;

const SIXTH: f64 = 1.0 / 6.0;

impl Recon for Quick {
    #[inline(always)]
    fn face(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
        let pos = (5.0 * b + 2.0 * c - a) * SIXTH;
        let neg = (5.0 * c + 2.0 * b - d) * SIXTH;
        if u >= 0.0 {
            pos
        } else {
            neg
        }
    }
}
