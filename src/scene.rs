//! The scene plugin: puts a [`SceneDef`] on screen and keeps its collision geometry.
//!
//! Insert a [`CurrentScene`] (or send [`OpenScene`] with a `.ron` or `.glb`/`.gltf` path) and
//! the plugin loads every model through Bevy's asset server, places it relative to the
//! scene's local origin (georeferenced coordinates never reach `f32` unreduced, see
//! [`cupola_core::georef`]), hides the nodes the scene hides, lights it with the scene's sun, and
//! once the meshes are in place builds the [`CollisionWorld`] (a BVH over every visible
//! triangle, and the point clouds' indexes: a cloud among the models is read and drawn by
//! [`crate::cloud_pieces`]) on the async compute pool. [`SceneStatus`] tells the rest of the app where
//! loading stands; a model that fails to load is reported there, never by a panic.

use crate::cloud_pieces::SceneCloud;
use crate::tasks::Job;
use bevy::asset::{LoadState, RecursiveDependencyLoadState};
use bevy::light::CascadeShadowConfigBuilder;
use bevy::mesh::{Indices, VertexAttributeValues};
use bevy::prelude::*;
use bevy::world_serialization::WorldInstanceReady;
use cupola_core::geometry::Bvh;
use cupola_core::geometry::Mesh as CoreMesh;
use cupola_core::scene::SceneDef;
use cupola_core::visit::ScanPoints;
use std::path::PathBuf;
use std::sync::Arc;

pub struct ScenePlugin;

impl Plugin for ScenePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<OpenScene>()
            .init_resource::<SceneStatus>()
            .add_observer(hide_scene_nodes)
            .add_systems(
                Update,
                (
                    open_requested_scene,
                    spawn_scene.run_if(resource_exists_and_changed::<CurrentScene>),
                    crate::cloud_pieces::spawn_pieces,
                    track_loading,
                    start_collision_build,
                    finish_collision_build,
                )
                    .chain()
                    .in_set(SceneSystems),
            );
    }
}

/// The scene plugin's systems; features that read the scene run after them.
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SceneSystems;

/// The scene on show.
#[derive(Resource, Clone, Debug)]
pub struct CurrentScene(pub SceneDef);

/// Request to open a scene file (`.ron`) or a bare glTF model (`.glb`, `.gltf`).
#[derive(Message, Clone, Debug)]
pub struct OpenScene(pub PathBuf);

/// Where loading the current scene stands.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub enum SceneStatus {
    #[default]
    Empty,
    /// Models are loading; `ready` of `total` are spawned.
    Loading {
        ready: usize,
        total: usize,
    },
    /// Everything is spawned; collision geometry is being built.
    BuildingCollision,
    /// Everything is in place.
    Ready {
        triangles: usize,
        /// Points of the scene's point clouds.
        points: usize,
    },
    Failed(String),
}

impl SceneStatus {
    pub fn is_ready(&self) -> bool {
        matches!(self, SceneStatus::Ready { .. })
    }
}

/// The BVH over every visible triangle of the scene, in the local frame, and the scene's
/// point clouds.
#[derive(Resource, Clone, Debug)]
pub struct CollisionWorld {
    pub bvh: Arc<Bvh>,
    /// The entity of each mesh the BVH was built from, so a hit names what it hit.
    pub entities: Vec<Entity>,
    /// Each point cloud ([`SceneCloud`]'s entity) and its points, indexed.
    pub clouds: Vec<(Entity, Arc<ScanPoints>)>,
}

impl CollisionWorld {
    /// A collision world not tied to entities (tests, tools).
    pub fn new(bvh: Bvh) -> CollisionWorld {
        CollisionWorld {
            bvh: Arc::new(bvh),
            entities: Vec::new(),
            clouds: Vec::new(),
        }
    }

    /// The box of every triangle and every point.
    pub fn bounds(&self) -> cupola_core::geometry::Aabb {
        self.clouds
            .iter()
            .fold(self.bvh.bounds(), |b, (_, c)| b.union(c.bounds()))
    }

    /// The clouds' points, for [`cupola_core::visit::pick_at`].
    pub fn scans(&self) -> Vec<&ScanPoints> {
        self.clouds.iter().map(|(_, c)| c.as_ref()).collect()
    }

    /// Its surfaces and clouds as what a walker meets ([`cupola_core::visit::step`]).
    pub fn solids(&self) -> cupola_core::visit::Solids<'_> {
        cupola_core::visit::Solids {
            surfaces: Some(&self.bvh),
            clouds: self.clouds.iter().map(|(_, c)| c.solid()).collect(),
        }
    }

    /// The entity a hit belongs to.
    pub fn entity(&self, hit: &cupola_core::geometry::Hit) -> Option<Entity> {
        self.entities.get(hit.mesh as usize).copied()
    }
}

/// Marks the root entity of one of the scene's models.
#[derive(Component, Clone, Debug)]
pub struct SceneModel {
    /// The model's index in the scene's `models`.
    pub index: usize,
    pub handle: Handle<WorldAsset>,
    pub path: PathBuf,
    pub spawned: bool,
}

/// Marks the scene's lights, replaced with the scene.
#[derive(Component)]
pub struct SceneLight;

#[derive(Component)]
struct CollisionTask(Option<Job<CollisionParts>>);

/// What the collision world is made of: the BVH, its meshes' entities and the clouds.
type CollisionParts = (Bvh, Vec<Entity>, Vec<(Entity, Arc<ScanPoints>)>);

/// Entities that belong to the current scene and go with it.
type OwnedByScene = Or<(
    With<SceneModel>,
    With<SceneCloud>,
    With<SceneLight>,
    With<CollisionTask>,
)>;

/// Opens what the user asked for; a bad file leaves the current scene and says why.
fn open_requested_scene(
    mut requests: MessageReader<OpenScene>,
    mut commands: Commands,
    mut status: ResMut<SceneStatus>,
) {
    for OpenScene(path) in requests.read() {
        match cupola_core::scene::scene_for_path(path) {
            Ok(scene) => commands.insert_resource(CurrentScene(scene)),
            Err(e) => *status = SceneStatus::Failed(e),
        }
    }
}

fn spawn_scene(
    scene: Res<CurrentScene>,
    mut commands: Commands,
    assets: Res<AssetServer>,
    old: Query<Entity, OwnedByScene>,
    mut status: ResMut<SceneStatus>,
) {
    for e in &old {
        commands.entity(e).despawn();
    }
    commands.remove_resource::<CollisionWorld>();
    let def = &scene.0;
    for (index, m) in def.models.iter().enumerate() {
        if def.is_cloud(m) {
            // Read, placed and indexed in the background; drawn by the point-cloud plugin.
            commands.spawn((
                SceneCloud::load(def, index),
                Transform::default(),
                Visibility::default(),
                Name::new(format!("point cloud {}", m.path.display())),
            ));
            continue;
        }
        // An OBJ or PLY is read as the glTF it was turned into when the scene was opened.
        let path = match def.model_file(m) {
            Ok(p) => p,
            Err(e) => {
                *status = SceneStatus::Failed(e);
                return;
            }
        };
        let abs = std::path::absolute(&path).unwrap_or(path.clone());
        let handle: Handle<WorldAsset> =
            assets.load(GltfAssetLabel::Scene(0).from_asset(abs.clone()));
        commands.spawn((
            WorldAssetRoot(handle.clone()),
            // Where the core places it too (the bake, the deviation maps).
            Transform::from_matrix(def.placement(m)),
            SceneModel {
                index,
                handle,
                path: abs,
                spawned: false,
            },
            Name::new(format!("model {}", m.path.display())),
        ));
    }
    let sun = def.sun;
    let (az, el) = (
        sun.azimuth_deg.to_radians() as f32,
        sun.elevation_deg.to_radians() as f32,
    );
    let to_sun = Vec3::new(az.sin() * el.cos(), el.sin(), -az.cos() * el.cos());
    commands.spawn((
        DirectionalLight {
            illuminance: sun.illuminance_lux as f32,
            shadow_maps_enabled: true,
            ..default()
        },
        Transform::default().looking_to(-to_sun, Vec3::Y),
        CascadeShadowConfigBuilder {
            num_cascades: 3,
            maximum_distance: 120.0,
            first_cascade_far_bound: 12.0,
            ..default()
        }
        .build(),
        SceneLight,
    ));
    *status = SceneStatus::Loading {
        ready: 0,
        total: def.models.len(),
    };
}

/// A model's instance (its nodes and meshes) has just been spawned, and is not drawn yet:
/// what features that must set a mesh up before its first frame observe.
#[derive(EntityEvent, Clone, Copy, Debug)]
pub struct ModelInstanced {
    /// The model's root (its [`SceneModel`]).
    pub entity: Entity,
}

/// Hides the nodes the scene wants hidden as soon as a model's instance exists.
fn hide_scene_nodes(
    ready: On<WorldInstanceReady>,
    mut commands: Commands,
    scene: Option<Res<CurrentScene>>,
    mut models: Query<&mut SceneModel>,
    children: Query<&Children>,
    mut nodes: Query<(&Name, &mut Visibility)>,
) {
    let Ok(mut model) = models.get_mut(ready.entity) else {
        return;
    };
    model.spawned = true;
    commands.trigger(ModelInstanced {
        entity: ready.entity,
    });
    let Some(scene) = scene else { return };
    let hidden = scene.0.hidden_at_start();
    for e in children.iter_descendants(ready.entity) {
        if let Ok((name, mut vis)) = nodes.get_mut(e)
            && hidden.contains(name.as_str())
        {
            *vis = Visibility::Hidden;
        }
    }
}

fn track_loading(
    assets: Res<AssetServer>,
    models: Query<&SceneModel>,
    clouds: Query<&SceneCloud>,
    mut status: ResMut<SceneStatus>,
) {
    let SceneStatus::Loading { total, .. } = *status else {
        return;
    };
    let mut ready = 0;
    for c in &clouds {
        if let Some(e) = &c.error {
            *status = SceneStatus::Failed(e.clone());
            return;
        }
        ready += usize::from(c.points.is_some());
    }
    for m in &models {
        if let Some(LoadState::Failed(e)) = assets.get_load_state(&m.handle) {
            *status = SceneStatus::Failed(format!("{}: {e}", m.path.display()));
            return;
        }
        if let Some(RecursiveDependencyLoadState::Failed(e)) =
            assets.get_recursive_dependency_load_state(&m.handle)
        {
            *status = SceneStatus::Failed(format!("{}: {e}", m.path.display()));
            return;
        }
        if m.spawned && assets.is_loaded_with_dependencies(&m.handle) {
            ready += 1;
        }
    }
    *status = if ready == total {
        SceneStatus::BuildingCollision
    } else {
        SceneStatus::Loading { ready, total }
    };
}

/// Collects the visible meshes in the local frame and builds their BVH in the background.
/// Runs once transforms and visibility have propagated (the frame after spawning).
fn start_collision_build(
    mut commands: Commands,
    status: Res<SceneStatus>,
    mut waited: Local<u32>,
    tasks: Query<(), With<CollisionTask>>,
    meshes: Res<Assets<Mesh>>,
    parts: Query<(Entity, &Mesh3d, &GlobalTransform, &InheritedVisibility)>,
    clouds: Query<(Entity, &SceneCloud)>,
) {
    if *status != SceneStatus::BuildingCollision || !tasks.is_empty() {
        *waited = 0;
        return;
    }
    *waited += 1;
    if *waited < 2 {
        return;
    }
    let mut collected = Vec::new();
    let mut entities = Vec::new();
    for (entity, mesh, transform, visible) in &parts {
        if !visible.get() {
            continue;
        }
        if let Some(m) = meshes.get(&mesh.0).and_then(core_mesh) {
            collected.push(m.transformed(&transform.to_matrix()));
            entities.push(entity);
        }
    }
    let clouds: Vec<_> = clouds
        .iter()
        .filter_map(|(e, c)| Some((e, c.points.clone()?)))
        .collect();
    let job = Job::spawn(cupola_core::progress::Progress::default(), move || {
        let refs: Vec<&CoreMesh> = collected.iter().collect();
        (Bvh::build(&refs), entities, clouds)
    });
    commands.spawn(CollisionTask(Some(job)));
}

fn finish_collision_build(
    mut commands: Commands,
    mut tasks: Query<(Entity, &mut CollisionTask)>,
    mut status: ResMut<SceneStatus>,
) {
    for (e, mut task) in &mut tasks {
        let Some(outcome) = Job::poll(&mut task.0) else {
            continue;
        };
        commands.entity(e).despawn();
        match outcome {
            Ok((bvh, entities, clouds)) => {
                *status = SceneStatus::Ready {
                    triangles: bvh.triangle_count(),
                    points: clouds.iter().map(|(_, c)| c.len()).sum(),
                };
                commands.insert_resource(CollisionWorld {
                    bvh: Arc::new(bvh),
                    entities,
                    clouds,
                });
            }
            Err(panicked) => {
                *status = SceneStatus::Failed(format!("building the collision world: {panicked}"))
            }
        }
    }
}

/// Positions and triangles of a Bevy triangle-list mesh; `None` for other topologies or
/// meshes whose data lives only on the GPU.
pub fn core_mesh(mesh: &Mesh) -> Option<CoreMesh> {
    if mesh.primitive_topology() != bevy::mesh::PrimitiveTopology::TriangleList {
        return None;
    }
    let Ok(VertexAttributeValues::Float32x3(pos)) = mesh.try_attribute(Mesh::ATTRIBUTE_POSITION)
    else {
        return None;
    };
    let positions: Vec<Vec3> = pos.iter().map(|p| Vec3::from_array(*p)).collect();
    let indices: Vec<u32> = match mesh.indices() {
        Some(Indices::U32(i)) => i.clone(),
        Some(Indices::U16(i)) => i.iter().map(|&i| i as u32).collect(),
        None => (0..positions.len() as u32).collect(),
    };
    // Texture coordinates travel with the surface, for the dome's development.
    let uv0 = match mesh.try_attribute(Mesh::ATTRIBUTE_UV_0) {
        Ok(VertexAttributeValues::Float32x2(uv)) if uv.len() == positions.len() => {
            uv.iter().map(|u| Vec2::from_array(*u)).collect()
        }
        _ => Vec::new(),
    };
    let m = CoreMesh {
        positions,
        indices,
        uv0,
        ..Default::default()
    };
    m.validate().ok().map(|_| m)
}

/// A core mesh as a Bevy mesh ([`core_mesh`] the other way), kept in main memory too (the
/// collision world reads it).
pub fn bevy_mesh(m: &cupola_core::geometry::Mesh) -> Mesh {
    let mut mesh = Mesh::new(
        bevy::mesh::PrimitiveTopology::TriangleList,
        bevy::asset::RenderAssetUsages::default(),
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, m.positions.clone());
    if m.normals.len() == m.positions.len() {
        mesh.insert_attribute(Mesh::ATTRIBUTE_NORMAL, m.normals.clone());
    }
    if m.uv0.len() == m.positions.len() {
        mesh.insert_attribute(Mesh::ATTRIBUTE_UV_0, m.uv0.clone());
    }
    if m.uv1.len() == m.positions.len() {
        mesh.insert_attribute(Mesh::ATTRIBUTE_UV_1, m.uv1.clone());
    }
    mesh.insert_indices(bevy::mesh::Indices::U32(m.indices.clone()));
    mesh
}
