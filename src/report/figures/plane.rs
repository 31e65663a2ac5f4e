//! Plane figures: trajectories, obstacles and markers at equal scale.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::element::{Circle as Dot, Polygon as Area2d};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::Axis;
use super::axes::{linear_axis, usable};
use super::data::{Extent, Line};
use super::draw::{draw_line, draw_marker, no_data_text};
use super::legend::{legend_beside, legend_entries, legend_width, LegendEntry};
use super::render::{err, Figure};
use super::style::{draw_mesh, frame, Coord2, Layout, Styles};
use super::{palette_color, CircleStyle, MarkerKind, PlaneFigure, LINE_WIDTH, NEUTRAL};

/// A closed ring approximating a circle, in data coordinates.
pub(super) fn circle_ring(center: (f64, f64), radius: f64) -> Vec<(f64, f64)> {
    const N: usize = 96;
    (0..=N)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / N as f64;
            (center.0 + radius * a.cos(), center.1 + radius * a.sin())
        })
        .collect()
}

pub(super) struct PreparedCircle {
    pub(super) ring: Vec<(f64, f64)>,
    pub(super) style: CircleStyle,
    pub(super) color: RGBColor,
    pub(super) label: Option<(String, (f64, f64))>,
}

pub(super) struct PreparedPolygon {
    pub(super) points: Vec<(f64, f64)>,
    pub(super) closed: bool,
    pub(super) color: RGBColor,
}

/// A [`PlaneFigure`] with data cleaned and its bounding box computed.
pub(super) struct PreparedPlane {
    pub(super) title: String,
    pub(super) note: Option<String>,
    pub(super) lines: Vec<Line>,
    pub(super) circles: Vec<PreparedCircle>,
    pub(super) polygons: Vec<PreparedPolygon>,
    pub(super) markers: Vec<((f64, f64), MarkerKind, RGBColor)>,
    /// Text beside markers: `(position, text)`.
    pub(super) marker_labels: Vec<((f64, f64), String)>,
    pub(super) x: Extent,
    pub(super) y: Extent,
}

impl PreparedPlane {
    pub(super) fn new(fig: &PlaneFigure) -> Self {
        let lines: Vec<Line> = fig
            .series
            .iter()
            .enumerate()
            .map(|(i, s)| Line::new(s, i, Some, true))
            .collect();
        let circles: Vec<PreparedCircle> = fig
            .circles
            .iter()
            .filter(|c| {
                usable(c.center.0) && usable(c.center.1) && usable(c.radius) && c.radius > 0.0
            })
            .map(|c| PreparedCircle {
                ring: circle_ring(c.center, c.radius),
                style: c.style,
                color: c.color.map_or(NEUTRAL, palette_color),
                label: c
                    .label
                    .clone()
                    .filter(|l| !l.trim().is_empty())
                    .map(|l| (l, (c.center.0, c.center.1 + c.radius))),
            })
            .collect();
        let polygons: Vec<PreparedPolygon> = fig
            .polygons
            .iter()
            .map(|p| PreparedPolygon {
                points: p
                    .points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| usable(x) && usable(y))
                    .collect(),
                closed: p.closed,
                color: p.color.map_or(NEUTRAL, palette_color),
            })
            .filter(|p| !p.points.is_empty())
            .collect();
        let markers: Vec<_> = fig
            .markers
            .iter()
            .filter(|m| usable(m.at.0) && usable(m.at.1))
            .map(|m| (m.at, m.kind, m.color.map_or(BLACK, palette_color)))
            .collect();

        let marker_labels = fig
            .markers
            .iter()
            .filter(|m| usable(m.at.0) && usable(m.at.1))
            .filter_map(|m| m.label.clone().map(|l| (m.at, l)))
            .filter(|(_, l)| !l.trim().is_empty())
            .collect();
        let mut x = Extent::EMPTY;
        let mut y = Extent::EMPTY;
        let all = lines
            .iter()
            .flat_map(Line::points)
            .chain(circles.iter().flat_map(|c| &c.ring))
            .chain(polygons.iter().flat_map(|p| &p.points))
            .chain(markers.iter().map(|m| &m.0));
        for &(px, py) in all {
            x.add(px);
            y.add(py);
        }
        Self {
            title: fig.title.clone(),
            note: fig.note.clone(),
            lines,
            circles,
            polygons,
            markers,
            marker_labels,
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

impl Figure for PreparedPlane {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bitmap: bool,
    ) -> Result<(), String> {
        let st = Styles::new(root.dim_in_pixel(), bitmap);
        let area = frame(root, &self.title, self.note.as_deref(), &st)?;
        let legend = legend_entries(&self.lines, &self.markers);
        let (layout, xa, ya) = self.layout(&area, &legend, &st)?;
        let mut chart = layout
            .builder(&area)
            .build_cartesian_2d(xa.coord(), ya.coord())
            .map_err(err)?;
        draw_mesh(&mut chart, "x [m]", "y [m]", &st)?;
        for p in &self.polygons {
            draw_polygon(&mut chart, p)?;
        }
        for c in &self.circles {
            draw_circle(&mut chart, c, &st)?;
        }
        for line in &self.lines {
            draw_line(root, &mut chart, line, &st)?;
        }
        for &(at, kind, color) in &self.markers {
            draw_marker(root, kind, chart.backend_coord(&at), color, &st)?;
        }
        for (at, label) in &self.marker_labels {
            let text = Text::new(
                label.clone(),
                (st.px(8.0) as i32, -(st.px(4.0) as i32)),
                st.small().pos(Pos::new(HPos::Left, VPos::Bottom)),
            );
            chart
                .draw_series(std::iter::once(EmptyElement::at(*at) + text))
                .map_err(err)?;
        }
        if self.x.is_empty() {
            no_data_text(&mut chart, &xa.range, &ya.range, &st)?;
        }
        legend_beside(root, &chart, &legend, &st)?;
        Ok(())
    }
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

/// A polygon filled and outlined, a polyline stroked, a single point dotted.
fn draw_polygon<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Coord2>,
    p: &PreparedPolygon,
) -> Result<(), String> {
    let outline = p.color.stroke_width(LINE_WIDTH);
    if p.closed && p.points.len() >= 3 {
        chart
            .draw_series(std::iter::once(Area2d::new(
                p.points.clone(),
                p.color.mix(0.25).filled(),
            )))
            .map_err(err)?;
        let mut ring = p.points.clone();
        ring.push(p.points[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(ring, outline)))
            .map_err(err)?;
    } else if p.points.len() == 1 {
        chart
            .draw_series(std::iter::once(Dot::new(p.points[0], 3, p.color.filled())))
            .map_err(err)?;
    } else {
        chart
            .draw_series(std::iter::once(PathElement::new(p.points.clone(), outline)))
            .map_err(err)?;
    }
    Ok(())
}

/// A circle filled, outlined or dashed, with its label above it.
fn draw_circle<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Coord2>,
    c: &PreparedCircle,
    st: &Styles,
) -> Result<(), String> {
    let outline = c.color.stroke_width(LINE_WIDTH);
    match c.style {
        CircleStyle::Filled => {
            chart
                .draw_series(std::iter::once(Area2d::new(
                    c.ring.clone(),
                    c.color.mix(0.25).filled(),
                )))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(c.ring.clone(), outline)))
                .map_err(err)?;
        }
        CircleStyle::Outline => {
            chart
                .draw_series(std::iter::once(PathElement::new(c.ring.clone(), outline)))
                .map_err(err)?;
        }
        CircleStyle::Dashed => {
            chart
                .draw_series(DashedLineSeries::new(
                    c.ring.iter().copied(),
                    st.px(7.0),
                    st.px(5.0),
                    outline,
                ))
                .map_err(err)?;
        }
    }
    if let Some((label, at)) = &c.label {
        let text = Text::new(
            label.clone(),
            (0, -(st.px(3.0) as i32)),
            st.small().pos(Pos::new(HPos::Center, VPos::Bottom)),
        );
        chart
            .draw_series(std::iter::once(EmptyElement::at(*at) + text))
            .map_err(err)?;
    }
    Ok(())
}
