//! Point-mass particles stored as a struct of arrays, and their seeding on the mesh.
//!
//! Seeding (ERRATA 12): `N_pc = 1` puts one particle at each cell centre; `N_pc = 2` puts two on
//! a body-centred sub-lattice (at 1/4 and 3/4 of the cell along every axis); `N_pc = m^3` puts an
//! `m x m x m` sub-lattice. Each particle carries the mass `M_i = rho_phase V_cell / N_pc` [kg],
//! the phase of the point where it is seeded and the initial temperature there [K].

use crate::mesh::{Flow, Mesh};
use crate::{Problem, Samples, SchemeError};
use rayon::prelude::*;

/// Particles as a struct of arrays. Positions [m], temperature [K], mass [kg], volume
/// `V_i = M_i / rho_i` [m^3], smoothing length [m], phase index into `Problem::materials`.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
    pub mass: Vec<f64>,
    pub volume: Vec<f64>,
    /// Heat capacity `M_i c_i` [J/K], the weight of every energy metric.
    pub heat_capacity: Vec<f64>,
    pub phase: Vec<u8>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    pub fn position(&self, i: usize) -> [f64; 3] {
        [self.x[i], self.y[i], self.z[i]]
    }

    /// The particles as a scheme's sample points (weight: heat capacity `M c`).
    pub fn samples(&self) -> Samples<'_> {
        Samples { x: &self.x, y: &self.y, z: &self.z, t: &self.t, w: &self.heat_capacity, phase: &self.phase }
    }
}

/// `X += dt (u_bar(X_mid) + memory u')` with `X_mid = X + dt/2 u_bar(X)` (the explicit
/// midpoint rule on the interpolated face velocities), wrapped or reflected into the mesh;
/// `residual` (u' [m/s]) is scaled by `memory` in place. Each particle on its own: parallel,
/// and the same bits whatever the thread count.
pub fn advect_midpoint(mesh: &Mesh, flow: &Flow, dt: f64, p: &mut Particles, residual: &mut [[f64; 3]], memory: f64) {
    (&mut p.x[..], &mut p.y[..], &mut p.z[..], residual).into_par_iter().for_each(|(x, y, z, res)| {
        let x0 = [*x, *y, *z];
        let u0 = flow.velocity_at(x0);
        let xm: [f64; 3] = std::array::from_fn(|a| mesh.wrap(a, x0[a] + 0.5 * dt * u0[a]));
        let mut u = flow.velocity_at(xm);
        for a in 0..3 {
            res[a] *= memory;
            u[a] += res[a];
        }
        *x = mesh.wrap(0, x0[0] + dt * u[0]);
        *y = mesh.wrap(1, x0[1] + dt * u[1]);
        *z = mesh.wrap(2, x0[2] + dt * u[2]);
    });
}

/// Offsets of the seeded particles inside a unit cell.
pub fn sub_lattice(n_pc: usize) -> Result<Vec<[f64; 3]>, SchemeError> {
    match n_pc {
        1 => Ok(vec![[0.5; 3]]),
        2 => Ok(vec![[0.25; 3], [0.75; 3]]),
        n => {
            let m = (n as f64).cbrt().round() as usize;
            if m * m * m != n || m == 0 {
                return Err(SchemeError::Setup(format!(
                    "particles per cell must be 1, 2 or a cube (8, 27, ...), got {n}"
                )));
            }
            let mut v = Vec::with_capacity(n);
            for a in 0..m {
                for b in 0..m {
                    for c in 0..m {
                        let f = |i: usize| (i as f64 + 0.5) / m as f64;
                        v.push([f(a), f(b), f(c)]);
                    }
                }
            }
            Ok(v)
        }
    }
}

/// Seed `problem.n_pc` particles per cell of `problem.mesh`, cell by cell in mesh order.
pub fn seed(problem: &Problem) -> Result<Particles, SchemeError> {
    let mesh: &Mesh = &problem.mesh;
    let offsets = sub_lattice(problem.n_pc)?;
    let d = [mesh.dx(0), mesh.dx(1), mesh.dx(2)];
    let v_p = mesh.cell_volume() / problem.n_pc as f64;
    let np = mesh.n_cells() * offsets.len();
    let mut p = Particles::default();
    for v in [&mut p.x, &mut p.y, &mut p.z, &mut p.t, &mut p.mass, &mut p.volume, &mut p.heat_capacity] {
        v.reserve(np);
    }
    for i in 0..mesh.n[0] {
        for j in 0..mesh.n[1] {
            for k in 0..mesh.n[2] {
                for o in &offsets {
                    let pos = [(i as f64 + o[0]) * d[0], (j as f64 + o[1]) * d[1], (k as f64 + o[2]) * d[2]];
                    let ph = problem.phase_at(pos)?;
                    let mat = &problem.materials[ph];
                    let t = (problem.initial_t)(pos);
                    p.x.push(pos[0]);
                    p.y.push(pos[1]);
                    p.z.push(pos[2]);
                    p.t.push(t);
                    p.mass.push(mat.rho * v_p);
                    p.volume.push(v_p);
                    p.heat_capacity.push(mat.rho * v_p * mat.c);
                    p.phase.push(ph as u8);
                }
            }
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_lattices() {
        assert_eq!(sub_lattice(1).unwrap().len(), 1);
        assert_eq!(sub_lattice(2).unwrap(), vec![[0.25; 3], [0.75; 3]]);
        assert_eq!(sub_lattice(8).unwrap().len(), 8);
        assert!(sub_lattice(3).is_err());
        assert!(sub_lattice(0).is_err());
    }
}
