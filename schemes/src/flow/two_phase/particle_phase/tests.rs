use super::*;
use crate::flow::two_phase::shapes::ball_fraction;

fn disc_grid(n: usize, bc: Boundary) -> Grid {
    Grid::new([n, n, 1], 1.0 / n as f64, [bc, bc, Boundary::Periodic]).unwrap()
}

/// A shear `u = U sin(2 pi y)` on the x faces and `v = V sin(2 pi x)` on the y faces
/// (divergence-free on the faces of a periodic grid).
fn shear(g: &Grid) -> [Vec<f64>; 3] {
    let mut u = [vec![0.0; g.len()], vec![0.0; g.len()], vec![0.0; g.len()]];
    for c in 0..g.len() {
        let x = g.centre(g.cell(c));
        u[0][c] = (2.0 * std::f64::consts::PI * x[1]).sin();
        u[1][c] = 0.7 * (2.0 * std::f64::consts::PI * x[0]).sin();
    }
    u
}

/// Seeding from the PLIC planes of a disc's fractions classifies the sub-lattice as the disc
/// does, so the particles' area is the lattice count of the disc, which converges erratically
/// (the lattice-point problem): at R = 0.2 and s = 2, measured 7.2e-3 of `pi R^2` on 40^2 cells
/// and 3.1e-4 on 160^2 (bounds 1e-2 and 1e-3); the fractions' own error is round-off.
#[test]
fn seeding_keeps_the_fraction_s_volume() {
    let area = std::f64::consts::PI * 0.04;
    for (n, tol) in [(40, 1e-2), (160, 1e-3)] {
        let g = disc_grid(n, Boundary::Periodic);
        let f = ball_fraction(&g, [0.513, 0.487, 0.0], 0.2, true);
        let pp = ParticlePhase::seed(&g, &f, ParticlePhaseOptions { per_axis: 2, ..Default::default() }).unwrap();
        assert_eq!(pp.len(), g.len() * 4);
        let err = (pp.inner_volume(&g) - area).abs() / area;
        assert!(err < tol, "{n}^2: relative area error {err}");
    }
}

/// The colour is a convex combination of the indicators: in `[0, 1]`, exactly 0 or 1 away from
/// the interface, and after the particles have been sheared no particle sits in a cell wholly
/// of the other fluid (for every `s` where the support covers the cell, module docs). Each
/// fluid keeps its particles.
#[test]
fn colour_is_bounded_and_agrees_with_the_particles() {
    let g = disc_grid(32, Boundary::Periodic);
    let f = ball_fraction(&g, [0.5, 0.5, 0.0], 0.25, true);
    let u = shear(&g);
    for s in 1..=3 {
        let mut pp = ParticlePhase::seed(&g, &f, ParticlePhaseOptions { per_axis: s, ..Default::default() }).unwrap();
        let inner = pp.inner_volume(&g);
        for _ in 0..20 {
            pp.advance(&g, &u, 0.01).unwrap();
        }
        assert_eq!(pp.inner_volume(&g), inner);
        let (c, _) = pp.colour(&g).unwrap();
        assert!(c.iter().all(|v| (0.0..=1.0).contains(v)));
        assert_eq!(c[g.idx(16, 16, 0)], 1.0, "s = {s}: the disc's centre");
        assert_eq!(c[g.idx(0, 0, 0)], 0.0, "s = {s}: the far corner");
        let cut = c.iter().filter(|v| **v > 0.0 && **v < 1.0).count();
        assert!(cut > 50, "s = {s}: {cut} cut cells");
        assert_eq!(pp.misplaced(&g, &c), 0, "s = {s}");
    }
}

/// A particle of fluid 1 moved into the middle of fluid 2 is counted, and its cell's colour is
/// no longer 0: the count sees what it should.
#[test]
fn a_stray_particle_is_seen() {
    let g = disc_grid(32, Boundary::FreeSlip);
    let f = ball_fraction(&g, [0.5, 0.5, 0.0], 0.2, true);
    let mut pp = ParticlePhase::seed(&g, &f, ParticlePhaseOptions::default()).unwrap();
    let (c0, _) = pp.colour(&g).unwrap();
    let i = pp.chi.iter().position(|&c| c == 1).unwrap();
    pp.x[i] = [0.1, 0.1, pp.x[i][2]];
    let (c, _) = pp.colour(&g).unwrap();
    let corner = g.idx(3, 3, 0);
    assert_eq!(c0[corner], 0.0);
    assert!(c[corner] > 0.0);
    // with the old colour the stray particle sits in a cell wholly of fluid 2
    assert_eq!(pp.misplaced(&g, &c0), 1);
    assert_eq!(pp.misplaced(&g, &c), 0);
}

/// The colour's bits do not depend on the thread count.
#[test]
fn colour_is_the_same_on_any_thread_count() {
    let g = Grid::new([16, 16, 16], 1.0 / 16.0, [Boundary::Periodic, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let f = ball_fraction(&g, [0.5, 0.45, 0.52], 0.3, true);
    let pp = ParticlePhase::seed(&g, &f, ParticlePhaseOptions::default()).unwrap();
    let run =
        |t: usize| rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap().install(|| pp.colour(&g).unwrap().0);
    let (one, three) = (run(1), run(3));
    assert!(one.iter().zip(&three).all(|(a, b)| a.to_bits() == b.to_bits()));
    assert_eq!(pp.misplaced(&g, &one), 0);
}

/// Bad options and a periodic axis too short for the kernel are refused with a message.
#[test]
fn bad_options_are_refused() {
    let g = disc_grid(16, Boundary::Periodic);
    let f = vec![0.0; g.len()];
    let e = ParticlePhase::seed(&g, &f, ParticlePhaseOptions { per_axis: 5, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("per_axis"), "{e}");
    let e = ParticlePhase::seed(&g, &f, ParticlePhaseOptions { h_factor: 0.1, ..Default::default() }).unwrap_err();
    assert!(e.to_string().contains("h_factor"), "{e}");
    let small = Grid::new([4, 16, 1], 1.0 / 16.0, [Boundary::Periodic; 3]).unwrap();
    let e = ParticlePhase::seed(
        &small,
        &vec![0.0; small.len()],
        ParticlePhaseOptions { per_axis: 1, ..Default::default() },
    )
    .unwrap_err();
    assert!(e.to_string().contains("periodic axis 0"), "{e}");
}
