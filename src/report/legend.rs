//! Where a chart's legend goes: the first of nine places (the corners first, the one a figure
//! prefers before the others, then the edges' middles and the centre) whose box covers no drawn
//! data, neither a line segment nor a marker. Where every place covers some, the chart is
//! built again with more room above the data ([`HEADROOM`]), which frees the upper places;
//! only if none is free even then does the legend take the place that covers the fewest pieces.
//!
//! The box is measured as plotters lays it out (`SeriesLabelStyle::draw`): the labels'
//! multi-line text in the legend font, plus the sample area and a margin on each side, 5 pixels
//! inside the plotting area's edge.

use plotters::coord::ranged1d::Ranged;
use plotters::prelude::*;

/// Width of the legend's line sample [pixels] (`legend_area_size`).
pub const SAMPLE: u32 = 48;
/// Font size of the legend's labels [pixels].
pub const FONT_SIZE: u32 = 18;
/// Margin inside the legend box, plotters' default [pixels].
const MARGIN: i32 = 10;
/// Extra room above the data, as fractions of the data's span, tried in turn.
pub const HEADROOM: [f64; 4] = [0.0, 0.3, 0.7, 1.4];

/// The places tried, `preferred` first.
fn places(preferred: &SeriesLabelPosition) -> Vec<SeriesLabelPosition> {
    use SeriesLabelPosition::*;
    let mut all = vec![UpperRight, UpperLeft, LowerRight, LowerLeft, MiddleRight, MiddleLeft, UpperMiddle, LowerMiddle];
    if let Some(k) = all.iter().position(|p| same(p, preferred)) {
        let p = all.remove(k);
        all.insert(0, p);
    }
    all
}

fn same(a: &SeriesLabelPosition, b: &SeriesLabelPosition) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

/// The legend box at `at` in a plotting area of `area` pixels: (x0, y0, x1, y1), relative to
/// the area's top left corner (as `SeriesLabelPosition::layout_label_area` places it).
fn boxed(at: &SeriesLabelPosition, (w, h): (i32, i32), area: (u32, u32)) -> (i32, i32, i32, i32) {
    use SeriesLabelPosition::*;
    let (aw, ah) = (area.0 as i32, area.1 as i32);
    let x = match at {
        UpperLeft | MiddleLeft | LowerLeft => 5,
        UpperMiddle | MiddleMiddle | LowerMiddle => (aw - w) / 2,
        UpperRight | MiddleRight | LowerRight => aw - w - 5,
        Coordinate(x, _) => *x,
    };
    let y = match at {
        UpperLeft | UpperMiddle | UpperRight => 5,
        MiddleLeft | MiddleMiddle | MiddleRight => (ah - h) / 2,
        LowerLeft | LowerMiddle | LowerRight => ah - h - 5,
        Coordinate(_, y) => *y,
    };
    (x, y, x + w, y + h)
}

/// The legend box's size for `labels` in the font family `font` [pixels]; None if the font
/// cannot measure them.
fn size(labels: &[String], font: &str) -> Option<(i32, i32)> {
    let font: TextStyle = (font, FONT_SIZE).into_font().into();
    let mut text = MultiLineText::<_, &str>::new((0, 0), &font);
    for l in labels {
        text.push_line(l.as_str());
    }
    let (w, h) = text.estimate_dimension().ok()?;
    Some((w + SAMPLE as i32 + 2 * MARGIN, h + 2 * MARGIN))
}

/// Whether the segment `a`–`b` [pixels] comes within `r` pixels of the box `(x0, y0, x1, y1)`
/// (the box grown by `r`, then clipped against: Liang–Barsky).
pub fn segment_hits(a: (f64, f64), b: (f64, f64), (x0, y0, x1, y1): (f64, f64, f64, f64), r: f64) -> bool {
    let (x0, y0, x1, y1) = (x0 - r, y0 - r, x1 + r, y1 + r);
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// What a chart draws, for the legend to keep clear of: points [data units], joined by a line
/// (between finite neighbours) or not, with a marker of `marker` pixels' radius at each (0:
/// none; a series of one point counts as a marker of at least 8 pixels).
pub struct Drawn<'a> {
    pub pts: &'a [(f64, f64)],
    pub line: bool,
    pub marker: f64,
}

/// How many drawn pieces of `series` (segments and markers) the box `b` covers, in pixels of
/// `ch`'s plotting area.
fn covered<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    ch: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    series: &[Drawn],
    b: (f64, f64, f64, f64),
) -> usize {
    let base = ch.plotting_area().get_base_pixel();
    let px = |p: &(f64, f64)| {
        let c = ch.backend_coord(p);
        ((c.0 - base.0) as f64, (c.1 - base.1) as f64)
    };
    let finite = |p: &&(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let mut n = 0;
    for s in series {
        if s.line {
            for w in s.pts.windows(2) {
                if finite(&&w[0]) && finite(&&w[1]) && segment_hits(px(&w[0]), px(&w[1]), b, 2.0) {
                    n += 1;
                }
            }
        }
        let r = if s.pts.iter().filter(finite).count() == 1 { s.marker.max(8.0) } else { s.marker };
        if r > 0.0 {
            n += s.pts.iter().filter(finite).filter(|p| segment_hits(px(p), px(p), b, r)).count();
        }
    }
    n
}

/// The place for a legend of `labels` (in the font family `font`) over `series` on `ch`: the first of [`places`] that
/// covers nothing, and how much it covers (0), or, when every place covers something, the
/// least covering one and its count.
pub fn place<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    ch: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    (labels, font): (&[String], &str),
    series: &[Drawn],
    preferred: &SeriesLabelPosition,
) -> (SeriesLabelPosition, usize) {
    let Some(dim) = size(labels, font) else {
        return (preferred.clone(), 0);
    };
    let area = ch.plotting_area().dim_in_pixel();
    let mut best: Option<(SeriesLabelPosition, usize)> = None;
    for at in places(preferred) {
        let (x0, y0, x1, y1) = boxed(&at, dim, area);
        let n = covered(ch, series, (x0 as f64, y0 as f64, x1 as f64, y1 as f64));
        if n == 0 {
            return (at, 0);
        }
        if best.as_ref().is_none_or(|b| n < b.1) {
            best = Some((at, n));
        }
    }
    best.unwrap_or((preferred.clone(), 0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A segment across the box, one ending inside it, one passing within the margin, hit it;
    /// one beside it and one whose line (but not the segment) crosses it do not.
    #[test]
    fn segments_hit_the_box_they_cross() {
        let b = (10.0, 10.0, 20.0, 20.0);
        assert!(segment_hits((0.0, 15.0), (30.0, 15.0), b, 0.0));
        assert!(segment_hits((15.0, 15.0), (40.0, 40.0), b, 0.0));
        assert!(segment_hits((0.0, 21.5), (30.0, 21.5), b, 2.0));
        assert!(!segment_hits((0.0, 25.0), (30.0, 25.0), b, 2.0));
        assert!(!segment_hits((0.0, 15.0), (5.0, 15.0), b, 2.0));
        assert!(segment_hits((15.0, 15.0), (15.0, 15.0), b, 0.0));
    }
}
