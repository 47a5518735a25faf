//! The text backend of every figure: draws text as the bitmap backend does, except a
//! combining macron or overline (T̄, P̄), which it draws as a bar over its base letter.

use plotters::prelude::*;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};

/// A combining macron or overline (T̄, P̄): drawn by [`Marked`] as a bar over its letter.
fn is_bar_mark(c: char) -> bool {
    matches!(c, '\u{0304}' | '\u{0305}')
}

/// A drawing backend that draws text as the inner one does, except a combining macron or
/// overline, which it draws as a bar over its base letter. plotters' ab_glyph path cannot:
/// it puts every glyph's bitmap at the pen position, ignoring the glyph's bearing, so the
/// mark (zero advance, drawn to the left of its origin) lands after its letter, and it does
/// no mark positioning, so the mark sits at lowercase height, inside a capital's top.
pub struct Marked<DB>(pub DB);

impl<DB: DrawingBackend> DrawingBackend for Marked<DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !text.chars().any(is_bar_mark) {
            return self.0.draw_text(text, style, pos);
        }
        let font_err = |e| DrawingErrorKind::FontError(Box::new(e));
        let plain: String = text.chars().filter(|&c| !is_bar_mark(c)).collect();
        self.0.draw_text(&plain, style, pos)?;
        // The placement of `plain` as the default draw_text computes it.
        let ((min_x, min_y), (max_x, max_y)) = style.layout_box(&plain).map_err(font_err)?;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -(max_x - min_x),
            HPos::Center => -(max_x - min_x) / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -(max_y - min_y) / 2,
            VPos::Bottom => -(max_y - min_y),
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let thick = ((style.size() * 0.06).round() as i32).max(1);
        let mut prefix = String::new();
        let mut last: Option<char> = None;
        for c in text.chars() {
            if !is_bar_mark(c) {
                if let Some(b) = last {
                    prefix.push(b);
                }
                last = Some(c);
                continue;
            }
            let Some(base) = last else { continue };
            // The base letter's ink alone (drawn at the pen position, as in the string).
            let (mut x0, mut x1, mut y0) = (i32::MAX, i32::MIN, i32::MAX);
            style
                .draw(&base.to_string(), (0, 0), |x, y, c| {
                    if c.alpha > 0.3 {
                        (x0, x1, y0) = (x0.min(x), x1.max(x), y0.min(y));
                    }
                    Ok::<(), ()>(())
                })
                .map_err(font_err)?
                .ok();
            if x0 > x1 {
                continue;
            }
            let pen = if prefix.is_empty() {
                0
            } else {
                style.layout_box(&prefix).map_err(font_err)?.1 .0
            };
            let color = style.color();
            let top = y0 - thick - (thick + 1) / 2;
            for y in top..top + thick {
                for x in pen + x0..=pen + x1 {
                    let (tx, ty) = trans.transform(x + dx - min_x, y + dy - min_y);
                    let (px, py) = (pos.0 + tx, pos.1 + ty);
                    if px >= 0 && px < w as i32 && py >= 0 && py < h as i32 {
                        self.0.draw_pixel((px, py), color)?;
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::{register_fonts, FAMILY};

    /// The inked pixels (dark enough) of `text` drawn at 40 px into a 100 × 70 bitmap.
    fn ink(text: &str) -> Vec<(u32, u32)> {
        register_fonts();
        let (w, h) = (100u32, 70u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = Marked(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
            root.draw_text(text, &(FAMILY, 40).into_font().color(&BLACK), (20, 15))
                .unwrap();
            root.present().unwrap();
        }
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| buf[((y * w + x) * 3) as usize] < 128)
            .collect()
    }

    #[test]
    fn a_combining_macron_is_drawn_over_its_letter() {
        let t = ink("T x");
        let tbar = ink("T\u{304} x");
        let (x0, x1) = (
            t.iter().filter(|p| p.0 < 50).map(|p| p.0).min().unwrap(),
            t.iter().filter(|p| p.0 < 50).map(|p| p.0).max().unwrap(),
        );
        let top = t.iter().map(|p| p.1).min().unwrap();
        // The macron: the ink of T̄ above the T's own top row, and nothing else changed.
        let bar: Vec<_> = tbar.iter().filter(|p| p.1 < top).collect();
        assert!(
            bar.len() > 10,
            "no macron above the T: {} pixels",
            bar.len()
        );
        assert_eq!(
            tbar.iter().filter(|p| p.1 >= top).collect::<Vec<_>>(),
            t.iter().collect::<Vec<_>>()
        );
        // Over the T (±1 px of anti-aliasing): plotters alone draws it after the T and
        // inside its top bar.
        let (b0, b1) = (
            bar.iter().map(|p| p.0).min().unwrap(),
            bar.iter().map(|p| p.0).max().unwrap(),
        );
        assert!(
            b0 + 1 >= x0 && b1 <= x1 + 1,
            "macron {b0}..{b1}, T {x0}..{x1}"
        );
        assert!(
            b1 - b0 + 2 >= (x1 - x0) * 3 / 4,
            "macron {b0}..{b1}, T {x0}..{x1}"
        );
    }
}
