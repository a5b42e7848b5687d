//! Headless ECS tests of the reconstruction plugin: MinimalPlugins + assets + the plugin, with
//! two of the hall's nodes standing in for the loaded model.

use super::{root, temp_dir};
use bevy::prelude::*;
use cupola::reconstruction::{
    CancelReconstruction, ReconstructedPart, ReconstructionPlugin, Reconstructions,
    ReplacedByReconstruction, RevertReconstruction, RunReconstruction,
};
use cupola::scene::{CurrentScene, SceneStatus};
use cupola::session::SessionDir;
use cupola::survey::SceneSurvey;
use cupola::tasks::RunStatus;

/// The app, the node entity of `wall_east`, the material its surface had, and `quay`'s node.
fn app(session: &std::path::Path) -> (App, Entity, Handle<StandardMaterial>, Entity) {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins(ReconstructionPlugin)
        .insert_resource(SessionDir(session.to_owned()))
        .insert_resource(SceneStatus::Ready {
            triangles: 0,
            points: 0,
        });
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    app.insert_resource(CurrentScene(scene));
    let material = app
        .world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    let mut node = |name: &str| {
        let world = app.world_mut();
        let mesh = world.resource_mut::<Assets<Mesh>>().add(Cuboid::default());
        let surface = world
            .spawn((Mesh3d(mesh), MeshMaterial3d(material.clone())))
            .id();
        world
            .spawn((Name::new(name.to_owned()), Visibility::Inherited))
            .add_child(surface)
            .id()
    };
    let wall = node("wall_east");
    let quay = node("quay");
    (app, wall, material, quay)
}

fn run_until_done(app: &mut App) {
    let mut frames = 0;
    while app.world().resource::<Reconstructions>().run.is_running() {
        app.update();
        std::thread::sleep(std::time::Duration::from_millis(2));
        frames += 1;
        assert!(frames < 10_000, "the reconstruction never finished");
    }
    app.update();
}

fn parts(app: &mut App) -> Vec<(String, Handle<Mesh>, Handle<StandardMaterial>)> {
    let mut q = app.world_mut().query_filtered::<(
        &Name,
        &Mesh3d,
        &MeshMaterial3d<StandardMaterial>,
    ), With<ReconstructedPart>>();
    q.iter(app.world())
        .map(|(n, m, mat)| (n.to_string(), m.0.clone(), mat.0.clone()))
        .collect()
}

#[test]
fn a_survey_is_rebuilt_in_the_background_and_swapped_in_then_out() {
    let dir = temp_dir("reconstruction");
    let (mut app, wall, stone, quay) = app(dir.path());
    app.update();
    let csv = root().join("assets/neoria/survey.csv");
    app.world_mut()
        .write_message(RunReconstruction(csv.clone()));
    app.update();
    assert!(app.world().resource::<Reconstructions>().run.is_running());
    assert_eq!(
        app.world().resource::<Reconstructions>().run.status,
        RunStatus::Running
    );
    run_until_done(&mut app);
    let runs = app.world().resource::<Reconstructions>();
    assert_eq!(runs.run.status, RunStatus::Done);
    assert!(runs.shown);
    let last = runs.last.clone().unwrap();
    assert_eq!(last.model.points_used, last.points.len());
    let written = last.written.clone().expect("the model was written");
    assert!(written.starts_with(dir.path()) && written.exists());
    // One entity per reconstructed node; the wall keeps its material; the old wall is hidden,
    // the quay (not surveyed) untouched.
    let made = parts(&mut app);
    assert_eq!(made.len(), last.model.nodes.len());
    let (_, mesh, material) = made.iter().find(|p| p.0 == "wall_east").unwrap();
    assert_eq!(material, &stone);
    let tris = app
        .world()
        .resource::<Assets<Mesh>>()
        .get(mesh)
        .unwrap()
        .indices()
        .unwrap()
        .len()
        / 3;
    let want = last
        .model
        .nodes
        .iter()
        .find(|n| n.name == "wall_east")
        .unwrap();
    assert_eq!(tris, want.mesh.triangle_count());
    assert_eq!(
        app.world().get::<Visibility>(wall),
        Some(&Visibility::Hidden)
    );
    assert!(app.world().get::<ReplacedByReconstruction>(wall).is_some());
    assert_eq!(
        app.world().get::<Visibility>(quay),
        Some(&Visibility::Inherited)
    );
    // The markers are the CSV's points; the collision world is rebuilt.
    assert_eq!(
        app.world().resource::<SceneSurvey>().points.len(),
        last.points.len()
    );
    assert_eq!(
        *app.world().resource::<SceneStatus>(),
        SceneStatus::BuildingCollision
    );
    // Back to the scene's own model.
    app.world_mut().write_message(RevertReconstruction);
    app.update();
    app.update();
    assert!(parts(&mut app).is_empty());
    assert_eq!(
        app.world().get::<Visibility>(wall),
        Some(&Visibility::Inherited)
    );
    assert!(app.world().get::<ReplacedByReconstruction>(wall).is_none());
    assert!(!app.world().resource::<Reconstructions>().shown);
    // Swapped in again, then another scene opens: the reconstruction goes with the old one.
    *app.world_mut().resource_mut::<SceneStatus>() = SceneStatus::Ready {
        triangles: 0,
        points: 0,
    };
    app.world_mut().write_message(RunReconstruction(csv));
    app.update();
    run_until_done(&mut app);
    assert!(!parts(&mut app).is_empty());
    let other = cupola_core::scene::load(&root().join("scenes/pisa_dome.ron")).unwrap();
    app.insert_resource(CurrentScene(other));
    app.update();
    app.update();
    assert!(parts(&mut app).is_empty());
    assert!(!app.world().resource::<Reconstructions>().shown);
    assert!(app.world().resource::<Reconstructions>().last.is_none());
}

#[test]
fn a_run_asked_for_before_the_scene_is_ready_says_so() {
    let dir = temp_dir("reconstruction-early");
    let (mut app, _, _, _) = app(dir.path());
    *app.world_mut().resource_mut::<SceneStatus>() = SceneStatus::Loading { ready: 0, total: 1 };
    app.update();
    app.world_mut()
        .write_message(RunReconstruction(root().join("assets/neoria/survey.csv")));
    app.update();
    let runs = app.world().resource::<Reconstructions>();
    assert!(!runs.run.is_running());
    assert!(
        matches!(&runs.run.status, RunStatus::Failed(e) if e.contains("ready")),
        "{:?}",
        runs.run.status
    );
}

#[test]
fn a_cancelled_or_failed_run_changes_nothing() {
    let dir = temp_dir("reconstruction-cancel");
    let (mut app, wall, _, _) = app(dir.path());
    app.update();
    app.world_mut()
        .write_message(RunReconstruction(root().join("assets/neoria/survey.csv")));
    app.update();
    app.world_mut().write_message(CancelReconstruction);
    app.update();
    for _ in 0..20 {
        app.update();
    }
    assert_eq!(
        app.world().resource::<Reconstructions>().run.status,
        RunStatus::Cancelled
    );
    assert!(parts(&mut app).is_empty());
    assert_eq!(
        app.world().get::<Visibility>(wall),
        Some(&Visibility::Inherited)
    );
    // A bad row: the run fails, naming the file and the line.
    let bad = dir.path().join("bad.csv");
    std::fs::write(
        &bad,
        "id,E,N,H,code\nP1,502130,3929240,1,WALL_A_IN\nP2,5021x0,3929240,1,WALL_A_IN\n",
    )
    .unwrap();
    app.world_mut()
        .write_message(RunReconstruction(bad.clone()));
    app.update();
    run_until_done(&mut app);
    match &app.world().resource::<Reconstructions>().run.status {
        RunStatus::Failed(e) => assert!(e.contains("bad.csv:3") && e.contains("column `E`"), "{e}"),
        other => panic!("{other:?}"),
    }
    assert!(parts(&mut app).is_empty());
}
