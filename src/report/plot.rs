//! Figures, each written as PNG and SVG with an embedded font (no system font libraries):
//!
//! - `fig1_particles_<scheme>` (a particle scheme) or `fig1_cells_<scheme>` (a mesh scheme: its
//!   cell centres): samples coloured by T at the particle-figure times (paper Fig. 1);
//! - `fig2_profiles_<scheme>`: T(x) of the samples with the reference line (paper Fig. 2, 4);
//! - `fig3_linf_time_<scheme>`: L_inf against time for every resolution (paper Fig. 3);
//! - `fig4_convergence`: L_inf at the last output against dx, every scheme, with slope guides;
//! - `fig5_consistency`: the particles' consistency error against time (particle schemes);
//! - `fig6_profiles_schemes`, `fig7_linf_time_schemes`, `fig8_variance_schemes`: every scheme
//!   side by side at the figure resolution;
//! - `fig15_work_precision`: each scheme's error against the cost of its runs ([`cost_figure`]);
//! - for a case without a reference but with mesh fields (the mixing layer), instead of 1–4 and
//!   6–8: `fig9_field_<scheme>`, `fig10_field_compare`, `fig11_history`, `fig12_pdf` (see
//!   [`field_figures`]).

use super::legend;
use super::ticks::Axis;
use super::{write_atomic, StudyOutput};
use crate::metrics::Metric;
use crate::study::{OutputRow, Run};
use anyhow::{anyhow, Result};
use ndarray::Array2;
use plotters::coord::combinators::LogCoord;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use std::path::{Path, PathBuf};
use std::sync::Once;

const FONT: &str = "sans-serif";

fn register_font() -> Result<()> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| {
        if plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_err() {
            result = Err(anyhow!("the embedded DejaVu Sans font could not be loaded"));
        }
    });
    result
}

/// A figure that can draw itself on any backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static;
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing failed: {e:?}")
}

/// A coordinate (linear or log) whose ticks are those of an [`Axis`]: labelled ticks and bold
/// mesh lines at `ticks`, light mesh lines at `minor`. (plotters' own `WithKeyPoints` over an
/// f64 axis cannot take a label formatter.)
struct Ticked<R> {
    inner: R,
    ticks: Vec<f64>,
    minor: Vec<f64>,
}

impl<R: Ranged<ValueType = f64>> Ranged for Ticked<R> {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;
    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.inner.map(value, limit)
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }
    fn range(&self) -> std::ops::Range<f64> {
        self.inner.range()
    }
}

/// A linear coordinate with the ticks of `a`.
fn lin(a: &Axis) -> Ticked<RangedCoordf64> {
    Ticked { inner: (a.lo..a.hi).into(), ticks: a.ticks.clone(), minor: a.minor.clone() }
}

/// A log coordinate with the ticks of `a` and its minor ticks as light mesh lines.
fn log(a: &Axis) -> Ticked<LogCoord<f64>> {
    Ticked { inner: (a.lo..a.hi).log_scale().into(), ticks: a.ticks.clone(), minor: a.minor.clone() }
}

/// A chart with two linear axes.
type LinChart<'a, DB> = ChartContext<'a, DB, Cartesian2d<Ticked<RangedCoordf64>, Ticked<RangedCoordf64>>>;

/// Write `<stem>.png` and `<stem>.svg` into `dir`, atomically.
fn save(fig: &impl Figure, dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    let mut written = save_png(fig, dir, stem)?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, fig.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    let svg_path = dir.join(format!("{stem}.svg"));
    write_atomic(&svg_path, svg.as_bytes())?;
    written.push(svg_path);
    Ok(written)
}

fn pick<'a>(outputs: &'a [OutputRow], times: &[f64]) -> Vec<&'a OutputRow> {
    if times.is_empty() {
        return outputs.iter().collect();
    }
    times
        .iter()
        .map(|t| {
            outputs.iter().min_by(|a, b| (a.time - t).abs().partial_cmp(&(b.time - t).abs()).unwrap()).expect("outputs")
        })
        .collect()
}

fn grid(n: usize) -> (usize, usize) {
    match n {
        0 | 1 => (1, 1),
        2 => (1, 2),
        3 => (1, 3),
        4 => (2, 2),
        n => (n.div_ceil(3), 3),
    }
}

struct Particles<'a> {
    title: String,
    panels: Vec<&'a OutputRow>,
    extent: (f64, f64),
    t_range: (f64, f64),
    dx: f64,
}

impl Figure for Particles<'_> {
    fn size(&self) -> (u32, u32) {
        (1400, 900)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 30)).map_err(err)?;
        let (main, bar) = root.split_horizontally(1250);
        let (r, c) = grid(self.panels.len());
        let (lo, hi) = self.t_range;
        for (area, o) in main.split_evenly((r, c)).iter().zip(&self.panels) {
            let s = &o.snapshot;
            map_panel(area, &format!("t = {:.4} s (step {})", o.time, o.step), self.extent, "y [m]", |ch| {
                ch.draw_series((0..s.t.len()).filter(|&i| s.z[i] < self.dx).map(|i| {
                    let col = ViridisRGB::get_color_normalized(s.t[i], lo, hi);
                    Circle::new((s.x[i], s.y[i]), 3, col.filled())
                }))
                .map_err(err)?;
                Ok(())
            })?;
        }
        colour_bar(&bar, lo, hi, false)?;
        Ok(())
    }
}

/// An x-y panel of a map over `[0, extent.0] x [0, extent.1]` [m], axes drawn, `draw` drawing
/// on it ([`window_panel`]).
fn map_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    extent: (f64, f64),
    vertical: &str,
    draw: impl FnOnce(&mut LinChart<'_, DB>) -> Result<()>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    window_panel(area, caption, ((0.0, extent.0), (0.0, extent.1)), vertical, 6, draw)
}

/// An x-y panel over the window `((x0, x1), (y0, y1))` [m] with about `ticks` ticks per axis,
/// drawn to equal aspect (a metre is as long across as up).
fn window_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    caption: &str,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    vertical: &str,
    ticks: usize,
    draw: impl FnOnce(&mut LinChart<'_, DB>) -> Result<()>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (xa, ya) = (Axis::linear(x0, x1, ticks), Axis::linear(y0, y1, ticks));
    let area = area.titled(caption, (FONT, 22)).map_err(err)?;
    let build = |a: &DrawingArea<DB, Shift>| {
        ChartBuilder::on(a)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(lin(&xa), lin(&ya))
            .map_err(err)
    };
    let plot = build(&area)?.plotting_area().dim_in_pixel();
    let area = equal_aspect(&area, plot, (xa.hi - xa.lo, ya.hi - ya.lo));
    let mut ch = build(&area)?;
    ch.configure_mesh()
        .disable_mesh()
        .x_desc("x [m]")
        .y_desc(vertical)
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .x_label_formatter(&|v| xa.label(*v))
        .y_label_formatter(&|v| ya.label(*v))
        .draw()
        .map_err(err)?;
    draw(&mut ch)
}

/// The vertical T colour bar beside a map; below it, when `missing`, the grey of a cell that
/// holds no sample (a particle scheme leaves cells without a particle: nothing to average).
fn colour_bar<DB: DrawingBackend>(bar: &DrawingArea<DB, Shift>, lo: f64, hi: f64, missing: bool) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let (bar, foot) = bar.split_vertically(bar.dim_in_pixel().1.saturating_sub(55));
    if missing {
        let grey = t_colour(f64::NAN, (lo, hi));
        foot.draw(&Rectangle::new([(10, 0), (40, 22)], grey.filled())).map_err(err)?;
        foot.draw(&Text::new("no sample", (46, 3), (FONT, 16))).map_err(err)?;
        foot.draw(&Text::new("in the cell", (46, 22), (FONT, 16))).map_err(err)?;
    }
    let ya = Axis::linear(lo, hi, 8);
    let mut cb = ChartBuilder::on(&bar)
        .margin_top(60)
        .margin_bottom(5)
        .margin_right(10)
        .y_label_area_size(70)
        .caption("T [K]", (FONT, 20))
        .build_cartesian_2d(0.0..1.0, lin(&ya))
        .map_err(err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .label_style((FONT, 16))
        .y_label_formatter(&|v| ya.label(*v))
        .draw()
        .map_err(err)?;
    let n = 100;
    cb.draw_series((0..n).map(|k| {
        let a = lo + (hi - lo) * k as f64 / n as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / n as f64;
        Rectangle::new([(0.0, a), (1.0, b)], ViridisRGB::get_color_normalized(0.5 * (a + b), lo, hi).filled())
    }))
    .map_err(err)?;
    Ok(())
}

/// Temperature on the mesh, one panel per field (cells without a sample grey).
struct Fields<'a> {
    title: String,
    /// (caption, `[nx, ny]` field)
    panels: Vec<(String, &'a Array2<f64>)>,
    extent: (f64, f64),
    t_range: (f64, f64),
    /// What the vertical axis shows (`y [m]`, or `z [m]` for a mid-plane).
    vertical: &'static str,
    /// A contour drawn over every panel (segments separated by a non-finite point) [m].
    outline: Vec<(f64, f64)>,
}

impl Figure for Fields<'_> {
    fn size(&self) -> (u32, u32) {
        let (r, c) = grid(self.panels.len());
        (620 * c as u32 + 150, 620 * r as u32 + 60)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let missing = self.panels.iter().any(|(_, f)| f.iter().any(|t| !t.is_finite()));
        coloured_panels(root, &self.title, &self.panels, (self.t_range, missing), |area, (caption, field)| {
            map_panel(area, caption, self.extent, self.vertical, |ch| {
                let (nx, ny) = field.dim();
                let (dx, dy) = (self.extent.0 / nx as f64, self.extent.1 / ny as f64);
                ch.draw_series(field.indexed_iter().map(|((i, j), &t)| {
                    let (x, y) = (i as f64 * dx, j as f64 * dy);
                    Rectangle::new([(x, y), (x + dx, y + dy)], t_colour(t, self.t_range).filled())
                }))
                .map_err(err)?;
                for seg in self.outline.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                    if seg.len() > 1 {
                        ch.draw_series(std::iter::once(PathElement::new(seg.to_vec(), WHITE.stroke_width(2))))
                            .map_err(err)?;
                    }
                }
                Ok(())
            })
        })
    }
}

/// The colour range [K] of maps that show `values`: their least and greatest finite values,
/// each clipped into `bounds` (a scheme far outside the bounds would otherwise flatten every
/// other panel), widened to 1e-3 of the bounds' span about their middle where they are one
/// value. Values beyond the range take its end colours.
pub fn fitted_range(values: impl IntoIterator<Item = f64>, bounds: (f64, f64)) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .map(|v| v.clamp(bounds.0, bounds.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return bounds;
    }
    let floor = 1e-3 * (bounds.1 - bounds.0);
    if hi - lo >= floor {
        (lo, hi)
    } else {
        let mid = 0.5 * (lo + hi);
        (mid - 0.5 * floor, mid + 0.5 * floor)
    }
}

/// The colour of `T` [K] over `range` (viridis), grey where it is not a number.
fn t_colour(t: f64, (lo, hi): (f64, f64)) -> RGBColor {
    if t.is_finite() {
        ViridisRGB::get_color_normalized(t, lo, hi)
    } else {
        RGBColor(160, 160, 160)
    }
}

/// A titled grid of panels, one drawn by `draw` per item of `panels`, with the T colour bar
/// over `t_range` on the right (150 pixels), and the grey of a cell without a sample below it
/// when `missing`.
fn coloured_panels<DB: DrawingBackend, P>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[P],
    (t_range, missing): ((f64, f64), bool),
    draw: impl Fn(&DrawingArea<DB, Shift>, &P) -> Result<()>,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    let root = root.titled(title, (FONT, 28)).map_err(err)?;
    let (main, bar) = root.split_horizontally(root.dim_in_pixel().0 - 150);
    for (area, p) in main.split_evenly(grid(panels.len())).iter().zip(panels) {
        draw(area, p)?;
    }
    colour_bar(&bar, t_range.0, t_range.1, missing)
}

/// Linear-axis line panels sharing an x axis, each with its own series and legend.
/// A named curve: (legend, points).
pub type Series = (String, Vec<(f64, f64)>);

struct Panels {
    title: String,
    x_desc: String,
    /// (y label, series)
    panels: Vec<(String, Vec<Series>)>,
}

impl Figure for Panels {
    fn size(&self) -> (u32, u32) {
        let c = self.panels.len().clamp(1, 2);
        (760 * c as u32, 520 * self.panels.len().div_ceil(2).max(1) as u32 + 50)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 28)).map_err(err)?;
        let layout = (self.panels.len().div_ceil(2).max(1), self.panels.len().clamp(1, 2));
        for (area, (y_desc, series)) in root.split_evenly(layout).iter().zip(&self.panels) {
            if !series.iter().flat_map(|s| s.1.iter()).any(|p| p.0.is_finite() && p.1.is_finite()) {
                return Err(anyhow!("figure `{}`: panel `{y_desc}` has no finite point", self.title));
            }
            Lines::plain("", (&self.x_desc, y_desc), series.clone()).draw_on(area)?;
        }
        Ok(())
    }
}

/// (caption, output, reference line).
type ProfilePanel<'a> = (String, &'a OutputRow, Vec<(f64, f64)>);

struct Profiles<'a> {
    title: String,
    /// (caption, output, reference line)
    panels: Vec<ProfilePanel<'a>>,
    x_max: f64,
    t_range: (f64, f64),
    dx: f64,
}

impl Figure for Profiles<'_> {
    fn size(&self) -> (u32, u32) {
        (600 * self.panels.len().clamp(1, 3) as u32, 560 * self.panels.len().div_ceil(3).max(1) as u32)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 28)).map_err(err)?;
        let (r, c) = (self.panels.len().div_ceil(3).max(1), self.panels.len().clamp(1, 3));
        let pad = 0.04 * (self.t_range.1 - self.t_range.0);
        let xa = Axis::linear(0.0, self.x_max, 6);
        for (area, (caption, o, line)) in root.split_evenly((r, c)).iter().zip(&self.panels) {
            let area = area.titled(caption, (FONT, 22)).map_err(err)?;
            let s = &o.snapshot;
            let samples: Vec<(f64, f64)> =
                (0..s.t.len()).filter(|&i| s.z[i] < self.dx).map(|i| (s.x[i], s.t[i])).collect();
            let drawn = [
                legend::Drawn { pts: &samples, line: false, marker: 3.0 },
                legend::Drawn { pts: line, line: true, marker: 0.0 },
            ];
            let labels = ["samples".to_string(), "reference".to_string()];
            for (k, &room) in legend::HEADROOM.iter().enumerate() {
                let span = self.t_range.1 - self.t_range.0 + 2.0 * pad;
                let ya = Axis::linear(self.t_range.0 - pad, self.t_range.1 + pad + room * span, 6);
                let mut ch = ChartBuilder::on(&area)
                    .margin(12)
                    .x_label_area_size(45)
                    .y_label_area_size(75)
                    .build_cartesian_2d(lin(&xa), lin(&ya))
                    .map_err(err)?;
                let (at, covers) = legend::place(&ch, (&labels, FONT), &drawn, &SeriesLabelPosition::LowerRight);
                if covers > 0 && k + 1 < legend::HEADROOM.len() {
                    continue;
                }
                ch.configure_mesh()
                    .x_desc("x [m]")
                    .y_desc("T [K]")
                    .label_style((FONT, 16))
                    .axis_desc_style((FONT, 18))
                    .x_label_formatter(&|v| xa.label(*v))
                    .y_label_formatter(&|v| ya.label(*v))
                    .draw()
                    .map_err(err)?;
                ch.draw_series(samples.iter().map(|&p| Circle::new(p, 3, RED.filled())))
                    .map_err(err)?
                    .label(&labels[0])
                    .legend(|(x, y)| Circle::new((x + 10, y), 4, RED.filled()));
                ch.draw_series(LineSeries::new(line.iter().cloned(), BLACK.stroke_width(2)))
                    .map_err(err)?
                    .label(&labels[1])
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
                draw_legend(&mut ch, at)?;
                break;
            }
        }
        Ok(())
    }
}

/// Lines on log-y (or log-log) axes.
struct Lines {
    title: String,
    x_desc: String,
    y_desc: String,
    series: Vec<(String, Vec<(f64, f64)>)>,
    log_x: bool,
    /// A log y axis (else linear).
    log_y: bool,
    /// Both axes at one scale (a shape or section drawn as it is).
    equal_aspect: bool,
    /// Both log axes widened to whole decades and labelled at the decades only (the
    /// convergence figure); otherwise a log axis is labelled as [`Axis::log`] chooses.
    decades: bool,
    /// A marker at every point; a non-finite y breaks a line (a gap).
    markers: bool,
    /// Slope guides (order, label) anchored at the first series' coarsest point.
    guides: Vec<f64>,
    /// Where the legend goes (a corner the data leave free).
    legend: SeriesLabelPosition,
}

impl Lines {
    /// Linear curves of `series` titled `title`, the legend where the data leave room, no
    /// markers, no guides: the figure the others change a field of.
    fn plain(title: &str, (x_desc, y_desc): (&str, &str), series: Vec<Series>) -> Self {
        Lines {
            title: title.into(),
            x_desc: x_desc.into(),
            y_desc: y_desc.into(),
            series,
            log_x: false,
            log_y: false,
            equal_aspect: false,
            decades: false,
            markers: false,
            guides: vec![],
            legend: SeriesLabelPosition::UpperRight,
        }
    }
}

/// The smallest and largest positive finite values (None: there are none).
fn positive_extent(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) =
        v.filter(|x| *x > 0.0 && x.is_finite()).fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
    lo.is_finite().then_some((lo, hi))
}

fn positive_range(v: impl Iterator<Item = f64>) -> (f64, f64) {
    if let Some((lo, hi)) = positive_extent(v) {
        // a factor of 1.5 around data that spans decades, less around a narrow band
        let pad = (hi / lo).max(1.0).powf(0.08).clamp(1.002, 1.5);
        (lo / pad, hi * pad)
    } else {
        (1e-3, 1.0)
    }
}

impl Lines {
    /// The data's x and y ranges and the axes for them, with `room` of extra span above the
    /// data ([`legend::HEADROOM`]).
    fn axes(&self, room: f64) -> (Axis, Axis) {
        let xs = || self.series.iter().flat_map(|s| s.1.iter().map(|p| p.0)).filter(|x| x.is_finite());
        let xlo = xs().fold(f64::INFINITY, f64::min);
        let xhi = xs().fold(f64::NEG_INFINITY, f64::max);
        let ys = || self.series.iter().flat_map(|s| s.1.iter().map(|p| p.1)).filter(|y| y.is_finite());
        let xa = if self.log_x {
            if self.decades {
                Axis::log_decades(xlo, xhi)
            } else {
                Axis::log(xlo / 1.3, xhi * 1.3)
            }
        } else {
            Axis::linear(xlo, xhi, 8)
        };
        let ya = if self.log_y {
            if self.decades {
                // whole decades around the data itself: no padding that could add a decade
                let (y0, y1) = positive_extent(ys()).unwrap_or((1e-3, 1.0));
                Axis::log_decades(y0, y1 * (y1 / y0).max(10.0).powf(room))
            } else {
                let (y0, y1) = positive_range(ys());
                Axis::log(y0, y1 * (y1 / y0).max(1.5).powf(room))
            }
        } else {
            let ylo = ys().fold(f64::INFINITY, f64::min);
            let yhi = ys().fold(f64::NEG_INFINITY, f64::max);
            let pad = 0.04 * (yhi - ylo).max(1e-3 * yhi.abs().max(ylo.abs())).max(1e-300);
            Axis::linear(ylo - pad, yhi + pad + room * (yhi - ylo + 2.0 * pad), 7)
        };
        (xa, ya)
    }

    /// The chart on `area` with the coordinates `x`, `y` (those of the axes `xa`, `ya`), drawn
    /// if its legend finds a place that covers no data or `last` is set: whether it was drawn.
    fn chart<DB, X, Y>(
        &self,
        area: &DrawingArea<DB, Shift>,
        coords: impl Fn() -> (X, Y),
        (xa, ya): (&Axis, &Axis),
        last: bool,
    ) -> Result<bool>
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        X: Ranged<ValueType = f64, FormatOption = DefaultFormatting>,
        Y: Ranged<ValueType = f64, FormatOption = DefaultFormatting>,
    {
        let build = |a: &DrawingArea<DB, Shift>| {
            let (x, y) = coords();
            ChartBuilder::on(a).margin(20).x_label_area_size(55).y_label_area_size(90).build_cartesian_2d(x, y)
        };
        let area = if self.equal_aspect {
            let ch = build(area).map_err(err)?;
            equal_aspect(area, ch.plotting_area().dim_in_pixel(), (xa.hi - xa.lo, ya.hi - ya.lo))
        } else {
            area.clone()
        };
        let mut ch = build(&area).map_err(err)?;
        let mut labels: Vec<String> = (0..self.series.len()).map(|i| legend_name(&self.series, i)).collect();
        let guides = self.guide_lines();
        labels.extend(guides.iter().map(|g| g.0.clone()));
        let marker = if self.markers { 9.0 } else { 0.0 };
        let drawn: Vec<legend::Drawn> = self
            .series
            .iter()
            .map(|s| &s.1)
            .chain(guides.iter().map(|g| &g.1))
            .map(|pts| legend::Drawn { pts, line: true, marker })
            .collect();
        let (at, covers) = legend::place(&ch, (&labels, FONT), &drawn, &self.legend);
        if covers > 0 && !last {
            return Ok(false);
        }
        ch.configure_mesh()
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .label_style((FONT, 18))
            .axis_desc_style((FONT, 20))
            .x_label_formatter(&|v| xa.label(*v))
            .y_label_formatter(&|v| ya.label(*v))
            .light_line_style(BLACK.mix(0.06))
            .bold_line_style(BLACK.mix(0.25))
            .draw()
            .map_err(err)?;
        draw_lines(&mut ch, &self.series, self.markers)?;
        for (k, (label, line)) in guides.into_iter().enumerate() {
            // slope 1 long dashes, slope 2 short ones, grey: guides, not data
            let (dash, gap) = if k == 0 { (12, 6) } else { (4, 4) };
            let style = BLACK.mix(0.55).stroke_width(2);
            ch.draw_series(DashedLineSeries::new(line, dash, gap, style)).map_err(err)?.label(label).legend(
                move |(x, y)| {
                    let seg = |a: i32, b: i32| PathElement::new(vec![(a, 0), (b, 0)], style);
                    let cuts = if k == 0 { [(0, 12), (18, 30), (30, 30)] } else { [(0, 5), (10, 15), (20, 25)] };
                    EmptyElement::at((x, y))
                        + seg(cuts[0].0, cuts[0].1)
                        + seg(cuts[1].0, cuts[1].1)
                        + seg(cuts[2].0, cuts[2].1)
                },
            );
        }
        draw_legend(&mut ch, at)?;
        Ok(true)
    }

    /// The slope guides: (legend, line from the smallest x to the first series' largest-x
    /// point, half a step below it).
    fn guide_lines(&self) -> Vec<(String, Vec<(f64, f64)>)> {
        let Some(anchor) = self
            .series
            .first()
            .and_then(|s| s.1.iter().cloned().filter(|p| p.1.is_finite()).max_by(|a, b| a.0.total_cmp(&b.0)))
        else {
            return Vec::new();
        };
        let xlo = self.series.iter().flat_map(|s| s.1.iter().map(|p| p.0)).fold(f64::INFINITY, f64::min);
        self.guides
            .iter()
            .map(|&order| {
                let f = |x: f64| anchor.1 * 0.5 * (x / anchor.0).powf(order);
                (format!("slope {order} (guide)"), vec![(xlo, f(xlo)), (anchor.0, f(anchor.0))])
            })
            .collect()
    }
}

/// `area` shrunk about its centre so that a chart on it whose plotting area is `plot` pixels
/// shows `extent` (width, height) at one scale on both axes: a map or a shape drawn to equal
/// aspect. (The label areas keep their size, so the plotting area shrinks by what the area does.)
fn equal_aspect<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: (u32, u32),
    extent: (f64, f64),
) -> DrawingArea<DB, Shift> {
    let (w, h) = (plot.0 as f64, plot.1 as f64);
    if !(extent.0 > 0.0 && extent.1 > 0.0 && w > 0.0 && h > 0.0) {
        return area.clone();
    }
    let s = (w / extent.0).min(h / extent.1);
    let (dw, dh) = ((w - s * extent.0).max(0.0).round() as i32, (h - s * extent.1).max(0.0).round() as i32);
    area.margin(dh / 2, dh - dh / 2, dw / 2, dw - dw / 2)
}

impl Figure for Lines {
    fn size(&self) -> (u32, u32) {
        (1100, 750)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        self.draw_on(&root.titled(&self.title, (FONT, 26)).map_err(err)?)
    }
}

impl Lines {
    /// The chart without its title on `area`: with as little headroom above the data as lets
    /// the legend cover none of it.
    fn draw_on<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        for (k, &room) in legend::HEADROOM.iter().enumerate() {
            let last = k + 1 == legend::HEADROOM.len();
            let (xa, ya) = self.axes(room);
            let axes = (&xa, &ya);
            let done = match (self.log_x, self.log_y) {
                (false, false) => self.chart(area, || (lin(&xa), lin(&ya)), axes, last)?,
                (false, true) => self.chart(area, || (lin(&xa), log(&ya)), axes, last)?,
                (true, false) => self.chart(area, || (log(&xa), lin(&ya)), axes, last)?,
                (true, true) => self.chart(area, || (log(&xa), log(&ya)), axes, last)?,
            };
            if done {
                break;
            }
        }
        Ok(())
    }
}

/// Whether two curves coincide on the figure: the same x and y within 1 % at every point.
pub fn coincide(a: &[(f64, f64)], b: &[(f64, f64)]) -> bool {
    !a.is_empty()
        && a.len() == b.len()
        && a.iter().zip(b).all(|(p, q)| {
            p.0 == q.0 && ((p.1 == q.1) || (p.1.is_finite() && q.1.is_finite() && (p.1 / q.1 - 1.0).abs() < 0.01))
        })
}

/// The legend of series `i`: its name, and which earlier series it lies on, if any.
pub fn legend_name(series: &[(String, Vec<(f64, f64)>)], i: usize) -> String {
    let (name, pts) = &series[i];
    let under: Vec<&str> = series[..i].iter().filter(|s| coincide(&s.1, pts)).map(|s| s.0.as_str()).collect();
    match under.first() {
        // the name without its own parenthesis: "bquick (order 2.02)" -> "bquick"
        Some(first) => format!("{name}, on {}", first.split(" (").next().unwrap_or(first)),
        None => name.clone(),
    }
}

/// Line pattern k: solid, long dashes, short dashes ([dash, gap] in pixels; None: solid).
fn dash_of(k: usize) -> Option<(u32, u32)> {
    [None, Some((14, 7)), Some((5, 5))][k % 3]
}

/// The outline of marker shape k around `c` (pixels): circle, triangle, square, cross,
/// diamond, so that markers drawn on top of each other stay apart.
fn marker_points(k: usize, c: (i32, i32)) -> Vec<(i32, i32)> {
    let at = |pts: &[(f64, f64)]| pts.iter().map(|p| (c.0 + p.0.round() as i32, c.1 + p.1.round() as i32)).collect();
    match k % 5 {
        0 => at(&(0..=16)
            .map(|a| {
                let t = a as f64 * std::f64::consts::TAU / 16.0;
                (7.0 * t.cos(), 7.0 * t.sin())
            })
            .collect::<Vec<_>>()),
        1 => at(&[(0.0, -9.0), (8.0, 6.0), (-8.0, 6.0), (0.0, -9.0)]),
        2 => at(&[(-6.0, -6.0), (6.0, -6.0), (6.0, 6.0), (-6.0, 6.0), (-6.0, -6.0)]),
        3 => at(&[(-7.0, -7.0), (7.0, 7.0), (0.0, 0.0), (-7.0, 7.0), (7.0, -7.0)]),
        _ => at(&[(0.0, -9.0), (9.0, 0.0), (0.0, 9.0), (-9.0, 0.0), (0.0, -9.0)]),
    }
}

fn marker(k: usize, c: (i32, i32), style: ShapeStyle) -> PathElement<(i32, i32)> {
    PathElement::new(marker_points(k, c), style)
}

/// One line per series, each with its own colour, line pattern and (if asked) marker shape, in
/// the legend too; a series on top of an earlier one says so in the legend.
fn draw_lines<'a, DB: DrawingBackend + 'a, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    ch: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    series: &[(String, Vec<(f64, f64)>)],
    markers: bool,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    for (i, (_, pts)) in series.iter().enumerate() {
        let col = colour(i);
        let style = col.stroke_width(3);
        let mark = col.stroke_width(2);
        let dash = dash_of(i);
        // a single point (a published value) is a marker whatever the figure's style
        let single = pts.iter().filter(|p| p.1.is_finite()).count() == 1;
        let mark = if single { col.stroke_width(3) } else { mark };
        // segments between non-finite points; the legend entry goes with the first
        let segments: Vec<&[(f64, f64)]> = pts.split(|p| !p.1.is_finite()).filter(|seg| !seg.is_empty()).collect();
        for (k, seg) in segments.iter().enumerate() {
            let drawn = match dash {
                // a solid line as separate two-point pieces: the bitmap backend's joins of a thick
                // polyline spike far past a sharp turn (seen on a jagged series of the hot bubble)
                None => ch.draw_series(seg.windows(2).map(|w| PathElement::new(vec![w[0], w[1]], style))),
                Some((d, g)) => ch.draw_series(DashedLineSeries::new(seg.iter().cloned(), d, g, style)),
            }
            .map_err(err)?;
            if k == 0 {
                // the legend's 36-pixel sample: the pattern in three pieces, the marker mid-way
                let cuts = match dash {
                    _ if single => [(18, 18); 3],
                    None => [(0, 36), (36, 36), (36, 36)],
                    Some((d, _)) if d > 8 => [(0, 11), (17, 28), (34, 36)],
                    Some(_) => [(0, 6), (14, 22), (30, 36)],
                };
                drawn.label(legend_name(series, i)).legend(move |(x, y)| {
                    let seg = |(a, b): (i32, i32)| PathElement::new(vec![(a, 0), (b, 0)], style);
                    let m = if markers || single { marker(i, (18, 0), mark) } else { PathElement::new(vec![], mark) };
                    EmptyElement::at((x, y)) + seg(cuts[0]) + seg(cuts[1]) + seg(cuts[2]) + m
                });
            }
        }
        if markers || single {
            ch.draw_series(
                pts.iter().filter(|p| p.1.is_finite()).map(|&p| EmptyElement::at(p) + marker(i, (0, 0), mark)),
            )
            .map_err(err)?;
        }
    }
    Ok(())
}

/// Colour of series `i`: the ten of matplotlib's `tab10`, strong enough on white for a thin or
/// dotted line (no pale yellow).
fn colour(i: usize) -> RGBAColor {
    const TAB10: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = TAB10[i % 10];
    RGBColor(r, g, b).to_rgba()
}

/// The legend at `at`, as [`legend::place`] measures it.
fn draw_legend<'a, DB: DrawingBackend + 'a, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    ch: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    at: SeriesLabelPosition,
) -> Result<()>
where
    DB::ErrorType: 'static,
{
    ch.configure_series_labels()
        .position(at)
        .legend_area_size(legend::SAMPLE)
        .label_font((FONT, legend::FONT_SIZE))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

/// The resolution the figures show: `figure_resolution` if it was run, else the middle one.
pub fn figure_resolution(s: &StudyOutput) -> Option<usize> {
    let mut res: Vec<usize> = s.runs.iter().map(|r| r.resolution).collect();
    res.sort_unstable();
    res.dedup();
    s.case.study.figure_resolution.filter(|n| res.contains(n)).or_else(|| res.get(res.len() / 2).copied())
}

fn figure_runs<'a>(s: &'a StudyOutput, label: &str) -> Option<&'a Run> {
    let mine: Vec<&Run> = s.runs.iter().filter(|r| r.label == label).collect();
    let want = s.case.study.figure_resolution;
    want.and_then(|n| mine.iter().find(|r| r.resolution == n).copied()).or_else(|| mine.get(mine.len() / 2).copied())
}

/// The scheme labels in run order.
fn labels_of<'a>(s: &'a StudyOutput) -> Vec<&'a str> {
    let mut labels: Vec<&str> = Vec::new();
    for r in &s.runs {
        if !labels.contains(&r.label.as_str()) {
            labels.push(&r.label);
        }
    }
    labels
}

/// All figures of a study: figures 1–8 for a case with a reference solution; the consistency
/// figure and figures 9–12 ([`field_figures`]) for a case with mesh fields and no reference.
pub fn study_figures(out: &Path, s: &StudyOutput) -> Result<Vec<PathBuf>> {
    let labels = labels_of(s);
    if !s.case.kind.has_reference() {
        let mut written = consistency_figure(out, s, &labels)?;
        written.extend(field_figures(out, s, &labels)?);
        return Ok(written);
    }
    let mut written = Vec::new();
    let res_name = s.case.kind.resolution_name();
    let (t_lo, t_hi) = s.runs[0].outputs[0]
        .snapshot
        .t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let t_range = if t_hi > t_lo { (t_lo, t_hi) } else { (t_lo - 0.5, t_hi + 0.5) };
    for label in &labels {
        let Some(run) = figure_runs(s, label) else {
            continue;
        };
        let extent = (run.extent[0], run.extent[1]);
        // a three-dimensional case shows its mid-plane instead ([`section_figures`])
        let planar = !s.case.kind.mid_plane();
        // a mesh scheme's samples are its cell centres, not particles
        let particles = schemes::entry(&run.scheme).is_ok_and(|e| e.samples == schemes::SampleKind::Particles);
        let (what, stem) = if particles { ("particles", "fig1_particles") } else { ("cell centres", "fig1_cells") };
        let fig = Particles {
            title: format!("{}: {label}, {what} coloured by T, {res_name} = {}", s.case.meta.title, run.resolution),
            panels: pick(&run.outputs, &s.case.study.particle_figure_times),
            extent,
            t_range,
            dx: run.dx,
        };
        if planar {
            written.extend(save(&fig, out, &format!("{stem}_{label}"))?);
            let panels = pick(&run.outputs, &s.case.study.profile_figure_times)
                .into_iter()
                .map(|o| Ok((format!("t = {:.4} s", o.time), o, reference_line(run, o)?)))
                .collect::<Result<_>>()?;
            let fig = Profiles {
                title: format!("{}: {label}, {res_name} = {}", s.case.meta.title, run.resolution),
                panels,
                x_max: extent.0,
                t_range,
                dx: run.dx,
            };
            written.extend(save(&fig, out, &format!("fig2_profiles_{label}"))?);
        }
        let series = s
            .runs
            .iter()
            .filter(|r| &r.label == label)
            .map(|r| {
                (
                    format!("{res_name} = {}", r.resolution),
                    r.rows
                        .iter()
                        .skip(1)
                        .filter(|row| row.linf_pct.is_finite())
                        .map(|row| (row.time, row.linf_pct))
                        .collect(),
                )
            })
            .collect();
        let fig = Lines {
            title: format!("{}: L_inf against time, {label}", s.case.meta.title),
            x_desc: "t [s]".into(),
            y_desc: "L_inf [% of ΔT]".into(),
            series,
            log_x: false,
            log_y: true,
            equal_aspect: false,
            decades: false,
            markers: false,
            guides: vec![],
            legend: SeriesLabelPosition::UpperRight,
        };
        written.extend(save(&fig, out, &format!("fig3_linf_time_{label}"))?);
    }
    written.extend(consistency_figure(out, s, &labels)?);
    let series = labels
        .iter()
        .map(|label| {
            let rows: Vec<_> = s.summary.iter().filter(|r| &r.scheme == label).collect();
            let order = rows.last().and_then(|r| r.get(Metric::OrderLinf));
            (
                match order {
                    Some(o) => format!("{label} (order {o:.2})"),
                    None => label.to_string(),
                },
                rows.iter().filter_map(|r| Some((r.dx, r.get(Metric::LinfFinal)?))).collect::<Vec<_>>(),
            )
        })
        .collect();
    let fig = Lines {
        title: format!(
            "{}: L_inf at the last output (t = {:.4} s at the finest) against dx",
            s.case.meta.title,
            s.summary.iter().max_by_key(|r| r.resolution).map_or(f64::NAN, |r| r.t_final)
        ),
        x_desc: "dx [m]".into(),
        y_desc: "L_inf [% of ΔT]".into(),
        series,
        log_x: true,
        log_y: true,
        equal_aspect: false,
        decades: true,
        markers: true,
        guides: vec![1.0, 2.0],
        legend: SeriesLabelPosition::LowerRight,
    };
    written.extend(save(&fig, out, "fig4_convergence")?);
    written.extend(comparison_figures(out, s, &labels)?);
    written.extend(cost_figure(out, s, &labels)?);
    if s.case.kind.mid_plane() {
        written.extend(section_figures(out, s, &labels)?);
    }
    Ok(written)
}

/// `fig15_work_precision`: each scheme's error at the last output (L_inf, L_2) against what its
/// runs cost (the wall time of its own steps, and its sample-steps: samples x scheme steps), one
/// line per scheme through its resolutions, log-log: the diagram that compares methods at equal
/// cost. The wall time is this machine's, as measured in this study.
fn cost_figure(out: &Path, s: &StudyOutput, labels: &[&str]) -> Result<Vec<PathBuf>> {
    let runs_of = |label: &str| -> Vec<&Run> {
        let mut r: Vec<&Run> = s.runs.iter().filter(|r| r.label == label).collect();
        r.sort_by_key(|r| r.resolution);
        r
    };
    let error = |r: &Run, m: Metric| {
        s.summary.iter().find(|row| row.scheme == r.label && row.resolution == r.resolution).and_then(|row| row.get(m))
    };
    let panel = |x_desc: &str, y_desc: &str, m: Metric, cost: &dyn Fn(&Run) -> f64| {
        let series = labels
            .iter()
            .map(|l| {
                let pts = runs_of(l)
                    .into_iter()
                    .filter_map(|r| Some((cost(r), error(r, m)?)))
                    .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite())
                    .collect();
                (l.to_string(), pts)
            })
            .filter(|(_, p): &(String, Vec<(f64, f64)>)| !p.is_empty())
            .collect();
        Lines { log_x: true, log_y: true, markers: true, ..Lines::plain("", (x_desc, y_desc), series) }
    };
    let wall = |r: &Run| r.wall_s;
    let steps = |r: &Run| (r.samples * r.steps * r.substeps.max(1)) as f64;
    let panels = vec![
        panel("wall time of the run [s]", "L_inf at the last output [% of ΔT]", Metric::LinfFinal, &wall),
        panel("wall time of the run [s]", "L_2 at the last output [% of ΔT]", Metric::L2Final, &wall),
        panel("sample-steps [-]", "L_inf at the last output [% of ΔT]", Metric::LinfFinal, &steps),
        panel("sample-steps [-]", "L_2 at the last output [% of ΔT]", Metric::L2Final, &steps),
    ];
    if panels.iter().any(|p| p.series.is_empty()) {
        return Ok(Vec::new());
    }
    let threads = s.runs.first().map_or(0, |r| r.threads);
    let fig = LinesGrid {
        title: format!("{}: error against cost, every resolution ({threads} threads)", s.case.meta.title),
        panels,
    };
    save(&fig, out, "fig15_work_precision")
}

/// Line charts side by side, two to a row, each drawn as a [`Lines`] without its title.
struct LinesGrid {
    title: String,
    panels: Vec<Lines>,
}

impl Figure for LinesGrid {
    fn size(&self) -> (u32, u32) {
        (1500, 560 * self.panels.len().div_ceil(2).max(1) as u32 + 50)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        let root = root.titled(&self.title, (FONT, 28)).map_err(err)?;
        let layout = (self.panels.len().div_ceil(2).max(1), self.panels.len().clamp(1, 2));
        for (area, p) in root.split_evenly(layout).iter().zip(&self.panels) {
            p.draw_on(area)?;
        }
        Ok(())
    }
}

/// Figures of a three-dimensional case with a reference, at the figure resolution:
///
/// - `fig13_midplane_<k>`: T on the plane `y = L_y / 2` (x across, z up) at the `k`-th output
///   time, the reference at the same cell centres first, then every scheme (PNG only);
/// - `fig14_cooling`: the mean temperature of phase 0 against time for every scheme beside the
///   case's reference curves, and the fraction of samples away from their own phase.
fn section_figures(out: &Path, s: &StudyOutput, labels: &[&str]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let runs: Vec<&Run> = labels.iter().filter_map(|l| figure_runs(s, l)).collect();
    let Some(first) = runs.first() else {
        return Ok(written);
    };
    let res_name = s.case.kind.resolution_name();
    let extent = (first.extent[0], first.extent[2]);
    for (k, o) in first.outputs.iter().enumerate().skip(1) {
        let exact = recorded_reference(first, o)?.mid_plane()?;
        let mut panels = vec![("reference".to_string(), exact)];
        for r in &runs {
            let ro = r.outputs.get(k).ok_or_else(|| anyhow!("scheme `{}` lacks output {k}", r.label))?;
            panels.push((r.label.clone(), field_of(ro)?));
        }
        let t_range = fitted_range(panels.iter().flat_map(|(_, f)| f.iter().copied()), first.bounds);
        let fig = Fields {
            title: format!(
                "{}: T on the mid-plane y = L/2, t = {:.3} s, {res_name} = {}",
                s.case.meta.title, o.time, first.resolution
            ),
            panels,
            extent,
            t_range,
            vertical: "z [m]",
            outline: Vec::new(),
        };
        written.extend(save_png(&fig, out, &format!("fig13_midplane_{k}"))?);
    }
    // a run that leaves the bounds by more than 1 % of their range would hide the others: it
    // is named in the panel's label instead
    let (lo, hi) = first.bounds;
    let slack = 0.01 * (hi - lo);
    let (kept, left): (Vec<&&Run>, Vec<&&Run>) = runs
        .iter()
        .partition(|r| r.rows.iter().all(|row| row.mean_phase0 >= lo - slack && row.mean_phase0 <= hi + slack));
    let mut cooling: Vec<(String, Vec<(f64, f64)>)> = s.case.kind.phase0_mean_curves();
    cooling
        .extend(kept.iter().map(|r| (r.label.clone(), r.rows.iter().map(|row| (row.time, row.mean_phase0)).collect())));
    let outside = if left.is_empty() {
        String::new()
    } else {
        let names: Vec<&str> = left.iter().map(|r| r.label.as_str()).collect();
        format!(" ({} left [{lo}, {hi}] K: not drawn)", names.join(", "))
    };
    let leak =
        runs.iter().map(|r| (r.label.clone(), r.rows.iter().map(|row| (row.time, row.phase_leak)).collect())).collect();
    let phase0 = s.case.kind.phase_names().first().cloned().unwrap_or_default();
    let fig = Panels {
        title: format!("{}: cooling of {phase0}, {res_name} = {}{outside}", s.case.meta.title, first.resolution),
        x_desc: "t [s]".into(),
        panels: vec![
            (format!("mean T of {phase0} [K]"), cooling),
            ("samples away from their own phase [-]".to_string(), leak),
        ],
    };
    written.extend(save(&fig, out, "fig14_cooling")?);
    Ok(written)
}

/// `fig5_consistency`: the consistency of the particle distributions, every particle scheme at
/// the figure resolution (nothing for a study without particle schemes).
fn consistency_figure(out: &Path, s: &StudyOutput, labels: &[&str]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let series: Vec<(String, Vec<(f64, f64)>)> = labels
        .iter()
        .filter_map(|label| figure_runs(s, label))
        .filter(|r| r.consistency.len() > 1)
        .flat_map(|r| {
            [
                (format!("{} max", r.label), r.consistency.iter().map(|c| (c.1, c.2.max)).collect()),
                (format!("{} mean", r.label), r.consistency.iter().map(|c| (c.1, c.2.mean)).collect()),
            ]
        })
        .collect();
    if !series.is_empty() {
        let fig = Lines {
            title: format!("{}: consistency |rho_SPH/rho_Euler - 1|", s.case.meta.title),
            x_desc: "t [s]".into(),
            y_desc: "consistency error [-]".into(),
            series,
            log_x: false,
            log_y: true,
            equal_aspect: false,
            decades: false,
            markers: false,
            guides: vec![],
            legend: SeriesLabelPosition::UpperRight,
        };
        written.extend(save(&fig, out, "fig5_consistency")?);
    }
    Ok(written)
}

/// The schemes side by side at the figure resolution: profiles at the last output, L_inf
/// against time, and the scalar variance kept against time.
fn comparison_figures(out: &Path, s: &StudyOutput, labels: &[&str]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let runs: Vec<&Run> = labels.iter().filter_map(|l| figure_runs(s, l)).collect();
    if runs.is_empty() {
        return Ok(written);
    }
    let res = runs[0].resolution;
    let extent = (runs[0].extent[0], runs[0].extent[1]);
    let (t_lo, t_hi) = runs[0].outputs[0]
        .snapshot
        .t
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    let t_range = if t_hi > t_lo { (t_lo, t_hi) } else { (t_lo - 0.5, t_hi + 0.5) };
    let panels = runs
        .iter()
        .filter(|_| !s.case.kind.mid_plane())
        .map(|r| {
            let o = r.final_output();
            let line = reference_line(r, o)?;
            Ok((
                format!("{} ({} = {}), t = {:.4} s", r.label, s.case.kind.resolution_name(), r.resolution, o.time),
                o,
                line,
            ))
        })
        .collect::<Result<_>>()?;
    let fig = Profiles {
        title: format!("{}: every scheme at the last output", s.case.meta.title),
        panels,
        x_max: extent.0,
        t_range,
        dx: runs[0].dx,
    };
    if !s.case.kind.mid_plane() {
        written.extend(save(&fig, out, "fig6_profiles_schemes")?);
    }
    let series = runs
        .iter()
        .map(|r| {
            (
                r.label.clone(),
                r.rows
                    .iter()
                    .skip(1)
                    .filter(|row| row.linf_pct.is_finite() && row.linf_pct > 0.0)
                    .map(|row| (row.time, row.linf_pct))
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|s| !s.1.is_empty())
        .collect::<Vec<_>>();
    if !series.is_empty() {
        let fig = Lines {
            title: format!("{}: L_inf against time, {} = {res}", s.case.meta.title, s.case.kind.resolution_name()),
            x_desc: "t [s]".into(),
            y_desc: "L_inf [% of ΔT]".into(),
            series,
            log_x: false,
            log_y: true,
            equal_aspect: false,
            decades: false,
            markers: false,
            guides: vec![],
            legend: SeriesLabelPosition::UpperRight,
        };
        written.extend(save(&fig, out, "fig7_linf_time_schemes")?);
    }
    let series = runs
        .iter()
        .map(|r| {
            (
                r.label.clone(),
                r.outputs
                    .iter()
                    .map(|o| (o.time, o.norms.variance / o.norms.variance_exact))
                    .filter(|p| p.1.is_finite() && p.1 > 0.0)
                    .collect::<Vec<_>>(),
            )
        })
        .collect();
    let fig = Lines {
        title: format!(
            "{}: scalar variance kept (samples / reference), {} = {res}",
            s.case.meta.title,
            s.case.kind.resolution_name()
        ),
        x_desc: "t [s]".into(),
        y_desc: "variance ratio [-]".into(),
        series,
        log_x: false,
        log_y: true,
        equal_aspect: false,
        decades: false,
        markers: false,
        guides: vec![],
        legend: SeriesLabelPosition::UpperRight,
    };
    written.extend(save(&fig, out, "fig8_variance_schemes")?);
    Ok(written)
}

/// The reference that the study recorded at output `o` of `run`.
fn recorded_reference<'a>(run: &Run, o: &'a OutputRow) -> Result<&'a crate::reference_view::ReferenceView> {
    o.reference.as_ref().ok_or_else(|| {
        anyhow!(
            "scheme `{}` at resolution {}: output at t = {} s recorded no reference",
            run.label,
            run.resolution,
            o.time
        )
    })
}

/// The reference line that the study recorded at output `o` of `run`, as a figure's curve.
fn reference_line(run: &Run, o: &OutputRow) -> Result<Vec<(f64, f64)>> {
    Ok(recorded_reference(run, o)?.line()?.to_vec())
}

fn field_of(o: &OutputRow) -> Result<&Array2<f64>> {
    o.field.as_ref().ok_or_else(|| anyhow!("output at t = {} s holds no mesh field", o.time))
}

/// Write `<stem>.png` only, atomically (for maps: an SVG would carry one shape per cell).
///
/// The figure is drawn into an RGB buffer and encoded here rather than by the drawing
/// backend, whose encoder takes the PNG crate's fastest setting: at zlib's default level with
/// the adaptive per-row filter the same pixels take about half the bytes (the committed
/// figures 9.6 MB against 4.6 MB) for a few hundredths of a second per figure.
fn save_png(fig: &impl Figure, dir: &Path, stem: &str) -> Result<Vec<PathBuf>> {
    register_font()?;
    let (w, h) = fig.size();
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        fig.draw(&root)?;
        root.present().map_err(err)?;
    }
    let png = dir.join(format!("{stem}.png"));
    write_atomic(&png, &encode_png(&rgb, w, h)?)?;
    Ok(vec![png])
}

/// `rgb` (8-bit RGB rows, top first) as PNG bytes, zlib's default level, adaptive filter.
fn encode_png(rgb: &[u8], w: u32, h: u32) -> Result<Vec<u8>> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let mut bytes = Vec::new();
    PngEncoder::new_with_quality(&mut bytes, CompressionType::Default, FilterType::Adaptive)
        .write_image(rgb, w, h, image::ColorType::Rgb8)
        .map_err(|e| anyhow!("cannot encode a {w} x {h} figure as PNG: {e}"))?;
    Ok(bytes)
}

/// Figures of a case with mesh fields and no reference, at the figure resolution:
///
/// - `fig9_field_<scheme>`: T on the mesh at the field-figure times (paper Fig. 8 for ELPMP);
/// - `fig10_field_compare`: the `compare_schemes` side by side at `compare_time` (paper Fig. 9);
/// - `fig11_history`: variance kept, mixed-fluid fraction, overshoot and energy drift against
///   time for every scheme, and the flow's momentum thickness at every resolution;
/// - `fig12_pdf`: the PDF of T at the last output, every scheme.
///
/// The maps are PNG only (an SVG would carry one rectangle per cell).
fn field_figures(out: &Path, s: &StudyOutput, labels: &[&str]) -> Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let runs: Vec<&Run> = labels.iter().filter_map(|l| figure_runs(s, l)).collect();
    let Some(first) = runs.first() else {
        return Ok(written);
    };
    let res_name = s.case.kind.resolution_name();
    let extent = (first.extent[0], first.extent[1]);
    let t_range = first.bounds;
    for r in &runs {
        let panels = pick(&r.outputs, &s.case.study.field_figure_times)
            .into_iter()
            .map(|o| Ok((format!("t = {:.3} s", o.time), field_of(o)?)))
            .collect::<Result<Vec<_>>>()?;
        let fig = Fields {
            title: format!("{}: T on the mesh, {}, {res_name} = {}", s.case.meta.title, r.label, r.resolution),
            panels,
            extent,
            t_range,
            vertical: "y [m]",
            outline: Vec::new(),
        };
        written.extend(save_png(&fig, out, &format!("fig9_field_{}", r.label))?);
    }
    let compare: Vec<&Run> = s
        .case
        .study
        .compare_schemes
        .iter()
        .filter_map(|l| {
            let r = runs.iter().find(|r| &r.label == l).copied();
            if r.is_none() {
                eprintln!("fig10_field_compare: scheme `{l}` was not run; the figure leaves it out");
            }
            r
        })
        .collect();
    if !compare.is_empty() {
        let at = s.case.study.compare_time.unwrap_or_else(|| first.final_output().time);
        let panels = compare
            .iter()
            .map(|r| {
                let o = pick(&r.outputs, &[at])[0];
                Ok((format!("{}, t = {:.3} s", r.label, o.time), field_of(o)?))
            })
            .collect::<Result<Vec<_>>>()?;
        let fig = Fields {
            title: format!("{}: {res_name} = {}", s.case.meta.title, first.resolution),
            panels,
            extent,
            t_range,
            vertical: "y [m]",
            outline: Vec::new(),
        };
        written.extend(save_png(&fig, out, "fig10_field_compare")?);
    }
    let per_scheme = |get: fn(&crate::study::StepRow) -> f64| -> Vec<(String, Vec<(f64, f64)>)> {
        runs.iter().map(|r| (r.label.clone(), r.rows.iter().map(|row| (row.time, get(row))).collect())).collect()
    };
    let v0: Vec<f64> = runs.iter().map(|r| r.rows[0].variance).collect();
    let variance = runs
        .iter()
        .zip(&v0)
        .map(|(r, v0)| (r.label.clone(), r.rows.iter().map(|row| (row.time, row.variance / v0)).collect()))
        .collect();
    let mut thickness: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in &s.runs {
        if !r.flow_rows.is_empty() && !thickness.iter().any(|t| t.0 == format!("{res_name} = {}", r.resolution)) {
            thickness.push((
                format!("{res_name} = {}", r.resolution),
                r.flow_rows.iter().map(|q| (q.time, q.momentum_thickness)).collect(),
            ));
        }
    }
    let mut panels = vec![
        ("variance / initial variance [-]".to_string(), variance),
        ("mixed fraction (0.05 < Z < 0.95) [-]".to_string(), per_scheme(|r| r.mixed_fraction)),
        ("overshoot beyond the bounds [K]".to_string(), per_scheme(|r| r.overshoot)),
        ("|E - E0| / |E0| [-]".to_string(), per_scheme(|r| r.energy_drift)),
    ];
    if !thickness.is_empty() {
        panels.push(("momentum thickness [m]".to_string(), thickness));
    }
    let fig = Panels {
        title: format!("{}: every scheme, {res_name} = {}", s.case.meta.title, first.resolution),
        x_desc: "t [s]".into(),
        panels,
    };
    written.extend(save(&fig, out, "fig11_history")?);
    // log scale: the unmixed end bins hold almost everything; an empty bin is a gap
    let pdfs = runs
        .iter()
        .map(|r| {
            let p = super::csv::pdf_of(r.final_output(), t_range)
                .into_iter()
                .map(|(t, d)| (t, if d > 0.0 { d } else { f64::NAN }))
                .collect();
            (r.label.clone(), p)
        })
        .collect::<Vec<_>>();
    let fig = Lines {
        title: format!(
            "{}: PDF of T at t = {:.3} s, {res_name} = {}",
            s.case.meta.title,
            first.final_output().time,
            first.resolution
        ),
        x_desc: "T [K]".into(),
        y_desc: "PDF [1/K]".into(),
        series: pdfs,
        log_x: false,
        log_y: true,
        equal_aspect: false,
        decades: false,
        markers: true,
        guides: vec![],
        legend: SeriesLabelPosition::UpperRight,
    };
    written.extend(save(&fig, out, "fig12_pdf")?);
    Ok(written)
}

/// Maps of T [K] on a plane, PNG only: one panel per `(caption, [n_horizontal, n_vertical]
/// field)` over `extent` [m], colours over `t_range` [K] (a non-finite cell grey), with the
/// contour `outline` [m] (segments separated by a non-finite point) drawn over each panel.
#[allow(clippy::too_many_arguments)]
pub fn maps_figure(
    out: &Path,
    stem: &str,
    title: &str,
    panels: Vec<(String, &Array2<f64>)>,
    extent: (f64, f64),
    t_range: (f64, f64),
    vertical: &'static str,
    outline: Vec<(f64, f64)>,
) -> Result<Vec<PathBuf>> {
    save_png(&Fields { title: title.into(), panels, extent, t_range, vertical, outline }, out, stem)
}

/// Line panels sharing the x axis `x_desc`, each `(y label, series)`, `<stem>.png` and `.svg`.
pub fn panels_figure(
    out: &Path,
    stem: &str,
    title: &str,
    x_desc: &str,
    panels: Vec<(String, Vec<Series>)>,
) -> Result<Vec<PathBuf>> {
    save(&Panels { title: title.into(), x_desc: x_desc.into(), panels }, out, stem)
}

/// Points `(x, y, T)` [m, m, K] coloured by T over `t_range`, one panel per `(caption,
/// points)`, PNG only (a 3D surface seen from one side: its facets projected).
pub fn points_figure(
    out: &Path,
    stem: &str,
    title: &str,
    panels: Vec<PointsPanel>,
    extent: ((f64, f64), (f64, f64)),
    t_range: (f64, f64),
    vertical: &'static str,
) -> Result<Vec<PathBuf>> {
    save_png(&Points { title: title.into(), panels, extent, t_range, vertical }, out, stem)
}

/// A panel of coloured points: (caption, `(x, y, T)` [m, m, K]).
pub type PointsPanel = (String, Vec<(f64, f64, f64)>);

struct Points {
    title: String,
    panels: Vec<PointsPanel>,
    extent: ((f64, f64), (f64, f64)),
    t_range: (f64, f64),
    vertical: &'static str,
}

impl Figure for Points {
    fn size(&self) -> (u32, u32) {
        let (r, c) = grid(self.panels.len());
        (520 * c as u32 + 150, 520 * r as u32 + 60)
    }
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>
    where
        DB::ErrorType: 'static,
    {
        coloured_panels(root, &self.title, &self.panels, (self.t_range, false), |area, (caption, pts)| {
            window_panel(area, caption, self.extent, self.vertical, 5, |ch| {
                ch.draw_series(pts.iter().map(|&(x, y, t)| Circle::new((x, y), 4, t_colour(t, self.t_range).filled())))
                    .map_err(err)?;
                Ok(())
            })
        })
    }
}

/// Curves against a linear x axis, `<stem>.png` and `.svg` in `out`: y on a log axis when
/// `log_y` (a non-finite y breaks a line); a series of one point is drawn as a marker (a
/// published value beside the curves).
pub fn curves_figure(
    out: &Path,
    stem: &str,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    series: Vec<Series>,
    log_y: bool,
) -> Result<Vec<PathBuf>> {
    save(&Lines { log_y, ..Lines::plain(title, (x_desc, y_desc), series) }, out, stem)
}

/// Outlines in a plane (segments separated by a non-finite point) [m], drawn to equal aspect on
/// linear axes, `<stem>.png` and `.svg` in `out`.
pub fn shapes_figure(
    out: &Path,
    stem: &str,
    title: &str,
    (x_desc, y_desc): (&str, &str),
    series: Vec<Series>,
) -> Result<Vec<PathBuf>> {
    save(&Lines { equal_aspect: true, ..Lines::plain(title, (x_desc, y_desc), series) }, out, stem)
}

/// Cost per sample-step against the number of samples, log-log (`bench --sweep`): one series
/// of (samples, ns per sample-step) per scheme.
pub fn scaling_figure(out: &Path, series: Vec<Series>, threads: usize) -> Result<Vec<PathBuf>> {
    let fig = Lines {
        title: format!("cost per sample-step against size ({threads} threads)"),
        x_desc: "samples (particles or cells) [-]".into(),
        y_desc: "cost [ns per sample-step]".into(),
        series,
        log_x: true,
        log_y: true,
        equal_aspect: false,
        decades: false,
        markers: true,
        guides: vec![],
        legend: SeriesLabelPosition::MiddleRight,
    };
    save(&fig, out, "fig_scaling")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The range is the data's within the bounds: a value past a bound (a scheme that left
    /// them) is held at it, a NaN is left out, a uniform field gets a small range about its
    /// value, and no finite value gives the bounds.
    #[test]
    fn map_colours_span_the_data_shown() {
        let b = (300.0, 500.0);
        assert_eq!(fitted_range([300.2, 339.9, 310.0], b), (300.2, 339.9));
        assert_eq!(fitted_range([300.2, 1e5, f64::NAN, 310.0], b), (300.2, 500.0));
        assert_eq!(fitted_range([250.0, 320.0], b), (300.0, 320.0));
        let (lo, hi) = fitted_range([300.0, 300.0], b);
        assert!((lo - 299.9).abs() < 1e-12 && (hi - 300.1).abs() < 1e-12, "{lo} {hi}");
        assert_eq!(fitted_range([f64::NAN], b), b);
    }

    /// A curve within 1 % of an earlier one at every point names it in its legend; one that
    /// departs anywhere does not.
    #[test]
    fn a_curve_on_an_earlier_one_says_so_in_the_legend() {
        let a = vec![(0.05, 0.68), (0.025, 0.18), (0.0125, 0.045)];
        let near: Vec<(f64, f64)> = a.iter().map(|p| (p.0, p.1 * 1.004)).collect();
        let off: Vec<(f64, f64)> =
            a.iter().enumerate().map(|(i, p)| (p.0, p.1 * if i == 2 { 1.05 } else { 1.0 })).collect();
        let series = vec![
            ("bquick (order 2.02)".to_string(), a),
            ("quick (order 2.02)".to_string(), near),
            ("sph".to_string(), off),
        ];
        assert_eq!(legend_name(&series, 0), "bquick (order 2.02)");
        assert_eq!(legend_name(&series, 1), "quick (order 2.02), on bquick");
        assert_eq!(legend_name(&series, 2), "sph");
    }

    /// The SVG of `fig`.
    fn svg_of(fig: &impl Figure) -> String {
        register_font().unwrap();
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, fig.size()).into_drawing_area();
            fig.draw(&root).unwrap();
            root.present().unwrap();
        }
        svg
    }

    /// `(x, y, width, height)` of every `<rect>` and the points of every `<polyline>` of stroke
    /// width 3 (a data line) in `svg`.
    fn shapes_of(svg: &str) -> (Vec<[f64; 4]>, Vec<(f64, f64)>) {
        let attr = |e: &str, k: &str| -> Option<String> {
            let at = e.find(&format!(" {k}=\""))? + k.len() + 3;
            Some(e[at..].split('"').next()?.to_string())
        };
        let (mut rects, mut pts) = (Vec::new(), Vec::new());
        for e in svg.split('<').skip(1) {
            if e.starts_with("rect") {
                let v: Vec<f64> =
                    ["x", "y", "width", "height"].iter().filter_map(|k| attr(e, k)?.parse().ok()).collect();
                if v.len() == 4 {
                    rects.push([v[0], v[1], v[2], v[3]]);
                }
            } else if e.starts_with("polyline") && attr(e, "stroke-width").as_deref() == Some("3") {
                for p in attr(e, "points").unwrap_or_default().split_whitespace() {
                    if let Some((x, y)) = p.split_once(',') {
                        pts.push((x.parse().unwrap(), y.parse().unwrap()));
                    }
                }
            }
        }
        (rects, pts)
    }

    /// A map of a 1 x 2 m box in 4 x 8 cells is drawn with square cells (equal aspect), in a
    /// panel that is itself square.
    #[test]
    fn maps_are_drawn_to_equal_aspect() {
        let field = Array2::from_shape_fn((4, 8), |(i, j)| 300.0 + (i + j) as f64);
        let fig = Fields {
            title: "t".into(),
            panels: vec![("a".into(), &field)],
            extent: (1.0, 2.0),
            t_range: (300.0, 311.0),
            vertical: "y [m]",
            outline: Vec::new(),
        };
        let (w, _) = fig.size();
        let (rects, _) = shapes_of(&svg_of(&fig));
        // the cells: in the panels' part (left of the colour bar), smaller than a panel
        let cells: Vec<&[f64; 4]> =
            rects.iter().filter(|r| r[0] + r[2] < (w - 150) as f64 && r[2] < 300.0 && r[3] < 300.0).collect();
        assert_eq!(cells.len(), 32, "{rects:?}");
        for c in cells {
            assert!((c[2] - c[3]).abs() <= 1.0, "a cell {} x {} pixels", c[2], c[3]);
        }
    }

    /// A shape 1 m wide and 2 m high is drawn twice as high as wide.
    #[test]
    fn shapes_are_drawn_to_equal_aspect() {
        let outline = vec![(0.0, 0.0), (1.0, 0.0), (1.0, 2.0), (0.0, 2.0), (0.0, 0.0)];
        let fig = Lines { equal_aspect: true, ..Lines::plain("t", ("x [m]", "y [m]"), vec![("a".into(), outline)]) };
        let (_, pts) = shapes_of(&svg_of(&fig));
        let span = |f: fn(&(f64, f64)) -> f64| {
            pts.iter().map(f).fold(f64::NEG_INFINITY, f64::max) - pts.iter().map(f).fold(f64::INFINITY, f64::min)
        };
        let (px, py) = (span(|p| p.0), span(|p| p.1));
        assert!(px > 100.0 && (py - 2.0 * px).abs() <= 2.0, "{px} x {py} pixels");
    }

    /// A written figure decodes to the pixels drawn, and takes under 60 % of the bytes of the
    /// drawing backend's own (fastest) encoding of them: measured 46 % on this line figure, 48 %
    /// over the committed figures. Drawing it with `BitMapBackend::new(path)` again fails here.
    #[test]
    fn figures_are_written_compressed_and_lossless() {
        let line: Vec<(f64, f64)> = (0..400).map(|k| (k as f64, (k as f64 / 40.0).sin())).collect();
        let fig = Lines::plain("t", ("x [m]", "y [m]"), vec![("a".into(), line)]);
        let dir = tempfile::tempdir().unwrap();
        let written = save_png(&fig, dir.path(), "f").unwrap();
        let (w, h) = fig.size();
        let mut rgb = vec![0u8; 3 * w as usize * h as usize];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            root.fill(&WHITE).unwrap();
            fig.draw(&root).unwrap();
            root.present().unwrap();
        }
        let bytes = std::fs::read(&written[0]).unwrap();
        let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
        assert_eq!(back.dimensions(), (w, h));
        assert!(back.as_raw() == &rgb, "the written PNG is not the figure drawn");
        let fast = dir.path().join("fast.png");
        image::save_buffer(&fast, &rgb, w, h, image::ColorType::Rgb8).unwrap();
        let fast = std::fs::metadata(&fast).unwrap().len() as f64;
        let ratio = bytes.len() as f64 / fast;
        assert!(ratio < 0.6, "{} bytes against the fast encoding's {fast}: {ratio:.3}", bytes.len());
    }

    /// Up to fifteen series, no two share both line pattern and marker shape.
    #[test]
    fn series_differ_in_pattern_or_marker() {
        let styles: Vec<(Option<(u32, u32)>, usize)> = (0..15).map(|i| (dash_of(i), i % 5)).collect();
        for i in 0..styles.len() {
            assert!(!styles[..i].contains(&styles[i]), "series {i}");
        }
        let shape = |k| marker_points(k, (0, 0));
        assert!((0..5).all(|k| (0..k).all(|j| shape(j) != shape(k))));
    }
}
