//! What a step of the two-phase flow hands the transport schemes: the face velocities that
//! moved the interface, on the schemes' [`Mesh`] as a [`Flow`], with what the step did to the
//! phase ([`PhaseStep`]: the fractions before and after, the VOF's sweeps). Every scheme reads
//! the same step: the particles its velocities, the finite volumes' `form = "vof"` its sweeps
//! too ([`crate::finite_volume::two_phase`]).

use super::grid::Grid;
use crate::mesh::{Boundary, Flow, Mesh, PhaseStep};
use crate::SchemeError;
use std::sync::Arc;

/// The schemes' mesh of `grid`: the same cells, walls where the grid has walls (of either
/// kind: the schemes' walls are adiabatic and impermeable), periodic where it is periodic.
pub fn mesh_of(grid: &Grid) -> Result<Mesh, SchemeError> {
    let bc = grid.bc.map(|b| if b.is_wall() { Boundary::Wall } else { Boundary::Periodic });
    Mesh::new(grid.n, grid.extent(), bc)
}

/// The step of `dt` [s] ending at `time` [s] that moved the fraction from `before` to `after`
/// in the face velocities `u` [m/s] (the grid's layout: the low face of every cell,
/// [`super::grid`]) with the VOF `sweeps`, as the schemes read it: [`flow_of`] at the step's
/// middle, carrying the phase step.
pub fn scheme_step(grid: &Grid, mesh: &Mesh, u: &[Vec<f64>; 3], phase: PhaseStep, time: f64) -> Flow {
    let mut flow = flow_of(grid, mesh, u, time - 0.5 * phase.dt);
    flow.phase = Some(Arc::new(phase));
    flow
}

/// The face velocities `u` [m/s] (grid layout) at `time` [s] on every face of `mesh` (a
/// periodic axis's last face a copy of its first, a wall's high face zero), with no phase step.
pub fn flow_of(grid: &Grid, mesh: &Mesh, u: &[Vec<f64>; 3], time: f64) -> Flow {
    let mut flow = Flow::at_rest(mesh);
    flow.time = time;
    let [nx, ny, nz] = grid.n;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let c = grid.idx(i, j, k);
                flow.u[[i, j, k]] = u[0][c];
                flow.v[[i, j, k]] = u[1][c];
                flow.w[[i, j, k]] = u[2][c];
            }
        }
    }
    flow.enforce_periodic_faces();
    flow
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flow::two_phase::grid::Boundary as GridBoundary;

    /// The grid's low-face velocities become the scheme flow's faces one for one, the last
    /// periodic face a copy of the first, so a divergence-free grid field stays so; the flow
    /// carries the phase step, at the step's middle.
    #[test]
    #[allow(clippy::needless_range_loop)]
    fn grid_faces_become_the_scheme_flow() {
        let g = Grid::new([4, 5, 6], 0.1, [GridBoundary::Periodic; 3]).unwrap();
        let mesh = mesh_of(&g).unwrap();
        // a divergence-free periodic field: u = sin(2 pi y / Ly) on x faces, w = cos(2 pi x / Lx)
        let ext = g.extent();
        let mut u = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
        for c in 0..g.len() {
            let x = g.centre(g.cell(c));
            u[0][c] = (2.0 * std::f64::consts::PI * x[1] / ext[1]).sin() + 0.3;
            u[2][c] = (2.0 * std::f64::consts::PI * (x[0] - 0.5 * g.h) / ext[0]).cos();
        }
        let phase = PhaseStep { before: vec![0.5; g.len()], after: vec![0.25; g.len()], sweeps: Vec::new(), dt: 0.5 };
        let flow = scheme_step(&g, &mesh, &u, phase.clone(), 2.0);
        for c in 0..g.len() {
            let [i, j, k] = g.cell(c);
            assert_eq!(flow.u[[i, j, k]], u[0][c]);
            assert_eq!(flow.w[[i, j, k]], u[2][c]);
        }
        assert_eq!(flow.u[[4, 2, 3]], flow.u[[0, 2, 3]]);
        assert_eq!(flow.w[[1, 2, 6]], flow.w[[1, 2, 0]]);
        assert!(flow.max_divergence() < 1e-12, "{}", flow.max_divergence());
        assert_eq!(flow.time, 1.75);
        assert_eq!(flow.phase.as_deref(), Some(&phase));
    }
}
