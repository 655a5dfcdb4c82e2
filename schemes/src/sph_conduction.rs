//! The Cleary–Monaghan SPH conduction operator (Cleary & Monaghan 1999, J. Comput. Phys. 148;
//! Wenzel, Kaddoura & Garrick Eq. 7 and 10), shared by ELPMP and plain SPH.
//!
//! ```text
//! dT_i/dt = 1/(rho_i c_i) sum_j (M_j/rho_j) 4 k_i k_j/(k_i + k_j) (T_i - T_j) F_ij,
//! F_ij    = (x_ij . grad_i W_ij) / |x_ij|^2 = (1/r) dW/dr   (negative; docs/paper-notes.md §9)
//! ```
//!
//! Multiplying by `M_i c_i` gives the heat received by `i` from `j`,
//! `Q_ij = V_i V_j K_ij (T_i - T_j) F_ij` [W] with `V = M/rho` and the harmonic pair
//! conductivity `K_ij = 4 k_i k_j / (k_i + k_j)`. Every factor is symmetric in `(i, j)` and is
//! evaluated in the same order from both sides, and the image displacement negates exactly
//! (see [`crate::neighbours`]), so `Q_ji = -Q_ij` bit for bit: energy is conserved to round-off.
//!
//! The gather runs per particle over a fixed neighbour order (cells in a fixed order, particles
//! sorted by slab and by index inside a cell), so results are bit-identical whatever the
//! number of threads. The particles of one slab of a search cell first build their neighbour
//! lists together over the visits cut to the slab's extent in z ([`CellList::visits_within`];
//! every candidate image tested, the ones inside the support kept in candidate order), then
//! each evaluates the pass over its list: the generic passes sum sequentially in list order;
//! the diffusion exchange with one smoothing length ([`Operator::pair_sums`], the hot loop) is
//! branch-free and sums pair `k` into lane `k % 8`, the lanes added in a fixed tree, so it
//! vectorises and its order is still fixed by the list alone.
//!
//! The lists come from [`crate::neighbours::lists`] (a portable and an AVX-512 build, the same
//! lists bit for bit). The exchange is compiled for AVX-512, AVX2 or neither, from one source.
//!
//! A *pair interaction* (the `pairs` every pass reports, and what pairs/s counts) is one ordered
//! visit of particle `i` to an image of particle `j` inside the support, `i` itself excluded:
//! each unordered pair counts twice, once from each side, as PySPH counts per destination
//! particle over its neighbours.
//!
//! On the slab's lattice the slab visits test 4.7 candidate images per pair kept (8.5 without
//! the cut to the slab's extent in z).
//!
//! On a lattice the operator's second moment `M_i = sum_j V_j (-F_ij) r_ij^2` decides its
//! consistency: for a smooth field it returns `(M_i / 3)` times the exact Laplacian (the
//! continuous kernel has `M = 3`). The textbook M4 kernel at `h = 1.2 dx` on a cubic lattice has
//! `M / 3 = 0.973` (docs/paper-notes.md §17), a dx-independent deficit that sets an error floor.

use crate::kernel::{m4_grad_over_r_no_pairing, pair_h, ThermalKernel};
use crate::mesh::Boundary;
use crate::neighbours::lists::{build_block, candidates, Build, Lists, NbList};
use crate::neighbours::{CellList, CellVisit};
pub use crate::particles::ParticleView;
use crate::profile::{Part, Profile};
use rayon::prelude::*;

pub mod moment_weights;

/// How the pair conductivity is formed from the two particles' conductivities.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConductivityMean {
    /// `4 k_i k_j / (k_i + k_j)`: Cleary & Monaghan, continuous flux at an interface.
    Harmonic,
    /// `k_i + k_j` (twice the arithmetic mean): wrong at interfaces; kept so that tests can
    /// show the checks catch a wrong operator.
    Arithmetic,
}

/// How close pairs are treated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CloseRange {
    /// The paper's cut: no exchange for `q < q_cut` (inside [`ThermalKernel`]).
    Cut,
    /// Textbook SPH: `F_ij r^2 / (r^2 + eta^2)` with `eta^2 = factor h^2` (factor 0.01).
    Eta2(f64),
}

/// Operator constants: kernel, close-range treatment and the per-phase-pair conductivity table.
#[derive(Clone, Debug)]
pub struct Operator {
    pub kernel: ThermalKernel,
    pub close: CloseRange,
    n_phase: usize,
    k_pair: Vec<f64>,
    /// `k_pair` as one row per phase, each padded to every `u8` phase (NaN beyond `n_phase`),
    /// so a look-up by a particle's phase needs no bounds check and cannot leave the row.
    k_rows: Vec<[f64; 256]>,
    /// Each phase's own conductivity `k` [W/(m K)], padded like `k_rows`.
    k_phase: [f64; 256],
    /// Whether pairs across an interface take the series conductivity of their depths
    /// ([`crate::interface`]) instead of the table's harmonic value.
    series: bool,
}

impl Operator {
    /// `conductivity[p]` is phase `p`'s k [W/(m K)].
    pub fn new(kernel: ThermalKernel, close: CloseRange, conductivity: &[f64], mean: ConductivityMean) -> Self {
        let n = conductivity.len();
        let mut k_pair = vec![0.0; n * n];
        for a in 0..n {
            for b in a..n {
                let (ka, kb) = (conductivity[a], conductivity[b]);
                let k = match mean {
                    ConductivityMean::Harmonic => {
                        if ka + kb == 0.0 {
                            0.0
                        } else {
                            4.0 * ka * kb / (ka + kb)
                        }
                    }
                    ConductivityMean::Arithmetic => ka + kb,
                };
                // one value for both orders, so the table is exactly symmetric
                k_pair[a * n + b] = k;
                k_pair[b * n + a] = k;
            }
        }
        let k_rows = (0..n)
            .map(|a| {
                let mut row = [f64::NAN; 256];
                row[..n].copy_from_slice(&k_pair[a * n..(a + 1) * n]);
                row
            })
            .collect();
        let mut k_phase = [f64::NAN; 256];
        k_phase[..n].copy_from_slice(conductivity);
        Self { kernel, close, n_phase: n, k_pair, k_rows, k_phase, series: false }
    }

    /// The same operator, with pairs across an interface given the series conductivity of the
    /// particles' depths ([`crate::pair_conductivity::series_conductivity`]); a pass then reads
    /// [`ParticleView::depth`].
    pub fn with_series_interface(mut self) -> Self {
        self.series = true;
        self
    }

    /// Whether pairs across an interface take the series conductivity.
    pub fn series_interface(&self) -> bool {
        self.series
    }

    /// `F_ij = (1/r) dW/dr` with this operator's close-range treatment [1/m^5].
    #[inline(always)]
    fn grad_over_r(&self, r2: f64, h: f64) -> f64 {
        match self.close {
            CloseRange::Cut => self.kernel.grad_over_r(r2, h),
            CloseRange::Eta2(e) => self.kernel.grad_over_r(r2, h) * r2 / (r2 + e * h * h),
        }
    }

    #[inline(always)]
    fn pair_conductivity(&self, a: u8, b: u8) -> f64 {
        self.k_pair[a as usize * self.n_phase + b as usize]
    }

    /// The pair conductivity of sorted particles `a` and `b` of view `s`: the table's, or for
    /// a pair across an interface with [`Self::with_series_interface`] the series value.
    #[inline(always)]
    fn pair_conductivity_of(&self, s: &ParticleView, a: usize, b: usize) -> f64 {
        let (pa, pb) = (s.phase[a], s.phase[b]);
        if self.series && pa != pb {
            crate::pair_conductivity::series_conductivity(
                self.k_phase[pa as usize],
                self.k_phase[pb as usize],
                s.depth[a],
                s.depth[b],
            )
        } else {
            self.pair_conductivity(pa, pb)
        }
    }
}

/// What one pass over the pairs returns per particle (original order).
#[derive(Clone, Debug, Default)]
pub struct PairSums {
    /// `sum_j Q_ij`: heat received [W].
    pub heat: Vec<f64>,
    /// `sum_j V_i V_j K_ij |F_ij|` [W/K]: the explicit step is bounded (a convex combination)
    /// while `dt <= M_i c_i / conductance_i`.
    pub conductance: Vec<f64>,
    /// Particle-image pairs inside the support in this pass.
    pub pairs: u64,
}

impl PairSums {
    /// The largest bounded explicit step, `min_i M_i c_i / conductance_i` [s].
    pub fn bounded_dt(&self, heat_capacity: &[f64]) -> f64 {
        self.conductance
            .iter()
            .zip(heat_capacity)
            .filter(|(g, _)| **g > 0.0)
            .map(|(g, c)| c / g)
            .fold(f64::INFINITY, f64::min)
    }

    /// The explicit update `T_i += dt Q_i / (M_i c_i)` (Eq. 11).
    pub fn apply(&self, t: &mut [f64], heat_capacity: &[f64], dt: f64) {
        for ((t, q), c) in t.iter_mut().zip(&self.heat).zip(heat_capacity) {
            *t += dt * q / c;
        }
    }
}

/// The pair pass of one explicit diffusion step, refused when `dt` exceeds its bounded limit;
/// returns the sums (apply them with [`PairSums::apply`]) and the limit [s].
pub fn bounded_pass(
    op: &Operator,
    ws: &mut Workspace,
    p: &ParticleView,
    heat_capacity: &[f64],
    dt: f64,
    scheme: &str,
) -> Result<(PairSums, f64), crate::SchemeError> {
    let sums = op.pair_sums(ws, p);
    let limit = sums.bounded_dt(heat_capacity);
    OverLimit::Refuse.steps(dt, limit, scheme)?;
    Ok((sums, limit))
}

/// What an explicit diffusion step longer than its bounded limit does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OverLimit {
    /// The step fails, naming the step and the limit.
    Refuse,
    /// The step is taken as `n` equal steps on the same positions, `n` the fewest that keep
    /// each within the limit (at most [`MAX_SUBCYCLE`]); every one is a convex combination.
    Subcycle,
}

/// The most equal steps [`OverLimit::Subcycle`] splits one step into.
pub const MAX_SUBCYCLE: usize = 1000;

impl OverLimit {
    /// How many equal steps of `dt / n` [s] a step `dt` takes under the bounded limit `limit`
    /// [s]; 1 where `dt <= limit`.
    pub fn steps(self, dt: f64, limit: f64, scheme: &str) -> Result<usize, crate::SchemeError> {
        if dt <= limit {
            return Ok(1);
        }
        let unstable = || crate::SchemeError::Unstable { scheme: scheme.into(), dt, limit };
        if self == OverLimit::Refuse || limit.is_nan() || limit <= 0.0 {
            return Err(unstable());
        }
        let mut n = (dt / limit).ceil();
        while dt / n > limit {
            n += 1.0;
        }
        if n > MAX_SUBCYCLE as f64 {
            return Err(crate::SchemeError::Setup(format!(
                "scheme `{scheme}`: the bounded diffusion step fell to {limit:.6e} s, {n} steps within one step \
                 of {dt:.6e} s (at most {MAX_SUBCYCLE} are taken)"
            )));
        }
        Ok(n as usize)
    }
}

/// Neighbour search and particles copied in cell order, reused between steps.
#[derive(Clone, Debug)]
pub struct Workspace {
    pub cells: CellList,
    sx: Vec<f64>,
    sy: Vec<f64>,
    sz: Vec<f64>,
    st: Vec<f64>,
    sv: Vec<f64>,
    sh: Vec<f64>,
    sc: Vec<f64>,
    sp: Vec<u8>,
    sd: Vec<f64>,
    out_n: Vec<u64>,
    /// Where the passes' time goes (off unless started; see [`crate::profile`]).
    pub profile: Profile,
    /// Take the general gather for the second moment even with one smoothing length (tests
    /// compare the two).
    pub(crate) general_moment: bool,
    /// Lists kept by the last pass for the next ([`Self::keep_lists`]).
    kept: Kept,
    keep_next: bool,
    /// Pairs of the last pass (what keeping its lists would cost, [`KEEP_BYTES`]).
    last_pairs: u64,
}

/// The most bytes of neighbour lists a workspace keeps between two passes ([`Workspace::keep_lists`]);
/// above it the second pass builds its lists again.
pub const KEEP_BYTES: u64 = 64 << 20;

/// Neighbour lists kept from one pass for the next on the same positions, in the buffers of
/// the last time (no allocation once they have grown).
#[derive(Clone, Debug, Default)]
struct Kept {
    /// Whether the lists below are of the last pass and not yet taken.
    valid: bool,
    /// The positions (original order) the lists were built on: a pass on any other builds anew.
    pos: [Vec<f64>; 3],
    /// Whether each list holds the particle itself (built with `X` false).
    with_self: bool,
    /// The groups of cells the pass ran in (their bounds), which `parts` follow.
    groups: Vec<usize>,
    /// The lists of each group of cells of the pass, in its sorted order.
    parts: Vec<KeptPart>,
}

/// One group's lists: that of its `m`-th particle is entries `start[m]..start[m + 1]`.
#[derive(Clone, Debug, Default)]
struct KeptPart {
    start: Vec<usize>,
    b: Vec<u32>,
    r2: Vec<f64>,
}

impl Kept {
    /// Whether `p` is at the positions the lists were built on, bit for bit.
    fn fits(&self, p: &ParticleView, with_self: bool) -> bool {
        let same =
            |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        self.valid
            && self.with_self == with_self
            && same(&self.pos[0], p.x)
            && same(&self.pos[1], p.y)
            && same(&self.pos[2], p.z)
    }
}

impl Workspace {
    pub fn new(len: [f64; 3], bc: [Boundary; 3], support: f64) -> Result<Self, crate::SchemeError> {
        Ok(Self {
            cells: CellList::new(len, bc, support)?,
            sx: Vec::new(),
            sy: Vec::new(),
            sz: Vec::new(),
            st: Vec::new(),
            sv: Vec::new(),
            sh: Vec::new(),
            sc: Vec::new(),
            sp: Vec::new(),
            sd: Vec::new(),
            out_n: Vec::new(),
            profile: Profile::default(),
            general_moment: false,
            kept: Kept::default(),
            keep_next: false,
            last_pairs: 0,
        })
    }

    /// The particles of the last [`Self::load`], in cell order.
    fn sorted(&self) -> ParticleView<'_> {
        ParticleView {
            x: &self.sx,
            y: &self.sy,
            z: &self.sz,
            t: &self.st,
            volume: &self.sv,
            h: &self.sh,
            cn: &self.sc,
            phase: &self.sp,
            depth: &self.sd,
        }
    }

    /// Keep the lists of the next pass without displacements for the pass after it, when the
    /// last pass's pairs say they fit in [`KEEP_BYTES`]; that pass takes them if its particles
    /// are where they were (bit for bit) and its lists hold the particle itself as these do,
    /// and builds its own otherwise. The lists are the ones it would build: the same sums.
    pub fn keep_lists(&mut self) {
        self.keep_next = true;
    }

    fn load(&mut self, p: &ParticleView) {
        self.cells.update(p.x, p.y, p.z);
        self.load_values(p);
    }

    /// The particles copied in the cell order of the last [`CellList::update`].
    fn load_values(&mut self, p: &ParticleView) {
        let ord = &self.cells.order;
        let gather = |dst: &mut Vec<f64>, src: &[f64]| {
            dst.clear();
            dst.extend(ord.iter().map(|&i| src[i as usize]));
        };
        gather(&mut self.sx, p.x);
        gather(&mut self.sy, p.y);
        gather(&mut self.sz, p.z);
        gather(&mut self.st, p.t);
        gather(&mut self.sv, p.volume);
        gather(&mut self.sh, p.h);
        gather(&mut self.sc, p.cn);
        self.sp.clear();
        self.sp.extend(ord.iter().map(|&i| p.phase[i as usize]));
        if p.depth.is_empty() {
            self.sd.clear();
        } else {
            gather(&mut self.sd, p.depth);
        }
    }

    /// Run `pair(a, b, d, r2)` for every sorted particle `a` and every image of every particle
    /// `b` (its own images included, itself excluded) within the support of the *largest*
    /// smoothing length, with `d` the displacement from the image of `b` to `a` (zero unless `D`);
    /// sum the `N`
    /// values it returns per particle, in neighbour order. Returns the sums in original order
    /// and the number of pairs the closure reported as inside its own support. `pass` names the
    /// pass in the [`Self::profile`].
    #[inline(always)]
    pub(crate) fn gather<const N: usize, const D: bool, F>(
        &mut self,
        pass: &'static str,
        p: &ParticleView,
        pair: F,
    ) -> (Vec<[f64; N]>, u64)
    where
        F: Fn(&ParticleView, usize, usize, [f64; 3], f64) -> Option<[f64; N]> + Sync,
    {
        self.gather_lists::<N, D, true, _>(pass, p, |s, a, nb| {
            let mut sum = [0.0; N];
            let mut count = 0u64;
            for k in 0..nb.b.len() {
                let d = if D { [nb.d[0][k], nb.d[1][k], nb.d[2][k]] } else { [0.0; 3] };
                if let Some(q) = pair(s, a, nb.b[k] as usize, d, nb.r2[k]) {
                    for (s, q) in sum.iter_mut().zip(q) {
                        *s += q;
                    }
                    count += 1;
                }
            }
            (sum, count)
        })
    }

    /// For every sorted particle `a`, build its neighbour list (every image of every particle
    /// within the support of the largest smoothing length, itself excluded; in the fixed visit
    /// order) and hand it to `eval`, which returns the particle's `N` sums and how many of the
    /// listed pairs it counted. `D` asks for the displacements in the list. Returns the sums in
    /// original order and the total count. With `X` false the particle itself (`b == a` at
    /// `r2 == 0`) stays in its list, for an `eval` to which it adds nothing and which leaves it
    /// out of its count (one test less per candidate).
    ///
    /// The list is built branch-free (every candidate is written, the fill advances only for
    /// one inside the support), so the distance test costs no mispredicted branches, and `eval`
    /// runs over a short contiguous list the compiler can vectorise.
    ///
    /// `pass` names the pass in the [`Self::profile`]: its binning, list build and evaluation.
    #[inline(always)]
    pub(crate) fn gather_lists<const N: usize, const D: bool, const X: bool, E>(
        &mut self,
        pass: &'static str,
        p: &ParticleView,
        eval: E,
    ) -> (Vec<[f64; N]>, u64)
    where
        E: Fn(&ParticleView, usize, NbList) -> ([f64; N], u64) + Sync,
    {
        let bin = self.profile.stamp();
        let asked = std::mem::take(&mut self.keep_next) && !D && self.last_pairs.saturating_mul(12) <= KEEP_BYTES;
        // taken out while the sorted view borrows the workspace; lists are taken once
        let mut kept = std::mem::take(&mut self.kept);
        let mut reuse = !D && kept.fits(p, !X);
        kept.valid = false;
        if reuse {
            // the same positions: the same cell list
            self.load_values(p);
        } else {
            self.load(p);
        }
        let bin_secs = bin.elapsed();
        let np = p.x.len();
        let support2 = self.cells.support() * self.cells.support();
        let mut out: Vec<[f64; N]> = vec![[0.0; N]; np];
        let nc = self.cells.n_cells();
        // groups of whole cells, each a contiguous run of sorted particles
        let target = (np / (8 * rayon::current_num_threads().max(1))).clamp(256, 8192);
        let mut bounds = vec![0usize];
        let mut acc = 0u32;
        for c in 0..nc {
            acc += self.cells.start[c + 1] - self.cells.start[c];
            if acc as usize >= target {
                bounds.push(c + 1);
                acc = 0;
            }
        }
        if *bounds.last().unwrap() != nc {
            bounds.push(nc);
        }
        // the kept lists follow their pass's groups (another thread count groups otherwise;
        // the cell list is the same, the positions being)
        if reuse && kept.groups != bounds {
            reuse = false;
        }
        // a pass that takes the lists asked to be kept keeps them as they are
        let keep = asked && !reuse;
        // the per-group pair counts, taken out while the sorted view borrows the rest
        let mut out_n = std::mem::take(&mut self.out_n);
        out_n.clear();
        out_n.resize(bounds.len() - 1, 0);
        // the per-group seconds of the list build and the evaluation, when profiled
        let timed = self.profile.is_on();
        let mut out_s = vec![[0.0f64; 2]; if timed { bounds.len() - 1 } else { 0 }];
        // each group's lists, when kept
        if keep {
            kept.parts.resize_with(bounds.len() - 1, KeptPart::default);
            for part in &mut kept.parts {
                part.start.clear();
                part.start.push(0);
                part.b.clear();
                part.r2.clear();
            }
        }
        let (kept_in, kept_out): (&[KeptPart], &mut [KeptPart]) =
            if keep { (&[], &mut kept.parts[..]) } else { (&kept.parts[..], &mut []) };
        let sorted = self.sorted();
        let cells = &self.cells;
        // split the outputs at group boundaries
        let mut jobs = Vec::with_capacity(bounds.len() - 1);
        {
            let mut ro: &mut [[f64; N]] = &mut out;
            let mut rn: &mut [u64] = &mut out_n;
            let mut rs: &mut [[f64; 2]] = &mut out_s;
            let mut rk: &mut [KeptPart] = kept_out;
            let mut offset = 0usize;
            for g in 0..bounds.len() - 1 {
                let end = cells.start[bounds[g + 1]] as usize;
                let (o, ro2) = std::mem::take(&mut ro).split_at_mut(end - offset);
                let (n, rn2) = std::mem::take(&mut rn).split_at_mut(1);
                let (t, rs2) = std::mem::take(&mut rs).split_at_mut(usize::from(timed));
                let (k, rk2) = std::mem::take(&mut rk).split_at_mut(usize::from(keep));
                jobs.push((g, bounds[g], bounds[g + 1], offset, o, n, t, k));
                ro = ro2;
                rn = rn2;
                rs = rs2;
                rk = rk2;
                offset = end;
            }
        }
        let build = Build::of_cpu();
        let pass_loop = self.profile.stamp();
        jobs.into_par_iter().for_each(|(g, c0, c1, offset, oo, on, os, ok)| {
            let mut visits: Vec<CellVisit> = Vec::with_capacity(125);
            let mut lists = Lists::default();
            let mut count = 0u64;
            let clock = |on: bool| on.then(std::time::Instant::now);
            let (mut list_s, mut eval_s) = (0.0, 0.0);
            if reuse {
                let t1 = clock(timed);
                let k = &kept_in[g];
                for a in cells.start[c0] as usize..cells.start[c1] as usize {
                    let m = a - offset;
                    let r = k.start[m]..k.start[m + 1];
                    let nb = NbList { b: &k.b[r.clone()], r2: &k.r2[r], d: [&[], &[], &[]] };
                    let (sum, n) = eval(&sorted, a, nb);
                    oo[a - offset] = sum;
                    count += n;
                }
                if let Some(t1) = t1 {
                    eval_s += t1.elapsed().as_secs_f64();
                }
            }
            for c in (c0..c1).filter(|_| !reuse) {
                // the cell's particles slab by slab, each slab's visits cut to its extent in z
                for k in 0..cells.slabs() {
                    let (g0, g1) = cells.slab(c, k);
                    if g0 == g1 {
                        continue;
                    }
                    let (z_lo, z_hi) = z_extent(&sorted.z[g0..g1]);
                    cells.visits_within(c, z_lo, z_hi, &mut visits);
                    // in blocks, so that a crowded cell's lists stay bounded
                    let cand = candidates(&visits);
                    let block = (BLOCK_ENTRIES / cand).max(1);
                    for a0 in (g0..g1).step_by(block) {
                        let a1 = (a0 + block).min(g1);
                        let t0 = clock(timed);
                        lists.reserve::<D>(cand, a1 - a0);
                        build_block::<D, X>(&sorted, a0, a1, &visits, support2, &mut lists, build);
                        let t1 = clock(timed);
                        for a in a0..a1 {
                            let (sum, k) = eval(&sorted, a, lists.list::<D>(a - a0));
                            oo[a - offset] = sum;
                            count += k;
                        }
                        if let Some(part) = ok.first_mut() {
                            for m in 0..a1 - a0 {
                                let l = lists.list::<D>(m);
                                part.b.extend_from_slice(l.b);
                                part.r2.extend_from_slice(l.r2);
                                part.start.push(part.b.len());
                            }
                        }
                        if let (Some(t0), Some(t1)) = (t0, t1) {
                            list_s += (t1 - t0).as_secs_f64();
                            eval_s += t1.elapsed().as_secs_f64();
                        }
                    }
                }
            }
            on[0] = count;
            if let Some(t) = os.first_mut() {
                *t = [list_s, eval_s];
            }
        });
        let loop_secs = pass_loop.elapsed();
        let pairs = out_n.iter().sum();
        self.out_n = out_n;
        self.last_pairs = pairs;
        if keep {
            for (dst, src) in kept.pos.iter_mut().zip([p.x, p.y, p.z]) {
                dst.clear();
                dst.extend_from_slice(src);
            }
            kept.with_self = !X;
            kept.groups.clone_from(&bounds);
        }
        // kept now, or taken by a pass asked to keep them (the same lists)
        kept.valid = keep || (asked && reuse);
        self.kept = kept;
        // back to original order
        let back = self.profile.stamp();
        let mut orig = vec![[0.0; N]; np];
        for (s, &i) in self.cells.order.iter().enumerate() {
            orig[i as usize] = out[s];
        }
        if let (Some(b0), Some(b1), Some(wall)) = (bin_secs, back.elapsed(), loop_secs) {
            // the loop's wall time split as the threads' seconds in the two parts went
            let (lists_s, eval_s) = out_s.iter().fold((0.0, 0.0), |(l, e), t| (l + t[0], e + t[1]));
            let lists_share = if lists_s + eval_s > 0.0 { lists_s / (lists_s + eval_s) } else { 0.0 };
            self.profile.add(pass, Part::Bin, b0 + b1, 0);
            self.profile.add(pass, Part::Lists, wall * lists_share, 0);
            self.profile.add(pass, Part::Pairs, wall * (1.0 - lists_share), pairs);
        }
        (orig, pairs)
    }
}

/// The least and largest of `z` (NaN skipped: a NaN has no neighbours, whatever the window).
fn z_extent(z: &[f64]) -> (f64, f64) {
    z.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| (lo.min(v), hi.max(v)))
}

/// Whether the CPU runs [`uniform_exchange_avx512`].
fn has_avx512() -> bool {
    crate::cpu().avx512
}

/// Most list entries one block of a slab's particles holds (see [`Workspace::gather_lists`]).
const BLOCK_ENTRIES: usize = 1 << 16;

/// The kernel constants of one smoothing length `h` (see [`Operator::pair_sums`]).
struct UniformKernel {
    inv_h2: f64,
    cut2: f64,
    eta2: f64,
    coef: f64,
}

/// Heat received by sorted particle `a` from its listed neighbours, and its conductance, with
/// one smoothing length: every listed pair is inside the support `2h`. The list may hold the
/// particle itself (`b == a`, `r2 == 0`): it exchanges nothing and is not counted. Returns the
/// two sums and the pairs. Branch-free (both
/// kernel branches computed, one selected) and summed in [`LANES`] lanes so it vectorises.
///
/// With `S` (the series interface conductance) a pair of two phases takes
/// [`crate::pair_conductivity::series_conductivity`] of the two depths, from `k_phase`.
#[inline(always)]
fn uniform_exchange<const S: bool>(
    k: &UniformKernel,
    k_row: &[f64; 256],
    k_phase: &[f64; 256],
    s: &ParticleView,
    a: usize,
    nb: NbList,
) -> ([f64; 2], u64) {
    let (va, ta, ca) = (s.volume[a], s.t[a], s.cn[a]);
    let (pa, da) = (s.phase[a], if S { s.depth[a] } else { 0.0 });
    // the unchecked look-ups below read the listed positions `b`: all inside the view (checked
    // here, once per list, before the loop; `k_row` is indexed by a `u8` phase and holds 256)
    let np = s.volume.len();
    assert!(s.t.len() == np && s.cn.len() == np && s.phase.len() == np);
    assert!(!S || s.depth.len() == np, "the series interface conductance needs every particle's depth");
    let top = nb.b.iter().fold(0u32, |m, &b| m.max(b));
    assert!(nb.b.is_empty() || (top as usize) < np, "neighbour {top} outside the {np} particles");
    // `series`: the pair may cross phases (else `kb` is the row's, as the series term gives it
    // for a pair of one phase: the same bits)
    let term = |b: u32, r2: f64, series: bool| {
        let b = b as usize;
        let q2 = r2 * k.inv_h2;
        let q = q2.sqrt();
        let t = 2.0 - q;
        let g = if q < 1.0 { -3.0 + 2.25 * q } else { -0.75 * t * t / q };
        let mut f = if q2 < k.cut2 { 0.0 } else { k.coef * g };
        if k.eta2 > 0.0 {
            f = f * r2 / (r2 + k.eta2);
        }
        // SAFETY: `b <= top < np`, the length of every slice read (asserted above)
        let (vb, tb, cb, pb) = unsafe {
            (*s.volume.get_unchecked(b), *s.t.get_unchecked(b), *s.cn.get_unchecked(b), *s.phase.get_unchecked(b))
        };
        let kb = if series && pb != pa {
            // SAFETY: as above (`depth` has the view's length when S, asserted)
            let db = unsafe { *s.depth.get_unchecked(b) };
            crate::pair_conductivity::series_conductivity(k_phase[usize::from(pa)], k_phase[usize::from(pb)], da, db)
        } else {
            k_row[usize::from(pb)]
        };
        let w = (va * vb) * kb * (0.5 * (ca + cb)) * f;
        // an image of the particle itself exchanges nothing and adds no conductance
        (w * (ta - tb), if b == a { 0.0 } else { -w })
    };
    let (mut heat, mut cond) = ([0.0; LANES], [0.0; LANES]);
    let mut bs = nb.b.chunks_exact(LANES);
    let mut rs = nb.r2.chunks_exact(LANES);
    for (b, r) in (&mut bs).zip(&mut rs) {
        // a chunk of pairs all in the particle's phase takes the lanes without the series
        // conductance (which then vectorise); one that crosses, the series term lane by lane
        // SAFETY: every `b <= top < np` (asserted above)
        if S && b.iter().any(|&b| unsafe { *s.phase.get_unchecked(b as usize) } != pa) {
            for l in 0..LANES {
                let (q, g) = term(b[l], r[l], true);
                heat[l] += q;
                cond[l] += g;
            }
        } else {
            for l in 0..LANES {
                let (q, g) = term(b[l], r[l], false);
                heat[l] += q;
                cond[l] += g;
            }
        }
    }
    for (l, (&b, &r)) in bs.remainder().iter().zip(rs.remainder()).enumerate() {
        let (q, g) = term(b, r, S);
        heat[l] += q;
        cond[l] += g;
    }
    // the list keeps the particle itself (it adds nothing above); not a pair
    let itself = nb.b.iter().zip(nb.r2).filter(|(&b, &r2)| b as usize == a && r2 == 0.0).count();
    ([lane_sum(&heat), lane_sum(&cond)], (nb.b.len() - itself) as u64)
}

/// [`uniform_exchange`] compiled for AVX2 (hardware gathers for the neighbour look-ups). The
/// same operations lane by lane, no fused multiply-adds (Rust never contracts): the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn uniform_exchange_avx2<const S: bool>(
    k: &UniformKernel,
    k_row: &[f64; 256],
    k_phase: &[f64; 256],
    s: &ParticleView,
    a: usize,
    nb: NbList,
) -> ([f64; 2], u64) {
    uniform_exchange::<S>(k, k_row, k_phase, s, a, nb)
}

/// [`uniform_exchange`] compiled for AVX-512 (eight lanes in one register): the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512vl,popcnt")]
unsafe fn uniform_exchange_avx512<const S: bool>(
    k: &UniformKernel,
    k_row: &[f64; 256],
    k_phase: &[f64; 256],
    s: &ParticleView,
    a: usize,
    nb: NbList,
) -> ([f64; 2], u64) {
    uniform_exchange::<S>(k, k_row, k_phase, s, a, nb)
}

/// Whether the CPU runs [`uniform_exchange_avx2`].
fn has_avx2() -> bool {
    crate::cpu().avx2
}

/// `sum_k term(b_k, r2_k)` over a list, pair `k` in lane `k % LANES` (see [`LANES`]).
#[inline(always)]
fn lanes(nb: NbList, term: impl Fn(u32, f64) -> f64) -> f64 {
    let mut acc = [0.0; LANES];
    let mut bs = nb.b.chunks_exact(LANES);
    let mut rs = nb.r2.chunks_exact(LANES);
    for (b, r) in (&mut bs).zip(&mut rs) {
        for l in 0..LANES {
            acc[l] += term(b[l], r[l]);
        }
    }
    for (l, (&b, &r)) in bs.remainder().iter().zip(rs.remainder()).enumerate() {
        acc[l] += term(b, r);
    }
    lane_sum(&acc)
}

/// Partial sums per particle: pair `k` of a list goes to lane `k % LANES`, and the lanes are
/// summed in a fixed tree ([`lane_sum`]), so the order is fixed by the list alone (not by
/// threads) and the loop vectorises.
const LANES: usize = 8;

#[inline(always)]
fn lane_sum(s: &[f64; LANES]) -> f64 {
    ((s[0] + s[1]) + (s[2] + s[3])) + ((s[4] + s[5]) + (s[6] + s[7]))
}

/// The one-smoothing-length exchange over every list, in the widest build the CPU runs
/// (`wide`: AVX2, AVX-512); `S` as in [`uniform_exchange`].
fn uniform_pass<const S: bool>(
    ws: &mut Workspace,
    p: &ParticleView,
    uk: &UniformKernel,
    k_rows: &[[f64; 256]],
    k_phase: &[f64; 256],
    wide: (bool, bool),
) -> (Vec<[f64; 2]>, u64) {
    let (avx2, avx512) = wide;
    ws.gather_lists::<2, false, false, _>("exchange", p, |s, a, nb| {
        let k_row = &k_rows[s.phase[a] as usize];
        #[cfg(target_arch = "x86_64")]
        if avx512 {
            // SAFETY: the CPU has AVX-512 F and VL (checked by `has_avx512`)
            return unsafe { uniform_exchange_avx512::<S>(uk, k_row, k_phase, s, a, nb) };
        }
        #[cfg(target_arch = "x86_64")]
        if avx2 {
            // SAFETY: the CPU has AVX2 and FMA (checked by `has_avx2`)
            return unsafe { uniform_exchange_avx2::<S>(uk, k_row, k_phase, s, a, nb) };
        }
        uniform_exchange::<S>(uk, k_row, k_phase, s, a, nb)
    })
}

/// Pair terms computed at most this many at a time (a stack buffer) by [`sums_in_order`].
const ORDER_CHUNK: usize = 64;

/// `sum_k term(b_k, r2_k)` over the pairs of a list inside `2h` (`r2 < four_h2`), the `N`
/// sums added in list order, as the general gather adds them (so the same bits), with the
/// terms of a chunk computed first, branch-free, into a buffer (the loop vectorises). Returns
/// the sums and the pairs counted. A list may hold the particle `a` itself (at `r2 == 0`): it
/// is not counted, and its term must be zero (it then changes no bit of a sum). `term` is
/// called only with `b < np`, every listed index having been checked against `np` here.
#[inline(always)]
pub(crate) fn sums_in_order<const N: usize>(
    nb: NbList,
    a: usize,
    np: usize,
    four_h2: f64,
    term: impl Fn(usize, f64) -> [f64; N],
) -> ([f64; N], u64) {
    let top = nb.b.iter().fold(0u32, |m, &b| m.max(b));
    assert!(nb.b.is_empty() || (top as usize) < np, "neighbour {top} outside the {np} particles");
    let (mut sum, mut count) = ([0.0; N], 0u64);
    let mut buf = [[0.0f64; N]; ORDER_CHUNK];
    for (bs, rs) in nb.b.chunks(ORDER_CHUNK).zip(nb.r2.chunks(ORDER_CHUNK)) {
        for ((t, &b), &r2) in buf.iter_mut().zip(bs).zip(rs) {
            let inside = r2 < four_h2;
            let q = term(b as usize, r2);
            *t = if inside { q } else { [0.0; N] };
            count += u64::from(inside);
        }
        for t in &buf[..bs.len()] {
            for (s, q) in sum.iter_mut().zip(t) {
                *s += q;
            }
        }
    }
    let itself = nb.b.iter().zip(nb.r2).filter(|(&b, &r2)| b as usize == a && r2 == 0.0).count();
    (sum, count - itself as u64)
}

/// [`Operator::second_moment`] of sorted particle `a` over its list, one smoothing length `h`
/// ([`sums_in_order`]; the particle's own term is zero: `r2 = 0`).
#[inline(always)]
fn moment_lanes(op: &Operator, s: &ParticleView, a: usize, nb: NbList, h: f64) -> ([f64; 1], u64) {
    let np = s.volume.len();
    assert!(s.cn.len() == np && a < np);
    let ca = s.cn[a];
    sums_in_order::<1>(
        nb,
        a,
        np,
        4.0 * h * h,
        #[inline(always)]
        |b, r2| {
            // SAFETY: `b < np` ([`sums_in_order`]), the length of both slices (asserted above)
            let (vb, cb) = unsafe { (*s.volume.get_unchecked(b), *s.cn.get_unchecked(b)) };
            [op.moment_term(vb, ca, cb, r2, h)]
        },
    )
}

/// [`moment_lanes`] compiled for AVX2: the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn moment_lanes_avx2(op: &Operator, s: &ParticleView, a: usize, nb: NbList, h: f64) -> ([f64; 1], u64) {
    moment_lanes(op, s, a, nb, h)
}

/// [`moment_lanes`] compiled for AVX-512: the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,avx512f,avx512vl,popcnt")]
unsafe fn moment_lanes_avx512(op: &Operator, s: &ParticleView, a: usize, nb: NbList, h: f64) -> ([f64; 1], u64) {
    moment_lanes(op, s, a, nb, h)
}

impl Operator {
    /// Heat received by every particle and its total conductance (see [`PairSums`]).
    pub fn pair_sums(&self, ws: &mut Workspace, p: &ParticleView) -> PairSums {
        let close = self.close;
        let kernel = self.kernel;
        let exchange = |s: &ParticleView, a: usize, b: usize, f: f64| {
            let w = (s.volume[a] * s.volume[b]) * self.pair_conductivity_of(s, a, b) * (0.5 * (s.cn[a] + s.cn[b])) * f;
            // an image of the particle itself exchanges nothing and adds no conductance
            Some([w * (s.t[a] - s.t[b]), if a == b { 0.0 } else { -w }])
        };
        let uniform = p.h.first().is_some_and(|&h0| p.h.iter().all(|&h| h == h0));
        let (sums, pairs) = if uniform {
            // one smoothing length: the kernel's constants once, no division per pair
            let h = p.h[0];
            let inv_h2 = 1.0 / (h * h);
            let cut2 = match close {
                CloseRange::Cut => kernel.q_cut * kernel.q_cut,
                CloseRange::Eta2(_) => 0.0,
            };
            let eta2 = match close {
                CloseRange::Cut => 0.0,
                CloseRange::Eta2(e) => e * h * h,
            };
            let coef = kernel.c_n * inv_h2 * inv_h2 / (h * std::f64::consts::PI);
            let uk = UniformKernel { inv_h2, cut2, eta2, coef };
            // beyond `n_phase` the padded rows hold NaN: refuse such a phase outright
            assert!(p.phase.iter().all(|&ph| (ph as usize) < self.n_phase), "particle phase outside the table");
            let k_rows = &self.k_rows[..];
            let k_phase = &self.k_phase;
            assert!(!self.series || p.depth.len() == p.x.len(), "the series interface conductance needs every depth");
            let (avx2, avx512) = (has_avx2(), has_avx512());
            if self.series {
                uniform_pass::<true>(ws, p, &uk, k_rows, k_phase, (avx2, avx512))
            } else {
                uniform_pass::<false>(ws, p, &uk, k_rows, k_phase, (avx2, avx512))
            }
        } else {
            ws.gather::<_, false, _>("exchange", p, |s, a, b, _d, r2| {
                let h = pair_h(s.h[a], s.h[b]);
                if r2 >= 4.0 * h * h {
                    return None;
                }
                exchange(s, a, b, self.grad_over_r(r2, h))
            })
        };
        PairSums { heat: sums.iter().map(|q| q[0]).collect(), conductance: sums.iter().map(|q| q[1]).collect(), pairs }
    }

    /// The second moment `M_i = sum_j V_j (-F_ij) r_ij^2` of the kernel at every particle,
    /// with this operator's kernel and close-range treatment (3 for an exact Laplacian).
    ///
    /// With one smoothing length the terms are computed in lanes (the widest build the CPU
    /// runs, [`moment_lanes`]) and summed in list order, as the general gather sums them: the
    /// same bits either way (a test compares them).
    pub fn second_moment(&self, ws: &mut Workspace, p: &ParticleView) -> Vec<f64> {
        let uniform = p.h.first().is_some_and(|&h0| p.h.iter().all(|&h| h == h0));
        let sums = if uniform && !ws.general_moment {
            let h = p.h[0];
            let (avx2, avx512) = (has_avx2(), has_avx512());
            // lists with the particle itself, as the exchange's (which may take them, kept)
            ws.gather_lists::<1, false, false, _>("second moment", p, |s, a, nb| {
                #[cfg(target_arch = "x86_64")]
                if avx512 {
                    // SAFETY: the CPU has AVX-512 F and VL (checked by `has_avx512`)
                    return unsafe { moment_lanes_avx512(self, s, a, nb, h) };
                }
                #[cfg(target_arch = "x86_64")]
                if avx2 {
                    // SAFETY: the CPU has AVX2 and FMA (checked by `has_avx2`)
                    return unsafe { moment_lanes_avx2(self, s, a, nb, h) };
                }
                moment_lanes(self, s, a, nb, h)
            })
            .0
        } else {
            ws.gather::<_, false, _>("second moment", p, |s, a, b, _d, r2| {
                let h = pair_h(s.h[a], s.h[b]);
                if r2 >= 4.0 * h * h {
                    return None;
                }
                Some([self.moment_term(s.volume[b], s.cn[a], s.cn[b], r2, h)])
            })
            .0
        };
        sums.iter().map(|m| m[0]).collect()
    }

    /// A pair's term of [`Self::second_moment`], `-V_b F(r2, h) r2 (c_a + c_b) / 2`, inside
    /// the support of `h`: `vb` the volume of `b` [m^3], `ca`, `cb` the two normalisations.
    #[inline(always)]
    pub(crate) fn moment_term(&self, vb: f64, ca: f64, cb: f64, r2: f64, h: f64) -> f64 {
        -vb * self.grad_over_r(r2, h) * r2 * (0.5 * (ca + cb))
    }

    /// Volume sum `phi_i = sum_j V_j W_ij` including the particle itself, with the textbook
    /// M4 kernel (no cut, no `c_n`) at the pair smoothing length. For one phase it is
    /// `rho_SPH(X_i) / rho` of Eq. (2); consistency asks for 1.
    pub fn volume_sum(ws: &mut Workspace, p: &ParticleView) -> Vec<f64> {
        let k = ThermalKernel::TEXTBOOK;
        if p.h.first().is_some_and(|&h0| p.h.iter().all(|&h| h == h0)) {
            // one smoothing length: every listed pair is inside 2h; branch-free, in lanes
            let h = p.h[0];
            let (inv_h, norm) = (1.0 / h, 1.0 / (std::f64::consts::PI * h * h * h));
            let (phi, _) = ws.gather_lists::<1, false, true, _>("volume sum", p, |s, _a, nb| {
                let np = s.volume.len();
                let term = |b: u32, r2: f64| {
                    let q = r2.sqrt() * inv_h;
                    let (t, u) = ((2.0 - q).max(0.0), 1.0 - q);
                    let f = if q < 1.0 { 0.25 * t * t * t - u * u * u } else { 0.25 * t * t * t };
                    assert!((b as usize) < np);
                    s.volume[b as usize] * (norm * f)
                };
                ([lanes(nb, term)], 0)
            });
            return phi.iter().enumerate().map(|(i, v)| v[0] + p.volume[i] * k.w(0.0, p.h[i])).collect();
        }
        let (phi, _) = ws.gather::<_, false, _>("volume sum", p, |s, a, b, _d, r2| {
            let h = pair_h(s.h[a], s.h[b]);
            if r2 >= 4.0 * h * h {
                return None;
            }
            Some([s.volume[b] * k.w(r2.sqrt(), h)])
        });
        phi.iter().enumerate().map(|(i, v)| v[0] + p.volume[i] * k.w(0.0, p.h[i])).collect()
    }

    /// The consistency-pressure push of the residual-velocity closure (see [`crate::elpmp`]):
    /// `G_i = -h_i sum_j V_j (p_i + p_j) grad_i W_ij` with `p = phi - phi_0`, textbook M4
    /// kernel with the no-pairing gradient ([`crate::kernel::m4_grad_over_r_no_pairing`]).
    /// Dimensionless; pair terms are antisymmetric. With `tangential`, a particle with the other
    /// phase in its support keeps only the push's part tangent to the interface:
    /// `G_i - (G_i . n_i) n_i` with `n_i` the unit vector along
    /// `sum_{j other phase} V_j grad_i W_ij`.
    pub fn consistency_push(ws: &mut Workspace, p: &ParticleView, pressure: &[f64], tangential: bool) -> Vec<[f64; 3]> {
        // the pressure rides in the `t` slot
        let view = ParticleView { t: pressure, ..*p };
        let uniform = p.h.first().is_some_and(|&h0| p.h.iter().all(|&h| h == h0));
        if !tangential {
            return if uniform { Self::uniform_push(ws, &view, p.h[0]) } else { Self::push_any_h(ws, &view) };
        }
        let with_normal = if uniform {
            Self::uniform_push_and_normal(ws, &view, p.h[0])
        } else {
            Self::push_and_normal_any_h(ws, &view)
        };
        with_normal.iter().map(|g| tangent_part([g[0], g[1], g[2]], [g[3], g[4], g[5]])).collect()
    }

    /// [`Self::consistency_push`] with one smoothing length `h`: every listed pair is inside
    /// `2h`; the gradient branch-free, summed in lanes (the same function as
    /// [`crate::kernel::m4_grad_over_r_no_pairing`], `-1 / (pi h^5)` times `1/q` for `q < 2/3`,
    /// `3 - 9q/4` for `q < 1`, `3 (2 - q)^2 / (4q)` beyond, and zero at `r = 0`).
    fn uniform_push(ws: &mut Workspace, view: &ParticleView, h: f64) -> Vec<[f64; 3]> {
        let inv_h2 = 1.0 / (h * h);
        let scale = 1.0 / (std::f64::consts::PI * h.powi(5));
        let (g, _) = ws.gather_lists::<3, true, true, _>("closure push", view, |s, a, nb| {
            let np = s.volume.len();
            let (pa, ha) = (s.t[a], s.h[a]);
            let factor = |b: u32, r2: f64| {
                let b = b as usize;
                assert!(b < np);
                -s.volume[b] * (pa + s.t[b]) * uniform_grad_over_r(r2, inv_h2, scale) * ha
            };
            let mut acc = [[0.0; LANES]; 3];
            let n = nb.b.len();
            let (d0, d1, d2) = (&nb.d[0][..n], &nb.d[1][..n], &nb.d[2][..n]);
            for k in 0..n {
                let f = factor(nb.b[k], nb.r2[k]);
                let l = k % LANES;
                acc[0][l] += f * d0[k];
                acc[1][l] += f * d1[k];
                acc[2][l] += f * d2[k];
            }
            (acc.map(|c| lane_sum(&c)), 0)
        });
        g
    }

    /// [`Self::uniform_push`] (its first three sums, the same bits) and the unnormalised
    /// interface normal `sum_{j other phase} V_j grad_i W_ij` (the last three).
    fn uniform_push_and_normal(ws: &mut Workspace, view: &ParticleView, h: f64) -> Vec<[f64; 6]> {
        let inv_h2 = 1.0 / (h * h);
        let scale = 1.0 / (std::f64::consts::PI * h.powi(5));
        let (g, _) = ws.gather_lists::<6, true, true, _>("closure push", view, |s, a, nb| {
            let np = s.volume.len();
            let (pa, ha, phase) = (s.t[a], s.h[a], s.phase[a]);
            let mut acc = [[0.0; LANES]; 6];
            let n = nb.b.len();
            let (d0, d1, d2) = (&nb.d[0][..n], &nb.d[1][..n], &nb.d[2][..n]);
            for k in 0..n {
                let b = nb.b[k] as usize;
                assert!(b < np);
                let g = uniform_grad_over_r(nb.r2[k], inv_h2, scale);
                let f = -s.volume[b] * (pa + s.t[b]) * g * ha;
                let other = if s.phase[b] == phase { 0.0 } else { s.volume[b] * g };
                let l = k % LANES;
                acc[0][l] += f * d0[k];
                acc[1][l] += f * d1[k];
                acc[2][l] += f * d2[k];
                acc[3][l] += other * d0[k];
                acc[4][l] += other * d1[k];
                acc[5][l] += other * d2[k];
            }
            (acc.map(|c| lane_sum(&c)), 0)
        });
        g
    }

    /// [`Self::consistency_push`] for any smoothing lengths (pair mean `h_ij`), in list order.
    fn push_any_h(ws: &mut Workspace, view: &ParticleView) -> Vec<[f64; 3]> {
        let (g, _) = ws.gather::<3, true, _>("closure push", view, |s, a, b, d, r2| {
            let h = pair_h(s.h[a], s.h[b]);
            if r2 >= 4.0 * h * h {
                return None;
            }
            // grad_i W_ij = d (1/r) dW/dr
            let f = -s.volume[b] * (s.t[a] + s.t[b]) * m4_grad_over_r_no_pairing(r2, h) * s.h[a];
            Some([f * d[0], f * d[1], f * d[2]])
        });
        g
    }

    /// [`Self::push_any_h`] and the unnormalised interface normal, as
    /// [`Self::uniform_push_and_normal`].
    fn push_and_normal_any_h(ws: &mut Workspace, view: &ParticleView) -> Vec<[f64; 6]> {
        let (g, _) = ws.gather::<6, true, _>("closure push", view, |s, a, b, d, r2| {
            let h = pair_h(s.h[a], s.h[b]);
            if r2 >= 4.0 * h * h {
                return None;
            }
            let g = m4_grad_over_r_no_pairing(r2, h);
            let f = -s.volume[b] * (s.t[a] + s.t[b]) * g * s.h[a];
            let o = if s.phase[b] == s.phase[a] { 0.0 } else { s.volume[b] * g };
            Some([f * d[0], f * d[1], f * d[2], o * d[0], o * d[1], o * d[2]])
        });
        g
    }
}

/// `(1/r) dW/dr` of the textbook M4 kernel at `r^2` for one smoothing length (`inv_h2 = 1/h^2`,
/// `scale = 1/(pi h^5)`), zero at `r = 0`, without branches the compiler keeps.
#[inline(always)]
fn uniform_grad_over_r(r2: f64, inv_h2: f64, scale: f64) -> f64 {
    let q = (r2 * inv_h2).sqrt();
    let t = 2.0 - q;
    let g = if q < 2.0 / 3.0 {
        -1.0 / q
    } else if q < 1.0 {
        -3.0 + 2.25 * q
    } else {
        -0.75 * t * t / q
    };
    if r2 == 0.0 {
        0.0
    } else {
        scale * g
    }
}

/// `g - (g . n) n / |n|^2`: the part of `g` tangent to the plane normal to `n` (`g` itself where
/// `n` is zero: no other phase in the support).
fn tangent_part(g: [f64; 3], n: [f64; 3]) -> [f64; 3] {
    let nn = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    if nn == 0.0 {
        return g;
    }
    let c = (g[0] * n[0] + g[1] * n[1] + g[2] * n[2]) / nn;
    [g[0] - c * n[0], g[1] - c * n[1], g[2] - c * n[2]]
}

#[cfg(test)]
mod tests;
