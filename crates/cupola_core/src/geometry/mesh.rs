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
        // The vertices ordered by their cell, then by index, on all cores: where a hash map
        // of the cells took one core's random walk through memory.
        let biased = |v: i32| (v as u32 ^ 1 << 31) as u128;
        let mut order: Vec<u128> = self
            .positions
            .par_iter()
            .enumerate()
            .map(|(i, p)| {
                let c = (*p / tolerance).round().as_ivec3();
                biased(c.x) << 96 | biased(c.y) << 64 | biased(c.z) << 32 | i as u128
            })
            .collect();
        order.par_sort_unstable();
        // Each vertex's first: the least index in its cell.
        let mut first = vec![0u32; self.positions.len()];
        for cell in order.chunk_by(|a, b| a >> 32 == b >> 32) {
            let least = cell[0] as u32;
            for &v in cell {
                first[v as u32 as usize] = least;
            }
        }
        drop(order);
        // Numbered in the order of their first vertices, which come before the others.
        let mut positions = Vec::new();
        let mut map = vec![0u32; self.positions.len()];
        for (i, &f) in first.iter().enumerate() {
            map[i] = if f as usize == i {
                positions.push(self.positions[i]);
                positions.len() as u32 - 1
            } else {
                map[f as usize]
            };
        }
        let indices = self.indices.par_iter().map(|&i| map[i as usize]).collect();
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

#[cfg(test)]
mod tests {
    use super::Mesh;
    use glam::Vec3;

    /// What a weld must give: vertices in the same cell merged into the first of them,
    /// numbered in the order of their first vertices, as a hash map of cells gives it.
    fn welded_by_map(mesh: &Mesh, tolerance: f32) -> (Vec<Vec3>, Vec<u32>) {
        let mut cells = std::collections::HashMap::new();
        let mut positions = Vec::new();
        let map = mesh
            .positions
            .iter()
            .map(|p| {
                *cells
                    .entry((*p / tolerance).round().as_ivec3())
                    .or_insert_with(|| {
                        positions.push(*p);
                        positions.len() as u32 - 1
                    })
            })
            .collect();
        (positions, map)
    }

    #[test]
    fn a_weld_merges_each_cell_into_its_first_vertex_in_order() {
        // Vertices on a coarse lattice, many repeated, some a hair apart across a cell's
        // edge, negative and positive, NaN and the lattice's extremes among them.
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let tolerance = 1e-3;
        let mut positions: Vec<Vec3> = Vec::new();
        for _ in 0..20_000 {
            let r = next();
            let p = if r % 5 == 0 && !positions.is_empty() {
                let q = positions[(r >> 8) as usize % positions.len()];
                q + Vec3::splat(((r >> 40) % 3) as f32 * 0.4e-3)
            } else {
                Vec3::new(
                    ((r >> 8) % 40) as f32 * 0.7e-3 - 0.014,
                    ((r >> 16) % 40) as f32 * 0.5e-3 - 0.01,
                    ((r >> 24) % 4) as f32 * 1e4,
                )
            };
            positions.push(p);
        }
        positions.extend([Vec3::NAN, Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)]);
        let n = positions.len() as u32;
        let mesh = Mesh {
            indices: (0..n).rev().collect::<Vec<u32>>()[..(n as usize / 3) * 3].to_vec(),
            positions,
            ..Default::default()
        };
        let (welded, map) = mesh.welded(tolerance);
        let (positions, expected) = welded_by_map(&mesh, tolerance);
        assert!(positions.len() < mesh.positions.len() / 2, "few merged");
        assert_eq!(map, expected);
        assert_eq!(welded.positions.len(), positions.len());
        for (a, b) in welded.positions.iter().zip(&positions) {
            assert!(a == b || (a.is_nan() && b.is_nan()), "{a} {b}");
        }
        let indices: Vec<u32> = mesh.indices.iter().map(|&i| expected[i as usize]).collect();
        assert_eq!(welded.indices, indices);
    }
}
