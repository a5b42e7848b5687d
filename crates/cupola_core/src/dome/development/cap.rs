//! The summit cap: the part of the dome above the last band, developed in one piece by an
//! azimuthal projection about its centre — what the study proposes for future work, after
//! the polar caps of cartography, instead of ever narrower zones.
//!
//! Orthographic: onto the plane of the cap's mean normal, as AMOP does a band. Stereographic:
//! from the point of the cap's best-fitting sphere opposite the cap onto the sphere's tangent
//! plane at the cap's centre; conformal, true to scale at the centre and growing as
//! `1 / cos²(θ/2)` at angle θ from it.

use super::bands::BandMesh;
use super::stitch::{Plane, fit_plane};
use glam::{DMat4, DVec2, DVec3, DVec4};
use serde::{Deserialize, Serialize};

/// How the summit cap is developed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CapProjection {
    Orthographic,
    Stereographic,
}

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
/// bounds at the origin; and the plane it was projected on.
pub fn develop_cap(mesh: &BandMesh, projection: CapProjection) -> Option<(Vec<DVec2>, Plane)> {
    let plane = fit_plane(mesh, 0..mesh.triangles.len())?;
    let (points, plane) = match projection {
        CapProjection::Orthographic => (
            mesh.positions.iter().map(|p| plane.project(*p)).collect(),
            plane,
        ),
        CapProjection::Stereographic => {
            let (centre, radius) = fit_sphere(&mesh.positions)?;
            // The normals face the sphere's centre: the cap lies against its mean normal.
            let n = plane.normal;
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
    Some((points, plane))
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
