//! Navigation: orbit around a point, walk as a visitor, or fly freely.
//!
//! - **Orbit** inspects around a target: drag to turn, right- or middle-drag to pan, wheel to
//!   zoom.
//! - **Walk** is a visitor of eye height 1.7 m under gravity, who climbs steps up to 0.3 m
//!   and cannot pass through walls ([`cupola_core::visit::step`] over the scene's [`CollisionWorld`]:
//!   its surfaces and its scans' points alike), nor step where nothing lies under the feet.
//! - **Fly** moves freely, through walls, for overviews.
//!
//! Input is read into [`NavInput`] first (keyboard and mouse, unless the pointer is over the
//! UI), so headless tests and scripted tours drive the camera the same way a user does.
//! [`GoToViewpoint`] glides the camera to a named viewpoint in [`TRANSITION_SECS`].

use crate::scene::{CollisionWorld, CurrentScene, SceneStatus, SceneSystems};
use bevy::input::mouse::{AccumulatedMouseMotion, AccumulatedMouseScroll, MouseScrollUnit};
use bevy::prelude::*;
use cupola_core::visit::{self, Solid, WalkParams, Walker};

pub struct NavigationPlugin;

impl Plugin for NavigationPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<GoToViewpoint>()
            .add_message::<GlideTo>()
            .init_resource::<NavigationKeys>()
            .add_message::<SetNavMode>()
            .add_message::<FrameScene>()
            .init_resource::<NavInput>()
            .init_resource::<NavSettings>()
            .init_resource::<PointerOverUi>()
            // A new scene's state (status, collision world) is in place before the camera reads it.
            .configure_sets(Update, NavigationSystems.after(SceneSystems))
            .add_systems(
                Update,
                (
                    read_input.run_if(resource_exists::<ButtonInput<KeyCode>>),
                    switch_mode,
                    start_transition,
                    frame_scene,
                    spawn_at_viewpoint,
                    advance_transition,
                    navigate,
                )
                    .chain()
                    .in_set(NavigationSystems),
            );
    }
}

/// The navigation systems, for ordering against them.
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct NavigationSystems;

pub const TRANSITION_SECS: f32 = 1.2;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum NavMode {
    #[default]
    Orbit,
    Walk,
    Fly,
}

impl NavMode {
    pub const ALL: [NavMode; 3] = [NavMode::Orbit, NavMode::Walk, NavMode::Fly];

    pub fn label(self) -> &'static str {
        match self {
            NavMode::Orbit => "Orbit",
            NavMode::Walk => "Walk",
            NavMode::Fly => "Fly",
        }
    }
}

/// The navigated camera's state.
#[derive(Component, Clone, Debug)]
pub struct NavCamera {
    pub mode: NavMode,
    pub eye: Vec3,
    /// Heading (radians, about +Y, 0 looking north = −Z) and pitch (radians, up positive).
    pub yaw: f32,
    pub pitch: f32,
    /// The point orbit mode turns around, and its distance from the eye.
    pub target: Vec3,
    pub distance: f32,
    pub walker: Option<Walker>,
    /// Whether the camera has been placed at the scene's spawn viewpoint.
    pub placed: bool,
}

impl Default for NavCamera {
    fn default() -> Self {
        NavCamera {
            mode: NavMode::Orbit,
            eye: Vec3::new(0.0, 2.0, 10.0),
            yaw: 0.0,
            pitch: 0.0,
            target: Vec3::ZERO,
            distance: 10.0,
            walker: None,
            placed: false,
        }
    }
}

impl NavCamera {
    pub fn rotation(&self) -> Quat {
        Quat::from_euler(EulerRot::YXZ, self.yaw, self.pitch, 0.0)
    }

    pub fn forward(&self) -> Vec3 {
        self.rotation() * Vec3::NEG_Z
    }

    /// Points the camera from `eye` at `target`.
    pub fn look(&mut self, eye: Vec3, target: Vec3) {
        let d = (target - eye).normalize_or(Vec3::NEG_Z);
        self.eye = eye;
        self.yaw = (-d.x).atan2(-d.z);
        self.pitch = d.y.clamp(-1.0, 1.0).asin();
        self.target = target;
        self.distance = (target - eye).length().max(0.5);
    }

    pub fn transform(&self) -> Transform {
        Transform::from_translation(self.eye).with_rotation(self.rotation())
    }
}

/// A glide in progress towards a viewpoint.
#[derive(Component, Clone, Debug)]
pub struct CameraTransition {
    pub from_eye: Vec3,
    pub from_target: Vec3,
    pub to_eye: Vec3,
    pub to_target: Vec3,
    pub elapsed: f32,
    pub duration: f32,
}

/// One frame of user intent, in the camera's terms.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct NavInput {
    /// x right, y up, z forward; each in −1..1.
    pub movement: Vec3,
    /// Turn by (yaw, pitch) radians.
    pub look: Vec2,
    /// Pan in screen pixels (orbit).
    pub pan: Vec2,
    /// Zoom steps (orbit); positive moves closer.
    pub zoom: f32,
    pub run: bool,
}

#[derive(Resource, Clone, Debug)]
pub struct NavSettings {
    pub walk: WalkParams,
    pub walk_speed: f32,
    pub run_speed: f32,
    pub fly_speed: f32,
    /// Radians per pixel of drag.
    pub look_sensitivity: f32,
}

impl Default for NavSettings {
    fn default() -> Self {
        NavSettings {
            walk: WalkParams::default(),
            walk_speed: 1.4,
            run_speed: 4.0,
            fly_speed: 6.0,
            look_sensitivity: 0.004,
        }
    }
}

/// Set by the UI when the pointer or keyboard belongs to it, so navigation leaves them alone.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct PointerOverUi {
    pub pointer: bool,
    pub keyboard: bool,
}

/// Glide to the named viewpoint of the current scene.
#[derive(Message, Clone, Debug)]
pub struct GoToViewpoint(pub String);

/// Whether navigation reads the keyboard (moving, turning, stepping through viewpoints); a
/// presentation takes the keyboard for its stops while it plays.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct NavigationKeys(pub bool);

impl Default for NavigationKeys {
    fn default() -> Self {
        NavigationKeys(true)
    }
}

/// Glide to a view given in the scene's CRS (a hotspot's).
#[derive(Message, Clone, Copy, Debug)]
pub struct GlideTo {
    pub eye: cupola_core::georef::Enh,
    pub target: cupola_core::georef::Enh,
}

#[derive(Message, Clone, Copy, Debug)]
pub struct SetNavMode(pub NavMode);

/// Orbit around the whole scene.
#[derive(Message, Clone, Copy, Debug)]
pub struct FrameScene;

#[allow(clippy::too_many_arguments)]
fn read_input(
    time: Res<Time>,
    keys: Res<ButtonInput<KeyCode>>,
    mouse: Option<Res<ButtonInput<MouseButton>>>,
    motion: Option<Res<AccumulatedMouseMotion>>,
    scroll: Option<Res<AccumulatedMouseScroll>>,
    ui: Res<PointerOverUi>,
    settings: Res<NavSettings>,
    scene: Option<Res<CurrentScene>>,
    navigation_keys: Res<NavigationKeys>,
    cameras: Query<&NavCamera>,
    mut input: ResMut<NavInput>,
    mut modes: MessageWriter<SetNavMode>,
    mut goto: MessageWriter<GoToViewpoint>,
    mut frame: MessageWriter<FrameScene>,
) {
    let mut next = NavInput::default();
    if !ui.keyboard && navigation_keys.0 {
        let axis = |pos: &[KeyCode], neg: &[KeyCode]| {
            (keys.any_pressed(pos.iter().copied()) as i32
                - keys.any_pressed(neg.iter().copied()) as i32) as f32
        };
        next.movement = Vec3::new(
            axis(&[KeyCode::KeyD], &[KeyCode::KeyA]),
            axis(
                &[KeyCode::KeyE, KeyCode::Space],
                &[KeyCode::KeyQ, KeyCode::KeyC],
            ),
            axis(&[KeyCode::KeyW], &[KeyCode::KeyS]),
        );
        // Arrow keys turn at 1.6 rad/s whatever the frame rate; mouse drags turn by distance.
        let turn = 1.6 * time.delta_secs().min(0.1);
        next.look += Vec2::new(
            axis(&[KeyCode::ArrowLeft], &[KeyCode::ArrowRight]),
            axis(&[KeyCode::ArrowUp], &[KeyCode::ArrowDown]),
        ) * turn;
        next.run = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
        for (key, mode) in [
            (KeyCode::Digit1, NavMode::Orbit),
            (KeyCode::Digit2, NavMode::Walk),
            (KeyCode::Digit3, NavMode::Fly),
        ] {
            if keys.just_pressed(key) {
                modes.write(SetNavMode(mode));
            }
        }
        if keys.just_pressed(KeyCode::Tab)
            && let Some(cam) = cameras.iter().next()
        {
            let i = NavMode::ALL
                .iter()
                .position(|m| *m == cam.mode)
                .unwrap_or(0);
            modes.write(SetNavMode(NavMode::ALL[(i + 1) % 3]));
        }
        if keys.just_pressed(KeyCode::KeyF) {
            frame.write(FrameScene);
        }
        if let Some(scene) = &scene {
            let vps = &scene.0.viewpoints;
            let step = keys.just_pressed(KeyCode::PageDown) as i32
                - keys.just_pressed(KeyCode::PageUp) as i32;
            if step != 0 && !vps.is_empty() {
                // Next viewpoint after the one nearest the camera.
                let eye = cameras.iter().next().map_or(Vec3::ZERO, |c| c.eye);
                let g = &scene.0.georeference;
                let nearest = (0..vps.len())
                    .min_by(|&a, &b| {
                        let da = g.to_local(vps[a].eye).distance(eye);
                        let db = g.to_local(vps[b].eye).distance(eye);
                        da.total_cmp(&db)
                    })
                    .unwrap_or(0);
                let n = vps.len() as i32;
                goto.write(GoToViewpoint(
                    vps[((nearest as i32 + step).rem_euclid(n)) as usize]
                        .name
                        .clone(),
                ));
            }
            if keys.just_pressed(KeyCode::Home)
                && let Some(v) = scene.0.spawn_viewpoint()
            {
                goto.write(GoToViewpoint(v.name.clone()));
            }
        }
    }
    if !ui.pointer {
        let (mouse, motion) = (mouse.as_deref(), motion.map_or(Vec2::ZERO, |m| m.delta));
        if mouse.is_some_and(|m| m.pressed(MouseButton::Left)) {
            next.look += -motion * settings.look_sensitivity;
        }
        if mouse.is_some_and(|m| m.any_pressed([MouseButton::Right, MouseButton::Middle])) {
            next.pan += motion;
        }
        if let Some(s) = scroll {
            next.zoom += match s.unit {
                MouseScrollUnit::Line => s.delta.y,
                MouseScrollUnit::Pixel => s.delta.y / 40.0,
            };
        }
    }
    *input = next;
}

fn switch_mode(
    mut requests: MessageReader<SetNavMode>,
    mut cameras: Query<&mut NavCamera>,
    world: Option<Res<CollisionWorld>>,
    settings: Res<NavSettings>,
) {
    for SetNavMode(mode) in requests.read() {
        for mut cam in &mut cameras {
            set_mode(&mut cam, *mode, world.as_deref(), &settings);
        }
    }
}

/// Switches mode keeping the view: orbit turns around what the camera looks at, walking
/// starts on the ground under the eye.
pub fn set_mode(
    cam: &mut NavCamera,
    mode: NavMode,
    world: Option<&CollisionWorld>,
    settings: &NavSettings,
) {
    if cam.mode == mode {
        return;
    }
    match mode {
        NavMode::Orbit => {
            let ray = cupola_core::geometry::Ray::new(cam.eye, cam.forward());
            let d = world
                .and_then(|w| w.solids().contact(&ray, 500.0))
                .map_or(cam.distance, |(t, _)| t);
            cam.distance = d.max(0.5);
            cam.target = cam.eye + cam.forward() * cam.distance;
            cam.walker = None;
        }
        NavMode::Walk => {
            let p = settings.walk;
            let down = cupola_core::geometry::Ray::new(cam.eye, Vec3::NEG_Y);
            let feet = match world.and_then(|w| w.solids().contact(&down, 1000.0)) {
                Some((t, _)) => down.at(t),
                None => cam.eye - Vec3::Y * p.eye_height,
            };
            cam.walker = Some(Walker {
                feet,
                vertical_speed: 0.0,
                grounded: false,
            });
            cam.eye = feet + Vec3::Y * p.eye_height;
            cam.pitch = cam.pitch.clamp(-0.6, 0.6);
        }
        NavMode::Fly => cam.walker = None,
    }
    cam.mode = mode;
}

fn start_transition(
    mut requests: MessageReader<GoToViewpoint>,
    mut glides: MessageReader<GlideTo>,
    scene: Option<Res<CurrentScene>>,
    mut commands: Commands,
    cameras: Query<(Entity, &NavCamera)>,
) {
    let Some(scene) = scene else { return };
    let mut views: Vec<GlideTo> = Vec::new();
    for GoToViewpoint(name) in requests.read() {
        match scene.0.viewpoint(name) {
            Some(vp) => views.push(GlideTo {
                eye: vp.eye,
                target: vp.target,
            }),
            None => warn!("no viewpoint named `{name}`"),
        }
    }
    views.extend(glides.read().copied());
    for vp in views {
        let g = &scene.0.georeference;
        for (e, cam) in &cameras {
            commands.entity(e).insert(CameraTransition {
                from_eye: cam.eye,
                from_target: cam.eye + cam.forward() * cam.distance,
                to_eye: g.to_local(vp.eye),
                to_target: g.to_local(vp.target),
                elapsed: 0.0,
                duration: TRANSITION_SECS,
            });
        }
    }
}

/// Places a camera that has not been placed yet at the spawn viewpoint, or frames the scene
/// once its geometry is known when it has none.
fn spawn_at_viewpoint(
    scene: Option<Res<CurrentScene>>,
    status: Res<SceneStatus>,
    world: Option<Res<CollisionWorld>>,
    settings: Res<NavSettings>,
    mut cameras: Query<&mut NavCamera>,
) {
    let Some(scene) = scene else { return };
    if scene.is_changed() {
        for mut cam in &mut cameras {
            cam.placed = false;
        }
    }
    for mut cam in &mut cameras {
        if cam.placed {
            continue;
        }
        if let Some(vp) = scene.0.spawn_viewpoint() {
            let g = &scene.0.georeference;
            cam.look(g.to_local(vp.eye), g.to_local(vp.target));
            cam.walker = None;
            if cam.mode == NavMode::Walk {
                // A visitor needs the ground under their feet: wait for the collision world.
                if world.is_none() {
                    continue;
                }
                cam.walker = Some(Walker::at_eye(cam.eye, &settings.walk));
            }
            cam.placed = true;
        } else if let (true, Some(w)) = (status.is_ready(), world.as_deref()) {
            frame_bounds(&mut cam, w);
            cam.placed = true;
        }
    }
}

fn frame_scene(
    mut requests: MessageReader<FrameScene>,
    world: Option<Res<CollisionWorld>>,
    mut cameras: Query<&mut NavCamera>,
) {
    if requests.read().count() == 0 {
        return;
    }
    let Some(w) = world else { return };
    for mut cam in &mut cameras {
        frame_bounds(&mut cam, &w);
    }
}

/// Orbit view of the whole scene from the south-east, above.
pub fn frame_bounds(cam: &mut NavCamera, world: &CollisionWorld) {
    let b = world.bounds();
    if b.is_empty() {
        return;
    }
    let radius = (b.size().length() * 0.5).max(1.0);
    let target = b.center();
    let dir = Vec3::new(0.6, 0.45, 0.65).normalize();
    cam.mode = NavMode::Orbit;
    cam.walker = None;
    cam.look(target + dir * radius * 1.8, target);
}

fn advance_transition(
    time: Res<Time>,
    mut commands: Commands,
    settings: Res<NavSettings>,
    mut cameras: Query<(Entity, &mut NavCamera, &mut CameraTransition)>,
) {
    for (e, mut cam, mut tr) in &mut cameras {
        tr.elapsed += time.delta_secs();
        let s = (tr.elapsed / tr.duration).clamp(0.0, 1.0);
        let k = s * s * (3.0 - 2.0 * s);
        let eye = tr.from_eye.lerp(tr.to_eye, k);
        let target = tr.from_target.lerp(tr.to_target, k);
        cam.look(eye, target);
        if s >= 1.0 {
            cam.look(tr.to_eye, tr.to_target);
            if cam.mode == NavMode::Walk {
                // Stand at the viewpoint and let gravity settle the feet.
                cam.walker = Some(Walker::at_eye(tr.to_eye, &settings.walk));
            }
            commands.entity(e).remove::<CameraTransition>();
        }
    }
}

fn navigate(
    time: Res<Time>,
    input: Res<NavInput>,
    settings: Res<NavSettings>,
    world: Option<Res<CollisionWorld>>,
    mut cameras: Query<(&mut NavCamera, &mut Transform), Without<CameraTransition>>,
    mut transitioning: Query<(&NavCamera, &mut Transform), With<CameraTransition>>,
) {
    let dt = time.delta_secs().min(0.1);
    for (mut cam, mut transform) in &mut cameras {
        match cam.mode {
            NavMode::Orbit => orbit(&mut cam, &input),
            NavMode::Fly => {
                turn(&mut cam, input.look, 1.55);
                let speed = settings.fly_speed * if input.run { 4.0 } else { 1.0 };
                let r = cam.rotation();
                let m = input.movement;
                let delta =
                    (r * Vec3::X * m.x + Vec3::Y * m.y + r * Vec3::NEG_Z * m.z) * speed * dt;
                cam.eye += delta;
            }
            NavMode::Walk => {
                turn(&mut cam, input.look, 1.4);
                // Until the collision world exists the visitor stands still.
                if let Some(world) = world.as_deref() {
                    let p = settings.walk;
                    let walker = cam.walker.unwrap_or_else(|| Walker::at_eye(cam.eye, &p));
                    let speed = if input.run {
                        settings.run_speed
                    } else {
                        settings.walk_speed
                    };
                    let flat_fwd = Vec3::new(-cam.yaw.sin(), 0.0, -cam.yaw.cos());
                    let right = Vec3::new(cam.yaw.cos(), 0.0, -cam.yaw.sin());
                    let wish = (flat_fwd * input.movement.z + right * input.movement.x)
                        .clamp_length_max(1.0)
                        * speed
                        * dt;
                    let next = visit::step(&world.solids(), &p, walker, wish, dt);
                    cam.walker = Some(next);
                    cam.eye = next.eye(&p);
                }
            }
        }
        *transform = cam.transform();
    }
    for (cam, mut transform) in &mut transitioning {
        *transform = cam.transform();
    }
}

fn turn(cam: &mut NavCamera, look: Vec2, max_pitch: f32) {
    cam.yaw = (cam.yaw + look.x).rem_euclid(std::f32::consts::TAU);
    cam.pitch = (cam.pitch + look.y).clamp(-max_pitch, max_pitch);
}

fn orbit(cam: &mut NavCamera, input: &NavInput) {
    turn(cam, input.look, 1.55);
    if input.zoom != 0.0 {
        cam.distance = (cam.distance * 0.88f32.powf(input.zoom)).clamp(0.3, 5000.0);
    }
    if input.pan != Vec2::ZERO {
        let r = cam.rotation();
        // A pixel of drag moves the target about a pixel's worth at the target's distance.
        let k = cam.distance * 0.0015;
        cam.target += (r * Vec3::NEG_X * input.pan.x + r * Vec3::Y * input.pan.y) * k;
    }
    // Keyboard moves the target in the view's horizontal plane.
    let m = input.movement;
    if m != Vec3::ZERO {
        let flat_fwd = Vec3::new(-cam.yaw.sin(), 0.0, -cam.yaw.cos());
        let right = Vec3::new(cam.yaw.cos(), 0.0, -cam.yaw.sin());
        cam.target += (right * m.x + Vec3::Y * m.y + flat_fwd * m.z) * cam.distance * 0.02;
    }
    cam.eye = cam.target - cam.forward() * cam.distance;
}
