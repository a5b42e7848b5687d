//! Printed sheets of a development: the fresco resampled into each zone's island at a
//! drawing scale and resolution, with the zone's name and a scale bar, and the collage of
//! every zone laid out as on the dome (the study's Figure 9).
//!
//! For every pixel of a sheet the island's triangle under it is found by rasterising the
//! triangles; its barycentric coordinates carry it to the point of the dome's triangle it came
//! from, and that point's texture coordinates to the fresco, which is sampled in linear light,
//! bilinearly from the mip level whose texels match the pixel's size there (blended between
//! two levels), so a coarse print averages the paint rather than aliasing fine lines. Sheets
//! are rendered and written in strips of rows, so a collage of any size
//! never needs more than a strip of pixels at once.
//!
//! Seen from inside: a sheet shows the fresco as a person standing under it sees it, so it is
//! the mirror image of the texture file, which is laid out as the model's UVs run.

use super::{Development, Island};
use crate::io::atomic::write_atomic_with;
use crate::raster::colour::zone_colour;
use crate::raster::font;
use crate::raster::png::write_srgb_strips;
use crate::raster::srgb::{decode_table, linear_to_srgb8};
use glam::{DVec2, DVec3, Vec2, Vec3};
use std::path::Path;

/// Scale and resolution of the print.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Print {
    /// The scale's denominator N (1:N).
    pub scale: f64,
    /// Dots per inch on paper.
    pub dpi: f64,
}

impl Print {
    /// Pixels per metre of the monument.
    pub fn px_per_m(&self) -> f64 {
        self.dpi / 0.0254 / self.scale
    }
}

/// The fresco and where each corner of the dome's triangles lies on it, with the fresco's
/// mip levels (2 × 2 box averages in linear light), so that a sheet printed coarser than the
/// fresco averages the texels under each pixel instead of picking some and aliasing its grid.
pub struct Fresco<'a> {
    image: &'a image::RgbImage,
    /// UV0 of the three corners of every triangle of the dome's mesh, in triangle order.
    corner_uv: &'a [Vec2],
    /// Levels 1, 2, …: width, height, linear RGB.
    levels: Vec<(u32, u32, Vec<[f32; 3]>)>,
}

impl<'a> Fresco<'a> {
    pub fn new(image: &'a image::RgbImage, corner_uv: &'a [Vec2]) -> Fresco<'a> {
        let lut = decode_table();
        let mut levels: Vec<(u32, u32, Vec<[f32; 3]>)> = Vec::new();
        let (mut w, mut h) = (image.width(), image.height());
        let texel0 = |x: u32, y: u32| image.get_pixel(x, y).0.map(|c| lut[c as usize]);
        while w > 1 || h > 1 {
            let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
            let mut next = Vec::with_capacity((nw * nh) as usize);
            for y in 0..nh {
                for x in 0..nw {
                    let mut acc = [0.0f32; 3];
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let (sx, sy) = ((2 * x + dx).min(w - 1), (2 * y + dy).min(h - 1));
                        let t = match levels.last() {
                            Some((pw, _, p)) => p[(sy * pw + sx) as usize],
                            None => texel0(sx, sy),
                        };
                        for k in 0..3 {
                            acc[k] += 0.25 * t[k];
                        }
                    }
                    next.push(acc);
                }
            }
            levels.push((nw, nh, next));
            (w, h) = (nw, nh);
        }
        Fresco {
            image,
            corner_uv,
            levels,
        }
    }

    /// Width and height of the fresco, texels.
    fn size(&self) -> Vec2 {
        Vec2::new(self.image.width() as f32, self.image.height() as f32)
    }

    /// Linear-light colour at texture coordinates `uv` (glTF: v down) where one pixel covers
    /// `texels` texels across: bilinear within a level, blended between the two levels
    /// around it.
    fn sample(&self, uv: Vec2, texels: f32, lut: &[f32; 256]) -> [f32; 3] {
        let lod = texels.max(1.0).log2().min(self.levels.len() as f32);
        let (lo, t) = (lod.floor() as usize, lod.fract());
        let a = self.bilinear(lo, uv, lut);
        if t <= 1e-3 || lo >= self.levels.len() {
            return a;
        }
        let b = self.bilinear(lo + 1, uv, lut);
        [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * t)
    }

    /// Bilinear sample of level `level` (0: the image itself), repeated beyond its edges as
    /// glTF's default sampler repeats it (a masonry texture tiled over a vault).
    fn bilinear(&self, level: usize, uv: Vec2, lut: &[f32; 256]) -> [f32; 3] {
        let (w, h) = match level {
            0 => (self.image.width(), self.image.height()),
            l => (self.levels[l - 1].0, self.levels[l - 1].1),
        };
        if w == 0 || h == 0 {
            return [1.0; 3];
        }
        let (x, y) = (uv.x * w as f32 - 0.5, uv.y * h as f32 - 0.5);
        if !(x.is_finite() && y.is_finite()) {
            return [1.0; 3];
        }
        let (fx, fy) = (x - x.floor(), y - y.floor());
        let wrap = |v: f32, n: u32| (v.floor() as i64).rem_euclid(n as i64) as u32;
        let (x0, y0) = (wrap(x, w), wrap(y, h));
        let (x1, y1) = ((x0 + 1) % w, (y0 + 1) % h);
        let px = |x: u32, y: u32| match level {
            0 => self.image.get_pixel(x, y).0.map(|c| lut[c as usize]),
            l => self.levels[l - 1].2[(y * w + x) as usize],
        };
        let (a, b, c, d) = (px(x0, y0), px(x1, y0), px(x0, y1), px(x1, y1));
        [0, 1, 2].map(|k| {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            top + (bottom - top) * fy
        })
    }
}

/// An island placed on a sheet: its lower left at `offset`, metres from the sheet's lower left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub island: usize,
    pub offset: DVec2,
}

/// What a sheet shows: islands where they lie, and what is written on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Width and height of the drawing, metres of the monument (margins come on top).
    pub size_m: DVec2,
    pub placements: Vec<Placement>,
    pub title: String,
}

/// The sheet of one island alone.
pub fn zone_layout(dev: &Development, island: usize, print: &Print) -> Layout {
    let i = &dev.islands[island];
    Layout {
        size_m: i.size_m,
        placements: vec![Placement {
            island,
            offset: DVec2::ZERO,
        }],
        title: format!(
            "{}   1:{} at {} dpi   La {:.3} m   Ld {:.3} m",
            i.name, print.scale, print.dpi, i.lengths.la, i.lengths.ld
        ),
    }
}

/// Gap between islands in the collage, metres.
const GAP_M: f64 = 0.3;

/// The collage: each tier a row, the zones left to right as they follow each other seen from
/// inside (clockwise from above, starting west), each upper zone over the lower ones at its
/// place around the dome; the cap on top.
pub fn collage_layout(dev: &Development, print: &Print) -> Layout {
    use std::f64::consts::{PI, TAU};
    // Seen from inside, clockwise from above runs left to right: west first.
    let key = |i: &Island| (PI - i.angle).rem_euclid(TAU);
    let tiers = dev
        .islands
        .iter()
        .map(|i| i.tier)
        .max()
        .map_or(0, |t| t + 1);
    let mut placements = Vec::new();
    let mut base = 0.0;
    // Centre x of the row below at each place around: (key, x), increasing.
    let mut below: Vec<(f64, f64)> = Vec::new();
    let mut width: f64 = 0.0;
    for tier in 0..tiers {
        let mut row: Vec<usize> = (0..dev.islands.len())
            .filter(|&k| dev.islands[k].tier == tier && dev.islands[k].zone.is_some())
            .collect();
        row.sort_by(|&a, &b| key(&dev.islands[a]).total_cmp(&key(&dev.islands[b])));
        let mut x = 0.0;
        let mut centres = Vec::new();
        let mut height: f64 = 0.0;
        for &k in &row {
            let i = &dev.islands[k];
            let wanted = if below.is_empty() {
                x
            } else {
                interpolate(&below, key(i)) - 0.5 * i.size_m.x
            };
            let left = wanted.max(x);
            placements.push(Placement {
                island: k,
                offset: DVec2::new(left, base),
            });
            centres.push((key(i), left + 0.5 * i.size_m.x));
            x = left + i.size_m.x + GAP_M;
            height = height.max(i.size_m.y);
        }
        width = width.max(x - GAP_M);
        if !centres.is_empty() {
            below = centres;
            base += height + GAP_M;
        }
    }
    if let Some(k) = dev.islands.iter().position(|i| i.zone.is_none()) {
        let cap = &dev.islands[k];
        placements.push(Placement {
            island: k,
            offset: DVec2::new(0.5 * (width - cap.size_m.x).max(0.0), base),
        });
        width = width.max(cap.size_m.x);
        base += cap.size_m.y + GAP_M;
    }
    Layout {
        size_m: DVec2::new(width.max(0.0), (base - GAP_M).max(0.0)),
        placements,
        title: format!(
            "Development of the {}   1:{} at {} dpi   {} zones, seen from inside",
            dev.surface.noun(),
            print.scale,
            print.dpi,
            dev.islands.iter().filter(|i| i.zone.is_some()).count()
        ),
    }
}

/// Linear interpolation in a table of increasing keys, clamped at its ends.
fn interpolate(table: &[(f64, f64)], key: f64) -> f64 {
    let i = table.partition_point(|e| e.0 < key);
    if i == 0 {
        return table[0].1;
    }
    if i == table.len() {
        return table[i - 1].1;
    }
    let (a, b) = (table[i - 1], table[i]);
    if b.0 - a.0 <= 1e-12 {
        a.1
    } else {
        a.1 + (b.1 - a.1) * (key - a.0) / (b.0 - a.0)
    }
}

/// Margins around the drawing, pixels: sides and bottom (under the scale bar), and the top
/// (under the title).
const MARGIN_PX: u32 = 24;
const HEADER_PX: u32 = 56;
const FOOTER_PX: u32 = 64;
/// Rows rendered at a time.
const STRIP_ROWS: u32 = 256;

/// Size in pixels of the sheet of `layout`: the drawing with its margins, wide enough for the
/// title and the scale bar.
pub fn sheet_size(layout: &Layout, print: &Print) -> (u32, u32) {
    let ppm = print.px_per_m();
    let text = |s: &str, size: f32| font::layout(s, size).width as f64;
    let furniture =
        text(&layout.title, TITLE_SIZE).max(ppm + 12.0 + text(&scale_legend(print), LEGEND_SIZE));
    let drawing = layout.size_m.x * ppm;
    (
        drawing.max(furniture).ceil() as u32 + 2 * MARGIN_PX,
        (layout.size_m.y * ppm).ceil() as u32 + HEADER_PX + FOOTER_PX,
    )
}

const TITLE_SIZE: f32 = 22.0;
const LEGEND_SIZE: f32 = 18.0;

fn scale_legend(print: &Print) -> String {
    format!("1 m   (scale 1:{}, {} dpi)", print.scale, print.dpi)
}

/// Where a point of the drawing (metres from its lower left) lands on the sheet, pixels.
pub fn drawing_to_px(p: DVec2, layout: &Layout, ppm: f64) -> DVec2 {
    DVec2::new(
        MARGIN_PX as f64 + p.x * ppm,
        HEADER_PX as f64 + (layout.size_m.y - p.y) * ppm,
    )
}

/// A sheet being rendered: every triangle in pixels, binned by the strips of rows it touches,
/// and what is drawn over the fresco.
struct Renderer<'a> {
    dev: &'a Development,
    layout: &'a Layout,
    fresco: Option<&'a Fresco<'a>>,
    print: Print,
    width: u32,
    height: u32,
    lut: [f32; 256],
    bins: Vec<Vec<(u32, u32)>>,
    corners: Vec<Vec<[DVec2; 3]>>,
    outlines: Vec<(DVec2, DVec2, [f32; 3])>,
    labels: Vec<(DVec2, String, f32)>,
    /// Title and scale bar: for print, not for the screen.
    furniture: bool,
}

impl<'a> Renderer<'a> {
    fn new(
        dev: &'a Development,
        layout: &'a Layout,
        fresco: Option<&'a Fresco<'a>>,
        print: &Print,
        furniture: bool,
    ) -> std::io::Result<Renderer<'a>> {
        let (width, height) = sheet_size(layout, print);
        if width as u64 * height as u64 > 1 << 31 {
            return Err(std::io::Error::other(format!(
                "a sheet of {width} × {height} pixels is too large: lower the DPI or the scale"
            )));
        }
        let ppm = print.px_per_m();
        let strips = height.div_ceil(STRIP_ROWS) as usize;
        let mut bins: Vec<Vec<(u32, u32)>> = vec![Vec::new(); strips];
        let mut corners: Vec<Vec<[DVec2; 3]>> = Vec::with_capacity(layout.placements.len());
        for (k, place) in layout.placements.iter().enumerate() {
            let island = &dev.islands[place.island];
            let px: Vec<[DVec2; 3]> = island
                .mesh
                .triangles
                .iter()
                .map(|t| {
                    t.map(|v| drawing_to_px(island.plane[v as usize] + place.offset, layout, ppm))
                })
                .collect();
            for (t, p) in px.iter().enumerate() {
                let lo = p[0].y.min(p[1].y).min(p[2].y).floor().max(0.0) as u32 / STRIP_ROWS;
                let hi = (p[0].y.max(p[1].y).max(p[2].y).ceil().max(0.0) as u32 / STRIP_ROWS)
                    .min(strips as u32 - 1);
                for s in lo..=hi {
                    bins[s as usize].push((k as u32, t as u32));
                }
            }
            corners.push(px);
        }
        Ok(Renderer {
            dev,
            layout,
            fresco,
            print: *print,
            width,
            height,
            lut: decode_table(),
            bins,
            corners,
            outlines: outlines(dev, layout, ppm),
            labels: if furniture {
                labels(dev, layout, ppm)
            } else {
                Vec::new()
            },
            furniture,
        })
    }

    /// Strip `s`, drawn.
    fn strip(&self, s: usize) -> Strip {
        let mut strip = self.drawing(s);
        self.furnish(&mut strip);
        strip
    }

    /// Strip `s` of the drawing alone: the fresco (or the zones' colours) and the outlines.
    fn drawing(&self, s: usize) -> Strip {
        let top = s as u32 * STRIP_ROWS;
        let rows = STRIP_ROWS.min(self.height - top);
        let mut strip = Strip::new(self.width, top, rows);
        for &(k, t) in &self.bins[s] {
            let place = &self.layout.placements[k as usize];
            let island = &self.dev.islands[place.island];
            let corners = self.corners[k as usize][t as usize];
            match self.fresco {
                Some(fresco) => strip.texture(corners, island, t as usize, fresco, &self.lut),
                None => strip.fill(corners, zone_colour(island.zone.unwrap_or(usize::MAX))),
            }
        }
        for &(a, b, c) in &self.outlines {
            strip.line(a, b, c);
        }
        strip
    }

    /// What is drawn over the drawing: the title and scale bar, where the sheet has them,
    /// and the names.
    fn furnish(&self, strip: &mut Strip) {
        if self.furniture {
            draw_furniture(strip, self.layout, &self.print, self.height);
        }
        for (at, text, size) in &self.labels {
            strip.text(*at, text, *size, true);
        }
    }
}

/// The point of the drawing (metres from its lower left) at pixel `px` of the sheet: the
/// inverse of [`drawing_to_px`].
pub fn px_to_drawing(px: DVec2, layout: &Layout, ppm: f64) -> DVec2 {
    DVec2::new(
        (px.x - MARGIN_PX as f64) / ppm,
        layout.size_m.y - (px.y - HEADER_PX as f64) / ppm,
    )
}

impl Layout {
    /// The island under a point of the drawing, and the place in it: the placed island whose
    /// triangles hold the point.
    pub fn island_at(&self, dev: &Development, p: DVec2) -> Option<(usize, DVec2)> {
        self.placements.iter().find_map(|place| {
            let island = &dev.islands[place.island];
            let local = p - place.offset;
            let inside = local.cmpge(DVec2::ZERO).all() && local.cmple(island.size_m).all();
            (inside && island.locate(local).is_some()).then_some((place.island, local))
        })
    }

    /// Where a place in island `island` lies on the drawing.
    pub fn on_drawing(&self, island: usize, local: DVec2) -> Option<DVec2> {
        self.placements
            .iter()
            .find(|p| p.island == island)
            .map(|p| p.offset + local)
    }
}

/// Renders `layout` and writes it as an 8-bit sRGB PNG at `path` (atomically), strip by
/// strip. Returns its size in pixels.
pub fn write_sheet(
    path: &Path,
    dev: &Development,
    layout: &Layout,
    fresco: &Fresco,
    print: &Print,
) -> std::io::Result<(u32, u32)> {
    let r = Renderer::new(dev, layout, Some(fresco), print, true)?;
    write_rendered(path, &r, None)?;
    Ok((r.width, r.height))
}

/// [`write_sheet`], and from the same rendering the raster [`render_compressed`] gives of
/// `layout`: the sheet without its title, scale bar and names, which the PDF draws itself.
pub(crate) fn write_sheet_and_raster(
    path: &Path,
    dev: &Development,
    layout: &Layout,
    fresco: &Fresco,
    print: &Print,
) -> std::io::Result<(u32, u32, Vec<u8>)> {
    let r = Renderer::new(dev, layout, Some(fresco), print, true)?;
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    write_rendered(path, &r, Some(&mut z))?;
    Ok((r.width, r.height, z.finish()?))
}

/// The sheet `r` renders, written as a PNG at `path` strip by strip; each strip's drawing
/// alone (before what is drawn over it) also to `drawing`, where given.
fn write_rendered(
    path: &Path,
    r: &Renderer,
    mut drawing: Option<&mut flate2::write::ZlibEncoder<Vec<u8>>>,
) -> std::io::Result<()> {
    use std::io::Write as _;
    write_atomic_with(path, |file| {
        let mut failed = None;
        let strips = (0..r.bins.len()).map(|s| {
            let mut strip = r.drawing(s);
            if let Some(z) = drawing.as_mut()
                && let Err(e) = z.write_all(&strip.bytes())
            {
                failed.get_or_insert(e);
            }
            r.furnish(&mut strip);
            strip.bytes()
        });
        write_srgb_strips(file, r.width, r.height, strips)?;
        failed.map_or(Ok(()), Err)
    })
}

/// `layout` rendered in memory for a screen: the fresco (or, without one, each zone in its
/// colour) and the islands' outlines, without title, names or scale bar, which a viewer draws
/// itself. sRGB bytes, row after row; `(width, height, bytes)`.
pub fn render_image(
    dev: &Development,
    layout: &Layout,
    fresco: Option<&Fresco>,
    print: &Print,
) -> std::io::Result<(u32, u32, Vec<u8>)> {
    let r = Renderer::new(dev, layout, fresco, print, false)?;
    let bytes = (0..r.bins.len()).flat_map(|s| r.strip(s).bytes()).collect();
    Ok((r.width, r.height, bytes))
}

/// `layout` rendered as [`render_image`] renders it, its sRGB rows compressed (zlib) strip by
/// strip as they are drawn, so a print of any size needs one strip of pixels and its
/// compressed bytes: what a PDF embeds (`FlateDecode`). `(width, height, bytes)`.
pub fn render_compressed(
    dev: &Development,
    layout: &Layout,
    fresco: Option<&Fresco>,
    print: &Print,
) -> std::io::Result<(u32, u32, Vec<u8>)> {
    use std::io::Write as _;
    let r = Renderer::new(dev, layout, fresco, print, false)?;
    let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
    for s in 0..r.bins.len() {
        z.write_all(&r.strip(s).bytes())?;
    }
    Ok((r.width, r.height, z.finish()?))
}

/// The outlines of every placed island (its outer boundary and any holes), pixel segments
/// with their colour.
fn outlines(dev: &Development, layout: &Layout, ppm: f64) -> Vec<(DVec2, DVec2, [f32; 3])> {
    let mut out = Vec::new();
    for place in &layout.placements {
        let island = &dev.islands[place.island];
        for l in &island.loops {
            for i in 0..l.len() {
                let (a, b) = (l[i], l[(i + 1) % l.len()]);
                let p =
                    |v: u32| drawing_to_px(island.plane[v as usize] + place.offset, layout, ppm);
                out.push((p(a), p(b), [0.25, 0.22, 0.2]));
            }
        }
    }
    out
}

/// Each island's name at its centre, pixels, with its size.
/// Each as large as fits across its island, and left out where it would be too small to read.
fn labels(dev: &Development, layout: &Layout, ppm: f64) -> Vec<(DVec2, String, f32)> {
    let largest: f32 = if layout.placements.len() > 1 {
        22.0
    } else {
        30.0
    };
    layout
        .placements
        .iter()
        .filter_map(|place| {
            let island = &dev.islands[place.island];
            let centre = drawing_to_px(place.offset + island.size_m * 0.5, layout, ppm);
            let width = font::layout(&island.name, largest).width as f64;
            let fits = (island.size_m.x * ppm * 0.9 / width.max(1.0)) as f32;
            let size = largest * fits.min(1.0);
            (size >= 9.0).then(|| (centre, island.name.clone(), size))
        })
        .collect()
}

/// The title across the top, and the scale bar (1 m in ten 10 cm blocks) with its legend at
/// the bottom left.
fn draw_furniture(strip: &mut Strip, layout: &Layout, print: &Print, height: u32) {
    strip.text(
        DVec2::new(MARGIN_PX as f64, 14.0),
        &layout.title,
        TITLE_SIZE,
        false,
    );
    let ppm = print.px_per_m();
    let y = height as f64 - FOOTER_PX as f64 + 20.0;
    let x0 = MARGIN_PX as f64;
    for k in 0..10 {
        let dark = k % 2 == 0;
        let (a, b) = (x0 + 0.1 * k as f64 * ppm, x0 + 0.1 * (k + 1) as f64 * ppm);
        let c = if dark { [0.05; 3] } else { [0.95; 3] };
        strip.rect(DVec2::new(a, y), DVec2::new(b, y + 10.0), c);
    }
    strip.rect(DVec2::new(x0, y - 1.0), DVec2::new(x0 + ppm, y), [0.05; 3]);
    strip.rect(
        DVec2::new(x0, y + 10.0),
        DVec2::new(x0 + ppm, y + 11.0),
        [0.05; 3],
    );
    strip.text(
        DVec2::new(x0 + ppm + 12.0, y - 6.0),
        &scale_legend(print),
        LEGEND_SIZE,
        false,
    );
}

/// A strip of rows of a sheet, linear RGB, white paper.
struct Strip {
    width: u32,
    top: u32,
    rows: u32,
    pixels: Vec<[f32; 3]>,
}

impl Strip {
    fn new(width: u32, top: u32, rows: u32) -> Strip {
        Strip {
            width,
            top,
            rows,
            pixels: vec![[1.0; 3]; (width * rows) as usize],
        }
    }

    fn slot(&mut self, x: i64, y: i64) -> Option<&mut [f32; 3]> {
        let y = y - self.top as i64;
        (x >= 0 && y >= 0 && x < self.width as i64 && y < self.rows as i64)
            .then(|| &mut self.pixels[(y as u32 * self.width + x as u32) as usize])
    }

    /// Calls `paint` with every pixel of this strip whose centre lies in triangle `p`
    /// (pixels), and its barycentric coordinates there.
    fn cover(&mut self, p: [DVec2; 3], mut paint: impl FnMut(DVec3) -> [f32; 3]) {
        let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
        if area.abs() < 1e-12 {
            return;
        }
        let y_lo = (p[0].y.min(p[1].y).min(p[2].y).floor() as i64).max(self.top as i64);
        let y_hi =
            (p[0].y.max(p[1].y).max(p[2].y).ceil() as i64).min((self.top + self.rows) as i64 - 1);
        let x_lo = (p[0].x.min(p[1].x).min(p[2].x).floor() as i64).max(0);
        let x_hi = (p[0].x.max(p[1].x).max(p[2].x).ceil() as i64).min(self.width as i64 - 1);
        for y in y_lo..=y_hi {
            for x in x_lo..=x_hi {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let w0 = (p[2] - p[1]).perp_dot(q - p[1]) / area;
                let w1 = (p[0] - p[2]).perp_dot(q - p[2]) / area;
                let w = DVec3::new(w0, w1, 1.0 - w0 - w1);
                if w.min_element() < -1e-9 {
                    continue;
                }
                let c = paint(w);
                if let Some(px) = self.slot(x, y) {
                    *px = c;
                }
            }
        }
    }

    /// Fills the pixels of triangle `t` of `island` (its corners `p` in pixels) with the fresco.
    fn texture(
        &mut self,
        p: [DVec2; 3],
        island: &Island,
        t: usize,
        fresco: &Fresco,
        lut: &[f32; 256],
    ) {
        let parent = island.mesh.parent[t] as usize;
        let bary = island.mesh.bary[t];
        let uv = &fresco.corner_uv[3 * parent..3 * parent + 3];
        let at = |b: Vec3| uv[0] * b.x + uv[1] * b.y + uv[2] * b.z;
        // Texels under one pixel, across: the square root of the triangle's area on the
        // fresco (in texels) over its area on the sheet (in pixels).
        let texel = bary.map(|b| at(b) * fresco.size());
        let on_fresco = (texel[1] - texel[0]).perp_dot(texel[2] - texel[0]).abs();
        let on_sheet = (p[1] - p[0]).perp_dot(p[2] - p[0]).abs() as f32;
        let texels = (on_fresco / on_sheet.max(1e-12)).sqrt();
        self.cover(p, |w| {
            let w = w.as_vec3();
            // Barycentric in the band's triangle → in the dome's triangle → on the fresco.
            let b = bary[0] * w.x + bary[1] * w.y + bary[2] * w.z;
            fresco.sample(at(b), texels, lut)
        });
    }

    /// Fills triangle `p` (pixels) in one colour.
    fn fill(&mut self, p: [DVec2; 3], c: [f32; 3]) {
        self.cover(p, |_| c);
    }

    fn rect(&mut self, min: DVec2, max: DVec2, c: [f32; 3]) {
        for y in min.y.round() as i64..max.y.round() as i64 {
            for x in min.x.round() as i64..max.x.round() as i64 {
                if let Some(px) = self.slot(x, y) {
                    *px = c;
                }
            }
        }
    }

    fn line(&mut self, a: DVec2, b: DVec2, c: [f32; 3]) {
        let top = self.top as f64 - 1.0;
        let bottom = (self.top + self.rows) as f64 + 1.0;
        if a.y.max(b.y) < top || a.y.min(b.y) > bottom {
            return;
        }
        let steps = (a.distance(b) * 1.5).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let q = a + (b - a) * (s as f64 / steps as f64);
            if let Some(px) = self.slot(q.x as i64, q.y as i64) {
                *px = c;
            }
        }
    }

    /// A line of text in the bundled font, dark on a white halo; `at` its top left, or its
    /// centre when `centred`.
    fn text(&mut self, at: DVec2, s: &str, size: f32, centred: bool) {
        let line = font::layout(s, size);
        let (x0, baseline) = line.placed((at.x as f32, at.y as f32), centred);
        let (top, bottom) = (baseline - line.ascent - 4.0, baseline + line.descent + 4.0);
        if bottom < self.top as f32 || top > (self.top + self.rows) as f32 {
            return;
        }
        let r = (size / 10.0).round().max(1.0) as i64;
        line.draw_halo(x0, baseline, r, |x, y, a| self.blend(x, y, [1.0; 3], a));
        line.draw(x0, baseline, |x, y, a| {
            self.blend(x, y, [0.08, 0.06, 0.05], a)
        });
    }

    fn blend(&mut self, x: i64, y: i64, c: [f32; 3], a: f32) {
        if let Some(px) = self.slot(x, y) {
            let a = a.clamp(0.0, 1.0);
            for k in 0..3 {
                px[k] = px[k] * (1.0 - a) + c[k] * a;
            }
        }
    }

    /// The strip as sRGB bytes, row after row.
    fn bytes(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| p.map(linear_to_srgb8))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dome::development::{DevelopOptions, corner_uvs, develop};
    use crate::dome::{SegmentOptions, segment_dome};
    use crate::generate::dome::{DomeSpec, Variant, shell_with};
    use crate::progress::Progress;

    #[test]
    fn a_zone_s_sheet_and_the_pdf_s_raster_drawn_together_are_each_as_drawn_alone() {
        let mesh = shell_with(&DomeSpec::default(), Variant::Quads, 120, 30);
        let progress = Progress::default();
        let seg = segment_dome(&mesh, &SegmentOptions::default(), &progress).unwrap();
        let dev = develop(&mesh, &seg, &DevelopOptions::default(), &progress).unwrap();
        let image = image::RgbImage::from_fn(64, 64, |x, y| {
            image::Rgb([(x * 4) as u8, (y * 4) as u8, 90])
        });
        let uv = corner_uvs(&mesh);
        let fresco = Fresco::new(&image, &uv);
        let print = Print {
            scale: 50.0,
            dpi: 60.0,
        };
        let dir = tempfile::tempdir().unwrap();
        for k in [0, dev.islands.len() - 1] {
            let layout = zone_layout(&dev, k, &print);
            let (both, alone) = (dir.path().join("both.png"), dir.path().join("alone.png"));
            let raster = write_sheet_and_raster(&both, &dev, &layout, &fresco, &print).unwrap();
            write_sheet(&alone, &dev, &layout, &fresco, &print).unwrap();
            assert_eq!(
                std::fs::read(&both).unwrap(),
                std::fs::read(&alone).unwrap()
            );
            let drawn = render_compressed(&dev, &layout, Some(&fresco), &print).unwrap();
            assert_eq!(raster, drawn, "zone {k}");
            // The PDF's raster has no names: it differs from the sheet's pixels.
            let sheet = image::open(&both).unwrap().to_rgb8();
            let plain = render_image(&dev, &layout, Some(&fresco), &print).unwrap();
            assert_ne!(sheet.as_raw(), &plain.2, "zone {k}");
        }
    }
}
