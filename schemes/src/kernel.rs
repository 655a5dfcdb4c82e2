//! The M4 cubic spline and its modified thermal form (Wenzel, Kaddoura & Garrick, Eq. 8–9).
//!
//! In three dimensions, with `q = r / h` and support `2h`,
//!
//! ```text
//! M4(q) = 1/(pi h^3) * { 1/4 (2-q)^3 - (1-q)^3    0 <= q < 1
//!                      { 1/4 (2-q)^3              1 <= q < 2
//!                      { 0                        q >= 2
//! ```
//!
//! (Price 2012; Monaghan 1992). The thermal weight is `W^q = c_n M^q` with `M^q = 0` for
//! `q < q_cut` (the paper: `q_cut = 0.1`, `c_n = 1.1`), which stops heat exchange between
//! particles that have come too close.
//!
//! The Cleary–Monaghan operator needs `(x_ij . grad_i W_ij) / |x_ij|^2 = (1/r) dW/dr`
//! (docs/paper-notes.md §9), a scalar that is negative inside the support:
//!
//! ```text
//! (1/r) dW/dr = c_n / (pi h^5) * g(q),   g(q) = -3 + 9/4 q           0 <= q < 1
//!                                        g(q) = -3/4 (2-q)^2 / q     1 <= q < 2
//! ```
//!
//! Units: `h`, `r` in m; `W` in 1/m^3; `(1/r) dW/dr` in 1/m^5.

use std::f64::consts::PI;

/// The modified M4 thermal kernel of Eq. (8)–(9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ThermalKernel {
    /// Normalisation pre-factor `c_n` (paper: 1.1).
    pub c_n: f64,
    /// Interactions with `q < q_cut` are switched off (paper: 0.1).
    pub q_cut: f64,
}

impl ThermalKernel {
    /// The paper's kernel: `c_n = 1.1`, `q_cut = 0.1`.
    pub const PAPER: Self = Self { c_n: 1.1, q_cut: 0.1 };
    /// The textbook M4 spline: no pre-factor, no cut.
    pub const TEXTBOOK: Self = Self { c_n: 1.0, q_cut: 0.0 };

    /// Support radius for smoothing length `h` [m].
    #[inline]
    pub fn support(h: f64) -> f64 {
        2.0 * h
    }

    /// Kernel value `W(r, h)` [1/m^3].
    #[inline]
    pub fn w(&self, r: f64, h: f64) -> f64 {
        let q = r / h;
        if q < self.q_cut || q >= 2.0 {
            return 0.0;
        }
        let a = 2.0 - q;
        let f = if q < 1.0 {
            let b = 1.0 - q;
            0.25 * a * a * a - b * b * b
        } else {
            0.25 * a * a * a
        };
        self.c_n * f / (PI * h * h * h)
    }

    /// `(1/r) dW/dr` [1/m^5] from the squared distance `r2` [m^2]; zero outside the support
    /// and inside the cut.
    #[inline(always)]
    pub fn grad_over_r(&self, r2: f64, h: f64) -> f64 {
        let inv_h = 1.0 / h;
        let q2 = r2 * inv_h * inv_h;
        if q2 >= 4.0 || q2 < self.q_cut * self.q_cut {
            return 0.0;
        }
        let q = q2.sqrt();
        let g = if q < 1.0 {
            -3.0 + 2.25 * q
        } else {
            let a = 2.0 - q;
            -0.75 * a * a / q
        };
        let h2 = inv_h * inv_h;
        self.c_n * g * h2 * h2 * inv_h * (1.0 / PI)
    }
}

/// `(1/r) dW/dr` of the textbook M4 kernel with the Thomas & Couchman (1992) gradient: for
/// `q < 2/3` the slope `dW/dq` is held at its value at `q = 2/3` (`-1/(pi h^4)`), so the
/// repulsion between close particles does not fade as they approach (no pairing). Zero at
/// `r = 0`, where the direction is undefined.
#[inline(always)]
pub fn m4_grad_over_r_no_pairing(r2: f64, h: f64) -> f64 {
    let q2 = r2 / (h * h);
    if q2 >= 4.0 || r2 == 0.0 {
        return 0.0;
    }
    if q2 < 4.0 / 9.0 {
        let q = q2.sqrt();
        -1.0 / (PI * h.powi(5) * q)
    } else {
        ThermalKernel::TEXTBOOK.grad_over_r(r2, h)
    }
}

/// The pair-symmetric smoothing length `h_ij = (h_i + h_j) / 2` (docs/paper-notes.md §10): the
/// same value whichever particle computes it, so pair exchanges stay exactly antisymmetric.
#[inline(always)]
pub fn pair_h(hi: f64, hj: f64) -> f64 {
    0.5 * (hi + hj)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook M4 kernel integrates to one over its support (midpoint rule in r).
    #[test]
    fn textbook_kernel_is_normalised() {
        let k = ThermalKernel::TEXTBOOK;
        let h = 0.7;
        let n = 200_000;
        let dr = 2.0 * h / n as f64;
        let s: f64 = (0..n)
            .map(|i| {
                let r = (i as f64 + 0.5) * dr;
                4.0 * PI * r * r * k.w(r, h) * dr
            })
            .sum();
        assert!((s - 1.0).abs() < 1e-9, "integral = {s}");
    }

    /// `grad_over_r` is the derivative of `w` divided by r (central differences).
    #[test]
    fn gradient_matches_finite_difference() {
        let k = ThermalKernel::PAPER;
        let h = 1.3;
        for &r in &[0.2, 0.9, 1.2, 1.29, 1.31, 2.0, 2.5] {
            let e = 1e-6;
            let fd = (k.w(r + e, h) - k.w(r - e, h)) / (2.0 * e) / r;
            let an = k.grad_over_r(r * r, h);
            assert!((fd - an).abs() < 1e-7, "r = {r}: fd {fd} vs {an}");
            assert!(an < 0.0);
        }
    }

    #[test]
    fn cut_and_support() {
        let k = ThermalKernel::PAPER;
        let h = 1.0;
        assert_eq!(k.grad_over_r(0.09f64.powi(2), h), 0.0);
        assert!(k.grad_over_r(0.11f64.powi(2), h) < 0.0);
        assert_eq!(k.grad_over_r(4.0, h), 0.0);
        assert!(k.grad_over_r(3.99, h) < 0.0);
        assert_eq!(k.w(0.05, h), 0.0);
        // c_n scales the kernel
        let a = ThermalKernel { c_n: 1.0, q_cut: 0.1 }.w(0.5, h);
        assert!((k.w(0.5, h) / a - 1.1).abs() < 1e-15);
    }

    /// The no-pairing gradient equals the M4 one beyond q = 2/3 and is continuous there.
    #[test]
    fn no_pairing_gradient() {
        let h = 1.0;
        for q in [0.7, 1.0, 1.5, 1.99] {
            assert_eq!(m4_grad_over_r_no_pairing(q * q, h), ThermalKernel::TEXTBOOK.grad_over_r(q * q, h));
        }
        let a = m4_grad_over_r_no_pairing((2.0f64 / 3.0 - 1e-9).powi(2), h);
        let b = ThermalKernel::TEXTBOOK.grad_over_r((2.0f64 / 3.0 + 1e-9).powi(2), h);
        assert!((a - b).abs() < 1e-6 * b.abs(), "{a} vs {b}");
        // |grad W| = r |F| stays at 1/(pi h^4) as r -> 0
        let r = 1e-3;
        assert!((r * m4_grad_over_r_no_pairing(r * r, h) * PI + 1.0).abs() < 1e-12);
    }

    #[test]
    fn pair_h_is_symmetric() {
        let (a, b) = (0.1234567, 0.7654321);
        assert_eq!(pair_h(a, b).to_bits(), pair_h(b, a).to_bits());
    }
}
