//! Headless ECS tests of the scene plugin: MinimalPlugins + assets + the plugin.

use bevy::asset::AssetPlugin;
use bevy::prelude::*;
use cupola::scene::{CollisionWorld, OpenScene, ScenePlugin, SceneStatus};

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, AssetPlugin::default(), TransformPlugin))
        .init_asset::<Mesh>()
        .add_plugins(ScenePlugin);
    app
}

fn triangle_mesh(offset: Vec3) -> Mesh {
    Mesh::new(
        bevy::mesh::PrimitiveTopology::TriangleList,
        bevy::asset::RenderAssetUsages::default(),
    )
    .with_inserted_attribute(
        Mesh::ATTRIBUTE_POSITION,
        vec![offset, offset + Vec3::X, offset + Vec3::Y],
    )
    .with_inserted_indices(bevy::mesh::Indices::U32(vec![0, 1, 2]))
}

#[test]
fn the_collision_world_is_built_in_the_background_from_visible_meshes_only() {
    let mut app = app();
    let (shown, hidden) = {
        let mut meshes = app.world_mut().resource_mut::<Assets<Mesh>>();
        (
            meshes.add(triangle_mesh(Vec3::ZERO)),
            meshes.add(triangle_mesh(Vec3::Z * 5.0)),
        )
    };
    let w = app.world_mut();
    w.spawn((
        Mesh3d(shown.clone()),
        Transform::from_xyz(0.0, 0.0, -2.0),
        InheritedVisibility::VISIBLE,
    ));
    w.spawn((
        Mesh3d(shown),
        Transform::from_xyz(10.0, 0.0, 0.0),
        InheritedVisibility::VISIBLE,
    ));
    w.spawn((
        Mesh3d(hidden),
        Transform::default(),
        InheritedVisibility::HIDDEN,
    ));
    *w.resource_mut::<SceneStatus>() = SceneStatus::BuildingCollision;
    let mut frames = 0;
    while !app.world().resource::<SceneStatus>().is_ready() {
        app.update();
        frames += 1;
        assert!(frames < 500, "the collision world was never built");
    }
    assert_eq!(
        *app.world().resource::<SceneStatus>(),
        SceneStatus::Ready {
            triangles: 2,
            points: 0
        }
    );
    let collision = app.world().resource::<CollisionWorld>();
    assert_eq!(collision.entities.len(), 2, "one entity per visible mesh");
    let world = collision.bvh.clone();
    // The transform is applied: the first triangle stands at z = -2.
    let hit = world
        .cast(
            &cupola_core::geometry::Ray::new(Vec3::new(0.2, 0.2, 0.0), Vec3::NEG_Z),
            0.0,
            10.0,
        )
        .unwrap();
    assert!((hit.t - 2.0).abs() < 1e-5);
    // The hidden triangle (at z = 5) is not there to collide with.
    assert!(
        world
            .cast(
                &cupola_core::geometry::Ray::new(Vec3::new(0.2, 0.2, 0.0), Vec3::Z),
                0.0,
                10.0
            )
            .is_none()
    );
}

#[test]
fn opening_a_bad_file_reports_it_and_keeps_running() {
    let mut app = app();
    app.update();
    app.world_mut()
        .write_message(OpenScene("/no/such/monument.glb".into()));
    app.update();
    match app.world().resource::<SceneStatus>() {
        SceneStatus::Failed(e) => assert!(
            e.contains("/no/such/monument.glb") && e.contains("does not exist"),
            "{e}"
        ),
        other => panic!("expected a failure, got {other:?}"),
    }
}
