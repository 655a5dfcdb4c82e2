//! Where an interface crosses a pair, from the particles' own phases: each particle's depth
//! inside its phase, from which [`crate::pair_conductivity`] gives the pair's series
//! conductivity across it.
//!
//! **The distances come from the particles alone**, never from a case's geometry, so any
//! interface shape works. Each particle's own-phase fraction
//!
//! ```text
//! chi_i = sum_{j same phase} V_j W_ij / sum_j V_j W_ij      (the particle itself included)
//! ```
//!
//! with the textbook M4 kernel is, next to a plane interface at depth `s` inside the particle's
//! phase, the fraction of the kernel's volume on its own side,
//! `Phi(s/h) = 1/2 + int_0^{s/h} w1(x) dx` with `w1(x) = 2 int_x^2 f(q) q dq` the kernel
//! integrated over a plane (`f` the M4 shape, `W = f / (pi h^3)`). Inverting `Phi` gives the
//! particle's depth [`depth_from_fraction`]; a pair across the interface then has
//! `d_i = depth_i`, `d_j = depth_j` along the normal, and since both depths scale with the
//! pair's cosine to the normal alike, their ratio is the same along the segment:
//! [`crate::pair_conductivity`]'s formula needs only the ratio. A curved interface adds an
//! error of order `h^2 kappa`.
//!
//! A particle whose fraction is at most 1/2 (the interface looks as if it had passed it, as at
//! a sharp corner) is given the least depth `MIN_DEPTH h`; one with no other phase in its
//! support keeps the kernel's reach `2h`.

use crate::kernel::{pair_h, ThermalKernel};
use crate::neighbours::lists::NbList;
use crate::sph_conduction::{sums_in_order, Operator, ParticleView, Workspace};

/// The least depth a particle is given, in smoothing lengths (the pair conductivity then tends
/// to the other phase's `2 k`).
pub const MIN_DEPTH: f64 = 1e-3;

/// Points of the table of `Phi` on `[0, 2]`.
const TABLE: usize = 4096;

/// The own-side kernel fraction `Phi(sigma)` at depth `sigma = s/h` from a plane, tabulated.
#[derive(Clone, Debug)]
pub struct PlaneFraction {
    phi: Vec<f64>,
}

impl Default for PlaneFraction {
    fn default() -> Self {
        Self::new()
    }
}

impl PlaneFraction {
    /// `Phi` at `TABLE` points, integrated in closed form piece by piece.
    pub fn new() -> Self {
        let phi = (0..TABLE).map(|k| 0.5 + plane_integral(2.0 * k as f64 / (TABLE - 1) as f64)).collect();
        Self { phi }
    }

    /// `Phi(sigma)` by linear interpolation of the table (`sigma` clamped to `[0, 2]`).
    pub fn fraction(&self, sigma: f64) -> f64 {
        let u = (sigma.clamp(0.0, 2.0) / 2.0) * (TABLE - 1) as f64;
        let k = (u.floor() as usize).min(TABLE - 2);
        let w = u - k as f64;
        self.phi[k] + w * (self.phi[k + 1] - self.phi[k])
    }

    /// The depth `sigma` whose fraction is `chi`: `MIN_DEPTH` for `chi <= Phi(MIN_DEPTH)`, 2 for
    /// `chi >= 1`; in between the inverse of the interpolated table (monotone, so exact to it).
    pub fn depth(&self, chi: f64) -> f64 {
        if chi.is_nan() || chi <= self.fraction(MIN_DEPTH) {
            return MIN_DEPTH;
        }
        if chi >= self.phi[TABLE - 1] {
            return 2.0;
        }
        // the first table point at or above chi
        let k = self.phi.partition_point(|&p| p < chi).max(1);
        let (lo, hi) = (self.phi[k - 1], self.phi[k]);
        let w = if hi > lo { (chi - lo) / (hi - lo) } else { 0.0 };
        let sigma = 2.0 * ((k - 1) as f64 + w) / (TABLE - 1) as f64;
        sigma.max(MIN_DEPTH)
    }
}

/// `int_0^s w1(x) dx` for the M4 shape, `w1(x) = 2 int_x^2 f(q) q dq` (h = 1): the fraction of
/// the kernel's volume in the slab `0 < x < s`. Exact polynomial pieces (`s` in `[0, 2]`).
fn plane_integral(s: f64) -> f64 {
    // F(q) = int f(q) q dq, piecewise; w1(x) = 2 (F2 - F(x)) with F continuous.
    // f(q) = (2-q)^3/4 - (1-q)^3 for q < 1, (2-q)^3/4 for 1 <= q < 2.
    let outer = |q: f64| {
        // int (2-q)^3 q / 4 dq = (1/4) int (8q - 12q^2 + 6q^3 - q^4) dq
        0.25 * (4.0 * q * q - 4.0 * q.powi(3) + 1.5 * q.powi(4) - q.powi(5) / 5.0)
    };
    let inner = |q: f64| {
        // minus int (1-q)^3 q dq = - int (q - 3q^2 + 3q^3 - q^4) dq
        -(0.5 * q * q - q.powi(3) + 0.75 * q.powi(4) - q.powi(5) / 5.0)
    };
    let f_cum = |q: f64| {
        if q < 1.0 {
            outer(q) + inner(q)
        } else {
            outer(q) + inner(1.0)
        }
    };
    let top = f_cum(2.0);
    let w1 = |x: f64| 2.0 * (top - f_cum(x));
    // w1 is a polynomial of degree 5 on [0, 1] and on [1, 2]: Gauss-Legendre with 5 points is
    // exact on each piece
    let gauss = |a: f64, b: f64| {
        const X: [f64; 5] =
            [-0.906_179_845_938_664, -0.538_469_310_105_683, 0.0, 0.538_469_310_105_683, 0.906_179_845_938_664];
        const W: [f64; 5] = [
            0.236_926_885_056_189,
            0.478_628_670_499_366,
            0.568_888_888_888_889,
            0.478_628_670_499_366,
            0.236_926_885_056_189,
        ];
        let (m, r) = (0.5 * (a + b), 0.5 * (b - a));
        X.iter().zip(W).map(|(x, w)| w * w1(m + r * x)).sum::<f64>() * r
    };
    let s = s.clamp(0.0, 2.0);
    if s <= 1.0 {
        gauss(0.0, s)
    } else {
        gauss(0.0, 1.0) + gauss(1.0, s)
    }
}

/// Every particle's own-phase fraction `chi_i` (see the module doc), textbook M4 kernel at the
/// pair smoothing length, the particle itself included.
pub fn own_phase_fraction(ws: &mut Workspace, p: &ParticleView) -> Vec<f64> {
    let (sums, _) = ws.gather::<2, false, _>("phase fraction", p, |s, a, b, _d, r2| {
        let h = pair_h(s.h[a], s.h[b]);
        if r2 >= 4.0 * h * h {
            return None;
        }
        Some(fraction_terms(s.volume[b], s.phase[a] == s.phase[b], r2, h))
    });
    sums.iter().enumerate().map(|(i, s)| fraction(p, i, s[0], s[1])).collect()
}

/// Pair `(a, b)`'s terms of the kernel sums of [`own_phase_fraction`] (all phases, own phase),
/// inside the support of `h`: `vb` the volume of `b` [m^3], `same` whether `b` is of `a`'s
/// phase.
#[inline(always)]
fn fraction_terms(vb: f64, same: bool, r2: f64, h: f64) -> [f64; 2] {
    let w = vb * ThermalKernel::TEXTBOOK.w(r2.sqrt(), h);
    [w, if same { w } else { 0.0 }]
}

/// Particle `i`'s own-phase fraction from its two kernel sums, itself included.
fn fraction(p: &ParticleView, i: usize, all: f64, own_phase: f64) -> f64 {
    let own = p.volume[i] * ThermalKernel::TEXTBOOK.w(0.0, p.h[i]);
    (own_phase + own) / (all + own)
}

/// Every particle's depth inside its own phase [m] ([`PlaneFraction::depth`] times `h_i`).
pub fn depths(ws: &mut Workspace, p: &ParticleView, plane: &PlaneFraction) -> Vec<f64> {
    own_phase_fraction(ws, p).iter().zip(p.h).map(|(&chi, &h)| plane.depth(chi) * h).collect()
}

/// [`Operator::second_moment`] and [`depths`] in one pass over the pairs, each the same bits as
/// on its own (every sum over the same pairs in the same order). With one smoothing length the
/// terms are computed in lanes and summed in list order ([`sums_in_order`]), the same bits as
/// the general gather (a test compares them).
pub fn second_moment_and_depths(
    op: &Operator,
    ws: &mut Workspace,
    p: &ParticleView,
    plane: &PlaneFraction,
) -> (Vec<f64>, Vec<f64>) {
    let uniform = p.h.first().is_some_and(|&h0| p.h.iter().all(|&h| h == h0));
    let sums = if uniform && !ws.general_moment {
        let h = p.h[0];
        let cpu = crate::cpu();
        ws.gather_lists::<3, false, true, _>("second moment and depths", p, |s, a, nb| {
            #[cfg(target_arch = "x86_64")]
            if cpu.avx512 {
                // SAFETY: the CPU has AVX-512 F and VL ([`crate::cpu`])
                return unsafe { moment_and_fraction_avx512(op, s, a, nb, h) };
            }
            #[cfg(target_arch = "x86_64")]
            if cpu.avx2 {
                // SAFETY: the CPU has AVX2 and FMA ([`crate::cpu`])
                return unsafe { moment_and_fraction_avx2(op, s, a, nb, h) };
            }
            moment_and_fraction(op, s, a, nb, h)
        })
        .0
    } else {
        ws.gather::<3, false, _>("second moment and depths", p, |s, a, b, _d, r2| {
            let h = pair_h(s.h[a], s.h[b]);
            if r2 >= 4.0 * h * h {
                return None;
            }
            let [all, own] = fraction_terms(s.volume[b], s.phase[a] == s.phase[b], r2, h);
            Some([op.moment_term(s.volume[b], s.cn[a], s.cn[b], r2, h), all, own])
        })
        .0
    };
    let moment = sums.iter().map(|s| s[0]).collect();
    let depth = sums.iter().enumerate().map(|(i, s)| plane.depth(fraction(p, i, s[1], s[2])) * p.h[i]).collect();
    (moment, depth)
}

/// The three sums of [`second_moment_and_depths`] of sorted particle `a`, one smoothing length
/// `h` ([`sums_in_order`]).
#[inline(always)]
fn moment_and_fraction(op: &Operator, s: &ParticleView, a: usize, nb: NbList, h: f64) -> ([f64; 3], u64) {
    let np = s.volume.len();
    assert!(s.cn.len() == np && s.phase.len() == np && a < np);
    let (ca, pa) = (s.cn[a], s.phase[a]);
    sums_in_order::<3>(
        nb,
        a,
        np,
        4.0 * h * h,
        #[inline(always)]
        |b, r2| {
            // SAFETY: `b < np` ([`sums_in_order`]), the length of every slice read (asserted above)
            let (vb, cb, pb) =
                unsafe { (*s.volume.get_unchecked(b), *s.cn.get_unchecked(b), *s.phase.get_unchecked(b)) };
            let [all, own] = fraction_terms(vb, pa == pb, r2, h);
            [op.moment_term(vb, ca, cb, r2, h), all, own]
        },
    )
}

/// [`moment_and_fraction`] compiled for AVX2: the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn moment_and_fraction_avx2(op: &Operator, s: &ParticleView, a: usize, nb: NbList, h: f64) -> ([f64; 3], u64) {
    moment_and_fraction(op, s, a, nb, h)
}

/// [`moment_and_fraction`] compiled for AVX-512: the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512vl,popcnt")]
unsafe fn moment_and_fraction_avx512(op: &Operator, s: &ParticleView, a: usize, nb: NbList, h: f64) -> ([f64; 3], u64) {
    moment_and_fraction(op, s, a, nb, h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Boundary;
    use crate::sph_conduction::{CloseRange, ConductivityMean};

    /// A cubic lattice of spacing 1 in `[0, nx) x [0, 6) x [0, 6)`, phase 0 (air) below
    /// `x_i` and phase 1 (water) above, carrying the steady two-phase profile: linear in each
    /// phase with the heat flux continuous (`k_0 g_0 = k_1 g_1`). Returns the largest heat rate
    /// of a particle within two supports of the interface, relative to the largest one-sided
    /// heat flow into a particle, and the depths found for the two columns next to it.
    fn steady_two_phase(x_i: f64, series: bool) -> (f64, f64, f64) {
        let (nx, n) = (24usize, 6usize);
        let k = [0.02587, 0.598];
        let g = [1.0 / k[0], 1.0 / k[1]];
        let (mut x, mut y, mut z, mut ph) = (vec![], vec![], vec![], vec![]);
        for i in 0..nx {
            for j in 0..n {
                for l in 0..n {
                    x.push(i as f64 + 0.5);
                    y.push(j as f64 + 0.5);
                    z.push(l as f64 + 0.5);
                    ph.push(u8::from(i as f64 + 0.5 > x_i));
                }
            }
        }
        let t: Vec<f64> = x.iter().zip(&ph).map(|(&x, &p)| g[p as usize] * (x - x_i)).collect();
        let np = x.len();
        let (vol, h, cn) = (vec![1.0; np], vec![1.2; np], vec![1.0; np]);
        let mut ws = Workspace::new(
            [nx as f64, n as f64, n as f64],
            [Boundary::Wall, Boundary::Periodic, Boundary::Periodic],
            2.4,
        )
        .unwrap();
        let plain = ParticleView { x: &x, y: &y, z: &z, t: &t, volume: &vol, h: &h, cn: &cn, phase: &ph, depth: &[] };
        let depth = depths(&mut ws, &plain, &PlaneFraction::new());
        let op = Operator::new(ThermalKernel::TEXTBOOK, CloseRange::Cut, &k, ConductivityMean::Harmonic);
        let op = if series { op.with_series_interface() } else { op };
        let sums = op.pair_sums(&mut ws, &ParticleView { depth: &depth, ..plain });
        let near = |i: usize| (x[i] - x_i).abs() < 4.8;
        let rate = (0..np).filter(|&i| near(i)).map(|i| sums.heat[i].abs()).fold(0.0, f64::max);
        // the heat the steady flux carries through one particle's face, k_0 g_0 dx^2
        let scale = k[0] * g[0];
        let col = |c: f64| (0..np).find(|&i| (x[i] - c).abs() < 1e-9).map(|i| depth[i]).unwrap();
        let below = (x_i - 0.5).floor() + 0.5;
        (rate / scale, col(below), col(below + 1.0))
    }

    /// The steady two-phase profile (linear in each phase, flux continuous) is a fixed point of
    /// the operator with the series conductance, to the accuracy of the located interface, and
    /// not with the harmonic one: the harmonic pair conductivity is right only for pairs cut at
    /// their midpoint (on the lattice, the nearest pairs are; the longer ones are not). The
    /// depths of the columns next to the interface are found within a tenth of a spacing
    /// (measured 0.550 for 0.5). On a lattice of equal volumes the particles' phases place the
    /// interface on a face whatever the profile says, so only a face is tested here.
    /// Measured: heat rate 1.28e-3 (series) against 1.88e-2 (harmonic) of the steady flux
    /// through one particle's face.
    #[test]
    fn steady_two_phase_profile_is_kept_with_the_series_conductance() {
        let x_i = 12.0;
        let (series, d_lo, d_hi) = steady_two_phase(x_i, true);
        let (harmonic, _, _) = steady_two_phase(x_i, false);
        let below = (x_i - 0.5).floor() + 0.5;
        eprintln!("x_i = {x_i}: depths {d_lo:.4} {d_hi:.4} against {:.4} {:.4}", x_i - below, below + 1.0 - x_i);
        eprintln!("x_i = {x_i}: relative heat rate {series:.2e} series, {harmonic:.2e} harmonic");
        assert!((d_lo - (x_i - below)).abs() < 0.1, "x_i = {x_i}: depth below {d_lo}");
        assert!((d_hi - (below + 1.0 - x_i)).abs() < 0.1, "x_i = {x_i}: depth above {d_hi}");
        assert!(series < 4e-3, "x_i = {x_i}: series leaves {series}");
        assert!(harmonic > 1e-2, "x_i = {x_i}: harmonic leaves only {harmonic}");
    }

    /// The fused pass returns the second moments and the depths of the two passes it replaces,
    /// bit for bit, on a disordered two-phase cloud with unequal smoothing lengths.
    #[test]
    fn fused_pass_equals_the_two_passes() {
        let (len, n) = ([1.0, 0.6, 0.3], 900);
        let mut seed = 12345u64;
        let mut r = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut x, mut y, mut z, mut h, mut ph) = (vec![], vec![], vec![], vec![], vec![]);
        for _ in 0..n {
            x.push(r() * len[0]);
            y.push(r() * len[1]);
            z.push(r() * len[2]);
            h.push(0.06 * (1.0 + 0.2 * r()));
            ph.push(u8::from(x[x.len() - 1] > 0.5));
        }
        let (t, vol, ones) = (vec![300.0; n], vec![1e-3; n], vec![1.0; n]);
        let hmax = h.iter().cloned().fold(0.0, f64::max);
        let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 2.0 * hmax).unwrap();
        let v = ParticleView { x: &x, y: &y, z: &z, t: &t, volume: &vol, h: &h, cn: &ones, phase: &ph, depth: &[] };
        let op = Operator::new(ThermalKernel::PAPER, CloseRange::Cut, &[0.02587, 0.598], ConductivityMean::Harmonic);
        let plane = PlaneFraction::new();
        let (m, d) = second_moment_and_depths(&op, &mut ws, &v, &plane);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&m), bits(&op.second_moment(&mut ws, &v)));
        let separate = depths(&mut ws, &v, &plane);
        assert_eq!(bits(&d), bits(&separate));
        // the cloud has particles near the interface (a depth under the kernel's reach)
        assert!(separate.iter().zip(&h).filter(|(d, h)| **d < 1.9 * **h).count() > 50);
        // one smoothing length: the fused pass in lanes against the general gather of the
        // same pass and against the two passes (the depths' always the general gather)
        let h = vec![0.06; n];
        let v = ParticleView { h: &h, ..v };
        let mut ws = Workspace::new(len, [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 0.12).unwrap();
        let (m, d) = second_moment_and_depths(&op, &mut ws, &v, &plane);
        ws.general_moment = true;
        let (mg, dg) = second_moment_and_depths(&op, &mut ws, &v, &plane);
        assert_eq!((bits(&m), bits(&d)), (bits(&mg), bits(&dg)), "the lanes are not the general gather");
        assert_eq!(bits(&d), bits(&depths(&mut ws, &v, &plane)));
        assert!(d.iter().filter(|&&d| d < 1.9 * 0.06).count() > 50);
    }

    /// `Phi` runs from 1/2 at the plane to 1 at the kernel's reach, and its slope at the plane
    /// is `w1(0)`, the kernel integrated over a plane through its centre.
    #[test]
    fn plane_fraction_spans_half_to_one() {
        let p = PlaneFraction::new();
        assert!((p.fraction(0.0) - 0.5).abs() < 1e-15);
        assert!((p.fraction(2.0) - 1.0).abs() < 1e-12, "{}", p.fraction(2.0));
        // w1(0) by a direct 1-D quadrature of 2 q f(q)
        let f = |q: f64| if q < 1.0 { 0.25 * (2.0 - q).powi(3) - (1.0 - q).powi(3) } else { 0.25 * (2.0 - q).powi(3) };
        let n = 200_000;
        let w10: f64 = (0..n).map(|k| (k as f64 + 0.5) * 2.0 / n as f64).map(|q| 2.0 * f(q) * q * 2.0 / n as f64).sum();
        let slope = (p.fraction(1e-3) - p.fraction(0.0)) / 1e-3;
        assert!((slope - w10).abs() < 1e-3 * w10, "slope {slope} against w1(0) {w10}");
    }

    /// The depth inverts the fraction to the table's accuracy (up to 1.9 h: towards the
    /// kernel's reach `Phi` flattens, and a depth there is ill-conditioned; 1.99 comes back
    /// within 1.1e-9).
    #[test]
    fn depth_inverts_fraction() {
        let p = PlaneFraction::new();
        for k in 1..191 {
            let s = 2.0 * k as f64 / 200.0;
            let back = p.depth(p.fraction(s));
            assert!((back - s).abs() < 1e-9, "{s} -> {back}");
        }
        assert_eq!(p.depth(0.3), MIN_DEPTH);
        assert_eq!(p.depth(f64::NAN), MIN_DEPTH);
        assert_eq!(p.depth(1.0), 2.0);
    }
}
