//! Curvature of a smoothed colour function, `kappa = -div(grad C / |grad C|)` [1/m], by the
//! continuum-surface-force discretisation of Brackbill, Kothe & Zemach (1992, "A continuum
//! method for modeling surface tension", J. Comput. Phys. 100, 335–354, Sec. 3): the gradient
//! at every cell vertex from the `2^d` cells around it, the unit normal there, and its
//! divergence at the cell centre from the cell's `2^d` vertices. It serves the particle phase
//! ([`super::particle_phase`]), whose colour function spreads the interface over the kernel's
//! support (a few cells), where the height functions of [`super::curvature`], which need a
//! sharp fraction, do not apply. `kappa` is positive where fluid 1 (`C = 1`) is convex, as
//! [`super::curvature`]'s.
//!
//! In 2D, with `C` at cell centres and `v = (i - 1/2, j - 1/2)` the low vertex of cell `(i, j)`,
//!
//! ```text
//! (d_x C)_v = (C_{i,j} + C_{i,j-1} - C_{i-1,j} - C_{i-1,j-1}) / (2h),   n_v = grad C / |grad C|,
//! kappa_{i,j} = -[ (n_x)_{i+1/2,*} - (n_x)_{i-1/2,*} + (n_y)_{*,j+1/2} - (n_y)_{*,j-1/2} ] / h
//! ```
//!
//! each `(.)_{i+1/2,*}` the mean over the two vertices of that side (four in 3D, with the
//! gradient's `1/(4h)` over eight cells). Walls mirror `C` (zero normal gradient), periodic
//! axes wrap. A vertex where `|grad C| h < 1e-12` has no normal (zero); a cell is defined where
//! any of its vertices has one. For a smooth `C` the result is second order in `h` (tested
//! below).

use super::curvature::CurvatureField;
use super::grid::Grid;
use rayon::prelude::*;

/// `|grad C| h` below which a vertex has no normal.
const NO_NORMAL: f64 = 1e-12;

/// The curvature of the colour `c` on `grid` into `out` (module docs).
pub fn colour_curvature(grid: &Grid, c: &[f64], out: &mut CurvatureField) {
    let d = grid.dims();
    let corners = 1usize << d;
    let h = grid.h;
    let res: Vec<(f64, bool)> = (0..grid.len())
        .into_par_iter()
        .map(|ci| {
            let cell = grid.cell(ci);
            let mut div = 0.0;
            let mut defined = false;
            for v in 0..corners {
                // vertex at offsets s_a in {0, 1}: the corner (cell + s - 1/2)
                let s: [isize; 3] = std::array::from_fn(|a| if a < d { ((v >> a) & 1) as isize } else { 0 });
                let n = vertex_normal(grid, c, cell, s);
                if n != [0.0; 3] {
                    defined = true;
                }
                for a in 0..d {
                    let sign = if s[a] == 1 { 1.0 } else { -1.0 };
                    div += sign * n[a];
                }
            }
            // each side's mean over its 2^(d-1) vertices, over h
            let kappa = -div / (corners as f64 / 2.0) / h;
            (kappa, defined)
        })
        .collect();
    for (i, (k, def)) in res.into_iter().enumerate() {
        out.kappa[i] = k;
        out.defined[i] = def;
    }
}

/// The unit normal `grad C / |grad C|` at the vertex `cell + s - 1/2` (`s_a` in `{0, 1}`).
fn vertex_normal(grid: &Grid, c: &[f64], cell: [usize; 3], s: [isize; 3]) -> [f64; 3] {
    let d = grid.dims();
    let cells = 1usize << d;
    let mut g = [0.0; 3];
    for m in 0..cells {
        // the cells around the vertex: offsets s_a - 1 + b_a, b_a in {0, 1}
        let mut at = cell;
        let mut b = [0usize; 3];
        for a in 0..d {
            b[a] = (m >> a) & 1;
            at = grid.clamped(at, a, s[a] - 1 + b[a] as isize);
        }
        let v = c[grid.idx_of(at)];
        for a in 0..d {
            g[a] += if b[a] == 1 { v } else { -v };
        }
    }
    let scale = 1.0 / ((cells / 2) as f64 * grid.h);
    let g = g.map(|x| x * scale);
    let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm * grid.h < NO_NORMAL {
        [0.0; 3]
    } else {
        g.map(|x| x / norm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::two_phase::grid::Boundary;

    /// On `C = (1 - tanh((r - R) / w)) / 2`, a disc (2D) or ball (3D) smoothed over a fixed
    /// width, the curvature at the cells of the band `0.05 < C < 0.95` is `(d - 1) / r`; the
    /// largest relative error over the band falls as `h^2` (ratio per halving above 3.5 once
    /// the width is resolved), to about 1 % (2D) and 4 % (3D) at 4 (2D: 5) cells across `w`.
    #[test]
    fn curvature_of_a_smoothed_disc_converges_at_second_order() {
        for d in [2usize, 3] {
            let (big_r, w) = (0.25, 0.04);
            let mut errs = Vec::new();
            let sizes: &[usize] = if d == 2 { &[32, 64, 128] } else { &[16, 32, 64] };
            for &n in sizes {
                let nz = if d == 2 { 1 } else { n };
                let g = Grid::new([n, n, nz], 1.0 / n as f64, [Boundary::Periodic; 3]).unwrap();
                let centre = [0.51, 0.48, 0.5];
                let r_of = |c: usize| {
                    let x = g.centre(g.cell(c));
                    (0..d).map(|a| (x[a] - centre[a]).powi(2)).sum::<f64>().sqrt()
                };
                let col: Vec<f64> = (0..g.len()).map(|c| 0.5 * (1.0 - ((r_of(c) - big_r) / w).tanh())).collect();
                let mut k = CurvatureField::new(&g);
                colour_curvature(&g, &col, &mut k);
                let mut err = 0.0f64;
                for c in 0..g.len() {
                    if col[c] > 0.05 && col[c] < 0.95 {
                        assert!(k.defined[c]);
                        let exact = (d - 1) as f64 / r_of(c);
                        err = err.max((k.kappa[c] - exact).abs() / exact);
                    }
                }
                errs.push(err);
            }
            // measured: 2D 0.158, 0.0444, 0.0114; 3D 0.286, 0.155, 0.0416 (the 3D 16^3 grid
            // puts 1.3 cells across the width w: not yet asymptotic)
            let ratios: Vec<f64> = errs.windows(2).map(|p| p[0] / p[1]).collect();
            let asymptotic = if d == 2 { &ratios[..] } else { &ratios[1..] };
            assert!(asymptotic.iter().all(|r| *r > 3.5), "{d}D: errors {errs:?}");
            let bound = if d == 2 { 1.5e-2 } else { 5e-2 };
            assert!(errs[2] < bound, "{d}D: errors {errs:?}");
        }
    }

    /// A uniform colour has no normal anywhere: nothing defined, zero curvature.
    #[test]
    fn a_uniform_colour_has_no_interface() {
        let g = Grid::new([8, 8, 1], 0.1, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
        let mut k = CurvatureField::new(&g);
        colour_curvature(&g, &vec![1.0; g.len()], &mut k);
        assert!(k.defined.iter().all(|d| !d) && k.kappa.iter().all(|&v| v == 0.0));
    }
}
