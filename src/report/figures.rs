//! Static figures (PNG + SVG) for `nsbsim report`.
//!
//! Two figure kinds are offered:
//!
//! * [`LineChart`] drawn by [`draw_line_chart`]: quantities over time (errors,
//!   forces, distances), optionally with a logarithmic y axis and horizontal
//!   bound lines such as `±max_force` or `safe_distance`.
//! * [`PlaneFigure`] drawn by [`draw_plane`]: agent trajectories in the x-y
//!   plane with equal aspect ratio, obstacles (circles and polygons in their
//!   true shape) and start/end markers.
//!
//! Every call writes the same figure twice: once as PNG (bitmap backend) and
//! once as SVG. Text is rendered with the DejaVu Sans font that is bundled in
//! the binary (crate `dejavu`), registered with plotters' `ab_glyph` support,
//! so no system font library is used at build or run time.
//!
//! Input data is never trusted: non-finite points are skipped (they split a
//! line into separate pieces), empty series are allowed, degenerate ranges are
//! widened, and any panic inside plotters is turned into a [`FigureError`].
//! Series with more than [`MAX_POINTS_PER_SERIES`] points are decimated while
//! drawing, keeping the extrema of every bucket so peaks stay visible.

use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::ranged1d::{KeyPointHint, NoDefaultFormatting, Ranged, ValueFormatter};
use plotters::coord::Shift;
use plotters::element::{Circle as Dot, DashedPathElement, Polygon as Area2d};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{register_font, FontStyle};

/// Font family name under which the bundled font is registered.
///
/// `sans-serif` is used so that SVG viewers, which resolve the family name
/// themselves, fall back to their own sans-serif face.
const FONT_FAMILY: &str = "sans-serif";

/// Largest number of points drawn per series; longer series are decimated
/// with min/max preservation per bucket.
pub const MAX_POINTS_PER_SERIES: usize = 2000;

/// Stroke width of data lines in pixels.
const LINE_WIDTH: u32 = 2;

/// Colour-blind-friendly palette (Okabe–Ito, completed with three colours of
/// Paul Tol's "muted" scheme), then three annotation colours (indices 10..13:
/// dark red, mid grey, dark grey) that no data series gets by default when
/// at most ten are drawn. Indexed by [`Series::color`] and friends, cycled
/// modulo its length.
pub const PALETTE: [(u8, u8, u8); 13] = [
    (0x00, 0x72, 0xB2), // blue
    (0xD5, 0x5E, 0x00), // vermillion
    (0x00, 0x9E, 0x73), // bluish green
    (0xCC, 0x79, 0xA7), // reddish purple
    (0xE6, 0x9F, 0x00), // orange
    (0x56, 0xB4, 0xE9), // sky blue
    (0x00, 0x00, 0x00), // black
    (0x88, 0x22, 0x55), // wine
    (0x99, 0x99, 0x33), // olive
    (0x33, 0x22, 0x88), // indigo
    (0xA5, 0x00, 0x26), // dark red (annotations)
    (0x8C, 0x8C, 0x8C), // mid grey (annotations)
    (0x3A, 0x3A, 0x3A), // dark grey (annotations)
];

/// Colour of palette entry `index` (cycled).
pub fn palette_color(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Neutral colour for obstacles and bounds without an explicit colour.
const NEUTRAL: RGBColor = RGBColor(0x55, 0x55, 0x55);

/// Error while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum FigureError {
    /// The requested pixel size is unusable.
    #[error("figure {path}: invalid size {width}x{height} (each side must be 64..=16384 px)")]
    InvalidSize {
        /// Output file concerned.
        path: PathBuf,
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// The parent directory of an output file could not be created.
    #[error("figure {path}: cannot create parent directory: {source}")]
    CreateDir {
        /// Output file concerned.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The bundled font could not be registered with plotters.
    #[error("figure {path}: the bundled DejaVu Sans font could not be loaded")]
    Font {
        /// Output file concerned.
        path: PathBuf,
    },
    /// Plotters failed while drawing or writing the file.
    #[error("figure {path}: drawing failed: {message}")]
    Draw {
        /// Output file concerned.
        path: PathBuf,
        /// Message of the plotters error (or panic).
        message: String,
    },
}

/// One line of a chart: a time series of a [`LineChart`] or a trajectory of a
/// [`PlaneFigure`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Series {
    /// Legend text; an empty label gives no legend entry.
    pub label: String,
    /// Points `(x, y)` in drawing order; non-finite points are skipped and
    /// split the line.
    pub points: Vec<(f64, f64)>,
    /// Palette index ([`PALETTE`]); `None` uses the series' position.
    pub color: Option<usize>,
    /// Draw the line dashed.
    pub dashed: bool,
}

impl Series {
    /// Solid series with the default colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            color: None,
            dashed: false,
        }
    }

    /// Sets the palette index.
    pub fn with_color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    /// Makes the line dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// A chart of one or more series over a common x axis.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LineChart {
    /// Title drawn above the chart.
    pub title: String,
    /// X axis description including the unit, e.g. `"t [s]"`.
    pub x_label: String,
    /// Y axis description including the unit, e.g. `"|u| [N]"`.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Logarithmic y axis; values `<= 0` are drawn at a floor one decade below
    /// the smallest positive value (`1e-12` if there is none), and the figure
    /// says so.
    pub log_y: bool,
    /// Horizontal dashed lines with a label, e.g. `(max_force, "max force")`.
    /// With `log_y`, lines at values `<= 0` are omitted.
    pub hlines: Vec<(f64, String)>,
    /// Free text drawn under the chart, e.g. `"showing 12 of 200 agents"`.
    pub note: Option<String>,
}

/// How a [`Circle`] is drawn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum CircleStyle {
    /// Translucent fill plus solid outline (obstacles).
    #[default]
    Filled,
    /// Solid outline only.
    Outline,
    /// Dashed outline (safety margins, sensing radii).
    Dashed,
}

/// A circle in plane coordinates (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Circle {
    /// Centre `(x, y)`.
    pub center: (f64, f64),
    /// Radius; non-positive or non-finite circles are skipped.
    pub radius: f64,
    /// Fill/outline style.
    pub style: CircleStyle,
    /// Palette index; `None` draws neutral grey.
    pub color: Option<usize>,
    /// Text drawn just above the circle.
    pub label: Option<String>,
}

/// A polygon or polyline in plane coordinates (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Polygon {
    /// Vertices in order.
    pub points: Vec<(f64, f64)>,
    /// Closed polygons are filled translucently and outlined; open ones are
    /// drawn as a polyline (walls).
    pub closed: bool,
    /// Palette index; `None` draws neutral grey.
    pub color: Option<usize>,
}

/// Kind of a [`Marker`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum MarkerKind {
    /// Hollow circle.
    #[default]
    Start,
    /// Filled square.
    End,
    /// Faint filled circle (e.g. an intermediate or reference position).
    Ghost,
}

/// A point marker of fixed pixel size.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Marker {
    /// Position `(x, y)`.
    pub at: (f64, f64),
    /// Marker shape.
    pub kind: MarkerKind,
    /// Palette index; `None` draws black.
    pub color: Option<usize>,
}

/// Trajectories and obstacles in the x-y plane, drawn with equal aspect ratio
/// and axes `x [m]` / `y [m]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlaneFigure {
    /// Title drawn above the figure.
    pub title: String,
    /// Trajectories, points are `(x, y)`; labels name the agents in the legend.
    pub series: Vec<Series>,
    /// Circular obstacles, margins, goal regions.
    pub circles: Vec<Circle>,
    /// Obstacles in their true shape.
    pub polygons: Vec<Polygon>,
    /// Start/end/ghost markers.
    pub markers: Vec<Marker>,
    /// Free text drawn under the figure.
    pub note: Option<String>,
}

// ---------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------

/// Draws `chart` to `png_path` and `svg_path` (same figure, `size` in pixels).
///
/// Parent directories are created. Never panics on bad data.
pub fn draw_line_chart(
    chart: &LineChart,
    png_path: &Path,
    svg_path: &Path,
    size: (u32, u32),
) -> Result<(), FigureError> {
    render_both(png_path, svg_path, size, &PreparedLine::new(chart))
}

/// Draws `fig` to `png_path` and `svg_path` (same figure, `size` in pixels).
///
/// One metre in x is as long on screen as one metre in y. Parent directories
/// are created. Never panics on bad data.
pub fn draw_plane(
    fig: &PlaneFigure,
    png_path: &Path,
    svg_path: &Path,
    size: (u32, u32),
) -> Result<(), FigureError> {
    render_both(png_path, svg_path, size, &PreparedPlane::new(fig))
}

// ---------------------------------------------------------------------------
// Backends, fonts, errors
// ---------------------------------------------------------------------------

/// Registers the bundled font once; returns whether it is usable.
fn fonts_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font(FONT_FAMILY, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    })
}

/// A prepared figure that can be drawn on any plotters backend (a trait,
/// because closures cannot be generic over the backend type).
trait Figure {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bitmap: bool,
    ) -> Result<(), String>;
}

fn render_both<F: Figure>(
    png_path: &Path,
    svg_path: &Path,
    size: (u32, u32),
    fig: &F,
) -> Result<(), FigureError> {
    for path in [png_path, svg_path] {
        check_target(path, size)?;
    }
    run_guarded(png_path, || {
        let root = BitMapBackend::new(png_path, size).into_drawing_area();
        fig.draw(&root, true)?;
        root.present().map_err(err)
    })?;
    run_guarded(svg_path, || {
        let root = SVGBackend::new(svg_path, size).into_drawing_area();
        fig.draw(&root, false)?;
        root.present().map_err(err)
    })
}

fn check_target(path: &Path, (width, height): (u32, u32)) -> Result<(), FigureError> {
    let valid = 64..=16384;
    if !valid.contains(&width) || !valid.contains(&height) {
        return Err(FigureError::InvalidSize {
            path: path.to_path_buf(),
            width,
            height,
        });
    }
    if !fonts_ready() {
        return Err(FigureError::Font {
            path: path.to_path_buf(),
        });
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| FigureError::CreateDir {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

/// Runs `f`, turning both its error and any panic into [`FigureError::Draw`].
fn run_guarded(path: &Path, f: impl FnOnce() -> Result<(), String>) -> Result<(), FigureError> {
    let message = match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => return Ok(()),
        Ok(Err(message)) => message,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".to_string());
            format!("plotters panicked: {what}")
        }
    };
    Err(FigureError::Draw {
        path: path.to_path_buf(),
        message,
    })
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

// ---------------------------------------------------------------------------
// Styles and layout
// ---------------------------------------------------------------------------

/// Font sizes and spacings scaled to the figure size.
struct Styles {
    scale: f64,
    /// Drawing on the bitmap backend (see [`stroke`]).
    bitmap: bool,
}

impl Styles {
    fn new((w, h): (u32, u32), bitmap: bool) -> Self {
        Self {
            scale: (f64::from(w.min(h)) / 600.0).clamp(0.5, 4.0),
            bitmap,
        }
    }

    fn px(&self, v: f64) -> u32 {
        (v * self.scale).round().max(1.0) as u32
    }

    fn font(&self, size: f64, style: FontStyle, color: RGBColor) -> TextStyle<'static> {
        (FONT_FAMILY, size * self.scale, style)
            .into_font()
            .color(&color)
    }

    fn title(&self) -> TextStyle<'static> {
        self.font(24.0, FontStyle::Bold, BLACK)
    }
    fn axis(&self) -> TextStyle<'static> {
        self.font(18.0, FontStyle::Normal, BLACK)
    }
    fn tick(&self) -> TextStyle<'static> {
        self.font(15.0, FontStyle::Normal, RGBColor(0x33, 0x33, 0x33))
    }
    fn legend(&self) -> TextStyle<'static> {
        self.font(15.0, FontStyle::Normal, BLACK)
    }
    /// Width reserved for the line sample in a legend entry.
    fn legend_sample_w(&self) -> u32 {
        self.px(34.0)
    }
    /// Padding inside the legend box.
    fn legend_pad(&self) -> u32 {
        self.px(8.0)
    }
    /// Gap between plot and legend box.
    fn legend_gap(&self) -> u32 {
        self.px(12.0)
    }
    fn small(&self) -> TextStyle<'static> {
        self.font(14.0, FontStyle::Normal, RGBColor(0x44, 0x44, 0x44))
    }
}

/// Fills the background, draws title and note, and returns the area left
/// for the chart.
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    note: Option<&str>,
    st: &Styles,
) -> Result<DrawingArea<DB, Shift>, String> {
    root.fill(&WHITE).map_err(err)?;
    let mut area = if title.trim().is_empty() {
        root.clone()
    } else {
        root.margin(st.px(6.0), 0, 0, 0)
            .titled(title, st.title())
            .map_err(err)?
    };
    if let Some(note) = note.filter(|n| !n.trim().is_empty()) {
        let font = st.small();
        let (_, text_h) = area.estimate_text_size(note, &font).map_err(err)?;
        let foot = text_h + st.px(10.0);
        let (_, h) = area.dim_in_pixel();
        let (main, footer) = area.split_vertically(h.saturating_sub(foot));
        footer
            .draw_text(
                note,
                &font.pos(Pos::new(HPos::Left, VPos::Center)),
                (st.px(12.0) as i32, (foot / 2) as i32),
            )
            .map_err(err)?;
        area = main;
    }
    Ok(area)
}

/// Pixel sizes of the regions around the plotting area.
struct Layout {
    margin: u32,
    margin_right: u32,
    x_area: u32,
    y_area: u32,
}

impl Layout {
    /// `legend` lists the legend entries; a legend is placed right of the
    /// plot (outside it, so it never hides data or bound labels).
    fn new<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        y_axis: &Axis,
        legend: &[LegendEntry],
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
        let margin_right = if legend.is_empty() {
            st.px(24.0)
        } else {
            legend_width(area, legend, st)? + st.legend_gap() + st.px(10.0)
        };
        Ok(Self {
            margin: st.px(10.0),
            margin_right,
            x_area: tick_h + axis_h + st.px(22.0),
            y_area: widest + axis_h + st.px(22.0),
        })
    }

    fn builder<'a, 'b, DB: DrawingBackend>(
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

type Coord2 = Cartesian2d<Axis, Axis>;

fn draw_mesh<'a, DB: DrawingBackend + 'a>(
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

/// Legends list at most this many entries; the rest is summarised.
const MAX_LEGEND_ENTRIES: usize = 20;

/// What a legend entry shows left of its text.
enum LegendKey {
    Line { color: RGBColor, dashed: bool },
    Marker(MarkerKind),
    Nothing,
}

struct LegendEntry {
    label: String,
    key: LegendKey,
}

/// Legend entries: labelled lines (at most [`MAX_LEGEND_ENTRIES`], then a
/// "+N more" line), then one entry per marker kind present.
fn legend_entries(
    lines: &[Line],
    markers: &[((f64, f64), MarkerKind, RGBColor)],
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
    for (kind, name) in [
        (MarkerKind::Start, "start"),
        (MarkerKind::End, "end"),
        (MarkerKind::Ghost, "desired point"),
    ] {
        if markers.iter().any(|m| m.1 == kind) {
            out.push(LegendEntry {
                label: name.to_string(),
                key: LegendKey::Marker(kind),
            });
        }
    }
    out
}

/// Width of the legend box for `entries` (0 if there are none).
fn legend_width<DB: DrawingBackend>(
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
fn draw_legend<DB: DrawingBackend>(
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
fn legend_beside<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &ChartContext<'_, DB, Coord2>,
    entries: &[LegendEntry],
    st: &Styles,
) -> Result<(), String> {
    let (bx, by) = chart.plotting_area().get_base_pixel();
    let (pw, _) = chart.plotting_area().dim_in_pixel();
    draw_legend(root, (bx + (pw + st.legend_gap()) as i32, by), entries, st)
}

/// Draws one prepared line (all its pieces).
fn draw_line<DB: DrawingBackend>(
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
fn stroke<DB: DrawingBackend>(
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

/// Draws one marker centred at `at` (absolute pixels).
fn draw_marker<DB: DrawingBackend>(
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
    }
}

fn no_data_text<'a, DB: DrawingBackend + 'a>(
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

// ---------------------------------------------------------------------------
// Axes: ranges, ticks and tick labels
// ---------------------------------------------------------------------------

/// One axis: range, tick positions and how to print them. For a log axis all
/// values are log10 of the data.
///
/// It is its own plotters coordinate (instead of `WithKeyPoints<RangedCoordf64>`,
/// which loses the value formatter plotters needs for the mesh).
#[derive(Clone)]
struct Axis {
    range: Range<f64>,
    bold: Vec<f64>,
    light: Vec<f64>,
    step: f64,
    log: bool,
}

impl Ranged for Axis {
    type FormatOption = NoDefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let span = self.range.end - self.range.start;
        let t = if span > 0.0 {
            (v - self.range.start) / span
        } else {
            0.5
        };
        // Clamp far-away values so the integer conversion stays sane.
        let t = if t.is_finite() {
            t.clamp(-10.0, 11.0)
        } else {
            0.5
        };
        let len = f64::from(limit.1 - limit.0);
        limit.0 + (len * t + 1e-3).floor() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.light.clone()
        } else {
            self.bold.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.range.clone()
    }
}

impl ValueFormatter<f64> for Axis {
    fn format_ext(&self, value: &f64) -> String {
        self.format(*value)
    }
}

impl Axis {
    fn coord(&self) -> Axis {
        self.clone()
    }

    fn format(&self, v: f64) -> String {
        if self.log {
            format_power_of_ten(v.round() as i32)
        } else {
            let max_abs = self.range.start.abs().max(self.range.end.abs());
            format_linear(v, self.step, max_abs)
        }
    }
}

/// Largest |value| accepted; beyond this, arithmetic on ranges overflows.
const MAX_ABS: f64 = 1e250;

fn usable(v: f64) -> bool {
    v.is_finite() && v.abs() < MAX_ABS
}

/// `lo..hi` widened by `frac` of its span on each side; degenerate or
/// non-finite ranges become a sensible non-empty range.
fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    if !(usable(lo) && usable(hi)) || lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    if span <= mag * 1e-9 || span < 1e-200 {
        let pad = if mag > 1e-200 { mag * 0.1 } else { 0.5 };
        return (lo - pad, hi + pad);
    }
    (lo - span * frac, hi + span * frac)
}

/// Step 1, 2 or 5 × 10^k giving at most `max_ticks` intervals over `span`.
fn nice_step(span: f64, max_ticks: u32) -> f64 {
    let raw = span / f64::from(max_ticks.max(1));
    let mag = 10f64.powf((raw.log10() + 1e-9).floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag)
}

fn linear_axis(lo: f64, hi: f64, max_ticks: u32) -> Axis {
    let step = nice_step(hi - lo, max_ticks);
    let mantissa = (step / 10f64.powf((step.log10() + 1e-9).floor())).round();
    let sub = if mantissa == 2.0 { 4.0 } else { 5.0 };
    let minor = step / sub;
    let ticks = |s: f64| {
        let first = (lo / s - 1e-9).ceil() as i64;
        let last = (hi / s + 1e-9).floor() as i64;
        (first..=last).map(move |k| (k, k as f64 * s))
    };
    let bold: Vec<f64> = ticks(step).map(|(_, v)| v).collect();
    let light = ticks(minor)
        .filter(|(k, _)| k.rem_euclid(sub as i64) != 0)
        .map(|(_, v)| v)
        .collect();
    Axis {
        range: lo..hi,
        bold,
        light,
        step,
        log: false,
    }
}

/// Log axis over `lo..hi` (log10 units): ticks at powers of ten, minor ticks
/// at 2..9 × 10^k when few decades are shown.
fn log_axis(lo: f64, hi: f64, max_ticks: u32) -> Axis {
    let (mut lo, mut hi) = (lo, hi);
    if hi.floor() - lo.ceil() < 1.0 {
        // Fewer than two decades inside: snap out so at least two are labelled.
        lo = (lo + 1e-9).floor();
        hi = (hi - 1e-9).ceil();
        if hi - lo < 1.0 {
            hi = lo + 1.0;
        }
    }
    let first = (lo - 1e-9).ceil() as i64;
    let last = (hi + 1e-9).floor() as i64;
    let decades = (last - first).max(1);
    let every = ((decades as f64) / f64::from(max_ticks.max(1)))
        .ceil()
        .max(1.0) as i64;
    let bold = (first..=last)
        .filter(|n| n.rem_euclid(every) == 0)
        .map(|n| n as f64)
        .collect();
    let mut light = Vec::new();
    if every == 1 && decades <= 12 {
        for n in (first - 1)..=last {
            for m in 2..=9 {
                let v = n as f64 + f64::from(m).log10();
                if v > lo && v < hi {
                    light.push(v);
                }
            }
        }
    }
    Axis {
        range: lo..hi,
        bold,
        light,
        step: 1.0,
        log: true,
    }
}

/// `10` followed by the exponent in superscript digits, e.g. `10⁻³`.
fn format_power_of_ten(exp: i32) -> String {
    const SUP: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if exp < 0 {
        s.push('⁻');
    }
    for c in exp.unsigned_abs().to_string().chars() {
        s.push(SUP[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// Tick label with as many decimals as the step needs; scientific notation
/// for very large or very small magnitudes.
fn format_linear(v: f64, step: f64, max_abs: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".to_string();
    }
    let step_exp = (step.log10() + 1e-9).floor();
    if !(1e-3..1e5).contains(&max_abs) {
        let v_exp = (v.abs().log10() + 1e-9).floor();
        let decimals = (v_exp - step_exp).clamp(0.0, 6.0) as usize;
        format!("{v:.decimals$e}")
    } else {
        let decimals = (-step_exp).clamp(0.0, 12.0) as usize;
        format!("{v:.decimals$}")
    }
}

// ---------------------------------------------------------------------------
// Data preparation
// ---------------------------------------------------------------------------

/// A series ready to draw: finite pieces, decimated, colour resolved.
struct Line {
    label: String,
    segments: Vec<Vec<(f64, f64)>>,
    color: RGBColor,
    dashed: bool,
}

impl Line {
    /// Splits `series` at unusable points (after `map`, which may reject or
    /// transform a point) and decimates long pieces.
    fn new(
        series: &Series,
        index: usize,
        map: impl Fn((f64, f64)) -> Option<(f64, f64)>,
        keep_x_extrema: bool,
    ) -> Self {
        let mut segments = Vec::new();
        let mut current = Vec::new();
        for &p in &series.points {
            match map(p).filter(|&(x, y)| usable(x) && usable(y)) {
                Some(q) => current.push(q),
                None => {
                    if !current.is_empty() {
                        segments.push(std::mem::take(&mut current));
                    }
                }
            }
        }
        if !current.is_empty() {
            segments.push(current);
        }
        let total: usize = segments.iter().map(Vec::len).sum();
        if total > MAX_POINTS_PER_SERIES {
            for seg in &mut segments {
                let budget = (MAX_POINTS_PER_SERIES * seg.len() / total).max(16);
                *seg = decimate(seg, budget, keep_x_extrema);
            }
        }
        Self {
            label: series.label.trim().to_string(),
            segments,
            color: palette_color(series.color.unwrap_or(index)),
            dashed: series.dashed,
        }
    }

    fn points(&self) -> impl Iterator<Item = &(f64, f64)> {
        self.segments.iter().flatten()
    }
}

/// Reduces `points` to about `max` points: per bucket of consecutive points
/// it keeps the first, the last and those with the smallest and largest y
/// (and x, if `keep_x_extrema`), in their original order, so peaks survive.
fn decimate(points: &[(f64, f64)], max: usize, keep_x_extrema: bool) -> Vec<(f64, f64)> {
    let per_bucket = if keep_x_extrema { 6 } else { 4 };
    if points.len() <= max.max(per_bucket) {
        return points.to_vec();
    }
    let buckets = (max / per_bucket).max(1);
    let bucket_len = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(buckets * per_bucket);
    for chunk in points.chunks(bucket_len) {
        let arg = |key: fn(&(f64, f64)) -> f64, want_max: bool| {
            let mut best = 0;
            for (i, p) in chunk.iter().enumerate() {
                let better = if want_max {
                    key(p) > key(&chunk[best])
                } else {
                    key(p) < key(&chunk[best])
                };
                if better {
                    best = i;
                }
            }
            best
        };
        let mut idx = vec![0, chunk.len() - 1, arg(|p| p.1, false), arg(|p| p.1, true)];
        if keep_x_extrema {
            idx.push(arg(|p| p.0, false));
            idx.push(arg(|p| p.0, true));
        }
        idx.sort_unstable();
        idx.dedup();
        out.extend(idx.into_iter().map(|i| chunk[i]));
    }
    out
}

/// Min/max accumulator over usable values.
#[derive(Clone, Copy)]
struct Extent {
    lo: f64,
    hi: f64,
}

impl Extent {
    const EMPTY: Self = Self {
        lo: f64::INFINITY,
        hi: f64::NEG_INFINITY,
    };

    fn add(&mut self, v: f64) {
        if usable(v) {
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }
}

/// A [`LineChart`] with data cleaned, transformed and ranged.
struct PreparedLine {
    title: String,
    x_label: String,
    y_label: String,
    log: bool,
    lines: Vec<Line>,
    /// `(y in plot units, label)`.
    hlines: Vec<(f64, String)>,
    note: Option<String>,
    x: (f64, f64),
    y: (f64, f64),
    empty: bool,
}

impl PreparedLine {
    fn new(chart: &LineChart) -> Self {
        let mut note = chart.note.clone().filter(|n| !n.trim().is_empty());
        let (lines, hlines): (Vec<Line>, Vec<(f64, String)>) = if chart.log_y {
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
            if clamped {
                let msg = format!("values ≤ 0 drawn at {floor:.0e}");
                note = Some(match note {
                    Some(n) => format!("{n} · {msg}"),
                    None => msg,
                });
            }
            let lines: Vec<Line> = chart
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
            (lines, hlines)
        } else {
            let lines: Vec<Line> = chart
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
        };

        let mut xe = Extent::EMPTY;
        let mut ye = Extent::EMPTY;
        for &(x, y) in lines.iter().flat_map(Line::points) {
            xe.add(x);
            ye.add(y);
        }
        let empty = xe.is_empty();
        for (y, _) in &hlines {
            ye.add(*y);
        }
        let x = if xe.is_empty() {
            (0.0, 1.0)
        } else {
            padded(xe.lo, xe.hi, 0.02)
        };
        let y = if ye.is_empty() {
            if chart.log_y {
                (-1.0, 0.0)
            } else {
                (0.0, 1.0)
            }
        } else {
            padded(ye.lo, ye.hi, 0.05)
        };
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

impl Figure for PreparedLine {
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bitmap: bool,
    ) -> Result<(), String> {
        let st = Styles::new(root.dim_in_pixel(), bitmap);
        let area = frame(root, &self.title, self.note.as_deref(), &st)?;
        let (w, h) = area.dim_in_pixel();
        let xa = linear_axis(self.x.0, self.x.1, (w / 110).clamp(2, 12));
        let y_ticks = (h / 60).clamp(2, 12);
        let ya = if self.log {
            log_axis(self.y.0, self.y.1, y_ticks)
        } else {
            linear_axis(self.y.0, self.y.1, y_ticks)
        };
        let legend = legend_entries(&self.lines, &[]);
        let layout = Layout::new(&area, &ya, &legend, &st)?;
        let mut chart = layout
            .builder(&area)
            .build_cartesian_2d(xa.coord(), ya.coord())
            .map_err(err)?;
        draw_mesh(&mut chart, &self.x_label, &self.y_label, &st)?;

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
            draw_line(root, &mut chart, line, &st)?;
        }
        if self.empty {
            no_data_text(&mut chart, &xa.range, &ya.range, &st)?;
        }
        legend_beside(root, &chart, &legend, &st)?;
        Ok(())
    }
}

/// A closed ring approximating a circle, in data coordinates.
fn circle_ring(center: (f64, f64), radius: f64) -> Vec<(f64, f64)> {
    const N: usize = 96;
    (0..=N)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / N as f64;
            (center.0 + radius * a.cos(), center.1 + radius * a.sin())
        })
        .collect()
}

struct PreparedCircle {
    ring: Vec<(f64, f64)>,
    style: CircleStyle,
    color: RGBColor,
    label: Option<(String, (f64, f64))>,
}

struct PreparedPolygon {
    points: Vec<(f64, f64)>,
    closed: bool,
    color: RGBColor,
}

/// A [`PlaneFigure`] with data cleaned and its bounding box computed.
struct PreparedPlane {
    title: String,
    note: Option<String>,
    lines: Vec<Line>,
    circles: Vec<PreparedCircle>,
    polygons: Vec<PreparedPolygon>,
    markers: Vec<((f64, f64), MarkerKind, RGBColor)>,
    x: Extent,
    y: Extent,
}

impl PreparedPlane {
    fn new(fig: &PlaneFigure) -> Self {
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
            x,
            y,
        }
    }

    /// Data ranges padded and widened so that a plotting area of `pw × ph`
    /// pixels shows x and y at the same scale.
    fn equal_aspect_ranges(&self, pw: u32, ph: u32) -> (Range<f64>, Range<f64>) {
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

        // The plotting area depends on the y label width, which depends on
        // the range, which depends on the plotting area: iterate a few times.
        let legend = legend_entries(&self.lines, &self.markers);
        let mut layout = Layout::new(&area, &linear_axis(-100.0, 100.0, 4), &legend, &st)?;
        let mut ranges;
        let mut plot_px;
        let mut tries = 0;
        loop {
            let probe = layout
                .builder(&area)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(err)?;
            plot_px = probe.plotting_area().dim_in_pixel();
            ranges = self.equal_aspect_ranges(plot_px.0, plot_px.1);
            let ya = linear_axis(ranges.1.start, ranges.1.end, (plot_px.1 / 70).clamp(2, 12));
            let needed = Layout::new(&area, &ya, &legend, &st)?;
            tries += 1;
            if needed.y_area <= layout.y_area || tries >= 3 {
                break;
            }
            layout.y_area = needed.y_area;
        }
        let (xr, yr) = ranges;
        let xa = linear_axis(xr.start, xr.end, (plot_px.0 / 90).clamp(2, 14));
        let ya = linear_axis(yr.start, yr.end, (plot_px.1 / 70).clamp(2, 12));
        let mut chart = layout
            .builder(&area)
            .build_cartesian_2d(xa.coord(), ya.coord())
            .map_err(err)?;
        draw_mesh(&mut chart, "x [m]", "y [m]", &st)?;

        for p in &self.polygons {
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
        }

        for c in &self.circles {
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
        }

        for line in &self.lines {
            draw_line(root, &mut chart, line, &st)?;
        }
        for &(at, kind, color) in &self.markers {
            draw_marker(root, kind, chart.backend_coord(&at), color, &st)?;
        }
        if self.x.is_empty() {
            no_data_text(&mut chart, &xa.range, &ya.range, &st)?;
        }
        legend_beside(root, &chart, &legend, &st)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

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
            }],
            markers: (0..4)
                .flat_map(|k| {
                    let y = k as f64 * 1.5 - 2.0;
                    [
                        Marker {
                            at: (-8.0, y),
                            kind: MarkerKind::Start,
                            color: Some(k),
                        },
                        Marker {
                            at: (8.0, y),
                            kind: MarkerKind::End,
                            color: Some(k),
                        },
                    ]
                })
                .collect(),
            note: Some("4 agents".into()),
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
                    },
                ],
                markers: vec![Marker {
                    at: (f64::NAN, 1.0),
                    kind: MarkerKind::Ghost,
                    color: None,
                }],
                note: Some(String::new()),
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
        let e = draw_line_chart(&line_chart(false), &png, &dir.path().join("t.svg"), (0, 10))
            .unwrap_err();
        assert!(matches!(e, FigureError::InvalidSize { .. }));
        assert!(e.to_string().contains("tiny.png"), "{e}");
    }

    #[test]
    fn unwritable_path_is_an_error_with_path() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("file");
        std::fs::write(&blocker, b"x").unwrap();
        let png = blocker.join("x.png"); // parent is a file
        let e =
            draw_line_chart(&line_chart(false), &png, &dir.path().join("x.svg"), SIZE).unwrap_err();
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
}
