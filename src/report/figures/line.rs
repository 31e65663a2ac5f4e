//! Line charts: quantities over time.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::{linear_axis, log_axis, padded, usable};
use super::data::{Extent, Line};
use super::draw::{draw_line, no_data_text};
use super::err;
use super::legend::{legend_beside, legend_entries, legend_width};
use super::render::Figure;
use super::style::{draw_mesh, Layout, Styles};
use super::{LineChart, LINE_WIDTH, NEUTRAL};

/// A [`LineChart`] with data cleaned, transformed and ranged.
pub(super) struct PreparedLine {
    pub(super) title: String,
    pub(super) x_label: String,
    pub(super) y_label: String,
    pub(super) log: bool,
    pub(super) lines: Vec<Line>,
    /// `(y in plot units, label)`.
    pub(super) hlines: Vec<(f64, String)>,
    pub(super) note: Option<String>,
    pub(super) x: (f64, f64),
    pub(super) y: (f64, f64),
    pub(super) empty: bool,
}

impl PreparedLine {
    pub(super) fn new(chart: &LineChart) -> Self {
        let mut note = chart.note.clone().filter(|n| !n.trim().is_empty());
        let (lines, hlines) = if chart.log_y {
            let (lines, hlines, floor_note) = log_lines(chart);
            if let Some(msg) = floor_note {
                note = Some(match note {
                    Some(n) => format!("{n} · {msg}"),
                    None => msg,
                });
            }
            (lines, hlines)
        } else {
            linear_lines(chart)
        };
        let (x, y, empty) = ranges(&lines, &hlines, chart.log_y);
        Self {
            title: chart.title.clone(),
            x_label: chart.x_label.clone(),
            y_label: chart.y_label.clone(),
            log: chart.log_y,
            lines,
            hlines,
            note,
            x,
            y,
            empty,
        }
    }
}

type Bounds = Vec<(f64, String)>;

/// The chart's lines and bound lines in data units.
fn linear_lines(chart: &LineChart) -> (Vec<Line>, Bounds) {
    let lines = chart
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| Line::new(s, i, Some, false))
        .collect();
    let hlines = chart
        .hlines
        .iter()
        .filter(|(v, _)| usable(*v))
        .cloned()
        .collect();
    (lines, hlines)
}

/// The chart's lines and bound lines in log10 units; values ≤ 0 are drawn a
/// decade below the smallest positive one, and the note returned says so.
fn log_lines(chart: &LineChart) -> (Vec<Line>, Bounds, Option<String>) {
    let mut min_pos = f64::INFINITY;
    let mut clamped = false;
    for &(x, y) in chart.series.iter().flat_map(|s| &s.points) {
        if usable(x) && usable(y) {
            if y > 0.0 {
                min_pos = min_pos.min(y);
            } else {
                clamped = true;
            }
        }
    }
    let floor = if min_pos.is_finite() && min_pos > 1e-249 {
        min_pos / 10.0
    } else {
        1e-12
    };
    let note = clamped.then(|| format!("values ≤ 0 drawn at {floor:.0e}"));
    let lines = chart
        .series
        .iter()
        .enumerate()
        .map(|(i, s)| {
            Line::new(
                s,
                i,
                |(x, y)| (usable(y)).then(|| (x, y.max(floor).log10())),
                false,
            )
        })
        .collect();
    let hlines = chart
        .hlines
        .iter()
        .filter(|(v, _)| usable(*v) && *v > 0.0)
        .map(|(v, l)| (v.log10(), l.clone()))
        .collect();
    (lines, hlines, note)
}

/// Padded x and y ranges of the data and bounds, and whether there is no data.
fn ranges(lines: &[Line], hlines: &Bounds, log_y: bool) -> ((f64, f64), (f64, f64), bool) {
    let mut xe = Extent::EMPTY;
    let mut ye = Extent::EMPTY;
    for &(x, y) in lines.iter().flat_map(Line::points) {
        xe.add(x);
        ye.add(y);
    }
    let empty = xe.is_empty();
    for (y, _) in hlines {
        ye.add(*y);
    }
    let x = if xe.is_empty() {
        (0.0, 1.0)
    } else {
        padded(xe.lo, xe.hi, 0.02)
    };
    let y = if !ye.is_empty() {
        padded(ye.lo, ye.hi, 0.05)
    } else if log_y {
        (-1.0, 0.0)
    } else {
        (0.0, 1.0)
    };
    (x, y, empty)
}

impl Figure for PreparedLine {
    fn heading(&self) -> (&str, Option<&str>) {
        (&self.title, self.note.as_deref())
    }

    fn draw_framed<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
        st: &Styles,
    ) -> Result<(), String> {
        let (w, h) = area.dim_in_pixel();
        let xa = linear_axis(self.x.0, self.x.1, (w / 110).clamp(2, 12));
        let y_ticks = (h / 60).clamp(2, 12);
        let ya = if self.log {
            log_axis(self.y.0, self.y.1, y_ticks)
        } else {
            linear_axis(self.y.0, self.y.1, y_ticks)
        };
        let legend = legend_entries(&self.lines, &[], &[]);
        let layout = Layout::new(area, &ya, legend_width(area, &legend, st)?, st)?;
        let mut chart = layout
            .builder(area)
            .build_cartesian_2d(xa.coord(), ya.coord())
            .map_err(err)?;
        draw_mesh(&mut chart, &self.x_label, &self.y_label, st)?;

        let bound_style = NEUTRAL.stroke_width(LINE_WIDTH);
        for (y, label) in &self.hlines {
            chart
                .draw_series(DashedLineSeries::new(
                    [(xa.range.start, *y), (xa.range.end, *y)],
                    st.px(8.0),
                    st.px(6.0),
                    bound_style,
                ))
                .map_err(err)?;
            if !label.trim().is_empty() {
                let text = Text::new(
                    label.clone(),
                    (-(st.px(6.0) as i32), -(st.px(3.0) as i32)),
                    st.small().pos(Pos::new(HPos::Right, VPos::Bottom)),
                );
                chart
                    .draw_series(std::iter::once(EmptyElement::at((xa.range.end, *y)) + text))
                    .map_err(err)?;
            }
        }

        for line in &self.lines {
            draw_line(root, &mut chart, line, st)?;
        }
        if self.empty {
            no_data_text(&mut chart, &xa.range, &ya.range, st)?;
        }
        legend_beside(root, &chart, &legend, st)?;
        Ok(())
    }
}
