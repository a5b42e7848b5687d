//! What every PDF Cupola writes shares: ISO paper, the bundled DejaVu Sans embedded whole
//! (not subset) with its Unicode map, so names copy and search, and the drawing primitives
//! in millimetres. The rooms that print (a development, an orthographic drawing) lay out
//! their pages; this writes them with typst's `pdf-writer`.

use crate::raster::font;
use ab_glyph::Font as _;
use glam::DVec2;
use pdf_writer::types::{CidFontType, FontFlags, SystemInfo, UnicodeCmap};
use pdf_writer::{Content, Filter, Finish, Name, Pdf, Rect, Ref, Str};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// A PDF's object numbers, from 1 on: each call the next.
pub fn refs() -> impl FnMut() -> Ref {
    let mut last = 0;
    move || {
        last += 1;
        Ref::new(last)
    }
}

/// The paper the PDF is laid out on (ISO 216).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Paper {
    A4,
    #[default]
    A3,
    A2,
    A1,
    A0,
}

impl Paper {
    /// Width and height, portrait, millimetres.
    pub fn size_mm(self) -> DVec2 {
        let (w, h) = match self {
            Paper::A4 => (210.0, 297.0),
            Paper::A3 => (297.0, 420.0),
            Paper::A2 => (420.0, 594.0),
            Paper::A1 => (594.0, 841.0),
            Paper::A0 => (841.0, 1189.0),
        };
        DVec2::new(w, h)
    }

    pub fn name(self) -> &'static str {
        match self {
            Paper::A4 => "A4",
            Paper::A3 => "A3",
            Paper::A2 => "A2",
            Paper::A1 => "A1",
            Paper::A0 => "A0",
        }
    }
}

/// PDF points in a millimetre.
pub const PT_PER_MM: f64 = 72.0 / 25.4;

impl Paper {
    /// Every size, smallest first.
    pub const ALL: [Paper; 5] = [Paper::A4, Paper::A3, Paper::A2, Paper::A1, Paper::A0];

    /// Width and height turned as asked, millimetres.
    pub fn oriented_mm(self, landscape: bool) -> DVec2 {
        let size = self.size_mm();
        if landscape {
            DVec2::new(size.y, size.x)
        } else {
            size
        }
    }
}

pub(crate) fn deflate(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write as _;
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    // Writing into memory cannot fail.
    z.write_all(bytes).ok();
    z.finish().unwrap_or_default()
}

/// The glyphs the document uses, for its font's widths and Unicode map.
#[derive(Default)]
pub(crate) struct Type {
    used: BTreeMap<u16, char>,
}

impl Type {
    pub(crate) fn per_em() -> f32 {
        font::sans().units_per_em().unwrap_or(2048.0)
    }

    /// `s` as the font's glyph ids (Identity-H: two bytes each), each recorded as used.
    pub(crate) fn encode(&mut self, s: &str) -> Vec<u8> {
        let mut bytes = Vec::with_capacity(2 * s.len());
        for c in s.chars() {
            let g = font::sans().glyph_id(c).0;
            self.used.entry(g).or_insert(c);
            bytes.extend(g.to_be_bytes());
        }
        bytes
    }

    /// Width of `s` at `size` points, points.
    pub(crate) fn width(s: &str, size: f64) -> f64 {
        let f = font::sans();
        let units: f32 = s.chars().map(|c| f.h_advance_unscaled(f.glyph_id(c))).sum();
        units as f64 / Self::per_em() as f64 * size
    }

    /// Writes the font: a Type 0 font over the whole TrueType file, glyph ids as codes.
    pub(crate) fn write(&self, pdf: &mut Pdf, [type0, cid, descriptor, file, cmap]: [Ref; 5]) {
        let f = font::sans();
        let scale = 1000.0 / Self::per_em();
        let name = Name(b"DejaVuSans");
        pdf.type0_font(type0)
            .base_font(name)
            .encoding_predefined(Name(b"Identity-H"))
            .descendant_font(cid)
            .to_unicode(cmap);
        let info = SystemInfo {
            registry: Str(b"Adobe"),
            ordering: Str(b"Identity"),
            supplement: 0,
        };
        let mut c = pdf.cid_font(cid);
        c.subtype(CidFontType::Type2)
            .base_font(name)
            .system_info(info)
            .font_descriptor(descriptor)
            .cid_to_gid_map_predefined(Name(b"Identity"));
        let mut widths = c.widths();
        for &g in self.used.keys() {
            widths.consecutive(g, [f.h_advance_unscaled(ab_glyph::GlyphId(g)) * scale]);
        }
        widths.finish();
        c.finish();
        let (mut lo, mut hi) = (DVec2::splat(f64::MAX), DVec2::splat(f64::MIN));
        for &g in self.used.keys() {
            if let Some(o) = f.outline(ab_glyph::GlyphId(g)) {
                lo = lo.min(DVec2::new(o.bounds.min.x as f64, o.bounds.min.y as f64));
                hi = hi.max(DVec2::new(o.bounds.max.x as f64, o.bounds.max.y as f64));
            }
        }
        if lo.x > hi.x {
            (lo, hi) = (DVec2::ZERO, DVec2::splat(Self::per_em() as f64));
        }
        let s = scale as f64;
        pdf.font_descriptor(descriptor)
            .name(name)
            .flags(FontFlags::SYMBOLIC)
            .bbox(Rect::new(
                (lo.x * s) as f32,
                (lo.y * s) as f32,
                (hi.x * s) as f32,
                (hi.y * s) as f32,
            ))
            .italic_angle(0.0)
            .ascent(f.ascent_unscaled() * scale)
            .descent(f.descent_unscaled() * scale)
            .cap_height(f.ascent_unscaled() * scale * 0.73)
            .stem_v(80.0)
            .font_file2(file);
        let bytes = font::sans_file();
        pdf.stream(file, &deflate(bytes))
            .filter(Filter::FlateDecode)
            .pair(Name(b"Length1"), bytes.len() as i32);
        let mut unicode = UnicodeCmap::new(Name(b"Cupola-UTF16"), info);
        for (&g, &ch) in &self.used {
            unicode.pair(g, ch);
        }
        pdf.cmap(cmap, &unicode.finish());
    }
}

/// Where text is anchored along its baseline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Align {
    Left,
    Centre,
    Right,
}

/// A line of text at `at` (millimetres), its baseline along `along` (a unit vector).
pub(crate) fn text(
    c: &mut Content,
    ty: &mut Type,
    at: DVec2,
    along: DVec2,
    s: &str,
    size: f64,
    a: Align,
) {
    let width_mm = Type::width(s, size) / PT_PER_MM;
    let start = at
        - along
            * match a {
                Align::Left => 0.0,
                Align::Centre => 0.5 * width_mm,
                Align::Right => width_mm,
            };
    let p = start * PT_PER_MM;
    c.begin_text();
    c.set_font(Name(b"F1"), size as f32);
    c.set_text_matrix([
        along.x as f32,
        along.y as f32,
        -along.y as f32,
        along.x as f32,
        p.x as f32,
        p.y as f32,
    ]);
    c.show(Str(&ty.encode(s)));
    c.end_text();
}

/// A path through `points` (millimetres), closed when asked, stroked.
/// A path through `points` (millimetres), closed when asked, left for the caller to paint
/// (stroke, fill, or both).
pub(crate) fn path(c: &mut Content, points: impl IntoIterator<Item = DVec2>, closed: bool) {
    for (k, p) in points.into_iter().enumerate() {
        let p = p * PT_PER_MM;
        if k == 0 {
            c.move_to(p.x as f32, p.y as f32);
        } else {
            c.line_to(p.x as f32, p.y as f32);
        }
    }
    if closed {
        c.close_path();
    }
}

/// A path through `points` (millimetres), closed when asked, stroked.
pub(crate) fn polyline(c: &mut Content, points: impl IntoIterator<Item = DVec2>, closed: bool) {
    path(c, points, closed);
    c.stroke();
}

/// The image XObject `name` drawn over `size` millimetres from `lower_left`.
pub(crate) fn image(c: &mut Content, name: Name, lower_left: DVec2, size: DVec2) {
    let (at, size) = (lower_left * PT_PER_MM, size * PT_PER_MM);
    c.save_state();
    c.transform([
        size.x as f32,
        0.0,
        0.0,
        size.y as f32,
        at.x as f32,
        at.y as f32,
    ]);
    c.x_object(name);
    c.restore_state();
}

/// An image XObject of 8-bit samples, `deflated` (Flate): RGB, three a pixel, or grey, one.
pub(crate) fn image_xobject(
    pdf: &mut Pdf,
    id: Ref,
    (width, height): (u32, u32),
    deflated: &[u8],
    rgb: bool,
) {
    let mut x = pdf.image_xobject(id, deflated);
    x.filter(Filter::FlateDecode);
    x.width(width as i32)
        .height(height as i32)
        .bits_per_component(8);
    if rgb {
        x.color_space().device_rgb();
    } else {
        x.color_space().device_gray();
    }
    x.finish();
}

/// A page `size_mm` large under the page tree `tree`, drawing `content` (deflated into the
/// stream `stream`) with the embedded font as `F1` and the image XObjects `images`.
pub(crate) fn page(
    pdf: &mut Pdf,
    [page, stream]: [Ref; 2],
    tree: Ref,
    size_mm: DVec2,
    content: Content,
    font: Ref,
    images: &[(Name, Ref)],
) {
    let mut p = pdf.page(page);
    p.media_box(Rect::new(
        0.0,
        0.0,
        (size_mm.x * PT_PER_MM) as f32,
        (size_mm.y * PT_PER_MM) as f32,
    ));
    p.parent(tree).contents(stream);
    let mut resources = p.resources();
    resources.fonts().pair(Name(b"F1"), font);
    if !images.is_empty() {
        let mut x = resources.x_objects();
        for (name, id) in images {
            x.pair(*name, *id);
        }
    }
    resources.finish();
    p.finish();
    pdf.stream(stream, &deflate(&content.finish()))
        .filter(Filter::FlateDecode);
}

pub(crate) fn rect(c: &mut Content, lo: DVec2, size: DVec2) {
    let (lo, size) = (lo * PT_PER_MM, size * PT_PER_MM);
    c.rect(lo.x as f32, lo.y as f32, size.x as f32, size.y as f32);
}
