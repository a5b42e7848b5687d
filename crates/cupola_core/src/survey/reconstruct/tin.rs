//! The triangulated irregular network of one surface: a constrained Delaunay triangulation
//! (through the `spade` crate) of its points in the surface's own 2D coordinates, bounded by
//! the points' outline and with every opening a hole.
//!
//! * **Outline.** The surface's edge is the outline the surveyor shot round it, in order, where
//!   there is one (an apse's curved wall, an L-shaped floor: any polygon that does not cross
//!   itself); else its convex hull in its own coordinates, and every point within
//!   `edge_tolerance` of a hull edge is taken to lie on that edge, in order along it: a
//!   surveyor's points along a straight edge are never exactly collinear, and without this a
//!   point a millimetre inside would leave a sliver between itself and the edge. On a traced
//!   outline only openings' points are taken onto it so. The outline is entered as
//!   constraint edges and whatever lies outside it is dropped; openings that reach the edge (a
//!   door) cut into it as before.
//! * **Openings.** Each outline, in the order its points were shot, is a closed polygon of
//!   constraint edges; triangles inside it are dropped. Outlines that cross each other or the
//!   surface's edge are refused, naming the two points of the edge that crosses.
//! * **Duplicates.** Points closer than `merge_distance` are one vertex: the first shot stands,
//!   and the others are reported as merged into it.
//!
//! * **Round.** A surface that goes all the way round (a drum, a tower: a cylinder whose chart
//!   wraps with a `period`) is triangulated across its seam too: the points of its first
//!   quarter are copied one period on, the whole triangulated, one period of triangles kept
//!   and the copies mapped back.
//!
//! Limits: a surface whose points are all on one line, or fewer than three, has no triangles;
//! an opening across a round surface's seam is not cut.

use crate::geometry::boundary::encloses;
use glam::DVec2;
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

/// A triangulated surface: triangles over the input points' indices, counter-clockwise in the
/// surface's coordinates.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tin {
    pub triangles: Vec<[usize; 3]>,
    /// The outline, in order (counter-clockwise).
    pub outline: Vec<usize>,
    /// `(merged, kept)`: points taken as an earlier point closer than the merge distance.
    pub merged: Vec<(usize, usize)>,
}

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TinError {
    /// An edge of an opening's outline crosses another outline or the surface's edge.
    #[error("the outline edge from point {0} to point {1} crosses another outline")]
    Crossing(usize, usize),
    #[error("a point has a coordinate the triangulation cannot take ({0:?})")]
    Coordinate(DVec2),
}

/// Triangulates `points` all the way round a chart whose `x` wraps at `period` (see the
/// module's doc), with the given opening outlines.
pub fn triangulate_round(
    points: &[DVec2],
    period: f64,
    openings: &[Vec<usize>],
    edge_tolerance: f64,
    merge_distance: f64,
) -> Result<Tin, TinError> {
    let start = points.iter().map(|p| p.x).fold(f64::INFINITY, f64::min);
    let mut extended = points.to_vec();
    let mut original: Vec<usize> = (0..points.len()).collect();
    for (i, p) in points.iter().enumerate() {
        if p.x < start + 0.25 * period {
            extended.push(DVec2::new(p.x + period, p.y));
            original.push(i);
        }
    }
    let tin = triangulate(&extended, None, openings, edge_tolerance, merge_distance)?;
    let mut round = Tin::default();
    for t in &tin.triangles {
        let centroid = (extended[t[0]] + extended[t[1]] + extended[t[2]]) / 3.0;
        if centroid.x >= start && centroid.x < start + period {
            let m = t.map(|i| original[i]);
            if m[0] != m[1] && m[1] != m[2] && m[0] != m[2] {
                round.triangles.push(m);
            }
        }
    }
    round.triangles.sort_unstable();
    round.merged = tin
        .merged
        .iter()
        .map(|&(a, b)| (original[a], original[b]))
        .filter(|(a, b)| a != b && *a < points.len())
        .collect();
    round.merged.sort_unstable();
    round.merged.dedup();
    Ok(round)
}

/// Triangulates `points` within the outline `outer` (its convex hull where `None`) with the
/// given opening outlines (indices into `points`).
pub fn triangulate(
    points: &[DVec2],
    outer: Option<&[usize]>,
    openings: &[Vec<usize>],
    edge_tolerance: f64,
    merge_distance: f64,
) -> Result<Tin, TinError> {
    let mut tin = Tin::default();
    let rep = representatives(points, merge_distance, &mut tin.merged);
    let kept: Vec<usize> = (0..points.len()).filter(|&i| rep[i] == i).collect();
    if kept.len() < 3 {
        return Ok(tin);
    }
    let outline = match outer {
        Some(ring) => {
            let mut ring: Vec<usize> = ring.iter().map(|&i| rep[i]).collect();
            ring.dedup();
            while ring.len() > 1 && ring.first() == ring.last() {
                ring.pop();
            }
            if polygon_area(points, &ring) < 0.0 {
                ring.reverse();
            }
            // Traced, the edge is the surveyor's: a point near it but not on it (the inside of
            // a web where it narrows to its springing) stays inside; only an opening's points
            // (a door's feet) join it, so the opening cuts into the edge.
            let on_openings: Vec<usize> = {
                let mut ids: Vec<usize> = openings.iter().flatten().map(|&i| rep[i]).collect();
                ids.sort_unstable();
                ids.dedup();
                ids
            };
            snap_onto(points, &on_openings, &ring, edge_tolerance)
        }
        None => outline(points, &kept, edge_tolerance),
    };
    if outline.len() < 3 || polygon_area(points, &outline).abs() <= 1e-12 * extent2(points, &kept) {
        return Ok(tin);
    }
    let mut cdt: ConstrainedDelaunayTriangulation<Point2<f64>> =
        ConstrainedDelaunayTriangulation::new();
    let mut handle = vec![None; points.len()];
    let mut owner = std::collections::HashMap::new();
    for &i in &kept {
        let p = points[i];
        let clean = |x: f64| if x.abs() < 1e-30 { 0.0 } else { x };
        let h = cdt
            .insert(Point2::new(clean(p.x), clean(p.y)))
            .map_err(|_| TinError::Coordinate(p))?;
        owner.entry(h.index()).or_insert(i);
        handle[i] = Some(h);
    }
    // Merged points and spade's own exact duplicates share the first point's vertex.
    for i in 0..points.len() {
        let h = handle[rep[i]];
        handle[i] = h;
    }
    let openings: Vec<Vec<usize>> = openings
        .iter()
        .map(|o| {
            let mut ring: Vec<usize> = o.iter().map(|&i| rep[i]).collect();
            ring.dedup();
            while ring.len() > 1 && ring.first() == ring.last() {
                ring.pop();
            }
            ring
        })
        .filter(|r| r.len() >= 3)
        .collect();
    let mut constrain = |a: usize, b: usize| -> Result<(), TinError> {
        let (Some(ha), Some(hb)) = (handle[a], handle[b]) else {
            return Ok(());
        };
        if ha == hb || cdt.exists_constraint(ha, hb) {
            return Ok(());
        }
        if !cdt.can_add_constraint(ha, hb) {
            return Err(TinError::Crossing(a, b));
        }
        cdt.add_constraint(ha, hb);
        Ok(())
    };
    for ring in std::iter::once(&outline).chain(&openings) {
        for k in 0..ring.len() {
            constrain(ring[k], ring[(k + 1) % ring.len()])?;
        }
    }
    let scale = extent2(points, &kept);
    let ring_points = |ring: &[usize]| ring.iter().map(|&i| points[i]).collect::<Vec<_>>();
    let outline_points = ring_points(&outline);
    let opening_points: Vec<Vec<DVec2>> = openings.iter().map(|o| ring_points(o)).collect();
    for face in cdt.inner_faces() {
        let v = face.vertices().map(|v| v.fix().index());
        let Some(ids) = v
            .iter()
            .map(|h| owner.get(h).copied())
            .collect::<Option<Vec<usize>>>()
        else {
            continue;
        };
        let [a, b, c] = [ids[0], ids[1], ids[2]];
        let (pa, pb, pc) = (points[a], points[b], points[c]);
        let area = 0.5 * (pb - pa).perp_dot(pc - pa);
        if area.abs() <= 1e-12 * scale {
            continue;
        }
        let centroid = (pa + pb + pc) / 3.0;
        if !encloses(&outline_points, centroid)
            || opening_points.iter().any(|o| encloses(o, centroid))
        {
            continue;
        }
        tin.triangles
            .push(if area > 0.0 { [a, b, c] } else { [a, c, b] });
    }
    tin.triangles.sort_unstable();
    tin.outline = outline;
    Ok(tin)
}

/// Flips interior edges of `tin` while that lowers `cost` of the edge (Dyn, Levin & Rippa
/// 1990, *Data dependent triangulations for piecewise linear interpolation*): a Delaunay
/// triangulation is the best one for a plane, but on a vault the chord of an edge strays from
/// the arch by its span across the curvature, not by its length, and between sections metres
/// apart Delaunay's choice of diagonal is all but arbitrary. Edges of the outline and of the
/// openings never flip; a flip is made only where the two triangles form a convex quad, so the
/// triangulation stays valid in the surface's coordinates.
pub fn flip_edges(
    points: &[DVec2],
    tin: &mut Tin,
    openings: &[Vec<usize>],
    cost: impl Fn(usize, usize) -> f64,
) {
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let mut fixed = std::collections::HashSet::new();
    for ring in std::iter::once(&tin.outline).chain(openings) {
        for k in 0..ring.len() {
            fixed.insert(key(ring[k], ring[(k + 1) % ring.len()]));
        }
    }
    let orient =
        |a: usize, b: usize, c: usize| (points[b] - points[a]).perp_dot(points[c] - points[a]);
    for _ in 0..32 {
        let mut by_edge: std::collections::HashMap<(usize, usize), Vec<usize>> = Default::default();
        for (t, tri) in tin.triangles.iter().enumerate() {
            for k in 0..3 {
                by_edge
                    .entry(key(tri[k], tri[(k + 1) % 3]))
                    .or_default()
                    .push(t);
            }
        }
        let mut edges: Vec<(usize, usize)> = by_edge.keys().copied().collect();
        edges.sort_unstable();
        let mut touched = vec![false; tin.triangles.len()];
        let mut flipped = 0;
        for e in edges {
            let Some(ts) = by_edge.get(&e) else { continue };
            if ts.len() != 2 || fixed.contains(&e) || touched[ts[0]] || touched[ts[1]] {
                continue;
            }
            let (t0, t1) = (ts[0], ts[1]);
            let other = |t: usize| {
                tin.triangles[t]
                    .iter()
                    .copied()
                    .find(|&v| v != e.0 && v != e.1)
            };
            let (Some(c), Some(d)) = (other(t0), other(t1)) else {
                continue;
            };
            if cost(c, d) >= cost(e.0, e.1) * (1.0 - 1e-9) {
                continue;
            }
            // Convex quad: c and d on either side of a–b, a and b on either side of c–d.
            let (a, b) = e;
            if orient(a, b, c) * orient(a, b, d) >= 0.0 || orient(c, d, a) * orient(c, d, b) >= 0.0
            {
                continue;
            }
            let ccw = |x: usize, y: usize, z: usize| {
                if orient(x, y, z) > 0.0 {
                    [x, y, z]
                } else {
                    [x, z, y]
                }
            };
            tin.triangles[t0] = ccw(c, d, a);
            tin.triangles[t1] = ccw(d, c, b);
            touched[t0] = true;
            touched[t1] = true;
            flipped += 1;
        }
        if flipped == 0 {
            break;
        }
    }
    tin.triangles.sort_unstable();
}

/// For each point, the first earlier point closer than `distance` (itself if none).
fn representatives(
    points: &[DVec2],
    distance: f64,
    merged: &mut Vec<(usize, usize)>,
) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| points[a].x.total_cmp(&points[b].x).then(a.cmp(&b)));
    let mut rep: Vec<usize> = (0..points.len()).collect();
    for (k, &i) in order.iter().enumerate() {
        // Earlier points in x order within `distance`: the smallest index wins.
        let mut best = i;
        for &j in order[..k].iter().rev() {
            if points[i].x - points[j].x > distance {
                break;
            }
            if rep[j] == j && j < best && points[i].distance(points[j]) < distance {
                best = j;
            }
        }
        for &j in &order[k + 1..] {
            if points[j].x - points[i].x > distance {
                break;
            }
            if rep[j] == j && j < best && points[i].distance(points[j]) < distance {
                best = j;
            }
        }
        if best != i {
            rep[i] = best;
            merged.push((i, best));
        }
    }
    merged.sort_unstable();
    rep
}

/// The convex hull (Andrew's monotone chain, counter-clockwise) with every point within
/// `tolerance` of a hull edge put on it, in order along the edge.
fn outline(points: &[DVec2], ids: &[usize], tolerance: f64) -> Vec<usize> {
    let mut sorted = ids.to_vec();
    sorted.sort_by(|&a, &b| {
        points[a]
            .x
            .total_cmp(&points[b].x)
            .then(points[a].y.total_cmp(&points[b].y))
    });
    let cross =
        |o: usize, a: usize, b: usize| (points[a] - points[o]).perp_dot(points[b] - points[o]);
    let mut hull: Vec<usize> = Vec::new();
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &usize>> = if pass == 0 {
            Box::new(sorted.iter())
        } else {
            Box::new(sorted.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    if hull.len() < 3 {
        return hull;
    }
    snap_onto(points, ids, &hull, tolerance)
}

/// `ring` with every other point of `ids` within `tolerance` of one of its edges put on that
/// edge, in order along it.
fn snap_onto(points: &[DVec2], ids: &[usize], hull: &[usize], tolerance: f64) -> Vec<usize> {
    let on_hull: std::collections::HashSet<usize> = hull.iter().copied().collect();
    let mut taken = std::collections::HashSet::new();
    let mut ring = Vec::new();
    for k in 0..hull.len() {
        let (a, b) = (hull[k], hull[(k + 1) % hull.len()]);
        let (pa, pb) = (points[a], points[b]);
        let d = pb - pa;
        let len2 = d.length_squared();
        ring.push(a);
        if len2 <= 0.0 {
            continue;
        }
        let mut along: Vec<(f64, usize)> = ids
            .iter()
            .filter(|i| !on_hull.contains(i) && !taken.contains(*i))
            .filter_map(|&i| {
                let t = (points[i] - pa).dot(d) / len2;
                let off = (points[i] - pa).perp_dot(d).abs() / len2.sqrt();
                (t > 0.0 && t < 1.0 && off <= tolerance).then_some((t, i))
            })
            .collect();
        along.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        for (_, i) in along {
            taken.insert(i);
            ring.push(i);
        }
    }
    ring
}

fn polygon_area(points: &[DVec2], ring: &[usize]) -> f64 {
    (0..ring.len())
        .map(|k| points[ring[k]].perp_dot(points[ring[(k + 1) % ring.len()]]))
        .sum::<f64>()
        / 2.0
}

/// The squared extent of the points, for scale-free tolerances.
fn extent2(points: &[DVec2], ids: &[usize]) -> f64 {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for &i in ids {
        lo = lo.min(points[i]);
        hi = hi.max(points[i]);
    }
    (hi - lo).length_squared().max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_wall() -> Vec<DVec2> {
        // A 6 × 4 m wall: its outline every metre, one inner point, and a window.
        let mut p = Vec::new();
        for i in 0..=6 {
            p.push(DVec2::new(i as f64, 0.0));
            p.push(DVec2::new(
                i as f64,
                4.0 + if i % 2 == 0 { 0.002 } else { -0.003 },
            ));
        }
        for j in 1..4 {
            p.push(DVec2::new(0.0, j as f64));
            p.push(DVec2::new(6.0, j as f64));
        }
        p
    }

    #[test]
    fn a_wall_keeps_its_window_open_and_its_edge_free_of_slivers() {
        let mut p = grid_wall();
        let w0 = p.len();
        p.extend([
            DVec2::new(2.0, 1.5),
            DVec2::new(3.5, 1.5),
            DVec2::new(3.5, 3.0),
            DVec2::new(2.0, 3.0),
        ]);
        let tin = triangulate(&p, None, &[(w0..w0 + 4).collect()], 0.01, 0.001).unwrap();
        let area: f64 = tin
            .triangles
            .iter()
            .map(|t| 0.5 * (p[t[1]] - p[t[0]]).perp_dot(p[t[2]] - p[t[0]]))
            .sum();
        // 6 × 4 (the top edge wobbles by millimetres) less the 1.5 × 1.5 window.
        assert!((area - (24.0 - 2.25)).abs() < 0.01, "area {area}");
        assert!(tin.triangles.iter().all(|t| {
            let c = (p[t[0]] + p[t[1]] + p[t[2]]) / 3.0;
            !(c.x > 2.0 && c.x < 3.5 && c.y > 1.5 && c.y < 3.0)
        }));
        // Every point is a vertex, the top edge's wobbling points included.
        for i in 0..p.len() {
            assert!(
                tin.triangles.iter().any(|t| t.contains(&i)),
                "point {i} unused"
            );
        }
        // All twenty points of the wall's edge are on its outline, none of the window's.
        assert_eq!(tin.outline.len(), 20, "{:?}", tin.outline);
    }

    #[test]
    fn crossing_outlines_and_degenerate_input_are_handled() {
        let mut p = grid_wall();
        let w0 = p.len();
        p.extend([
            DVec2::new(2.0, 1.0),
            DVec2::new(4.0, 3.0),
            DVec2::new(4.0, 1.0),
            DVec2::new(2.0, 3.0),
        ]);
        // A bow tie: its own edges cross.
        let e = triangulate(&p, None, &[(w0..w0 + 4).collect()], 0.01, 0.001).unwrap_err();
        assert!(matches!(e, TinError::Crossing(..)), "{e:?}");
        let line: Vec<DVec2> = (0..5).map(|k| DVec2::splat(k as f64)).collect();
        assert!(
            triangulate(&line, None, &[], 0.01, 0.001)
                .unwrap()
                .triangles
                .is_empty()
        );
        let dup = vec![DVec2::ZERO, DVec2::X, DVec2::Y, DVec2::new(1e-5, 0.0)];
        let tin = triangulate(&dup, None, &[], 0.01, 0.001).unwrap();
        assert_eq!(tin.merged, vec![(3, 0)]);
        assert_eq!(tin.triangles.len(), 1);
    }
}
