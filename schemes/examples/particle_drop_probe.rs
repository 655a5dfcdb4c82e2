//! The static drop (studies/flow/static_drop.toml's base case) on the particle phase: first
//! the error of the seeded disc's curvature, `kappa R - 1` over the band `0.1 < C < 0.9`, from
//! the colour smoothed over 0.6 to 4 cells; then every `every` steps the capillary number of
//! the largest face speed, the solver's curvature's range over the band against `1 / R`, and
//! the colour's volume change. The evidence of docs/paper-notes.md §37.
//!
//! ```text
//! cargo run --release -p schemes --example particle_drop_probe -- PER_RADIUS STEPS EVERY [PER_AXIS] [INTERP]
//! ```

use schemes::flow::two_phase::colour_curvature::colour_curvature;
use schemes::flow::two_phase::curvature::{CurvatureCells, CurvatureField};
use schemes::flow::two_phase::particle_phase::ParticlePhaseOptions;
use schemes::flow::two_phase::shapes::ball_fraction;
use schemes::flow::two_phase::solver::{Fluid, Phase, TwoPhase, TwoPhaseParams};
use schemes::flow::two_phase::{Boundary, Grid};
use schemes::particles::Interpolation;

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let per_r: usize = a[0].parse().unwrap();
    let steps: usize = a[1].parse().unwrap();
    let every: usize = a[2].parse().unwrap();
    let per_axis: usize = a.get(3).map_or(2, |s| s.parse().unwrap());
    let interpolation = match a.get(4).map(String::as_str) {
        Some("solenoidal") => Interpolation::Solenoidal,
        Some("rt") => Interpolation::RaviartThomas,
        _ => Interpolation::Trilinear,
    };
    let r = 0.2;
    let h = r / per_r as f64;
    let n = (0.8 / h).round() as usize;
    let g = Grid::new([n, n, 1], h, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let mu = 5.7735e-3;
    let params = TwoPhaseParams {
        inner: Fluid { rho: 1.0, mu },
        outer: Fluid { rho: 1.0, mu },
        sigma: 1.0,
        gravity: [0.0; 3],
        cfl: 0.3,
        dt_max: 1.0,
        divergence_tol: 1e-10,
        viscous_tol: 1e-10,
        curvature_cells: CurvatureCells::Neighbours,
        capillary_factor: 1.0,
        phase: Phase::Particles(ParticlePhaseOptions { per_axis, interpolation, ..Default::default() }),
    };
    let f = ball_fraction(&g, [0.4131, 0.3887, 0.0], r, true);
    let mut s = TwoPhase::new(&g, params, f).unwrap();
    let v0: f64 = s.fraction().iter().sum();
    for hk in [0.6, 1.0, 1.5, 2.0, 3.0] {
        let c = s.particle_phase().unwrap().smoothed(&g, hk * h).unwrap();
        let mut k = CurvatureField::new(&g);
        colour_curvature(&g, &c, &mut k);
        let band: Vec<usize> = (0..g.len()).filter(|&i| c[i] > 0.1 && c[i] < 0.9).collect();
        let e: Vec<f64> = band.iter().map(|&i| k.kappa[i] * r - 1.0).collect();
        let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
        let (lo, hi) = e.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| (l.min(x), h.max(x)));
        println!("h_k {hk} h: kappa R - 1 over {} band cells: rms {rms:.3}, {lo:.3} to {hi:.3}", band.len());
    }
    let mut k = CurvatureField::new(&g);
    for step in 0..=steps {
        if step % every == 0 {
            let fr = s.fraction();
            k.kappa.clone_from(&s.curvature().kappa);
            let band: Vec<usize> = (0..g.len()).filter(|&c| fr[c] > 0.1 && fr[c] < 0.9).collect();
            let (lo, hi) = band
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &c| (l.min(k.kappa[c]), h.max(k.kappa[c])));
            let um = s.velocity().iter().take(2).flat_map(|u| u.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
            let vol: f64 = fr.iter().sum();
            println!(
                "step {step} t {:.4}: Ca {:.3e}, kappa R {:.3} to {:.3} over {} band cells, volume change {:+.3e}",
                s.time(),
                um * mu,
                lo * r,
                hi * r,
                band.len(),
                vol / v0 - 1.0
            );
        }
        if step < steps {
            let dt = s.stable_dt();
            s.step(dt).unwrap();
        }
    }
}
