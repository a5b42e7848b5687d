//! Lightmap coordinates a model brings: meshes that each expect a lightmap of their own get
//! one, with the light and shadows they should have; a mesh whose charts overlap themselves
//! is unwrapped, with a warning naming it; the bundled models keep their one atlas.

use cupola_core::generate::LitRoom;
use cupola_core::geometry::Mesh;
use cupola_core::io::gltf::{primitives_from_bytes, write_glb};
use cupola_core::lighting::{
    BakeOptions, LightmapLayout, ModelLightmap, bake_scene, cached_unwrap, lightmap_side,
    lightmapped_model, rasterize, uv1_overlaps,
};
use cupola_core::progress::Progress;
use cupola_core::scene::SceneDef;
use glam::Vec3;
use std::path::Path;

/// The lit room and its pedestal written into `dir` with their scene, loaded.
pub fn room_scene(dir: &Path, room: &LitRoom, texels_per_metre: f64) -> SceneDef {
    std::fs::write(dir.join("room.glb"), write_glb(&room.room())).unwrap();
    std::fs::write(dir.join("pedestal.glb"), write_glb(&room.pedestal())).unwrap();
    let scene = dir.join("room.ron");
    std::fs::write(
        &scene,
        room.scene("room.glb", "pedestal.glb", texels_per_metre),
    )
    .unwrap();
    cupola_core::scene::load(&scene).unwrap()
}

/// The irradiance (green, lux) a lightmap holds at the texel nearest surface point `p` of
/// `mesh`, and how far that texel's point is from `p`.
fn at(mesh: &Mesh, lm: &ModelLightmap, p: Vec3) -> (f32, f32) {
    let map = rasterize(&[mesh], lm.lightmap.width, lm.lightmap.height);
    let (i, t) = map
        .texels
        .iter()
        .enumerate()
        .filter_map(|(i, t)| t.map(|t| (i, t)))
        .filter(|(_, t)| t.inside)
        .min_by(|a, b| {
            a.1.position
                .distance(p)
                .total_cmp(&b.1.position.distance(p))
        })
        .expect("texels");
    (lm.lightmap.texels[i].y, t.position.distance(p))
}

/// Direct light only, one path a texel, nothing smoothed: for known answers.
pub fn direct_only() -> BakeOptions {
    BakeOptions {
        samples: 1,
        bounces: 0,
        sun_samples: 1,
        seed: 3,
        denoise_radius: 0,
        dilate: 0,
    }
}

#[test]
fn meshes_that_each_fill_the_square_bake_on_lightmaps_of_their_own_with_the_box_s_shadow() {
    let dir = super::temp_dir("own-uv1");
    let room = LitRoom {
        side_m: 10.0,
        lamp_cd: 2000.0,
    };
    let tpm = 8.0;
    let scene = room_scene(dir.path(), &room, tpm);
    let model = lightmapped_model(&scene, &scene.models[0], tpm, &Progress::default()).unwrap();
    // Every object on the whole square: each gets its own lightmap, sized by its surface.
    let LightmapLayout::PerMesh { sizes } = &model.layout else {
        panic!("{:?}", model.layout)
    };
    let size_of = |name: &str| {
        sizes
            .iter()
            .find(|(o, _)| o.node == name && o.primitive.is_none())
            .map(|(_, s)| *s)
            .unwrap()
    };
    let mut names: Vec<&str> = sizes.iter().map(|(o, _)| o.node.as_str()).collect();
    names.sort();
    assert_eq!(
        names,
        ["back_wall", "box", "floor", "green_wall", "red_wall"]
    );
    assert_eq!(
        size_of("floor"),
        (80, 80),
        "the floor: 10 m at 8 texels a metre"
    );
    let box_side = lightmap_side(room.box_side() * 6f32.sqrt(), tpm);
    assert_eq!(size_of("box"), (box_side, box_side), "the box's six faces");
    assert!(model.layout.warning().is_none());
    let baked = bake_scene(
        &scene,
        &scene.lighting.as_ref().unwrap().presets[0],
        &direct_only(),
        &Progress::default(),
    )
    .unwrap();
    // One lightmap for each of the room's meshes (named after node, mesh and primitive),
    // one for the pedestal.
    let mut files: Vec<String> = baked
        .iter()
        .map(|m| m.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(
        files,
        [
            "pedestal.hdr",
            "room.back_wall.1.hdr",
            "room.box.4.hdr",
            "room.floor.0.hdr",
            "room.green_wall.3.hdr",
            "room.red_wall.2.hdr",
        ]
    );
    // A mesh's target and its bake, by node.
    let target = |name: &str| {
        let k = model
            .lightmaps
            .iter()
            .position(|t| t.mesh.as_ref().is_some_and(|m| m.node == name))
            .unwrap();
        (model.meshes_on(&model.lightmaps[k])[0], k)
    };
    let (floor_mesh, floor) = target("floor");
    let (box_mesh, on_box) = target("box");
    // Lit by the inverse square where the lamp sees the floor; nothing but the box's shadow
    // where it does not (direct light only). As one atlas, the floor's texels would hold
    // whatever mesh was drawn on them last.
    let (beside, off) = at(floor_mesh, &baked[floor], room.beside_shadow());
    assert!(off < 0.1, "{off} m from the point");
    let want = room.direct_on_floor(room.beside_shadow()) as f32;
    assert!(
        (beside - want).abs() < 0.03 * want,
        "beside the shadow {beside:.2} lux, by the inverse square {want:.2}"
    );
    let (shadow, _) = at(floor_mesh, &baked[floor], room.in_shadow());
    assert!(
        shadow < 0.01 * beside,
        "in the box's shadow {shadow:.3} lux, beside it {beside:.2}"
    );
    // The box's top, lit on its own lightmap.
    let top = Vec3::new(0.0, room.box_side(), 0.0);
    let (on_top, _) = at(box_mesh, &baked[on_box], top);
    let to = room.lamp() - top;
    let want = (room.lamp_cd * to.y as f64 / (to.length() as f64).powi(3)) as f32;
    assert!(
        (on_top - want).abs() < 0.03 * want,
        "the box's top {on_top:.2} lux, by the inverse square {want:.2}"
    );
    // With bounced light the shadow is lit by the room, and still far darker.
    let bounced = BakeOptions {
        samples: 64,
        bounces: 2,
        ..direct_only()
    };
    let lamp = &scene.lighting.as_ref().unwrap().presets[0];
    let baked = bake_scene(&scene, lamp, &bounced, &Progress::default()).unwrap();
    let (shadow, _) = at(floor_mesh, &baked[floor], room.in_shadow());
    let (beside, _) = at(floor_mesh, &baked[floor], room.beside_shadow());
    assert!(
        shadow > 0.01 * beside && shadow < 0.3 * beside,
        "with bounces: in the shadow {shadow:.2} lux, beside it {beside:.2}"
    );
}

#[test]
fn a_mesh_whose_charts_overlap_themselves_is_unwrapped_with_a_warning_that_names_it() {
    let dir = super::temp_dir("own-uv1-overlap");
    let room = LitRoom {
        side_m: 10.0,
        lamp_cd: 2000.0,
    };
    let tpm = 8.0;
    let scene = room_scene(dir.path(), &room, tpm);
    let folder = scene
        .lighting
        .as_ref()
        .unwrap()
        .lightmap_folder(&scene.base_dir);
    // An unwrap cached from the pedestal's own overlapping charts (as Cupola made it before
    // it looked for overlaps) is not taken for the one that sets them aside.
    let path = dir.path().join("pedestal.glb");
    let bytes = std::fs::read(&path).unwrap();
    let prims = primitives_from_bytes(&bytes, &path).unwrap();
    let (m, none) = (&scene.models[1], Progress::default());
    let stale = cached_unwrap(
        &path,
        &bytes,
        &prims,
        false,
        m.scale as f32,
        tpm,
        &folder,
        &none,
    );
    assert!(
        folder.join("pedestal.uv1").exists(),
        "{:?}",
        stale.map(|u| u.charts)
    );
    let model = lightmapped_model(&scene, &scene.models[1], tpm, &Progress::default()).unwrap();
    assert_eq!(
        model.layout,
        LightmapLayout::Unwrap {
            overlapping: vec!["pedestal".into()]
        }
    );
    let warning = model.layout.warning().unwrap();
    assert!(warning.contains("`pedestal`"), "{warning}");
    // Unwrapped afresh: six charts (one a face), none sharing a texel.
    let uv = model.unwrapped.as_ref().unwrap();
    assert!(uv.charts >= 6, "{} charts", uv.charts);
    let refs: Vec<&Mesh> = model.meshes.iter().map(|m| &m.mesh).collect();
    let overlaps = uv1_overlaps(&refs, uv.width.max(uv.height));
    assert_eq!(overlaps.within, [0], "{overlaps:?}");
    // The bake says so too, and lights its top.
    let lamp = &scene.lighting.as_ref().unwrap().presets[0];
    let baked = bake_scene(&scene, lamp, &direct_only(), &Progress::default()).unwrap();
    let pedestal = baked.iter().find(|m| m.model == 1).unwrap();
    assert_eq!(pedestal.warning.as_deref(), Some(warning.as_str()));
    assert!(pedestal.mesh.is_none());
    let top = Vec3::new(0.3, 0.1, -0.3) * room.side_m;
    let (lit, off) = at(&model.meshes[0].mesh, pedestal, top);
    assert!(
        off < 0.2 && lit > 1.0,
        "{lit} lux {off} m from the top's centre"
    );
    // The layout is kept beside the lightmaps, and read back.
    assert!(folder.join("pedestal.layout").exists());
    let again = lightmapped_model(&scene, &scene.models[1], tpm, &Progress::default()).unwrap();
    assert_eq!(again.layout, model.layout);
}

#[test]
fn the_bundled_hall_keeps_its_one_atlas_and_no_texel_of_it_is_shared() {
    // The reconstruction unrolls each reveal (jambs and head round the opening) into one
    // chart; the triangles that close the ring once spanned it back to its start, so every
    // texel of a reveal was held twice. They now end at the chart's far end.
    let scene = cupola_core::scene::load(&super::root().join("scenes/neoria.ron")).unwrap();
    let tpm = scene.lighting.as_ref().unwrap().texels_per_metre;
    let hall = lightmapped_model(&scene, &scene.models[0], tpm, &Progress::default()).unwrap();
    let LightmapLayout::Atlas { size } = hall.layout else {
        panic!("{:?}", hall.layout)
    };
    let refs: Vec<&Mesh> = hall.meshes.iter().map(|m| &m.mesh).collect();
    let o = uv1_overlaps(&refs, size.0);
    let shared: Vec<(&str, usize)> = o
        .within
        .iter()
        .enumerate()
        .filter(|(_, n)| **n > 0)
        .map(|(i, n)| (hall.meshes[i].name.as_str(), *n))
        .collect();
    assert!(
        shared.is_empty() && o.between.is_empty(),
        "{shared:?} {:?}",
        o.between
    );
    // The shipped lightmaps are baked on that atlas.
    for preset in ["noon", "evening"] {
        let path = format!("assets/neoria/lightmaps/{preset}/hall.hdr");
        let baked = cupola_core::lighting::lightmap_size(&super::root().join(path)).unwrap();
        assert_eq!(baked, size, "{preset}");
    }
    // The dome brings no UV1 at all: unwrapped, with nothing to warn of.
    let scene = cupola_core::scene::load(&super::root().join("scenes/pisa_dome.ron")).unwrap();
    let m = &scene.models[0];
    let prims = cupola_core::io::gltf::read_primitives(&scene.resolve(&m.path)).unwrap();
    let layout = cupola_core::lighting::layout_of(&prims, &scene.placement(m), tpm).unwrap();
    assert_eq!(
        layout,
        LightmapLayout::Unwrap {
            overlapping: Vec::new()
        }
    );
}
