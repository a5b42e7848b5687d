//! Light a model brings itself: a Cornell box of Cupola's making whose only light is an
//! emissive panel under its ceiling, its coloured walls primitives of one node (as Bevy's
//! CornellBox.glb has them), baked against the panel's form factor and for the colour its
//! walls bleed; and a room lit by a `KHR_lights_punctual` lamp in its own file.

use super::corpus::{chunks, glb};
use super::own_uv1::direct_only;
use cupola_core::generate::{LitRoom, ROOM_ORIGIN};
use cupola_core::geometry::Mesh;
use cupola_core::io::gltf::write_glb;
use cupola_core::lighting::{BakeOptions, ModelLightmap, bake_scene, lightmapped_model, rasterize};
use cupola_core::progress::Progress;
use glam::Vec3;
use serde_json::Value;

/// The panel's luminance, cd/m².
const PANEL_CD_M2: f32 = 3000.0;

/// The glowing room with its back, red and green walls moved into one node of three
/// primitives (a material each), written into `dir` with a scene lit by nothing else.
fn glowing_scene(dir: &std::path::Path, room: &LitRoom) -> cupola_core::scene::SceneDef {
    let (mut json, bin) = chunks(&write_glb(&room.glowing(PANEL_CD_M2)));
    let node = |json: &Value, name: &str| {
        json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .position(|n| n["name"] == name)
            .unwrap()
    };
    let mesh_of = |json: &Value, name: &str| {
        json["nodes"][node(json, name)]["mesh"].as_u64().unwrap() as usize
    };
    let back = mesh_of(&json, "back_wall");
    for wall in ["red_wall", "green_wall"] {
        let m = mesh_of(&json, wall);
        let moved = json["meshes"][m]["primitives"].as_array().unwrap().clone();
        json["meshes"][back]["primitives"]
            .as_array_mut()
            .unwrap()
            .extend(moved);
        let n = node(&json, wall);
        json["nodes"][n].as_object_mut().unwrap().remove("mesh");
    }
    std::fs::write(dir.join("glowing.glb"), glb(&json, &bin)).unwrap();
    lit_by_itself(dir, "glowing.glb")
}

/// The lit room's glTF `json` given `KHR_lights_punctual` lights and the nodes that hold
/// them, as children of its root.
fn with_lights(json: &mut Value, lights: Value, nodes: Vec<Value>) {
    json["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual"]);
    json["extensions"] = serde_json::json!({ "KHR_lights_punctual": { "lights": lights } });
    let list = json["nodes"].as_array_mut().unwrap();
    let first = list.len();
    list.extend(nodes);
    let count = list.len();
    let root = list.iter().position(|n| n["name"] == "lit_room").unwrap();
    for k in first..count {
        json["nodes"][root]["children"]
            .as_array_mut()
            .unwrap()
            .push(k.into());
    }
}

/// A scene in `dir` of model file `model` alone, whose one preset lights nothing: what lights
/// it is what the model brings.
fn lit_by_itself(dir: &std::path::Path, model: &str) -> cupola_core::scene::SceneDef {
    let (e, n, h) = ROOM_ORIGIN;
    let scene = dir.join("lit_by_itself.ron");
    std::fs::write(
        &scene,
        format!(
            r#"(
    name: "Lit by itself",
    georeference: (crs: "local grid", origin: (e: {e}, n: {n}, h: {h})),
    models: [(path: "{model}")],
    lighting: (
        folder: "lightmaps",
        texels_per_metre: 8.0,
        presets: [(name: "Dark", sun: Off, lamps: [], exposure_ev100: 7.0)],
    ),
)"#
        ),
    )
    .unwrap();
    cupola_core::scene::load(&scene).unwrap()
}

/// The irradiance (lux, linear RGB) a lightmap holds round surface point `p` of `mesh`: the
/// mean of its texels within `radius` of it.
fn around(mesh: &Mesh, lm: &ModelLightmap, p: Vec3, radius: f32) -> Vec3 {
    let map = rasterize(&[mesh], lm.lightmap.width, lm.lightmap.height);
    let (mut sum, mut count) = (Vec3::ZERO, 0);
    for (i, t) in map.texels.iter().enumerate() {
        if let Some(t) = t
            && t.inside
            && t.position.distance(p) <= radius
        {
            sum += lm.lightmap.texels[i];
            count += 1;
        }
    }
    assert!(count > 0, "no texel within {radius} m of {p}");
    sum / count as f32
}

#[test]
fn an_emissive_panel_lights_the_floor_as_its_form_factor_says_and_the_walls_bleed_their_colour() {
    let dir = super::temp_dir("glow");
    let room = LitRoom {
        side_m: 4.0,
        lamp_cd: 0.0,
    };
    let scene = glowing_scene(dir.path(), &room);
    let tpm = 8.0;
    let model = lightmapped_model(&scene, &scene.models[0], tpm, &Progress::default()).unwrap();
    // The three walls of one node keep a material each.
    let walls: Vec<Option<usize>> = model
        .meshes
        .iter()
        .zip(&model.materials)
        .filter(|(m, _)| m.name == "back_wall")
        .map(|(_, k)| *k)
        .collect();
    assert_eq!(walls, [Some(0), Some(1), Some(2)]);
    let preset = &scene.lighting.as_ref().unwrap().presets[0];
    let direct = BakeOptions {
        samples: 1024,
        seed: 5,
        ..direct_only()
    };
    let baked = bake_scene(&scene, preset, &direct, &Progress::default()).unwrap();
    let lm = &baked[0];
    let mesh = |name: &str, material: usize| {
        let k = (0..model.meshes.len())
            .find(|&k| model.meshes[k].name == name && model.materials[k] == Some(material))
            .unwrap();
        &model.meshes[k].mesh
    };
    let s = room.side_m;
    // Nothing but the panel, seen straight: the floor's irradiance is π L F.
    for p in [
        Vec3::new(-0.25, 0.0, 0.25) * s,
        Vec3::new(0.3, 0.0, -0.3) * s,
    ] {
        let truth = room.panel_on_floor(PANEL_CD_M2 as f64, p);
        let got = around(mesh("floor", 0), lm, p, 0.2).y as f64;
        println!("floor at {p}: {got:.1} lux, form factor {truth:.1} lux");
        assert!(
            (got - truth).abs() < 0.06 * truth,
            "{got} lux at {p}, the form factor gives {truth}"
        );
    }
    // With the light that bounces, the white back wall takes the red wall's colour beside it
    // and the green's beside that, and the box each on its facing side.
    let bounced = BakeOptions {
        samples: 512,
        bounces: 3,
        ..direct
    };
    let baked = bake_scene(&scene, preset, &bounced, &Progress::default()).unwrap();
    let lm = &baked[0];
    let back = mesh("back_wall", 0);
    let by_red = around(back, lm, Vec3::new(-0.45, 0.4, -0.5) * s, 0.15);
    let by_green = around(back, lm, Vec3::new(0.45, 0.4, -0.5) * s, 0.15);
    let b = room.box_side();
    let the_box = mesh("box", 0);
    let box_red = around(the_box, lm, Vec3::new(-b / 2.0, b / 2.0, 0.0), 0.1);
    let box_green = around(the_box, lm, Vec3::new(b / 2.0, b / 2.0, 0.0), 0.1);
    println!("back wall by the red {by_red}, by the green {by_green}; box {box_red} / {box_green}");
    assert!(by_red.x > 1.15 * by_red.y, "{by_red}");
    assert!(by_green.y > 1.15 * by_green.x, "{by_green}");
    assert!(box_red.x > 1.15 * box_red.y && box_green.y > 1.15 * box_green.x);
}

#[test]
fn a_lamp_the_model_brings_lights_every_preset_by_the_inverse_square() {
    let dir = super::temp_dir("model-lamp");
    let room = LitRoom {
        side_m: 6.0,
        lamp_cd: 1500.0,
    };
    // The open room, a KHR_lights_punctual point light where the lit room's lamp hangs, and a
    // directional light shining level.
    let (mut json, bin) = chunks(&write_glb(&room.room()));
    let at = room.lamp();
    with_lights(
        &mut json,
        serde_json::json!([
            { "type": "point", "intensity": room.lamp_cd, "color": [1.0, 1.0, 1.0] },
            { "type": "directional", "intensity": 5000.0 },
        ]),
        vec![
            serde_json::json!({ "name": "lamp", "translation": [at.x, at.y, at.z],
                "extensions": { "KHR_lights_punctual": { "light": 0 } } }),
            serde_json::json!({ "name": "sun",
                "extensions": { "KHR_lights_punctual": { "light": 1 } } }),
        ],
    );
    let path = dir.path().join("room.glb");
    std::fs::write(&path, glb(&json, &bin)).unwrap();
    let (lights, directional) = cupola_core::io::gltf::model_lights(&path).unwrap();
    assert_eq!((lights.len(), directional.len()), (1, 1));
    // Its node unturned: the directional light travels along −Z, level, and so lights none
    // of the floor below.
    assert!(directional[0].direction.distance(Vec3::NEG_Z) < 1e-6);
    assert_eq!(directional[0].illuminance_lux, [5000.0; 3]);
    assert!(lights[0].position.distance(at) < 1e-5 && lights[0].spot.is_none());
    let scene = lit_by_itself(dir.path(), "room.glb");
    let preset = &scene.lighting.as_ref().unwrap().presets[0];
    let baked = bake_scene(&scene, preset, &direct_only(), &Progress::default()).unwrap();
    let model = lightmapped_model(&scene, &scene.models[0], 8.0, &Progress::default()).unwrap();
    let floor = model
        .lightmaps
        .iter()
        .position(|t| t.mesh.as_ref().is_some_and(|o| o.node == "floor"))
        .unwrap();
    let mesh = model.meshes_on(&model.lightmaps[floor])[0];
    let lm = baked
        .iter()
        .find(|b| b.mesh.as_ref().is_some_and(|o| o.node == "floor"))
        .unwrap();
    let lit = room.beside_shadow();
    let (got, truth) = (
        around(mesh, lm, lit, 0.1).y as f64,
        room.direct_on_floor(lit),
    );
    println!("floor lit by the model's lamp: {got:.2} lux, inverse square {truth:.2} lux");
    assert!((got - truth).abs() < 0.03 * truth, "{got} vs {truth}");
    let shade = around(mesh, lm, room.in_shadow(), 0.1).y as f64;
    assert!(shade < 0.01 * truth, "{shade} lux in the box's shadow");
}

#[test]
fn a_directional_light_the_model_brings_lights_the_floor_by_its_cosine_and_casts_shadows() {
    let dir = super::temp_dir("model-sun");
    let room = LitRoom {
        side_m: 6.0,
        lamp_cd: 1500.0,
    };
    // The open room (no roof) and a directional light of 8000 lux, its node turned to shine
    // down at 60° from the horizontal towards +X.
    let (mut json, bin) = chunks(&write_glb(&room.room()));
    // −Z turned to (cos 60°, −sin 60°, 0): about Y by −90°, then down by 60°.
    let way = Vec3::new(0.5, -(3.0f32).sqrt() / 2.0, 0.0);
    let q = glam::Quat::from_rotation_arc(Vec3::NEG_Z, way);
    with_lights(
        &mut json,
        serde_json::json!([
            { "type": "directional", "intensity": 8000.0, "color": [1.0, 0.9, 0.8] },
        ]),
        vec![
            serde_json::json!({ "name": "sun", "rotation": [q.x, q.y, q.z, q.w],
                "extensions": { "KHR_lights_punctual": { "light": 0 } } }),
        ],
    );
    let path = dir.path().join("room.glb");
    std::fs::write(&path, glb(&json, &bin)).unwrap();
    let (_, suns) = cupola_core::io::gltf::model_lights(&path).unwrap();
    assert!(
        suns[0].direction.distance(way) < 1e-5,
        "{:?}",
        suns[0].direction
    );
    let scene = lit_by_itself(dir.path(), "room.glb");
    let preset = &scene.lighting.as_ref().unwrap().presets[0];
    let baked = bake_scene(&scene, preset, &direct_only(), &Progress::default()).unwrap();
    let model = lightmapped_model(&scene, &scene.models[0], 8.0, &Progress::default()).unwrap();
    let on = |node: &str| {
        let k = model
            .lightmaps
            .iter()
            .position(|t| t.mesh.as_ref().is_some_and(|o| o.node == node))
            .unwrap();
        let lm = baked
            .iter()
            .find(|b| b.mesh.as_ref().is_some_and(|o| o.node == node))
            .unwrap();
        (model.meshes_on(&model.lightmaps[k])[0], lm)
    };
    let (floor, lm) = on("floor");
    // Well away from the box and the walls' shadows: E = 8000 · sin 60° (green channel 0.9).
    let s = room.side_m;
    let open = Vec3::new(0.3 * s, 0.0, 0.3 * s);
    let got = around(floor, lm, open, 0.1);
    let truth = 8000.0 * (3.0f32).sqrt() / 2.0;
    println!("floor under the model's directional light: {got} lux, truth {truth:.1} (× colour)");
    assert!((got.x - truth).abs() < 0.01 * truth, "{got}");
    assert!((got.y - 0.9 * truth).abs() < 0.01 * truth, "{got}");
    // Its shadow: the floor past the box's +X side, in the box's lee (which reaches
    // b / tan 60° beyond it), is dark.
    let b = room.box_side();
    let lee = Vec3::new(b / 2.0 + 0.3, 0.0, 0.0);
    let shade = around(floor, lm, lee, 0.1);
    assert!(shade.x < 0.02 * truth, "{shade} lux in the box's lee");
}

#[test]
fn an_emissive_texture_scales_the_panel_s_light_by_its_value() {
    let dir = super::temp_dir("glow-texture");
    let room = LitRoom {
        side_m: 4.0,
        lamp_cd: 0.0,
    };
    // The panel's emissive texture: a 2 × 2 image of sRGB 188 (linear 0.5029) beside the file.
    let (mut json, bin) = chunks(&write_glb(&room.glowing(PANEL_CD_M2)));
    image::RgbImage::from_pixel(2, 2, image::Rgb([188, 188, 188]))
        .save(dir.path().join("glow.png"))
        .unwrap();
    let push = |json: &mut Value, key: &str, item: Value| {
        if json.get(key).is_none() {
            json[key] = serde_json::json!([]);
        }
        let list = json[key].as_array_mut().unwrap();
        list.push(item);
        list.len() - 1
    };
    let image = push(
        &mut json,
        "images",
        serde_json::json!({ "uri": "glow.png" }),
    );
    let texture = push(
        &mut json,
        "textures",
        serde_json::json!({ "source": image }),
    );
    let panel = json["materials"]
        .as_array()
        .unwrap()
        .iter()
        .position(|m| m["name"] == "panel")
        .unwrap();
    json["materials"][panel]["emissiveTexture"] = serde_json::json!({ "index": texture });
    std::fs::write(dir.path().join("glowing.glb"), glb(&json, &bin)).unwrap();
    let scene = lit_by_itself(dir.path(), "glowing.glb");
    let preset = &scene.lighting.as_ref().unwrap().presets[0];
    let direct = BakeOptions {
        samples: 1024,
        seed: 5,
        ..direct_only()
    };
    let baked = bake_scene(&scene, preset, &direct, &Progress::default()).unwrap();
    let model = lightmapped_model(&scene, &scene.models[0], 8.0, &Progress::default()).unwrap();
    let k = (0..model.meshes.len())
        .find(|&k| model.meshes[k].name == "floor")
        .unwrap();
    // Clear of the box, as the untextured panel's test reads it.
    let p = Vec3::new(-0.25, 0.0, 0.25) * room.side_m;
    let got = around(&model.meshes[k].mesh, &baked[0], p, 0.2).y as f64;
    let truth = 0.5029 * room.panel_on_floor(PANEL_CD_M2 as f64, p);
    println!("floor under the textured panel: {got:.1} lux, 0.5029 × π L F = {truth:.1} lux");
    assert!((got - truth).abs() < 0.06 * truth, "{got} vs {truth}");
}

#[test]
fn a_point_cloud_in_a_lit_scene_takes_no_lightmap_and_stops_no_light() {
    let dir = super::temp_dir("glow-cloud");
    let room = LitRoom {
        side_m: 4.0,
        lamp_cd: 0.0,
    };
    let mut scene = glowing_scene(dir.path(), &room);
    let preset = scene.lighting.as_ref().unwrap().presets[0].clone();
    let options = BakeOptions {
        samples: 64,
        seed: 5,
        ..direct_only()
    };
    let alone = bake_scene(&scene, &preset, &options, &Progress::default()).unwrap();
    // A scan of a wall across the room's middle, in the scene's CRS, as a second model.
    let (e, n, h) = ROOM_ORIGIN;
    let points: Vec<glam::DVec3> = (0..2000)
        .map(|k| {
            glam::DVec3::new(
                e - 2.0 + (k % 50) as f64 * 0.08,
                n,
                h + (k / 50) as f64 * 0.08,
            )
        })
        .collect();
    // At a centimetre: the helper's offset is a GGRS87 one, far from the room's grid.
    super::clouds::write_las(&dir.path().join("scan.las"), &points, 0.01);
    let mut cloud = scene.models[0].clone();
    cloud.path = "scan.las".into();
    // The room's grid is near zero: the scan says its coordinates are the grid's.
    cloud.coordinates = Some(cupola_core::io::model::Coordinates::Crs);
    scene.models.push(cloud);
    assert!(scene.is_cloud(&scene.models[1]));
    let with = bake_scene(&scene, &preset, &options, &Progress::default()).unwrap();
    assert_eq!(with.len(), alone.len());
    assert!(with.iter().all(|lm| lm.model == 0));
    // The points stop no light: the same lightmaps, texel for texel.
    for (a, b) in alone.iter().zip(&with) {
        assert_eq!(a.lightmap.texels, b.lightmap.texels);
    }
}
