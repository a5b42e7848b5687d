//! The camera model shared by picking, labels and the app: the ray through a pixel and the
//! pixel of a point, for a perspective camera in Bevy's convention (looking down −Z, +Y up).
//!
//! Pixels are measured from the top-left corner of the viewport, as windows report them.

use crate::geometry::bvh::Ray;
use glam::{Mat4, Vec2, Vec3};

/// A perspective camera as picking sees it: its camera-to-world transform, vertical field
/// of view (radians) and viewport size (pixels).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    pub camera: Mat4,
    pub fov_y: f32,
    pub viewport: Vec2,
}

impl CameraView {
    /// The ray through `pixel`; see [`pixel_ray`].
    pub fn ray(&self, pixel: Vec2) -> Ray {
        pixel_ray(&self.camera, self.fov_y, self.viewport, pixel)
    }

    /// The pixel of a local point; see [`project`].
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        project(&self.camera, self.fov_y, self.viewport, p)
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
