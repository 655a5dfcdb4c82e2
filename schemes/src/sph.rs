//! Plain SPH conduction: the same particles and Cleary–Monaghan operator as ELPMP in its
//! textbook form (Cleary & Monaghan 1999; Monaghan 1992), as a baseline.
//!
//! Differences from [`crate::elpmp`]:
//! - density by summation, recomputed every step on the current positions. Summing
//!   `sum_j M_j W_ij` across an air/water interface would give an air particle next to water a
//!   density hundreds of times its own, so the multiphase form is used: the number density
//!   `rho_i = M_i sum_j W_ij` (particle itself included; Hu & Adams 2006), which is the
//!   summation density in each phase and stays sharp at an interface. Volumes are
//!   `V_i = M_i / rho_i = 1 / sum_j W_ij`;
//! - the textbook M4 kernel with no pre-factor (`c_n = 1`), and the `eta^2 = 0.01 h^2`
//!   regularisation `F_ij r^2 / (r^2 + eta^2)` instead of the `q < 0.1` cut;
//! - particles follow the interpolated Eulerian velocity only (no residual velocity).
//!
//! The heat exchanged is `Q_ij = V_i V_j K_ij (T_i - T_j) F_ij`, exactly antisymmetric as in
//! ELPMP, so energy is conserved to round-off; the step is bounded while
//! `dt <= M_i c_i / sum_j V_i V_j K_ij |F_ij|` ([`Transport::stable_dt`]).
//!
//! On a cubic lattice at `h = 1.2 dx` this operator returns 0.9734 of the Laplacian
//! (docs/paper-notes.md §17): inconsistent at fixed `h / dx`, so its formal order is 0.
//!
//! Parameters: `h_factor` (default 1.2), `eta2` (default 0.01, in units of `h^2`),
//! `interpolation` (`"trilinear"`, default, `"raviart-thomas"` or `"solenoidal"`: how the motion
//! reads the face velocities, [`crate::particles::Interpolation`]), `jitter`
//! (default 0, in `[0, 0.5)`: seeded jitter of the initial positions, a fraction of the
//! particle spacing along each axis, dimensionless) and `seed` (default 1, a whole number; see
//! [`crate::particles`]).

use crate::kernel::ThermalKernel;
use crate::mesh::{Flow, Mesh};
use crate::particles::{
    advect_midpoint, particle_state, restore_particles, seed_jittered, Interpolation, Jitter, Particles,
};
use crate::profile::{Part, Profile};
use crate::sph_conduction::{bounded_pass, CloseRange, ConductivityMean, Operator, ParticleView, Workspace};
use crate::state::{flatten3, unflatten3};
use crate::{ParamReader, Params, Problem, Samples, SchemeError, State, Transport, Work};

pub struct Sph {
    mesh: Mesh,
    p: Particles,
    h: Vec<f64>,
    ones: Vec<f64>,
    /// Volumes as seeded, `M_i / rho_phase` [m^3].
    seeded_volume: Vec<f64>,
    /// Always zero: plain SPH has no residual velocity.
    residual: Vec<[f64; 3]>,
    op: Operator,
    ws: Workspace,
    dt_limit: f64,
    work: Work,
    conducts: bool,
    /// How the motion reads the face velocities.
    interpolation: Interpolation,
    /// Whether the volumes were summed on the particles' positions as they are (no particle
    /// has moved since): the density summation, theirs alone, is skipped.
    summed: bool,
}

impl Sph {
    pub fn new(problem: &Problem, params: &Params) -> Result<Self, SchemeError> {
        let mut r = ParamReader::new("sph", params);
        let h_factor = r.num("h_factor", 1.2, |v| v > 0.0 && v <= 4.0, "in (0, 4]")?;
        let eta2 = r.num("eta2", 0.01, |v| v > 0.0 && v < 1.0, "in (0, 1)")?;
        let interpolation = Interpolation::from_params(&mut r)?;
        let jitter = Jitter::from_params(&mut r)?;
        r.finish()?;
        let p = seed_jittered(problem, jitter)?;
        let h: Vec<f64> = p.volume.iter().map(|v| h_factor * v.cbrt()).collect();
        let hmax = h.iter().cloned().fold(0.0, f64::max);
        let ws = Workspace::new(problem.mesh.len, problem.mesh.bc, ThermalKernel::support(hmax))?;
        let k: Vec<f64> = problem.materials.iter().map(|m| m.k).collect();
        let op = Operator::new(ThermalKernel::TEXTBOOK, CloseRange::Eta2(eta2), &k, ConductivityMean::Harmonic);
        let mut s = Self {
            mesh: problem.mesh.clone(),
            ones: vec![1.0; p.len()],
            seeded_volume: p.volume.clone(),
            residual: vec![[0.0; 3]; p.len()],
            p,
            h,
            op,
            ws,
            dt_limit: f64::INFINITY,
            work: Work::default(),
            conducts: problem.materials.iter().any(|m| m.k > 0.0),
            summed: false,
            interpolation,
        };
        s.sum_density();
        let v = view(&s.p, &s.h, &s.ones);
        let sums = s.op.pair_sums(&mut s.ws, &v);
        s.dt_limit = sums.bounded_dt(&s.p.heat_capacity);
        Ok(s)
    }

    /// `V_i = 1 / sum_j W_ij` on the current positions (number-density summation).
    fn sum_density(&mut self) {
        let unit = ParticleView { volume: &self.ones, ..view(&self.p, &self.h, &self.ones) };
        let n = Operator::volume_sum(&mut self.ws, &unit);
        for (v, s) in self.p.volume.iter_mut().zip(&n) {
            *v = 1.0 / s;
        }
        self.summed = true;
    }
}

fn view<'a>(p: &'a Particles, h: &'a [f64], ones: &'a [f64]) -> ParticleView<'a> {
    ParticleView { x: &p.x, y: &p.y, z: &p.z, t: &p.t, volume: &p.volume, h, cn: ones, phase: &p.phase, depth: &[] }
}

impl Transport for Sph {
    fn name(&self) -> &'static str {
        "sph"
    }

    fn formal_order(&self) -> f64 {
        0.0
    }

    fn stable_dt(&self, _flow: &Flow) -> f64 {
        self.dt_limit
    }

    fn advance(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        crate::in_pool(|| {
            // u_bar only: the residual velocity stays zero
            let t = self.ws.profile.stamp();
            let moved = advect_midpoint(&self.mesh, flow, dt, &mut self.p, &mut self.residual, 0.0, self.interpolation);
            self.ws.profile.since("motion", Part::Whole, t);
            self.summed &= !moved;
            if !self.conducts {
                self.work = Work::default();
                return Ok(());
            }
            if !self.summed {
                self.sum_density();
            }
            // on an arrangement that did not move the exchange keeps its lists for the next,
            // which takes them while no particle moves (the same lists, the same sums)
            if !moved {
                self.ws.keep_lists();
            }
            let v = view(&self.p, &self.h, &self.ones);
            let (sums, limit) = bounded_pass(&self.op, &mut self.ws, &v, &self.p.heat_capacity, dt, "sph")?;
            self.dt_limit = limit;
            let t = self.ws.profile.stamp();
            sums.apply(&mut self.p.t, &self.p.heat_capacity, dt);
            self.ws.profile.since("update", Part::Whole, t);
            self.work = Work { pairs: sums.pairs, cell_updates: 0 };
            Ok(())
        })
    }

    fn profile(&mut self) -> Option<&mut Profile> {
        Some(&mut self.ws.profile)
    }

    fn samples(&self) -> Samples<'_> {
        self.p.samples()
    }

    fn kernel_support(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.p.volume, &self.h))
    }

    fn work(&self) -> Work {
        self.work
    }

    /// The same measure as ELPMP's: `|sum_j V_j W_ij - 1|` with the seeded volumes.
    fn volume_sums(&mut self) -> Option<Vec<f64>> {
        let v = ParticleView { volume: &self.seeded_volume, ..view(&self.p, &self.h, &self.ones) };
        Some(Operator::volume_sum(&mut self.ws, &v))
    }

    /// The particles in their order (the volumes of the last density summation), their
    /// smoothing lengths, seeded volumes and residual velocities, the stable step of the last
    /// pass and the last step's work; the neighbour lists are built anew at every pass.
    fn state(&self) -> Option<State> {
        Some(
            particle_state(self.name(), &self.p)
                .real("h", self.h.clone())
                .real("seeded_volume", self.seeded_volume.clone())
                .real("residual", flatten3(&self.residual))
                .real("dt_limit", [self.dt_limit])
                .count("work", [self.work.pairs, self.work.cell_updates]),
        )
    }

    fn restore(&mut self, mut s: State) -> Result<(), SchemeError> {
        s.expect(self.name())?;
        let n = self.p.len();
        let p = restore_particles(&mut s, n)?;
        let h = s.take_reals("h", Some(n))?;
        let seeded = s.take_reals("seeded_volume", Some(n))?;
        let residual = unflatten3(&s.take_reals("residual", Some(3 * n))?);
        let dt_limit = s.take_real("dt_limit")?;
        let work = s.take_counts("work", Some(2))?;
        (self.p, self.h, self.seeded_volume, self.residual, self.dt_limit) = (p, h, seeded, residual, dt_limit);
        self.work = Work { pairs: work[0], cell_updates: work[1] };
        // the volumes are summed again at the next step
        self.summed = false;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Boundary;
    use crate::{Material, Param};
    use std::sync::Arc;

    /// `jitter` and `seed` are read (the particles leave the lattice), a jitter outside
    /// `[0, 0.5)` is a bad parameter, and an unknown parameter is still refused.
    /// One material, `T = x`, one particle per cell on a periodic mesh.
    fn one_phase(n: [usize; 3], len: [f64; 3]) -> Problem {
        Problem {
            mesh: Mesh::new(n, len, [Boundary::Periodic; 3]).unwrap(),
            materials: vec![Material { name: "m".into(), rho: 1.0, k: 1.0, c: 1.0 }],
            phase: Arc::new(|_| 0),
            initial_t: Arc::new(|p| p[0]),
            n_pc: 1,
            bounds: (0.0, 1.0),
            vof: None,
        }
    }

    #[test]
    fn jitter_and_unknown_params() {
        let prob = one_phase([6, 6, 3], [1.0, 1.0, 0.5]);
        let lattice = Sph::new(&prob, &Params::new()).unwrap();
        let mut params = Params::new();
        params.insert("jitter".into(), Param::Num(0.3));
        params.insert("seed".into(), Param::Num(2.0));
        let s = Sph::new(&prob, &params).unwrap();
        assert!(s.p.x.iter().zip(&lattice.p.x).all(|(a, b)| a != b));
        params.insert("jitter".into(), Param::Num(0.7));
        match Sph::new(&prob, &params) {
            Err(SchemeError::BadParam { key, .. }) => assert_eq!(key, "jitter"),
            other => panic!("jitter 0.7: {:?}", other.err()),
        }
        let mut params = Params::new();
        params.insert("jiter".into(), Param::Num(0.1));
        let e = Sph::new(&prob, &params).err().unwrap().to_string();
        assert!(e.contains("unknown parameter `jiter`") && e.contains("jitter, seed"), "{e}");
    }

    /// `interpolation` reaches sph's motion: on a straining flow `"solenoidal"` moves the
    /// particles elsewhere than the default, and an unknown value is refused naming the key.
    #[test]
    fn interpolation_is_read() {
        let prob = one_phase([8, 8, 3], [1.0, 1.0, 0.375]);
        let l = 2.0 * std::f64::consts::PI;
        let flow = Flow::from_fn(&prob.mesh, 0.0, |p| {
            [(l * p[0]).sin() * (l * p[1]).cos(), -(l * p[0]).cos() * (l * p[1]).sin(), 0.0]
        });
        let moved = |params: &Params| {
            let mut s = Sph::new(&prob, params).unwrap();
            let dt = 0.5 * s.dt_limit;
            s.advance(&flow, dt).unwrap();
            s.p.x
        };
        let mut params = Params::new();
        let trilinear = moved(&params);
        params.insert("interpolation".into(), Param::Text("solenoidal".into()));
        let solenoidal = moved(&params);
        assert!(trilinear.iter().zip(&solenoidal).any(|(a, b)| (a - b).abs() > 1e-9));
        params.insert("interpolation".into(), Param::Text("linear".into()));
        match Sph::new(&prob, &params) {
            Err(SchemeError::BadParam { key, .. }) => assert_eq!(key, "interpolation"),
            other => panic!("interpolation = linear: {:?}", other.err()),
        }
    }

    /// On an arrangement that the flow does not move, a step reuses the volumes and the
    /// exchange's neighbour lists: the bits of a scheme that sums and builds them again at
    /// every step (restored from the last state into a new one), and after the second step
    /// neither the density summation nor the exchange builds a list. In a flow that moves,
    /// both do.
    #[test]
    fn a_still_arrangement_reuses_its_volumes_and_lists_and_changes_no_bit() {
        let mesh = Mesh::new([10, 10, 3], [1.0, 1.0, 0.3], [Boundary::Periodic; 3]).unwrap();
        let prob = Problem {
            mesh,
            materials: vec![
                Material { name: "m".into(), rho: 1.0, k: 1.0, c: 1.0 },
                Material { name: "w".into(), rho: 800.0, k: 20.0, c: 4.0 },
            ],
            phase: Arc::new(|p| usize::from(p[0] > 0.5)),
            initial_t: Arc::new(|p| p[0] * p[0]),
            n_pc: 1,
            bounds: (0.0, 1.0),
            vof: None,
        };
        let mut params = Params::new();
        params.insert("jitter".into(), Param::Num(0.2));
        let rows = |s: &mut Sph, part: Part| {
            let rows = s.profile().unwrap().rows().to_vec();
            rows.iter().filter(|r| r.part == part).map(|r| (r.phase, r.secs)).collect::<Vec<_>>()
        };
        let still = Flow::at_rest(&prob.mesh);
        let mut s = Sph::new(&prob, &params).unwrap();
        let mut fresh = Sph::new(&prob, &params).unwrap();
        let dt = 0.5 * s.dt_limit;
        for step in 0..4 {
            if step == 2 {
                s.profile().unwrap().start();
            }
            s.advance(&still, dt).unwrap();
            let mut again = Sph::new(&prob, &params).unwrap();
            again.restore(fresh.state().unwrap()).unwrap();
            again.advance(&still, dt).unwrap();
            fresh = again;
            let moved = s.p.t.iter().zip(&fresh.p.t).position(|(a, b)| a.to_bits() != b.to_bits());
            assert_eq!(moved, None, "step {step} on kept lists moved this particle's temperature");
        }
        assert_eq!(rows(&mut s, Part::Lists), [("exchange", 0.0)], "lists built on a still arrangement");
        let mut flow = Flow::at_rest(&prob.mesh);
        flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 5.0));
        s.profile().unwrap().start();
        s.advance(&flow, dt).unwrap();
        let built = rows(&mut s, Part::Lists);
        assert!(built.len() == 2 && built.iter().all(|(_, t)| *t > 0.0), "{built:?} after the particles moved");
    }
}
