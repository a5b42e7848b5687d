//! Horizontal sections (contours) of a mesh and the plan curvature along them.
//!
//! The builders of a dome laid it out course by course, so its construction reads best in
//! horizontal sections: [`contours`] cuts the mesh with planes `y = y₀ + k·spacing` (Y is up
//! in the local frame) and links the cut segments into polylines through the edges they cross.
//! [`plan_curvature`] gives the curvature of a contour in plan at each of its points: the
//! Menger curvature `κ = 4·Area(a, b, c) / (|ab|·|bc|·|ca|)` of the point and the two points
//! about `window_m / 2` of arc length before and after it, so a fine, noisy mesh still reads
//! the designed arcs and straight joints. Closed contours run anticlockwise seen from above
//! (from +Y), so a convex plan has positive curvature.

use crate::geometry::mesh::Mesh;
use glam::{DVec2, DVec3};
use std::collections::HashMap;

/// One section of the mesh at `height`.
#[derive(Clone, Debug, PartialEq)]
pub struct Contour {
    pub height: f64,
    pub polylines: Vec<Polyline>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Polyline {
    pub points: Vec<DVec3>,
    /// Whether the last point joins the first.
    pub closed: bool,
}

impl Polyline {
    pub fn length(&self) -> f64 {
        let n = self.points.len();
        let open: f64 = self.points.windows(2).map(|w| w[0].distance(w[1])).sum();
        if self.closed && n > 1 {
            open + self.points[n - 1].distance(self.points[0])
        } else {
            open
        }
    }
}

/// Sections of `mesh` at `y0 + k·spacing` for every k that meets the mesh.
pub fn contours(mesh: &Mesh, y0: f64, spacing: f64) -> Vec<Contour> {
    assert!(spacing > 0.0, "contour spacing must be positive");
    let y = |i: u32| mesh.positions[i as usize].y as f64;
    // Segments per level, each end identified by the edge it lies on.
    let mut levels: HashMap<i64, Vec<[(u32, u32); 2]>> = HashMap::new();
    for t in 0..mesh.triangle_count() {
        let idx = [
            mesh.indices[3 * t],
            mesh.indices[3 * t + 1],
            mesh.indices[3 * t + 2],
        ];
        let ys = idx.map(y);
        let (lo, hi) = (
            ys.iter().copied().fold(f64::INFINITY, f64::min),
            ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        );
        let (k0, k1) = (
            ((lo - y0) / spacing).ceil() as i64,
            ((hi - y0) / spacing).floor() as i64,
        );
        for k in k0..=k1 {
            let h = y0 + k as f64 * spacing;
            // A vertex exactly on the plane counts as above it, so every crossing is an edge.
            let above = ys.map(|v| v >= h);
            let mut ends = Vec::with_capacity(2);
            for e in 0..3 {
                let (a, b) = (e, (e + 1) % 3);
                if above[a] != above[b] {
                    let (i, j) = (idx[a].min(idx[b]), idx[a].max(idx[b]));
                    ends.push((i, j));
                }
            }
            if let [p, q] = ends[..] {
                levels.entry(k).or_default().push([p, q]);
            }
        }
    }
    let mut out: Vec<Contour> = levels
        .into_iter()
        .map(|(k, segments)| {
            let h = y0 + k as f64 * spacing;
            // A plane that only touches the mesh at a vertex (a pole) leaves loops of no length.
            let polylines: Vec<Polyline> = link(mesh, &segments, h)
                .into_iter()
                .filter(|p| p.length() > 1e-9)
                .collect();
            Contour {
                height: h,
                polylines,
            }
        })
        .filter(|c| !c.polylines.is_empty())
        .collect();
    out.sort_by(|a, b| a.height.total_cmp(&b.height));
    out
}

/// Where the section plane `y = h` crosses the edge (i, j).
fn crossing(mesh: &Mesh, (i, j): (u32, u32), h: f64) -> DVec3 {
    let (a, b) = (
        mesh.positions[i as usize].as_dvec3(),
        mesh.positions[j as usize].as_dvec3(),
    );
    let t = if (b.y - a.y).abs() < 1e-15 {
        0.5
    } else {
        ((h - a.y) / (b.y - a.y)).clamp(0.0, 1.0)
    };
    a + (b - a) * t
}

/// Chains segments that share an edge crossing into polylines: open chains from their ends
/// first (edges crossed once, at the mesh's boundary), then the closed loops.
fn link(mesh: &Mesh, segments: &[[(u32, u32); 2]], h: f64) -> Vec<Polyline> {
    let mut at: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    for (s, seg) in segments.iter().enumerate() {
        for e in seg {
            at.entry(*e).or_default().push(s);
        }
    }
    let mut used = vec![false; segments.len()];
    type Edge = (u32, u32);
    fn walk(
        segments: &[[Edge; 2]],
        at: &HashMap<Edge, Vec<usize>>,
        used: &mut [bool],
        start: Edge,
        first: usize,
    ) -> (Vec<Edge>, bool) {
        let (mut edges, mut tip, mut seg) = (vec![start], start, first);
        loop {
            used[seg] = true;
            let other = if segments[seg][0] == tip {
                segments[seg][1]
            } else {
                segments[seg][0]
            };
            if other == start {
                return (edges, true);
            }
            edges.push(other);
            tip = other;
            match at[&tip].iter().find(|&&s| !used[s]) {
                Some(&s) => seg = s,
                None => return (edges, false),
            }
        }
    }
    let mut ends: Vec<(u32, u32)> = at
        .iter()
        .filter(|(_, v)| v.len() == 1)
        .map(|(e, _)| *e)
        .collect();
    ends.sort_unstable();
    let mut chains = Vec::new();
    for e in ends {
        let s = at[&e][0];
        if !used[s] {
            chains.push(walk(segments, &at, &mut used, e, s));
        }
    }
    for s in 0..segments.len() {
        if !used[s] {
            chains.push(walk(segments, &at, &mut used, segments[s][0], s));
        }
    }
    chains
        .into_iter()
        .map(|(edges, closed)| {
            let mut points: Vec<DVec3> = edges.iter().map(|e| crossing(mesh, *e, h)).collect();
            if closed && signed_area(&points) < 0.0 {
                points.reverse();
            }
            Polyline { points, closed }
        })
        .collect()
}

/// Signed area in plan (x, −z), positive for an anticlockwise loop seen from above.
fn signed_area(points: &[DVec3]) -> f64 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (plan(points[i]), plan(points[(i + 1) % n]));
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5
}

/// Plan coordinates: east and north (x and −z in the local frame).
pub fn plan(p: DVec3) -> DVec2 {
    DVec2::new(p.x, -p.z)
}

/// Signed plan curvature at every point of `line` (1/m), over a window of `window_m` of arc.
pub fn plan_curvature(line: &Polyline, window_m: f64) -> Vec<f64> {
    let n = line.points.len();
    if n < 3 {
        return vec![0.0; n];
    }
    let pts: Vec<DVec2> = line.points.iter().map(|p| plan(*p)).collect();
    let total = line.length();
    let half = (0.5 * window_m).min(total / 3.0);
    // The point about `half` of arc away from i, walking forward (+1) or back (-1).
    let away = |i: usize, dir: isize| -> Option<usize> {
        let (mut j, mut walked) = (i, 0.0);
        while walked < half {
            let next = j as isize + dir;
            let next = if line.closed {
                next.rem_euclid(n as isize) as usize
            } else if (0..n as isize).contains(&next) {
                next as usize
            } else {
                break;
            };
            walked += pts[next].distance(pts[j]);
            j = next;
            if j == i {
                return None;
            }
        }
        (j != i).then_some(j)
    };
    (0..n)
        .map(|i| {
            let (Some(a), Some(c)) = (away(i, -1), away(i, 1)) else {
                return 0.0;
            };
            let (pa, pb, pc) = (pts[a], pts[i], pts[c]);
            let cross = (pb - pa).perp_dot(pc - pb);
            let denom = pa.distance(pb) * pb.distance(pc) * pc.distance(pa);
            if denom < 1e-18 {
                0.0
            } else {
                2.0 * cross / denom
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A UV sphere of radius r with its poles on the Y axis.
    fn sphere(r: f32, rings: usize, segments: usize) -> Mesh {
        let mut m = Mesh::default();
        for i in 0..=rings {
            let phi = std::f32::consts::PI * i as f32 / rings as f32;
            for j in 0..segments {
                let th = std::f32::consts::TAU * j as f32 / segments as f32;
                m.positions
                    .push(Vec3::new(phi.sin() * th.cos(), phi.cos(), phi.sin() * th.sin()) * r);
            }
        }
        for i in 0..rings {
            for j in 0..segments {
                let a = (i * segments + j) as u32;
                let b = (i * segments + (j + 1) % segments) as u32;
                let (c, d) = (b + segments as u32, a + segments as u32);
                m.indices.extend([a, b, c, a, c, d]);
            }
        }
        m
    }

    #[test]
    fn sphere_contours_are_circles_of_the_right_curvature() {
        let r = 10.0;
        let m = sphere(r, 90, 180);
        let cs = contours(&m, 0.0, 2.0);
        assert_eq!(
            cs.len(),
            9,
            "{:?}",
            cs.iter().map(|c| c.height).collect::<Vec<_>>()
        );
        for c in &cs {
            assert_eq!(c.polylines.len(), 1, "at {}", c.height);
            let line = &c.polylines[0];
            assert!(line.closed);
            let radius = (r as f64 * r as f64 - c.height * c.height).sqrt();
            assert!(
                (line.length() - std::f64::consts::TAU * radius).abs()
                    / (std::f64::consts::TAU * radius)
                    < 0.002
            );
            // A window of a few metres looks past the facets of the mesh.
            for k in plan_curvature(line, 3.0) {
                assert!(
                    (k - 1.0 / radius).abs() * radius < 0.01,
                    "κ = {k} at height {}, want {}",
                    c.height,
                    1.0 / radius
                );
            }
            for p in &line.points {
                assert!((p.y - c.height).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn an_open_strip_gives_an_open_contour_with_straight_and_curved_parts() {
        // A vertical wall: 5 m straight, then a quarter circle of radius 2 m, cut at y = 1.
        let mut m = Mesh::default();
        let mut plan_pts = vec![];
        for i in 0..=10 {
            plan_pts.push(DVec2::new(i as f64 * 0.5, 0.0));
        }
        for i in 1..=30 {
            let a = std::f64::consts::FRAC_PI_2 * i as f64 / 30.0;
            plan_pts.push(DVec2::new(5.0 + 2.0 * a.sin(), 2.0 - 2.0 * a.cos()));
        }
        for p in &plan_pts {
            // Plan (east, north) is local (x, -z).
            m.positions.push(Vec3::new(p.x as f32, 0.0, -p.y as f32));
            m.positions.push(Vec3::new(p.x as f32, 2.0, -p.y as f32));
        }
        for i in 0..plan_pts.len() as u32 - 1 {
            m.indices
                .extend([2 * i, 2 * i + 2, 2 * i + 3, 2 * i, 2 * i + 3, 2 * i + 1]);
        }
        let cs = contours(&m, 1.0, 10.0);
        assert_eq!(cs.len(), 1);
        let line = &cs[0].polylines[0];
        assert!(!line.closed);
        // Each quad's diagonal is crossed too: two points per quad.
        assert_eq!(line.points.len(), 2 * plan_pts.len() - 1);
        let k = plan_curvature(line, 0.6);
        let straight = k.iter().take(16).map(|v| v.abs()).fold(0.0, f64::max);
        assert!(straight < 1e-9, "straight part: {straight}");
        // The arc turns left (anticlockwise) with radius 2.
        let arc: Vec<f64> = k[26..74].to_vec();
        assert!(arc.iter().all(|v| (v.abs() - 0.5).abs() < 0.02), "{arc:?}");
    }
}
