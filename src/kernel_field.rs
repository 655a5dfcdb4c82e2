//! A particle scheme's temperature on the mid-plane `y = L_y / 2`, drawn with its own kernel
//! instead of binned into cells (a cell that holds no particle would be a hole in the map).
//!
//! At each cell centre `x` of the plane, over the particles of the phase the case has at `x`:
//!
//! ```text
//! T(x) = sum_j V_j T_j W(|x - x_j|, h_j) / sum_j V_j W(|x - x_j|, h_j),
//! ```
//!
//! the Shepard-normalised interpolation of SPH (Monaghan 1992, Annu. Rev. Astron. Astrophys.
//! 30, 543), `W` the textbook M4 spline (`schemes::kernel`), `V_j` and `h_j` the particle's
//! volume [m^3] and smoothing length [m] as the scheme holds them, distances to the nearest
//! image on a periodic axis. Taking only the point's own phase keeps the jump of T at an
//! interface sharp, as the reference's map has it. NaN where no particle of that phase lies
//! within its support `2 h_j`. The sums run in a fixed order (column by column, the particles of a
//! column in their order), so the map does not depend on the thread count.

use ndarray::Array2;
use schemes::kernel::ThermalKernel;
use schemes::mesh::{Boundary, Mesh};
use schemes::{Field, Transport};

/// The map `[nx, nz]` [K], or `None` for a scheme without kernel support (a mesh scheme).
pub fn mid_plane(scheme: &dyn Transport, mesh: &Mesh, phase_of: &Field<usize>) -> Option<Array2<f64>> {
    let (volume, h) = scheme.kernel_support()?;
    let s = scheme.samples();
    let y0 = 0.5 * mesh.len[1];
    let gap = |a: usize, d: f64| -> f64 {
        let l = mesh.len[a];
        match mesh.bc[a] {
            Boundary::Periodic => d - l * (d / l).round(),
            Boundary::Wall => d,
        }
    };
    // the particles whose support reaches the plane, by the (x, z) column they sit in
    let (nx, nz) = (mesh.n[0], mesh.n[2]);
    let mut columns: Vec<Vec<usize>> = vec![Vec::new(); nx * nz];
    let mut h_max: f64 = 0.0;
    for (j, &hj) in h.iter().enumerate() {
        if gap(1, s.y[j] - y0).abs() < ThermalKernel::support(hj) {
            let c = mesh.cell_of([s.x[j], s.y[j], s.z[j]]);
            columns[c[0] * nz + c[2]].push(j);
            h_max = h_max.max(hj);
        }
    }
    let reach = [0, 2].map(|a| (ThermalKernel::support(h_max) / mesh.dx(a)).ceil() as isize);
    let column = |a: usize, i: isize| -> Option<usize> {
        let n = mesh.n[a] as isize;
        match mesh.bc[a] {
            Boundary::Periodic => Some(i.rem_euclid(n) as usize),
            Boundary::Wall => (0..n).contains(&i).then_some(i as usize),
        }
    };
    let w = ThermalKernel::TEXTBOOK;
    Some(Array2::from_shape_fn((nx, nz), |(i, k)| {
        let c = mesh.cell_centre(i, 0, k);
        let p = [c[0], y0, c[2]];
        let phase = phase_of(p) as u8;
        let (mut num, mut den) = (0.0, 0.0);
        let mut seen = Vec::new();
        for di in -reach[0]..=reach[0] {
            for dk in -reach[1]..=reach[1] {
                let (Some(ci), Some(ck)) = (column(0, i as isize + di), column(2, k as isize + dk)) else {
                    continue;
                };
                // a short periodic axis can bring one column round twice
                if seen.contains(&(ci, ck)) {
                    continue;
                }
                seen.push((ci, ck));
                for &j in &columns[ci * nz + ck] {
                    if s.phase[j] != phase {
                        continue;
                    }
                    let d = [gap(0, p[0] - s.x[j]), gap(1, p[1] - s.y[j]), gap(2, p[2] - s.z[j])];
                    let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                    let wv = volume[j] * w.w(r, h[j]);
                    num += wv * s.t[j];
                    den += wv;
                }
            }
        }
        if den > 0.0 {
            num / den
        } else {
            f64::NAN
        }
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the start of the Hill sphere each phase is uniform (500 K inside, 300 K outside): the
    /// map must give each cell centre its own phase's value, with no hole and no blend at the
    /// interface; a mesh scheme has no kernel map.
    #[test]
    fn a_phase_wise_uniform_field_is_drawn_uniform_without_holes() {
        let case = crate::case::load("hill_sphere").unwrap();
        let problem = case.kind.problem(12, case.n_pc).unwrap();
        let params = schemes::Params::new();
        let scheme = schemes::build("elpmp", &problem, &params).unwrap();
        let map = mid_plane(scheme.as_ref(), &problem.mesh, &problem.phase).unwrap();
        let mut phases = [0usize; 2];
        for ((i, k), &t) in map.indexed_iter() {
            let c = problem.mesh.cell_centre(i, 0, k);
            let p = [c[0], 0.5 * problem.mesh.len[1], c[2]];
            let want = (problem.initial_t)(p);
            assert!((t - want).abs() < 1e-9, "cell ({i}, {k}): {t} K, its phase holds {want} K");
            phases[(problem.phase)(p)] += 1;
        }
        assert!(phases[0] > 4 && phases[1] > 4, "{phases:?}");
        let fv = schemes::build("bquick", &problem, &params).unwrap();
        assert!(mid_plane(fv.as_ref(), &problem.mesh, &problem.phase).is_none());
    }
}
