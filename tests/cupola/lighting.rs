//! Headless ECS tests of the lighting plugin: MinimalPlugins + assets + the plugin, over a
//! model root with the hall's meshes as children, given the bundled lightmaps.

use super::root;
use bevy::pbr::Lightmap;
use bevy::prelude::*;
use cupola::lighting::{BakedLighting, ChooseLighting, LightingPlugin};
use cupola::scene::{CurrentScene, ModelInstanced, SceneLight, SceneModel};

/// The app, the model's root and its surfaces (one per hall node).
fn app() -> (App, Vec<Entity>) {
    let scene = cupola_core::io::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<Image>()
        .init_asset::<StandardMaterial>()
        .init_resource::<GlobalAmbientLight>()
        .add_plugins(LightingPlugin)
        .insert_resource(CurrentScene(scene));
    app.world_mut().spawn((
        DirectionalLight::default(),
        Transform::default(),
        SceneLight,
    ));
    app.world_mut().spawn((
        cupola::navigation::NavCamera::default(),
        Transform::default(),
    ));
    app.update();
    let hall = cupola_core::io::gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let model = app
        .world_mut()
        .spawn((
            SceneModel {
                index: 0,
                handle: Handle::default(),
                path: root().join("assets/neoria/hall.glb"),
                spawned: true,
            },
            Transform::default(),
        ))
        .id();
    let mut surfaces = Vec::new();
    for m in hall {
        let world = app.world_mut();
        let mesh = world
            .resource_mut::<Assets<Mesh>>()
            .add(cupola::scene::bevy_mesh(&m.mesh));
        let s = world.spawn((Mesh3d(mesh), Name::new(m.name))).id();
        world.entity_mut(model).add_child(s);
        surfaces.push(s);
    }
    app.world_mut().trigger(ModelInstanced { entity: model });
    app.update();
    (app, surfaces)
}

/// The texels (half floats, as bytes) of the image each surface's lightmap shows.
fn lightmap_bytes(app: &App, surfaces: &[Entity]) -> Vec<Vec<u8>> {
    let images = app.world().resource::<Assets<Image>>();
    surfaces
        .iter()
        .map(|s| {
            let l = app
                .world()
                .get::<Lightmap>(*s)
                .expect("every surface has a lightmap");
            images.get(&l.image).unwrap().data.clone().unwrap()
        })
        .collect()
}

fn choose(app: &mut App, preset: usize, baked: bool) {
    app.world_mut()
        .write_message(ChooseLighting { preset, baked });
    app.update();
    app.update();
}

fn sun_lights_lightmaps(app: &mut App) -> bool {
    let mut q = app.world_mut().query::<&DirectionalLight>();
    q.single(app.world())
        .unwrap()
        .affects_lightmapped_mesh_diffuse
}

#[test]
fn switching_preset_changes_the_lightmap_of_every_lightmapped_surface() {
    let (mut app, surfaces) = app();
    let names: Vec<String> = app
        .world()
        .resource::<CurrentScene>()
        .0
        .lighting
        .as_ref()
        .unwrap()
        .presets
        .iter()
        .map(|p| p.name.clone())
        .collect();
    assert_eq!(names, ["Morning", "Noon", "Evening", "Overcast"]);
    // The scene opens on its first preset, baked: every surface (each has lightmap
    // coordinates) carries the model's lightmap from the start.
    assert_eq!(
        app.world().resource::<BakedLighting>().choice,
        Some((0, true))
    );
    let morning = lightmap_bytes(&app, &surfaces);
    assert!(
        morning.iter().all(|b| b.iter().any(|&v| v != 0)),
        "a black lightmap"
    );
    assert!(
        !sun_lights_lightmaps(&mut app),
        "the sun lights baked diffuse twice"
    );
    let handles: Vec<Handle<Image>> = surfaces
        .iter()
        .map(|s| app.world().get::<Lightmap>(*s).unwrap().image.clone())
        .collect();
    for (i, _) in names.iter().enumerate().skip(1) {
        let before = lightmap_bytes(&app, &surfaces);
        choose(&mut app, i, true);
        let after = lightmap_bytes(&app, &surfaces);
        for (k, (a, b)) in before.iter().zip(&after).enumerate() {
            assert_ne!(a, b, "{}: surface {k}'s lightmap did not change", names[i]);
        }
        // The same image on the same component, its texels rewritten (bevy issue 20299).
        for (s, h) in surfaces.iter().zip(&handles) {
            assert_eq!(&app.world().get::<Lightmap>(*s).unwrap().image, h);
        }
        // The file's light, as E/π in half floats.
        let lighting = app
            .world()
            .resource::<CurrentScene>()
            .0
            .lighting
            .clone()
            .unwrap();
        let path = lighting.lightmap_path(
            &app.world().resource::<CurrentScene>().0.base_dir,
            &lighting.presets[i],
            std::path::Path::new("../assets/neoria/hall.glb"),
        );
        let file = cupola_core::lighting::files::read_lightmap(&path).unwrap();
        assert_eq!(after[0], cupola::lighting::lightmap_texels(&file));
    }
    // Noon has its own exposure on the camera.
    choose(&mut app, 1, true);
    let mut q = app.world_mut().query::<&bevy::camera::Exposure>();
    assert_eq!(q.single(app.world()).unwrap().ev100, 12.5);
    // Real time: the lightmaps black, the sun and the sky light the surfaces again.
    choose(&mut app, 1, false);
    assert!(
        lightmap_bytes(&app, &surfaces)
            .iter()
            .all(|b| b.chunks(8).all(|t| t[..6].iter().all(|&v| v == 0)))
    );
    assert!(sun_lights_lightmaps(&mut app));
    assert!(
        app.world()
            .resource::<GlobalAmbientLight>()
            .affects_lightmapped_meshes
    );
}

#[test]
fn l_steps_through_the_presets_and_shift_l_turns_to_real_time() {
    let (mut app, _) = app();
    app.init_resource::<ButtonInput<KeyCode>>();
    let press = |app: &mut App, keys: &[KeyCode]| {
        for k in keys {
            app.world_mut()
                .resource_mut::<ButtonInput<KeyCode>>()
                .press(*k);
        }
        app.update();
        let mut input = app.world_mut().resource_mut::<ButtonInput<KeyCode>>();
        input.release_all();
        input.clear();
        app.update();
    };
    let choice = |app: &App| app.world().resource::<BakedLighting>().choice;
    press(&mut app, &[KeyCode::KeyL]);
    assert_eq!(choice(&app), Some((1, true)));
    press(&mut app, &[KeyCode::ShiftLeft, KeyCode::KeyL]);
    assert_eq!(choice(&app), Some((1, false)));
    for _ in 0..3 {
        press(&mut app, &[KeyCode::KeyL]);
    }
    // Round the four presets, back to the first, still in real time.
    assert_eq!(choice(&app), Some((0, false)));
}
