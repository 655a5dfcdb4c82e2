//! The tests of [`super`] (`plic.rs`).

use super::*;

/// SplitMix64 (Steele, Lea & Flood 2014): a seeded, portable stream of `u64`.
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform on `[0, 1)`.
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn below(&mut self, n: u64) -> usize {
        (self.next_u64() % n) as usize
    }

    /// A direction uniform on the unit sphere (circle), by rejection from the cube.
    fn direction<const N: usize>(&mut self) -> [f64; N] {
        loop {
            let v = [0.0; N].map(|_: f64| 2.0 * self.uniform() - 1.0);
            let r2: f64 = v.iter().map(|c| c * c).sum();
            if (0.01..=1.0).contains(&r2) {
                return v.map(|c| c / r2.sqrt());
            }
        }
    }

    /// A unit normal in any octant: a [`Rng::direction`] for 60% of the draws, otherwise
    /// with one or two components zero, or one or two shrunk by a factor `10^-u`,
    /// `u` uniform on `[0, 17)` (nearly degenerate cuts), in equal shares.
    fn normal<const N: usize>(&mut self) -> [f64; N] {
        loop {
            let mut v = self.direction::<N>();
            let kind = self.below(10);
            let first = self.below(N as u64);
            let second = (first + 1 + self.below(N as u64 - 1)) % N;
            match kind {
                0 => v[first] = 0.0,
                1 if N == 3 => (v[first], v[second]) = (0.0, 0.0),
                2 => v[first] *= 10f64.powf(-17.0 * self.uniform()),
                3 if N == 3 => {
                    v[first] *= 10f64.powf(-17.0 * self.uniform());
                    v[second] *= 10f64.powf(-17.0 * self.uniform());
                }
                _ => {}
            }
            let len = v.iter().map(|c| c * c).sum::<f64>().sqrt();
            if len > 0.0 {
                return v.map(|c| c / len);
            }
        }
    }

    /// A fraction: uniform on `[0, 1)` half the time, else within `10^-u` of 0 or 1
    /// (`u` uniform on `[0, 16)`).
    fn fraction(&mut self) -> f64 {
        match self.below(4) {
            0 | 1 => self.uniform(),
            2 => 10f64.powf(-16.0 * self.uniform()),
            _ => 1.0 - 10f64.powf(-16.0 * self.uniform()),
        }
    }
}

/// `(sum_i min(m_i, 0), sum_i max(m_i, 0))`: the range of plane constants that cut the cell.
fn range<const N: usize>(m: [f64; N]) -> (f64, f64) {
    (m.iter().map(|&c| c.min(0.0)).sum(), m.iter().map(|&c| c.max(0.0)).sum())
}

/// Largest `|alpha(volume(alpha)) - alpha|` over the lower half of the plane constants and
/// `|volume(alpha(f)) - f|` over all fractions, for `count` [`Rng::normal`]s.
///
/// Only the lower half, `volume <= 1/2`, can carry `alpha` back to 1e-12: near a full
/// cell `1 - volume ~ (alpha_max - alpha)^3` falls below the spacing 1.1e-16 of doubles
/// next to 1 while `alpha_max - alpha` is still ~1e-5. The upper half of `m` is the lower
/// half of `-m` (complement symmetry, tested below), which the draws in all octants cover.
fn round_trip_errors<const N: usize>(
    seed: u64,
    count: usize,
    vol: fn([f64; N], f64) -> f64,
    inv: fn([f64; N], f64) -> f64,
) -> (f64, f64) {
    let mut rng = Rng(seed);
    let (mut worst_alpha, mut worst_f) = (0.0f64, 0.0f64);
    for _ in 0..count {
        let m = rng.normal::<N>();
        let (lo, hi) = range(m);
        let a = lo + 0.5 * (hi - lo) * rng.fraction();
        worst_alpha = worst_alpha.max((inv(m, vol(m, a)) - a).abs());
        let f = rng.fraction();
        worst_f = worst_f.max((vol(m, inv(m, f)) - f).abs());
    }
    (worst_alpha, worst_f)
}

#[test]
fn round_trip_3d() {
    // the closed-form inverse undoes the volume and the volume undoes the inverse, for
    // every octant and nearly degenerate normals; measured 3.3e-16 (alpha) and 4.4e-16 (f)
    let (ea, ef) = round_trip_errors::<3>(1, 100_000, volume, alpha);
    eprintln!("3D round trip: alpha {ea:.3e}, f {ef:.3e}");
    assert!(ea <= 1e-12 && ef <= 1e-12, "{ea:e}, {ef:e}");
}

#[test]
fn round_trip_2d() {
    // as in 3D; measured 2.2e-16 (alpha) and 2.2e-16 (f)
    let (ea, ef) = round_trip_errors::<2>(2, 100_000, volume_2d, alpha_2d);
    eprintln!("2D round trip: alpha {ea:.3e}, f {ef:.3e}");
    assert!(ea <= 1e-12 && ef <= 1e-12, "{ea:e}, {ef:e}");
}

/// All orderings of three components.
const PERMUTATIONS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];

#[test]
fn monotone_and_clamped() {
    let mut rng = Rng(3);
    let mut worst_drop = 0.0f64;
    for _ in 0..1000 {
        let m3 = rng.normal::<3>();
        let m2 = rng.normal::<2>();
        for (lo, hi, vol) in [
            (range(m3).0, range(m3).1, Box::new(move |a| volume(m3, a)) as Box<dyn Fn(f64) -> f64>),
            (range(m2).0, range(m2).1, Box::new(move |a| volume_2d(m2, a))),
        ] {
            // no volume below the least plane constant, the whole cell above the greatest
            assert_eq!(vol(lo), 0.0);
            assert_eq!(vol(lo - 1e-3), 0.0);
            assert_eq!(vol(hi), 1.0);
            assert_eq!(vol(hi + 1e-3), 1.0);
            // the cut-off volume never decreases as the plane moves along its normal (not
            // even by rounding at the region boundaries: measured decrease 0)
            let mut last = 0.0;
            for k in 0..=2000 {
                let v = vol(lo + (hi - lo) * (k as f64 / 2000.0 * 1.2 - 0.1));
                worst_drop = worst_drop.max(last - v);
                last = v;
            }
        }
    }
    eprintln!("largest decrease {worst_drop:.3e}");
    assert!(worst_drop <= 0.0);
}

#[test]
fn complement_and_permutation_symmetry() {
    let mut rng = Rng(4);
    let (mut worst_c, mut worst_p) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        let m = rng.normal::<3>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * (1.2 * rng.uniform() - 0.1);
        let v = volume(m, a);
        // the half-spaces m . x <= alpha and -m . x <= -alpha split the cell (measured
        // 4.4e-16 off)
        worst_c = worst_c.max((v + volume(m.map(|c| -c), -a) - 1.0).abs());
        // relabelling the axes moves the plane and the cell alike (measured 6.7e-16 off)
        for p in PERMUTATIONS {
            worst_p = worst_p.max((volume([m[p[0]], m[p[1]], m[p[2]]], a) - v).abs());
        }
        let m = rng.normal::<2>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * (1.2 * rng.uniform() - 0.1);
        let v = volume_2d(m, a);
        worst_c = worst_c.max((v + volume_2d([-m[0], -m[1]], -a) - 1.0).abs());
        worst_p = worst_p.max((volume_2d([m[1], m[0]], a) - v).abs());
    }
    eprintln!("complement {worst_c:.3e}, permutation {worst_p:.3e}");
    assert!(worst_c <= 1e-15 && worst_p <= 1e-15);
}

#[test]
fn known_values() {
    for k in 0..=100 {
        let a = k as f64 / 100.0;
        // a plane normal to an axis cuts off the slab 0 <= x_i <= alpha (x_i >= 1 - alpha
        // for a negative normal)
        for i in 0..3 {
            let mut m = [0.0; 3];
            m[i] = 1.0;
            assert!((volume(m, a) - a).abs() <= 1e-16);
            assert!((alpha(m, a) - a).abs() <= 1e-16);
            m[i] = -1.0;
            assert!((volume(m, -a) - (1.0 - a)).abs() <= 1e-16);
            assert!((volume_2d([m[i], 0.0], -a) - (1.0 - a)).abs() <= 1e-16);
        }
        assert!((volume_2d([0.0, 1.0], a) - a).abs() <= 1e-16);
    }
    // a plane through the centre halves the cell (point symmetry)
    assert_eq!(volume([1.0, 1.0, 1.0], 1.5), 0.5);
    assert_eq!(volume_2d([1.0, 1.0], 1.0), 0.5);
    let mut rng = Rng(5);
    for _ in 0..1000 {
        let m = rng.normal::<3>();
        assert!((volume(m, 0.5 * (m[0] + m[1] + m[2])) - 0.5).abs() <= 1e-15);
        let m = rng.normal::<2>();
        assert!((volume_2d(m, 0.5 * (m[0] + m[1])) - 0.5).abs() <= 1e-15);
    }
    // corner tetrahedron (triangle) with legs 0.3 / |m_i|
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-15 * b;
    assert!(close(volume([1.0, 1.0, 1.0], 0.3), 0.3f64.powi(3) / 6.0));
    assert!(close(alpha([1.0, 1.0, 1.0], 0.3f64.powi(3) / 6.0), 0.3));
    assert!(close(volume([1.0, -2.0, 4.0], -2.0 + 0.3), 0.3f64.powi(3) / 48.0));
    assert!(close(volume_2d([1.0, 1.0], 0.3), 0.045));
    assert!(close(volume_2d([-1.0, 2.0], -1.0 + 0.3), 0.0225));
}

#[test]
fn degenerate_normals() {
    // a zero normal: the half-space 0 <= alpha is everything or nothing
    assert_eq!(volume([0.0; 3], 0.0), 1.0);
    assert_eq!(volume([0.0; 3], -1e-300), 0.0);
    assert_eq!(volume_2d([0.0; 2], 2.0), 1.0);
    assert_eq!(alpha([0.0; 3], 0.3), 0.0);
    assert!(volume([f64::NAN, 1.0, 0.0], 0.5).is_nan());
    assert!(volume([f64::INFINITY, 1.0, 0.0], 0.5).is_nan());
    assert!(volume([1.0, 1.0, 0.0], f64::NAN).is_nan());
    assert!(alpha_2d([1.0, 0.0], f64::NAN).is_nan());
    // the plane does not change when m and alpha are scaled together, however far
    let (m, a) = ([0.3, -0.5, 0.8], 0.21);
    let v = volume(m, a);
    for s in [1e-305, 1e-150, 1e150, 1e300] {
        assert!((volume(m.map(|c| c * s), a * s) - v).abs() <= 1e-15, "scale {s}");
        assert!((alpha(m.map(|c| c * s), v) / s - a).abs() <= 1e-14, "scale {s}");
    }
    // a subnormal normal keeps the few digits it has
    assert!((volume([1e-320, 0.0, 0.0], 0.5e-320) - 0.5).abs() <= 1e-3);
    // fractions outside [0, 1] are clamped to the empty and the full cell
    assert_eq!(alpha(m, -0.5), -0.5);
    assert_eq!(alpha(m, 1.5), 1.1);
    assert_eq!(alpha_2d([-0.1, 0.7], 0.0), -0.1);
    assert_eq!(alpha_2d([-0.1, 0.7], 1.0), 0.7);
    assert_eq!(volume(m, f64::INFINITY), 1.0);
    assert_eq!(volume(m, f64::NEG_INFINITY), 0.0);
}

/// The exact volume of a plane's half-space in the box `[lo, lo + ext]` lies in
/// `[certain, possible] / N^3` (sub-cells of an `N^3` split entirely inside, at least
/// partly inside); also returns the midpoint estimate `inside / N^3`. In box volumes.
fn sample(m: [f64; 3], a: f64, lo: [f64; 3], ext: [f64; 3], n: usize) -> (f64, f64, f64) {
    let half: f64 = (0..3).map(|i| m[i].abs() * ext[i]).sum::<f64>() / (2 * n) as f64;
    let (mut certain, mut possible, mut inside) = (0u64, 0u64, 0u64);
    let h = 1.0 / n as f64;
    for i in 0..n {
        let x = m[0] * (lo[0] + ext[0] * (i as f64 + 0.5) * h);
        for j in 0..n {
            let y = x + m[1] * (lo[1] + ext[1] * (j as f64 + 0.5) * h);
            for k in 0..n {
                let d = y + m[2] * (lo[2] + ext[2] * (k as f64 + 0.5) * h) - a;
                certain += u64::from(d + half <= 0.0);
                possible += u64::from(d - half <= 0.0);
                inside += u64::from(d <= 0.0);
            }
        }
    }
    let n3 = (n * n * n) as f64;
    (certain as f64 / n3, possible as f64 / n3, inside as f64 / n3)
}

#[test]
fn matches_fine_sampling() {
    let mut rng = Rng(6);
    let mut worst = 0.0f64;
    // planes of uniform directions swept across the cell, through every region
    for k in 0..12 {
        let m = rng.direction::<3>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * (k as f64 + 0.5) / 12.0;
        let v = volume(m, a);
        let (certain, possible, mid) = sample(m, a, [0.0; 3], [1.0; 3], 200);
        // the exact volume is bracketed by the sub-cells surely and possibly inside ...
        assert!(certain <= v && v <= possible, "{v} not in [{certain}, {possible}]");
        // ... and the midpoint estimate is much closer than that bracket (measured 4.4e-6)
        worst = worst.max((mid - v).abs());
    }
    eprintln!("200^3 midpoint sampling: largest difference {worst:.3e}");
    assert!(worst <= 3e-5);
}

/// `(1/n^2) sum` of the exact length inside the half-space of the cell's columns along the
/// axis `w` of the largest `|m_w|`, at the midpoints of an `n x n` grid of columns: a
/// quadrature of a continuous piecewise-linear function, error `O(1/n^2)`.
fn column_quadrature(m: [f64; 3], a: f64, n: usize) -> f64 {
    let w = (0..3).max_by(|&i, &j| m[i].abs().total_cmp(&m[j].abs())).unwrap_or(0);
    let (u, v) = ((w + 1) % 3, (w + 2) % 3);
    let h = 1.0 / n as f64;
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..n {
            let t = ((a - m[u] * (i as f64 + 0.5) * h - m[v] * (j as f64 + 0.5) * h) / m[w]).clamp(0.0, 1.0);
            sum += if m[w] > 0.0 { t } else { 1.0 - t };
        }
    }
    sum * h * h
}

#[test]
fn matches_column_quadrature_for_many_planes() {
    let mut rng = Rng(7);
    let mut worst = 0.0f64;
    for _ in 0..2000 {
        let m = rng.normal::<3>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * rng.uniform();
        // every region of every orientation agrees with an independent quadrature
        // (measured 1.7e-6)
        worst = worst.max((volume(m, a) - column_quadrature(m, a, 256)).abs());
    }
    eprintln!("column quadrature 256^2: largest difference {worst:.3e}");
    assert!(worst <= 1e-5);
}

#[test]
fn two_d_is_three_d_with_a_zero_component() {
    let mut rng = Rng(8);
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let m = rng.normal::<2>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * (1.2 * rng.uniform() - 0.1);
        // a line in the square is the plane m . x = alpha in the cube, uniform in z
        // (measured 1.1e-16 off, boxes included)
        worst = worst.max((volume_2d(m, a) - volume([m[0], m[1], 0.0], a)).abs());
        let (blo, bhi) = ([0.5 * rng.uniform(), 0.5 * rng.uniform()], [0.5 + 0.5 * rng.uniform(), 1.0]);
        let in_box = volume_in_box([m[0], m[1], 0.0], a, [blo[0], blo[1], 0.0], [bhi[0], bhi[1], 1.0]);
        worst = worst.max((volume_in_box_2d(m, a, blo, bhi) - in_box).abs());
    }
    eprintln!("2D against 3D: largest difference {worst:.3e}");
    assert!(worst <= 1e-15);
}

#[test]
fn volume_in_box_matches_sampling() {
    let mut rng = Rng(9);
    let mut worst = 0.0f64;
    for _ in 0..10 {
        let m = rng.normal::<3>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * rng.uniform();
        let blo = [0.0; 3].map(|_: f64| 0.6 * rng.uniform());
        let ext = blo.map(|b| (1.0 - b) * (0.2 + 0.8 * rng.uniform()));
        let bhi = [blo[0] + ext[0], blo[1] + ext[1], blo[2] + ext[2]];
        let boxed = volume_in_box(m, a, blo, bhi) / (ext[0] * ext[1] * ext[2]);
        let (certain, possible, mid) = sample(m, a, blo, ext, 100);
        // the part of the half-space in the box, as a fraction of the box, is bracketed by
        // the box's sub-cells surely and possibly inside, and close to the midpoint count
        // (measured 3.6e-5)
        // (to the rounding of the box's volume)
        assert!(certain - 1e-15 <= boxed && boxed <= possible + 1e-15, "{boxed} not in [{certain}, {possible}]");
        worst = worst.max((mid - boxed).abs());
    }
    eprintln!("box 100^3 midpoint sampling: largest difference {worst:.3e}");
    assert!(worst <= 3e-4);
    // an empty box holds nothing
    assert_eq!(volume_in_box([1.0, 0.0, 0.0], 1.0, [0.2, 0.0, 0.0], [0.2, 1.0, 1.0]), 0.0);
    assert_eq!(volume_in_box_2d([1.0, 0.0], 1.0, [0.0, 0.7], [1.0, 0.3]), 0.0);
}

#[test]
fn sub_boxes_add_up_to_the_cell() {
    let mut rng = Rng(10);
    let mut worst = 0.0f64;
    for _ in 0..10_000 {
        let m = rng.normal::<3>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * (1.2 * rng.uniform() - 0.1);
        // the 8 half-size octants (4 quarters in 2D) tile the cell, so their volumes add up
        // to the cell's (measured 3.3e-16 off)
        let mut sum = 0.0;
        for corner in 0..8 {
            let blo = [0, 1, 2].map(|i| 0.5 * ((corner >> i) & 1) as f64);
            sum += volume_in_box(m, a, blo, blo.map(|b| b + 0.5));
        }
        worst = worst.max((sum - volume(m, a)).abs());
        let m = rng.normal::<2>();
        let (lo, hi) = range(m);
        let a = lo + (hi - lo) * (1.2 * rng.uniform() - 0.1);
        let mut sum = 0.0;
        for corner in 0..4 {
            let blo = [0, 1].map(|i| 0.5 * ((corner >> i) & 1) as f64);
            sum += volume_in_box_2d(m, a, blo, blo.map(|b| b + 0.5));
        }
        worst = worst.max((sum - volume_2d(m, a)).abs());
    }
    eprintln!("sub-boxes: largest difference {worst:.3e}");
    assert!(worst <= 1e-13);
}

/// Angle between two vectors [rad].
fn angle<const N: usize>(p: [f64; N], q: [f64; N]) -> f64 {
    let dot: f64 = (0..N).map(|i| p[i] * q[i]).sum();
    let pp: f64 = p.iter().map(|c| c * c).sum();
    let qq: f64 = q.iter().map(|c| c * c).sum();
    // |p x q|^2 = |p|^2 |q|^2 - (p . q)^2, by Lagrange's identity
    (pp * qq - dot * dot).max(0.0).sqrt().atan2(dot)
}

/// Fractions of the 3x3x3 block around the cell `[0, 1]^3` cut by `m . x = alpha`: the cell
/// at offset `o` sees the plane `m . (o + x) = alpha`.
fn plane_block(m: [f64; 3], a: f64) -> [[[f64; 3]; 3]; 3] {
    let mut block = [[[0.0; 3]; 3]; 3];
    for (i, plane) in block.iter_mut().enumerate() {
        for (j, row) in plane.iter_mut().enumerate() {
            for (k, cell) in row.iter_mut().enumerate() {
                let o = [i, j, k].map(|c| c as f64 - 1.0);
                *cell = volume(m, a - m[0] * o[0] - m[1] * o[1] - m[2] * o[2]);
            }
        }
    }
    block
}

/// The same for lines in 2D.
fn line_block(m: [f64; 2], a: f64) -> [[f64; 3]; 3] {
    let mut block = [[0.0; 3]; 3];
    for (i, row) in block.iter_mut().enumerate() {
        for (j, cell) in row.iter_mut().enumerate() {
            *cell = volume_2d(m, a - m[0] * (i as f64 - 1.0) - m[1] * (j as f64 - 1.0));
        }
    }
    block
}

/// Largest and RMS angle errors [rad] of Youngs' normal for `count` planes (3D, first) and
/// lines (2D, second) cutting the centre cell of the block. `through_centre`: [`Rng::normal`]s
/// through the cell's centre. Otherwise the planes a large sphere cuts the cells with:
/// uniform directions, `alpha` uniform on the cutting range and each plane weighted by that
/// range's width `sum_i |m_i|` (a plane of direction `m` cuts that many cells per area).
fn youngs_plane_errors(seed: u64, count: usize, through_centre: bool) -> [(f64, f64); 2] {
    let mut rng = Rng(seed);
    let mut out = [(0.0f64, 0.0f64); 2];
    for (dim, (worst, rms)) in out.iter_mut().enumerate() {
        let (mut sq, mut weights) = (0.0, 0.0);
        for _ in 0..count {
            let (e, w) = if dim == 0 {
                let m = if through_centre { rng.normal::<3>() } else { rng.direction::<3>() };
                let (lo, hi) = range(m);
                let a = if through_centre { 0.5 * (lo + hi) } else { lo + (hi - lo) * rng.uniform() };
                (angle(youngs_normal(&plane_block(m, a)), m), if through_centre { 1.0 } else { hi - lo })
            } else {
                let m = if through_centre { rng.normal::<2>() } else { rng.direction::<2>() };
                let (lo, hi) = range(m);
                let a = if through_centre { 0.5 * (lo + hi) } else { lo + (hi - lo) * rng.uniform() };
                (angle(youngs_normal_2d(&line_block(m, a)), m), if through_centre { 1.0 } else { hi - lo })
            };
            *worst = worst.max(e);
            sq += w * e * e;
            weights += w;
        }
        *rms = (sq / weights).sqrt();
    }
    out
}

#[test]
fn youngs_normal_of_a_plane() {
    // Youngs' normal is not exact for planes, but close. Measured over 10^5 planes:
    // through the centre (`Rng::normal`s): largest error 0.0337 rad in 3D, 0.0248 in 2D;
    // anywhere in the cell (uniform directions): 0.0673 in 3D, 0.0648 in 2D.
    let centre = youngs_plane_errors(11, 100_000, true);
    let anywhere = youngs_plane_errors(12, 100_000, false);
    assert!(centre[0].0 <= 0.04 && centre[1].0 <= 0.03, "{centre:?}");
    assert!(anywhere[0].0 <= 0.075 && anywhere[1].0 <= 0.075, "{anywhere:?}");
    // exact for the axis-aligned and the diagonal planes (by symmetry)
    for m in [[0.0, 0.0, -1.0], [1.0, 1.0, 1.0], [1.0, -1.0, 0.0], [0.0, 2.0, 2.0]] {
        assert!(angle(youngs_normal(&plane_block(m, alpha(m, 0.3))), m) <= 1e-7);
    }
    for m in [[0.0, -1.0], [1.0, 1.0], [-3.0, 3.0]] {
        assert!(angle(youngs_normal_2d(&line_block(m, alpha_2d(m, 0.7))), m) <= 1e-7);
    }
    // no gradient, no direction
    assert_eq!(youngs_normal(&[[[0.4; 3]; 3]; 3]), [0.0; 3]);
    assert_eq!(youngs_normal_2d(&[[1.0; 3]; 3]), [0.0; 2]);
}

/// Fraction of the cell `[lo, lo + 1]` (`N` = 2 or 3 dimensions) inside the ball of radius
/// `r` about `c`: exactly 0 or 1 for cells clear of the sphere, else the midpoint rule on an
/// `n^(N-1)` grid of columns along the axis of the largest `|x - c|` at the cell centre (the
/// surface is a graph of slope at most `sqrt 2` over the others there), each column's
/// length inside the ball exact.
fn ball_fraction<const N: usize>(c: [f64; N], r: f64, lo: [f64; N], n: usize) -> f64 {
    let (mut near, mut far) = (0.0, 0.0);
    for d in 0..N {
        let (a, b) = (lo[d] - c[d], lo[d] + 1.0 - c[d]);
        near += if a > 0.0 {
            a * a
        } else if b < 0.0 {
            b * b
        } else {
            0.0
        };
        far += (a * a).max(b * b);
    }
    if far <= r * r {
        return 1.0;
    }
    if near >= r * r {
        return 0.0;
    }
    let w = (0..N).max_by(|&i, &j| (lo[i] + 0.5 - c[i]).abs().total_cmp(&(lo[j] + 0.5 - c[j]).abs())).unwrap_or(0);
    let others: Vec<usize> = (0..N).filter(|&d| d != w).collect();
    let columns = n.pow(others.len() as u32);
    let h = 1.0 / n as f64;
    let mut sum = 0.0;
    for col in 0..columns {
        let mut rho2 = 0.0;
        let mut rest = col;
        for &d in &others {
            let x = lo[d] + ((rest % n) as f64 + 0.5) * h - c[d];
            rest /= n;
            rho2 += x * x;
        }
        if rho2 < r * r {
            let half = (r * r - rho2).sqrt();
            let top = (c[w] + half).min(lo[w] + 1.0);
            let bottom = (c[w] - half).max(lo[w]);
            sum += (top - bottom).max(0.0);
        }
    }
    sum / columns as f64
}

/// Largest and RMS angle errors of Youngs' normal against the radial direction at the
/// centres of the cut cells of a sphere (3D) of radius `r` cells, off the grid's symmetry
/// points, its fractions from [`ball_fraction`] with `n` columns a direction.
fn youngs_sphere_errors(r: f64, n: usize) -> (f64, f64) {
    let g = (2.0 * r).ceil() as usize + 6;
    let c = [0.31, 0.17, 0.43].map(|o| 0.5 * g as f64 + o);
    let at = |i: usize, j: usize, k: usize| (i * g + j) * g + k;
    let mut f = vec![0.0; g * g * g];
    for i in 0..g {
        for j in 0..g {
            for k in 0..g {
                f[at(i, j, k)] = ball_fraction(c, r, [i, j, k].map(|x| x as f64), n);
            }
        }
    }
    let (mut worst, mut sq, mut count) = (0.0f64, 0.0, 0);
    for i in 1..g - 1 {
        for j in 1..g - 1 {
            for k in 1..g - 1 {
                if f[at(i, j, k)] <= 0.0 || f[at(i, j, k)] >= 1.0 {
                    continue;
                }
                let mut block = [[[0.0; 3]; 3]; 3];
                for (a, plane) in block.iter_mut().enumerate() {
                    for (b, row) in plane.iter_mut().enumerate() {
                        for (d, cell) in row.iter_mut().enumerate() {
                            *cell = f[at(i + a - 1, j + b - 1, k + d - 1)];
                        }
                    }
                }
                let radial = [i, j, k].map(|x| x as f64 + 0.5);
                let e = angle(youngs_normal(&block), [0, 1, 2].map(|d| radial[d] - c[d]));
                worst = worst.max(e);
                sq += e * e;
                count += 1;
            }
        }
    }
    (worst, (sq / count as f64).sqrt())
}

/// The same for a circle (2D) of radius `r` cells.
fn youngs_circle_errors(r: f64, n: usize) -> (f64, f64) {
    let g = (2.0 * r).ceil() as usize + 6;
    let c = [0.31, 0.17].map(|o| 0.5 * g as f64 + o);
    let mut f = vec![0.0; g * g];
    for i in 0..g {
        for j in 0..g {
            f[i * g + j] = ball_fraction(c, r, [i as f64, j as f64], n);
        }
    }
    let (mut worst, mut sq, mut count) = (0.0f64, 0.0, 0);
    for i in 1..g - 1 {
        for j in 1..g - 1 {
            if f[i * g + j] <= 0.0 || f[i * g + j] >= 1.0 {
                continue;
            }
            let mut block = [[0.0; 3]; 3];
            for (a, row) in block.iter_mut().enumerate() {
                for (b, cell) in row.iter_mut().enumerate() {
                    *cell = f[(i + a - 1) * g + j + b - 1];
                }
            }
            let e = angle(youngs_normal_2d(&block), [i as f64 + 0.5 - c[0], j as f64 + 0.5 - c[1]]);
            worst = worst.max(e);
            sq += e * e;
            count += 1;
        }
    }
    (worst, (sq / count as f64).sqrt())
}

#[test]
fn youngs_normal_of_a_sphere_converges_to_that_of_planes() {
    // Youngs' normal is first order: on a sphere it does not tend to the exact normal but,
    // as the radius grows and the sphere looks locally plane, to its error on planes
    // positioned as a sphere cuts cells (the second case of `youngs_plane_errors`), with the
    // curvature's share falling like 1/R. Measured (fractions from 32^2 columns a cell,
    // 64^2 changes them by under 1e-4 rad), largest and RMS error [rad] over the cut cells:
    //
    //   sphere R =  4:  0.0867  0.0260      circle R =   4:  0.0673  0.0238
    //             8:  0.0776  0.0266                    8:  0.0698  0.0249
    //            16:  0.0716  0.0266                   16:  0.0617  0.0256
    //            32:  0.0697  0.0266                   32:  0.0666  0.0253
    //                                                 128:  0.0641  0.0254
    //   planes:       0.0673  0.0266      lines:           0.0648  0.0254
    //
    // (a circle cuts few cells, so its largest error scatters about the lines' limit).
    let [planes, lines] = youngs_plane_errors(12, 100_000, false);
    let spheres = [4.0, 8.0, 16.0, 32.0].map(|r| youngs_sphere_errors(r, 32));
    for pair in spheres.windows(2) {
        assert!(pair[1].0 < pair[0].0, "largest error must fall with R: {spheres:?}");
    }
    assert!(spheres[1].0 <= 0.08, "R = 8: {:?}", spheres[1]);
    assert!(spheres[3].0 <= planes.0 + 0.005, "R = 32: {:?} against planes {planes:?}", spheres[3]);
    for s in &spheres[1..] {
        assert!((s.1 - planes.1).abs() <= 5e-4, "{s:?} against planes {planes:?}");
    }
    let circles = [4.0, 8.0, 16.0, 32.0, 128.0].map(|r| youngs_circle_errors(r, 256));
    for (i, c) in circles.iter().enumerate() {
        assert!(c.0 <= lines.0 + 0.006, "{c:?} against lines {lines:?}");
        assert!((c.1 - lines.1).abs() <= if i < 3 { 2e-3 } else { 3e-4 }, "{c:?} against lines {lines:?}");
    }
}
