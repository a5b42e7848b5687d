//! Lightmap coordinates for models that bring none: the unwrap gives every triangle its own
//! texels, at the scene's density, packed tight; it is the same every time; and a scene
//! whose model has no `TEXCOORD_1` bakes on it.

use cupola_core::generate::dome::{DomeSpec, Variant, shell_with};
use cupola_core::geometry::Mesh;
use cupola_core::io::gltf::{Primitive, read_primitives};
use cupola_core::lighting::rasterize;
use cupola_core::lighting::{LightmapUv, brings_uv1, unwrap, with_corner_uv1};
use cupola_core::progress::Progress;
use glam::{Mat4, Vec2};

fn primitive(node: &str, mut mesh: Mesh) -> Primitive {
    mesh.uv1.clear();
    Primitive {
        node: node.to_owned(),
        node_index: 0,
        mesh_index: 0,
        primitive: 0,
        mesh,
        world: Mat4::IDENTITY,
        material: None,
    }
}

/// Texels whose centre lies inside more than one triangle: charts overlapping.
fn overlapping_texels(mesh: &Mesh, width: u32, height: u32) -> usize {
    let mut claims = vec![0u8; (width * height) as usize];
    let size = Vec2::new(width as f32, height as f32);
    for t in mesh.indices.chunks_exact(3) {
        let uv = [t[0], t[1], t[2]].map(|i| mesh.uv1[i as usize] * size);
        let lo = uv[0].min(uv[1]).min(uv[2]).floor().max(Vec2::ZERO);
        let hi = uv[0].max(uv[1]).max(uv[2]).ceil().min(size);
        let det = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
        for y in lo.y as u32..hi.y as u32 {
            for x in lo.x as u32..hi.x as u32 {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let w = [
                    (uv[1] - c).perp_dot(uv[2] - c),
                    (uv[2] - c).perp_dot(uv[0] - c),
                    (uv[0] - c).perp_dot(uv[1] - c),
                ];
                // Strictly inside, so that a centre on a shared edge is not counted twice.
                if w.iter().all(|&w| w * det.signum() > 1e-4) {
                    claims[(y * width + x) as usize] += 1;
                }
            }
        }
    }
    claims.iter().filter(|&&c| c > 1).count()
}

pub(super) fn surface_area(mesh: &Mesh) -> f32 {
    (0..mesh.triangle_count())
        .map(|t| {
            let [a, b, c] = mesh.triangle(t);
            (b - a).cross(c - a).length() / 2.0
        })
        .sum()
}

fn uv_area(mesh: &Mesh, uv: &LightmapUv) -> f32 {
    let size = Vec2::new(uv.width as f32, uv.height as f32);
    mesh.indices
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| mesh.uv1[i as usize] * size);
            (b - a).perp_dot(c - a).abs() / 2.0
        })
        .sum()
}

#[test]
fn an_unwrapped_dome_gives_every_triangle_its_own_texels_on_three_fifths_of_the_atlas() {
    // The scene's density, on a grid coarse enough that every triangle spans texels.
    let dome = shell_with(&DomeSpec::default(), Variant::Quads, 96, 24);
    let prims = [primitive("dome", dome.clone())];
    assert!(!brings_uv1(&prims));
    let tpm = 8.0;
    let t0 = std::time::Instant::now();
    let uv = unwrap(&prims, 1.0, tpm, &Progress::default()).unwrap();
    println!("dome unwrapped in {:?}", t0.elapsed());
    let mesh = with_corner_uv1(&prims[0].mesh, &uv.corners[0]).unwrap();
    assert_eq!(mesh.triangle_count(), dome.triangle_count());
    assert!(
        mesh.uv1
            .iter()
            .all(|p| (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y))
    );
    // Seams split vertices; nothing else does.
    assert!(mesh.positions.len() > dome.positions.len());
    assert!(mesh.positions.len() < 2 * dome.positions.len());
    // At the scene's density: texels on the surface = area × density².
    let texels = uv_area(&mesh, &uv);
    let expected = surface_area(&mesh) * (tpm * tpm) as f32;
    assert!(
        (texels / expected - 1.0).abs() < 0.1,
        "{texels} texels where {expected} were asked for"
    );
    assert_eq!(overlapping_texels(&mesh, uv.width, uv.height), 0);
    let map = rasterize(&[&mesh], uv.width, uv.height);
    println!(
        "dome: {} charts, {}×{}, utilisation {:.3} (unwrapper) {:.3} (texels touched)",
        uv.charts,
        uv.width,
        uv.height,
        uv.utilisation,
        map.utilisation()
    );
    // Every triangle has texels.
    let mut lit = vec![false; mesh.triangle_count()];
    for t in map.texels.iter().flatten() {
        lit[t.triangle as usize] = true;
    }
    // Those of four texels or more, that is: smaller ones may lose every texel's centre to
    // their neighbours.
    let unlit: Vec<(usize, f32)> = (0..mesh.triangle_count())
        .filter(|&t| !lit[t])
        .map(|t| {
            let [a, b, c] = mesh.triangle(t);
            (t, (b - a).cross(c - a).length() / 2.0 * (tpm * tpm) as f32)
        })
        .filter(|&(_, texels)| texels >= 4.0)
        .collect();
    assert!(
        unlit.is_empty(),
        "{} triangles without texels, the first {:?}",
        unlit.len(),
        &unlit[..unlit.len().min(4)]
    );
    // The charts fill three fifths of the atlas or more: the four curved charts, 4 texels
    // apart on an atlas of about 200, leave room round them. xatlas, on the same mesh and
    // settings, fills half (the unwrap bench's anchor).
    assert!(
        uv.utilisation >= 0.6,
        "{:.3} of {}×{}",
        uv.utilisation,
        uv.width,
        uv.height
    );
}

#[test]
fn the_unwrap_is_the_same_on_one_thread_and_on_many() {
    let prims = [primitive(
        "dome",
        shell_with(&DomeSpec::default(), Variant::Irregular, 64, 24),
    )];
    let many = unwrap(&prims, 1.0, 6.0, &Progress::default()).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| unwrap(&prims, 1.0, 6.0, &Progress::default()).unwrap());
    assert!(many == one, "the unwrap differs with the number of threads");
    // A cancel stops it.
    let cancelled = Progress::default();
    cancelled.cancel();
    let e = unwrap(&prims, 1.0, 6.0, &cancelled).unwrap_err();
    assert!(e.contains("cancelled"), "{e}");
}

#[test]
fn a_model_without_lightmap_coordinates_everywhere_is_baked_on_its_unwrapped_atlas() {
    let dir = super::temp_dir("unwrap");
    let scene = super::plain_hall::plain_hall_scene(dir.path(), false);
    let model = scene.resolve(&scene.models[0].path);
    let prims = read_primitives(&model).unwrap();
    assert!(!brings_uv1(&prims));
    let lighting = scene.lighting.as_ref().unwrap();
    let noon = lighting.preset("Noon").unwrap();
    let options = cupola_core::lighting::BakeOptions {
        samples: 16,
        bounces: 1,
        sun_samples: 2,
        ..cupola_core::lighting::BakeOptions::draft()
    };
    let baked =
        cupola_core::lighting::bake_scene(&scene, noon, &options, &Progress::default()).unwrap();
    let main = baked
        .iter()
        .find(|b| scene.models[b.model].path.ends_with("plain.glb"))
        .unwrap();
    let charts = main.unwrapped_charts.expect("the model was unwrapped");
    let uv = unwrap(
        &prims,
        scene.models[main.model].scale as f32,
        lighting.texels_per_metre,
        &Progress::default(),
    )
    .unwrap();
    assert_eq!(charts, uv.charts);
    // The bake left its unwrap beside the lightmaps, for the walkthrough to read.
    let cache = cupola_core::lighting::cache_path(dir.path(), &model);
    let key = cupola_core::lighting::unwrap_key(
        &std::fs::read(&model).unwrap(),
        scene.models[main.model].scale as f32,
        lighting.texels_per_metre,
    );
    let corners: Vec<usize> = prims.iter().map(|p| p.mesh.indices.len()).collect();
    let kept =
        cupola_core::lighting::from_cache_bytes(&std::fs::read(&cache).unwrap(), key, &corners);
    assert!(
        kept.as_ref() == Some(&uv),
        "the cache differs from the unwrap"
    );
    assert_eq!(
        (main.lightmap.width, main.lightmap.height),
        (uv.width, uv.height)
    );
    println!(
        "hall with a third of its UV1: {charts} charts, {}×{}, utilisation {:.3} (unwrapper) {:.3} (texels)",
        uv.width, uv.height, uv.utilisation, main.utilisation
    );
    assert!(main.utilisation > 0.6, "{}", main.utilisation);
    // The sunlit quay and walls are lit: most covered texels have light.
    let lit = main
        .lightmap
        .texels
        .iter()
        .filter(|t| t.max_element() > 1.0)
        .count();
    assert!(
        lit as f32 > 0.5 * main.stats.texels as f32,
        "{lit} of {} texels lit",
        main.stats.texels
    );
}
