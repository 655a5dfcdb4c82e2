//! BQUICK: QUICK faces bounded by switching faces to upwind (Herrmann, Blanquart & Raman
//! 2006, AIAA J. 44(12) 2879–2886).
//!
//! In every stage: compute the stage with QUICK faces; flag every cell whose stage value (the
//! value the next stage and the step go on with) lies outside
//! `problem.bounds = [T_min, T_max]`, beyond a round-off allowance of
//! `4 eps max(|T_min|, |T_max|, T_max - T_min)`; switch all faces of the flagged cells to
//! upwind, whatever the flow direction; recompute the stage; repeat until no cell is flagged.
//! A cell whose faces are all upwind has a bounded stage value (the convex combination of
//! [`super::stable_step`]), so each pass either switches a new face or ends: the loop ends
//! after at most as many passes as there are faces. Only the cells beside newly switched faces
//! change, so a repeat pass re-evaluates just those, computing the six face fluxes of each
//! again with the arithmetic of the sweep (upwind on the switched faces): the same bits as
//! recomputing everything, and no flux array is kept. Every stage starts from QUICK on all
//! faces. [`FiniteVolume::switched_last_step`] reports the switching of the last step. The
//! initial field must lie inside the bounds.

use super::quick::Quick;
use super::upwind::Upwind;
use super::{FiniteVolume, Recon, Rk};

impl FiniteVolume {
    /// Per axis, for cell `c`: its position along the axis, the first face and the face stride
    /// of its line, the first cell and the cell stride of its line.
    fn lines_of(&self, c: usize) -> [(usize, usize, usize, usize, usize); 3] {
        let [_, ny, nz] = self.mesh.n;
        let p = ny * nz;
        let (i, rem) = (c / p, c % p);
        let (j, k) = (rem / nz, rem % nz);
        let (zb, zs) = if self.axes[2].transposed { (i * (nz + 1) * ny + j, ny) } else { ((i * ny + j) * (nz + 1), 1) };
        [(i, rem, p, rem, p), (j, i * (ny + 1) * nz + k, nz, i * p + k, nz), (k, zb, zs, (i * ny + j) * nz, 1)]
    }

    /// Switch all faces of `cells` to upwind; the cells beside the newly switched faces go to
    /// `touched` (each once, marked in `self.seen`). Returns (faces newly switched, cells with
    /// a newly switched face, cells that had none left to switch).
    fn switch_cells(&mut self, cells: &[usize], touched: &mut Vec<usize>) -> (u64, u64, u64) {
        let (mut faces, mut switched_cells, mut stuck) = (0u64, 0u64, 0u64);
        for &c in cells {
            let mut any = false;
            for (a, (s, fb, fs, cb, cs)) in self.lines_of(c).into_iter().enumerate() {
                let ax = &self.axes[a];
                if !ax.active {
                    continue;
                }
                for f in [s, s + 1] {
                    // on a periodic axis faces 0 and n are one face
                    let twins: &[usize] = if ax.periodic && (f == 0 || f == ax.n) { &[0, ax.n] } else { &[f] };
                    let mut new = false;
                    for &ff in twins {
                        let Some(st) = ax.stencil[ff] else { continue };
                        let face = fb + ff * fs;
                        if self.upwind[a][face] {
                            continue;
                        }
                        self.upwind[a][face] = true;
                        self.switched.push((a, face));
                        for x in [cb + st[1] * cs, cb + st[2] * cs] {
                            if !self.seen[x] {
                                self.seen[x] = true;
                                touched.push(x);
                            }
                        }
                        new = true;
                    }
                    if new {
                        faces += 1;
                        any = true;
                    }
                }
            }
            if any {
                switched_cells += 1;
            } else {
                stuck += 1;
            }
        }
        (faces, switched_cells, stuck)
    }

    /// BQUICK's flux through face `f` of axis `a` on the line with first face `fb`, face stride
    /// `fs`, first cell `cb` and cell stride `cs` (see [`Self::lines_of`]): upwind where
    /// switched, QUICK elsewhere, with the arithmetic of [`face_run`].
    #[allow(clippy::too_many_arguments)]
    fn switched_flux(&self, a: usize, f: usize, fb: usize, fs: usize, cb: usize, cs: usize, ts: &[f64]) -> f64 {
        let Some(st) = self.axes[a].stencil[f] else { return 0.0 };
        let face = fb + f * fs;
        let [c0, c1, c2, c3] = st.map(|s| cb + s * cs);
        let q = |c: usize| self.rc[c] * ts[c];
        let u = self.ua[a][face];
        let qf = if self.upwind[a][face] {
            Upwind::face(q(c0), q(c1), q(c2), q(c3), u)
        } else {
            Quick::face(q(c0), q(c1), q(c2), q(c3), u)
        };
        u * qf - self.g[a][face] * (ts[c2] - ts[c1])
    }

    /// BQUICK's stage value of cell `c` with the faces switched so far: the arithmetic of
    /// [`Self::planes`], operation for operation, so either gives the same bits.
    fn cell_value(&self, c: usize, t0: &[f64], ts: &[f64], rk: Rk) -> f64 {
        let [x, y, z] = self.lines_of(c);
        let pair = |a: usize, (s, fb, fs, cb, cs): (usize, usize, usize, usize, usize)| {
            (self.switched_flux(a, s, fb, fs, cb, cs, ts), self.switched_flux(a, s + 1, fb, fs, cb, cs, ts))
        };
        let ((x0, x1), (y0, y1)) = (pair(0, x), pair(1, y));
        let mut r = (x0 - x1) + (y0 - y1);
        if self.axes[2].active {
            let (z0, z1) = pair(2, z);
            r += z0 - z1;
        }
        rk.alpha * t0[c] + rk.beta * (ts[c] + rk.dt * r * self.inv_cap[c])
    }

    /// BQUICK's switch after a stage swept with QUICK faces that left cells outside the
    /// bounds (module doc): switch the faces of the flagged cells to upwind and re-evaluate the
    /// cells beside them, until none is flagged or none can change; every face is QUICK again
    /// at the end.
    pub(super) fn switch_faces(&mut self, t0: &[f64], ts: &[f64], out: &mut [f64], rk: Rk) {
        // Only the cells beside a newly switched face change: re-evaluate those.
        let (lo, hi) = self.bounds;
        let mut cells: Vec<usize> = (0..out.len()).filter(|&c| out[c] < lo || out[c] > hi).collect();
        let mut touched = Vec::new();
        while !cells.is_empty() {
            touched.clear();
            let (faces, switched, stuck) = self.switch_cells(&cells, &mut touched);
            // a stuck cell has all faces upwind: nothing can change it any more
            self.switching.unresolved += stuck;
            if faces == 0 {
                break;
            }
            self.switching.faces += faces;
            self.switching.cells += switched;
            self.switching.passes += 1;
            self.switching.evaluated += touched.len() as u64;
            cells.clear();
            for &c in &touched {
                self.seen[c] = false;
                let v = self.cell_value(c, t0, ts, rk);
                out[c] = v;
                if v < lo || v > hi {
                    cells.push(c);
                }
            }
        }
        for (a, face) in self.switched.drain(..) {
            self.upwind[a][face] = false;
        }
    }
}
