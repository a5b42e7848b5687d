//! Lightmap coordinates (UV1) for a model that brings none.
//!
//! A model whose every triangle primitive carries `TEXCOORD_1` keeps it as it is. Any other
//! model is unwrapped by [`uvunwrap`], a pure-Rust unwrapper in the manner of xatlas:
//! - charts grow over the surface within a cone of normals, so they split at creases and
//!   where the surface turns;
//! - each chart is flattened by least-squares conformal maps refined as-rigid-as-possible
//!   (projected when flat), and split again where it would fold, overlap itself or stretch;
//! - the charts are packed by their rasterised shape, nesting into each other's
//!   concavities, at the scene's texels per metre, [`PADDING_TEXELS`] from one another; a
//!   chart wider than [`MAX_CHART_TEXELS`] (a ground plane, the sea) gets fewer.
//!
//! The result is one UV per triangle corner of each primitive ([`LightmapUv::corners`]), in
//! the order of the primitive's indices. So the walkthrough gives the same coordinates to
//! the meshes Bevy loaded (whose vertices Bevy may have split for flat normals), and the bake
//! to the core's meshes, each splitting vertices where a corner's coordinate differs
//! ([`with_corner_uv1`]). The unwrap is bit-identical from run to run and machine to machine
//! (no platform maths, no thread-order effects), so both sides agree.
//!
//! A model with `TEXCOORD_1` on some primitives but not all keeps the charts it brings:
//! each island of those primitives' UV1 becomes one chart (scaled to its surface, so the
//! density stays even; unwrapped afresh where it folds or overlaps), packed with the charts
//! made for the others.
//!
//! Unwrapping takes seconds for a model of tens of thousands of triangles (5 s for the demo
//! dome), so [`cached_unwrap`] keeps the result beside the lightmaps (`<model>.uv1`, written
//! atomically), keyed by the model file's bytes, its scale, the density and the unwrapper's
//! version; the walkthrough then reads it in milliseconds when the model appears, and unwraps
//! again only when the file or the density changed.
//!
//! Limits: the atlas is one page, at most [`MAX_SIDE`](super::atlas::MAX_SIDE) texels
//! a side, and a model too large for that at its density gets a lower one.

use crate::geometry::mesh::Mesh;
use crate::io::gltf::Primitive;
use crate::progress::Progress;
use glam::Vec2;
use std::collections::HashMap;

/// Empty texels round each chart (charts are twice this apart): the gap that dilation fills
/// and that Bevy's bicubic lightmap filter reads into, as the atlas's gutters.
pub const PADDING_TEXELS: u32 = 2;

/// The largest chart side in texels: a larger chart (a ground plane, the sea) is scaled down
/// to it, so that it does not take most of the atlas at the walls' density.
pub const MAX_CHART_TEXELS: u32 = 512;

/// The lightmap coordinates of a model's primitives in one atlas.
#[derive(Clone, Debug, PartialEq)]
pub struct LightmapUv {
    /// The atlas's size in texels (the lightmap to bake at).
    pub width: u32,
    pub height: u32,
    /// The share of the atlas's texels the charts cover.
    pub utilisation: f32,
    pub charts: u32,
    /// For each primitive (in [`crate::io::gltf::read_primitives`] order), one UV1 per entry
    /// of its index list, in `[0, 1]²` with v down.
    pub corners: Vec<Vec<Vec2>>,
}

/// Whether the model's own lightmap coordinates are used: every primitive has `TEXCOORD_1`.
pub fn brings_uv1(prims: &[Primitive]) -> bool {
    !prims.is_empty()
        && prims
            .iter()
            .all(|p| p.mesh.uv1.len() == p.mesh.positions.len())
}

/// Unwraps the primitives of a model placed at `scale` into one atlas at `texels_per_metre`.
/// Progress runs from 0 to 1; a cancel stops it with an error.
pub fn unwrap(
    prims: &[Primitive],
    scale: f32,
    texels_per_metre: f64,
    progress: &Progress,
) -> Result<LightmapUv, String> {
    // Charts are flattened in the model's frame so that node scales count, and sized in
    // metres of the scene through `scale`.
    let positions: Vec<Vec<[f32; 3]>> = prims
        .iter()
        .map(|p| {
            p.mesh
                .positions
                .iter()
                .map(|v| p.world.transform_point3(*v).to_array())
                .collect()
        })
        .collect();
    // A primitive's own UV1 islands are kept as charts, repacked with the rest.
    let own: Vec<Option<Vec<[f32; 2]>>> = prims
        .iter()
        .map(|p| {
            (p.mesh.uv1.len() == p.mesh.positions.len())
                .then(|| p.mesh.uv1.iter().map(|u| u.to_array()).collect())
        })
        .collect();
    let inputs: Vec<uvunwrap::MeshInput> = prims
        .iter()
        .zip(&positions)
        .zip(&own)
        .map(|((p, pos), own)| uvunwrap::MeshInput {
            scale,
            existing_uvs: own.as_deref(),
            ..uvunwrap::MeshInput::new(pos, &p.mesh.indices)
        })
        .collect();
    let run = |density| {
        let options = uvunwrap::Options {
            density,
            padding: PADDING_TEXELS,
            max_chart_size: MAX_CHART_TEXELS,
            ..uvunwrap::Options::default()
        };
        uvunwrap::generate_with_progress(&inputs, &options, |p| {
            let (stage, share) = match p.stage {
                uvunwrap::Stage::Segmenting => (0.0, 0.2),
                uvunwrap::Stage::Parameterizing => (0.2, 0.5),
                uvunwrap::Stage::Packing => (0.7, 0.0),
                _ => (0.9, 0.1),
            };
            let within = p
                .total
                .map_or(0.0, |t| p.done as f32 / t.max(1) as f32)
                .min(1.0);
            progress.set(stage + share * within);
            !progress.is_cancelled()
        })
        .map_err(|e| match e {
            uvunwrap::Error::Cancelled => "the unwrap was cancelled".to_owned(),
            e => format!("cannot unwrap the model's lightmap coordinates: {e}"),
        })
    };
    let max = super::atlas::MAX_SIDE;
    let mut atlas = run(uvunwrap::Density::Fixed {
        texels_per_unit: texels_per_metre as f32,
        page_size: None,
    })?;
    if atlas.width > max || atlas.height > max {
        atlas = run(uvunwrap::Density::Auto { page_size: max })?;
    }
    if atlas.page_count > 1 {
        return Err(format!(
            "the model's lightmap charts need {} atlases of {max}² texels; Cupola bakes one",
            atlas.page_count
        ));
    }
    let corners = atlas
        .meshes
        .iter()
        .map(|m| {
            m.indices
                .iter()
                .map(|&i| Vec2::from(m.vertices[i as usize].uv))
                .collect()
        })
        .collect();
    progress.set(1.0);
    Ok(LightmapUv {
        width: atlas.width,
        height: atlas.height,
        utilisation: atlas.utilization,
        charts: atlas.chart_count,
        corners,
    })
}

/// The file beside a model's lightmaps that keeps its unwrap.
pub fn cache_path(
    lightmap_folder: &std::path::Path,
    model: &std::path::Path,
) -> std::path::PathBuf {
    lightmap_folder.join(format!("{}.uv1", super::presets::model_stem(model)))
}

/// What an unwrap depends on: the model file's bytes, its scale, the density, the options
/// here and the unwrapper's version (FNV-1a, 64 bits).
pub fn unwrap_key(model: &[u8], scale: f32, texels_per_metre: f64) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    };
    // The options from their constants, so that a change of one is a change of key.
    eat(format!(
        "uvunwrap 0.3; padding {PADDING_TEXELS}; max chart {MAX_CHART_TEXELS}; cupola uv1 cache 1"
    )
    .as_bytes());
    eat(&scale.to_le_bytes());
    eat(&texels_per_metre.to_le_bytes());
    eat(model);
    h
}

const CACHE_MAGIC: &[u8; 8] = b"CUPOLUV1";

/// `uv` as the cache file's bytes, under `key`.
pub fn cache_bytes(key: u64, uv: &LightmapUv) -> Vec<u8> {
    let mut out = Vec::new();
    out.extend_from_slice(CACHE_MAGIC);
    out.extend_from_slice(&key.to_le_bytes());
    for v in [uv.width, uv.height, uv.charts, uv.corners.len() as u32] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&uv.utilisation.to_le_bytes());
    for c in &uv.corners {
        out.extend_from_slice(&(c.len() as u32).to_le_bytes());
        for p in c {
            out.extend_from_slice(&p.x.to_le_bytes());
            out.extend_from_slice(&p.y.to_le_bytes());
        }
    }
    out
}

/// The unwrap a cache file holds, if it is one, whole, for `key`, with `corners[i]` entries
/// for primitive `i`.
pub fn from_cache_bytes(bytes: &[u8], key: u64, corners: &[usize]) -> Option<LightmapUv> {
    let mut at = 0usize;
    let mut take = |n: usize| -> Option<&[u8]> {
        let b = bytes.get(at..at.checked_add(n)?)?;
        at += n;
        Some(b)
    };
    if take(8)? != CACHE_MAGIC || u64::from_le_bytes(take(8)?.try_into().ok()?) != key {
        return None;
    }
    let mut u32_at = || Some(u32::from_le_bytes(take(4)?.try_into().ok()?));
    let (width, height, charts, prims) = (u32_at()?, u32_at()?, u32_at()?, u32_at()? as usize);
    let utilisation = f32::from_le_bytes(take(4)?.try_into().ok()?);
    if prims != corners.len() {
        return None;
    }
    let mut out = Vec::with_capacity(prims);
    for &want in corners {
        let n = u32::from_le_bytes(take(4)?.try_into().ok()?) as usize;
        if n != want {
            return None;
        }
        let raw = take(n.checked_mul(8)?)?;
        let c: Vec<Vec2> = raw
            .chunks_exact(8)
            .map(|b| {
                Vec2::new(
                    f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
                    f32::from_le_bytes([b[4], b[5], b[6], b[7]]),
                )
            })
            .collect();
        if !c.iter().all(|p| p.is_finite()) {
            return None;
        }
        out.push(c);
    }
    (at == bytes.len()).then_some(LightmapUv {
        width,
        height,
        utilisation,
        charts,
        corners: out,
    })
}

/// [`unwrap`] of the primitives of model file `model` (whose bytes are `bytes`), read from
/// the cache in `lightmap_folder` when it holds this unwrap, else made and written there (a
/// cache that cannot be written is only slower next time). `own_uv1_set_aside` says the
/// primitives are the file's without the UV1 it brings, so that unwrap has a key of its own.
#[allow(clippy::too_many_arguments)]
pub fn cached_unwrap(
    model: &std::path::Path,
    bytes: &[u8],
    prims: &[Primitive],
    own_uv1_set_aside: bool,
    scale: f32,
    texels_per_metre: f64,
    lightmap_folder: &std::path::Path,
    progress: &Progress,
) -> Result<LightmapUv, String> {
    let mut key = unwrap_key(bytes, scale, texels_per_metre);
    if own_uv1_set_aside {
        key = unwrap_key(&key.to_le_bytes(), 0.0, 0.0);
    }
    let cache = cache_path(lightmap_folder, model);
    let corners: Vec<usize> = prims.iter().map(|p| p.mesh.indices.len()).collect();
    if let Some(uv) = std::fs::read(&cache)
        .ok()
        .and_then(|b| from_cache_bytes(&b, key, &corners))
    {
        progress.set(1.0);
        return Ok(uv);
    }
    let uv = unwrap(prims, scale, texels_per_metre, progress)?;
    let _ = crate::io::atomic::write_atomic(&cache, &cache_bytes(key, &uv));
    Ok(uv)
}

/// `mesh` with `uv1` set from one coordinate per entry of its index list: a vertex whose
/// corners have different coordinates (a chart's seam) is split, the copies keeping its
/// position, normal and `uv0`. `None` when `corners` does not match the index list.
pub fn with_corner_uv1(mesh: &Mesh, corners: &[Vec2]) -> Option<Mesh> {
    let (sources, indices) = corner_vertices(&mesh.indices, corners)?;
    fn pick<T: Copy>(v: &[T], sources: &[u32], n: usize) -> Vec<T> {
        if v.len() == n {
            sources.iter().map(|&s| v[s as usize]).collect()
        } else {
            Vec::new()
        }
    }
    let n = mesh.positions.len();
    let mut out = Mesh {
        positions: pick(&mesh.positions, &sources, n),
        normals: pick(&mesh.normals, &sources, n),
        uv0: pick(&mesh.uv0, &sources, n),
        uv1: vec![Vec2::ZERO; sources.len()],
        indices,
    };
    for (k, &i) in out.indices.iter().enumerate() {
        out.uv1[i as usize] = corners[k];
    }
    Some(out)
}

/// The vertices of a mesh whose corners carry `corners`: for each new vertex the old one it
/// copies, and the new index list. One new vertex per distinct (old vertex, coordinate).
pub fn corner_vertices(indices: &[u32], corners: &[Vec2]) -> Option<(Vec<u32>, Vec<u32>)> {
    if corners.len() != indices.len() {
        return None;
    }
    let mut made: HashMap<(u32, [u32; 2]), u32> = HashMap::with_capacity(indices.len());
    let mut sources = Vec::new();
    let out = indices
        .iter()
        .zip(corners)
        .map(|(&i, uv)| {
            let key = (i, [uv.x.to_bits(), uv.y.to_bits()]);
            *made.entry(key).or_insert_with(|| {
                sources.push(i);
                sources.len() as u32 - 1
            })
        })
        .collect();
    Some((sources, out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn a_seam_splits_the_vertices_on_it_and_no_other() {
        // Two triangles sharing the edge 1–2, each on a chart of its own.
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)],
            normals: vec![Vec3::Z; 4],
            uv0: vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE],
            uv1: Vec::new(),
            indices: vec![0, 1, 2, 2, 1, 3],
        };
        let (a, b) = (Vec2::splat(0.1), Vec2::splat(0.6));
        let corners = [
            a,
            a + Vec2::X * 0.1,
            a + Vec2::Y * 0.1,
            b,
            b + Vec2::X * 0.1,
            b + Vec2::Y * 0.1,
        ];
        let out = with_corner_uv1(&mesh, &corners).unwrap();
        assert_eq!(out.positions.len(), 6);
        for (k, &i) in out.indices.iter().enumerate() {
            let was = mesh.indices[k] as usize;
            assert_eq!(out.uv1[i as usize], corners[k]);
            assert_eq!(out.positions[i as usize], mesh.positions[was]);
            assert_eq!(out.uv0[i as usize], mesh.uv0[was]);
        }
        // The same coordinate on both sides of the edge: no split.
        let joined = [a, b, a + Vec2::Y, a + Vec2::Y, b, Vec2::ONE * 0.9];
        assert_eq!(with_corner_uv1(&mesh, &joined).unwrap().positions.len(), 4);
        assert!(with_corner_uv1(&mesh, &corners[..3]).is_none());
    }

    #[test]
    fn the_cache_gives_back_the_unwrap_for_its_key_only_and_refuses_damage() {
        let uv = LightmapUv {
            width: 40,
            height: 24,
            utilisation: 0.7,
            charts: 2,
            corners: vec![vec![Vec2::new(0.1, 0.2); 6], vec![Vec2::new(0.5, 0.25); 3]],
        };
        let key = unwrap_key(b"model bytes", 1.0, 5.0);
        let bytes = cache_bytes(key, &uv);
        assert_eq!(from_cache_bytes(&bytes, key, &[6, 3]), Some(uv.clone()));
        // Another model, scale or density; other primitives; a cut or altered file.
        assert_ne!(unwrap_key(b"model bytes", 2.0, 5.0), key);
        assert_ne!(unwrap_key(b"model bytes", 1.0, 8.0), key);
        assert_ne!(unwrap_key(b"model bytez", 1.0, 5.0), key);
        assert_eq!(from_cache_bytes(&bytes, key ^ 1, &[6, 3]), None);
        assert_eq!(from_cache_bytes(&bytes, key, &[6, 6]), None);
        assert_eq!(
            from_cache_bytes(&bytes[..bytes.len() - 1], key, &[6, 3]),
            None
        );
        let mut nan = bytes.clone();
        let last = nan.len() - 4;
        nan[last..].copy_from_slice(&f32::NAN.to_le_bytes());
        assert_eq!(from_cache_bytes(&nan, key, &[6, 3]), None);
        assert_eq!(from_cache_bytes(b"", key, &[]), None);
    }
}
