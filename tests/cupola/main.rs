//! Cupola's integration tests, one binary (every test binary links Bevy again).

mod cli;
mod clouds;
mod development;
mod dome_plugin;
mod hotspots;
mod lean;
mod lighting;
mod loader;
mod look;
mod measure;
mod navigation;
mod placement;
mod reconstruction;
mod render;
mod scans;
mod scene_plugin;
mod section;
mod survey;
mod tasks;
mod workspace;

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory for one test (its name starts with `name`), removed when
/// dropped.
pub fn temp_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("cupola-{name}-"))
        .tempdir()
        .expect("a temporary directory")
}

/// A 1280×720 primary window and the mouse pointer on it, for bevy_picking's input; returns
/// the window.
pub fn window_with_pointer(app: &mut bevy::app::App) -> bevy::prelude::Entity {
    let window = spawn_window(app);
    let at = pointer_at(window, bevy::math::Vec2::new(640.0, 360.0));
    app.world_mut().spawn((
        bevy::picking::pointer::PointerId::Mouse,
        bevy::picking::pointer::PointerLocation::new(at),
    ));
    window
}

/// A 1280×720 primary window.
pub fn spawn_window(app: &mut bevy::app::App) -> bevy::prelude::Entity {
    app.world_mut()
        .spawn((
            bevy::window::Window {
                resolution: bevy::window::WindowResolution::new(1280, 720),
                ..Default::default()
            },
            bevy::window::PrimaryWindow,
        ))
        .id()
}

/// A pointer's location at `position` on `window`.
pub fn pointer_at(
    window: bevy::prelude::Entity,
    position: bevy::math::Vec2,
) -> bevy::picking::pointer::Location {
    let window = bevy::window::WindowRef::Entity(window)
        .normalize(None)
        .unwrap();
    bevy::picking::pointer::Location {
        target: bevy::camera::NormalizedRenderTarget::Window(window),
        position,
    }
}

/// Where render tests keep their PNGs for people to look at.
pub fn render_dir() -> PathBuf {
    let d = root().join("target/render-tests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The bundled hall as it stands today (proposed restorations left out), as one BVH: what
/// the app walks on and picks against.
/// The bundled hall's meshes as it shows today (its proposals left out), spawned as named
/// surfaces in stone (the app must have `Assets<Mesh>` and `Assets<StandardMaterial>`): each
/// entity with its mesh in the local frame.
pub fn spawn_hall_today(
    app: &mut bevy::app::App,
) -> Vec<(bevy::prelude::Entity, cupola_core::geometry::Mesh)> {
    use bevy::prelude::*;
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let hidden = scene.hidden_at_start();
    let hall = cupola_core::io::gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let stone = app
        .world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    hall.into_iter()
        .filter(|m| !hidden.contains(&m.name))
        .map(|m| {
            let mesh = app
                .world_mut()
                .resource_mut::<Assets<Mesh>>()
                .add(cupola::scene::bevy_mesh(&m.mesh));
            let e = app
                .world_mut()
                .spawn((
                    Name::new(m.name),
                    Mesh3d(mesh),
                    MeshMaterial3d(stone.clone()),
                ))
                .id();
            (e, m.mesh)
        })
        .collect()
}

pub fn hall_today() -> cupola_core::geometry::Bvh {
    cupola_core::survey::reconstruct::truth_today(&root().join("assets/neoria/hall.glb")).unwrap()
}

/// A LAS writer (a LAZ one for a `.laz` path) of point format `format`, its coordinates
/// stored as integers of `scale` metres about `offset` (E, N, H).
pub fn las_writer(
    path: &Path,
    format: u8,
    scale: f64,
    offset: [f64; 3],
) -> las::Writer<std::io::BufWriter<std::fs::File>> {
    let mut b = las::Builder::from((1, 4));
    b.point_format = las::point::Format::new(format).unwrap();
    b.point_format.is_compressed = path.extension().is_some_and(|e| e == "laz");
    let t = |offset: f64| las::Transform { scale, offset };
    b.transforms = las::Vector {
        x: t(offset[0]),
        y: t(offset[1]),
        z: t(offset[2]),
    };
    las::Writer::from_path(path, b.into_header().unwrap()).unwrap()
}

/// The navigated camera at `eye` looking at `target`, with Bevy's default perspective: what
/// picks read (tests without the navigation plugin).
pub fn spawn_nav_camera(app: &mut bevy::app::App, eye: bevy::math::Vec3, target: bevy::math::Vec3) {
    let mut nav = cupola::navigation::NavCamera::default();
    nav.look(eye, target);
    app.world_mut().spawn((
        nav.transform(),
        nav,
        bevy::prelude::Projection::Perspective(bevy::prelude::PerspectiveProjection::default()),
    ));
}
