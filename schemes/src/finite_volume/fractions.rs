//! Cell properties from the phase fractions inside each cell (`interface = "fractions"`), so
//! that a finite volume knows as much of an interface as a particle scheme does, instead of the
//! staircase of the phase at each cell centre.
//!
//! Each cell is sampled at `S^3` points, the centres of an `S x S x S` subdivision (`S` =
//! [`SUBSAMPLES`]). With `f_p` the fraction of the samples in phase `p`:
//!
//! ```text
//! (rho c)_c = sum_p f_p rho_p c_p                   exact heat capacity of the cell
//! k_c       = 1 / sum_p (f_p / k_p)                 the phases in series (harmonic mean)
//! T_c(0)    = sum_s (rho c)_s T(x_s) / sum_s (rho c)_s     the cell's heat content over its capacity
//! ```
//!
//! and the face conductivity stays the harmonic mean of the two cells' `k_c` (the two half
//! cells in series). The series mix is exact for an interface parallel to the face and
//! underestimates the conductance of one crossing it (where the arithmetic mean is exact); on a
//! curved interface neither is. On the cylinder (BQUICK, Nx = 32/64/128, L_inf at 180 s) the
//! series mix gave 11.6/7.26/2.22 % (water in air) and 11.0/3.18/1.87 % (air in water), the
//! arithmetic mix 17.6/9.84/4.83 % and 16.0/5.99/3.43 %: the series mix is the one kept. A cell
//! with one phase has that phase's properties and, for a field smooth across the cell, the
//! sample mean of `T` rather than the centre value (a difference of order `dx^2`).

use crate::mesh::Mesh;
use crate::{Problem, SchemeError};

/// Samples per axis of a cell.
pub const SUBSAMPLES: usize = 8;

/// Per cell, in the mesh's cell order: `rho c` [J/(m^3 K)], `k` [W/(m K)] and the initial `T` [K].
pub struct CellProperties {
    pub rc: Vec<f64>,
    pub k: Vec<f64>,
    pub t: Vec<f64>,
}

/// The cells' properties from their phase fractions (module doc).
pub fn from_fractions(problem: &Problem, mesh: &Mesh) -> Result<CellProperties, SchemeError> {
    let s = SUBSAMPLES;
    let d = [mesh.dx(0), mesh.dx(1), mesh.dx(2)];
    let nc = mesh.n_cells();
    let mut out = CellProperties { rc: Vec::with_capacity(nc), k: Vec::with_capacity(nc), t: Vec::with_capacity(nc) };
    let mut count = vec![0usize; problem.materials.len()];
    for i in 0..mesh.n[0] {
        for j in 0..mesh.n[1] {
            for l in 0..mesh.n[2] {
                let c = mesh.cell_centre(i, j, l);
                count.iter_mut().for_each(|n| *n = 0);
                let (mut heat, mut cap) = (0.0, 0.0);
                let (mut t_lo, mut t_hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for a in 0..s {
                    for b in 0..s {
                        for e in 0..s {
                            let off = |m: usize, ax: usize| ((m as f64 + 0.5) / s as f64 - 0.5) * d[ax];
                            let p = [c[0] + off(a, 0), c[1] + off(b, 1), c[2] + off(e, 2)];
                            let ph = problem.phase_at(p)?;
                            let m = &problem.materials[ph];
                            let t = (problem.initial_t)(p);
                            if !t.is_finite() {
                                return Err(SchemeError::Setup(format!(
                                    "initial temperature {t} at {p:?} is not finite"
                                )));
                            }
                            count[ph] += 1;
                            (t_lo, t_hi) = (t_lo.min(t), t_hi.max(t));
                            heat += m.rho * m.c * t;
                            cap += m.rho * m.c;
                        }
                    }
                }
                let total = (s * s * s) as f64;
                let mut rc = 0.0;
                let mut resistance = 0.0;
                for (n, m) in count.iter().zip(&problem.materials) {
                    if *n == 0 {
                        continue;
                    }
                    let f = *n as f64 / total;
                    rc += f * m.rho * m.c;
                    resistance += if m.k > 0.0 { f / m.k } else { f64::INFINITY };
                }
                out.rc.push(rc);
                out.k.push(if resistance.is_finite() { 1.0 / resistance } else { 0.0 });
                // a mean of bounded values, kept inside them against the sum's rounding (a cell of
                // 512 samples at 301 K came out 2.6e-12 K above)
                out.t.push((heat / cap).clamp(t_lo, t_hi));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Boundary;
    use crate::Material;
    use std::sync::Arc;

    fn half_and_half(x_i: f64) -> Problem {
        let mesh =
            Mesh::new([4, 1, 1], [4.0, 1.0, 1.0], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
        Problem {
            mesh,
            materials: vec![
                Material { name: "a".into(), rho: 1.0, k: 1.0, c: 1.0 },
                Material { name: "b".into(), rho: 1000.0, k: 10.0, c: 4.0 },
            ],
            phase: Arc::new(move |p| usize::from(p[0] > x_i)),
            initial_t: Arc::new(move |p| if p[0] > x_i { 301.0 } else { 300.0 }),
            n_pc: 1,
            bounds: (300.0, 301.0),
            vof: None,
        }
    }

    /// A cell cut at its quarter: a quarter of one phase, three quarters of the other, in its
    /// heat capacity, conductivity (in series) and heat content; whole cells keep their phase.
    #[test]
    fn a_cut_cell_mixes_its_phases() {
        let p = half_and_half(2.25);
        let c = from_fractions(&p, &p.mesh).unwrap();
        assert_eq!(c.rc[0], 1.0);
        assert_eq!(c.k[3], 10.0);
        assert!((c.rc[2] - (0.25 + 0.75 * 4000.0)).abs() < 1e-9, "{}", c.rc[2]);
        assert!((c.k[2] - 1.0 / (0.25 / 1.0 + 0.75 / 10.0)).abs() < 1e-12, "{}", c.k[2]);
        let t = (0.25 * 300.0 + 0.75 * 4000.0 * 301.0) / (0.25 + 0.75 * 4000.0);
        assert!((c.t[2] - t).abs() < 1e-9, "{}", c.t[2]);
    }
}
