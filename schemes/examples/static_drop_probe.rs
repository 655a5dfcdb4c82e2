//! Where a static drop's spurious currents are, and what the drop does: the diagnostic behind
//! the static-drop section of `docs/paper-notes.md`.
//!
//! The drop of Gerris's `test/spurious` (Popinet 2009, J. Comput. Phys. 228, 5838, Sec. 5.1):
//! D = 0.4 in a free-slip box 2.5 D wide, D / h = 25.6 (64 x 64 cells), rho = sigma = 1 in both
//! fluids, mu = sqrt(D / La), run to tau = t mu / D^2. Every `every` steps it prints the drop's
//! centroid offset from the box centre [cells], the largest face speed [m/s] and its cell, the
//! number of cut cells and whether that set changed, and the range of the curvature over the
//! cut cells [1/m]; at the end the drop's mean velocity [m/s].
//!
//! ```text
//! cargo run --release -p schemes --example static_drop_probe -- LA TAU_END EVERY \
//!     [--interfacial] [--offset DX DY] [--tol TOL] [--cells N] [--block]
//! ```
//!
//! `--interfacial` takes `CurvatureCells::Interfacial` (default `Neighbours`), `--offset` moves
//! the centre by `(DX, DY)` cells (default 0 0: on a grid vertex), `--tol` sets both solver
//! tolerances (default 1e-14), `--cells` the cells across the box (default 64: D / h = 25.6; even),
//! `--block` also prints the fractions and curvatures of the 7 x 7
//! cells around the fastest face (`f|kappa`, `--` where no curvature is defined).

use schemes::flow::two_phase::curvature::{curvature_on, CurvatureCells, CurvatureField};
use schemes::flow::two_phase::shapes::ball_fraction;
use schemes::flow::two_phase::solver::{Fluid, TwoPhase, TwoPhaseParams};
use schemes::flow::two_phase::{Boundary, Grid};

fn usage() -> ! {
    eprintln!(
        "usage: static_drop_probe LA TAU_END EVERY [--interfacial] [--offset DX DY] [--tol TOL] [--cells N] [--block]"
    );
    std::process::exit(2)
}

fn number(v: Option<String>) -> f64 {
    v.and_then(|s| s.parse().ok()).unwrap_or_else(|| usage())
}

fn main() {
    let mut args = std::env::args().skip(1);
    let la = number(args.next());
    let tau_end = number(args.next());
    let every = number(args.next());
    if !(la > 0.0 && tau_end > 0.0 && every >= 1.0) {
        usage();
    }
    let every = every as usize;
    let (mut cells, mut offset, mut tol, mut block, mut n) = (CurvatureCells::Neighbours, [0.0; 2], 1e-14, false, 64);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--interfacial" => cells = CurvatureCells::Interfacial,
            "--offset" => offset = [number(args.next()), number(args.next())],
            "--tol" => tol = number(args.next()),
            "--block" => block = true,
            "--cells" => {
                let c = number(args.next());
                if !(c >= 8.0 && c % 2.0 == 0.0) {
                    usage();
                }
                n = c as usize;
            }
            _ => usage(),
        }
    }
    let h = 1.0 / n as f64;
    let g = Grid::new([n, n, 1], h, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let d = 0.4;
    let mu = (d / la).sqrt();
    let params = TwoPhaseParams {
        inner: Fluid { rho: 1.0, mu },
        outer: Fluid { rho: 1.0, mu },
        sigma: 1.0,
        gravity: [0.0; 3],
        cfl: 0.3,
        dt_max: f64::INFINITY,
        divergence_tol: tol,
        viscous_tol: tol,
        curvature_cells: cells,
        capillary_factor: 1.0,
        phase: Default::default(),
    };
    let f = ball_fraction(&g, [0.5 + offset[0] * h, 0.5 + offset[1] * h, 0.0], 0.2, true);
    // the largest difference of the fractions from their mirror images about the drop's
    // centre lines, in x and in y (a centre on a face or a cell centre: offsets in half cells)
    let mirror = |fr: &[f64], a: usize| {
        let twice = 2.0 * offset[a];
        if twice.fract() != 0.0 {
            return f64::NAN;
        }
        let mut worst = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                let k = n as isize - 1 + twice as isize - if a == 0 { i } else { j } as isize;
                if !(0..n as isize).contains(&k) {
                    continue;
                }
                let m = if a == 0 { g.idx(k as usize, j, 0) } else { g.idx(i, k as usize, 0) };
                worst = worst.max((fr[g.idx(i, j, 0)] - fr[m]).abs());
            }
        }
        worst
    };
    let (ax, ay) = (mirror(&f, 0), mirror(&f, 1));
    println!("La {la}, mu {mu:.6e} Pa s, {n} x {n} cells, {cells:?}, offset {offset:?} cells, tolerances {tol:e}");
    println!("initial fractions: largest mirror difference {ax:.1e} in x, {ay:.1e} in y");
    let mut s = TwoPhase::new(&g, params, f).unwrap();
    let t_end = tau_end * d * d / mu;
    let mut kf = CurvatureField::new(&g);
    let mut last_cut = Vec::new();
    while s.time() < t_end {
        let dt = s.stable_dt();
        s.step(dt).unwrap();
        if !s.steps().is_multiple_of(every) {
            continue;
        }
        let (u, fr) = (s.velocity(), s.fraction());
        let (mut um, mut at) = (0.0f64, [0usize; 3]);
        for c in 0..g.len() {
            for ua in u.iter().take(2) {
                if ua[c].abs() > um {
                    um = ua[c].abs();
                    at = g.cell(c);
                }
            }
        }
        curvature_on(&g, fr, cells, &mut kf).unwrap();
        let cut: Vec<usize> = (0..g.len()).filter(|&c| fr[c] > 0.0 && fr[c] < 1.0).collect();
        let (kmin, kmax) = cut
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &c| (lo.min(kf.kappa[c]), hi.max(kf.kappa[c])));
        let (mut cx, mut cy, mut vol) = (0.0, 0.0, 0.0);
        for (c, &fc) in fr.iter().enumerate() {
            let x = g.centre(g.cell(c));
            (cx, cy, vol) = (cx + fc * x[0], cy + fc * x[1], vol + fc);
        }
        println!(
            "t {:.3} s tau {:.3}: centroid {:+.3e} {:+.3e} cells, max face speed {um:.3e} m/s at {:?} (f {:.3e}), \
             {} cut cells{}, kappa {kmin:.6} to {kmax:.6}",
            s.time(),
            s.time() * mu / (d * d),
            (cx / vol - 0.5) / h,
            (cy / vol - 0.5) / h,
            &at[..2],
            fr[g.idx_of(at)],
            cut.len(),
            if cut != last_cut { " (changed)" } else { "" },
        );
        last_cut = cut;
        if block {
            for dj in (-3..=3isize).rev() {
                let row: Vec<String> = (-3..=3isize)
                    .map(|di| {
                        let c = g.idx_of(g.clamped(g.clamped(at, 0, di), 1, dj));
                        if kf.defined[c] {
                            format!("{:.4}|{:.8}", fr[c], kf.kappa[c])
                        } else {
                            format!("{:.4}|{:^10}", fr[c], "--")
                        }
                    })
                    .collect();
                println!("    {}", row.join(" "));
            }
        }
    }
    let (u, fr) = (s.velocity(), s.fraction());
    let (mut mx, mut my, mut vol) = (0.0, 0.0, 0.0);
    for c in 0..g.len() {
        let centre = |a: usize| 0.5 * (u[a][c] + g.neighbour(c, a, 1).map_or(0.0, |r| u[a][r]));
        (mx, my, vol) = (mx + fr[c] * centre(0), my + fr[c] * centre(1), vol + fr[c]);
    }
    println!(
        "end: t {:.4} s, {} steps, drop mean velocity {:+.3e} {:+.3e} m/s",
        s.time(),
        s.steps(),
        mx / vol,
        my / vol
    );
}
