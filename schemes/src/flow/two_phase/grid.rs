//! The uniform MAC grid of the two-phase solver: cubic cells, 2D or 3D, a boundary kind per axis.
//!
//! # Layout
//!
//! Cells `(i, j, k)`, `i < n[0]`, `j < n[1]`, `k < n[2]`, of edge `h` [m]; cell `(i, j, k)`
//! spans `[i h, (i + 1) h] x [j h, (j + 1) h] x [k h, (k + 1) h]`. Every array, cell-centred or
//! on faces, has one value per cell at the flat index `i + n[0] (j + n[1] k)`:
//!
//! - a cell-centred field (volume fraction, pressure) holds the value at the cell centre;
//! - the face field of axis `a` holds the normal velocity on the **low** face of the cell along
//!   `a` (for `u`, the face at `x = i h`).
//!
//! On a periodic axis the low face of cell 0 is also the high face of the last cell. On a wall
//! axis the normal velocity on both walls is zero: the low face of cell 0 is stored and kept
//! at zero, the high wall face is not stored (it is zero by definition).
//!
//! A 2D grid has `n[2] = 1`, a periodic z axis, and no motion in z: the z face field stays
//! zero and every operator skips axis 2 ([`Grid::dims`] is 2).

use crate::SchemeError;

/// What bounds an axis at both of its ends.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Boundary {
    /// The two ends are identified.
    Periodic,
    /// Walls with zero normal velocity and zero shear stress.
    FreeSlip,
    /// Walls with zero velocity.
    NoSlip,
}

impl Boundary {
    /// Whether the axis has walls.
    pub fn is_wall(self) -> bool {
        self != Boundary::Periodic
    }
}

/// A uniform grid of cubic cells.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Grid {
    /// Cells per axis.
    pub n: [usize; 3],
    /// Cell edge [m].
    pub h: f64,
    /// Boundary kind per axis.
    pub bc: [Boundary; 3],
}

impl Grid {
    /// A grid of `n` cells of edge `h` [m]. Refuses empty axes, a non-positive or non-finite
    /// `h`, and a 2D grid (`n[2] = 1`) whose z axis is not periodic.
    pub fn new(n: [usize; 3], h: f64, bc: [Boundary; 3]) -> Result<Self, SchemeError> {
        if n.contains(&0) {
            return Err(SchemeError::Setup(format!("two-phase grid: every axis needs cells, got {n:?}")));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(SchemeError::Setup(format!("two-phase grid: cell size must be positive, got {h}")));
        }
        if n[2] == 1 && bc[2] != Boundary::Periodic {
            return Err(SchemeError::Setup("two-phase grid: a 2D grid (one z cell) must be periodic in z".into()));
        }
        for a in 0..2 {
            if n[a] < 2 {
                return Err(SchemeError::Setup(format!(
                    "two-phase grid: axis {a} needs at least 2 cells, got {}",
                    n[a]
                )));
            }
        }
        Ok(Grid { n, h, bc })
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Whether the grid has no cells (never, by construction).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// 2 for a 2D grid (`n[2] = 1`), 3 otherwise: the axes `0..dims()` carry motion.
    pub fn dims(&self) -> usize {
        if self.n[2] == 1 {
            2
        } else {
            3
        }
    }

    /// Flat index of cell `(i, j, k)`.
    #[inline]
    pub fn idx(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.n[0] * (j + self.n[1] * k)
    }

    /// Flat index of cell `c = [i, j, k]`.
    #[inline]
    pub fn idx_of(&self, c: [usize; 3]) -> usize {
        self.idx(c[0], c[1], c[2])
    }

    /// Cell indices of a flat index.
    #[inline]
    pub fn cell(&self, c: usize) -> [usize; 3] {
        let i = c % self.n[0];
        let r = c / self.n[0];
        [i, r % self.n[1], r / self.n[1]]
    }

    /// Flat stride of axis `a`.
    #[inline]
    pub fn stride(&self, a: usize) -> usize {
        match a {
            0 => 1,
            1 => self.n[0],
            _ => self.n[0] * self.n[1],
        }
    }

    /// The cell `d` cells away from `c` along axis `a`: wrapped on a periodic axis, `None`
    /// beyond a wall.
    #[inline]
    pub fn offset(&self, c: [usize; 3], a: usize, d: isize) -> Option<[usize; 3]> {
        let m = self.n[a] as isize;
        let x = c[a] as isize + d;
        let mut out = c;
        if (0..m).contains(&x) {
            out[a] = x as usize;
        } else if self.bc[a] == Boundary::Periodic {
            out[a] = x.rem_euclid(m) as usize;
        } else {
            return None;
        }
        Some(out)
    }

    /// The flat index `d` cells away from flat cell `c` along axis `a`, as [`Grid::offset`].
    #[inline]
    pub fn neighbour(&self, c: usize, a: usize, d: isize) -> Option<usize> {
        self.offset(self.cell(c), a, d).map(|[i, j, k]| self.idx(i, j, k))
    }

    /// The cell `d` cells away along axis `a`, clamped at a wall (the mirror of the zero-gradient
    /// extension used for volume fractions and curvature stencils).
    #[inline]
    pub fn clamped(&self, c: [usize; 3], a: usize, d: isize) -> [usize; 3] {
        let m = self.n[a] as isize;
        let x = c[a] as isize + d;
        let mut out = c;
        out[a] = if self.bc[a] == Boundary::Periodic { x.rem_euclid(m) } else { x.clamp(0, m - 1) } as usize;
        out
    }

    /// The 3x3x3 block of the cell field `f` around cell `d`: `b[i][j][k]` is the cell at offset
    /// `(i - 1, j - 1, k - 1)`, each axis wrapped or clamped at a wall as [`Self::clamped`].
    pub fn block(&self, f: &[f64], d: [usize; 3]) -> [[[f64; 3]; 3]; 3] {
        let near: [[usize; 3]; 3] = [0, 1, 2].map(|a| [-1, 0, 1].map(|o| self.clamped(d, a, o)[a]));
        let mut b = [[[0.0; 3]; 3]; 3];
        for (i, plane) in b.iter_mut().enumerate() {
            for (j, row) in plane.iter_mut().enumerate() {
                for (k, x) in row.iter_mut().enumerate() {
                    *x = f[self.idx(near[0][i], near[1][j], near[2][k])];
                }
            }
        }
        b
    }

    /// Whether the low face of cell `c` along axis `a` is a wall face (normal velocity zero).
    #[inline]
    pub fn is_wall_face(&self, c: [usize; 3], a: usize) -> bool {
        self.bc[a].is_wall() && c[a] == 0
    }

    /// Centre of cell `c` [m].
    pub fn centre(&self, c: [usize; 3]) -> [f64; 3] {
        c.map(|x| (x as f64 + 0.5) * self.h)
    }

    /// Domain extent [m].
    pub fn extent(&self) -> [f64; 3] {
        self.n.map(|m| m as f64 * self.h)
    }

    /// Cell volume [m^3] (2D: area times one metre, `h^2`).
    pub fn cell_volume(&self) -> f64 {
        if self.dims() == 2 {
            self.h * self.h
        } else {
            self.h * self.h * self.h
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_round_trip_and_neighbours_wrap_or_stop() {
        let g = Grid::new([4, 3, 5], 0.1, [Boundary::Periodic, Boundary::NoSlip, Boundary::FreeSlip]).unwrap();
        for c in 0..g.len() {
            let [i, j, k] = g.cell(c);
            assert_eq!(g.idx(i, j, k), c);
        }
        assert_eq!(g.offset([0, 0, 0], 0, -1), Some([3, 0, 0]));
        assert_eq!(g.offset([0, 0, 0], 1, -1), None);
        assert_eq!(g.offset([0, 2, 0], 1, 1), None);
        assert_eq!(g.offset([0, 2, 4], 2, 1), None);
        assert_eq!(g.clamped([0, 0, 0], 1, -2), [0, 0, 0]);
        assert_eq!(g.clamped([0, 0, 0], 0, -2), [2, 0, 0]);
        assert_eq!(g.neighbour(g.idx(1, 1, 1), 2, 1), Some(g.idx(1, 1, 2)));
        assert!(g.is_wall_face([1, 0, 2], 1));
        assert!(!g.is_wall_face([0, 1, 2], 0));
    }

    #[test]
    fn bad_grids_are_refused() {
        assert!(Grid::new([4, 4, 1], 0.1, [Boundary::Periodic, Boundary::Periodic, Boundary::NoSlip]).is_err());
        assert!(Grid::new([4, 0, 1], 0.1, [Boundary::Periodic; 3]).is_err());
        assert!(Grid::new([4, 4, 1], f64::NAN, [Boundary::Periodic; 3]).is_err());
        assert!(Grid::new([4, 4, 1], 0.1, [Boundary::Periodic; 3]).unwrap().dims() == 2);
    }
}
