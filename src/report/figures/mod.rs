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

mod axes;
mod clip;
mod data;
mod draw;
mod labels;
mod legend;
mod line;
mod model;
mod plane;
mod render;
mod style;
#[cfg(test)]
mod tests;

use std::path::{Path, PathBuf};

use plotters::prelude::RGBColor;

pub(crate) use axes::nice_step;
pub(crate) use data::decimate;
use line::PreparedLine;
use plane::PreparedPlane;
use render::render_both;
pub(crate) use render::{draw_png, fonts_ready};

pub(crate) use model::{
    Circle, CircleStyle, Key, LineChart, Marker, MarkerKind, PlaneFigure, Polygon, Series,
};

/// A plotters error as the message a [`FigureError`] carries (every drawing
/// step of the figure modules maps its error through this).
fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// Font family name under which the bundled font is registered.
///
/// `sans-serif` is used so that SVG viewers, which resolve the family name
/// themselves, fall back to their own sans-serif face.
const FONT_FAMILY: &str = "sans-serif";

/// Largest number of points drawn per series; longer series are decimated
/// with min/max preservation per bucket.
pub(crate) const MAX_POINTS_PER_SERIES: usize = 2000;

/// Stroke width of data lines in pixels.
const LINE_WIDTH: u32 = 2;

/// Colour-blind-friendly palette (Okabe–Ito, completed with three colours of
/// Paul Tol's "muted" scheme), then three annotation colours (indices 10..13:
/// dark red, mid grey, dark grey) that no data series gets by default when
/// at most ten are drawn. Indexed by [`Series::color`] and friends, cycled
/// modulo its length.
pub(crate) const PALETTE: [(u8, u8, u8); 13] = [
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
pub(crate) fn palette_color(index: usize) -> RGBColor {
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

// ---------------------------------------------------------------------------
// Public entry points
// ---------------------------------------------------------------------------

/// Draws `chart` to `png_path` and `svg_path` (same figure, `size` in pixels).
///
/// Parent directories are created. Never panics on bad data.
pub(crate) fn draw_line_chart(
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
pub(crate) fn draw_plane(
    fig: &PlaneFigure,
    png_path: &Path,
    svg_path: &Path,
    size: (u32, u32),
) -> Result<(), FigureError> {
    render_both(png_path, svg_path, size, &PreparedPlane::new(fig))
}
