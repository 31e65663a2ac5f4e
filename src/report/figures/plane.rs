//! Plane figures: trajectories, obstacles and markers at equal scale.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::element::{Circle as Dot, Polygon as Area2d};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::Axis;
use super::axes::{linear_axis, usable};
use super::clip::{clip_polygon, clip_polyline, Rect};
use super::data::{Extent, Line};
use super::draw::{draw_line, draw_marker, no_data_text, stroke};
use super::err;
use super::labels::{place_labels, Bx, Prefer};
use super::legend::{legend_beside, legend_entries, legend_width, LegendEntry};
use super::render::Figure;
use super::style::{draw_mesh, Coord2, Layout, Styles};
use super::{palette_color, Circle, CircleStyle, MarkerKind, PlaneFigure, NEUTRAL};

/// A closed ring of `n` segments approximating a circle, in data coordinates.
pub(super) fn circle_ring(center: (f64, f64), radius: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            (center.0 + radius * a.cos(), center.1 + radius * a.sin())
        })
        .collect()
}

/// Segments of a circle `radius_px` pixels wide: about 3 px each, so small
/// rings stay cheap and large ones round.
fn ring_segments(radius_px: f64) -> usize {
    ((std::f64::consts::TAU * radius_px / 3.0).ceil() as usize).clamp(12, 360)
}

pub(super) struct PreparedCircle {
    pub(super) center: (f64, f64),
    pub(super) radius: f64,
    pub(super) style: CircleStyle,
    pub(super) color: RGBColor,
}

pub(super) struct PreparedPolygon {
    pub(super) points: Vec<(f64, f64)>,
    pub(super) closed: bool,
    pub(super) dashed: bool,
    pub(super) color: RGBColor,
}

/// A text label: where its point is, the text, where it prefers to go.
pub(super) struct PreparedLabel {
    pub(super) at: (f64, f64),
    pub(super) text: String,
    pub(super) prefer: Prefer,
}

/// A [`PlaneFigure`] with data cleaned and its bounding box computed.
pub(super) struct PreparedPlane {
    pub(super) title: String,
    pub(super) note: Option<String>,
    pub(super) lines: Vec<Line>,
    pub(super) circles: Vec<PreparedCircle>,
    pub(super) polygons: Vec<PreparedPolygon>,
    pub(super) markers: Vec<((f64, f64), MarkerKind, RGBColor)>,
    /// Labels of circles, polygons and markers, in drawing priority.
    pub(super) labels: Vec<PreparedLabel>,
    pub(super) keys: Vec<(String, RGBColor, bool)>,
    pub(super) x: Extent,
    pub(super) y: Extent,
}

fn label_of(l: &Option<String>) -> Option<String> {
    l.clone().filter(|l| !l.trim().is_empty())
}

impl PreparedPlane {
    pub(super) fn new(fig: &PlaneFigure) -> Self {
        let lines: Vec<Line> = fig
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| Line::new(s, i, Some, true))
            .collect();
        let mut labels = Vec::new();
        let usable_circle = |c: &&Circle| {
            usable(c.center.0) && usable(c.center.1) && usable(c.radius) && c.radius > 0.0
        };
        let mut circles = Vec::new();
        for c in fig.circles.iter().filter(usable_circle) {
            if let Some(text) = label_of(&c.label) {
                let at = (c.center.0, c.center.1 + c.radius);
                labels.push(PreparedLabel {
                    at,
                    text,
                    prefer: Prefer::Above,
                });
            }
            circles.push(PreparedCircle {
                center: c.center,
                radius: c.radius,
                style: c.style,
                color: c.color.map_or(NEUTRAL, palette_color),
            });
        }
        let mut polygons = Vec::new();
        for p in &fig.polygons {
            let points: Vec<(f64, f64)> = p
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| usable(x) && usable(y))
                .collect();
            let Some(&top) = points.iter().max_by(|a, b| a.1.total_cmp(&b.1)) else {
                continue;
            };
            if let Some(text) = label_of(&p.label) {
                labels.push(PreparedLabel {
                    at: top,
                    text,
                    prefer: Prefer::Above,
                });
            }
            polygons.push(PreparedPolygon {
                points,
                closed: p.closed,
                dashed: p.dashed,
                color: p.color.map_or(NEUTRAL, palette_color),
            });
        }
        let mut markers = Vec::new();
        for m in fig
            .markers
            .iter()
            .filter(|m| usable(m.at.0) && usable(m.at.1))
        {
            markers.push((m.at, m.kind, m.color.map_or(BLACK, palette_color)));
            if let Some(text) = label_of(&m.label) {
                labels.push(PreparedLabel {
                    at: m.at,
                    text,
                    prefer: Prefer::Beside,
                });
            }
        }
        let keys = fig
            .keys
            .iter()
            .filter(|k| !k.label.trim().is_empty())
            .map(|k| {
                (
                    k.label.clone(),
                    k.color.map_or(NEUTRAL, palette_color),
                    k.dashed,
                )
            })
            .collect();
        let (x, y) = extent(fig, &lines, &circles, &polygons, &markers);
        Self {
            title: fig.title.clone(),
            note: fig.note.clone(),
            lines,
            circles,
            polygons,
            markers,
            labels,
            keys,
            x,
            y,
        }
    }

    /// Data ranges padded and widened so that a plotting area of `pw × ph`
    /// pixels shows x and y at the same scale.
    pub(super) fn equal_aspect_ranges(&self, pw: u32, ph: u32) -> (Range<f64>, Range<f64>) {
        if self.x.is_empty() {
            let half = 0.5 * f64::from(pw.max(1)) / f64::from(ph.max(1));
            return (-half..half, -0.5..0.5);
        }
        let span = (self.x.hi - self.x.lo).max(self.y.hi - self.y.lo);
        let pad = if span > 1e-9 { span * 0.05 } else { 0.5 };
        let (x0, x1) = (self.x.lo - pad, self.x.hi + pad);
        let (y0, y1) = (self.y.lo - pad, self.y.hi + pad);
        let (pw, ph) = (f64::from(pw.max(1)), f64::from(ph.max(1)));
        let per_px = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let (hx, hy) = (per_px * pw / 2.0, per_px * ph / 2.0);
        (cx - hx..cx + hx, cy - hy..cy + hy)
    }
}

/// The box the figure shows: its view when it has one, else everything in it.
fn extent(
    fig: &PlaneFigure,
    lines: &[Line],
    circles: &[PreparedCircle],
    polygons: &[PreparedPolygon],
    markers: &[((f64, f64), MarkerKind, RGBColor)],
) -> (Extent, Extent) {
    let mut x = Extent::EMPTY;
    let mut y = Extent::EMPTY;
    if let Some((x0, x1, y0, y1)) = fig.view.filter(|v| v.0 < v.1 && v.2 < v.3) {
        for (a, b) in [(x0, y0), (x1, y1)] {
            x.add(a);
            y.add(b);
        }
        if !x.is_empty() && !y.is_empty() {
            return (x, y);
        }
    }
    let discs = circles.iter().flat_map(|c| {
        let (cx, cy, r) = (c.center.0, c.center.1, c.radius);
        [(cx - r, cy - r), (cx + r, cy + r)]
    });
    let all = lines
        .iter()
        .flat_map(Line::points)
        .copied()
        .chain(discs)
        .chain(polygons.iter().flat_map(|p| p.points.iter().copied()))
        .chain(markers.iter().map(|m| m.0));
    for (px, py) in all {
        x.add(px);
        y.add(py);
    }
    (x, y)
}

impl Figure for PreparedPlane {
    fn heading(&self) -> (&str, Option<&str>) {
        (&self.title, self.note.as_deref())
    }

    fn draw_framed<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
        st: &Styles,
    ) -> Result<(), String> {
        let kinds: Vec<MarkerKind> = self.markers.iter().map(|m| m.1).collect();
        let legend = legend_entries(&self.lines, &self.keys, &kinds);
        let (layout, xa, ya) = self.layout(area, &legend, st)?;
        let mut chart = layout
            .builder(area)
            .build_cartesian_2d(xa.coord(), ya.coord())
            .map_err(err)?;
        draw_mesh(&mut chart, "x [m]", "y [m]", st)?;
        let rect = Rect {
            x0: xa.range.start,
            x1: xa.range.end,
            y0: ya.range.start,
            y1: ya.range.end,
        };
        let per_px = (rect.x1 - rect.x0) / f64::from(chart.plotting_area().dim_in_pixel().0.max(1));
        let shapes = Shapes { root, rect, st };
        for p in &self.polygons {
            shapes.polygon(&mut chart, p)?;
        }
        for c in &self.circles {
            shapes.circle(&mut chart, c, per_px)?;
        }
        for line in &self.lines {
            let segments = line
                .segments
                .iter()
                .flat_map(|s| clip_polyline(s, &rect))
                .collect();
            let clipped = Line {
                segments,
                ..line.clone()
            };
            draw_line(root, &mut chart, &clipped, st)?;
        }
        for &(at, kind, color) in self.markers.iter().filter(|m| rect.contains(m.0)) {
            draw_marker(root, kind, chart.backend_coord(&at), color, st)?;
        }
        self.draw_labels(root, &chart, &rect, st)?;
        if self.x.is_empty() {
            no_data_text(&mut chart, &xa.range, &ya.range, st)?;
        }
        legend_beside(root, &chart, &legend, st)?;
        Ok(())
    }
}

impl PreparedPlane {
    /// Every label whose point is shown, each in the first free place near
    /// its point inside the plotting area, on a white backing.
    fn draw_labels<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        chart: &ChartContext<'_, DB, Coord2>,
        rect: &Rect,
        st: &Styles,
    ) -> Result<(), String> {
        let font = st.small();
        let mut requests = Vec::new();
        let mut texts = Vec::new();
        for l in self.labels.iter().filter(|l| rect.contains(l.at)) {
            let size = root.estimate_text_size(&l.text, &font).map_err(err)?;
            requests.push((chart.backend_coord(&l.at), size, l.prefer));
            texts.push(l.text.as_str());
        }
        let (bx, by) = chart.plotting_area().get_base_pixel();
        let (pw, ph) = chart.plotting_area().dim_in_pixel();
        let bounds = Bx {
            x0: bx,
            y0: by,
            x1: bx + pw as i32,
            y1: by + ph as i32,
        };
        let spots = place_labels(&requests, st.px(5.0) as i32, bounds, &[]);
        for ((text, req), spot) in texts.iter().zip(&requests).zip(spots) {
            let Some((x, y)) = spot else { continue };
            let (w, h) = (req.1 .0 as i32, req.1 .1 as i32);
            root.draw(&Rectangle::new(
                [(x, y), (x + w, y + h)],
                WHITE.mix(0.75).filled(),
            ))
            .map_err(err)?;
            root.draw_text(text, &font.pos(Pos::new(HPos::Left, VPos::Top)), (x, y))
                .map_err(err)?;
        }
        Ok(())
    }
}

/// Draws shapes cut to the plotted rectangle.
struct Shapes<'r, 's, DB: DrawingBackend> {
    root: &'r DrawingArea<DB, Shift>,
    rect: Rect,
    st: &'s Styles,
}

impl<DB: DrawingBackend> Shapes<'_, '_, DB> {
    /// A closed ring in data coordinates: filled and outlined, outlined, or dashed.
    fn ring(
        &self,
        chart: &mut ChartContext<'_, DB, Coord2>,
        ring: &[(f64, f64)],
        color: RGBColor,
        style: CircleStyle,
    ) -> Result<(), String> {
        if style == CircleStyle::Filled {
            let fill = clip_polygon(ring, &self.rect);
            if fill.len() >= 3 {
                chart
                    .draw_series(std::iter::once(Area2d::new(fill, color.mix(0.25).filled())))
                    .map_err(err)?;
            }
        }
        for piece in clip_polyline(ring, &self.rect) {
            let mut px: Vec<(i32, i32)> = Vec::with_capacity(piece.len());
            for p in &piece {
                let q = chart.backend_coord(p);
                if px.last() != Some(&q) {
                    px.push(q);
                }
            }
            let dash = (style == CircleStyle::Dashed).then(|| dash_for(&px, self.st));
            stroke(self.root, &px, color, dash, self.st.bitmap)?;
        }
        Ok(())
    }

    /// A polygon filled and outlined (or dashed), a polyline stroked, a single point dotted.
    fn polygon(
        &self,
        chart: &mut ChartContext<'_, DB, Coord2>,
        p: &PreparedPolygon,
    ) -> Result<(), String> {
        let closed = p.closed && p.points.len() >= 3;
        if p.points.len() == 1 {
            if self.rect.contains(p.points[0]) {
                chart
                    .draw_series(std::iter::once(Dot::new(p.points[0], 3, p.color.filled())))
                    .map_err(err)?;
            }
            return Ok(());
        }
        let style = match (p.dashed, closed) {
            (true, _) => CircleStyle::Dashed,
            (false, true) => CircleStyle::Filled,
            (false, false) => CircleStyle::Outline,
        };
        let mut ring = p.points.clone();
        if closed {
            ring.push(p.points[0]);
        }
        self.ring(chart, &ring, p.color, style)
    }

    /// A circle filled, outlined or dashed, round at any size.
    fn circle(
        &self,
        chart: &mut ChartContext<'_, DB, Coord2>,
        c: &PreparedCircle,
        per_px: f64,
    ) -> Result<(), String> {
        let (cx, cy, r) = (c.center.0, c.center.1, c.radius);
        let outside = cx + r < self.rect.x0
            || cx - r > self.rect.x1
            || cy + r < self.rect.y0
            || cy - r > self.rect.y1;
        if outside {
            return Ok(());
        }
        let n = ring_segments(r / per_px.max(1e-300));
        self.ring(chart, &circle_ring(c.center, r, n), c.color, c.style)
    }
}

/// Dash and gap lengths for a path of pixels: the usual 7 px on, 5 off, shorter
/// on a small ring so that it still shows a few dashes.
fn dash_for(px: &[(i32, i32)], st: &Styles) -> (u32, u32) {
    let len: f64 = px
        .windows(2)
        .map(|w| f64::from(w[1].0 - w[0].0).hypot(f64::from(w[1].1 - w[0].1)))
        .sum();
    let (on, off) = (st.px(7.0), st.px(5.0));
    let period = f64::from(on + off);
    if len >= 4.0 * period {
        return (on, off);
    }
    let short = (len / 6.0).max(2.0);
    (
        (short * 0.6).round().max(1.0) as u32,
        (short * 0.4).round().max(1.0) as u32,
    )
}

impl PreparedPlane {
    /// The layout and equal-scale axes. The plotting area depends on the y
    /// label width, which depends on the range, which depends on the
    /// plotting area: iterate a few times.
    fn layout<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        legend: &[LegendEntry],
        st: &Styles,
    ) -> Result<(Layout, Axis, Axis), String> {
        let legend_px = legend_width(area, legend, st)?;
        let mut layout = Layout::new(area, &linear_axis(-100.0, 100.0, 4), legend_px, st)?;
        let mut ranges;
        let mut plot_px;
        let mut tries = 0;
        loop {
            let probe = layout
                .builder(area)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(err)?;
            plot_px = probe.plotting_area().dim_in_pixel();
            ranges = self.equal_aspect_ranges(plot_px.0, plot_px.1);
            let ya = linear_axis(ranges.1.start, ranges.1.end, (plot_px.1 / 70).clamp(2, 12));
            let needed = Layout::new(area, &ya, legend_px, st)?;
            tries += 1;
            if needed.y_area <= layout.y_area || tries >= 3 {
                break;
            }
            layout.y_area = needed.y_area;
        }
        let (xr, yr) = ranges;
        let xa = linear_axis(xr.start, xr.end, (plot_px.0 / 90).clamp(2, 14));
        let ya = linear_axis(yr.start, yr.end, (plot_px.1 / 70).clamp(2, 12));
        Ok((layout, xa, ya))
    }
}
