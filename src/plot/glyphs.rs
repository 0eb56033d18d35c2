//! Text on bitmaps with even letter spacing.
//!
//! plotters 0.3.7 rasterises text through ab_glyph but places each glyph's bitmap at the
//! pen position, dropping the glyph's left side bearing (`px_bounds().min.x`) and
//! truncating the pen to whole pixels: a glyph with a wide bearing lands left of where
//! it belongs, so small labels read "typ e II". [`Glyphs`] wraps a bitmap backend and
//! draws text itself: each glyph outlined at its fractional pen position (advance plus
//! kerning, as plotters measures the text, so layouts do not move) and put down at its
//! own bounds. Every other call goes to the wrapped backend unchanged. SVG needs no
//! wrapper: it writes `<text>` and the viewer lays it out.

use ab_glyph::{Font, FontRef, ScaleFont, point};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    text_anchor::HPos, text_anchor::VPos,
};

/// A drawing backend drawing text with the embedded font ([`super::FONT`], whatever
/// family a style names: it is the only one registered) and everything else through `B`.
pub struct Glyphs<B> {
    inner: B,
    font: FontRef<'static>,
}

impl<B> Glyphs<B> {
    /// Wraps `inner`.
    pub fn new(inner: B) -> Glyphs<B> {
        // The bytes are the font checked in with the code ([`super::register_font`]
        // parses the same bytes): a failure here is a broken build, not bad input.
        let font = FontRef::try_from_slice(super::FONT_BYTES).unwrap_or_else(|_| {
            panic!("the embedded font assets/fonts/DejaVuSans.ttf does not parse")
        });
        Glyphs { inner, font }
    }
}

/// The pixels of `text` at `size` (pixels per em), as (x, y, coverage) from the top-left
/// of plotters' layout box: glyph by glyph at the pen, each at its own bounds, the
/// baseline where plotters puts it (half the size below the box's top).
pub fn text_pixels(font: &FontRef<'_>, size: f32, text: &str) -> Vec<(i32, i32, f32)> {
    let scaled = font.as_scaled(size);
    let mut pixels = Vec::new();
    let mut pen = 0f32;
    let mut previous = None;
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            pen += scaled.kern(p, id);
        }
        let glyph = id.with_scale_and_position(size, point(pen, size / 2.0));
        if let Some(outline) = font.outline_glyph(glyph) {
            let bounds = outline.px_bounds();
            let (left, top) = (bounds.min.x as i32, bounds.min.y as i32);
            outline.draw(|x, y, coverage| {
                if coverage > 0.0 {
                    pixels.push((left + x as i32, top + y as i32, coverage));
                }
            });
        }
        pen += scaled.h_advance(id);
        previous = Some(id);
    }
    pixels
}

impl<B: DrawingBackend> DrawingBackend for Glyphs<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }

    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, size, src)
    }

    /// As plotters' default (the anchor and the rotation applied to plotters' layout
    /// box), with the glyphs of [`text_pixels`].
    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let colour = style.color();
        if colour.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let transform = style.transform();
        let (w, h) = self.get_size();
        for (x, y, coverage) in text_pixels(&self.font, style.size() as f32, text) {
            let (x, y) = transform.transform(x + dx - min_x, y + dy - min_y);
            let (x, y) = (pos.0 + x, pos.1 + y);
            if x >= 0 && y >= 0 && (x as u32) < w && (y as u32) < h {
                self.inner
                    .draw_pixel((x, y), colour.mix(coverage.min(1.0) as f64))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each glyph's ink starts where the pen plus its left bearing says (plotters put
    /// it at the pen): "pe" is "p" and then "e" one advance (and kerning) on.
    #[test]
    fn glyphs_sit_at_their_bearings() {
        use std::collections::BTreeSet;
        let font = FontRef::try_from_slice(super::super::FONT_BYTES).unwrap();
        let size = 13.0;
        let scaled = font.as_scaled(size);
        let ink = |text: &str| -> BTreeSet<(i32, i32)> {
            text_pixels(&font, size, text)
                .iter()
                .map(|&(x, y, _)| (x, y))
                .collect()
        };
        let (p, e) = (scaled.glyph_id('p'), scaled.glyph_id('e'));
        let p_ink = ink("p");
        let p_first = p_ink.iter().map(|q| q.0).min().unwrap();
        assert_eq!(p_first, scaled.h_side_bearing(p).floor() as i32);
        let e_ink: Vec<i32> = ink("pe").difference(&p_ink).map(|q| q.0).collect();
        let e_first = *e_ink.iter().min().unwrap();
        let e_start = scaled.h_advance(p) + scaled.kern(p, e) + scaled.h_side_bearing(e);
        assert_eq!(e_first, e_start.floor() as i32, "'e' at {e_start}");
    }
}
