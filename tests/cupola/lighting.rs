//! Headless ECS tests of the lighting plugin: MinimalPlugins + assets + the plugin, over a
//! model root with the hall's meshes as children, given the bundled lightmaps.

use super::root;
use bevy::pbr::Lightmap;
use bevy::prelude::*;
use cupola::lighting::{BakedLighting, ChooseLighting, LightingPlugin};
use cupola::scene::{CurrentScene, ModelInstanced, SceneLight, SceneModel};

/// The app, the model's root and its surfaces (one per hall node).
fn app() -> (App, Vec<Entity>) {
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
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

/// The texels (half floats, as bytes) of lightmap image `image`.
fn image_bytes<'a>(app: &'a App, image: &Handle<Image>) -> &'a [u8] {
    let images = app.world().resource::<Assets<Image>>();
    images.get(image).unwrap().data.as_deref().unwrap()
}

/// The texels of the image each surface's lightmap shows.
fn lightmap_bytes(app: &App, surfaces: &[Entity]) -> Vec<Vec<u8>> {
    surfaces
        .iter()
        .map(|s| {
            let l = app
                .world()
                .get::<Lightmap>(*s)
                .expect("every surface has a lightmap");
            image_bytes(app, &l.image).to_vec()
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
        let file = cupola_core::lighting::read_lightmap(&path).unwrap();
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

#[path = "../../crates/cupola_core/tests/core/plain_hall.rs"]
mod plain_hall;

/// The hall as a user's model might come (see [`plain_hall`]), half its nodes without normals.
fn plain_hall_scene(dir: &std::path::Path) -> cupola_core::scene::SceneDef {
    plain_hall::plain_hall_scene(dir, true)
}

/// The scene and lighting plugins over Bevy's own glTF loader, headless, once the scene's
/// models have appeared.
fn gltf_app(scene: cupola_core::scene::SceneDef) -> App {
    use bevy::asset::{AssetPlugin, UnapprovedPathMode};
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            unapproved_path_mode: UnapprovedPathMode::Allow,
            ..default()
        },
        TransformPlugin,
    ))
    .init_asset::<Mesh>()
    .init_asset::<StandardMaterial>()
    .init_asset::<Image>()
    .init_asset::<bevy::mesh::skinning::SkinnedMeshInverseBindposes>()
    .init_resource::<GlobalAmbientLight>()
    .add_plugins((
        bevy::world_serialization::WorldSerializationPlugin,
        bevy::gltf::GltfPlugin::default(),
        cupola::scene::ScenePlugin,
        LightingPlugin,
    ))
    .insert_resource(CurrentScene(scene));
    app.finish();
    app.cleanup();
    let mut frames = 0;
    loop {
        app.update();
        let mut q = app.world_mut().query::<&SceneModel>();
        if q.iter(app.world()).all(|m| m.spawned) {
            break;
        }
        frames += 1;
        assert!(frames < 5000, "the model never appeared");
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    app.update();
    app
}

/// Every surface Bevy drew: its mesh, its node's name, and its lightmap's image.
fn drawn(app: &mut App) -> Vec<(Handle<Mesh>, String, Option<Handle<Image>>)> {
    let mut q = app
        .world_mut()
        .query::<(&Mesh3d, &ChildOf, Option<&Lightmap>)>();
    let found: Vec<_> = q
        .iter(app.world())
        .map(|(m, p, l)| (m.0.clone(), p.parent(), l.map(|l| l.image.clone())))
        .collect();
    found
        .into_iter()
        .map(|(m, p, l)| {
            let node = app.world().get::<Name>(p).unwrap().as_str().to_owned();
            (m, node, l)
        })
        .collect()
}

#[test]
fn a_model_without_lightmap_coordinates_everywhere_gets_the_bakes_unwrap_and_its_lightmap() {
    use bevy::mesh::{Indices, VertexAttributeValues};
    let dir = super::temp_dir("unwrap-app");
    let scene = plain_hall_scene(dir.path());
    // What `cupola bake` unwraps, and lightmaps of its size for every preset.
    let model = scene.resolve(&scene.models[0].path);
    let prims = cupola_core::io::gltf::read_primitives(&model).unwrap();
    let lighting = scene.lighting.clone().unwrap();
    let uv = cupola_core::lighting::unwrap(
        &prims,
        1.0,
        lighting.texels_per_metre,
        &cupola_core::progress::Progress::default(),
    )
    .unwrap();
    for p in &lighting.presets {
        let map = cupola_core::lighting::Lightmap {
            width: uv.width,
            height: uv.height,
            texels: vec![Vec3::new(2000.0, 1800.0, 1500.0); (uv.width * uv.height) as usize],
        };
        let path = lighting.lightmap_path(&scene.base_dir, p, &scene.models[0].path);
        cupola_core::lighting::write_lightmap(&path, &map).unwrap();
    }
    let mut app = gltf_app(scene);
    assert_eq!(app.world().resource::<BakedLighting>().message, None);
    // Every primitive Bevy drew has the unwrap's coordinates at each corner, and the lightmap.
    let found = drawn(&mut app);
    assert_eq!(found.len(), prims.len(), "one entity per primitive");
    let meshes = app.world().resource::<Assets<Mesh>>();
    for (handle, node, lightmap) in found {
        assert!(lightmap.is_some(), "`{node}` has no lightmap");
        let i = prims.iter().position(|p| p.entity_name() == node).unwrap();
        let mesh = meshes.get(&handle).unwrap();
        let Some(VertexAttributeValues::Float32x2(uv1)) = mesh.attribute(Mesh::ATTRIBUTE_UV_1)
        else {
            panic!("`{node}` has no UV1");
        };
        let Some(Indices::U32(indices)) = mesh.indices() else {
            panic!("`{node}` has no indices");
        };
        let corners: Vec<Vec2> = indices
            .iter()
            .map(|&v| Vec2::from(uv1[v as usize]))
            .collect();
        assert!(corners == uv.corners[i], "`{node}`: other coordinates");
        // Its triangles are those of the file, in order.
        let Some(VertexAttributeValues::Float32x3(p)) = mesh.attribute(Mesh::ATTRIBUTE_POSITION)
        else {
            panic!("positions");
        };
        let file = &prims[i].mesh;
        for (k, &v) in indices.iter().enumerate().step_by(97) {
            assert_eq!(
                Vec3::from(p[v as usize]),
                file.positions[file.indices[k] as usize]
            );
        }
    }
}

/// Bakes preset 0 quickly, today's light or `proposal`'s, in the background as the Bake
/// button does, and runs the app until the bake has ended and shows.
fn quick_bake(app: &mut App, proposal: Option<cupola_core::lighting::Proposal>) {
    app.world_mut().write_message(cupola::lighting::RunBake {
        preset: 0,
        options: cupola_core::lighting::BakeOptions {
            samples: 4,
            bounces: 0,
            sun_samples: 1,
            ..cupola_core::lighting::BakeOptions::draft()
        },
        proposal,
    });
    let mut frames = 0;
    loop {
        app.update();
        let status = app
            .world()
            .resource::<cupola::lighting::Bakes>()
            .run
            .status
            .clone();
        match status {
            cupola::tasks::RunStatus::Done => break,
            cupola::tasks::RunStatus::Failed(e) => panic!("the bake failed: {e}"),
            _ => {}
        }
        frames += 1;
        assert!(frames < 20_000, "the bake never ended");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    app.update();
    app.update();
}

#[test]
fn the_bake_button_bakes_the_light_of_the_proposal_built_and_shows_it() {
    use cupola_core::lighting::{Proposal, lightmap_path};
    let dir = super::temp_dir("proposal-bake");
    let mut app = gltf_app(plain_hall_scene(dir.path()));
    let n = app.world().resource::<CurrentScene>().0.hotspots.len();
    // The crown built in stone.
    let crown = Proposal {
        hotspot: 0,
        state: 2,
    };
    let mut choices = vec![0; n];
    choices[crown.hotspot] = crown.state;
    app.world_mut()
        .insert_resource(cupola::hotspots::HotspotStates {
            choices,
            open: None,
        });
    app.update();
    app.update();
    let lighting = app.world().resource::<BakedLighting>();
    assert_eq!(lighting.proposal_built(), Some(crown));
    assert_eq!(lighting.proposal, None, "its light is not baked yet");
    let built = lighting.proposal_built();
    quick_bake(&mut app, built);
    // The crown's light is written where `cupola bake --proposals` writes it, today's is not
    // touched, and the crown's shows.
    let scene = app.world().resource::<CurrentScene>().0.clone();
    let preset = &scene.lighting.as_ref().unwrap().presets[0];
    let path = |p| lightmap_path(&scene, preset, p, 0).unwrap();
    assert!(
        path(Some(crown)).exists(),
        "{}",
        path(Some(crown)).display()
    );
    assert!(!path(None).exists(), "today's light was baked instead");
    let lighting = app.world().resource::<BakedLighting>();
    assert_eq!(lighting.proposal, Some(crown));
    assert_eq!(lighting.baked_models, 1);
    assert_eq!(lighting.message, None);
    let baked = cupola_core::lighting::read_lightmap(&path(Some(crown))).unwrap();
    for (_, node, image) in drawn(&mut app) {
        assert_eq!(
            image_bytes(&app, image.as_ref().unwrap()),
            &cupola::lighting::lightmap_texels(&baked)[..],
            "`{node}` does not show the crown's light"
        );
    }
    // A state that is no built proposal is refused with a reason, and nothing is baked.
    app.world_mut().write_message(cupola::lighting::RunBake {
        preset: 0,
        options: cupola_core::lighting::BakeOptions::draft(),
        proposal: Some(Proposal {
            hotspot: 0,
            state: 1,
        }),
    });
    app.update();
    let bakes = app.world().resource::<cupola::lighting::Bakes>();
    assert!(!bakes.run.is_running());
    assert!(
        matches!(&bakes.run.status, cupola::tasks::RunStatus::Failed(e) if e.contains("no proposal built")),
        "{:?}",
        bakes.run.status
    );
}

#[test]
fn the_first_bake_of_a_scene_shows_without_reopening_it() {
    let dir = super::temp_dir("first-bake");
    let mut app = gltf_app(plain_hall_scene(dir.path()));
    // Nothing baked yet: every surface already has its (black) lightmap, and the user is told.
    let before = drawn(&mut app);
    assert!(
        before.iter().all(|(_, _, l)| l.is_some()),
        "a surface without lightmap"
    );
    let message = app.world().resource::<BakedLighting>().message.clone();
    assert!(
        message
            .as_deref()
            .is_some_and(|m| m.contains("not baked yet")),
        "{message:?}"
    );
    assert_eq!(app.world().resource::<BakedLighting>().baked_models, 0);
    // A quick bake of the preset shown, in the background.
    quick_bake(&mut app, None);
    let lighting = app.world().resource::<BakedLighting>();
    assert_eq!(lighting.message, None);
    assert_eq!(lighting.baked_models, 1);
    // The same images, now holding light, on the same surfaces.
    let after = drawn(&mut app);
    for ((_, node, was), (_, _, now)) in before.iter().zip(&after) {
        assert_eq!(was, now, "`{node}` has another lightmap");
        let data = image_bytes(&app, now.as_ref().unwrap());
        assert!(data.iter().any(|&b| b != 0), "`{node}`: a black lightmap");
    }
}

#[test]
fn the_sky_beyond_the_model_follows_the_preset() {
    let (mut app, _) = app();
    app.world_mut().insert_resource(ClearColor(Color::WHITE));
    // A night preset: no sun, no sky, a lamp.
    {
        let mut scene = app.world_mut().resource_mut::<CurrentScene>();
        let l = scene.0.lighting.as_mut().unwrap();
        let mut night = l.presets[1].clone();
        night.name = "Night".into();
        night.sun = cupola_core::lighting::SunDef::Off;
        night.sky = None;
        l.presets.push(night);
    }
    app.update();
    let sky = |app: &mut App, preset: usize| {
        choose(app, preset, false);
        app.world().resource::<ClearColor>().0.to_srgba()
    };
    let noon = sky(&mut app, 1);
    assert!(noon.blue > noon.red + 0.2, "noon {noon:?}");
    let overcast = sky(&mut app, 3);
    assert!(
        (overcast.blue - overcast.red).abs() < 0.1 && overcast.red > 0.5,
        "overcast {overcast:?}"
    );
    let night = sky(&mut app, 4);
    assert!(
        night.red.max(night.green).max(night.blue) < 0.1,
        "night {night:?}"
    );
}

#[test]
fn a_proposal_built_in_stone_shows_its_own_light_and_a_drawing_today_s() {
    let (mut app, surfaces) = app();
    let n = app.world().resource::<CurrentScene>().0.hotspots.len();
    app.world_mut()
        .insert_resource(cupola::hotspots::HotspotStates {
            choices: vec![0; n],
            open: None,
        });
    choose(&mut app, 0, true);
    let today = lightmap_bytes(&app, &surfaces)[0].clone();
    let scene = app.world().resource::<CurrentScene>().0.clone();
    let morning = &scene.lighting.as_ref().unwrap().presets[0];
    let file = |p: Option<cupola_core::lighting::Proposal>| {
        let path = cupola_core::lighting::lightmap_path(&scene, morning, p, 0).unwrap();
        cupola::lighting::lightmap_texels(&cupola_core::lighting::read_lightmap(&path).unwrap())
    };
    assert_eq!(today, file(None));
    let set = |app: &mut App, hotspot: usize, state: usize| {
        app.world_mut()
            .resource_mut::<cupola::hotspots::HotspotStates>()
            .choices[hotspot] = state;
        app.update();
        app.update();
    };
    // The crown in stone: every surface shows the light of the hall with its crown.
    let crown = cupola_core::lighting::Proposal {
        hotspot: 0,
        state: 2,
    };
    set(&mut app, 0, 2);
    let built = lightmap_bytes(&app, &surfaces);
    assert!(
        built.iter().all(|b| *b == file(Some(crown))),
        "not the crown's light"
    );
    assert_ne!(built[0], today);
    let lighting = app.world().resource::<BakedLighting>();
    assert_eq!(lighting.proposal, Some(crown));
    assert_eq!(lighting.message, None);
    // Drawn, it is not built: today's light.
    set(&mut app, 0, 1);
    assert_eq!(lightmap_bytes(&app, &surfaces)[0], today);
    assert_eq!(app.world().resource::<BakedLighting>().proposal, None);
    // Two built at once: today's light, and the user is told why.
    set(&mut app, 0, 2);
    set(&mut app, 1, 2);
    assert_eq!(lightmap_bytes(&app, &surfaces)[0], today);
    let message = app.world().resource::<BakedLighting>().message.clone();
    assert!(
        message
            .as_deref()
            .is_some_and(|m| m.contains("two proposals")),
        "{message:?}"
    );
}

#[test]
fn exposure_compensation_brightens_every_preset_by_its_stops() {
    let (mut app, _) = app();
    let ev = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&bevy::camera::Exposure, With<cupola::navigation::NavCamera>>();
        q.single(app.world()).unwrap().ev100
    };
    choose(&mut app, 1, true);
    let noon = ev(&mut app);
    app.world_mut()
        .write_message(cupola::lighting::CompensateExposure(2.5));
    app.update();
    assert_eq!(ev(&mut app), noon - 2.5);
    // It stays with the next preset, and is held within bounds.
    choose(&mut app, 2, true);
    let evening = app
        .world()
        .resource::<CurrentScene>()
        .0
        .lighting
        .as_ref()
        .unwrap()
        .presets[2]
        .exposure_ev100 as f32;
    assert_eq!(ev(&mut app), evening - 2.5);
    app.world_mut()
        .write_message(cupola::lighting::CompensateExposure(40.0));
    app.update();
    assert_eq!(ev(&mut app), evening - cupola::lighting::MAX_COMPENSATION);
}

/// The lit room (each object's UV1 over the whole square) and its pedestal (charts laid on
/// each other), written into `dir` with their scene.
fn lit_room_scene(
    dir: &std::path::Path,
    room: &cupola_core::generate::LitRoom,
) -> cupola_core::scene::SceneDef {
    use cupola_core::io::gltf::write_glb;
    std::fs::write(dir.join("room.glb"), write_glb(&room.room())).unwrap();
    std::fs::write(dir.join("pedestal.glb"), write_glb(&room.pedestal())).unwrap();
    let path = dir.join("room.ron");
    std::fs::write(&path, room.scene("room.glb", "pedestal.glb", 4.0)).unwrap();
    cupola_core::scene::load(&path).unwrap()
}

#[test]
fn meshes_that_each_fill_the_square_get_lightmaps_of_their_own_that_presets_fill() {
    use cupola_core::lighting::{lightmap_path, lightmapped_model, mesh_lightmap_path};
    let dir = super::temp_dir("per-mesh-app");
    let room = cupola_core::generate::LitRoom {
        side_m: 10.0,
        lamp_cd: 2000.0,
    };
    let scene = lit_room_scene(dir.path(), &room);
    let tpm = scene.lighting.as_ref().unwrap().texels_per_metre;
    let preset = &scene.lighting.as_ref().unwrap().presets[0];
    // As `cupola bake` writes them: each mesh's lightmap at its size, each of its own light.
    let mut want = std::collections::HashMap::new();
    let write = |path: &std::path::Path, size: (u32, u32), lux: f32| {
        let map = cupola_core::lighting::Lightmap {
            width: size.0,
            height: size.1,
            texels: vec![Vec3::splat(lux); (size.0 * size.1) as usize],
        };
        cupola_core::lighting::write_lightmap(path, &map).unwrap();
    };
    let progress = cupola_core::progress::Progress::default();
    let model = lightmapped_model(&scene, &scene.models[0], tpm, &progress).unwrap();
    let file = lightmap_path(&scene, preset, None, 0).unwrap();
    for (k, t) in model.lightmaps.iter().enumerate() {
        let key = t.mesh.clone().expect("a lightmap per mesh");
        let lux = 100.0 * (k + 1) as f32;
        write(&mesh_lightmap_path(&file, &key), t.size, lux);
        want.insert(key.node.clone(), lux);
    }
    let pedestal = lightmapped_model(&scene, &scene.models[1], tpm, &progress).unwrap();
    let file = lightmap_path(&scene, preset, None, 1).unwrap();
    write(&file, pedestal.lightmaps[0].size, 50.0);
    want.insert("pedestal".into(), 50.0);
    let mut app = gltf_app(scene);
    let lighting = app.world().resource::<BakedLighting>();
    assert_eq!(lighting.baked_models, 6, "{:?}", lighting.message);
    // The pedestal's charts overlap themselves: it is unwrapped, and the user is told.
    let message = lighting.message.clone().unwrap_or_default();
    assert!(message.contains("`pedestal`"), "{message}");
    // Every surface shows the light of its own mesh, each on an image of its own.
    let found = drawn(&mut app);
    assert_eq!(found.len(), 6);
    let mut images = std::collections::HashSet::new();
    for (_, node, lightmap) in found {
        let image = lightmap.unwrap_or_else(|| panic!("`{node}` has no lightmap"));
        let bytes = image_bytes(&app, &image);
        let shown = half::f16::from_le_bytes([bytes[0], bytes[1]]).to_f32() * std::f32::consts::PI;
        let lux = want[&node];
        assert!(
            (shown - lux).abs() < 0.01 * lux,
            "`{node}` shows {shown} lux, its lightmap {lux}"
        );
        images.insert(image.id());
    }
    assert_eq!(images.len(), 6, "two meshes share an image");
    // Real time: every image black.
    app.world_mut().write_message(ChooseLighting {
        preset: 0,
        baked: false,
    });
    app.update();
    for id in images {
        let images = app.world().resource::<Assets<Image>>();
        let bytes = images.get(id).unwrap().data.as_deref().unwrap();
        assert_eq!(half::f16::from_le_bytes([bytes[0], bytes[1]]).to_f32(), 0.0);
    }
}

#[test]
fn lamps_reach_across_a_hall_hundreds_of_metres_wide_and_model_lights_without_a_range_too() {
    let dir = super::temp_dir("lamp-reach");
    let room = cupola_core::generate::LitRoom {
        side_m: 500.0,
        lamp_cd: 6.25e6,
    };
    let scene = lit_room_scene(dir.path(), &room);
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<Image>()
        .init_resource::<GlobalAmbientLight>()
        .add_plugins(LightingPlugin)
        .insert_resource(CurrentScene(scene));
    app.world_mut().spawn((
        cupola::navigation::NavCamera::default(),
        Transform::default(),
    ));
    // Lights a model brought: one without a range (Bevy's loader gives it 20 m), one with.
    let bare = app
        .world_mut()
        .spawn(PointLight {
            intensity: 4.0 * std::f32::consts::PI * 6.25e6,
            range: 20.0,
            affects_lightmapped_mesh_diffuse: false,
            ..default()
        })
        .id();
    let ranged = app
        .world_mut()
        .spawn(SpotLight {
            range: 5.0,
            ..default()
        })
        .id();
    for _ in 0..3 {
        app.update();
    }
    // The room's far corner from the lamp, and Bevy's window (1 − (d/r)⁴)² there.
    let far = room.lamp().distance(Vec3::new(0.5, 0.0, 0.5) * room.side_m);
    let mut lamps = app
        .world_mut()
        .query_filtered::<&PointLight, With<cupola::lighting::PresetLamp>>();
    let lamp = lamps.single(app.world()).unwrap();
    let window = (1.0 - (far / lamp.range).powi(4)).powi(2);
    assert!(
        window > 0.98,
        "range {} m: the far corner, {far} m off, gets {window} of its light",
        lamp.range
    );
    let bare = app.world().get::<PointLight>(bare).unwrap();
    assert_eq!(bare.range, lamp.range, "the same lamp, the same reach");
    // Nothing baked yet: its diffuse light reaches lightmapped surfaces, as the preset's does.
    assert!(lamp.affects_lightmapped_mesh_diffuse && bare.affects_lightmapped_mesh_diffuse);
    assert_eq!(app.world().get::<SpotLight>(ranged).unwrap().range, 5.0);
}

/// The hall's surfaces as the collision world the meter casts through.
fn collide_with(app: &mut App, surfaces: &[Entity]) {
    let meshes: Vec<cupola_core::geometry::Mesh> = surfaces
        .iter()
        .map(|s| {
            let handle = &app.world().get::<Mesh3d>(*s).unwrap().0;
            let mesh = app.world().resource::<Assets<Mesh>>().get(handle).unwrap();
            cupola::scene::core_mesh(mesh).unwrap()
        })
        .collect();
    let refs: Vec<&cupola_core::geometry::Mesh> = meshes.iter().collect();
    app.insert_resource(cupola::scene::CollisionWorld {
        bvh: std::sync::Arc::new(cupola_core::geometry::Bvh::build(&refs)),
        entities: surfaces.to_vec(),
        clouds: Vec::new(),
    });
}

/// Puts the camera at the scene's viewpoint `name`.
fn stand_at(app: &mut App, name: &str) {
    let scene = &app.world().resource::<CurrentScene>().0;
    let vp = scene.viewpoint(name).unwrap().clone();
    let g = scene.georeference.clone();
    let mut q = app
        .world_mut()
        .query::<&mut cupola::navigation::NavCamera>();
    q.single_mut(app.world_mut())
        .unwrap()
        .look(g.to_local(vp.eye), g.to_local(vp.target));
}

/// Runs `secs` of the app's time in steps of 1/30 s.
fn run_for(app: &mut App, secs: f32) {
    for _ in 0..(secs * 30.0).round() as u32 {
        app.update();
    }
}

#[test]
fn auto_exposure_meters_the_sunlit_quay_and_the_dark_hall_and_adapts_like_an_eye() {
    use cupola::lighting::exposure::{CameraExposure, ExposureMode, LockExposure, SetExposure};
    let (mut app, surfaces) = app();
    app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
        std::time::Duration::from_secs_f32(1.0 / 30.0),
    ));
    choose(&mut app, 1, true);
    // Before the meter can read (no collision world yet): the preset's exposure.
    let exposure = |app: &App| app.world().resource::<CameraExposure>().clone();
    assert_eq!(exposure(&app).mode, ExposureMode::Auto);
    assert_eq!(exposure(&app).shown, Some(12.5));
    collide_with(&mut app, &surfaces);
    stand_at(&mut app, "quay");
    run_for(&mut app, 3.0);
    let quay = exposure(&app).metered.expect("the quay is metered");
    assert!(
        (exposure(&app).shown.unwrap() - quay).abs() < 0.05,
        "{:?}",
        exposure(&app)
    );
    // The camera shows it, less the compensation.
    app.world_mut()
        .write_message(cupola::lighting::CompensateExposure(1.0));
    app.update();
    let ev = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<&bevy::camera::Exposure, With<cupola::navigation::NavCamera>>();
        q.single(app.world()).unwrap().ev100
    };
    assert!((ev(&mut app) - (exposure(&app).shown.unwrap() - 1.0)).abs() < 1e-5);
    app.world_mut()
        .write_message(cupola::lighting::CompensateExposure(0.0));
    // Walk into the hall: the meter reads the shade at once, the eye follows over seconds.
    stand_at(&mut app, "west door");
    run_for(&mut app, 0.3);
    let hall = exposure(&app).metered.unwrap();
    println!("metered baked at noon: the quay EV {quay:.2}, the hall EV {hall:.2}");
    assert!(
        quay - hall > 2.0,
        "the hall meters {hall:.2}, the sunlit quay {quay:.2}"
    );
    let early = exposure(&app).shown.unwrap();
    assert!(
        early > hall + 1.0,
        "adapted too fast: {early:.2} → {hall:.2}"
    );
    run_for(&mut app, 2.7);
    let late = exposure(&app).shown.unwrap();
    assert!(
        (late - hall).abs() < 0.4,
        "not adapted in 3 s: {late:.2} → {hall:.2}"
    );
    // Locked, it holds while the meter goes on reading.
    app.world_mut().write_message(LockExposure(true));
    stand_at(&mut app, "quay");
    run_for(&mut app, 1.0);
    assert_eq!(exposure(&app).shown.unwrap(), late);
    assert!((exposure(&app).metered.unwrap() - quay).abs() < 0.05);
    // The preset's own exposure, wherever the camera stands.
    app.world_mut()
        .write_message(SetExposure(ExposureMode::Preset));
    run_for(&mut app, 0.1);
    assert_eq!(ev(&mut app), 12.5);
    assert!(!exposure(&app).locked);
}

#[test]
fn auto_exposure_meters_real_time_light_with_its_shadows() {
    use cupola::lighting::exposure::CameraExposure;
    let (mut app, surfaces) = app();
    app.insert_resource(bevy::time::TimeUpdateStrategy::ManualDuration(
        std::time::Duration::from_secs_f32(1.0 / 30.0),
    ));
    choose(&mut app, 1, false);
    collide_with(&mut app, &surfaces);
    // Real time: the lightmaps are black, so the meter reads Bevy's lights — the noon sun,
    // shadowed by the hall's roof, and the sky's even ambient light.
    let read = |app: &mut App, at: &str| {
        stand_at(app, at);
        for _ in 0..4 {
            app.update();
        }
        app.world().resource::<CameraExposure>().metered.unwrap()
    };
    let quay = read(&mut app, "quay");
    let hall = read(&mut app, "west door");
    println!("metered in real time: the quay EV {quay:.2}, the hall EV {hall:.2}");
    // Inside, the roof shades every metered point from the sun: the ambient light alone
    // (Bevy's even sky, the same indoors), which the sun outside adds to.
    let ambient = app.world().resource::<GlobalAmbientLight>().brightness;
    let alone = cupola_core::lighting::ev100_for(&[(1.0, ambient)]).unwrap();
    assert!(
        (hall - alone).abs() < 0.15,
        "the hall {hall:.2}, ambient alone {alone:.2}"
    );
    assert!(quay - hall > 0.8, "quay {quay:.2}, hall {hall:.2}");
}
