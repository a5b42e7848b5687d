//! The lean map plugin, headless: the bundled hall's west wall read under a region and over
//! its whole inner face, shown as the look layer, and taken off again.

use super::root;
use bevy::prelude::*;
use cupola::look::{Look, LookLayer};
use cupola::measure::lean::{HideLeanMap, LeanMapPlugin, LeanMaps, ShowLeanMap};
use cupola::scene::{CollisionWorld, CurrentScene};
use cupola_core::georef::Enh;
use cupola_core::visit::Primitive;
use std::time::Duration;

fn app() -> App {
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins(LeanMapPlugin)
        .insert_resource(CurrentScene(scene));
    let (entities, cores): (Vec<_>, Vec<_>) = super::spawn_hall_today(&mut app).into_iter().unzip();
    let refs: Vec<_> = cores.iter().collect();
    app.insert_resource(CollisionWorld {
        bvh: std::sync::Arc::new(cupola_core::geometry::Bvh::build(&refs)),
        entities,
        clouds: Vec::new(),
    });
    app.update();
    app
}

fn wait(app: &mut App) {
    let mut frames = 0;
    while app.world().resource::<LeanMaps>().run.is_running() {
        app.update();
        std::thread::sleep(Duration::from_millis(2));
        frames += 1;
        assert!(frames < 5000, "the map never came");
    }
    app.update();
    app.update();
}

#[test]
fn a_region_of_the_west_wall_and_its_whole_face_are_mapped_and_taken_off() {
    let mut app = app();
    // A 3 × 2 m region on the west wall's inner face (E 502125), clear of its door.
    let region: Vec<Enh> = [
        (3929250.0, 1.0),
        (3929253.0, 1.0),
        (3929253.0, 3.0),
        (3929250.0, 3.0),
    ]
    .iter()
    .map(|&(n, h)| Enh::new(502125.0, n, h))
    .collect();
    app.world_mut().write_message(ShowLeanMap {
        region: region.clone(),
        facing: [1.0, 0.0, 0.0],
        only_region: true,
        primitive: Primitive::Plane,
    });
    app.update();
    wait(&mut app);
    let maps = app.world().resource::<LeanMaps>();
    let (entity, f) = maps.shown.clone().expect("a map");
    assert_eq!(
        app.world().get::<Name>(entity).map(|n| n.as_str()),
        Some("wall_west")
    );
    let azimuth = f.plane.azimuth_deg().unwrap();
    assert!(
        (azimuth - 90.0).abs() < 1.0,
        "the inner face looks east: {azimuth}"
    );
    assert!(
        f.rms_m < 0.005 && f.area_m2 > 3.0 && f.area_m2 <= 6.0,
        "{}",
        f.describe()
    );
    assert_eq!(
        app.world().get::<Look>(entity).and_then(Look::showing),
        Some(LookLayer::LeanMap)
    );
    // The whole face: much more wall, still flat to millimetres.
    app.world_mut().write_message(ShowLeanMap {
        region,
        facing: [1.0, 0.0, 0.0],
        only_region: false,
        primitive: Primitive::Plane,
    });
    app.update();
    wait(&mut app);
    let (_, whole) = app.world().resource::<LeanMaps>().shown.clone().unwrap();
    assert!(
        whole.area_m2 > 200.0 && whole.rms_m < 0.005,
        "{}",
        whole.describe()
    );
    app.world_mut().write_message(HideLeanMap);
    app.update();
    app.update();
    assert!(app.world().resource::<LeanMaps>().shown.is_none());
    assert_ne!(
        app.world().get::<Look>(entity).and_then(Look::showing),
        Some(LookLayer::LeanMap)
    );
}
