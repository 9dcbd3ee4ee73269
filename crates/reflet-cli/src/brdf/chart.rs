//! Drawing plots to PNG or SVG with `plotters`, text in the embedded DejaVu Sans (so plots need no
//! system fonts), and the colours of the series.

use crate::Failure;
use crate::brdf::write_atomically;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// DejaVu Sans 2.37 (Bitstream Vera licence, see `assets/fonts/LICENSE`).
static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family name plots ask for.
pub const FAMILY: &str = "sans-serif";

/// Registers the embedded font with plotters, once per process.
pub fn register_font() -> Result<(), Failure> {
    static DONE: OnceLock<bool> = OnceLock::new();
    let ok = *DONE.get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if ok { Ok(()) } else { Err(Failure::Runtime("the embedded font (DejaVu Sans) cannot be read".into())) }
}

/// A text style of the plots' font.
pub fn text(size: f64) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// Distinct colours for the series (Tableau 10).
pub fn colour(i: usize) -> RGBColor {
    const TAB10: [(u8, u8, u8); 10] = [
        (31, 119, 180),
        (255, 127, 14),
        (44, 160, 44),
        (214, 39, 40),
        (148, 103, 189),
        (140, 86, 75),
        (227, 119, 194),
        (127, 127, 127),
        (188, 189, 34),
        (23, 190, 207),
    ];
    let (r, g, b) = TAB10[i % TAB10.len()];
    RGBColor(r, g, b)
}

/// Something that draws itself on any plotters backend.
pub trait Figure {
    /// Draws on `root`, which is already filled white.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Turns a plotters error into text.
pub fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Draws `figure` into a `width × height` PNG or SVG (by the extension of `path`) and writes it.
pub fn write_figure(figure: &impl Figure, path: &Path, (width, height): (u32, u32)) -> Result<(), Failure> {
    register_font()?;
    let failed = |e: String| Failure::Runtime(format!("{}: cannot draw the plot: {e}", path.display()));
    let svg = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("svg"));
    let bytes = if svg {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
            root.fill(&WHITE).map_err(err).map_err(failed)?;
            figure.draw(&root).map_err(failed)?;
            root.present().map_err(err).map_err(failed)?;
        }
        text.into_bytes()
    } else {
        let mut pixels = vec![255u8; width as usize * height as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut pixels, (width, height)).into_drawing_area();
            figure.draw(&root).map_err(failed)?;
            root.present().map_err(err).map_err(failed)?;
        }
        encode_png(width, height, pixels)?
    };
    write_atomically(path, &bytes)
}

/// 8-bit RGB pixels as PNG bytes.
pub fn encode_png(width: u32, height: u32, pixels: Vec<u8>) -> Result<Vec<u8>, Failure> {
    let img = image::RgbImage::from_raw(width, height, pixels)
        .ok_or_else(|| Failure::Runtime("the image buffer has the wrong size".into()))?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png).map_err(|e| Failure::Runtime(format!("PNG encoding: {e}")))?;
    Ok(bytes.into_inner())
}

/// Refuses figure sizes too small to lay out or absurdly large.
pub fn check_size(width: u32, height: u32, min: (u32, u32)) -> Result<(u32, u32), Failure> {
    if width < min.0 || height < min.1 || width > 8192 || height > 8192 {
        return Err(Failure::Input(format!(
            "--width {width} --height {height}: a plot is at least {}×{} and at most 8192×8192 pixels",
            min.0, min.1
        )));
    }
    Ok((width, height))
}
