//! Headless ECS tests of the development plugin: MinimalPlugins + assets + the dome and
//! development plugins, on the demo dome's shell (painted with a small fresco, or not).

use super::dome_plugin::{app_with, request, run_until_finished, update_while};
use bevy::prelude::*;
use cupola::dome::development::{
    CancelDevelopment, DevelopmentHover, DevelopmentPlugin, Developments, RunDevelopment,
};
use cupola::tasks::RunStatus;
use glam::DVec3;

/// A 64 × 32 fresco in two colours, RGBA8 sRGB.
fn fresco() -> Image {
    let (w, h) = (64u32, 32u32);
    let data: Vec<u8> = (0..w * h)
        .flat_map(|i| {
            if (i % w) < w / 2 {
                [200, 40, 30, 255]
            } else {
                [30, 60, 200, 255]
            }
        })
        .collect();
    Image::new(
        bevy::render::render_resource::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        bevy::render::render_resource::TextureDimension::D2,
        data,
        bevy::render::render_resource::TextureFormat::Rgba8UnormSrgb,
        bevy::asset::RenderAssetUsages::default(),
    )
}

/// Updates until the development ends; returns the frames that passed while it ran.
fn develop_until_finished(app: &mut App) -> usize {
    update_while(app, "the development", |w| {
        w.resource::<Developments>().run.is_running()
    })
}

#[test]
fn the_dome_develops_in_the_background_and_each_view_finds_the_others_point() {
    let (mut app, shell, _) = app_with(Some(fresco()));
    app.add_plugins(DevelopmentPlugin);
    // Nothing to develop before a segmentation: said so.
    app.update();
    app.world_mut().write_message(RunDevelopment);
    app.update();
    assert_eq!(
        app.world().resource::<Developments>().run.status,
        RunStatus::Failed("segment the dome first".into())
    );
    request(&mut app);
    run_until_finished(&mut app);
    app.world_mut().write_message(RunDevelopment);
    app.update();
    assert!(app.world().resource::<Developments>().run.is_running());
    let frames = develop_until_finished(&mut app);
    assert!(frames > 1, "finished within {frames} frames");
    let developments = app.world().resource::<Developments>();
    assert_eq!(developments.run.status, RunStatus::Done);
    let result = developments.result.clone().expect("a development");
    assert_eq!(result.surface.entities, vec![shell]);
    let dev = &result.development;
    let segmentation = &app
        .world()
        .resource::<cupola::dome::DomeAnalysis>()
        .result
        .clone()
        .unwrap()
        .segmentation;
    assert_eq!(dev.islands.len(), segmentation.zones.len());
    assert!(
        dev.worst_boundary_error() < 0.002,
        "{}",
        dev.worst_boundary_error()
    );
    // Within the budget, as `cupola develop` makes it: the dome's first segmentation leaves
    // zones of the lowest tier stretched past 10 %, so the loop divides their cells, and the
    // dome's analysis takes the zones developed (the table above) in place of its own.
    let budget = result.budget;
    assert_eq!((budget.side_m, budget.distortion), (0.02, 0.10));
    assert!(dev.islands.iter().all(|i| !budget.missed_by(i)));
    assert!(result.rounds.len() >= 2, "{:?}", result.rounds);
    assert!(!result.rounds[0].misses.is_empty());
    assert!(result.rounds[0].zones < segmentation.zones.len());
    assert_eq!(
        result.rounds.last().unwrap().zones,
        segmentation.zones.len()
    );
    assert!(result.divided.is_none(), "handed over");
    let generation = app
        .world()
        .resource::<cupola::dome::DomeAnalysis>()
        .generation;
    assert_eq!(result.of_segmentation, Some(generation));
    let said = cupola::dome::development_window::rounds_text(&result);
    assert!(
        said.contains("budget of 20.0 mm on a side and 10.0 % on an edge")
            && said.contains(&format!(
                "in {} rounds: {} zones, then ",
                result.rounds.len(),
                result.rounds[0].zones
            )),
        "{said}"
    );
    // The development of the zones it handed over is not stale.
    app.update();
    assert!(app.world().resource::<Developments>().result.is_some());
    // The collage on screen shows the fresco: both of its colours, and white paper.
    assert!(result.textured);
    let (w, h, bytes) = &result.image;
    assert_eq!(bytes.len(), (*w * *h * 3) as usize);
    let has = |c: [u8; 3]| {
        bytes.chunks_exact(3).any(|p| {
            p.iter()
                .zip(c)
                .all(|(a, b)| (*a as i32 - b as i32).abs() < 12)
        })
    };
    assert!(has([200, 40, 30]) && has([30, 60, 200]) && has([255, 255, 255]));

    // A point of the development marks its point of the dome, and back.
    let island = &dev.islands[3];
    let t = island.mesh.triangles.len() / 2;
    let w3 = DVec3::new(0.3, 0.3, 0.4);
    let on_drawing = result.layout.on_drawing(3, island.to_plane(t, w3)).unwrap();
    let on_dome = DevelopmentHover::dome_point(&result, on_drawing).unwrap();
    assert!(on_dome.as_dvec3().distance(island.to_dome(t, w3)) < 1e-4);
    let back = DevelopmentHover::plan_point(&result, on_dome).unwrap();
    assert!(back.distance(on_drawing) < 1e-3, "{back} {on_drawing}");
    // Off the islands, nothing.
    assert!(DevelopmentHover::dome_point(&result, glam::DVec2::new(-5.0, -5.0)).is_none());

    // Measuring on the development reads true metres within a zone.
    let a = result.layout.on_drawing(3, island.to_plane(0, w3)).unwrap();
    let text = cupola::dome::development_window::measurement_text(&result, &[a, on_drawing]);
    assert!(
        text.contains(&format!(
            "{:.3} m on the development",
            a.distance(on_drawing)
        )),
        "{text}"
    );
    let other = result
        .layout
        .on_drawing(5, dev.islands[5].to_plane(0, w3))
        .unwrap();
    let text = cupola::dome::development_window::measurement_text(&result, &[a, other]);
    assert!(text.contains("different zones"), "{text}");

    // Export: the report, the model, the collage and every zone's sheet, in the background.
    let dir = super::temp_dir("development-export");
    let status = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let print = cupola_core::dome::development::Print {
        scale: 100.0,
        dpi: 50.0,
    };
    cupola::dome::development::export_development(
        result.clone(),
        cupola::dome::development::Export {
            print,
            paper: cupola_core::dome::development::Paper::A4,
            source: "the demo dome".into(),
        },
        dir.path().to_path_buf(),
        status.clone(),
    );
    for _ in 0..6000 {
        if status.lock().unwrap().starts_with("wrote") {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    let said = status.lock().unwrap().clone();
    assert_eq!(
        said,
        format!(
            "wrote {} files to {}",
            7 + dev.islands.len(),
            dir.path().display()
        )
    );
    for file in [
        "development.md",
        "collage.png",
        "development.pdf",
        "development.dxf",
    ] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
    let pdf = std::fs::read(dir.path().join("development.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-") && pdf.ends_with(b"%%EOF"));
}

#[test]
fn a_cancelled_development_keeps_the_last_result_and_a_new_segmentation_drops_it() {
    let (mut app, _, _) = app_with(None);
    app.add_plugins(DevelopmentPlugin);
    request(&mut app);
    run_until_finished(&mut app);
    // Edges may stretch by 20 % here: the dome's own segmentation meets that at once, and
    // stays the dome's.
    app.world_mut()
        .resource_mut::<Developments>()
        .max_distortion = Some(0.2);
    let segmented = app
        .world()
        .resource::<cupola::dome::DomeAnalysis>()
        .generation;
    app.world_mut().write_message(RunDevelopment);
    app.update();
    develop_until_finished(&mut app);
    let first = app
        .world()
        .resource::<Developments>()
        .result
        .clone()
        .unwrap();
    assert_eq!(first.rounds.len(), 1);
    assert_eq!(first.budget.distortion, 0.2);
    assert_eq!(first.of_segmentation, Some(segmented));
    assert_eq!(
        app.world()
            .resource::<cupola::dome::DomeAnalysis>()
            .generation,
        segmented
    );
    // Without a fresco in memory the zones show in their colours.
    assert!(!first.textured);
    // Run again and cancel at once: nothing partial, the first result stays.
    app.world_mut().write_message(RunDevelopment);
    app.update();
    app.world_mut().write_message(CancelDevelopment);
    app.update();
    develop_until_finished(&mut app);
    let developments = app.world().resource::<Developments>();
    assert_eq!(developments.run.status, RunStatus::Cancelled);
    assert!(std::sync::Arc::ptr_eq(
        developments.result.as_ref().unwrap(),
        &first
    ));
    // Export without a fresco says why it cannot print.
    let status = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    let print = cupola_core::dome::development::Print {
        scale: 100.0,
        dpi: 50.0,
    };
    let dir = super::temp_dir("development-no-fresco");
    cupola::dome::development::export_development(
        first.clone(),
        cupola::dome::development::Export {
            print,
            paper: Default::default(),
            source: "the demo dome".into(),
        },
        dir.path().to_path_buf(),
        status.clone(),
    );
    assert!(
        status.lock().unwrap().contains("no fresco"),
        "{}",
        status.lock().unwrap()
    );
    // A new segmentation makes the development stale: dropped, and the marks with it.
    app.world_mut().resource_mut::<DevelopmentHover>().on_dome = Some(Vec3::ONE);
    request(&mut app);
    run_until_finished(&mut app);
    app.update();
    let developments = app.world().resource::<Developments>();
    assert!(developments.result.is_none());
    assert_eq!(
        *app.world().resource::<DevelopmentHover>(),
        DevelopmentHover::default()
    );
}

/// The dome and development plugins with one surface, `mesh` named `name`, in the
/// scene's local frame, and the Neoria scene (whose `develop` names its vault).
fn app_with_surface(
    name: &str,
    mesh: &cupola_core::geometry::Mesh,
) -> (App, Entity, cupola_core::scene::SceneDef) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = cupola_core::scene::load(&root.join("scenes/neoria.ron")).unwrap();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .init_asset::<Image>()
        .add_plugins((cupola::dome::DomePlugin, DevelopmentPlugin));
    let handle = app
        .world_mut()
        .resource_mut::<Assets<Mesh>>()
        .add(cupola::scene::bevy_mesh(mesh));
    let e = app
        .world_mut()
        .spawn((
            Name::new(name.to_owned()),
            Mesh3d(handle),
            GlobalTransform::IDENTITY,
        ))
        .id();
    (app, e, scene)
}

#[test]
fn the_scene_s_vault_develops_web_by_web_without_a_segmentation() {
    use cupola::dome::development::SurfaceKind;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = cupola_core::scene::load(&root.join("scenes/neoria.ron")).unwrap();
    let model = cupola_core::io::gltf::check_model(&scene.resolve(&scene.models[0].path)).unwrap();
    let vault = model.meshes.iter().find(|m| m.name == "vault").unwrap();
    let (mut app, e, mut scene) = app_with_surface("vault", &vault.mesh);
    // A surface the scene names but does not hold: said so.
    let mut missing = scene.clone();
    missing.develop.as_mut().unwrap().node = "nothing".into();
    app.insert_resource(cupola::scene::CurrentScene(missing));
    app.update();
    app.world_mut().write_message(RunDevelopment);
    app.update();
    assert_eq!(
        app.world().resource::<Developments>().run.status,
        RunStatus::Failed("no surface named `nothing` in the scene".into())
    );
    scene.develop.as_mut().unwrap().scale = 50.0;
    app.insert_resource(cupola::scene::CurrentScene(scene));
    app.update();
    app.world_mut().write_message(RunDevelopment);
    app.update();
    assert!(app.world().resource::<Developments>().run.is_running());
    develop_until_finished(&mut app);
    let developments = app.world().resource::<Developments>();
    assert_eq!(developments.run.status, RunStatus::Done);
    let result = developments.result.clone().expect("a development");
    assert_eq!(result.surface.entities, vec![e]);
    assert_eq!(result.surface.scale, 50.0);
    assert_eq!(
        result.surface.kind,
        SurfaceKind::Vault {
            webs: 1,
            unrolled: 1
        }
    );
    let dev = &result.development;
    assert_eq!(dev.islands.len(), 1);
    assert!(dev.worst_side_error() <= 0.01, "{}", dev.worst_side_error());
    assert!(dev.islands.iter().all(|i| i.check.is_clean()));
    // The collage on screen: the 50 m × 15.7 m of the intrados, with no fresco in memory.
    assert!(!result.textured);
    let size = dev.islands[0].size_m;
    assert!(
        (size.x - 50.0).abs() < 0.05 && (size.y - 15.7).abs() < 0.05,
        "{size:?}"
    );
    // A point of the vault and its place on the development find each other.
    let p = Vec3::new(0.0, 12.0, -10.0);
    let on_plan = DevelopmentHover::plan_point(&result, p).expect("the crown is developed");
    let back = DevelopmentHover::dome_point(&result, on_plan).unwrap();
    assert!(back.distance(p) < 0.05, "{back} for {p}");
}

#[test]
fn the_scene_s_conical_roof_unrolls_whole_and_exactly_within_the_budget_set() {
    use cupola::dome::development::SurfaceKind;
    let (mut app, e, mut scene) = app_with_surface("roof", &super::cli::conical_roof());
    scene.develop.as_mut().unwrap().node = "roof".into();
    app.insert_resource(cupola::scene::CurrentScene(scene));
    // A budget of its own: 2 mm on a side, 5 % on an edge.
    {
        let mut developments = app.world_mut().resource_mut::<Developments>();
        developments.max_error_m = Some(0.002);
        developments.max_distortion = Some(0.05);
    }
    app.update();
    app.world_mut().write_message(RunDevelopment);
    app.update();
    develop_until_finished(&mut app);
    let developments = app.world().resource::<Developments>();
    assert_eq!(developments.run.status, RunStatus::Done);
    let result = developments.result.clone().expect("a development");
    assert_eq!(result.surface.entities, vec![e]);
    assert_eq!(
        result.surface.kind,
        SurfaceKind::Cone {
            shape: "a cone, half-angle 22.6°, apex at 12.00 m".into()
        }
    );
    assert_eq!(
        (result.budget.side_m, result.budget.distortion),
        (0.002, 0.05)
    );
    assert_eq!(result.rounds.len(), 1);
    // One zone, its sides kept: the generator where it is cut, 6.5 m, and the rim, the
    // mesh's polygon of 180 chords.
    let dev = &result.development;
    assert_eq!(dev.islands.len(), 1);
    let lengths = &dev.islands[0].lengths;
    let rim = 2.0 * 180.0 * 5.0 * (std::f64::consts::PI / 180.0).sin();
    assert!(
        (lengths.la - 6.5).abs() < 1e-3 && (lengths.ld - rim).abs() < 1e-3,
        "{lengths:?}"
    );
    // Zero within numerical noise on all four sides.
    assert!(dev.worst_side_error() < 1e-4, "{lengths:?}");
    assert!(dev.islands[0].check.is_clean());
    let said = cupola::dome::development_window::rounds_text(&result);
    assert!(
        said.contains("budget of 2.0 mm on a side and 5.0 % on an edge, in one round"),
        "{said}"
    );
}
