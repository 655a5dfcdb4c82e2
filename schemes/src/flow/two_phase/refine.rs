//! Refinement of a two-phase state by 2 in every moving axis (grid sequencing): a run that
//! needs a long start-up (a bubble reaching its terminal speed) spends it on the coarse grid
//! and carries on from the refined state on the fine one.
//!
//! # What is carried over
//!
//! - **Volume fraction.** A cut coarse cell's interface is its PLIC plane `m . x = alpha`
//!   (Youngs' normal of the 3x3(x3) block, the VOF's own; [`crate::flow::plic`]). Each child
//!   takes the part of the phase inside it, `plic::volume_in_box` over the child's box, so the
//!   children's fractions average to the parent's (to round-off) and lie in `[0, 1]`. Full
//!   and empty cells give full and empty children.
//! - **Face velocities.** A fine face lying on a coarse face takes that face's velocity; a fine
//!   face inside a coarse cell (its mid-plane normal to the axis) takes the mean of the coarse
//!   cell's two faces along the axis. Each fine cell's divergence is then its parent's,
//!   `(D u)_fine = sum_a (u_a^hi - u_a^lo) / (2 h_fine) = (D u)_coarse`, so a projected coarse
//!   field is projected on the fine grid; wall faces stay zero. The tangential profile inside a
//!   coarse cell is piecewise constant; viscosity smooths it within a few fine steps.
//! - **Pressure.** Each child takes its parent's value: it is only the projection's first
//!   guess.
//!
//! A 2D grid (`n[2] = 1`) is refined in x and y only.

use super::grid::Grid;
use crate::flow::plic;
use crate::SchemeError;

/// The grid with every moving axis's cell count doubled and the cell edge halved.
pub fn refined_grid(g: &Grid) -> Result<Grid, SchemeError> {
    let mut n = g.n;
    for a in 0..g.dims() {
        n[a] *= 2;
    }
    Grid::new(n, 0.5 * g.h, g.bc)
}

/// The coarse cell of fine cell `c` (module docs).
fn parent(fine: &Grid, coarse: &Grid, c: usize) -> [usize; 3] {
    let mut p = fine.cell(c);
    for a in 0..coarse.dims() {
        p[a] /= 2;
    }
    p
}

/// The volume fractions on [`refined_grid`]`(g)` (module docs).
pub fn refine_fraction(g: &Grid, f: &[f64]) -> Result<Vec<f64>, SchemeError> {
    if f.len() != g.len() {
        return Err(SchemeError::Setup(format!("refine: {} volume fractions for {} cells", f.len(), g.len())));
    }
    let fine = refined_grid(g)?;
    let dims = g.dims();
    let mut out = vec![0.0; fine.len()];
    for (c, o) in out.iter_mut().enumerate() {
        let pc = parent(&fine, g, c);
        let fp = f[g.idx_of(pc)];
        if fp <= 0.0 || fp >= 1.0 {
            *o = fp.clamp(0.0, 1.0);
            continue;
        }
        let fc = fine.cell(c);
        // the child's box in the parent's unit cell
        let lo: [f64; 3] = [0, 1, 2].map(|a| if a < dims { 0.5 * (fc[a] % 2) as f64 } else { 0.0 });
        let hi: [f64; 3] = [0, 1, 2].map(|a| if a < dims { lo[a] + 0.5 } else { 1.0 });
        let v = if dims == 2 {
            let b3 = g.block(f, pc);
            let b2: [[f64; 3]; 3] = [0, 1, 2].map(|i| [0, 1, 2].map(|j| b3[i][j][1]));
            let m = plic::youngs_normal_2d(&b2);
            plic::volume_in_box_2d(m, plic::alpha_2d(m, fp), [lo[0], lo[1]], [hi[0], hi[1]])
        } else {
            let m = plic::youngs_normal(&g.block(f, pc));
            plic::volume_in_box(m, plic::alpha(m, fp), lo, hi)
        };
        let child_volume = if dims == 2 { 0.25 } else { 0.125 };
        *o = (v / child_volume).clamp(0.0, 1.0);
    }
    Ok(out)
}

/// The face velocities on [`refined_grid`]`(g)` (module docs), grid layout.
pub fn refine_velocity(g: &Grid, u: &[Vec<f64>; 3]) -> Result<[Vec<f64>; 3], SchemeError> {
    if u.iter().any(|x| x.len() != g.len()) {
        return Err(SchemeError::Setup(format!("refine: the face velocities need {} values per axis", g.len())));
    }
    let fine = refined_grid(g)?;
    let mut out = [vec![0.0; fine.len()], vec![0.0; fine.len()], vec![0.0; fine.len()]];
    for a in 0..g.dims() {
        for (c, o) in out[a].iter_mut().enumerate() {
            let pc = parent(&fine, g, c);
            let p = g.idx_of(pc);
            *o = if fine.cell(c)[a] % 2 == 0 {
                u[a][p]
            } else {
                let hi = g.neighbour(p, a, 1).map_or(0.0, |r| u[a][r]);
                0.5 * (u[a][p] + hi)
            };
        }
    }
    Ok(out)
}

/// A cell-centred field on [`refined_grid`]`(g)`: each child its parent's value.
pub fn inject(g: &Grid, v: &[f64]) -> Result<Vec<f64>, SchemeError> {
    if v.len() != g.len() {
        return Err(SchemeError::Setup(format!("refine: {} values for {} cells", v.len(), g.len())));
    }
    let fine = refined_grid(g)?;
    Ok((0..fine.len()).map(|c| v[g.idx_of(parent(&fine, g, c))]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::two_phase::diagnostics::volume;
    use crate::flow::two_phase::shapes::ball_fraction;
    use crate::flow::two_phase::solver::divergence;
    use crate::flow::two_phase::Boundary;

    /// A divergence-free field: the discrete curl of a streamfunction on the cell corners
    /// (2D) or of a vector potential on the edges (3D), built on the grid itself.
    fn solenoidal(g: &Grid) -> [Vec<f64>; 3] {
        let h = g.h;
        let n = g.len();
        let l = g.extent();
        let tau = std::f64::consts::TAU;
        // potential psi_b on the edge (corner in 2D) at the low corner of cell c, normal to axis b
        let psi = |b: usize, c: usize| {
            let x = g.cell(c).map(|i| i as f64 * h);
            let s = |a: usize| (tau * x[a] / l[a].max(h)).sin();
            let co = |a: usize| (tau * x[a] / l[a].max(h)).cos();
            match b {
                0 => s(1) * co(2) + 0.3 * s(2),
                1 => co(0) * s(2) + 0.2 * co(2) * s(0),
                _ => s(0) * s(1) + 0.5 * co(0) * co(1),
            }
        };
        let mut u = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        let dims = g.dims();
        for c in 0..n {
            for a in 0..dims {
                // u_a = sum over the other axes b of +-(psi_k(c + e_b) - psi_k(c)) / h, k the third
                let mut v = 0.0;
                for b in 0..3 {
                    if b == a || (dims == 2 && b == 2) {
                        continue;
                    }
                    let k = 3 - a - b;
                    if dims == 2 && k != 2 {
                        continue;
                    }
                    let sign = if (a + 1) % 3 == b { 1.0 } else { -1.0 };
                    let r = g.neighbour(c, b, 1).expect("periodic test grids");
                    v += sign * (psi(k, r) - psi(k, c)) / h;
                }
                u[a][c] = v;
            }
        }
        u
    }

    fn max_div(g: &Grid, u: &[Vec<f64>; 3]) -> f64 {
        (0..g.len()).map(|c| divergence(g, u, c).abs()).fold(0.0, f64::max)
    }

    /// Refinement keeps the fluid's volume to round-off, every fraction in [0, 1], and makes a
    /// ball's fractions close to those of the ball set up on the fine grid directly (the
    /// children's error is the PLIC planes').
    #[test]
    fn refined_ball_keeps_its_volume_and_shape() {
        for (n, dims) in [([16, 16, 16], 3), ([24, 20, 1], 2)] {
            let bc = [Boundary::Periodic, Boundary::FreeSlip, Boundary::Periodic];
            let g = Grid::new(n, 0.1, bc).unwrap();
            let c = [0.83, 0.91, if dims == 3 { 0.77 } else { 0.05 }];
            let f = ball_fraction(&g, c, 0.52, true);
            let ff = refine_fraction(&g, &f).unwrap();
            let fine = refined_grid(&g).unwrap();
            assert_eq!(fine.h, 0.05);
            assert!(ff.iter().all(|v| (0.0..=1.0).contains(v)));
            let (v0, v1) = (volume(&g, &f), volume(&fine, &ff));
            assert!(((v1 - v0) / v0).abs() < 1e-13, "{dims}D: volume {v0} -> {v1}");
            let direct = ball_fraction(&fine, c, 0.52, true);
            let worst = ff.iter().zip(&direct).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            // measured 0.031 (3D) and 0.017 (2D): the planes' error in the children of cut cells
            assert!(worst < 0.05, "{dims}D: largest fraction error against the direct ball {worst}");
            // injection instead of the planes: 0.70 (3D) and 0.58 (2D)
            let injected = inject(&g, &f).unwrap();
            let inj = injected.iter().zip(&direct).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            assert!(inj > 2.0 * worst, "{dims}D: injection {inj} against the planes {worst}");
        }
    }

    /// A divergence-free coarse field stays divergence-free when refined (to round-off), keeps
    /// each coarse face's flux, and wall faces stay zero.
    #[test]
    fn refined_velocity_stays_divergence_free() {
        for n in [[12, 10, 8], [14, 12, 1]] {
            let g = Grid::new(n, 0.2, [Boundary::Periodic; 3]).unwrap();
            let u = solenoidal(&g);
            let scale = u.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(scale > 1.0);
            assert!(max_div(&g, &u) < 1e-12 * scale / g.h, "the test field is not solenoidal");
            let fine = refined_grid(&g).unwrap();
            let uf = refine_velocity(&g, &u).unwrap();
            let d = max_div(&fine, &uf);
            assert!(d < 1e-12 * scale / fine.h, "{n:?}: fine divergence {d}");
            // a fine face on a coarse face carries the coarse face's velocity
            for a in 0..g.dims() {
                for c in 0..g.len() {
                    let mut fc = g.cell(c);
                    for b in 0..g.dims() {
                        fc[b] *= 2;
                    }
                    assert_eq!(uf[a][fine.idx_of(fc)], u[a][c]);
                }
            }
        }
        // walls: the wall faces stay zero, and a field whose divergence is not zero keeps it
        let g = Grid::new([6, 8, 6], 0.1, [Boundary::NoSlip, Boundary::Periodic, Boundary::FreeSlip]).unwrap();
        let mut u = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
        for a in 0..3 {
            for c in 0..g.len() {
                if !g.is_wall_face(g.cell(c), a) {
                    u[a][c] = ((c * 7 + a * 3) % 11) as f64 - 5.0;
                }
            }
        }
        let fine = refined_grid(&g).unwrap();
        let uf = refine_velocity(&g, &u).unwrap();
        for a in 0..3 {
            for c in 0..fine.len() {
                if fine.is_wall_face(fine.cell(c), a) {
                    assert_eq!(uf[a][c], 0.0);
                }
            }
        }
        for c in 0..fine.len() {
            let p = g.idx_of(parent(&fine, &g, c));
            let (df, dc) = (divergence(&fine, &uf, c), divergence(&g, &u, p));
            assert!((df - dc).abs() <= 1e-12 * dc.abs().max(1.0), "cell {c}: {df} against the parent's {dc}");
        }
    }

    #[test]
    fn wrong_sizes_are_refused() {
        let g = Grid::new([4, 4, 4], 0.1, [Boundary::Periodic; 3]).unwrap();
        assert!(refine_fraction(&g, &[0.0; 10]).is_err());
        assert!(inject(&g, &[0.0; 63]).is_err());
        assert!(refine_velocity(&g, &[vec![0.0; 64], vec![0.0; 64], vec![0.0; 3]]).is_err());
    }
}
