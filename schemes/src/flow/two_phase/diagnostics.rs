//! Integral measures of the fluid-1 region of a two-phase field: volume, centroid, mean
//! velocity, perimeter and circularity (2D), width and height. These are the quantities of the
//! rising-bubble benchmarks (Hysing et al. 2009, "Quantitative benchmark computations of
//! two-dimensional bubble dynamics", Int. J. Numer. Meth. Fluids 60, 1259–1288, Sec. 4):
//!
//! ```text
//! X_c = int_1 x dV / int_1 dV,    U_c = int_1 u dV / int_1 dV,
//! circularity = 2 sqrt(pi A) / P    (perimeter of the circle of the same area over the perimeter)
//! ```
//!
//! with the integrals over fluid 1 taken as `sum_c f_c (.) h^d`, the cell-centre velocity the
//! mean of the cell's two faces per axis, and the perimeter `P` the total length of the PLIC
//! segments (ELVIRA-chosen normals, [`crate::flow::plic`] for the segments).

use super::grid::Grid;
use crate::flow::plic;

/// Volume of fluid 1 [m^3] (2D: area [m^2]).
pub fn volume(g: &Grid, f: &[f64]) -> f64 {
    f.iter().sum::<f64>() * g.cell_volume()
}

/// Centroid of fluid 1 [m].
pub fn centroid(g: &Grid, f: &[f64]) -> [f64; 3] {
    let mut s = [0.0; 3];
    let mut w = 0.0;
    for (c, &v) in f.iter().enumerate() {
        let p = g.centre(g.cell(c));
        for a in 0..3 {
            s[a] += v * p[a];
        }
        w += v;
    }
    s.map(|x| x / w)
}

/// Cell-centre velocity of cell `c` [m/s]: the mean of its two faces per axis.
pub fn cell_velocity(g: &Grid, u: &[Vec<f64>; 3], c: usize) -> [f64; 3] {
    let mut out = [0.0; 3];
    for a in 0..g.dims() {
        let hi = g.neighbour(c, a, 1).map_or(0.0, |r| u[a][r]);
        out[a] = 0.5 * (u[a][c] + hi);
    }
    out
}

/// Mean velocity of fluid 1 (`weight(f) = f`) or of fluid 2 (`inner = false`, weight `1 - f`) [m/s].
pub fn mean_velocity(g: &Grid, f: &[f64], u: &[Vec<f64>; 3], inner: bool) -> [f64; 3] {
    let mut s = [0.0; 3];
    let mut w = 0.0;
    for (c, &v) in f.iter().enumerate() {
        let wt = if inner { v } else { 1.0 - v };
        let uc = cell_velocity(g, u, c);
        for a in 0..3 {
            s[a] += wt * uc[a];
        }
        w += wt;
    }
    s.map(|x| x / w)
}

/// The centred-columns normal of a 3x3 block (`block[i][j]` at offset `(i - 1, j - 1)`) with
/// columns along axis `d`: the three column sums `H_k` across it give the slope
/// `s = (H_1 - H_{-1}) / 2`, and the normal is `m_t = -s`, `m_d = sign` (the side the phase
/// leaves on). Exact for a line that crosses the three columns (Aulisa, Manservisi,
/// Scardovelli & Zaleski 2007, J. Comput. Phys. 225, 2301–2319, Sec. 3).
fn centred_columns_normal_2d(block: &[[f64; 3]; 3], d: usize, sign: f64) -> [f64; 2] {
    let col = |k: usize| -> f64 { (0..3).map(|j| if d == 1 { block[k][j] } else { block[j][k] }).sum() };
    let mut m = [0.0; 2];
    m[d] = sign;
    m[1 - d] = -0.5 * (col(2) - col(0));
    m
}

/// The interface normal of a 2D cell chosen as ELVIRA does (Pilliod & Puckett 2004, J. Comput.
/// Phys. 199, 465–502): among Youngs' normal and the two centred-columns normals, the one
/// whose line, placed to hold the cell's fraction `f`, reproduces the 3x3 block's fractions
/// best in least squares. Second order for smooth interfaces; Youngs' alone is first order
/// (the perimeter test measures both).
fn elvira_normal_2d(block: &[[f64; 3]; 3], f: f64) -> [f64; 2] {
    let y = plic::youngs_normal_2d(block);
    if y == [0.0, 0.0] {
        return y;
    }
    let mut candidates = vec![y];
    for d in 0..2 {
        if y[d] != 0.0 {
            candidates.push(centred_columns_normal_2d(block, d, y[d].signum()));
        }
    }
    let misfit = |m: [f64; 2]| -> f64 {
        let alpha = plic::alpha_2d(m, f);
        let mut e = 0.0;
        for (i, row) in block.iter().enumerate() {
            for (j, &fb) in row.iter().enumerate() {
                let shift = m[0] * (i as f64 - 1.0) + m[1] * (j as f64 - 1.0);
                e += (plic::volume_2d(m, alpha - shift) - fb).powi(2);
            }
        }
        e
    };
    let mut best = (f64::INFINITY, y);
    for m in candidates {
        let e = misfit(m);
        if e < best.0 {
            best = (e, m);
        }
    }
    best.1
}

/// End points of the PLIC segment of a 2D cell with fraction `f` and the 3x3 block `block`
/// around it, in cell units (None for a full or empty cell or no interface direction).
fn segment(block: &[[f64; 3]; 3], f: f64) -> Option<([f64; 2], [f64; 2])> {
    if f <= 0.0 || f >= 1.0 {
        return None;
    }
    let m = elvira_normal_2d(block, f);
    if m == [0.0, 0.0] {
        return None;
    }
    let alpha = plic::alpha_2d(m, f);
    // intersections of m . x = alpha with the edges of the unit square
    let mut pts: Vec<[f64; 2]> = Vec::with_capacity(4);
    let eps = 1e-12;
    if m[1] != 0.0 {
        for x in [0.0, 1.0] {
            let y = (alpha - m[0] * x) / m[1];
            if (-eps..=1.0 + eps).contains(&y) {
                pts.push([x, y]);
            }
        }
    }
    if m[0] != 0.0 {
        for y in [0.0, 1.0] {
            let x = (alpha - m[1] * y) / m[0];
            if (-eps..=1.0 + eps).contains(&x) {
                pts.push([x, y]);
            }
        }
    }
    let mut best = (0.0f64, None);
    for i in 0..pts.len() {
        for j in i + 1..pts.len() {
            let d = (pts[i][0] - pts[j][0]).powi(2) + (pts[i][1] - pts[j][1]).powi(2);
            if d > best.0 {
                best = (d, Some((pts[i], pts[j])));
            }
        }
    }
    // counter-clockwise about fluid 1: along `(-m_y, m_x)`, `m` pointing out of it
    best.1.map(|(p, q)| if (q[0] - p[0]) * -m[1] + (q[1] - p[1]) * m[0] >= 0.0 { (p, q) } else { (q, p) })
}

/// Segments shorter than this (in cells) are left out of the perimeter polygon. Measured on a
/// disc (the test below, centre off the grid's nodes): with every segment the polygon's error was
/// -2.5e-4 at R = 10 h and +2.5e-4 at 20 h (no convergence); without the short ones it is second
/// order.
const MIN_FACET: f64 = 0.2;

/// A PLIC segment of a 2D cell, oriented counter-clockwise about fluid 1, in cell units of
/// the whole grid.
#[derive(Clone, Copy, Debug)]
struct Facet {
    cell: [usize; 3],
    start: [f64; 2],
    end: [f64; 2],
}

impl Facet {
    fn mid(&self) -> [f64; 2] {
        [0.5 * (self.start[0] + self.end[0]), 0.5 * (self.start[1] + self.end[1])]
    }
}

/// The oriented PLIC segments of a 2D field at least [`MIN_FACET`] long, one per cut cell,
/// with the flat index of each cell's facet (`usize::MAX` for none).
fn facets(g: &Grid, f: &[f64]) -> (Vec<Facet>, Vec<usize>) {
    let mut out = Vec::new();
    let mut of_cell = vec![usize::MAX; g.len()];
    for c in 0..g.len() {
        if f[c] <= 0.0 || f[c] >= 1.0 {
            continue;
        }
        let cc = g.cell(c);
        let mut block = [[0.0; 3]; 3];
        for (di, row) in block.iter_mut().enumerate() {
            for (dj, v) in row.iter_mut().enumerate() {
                let x = g.clamped(g.clamped(cc, 0, di as isize - 1), 1, dj as isize - 1);
                *v = f[g.idx_of(x)];
            }
        }
        if let Some((p, q)) = segment(&block, f[c]).filter(|(p, q)| (p[0] - q[0]).hypot(p[1] - q[1]) >= MIN_FACET) {
            let at = |v: [f64; 2]| [cc[0] as f64 + v[0], cc[1] as f64 + v[1]];
            of_cell[c] = out.len();
            out.push(Facet { cell: cc, start: at(p), end: at(q) });
        }
    }
    (out, of_cell)
}

/// How far (in cells) the next facet of a loop is looked for: the cells within this many of
/// the current one along each axis.
const CHAIN_REACH: isize = 2;

/// How near a cell edge (in cells) a facet's end is taken to lie on it.
const EDGE: f64 = 1e-9;

/// The loops of the interface: each a list of facets in order, counter-clockwise about fluid
/// 1, and whether it closes. From a facet, the next is the facet of the cell across the edge
/// it ends on, if that cell has one not yet used (the nearer start of the two cells at a
/// corner); failing that, the unused facet among the cells within [`CHAIN_REACH`] whose start
/// is nearest its end (PLIC lines do not meet across edges: at the bottom of a coarse bubble
/// the nearest start alone skipped a cell and left it a loop of its own). Either way the
/// direction must turn by less than a right angle. A loop closes when its first facet is the
/// one found, and stays open when no candidate is left (a filament thinner than the facets
/// resolve, or one broken into pieces); an open one is not closed by a segment from its end
/// back to its start, which could cross the bubble. An open chain whose two ends lie within
/// [`CHAIN_REACH`] of consecutive facets of a closed loop is a piece the walk stepped past (a
/// cell whose facet the walk's choice skipped, measured on Hysing's bubble at h = 1/40): it is
/// put back between the two, where it lengthens the loop least. The order follows the
/// interface, so a shape of any form (a skirt, a ring, several pieces) gets its perimeter;
/// for the discs of the tests it gives the perimeter the order of angle about the centroid
/// gave, to the last digit printed.
fn loops(g: &Grid, f: &[f64]) -> Vec<(Vec<Facet>, bool)> {
    let (all, of_cell) = facets(g, f);
    // a displacement between two points in cell units, the nearest image on a periodic axis
    let gap = |p: [f64; 2], q: [f64; 2]| -> [f64; 2] {
        let mut d = [q[0] - p[0], q[1] - p[1]];
        for (a, v) in d.iter_mut().enumerate() {
            if g.bc[a] == super::grid::Boundary::Periodic {
                let n = g.n[a] as f64;
                *v -= n * (*v / n).round();
            }
        }
        d
    };
    let dir = |x: &Facet| gap(x.start, x.end);
    let mut used = vec![false; all.len()];
    let mut out = Vec::new();
    for first in 0..all.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let mut chain = vec![all[first]];
        let (mut at, mut closed) = (first, false);
        loop {
            let cur = all[at];
            let dc = dir(&cur);
            // the cells across the edge (or the two edges, at a corner) the facet ends on
            let mut across = Vec::with_capacity(2);
            for a in 0..2 {
                let x = cur.end[a] - cur.cell[a] as f64;
                if x.abs() < EDGE {
                    across.push((a, -1));
                } else if (x - 1.0).abs() < EDGE {
                    across.push((a, 1));
                }
            }
            let mut best = None::<(f64, usize)>;
            let consider = |nb: [usize; 3], best: &mut Option<(f64, usize)>| {
                let cand = of_cell[g.idx_of(nb)];
                if cand == usize::MAX || cand == at || (used[cand] && cand != first) {
                    return;
                }
                let dn = dir(&all[cand]);
                if dc[0] * dn[0] + dc[1] * dn[1] <= 0.0 {
                    return;
                }
                let d = gap(cur.end, all[cand].start);
                let d2 = d[0] * d[0] + d[1] * d[1];
                if best.is_none_or(|(b, i)| d2 < b || (d2 == b && cand < i)) {
                    *best = Some((d2, cand));
                }
            };
            for &(a, d) in &across {
                if g.offset(cur.cell, a, d).is_some() {
                    consider(g.clamped(cur.cell, a, d), &mut best);
                }
            }
            if best.is_none() {
                for di in -CHAIN_REACH..=CHAIN_REACH {
                    for dj in -CHAIN_REACH..=CHAIN_REACH {
                        consider(g.clamped(g.clamped(cur.cell, 0, di), 1, dj), &mut best);
                    }
                }
            }
            match best {
                Some((_, next)) if next != first => {
                    used[next] = true;
                    chain.push(all[next]);
                    at = next;
                }
                Some(_) => {
                    closed = true;
                    break;
                }
                None => break,
            }
        }
        out.push((chain, closed));
    }
    // an open chain whose ends lie within reach of a closed loop is a piece of it the walk
    // stepped past: it goes in where it lengthens the loop least
    let near = |p: &Facet, q: &Facet| {
        (0..2).all(|a| {
            let d = (p.cell[a] as isize - q.cell[a] as isize).abs();
            let d = if g.bc[a] == super::grid::Boundary::Periodic { d.min(g.n[a] as isize - d) } else { d };
            d <= CHAIN_REACH
        })
    };
    let len = |p: &Facet, q: &Facet| {
        let d = gap(p.mid(), q.mid());
        (d[0] * d[0] + d[1] * d[1]).sqrt()
    };
    let mut k = 0;
    while k < out.len() {
        if out[k].1 {
            k += 1;
            continue;
        }
        let (head, tail) = (out[k].0[0], *out[k].0.last().unwrap());
        let mut best = None::<(f64, usize, usize)>;
        for (l, (lp, closed)) in out.iter().enumerate() {
            if !closed {
                continue;
            }
            for i in 0..lp.len() {
                let (a, b) = (&lp[i], &lp[(i + 1) % lp.len()]);
                if near(a, &head) && near(&tail, b) {
                    let cost = len(a, &head) + len(&tail, b) - len(a, b);
                    if best.is_none_or(|(c, _, _)| cost < c) {
                        best = Some((cost, l, i + 1));
                    }
                }
            }
        }
        match best {
            Some((_, l, at)) => {
                let piece = out.remove(k).0;
                let l = if l > k { l - 1 } else { l };
                out[l].0.splice(at..at, piece);
                k = 0;
            }
            None => k += 1,
        }
    }
    for (l, closed) in out.iter_mut() {
        if *closed {
            tighten(l, &len);
        }
    }
    out
}

/// How many places back or forth [`tighten`] tries to move a facet.
const TIGHTEN_REACH: usize = 3;

/// Moves single facets of a closed loop to where they shorten it, within [`TIGHTEN_REACH`]
/// places of where they are, until no move shortens it by more than round-off (at most a pass
/// per facet). Where PLIC lines cross or overlap at a corner of the interface, the walk can
/// take three short facets in an order that doubles back (Hysing's bubble at h = 1/40, step
/// 227: 0.43 % on the perimeter); the order along the interface is the shortest one nearby.
fn tighten(l: &mut Vec<Facet>, len: &impl Fn(&Facet, &Facet) -> f64) {
    let n = l.len();
    if n < 2 * TIGHTEN_REACH + 2 {
        return;
    }
    for _ in 0..n {
        let mut moved = false;
        for i in 0..n {
            let (prev, next) = ((i + n - 1) % n, (i + 1) % n);
            // length saved by taking facet i out
            let gain = len(&l[prev], &l[i]) + len(&l[i], &l[next]) - len(&l[prev], &l[next]);
            let mut best = (1e-12, None);
            for off in 1..=TIGHTEN_REACH {
                for j in [(i + off) % n, (i + n - off - 1) % n] {
                    // between j and j + 1, neither of them i
                    let k = (j + 1) % n;
                    if j == i || k == i {
                        continue;
                    }
                    let cost = len(&l[j], &l[i]) + len(&l[i], &l[k]) - len(&l[j], &l[k]);
                    if gain - cost > best.0 {
                        best = (gain - cost, Some(j));
                    }
                }
            }
            if let Some(j) = best.1 {
                let x = l.remove(i);
                let j = if j > i { j - 1 } else { j };
                l.insert(j + 1, x);
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
}

/// Perimeter of fluid 1 on a 2D grid [m]: the sum over the interface's loops ([`loops`]) of
/// the polygon (closed or open) through the midpoints of their PLIC segments. The sum of the
/// segments' own lengths is not used: where the interface is tangent to a cell edge one line
/// cannot hold the cell's fraction and follow the curve (at R = 10 h with the centre on a grid
/// node it misses 3 % of the perimeter); the midpoints lie within `O(h^2)` of the interface
/// wherever the normal is second order.
pub fn perimeter_2d(g: &Grid, f: &[f64]) -> f64 {
    let gap = |p: [f64; 2], q: [f64; 2]| -> f64 {
        let mut s = 0.0;
        for a in 0..2 {
            let mut d = q[a] - p[a];
            if g.bc[a] == super::grid::Boundary::Periodic {
                let n = g.n[a] as f64;
                d -= n * (d / n).round();
            }
            s += d * d;
        }
        s.sqrt()
    };
    loops(g, f)
        .iter()
        .map(|(l, closed)| {
            let n = l.len();
            let links = if *closed { n } else { n - 1 };
            (0..links).map(|i| gap(l[i].mid(), l[(i + 1) % n].mid())).sum::<f64>()
        })
        .sum::<f64>()
        * g.h
}

/// Circularity `2 sqrt(pi A) / P` of fluid 1 on a 2D grid (1 for a circle).
pub fn circularity_2d(g: &Grid, f: &[f64]) -> f64 {
    2.0 * (std::f64::consts::PI * volume(g, f)).sqrt() / perimeter_2d(g, f)
}

/// Length of the contour `C = level` of a cell-centred field on a 2D grid [m], by marching
/// squares on the squares between four cell centres: each edge whose two centres lie on
/// either side of the level crosses it at the linear interpolant's zero, and the crossings of
/// a square are joined by straight segments (a saddle, all four edges crossed, joined so that
/// the corners on the side of the four's mean stay connected). Walls end the squares at the
/// outer centres, periodic axes wrap. On a smoothed disc it is within 1e-3 of the perimeter
/// at 8 cells per radius and falls with `h` (test below). This is the perimeter of a smoothed
/// colour function (the particle phase's, [`super::particle_phase`]), where
/// [`perimeter_2d`]'s PLIC segments, which need a sharp fraction, do not apply.
pub fn contour_length_2d(g: &Grid, c: &[f64], level: f64) -> f64 {
    use super::grid::Boundary;
    let squares = |a: usize| if g.bc[a] == Boundary::Periodic { g.n[a] } else { g.n[a] - 1 };
    let mut total = 0.0;
    for j in 0..squares(1) {
        for i in 0..squares(0) {
            let (i1, j1) = ((i + 1) % g.n[0], (j + 1) % g.n[1]);
            // corners counter-clockwise from the low one, at unit-square coordinates
            let v = [c[g.idx(i, j, 0)], c[g.idx(i1, j, 0)], c[g.idx(i1, j1, 0)], c[g.idx(i, j1, 0)]];
            let at = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
            let inside = v.map(|x| x >= level);
            let cross = |e: usize| -> Option<[f64; 2]> {
                let (p, q) = (e, (e + 1) % 4);
                if inside[p] == inside[q] {
                    return None;
                }
                let t = (level - v[p]) / (v[q] - v[p]);
                Some([at[p][0] + t * (at[q][0] - at[p][0]), at[p][1] + t * (at[q][1] - at[p][1])])
            };
            let e: [Option<[f64; 2]>; 4] = std::array::from_fn(cross);
            let len = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            let crossed: Vec<[f64; 2]> = e.iter().flatten().copied().collect();
            total += match crossed.len() {
                2 => len(crossed[0], crossed[1]),
                4 => {
                    let [e0, e1, e2, e3] = e.map(|x| x.expect("four crossings"));
                    let centre_inside = v.iter().sum::<f64>() / 4.0 >= level;
                    if centre_inside == inside[0] {
                        // corners 0 and 2 connected: cut off corners 1 and 3
                        len(e0, e1) + len(e2, e3)
                    } else {
                        len(e3, e0) + len(e1, e2)
                    }
                }
                _ => 0.0,
            };
        }
    }
    total * g.h
}

/// Circularity `2 sqrt(pi A) / P` of a smoothed colour function `c` on a 2D grid, `A` its
/// volume ([`volume`]) and `P` the length of its contour `c = 1/2` ([`contour_length_2d`]).
pub fn contour_circularity_2d(g: &Grid, c: &[f64]) -> f64 {
    2.0 * (std::f64::consts::PI * volume(g, c)).sqrt() / contour_length_2d(g, c, 0.5)
}

/// Fractions at or within this of 0 or 1 hold no facet (the VOF's round-off; [`interface_facets`]).
const FACET_CUT: f64 = 1e-9;

/// One PLIC facet of a 3D field: its cell and its area [m^2].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Facet3 {
    pub cell: usize,
    pub area: f64,
}

/// The PLIC facets of a 3D field, one per cut cell (`FACET_CUT < f < 1 - FACET_CUT`): Youngs'
/// normal `m` of the 3x3x3 block ([`plic::youngs_normal`], the VOF's own), the plane
/// `m . x = alpha` holding the cell's volume ([`plic::alpha`]) and its area inside the cell,
/// `h^2 dV/d alpha` for the unit normal (the volume under a plane grows by its area per unit of
/// displacement), by a central difference of [`plic::volume`] over `alpha +- 1e-7` (cell
/// units). A cut cell whose block has no gradient gets no facet.
pub fn interface_facets(g: &Grid, f: &[f64]) -> Vec<Facet3> {
    const D: f64 = 1e-7;
    let mut out = Vec::new();
    for (c, &fc) in f.iter().enumerate() {
        if !(fc > FACET_CUT && fc < 1.0 - FACET_CUT) {
            continue;
        }
        let m = plic::youngs_normal(&g.block(f, g.cell(c)));
        if m == [0.0; 3] {
            continue;
        }
        let a = plic::alpha(m, fc);
        let area = (plic::volume(m, a + D) - plic::volume(m, a - D)) / (2.0 * D);
        out.push(Facet3 { cell: c, area: area * g.h * g.h });
    }
    out
}

/// Height and width of fluid 1 [m]: its extent `sum f h` along the column of cells through its
/// centroid parallel to axis `up`, and the largest such extent along an axis across `up`
/// through the centroid's column, over the rows of that column.
pub fn extents(g: &Grid, f: &[f64], up: usize) -> (f64, f64) {
    let x = centroid(g, f);
    let at = x.map(|v| ((v / g.h - 0.5).round().max(0.0)) as usize);
    let at = [0, 1, 2].map(|a| at[a].min(g.n[a] - 1));
    let line = |axis: usize, base: [usize; 3]| -> f64 {
        (0..g.n[axis])
            .map(|i| {
                let mut c = base;
                c[axis] = i;
                f[g.idx_of(c)]
            })
            .sum::<f64>()
            * g.h
    };
    let height = line(up, at);
    let across = (0..g.dims()).find(|&a| a != up).unwrap_or(0);
    let width = (0..g.n[up])
        .map(|k| {
            let mut base = at;
            base[up] = k;
            line(across, base)
        })
        .fold(0.0, f64::max);
    (height, width)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contour `C = 1/2` of a disc smoothed over a fixed width has the disc's perimeter
    /// `2 pi R` to within 1e-3 of it at 8 cells per radius and 1e-4 at 32, falling with `h`
    /// (measured 5.2e-4, 2.8e-4, 5.3e-5 at 8, 16, 32 on a walled grid; 7.8e-4, 2.5e-4, 6.0e-5
    /// on a periodic one where the disc straddles the boundary).
    #[test]
    fn contour_length_of_a_smoothed_disc_approaches_its_perimeter() {
        use crate::flow::two_phase::grid::Boundary;
        for bc in [Boundary::FreeSlip, Boundary::Periodic] {
            let mut errs = Vec::new();
            for n in [32usize, 64, 128] {
                let g = Grid::new([n, n, 1], 1.0 / n as f64, [bc, bc, Boundary::Periodic]).unwrap();
                // on the periodic grid the disc straddles the low x boundary
                let x0 = if bc == Boundary::Periodic { [0.02, 0.493] } else { [0.507, 0.493] };
                let (r, w) = (0.25, 0.03);
                let c: Vec<f64> = (0..g.len())
                    .map(|k| {
                        let x = g.centre(g.cell(k));
                        let mut dx = x[0] - x0[0];
                        if bc == Boundary::Periodic {
                            dx -= dx.round();
                        }
                        let d = (dx.powi(2) + (x[1] - x0[1]).powi(2)).sqrt();
                        0.5 * (1.0 - ((d - r) / w).tanh())
                    })
                    .collect();
                let p = contour_length_2d(&g, &c, 0.5);
                errs.push((p / (2.0 * std::f64::consts::PI * r) - 1.0).abs());
            }
            println!("{bc:?}: {errs:?}");
            assert!(errs.windows(2).all(|p| p[0] > p[1]), "{bc:?}: {errs:?}");
            assert!(errs[0] < 1e-3 && errs[2] < 1e-4, "{bc:?}: {errs:?}");
        }
    }
    use crate::flow::two_phase::grid::Boundary;
    use crate::flow::two_phase::shapes::ball_fraction;

    /// A sphere's facets add up to its area within 1 %: measured relative errors 2.3e-3,
    /// 6.1e-3 and 6.3e-3 at R = 4, 8 and 16 cells. The sum does not converge with Youngs'
    /// normals (where the error sits was not located); the hot bubble uses the areas as weights
    /// of the facets' temperatures, not as a measured area. A field with no cut cell has no facet.
    #[test]
    fn sphere_facets_add_up_to_its_area() {
        for cells in [4usize, 8, 16] {
            let n = 4 * cells;
            let g = Grid::new([n; 3], 1.0 / n as f64, [Boundary::Periodic; 3]).unwrap();
            let r = 0.25;
            let f = ball_fraction(&g, [0.51, 0.48, 0.503], r, true);
            let a: f64 = interface_facets(&g, &f).iter().map(|x| x.area).sum();
            let exact = 4.0 * std::f64::consts::PI * r * r;
            let e = (a - exact) / exact;
            eprintln!("R = {cells} h: facet area error {e:e}");
            assert!(e.abs() < 1e-2, "R = {cells} h: facet area {a} against {exact}");
        }
        let g = Grid::new([8; 3], 0.125, [Boundary::Periodic; 3]).unwrap();
        assert!(interface_facets(&g, &vec![1.0; g.len()]).is_empty());
    }

    /// A disc's centroid, perimeter and extents, centred off the grid and on a grid node.
    /// Measured perimeter errors (both centrings): -7.1e-4 / -8.1e-4 at R = 10 h, -1.8e-4 at
    /// 20 h, -4.5e-5 at 40 h (second order). The sum of the segments' lengths instead gave
    /// -3.0e-2 at 10 h on a grid node (-4.1e-4 off it); with Youngs' normals 9.0e-3 off it.
    #[test]
    fn disc_measures() {
        for (n, tol) in [(40usize, 1.2e-3), (80, 3e-4), (160, 8e-5)] {
            let g = Grid::new([n, n, 1], 1.0 / n as f64, [Boundary::FreeSlip, Boundary::NoSlip, Boundary::Periodic])
                .unwrap();
            for c in [[0.51, 0.47, 0.0], [0.5, 0.5, 0.0]] {
                let r = 0.25;
                let f = ball_fraction(&g, c, r, true);
                let x = centroid(&g, &f);
                // cell-centre moments: measured error 1.8e-5 at n = 40 (second order in h)
                assert!((x[0] - c[0]).abs() < 5e-5 && (x[1] - c[1]).abs() < 5e-5, "centroid {x:?}");
                let p = perimeter_2d(&g, &f);
                let exact = 2.0 * std::f64::consts::PI * r;
                eprintln!("n = {n}: perimeter error {:e}, circularity {}", (p - exact) / exact, circularity_2d(&g, &f));
                assert!(((p - exact) / exact).abs() < tol, "perimeter {p} against {exact}");
                let (hgt, wid) = extents(&g, &f, 1);
                assert!((hgt - 2.0 * r).abs() < 0.05 && (wid - 2.0 * r).abs() < 0.05, "extents {hgt} {wid}");
            }
        }
    }

    /// Shapes that are not star-shaped about their centroid: a ring (an angle about the
    /// centroid meets the interface twice) and two discs apart. The perimeter follows each
    /// loop of the interface; with the same points taken in order of angle about the
    /// centroid instead, the ring's perimeter came out 6.4 times too long at n = 40 and 12.7
    /// times at n = 80.
    #[test]
    fn perimeter_of_a_ring_and_of_two_discs() {
        use std::f64::consts::PI;
        for (n, tol, tol_two) in [(40usize, 2e-3, 3e-3), (80, 5e-4, 8e-4)] {
            let g = Grid::new([n, n, 1], 1.0 / n as f64, [Boundary::FreeSlip, Boundary::NoSlip, Boundary::Periodic])
                .unwrap();
            let (c, r_out, r_in) = ([0.51, 0.47, 0.0], 0.4, 0.2);
            let ring: Vec<f64> = ball_fraction(&g, c, r_out, true)
                .iter()
                .zip(ball_fraction(&g, c, r_in, true))
                .map(|(a, b)| a - b)
                .collect();
            let exact = 2.0 * PI * (r_out + r_in);
            let p = perimeter_2d(&g, &ring);
            eprintln!("n = {n}: ring perimeter error {:e}", (p - exact) / exact);
            assert!(((p - exact) / exact).abs() < tol, "ring perimeter {p} against {exact}");
            let r = 0.15;
            let two: Vec<f64> = ball_fraction(&g, [0.27, 0.3, 0.0], r, true)
                .iter()
                .zip(ball_fraction(&g, [0.71, 0.68, 0.0], r, true))
                .map(|(a, b)| a + b)
                .collect();
            let exact = 2.0 * 2.0 * PI * r;
            let p = perimeter_2d(&g, &two);
            eprintln!("n = {n}: two discs' perimeter error {:e}", (p - exact) / exact);
            assert!(((p - exact) / exact).abs() < tol_two, "two discs' perimeter {p} against {exact}");
            for shape in [&two, &ring] {
                let l = loops(&g, shape);
                assert!(l.len() == 2 && l.iter().all(|(_, closed)| *closed), "{} loops", l.len());
            }
        }
    }

    /// A disc on a periodic axis, cut by the box's edge: the loop crosses the edge.
    #[test]
    fn perimeter_across_a_periodic_edge() {
        let n = 80;
        let g =
            Grid::new([n, n, 1], 1.0 / n as f64, [Boundary::Periodic, Boundary::Periodic, Boundary::Periodic]).unwrap();
        let r = 0.2;
        let f: Vec<f64> = (0..g.len())
            .map(|c| {
                let p = g.centre(g.cell(c));
                // the disc at (0.03, 0.5) and its image at (1.03, 0.5)
                let d = (((p[0] - 0.03 + 0.5).rem_euclid(1.0) - 0.5).hypot(p[1] - 0.5) - r) / g.h;
                (0.5 - d).clamp(0.0, 1.0)
            })
            .collect();
        let exact = 2.0 * std::f64::consts::PI * r;
        let p = perimeter_2d(&g, &f);
        eprintln!("periodic disc perimeter error {:e}", (p - exact) / exact);
        assert!(((p - exact) / exact).abs() < 5e-3, "perimeter {p} against {exact}");
        let l = loops(&g, &f);
        assert!(l.len() == 1 && l[0].1, "{} loops", l.len());
    }
}
