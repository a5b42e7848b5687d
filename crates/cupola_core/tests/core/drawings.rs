//! Orthographic drawings against inputs with known answers: a room of closed walls cut in
//! plan (regular and irregular meshes, a leaning wall, a noisy one, one with holes), a barrel
//! vault cut across, a block hidden behind another in elevation, degenerate views and bad
//! meshes; the sheet true to scale in every format; and the bundled hall's plan against
//! its survey.

use super::shapes::{cuboid, cuboid_with, patch};
use super::{dxf_number, dxf_records, root};
use cupola_core::drawing::{
    self, Drawing, DrawingError, DrawingOptions, Format, Line, SheetOptions, View,
};
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::georef::{Enh, Georef};
use cupola_core::progress::Progress;
use glam::{DVec2, Vec3};

const E0: f64 = 500_000.0;
const N0: f64 = 4_000_000.0;
const H0: f64 = 100.0;

fn georef() -> Georef {
    Georef {
        crs: "test grid".into(),
        origin: Enh::new(E0, N0, H0),
    }
}

fn draw(meshes: &[&Mesh], view: View, options: DrawingOptions) -> Result<Drawing, DrawingError> {
    drawing::drawing(meshes, &georef(), &view, &options, &Progress::default())
}

fn lines_only() -> DrawingOptions {
    DrawingOptions {
        shaded: false,
        ..Default::default()
    }
}

/// The four walls of a room 8 m (east) by 12 m (north) inside, 0.7 m thick and 5 m high,
/// each a closed box; the room's inner faces at E 0 and 8, N 0 and 12 from the origin.
fn room(rng: Option<&mut Rng>) -> Vec<Mesh> {
    let t = 0.7;
    let walls = [
        (Vec3::new(-t, 0.0, -12.0 - t), Vec3::new(0.0, 5.0, t)),
        (Vec3::new(8.0, 0.0, -12.0 - t), Vec3::new(8.0 + t, 5.0, t)),
        (Vec3::new(0.0, 0.0, 0.0), Vec3::new(8.0, 5.0, t)),
        (Vec3::new(0.0, 0.0, -12.0 - t), Vec3::new(8.0, 5.0, -12.0)),
    ];
    let mut rng = rng;
    walls
        .into_iter()
        .map(|(lo, hi)| cuboid_with(lo, hi, rng.as_deref_mut()))
        .collect()
}

/// How far drawing point `p` (a plan's E, N) lies from the nearest of the room's faces.
fn off_the_faces(p: DVec2, faces_e: &[f64], faces_n: &[f64]) -> f64 {
    let de = faces_e
        .iter()
        .map(|e| (p.x - (E0 + e)).abs())
        .fold(f64::INFINITY, f64::min);
    let dn = faces_n
        .iter()
        .map(|n| (p.y - (N0 + n)).abs())
        .fold(f64::INFINITY, f64::min);
    de.min(dn)
}

const FACES_E: [f64; 4] = [-0.7, 0.0, 8.0, 8.7];
const FACES_N: [f64; 4] = [-0.7, 0.0, 12.0, 12.7];

#[test]
fn a_plan_of_a_room_puts_every_wall_face_where_it_was_built() {
    let mut rng = Rng::new(3);
    for (name, walls) in [("regular", room(None)), ("irregular", room(Some(&mut rng)))] {
        let refs: Vec<&Mesh> = walls.iter().collect();
        let d = draw(&refs, View::Plan { height: H0 + 1.3 }, lines_only()).unwrap();
        assert_eq!(d.cut.len(), 4, "{name}: a loop per wall");
        assert!(
            d.cut.iter().all(|l| l.closed && l.solid),
            "{name}: round material"
        );
        let worst = d
            .cut
            .iter()
            .flat_map(|l| &l.points)
            .map(|&p| off_the_faces(p, &FACES_E, &FACES_N))
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "{name}: a cut point {worst} m off the faces");
        // Two walls 9.4 × 0.7 m and two 8 × 0.7 m round.
        let total: f64 = d.cut.iter().map(Line::length).sum();
        let want = 2.0 * 2.0 * (13.4 + 0.7) + 2.0 * 2.0 * (8.0 + 0.7);
        assert!(
            (total - want).abs() < 1e-3,
            "{name}: {total} m of cut, not {want}"
        );
        println!("plan of the {name} room: worst {worst:.2e} m off the faces");
    }
}

#[test]
fn a_leaning_wall_is_cut_where_it_leans_to_and_noise_stays_in_the_noise() {
    // The east wall leans out by 2 cm a metre; cut at 3 m its faces lie 6 cm further east.
    let lean: f64 = 0.02;
    let mut walls = room(None);
    for p in &mut walls[1].positions {
        p.x += lean as f32 * p.y;
    }
    // The west wall's inner face shaken by up to 2 mm across, and holes in the north wall.
    let mut rng = Rng::new(11);
    let shaken: f64 = 0.002;
    for p in &mut walls[0].positions {
        if (p.x - 0.0).abs() < 1e-4 {
            p.x += (shaken * (2.0 * rng.unit() - 1.0)) as f32;
        }
    }
    let holed = &mut walls[3];
    let kept: Vec<u32> = holed
        .indices
        .chunks(3)
        .enumerate()
        .filter(|(t, _)| t % 17 != 5)
        .flat_map(|(_, c)| c.to_vec())
        .collect();
    holed.indices = kept;
    let refs: Vec<&Mesh> = walls.iter().collect();
    let d = draw(&refs, View::Plan { height: H0 + 3.0 }, lines_only()).unwrap();
    let faces_e = [-0.7, 0.0, 8.0, 8.0 + 3.0 * lean, 8.7 + 3.0 * lean];
    let mut worst_noise = 0.0f64;
    for p in d.cut.iter().flat_map(|l| &l.points) {
        let off = off_the_faces(*p, &faces_e, &FACES_N);
        assert!(off <= shaken + 1e-4, "{p} is {off} m off the faces");
        if (p.x - E0).abs() < 0.01 {
            worst_noise = worst_noise.max(off);
        }
    }
    let east = d
        .cut
        .iter()
        .flat_map(|l| &l.points)
        .filter(|p| p.x > E0 + 8.03)
        .map(|p| p.x - E0)
        .fold(f64::INFINITY, f64::min);
    assert!(
        (east - 8.06).abs() < 1e-4,
        "the leaning wall's inner face at {east}"
    );
    println!("leaning wall: inner face at E+{east:.4} m; shaken face worst {worst_noise:.4} m");
}

/// A barrel vault's shell, intrados radius `r` round the level axis x = 0, y = 0 along z,
/// from z = 0 to −`length`, triangulated irregularly: its faces look at the axis.
fn barrel(r: f32, length: f32, rng: &mut Rng) -> Mesh {
    let mut m = Mesh::default();
    patch(
        &mut m,
        48,
        |s, t| {
            let a = std::f32::consts::PI * s;
            Vec3::new(r * a.cos(), r * a.sin(), -length * t)
        },
        |s, _| {
            let a = std::f32::consts::PI * s;
            -Vec3::new(a.cos(), a.sin(), 0.0)
        },
        Some(rng),
    );
    m
}

#[test]
fn a_section_across_a_barrel_vault_follows_its_circle() {
    let mut rng = Rng::new(5);
    let r = 5.0;
    let vault = barrel(r, 10.0, &mut rng);
    let d = draw(
        &[&vault],
        View::Section {
            from: DVec2::new(E0 - 6.0, N0 + 4.0),
            to: DVec2::new(E0 + 6.0, N0 + 4.0),
        },
        lines_only(),
    )
    .unwrap();
    // 48 facets over 180°, each moved by up to a third of a cell: a chord's sag is at most
    // r(1 − cos(θ/2)) for the widest.
    let widest = std::f64::consts::PI / 48.0 * (1.0 + 2.0 / 3.0);
    let sag = r as f64 * (1.0 - (widest / 2.0).cos());
    let mut worst = 0.0f64;
    for p in d.cut.iter().flat_map(|l| &l.points) {
        // Chainage from E0 − 6 and H.
        let radius = DVec2::new(p.x - 6.0, p.y - H0).length();
        assert!(
            radius <= r as f64 + 1e-4 && radius >= r as f64 - sag - 1e-4,
            "{p}: radius {radius}"
        );
        worst = worst.max((radius - r as f64).abs());
    }
    let total: f64 = d.cut.iter().map(Line::length).sum();
    let half_circle = std::f64::consts::PI * r as f64;
    assert!(
        total > half_circle * 0.995 && total <= half_circle,
        "{total} m of arc, not {half_circle}"
    );
    assert!(d.cut.iter().all(|l| !l.closed), "an open shell cuts open");
    // In the CRS: on the section's line (N + 4), its H the drawing's y.
    let json: serde_json::Value = serde_json::from_str(&drawing::drawing_geojson(&d)).unwrap();
    let first_line = d.cut[0].points.clone();
    let coordinates = json["features"][0]["geometry"]["coordinates"]
        .as_array()
        .unwrap();
    for (c, p) in coordinates.iter().zip(&first_line) {
        let (e, n, h) = (
            c[0].as_f64().unwrap(),
            c[1].as_f64().unwrap(),
            c[2].as_f64().unwrap(),
        );
        assert!((n - (N0 + 4.0)).abs() < 1e-4 && (e - (E0 - 6.0 + p.x)).abs() < 1e-4);
        assert!((h - p.y).abs() < 1e-4);
    }
    println!(
        "vault section: worst {worst:.4} m off the circle (sag bound {sag:.4}), arc {total:.3} m"
    );
}

#[test]
fn an_elevation_hides_what_stands_behind_a_nearer_block() {
    // Seen from the east: a low block in front (x 0–1) hides part of a taller one behind
    // (x −10 to −8), whose lower edge (1 m up) runs behind it from N −1 to +1.
    let front = cuboid(Vec3::new(0.0, 0.0, -1.0), Vec3::new(1.0, 3.0, 1.0));
    let back = cuboid(Vec3::new(-10.0, 1.0, -5.0), Vec3::new(-8.0, 6.0, 5.0));
    let d = draw(
        &[&front, &back],
        View::Elevation { azimuth_deg: 90.0 },
        lines_only(),
    )
    .unwrap();
    assert!(d.cut.is_empty());
    // The drawing's x runs north from the left end (N −5), its y is H.
    let lower_edge: Vec<(f64, f64)> = d
        .beyond
        .iter()
        .filter(|l| l.points.iter().all(|p| (p.y - (H0 + 1.0)).abs() < 1e-6))
        .map(|l| {
            let (a, b) = (l.points[0].x, l.points[l.points.len() - 1].x);
            (a.min(b), a.max(b))
        })
        .collect();
    let step = 0.4e-3 * 50.0;
    for &(a, b) in &lower_edge {
        assert!(
            b <= 4.0 + step + 1e-6 || a >= 6.0 - step - 1e-6,
            "the hidden edge is drawn from {a} to {b}"
        );
    }
    // Seen: the edge's union (the bottom face, edge on, may draw its far edge over it).
    let mut spans = lower_edge.clone();
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut seen = 0.0;
    let mut reach = f64::NEG_INFINITY;
    for (a, b) in spans {
        let a = a.max(reach);
        if b > a {
            seen += b - a;
        }
        reach = reach.max(b);
    }
    assert!(
        (seen - 8.0).abs() <= 2.0 * step,
        "{seen} m of the edge seen, not 8"
    );
    // The front block's top is drawn whole (its top face, edge on, may draw it twice).
    let front_top = d
        .beyond
        .iter()
        .filter(|l| l.points.iter().all(|p| (p.y - (H0 + 3.0)).abs() < 1e-6))
        .map(Line::length)
        .sum::<f64>();
    assert!(front_top >= 2.0 - 1e-6, "front top {front_top}");
}

#[test]
fn bad_views_and_bad_meshes_are_errors_not_panics() {
    let walls = room(None);
    let refs: Vec<&Mesh> = walls.iter().collect();
    let same = DVec2::new(E0, N0);
    assert!(matches!(
        draw(
            &refs,
            View::Section {
                from: same,
                to: same
            },
            lines_only()
        ),
        Err(DrawingError::Degenerate(_))
    ));
    let far = View::Section {
        from: DVec2::new(E0 + 100.0, N0 + 100.0),
        to: DVec2::new(E0 + 110.0, N0 + 100.0),
    };
    assert!(matches!(
        draw(&refs, far, lines_only()),
        Err(DrawingError::Empty(_))
    ));
    // Above everything, a plan is a roof plan: nothing cut, the tops beyond.
    let roofs = draw(&refs, View::Plan { height: H0 + 50.0 }, lines_only()).unwrap();
    assert!(roofs.cut.is_empty() && !roofs.beyond.is_empty());
    let zero = DrawingOptions {
        scale: 0.0,
        ..lines_only()
    };
    assert!(matches!(
        draw(&refs, View::Plan { height: H0 + 1.0 }, zero),
        Err(DrawingError::Scale(_))
    ));
    assert!(matches!(
        draw(&[], View::Plan { height: H0 }, lines_only()),
        Err(DrawingError::Empty(_))
    ));
    // A NaN corner: its triangles are left out, nothing else.
    let mut broken = walls[0].clone();
    broken.positions[3] = Vec3::NAN;
    let d = draw(
        &[&broken],
        View::Plan { height: H0 + 1.0 },
        DrawingOptions::default(),
    )
    .unwrap();
    assert!(
        d.cut
            .iter()
            .chain(&d.beyond)
            .flat_map(|l| &l.points)
            .all(|p| p.is_finite())
    );
    let sheet = drawing::sheet(&d, &SheetOptions::default()).unwrap();
    for f in [
        Format::Pdf,
        Format::Svg,
        Format::Png,
        Format::Dxf,
        Format::GeoJson,
    ] {
        assert!(!sheet.write(f, 72.0).is_empty());
    }
    let json: serde_json::Value =
        serde_json::from_slice(&sheet.write(Format::GeoJson, 72.0)).unwrap();
    assert_eq!(json["type"], "FeatureCollection");
}

#[test]
fn the_sheet_is_true_to_scale_in_every_format() {
    let walls = room(None);
    let refs: Vec<&Mesh> = walls.iter().collect();
    let options = DrawingOptions {
        scale: 50.0,
        dimensions: vec![(DVec2::new(E0, N0 + 6.0), DVec2::new(E0 + 8.0, N0 + 6.0))],
        ..Default::default()
    };
    let d = draw(&refs, View::Plan { height: H0 + 1.5 }, options).unwrap();
    let sheet_options = SheetOptions {
        scene: "test room".into(),
        date: "2026-12-22".into(),
        ..Default::default()
    };
    let sheet = drawing::sheet(&d, &sheet_options).unwrap();
    // The smallest paper that holds it: every smaller one is refused.
    let paper = sheet.paper.expect("an ISO paper");
    for smaller in cupola_core::dome::development::Paper::ALL
        .into_iter()
        .take_while(|p| *p != paper)
    {
        let err = drawing::sheet(
            &d,
            &SheetOptions {
                paper: Some(smaller),
                ..sheet_options.clone()
            },
        )
        .unwrap_err();
        assert!(
            err.contains(&format!("does not fit {}", smaller.name())),
            "{err}"
        );
    }

    // SVG: the west wall's outer face, 13.4 m long, is 268 mm on paper at 1:50.
    let svg = String::from_utf8(sheet.write(Format::Svg, 150.0)).unwrap();
    assert!(svg.contains(&format!(r#"width="{:.3}mm""#, sheet.size_mm.x)));
    let cut_group = &svg[svg.find(r#"<g id="CUT">"#).unwrap()..];
    let cut_group = &cut_group[..cut_group.find("</g>").unwrap()];
    assert!(
        cut_group.contains(r#"fill-rule="evenodd""#),
        "the walls are filled"
    );
    let mut longest = 0.0f64;
    for poly in cut_group.split("points=\"").skip(1) {
        let pts: Vec<DVec2> = poly[..poly.find('"').unwrap()]
            .split_whitespace()
            .map(|xy| {
                let (x, y) = xy.split_once(',').unwrap();
                DVec2::new(x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        for w in pts.windows(2) {
            longest = longest.max(w[0].distance(w[1]));
        }
    }
    assert!(
        (longest - 268.0).abs() < 0.01,
        "longest cut side {longest} mm"
    );
    assert!(svg.contains(">8.000 m<"), "the dimension's label");
    assert!(
        svg.contains("E 500000") && svg.contains("N 4000010"),
        "grid values"
    );

    // DXF: in the CRS's metres.
    let dxf = String::from_utf8(sheet.write(Format::Dxf, 150.0)).unwrap();
    let records = dxf_records(&dxf);
    let cut_vertices: Vec<DVec2> = records
        .iter()
        .filter(|(kind, pairs)| {
            kind == "VERTEX" && pairs.iter().any(|(c, v)| *c == 8 && v == "CUT")
        })
        .map(|(_, pairs)| DVec2::new(dxf_number(pairs, 10), dxf_number(pairs, 20)))
        .collect();
    assert!(!cut_vertices.is_empty());
    let worst = cut_vertices
        .iter()
        .map(|&p| off_the_faces(p, &FACES_E, &FACES_N))
        .fold(0.0, f64::max);
    assert!(worst < 1e-4, "a DXF cut vertex {worst} m off the faces");
    assert!(
        cut_vertices
            .iter()
            .any(|p| (p.x - E0).abs() < 1e-6 && (p.y - (N0 + 12.0)).abs() < 1e-6),
        "the room's north-west corner at its CRS coordinates"
    );

    // GeoJSON: the cut in the CRS, on the plan's plane, read back where the walls are.
    let geojson = drawing::write_drawing(&d, Format::GeoJson, &sheet_options).unwrap();
    let json: serde_json::Value = serde_json::from_slice(&geojson).unwrap();
    assert_eq!(json["crs"]["properties"]["name"], "test grid");
    let features = json["features"].as_array().unwrap();
    let cut: Vec<&serde_json::Value> = features
        .iter()
        .filter(|f| f["properties"]["layer"] == "cut")
        .collect();
    assert_eq!(cut.len(), 4);
    for f in &cut {
        assert_eq!(f["properties"]["solid"], true);
        for c in f["geometry"]["coordinates"].as_array().unwrap() {
            let (e, n, h) = (
                c[0].as_f64().unwrap(),
                c[1].as_f64().unwrap(),
                c[2].as_f64().unwrap(),
            );
            assert!((h - (H0 + 1.5)).abs() < 1e-4, "H {h}");
            assert!(off_the_faces(DVec2::new(e, n), &FACES_E, &FACES_N) < 2e-4);
        }
    }
    let dimension = features
        .iter()
        .find(|f| f["properties"]["layer"] == "dimension")
        .unwrap();
    assert_eq!(dimension["properties"]["length"], 8.0);

    // PDF: one page of the paper's size.
    let pdf = sheet.write(Format::Pdf, 150.0);
    let doc = lopdf::Document::load_mem(&pdf).unwrap();
    let pages = doc.get_pages();
    assert_eq!(pages.len(), 1);
    let page = doc.get_dictionary(*pages.values().next().unwrap()).unwrap();
    let media = page.get(b"MediaBox").unwrap().as_array().unwrap();
    let pt = |k: usize| media[k].as_float().unwrap() as f64;
    let size = paper.oriented_mm(sheet.landscape) * 72.0 / 25.4;
    assert!((pt(2) - size.x).abs() < 0.01 && (pt(3) - size.y).abs() < 0.01);

    // PNG: the paper at the dpi, the walls' fill grey inside the west wall.
    let png = image::load_from_memory(&sheet.write(Format::Png, 100.0))
        .unwrap()
        .to_rgb8();
    let px_per_mm = 100.0 / 25.4;
    assert_eq!(png.width(), (sheet.size_mm.x * px_per_mm).round() as u32);
    let inside_wall = sheet.to_mm(DVec2::new(E0 - 0.35, N0 + 3.0));
    let p = png.get_pixel(
        (inside_wall.x * px_per_mm) as u32,
        ((sheet.size_mm.y - inside_wall.y) * px_per_mm) as u32,
    );
    assert!(p[0] > 100 && p[0] < 220, "the wall's fill {p:?}");
}

/// A survey point's code names a face by itself (not an opening's outline on it).
fn on_face(code: &str, face: &str) -> bool {
    code.split('+').any(|c| c == face)
}

#[test]
fn the_hall_s_plan_puts_its_inner_faces_where_the_survey_does() {
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let placed = cupola_core::restoration::placed_meshes(&scene).unwrap();
    let shown = cupola_core::restoration::shown_meshes(&scene, &placed, None);
    let meshes: Vec<&Mesh> = shown.iter().map(|m| &m.mesh).collect();
    let d = drawing::drawing(
        &meshes,
        &scene.georeference,
        &View::Plan { height: 1.5 },
        &DrawingOptions {
            shaded: false,
            ..Default::default()
        },
        &Progress::default(),
    )
    .unwrap();
    let sheet = drawing::sheet(&d, &SheetOptions::default()).unwrap();
    let dxf = String::from_utf8(sheet.write(Format::Dxf, 150.0)).unwrap();
    // The CUT layer's polylines, as any reader reads them.
    let mut lines: Vec<Vec<DVec2>> = Vec::new();
    let mut current: Option<Vec<DVec2>> = None;
    for (kind, pairs) in dxf_records(&dxf) {
        let layer = pairs.iter().find(|(c, _)| *c == 8).map(|(_, v)| v.as_str());
        match kind.as_str() {
            "POLYLINE" if layer == Some("CUT") => current = Some(Vec::new()),
            "VERTEX" => {
                if let Some(c) = current.as_mut() {
                    c.push(DVec2::new(dxf_number(&pairs, 10), dxf_number(&pairs, 20)));
                }
            }
            "SEQEND" => lines.extend(current.take()),
            _ => {}
        }
    }
    assert!(!lines.is_empty(), "the plan cuts the walls");
    let nearest = |p: DVec2| -> f64 {
        lines
            .iter()
            .flat_map(|l| l.windows(2))
            .map(|w| {
                let (a, b) = (w[0], w[1]);
                let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
                p.distance(a + (b - a) * t)
            })
            .fold(f64::INFINITY, f64::min)
    };
    let survey = cupola_core::survey::read_csv(&root().join("assets/neoria/survey.csv")).unwrap();
    // Every point shot on an inner face below the openings' heads, taken to the plan.
    let mut checked = 0;
    let mut worst = (0.0f64, String::new());
    for face in [
        "WALL_EAST_IN",
        "WALL_WEST_IN",
        "GABLE_NORTH_IN",
        "GABLE_SOUTH_IN",
    ] {
        for p in survey
            .iter()
            .filter(|p| on_face(&p.code, face) && p.position.h < 3.0)
        {
            let off = nearest(DVec2::new(p.position.e, p.position.n));
            if off > worst.0 {
                worst = (off, format!("{} ({})", p.id, p.code));
            }
            checked += 1;
        }
    }
    assert!(checked >= 12, "{checked} survey points on the inner faces");
    assert!(
        worst.0 <= 0.01,
        "survey point {} is {:.1} mm from the plan's cut",
        worst.1,
        worst.0 * 1000.0
    );
    println!(
        "hall plan at H 1.5 m: {checked} survey points on the inner faces, worst {:.1} mm from the cut ({})",
        worst.0 * 1000.0,
        worst.1
    );
}
