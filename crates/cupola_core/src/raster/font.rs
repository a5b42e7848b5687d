//! The font that letters Cupola's printed images (zone reports, legends, developments):
//! DejaVu Sans, bundled (`crates/cupola_core/fonts/`, Bitstream Vera licence), rasterised by
//! `ab_glyph` with anti-aliased coverage and kerning.
//!
//! Use [`layout`] to place a line of text at a pixel size (the em height) and read its
//! extent, then [`Line::draw`] to get each covered pixel with its coverage in [0, 1]. The
//! font covers Latin, Greek and Cyrillic and the signs of units (², ⁻¹, µ, °, ±, Δ, α).
//! Characters it lacks draw as its replacement box. One line at a time: callers break lines.

use ab_glyph::{Font, FontRef, Glyph, PxScale, ScaleFont, point};
use std::sync::OnceLock;

static DEJAVU_SANS: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");

/// The bundled font's file, for documents that embed it (the development's PDF).
pub fn sans_file() -> &'static [u8] {
    DEJAVU_SANS
}

/// The bundled font, parsed once.
pub fn sans() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| {
        FontRef::try_from_slice(DEJAVU_SANS).expect("the bundled DejaVu Sans is a valid font")
    })
}

/// A line of text laid out at a size, its pen starting at x = 0 on the baseline y = 0.
pub struct Line {
    glyphs: Vec<Glyph>,
    /// Advance width, pixels.
    pub width: f32,
    /// Height above the baseline of the font's tallest letters, pixels.
    pub ascent: f32,
    /// Depth below the baseline (positive), pixels.
    pub descent: f32,
}

/// Lays out `text` in one line at `size_px` pixels to the em.
pub fn layout(text: &str, size_px: f32) -> Line {
    let font = sans().as_scaled(PxScale::from(size_px.max(1.0)));
    let mut glyphs = Vec::with_capacity(text.len());
    let mut x = 0.0;
    let mut previous = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = previous {
            x += font.kern(p, id);
        }
        glyphs.push(id.with_scale_and_position(font.scale(), point(x, 0.0)));
        x += font.h_advance(id);
        previous = Some(id);
    }
    Line {
        glyphs,
        width: x,
        ascent: font.ascent(),
        descent: -font.descent(),
    }
}

impl Line {
    /// Where to draw the line so that `at` is its top left, or its centre when `centred`:
    /// the start of its baseline.
    pub fn placed(&self, at: (f32, f32), centred: bool) -> (f32, f32) {
        let height = self.ascent + self.descent;
        let (x0, top) = if centred {
            (at.0 - self.width / 2.0, at.1 - height / 2.0)
        } else {
            at
        };
        (x0, top + self.ascent)
    }

    /// Calls `put(x, y, coverage)` for the pixels of a halo `radius` pixels round the line's
    /// ink (each pixel once, with its greatest coverage, in row order), the baseline's start
    /// at `(x0, y0)`: drawn under the text, it keeps a label readable on any colour.
    pub fn draw_halo(&self, x0: f32, y0: f32, radius: i64, mut put: impl FnMut(i64, i64, f32)) {
        let mut cover = std::collections::HashMap::new();
        self.draw(x0, y0, |x, y, a| {
            for dy in -radius..=radius {
                for dx in -radius..=radius {
                    let slot = cover.entry((x + dx, y + dy)).or_insert(0.0f32);
                    *slot = slot.max(a);
                }
            }
        });
        let mut cover: Vec<_> = cover.into_iter().collect();
        cover.sort_by_key(|(p, _)| (p.1, p.0));
        for ((x, y), a) in cover {
            put(x, y, a);
        }
    }

    /// Calls `put(x, y, coverage)` for every pixel the line covers, the baseline's start at
    /// pixel `(x0, y0)`.
    pub fn draw(&self, x0: f32, y0: f32, mut put: impl FnMut(i64, i64, f32)) {
        let font = sans();
        for g in &self.glyphs {
            let mut g = g.clone();
            g.position = point(g.position.x + x0, g.position.y + y0);
            if let Some(outline) = font.outline_glyph(g) {
                let b = outline.px_bounds();
                outline.draw(|x, y, c| {
                    put(b.min.x as i64 + x as i64, b.min.y as i64 + y as i64, c);
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_grow_with_text_and_size_and_lower_case_differs_from_upper() {
        let mm = layout("mm", 20.0);
        let upper = layout("MM", 20.0);
        assert!(
            mm.width > 10.0 && upper.width > 10.0 && mm.width != upper.width,
            "{} {}",
            mm.width,
            upper.width
        );
        assert!((layout("mm", 40.0).width - 2.0 * mm.width).abs() < 1.0);
        let ink = |l: &Line| {
            let mut pixels = std::collections::HashMap::new();
            l.draw(0.0, 20.0, |x, y, c| {
                *pixels.entry((x, y)).or_insert(0.0) += c;
            });
            pixels
        };
        let (a, b) = (ink(&mm), ink(&upper));
        // Lower-case letters stand lower: no ink as high as the capitals'.
        let top = |p: &std::collections::HashMap<(i64, i64), f32>| {
            p.iter()
                .filter(|(_, c)| **c > 0.5)
                .map(|((_, y), _)| *y)
                .min()
                .unwrap()
        };
        assert!(top(&a) > top(&b) + 2, "{} vs {}", top(&a), top(&b));
        // The unit signs have glyphs of their own (not the replacement box).
        let font = sans();
        for c in ['²', '⁻', '¹', 'µ', '°', 'Δ', 'α', '±'] {
            assert_ne!(font.glyph_id(c).0, 0, "{c}");
        }
    }
}
