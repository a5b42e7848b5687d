//! Headless ECS test of the survey plugin's density view.

use bevy::prelude::*;
use cupola::look::{Look, LookLayer};
use cupola::survey::{DensityLegend, SceneSurvey, SurveyDisplay, SurveyPlugin};
use cupola_core::georef::{Enh, Georef};
use cupola_core::survey::SurveyPoint;

/// A 20 m strip of wall along x, 3 m high, spawned at the origin: the entity, its mesh and
/// its plain material.
fn spawn_wall(app: &mut App) -> (Entity, Handle<Mesh>, Handle<StandardMaterial>) {
    let positions: Vec<Vec3> = (0..=20)
        .flat_map(|i| [Vec3::new(i as f32, 0.0, 0.0), Vec3::new(i as f32, 3.0, 0.0)])
        .collect();
    let indices: Vec<u32> = (0..20u32)
        .flat_map(|i| [2 * i, 2 * i + 2, 2 * i + 3, 2 * i, 2 * i + 3, 2 * i + 1])
        .collect();
    let mesh = Mesh::new(
        bevy::mesh::PrimitiveTopology::TriangleList,
        bevy::asset::RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_indices(bevy::mesh::Indices::U32(indices));
    let mesh = app.world_mut().resource_mut::<Assets<Mesh>>().add(mesh);
    let material = app
        .world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    let wall = app
        .world_mut()
        .spawn((
            Mesh3d(mesh.clone()),
            MeshMaterial3d(material.clone()),
            GlobalTransform::IDENTITY,
        ))
        .id();
    (wall, mesh, material)
}

/// Eight survey points on the wall's first two metres.
fn points_near_the_start() -> Vec<SurveyPoint> {
    (0..8)
        .map(|k| SurveyPoint {
            id: format!("P{k}"),
            position: Enh::new(0.25 * k as f64, 0.0, 1.5),
            code: "WALL".into(),
        })
        .collect()
}

fn app() -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins(SurveyPlugin);
    app
}

#[test]
fn the_density_view_colours_surfaces_by_survey_points_and_restores_them() {
    let mut app = app();
    // A strip of wall with survey points only on its first metres.
    let (wall, mesh, material) = spawn_wall(&mut app);
    app.insert_resource(SceneSurvey::new(
        points_near_the_start(),
        5.0,
        &Georef::local(),
    ));
    app.world_mut().resource_mut::<SurveyDisplay>().density = true;
    app.update();

    let shown = app.world().get::<Mesh3d>(wall).unwrap().0.clone();
    assert_ne!(shown, mesh, "the density view did not replace the mesh");
    let look = app
        .world()
        .get::<Look>(wall)
        .expect("the look plugin keeps the original");
    assert_eq!(look.showing(), Some(LookLayer::Density));
    assert_eq!(*look.original_mesh(), mesh);
    assert!(app.world().resource::<DensityLegend>().full > 0.0);
    let colours = match app
        .world()
        .resource::<Assets<Mesh>>()
        .get(&shown)
        .unwrap()
        .attribute(Mesh::ATTRIBUTE_COLOR)
    {
        Some(bevy::mesh::VertexAttributeValues::Float32x4(c)) => c.clone(),
        other => panic!("no vertex colours: {other:?}"),
    };
    let brightness = |c: [f32; 4]| c[0] + c[1] + c[2];
    // Near the points (x = 0..2 m) the wall is bright; at its far end, where nothing was measured, dark.
    assert!(
        brightness(colours[2]) > brightness(colours[38]) + 0.5,
        "{:?} vs {:?}",
        colours[2],
        colours[38]
    );

    app.world_mut().resource_mut::<SurveyDisplay>().density = false;
    app.update();
    assert_eq!(
        app.world().get::<Mesh3d>(wall).unwrap().0,
        mesh,
        "the original mesh is back"
    );
    assert_eq!(
        app.world()
            .get::<MeshMaterial3d<StandardMaterial>>(wall)
            .unwrap()
            .0,
        material
    );
    assert!(app.world().get::<Look>(wall).is_none(), "no override left");
}

#[test]
fn the_density_ramp_waits_for_the_surfaces_when_the_view_is_on_before_they_load() {
    let mut app = app();
    app.insert_resource(SceneSurvey::new(
        points_near_the_start(),
        5.0,
        &Georef::local(),
    ));
    app.world_mut().resource_mut::<SurveyDisplay>().density = true;
    // Frames with nothing loaded yet.
    app.update();
    app.update();
    spawn_wall(&mut app);
    app.update();
    // The ramp comes from the wall's densities (about 0.6 points per m² near its start),
    // not from the empty frames before it.
    let full = app.world().resource::<DensityLegend>().full;
    assert!(full > 0.3 && full < 1.0, "ramp top {full}");
}
