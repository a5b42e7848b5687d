//! The texels of a lightmap on the model: for each texel of the atlas, the point of the
//! surface it stands for and that point's normal.
//!
//! Triangles are rasterised in UV1 space. A texel whose centre lies in a triangle takes the
//! point under its centre. Rasterisation is conservative: a texel that a triangle only
//! touches — the triangle too thin, or the texel on a chart's edge — takes the triangle's
//! point nearest its centre, so every triangle has texels and no texel a chart covers is
//! left out (the baker then lights the real surface, not a point off it). Where two
//! triangles claim a texel, the one holding its centre wins.
//!
//! [`atlas_metres`] reads the atlas's size in metres back from a model (UV1 area against
//! surface area), so a resolution can be chosen in texels per metre; [`TexelMap::utilisation`]
//! is the share of the atlas the charts cover.

use crate::geometry::mesh::Mesh;
use glam::{Vec2, Vec3};

/// The surface point a texel stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texel {
    pub position: Vec3,
    /// The interpolated vertex normal (unit).
    pub normal: Vec3,
    /// The triangle's own normal (unit), for offsetting rays off the surface.
    pub face_normal: Vec3,
    pub mesh: u32,
    pub triangle: u32,
    /// Whether the texel's centre lies in its triangle (otherwise it only touches it).
    pub inside: bool,
}

/// A lightmap's texels, row by row from the top (v = 0).
#[derive(Clone, Debug, PartialEq)]
pub struct TexelMap {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Option<Texel>>,
}

impl TexelMap {
    /// The share of the atlas's texels that the charts cover.
    pub fn utilisation(&self) -> f32 {
        let used = self.texels.iter().filter(|t| t.is_some()).count();
        used as f32 / self.texels.len().max(1) as f32
    }

    pub fn covered(&self) -> usize {
        self.texels.iter().filter(|t| t.is_some()).count()
    }
}

/// The side of the atlas in metres of surface at the model's main texel density: the median
/// over triangles of √(surface area / UV1 area). `None` without UV1 or area.
pub fn atlas_metres(meshes: &[&Mesh]) -> Option<f32> {
    let mut ratios = Vec::new();
    for m in meshes {
        if m.uv1.len() != m.positions.len() {
            continue;
        }
        for t in m.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let area = (m.positions[b] - m.positions[a])
                .cross(m.positions[c] - m.positions[a])
                .length();
            let uv = (m.uv1[b] - m.uv1[a]).perp_dot(m.uv1[c] - m.uv1[a]).abs();
            if area > 1e-8 && uv > 1e-12 {
                ratios.push((area / uv).sqrt());
            }
        }
    }
    if ratios.is_empty() {
        return None;
    }
    let mid = ratios.len() / 2;
    let (_, median, _) = ratios.select_nth_unstable_by(mid, f32::total_cmp);
    Some(*median)
}

/// The texels of a `width` × `height` lightmap over the meshes' UV1 (`[0, 1]²`, v down).
/// Meshes without UV1 have no texels.
pub fn rasterize(meshes: &[&Mesh], width: u32, height: u32) -> TexelMap {
    let (w, h) = (width as usize, height as usize);
    let mut texels: Vec<Option<Texel>> = vec![None; w * h];
    let size = Vec2::new(width as f32, height as f32);
    // Centres first, then the touched texels still empty: a texel's centre beats a touch.
    for pass in [true, false] {
        for (mi, m) in meshes.iter().enumerate() {
            if m.uv1.len() != m.positions.len() || m.normals.len() != m.positions.len() {
                continue;
            }
            for (ti, t) in m.indices.chunks_exact(3).enumerate() {
                let idx = [t[0], t[1], t[2]].map(|i| i as usize);
                let uv = idx.map(|i| m.uv1[i] * size);
                let p = idx.map(|i| m.positions[i]);
                let face = (p[1] - p[0]).cross(p[2] - p[0]);
                let Some(face) = face.try_normalize() else {
                    continue;
                };
                let det = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
                if det.abs() < 1e-12 || !uv.iter().all(|u| u.is_finite()) {
                    continue;
                }
                let lo = uv[0].min(uv[1]).min(uv[2]).floor().max(Vec2::ZERO);
                let hi = (uv[0].max(uv[1]).max(uv[2]).ceil()).min(size);
                for y in lo.y as usize..hi.y as usize {
                    for x in lo.x as usize..hi.x as usize {
                        let slot = &mut texels[y * w + x];
                        if slot.is_some_and(|s| s.inside || !pass) {
                            continue;
                        }
                        let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                        let bary = barycentric(centre, uv, det);
                        let inside = bary.min_element() >= 0.0;
                        let bary = if inside {
                            bary
                        } else if pass {
                            continue;
                        } else {
                            // Touched: the triangle's point nearest the centre, if within
                            // the texel (half its diagonal).
                            let q = nearest_in_triangle(centre, uv);
                            if q.distance(centre) > std::f32::consts::FRAC_1_SQRT_2 {
                                continue;
                            }
                            barycentric(q, uv, det).max(Vec3::ZERO)
                        };
                        let bary = bary / bary.element_sum().max(1e-12);
                        let position = p[0] * bary.x + p[1] * bary.y + p[2] * bary.z;
                        let n = idx.map(|i| m.normals[i]);
                        let normal = (n[0] * bary.x + n[1] * bary.y + n[2] * bary.z)
                            .try_normalize()
                            .unwrap_or(face);
                        *slot = Some(Texel {
                            position,
                            normal,
                            face_normal: if face.dot(normal) < 0.0 { -face } else { face },
                            mesh: mi as u32,
                            triangle: ti as u32,
                            inside,
                        });
                    }
                }
            }
        }
    }
    TexelMap {
        width,
        height,
        texels,
    }
}

/// Barycentric weights of `q` in triangle `t` (twice its signed area `det`).
fn barycentric(q: Vec2, t: [Vec2; 3], det: f32) -> Vec3 {
    let b1 = (q - t[0]).perp_dot(t[2] - t[0]) / det;
    let b2 = (t[1] - t[0]).perp_dot(q - t[0]) / det;
    Vec3::new(1.0 - b1 - b2, b1, b2)
}

/// The point of triangle `t` (2D) nearest `q`.
fn nearest_in_triangle(q: Vec2, t: [Vec2; 3]) -> Vec2 {
    let seg = |a: Vec2, b: Vec2| {
        let d = b - a;
        let s = ((q - a).dot(d) / d.length_squared().max(1e-20)).clamp(0.0, 1.0);
        a + d * s
    };
    [seg(t[0], t[1]), seg(t[1], t[2]), seg(t[2], t[0])]
        .into_iter()
        .min_by(|a, b| a.distance_squared(q).total_cmp(&b.distance_squared(q)))
        .unwrap_or(t[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad(uv: [Vec2; 4]) -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, 0.0),
                Vec3::new(2.0, 0.0, 2.0),
                Vec3::new(0.0, 0.0, 2.0),
            ],
            normals: vec![Vec3::Y; 4],
            uv0: vec![],
            uv1: uv.to_vec(),
            indices: vec![0, 2, 1, 0, 3, 2],
        }
    }

    #[test]
    fn a_chart_covers_its_texels_and_thin_triangles_get_texels_too() {
        let m = quad([
            Vec2::new(0.0, 0.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(0.5, 0.5),
            Vec2::new(0.0, 0.5),
        ]);
        let map = rasterize(&[&m], 16, 16);
        assert_eq!(map.covered(), 64);
        assert!((map.utilisation() - 0.25).abs() < 1e-6);
        let t = map.texels[0].unwrap();
        assert!(t.inside && (t.normal - Vec3::Y).length() < 1e-6);
        // Texel (0, 0) stands for the surface point under its centre: 1/16 of 2 m in.
        assert!(
            (t.position - Vec3::new(0.125, 0.0, 0.125)).length() < 1e-5,
            "{t:?}"
        );
        assert!((atlas_metres(&[&m]).unwrap() - 4.0).abs() < 1e-4);
        // A sliver a tenth of a texel wide holds no centre, yet has its texels.
        let sliver = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, 0.01)],
            normals: vec![Vec3::Y; 3],
            uv0: vec![],
            uv1: vec![
                Vec2::new(0.1, 0.5),
                Vec2::new(0.9, 0.5),
                Vec2::new(0.9, 0.5 + 0.1 / 16.0),
            ],
            indices: vec![0, 1, 2],
        };
        let map = rasterize(&[&sliver], 16, 16);
        assert!(map.covered() >= 12, "{} texels", map.covered());
        assert!(map.texels.iter().flatten().all(|t| !t.inside));
    }
}
