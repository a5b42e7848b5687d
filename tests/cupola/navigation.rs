//! Headless ECS tests of navigation: MinimalPlugins + the navigation plugin, a collision
//! world made of plain meshes, time stepped by hand.

use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use cupola::navigation::{
    GoToViewpoint, NavCamera, NavInput, NavMode, NavigationPlugin, SetNavMode, TRANSITION_SECS,
};
use cupola::scene::{CollisionWorld, CurrentScene, SceneStatus};
use cupola_core::geometry::Bvh;
use cupola_core::geometry::Mesh;
use cupola_core::georef::{Enh, Georef};
use cupola_core::scene::{SceneDef, Sun, Viewpoint};
use std::time::Duration;

const DT: f32 = 1.0 / 60.0;

fn quad(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> Mesh {
    Mesh {
        positions: vec![a, b, c, d],
        indices: vec![0, 1, 2, 0, 2, 3],
        ..Default::default()
    }
}

/// A box on the ground of `size` whose top is at `h`.
fn block(x0: f32, x1: f32, z0: f32, z1: f32, h: f32) -> Vec<Mesh> {
    vec![
        quad(
            Vec3::new(x0, h, z0),
            Vec3::new(x1, h, z0),
            Vec3::new(x1, h, z1),
            Vec3::new(x0, h, z1),
        ),
        quad(
            Vec3::new(x0, 0.0, z1),
            Vec3::new(x1, 0.0, z1),
            Vec3::new(x1, h, z1),
            Vec3::new(x0, h, z1),
        ),
        quad(
            Vec3::new(x0, 0.0, z0),
            Vec3::new(x1, 0.0, z0),
            Vec3::new(x1, h, z0),
            Vec3::new(x0, h, z0),
        ),
        quad(
            Vec3::new(x0, 0.0, z0),
            Vec3::new(x0, 0.0, z1),
            Vec3::new(x0, h, z1),
            Vec3::new(x0, h, z0),
        ),
        quad(
            Vec3::new(x1, 0.0, z0),
            Vec3::new(x1, 0.0, z1),
            Vec3::new(x1, h, z1),
            Vec3::new(x1, h, z0),
        ),
    ]
}

/// Floor at y = 0; a wall across the way north at z = -6; a 0.25 m step at x ∈ [4, 8];
/// a 0.5 m ledge at x ∈ [-8, -4].
fn test_world() -> CollisionWorld {
    let mut meshes = vec![
        quad(
            Vec3::new(-20.0, 0.0, -20.0),
            Vec3::new(20.0, 0.0, -20.0),
            Vec3::new(20.0, 0.0, 20.0),
            Vec3::new(-20.0, 0.0, 20.0),
        ),
        quad(
            Vec3::new(-20.0, 0.0, -6.0),
            Vec3::new(20.0, 0.0, -6.0),
            Vec3::new(20.0, 6.0, -6.0),
            Vec3::new(-20.0, 6.0, -6.0),
        ),
    ];
    meshes.extend(block(4.0, 8.0, -3.0, 3.0, 0.25));
    meshes.extend(block(-8.0, -4.0, -3.0, 3.0, 0.5));
    let refs: Vec<&Mesh> = meshes.iter().collect();
    CollisionWorld::new(Bvh::build(&refs))
}

fn test_scene() -> SceneDef {
    let g = Georef {
        crs: "GGRS87".into(),
        origin: Enh::new(502_130.0, 3_929_240.0, 0.6),
    };
    // Local (x, y, z) is (E - E0, H - H0, -(N - N0)).
    let at = |x: f64, y: f64, z: f64| Enh::new(502_130.0 + x, 3_929_240.0 - z, 0.6 + y);
    SceneDef {
        name: "test".into(),
        georeference: g,
        models: vec![],
        viewpoints: vec![
            Viewpoint {
                name: "start".into(),
                eye: at(0.0, 1.7, 0.0),
                target: at(0.0, 1.7, -10.0),
            },
            Viewpoint {
                name: "far".into(),
                eye: at(10.0, 1.7, 10.0),
                target: at(0.0, 1.7, 0.0),
            },
        ],
        spawn: Some("start".into()),
        hotspots: vec![],
        tour: vec![],
        survey: None,
        dome: None,
        develop: None,
        lighting: None,
        sun: Sun::default(),
        base_dir: Default::default(),
        warnings: Vec::new(),
    }
}

fn app(mode: NavMode) -> App {
    app_in(mode, test_world())
}

/// The navigation plugin over `world`, the camera of `mode` at the spawn viewpoint.
fn app_in(mode: NavMode, world: CollisionWorld) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            DT,
        )))
        .add_plugins(NavigationPlugin)
        .insert_resource(CurrentScene(test_scene()))
        .insert_resource(SceneStatus::Ready {
            triangles: 0,
            points: 0,
        })
        .insert_resource(world);
    app.world_mut()
        .spawn((NavCamera { mode, ..default() }, Transform::default()));
    // The first update only starts the clock; the second places the camera.
    app.update();
    app.update();
    app
}

fn camera(app: &mut App) -> (NavCamera, Transform) {
    let mut q = app.world_mut().query::<(&NavCamera, &Transform)>();
    let (c, t) = q.single(app.world()).unwrap();
    (c.clone(), *t)
}

fn run(app: &mut App, input: NavInput, seconds: f32) {
    for _ in 0..(seconds / DT).round() as usize {
        *app.world_mut().resource_mut::<NavInput>() = input.clone();
        app.update();
    }
}

fn forward() -> NavInput {
    NavInput {
        movement: Vec3::Z,
        ..default()
    }
}

#[test]
fn the_camera_starts_at_the_spawn_viewpoint() {
    let mut app = app(NavMode::Walk);
    let (cam, t) = camera(&mut app);
    assert!(cam.placed);
    assert!(
        t.translation.distance(Vec3::new(0.0, 1.7, 0.0)) < 1e-3,
        "{t:?}"
    );
    assert!((t.forward().as_vec3() - Vec3::NEG_Z).length() < 1e-3);
}

#[test]
fn walking_into_a_wall_stops_at_the_wall() {
    let mut app = app(NavMode::Walk);
    // 8 s at 1.4 m/s would carry the visitor 11 m north, through the wall 6 m ahead.
    run(&mut app, forward(), 8.0);
    let (cam, t) = camera(&mut app);
    let r = cupola_core::visit::WalkParams::default().radius;
    assert!(
        t.translation.z >= -6.0 + r - 1e-3,
        "walked through the wall: {t:?}"
    );
    assert!(t.translation.z < -5.0, "stopped short of the wall: {t:?}");
    assert_eq!(cam.mode, NavMode::Walk);
}

/// [`test_world`]'s floor and north wall as a scan only, a point every 3 cm: a floor over
/// x ∈ [-5, 5], z ∈ [-6, 4] and a wall at z = -6, 4 m high.
fn scanned_world() -> CollisionWorld {
    let mut points = Vec::new();
    for i in 0..=333 {
        let x = -5.0 + i as f64 * 0.03;
        for k in 0..=333 {
            points.push(glam::DVec3::new(x, 0.0, -6.0 + k as f64 * 0.03));
        }
        for j in 1..=133 {
            points.push(glam::DVec3::new(x, j as f64 * 0.03, -6.0));
        }
    }
    let cloud = cupola_core::io::cloud::Cloud {
        format: "PLY".into(),
        points,
        colors: Vec::new(),
        intensity: Vec::new(),
        scale_offset: None,
        warnings: Vec::new(),
    };
    let scan = cupola_core::visit::ScanPoints::prepare(
        cloud,
        "hall.ply".into(),
        cupola_core::io::model::Coordinates::YUp,
        &test_scene().georeference,
        Mat4::IDENTITY,
    );
    let mut world = CollisionWorld::new(Bvh::build(&[]));
    world
        .clouds
        .push((Entity::PLACEHOLDER, std::sync::Arc::new(scan)));
    world
}

#[test]
fn a_visitor_walks_on_a_scan_s_floor_and_stops_at_its_wall() {
    let mut app = app_in(NavMode::Walk, scanned_world());
    run(&mut app, forward(), 8.0);
    let (cam, t) = camera(&mut app);
    let r = cupola_core::visit::WalkParams::default().radius;
    assert!(
        t.translation.z >= -6.0 + r - 0.1 && t.translation.z < -5.0,
        "walked through the scanned wall or stopped short: {t:?}"
    );
    assert!(
        (t.translation.y - 1.7).abs() < 1e-3,
        "eye at {}",
        t.translation.y
    );
    assert!(cam.walker.unwrap().grounded);
    // Flying up and back to walking lands on the scan's floor, under the eye.
    app.world_mut().write_message(SetNavMode(NavMode::Fly));
    app.update();
    {
        let mut q = app.world_mut().query::<&mut NavCamera>();
        q.single_mut(app.world_mut()).unwrap().eye = Vec3::new(2.0, 6.0, -1.0);
    }
    app.world_mut().write_message(SetNavMode(NavMode::Walk));
    run(&mut app, NavInput::default(), 0.5);
    let (_, t) = camera(&mut app);
    assert!(
        t.translation.distance(Vec3::new(2.0, 1.7, -1.0)) < 1e-3,
        "{t:?}"
    );
    // Past the scan's western edge there is nothing to stand on: the visitor stays on it.
    app.world_mut()
        .query::<&mut NavCamera>()
        .single_mut(app.world_mut())
        .unwrap()
        .yaw = std::f32::consts::FRAC_PI_2;
    run(&mut app, forward(), 6.0);
    let (_, t) = camera(&mut app);
    assert!(
        t.translation.x > -5.2 && t.translation.x < -4.5 && (t.translation.y - 1.7).abs() < 1e-3,
        "{t:?}"
    );
}

#[test]
fn gravity_keeps_the_eye_at_eye_height_above_the_floor() {
    let mut app = app(NavMode::Walk);
    // Lift the visitor 4 m into the air: they fall back to the floor.
    {
        let mut q = app.world_mut().query::<&mut NavCamera>();
        let mut cam = q.single_mut(app.world_mut()).unwrap();
        let feet = cam.walker.unwrap().feet + Vec3::Y * 4.0;
        cam.walker = Some(cupola_core::visit::Walker {
            feet,
            vertical_speed: 0.0,
            grounded: false,
        });
    }
    run(&mut app, NavInput::default(), 0.3);
    let (_, mid) = camera(&mut app);
    assert!(mid.translation.y > 2.5, "fell too fast: {mid:?}");
    run(&mut app, NavInput::default(), 2.0);
    let (cam, t) = camera(&mut app);
    assert!(
        (t.translation.y - 1.7).abs() < 1e-3,
        "eye at {}",
        t.translation.y
    );
    assert!(cam.walker.unwrap().grounded);
    // And stays there while walking around.
    run(
        &mut app,
        NavInput {
            movement: Vec3::new(0.5, 0.0, 0.5),
            ..default()
        },
        1.0,
    );
    let (_, t) = camera(&mut app);
    assert!(
        (t.translation.y - 1.7).abs() < 1e-3,
        "eye at {}",
        t.translation.y
    );
}

#[test]
fn a_step_is_climbed_and_a_ledge_is_not() {
    let mut app = app(NavMode::Walk);
    // Face east, walk onto the 0.25 m step.
    app.world_mut()
        .query::<&mut NavCamera>()
        .single_mut(app.world_mut())
        .unwrap()
        .yaw = -std::f32::consts::FRAC_PI_2;
    run(&mut app, forward(), 4.0);
    let (_, t) = camera(&mut app);
    assert!(t.translation.x > 4.5, "did not get onto the step: {t:?}");
    assert!(
        (t.translation.y - 1.95).abs() < 1e-3,
        "eye at {}",
        t.translation.y
    );

    let mut app = self::app(NavMode::Walk);
    // Face west, walk into the 0.5 m ledge.
    app.world_mut()
        .query::<&mut NavCamera>()
        .single_mut(app.world_mut())
        .unwrap()
        .yaw = std::f32::consts::FRAC_PI_2;
    run(&mut app, forward(), 5.0);
    let (_, t) = camera(&mut app);
    assert!(t.translation.x > -4.0, "climbed a 0.5 m ledge: {t:?}");
    assert!((t.translation.y - 1.7).abs() < 1e-3);
}

#[test]
fn flying_passes_through_walls() {
    let mut app = app(NavMode::Fly);
    run(&mut app, forward(), 2.0);
    let (_, t) = camera(&mut app);
    assert!(t.translation.z < -6.5, "{t:?}");
}

#[test]
fn a_viewpoint_transition_ends_at_the_viewpoint() {
    let mut app = app(NavMode::Fly);
    app.world_mut().write_message(GoToViewpoint("far".into()));
    run(&mut app, NavInput::default(), TRANSITION_SECS * 0.5);
    let (_, mid) = camera(&mut app);
    let to = Vec3::new(10.0, 1.7, 10.0);
    assert!(
        mid.translation.distance(to) > 1.0
            && mid.translation.distance(Vec3::new(0.0, 1.7, 0.0)) > 1.0,
        "{mid:?}"
    );
    run(&mut app, NavInput::default(), TRANSITION_SECS * 0.5 + 0.1);
    let (cam, t) = camera(&mut app);
    assert!(t.translation.distance(to) < 1e-4, "{t:?}");
    let want = (Vec3::new(0.0, 1.7, 0.0) - to).normalize();
    assert!(t.forward().as_vec3().dot(want) > 0.99999, "{t:?}");
    assert_eq!(cam.mode, NavMode::Fly);
}

#[test]
fn mode_keys_switch_modes_and_orbit_turns_around_its_target() {
    let mut app = app(NavMode::Walk);
    let mut keys = ButtonInput::<KeyCode>::default();
    keys.press(KeyCode::Digit1);
    app.insert_resource(keys);
    app.update();
    let (cam, _) = camera(&mut app);
    assert_eq!(cam.mode, NavMode::Orbit);
    // Orbit mode looks at what the walker looked at: the wall 6 m north.
    assert!((cam.target.z + 6.0).abs() < 1e-3, "{:?}", cam.target);
    let before = camera(&mut app).1.translation;
    // Without keyboard input the scripted NavInput drives the camera.
    app.world_mut().remove_resource::<ButtonInput<KeyCode>>();
    run(
        &mut app,
        NavInput {
            look: Vec2::new(0.5, 0.0),
            ..default()
        },
        0.5,
    );
    let (cam, t) = camera(&mut app);
    assert!(t.translation.distance(before) > 1.0);
    assert!(
        (t.translation.distance(cam.target) - 6.0).abs() < 1e-3,
        "the orbit keeps its distance"
    );
    app.world_mut().write_message(SetNavMode(NavMode::Fly));
    app.update();
    assert_eq!(camera(&mut app).0.mode, NavMode::Fly);
}

fn walk_for(world: &Bvh, feet: Vec3, dir: Vec3, seconds: f32) -> cupola_core::visit::Walker {
    let p = cupola_core::visit::WalkParams::default();
    let mut w = cupola_core::visit::Walker {
        feet,
        vertical_speed: 0.0,
        grounded: false,
    };
    for _ in 0..(seconds / DT) as usize {
        w = cupola_core::visit::step(world, &p, w, dir * 1.4 * DT, DT);
    }
    w
}

#[test]
fn in_the_bundled_hall_walls_and_the_blocked_door_stop_the_visitor() {
    let world = super::hall_today();
    let spec = cupola_core::generate::arsenal::HallSpec::default();
    let r = cupola_core::visit::WalkParams::default().radius;
    // West from the entrance: the west wall.
    let w = walk_for(&world, Vec3::new(0.0, 0.0, -3.0), Vec3::NEG_X, 8.0);
    assert!(
        (w.feet.x - (-spec.half_width + r)).abs() < 0.05,
        "{:?}",
        w.feet
    );
    // The floor is the survey's TIN: level within the survey's noise.
    assert!(w.feet.y.abs() < 0.008 && w.grounded, "{:?}", w.feet);
    // West at the cemented door: the cement, 0.1 m into the doorway.
    let w = walk_for(
        &world,
        Vec3::new(0.0, 0.0, spec.west_door.center),
        Vec3::NEG_X,
        8.0,
    );
    assert!(
        (w.feet.x - (-spec.half_width - 0.1 + r)).abs() < 0.05,
        "{:?}",
        w.feet
    );
    // From the quay through the open south door into the hall.
    let w = walk_for(&world, Vec3::new(0.0, 0.0, 6.0), Vec3::NEG_Z, 8.0);
    assert!(
        w.feet.z < -3.0,
        "could not pass the south door: {:?}",
        w.feet
    );
    assert!(w.feet.y.abs() < 0.008, "{:?}", w.feet);
}
