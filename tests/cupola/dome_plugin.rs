//! Headless ECS tests of the dome plugin: MinimalPlugins + assets + the plugin, on the demo
//! dome's shell and drum.

use bevy::prelude::*;
use cupola::dome::{
    CancelSegmentation, DomeAnalysis, DomeOverlay, DomePlugin, DomeView, RunSegmentation,
};
use cupola::look::{Look, LookLayer};
use cupola::tasks::RunStatus;
use cupola_core::generate::dome::{self, DomeSpec, Variant};

/// The app, the shell's entity and its mesh handle.
fn app() -> (App, Entity, Handle<Mesh>) {
    app_with(None)
}

/// [`app`], its surfaces painted with `fresco` (an RGBA8 sRGB image) where one is given.
pub fn app_with(fresco: Option<Image>) -> (App, Entity, Handle<Mesh>) {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .init_asset::<Image>()
        .add_plugins(DomePlugin);
    let spec = DomeSpec::default();
    let (drum, floor) = dome::drum_and_floor(&spec);
    let shell = dome::shell(&spec, Variant::Quads);
    let texture = fresco.map(|i| app.world_mut().resource_mut::<Assets<Image>>().add(i));
    let material = app
        .world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial {
            base_color_texture: texture,
            ..default()
        });
    let spawn = |app: &mut App, m: &cupola_core::geometry::Mesh| {
        let handle = app
            .world_mut()
            .resource_mut::<Assets<Mesh>>()
            .add(cupola::scene::bevy_mesh(m));
        let e = app
            .world_mut()
            .spawn((
                Mesh3d(handle.clone()),
                MeshMaterial3d(material.clone()),
                GlobalTransform::IDENTITY,
            ))
            .id();
        (e, handle)
    };
    spawn(&mut app, &drum);
    spawn(&mut app, &floor);
    let (e, handle) = spawn(&mut app, &shell);
    (app, e, handle)
}

/// Lets the scene settle for a frame, then asks for a segmentation and starts it.
pub fn request(app: &mut App) {
    app.update();
    app.world_mut().write_message(RunSegmentation);
    app.update();
}

/// Updates until the run ends; returns the frames that passed while it ran.
pub fn run_until_finished(app: &mut App) -> usize {
    update_while(app, "the segmentation", |w| {
        w.resource::<DomeAnalysis>().run.is_running()
    })
}

/// Updates while `busy` says a background job of `what` runs; returns the frames that
/// passed.
pub fn update_while(app: &mut App, what: &str, busy: impl Fn(&World) -> bool) -> usize {
    let mut frames = 0;
    while busy(app.world()) {
        app.update();
        frames += 1;
        std::thread::sleep(std::time::Duration::from_millis(2));
        assert!(frames < 20_000, "{what} never finished");
    }
    frames
}

#[test]
fn a_segmentation_finishes_in_the_background_while_frames_go_on() {
    let (mut app, shell, handle) = app();
    request(&mut app);
    assert!(app.world().resource::<DomeAnalysis>().run.is_running());
    assert_eq!(
        app.world().resource::<DomeAnalysis>().run.status,
        RunStatus::Running
    );
    let frames = run_until_finished(&mut app);
    // The work took many frames: it ran beside them, not inside one.
    assert!(frames > 3, "finished within {frames} frames");
    let analysis = app.world().resource::<DomeAnalysis>();
    assert_eq!(analysis.run.status, RunStatus::Done);
    let result = analysis.result.clone().expect("a result");
    assert_eq!(
        result.entity, shell,
        "the shell, the largest surface, was segmented"
    );
    let seg = &result.segmentation;
    assert_eq!(seg.sectors.len(), 8);
    assert!(seg.zones.len() >= 18, "{} zones", seg.zones.len());
    assert!(seg.zones.iter().all(|z| z.delta_max_mm <= seg.tolerance_mm));
    assert!(!seg.sign_change_lines.is_empty());

    // Export writes the zone file, the table and the images in the background.
    let dir = super::temp_dir("dome-export");
    let status = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    cupola::dome::export_zones(result.clone(), dir.path().to_path_buf(), status.clone());
    for _ in 0..3000 {
        if status.lock().unwrap().starts_with("wrote") {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        status.lock().unwrap().starts_with("wrote 8 files"),
        "{}",
        status.lock().unwrap()
    );
    assert!(dir.path().join("zones.csv").exists() && dir.path().join("zones_top.png").exists());

    // The zones view colours each triangle by its zone, and the fresco comes back after.
    app.world_mut().resource_mut::<DomeOverlay>().view = DomeView::Zones;
    app.update();
    let shown = app.world().get::<Mesh3d>(shell).unwrap().0.clone();
    assert_ne!(shown, handle);
    let look = app
        .world()
        .get::<Look>(shell)
        .expect("the look plugin keeps the fresco");
    assert_eq!(look.showing(), Some(LookLayer::DomeOverlay));
    assert_eq!(*look.original_mesh(), handle);
    let meshes = app.world().resource::<Assets<Mesh>>();
    let coloured = meshes.get(&shown).unwrap();
    let Some(bevy::mesh::VertexAttributeValues::Float32x4(colours)) =
        coloured.attribute(Mesh::ATTRIBUTE_COLOR)
    else {
        panic!("no vertex colours");
    };
    assert_eq!(colours.len(), 3 * seg.zone_of_face.len());
    let distinct: std::collections::HashSet<[u32; 4]> =
        colours.iter().map(|c| c.map(f32::to_bits)).collect();
    assert_eq!(distinct.len(), seg.zones.len(), "one colour per zone");
    app.world_mut().resource_mut::<DomeOverlay>().view = DomeView::Gaussian;
    app.update();
    let shown = app.world().get::<Mesh3d>(shell).unwrap().0.clone();
    let meshes = app.world().resource::<Assets<Mesh>>();
    assert_eq!(
        meshes.get(&shown).unwrap().count_vertices(),
        meshes.get(&handle).unwrap().count_vertices(),
        "the curvature map colours the shared vertices"
    );
    app.world_mut().resource_mut::<DomeOverlay>().view = DomeView::Surface;
    app.update();
    app.update();
    assert_eq!(app.world().get::<Mesh3d>(shell).unwrap().0, handle);
    assert!(app.world().get::<Look>(shell).is_none());
}

#[test]
fn the_principal_directions_are_fitted_and_drawn_on_request() {
    use cupola::dome::{DIRECTION_STROKES, DomeLines};
    let (mut app, _, _) = app();
    // The lines are retained gizmos: their assets, without a renderer.
    app.init_asset::<bevy::gizmos::GizmoAsset>();
    request(&mut app);
    run_until_finished(&mut app);
    let result = app
        .world()
        .resource::<DomeAnalysis>()
        .result
        .clone()
        .unwrap();
    let k = &result.segmentation.curvature;
    let fitted = k.dir1.iter().filter(|d| **d != Vec3::ZERO).count();
    assert!(
        fitted > 9 * k.dir1.len() / 10,
        "{fitted} of {}",
        k.dir1.len()
    );
    assert!(
        k.dir1
            .iter()
            .all(|d| *d == Vec3::ZERO || (d.length() - 1.0).abs() < 1e-4)
    );
    let lines = |app: &mut App| {
        app.update();
        app.world_mut()
            .query_filtered::<&Gizmo, With<DomeLines>>()
            .iter(app.world())
            .count()
    };
    // Contours and boundaries are line strips; the strokes are the only separate lines.
    let strokes = |app: &mut App| {
        let handles: Vec<Handle<bevy::gizmos::GizmoAsset>> = app
            .world_mut()
            .query_filtered::<&Gizmo, With<DomeLines>>()
            .iter(app.world())
            .map(|g| g.handle.clone())
            .collect();
        let assets = app.world().resource::<Assets<bevy::gizmos::GizmoAsset>>();
        handles
            .iter()
            .map(|h| assets.get(h).unwrap().list_positions.len() / 2)
            .sum::<usize>()
    };
    let without = lines(&mut app);
    assert_eq!(strokes(&mut app), 0);
    app.world_mut().resource_mut::<DomeOverlay>().directions = true;
    assert_eq!(
        lines(&mut app),
        without + 1,
        "one more set of lines: the strokes"
    );
    let drawn = strokes(&mut app);
    assert!(
        drawn > DIRECTION_STROKES / 3 && drawn < DIRECTION_STROKES * 6 / 5,
        "{drawn} strokes"
    );
    app.world_mut().resource_mut::<DomeOverlay>().directions = false;
    assert_eq!(lines(&mut app), without);
}

#[test]
fn the_density_view_and_the_dome_overlay_hand_the_surface_back_in_any_order() {
    use cupola::survey::{SceneSurvey, SurveyDisplay, SurveyPlugin};
    let (mut app, shell, own) = app();
    app.add_plugins(SurveyPlugin);
    let points: Vec<cupola_core::survey::SurveyPoint> = (0..12)
        .map(|k| cupola_core::survey::SurveyPoint {
            id: format!("P{k}"),
            position: cupola_core::georef::Enh::new(k as f64 - 6.0, 0.0, 4.0),
            code: "DOME".into(),
        })
        .collect();
    app.insert_resource(SceneSurvey::new(
        points,
        5.0,
        &cupola_core::georef::Georef::local(),
    ));
    let own_material = app
        .world()
        .get::<MeshMaterial3d<StandardMaterial>>(shell)
        .unwrap()
        .0
        .clone();
    request(&mut app);
    run_until_finished(&mut app);
    let mesh_of = |app: &App| app.world().get::<Mesh3d>(shell).unwrap().0.clone();
    let set = |app: &mut App, density: bool, view: DomeView| {
        app.world_mut().resource_mut::<SurveyDisplay>().density = density;
        app.world_mut().resource_mut::<DomeOverlay>().view = view;
        app.update();
        app.update();
    };
    let back_to_own = |app: &App| {
        assert_eq!(mesh_of(app), own, "the shell's own mesh");
        assert_eq!(
            app.world()
                .get::<MeshMaterial3d<StandardMaterial>>(shell)
                .unwrap()
                .0,
            own_material
        );
        assert!(app.world().get::<Look>(shell).is_none(), "no override left");
    };
    let layers = |app: &App| {
        let look = app.world().get::<Look>(shell).unwrap();
        (
            look.showing(),
            look.has(LookLayer::Density),
            look.has(LookLayer::DomeOverlay),
        )
    };

    // Density first, then the overlay over it: the overlay shows, the density waits under it.
    set(&mut app, true, DomeView::Surface);
    assert_ne!(mesh_of(&app), own);
    assert_eq!(layers(&app), (Some(LookLayer::Density), true, false));
    let density = mesh_of(&app);
    set(&mut app, true, DomeView::Gaussian);
    let gaussian = mesh_of(&app);
    assert_ne!(gaussian, density);
    assert_eq!(layers(&app), (Some(LookLayer::DomeOverlay), true, true));
    assert_eq!(
        *app.world().get::<Look>(shell).unwrap().original_mesh(),
        own
    );
    // Density off: the overlay stays; overlay off: the own look is back.
    set(&mut app, false, DomeView::Gaussian);
    assert_eq!(mesh_of(&app), gaussian);
    set(&mut app, false, DomeView::Surface);
    back_to_own(&app);

    // The overlay first: the density view colours everything, but the shell shows the
    // overlay until it hands the shell back, and then the density it kept under it.
    set(&mut app, false, DomeView::Zones);
    let zones = mesh_of(&app);
    set(&mut app, true, DomeView::Zones);
    assert_eq!(mesh_of(&app), zones);
    assert_eq!(layers(&app), (Some(LookLayer::DomeOverlay), true, true));
    let others = app
        .world_mut()
        .query::<&Look>()
        .iter(app.world())
        .filter(|l| l.showing() == Some(LookLayer::Density))
        .count();
    assert_eq!(others, 2, "the drum and the floor");
    set(&mut app, true, DomeView::Surface);
    assert_eq!(layers(&app), (Some(LookLayer::Density), true, false));
    assert_ne!(mesh_of(&app), own);
    set(&mut app, false, DomeView::Surface);
    back_to_own(&app);
}

#[test]
fn a_cancelled_segmentation_leaves_no_partial_result() {
    let (mut app, _, _) = app();
    request(&mut app);
    app.world_mut().write_message(CancelSegmentation);
    run_until_finished(&mut app);
    let analysis = app.world().resource::<DomeAnalysis>();
    assert_eq!(analysis.run.status, RunStatus::Cancelled);
    assert!(analysis.result.is_none());
    assert_eq!(analysis.generation, 0);

    // After a finished run, a cancelled one keeps the finished result as it was.
    app.world_mut().write_message(RunSegmentation);
    app.update();
    run_until_finished(&mut app);
    let first = app
        .world()
        .resource::<DomeAnalysis>()
        .result
        .clone()
        .unwrap();
    app.world_mut().resource_mut::<DomeAnalysis>().options.scale = 50.0;
    app.world_mut().write_message(RunSegmentation);
    app.update();
    app.world_mut().write_message(CancelSegmentation);
    run_until_finished(&mut app);
    let analysis = app.world().resource::<DomeAnalysis>();
    assert_eq!(analysis.run.status, RunStatus::Cancelled);
    assert!(std::sync::Arc::ptr_eq(
        analysis.result.as_ref().unwrap(),
        &first
    ));
    assert_eq!(analysis.generation, 1);
}

#[test]
fn a_scene_without_surfaces_reports_it() {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins(DomePlugin);
    app.world_mut().write_message(RunSegmentation);
    app.update();
    let analysis = app.world().resource::<DomeAnalysis>();
    assert!(matches!(analysis.run.status, RunStatus::Failed(_)));
    assert!(!analysis.run.is_running());
}

#[test]
fn a_scene_that_names_its_dome_has_it_segmented_once_loaded() {
    use cupola::dome::DomeSurface;
    use cupola::scene::{CurrentScene, SceneStatus};
    let (mut app, _, _) = app();
    // The largest surface is not the named one: a big floor beside a small named shell.
    let spec = DomeSpec::default();
    let small = dome::shell_with(&spec, Variant::Quads, 180, 50);
    let handle = app
        .world_mut()
        .resource_mut::<Assets<Mesh>>()
        .add(cupola::scene::bevy_mesh(&small));
    let node = app.world_mut().spawn(Name::new("dome_intrados")).id();
    let primitive = app
        .world_mut()
        .spawn((Mesh3d(handle), GlobalTransform::IDENTITY, ChildOf(node)))
        .id();
    let mut scene = cupola_core::scene::load(&super::root().join("scenes/pisa_dome.ron")).unwrap();
    scene.dome.as_mut().unwrap().scale = 200.0;
    app.insert_resource(CurrentScene(scene))
        .insert_resource(SceneStatus::Loading { ready: 0, total: 1 });
    app.update();
    assert!(
        !app.world().resource::<DomeAnalysis>().run.is_running(),
        "not before it is loaded"
    );
    app.insert_resource(SceneStatus::Ready {
        triangles: 1,
        points: 0,
    });
    app.update();
    assert!(app.world().get::<DomeSurface>(primitive).is_some());
    assert!(app.world().resource::<DomeAnalysis>().run.is_running());
    assert_eq!(app.world().resource::<DomeAnalysis>().options.scale, 200.0);
    run_until_finished(&mut app);
    let analysis = app.world().resource::<DomeAnalysis>();
    let result = analysis.result.as_ref().expect("a result");
    assert_eq!(
        result.entity, primitive,
        "the named node, not the largest mesh"
    );
    assert_eq!(result.name, "dome_intrados");
    assert_eq!(result.segmentation.options.scale, 200.0);
    // It runs once, not every frame.
    app.update();
    assert!(!app.world().resource::<DomeAnalysis>().run.is_running());
}

#[test]
fn a_dome_rebuilt_from_its_survey_is_segmented_in_place_of_the_scene_s_and_given_back() {
    use cupola::dome::DomeSurface;
    use cupola::reconstruction::{
        ReconstructedPart, ReconstructionPlugin, Reconstructions, RevertReconstruction,
        RunReconstruction,
    };
    use cupola::scene::{CurrentScene, SceneStatus};
    let dir = super::temp_dir("dome-reconstructed");
    let (mut app, _, _) = app();
    app.add_plugins(ReconstructionPlugin)
        .insert_resource(cupola::session::SessionDir(dir.path().to_owned()));
    // The scene's dome: a coarse shell under the node the survey's code names.
    let spec = DomeSpec::default();
    let shell = dome::shell_with(&spec, Variant::Quads, 180, 50);
    let handle = app
        .world_mut()
        .resource_mut::<Assets<Mesh>>()
        .add(cupola::scene::bevy_mesh(&shell));
    let node = app
        .world_mut()
        .spawn((Name::new("dome_intrados"), Visibility::Inherited))
        .id();
    let primitive = app
        .world_mut()
        .spawn((Mesh3d(handle), GlobalTransform::IDENTITY, ChildOf(node)))
        .id();
    let scene = cupola_core::scene::load(&super::root().join("scenes/pisa_dome.ron")).unwrap();
    app.insert_resource(CurrentScene(scene))
        .insert_resource(SceneStatus::Ready {
            triangles: 1,
            points: 0,
        });
    app.update();
    run_until_finished(&mut app);
    let first = app.world().resource::<DomeAnalysis>().generation;
    // The surveyed dome rebuilt and swapped in: segmented at once, in the scene's place.
    app.world_mut().write_message(RunReconstruction(
        super::root().join("assets/pisa/dome_survey.csv"),
    ));
    app.update();
    update_while(&mut app, "the reconstruction", |w| {
        w.resource::<Reconstructions>().run.is_running()
    });
    app.update();
    app.update();
    run_until_finished(&mut app);
    let status = app.world().resource::<Reconstructions>().run.status.clone();
    let analysis = app.world().resource::<DomeAnalysis>();
    assert!(
        analysis.generation > first,
        "{status:?} {:?}",
        analysis.run.status
    );
    let result = analysis.result.as_ref().expect("a result");
    assert_ne!(result.entity, primitive);
    assert!(
        app.world()
            .get::<ReconstructedPart>(result.entity)
            .is_some()
            && app.world().get::<DomeSurface>(result.entity).is_some(),
        "the reconstruction is the dome now"
    );
    assert!(!result.segmentation.zones.is_empty());
    // Put away: the scene's own dome again.
    app.world_mut().write_message(RevertReconstruction);
    app.update();
    app.update();
    run_until_finished(&mut app);
    let result = app
        .world()
        .resource::<DomeAnalysis>()
        .result
        .clone()
        .unwrap();
    assert_eq!(result.entity, primitive);
}
