//! The case's reference where the figures draw it, evaluated by the study at each output time
//! beside what it measures there, so that the report draws what the study recorded and
//! evaluates nothing itself.
//!
//! - A planar case: T along the line `y = L_y / 2`, `z = 0`, at `LINE_POINTS + 1` equally
//!   spaced `x` from 0 to `L_x` (the reference line of the profile figures).
//! - A three-dimensional case shown on its mid-plane: T at the cell centres of the plane
//!   `y = L_y / 2`, `[nx, nz]` (the reference panel of the mid-plane maps).
//!
//! A value that is not finite ends the run, naming the point, as a non-finite reference at a
//! sample does.

use crate::cases::Reference;
use anyhow::{bail, Result};
use ndarray::Array2;
use schemes::mesh::Mesh;

/// Intervals of the reference line (its points are one more).
pub const LINE_POINTS: usize = 1500;

/// The reference at one output time, as the figures draw it.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum ReferenceView {
    /// (x [m], T [K]) along `y = L_y / 2`, `z = 0`.
    Line(Vec<(f64, f64)>),
    /// T [K] at the cell centres of the plane `y = L_y / 2`, `[nx, nz]`.
    MidPlane(Array2<f64>),
}

/// The reference of a case on `mesh` at time `t` [s]: on the mid-plane where `mid_plane`, else
/// along the line.
pub fn at(reference: &dyn Reference, mesh: &Mesh, mid_plane: bool, t: f64) -> Result<ReferenceView> {
    let y = 0.5 * mesh.len[1];
    let value = |p: [f64; 3]| -> Result<f64> {
        let v = reference.exact(p, t)?;
        if !v.is_finite() {
            bail!(
                "the reference is {v} at ({:.4}, {:.4}, {:.4}) m, t = {t:.6e} s, where the figures draw it",
                p[0],
                p[1],
                p[2]
            );
        }
        Ok(v)
    };
    if mid_plane {
        let mut values = Vec::with_capacity(mesh.n[0] * mesh.n[2]);
        for i in 0..mesh.n[0] {
            for k in 0..mesh.n[2] {
                let c = mesh.cell_centre(i, 0, k);
                values.push(value([c[0], y, c[2]])?);
            }
        }
        Ok(ReferenceView::MidPlane(Array2::from_shape_vec((mesh.n[0], mesh.n[2]), values)?))
    } else {
        let line = (0..=LINE_POINTS)
            .map(|k| {
                let x = mesh.len[0] * k as f64 / LINE_POINTS as f64;
                Ok((x, value([x, y, 0.0])?))
            })
            .collect::<Result<_>>()?;
        Ok(ReferenceView::Line(line))
    }
}

impl ReferenceView {
    /// The line, or an error naming what the figure asked for.
    pub fn line(&self) -> Result<&[(f64, f64)]> {
        match self {
            ReferenceView::Line(l) => Ok(l),
            ReferenceView::MidPlane(_) => bail!("the reference was recorded on the mid-plane, not along a line"),
        }
    }
    /// The mid-plane map, or an error naming what the figure asked for.
    pub fn mid_plane(&self) -> Result<&Array2<f64>> {
        match self {
            ReferenceView::MidPlane(m) => Ok(m),
            ReferenceView::Line(_) => bail!("the reference was recorded along a line, not on the mid-plane"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use schemes::mesh::Boundary;

    /// T = 300 + 100 x / m + 10 z / m + t / s, NaN where x > `nan_beyond` [m].
    struct Ramp {
        nan_beyond: f64,
    }

    impl Reference for Ramp {
        fn exact(&self, p: [f64; 3], t: f64) -> Result<f64> {
            Ok(if p[0] > self.nan_beyond { f64::NAN } else { 300.0 + 100.0 * p[0] + 10.0 * p[2] + t })
        }
    }

    fn mesh() -> Mesh {
        Mesh::new([4, 2, 3], [2.0, 1.0, 3.0], [Boundary::Wall; 3]).unwrap()
    }

    /// The line spans 0 to L_x in `LINE_POINTS` intervals at y = L_y / 2, z = 0; the plane holds
    /// the cell centres' values, `[nx, nz]`; each asked of the other kind is refused.
    #[test]
    fn the_line_and_the_plane_are_where_the_figures_draw_them() {
        let r = Ramp { nan_beyond: f64::INFINITY };
        let line = at(&r, &mesh(), false, 0.5).unwrap();
        let l = line.line().unwrap();
        assert_eq!(l.len(), LINE_POINTS + 1);
        assert_eq!(l[0], (0.0, 300.5));
        assert_eq!(l[LINE_POINTS], (2.0, 500.5));
        assert!((l[LINE_POINTS / 4].0 - 0.5).abs() < 1e-15 && (l[LINE_POINTS / 4].1 - 350.5).abs() < 1e-12);
        assert!(line.mid_plane().is_err());
        let plane = at(&r, &mesh(), true, 1.0).unwrap();
        let m = plane.mid_plane().unwrap();
        assert_eq!(m.dim(), (4, 3));
        // the cell (i = 1, k = 2): centre x = 0.75 m, z = 2.5 m
        assert!((m[[1, 2]] - (300.0 + 75.0 + 25.0 + 1.0)).abs() < 1e-12, "{}", m[[1, 2]]);
        assert!(plane.line().is_err());
    }

    /// A reference that is NaN where a figure draws it ends the run naming the point and time.
    #[test]
    fn a_nan_where_the_figures_draw_is_an_error_naming_the_point() {
        let r = Ramp { nan_beyond: 1.5 };
        let e = at(&r, &mesh(), false, 0.25).unwrap_err().to_string();
        assert!(e.contains("NaN") && e.contains("t = 2.500000e-1 s"), "{e}");
        let e = at(&r, &mesh(), true, 0.25).unwrap_err().to_string();
        assert!(e.contains("(1.7500, 0.5000, 0.5000) m"), "{e}");
    }
}
