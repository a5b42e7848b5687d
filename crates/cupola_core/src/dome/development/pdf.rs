//! The development as a vector PDF at true scale, for the restoration file and the printer:
//! a cover with the key plan and the table of every zone's sides, then every zone (and the
//! cap) at 1:N on pages of its own — the fresco as an embedded raster under the zone's
//! outline, its four sides drawn and each labelled with its length on the surface, its name,
//! a scale bar and a title block.
//!
//! A zone larger than a page at its scale (a 3 m fuse at 1:10 is 30 cm wide) is tiled over
//! pages of the chosen paper (A4 to A0, portrait or landscape, whichever needs fewer) that
//! overlap by [`OVERLAP_MM`]: each page has crop marks at the corners of its drawing window,
//! a dashed line where the next page's drawing begins, and its place in the grid (rows A, B,
//! … from the top, columns 1, 2, … from the left).
//!
//! The drawing goes from metres to points by the scale and a translation only (no rotation,
//! no fitting to the page), so a length read off the file at 1:N is the development's. Each
//! side is one path in a marked-content sequence `/Side <</Zone (S1-A1) /Side /La>>`, so a
//! program can find and measure it. Text is the bundled DejaVu Sans, embedded whole (not
//! subset) with its Unicode map, so zone names copy and search.

use super::sheets::{Fresco, Print, collage_layout, px_to_drawing, render_compressed, zone_layout};
use super::{Development, Island};
use crate::io::pdf::{Align, Type, image as draw_image, polyline, rect, text};
pub use crate::io::pdf::{PT_PER_MM, Paper};
use glam::DVec2;
use pdf_writer::types::LineCapStyle;
use pdf_writer::{Content, Finish, Name, Pdf, Ref, TextStr};
use rayon::prelude::*;

/// Margin round every page; the title block sits inside it, under the drawing.
const MARGIN_MM: f64 = 10.0;
const FOOTER_MM: f64 = 22.0;
/// Room round a zone for its side labels.
const PAD_MM: f64 = 8.0;
/// How far neighbouring pages of a tiled zone repeat each other's drawing.
pub const OVERLAP_MM: f64 = 10.0;

/// How one zone's drawing is cut into pages.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tiling {
    pub landscape: bool,
    pub columns: usize,
    pub rows: usize,
    /// The drawing on paper: the zone at scale and the room round it, millimetres.
    pub drawing_mm: DVec2,
    /// The part of a page that shows the drawing, millimetres.
    pub window_mm: DVec2,
}

impl Tiling {
    /// The tiling of a drawing of `drawing_mm` on `paper` that needs the fewest pages (of two
    /// that need as many, the one whose pages are turned as the drawing is).
    pub fn of(drawing_mm: DVec2, paper: Paper) -> Tiling {
        let tiling = |landscape: bool| {
            let page = oriented(paper, landscape);
            let window = page - DVec2::new(2.0 * MARGIN_MM, 2.0 * MARGIN_MM + FOOTER_MM);
            let count = |need: f64, room: f64| {
                if need <= room {
                    1
                } else {
                    ((need - OVERLAP_MM) / (room - OVERLAP_MM)).ceil() as usize
                }
            };
            Tiling {
                landscape,
                columns: count(drawing_mm.x, window.x),
                rows: count(drawing_mm.y, window.y),
                drawing_mm,
                window_mm: window,
            }
        };
        let (portrait, landscape) = (tiling(false), tiling(true));
        let wide = drawing_mm.x > drawing_mm.y;
        match landscape.pages().cmp(&portrait.pages()) {
            std::cmp::Ordering::Less => landscape,
            std::cmp::Ordering::Equal if wide => landscape,
            _ => portrait,
        }
    }

    pub fn pages(&self) -> usize {
        self.columns * self.rows
    }

    /// The lower left, in the drawing's millimetres, of what the page in `column` and `row`
    /// (from the top) shows; a drawing that fits one page across is centred on it.
    pub fn window_origin(&self, column: usize, row: usize) -> DVec2 {
        let step = self.window_mm - DVec2::splat(OVERLAP_MM);
        let x = if self.columns == 1 {
            0.5 * (self.drawing_mm.x - self.window_mm.x)
        } else {
            column as f64 * step.x
        };
        let y = if self.rows == 1 {
            0.5 * (self.drawing_mm.y - self.window_mm.y)
        } else {
            self.drawing_mm.y - row as f64 * step.y - self.window_mm.y
        };
        DVec2::new(x, y)
    }
}

fn oriented(paper: Paper, landscape: bool) -> DVec2 {
    paper.oriented_mm(landscape)
}

/// How the pages of `island` at `print`'s scale are cut from `paper`.
pub fn zone_tiling(island: &Island, print: &Print, paper: Paper) -> Tiling {
    Tiling::of(
        island.size_m * (1000.0 / print.scale) + DVec2::splat(2.0 * PAD_MM),
        paper,
    )
}

/// A page's place in its zone's grid: rows A, B, … from the top, columns 1, 2, ….
pub fn tile_name(column: usize, row: usize) -> String {
    let mut letters = String::new();
    let mut r = row + 1;
    while r > 0 {
        letters.insert(0, (b'A' + ((r - 1) % 26) as u8) as char);
        r = (r - 1) / 26;
    }
    format!("{letters}{}", column + 1)
}

/// Where a side's length is written: the middle of its chain by arc length, the chain's
/// direction there turned to read left to right (or upwards), and the unit normal facing
/// away from `centre`. `None` for a chain with no length.
pub(crate) fn side_label(points: &[DVec2], centre: DVec2) -> Option<(DVec2, DVec2, DVec2)> {
    let total: f64 = points.windows(2).map(|w| w[0].distance(w[1])).sum();
    if total <= 0.0 {
        return None;
    }
    let mut walked = 0.0;
    for w in points.windows(2) {
        let l = w[0].distance(w[1]);
        if l > 0.0 && walked + l >= 0.5 * total {
            let at = w[0] + (w[1] - w[0]) * ((0.5 * total - walked) / l);
            let mut along = (w[1] - w[0]) / l;
            if along.x < -1e-9 || (along.x.abs() <= 1e-9 && along.y < 0.0) {
                along = -along;
            }
            let mut out = along.perp();
            if out.dot(at - centre) < 0.0 {
                out = -out;
            }
            return Some((at, along, out));
        }
        walked += l;
    }
    None
}

/// The sides of an island, named as in the report, with their lengths on the surface.
pub(crate) fn named_sides(i: &Island) -> [(&'static str, &[u32], f64); 4] {
    let l = i.lengths;
    [
        ("La", &i.sides.left, l.la),
        ("Ld", &i.sides.bottom, l.ld),
        ("Lr", &i.sides.right, l.lr),
        ("Lt", &i.sides.top, l.lt),
    ]
}

/// What the PDF says of where the development comes from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TitleBlock {
    /// The model (and node) developed.
    pub source: String,
    /// The day it was made, as the reader reads dates (`2026-12-22`).
    pub date: String,
}

/// The development as a PDF on `paper`, the fresco (when given) under each zone; every page
/// counted and named as [`Tiling`] cuts it.
pub fn development_pdf(
    dev: &Development,
    fresco: Option<&Fresco>,
    print: &Print,
    paper: Paper,
    title: &TitleBlock,
) -> Result<Vec<u8>, String> {
    // Every zone's raster drawn on all cores.
    let rasters: Vec<Option<Raster>> = dev
        .islands
        .par_iter()
        .enumerate()
        .map(|(k, island)| {
            fresco
                .map(|f| {
                    render_compressed(dev, &zone_layout(dev, k, print), Some(f), print)
                        .map_err(|e| format!("the PDF's raster of {}: {e}", island.name))
                })
                .transpose()
        })
        .collect::<Result<_, String>>()?;
    pdf_with_rasters(dev, &rasters, print, paper, title)
}

/// A zone's raster as [`render_compressed`] gives it: width, height, compressed rows.
pub(crate) type Raster = (u32, u32, Vec<u8>);

/// [`development_pdf`] with each island's raster drawn already (`None`: no fresco under it).
pub(crate) fn pdf_with_rasters(
    dev: &Development,
    rasters: &[Option<Raster>],
    print: &Print,
    paper: Paper,
    title: &TitleBlock,
) -> Result<Vec<u8>, String> {
    let mm_per_m = 1000.0 / print.scale;
    let tilings: Vec<Tiling> = dev
        .islands
        .iter()
        .map(|i| zone_tiling(i, print, paper))
        .collect();
    let cover = Cover::new(dev, print, paper, title);
    let total_pages = cover.pages() + tilings.iter().map(Tiling::pages).sum::<usize>();

    let mut pdf = Pdf::new();
    let mut alloc = crate::io::pdf::refs();
    let (catalog, tree, info) = (alloc(), alloc(), alloc());
    let (type0, cid, descriptor, file, cmap) = (alloc(), alloc(), alloc(), alloc(), alloc());
    let mut ty = Type::default();
    let mut pages: Vec<Ref> = Vec::with_capacity(total_pages);
    let mut page_no = 0;
    let noun = dev.surface.noun();

    let mut put_page = |pdf: &mut Pdf,
                        alloc: &mut dyn FnMut() -> Ref,
                        size_mm: DVec2,
                        content: Content,
                        image: Option<(Name, Ref)>| {
        let (page, stream) = (alloc(), alloc());
        let images: Vec<(Name, Ref)> = image.into_iter().collect();
        crate::io::pdf::page(pdf, [page, stream], tree, size_mm, content, type0, &images);
        pages.push(page);
    };

    // The cover and the table.
    for part in 0..cover.pages() {
        page_no += 1;
        let size = paper.size_mm();
        let mut c = Content::new();
        cover.draw(&mut c, &mut ty, dev, print, paper, title, part, &tilings);
        footer_line(
            &mut c,
            &mut ty,
            &format!(
                "Cupola — development of the {noun} — {} — page {page_no} of {total_pages}",
                title.date
            ),
        );
        put_page(&mut pdf, &mut alloc, size, c, None);
    }

    // Every zone at scale.
    for ((k, island), raster) in dev.islands.iter().enumerate().zip(rasters) {
        let layout = zone_layout(dev, k, print);
        let image = match raster {
            Some((w, h, bytes)) => {
                let (w, h) = (*w, *h);
                let id = alloc();
                crate::io::pdf::image_xobject(&mut pdf, id, (w, h), bytes, true);
                let ppm = print.px_per_m();
                // The raster's corners in the drawing's millimetres.
                let lower_left = px_to_drawing(DVec2::new(0.0, h as f64), &layout, ppm);
                let size = DVec2::new(w as f64, h as f64) / ppm;
                Some((id, lower_left * mm_per_m, size * mm_per_m))
            }
            None => None,
        };
        let tiling = tilings[k];
        let name = format!("Im{k}");
        for row in 0..tiling.rows {
            for column in 0..tiling.columns {
                page_no += 1;
                let size = oriented(paper, tiling.landscape);
                let mut c = Content::new();
                let zone = ZonePage {
                    island,
                    tiling: &tiling,
                    column,
                    row,
                    mm_per_m,
                };
                zone.drawing(
                    &mut c,
                    &mut ty,
                    image.map(|(_, at, size)| (Name(name.as_bytes()), at, size)),
                );
                zone.marks(&mut c);
                zone.title_block(&mut c, &mut ty, size, print, paper);
                footer_line(
                    &mut c,
                    &mut ty,
                    &format!(
                        "Cupola — development of the {noun} of {} — {} — page {page_no} of \
                         {total_pages}",
                        title.source, title.date
                    ),
                );
                put_page(
                    &mut pdf,
                    &mut alloc,
                    size,
                    c,
                    image.map(|(id, _, _)| (Name(name.as_bytes()), id)),
                );
            }
        }
    }

    pdf.pages(tree)
        .kids(pages.iter().copied())
        .count(pages.len() as i32);
    pdf.catalog(catalog).pages(tree);
    pdf.document_info(info)
        .title(TextStr(&format!(
            "Development of the {noun} of {} at 1:{}",
            title.source, print.scale
        )))
        .creator(TextStr("Cupola"));
    ty.write(&mut pdf, [type0, cid, descriptor, file, cmap]);
    Ok(pdf.finish())
}

/// The last line of every page: what it is and which page.
fn footer_line(c: &mut Content, ty: &mut Type, s: &str) {
    c.set_fill_gray(0.3);
    text(
        c,
        ty,
        DVec2::new(MARGIN_MM, MARGIN_MM),
        DVec2::X,
        s,
        7.0,
        Align::Left,
    );
    c.set_fill_gray(0.0);
}

/// One page of one zone's drawing.
struct ZonePage<'a> {
    island: &'a Island,
    tiling: &'a Tiling,
    column: usize,
    row: usize,
    mm_per_m: f64,
}

impl ZonePage<'_> {
    /// The drawing window's lower left on the page, millimetres.
    fn window_at() -> DVec2 {
        DVec2::new(MARGIN_MM, MARGIN_MM + FOOTER_MM)
    }

    /// A point of the development (metres) in the drawing's millimetres.
    fn at(&self, p: DVec2) -> DVec2 {
        DVec2::splat(PAD_MM) + p * self.mm_per_m
    }

    /// The fresco, the outline, the sides with their lengths and the name, clipped to the
    /// window and placed by a translation only.
    fn drawing(&self, c: &mut Content, ty: &mut Type, image: Option<(Name, DVec2, DVec2)>) {
        let window = Self::window_at();
        let shift = (window - self.tiling.window_origin(self.column, self.row)) * PT_PER_MM;
        c.save_state();
        rect(c, window, self.tiling.window_mm);
        c.clip_nonzero();
        c.end_path();
        c.transform([1.0, 0.0, 0.0, 1.0, shift.x as f32, shift.y as f32]);
        if let Some((name, lower_left, size)) = image {
            draw_image(c, name, lower_left + DVec2::splat(PAD_MM), size);
        }
        let i = self.island;
        let point = |v: &u32| self.at(i.plane[*v as usize]);
        c.set_line_cap(LineCapStyle::RoundCap);
        // Every boundary (holes, the eye) thin; the sides over them.
        c.set_stroke_gray(0.35);
        c.set_line_width((0.18 * PT_PER_MM) as f32);
        c.begin_marked_content(Name(b"Outline"));
        for l in &i.loops {
            polyline(c, l.iter().map(point), true);
        }
        c.end_marked_content();
        c.set_stroke_rgb(0.1, 0.08, 0.06);
        c.set_line_width((0.35 * PT_PER_MM) as f32);
        let centre = self.at(i.size_m * 0.5);
        for (side, chain, length) in named_sides(i) {
            if chain.len() < 2 {
                continue;
            }
            let mut mark = c.begin_marked_content_with_properties(Name(b"Side"));
            mark.properties()
                .pair(Name(b"Zone"), TextStr(&i.name))
                .pair(Name(b"Side"), Name(side.as_bytes()));
            mark.finish();
            polyline(c, chain.iter().map(point), false);
            c.end_marked_content();
            let points: Vec<DVec2> = chain.iter().map(point).collect();
            if let Some((at, along, out)) = side_label(&points, centre) {
                let size = 7.0;
                // Outside the side: the baseline 1.5 mm off it, or the letters' height more
                // where they hang below it.
                let above = out.dot(along.perp()) > 0.0;
                let gap = if above {
                    1.5
                } else {
                    1.5 + 0.72 * size / PT_PER_MM
                };
                text(
                    c,
                    ty,
                    at + out * gap,
                    along,
                    &format!("{side} {length:.3} m"),
                    size,
                    Align::Centre,
                );
            }
        }
        let size = 14.0f64.min(0.8 * i.size_m.x * self.mm_per_m * PT_PER_MM / 3.0);
        if size >= 5.0 {
            text(c, ty, centre, DVec2::X, &i.name, size, Align::Centre);
        }
        c.restore_state();
    }

    /// Crop marks at the window's corners, and a dashed line where a neighbouring page's
    /// drawing begins.
    fn marks(&self, c: &mut Content) {
        let (lo, size) = (Self::window_at(), self.tiling.window_mm);
        let hi = lo + size;
        c.set_stroke_gray(0.0);
        c.set_line_width((0.1 * PT_PER_MM) as f32);
        let (gap, long) = (1.5, 6.0);
        for corner in [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)] {
            let sx = if corner.x > lo.x { 1.0 } else { -1.0 };
            let sy = if corner.y > lo.y { 1.0 } else { -1.0 };
            let horizontal = [
                corner + DVec2::new(sx * gap, 0.0),
                corner + DVec2::new(sx * long, 0.0),
            ];
            let vertical = [
                corner + DVec2::new(0.0, sy * gap),
                corner + DVec2::new(0.0, sy * long),
            ];
            polyline(c, horizontal, false);
            polyline(c, vertical, false);
        }
        let t = self.tiling;
        c.set_dash_pattern([(2.0 * PT_PER_MM) as f32, (1.5 * PT_PER_MM) as f32], 0.0);
        if self.column + 1 < t.columns {
            let x = hi.x - OVERLAP_MM;
            polyline(c, [DVec2::new(x, lo.y), DVec2::new(x, hi.y)], false);
        }
        if self.row + 1 < t.rows {
            let y = lo.y + OVERLAP_MM;
            polyline(c, [DVec2::new(lo.x, y), DVec2::new(hi.x, y)], false);
        }
        c.set_dash_pattern([], 0.0);
    }

    /// The zone's name and page, its four sides on the surface and in the development, and
    /// the scale bar.
    fn title_block(
        &self,
        c: &mut Content,
        ty: &mut Type,
        page: DVec2,
        print: &Print,
        paper: Paper,
    ) {
        let i = self.island;
        let t = self.tiling;
        // Clear of the crop marks, which reach 6 mm under the window.
        let top = MARGIN_MM + FOOTER_MM - 9.5;
        let place = if t.pages() > 1 {
            format!(
                "   sheet {} of {} × {}",
                tile_name(self.column, self.row),
                t.rows,
                t.columns
            )
        } else {
            String::new()
        };
        let name = format!("{}{place}", i.name);
        c.set_fill_gray(0.0);
        text(
            c,
            ty,
            DVec2::new(MARGIN_MM, top),
            DVec2::X,
            &name,
            12.0,
            Align::Left,
        );
        let sides: Vec<(&str, f64, f64)> = named_sides(i)
            .into_iter()
            .zip([i.lengths.las, i.lengths.lds, i.lengths.lrs, i.lengths.lts])
            .filter(|((_, chain, _), _)| chain.len() >= 2)
            .map(|((side, _, on_surface), developed)| (side, on_surface, developed))
            .collect();
        let row = |pick: fn(&(&str, f64, f64)) -> f64| {
            let cells: Vec<String> = sides
                .iter()
                .map(|s| format!("{} {:.3}", s.0, pick(s)))
                .collect();
            format!("{} m", cells.join("   "))
        };
        let worst = i.lengths.worst_side();
        let lines = [
            ("on the surface", row(|s| s.1)),
            (
                "developed",
                format!(
                    "{}   worst side {:.1} mm ({:.2} mm on paper)",
                    row(|s| s.2),
                    worst * 1e3,
                    worst * 1e3 / print.scale
                ),
            ),
        ];
        let values_at = MARGIN_MM + 22.0;
        let mut widest = Type::width(&name, 12.0) / PT_PER_MM;
        for (k, (label, values)) in lines.iter().enumerate() {
            let y = top - 4.5 - 3.8 * k as f64;
            text(
                c,
                ty,
                DVec2::new(MARGIN_MM, y),
                DVec2::X,
                label,
                8.0,
                Align::Left,
            );
            text(
                c,
                ty,
                DVec2::new(values_at, y),
                DVec2::X,
                values,
                8.0,
                Align::Left,
            );
            widest = widest.max(22.0 + Type::width(values, 8.0) / PT_PER_MM);
        }
        scale_bar(
            c,
            ty,
            DVec2::new(page.x - MARGIN_MM, top - 5.0),
            page.x - 2.0 * MARGIN_MM - widest - 8.0,
            print,
            &format!("1:{} on {}", print.scale, paper.name()),
        );
    }
}

/// A scale bar ending at `right` (millimetres): the longest round length of the surface
/// that fits in `room_mm` (at most 80 mm) at the scale, in ten blocks, labelled.
fn scale_bar(
    c: &mut Content,
    ty: &mut Type,
    right: DVec2,
    room_mm: f64,
    print: &Print,
    legend: &str,
) {
    let mm_per_m = 1000.0 / print.scale;
    let room_mm = room_mm.clamp(20.0, 80.0);
    let metres = [
        0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0,
    ]
    .into_iter()
    .rev()
    .find(|m| m * mm_per_m <= room_mm)
    .unwrap_or(0.01);
    let length = metres * mm_per_m;
    let lo = right - DVec2::new(length, 0.0);
    let block = length / 10.0;
    c.set_stroke_gray(0.0);
    c.set_line_width((0.15 * PT_PER_MM) as f32);
    for k in 0..10 {
        c.set_fill_gray(if k % 2 == 0 { 0.0 } else { 1.0 });
        rect(
            c,
            lo + DVec2::new(block * k as f64, 0.0),
            DVec2::new(block, 2.0),
        );
        c.fill_nonzero_and_stroke();
    }
    c.set_fill_gray(0.0);
    let label = |m: f64| {
        if metres < 1.0 {
            format!("{:.0} cm", m * 100.0)
        } else {
            format!("{m} m")
        }
    };
    for (f, m) in [(0.0, 0.0), (0.5, 0.5 * metres), (1.0, metres)] {
        text(
            c,
            ty,
            lo + DVec2::new(length * f, 3.0),
            DVec2::X,
            &if m == 0.0 { "0".to_string() } else { label(m) },
            7.0,
            Align::Centre,
        );
    }
    text(
        c,
        ty,
        right - DVec2::new(0.0, 4.5),
        DVec2::X,
        legend,
        8.0,
        Align::Right,
    );
}

/// The first pages: the title, the budget, the key plan and the table of every zone.
struct Cover {
    /// What the first page says under its title, wrapped to the page.
    lines: Vec<String>,
    /// Table rows on the first page and on each page after it.
    first: usize,
    rest: usize,
    rows: usize,
}

const ROW_MM: f64 = 4.6;
const LINE_MM: f64 = 3.8;
const COLUMNS: [&str; 11] = [
    "Zone", "La", "Las", "Ld", "Lds", "Lr", "Lrs", "Lt", "Lts", "worst mm", "pages",
];

/// `s` broken at spaces into lines no wider than `width_mm` at `size` points.
fn wrap(s: &str, size: f64, width_mm: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in s.split(' ') {
        let longer = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if !line.is_empty() && Type::width(&longer, size) / PT_PER_MM > width_mm {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        } else {
            line = longer;
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}

impl Cover {
    fn new(dev: &Development, print: &Print, paper: Paper, title: &TitleBlock) -> Cover {
        let page = paper.size_mm();
        let noun = dev.surface.noun();
        let zones = dev.islands.iter().filter(|i| i.zone.is_some()).count();
        let worst = dev.worst_side_error() * 1e3;
        let budget = match dev.budget {
            Some(b) => format!(
                "Every side of every zone within {:.1} mm on the {noun} ({:.2} mm on paper), \
                 every edge within {:.1} % of its length; the worst side is {worst:.1} mm off.",
                b.side_m * 1e3,
                b.side_m * 1e3 / print.scale,
                b.distortion * 100.0,
            ),
            None => format!(
                "The worst side of any zone is {worst:.1} mm off on the {noun} ({:.2} mm on paper).",
                worst / print.scale
            ),
        };
        let said = [
            format!(
                "{zones} zones at 1:{} on {}, the fresco at {} dpi; made {}. Lengths in metres, on \
                 the {noun} (La, Ld, Lr, Lt) and in the development (Las, Lds, Lrs, Lts).",
                print.scale,
                paper.name(),
                print.dpi,
                title.date
            ),
            budget,
            "La: the left side up the meridian (or the profile); Ld: the bottom side along the \
             section; Lr, Lt: the right and top sides. Seen from inside."
                .to_string(),
            format!(
                "A zone larger than a page is cut into sheets named by row (A, B, … from the top) \
                 and column (1, 2, … from the left); neighbours repeat {OVERLAP_MM} mm of each \
                 other, the dashed line marking where the next sheet begins."
            ),
        ];
        let width = page.x - 2.0 * MARGIN_MM;
        let lines: Vec<String> = said.iter().flat_map(|s| wrap(s, 8.0, width)).collect();
        // Under the top margin's title line and over the footer's line.
        let table = page.y - 2.0 * MARGIN_MM - 16.0;
        let top = Self::header_mm(lines.len());
        let plan = Self::plan_mm(paper);
        Cover {
            lines,
            first: ((table - top - plan) / ROW_MM).floor().max(1.0) as usize - 1,
            rest: (table / ROW_MM).floor().max(2.0) as usize - 1,
            rows: dev.islands.len(),
        }
    }

    /// Height of the title and what it says.
    fn header_mm(lines: usize) -> f64 {
        7.0 + LINE_MM * lines as f64 + 4.0
    }

    fn plan_mm(paper: Paper) -> f64 {
        0.4 * paper.size_mm().y
    }

    fn pages(&self) -> usize {
        1 + self
            .rows
            .saturating_sub(self.first)
            .div_ceil(self.rest.max(1))
    }

    #[allow(clippy::too_many_arguments)]
    fn draw(
        &self,
        c: &mut Content,
        ty: &mut Type,
        dev: &Development,
        print: &Print,
        paper: Paper,
        title: &TitleBlock,
        part: usize,
        tilings: &[Tiling],
    ) {
        let page = paper.size_mm();
        let left = MARGIN_MM;
        let width = page.x - 2.0 * MARGIN_MM;
        let mut y = page.y - MARGIN_MM - 8.0;
        let noun = dev.surface.noun();
        let (from, count) = if part == 0 {
            text(
                c,
                ty,
                DVec2::new(left, y),
                DVec2::X,
                &format!("Development of the {noun} of {}", title.source),
                16.0,
                Align::Left,
            );
            for (k, s) in self.lines.iter().enumerate() {
                text(
                    c,
                    ty,
                    DVec2::new(left, y - 7.0 - LINE_MM * k as f64),
                    DVec2::X,
                    s,
                    8.0,
                    Align::Left,
                );
            }
            y -= Self::header_mm(self.lines.len());
            let plan = Self::plan_mm(paper);
            key_plan(
                c,
                ty,
                dev,
                print,
                DVec2::new(left, y - plan),
                DVec2::new(width, plan - 6.0),
            );
            text(
                c,
                ty,
                DVec2::new(left, y - plan + 1.0),
                DVec2::X,
                "Key plan, not to scale: the zones as they follow each other seen from inside.",
                7.0,
                Align::Left,
            );
            y -= plan + 4.0;
            (0, self.first)
        } else {
            (self.first + (part - 1) * self.rest, self.rest)
        };
        let column = width / COLUMNS.len() as f64;
        // Each cell right-aligned in its column.
        let row = |c: &mut Content, ty: &mut Type, cells: &[String], y: f64| {
            for (k, s) in cells.iter().enumerate() {
                let at = DVec2::new(left + column * (k as f64 + 1.0) - 2.0, y);
                text(c, ty, at, DVec2::X, s, 8.0, Align::Right);
            }
        };
        row(c, ty, &COLUMNS.map(String::from), y);
        c.set_line_width((0.2 * PT_PER_MM) as f32);
        c.set_stroke_gray(0.0);
        polyline(
            c,
            [DVec2::new(left, y - 1.5), DVec2::new(left + width, y - 1.5)],
            false,
        );
        let mut first_page = self.pages();
        for t in &tilings[..from.min(tilings.len())] {
            first_page += t.pages();
        }
        for (n, i) in dev.islands.iter().enumerate().skip(from).take(count) {
            y -= ROW_MM;
            let l = i.lengths;
            let pages = tilings[n].pages();
            let cells = [
                i.name.clone(),
                format!("{:.3}", l.la),
                format!("{:.3}", l.las),
                format!("{:.3}", l.ld),
                format!("{:.3}", l.lds),
                format!("{:.3}", l.lr),
                format!("{:.3}", l.lrs),
                format!("{:.3}", l.lt),
                format!("{:.3}", l.lts),
                format!("{:.1}", l.worst_side() * 1e3),
                if pages == 1 {
                    format!("{}", first_page + 1)
                } else {
                    format!("{}–{}", first_page + 1, first_page + pages)
                },
            ];
            first_page += pages;
            row(c, ty, &cells, y);
        }
    }
}

/// The collage's islands, outlined and named, fitted into the box at `lo` of `size` (mm).
fn key_plan(
    c: &mut Content,
    ty: &mut Type,
    dev: &Development,
    print: &Print,
    lo: DVec2,
    size: DVec2,
) {
    let layout = collage_layout(dev, print);
    if layout.size_m.x <= 0.0 || layout.size_m.y <= 0.0 {
        return;
    }
    let fit = (size.x / layout.size_m.x).min(size.y / layout.size_m.y);
    let origin = lo + (size - layout.size_m * fit) * 0.5 + DVec2::new(0.0, 3.0);
    c.set_stroke_gray(0.2);
    c.set_line_width((0.15 * PT_PER_MM) as f32);
    for place in &layout.placements {
        let i = &dev.islands[place.island];
        let at = |v: &u32| origin + (i.plane[*v as usize] + place.offset) * fit;
        for l in &i.loops {
            polyline(c, l.iter().map(at), true);
        }
        let label = 0.6 * i.size_m.x * fit * PT_PER_MM / i.name.chars().count().max(1) as f64;
        if label >= 3.5 {
            text(
                c,
                ty,
                origin + (place.offset + i.size_m * 0.5) * fit,
                DVec2::X,
                &i.name,
                label.min(9.0),
                Align::Centre,
            );
        }
    }
}
