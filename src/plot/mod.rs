//! Pictures: PNG or SVG figures drawn with plotters, with an embedded font.
//!
//! How to add a figure (part 2's Fig. 3 and dynamics plots use the same three steps):
//! 1. a struct holding the data, implementing [`Figure`]: its `draw` gets a plotters
//!    [`DrawingArea`] of any backend (already filled white) and draws onto it, returning
//!    [`DrawError`] (any plotters drawing error converts into it with `?`);
//! 2. text uses the family [`FONT`] (`("sans-serif", 16).into_font()` or simply
//!    `("sans-serif", 16)`): [`render`] registers the embedded DejaVu Sans under that name
//!    once, so no system font is needed, and draws bitmap text through [`glyphs::Glyphs`]
//!    (plotters' own glyph placement spaces letters unevenly);
//! 3. [`render`]`(&figure, path, size)` writes PNG or SVG from the file extension
//!    ([`Format::from_path`]); errors name the file ([`PlotError`]).
//!
//! Colours: [`colour::ColourMap`] (viridis and a diverging map, computed from a few anchor
//! colours), [`colour::ColourScale`] (value → colour, linear or log), and
//! [`colour::draw_colour_bar`] for the bar beside a heatmap. [`MASK`] is the colour of
//! cells with no value (unreachable poses). Heatmaps of map slices are in [`heatmap`],
//! the data they read in [`data`], the default pictures of a run in [`defaults`] and the
//! self-contained HTML page in [`report`]. A path study's pictures (Fig. 3) hook in at
//! [`defaults::path_pictures`]; every [`Picture`] returned there is embedded in
//! the run's report.

pub mod colour;
pub mod data;
pub mod defaults;
pub mod glyphs;
pub mod heatmap;
pub mod report;
pub mod slice;

// Part 2 (issue 6): the paper's Fig. 3 and the dynamics plots.
pub mod dynamics;
pub mod figure3;
pub mod robot;

// Design runs (issue 14): convergence, Pareto front, variables, the best robot, report.
pub mod design;
pub mod design_charts;
pub mod design_report;
pub mod design_views;

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::OnceLock;

/// The font family every figure uses; [`register_font`] maps it to the embedded font.
pub const FONT: &str = "sans-serif";

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/DejaVuSans-LICENSE.txt`).
pub(crate) static FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The colour of cells with no value (unreachable poses): a neutral grey that neither
/// colour map uses.
pub const MASK: RGBColor = RGBColor(190, 190, 190);

/// Registers the embedded font as [`FONT`] (all styles fall back to it), once per process.
/// [`render`] calls it; call it yourself only when drawing onto a backend you made.
pub fn register_font() {
    static DONE: OnceLock<()> = OnceLock::new();
    DONE.get_or_init(|| {
        // The bytes are a valid TrueType font checked in with the code: a failure here is
        // a broken build, not bad input.
        if plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("the embedded font assets/fonts/DejaVuSans.ttf does not parse");
        }
    });
}

/// A picture that can be drawn onto any plotters backend.
pub trait Figure {
    /// Draws the figure onto `area`, which covers the whole image and is already white.
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError>;
}

/// A drawing failure, as text (plotters' error types depend on the backend).
#[derive(Debug, Clone, PartialEq)]
pub struct DrawError(pub String);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(error: DrawingAreaErrorKind<E>) -> Self {
        DrawError(error.to_string())
    }
}

/// Errors of the plot layer; each names the file or option concerned and the fix.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    #[error("'{path}': unknown picture format: give a file ending in .png or .svg")]
    UnknownFormat { path: PathBuf },
    #[error("'{path}': drawing failed: {message}")]
    Draw { path: PathBuf, message: String },
    #[error("'{path}': {message}")]
    Input { path: PathBuf, message: String },
    #[error("{option}: {message}")]
    Option {
        option: &'static str,
        message: String,
    },
    #[error("'{path}': {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Image file formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Png,
    Svg,
}

impl Format {
    /// The format named by the file's extension (`.png` or `.svg`, any case).
    pub fn from_path(path: &Path) -> Result<Format, PlotError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match extension.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(PlotError::UnknownFormat { path: path.into() }),
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Png => "png",
            Format::Svg => "svg",
        }
    }
}

/// Image size in pixels, written `WIDTHxHEIGHT` on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl Default for Size {
    fn default() -> Self {
        Size {
            width: 900,
            height: 700,
        }
    }
}

/// Smallest side accepted: below it the axes and the colour bar do not fit.
pub const MIN_SIDE: u32 = 200;
/// Largest side accepted (a 8000×8000 RGB bitmap is 192 MB).
pub const MAX_SIDE: u32 = 8000;

impl FromStr for Size {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let (w, h) = text
            .split_once(['x', 'X'])
            .ok_or_else(|| format!("'{text}' is not WIDTHxHEIGHT, e.g. 900x700"))?;
        let side = |s: &str| -> Result<u32, String> {
            let v: u32 = s
                .trim()
                .parse()
                .map_err(|_| format!("'{s}' in '{text}' is not a whole number of pixels"))?;
            if (MIN_SIDE..=MAX_SIDE).contains(&v) {
                Ok(v)
            } else {
                Err(format!(
                    "{v} pixels in '{text}': each side must be {MIN_SIDE} to {MAX_SIDE}"
                ))
            }
        };
        Ok(Size {
            width: side(w)?,
            height: side(h)?,
        })
    }
}

/// Draws `figure` into `path` (PNG or SVG from its extension) at `size`.
pub fn render(figure: &impl Figure, path: &Path, size: Size) -> Result<(), PlotError> {
    let format = Format::from_path(path)?;
    register_font();
    let draw_error = |message: String| PlotError::Draw {
        path: path.into(),
        message,
    };
    let dims = (size.width, size.height);
    match format {
        Format::Png => {
            let area = glyphs::Glyphs::new(BitMapBackend::new(path, dims)).into_drawing_area();
            area.fill(&WHITE).map_err(|e| draw_error(e.to_string()))?;
            figure.draw(&area).map_err(|e| draw_error(e.0))?;
            area.present().map_err(|e| draw_error(e.to_string()))?;
        }
        Format::Svg => {
            let area = SVGBackend::new(path, dims).into_drawing_area();
            area.fill(&WHITE).map_err(|e| draw_error(e.to_string()))?;
            figure.draw(&area).map_err(|e| draw_error(e.0))?;
            area.present().map_err(|e| draw_error(e.to_string()))?;
        }
    }
    Ok(())
}

/// Draws `figure` into an RGB buffer (3 bytes a pixel, rows top to bottom), for tests
/// and for pixel look-ups that must use the same layout as the picture.
pub fn render_rgb(figure: &impl Figure, size: Size) -> Result<Vec<u8>, DrawError> {
    register_font();
    let mut buffer = vec![0u8; size.width as usize * size.height as usize * 3];
    {
        let area = glyphs::Glyphs::new(BitMapBackend::with_buffer(
            &mut buffer,
            (size.width, size.height),
        ))
        .into_drawing_area();
        area.fill(&WHITE)?;
        figure.draw(&area)?;
        area.present()?;
    }
    Ok(buffer)
}

/// A picture written for a run, with its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    pub path: PathBuf,
    pub caption: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_reject_with_the_fix() {
        assert_eq!(
            "640x480".parse::<Size>(),
            Ok(Size {
                width: 640,
                height: 480
            })
        );
        assert!("640".parse::<Size>().unwrap_err().contains("WIDTHxHEIGHT"));
        assert!(
            "10x480"
                .parse::<Size>()
                .unwrap_err()
                .contains("200 to 8000")
        );
        assert!(
            "ax480"
                .parse::<Size>()
                .unwrap_err()
                .contains("whole number")
        );
    }

    #[test]
    fn formats_come_from_the_extension() {
        assert_eq!(
            Format::from_path(Path::new("a/b.PNG")).unwrap(),
            Format::Png
        );
        assert_eq!(Format::from_path(Path::new("b.svg")).unwrap(), Format::Svg);
        let error = Format::from_path(Path::new("b.jpg"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("b.jpg") && error.contains(".png or .svg"),
            "{error}"
        );
    }
}
