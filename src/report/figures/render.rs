//! Backends, fonts and errors: one prepared figure written as PNG and SVG.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

use super::err;
use super::style::{frame, Styles};
use super::{FigureError, FONT_FAMILY};

/// Registers the bundled font once; returns whether it is usable. The
/// report's and the sweeps' figures both draw with it.
pub(crate) fn fonts_ready() -> bool {
    static READY: OnceLock<bool> = OnceLock::new();
    *READY.get_or_init(|| {
        register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular()).is_ok()
            && register_font(FONT_FAMILY, FontStyle::Bold, dejavu::sans::bold()).is_ok()
    })
}

/// A prepared figure that can be drawn on any plotters backend (a trait,
/// because closures cannot be generic over the backend type).
pub(super) trait Figure {
    /// The title above the figure and the note under it.
    fn heading(&self) -> (&str, Option<&str>);

    /// Draws the figure into `area`, what is left of `root` under its heading.
    fn draw_framed<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        area: &DrawingArea<DB, Shift>,
        st: &Styles,
    ) -> Result<(), String>;

    /// Draws the heading, then the figure under it.
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        bitmap: bool,
    ) -> Result<(), String> {
        let st = Styles::new(root.dim_in_pixel(), bitmap);
        let (title, note) = self.heading();
        let area = frame(root, title, note, &st)?;
        self.draw_framed(root, &area, &st)
    }
}

pub(super) fn render_both<F: Figure>(
    png_path: &Path,
    svg_path: &Path,
    size: (u32, u32),
    fig: &F,
) -> Result<(), FigureError> {
    for path in [png_path, svg_path] {
        check_target(path, size)?;
    }
    run_guarded(png_path, || {
        draw_png(png_path, size, |root| fig.draw(root, true))
    })?;
    run_guarded(svg_path, || {
        let root = SVGBackend::new(svg_path, size).into_drawing_area();
        fig.draw(&root, false)?;
        root.present().map_err(err)
    })
}

/// Draws on an RGB bitmap of `size`, then writes it to `path` as PNG.
///
/// With the `png` crate rather than plotters' encoder, which would bring the
/// whole `image` crate (JPEG and all) for one format.
pub(crate) fn draw_png(
    path: &Path,
    (width, height): (u32, u32),
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), String>,
) -> Result<(), String> {
    let mut rgb = vec![0u8; 3 * width as usize * height as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (width, height)).into_drawing_area();
        draw(&root)?;
        root.present().map_err(err)?;
    }
    write_png(path, &rgb, (width, height))
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn write_png(path: &Path, rgb: &[u8], (width, height): (u32, u32)) -> std::io::Result<()> {
    let file = std::io::BufWriter::new(std::fs::File::create(path)?);
    let mut encoder = png::Encoder::new(file, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(rgb)
        .map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

pub(super) fn check_target(path: &Path, (width, height): (u32, u32)) -> Result<(), FigureError> {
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
pub(super) fn run_guarded(
    path: &Path,
    f: impl FnOnce() -> Result<(), String>,
) -> Result<(), FigureError> {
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
