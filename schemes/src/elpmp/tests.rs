use super::*;
use crate::mesh::Boundary;
use crate::{Material, Param};
use std::sync::Arc;

fn lattice_problem(n: usize) -> Problem {
    let mesh = Mesh::new([n, n, 3], [1.0, 1.0, 3.0 / n as f64], [Boundary::Periodic; 3]).unwrap();
    Problem {
        mesh,
        materials: vec![Material { name: "m".into(), rho: 1.0, k: 1.0, c: 1.0 }],
        phase: Arc::new(|_| 0),
        initial_t: Arc::new(|p| p[0] * p[0]),
        n_pc: 1,
        bounds: (0.0, 1.0),
        vof: None,
    }
}

/// Second moment of the kernel on a cubic lattice at h = 1.2 dx, by explicit shells:
/// `M = sum_shells count r^2 (-g(r/h)) / (pi h^5)` (dx = 1).
fn shell_moment(eta2: f64) -> f64 {
    let h: f64 = 1.2;
    let shells = [(1.0, 6.0), (2.0, 12.0), (3.0, 8.0), (4.0, 6.0), (5.0, 24.0)];
    shells
        .iter()
        .map(|&(r2, n): &(f64, f64)| {
            let q = r2.sqrt() / h;
            let g = if q < 1.0 { -3.0 + 2.25 * q } else { -0.75 * (2.0 - q).powi(2) / q };
            n * r2 * (-g) / (std::f64::consts::PI * h.powi(5)) * r2 / (r2 + eta2 * h * h)
        })
        .sum()
}

/// On a cubic lattice at h = 1.2 dx the cut kernel with c_n = 1 returns M/3 = 0.9817 of the
/// Laplacian; the eta^2 = 0.01 h^2 regularised textbook form returns 0.9734
/// (docs/paper-notes.md §17); the computed normalisation makes it exact.
#[test]
fn lattice_second_moment() {
    let prob = lattice_problem(12);
    let mut params = Params::new();
    params.insert("c_n".into(), Param::Num(1.0));
    let mut e = Elpmp::new(&prob, &params).unwrap();
    let m = e.second_moment();
    assert!((m[0] - shell_moment(0.0)).abs() < 1e-12, "{} vs {}", m[0], shell_moment(0.0));
    assert!((m[0] / 3.0 - 0.9817).abs() < 1e-4);
    assert!(m.iter().all(|v| (v - m[0]).abs() < 1e-12 * m[0]));
    let eta = Operator::new(ThermalKernel::TEXTBOOK, CloseRange::Eta2(0.01), &[1.0], ConductivityMean::Harmonic);
    let v = view(&e.p, &e.h, &e.cn, &[]);
    let me = eta.second_moment(&mut e.ws, &v);
    assert!((me[0] - shell_moment(0.01)).abs() < 1e-12);
    assert!((me[0] / 3.0 - 0.9734).abs() < 1e-4, "{}", me[0] / 3.0);
    let mut params = Params::new();
    params.insert("normalisation".into(), Param::Text("computed".into()));
    let mut e = Elpmp::new(&prob, &params).unwrap();
    assert!(e.second_moment().iter().all(|v| (v / 3.0 - 1.0).abs() < 1e-12));
}

#[test]
fn rejects_unknown_and_conflicting_params() {
    let prob = lattice_problem(6);
    let mut params = Params::new();
    params.insert("cn".into(), Param::Num(1.0));
    let e = Elpmp::new(&prob, &params).err().unwrap().to_string();
    assert!(e.contains("unknown parameter `cn`"), "{e}");
    let mut params = Params::new();
    params.insert("normalisation".into(), Param::Text("computed".into()));
    params.insert("c_n".into(), Param::Num(1.0));
    assert!(Elpmp::new(&prob, &params).is_err());
    let mut params = Params::new();
    params.insert("c_n".into(), Param::Num(-1.0));
    assert!(Elpmp::new(&prob, &params).err().unwrap().to_string().contains("c_n"));
}

/// `jitter` and `seed` reach the seeding: the particles move off the lattice and the
/// scheme still runs; a jitter outside `[0, 0.5)` is a bad parameter.
#[test]
fn jitter_moves_the_seeded_particles() {
    let prob = lattice_problem(6);
    let lattice = Elpmp::new(&prob, &Params::new()).unwrap();
    let mut params = Params::new();
    params.insert("jitter".into(), Param::Num(0.2));
    params.insert("seed".into(), Param::Num(4.0));
    let mut e = Elpmp::new(&prob, &params).unwrap();
    let moved = e.p.x.iter().zip(&lattice.p.x).filter(|(a, b)| a != b).count();
    assert_eq!(moved, e.p.len());
    let flow = Flow::at_rest(&prob.mesh);
    let dt = e.stable_dt(&flow);
    assert!(dt.is_finite() && dt > 0.0);
    e.advance(&flow, dt).unwrap();
    params.insert("jitter".into(), Param::Num(0.5));
    match Elpmp::new(&prob, &params) {
        Err(SchemeError::BadParam { key, .. }) => assert_eq!(key, "jitter"),
        other => panic!("jitter 0.5: {:?}", other.err()),
    }
}

/// A step above the bounded limit is refused.
#[test]
fn refuses_unstable_step() {
    let prob = lattice_problem(6);
    let mut e = Elpmp::new(&prob, &Params::new()).unwrap();
    let flow = Flow::at_rest(&prob.mesh);
    let lim = e.stable_dt(&flow);
    assert!(lim.is_finite() && lim > 0.0);
    assert!(matches!(e.advance(&flow, 1.01 * lim), Err(SchemeError::Unstable { .. })));
    assert!(e.advance(&flow, 0.99 * lim).is_ok());
}

/// `over_limit = "subcycle"`: a step of 3.5 bounded limits is taken as 4 diffusion steps on
/// particles at rest, the same bits as four steps of a quarter each by a scheme that
/// refuses; it stays bounded and conserves the heat to round-off, reports its 4 steps, and
/// refuses nothing (its stable step is unlimited).
#[test]
fn subcycled_step_is_the_short_steps_bit_for_bit() {
    let prob = lattice_problem(8);
    let kv = [("normalisation", "current"), ("motion", "interpolated")];
    let mut refusing = Elpmp::new(&prob, &params(&kv)).unwrap();
    let mut sub = Elpmp::new(&prob, &params(&[kv[0], kv[1], ("over_limit", "subcycle")])).unwrap();
    let flow = Flow::at_rest(&prob.mesh);
    let lim = refusing.stable_dt(&flow);
    assert!(lim.is_finite() && lim > 0.0);
    assert_eq!(sub.stable_dt(&flow), f64::INFINITY);
    assert_eq!(sub.diffusion_substeps(), Some(1));
    assert_eq!(refusing.diffusion_substeps(), None);
    let e0 = crate::compensated_sum(sub.p.t.iter().zip(&sub.p.heat_capacity).map(|(t, c)| t * c));
    let dt = 3.5 * lim;
    assert!(matches!(refusing.advance(&flow, dt), Err(SchemeError::Unstable { .. })));
    let mut refusing = Elpmp::new(&prob, &params(&kv)).unwrap();
    for _ in 0..4 {
        refusing.advance(&flow, dt / 4.0).unwrap();
    }
    sub.advance(&flow, dt).unwrap();
    assert_eq!(sub.diffusion_substeps(), Some(4));
    assert_eq!(sub.work().pairs, 4 * refusing.work().pairs);
    let bits = |e: &Elpmp| e.p.t.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&sub), bits(&refusing));
    let (lo, hi) = sub.p.t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| (a.min(t), b.max(t)));
    assert!(lo >= 0.0 && hi <= 1.0, "T in [{lo}, {hi}]");
    let e1 = crate::compensated_sum(sub.p.t.iter().zip(&sub.p.heat_capacity).map(|(t, c)| t * c));
    assert!((e1 - e0).abs() <= 1e-13 * e0.abs(), "{e0} -> {e1}");
}

/// How many steps a step over the limit takes: one within it, the fewest that fit beyond
/// it, never more than `MAX_SUBCYCLE`; a refusing scheme and a limit of zero or NaN refuse.
#[test]
fn over_limit_takes_the_fewest_bounded_steps() {
    use crate::sph_conduction::MAX_SUBCYCLE;
    let s = OverLimit::Subcycle;
    assert_eq!(s.steps(1.0, 1.0, "x").unwrap(), 1);
    assert_eq!(s.steps(1.0, f64::INFINITY, "x").unwrap(), 1);
    for (dt, lim) in [(1.0, 0.3), (2.0, 1.0), (0.7, 0.1), (1.0, 1.0 / 3.0), (5.0, 0.0051)] {
        let n = s.steps(dt, lim, "x").unwrap();
        assert!(dt / n as f64 <= lim && dt / (n - 1) as f64 > lim, "dt {dt} limit {lim}: {n}");
    }
    assert!(matches!(OverLimit::Refuse.steps(1.01, 1.0, "x"), Err(SchemeError::Unstable { .. })));
    assert!(OverLimit::Refuse.steps(1.0, 1.0, "x").is_ok());
    assert!(s.steps(1.0, 0.0, "x").is_err() && s.steps(1.0, f64::NAN, "x").is_err());
    assert_eq!(s.steps(1.0, 1.0 / MAX_SUBCYCLE as f64, "x").unwrap(), MAX_SUBCYCLE);
    let e = s.steps(1.0, 0.99 / MAX_SUBCYCLE as f64, "elpmp").unwrap_err().to_string();
    assert!(e.contains("elpmp") && e.contains("at most 1000"), "{e}");
}

fn params(pairs: &[(&str, &str)]) -> Params {
    let mut p = Params::new();
    for (k, v) in pairs {
        p.insert(k.to_string(), Param::Text(v.to_string()));
    }
    p
}

/// On one phase no pair crosses an interface: the series variant is the current one, bit
/// for bit, through steps of a sheared flow. On two phases it is not.
#[test]
fn series_interface_changes_nothing_in_one_phase() {
    let run = |two_phases: bool, series: bool| {
        let mut prob = lattice_problem(12);
        if two_phases {
            prob.materials.push(Material { name: "w".into(), rho: 800.0, k: 20.0, c: 4.0 });
            prob.phase = Arc::new(|p| usize::from(p[0] > 0.5));
        }
        let mut kv = vec![("normalisation", "current"), ("motion", "interpolated")];
        if series {
            kv.push(("interface", "series"));
        }
        let mut e = Elpmp::new(&prob, &params(&kv)).unwrap();
        let mut flow = Flow::at_rest(&prob.mesh);
        flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 6.0));
        for _ in 0..3 {
            let dt = 0.5 * e.stable_dt(&flow);
            e.advance(&flow, dt).unwrap();
        }
        e.samples().t.iter().map(|t| t.to_bits()).collect::<Vec<_>>()
    };
    assert_eq!(run(false, true), run(false, false));
    assert_ne!(run(true, true), run(true, false));
}
/// On an arrangement that the flow does not move, a step reuses what depends on the
/// positions alone (the normalisation, the depths, the neighbour lists): the bits of a
/// scheme that computes them all again at every step (restored from the last state into
/// a new one, whose workspace holds nothing), and after the second step no list is built.
/// In a flow that moves, every step builds its lists.
#[test]
fn a_still_arrangement_reuses_its_lists_and_changes_no_bit() {
    let lists_secs = |e: &mut Elpmp| {
        let rows = e.profile().unwrap().rows().to_vec();
        rows.iter().filter(|r| r.part == Part::Lists).map(|r| r.secs).sum::<f64>()
    };
    for kv in [
        vec![("normalisation", "fixed"), ("motion", "interpolated")],
        vec![("normalisation", "current")],
        vec![("normalisation", "current"), ("motion", "interpolated"), ("interface", "series")],
        vec![("normalisation", "current"), ("motion", "interpolated"), ("over_limit", "subcycle")],
    ] {
        let mut prob = lattice_problem(12);
        prob.materials.push(Material { name: "w".into(), rho: 800.0, k: 20.0, c: 4.0 });
        prob.phase = Arc::new(|p| usize::from(p[0] > 0.5));
        let still = Flow::at_rest(&prob.mesh);
        let mut e = Elpmp::new(&prob, &params(&kv)).unwrap();
        let mut fresh = Elpmp::new(&prob, &params(&kv)).unwrap();
        // a step over the bounded limit where the diffusion subcycles
        let dt = if kv.contains(&("over_limit", "subcycle")) { 2.5 } else { 0.5 } * e.dt_limit;
        for step in 0..4 {
            if step == 2 {
                e.profile().unwrap().start();
            }
            e.advance(&still, dt).unwrap();
            let mut again = Elpmp::new(&prob, &params(&kv)).unwrap();
            again.restore(fresh.state().unwrap()).unwrap();
            again.advance(&still, dt).unwrap();
            fresh = again;
            let (t, t_fresh) = (e.samples().t, fresh.samples().t);
            let moved = t.iter().zip(t_fresh).position(|(a, b)| a.to_bits() != b.to_bits());
            assert_eq!(moved, None, "{kv:?}: step {step} on kept lists moved this particle's temperature");
            assert_eq!(e.work().pairs, fresh.work().pairs, "{kv:?}: step {step}");
        }
        assert!(e.diffusion_steps > 1 || !kv.contains(&("over_limit", "subcycle")), "{kv:?} did not subcycle");
        assert_eq!(lists_secs(&mut e), 0.0, "{kv:?}: lists built on a still arrangement");
        // a sheared flow moves the particles: every step builds its lists
        let mut flow = Flow::at_rest(&prob.mesh);
        flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 6.0));
        e.profile().unwrap().start();
        e.advance(&flow, 0.5 * e.stable_dt(&flow).min(e.dt_limit)).unwrap();
        assert!(lists_secs(&mut e) > 0.0, "{kv:?}: no list built after the particles moved");
    }
}

/// The profile times every phase of the step and changes nothing it times: steps with it
/// on give the same bits as steps with it off; its pairs are the steps' pairs; a profile
/// left off times nothing.
#[test]
fn profile_names_the_phases_and_changes_no_bit() {
    let run = |profiled: bool| {
        let prob = lattice_problem(10);
        let mut e = Elpmp::new(&prob, &params(&[("normalisation", "current")])).unwrap();
        if profiled {
            e.profile().unwrap().start();
        }
        let mut flow = Flow::at_rest(&prob.mesh);
        flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.01 * (i as f64 - 5.0));
        let mut pairs = 0;
        for _ in 0..3 {
            let dt = 0.5 * e.stable_dt(&flow);
            e.advance(&flow, dt).unwrap();
            pairs += e.work().pairs;
        }
        let t: Vec<u64> = e.samples().t.iter().map(|t| t.to_bits()).collect();
        (t, pairs, e.profile().unwrap().clone())
    };
    let (t_on, pairs, prof) = run(true);
    let (t_off, _, off) = run(false);
    assert_eq!(t_on, t_off, "profiling moved a temperature");
    assert!(off.rows().is_empty(), "an unstarted profile timed {:?}", off.rows());
    let labels: Vec<String> = prof.rows().iter().map(|r| r.label()).collect();
    for want in [
        "motion",
        "volume sum: pairs",
        "second moment: lists",
        "exchange: bin",
        "exchange: lists",
        "exchange: pairs",
        "update",
    ] {
        assert!(labels.iter().any(|l| l == want), "no `{want}` in {labels:?}");
    }
    let exchange = prof.rows().iter().find(|r| r.label() == "exchange: pairs").unwrap();
    assert_eq!(exchange.pairs, pairs, "the profile's exchange pairs are not the steps' pairs");
    assert!(prof.rows().iter().all(|r| r.secs >= 0.0 && r.secs.is_finite()));
}

/// A box of `n x n x nz` cells with the given boundaries, particles jittered by `jitter`
/// of the spacing, with the given normalisation; two phases split at x = 0.43 if asked.
fn jittered(n: [usize; 3], bc: [Boundary; 3], jitter: f64, norm: &str, two_phase: bool) -> Elpmp {
    let len = n.map(|c| c as f64 / n[0] as f64);
    let mesh = Mesh::new(n, len, bc).unwrap();
    let materials = vec![
        Material { name: "a".into(), rho: 1.0, k: 1.0, c: 1.0 },
        Material { name: "b".into(), rho: 2.0, k: 3.0, c: 0.5 },
    ];
    let prob = Problem {
        mesh,
        materials,
        phase: if two_phase { Arc::new(|p| usize::from(p[0] > 0.43)) } else { Arc::new(|_| 0) },
        initial_t: Arc::new(|p| 300.0 + 10.0 * (3.0 * p[0]).sin() * (1.0 + p[1])),
        n_pc: 1,
        bounds: (290.0, 320.0),
        vof: None,
    };
    let mut params = Params::new();
    params.insert("normalisation".into(), Param::Text(norm.into()));
    params.insert("motion".into(), Param::Text("interpolated".into()));
    if jitter > 0.0 {
        params.insert("jitter".into(), Param::Num(jitter));
    }
    if norm == "moments" {
        params.insert("moment_tolerance".into(), Param::Num(1e-10));
    }
    Elpmp::new(&prob, &params).unwrap()
}

/// The moment-corrected weights on jittered particles (jitter 0.3, walls on every axis):
/// every particle's first moment vanishes and its second moment's trace is 3 to the
/// solve's tolerance (1e-10 here), so away from the walls (whose mirror images see the even extension,
/// not the field) the operator returns zero for a linear field and the exact Laplacian of
/// an isotropic quadratic. The current normalisation, on the same particles, leaves the
/// first moment: its error on the linear field is of order `jitter / h`.
#[test]
fn moment_weights_are_exact_for_linear_and_isotropic_fields_on_jittered_particles() {
    let walls = [Boundary::Wall; 3];
    let linear: fn([f64; 3]) -> f64 = |p| p[0] + 2.0 * p[1] - p[2];
    let quad: fn([f64; 3]) -> f64 = |p| (p[0] - 0.3).powi(2) + (p[1] - 0.6).powi(2) + p[2] * p[2];
    let mut worst = Vec::new();
    for norm in ["moments", "current"] {
        let mut e = jittered([12; 3], walls, 0.3, norm, false);
        if norm == "moments" {
            let (m, least) = e.weight_moments().unwrap();
            let h = e.h[0];
            let res = m
                .iter()
                .fold(0.0f64, |w, m| w.max((m[0].abs().max(m[1].abs()).max(m[2].abs())) * h).max((m[3] - 3.0).abs()));
            assert!(res <= 1e-10, "largest moment residual {res:.3e}");
            // positive by construction; how far they move from the kernel's is the check
            // (measured 0.262 to 4.78; bounds with a factor of about 2 on each side)
            assert!(least.0 > 0.1 && least.1 < 10.0, "weight factors {least:?}");
        }
        let reach = 2.0 * e.h[0] + 1e-9;
        let at = |e: &Elpmp, i: usize| [e.p.x[i], e.p.y[i], e.p.z[i]];
        let inner: Vec<usize> =
            (0..e.p.len()).filter(|&i| at(&e, i).iter().all(|&c| c > reach && c < 1.0 - reach)).collect();
        assert!(inner.len() > 100, "{} particles away from the walls", inner.len());
        let mut errs = [0.0f64; 2];
        let fields = [(linear, 0.0), (quad, 6.0)];
        for (err, (f, exact)) in errs.iter_mut().zip(fields) {
            let t: Vec<f64> = (0..e.p.len()).map(|i| f(at(&e, i))).collect();
            let rate = e.diffusion_rate(&t);
            *err = inner.iter().map(|&i| (rate[i] - exact).abs()).fold(0.0, f64::max);
        }
        worst.push(errs);
    }
    // the residual's share: 2 |grad T| (1e-10 / h) with |grad T| <= 2.5, h = 0.1 m, so 5e-9
    assert!(worst[0][0] < 1e-8, "moments: linear field, largest rate {:.3e}", worst[0][0]);
    assert!(worst[0][1] < 1e-8, "moments: isotropic quadratic, largest error {:.3e} of 6", worst[0][1]);
    assert!(worst[1][0] > 1.0, "current: linear field, largest rate {:.3e}, expected of order jitter / h", worst[1][0]);
}

/// The corrected weights keep the heat's pair antisymmetry: with two phases, unequal
/// densities, jittered particles and walls, a step changes the total heat by round-off
/// only and keeps every temperature inside the initial range; the step's bits do not
/// depend on the number of threads.
#[test]
fn moment_weights_conserve_and_bound_whatever_the_threads() {
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let bc = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];
            let mut e = jittered([12, 12, 3], bc, 0.2, "moments", true);
            let energy = |e: &Elpmp| e.p.t.iter().zip(&e.p.heat_capacity).map(|(t, c)| t * c).sum::<f64>();
            let (lo, hi) = e.p.t.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &t| (l.min(t), h.max(t)));
            let before = energy(&e);
            let flow = Flow::at_rest(&e.mesh);
            let dt = e.stable_dt(&flow);
            for _ in 0..5 {
                e.advance(&flow, dt).unwrap();
            }
            let change = (energy(&e) - before).abs() / before.abs();
            assert!(change < 1e-13, "relative heat change {change:.3e}");
            assert!(e.p.t.iter().all(|&t| t >= lo && t <= hi), "a temperature left [{lo}, {hi}]");
            e.p.t.clone()
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.iter().zip(&two).all(|(a, b)| a.to_bits() == b.to_bits()), "1 and 2 threads differ");
}

/// The moment weights' solve is profiled pass by pass and changes no bit for it: its
/// conjugate gradients count one pass over the listed pairs per iteration, its exchange
/// one.
#[test]
fn the_moment_solve_is_profiled_and_changes_no_bit() {
    let run = |profiled: bool| {
        let bc = [Boundary::Wall, Boundary::Periodic, Boundary::Periodic];
        let mut e = jittered([10, 10, 3], bc, 0.2, "moments", true);
        if profiled {
            e.profile().unwrap().start();
        }
        // jittered particles moved by a shear: a solve of more than one Newton step a step
        let mut flow = Flow::at_rest(&e.mesh);
        flow.v.indexed_iter_mut().for_each(|((i, _, _), v)| *v = 0.05 * (i as f64 - 5.0));
        let dt = 0.5 * e.stable_dt(&flow);
        e.advance(&flow, dt).unwrap();
        let w = e.weights.as_ref().unwrap();
        let listed = w.pairs.len() as u64;
        (e.p.t.iter().map(|t| t.to_bits()).collect::<Vec<_>>(), w.iterations as u64, listed, e.ws.profile.clone())
    };
    let (t_on, iterations, listed, prof) = run(true);
    let (t_off, ..) = run(false);
    assert_eq!(t_on, t_off, "profiling moved a temperature");
    let pairs = |label: &str| prof.rows().iter().find(|r| r.label() == label).map(|r| r.pairs);
    assert!(iterations > 0, "the solve took no iteration");
    assert_eq!(pairs("moment conjugate gradients: pairs"), Some(iterations * listed));
    assert_eq!(pairs("moment exchange: pairs"), Some(listed));
    for want in ["moment residual: pairs", "moment Newton weights and blocks: pairs"] {
        assert!(pairs(want).is_some_and(|p| p > 0 && p % listed == 0), "{want}: {:?}", prof.rows());
    }
}

/// `interpolation` reaches the motion: on a cellular (solenoidal, straining) flow the three
/// readings of the face velocities move the particles to different places, each the midpoint
/// rule on its own sampler to the bit; on a uniform flow, which all three reproduce, they agree
/// to round-off; an unknown value is refused naming the key.
#[test]
fn interpolation_parameter_chooses_the_motion_s_reading_of_the_faces() {
    const DT: f64 = 1e-3;
    let prob = lattice_problem(12);
    let l = 2.0 * std::f64::consts::PI;
    let cellular = Flow::from_fn(&prob.mesh, 0.0, |p| {
        let (x, y) = (l * p[0], l * p[1]);
        [x.sin() * y.cos(), -x.cos() * y.sin(), 0.0]
    });
    let uniform = Flow::from_fn(&prob.mesh, 0.0, |_| [0.3, -0.2, 0.1]);
    let moved = |flow: &Flow, name: &str| {
        let mut params = Params::new();
        params.insert("motion".into(), Param::Text("interpolated".into()));
        params.insert("interpolation".into(), Param::Text(name.into()));
        let mut e = Elpmp::new(&prob, &params).unwrap();
        let start = (e.p.x.clone(), e.p.y.clone(), e.p.z.clone());
        e.advance(flow, DT).unwrap();
        (start, [e.p.x.clone(), e.p.y.clone(), e.p.z.clone()])
    };
    let names = ["trilinear", "raviart-thomas", "solenoidal"];
    let runs: Vec<_> = names.iter().map(|n| moved(&cellular, n)).collect();
    let s = cellular.sampler();
    for (name, ((x0, y0, z0), end)) in names.iter().zip(&runs) {
        for i in 0..x0.len() {
            let read = |p: [f64; 3]| match *name {
                "trilinear" => s.velocity_at(p),
                "raviart-thomas" => s.raviart_thomas_at(p),
                _ => s.solenoidal_at(p),
            };
            let p = [x0[i], y0[i], z0[i]];
            let u0 = read(p);
            let xm: [f64; 3] = std::array::from_fn(|a| prob.mesh.wrap(a, p[a] + 0.5 * DT * u0[a]));
            let u = read(xm);
            for a in 0..3 {
                let want = prob.mesh.wrap(a, p[a] + DT * u[a]);
                assert_eq!(end[a][i].to_bits(), want.to_bits(), "{name}: particle {i} axis {a}");
            }
        }
    }
    let apart = |a: &[Vec<f64>; 3], b: &[Vec<f64>; 3]| {
        (0..3).flat_map(|k| a[k].iter().zip(&b[k]).map(|(x, y)| (x - y).abs())).fold(0.0f64, f64::max)
    };
    assert!(apart(&runs[0].1, &runs[1].1) > 1e-6 && apart(&runs[0].1, &runs[2].1) > 1e-6);
    let on_uniform: Vec<_> = names.iter().map(|n| moved(&uniform, n).1).collect();
    assert!(apart(&on_uniform[0], &on_uniform[1]) < 1e-15 && apart(&on_uniform[0], &on_uniform[2]) < 1e-15);
    let mut params = Params::new();
    params.insert("interpolation".into(), Param::Text("cubic".into()));
    let err = Elpmp::new(&prob, &params).err().expect("an unknown interpolation was accepted").to_string();
    assert!(err.contains("interpolation"), "{err}");
}
