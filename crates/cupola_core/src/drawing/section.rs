//! The outline a plane cuts from a surface: every triangle's crossing of the plane, chained
//! into polylines — closed where the surface is closed round the plane, open at its holes
//! and edges.
//!
//! A corner exactly on the plane counts as lying on its positive side (symbolic
//! perturbation), so a plane through vertices or along an edge still cuts each triangle
//! into one segment or none, and neighbouring triangles agree on their shared point. The
//! point on an edge is computed once for both its triangles; copies of a vertex (seams of
//! texture coordinates or normals, meshes that meet) are welded first, so the chains pass
//! them. A triangle with a corner not finite is left out.
//!
//! A closed loop says whether it goes round material: its surfaces' normals, flowing out
//! through it (the sum over its segments of each face's normal along the loop's outward
//! side, times the segment's length), point out of material and into air.

use crate::geometry::Mesh;
use glam::DVec3;
use std::collections::HashMap;

/// A plane: the points `p` with `(p − point)·normal = 0`; `normal` unit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CutPlane {
    pub point: DVec3,
    pub normal: DVec3,
}

impl CutPlane {
    pub fn signed_distance(&self, p: DVec3) -> f64 {
        (p - self.point).dot(self.normal)
    }
}

/// One chain of the outline, in the meshes' frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    pub points: Vec<DVec3>,
    /// The last point joins the first.
    pub closed: bool,
    /// A closed loop whose surfaces face out of it: it goes round material (a wall cut
    /// through), not round air (a room's inner faces).
    pub encloses_solid: bool,
}

impl Outline {
    pub fn length(&self) -> f64 {
        let open: f64 = self.points.windows(2).map(|w| w[0].distance(w[1])).sum();
        match (self.closed, self.points.first(), self.points.last()) {
            (true, Some(a), Some(b)) => open + a.distance(*b),
            _ => open,
        }
    }
}

/// Copies of a vertex closer than this are one vertex of the outline.
pub const WELD_M: f32 = 1e-5;

/// The outline `plane` cuts from `meshes`: polylines whose points lie on the plane, each
/// between two triangles' shared crossing, simplified where three points in a row are in
/// line to within `tolerance` metres. The meshes are welded first (within [`WELD_M`]), so
/// copies of a vertex at a seam or where two meshes meet do not break a chain.
pub fn section_outline(meshes: &[&Mesh], plane: &CutPlane, tolerance: f64) -> Vec<Outline> {
    // One surface of them all, so that chains pass from one mesh to the next where they
    // meet (a wall and its gable, separate nodes).
    // Triangles with a corner not finite are left out before welding, which would take a
    // NaN for a point at the origin.
    let mut all = Mesh::default();
    for mesh in meshes {
        let finite = (0..mesh.triangle_count())
            .filter(|&t| mesh.triangle(t).iter().all(|p| p.is_finite()))
            .flat_map(|t| mesh.indices[3 * t..3 * t + 3].iter().copied());
        all.append(&Mesh {
            positions: mesh.positions.clone(),
            indices: finite.collect(),
            ..Default::default()
        });
    }
    let (welded, _) = all.welded(WELD_M);
    let side: Vec<bool> = welded
        .positions
        .iter()
        .map(|p| plane.signed_distance(p.as_dvec3()) >= 0.0)
        .collect();
    let mut points: Vec<DVec3> = Vec::new();
    let mut index: HashMap<(u32, u32), usize> = HashMap::new();
    let mut segments: Vec<[usize; 2]> = Vec::new();
    let mut normals: Vec<DVec3> = Vec::new();
    for t in 0..welded.triangle_count() {
        let i = &welded.indices[3 * t..3 * t + 3];
        let c = welded.triangle(t);
        let s = [0, 1, 2].map(|k| side[i[k] as usize]);
        if s[0] == s[1] && s[1] == s[2] {
            continue;
        }
        let mut ends = Vec::with_capacity(2);
        for k in 0..3 {
            if s[k] == s[(k + 1) % 3] {
                continue;
            }
            let (a, b) = (i[k].min(i[(k + 1) % 3]), i[k].max(i[(k + 1) % 3]));
            let e = *index.entry((a, b)).or_insert_with(|| {
                let pa = welded.positions[a as usize].as_dvec3();
                let pb = welded.positions[b as usize].as_dvec3();
                let (da, db) = (plane.signed_distance(pa), plane.signed_distance(pb));
                let t = if da == db { 0.5 } else { da / (da - db) };
                points.push(pa + (pb - pa) * t.clamp(0.0, 1.0));
                points.len() - 1
            });
            ends.push(e);
        }
        if let [a, b] = ends[..]
            && a != b
        {
            segments.push([a, b]);
            let [p, q, r] = c.map(|v| v.as_dvec3());
            normals.push((q - p).cross(r - p).normalize_or_zero());
        }
    }
    chain(&points, &segments, &normals, plane.normal)
        .into_iter()
        .map(|o| simplify(o, tolerance))
        .collect()
}

/// Joins segments sharing ends into chains: open ones from their free ends first, then
/// the loops.
fn chain(
    points: &[DVec3],
    segments: &[[usize; 2]],
    normals: &[DVec3],
    across: DVec3,
) -> Vec<Outline> {
    let mut at: Vec<Vec<usize>> = vec![Vec::new(); points.len()];
    for (s, ends) in segments.iter().enumerate() {
        for &e in ends {
            at[e].push(s);
        }
    }
    let mut used = vec![false; segments.len()];
    let mut out = Vec::new();
    let walk = |start: usize, used: &mut Vec<bool>| -> Option<Outline> {
        let mut chain = vec![start];
        let mut here = start;
        // The loop's area about `across`, and its faces' flow out across its right side.
        let (mut area, mut flow) = (0.0, 0.0);
        while let Some(&s) = at[here].iter().find(|&&s| !used[s]) {
            used[s] = true;
            let [a, b] = segments[s];
            let next = if a == here { b } else { a };
            let (p, q) = (points[here], points[next]);
            area += p.cross(q).dot(across);
            flow += (q - p).cross(across).dot(normals[s]);
            here = next;
            if here == start {
                return Some(Outline {
                    points: chain.iter().map(|&i| points[i]).collect(),
                    closed: true,
                    // Walked anticlockwise about `across`, the right side is the outside.
                    encloses_solid: area * flow > 0.0,
                });
            }
            chain.push(here);
        }
        (chain.len() > 1).then(|| Outline {
            points: chain.iter().map(|&i| points[i]).collect(),
            closed: false,
            encloses_solid: false,
        })
    };
    // Free ends (an odd count of segments) start the open chains.
    for (p, segments_at) in at.iter().enumerate() {
        if segments_at.len() % 2 == 1 {
            while segments_at.iter().any(|&s| !used[s]) {
                match walk(p, &mut used) {
                    Some(o) => out.push(o),
                    None => break,
                }
            }
        }
    }
    for s in 0..segments.len() {
        if !used[s] {
            let start = segments[s][0];
            if let Some(o) = walk(start, &mut used) {
                out.push(o);
            }
        }
    }
    out
}

/// Drops the points of a chain that lie within `tolerance` of the line through their
/// neighbours kept (Douglas–Peucker), so a wall cut across many triangles is one segment.
fn simplify(o: Outline, tolerance: f64) -> Outline {
    if tolerance <= 0.0 || o.points.len() < 3 {
        return o;
    }
    let mut pts = o.points.clone();
    if o.closed {
        // A loop starts at its point farthest from its centre: a corner, which stays.
        let centre = pts.iter().sum::<DVec3>() / pts.len() as f64;
        let far = (0..pts.len())
            .max_by(|&a, &b| pts[a].distance(centre).total_cmp(&pts[b].distance(centre)))
            .unwrap_or(0);
        pts.rotate_left(far);
        pts.push(pts[0]);
    }
    let mut keep = vec![false; pts.len()];
    keep[0] = true;
    keep[pts.len() - 1] = true;
    let mut stack = vec![(0, pts.len() - 1)];
    while let Some((i, j)) = stack.pop() {
        if j <= i + 1 {
            continue;
        }
        let (a, b) = (pts[i], pts[j]);
        let ab = b - a;
        let len2 = ab.length_squared();
        let (mut worst, mut at) = (-1.0, i);
        for (k, &p) in pts.iter().enumerate().take(j).skip(i + 1) {
            let d = if len2 == 0.0 {
                p.distance(a)
            } else {
                let t = ((p - a).dot(ab) / len2).clamp(0.0, 1.0);
                p.distance(a + ab * t)
            };
            if d > worst {
                (worst, at) = (d, k);
            }
        }
        if worst > tolerance {
            keep[at] = true;
            stack.push((i, at));
            stack.push((at, j));
        }
    }
    let mut points: Vec<DVec3> = pts
        .into_iter()
        .zip(keep)
        .filter_map(|(p, k)| k.then_some(p))
        .collect();
    if o.closed {
        points.pop();
    }
    Outline {
        points,
        closed: o.closed,
        encloses_solid: o.encloses_solid,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn cube(a: f32) -> Mesh {
        let p = |x: f32, y: f32, z: f32| Vec3::new(x * a, y * a, z * a);
        let positions = vec![
            p(0., 0., 0.),
            p(1., 0., 0.),
            p(1., 1., 0.),
            p(0., 1., 0.),
            p(0., 0., 1.),
            p(1., 0., 1.),
            p(1., 1., 1.),
            p(0., 1., 1.),
        ];
        #[rustfmt::skip]
        let indices = vec![
            0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
            1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7,
        ];
        Mesh {
            positions,
            indices,
            ..Default::default()
        }
    }

    #[test]
    fn a_cube_cut_level_is_one_closed_square() {
        let m = cube(2.0);
        for y in [0.3, 1.0, 1.999] {
            let plane = CutPlane {
                point: DVec3::new(0.0, y, 0.0),
                normal: DVec3::Y,
            };
            let o = section_outline(&[&m], &plane, 1e-6);
            assert_eq!(o.len(), 1, "{o:?}");
            assert!(o[0].closed);
            assert_eq!(o[0].points.len(), 4, "corners only: {:?}", o[0].points);
            assert!((o[0].length() - 8.0).abs() < 1e-9);
            assert!(o[0].points.iter().all(|p| (p.y - y).abs() < 1e-6));
            assert!(o[0].encloses_solid, "the cube's faces face out");
        }
    }

    #[test]
    fn a_room_whose_faces_face_in_encloses_air() {
        let mut m = cube(3.0);
        for t in m.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
        let plane = CutPlane {
            point: DVec3::new(0.0, 1.5, 0.0),
            normal: DVec3::Y,
        };
        let o = section_outline(&[&m], &plane, 1e-6);
        assert!(o[0].closed && !o[0].encloses_solid);
        // The plane's side does not matter.
        let flipped = CutPlane {
            normal: -DVec3::Y,
            ..plane
        };
        assert!(!section_outline(&[&m], &flipped, 1e-6)[0].encloses_solid);
    }

    #[test]
    fn a_plane_through_vertices_still_gives_one_loop() {
        let m = cube(1.0);
        // Through the corners (0,0,0), (1,1,0), (1,1,1), (0,0,1): the cube's diagonal plane.
        let plane = CutPlane {
            point: DVec3::ZERO,
            normal: DVec3::new(1.0, -1.0, 0.0).normalize(),
        };
        let o = section_outline(&[&m], &plane, 1e-9);
        let total: f64 = o.iter().map(Outline::length).sum();
        assert!(o.iter().all(|o| o.closed && o.encloses_solid), "{o:?}");
        assert!((total - (2.0 + 2.0 * 2f64.sqrt())).abs() < 1e-6, "{total}");
    }

    #[test]
    fn an_open_surface_gives_open_chains_and_seams_are_passed() {
        // Two unit squares side by side, the middle vertices copied (a texture seam).
        let positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(2.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        let m = Mesh {
            positions,
            indices: vec![0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7],
            ..Default::default()
        };
        let plane = CutPlane {
            point: DVec3::new(0.0, 0.4, 0.0),
            normal: DVec3::Y,
        };
        let o = section_outline(&[&m], &plane, 1e-9);
        assert_eq!(o.len(), 1, "{o:?}");
        assert!(!o[0].closed);
        assert!((o[0].length() - 2.0).abs() < 1e-9);
        assert_eq!(o[0].points.len(), 2);
    }
}
