//! Heat carried by the two-phase flow: the temperature of a finite volume whose heat capacity
//! moves with the interface, transported with the VOF's own phase-volume fluxes so that the
//! heat of each phase goes where its volume goes. It is the finite volumes' `form = "vof"`
//! ([`VofForm`], a [`Transport`] scheme like any other): built where the problem's phase moves
//! with a two-phase flow ([`Problem::vof`]), it takes each step of the flow from the
//! [`PhaseStep`] the step's [`Flow`] carries.
//!
//! # Equations
//!
//! `f` is the volume fraction of fluid 1 (the inner fluid), `T` [K] the cell temperature,
//! `C(f) = (rho c)_2 + ((rho c)_1 - (rho c)_2) f` [J/(m^3 K)] the cell's heat capacity per
//! volume and `E = C T` its heat content per volume. One step follows the sweeps of the VOF step
//! ([`super::vof`]) that moved `f^n` to `f^{n+1}`: with `w_i = u_a(i) dt / h` the volume
//! crossing the low face of cell `i` in the sweep along axis `a` (cell units), `Phi_i` the part
//! of it that is fluid 1 (recorded by the VOF sweep) and `Psi_i = w_i - Phi_i` the part that is
//! fluid 2, the face carries the heat
//!
//! ```text
//! Q_i = ((rho c)_1 Phi_i + (rho c)_2 Psi_i) T_f(i)
//! ```
//!
//! and the sweep updates
//!
//! ```text
//! E_i <- E_i + Q_i - Q_{i+e_a} + K_i T^n_i (w_{i+e_a} - w_i),    K_i = (rho c)_1 if c_i else (rho c)_2
//! T_i <- E_i / C(f_i after the sweep)
//! ```
//!
//! the heat analogue of Weymouth & Yue's dilatation term, with their cell-centred indicator
//! `c_i = f^n_i > 1/2` and the step's starting temperature `T^n`, so that summed over the
//! sweeps of a step the dilatation terms are `K_i T^n_i dt (div u)_i`: zero for a discretely
//! divergence-free flow. The face fluxes telescope, so the total heat `sum E h^d` changes only by
//! the projection's divergence tolerance and round-off. (With the temperature of the current
//! sweep in the dilatation term instead, the single-vortex test's heat drifted by 7.1e-7 over
//! the run, against 1.3e-16 with `T^n`, at the same bounds.) The capacities follow the fractions the
//! VOF computed between its sweeps (replayed with [`vof::replay`], bit for bit; a step whose
//! replayed fractions differ from the flow's `f^{n+1}` is refused as not the flow's step).
//!
//! The phase split of the flux is geometric, so a hot gas bubble gives the liquid the heat of
//! the gas volume that crosses, not the heat of a liquid volume at the gas temperature.
//!
//! # Face temperatures
//!
//! `T_f` is the mean temperature of the volume that crosses the face in the sweep, from the
//! cells upstream (`U`), donor (`C`, upwind of the face) and downstream (`D`) along the axis,
//! `C_w = |w|` the face's Courant number (mirror images at walls, as the VOF's stencils):
//!
//! - `upwind`: `T_C` (first order; the donor-cell fluxes of NGA2's two-phase scalars);
//! - `quick`: the mean over the swept part of the donor cell of QUICK's parabola (the one
//!   whose averages over `U`, `C`, `D` are theirs), `T_C + (1 - C_w)(T_D - T_U)/4 +
//!   ((T_D + T_U)/2 - T_C)(1/6 - C_w/2 + C_w^2/3)`: the finite volumes' QUICK face
//!   (`5/6 T_C + 1/3 T_D - 1/6 T_U`) at `C_w -> 0`, and with the time integral of the swept
//!   volume, which a one-step sweep needs (Leonard's QUICKEST in the cell-average form; the
//!   sweeps' forward-Euler steps with the instantaneous face value would be unstable);
//! - `bquick`: `quick`, with both faces (along the sweep's axis) of every cell that the sweep
//!   leaves outside the bounds switched to `upwind` and the sweep redone, until no cell is
//!   outside or no face is left to switch (Herrmann, Blanquart & Raman 2006); the bounds are
//!   the initial temperatures' range;
//! - `vanleer`: `T_C + psi(r) (1 - C_w)(T_D - T_C) / 2`, `r = (T_C - T_U)/(T_D - T_C)`,
//!   `psi = (r + |r|)/(1 + |r|)` (van Leer 1974), the TVD limited Lax–Wendroff face.
//!
//! Conduction follows the advection, explicit:
//!
//! ```text
//! C_i (T_i' - T_i) = dt / h^2 sum_faces k_f (T_nb - T_i),   k_f = 2 k_L k_R / (k_L + k_R),
//! 1 / k_c = f / k_1 + (1 - f) / k_2                        (the phases of a cell in series)
//! ```
//!
//! adiabatic at walls, stable (a convex combination) for `dt <= min_i C_i h^2 / sum_faces k_f`
//! ([`Heat::stable_dt`]); a larger step is refused.
//!
//! # Bounds
//!
//! The conduction step is a convex combination. The advection sweep's new heat is the donor
//! temperatures times capacities that sum to the new capacity; one weight, the cell's own
//! remaining capacity after outflow and dilatation, is not always positive, so the bounds are
//! measured rather than proved: 0 K outside `[300, 500]` K in uniform translation, 2.3e-13 K
//! in LeVeque's vortex (tests).
//!
//! Only the donor face keeps the bounds where the capacity jumps: a face temperature other
//! than the donor's takes out of a cut cell a volume of one fluid at a temperature that is not
//! the cell's, and with capacities 1640 apart what is left of the cell's heat then sits in a
//! capacity that can be much smaller. On a hot disc carried across a periodic box (tests,
//! 160 steps) `vanleer` went 29.8 K outside `[300, 500]` K and `quick` diverged (4.5e93 K),
//! while on one fluid they converge at their orders 2 and 3. The capacity ratio is what does
//! it: with the liquid's `rho c` set to 1, 10, 100 times the gas's, `quick` left the bounds
//! by 20.4 K (its usual overshoot at a step), 1.8e4 K and 1.5e28 K, `vanleer` by 0 K at all
//! three. `bquick`, whose switch falls back to the donor face where a cell leaves the bounds,
//! stays inside them in the tests; on the 3D bubble flow a few cells stayed up to 1.3e-5 K
//! outside with both faces switched (the donor update's one weight above;
//! [`Heat::unresolved_cells`] counts them).
//!
//! # What one temperature per cell does
//!
//! A cut cell holds both fluids at one temperature, the capacity-weighted mix, and the gas that
//! leaves it carries that temperature. With a liquid of 1640 times the gas's heat capacity the
//! mix is nearly the liquid's temperature, so a hot gas bubble cools by this mixing alone,
//! without conduction: a disc of R = 12.8 cells carried once across a periodic box (Courant
//! number 0.4, `k = 0`) keeps its heat to 1.7e-16 but its coolest full gas cell ends at
//! 303 K from 500 K (test). That is the finite volumes' numerical dissipation at an interface
//! of this capacity ratio, which the hot-bubble comparison is to measure against the particle
//! schemes.

// stencil code indexes several arrays by the same axis and cell: the index loops say it plainly
#![allow(clippy::needless_range_loop)]

use super::Variant;
use crate::flow::two_phase::grid::Grid;
use crate::flow::two_phase::vof::{self, Sweep};
use crate::mesh::{Boundary, Flow, PhaseStep};
use crate::{compensated_sum, Param, ParamReader, Params, Problem, Samples, SchemeError, State, Transport, Work};
use rayon::prelude::*;

/// Heat capacity per volume and conductivity of one fluid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thermal {
    /// `rho c` [J/(m^3 K)].
    pub rho_c: f64,
    /// Conductivity [W/(m K)].
    pub k: f64,
}

/// The temperature of a two-phase grid.
#[derive(Clone, Debug)]
pub struct Heat {
    variant: Variant,
    /// Fluid 1 (`f = 1`), fluid 2.
    fluids: [Thermal; 2],
    /// Cell temperatures [K].
    t: Vec<f64>,
    /// The initial temperatures' range widened by a few ulps [K]: BQUICK's bounds.
    bounds: (f64, f64),
    /// Faces BQUICK switched to donor cells in the last step.
    switched: u64,
    /// Cells BQUICK left outside the bounds in the last step, with every face switched, summed
    /// over the sweeps.
    unresolved: u64,
}

impl Heat {
    /// Temperature `t` [K] per cell of `grid` ([`super::grid`] layout), carried with the face
    /// temperatures of `variant` (module docs). Refuses wrong lengths, non-finite
    /// temperatures and non-positive properties.
    pub fn new(
        variant: Variant,
        grid: &Grid,
        inner: Thermal,
        outer: Thermal,
        t: Vec<f64>,
    ) -> Result<Self, SchemeError> {
        for (name, th) in [("inner", inner), ("outer", outer)] {
            if !(th.rho_c.is_finite() && th.rho_c > 0.0 && th.k.is_finite() && th.k >= 0.0) {
                return Err(SchemeError::Setup(format!(
                    "two-phase heat: {name} fluid needs rho c > 0 and k >= 0, got {} and {}",
                    th.rho_c, th.k
                )));
            }
        }
        if t.len() != grid.len() {
            return Err(SchemeError::Setup(format!(
                "two-phase heat: {} temperatures for {} cells",
                t.len(),
                grid.len()
            )));
        }
        if let Some(c) = t.iter().position(|v| !v.is_finite()) {
            return Err(SchemeError::Setup(format!("two-phase heat: temperature of cell {c} is {}", t[c])));
        }
        let (lo, hi) = t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        // a few ulps, as the finite volumes' BQUICK allows
        let tol = 4.0 * f64::EPSILON * lo.abs().max(hi.abs()).max(hi - lo);
        Ok(Self { variant, fluids: [inner, outer], t, bounds: (lo - tol, hi + tol), switched: 0, unresolved: 0 })
    }

    /// Faces BQUICK switched to donor cells in the last step (0 for the other variants).
    pub fn switched_faces(&self) -> u64 {
        self.switched
    }

    /// Cells BQUICK left outside its bounds in the last step with both faces of the sweep
    /// switched, summed over the sweeps (0 for the other variants): the donor face's own
    /// excursion, module docs.
    pub fn unresolved_cells(&self) -> u64 {
        self.unresolved
    }

    /// The temperature of the volume crossing the low face of cell `c` along axis `a`, `w` its
    /// Courant number (signed, nonzero), as the variant gives it (module docs); the donor's with
    /// `donor`.
    fn face_temperature(&self, grid: &Grid, t: &[f64], c: usize, a: usize, w: f64, donor: bool) -> f64 {
        let cc = grid.cell(c);
        let at = |d: isize| t[grid.idx_of(grid.clamped(cc, a, d))];
        // upstream, donor and downstream cells of the face
        let (up, don, down) = if w > 0.0 { (at(-2), at(-1), at(0)) } else { (at(1), at(0), at(-1)) };
        if donor {
            return don;
        }
        let cw = w.abs();
        match self.variant {
            Variant::VanLeer => {
                let (dd, du) = (down - don, don - up);
                if dd * du <= 0.0 {
                    return don;
                }
                let r = du / dd;
                don + 0.5 * (r + r.abs()) / (1.0 + r.abs()) * (1.0 - cw) * dd
            }
            // QUICK's parabola (averages `up`, `don`, `down`) averaged over the swept volume
            _ => {
                don + 0.25 * (1.0 - cw) * (down - up)
                    + (0.5 * (down + up) - don) * (1.0 / 6.0 - 0.5 * cw + cw * cw / 3.0)
            }
        }
    }

    /// The temperatures and the last step's switch counts, for a checkpoint (the bounds and
    /// the fluids are the construction's).
    pub fn state(&self) -> State {
        State::new(self.variant.name()).real("t", self.t.clone()).count("switch", [self.switched, self.unresolved])
    }

    /// Take up a [`Self::state`] of a heat built on the same grid with the same variant.
    pub fn restore(&mut self, mut s: State) -> Result<(), SchemeError> {
        s.expect(self.variant.name())?;
        let t = s.take_reals("t", Some(self.t.len()))?;
        let c = s.take_counts("switch", Some(2))?;
        (self.t, self.switched, self.unresolved) = (t, c[0], c[1]);
        Ok(())
    }

    /// Cell temperatures [K].
    pub fn temperature(&self) -> &[f64] {
        &self.t
    }

    /// Heat capacity per volume of a cell of fraction `f` [J/(m^3 K)].
    #[inline]
    pub fn capacity(&self, f: f64) -> f64 {
        self.fluids[1].rho_c + (self.fluids[0].rho_c - self.fluids[1].rho_c) * f
    }

    /// Conductivity of a cell of fraction `f` [W/(m K)]: its phases in series.
    #[inline]
    fn conductivity(&self, f: f64) -> f64 {
        let [a, b] = self.fluids.map(|x| x.k);
        if a == 0.0 || b == 0.0 {
            return if f >= 1.0 {
                a
            } else if f <= 0.0 {
                b
            } else {
                0.0
            };
        }
        1.0 / (f / a + (1.0 - f) / b)
    }

    /// Total heat `sum_c C(f_c) T_c h^d` [J] (2D: per metre of depth), compensated.
    pub fn energy(&self, grid: &Grid, f: &[f64]) -> f64 {
        compensated_sum(f.iter().zip(&self.t).map(|(&fc, &tc)| self.capacity(fc) * tc)) * grid.cell_volume()
    }

    /// Largest conduction step [s] for fractions `f`: `min_c C_c h^2 / sum_faces k_f`.
    pub fn stable_dt(&self, grid: &Grid, f: &[f64]) -> f64 {
        let k: Vec<f64> = f.iter().map(|&x| self.conductivity(x)).collect();
        let h2 = grid.h * grid.h;
        (0..grid.len())
            .into_par_iter()
            .map(|c| {
                let s = face_conductances(grid, &k, c).iter().map(|(_, g)| g).sum::<f64>();
                if s > 0.0 {
                    self.capacity(f[c]) * h2 / s
                } else {
                    f64::INFINITY
                }
            })
            .reduce(|| f64::INFINITY, f64::min)
    }

    /// One step `dt` [s] with the flow's VOF step: `f_start` and `f_end` its fractions before
    /// and after, `u` the face velocities that moved them [m/s], `sweeps` its recorded sweeps in
    /// order (module docs). Refuses a step whose sweeps do not reproduce `f_end`, a negative or
    /// non-finite `dt` and a conduction step above [`Self::stable_dt`]; the temperature is then
    /// unchanged.
    pub fn advance(
        &mut self,
        grid: &Grid,
        f_start: &[f64],
        f_end: &[f64],
        u: &[Vec<f64>; 3],
        sweeps: &[Sweep],
        dt: f64,
    ) -> Result<(), SchemeError> {
        let n = grid.len();
        if f_start.len() != n || f_end.len() != n || sweeps.len() != grid.dims() {
            return Err(SchemeError::Setup(format!(
                "two-phase heat: step of {} / {} fractions and {} sweeps on a {}D grid of {n} cells",
                f_start.len(),
                f_end.len(),
                sweeps.len(),
                grid.dims()
            )));
        }
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(SchemeError::Setup(format!("two-phase heat: step {dt} s must be finite and not negative")));
        }
        let limit = self.stable_dt(grid, f_end);
        if dt > limit {
            return Err(SchemeError::Unstable { scheme: "two-phase heat (conduction)".into(), dt, limit });
        }
        let dt_h = dt / grid.h;
        let full = vof::indicator(f_start);
        let tn = self.t.clone();
        let [r1, r2] = self.fluids.map(|x| x.rho_c);
        let mut f = f_start.to_vec();
        let mut t = self.t.clone();
        let (mut switched, mut unresolved) = (0u64, 0u64);
        for sw in sweeps {
            let (a, ua) = (sw.axis, &u[sw.axis]);
            let mut f_next = f.clone();
            vof::replay(grid, &mut f_next, ua, sw, &full, dt_h);
            // faces (by the cell above them) taken as donor cells: BQUICK's switch
            let mut donor_face = vec![self.variant == Variant::Upwind; n];
            let mut out = vec![0.0; n];
            loop {
                // heat through the low face of every cell [J/m^3, cell units]
                let q: Vec<f64> = (0..n)
                    .into_par_iter()
                    .map(|c| {
                        let w = ua[c] * dt_h;
                        if w == 0.0 || (w > 0.0 && grid.neighbour(c, a, -1).is_none()) {
                            return 0.0;
                        }
                        let phi = sw.flux[c];
                        (r1 * phi + r2 * (w - phi)) * self.face_temperature(grid, &t, c, a, w, donor_face[c])
                    })
                    .collect();
                out.par_iter_mut().enumerate().for_each(|(c, o)| {
                    let (q_hi, w_hi) = grid.neighbour(c, a, 1).map_or((0.0, 0.0), |h| (q[h], ua[h] * dt_h));
                    let k = if full[c] { r1 } else { r2 };
                    let e = self.capacity(f[c]) * t[c] + (q[c] - q_hi) + k * tn[c] * (w_hi - ua[c] * dt_h);
                    *o = e / self.capacity(f_next[c]);
                });
                if self.variant != Variant::Bquick {
                    break;
                }
                // switch both faces of every cell out of bounds to donor cells, once
                let mut fresh = 0u64;
                for c in 0..n {
                    if out[c] >= self.bounds.0 && out[c] <= self.bounds.1 {
                        continue;
                    }
                    for face in [Some(c), grid.neighbour(c, a, 1)].into_iter().flatten() {
                        if !donor_face[face] {
                            donor_face[face] = true;
                            fresh += 1;
                        }
                    }
                }
                if fresh == 0 {
                    unresolved += out.iter().filter(|&&v| v < self.bounds.0 || v > self.bounds.1).count() as u64;
                    break;
                }
                switched += fresh;
            }
            t = out;
            f = f_next;
        }
        if f.iter().zip(f_end).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err(SchemeError::Setup(
                "two-phase heat: the sweeps given do not reproduce the flow's new fractions (not the same step)".into(),
            ));
        }
        (self.switched, self.unresolved) = (switched, unresolved);
        let k: Vec<f64> = f_end.iter().map(|&x| self.conductivity(x)).collect();
        let s = dt / (grid.h * grid.h);
        let out: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|c| {
                let flow: f64 = face_conductances(grid, &k, c).iter().map(|&(nb, g)| g * (t[nb] - t[c])).sum();
                t[c] + s * flow / self.capacity(f_end[c])
            })
            .collect();
        self.t = out;
        Ok(())
    }
}

/// The neighbours of cell `c` across its faces with their face conductivity `k_f` [W/(m K)]
/// (harmonic mean of the two cells' `k`), the first `len` of the array; walls carry none.
fn face_conductances(grid: &Grid, k: &[f64], c: usize) -> Faces {
    let mut out = Faces { nb: [(0, 0.0); 6], len: 0 };
    for a in 0..grid.dims() {
        for d in [-1, 1] {
            if let Some(nb) = grid.neighbour(c, a, d) {
                let s = k[c] + k[nb];
                out.nb[out.len] = (nb, if s > 0.0 { 2.0 * k[c] * k[nb] / s } else { 0.0 });
                out.len += 1;
            }
        }
    }
    out
}

/// Up to six `(neighbour, k_f)` pairs.
struct Faces {
    nb: [(usize, f64); 6],
    len: usize,
}

impl Faces {
    fn iter(&self) -> std::slice::Iter<'_, (usize, f64)> {
        self.nb[..self.len].iter()
    }
}

/// Refuses what `variant` with `form = "vof"` does not take: any `form` but `vof` (its
/// default, where the phase moves with the flow), any other parameter. For a case to refuse
/// them before it runs.
pub fn check_params(variant: Variant, params: &Params) -> Result<(), SchemeError> {
    let name = variant.name();
    if let Some(form) = params.get("form").filter(|p| **p != Param::Text("vof".into())) {
        return Err(SchemeError::BadParam {
            scheme: name.into(),
            key: "form".into(),
            msg: format!(
                "here the phase moves with the flow's VOF, so the heat must follow its fluxes (`vof`, the default \
                 here); got {form}, which keeps each cell's fluid where it started"
            ),
        });
    }
    let mut reader = ParamReader::new(name, params);
    reader.choice("form", &["vof"], 0)?;
    reader.finish()
}

/// The two-phase heat as a transport scheme: the finite volume `variant` with `form = "vof"`
/// (module docs). Its samples are the cells of the flow's grid, in the grid's order, each
/// with the fraction of phase 0 it holds ([`Transport::phase_fractions`]).
pub struct VofForm {
    heat: Heat,
    grid: Grid,
    /// Fraction of phase 0 after the last step.
    f: Vec<f64>,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    /// Heat capacity `C(f) V` [J/K].
    w: Vec<f64>,
    /// Phase 0 where `f > 1/2`, else 1.
    phase: Vec<u8>,
    /// Cell updates of the last step: every sweep's and the conduction's.
    updates: u64,
}

impl VofForm {
    /// `variant` on `problem`, whose phase moves with the flow's VOF ([`Problem::vof`]): phase
    /// 0 of `problem.materials` is the fraction's fluid, phase 1 the other. Refuses a problem
    /// without a VOF start, a `form` other than `vof`, any other parameter, a mesh that is not
    /// the flow grid's, and what [`Heat::new`] refuses.
    pub fn new(variant: Variant, problem: &Problem, params: &Params) -> Result<Self, SchemeError> {
        let name = variant.name();
        let setup = |msg: String| SchemeError::Setup(format!("{name} (form = \"vof\"): {msg}"));
        let Some(start) = problem.vof.as_deref() else {
            return Err(SchemeError::BadParam {
                scheme: name.into(),
                key: "form".into(),
                msg: "`vof` follows a two-phase flow's VOF step, and this case's phase does not move with a flow"
                    .into(),
            });
        };
        check_params(variant, params)?;
        let grid = start.grid.clone();
        let mesh = &problem.mesh;
        let walls = |b: Boundary| b == Boundary::Wall;
        if mesh.n != grid.n || (0..3).any(|a| walls(mesh.bc[a]) != grid.bc[a].is_wall()) {
            return Err(setup(format!(
                "the mesh ({:?} cells, {:?}) is not the flow's grid ({:?} cells, {:?})",
                mesh.n, mesh.bc, grid.n, grid.bc
            )));
        }
        if start.fraction.len() != grid.len() || start.t.len() != grid.len() {
            return Err(setup(format!(
                "the VOF start has {} fractions and {} temperatures for {} cells",
                start.fraction.len(),
                start.t.len(),
                grid.len()
            )));
        }
        let [inner, outer] = match problem.materials.as_slice() {
            [a, b] => [a, b].map(|m| Thermal { rho_c: m.rho * m.c, k: m.k }),
            m => return Err(setup(format!("needs two materials (phase 0 the fraction's fluid), got {}", m.len()))),
        };
        let heat = Heat::new(variant, &grid, inner, outer, start.t.clone())?;
        let centres: Vec<[f64; 3]> = (0..grid.len()).map(|c| grid.centre(grid.cell(c))).collect();
        let mut scheme = Self {
            heat,
            f: Vec::new(),
            x: centres.iter().map(|p| p[0]).collect(),
            y: centres.iter().map(|p| p[1]).collect(),
            z: centres.iter().map(|p| p[2]).collect(),
            w: Vec::new(),
            phase: Vec::new(),
            grid,
            updates: 0,
        };
        scheme.take_fraction(start.fraction.clone());
        Ok(scheme)
    }

    /// The fraction after a step, and the capacities and phases that follow from it.
    fn take_fraction(&mut self, f: Vec<f64>) {
        let v = self.grid.cell_volume();
        self.w = f.iter().map(|&x| self.heat.capacity(x) * v).collect();
        self.phase = f.iter().map(|&x| u8::from(x <= 0.5)).collect();
        self.f = f;
    }

    /// The flow's face velocities in the grid's layout (the low face of every cell).
    fn face_velocities(&self, flow: &Flow) -> [Vec<f64>; 3] {
        let g = &self.grid;
        let arrays = [&flow.u, &flow.v, &flow.w];
        std::array::from_fn(|a| (0..g.len()).map(|c| arrays[a][g.cell(c)]).collect())
    }

    /// The flow's phase step, refused where there is none or it does not start from this
    /// scheme's fraction.
    fn phase_step<'a>(&self, flow: &'a Flow) -> Result<&'a PhaseStep, SchemeError> {
        let name = self.heat.variant.name();
        let step = flow.phase.as_deref().ok_or_else(|| {
            SchemeError::Setup(format!(
                "{name} (form = \"vof\"): the flow's step carries no phase step (not a two-phase flow)"
            ))
        })?;
        if step.before.len() != self.f.len() || step.before.iter().zip(&self.f).any(|(a, b)| a.to_bits() != b.to_bits())
        {
            return Err(SchemeError::Setup(format!(
                "{name} (form = \"vof\"): the flow's step does not start from the fractions of this scheme's last step"
            )));
        }
        Ok(step)
    }
}

impl Transport for VofForm {
    fn name(&self) -> &'static str {
        self.heat.variant.name()
    }

    fn formal_order(&self) -> f64 {
        self.heat.variant.formal_order()
    }

    /// As the finite volumes: all but QUICK; on this form the bounds are measured (module docs).
    fn claims_bounded(&self) -> bool {
        self.heat.variant != Variant::Quick
    }

    /// The conduction limit with the step's new fractions ([`Heat::stable_dt`]); the advection
    /// follows the flow's own Courant limit.
    fn stable_dt(&self, flow: &Flow) -> f64 {
        let f = flow.phase.as_deref().map_or(&self.f, |s| &s.after);
        self.heat.stable_dt(&self.grid, f)
    }

    /// The flow's whole step: `dt` must be the [`PhaseStep`]'s (its sweeps cannot be split).
    fn advance(&mut self, flow: &Flow, dt: f64) -> Result<(), SchemeError> {
        let step = self.phase_step(flow)?;
        if dt.to_bits() != step.dt.to_bits() {
            return Err(SchemeError::Setup(format!(
                "{} (form = \"vof\"): a step of {dt:e} s on the flow's step of {:e} s: the heat follows the VOF's \
                 sweeps, which cannot be split (its conduction limit is {:e} s)",
                self.name(),
                step.dt,
                self.heat.stable_dt(&self.grid, &step.after)
            )));
        }
        let u = self.face_velocities(flow);
        self.heat.advance(&self.grid, &step.before, &step.after, &u, &step.sweeps, dt)?;
        self.updates = (self.grid.len() * (step.sweeps.len() + 1)) as u64;
        let after = step.after.clone();
        self.take_fraction(after);
        Ok(())
    }

    fn samples(&self) -> Samples<'_> {
        Samples { x: &self.x, y: &self.y, z: &self.z, t: self.heat.temperature(), w: &self.w, phase: &self.phase }
    }

    fn phase_fractions(&self) -> Option<&[f64]> {
        Some(&self.f)
    }

    fn work(&self) -> Work {
        Work { pairs: 0, cell_updates: self.updates }
    }

    /// The temperatures, the switch counts and the fraction they belong to.
    fn state(&self) -> Option<State> {
        Some(self.heat.state().real("f", self.f.clone()))
    }

    fn restore(&mut self, state: State) -> Result<(), SchemeError> {
        let mut state = state;
        state.expect(self.name())?;
        let f = state.take_reals("f", Some(self.f.len()))?;
        self.heat.restore(state)?;
        self.take_fraction(f);
        Ok(())
    }
}

#[cfg(test)]
mod tests;
