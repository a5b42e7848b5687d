//! A hierarchy over a point cloud's points, for picking the point under a cursor and for
//! cutting the cloud into pieces that are drawn, culled and thinned out one by one.
//!
//! [`PointIndex::build`] reorders the points into a k-d tree's order: each node's points are
//! split at their median along the node's longest side, down to leaves of [`LEAF`] points,
//! so every node's points lie next to each other in [`PointIndex::points`] and neighbours in
//! space are neighbours in memory. The tree's shape follows from the count alone; its boxes
//! are computed after the split. A subtree of at most a given count is a [`Piece`] of the
//! cloud ([`PointIndex::pieces`]): the walkthrough draws one mesh per piece, and because a
//! piece's points are in tree order, every `k`-th of them is an even sample of it.
//!
//! [`PointIndex::pick`] answers the point a ray designates: of the points within a cone about
//! the ray (its half-angle the width of a few pixels), the one nearest the ray's axis among
//! those at the front — no farther than the cone's radius behind the front-most — so a pick
//! lands on the surface the user sees, not on a point behind it a little nearer the axis.
//! Nodes are visited nearer first and pruned by the front found.
//!
//! Why not a k-d tree crate (kiddo): their queries are the nearest points to a point, and a
//! pick asks for the nearest to a ray, in a cone; the splits are the same.

use crate::geometry::bvh::Ray;
use crate::geometry::mesh::Aabb;
use glam::Vec3;

/// Points in a leaf.
pub const LEAF: usize = 8;
/// Below this many points a node is split on the calling thread.
const PARALLEL_FROM: usize = 1 << 15;

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// The node's points: `points[start..end]`.
    start: u32,
    end: u32,
    /// The right child's index (the left one follows the node); zero for a leaf.
    right: u32,
}

/// A k-d tree over points (see the module's documentation).
#[derive(Clone, Debug, Default)]
pub struct PointIndex {
    /// The points in the tree's order.
    pub points: Vec<Vec3>,
    /// Each point's index in the slice the index was built from.
    pub order: Vec<u32>,
    nodes: Vec<Node>,
}

/// A subtree: points `start..end` of [`PointIndex::points`] and their box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    pub start: usize,
    pub end: usize,
    pub bounds: Aabb,
}

/// The point a ray designates ([`PointIndex::pick`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointHit {
    /// The point's place in [`PointIndex::points`].
    pub slot: usize,
    /// Its distance along the ray (in units of the ray's direction, made unit here).
    pub t: f32,
    /// Its distance from the ray's axis over `t`: the tangent of its angle off the axis.
    pub off_axis: f32,
}

impl PointIndex {
    /// The tree over `points` (non-finite points are not expected: the readers refuse them).
    pub fn build(points: &[Vec3]) -> PointIndex {
        assert!(
            points.len() < u32::MAX as usize,
            "a cloud of {} points is more than an index holds",
            points.len()
        );
        let mut items: Vec<(Vec3, u32)> = points
            .iter()
            .enumerate()
            .map(|(i, p)| (*p, i as u32))
            .collect();
        split(&mut items);
        let (points, order) = items.into_iter().unzip();
        let mut index = PointIndex {
            points,
            order,
            nodes: Vec::new(),
        };
        if !index.points.is_empty() {
            index.nodes.reserve(2 * index.points.len() / LEAF + 1);
            index.add_node(0, index.points.len());
        }
        index
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The box of every point.
    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// Bytes the index holds.
    pub fn bytes(&self) -> usize {
        self.points.len() * (size_of::<Vec3>() + size_of::<u32>())
            + self.nodes.len() * size_of::<Node>()
    }

    /// Appends the node over `start..end` and its subtree (preorder); returns its index.
    fn add_node(&mut self, start: usize, end: usize) -> usize {
        let at = self.nodes.len();
        self.nodes.push(Node {
            bounds: Aabb::EMPTY,
            start: start as u32,
            end: end as u32,
            right: 0,
        });
        let bounds = if end - start <= LEAF {
            Aabb::from_points(self.points[start..end].iter().copied())
        } else {
            let mid = start + (end - start) / 2;
            let left = self.add_node(start, mid);
            let right = self.add_node(mid, end);
            self.nodes[at].right = right as u32;
            self.nodes[left].bounds.union(self.nodes[right].bounds)
        };
        self.nodes[at].bounds = bounds;
        at
    }

    /// The largest subtrees of at most `most` points, in the points' order: they cover every
    /// point once.
    pub fn pieces(&self, most: usize) -> Vec<Piece> {
        let mut out = Vec::new();
        let mut stack = if self.nodes.is_empty() {
            vec![]
        } else {
            vec![0]
        };
        while let Some(i) = stack.pop() {
            let n = self.nodes[i];
            if (n.end - n.start) as usize <= most.max(LEAF) || n.right == 0 {
                out.push(Piece {
                    start: n.start as usize,
                    end: n.end as usize,
                    bounds: n.bounds,
                });
            } else {
                stack.push(n.right as usize);
                stack.push(i + 1);
            }
        }
        out
    }

    /// The point `ray` designates: within `spread` (the tangent of the cone's half-angle)
    /// of its axis and nearer than `t_max`, the one nearest the axis among the front ones
    /// (module documentation). `None` when the cone holds no point.
    pub fn pick(&self, ray: &Ray, spread: f32, t_max: f32) -> Option<PointHit> {
        let len = ray.dir.length();
        if self.nodes.is_empty() || len == 0.0 || !len.is_finite() {
            return None;
        }
        let (o, d) = (ray.origin, ray.dir / len);
        let t_max = t_max * len;
        // The front-most point in the cone, then the candidates up to a cone's radius behind it.
        let mut front = f32::INFINITY;
        let mut near: Vec<(usize, f32, f32)> = Vec::new();
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i];
            let (t_near, t_far, axis) = along(&n.bounds, o, d);
            if t_far <= 0.0 || t_near > t_max || t_near > front * (1.0 + spread) {
                continue;
            }
            if axis > spread * t_far {
                continue;
            }
            if n.right == 0 {
                for slot in n.start as usize..n.end as usize {
                    let to = self.points[slot] - o;
                    let t = to.dot(d);
                    if t <= 0.0 || t > t_max {
                        continue;
                    }
                    // The rejection, not √(|to|² − t²): that cancels to noise near the axis.
                    let off = (to - d * t).length();
                    if off <= spread * t {
                        front = front.min(t);
                        near.push((slot, t, off / t));
                    }
                }
                continue;
            }
            // The nearer child is visited first.
            self.push_children(&mut stack, i, |b| ((b.min + b.max) * 0.5 - o).dot(d));
        }
        let behind = front * (1.0 + spread);
        near.into_iter()
            .filter(|&(_, t, _)| t <= behind)
            .min_by(|a, b| a.2.total_cmp(&b.2).then(a.1.total_cmp(&b.1)))
            .map(|(slot, t, off_axis)| PointHit {
                slot,
                t: t / len,
                off_axis,
            })
    }

    /// The first point along `ray` within `reach` of its axis, from its origin up to `t_max`:
    /// its slot and its distance along the ray (in the ray's units). What a ray meets on a
    /// cloud taken as a surface `reach` thick: the walker's probes ([`crate::visit::step`]).
    pub fn first_along(&self, ray: &Ray, reach: f32, t_max: f32) -> Option<(usize, f32)> {
        let len = ray.dir.length();
        if self.nodes.is_empty() || len == 0.0 || !len.is_finite() {
            return None;
        }
        let (o, d) = (ray.origin, ray.dir / len);
        let mut best: Option<(usize, f32)> = None;
        let mut limit = t_max * len;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i];
            let (t_near, t_far, axis) = along(&n.bounds, o, d);
            if t_far < 0.0 || t_near > limit || axis > reach {
                continue;
            }
            if n.right == 0 {
                for slot in n.start as usize..n.end as usize {
                    let to = self.points[slot] - o;
                    let t = to.dot(d);
                    if (0.0..=limit).contains(&t) && (to - d * t).length() <= reach {
                        limit = t;
                        best = Some((slot, t / len));
                    }
                }
                continue;
            }
            // The nearer child is visited first, so the limit prunes the farther.
            self.push_children(&mut stack, i, |b| ((b.min + b.max) * 0.5 - o).dot(d));
        }
        best
    }

    /// Appends to `out` the slots of the points within `radius` of `centre`.
    pub fn within(&self, centre: Vec3, radius: f32, out: &mut Vec<usize>) {
        if self.nodes.is_empty() {
            return;
        }
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i];
            if box_distance(&n.bounds, centre) > radius {
                continue;
            }
            if n.right == 0 {
                out.extend(
                    (n.start as usize..n.end as usize)
                        .filter(|&s| self.points[s].distance(centre) <= radius),
                );
            } else {
                stack.push(n.right as usize);
                stack.push(i + 1);
            }
        }
    }

    /// The distance from the point in `slot` to the nearest other point (`None` for a cloud
    /// of one).
    pub fn nearest_other(&self, slot: usize) -> Option<f32> {
        let p = *self.points.get(slot)?;
        let mut best = f32::INFINITY;
        let mut stack = vec![0usize];
        while let Some(i) = stack.pop() {
            let n = self.nodes[i];
            if box_distance(&n.bounds, p) >= best {
                continue;
            }
            if n.right == 0 {
                for s in n.start as usize..n.end as usize {
                    if s != slot {
                        best = best.min(self.points[s].distance(p));
                    }
                }
                continue;
            }
            self.push_children(&mut stack, i, |b| box_distance(b, p));
        }
        best.is_finite().then_some(best)
    }

    /// The points' typical spacing: the median distance to the nearest other point, over an
    /// even sample of at most `sample` points (`None` below two points).
    pub fn spacing(&self, sample: usize) -> Option<f32> {
        let n = self.points.len();
        if n < 2 {
            return None;
        }
        let step = n.div_ceil(sample.max(1));
        let mut gaps: Vec<f32> = (0..n)
            .step_by(step)
            .filter_map(|s| self.nearest_other(s))
            .collect();
        let mid = gaps.len() / 2;
        gaps.select_nth_unstable_by(mid, f32::total_cmp);
        Some(gaps[mid])
    }

    /// Pushes inner node `i`'s two children on a depth-first `stack`, the one of least `key`
    /// (of its box) last, so that it is visited first.
    fn push_children(&self, stack: &mut Vec<usize>, i: usize, key: impl Fn(&Aabb) -> f32) {
        let (l, r) = (i + 1, self.nodes[i].right as usize);
        if key(&self.nodes[l].bounds) <= key(&self.nodes[r].bounds) {
            stack.extend([r, l]);
        } else {
            stack.extend([l, r]);
        }
    }
}

/// Where the sphere round box `b` lies along the line from `o` in unit direction `d`: the
/// nearest and farthest distances along it that the sphere spans, and how far the sphere
/// stands off it (its centre's distance from the line less its radius).
fn along(b: &Aabb, o: Vec3, d: Vec3) -> (f32, f32, f32) {
    let r = (b.max - b.min).length() * 0.5;
    let to = (b.min + b.max) * 0.5 - o;
    let tc = to.dot(d);
    (tc - r, tc + r, (to - d * tc).length() - r)
}

/// The distance from `p` to the box (zero inside).
fn box_distance(b: &Aabb, p: Vec3) -> f32 {
    (b.min - p).max(p - b.max).max(Vec3::ZERO).length()
}

/// Orders `items` into the tree's order: halves at the median of the longest side.
fn split(items: &mut [(Vec3, u32)]) {
    if items.len() <= LEAF {
        return;
    }
    let b = Aabb::from_points(items.iter().map(|(p, _)| *p));
    let e = b.max - b.min;
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| a.0[axis].total_cmp(&b.0[axis]));
    let (left, right) = items.split_at_mut(mid);
    if left.len() + right.len() >= PARALLEL_FROM {
        rayon::join(|| split(left), || split(right));
    } else {
        split(left);
        split(right);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::Rng;

    fn cloud(n: usize, seed: u64) -> Vec<Vec3> {
        let mut rng = Rng::new(seed);
        (0..n)
            .map(|_| {
                Vec3::new(
                    rng.unit() as f32 * 10.0 - 5.0,
                    rng.unit() as f32 * 4.0,
                    rng.unit() as f32 * 6.0 - 3.0,
                )
            })
            .collect()
    }

    /// The same answer by looking at every point.
    fn brute(points: &[Vec3], ray: &Ray, spread: f32) -> Option<usize> {
        let d = ray.dir / ray.dir.length();
        let inside: Vec<(usize, f32, f32)> = points
            .iter()
            .enumerate()
            .filter_map(|(i, p)| {
                let to = *p - ray.origin;
                let t = to.dot(d);
                let off = (to - d * t).length();
                (t > 0.0 && off <= spread * t).then_some((i, t, off / t))
            })
            .collect();
        let front = inside.iter().map(|c| c.1).fold(f32::INFINITY, f32::min);
        inside
            .into_iter()
            .filter(|c| c.1 <= front * (1.0 + spread))
            .min_by(|a, b| a.2.total_cmp(&b.2).then(a.1.total_cmp(&b.1)))
            .map(|c| c.0)
    }

    #[test]
    fn every_point_is_kept_once_and_pieces_cover_them_in_order() {
        let points = cloud(10_007, 3);
        let index = PointIndex::build(&points);
        let mut seen = vec![false; points.len()];
        for (slot, &i) in index.order.iter().enumerate() {
            assert!(!seen[i as usize]);
            seen[i as usize] = true;
            assert_eq!(index.points[slot], points[i as usize]);
        }
        let pieces = index.pieces(1000);
        assert_eq!(pieces[0].start, 0);
        assert_eq!(pieces.last().unwrap().end, points.len());
        for w in pieces.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
        for p in &pieces {
            assert!(p.end - p.start <= 1000 && p.end - p.start > 250);
            for q in &index.points[p.start..p.end] {
                assert!(q.cmpge(p.bounds.min).all() && q.cmple(p.bounds.max).all());
            }
        }
    }

    #[test]
    fn a_pick_is_the_one_an_exhaustive_search_finds() {
        let points = cloud(20_000, 11);
        let index = PointIndex::build(&points);
        let mut rng = Rng::new(5);
        let mut hits = 0;
        for _ in 0..400 {
            let origin = Vec3::new(0.0, 2.0, 12.0)
                + Vec3::new(rng.unit() as f32, rng.unit() as f32, rng.unit() as f32);
            let target = Vec3::new(
                rng.unit() as f32 * 10.0 - 5.0,
                rng.unit() as f32 * 4.0,
                rng.unit() as f32 * 6.0 - 3.0,
            );
            let ray = Ray::new(origin, (target - origin) * 3.0);
            let spread = 0.002;
            let got = index.pick(&ray, spread, f32::INFINITY);
            let want = brute(&points, &ray, spread);
            assert_eq!(got.map(|h| index.order[h.slot] as usize), want);
            if let Some(h) = got {
                hits += 1;
                // `t` is in the ray's own units: the point lies within the cone there.
                let off = (ray.at(h.t) - index.points[h.slot]).length();
                assert!(
                    off <= spread * h.t * ray.dir.length() * 1.001 + 1e-5,
                    "{off}"
                );
            }
        }
        assert!(hits > 150, "{hits} of 400 rays met a point");
    }

    #[test]
    fn first_along_within_and_nearest_are_what_looking_at_every_point_finds() {
        let points = cloud(20_000, 17);
        let index = PointIndex::build(&points);
        let mut rng = Rng::new(23);
        let mut met = 0;
        for _ in 0..300 {
            let origin = Vec3::new(
                rng.unit() as f32 * 10.0 - 5.0,
                rng.unit() as f32 * 4.0,
                rng.unit() as f32 * 6.0 - 3.0,
            );
            let a = rng.unit() as f32 * std::f32::consts::TAU;
            let ray = Ray::new(
                origin,
                Vec3::new(a.cos(), rng.unit() as f32 - 0.5, a.sin()) * 2.0,
            );
            let (reach, t_max) = (0.05, 1.5);
            let len = ray.dir.length();
            let d = ray.dir / len;
            let want = points
                .iter()
                .enumerate()
                .filter_map(|(i, p)| {
                    let to = *p - origin;
                    let t = to.dot(d);
                    ((0.0..=t_max * len).contains(&t) && (to - d * t).length() <= reach)
                        .then_some((i, t))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let got = index.first_along(&ray, reach, t_max);
            assert_eq!(got.map(|g| index.order[g.0] as usize), want.map(|w| w.0));
            if let (Some(g), Some(w)) = (got, want) {
                met += 1;
                // In the ray's units.
                assert!((g.1 * len - w.1).abs() < 1e-5);
            }

            let mut near = Vec::new();
            index.within(origin, 0.2, &mut near);
            let mut near: Vec<usize> = near.iter().map(|&s| index.order[s] as usize).collect();
            near.sort();
            let all: Vec<usize> = (0..points.len())
                .filter(|&i| points[i].distance(origin) <= 0.2)
                .collect();
            assert_eq!(near, all);
        }
        assert!(met > 30, "{met} of 300 rays met a point");
        for slot in (0..points.len()).step_by(97) {
            let p = index.points[slot];
            let want = (0..points.len())
                .filter(|&s| s != slot)
                .map(|s| index.points[s].distance(p))
                .fold(f32::INFINITY, f32::min);
            assert_eq!(index.nearest_other(slot), Some(want));
        }
        // A grid 2 cm apart is 2 cm apart.
        let grid: Vec<Vec3> = (0..10_000)
            .map(|i| Vec3::new((i % 100) as f32 * 0.02, 0.0, (i / 100) as f32 * 0.02))
            .collect();
        let spacing = PointIndex::build(&grid).spacing(500).unwrap();
        assert!((spacing - 0.02).abs() < 1e-5, "{spacing}");
        assert_eq!(PointIndex::build(&grid[..1]).spacing(10), None);
    }

    #[test]
    fn the_front_wins_over_a_point_behind_nearer_the_axis() {
        // A point 1 mm off the axis at 5 m, another on the axis at 6 m.
        let points = [Vec3::new(0.0, 0.0, -6.0), Vec3::new(0.001, 0.0, -5.0)];
        let index = PointIndex::build(&points);
        let ray = Ray::new(Vec3::ZERO, Vec3::NEG_Z);
        let hit = index.pick(&ray, 0.001, f32::INFINITY).unwrap();
        assert_eq!(index.order[hit.slot], 1);
        // Beyond `t_max` or outside the cone, nothing.
        assert!(index.pick(&ray, 0.001, 4.0).is_none());
        assert!(
            index
                .pick(&Ray::new(Vec3::X, Vec3::NEG_Z), 0.001, 10.0)
                .is_none()
        );
        assert!(PointIndex::build(&[]).pick(&ray, 0.1, 10.0).is_none());
    }
}
