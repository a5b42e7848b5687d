//! A region picked on the surface: the polygon of picked points, the surface it encloses, its
//! area on the surface and on its best plane, and the plane fitted to that surface (a wall's
//! lean, a vault's sag, a floor's flatness).
//!
//! The polygon's best plane is the least-squares plane of its vertices (the smallest axis of
//! their scatter), facing the side the points were picked from. The surface inside is found by
//! rays along that plane's normal through a grid of cells laid over the polygon (about
//! [`REGION_SAMPLES`] of them), each taking the surface nearest the plane; a cell's surface area
//! is its share of the polygon's area over |cos θ|, θ the angle between the triangle hit and the plane (exact on
//! each planar facet), capped at [`STEEPEST_DEG`] so a facet along the rays cannot blow it up.
//! Cells where no surface is found (a window, a hole in the scan) add nothing and lower the
//! coverage the reading gives. The fitted plane is the area-weighted least-squares plane of
//! the points hit, with its RMS and largest residual.
//!
//! Limits: the surface must be a height field over the polygon's plane (one sheet seen from
//! one side): a region round a corner or over a vault's crown from below its springing reads
//! the nearest sheet only.

use crate::geometry::bvh::{Bvh, Ray};
use crate::geometry::eigen::scatter;
use crate::georef::{Enh, Georef};
use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// About this many cells are laid over a region.
pub const REGION_SAMPLES: usize = 40_000;
/// Facets steeper to the region's plane than this count as this steep.
pub const STEEPEST_DEG: f64 = 85.0;

/// A plane fitted to a region of the surface; the normal is in the local frame (E, H, −N)
/// and faces the side the region was picked from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FittedPlane {
    pub centroid: Enh,
    pub normal: [f64; 3],
    /// RMS and largest distance of the surface from the plane, metres.
    pub rms_m: f64,
    pub max_m: f64,
    /// Surface points the plane was fitted to.
    pub samples: usize,
}

impl FittedPlane {
    fn n(&self) -> DVec3 {
        DVec3::from_array(self.normal)
    }

    /// The normal's bearing in plan, degrees clockwise from grid north (0–360); `None` for
    /// a level plane.
    pub fn azimuth_deg(&self) -> Option<f64> {
        let n = self.n();
        let (e, north) = (n.x, -n.z);
        (e.hypot(north) > 1e-9).then(|| e.atan2(north).to_degrees().rem_euclid(360.0))
    }

    /// How far the plane leans from the vertical, degrees (0 for a plumb wall, 90 for a
    /// floor).
    pub fn lean_from_vertical_deg(&self) -> f64 {
        self.n().y.abs().clamp(0.0, 1.0).asin().to_degrees()
    }

    /// The lean as a wall's out-of-plumb, millimetres per metre of height.
    pub fn lean_mm_per_m(&self) -> f64 {
        self.lean_from_vertical_deg().to_radians().tan() * 1000.0
    }

    /// How far the plane tilts from the level, degrees (0 for a level floor).
    pub fn tilt_from_level_deg(&self) -> f64 {
        self.n().y.abs().clamp(0.0, 1.0).acos().to_degrees()
    }

    /// The signed distance of a point from the plane, positive on the side it faces.
    pub fn offset(&self, georef: &Georef, p: Enh) -> f64 {
        (georef.to_local_f64(p) - georef.to_local_f64(self.centroid)).dot(self.n())
    }

    /// The plane in words: "faces 90.0° (E), leans 12.3 mm per m from plumb, RMS 2.1 mm".
    pub fn describe(&self) -> String {
        let facing = match self.azimuth_deg() {
            Some(a) if self.tilt_from_level_deg() > 1.0 => format!("faces {a:.1}°, "),
            _ => String::new(),
        };
        let lean = if self.lean_from_vertical_deg() < 45.0 {
            format!(
                "leans {:.1} mm per m from plumb ({:.2}°)",
                self.lean_mm_per_m(),
                self.lean_from_vertical_deg()
            )
        } else {
            format!("tilts {:.2}° from level", self.tilt_from_level_deg())
        };
        format!(
            "{facing}{lean}, RMS {:.1} mm, largest {:.1} mm over {} points",
            self.rms_m * 1000.0,
            self.max_m * 1000.0,
            self.samples
        )
    }
}

/// The surface a polygon of picked points encloses, as [`region`] finds it.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Area on the surface, and of the polygon on its best plane, square metres.
    pub surface_m2: f64,
    pub plane_m2: f64,
    /// Share of the polygon where surface was found (1 when the surface covers it all).
    pub coverage: f64,
    /// The plane fitted to the surface found; `None` when fewer than three points were hit.
    pub fitted: Option<FittedPlane>,
}

/// The best plane of a polygon's vertices: centroid, unit normal facing `towards`, and the two
/// axes in it.
fn polygon_plane(points: &[DVec3], towards: DVec3) -> Option<(DVec3, DVec3, DVec3, DVec3)> {
    let weighed: Vec<(DVec3, f64)> = points.iter().map(|p| (*p, 1.0)).collect();
    let (c, values, axes) = scatter(&weighed)?;
    // Collinear (or coincident) points span no plane.
    if values[1] <= 1e-12 * values[2].max(1e-300) || values[2] <= 0.0 {
        return None;
    }
    let mut n = axes[0].normalize();
    if n.dot(towards) < 0.0 {
        n = -n;
    }
    let e1 = axes[2].normalize();
    let e2 = n.cross(e1);
    Some((c, n, e1, e2))
}

/// The polygon's area by the shoelace formula (absolute).
fn shoelace(ring: &[DVec2]) -> f64 {
    let mut twice = 0.0;
    for (i, a) in ring.iter().enumerate() {
        let b = ring[(i + 1) % ring.len()];
        twice += a.perp_dot(b);
    }
    0.5 * twice.abs()
}

/// The surface that the polygon `corners` (CRS, in picking order, ≥ 3 not on a line) encloses
/// on `surface` (local frame), seen from the side `towards` (local; the picks' mean normal).
pub fn region(
    surface: &Bvh,
    georef: &Georef,
    corners: &[Enh],
    towards: DVec3,
) -> Result<Region, String> {
    if corners.len() < 3 {
        return Err("a region needs three points or more".to_owned());
    }
    let local: Vec<DVec3> = corners.iter().map(|p| georef.to_local_f64(*p)).collect();
    let Some((c, n, e1, e2)) = polygon_plane(&local, towards) else {
        return Err("the region's points lie on a line".to_owned());
    };
    let ring: Vec<DVec2> = local
        .iter()
        .map(|p| DVec2::new((*p - c).dot(e1), (*p - c).dot(e2)))
        .collect();
    let plane_m2 = shoelace(&ring);
    let (lo, hi) = ring.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let cell = (plane_m2 / REGION_SAMPLES as f64).sqrt().max(1e-4);
    // The surface may stand off the corners' plane (a vault's sag): rays start well clear.
    let off = local
        .iter()
        .map(|p| (*p - c).dot(n).abs())
        .fold(0.0, f64::max);
    let reach = off + 0.5 * (hi - lo).max_element() + 0.1;
    let min_cos = STEEPEST_DEG.to_radians().cos();
    let (nx, ny) = (
        ((hi.x - lo.x) / cell).ceil() as usize,
        ((hi.y - lo.y) / cell).ceil() as usize,
    );
    let dir = (-n).as_vec3();
    // Rows in parallel, joined in order: the same figures whatever the number of threads.
    let rows: Vec<(usize, Vec<(DVec3, f64)>)> = (0..ny)
        .into_par_iter()
        .map(|j| {
            let (mut inside, mut hits) = (0usize, Vec::new());
            for i in 0..nx {
                let q = DVec2::new(
                    lo.x + (i as f64 + 0.5) * cell,
                    lo.y + (j as f64 + 0.5) * cell,
                );
                if !crate::geometry::boundary::encloses(&ring, q) {
                    continue;
                }
                inside += 1;
                let start = c + e1 * q.x + e2 * q.y + n * reach;
                if let Some((p, cos)) = nearest_sheet(surface, start.as_vec3(), dir, reach) {
                    hits.push((p, cell * cell / cos.max(min_cos)));
                }
            }
            (inside, hits)
        })
        .collect();
    let inside: usize = rows.iter().map(|r| r.0).sum();
    if inside == 0 {
        return Err("the region is too small to measure".to_owned());
    }
    // Each cell inside stands for an equal share of the polygon: the cells round the edge,
    // inside or out by their centres, then bias nothing.
    let share = plane_m2 / (inside as f64 * cell * cell);
    let hits: Vec<(DVec3, f64)> = rows
        .into_iter()
        .flat_map(|r| r.1)
        .map(|(p, a)| (p, a * share))
        .collect();
    let found = hits.len();
    let surface_m2: f64 = hits.iter().map(|h| h.1).sum();
    let fitted = fit_plane(&hits, n).map(|(centroid, normal, rms_m, max_m)| FittedPlane {
        centroid: georef.to_crs_f64(centroid),
        normal: normal.to_array(),
        rms_m,
        max_m,
        samples: hits.len(),
    });
    Ok(Region {
        surface_m2,
        plane_m2,
        coverage: found as f64 / inside as f64,
        fitted,
    })
}

/// Of every surface a ray from `start` along `dir` meets within `2·reach`, the one nearest the
/// region's plane (at `reach`): its point and |cos| of its angle to the ray.
fn nearest_sheet(surface: &Bvh, start: Vec3, dir: Vec3, reach: f64) -> Option<(DVec3, f64)> {
    let ray = Ray::new(start, dir);
    let mut best: Option<(f64, DVec3, f64)> = None;
    let mut from = 0.0;
    let mut count = 0;
    while count < 256
        && let Some(hit) = surface.cast(&ray, from, (2.0 * reach) as f32)
    {
        count += 1;
        let [a, b, cc] = hit.corners.map(|p| p.as_dvec3());
        let (u, v) = (hit.u as f64, hit.v as f64);
        let p = a * (1.0 - u - v) + b * u + cc * v;
        let gap = (hit.t as f64 - reach).abs();
        if best.is_none_or(|(g, _, _)| gap < g) {
            best = Some((gap, p, hit.normal.dot(dir).abs() as f64));
        }
        from = hit.t + 1e-4;
    }
    best.map(|(_, p, cos)| (p, cos))
}

/// The area-weighted least-squares plane of `points`: centroid, unit normal facing `towards`,
/// RMS and largest residual.
fn fit_plane(points: &[(DVec3, f64)], towards: DVec3) -> Option<(DVec3, DVec3, f64, f64)> {
    if points.len() < 3 {
        return None;
    }
    let (c, values, axes) = scatter(points)?;
    let w: f64 = points.iter().map(|p| p.1).sum();
    if values[1] <= 1e-12 * values[2].max(1e-300) {
        return None;
    }
    let mut n = axes[0].normalize();
    if n.dot(towards) < 0.0 {
        n = -n;
    }
    let (mut sq, mut max) = (0.0, 0.0f64);
    for (p, a) in points {
        let d = (*p - c).dot(n);
        sq += a * d * d;
        max = max.max(d.abs());
    }
    Some((c, n, (sq / w).sqrt(), max))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_polygon_s_plane_faces_the_side_it_was_picked_from() {
        let square = [
            DVec3::new(0.0, 0.0, 0.0),
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(2.0, 2.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
        ];
        let (c, n, _, _) = polygon_plane(&square, DVec3::NEG_Z).unwrap();
        assert!((c - DVec3::new(1.0, 1.0, 0.0)).length() < 1e-12);
        assert!((n - DVec3::NEG_Z).length() < 1e-9);
        assert!(polygon_plane(&square[..2], DVec3::Z).is_none());
        let ring = [
            DVec2::ZERO,
            DVec2::X * 2.0,
            DVec2::splat(2.0),
            DVec2::Y * 2.0,
        ];
        assert_eq!(shoelace(&ring), 4.0);
    }

    #[test]
    fn a_plane_reads_its_bearing_and_lean() {
        // A wall facing east, leaning back 1 in 100 (its normal 10 mrad above level).
        let lean = 0.01f64.atan();
        let p = FittedPlane {
            centroid: Enh::new(0.0, 0.0, 0.0),
            normal: [lean.cos(), lean.sin(), 0.0],
            rms_m: 0.0,
            max_m: 0.0,
            samples: 3,
        };
        assert!((p.azimuth_deg().unwrap() - 90.0).abs() < 1e-9);
        assert!((p.lean_mm_per_m() - 10.0).abs() < 1e-9);
        assert!(
            p.describe().contains("leans 10.0 mm per m"),
            "{}",
            p.describe()
        );
        let floor = FittedPlane {
            normal: [0.0, 1.0, 0.0],
            ..p
        };
        assert!(floor.azimuth_deg().is_none() && floor.tilt_from_level_deg() < 1e-9);
    }
}
