//! Hysing's case 1 (studies/flow/hysing.toml) on the particle phase at `h = 1 / N`: at every
//! `every` time [s] the circularity from the contour at 1/2 of the colour (what the benchmark
//! reports) and of the curvature's wider colour, and the cut cells (`0 < C < 1`) per cell of
//! contour length, a measure of how wide the band of mixed particles has grown. Evidence for
//! docs/paper-notes.md §37.
//!
//! ```text
//! cargo run --release -p schemes --example particle_hysing_probe -- N EVERY
//! ```

use schemes::flow::two_phase::curvature::CurvatureCells;
use schemes::flow::two_phase::diagnostics::{contour_circularity_2d, contour_length_2d};
use schemes::flow::two_phase::shapes::ball_fraction;
use schemes::flow::two_phase::solver::{Fluid, Phase, TwoPhase, TwoPhaseParams};
use schemes::flow::two_phase::{Boundary, Grid};

fn main() {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = a[0].parse().expect("N");
    let every: f64 = a[1].parse().expect("EVERY");
    let h = 1.0 / n as f64;
    let g = Grid::new([n, 2 * n, 1], h, [Boundary::FreeSlip, Boundary::NoSlip, Boundary::Periodic]).unwrap();
    let params = TwoPhaseParams {
        inner: Fluid { rho: 100.0, mu: 1.0 },
        outer: Fluid { rho: 1000.0, mu: 10.0 },
        sigma: 24.5,
        gravity: [0.0, -0.98, 0.0],
        cfl: 0.25,
        dt_max: 0.01,
        divergence_tol: 1e-10,
        viscous_tol: 1e-10,
        curvature_cells: CurvatureCells::Neighbours,
        capillary_factor: 1.0,
        phase: Phase::Particles(Default::default()),
    };
    let f = ball_fraction(&g, [0.5, 0.5, 0.0], 0.25, true);
    let mut s = TwoPhase::new(&g, params, f).unwrap();
    let mut next = 0.0;
    loop {
        if s.time() >= next - 1e-12 {
            let c = s.fraction();
            let wide = s.particle_phase().unwrap().curvature_colour(&g).unwrap();
            let cut = c.iter().filter(|v| **v > 0.0 && **v < 1.0).count();
            let per_length = cut as f64 / (contour_length_2d(&g, c, 0.5) / h);
            println!(
                "t {:.3}: circularity {:.4} (colour), {:.4} (curvature's colour); {per_length:.2} cut cells per cell of contour",
                s.time(),
                contour_circularity_2d(&g, c),
                contour_circularity_2d(&g, &wide)
            );
            next += every;
        }
        if s.time() >= 3.0 - 1e-12 {
            break;
        }
        let dt = s.stable_dt().min(3.0 - s.time());
        s.step(dt).unwrap();
    }
}
