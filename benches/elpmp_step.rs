//! Criterion benchmarks: one ELPMP step and its diffusion pair pass on the slab lattice.
//! Throughput is reported in particle-pair interactions per second.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use schemes::elpmp::Elpmp;
use schemes::mesh::{Boundary, Flow, Mesh};
use schemes::{Material, Params, Problem, Transport};
use std::sync::Arc;

/// The slab problem of `studies/slab.toml` at resolution `nx` (the same numbers).
fn slab(nx: usize) -> Problem {
    let dx = 1.5 / nx as f64;
    Problem {
        mesh: Mesh::new(
            [nx, nx / 3, 3],
            [1.5, 0.5, 3.0 * dx],
            [Boundary::Wall, Boundary::Periodic, Boundary::Periodic],
        )
        .unwrap(),
        materials: vec![
            Material { name: "air".into(), rho: 1.275, k: 0.02587, c: 718.0 },
            Material { name: "water".into(), rho: 1000.0, k: 0.598, c: 4181.3 },
        ],
        phase: Arc::new(|p| usize::from(p[0] >= 0.75)),
        initial_t: Arc::new(|p| if p[0] < 0.75 { 300.0 } else { 301.0 }),
        n_pc: 1,
        bounds: (300.0, 301.0),
    }
}

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("elpmp_step");
    for nx in [60, 120] {
        let p = slab(nx);
        let dx = 1.5 / nx as f64;
        let dt = 0.144 * dx * dx / (0.02587 / (1.275 * 718.0));
        let flow = Flow::from_fn(&p.mesh, 0.0, |x| [0.0, (1.5 - x[0]) / 1.5 * dx / dt, 0.0]);
        let mut s = Elpmp::new(&p, &Params::new()).unwrap();
        s.advance(&flow, dt).unwrap();
        g.throughput(Throughput::Elements(s.work().pairs));
        g.bench_function(format!("nx{nx}"), |b| b.iter(|| s.advance(&flow, dt).unwrap()));
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = step
}
criterion_main!(benches);
