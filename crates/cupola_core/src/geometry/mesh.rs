//! The plain triangle mesh every geometry function works on.
//!
//! Positions are in the scene's local frame (metres, `f32`, see [`crate::georef`]).
//! `uv0` carries the material's texture coordinates, `uv1` the lightmap atlas; either may be
//! empty when a mesh has none. Indices are a flat triangle list.

use glam::{Mat4, Vec2, Vec3};
use rayon::prelude::*;

#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uv0: Vec<Vec2>,
    pub uv1: Vec<Vec2>,
    pub indices: Vec<u32>,
}

/// Axis-aligned bounding box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        min: Vec3::splat(f32::INFINITY),
        max: Vec3::splat(f32::NEG_INFINITY),
    };

    pub fn from_points(points: impl IntoIterator<Item = Vec3>) -> Aabb {
        points.into_iter().fold(Aabb::EMPTY, |b, p| b.grow(p))
    }

    pub fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    pub fn union(self, o: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    /// Half the surface area, the quantity the surface-area heuristic compares.
    pub fn half_area(&self) -> f32 {
        if self.is_empty() {
            return 0.0;
        }
        let d = self.size();
        d.x * d.y + d.y * d.z + d.z * d.x
    }
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The three corner positions of triangle `t`.
    pub fn triangle(&self, t: usize) -> [Vec3; 3] {
        let i = &self.indices[3 * t..3 * t + 3];
        [
            self.positions[i[0] as usize],
            self.positions[i[1] as usize],
            self.positions[i[2] as usize],
        ]
    }

    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.positions.iter().copied())
    }

    /// Appends `other`, offsetting its indices. An attribute survives only if both meshes
    /// have it for every vertex, so attributes always stay in step with the positions.
    pub fn append(&mut self, other: &Mesh) {
        fn merge<T: Copy>(mine: &mut Vec<T>, my_len: usize, theirs: &[T], their_len: usize) {
            let mine_ok = mine.len() == my_len && (my_len > 0 || !theirs.is_empty());
            if mine_ok && theirs.len() == their_len {
                mine.extend_from_slice(theirs);
            } else if my_len == 0 && theirs.len() == their_len {
                *mine = theirs.to_vec();
            } else {
                mine.clear();
            }
        }
        let (mine, theirs) = (self.positions.len(), other.positions.len());
        merge(&mut self.normals, mine, &other.normals, theirs);
        merge(&mut self.uv0, mine, &other.uv0, theirs);
        merge(&mut self.uv1, mine, &other.uv1, theirs);
        self.positions.extend_from_slice(&other.positions);
        let base = mine as u32;
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// The mesh with every position and normal moved by `m`.
    pub fn transformed(&self, m: &Mat4) -> Mesh {
        let normal_m = m.inverse().transpose();
        Mesh {
            positions: self
                .positions
                .iter()
                .map(|p| m.transform_point3(*p))
                .collect(),
            normals: self
                .normals
                .iter()
                .map(|n| normal_m.transform_vector3(*n).normalize_or_zero())
                .collect(),
            uv0: self.uv0.clone(),
            uv1: self.uv1.clone(),
            indices: self.indices.clone(),
        }
    }

    /// Area-weighted vertex normals from the triangles.
    pub fn compute_normals(&mut self) {
        let mut n = vec![Vec3::ZERO; self.positions.len()];
        for t in 0..self.triangle_count() {
            let [a, b, c] = self.triangle(t);
            let face = (b - a).cross(c - a);
            for k in 0..3 {
                n[self.indices[3 * t + k] as usize] += face;
            }
        }
        self.normals = n.into_iter().map(|v| v.normalize_or(Vec3::Y)).collect();
    }

    /// The mesh with coincident vertices merged (within `tolerance`), e.g. the vertices a
    /// texture seam splits: what geometry analysis needs, as glTF meshes are split at every
    /// seam. Keeps positions and triangles only; returns the map from old to new vertices.
    pub fn welded(&self, tolerance: f32) -> (Mesh, Vec<u32>) {
        let mut index: std::collections::HashMap<glam::IVec3, u32, CellHash> =
            std::collections::HashMap::with_capacity_and_hasher(self.positions.len(), CellHash);
        let mut positions = Vec::new();
        let map: Vec<u32> = self
            .positions
            .iter()
            .map(|p| {
                let key = (*p / tolerance).round().as_ivec3();
                *index.entry(key).or_insert_with(|| {
                    positions.push(*p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let indices = self.indices.iter().map(|&i| map[i as usize]).collect();
        (
            Mesh {
                positions,
                indices,
                ..Default::default()
            },
            map,
        )
    }

    /// Mean edge length over all triangles (each triangle's three edges averaged); 0 without
    /// triangles.
    pub fn mean_edge_length(&self) -> f64 {
        let tris = self.triangle_count();
        if tris == 0 {
            return 0.0;
        }
        let total: f64 = (0..tris)
            .map(|t| {
                let [a, b, c] = self.triangle(t);
                (a.distance(b) + b.distance(c) + c.distance(a)) as f64 / 3.0
            })
            .sum();
        total / tris as f64
    }

    /// Checks that indices are in range and every position is finite; names the first fault.
    pub fn validate(&self) -> Result<(), MeshError> {
        if !self.indices.len().is_multiple_of(3) {
            return Err(MeshError::IndexCount(self.indices.len()));
        }
        // The usual answer is "valid": a branch-free maximum and finiteness test over the
        // whole lists, and a search for the first fault only when there is one.
        let n = self.positions.len();
        let largest = self
            .indices
            .par_chunks(CHECK_CHUNK)
            .map(|c| c.iter().copied().max().unwrap_or(0))
            .max()
            .unwrap_or(0) as usize;
        let beyond = !self.indices.is_empty() && largest >= n;
        if let Some((k, i)) = beyond
            .then(|| {
                self.indices
                    .iter()
                    .enumerate()
                    .find(|(_, i)| **i as usize >= n)
            })
            .flatten()
        {
            return Err(MeshError::IndexOutOfRange {
                index: k,
                vertex: *i as usize,
                vertices: n,
            });
        }
        let finite = self
            .positions
            .par_chunks(CHECK_CHUNK)
            .all(|c| c.iter().fold(true, |all, p| all & p.is_finite()));
        if let Some((k, p)) = (!finite)
            .then(|| {
                self.positions
                    .iter()
                    .enumerate()
                    .find(|(_, p)| !p.is_finite())
            })
            .flatten()
        {
            return Err(MeshError::NonFinite {
                vertex: k,
                position: *p,
            });
        }
        Ok(())
    }
}

/// What makes a mesh unusable: the first fault [`Mesh::validate`] finds.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error("index count {0} is not a multiple of 3")]
    IndexCount(usize),
    #[error("index {index} refers to vertex {vertex}, but the mesh has {vertices} vertices")]
    IndexOutOfRange {
        index: usize,
        vertex: usize,
        vertices: usize,
    },
    #[error("vertex {vertex} has a non-finite position {position}")]
    NonFinite { vertex: usize, position: Vec3 },
}

/// Elements per task of the whole-list checks: large enough that a task costs more than its
/// scheduling.
const CHECK_CHUNK: usize = 1 << 16;

/// A fast hasher for grid cells: the three coordinates mixed by multiplication (the keys are
/// not chosen by an adversary, so SipHash's protection is not needed here).
#[derive(Clone, Copy, Default)]
struct CellHash;

impl std::hash::BuildHasher for CellHash {
    type Hasher = CellHasher;
    fn build_hasher(&self) -> CellHasher {
        CellHasher(0)
    }
}

struct CellHasher(u64);

impl std::hash::Hasher for CellHasher {
    fn finish(&self) -> u64 {
        // Final avalanche (from splitmix64) so the low bits the table uses are mixed.
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0.rotate_left(8) ^ *b as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        }
    }
    fn write_i32(&mut self, v: i32) {
        self.0 = (self.0.rotate_left(21) ^ v as u32 as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}
