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
/// 1e-9) into `out` (module docs), with the number of cells per method. Refuses arrays whose
/// length is not `grid.len()`, non-finite fractions and fractions outside `[-1e-9, 1 + 1e-9]`.
pub fn curvature(grid: &Grid, f: &[f64], out: &mut CurvatureField) -> Result<CurvatureStats, SchemeError> {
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
                    let differs = |m: usize| f[m].clamp(0.0, 1.0) != fc;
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
    let cells: Vec<usize> = rows.into_iter().flatten().collect();
    // a cut cell in 2D takes the fit in the first stage, with the heights; every other cell
    // after the neighbours' mean (module docs)
    let fit_first = |c: usize| grid.dims() == 2 && f[c] > 0.0 && f[c] < 1.0;
    let first: Vec<Option<(f64, Method)>> = cells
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
    for (&c, r) in cells.iter().zip(&first) {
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
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// SplitMix64 (Steele, Lea & Flood 2014): a seeded stream of numbers in `[0, 1)`.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// 8-point Gauss–Legendre nodes and weights on `[-1, 1]` (symmetric pairs).
    const GL8: [(f64, f64); 4] = [
        (0.183_434_642_495_649_8, 0.362_683_783_378_362),
        (0.525_532_409_916_329, 0.313_706_645_877_887_3),
        (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
        (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
    ];

    /// Area of the disc of radius `r` centred at the origin inside `[x0, x1] x [y0, y1]`, exact:
    /// the chord length `clamp(s, y0, y1) - clamp(-s, y0, y1)`, `s = sqrt(r^2 - x^2)`, is
    /// integrated in x piece by piece between the points where `s` crosses `|y0|`, `|y1|`,
    /// with `int s dx = (x s + r^2 asin(x / r)) / 2`.
    fn disc_box_area(r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        let (a, b) = (x0.max(-r), x1.min(r));
        if r <= 0.0 || a >= b || y0 >= r || y1 <= -r {
            return 0.0;
        }
        let mut pts = vec![a, b];
        for y in [y0, y1] {
            if y.abs() < r {
                let t = (r * r - y * y).sqrt();
                pts.extend([-t, t].into_iter().filter(|&x| x > a && x < b));
            }
        }
        pts.sort_by(f64::total_cmp);
        let prim = |x: f64| 0.5 * (x * (r * r - x * x).max(0.0).sqrt() + r * r * (x / r).clamp(-1.0, 1.0).asin());
        let mut area = 0.0;
        for w in pts.windows(2) {
            let (p, q) = (w[0], w[1]);
            let s = (r * r - (0.5 * (p + q)).powi(2)).sqrt();
            let upper = if s >= y1 {
                y1 * (q - p)
            } else if s > y0 {
                prim(q) - prim(p)
            } else {
                y0 * (q - p)
            };
            let lower = if -s <= y0 {
                y0 * (q - p)
            } else if -s < y1 {
                prim(p) - prim(q)
            } else {
                y1 * (q - p)
            };
            area += upper - lower;
        }
        area
    }

    /// Volume of the ball of radius `r` centred at the origin inside the box `[lo, hi]`: the
    /// disc areas of the (x, z) sections integrated in y by Gauss–Legendre on the pieces
    /// between the y where the section's radius crosses the box's edge and corner distances
    /// (where the integrand loses smoothness), each piece cut in 4.
    fn ball_box_volume(r: f64, lo: [f64; 3], hi: [f64; 3]) -> f64 {
        let (a, b) = (lo[1].max(-r), hi[1].min(r));
        if a >= b {
            return 0.0;
        }
        let mut pts = vec![a, b];
        let mut qs = vec![lo[0] * lo[0], hi[0] * hi[0], lo[2] * lo[2], hi[2] * hi[2]];
        for x in [lo[0], hi[0]] {
            for z in [lo[2], hi[2]] {
                qs.push(x * x + z * z);
            }
        }
        for q in qs {
            if q < r * r {
                let t = (r * r - q).sqrt();
                pts.extend([-t, t].into_iter().filter(|&y| y > a && y < b));
            }
        }
        pts.sort_by(f64::total_cmp);
        let mut vol = 0.0;
        for w in pts.windows(2) {
            for part in 0..4 {
                let p = w[0] + (w[1] - w[0]) * part as f64 / 4.0;
                let half = (w[1] - w[0]) / 8.0;
                let mid = p + half;
                for &(x, wt) in &GL8 {
                    for y in [mid - half * x, mid + half * x] {
                        let s = (r * r - y * y).max(0.0).sqrt();
                        vol += wt * half * disc_box_area(s, lo[0], hi[0], lo[2], hi[2]);
                    }
                }
            }
        }
        vol
    }

    /// Exact fractions of a disc (2D grid) or ball (3D) of radius `r` at `centre`, in cells.
    fn round_fractions(grid: &Grid, centre: [f64; 3], r: f64) -> Vec<f64> {
        (0..grid.len())
            .map(|c| {
                let cell = grid.cell(c);
                let lo: [f64; 3] = std::array::from_fn(|a| cell[a] as f64 - centre[a]);
                let hi = lo.map(|x| x + 1.0);
                let dims = grid.dims();
                let near: f64 = (0..dims).map(|a| (lo[a].max(0.0) + (-hi[a]).max(0.0)).powi(2)).sum();
                let far: f64 = (0..dims).map(|a| lo[a].abs().max(hi[a].abs()).powi(2)).sum();
                if far <= r * r {
                    1.0
                } else if near >= r * r {
                    0.0
                } else if dims == 2 {
                    disc_box_area(r, lo[0], hi[0], lo[1], hi[1])
                } else {
                    ball_box_volume(r, lo, hi)
                }
            })
            .collect()
    }

    /// The definition of the cells that need a curvature (module docs), cell by cell: `0 < f < 1`,
    /// or `f` differs from a face neighbour; the fast scan of [`curvature`] must agree with it.
    fn needs_value(grid: &Grid, f: &[f64], c: [usize; 3]) -> bool {
        let fc = f[grid.idx(c[0], c[1], c[2])].clamp(0.0, 1.0);
        if fc > 0.0 && fc < 1.0 {
            return true;
        }
        (0..grid.dims()).any(|a| {
            [-1, 1]
                .iter()
                .any(|&d| grid.offset(c, a, d).is_some_and(|[i, j, k]| f[grid.idx(i, j, k)].clamp(0.0, 1.0) != fc))
        })
    }

    fn periodic(n: [usize; 3], h: f64) -> Grid {
        Grid::new(n, h, [Boundary::Periodic; 3]).unwrap()
    }

    /// Max and L2 relative errors of `kappa` against `exact` over the cells with `0 < f < 1`.
    fn errors(f: &[f64], out: &CurvatureField, exact: f64) -> (f64, f64) {
        let (mut max, mut sq, mut count) = (0.0f64, 0.0, 0usize);
        for (c, &fc) in f.iter().enumerate() {
            if fc > 0.0 && fc < 1.0 {
                assert!(out.defined[c]);
                let e = (out.kappa[c] - exact).abs() / exact.abs();
                max = max.max(e);
                sq += e * e;
                count += 1;
            }
        }
        (max, (sq / count as f64).sqrt())
    }

    /// Every cell that needs a value has one; values finite and within `1/h`.
    fn check_complete(grid: &Grid, f: &[f64], out: &CurvatureField, stats: &CurvatureStats) {
        assert_eq!(stats.undefined, 0);
        for c in 0..grid.len() {
            assert_eq!(out.defined[c], needs_value(grid, f, grid.cell(c)), "cell {c}");
            assert!(out.kappa[c].is_finite() && out.kappa[c].abs() <= 1.0 / grid.h);
            if !out.defined[c] {
                assert_eq!(out.kappa[c], 0.0);
            }
        }
    }

    /// A disc or ball of radius `r` cells at a random offset in a periodic box; the errors of
    /// `kappa` against `(dims - 1) / (r h)`.
    fn round_case(dims: usize, r: f64, rng: &mut Rng) -> (f64, f64, CurvatureStats) {
        let m = (2.0 * r) as usize + 12;
        let h = 0.01;
        let grid = periodic([m, m, if dims == 2 { 1 } else { m }], h);
        let mut centre = [0.0; 3];
        for a in 0..dims {
            centre[a] = 0.5 * m as f64 + rng.next();
        }
        let f = round_fractions(&grid, centre, r);
        let total: f64 = f.iter().sum();
        let exact_total = if dims == 2 { PI * r * r } else { 4.0 / 3.0 * PI * r.powi(3) };
        assert!((total - exact_total).abs() < 1e-9 * exact_total, "fractions sum {total} vs {exact_total}");
        let mut out = CurvatureField::new(&grid);
        let stats = curvature(&grid, &f, &mut out).unwrap();
        check_complete(&grid, &f, &out, &stats);
        let (max, l2) = errors(&f, &out, (dims - 1) as f64 / (r * h));
        println!(
            "dims {dims} R/h {r:>4}: max {max:.3e}  L2 {l2:.3e}  sum err {:.1e}  {stats:?}",
            (total - exact_total).abs() / exact_total
        );
        (max, l2, stats)
    }

    #[test]
    fn circle_and_sphere_converge_at_second_order() {
        let mut rng = Rng(7);
        // measured (max, L2) relative errors over the cut cells; thresholds 1.3x
        let circle = [
            (4.0, 3.119e-1, 8.177e-2),
            (8.0, 1.312e-2, 8.088e-3),
            (16.0, 2.984e-3, 1.965e-3),
            (32.0, 7.661e-4, 4.882e-4),
        ];
        let sphere = [
            (4.0, 1.851e-1, 3.486e-2),
            (8.0, 2.615e-2, 6.920e-3),
            (16.0, 2.454e-2, 2.608e-3),
            (32.0, 5.573e-3, 6.119e-4),
        ];
        for (dims, table) in [(2, &circle[..]), (3, &sphere[..])] {
            let mut l2s: Vec<f64> = Vec::new();
            for &(r, max_bound, l2_bound) in table {
                let (max, l2, _) = round_case(dims, r, &mut rng);
                assert!(max < 1.3 * max_bound && l2 < 1.3 * l2_bound, "dims {dims} R/h {r}: max {max:.3e} L2 {l2:.3e}");
                if let Some(&p) = l2s.last() {
                    let order = (p / l2).log2();
                    println!("  L2 order to R/h {r}: {order:.2}");
                    // measured per doubling: circle 3.34, 2.04, 2.01; sphere 2.33, 1.41, 2.09
                    let least = if dims == 2 { 1.6 } else { 1.2 };
                    assert!(order > least, "dims {dims}: L2 order {order:.2} to R/h {r}");
                }
                l2s.push(l2);
            }
            // over R/h = 8 to 32 (measured: circle 2.03, sphere 1.75)
            let overall = (l2s[1] / l2s[3]).log2() / 2.0;
            println!("dims {dims}: L2 order from R/h 8 to 32: {overall:.2}");
            assert!(overall > 1.6, "dims {dims}: L2 order {overall:.2} from R/h 8 to 32");
        }
    }

    /// A plane `m . x = c` (cell units) on a grid: exact fractions from the PLIC volume.
    fn plane_fractions(grid: &Grid, m: [f64; 3], c: f64) -> Vec<f64> {
        (0..grid.len())
            .map(|cell| {
                let o = grid.cell(cell).map(|x| x as f64);
                if grid.dims() == 2 {
                    plic::volume_2d([m[0], m[1]], c - m[0] * o[0] - m[1] * o[1])
                } else {
                    plic::volume(m, c - dot(m, o))
                }
            })
            .collect()
    }

    /// Largest `|kappa| h` over the cells whose stencils stay off the walls (3 cells and more from
    /// every wall; every cell on a periodic axis), and all cells defined as they should be.
    fn plane_kappa(grid: &Grid, f: &[f64], margin: [usize; 3]) -> f64 {
        let mut out = CurvatureField::new(grid);
        let stats = curvature(grid, f, &mut out).unwrap();
        check_complete(grid, f, &out, &stats);
        println!("plane {:?}: {stats:?}", grid.n);
        let mut worst = 0.0f64;
        for c in 0..grid.len() {
            let cell = grid.cell(c);
            if out.defined[c] && (0..3).all(|a| cell[a] >= margin[a] && cell[a] + margin[a] < grid.n[a]) {
                worst = worst.max(out.kappa[c].abs() * grid.h);
            }
        }
        worst
    }

    #[test]
    fn planes_have_zero_curvature() {
        let walls = [Boundary::FreeSlip; 3];
        let g2 = Grid::new([24, 24, 1], 0.1, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
        let f2 = plane_fractions(&g2, [0.6, -0.8, 0.0], 0.6 * 12.3 - 0.8 * 11.7);
        let k2 = plane_kappa(&g2, &f2, [5, 5, 0]);
        let g3 = Grid::new([24, 24, 24], 0.1, walls).unwrap();
        let m = [0.83, -0.47, 0.29];
        let f3 = plane_fractions(&g3, m, dot(m, [12.3, 11.7, 12.1]));
        let k3 = plane_kappa(&g3, &f3, [5, 5, 5]);
        println!("plane |kappa| h: 2D {k2:.1e}, 3D {k3:.1e}");
        // measured: 2D 3.2e-15, 3D 5.1e-15 (heights of a plane are exact to round-off)
        assert!(k2 < 1e-12 && k3 < 1e-12, "2D {k2:e} 3D {k3:e}");
    }

    /// Heights along every direction with `n_d != 0` that closes, not only the largest, and both
    /// orientations: the curvature of a circle (sphere) to the accuracy of the main direction.
    #[test]
    fn heights_in_every_direction_agree() {
        let mut worst = [0.0f64; 2];
        let mut used = [0usize; 2];
        for dims in [2, 3] {
            let r = 10.0;
            let m = 32;
            let grid = periodic([m, m, if dims == 2 { 1 } else { m }], 1.0);
            let centre = [16.3, 15.8, if dims == 2 { 0.0 } else { 16.1 }];
            let f = round_fractions(&grid, centre, r);
            for c in 0..grid.len() {
                if !(f[c] > 0.0 && f[c] < 1.0) {
                    continue;
                }
                let cell = grid.cell(c);
                let n = centre_normal(&Block::gather(&grid, &f, cell), dims);
                for d in 0..dims {
                    if n[d] != 0.0 {
                        if let Some(k) = heights_kappa(&grid, &f, cell, d, n[d].signum()) {
                            let e = (k * r / (dims - 1) as f64 - 1.0).abs();
                            worst[dims - 2] = worst[dims - 2].max(e);
                            used[dims - 2] += 1;
                        }
                    }
                }
            }
        }
        println!(
            "heights in any direction, R/h = 10: max rel. error 2D {:.3e} ({} values), 3D {:.3e} ({})",
            worst[0], used[0], worst[1], used[1]
        );
        // measured: 2D 1.95e-2 (105 values), 3D 5.37e-2 (2183)
        assert!(worst[0] < 2.5e-2 && worst[1] < 7e-2, "{worst:?}");
    }

    /// The parabola (paraboloid) fit alone, on every cut cell of a circle (sphere) of R = 10 h.
    #[test]
    fn facet_fit_approximates_the_curvature() {
        let mut l2 = [0.0f64; 2];
        for dims in [2, 3] {
            let r = 10.0;
            let m = 32;
            let grid = periodic([m, m, if dims == 2 { 1 } else { m }], 1.0);
            let centre = [16.3, 15.8, if dims == 2 { 0.0 } else { 16.1 }];
            let f = round_fractions(&grid, centre, r);
            let (mut sq, mut count) = (0.0, 0);
            for c in 0..grid.len() {
                if f[c] > 0.0 && f[c] < 1.0 {
                    let b = Block::gather(&grid, &f, grid.cell(c));
                    let k = fitted_kappa(&b, dims, centre_normal(&b, dims)).expect("a fit on a resolved circle");
                    sq += (k * r / (dims - 1) as f64 - 1.0).powi(2);
                    count += 1;
                }
            }
            l2[dims - 2] = (sq / count as f64).sqrt();
        }
        println!("facet fit, R/h = 10: L2 rel. error 2D {:.3e}, 3D {:.3e}", l2[0], l2[1]);
        // measured: 2D 4.67e-2, 3D 1.76e-2
        assert!(l2[0] < 0.06 && l2[1] < 0.025, "{l2:?}");
    }

    #[test]
    fn facet_centroids_of_known_polygons() {
        let (p, a) = facet_centroid_3d([1.0, 0.0, 0.0], 0.3).unwrap();
        assert!(
            (p[0] - 0.3).abs() < 1e-15
                && (p[1] - 0.5).abs() < 1e-15
                && (p[2] - 0.5).abs() < 1e-15
                && (a - 1.0).abs() < 1e-15
        );
        let m = [1.0 / 3f64.sqrt(); 3];
        let (p, a) = facet_centroid_3d(m, 1.5 * m[0]).unwrap();
        // the regular hexagon through the centre, of side sqrt(2)/2: area 3 sqrt(3)/4
        assert!(p.iter().all(|x| (x - 0.5).abs() < 1e-15) && (a - 0.75 * 3f64.sqrt()).abs() < 1e-14, "{p:?} {a}");
        let (p, l) = facet_centroid_2d([1.0, 1.0], 0.5).unwrap();
        assert!((p[0] - 0.25).abs() < 1e-15 && (p[1] - 0.25).abs() < 1e-15 && (l - 0.5f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn sign_follows_the_phase() {
        let grid = periodic([24, 24, 1], 0.5);
        let f = round_fractions(&grid, [12.37, 11.81, 0.0], 6.3);
        let g: Vec<f64> = f.iter().map(|v| 1.0 - v).collect();
        let (mut a, mut b) = (CurvatureField::new(&grid), CurvatureField::new(&grid));
        curvature(&grid, &f, &mut a).unwrap();
        curvature(&grid, &g, &mut b).unwrap();
        let mut worst = 0.0f64;
        for c in 0..grid.len() {
            assert_eq!(a.defined[c], b.defined[c]);
            if f[c] > 0.0 && f[c] < 1.0 {
                assert!(a.kappa[c] > 0.0 && b.kappa[c] < 0.0, "cell {c}: {} {}", a.kappa[c], b.kappa[c]);
                worst = worst.max((a.kappa[c] + b.kappa[c]).abs() * grid.h);
            }
        }
        println!("disc vs complement: max |kappa(f) + kappa(1 - f)| h = {worst:.1e}");
        // measured: 4.4e-16 (the column sums of 1 - f round differently)
        assert!(worst < 1e-12);
    }

    #[test]
    fn under_resolved_blob_is_clipped_and_defined() {
        for dims in [2, 3] {
            let m = 12;
            let grid = periodic([m, m, if dims == 2 { 1 } else { m }], 0.25);
            let f = round_fractions(&grid, [6.21, 5.87, if dims == 2 { 0.0 } else { 6.43 }], 1.5);
            let mut out = CurvatureField::new(&grid);
            let stats = curvature(&grid, &f, &mut out).unwrap();
            println!("blob R/h = 1.5, {dims}D: {stats:?}");
            check_complete(&grid, &f, &out, &stats);
            if dims == 3 {
                // the exact 2 / (1.5 h) exceeds 1 / h: some cells reach the clip
                assert!(stats.clipped > 0);
                assert!(out.kappa.iter().any(|k| k.abs() == 1.0 / grid.h));
            }
        }
    }

    /// A cell whose Youngs normal vanishes (a symmetric blob centred on it, 2D) takes the mean of
    /// the values its neighbours got in the first stage: from heights, or, if cut, from the fit.
    #[test]
    fn symmetric_centre_takes_the_neighbour_mean() {
        let grid = periodic([12, 12, 1], 1.0);
        let f = round_fractions(&grid, [5.5, 5.5, 0.0], 1.5);
        let mut out = CurvatureField::new(&grid);
        let stats = curvature(&grid, &f, &mut out).unwrap();
        check_complete(&grid, &f, &out, &stats);
        assert!(stats.averaged >= 1, "{stats:?}");
        let c = grid.idx(5, 5, 0);
        assert!(heights_of_cell(&grid, &f, c).is_none() && fit_of_cell(&grid, &f, c).is_none());
        let (mut sum, mut count) = (0.0, 0);
        for dj in -1..=1isize {
            for di in -1..=1isize {
                let m = grid.idx((5 + di) as usize, (5 + dj) as usize, 0);
                let cut = f[m] > 0.0 && f[m] < 1.0;
                if heights_of_cell(&grid, &f, m).is_some() || (cut && fit_of_cell(&grid, &f, m).is_some()) {
                    sum += out.kappa[m];
                    count += 1;
                }
            }
        }
        assert_eq!(out.kappa[c], sum / count as f64);
    }

    #[test]
    fn walls_extend_the_stencils() {
        // a cylinder along z between NoSlip walls: every layer as the periodic one, bitwise
        let n = [24, 24, 8];
        let walled = Grid::new(n, 0.1, [Boundary::Periodic, Boundary::Periodic, Boundary::NoSlip]).unwrap();
        let per = periodic(n, 0.1);
        let disc = round_fractions(&periodic([24, 24, 1], 0.1), [12.2, 11.6, 0.0], 6.0);
        let f: Vec<f64> = (0..walled.len()).map(|c| disc[c % (24 * 24)]).collect();
        let (mut a, mut b) = (CurvatureField::new(&walled), CurvatureField::new(&per));
        let stats = curvature(&walled, &f, &mut a).unwrap();
        curvature(&per, &f, &mut b).unwrap();
        check_complete(&walled, &f, &a, &stats);
        assert!(a == b, "walled and periodic fields differ");
        let (max, _) = errors(&f, &a, 1.0 / (6.0 * 0.1));
        println!("cylinder between walls: max rel. error {max:.3e}, {stats:?}");
        // measured 3.09e-2 (R = 6 h)
        assert!(max < 4e-2);

        // a plane meeting the z walls at 90 degrees (walls on every axis): zero on the wall layers
        let g = Grid::new([20, 20, 8], 0.1, [Boundary::NoSlip; 3]).unwrap();
        let m = [0.8, 0.6, 0.0];
        let k = plane_kappa(&g, &plane_fractions(&g, m, dot(m, [10.2, 9.7, 0.0])), [5, 5, 0]);
        println!("plane at 90 degrees to the walls: max |kappa| h = {k:.1e}");
        // measured 2.3e-15
        assert!(k < 1e-12);

        // a disc cut by a wall: every cell that needs a value has one
        let g = Grid::new([20, 20, 1], 0.1, [Boundary::FreeSlip, Boundary::NoSlip, Boundary::Periodic]).unwrap();
        let f = round_fractions(&g, [3.3, 1.2, 0.0], 5.0);
        let mut out = CurvatureField::new(&g);
        let stats = curvature(&g, &f, &mut out).unwrap();
        println!("disc at a wall: {stats:?}");
        check_complete(&g, &f, &out, &stats);
    }

    #[test]
    fn bad_input_is_refused() {
        let grid = periodic([8, 8, 1], 0.1);
        let mut out = CurvatureField::new(&grid);
        let mut f = vec![0.0; 64];
        let msg = |r: Result<CurvatureStats, SchemeError>| match r {
            Err(SchemeError::Setup(m)) => m,
            other => panic!("expected a setup error, got {other:?}"),
        };
        assert!(msg(curvature(&grid, &f[..63], &mut out)).contains("f has 63"));
        let mut short = CurvatureField { kappa: vec![0.0; 10], defined: vec![false; 64] };
        assert!(msg(curvature(&grid, &f, &mut short)).contains("out.kappa"));
        for bad in [f64::NAN, f64::INFINITY, 1.0 + 1e-8, -1e-8] {
            f[9] = bad;
            assert!(msg(curvature(&grid, &f, &mut out)).contains("f[9]"));
        }
        f[9] = 1.0 + 5e-10;
        assert!(curvature(&grid, &f, &mut out).is_ok());
    }

    #[test]
    fn same_bits_on_one_and_two_threads() {
        let grid = periodic([28, 28, 28], 0.1);
        let f = round_fractions(&grid, [14.3, 13.9, 14.6], 8.0);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let mut out = CurvatureField::new(&grid);
                let stats = curvature(&grid, &f, &mut out).unwrap();
                (out.kappa.iter().map(|k| k.to_bits()).collect::<Vec<_>>(), out.defined, stats)
            })
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn time_per_call_on_a_large_grid() {
        let grid = periodic([64, 64, 128], 0.1);
        let f = round_fractions(&grid, [32.3, 31.8, 64.4], 8.0);
        let empty = vec![0.0; grid.len()];
        let mut out = CurvatureField::new(&grid);
        let stats = curvature(&grid, &f, &mut out).unwrap();
        check_complete(&grid, &f, &out, &stats);
        let time = |field: &[f64], out: &mut CurvatureField| {
            let calls = 10;
            let t = std::time::Instant::now();
            for _ in 0..calls {
                curvature(&grid, field, out).unwrap();
            }
            t.elapsed().as_secs_f64() / calls as f64 * 1e3
        };
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let (sphere, none) = pool.install(|| (time(&f, &mut out), time(&empty, &mut out)));
            println!("64x64x128, sphere R = 8h, {threads} thread(s): {sphere:.2} ms per call ({none:.2} ms without an interface)");
        }
        println!("{stats:?}");
    }
}
