//! Walking on the monument: a person of eye height 1.7 m who falls under gravity, climbs
//! steps up to 0.3 m, and cannot pass through walls.
//!
//! The walker is a vertical capsule of radius [`WalkParams::radius`] standing on its feet.
//! Each step is resolved against the scene's [`Bvh`] in three parts:
//! 1. horizontal motion is swept in sub-steps no longer than half the radius, with probe rays
//!    at knee (just above the step height), waist and eye level; a blocked move slides along
//!    the wall it hit;
//! 2. the capsule is pushed out of any surface closer than its radius (corners, thin posts);
//! 3. a ray cast down from step height finds the ground: a rise up to the step height is
//!    climbed at once, a drop is fallen with gravity.
//!
//! Pure functions over plain data: the navigation plugin calls [`step`] once per frame.

use crate::geometry::bvh::{Bvh, Ray};
use glam::Vec3;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkParams {
    /// Eye height above the feet, in metres.
    pub eye_height: f32,
    /// Radius of the walker's body.
    pub radius: f32,
    /// Highest step climbed without jumping.
    pub step_height: f32,
    /// Gravitational acceleration, m/s².
    pub gravity: f32,
}

impl Default for WalkParams {
    fn default() -> Self {
        WalkParams {
            eye_height: 1.7,
            radius: 0.3,
            step_height: 0.3,
            gravity: 9.81,
        }
    }
}

/// The walker's state between frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walker {
    pub feet: Vec3,
    /// Vertical speed, m/s (negative while falling).
    pub vertical_speed: f32,
    /// Whether the feet rested on ground after the last step.
    pub grounded: bool,
}

impl Walker {
    pub fn at_eye(eye: Vec3, params: &WalkParams) -> Walker {
        Walker {
            feet: eye - Vec3::Y * params.eye_height,
            vertical_speed: 0.0,
            grounded: false,
        }
    }

    pub fn eye(&self, params: &WalkParams) -> Vec3 {
        self.feet + Vec3::Y * params.eye_height
    }
}

/// Advances the walker by `dt` seconds wanting to move `wish` (a horizontal displacement
/// for this step, metres); returns the new state.
pub fn step(world: &Bvh, params: &WalkParams, walker: Walker, wish: Vec3, dt: f32) -> Walker {
    let mut w = walker;
    let wish = Vec3::new(wish.x, 0.0, wish.z);
    let len = wish.length();
    if len > 0.0 {
        let parts = (len / (params.radius * 0.5)).ceil().max(1.0) as usize;
        let part = wish / parts as f32;
        for _ in 0..parts {
            let moved = slide(world, params, w.feet, part);
            w.feet += moved;
            w.feet = push_out(world, params, w.feet);
            // Climb or fall after every sub-step so stairs are followed, not tunnelled.
            if let Some(ground) = ground_below(world, params, w.feet)
                && ground > w.feet.y
            {
                w.feet.y = ground;
            }
        }
    }
    w.feet = push_out(world, params, w.feet);
    fall(world, params, w, dt)
}

/// How far the walker gets from `feet` towards `delta`: up to a wall, then sliding along it.
fn slide(world: &Bvh, params: &WalkParams, feet: Vec3, delta: Vec3) -> Vec3 {
    let mut moved = Vec3::ZERO;
    let mut delta = delta;
    for _ in 0..3 {
        let len = delta.length();
        if len < 1e-7 {
            break;
        }
        let dir = delta / len;
        let Some((t, normal)) =
            blocking_wall(world, params, feet + moved, dir, len + params.radius)
        else {
            return moved + delta;
        };
        // Walk up to the body's radius from the wall, then keep only the motion along it.
        let allowed = (t - params.radius).clamp(0.0, len);
        moved += dir * allowed;
        delta -= dir * allowed;
        let n = Vec3::new(normal.x, 0.0, normal.z).normalize_or_zero();
        if n == Vec3::ZERO {
            break;
        }
        delta -= n * delta.dot(n).min(0.0);
    }
    moved
}

/// Heights above the feet at which the body probes for walls.
fn probe_heights(params: &WalkParams) -> [f32; 3] {
    [
        params.step_height + 0.05,
        (params.step_height + params.eye_height) * 0.5,
        params.eye_height,
    ]
}

/// Distance and normal of the nearest wall within `reach` along `dir`, if any.
fn blocking_wall(
    world: &Bvh,
    params: &WalkParams,
    feet: Vec3,
    dir: Vec3,
    reach: f32,
) -> Option<(f32, Vec3)> {
    let side = Vec3::new(-dir.z, 0.0, dir.x) * (params.radius * 0.7);
    let mut best: Option<(f32, Vec3)> = None;
    for h in probe_heights(params) {
        for offset in [Vec3::ZERO, side, -side] {
            let ray = Ray::new(feet + Vec3::Y * h + offset, dir);
            if let Some(hit) = world.cast(&ray, 0.0, reach)
                && hit.normal.y.abs() < 0.7
                && best.is_none_or(|(t, _)| hit.t < t)
            {
                best = Some((hit.t, hit.normal));
            }
        }
    }
    best
}

/// Moves the feet out of any wall nearer than the body's radius.
fn push_out(world: &Bvh, params: &WalkParams, feet: Vec3) -> Vec3 {
    let mut feet = feet;
    for h in probe_heights(params) {
        for k in 0..8 {
            let a = k as f32 * std::f32::consts::FRAC_PI_4;
            let dir = Vec3::new(a.cos(), 0.0, a.sin());
            let ray = Ray::new(feet + Vec3::Y * h, dir);
            if let Some(hit) = world.cast(&ray, 0.0, params.radius)
                && hit.normal.y.abs() < 0.7
            {
                feet -= dir * (params.radius - hit.t);
            }
        }
    }
    feet
}

/// Height of the ground under the feet, searched from step height above them downwards.
fn ground_below(world: &Bvh, params: &WalkParams, feet: Vec3) -> Option<f32> {
    let top = params.step_height + 0.02;
    let ray = Ray::new(feet + Vec3::Y * top, Vec3::NEG_Y);
    world
        .cast(&ray, 0.0, f32::INFINITY)
        .map(|h| feet.y + top - h.t)
}

/// Gravity: falls towards the ground, landing on it.
fn fall(world: &Bvh, params: &WalkParams, walker: Walker, dt: f32) -> Walker {
    let mut w = walker;
    let ground = ground_below(world, params, w.feet);
    match ground {
        Some(g) if g >= w.feet.y - 1e-4 => {
            w.feet.y = g;
            w.vertical_speed = 0.0;
            w.grounded = true;
        }
        _ => {
            w.vertical_speed -= params.gravity * dt;
            let next = w.feet.y + w.vertical_speed * dt;
            match ground {
                Some(g) if next <= g => {
                    w.feet.y = g;
                    w.vertical_speed = 0.0;
                    w.grounded = true;
                }
                _ => {
                    w.feet.y = next;
                    w.grounded = false;
                }
            }
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Mesh;

    fn quad(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Mesh {
        Mesh {
            positions: vec![a, b, c, d],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        }
    }

    /// A floor at y = 0, a wall at x = 3, and a 0.25 m step / 0.5 m ledge along z.
    fn room() -> Bvh {
        let floor = quad(
            Vec3::new(-10.0, 0.0, -10.0),
            Vec3::new(10.0, 0.0, -10.0),
            Vec3::new(10.0, 0.0, 10.0),
            Vec3::new(-10.0, 0.0, 10.0),
        );
        let wall = quad(
            Vec3::new(3.0, 0.0, -10.0),
            Vec3::new(3.0, 5.0, -10.0),
            Vec3::new(3.0, 5.0, 10.0),
            Vec3::new(3.0, 0.0, 10.0),
        );
        Bvh::build(&[&floor, &wall])
    }

    #[test]
    fn walking_into_a_wall_stops_at_the_wall() {
        let world = room();
        let p = WalkParams::default();
        let mut w = Walker::at_eye(Vec3::new(0.0, 1.7, 0.0), &p);
        for _ in 0..200 {
            w = step(&world, &p, w, Vec3::new(0.1, 0.0, 0.0), 1.0 / 60.0);
        }
        assert!(
            w.feet.x <= 3.0 - p.radius + 1e-3,
            "walked into the wall: {:?}",
            w.feet
        );
        assert!(w.feet.x > 2.69, "stopped short of the wall: {:?}", w.feet);
        assert!((w.eye(&p).y - 1.7).abs() < 1e-4);
    }

    #[test]
    fn sliding_along_a_wall_keeps_the_parallel_motion() {
        let world = room();
        let p = WalkParams::default();
        let mut w = Walker::at_eye(Vec3::new(2.6, 1.7, 0.0), &p);
        for _ in 0..10 {
            w = step(&world, &p, w, Vec3::new(0.1, 0.0, 0.1), 1.0 / 60.0);
        }
        assert!(w.feet.z > 0.9, "{:?}", w.feet);
        assert!(w.feet.x <= 3.0 - p.radius + 1e-3, "{:?}", w.feet);
    }
}
