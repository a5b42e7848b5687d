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
//! normal at the first point, as restorers read a wall's relief. Beyond two points: a
//! polyline's length ([`polyline`]), a polygon's area on the surface and on its best plane
//! ([`area`], over [`super::region`]), the angle at a vertex of three points ([`angle`]), a
//! point's height above a chosen [`Level`] ([`height`]) and its offset from a plane fitted to
//! a picked region ([`plane_offset`]: a wall's out-of-plumb, a vault's sag). A note pinned to
//! a point ([`MeasurementKind::Note`]) is kept, listed and exported with them.
//!
//! Uncertainties are one sigma, propagated to first order from the points' own: a length's
//! from every vertex's (each segment's ends independent), an area's by the shoelace formula's
//! derivative (|p₊ − p₋|/2 at each vertex, in the plane), an angle's from each arm's end
//! across its length.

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
    /// A point of a scan's point cloud: its file's name and the point's index there.
    ScanPoint { cloud: String, index: u64 },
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
        PickedPoint::on_triangle(georef, local, hit.normal, &hit.corners)
    }

    /// A point on the surface at `local`, on the triangle `corners` facing `normal`: its
    /// uncertainty, as every pick's, half the triangle's longest edge (the mesh's resolution
    /// there).
    pub fn on_triangle(
        georef: &Georef,
        local: DVec3,
        normal: Vec3,
        corners: &[Vec3; 3],
    ) -> PickedPoint {
        PickedPoint {
            crs: georef.to_crs_f64(local),
            normal: normal.as_dvec3().to_array(),
            source: PointSource::Surface,
            uncertainty_m: 0.5 * longest_edge(corners) as f64,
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

/// Readings along a polyline, metres: its length in 3D and in plan, and the rise from its first
/// point to its last.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolylineReading {
    pub length_3d: f64,
    pub horizontal: f64,
    pub delta_h: f64,
    pub uncertainty_m: f64,
}

/// The readings along the polyline through `points` (in order).
pub fn polyline(points: &[PickedPoint]) -> PolylineReading {
    let (mut length_3d, mut horizontal, mut var) = (0.0, 0.0, 0.0);
    for w in points.windows(2) {
        let r = distance(&w[0], &w[1]);
        length_3d += r.distance_3d;
        horizontal += r.horizontal;
        var += r.uncertainty_m.powi(2);
    }
    PolylineReading {
        length_3d,
        horizontal,
        delta_h: match (points.first(), points.last()) {
            (Some(a), Some(b)) => b.crs.h - a.crs.h,
            _ => 0.0,
        },
        uncertainty_m: var.sqrt(),
    }
}

/// A polygon's readings: its area on the surface it encloses and on its best plane (square
/// metres), its perimeter (metres), the share of it where surface was found.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AreaReading {
    pub surface_m2: f64,
    pub plane_m2: f64,
    pub perimeter_m: f64,
    pub coverage: f64,
    pub uncertainty_m2: f64,
}

/// The readings of the polygon `points` (closed back to the first) over the surface
/// `region` found inside it ([`super::region::region`]).
pub fn area(
    georef: &Georef,
    points: &[PickedPoint],
    region: &super::region::Region,
) -> AreaReading {
    let n = points.len();
    let local: Vec<DVec3> = points.iter().map(|p| p.local(georef)).collect();
    let mut perimeter_m = 0.0;
    let mut var = 0.0;
    for i in 0..n {
        let next = local[(i + 1) % n];
        perimeter_m += (next - local[i]).length();
        // ∂A/∂pᵢ has the size |pᵢ₊₁ − pᵢ₋₁| / 2 in the polygon's plane.
        let prev = local[(i + n - 1) % n];
        var += (points[i].uncertainty_m * 0.5 * (next - prev).length()).powi(2);
    }
    AreaReading {
        surface_m2: region.surface_m2,
        plane_m2: region.plane_m2,
        perimeter_m,
        coverage: region.coverage,
        uncertainty_m2: var.sqrt(),
    }
}

/// The angle at a vertex between two arms, degrees (0–180).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleReading {
    pub degrees: f64,
    pub uncertainty_deg: f64,
}

/// The angle at `vertex` from `a` to `b`; `None` when an arm has no length.
pub fn angle(a: &PickedPoint, vertex: &PickedPoint, b: &PickedPoint) -> Option<AngleReading> {
    let v = vertex.crs.to_dvec3();
    let (da, db) = (a.crs.to_dvec3() - v, b.crs.to_dvec3() - v);
    let (la, lb) = (da.length(), db.length());
    if la < 1e-9 || lb < 1e-9 {
        return None;
    }
    let cos = (da.dot(db) / (la * lb)).clamp(-1.0, 1.0);
    // Each end moves its arm across by its uncertainty; the vertex moves both.
    let var = (a.uncertainty_m / la).powi(2)
        + (b.uncertainty_m / lb).powi(2)
        + vertex.uncertainty_m.powi(2) * (1.0 / (la * la) + 1.0 / (lb * lb));
    Some(AngleReading {
        degrees: cos.acos().to_degrees(),
        uncertainty_deg: var.sqrt().to_degrees(),
    })
}

/// The level heights are read from: a height in the CRS (typed, or a picked point's) and its
/// uncertainty.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Level {
    pub name: String,
    pub h: f64,
    pub uncertainty_m: f64,
}

/// A point's height above a [`Level`], metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HeightReading {
    pub height: f64,
    pub uncertainty_m: f64,
}

pub fn height(point: &PickedPoint, level: &Level) -> HeightReading {
    HeightReading {
        height: point.crs.h - level.h,
        uncertainty_m: point.uncertainty_m.hypot(level.uncertainty_m),
    }
}

/// A point's signed distance from a fitted plane (positive on the side it faces), metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlaneOffsetReading {
    pub offset_m: f64,
    pub uncertainty_m: f64,
}

pub fn plane_offset(
    georef: &Georef,
    plane: &super::region::FittedPlane,
    point: &PickedPoint,
) -> PlaneOffsetReading {
    // The plane's own uncertainty: its residuals' RMS over the points it was fitted to.
    let fit = plane.rms_m / (plane.samples.max(1) as f64).sqrt();
    PlaneOffsetReading {
        offset_m: plane.offset(georef, point.crs),
        uncertainty_m: point.uncertainty_m.hypot(fit),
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
    Polyline {
        points: Vec<PickedPoint>,
        reading: PolylineReading,
    },
    /// A polygon on the surface; the plane fitted to the surface inside it, when found.
    Area {
        points: Vec<PickedPoint>,
        reading: AreaReading,
        plane: Option<super::region::FittedPlane>,
    },
    Angle {
        a: PickedPoint,
        vertex: PickedPoint,
        b: PickedPoint,
        reading: AngleReading,
    },
    Height {
        point: PickedPoint,
        level: Level,
        reading: HeightReading,
    },
    /// A point's offset from the plane fitted to the surface inside the polygon `region`.
    PlaneOffset {
        region: Vec<PickedPoint>,
        plane: super::region::FittedPlane,
        point: PickedPoint,
        reading: PlaneOffsetReading,
    },
    /// A note pinned to a point of the surface (its title is the measurement's name): what a
    /// restorer saw there, and a photo of it (a file's path), if any.
    Note {
        point: PickedPoint,
        text: String,
        photo: Option<String>,
    },
}

impl MeasurementKind {
    /// The kind's name, as the CSV's `kind` column has it.
    pub fn label(&self) -> &'static str {
        match self {
            MeasurementKind::Point(_) => "point",
            MeasurementKind::Distance { .. } => "distance",
            MeasurementKind::Polyline { .. } => "polyline",
            MeasurementKind::Area { .. } => "area",
            MeasurementKind::Angle { .. } => "angle",
            MeasurementKind::Height { .. } => "height",
            MeasurementKind::PlaneOffset { .. } => "plane_offset",
            MeasurementKind::Note { .. } => "note",
        }
    }

    /// Every point the measurement was taken from, in order.
    pub fn points(&self) -> Vec<&PickedPoint> {
        match self {
            MeasurementKind::Point(p) => vec![p],
            MeasurementKind::Distance { a, b, .. } => vec![a, b],
            MeasurementKind::Polyline { points, .. } | MeasurementKind::Area { points, .. } => {
                points.iter().collect()
            }
            MeasurementKind::Angle { a, vertex, b, .. } => vec![a, vertex, b],
            MeasurementKind::Height { point, .. } => vec![point],
            MeasurementKind::PlaneOffset { region, point, .. } => {
                region.iter().chain(std::iter::once(point)).collect()
            }
            MeasurementKind::Note { point, .. } => vec![point],
        }
    }

    /// The main reading in words, in metres, as the CLI and the DXF's labels give it.
    pub fn headline(&self) -> String {
        self.headline_in(Units::Metres)
    }

    /// The main reading in words with lengths in `units`, as the list and the labels in the
    /// view show it (coordinates stay in the CRS's metres, areas in m², angles in degrees).
    pub fn headline_in(&self, units: Units) -> String {
        match self {
            MeasurementKind::Point(p) => format!(
                "E {} N {} H {}",
                crate::georef::format_mm(p.crs.e),
                crate::georef::format_mm(p.crs.n),
                crate::georef::format_mm(p.crs.h)
            ),
            MeasurementKind::Distance { reading: r, .. } => units.length(r.distance_3d),
            MeasurementKind::Polyline { reading: r, .. } => units.length(r.length_3d),
            MeasurementKind::Area { reading: r, .. } => format!("{:.3} m²", r.surface_m2),
            MeasurementKind::Angle { reading: r, .. } => format!("{:.2}°", r.degrees),
            MeasurementKind::Height { reading: r, .. } => units.signed(r.height),
            MeasurementKind::PlaneOffset { reading: r, .. } => {
                Units::Millimetres.signed(r.offset_m)
            }
            MeasurementKind::Note { text, .. } => {
                let first = text.lines().next().unwrap_or("").trim();
                if first.chars().count() > 60 {
                    format!("{}…", first.chars().take(59).collect::<String>())
                } else {
                    first.to_owned()
                }
            }
        }
    }
}

/// The unit lengths read in: metres to the millimetre, centimetres to the tenth, millimetres
/// whole. The CSV, GeoJSON and DXF keep metres whatever is chosen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Units {
    #[default]
    Metres,
    Centimetres,
    Millimetres,
}

impl Units {
    pub const ALL: [Units; 3] = [Units::Metres, Units::Centimetres, Units::Millimetres];

    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Centimetres => "cm",
            Units::Millimetres => "mm",
        }
    }

    /// `metres` in this unit, with its symbol: "2.345 m", "234.5 cm", "2345 mm".
    pub fn length(self, metres: f64) -> String {
        match self {
            Units::Metres => format!("{metres:.3} m"),
            Units::Centimetres => format!("{:.1} cm", metres * 100.0),
            Units::Millimetres => format!("{:.0} mm", metres * 1000.0),
        }
    }

    /// [`Units::length`] with its sign always written.
    pub fn signed(self, metres: f64) -> String {
        match self {
            Units::Metres => format!("{metres:+.3} m"),
            Units::Centimetres => format!("{:+.1} cm", metres * 100.0),
            Units::Millimetres => format!("{:+.0} mm", metres * 1000.0),
        }
    }
}

fn source_label(p: &PickedPoint) -> String {
    match &p.source {
        PointSource::Surface => "surface".to_owned(),
        PointSource::Vertex => "vertex".to_owned(),
        PointSource::SurveyPoint { id } => format!("survey {id}"),
        PointSource::ScanPoint { cloud, index } => format!("point {index} of {cloud}"),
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
    /// A polyline's length, or a polygon's perimeter.
    #[serde(default, serialize_with = "fixed_4")]
    pub length: Option<f64>,
    /// A polygon's area on the surface and on its best plane, m².
    #[serde(default, serialize_with = "fixed_4")]
    pub area_surface: Option<f64>,
    #[serde(default, serialize_with = "fixed_4")]
    pub area_plane: Option<f64>,
    #[serde(default, serialize_with = "fixed_4")]
    pub angle_deg: Option<f64>,
    /// A point's height above the level `level_h` (CRS).
    #[serde(default, serialize_with = "fixed_4")]
    pub height: Option<f64>,
    #[serde(default, serialize_with = "fixed_4")]
    pub level_h: Option<f64>,
    /// A point's offset from a fitted plane, described in `plane`.
    #[serde(default, serialize_with = "fixed_4")]
    pub offset: Option<f64>,
    #[serde(default)]
    pub plane: String,
    /// The reading's uncertainty, in its own unit (m, m² or degrees).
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
    /// Every point of a polyline, polygon, angle or region, `E N H` each, `;` between.
    #[serde(default)]
    pub vertices: String,
    /// A note's text and its photo's path.
    #[serde(default)]
    pub text: String,
    #[serde(default)]
    pub photo: String,
}

/// Writes a value with four decimals (`502124.9000`), so columns line up in a spreadsheet;
/// nothing for a value a row does not have.
fn fixed_4<S: serde::Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        Some(v) => s.serialize_str(&format!("{v:.4}")),
        None => s.serialize_none(),
    }
}

/// A value as the CSV writes it: to four decimals (a tenth of a millimetre; of a degree, a
/// ten-thousandth).
fn four_places(v: f64) -> Option<f64> {
    Some((v * 1e4).round() / 1e4)
}

impl MeasurementRow {
    /// The row of a measurement.
    pub fn of(m: &Measurement) -> MeasurementRow {
        let row = MeasurementRow {
            name: m.name.clone(),
            kind: m.kind.label().into(),
            ..Default::default()
        };
        match &m.kind {
            MeasurementKind::Point(p) => MeasurementRow {
                uncertainty: four_places(p.uncertainty_m),
                a_e: four_places(p.crs.e),
                a_n: four_places(p.crs.n),
                a_h: four_places(p.crs.h),
                a_source: source_label(p),
                ..row
            },
            MeasurementKind::Distance { a, b, reading: r } => MeasurementRow {
                distance_3d: four_places(r.distance_3d),
                horizontal: four_places(r.horizontal),
                delta_h: four_places(r.delta_h),
                depth: four_places(r.depth),
                uncertainty: four_places(r.uncertainty_m),
                ..row.ends(a, b)
            },
            MeasurementKind::Polyline { points, reading: r } => MeasurementRow {
                length: four_places(r.length_3d),
                horizontal: four_places(r.horizontal),
                delta_h: four_places(r.delta_h),
                uncertainty: four_places(r.uncertainty_m),
                ..row.path(points)
            },
            MeasurementKind::Area {
                points,
                reading: r,
                plane,
            } => MeasurementRow {
                length: four_places(r.perimeter_m),
                area_surface: four_places(r.surface_m2),
                area_plane: four_places(r.plane_m2),
                uncertainty: four_places(r.uncertainty_m2),
                plane: plane.as_ref().map_or_else(String::new, |p| p.describe()),
                ..row.path(points)
            },
            MeasurementKind::Angle {
                a,
                vertex,
                b,
                reading: r,
            } => MeasurementRow {
                angle_deg: four_places(r.degrees),
                uncertainty: four_places(r.uncertainty_deg),
                ..row.ends(a, b).vertices([a, vertex, b].into_iter())
            },
            MeasurementKind::Height {
                point,
                level,
                reading: r,
            } => MeasurementRow {
                height: four_places(r.height),
                level_h: four_places(level.h),
                uncertainty: four_places(r.uncertainty_m),
                plane: format!("above {}", level.name),
                ..row.point(point)
            },
            MeasurementKind::PlaneOffset {
                region,
                plane,
                point,
                reading: r,
            } => MeasurementRow {
                offset: four_places(r.offset_m),
                uncertainty: four_places(r.uncertainty_m),
                plane: plane.describe(),
                ..row.point(point).vertices(region.iter())
            },
            MeasurementKind::Note { point, text, photo } => MeasurementRow {
                uncertainty: four_places(point.uncertainty_m),
                text: text.clone(),
                photo: photo.clone().unwrap_or_default(),
                ..row.point(point)
            },
        }
    }

    /// The row with `p` as its first point.
    fn point(self, p: &PickedPoint) -> MeasurementRow {
        MeasurementRow {
            a_e: four_places(p.crs.e),
            a_n: four_places(p.crs.n),
            a_h: four_places(p.crs.h),
            a_source: source_label(p),
            ..self
        }
    }

    /// The row with `a` and `b` as its first and second points.
    fn ends(self, a: &PickedPoint, b: &PickedPoint) -> MeasurementRow {
        MeasurementRow {
            b_e: four_places(b.crs.e),
            b_n: four_places(b.crs.n),
            b_h: four_places(b.crs.h),
            b_source: source_label(b),
            ..self.point(a)
        }
    }

    /// The row of a path of points: its ends and every vertex.
    fn path(self, points: &[PickedPoint]) -> MeasurementRow {
        match (points.first(), points.last()) {
            (Some(a), Some(b)) => self.ends(a, b).vertices(points.iter()),
            _ => self,
        }
    }

    fn vertices<'a>(self, points: impl Iterator<Item = &'a PickedPoint>) -> MeasurementRow {
        let vertices = points
            .map(|p| format!("{:.4} {:.4} {:.4}", p.crs.e, p.crs.n, p.crs.h))
            .collect::<Vec<_>>()
            .join("; ");
        MeasurementRow { vertices, ..self }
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
            "length",
            "area_surface",
            "area_plane",
            "angle_deg",
            "height",
            "level_h",
            "offset",
            "plane",
            "uncertainty",
            "a_E",
            "a_N",
            "a_H",
            "a_source",
            "b_E",
            "b_N",
            "b_H",
            "b_source",
            "vertices",
            "text",
            "photo",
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
    fn lengths_read_in_the_chosen_unit() {
        assert_eq!(Units::Metres.length(2.3456), "2.346 m");
        assert_eq!(Units::Centimetres.length(2.3456), "234.6 cm");
        assert_eq!(Units::Millimetres.signed(-0.0123), "-12 mm");
        assert_eq!(Units::Centimetres.signed(0.5), "+50.0 cm");
    }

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
            four_places(((2.421_06f64).powi(2) + 3.8544f64.powi(2)).sqrt())
        );
        // The survey reader takes the quoted fields Cupola writes too.
        let e = parse_measurements_csv("name,kind\n\"x\",point,oops\n").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
    }
}
