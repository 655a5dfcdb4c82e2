//! Heat carried by the two-phase flow: the temperature of a finite volume whose heat capacity
//! moves with the interface, transported with the VOF's own phase-volume fluxes so that the
//! heat of each phase goes where its volume goes.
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
//! Q_i = ((rho c)_1 Phi_i + (rho c)_2 Psi_i) T_donor(i)          donor: upwind of the face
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
//! The donor temperature is first order (as the donor-cell fluxes of NGA2's two-phase scalars);
//! the phase split of the flux is geometric, so a hot gas bubble gives the liquid the heat of
//! the gas volume that crosses, not the heat of a liquid volume at the gas temperature.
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
//! # What one temperature per cell does
//!
//! A cut cell holds both fluids at one temperature, the capacity-weighted mix, and the gas that
//! leaves it carries that temperature. With a liquid of 1640 times the gas's heat capacity the
//! mix is nearly the liquid's temperature, so a hot gas bubble cools by this mixing alone,
//! without conduction: a disc of R = 12.8 cells carried once across a periodic box (Courant
//! number 0.4, `k = 0`) keeps its heat to 1.7e-16 but its coolest full gas cell ends at
//! 303 K from 500 K (test). That is the numerical dissipation of the finite volumes on this
//! kind, which the hot-bubble comparison is to measure against the particle schemes.

use super::grid::Grid;
use super::vof::{self, Sweep};
use crate::{compensated_sum, SchemeError};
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
    /// Fluid 1 (`f = 1`), fluid 2.
    fluids: [Thermal; 2],
    /// Cell temperatures [K].
    t: Vec<f64>,
}

impl Heat {
    /// Temperature `t` [K] per cell of `grid` ([`super::grid`] layout). Refuses wrong lengths,
    /// non-finite temperatures and non-positive properties.
    pub fn new(grid: &Grid, inner: Thermal, outer: Thermal, t: Vec<f64>) -> Result<Self, SchemeError> {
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
        Ok(Self { fluids: [inner, outer], t })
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
    /// order (module docs). Refuses a step whose sweeps do not reproduce `f_end`, and a
    /// conduction step above [`Self::stable_dt`]; the temperature is then unchanged.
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
        let dt_h = dt / grid.h;
        let full = vof::indicator(f_start);
        let tn = self.t.clone();
        let [r1, r2] = self.fluids.map(|x| x.rho_c);
        let mut f = f_start.to_vec();
        let mut t = self.t.clone();
        for sw in sweeps {
            let (a, ua) = (sw.axis, &u[sw.axis]);
            // heat through the low face of every cell [J/m^3, cell units]
            let q: Vec<f64> = (0..n)
                .into_par_iter()
                .map(|c| {
                    let w = ua[c] * dt_h;
                    if w == 0.0 {
                        return 0.0;
                    }
                    let donor = if w > 0.0 {
                        match grid.neighbour(c, a, -1) {
                            Some(l) => l,
                            None => return 0.0,
                        }
                    } else {
                        c
                    };
                    let phi = sw.flux[c];
                    (r1 * phi + r2 * (w - phi)) * t[donor]
                })
                .collect();
            let e: Vec<f64> = (0..n)
                .into_par_iter()
                .map(|c| {
                    let (q_hi, w_hi) = grid.neighbour(c, a, 1).map_or((0.0, 0.0), |h| (q[h], ua[h] * dt_h));
                    let k = if full[c] { r1 } else { r2 };
                    self.capacity(f[c]) * t[c] + (q[c] - q_hi) + k * tn[c] * (w_hi - ua[c] * dt_h)
                })
                .collect();
            vof::replay(grid, &mut f, ua, sw, &full, dt_h);
            t.par_iter_mut().zip(&e).zip(&f).for_each(|((tc, &ec), &fc)| *tc = ec / self.capacity(fc));
        }
        if f.iter().zip(f_end).any(|(a, b)| a.to_bits() != b.to_bits()) {
            return Err(SchemeError::Setup(
                "two-phase heat: the sweeps given do not reproduce the flow's new fractions (not the same step)".into(),
            ));
        }
        let limit = self.stable_dt(grid, f_end);
        if dt > limit {
            return Err(SchemeError::Unstable { scheme: "two-phase heat (conduction)".into(), dt, limit });
        }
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

#[cfg(test)]
mod tests;
