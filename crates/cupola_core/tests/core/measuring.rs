//! The walkthrough's measurements against surfaces with known answers, at GGRS87 magnitudes:
//! regions on a plumb wall, on a wall leaning 20 mm per m with 2 mm of noise and an irregular
//! triangulation, on a wall with a window in it, on a spherical cap; a point's offset from a
//! fitted plane; polylines, angles and heights; and the CSV of every kind read back.

use cupola_core::generate::Rng;
use cupola_core::geometry::{Bvh, Mesh};
use cupola_core::georef::{Enh, Georef};
use cupola_core::visit::{
    self, Level, Measurement, MeasurementKind, MeasurementRow, PickedPoint, PointSource,
    measurements_to_csv, parse_measurements_csv,
};
use glam::DVec3;

fn grid() -> Georef {
    Georef {
        crs: "GGRS87 / Greek Grid".into(),
        origin: Enh::new(502_130.0, 3_929_240.0, 0.6),
    }
}

/// A surface `point(s, t)` over the unit square in `n × n` cells; with `rng`, each cell cut on
/// a random diagonal and every inner vertex moved by up to a third of a cell (an irregular
/// mesh of the same surface), and `noise` metres along `normal(s, t)` at every vertex. Cells
/// for which `hole(s, t)` holds (at their centre) are left out.
#[allow(clippy::too_many_arguments)]
fn surface(
    n: usize,
    point: impl Fn(f64, f64) -> DVec3,
    normal: impl Fn(f64, f64) -> DVec3,
    noise: f64,
    hole: impl Fn(f64, f64) -> bool,
    mut rng: Option<&mut Rng>,
) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let (mut s, mut t) = (i as f64 / n as f64, j as f64 / n as f64);
            let mut off = 0.0;
            if let Some(r) = rng.as_deref_mut() {
                if i > 0 && i < n && j > 0 && j < n {
                    s += (r.unit() - 0.5) / (1.5 * n as f64);
                    t += (r.unit() - 0.5) / (1.5 * n as f64);
                }
                off = (2.0 * r.unit() - 1.0) * noise;
            }
            m.positions
                .push((point(s, t) + normal(s, t) * off).as_vec3());
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            let (s, t) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            if hole(s, t) {
                continue;
            }
            let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
            let flip = rng.as_deref_mut().is_some_and(|r| r.unit() < 0.5);
            let tris = if flip {
                [[0, 1, 3], [1, 2, 3]]
            } else {
                [[0, 1, 2], [0, 2, 3]]
            };
            for [a, b, c] in tris {
                m.indices.extend([q[a], q[b], q[c]]);
            }
        }
    }
    m
}

/// A point picked at local `p`, facing `n`, with 2 mm uncertainty.
fn picked(g: &Georef, p: DVec3, n: DVec3) -> PickedPoint {
    PickedPoint {
        crs: g.to_crs_f64(p),
        normal: n.to_array(),
        source: PointSource::Surface,
        uncertainty_m: 0.002,
    }
}

/// The east face of a wall at local x = 4 (facing −x, into the room), 6 m along −z and 5 m
/// high, leaning back `lean` (its top that much further east per metre of height).
fn wall(
    lean: f64,
    noise: f64,
    window: bool,
    rng: Option<&mut Rng>,
) -> (Mesh, impl Fn(f64, f64) -> DVec3) {
    let at = move |s: f64, t: f64| DVec3::new(4.0 + lean * 5.0 * t, 5.0 * t, -6.0 * s);
    let n = DVec3::new(-1.0, lean, 0.0).normalize();
    let hole = move |s: f64, t: f64| window && (0.3..0.6).contains(&s) && (0.3..0.7).contains(&t);
    (surface(60, at, move |_, _| n, noise, hole, rng), at)
}

/// The region of the four picked corners (s, t) of a wall, seen from the room.
fn wall_region(
    g: &Georef,
    mesh: &Mesh,
    at: &impl Fn(f64, f64) -> DVec3,
    corners: &[(f64, f64)],
) -> (visit::Region, Vec<PickedPoint>) {
    let bvh = Bvh::build(&[mesh]);
    let points: Vec<PickedPoint> = corners
        .iter()
        .map(|&(s, t)| picked(g, at(s, t), DVec3::NEG_X))
        .collect();
    let crs: Vec<Enh> = points.iter().map(|p| p.crs).collect();
    (visit::region(&bvh, g, &crs, DVec3::NEG_X).unwrap(), points)
}

#[test]
fn a_region_on_a_plumb_wall_reads_its_area_and_faces_west() {
    let g = grid();
    let (mesh, at) = wall(0.0, 0.0, false, None);
    // 3 m along, 2 m up.
    let corners = [(0.2, 0.2), (0.7, 0.2), (0.7, 0.6), (0.2, 0.6)];
    let (r, points) = wall_region(&g, &mesh, &at, &corners);
    assert!(
        (r.surface_m2 - 6.0).abs() < 6e-3 && (r.plane_m2 - 6.0).abs() < 1e-6,
        "{r:?}"
    );
    assert!(r.coverage > 0.999, "{r:?}");
    let plane = r.fitted.clone().unwrap();
    assert!(
        (plane.azimuth_deg().unwrap() - 270.0).abs() < 0.01,
        "{plane:?}"
    );
    assert!(
        plane.lean_mm_per_m() < 0.01 && plane.rms_m < 1e-4,
        "{plane:?}"
    );
    let a = visit::area(&g, &points, &r);
    assert!(
        (a.perimeter_m - 10.0).abs() < 1e-6 && a.uncertainty_m2 > 0.0,
        "{a:?}"
    );
}

#[test]
fn a_leaning_noisy_irregular_wall_reads_its_lean_and_a_point_s_offset_from_it() {
    let g = grid();
    let mut rng = Rng::new(5);
    let (mesh, at) = wall(0.02, 0.002, false, Some(&mut rng));
    let corners = [(0.1, 0.1), (0.9, 0.1), (0.9, 0.9), (0.1, 0.9)];
    let (r, _) = wall_region(&g, &mesh, &at, &corners);
    let plane = r.fitted.clone().unwrap();
    // 20 mm per m back from plumb, to 0.5 mm per m through 2 mm of noise.
    assert!(
        (plane.lean_mm_per_m() - 20.0).abs() < 0.5,
        "{}",
        plane.describe()
    );
    // Uniform noise of ±2 mm has an RMS of 2/√3 mm (the triangles between smooth it a little).
    assert!(plane.rms_m > 0.0005 && plane.rms_m < 0.0013, "{plane:?}");
    // 4.8 m × 4.0 m up the slope, on the surface and on its plane alike.
    let true_area = 4.8 * 4.0 * (1.0f64 + 0.02 * 0.02).sqrt();
    assert!(
        (r.plane_m2 - true_area).abs() < 0.02,
        "{r:?} against {true_area}"
    );
    assert!((r.surface_m2 - true_area).abs() < 0.03 * true_area, "{r:?}");
    // A point 0.25 m into the room from the wall's middle: 0.25 m in front of the plane.
    let p = picked(
        &g,
        at(0.5, 0.5) + DVec3::new(-1.0, 0.02, 0.0).normalize() * 0.25,
        DVec3::NEG_X,
    );
    let o = visit::plane_offset(&g, &plane, &p);
    assert!((o.offset_m - 0.25).abs() < 0.002, "{o:?}");
    assert!(o.uncertainty_m >= p.uncertainty_m, "{o:?}");
}

#[test]
fn a_window_in_the_region_is_no_surface_and_lowers_the_coverage() {
    let g = grid();
    let (mesh, at) = wall(0.0, 0.0, true, None);
    let corners = [(0.1, 0.1), (0.9, 0.1), (0.9, 0.9), (0.1, 0.9)];
    let (r, _) = wall_region(&g, &mesh, &at, &corners);
    // 4.8 × 4 m less the window's 1.8 × 2 m.
    assert!((r.surface_m2 - (19.2 - 3.6)).abs() < 0.03, "{r:?}");
    assert!((r.plane_m2 - 19.2).abs() < 1e-6, "{r:?}");
    assert!((r.coverage - (19.2 - 3.6) / 19.2).abs() < 0.003, "{r:?}");
}

#[test]
fn a_region_on_a_spherical_cap_reads_the_cap_s_area() {
    // A dome of 8 m radius seen from below; its cap within 40° of the summit, whose area is
    // 2πR²(1 − cos 40°); the region is a 256-gon picked round the cap's rim.
    let g = grid();
    let r = 8.0f64;
    let mut rng = Rng::new(9);
    let sphere = |s: f64, t: f64| {
        let (theta, phi) = (s * 50f64.to_radians(), t * std::f64::consts::TAU);
        DVec3::new(
            r * theta.sin() * phi.cos(),
            r * theta.cos(),
            r * theta.sin() * phi.sin(),
        )
    };
    let inward = move |s: f64, t: f64| -sphere(s, t) / r;
    let mesh = surface(200, sphere, inward, 0.0, |_, _| false, Some(&mut rng));
    let bvh = Bvh::build(&[&mesh]);
    let cap = 40f64.to_radians();
    let corners: Vec<Enh> = (0..256)
        .map(|k| g.to_crs_f64(sphere(cap / 50f64.to_radians(), k as f64 / 256.0)))
        .collect();
    let region = visit::region(&bvh, &g, &corners, DVec3::NEG_Y).unwrap();
    let n = 256.0;
    let polygon = 0.5 * n * (2.0 * std::f64::consts::PI / n).sin() / std::f64::consts::PI;
    let want = 2.0 * std::f64::consts::PI * r * r * (1.0 - cap.cos());
    assert!(
        (region.surface_m2 - want).abs() < 0.005 * want,
        "{} m² against {want} m²",
        region.surface_m2
    );
    let disc = std::f64::consts::PI * (r * cap.sin()).powi(2) * polygon;
    assert!((region.plane_m2 - disc).abs() < 1e-6 * disc, "{region:?}");
    let plane = region.fitted.unwrap();
    assert!(plane.tilt_from_level_deg() < 0.01, "{}", plane.describe());
}

#[test]
fn a_region_needs_three_points_off_a_line() {
    let g = grid();
    let (mesh, at) = wall(0.0, 0.0, false, None);
    let bvh = Bvh::build(&[&mesh]);
    let line: Vec<Enh> = [0.1, 0.5, 0.9]
        .iter()
        .map(|&s| g.to_crs_f64(at(s, 0.5)))
        .collect();
    assert!(visit::region(&bvh, &g, &line, DVec3::NEG_X).is_err());
    assert!(visit::region(&bvh, &g, &line[..2], DVec3::NEG_X).is_err());
}

#[test]
fn polylines_angles_and_heights_read_exactly_at_ggrs87_magnitudes() {
    let g = grid();
    let p = |x: f64, y: f64, z: f64| picked(&g, DVec3::new(x, y, z), DVec3::Y);
    // A 3-4-5 triangle's two legs, rising 1 m.
    let path = [p(0.0, 0.0, 0.0), p(3.0, 0.0, 0.0), p(3.0, 1.0, -4.0)];
    let r = visit::polyline(&path);
    assert!((r.length_3d - (3.0 + 17f64.sqrt())).abs() < 1e-9, "{r:?}");
    assert!(
        (r.horizontal - 7.0).abs() < 1e-9 && (r.delta_h - 1.0).abs() < 1e-9,
        "{r:?}"
    );
    assert!((r.uncertainty_m - 0.002 * 2.0).abs() < 1e-12, "{r:?}");
    let right = visit::angle(&p(3.0, 0.0, 0.0), &p(0.0, 0.0, 0.0), &p(0.0, 0.0, -4.0)).unwrap();
    assert!((right.degrees - 90.0).abs() < 1e-9, "{right:?}");
    // 2 mm across 3 m and 4 m arms, the vertex's 2 mm on both.
    let want = ((0.002f64 / 3.0).powi(2)
        + (0.002f64 / 4.0).powi(2)
        + 0.002f64.powi(2) * (1.0 / 9.0 + 1.0 / 16.0))
        .sqrt()
        .to_degrees();
    assert!((right.uncertainty_deg - want).abs() < 1e-12, "{right:?}");
    assert!(visit::angle(&p(0.0, 0.0, 0.0), &p(0.0, 0.0, 0.0), &p(1.0, 0.0, 0.0)).is_none());
    let level = Level {
        name: "floor".into(),
        h: 0.6,
        uncertainty_m: 0.0,
    };
    let h = visit::height(&p(1.0, 2.345, 0.0), &level);
    assert!(
        (h.height - 2.345).abs() < 1e-9 && h.uncertainty_m == 0.002,
        "{h:?}"
    );
}

#[test]
fn every_kind_of_measurement_reads_back_from_its_csv() {
    let g = grid();
    let (mesh, at) = wall(0.01, 0.0, false, None);
    let corners = [(0.2, 0.2), (0.7, 0.2), (0.7, 0.6), (0.2, 0.6)];
    let (r, points) = wall_region(&g, &mesh, &at, &corners);
    let plane = r.fitted.clone().unwrap();
    let normal = DVec3::new(-1.0, 0.01, 0.0).normalize();
    let p = picked(&g, at(0.5, 0.5) + normal * 0.1, DVec3::NEG_X);
    let level = Level {
        name: "floor at +0.60".into(),
        h: 0.6,
        uncertainty_m: 0.001,
    };
    let kinds = vec![
        MeasurementKind::Polyline {
            reading: visit::polyline(&points),
            points: points.clone(),
        },
        MeasurementKind::Area {
            reading: visit::area(&g, &points, &r),
            points: points.clone(),
            plane: Some(plane.clone()),
        },
        MeasurementKind::Angle {
            reading: visit::angle(&points[0], &points[1], &points[2]).unwrap(),
            a: points[0].clone(),
            vertex: points[1].clone(),
            b: points[2].clone(),
        },
        MeasurementKind::Height {
            reading: visit::height(&p, &level),
            point: p.clone(),
            level,
        },
        MeasurementKind::PlaneOffset {
            reading: visit::plane_offset(&g, &plane, &p),
            region: points.clone(),
            plane,
            point: p,
        },
    ];
    let items: Vec<Measurement> = kinds
        .into_iter()
        .enumerate()
        .map(|(i, kind)| Measurement {
            name: format!("m{i}"),
            kind,
        })
        .collect();
    let text = measurements_to_csv(&items);
    let rows = parse_measurements_csv(&text).unwrap();
    let want: Vec<MeasurementRow> = items.iter().map(MeasurementRow::of).collect();
    assert_eq!(rows, want);
    let kinds: Vec<&str> = rows.iter().map(|r| r.kind.as_str()).collect();
    assert_eq!(
        kinds,
        ["polyline", "area", "angle", "height", "plane_offset"]
    );
    // Round three sides of the rectangle, 3 m, 2 m up the lean and 3 m; a right angle.
    assert_eq!(rows[0].length, Some(8.0001));
    assert_eq!(rows[2].angle_deg, Some(90.0));
    assert!(
        rows[1].plane.contains("leans 10.0 mm per m"),
        "{}",
        rows[1].plane
    );
    assert_eq!(rows[4].offset, Some(0.1));
    // Every vertex in the CRS, to the tenth of a millimetre.
    let first = g.to_crs_f64(at(0.2, 0.2));
    assert!(
        rows[1]
            .vertices
            .starts_with(&format!("{:.4} {:.4} {:.4};", first.e, first.n, first.h)),
        "{}",
        rows[1].vertices
    );
}

#[test]
fn every_kind_reads_back_from_its_geojson_and_its_dxf_in_the_crs() {
    let g = grid();
    let (mesh, at) = wall(0.01, 0.0, false, None);
    let corners = [(0.2, 0.2), (0.7, 0.2), (0.7, 0.6), (0.2, 0.6)];
    let (r, points) = wall_region(&g, &mesh, &at, &corners);
    let items = vec![
        Measurement {
            name: "Sill, east".into(),
            kind: MeasurementKind::Point(points[0].clone()),
        },
        Measurement {
            name: "Span".into(),
            kind: MeasurementKind::Distance {
                reading: visit::distance(&points[0], &points[1]),
                a: points[0].clone(),
                b: points[1].clone(),
            },
        },
        Measurement {
            name: "Patch".into(),
            kind: MeasurementKind::Area {
                reading: visit::area(&g, &points, &r),
                points: points.clone(),
                plane: r.fitted.clone(),
            },
        },
    ];
    let crs = |p: &PickedPoint| [p.crs.e, p.crs.n, p.crs.h];
    let close = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 6e-5);
    // GeoJSON: the CRS named, a feature a measurement, its CSV row as its properties.
    let text = visit::measurements_geojson(&items, &g.crs);
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(json["type"], "FeatureCollection");
    assert_eq!(json["crs"]["properties"]["name"], "GGRS87 / Greek Grid");
    assert_eq!(
        visit::crs_urn("GGRS87 / Greek Grid (EPSG:2100)"),
        "urn:ogc:def:crs:EPSG::2100"
    );
    let features = json["features"].as_array().unwrap();
    assert_eq!(features.len(), 3);
    let xyz = |v: &serde_json::Value| {
        let a = v.as_array().unwrap();
        [0, 1, 2].map(|k| a[k].as_f64().unwrap())
    };
    assert_eq!(features[0]["geometry"]["type"], "Point");
    assert!(close(
        xyz(&features[0]["geometry"]["coordinates"]),
        crs(&points[0])
    ));
    assert_eq!(features[1]["geometry"]["type"], "LineString");
    let line = features[1]["geometry"]["coordinates"].as_array().unwrap();
    assert!(close(xyz(&line[1]), crs(&points[1])));
    assert_eq!(features[2]["geometry"]["type"], "Polygon");
    let ring = features[2]["geometry"]["coordinates"][0]
        .as_array()
        .unwrap();
    assert_eq!(ring.len(), 5, "closed");
    assert!(close(xyz(&ring[4]), crs(&points[0])));
    for (f, m) in features.iter().zip(&items) {
        let row: MeasurementRow = serde_json::from_value(f["properties"].clone()).unwrap();
        assert_eq!(row, MeasurementRow::of(m));
    }
    // DXF: every kind on its layer in the CRS's metres, and its label.
    let dxf = visit::measurements_dxf(&items);
    let records = super::dxf_records(&dxf);
    let value = |r: &[(u16, String)], code: u16| {
        r.iter()
            .find(|p| p.0 == code)
            .map(|p| p.1.clone())
            .unwrap_or_default()
    };
    let point = |r: &[(u16, String)]| [10, 20, 30].map(|c| value(r, c).parse::<f64>().unwrap());
    let layers: Vec<String> = records
        .iter()
        .filter(|r| r.0 == "LAYER")
        .map(|r| value(&r.1, 2))
        .collect();
    for (name, _) in visit::MEASUREMENT_LAYERS {
        assert!(
            layers.iter().any(|l| l == name),
            "{name} missing: {layers:?}"
        );
    }
    let dot = records.iter().find(|r| r.0 == "POINT").unwrap();
    assert_eq!(value(&dot.1, 8), "POINT");
    assert!(close(point(&dot.1), crs(&points[0])));
    let mut polylines = Vec::new();
    for (kind, r) in &records {
        match kind.as_str() {
            "POLYLINE" => polylines.push((value(r, 8), value(r, 70), Vec::new())),
            "VERTEX" => polylines.last_mut().unwrap().2.push(point(r)),
            _ => {}
        }
    }
    assert_eq!(polylines.len(), 2);
    assert_eq!(
        (polylines[0].0.as_str(), polylines[0].1.as_str()),
        ("DISTANCE", "8")
    );
    assert_eq!(
        (polylines[1].0.as_str(), polylines[1].1.as_str()),
        ("AREA", "9")
    );
    for (got, want) in polylines[1].2.iter().zip(&points) {
        assert!(close(*got, crs(want)));
    }
    let labels: Vec<String> = records
        .iter()
        .filter(|r| r.0 == "TEXT")
        .map(|r| value(&r.1, 1))
        .collect();
    assert!(
        labels.iter().any(|l| l.starts_with("Patch: 6.00")),
        "{labels:?}"
    );
}
