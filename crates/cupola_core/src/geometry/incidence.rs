//! Which triangles meet at each vertex of a mesh: the incidence that curvature, zones and
//! contours walk, built once per mesh in linear time.

use crate::geometry::mesh::Mesh;

/// Vertex → the corners at it (positions in the index list), compressed (CSR).
pub struct Incidence {
    start: Vec<u32>,
    corners: Vec<u32>,
}

impl Incidence {
    pub fn new(mesh: &Mesh) -> Incidence {
        Incidence::of_indices(&mesh.indices, mesh.positions.len())
    }

    /// The incidence of a triangle list `indices` over `n` vertices (every index below `n`).
    pub fn of_indices(indices: &[u32], n: usize) -> Incidence {
        let mut count = vec![0u32; n + 1];
        for &i in indices {
            count[i as usize + 1] += 1;
        }
        for v in 0..n {
            count[v + 1] += count[v];
        }
        let mut fill = count.clone();
        let mut corners = vec![0u32; indices.len()];
        for (k, &i) in indices.iter().enumerate() {
            let slot = &mut fill[i as usize];
            corners[*slot as usize] = k as u32;
            *slot += 1;
        }
        Incidence {
            start: count,
            corners,
        }
    }

    /// The corners at vertex `v`: positions in the mesh's index list (triangle = corner / 3).
    pub fn corners(&self, v: usize) -> &[u32] {
        &self.corners[self.start[v] as usize..self.start[v + 1] as usize]
    }

    /// The triangles around vertex `v`.
    pub fn of(&self, v: usize) -> impl Iterator<Item = u32> + '_ {
        self.corners(v).iter().map(|c| c / 3)
    }
}

/// The triangle `t` rotated so that vertex `v` comes first.
pub fn rotated(mesh: &Mesh, t: u32, v: u32) -> [u32; 3] {
    let i = &mesh.indices[3 * t as usize..3 * t as usize + 3];
    if i[0] == v {
        [i[0], i[1], i[2]]
    } else if i[1] == v {
        [i[1], i[2], i[0]]
    } else {
        [i[2], i[0], i[1]]
    }
}
