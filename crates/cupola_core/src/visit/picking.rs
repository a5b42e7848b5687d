//! Picking a point on the model, with snapping: what a click at a pixel designates.
//!
//! [`pick_at`] casts the ray through the pixel against the scene's BVH. With snapping on,
//! a survey point within [`SNAP_PIXELS`] on screen (and not hidden behind the surface hit)
//! wins and keeps its surveyed coordinates; else a model vertex within reach takes the
//! vertex. Vertices are gathered from the triangles seen at the pixel and on a ring around
//! it, not only from the one under the cursor, since a corner is shared by triangles on all
//! its sides. A point of a scene's point cloud within [`CLOUD_PICK_PIXELS`] of the cursor
//! and in front of the surface is picked before a surface or a vertex (a survey point still
//! wins, with snapping on): the point itself, its CRS coordinates as its file holds them. A
//! click into the sky designates nothing.
//!
//! Pure function over plain data: the app calls it from its click observer, tests call it
//! directly.

use crate::geometry::bvh::{Bvh, Hit, Ray};
use crate::georef::Georef;
use crate::survey::points::SurveyPoint;
use crate::visit::camera::CameraView;
use crate::visit::measurement::{PickedPoint, PointSource};
use crate::visit::point_cloud::{ScanHit, ScanPoints};
use glam::{Vec2, Vec3};

/// How close on screen, in pixels, a pick must be to snap to a survey point or vertex.
pub const SNAP_PIXELS: f32 = 10.0;

/// How close on screen, in pixels, a point of a cloud must be to the cursor to be picked.
pub const CLOUD_PICK_PIXELS: f32 = 4.0;

/// The tangent of the cone a cloud's points are picked in: [`CLOUD_PICK_PIXELS`] of `view`.
pub fn cloud_spread(view: &CameraView) -> f32 {
    CLOUD_PICK_PIXELS * 2.0 * (0.5 * view.fov_y).tan() / view.viewport.y.max(1.0)
}

/// The point of a cloud that `ray` (through a pixel of `view`) meets, in front of the surface
/// hit at `surface_t` or within a cone's radius behind it (a scan of the same wall lies on
/// it): which of `clouds` and its point. What the app's pointer hits and a pick both ask.
pub fn cloud_hit(
    clouds: &[&ScanPoints],
    view: &CameraView,
    ray: &Ray,
    surface_t: f32,
) -> Option<(usize, ScanHit)> {
    let spread = cloud_spread(view);
    let reach = surface_t * (1.0 + spread);
    clouds
        .iter()
        .enumerate()
        .filter_map(|(k, c)| c.pick(ray, spread, reach).map(|h| (k, h)))
        .min_by(|a, b| a.1.hit.t.total_cmp(&b.1.hit.t))
}

/// [`cloud_hit`] as a picked point, and its distance.
fn scan_point(
    clouds: &[&ScanPoints],
    view: &CameraView,
    ray: &Ray,
    surface_t: f32,
) -> Option<(PickedPoint, f32)> {
    let (k, hit) = cloud_hit(clouds, view, ray, surface_t)?;
    let cloud = clouds[k];
    let name = cloud.file.file_name().map_or_else(
        || cloud.file.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let point = PickedPoint {
        crs: hit.crs,
        normal: (-ray.dir.normalize_or_zero()).as_dvec3().to_array(),
        source: PointSource::ScanPoint {
            cloud: name,
            index: hit.index as u64,
        },
        uncertainty_m: 0.0,
    };
    Some((point, hit.hit.t))
}

/// The survey points a pick may snap to: their records, their positions in the local frame
/// (same order) and the survey's stated accuracy.
#[derive(Clone, Copy, Debug)]
pub struct SnapTargets<'a> {
    pub points: &'a [SurveyPoint],
    pub local: &'a [Vec3],
    pub accuracy_mm: f64,
}

/// What a pick designates: the point, and the surface hit under the cursor (absent when
/// the point is a survey point floating in front of the sky).
#[derive(Clone, Debug)]
pub struct Pick {
    pub point: PickedPoint,
    pub hit: Option<Hit>,
}

/// The point a click at `pixel` designates; `None` into the sky. `snap` is `None` with
/// snapping off.
pub fn pick_at(
    bvh: &Bvh,
    clouds: &[&ScanPoints],
    georef: &Georef,
    view: &CameraView,
    pixel: Vec2,
    snap: Option<SnapTargets>,
) -> Option<Pick> {
    let ray = view.ray(pixel);
    let hit = bvh.cast(&ray, 0.0, f32::INFINITY);
    let surface = hit.as_ref().map(|h| PickedPoint::from_hit(georef, h));
    let surface_t = hit.as_ref().map_or(f32::INFINITY, |h| h.t);
    let scan = scan_point(clouds, view, &ray, surface_t);
    let Some(snap) = snap else {
        return match scan {
            Some((point, _)) => Some(Pick { point, hit: None }),
            None => surface.map(|point| Pick { point, hit }),
        };
    };
    // What the cursor sees first: a survey point behind it is hidden.
    let hit_t = scan.as_ref().map_or(surface_t, |(_, t)| surface_t.min(*t));
    let on_screen = |p: Vec3| view.project(p).map(|s| s.distance(pixel));
    // A survey point in reach and not hidden behind the surface hit (10 cm of slack: a
    // survey point lies on the surface, give or take the survey's noise).
    let survey = snap
        .local
        .iter()
        .enumerate()
        .filter(|(_, p)| (**p - ray.origin).dot(ray.dir) <= hit_t + 0.1)
        .filter_map(|(i, p)| on_screen(*p).filter(|d| *d <= SNAP_PIXELS).map(|d| (i, d)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    if let Some((i, _)) = survey {
        let sp = &snap.points[i];
        let normal = hit.as_ref().map_or((-ray.dir).as_dvec3().to_array(), |h| {
            h.normal.as_dvec3().to_array()
        });
        return Some(Pick {
            point: PickedPoint {
                crs: sp.position,
                normal,
                source: PointSource::SurveyPoint { id: sp.id.clone() },
                uncertainty_m: snap.accuracy_mm / 1000.0,
            },
            hit,
        });
    }
    if let Some((point, _)) = scan {
        return Some(Pick { point, hit: None });
    }
    let surface = surface?;
    let ring = (0..8).map(|k| {
        let a = k as f32 * std::f32::consts::FRAC_PI_4;
        Vec2::new(a.cos(), a.sin()) * SNAP_PIXELS * 0.7
    });
    let corner = std::iter::once(Vec2::ZERO)
        .chain(ring)
        .filter_map(|o| bvh.cast(&view.ray(pixel + o), 0.0, f32::INFINITY))
        .flat_map(|h| h.corners)
        .filter_map(|c| on_screen(c).filter(|d| *d <= SNAP_PIXELS).map(|d| (c, d)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let point = match corner {
        Some((c, _)) => PickedPoint {
            crs: georef.to_crs(c),
            source: PointSource::Vertex,
            ..surface
        },
        None => surface,
    };
    Some(Pick { point, hit })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Mesh;
    use crate::georef::Enh;
    use glam::{DVec3, Mat4};

    fn georef() -> Georef {
        Georef {
            crs: "GGRS87".into(),
            origin: Enh::new(502_000.0, 3_929_000.0, 2.0),
        }
    }

    /// A 100 m square wall at z = −10 (local), cut in two triangles.
    fn wall() -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(-50.0, -50.0, -10.0),
                Vec3::new(50.0, -50.0, -10.0),
                Vec3::new(50.0, 50.0, -10.0),
                Vec3::new(-50.0, 50.0, -10.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        }
    }

    /// A cloud of `points` (local, in the frame of [`georef`]) as a scene would give it.
    fn scan(points: &[Vec3]) -> ScanPoints {
        let g = georef();
        let cloud = crate::io::cloud::Cloud {
            points: points.iter().map(|p| g.to_crs(*p).to_dvec3()).collect(),
            ..Default::default()
        };
        ScanPoints::prepare(
            cloud,
            "scan.laz".into(),
            crate::io::model::Coordinates::Crs,
            &g,
            Mat4::IDENTITY,
        )
    }

    #[test]
    fn a_scan_point_in_front_of_the_surface_is_picked_and_one_behind_it_is_not() {
        let bvh = Bvh::build(&[&wall()]);
        let v = view(Vec3::ZERO);
        let centre = Vec2::new(640.0, 360.0);
        // A point 2 px off the cursor's ray 5 m away, in front of the wall at 10 m; another
        // behind the wall.
        let pixel = 2.0 * 2.0 * (v.fov_y / 2.0).tan() / 720.0;
        let front = Vec3::new(5.0 * pixel, 0.0, -5.0);
        let clouds = scan(&[front, Vec3::new(0.0, 0.0, -12.0)]);
        let p = pick_at(&bvh, &[&clouds], &georef(), &v, centre, None).unwrap();
        assert_eq!(
            p.point.source,
            PointSource::ScanPoint {
                cloud: "scan.laz".into(),
                index: 0
            }
        );
        assert_eq!(
            p.point.crs,
            clouds.crs[clouds.index.order.iter().position(|&i| i == 0).unwrap()]
        );
        assert!(p.hit.is_none());
        // Six pixels off, the point is out of reach: the wall behind it is picked.
        let off = pick_at(
            &bvh,
            &[&clouds],
            &georef(),
            &v,
            centre + Vec2::new(8.0, 0.0),
            None,
        );
        assert_eq!(off.unwrap().point.source, PointSource::Surface);
        // A scan behind the wall is hidden by it.
        let hidden = scan(&[Vec3::new(0.0, 0.0, -12.0)]);
        let p = pick_at(&bvh, &[&hidden], &georef(), &v, centre, None).unwrap();
        assert_eq!(p.point.source, PointSource::Surface);
        // With snapping on, a survey point at the cursor, in front, still wins over the scan.
        let surveyed = Enh::new(502_000.0, 3_929_004.0, 2.0);
        let locals = [georef().to_local(surveyed)];
        let survey = [SurveyPoint {
            id: "S1".into(),
            position: surveyed,
            code: String::new(),
        }];
        let snap = SnapTargets {
            points: &survey,
            local: &locals,
            accuracy_mm: 3.0,
        };
        let p = pick_at(&bvh, &[&clouds], &georef(), &v, centre, Some(snap)).unwrap();
        assert_eq!(p.point.source, PointSource::SurveyPoint { id: "S1".into() });
    }

    fn view(eye: Vec3) -> CameraView {
        CameraView {
            camera: Mat4::from_translation(eye),
            fov_y: 60f32.to_radians(),
            viewport: Vec2::new(1280.0, 720.0),
        }
    }

    #[test]
    fn the_ray_through_a_known_pixel_hits_the_analytic_point() {
        let bvh = Bvh::build(&[&wall()]);
        let v = view(Vec3::new(1.0, 1.5, 0.0));
        // Pixel (960, 180): ndc (0.5, 0.5).
        let p = pick_at(&bvh, &[], &georef(), &v, Vec2::new(960.0, 180.0), None).unwrap();
        let half_h = (v.fov_y / 2.0).tan() as f64;
        let want_local = DVec3::new(
            1.0 + 10.0 * 0.5 * half_h * 1280.0 / 720.0,
            1.5 + 10.0 * 0.5 * half_h,
            -10.0,
        );
        let got = p.point.local(&georef());
        assert!((got - want_local).length() < 1e-4, "{got} vs {want_local}");
        assert!((p.point.uncertainty_m - 0.5 * (100f64 * 100.0 * 2.0).sqrt()).abs() < 1e-4);
        assert_eq!(p.point.source, PointSource::Surface);
    }

    #[test]
    fn the_sky_designates_nothing() {
        let bvh = Bvh::build(&[&wall()]);
        let mut v = view(Vec3::ZERO);
        // Looking away from the wall.
        v.camera = Mat4::from_rotation_y(std::f32::consts::PI);
        assert!(pick_at(&bvh, &[], &georef(), &v, Vec2::new(640.0, 360.0), None).is_none());
    }

    #[test]
    fn a_survey_point_near_the_cursor_wins_with_its_surveyed_coordinates() {
        let bvh = Bvh::build(&[&wall()]);
        let g = georef();
        let v = view(Vec3::ZERO);
        let centre = Vec2::new(640.0, 360.0);
        // A survey point on the wall, 5 px right of the centre pixel.
        let local = v.ray(centre + Vec2::new(5.0, 0.0)).at(10.0);
        let surveyed = Enh::new(502_000.123_4, 3_929_010.000_1, 2.005);
        let points = vec![SurveyPoint {
            id: "P7".into(),
            position: surveyed,
            code: "wall".into(),
        }];
        let locals = [local];
        let snap = SnapTargets {
            points: &points,
            local: &locals,
            accuracy_mm: 3.0,
        };
        let p = pick_at(&bvh, &[], &g, &v, centre, Some(snap)).unwrap();
        assert_eq!(p.point.source, PointSource::SurveyPoint { id: "P7".into() });
        assert_eq!(p.point.crs, surveyed);
        assert_eq!(p.point.uncertainty_m, 0.003);
        // Out of reach (30 px away), the pick falls back to the surface or a vertex.
        let far = pick_at(&bvh, &[], &g, &v, centre - Vec2::new(30.0, 0.0), Some(snap)).unwrap();
        assert!(!matches!(far.point.source, PointSource::SurveyPoint { .. }));
        // Hidden behind the wall: a survey point 5 m further is not taken.
        let behind = [v.ray(centre + Vec2::new(5.0, 0.0)).at(15.0)];
        let hidden = SnapTargets {
            local: &behind,
            ..snap
        };
        let p = pick_at(&bvh, &[], &g, &v, centre, Some(hidden)).unwrap();
        assert_eq!(p.point.source, PointSource::Surface);
    }

    #[test]
    fn a_pick_near_a_vertex_takes_the_vertex() {
        let bvh = Bvh::build(&[&wall()]);
        let g = georef();
        // The wall's corner (50, 50, −10) seen 4 px off the pixel clicked.
        let v = view(Vec3::new(50.0, 50.0, 0.0));
        let corner_px = v.project(Vec3::new(50.0, 50.0, -10.0)).unwrap();
        let click = corner_px + Vec2::new(-3.0, 3.0);
        let snap = SnapTargets {
            points: &[],
            local: &[],
            accuracy_mm: 3.0,
        };
        let p = pick_at(&bvh, &[], &g, &v, click, Some(snap)).unwrap();
        assert_eq!(p.point.source, PointSource::Vertex);
        let want = g.to_crs(Vec3::new(50.0, 50.0, -10.0));
        assert!((p.point.crs.to_dvec3() - want.to_dvec3()).length() < 1e-6);
        // Without snapping the same click stays on the surface.
        let p = pick_at(&bvh, &[], &g, &v, click, None).unwrap();
        assert_eq!(p.point.source, PointSource::Surface);
    }
}
