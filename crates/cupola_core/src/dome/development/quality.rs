//! How faithful a development is: the boundary lengths of the study's Table 1, the
//! distortion over every edge and corner, and the check that the island lies flat without
//! overlapping itself.
//!
//! An island is free of overlaps when no triangle is turned over and its boundary does not
//! cross itself: a map of a surface that keeps every triangle's orientation is locally one to
//! one, and with a simple boundary it is one to one everywhere. Both are checked rather than
//! every pair of triangles.

pub use crate::geometry::boundary::boundary_loops;
use glam::{DVec2, DVec3};

/// Signed area of a closed polygon.
pub fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    0.5 * (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum::<f64>()
}

/// Triangles turned over: `(on the dome, by the development)`. On the dome: the triangle
/// faces away from the side its band is seen from (`facing[t]`, its band's normal), a fold
/// the model itself has. By the development: any other triangle with area that the
/// development turns over or flattens to nothing.
pub fn inverted(
    positions: &[DVec3],
    plane: &[DVec2],
    triangles: &[[u32; 3]],
    facing: impl Fn(usize) -> DVec3,
) -> (usize, usize) {
    let (mut on_dome, mut by_development) = (0, 0);
    for (i, t) in triangles.iter().enumerate() {
        let p = t.map(|v| positions[v as usize]);
        let q = t.map(|v| plane[v as usize]);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        let area3 = 0.5 * cross.length();
        let area2 = 0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]);
        if area3 <= 1e-12 {
            continue;
        }
        if cross.dot(facing(i)) < 0.0 {
            on_dome += 1;
        } else if area2 <= 1e-9 * area3 {
            by_development += 1;
        }
    }
    (on_dome, by_development)
}

/// Pairs of boundary segments that cross, over all loops (segments that share a vertex
/// excepted). Sweeps the segments in order of their least x.
pub fn boundary_crossings(plane: &[DVec2], loops: &[Vec<u32>]) -> usize {
    let mut segments: Vec<(u32, u32)> = loops
        .iter()
        .flat_map(|l| (0..l.len()).map(move |i| (l[i], l[(i + 1) % l.len()])))
        .filter(|(a, b)| a != b)
        .collect();
    let min_x = |s: &(u32, u32)| plane[s.0 as usize].x.min(plane[s.1 as usize].x);
    segments.sort_by(|a, b| min_x(a).total_cmp(&min_x(b)));
    let mut count = 0;
    for (i, s) in segments.iter().enumerate() {
        let max_x = plane[s.0 as usize].x.max(plane[s.1 as usize].x);
        for t in &segments[i + 1..] {
            if min_x(t) > max_x {
                break;
            }
            if s.0 == t.0 || s.0 == t.1 || s.1 == t.0 || s.1 == t.1 {
                continue;
            }
            let [a, b, c, d] = [s.0, s.1, t.0, t.1].map(|v| plane[v as usize]);
            if segments_cross(a, b, c, d) {
                count += 1;
            }
        }
    }
    count
}

fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The four sides of an island's outer boundary, as vertex chains in the boundary's
/// counter-clockwise order: bottom (left to right), right (upwards), top (right to left), left
/// (downwards). The corners are the boundary vertices nearest the corners of the boundary's
/// bounds in a frame that says where each vertex lies on the zone — for a zone of a dome its
/// place around (growing to the right as seen from inside) and its height — so they do not
/// move with how the development bends.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sides {
    pub bottom: Vec<u32>,
    pub right: Vec<u32>,
    pub top: Vec<u32>,
    pub left: Vec<u32>,
}

impl Sides {
    /// The sides of `outer`, a counter-clockwise loop, with `frame` the place of each vertex.
    pub fn of(frame: &[DVec2], outer: &[u32]) -> Sides {
        if outer.len() < 4 {
            return Sides::default();
        }
        let pts: Vec<DVec2> = outer.iter().map(|&v| frame[v as usize]).collect();
        let min = pts.iter().fold(DVec2::splat(f64::MAX), |m, p| m.min(*p));
        let max = pts.iter().fold(DVec2::splat(f64::MIN), |m, p| m.max(*p));
        let size = (max - min).max(DVec2::splat(1e-12));
        let corner = |c: DVec2| {
            (0..pts.len())
                .min_by(|&i, &j| {
                    let d = |k: usize| ((pts[k] - min) / size - c).length_squared();
                    d(i).total_cmp(&d(j))
                })
                .unwrap_or(0)
        };
        let [bl, br, tr, tl] = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ]
        .map(corner);
        let chain = |from: usize, to: usize| {
            let n = outer.len();
            let steps = (to + n - from) % n;
            (0..=steps)
                .map(|k| outer[(from + k) % n])
                .collect::<Vec<u32>>()
        };
        Sides {
            bottom: chain(bl, br),
            right: chain(br, tr),
            top: chain(tr, tl),
            left: chain(tl, bl),
        }
    }
}

/// Length of a vertex chain over some positions.
pub fn chain_length<P: Copy>(
    chain: &[u32],
    at: impl Fn(u32) -> P,
    dist: impl Fn(P, P) -> f64,
) -> f64 {
    chain.windows(2).map(|w| dist(at(w[0]), at(w[1]))).sum()
}

/// Distortion of a development over all its edges and corners.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Distortion {
    /// Largest and RMS |l₂/l₃ − 1| over the edges.
    pub max_linear: f64,
    pub rms_linear: f64,
    /// Area in the plane over area on the surface.
    pub area_ratio: f64,
    /// Largest change of a triangle's corner angle, degrees.
    pub max_angle_deg: f64,
    /// Edges measured.
    pub edges: usize,
}

pub fn distortion(positions: &[DVec3], plane: &[DVec2], triangles: &[[u32; 3]]) -> Distortion {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .filter(|(a, b)| a != b)
        .collect();
    edges.sort_unstable();
    edges.dedup();
    let mut d = Distortion::default();
    let mut sum_sq = 0.0;
    for &(a, b) in &edges {
        let l3 = positions[a as usize].distance(positions[b as usize]);
        if l3 <= 1e-12 {
            continue;
        }
        let l2 = plane[a as usize].distance(plane[b as usize]);
        let e = (l2 / l3 - 1.0).abs();
        d.max_linear = d.max_linear.max(e);
        sum_sq += e * e;
        d.edges += 1;
    }
    if d.edges > 0 {
        d.rms_linear = (sum_sq / d.edges as f64).sqrt();
    }
    let (mut a3, mut a2) = (0.0, 0.0);
    for t in triangles {
        let p = t.map(|v| positions[v as usize]);
        let q = t.map(|v| plane[v as usize]);
        a3 += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        a2 += 0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]);
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let u3 = (p[i] - p[k], p[j] - p[k]);
            let u2 = (q[i] - q[k], q[j] - q[k]);
            if u3.0.length() <= 1e-12 || u3.1.length() <= 1e-12 {
                continue;
            }
            let angle3 = u3.0.angle_between(u3.1);
            let angle2 = u2.0.angle_to(u2.1).abs();
            d.max_angle_deg = d.max_angle_deg.max((angle2 - angle3).abs().to_degrees());
        }
    }
    d.area_ratio = if a3 > 0.0 { a2 / a3 } else { 0.0 };
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 2 grid of squares, counter-clockwise.
    fn grid() -> (Vec<DVec2>, Vec<[u32; 3]>) {
        let mut pts = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                pts.push(DVec2::new(i as f64, j as f64));
            }
        }
        let mut tris = Vec::new();
        for j in 0..2u32 {
            for i in 0..2u32 {
                let a = j * 3 + i;
                tris.push([a, a + 1, a + 4]);
                tris.push([a, a + 4, a + 3]);
            }
        }
        (pts, tris)
    }

    #[test]
    fn a_grid_has_one_loop_four_sides_and_no_fault() {
        let (pts, tris) = grid();
        let loops = boundary_loops(&tris);
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 8);
        let outer: Vec<DVec2> = loops[0].iter().map(|&v| pts[v as usize]).collect();
        assert!((signed_area(&outer) - 4.0).abs() < 1e-12);
        let sides = Sides::of(&pts, &loops[0]);
        assert_eq!(sides.bottom, vec![0, 1, 2]);
        assert_eq!(sides.right, vec![2, 5, 8]);
        assert_eq!(sides.top, vec![8, 7, 6]);
        assert_eq!(sides.left, vec![6, 3, 0]);
        let flat: Vec<DVec3> = pts.iter().map(|p| p.extend(0.0)).collect();
        assert_eq!(inverted(&flat, &pts, &tris, |_| DVec3::Z), (0, 0));
        assert_eq!(boundary_crossings(&pts, &loops), 0);
        let d = distortion(&flat, &pts, &tris);
        assert!(d.max_linear < 1e-12 && (d.area_ratio - 1.0).abs() < 1e-12);
        assert!(d.max_angle_deg < 1e-9 && d.edges == 16);
    }

    #[test]
    fn a_fold_and_a_crossing_are_found() {
        let (mut pts, tris) = grid();
        let flat: Vec<DVec3> = pts.iter().map(|p| p.extend(0.0)).collect();
        // Pull the middle vertex beyond the right edge: triangles turn over.
        pts[4] = DVec2::new(2.5, 1.0);
        let (on_dome, by_development) = inverted(&flat, &pts, &tris, |_| DVec3::Z);
        assert!(on_dome == 0 && by_development > 0);
        // A fold of the model is the model's, not the development's.
        let (on_dome, by_development) = inverted(&flat, &pts, &tris, |_| DVec3::NEG_Z);
        assert!(on_dome == tris.len() && by_development == 0);
        // Push a boundary vertex across the opposite side.
        let (mut pts, _) = grid();
        pts[3] = DVec2::new(2.5, 1.0);
        assert!(boundary_crossings(&pts, &boundary_loops(&tris)) > 0);
    }
}
