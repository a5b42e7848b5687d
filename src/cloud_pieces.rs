//! A point cloud among a scene's models, read and drawn: the scene plugin spawns a
//! [`SceneCloud`] for it, whose file is read, placed, indexed and cut into pieces on the async
//! compute pool ([`cupola_core::scene::SceneDef::placed_cloud`]), the pieces' meshes made there
//! too; [`spawn_pieces`] (one of the scene plugin's systems) then gives every level of every
//! piece its own entity: a point-list mesh with the scan's colours, unlit, culled by its box and
//! shown over its [`VisibilityRange`]. What the walkthrough does with the points next — the
//! density view, the views without MSAA — is [`crate::clouds`].

use crate::tasks::Job;
use bevy::asset::RenderAssetUsages;
use bevy::camera::visibility::VisibilityRange;
use bevy::light::NotShadowCaster;
use bevy::mesh::{MeshVertexAttribute, PrimitiveTopology, VertexAttributeValues, VertexFormat};
use bevy::prelude::*;
use cupola_core::visit::ScanPoints;
use std::path::PathBuf;
use std::sync::Arc;

/// A prepared cloud and the meshes of its pieces' levels, as the background read leaves it.
pub type PreparedCloud = (Arc<ScanPoints>, Vec<PieceMesh>);

/// One level of one piece, ready to draw.
pub struct PieceMesh {
    pub mesh: Mesh,
    /// Which piece and level ([`CloudPiece`]).
    pub piece: usize,
    pub level: usize,
    pub range: VisibilityRange,
}

/// One of the scene's point clouds: its read in flight, then its points.
#[derive(Component)]
pub struct SceneCloud {
    /// The model's index in the scene's `models`.
    pub index: usize,
    pub path: PathBuf,
    pub job: Option<Job<Result<PreparedCloud, String>>>,
    /// Once read and drawn.
    pub points: Option<Arc<ScanPoints>>,
    /// Why it could not be read.
    pub error: Option<String>,
}

impl SceneCloud {
    /// Starts reading model `index` of `scene` (a cloud) in the background.
    pub fn load(scene: &cupola_core::scene::SceneDef, index: usize) -> SceneCloud {
        let def = scene.clone();
        let path = scene.resolve(&scene.models[index].path);
        let job = Job::spawn(cupola_core::progress::Progress::default(), move || {
            let start = std::time::Instant::now();
            let scan = def.placed_cloud(&def.models[index])?;
            let read = start.elapsed().as_secs_f64();
            let meshes = piece_meshes(&scan);
            info!(
                "{}: {} points read, placed and indexed in {read:.2} s, {} meshes made in {:.2} s",
                def.models[index].path.display(),
                scan.len(),
                meshes.len(),
                start.elapsed().as_secs_f64() - read
            );
            Ok((Arc::new(scan), meshes))
        });
        SceneCloud {
            index,
            path,
            job: Some(job),
            points: None,
            error: None,
        }
    }
}

/// Marks the entity that draws level `level` of piece `piece` of its parent's cloud.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct CloudPiece {
    pub piece: usize,
    pub level: usize,
}

/// The points a level of a piece draws: every `stride`-th of the piece, in the index's order.
pub fn level_slots(scan: &ScanPoints, piece: usize, level: usize) -> impl Iterator<Item = usize> {
    let p = &scan.pieces[piece];
    (p.piece.start..p.piece.end).step_by(p.levels[level].stride)
}

/// Every level of every piece of `scan` as a point-list mesh with the scan's colours.
pub fn piece_meshes(scan: &ScanPoints) -> Vec<PieceMesh> {
    let linear: [u16; 256] =
        std::array::from_fn(|c| unorm16(Color::srgb_u8(c as u8, 0, 0).to_linear().red));
    let mut out = Vec::new();
    for (i, p) in scan.pieces.iter().enumerate() {
        for (k, level) in p.levels.iter().enumerate() {
            let slots: Vec<usize> = level_slots(scan, i, k).collect();
            let colours = slots
                .iter()
                .map(|&s| scan.colors[s].map(|c| linear[c as usize]))
                .map(|[r, g, b]| [r, g, b, u16::MAX])
                .collect();
            out.push(PieceMesh {
                mesh: point_mesh(
                    slots.iter().map(|&s| scan.index.points[s]).collect(),
                    colours,
                ),
                piece: i,
                level: k,
                range: VisibilityRange {
                    start_margin: level.near_m..level.near_m,
                    end_margin: level.far_m..level.far_m,
                    use_aabb: true,
                },
            });
        }
    }
    out
}

/// A point's colour as the GPU reads it: Bevy's vertex colour (the same attribute, which its
/// shaders read as four floats), stored as four 16-bit fractions of linear light — half the
/// bytes of four floats, and finer than the 8-bit sRGB a scan's colours come in.
pub const POINT_COLOUR: MeshVertexAttribute =
    MeshVertexAttribute::new("Vertex_Color", 5, VertexFormat::Unorm16x4);

/// A fraction in 0..1 as a 16-bit unsigned normalised number.
pub fn unorm16(v: f32) -> u16 {
    (v.clamp(0.0, 1.0) * 65535.0).round() as u16
}

/// A point-list mesh, on the GPU only (the points stay in the cloud's index, which the
/// density view recolours from); `colours` linear RGBA in [`unorm16`]s.
pub fn point_mesh(positions: Vec<Vec3>, colours: Vec<[u16; 4]>) -> Mesh {
    Mesh::new(
        PrimitiveTopology::PointList,
        RenderAssetUsages::RENDER_WORLD,
    )
    .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, positions)
    .with_inserted_attribute(POINT_COLOUR, VertexAttributeValues::Unorm16x4(colours))
}

/// The material every cloud shares: white, unlit, so the points show their own colours.
#[derive(Resource, Clone)]
pub struct CloudMaterial(pub Handle<StandardMaterial>);

/// Draws each cloud once read: one entity per level of each piece, under the cloud's entity.
/// One of the scene plugin's systems (a cloud is one of its models).
pub fn spawn_pieces(
    mut commands: Commands,
    mut clouds: Query<(Entity, &mut SceneCloud)>,
    mut meshes: ResMut<Assets<Mesh>>,
    materials: Option<ResMut<Assets<StandardMaterial>>>,
    material: Option<Res<CloudMaterial>>,
) {
    let mut materials = materials;
    let mut shared = material.map(|m| m.0.clone());
    for (entity, mut cloud) in &mut clouds {
        let Some(outcome) = Job::poll(&mut cloud.job) else {
            continue;
        };
        let (scan, pieces) = match outcome {
            Ok(Ok(prepared)) => prepared,
            Ok(Err(e)) => {
                cloud.error = Some(e);
                continue;
            }
            Err(panicked) => {
                cloud.error = Some(format!("{}: {panicked}", cloud.path.display()));
                continue;
            }
        };
        // Headless (no renderer) the pieces are there without a material.
        if shared.is_none()
            && let Some(materials) = materials.as_mut()
        {
            let handle = materials.add(StandardMaterial {
                base_color: Color::WHITE,
                unlit: true,
                ..default()
            });
            commands.insert_resource(CloudMaterial(handle.clone()));
            shared = Some(handle);
        }
        for p in pieces {
            let mut piece = commands.spawn((
                Mesh3d(meshes.add(p.mesh)),
                p.range,
                NotShadowCaster,
                CloudPiece {
                    piece: p.piece,
                    level: p.level,
                },
                Name::new(format!("points {} level {}", p.piece, p.level)),
                ChildOf(entity),
            ));
            if let Some(m) = &shared {
                piece.insert(MeshMaterial3d(m.clone()));
            }
        }
        info!(
            "{}: drawn in {} pieces",
            cloud.path.display(),
            scan.pieces.len()
        );
        cloud.points = Some(scan);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_s_colour_is_bevy_s_vertex_colour_in_half_the_bytes() {
        // The same attribute, so Bevy's shaders take it as the vertex colour they read.
        assert_eq!(POINT_COLOUR.id, Mesh::ATTRIBUTE_COLOR.id);
        assert_eq!(POINT_COLOUR.format.size(), 8);
        assert_eq!(Mesh::ATTRIBUTE_COLOR.format.size(), 16);
        assert_eq!(
            [unorm16(0.0), unorm16(1.0), unorm16(0.5)],
            [0, 65535, 32768]
        );
        assert_eq!(
            [unorm16(-1.0), unorm16(2.0), unorm16(f32::NAN)],
            [0, 65535, 0]
        );
        let mesh = point_mesh(vec![Vec3::ZERO], vec![[1, 2, 3, 4]]);
        assert_eq!(
            mesh.attribute(Mesh::ATTRIBUTE_COLOR),
            Some(&VertexAttributeValues::Unorm16x4(vec![[1, 2, 3, 4]]))
        );
    }
}
