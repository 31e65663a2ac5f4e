use std::path::Path;

use super::axes::{format_power_of_ten, linear_axis, log_axis};
use super::data::{decimate, Line};
use super::plane::PreparedPlane;
use super::*;
use std::collections::HashSet;

use plotters::prelude::{IntoDrawingArea, IntoFont};

const SIZE: (u32, u32) = (900, 560);

/// Asserts both files exist, the PNG has `size` and is not flat, and the
/// SVG is XML whose `<text>` elements include `title`.
fn check_outputs(png: &Path, svg: &Path, size: (u32, u32), title: &str) {
    let decoder = png::Decoder::new(std::fs::File::open(png).expect("png exists"));
    let mut reader = decoder.read_info().expect("png header");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("png frame");
    assert_eq!((info.width, info.height), size);
    let bpp = info.color_type.samples();
    let colours: HashSet<&[u8]> = buf[..info.buffer_size()].chunks(bpp).collect();
    assert!(
        colours.len() > 10,
        "PNG looks flat: {} colours",
        colours.len()
    );

    let text = std::fs::read_to_string(svg).expect("svg exists");
    let doc = roxmltree::Document::parse(&text).expect("SVG is XML");
    let texts: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| n.text().unwrap_or_default().to_string())
        .collect();
    assert!(texts.len() > 3, "few <text> elements: {texts:?}");
    assert!(
        texts.iter().any(|t| t.contains(title)),
        "title missing in {texts:?}"
    );
}

fn wave(n: usize, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let t = i as f64 * 0.05;
            (t, f(t))
        })
        .collect()
}

fn line_chart(log_y: bool) -> LineChart {
    LineChart {
        title: if log_y {
            "Tracking error (log)".into()
        } else {
            "Control force".into()
        },
        x_label: "t [s]".into(),
        y_label: if log_y { "|e| [m]" } else { "u [N]" }.into(),
        series: vec![
            Series::new("agent 0", wave(300, |t| 4.0 * (-t / 3.0).exp() * t.cos())),
            Series::new("agent 1", wave(300, |t| 3.0 * (-t / 5.0).exp() * t.sin())),
            Series::new("reference", wave(300, |t| 0.5 * (-t).exp())).dashed(),
        ],
        log_y,
        hlines: vec![(3.5, "+max force".into()), (-3.5, "−max force".into())],
        note: Some("showing 3 of 200 agents".into()),
    }
}

#[test]
fn line_chart_linear_and_log() {
    let dir = tempfile::tempdir().unwrap();
    for log_y in [false, true] {
        let chart = line_chart(log_y);
        let png = dir.path().join(format!("line_{log_y}.png"));
        let svg = dir.path().join(format!("sub/line_{log_y}.svg"));
        draw_line_chart(&chart, &png, &svg, SIZE).unwrap();
        check_outputs(&png, &svg, SIZE, &chart.title);
        let svg_text = std::fs::read_to_string(&svg).unwrap();
        if log_y {
            assert!(
                svg_text.contains("10⁻"),
                "log axis labels are powers of ten"
            );
            assert!(svg_text.contains("values ≤ 0 drawn at"));
        } else {
            assert!(svg_text.contains("max force"));
        }
        assert!(svg_text.contains("showing 3 of 200 agents"));
        assert!(svg_text.contains("agent 1"), "legend names series");
    }
}

fn plane_figure() -> PlaneFigure {
    let traj = |k: f64| -> Vec<(f64, f64)> {
        (0..300)
            .map(|i| {
                let s = i as f64 / 299.0;
                (-8.0 + 16.0 * s, k + 1.5 * (s * 6.0).sin() * (1.0 - s))
            })
            .collect()
    };
    PlaneFigure {
        title: "Trajectories".into(),
        series: (0..4)
            .map(|k| Series::new(format!("agent {k}"), traj(k as f64 * 1.5 - 2.0)))
            .collect(),
        circles: vec![
            Circle {
                center: (0.0, 0.0),
                radius: 1.0,
                style: CircleStyle::Filled,
                color: None,
                label: Some("obstacle 0".into()),
            },
            Circle {
                center: (0.0, 0.0),
                radius: 1.5,
                style: CircleStyle::Dashed,
                color: None,
                label: None,
            },
            Circle {
                center: (8.0, 0.5),
                radius: 0.6,
                style: CircleStyle::Outline,
                color: Some(2),
                label: Some("goal".into()),
            },
        ],
        polygons: vec![Polygon {
            points: vec![(3.0, -4.0), (5.0, -4.0), (5.5, -2.5), (3.5, -2.0)],
            closed: true,
            color: None,
            ..Default::default()
        }],
        markers: (0..4)
            .flat_map(|k| {
                let y = k as f64 * 1.5 - 2.0;
                [
                    Marker {
                        at: (-8.0, y),
                        kind: MarkerKind::Start,
                        color: Some(k),
                        label: None,
                    },
                    Marker {
                        at: (8.0, y),
                        kind: MarkerKind::End,
                        color: Some(k),
                        label: None,
                    },
                ]
            })
            .collect(),
        note: Some("4 agents".into()),
        ..Default::default()
    }
}

#[test]
fn plane_figure_draws() {
    let dir = tempfile::tempdir().unwrap();
    let fig = plane_figure();
    let png = dir.path().join("plane.png");
    let svg = dir.path().join("plane.svg");
    draw_plane(&fig, &png, &svg, SIZE).unwrap();
    check_outputs(&png, &svg, SIZE, &fig.title);
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    for s in ["x [m]", "y [m]", "agent 3", "obstacle 0", "start", "end"] {
        assert!(svg_text.contains(s), "missing {s}");
    }
}

#[test]
fn plane_ranges_have_equal_scale() {
    let prepared = PreparedPlane::new(&plane_figure());
    for (pw, ph) in [(700, 400), (300, 900), (500, 500)] {
        let (xr, yr) = prepared.equal_aspect_ranges(pw, ph);
        let sx = (xr.end - xr.start) / f64::from(pw);
        let sy = (yr.end - yr.start) / f64::from(ph);
        assert!((sx - sy).abs() < 1e-12 * sx.max(1.0), "{sx} vs {sy}");
        assert!(xr.start <= -8.0 && xr.end >= 8.0);
        assert!(yr.start <= -4.0 && yr.end >= 2.5);
    }
}

#[test]
fn nan_inf_and_empty_data_do_not_panic() {
    let dir = tempfile::tempdir().unwrap();
    let mut bad = wave(200, |t| t.sin());
    bad[10].1 = f64::NAN;
    bad[50].0 = f64::INFINITY;
    bad[51].1 = f64::NEG_INFINITY;
    bad[52] = (f64::NAN, f64::NAN);
    bad[53].1 = 1e300;
    let charts = [
        LineChart {
            title: "NaN".into(),
            series: vec![
                Series::new("bad", bad.clone()),
                Series::new("empty", vec![]),
                Series::new("single", vec![(1.0, 1.0)]),
                Series::new("all nan", vec![(f64::NAN, 1.0); 5]),
            ],
            hlines: vec![(f64::NAN, "nan bound".into())],
            ..Default::default()
        },
        LineChart {
            title: "nothing".into(),
            ..Default::default()
        },
        LineChart {
            title: "zeros on log".into(),
            series: vec![Series::new("zero", vec![(0.0, 0.0), (1.0, 0.0)])],
            log_y: true,
            hlines: vec![(-1.0, "negative bound".into())],
            ..Default::default()
        },
        LineChart {
            title: "constant".into(),
            series: vec![Series::new("c", vec![(2.0, 5.0); 3])],
            log_y: true,
            ..Default::default()
        },
        LineChart {
            title: String::new(),
            series: vec![Series::new("", bad.clone()).dashed()],
            ..Default::default()
        },
    ];
    for (i, chart) in charts.iter().enumerate() {
        let png = dir.path().join(format!("c{i}.png"));
        let svg = dir.path().join(format!("c{i}.svg"));
        draw_line_chart(chart, &png, &svg, SIZE).unwrap();
        assert!(png.exists() && svg.exists());
    }
    let planes = [
        PlaneFigure {
            title: "empty plane".into(),
            series: vec![Series::new("none", vec![])],
            ..Default::default()
        },
        PlaneFigure {
            title: "degenerate".into(),
            series: vec![
                Series::new("still", vec![(1.0, 1.0); 4]),
                Series::new("bad", bad),
            ],
            circles: vec![Circle {
                center: (f64::NAN, 0.0),
                radius: -1.0,
                ..Default::default()
            }],
            polygons: vec![
                Polygon::default(),
                Polygon {
                    points: vec![(0.0, 0.0)],
                    closed: true,
                    color: Some(99),
                    ..Default::default()
                },
            ],
            markers: vec![Marker {
                at: (f64::NAN, 1.0),
                kind: MarkerKind::Ghost,
                color: None,
                label: Some("t = 1 s".into()),
            }],
            note: Some(String::new()),
            ..Default::default()
        },
    ];
    for (i, fig) in planes.iter().enumerate() {
        let png = dir.path().join(format!("p{i}.png"));
        let svg = dir.path().join(format!("p{i}.svg"));
        draw_plane(fig, &png, &svg, (400, 300)).unwrap();
        check_outputs(&png, &svg, (400, 300), &fig.title);
    }
}

#[test]
fn invalid_size_reports_path() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("tiny.png");
    let e =
        draw_line_chart(&line_chart(false), &png, &dir.path().join("t.svg"), (0, 10)).unwrap_err();
    assert!(matches!(e, FigureError::InvalidSize { .. }));
    assert!(e.to_string().contains("tiny.png"), "{e}");
}

#[test]
fn unwritable_path_is_an_error_with_path() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, b"x").unwrap();
    let png = blocker.join("x.png"); // parent is a file
    let e = draw_line_chart(&line_chart(false), &png, &dir.path().join("x.svg"), SIZE).unwrap_err();
    assert!(e.to_string().contains("x.png"), "{e}");
}

#[test]
fn decimation_keeps_extrema_and_bounds() {
    let mut pts: Vec<(f64, f64)> = (0..18_000).map(|i| (i as f64, 0.0)).collect();
    pts[7_777].1 = 10.0;
    pts[12_345].1 = -3.0;
    let d = decimate(&pts, MAX_POINTS_PER_SERIES, false);
    assert!(d.len() <= MAX_POINTS_PER_SERIES, "{}", d.len());
    assert!(d.contains(&(7_777.0, 10.0)) && d.contains(&(12_345.0, -3.0)));
    assert_eq!(d.first(), pts.first());
    assert_eq!(d.last(), pts.last());
    assert!(d.windows(2).all(|w| w[0].0 < w[1].0), "order kept");
    let series = Series::new("long", pts);
    let line = Line::new(&series, 0, Some, true);
    assert!(line.points().count() <= MAX_POINTS_PER_SERIES + 16);
}

#[test]
fn tick_labels() {
    assert_eq!(format_power_of_ten(-3), "10⁻³");
    assert_eq!(format_power_of_ten(12), "10¹²");
    assert_eq!(format_power_of_ten(0), "10⁰");
    let a = linear_axis(-0.07, 1.07, 6);
    assert_eq!(a.step, 0.2);
    let labels: Vec<String> = a.bold.iter().map(|v| a.format(*v)).collect();
    assert_eq!(labels, ["0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
    let big = linear_axis(0.0, 3.0e6, 4);
    assert_eq!(big.format(1.0e6), "1e6");
    let log = log_axis(-7.3, 0.4, 10);
    assert_eq!(log.bold, (-7..=0).map(f64::from).collect::<Vec<_>>());
    let narrow = log_axis(-2.3, -2.1, 10);
    assert!(narrow.bold.len() >= 2, "{:?}", narrow.bold);
}

/// The `(x, y, font-size, text)` of every `<text>` element of an SVG.
fn svg_text_boxes(svg: &str) -> Vec<(f64, f64, f64, String)> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            let num = |a: &str| n.attribute(a).and_then(|v| v.parse().ok()).unwrap_or(0.0);
            let text = n.text().unwrap_or_default().trim().to_string();
            (num("x"), num("y"), num("font-size"), text)
        })
        .collect()
}

/// Width and height of `text` in the bundled font at `size` px.
fn text_size(text: &str, size: f64) -> (u32, u32) {
    assert!(super::render::fonts_ready());
    let mut out = String::new();
    let root = plotters::prelude::SVGBackend::with_string(&mut out, (100, 100)).into_drawing_area();
    root.estimate_text_size(
        text,
        &plotters::style::TextStyle::from((FONT_FAMILY, size).into_font()),
    )
    .unwrap()
}

#[test]
fn time_mark_labels_do_not_overlap() {
    // A resting formation: four marks on one point, two more a pixel apart.
    let dir = tempfile::tempdir().unwrap();
    let mark = |at: (f64, f64), t: u32| Marker {
        at,
        kind: MarkerKind::Mark,
        color: Some(0),
        label: Some(format!("t = {t} s")),
    };
    let mut fig = plane_figure();
    fig.markers = (0..4).map(|k| mark((0.0, 0.0), 10 * k)).collect();
    fig.markers.push(mark((0.01, 0.0), 40));
    fig.markers.push(mark((0.02, 0.01), 50));
    let (png, svg) = (dir.path().join("m.png"), dir.path().join("m.svg"));
    draw_plane(&fig, &png, &svg, SIZE).unwrap();
    let boxes: Vec<(f64, f64, f64, f64)> = svg_text_boxes(&std::fs::read_to_string(&svg).unwrap())
        .into_iter()
        .filter(|b| b.3.starts_with("t = "))
        .map(|(x, y, size, text)| {
            let (w, h) = text_size(&text, size);
            (x, y, x + f64::from(w), y + f64::from(h))
        })
        .collect();
    assert_eq!(boxes.len(), 6, "every label is drawn: {boxes:?}");
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            let overlap = a.0 < b.2 - 0.5 && b.0 < a.2 - 0.5 && a.1 < b.3 - 0.5 && b.1 < a.3 - 0.5;
            assert!(!overlap, "{a:?} overlaps {b:?}");
        }
    }
}

#[test]
fn a_long_caption_is_wrapped_within_the_image() {
    let dir = tempfile::tempdir().unwrap();
    let words: Vec<String> = (0..60).map(|i| format!("word{i}")).collect();
    let mut chart = line_chart(false);
    chart.note = Some(words.join(" "));
    let (png, svg) = (dir.path().join("n.png"), dir.path().join("n.svg"));
    draw_line_chart(&chart, &png, &svg, SIZE).unwrap();
    let lines: Vec<_> = svg_text_boxes(&std::fs::read_to_string(&svg).unwrap())
        .into_iter()
        .filter(|b| b.3.contains("word"))
        .collect();
    let joined: Vec<&str> = lines.iter().flat_map(|l| l.3.split(' ')).collect();
    assert_eq!(joined, words, "every word is written, in order");
    for (x, _, size, text) in &lines {
        let (w, _) = text_size(text, *size);
        assert!(
            *x >= 0.0 && x + f64::from(w) <= f64::from(SIZE.0),
            "{text:?} at x = {x} is {w} px wide, the image {} px",
            SIZE.0
        );
    }
}

#[test]
fn what_lies_outside_the_view_is_not_drawn_and_a_ring_inside_is_whole() {
    let dir = tempfile::tempdir().unwrap();
    let ring = |x: f64| Circle {
        center: (x, 0.0),
        radius: 4.0,
        style: CircleStyle::Dashed,
        color: Some(11),
        label: Some(format!("ring at {x}")),
    };
    let fig = PlaneFigure {
        title: "view".into(),
        circles: vec![ring(100.0), ring(400.0)],
        series: vec![Series::new("", vec![(0.0, 0.0), (500.0, 0.0)])],
        view: Some((80.0, 120.0, -20.0, 20.0)),
        ..Default::default()
    };
    let prepared = PreparedPlane::new(&fig);
    let (xr, yr) = prepared.equal_aspect_ranges(600, 400);
    assert!(xr.start <= 96.0 && xr.end >= 104.0 && yr.start <= -4.0 && yr.end >= 4.0);
    assert!(
        xr.end < 396.0,
        "the view, not the data, sets the range: {xr:?}"
    );
    let (png, svg) = (dir.path().join("v.png"), dir.path().join("v.svg"));
    draw_plane(&fig, &png, &svg, SIZE).unwrap();
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("ring at 100") && !text.contains("ring at 400"));
    // Nothing is drawn right of the plot: the path stops at its edge.
    let doc = roxmltree::Document::parse(&text).unwrap();
    let xs: Vec<f64> = doc
        .descendants()
        .filter(|n| n.has_tag_name("polyline"))
        .filter_map(|n| n.attribute("points"))
        .flat_map(|p| {
            p.split_whitespace()
                .map(|xy| xy.split(',').next().unwrap().parse().unwrap())
        })
        .collect();
    let right = xs.iter().copied().fold(f64::MIN, f64::max);
    assert!(
        right < f64::from(SIZE.0) - 10.0,
        "a line reaches x = {right} px"
    );
}

#[test]
fn a_line_that_jitters_by_a_pixel_is_straightened_and_its_corners_kept() {
    // Right to left with a one-pixel zigzag, then a real corner.
    let mut px: Vec<(i32, i32)> = (0..300).map(|i| (600 - i, 200 + (i % 2))).collect();
    px.extend((1..100).map(|i| (300, 200 + i)));
    let s = super::draw::simplify(&px, 1.0);
    assert_eq!(s.first(), px.first());
    assert_eq!(s.last(), px.last());
    assert!(
        s.len() <= 4,
        "{} of {} points kept: {s:?}",
        s.len(),
        px.len()
    );
    assert!(
        s.iter()
            .any(|p| (p.0 - 301).abs() <= 1 && (p.1 - 200).abs() <= 1),
        "{s:?}"
    );
    for p in &px {
        // Every dropped point lies within a pixel of the simplified line.
        let d = s
            .windows(2)
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let (dx, dy) = (f64::from(b.0 - a.0), f64::from(b.1 - a.1));
                let (qx, qy) = (f64::from(p.0 - a.0), f64::from(p.1 - a.1));
                let t = ((qx * dx + qy * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
                (qx - t * dx).hypot(qy - t * dy)
            })
            .fold(f64::INFINITY, f64::min);
        assert!(d <= 1.0, "{p:?} is {d} px off");
    }
}
