//! The tests of [`super`] (`curvature.rs`).

use super::*;
use std::f64::consts::PI;

/// SplitMix64 (Steele, Lea & Flood 2014): a seeded stream of numbers in `[0, 1)`.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// 8-point Gauss–Legendre nodes and weights on `[-1, 1]` (symmetric pairs).
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// Area of the disc of radius `r` centred at the origin inside `[x0, x1] x [y0, y1]`, exact:
/// the chord length `clamp(s, y0, y1) - clamp(-s, y0, y1)`, `s = sqrt(r^2 - x^2)`, is
/// integrated in x piece by piece between the points where `s` crosses `|y0|`, `|y1|`,
/// with `int s dx = (x s + r^2 asin(x / r)) / 2`.
fn disc_box_area(r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (a, b) = (x0.max(-r), x1.min(r));
    if r <= 0.0 || a >= b || y0 >= r || y1 <= -r {
        return 0.0;
    }
    let mut pts = vec![a, b];
    for y in [y0, y1] {
        if y.abs() < r {
            let t = (r * r - y * y).sqrt();
            pts.extend([-t, t].into_iter().filter(|&x| x > a && x < b));
        }
    }
    pts.sort_by(f64::total_cmp);
    let prim = |x: f64| 0.5 * (x * (r * r - x * x).max(0.0).sqrt() + r * r * (x / r).clamp(-1.0, 1.0).asin());
    let mut area = 0.0;
    for w in pts.windows(2) {
        let (p, q) = (w[0], w[1]);
        let s = (r * r - (0.5 * (p + q)).powi(2)).sqrt();
        let upper = if s >= y1 {
            y1 * (q - p)
        } else if s > y0 {
            prim(q) - prim(p)
        } else {
            y0 * (q - p)
        };
        let lower = if -s <= y0 {
            y0 * (q - p)
        } else if -s < y1 {
            prim(p) - prim(q)
        } else {
            y1 * (q - p)
        };
        area += upper - lower;
    }
    area
}

/// Volume of the ball of radius `r` centred at the origin inside the box `[lo, hi]`: the
/// disc areas of the (x, z) sections integrated in y by Gauss–Legendre on the pieces
/// between the y where the section's radius crosses the box's edge and corner distances
/// (where the integrand loses smoothness), each piece cut in 4.
fn ball_box_volume(r: f64, lo: [f64; 3], hi: [f64; 3]) -> f64 {
    let (a, b) = (lo[1].max(-r), hi[1].min(r));
    if a >= b {
        return 0.0;
    }
    let mut pts = vec![a, b];
    let mut qs = vec![lo[0] * lo[0], hi[0] * hi[0], lo[2] * lo[2], hi[2] * hi[2]];
    for x in [lo[0], hi[0]] {
        for z in [lo[2], hi[2]] {
            qs.push(x * x + z * z);
        }
    }
    for q in qs {
        if q < r * r {
            let t = (r * r - q).sqrt();
            pts.extend([-t, t].into_iter().filter(|&y| y > a && y < b));
        }
    }
    pts.sort_by(f64::total_cmp);
    let mut vol = 0.0;
    for w in pts.windows(2) {
        for part in 0..4 {
            let p = w[0] + (w[1] - w[0]) * part as f64 / 4.0;
            let half = (w[1] - w[0]) / 8.0;
            let mid = p + half;
            for &(x, wt) in &GL8 {
                for y in [mid - half * x, mid + half * x] {
                    let s = (r * r - y * y).max(0.0).sqrt();
                    vol += wt * half * disc_box_area(s, lo[0], hi[0], lo[2], hi[2]);
                }
            }
        }
    }
    vol
}

/// Exact fractions of a disc (2D grid) or ball (3D) of radius `r` at `centre`, in cells.
fn round_fractions(grid: &Grid, centre: [f64; 3], r: f64) -> Vec<f64> {
    (0..grid.len())
        .map(|c| {
            let cell = grid.cell(c);
            let lo: [f64; 3] = std::array::from_fn(|a| cell[a] as f64 - centre[a]);
            let hi = lo.map(|x| x + 1.0);
            let dims = grid.dims();
            let near: f64 = (0..dims).map(|a| (lo[a].max(0.0) + (-hi[a]).max(0.0)).powi(2)).sum();
            let far: f64 = (0..dims).map(|a| lo[a].abs().max(hi[a].abs()).powi(2)).sum();
            if far <= r * r {
                1.0
            } else if near >= r * r {
                0.0
            } else if dims == 2 {
                disc_box_area(r, lo[0], hi[0], lo[1], hi[1])
            } else {
                ball_box_volume(r, lo, hi)
            }
        })
        .collect()
}

/// The definition of the cells that need a curvature (module docs), cell by cell: `0 < f < 1`,
/// or `f` differs from a face neighbour; the fast scan of [`curvature`] must agree with it.
fn needs_value(grid: &Grid, f: &[f64], c: [usize; 3]) -> bool {
    let fc = f[grid.idx(c[0], c[1], c[2])].clamp(0.0, 1.0);
    if fc > 0.0 && fc < 1.0 {
        return true;
    }
    (0..grid.dims()).any(|a| {
        [-1, 1]
            .iter()
            .any(|&d| grid.offset(c, a, d).is_some_and(|[i, j, k]| f[grid.idx(i, j, k)].clamp(0.0, 1.0) != fc))
    })
}

fn periodic(n: [usize; 3], h: f64) -> Grid {
    Grid::new(n, h, [Boundary::Periodic; 3]).unwrap()
}

/// Max and L2 relative errors of `kappa` against `exact` over the cells with `0 < f < 1`.
fn errors(f: &[f64], out: &CurvatureField, exact: f64) -> (f64, f64) {
    let (mut max, mut sq, mut count) = (0.0f64, 0.0, 0usize);
    for (c, &fc) in f.iter().enumerate() {
        if fc > 0.0 && fc < 1.0 {
            assert!(out.defined[c]);
            let e = (out.kappa[c] - exact).abs() / exact.abs();
            max = max.max(e);
            sq += e * e;
            count += 1;
        }
    }
    (max, (sq / count as f64).sqrt())
}

/// Every cell that needs a value has one; values finite and within `1/h`.
fn check_complete(grid: &Grid, f: &[f64], out: &CurvatureField, stats: &CurvatureStats) {
    assert_eq!(stats.undefined, 0);
    for c in 0..grid.len() {
        assert_eq!(out.defined[c], needs_value(grid, f, grid.cell(c)), "cell {c}");
        assert!(out.kappa[c].is_finite() && out.kappa[c].abs() <= 1.0 / grid.h);
        if !out.defined[c] {
            assert_eq!(out.kappa[c], 0.0);
        }
    }
}

/// A disc or ball of radius `r` cells at a random offset in a periodic box; the errors of
/// `kappa` against `(dims - 1) / (r h)`.
fn round_case(dims: usize, r: f64, rng: &mut Rng) -> (f64, f64, CurvatureStats) {
    let m = (2.0 * r) as usize + 12;
    let h = 0.01;
    let grid = periodic([m, m, if dims == 2 { 1 } else { m }], h);
    let mut centre = [0.0; 3];
    for a in 0..dims {
        centre[a] = 0.5 * m as f64 + rng.next();
    }
    let f = round_fractions(&grid, centre, r);
    let total: f64 = f.iter().sum();
    let exact_total = if dims == 2 { PI * r * r } else { 4.0 / 3.0 * PI * r.powi(3) };
    assert!((total - exact_total).abs() < 1e-9 * exact_total, "fractions sum {total} vs {exact_total}");
    let mut out = CurvatureField::new(&grid);
    let stats = curvature(&grid, &f, &mut out).unwrap();
    check_complete(&grid, &f, &out, &stats);
    let (max, l2) = errors(&f, &out, (dims - 1) as f64 / (r * h));
    println!(
        "dims {dims} R/h {r:>4}: max {max:.3e}  L2 {l2:.3e}  sum err {:.1e}  {stats:?}",
        (total - exact_total).abs() / exact_total
    );
    (max, l2, stats)
}

#[test]
fn circle_and_sphere_converge_at_second_order() {
    let mut rng = Rng(7);
    // measured (max, L2) relative errors over the cut cells; thresholds 1.3x
    let circle =
        [(4.0, 3.119e-1, 8.177e-2), (8.0, 1.312e-2, 8.088e-3), (16.0, 2.984e-3, 1.965e-3), (32.0, 7.661e-4, 4.882e-4)];
    let sphere =
        [(4.0, 1.851e-1, 3.486e-2), (8.0, 2.615e-2, 6.920e-3), (16.0, 2.454e-2, 2.608e-3), (32.0, 5.573e-3, 6.119e-4)];
    for (dims, table) in [(2, &circle[..]), (3, &sphere[..])] {
        let mut l2s: Vec<f64> = Vec::new();
        for &(r, max_bound, l2_bound) in table {
            let (max, l2, _) = round_case(dims, r, &mut rng);
            assert!(max < 1.3 * max_bound && l2 < 1.3 * l2_bound, "dims {dims} R/h {r}: max {max:.3e} L2 {l2:.3e}");
            if let Some(&p) = l2s.last() {
                let order = (p / l2).log2();
                println!("  L2 order to R/h {r}: {order:.2}");
                // measured per doubling: circle 3.34, 2.04, 2.01; sphere 2.33, 1.41, 2.09
                let least = if dims == 2 { 1.6 } else { 1.2 };
                assert!(order > least, "dims {dims}: L2 order {order:.2} to R/h {r}");
            }
            l2s.push(l2);
        }
        // over R/h = 8 to 32 (measured: circle 2.03, sphere 1.75)
        let overall = (l2s[1] / l2s[3]).log2() / 2.0;
        println!("dims {dims}: L2 order from R/h 8 to 32: {overall:.2}");
        assert!(overall > 1.6, "dims {dims}: L2 order {overall:.2} from R/h 8 to 32");
    }
}

/// A plane `m . x = c` (cell units) on a grid: exact fractions from the PLIC volume.
fn plane_fractions(grid: &Grid, m: [f64; 3], c: f64) -> Vec<f64> {
    (0..grid.len())
        .map(|cell| {
            let o = grid.cell(cell).map(|x| x as f64);
            if grid.dims() == 2 {
                plic::volume_2d([m[0], m[1]], c - m[0] * o[0] - m[1] * o[1])
            } else {
                plic::volume(m, c - dot(m, o))
            }
        })
        .collect()
}

/// Largest `|kappa| h` over the cells whose stencils stay off the walls (3 cells and more from
/// every wall; every cell on a periodic axis), and all cells defined as they should be.
fn plane_kappa(grid: &Grid, f: &[f64], margin: [usize; 3]) -> f64 {
    let mut out = CurvatureField::new(grid);
    let stats = curvature(grid, f, &mut out).unwrap();
    check_complete(grid, f, &out, &stats);
    println!("plane {:?}: {stats:?}", grid.n);
    let mut worst = 0.0f64;
    for c in 0..grid.len() {
        let cell = grid.cell(c);
        if out.defined[c] && (0..3).all(|a| cell[a] >= margin[a] && cell[a] + margin[a] < grid.n[a]) {
            worst = worst.max(out.kappa[c].abs() * grid.h);
        }
    }
    worst
}

#[test]
fn planes_have_zero_curvature() {
    let walls = [Boundary::FreeSlip; 3];
    let g2 = Grid::new([24, 24, 1], 0.1, [Boundary::FreeSlip, Boundary::FreeSlip, Boundary::Periodic]).unwrap();
    let f2 = plane_fractions(&g2, [0.6, -0.8, 0.0], 0.6 * 12.3 - 0.8 * 11.7);
    let k2 = plane_kappa(&g2, &f2, [5, 5, 0]);
    let g3 = Grid::new([24, 24, 24], 0.1, walls).unwrap();
    let m = [0.83, -0.47, 0.29];
    let f3 = plane_fractions(&g3, m, dot(m, [12.3, 11.7, 12.1]));
    let k3 = plane_kappa(&g3, &f3, [5, 5, 5]);
    println!("plane |kappa| h: 2D {k2:.1e}, 3D {k3:.1e}");
    // measured: 2D 3.2e-15, 3D 5.1e-15 (heights of a plane are exact to round-off)
    assert!(k2 < 1e-12 && k3 < 1e-12, "2D {k2:e} 3D {k3:e}");
}

/// Heights along every direction with `n_d != 0` that closes, not only the largest, and both
/// orientations: the curvature of a circle (sphere) to the accuracy of the main direction.
#[test]
fn heights_in_every_direction_agree() {
    let mut worst = [0.0f64; 2];
    let mut used = [0usize; 2];
    for dims in [2, 3] {
        let r = 10.0;
        let m = 32;
        let grid = periodic([m, m, if dims == 2 { 1 } else { m }], 1.0);
        let centre = [16.3, 15.8, if dims == 2 { 0.0 } else { 16.1 }];
        let f = round_fractions(&grid, centre, r);
        for c in 0..grid.len() {
            if !(f[c] > 0.0 && f[c] < 1.0) {
                continue;
            }
            let cell = grid.cell(c);
            let n = centre_normal(&Block::gather(&grid, &f, cell), dims);
            for d in 0..dims {
                if n[d] != 0.0 {
                    if let Some(k) = heights_kappa(&grid, &f, cell, d, n[d].signum()) {
                        let e = (k * r / (dims - 1) as f64 - 1.0).abs();
                        worst[dims - 2] = worst[dims - 2].max(e);
                        used[dims - 2] += 1;
                    }
                }
            }
        }
    }
    println!(
        "heights in any direction, R/h = 10: max rel. error 2D {:.3e} ({} values), 3D {:.3e} ({})",
        worst[0], used[0], worst[1], used[1]
    );
    // measured: 2D 1.95e-2 (105 values), 3D 5.37e-2 (2183)
    assert!(worst[0] < 2.5e-2 && worst[1] < 7e-2, "{worst:?}");
}

/// The parabola (paraboloid) fit alone, on every cut cell of a circle (sphere) of R = 10 h.
#[test]
fn facet_fit_approximates_the_curvature() {
    let mut l2 = [0.0f64; 2];
    for dims in [2, 3] {
        let r = 10.0;
        let m = 32;
        let grid = periodic([m, m, if dims == 2 { 1 } else { m }], 1.0);
        let centre = [16.3, 15.8, if dims == 2 { 0.0 } else { 16.1 }];
        let f = round_fractions(&grid, centre, r);
        let (mut sq, mut count) = (0.0, 0);
        for c in 0..grid.len() {
            if f[c] > 0.0 && f[c] < 1.0 {
                let b = Block::gather(&grid, &f, grid.cell(c));
                let k = fitted_kappa(&b, dims, centre_normal(&b, dims)).expect("a fit on a resolved circle");
                sq += (k * r / (dims - 1) as f64 - 1.0).powi(2);
                count += 1;
            }
        }
        l2[dims - 2] = (sq / count as f64).sqrt();
    }
    println!("facet fit, R/h = 10: L2 rel. error 2D {:.3e}, 3D {:.3e}", l2[0], l2[1]);
    // measured: 2D 4.67e-2, 3D 1.76e-2
    assert!(l2[0] < 0.06 && l2[1] < 0.025, "{l2:?}");
}

#[test]
fn facet_centroids_of_known_polygons() {
    let (p, a) = facet_centroid_3d([1.0, 0.0, 0.0], 0.3).unwrap();
    assert!(
        (p[0] - 0.3).abs() < 1e-15
            && (p[1] - 0.5).abs() < 1e-15
            && (p[2] - 0.5).abs() < 1e-15
            && (a - 1.0).abs() < 1e-15
    );
    let m = [1.0 / 3f64.sqrt(); 3];
    let (p, a) = facet_centroid_3d(m, 1.5 * m[0]).unwrap();
    // the regular hexagon through the centre, of side sqrt(2)/2: area 3 sqrt(3)/4
    assert!(p.iter().all(|x| (x - 0.5).abs() < 1e-15) && (a - 0.75 * 3f64.sqrt()).abs() < 1e-14, "{p:?} {a}");
    let (p, l) = facet_centroid_2d([1.0, 1.0], 0.5).unwrap();
    assert!((p[0] - 0.25).abs() < 1e-15 && (p[1] - 0.25).abs() < 1e-15 && (l - 0.5f64.sqrt()).abs() < 1e-15);
}

#[test]
fn sign_follows_the_phase() {
    let grid = periodic([24, 24, 1], 0.5);
    let f = round_fractions(&grid, [12.37, 11.81, 0.0], 6.3);
    let g: Vec<f64> = f.iter().map(|v| 1.0 - v).collect();
    let (mut a, mut b) = (CurvatureField::new(&grid), CurvatureField::new(&grid));
    curvature(&grid, &f, &mut a).unwrap();
    curvature(&grid, &g, &mut b).unwrap();
    let mut worst = 0.0f64;
    for c in 0..grid.len() {
        assert_eq!(a.defined[c], b.defined[c]);
        if f[c] > 0.0 && f[c] < 1.0 {
            assert!(a.kappa[c] > 0.0 && b.kappa[c] < 0.0, "cell {c}: {} {}", a.kappa[c], b.kappa[c]);
            worst = worst.max((a.kappa[c] + b.kappa[c]).abs() * grid.h);
        }
    }
    println!("disc vs complement: max |kappa(f) + kappa(1 - f)| h = {worst:.1e}");
    // measured: 4.4e-16 (the column sums of 1 - f round differently)
    assert!(worst < 1e-12);
}

#[test]
fn under_resolved_blob_is_clipped_and_defined() {
    for dims in [2, 3] {
        let m = 12;
        let grid = periodic([m, m, if dims == 2 { 1 } else { m }], 0.25);
        let f = round_fractions(&grid, [6.21, 5.87, if dims == 2 { 0.0 } else { 6.43 }], 1.5);
        let mut out = CurvatureField::new(&grid);
        let stats = curvature(&grid, &f, &mut out).unwrap();
        println!("blob R/h = 1.5, {dims}D: {stats:?}");
        check_complete(&grid, &f, &out, &stats);
        if dims == 3 {
            // the exact 2 / (1.5 h) exceeds 1 / h: some cells reach the clip
            assert!(stats.clipped > 0);
            assert!(out.kappa.iter().any(|k| k.abs() == 1.0 / grid.h));
        }
    }
}

/// A cell whose Youngs normal vanishes (a symmetric blob centred on it, 2D) takes the mean of
/// the values its neighbours got in the first stage: from heights, or, if cut, from the fit.
#[test]
fn symmetric_centre_takes_the_neighbour_mean() {
    let grid = periodic([12, 12, 1], 1.0);
    let f = round_fractions(&grid, [5.5, 5.5, 0.0], 1.5);
    let mut out = CurvatureField::new(&grid);
    let stats = curvature(&grid, &f, &mut out).unwrap();
    check_complete(&grid, &f, &out, &stats);
    assert!(stats.averaged >= 1, "{stats:?}");
    let c = grid.idx(5, 5, 0);
    assert!(heights_of_cell(&grid, &f, c).is_none() && fit_of_cell(&grid, &f, c).is_none());
    let (mut sum, mut count) = (0.0, 0);
    for dj in -1..=1isize {
        for di in -1..=1isize {
            let m = grid.idx((5 + di) as usize, (5 + dj) as usize, 0);
            let cut = f[m] > 0.0 && f[m] < 1.0;
            if heights_of_cell(&grid, &f, m).is_some() || (cut && fit_of_cell(&grid, &f, m).is_some()) {
                sum += out.kappa[m];
                count += 1;
            }
        }
    }
    assert_eq!(out.kappa[c], sum / count as f64);
}

#[test]
fn walls_extend_the_stencils() {
    // a cylinder along z between NoSlip walls: every layer as the periodic one, bitwise
    let n = [24, 24, 8];
    let walled = Grid::new(n, 0.1, [Boundary::Periodic, Boundary::Periodic, Boundary::NoSlip]).unwrap();
    let per = periodic(n, 0.1);
    let disc = round_fractions(&periodic([24, 24, 1], 0.1), [12.2, 11.6, 0.0], 6.0);
    let f: Vec<f64> = (0..walled.len()).map(|c| disc[c % (24 * 24)]).collect();
    let (mut a, mut b) = (CurvatureField::new(&walled), CurvatureField::new(&per));
    let stats = curvature(&walled, &f, &mut a).unwrap();
    curvature(&per, &f, &mut b).unwrap();
    check_complete(&walled, &f, &a, &stats);
    assert!(a == b, "walled and periodic fields differ");
    let (max, _) = errors(&f, &a, 1.0 / (6.0 * 0.1));
    println!("cylinder between walls: max rel. error {max:.3e}, {stats:?}");
    // measured 3.09e-2 (R = 6 h)
    assert!(max < 4e-2);

    // a plane meeting the z walls at 90 degrees (walls on every axis): zero on the wall layers
    let g = Grid::new([20, 20, 8], 0.1, [Boundary::NoSlip; 3]).unwrap();
    let m = [0.8, 0.6, 0.0];
    let k = plane_kappa(&g, &plane_fractions(&g, m, dot(m, [10.2, 9.7, 0.0])), [5, 5, 0]);
    println!("plane at 90 degrees to the walls: max |kappa| h = {k:.1e}");
    // measured 2.3e-15
    assert!(k < 1e-12);

    // a disc cut by a wall: every cell that needs a value has one
    let g = Grid::new([20, 20, 1], 0.1, [Boundary::FreeSlip, Boundary::NoSlip, Boundary::Periodic]).unwrap();
    let f = round_fractions(&g, [3.3, 1.2, 0.0], 5.0);
    let mut out = CurvatureField::new(&g);
    let stats = curvature(&g, &f, &mut out).unwrap();
    println!("disc at a wall: {stats:?}");
    check_complete(&g, &f, &out, &stats);
}

/// [`CurvatureCells::Interfacial`] defines the cut cells and the full (empty) cells with an
/// empty (full) face neighbour, and no other: on a disc beside a square whose sides lie on grid
/// lines (so that full and empty cells meet across faces) the set is exactly that, it has such
/// pure cells, and it leaves out uncut neighbours of cut cells that `Neighbours` defines.
#[test]
fn interfacial_cells_are_the_cut_cells_and_the_pure_pairs() {
    let g = periodic([32, 24, 1], 0.1);
    let mut f = round_fractions(&g, [9.3, 11.6, 0.0], 6.2);
    for j in 6..18 {
        for i in 20..28 {
            f[g.idx(i, j, 0)] = 1.0;
        }
    }
    let (mut all, mut pairs) = (CurvatureField::new(&g), CurvatureField::new(&g));
    let stats = curvature_on(&g, &f, CurvatureCells::Interfacial, &mut pairs).unwrap();
    curvature_on(&g, &f, CurvatureCells::Neighbours, &mut all).unwrap();
    assert_eq!(stats.undefined, 0);
    let (mut pure_pairs, mut left_out) = (0, 0);
    for c in 0..g.len() {
        let cell = g.cell(c);
        let fc = f[c];
        let cut = fc > 0.0 && fc < 1.0;
        let opposite =
            (0..2).any(|a| [-1, 1].iter().any(|&d| g.offset(cell, a, d).is_some_and(|x| f[g.idx_of(x)] == 1.0 - fc)));
        let expected = cut || ((fc == 0.0 || fc == 1.0) && opposite);
        assert_eq!(pairs.defined[c], expected, "cell {cell:?}, f = {fc}");
        assert!(!pairs.defined[c] || all.defined[c], "cell {cell:?}: defined as a pair but not as a neighbour");
        pure_pairs += usize::from(expected && !cut);
        left_out += usize::from(all.defined[c] && !pairs.defined[c]);
    }
    println!("interfacial cells: {pure_pairs} pure cells beside an opposite one, {left_out} neighbours left out");
    assert!(pure_pairs > 0 && left_out > 0);
}

#[test]
fn bad_input_is_refused() {
    let grid = periodic([8, 8, 1], 0.1);
    let mut out = CurvatureField::new(&grid);
    let mut f = vec![0.0; 64];
    let msg = |r: Result<CurvatureStats, SchemeError>| match r {
        Err(SchemeError::Setup(m)) => m,
        other => panic!("expected a setup error, got {other:?}"),
    };
    assert!(msg(curvature(&grid, &f[..63], &mut out)).contains("f has 63"));
    let mut short = CurvatureField { kappa: vec![0.0; 10], defined: vec![false; 64] };
    assert!(msg(curvature(&grid, &f, &mut short)).contains("out.kappa"));
    for bad in [f64::NAN, f64::INFINITY, 1.0 + 1e-8, -1e-8] {
        f[9] = bad;
        assert!(msg(curvature(&grid, &f, &mut out)).contains("f[9]"));
    }
    f[9] = 1.0 + 5e-10;
    assert!(curvature(&grid, &f, &mut out).is_ok());
}

#[test]
fn same_bits_on_one_and_two_threads() {
    let grid = periodic([28, 28, 28], 0.1);
    let f = round_fractions(&grid, [14.3, 13.9, 14.6], 8.0);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut out = CurvatureField::new(&grid);
            let stats = curvature(&grid, &f, &mut out).unwrap();
            (out.kappa.iter().map(|k| k.to_bits()).collect::<Vec<_>>(), out.defined, stats)
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn time_per_call_on_a_large_grid() {
    let grid = periodic([64, 64, 128], 0.1);
    let f = round_fractions(&grid, [32.3, 31.8, 64.4], 8.0);
    let empty = vec![0.0; grid.len()];
    let mut out = CurvatureField::new(&grid);
    let stats = curvature(&grid, &f, &mut out).unwrap();
    check_complete(&grid, &f, &out, &stats);
    let time = |field: &[f64], out: &mut CurvatureField| {
        let calls = 10;
        let t = std::time::Instant::now();
        for _ in 0..calls {
            curvature(&grid, field, out).unwrap();
        }
        t.elapsed().as_secs_f64() / calls as f64 * 1e3
    };
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        let (sphere, none) = pool.install(|| (time(&f, &mut out), time(&empty, &mut out)));
        println!("64x64x128, sphere R = 8h, {threads} thread(s): {sphere:.2} ms per call ({none:.2} ms without an interface)");
    }
    println!("{stats:?}");
}
