//! Criterion benchmarks on the slab problem: the neighbour build, the diffusion pair pass, a
//! whole ELPMP step, a plain SPH step and a BQUICK step, at Nx = 60 and 120. Throughput is
//! reported in particle-pair interactions (or cell updates) per second.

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
        vof: None,
    }
}

fn neighbours_and_pairs(c: &mut Criterion) {
    use schemes::kernel::ThermalKernel;
    use schemes::particles::seed;
    use schemes::sph_conduction::{CloseRange, ConductivityMean, Operator, ParticleView, Workspace};
    let mut g = c.benchmark_group("pair_pass");
    for nx in [60, 120] {
        let p = slab(nx);
        let parts = seed(&p).unwrap();
        let h: Vec<f64> = parts.volume.iter().map(|v| 1.2 * v.cbrt()).collect();
        let ones = vec![1.0; parts.len()];
        let view = ParticleView {
            x: &parts.x,
            y: &parts.y,
            z: &parts.z,
            t: &parts.t,
            volume: &parts.volume,
            h: &h,
            cn: &ones,
            phase: &parts.phase,
            depth: &[],
        };
        let mut ws = Workspace::new(p.mesh.len, p.mesh.bc, 2.0 * h[0]).unwrap();
        let op = Operator::new(ThermalKernel::PAPER, CloseRange::Cut, &[0.02587, 0.598], ConductivityMean::Harmonic);
        let pairs = op.pair_sums(&mut ws, &view).pairs;
        g.throughput(Throughput::Elements(pairs));
        g.bench_function(format!("diffusion_nx{nx}"), |b| b.iter(|| op.pair_sums(&mut ws, &view)));
        g.throughput(Throughput::Elements(parts.len() as u64));
        g.bench_function(format!("cell_list_build_nx{nx}"), |b| {
            b.iter(|| ws.cells.update(&parts.x, &parts.y, &parts.z))
        });
    }
    g.finish();
}

fn other_schemes(c: &mut Criterion) {
    let mut g = c.benchmark_group("scheme_step");
    for nx in [60, 120] {
        let p = slab(nx);
        let dx = 1.5 / nx as f64;
        let dt = 0.144 * dx * dx / (0.02587 / (1.275 * 718.0));
        let flow = Flow::at_rest(&p.mesh);
        for name in ["sph", "bquick"] {
            let mut s = schemes::build(name, &p, &Params::new()).unwrap();
            let dt = dt.min(s.stable_dt(&flow));
            s.advance(&flow, dt).unwrap();
            let w = s.work();
            g.throughput(Throughput::Elements(if w.pairs > 0 { w.pairs } else { w.cell_updates }));
            g.bench_function(format!("{name}_nx{nx}"), |b| b.iter(|| s.advance(&flow, dt).unwrap()));
        }
    }
    g.finish();
}

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("elpmp_step");
    for nx in [60, 120] {
        let p = slab(nx);
        let dx = 1.5 / nx as f64;
        let dt = 0.144 * dx * dx / (0.02587 / (1.275 * 718.0));
        let flow = Flow::from_fn(&p.mesh, 0.0, |x| [0.0, (1.5 - x[0]) / 1.5 * dx / dt, 0.0]);
        let mut params = Params::new();
        params.insert("motion".into(), schemes::Param::Text("interpolated".into()));
        let mut s = Elpmp::new(&p, &params).unwrap();
        s.advance(&flow, dt).unwrap();
        g.throughput(Throughput::Elements(s.work().pairs));
        g.bench_function(format!("nx{nx}"), |b| b.iter(|| s.advance(&flow, dt).unwrap()));
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = step, neighbours_and_pairs, other_schemes
}
criterion_main!(benches);
