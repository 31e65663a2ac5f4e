//! The legend box, drawn by hand right of the plot.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::Line;
use super::draw::{draw_marker, stroke};
use super::err;
use super::style::{Coord2, Styles};
use super::MarkerKind;

/// Legends list at most this many entries; the rest is summarised.
pub(super) const MAX_LEGEND_ENTRIES: usize = 20;

/// What a legend entry shows left of its text.
pub(super) enum LegendKey {
    Line { color: RGBColor, dashed: bool },
    Marker(MarkerKind),
    Nothing,
}

pub(super) struct LegendEntry {
    pub(super) label: String,
    pub(super) key: LegendKey,
}

/// Legend entries: labelled lines (at most [`MAX_LEGEND_ENTRIES`], then a
/// "+N more" line), then `keys` (`(label, colour, dashed)`), then one entry
/// per marker kind present.
pub(super) fn legend_entries(
    lines: &[Line],
    keys: &[(String, RGBColor, bool)],
    markers: &[MarkerKind],
) -> Vec<LegendEntry> {
    let labelled: Vec<&Line> = lines.iter().filter(|l| !l.label.is_empty()).collect();
    let mut out: Vec<LegendEntry> = labelled
        .iter()
        .take(MAX_LEGEND_ENTRIES)
        .map(|l| LegendEntry {
            label: if l.segments.is_empty() {
                // Keep empty series listed so the reader sees they exist.
                format!("{} (no data)", l.label)
            } else {
                l.label.clone()
            },
            key: LegendKey::Line {
                color: l.color,
                dashed: l.dashed,
            },
        })
        .collect();
    if labelled.len() > MAX_LEGEND_ENTRIES {
        out.push(LegendEntry {
            label: format!("+{} more", labelled.len() - MAX_LEGEND_ENTRIES),
            key: LegendKey::Nothing,
        });
    }
    out.extend(keys.iter().map(|(label, color, dashed)| LegendEntry {
        label: label.clone(),
        key: LegendKey::Line {
            color: *color,
            dashed: *dashed,
        },
    }));
    for (kind, name) in [
        (MarkerKind::Start, "start"),
        (MarkerKind::End, "end"),
        (MarkerKind::Mark, "position at a time mark"),
        (MarkerKind::Ghost, "desired point"),
        (MarkerKind::Failed, "failed"),
    ] {
        if markers.contains(&kind) {
            out.push(LegendEntry {
                label: name.to_string(),
                key: LegendKey::Marker(kind),
            });
        }
    }
    out
}

/// Width of the legend box for `entries` (0 if there are none).
pub(super) fn legend_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    st: &Styles,
) -> Result<u32, String> {
    if entries.is_empty() {
        return Ok(0);
    }
    let mut widest = 0;
    for e in entries {
        let (w, _) = area
            .estimate_text_size(&e.label, &st.legend())
            .map_err(err)?;
        widest = widest.max(w);
    }
    Ok(widest + st.legend_sample_w() + 3 * st.legend_pad())
}

/// Draws the legend box with its top-left corner at `at` (absolute pixels).
///
/// Drawn by hand instead of with plotters' series labels, which can only be
/// placed inside the plotting area, where they hide data or bound labels.
pub(super) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    entries: &[LegendEntry],
    st: &Styles,
) -> Result<(), String> {
    if entries.is_empty() {
        return Ok(());
    }
    let font = st.legend();
    let (_, text_h) = root.estimate_text_size("Ag", &font).map_err(err)?;
    let row = (text_h + st.px(7.0)) as i32;
    let pad = st.legend_pad() as i32;
    let w = legend_width(root, entries, st)? as i32;
    let h = row * entries.len() as i32 + pad * 2 - st.px(7.0) as i32;
    let (x0, y0) = at;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        WHITE.filled(),
    ))
    .map_err(err)?;
    root.draw(&Rectangle::new(
        [(x0, y0), (x0 + w, y0 + h)],
        BLACK.mix(0.45).stroke_width(1),
    ))
    .map_err(err)?;
    let sample_w = st.legend_sample_w() as i32;
    let text_x = x0 + pad + sample_w + pad;
    for (i, e) in entries.iter().enumerate() {
        let top = y0 + pad + row * i as i32;
        let mid = top + text_h as i32 / 2;
        match e.key {
            LegendKey::Line { color, dashed } => {
                let dash = dashed.then(|| (st.px(7.0), st.px(4.0)));
                stroke(
                    root,
                    &[(x0 + pad, mid), (x0 + pad + sample_w, mid)],
                    color,
                    dash,
                    st.bitmap,
                )?;
            }
            LegendKey::Marker(kind) => {
                draw_marker(root, kind, (x0 + pad + sample_w / 2, mid), BLACK, st)?;
            }
            LegendKey::Nothing => {}
        }
        root.draw_text(
            &e.label,
            &font.pos(Pos::new(HPos::Left, VPos::Center)),
            (text_x, mid),
        )
        .map_err(err)?;
    }
    Ok(())
}

/// Draws the legend right of the chart's plotting area, top-aligned.
pub(super) fn legend_beside<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Coord2>,
    entries: &[LegendEntry],
    st: &Styles,
) -> Result<(), String> {
    let (bx, by) = chart.plotting_area().get_base_pixel();
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    draw_legend(root, (bx + (pw + st.legend_gap()) as i32, by), entries, st)
}
