//! Geometric VOF advection: one step of the volume fraction `f` in a discretely
//! divergence-free face velocity field, by the conservative direction-split PLIC scheme of
//! Weymouth & Yue (2010, "Conservative volume-of-fluid method for free-surface simulations on
//! Cartesian-grids", J. Comput. Phys. 229, 2853–2865), in 2D and 3D.
//!
//! # The split update
//!
//! `f` [-] is the volume fraction of the phase in each cell ([`super::grid`] layout), `u_a`
//! [m/s] the velocity on the low face of each cell along axis `a`, `dt` [s] the step, `h` [m]
//! the cell edge. The step is one sweep per axis, in an order that cycles with the step number
//! (2D: `x, y` then `y, x`; 3D: `x y z`, `y z x`, `z x y`), so that no axis is always first.
//! With the cell-centred indicator of the fraction at the start of the step,
//!
//! ```text
//! c_i = 1 if f^n_i > 1/2, else 0            (fixed for all sweeps of the step),
//! ```
//!
//! the sweep along axis `a` is
//!
//! ```text
//! f^{(s+1)}_i = f^{(s)}_i + Phi_a(i) - Phi_a(i + e_a) + c_i (dt / h) [u_a(i + e_a) - u_a(i)],
//! ```
//!
//! `Phi_a(i)` the phase volume crossing the low face of cell `i` in `+e_a` during `dt`, in
//! units of the cell volume (`Phi = F dt / h` with `F` the flux per face area and time). Each
//! sweep alone is not divergence-free, which is what the last term corrects: summed over the
//! sweeps of a step it is `c_i dt (div u)_i = 0`, so the total phase volume changes only by the
//! telescoping face fluxes, that is not at all (periodic axes, or walls with zero normal
//! velocity). WY show that with `|u| dt / h <= 1/2` on every face each sweep keeps
//! `0 <= f <= 1`: a cell with `c_i = 0` gains at most what flows in, loses at most what it holds,
//! and a cell with `c_i = 1` does the same for its empty part `1 - f`. So the step refuses a
//! Courant number above 1/2 and clips only round-off, whose total is reported
//! ([`VofStats::clipped`]).
//!
//! # The geometric flux
//!
//! The donor of a face is the upwind cell (the low neighbour for `u > 0`, the cell itself for
//! `u < 0`). A donor with `f = 0` gives nothing and one with `f = 1` gives the whole slab,
//! `w = |u| dt / h`. A mixed donor is reconstructed from the current `f` (after the earlier
//! sweeps of the step): the normal `m` is Youngs' ([`plic::youngs_normal`],
//! [`plic::youngs_normal_2d`]) of the 3x3(x3) block around the donor, taken with
//! [`Grid::clamped`] (zero-gradient mirror) at walls; the plane constant is
//! `alpha = `[`plic::alpha`]`(m, f)`; the flux is the part of the phase `m . x <= alpha` inside
//! the slab of the donor next to the face, in cell units
//!
//! ```text
//! u > 0:  Phi = + |{x in [0,1]^d : 1 - w <= x_a <= 1, m . x <= alpha}|
//! u < 0:  Phi = - |{x in [0,1]^d : 0 <= x_a <= w,     m . x <= alpha}|
//! ```
//!
//! ([`plic::volume_in_box`]). Where Youngs' gradient vanishes (a mixed cell in a uniform
//! block: no direction to take) the donor gives its mean, `Phi = f w`.
//!
//! # Cost and reproducibility
//!
//! Per sweep one pass computes every face flux (PLIC only for mixed donors: the other faces
//! cost a comparison and a product) and a second pass updates the cells. Both run on rayon
//! over blocks of whole grid rows whose size depends only on the grid; every value is written
//! by one task with fixed arithmetic, and the sums (clipped amount, volumes) are compensated
//! per block and then over the blocks in block order, so the bits do not depend on the number
//! of threads.
//!
//! # Round-off
//!
//! A sweep's terms are at most 1 in size, so its result carries an absolute rounding error of
//! about `2^-52`; a result within [`f64::EPSILON`] of 0 or 1 (and any result outside `[0, 1]`)
//! is set to 0 or 1 and the amount is added to [`VofStats::clipped`]. Flushing the last bits
//! also stops PLIC round-off specks (fractions down to subnormal numbers, measured in the
//! single-vortex test without it: 9514 cells below 1e-12 at 128^2) from spreading and making
//! every cell a mixed one.
//!
//! # Verification (tests below, release build)
//!
//! Velocities are the discrete curl of a stream function at the cell corners (2D) or of a
//! vector potential on the edges (3D): scaled divergence 1e-17 to 1e-16. Initial fractions
//! from the column rule (relative volume error 3e-6 in 2D, 7e-6 in 3D). `V` volume, `E =
//! sum |f(T) - f(0)| h^d`:
//!
//! - diagonal translation over one period, Courant number 0.4: 2D 64^2, R = 0.2:
//!   `|dV|/V = 0`, clipped 1.6e-13, `E = 1.54e-3`; 3D 32^3, R = 0.25: `|dV|/V = 0`, clipped
//!   4.9e-13, `E = 1.79e-3`;
//! - single vortex, T = 8, Courant number 0.4: `E = 6.49e-2, 1.16e-2, 2.29e-3` on 32^2, 64^2,
//!   128^2 (orders 2.48, 2.35), `|dV|/V <= 3.9e-16`, clipped at most 7.5e-11 cell volumes;
//! - LeVeque's 3D deformation, T = 3, Courant number 0.4: `E = 7.83e-3` (32^3), `2.94e-3`
//!   (64^3, order 1.41), `|dV|/V <= 1.2e-16`, clipped 3.2e-12 and 8.8e-11 cell volumes.

use super::grid::Grid;
use crate::flow::plic;
use crate::{compensated_sum, SchemeError};
use rayon::prelude::*;

/// The largest Courant number `|u| dt / h` on any face for which the split scheme is bounded.
pub const MAX_CFL: f64 = 0.5;

/// The rounding error of a sweep update, whose terms are at most 1 in size: a result within it
/// of 0 or 1 is set to 0 or 1 (module docs, "Round-off").
const ROUND_OFF: f64 = f64::EPSILON;

/// Cells per parallel block (rounded to whole rows of `n[0]` cells).
const BLOCK_CELLS: usize = 4096;

/// The face fluxes of one sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Sweep {
    /// The axis swept.
    pub axis: usize,
    /// `flux[c]`: phase volume crossing the low face of cell `c` along `axis` in the `+`
    /// direction during the sweep, in units of the cell volume; the sweep's update is
    /// `f[c] += (flux[c] - flux[c + e_a]) + c_i (dt / h) (u_a[c + e_a] - u_a[c])` (flux and
    /// velocity of the high wall face zero), then the clipping of round-off (module docs).
    pub flux: Vec<f64>,
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VofStats {
    /// Largest Courant number `|u| dt / h` over the faces of the moving axes.
    pub max_cfl: f64,
    /// Total `|f - clip(f)|` of the round-off clipping (module docs) over all sweeps, in cell
    /// volumes.
    pub clipped: f64,
    /// `(V^{n+1} - V^n) / V^n` of [`total_volume`] (the absolute change if `V^n = 0`).
    pub volume_change: f64,
}

/// The order of the axes swept in step `step`: 2D `[0, 1]`, `[1, 0]`, alternating; 3D
/// `[0, 1, 2]`, `[1, 2, 0]`, `[2, 0, 1]`, cycling.
pub fn sweep_order(dims: usize, step: usize) -> &'static [usize] {
    const TWO: [[usize; 2]; 2] = [[0, 1], [1, 0]];
    const THREE: [[usize; 3]; 3] = [[0, 1, 2], [1, 2, 0], [2, 0, 1]];
    if dims == 2 {
        &TWO[step % 2]
    } else {
        &THREE[step % 3]
    }
}

/// Phase volume `sum_c f_c` times the cell volume [m^3] (2D: [m^2] times one metre),
/// compensated per block of cells and over the blocks (reproducible, accurate to ~1 ulp).
pub fn total_volume(grid: &Grid, f: &[f64]) -> f64 {
    let parts: Vec<f64> = f.par_chunks(BLOCK_CELLS).map(|b| compensated_sum(b.iter().copied())).collect();
    compensated_sum(parts.into_iter()) * grid.cell_volume()
}

/// Rows of `n[0]` cells per parallel block.
fn rows_per_block(grid: &Grid) -> usize {
    (BLOCK_CELLS / grid.n[0]).max(1)
}

/// Largest `|v|` and the first index where `ok` fails, in parallel over fixed blocks (max and
/// min are exact, so the result does not depend on the scheduling).
fn scan(v: &[f64], ok: impl Fn(f64) -> bool + Sync) -> (f64, Option<usize>) {
    v.par_chunks(BLOCK_CELLS)
        .enumerate()
        .map(|(b, chunk)| {
            let mut big = 0.0f64;
            for (i, x) in chunk.iter().enumerate() {
                if !ok(*x) {
                    return (big, Some(b * BLOCK_CELLS + i));
                }
                big = big.max(x.abs());
            }
            (big, None)
        })
        .reduce(
            || (0.0, None),
            |a, b| {
                let bad = match (a.1, b.1) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    (x, y) => x.or(y),
                };
                (a.0.max(b.0), bad)
            },
        )
}

/// Checks the inputs and returns the largest Courant number.
fn validate(grid: &Grid, f: &[f64], u: &[Vec<f64>; 3], dt: f64) -> Result<f64, SchemeError> {
    let len = grid.len();
    if f.len() != len {
        return Err(SchemeError::Setup(format!("vof: f has {} values, the grid {len} cells", f.len())));
    }
    for (a, ua) in u.iter().enumerate() {
        if ua.len() != len {
            return Err(SchemeError::Setup(format!("vof: u[{a}] has {} values, the grid {len} cells", ua.len())));
        }
    }
    if !(dt.is_finite() && dt >= 0.0) {
        return Err(SchemeError::Setup(format!("vof: time step must be finite and non-negative, got {dt}")));
    }
    if let (_, Some(c)) = scan(f, |x| (0.0..=1.0).contains(&x)) {
        return Err(SchemeError::Setup(format!("vof: f[{c}] = {} is not in [0, 1]", f[c])));
    }
    let dims = grid.dims();
    let mut max_cfl = 0.0f64;
    for (a, ua) in u.iter().enumerate() {
        let (big, bad) = scan(ua, f64::is_finite);
        if let Some(c) = bad {
            return Err(SchemeError::Setup(format!("vof: u[{a}][{c}] = {} is not finite", ua[c])));
        }
        if a >= dims {
            if big != 0.0 {
                return Err(SchemeError::Setup(format!("vof: a 2D grid needs u[2] = 0, got |u[2]| up to {big}")));
            }
            continue;
        }
        if grid.bc[a].is_wall() {
            let s = grid.stride(a);
            let layer = s * grid.n[a];
            let wall = (0..len / layer).flat_map(|o| o * layer..o * layer + s).find(|&c| ua[c] != 0.0);
            if let Some(c) = wall {
                return Err(SchemeError::Setup(format!("vof: wall face u[{a}][{c}] = {} must be zero", ua[c])));
            }
        }
        max_cfl = max_cfl.max(big * dt / grid.h);
    }
    if max_cfl > MAX_CFL {
        return Err(SchemeError::Setup(format!(
            "vof: largest Courant number |u| dt / h = {max_cfl} exceeds {MAX_CFL} (the bound of the split scheme)"
        )));
    }
    Ok(max_cfl)
}

/// Phase volume in the slab of width `w` (cell units) of the mixed donor cell `d` next to its
/// high (`high`) or low face along `axis`, from its PLIC interface (module docs).
fn plic_flux(grid: &Grid, f: &[f64], d: [usize; 3], axis: usize, w: f64, high: bool) -> f64 {
    let fd = f[grid.idx(d[0], d[1], d[2])];
    let (lo_a, hi_a) = if high { (1.0 - w, 1.0) } else { (0.0, w) };
    if grid.dims() == 2 {
        // the clamped coordinates -1, 0, +1 along x and y, then the flat index of each block cell
        let near: [[usize; 3]; 2] = [0, 1].map(|a| [-1, 0, 1].map(|o| grid.clamped(d, a, o)[a]));
        let mut block = [[0.0; 3]; 3];
        for (i, row) in block.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = f[grid.idx(near[0][i], near[1][j], d[2])];
            }
        }
        let m = plic::youngs_normal_2d(&block);
        if m == [0.0; 2] {
            return fd * w;
        }
        let (mut lo, mut hi) = ([0.0; 2], [1.0; 2]);
        lo[axis] = lo_a;
        hi[axis] = hi_a;
        plic::volume_in_box_2d(m, plic::alpha_2d(m, fd), lo, hi)
    } else {
        let m = plic::youngs_normal(&grid.block(f, d));
        if m == [0.0; 3] {
            return fd * w;
        }
        let (mut lo, mut hi) = ([0.0; 3], [1.0; 3]);
        lo[axis] = lo_a;
        hi[axis] = hi_a;
        plic::volume_in_box(m, plic::alpha(m, fd), lo, hi)
    }
}

/// The fluxes `Phi_a` of every low face along `axis` (module docs) into `flux`.
fn face_fluxes(grid: &Grid, f: &[f64], ua: &[f64], axis: usize, dt_h: f64, flux: &mut [f64]) {
    let [n0, n1, _] = grid.n;
    let (s, m) = (grid.stride(axis), grid.n[axis]);
    let rows = rows_per_block(grid);
    flux.par_chunks_mut(rows * n0).enumerate().for_each(|(b, block)| {
        for (r, out) in block.chunks_mut(n0).enumerate() {
            let row = b * rows + r;
            let (j, k) = (row % n1, row / n1);
            for (i, phi) in out.iter_mut().enumerate() {
                let c = row * n0 + i;
                let v = ua[c];
                if v == 0.0 {
                    *phi = 0.0;
                    continue;
                }
                let w = v.abs() * dt_h;
                let mut d = [i, j, k];
                let donor = if v > 0.0 {
                    // the low neighbour; a wall face has v = 0, so this axis wraps here
                    if d[axis] > 0 {
                        d[axis] -= 1;
                        c - s
                    } else {
                        d[axis] = m - 1;
                        c + (m - 1) * s
                    }
                } else {
                    c
                };
                let fd = f[donor];
                let vol = if fd <= 0.0 {
                    0.0
                } else if fd >= 1.0 {
                    w
                } else {
                    plic_flux(grid, f, d, axis, w, v > 0.0)
                };
                *phi = if v > 0.0 { vol } else { -vol };
            }
        }
    });
}

/// The sweep update along `axis` (module docs) in place, clipping to `[0, 1]`; returns the
/// clipped total in cell volumes.
fn update(grid: &Grid, f: &mut [f64], ua: &[f64], flux: &[f64], full: &[bool], axis: usize, dt_h: f64) -> f64 {
    let [n0, n1, _] = grid.n;
    let (s, m) = (grid.stride(axis), grid.n[axis]);
    let periodic = !grid.bc[axis].is_wall();
    let rows = rows_per_block(grid);
    let parts: Vec<f64> = f
        .par_chunks_mut(rows * n0)
        .enumerate()
        .map(|(b, block)| {
            let mut clips = Vec::with_capacity(8);
            for (r, out) in block.chunks_mut(n0).enumerate() {
                let row = b * rows + r;
                let coords = [0, row % n1, row / n1];
                for (i, x) in out.iter_mut().enumerate() {
                    let c = row * n0 + i;
                    let pos = if axis == 0 { i } else { coords[axis] };
                    let hi = if pos + 1 < m {
                        Some(c + s)
                    } else if periodic {
                        Some(c - (m - 1) * s)
                    } else {
                        None
                    };
                    let (phi_hi, u_hi) = hi.map_or((0.0, 0.0), |h| (flux[h], ua[h]));
                    let mut g = *x + (flux[c] - phi_hi);
                    if full[c] {
                        g += dt_h * (u_hi - ua[c]);
                    }
                    if g < ROUND_OFF {
                        clips.push(g.abs());
                        g = 0.0;
                    } else if g > 1.0 - ROUND_OFF {
                        clips.push((g - 1.0).abs());
                        g = 1.0;
                    }
                    *x = g;
                }
            }
            compensated_sum(clips.into_iter())
        })
        .collect();
    compensated_sum(parts.into_iter())
}

/// The cell-centred indicator `c_i = f_i > 1/2` of the fraction at the start of a step (module
/// docs), fixed for all its sweeps.
pub fn indicator(f: &[f64]) -> Vec<bool> {
    f.par_iter().map(|&x| x > 0.5).collect()
}

/// Applies one recorded sweep to `f` as [`advect`] did: the same update, bit for bit, given the
/// fractions before the sweep, the step's [`indicator`] `full`, the face velocities `ua` of the
/// sweep's axis [m/s] and `dt / h` [s/m]; returns the round-off clipped. For a scheme
/// that moves with the interface and needs the fractions between the sweeps.
pub fn replay(grid: &Grid, f: &mut [f64], ua: &[f64], sweep: &Sweep, full: &[bool], dt_h: f64) -> f64 {
    update(grid, f, ua, &sweep.flux, full, sweep.axis, dt_h)
}

/// Advances `f` by one step `dt` [s] in the face velocities `u` [m/s] ([`super::grid`]
/// layout, discretely divergence-free, zero on wall faces; `u[2] = 0` on a 2D grid), sweeping
/// in the order [`sweep_order`]`(grid.dims(), step)` (module docs). With `sweeps`, every
/// sweep's face fluxes are appended to it in the order swept.
///
/// Refuses (`SchemeError::Setup`) wrong lengths, non-finite values, `f` outside `[0, 1]`, a
/// negative `dt`, a non-zero wall face, and a step whose largest Courant number `|u| dt / h`
/// exceeds [`MAX_CFL`]; `f` is then unchanged.
pub fn advect(
    grid: &Grid,
    f: &mut [f64],
    u: &[Vec<f64>; 3],
    dt: f64,
    step: usize,
    mut sweeps: Option<&mut Vec<Sweep>>,
) -> Result<VofStats, SchemeError> {
    let max_cfl = validate(grid, f, u, dt)?;
    let dt_h = dt / grid.h;
    let before = total_volume(grid, f);
    let full = indicator(f);
    let mut flux = vec![0.0; grid.len()];
    let mut clipped = Vec::with_capacity(3);
    for &axis in sweep_order(grid.dims(), step) {
        face_fluxes(grid, f, &u[axis], axis, dt_h, &mut flux);
        clipped.push(update(grid, f, &u[axis], &flux, &full, axis, dt_h));
        if let Some(list) = sweeps.as_deref_mut() {
            list.push(Sweep { axis, flux: flux.clone() });
        }
    }
    let after = total_volume(grid, f);
    let change = after - before;
    Ok(VofStats {
        max_cfl,
        clipped: compensated_sum(clipped.into_iter()),
        volume_change: if before > 0.0 { change / before } else { change },
    })
}

#[cfg(test)]
mod tests;
