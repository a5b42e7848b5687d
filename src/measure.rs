//! Measuring on the model: picked points in the national grid and the distances between them.
//!
//! A pick is a ray from the camera through a pixel ([`pixel_ray`]) cast against the scene's
//! BVH. The hit is formed in the local frame and only then moved into the CRS in `f64`
//! ([`crate::georef`]), so coordinates keep their millimetres at GGRS87 magnitudes. A pick
//! may snap to a survey point (its surveyed coordinates are used as they are) or to a mesh
//! vertex. Every reading carries its uncertainty: the survey's stated accuracy for survey
//! points, half the longest edge of the triangle hit (the local mesh resolution) otherwise.
//!
//! A [`DistanceReading`] between two points gives the 3D distance, the horizontal distance
//! √(ΔE² + ΔN²), the vertical difference ΔH and the depth difference along the surface
//! normal at the first point, as restorers read a wall's relief.

use crate::bvh::{Bvh, Ray};
use crate::georef::{Enh, Georef};
use glam::{DVec3, Mat4, Vec2, Vec3};
use serde::{Deserialize, Serialize};

/// The ray from a perspective camera through a pixel.
///
/// `camera` is the camera-to-world transform (Bevy's convention: looking down −Z, +Y up),
/// `fov_y` the vertical field of view in radians, `viewport` the size in pixels and `pixel`
/// the position from the top-left corner. The ray starts at the eye and has unit direction.
pub fn pixel_ray(camera: &Mat4, fov_y: f32, viewport: Vec2, pixel: Vec2) -> Ray {
    let ndc = Vec2::new(
        2.0 * pixel.x / viewport.x - 1.0,
        1.0 - 2.0 * pixel.y / viewport.y,
    );
    let half_h = (0.5 * fov_y).tan();
    let half_w = half_h * viewport.x / viewport.y;
    let dir_cam = Vec3::new(ndc.x * half_w, ndc.y * half_h, -1.0).normalize();
    let origin = camera.transform_point3(Vec3::ZERO);
    Ray::new(origin, camera.transform_vector3(dir_cam).normalize())
}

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
    pub fn from_hit(georef: &Georef, hit: &crate::bvh::Hit) -> PickedPoint {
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

/// Casts a pick ray; `None` when it meets nothing (the sky).
pub fn pick(bvh: &Bvh, georef: &Georef, ray: &Ray) -> Option<(PickedPoint, crate::bvh::Hit)> {
    let hit = bvh.cast(ray, 0.0, f32::INFINITY)?;
    Some((PickedPoint::from_hit(georef, &hit), hit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Mesh;

    fn georef() -> Georef {
        Georef {
            crs: "GGRS87".into(),
            origin: Enh::new(502_000.0, 3_929_000.0, 2.0),
        }
    }

    #[test]
    fn the_ray_through_a_known_pixel_hits_the_analytic_point() {
        // A wall at z = -10 (local), camera at the origin looking down -Z, 60° vertical fov.
        let wall = Mesh {
            positions: vec![
                Vec3::new(-50.0, -50.0, -10.0),
                Vec3::new(50.0, -50.0, -10.0),
                Vec3::new(50.0, 50.0, -10.0),
                Vec3::new(-50.0, 50.0, -10.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        let bvh = Bvh::build(&[&wall]);
        let eye = Vec3::new(1.0, 1.5, 0.0);
        let cam = Mat4::from_translation(eye);
        let fov = 60f32.to_radians();
        let viewport = Vec2::new(1280.0, 720.0);
        // Pixel (960, 180): ndc (0.5, 0.5).
        let ray = pixel_ray(&cam, fov, viewport, Vec2::new(960.0, 180.0));
        let (p, _) = pick(&bvh, &georef(), &ray).unwrap();
        let half_h = (fov / 2.0).tan() as f64;
        let want_local = DVec3::new(
            1.0 + 10.0 * 0.5 * half_h * 1280.0 / 720.0,
            1.5 + 10.0 * 0.5 * half_h,
            -10.0,
        );
        let got = p.local(&georef());
        assert!((got - want_local).length() < 1e-4, "{got} vs {want_local}");
        assert!((p.uncertainty_m - 0.5 * (100f64 * 100.0 * 2.0).sqrt()).abs() < 1e-4);
    }

    #[test]
    fn projecting_a_picked_point_gives_back_its_pixel() {
        let cam = Mat4::from_rotation_translation(
            glam::Quat::from_rotation_y(0.4),
            Vec3::new(3.0, 2.0, 1.0),
        );
        let (fov, viewport) = (0.9, Vec2::new(800.0, 600.0));
        for pixel in [
            Vec2::new(10.0, 20.0),
            Vec2::new(400.0, 300.0),
            Vec2::new(790.0, 580.0),
        ] {
            let ray = pixel_ray(&cam, fov, viewport, pixel);
            let back = project(&cam, fov, viewport, ray.at(7.5)).unwrap();
            assert!(back.distance(pixel) < 1e-3, "{pixel} -> {back}");
        }
        assert!(
            project(&cam, fov, viewport, cam.transform_point3(Vec3::Z)).is_none(),
            "behind the camera"
        );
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
}

/// Pixel position of a local point seen by the camera of [`pixel_ray`]; `None` behind it.
pub fn project(camera: &Mat4, fov_y: f32, viewport: Vec2, p: Vec3) -> Option<Vec2> {
    let q = camera.inverse().transform_point3(p);
    if q.z >= -1e-4 {
        return None;
    }
    let half_h = (0.5 * fov_y).tan();
    let half_w = half_h * viewport.x / viewport.y;
    let ndc = Vec2::new(q.x / (-q.z * half_w), q.y / (-q.z * half_h));
    Some(Vec2::new(
        (ndc.x + 1.0) * 0.5 * viewport.x,
        (1.0 - ndc.y) * 0.5 * viewport.y,
    ))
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

/// Measurements as CSV: one row each, every value and both points' coordinates, metres.
pub fn to_csv(items: &[Measurement]) -> String {
    let mut s = String::from(
        "name,kind,distance_3d,horizontal,delta_h,depth,uncertainty,a_E,a_N,a_H,a_source,b_E,b_N,b_H,b_source\n",
    );
    let quote = |t: &str| format!("\"{}\"", t.replace('"', "\"\""));
    let point = |p: &PickedPoint| {
        format!(
            "{:.4},{:.4},{:.4},{}",
            p.crs.e,
            p.crs.n,
            p.crs.h,
            quote(&source_label(p))
        )
    };
    for m in items {
        match &m.kind {
            MeasurementKind::Point(p) => {
                s.push_str(&format!(
                    "{},point,,,,,{:.4},{},,,,\n",
                    quote(&m.name),
                    p.uncertainty_m,
                    point(p)
                ));
            }
            MeasurementKind::Distance { a, b, reading: r } => s.push_str(&format!(
                "{},distance,{:.4},{:.4},{:.4},{:.4},{:.4},{},{}\n",
                quote(&m.name),
                r.distance_3d,
                r.horizontal,
                r.delta_h,
                r.depth,
                r.uncertainty_m,
                point(a),
                point(b)
            )),
        }
    }
    s
}
