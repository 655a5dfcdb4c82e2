//! The tests of [`super`] (`sph_conduction.rs`).

use super::*;
use crate::neighbours::image_displacement;
use crate::neighbours::lists::SPARE;

fn lcg(seed: &mut u64) -> f64 {
    *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

struct Cloud {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    t: Vec<f64>,
    v: Vec<f64>,
    h: Vec<f64>,
    c: Vec<f64>,
    p: Vec<u8>,
}

impl Cloud {
    /// Random particles with unequal volumes and smoothing lengths, two phases.
    fn random(n: usize, len: [f64; 3], seed: u64) -> Self {
        let mut s = seed;
        let mut c = Cloud { x: vec![], y: vec![], z: vec![], t: vec![], v: vec![], h: vec![], c: vec![], p: vec![] };
        for _ in 0..n {
            c.x.push(lcg(&mut s) * len[0]);
            c.y.push(lcg(&mut s) * len[1]);
            c.z.push(lcg(&mut s) * len[2]);
            c.t.push(300.0 + 50.0 * lcg(&mut s));
            let vol = 1e-3 * (0.5 + lcg(&mut s));
            c.v.push(vol);
            c.h.push(1.2 * vol.cbrt());
            c.c.push(1.0);
            c.p.push((lcg(&mut s) < 0.5) as u8);
        }
        c
    }
    fn view(&self) -> ParticleView<'_> {
        ParticleView {
            x: &self.x,
            y: &self.y,
            z: &self.z,
            t: &self.t,
            volume: &self.v,
            h: &self.h,
            cn: &self.c,
            phase: &self.p,
            depth: &[],
        }
    }
}

fn op() -> Operator {
    Operator::new(ThermalKernel::PAPER, CloseRange::Cut, &[0.02587, 0.598], ConductivityMean::Harmonic)
}

/// Unequal volumes and smoothing lengths, two phases, walls and periodic axes: the heat
/// exchanged sums to zero to round-off (relative to the total exchanged).
#[test]
fn pair_exchange_is_antisymmetric_with_unequal_volumes() {
    let len = [0.3, 0.2, 0.1];
    let cloud = Cloud::random(800, len, 3);
    let hmax = cloud.h.iter().cloned().fold(0.0, f64::max);
    let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * hmax).unwrap();
    let s = op().pair_sums(&mut ws, &cloud.view());
    let total: f64 = s.heat.iter().sum();
    let scale: f64 = s.heat.iter().map(|q| q.abs()).sum();
    assert!(scale > 0.0 && s.pairs > 10_000);
    assert!(total.abs() < 1e-14 * scale, "net heat {total} of {scale}");
    // A deliberately non-symmetric smoothing length breaks it: the test can fail.
    let bad_h: Vec<f64> = cloud.h.iter().enumerate().map(|(i, h)| h * (1.0 + 0.01 * (i % 3) as f64)).collect();
    let mut view = cloud.view();
    view.h = &bad_h;
    let sums = one_sided(&op(), &view, len);
    assert!(sums.abs() > 1e-10 * scale, "one-sided h should not conserve: {sums}");
}

/// With the series conductance across the interface the exchange stays antisymmetric bit
/// for bit, on one smoothing length (the lane exchange, in every wide build) and on many
/// (the general pass): the heat sums to zero to round-off. Depths that differ by side of
/// the pair break it (seen: a factor `1 + 1e-3 d_i` [m] left 6e-8 of the heat unbalanced).
#[test]
fn series_exchange_is_antisymmetric() {
    let len = [0.3, 0.2, 0.1];
    for uniform in [true, false] {
        let mut c = Cloud::random(800, len, 7);
        if uniform {
            c.h.iter_mut().for_each(|h| *h = 0.012);
        }
        let hmax = c.h.iter().cloned().fold(0.0, f64::max);
        let depth: Vec<f64> = (0..c.x.len()).map(|i| 1e-3 * (1.0 + (i * 37 % 11) as f64)).collect();
        let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * hmax).unwrap();
        let series = op().with_series_interface();
        let s = series.pair_sums(&mut ws, &ParticleView { depth: &depth, ..c.view() });
        let harmonic = op().pair_sums(&mut ws, &c.view());
        let total: f64 = s.heat.iter().sum();
        let scale: f64 = s.heat.iter().map(|q| q.abs()).sum();
        assert!(scale > 0.0 && s.pairs > 5_000, "{} pairs", s.pairs);
        assert!(total.abs() < 1e-14 * scale, "uniform h {uniform}: net heat {total} of {scale}");
        // the series values differ from the harmonic ones
        assert!(s.heat.iter().zip(&harmonic.heat).any(|(a, b)| (a - b).abs() > 1e-6 * scale / s.heat.len() as f64));
    }
}

/// Net heat when each side uses its own h (not the pair mean): brute force, all images.
fn one_sided(op: &Operator, p: &ParticleView, len: [f64; 3]) -> f64 {
    let n = p.x.len();
    let mut total = 0.0;
    for i in 0..n {
        for j in 0..n {
            if i == j {
                continue;
            }
            for (sx, ox) in [(-1.0, 0.0), (1.0, 0.0), (1.0, 2.0 * len[0])] {
                for my in -2..=2 {
                    for mz in -3..=3 {
                        let dx = image_displacement(p.x[i], p.x[j], sx, ox);
                        let dy = image_displacement(p.y[i], p.y[j], -1.0, my as f64 * len[1]);
                        let dz = image_displacement(p.z[i], p.z[j], -1.0, mz as f64 * len[2]);
                        let r2 = dx * dx + dy * dy + dz * dz;
                        let f = op.kernel.grad_over_r(r2, p.h[i]);
                        total += p.volume[i]
                            * p.volume[j]
                            * op.pair_conductivity(p.phase[i], p.phase[j])
                            * f
                            * (p.t[i] - p.t[j]);
                    }
                }
            }
        }
    }
    total
}

/// The same cloud with walls in x equals the doubled, periodic cloud with every particle
/// mirrored: mirror images give the adiabatic wall.
#[test]
fn wall_equals_mirrored_periodic_domain() {
    let len = [0.6, 0.3, 0.2];
    let c = Cloud::random(300, len, 11);
    let hmax = c.h.iter().cloned().fold(0.0, f64::max);
    let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * hmax).unwrap();
    let walled = op().pair_sums(&mut ws, &c.view());
    // doubled domain [0, 2L): original shifted by L, mirror at L - x
    let mut d = Cloud { x: vec![], y: vec![], z: vec![], t: vec![], v: vec![], h: vec![], c: vec![], p: vec![] };
    for i in 0..c.x.len() {
        for x in [len[0] + c.x[i], len[0] - c.x[i]] {
            d.x.push(x);
            d.y.push(c.y[i]);
            d.z.push(c.z[i]);
            d.t.push(c.t[i]);
            d.v.push(c.v[i]);
            d.h.push(c.h[i]);
            d.c.push(1.0);
            d.p.push(c.p[i]);
        }
    }
    let len2 = [2.0 * len[0], len[1], len[2]];
    let mut ws2 = Workspace::new(len2, [Boundary::Periodic; 3], 2.0 * hmax).unwrap();
    let doubled = op().pair_sums(&mut ws2, &d.view());
    for i in 0..c.x.len() {
        let (a, b) = (walled.heat[i], doubled.heat[2 * i]);
        assert!((a - b).abs() <= 1e-12 * (a.abs() + b.abs() + 1e-30) + 1e-20, "particle {i}: {a} vs {b}");
    }
}

/// The result does not depend on the thread count, bit for bit.
#[test]
fn gather_is_bit_identical_across_thread_counts() {
    let len = [0.3, 0.3, 0.1];
    let c = Cloud::random(3000, len, 5);
    let hmax = c.h.iter().cloned().fold(0.0, f64::max);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut ws = Workspace::new(len, [Boundary::Periodic; 3], 2.0 * hmax).unwrap();
            op().pair_sums(&mut ws, &c.view()).heat
        })
    };
    let a = run(1);
    let b = run(3);
    assert!(a.iter().zip(&b).all(|(x, y)| x.to_bits() == y.to_bits()));
}

/// The exchange compiled for AVX2 and for AVX-512 returns the bits of the portable one, and
/// each counts pairs without the particle itself. A build this CPU lacks
/// cannot run, so it is not compared, and the test says so ([`crate::wide_builds_to_compare`]).
#[test]
fn exchange_builds_agree_bit_for_bit() {
    let wide = crate::wide_builds_to_compare("exchange_builds_agree_bit_for_bit", &["avx2", "avx512"]);
    let mut compared = 0;
    let len = [0.3, 0.3, 0.1];
    let c = Cloud::random(400, len, 9);
    let s = c.view();
    let h = 0.03;
    let uk =
        UniformKernel { inv_h2: 1.0 / (h * h), cut2: 0.01, eta2: 0.0, coef: 1.1 / (h.powi(5) * std::f64::consts::PI) };
    let op = op();
    for a in [0, 17, 399] {
        // every particle within 2h (no images), the particle itself included
        let (mut b, mut r2) = (Vec::new(), Vec::new());
        for j in 0..c.x.len() {
            let d2 = (c.x[a] - c.x[j]).powi(2) + (c.y[a] - c.y[j]).powi(2) + (c.z[a] - c.z[j]).powi(2);
            if d2 < 4.0 * h * h {
                b.push(j as u32);
                r2.push(d2);
            }
        }
        let nb = NbList { b: &b, r2: &r2, d: [&[], &[], &[]] };
        let row = &op.k_rows[c.p[a] as usize];
        let portable = uniform_exchange::<false>(&uk, row, &op.k_phase, &s, a, nb);
        assert_eq!(portable.1 as usize, b.len() - 1);
        assert!(b.len() > 10 && portable.0[0] != 0.0 && portable.0[1] > 0.0);
        #[cfg(target_arch = "x86_64")]
        if wide.avx2 {
            compared += 1;
            // SAFETY: the CPU has AVX2 and FMA
            let wide = unsafe { uniform_exchange_avx2::<false>(&uk, row, &op.k_phase, &s, a, nb) };
            assert_eq!(wide.1, portable.1);
            assert_eq!(wide.0.map(f64::to_bits), portable.0.map(f64::to_bits));
        }
        #[cfg(target_arch = "x86_64")]
        if wide.avx512 {
            compared += 1;
            // SAFETY: the CPU has AVX-512 F and VL
            let wide = unsafe { uniform_exchange_avx512::<false>(&uk, row, &op.k_phase, &s, a, nb) };
            assert_eq!(wide.1, portable.1);
            assert_eq!(wide.0.map(f64::to_bits), portable.0.map(f64::to_bits));
        }
    }
    // three particles, each against every wide build the CPU has
    assert_eq!(compared, 3 * (usize::from(wide.avx2) + usize::from(wide.avx512)));
    let _ = wide;
}

/// A list naming a particle past the view is refused before any unchecked look-up, in a
/// release build too.
#[test]
#[should_panic(expected = "neighbour 20 outside the 20 particles")]
fn exchange_refuses_a_list_past_the_particles() {
    let c = Cloud::random(20, [0.1; 3], 4);
    let uk = UniformKernel { inv_h2: 1e4, cut2: 0.01, eta2: 0.0, coef: 1.0 };
    let (b, r2) = ([3u32, 20], [1e-5, 1e-5]);
    let nb = NbList { b: &b, r2: &r2, d: [&[], &[], &[]] };
    uniform_exchange::<false>(&uk, &op().k_rows[0], &op().k_phase, &c.view(), 0, nb);
}

/// The AVX2 and AVX-512 list builds return the portable build's lists, entry for entry and
/// bit for bit, through every kind of image (home, periodic shift, wall mirror), with and
/// without displacements and the particle itself. A build the CPU lacks cannot run and is not
/// compared, and the test says so ([`crate::wide_builds_to_compare`]).
#[test]
fn list_builds_agree_bit_for_bit() {
    let cpu = crate::wide_builds_to_compare("list_builds_agree_bit_for_bit", &["avx2", "avx512"]);
    let wide_builds: Vec<Build> =
        [(cpu.avx2, Build::Avx2), (cpu.avx512, Build::Avx512)].into_iter().filter(|b| b.0).map(|b| b.1).collect();
    /// Entries listed by the portable build, and entries compared with the wide ones.
    fn both<const D: bool, const X: bool>(ws: &mut Workspace, c: &Cloud, wide_builds: &[Build]) -> (usize, usize) {
        ws.load(&c.view());
        let s = ws.sorted();
        let support2 = ws.cells.support().powi(2);
        let mut visits = Vec::new();
        let (mut listed, mut compared) = (0, 0);
        let (mut portable, mut wide) = (Lists::default(), Lists::default());
        for cell in 0..ws.cells.n_cells() {
            ws.cells.visits(cell, &mut visits);
            let (a0, a1) = (ws.cells.start[cell] as usize, ws.cells.start[cell + 1] as usize);
            portable.reserve::<D>(candidates(&visits), a1 - a0);
            build_block::<D, X>(&s, a0, a1, &visits, support2, &mut portable, Build::Portable);
            for a in a0..a1 {
                let l = portable.list::<D>(a - a0);
                // the particle itself is listed exactly when X is false
                assert_eq!(l.b.iter().zip(l.r2).any(|(&b, &r2)| b as usize == a && r2 == 0.0), !X);
                listed += l.b.len();
            }
            for &build in wide_builds {
                wide.reserve::<D>(candidates(&visits), a1 - a0);
                build_block::<D, X>(&s, a0, a1, &visits, support2, &mut wide, build);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for m in 0..a1 - a0 {
                    let (p, w) = (portable.list::<D>(m), wide.list::<D>(m));
                    assert_eq!(p.b, w.b, "{build:?}");
                    assert_eq!(bits(p.r2), bits(w.r2), "{build:?}");
                    for (pd, wd) in p.d.iter().zip(&w.d) {
                        assert_eq!(bits(pd), bits(wd), "{build:?}");
                    }
                    compared += w.b.len();
                }
            }
        }
        (listed, compared)
    }
    // z thinner than the support: a neighbour through two periodic images
    let len = [1.0, 0.8, 0.2];
    let c = Cloud::random(1500, len, 21);
    let hmax = c.h.iter().cloned().fold(0.0, f64::max);
    let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * hmax).unwrap();
    let runs = [
        both::<false, false>(&mut ws, &c, &wide_builds),
        both::<true, true>(&mut ws, &c, &wide_builds),
        both::<false, true>(&mut ws, &c, &wide_builds),
        both::<true, false>(&mut ws, &c, &wide_builds),
    ];
    let (listed, compared) = runs.iter().fold((0, 0), |(l, c), r| (l + r.0, c + r.1));
    eprintln!("{listed} entries listed, {compared} compared with the builds {wide_builds:?}");
    assert!(listed > 100_000, "{listed} entries listed");
    // every list compared, entry for entry, with every build the CPU has
    assert_eq!(compared, wide_builds.len() * listed);
}

/// Visits cut to a slab's extent in z give every particle of the slab the list the whole
/// cell's visits give, entry for entry and bit for bit, through periodic images on a thin
/// axis and mirror images at walls, and test markedly fewer candidates. The same check with
/// the window shifted up half a support fails (a real neighbour is cut).
#[test]
fn windowed_visits_keep_every_neighbour() {
    fn compare(ws: &mut Workspace, c: &Cloud, raise: f64) -> Result<(usize, usize), String> {
        ws.load(&c.view());
        let s = ws.sorted();
        let support2 = ws.cells.support().powi(2);
        let (mut all, mut cut) = (Vec::new(), Vec::new());
        let (mut whole, mut windowed) = (Lists::default(), Lists::default());
        let (mut n_whole, mut n_cut) = (0, 0);
        for cell in 0..ws.cells.n_cells() {
            ws.cells.visits(cell, &mut all);
            for k in 0..ws.cells.slabs() {
                let (g0, g1) = ws.cells.slab(cell, k);
                if g0 == g1 {
                    continue;
                }
                let (lo, hi) = z_extent(&s.z[g0..g1]);
                let shift = raise * ws.cells.support();
                ws.cells.visits_within(cell, lo + shift, hi + shift, &mut cut);
                whole.reserve::<true>(candidates(&all), g1 - g0);
                windowed.reserve::<true>(candidates(&cut), g1 - g0);
                build_block::<true, true>(&s, g0, g1, &all, support2, &mut whole, Build::Portable);
                build_block::<true, true>(&s, g0, g1, &cut, support2, &mut windowed, Build::Portable);
                n_whole += (g1 - g0) * (candidates(&all) - SPARE);
                n_cut += (g1 - g0) * (candidates(&cut) - SPARE);
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for m in 0..g1 - g0 {
                    let (a, b) = (whole.list::<true>(m), windowed.list::<true>(m));
                    if a.b != b.b || bits(a.r2) != bits(b.r2) || (0..3).any(|k| bits(a.d[k]) != bits(b.d[k])) {
                        return Err(format!("particle {} of cell {cell}", g0 + m));
                    }
                }
            }
        }
        Ok((n_whole, n_cut))
    }
    let thin = ([1.0, 0.8, 0.2], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic]);
    let walls = ([0.6, 0.5, 0.5], [Boundary::Wall; 3]);
    for (len, bc) in [thin, walls] {
        let c = Cloud::random(1500, len, 33);
        let hmax = c.h.iter().cloned().fold(0.0, f64::max);
        let mut ws = Workspace::new(len, bc, 2.0 * hmax).unwrap();
        let (n_whole, n_cut) = compare(&mut ws, &c, 0.0).unwrap();
        assert!((n_cut as f64) < 0.9 * n_whole as f64, "{n_cut} of {n_whole} candidates tested");
        assert!(compare(&mut ws, &c, 0.5).is_err(), "a window shifted up went unnoticed");
    }
}

/// The one-smoothing-length push (branch-free, in lanes) is the general one, to round-off,
/// on a disordered cloud with walls and periodic images, coincident particles included.
#[test]
fn uniform_push_is_the_general_push() {
    let len = [0.4, 0.3, 0.1];
    let mut c = Cloud::random(1200, len, 17);
    c.h.iter_mut().for_each(|h| *h = 0.03);
    // two particles on top of each other: no push between them
    (c.x[1], c.y[1], c.z[1]) = (c.x[0], c.y[0], c.z[0]);
    let pressure: Vec<f64> = (0..c.x.len()).map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5).collect();
    let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 0.06).unwrap();
    let view = ParticleView { t: &pressure, ..c.view() };
    let fast = Operator::uniform_push(&mut ws, &view, 0.03);
    let general = Operator::push_any_h(&mut ws, &view);
    let scale = general.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 0.0);
    for (f, g) in fast.iter().zip(&general) {
        for k in 0..3 {
            assert!((f[k] - g[k]).abs() <= 1e-12 * scale, "{f:?} against {g:?}");
        }
    }
    assert!(fast.iter().all(|v| v.iter().all(|x| x.is_finite())));
}

/// Beside a plane interface, the tangential push has no part along the interface normal (the
/// other phase's kernel gradient, summed here by brute force) and is the free push less that
/// part; away from the other phase it is the free push bit for bit; and the one-smoothing-length
/// build's push is [`Operator::uniform_push`]'s bit for bit. Both builds (one `h`, any `h`).
#[test]
fn tangential_push_keeps_no_part_along_the_interface_normal() {
    let len = [0.4, 0.3, 0.2];
    for uniform in [true, false] {
        let mut c = Cloud::random(1500, len, 17);
        // walls mirror no particle of the other phase into a support: 2h < 0.2 m
        let mut s = 5;
        c.h.iter_mut().for_each(|h| *h = if uniform { 0.03 } else { 0.03 * (0.8 + 0.4 * lcg(&mut s)) });
        for i in 0..c.x.len() {
            c.p[i] = (c.x[i] < 0.2) as u8;
        }
        let hmax = c.h.iter().cloned().fold(0.0, f64::max);
        let pressure: Vec<f64> = (0..c.x.len()).map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5).collect();
        let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * hmax).unwrap();
        let free = Operator::consistency_push(&mut ws, &c.view(), &pressure, false);
        let tan = Operator::consistency_push(&mut ws, &c.view(), &pressure, true);
        if uniform {
            let view = ParticleView { t: &pressure, ..c.view() };
            let lanes = Operator::uniform_push_and_normal(&mut ws, &view, 0.03);
            assert!(free.iter().zip(&lanes).all(|(f, l)| (0..3).all(|k| f[k].to_bits() == l[k].to_bits())));
        }
        let scale = free.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
        let (mut beside, mut normal_part, mut whole) = (0, 0.0, 0.0);
        for i in 0..c.x.len() {
            let mut n = [0.0; 3];
            for j in 0..c.x.len() {
                if c.p[j] == c.p[i] {
                    continue;
                }
                let mut d = [c.x[i] - c.x[j], c.y[i] - c.y[j], c.z[i] - c.z[j]];
                for k in 1..3 {
                    d[k] -= len[k] * (d[k] / len[k]).round();
                }
                let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                let h = pair_h(c.h[i], c.h[j]);
                if r2 < 4.0 * h * h {
                    let g = c.v[j] * m4_grad_over_r_no_pairing(r2, h);
                    (0..3).for_each(|k| n[k] += g * d[k]);
                }
            }
            let nn = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if nn == 0.0 {
                assert!(
                    (0..3).all(|k| tan[i][k].to_bits() == free[i][k].to_bits()),
                    "particle {i} away from the interface"
                );
                continue;
            }
            beside += 1;
            let unit = n.map(|v| v / nn);
            let along = |g: &[f64; 3]| g[0] * unit[0] + g[1] * unit[1] + g[2] * unit[2];
            assert!(along(&tan[i]).abs() <= 1e-12 * scale, "particle {i}: {} along the normal", along(&tan[i]));
            let f = along(&free[i]);
            for k in 0..3 {
                assert!((tan[i][k] - (free[i][k] - f * unit[k])).abs() <= 1e-12 * scale, "particle {i}");
            }
            normal_part += f.abs();
            whole += free[i].iter().map(|v| v * v).sum::<f64>().sqrt();
        }
        // the free push has a normal part to take out: the check above can fail
        assert!(beside > 100 && normal_part > 0.2 * whole, "{beside} beside, normal part {normal_part} of {whole}");
    }
}

/// The volume sum of a regular lattice is close to 1 with the textbook kernel.
#[test]
fn lattice_density() {
    let n = 10;
    let dx = 0.1;
    let mut c = Cloud { x: vec![], y: vec![], z: vec![], t: vec![], v: vec![], h: vec![], c: vec![], p: vec![] };
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                c.x.push((i as f64 + 0.5) * dx);
                c.y.push((j as f64 + 0.5) * dx);
                c.z.push((k as f64 + 0.5) * dx);
                c.t.push(0.0);
                c.v.push(dx * dx * dx);
                c.h.push(1.2 * dx);
                c.c.push(1.0);
                c.p.push(0);
            }
        }
    }
    let mut ws = Workspace::new([1.0; 3], [Boundary::Periodic; 3], 2.4 * dx).unwrap();
    let phi = Operator::volume_sum(&mut ws, &c.view());
    for r in &phi {
        assert!((r - 1.0).abs() < 0.01, "phi = {r}");
    }
    // on a perfect lattice the consistency push vanishes
    let p: Vec<f64> = phi.iter().map(|v| v - phi[0]).collect();
    let g = Operator::consistency_push(&mut ws, &c.view(), &p, false);
    assert!(g.iter().all(|v| v.iter().all(|c| c.abs() < 1e-12)));
}

/// The second moment with one smoothing length (terms in lanes, summed in list order) is the
/// general gather's, bit for bit, through walls and periodic images, with the cut and with
/// the eta^2 close range and unequal normalisations; and its AVX2 and AVX-512 builds are the
/// portable one's on single lists (a build the CPU lacks is not compared, and the test says
/// so).
#[test]
fn second_moment_builds_agree_bit_for_bit() {
    let wide = crate::wide_builds_to_compare("second_moment_builds_agree_bit_for_bit", &["avx2", "avx512"]);
    let len = [0.3, 0.2, 0.1];
    let mut c = Cloud::random(900, len, 5);
    let h = 0.018;
    c.h.iter_mut().for_each(|v| *v = h);
    let mut s = 11;
    c.c.iter_mut().for_each(|v| *v = 0.8 + 0.4 * lcg(&mut s));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for close in [CloseRange::Cut, CloseRange::Eta2(0.01)] {
        let op = Operator::new(ThermalKernel::PAPER, close, &[0.02587, 0.598], ConductivityMean::Harmonic);
        let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * h).unwrap();
        let lanes = op.second_moment(&mut ws, &c.view());
        ws.general_moment = true;
        let general = op.second_moment(&mut ws, &c.view());
        assert!(lanes.iter().filter(|&&m| m > 0.0).count() > 800, "too few particles with neighbours");
        assert_eq!(bits(&lanes), bits(&general), "{close:?}");
        let v = c.view();
        let mut compared = 0;
        for a in [0, 17, 899] {
            let (mut b, mut r2) = (Vec::new(), Vec::new());
            for j in (0..c.x.len()).filter(|&j| j != a) {
                let d2 = (c.x[a] - c.x[j]).powi(2) + (c.y[a] - c.y[j]).powi(2) + (c.z[a] - c.z[j]).powi(2);
                // some listed pairs outside 2h, as the lists of a larger support hold
                if d2 < 6.0 * h * h {
                    b.push(j as u32);
                    r2.push(d2);
                }
            }
            let nb = NbList { b: &b, r2: &r2, d: [&[], &[], &[]] };
            let portable = moment_lanes(&op, &v, a, nb, h);
            assert!(portable.1 > 5 && (portable.1 as usize) < b.len());
            #[cfg(target_arch = "x86_64")]
            for (on, w) in [
                // SAFETY: each only where the CPU has the build (checked above)
                (wide.avx2, if wide.avx2 { Some(unsafe { moment_lanes_avx2(&op, &v, a, nb, h) }) } else { None }),
                (wide.avx512, if wide.avx512 { Some(unsafe { moment_lanes_avx512(&op, &v, a, nb, h) }) } else { None }),
            ] {
                if let (true, Some(w)) = (on, w) {
                    assert_eq!((w.0[0].to_bits(), w.1), (portable.0[0].to_bits(), portable.1));
                    compared += 1;
                }
            }
        }
        assert_eq!(compared, 3 * (usize::from(wide.avx2) + usize::from(wide.avx512)));
    }
}

/// Lists kept by the second moment for the exchange give the exchange the bits of lists built
/// anew, and are taken only on the positions they were built on: with one particle moved by
/// one ulp in between, the exchange builds its own (and still agrees with a fresh workspace).
#[test]
fn kept_lists_give_the_exchange_its_own_bits() {
    let len = [0.3, 0.2, 0.1];
    let mut c = Cloud::random(900, len, 8);
    let h = 0.018;
    c.h.iter_mut().for_each(|v| *v = h);
    let op = op();
    let bc = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let fresh = |c: &Cloud| {
        let mut ws = Workspace::new(len, bc, 2.0 * h).unwrap();
        let s = op.pair_sums(&mut ws, &c.view());
        (bits(&s.heat), bits(&s.conductance), s.pairs)
    };
    let mut ws = Workspace::new(len, bc, 2.0 * h).unwrap();
    ws.profile.start();
    // a first pass sets the pairs that say whether lists fit
    op.second_moment(&mut ws, &c.view());
    ws.keep_lists();
    op.second_moment(&mut ws, &c.view());
    let kept = op.pair_sums(&mut ws, &c.view());
    assert_eq!((bits(&kept.heat), bits(&kept.conductance), kept.pairs), fresh(&c));
    let lists = |ws: &Workspace| ws.profile.rows().iter().find(|r| r.label() == "exchange: lists").map(|r| r.secs);
    assert_eq!(lists(&ws), Some(0.0), "the exchange built lists it was given");
    // taken once: the next exchange builds its own
    op.pair_sums(&mut ws, &c.view());
    assert!(lists(&ws).unwrap() > 0.0);
    // kept, then a particle moves: the exchange builds its own and agrees with a fresh one
    ws.profile.start();
    ws.keep_lists();
    op.second_moment(&mut ws, &c.view());
    c.x[17] = f64::from_bits(c.x[17].to_bits() + 1);
    let moved = op.pair_sums(&mut ws, &c.view());
    assert!(lists(&ws).unwrap() > 0.0, "lists of other positions were taken");
    assert_eq!((bits(&moved.heat), bits(&moved.conductance), moved.pairs), fresh(&c));
    // kept on one thread, taken on two, which group the cells otherwise: built anew
    let c = Cloud::random(4000, len, 9);
    let c = Cloud { h: vec![0.012; 4000], ..c };
    let pool = |n| rayon::ThreadPoolBuilder::new().num_threads(n).build().unwrap();
    let mut ws = Workspace::new(len, bc, 0.024).unwrap();
    pool(1).install(|| {
        op.second_moment(&mut ws, &c.view());
        ws.keep_lists();
        op.second_moment(&mut ws, &c.view());
    });
    ws.profile.start();
    let two = pool(2).install(|| op.pair_sums(&mut ws, &c.view()));
    assert!(lists(&ws).unwrap() > 0.0, "lists of other groups were taken");
    let mut ws = Workspace::new(len, bc, 0.024).unwrap();
    let one = pool(1).install(|| op.pair_sums(&mut ws, &c.view()));
    assert_eq!((bits(&two.heat), bits(&two.conductance)), (bits(&one.heat), bits(&one.conductance)));
}
