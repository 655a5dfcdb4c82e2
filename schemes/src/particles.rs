//! Point-mass particles stored as a struct of arrays, and their seeding on the mesh.
//!
//! Seeding (docs/paper-notes.md §12): `N_pc = 1` puts one particle at each cell centre;
//! `N_pc = 2` puts two on a body-centred sub-lattice (at 1/4 and 3/4 of the cell along every
//! axis); `N_pc = m^3` puts an `m x m x m` sub-lattice. Each particle carries the mass
//! `M_i = rho_phase V_cell / N_pc` [kg] (as its volume `V_i = V_cell / N_pc` and heat capacity
//! `M_i c_i`), the phase of the point where it is seeded and the initial temperature there [K].
//!
//! # Jitter
//!
//! The particle schemes accept a seeded jitter of the seeded positions ([`Jitter`], parameters
//! `jitter` and `seed`): along each axis `a` a particle moves by `jitter s_a u`, with `s_a` the
//! particle spacing along the axis (`dx_a` for `N_pc = 1`, `dx_a / 2` for `N_pc = 2`,
//! `dx_a / m` for `N_pc = m^3`) and `u` uniform in `[-1, 1)`. With `jitter < 1/2` each particle
//! stays strictly inside its own sub-lattice cell, so inside its cell and the box; masses,
//! volumes and heat capacities stay those of the lattice, and the phase and initial
//! temperature are taken where the particle ends up. `u` is a SplitMix64 hash (Steele, Lea &
//! Flood 2014) of `seed`, the particle's index in seeding order and the axis, so the positions
//! are the same bits whatever the thread count. `jitter = 0` (the default) leaves the lattice
//! exactly as it is.

use crate::mesh::{Flow, Mesh};
use crate::{ParamReader, Problem, Samples, SchemeError, State};
use rayon::prelude::*;

/// Particles as a struct of arrays. Positions [m], temperature [K], volume `V_i = M_i / rho_i`
/// [m^3], heat capacity [J/K], phase index into `Problem::materials`.
#[derive(Clone, Debug, Default)]
pub struct Particles {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
    pub t: Vec<f64>,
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

    /// The particles as a scheme's sample points (weight: heat capacity `M c`).
    pub fn samples(&self) -> Samples<'_> {
        Samples { x: &self.x, y: &self.y, z: &self.z, t: &self.t, w: &self.heat_capacity, phase: &self.phase }
    }
}

/// A particle scheme's [`State`] holding `p` (every array, in the particles' order).
pub fn particle_state(scheme: &str, p: &Particles) -> State {
    State::new(scheme)
        .real("x", p.x.clone())
        .real("y", p.y.clone())
        .real("z", p.z.clone())
        .real("t", p.t.clone())
        .real("volume", p.volume.clone())
        .real("heat_capacity", p.heat_capacity.clone())
        .byte("phase", p.phase.clone())
}

/// The `n` particles of a [`particle_state`].
pub fn restore_particles(s: &mut State, n: usize) -> Result<Particles, SchemeError> {
    Ok(Particles {
        x: s.take_reals("x", Some(n))?,
        y: s.take_reals("y", Some(n))?,
        z: s.take_reals("z", Some(n))?,
        t: s.take_reals("t", Some(n))?,
        volume: s.take_reals("volume", Some(n))?,
        heat_capacity: s.take_reals("heat_capacity", Some(n))?,
        phase: s.take_bytes("phase", Some(n))?,
    })
}

/// The particle state a pair pass reads, in the particles' order or in the cell order of a
/// neighbour search: positions [m], temperature [K] (or another field a pass carries in its
/// place), volume [m^3], smoothing length [m], `cn` an extra per-particle normalisation (pair
/// value: the mean of the two; 1.0 when the kernel's `c_n` is used alone), phase, and `depth`
/// the distance from each particle to the interface inside its own phase [m]
/// ([`crate::interface`]), read only by a pass with the series interface conductance and
/// otherwise empty.
#[derive(Clone, Copy, Debug)]
pub struct ParticleView<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [f64],
    pub t: &'a [f64],
    pub volume: &'a [f64],
    pub h: &'a [f64],
    pub cn: &'a [f64],
    pub phase: &'a [u8],
    pub depth: &'a [f64],
}

/// How the particles read the face velocities ([`crate::mesh::Sampler`]): parameter
/// `interpolation` of the particle schemes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// `"trilinear"` (default): each component trilinear between its faces
    /// ([`crate::mesh::Sampler::velocity_at`]); continuous, second order, not solenoidal
    /// inside a cell.
    #[default]
    Trilinear,
    /// `"raviart-thomas"` (ours for the particles): the lowest-order Raviart–Thomas
    /// interpolant ([`crate::mesh::Sampler::raviart_thomas_at`]), whose divergence inside a
    /// cell is the face field's discrete divergence; first order across each component.
    RaviartThomas,
    /// `"solenoidal"` (ours for the particles): the second-order divergence-free
    /// reconstruction ([`crate::mesh::Sampler::solenoidal_at`]; Balsara 2001), solenoidal
    /// inside every cell and exact for linear velocities.
    Solenoidal,
}

impl Interpolation {
    /// The parameter `interpolation` = `"trilinear"` (default), `"raviart-thomas"` or
    /// `"solenoidal"`.
    pub fn from_params(r: &mut ParamReader) -> Result<Self, SchemeError> {
        let names = ["trilinear", "raviart-thomas", "solenoidal"];
        Ok([Self::Trilinear, Self::RaviartThomas, Self::Solenoidal][r.choice("interpolation", &names, 0)?])
    }
}

/// `X += dt (u_bar(X_mid) + memory u')` with `X_mid = X + dt/2 u_bar(X)` (the explicit
/// midpoint rule on the face velocities, read by `interpolation`), wrapped or reflected into the mesh;
/// `residual` (u' [m/s]) is scaled by `memory` in place. Each particle on its own: parallel,
/// and the same bits whatever the thread count. Returns whether any particle moved (any
/// coordinate's bits changed).
///
/// In a flow at rest ([`Flow::is_at_rest`]) the interpolation is skipped: an interpolated
/// velocity there is a sum, from `+0.0`, of finite weights times zeros, which is `+0.0`; so `U`
/// is `0.0 + memory u'` as the interpolation gives it, bit for bit.
pub fn advect_midpoint(
    mesh: &Mesh,
    flow: &Flow,
    dt: f64,
    p: &mut Particles,
    residual: &mut [[f64; 3]],
    memory: f64,
    interpolation: Interpolation,
) -> bool {
    let at_rest = flow.is_at_rest();
    let sampler = flow.sampler();
    let velocity = |x: [f64; 3]| match interpolation {
        Interpolation::Trilinear => sampler.velocity_at(x),
        Interpolation::RaviartThomas => sampler.raviart_thomas_at(x),
        Interpolation::Solenoidal => sampler.solenoidal_at(x),
    };
    (&mut p.x[..], &mut p.y[..], &mut p.z[..], residual)
        .into_par_iter()
        .map(|(x, y, z, res)| {
            let x0 = [*x, *y, *z];
            let mut u = if at_rest {
                [0.0; 3]
            } else {
                let u0 = velocity(x0);
                let xm: [f64; 3] = std::array::from_fn(|a| mesh.wrap(a, x0[a] + 0.5 * dt * u0[a]));
                velocity(xm)
            };
            for a in 0..3 {
                res[a] *= memory;
                u[a] += res[a];
            }
            *x = mesh.wrap(0, x0[0] + dt * u[0]);
            *y = mesh.wrap(1, x0[1] + dt * u[1]);
            *z = mesh.wrap(2, x0[2] + dt * u[2]);
            [*x, *y, *z].iter().zip(x0).any(|(a, b)| a.to_bits() != b.to_bits())
        })
        .reduce(|| false, |a, b| a || b)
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

/// Seeded jitter of the initial positions (module doc): `fraction` of the particle spacing
/// along each axis, in `[0, 1/2)`; `seed` keys the hash.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jitter {
    pub fraction: f64,
    pub seed: u64,
}

impl Jitter {
    /// No jitter: the lattice as it is.
    pub const NONE: Jitter = Jitter { fraction: 0.0, seed: 1 };

    /// The parameters `jitter` (fraction of the particle spacing, in `[0, 0.5)`, default 0)
    /// and `seed` (a whole number in `[0, 2^53]`, default 1).
    pub fn from_params(r: &mut ParamReader) -> Result<Self, SchemeError> {
        let fraction = r.num("jitter", 0.0, |v| (0.0..0.5).contains(&v), "in [0, 0.5) (of the particle spacing)")?;
        let seed = r.num(
            "seed",
            1.0,
            |v| (0.0..=9_007_199_254_740_992.0).contains(&v) && v.fract() == 0.0,
            "a whole number in [0, 2^53]",
        )? as u64;
        Ok(Self { fraction, seed })
    }

    /// The offset of particle `index` along `axis`, as a fraction of the spacing: `fraction u`
    /// with `u` in `[-1, 1)`.
    fn offset(&self, index: usize, axis: usize) -> f64 {
        let key =
            self.seed ^ (index as u64).wrapping_mul(3).wrapping_add(axis as u64).wrapping_mul(0xD1B5_4A32_D192_ED03);
        let u = (splitmix64(key) >> 11) as f64 / (1u64 << 53) as f64;
        self.fraction * (2.0 * u - 1.0)
    }
}

/// The SplitMix64 finaliser of `x` (Steele, Lea & Flood 2014): a well-mixed 64-bit hash.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Seed `problem.n_pc` particles per cell of `problem.mesh`, cell by cell in mesh order.
pub fn seed(problem: &Problem) -> Result<Particles, SchemeError> {
    seed_jittered(problem, Jitter::NONE)
}

/// [`seed`], each position then moved by `jitter` (module doc).
pub fn seed_jittered(problem: &Problem, jitter: Jitter) -> Result<Particles, SchemeError> {
    let mesh: &Mesh = &problem.mesh;
    let offsets = sub_lattice(problem.n_pc)?;
    let d = [mesh.dx(0), mesh.dx(1), mesh.dx(2)];
    // the particle spacing along each axis, in cells
    let spacing = match problem.n_pc {
        1 => 1.0,
        2 => 0.5,
        _ => 1.0 / (problem.n_pc as f64).cbrt().round(),
    };
    let v_p = mesh.cell_volume() / problem.n_pc as f64;
    let np = mesh.n_cells() * offsets.len();
    let mut p = Particles::default();
    for v in [&mut p.x, &mut p.y, &mut p.z, &mut p.t, &mut p.volume, &mut p.heat_capacity] {
        v.reserve(np);
    }
    for i in 0..mesh.n[0] {
        for j in 0..mesh.n[1] {
            for k in 0..mesh.n[2] {
                for o in &offsets {
                    let mut pos = [(i as f64 + o[0]) * d[0], (j as f64 + o[1]) * d[1], (k as f64 + o[2]) * d[2]];
                    if jitter.fraction > 0.0 {
                        let n = p.x.len();
                        for (a, x) in pos.iter_mut().enumerate() {
                            // inside the sub-lattice cell; `wrap` only guards the last ulp at the box
                            *x = mesh.wrap(a, *x + jitter.offset(n, a) * spacing * d[a]);
                        }
                    }
                    let ph = problem.phase_at(pos)?;
                    let mat = &problem.materials[ph];
                    let t = (problem.initial_t)(pos);
                    p.x.push(pos[0]);
                    p.y.push(pos[1]);
                    p.z.push(pos[2]);
                    p.t.push(t);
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
    use crate::mesh::Boundary;
    use crate::Material;
    use std::sync::Arc;

    fn problem(n_pc: usize) -> Problem {
        let mesh =
            Mesh::new([6, 5, 3], [1.2, 0.5, 0.3], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]).unwrap();
        Problem {
            mesh,
            materials: vec![
                Material { name: "a".into(), rho: 1.0, k: 1.0, c: 2.0 },
                Material { name: "b".into(), rho: 3.0, k: 1.0, c: 5.0 },
            ],
            phase: Arc::new(|p| usize::from(p[0] > 0.6)),
            initial_t: Arc::new(|p| 300.0 + p[0]),
            n_pc,
            bounds: (300.0, 301.2),
            vof: None,
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Jitter 0 (whatever the seed) seeds the lattice: the cell centres for one particle per
    /// cell, bit for bit, and the same particles as [`seed`] for a sub-lattice.
    #[test]
    fn no_jitter_is_the_lattice() {
        let prob = problem(1);
        let p = seed_jittered(&prob, Jitter { fraction: 0.0, seed: 99 }).unwrap();
        let mut c = 0;
        for i in 0..6 {
            for j in 0..5 {
                for k in 0..3 {
                    let centre = prob.mesh.cell_centre(i, j, k);
                    assert_eq!([p.x[c], p.y[c], p.z[c]].map(f64::to_bits), centre.map(f64::to_bits));
                    c += 1;
                }
            }
        }
        let (a, b) =
            (seed(&problem(8)).unwrap(), seed_jittered(&problem(8), Jitter { fraction: 0.0, seed: 5 }).unwrap());
        for (u, v) in [(&a.x, &b.x), (&a.y, &b.y), (&a.z, &b.z), (&a.t, &b.t), (&a.volume, &b.volume)] {
            assert_eq!(bits(u), bits(v));
        }
    }

    /// Jitter moves every particle, by at most `jitter` of the particle spacing (so of the
    /// cell size) per axis; particles stay in their cell and keep the lattice's volume and,
    /// with their phase, its mass; the same seed gives the same bits, another seed other ones.
    #[test]
    fn jitter_is_bounded_and_reproducible() {
        for n_pc in [1, 2, 8] {
            let prob = problem(n_pc);
            let lattice = seed(&prob).unwrap();
            let jitter = Jitter { fraction: 0.4, seed: 7 };
            let p = seed_jittered(&prob, jitter).unwrap();
            let spacing = match n_pc {
                1 => 1.0,
                2 => 0.5,
                _ => 0.5,
            };
            let d = [prob.mesh.dx(0), prob.mesh.dx(1), prob.mesh.dx(2)];
            let (mut largest, mut moved) = (0.0f64, 0);
            for i in 0..p.len() {
                let (q, l) = ([p.x[i], p.y[i], p.z[i]], [lattice.x[i], lattice.y[i], lattice.z[i]]);
                // `cell_of` clamps into the mesh, so the box is checked on its own
                assert!((0..3).all(|a| q[a] >= 0.0 && q[a] < prob.mesh.len[a]), "n_pc {n_pc}: particle {i} at {q:?}");
                assert_eq!(prob.mesh.cell_of(q), prob.mesh.cell_of(l), "n_pc {n_pc}: particle {i} left its cell");
                for a in 0..3 {
                    let shift = (q[a] - l[a]).abs() / (spacing * d[a]);
                    assert!(
                        shift <= jitter.fraction * (1.0 + 1e-12),
                        "n_pc {n_pc}: particle {i} axis {a} moved {shift}"
                    );
                    largest = largest.max(shift);
                }
                moved += usize::from(q != l);
                assert_eq!(p.volume[i], lattice.volume[i]);
                let mat = &prob.materials[p.phase[i] as usize];
                assert_eq!(p.heat_capacity[i], mat.rho * p.volume[i] * mat.c);
                assert_eq!(p.t[i], 300.0 + p.x[i]);
            }
            assert_eq!(moved, p.len(), "n_pc {n_pc}: some particles did not move");
            // the offsets fill the allowed range: uniform in [-0.4, 0.4) over 90+ values
            assert!(largest > 0.9 * jitter.fraction, "n_pc {n_pc}: largest shift {largest}");
            let again = seed_jittered(&prob, jitter).unwrap();
            assert_eq!(bits(&again.x), bits(&p.x));
            assert_eq!(bits(&again.z), bits(&p.z));
            let other = seed_jittered(&prob, Jitter { seed: 8, ..jitter }).unwrap();
            assert!(other.x.iter().zip(&p.x).all(|(a, b)| a != b), "n_pc {n_pc}: seed 8 repeats seed 7");
        }
    }

    /// The parameters: defaults, and values outside their range refused as bad parameters.
    #[test]
    fn jitter_params() {
        use crate::{Param, Params};
        let read = |pairs: &[(&str, f64)]| {
            let params: Params = pairs.iter().map(|(k, v)| (k.to_string(), Param::Num(*v))).collect();
            let mut r = ParamReader::new("elpmp", &params);
            let j = Jitter::from_params(&mut r);
            j.and_then(|j| r.finish().map(|_| j))
        };
        assert_eq!(read(&[]).unwrap(), Jitter::NONE);
        assert_eq!(read(&[("jitter", 0.25), ("seed", 3.0)]).unwrap(), Jitter { fraction: 0.25, seed: 3 });
        for (k, v) in [("jitter", 0.5), ("jitter", -0.1), ("seed", 1.5), ("seed", -1.0)] {
            match read(&[(k, v)]) {
                Err(SchemeError::BadParam { key, .. }) => assert_eq!(key, k),
                other => panic!("{k} = {v}: {other:?}"),
            }
        }
    }

    #[test]
    fn sub_lattices() {
        assert_eq!(sub_lattice(1).unwrap().len(), 1);
        assert_eq!(sub_lattice(2).unwrap(), vec![[0.25; 3], [0.75; 3]]);
        assert_eq!(sub_lattice(8).unwrap().len(), 8);
        assert!(sub_lattice(3).is_err());
        assert!(sub_lattice(0).is_err());
    }
}
