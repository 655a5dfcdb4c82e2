//! Interface curvature from the volume fraction by height functions, with a facet-centroid
//! parabola fit and a neighbour average as fallbacks, 2D and 3D.
//!
//! # What is computed
//!
//! `f` is the cell-centred volume fraction of one phase. The curvature `kappa` [1/m] is positive
//! where that phase is convex: a disc of `f = 1` of radius `R` [m] has `kappa = 1/R`, a ball
//! `kappa = 2/R`, that is `kappa = -div n` with `n = -grad f / |grad f|` the normal pointing out
//! of the phase. It is defined in every cell with `0 < f < 1` and in every cell whose fraction
//! differs from that of one of its `2 dims` face neighbours (none across a wall), which are the
//! cells a balanced-force surface tension reads on the faces where `f` jumps.
//!
//! # Height functions
//!
//! Popinet (2009, "An accurate adaptive solver for surface-tension-driven interfacial flows",
//! J. Comput. Phys. 228, 5838–5866, Sec. 4) after Cummins, Francois & Kothe (2005, "Estimating
//! curvature from volume fractions", Comput. Struct. 83, 425–434). Lengths are in cells here
//! and the result is divided by `h`. In the direction `d` of the largest `|n_d|` of Youngs'
//! normal (see [`crate::flow::plic`]), with `s = sign(n_d)`, the column along `d` at
//! transverse offset `(p, q)` in `{-1, 0, 1}^2` (3D; `p` only in 2D) is walked from the row of
//! the cell (`r = 0`) to the nearest full cell (`f >= 1 - 1e-6`) on the phase side (`r = r_f`,
//! towards `-s`) and the nearest empty one (`f <= 1e-6`, `r = r_e`) on the other, each at most
//! 5 cells away; the column is then closed in the orientation of `n`, and the height of the
//! interface above the centre of the cell is
//!
//! ```text
//! s = +1:  y_pq = r_f - 1/2 + sum_{r=r_f}^{r_e} f_{pq,r},
//! s = -1:  y_pq = r_f + 1/2 - sum_{r=r_e}^{r_f} f_{pq,r}
//! ```
//!
//! (with the fixed window `r = -3..3` of 7-cell columns this is `y = s (sum f - 7/2)`). The
//! reach of 5 instead of 3 is a measured choice: with 3, on a sphere of `R = 16 h` 22 % of the
//! cut cells (those near the diagonals, where a 3x3 block of columns spans more than 7 cells)
//! fell back to the fit, against 1.2 % with 5, and on a circle of `R = 32 h` the L2 error was
//! 3.9e-3 instead of 4.9e-4 (worse than at `R = 16 h`). A column not closed within the reach is
//! not usable. All heights share the origin (the centre of the cell), so with central
//! differences
//!
//! ```text
//! h_x = (y_{1,0} - y_{-1,0}) / 2,   h_xx = y_{1,0} - 2 y_{0,0} + y_{-1,0}      (same in y),
//! h_xy = (y_{1,1} - y_{1,-1} - y_{-1,1} + y_{-1,-1}) / 4,
//! 2D: kappa = -s h_xx / (1 + h_x^2)^(3/2),
//! 3D: kappa = -s (h_xx (1 + h_y^2) + h_yy (1 + h_x^2) - 2 h_xy h_x h_y) / (1 + h_x^2 + h_y^2)^(3/2).
//! ```
//!
//! The factor `-s` turns the curvature of the graph `y(x)` into that of the phase: with the
//! phase below (`s = 1`) a convex cap is a concave graph (`h_xx < 0`).
//!
//! # Fallbacks
//!
//! A cell without heights along the largest normal component tries, in order:
//!
//! 1. heights in the other directions, by decreasing `|n_d|` (`n_d != 0`);
//! 2. in 2D and only for a cut cell (`0 < f < 1`), a least-squares fit, weighted by the facet
//!    areas (lengths in 2D), through the centroids `p_i` of the PLIC facets (Youngs' normal, the
//!    plane constant of `f`) of the cell and its 8 (2D) or 26 (3D) neighbours with `0 < f < 1`,
//!    in the frame of the cell's normal `n` with tangents `t_1, t_2` and its origin at the
//!    cell's own centroid (the cell centre if the cell is not cut): `(x, y, z) = ((p - o) .
//!    t_1, (p - o) . t_2, (p - o) . n)`,
//!
//!    ```text
//!    2D: z = a_0 + a_1 x + a_2 x^2,                       kappa = -2 a_2 / (1 + a_1^2)^(3/2),
//!    3D: z = a_0 + a_1 x + a_2 y + a_3 x^2 + a_4 x y + a_5 y^2,
//!        kappa = -2 (a_3 (1 + a_2^2) + a_5 (1 + a_1^2) - a_4 a_1 a_2) / (1 + a_1^2 + a_2^2)^(3/2),
//!    ```
//!
//!    which needs at least 3 (6) facets and a non-singular normal matrix (Popinet 2009, Sec. 4,
//!    falls back on a least-squares parabola through interface points of the neighbourhood);
//! 3. the mean of the values that the neighbours (the same 3x3 or 3x3x3 block, clamped at walls
//!    like every stencil) got from the stages before;
//! 4. the facet fit of stage 2 (every cell it was not tried on);
//! 5. the mean of every value the neighbours got.
//!
//! Each stage reads only the values of the stages before it. Which cells try the fit before the
//! neighbours' mean is a measured choice. With exact curvature the static drops at 8 cells per
//! radius (3D at density ratio 1, 2D at 1000) keep max|u| mu / sigma below 3e-11, so the
//! curvature is what drives their currents:
//!
//! - 3D, the fit first for every cell: a static drop (La = 12000, density ratio 1, one
//!   capillary time) at 16 cells per radius had currents max|u| mu / sigma growing to 1.5e-2
//!   and a Laplace jump 3.3 % low; the fit first only for cut cells: at 8 cells per radius
//!   2.8e-3 and growing; the mean first for every cell: 6.1e-5 and +0.05 %. (The cells without
//!   heights are mostly empty (f = 0) neighbours of cut cells: 383 of 447 on a sphere of
//!   R = 16 h; the fit alone has an L2 error of 1.8e-2 on a sphere of R = 10 h, heights 2.6e-3
//!   at R = 16 h.)
//! - 2D, 8 cells per radius, 100 capillary times, density ratio 1000: the fit first for every
//!   cell gave currents up to 0.11 and a jump 56 % off; the mean first for uncut cells 1.1e-2
//!   and 0.80 %. The mean first for cut cells too gave the Hysing case-1 bubble at h = 1/40 a
//!   least circularity of 0.68 (0.90 with the fit first for cut cells, TP2D 0.90).
//!
//! # Which uncut cells
//!
//! [`CurvatureCells::Neighbours`] (the default, and [`curvature`]) gives a value to every uncut
//! cell beside a cell of another fraction, so the empty and full cells beside a cut cell get
//! their own heights. [`CurvatureCells::Interfacial`] gives one only to a full cell beside an
//! empty one and the reverse (Basilisk's `interfacial()`), so that a face between a cut and an
//! uncut cell reads the cut cell's value alone. Measured on a drop centred on a cell centre
//! (La = 1200, D / h = 25.6): an empty cell beside a sliver (f = 0.0027) near the diagonal got
//! heights 0.3 % above the cut cells' values and held the largest current at 2.5e-6 m/s; with
//! `Interfacial` it fell below 1e-7 m/s (the solver's test
//! `uncut_cells_curvature_holds_currents_that_interfacial_cells_remove`).
//!
//! A cell none of them reaches is left undefined (`kappa = 0`). `|kappa|` is clipped to `1/h`,
//! the largest curvature the grid resolves. On a wall axis every stencil is extended by clamping
//! the index (zero-gradient extension, [`Grid::clamped`]), which is exact for an interface
//! meeting the wall at 90 degrees.
//!
//! # Cost and determinism
//!
//! One pass over the cells finds those that need a value (uniform cells are skipped after at
//! most `2 dims` comparisons); only they gather their 5x5x5 (5x5) block for the normals and the
//! fit and walk their height columns. Every cell's value is a function of `f` alone (the
//! averages read only the values of the first stage), so the rayon tasks give the same bits
//! whatever the number of threads.

use rayon::prelude::*;

use super::grid::{Boundary, Grid};
use crate::flow::plic;
use crate::SchemeError;

/// Tolerance of a full (`f >= 1 - CLOSED`) or empty (`f <= CLOSED`) end of a height column.
const CLOSED: f64 = 1e-6;

/// How far (cells) a height column may reach from the cell's own row on either side.
const REACH: isize = 5;

/// How far outside `[0, 1]` an input fraction may lie (it is then clamped).
const F_SLACK: f64 = 1e-9;

/// How many cells took their curvature from each method.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CurvatureStats {
    /// Heights along the largest normal component.
    pub heights: usize,
    /// Heights along another direction.
    pub other_direction: usize,
    /// The parabola (paraboloid) fit through facet centroids.
    pub fitted: usize,
    /// The mean of the neighbours' values.
    pub averaged: usize,
    /// Cells whose `|kappa|` was clipped to `1/h` (counted also under their method).
    pub clipped: usize,
    /// Cells that need a value but got none (`kappa = 0`, `defined = false`).
    pub undefined: usize,
}

/// Which uncut cells get a curvature besides the cut ones (`0 < f < 1`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CurvatureCells {
    /// Every uncut cell whose fraction differs from that of a face neighbour (the empty and
    /// full cells beside a cut cell too).
    #[default]
    Neighbours,
    /// Only a full cell with an empty face neighbour and an empty cell with a full one: the
    /// cells of Basilisk's `interfacial()` (`src/curvature.h`). A face between a cut and an
    /// uncut cell then takes the cut cell's value alone.
    Interfacial,
}

impl CurvatureCells {
    /// Whether a cell of fraction `fc` needs a curvature because of a face neighbour of
    /// fraction `fm` (both clamped to `[0, 1]`; `fc` is 0 or 1, a cut cell always has one).
    fn needs(self, fc: f64, fm: f64) -> bool {
        match self {
            CurvatureCells::Neighbours => fm != fc,
            CurvatureCells::Interfacial => fm == 1.0 - fc,
        }
    }
}

/// Curvature per cell.
#[derive(Clone, Debug, PartialEq)]
pub struct CurvatureField {
    /// Curvature [1/m], 0 where not defined.
    pub kappa: Vec<f64>,
    /// Whether the cell has a curvature.
    pub defined: Vec<bool>,
}

impl CurvatureField {
    /// A field of `grid.len()` undefined cells.
    pub fn new(grid: &Grid) -> Self {
        CurvatureField { kappa: vec![0.0; grid.len()], defined: vec![false; grid.len()] }
    }
}

/// Which method gave a cell's value.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Method {
    Heights,
    OtherDirection,
    Fitted,
}

/// The fractions of the 5x5x5 cells around a cell, offsets `-2..=2` per axis, clamped to
/// `[0, 1]`; a 2D grid repeats its single z layer.
struct Block {
    v: [f64; 125],
}

impl Block {
    fn gather(grid: &Grid, f: &[f64], c: [usize; 3]) -> Self {
        let axis = |a: usize| -> [usize; 5] { std::array::from_fn(|t| grid.clamped(c, a, t as isize - 2)[a]) };
        let (ii, jj, kk) = (axis(0), axis(1), axis(2));
        let mut v = [0.0; 125];
        for (c2, &k) in kk.iter().enumerate() {
            for (c1, &j) in jj.iter().enumerate() {
                for (c0, &i) in ii.iter().enumerate() {
                    v[c0 + 5 * (c1 + 5 * c2)] = f[grid.idx(i, j, k)].clamp(0.0, 1.0);
                }
            }
        }
        Block { v }
    }

    #[inline]
    fn at(&self, o: [isize; 3]) -> f64 {
        self.v[(o[0] + 2) as usize + 5 * ((o[1] + 2) as usize + 5 * (o[2] + 2) as usize)]
    }

    /// Youngs' normal of the cell at offset `o` (each component in `-2..=2`), in 3D.
    fn normal_3d(&self, o: [isize; 3]) -> [f64; 3] {
        let b: [[[f64; 3]; 3]; 3] = std::array::from_fn(|a| {
            std::array::from_fn(|b| {
                std::array::from_fn(|c| self.at([o[0] + a as isize - 1, o[1] + b as isize - 1, o[2] + c as isize - 1]))
            })
        });
        plic::youngs_normal(&b)
    }

    /// Youngs' normal of the cell at offset `o` in the plane `o[2] = 0`, in 2D.
    fn normal_2d(&self, o: [isize; 3]) -> [f64; 2] {
        let b: [[f64; 3]; 3] = std::array::from_fn(|a| {
            std::array::from_fn(|b| self.at([o[0] + a as isize - 1, o[1] + b as isize - 1, 0]))
        });
        plic::youngs_normal_2d(&b)
    }
}

/// Youngs' normal of the centre cell, as a 3-vector (z = 0 in 2D).
fn centre_normal(b: &Block, dims: usize) -> [f64; 3] {
    if dims == 2 {
        let [x, y] = b.normal_2d([0; 3]);
        [x, y, 0.0]
    } else {
        b.normal_3d([0; 3])
    }
}

/// The height (cell units, above the centre of cell `c`) of the interface in the column along
/// `d` through `base`, phase below for `s = 1`: the walk from `r = 0` to the nearest full cell
/// on the phase side and the nearest empty cell on the other, each within `REACH` cells.
fn column_height(grid: &Grid, f: &[f64], base: [usize; 3], d: usize, s: f64) -> Option<f64> {
    let at = |r: isize| {
        let [i, j, k] = grid.clamped(base, d, r);
        f[grid.idx(i, j, k)].clamp(0.0, 1.0)
    };
    let step = if s > 0.0 { -1 } else { 1 };
    let full = (0..=REACH).map(|t| t * step).find(|&r| at(r) >= 1.0 - CLOSED)?;
    let empty = (0..=REACH).map(|t| -t * step).find(|&r| at(r) <= CLOSED)?;
    let (lo, hi) = (full.min(empty), full.max(empty));
    let sum: f64 = (lo..=hi).map(at).sum();
    Some(if s > 0.0 { lo as f64 - 0.5 + sum } else { hi as f64 + 0.5 - sum })
}

/// Curvature in cells (`kappa h`) of cell `c` from the heights along axis `d` with orientation
/// `s = +-1`, or `None` if a column is not closed.
fn heights_kappa(grid: &Grid, f: &[f64], c: [usize; 3], d: usize, s: f64) -> Option<f64> {
    let dims = grid.dims();
    let t: [usize; 2] = match (dims, d) {
        (2, _) => [1 - d, 2],
        (_, 0) => [1, 2],
        (_, 1) => [0, 2],
        _ => [0, 1],
    };
    let span: isize = if dims == 2 { 0 } else { 1 };
    let mut y = [[0.0; 3]; 3];
    for p in -1..=1isize {
        for q in -span..=span {
            let base = grid.clamped(grid.clamped(c, t[0], p), t[1], q);
            y[(p + 1) as usize][(q + 1) as usize] = column_height(grid, f, base, d, s)?;
        }
    }
    let hx = 0.5 * (y[2][1] - y[0][1]);
    let hxx = y[2][1] - 2.0 * y[1][1] + y[0][1];
    if dims == 2 {
        return Some(-s * hxx / (1.0 + hx * hx).powf(1.5));
    }
    let hy = 0.5 * (y[1][2] - y[1][0]);
    let hyy = y[1][2] - 2.0 * y[1][1] + y[1][0];
    let hxy = 0.25 * (y[2][2] - y[2][0] - y[0][2] + y[0][0]);
    let num = hxx * (1.0 + hy * hy) + hyy * (1.0 + hx * hx) - 2.0 * hxy * hx * hy;
    Some(-s * num / (1.0 + hx * hx + hy * hy).powf(1.5))
}

/// Centroid and length of the segment `m . x = alpha` inside the unit square (cell units).
fn facet_centroid_2d(m: [f64; 2], alpha: f64) -> Option<([f64; 2], f64)> {
    const CORNERS: [[f64; 2]; 4] = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let phi = |p: [f64; 2]| m[0] * p[0] + m[1] * p[1] - alpha;
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(4);
    for e in 0..4 {
        let (a, b) = (CORNERS[e], CORNERS[(e + 1) % 4]);
        let (fa, fb) = (phi(a), phi(b));
        if (fa <= 0.0) != (fb <= 0.0) {
            let t = fa / (fa - fb);
            pts.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
        }
    }
    // the two ends are the pair farthest apart (a corner on the line is found twice)
    let mut best: Option<([f64; 2], [f64; 2], f64)> = None;
    for (i, p) in pts.iter().enumerate() {
        for q in &pts[i + 1..] {
            let d2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
            if best.is_none_or(|(_, _, b)| d2 > b) {
                best = Some((*p, *q, d2));
            }
        }
    }
    best.map(|(p, q, d2)| ([0.5 * (p[0] + q[0]), 0.5 * (p[1] + q[1])], d2.sqrt()))
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Two unit tangents completing the unit normal `n` to a right-handed frame.
fn tangents(n: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let a = (0..3).min_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs())).unwrap_or(0);
    let mut e = [0.0; 3];
    e[a] = 1.0;
    let t1 = cross(n, e);
    let l = dot(t1, t1).sqrt();
    let t1 = t1.map(|c| c / l);
    (t1, cross(n, t1))
}

/// Area centroid and area of the polygon `m . x = alpha` inside the unit cube (cell units), `m`
/// a unit normal.
fn facet_centroid_3d(m: [f64; 3], alpha: f64) -> Option<([f64; 3], f64)> {
    let phi = |p: [f64; 3]| dot(m, p) - alpha;
    let mut pts: Vec<[f64; 3]> = Vec::with_capacity(12);
    for a in 0..3 {
        let (b, c) = ((a + 1) % 3, (a + 2) % 3);
        for (u, v) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let mut p = [0.0; 3];
            p[b] = u;
            p[c] = v;
            let mut q = p;
            q[a] = 1.0;
            let (fp, fq) = (phi(p), phi(q));
            if (fp <= 0.0) != (fq <= 0.0) {
                let t = fp / (fp - fq);
                p[a] = t;
                pts.push(p);
            }
        }
    }
    if pts.len() < 3 {
        return None;
    }
    let k = 1.0 / pts.len() as f64;
    let mean = [0, 1, 2].map(|i| pts.iter().map(|p| p[i]).sum::<f64>() * k);
    let (t1, t2) = tangents(m);
    let angle = |p: &[f64; 3]| {
        let r = [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]];
        dot(r, t2).atan2(dot(r, t1))
    };
    pts.sort_by(|p, q| angle(p).total_cmp(&angle(q)));
    let (mut area, mut acc) = (0.0, [0.0; 3]);
    for i in 0..pts.len() {
        let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
        let tri = 0.5
            * dot(
                cross(
                    [p[0] - mean[0], p[1] - mean[1], p[2] - mean[2]],
                    [q[0] - mean[0], q[1] - mean[1], q[2] - mean[2]],
                ),
                m,
            );
        area += tri;
        for j in 0..3 {
            acc[j] += tri * (mean[j] + p[j] + q[j]) / 3.0;
        }
    }
    if area > 1e-14 {
        Some((acc.map(|c| c / area), area))
    } else {
        Some((mean, area.max(0.0)))
    }
}

/// Facet centroid of the cell at offset `o`, relative to the centre of the centre cell (cell
/// units), and the facet's area (length in 2D), or `None` if the cell is not cut.
fn facet_point(b: &Block, dims: usize, o: [isize; 3]) -> Option<([f64; 3], f64)> {
    let fc = b.at(o);
    if !(fc > 0.0 && fc < 1.0) {
        return None;
    }
    let shift = |c: f64, oo: isize| c + oo as f64 - 0.5;
    if dims == 2 {
        let m = b.normal_2d(o);
        if m == [0.0; 2] {
            return None;
        }
        let (p, w) = facet_centroid_2d(m, plic::alpha_2d(m, fc))?;
        Some(([shift(p[0], o[0]), shift(p[1], o[1]), 0.0], w))
    } else {
        let m = b.normal_3d(o);
        if m == [0.0; 3] {
            return None;
        }
        let (p, w) = facet_centroid_3d(m, plic::alpha(m, fc))?;
        Some(([shift(p[0], o[0]), shift(p[1], o[1]), shift(p[2], o[2])], w))
    }
}

/// Solves the symmetric `N x N` system `a x = r` by Gaussian elimination with partial pivoting;
/// `None` if a pivot is below `1e-10` of the largest diagonal entry.
fn solve<const N: usize>(mut a: [[f64; N]; N], mut r: [f64; N]) -> Option<[f64; N]> {
    let scale = (0..N).fold(0.0f64, |s, i| s.max(a[i][i].abs()));
    if scale == 0.0 {
        return None;
    }
    for col in 0..N {
        let piv = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[piv][col].abs() <= 1e-10 * scale {
            return None;
        }
        a.swap(col, piv);
        r.swap(col, piv);
        for row in col + 1..N {
            let g = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (x, p) in a[row][col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= g * p;
            }
            r[row] -= g * r[col];
        }
    }
    let mut x = [0.0; N];
    for row in (0..N).rev() {
        let s: f64 = (row + 1..N).map(|c| a[row][c] * x[c]).sum();
        x[row] = (r[row] - s) / a[row][row];
    }
    Some(x)
}

/// Weighted least-squares `z = sum_j a_j phi_j(x, y)` through the points `(x, y, z)` of
/// weights `w`.
fn least_squares<const N: usize>(pts: &[([f64; 3], f64)], basis: fn(f64, f64) -> [f64; N]) -> Option<[f64; N]> {
    if pts.len() < N {
        return None;
    }
    let mut a = [[0.0; N]; N];
    let mut r = [0.0; N];
    for &(p, w) in pts {
        let phi = basis(p[0], p[1]);
        for i in 0..N {
            for j in 0..N {
                a[i][j] += w * phi[i] * phi[j];
            }
            r[i] += w * phi[i] * p[2];
        }
    }
    solve(a, r)
}

/// Curvature in cells from the fit through the facet centroids (module docs, fallback 2).
fn fitted_kappa(b: &Block, dims: usize, n: [f64; 3]) -> Option<f64> {
    let origin = facet_point(b, dims, [0; 3]).map_or([0.0; 3], |(p, _)| p);
    let span: isize = if dims == 2 { 0 } else { 1 };
    let (t1, t2) = if dims == 2 { ([-n[1], n[0], 0.0], [0.0, 0.0, 1.0]) } else { tangents(n) };
    let mut local = Vec::with_capacity(27);
    for k in -span..=span {
        for j in -1..=1isize {
            for i in -1..=1isize {
                if let Some((p, w)) = facet_point(b, dims, [i, j, k]) {
                    let r = [p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]];
                    local.push(([dot(r, t1), dot(r, t2), dot(r, n)], w));
                }
            }
        }
    }
    if dims == 2 {
        let pts: Vec<([f64; 3], f64)> = local.iter().map(|&(p, w)| ([p[0], 0.0, p[2]], w)).collect();
        let a = least_squares(&pts, |x, _| [1.0, x, x * x])?;
        Some(-2.0 * a[2] / (1.0 + a[1] * a[1]).powf(1.5))
    } else {
        let a = least_squares(&local, |x, y| [1.0, x, y, x * x, x * y, y * y])?;
        let num = a[3] * (1.0 + a[2] * a[2]) + a[5] * (1.0 + a[1] * a[1]) - a[4] * a[1] * a[2];
        Some(-2.0 * num / (1.0 + a[1] * a[1] + a[2] * a[2]).powf(1.5))
    }
}

/// Curvature in cells of cell `c` by heights (in the direction of the largest normal
/// component, then the others), with the direction's rank.
fn heights_of_cell(grid: &Grid, f: &[f64], c: usize) -> Option<(f64, Method)> {
    let dims = grid.dims();
    let cell = grid.cell(c);
    let n = centre_normal(&Block::gather(grid, f, cell), dims);
    if n == [0.0; 3] {
        return None;
    }
    let mut order = [0usize, 1, 2];
    order[..dims].sort_by(|&i, &j| n[j].abs().total_cmp(&n[i].abs()));
    for (rank, &d) in order[..dims].iter().enumerate() {
        if n[d] == 0.0 {
            break;
        }
        if let Some(k) = heights_kappa(grid, f, cell, d, n[d].signum()) {
            return Some((k, if rank == 0 { Method::Heights } else { Method::OtherDirection }));
        }
    }
    None
}

/// Curvature in cells of cell `c` from the fit through the facet centroids of its block.
fn fit_of_cell(grid: &Grid, f: &[f64], c: usize) -> Option<f64> {
    let dims = grid.dims();
    let b = Block::gather(grid, f, grid.cell(c));
    let n = centre_normal(&b, dims);
    if n == [0.0; 3] {
        return None;
    }
    fitted_kappa(&b, dims, n).filter(|k| k.is_finite())
}

/// The mean of the defined values in the 3x3 (2D) or 3x3x3 block around cell `c` (clamped at
/// walls), `None` if there is none.
fn neighbour_mean(grid: &Grid, out: &CurvatureField, c: usize) -> Option<f64> {
    let span: isize = if grid.dims() == 2 { 0 } else { 1 };
    let cc = grid.cell(c);
    let (mut sum, mut count) = (0.0, 0usize);
    for dk in -span..=span {
        for dj in -1..=1isize {
            for di in -1..=1isize {
                let [i, j, k] = grid.clamped(grid.clamped(grid.clamped(cc, 0, di), 1, dj), 2, dk);
                let m = grid.idx(i, j, k);
                if out.defined[m] {
                    sum += out.kappa[m];
                    count += 1;
                }
            }
        }
    }
    (count > 0).then(|| sum / count as f64)
}

/// One fallback stage: `value` of every cell of `pending` (in parallel, from `out` as the
/// stages before left it), split into the cells that got one and those still without.
fn stage(
    out: &CurvatureField,
    pending: &[usize],
    value: impl Fn(&CurvatureField, usize) -> Option<f64> + Sync,
) -> (Vec<(usize, f64)>, Vec<usize>) {
    let values: Vec<Option<f64>> = pending.par_iter().map(|&c| value(out, c)).collect();
    let (mut got, mut rest) = (Vec::new(), Vec::new());
    for (&c, v) in pending.iter().zip(values) {
        match v {
            Some(k) => got.push((c, k)),
            None => rest.push(c),
        }
    }
    (got, rest)
}

/// The curvature of the interface of the fraction `f` (one value per cell, in `[0, 1]` up to
/// 1e-9) into `out` (module docs) on the cells of [`CurvatureCells::Neighbours`], with the
/// number of cells per method. Refuses arrays whose length is not `grid.len()`, non-finite
/// fractions and fractions outside `[-1e-9, 1 + 1e-9]`.
pub fn curvature(grid: &Grid, f: &[f64], out: &mut CurvatureField) -> Result<CurvatureStats, SchemeError> {
    curvature_on(grid, f, CurvatureCells::Neighbours, out)
}

/// [`curvature`] on the cut cells and the uncut ones that `cells` names.
pub fn curvature_on(
    grid: &Grid,
    f: &[f64],
    cells: CurvatureCells,
    out: &mut CurvatureField,
) -> Result<CurvatureStats, SchemeError> {
    if !(grid.h.is_finite() && grid.h > 0.0) || grid.n.contains(&0) {
        return Err(SchemeError::Setup(format!("curvature: bad grid, n = {:?}, h = {}", grid.n, grid.h)));
    }
    let len = grid.len();
    for (name, l) in [("f", f.len()), ("out.kappa", out.kappa.len()), ("out.defined", out.defined.len())] {
        if l != len {
            return Err(SchemeError::Setup(format!("curvature: {name} has {l} values, the grid {len} cells")));
        }
    }
    if let Some(c) = f.iter().position(|v| !(v.is_finite() && *v >= -F_SLACK && *v <= 1.0 + F_SLACK)) {
        return Err(SchemeError::Setup(format!(
            "curvature: volume fraction f[{c}] = {} is not a finite value in [0, 1]",
            f[c]
        )));
    }
    let [n0, n1, n2] = grid.n;
    let rows: Vec<Vec<usize>> = (0..n1 * n2)
        .into_par_iter()
        .map(|r| {
            let (j, k) = (r % n1, r / n1);
            let base = grid.idx(0, j, k);
            // the first cells of the neighbouring rows in y (and z), none beyond a wall
            let rows: Vec<usize> = (1..grid.dims())
                .flat_map(|a| [-1, 1].map(|d| grid.offset([0, j, k], a, d)))
                .flatten()
                .map(|[_, jj, kk]| grid.idx(0, jj, kk))
                .collect();
            let wrap = grid.bc[0] == Boundary::Periodic;
            (0..n0)
                .filter(|&i| {
                    let fc = f[base + i].clamp(0.0, 1.0);
                    if fc > 0.0 && fc < 1.0 {
                        return true;
                    }
                    let differs = |m: usize| cells.needs(fc, f[m].clamp(0.0, 1.0));
                    let left = if i > 0 { Some(i - 1) } else { wrap.then_some(n0 - 1) };
                    let right = if i + 1 < n0 { Some(i + 1) } else { wrap.then_some(0) };
                    left.is_some_and(|x| differs(base + x))
                        || right.is_some_and(|x| differs(base + x))
                        || rows.iter().any(|&b| differs(b + i))
                })
                .map(|i| base + i)
                .collect()
        })
        .collect();
    let todo: Vec<usize> = rows.into_iter().flatten().collect();
    // a cut cell in 2D takes the fit in the first stage, with the heights; every other cell
    // after the neighbours' mean (module docs)
    let fit_first = |c: usize| grid.dims() == 2 && f[c] > 0.0 && f[c] < 1.0;
    let first: Vec<Option<(f64, Method)>> = todo
        .par_iter()
        .map(|&c| {
            heights_of_cell(grid, f, c).or_else(|| {
                if fit_first(c) {
                    fit_of_cell(grid, f, c).map(|k| (k, Method::Fitted))
                } else {
                    None
                }
            })
        })
        .collect();

    out.kappa.fill(0.0);
    out.defined.fill(false);
    let limit = 1.0 / grid.h;
    let mut stats = CurvatureStats::default();
    let clip = |k: f64, stats: &mut CurvatureStats| {
        if k.abs() > limit {
            stats.clipped += 1;
            limit.copysign(k)
        } else {
            k
        }
    };
    let mut pending = Vec::new();
    for (&c, r) in todo.iter().zip(&first) {
        match *r {
            Some((k, method)) => {
                match method {
                    Method::Heights => stats.heights += 1,
                    Method::OtherDirection => stats.other_direction += 1,
                    Method::Fitted => stats.fitted += 1,
                }
                out.kappa[c] = clip(k / grid.h, &mut stats);
                out.defined[c] = true;
            }
            None => pending.push(c),
        }
    }
    // each later stage reads only the values of the stages before it
    let (means, rest) = stage(out, &pending, |o, c| neighbour_mean(grid, o, c));
    for (c, k) in means {
        stats.averaged += 1;
        (out.kappa[c], out.defined[c]) = (k, true);
    }
    let (fits, last) = stage(out, &rest, |_, c| fit_of_cell(grid, f, c));
    for (c, k) in fits {
        stats.fitted += 1;
        (out.kappa[c], out.defined[c]) = (clip(k / grid.h, &mut stats), true);
    }
    let (means, undefined) = stage(out, &last, |o, c| neighbour_mean(grid, o, c));
    for (c, k) in means {
        stats.averaged += 1;
        (out.kappa[c], out.defined[c]) = (k, true);
    }
    stats.undefined = undefined.len();
    Ok(stats)
}

#[cfg(test)]
mod tests;
