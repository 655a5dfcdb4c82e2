//! Consistency of the discrete diffusion operator on a case's particle lattice.
//!
//! The Cleary–Monaghan operator is applied, in a single unit material (alpha = 1 m^2/s), to
//! two fields with a known Laplacian on the particles of the case at each resolution:
//!
//! - `T = (x - L/2)^2` (Laplacian 2): the ratio at particles farther than the support from the
//!   walls, where the operator sees a full neighbourhood;
//! - `T = cos(2 pi x / L)`: the least-squares ratio over all particles (the field is even about
//!   both walls, so the mirror images represent it exactly).
//!
//! A ratio `r != 1` is an effective diffusivity `r alpha`. Where the case has its reference in
//! closed form, the error that alone causes is predicted as
//! `max_i |T(x_i, t; r alpha) - T(x_i, t; alpha)|` at the last output time.

use crate::case::Case;
use crate::study::output_steps;
use anyhow::{anyhow, Result};
use schemes::elpmp::{Elpmp, ElpmpOptions, Normalisation};
use schemes::kernel::ThermalKernel;
use schemes::{Material, Transport};
use std::sync::Arc;

#[derive(Clone, Debug, serde::Serialize)]
pub struct ConsistencyRow {
    pub resolution: usize,
    pub h_factor: f64,
    /// `fixed` or `computed`
    pub normalisation: String,
    /// The fixed pre-factor (NaN when computed).
    pub c_n: f64,
    /// Mean of `M_i / 3` over interior particles.
    pub moment_ratio: f64,
    pub ratio_quadratic: f64,
    pub ratio_cosine: f64,
    /// L_inf the diffusivity error alone causes at the last output time [% of delta T].
    pub predicted_linf_pct: f64,
    /// The time of that prediction [s].
    pub t_final: f64,
}

/// The operator variants the study compares.
pub fn variants() -> Vec<(f64, Normalisation)> {
    let mut v = Vec::new();
    for h in [1.2, 1.5] {
        for n in [Normalisation::Fixed(1.0), Normalisation::Fixed(1.1), Normalisation::Computed] {
            v.push((h, n));
        }
    }
    v
}

pub fn run(case: &Case, resolutions: &[usize]) -> Result<Vec<ConsistencyRow>> {
    let mut rows = Vec::new();
    for &n in resolutions {
        let real = case.kind.problem(n, case.n_pc)?;
        let dt = case.dt(real.mesh.dx(0), real.alpha_max(), case.kind.advective_speed())?;
        let t_final = *output_steps(&case.time.outputs, dt).iter().max().unwrap() as f64 * dt;
        let mut unit = real.clone();
        unit.materials = vec![Material { name: "unit".into(), rho: 1.0, k: 1.0, c: 1.0 }];
        unit.phase = Arc::new(|_| 0);
        let lx = unit.mesh.len[0];
        for (h_factor, norm) in variants() {
            let opts = ElpmpOptions { normalisation: norm, h_factor, ..ElpmpOptions::default() };
            let mut e = Elpmp::with_options(&unit, opts).map_err(|e| anyhow!("operator study at {n}: {e}"))?;
            let x = e.particles().x.clone();
            let h = h_factor * e.particles().volume[0].cbrt();
            let support = ThermalKernel::support(h);
            let interior: Vec<usize> = (0..x.len()).filter(|&i| x[i] > support && x[i] < lx - support).collect();
            let m = e.second_moment();
            let moment_ratio = interior.iter().map(|&i| m[i] / 3.0).sum::<f64>() / interior.len() as f64;
            let quad: Vec<f64> = x.iter().map(|x| (x - 0.5 * lx).powi(2)).collect();
            let rq = e.diffusion_rate(&quad);
            let ratio_quadratic = interior.iter().map(|&i| rq[i] / 2.0).sum::<f64>() / interior.len() as f64;
            let k = 2.0 * std::f64::consts::PI / lx;
            let cosf: Vec<f64> = x.iter().map(|x| (k * x).cos()).collect();
            let rc = e.diffusion_rate(&cosf);
            let (num, den) = x.iter().zip(&rc).fold((0.0, 0.0), |(a, b), (x, r)| {
                let lap = -k * k * (k * x).cos();
                (a + r * lap, b + lap * lap)
            });
            let ratio_cosine = num / den;
            let s = e.samples();
            let mut predicted = f64::NAN;
            for (i, r) in (0..s.len()).filter_map(|i| case.kind.reference().map(|r| (i, r))) {
                let p = [s.x[i], s.y[i], s.z[i]];
                if let Some(a) = r.scaled(p, t_final, ratio_quadratic) {
                    predicted = predicted.max((a - r.exact(p, t_final)?).abs());
                }
            }
            rows.push(ConsistencyRow {
                resolution: n,
                h_factor,
                normalisation: match norm {
                    Normalisation::Fixed(_) => "fixed".into(),
                    Normalisation::Computed => "computed".into(),
                    Normalisation::Current => "current".into(),
                    Normalisation::Moments(_) => "moments".into(),
                },
                c_n: match norm {
                    Normalisation::Fixed(c) => c,
                    Normalisation::Computed | Normalisation::Current | Normalisation::Moments(_) => f64::NAN,
                },
                moment_ratio,
                ratio_quadratic,
                ratio_cosine,
                predicted_linf_pct: 100.0 * predicted / case.kind.delta_t(),
                t_final,
            });
        }
    }
    Ok(rows)
}
