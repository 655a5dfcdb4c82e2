//! Volume fractions of a disc (2D) or a ball (3D) on the cells of a [`Grid`]: the initial
//! interface of the drop and bubble cases.
//!
//! Cells whose centre lies more than `sqrt(d) h / 2` inside or outside the circle are full or
//! empty. A cut cell's fraction is an integral of the chord inside it: in 2D
//!
//! ```text
//! f = (1 / h^2) int_{x0}^{x1} | [y0, y1] ∩ [cy - s(x), cy + s(x)] | dx,   s(x) = sqrt(R^2 - (x - cx)^2)_+,
//! ```
//!
//! integrated in closed form on each piece between the points where the integrand's formula
//! changes (where the chord's ends cross `y0` or `y1`, and `x = cx ± R`). The total is exact to
//! round-off (the test measures the disc's total against `pi R^2`: the antiderivative's values
//! at the cells' faces telescope), a cell's fraction is not everywhere: where `t = x - cx` comes
//! out one ulp inside `±R`, `asin(t / R)` turns the rounding of `t / R` into about 5e-9, and the
//! cell at that pole is off by up to about `R^2 5e-9 / (2 h^2)` (measured 4.3e-7 at R = 12.8 h, the
//! mirror cell at the other pole exact to 9e-14), which breaks the mirror symmetry of a centred
//! drop (docs/paper-notes.md §34). In 3D the exact
//! area of each z slice is integrated along z by 4-point Gauss–Legendre on 16 sub-intervals
//! (the slice area has kinks where the slice circle passes a cell edge or corner, so this is
//! not exact; the test measures the ball's total against `4/3 pi R^3`). The
//! disc of a 2D grid lies in the x–y plane; a periodic axis does not wrap the shape.

use super::grid::Grid;

/// 4-point Gauss–Legendre nodes and weights on [-1, 1].
const GAUSS4: [(f64, f64); 4] = [
    (-0.861_136_311_594_052_6, 0.347_854_845_137_453_86),
    (-0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.339_981_043_584_856_3, 0.652_145_154_862_546_1),
    (0.861_136_311_594_052_6, 0.347_854_845_137_453_86),
];

/// Gauss integral of `g` over `[a, b]`.
fn gauss(a: f64, b: f64, g: impl Fn(f64) -> f64) -> f64 {
    let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
    GAUSS4.iter().map(|&(x, w)| w * g(m + r * x)).sum::<f64>() * r
}

/// Fraction of each cell inside the disc (2D grid) or ball (3D grid) of `centre` [m] and
/// `radius` [m]; `inside = false` gives the complement.
pub fn ball_fraction(grid: &Grid, centre: [f64; 3], radius: f64, inside: bool) -> Vec<f64> {
    let h = grid.h;
    let d = grid.dims();
    let reach = 0.5 * (d as f64).sqrt() * h;
    (0..grid.len())
        .map(|c| {
            let cc = grid.cell(c);
            let p = grid.centre(cc);
            let r = (0..d).map(|a| (p[a] - centre[a]).powi(2)).sum::<f64>().sqrt();
            let f = if r <= radius - reach {
                1.0
            } else if r >= radius + reach {
                0.0
            } else {
                let lo = cc.map(|i| i as f64 * h);
                if d == 2 { disc_cell(lo, h, centre, radius) } else { ball_cell(lo, h, centre, radius) }.clamp(0.0, 1.0)
            };
            if inside {
                f
            } else {
                1.0 - f
            }
        })
        .collect()
}

/// Exact area of the square `[lo, lo + h]^2` (x–y) inside the disc of centre `c` and radius `r`.
fn disc_cell(lo: [f64; 3], h: f64, c: [f64; 3], r: f64) -> f64 {
    disc_rect(lo[0], lo[0] + h, lo[1], lo[1] + h, c[0], c[1], r) / (h * h)
}

/// Exact area of `[x0, x1] x [y0, y1]` inside the disc `(cx, cy, r)`: the integral of the
/// chord overlap, piece by piece between the points where its formula changes, each piece in
/// closed form with `int sqrt(r^2 - x^2) dx = (x sqrt(r^2 - x^2) + r^2 asin(x / r)) / 2`.
fn disc_rect(x0: f64, x1: f64, y0: f64, y1: f64, cx: f64, cy: f64, r: f64) -> f64 {
    let s = |x: f64| (r * r - (x - cx).powi(2)).max(0.0).sqrt();
    // antiderivative of s
    let big_s = |x: f64| {
        let t = (x - cx).clamp(-r, r);
        0.5 * (t * (r * r - t * t).max(0.0).sqrt() + r * r * (t / r).asin())
    };
    let mut cuts = vec![x0, x1, cx - r, cx + r];
    for y in [y0, y1] {
        let s2 = r * r - (y - cy).powi(2);
        if s2 > 0.0 {
            cuts.extend([cx - s2.sqrt(), cx + s2.sqrt()]);
        }
    }
    cuts.retain(|&x| x >= x0 && x <= x1);
    cuts.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let m = 0.5 * (a + b);
        let sm = s(m);
        if sm == 0.0 || cy + sm <= y0 || cy - sm >= y1 {
            continue; // no overlap on this piece
        }
        // upper end: the chord's top or y1; lower end: the chord's bottom or y0
        let upper = if cy + sm < y1 { cy * (b - a) + big_s(b) - big_s(a) } else { y1 * (b - a) };
        let lower = if cy - sm > y0 { cy * (b - a) - (big_s(b) - big_s(a)) } else { y0 * (b - a) };
        area += (upper - lower).max(0.0);
    }
    area
}

/// Volume fraction of the cube `[lo, lo + h]^3` inside the ball: the exact disc area of each
/// z slice, integrated along z by 4-point Gauss–Legendre on 16 sub-intervals.
fn ball_cell(lo: [f64; 3], h: f64, c: [f64; 3], r: f64) -> f64 {
    const SUB: usize = 16;
    let s = h / SUB as f64;
    let mut total = 0.0;
    for a in 0..SUB {
        let za = lo[2] + a as f64 * s;
        total += gauss(za, za + s, |z| {
            let s2 = r * r - (z - c[2]).powi(2);
            if s2 <= 0.0 {
                0.0
            } else {
                disc_rect(lo[0], lo[0] + h, lo[1], lo[1] + h, c[0], c[1], s2.sqrt())
            }
        });
    }
    total / (h * h * h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::two_phase::grid::Boundary;

    /// The disc's total against pi R^2: measured relative error 2.7e-16 at R = 7.3 h.
    #[test]
    fn disc_area_is_exact() {
        let g = Grid::new([24, 24, 1], 0.1, [Boundary::Periodic; 3]).unwrap();
        let (c, r) = ([1.213, 1.171, 0.0], 0.73);
        let f = ball_fraction(&g, c, r, true);
        let area: f64 = f.iter().sum::<f64>() * g.h * g.h;
        let exact = std::f64::consts::PI * r * r;
        eprintln!("disc area relative error {:e}", (area - exact) / exact);
        assert!(((area - exact) / exact).abs() < 1e-12, "area error {:e}", (area - exact) / exact);
        assert!(f.iter().all(|&v| (0.0..=1.0).contains(&v)));
        let out = ball_fraction(&g, c, r, false);
        assert!(f.iter().zip(&out).all(|(a, b)| (a + b - 1.0).abs() < 1e-15));
    }

    /// The ball's total against 4/3 pi R^3: measured relative error 8.7e-7 at R = 4.1 h.
    #[test]
    fn ball_volume_is_accurate() {
        let g = Grid::new([12, 12, 12], 0.1, [Boundary::Periodic; 3]).unwrap();
        let (c, r) = ([0.613, 0.571, 0.588], 0.41);
        let f = ball_fraction(&g, c, r, true);
        let vol: f64 = f.iter().sum::<f64>() * g.h.powi(3);
        let exact = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        eprintln!("ball volume relative error {:e}", (vol - exact) / exact);
        assert!(((vol - exact) / exact).abs() < 2e-6, "volume error {:e}", (vol - exact) / exact);
    }
}
