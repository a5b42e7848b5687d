//! A scene's bake: every model's lightmap under one preset.
//!
//! The light is cast by the fabric as it stands today (every node shown at start; the
//! proposals a scene's hotspots hide do not shadow it). Every node of a model — proposals
//! included — has texels in the model's atlas, so a proposal shown later is lit too. Each
//! mesh bounces light with its own colour ([`crate::io::gltf::surface_colours`]). The
//! atlas's resolution follows the scene's texels per metre on the walls
//! ([`super::texels::atlas_metres`]).
//!
//! Limits: a proposal does not change the light round it (the floor under a rebuilt crown
//! keeps the sun that falls through today's gap).

use super::bake::{BakeOptions, BakeStats, Lightmap, Surface, bake};
use super::presets::LightingPreset;
use super::texels::{TexelMap, atlas_metres, rasterize};
use crate::geometry::bvh::Bvh;
use crate::geometry::mesh::Mesh;
use crate::io::scene::SceneDef;
use crate::progress::Progress;
use glam::Vec3;
use std::path::PathBuf;

/// One model's baked lightmap and where it belongs.
#[derive(Clone, Debug)]
pub struct ModelLightmap {
    /// The model's index in the scene.
    pub model: usize,
    pub path: PathBuf,
    pub lightmap: Lightmap,
    /// Share of the atlas's texels the charts cover.
    pub utilisation: f32,
    pub stats: BakeStats,
}

/// The largest lightmap side Cupola bakes.
pub const MAX_SIDE: u32 = 4096;

/// The lightmap side for an atlas `metres` across at `texels_per_metre` (a multiple of 4).
pub fn lightmap_side(metres: f32, texels_per_metre: f64) -> u32 {
    let side = (metres as f64 * texels_per_metre).ceil() as u32;
    side.clamp(16, MAX_SIDE).next_multiple_of(4)
}

/// Bakes every model of `scene` under `preset`. Progress runs from 0 to 1 over the models.
pub fn bake_scene(
    scene: &SceneDef,
    preset: &LightingPreset,
    options: &BakeOptions,
    progress: &Progress,
) -> Result<Vec<ModelLightmap>, String> {
    let lighting = scene
        .lighting
        .as_ref()
        .ok_or_else(|| format!("scene `{}` has no `lighting` to bake", scene.name))?;
    let lights = preset.lights(lighting.site, &scene.georeference)?;
    let hidden = scene.hidden_at_start();
    let mut models: Vec<Vec<(Mesh, Surface)>> = Vec::new();
    let mut occluders: Vec<(usize, usize)> = Vec::new();
    for (mi, m) in scene.models.iter().enumerate() {
        let path = scene.resolve(&m.path);
        let colours = crate::io::gltf::surface_colours(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let mut meshes = Vec::new();
        for named in scene.placed_model(m)? {
            let albedo = colours.get(&named.name).copied().unwrap_or([0.5; 3]);
            if !hidden.contains(&named.name) {
                occluders.push((mi, meshes.len()));
            }
            meshes.push((
                named.mesh,
                Surface {
                    albedo: Vec3::from(albedo),
                    emission: Vec3::ZERO,
                },
            ));
        }
        models.push(meshes);
    }
    let world: Vec<&Mesh> = occluders.iter().map(|&(m, i)| &models[m][i].0).collect();
    let surfaces: Vec<Surface> = occluders.iter().map(|&(m, i)| models[m][i].1).collect();
    let bvh = Bvh::build(&world);
    let mut out = Vec::new();
    let n = models.len() as f32;
    for (mi, meshes) in models.iter().enumerate() {
        if progress.is_cancelled() {
            return Err("the bake was cancelled".into());
        }
        let refs: Vec<&Mesh> = meshes.iter().map(|(m, _)| m).collect();
        let model_path = scene.resolve(&scene.models[mi].path);
        let Some(metres) = atlas_metres(&refs) else {
            return Err(format!(
                "{}: no mesh has lightmap coordinates (TEXCOORD_1)",
                model_path.display()
            ));
        };
        let side = lightmap_side(metres, lighting.texels_per_metre);
        let map: TexelMap = rasterize(&refs, side, side);
        let part = Progress::default();
        let (lightmap, stats) = std::thread::scope(|s| {
            let job = s.spawn(|| bake(&bvh, &surfaces, &map, &lights, options, &part));
            // Forward this model's share of the progress, and a cancel.
            while !job.is_finished() {
                if progress.is_cancelled() {
                    part.cancel();
                }
                progress.set((mi as f32 + part.fraction()) / n);
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
            job.join()
        })
        .map_err(|_| "the baker stopped on an internal error".to_owned())?
        .map_err(|e| e.to_string())?;
        out.push(ModelLightmap {
            model: mi,
            path: lighting.lightmap_path(&scene.base_dir, preset, &scene.models[mi].path),
            utilisation: map.utilisation(),
            lightmap,
            stats,
        });
    }
    progress.set(1.0);
    Ok(out)
}
