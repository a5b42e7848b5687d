//! Bounding volume hierarchy for exact ray queries against every triangle of a scene.
//!
//! Built top-down with the binned surface-area heuristic (Wald 2007, "On fast Construction
//! of SAH-based Bounding Volume Hierarchies"): at each node the triangles' centroids are
//! dropped into [`BINS`] bins along each axis and the split minimising
//! `C = A_left·P_left + A_right·P_right` is taken (areas of the child boxes, `P` the packets
//! of four triangles each side takes, as leaves test four at once), unless a leaf is
//! cheaper. Queries use Möller–Trumbore ray/triangle tests (two-sided) and visit the nearer
//! child first, so the closest hit prunes the rest of the tree. Rays ([`Bvh::cast`], and
//! [`Bvh::occluded`], the any-hit query of shadow rays) go down the same tree folded
//! eight-wide (two levels of every three opened), four boxes a SIMD slab test and four
//! triangles a SIMD packet, the ray splatted across the lanes once. The closest-hit walk
//! keeps leaves on its stack with the nodes, nearest first, so a leaf behind a nearer hit is
//! never tested, and goes on to a node's nearest child without the stack. Both walks ask for
//! the memory of the children they defer ahead of time: on a large scene a ray's time goes
//! to waiting for nodes, one dependent fetch a level, which is why the tree is wide and a
//! hit is answered from its packet alone. The packet test is the two-way walk's
//! ([`Bvh::cast_binary`]) lane by lane, bit for bit.
//!
//! Streams ([`Bvh::cast_stream`], [`Bvh::occluded_stream`]) answer many rays at once: a dozen
//! walks take turns, a node or a leaf a turn, each asking for its next visit's memory before
//! it yields, so that one ray's wait is spent on the others' work. That pays on a tree
//! larger than a core's caches (a scanned monument), where a ray mostly waits for memory;
//! on a tree that fits, the turns cost more than the waits they hide, and one ray at a time
//! is faster. A stream's walks are the lone ray's, step for step, so its answers are the
//! same, bit for bit.
//!
//! [`Bvh::closest_point`] answers the nearest point of the triangles to a point (deviation
//! maps, distance to a ground truth).
//!
//! The BVH knows meshes only by index: a [`Hit`] names the mesh and its triangle, and the
//! caller maps that back to an entity, a wall or a zone.

use crate::geometry::mesh::{Aabb, Mesh};
use glam::Vec3;

const BINS: usize = 12;
const MAX_LEAF: usize = 8;
/// Cost of visiting a node relative to one test of a packet of triangles.
const TRAVERSAL_COST: f32 = 0.5;
/// Triangles a leaf tests at once ([`Tri4`]).
const PACKET: usize = 4;

/// The packets `n` triangles take: what a leaf costs to test, for the SAH.
fn packets(n: usize) -> f32 {
    n.div_ceil(PACKET) as f32
}

/// A ray with its direction's reciprocal precomputed for the slab test.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    pub origin: Vec3,
    pub dir: Vec3,
    inv_dir: Vec3,
}

impl Ray {
    /// A ray; `dir` need not be unit length, and hit distances are in units of `dir`.
    pub fn new(origin: Vec3, dir: Vec3) -> Ray {
        // A zero component's reciprocal is taken huge but finite: `0 × ∞` would be NaN in the
        // slab test when the origin lies on a box's face, and miss a box the ray runs along.
        let huge = Vec3::splat(1e30).copysign(dir);
        Ray {
            origin,
            dir,
            inv_dir: Vec3::select(dir.abs().cmpgt(Vec3::splat(1e-30)), dir.recip(), huge),
        }
    }

    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + self.dir * t
    }
}

/// The closest intersection of a ray with the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the mesh in the slice the BVH was built from.
    pub mesh: u32,
    /// Triangle index within that mesh.
    pub triangle: u32,
    /// Ray parameter: the hit is at `origin + t·dir`.
    pub t: f32,
    /// Barycentric weights of the triangle's second and third corners.
    pub u: f32,
    pub v: f32,
    /// Unit geometric normal of the triangle, facing the ray's origin.
    pub normal: Vec3,
    /// The triangle's corners, for snapping to vertices and judging the mesh's resolution.
    pub corners: [Vec3; 3],
}

/// The nearest point of a hierarchy's triangles to a query point ([`Bvh::closest_point`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest {
    pub point: Vec3,
    pub distance: f32,
    pub mesh: u32,
    pub triangle: u32,
    /// Unit normal of the triangle as it is wound (right hand), for signed distances.
    pub normal: Vec3,
}

#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    /// For a leaf the first triangle, otherwise the left child (the right one follows it).
    first: u32,
    /// Number of triangles; zero for an inner node.
    count: u32,
}

/// A triangle stored for Möller–Trumbore: a corner and its two edges.
#[derive(Clone, Copy, Debug)]
struct Tri {
    a: Vec3,
    e1: Vec3,
    e2: Vec3,
}

/// A wide node's slot that holds no child.
const EMPTY_SLOT: u32 = u32::MAX;

/// Children of a wide node.
const WIDTH: usize = 8;
/// Groups of four children, one SIMD slab test each.
const GROUPS: usize = WIDTH / 4;

/// Eight children's boxes side by side (structure of arrays), so the slab test runs on four
/// at a time in SIMD lanes. An empty slot is marked [`EMPTY_SLOT`]. Incoherent rays wait on
/// memory far more than they compute, so the node is as wide as one cache-line-aligned
/// fetch of four lines, which halves the levels (each a dependent miss) of a four-wide tree.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct NodeW {
    /// `min[axis][group]` holds four children's minima on that axis (SIMD lanes), and so on.
    min: [[glam::Vec4; GROUPS]; 3],
    max: [[glam::Vec4; GROUPS]; 3],
    /// For a leaf the first packet, otherwise the child's `NodeW` index.
    first: [u32; WIDTH],
    /// Packets of a leaf; 0 for an inner child.
    count: [u32; WIDTH],
}

/// Four triangles side by side (structure of arrays) for one Möller–Trumbore test in SIMD
/// lanes, with each lane's (mesh, triangle), [`EMPTY_SLOT`] for padding: a hit is answered
/// from the packet alone, without a further miss into `Bvh::tris` and `Bvh::owners`.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Tri4 {
    a: [glam::Vec4; 3],
    e1: [glam::Vec4; 3],
    e2: [glam::Vec4; 3],
    mesh: [u32; 4],
    triangle: [u32; 4],
}

impl Tri4 {
    /// The lane's triangle as its corner and two edges.
    fn lane(&self, l: usize) -> Tri {
        let v = |x: &[glam::Vec4; 3]| Vec3::new(x[0][l], x[1][l], x[2][l]);
        Tri {
            a: v(&self.a),
            e1: v(&self.e1),
            e2: v(&self.e2),
        }
    }
}

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// The same tree with two levels of every three folded in: eight children a node, for
    /// rays. A leaf child's `first` and `count` are its packets in `packets`.
    wide: Vec<NodeW>,
    packets: Vec<Tri4>,
    tris: Vec<Tri>,
    /// (mesh, triangle) of each stored triangle.
    owners: Vec<(u32, u32)>,
}

impl Bvh {
    /// Builds the hierarchy over every triangle of `meshes`. Triangles with non-finite corners
    /// are left out, so a damaged scan cannot poison the tree.
    pub fn build(meshes: &[&Mesh]) -> Bvh {
        let mut tris = Vec::new();
        let mut owners = Vec::new();
        for (m, mesh) in meshes.iter().enumerate() {
            for t in 0..mesh.triangle_count() {
                let [a, b, c] = mesh.triangle(t);
                if a.is_finite() && b.is_finite() && c.is_finite() {
                    tris.push(Tri {
                        a,
                        e1: b - a,
                        e2: c - a,
                    });
                    owners.push((m as u32, t as u32));
                }
            }
        }
        Self::from_tris(tris, owners)
    }

    fn from_tris(tris: Vec<Tri>, owners: Vec<(u32, u32)>) -> Bvh {
        let n = tris.len();
        if n == 0 {
            return Bvh::default();
        }
        let boxes: Vec<Aabb> = tris
            .iter()
            .map(|t| Aabb::from_points([t.a, t.a + t.e1, t.a + t.e2]))
            .collect();
        let centroids: Vec<Vec3> = boxes.iter().map(|b| b.center()).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        // The top levels are split as rayon tasks, to a fixed depth so the tree's layout does
        // not depend on the number of threads.
        let nodes = build_parallel(&mut order, &boxes, &centroids, 0, PARALLEL_DEPTH);
        let tris_ordered: Vec<Tri> = order.iter().map(|&i| tris[i as usize]).collect();
        let owners_ordered: Vec<(u32, u32)> = order.iter().map(|&i| owners[i as usize]).collect();
        let (wide, packets) = widen(&nodes, &tris_ordered, &owners_ordered);
        Bvh {
            nodes,
            wide,
            packets,
            tris: tris_ordered,
            owners: owners_ordered,
        }
    }

    /// How many meshes the BVH was built from (one more than the highest mesh index hit).
    pub fn mesh_count(&self) -> usize {
        self.owners
            .iter()
            .map(|o| o.0 as usize + 1)
            .max()
            .unwrap_or(0)
    }

    pub fn triangle_count(&self) -> usize {
        self.tris.len()
    }

    /// Bytes a ray's walk reads from: the wide tree's nodes and its packets of triangles.
    pub fn walked_bytes(&self) -> usize {
        std::mem::size_of_val(self.wide.as_slice()) + std::mem::size_of_val(self.packets.as_slice())
    }

    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    /// The closest hit with `t_min < t < t_max`, if any: down the eight-wide tree, nearest
    /// boxes first, each box tested against the best hit so far.
    pub fn cast(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        if self.wide.is_empty() {
            return None;
        }
        let mut walk = ClosestWalk::new(ray, t_min, t_max);
        while walk.step::<true>(self) {}
        walk.hit(self, ray)
    }

    /// [`Bvh::cast`] of every segment, its closest hit into `hits` at the same place. The
    /// rays take turns, a node or a leaf each, and each asks for the memory of its next
    /// visit before the next ray's turn: one ray's wait for memory is spent on the others'
    /// work. Each walk is [`Bvh::cast`]'s, step for step, so the hits are the same, bit for
    /// bit, whatever the order of the segments.
    pub fn cast_stream(&self, segments: &[Segment], hits: &mut [Option<Hit>]) {
        assert_eq!(segments.len(), hits.len(), "a hit for every segment");
        self.stream::<ClosestWalk>(segments, hits);
    }

    /// [`Bvh::cast`] down the two-way tree: the reference the eight-wide one is benched and
    /// tested against.
    pub fn cast_binary(&self, ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
        if self.nodes.is_empty() {
            return None;
        }
        let mut best_t = t_max;
        let mut best: Option<(usize, f32, f32)> = None;
        let mut stack = Stack::<u32, 64>::empty();
        let mut node = 0usize;
        slab(&self.nodes[0].bounds, ray, t_min, best_t)?;
        loop {
            let n = self.nodes[node];
            if n.count > 0 {
                for i in n.first as usize..(n.first + n.count) as usize {
                    if let Some((t, u, v)) = intersect(&self.tris[i], ray, t_min, best_t) {
                        best_t = t;
                        best = Some((i, u, v));
                    }
                }
            } else {
                let (l, r) = (n.first as usize, n.first as usize + 1);
                let tl = slab(&self.nodes[l].bounds, ray, t_min, best_t);
                let tr = slab(&self.nodes[r].bounds, ray, t_min, best_t);
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a <= b { (l, r) } else { (r, l) };
                        stack.push(far as u32);
                        node = near;
                        continue;
                    }
                    (Some(_), None) => {
                        node = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        node = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next node whose box is still nearer than the best hit.
            loop {
                let Some(cand) = stack.pop() else {
                    return best
                        .map(|(i, u, v)| hit_on(&self.tris[i], self.owners[i], ray, best_t, u, v));
                };
                let cand = cand as usize;
                if slab(&self.nodes[cand].bounds, ray, t_min, best_t).is_some() {
                    node = cand;
                    break;
                }
            }
        }
    }

    /// Whether anything lies on the ray with `t_min < t < t_max`: the any-hit query of
    /// shadow rays, which stops at the first triangle found instead of the nearest; down the
    /// eight-wide tree, into the child the ray enters last first.
    pub fn occluded(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.wide.is_empty() {
            return false;
        }
        // The walk's state in locals, not an `AnyWalk`, so that the compiler keeps it in
        // registers rather than in a struct in memory.
        let lanes = Lanes::new(ray);
        let mut stack = Stack::<u32, 64>::empty();
        let mut node = 0u32;
        loop {
            let mut next = None;
            if any_visit(self, node, &lanes, (t_min, t_max), &mut next, &mut stack) {
                return true;
            }
            match next.or_else(|| stack.pop()) {
                Some(child) => node = child,
                None => return false,
            }
        }
    }

    /// [`Bvh::occluded`] of every segment into `blocked` at the same place, the rays taking
    /// turns as in [`Bvh::cast_stream`].
    pub fn occluded_stream(&self, segments: &[Segment], blocked: &mut [bool]) {
        assert_eq!(segments.len(), blocked.len(), "an answer for every segment");
        self.stream::<AnyWalk>(segments, blocked);
    }

    /// The walks of `segments` taking turns, a dozen in flight, each answer into `answers`
    /// at its segment's place. Inlined into each query, so that the turn-taking loop is
    /// compiled together with that query's steps rather than calling them across a boundary.
    #[inline(always)]
    fn stream<W: Walk>(&self, segments: &[Segment], answers: &mut [W::Answer]) {
        if self.wide.is_empty() {
            answers.fill(W::Answer::default());
            return;
        }
        // (segment, its walk) in each slot, `usize::MAX` for none. A slot's walk is made
        // again in place for each segment: moving one in would copy its whole stack.
        let idle = Segment {
            ray: Ray::new(Vec3::ZERO, Vec3::X),
            t_min: 0.0,
            t_max: 0.0,
        };
        let mut walks: [(usize, W); IN_FLIGHT] =
            std::array::from_fn(|_| (usize::MAX, W::new(&idle)));
        let mut fed = 0;
        loop {
            let mut busy = false;
            for (i, walk) in &mut walks {
                if *i != usize::MAX {
                    if walk.step(self) {
                        walk.prefetch_next(self);
                        busy = true;
                        continue;
                    }
                    answers[*i] = walk.answer(self, &segments[*i].ray);
                    *i = usize::MAX;
                }
                if let Some(s) = segments.get(fed) {
                    *walk = W::new(s);
                    *i = fed;
                    fed += 1;
                    busy = true;
                }
            }
            if !busy {
                return;
            }
        }
    }

    /// [`Bvh::occluded`] down the two-way tree, the benches' reference.
    pub fn occluded_binary(&self, ray: &Ray, t_min: f32, t_max: f32) -> bool {
        if self.nodes.is_empty() || slab(&self.nodes[0].bounds, ray, t_min, t_max).is_none() {
            return false;
        }
        let mut stack = Stack::<u32, 64>::empty();
        let mut node = 0usize;
        loop {
            let n = self.nodes[node];
            if n.count > 0 {
                let tris = &self.tris[n.first as usize..(n.first + n.count) as usize];
                if tris
                    .iter()
                    .any(|t| intersect(t, ray, t_min, t_max).is_some())
                {
                    return true;
                }
            } else {
                let (l, r) = (n.first as usize, n.first as usize + 1);
                let hit_l = slab(&self.nodes[l].bounds, ray, t_min, t_max).is_some();
                let hit_r = slab(&self.nodes[r].bounds, ray, t_min, t_max).is_some();
                match (hit_l, hit_r) {
                    (true, true) => {
                        stack.push(r as u32);
                        node = l;
                        continue;
                    }
                    (true, false) => {
                        node = l;
                        continue;
                    }
                    (false, true) => {
                        node = r;
                        continue;
                    }
                    (false, false) => {}
                }
            }
            match stack.pop() {
                Some(next) => node = next as usize,
                None => return false,
            }
        }
    }

    /// The point of the hierarchy's triangles nearest to `p` within `max_distance`, if any:
    /// a best-first descent that skips every box farther than the best point found so far.
    pub fn closest_point(&self, p: Vec3, max_distance: f32) -> Option<Nearest> {
        if self.nodes.is_empty() {
            return None;
        }
        let box_d2 = |b: &Aabb| {
            let d = (b.min - p).max(p - b.max).max(Vec3::ZERO);
            d.length_squared()
        };
        let mut best_d2 = max_distance * max_distance;
        let mut best: Option<(usize, Vec3)> = None;
        let mut stack: Vec<(f32, u32)> = vec![(box_d2(&self.nodes[0].bounds), 0)];
        while let Some((d2, node)) = stack.pop() {
            if d2 > best_d2 {
                continue;
            }
            let n = self.nodes[node as usize];
            if n.count > 0 {
                for i in n.first as usize..(n.first + n.count) as usize {
                    let t = &self.tris[i];
                    let q = super::triangle::closest_point(p, [t.a, t.a + t.e1, t.a + t.e2]);
                    let d2 = q.distance_squared(p);
                    if d2 <= best_d2 {
                        best_d2 = d2;
                        best = Some((i, q));
                    }
                }
            } else {
                let (l, r) = (n.first, n.first + 1);
                let (dl, dr) = (
                    box_d2(&self.nodes[l as usize].bounds),
                    box_d2(&self.nodes[r as usize].bounds),
                );
                // The nearer child is popped first.
                if dl <= dr {
                    stack.extend([(dr, r), (dl, l)]);
                } else {
                    stack.extend([(dl, l), (dr, r)]);
                }
            }
        }
        best.map(|(i, point)| {
            let (mesh, triangle) = self.owners[i];
            let t = &self.tris[i];
            Nearest {
                point,
                distance: best_d2.sqrt(),
                mesh,
                triangle,
                normal: t.e1.cross(t.e2).normalize_or_zero(),
            }
        })
    }

    /// Asks for a child's memory ahead of its turn on the stack: a wide node's four cache
    /// lines, or a leaf's first two packets' six. Rays spend most of their time waiting on
    /// these, and the farther children's wait then overlaps the nearer one's work.
    #[inline]
    fn prefetch(&self, first: u32, packets: u32) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let (start, lines) = if packets > 0 {
                let lines = 3 * packets.min(2) as usize;
                (
                    self.packets
                        .as_ptr()
                        .wrapping_add(first as usize)
                        .cast::<i8>(),
                    lines,
                )
            } else {
                (
                    self.wide.as_ptr().wrapping_add(first as usize).cast::<i8>(),
                    4,
                )
            };
            for line in 0..lines {
                // SAFETY: a prefetch is only a hint to the cache: it never faults and reads
                // nothing the program sees, whatever the address (`wrapping_add` makes the
                // address without any claim that it is in bounds).
                unsafe { _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(64 * line)) };
            }
        }
    }
}

/// Rays a stream keeps in flight ([`Bvh::cast_stream`]): enough to cover a fetch from
/// memory with the others' work.
const IN_FLIGHT: usize = 12;

/// A ray and the stretch of it a stream's query looks along (`t_min < t < t_max`).
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    pub ray: Ray,
    pub t_min: f32,
    pub t_max: f32,
}

/// A walk a stream drives ([`Bvh::stream`]): one subtree a step.
trait Walk {
    type Answer: Clone + Default;
    fn new(segment: &Segment) -> Self;
    /// Visits the next subtree; false once the walk has its answer.
    fn step(&mut self, bvh: &Bvh) -> bool;
    /// Asks for the memory the next step visits.
    fn prefetch_next(&self, bvh: &Bvh);
    fn answer(&self, bvh: &Bvh, ray: &Ray) -> Self::Answer;
}

impl Walk for ClosestWalk {
    type Answer = Option<Hit>;

    fn new(s: &Segment) -> Self {
        ClosestWalk::new(&s.ray, s.t_min, s.t_max)
    }

    #[inline(always)]
    fn step(&mut self, bvh: &Bvh) -> bool {
        ClosestWalk::step::<false>(self, bvh)
    }

    #[inline(always)]
    fn prefetch_next(&self, bvh: &Bvh) {
        if let Some((index, count)) = self.next {
            bvh.prefetch(index, count);
        }
    }

    fn answer(&self, bvh: &Bvh, ray: &Ray) -> Option<Hit> {
        self.hit(bvh, ray)
    }
}

/// A closest-hit walk down the wide tree, one subtree a [`ClosestWalk::step`]. It keeps
/// leaves on its stack with the nodes, nearest first, so a leaf behind a nearer hit is
/// never tested, and goes on to a node's nearest child without the stack.
struct ClosestWalk {
    lanes: Lanes,
    t_min: f32,
    best_t: f32,
    /// (packet, lane, u, v) of the nearest hit so far.
    best: Option<(usize, usize, f32, f32)>,
    /// Subtrees still to visit: (wide node, or first packet of a leaf; the leaf's packets,
    /// 0 for a node; where the ray enters it).
    stack: Stack<(u32, u32, f32), 64>,
    /// The subtree the next step visits before any on the stack.
    next: Option<(u32, u32)>,
}

impl ClosestWalk {
    fn new(ray: &Ray, t_min: f32, t_max: f32) -> ClosestWalk {
        ClosestWalk {
            lanes: Lanes::new(ray),
            t_min,
            best_t: t_max,
            best: None,
            stack: Stack::empty(),
            next: Some((0, 0)),
        }
    }

    /// Visits `next`, then picks the subtree to visit after it: the nearest child on the ray,
    /// or else the nearest on the stack that a hit found so far does not hide. Most nodes
    /// have one child on the ray, or two, and the walk goes straight on to the nearest
    /// without the stack: the steps' branches are what a small scene's rays spend their
    /// time on. A lone ray (`ALONE`) asks for the memory of the children it defers as it
    /// pushes them; a stream asks only for its next visit's ([`Walk::prefetch_next`]),
    /// as most deferred children are never visited and a stream's fetches already fill the
    /// memory's queue. False once nothing is left to visit.
    #[inline(always)]
    fn step<const ALONE: bool>(&mut self, bvh: &Bvh) -> bool {
        let Some((index, count)) = self.next.take() else {
            return false;
        };
        if count > 0 {
            let first = index as usize;
            for (k, p) in bvh.packets[first..first + count as usize]
                .iter()
                .enumerate()
            {
                let (bits, t, u, v) = intersect4(p, &self.lanes, self.t_min, self.best_t);
                // In lane order, as one triangle after another would.
                let mut bits = bits;
                while bits != 0 {
                    let l = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    if t[l] < self.best_t {
                        self.best_t = t[l];
                        self.best = Some((first + k, l, u[l], v[l]));
                    }
                }
            }
        } else {
            self.open::<ALONE>(bvh, &bvh.wide[index as usize]);
        }
        if self.next.is_none() {
            self.next = loop {
                match self.stack.pop() {
                    Some((index, count, near)) if near <= self.best_t => {
                        break Some((index, count));
                    }
                    Some(_) => {}
                    None => break None,
                }
            };
        }
        self.next.is_some()
    }

    /// The children of node `n` on the ray: the nearest becomes `next`, the others go onto
    /// the stack, farthest first, so that the nearer come off first.
    #[inline(always)]
    fn open<const ALONE: bool>(&mut self, bvh: &Bvh, n: &NodeW) {
        let (mut hit, dist) = slab_wide(n, &self.lanes, self.t_min, self.best_t);
        let defer = |stack: &mut Stack<(u32, u32, f32), 64>, kid: (u32, u32, f32)| {
            if ALONE {
                bvh.prefetch(kid.0, kid.1);
            }
            stack.push(kid);
        };
        if hit == 0 {
            return;
        }
        let c = hit.trailing_zeros() as usize;
        hit &= hit - 1;
        if hit == 0 {
            self.next = Some((n.first[c], n.count[c]));
            return;
        }
        let d = hit.trailing_zeros() as usize;
        hit &= hit - 1;
        if hit == 0 {
            // Two: the farther onto the stack, without the sort.
            let (near, far) = if dist[d] < dist[c] { (d, c) } else { (c, d) };
            defer(&mut self.stack, (n.first[far], n.count[far], dist[far]));
            self.next = Some((n.first[near], n.count[near]));
            return;
        }
        let mut kids = [(0u32, 0u32, 0f32); WIDTH];
        kids[0] = (n.first[c], n.count[c], dist[c]);
        kids[1] = (n.first[d], n.count[d], dist[d]);
        let mut k = 2;
        while hit != 0 {
            let c = hit.trailing_zeros() as usize;
            hit &= hit - 1;
            kids[k] = (n.first[c], n.count[c], dist[c]);
            k += 1;
        }
        // Insertion sort, farthest first (at most eight, mostly three).
        for i in 1..k {
            let mut j = i;
            while j > 0 && kids[j - 1].2 < kids[j].2 {
                kids.swap(j - 1, j);
                j -= 1;
            }
        }
        for &kid in &kids[..k - 1] {
            defer(&mut self.stack, kid);
        }
        let nearest = kids[k - 1];
        self.next = Some((nearest.0, nearest.1));
    }

    /// The walk's answer, once it has nothing left to visit.
    fn hit(&self, bvh: &Bvh, ray: &Ray) -> Option<Hit> {
        self.best.map(|(p, l, u, v)| {
            let packet = &bvh.packets[p];
            let owner = (packet.mesh[l], packet.triangle[l]);
            hit_on(&packet.lane(l), owner, ray, self.best_t, u, v)
        })
    }
}

/// A stream's any-hit walk down the wide tree, one subtree a [`AnyWalk::step`]. Unlike
/// [`Bvh::occluded`]'s walk it defers leaves as well as nodes, so that each visit's memory
/// has been asked for a step ahead; like it, it goes on to the child the ray enters last.
struct AnyWalk {
    lanes: Lanes,
    t_min: f32,
    t_max: f32,
    /// Subtrees still to visit: (wide node, or first packet of a leaf; the leaf's packets,
    /// 0 for a node).
    stack: Stack<(u32, u32), 64>,
    next: Option<(u32, u32)>,
    /// Whether a triangle on the segment has been found.
    found: bool,
}

impl Walk for AnyWalk {
    type Answer = bool;

    fn new(s: &Segment) -> AnyWalk {
        AnyWalk {
            lanes: Lanes::new(&s.ray),
            t_min: s.t_min,
            t_max: s.t_max,
            stack: Stack::empty(),
            next: Some((0, 0)),
            found: false,
        }
    }

    /// Visits `next`, and picks the next visit; false once a triangle is found or nothing
    /// is left.
    #[inline(always)]
    fn step(&mut self, bvh: &Bvh) -> bool {
        let Some((index, count)) = self.next.take() else {
            return false;
        };
        if count > 0 {
            let first = index as usize;
            self.found = bvh.packets[first..first + count as usize]
                .iter()
                .any(|p| intersect4(p, &self.lanes, self.t_min, self.t_max).0 != 0);
            if self.found {
                return false;
            }
        } else {
            // The child the ray enters last goes next, as in `any_visit`.
            let n = &bvh.wide[index as usize];
            let (mut hit, dist) = slab_wide(n, &self.lanes, self.t_min, self.t_max);
            let mut farthest: Option<((u32, u32), f32)> = None;
            while hit != 0 {
                let c = hit.trailing_zeros() as usize;
                hit &= hit - 1;
                let kid = ((n.first[c], n.count[c]), dist[c]);
                let deferred = match farthest {
                    Some(f) if f.1 >= kid.1 => Some(kid),
                    _ => farthest.replace(kid),
                };
                if let Some((subtree, _)) = deferred {
                    self.stack.push(subtree);
                }
            }
            self.next = farthest.map(|f| f.0);
        }
        if self.next.is_none() {
            self.next = self.stack.pop();
        }
        self.next.is_some()
    }

    #[inline(always)]
    fn prefetch_next(&self, bvh: &Bvh) {
        if let Some((index, count)) = self.next {
            bvh.prefetch(index, count);
        }
    }

    fn answer(&self, _: &Bvh, _: &Ray) -> bool {
        self.found
    }
}

/// One node of an any-hit walk: the leaves its boxes let through are tested at once (true
/// when one holds a triangle on the segment), and of its inner children on the ray the one
/// it enters last becomes `next`, the others going onto the stack.
///
/// The farthest first, because a shadow ray leaves a surface: the boxes it enters first
/// hold that surface, which it does not meet again, and what blocks it lies farther on, so
/// the walk meets a blocker sooner. Only the farthest is picked out, not the children sorted
/// farthest to nearest: one pick costs a compare a child, and the order of the rest matters
/// little once the likeliest blocker goes first.
#[inline(always)]
fn any_visit(
    bvh: &Bvh,
    node: u32,
    lanes: &Lanes,
    (t_min, t_max): (f32, f32),
    next: &mut Option<u32>,
    stack: &mut Stack<u32, 64>,
) -> bool {
    let n = &bvh.wide[node as usize];
    let (mut hit, dist) = slab_wide(n, lanes, t_min, t_max);
    let mut farthest: Option<(u32, f32)> = None;
    while hit != 0 {
        let c = hit.trailing_zeros() as usize;
        hit &= hit - 1;
        if n.count[c] > 0 {
            let first = n.first[c] as usize;
            let packets = &bvh.packets[first..first + n.count[c] as usize];
            if packets
                .iter()
                .any(|p| intersect4(p, lanes, t_min, t_max).0 != 0)
            {
                return true;
            }
            continue;
        }
        let kid = (n.first[c], dist[c]);
        let deferred = match farthest {
            Some(f) if f.1 >= kid.1 => Some(kid),
            _ => farthest.replace(kid),
        };
        if let Some((node, _)) = deferred {
            bvh.prefetch(node, 0);
            stack.push(node);
        }
    }
    *next = farthest.map(|f| f.0);
    false
}

/// A ray's stack of subtrees still to visit: `N` entries in place, which real trees never
/// fill, and the heap past them, so that even a degenerate tree skips no subtree. The
/// entries in place start uninitialised: zeroing them cost every ray a `memset`.
struct Stack<T: Copy, const N: usize> {
    /// Entries `0..len` are written; the rest are not.
    fixed: [std::mem::MaybeUninit<T>; N],
    len: usize,
    spilled: Vec<T>,
}

impl<T: Copy, const N: usize> Stack<T, N> {
    fn empty() -> Self {
        Stack {
            fixed: [const { std::mem::MaybeUninit::uninit() }; N],
            len: 0,
            spilled: Vec::new(),
        }
    }

    #[inline]
    fn push(&mut self, item: T) {
        if self.len < N {
            self.fixed[self.len].write(item);
            self.len += 1;
        } else {
            self.spilled.push(item);
        }
    }

    #[inline]
    fn pop(&mut self) -> Option<T> {
        // What spilled was pushed last.
        if let Some(item) = self.spilled.pop() {
            return Some(item);
        }
        self.len = self.len.checked_sub(1)?;
        // SAFETY: entries below the old `len` are written (`push` writes entry `len` before
        // raising `len`, and nothing else changes `len` but this decrement), so entry `len`
        // now is; `T: Copy`, so copying it out leaves nothing to drop twice.
        Some(unsafe { self.fixed[self.len].assume_init() })
    }
}

/// The hit on triangle `tri`, owned by (mesh, triangle), at `t` with barycentrics `u`, `v`.
fn hit_on(tri: &Tri, (mesh, triangle): (u32, u32), ray: &Ray, t: f32, u: f32, v: f32) -> Hit {
    let mut normal = tri.e1.cross(tri.e2).normalize_or_zero();
    if normal.dot(ray.dir) > 0.0 {
        normal = -normal;
    }
    Hit {
        mesh,
        triangle,
        t,
        u,
        v,
        normal,
        corners: [tri.a, tri.a + tri.e1, tri.a + tri.e2],
    }
}

/// Below this many triangles a subtree is not worth a task of its own.
const PARALLEL_MIN: usize = 50_000;
/// Levels split as parallel tasks: up to 16 subtrees, enough to keep a workstation's cores
/// busy while the build stays the same on any machine.
const PARALLEL_DEPTH: usize = 4;

/// Builds the subtree over `order` (whose first element is at `base` in the whole order),
/// splitting the first `depth` levels in parallel.
fn build_parallel(
    order: &mut [u32],
    boxes: &[Aabb],
    centroids: &[Vec3],
    base: usize,
    depth: usize,
) -> Vec<Node> {
    let count = order.len();
    if depth == 0 || count < PARALLEL_MIN {
        return build_subtree(order, boxes, centroids, base);
    }
    let bounds = order
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(boxes[i as usize]));
    let Some(split) = best_split(order, boxes, centroids, bounds, count) else {
        return build_subtree(order, boxes, centroids, base);
    };
    let mid = partition(order, |i| split.goes_left(centroids[i as usize]));
    let mid = if mid == 0 || mid == count {
        count / 2
    } else {
        mid
    };
    let (l, r) = order.split_at_mut(mid);
    let (left, right) = rayon::join(
        || build_parallel(l, boxes, centroids, base, depth - 1),
        || build_parallel(r, boxes, centroids, base + mid, depth - 1),
    );
    // Lay out [root, left root, right root, rest of left, rest of right] so the root's
    // children stay adjacent, renumbering the child links of inner nodes.
    let nl = left.len();
    let map_left = |i: u32| if i == 0 { 1 } else { i + 2 };
    let map_right = |j: u32| if j == 0 { 2 } else { nl as u32 + 1 + j };
    let remap = |n: &Node, f: &dyn Fn(u32) -> u32| Node {
        first: if n.count == 0 { f(n.first) } else { n.first },
        ..*n
    };
    let mut nodes = Vec::with_capacity(1 + nl + right.len());
    nodes.push(Node {
        bounds,
        first: 1,
        count: 0,
    });
    nodes.push(remap(&left[0], &map_left));
    nodes.push(remap(&right[0], &map_right));
    nodes.extend(left[1..].iter().map(|n| remap(n, &map_left)));
    nodes.extend(right[1..].iter().map(|n| remap(n, &map_right)));
    nodes
}

/// Builds the subtree over `order` on this thread; leaves index the whole order (`base`).
fn build_subtree(order: &mut [u32], boxes: &[Aabb], centroids: &[Vec3], base: usize) -> Vec<Node> {
    let mut nodes = Vec::with_capacity(2 * order.len() / 3 + 1);
    nodes.push(Node {
        bounds: Aabb::EMPTY,
        first: 0,
        count: order.len() as u32,
    });
    // Explicit stack of nodes still to split; `first` is local to `order` until the end.
    let mut stack = vec![0usize];
    while let Some(ni) = stack.pop() {
        let (first, count) = (nodes[ni].first as usize, nodes[ni].count as usize);
        let items = &mut order[first..first + count];
        let bounds = items
            .iter()
            .fold(Aabb::EMPTY, |b, &i| b.union(boxes[i as usize]));
        nodes[ni].bounds = bounds;
        if count <= 2 {
            continue;
        }
        let Some(split) = best_split(items, boxes, centroids, bounds, count) else {
            continue;
        };
        let mid = partition(items, |i| split.goes_left(centroids[i as usize]));
        let mid = if mid == 0 || mid == count {
            count / 2
        } else {
            mid
        };
        let left = nodes.len();
        nodes.push(Node {
            bounds: Aabb::EMPTY,
            first: first as u32,
            count: mid as u32,
        });
        nodes.push(Node {
            bounds: Aabb::EMPTY,
            first: (first + mid) as u32,
            count: (count - mid) as u32,
        });
        nodes[ni].first = left as u32;
        nodes[ni].count = 0;
        stack.push(left + 1);
        stack.push(left);
    }
    for n in &mut nodes {
        if n.count > 0 {
            n.first += base as u32;
        }
    }
    nodes
}

#[cfg(test)]
/// Brute force reference for tests: the closest hit over all triangles.
pub fn cast_brute_force(meshes: &[&Mesh], ray: &Ray, t_min: f32, t_max: f32) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    let mut best_t = t_max;
    for (m, mesh) in meshes.iter().enumerate() {
        for t in 0..mesh.triangle_count() {
            let [a, b, c] = mesh.triangle(t);
            let tri = Tri {
                a,
                e1: b - a,
                e2: c - a,
            };
            if let Some((th, u, v)) = intersect(&tri, ray, t_min, best_t) {
                best_t = th;
                let mut normal = tri.e1.cross(tri.e2).normalize_or_zero();
                if normal.dot(ray.dir) > 0.0 {
                    normal = -normal;
                }
                best = Some(Hit {
                    mesh: m as u32,
                    triangle: t as u32,
                    t: th,
                    u,
                    v,
                    normal,
                    corners: [a, b, c],
                });
            }
        }
    }
    best
}

#[derive(Clone, Copy)]
struct Split {
    axis: usize,
    lo: f32,
    scale: f32,
    bin: usize,
}

impl Split {
    fn bin_of(axis: usize, lo: f32, scale: f32, c: Vec3) -> usize {
        (((c[axis] - lo) * scale) as usize).min(BINS - 1)
    }

    fn goes_left(&self, c: Vec3) -> bool {
        Self::bin_of(self.axis, self.lo, self.scale, c) <= self.bin
    }
}

/// The cheapest binned SAH split of `items` over the three axes, or `None` when a leaf is
/// cheaper. Leaves cost by the packets they test ([`packets`]).
fn best_split(
    items: &[u32],
    boxes: &[Aabb],
    centroids: &[Vec3],
    bounds: Aabb,
    count: usize,
) -> Option<Split> {
    let cb = Aabb::from_points(items.iter().map(|&i| centroids[i as usize]));
    let extent = cb.size();
    let longest = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    // Split by count, on the longest axis, when no binned split exists.
    let by_count = || {
        (count > MAX_LEAF).then_some(Split {
            axis: longest,
            lo: cb.min[longest],
            scale: 0.0,
            bin: BINS,
        })
    };
    if extent[longest] <= 0.0 || !extent[longest].is_finite() {
        // Every centroid coincides.
        return by_count();
    }
    let scales = extent.to_array().map(|e| {
        if e > 0.0 && e.is_finite() {
            BINS as f32 / e
        } else {
            0.0
        }
    });
    let mut bin_box = [[Aabb::EMPTY; BINS]; 3];
    let mut bin_n = [[0usize; BINS]; 3];
    for &i in items {
        let c = centroids[i as usize];
        let b = boxes[i as usize];
        for axis in 0..3 {
            let k = Split::bin_of(axis, cb.min[axis], scales[axis], c);
            bin_box[axis][k] = bin_box[axis][k].union(b);
            bin_n[axis][k] += 1;
        }
    }
    // (cost, axis, bin)
    let mut best = (f32::INFINITY, longest, 0usize);
    for axis in 0..3 {
        if scales[axis] == 0.0 {
            continue;
        }
        let (boxes, counts) = (&bin_box[axis], &bin_n[axis]);
        // Sweep from the right to get every suffix's area and count.
        let mut right_area = [0.0f32; BINS];
        let mut right_n = [0usize; BINS];
        let (mut acc, mut accn) = (Aabb::EMPTY, 0);
        for b in (1..BINS).rev() {
            acc = acc.union(boxes[b]);
            accn += counts[b];
            right_area[b] = acc.half_area();
            right_n[b] = accn;
        }
        let (mut acc, mut accn) = (Aabb::EMPTY, 0);
        for b in 0..BINS - 1 {
            acc = acc.union(boxes[b]);
            accn += counts[b];
            if accn == 0 || right_n[b + 1] == 0 {
                continue;
            }
            let cost =
                acc.half_area() * packets(accn) + right_area[b + 1] * packets(right_n[b + 1]);
            if cost < best.0 {
                best = (cost, axis, b);
            }
        }
    }
    let leaf_cost = bounds.half_area() * packets(count);
    let split_cost = TRAVERSAL_COST * bounds.half_area() + best.0;
    if best.0.is_finite() && (split_cost < leaf_cost || count > MAX_LEAF) {
        Some(Split {
            axis: best.1,
            lo: cb.min[best.1],
            scale: scales[best.1],
            bin: best.2,
        })
    } else {
        by_count()
    }
}

/// Moves the items for which `left` holds to the front; returns how many there are.
fn partition(items: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut i = 0;
    for j in 0..items.len() {
        if left(items[j]) {
            items.swap(i, j);
            i += 1;
        }
    }
    i
}

/// A ray splatted across SIMD lanes once, for the wide tree's box and packet tests: its
/// origin and direction, `origin / dir`, and which box face it enters first on each axis.
struct Lanes {
    origin: [glam::Vec4; 3],
    dir: [glam::Vec4; 3],
    inv: [glam::Vec4; 3],
    origin_inv: [glam::Vec4; 3],
    /// The axes on which the ray runs towards lower values (it enters at a box's maximum).
    negative: [bool; 3],
}

impl Lanes {
    fn new(ray: &Ray) -> Lanes {
        use glam::Vec4;
        let o = ray.origin.to_array();
        let d = ray.dir.to_array();
        let i = ray.inv_dir.to_array();
        Lanes {
            origin: o.map(Vec4::splat),
            dir: d.map(Vec4::splat),
            inv: i.map(Vec4::splat),
            origin_inv: [0, 1, 2].map(|a| Vec4::splat(o[a] * i[a])),
            negative: i.map(|v| v < 0.0),
        }
    }
}

/// The slab test of a wide node's boxes, four at a time: the bits of those hit within
/// `[t_min, t_max]` (empty slots never are), and where each is entered.
#[inline]
fn slab_wide(n: &NodeW, ray: &Lanes, t_min: f32, t_max: f32) -> (u32, [f32; WIDTH]) {
    use glam::Vec4;
    let mut bits = 0;
    let mut entry = [0.0; WIDTH];
    for g in 0..GROUPS {
        let mut near = Vec4::splat(t_min);
        let mut far = Vec4::splat(t_max);
        for a in 0..3 {
            let (enter, leave) = if ray.negative[a] {
                (n.max[a][g], n.min[a][g])
            } else {
                (n.min[a][g], n.max[a][g])
            };
            near = near.max(enter * ray.inv[a] - ray.origin_inv[a]);
            far = far.min(leave * ray.inv[a] - ray.origin_inv[a]);
        }
        // Empty slots have inverted boxes (min +∞, max −∞), so they are never hit.
        bits |= near.cmple(far).bitmask() << (4 * g);
        entry[4 * g..4 * g + 4].copy_from_slice(&near.to_array());
    }
    (bits, entry)
}

/// Folds the two-way tree into an eight-wide one: each wide node takes its binary node's
/// children, and opens the inner child with the largest box until it has eight.
fn widen(nodes: &[Node], tris: &[Tri], owners: &[(u32, u32)]) -> (Vec<NodeW>, Vec<Tri4>) {
    if nodes.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let mut packets = Vec::new();
    let empty = NodeW {
        min: [[glam::Vec4::INFINITY; GROUPS]; 3],
        max: [[glam::Vec4::NEG_INFINITY; GROUPS]; 3],
        first: [EMPTY_SLOT; WIDTH],
        count: [0; WIDTH],
    };
    let area = |b: &Aabb| {
        let d = (b.max - b.min).max(Vec3::ZERO);
        d.x * d.y + d.y * d.z + d.z * d.x
    };
    let mut wide = vec![empty];
    // (binary node, wide slot to fill)
    let mut todo = vec![(0usize, 0usize)];
    while let Some((b, w)) = todo.pop() {
        let root = nodes[b];
        let mut kids: Vec<usize> = if root.count > 0 {
            vec![b]
        } else {
            vec![root.first as usize, root.first as usize + 1]
        };
        while kids.len() < WIDTH {
            let open = kids
                .iter()
                .enumerate()
                .filter(|(_, k)| nodes[**k].count == 0)
                .max_by(|a, b| area(&nodes[*a.1].bounds).total_cmp(&area(&nodes[*b.1].bounds)));
            let Some((i, &k)) = open else { break };
            let n = nodes[k];
            kids.swap_remove(i);
            kids.push(n.first as usize);
            kids.push(n.first as usize + 1);
        }
        for (c, &k) in kids.iter().enumerate() {
            let n = nodes[k];
            for a in 0..3 {
                wide[w].min[a][c / 4][c % 4] = n.bounds.min[a];
                wide[w].max[a][c / 4][c % 4] = n.bounds.max[a];
            }
            if n.count > 0 {
                let leaf = n.first as usize..(n.first + n.count) as usize;
                wide[w].first[c] = packets.len() as u32;
                wide[w].count[c] = leaf.len().div_ceil(4) as u32;
                for (four, owned) in tris[leaf.clone()].chunks(4).zip(owners[leaf].chunks(4)) {
                    packets.push(pack4(four, owned));
                }
            } else {
                wide.push(empty);
                let child = wide.len() - 1;
                wide[w].first[c] = child as u32;
                wide[w].count[c] = 0;
                todo.push((k, child));
            }
        }
    }
    (wide, packets)
}

/// Up to four triangles and their owners as one packet; missing lanes are degenerate and
/// never hit.
fn pack4(four: &[Tri], owners: &[(u32, u32)]) -> Tri4 {
    let lane = |k: usize, f: fn(&Tri) -> Vec3| four.get(k).map_or(Vec3::ZERO, f);
    let axes = |f: fn(&Tri) -> Vec3| {
        let v: [Vec3; 4] = [lane(0, f), lane(1, f), lane(2, f), lane(3, f)];
        [
            glam::Vec4::new(v[0].x, v[1].x, v[2].x, v[3].x),
            glam::Vec4::new(v[0].y, v[1].y, v[2].y, v[3].y),
            glam::Vec4::new(v[0].z, v[1].z, v[2].z, v[3].z),
        ]
    };
    let mut mesh = [EMPTY_SLOT; 4];
    let mut triangle = [EMPTY_SLOT; 4];
    for (k, &(m, t)) in owners.iter().enumerate() {
        mesh[k] = m;
        triangle[k] = t;
    }
    Tri4 {
        a: axes(|t| t.a),
        e1: axes(|t| t.e1),
        e2: axes(|t| t.e2),
        mesh,
        triangle,
    }
}

/// [`intersect`] on four triangles at once, the same operations in the same order in each
/// lane (so the same hits, bit for bit): the lanes hit (bits), and each lane's `t`, `u`, `v`.
#[inline]
fn intersect4(
    p: &Tri4,
    ray: &Lanes,
    t_min: f32,
    t_max: f32,
) -> (u32, [f32; 4], [f32; 4], [f32; 4]) {
    use glam::Vec4;
    let [dx, dy, dz] = ray.dir;
    let [ox, oy, oz] = ray.origin;
    let [e1x, e1y, e1z] = p.e1;
    let [e2x, e2y, e2z] = p.e2;
    // p = dir × e2, as glam's cross.
    let px = dy * e2z - e2y * dz;
    let py = dz * e2x - e2z * dx;
    let pz = dx * e2y - e2x * dy;
    let det = e1x * px + e1y * py + e1z * pz;
    let inv = Vec4::ONE / det;
    let (sx, sy, sz) = (ox - p.a[0], oy - p.a[1], oz - p.a[2]);
    let u = (sx * px + sy * py + sz * pz) * inv;
    // q = s × e1
    let qx = sy * e1z - e1y * sz;
    let qy = sz * e1x - e1z * sx;
    let qz = sx * e1y - e1x * sy;
    let v = (dx * qx + dy * qy + dz * qz) * inv;
    let t = (e2x * qx + e2y * qy + e2z * qz) * inv;
    let ok = det.abs().cmpge(Vec4::splat(1e-12))
        & u.cmpge(Vec4::ZERO)
        & u.cmple(Vec4::ONE)
        & v.cmpge(Vec4::ZERO)
        & (u + v).cmple(Vec4::ONE)
        & t.cmpgt(Vec4::splat(t_min))
        & t.cmplt(Vec4::splat(t_max));
    // A padding lane's edges are zero, so its determinant fails the first test.
    (ok.bitmask(), t.to_array(), u.to_array(), v.to_array())
}

fn slab(b: &Aabb, ray: &Ray, t_min: f32, t_max: f32) -> Option<f32> {
    let t1 = (b.min - ray.origin) * ray.inv_dir;
    let t2 = (b.max - ray.origin) * ray.inv_dir;
    let near = t1.min(t2).max_element().max(t_min);
    let far = t1.max(t2).min_element().min(t_max);
    if near <= far { Some(near) } else { None }
}

/// Möller–Trumbore: `(t, u, v)` of a hit with `t_min < t < t_max`, two-sided.
fn intersect(tri: &Tri, ray: &Ray, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
    let p = ray.dir.cross(tri.e2);
    let det = tri.e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = ray.origin - tri.a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = ray.dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    (t > t_min && t < t_max).then_some((t, u, v))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::rng::Rng;

    fn random_mesh(rng: &mut Rng, n: usize) -> Mesh {
        let mut m = Mesh::default();
        for _ in 0..n {
            let c = Vec3::new(
                rng.range(-10.0, 10.0),
                rng.range(-10.0, 10.0),
                rng.range(-10.0, 10.0),
            );
            for _ in 0..3 {
                m.indices.push(m.positions.len() as u32);
                m.positions.push(
                    c + Vec3::new(
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 1.0),
                    ),
                );
            }
        }
        m
    }

    fn random_ray(rng: &mut Rng) -> Ray {
        let mut v = |r: f32| Vec3::new(rng.range(-r, r), rng.range(-r, r), rng.range(-r, r));
        let origin = v(15.0);
        Ray::new(origin, v(1.0))
    }

    /// Casts `rays` random rays with the BVH and by brute force; the closest hits must agree,
    /// and the streams must answer as the rays one by one.
    fn check_against_brute_force(meshes: &[&Mesh], rng: &mut Rng, rays: usize, case: usize) {
        let bvh = Bvh::build(meshes);
        let rays: Vec<Ray> = (0..rays).map(|_| random_ray(rng)).collect();
        check_streams(&bvh, &rays, case);
        for &ray in &rays {
            let fast = bvh.cast(&ray, 0.0, f32::INFINITY);
            let slow = cast_brute_force(meshes, &ray, 0.0, f32::INFINITY);
            // The two-way tree agrees exactly, and so do both any-hit queries, to the hit and
            // short of it.
            assert_eq!(
                bvh.cast_binary(&ray, 0.0, f32::INFINITY),
                fast,
                "case {case}"
            );
            let t = slow.map_or(f32::INFINITY, |h| h.t);
            for t_max in [f32::INFINITY, t * 1.001, t * 0.999] {
                let want = slow.is_some_and(|h| h.t < t_max);
                assert_eq!(
                    bvh.occluded(&ray, 0.0, t_max),
                    want,
                    "case {case}, t_max {t_max}"
                );
                assert_eq!(bvh.occluded_binary(&ray, 0.0, t_max), want, "case {case}");
            }
            match (fast, slow) {
                (None, None) => {}
                (Some(f), Some(s)) => {
                    assert!(
                        (f.t - s.t).abs() <= 1e-5 * s.t.max(1.0),
                        "case {case}: {f:?} vs {s:?}"
                    );
                    assert_eq!((f.mesh, f.triangle), (s.mesh, s.triangle), "case {case}");
                }
                other => panic!("case {case}: bvh and brute force disagree: {other:?}"),
            }
        }
    }

    /// The streams' answers, for segments ending short of the hit and past it, in an order
    /// that mixes short walks among long ones: each must be what the ray alone gets, hit for
    /// hit and bit for bit.
    fn check_streams(bvh: &Bvh, rays: &[Ray], case: usize) {
        let mut segments = Vec::new();
        for (k, &ray) in rays.iter().enumerate() {
            let t = bvh.cast(&ray, 0.0, f32::INFINITY).map_or(1.0, |h| h.t);
            let t_max = [f32::INFINITY, t * 1.001, t * 0.999][k % 3];
            segments.push(Segment {
                ray,
                t_min: [0.0, 0.1 * t][k % 2],
                t_max,
            });
        }
        let mut hits = vec![None; segments.len()];
        bvh.cast_stream(&segments, &mut hits);
        let mut blocked = vec![false; segments.len()];
        bvh.occluded_stream(&segments, &mut blocked);
        for (k, s) in segments.iter().enumerate() {
            assert_eq!(
                hits[k],
                bvh.cast(&s.ray, s.t_min, s.t_max),
                "case {case}, segment {k}"
            );
            assert_eq!(
                blocked[k],
                bvh.occluded(&s.ray, s.t_min, s.t_max),
                "case {case}, segment {k}"
            );
        }
    }

    #[test]
    fn streams_of_rays_answer_as_the_rays_one_by_one_on_an_empty_tree_too() {
        let bvh = Bvh::build(&[]);
        let segment = Segment {
            ray: Ray::new(Vec3::ZERO, Vec3::X),
            t_min: 0.0,
            t_max: f32::INFINITY,
        };
        let mut hits = vec![None; 3];
        bvh.cast_stream(&[segment; 3], &mut hits);
        assert_eq!(hits, vec![None; 3]);
        let mut blocked = vec![true; 3];
        bvh.occluded_stream(&[segment; 3], &mut blocked);
        assert_eq!(blocked, vec![false; 3]);
        // A stream shorter than the rays it keeps in flight, and none at all.
        let wall = random_mesh(&mut Rng::new(3), 200);
        let bvh = Bvh::build(&[&wall]);
        let mut rng = Rng::new(5);
        let rays: Vec<Ray> = (0..IN_FLIGHT / 2).map(|_| random_ray(&mut rng)).collect();
        check_streams(&bvh, &rays, 0);
        check_streams(&bvh, &[], 1);
    }

    #[test]
    fn bvh_hits_equal_brute_force_hits_on_random_meshes() {
        let mut rng = Rng::new(7);
        for case in 0..20 {
            let a = random_mesh(&mut rng, 1 + case * 37);
            let b = random_mesh(&mut rng, 50);
            check_against_brute_force(&[&a, &b], &mut rng, 300, case);
        }
    }

    #[test]
    fn a_bvh_built_in_parallel_finds_the_same_hits() {
        // Large enough to be split across threads.
        let mut rng = Rng::new(11);
        let big = random_mesh(&mut rng, 3 * PARALLEL_MIN);
        assert_eq!(Bvh::build(&[&big]).triangle_count(), 3 * PARALLEL_MIN);
        check_against_brute_force(&[&big], &mut rng, 200, 0);
    }

    #[test]
    fn a_full_stack_spills_to_the_heap_and_pops_in_order() {
        let mut stack = Stack::<u32, 4>::empty();
        for i in 0..100 {
            stack.push(i);
        }
        for i in (50..100).rev() {
            assert_eq!(stack.pop(), Some(i));
        }
        stack.push(1000);
        assert_eq!(stack.pop(), Some(1000));
        for i in (0..50).rev() {
            assert_eq!(stack.pop(), Some(i));
        }
        assert_eq!(stack.pop(), None);
    }

    #[test]
    fn axis_aligned_rays_hit_a_wall_at_the_right_distance() {
        let wall = Mesh {
            positions: vec![
                Vec3::new(2.0, -1.0, -1.0),
                Vec3::new(2.0, 1.0, -1.0),
                Vec3::new(2.0, 1.0, 1.0),
                Vec3::new(2.0, -1.0, 1.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        let bvh = Bvh::build(&[&wall]);
        let hit = bvh.cast(&Ray::new(Vec3::ZERO, Vec3::X), 0.0, 10.0).unwrap();
        assert!((hit.t - 2.0).abs() < 1e-6);
        assert!((hit.normal - Vec3::NEG_X).length() < 1e-6);
        assert!(
            bvh.cast(&Ray::new(Vec3::ZERO, Vec3::NEG_X), 0.0, 10.0)
                .is_none()
        );
        assert!(bvh.cast(&Ray::new(Vec3::ZERO, Vec3::X), 0.0, 1.5).is_none());
    }
}
