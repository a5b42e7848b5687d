//! Bands: the horizontal strips of a zone that AMOP projects one by one (the study's
//! `select.loop`).
//!
//! The band boundaries are horizontal levels shared by the whole dome ([`band_levels`]). On a
//! mesh whose vertices lie in horizontal rows (a structured quad grid), each level is moved to
//! the nearest row, so bands are whole loops of faces and no face is cut. On any other mesh
//! the faces that straddle a level are split along it ([`slice`]): the triangle's part within
//! each band becomes triangles of that band, and the points where edges cross a level are
//! shared by both sides, so neighbouring bands meet on one common contour.

use crate::geometry::mesh::Mesh;
use glam::{DVec3, Vec3};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A vertex of a band mesh: a vertex of the (welded) input, or the point where the edge
/// between two input vertices crosses a level.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Key {
    Vertex(u32),
    /// Edge `(low id, high id)` crossing level `level`.
    Cut(u32, u32, u32),
}

/// One triangle of a band: its corners, its band, the input triangle it lies in and the
/// barycentric coordinates of its corners in that triangle (to carry the texture over).
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    pub keys: [Key; 3],
    pub band: u32,
    pub parent: u32,
    pub bary: [Vec3; 3],
}

/// The levels that bound the bands of `mesh`: from its lowest to its highest y, about
/// `band_m` apart, plus `extra` levels (the summit cap's), snapped to rows where the mesh has
/// them. Increasing, at least two.
pub fn band_levels(mesh: &Mesh, band_m: f64, extra: &[f64]) -> Vec<f64> {
    let mut heights: Vec<f32> = mesh.positions.iter().map(|p| p.y).collect();
    heights.sort_unstable_by(f32::total_cmp);
    heights.dedup();
    let (lo, hi) = match (heights.first(), heights.last()) {
        (Some(&lo), Some(&hi)) if hi > lo => (lo as f64, hi as f64),
        _ => return vec![0.0, 1.0],
    };
    let count = ((hi - lo) / band_m - 1e-9).ceil().max(1.0) as usize;
    let mut levels: Vec<f64> = (0..=count)
        .map(|k| lo + (hi - lo) * k as f64 / count as f64)
        .chain(extra.iter().copied().filter(|h| *h > lo && *h < hi))
        .collect();
    // Rows: far fewer distinct heights than vertices.
    if heights.len() * 4 <= mesh.positions.len() {
        for level in &mut levels {
            let i = heights.partition_point(|h| (*h as f64) < *level);
            let below = heights[i.saturating_sub(1)] as f64;
            let above = heights[i.min(heights.len() - 1)] as f64;
            *level = if (*level - below).abs() <= (above - *level).abs() {
                below
            } else {
                above
            };
        }
    }
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    levels
}

/// A vertex this close to a level counts as on it, metres: cutting an edge that near its end
/// would leave a sliver no development can keep the right way up.
pub const SNAP_M: f64 = 0.005;

/// The height a vertex at `y` is sliced at: the level it is within [`SNAP_M`] of, or `y`.
fn sliced_y(y: f64, levels: &[f64]) -> f64 {
    let i = levels.partition_point(|l| *l < y);
    [i.wrapping_sub(1), i]
        .into_iter()
        .filter_map(|k| levels.get(k))
        .copied()
        .find(|l| (l - y).abs() <= SNAP_M)
        .unwrap_or(y)
}

/// Where a [`Key`] lies, in the mesh's frame. A cut point is computed from its edge's
/// endpoints in id order, so every triangle that shares the edge gets the same point.
pub fn position(mesh: &Mesh, levels: &[f64], key: Key) -> DVec3 {
    match key {
        Key::Vertex(v) => mesh.positions[v as usize].as_dvec3(),
        Key::Cut(u, v, level) => {
            let (pu, pv) = (
                mesh.positions[u as usize].as_dvec3(),
                mesh.positions[v as usize].as_dvec3(),
            );
            let (yu, yv) = (sliced_y(pu.y, levels), sliced_y(pv.y, levels));
            let t = (levels[level as usize] - yu) / (yv - yu);
            pu + (pv - pu) * t
        }
    }
}

/// Splits triangles `triangles` of `mesh` into bands between `levels`: every part of a
/// triangle within one band, fanned into triangles of that band, in input order. Parts with
/// no area are left out.
pub fn slice(mesh: &Mesh, levels: &[f64], triangles: &[u32]) -> Vec<Piece> {
    let mut out = Vec::with_capacity(triangles.len() + triangles.len() / 4);
    let mut polygon: Vec<(Key, Vec3, DVec3)> = Vec::with_capacity(8);
    for &t in triangles {
        let ids = [0, 1, 2].map(|k| mesh.indices[3 * t as usize + k]);
        let at = ids.map(|v| mesh.positions[v as usize].as_dvec3());
        // Heights as sliced: vertices near a level on it.
        let p = at.map(|q| DVec3::new(q.x, sliced_y(q.y, levels), q.z));
        let (ymin, ymax) = (
            p[0].y.min(p[1].y).min(p[2].y),
            p[0].y.max(p[1].y).max(p[2].y),
        );
        if ymax <= ymin && ymin.is_finite() {
            // A horizontal triangle lies in the band above its height (the last one at the top).
            let band = levels
                .partition_point(|l| *l <= ymin)
                .clamp(1, levels.len() - 1)
                - 1;
            push_fan(&mut out, t, band as u32, &corners(ids, at));
            continue;
        }
        // Bands k with levels[k] < ymax and levels[k + 1] > ymin.
        let first = levels.partition_point(|l| *l <= ymin).saturating_sub(1);
        let last = levels.partition_point(|l| *l < ymax).min(levels.len() - 1);
        for k in first..last {
            let (lo, hi) = (levels[k], levels[k + 1]);
            polygon.clear();
            for i in 0..3 {
                let j = (i + 1) % 3;
                if p[i].y >= lo && p[i].y <= hi {
                    polygon.push((Key::Vertex(ids[i]), unit(i), at[i]));
                }
                let mut cuts: Vec<(f64, Key, Vec3, DVec3)> = Vec::with_capacity(2);
                for (level, h) in [(k, lo), (k + 1, hi)] {
                    if (p[i].y - h) * (p[j].y - h) < 0.0 {
                        let (u, v) = (ids[i].min(ids[j]), ids[i].max(ids[j]));
                        let key = Key::Cut(u, v, level as u32);
                        let point = position(mesh, levels, key);
                        // Place along i → j, for the barycentric coordinates and the order.
                        let s = (h - p[i].y) / (p[j].y - p[i].y);
                        cuts.push((
                            s,
                            key,
                            unit(i) * (1.0 - s as f32) + unit(j) * s as f32,
                            point,
                        ));
                    }
                }
                cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
                polygon.extend(cuts.into_iter().map(|(_, k, b, at)| (k, b, at)));
            }
            push_fan(&mut out, t, k as u32, &polygon);
        }
    }
    out
}

fn corners(ids: [u32; 3], p: [DVec3; 3]) -> Vec<(Key, Vec3, DVec3)> {
    (0..3)
        .map(|i| (Key::Vertex(ids[i]), unit(i), p[i]))
        .collect()
}

fn unit(i: usize) -> Vec3 {
    let mut e = Vec3::ZERO;
    e[i] = 1.0;
    e
}

/// Fans a convex polygon (in the triangle's winding) from its first corner.
fn push_fan(out: &mut Vec<Piece>, parent: u32, band: u32, polygon: &[(Key, Vec3, DVec3)]) {
    for m in 1..polygon.len().saturating_sub(1) {
        let (a, b, c) = (&polygon[0], &polygon[m], &polygon[m + 1]);
        if (b.2 - a.2).cross(c.2 - a.2).length_squared() <= 1e-24 {
            continue;
        }
        out.push(Piece {
            keys: [a.0, b.0, c.0],
            band,
            parent,
            bary: [a.1, b.1, c.1],
        });
    }
}

/// A band mesh gathered from pieces: each key once, in the order first met.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BandMesh {
    pub keys: Vec<Key>,
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    pub band: Vec<u32>,
    pub parent: Vec<u32>,
    pub bary: Vec<[Vec3; 3]>,
}

impl BandMesh {
    pub fn gather<'a>(
        mesh: &Mesh,
        levels: &[f64],
        pieces: impl IntoIterator<Item = &'a Piece>,
    ) -> BandMesh {
        let mut out = BandMesh::default();
        let mut index: HashMap<Key, u32, BuildHasherDefault<KeyHasher>> = HashMap::default();
        for piece in pieces {
            let tri = piece.keys.map(|k| {
                *index.entry(k).or_insert_with(|| {
                    out.keys.push(k);
                    out.positions.push(position(mesh, levels, k));
                    out.keys.len() as u32 - 1
                })
            });
            out.triangles.push(tri);
            out.band.push(piece.band);
            out.parent.push(piece.parent);
            out.bary.push(piece.bary);
        }
        out
    }
}

/// A multiplicative hash for keys: they are mesh ids, not adversarial input, and the band
/// index is AMOP's busiest map (the README gives the gain over the standard SipHash).
#[derive(Default)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(*b as u64);
        }
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    fn write_isize(&mut self, v: isize) {
        self.write_u64(v as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tall_triangle() -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.3, 1.0, 0.0),
            ],
            indices: vec![0, 1, 2],
            ..Default::default()
        }
    }

    #[test]
    fn a_triangle_across_levels_is_cut_into_bands_of_the_same_area() {
        let mesh = tall_triangle();
        let levels = [0.0, 0.25, 0.5, 0.75, 1.0];
        let pieces = slice(&mesh, &levels, &[0]);
        let bands = BandMesh::gather(&mesh, &levels, &pieces);
        let area = |t: &[u32; 3]| {
            let p = t.map(|i| bands.positions[i as usize]);
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).z
        };
        let total: f64 = bands.triangles.iter().map(area).sum();
        assert!((total - 0.5).abs() < 1e-12, "{total}");
        assert!(
            bands.triangles.iter().all(|t| area(t) > 0.0),
            "winding kept"
        );
        for (t, &b) in bands.triangles.iter().zip(&bands.band) {
            for &v in t {
                let y = bands.positions[v as usize].y;
                assert!(y >= levels[b as usize] - 1e-12 && y <= levels[b as usize + 1] + 1e-12);
            }
        }
        // The barycentric coordinates give back the corner.
        for (t, bary) in bands.triangles.iter().zip(&bands.bary) {
            for k in 0..3 {
                let b = bary[k].as_dvec3();
                let p = mesh.positions.iter().map(|p| p.as_dvec3());
                let q: DVec3 = p.zip([b.x, b.y, b.z]).map(|(p, w)| p * w).sum();
                assert!(q.distance(bands.positions[t[k] as usize]) < 1e-6);
            }
        }
        assert_eq!(*bands.band.iter().max().unwrap(), 3);
    }

    #[test]
    fn neighbours_share_their_cut_points_and_rows_are_not_cut() {
        // Two triangles of a quad, from y = 0 to y = 1: the level at 0.5 cuts their shared
        // diagonal once.
        let mesh = Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        let levels = [0.0, 0.5, 1.0];
        let bands = BandMesh::gather(&mesh, &levels, &slice(&mesh, &levels, &[0, 1]));
        let cuts = bands
            .keys
            .iter()
            .filter(|k| matches!(k, Key::Cut(..)))
            .count();
        assert_eq!(cuts, 3, "{:?}", bands.keys);
        // A mesh in rows: the levels move onto the rows.
        let mut rows = Mesh::default();
        for j in 0..=10 {
            for i in 0..=10 {
                rows.positions
                    .push(Vec3::new(i as f32, 0.115 * j as f32, 0.0));
            }
        }
        let levels = band_levels(&rows, 0.25, &[]);
        let on_row = |l: f64| (0..=10).any(|j| (l - (0.115 * j as f32) as f64).abs() < 1e-9);
        assert!(levels.iter().all(|l| on_row(*l)), "{levels:?}");
        assert!(levels.len() >= 4 && levels.windows(2).all(|w| w[1] > w[0]));
    }
}
