//! A drawing laid out on paper at 1:N, and written as PDF, SVG, PNG or DXF.
//!
//! The sheet is the smallest ISO paper (A4 to A0, either way round) that holds the drawing
//! at its scale with its margins and title block, or the paper asked for (an error names
//! the drawing's size when it does not fit), or, beyond A0, a sheet cut to size. The drawing
//! goes from metres to millimetres by the scale and a translation only, so a length read
//! off the print at 1:N is the model's. Round it: a frame with the CRS's grid — a cross at
//! every grid point, ticks and values along the frame —, a north arrow (on a view that
//! looks along the ground, a key with the way it looks), the scale bar, the dimension lines,
//! and a title block with the scene, the view, the CRS, the scale, the paper and the date.
//!
//! Every format draws the same items: the PDF and SVG as vectors with the shaded raster
//! under them, the PNG at the dpi asked for (fewer beyond 70 M pixels), the DXF in the drawing's own metres (a plan in
//! the CRS's easting and northing), by layer (`CUT`, `BEYOND`, `GRID`, `DIMENSIONS`,
//! `SHEET`), without the raster.

use super::{Drawing, Line, View};
use crate::io::dxf::Dxf;
use crate::io::pdf::{self, Align, PT_PER_MM, Paper, Type, deflate, text};
use crate::raster::canvas::Canvas;
use crate::raster::srgb::srgb_to_linear;
use base64::Engine as _;
use glam::{DVec2, DVec3};
use pdf_writer::{Content, Name, Pdf, Ref, TextStr};
use std::fmt::Write as _;
use std::path::Path;

const MARGIN_MM: f64 = 10.0;
const TITLE_MM: f64 = 24.0;
/// Room between the drawing's frame and the sheet's, for the grid's values.
const PAD_MM: f64 = 8.0;
/// Pixels of a PNG sheet at most (an A0 at 200 dpi); a larger sheet gets fewer dots per inch.
const PNG_PIXELS: f64 = 70_000_000.0;
/// The narrowest sheet the title block fits on.
const MIN_WIDTH_MM: f64 = 190.0;

/// The file formats a drawing is written in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Pdf,
    Svg,
    Png,
    Dxf,
    /// The cut and the dimensions in the CRS, for QGIS: not a sheet.
    GeoJson,
}

impl Format {
    /// The format a file's extension names.
    pub fn of_path(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "pdf" => Format::Pdf,
            "svg" => Format::Svg,
            "png" => Format::Png,
            "dxf" => Format::Dxf,
            "geojson" => Format::GeoJson,
            _ => return None,
        })
    }
}

/// What the sheet says round the drawing, and its paper.
#[derive(Clone, Debug, PartialEq)]
pub struct SheetOptions {
    /// The paper to use; `None`: the smallest that holds the drawing.
    pub paper: Option<Paper>,
    /// The scene's name, for the title block.
    pub scene: String,
    /// The day, as `2026-12-22` (today's by default).
    pub date: String,
    /// A PNG's resolution, dots per inch.
    pub dpi: f64,
}

impl Default for SheetOptions {
    fn default() -> Self {
        SheetOptions {
            paper: None,
            scene: String::new(),
            date: chrono::Local::now().format("%Y-%m-%d").to_string(),
            dpi: 150.0,
        }
    }
}

/// What an item belongs to: a DXF layer, and its weight on paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Layer {
    Cut,
    Beyond,
    Grid,
    Dimensions,
    Sheet,
}

impl Layer {
    pub const ALL: [Layer; 5] = [
        Layer::Cut,
        Layer::Beyond,
        Layer::Grid,
        Layer::Dimensions,
        Layer::Sheet,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Layer::Cut => "CUT",
            Layer::Beyond => "BEYOND",
            Layer::Grid => "GRID",
            Layer::Dimensions => "DIMENSIONS",
            Layer::Sheet => "SHEET",
        }
    }

    /// AutoCAD's colour index: white/black, greys, red.
    fn colour(self) -> u8 {
        match self {
            Layer::Cut | Layer::Sheet => 7,
            Layer::Beyond => 8,
            Layer::Grid => 9,
            Layer::Dimensions => 1,
        }
    }
}

/// One thing drawn on the sheet, in millimetres from its lower left.
#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Path {
        layer: Layer,
        points: Vec<DVec2>,
        closed: bool,
        width_mm: f64,
        grey: f64,
        fill: Option<f64>,
    },
    /// Rings filled by the even–odd rule, not stroked: the solid the plane cuts.
    Fill {
        layer: Layer,
        rings: Vec<Vec<DVec2>>,
        grey: f64,
    },
    Text {
        layer: Layer,
        at: DVec2,
        size_pt: f64,
        align: Align,
        text: String,
        grey: f64,
    },
}

/// A drawing on its paper.
#[derive(Clone, Debug, PartialEq)]
pub struct Sheet {
    pub size_mm: DVec2,
    /// The paper (`None`: cut to size beyond A0) and whether it is turned.
    pub paper: Option<Paper>,
    pub landscape: bool,
    pub items: Vec<Item>,
    /// The shaded raster and where it lies on the sheet (lower left, size; millimetres).
    pub image: Option<(super::Shade, DVec2, DVec2)>,
    /// Millimetres of the drawing's lower left, and millimetres per metre.
    pub origin_mm: DVec2,
    pub mm_per_m: f64,
    /// The drawing's coordinates at `origin_mm`.
    pub origin: DVec2,
    /// The cut and the dimensions in the CRS ([`drawing_geojson`]): what `Format::GeoJson`
    /// writes.
    pub geojson: String,
}

impl Sheet {
    /// A drawing point on the sheet.
    pub fn to_mm(&self, p: DVec2) -> DVec2 {
        self.origin_mm + (p - self.origin) * self.mm_per_m
    }

    /// A sheet point in the drawing's coordinates.
    pub fn to_drawing(&self, mm: DVec2) -> DVec2 {
        self.origin + (mm - self.origin_mm) / self.mm_per_m
    }

    /// The paper's name as the title block gives it.
    pub fn paper_name(&self) -> String {
        match self.paper {
            Some(p) => format!(
                "{}{}",
                p.name(),
                if self.landscape { " landscape" } else { "" }
            ),
            None => format!("{:.0} × {:.0} mm", self.size_mm.x, self.size_mm.y),
        }
    }

    /// The sheet in `format` (GeoJSON: the drawing's cut and dimensions in the CRS).
    pub fn write(&self, format: Format, dpi: f64) -> Vec<u8> {
        match format {
            Format::Pdf => self.pdf(),
            Format::Svg => self.svg().into_bytes(),
            Format::Png => self.png(dpi),
            Format::Dxf => self.dxf().into_bytes(),
            Format::GeoJson => self.geojson.clone().into_bytes(),
        }
    }
}

/// `drawing` in `format`, laid out on its sheet.
pub fn write_drawing(
    drawing: &Drawing,
    format: Format,
    options: &SheetOptions,
) -> Result<Vec<u8>, String> {
    Ok(sheet(drawing, options)?.write(format, options.dpi))
}

/// The cut and the dimensions as GeoJSON in the CRS: each a LineString of `[E, N, H]` on the
/// cut plane (a closed loop's first point repeated), with its layer, the view, its length
/// and whether it goes round material. The lines beyond are projections, with no place of
/// their own in the CRS: they stay on the sheets.
pub fn drawing_geojson(d: &Drawing) -> String {
    use serde_json::{Value, json};
    let o = d.origin;
    let crs = |p: DVec2| {
        let q = d.frame.from_drawing(p, 0.0);
        let r = |v: f64| (v * 1e4).round() / 1e4;
        json!([r(q.x + o.e), r(q.y + o.n), r(q.z + o.h)])
    };
    let title = d.view.title();
    let mut features: Vec<Value> = Vec::new();
    for l in &d.cut {
        let mut coordinates: Vec<Value> = l.points.iter().map(|&p| crs(p)).collect();
        if l.closed
            && let Some(first) = coordinates.first().cloned()
        {
            coordinates.push(first);
        }
        let length = l.length();
        features.push(json!({
            "type": "Feature",
            "geometry": { "type": "LineString", "coordinates": coordinates },
            "properties": {
                "layer": "cut",
                "view": title,
                "length": (length * 1e4).round() / 1e4,
                "closed": l.closed,
                "solid": l.solid,
            },
        }));
    }
    for &(a, b) in &d.dimensions {
        features.push(json!({
            "type": "Feature",
            "geometry": { "type": "LineString", "coordinates": [crs(a), crs(b)] },
            "properties": {
                "layer": "dimension",
                "view": title,
                "length": (a.distance(b) * 1e4).round() / 1e4,
            },
        }));
    }
    let collection = json!({
        "type": "FeatureCollection",
        "name": format!("Cupola drawing: {title}"),
        "crs": { "type": "name", "properties": { "name": crate::visit::crs_urn(&d.crs) } },
        "features": features,
    });
    serde_json::to_string_pretty(&collection).unwrap_or_default() + "\n"
}

/// The part of a polyline inside the box `lo`–`hi`, in pieces (Liang–Barsky on each
/// segment).
pub fn clip(points: &[DVec2], closed: bool, lo: DVec2, hi: DVec2) -> Vec<Vec<DVec2>> {
    let mut pts = points.to_vec();
    if closed && let Some(&first) = points.first() {
        pts.push(first);
    }
    let inside = |p: DVec2| p.cmpge(lo).all() && p.cmple(hi).all();
    if pts.iter().all(|&p| inside(p)) {
        return if pts.len() > 1 { vec![pts] } else { Vec::new() };
    }
    let mut out = Vec::new();
    let mut run: Vec<DVec2> = Vec::new();
    for w in pts.windows(2) {
        let (p, q) = (w[0], w[1]);
        let d = q - p;
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (den, num) in [
            (-d.x, p.x - lo.x),
            (d.x, hi.x - p.x),
            (-d.y, p.y - lo.y),
            (d.y, hi.y - p.y),
        ] {
            if den == 0.0 {
                if num < 0.0 {
                    t0 = 1.0;
                    t1 = 0.0;
                }
            } else {
                let t = num / den;
                if den < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if t0 > t1 {
            if run.len() > 1 {
                out.push(std::mem::take(&mut run));
            }
            run.clear();
            continue;
        }
        let (a, b) = (p + d * t0, p + d * t1);
        if run.last() != Some(&a) {
            if run.len() > 1 {
                out.push(std::mem::take(&mut run));
            }
            run = vec![a];
        }
        run.push(b);
        if t1 < 1.0 {
            if run.len() > 1 {
                out.push(std::mem::take(&mut run));
            }
            run.clear();
        }
    }
    if run.len() > 1 {
        out.push(run);
    }
    out
}

/// A closed ring cut to the box `lo`–`hi` (Sutherland–Hodgman: a ring that leaves the box
/// runs along its edge, which fills the same).
pub fn clip_ring(ring: &[DVec2], lo: DVec2, hi: DVec2) -> Vec<DVec2> {
    let mut out = ring.to_vec();
    let planes: [(DVec2, f64); 4] = [
        (DVec2::X, lo.x),
        (-DVec2::X, -hi.x),
        (DVec2::Y, lo.y),
        (-DVec2::Y, -hi.y),
    ];
    for (n, c) in planes {
        let input = std::mem::take(&mut out);
        let Some(&last) = input.last() else {
            break;
        };
        let mut prev = last;
        for &p in &input {
            let (dp, dq) = (prev.dot(n) - c, p.dot(n) - c);
            if dq >= 0.0 {
                if dp < 0.0 {
                    out.push(prev + (p - prev) * (dp / (dp - dq)));
                }
                out.push(p);
            } else if dp >= 0.0 {
                out.push(prev + (p - prev) * (dp / (dp - dq)));
            }
            prev = p;
        }
    }
    out
}

/// The fill of the solid the plane cuts through.
const POCHE_GREY: f64 = 0.62;

/// The round grid step whose lines lie at least 25 mm apart on paper.
fn grid_step(mm_per_m: f64) -> f64 {
    [
        0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0,
    ]
    .into_iter()
    .find(|g| g * mm_per_m >= 25.0)
    .unwrap_or(1000.0)
}

/// A grid value as the frame reads it.
fn grid_value(v: f64, step: f64) -> String {
    if step >= 1.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

/// `drawing` on paper.
pub fn sheet(drawing: &Drawing, options: &SheetOptions) -> Result<Sheet, String> {
    let mm_per_m = 1000.0 / drawing.scale;
    let (lo, hi) = drawing.extent;
    let drawing_mm = (hi - lo) * mm_per_m;
    let need =
        drawing_mm + DVec2::splat(2.0 * PAD_MM + 2.0 * MARGIN_MM) + DVec2::new(0.0, TITLE_MM);
    let fits = |s: DVec2| s.x >= need.x.max(MIN_WIDTH_MM) && s.y >= need.y;
    let pick = |paper: Paper| {
        let (portrait, landscape) = (paper.oriented_mm(false), paper.oriented_mm(true));
        match (fits(portrait), fits(landscape)) {
            (true, true) => Some(drawing_mm.x > drawing_mm.y),
            (false, true) => Some(true),
            (true, false) => Some(false),
            (false, false) => None,
        }
    };
    let (paper, landscape, size_mm) = match options.paper {
        Some(p) => match pick(p) {
            Some(l) => (Some(p), l, p.oriented_mm(l)),
            None => {
                return Err(format!(
                    "at 1:{} the drawing is {:.0} × {:.0} mm and does not fit {} with its \
                     margins and title block: choose a smaller scale, a larger paper, or \
                     none to have it chosen",
                    drawing.scale,
                    drawing_mm.x,
                    drawing_mm.y,
                    p.name()
                ));
            }
        },
        None => match Paper::ALL.into_iter().find_map(|p| pick(p).map(|l| (p, l))) {
            Some((p, l)) => (Some(p), l, p.oriented_mm(l)),
            None => (None, false, DVec2::new(need.x.max(MIN_WIDTH_MM), need.y)),
        },
    };
    // The drawing centred in the room above the title block.
    let room_lo = DVec2::new(MARGIN_MM, MARGIN_MM + TITLE_MM);
    let room_hi = size_mm - DVec2::splat(MARGIN_MM);
    let origin_mm = 0.5 * (room_lo + room_hi) - 0.5 * drawing_mm;
    let mut s = Sheet {
        size_mm,
        paper,
        landscape,
        items: Vec::new(),
        image: None,
        origin_mm,
        mm_per_m,
        origin: lo,
        geojson: drawing_geojson(drawing),
    };
    if let Some(shade) = &drawing.shade {
        let at = s.to_mm(shade.min);
        s.image = Some((shade.clone(), at, (shade.max - shade.min) * mm_per_m));
    }
    let path = |layer, points: Vec<DVec2>, closed, width_mm, grey| Item::Path {
        layer,
        points,
        closed,
        width_mm,
        grey,
        fill: None,
    };
    let label = |layer, at, size_pt, align, text: String| Item::Text {
        layer,
        at,
        size_pt,
        align,
        text,
        grey: 0.0,
    };

    // The fabric: beyond first, the solid cut through, the cut's lines over it.
    let mut items = Vec::new();
    // Loops round material, and the loops round air inside them (a room within its walls).
    let solid: Vec<&Line> = drawing
        .cut
        .iter()
        .filter(|l| l.closed && l.solid && l.points.len() > 2)
        .collect();
    let rings: Vec<Vec<DVec2>> = drawing
        .cut
        .iter()
        .filter(|l| l.closed && l.points.len() > 2)
        .filter(|l| {
            l.solid
                || solid
                    .iter()
                    .any(|s| crate::geometry::boundary::encloses(&s.points, l.points[0]))
        })
        .map(|l| clip_ring(&l.points, lo, hi))
        .filter(|r| r.len() > 2)
        .map(|r| r.into_iter().map(|p| s.to_mm(p)).collect())
        .collect();
    if !rings.is_empty() {
        items.push(Item::Fill {
            layer: Layer::Cut,
            rings,
            grey: POCHE_GREY,
        });
    }
    for (lines, layer, width, grey) in [
        (&drawing.beyond, Layer::Beyond, 0.18, 0.3),
        (&drawing.cut, Layer::Cut, 0.5, 0.0),
    ] {
        for Line { points, closed, .. } in lines.iter() {
            let inside = points
                .iter()
                .all(|p| p.cmpge(lo).all() && p.cmple(hi).all());
            if inside {
                items.push(path(
                    layer,
                    points.iter().map(|&p| s.to_mm(p)).collect(),
                    *closed,
                    width,
                    grey,
                ));
            } else {
                for piece in clip(points, *closed, lo, hi) {
                    items.push(path(
                        layer,
                        piece.into_iter().map(|p| s.to_mm(p)).collect(),
                        false,
                        width,
                        grey,
                    ));
                }
            }
        }
    }

    // The frame and the CRS grid.
    let (flo, fhi) = (s.to_mm(lo), s.to_mm(hi));
    items.push(path(
        Layer::Grid,
        vec![flo, DVec2::new(fhi.x, flo.y), fhi, DVec2::new(flo.x, fhi.y)],
        true,
        0.25,
        0.0,
    ));
    let step = grid_step(mm_per_m);
    let (ax, ay) = drawing.view.axes();
    let first = |v: f64| (v / step).ceil() as i64;
    let (x0, x1) = (first(lo.x), (hi.x / step).floor() as i64);
    let (y0, y1) = (first(lo.y), (hi.y / step).floor() as i64);
    for i in x0..=x1 {
        let x = s.to_mm(DVec2::new(i as f64 * step, lo.y)).x;
        items.push(path(
            Layer::Grid,
            vec![DVec2::new(x, flo.y), DVec2::new(x, flo.y + 2.0)],
            false,
            0.18,
            0.0,
        ));
        items.push(path(
            Layer::Grid,
            vec![DVec2::new(x, fhi.y), DVec2::new(x, fhi.y - 2.0)],
            false,
            0.18,
            0.0,
        ));
        items.push(label(
            Layer::Grid,
            DVec2::new(x, flo.y - 3.5),
            6.0,
            Align::Centre,
            format!("{ax} {}", grid_value(i as f64 * step, step)),
        ));
        for j in y0..=y1 {
            let c = s.to_mm(DVec2::new(i as f64 * step, j as f64 * step));
            for d in [DVec2::X, DVec2::Y] {
                items.push(path(
                    Layer::Grid,
                    vec![c - d * 1.5, c + d * 1.5],
                    false,
                    0.13,
                    0.35,
                ));
            }
        }
    }
    for j in y0..=y1 {
        let y = s.to_mm(DVec2::new(lo.x, j as f64 * step)).y;
        items.push(path(
            Layer::Grid,
            vec![DVec2::new(flo.x, y), DVec2::new(flo.x + 2.0, y)],
            false,
            0.18,
            0.0,
        ));
        items.push(path(
            Layer::Grid,
            vec![DVec2::new(fhi.x, y), DVec2::new(fhi.x - 2.0, y)],
            false,
            0.18,
            0.0,
        ));
        items.push(label(
            Layer::Grid,
            DVec2::new(flo.x - 1.0, y - 0.8),
            6.0,
            Align::Right,
            format!("{ay} {}", grid_value(j as f64 * step, step)),
        ));
    }

    // Dimension lines: the length between two points, ticked at both ends.
    for &(a, b) in &drawing.dimensions {
        let (pa, pb) = (s.to_mm(a), s.to_mm(b));
        let Some(d) = (pb - pa).try_normalize() else {
            continue;
        };
        let tick = (d + d.perp()).normalize() * 1.2;
        items.push(path(Layer::Dimensions, vec![pa, pb], false, 0.18, 0.0));
        for p in [pa, pb] {
            items.push(path(
                Layer::Dimensions,
                vec![p - tick, p + tick],
                false,
                0.35,
                0.0,
            ));
        }
        let mid = 0.5 * (pa + pb) + d.perp() * 1.5;
        items.push(label(
            Layer::Dimensions,
            mid,
            7.0,
            Align::Centre,
            format!("{:.3} m", a.distance(b)),
        ));
    }

    // The north arrow, or the key of the way a vertical view looks.
    let frame = &drawing.frame;
    let key_at = DVec2::new(room_hi.x - 12.0, room_hi.y - 14.0);
    if frame.toward.z < -std::f64::consts::FRAC_1_SQRT_2 {
        let north = DVec2::new(DVec3::Y.dot(frame.right), DVec3::Y.dot(frame.up))
            .try_normalize()
            .unwrap_or(DVec2::Y);
        let side = north.perp();
        let (tip, tail) = (key_at + north * 7.0, key_at - north * 5.0);
        items.push(Item::Path {
            layer: Layer::Sheet,
            points: vec![
                tip,
                tail + side * 3.0,
                key_at - north * 2.0,
                tail - side * 3.0,
            ],
            closed: true,
            width_mm: 0.25,
            grey: 0.0,
            fill: Some(0.0),
        });
        items.push(label(
            Layer::Sheet,
            tip + north * 2.5 - DVec2::new(0.0, 1.2),
            9.0,
            Align::Centre,
            "N".into(),
        ));
    } else {
        let circle: Vec<DVec2> = (0..36)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 36.0;
                key_at + DVec2::new(a.cos(), a.sin()) * 6.0
            })
            .collect();
        items.push(path(Layer::Sheet, circle, true, 0.18, 0.0));
        items.push(Item::Path {
            layer: Layer::Sheet,
            points: vec![
                key_at + DVec2::new(0.0, 6.0),
                key_at + DVec2::new(1.5, 0.0),
                key_at + DVec2::new(-1.5, 0.0),
            ],
            closed: true,
            width_mm: 0.18,
            grey: 0.0,
            fill: Some(0.0),
        });
        items.push(label(
            Layer::Sheet,
            key_at + DVec2::new(0.0, 7.5),
            8.0,
            Align::Centre,
            "N".into(),
        ));
        let h = super::heading(DVec2::new(frame.toward.x, frame.toward.y)).to_radians();
        let look = DVec2::new(h.sin(), h.cos());
        let (a, b) = (key_at - look * 5.0, key_at + look * 5.0);
        items.push(path(Layer::Sheet, vec![a, b], false, 0.35, 0.0));
        items.push(Item::Path {
            layer: Layer::Sheet,
            points: vec![b + look * 1.5, b + look.perp() * 1.2, b - look.perp() * 1.2],
            closed: true,
            width_mm: 0.18,
            grey: 0.0,
            fill: Some(0.0),
        });
        items.push(label(
            Layer::Sheet,
            key_at - DVec2::new(0.0, 9.5),
            6.0,
            Align::Centre,
            format!(
                "looking {}",
                super::compass(super::heading(DVec2::new(frame.toward.x, frame.toward.y)))
            ),
        ));
    }

    // The sheet's frame and its title block.
    let (blo, bhi) = (DVec2::splat(MARGIN_MM), size_mm - DVec2::splat(MARGIN_MM));
    items.push(path(
        Layer::Sheet,
        vec![blo, DVec2::new(bhi.x, blo.y), bhi, DVec2::new(blo.x, bhi.y)],
        true,
        0.5,
        0.0,
    ));
    let top = blo.y + TITLE_MM;
    items.push(path(
        Layer::Sheet,
        vec![DVec2::new(blo.x, top), DVec2::new(bhi.x, top)],
        false,
        0.35,
        0.0,
    ));
    let width = bhi.x - blo.x;
    let cells = [blo.x, blo.x + 0.3 * width, blo.x + 0.72 * width];
    for &x in &cells[1..] {
        items.push(path(
            Layer::Sheet,
            vec![DVec2::new(x, blo.y), DVec2::new(x, top)],
            false,
            0.25,
            0.0,
        ));
    }
    scale_bar(
        &mut items,
        DVec2::new(cells[0] + 4.0, blo.y + 12.0),
        cells[1] - cells[0] - 8.0,
        drawing.scale,
    );
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[0] + 4.0, blo.y + 4.0),
        10.0,
        Align::Left,
        format!("Scale 1:{}", drawing.scale),
    ));
    let view_title = drawing.view.title();
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[1] + 4.0, top - 8.0),
        11.0,
        Align::Left,
        view_title,
    ));
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[1] + 4.0, top - 15.0),
        9.0,
        Align::Left,
        options.scene.clone(),
    ));
    let coordinates = match drawing.view {
        View::Plan { .. } => "coordinates: E, N in the CRS, metres",
        View::Section { .. } => "coordinates: chainage from the first point, H in the CRS, metres",
        View::Elevation { .. } => "coordinates: distance from the left end, H in the CRS, metres",
        View::Plane { .. } => "coordinates: metres in the plane from its first point",
    };
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[1] + 4.0, top - 21.0),
        6.5,
        Align::Left,
        coordinates.into(),
    ));
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[2] + 4.0, top - 7.0),
        8.0,
        Align::Left,
        format!("CRS {}", drawing.crs),
    ));
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[2] + 4.0, top - 13.0),
        8.0,
        Align::Left,
        format!("{} · {}", s.paper_name(), options.date),
    ));
    items.push(label(
        Layer::Sheet,
        DVec2::new(cells[2] + 4.0, top - 19.0),
        8.0,
        Align::Left,
        "Cupola".into(),
    ));
    s.items = items;
    Ok(s)
}

/// A scale bar from `left` (millimetres): the longest round length that fits in `room_mm`
/// (at most 100 mm) at the scale, in blocks, labelled at its ends and middle.
fn scale_bar(items: &mut Vec<Item>, left: DVec2, room_mm: f64, scale: f64) {
    let mm_per_m = 1000.0 / scale;
    let metres = [
        0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0,
    ]
    .into_iter()
    .rev()
    .find(|m| m * mm_per_m <= room_mm.clamp(20.0, 100.0))
    .unwrap_or(0.1);
    let length = metres * mm_per_m;
    let blocks = 10;
    let block = length / blocks as f64;
    for k in 0..blocks {
        let a = left + DVec2::new(block * k as f64, 0.0);
        items.push(Item::Path {
            layer: Layer::Sheet,
            points: vec![
                a,
                a + DVec2::new(block, 0.0),
                a + DVec2::new(block, 2.0),
                a + DVec2::new(0.0, 2.0),
            ],
            closed: true,
            width_mm: 0.15,
            grey: 0.0,
            fill: Some(if k % 2 == 0 { 0.0 } else { 1.0 }),
        });
    }
    let label = |m: f64| {
        if m == 0.0 {
            "0".to_owned()
        } else if metres < 1.0 {
            format!("{:.0} cm", m * 100.0)
        } else {
            format!("{m} m")
        }
    };
    for f in [0.0, 0.5, 1.0] {
        items.push(Item::Text {
            layer: Layer::Sheet,
            at: left + DVec2::new(length * f, 3.0),
            size_pt: 7.0,
            align: Align::Centre,
            text: label(metres * f),
            grey: 0.0,
        });
    }
}

// The writers.

impl Sheet {
    fn pdf(&self) -> Vec<u8> {
        let mut pdf = Pdf::new();
        let mut alloc = crate::io::pdf::refs();
        let (catalog, tree, info, page, stream) = (alloc(), alloc(), alloc(), alloc(), alloc());
        let fonts = [alloc(), alloc(), alloc(), alloc(), alloc()];
        let image_ref = alloc();
        let mut ty = Type::default();
        let mut c = Content::new();
        if let Some((shade, at, size)) = &self.image {
            let bytes = deflate(&shade.grey);
            pdf::image_xobject(
                &mut pdf,
                image_ref,
                (shade.width, shade.height),
                &bytes,
                false,
            );
            pdf::image(&mut c, Name(b"Im0"), *at, *size);
        }
        c.set_line_join(pdf_writer::types::LineJoinStyle::RoundJoin);
        for item in &self.items {
            match item {
                Item::Path {
                    points,
                    closed,
                    width_mm,
                    grey,
                    fill,
                    ..
                } => {
                    c.set_line_width((width_mm * PT_PER_MM) as f32);
                    c.set_stroke_gray(*grey as f32);
                    pdf::path(&mut c, points.iter().copied(), *closed);
                    match fill {
                        Some(f) => {
                            c.set_fill_gray(*f as f32);
                            c.fill_nonzero_and_stroke();
                        }
                        None => {
                            c.stroke();
                        }
                    }
                }
                Item::Fill { rings, grey, .. } => {
                    c.set_fill_gray(*grey as f32);
                    for ring in rings {
                        pdf::path(&mut c, ring.iter().copied(), true);
                    }
                    c.fill_even_odd();
                }
                Item::Text {
                    at,
                    size_pt,
                    align,
                    text: s,
                    grey,
                    ..
                } => {
                    c.set_fill_gray(*grey as f32);
                    text(&mut c, &mut ty, *at, DVec2::X, s, *size_pt, *align);
                }
            }
        }
        let images: &[(Name, Ref)] = match self.image {
            Some(_) => &[(Name(b"Im0"), image_ref)],
            None => &[],
        };
        pdf::page(
            &mut pdf,
            [page, stream],
            tree,
            self.size_mm,
            c,
            fonts[0],
            images,
        );
        pdf.pages(tree).kids([page]).count(1);
        pdf.catalog(catalog).pages(tree);
        pdf.document_info(info).creator(TextStr("Cupola"));
        ty.write(&mut pdf, fonts);
        pdf.finish()
    }

    fn svg(&self) -> String {
        let h = self.size_mm.y;
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.3}mm" height="{h:.3}mm" viewBox="0 0 {w:.3} {h:.3}">"#,
            w = self.size_mm.x
        );
        let _ = writeln!(out, r#"<rect width="100%" height="100%" fill="white"/>"#);
        if let Some((shade, at, size)) = &self.image {
            let rgb = image::RgbImage::from_fn(shade.width, shade.height, |x, y| {
                let g = shade.grey[(y * shade.width + x) as usize];
                image::Rgb([g, g, g])
            });
            let png = crate::raster::png::encode_rgb(&rgb);
            let _ = writeln!(
                out,
                r#"<image x="{:.3}" y="{:.3}" width="{:.3}" height="{:.3}" preserveAspectRatio="none" href="data:image/png;base64,{}"/>"#,
                at.x,
                h - at.y - size.y,
                size.x,
                size.y,
                base64::engine::general_purpose::STANDARD.encode(png)
            );
        }
        for layer in Layer::ALL {
            let _ = writeln!(out, r#"<g id="{}">"#, layer.name());
            for item in self.items.iter() {
                match item {
                    Item::Path {
                        layer: l,
                        points,
                        closed,
                        width_mm,
                        grey,
                        fill,
                    } if *l == layer => {
                        let pts: Vec<String> = points
                            .iter()
                            .map(|p| format!("{:.3},{:.3}", p.x, h - p.y))
                            .collect();
                        let tag = if *closed { "polygon" } else { "polyline" };
                        let fill = fill.map_or("none".to_owned(), grey_css);
                        let _ = writeln!(
                            out,
                            r#"<{tag} points="{}" fill="{fill}" stroke="{}" stroke-width="{width_mm}" stroke-linejoin="round"/>"#,
                            pts.join(" "),
                            grey_css(*grey)
                        );
                    }
                    Item::Fill {
                        layer: l,
                        rings,
                        grey,
                    } if *l == layer => {
                        let mut d = String::new();
                        for ring in rings {
                            for (k, p) in ring.iter().enumerate() {
                                let _ = write!(
                                    d,
                                    "{}{:.3},{:.3} ",
                                    if k == 0 { "M" } else { "L" },
                                    p.x,
                                    h - p.y
                                );
                            }
                            d.push_str("Z ");
                        }
                        let _ = writeln!(
                            out,
                            r#"<path d="{}" fill="{}" fill-rule="evenodd" stroke="none"/>"#,
                            d.trim_end(),
                            grey_css(*grey)
                        );
                    }
                    Item::Text {
                        layer: l,
                        at,
                        size_pt,
                        align,
                        text,
                        grey,
                    } if *l == layer => {
                        let anchor = match align {
                            Align::Left => "start",
                            Align::Centre => "middle",
                            Align::Right => "end",
                        };
                        let _ = writeln!(
                            out,
                            r#"<text x="{:.3}" y="{:.3}" font-family="DejaVu Sans, sans-serif" font-size="{:.3}" text-anchor="{anchor}" fill="{}">{}</text>"#,
                            at.x,
                            h - at.y,
                            size_pt / PT_PER_MM,
                            grey_css(*grey),
                            xml_escaped(text)
                        );
                    }
                    _ => {}
                }
            }
            let _ = writeln!(out, "</g>");
        }
        out.push_str("</svg>\n");
        out
    }

    fn png(&self, dpi: f64) -> Vec<u8> {
        // A sheet cut to size beyond A0 at a fine dpi would not fit in memory: fewer dots.
        let most = (PNG_PIXELS / (self.size_mm.x * self.size_mm.y)).sqrt();
        let ppmm = (dpi / 25.4).min(most);
        let (w, h) = (
            (self.size_mm.x * ppmm).round() as u32,
            (self.size_mm.y * ppmm).round() as u32,
        );
        let mut canvas = Canvas::new(w, h, [1.0; 3]);
        let px = |p: DVec2| DVec2::new(p.x * ppmm, (self.size_mm.y - p.y) * ppmm);
        if let Some((shade, at, size)) = &self.image {
            let (a, b) = (
                px(DVec2::new(at.x, at.y + size.y)),
                px(*at + DVec2::new(size.x, 0.0)),
            );
            let lut: Vec<f32> = (0..256).map(|g| srgb_to_linear(g as f32 / 255.0)).collect();
            for y in a.y.max(0.0) as u32..(b.y.min(h as f64)) as u32 {
                for x in a.x.max(0.0) as u32..(b.x.min(w as f64)) as u32 {
                    let u = ((x as f64 + 0.5 - a.x) / (b.x - a.x) * shade.width as f64) as u32;
                    let v = ((y as f64 + 0.5 - a.y) / (b.y - a.y) * shade.height as f64) as u32;
                    let g = shade.grey
                        [(v.min(shade.height - 1) * shade.width + u.min(shade.width - 1)) as usize];
                    let l = lut[g as usize];
                    canvas.rect(
                        DVec2::new(x as f64, y as f64),
                        DVec2::new(x as f64 + 1.0, y as f64 + 1.0),
                        [l; 3],
                    );
                }
            }
        }
        for item in &self.items {
            match item {
                Item::Path {
                    points,
                    closed,
                    width_mm,
                    grey,
                    fill,
                    ..
                } => {
                    let c = [srgb_to_linear(*grey as f32); 3];
                    let pts: Vec<DVec2> = points.iter().map(|&p| px(p)).collect();
                    if let Some(f) = fill {
                        let fc = [srgb_to_linear(*f as f32); 3];
                        for k in 1..pts.len().saturating_sub(1) {
                            canvas.triangle([pts[0], pts[k], pts[k + 1]], [0.0; 3], [fc; 3]);
                        }
                    }
                    let thickness = (width_mm * ppmm).round().max(1.0) as u32;
                    for wnd in pts.windows(2) {
                        canvas.line(wnd[0], wnd[1], thickness, 0, c);
                    }
                    if *closed && pts.len() > 2 {
                        canvas.line(pts[pts.len() - 1], pts[0], thickness, 0, c);
                    }
                }
                Item::Fill { rings, grey, .. } => {
                    let c = [srgb_to_linear(*grey as f32); 3];
                    let rings: Vec<Vec<DVec2>> = rings
                        .iter()
                        .map(|r| r.iter().map(|&p| px(p)).collect())
                        .collect();
                    fill_even_odd(&mut canvas, &rings, c);
                }
                Item::Text {
                    at,
                    size_pt,
                    align,
                    text,
                    grey,
                    ..
                } => {
                    let size = (size_pt / PT_PER_MM * ppmm) as f32;
                    let line = crate::raster::font::layout(text, size);
                    let base = px(*at);
                    let x = base.x
                        - match align {
                            Align::Left => 0.0,
                            Align::Centre => 0.5 * line.width as f64,
                            Align::Right => line.width as f64,
                        };
                    canvas.text(
                        DVec2::new(x, base.y - line.ascent as f64),
                        text,
                        size,
                        false,
                        [srgb_to_linear(*grey as f32); 3],
                        None,
                    );
                }
            }
        }
        canvas.png()
    }

    fn dxf(&self) -> String {
        let layers: Vec<(&str, u8)> = Layer::ALL.iter().map(|l| (l.name(), l.colour())).collect();
        let corner = |mm: DVec2| self.to_drawing(mm).extend(0.0);
        let mut w = Dxf::with_layers(corner(DVec2::ZERO), corner(self.size_mm), &layers);
        w.section("ENTITIES");
        for item in &self.items {
            match item {
                Item::Path {
                    layer,
                    points,
                    closed,
                    ..
                } => {
                    w.polyline(
                        layer.name(),
                        points.iter().map(|&p| self.to_drawing(p)),
                        *closed,
                    );
                }
                // CAD hatches the cut itself; its outline is on CUT.
                Item::Fill { .. } => {}
                Item::Text {
                    layer,
                    at,
                    size_pt,
                    align,
                    text,
                    ..
                } => {
                    let height = size_pt / PT_PER_MM * 0.72 / self.mm_per_m;
                    let code = match align {
                        Align::Left => 0,
                        Align::Centre => 1,
                        Align::Right => 2,
                    };
                    w.text(layer.name(), self.to_drawing(*at), height, text, code);
                }
            }
        }
        w.pair(0, "ENDSEC");
        w.finish()
    }
}

/// Fills `rings` (pixels) by the even–odd rule, a row of pixel centres at a time.
fn fill_even_odd(canvas: &mut Canvas, rings: &[Vec<DVec2>], c: [f32; 3]) {
    let (mut top, mut bottom) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in rings.iter().flatten() {
        top = top.min(p.y);
        bottom = bottom.max(p.y);
    }
    if !top.is_finite() {
        return;
    }
    let rows = (top.floor().max(0.0) as i64)..=(bottom.ceil().min(canvas.height as f64) as i64);
    let mut xs = Vec::new();
    for row in rows {
        let y = row as f64 + 0.5;
        xs.clear();
        for ring in rings {
            for k in 0..ring.len() {
                let (a, b) = (ring[k], ring[(k + 1) % ring.len()]);
                if (a.y <= y) != (b.y <= y) {
                    xs.push(a.x + (y - a.y) / (b.y - a.y) * (b.x - a.x));
                }
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            let (x0, x1) = ((pair[0] - 0.5).ceil(), (pair[1] - 0.5).ceil());
            if x1 > x0 {
                canvas.rect(
                    DVec2::new(x0, row as f64),
                    DVec2::new(x1, row as f64 + 1.0),
                    c,
                );
            }
        }
    }
}

fn grey_css(g: f64) -> String {
    let v = (g.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("rgb({v},{v},{v})")
}

fn xml_escaped(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_segment_across_the_box_keeps_its_middle() {
        let pieces = clip(
            &[DVec2::new(-1.0, 0.5), DVec2::new(2.0, 0.5)],
            false,
            DVec2::ZERO,
            DVec2::ONE,
        );
        assert_eq!(
            pieces,
            vec![vec![DVec2::new(0.0, 0.5), DVec2::new(1.0, 0.5)]]
        );
        // A closed square larger than the box leaves nothing inside it.
        let square = [
            DVec2::new(-1.0, -1.0),
            DVec2::new(2.0, -1.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(-1.0, 2.0),
        ];
        assert!(clip(&square, true, DVec2::ZERO, DVec2::ONE).is_empty());
        // A polyline leaving and coming back is two pieces.
        let out_and_back = [
            DVec2::new(0.5, 0.5),
            DVec2::new(0.5, 3.0),
            DVec2::new(0.7, 0.5),
        ];
        assert_eq!(clip(&out_and_back, false, DVec2::ZERO, DVec2::ONE).len(), 2);
    }

    #[test]
    fn grid_lines_lie_at_least_25_mm_apart() {
        assert_eq!(grid_step(20.0), 2.0); // 1:50
        assert_eq!(grid_step(10.0), 5.0); // 1:100
        assert_eq!(grid_step(100.0), 0.5); // 1:10
    }
}
