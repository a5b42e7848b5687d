//! The summit cap: the part of the dome above the last band, developed in one piece by an
//! azimuthal projection about the dome's axis — what the study proposes for future work,
//! after the polar caps of cartography, instead of ever narrower zones.
//!
//! Orthographic (the default): onto the level plane, seen along the dome's axis. Every level
//! section of the cap — its rim where it meets the zones below, an oculus, a lantern's ring —
//! lies in a plane parallel to the drawing, so it keeps its length and shape whatever the
//! dome's plan (circle, oval, ellipse); lengths up the cap shrink by the cosine of its slope,
//! which the report's distortion shows. A cap that turns under itself (a bulge within it)
//! folds, and is counted as folded. Stereographic: from the point of the cap's best-fitting
//! sphere opposite the cap onto the sphere's tangent plane at the cap's centre; conformal,
//! true to scale at the centre and growing as `1 / cos²(θ/2)` at angle θ from it — for a
//! spherical cap only: a cap that departs from its sphere by more than
//! [`SPHERE_TOLERANCE`] of its radius is refused (a sphere fitted to an ellipsoid's cap had
//! turned 734 000 of its triangles over).

use super::bands::BandMesh;
use super::stitch::{Plane, fit_plane};
use glam::{DMat4, DVec2, DVec3, DVec4};
use serde::{Deserialize, Serialize};

/// How the summit cap is developed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum CapProjection {
    #[default]
    Orthographic,
    Stereographic,
}

/// How far (largest distance, as a share of its radius) a cap may depart from its best
/// sphere and still be developed stereographically.
pub const SPHERE_TOLERANCE: f64 = 0.005;

/// The centre and radius of the sphere that best fits `points` (algebraic least squares:
/// `|p|² = 2c·p + k`, `R² = k + |c|²`). `None` when they lie on a plane or a line.
pub fn fit_sphere(points: &[DVec3]) -> Option<(DVec3, f64)> {
    if points.len() < 4 {
        return None;
    }
    let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
    let (mut ata, mut atb) = (DMat4::ZERO, DVec4::ZERO);
    for p in points {
        let q = *p - mean; // centred, for conditioning
        let row = DVec4::new(2.0 * q.x, 2.0 * q.y, 2.0 * q.z, 1.0);
        ata += DMat4::from_cols(row * row.x, row * row.y, row * row.z, row * row.w);
        atb += row * q.length_squared();
    }
    if ata.determinant().abs() < 1e-18 {
        return None;
    }
    let x = ata.inverse() * atb;
    let c = DVec3::new(x.x, x.y, x.z);
    let r2 = x.w + c.length_squared();
    (r2 > 0.0 && r2.is_finite()).then(|| (c + mean, r2.sqrt()))
}

/// Develops the cap: the place of every vertex, metres, north up, the lower left of its
/// bounds at the origin; and the plane it was projected on. An error says why the cap cannot
/// be developed so.
pub fn develop_cap(
    mesh: &BandMesh,
    projection: CapProjection,
) -> Result<(Vec<DVec2>, Plane), String> {
    let mean = fit_plane(mesh, 0..mesh.triangles.len()).ok_or("the cap has no area")?;
    let (points, plane) = match projection {
        CapProjection::Orthographic => {
            // Along the dome's axis, facing as the cap does; a "cap" steeper than 60° on
            // average is no summit, and is seen along its own mean normal.
            let plane = if mean.normal.y.abs() >= 0.5 {
                Plane::new(mean.origin, DVec3::Y * mean.normal.y.signum())
            } else {
                mean
            };
            (
                mesh.positions.iter().map(|p| plane.project(*p)).collect(),
                plane,
            )
        }
        CapProjection::Stereographic => {
            let (centre, radius) =
                fit_sphere(&mesh.positions).ok_or("the cap is flat: it has no sphere")?;
            let off = mesh
                .positions
                .iter()
                .map(|p| (p.distance(centre) - radius).abs())
                .fold(0.0, f64::max);
            if off > SPHERE_TOLERANCE * radius {
                return Err(format!(
                    "the cap is no sphere (it departs from its best one, of radius {radius:.2} m, \
                     by up to {:.0} mm), so a stereographic projection would not be conformal: \
                     develop it orthographically",
                    off * 1e3
                ));
            }
            // The normals face the sphere's centre: the cap lies against its mean normal.
            let n = mean.normal;
            let tangent = centre - n * radius;
            let from = centre + n * radius;
            let at = Plane::new(tangent, n);
            let points = mesh
                .positions
                .iter()
                .map(|p| {
                    let d = (*p - from).dot(-n);
                    let s = if d > 1e-9 { 2.0 * radius / d } else { 1.0 };
                    at.project(from + (*p - from) * s)
                })
                .collect();
            (points, at)
        }
    };
    let mut points: Vec<DVec2> = points;
    let min = points.iter().fold(DVec2::splat(f64::MAX), |m, p| m.min(*p));
    for p in &mut points {
        *p -= min;
    }
    Ok((points, plane))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sphere_is_fitted_exactly() {
        let c = DVec3::new(1.0, -2.0, 3.0);
        let pts: Vec<DVec3> = (0..50)
            .map(|i| {
                let (a, b) = (i as f64 * 0.37, 0.2 + i as f64 * 0.011);
                c + DVec3::new(a.cos() * b.sin(), b.cos(), a.sin() * b.sin()) * 7.5
            })
            .collect();
        let (centre, r) = fit_sphere(&pts).unwrap();
        assert!(centre.distance(c) < 1e-9 && (r - 7.5).abs() < 1e-9);
        assert!(fit_sphere(&[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X + DVec3::Y]).is_none());
    }
}
