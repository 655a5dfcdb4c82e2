//! Two-dimensional incompressible Navier–Stokes on the MAC grid, for the temporal mixing layer
//! of the paper (Sec. 3.4): periodic in x, free-slip walls in y, uniform in z.
//!
//! # Equations
//!
//! ```text
//! du/dt + div(u u) = -grad p + nu lap u,     div u = 0,
//! ```
//!
//! with `u = (u, v)` [m/s], kinematic pressure `p` [m^2/s^2] and kinematic viscosity `nu`
//! [m^2/s]. On the walls `y = 0` and `y = Ly`: `v = 0` and `du/dy = 0` (no shear stress). The
//! z direction carries no motion: `w = 0`, and every z cell sees the same `(u, v)`.
//!
//! # Space: staggered second-order finite differences
//!
//! `u_{i,j}` lives on x-face `i` at `(i dx, (j + 1/2) dy)`, `v_{i,j}` on y-face `j` at
//! `((i + 1/2) dx, j dy)`, exactly as in [`Flow`]; `v_{i,0} = v_{i,ny} = 0`. The advective term
//! is the second-order divergence form of Morinishi, Lund, Vasilyev & Moin (1998, J. Comput.
//! Phys. 143, 90–124, "Div." with the `(.)^-x` two-point averages):
//!
//! ```text
//! C^u_{i,j} = [(ubar^x ubar^x)_{i,j} - (ubar^x ubar^x)_{i-1,j}] / dx          (at cell centres)
//!           + [(vbar^x ubar^y)_{i,j+1} - (vbar^x ubar^y)_{i,j}] / dy          (at corners)
//! C^v_{i,j} = [(ubar^y vbar^x)_{i+1,j} - (ubar^y vbar^x)_{i,j}] / dx          (at corners)
//!           + [(vbar^y vbar^y)_{i,j} - (vbar^y vbar^y)_{i,j-1}] / dy          (at cell centres)
//! ```
//!
//! with `ubar^x_{i,j} = (u_{i,j} + u_{i+1,j}) / 2` at the centre of cell `(i, j)`, corner
//! `(i, j)` at `(i dx, j dy)` carrying `ubar^y = (u_{i,j-1} + u_{i,j}) / 2` and
//! `vbar^x = (v_{i-1,j} + v_{i,j}) / 2`. The corner fluxes on the walls vanish because `v`
//! does. The form conserves momentum by construction and, when the discrete continuity
//! `D u = 0` holds, is identical to the skew-symmetric form, so it also conserves kinetic
//! energy: `sum_faces u . C(u) = 0` (Morinishi et al. 1998, Sec. 3). The projection keeps
//! `D u = 0` to round-off, so the semi-discrete scheme has no numerical dissipation; the test
//! `advection_is_energy_neutral` checks the identity directly.
//!
//! The viscous term is the 5-point Laplacian on each component. For `u` the wall flux
//! `nu du/dy` is zero (the mirror ghost `u_{i,-1} = u_{i,0}`); for `v` the wall values are zero.
//! Both operators are second order. The projection uses the MAC gradient and divergence of
//! [`pressure`], so its Laplacian is exactly `D G`.
//!
//! # Time: low-storage RK3 with a projection per stage
//!
//! The three-stage, third-order, two-register scheme of Williamson (1980, J. Comput. Phys. 35,
//! 48–56), with
//!
//! ```text
//! q  <- A_s q + dt R(u),   u <- P (u + B_s q),     s = 1, 2, 3,
//! A = (0, -5/9, -153/128),  B = (1/3, 15/16, 8/15),
//! ```
//!
//! `R = -C(u) + nu lap u` and `P = I - G L^{-1} D` the discrete projection. Since `u` is
//! solenoidal when a stage starts and `P` is linear, this is exactly the same RK3 applied to
//! the projected system `du/dt = P R(u)`: third order for the velocity, divergence-free after
//! every stage. Why RK3 and not AB2: the energy-conserving central advection has a purely
//! imaginary spectrum, on which AB2 is (weakly) unstable and RK3 is stable up to
//! `|lambda dt| = sqrt 3`; RK3 starts itself, needs two registers, and its energy error at
//! `nu = 0` is the time-integration error only, `O(dt^3)` over a fixed time (the test
//! `energy_conserved_inviscid` measures it). SSP forms buy nothing here, as there is no limiter.
//!
//! # Stable step
//!
//! [`Ns2d::stable_dt`]`(cfl)` returns `cfl * min(dt_a, dt_v)` with the advective limit
//! `dt_a = 1 / (max|u| / dx + max|v| / dy)` (so `cfl` is the usual Courant number
//! `|u| dt / dx + |v| dt / dy`; RK3 is stable up to about `sqrt 3 = 1.73`) and the viscous limit
//! `dt_v = 2.5 / (4 nu (1/dx^2 + 1/dy^2))` taken with the same fraction `cfl / sqrt 3` of the
//! RK3 real-axis bound 2.51. [`Ns2d::step`] refuses steps beyond `cfl = sqrt 3` (a guard
//! against gross misuse, not a guarantee: with both advection and viscosity the true limit
//! is tighter than either bound alone, so runs use `cfl` of about 0.5–1).
//!
//! All loops run serially in a fixed order and sums are compensated, so a run is reproducible
//! bit for bit whatever the thread count.
//!
//! # Mixing-layer diagnostics
//!
//! With the x-averaged profile `U(y)` and the free-stream values `U1 = U(top)`,
//! `U2 = U(bottom)`: momentum thickness `theta = int (U1 - U)(U - U2) / (U1 - U2)^2 dy` and
//! vorticity thickness `delta_w = (U1 - U2) / max |dU/dy|` [m]. The tanh profile
//! `U = (dU/2) tanh(2 y / delta_w)` has vorticity thickness `delta_w` and
//! `theta = delta_w / 4`.
//!
//! # Verification (unit tests in `tests.rs`, release build)
//!
//! - Taylor–Green vortex `u = sin x cos y`, `v = -cos x sin y` on `[0, 2 pi] x [0, pi]` (the
//!   free-slip walls at `y = 0, pi` hold it exactly), `nu = 0.1`, `t = 1`, `dt = 0.004`: max face
//!   errors 5.2e-4, 1.3e-4, 3.3e-5 on 32x16, 64x32, 128x64 cells, observed orders 1.99, 2.00.
//! - Scaled divergence after projecting a random field: 4e-16 (and at most 5e-16 after each
//!   of 20 steps); the tests require 1e-12.
//! - `sum u . C(u)` is zero to round-off on a solenoidal field, and not on a perturbed one.
//! - Inviscid kinetic energy over 40 steps at Courant number 0.4: relative change -5.2e-7,
//!   -6.5e-8 with the step halved (ratio 8.0: the `O(dt^3)` RK3 error and nothing else).
//! - Kelvin–Helmholtz instability of the tanh layer at `k delta_w = 2 pi / 7.06`, inviscid, box
//!   `7.06 x 16 delta_w`: growth rate 0.1882 `dU / delta_w` on 32x512 cells, 0.1889 on 64x512,
//!   Richardson estimate 0.1897, Michalke's (1964, J. Fluid Mech. 19, 543) 0.1897. At
//!   `Re = dU delta_w / nu = 1e4` the same run gives 0.1826: the mean profile thickens by
//!   diffusion during the fit window.
//!
//! # Layout
//!
//! One idea a file: this file is the single-phase solver (advection, viscosity, the RK3 step,
//! the mixing-layer diagnostics), [`pressure`] the projection's Poisson solvers, `tests.rs`
//! the verification above.

pub mod pressure;

use crate::mesh::{Boundary, Flow, Mesh};
use crate::{compensated_sum, SchemeError};
pub use pressure::{FftTridiagonal, PressureSolver};

/// Williamson (1980) low-storage RK3 coefficients.
const RK_A: [f64; 3] = [0.0, -5.0 / 9.0, -153.0 / 128.0];
const RK_B: [f64; 3] = [1.0 / 3.0, 15.0 / 16.0, 8.0 / 15.0];
/// RK3 stability bound on the imaginary axis.
const SQRT3: f64 = 1.732_050_807_568_877_2;
/// RK3 stability bound on the negative real axis.
const RK3_REAL: f64 = 2.51;

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepStats {
    /// Step taken [s].
    pub dt: f64,
    /// Time after the step [s].
    pub time: f64,
    /// Largest `max|D u| min(dx, dy) / max|u|` after the projections of the step
    /// (dimensionless; round-off is ~1e-15).
    pub max_divergence: f64,
    /// Domain-averaged kinetic energy after the step [m^2/s^2].
    pub kinetic_energy: f64,
    /// Courant number `max|u| dt / dx + max|v| dt / dy` at the start of the step.
    pub courant: f64,
}

/// The incompressible solver of the module docs (temporal mixing layer geometry).
pub struct Ns2d {
    mesh: Mesh,
    nx: usize,
    ny: usize,
    dx: f64,
    dy: f64,
    /// Kinematic viscosity [m^2/s].
    nu: f64,
    time: f64,
    /// `u` on x-faces `i = 0..nx` (face nx is face 0), index `i * ny + j` [m/s].
    u: Vec<f64>,
    /// `v` on y-faces `j = 0..=ny` (walls zero), index `i * (ny + 1) + j` [m/s].
    v: Vec<f64>,
    qu: Vec<f64>,
    qv: Vec<f64>,
    ru: Vec<f64>,
    rv: Vec<f64>,
    div: Vec<f64>,
    phi: Vec<f64>,
    pressure: Box<dyn PressureSolver>,
}

/// The same solver under the name of the problem it is built for.
pub type MixingLayerSolver = Ns2d;

impl Ns2d {
    /// Fluid at rest on `mesh` (x periodic, y walls, z anything: the flow is uniform in z) with
    /// kinematic viscosity `nu` [m^2/s] (`0` for inviscid runs), FFT pressure solver.
    pub fn new(mesh: &Mesh, nu: f64) -> Result<Self, SchemeError> {
        let p = FftTridiagonal::new(mesh.n[0], mesh.n[1], mesh.dx(0), mesh.dx(1))?;
        Self::with_pressure_solver(mesh, nu, Box::new(p))
    }

    /// As [`Ns2d::new`] with another pressure solver for the same operator.
    pub fn with_pressure_solver(mesh: &Mesh, nu: f64, pressure: Box<dyn PressureSolver>) -> Result<Self, SchemeError> {
        if mesh.bc[0] != Boundary::Periodic || mesh.bc[1] != Boundary::Wall {
            return Err(SchemeError::Setup(format!(
                "flow solver needs x periodic and y walls, got {:?} and {:?}",
                mesh.bc[0], mesh.bc[1]
            )));
        }
        if !(nu.is_finite() && nu >= 0.0) {
            return Err(SchemeError::Setup(format!("viscosity nu must be finite and >= 0, got {nu}")));
        }
        let (nx, ny) = (mesh.n[0], mesh.n[1]);
        let nu_len = nx * ny;
        let nv_len = nx * (ny + 1);
        Ok(Self {
            mesh: mesh.clone(),
            nx,
            ny,
            dx: mesh.dx(0),
            dy: mesh.dx(1),
            nu,
            time: 0.0,
            u: vec![0.0; nu_len],
            v: vec![0.0; nv_len],
            qu: vec![0.0; nu_len],
            qv: vec![0.0; nv_len],
            ru: vec![0.0; nu_len],
            rv: vec![0.0; nv_len],
            div: vec![0.0; nu_len],
            phi: vec![0.0; nu_len],
            pressure,
        })
    }

    pub fn mesh(&self) -> &Mesh {
        &self.mesh
    }

    /// Kinematic viscosity [m^2/s].
    pub fn nu(&self) -> f64 {
        self.nu
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Set the clock [s].
    pub fn set_time(&mut self, t: f64) {
        self.time = t;
    }

    #[inline]
    fn iu(&self, i: usize, j: usize) -> usize {
        i * self.ny + j
    }
    #[inline]
    fn iv(&self, i: usize, j: usize) -> usize {
        i * (self.ny + 1) + j
    }

    /// Sample `f(x, y) -> (u, v)` [m/s] at the face centres (`v` forced to zero on the walls),
    /// then project. Returns the scaled divergence after the projection.
    pub fn set_velocity(&mut self, f: impl Fn(f64, f64) -> (f64, f64)) -> Result<f64, SchemeError> {
        let (dx, dy) = (self.dx, self.dy);
        for i in 0..self.nx {
            for j in 0..self.ny {
                let k = self.iu(i, j);
                self.u[k] = f(i as f64 * dx, (j as f64 + 0.5) * dy).0;
            }
            for j in 0..=self.ny {
                let k = self.iv(i, j);
                self.v[k] = if j == 0 || j == self.ny { 0.0 } else { f((i as f64 + 0.5) * dx, j as f64 * dy).1 };
            }
        }
        self.check_finite()?;
        self.project()
    }

    /// From a stream function `psi(x, y)` [m^2/s] sampled at the cell corners:
    /// `u = (psi_{i,j+1} - psi_{i,j}) / dy`, `v = -(psi_{i+1,j} - psi_{i,j}) / dx`, discretely
    /// solenoidal; `v` is zeroed on the walls (exact when `psi` is constant along each wall)
    /// and the field is projected. Returns the scaled divergence after the projection.
    pub fn set_stream_function(&mut self, psi: impl Fn(f64, f64) -> f64) -> Result<f64, SchemeError> {
        let (nx, ny, dx, dy) = (self.nx, self.ny, self.dx, self.dy);
        let corner = |i: usize, j: usize| psi(i as f64 * dx, j as f64 * dy);
        for i in 0..nx {
            for j in 0..ny {
                let k = self.iu(i, j);
                self.u[k] = (corner(i, j + 1) - corner(i, j)) / dy;
            }
            for j in 0..=ny {
                let k = self.iv(i, j);
                self.v[k] = if j == 0 || j == ny { 0.0 } else { -(corner(i + 1, j) - corner(i, j)) / dx };
            }
        }
        self.check_finite()?;
        self.project()
    }

    /// Temporal mixing layer: `U = (du/2) tanh(2 (y - Ly/2) / delta_w)` [m/s] plus the
    /// perturbation stream functions `eps_m du delta_w cos(2 pi m x / Lx) exp(-(2 (y - Ly/2) /
    /// delta_w)^2)` for each `(m, eps_m)` in `modes` (dimensionless amplitudes).
    pub fn set_mixing_layer(&mut self, du: f64, delta_w: f64, modes: &[(usize, f64)]) -> Result<f64, SchemeError> {
        if !(du.is_finite() && delta_w.is_finite() && delta_w > 0.0) {
            return Err(SchemeError::Setup(format!(
                "mixing layer needs finite du and delta_w > 0, got {du}, {delta_w}"
            )));
        }
        let (lx, yc) = (self.mesh.len[0], 0.5 * self.mesh.len[1]);
        let modes = modes.to_vec();
        // base flow exact on the u faces (v = 0), perturbation from the stream function
        self.set_stream_function(|x, y| {
            let eta = 2.0 * (y - yc) / delta_w;
            let base = 0.25 * du * delta_w * eta.cosh().ln();
            let pert: f64 = modes
                .iter()
                .map(|&(m, e)| {
                    e * du * delta_w * (2.0 * std::f64::consts::PI * m as f64 * x / lx).cos() * (-eta * eta).exp()
                })
                .sum();
            base + pert
        })
    }

    fn check_finite(&self) -> Result<(), SchemeError> {
        if self.u.iter().chain(&self.v).any(|v| !v.is_finite()) {
            return Err(SchemeError::Setup("velocity field has a non-finite value".into()));
        }
        Ok(())
    }

    /// Cell-centred MAC divergence of `(u, v)` into `self.div` [1/s].
    fn divergence(&mut self) {
        let (nx, ny, dx, dy) = (self.nx, self.ny, self.dx, self.dy);
        for i in 0..nx {
            let ip = (i + 1) % nx;
            for j in 0..ny {
                self.div[i * ny + j] = (self.u[ip * ny + j] - self.u[i * ny + j]) / dx
                    + (self.v[i * (ny + 1) + j + 1] - self.v[i * (ny + 1) + j]) / dy;
            }
        }
    }

    /// `max|D u| min(dx, dy) / max|u|` (dimensionless).
    pub fn max_divergence(&mut self) -> f64 {
        self.divergence();
        let worst = self.div.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        let umax = self.u.iter().chain(&self.v).fold(0.0f64, |s, v| s.max(v.abs()));
        if umax == 0.0 {
            0.0
        } else {
            worst * self.dx.min(self.dy) / umax
        }
    }

    /// Project onto discretely divergence-free fields; returns the scaled divergence after.
    pub fn project(&mut self) -> Result<f64, SchemeError> {
        let (nx, ny, dx, dy) = (self.nx, self.ny, self.dx, self.dy);
        self.divergence();
        self.pressure.solve(&self.div, &mut self.phi)?;
        let phi = &self.phi;
        for i in 0..nx {
            let im = (i + nx - 1) % nx;
            for j in 0..ny {
                self.u[i * ny + j] -= (phi[i * ny + j] - phi[im * ny + j]) / dx;
            }
            for j in 1..ny {
                self.v[i * (ny + 1) + j] -= (phi[i * ny + j] - phi[i * ny + j - 1]) / dy;
            }
        }
        Ok(self.max_divergence())
    }

    /// `R = -C(u) + nu lap u` into `ru`, `rv` (`rv` zero on the walls) [m/s^2].
    fn rhs(&mut self) {
        let (nx, ny, dx, dy, nu) = (self.nx, self.ny, self.dx, self.dy, self.nu);
        let nyv = ny + 1;
        let (u, v) = (&self.u, &self.v);
        let (ru, rv) = (&mut self.ru, &mut self.rv);
        let uat = |i: usize, j: usize| u[i * ny + j];
        let vat = |i: usize, j: usize| v[i * nyv + j];
        // centre flux (ubar^x)^2 of cell (i, j)
        let fxx = |i: usize, j: usize| {
            let a = 0.5 * (uat(i, j) + uat((i + 1) % nx, j));
            a * a
        };
        let fyy = |i: usize, j: usize| {
            let a = 0.5 * (vat(i, j) + vat(i, j + 1));
            a * a
        };
        // corner flux ubar^y vbar^x at (i dx, j dy), zero on the walls
        let fxy = |i: usize, j: usize| {
            if j == 0 || j == ny {
                0.0
            } else {
                let im = (i + nx - 1) % nx;
                0.25 * (uat(i, j - 1) + uat(i, j)) * (vat(im, j) + vat(i, j))
            }
        };
        let (idx2, idy2) = (1.0 / (dx * dx), 1.0 / (dy * dy));
        for i in 0..nx {
            let ip = (i + 1) % nx;
            let im = (i + nx - 1) % nx;
            for j in 0..ny {
                let c = (fxx(i, j) - fxx(im, j)) / dx + (fxy(i, j + 1) - fxy(i, j)) / dy;
                let uc = uat(i, j);
                let mut lap = (uat(ip, j) - 2.0 * uc + uat(im, j)) * idx2;
                if j + 1 < ny {
                    lap += (uat(i, j + 1) - uc) * idy2;
                }
                if j > 0 {
                    lap -= (uc - uat(i, j - 1)) * idy2;
                }
                ru[i * ny + j] = -c + nu * lap;
            }
            rv[i * nyv] = 0.0;
            rv[i * nyv + ny] = 0.0;
            for j in 1..ny {
                let c = (fxy(ip, j) - fxy(i, j)) / dx + (fyy(i, j) - fyy(i, j - 1)) / dy;
                let vc = vat(i, j);
                let lap =
                    (vat(ip, j) - 2.0 * vc + vat(im, j)) * idx2 + (vat(i, j + 1) - 2.0 * vc + vat(i, j - 1)) * idy2;
                rv[i * nyv + j] = -c + nu * lap;
            }
        }
    }

    /// Largest face speeds `(max|u|, max|v|)` [m/s].
    pub fn max_speed(&self) -> (f64, f64) {
        let m = |a: &[f64]| a.iter().fold(0.0f64, |s, v| s.max(v.abs()));
        (m(&self.u), m(&self.v))
    }

    /// Stable step for Courant number `cfl` (module docs) [s].
    pub fn stable_dt(&self, cfl: f64) -> f64 {
        let (um, vm) = self.max_speed();
        let rate = um / self.dx + vm / self.dy;
        let dt_a = if rate > 0.0 { 1.0 / rate } else { f64::INFINITY };
        let dt_v = if self.nu > 0.0 {
            RK3_REAL / SQRT3 / (4.0 * self.nu * (1.0 / (self.dx * self.dx) + 1.0 / (self.dy * self.dy)))
        } else {
            f64::INFINITY
        };
        let dt = cfl * dt_a.min(dt_v);
        if dt.is_finite() {
            dt
        } else {
            // at rest and inviscid: any step is stable; bound it by one cell at unit speed
            cfl * self.dx.min(self.dy)
        }
    }

    /// Advance by `dt` [s] with the projected RK3 of the module docs.
    pub fn step(&mut self, dt: f64) -> Result<StepStats, SchemeError> {
        let limit = self.stable_dt(SQRT3);
        if !(dt.is_finite() && dt > 0.0) || dt > limit {
            return Err(SchemeError::Unstable { scheme: "ns2d".into(), dt, limit });
        }
        let (um, vm) = self.max_speed();
        let courant = um * dt / self.dx + vm * dt / self.dy;
        let mut worst: f64 = 0.0;
        for s in 0..3 {
            self.rhs();
            let (a, b) = (RK_A[s], RK_B[s]);
            for (k, q) in self.qu.iter_mut().enumerate() {
                *q = a * *q + dt * self.ru[k];
                self.u[k] += b * *q;
            }
            for (k, q) in self.qv.iter_mut().enumerate() {
                *q = a * *q + dt * self.rv[k];
                self.v[k] += b * *q;
            }
            worst = worst.max(self.project()?);
        }
        self.time += dt;
        self.check_finite().map_err(|_| SchemeError::Unstable { scheme: "ns2d".into(), dt, limit })?;
        Ok(StepStats { dt, time: self.time, max_divergence: worst, kinetic_energy: self.kinetic_energy(), courant })
    }

    /// Domain-averaged kinetic energy `1/2 <u^2 + v^2>`, each component summed over its faces
    /// (wall faces of `v` are zero) [m^2/s^2].
    pub fn kinetic_energy(&self) -> f64 {
        let s = compensated_sum(self.u.iter().chain(&self.v).map(|v| v * v));
        0.5 * s / (self.nx * self.ny) as f64
    }

    /// x-averaged `u` at the cell-centre heights `(j + 1/2) dy` [m/s].
    pub fn mean_u(&self) -> Vec<f64> {
        (0..self.ny).map(|j| compensated_sum((0..self.nx).map(|i| self.u[self.iu(i, j)])) / self.nx as f64).collect()
    }

    /// Momentum thickness of the mean profile (module docs) [m]; zero without shear.
    pub fn momentum_thickness(&self) -> f64 {
        let m = self.mean_u();
        let (u2, u1) = (m[0], m[self.ny - 1]);
        let d = u1 - u2;
        if d == 0.0 {
            return 0.0;
        }
        compensated_sum(m.iter().map(|&u| (u1 - u) * (u - u2))) * self.dy / (d * d)
    }

    /// Vorticity thickness of the mean profile (module docs) [m]; infinite without shear.
    pub fn vorticity_thickness(&self) -> f64 {
        let m = self.mean_u();
        let d = m[self.ny - 1] - m[0];
        let g = m.windows(2).map(|w| ((w[1] - w[0]) / self.dy).abs()).fold(0.0, f64::max);
        if g == 0.0 {
            f64::INFINITY
        } else {
            d.abs() / g
        }
    }

    /// Complex amplitude of x-wavenumber `m` of `v` on y-face `j`:
    /// `(1/nx) sum_i v_{i,j} e^{-i 2 pi m (i + 1/2) / nx}` [m/s] as `(re, im)`.
    pub fn v_mode(&self, m: usize, j: usize) -> (f64, f64) {
        let n = self.nx as f64;
        let (mut re, mut im) = (0.0, 0.0);
        for i in 0..self.nx {
            let ph = -2.0 * std::f64::consts::PI * m as f64 * (i as f64 + 0.5) / n;
            let val = self.v[self.iv(i, j)];
            re += val * ph.cos();
            im += val * ph.sin();
        }
        (re / n, im / n)
    }

    /// RMS over y of the modulus of x-mode `m` of `v`: `sqrt(sum_j |v_m(j)|^2 / ny)` [m/s].
    pub fn v_mode_amplitude(&self, m: usize) -> f64 {
        let s = compensated_sum((1..self.ny).map(|j| {
            let (a, b) = self.v_mode(m, j);
            a * a + b * b
        }));
        (s / self.ny as f64).sqrt()
    }

    /// Face velocities for the scalar schemes (the same `(u, v)` in every z cell, `w = 0`).
    pub fn flow(&self) -> Flow {
        let mut f = Flow::at_rest(&self.mesh);
        self.write_into(&mut f);
        f
    }

    /// Copy the face velocities into `flow` (which must be on the same mesh).
    pub fn write_into(&self, flow: &mut Flow) {
        assert_eq!(flow.mesh, self.mesh, "flow on another mesh");
        let (nx, ny, nz) = (self.nx, self.ny, self.mesh.n[2]);
        for i in 0..=nx {
            for j in 0..ny {
                let val = self.u[(i % nx) * ny + j];
                for k in 0..nz {
                    flow.u[[i, j, k]] = val;
                }
            }
        }
        for i in 0..nx {
            for j in 0..=ny {
                let val = self.v[i * (ny + 1) + j];
                for k in 0..nz {
                    flow.v[[i, j, k]] = val;
                }
            }
        }
        flow.w.fill(0.0);
        flow.time = self.time;
    }
}

#[cfg(test)]
mod tests;
