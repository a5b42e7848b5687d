//! The picking backend: bevy_picking's pointer events, fed by Cupola's own BVH.
//!
//! Every frame, for each pointer over a window, [`bvh_backend`] casts the ray through the
//! pointer's pixel against the scene's [`CollisionWorld`] and reports the surface hit as
//! `PointerHits`. bevy_picking then turns hits into `Pointer<Over>`, `Pointer<Click>`,
//! `Pointer<Drag>` … events that features observe (the measure tool, hotspot markers next);
//! bevy_egui reports its windows as hits of a higher order, so the UI blocks the model
//! under it. The rays use the core camera model ([`cupola_core::visit::camera`]), so they
//! match the picks the measure tool reads exactly.
//!
//! [`DragDistance`] keeps how far the pointer has moved with a button down since its last
//! press (from bevy_picking's `Pointer<Drag>`): a `Pointer<Click>` after a drag of more than
//! [`CLICK_SLOP_PX`] is a drag, not a click.
//!
//! The navigated camera and any camera marked [`PickFrom`] (the left view of a comparison)
//! pick, each over the part of the window it draws ([`view_area`]).
//!
//! A point cloud's point within [`cupola_core::visit::CLOUD_PICK_PIXELS`] of the pointer and
//! in front of the surface is the hit: the cloud's entity is what the pointer is over.
//!
//! Limits: one BVH for the whole scene.

use crate::navigation::NavCamera;
use crate::scene::CollisionWorld;
use bevy::camera::NormalizedRenderTarget;
use bevy::ecs::entity::ContainsEntity;
use bevy::picking::PickingSystems;
use bevy::picking::backend::{HitData, PointerHits};
use bevy::picking::events::{Drag, Pointer, Press};
use bevy::picking::pointer::{PointerId, PointerLocation};
use bevy::prelude::*;
use cupola_core::visit::CameraView;

/// How far, in pixels, a pointer may move between press and release for a click.
pub const CLICK_SLOP_PX: f32 = 4.0;

pub struct BvhPickingPlugin;

impl Plugin for BvhPickingPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<DragDistance>()
            // Only where bevy_picking runs (headless tests of other features leave it out).
            .add_systems(
                PreUpdate,
                bvh_backend
                    .in_set(PickingSystems::Backend)
                    .run_if(resource_exists::<Messages<PointerHits>>),
            )
            .add_observer(track_press)
            .add_observer(track_drag);
    }
}

/// How far each pointer has been dragged since its last press, pixels.
#[derive(Resource, Clone, Debug, Default)]
pub struct DragDistance(pub Vec<(PointerId, f32)>);

impl DragDistance {
    /// Whether the pointer's last press-and-release was a click rather than a drag.
    pub fn is_click(&self, pointer: PointerId) -> bool {
        self.0
            .iter()
            .find(|(p, _)| *p == pointer)
            .is_none_or(|(_, d)| *d <= CLICK_SLOP_PX)
    }

    fn set(&mut self, pointer: PointerId, d: f32) {
        match self.0.iter_mut().find(|(p, _)| *p == pointer) {
            Some(slot) => slot.1 = d,
            None => self.0.push((pointer, d)),
        }
    }
}

fn track_press(press: On<Pointer<Press>>, mut drags: ResMut<DragDistance>) {
    if press.entity == press.original_event_target() {
        drags.set(press.pointer_id, 0.0);
    }
}

fn track_drag(drag: On<Pointer<Drag>>, mut drags: ResMut<DragDistance>) {
    if drag.entity == drag.original_event_target() {
        let d = drag.distance.length();
        let longest = drags
            .0
            .iter()
            .find(|(p, _)| *p == drag.pointer_id)
            .map_or(d, |(_, old)| old.max(d));
        drags.set(drag.pointer_id, longest);
    }
}

/// Vertical field of view of a camera's projection (Bevy's default when not perspective).
pub fn fov_y(projection: Option<&Projection>) -> f32 {
    match projection {
        Some(Projection::Perspective(p)) => p.fov,
        _ => std::f32::consts::FRAC_PI_4,
    }
}

/// The core camera model of a navigation camera (camera-to-world `camera`) filling a
/// viewport of `size` pixels.
pub fn camera_view(camera: Mat4, projection: Option<&Projection>, size: Vec2) -> CameraView {
    CameraView {
        camera,
        fov_y: fov_y(projection),
        viewport: size,
    }
}

/// A camera other than the navigated one that picks too, over its viewport.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct PickFrom;

/// Where a camera draws in its window and the frame its rays span, in logical pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewArea {
    /// The pixels it draws: its viewport, or the whole window.
    pub drawn: Rect,
    /// The frame its projection spans: for a camera that draws a part of a larger frame
    /// (`sub_camera_view`, a swipe's half of the 3D view) that frame, else what it draws.
    pub frame: Rect,
}

impl ViewArea {
    /// The pixel and frame size a camera ray is cast through for window position `at`, if
    /// the camera draws there.
    pub fn pixel(&self, at: Vec2) -> Option<(Vec2, Vec2)> {
        let d = self.drawn;
        (at.x >= d.min.x && at.x <= d.max.x && at.y >= d.min.y && at.y <= d.max.y)
            .then(|| (at - self.frame.min, self.frame.size()))
    }
}

/// The part of `window` a camera draws and the frame of its rays (a camera with no `Camera`,
/// as in headless tests, fills its window).
pub fn view_area(camera: Option<&Camera>, window: &Window) -> ViewArea {
    let whole = Rect::new(0.0, 0.0, window.width(), window.height());
    let Some(viewport) = camera.and_then(|c| c.viewport.as_ref()) else {
        return ViewArea {
            drawn: whole,
            frame: whole,
        };
    };
    let scale = window.scale_factor();
    let min = viewport.physical_position.as_vec2() / scale;
    let drawn = Rect::from_corners(min, min + viewport.physical_size.as_vec2() / scale);
    let frame = camera
        .and_then(|c| c.sub_camera_view.as_ref())
        .map_or(drawn, |sub| {
            let min = (viewport.physical_position.as_vec2() - sub.offset) / scale;
            Rect::from_corners(min, min + sub.full_size.as_vec2() / scale)
        });
    ViewArea { drawn, frame }
}

/// The cameras that pick: the navigated one and those marked [`PickFrom`].
pub type Picking = Or<(With<NavCamera>, With<PickFrom>)>;

/// What the backend reads of a camera. The navigation camera has no parent: its
/// `Transform` is where it is this frame.
type PickingCamera = (
    Entity,
    Option<&'static Camera>,
    &'static Transform,
    Option<&'static Projection>,
);

/// Each pointer that is over a window: its id, its position there and the window.
pub fn pointers_on_windows<'a>(
    pointers: &'a Query<(&PointerId, &PointerLocation)>,
    windows: &'a Query<&Window>,
) -> impl Iterator<Item = (PointerId, Vec2, &'a Window)> {
    pointers.iter().filter_map(|(pointer, location)| {
        let location = location.location.as_ref()?;
        let NormalizedRenderTarget::Window(window_ref) = &location.target else {
            return None;
        };
        let window = windows.get(window_ref.entity()).ok()?;
        Some((*pointer, location.position, window))
    })
}

/// Reports, for every pointer over a window, the surface its ray meets first.
pub fn bvh_backend(
    pointers: Query<(&PointerId, &PointerLocation)>,
    cameras: Query<PickingCamera, Picking>,
    windows: Query<&Window>,
    world: Option<Res<CollisionWorld>>,
    mut hits: MessageWriter<PointerHits>,
) {
    let Some(world) = world else { return };
    for (pointer, position, window) in pointers_on_windows(&pointers, &windows) {
        for (entity, camera, transform, projection) in &cameras {
            if camera.is_some_and(|c| !c.is_active) {
                continue;
            }
            let Some((pixel, size)) = view_area(camera, window).pixel(position) else {
                continue;
            };
            let view = camera_view(transform.to_matrix(), projection, size);
            let ray = view.ray(pixel);
            let surface = world
                .bvh
                .cast(&ray, 0.0, f32::INFINITY)
                .and_then(|hit| Some((world.entity(&hit)?, hit.t, hit.normal)));
            // A cloud's point under the cursor, in front of the surface: the cloud is hit.
            let reach = surface.map_or(f32::INFINITY, |s| s.1);
            let point = cupola_core::visit::cloud_hit(&world.scans(), &view, &ray, reach)
                .map(|(k, h)| (world.clouds[k].0, h.hit.t, -ray.dir));
            let Some((what, t, normal)) = point.or(surface) else {
                continue;
            };
            let data = HitData::new(entity, t, Some(ray.at(t)), Some(normal));
            hits.write(PointerHits::new(
                pointer,
                vec![(what, data)],
                camera.map_or(0, |c| c.order) as f32,
            ));
        }
    }
}
