//! How far the moment-corrected weights' second moment is from the identity on the slab's
//! particles: the diagnostic behind the anisotropy test of `docs/paper-notes.md` §35.
//!
//! The particles of `study slab:disordered` at `NX` (Nx x Nx/3 x 3 cells of 1.5 m / Nx, walls
//! in x, periodic in y and z, one particle per cell jittered by 0.2 of the spacing, a seeded
//! jitter of its own), moved by the slab's shear (Eq. 13: `y += (2 x_m - x) / (2 x_m) dx` a
//! step, x_m = 0.75 m) for as many steps as the study takes to 637 s (50 (Nx / 30)^2), or not
//! at all with `--static`. On that arrangement the weights are solved once and each
//! particle's second moment `S` printed as means and spreads over the bulk of the air
//! (0.45 to 0.7 m), over the air next to the interface (0.7 to 0.75 m) and over the bulk of the
//! water (0.8 to 1.05 m). The operator's diffusivity across the slab is `S_xx` times the
//! exact one for a field that varies along x only.
//!
//! ```text
//! cargo run --release -p schemes --example moment_anisotropy -- NX [--static] [--steps N]
//! ```

use schemes::kernel::ThermalKernel;
use schemes::mesh::Boundary;
use schemes::sph_conduction::moment_weights::MomentWeights;
use schemes::sph_conduction::{CloseRange, ConductivityMean, Operator, ParticleView, Workspace};

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(nx) = args.first().and_then(|a| a.parse::<usize>().ok()).filter(|&n| n >= 6 && n % 3 == 0) else {
        eprintln!("usage: moment_anisotropy NX [--static] [--steps N]  (NX a multiple of 3, at least 6)");
        std::process::exit(2);
    };
    let still = args.iter().any(|a| a == "--static");
    let steps_given = args.iter().position(|a| a == "--steps").map(|i| {
        args.get(i + 1).and_then(|v| v.parse::<usize>().ok()).unwrap_or_else(|| {
            eprintln!("--steps needs a whole number");
            std::process::exit(2)
        })
    });
    let (lx, ny, nz) = (1.5, nx / 3, 3);
    let dx = lx / nx as f64;
    let len = [lx, ny as f64 * dx, nz as f64 * dx];
    let mut seed = 11;
    let (mut x, mut y, mut z) = (vec![], vec![], vec![]);
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                x.push((i as f64 + 0.5 + 0.4 * (lcg(&mut seed) - 0.5)) * dx);
                y.push((j as f64 + 0.5 + 0.4 * (lcg(&mut seed) - 0.5)) * dx);
                z.push((k as f64 + 0.5 + 0.4 * (lcg(&mut seed) - 0.5)) * dx);
            }
        }
    }
    let steps = if still { 0 } else { steps_given.unwrap_or(50 * (nx / 30).pow(2)) };
    let xm = 0.75;
    for _ in 0..steps {
        for (xi, yi) in x.iter().zip(y.iter_mut()) {
            *yi = (*yi + (2.0 * xm - xi) / (2.0 * xm) * dx).rem_euclid(len[1]);
        }
    }
    let np = x.len();
    let (t, v, c) = (vec![0.0; np], vec![dx * dx * dx; np], vec![1.0; np]);
    let h = vec![1.2 * dx; np];
    let phase: Vec<u8> = x.iter().map(|&xi| u8::from(xi > xm)).collect();
    let view = ParticleView { x: &x, y: &y, z: &z, t: &t, volume: &v, h: &h, cn: &c, phase: &phase, depth: &[] };
    let bc = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];
    let op =
        Operator::new(ThermalKernel { c_n: 1.0, q_cut: 0.1 }, CloseRange::Cut, &[1.0, 1.0], ConductivityMean::Harmonic);
    let mut ws = Workspace::new(len, bc, ThermalKernel::support(1.2 * dx)).expect("workspace");
    let mut w = MomentWeights::new(np, bc, 1e-6, 5000);
    if let Err(e) = w.solve(&op, &mut ws, &view) {
        eprintln!("solve: {e}");
        std::process::exit(1);
    }
    let s = w.second_moments(&op, &mut ws, &view);
    println!("Nx = {nx}, {steps} shear steps, {np} particles; S = second moment of the corrected weights (trace 3)");
    println!(
        "{:<28} {:>10} {:>10} {:>10} {:>10} {:>10}",
        "region", "S_xx mean", "S_xx sd", "S_yy mean", "S_xy mean", "S_xy sd"
    );
    for (name, lo, hi) in [
        ("air bulk, 0.45-0.7 m", 0.45, 0.7),
        ("air at interface, 0.7-0.75", 0.7, 0.75),
        ("water bulk, 0.8-1.05 m", 0.8, 1.05),
    ] {
        let sel: Vec<&[f64; 6]> = s.iter().zip(&x).filter(|(_, &xi)| xi >= lo && xi < hi).map(|(s, _)| s).collect();
        let n = sel.len() as f64;
        let mean = |k: usize| sel.iter().map(|s| s[k]).sum::<f64>() / n;
        let sd = |k: usize| {
            let m = mean(k);
            (sel.iter().map(|s| (s[k] - m).powi(2)).sum::<f64>() / n).sqrt()
        };
        println!("{name:<28} {:>10.5} {:>10.5} {:>10.5} {:>10.5} {:>10.5}", mean(0), sd(0), mean(1), mean(3), sd(3));
    }
}
