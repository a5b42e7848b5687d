//! Lean and flatness maps in the walkthrough ([`cupola_core::visit::flatness`]): the surface
//! the Plane tool's region lies on, coloured by its signed distance from its best-fit plane
//! or cylinder — over the region, or over the whole face of that surface that looks the
//! region's way — as the [`LookLayer::LeanMap`] look layer, with its legend, histogram and
//! fit in the Measure window.
//!
//! Ask with [`ShowLeanMap`] (the region's CRS corners, whether to keep to the region, the
//! primitive); the surface is the mesh under the region's centre in the collision world, and
//! the map is computed in the background (a [`Run`] on the job board). [`HideLeanMap`]
//! takes it off.

use crate::look::{Look, LookLayer, LookRequest, original_mesh};
use crate::scene::{CollisionWorld, CurrentScene};
use crate::tasks::Run;
use bevy::prelude::*;
use cupola_core::georef::Enh;
use cupola_core::progress::Progress;
use cupola_core::visit::{Flatness, Primitive, flatness};

pub struct LeanMapPlugin;

impl Plugin for LeanMapPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<crate::look::LookPlugin>() {
            app.add_plugins(crate::look::LookPlugin);
        }
        app.init_resource::<LeanMaps>()
            .add_message::<ShowLeanMap>()
            .add_message::<HideLeanMap>()
            .add_systems(
                Update,
                (start_lean_map, finish_lean_map, hide_lean_map).chain(),
            );
        crate::tasks::list_on_job_board::<LeanMaps>(app);
    }
}

/// Map the surface under a region: over the region only, or over the whole face that
/// looks its way.
#[derive(Message, Clone, Debug)]
pub struct ShowLeanMap {
    pub region: Vec<Enh>,
    /// The region's plane's normal (local frame), the way the face to read looks.
    pub facing: [f64; 3],
    pub only_region: bool,
    pub primitive: Primitive,
}

#[derive(Message, Clone, Copy, Debug, Default)]
pub struct HideLeanMap;

/// The run, and the map shown (on which surface).
#[derive(Resource, Default)]
pub struct LeanMaps {
    pub run: Run<Flatness>,
    pending: Option<Entity>,
    pub shown: Option<(Entity, Flatness)>,
    /// Why the last request could not start.
    pub status: String,
}

crate::tasks::board_run!(LeanMaps, "Lean map");

fn start_lean_map(
    mut asks: MessageReader<ShowLeanMap>,
    mut maps: ResMut<LeanMaps>,
    scene: Option<Res<CurrentScene>>,
    world: Option<Res<CollisionWorld>>,
    meshes: Res<Assets<Mesh>>,
    surfaces: Query<(&Mesh3d, Option<&Look>, Option<&GlobalTransform>)>,
) {
    let Some(ask) = asks.read().last().cloned() else {
        return;
    };
    let (Some(scene), Some(world)) = (scene, world) else {
        maps.status = "the scene is still loading".into();
        return;
    };
    let georef = scene.0.georeference.clone();
    let centre = ask
        .region
        .iter()
        .map(|p| georef.to_local_f64(*p))
        .sum::<glam::DVec3>()
        / ask.region.len().max(1) as f64;
    let found = world
        .bvh
        .closest_point(centre.as_vec3(), 1.0)
        .and_then(|near| world.entities.get(near.mesh as usize).copied());
    let Some(entity) = found else {
        maps.status = "no surface under the region".into();
        return;
    };
    let Ok((mesh, look, at)) = surfaces.get(entity) else {
        maps.status = "the surface is gone".into();
        return;
    };
    let Some(core) = meshes
        .get(original_mesh(mesh, look))
        .and_then(crate::scene::core_mesh)
    else {
        maps.status = "the surface has no triangles to read".into();
        return;
    };
    let core = match at {
        Some(t) => core.transformed(&t.to_matrix()),
        None => core,
    };
    let progress = Progress::default();
    maps.run.start(progress, move || {
        let region = ask.only_region.then_some(ask.region.as_slice());
        let facing = glam::DVec3::from_array(ask.facing);
        flatness(&[&core], &georef, ask.primitive, region, Some(facing))
            .ok_or_else(|| "too little surface to fit".to_owned())
    });
    maps.pending = Some(entity);
    maps.status.clear();
}

fn finish_lean_map(
    mut maps: ResMut<LeanMaps>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    surfaces: Query<(&Mesh3d, Option<&Look>)>,
    mut looks: MessageWriter<LookRequest>,
) {
    let Some(map) = maps.run.finish() else {
        if let crate::tasks::RunStatus::Failed(e) = &maps.run.status {
            let e = e.clone();
            maps.status = e;
        }
        return;
    };
    let Some(entity) = maps.pending.take() else {
        return;
    };
    looks.write(LookRequest::clear_layer(LookLayer::LeanMap));
    if let Ok((mesh, look)) = surfaces.get(entity)
        && let Some(original) = meshes.get(original_mesh(mesh, look))
    {
        // What was not read keeps a neutral grey: the map is only what was fitted.
        let colours: Vec<[f32; 4]> = map.per_vertex[0]
            .iter()
            .map(|v| {
                if v.is_nan() {
                    [0.55, 0.55, 0.55, 1.0]
                } else {
                    cupola_core::raster::rgba(map.scale.colour(*v as f64))
                }
            })
            .collect();
        let mut coloured = original.clone();
        coloured.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
        let coloured = meshes.add(coloured);
        let unlit = materials.add(StandardMaterial {
            base_color: Color::WHITE,
            unlit: true,
            ..default()
        });
        looks.write(LookRequest::set(
            entity,
            LookLayer::LeanMap,
            Some(coloured),
            unlit,
        ));
    }
    maps.shown = Some((entity, map));
}

fn hide_lean_map(
    mut hides: MessageReader<HideLeanMap>,
    mut maps: ResMut<LeanMaps>,
    mut looks: MessageWriter<LookRequest>,
) {
    if hides.read().last().is_some() {
        maps.run.cancel();
        maps.pending = None;
        maps.shown = None;
        looks.write(LookRequest::clear_layer(LookLayer::LeanMap));
    }
}
