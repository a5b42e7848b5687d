//! Walking on the monument: a person of eye height 1.7 m who falls under gravity, climbs
//! steps up to 0.3 m, and cannot pass through walls — of surfaces or of scanned points.
//!
//! The walker is a vertical capsule of radius [`WalkParams::radius`] standing on its feet.
//! What it meets is a [`Solid`]: the scene's [`Bvh`], or [`Solids`], its surfaces and its
//! point clouds, each cloud taken as a surface a little thicker than its points' spacing
//! ([`CloudSolid`]: a probe meets the first point within that reach of its ray, and the
//! wall's normal there is the plane of the points about it). Each step is resolved in three
//! parts:
//! 1. horizontal motion is swept in sub-steps no longer than half the radius, with probe rays
//!    at knee (just above the step height), waist and eye level; a blocked move slides along
//!    the wall it hit;
//! 2. the capsule is pushed out of any surface closer than its radius (corners, thin posts);
//! 3. a ray cast down from step height finds the ground: a rise up to the step height is
//!    climbed at once, a drop is fallen with gravity. Where nothing at all lies under the
//!    feet — past a model's edge, over a hole in a scan — the walker does not step.
//!
//! Pure functions over plain data: the navigation plugin calls [`step`] once per frame.
//!
//! Limits: a cloud's reach is one for the whole cloud, from its median spacing, so a much
//! sparser part of a scan (far from its stations) can be walked through; a gap narrower than
//! the walker (a doorway half scanned) is not told from a wall.

use crate::geometry::bvh::{Bvh, Ray};
use crate::geometry::eigen::scatter;
use crate::geometry::point_index::PointIndex;
use glam::{DVec3, Vec3};

/// What the walker bumps into and stands on.
pub trait Solid {
    /// The nearest contact along `ray` (a unit direction) within `t_max`: its distance and the
    /// surface's unit normal there.
    fn contact(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3)>;
}

impl Solid for Bvh {
    fn contact(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3)> {
        self.cast(ray, 0.0, t_max).map(|h| (h.t, h.normal))
    }
}

/// A point cloud taken as a surface: a ray meets the first point within [`Self::reach`] of
/// it, and the normal there is that of the least-squares plane of the points about it.
#[derive(Clone, Copy, Debug)]
pub struct CloudSolid<'a> {
    pub points: &'a PointIndex,
    /// How near a ray must pass a point to meet it, metres.
    pub reach: f32,
}

/// A cloud's reach in spacings: three keep a floor's gaps from letting a probe through even
/// where its points fall unevenly.
const REACH_SPACINGS: f32 = 3.0;

impl<'a> CloudSolid<'a> {
    /// The cloud `points` whose typical spacing is `spacing_m` ([`PointIndex::spacing`]):
    /// reach three spacings, 1–25 cm.
    pub fn new(points: &'a PointIndex, spacing_m: f32) -> CloudSolid<'a> {
        let reach = (spacing_m * REACH_SPACINGS).clamp(0.01, 0.25);
        CloudSolid {
            points,
            reach: if reach.is_finite() { reach } else { 0.25 },
        }
    }

    /// The normal of the points within twice the reach of `at`, facing against `dir`; `dir`
    /// reversed where they lie on no plane (fewer than three, or along a line).
    fn normal(&self, at: Vec3, dir: Vec3) -> Vec3 {
        let mut near = Vec::new();
        self.points.within(at, self.reach * 2.0, &mut near);
        let sample: Vec<(DVec3, f64)> = near
            .iter()
            .map(|&s| (self.points.points[s].as_dvec3(), 1.0))
            .collect();
        let n = match scatter(&sample) {
            Some((_, values, axes)) if sample.len() >= 3 && values[1] > values[0] * 4.0 => {
                axes[0].as_vec3().normalize_or_zero()
            }
            _ => Vec3::ZERO,
        };
        if n == Vec3::ZERO {
            -dir
        } else if n.dot(dir) > 0.0 {
            -n
        } else {
            n
        }
    }
}

impl Solid for CloudSolid<'_> {
    fn contact(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3)> {
        let (slot, t) = self.points.first_along(ray, self.reach, t_max)?;
        Some((t, self.normal(self.points.points[slot], ray.dir)))
    }
}

/// A scene's surfaces and its clouds: the nearest contact of any.
#[derive(Clone, Debug, Default)]
pub struct Solids<'a> {
    pub surfaces: Option<&'a Bvh>,
    pub clouds: Vec<CloudSolid<'a>>,
}

impl Solid for Solids<'_> {
    fn contact(&self, ray: &Ray, t_max: f32) -> Option<(f32, Vec3)> {
        let mut best = self.surfaces.and_then(|b| b.contact(ray, t_max));
        for cloud in &self.clouds {
            let within = best.map_or(t_max, |b| b.0);
            if let Some(c) = cloud.contact(ray, within)
                && best.is_none_or(|b| c.0 < b.0)
            {
                best = Some(c);
            }
        }
        best
    }
}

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
pub fn step(
    world: &impl Solid,
    params: &WalkParams,
    walker: Walker,
    wish: Vec3,
    dt: f32,
) -> Walker {
    let mut w = walker;
    let wish = Vec3::new(wish.x, 0.0, wish.z);
    let len = wish.length();
    if len > 0.0 {
        let parts = (len / (params.radius * 0.5)).ceil().max(1.0) as usize;
        let part = wish / parts as f32;
        let mut had_ground = ground_below(world, params, w.feet).is_some();
        for _ in 0..parts {
            let before = w.feet;
            let moved = slide(world, params, w.feet, part);
            w.feet += moved;
            w.feet = push_out(world, params, w.feet);
            // Climb or fall after every sub-step so stairs are followed, not tunnelled.
            match ground_below(world, params, w.feet) {
                Some(ground) => {
                    w.feet.y = w.feet.y.max(ground);
                    had_ground = true;
                }
                // Nothing at all below: the model's edge, or a hole in a scan. Stay.
                None if had_ground => {
                    w.feet = before;
                    break;
                }
                None => {}
            }
        }
    }
    w.feet = push_out(world, params, w.feet);
    fall(world, params, w, dt)
}

/// How far the walker gets from `feet` towards `delta`: up to a wall, then sliding along it.
fn slide(world: &impl Solid, params: &WalkParams, feet: Vec3, delta: Vec3) -> Vec3 {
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
    world: &impl Solid,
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
            if let Some((t, normal)) = world.contact(&ray, reach)
                && normal.y.abs() < 0.7
                && best.is_none_or(|(b, _)| t < b)
            {
                best = Some((t, normal));
            }
        }
    }
    best
}

/// Moves the feet out of any wall nearer than the body's radius.
fn push_out(world: &impl Solid, params: &WalkParams, feet: Vec3) -> Vec3 {
    let mut feet = feet;
    for h in probe_heights(params) {
        for k in 0..8 {
            let a = k as f32 * std::f32::consts::FRAC_PI_4;
            let dir = Vec3::new(a.cos(), 0.0, a.sin());
            let ray = Ray::new(feet + Vec3::Y * h, dir);
            if let Some((t, normal)) = world.contact(&ray, params.radius)
                && normal.y.abs() < 0.7
            {
                feet -= dir * (params.radius - t);
            }
        }
    }
    feet
}

/// Height of the ground under the feet, searched from step height above them downwards.
fn ground_below(world: &impl Solid, params: &WalkParams, feet: Vec3) -> Option<f32> {
    let top = params.step_height + 0.02;
    let ray = Ray::new(feet + Vec3::Y * top, Vec3::NEG_Y);
    world
        .contact(&ray, f32::INFINITY)
        .map(|(t, _)| feet.y + top - t)
}

/// Gravity: falls towards the ground, landing on it.
fn fall(world: &impl Solid, params: &WalkParams, walker: Walker, dt: f32) -> Walker {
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

    /// A room scanned every 2 cm, each point off its place by up to 5 mm across and 2 mm
    /// up: a floor over x, z ∈ [-4, 4] with a hole of 1 m × 1 m at x, z ∈ [-1, 0] × [-3, -2],
    /// a wall at x = 3 (3 m high), and a platform 0.25 m high over x ∈ [-3.5, -2].
    fn scanned_room() -> PointIndex {
        let mut rng = crate::generate::Rng::new(0x5CA7);
        let mut jitter = |amount: f32| (rng.unit() as f32 - 0.5) * 2.0 * amount;
        let mut points = Vec::new();
        let n = 400;
        for i in 0..=n {
            for k in 0..=n {
                let (x, z) = (-4.0 + i as f32 * 0.02, -4.0 + k as f32 * 0.02);
                let in_hole = (-1.0..0.0).contains(&x) && (-3.0..-2.0).contains(&z);
                if in_hole || x > 3.0 {
                    continue;
                }
                let y = if (-3.5..=-2.0).contains(&x) {
                    0.25
                } else {
                    0.0
                };
                points.push(Vec3::new(
                    x + jitter(0.005),
                    y + jitter(0.002),
                    z + jitter(0.005),
                ));
            }
        }
        // The wall, and the platform's face.
        for (x, rows) in [(3.0, 150), (-2.0, 12)] {
            for j in 0..=rows {
                for k in 0..=n {
                    let (y, z) = (j as f32 * 0.02, -4.0 + k as f32 * 0.02);
                    points.push(Vec3::new(
                        x + jitter(0.002),
                        y + jitter(0.005),
                        z + jitter(0.005),
                    ));
                }
            }
        }
        PointIndex::build(&points)
    }

    fn walk(world: &impl Solid, from: Vec3, wish: Vec3, steps: usize) -> Walker {
        let p = WalkParams::default();
        let mut w = Walker::at_eye(from, &p);
        for _ in 0..steps {
            w = step(world, &p, w, wish, 1.0 / 60.0);
        }
        w
    }

    #[test]
    fn a_scanned_room_is_walked_as_its_surfaces_would_be() {
        let index = scanned_room();
        let spacing = index.spacing(4096).unwrap();
        assert!((0.012..0.022).contains(&spacing), "{spacing}");
        let cloud = CloudSolid::new(&index, spacing);
        let p = WalkParams::default();

        // Dropped from above, the walker lands on the floor and stands on it.
        let w = walk(&cloud, Vec3::new(0.0, 3.0, 0.0), Vec3::ZERO, 120);
        assert!(w.grounded && w.feet.y.abs() < 0.005, "{:?}", w.feet);

        // Walking east stops at the wall, the body's radius from it (less the cloud's reach).
        let w = walk(
            &cloud,
            Vec3::new(0.0, 1.7, 0.0),
            Vec3::new(0.1, 0.0, 0.0),
            200,
        );
        assert!(
            w.feet.x <= 3.0 - p.radius + 0.01 && w.feet.x > 3.0 - p.radius - cloud.reach - 0.01,
            "{:?}",
            w.feet
        );
        assert!(w.grounded && w.feet.y.abs() < 0.005, "{:?}", w.feet);

        // Sliding along it keeps the motion along it: the wall's normal is its points' plane.
        let w = walk(
            &cloud,
            Vec3::new(2.6, 1.7, 0.0),
            Vec3::new(0.1, 0.0, 0.1),
            10,
        );
        assert!(w.feet.z > 0.9, "{:?}", w.feet);
        assert!(w.feet.x <= 3.0 - p.radius + 0.01, "{:?}", w.feet);

        // West, up onto the platform.
        let w = walk(
            &cloud,
            Vec3::new(0.0, 1.7, 0.0),
            Vec3::new(-0.05, 0.0, 0.0),
            60,
        );
        assert!(
            w.feet.x < -2.2 && (w.feet.y - 0.25).abs() < 0.005,
            "{:?}",
            w.feet
        );

        // North towards the hole: the walker stops at its edge and does not fall in.
        let w = walk(
            &cloud,
            Vec3::new(-0.5, 1.7, 0.0),
            Vec3::new(0.0, 0.0, -0.05),
            80,
        );
        assert!(w.grounded && w.feet.y.abs() < 0.005, "{:?}", w.feet);
        assert!(
            w.feet.z > -2.0 - cloud.reach && w.feet.z < -1.8,
            "{:?}",
            w.feet
        );
    }

    #[test]
    fn surfaces_and_clouds_together_meet_whichever_is_nearer() {
        // A floor as a mesh, the wall as scanned points.
        let floor = quad(
            Vec3::new(-10.0, 0.0, -10.0),
            Vec3::new(10.0, 0.0, -10.0),
            Vec3::new(10.0, 0.0, 10.0),
            Vec3::new(-10.0, 0.0, 10.0),
        );
        let bvh = Bvh::build(&[&floor]);
        let wall: Vec<Vec3> = (0..=100)
            .flat_map(|j| {
                (0..=300).map(move |k| Vec3::new(2.0, j as f32 * 0.03, -4.5 + k as f32 * 0.03))
            })
            .collect();
        let index = PointIndex::build(&wall);
        let world = Solids {
            surfaces: Some(&bvh),
            clouds: vec![CloudSolid::new(&index, index.spacing(1000).unwrap())],
        };
        let p = WalkParams::default();
        let w = walk(
            &world,
            Vec3::new(0.0, 1.7, 0.0),
            Vec3::new(0.1, 0.0, 0.0),
            200,
        );
        assert!(
            w.feet.x < 2.0 - p.radius + 0.01 && w.feet.x > 1.5,
            "{:?}",
            w.feet
        );
        assert!(w.grounded && w.feet.y.abs() < 1e-4, "{:?}", w.feet);
        let down = Ray::new(Vec3::new(1.99, 1.0, 0.0), Vec3::NEG_Y);
        // Beside the wall's foot the nearer contact going down is the wall's points.
        let (t, n) = world.contact(&down, 10.0).unwrap();
        assert!(t < 0.1 && n.x.abs() > 0.9, "{t} {n}");
        // Without the cloud, the floor.
        let (t, n) = bvh.contact(&down, 10.0).unwrap();
        assert!((t - 1.0).abs() < 1e-5 && n.y > 0.99, "{t} {n}");
    }

    #[test]
    fn the_walker_does_not_step_off_a_model_s_edge_into_nothing() {
        let world = room();
        // The floor ends at x = -10.
        let w = walk(
            &world,
            Vec3::new(-9.5, 1.7, 0.0),
            Vec3::new(-0.1, 0.0, 0.0),
            60,
        );
        assert!(
            w.grounded && w.feet.y == 0.0 && w.feet.x >= -10.0,
            "{:?}",
            w.feet
        );
    }
}
