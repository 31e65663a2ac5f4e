//! Drawing primitives: lines, strokes, markers, the "no data" text.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::element::{Circle as Dot, DashedPathElement};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::data::Line;
use super::err;
use super::style::{Coord2, Styles};
use super::{MarkerKind, LINE_WIDTH};

/// Draws one prepared line (all its pieces).
pub(super) fn draw_line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut ChartContext<'_, DB, Coord2>,
    line: &Line,
    st: &Styles,
) -> Result<(), String> {
    let dash = line.dashed.then(|| (st.px(10.0), st.px(6.0)));
    for seg in &line.segments {
        if seg.len() == 1 {
            chart
                .draw_series(std::iter::once(Dot::new(seg[0], 3, line.color.filled())))
                .map_err(err)?;
            continue;
        }
        // Map to pixels here (absolute backend coordinates, which is what
        // `root` uses) and drop repeated pixels.
        let mut px: Vec<(i32, i32)> = Vec::with_capacity(seg.len());
        for p in seg {
            let q = chart.backend_coord(p);
            if px.last() != Some(&q) {
                px.push(q);
            }
        }
        stroke(root, &px, line.color, dash, st.bitmap)?;
    }
    Ok(())
}

/// Strokes a pixel polyline `LINE_WIDTH` wide, solid or dashed `(on, off)`.
///
/// On bitmaps, plotters turns a path wider than 1 px into ONE polygon and
/// fills it; where a noisy line folds back on itself the overlapping parts
/// cancel out and the line looks broken. There the line is drawn as
/// anti-aliased 1 px paths shifted by one pixel instead. SVG gets a real
/// `stroke-width`.
pub(super) fn stroke<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    px: &[(i32, i32)],
    color: RGBColor,
    dash: Option<(u32, u32)>,
    bitmap: bool,
) -> Result<(), String> {
    let offsets: &[(i32, i32)] = if bitmap && LINE_WIDTH > 1 {
        &[(0, 0), (1, 0), (0, 1)]
    } else {
        &[(0, 0)]
    };
    let width = if offsets.len() > 1 { 1 } else { LINE_WIDTH };
    let style = color.stroke_width(width);
    // Plotters' 1 px rasterizer drops pixels of short slanted segments, so a
    // line that jitters by a pixel comes out dotted: straighten it first.
    let simplified;
    let px = if bitmap {
        simplified = simplify(px, 1.0);
        &simplified[..]
    } else {
        px
    };
    for &(dx, dy) in offsets {
        let pts = px.iter().map(move |&(x, y)| (x + dx, y + dy));
        match dash {
            Some((on, off)) => root.draw(&DashedPathElement::new(pts, on, off, style)),
            None => root.draw(&PathElement::new(pts.collect::<Vec<_>>(), style)),
        }
        .map_err(err)?;
    }
    Ok(())
}

/// `px` without the points that lie within `tol` pixels of the line
/// through the points kept around them (Ramer–Douglas–Peucker).
pub(super) fn simplify(px: &[(i32, i32)], tol: f64) -> Vec<(i32, i32)> {
    if px.len() <= 2 {
        return px.to_vec();
    }
    let mut keep = vec![false; px.len()];
    keep[0] = true;
    keep[px.len() - 1] = true;
    let mut stack = vec![(0, px.len() - 1)];
    while let Some((a, b)) = stack.pop() {
        let (pa, pb) = (px[a], px[b]);
        let (dx, dy) = (f64::from(pb.0 - pa.0), f64::from(pb.1 - pa.1));
        let len = dx.hypot(dy);
        let dist = |p: (i32, i32)| {
            let (qx, qy) = (f64::from(p.0 - pa.0), f64::from(p.1 - pa.1));
            if len == 0.0 {
                qx.hypot(qy)
            } else {
                (qx * dy - qy * dx).abs() / len
            }
        };
        let far = (a + 1..b)
            .map(|i| (i, dist(px[i])))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, _)) = far.filter(|f| f.1 > tol) {
            keep[i] = true;
            stack.push((a, i));
            stack.push((i, b));
        }
    }
    px.iter()
        .zip(keep)
        .filter(|(_, k)| *k)
        .map(|(p, _)| *p)
        .collect()
}

/// Draws one marker centred at `at` (absolute pixels).
pub(super) fn draw_marker<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    kind: MarkerKind,
    at: (i32, i32),
    color: RGBColor,
    st: &Styles,
) -> Result<(), String> {
    let r = st.px(6.0) as i32;
    match kind {
        MarkerKind::Start => {
            root.draw(&Dot::new(at, r, WHITE.filled())).map_err(err)?;
            root.draw(&Dot::new(at, r, color.stroke_width(LINE_WIDTH)))
                .map_err(err)
        }
        MarkerKind::End => {
            let s = r - 1;
            root.draw(&Rectangle::new(
                [(at.0 - s, at.1 - s), (at.0 + s, at.1 + s)],
                color.filled(),
            ))
            .map_err(err)
        }
        MarkerKind::Ghost => {
            root.draw(&Dot::new(at, r, color.mix(0.2).filled()))
                .map_err(err)?;
            root.draw(&Dot::new(at, r, color.mix(0.5).stroke_width(1)))
                .map_err(err)
        }
        MarkerKind::Mark => {
            let r = st.px(4.0) as i32;
            root.draw(&Dot::new(at, r + 1, WHITE.filled()))
                .map_err(err)?;
            root.draw(&Dot::new(at, r, color.filled())).map_err(err)
        }
        MarkerKind::Failed => {
            let s = st.px(7.0) as i32;
            for (under, w) in [(true, st.px(6.0)), (false, st.px(3.0))] {
                let c = if under { WHITE } else { color };
                for (a, b) in [((-s, -s), (s, s)), ((-s, s), (s, -s))] {
                    let path = vec![(at.0 + a.0, at.1 + a.1), (at.0 + b.0, at.1 + b.1)];
                    root.draw(&PathElement::new(path, c.stroke_width(w)))
                        .map_err(err)?;
                }
            }
            Ok(())
        }
    }
}

pub(super) fn no_data_text<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Coord2>,
    xr: &Range<f64>,
    yr: &Range<f64>,
    st: &Styles,
) -> Result<(), String> {
    let at = ((xr.start + xr.end) / 2.0, (yr.start + yr.end) / 2.0);
    chart
        .draw_series(std::iter::once(Text::new(
            "no data",
            at,
            st.axis().pos(Pos::new(HPos::Center, VPos::Center)),
        )))
        .map_err(err)?;
    Ok(())
}
