//! A scene's bake: every model's lightmap under one preset.
//!
//! The light is cast by the fabric as it stands today (every node shown at start; the
//! proposals a scene's hotspots hide do not shadow it), or with one proposal built
//! ([`bake_scene_as`], [`lit_proposals`]: its own lightmaps beside today's, which the
//! walkthrough shows while that proposal is shown as built). Every node of a model —
//! proposals included — has texels in the model's atlas, so a proposal shown later is lit
//! too. Each mesh bounces light with its own colour and texture
//! ([`crate::io::gltf::surface_materials`]). The atlas's resolution follows the scene's
//! texels per metre on the walls
//! ([`super::texels::atlas_metres`]); a model without lightmap coordinates is unwrapped
//! first, at that density ([`lightmapped_model`]).
//!
//! Limits: one proposal at a time: with two shown as built, the walkthrough shows today's
//! light.

use super::bake::{AlbedoTexture, BakeOptions, BakeStats, Lightmap, LinearImage, Surface, bake};
use super::presets::LightingPreset;
use super::texels::{TexelMap, atlas_metres, rasterize};
use super::unwrap::{LightmapUv, brings_uv1, cached_unwrap, with_corner_uv1};
use crate::geometry::bvh::Bvh;
use crate::geometry::mesh::Mesh;
use crate::io::gltf::{node_meshes, primitives_from_bytes};
use crate::progress::Progress;
use crate::restoration::hotspots::{Alternative, Hotspot, Presentation};
use crate::scene::{ModelDef, SceneDef};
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
    /// How many charts Cupola unwrapped the model into, when not all of it brings UV1.
    pub unwrapped_charts: Option<u32>,
    pub stats: BakeStats,
}

pub use super::atlas::MAX_SIDE;

/// The lightmap side for an atlas `metres` across at `texels_per_metre` (a multiple of 4).
pub fn lightmap_side(metres: f32, texels_per_metre: f64) -> u32 {
    let side = (metres as f64 * texels_per_metre).ceil() as u32;
    side.clamp(16, MAX_SIDE).next_multiple_of(4)
}

/// Bakes every model of `scene` under `preset`, as it stands today. Progress runs from 0 to 1
/// over the models.
pub fn bake_scene(
    scene: &SceneDef,
    preset: &LightingPreset,
    options: &BakeOptions,
    progress: &Progress,
) -> Result<Vec<ModelLightmap>, String> {
    bake_scene_as(scene, preset, None, options, progress)
}

/// A proposal whose light is baked: hotspot `hotspot` (its index) in state `state` (its
/// alternative `state − 1`), every other hotspot as it is today.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Proposal {
    pub hotspot: usize,
    pub state: usize,
}

impl Proposal {
    /// Its hotspot and alternative in `scene`, if it names them.
    pub fn in_scene<'a>(&self, scene: &'a SceneDef) -> Option<(&'a Hotspot, &'a Alternative)> {
        let h = scene.hotspots.get(self.hotspot)?;
        Some((h, h.alternative(self.state)?))
    }
}

/// The proposals of `scene` that change the fabric the light falls on: the alternatives
/// shown as built ([`Presentation::AsBuilt`]) whose nodes differ from today's. A drawing
/// (red or see-through) is not built, so it keeps today's light.
pub fn lit_proposals(scene: &SceneDef) -> Vec<Proposal> {
    let mut out = Vec::new();
    for (h, hotspot) in scene.hotspots.iter().enumerate() {
        let today: std::collections::BTreeSet<&str> =
            hotspot.today.iter().map(String::as_str).collect();
        for (k, a) in hotspot.alternatives.iter().enumerate() {
            let nodes: std::collections::BTreeSet<&str> =
                a.nodes.iter().map(String::as_str).collect();
            if a.presentation == Presentation::AsBuilt && nodes != today {
                out.push(Proposal {
                    hotspot: h,
                    state: k + 1,
                });
            }
        }
    }
    out
}

/// Where model `model`'s lightmap under `preset` is, today or with `proposal`.
pub fn lightmap_path(
    scene: &SceneDef,
    preset: &LightingPreset,
    proposal: Option<Proposal>,
    model: usize,
) -> Option<PathBuf> {
    let lighting = scene.lighting.as_ref()?;
    let m = &scene.models.get(model)?.path;
    Some(match proposal {
        None => lighting.lightmap_path(&scene.base_dir, preset, m),
        Some(p) => {
            let (h, a) = p.in_scene(scene)?;
            lighting.proposal_lightmap_path(&scene.base_dir, preset, &h.id, &a.name, m)
        }
    })
}

/// [`bake_scene`] with `proposal` built (the light it casts and the light it stops), or
/// today's fabric for `None`.
pub fn bake_scene_as(
    scene: &SceneDef,
    preset: &LightingPreset,
    proposal: Option<Proposal>,
    options: &BakeOptions,
    progress: &Progress,
) -> Result<Vec<ModelLightmap>, String> {
    let lighting = scene
        .lighting
        .as_ref()
        .ok_or_else(|| format!("scene `{}` has no `lighting` to bake", scene.name))?;
    let lights = preset.lights(lighting.site, &scene.georeference)?;
    let mut hidden = scene.hidden_at_start();
    if let Some(p) = proposal {
        let hotspot = scene
            .hotspots
            .get(p.hotspot)
            .filter(|h| (1..=h.alternatives.len()).contains(&p.state))
            .ok_or_else(|| {
                format!(
                    "the scene has no proposal {} at hotspot {}",
                    p.state, p.hotspot
                )
            })?;
        for (node, shown) in hotspot.visibility(p.state) {
            if shown.is_some() {
                hidden.remove(node);
            } else {
                hidden.insert(node.to_owned());
            }
        }
    }
    let mut models: Vec<Vec<(Mesh, Surface)>> = Vec::new();
    let mut sizes = Vec::new();
    let mut occluders: Vec<(usize, usize)> = Vec::new();
    // Each texture in linear light once, for every surface it paints.
    let mut linear: Vec<(*const image::RgbImage, std::sync::Arc<LinearImage>)> = Vec::new();
    let n = scene.models.len() as f32;
    for (mi, m) in scene.models.iter().enumerate() {
        let path = scene.resolve(&m.path);
        let materials = crate::io::gltf::surface_materials(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        // Unwrapping takes the first tenth of a model's share of the progress.
        let lo = mi as f32 / n;
        let model = phase(progress, lo, 0.1 / n, |part| {
            lightmapped_model(scene, m, lighting.texels_per_metre, part)
        })?;
        sizes.push((model.size, model.unwrapped.map(|u| u.charts)));
        let mut meshes = Vec::new();
        for named in model.meshes {
            let surface = match materials.get(&named.name) {
                None => Surface::of(Vec3::splat(0.5)),
                Some(m) => Surface {
                    texture: m.texture.as_ref().and_then(|t| {
                        let key = std::sync::Arc::as_ptr(t);
                        let image = match linear.iter().find(|(k, _)| *k == key) {
                            Some((_, image)) => image.clone(),
                            None => {
                                let image = std::sync::Arc::new(LinearImage::from_srgb(t));
                                linear.push((key, image.clone()));
                                image
                            }
                        };
                        AlbedoTexture::new(image, &named.mesh)
                    }),
                    ..Surface::of(Vec3::from(m.base_colour))
                },
            };
            if !hidden.contains(&named.name) {
                occluders.push((mi, meshes.len()));
            }
            meshes.push((named.mesh, surface));
        }
        models.push(meshes);
    }
    let world: Vec<&Mesh> = occluders.iter().map(|&(m, i)| &models[m][i].0).collect();
    let surfaces: Vec<Surface> = occluders
        .iter()
        .map(|&(m, i)| models[m][i].1.clone())
        .collect();
    let bvh = Bvh::build(&world);
    let mut out = Vec::new();
    for (mi, meshes) in models.iter().enumerate() {
        let refs: Vec<&Mesh> = meshes.iter().map(|(m, _)| m).collect();
        let ((width, height), unwrapped_charts) = sizes[mi];
        let map: TexelMap = rasterize(&refs, width, height);
        let lo = (mi as f32 + 0.1) / n;
        let (lightmap, stats) = phase(progress, lo, 0.9 / n, |part| {
            bake(&bvh, &surfaces, &map, &lights, options, part).map_err(|e| e.to_string())
        })?;
        out.push(ModelLightmap {
            model: mi,
            path: lightmap_path(scene, preset, proposal, mi).expect("the scene's own model"),
            utilisation: map.utilisation(),
            unwrapped_charts,
            lightmap,
            stats,
        });
    }
    progress.set(1.0);
    Ok(out)
}

/// A model's meshes ready to bake, and the lightmap's size.
pub struct LightmappedModel {
    /// Every node's mesh placed in the scene, with UV1.
    pub meshes: Vec<crate::io::gltf::NamedMesh>,
    /// The lightmap's width and height in texels.
    pub size: (u32, u32),
    /// The unwrap, when the model brings no lightmap coordinates of its own.
    pub unwrapped: Option<LightmapUv>,
}

/// Model `m` of `scene` with its lightmap coordinates: its own `TEXCOORD_1`, on an atlas
/// sized by the texel density on its walls ([`atlas_metres`]), or else unwrapped
/// ([`super::unwrap`]) at `texels_per_metre`.
pub fn lightmapped_model(
    scene: &SceneDef,
    m: &ModelDef,
    texels_per_metre: f64,
    progress: &Progress,
) -> Result<LightmappedModel, String> {
    let path = scene.resolve(&m.path);
    let at = |e: String| format!("{}: {e}", path.display());
    let bytes = std::fs::read(&path).map_err(|e| at(e.to_string()))?;
    let prims = primitives_from_bytes(&bytes, &path).map_err(at)?;
    let placed = scene.placement(m);
    let place = |meshes: Vec<crate::io::gltf::NamedMesh>| {
        meshes
            .into_iter()
            .map(|n| crate::io::gltf::NamedMesh {
                mesh: n.mesh.transformed(&placed),
                name: n.name,
            })
            .collect::<Vec<_>>()
    };
    if brings_uv1(&prims) {
        let meshes = place(node_meshes(&prims, |_, p| shaded(p.mesh.clone())));
        let refs: Vec<&Mesh> = meshes.iter().map(|n| &n.mesh).collect();
        let metres = atlas_metres(&refs)
            .ok_or_else(|| at("its lightmap coordinates (TEXCOORD_1) cover no area".into()))?;
        let side = lightmap_side(metres, texels_per_metre);
        return Ok(LightmappedModel {
            meshes,
            size: (side, side),
            unwrapped: None,
        });
    }
    let folder = scene.lighting.as_ref().map_or_else(
        || scene.base_dir.clone(),
        |l| l.lightmap_folder(&scene.base_dir),
    );
    let uv = cached_unwrap(
        &path,
        &bytes,
        &prims,
        m.scale as f32,
        texels_per_metre,
        &folder,
        progress,
    )
    .map_err(at)?;
    let meshes = place(node_meshes(&prims, |i, p| {
        shaded(with_corner_uv1(&p.mesh, &uv.corners[i]).expect("one coordinate per corner"))
    }));
    Ok(LightmappedModel {
        meshes,
        size: (uv.width, uv.height),
        unwrapped: Some(uv),
    })
}

/// A mesh with normals: its own, or, as Bevy shows a primitive without them, flat ones (each
/// triangle's vertices its own).
fn shaded(mesh: Mesh) -> Mesh {
    let n = mesh.positions.len();
    if mesh.normals.len() == n {
        return mesh;
    }
    fn corners<T: Copy>(v: &[T], indices: &[u32], n: usize) -> Vec<T> {
        if v.len() == n {
            indices.iter().map(|&i| v[i as usize]).collect()
        } else {
            Vec::new()
        }
    }
    let mut flat = Mesh {
        positions: corners(&mesh.positions, &mesh.indices, n),
        normals: Vec::new(),
        uv0: corners(&mesh.uv0, &mesh.indices, n),
        uv1: corners(&mesh.uv1, &mesh.indices, n),
        indices: (0..mesh.indices.len() as u32).collect(),
    };
    flat.compute_normals();
    flat
}

/// Runs `work`, a phase of the bake, reporting as `span` of `progress` from `start` on (a
/// [`Progress::child`], so the phase sees a cancel of the bake); a panic in it is an error.
fn phase<T>(
    progress: &Progress,
    start: f32,
    span: f32,
    work: impl FnOnce(&Progress) -> Result<T, String>,
) -> Result<T, String> {
    if progress.is_cancelled() {
        return Err("the bake was cancelled".into());
    }
    let part = progress.child(start, span);
    part.set(0.0);
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&part)))
        .map_err(|_| "the baker stopped on an internal error".to_owned())?
}
