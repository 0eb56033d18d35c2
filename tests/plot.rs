//! Pictures: the embedded font, image sizes and formats, heatmap masks, the HTML report.

mod common;

use hexamap::plot::{DrawError, Figure, Size, render};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Decodes a PNG file into (width, height, RGB bytes).
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut decoder = png::Decoder::new(std::io::BufReader::new(file));
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().expect("a valid PNG header");
    let mut buffer = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buffer).expect("valid PNG data");
    assert_eq!(info.color_type, png::ColorType::Rgb, "{}", path.display());
    buffer.truncate(info.buffer_size());
    (info.width, info.height, buffer)
}

/// Black text at a known place on white.
struct Text;

impl Figure for Text {
    fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        area.draw(&plotters::element::Text::new(
            "Hexamap 0123",
            (20, 20),
            (hexamap::plot::FONT, 40).into_font().color(&BLACK),
        ))?;
        Ok(())
    }
}

#[test]
fn text_renders_with_the_embedded_font() {
    let dir = common::fresh_dir("plot", "font");
    let path = dir.join("text.png");
    let size = Size {
        width: 400,
        height: 200,
    };
    render(&Text, &path, size).unwrap();
    let (w, h, rgb) = decode_png(&path);
    assert_eq!((w, h), (400, 200));
    let dark = |x: u32, y: u32| {
        let i = 3 * (y * w + x) as usize;
        rgb[i..i + 3].iter().all(|&c| c < 100)
    };
    // The text's box (40 px glyphs from (20, 20)): some of it is ink, not all.
    let inside = (20..300)
        .flat_map(|x| (20..62).map(move |y| (x, y)))
        .filter(|&(x, y)| dark(x, y))
        .count();
    assert!(inside > 500, "only {inside} dark pixels where the text is");
    assert!(
        inside < 280 * 42 / 2,
        "{inside} dark pixels: a filled box, not text"
    );
    // Nothing outside it.
    let outside = (0..w)
        .flat_map(|x| (100..h).map(move |y| (x, y)))
        .filter(|&(x, y)| dark(x, y))
        .count();
    assert_eq!(outside, 0);
}
