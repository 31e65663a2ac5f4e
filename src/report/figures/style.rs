//! Styles and layout: font sizes, the frame (title, note), the regions around the plot.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use super::axes::Axis;
use super::err;
use super::FONT_FAMILY;

/// Font sizes and spacings scaled to the figure size.
pub(super) struct Styles {
    pub(super) scale: f64,
    /// Drawing on the bitmap backend (see [`stroke`]).
    pub(super) bitmap: bool,
}

impl Styles {
    pub(super) fn new((w, h): (u32, u32), bitmap: bool) -> Self {
        Self {
            scale: (f64::from(w.min(h)) / 600.0).clamp(0.5, 4.0),
            bitmap,
        }
    }

    pub(super) fn px(&self, v: f64) -> u32 {
        (v * self.scale).round().max(1.0) as u32
    }

    pub(super) fn font(&self, size: f64, style: FontStyle, color: RGBColor) -> TextStyle<'static> {
        (FONT_FAMILY, size * self.scale, style)
            .into_font()
            .color(&color)
    }

    pub(super) fn title(&self) -> TextStyle<'static> {
        self.font(24.0, FontStyle::Bold, BLACK)
    }
    pub(super) fn axis(&self) -> TextStyle<'static> {
        self.font(18.0, FontStyle::Normal, BLACK)
    }
    pub(super) fn tick(&self) -> TextStyle<'static> {
        self.font(15.0, FontStyle::Normal, RGBColor(0x33, 0x33, 0x33))
    }
    pub(super) fn legend(&self) -> TextStyle<'static> {
        self.font(15.0, FontStyle::Normal, BLACK)
    }
    /// Width reserved for the line sample in a legend entry.
    pub(super) fn legend_sample_w(&self) -> u32 {
        self.px(34.0)
    }
    /// Padding inside the legend box.
    pub(super) fn legend_pad(&self) -> u32 {
        self.px(8.0)
    }
    /// Gap between plot and legend box.
    pub(super) fn legend_gap(&self) -> u32 {
        self.px(12.0)
    }
    pub(super) fn small(&self) -> TextStyle<'static> {
        self.font(14.0, FontStyle::Normal, RGBColor(0x44, 0x44, 0x44))
    }
}

/// Fills the background, draws title and note (each wrapped to the width),
/// and returns the area left for the chart.
pub(super) fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    note: Option<&str>,
    st: &Styles,
) -> Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(err)?;
    let (w, _) = root.dim_in_pixel();
    let side = st.px(12.0);
    let width = w.saturating_sub(2 * side);
    let mut area = root.clone();
    if !title.trim().is_empty() {
        let font = st.title();
        let lines = wrap_text(root, title, &font, width)?;
        let (_, line_h) = root.estimate_text_size("Ag", &font).map_err(err)?;
        let top = st.px(6.0);
        let head = top + line_h * lines.len() as u32 + st.px(10.0);
        for (i, line) in lines.iter().enumerate() {
            let y = top + line_h * i as u32;
            root.draw_text(
                line,
                &font.pos(Pos::new(HPos::Center, VPos::Top)),
                ((w / 2) as i32, y as i32),
            )
            .map_err(err)?;
        }
        area = area.margin(head, 0, 0, 0);
    }
    if let Some(note) = note.filter(|n| !n.trim().is_empty()) {
        let font = st.small();
        let lines = wrap_text(&area, note, &font, width)?;
        let (_, line_h) = area.estimate_text_size("Ag", &font).map_err(err)?;
        let line_h = line_h + st.px(2.0);
        let foot = line_h * lines.len() as u32 + st.px(10.0);
        let (_, h) = area.dim_in_pixel();
        let (main, footer) = area.split_vertically(h.saturating_sub(foot));
        for (i, line) in lines.iter().enumerate() {
            let y = st.px(5.0) + line_h * i as u32;
            footer
                .draw_text(
                    line,
                    &font.pos(Pos::new(HPos::Left, VPos::Top)),
                    (side as i32, y as i32),
                )
                .map_err(err)?;
        }
        area = main;
    }
    Ok(area)
}

/// `text` broken at spaces into lines at most `width` pixels wide in `font`
/// (a word wider than that gets a line of its own).
pub(super) fn wrap_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    font: &TextStyle<'_>,
    width: u32,
) -> Result<Vec<String>, String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        let (w, _) = area.estimate_text_size(&candidate, font).map_err(err)?;
        if w > width && !line.is_empty() {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = candidate;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    Ok(lines)
}

/// Pixel sizes of the regions around the plotting area.
pub(super) struct Layout {
    pub(super) margin: u32,
    pub(super) margin_right: u32,
    pub(super) x_area: u32,
    pub(super) y_area: u32,
}

impl Layout {
    /// `legend_width` is the legend's width in pixels (0: no legend, see
    /// `legend::legend_width`); a legend is placed right of the plot (outside
    /// it, so it never hides data or bound labels).
    pub(super) fn new<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        y_axis: &Axis,
        legend_width: u32,
        st: &Styles,
    ) -> Result<Self, String> {
        let tick = st.tick();
        let axis = st.axis();
        let (_, tick_h) = area.estimate_text_size("0", &tick).map_err(err)?;
        let (_, axis_h) = area.estimate_text_size("x", &axis).map_err(err)?;
        let mut widest = 0;
        for v in &y_axis.bold {
            let (w, _) = area
                .estimate_text_size(&y_axis.format(*v), &tick)
                .map_err(err)?;
            widest = widest.max(w);
        }
        let margin_right = if legend_width == 0 {
            st.px(24.0)
        } else {
            legend_width + st.legend_gap() + st.px(10.0)
        };
        Ok(Self {
            margin: st.px(10.0),
            margin_right,
            x_area: tick_h + axis_h + st.px(22.0),
            y_area: widest + axis_h + st.px(22.0),
        })
    }

    pub(super) fn builder<'a, 'b, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'a, 'b, DB> {
        let mut b = ChartBuilder::on(area);
        b.margin(self.margin)
            .margin_right(self.margin_right)
            .x_label_area_size(self.x_area)
            .y_label_area_size(self.y_area);
        b
    }
}

pub(super) type Coord2 = Cartesian2d<Axis, Axis>;

pub(super) fn draw_mesh<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Coord2>,
    x_desc: &str,
    y_desc: &str,
    st: &Styles,
) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(st.tick())
        .axis_desc_style(st.axis())
        .bold_line_style(BLACK.mix(0.16))
        .light_line_style(BLACK.mix(0.05))
        .axis_style(BLACK.mix(0.75))
        .draw()
        .map_err(err)
}
