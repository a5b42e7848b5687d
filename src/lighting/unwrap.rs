//! Lightmap coordinates in the walkthrough for a model that brings none (or whose meshes'
//! charts overlap themselves: [`cupola_core::lighting::LightmapLayout::Unwrap`]).
//!
//! `cupola bake` unwraps such a model ([`cupola_core::lighting::unwrap`]) and bakes on the
//! atlas it makes. The walkthrough unwraps the same file the same way, which gives the same
//! coordinates bit for bit, and hands each primitive Bevy loaded its corners' UV1:
//! [`with_corner_uv1`] makes a copy of the mesh with `ATTRIBUTE_UV_1`, splitting the
//! vertices on chart seams and keeping every other attribute. A primitive is found by its
//! node's name and its glTF mesh and primitive indices (the `Mesh{m}/Primitive{p}` label of
//! its mesh asset).
//!
//! The unwrap comes from the cache `cupola bake` leaves beside the lightmaps
//! ([`cupola_core::lighting::cached_unwrap`]), in milliseconds.
//!
//! Limits: without that cache (a model changed since its bake) the unwrap runs on the main
//! thread when the model's instance appears, seconds for tens of thousands of triangles; two
//! nodes with the same name and the same mesh cannot be told apart, and are left to
//! real-time light.

use bevy::asset::AssetPath;
use bevy::mesh::{Indices, VertexAttributeValues};
use bevy::prelude::*;
use cupola_core::io::gltf::primitives_from_bytes;
use cupola_core::lighting::{
    LightmapLayout, LightmapUv, cached_layout, cached_unwrap, corner_vertices, primitive_key,
    unwrap_input,
};
use cupola_core::progress::Progress;
use cupola_core::scene::SceneDef;
use std::collections::HashMap;

pub use cupola_core::lighting::PrimitiveKey;

/// The unwrap of one model of the scene, by primitive.
#[derive(Debug)]
pub struct ModelUnwrap {
    pub uv: LightmapUv,
    /// The primitive's index in [`LightmapUv::corners`]; keys met twice are left out.
    by_key: HashMap<PrimitiveKey, Option<usize>>,
}

impl ModelUnwrap {
    /// The UV1 of each corner of the primitive `key`, if it is known and not ambiguous.
    pub fn corners(&self, key: &PrimitiveKey) -> Option<&[Vec2]> {
        let i = (*self.by_key.get(key)?)?;
        Some(&self.uv.corners[i])
    }
}

/// How model `model` of `scene` is lightmapped ([`LightmapLayout`], from the cache
/// `cupola bake` leaves), and its unwrap as `cupola bake` makes it when it is unwrapped.
/// `None` for a scene without lighting.
pub fn model_lighting(
    scene: &SceneDef,
    model: usize,
) -> Result<Option<(LightmapLayout, Option<ModelUnwrap>)>, String> {
    let (Some(m), Some(lighting)) = (scene.models.get(model), &scene.lighting) else {
        return Ok(None);
    };
    let path = scene.model_file(m)?;
    let at = |e: String| format!("{}: {e}", path.display());
    let bytes = std::fs::read(&path).map_err(|e| at(e.to_string()))?;
    let folder = lighting.lightmap_folder(&scene.base_dir);
    let mut parsed = None;
    let layout = cached_layout(
        &path,
        &bytes,
        || {
            let prims = primitives_from_bytes(&bytes, &path)?;
            parsed = Some(prims.clone());
            Ok(prims)
        },
        &scene.placement(m),
        lighting.texels_per_metre,
        &folder,
    )
    .map_err(at)?;
    if layout.keeps_own_uv1() {
        return Ok(Some((layout, None)));
    }
    let prims = match parsed {
        Some(p) => p,
        None => primitives_from_bytes(&bytes, &path).map_err(at)?,
    };
    let uv = cached_unwrap(
        &path,
        &bytes,
        &unwrap_input(&prims, &layout),
        layout.sets_aside_own_uv1(),
        m.scale as f32,
        lighting.texels_per_metre,
        &folder,
        &Progress::default(),
    )
    .map_err(at)?;
    let mut by_key = HashMap::new();
    for (i, p) in prims.iter().enumerate() {
        by_key
            .entry(primitive_key(p))
            .and_modify(|e| *e = None)
            .or_insert(Some(i));
    }
    Ok(Some((layout, Some(ModelUnwrap { uv, by_key }))))
}

/// The glTF mesh and primitive indices in a primitive's asset path (`…#Mesh3/Primitive1`).
pub fn primitive_indices(path: &AssetPath) -> Option<(usize, usize)> {
    let (mesh, primitive) = path.label()?.split_once('/')?;
    Some((
        mesh.strip_prefix("Mesh")?.parse().ok()?,
        primitive.strip_prefix("Primitive")?.parse().ok()?,
    ))
}

/// A copy of `mesh` with `ATTRIBUTE_UV_1` from one coordinate per entry of its index list
/// (per vertex when it has no indices), its vertices split where their corners' coordinates
/// differ. `None` when the counts do not match or an attribute cannot be read.
pub fn with_corner_uv1(mesh: &Mesh, corners: &[Vec2]) -> Option<Mesh> {
    let n = mesh.count_vertices() as u32;
    let indices: Vec<u32> = match mesh.indices() {
        Some(Indices::U32(i)) => i.clone(),
        Some(Indices::U16(i)) => i.iter().map(|&i| i as u32).collect(),
        None => (0..n).collect(),
    };
    let (sources, new_indices) = corner_vertices(&indices, corners)?;
    let mut out = Mesh::new(mesh.primitive_topology(), mesh.asset_usage);
    for (attribute, values) in mesh.try_attributes().ok()? {
        if attribute.id == Mesh::ATTRIBUTE_UV_1.id {
            continue;
        }
        out.insert_attribute(*attribute, gather(values, &sources));
    }
    let mut uv1 = vec![[0.0f32; 2]; sources.len()];
    for (&i, uv) in new_indices.iter().zip(corners) {
        uv1[i as usize] = uv.to_array();
    }
    out.insert_attribute(Mesh::ATTRIBUTE_UV_1, uv1);
    out.insert_indices(Indices::U32(new_indices));
    Some(out)
}

/// The values of `sources`, in order.
fn gather(values: &VertexAttributeValues, sources: &[u32]) -> VertexAttributeValues {
    use VertexAttributeValues as V;
    fn pick<T: Copy>(v: &[T], sources: &[u32]) -> Vec<T> {
        sources.iter().map(|&s| v[s as usize]).collect()
    }
    macro_rules! each {
        ($($variant:ident),*) => {
            match values {
                $(V::$variant(v) => V::$variant(pick(v, sources)),)*
            }
        };
    }
    each!(
        Uint8,
        Uint8x2,
        Uint8x4,
        Sint8,
        Sint8x2,
        Sint8x4,
        Unorm8,
        Unorm8x2,
        Unorm8x4,
        Snorm8,
        Snorm8x2,
        Snorm8x4,
        Uint16,
        Uint16x2,
        Uint16x4,
        Sint16,
        Sint16x2,
        Sint16x4,
        Unorm16,
        Unorm16x2,
        Unorm16x4,
        Snorm16,
        Snorm16x2,
        Snorm16x4,
        Float16,
        Float16x2,
        Float16x4,
        Float32,
        Float32x2,
        Float32x3,
        Float32x4,
        Uint32,
        Uint32x2,
        Uint32x3,
        Uint32x4,
        Sint32,
        Sint32x2,
        Sint32x3,
        Sint32x4,
        Float64,
        Float64x2,
        Float64x3,
        Float64x4,
        Unorm8x4Bgra,
        Unorm10_10_10_2
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seams_split_vertices_and_keep_their_attributes() {
        // Two triangles sharing an edge, the second on another chart.
        let mesh = Mesh::new(
            bevy::mesh::PrimitiveTopology::TriangleList,
            bevy::asset::RenderAssetUsages::default(),
        )
        .with_inserted_attribute(
            Mesh::ATTRIBUTE_POSITION,
            vec![
                [0.0f32, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
        )
        .with_inserted_attribute(Mesh::ATTRIBUTE_COLOR, vec![[0.1f32, 0.2, 0.3, 1.0]; 4])
        .with_inserted_indices(Indices::U16(vec![0, 1, 2, 2, 1, 3]));
        let a = [
            Vec2::new(0.1, 0.1),
            Vec2::new(0.3, 0.1),
            Vec2::new(0.1, 0.3),
        ];
        let b = [
            Vec2::new(0.6, 0.6),
            Vec2::new(0.8, 0.6),
            Vec2::new(0.8, 0.8),
        ];
        let out = with_corner_uv1(&mesh, &[a[0], a[1], a[2], b[0], b[1], b[2]]).unwrap();
        // Vertices 1 and 2 are on both charts: six vertices.
        assert_eq!(out.count_vertices(), 6);
        let Some(VertexAttributeValues::Float32x3(p)) = out.attribute(Mesh::ATTRIBUTE_POSITION)
        else {
            panic!("positions")
        };
        let Some(VertexAttributeValues::Float32x2(uv)) = out.attribute(Mesh::ATTRIBUTE_UV_1) else {
            panic!("uv1")
        };
        let Some(Indices::U32(i)) = out.indices() else {
            panic!("indices")
        };
        // Each corner has its position and its coordinate.
        let positions = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        for (k, &v) in i.iter().enumerate() {
            let corner = [a[0], a[1], a[2], b[0], b[1], b[2]][k];
            assert_eq!(uv[v as usize], corner.to_array());
            assert_eq!(p[v as usize], positions[k]);
        }
        assert!(out.attribute(Mesh::ATTRIBUTE_COLOR).is_some());
        // A corner list that does not fit is refused.
        assert!(with_corner_uv1(&mesh, &a).is_none());
    }

    #[test]
    fn primitive_labels_name_the_mesh_and_primitive() {
        let path = AssetPath::parse("models/hall.glb#Mesh12/Primitive3");
        assert_eq!(primitive_indices(&path), Some((12, 3)));
        assert_eq!(
            primitive_indices(&AssetPath::parse("hall.glb#Material0")),
            None
        );
    }
}
