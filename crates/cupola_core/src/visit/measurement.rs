//! Measuring on the model: picked points in the national grid and the distances between them.
//!
//! A pick ([`crate::visit::picking`]) is a ray from the camera through a pixel cast against
//! the scene's BVH. The hit is formed in the local frame and only then moved into the CRS in `f64`
//! ([`crate::georef`]), so coordinates keep their millimetres at GGRS87 magnitudes. A pick
//! may snap to a survey point (its surveyed coordinates are used as they are) or to a mesh
//! vertex. Every reading carries its uncertainty: the survey's stated accuracy for survey
//! points, half the longest edge of the triangle hit (the local mesh resolution) otherwise.
//!
//! A [`DistanceReading`] between two points gives the 3D distance, the horizontal distance
//! √(ΔE² + ΔN²), the vertical difference ΔH and the depth difference along the surface
//! normal at the first point, as restorers read a wall's relief.

use crate::georef::{Enh, Georef};
use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};

/// What a picked point rests on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PointSource {
    /// A point on the model's surface.
    Surface,
    /// Snapped to a vertex of the model.
    Vertex,
    /// Snapped to a total-station survey point.
    SurveyPoint { id: String },
}

/// A point picked on the model.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PickedPoint {
    /// CRS coordinates, metres.
    pub crs: Enh,
    /// Unit surface normal in the local frame (E, H, −N axes).
    pub normal: [f64; 3],
    pub source: PointSource,
    /// One-sigma uncertainty of the position, metres.
    pub uncertainty_m: f64,
}

impl PickedPoint {
    /// A point on the surface from a BVH hit.
    pub fn from_hit(georef: &Georef, hit: &crate::geometry::bvh::Hit) -> PickedPoint {
        // Barycentric interpolation in f64 is exact to the triangle; the ray's own f32 step
        // (origin + t·dir) would lose precision along long rays.
        let [a, b, c] = hit.corners.map(|p| p.as_dvec3());
        let (u, v) = (hit.u as f64, hit.v as f64);
        let local = a * (1.0 - u - v) + b * u + c * v;
        PickedPoint {
            crs: georef.to_crs_f64(local),
            normal: hit.normal.as_dvec3().to_array(),
            source: PointSource::Surface,
            uncertainty_m: 0.5 * longest_edge(&hit.corners) as f64,
        }
    }

    pub fn local(&self, georef: &Georef) -> DVec3 {
        georef.to_local_f64(self.crs)
    }
}

fn longest_edge(c: &[Vec3; 3]) -> f32 {
    c[0].distance(c[1])
        .max(c[1].distance(c[2]))
        .max(c[2].distance(c[0]))
}

/// The readings between two picked points, metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DistanceReading {
    pub distance_3d: f64,
    pub horizontal: f64,
    /// H of the second point minus H of the first.
    pub delta_h: f64,
    /// Offset of the second point along the first point's surface normal.
    pub depth: f64,
    /// One-sigma uncertainty of the distance: the two points' uncertainties combined.
    pub uncertainty_m: f64,
}

/// Readings from `a` to `b`, computed from CRS coordinates in `f64`.
pub fn distance(a: &PickedPoint, b: &PickedPoint) -> DistanceReading {
    let (de, dn, dh) = (b.crs.e - a.crs.e, b.crs.n - a.crs.n, b.crs.h - a.crs.h);
    // The normal is in the local frame (E, H, −N).
    let n = DVec3::from_array(a.normal);
    let local_delta = DVec3::new(de, dh, -dn);
    DistanceReading {
        distance_3d: (de * de + dn * dn + dh * dh).sqrt(),
        horizontal: (de * de + dn * dn).sqrt(),
        delta_h: dh,
        depth: local_delta.dot(n),
        uncertainty_m: (a.uncertainty_m.powi(2) + b.uncertainty_m.powi(2)).sqrt(),
    }
}

/// A stored measurement, as listed, exported and kept in the session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    pub name: String,
    pub kind: MeasurementKind,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum MeasurementKind {
    Point(PickedPoint),
    Distance {
        a: PickedPoint,
        b: PickedPoint,
        reading: DistanceReading,
    },
}

fn source_label(p: &PickedPoint) -> String {
    match &p.source {
        PointSource::Surface => "surface".to_owned(),
        PointSource::Vertex => "vertex".to_owned(),
        PointSource::SurveyPoint { id } => format!("survey {id}"),
    }
}

/// One row of the measurement CSV: every value, metres (to the tenth of a millimetre), and
/// both points' coordinates and what they rest on; empty where a point measurement has no
/// such value.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MeasurementRow {
    pub name: String,
    /// `point` or `distance`.
    pub kind: String,
    #[serde(serialize_with = "fixed_4")]
    pub distance_3d: Option<f64>,
    #[serde(serialize_with = "fixed_4")]
    pub horizontal: Option<f64>,
    #[serde(serialize_with = "fixed_4")]
    pub delta_h: Option<f64>,
    #[serde(serialize_with = "fixed_4")]
    pub depth: Option<f64>,
    #[serde(serialize_with = "fixed_4")]
    pub uncertainty: Option<f64>,
    #[serde(rename = "a_E", serialize_with = "fixed_4")]
    pub a_e: Option<f64>,
    #[serde(rename = "a_N", serialize_with = "fixed_4")]
    pub a_n: Option<f64>,
    #[serde(rename = "a_H", serialize_with = "fixed_4")]
    pub a_h: Option<f64>,
    pub a_source: String,
    #[serde(rename = "b_E", serialize_with = "fixed_4")]
    pub b_e: Option<f64>,
    #[serde(rename = "b_N", serialize_with = "fixed_4")]
    pub b_n: Option<f64>,
    #[serde(rename = "b_H", serialize_with = "fixed_4")]
    pub b_h: Option<f64>,
    pub b_source: String,
}

/// Writes a value with four decimals (`502124.9000`), so columns line up in a spreadsheet;
/// nothing for a value a row does not have.
fn fixed_4<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => s.serialize_str(&format!("{v:.4}")),
        None => s.serialize_none(),
    }
}

/// A value as the CSV writes it: rounded to the tenth of a millimetre.
fn tenth_mm(v: f64) -> Option<f64> {
    Some((v * 1e4).round() / 1e4)
}

impl MeasurementRow {
    /// The row of a measurement.
    pub fn of(m: &Measurement) -> MeasurementRow {
        let row = MeasurementRow {
            name: m.name.clone(),
            ..Default::default()
        };
        match &m.kind {
            MeasurementKind::Point(p) => MeasurementRow {
                kind: "point".into(),
                uncertainty: tenth_mm(p.uncertainty_m),
                a_e: tenth_mm(p.crs.e),
                a_n: tenth_mm(p.crs.n),
                a_h: tenth_mm(p.crs.h),
                a_source: source_label(p),
                ..row
            },
            MeasurementKind::Distance { a, b, reading: r } => MeasurementRow {
                kind: "distance".into(),
                distance_3d: tenth_mm(r.distance_3d),
                horizontal: tenth_mm(r.horizontal),
                delta_h: tenth_mm(r.delta_h),
                depth: tenth_mm(r.depth),
                uncertainty: tenth_mm(r.uncertainty_m),
                a_e: tenth_mm(a.crs.e),
                a_n: tenth_mm(a.crs.n),
                a_h: tenth_mm(a.crs.h),
                a_source: source_label(a),
                b_e: tenth_mm(b.crs.e),
                b_n: tenth_mm(b.crs.n),
                b_h: tenth_mm(b.crs.h),
                b_source: source_label(b),
                ..row
            },
        }
    }
}

/// Measurements as CSV: one row each ([`MeasurementRow`]), text fields quoted where needed.
pub fn measurements_to_csv(items: &[Measurement]) -> String {
    crate::io::table::csv_text(
        items.iter().map(MeasurementRow::of),
        &[
            "name",
            "kind",
            "distance_3d",
            "horizontal",
            "delta_h",
            "depth",
            "uncertainty",
            "a_E",
            "a_N",
            "a_H",
            "a_source",
            "b_E",
            "b_N",
            "b_H",
            "b_source",
        ],
    )
}

/// A measurement CSV that cannot be read: the line and what is wrong there.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct MeasurementCsvError {
    pub line: u64,
    pub message: String,
}

/// Reads a measurement CSV (as [`measurements_to_csv`] writes it) back into its rows.
pub fn parse_measurements_csv(text: &str) -> Result<Vec<MeasurementRow>, MeasurementCsvError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    reader
        .deserialize()
        .map(|row| {
            row.map_err(|e: csv::Error| MeasurementCsvError {
                line: e.position().map_or(0, |p| p.line()),
                message: e.to_string(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_are_exact_at_ggrs87_magnitudes() {
        let a = PickedPoint {
            crs: Enh::new(502_345.678_9, 3_929_012.345_6, 7.891),
            normal: [1.0, 0.0, 0.0],
            source: PointSource::Surface,
            uncertainty_m: 0.003,
        };
        let b = PickedPoint {
            crs: Enh::new(502_348.678_9, 3_929_016.345_6, 9.891),
            ..a.clone()
        };
        let d = distance(&a, &b);
        assert!((d.horizontal - 5.0).abs() < 1e-9);
        assert!((d.delta_h - 2.0).abs() < 1e-9);
        assert!((d.distance_3d - 29f64.sqrt()).abs() < 1e-9);
        // Along the normal (east) the second point is 3 m off the first.
        assert!((d.depth - 3.0).abs() < 1e-9);
        assert!((d.uncertainty_m - 0.003 * 2f64.sqrt()).abs() < 1e-12);
        assert_eq!(crate::georef::format_mm(a.crs.e), "502345.679");
    }

    #[test]
    fn the_csv_reads_back_with_the_same_values_quotes_and_all() {
        let a = PickedPoint {
            crs: Enh::new(502_345.678_94, 3_929_012.345_6, 7.891),
            normal: [0.0, 0.0, 1.0],
            source: PointSource::SurveyPoint {
                id: "P \"12\", east".into(),
            },
            uncertainty_m: 0.003,
        };
        let b = PickedPoint {
            crs: Enh::new(502_348.1, 3_929_016.2, 9.3),
            source: PointSource::Vertex,
            ..a.clone()
        };
        let items = vec![
            Measurement {
                name: "Door, west".into(),
                kind: MeasurementKind::Point(a.clone()),
            },
            Measurement {
                name: "Span".into(),
                kind: MeasurementKind::Distance {
                    reading: distance(&a, &b),
                    a,
                    b,
                },
            },
        ];
        let text = measurements_to_csv(&items);
        let rows = parse_measurements_csv(&text).unwrap();
        let want: Vec<MeasurementRow> = items.iter().map(MeasurementRow::of).collect();
        assert_eq!(rows, want);
        assert_eq!(rows[0].name, "Door, west");
        assert_eq!(rows[0].a_e, Some(502_345.678_9));
        assert!(text.contains(",502348.1000,"), "{text}");
        assert_eq!(rows[0].a_source, "survey P \"12\", east");
        assert_eq!(rows[1].b_source, "vertex");
        assert_eq!(
            rows[1].horizontal,
            tenth_mm(((2.421_06f64).powi(2) + 3.8544f64.powi(2)).sqrt())
        );
        // The survey reader takes the quoted fields Cupola writes too.
        let e = parse_measurements_csv("name,kind\n\"x\",point,oops\n").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
    }
}
