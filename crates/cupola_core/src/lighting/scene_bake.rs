//! A scene's bake: every model's lightmap under one preset.
//!
//! The light is cast by the fabric as it stands today (every node shown at start; the
//! proposals a scene's hotspots hide do not shadow it), or with one proposal built
//! ([`bake_scene_as`], [`lit_proposals`]: its own lightmaps beside today's, which the
//! walkthrough shows while that proposal is shown as built). Every node of a model —
//! proposals included — has texels in the model's atlas, so a proposal shown later is lit
//! too. Each primitive bounces light with its own material's colour and texture, and one
//! that glows (`emissiveFactor` × `KHR_materials_emissive_strength` × its emissive texture,
//! in cd/m² as Bevy shows it) lights its surroundings ([`crate::io::gltf::surface_materials`]); the point and spot
//! and directional lights a model brings (`KHR_lights_punctual`,
//! [`crate::io::gltf::model_lights`]) light every preset. The atlas's resolution follows the scene's
//! texels per metre on the walls
//! ([`super::texels::atlas_metres`]); a model whose meshes' own charts lie on each other
//! gets a lightmap per mesh, and a model without lightmap coordinates (or whose meshes'
//! charts overlap themselves) is unwrapped first, at that density ([`lightmapped_model`],
//! [`super::own_uv1`]).
//!
//! Limits: one proposal at a time: with two shown as built, the walkthrough shows today's
//! light.

use super::bake::{
    AlbedoTexture, BakeOptions, BakeStats, Lightmap, LinearImage, PointLight, SunLight, Surface,
    bake,
};
use super::own_uv1::{
    LightmapLayout, LightmapOwner, cached_layout, mesh_lightmap_path, primitive_key,
};
use super::presets::LightingPreset;
use super::texels::{TexelMap, rasterize};
use super::unwrap::{LightmapUv, cached_unwrap, with_corner_uv1};
use crate::geometry::bvh::Bvh;
use crate::geometry::mesh::Mesh;
use crate::io::gltf::{Primitive, primitives_from_bytes};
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
    /// The mesh whose lightmap it is, where the model has one per mesh.
    pub mesh: Option<LightmapOwner>,
    pub path: PathBuf,
    pub lightmap: Lightmap,
    /// Share of the atlas's texels the charts cover.
    pub utilisation: f32,
    /// How many charts Cupola unwrapped the model into, when it is unwrapped.
    pub unwrapped_charts: Option<u32>,
    /// What the user should know of the model's lightmap coordinates (its first lightmap
    /// only): [`LightmapLayout::warning`].
    pub warning: Option<String>,
    pub stats: BakeStats,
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
    let mut lights = preset.lights(lighting.site, &scene.georeference)?;
    // The lamps the models bring light every preset, as they do in real time.
    for m in scene.surface_models() {
        let path = scene.model_file(m)?;
        let placed = scene.placement(m);
        let (brought, suns) =
            crate::io::gltf::model_lights(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        lights.directional.extend(suns.iter().map(|s| {
            SunLight {
                to_sun: -placed
                    .transform_vector3(s.direction)
                    .normalize_or(Vec3::NEG_Y),
                illuminance: Vec3::from(s.illuminance_lux),
                angular_radius: 0.0,
            }
        }));
        lights.points.extend(brought.iter().map(|l| PointLight {
            position: placed.transform_point3(l.position),
            intensity: Vec3::from(l.intensity_cd),
            spot: l.spot.map(|(inner, outer)| {
                let axis = placed
                    .transform_vector3(l.direction)
                    .normalize_or(Vec3::NEG_Y);
                (axis, inner, outer)
            }),
        }));
    }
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
    let mut layouts = Vec::new();
    let mut occluders: Vec<(usize, usize)> = Vec::new();
    // Each texture in linear light once, for every surface it paints.
    let mut linear: Vec<(*const image::RgbImage, std::sync::Arc<LinearImage>)> = Vec::new();
    let n = scene.models.len() as f32;
    for (mi, m) in scene.models.iter().enumerate() {
        if scene.is_cloud(m) {
            // Points have no surface to take light or to stop it.
            models.push(Vec::new());
            layouts.push(LightmappedModel {
                meshes: Vec::new(),
                materials: Vec::new(),
                layout: LightmapLayout::PerMesh { sizes: Vec::new() },
                lightmaps: Vec::new(),
                unwrapped: None,
            });
            continue;
        }
        let path = scene.model_file(m)?;
        let materials = crate::io::gltf::surface_materials(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        // Unwrapping takes the first tenth of a model's share of the progress.
        let lo = mi as f32 / n;
        let mut model = phase(progress, lo, 0.1 / n, |part| {
            lightmapped_model(scene, m, lighting.texels_per_metre, part)
        })?;
        let mut meshes = Vec::new();
        // The meshes move to the bake's world; the layout keeps its lightmaps.
        let of = std::mem::take(&mut model.materials);
        for (named, material) in std::mem::take(&mut model.meshes).into_iter().zip(of) {
            let surface = match material.and_then(|k| materials.get(k)) {
                None => Surface::of(Vec3::splat(0.5)),
                Some(m) => {
                    // Each texture in linear light once, whichever meshes and slots share it.
                    let mut over_mesh = |t: &Option<std::sync::Arc<image::RgbImage>>| {
                        t.as_ref().and_then(|t| {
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
                        })
                    };
                    Surface {
                        texture: over_mesh(&m.texture),
                        emission_texture: over_mesh(&m.emissive_texture),
                        emission: Vec3::from(m.emission),
                        ..Surface::of(Vec3::from(m.base_colour))
                    }
                }
            };
            if !hidden.contains(&named.name) {
                occluders.push((mi, meshes.len()));
            }
            meshes.push((named.mesh, surface));
        }
        models.push(meshes);
        layouts.push(model);
    }
    let world: Vec<&Mesh> = occluders.iter().map(|&(m, i)| &models[m][i].0).collect();
    let surfaces: Vec<Surface> = occluders
        .iter()
        .map(|&(m, i)| models[m][i].1.clone())
        .collect();
    let bvh = Bvh::build(&world);
    let mut out = Vec::new();
    for (mi, model) in layouts.iter().enumerate() {
        let model_path = lightmap_path(scene, preset, proposal, mi).expect("the scene's own model");
        // The model's share of the progress after its unwrap, split by texels.
        let texels: Vec<f32> = model
            .lightmaps
            .iter()
            .map(|t| (t.size.0 * t.size.1) as f32)
            .collect();
        let all: f32 = texels.iter().sum::<f32>().max(1.0);
        let mut lo = (mi as f32 + 0.1) / n;
        for (k, target) in model.lightmaps.iter().enumerate() {
            let on: Vec<&Mesh> = match &target.placed {
                Some(m) => m.iter().collect(),
                None => models[mi].iter().map(|(m, _)| m).collect(),
            };
            let map: TexelMap = rasterize(&on, target.size.0, target.size.1);
            let span = 0.9 / n * texels[k] / all;
            let (lightmap, stats) = phase(progress, lo, span, |part| {
                bake(&bvh, &surfaces, &map, &lights, options, part).map_err(|e| e.to_string())
            })?;
            lo += span;
            out.push(ModelLightmap {
                model: mi,
                path: match &target.mesh {
                    None => model_path.clone(),
                    Some(key) => mesh_lightmap_path(&model_path, key),
                },
                mesh: target.mesh.clone(),
                utilisation: map.utilisation(),
                unwrapped_charts: model.unwrapped.as_ref().map(|u| u.charts),
                warning: (k == 0).then(|| model.layout.warning()).flatten(),
                lightmap,
                stats,
            });
        }
    }
    progress.set(1.0);
    Ok(out)
}

/// A model's meshes ready to bake, and the lightmaps to bake them on.
pub struct LightmappedModel {
    /// Every primitive placed in the scene, named after its node, with UV1 (the model's own,
    /// or the unwrap's).
    pub meshes: Vec<crate::io::gltf::NamedMesh>,
    /// The material of each of [`Self::meshes`] ([`crate::io::gltf::surface_materials`]).
    pub materials: Vec<Option<usize>>,
    /// How the model is lightmapped ([`super::own_uv1`]).
    pub layout: LightmapLayout,
    /// The lightmaps to bake: one atlas, or one per mesh ([`LightmapLayout::PerMesh`]).
    pub lightmaps: Vec<LightmapTarget>,
    /// The unwrap, when the model is unwrapped.
    pub unwrapped: Option<LightmapUv>,
}

/// One lightmap of a model.
pub struct LightmapTarget {
    /// The mesh it belongs to; `None` for the model's one atlas.
    pub mesh: Option<LightmapOwner>,
    /// Its width and height in texels.
    pub size: (u32, u32),
    /// The mesh's primitives placed in the scene, for a per-mesh lightmap (the atlas
    /// rasterises [`LightmappedModel::meshes`]).
    placed: Option<Vec<Mesh>>,
}

impl LightmappedModel {
    /// The meshes whose UV1 lightmap `target` (one of [`Self::lightmaps`]) covers.
    pub fn meshes_on<'a>(&'a self, target: &'a LightmapTarget) -> Vec<&'a Mesh> {
        match &target.placed {
            Some(m) => m.iter().collect(),
            None => self.meshes.iter().map(|n| &n.mesh).collect(),
        }
    }
}

/// Model `m` of `scene` with its lightmap coordinates: its own `TEXCOORD_1`, on one atlas
/// sized by the texel density on its walls ([`super::texels::atlas_metres`]) or, where its meshes' charts
/// overlap each other, on a lightmap per mesh ([`super::own_uv1`]); else unwrapped
/// ([`super::unwrap`]) at `texels_per_metre`.
pub fn lightmapped_model(
    scene: &SceneDef,
    m: &ModelDef,
    texels_per_metre: f64,
    progress: &Progress,
) -> Result<LightmappedModel, String> {
    let path = scene.model_file(m)?;
    let at = |e: String| format!("{}: {e}", path.display());
    let bytes = std::fs::read(&path).map_err(|e| at(e.to_string()))?;
    let prims = primitives_from_bytes(&bytes, &path).map_err(at)?;
    let placed = scene.placement(m);
    let folder = scene.lighting.as_ref().map_or_else(
        || scene.base_dir.clone(),
        |l| l.lightmap_folder(&scene.base_dir),
    );
    let layout = cached_layout(
        &path,
        &bytes,
        || Ok(prims.clone()),
        &placed,
        texels_per_metre,
        &folder,
    )
    .map_err(at)?;
    // Each primitive on its own, with its material, placed in the scene.
    let place = |part: &dyn Fn(usize, &Primitive) -> Mesh| {
        let materials = prims.iter().map(|p| p.material).collect::<Vec<_>>();
        let meshes = prims
            .iter()
            .enumerate()
            .map(|(i, p)| crate::io::gltf::NamedMesh {
                mesh: part(i, p).transformed(&(placed * p.world)),
                name: p.node.clone(),
            })
            .collect::<Vec<_>>();
        (meshes, materials)
    };
    let lightmaps = match &layout {
        LightmapLayout::Atlas { size } => vec![LightmapTarget {
            mesh: None,
            size: *size,
            placed: None,
        }],
        LightmapLayout::PerMesh { sizes } => sizes
            .iter()
            .map(|(owner, size)| LightmapTarget {
                mesh: Some(owner.clone()),
                size: *size,
                placed: Some(
                    prims
                        .iter()
                        .filter(|p| owner.holds(&primitive_key(p)))
                        .map(|p| shaded(p.mesh.clone()).transformed(&(placed * p.world)))
                        .collect(),
                ),
            })
            .collect(),
        LightmapLayout::Unwrap { .. } => Vec::new(),
    };
    if layout.keeps_own_uv1() {
        let (meshes, materials) = place(&|_, p| shaded(p.mesh.clone()));
        return Ok(LightmappedModel {
            meshes,
            materials,
            layout,
            lightmaps,
            unwrapped: None,
        });
    }
    let uv = cached_unwrap(
        &path,
        &bytes,
        &unwrap_input(&prims, &layout),
        layout.sets_aside_own_uv1(),
        m.scale as f32,
        texels_per_metre,
        &folder,
        progress,
    )
    .map_err(at)?;
    let (meshes, materials) = place(&|i, p| {
        shaded(with_corner_uv1(&p.mesh, &uv.corners[i]).expect("one coordinate per corner"))
    });
    Ok(LightmappedModel {
        meshes,
        materials,
        lightmaps: vec![LightmapTarget {
            mesh: None,
            size: (uv.width, uv.height),
            placed: None,
        }],
        layout,
        unwrapped: Some(uv),
    })
}

/// The primitives the unwrapper is given under `layout`: as they are, or, where the model's
/// own charts overlap themselves, without their UV1 (unwrapped as a model that brings none).
pub fn unwrap_input(prims: &[Primitive], layout: &LightmapLayout) -> Vec<Primitive> {
    let overlapping = layout.sets_aside_own_uv1();
    prims
        .iter()
        .map(|p| {
            let mut p = p.clone();
            if overlapping {
                p.mesh.uv1.clear();
            }
            p
        })
        .collect()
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
