//! Neighbour lists: for each particle of a block (of one slab of a search cell, in cell
//! order), every candidate image over the block's visits ([`super::CellList::visits_within`])
//! that lies inside the support, in visit order, with its squared distance and, when asked for,
//! its displacement.
//!
//! Three builds give the same lists, bit for bit (a test compares them): the portable one
//! (branch-free: every candidate written, the fill advanced only for one inside the support);
//! with AVX2, four candidates at a time, each vector of candidates loaded once for all the
//! block's particles and the kept ones moved to the front by a permutation looked up from the
//! mask (AVX2 has no compress); with AVX-512, eight at a time and the kept ones compressed into
//! the list. The caller chooses ([`Build::of_cpu`]; `ELPMP_SIMD` caps it).

use super::{image_displacement, CellVisit};
use crate::particles::ParticleView;

/// Entries to spare at the end of each list: the AVX-512 build stores whole vectors of eight.
pub(crate) const SPARE: usize = 8;

/// One particle's neighbour list in visit order: sorted index `b`, squared distance and (when
/// asked for) the displacement from the image of `b` to the particle.
#[derive(Clone, Copy)]
pub struct NbList<'a> {
    pub b: &'a [u32],
    pub r2: &'a [f64],
    pub d: [&'a [f64]; 3],
}

/// Neighbour lists of a block of particles of one slab of a cell (particles `a0..a1` in sorted
/// order), `stride` entries apart: list `m` (particle `a0 + m`) is entries
/// `m stride .. m stride + n[m]`.
#[derive(Default)]
pub(crate) struct Lists {
    pub(crate) b: Vec<u32>,
    pub(crate) r2: Vec<f64>,
    pub(crate) d: [Vec<f64>; 3],
    pub(crate) n: Vec<usize>,
    pub(crate) stride: usize,
}

impl Lists {
    /// Room for `count` lists of `cand` candidates each ([`candidates`]), with displacements
    /// when `D`.
    pub(crate) fn reserve<const D: bool>(&mut self, cand: usize, count: usize) {
        self.stride = cand;
        let len = self.stride * count;
        if self.b.len() < len {
            self.b.resize(len, 0);
            self.r2.resize(len, 0.0);
            if D {
                for d in &mut self.d {
                    d.resize(len, 0.0);
                }
            }
        }
        self.n.clear();
        self.n.resize(count, 0);
    }

    /// List `m` (displacements only when `D`).
    pub(crate) fn list<const D: bool>(&self, m: usize) -> NbList<'_> {
        let r = m * self.stride..m * self.stride + self.n[m];
        NbList {
            b: &self.b[r.clone()],
            r2: &self.r2[r.clone()],
            d: if D { [&self.d[0][r.clone()], &self.d[1][r.clone()], &self.d[2][r]] } else { [&[], &[], &[]] },
        }
    }
}

/// The candidates over `visits`, plus [`SPARE`] for the whole vectors the wide build stores:
/// the room one list needs.
pub(crate) fn candidates(visits: &[CellVisit]) -> usize {
    visits.iter().map(|v| (v.range.1 - v.range.0) as usize).sum::<usize>() + SPARE
}

/// Which build of [`build_block`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Build {
    Portable,
    /// Needs AVX2 (checked by [`Build::of_cpu`]).
    Avx2,
    /// Needs AVX-512 F and VL (checked by [`Build::of_cpu`]).
    Avx512,
}

impl Build {
    /// The widest build this CPU runs, under `ELPMP_SIMD` ([`crate::cpu`]).
    pub(crate) fn of_cpu() -> Self {
        let c = crate::cpu();
        if c.avx512 {
            Build::Avx512
        } else if c.avx2 {
            Build::Avx2
        } else {
            Build::Portable
        }
    }

    /// `portable`, `avx2` or `avx512`.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Build::Portable => "portable",
            Build::Avx2 => "avx2",
            Build::Avx512 => "avx512",
        }
    }
}

/// Build the lists of particles `a0..a1` (of one slab of a cell) over `visits` into `out`
/// (reserved for them): each with [`build_list`], or with [`build_block_avx2`] or
/// [`build_block_avx512`] (the same lists).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn build_block<const D: bool, const X: bool>(
    s: &ParticleView,
    a0: usize,
    a1: usize,
    visits: &[CellVisit],
    support2: f64,
    out: &mut Lists,
    build: Build,
) {
    assert!(out.n.len() == a1 - a0 && out.b.len() >= out.stride * (a1 - a0));
    #[cfg(target_arch = "x86_64")]
    match build {
        // SAFETY: Avx512 only where the CPU has AVX-512 F and VL, Avx2 only where it has AVX2
        // ([`Build::of_cpu`], or a test that checked the CPU); room checked above and in them
        Build::Avx512 => return unsafe { build_block_avx512::<D, X>(s, a0, a1, visits, support2, out) },
        Build::Avx2 => return unsafe { build_block_avx2::<D, X>(s, a0, a1, visits, support2, out) },
        Build::Portable => {}
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = build;
    let w = out.stride;
    for m in 0..a1 - a0 {
        let r = m * w..(m + 1) * w;
        let [dx, dy, dz] = &mut out.d;
        let d: [&mut [f64]; 3] =
            if D { [&mut dx[r.clone()], &mut dy[r.clone()], &mut dz[r.clone()]] } else { [&mut [], &mut [], &mut []] };
        out.n[m] = build_list::<D, X>(s, a0 + m, visits, support2, &mut out.b[r.clone()], &mut out.r2[r], d);
    }
}

/// The neighbour list of sorted particle `a` over `visits` into `lb`, `lr2` (and `ld` when `D`):
/// every candidate image inside `support2` but (when `X`) `a` itself, in visit order. Returns
/// its length. The buffers must hold every candidate.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn build_list<const D: bool, const X: bool>(
    s: &ParticleView,
    a: usize,
    visits: &[CellVisit],
    support2: f64,
    lb: &mut [u32],
    lr2: &mut [f64],
    ld: [&mut [f64]; 3],
) -> usize {
    let cand: usize = visits.iter().map(|v| (v.range.1 - v.range.0) as usize).sum();
    assert!(lb.len() >= cand && lr2.len() >= cand && (!D || ld.iter().all(|d| d.len() >= cand)));
    assert!(visits.iter().all(|v| v.range.0 <= v.range.1 && v.range.1 as usize <= s.x.len()));
    assert!(s.y.len() == s.x.len() && s.z.len() == s.x.len() && a < s.x.len());
    let [ldx, ldy, ldz] = ld;
    let (xi, yi, zi) = (s.x[a], s.y[a], s.z[a]);
    let mut n = 0usize;
    for v in visits {
        let (r0, r1) = (v.range.0 as usize, v.range.1 as usize);
        let (bx, by, bz) = (&s.x[r0..r1], &s.y[r0..r1], &s.z[r0..r1]);
        // no mirror on any axis (the common case): `(x_i + (-1) x_j) - o` is `(x_i - x_j) - o`
        // exactly, without the multiplications
        let periodic = v.sign == [-1.0; 3];
        // and no shift either (the home image): `(x_i - x_j) - 0` is `x_i - x_j` exactly
        let home = periodic && v.offset == [0.0; 3];
        for k in 0..bx.len() {
            let b = r0 + k;
            let (dx, dy, dz) = if home {
                (xi - bx[k], yi - by[k], zi - bz[k])
            } else if periodic {
                ((xi - bx[k]) - v.offset[0], (yi - by[k]) - v.offset[1], (zi - bz[k]) - v.offset[2])
            } else {
                (
                    image_displacement(xi, bx[k], v.sign[0], v.offset[0]),
                    image_displacement(yi, by[k], v.sign[1], v.offset[1]),
                    image_displacement(zi, bz[k], v.sign[2], v.offset[2]),
                )
            };
            let r2 = dx * dx + dy * dy + dz * dz;
            // SAFETY: `n` is at most the number of candidates seen before this one, and the
            // buffers hold all of them (asserted above)
            unsafe {
                *lb.get_unchecked_mut(n) = b as u32;
                *lr2.get_unchecked_mut(n) = r2;
                if D {
                    *ldx.get_unchecked_mut(n) = dx;
                    *ldy.get_unchecked_mut(n) = dy;
                    *ldz.get_unchecked_mut(n) = dz;
                }
            }
            // skip the particle itself (`X`; else the caller does); its other images (mirror,
            // periodic) are geometric neighbours like any other. Written first, kept by
            // advancing: no branch.
            n += if X { (r2 < support2) & ((b != a) | (r2 != 0.0)) } else { r2 < support2 } as usize;
        }
    }
    n
}

/// The lists of [`build_block`] eight candidates at a time with AVX-512, each vector of
/// candidates loaded once for all the slab's particles: the same displacement and distance
/// arithmetic lane by lane as [`build_list`] (no fused multiply-adds), the same test, and the
/// kept candidates compressed to the front in candidate order, so every list is the one
/// [`build_list`] returns, bit for bit. Whole vectors are stored (the stride has [`SPARE`] to
/// spare).
///
/// # Safety
/// The CPU must have AVX-512 F and VL.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512vl,popcnt")]
unsafe fn build_block_avx512<const D: bool, const X: bool>(
    s: &ParticleView,
    a0: usize,
    a1: usize,
    visits: &[CellVisit],
    support2: f64,
    out: &mut Lists,
) {
    use std::arch::x86_64::*;
    let w = out.stride;
    let count = a1 - a0;
    assert!(w >= candidates(visits) && out.n.len() == count && out.b.len() >= w * count && out.r2.len() >= w * count);
    assert!(!D || out.d.iter().all(|d| d.len() >= w * count));
    assert!(visits.iter().all(|v| v.range.0 <= v.range.1 && v.range.1 as usize <= s.x.len()));
    assert!(s.y.len() == s.x.len() && s.z.len() == s.x.len() && a1 <= s.x.len() && s.x.len() < i32::MAX as usize);
    let s2 = _mm512_set1_pd(support2);
    let zero = _mm512_setzero_pd();
    let iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let (px, py, pz) = (s.x.as_ptr(), s.y.as_ptr(), s.z.as_ptr());
    let (ob, or2) = (out.b.as_mut_ptr(), out.r2.as_mut_ptr());
    let [odx, ody, odz] = &mut out.d;
    let (odx, ody, odz) = (odx.as_mut_ptr(), ody.as_mut_ptr(), odz.as_mut_ptr());
    let fill = &mut out.n;
    for v in visits {
        let (r0, r1) = (v.range.0 as usize, v.range.1 as usize);
        let periodic = v.sign == [-1.0; 3];
        let home = periodic && v.offset == [0.0; 3];
        let (ox, oy, oz) = (_mm512_set1_pd(v.offset[0]), _mm512_set1_pd(v.offset[1]), _mm512_set1_pd(v.offset[2]));
        let (gx, gy, gz) = (_mm512_set1_pd(v.sign[0]), _mm512_set1_pd(v.sign[1]), _mm512_set1_pd(v.sign[2]));
        let mut k = r0;
        while k < r1 {
            let left = r1 - k;
            let m: __mmask8 = if left >= SPARE { 0xff } else { (1u8 << left) - 1 };
            // SAFETY: the masked lanes are not read; the others are below `r1 <= len`
            let (bx, by, bz) = unsafe {
                (
                    _mm512_maskz_loadu_pd(m, px.add(k)),
                    _mm512_maskz_loadu_pd(m, py.add(k)),
                    _mm512_maskz_loadu_pd(m, pz.add(k)),
                )
            };
            let idx = _mm256_add_epi32(_mm256_set1_epi32(k as i32), iota);
            for (slot, n) in fill.iter_mut().enumerate() {
                let a = a0 + slot;
                let (xi, yi, zi) = (_mm512_set1_pd(s.x[a]), _mm512_set1_pd(s.y[a]), _mm512_set1_pd(s.z[a]));
                let (dx, dy, dz) = if home {
                    (_mm512_sub_pd(xi, bx), _mm512_sub_pd(yi, by), _mm512_sub_pd(zi, bz))
                } else if periodic {
                    (
                        _mm512_sub_pd(_mm512_sub_pd(xi, bx), ox),
                        _mm512_sub_pd(_mm512_sub_pd(yi, by), oy),
                        _mm512_sub_pd(_mm512_sub_pd(zi, bz), oz),
                    )
                } else {
                    // image_displacement: (x_i + sign x_j) - offset
                    (
                        _mm512_sub_pd(_mm512_add_pd(xi, _mm512_mul_pd(gx, bx)), ox),
                        _mm512_sub_pd(_mm512_add_pd(yi, _mm512_mul_pd(gy, by)), oy),
                        _mm512_sub_pd(_mm512_add_pd(zi, _mm512_mul_pd(gz, bz)), oz),
                    )
                };
                // (dx dx + dy dy) + dz dz, as the scalar expression associates
                let r2 =
                    _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
                // `r2 < support2` is false for NaN: ordered compare
                let mut keep = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(m, r2, s2);
                if X {
                    // `(b != a) | (r2 != 0.0)`; `!=` is true for NaN: unordered compare
                    keep &= _mm256_cmpneq_epi32_mask(idx, _mm256_set1_epi32(a as i32))
                        | _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(r2, zero);
                }
                let at = slot * w + *n;
                // SAFETY: `*n` is at most the candidates seen before this vector, and the
                // stride holds every candidate plus SPARE (asserted above)
                unsafe {
                    _mm256_storeu_si256(ob.add(at) as *mut __m256i, _mm256_maskz_compress_epi32(keep, idx));
                    _mm512_storeu_pd(or2.add(at), _mm512_maskz_compress_pd(keep, r2));
                    if D {
                        _mm512_storeu_pd(odx.add(at), _mm512_maskz_compress_pd(keep, dx));
                        _mm512_storeu_pd(ody.add(at), _mm512_maskz_compress_pd(keep, dy));
                        _mm512_storeu_pd(odz.add(at), _mm512_maskz_compress_pd(keep, dz));
                    }
                }
                *n += keep.count_ones() as usize;
            }
            k += SPARE;
        }
    }
}

/// For each 4-bit keep mask: the 32-bit lane permutation that moves the kept 64-bit lanes
/// (each two 32-bit lanes) to the front in order ([`build_block_avx2`]'s distances and
/// displacements); the lanes after them are don't-cares (lane 0).
const KEEP64: [[i32; 8]; 16] = keep_permutations::<2>();
/// The same for 32-bit lanes (the indices, in the low four lanes).
const KEEP32: [[i32; 8]; 16] = keep_permutations::<1>();

const fn keep_permutations<const W: usize>() -> [[i32; 8]; 16] {
    let mut t = [[0i32; 8]; 16];
    let mut m = 0;
    while m < 16 {
        let mut at = 0;
        let mut lane = 0;
        while lane < 4 {
            if m & (1 << lane) != 0 {
                let mut k = 0;
                while k < W {
                    t[m][at * W + k] = (lane * W + k) as i32;
                    k += 1;
                }
                at += 1;
            }
            lane += 1;
        }
        m += 1;
    }
    t
}

/// The lists of [`build_block`] four candidates at a time with AVX2, each vector of candidates
/// loaded once for all the slab's particles: the same displacement and distance arithmetic
/// lane by lane as [`build_list`] (no fused multiply-adds), the same test, and the kept
/// candidates moved to the front in candidate order by the permutation of their mask
/// ([`KEEP64`], [`KEEP32`]), so every list is the one [`build_list`] returns, bit for bit.
/// Whole vectors are stored (the stride has [`SPARE`] to spare).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,popcnt")]
unsafe fn build_block_avx2<const D: bool, const X: bool>(
    s: &ParticleView,
    a0: usize,
    a1: usize,
    visits: &[CellVisit],
    support2: f64,
    out: &mut Lists,
) {
    use std::arch::x86_64::*;
    const V: usize = 4;
    let w = out.stride;
    let count = a1 - a0;
    assert!(w >= candidates(visits) && out.n.len() == count && out.b.len() >= w * count && out.r2.len() >= w * count);
    assert!(!D || out.d.iter().all(|d| d.len() >= w * count));
    assert!(visits.iter().all(|v| v.range.0 <= v.range.1 && v.range.1 as usize <= s.x.len()));
    assert!(s.y.len() == s.x.len() && s.z.len() == s.x.len() && a1 <= s.x.len() && s.x.len() < i32::MAX as usize);
    let s2 = _mm256_set1_pd(support2);
    let zero = _mm256_setzero_pd();
    let iota = _mm_setr_epi32(0, 1, 2, 3);
    let lanes = _mm256_setr_epi64x(0, 1, 2, 3);
    let (px, py, pz) = (s.x.as_ptr(), s.y.as_ptr(), s.z.as_ptr());
    let (ob, or2) = (out.b.as_mut_ptr(), out.r2.as_mut_ptr());
    let [odx, ody, odz] = &mut out.d;
    let (odx, ody, odz) = (odx.as_mut_ptr(), ody.as_mut_ptr(), odz.as_mut_ptr());
    let fill = &mut out.n;
    // the kept lanes of `v` moved to the front by permutation `p` (a macro: a closure would
    // not carry the function's target features)
    macro_rules! front {
        ($v:expr, $p:expr) => {
            _mm256_castsi256_pd(_mm256_permutevar8x32_epi32(_mm256_castpd_si256($v), $p))
        };
    }
    for v in visits {
        let (r0, r1) = (v.range.0 as usize, v.range.1 as usize);
        let periodic = v.sign == [-1.0; 3];
        let home = periodic && v.offset == [0.0; 3];
        let (ox, oy, oz) = (_mm256_set1_pd(v.offset[0]), _mm256_set1_pd(v.offset[1]), _mm256_set1_pd(v.offset[2]));
        let (gx, gy, gz) = (_mm256_set1_pd(v.sign[0]), _mm256_set1_pd(v.sign[1]), _mm256_set1_pd(v.sign[2]));
        let mut k = r0;
        while k < r1 {
            let left = (r1 - k).min(V);
            // lanes below `left`, as a load mask and as keep bits
            let live = _mm256_cmpgt_epi64(_mm256_set1_epi64x(left as i64), lanes);
            let live_bits = (1i32 << left) - 1;
            // SAFETY: the masked lanes are not read; the others are below `r1 <= len`
            let (bx, by, bz) = unsafe {
                (
                    _mm256_maskload_pd(px.add(k), live),
                    _mm256_maskload_pd(py.add(k), live),
                    _mm256_maskload_pd(pz.add(k), live),
                )
            };
            let idx = _mm_add_epi32(_mm_set1_epi32(k as i32), iota);
            for (slot, n) in fill.iter_mut().enumerate() {
                let a = a0 + slot;
                let (xi, yi, zi) = (_mm256_set1_pd(s.x[a]), _mm256_set1_pd(s.y[a]), _mm256_set1_pd(s.z[a]));
                let (dx, dy, dz) = if home {
                    (_mm256_sub_pd(xi, bx), _mm256_sub_pd(yi, by), _mm256_sub_pd(zi, bz))
                } else if periodic {
                    (
                        _mm256_sub_pd(_mm256_sub_pd(xi, bx), ox),
                        _mm256_sub_pd(_mm256_sub_pd(yi, by), oy),
                        _mm256_sub_pd(_mm256_sub_pd(zi, bz), oz),
                    )
                } else {
                    // image_displacement: (x_i + sign x_j) - offset
                    (
                        _mm256_sub_pd(_mm256_add_pd(xi, _mm256_mul_pd(gx, bx)), ox),
                        _mm256_sub_pd(_mm256_add_pd(yi, _mm256_mul_pd(gy, by)), oy),
                        _mm256_sub_pd(_mm256_add_pd(zi, _mm256_mul_pd(gz, bz)), oz),
                    )
                };
                // (dx dx + dy dy) + dz dz, as the scalar expression associates
                let r2 =
                    _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
                // `r2 < support2` is false for NaN: ordered compare
                let mut keep = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(r2, s2)) & live_bits;
                if X {
                    // drop `b == a` at `r2 == 0` (ordered: a NaN distance is not zero)
                    let is_a = _mm_movemask_ps(_mm_castsi128_ps(_mm_cmpeq_epi32(idx, _mm_set1_epi32(a as i32))));
                    let at0 = _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_EQ_OQ>(r2, zero));
                    keep &= !(is_a & at0);
                }
                let (p64, p32) = (KEEP64[keep as usize], KEEP32[keep as usize]);
                // SAFETY: the tables are 8 lanes of i32
                let (p64, p32) = unsafe {
                    (
                        _mm256_loadu_si256(p64.as_ptr() as *const __m256i),
                        _mm256_loadu_si256(p32.as_ptr() as *const __m256i),
                    )
                };
                let at = slot * w + *n;
                // SAFETY: `*n` is at most the candidates seen before this vector, and the
                // stride holds every candidate plus SPARE >= 4 (asserted above)
                unsafe {
                    let ib = _mm256_permutevar8x32_epi32(_mm256_castsi128_si256(idx), p32);
                    _mm_storeu_si128(ob.add(at) as *mut __m128i, _mm256_castsi256_si128(ib));
                    _mm256_storeu_pd(or2.add(at), front!(r2, p64));
                    if D {
                        _mm256_storeu_pd(odx.add(at), front!(dx, p64));
                        _mm256_storeu_pd(ody.add(at), front!(dy, p64));
                        _mm256_storeu_pd(odz.add(at), front!(dz, p64));
                    }
                }
                *n += keep.count_ones() as usize;
            }
            k += V;
        }
    }
}
