//! ELPMP: Eulerian mesh + Lagrangian point-mass particles for scalar transport
//! (Wenzel, Kaddoura & Garrick, Sec. 2; Wenzel & Garrick 2019 for the particles).
//!
//! Each particle carries a mass `M_i = rho_phase V_cell / N_pc`, a phase and a temperature.
//! Properties come from the phase (the paper's constant-density simplification of Eq. 7).
//! One step is operator-split as in Sec. 2.3:
//!
//! 1. **move**: `X^{n+1/2} = X^{n-1/2} + U_i dt` (Eq. 3) with `U_i` the interpolated Eulerian
//!    velocity `u_bar_i` of the staggered face velocities, advanced with the explicit midpoint
//!    rule. Moving a particle never changes its `T` or `M`, so advection is exactly
//!    conservative and bounded. With the residual-velocity closure (below) `U_i = u_bar_i + u'_i`.
//! 2. **diffuse**: `T_i^{n+1/2} = T_i^{n-1/2} + dt D_i` (Eq. 10–11) with the Cleary–Monaghan
//!    operator of [`crate::sph_conduction`] evaluated on the new positions and old
//!    temperatures, with the thermal kernel of Eq. (8)–(9).
//!
//! Boundedness: step 2 is a convex combination of the old temperatures while
//! `dt <= M_i c_i / sum_j V_i V_j K_ij |F_ij|` for every `i` (the coefficients are
//! non-negative because `F_ij < 0`); [`Transport::stable_dt`] returns that limit and `advance`
//! refuses a larger step.
//!
//! ## The residual-velocity closure (ours)
//! Reference [6] of the paper, which closes Eq. (4), is not available; this closure is ours.
//! Eq. (4) reads `U_i^n = u_bar_i^n + (F'_i + P'_i)^n dt + u'_i^(n-1)`. The constraint to keep is
//! Eq. (2): the particles' SPH density equals the Eulerian one. In volume form (exact for one
//! phase, and phase-consistent across an interface) that is `phi_i = sum_j V_j W_ij = 1` with
//! the textbook M4 kernel at the pair smoothing length, the particle itself included.
//!
//! - `P'` is a consistency pressure `p_i = phi_i - phi_0` (`phi_0` the mean of the initial
//!   arrangement, so a perfect lattice feels nothing) acting through the symmetric SPH gradient,
//!   `G_i = -h_i sum_j V_j (p_i + p_j) grad_i W_ij` (dimensionless), which pushes particles from
//!   clumps (p > 0) into voids (p < 0). Its pair terms are antisymmetric, so it moves no net
//!   volume anywhere.
//! - `F'` is a linear drag that keeps the fraction `closure_memory` (beta) of the residual
//!   velocity from one step to the next: `F'_i dt = -(1 - beta) u'_i^(n-1)`.
//!
//! Together, per step: the particles are first moved to predicted positions
//! `X* = X + dt (u_bar_mid + beta u'^(n-1))`; then, where they now are, the push
//! `X* += kappa h_i G_i(X*)` is repeated until every `|phi_i - phi_0| <= closure_tolerance` or
//! `closure_iterations` pushes are spent; `u'^n = beta u'^(n-1) + (sum of pushes) / dt` is what
//! was applied and is carried to the next step. Pushing the *predicted* positions corrects the
//! distortion of the step itself; a push per iteration of `kappa h G` with `kappa = 1` moves a
//! particle by about `h |grad phi| h`, and pushes above `kappa = 1.5` overshoot (measured on the
//! `cellular` case: `kappa = 2` diverges). The closure only moves particles: it never changes a
//! particle's `T`, `M` or `c`, so energy stays conserved to round-off and temperatures stay
//! bounded exactly as without it. Moving particles off their material paths is its price: on a
//! passive discontinuous field it raises the L_2 error (see the `cellular` study).
//!
//! A step after which no particle has moved (a flow at rest, a closure already within its
//! tolerance) redoes nothing that depends on the positions alone: the normalisation and depths
//! stay, the closure's check is not repeated, and the exchange takes the neighbour lists it
//! kept at the step before. The moment weights are solved again (from the last ones). The bits
//! are those of computing everything again.
//!
//! Parameters (a scheme rejects any other):
//! - `normalisation` = `"fixed"` (default: the kernel pre-factor `c_n`) or `"computed"` (ours,
//!   beyond the paper: per particle `c_i = 3 / M_i` from the kernel's second moment
//!   `M_i = sum_j V_j (-F_ij) r_ij^2` on the **initial** arrangement, pair value the mean of
//!   the two, so the discrete Laplacian is exact for quadratic fields on that arrangement);
//!   or `"current"` (ours: the same, recomputed on the current arrangement before every
//!   diffusion step, so it follows a sheared or disordered arrangement; one more pair pass);
//!   or `"moments"` (ours: positive, pairwise-symmetric weights nearest the kernel's whose
//!   first moment vanishes and whose second moment has trace 3 at every particle, solved on the
//!   current arrangement before every diffusion step, [`crate::sph_conduction::moment_weights`];
//!   exact for linear fields and isotropic quadratics on any arrangement);
//! - `moment_tolerance` (default 1e-6, only with `moments`): the largest residual of the four
//!   moment conditions the solve stops at (first moments scaled by `h`, dimensionless);
//! - `c_n` (default 1.1, only with `fixed`);
//! - `h_factor` (default 1.2): `h_i = h_factor V_i^(1/3)`;
//! - `q_cut` (default 0.1);
//! - `conductivity_mean` = `"harmonic"` (default) or `"arithmetic"` (wrong; for tests);
//! - `interface` = `"harmonic"` (default: the paper's pair conductivity across an interface,
//!   `4 k_i k_j / (k_i + k_j)` wherever the interface cuts the pair) or `"series"` (ours: the
//!   series conductivity of the two particles' depths in their phases, located from the
//!   particles' own phases before every diffusion step, [`crate::interface`]; one more pair
//!   pass);
//! - `motion` = `"closure"` (default: `u_bar + u'`) or `"interpolated"` (`u_bar` only);
//! - `interpolation` = `"trilinear"` (default), `"raviart-thomas"` (the lowest-order
//!   Raviart–Thomas interpolant, solenoidal inside every cell, first order) or `"solenoidal"`
//!   (Balsara's second-order divergence-free reconstruction; [`Interpolation`]): how the motion
//!   reads the face velocities;
//! - `closure_gain` kappa (default 1.0), `closure_memory` beta (default 0.5),
//!   `closure_iterations` (at most, default 8) and `closure_tolerance` (default 0.03);
//! - `closure_at_interface` = `"free"` (default: the push as everywhere) or `"tangential"`
//!   (ours: a particle with the other phase in its support keeps only the push's part tangent
//!   to the interface, the normal from the other phase's kernel gradient, so the closure moves
//!   no particle towards or away from the other phase; [`AtInterface`]);
//! - `over_limit` = `"refuse"` (default: a step longer than the bounded limit fails, naming
//!   the limit) or `"subcycle"` (ours: after the motion, the diffusion takes the fewest equal
//!   steps on the moved particles that keep each within the limit, every one a convex
//!   combination; [`Transport::stable_dt`] is then unlimited and
//!   [`Transport::diffusion_substeps`] reports the count of the last step). Where particles
//!   move, a gas particle near the interface can take the liquid's conductivity through the
//!   series interface (docs/paper-notes.md §27) and lower the limit during the run;
//! - `jitter` (default 0, in `[0, 0.5)`): seeded jitter of the initial positions, a fraction
//!   of the particle spacing (the cell size for one particle per cell) along each axis,
//!   dimensionless; `seed` (default 1, a whole number) keys it ([`crate::particles`]).

use crate::kernel::ThermalKernel;
use crate::mesh::{Flow, Mesh};
use crate::particles::{
    advect_midpoint, particle_state, restore_particles, seed_jittered, Interpolation, Jitter, Particles,
};
use crate::phase_interface::PlaneFraction;
use crate::profile::{Part, Profile};
use crate::sph_conduction::moment_weights::{self, MomentWeights};
use crate::sph_conduction::{CloseRange, ConductivityMean, Operator, OverLimit, PairSums, ParticleView, Workspace};
use crate::state::{flatten3, unflatten3};
use crate::{ParamReader, Params, Problem, Samples, SchemeError, State, Transport, Work};

/// How particles move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// `U_i = u_bar_i`: the interpolated Eulerian velocity.
    Interpolated,
    /// `U_i = u_bar_i + u'_i` with the residual-velocity closure (gain kappa, memory beta,
    /// pushes per step, what it does beside an interface).
    Closure { gain: f64, memory: f64, iterations: usize, tolerance: f64, at_interface: AtInterface },
}

/// What the closure's push does to a particle with the other phase inside its support.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AtInterface {
    /// The push as everywhere else (the closure as first proposed).
    Free,
    /// Only the push's component tangent to the interface: its component along the normal
    /// `n_i` (the direction of `sum_{j other phase} V_j grad_i W_ij`) is taken out, so the
    /// closure never pushes a particle towards the other phase or away from it (ours).
    Tangential,
}

/// The kernel normalisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Normalisation {
    /// The paper's fixed pre-factor `c_n`.
    Fixed(f64),
    /// `c_i = 3 / M_i` on the initial arrangement (ours).
    Computed,
    /// `c_i = 3 / M_i` recomputed on the current arrangement before every diffusion step (ours).
    Current,
    /// Pair weights corrected to zero first moment and identity second moment at every
    /// particle, solved on the current arrangement before every diffusion step to the given
    /// residual (ours; [`crate::sph_conduction::moment_weights`]).
    Moments(f64),
}

/// Options of the ELPMP scheme (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElpmpOptions {
    pub normalisation: Normalisation,
    pub h_factor: f64,
    pub q_cut: f64,
    pub mean: ConductivityMean,
    /// Pairs across an interface take the series conductivity of their depths.
    pub series_interface: bool,
    pub motion: Motion,
    /// How the motion reads the face velocities.
    pub interpolation: Interpolation,
    /// Jitter of the seeded positions.
    pub jitter: Jitter,
    /// What a step longer than the bounded limit does.
    pub over_limit: OverLimit,
}

impl Default for ElpmpOptions {
    fn default() -> Self {
        Self {
            normalisation: Normalisation::Fixed(1.1),
            h_factor: 1.2,
            q_cut: 0.1,
            mean: ConductivityMean::Harmonic,
            series_interface: false,
            motion: Motion::Closure {
                gain: 1.0,
                memory: 0.5,
                iterations: 8,
                tolerance: 0.03,
                at_interface: AtInterface::Free,
            },
            interpolation: Interpolation::Trilinear,
            jitter: Jitter::NONE,
            over_limit: OverLimit::Refuse,
        }
    }
}

impl ElpmpOptions {
    pub fn from_params(params: &Params) -> Result<Self, SchemeError> {
        let mut r = ParamReader::new("elpmp", params);
        let norm = r.choice("normalisation", &["fixed", "computed", "current", "moments"], 0)?;
        let c_n_given = r.has("c_n");
        let c_n = r.num("c_n", 1.1, |v| v > 0.0, "positive")?;
        if norm > 0 && c_n_given {
            return Err(SchemeError::BadParam {
                scheme: "elpmp".into(),
                key: "c_n".into(),
                msg: "is computed when normalisation is \"computed\", \"current\" or \"moments\"; remove it".into(),
            });
        }
        let moment_given = r.has("moment_tolerance");
        let moment_tolerance = r.num("moment_tolerance", 1e-6, |v| v > 0.0 && v <= 1e-3, "in (0, 1e-3]")?;
        if norm != 3 && moment_given {
            return Err(SchemeError::BadParam {
                scheme: "elpmp".into(),
                key: "moment_tolerance".into(),
                msg: "needs normalisation = \"moments\"".into(),
            });
        }
        let h_factor = r.num("h_factor", 1.2, |v| v > 0.0 && v <= 4.0, "in (0, 4]")?;
        let q_cut = r.num("q_cut", 0.1, |v| (0.0..1.0).contains(&v), "in [0, 1)")?;
        let mean = r.choice("conductivity_mean", &["harmonic", "arithmetic"], 0)?;
        let series_interface = r.choice("interface", &["harmonic", "series"], 0)? == 1;
        if series_interface && mean == 1 {
            return Err(SchemeError::BadParam {
                scheme: "elpmp".into(),
                key: "interface".into(),
                msg: "\"series\" sets the pair conductivity across an interface; it cannot go with conductivity_mean = \"arithmetic\"".into(),
            });
        }
        let motion = r.choice("motion", &["closure", "interpolated"], 0)?;
        let gain = r.num("closure_gain", 1.0, |v| (0.0..=1.5).contains(&v), "in [0, 1.5]")?;
        let memory = r.num("closure_memory", 0.5, |v| (0.0..1.0).contains(&v), "in [0, 1)")?;
        let iterations = r.num(
            "closure_iterations",
            8.0,
            |v| (1.0..=32.0).contains(&v) && v.fract() == 0.0,
            "a whole number in [1, 32]",
        )? as usize;
        let tolerance = r.num("closure_tolerance", 0.03, |v| v > 0.0 && v < 1.0, "in (0, 1)")?;
        let at_interface = [AtInterface::Free, AtInterface::Tangential]
            [r.choice("closure_at_interface", &["free", "tangential"], 0)?];
        let closure_keys =
            ["closure_gain", "closure_memory", "closure_iterations", "closure_tolerance", "closure_at_interface"];
        if motion == 1 && closure_keys.iter().any(|k| r.has(k)) {
            return Err(SchemeError::BadParam {
                scheme: "elpmp".into(),
                key: "motion".into(),
                msg: format!("{} need motion = \"closure\"", closure_keys.join(", ")),
            });
        }
        let over_limit =
            [OverLimit::Refuse, OverLimit::Subcycle][r.choice("over_limit", &["refuse", "subcycle"], 0)?];
        let interpolation = Interpolation::from_params(&mut r)?;
        let jitter = Jitter::from_params(&mut r)?;
        r.finish()?;
        Ok(Self {
            normalisation: match norm {
                0 => Normalisation::Fixed(c_n),
                1 => Normalisation::Computed,
                2 => Normalisation::Current,
                _ => Normalisation::Moments(moment_tolerance),
            },
            h_factor,
            q_cut,
            mean: if mean == 0 { ConductivityMean::Harmonic } else { ConductivityMean::Arithmetic },
            series_interface,
            motion: if motion == 0 {
                Motion::Closure { gain, memory, iterations, tolerance, at_interface }
            } else {
                Motion::Interpolated
            },
            interpolation,
            jitter,
            over_limit,
        })
    }
}

/// The ELPMP scheme.
pub struct Elpmp {
    opts: ElpmpOptions,
    mesh: Mesh,
    p: Particles,
    h: Vec<f64>,
    cn: Vec<f64>,
    /// Each particle's depth inside its phase [m] (series interface only; else empty).
    depth: Vec<f64>,
    plane: PlaneFraction,
    op: Operator,
    ws: Workspace,
    dt_limit: f64,
    work: Work,
    /// Diffusion steps the last step took ([`OverLimit`]).
    diffusion_steps: usize,
    /// Residual velocity u' [m/s].
    residual: Vec<[f64; 3]>,
    /// Mean volume sum of the initial arrangement.
    phi0: f64,
    /// Whether any material conducts (else the diffusion pass is skipped).
    conducts: bool,
    /// The corrected pair weights (`normalisation = "moments"` only).
    weights: Option<MomentWeights>,
    /// Whether the normalisation and the depths were computed on the particles' positions as
    /// they are, no particle having moved since ([`Self::follow_arrangement`] then has nothing
    /// to do but the moment weights' solve).
    followed: bool,
    /// Whether the closure's last check found every volume sum within its tolerance on the
    /// positions as they are (the check would find it again: it is skipped).
    settled: bool,
}

/// The moments of the corrected weights at every particle and the least and largest weight
/// factor ([`Elpmp::weight_moments`]).
pub type WeightMoments = (Vec<[f64; moment_weights::K]>, (f64, f64));

/// The most conjugate-gradient iterations one solve of the moment-corrected weights takes.
const MOMENT_ITERATIONS: usize = 2000;

impl Elpmp {
    pub fn new(problem: &Problem, params: &Params) -> Result<Self, SchemeError> {
        Self::with_options(problem, ElpmpOptions::from_params(params)?)
    }

    pub fn with_options(problem: &Problem, opts: ElpmpOptions) -> Result<Self, SchemeError> {
        let p = seed_jittered(problem, opts.jitter)?;
        for m in &problem.materials {
            if !(m.k >= 0.0 && m.rho > 0.0 && m.c > 0.0 && m.k.is_finite() && m.rho.is_finite() && m.c.is_finite()) {
                return Err(SchemeError::Setup(format!(
                    "material `{}` needs rho > 0, c > 0, k >= 0 (got rho {}, c {}, k {})",
                    m.name, m.rho, m.c, m.k
                )));
            }
        }
        let h: Vec<f64> = p.volume.iter().map(|v| opts.h_factor * v.cbrt()).collect();
        let hmax = h.iter().cloned().fold(0.0, f64::max);
        let ws = Workspace::new(problem.mesh.len, problem.mesh.bc, ThermalKernel::support(hmax))?;
        let conductivity: Vec<f64> = problem.materials.iter().map(|m| m.k).collect();
        let kernel_cn = match opts.normalisation {
            Normalisation::Fixed(c) => c,
            Normalisation::Computed | Normalisation::Current | Normalisation::Moments(_) => 1.0,
        };
        let weights = match opts.normalisation {
            Normalisation::Moments(tol) => Some(MomentWeights::new(p.len(), problem.mesh.bc, tol, MOMENT_ITERATIONS)),
            _ => None,
        };
        let kernel = ThermalKernel { c_n: kernel_cn, q_cut: opts.q_cut };
        let op = Operator::new(kernel, CloseRange::Cut, &conductivity, opts.mean);
        let op = if opts.series_interface { op.with_series_interface() } else { op };
        let mut s = Self {
            opts,
            mesh: problem.mesh.clone(),
            cn: vec![1.0; p.len()],
            depth: Vec::new(),
            plane: PlaneFraction::new(),
            p,
            h,
            op,
            ws,
            dt_limit: f64::INFINITY,
            work: Work::default(),
            diffusion_steps: 1,
            residual: Vec::new(),
            phi0: 1.0,
            conducts: problem.materials.iter().any(|m| m.k > 0.0),
            weights,
            followed: false,
            settled: false,
        };
        s.residual = vec![[0.0; 3]; s.p.len()];
        let phi = s.volume_sum();
        s.phi0 = phi.iter().sum::<f64>() / phi.len().max(1) as f64;
        if matches!(opts.normalisation, Normalisation::Computed | Normalisation::Current) {
            s.renormalise()?;
        }
        s.solve_weights()?;
        s.locate_interface();
        s.dt_limit = s.current_dt_limit();
        Ok(s)
    }

    /// `c_i = 3 / M_i` from the kernel's second moment on the current arrangement.
    fn renormalise(&mut self) -> Result<(), SchemeError> {
        let ones = vec![1.0; self.p.len()];
        let v = view(&self.p, &self.h, &ones, &[]);
        let m = self.op.second_moment(&mut self.ws, &v);
        self.normalise_by(&m)
    }

    /// `c_i = 3 / M_i` from second moments `m`; refused where a particle has no neighbour.
    fn normalise_by(&mut self, m: &[f64]) -> Result<(), SchemeError> {
        if let Some(bad) = m.iter().position(|&v| v.is_nan() || v <= 0.0) {
            return Err(SchemeError::Setup(format!("particle {bad} has no neighbour inside its support")));
        }
        self.cn = m.iter().map(|&v| 3.0 / v).collect();
        Ok(())
    }

    /// Before a diffusion step: the normalisation on the current arrangement and the
    /// interface's depths, as the options ask, in one pair pass where both are asked.
    fn follow_arrangement(&mut self) -> Result<(), SchemeError> {
        let current = self.opts.normalisation == Normalisation::Current;
        if self.followed {
            // the same positions: the same normalisation and depths, which are theirs alone
            return self.solve_weights();
        }
        self.followed = true;
        if current && self.op.series_interface() {
            let ones = vec![1.0; self.p.len()];
            let v = view(&self.p, &self.h, &ones, &[]);
            let (m, depth) = crate::phase_interface::second_moment_and_depths(&self.op, &mut self.ws, &v, &self.plane);
            self.depth = depth;
            return self.normalise_by(&m);
        }
        if current {
            // the exchange after it runs on these positions: its lists are these
            self.ws.keep_lists();
            self.renormalise()?;
        }
        self.locate_interface();
        self.solve_weights()
    }

    /// The moment-corrected weights on the current arrangement, from the last ones (no-op
    /// unless `normalisation = "moments"`). Its passes are not counted in [`Work`] (as the
    /// current normalisation's pass is not): their cost shows in the step's time.
    fn solve_weights(&mut self) -> Result<(), SchemeError> {
        let Some(w) = self.weights.as_mut() else { return Ok(()) };
        let v = view(&self.p, &self.h, &self.cn, &[]);
        w.solve(&self.op, &mut self.ws, &v).map(|_| ())
    }

    /// The pair pass of the diffusion on the current positions and temperatures (`t` in place
    /// of the particles' where given), with the corrected weights where asked.
    fn exchange(&mut self, t: Option<&[f64]>) -> PairSums {
        let base = view(&self.p, &self.h, &self.cn, &self.depth);
        let v = ParticleView { t: t.unwrap_or(base.t), ..base };
        match self.weights.as_mut() {
            Some(w) => w.pair_sums(&self.op, &mut self.ws, &v),
            None => self.op.pair_sums(&mut self.ws, &v),
        }
    }

    /// The particles' depths in their phases on the current arrangement (series interface).
    fn locate_interface(&mut self) {
        if !self.op.series_interface() {
            return;
        }
        let v = view(&self.p, &self.h, &self.cn, &[]);
        self.depth = crate::phase_interface::depths(&mut self.ws, &v, &self.plane);
    }

    pub fn particles(&self) -> &Particles {
        &self.p
    }

    /// Second moment `M_i` of the operator's kernel (including any normalisation) at every
    /// particle; 3 is exact.
    pub fn second_moment(&mut self) -> Vec<f64> {
        let view = view(&self.p, &self.h, &self.cn, &[]);
        match self.weights.as_mut() {
            Some(w) => w.moments(&self.op, &mut self.ws, &view).iter().map(|m| m[3]).collect(),
            None => self.op.second_moment(&mut self.ws, &view),
        }
    }

    /// The moments of the corrected weights at every particle (`m_a` and the second moment's
    /// trace `M_a`: zero and 3 when exact) and the range of the weight factors `exp(s_ab)`;
    /// `None` unless `normalisation = "moments"`.
    pub fn weight_moments(&mut self) -> Option<WeightMoments> {
        let v = view(&self.p, &self.h, &self.cn, &[]);
        let w = self.weights.as_mut()?;
        let m = w.moments(&self.op, &mut self.ws, &v);
        Some((m, w.factor_range(&self.op, &mut self.ws, &v)))
    }

    /// `phi_i = sum_j V_j W_ij` at the current positions (1 when consistent with Eq. 2).
    pub fn volume_sum(&mut self) -> Vec<f64> {
        let v = view(&self.p, &self.h, &self.cn, &[]);
        Operator::volume_sum(&mut self.ws, &v)
    }

    /// `dT_i/dt` [K/s] of the diffusion operator applied to the field `t` on the current
    /// particle positions (for consistency studies).
    pub fn diffusion_rate(&mut self, t: &[f64]) -> Vec<f64> {
        assert_eq!(t.len(), self.p.len());
        let sums = self.exchange(Some(t));
        sums.heat.iter().zip(&self.p.heat_capacity).map(|(q, c)| q / c).collect()
    }

    fn current_dt_limit(&mut self) -> f64 {
        let sums = self.exchange(None);
        sums.bounded_dt(&self.p.heat_capacity)
    }

    /// `X += dt U` with `U = u_bar + u'`: the interpolated velocity by the explicit midpoint
    /// rule plus the carried residual `beta u'^(n-1)` gives predicted positions; the closure
    /// then pushes them by `kappa h G` evaluated where they are, until every `|phi - phi_0|` is
    /// within the tolerance or `iterations` pushes are spent, and the pushes over `dt` join
    /// `u'^n` (see the module doc). Returns whether any particle moved.
    fn move_particles(&mut self, flow: &Flow, dt: f64) -> bool {
        let (gain, memory, iterations, tolerance, at_interface) = match self.opts.motion {
            Motion::Closure { gain, memory, iterations, tolerance, at_interface } => {
                (gain, memory, iterations, tolerance, at_interface)
            }
            Motion::Interpolated => (0.0, 0.0, 0, 0.0, AtInterface::Free),
        };
        let t = self.ws.profile.stamp();
        let mut moved =
            advect_midpoint(&self.mesh, flow, dt, &mut self.p, &mut self.residual, memory, self.opts.interpolation);
        self.ws.profile.since("motion", Part::Whole, t);
        self.settled &= !moved;
        for _ in 0..iterations {
            if self.settled {
                break;
            }
            let phi = self.volume_sum();
            let pressure: Vec<f64> = phi.iter().map(|v| v - self.phi0).collect();
            if pressure.iter().all(|p| p.abs() <= tolerance) {
                self.settled = true;
                break;
            }
            moved = true;
            let v = view(&self.p, &self.h, &self.cn, &[]);
            let g = Operator::consistency_push(&mut self.ws, &v, &pressure, at_interface == AtInterface::Tangential);
            let t = self.ws.profile.stamp();
            let p = &mut self.p;
            for (i, (gi, res)) in g.iter().zip(self.residual.iter_mut()).enumerate() {
                let s = gain * self.h[i];
                p.x[i] = self.mesh.wrap(0, p.x[i] + s * gi[0]);
                p.y[i] = self.mesh.wrap(1, p.y[i] + s * gi[1]);
                p.z[i] = self.mesh.wrap(2, p.z[i] + s * gi[2]);
                for (r, ga) in res.iter_mut().zip(gi) {
                    *r += s * ga / dt;
                }
            }
            self.ws.profile.since("closure moves", Part::Whole, t);
        }
        moved
    }
}

fn view<'a>(p: &'a Particles, h: &'a [f64], cn: &'a [f64], depth: &'a [f64]) -> ParticleView<'a> {
    ParticleView { x: &p.x, y: &p.y, z: &p.z, t: &p.t, volume: &p.volume, h, cn, phase: &p.phase, depth }
}

impl Transport for Elpmp {
    fn name(&self) -> &'static str {
        "elpmp"
    }

    /// With the computed normalisation the operator is exact for quadratics on the initial
    /// lattice, and the step (dt proportional to dx^2) is second order in dx. With a fixed
    /// `c_n` the operator returns `M/3 != 1` times the Laplacian whatever dx: order 0.
    fn formal_order(&self) -> f64 {
        match self.opts.normalisation {
            Normalisation::Computed | Normalisation::Current | Normalisation::Moments(_) => 2.0,
            Normalisation::Fixed(_) => 0.0,
        }
    }

    /// The bounded limit of the last diffusion step; unlimited where the diffusion subcycles
    /// (`over_limit = "subcycle"`), every step then being bounded.
    fn stable_dt(&self, _flow: &Flow) -> f64 {
        match self.opts.over_limit {
            OverLimit::Refuse => self.dt_limit,
            OverLimit::Subcycle => f64::INFINITY,
        }
    }

    fn diffusion_substeps(&self) -> Option<usize> {
        (self.opts.over_limit == OverLimit::Subcycle).then_some(self.diffusion_steps)
    }

    fn advance(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        crate::in_pool(|| {
            let moved = self.move_particles(flow, dt);
            self.followed &= !moved;
            if !self.conducts {
                self.work = Work::default();
                return Ok(());
            }
            self.follow_arrangement()?;
            // on an arrangement that did not move, every exchange keeps its lists for the
            // next, which takes them while no particle moves (the same lists, the same sums)
            if !moved {
                self.ws.keep_lists();
            }
            let mut sums = self.exchange(None);
            let limit = sums.bounded_dt(&self.p.heat_capacity);
            let n = self.opts.over_limit.steps(dt, limit, "elpmp")?;
            self.dt_limit = limit;
            self.diffusion_steps = n;
            // the conductances depend on the positions alone, so every step of `dt / n` is
            // within the same limit; the second pass keeps its lists for the ones after it
            // (the same positions)
            let dt_n = dt / n as f64;
            let mut pairs = 0;
            for k in 0..n {
                if k > 0 {
                    if k + 1 < n || !moved {
                        self.ws.keep_lists();
                    }
                    sums = self.exchange(None);
                }
                pairs += sums.pairs;
                let t = self.ws.profile.stamp();
                sums.apply(&mut self.p.t, &self.p.heat_capacity, dt_n);
                self.ws.profile.since("update", Part::Whole, t);
            }
            self.work = Work { pairs, cell_updates: 0 };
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

    fn volume_sums(&mut self) -> Option<Vec<f64>> {
        Some(self.volume_sum())
    }

    /// The particles in their order, their smoothing lengths, normalisations, depths and
    /// residual velocities, the stable step of the last pass, the initial mean volume sum and
    /// the last step's work; the workspace's neighbour lists are built anew from the positions
    /// at every pass.
    fn state(&self) -> Option<State> {
        let state = particle_state(self.name(), &self.p);
        // the multipliers the next solve starts from (`normalisation = "moments"`)
        let state = match &self.weights {
            Some(w) => state.real("moment_mu", w.mu.iter().flatten().copied().collect::<Vec<f64>>()),
            None => state,
        };
        Some(
            state
                .real("h", self.h.clone())
                .real("cn", self.cn.clone())
                .real("depth", self.depth.clone())
                .real("residual", flatten3(&self.residual))
                .real("dt_limit", [self.dt_limit])
                .real("phi0", [self.phi0])
                .count("work", [self.work.pairs, self.work.cell_updates]),
        )
    }

    fn restore(&mut self, mut s: State) -> Result<(), SchemeError> {
        s.expect(self.name())?;
        let n = self.p.len();
        let p = restore_particles(&mut s, n)?;
        let h = s.take_reals("h", Some(n))?;
        let cn = s.take_reals("cn", Some(n))?;
        let depth = s.take_reals("depth", None)?;
        if !(depth.is_empty() || depth.len() == n) {
            return Err(SchemeError::Setup(format!("state of `elpmp`: {} depths for {n} particles", depth.len())));
        }
        let residual = unflatten3(&s.take_reals("residual", Some(3 * n))?);
        let (dt_limit, phi0) = (s.take_real("dt_limit")?, s.take_real("phi0")?);
        let work = s.take_counts("work", Some(2))?;
        if let Some(w) = self.weights.as_mut() {
            let k = moment_weights::K;
            let mu = s.take_reals("moment_mu", Some(k * n))?;
            w.mu = mu.chunks_exact(k).map(|c| std::array::from_fn(|j| c[j])).collect();
        }
        (self.p, self.h, self.cn, self.depth, self.residual, self.dt_limit, self.phi0) =
            (p, h, cn, depth, residual, dt_limit, phi0);
        self.work = Work { pairs: work[0], cell_updates: work[1] };
        // what depends on the positions alone is computed again at the next step
        (self.followed, self.settled) = (false, false);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
