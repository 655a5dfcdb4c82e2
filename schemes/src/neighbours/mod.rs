//! Cell-linked-list neighbour search that visits **every image** of every particle inside the
//! kernel support: all periodic images (a thin periodic axis of 3 cells with support 2.4 dx
//! reaches one neighbour through two images, docs/paper-notes.md §11) and the mirror images
//! across adiabatic walls (docs/paper-notes.md §13).
//!
//! Particles are binned into search cells of size `>= support` (the fewest cells that keep the
//! search to the 27 around the home cell). Around a particle's home cell the search visits the
//! *unwrapped* cells `c - r ..= c + r` on each axis, with `r = ceil(support / cell size)`: 1,
//! or more on an axis shorter than the support. Each unwrapped cell is a real cell seen through
//! one image transform, so every image of a particle within the support is visited exactly once:
//!
//! - periodic axis: unwrapped cell `u` is real cell `u mod n` shifted by `floor(u / n) L`;
//! - wall axis: `u < 0` is real cell `-1 - u` mirrored across `x = 0`, `u >= n` is real cell
//!   `2n - 1 - u` mirrored across `x = L`.
//!
//! Memory order: cells are numbered column by column (z fastest, so the cells of an x-y column
//! are contiguous and a run of them under one image transform is one visit), with the x-y
//! columns in tiles of 8 x 8, so the neighbours of a tile stay in cache while it is swept.
//!
//! Each cell is split in z into *slabs* at most half a support thick, the particles of a cell
//! ordered slab by slab (by index within a slab). The particles of one slab search together
//! ([`CellList::visits_within`]): of the cells they visit, only the slabs that can hold a
//! neighbour of one of them, which on a thin periodic axis drops nearly half the candidates.
//!
//! The displacement from image `j'` to `i` is written `d = (x_i + s x_j) - o` with `s = -1`,
//! `o = shift` for a periodic image and `s = +1`, `o = 2 x_wall` for a mirror image. Swapping
//! `i` and `j` (with the reverse image) negates `d` exactly in floating point, so pair
//! exchanges computed from both sides are exact negatives and energy is conserved to round-off.

pub(crate) mod lists;

use crate::mesh::Boundary;
use crate::SchemeError;

/// One unwrapped cell along one axis, seen from a home cell.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisVisit {
    /// Real cell index along the axis.
    pub cell: usize,
    /// `-1` for a periodic image, `+1` for a mirror image.
    pub sign: f64,
    /// Offset `o` in `d = (x_i + sign x_j) - o` [m].
    pub offset: f64,
}

#[derive(Clone, Debug)]
struct Axis {
    n: usize,
    size: f64,
    reach: usize,
    /// `visits[c * (2 reach + 1) + o]`
    visits: Vec<AxisVisit>,
    /// `runs[c]`: `visits` of home cell `c` as runs of consecutive cells (see [`Axis::runs`]).
    runs: Vec<Vec<AxisRun>>,
}

/// Real cells `first..=last` along one axis, seen through one image transform.
#[derive(Clone, Copy, Debug, PartialEq)]
struct AxisRun {
    first: usize,
    last: usize,
    sign: f64,
    offset: f64,
}

impl Axis {
    fn new(len: f64, bc: Boundary, support: f64, axis: usize) -> Result<Self, SchemeError> {
        let n = ((len / support).floor() as usize).max(1);
        let size = len / n as f64;
        let reach = (support / size).ceil() as usize;
        if bc == Boundary::Wall && reach > n {
            return Err(SchemeError::Setup(format!(
                "axis {axis}: a wall-bounded axis of length {len} m is shorter than the kernel \
                 support {support} m; mirror images would need more than one reflection"
            )));
        }
        let width = 2 * reach + 1;
        let mut visits = Vec::with_capacity(n * width);
        for c in 0..n {
            for o in 0..width {
                let u = c as i64 + o as i64 - reach as i64;
                let ni = n as i64;
                let v = match bc {
                    Boundary::Periodic => {
                        AxisVisit { cell: u.rem_euclid(ni) as usize, sign: -1.0, offset: u.div_euclid(ni) as f64 * len }
                    }
                    Boundary::Wall => {
                        if u < 0 {
                            AxisVisit { cell: (-1 - u) as usize, sign: 1.0, offset: 0.0 }
                        } else if u >= ni {
                            AxisVisit { cell: (2 * ni - 1 - u) as usize, sign: 1.0, offset: 2.0 * len }
                        } else {
                            AxisVisit { cell: u as usize, sign: -1.0, offset: 0.0 }
                        }
                    }
                };
                visits.push(v);
            }
        }
        let mut runs = Vec::with_capacity(n);
        for c in 0..n {
            let mut r: Vec<AxisRun> = Vec::new();
            for v in &visits[c * width..(c + 1) * width] {
                match r.last_mut() {
                    Some(l) if l.last + 1 == v.cell && l.sign == v.sign && l.offset == v.offset => l.last = v.cell,
                    _ => r.push(AxisRun { first: v.cell, last: v.cell, sign: v.sign, offset: v.offset }),
                }
            }
            runs.push(r);
        }
        Ok(Self { n, size, reach, visits, runs })
    }

    /// The visits from home cell `c` with consecutive cells under one transform merged.
    #[inline]
    fn runs(&self, c: usize) -> &[AxisRun] {
        &self.runs[c]
    }

    /// `floor(x / size)` clamped to the cells (NaN: cell 0). The float-to-integer cast
    /// truncates and saturates, so it is the floor for `x >= 0` and 0 below, with no call.
    #[inline]
    fn cell_of(&self, x: f64) -> usize {
        ((x / self.size) as usize).min(self.n - 1)
    }

    #[inline]
    fn visits(&self, c: usize) -> &[AxisVisit] {
        let w = 2 * self.reach + 1;
        &self.visits[c * w..(c + 1) * w]
    }
}

/// A visited neighbour cell: the range of sorted particles in it and the image transform.
#[derive(Clone, Copy, Debug)]
pub struct CellVisit {
    pub range: (u32, u32),
    pub sign: [f64; 3],
    pub offset: [f64; 3],
}

/// Cell-linked list over a box with periodic and wall axes.
#[derive(Clone, Debug)]
pub struct CellList {
    axes: [Axis; 3],
    support: f64,
    /// `start[c]..start[c + 1]` are the sorted positions of the particles in search cell `c`.
    pub start: Vec<u32>,
    /// `order[s]` is the particle at sorted position `s` (by slab within a cell, by index
    /// within a slab).
    pub order: Vec<u32>,
    /// Slabs per cell along z.
    slabs: usize,
    /// `slab_start[c slabs + k]..slab_start[c slabs + k + 1]`: slab `k` of cell `c`.
    slab_start: Vec<u32>,
    /// Slab bounds along z [m]: slab `b` of a column (`b = cz slabs + k`) holds the particles
    /// with `z_bounds[b] <= z < z_bounds[b + 1]`; the two ends are the particles' extent where
    /// it reaches outside `[0, L]` (so every particle lies within its slab's bounds).
    z_bounds: Vec<f64>,
    home: Vec<u32>,
    /// Rank of x-y column `cx ny + cy` in the tiled column order, and its inverse.
    column_rank: Vec<u32>,
    column_at: Vec<u32>,
}

/// Columns per side of a tile of the column order (see [`CellList::new`]).
const TILE: usize = 8;

impl CellList {
    /// A cell list for the box `[0, len]` with the given boundaries and support radius [m].
    pub fn new(len: [f64; 3], bc: [Boundary; 3], support: f64) -> Result<Self, SchemeError> {
        if !(support.is_finite() && support > 0.0) {
            return Err(SchemeError::Setup(format!("kernel support must be positive, got {support}")));
        }
        let axes = [
            Axis::new(len[0], bc[0], support, 0)?,
            Axis::new(len[1], bc[1], support, 1)?,
            Axis::new(len[2], bc[2], support, 2)?,
        ];
        // Cells are numbered column by column (z fastest, so a column is contiguous and runs of
        // cells merge into one visit), and the x-y columns in tiles of TILE x TILE: the
        // neighbours of a tile's cells then stay in cache while the tile is swept, where an
        // x-major order cycles through 2 reach + 1 whole x-planes (the cost at 1e6 particles).
        let (nx, ny) = (axes[0].n, axes[1].n);
        let mut column_at = Vec::with_capacity(nx * ny);
        for tx in (0..nx).step_by(TILE) {
            for ty in (0..ny).step_by(TILE) {
                for cx in tx..(tx + TILE).min(nx) {
                    for cy in ty..(ty + TILE).min(ny) {
                        column_at.push((cx * ny + cy) as u32);
                    }
                }
            }
        }
        let mut column_rank = vec![0u32; nx * ny];
        for (r, &c) in column_at.iter().enumerate() {
            column_rank[c as usize] = r as u32;
        }
        let slabs = ((2.0 * axes[2].size / support).ceil() as usize).max(1);
        let nb = axes[2].n * slabs;
        let z_bounds = (0..=nb).map(|b| b as f64 * (len[2] / nb as f64)).collect();
        Ok(Self {
            axes,
            support,
            start: Vec::new(),
            order: Vec::new(),
            slabs,
            slab_start: Vec::new(),
            z_bounds,
            home: Vec::new(),
            column_rank,
            column_at,
        })
    }

    pub fn support(&self) -> f64 {
        self.support
    }

    pub fn n_cells(&self) -> usize {
        self.axes[0].n * self.axes[1].n * self.axes[2].n
    }

    /// Bin the particles into the slabs of the cells (a stable counting sort, so the order is
    /// reproducible).
    pub fn update(&mut self, x: &[f64], y: &[f64], z: &[f64]) {
        let np = x.len();
        let nc = self.n_cells();
        let ns = nc * self.slabs;
        let [ax, ay, _] = &self.axes;
        let ny = ay.n;
        // the outer slab bounds reach out to particles outside the box (min/max skip NaN; a
        // NaN has no neighbours, so its slab does not matter)
        let nb = self.z_bounds.len() - 1;
        let len_z = self.axes[2].size * self.axes[2].n as f64;
        let (lo, hi) = z.iter().fold((0.0f64, len_z), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        (self.z_bounds[0], self.z_bounds[nb]) = (lo, hi);
        self.home.clear();
        let (rank, bounds) = (&self.column_rank, &self.z_bounds);
        let per = nb as f64 / len_z;
        self.home.extend((0..np).map(|i| {
            // the slab of the column from the bounds themselves, so that it holds the particle
            let mut b = ((z[i] * per) as usize).min(nb - 1);
            while b > 0 && z[i] < bounds[b] {
                b -= 1;
            }
            while b + 1 < nb && z[i] >= bounds[b + 1] {
                b += 1;
            }
            (rank[ax.cell_of(x[i]) * ny + ay.cell_of(y[i])] as usize * nb + b) as u32
        }));
        self.slab_start.clear();
        self.slab_start.resize(ns + 1, 0);
        for &c in &self.home {
            self.slab_start[c as usize + 1] += 1;
        }
        for c in 0..ns {
            self.slab_start[c + 1] += self.slab_start[c];
        }
        let mut fill = self.slab_start[..ns].to_vec();
        self.order.clear();
        self.order.resize(np, 0);
        for (i, &c) in self.home.iter().enumerate() {
            self.order[fill[c as usize] as usize] = i as u32;
            fill[c as usize] += 1;
        }
        self.start.clear();
        self.start.extend(self.slab_start.iter().step_by(self.slabs));
    }

    /// Slabs per cell along z.
    pub fn slabs(&self) -> usize {
        self.slabs
    }

    /// Sorted positions of the particles in slab `k` of cell `c`.
    pub fn slab(&self, c: usize, k: usize) -> (usize, usize) {
        let f = c * self.slabs + k;
        (self.slab_start[f] as usize, self.slab_start[f + 1] as usize)
    }

    /// The home search cell of sorted position `s`'s cell, as per-axis indices.
    pub fn cell_coords(&self, c: usize) -> [usize; 3] {
        let nz = self.axes[2].n;
        let ny = self.axes[1].n;
        let col = self.column_at[c / nz] as usize;
        [col / ny, col % ny, c % nz]
    }

    /// Every neighbour cell (with its image transform) to visit from home cell `c`; cells that
    /// follow each other in memory under the same transform are merged into one visit.
    pub fn visits(&self, c: usize, out: &mut Vec<CellVisit>) {
        self.visits_where::<false>(c, 0.0, 0.0, out)
    }

    /// [`CellList::visits`] for particles of home cell `c` whose z lies in `[z_lo, z_hi]`, with
    /// only the slabs of each visit that can hold a neighbour of one of them.
    ///
    /// Along a visit the image displacement `dz(z_i) = (z_i + s z_j) - o` is monotone in `z_j`
    /// and non-decreasing in `z_i`. Where `dz(z_lo) >= support` at both bounds of a slab, or
    /// `dz(z_hi) <= -support` at both, every particle of the slab has `|dz| >= support` from
    /// every `z_i` in the window, so `r2 >= dz^2 >= support^2` in floating point as well
    /// (rounding is monotone): the list build would drop it. Such slabs form a head and a tail
    /// of the visit and are cut off; the lists are the same, with fewer candidates tested.
    /// A NaN window cuts nothing.
    pub fn visits_within(&self, c: usize, z_lo: f64, z_hi: f64, out: &mut Vec<CellVisit>) {
        self.visits_where::<true>(c, z_lo, z_hi, out)
    }

    #[inline(always)]
    fn visits_where<const CUT: bool>(&self, c: usize, z_lo: f64, z_hi: f64, out: &mut Vec<CellVisit>) {
        out.clear();
        let cc = self.cell_coords(c);
        let ny = self.axes[1].n;
        let nb = self.z_bounds.len() - 1;
        let s = self.support;
        // the z cells of one column are contiguous: a run of them under one transform is one
        // range (two look-ups, not two per cell); a run of whole columns continues into the
        // next column of the tile, so the columns of a row go inside the run
        for run in self.axes[2].runs(cc[2]) {
            // the run's slabs `b0..b1` of a column, less the head and tail out of reach
            let (mut b0, mut b1) = (run.first * self.slabs, (run.last + 1) * self.slabs);
            if CUT {
                let dz = |z_i: f64, b: usize| image_displacement(z_i, self.z_bounds[b], run.sign, run.offset);
                let out_of_reach = |b: usize| {
                    (dz(z_lo, b) >= s && dz(z_lo, b + 1) >= s) || (dz(z_hi, b) <= -s && dz(z_hi, b + 1) <= -s)
                };
                while b0 < b1 && out_of_reach(b0) {
                    b0 += 1;
                }
                while b0 < b1 && out_of_reach(b1 - 1) {
                    b1 -= 1;
                }
                if b0 == b1 {
                    continue;
                }
            }
            for vx in self.axes[0].visits(cc[0]) {
                for vy in self.axes[1].visits(cc[1]) {
                    let column = self.column_rank[vx.cell * ny + vy.cell] as usize * nb;
                    let (a, b) = (self.slab_start[column + b0], self.slab_start[column + b1]);
                    if a == b {
                        continue;
                    }
                    let (sign, offset) = ([vx.sign, vy.sign, run.sign], [vx.offset, vy.offset, run.offset]);
                    // a range that continues the previous one in memory under the same image
                    // transform extends it: the same particles in the same order, longer runs
                    if let Some(last) = out.last_mut() {
                        if last.range.1 == a && last.sign == sign && last.offset == offset {
                            last.range.1 = b;
                            continue;
                        }
                    }
                    out.push(CellVisit { range: (a, b), sign, offset });
                }
            }
        }
    }
}

/// Displacement from image `j'` to `i` along one axis (see the module doc).
#[inline(always)]
pub fn image_displacement(xi: f64, xj: f64, sign: f64, offset: f64) -> f64 {
    (xi + sign * xj) - offset
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: every image of every particle inside the support, enumerated explicitly.
    fn brute(len: [f64; 3], bc: [Boundary; 3], p: &[[f64; 3]], i: usize, support: f64) -> Vec<(usize, f64)> {
        let mut out = Vec::new();
        let span = |a: usize| (support / len[a]).ceil() as i64 + 1;
        for (j, pj) in p.iter().enumerate() {
            let mut images_per_axis: [Vec<(f64, f64)>; 3] = Default::default();
            for a in 0..3 {
                match bc[a] {
                    Boundary::Periodic => {
                        for m in -span(a)..=span(a) {
                            images_per_axis[a].push((-1.0, m as f64 * len[a]));
                        }
                    }
                    Boundary::Wall => {
                        images_per_axis[a].push((-1.0, 0.0));
                        images_per_axis[a].push((1.0, 0.0));
                        images_per_axis[a].push((1.0, 2.0 * len[a]));
                    }
                }
            }
            for &(sx, ox) in &images_per_axis[0] {
                for &(sy, oy) in &images_per_axis[1] {
                    for &(sz, oz) in &images_per_axis[2] {
                        let d = [
                            image_displacement(p[i][0], pj[0], sx, ox),
                            image_displacement(p[i][1], pj[1], sy, oy),
                            image_displacement(p[i][2], pj[2], sz, oz),
                        ];
                        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        if r2 < support * support && !(j == i && r2 == 0.0) {
                            out.push((j, r2));
                        }
                    }
                }
            }
        }
        out.sort_by(|a, b| a.partial_cmp(b).unwrap());
        out
    }

    fn lcg(seed: &mut u64) -> f64 {
        *seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    fn check_against_brute(len: [f64; 3], bc: [Boundary; 3], support: f64, np: usize) {
        let mut seed = 7;
        let p: Vec<[f64; 3]> =
            (0..np).map(|_| [lcg(&mut seed) * len[0], lcg(&mut seed) * len[1], lcg(&mut seed) * len[2]]).collect();
        let x: Vec<f64> = p.iter().map(|q| q[0]).collect();
        let y: Vec<f64> = p.iter().map(|q| q[1]).collect();
        let z: Vec<f64> = p.iter().map(|q| q[2]).collect();
        let mut cl = CellList::new(len, bc, support).unwrap();
        cl.update(&x, &y, &z);
        let mut visits = Vec::new();
        // every particle through its whole cell's visits, then through its slab's (the slab's
        // extent in z from its particles)
        for (c, windowed) in (0..cl.n_cells()).flat_map(|c| [(c, false), (c, true)]) {
            for s in cl.start[c]..cl.start[c + 1] {
                if windowed {
                    let k = (0..cl.slabs()).find(|&k| (cl.slab(c, k).0..cl.slab(c, k).1).contains(&(s as usize)));
                    let (g0, g1) = cl.slab(c, k.unwrap());
                    let zs = cl.order[g0..g1].iter().map(|&i| z[i as usize]);
                    let (lo, hi) = (zs.clone().fold(f64::INFINITY, f64::min), zs.fold(f64::NEG_INFINITY, f64::max));
                    cl.visits_within(c, lo, hi, &mut visits);
                } else {
                    cl.visits(c, &mut visits);
                }
                let i = cl.order[s as usize] as usize;
                let mut got = Vec::new();
                for v in &visits {
                    for t in v.range.0..v.range.1 {
                        let j = cl.order[t as usize] as usize;
                        let d = [
                            image_displacement(x[i], x[j], v.sign[0], v.offset[0]),
                            image_displacement(y[i], y[j], v.sign[1], v.offset[1]),
                            image_displacement(z[i], z[j], v.sign[2], v.offset[2]),
                        ];
                        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        if r2 < support * support && !(j == i && r2 == 0.0) {
                            got.push((j, r2));
                        }
                    }
                }
                got.sort_by(|a, b| a.partial_cmp(b).unwrap());
                assert_eq!(got, brute(len, bc, &p, i, support), "particle {i}");
            }
        }
    }

    /// A thin periodic axis (3 spacings) with support 2.4 spacings: a neighbour is reached
    /// through two images, and the cell list finds both.
    #[test]
    fn thin_periodic_axis_visits_every_image() {
        check_against_brute([1.5, 0.5, 0.075], [Boundary::Wall, Boundary::Periodic, Boundary::Periodic], 0.06, 300);
    }

    /// Axes shorter than the support on periodic axes: many images of the same particle.
    #[test]
    fn periodic_axis_shorter_than_support() {
        check_against_brute([1.0, 0.3, 0.2], [Boundary::Periodic; 3], 0.45, 120);
    }

    #[test]
    fn walls_give_mirror_images() {
        check_against_brute([0.5, 0.5, 0.5], [Boundary::Wall; 3], 0.2, 200);
    }

    /// With Nz = 3 and support 2.4 dx, the neighbour one cell away in z appears twice:
    /// at dz = dx and dz = -2 dx. The minimum-image convention would keep only the first.
    #[test]
    fn one_neighbour_two_images() {
        let dx = 0.1;
        let len = [1.0, 1.0, 3.0 * dx];
        let x = vec![0.5, 0.5];
        let y = vec![0.5, 0.5];
        let z = vec![0.5 * dx, 1.5 * dx];
        let mut cl = CellList::new(len, [Boundary::Periodic; 3], 2.4 * dx).unwrap();
        cl.update(&x, &y, &z);
        let mut visits = Vec::new();
        let home =
            (0..cl.n_cells()).find(|&c| cl.start[c + 1] > cl.start[c] && cl.order[cl.start[c] as usize] == 0).unwrap();
        cl.visits(home, &mut visits);
        let mut dz = Vec::new();
        for v in &visits {
            for t in v.range.0..v.range.1 {
                let j = cl.order[t as usize] as usize;
                let d = image_displacement(z[0], z[j], v.sign[2], v.offset[2]);
                let dxy = image_displacement(x[0], x[j], v.sign[0], v.offset[0]).abs()
                    + image_displacement(y[0], y[j], v.sign[1], v.offset[1]).abs();
                if j == 1 && dxy == 0.0 && d.abs() < 2.4 * dx {
                    dz.push((d / dx * 1e6).round() / 1e6);
                }
            }
        }
        dz.sort_by(|a, b| a.partial_cmp(b).unwrap());
        assert_eq!(dz, vec![-1.0, 2.0]);
    }

    #[test]
    fn too_thin_wall_axis_is_an_error() {
        assert!(CellList::new([0.1, 1.0, 1.0], [Boundary::Wall; 3], 0.5).is_err());
    }
}
