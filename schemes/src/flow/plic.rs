//! PLIC geometry of one cell: the volume a plane cuts off, its inverse, the same inside a
//! sub-box, and Youngs' normal. The building block of a geometric VOF method.
//!
//! # Conventions
//!
//! Lengths are in cells: a cell is the unit cube `[0, 1]^3` (the unit square `[0, 1]^2` in
//! 2D) after translating and scaling it. An interface is the plane (line) `m . x = alpha`; its
//! normal `m` points out of the phase whose volume fraction is measured, so that phase is the
//! half-space `m . x <= alpha` and
//!
//! ```text
//! F(m, alpha) = |{ x in [0, 1]^3 : m . x <= alpha }|         (dimensionless, in [0, 1]).
//! ```
//!
//! `m` needs no normalisation; `alpha` is in units of `|m|` cells (for a unit normal `alpha`
//! is a length in cells). Fractions are returned as fractions of the cell volume.
//!
//! # Reduction to one canonical case
//!
//! A negative component `m_i` is turned positive by the reflection `x_i -> 1 - x_i`, which
//! adds `|m_i|` to `alpha`; the components are then sorted and divided by their sum:
//!
//! ```text
//! alpha_min = sum_i min(m_i, 0),   alpha_max = sum_i max(m_i, 0),
//! a = (alpha - alpha_min) / (alpha_max - alpha_min),   n_i = |m_i| / sum_j |m_j|,
//! n_1 <= n_2 <= n_3,   n_1 + n_2 + n_3 = 1,
//! ```
//!
//! so `F = 0` for `a <= 0` (`alpha <= alpha_min`) and `F = 1` for `a >= 1`. The point
//! reflection `x -> 1 - x` maps the cut-off body of `a` onto the complement of that of
//! `1 - a`, so `F(a) = 1 - F(1 - a)` and only `a <= 1/2` needs a formula (Scardovelli &
//! Zaleski 2000, "Analytical relations connecting linear interfaces and volume fractions in
//! rectangular grids", J. Comput. Phys. 164, 228–237; the relations below are theirs, written
//! here in forms that stay accurate when `n_1` or `n_2` is small or zero).
//!
//! # Volume, 3D
//!
//! With the ramp `(x)_+ = max(x, 0)` the general relation is
//!
//! ```text
//! F = [a^3 - sum_i (a - n_i)_+^3 + sum_{i<j} (a - n_i - n_j)_+^3 - (a - 1)_+^3] / (6 n_1 n_2 n_3);
//! ```
//!
//! on `0 <= a <= 1/2` it is the piecewise cubic (`n_12 = n_1 + n_2`)
//!
//! ```text
//! 0   <= a < n_1:              F = a^3 / (6 n_1 n_2 n_3)
//! n_1 <= a < n_2:              F = (a (a - n_1) + n_1^2 / 3) / (2 n_2 n_3)
//! n_2 <= a < min(n_3, n_12):   F = (3 a (a - n_1) + n_1^2 - (a - n_2)^3 / n_1) / (6 n_2 n_3)
//! n_3 <= a <= 1/2 (n_3 < n_12): the same minus (a - n_3)^3 / (6 n_1 n_2 n_3)
//! n_12 <= a <= 1/2 (n_12 <= n_3): F = (a - n_12 / 2) / n_3
//! ```
//!
//! A region whose formula would divide by a zero component is empty, because the regions are
//! selected with strict inequalities (`n_1 = 0` empties the first, third and fourth). The
//! quotients are evaluated as products of ratios below one (`(a/n_1)(a/n_2)(a/n_3)` and
//! `(a - n_2)^3 / n_1` with `a - n_2 < n_1`), so nothing cancels or overflows.
//!
//! # Volume, 2D
//!
//! ```text
//! 0   <= a < n_1:   F = a^2 / (2 n_1 n_2)
//! n_1 <= a <= 1/2:  F = (a - n_1 / 2) / n_2
//! ```
//!
//! # Plane constant from a fraction (the inverse), closed form
//!
//! For `F <= 1/2` the region is the one whose range of volumes, from `F` at its start to `F` at
//! its end, holds `F`; there
//!
//! ```text
//! region 1: a = (6 n_1 n_2 n_3 F)^(1/3)
//! region 2: a = n_1 / 2 + sqrt(2 n_2 n_3 F - n_1^2 / 12)
//! region 3: a = n_12 + y,   y^3 - 6 n_1 n_2 y + 3 n_1 n_2 (2 n_3 F - n_12) = 0
//! region 4: a = 1/2 + y,    y^3 - 3 s^2 y + 3 n_1 n_2 n_3 (F - 1/2) = 0,
//!           s^2 = n_1 n_2 - (n_12 - n_3)^2 / 4
//! region 5: a = n_3 F + n_12 / 2
//! ```
//!
//! (2D: `a = sqrt(2 n_1 n_2 F)` below `F_1 = n_1 / (2 n_2)`, else `a = n_2 F + n_1 / 2`.)
//! Regions 3 and 4 are the depressed cubic `y^3 - 3 s^2 y + 2 s^3 r = 0` (`s^2 = 2 n_1 n_2`,
//! `r = 3 (n_12 - 2 n_3 F) / (4 s)` in region 3; `r = 3 n_1 n_2 n_3 (1/2 - F) / (2 s^3)` in
//! region 4). It has three real roots; the wanted one is the middle root, in `[-s, s]`, which
//! by `sin 3 phi = 3 sin phi - 4 sin^3 phi` is the trigonometric solution
//!
//! ```text
//! y = -2 s sin(asin(r) / 3)
//! ```
//!
//! (the paper's `cos(acos(.)/3)` form, shifted by a third of a turn so that it reads the small
//! root without cancellation). In region 3 `|r| <= 5 / (4 sqrt 2) = 0.88` and in region 4
//! `|r| <= 0.77`, so `asin` is well conditioned, and the absolute error of `y` is a few
//! rounding errors of `F` whatever `n_1`: the tests measure round trips to 1e-15 without any
//! Newton step. A fraction above 1/2 uses `a(F) = 1 - a(1 - F)`.
//!
//! # Volume inside a sub-box
//!
//! The box `[lo, hi]` (in cell units) is the image of the unit cube under
//! `x = lo + (hi - lo) * xi` (componentwise), so the part of the half-space inside it is
//! `prod_i (hi_i - lo_i) F(m * (hi - lo), alpha - m . lo)`, in units of the cell volume. This
//! is the flux volume of a face in direction-split advection (the box being the region swept
//! through the face in one step).
//!
//! # Youngs' normal
//!
//! Youngs (1982, "Time-dependent multi-material flow with large fluid distortion", in
//! Numerical Methods for Fluid Dynamics, eds. Morton & Baines, Academic Press, 273–285): the
//! gradient of `F` at each of the centre cell's 8 corners (4 in 2D) is the central difference
//! of the 2x2x2 block of cells around that corner, the normal is the average of the corner
//! gradients, reversed and normalised, `n = -grad F / |grad F|`. The average of the corner
//! gradients is the 1-2-1 weighted central difference (weights `w = (1, 2, 1)`):
//!
//! ```text
//! dF/dx = sum_{j,k} w_j w_k (F_{+1,j,k} - F_{-1,j,k}) / 32     (per cell; 2D: / 8, weights w_j)
//! ```
//!
//! It is only first order: exact for planes aligned with the grid or its diagonals (by
//! symmetry), not in general. The tests measure angle errors up to 0.034 rad (3D; 0.025 in
//! 2D) for planes through the cell centre and 0.067 rad (0.065) for planes anywhere in the
//! cell; on a sphere the error tends to the latter as the radius in cells grows.

/// The exponent `e` of the power of two with `x / 2^e` in `[1, 2)` for `x > 0` (dividing by it
/// is exact), clamped so that `2^e` and `2^-e` are normal numbers.
fn binary_exponent(x: f64) -> i32 {
    (((x.to_bits() >> 52) & 0x7ff) as i32 - 1023).clamp(-1022, 1022)
}

/// `2^e` for `e` in `[-1022, 1022]`.
fn pow2(e: i32) -> f64 {
    f64::from_bits(((1023 + e) as u64) << 52)
}

/// A plane reduced to the canonical cell of the module docs.
struct Canonical<const N: usize> {
    /// `n`: the `|m_i| / sum_j |m_j|`, sorted ascending, summing to 1 (to rounding).
    n: [f64; N],
    /// `alpha_min` of the scaled normal `m / scale`.
    alpha_min: f64,
    /// `alpha_max` of the scaled normal.
    alpha_max: f64,
    /// `alpha_max - alpha_min`.
    span: f64,
    /// The power of two `m` was divided by (exactly), so that its largest component is in
    /// `[1, 2)`: sums cannot overflow and tiny normals keep their digits.
    scale: f64,
}

/// What a normal reduces to.
enum Reduced<const N: usize> {
    /// A non-finite component: no answer.
    Invalid,
    /// All components zero: the half-space `0 <= alpha` is the whole cell or nothing.
    Zero,
    Plane(Canonical<N>),
}

fn reduce<const N: usize>(m: [f64; N]) -> Reduced<N> {
    if m.iter().any(|c| !c.is_finite()) {
        return Reduced::Invalid;
    }
    let largest = m.iter().fold(0.0f64, |s, c| s.max(c.abs()));
    if largest == 0.0 {
        return Reduced::Zero;
    }
    let scale = pow2(binary_exponent(largest));
    let m = m.map(|c| c / scale);
    let alpha_min: f64 = m.iter().map(|&c| c.min(0.0)).sum();
    let alpha_max: f64 = m.iter().map(|&c| c.max(0.0)).sum();
    let span = alpha_max - alpha_min;
    let mut n = m.map(|c| c.abs() / span);
    n.sort_by(f64::total_cmp);
    Reduced::Plane(Canonical { n, alpha_min, alpha_max, span, scale })
}

/// `F(m, alpha)` through the canonical reduction, `low` being the volume on `a <= 1/2`.
fn fraction<const N: usize>(m: [f64; N], alpha: f64, low: fn(&[f64; N], f64) -> f64) -> f64 {
    if alpha.is_nan() {
        return f64::NAN;
    }
    match reduce(m) {
        Reduced::Invalid => f64::NAN,
        Reduced::Zero => {
            if alpha >= 0.0 {
                1.0
            } else {
                0.0
            }
        }
        Reduced::Plane(c) => {
            let a = (alpha / c.scale - c.alpha_min) / c.span;
            if a <= 0.0 {
                0.0
            } else if a >= 1.0 {
                1.0
            } else if a <= 0.5 {
                low(&c.n, a)
            } else {
                1.0 - low(&c.n, 1.0 - a)
            }
        }
    }
}

/// The plane constant of fraction `f` through the canonical reduction, `low` being the inverse
/// on `f <= 1/2`.
fn plane_constant<const N: usize>(m: [f64; N], f: f64, low: fn(&[f64; N], f64) -> f64) -> f64 {
    if f.is_nan() {
        return f64::NAN;
    }
    match reduce(m) {
        Reduced::Invalid => f64::NAN,
        Reduced::Zero => 0.0,
        Reduced::Plane(c) => {
            let alpha = if f <= 0.0 {
                c.alpha_min
            } else if f >= 1.0 {
                c.alpha_max
            } else if f <= 0.5 {
                c.alpha_min + low(&c.n, f) * c.span
            } else {
                c.alpha_min + (1.0 - low(&c.n, 1.0 - f)) * c.span
            };
            alpha * c.scale
        }
    }
}

/// 3D volume on `0 <= a <= 1/2` of the canonical cell (module docs, "Volume, 3D").
fn low_volume_3d(n: &[f64; 3], a: f64) -> f64 {
    let [n1, n2, n3] = *n;
    let n12 = n1 + n2;
    if a < n1 {
        (a / n1) * (a / n2) * (a / n3) / 6.0
    } else if a < n2 {
        ((a / n2) * (a - n1) + (n1 / n2) * n1 / 3.0) / (2.0 * n3)
    } else if n12 <= n3 && a >= n12 {
        (a - 0.5 * n12) / n3
    } else {
        // here n_2 <= a < n_12, so n_1 > 0; (a - n_2)^3 / (n_1 n_2) with a - n_2 < n_1, a < 2 n_2
        let t = a - n2;
        let middle = 3.0 * (a / n2) * (a - n1) + (n1 / n2) * n1 - (t / n1) * (t / n2) * t;
        if a < n3 {
            middle / (6.0 * n3)
        } else {
            let b = a - n3;
            (middle - (b / n1) * (b / n2) * b) / (6.0 * n3)
        }
    }
}

/// The middle root of `y^3 - 3 s^2 y + 2 s^3 r = 0`, `|r| < 1` (module docs).
fn middle_root(s: f64, r: f64) -> f64 {
    -2.0 * s * (r.clamp(-1.0, 1.0).asin() / 3.0).sin()
}

/// 3D plane constant on `0 <= f <= 1/2` of the canonical cell (module docs, the inverse).
fn low_alpha_3d(n: &[f64; 3], f: f64) -> f64 {
    let [n1, n2, n3] = *n;
    let n12 = n1 + n2;
    let end3 = n3.min(n12);
    if f < low_volume_3d(n, n1) {
        (6.0 * f * n1 * n2 * n3).cbrt().min(n1)
    } else if f < low_volume_3d(n, n2) {
        (0.5 * n1 + (2.0 * n2 * n3 * f - n1 * n1 / 12.0).max(0.0).sqrt()).clamp(n1, n2)
    } else if f < low_volume_3d(n, end3) {
        let s = (2.0 * n1 * n2).sqrt();
        let r = 0.75 * (n12 - 2.0 * n3 * f) / s;
        (n12 + middle_root(s, r)).clamp(n2, end3)
    } else if n3 < n12 {
        let d = n12 - n3;
        let s = (n1 * n2 - 0.25 * d * d).sqrt();
        let r = 1.5 * (n1 / s) * (n2 / s) * (n3 / s) * (0.5 - f);
        (0.5 + middle_root(s, r)).clamp(n3, 0.5)
    } else {
        (n3 * f + 0.5 * n12).clamp(n12, 0.5)
    }
}

/// 2D volume on `0 <= a <= 1/2` of the canonical cell.
fn low_volume_2d(n: &[f64; 2], a: f64) -> f64 {
    let [n1, n2] = *n;
    if a < n1 {
        0.5 * (a / n1) * (a / n2)
    } else {
        (a - 0.5 * n1) / n2
    }
}

/// 2D plane constant on `0 <= f <= 1/2` of the canonical cell.
fn low_alpha_2d(n: &[f64; 2], f: f64) -> f64 {
    let [n1, n2] = *n;
    if f < low_volume_2d(n, n1) {
        (2.0 * f * n1 * n2).sqrt().min(n1)
    } else {
        (n2 * f + 0.5 * n1).clamp(n1, 0.5)
    }
}

/// Fraction of the unit cube in `m . x <= alpha` (module docs): 0 for
/// `alpha <= sum_i min(m_i, 0)`, 1 for `alpha >= sum_i max(m_i, 0)`. A zero normal gives 1 for
/// `alpha >= 0` and 0 below; a non-finite `m` or a NaN `alpha` gives NaN.
pub fn volume(m: [f64; 3], alpha: f64) -> f64 {
    fraction(m, alpha, low_volume_3d)
}

/// The plane constant `alpha` with [`volume`]`(m, alpha) = f`, in closed form (module docs);
/// `f` is clamped to `[0, 1]`, and `f = 0` (`1`) gives the least (greatest) `alpha` of an empty
/// (full) cell, `sum_i min(m_i, 0)` (`sum_i max(m_i, 0)`). A zero normal gives 0, a
/// non-finite `m` or a NaN `f` NaN.
pub fn alpha(m: [f64; 3], f: f64) -> f64 {
    plane_constant(m, f, low_alpha_3d)
}

/// Volume of `{x in [lo, hi] : m . x <= alpha}` in units of the cell volume (so at most
/// `prod_i (hi_i - lo_i)`), for a box `[lo, hi]` in cell units, usually inside the unit cell;
/// an empty box (`hi_i <= lo_i` for some `i`) gives 0.
pub fn volume_in_box(m: [f64; 3], alpha: f64, lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let ext = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    if ext.iter().any(|&e| e <= 0.0) {
        return 0.0;
    }
    let shift = m[0] * lo[0] + m[1] * lo[1] + m[2] * lo[2];
    ext[0] * ext[1] * ext[2] * volume([m[0] * ext[0], m[1] * ext[1], m[2] * ext[2]], alpha - shift)
}

/// Youngs' normal of the centre cell of a 3x3x3 block of fractions, `f[i][j][k]` the cell at
/// offset `(i - 1, j - 1, k - 1)` cells in `(x, y, z)`: the unit vector `-grad F / |grad F|`
/// (module docs), pointing out of the phase; `[0, 0, 0]` where the gradient vanishes (no
/// interface direction, e.g. a uniform block).
pub fn youngs_normal(f: &[[[f64; 3]; 3]; 3]) -> [f64; 3] {
    const W: [f64; 3] = [1.0, 2.0, 1.0];
    let mut g = [0.0; 3];
    for a in 0..3 {
        for b in 0..3 {
            let w = W[a] * W[b] / 32.0;
            g[0] += w * (f[2][a][b] - f[0][a][b]);
            g[1] += w * (f[a][2][b] - f[a][0][b]);
            g[2] += w * (f[a][b][2] - f[a][b][0]);
        }
    }
    let len = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if len > 0.0 {
        g.map(|c| -c / len)
    } else {
        [0.0; 3]
    }
}

/// 2D [`volume`]: fraction of the unit square in `m . x <= alpha`.
pub fn volume_2d(m: [f64; 2], alpha: f64) -> f64 {
    fraction(m, alpha, low_volume_2d)
}

/// 2D [`alpha`]: the line constant with [`volume_2d`]`(m, alpha) = f`.
pub fn alpha_2d(m: [f64; 2], f: f64) -> f64 {
    plane_constant(m, f, low_alpha_2d)
}

/// 2D [`volume_in_box`]: area of `{x in [lo, hi] : m . x <= alpha}` in units of the cell area.
pub fn volume_in_box_2d(m: [f64; 2], alpha: f64, lo: [f64; 2], hi: [f64; 2]) -> f64 {
    let ext = [hi[0] - lo[0], hi[1] - lo[1]];
    if ext.iter().any(|&e| e <= 0.0) {
        return 0.0;
    }
    let shift = m[0] * lo[0] + m[1] * lo[1];
    ext[0] * ext[1] * volume_2d([m[0] * ext[0], m[1] * ext[1]], alpha - shift)
}

/// 2D [`youngs_normal`] from a 3x3 block, `f[i][j]` the cell at offset `(i - 1, j - 1)`.
pub fn youngs_normal_2d(f: &[[f64; 3]; 3]) -> [f64; 2] {
    const W: [f64; 3] = [1.0, 2.0, 1.0];
    let mut g = [0.0; 2];
    for a in 0..3 {
        g[0] += W[a] / 8.0 * (f[2][a] - f[0][a]);
        g[1] += W[a] / 8.0 * (f[a][2] - f[a][0]);
    }
    let len = (g[0] * g[0] + g[1] * g[1]).sqrt();
    if len > 0.0 {
        g.map(|c| -c / len)
    } else {
        [0.0; 2]
    }
}

#[cfg(test)]
mod tests;
