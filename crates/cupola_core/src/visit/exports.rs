//! The measurements as GeoJSON and DXF, for GIS and CAD, beside the CSV of
//! [`super::measurement`].
//!
//! **GeoJSON** ([`measurements_geojson`]): a FeatureCollection in the scene's CRS, named in the
//! `crs` member QGIS and GDAL read (`urn:ogc:def:crs:EPSG::2100` when the CRS names its EPSG
//! code, else the name as given; RFC 7946 itself assumes WGS 84, which survey coordinates are
//! not). Each measurement is a feature: a point a `Point`, a distance, polyline or angle a
//! `LineString`, an area a `Polygon` (closed), a height, an offset or a note the `Point` it
//! reads or is pinned to;
//! coordinates `[E, N, H]` to the tenth of a millimetre; its properties are its CSV row, the
//! same names and values (numbers as numbers).
//!
//! **DXF** ([`measurements_dxf`], R12 through [`crate::io::dxf`]): in the CRS's metres, each
//! kind on its own layer, named as the CSV's `kind` (`POINT`, `DISTANCE`, `POLYLINE`, `AREA`,
//! `ANGLE`, `HEIGHT`, `PLANE_OFFSET`, `NOTE`) as 3D points and polylines, and each
//! measurement's name and reading as text on `LABEL`, at its reading's place.

use super::measurement::{Measurement, MeasurementKind, MeasurementRow};
use crate::georef::Enh;
use crate::io::dxf::Dxf;
use glam::{DVec2, DVec3};
use serde_json::{Value, json};

/// The DXF's layers and their colours.
pub const MEASUREMENT_LAYERS: [(&str, u8); 9] = [
    ("POINT", 2),
    ("DISTANCE", 2),
    ("POLYLINE", 4),
    ("AREA", 3),
    ("ANGLE", 6),
    ("HEIGHT", 5),
    ("PLANE_OFFSET", 1),
    ("NOTE", 30),
    ("LABEL", 7),
];

/// The `crs` member's name for a CRS as a scene names it: its EPSG code's URN when it has one
/// (`GGRS87 / Greek Grid (EPSG:2100)`), else the name itself.
pub fn crs_urn(crs: &str) -> String {
    let upper = crs.to_ascii_uppercase();
    if let Some(at) = upper.find("EPSG:") {
        let code: String = crs[at + 5..]
            .chars()
            .skip_while(|c| *c == ':')
            .take_while(|c| c.is_ascii_digit())
            .collect();
        if !code.is_empty() {
            return format!("urn:ogc:def:crs:EPSG::{code}");
        }
    }
    crs.to_owned()
}

fn position(p: Enh) -> Value {
    let r = |v: f64| (v * 1e4).round() / 1e4;
    json!([r(p.e), r(p.n), r(p.h)])
}

/// A measurement's geometry: the GeoJSON type and its points.
fn shape(kind: &MeasurementKind) -> (&'static str, Vec<Enh>) {
    match kind {
        MeasurementKind::Point(p)
        | MeasurementKind::Height { point: p, .. }
        | MeasurementKind::PlaneOffset { point: p, .. }
        | MeasurementKind::Note { point: p, .. } => ("Point", vec![p.crs]),
        MeasurementKind::Area { points, .. } => ("Polygon", points.iter().map(|p| p.crs).collect()),
        other => (
            "LineString",
            other.points().into_iter().map(|p| p.crs).collect(),
        ),
    }
}

/// A row's values as a feature's properties: the CSV's columns, its numbers as numbers.
fn properties(row: &MeasurementRow) -> Value {
    const TEXT: [&str; 8] = [
        "name", "kind", "a_source", "b_source", "plane", "vertices", "text", "photo",
    ];
    let mut v = serde_json::to_value(row).unwrap_or(Value::Null);
    if let Value::Object(fields) = &mut v {
        for (key, value) in fields.iter_mut() {
            if TEXT.contains(&key.as_str()) {
                continue;
            }
            if let Some(x) = value.as_str().and_then(|s| s.parse::<f64>().ok())
                && let Some(n) = serde_json::Number::from_f64(x)
            {
                *value = Value::Number(n);
            }
        }
    }
    v
}

/// The measurements as a GeoJSON FeatureCollection in `crs` (as the scene names it).
pub fn measurements_geojson(items: &[Measurement], crs: &str) -> String {
    let features: Vec<Value> = items
        .iter()
        .map(|m| {
            let (kind, points) = shape(&m.kind);
            let coordinates = match kind {
                "Point" => position(points[0]),
                "Polygon" => {
                    let mut ring: Vec<Value> = points.iter().map(|p| position(*p)).collect();
                    if let Some(first) = ring.first().cloned() {
                        ring.push(first);
                    }
                    json!([ring])
                }
                _ => Value::Array(points.iter().map(|p| position(*p)).collect()),
            };
            let properties = properties(&MeasurementRow::of(m));
            json!({
                "type": "Feature",
                "geometry": { "type": kind, "coordinates": coordinates },
                "properties": properties,
            })
        })
        .collect();
    let collection = json!({
        "type": "FeatureCollection",
        "name": "Cupola measurements",
        "crs": { "type": "name", "properties": { "name": crs_urn(crs) } },
        "features": features,
    });
    serde_json::to_string_pretty(&collection).unwrap_or_default() + "\n"
}

/// The measurements as a DXF drawing in the CRS's metres.
pub fn measurements_dxf(items: &[Measurement]) -> String {
    let at = |p: Enh| DVec3::new(p.e, p.n, p.h);
    let all: Vec<DVec3> = items
        .iter()
        .flat_map(|m| m.kind.points().into_iter().map(|p| at(p.crs)))
        .collect();
    let (min, max) = all.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let (min, max) = if all.is_empty() {
        (DVec3::ZERO, DVec3::ZERO)
    } else {
        (min, max)
    };
    let mut w = Dxf::with_layers(min, max, &MEASUREMENT_LAYERS);
    w.section("ENTITIES");
    // Text a hundredth of the drawing's extent, within a readable range.
    let height = (0.01 * (max - min).truncate().max_element()).clamp(0.05, 0.5);
    for m in items {
        let (kind, crs) = shape(&m.kind);
        let Some(&first) = crs.first() else {
            continue;
        };
        // A layer per kind, named as the CSV's `kind` column names it.
        let layer = m.kind.label().to_ascii_uppercase();
        let layer = layer.as_str();
        let label_at = if kind == "Point" {
            w.point_entity(layer, at(first));
            at(first)
        } else {
            let points: Vec<DVec3> = crs.iter().map(|p| at(*p)).collect();
            w.polyline3(layer, points.iter().copied(), kind == "Polygon");
            points.iter().sum::<DVec3>() / points.len() as f64
        };
        w.label(
            "LABEL",
            label_at,
            DVec2::X,
            height,
            &format!("{}: {}", m.name, m.kind.headline()),
        );
    }
    w.pair(0, "ENDSEC");
    w.finish()
}

/// The measurements in the format `path`'s extension names: GeoJSON (`.geojson`, `.json`) in
/// `crs`, DXF (`.dxf`), else CSV.
pub fn measurements_for_file(items: &[Measurement], crs: &str, path: &std::path::Path) -> String {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "geojson" | "json" => measurements_geojson(items, crs),
        "dxf" => measurements_dxf(items),
        _ => super::measurement::measurements_to_csv(items),
    }
}
