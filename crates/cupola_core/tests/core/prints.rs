//! The development's vector prints read back as a printer and a CAD program read them: the
//! sides measured off the PDF's pages and off the DXF's polylines against the report, at the
//! print's scale; the tiling of zones larger than a page.

use super::analytic::{segment, spheroid};
use cupola_core::dome::development::{
    CapOptions, CapProjection, DevelopOptions, Development, Fresco, LAYERS, OVERLAP_MM, PT_PER_MM,
    Paper, Print, Tiling, TitleBlock, collage_layout, corner_uvs, develop, development_dxf,
    development_pdf, tile_name, zone_tiling,
};
use cupola_core::generate::dome::{self, DomeSpec, Variant};
use cupola_core::progress::Progress;
use glam::DVec2;
use lopdf::{Document, Object, content::Content};

/// The demo dome, developed as `cupola develop` does, with its fresco.
fn demo() -> (Development, cupola_core::geometry::Mesh) {
    let shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let d = develop(
        &shell,
        &segment(&shell),
        &DevelopOptions::default(),
        &Progress::default(),
    )
    .unwrap();
    (d, shell)
}

/// A 10 m sphere up to 0.95 of its height, its cap above 9 m developed whole: a ring.
fn sphere_with_cap() -> Development {
    let sphere = spheroid(10.0, 10.0, 0.95, 360, 80);
    let options = DevelopOptions {
        cap: Some(CapOptions {
            above_m: 9.0,
            projection: CapProjection::Orthographic,
        }),
        ..Default::default()
    };
    develop(&sphere, &segment(&sphere), &options, &Progress::default()).unwrap()
}

fn number(o: &Object) -> f64 {
    match o {
        Object::Integer(i) => *i as f64,
        Object::Real(r) => *r,
        other => panic!("not a number: {other:?}"),
    }
}

/// A PDF text string (PDFDocEncoding, or UTF-16BE after its byte order mark).
fn text(o: &Object) -> String {
    let bytes = o.as_str().unwrap();
    match bytes {
        [0xFE, 0xFF, rest @ ..] => String::from_utf16_lossy(
            &rest
                .chunks(2)
                .map(|c| u16::from_be_bytes([c[0], c[1]]))
                .collect::<Vec<_>>(),
        ),
        _ => bytes.iter().map(|&b| b as char).collect(),
    }
}

/// What a page holds: each side drawn (zone, side, length in points) and the first
/// translation of the page (where its drawing window starts).
#[derive(Default)]
struct Page {
    sides: Vec<(String, String, f64)>,
    shift: Option<DVec2>,
}

fn read_page(doc: &Document, id: lopdf::ObjectId) -> Page {
    let content = Content::decode(&doc.get_page_content(id)).unwrap();
    let mut page = Page::default();
    let mut side: Option<(String, String)> = None;
    let (mut length, mut last) = (0.0, DVec2::ZERO);
    for op in &content.operations {
        let at = |k: usize| DVec2::new(number(&op.operands[k]), number(&op.operands[k + 1]));
        match op.operator.as_str() {
            "BDC" if op.operands[0].as_name().ok() == Some(b"Side".as_slice()) => {
                let props = op.operands[1].as_dict().unwrap();
                let zone = text(props.get(b"Zone").unwrap());
                let name = props.get(b"Side").unwrap().as_name().unwrap();
                side = Some((zone, String::from_utf8_lossy(name).into_owned()));
                length = 0.0;
            }
            "EMC" => {
                if let Some((zone, name)) = side.take() {
                    page.sides.push((zone, name, length));
                }
            }
            "m" => last = at(0),
            "l" => {
                let p = at(0);
                length += p.distance(last);
                last = p;
            }
            "cm" if page.shift.is_none() => {
                let m: Vec<f64> = op.operands.iter().map(number).collect();
                assert_eq!(&m[..4], &[1.0, 0.0, 0.0, 1.0], "the drawing is only moved");
                page.shift = Some(DVec2::new(m[4], m[5]));
            }
            _ => {}
        }
    }
    page
}

/// The development's chain of vertices `chain` of island `i`, its length in the plane.
fn chain_length(plane: &[DVec2], chain: &[u32]) -> f64 {
    chain
        .windows(2)
        .map(|w| plane[w[0] as usize].distance(plane[w[1] as usize]))
        .sum()
}

#[test]
fn the_pdf_draws_every_side_at_true_scale_and_tiles_what_a_page_cannot_hold() {
    let (demo, shell) = demo();
    let image = image::open(super::root().join("assets/pisa/fresco.png"))
        .unwrap()
        .to_rgb8();
    let corner_uv = corner_uvs(&shell);
    let fresco = Fresco::new(&image, &corner_uv);
    let capped = sphere_with_cap();
    assert!(capped.islands.iter().any(|i| i.zone.is_none()), "no cap");
    // The demo's 10 m zones at 1:20 are half a metre tall: A4 cannot hold them.
    let cases = [
        (
            "demo dome 1:20 on A4",
            &demo,
            Some(&fresco),
            20.0,
            Paper::A4,
        ),
        (
            "sphere with its cap 1:100 on A3",
            &capped,
            None,
            100.0,
            Paper::A3,
        ),
    ];
    for (name, d, fresco, scale, paper) in cases {
        let print = Print { scale, dpi: 20.0 };
        let title = TitleBlock {
            source: name.into(),
            date: "2026-12-22".into(),
        };
        let bytes = development_pdf(d, fresco, &print, paper, &title).unwrap();
        // Kept for a person to look at.
        let kept = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("{}.pdf", name.replace([' ', ':'], "_")));
        std::fs::write(&kept, &bytes).unwrap();
        let doc = Document::load_mem(&bytes).unwrap();
        let pages = doc.get_pages();
        println!("{name}: {} pages, {}", pages.len(), kept.display());
        let tilings: Vec<Tiling> = d
            .islands
            .iter()
            .map(|i| zone_tiling(i, &print, paper))
            .collect();
        let zone_pages: usize = tilings.iter().map(Tiling::pages).sum();
        assert!(pages.len() > zone_pages, "{name}: no cover");
        let read: Vec<(u32, Page)> = pages
            .iter()
            .map(|(&n, &id)| (n, read_page(&doc, id)))
            .collect();
        let mut tiled = 0;
        for (k, island) in d.islands.iter().enumerate() {
            let on: Vec<&(u32, Page)> = read
                .iter()
                .filter(|(_, p)| p.sides.iter().any(|s| s.0 == island.name))
                .collect();
            let tiling = tilings[k];
            assert_eq!(on.len(), tiling.pages(), "{name}: {} pages", island.name);
            let (number, first) = on[0];
            // Each side, measured off the page at the scale, is the report's to 0.1 mm on
            // paper, and the development's own chain to a thousandth of a millimetre.
            let l = island.lengths;
            let expected = [
                ("La", &island.sides.left, l.las),
                ("Ld", &island.sides.bottom, l.lds),
                ("Lr", &island.sides.right, l.lrs),
                ("Lt", &island.sides.top, l.lts),
            ];
            for (side, chain, reported) in expected {
                let drawn: Vec<f64> = first
                    .sides
                    .iter()
                    .filter(|s| s.0 == island.name && s.1 == side)
                    .map(|s| s.2 / PT_PER_MM)
                    .collect();
                if chain.len() < 2 {
                    assert!(drawn.is_empty(), "{name}: {} {side}", island.name);
                    continue;
                }
                assert_eq!(drawn.len(), 1, "{name}: {} {side}", island.name);
                let on_paper = drawn[0];
                let at_scale = reported * 1000.0 / scale;
                assert!(
                    (on_paper - at_scale).abs() <= 0.1,
                    "{name}: {} {side} {on_paper:.3} mm on paper, the report {at_scale:.3} mm",
                    island.name
                );
                let own = chain_length(&island.plane, chain) * 1000.0 / scale;
                assert!(
                    (on_paper - own).abs() <= 1e-3,
                    "{name}: {} {side} {on_paper} vs {own}",
                    island.name
                );
            }
            let images = doc.get_page_images(pages[number]).unwrap();
            assert_eq!(images.len(), usize::from(fresco.is_some()), "{name}");
            // Neighbouring pages of a tiled zone are one window less the overlap apart.
            if tiling.columns > 1 {
                tiled += 1;
                let (a, b) = (on[0].1.shift.unwrap(), on[1].1.shift.unwrap());
                let step = (tiling.window_mm.x - OVERLAP_MM) * PT_PER_MM;
                assert!(((a.x - b.x) - step).abs() < 1e-2, "{name}: {a} {b}");
                assert!((a.y - b.y).abs() < 1e-2);
            }
            if tiling.rows > 1 {
                tiled += 1;
                let (a, b) = (on[0].1.shift.unwrap(), on[tiling.columns].1.shift.unwrap());
                let step = (tiling.window_mm.y - OVERLAP_MM) * PT_PER_MM;
                assert!(((b.y - a.y) - step).abs() < 1e-2, "{name}: {a} {b}");
            }
        }
        if paper == Paper::A4 {
            assert!(tiled > 0, "{name}: nothing was tiled");
        }
        // The names are text a reader can find.
        let found = doc.extract_text(&[read[0].0]).unwrap();
        assert!(
            d.islands.iter().take(3).all(|i| found.contains(&i.name)),
            "{name}: the cover's text: {found}"
        );
    }
}

/// A block as read: its name, its polylines (layer, closed, vertices) and texts (layer,
/// value).
type BlockRead = (
    String,
    Vec<(String, bool, Vec<DVec2>)>,
    Vec<(String, String)>,
);

/// What a DXF holds, read from its group codes as any DXF reader reads them: the header's
/// variables, the layers, each block, and the inserts (block, place).
#[derive(Default)]
struct DxfRead {
    header: Vec<(String, String)>,
    layers: Vec<String>,
    blocks: Vec<BlockRead>,
    inserts: Vec<(String, DVec2)>,
}

fn read_dxf(text: &str) -> DxfRead {
    let records = super::dxf_records(text);
    let mut read = DxfRead::default();
    let mut section = "";
    let get = |r: &[(u16, String)], code: u16| {
        r.iter()
            .find(|p| p.0 == code)
            .map(|p| p.1.clone())
            .unwrap_or_default()
    };
    let xy =
        |r: &[(u16, String)]| DVec2::new(get(r, 10).parse().unwrap(), get(r, 20).parse().unwrap());
    for (kind, r) in &records {
        match kind.as_str() {
            "SECTION" => {
                section = &r[0].1;
                if section == "HEADER" {
                    let mut var = String::new();
                    for (code, value) in r.iter().skip(1) {
                        if *code == 9 {
                            var = value.clone();
                        } else {
                            read.header.push((var.clone(), value.clone()));
                        }
                    }
                }
            }
            "LAYER" => read.layers.push(get(r, 2)),
            "BLOCK" => read.blocks.push((get(r, 2), Vec::new(), Vec::new())),
            "POLYLINE" if section == "BLOCKS" => {
                let closed = get(r, 70).parse::<u8>().unwrap() & 1 == 1;
                read.blocks
                    .last_mut()
                    .unwrap()
                    .1
                    .push((get(r, 8), closed, Vec::new()));
            }
            "VERTEX" => {
                let b = read.blocks.last_mut().unwrap();
                b.1.last_mut().unwrap().2.push(xy(r));
            }
            "TEXT" => {
                let b = read.blocks.last_mut().unwrap();
                b.2.push((get(r, 8), get(r, 1)));
            }
            "INSERT" => read.inserts.push((get(r, 2), xy(r))),
            _ => {}
        }
    }
    read
}

#[test]
fn the_dxf_holds_every_zone_as_a_block_at_true_size_in_metres() {
    let (d, _) = demo();
    let capped = sphere_with_cap();
    for d in [&d, &capped] {
        let print = Print {
            scale: 50.0,
            dpi: 100.0,
        };
        let drawing = read_dxf(&development_dxf(d, &print));
        assert!(
            drawing
                .header
                .contains(&("$ACADVER".into(), "AC1009".into()))
        );
        assert!(
            drawing.header.contains(&("$INSUNITS".into(), "6".into())),
            "metres"
        );
        for (layer, _) in LAYERS {
            assert!(drawing.layers.iter().any(|l| l == layer), "{layer}");
        }
        let layout = collage_layout(d, &print);
        assert_eq!(drawing.inserts.len(), layout.placements.len());
        for place in &layout.placements {
            let island = &d.islands[place.island];
            let (_, polylines, texts) = drawing
                .blocks
                .iter()
                .find(|b| b.0 == island.name)
                .unwrap_or_else(|| panic!("no block {}", island.name));
            let on = |layer: &str| -> Vec<(f64, bool, usize)> {
                polylines
                    .iter()
                    .filter(|p| p.0 == layer)
                    .map(|(_, closed, v)| {
                        let mut length: f64 = v.windows(2).map(|w| w[0].distance(w[1])).sum();
                        if *closed {
                            length += v[v.len() - 1].distance(v[0]);
                        }
                        (length, *closed, v.len())
                    })
                    .collect()
            };
            let outlines = on("OUTLINE");
            assert_eq!(outlines.len(), island.loops.len(), "{}", island.name);
            assert!(outlines.iter().all(|o| o.1));
            let l = island.lengths;
            for (layer, chain, reported) in [
                ("SIDE_LA", &island.sides.left, l.las),
                ("SIDE_LD", &island.sides.bottom, l.lds),
                ("SIDE_LR", &island.sides.right, l.lrs),
                ("SIDE_LT", &island.sides.top, l.lts),
            ] {
                let sides = on(layer);
                if chain.len() < 2 {
                    assert!(sides.is_empty(), "{} {layer}", island.name);
                    continue;
                }
                assert_eq!(sides.len(), 1, "{} {layer}", island.name);
                let (length, closed, count) = sides[0];
                assert!(!closed && count == chain.len());
                // 0.1 mm on paper at the scale; the development's own chain to the
                // micrometres the file keeps.
                assert!(
                    (length - reported).abs() * 1000.0 / print.scale <= 0.1,
                    "{} {layer}: {length} vs the report's {reported}",
                    island.name
                );
                let own = chain_length(&island.plane, chain);
                assert!((length - own).abs() < 1e-6 * count as f64, "{length} {own}");
            }
            assert!(texts.contains(&("LABEL".into(), island.name.clone())));
            assert_eq!(
                texts.iter().filter(|t| t.0 == "LENGTHS").count(),
                [
                    &island.sides.left,
                    &island.sides.bottom,
                    &island.sides.right,
                    &island.sides.top
                ]
                .iter()
                .filter(|c| c.len() >= 2)
                .count()
            );
            let (_, at) = drawing.inserts.iter().find(|i| i.0 == island.name).unwrap();
            assert!(
                (*at - place.offset).length() < 1e-5,
                "{at} {}",
                place.offset
            );
        }
    }
}

#[test]
fn a_drawing_larger_than_the_page_is_tiled_with_overlap_and_covered() {
    // 500 × 700 mm on A4 (190 × 255 mm of window, portrait): 3 × 3 pages portrait, or
    // 2 × 4 landscape (277 × 168 mm): portrait needs 9, landscape 8.
    let drawing = DVec2::new(500.0, 700.0);
    let t = Tiling::of(drawing, Paper::A4);
    assert_eq!(t.pages(), t.columns * t.rows);
    for landscape in [false, true] {
        let page = if landscape {
            DVec2::new(297.0, 210.0)
        } else {
            DVec2::new(210.0, 297.0)
        };
        let window = page - DVec2::new(20.0, 42.0);
        let need = |d: f64, w: f64| ((d - OVERLAP_MM) / (w - OVERLAP_MM)).ceil() as usize;
        let pages = need(drawing.x, window.x) * need(drawing.y, window.y);
        assert!(t.pages() <= pages);
    }
    // Every point of the drawing lies on some page's window, and neighbours share exactly
    // the overlap.
    for (x, y) in [(0.0, 0.0), (499.9, 699.9), (250.0, 350.0), (0.1, 699.9)] {
        let p = DVec2::new(x, y);
        let on = (0..t.rows)
            .flat_map(|r| (0..t.columns).map(move |c| (c, r)))
            .filter(|&(c, r)| {
                let lo = t.window_origin(c, r);
                p.cmpge(lo).all() && p.cmple(lo + t.window_mm).all()
            })
            .count();
        assert!(on >= 1, "{p} on no page");
    }
    if t.columns > 1 {
        let (a, b) = (t.window_origin(0, 0), t.window_origin(1, 0));
        assert!((a.x + t.window_mm.x - b.x - OVERLAP_MM).abs() < 1e-9);
    }
    if t.rows > 1 {
        let (a, b) = (t.window_origin(0, 0), t.window_origin(0, 1));
        assert!((b.y + t.window_mm.y - a.y - OVERLAP_MM).abs() < 1e-9);
        assert!(
            (a.y + t.window_mm.y - drawing.y).abs() < 1e-9,
            "row A at the top"
        );
    }
    // A drawing that fits is one page, centred.
    let small = Tiling::of(DVec2::new(100.0, 80.0), Paper::A4);
    assert_eq!(small.pages(), 1);
    let lo = small.window_origin(0, 0);
    assert!((lo * 2.0 + small.window_mm - DVec2::new(100.0, 80.0)).length() < 1e-9);
    assert_eq!(tile_name(0, 0), "A1");
    assert_eq!(tile_name(3, 1), "B4");
    assert_eq!(tile_name(0, 27), "AB1");
}
