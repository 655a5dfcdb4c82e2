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
use crate::particles::{advect_midpoint, particle_state, restore_particles, seed_jittered, Jitter, Particles};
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
        let mut moved = advect_midpoint(&self.mesh, flow, dt, &mut self.p, &mut self.residual, memory);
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
mod tests {
    use super::*;
    use crate::mesh::Boundary;
    use crate::{Material, Param};
    use std::sync::Arc;

    fn lattice_problem(n: usize) -> Problem {
        let mesh = Mesh::new([n, n, 3], [1.0, 1.0, 3.0 / n as f64], [Boundary::Periodic; 3]).unwrap();
        Problem {
            mesh,
            materials: vec![Material { name: "m".into(), rho: 1.0, k: 1.0, c: 1.0 }],
            phase: Arc::new(|_| 0),
            initial_t: Arc::new(|p| p[0] * p[0]),
            n_pc: 1,
            bounds: (0.0, 1.0),
            vof: None,
        }
    }

    /// Second moment of the kernel on a cubic lattice at h = 1.2 dx, by explicit shells:
    /// `M = sum_shells count r^2 (-g(r/h)) / (pi h^5)` (dx = 1).
    fn shell_moment(eta2: f64) -> f64 {
        let h: f64 = 1.2;
        let shells = [(1.0, 6.0), (2.0, 12.0), (3.0, 8.0), (4.0, 6.0), (5.0, 24.0)];
        shells
            .iter()
            .map(|&(r2, n): &(f64, f64)| {
                let q = r2.sqrt() / h;
                let g = if q < 1.0 { -3.0 + 2.25 * q } else { -0.75 * (2.0 - q).powi(2) / q };
                n * r2 * (-g) / (std::f64::consts::PI * h.powi(5)) * r2 / (r2 + eta2 * h * h)
            })
            .sum()
    }

    /// On a cubic lattice at h = 1.2 dx the cut kernel with c_n = 1 returns M/3 = 0.9817 of the
    /// Laplacian; the eta^2 = 0.01 h^2 regularised textbook form returns 0.9734
    /// (docs/paper-notes.md §17); the computed normalisation makes it exact.
    #[test]
    fn lattice_second_moment() {
        let prob = lattice_problem(12);
        let mut params = Params::new();
        params.insert("c_n".into(), Param::Num(1.0));
        let mut e = Elpmp::new(&prob, &params).unwrap();
        let m = e.second_moment();
        assert!((m[0] - shell_moment(0.0)).abs() < 1e-12, "{} vs {}", m[0], shell_moment(0.0));
        assert!((m[0] / 3.0 - 0.9817).abs() < 1e-4);
        assert!(m.iter().all(|v| (v - m[0]).abs() < 1e-12 * m[0]));
        let eta = Operator::new(ThermalKernel::TEXTBOOK, CloseRange::Eta2(0.01), &[1.0], ConductivityMean::Harmonic);
        let v = view(&e.p, &e.h, &e.cn, &[]);
        let me = eta.second_moment(&mut e.ws, &v);
        assert!((me[0] - shell_moment(0.01)).abs() < 1e-12);
        assert!((me[0] / 3.0 - 0.9734).abs() < 1e-4, "{}", me[0] / 3.0);
        let mut params = Params::new();
        params.insert("normalisation".into(), Param::Text("computed".into()));
        let mut e = Elpmp::new(&prob, &params).unwrap();
        assert!(e.second_moment().iter().all(|v| (v / 3.0 - 1.0).abs() < 1e-12));
    }

    #[test]
    fn rejects_unknown_and_conflicting_params() {
        let prob = lattice_problem(6);
        let mut params = Params::new();
        params.insert("cn".into(), Param::Num(1.0));
        let e = Elpmp::new(&prob, &params).err().unwrap().to_string();
        assert!(e.contains("unknown parameter `cn`"), "{e}");
        let mut params = Params::new();
        params.insert("normalisation".into(), Param::Text("computed".into()));
        params.insert("c_n".into(), Param::Num(1.0));
        assert!(Elpmp::new(&prob, &params).is_err());
        let mut params = Params::new();
        params.insert("c_n".into(), Param::Num(-1.0));
        assert!(Elpmp::new(&prob, &params).err().unwrap().to_string().contains("c_n"));
    }

    /// `jitter` and `seed` reach the seeding: the particles move off the lattice and the
    /// scheme still runs; a jitter outside `[0, 0.5)` is a bad parameter.
    #[test]
    fn jitter_moves_the_seeded_particles() {
        let prob = lattice_problem(6);
        let lattice = Elpmp::new(&prob, &Params::new()).unwrap();
        let mut params = Params::new();
        params.insert("jitter".into(), Param::Num(0.2));
        params.insert("seed".into(), Param::Num(4.0));
        let mut e = Elpmp::new(&prob, &params).unwrap();
        let moved = e.p.x.iter().zip(&lattice.p.x).filter(|(a, b)| a != b).count();
        assert_eq!(moved, e.p.len());
        let flow = Flow::at_rest(&prob.mesh);
        let dt = e.stable_dt(&flow);
        assert!(dt.is_finite() && dt > 0.0);
        e.advance(&flow, dt).unwrap();
        params.insert("jitter".into(), Param::Num(0.5));
        match Elpmp::new(&prob, &params) {
            Err(SchemeError::BadParam { key, .. }) => assert_eq!(key, "jitter"),
            other => panic!("jitter 0.5: {:?}", other.err()),
        }
    }

    /// A step above the bounded limit is refused.
    #[test]
    fn refuses_unstable_step() {
        let prob = lattice_problem(6);
        let mut e = Elpmp::new(&prob, &Params::new()).unwrap();
        let flow = Flow::at_rest(&prob.mesh);
        let lim = e.stable_dt(&flow);
        assert!(lim.is_finite() && lim > 0.0);
        assert!(matches!(e.advance(&flow, 1.01 * lim), Err(SchemeError::Unstable { .. })));
        assert!(e.advance(&flow, 0.99 * lim).is_ok());
    }

    /// `over_limit = "subcycle"`: a step of 3.5 bounded limits is taken as 4 diffusion steps on
    /// particles at rest, the same bits as four steps of a quarter each by a scheme that
    /// refuses; it stays bounded and conserves the heat to round-off, reports its 4 steps, and
    /// refuses nothing (its stable step is unlimited).
    #[test]
    fn subcycled_step_is_the_short_steps_bit_for_bit() {
        let prob = lattice_problem(8);
        let kv = [("normalisation", "current"), ("motion", "interpolated")];
        let mut refusing = Elpmp::new(&prob, &params(&kv)).unwrap();
        let mut sub = Elpmp::new(&prob, &params(&[kv[0], kv[1], ("over_limit", "subcycle")])).unwrap();
        let flow = Flow::at_rest(&prob.mesh);
        let lim = refusing.stable_dt(&flow);
        assert!(lim.is_finite() && lim > 0.0);
        assert_eq!(sub.stable_dt(&flow), f64::INFINITY);
        assert_eq!(sub.diffusion_substeps(), Some(1));
        assert_eq!(refusing.diffusion_substeps(), None);
        let e0 = crate::compensated_sum(sub.p.t.iter().zip(&sub.p.heat_capacity).map(|(t, c)| t * c));
        let dt = 3.5 * lim;
        assert!(matches!(refusing.advance(&flow, dt), Err(SchemeError::Unstable { .. })));
        let mut refusing = Elpmp::new(&prob, &params(&kv)).unwrap();
        for _ in 0..4 {
            refusing.advance(&flow, dt / 4.0).unwrap();
        }
        sub.advance(&flow, dt).unwrap();
        assert_eq!(sub.diffusion_substeps(), Some(4));
        assert_eq!(sub.work().pairs, 4 * refusing.work().pairs);
        let bits = |e: &Elpmp| e.p.t.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&sub), bits(&refusing));
        let (lo, hi) = sub.p.t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| (a.min(t), b.max(t)));
        assert!(lo >= 0.0 && hi <= 1.0, "T in [{lo}, {hi}]");
        let e1 = crate::compensated_sum(sub.p.t.iter().zip(&sub.p.heat_capacity).map(|(t, c)| t * c));
        assert!((e1 - e0).abs() <= 1e-13 * e0.abs(), "{e0} -> {e1}");
    }

    /// How many steps a step over the limit takes: one within it, the fewest that fit beyond
    /// it, never more than `MAX_SUBCYCLE`; a refusing scheme and a limit of zero or NaN refuse.
    #[test]
    fn over_limit_takes_the_fewest_bounded_steps() {
        use crate::sph_conduction::MAX_SUBCYCLE;
        let s = OverLimit::Subcycle;
        assert_eq!(s.steps(1.0, 1.0, "x").unwrap(), 1);
        assert_eq!(s.steps(1.0, f64::INFINITY, "x").unwrap(), 1);
        for (dt, lim) in [(1.0, 0.3), (2.0, 1.0), (0.7, 0.1), (1.0, 1.0 / 3.0), (5.0, 0.0051)] {
            let n = s.steps(dt, lim, "x").unwrap();
            assert!(dt / n as f64 <= lim && dt / (n - 1) as f64 > lim, "dt {dt} limit {lim}: {n}");
        }
        assert!(matches!(OverLimit::Refuse.steps(1.01, 1.0, "x"), Err(SchemeError::Unstable { .. })));
        assert!(OverLimit::Refuse.steps(1.0, 1.0, "x").is_ok());
        assert!(s.steps(1.0, 0.0, "x").is_err() && s.steps(1.0, f64::NAN, "x").is_err());
        assert_eq!(s.steps(1.0, 1.0 / MAX_SUBCYCLE as f64, "x").unwrap(), MAX_SUBCYCLE);
        let e = s.steps(1.0, 0.99 / MAX_SUBCYCLE as f64, "elpmp").unwrap_err().to_string();
        assert!(e.contains("elpmp") && e.contains("at most 1000"), "{e}");
    }

    fn params(pairs: &[(&str, &str)]) -> Params {
        let mut p = Params::new();
        for (k, v) in pairs {
            p.insert(k.to_string(), Param::Text(v.to_string()));
        }
        p
    }

    /// On one phase no pair crosses an interface: the series variant is the current one, bit
    /// for bit, through steps of a sheared flow. On two phases it is not.
    #[test]
    fn series_interface_changes_nothing_in_one_phase() {
        let run = |two_phases: bool, series: bool| {
            let mut prob = lattice_problem(12);
            if two_phases {
                prob.materials.push(Material { name: "w".into(), rho: 800.0, k: 20.0, c: 4.0 });
                prob.phase = Arc::new(|p| usize::from(p[0] > 0.5));
            }
            let mut kv = vec![("normalisation", "current"), ("motion", "interpolated")];
            if series {
                kv.push(("interface", "series"));
            }
            let mut e = Elpmp::new(&prob, &params(&kv)).unwrap();
            let mut flow = Flow::at_rest(&prob.mesh);
            flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 6.0));
            for _ in 0..3 {
                let dt = 0.5 * e.stable_dt(&flow);
                e.advance(&flow, dt).unwrap();
            }
            e.samples().t.iter().map(|t| t.to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(run(false, true), run(false, false));
        assert_ne!(run(true, true), run(true, false));
    }
    /// On an arrangement that the flow does not move, a step reuses what depends on the
    /// positions alone (the normalisation, the depths, the neighbour lists): the bits of a
    /// scheme that computes them all again at every step (restored from the last state into
    /// a new one, whose workspace holds nothing), and after the second step no list is built.
    /// In a flow that moves, every step builds its lists.
    #[test]
    fn a_still_arrangement_reuses_its_lists_and_changes_no_bit() {
        let lists_secs = |e: &mut Elpmp| {
            let rows = e.profile().unwrap().rows().to_vec();
            rows.iter().filter(|r| r.part == Part::Lists).map(|r| r.secs).sum::<f64>()
        };
        for kv in [
            vec![("normalisation", "fixed"), ("motion", "interpolated")],
            vec![("normalisation", "current")],
            vec![("normalisation", "current"), ("motion", "interpolated"), ("interface", "series")],
            vec![("normalisation", "current"), ("motion", "interpolated"), ("over_limit", "subcycle")],
        ] {
            let mut prob = lattice_problem(12);
            prob.materials.push(Material { name: "w".into(), rho: 800.0, k: 20.0, c: 4.0 });
            prob.phase = Arc::new(|p| usize::from(p[0] > 0.5));
            let still = Flow::at_rest(&prob.mesh);
            let mut e = Elpmp::new(&prob, &params(&kv)).unwrap();
            let mut fresh = Elpmp::new(&prob, &params(&kv)).unwrap();
            // a step over the bounded limit where the diffusion subcycles
            let dt = if kv.contains(&("over_limit", "subcycle")) { 2.5 } else { 0.5 } * e.dt_limit;
            for step in 0..4 {
                if step == 2 {
                    e.profile().unwrap().start();
                }
                e.advance(&still, dt).unwrap();
                let mut again = Elpmp::new(&prob, &params(&kv)).unwrap();
                again.restore(fresh.state().unwrap()).unwrap();
                again.advance(&still, dt).unwrap();
                fresh = again;
                let (t, t_fresh) = (e.samples().t, fresh.samples().t);
                let moved = t.iter().zip(t_fresh).position(|(a, b)| a.to_bits() != b.to_bits());
                assert_eq!(moved, None, "{kv:?}: step {step} on kept lists moved this particle's temperature");
                assert_eq!(e.work().pairs, fresh.work().pairs, "{kv:?}: step {step}");
            }
            assert!(e.diffusion_steps > 1 || !kv.contains(&("over_limit", "subcycle")), "{kv:?} did not subcycle");
            assert_eq!(lists_secs(&mut e), 0.0, "{kv:?}: lists built on a still arrangement");
            // a sheared flow moves the particles: every step builds its lists
            let mut flow = Flow::at_rest(&prob.mesh);
            flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 6.0));
            e.profile().unwrap().start();
            e.advance(&flow, 0.5 * e.stable_dt(&flow).min(e.dt_limit)).unwrap();
            assert!(lists_secs(&mut e) > 0.0, "{kv:?}: no list built after the particles moved");
        }
    }

    /// The profile times every phase of the step and changes nothing it times: steps with it
    /// on give the same bits as steps with it off; its pairs are the steps' pairs; a profile
    /// left off times nothing.
    #[test]
    fn profile_names_the_phases_and_changes_no_bit() {
        let run = |profiled: bool| {
            let prob = lattice_problem(10);
            let mut e = Elpmp::new(&prob, &params(&[("normalisation", "current")])).unwrap();
            if profiled {
                e.profile().unwrap().start();
            }
            let mut flow = Flow::at_rest(&prob.mesh);
            flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 5.0));
            let mut pairs = 0;
            for _ in 0..3 {
                let dt = 0.5 * e.stable_dt(&flow);
                e.advance(&flow, dt).unwrap();
                pairs += e.work().pairs;
            }
            let t: Vec<u64> = e.samples().t.iter().map(|t| t.to_bits()).collect();
            (t, pairs, e.profile().unwrap().clone())
        };
        let (t_on, pairs, prof) = run(true);
        let (t_off, _, off) = run(false);
        assert_eq!(t_on, t_off, "profiling moved a temperature");
        assert!(off.rows().is_empty(), "an unstarted profile timed {:?}", off.rows());
        let labels: Vec<String> = prof.rows().iter().map(|r| r.label()).collect();
        for want in [
            "motion",
            "volume sum: pairs",
            "second moment: lists",
            "exchange: bin",
            "exchange: lists",
            "exchange: pairs",
            "update",
        ] {
            assert!(labels.iter().any(|l| l == want), "no `{want}` in {labels:?}");
        }
        let exchange = prof.rows().iter().find(|r| r.label() == "exchange: pairs").unwrap();
        assert_eq!(exchange.pairs, pairs, "the profile's exchange pairs are not the steps' pairs");
        assert!(prof.rows().iter().all(|r| r.secs >= 0.0 && r.secs.is_finite()));
    }

    /// A box of `n x n x nz` cells with the given boundaries, particles jittered by `jitter`
    /// of the spacing, with the given normalisation; two phases split at x = 0.43 if asked.
    fn jittered(n: [usize; 3], bc: [Boundary; 3], jitter: f64, norm: &str, two_phase: bool) -> Elpmp {
        let len = n.map(|c| c as f64 / n[0] as f64);
        let mesh = Mesh::new(n, len, bc).unwrap();
        let materials = vec![
            Material { name: "a".into(), rho: 1.0, k: 1.0, c: 1.0 },
            Material { name: "b".into(), rho: 2.0, k: 3.0, c: 0.5 },
        ];
        let prob = Problem {
            mesh,
            materials,
            phase: if two_phase { Arc::new(|p| usize::from(p[0] > 0.43)) } else { Arc::new(|_| 0) },
            initial_t: Arc::new(|p| 300.0 + 10.0 * (3.0 * p[0]).sin() * (1.0 + p[1])),
            n_pc: 1,
            bounds: (290.0, 320.0),
            vof: None,
        };
        let mut params = Params::new();
        params.insert("normalisation".into(), Param::Text(norm.into()));
        params.insert("motion".into(), Param::Text("interpolated".into()));
        if jitter > 0.0 {
            params.insert("jitter".into(), Param::Num(jitter));
        }
        if norm == "moments" {
            params.insert("moment_tolerance".into(), Param::Num(1e-10));
        }
        Elpmp::new(&prob, &params).unwrap()
    }

    /// The moment-corrected weights on jittered particles (jitter 0.3, walls on every axis):
    /// every particle's first moment vanishes and its second moment's trace is 3 to the
    /// solve's tolerance (1e-10 here), so away from the walls (whose mirror images see the even extension,
    /// not the field) the operator returns zero for a linear field and the exact Laplacian of
    /// an isotropic quadratic. The current normalisation, on the same particles, leaves the
    /// first moment: its error on the linear field is of order `jitter / h`.
    #[test]
    fn moment_weights_are_exact_for_linear_and_isotropic_fields_on_jittered_particles() {
        let walls = [Boundary::Wall; 3];
        let linear: fn([f64; 3]) -> f64 = |p| p[0] + 2.0 * p[1] - p[2];
        let quad: fn([f64; 3]) -> f64 = |p| (p[0] - 0.3).powi(2) + (p[1] - 0.6).powi(2) + p[2] * p[2];
        let mut worst = Vec::new();
        for norm in ["moments", "current"] {
            let mut e = jittered([12; 3], walls, 0.3, norm, false);
            if norm == "moments" {
                let (m, least) = e.weight_moments().unwrap();
                let h = e.h[0];
                let res = m.iter().fold(0.0f64, |w, m| {
                    w.max((m[0].abs().max(m[1].abs()).max(m[2].abs())) * h).max((m[3] - 3.0).abs())
                });
                assert!(res <= 1e-10, "largest moment residual {res:.3e}");
                // positive by construction; how far they move from the kernel's is the check
                // (measured 0.262 to 4.78; bounds with a factor of about 2 on each side)
                assert!(least.0 > 0.1 && least.1 < 10.0, "weight factors {least:?}");
            }
            let reach = 2.0 * e.h[0] + 1e-9;
            let at = |e: &Elpmp, i: usize| [e.p.x[i], e.p.y[i], e.p.z[i]];
            let inner: Vec<usize> =
                (0..e.p.len()).filter(|&i| at(&e, i).iter().all(|&c| c > reach && c < 1.0 - reach)).collect();
            assert!(inner.len() > 100, "{} particles away from the walls", inner.len());
            let mut errs = [0.0f64; 2];
            let fields = [(linear, 0.0), (quad, 6.0)];
            for (err, (f, exact)) in errs.iter_mut().zip(fields) {
                let t: Vec<f64> = (0..e.p.len()).map(|i| f(at(&e, i))).collect();
                let rate = e.diffusion_rate(&t);
                *err = inner.iter().map(|&i| (rate[i] - exact).abs()).fold(0.0, f64::max);
            }
            worst.push(errs);
        }
        // the residual's share: 2 |grad T| (1e-10 / h) with |grad T| <= 2.5, h = 0.1 m, so 5e-9
        assert!(worst[0][0] < 1e-8, "moments: linear field, largest rate {:.3e}", worst[0][0]);
        assert!(worst[0][1] < 1e-8, "moments: isotropic quadratic, largest error {:.3e} of 6", worst[0][1]);
        assert!(
            worst[1][0] > 1.0,
            "current: linear field, largest rate {:.3e}, expected of order jitter / h",
            worst[1][0]
        );
    }

    /// The corrected weights keep the heat's pair antisymmetry: with two phases, unequal
    /// densities, jittered particles and walls, a step changes the total heat by round-off
    /// only and keeps every temperature inside the initial range; the step's bits do not
    /// depend on the number of threads.
    #[test]
    fn moment_weights_conserve_and_bound_whatever_the_threads() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let bc = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];
                let mut e = jittered([12, 12, 3], bc, 0.2, "moments", true);
                let energy = |e: &Elpmp| e.p.t.iter().zip(&e.p.heat_capacity).map(|(t, c)| t * c).sum::<f64>();
                let (lo, hi) = e.p.t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &t| (l.min(t), h.max(t)));
                let before = energy(&e);
                let flow = Flow::at_rest(&e.mesh);
                let dt = e.stable_dt(&flow);
                for _ in 0..5 {
                    e.advance(&flow, dt).unwrap();
                }
                let change = (energy(&e) - before).abs() / before.abs();
                assert!(change < 1e-13, "relative heat change {change:.3e}");
                assert!(e.p.t.iter().all(|&t| t >= lo && t <= hi), "a temperature left [{lo}, {hi}]");
                e.p.t.clone()
            })
        };
        let (one, two) = (run(1), run(2));
        assert!(one.iter().zip(&two).all(|(a, b)| a.to_bits() == b.to_bits()), "1 and 2 threads differ");
    }

    /// The moment weights' solve is profiled pass by pass and changes no bit for it: its
    /// conjugate gradients count one pass over the listed pairs per iteration, its exchange
    /// one.
    #[test]
    fn the_moment_solve_is_profiled_and_changes_no_bit() {
        let run = |profiled: bool| {
            let bc = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];
            let mut e = jittered([10, 10, 3], bc, 0.2, "moments", true);
            if profiled {
                e.profile().unwrap().start();
            }
            // jittered particles moved by a shear: a solve of more than one Newton step a step
            let mut flow = Flow::at_rest(&e.mesh);
            flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.05 * (i as f64 - 5.0));
            let dt = 0.5 * e.stable_dt(&flow);
            e.advance(&flow, dt).unwrap();
            let w = e.weights.as_ref().unwrap();
            let listed = w.pairs.len() as u64;
            (e.p.t.iter().map(|t| t.to_bits()).collect::<Vec<_>>(), w.iterations as u64, listed, e.ws.profile.clone())
        };
        let (t_on, iterations, listed, prof) = run(true);
        let (t_off, ..) = run(false);
        assert_eq!(t_on, t_off, "profiling moved a temperature");
        let pairs = |label: &str| prof.rows().iter().find(|r| r.label() == label).map(|r| r.pairs);
        assert!(iterations > 0, "the solve took no iteration");
        assert_eq!(pairs("moment conjugate gradients: pairs"), Some(iterations * listed));
        assert_eq!(pairs("moment exchange: pairs"), Some(listed));
        for want in ["moment residual: pairs", "moment Newton weights and blocks: pairs"] {
            assert!(pairs(want).is_some_and(|p| p > 0 && p % listed == 0), "{want}: {:?}", prof.rows());
        }
    }
}
