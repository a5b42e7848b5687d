//! The one-ring pass: every vertex's angle sum, mixed area, cotangent Laplacian, Max's
//! normal and boundary test, and from them its Gaussian, mean and principal curvatures and
//! (when asked) its principal direction, unsmoothed.
//!
//! The vertices are cut into blocks of [`BLOCK`] and each block's triangles listed
//! ([`BlockTriangles`]). A block is then one job on any free core ([`block_fields`]): every
//! triangle of its list is computed once (cross product, cotangents, mixed areas) and added to
//! those of its corners in the block ([`add_triangle`]), with running sums ([`FanSums`]) small
//! enough to stay in the core's cache; the directions then go over the block's triangle edges,
//! kept from that pass, once the normals are known. Every vertex sums its triangles in
//! triangle order, so the results do not depend on the number of cores or on how the blocks
//! are scheduled. Expects a validated mesh.

use super::Curvature;
use super::directions::TensorSums;
use crate::geometry::mesh::Mesh;
use glam::{DVec3, Vec3};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Vertices per block: few enough that a block's running sums, with the directions' edges and
/// fits, stay in one core's cache.
const BLOCK: usize = 8192;

/// What the triangles at one vertex add up to.
#[derive(Clone, Copy)]
struct FanSums {
    /// Product of the corners' (cos θ, sin θ)·|a||b|: its argument is Σθ modulo 2π.
    re: f64,
    im: f64,
    /// How often the product passed the negative real axis: the whole turns of Σθ.
    turns: u32,
    area: f64,
    /// Σ(cot α + cot β)(xᵢ − xⱼ): the mean curvature normal times 2A.
    lap: DVec3,
    /// Σ of the corners' (a × b) / (|a|²·|b|²): Max's vertex normal.
    normal: DVec3,
    /// XOR over the fan of the keys of each triangle's two other vertices: a neighbour
    /// across an edge used twice cancels, so it is non-zero where an edge is used an odd
    /// number of times, at a boundary.
    ring: u64,
}

impl FanSums {
    const EMPTY: FanSums = FanSums {
        re: 1.0,
        im: 0.0,
        turns: 0,
        area: 0.0,
        lap: DVec3::ZERO,
        normal: DVec3::ZERO,
        ring: 0,
    };

    /// Turns the product by a corner of `cos_ab` = a·b and `twice_area` = |a × b|.
    fn corner(&mut self, cos_ab: f64, twice_area: f64) {
        let (re, im) = (self.re, self.im);
        (self.re, self.im) = (re * cos_ab - im * twice_area, re * twice_area + im * cos_ab);
        // Each corner turns the product by θ ∈ [0, π], so it passes the negative real axis
        // exactly when its imaginary part goes from ≥ 0 to < 0.
        self.turns += (im >= 0.0 && self.im < 0.0) as u32;
        // Only the argument counts: rescale before it could overflow or underflow (rarely,
        // so the division stays off the usual path).
        let size = self.re.abs() + self.im.abs();
        if !(1e-120..=1e120).contains(&size) && size > 0.0 {
            (self.re, self.im) = (self.re / size, self.im / size);
        }
    }
}

/// The argument of re + i·im, as `atan2(im, re)`. Near the positive real axis, where an
/// interior vertex's angle product ends (its deficit is small), by the series
/// atan x = x − x³/3 + x⁵/5 − …, whose first omitted term is below 10⁻²¹·x there: as exact
/// as atan2, at a fraction of its cost.
fn argument(re: f64, im: f64) -> f64 {
    if re > 0.0 && im.abs() <= 0.01 * re {
        let x = im / re;
        let x2 = x * x;
        x * (1.0 - x2 * (1.0 / 3.0 - x2 * (1.0 / 5.0 - x2 * (1.0 / 7.0 - x2 * (1.0 / 9.0)))))
    } else {
        im.atan2(re)
    }
}

/// A 64-bit key per vertex: the index times an odd constant (a bijection), so the XOR of
/// two different vertices' keys is never zero, and of more only by rare accident.
fn vertex_key(v: u32) -> u64 {
    (v as u64 + 1).wrapping_mul(0x9E37_79B9_7F4A_7C15)
}

/// Adds triangle `t` to the sums of those of its corners that lie in `lo..lo + sums.len()`.
/// The triangle's cross product, cotangents and mixed areas are computed once for all three.
/// When `edges` is given, the triangle's corners and edges are kept there for the direction
/// fit, which then need not read the mesh again.
fn add_triangle(
    mesh: &Mesh,
    t: usize,
    lo: u32,
    sums: &mut [FanSums],
    edges: Option<&mut Vec<TriangleEdges>>,
) {
    let v = [
        mesh.indices[3 * t],
        mesh.indices[3 * t + 1],
        mesh.indices[3 * t + 2],
    ];
    let own = v.map(|v| v.wrapping_sub(lo) < sums.len() as u32);
    let key = v.map(vertex_key);
    let others = [key[1] ^ key[2], key[2] ^ key[0], key[0] ^ key[1]];
    for c in 0..3 {
        if own[c] {
            sums[(v[c] - lo) as usize].ring ^= others[c];
        }
    }
    let p = |i: u32| mesh.positions[i as usize].as_dvec3();
    let (x0, x1, x2) = (p(v[0]), p(v[1]), p(v[2]));
    let (e01, e02, e12) = (x1 - x0, x2 - x0, x2 - x1);
    if let Some(edges) = edges {
        edges.push(TriangleEdges {
            slot: v.map(|v| v.wrapping_sub(lo)),
            e01,
            e02,
            e12,
        });
    }
    let cross = e01.cross(e02);
    let twice_area = cross.length();
    if twice_area < 1e-18 {
        return;
    }
    // |a||b|·cos θ at each corner, and the corners' cotangents.
    let dot = [e01.dot(e02), -e01.dot(e12), e02.dot(e12)];
    let (l01, l02, l12) = (
        e01.length_squared(),
        e02.length_squared(),
        e12.length_squared(),
    );
    // Max's normal weights 1/(|a|²·|b|²) of the three corners, from one division (folding
    // it into 1/|a × b| would need a range check). With |a × b| ≥ 10⁻¹⁸, every pair of
    // edges is that long, so the product of all three is ≥ 10⁻⁵⁴.
    let inv = 1.0 / twice_area;
    let q = 1.0 / (l01 * l02 * l12);
    let max_w = [l12 * q, l02 * q, l01 * q];
    let cot = dot.map(|d| d * inv);
    // Mixed Voronoi areas: the Voronoi cells in a non-obtuse triangle; otherwise half the
    // triangle to the obtuse corner and a quarter to each other one.
    let area = match dot.iter().position(|d| *d < 0.0) {
        Some(obtuse) => {
            let mut a = [0.125 * twice_area; 3];
            a[obtuse] = 0.25 * twice_area;
            a
        }
        None => [
            (cot[2] * l01 + cot[1] * l02) / 8.0,
            (cot[0] * l12 + cot[2] * l01) / 8.0,
            (cot[1] * l02 + cot[0] * l12) / 8.0,
        ],
    };
    // Σ cot(opposite angle)·(xᵢ − xⱼ) over the corner's two edges.
    let lap = [
        -(cot[2] * e01 + cot[1] * e02),
        cot[2] * e01 - cot[0] * e12,
        cot[1] * e02 + cot[0] * e12,
    ];
    for c in 0..3 {
        if own[c] {
            let s = &mut sums[(v[c] - lo) as usize];
            s.corner(dot[c], twice_area);
            s.area += area[c];
            s.lap += lap[c];
            s.normal += cross * max_w[c];
        }
    }
}

/// The triangles of every block of [`BLOCK`] vertices, a triangle listed in each block one of
/// its corners lies in. Built on all cores, each over its own run of triangles; a block's
/// triangles are the block's lists of every run, in run order, so in triangle order.
struct BlockTriangles {
    /// Per run, per block: the run's triangles at the block.
    runs: Vec<Vec<Vec<u32>>>,
}

impl BlockTriangles {
    fn new(mesh: &Mesh) -> BlockTriangles {
        let blocks = mesh.positions.len().div_ceil(BLOCK);
        let count = mesh.triangle_count();
        // One run per thread: a run then spans many blocks, so an even share of it is about
        // what each block's list gets (short runs would fill a few lists far past their
        // share). The lists of a block are read in run order, that is in triangle order,
        // so the results are the same for any number of runs.
        let span = count.div_ceil(rayon::current_num_threads().max(1)).max(1);
        let runs = (0..count.div_ceil(span))
            .into_par_iter()
            .map(|r| {
                let run = r * span..(r * span + span).min(count);
                // Room for an even share each; lists grow where a mesh is uneven. (Built one
                // by one: a cloned Vec would not keep the capacity.)
                let share = run.len() / blocks.max(1) + run.len() / (8 * blocks.max(1));
                let mut lists: Vec<Vec<u32>> =
                    (0..blocks).map(|_| Vec::with_capacity(share)).collect();
                for (t, v) in mesh.indices[3 * run.start..3 * run.end]
                    .chunks_exact(3)
                    .enumerate()
                {
                    let t = (run.start + t) as u32;
                    let b = [v[0], v[1], v[2]].map(|v| v as usize / BLOCK);
                    lists[b[0]].push(t);
                    if b[1] != b[0] {
                        lists[b[1]].push(t);
                    }
                    if b[2] != b[0] && b[2] != b[1] {
                        lists[b[2]].push(t);
                    }
                }
                lists
            })
            .collect();
        BlockTriangles { runs }
    }

    /// The triangles at block `b`, in triangle order: one slice per run.
    fn of(&self, b: usize) -> impl Iterator<Item = &[u32]> + '_ {
        self.runs.iter().map(move |lists| lists[b].as_slice())
    }
}

/// One block's slices of the output fields.
struct BlockFields<'a> {
    first: usize,
    gaussian: &'a mut [f64],
    mean: &'a mut [f64],
    area: &'a mut [f64],
    k1: &'a mut [f64],
    k2: &'a mut [f64],
    dir1: &'a mut [Vec3],
    boundary: &'a mut [bool],
}

/// A worker's running sums for one block at a time.
struct Scratch {
    fans: Vec<FanSums>,
    tensors: Vec<TensorSums>,
    edges: Vec<TriangleEdges>,
}

impl Scratch {
    /// Room for a block of `size` vertices (every slot is overwritten before it is read).
    fn fit(&mut self, size: usize, directions: bool) {
        if self.fans.len() < size {
            self.fans.resize(size, FanSums::EMPTY);
        }
        if directions && self.tensors.len() < size {
            self.tensors.resize(size, TensorSums::default());
        }
    }
}

thread_local! {
    /// Each worker's scratch, kept between blocks and calls: at most one block's worth.
    static SCRATCH: std::cell::RefCell<Scratch> = const {
        std::cell::RefCell::new(Scratch {
            fans: Vec::new(),
            tensors: Vec::new(),
            edges: Vec::new(),
        })
    };
}

/// A triangle of the block as the direction fit reads it: its corners' places in the block
/// (out of range for corners outside it) and its edges.
#[derive(Clone, Copy)]
struct TriangleEdges {
    slot: [u32; 3],
    e01: DVec3,
    e02: DVec3,
    e12: DVec3,
}

/// The curvature fields of one block: its triangles' sums, then each vertex's values, then
/// (when asked) the principal directions from its edges.
fn block_fields(
    mesh: &Mesh,
    triangles: &BlockTriangles,
    out: BlockFields,
    scratch: &mut Scratch,
    directions: bool,
) {
    let (first, len) = (out.first, out.gaussian.len());
    let lo = first as u32;
    let fans = &mut scratch.fans[..len];
    fans.fill(FanSums::EMPTY);
    let edges = &mut scratch.edges;
    edges.clear();
    for run in triangles.of(first / BLOCK) {
        for &t in run {
            add_triangle(
                mesh,
                t as usize,
                lo,
                fans,
                directions.then_some(&mut *edges),
            );
        }
    }
    // Each vertex's fit starts in the tangent frame of its normal (directions only).
    let tensors = &mut scratch.tensors[..if directions { len } else { 0 }];
    for (k, f) in fans.iter().enumerate() {
        let boundary = f.ring != 0;
        out.boundary[k] = boundary;
        if f.area <= 0.0 {
            if directions {
                tensors[k] = TensorSums::default();
            }
            continue;
        }
        let angle = argument(f.re, f.im) + 2.0 * PI * f.turns as f64;
        // Σθ ≥ 0: a product ending exactly on the negative real axis reads π, not −π.
        let angle = if angle < 0.0 { angle + 2.0 * PI } else { angle };
        let n = f.normal.normalize_or_zero();
        let full = if boundary { PI } else { 2.0 * PI };
        let gaussian = (full - angle) / f.area;
        let mean = 0.5 * (f.lap / (2.0 * f.area)).dot(n);
        let root = (mean * mean - gaussian).max(0.0).sqrt();
        out.gaussian[k] = gaussian;
        out.mean[k] = mean;
        out.area[k] = f.area;
        out.k1[k] = mean + root;
        out.k2[k] = mean - root;
        if directions {
            tensors[k] = TensorSums::at(n);
        }
    }
    if !directions {
        return;
    }
    // The edges from each vertex of the block, in its own tangent frame.
    for t in edges.iter() {
        let next = [t.e01, t.e12, -t.e02];
        let prev = [t.e02, -t.e01, -t.e12];
        for c in 0..3 {
            let k = t.slot[c] as usize;
            if k >= len {
                continue;
            }
            // In a closed fan every neighbour follows the vertex in exactly one triangle, so
            // the edge to the next corner takes each edge once; an open fan's last edge
            // follows it in none, so at a boundary the edge to the previous corner is taken
            // too (interior edges twice there, boundary edges once).
            tensors[k].add(next[c]);
            if out.boundary[k] {
                tensors[k].add(prev[c]);
            }
        }
    }
    for (d, t) in out.dir1.iter_mut().zip(tensors.iter()) {
        *d = t.direction();
    }
}

/// The unsmoothed one-ring fields of every vertex of the validated `mesh`, on all cores, block
/// by block: the angle-deficit Gaussian curvature, the mean and principal curvatures, the
/// areas and boundary flags, and the principal directions when `directions` (zero vectors
/// otherwise).
pub(super) fn one_ring_fields(mesh: &Mesh, directions: bool) -> Curvature {
    let n = mesh.positions.len();
    let triangles = BlockTriangles::new(mesh);
    let (mut gaussian, mut mean, mut area) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut k1, mut k2) = (vec![0.0; n], vec![0.0; n]);
    let mut dir1 = vec![Vec3::ZERO; n];
    let mut boundary = vec![false; n];
    {
        let blocks = gaussian
            .chunks_mut(BLOCK)
            .zip(mean.chunks_mut(BLOCK))
            .zip(area.chunks_mut(BLOCK))
            .zip(k1.chunks_mut(BLOCK).zip(k2.chunks_mut(BLOCK)))
            .zip(dir1.chunks_mut(BLOCK).zip(boundary.chunks_mut(BLOCK)))
            .enumerate()
            .map(
                |(b, ((((gaussian, mean), area), (k1, k2)), (dir1, boundary)))| BlockFields {
                    first: b * BLOCK,
                    gaussian,
                    mean,
                    area,
                    k1,
                    k2,
                    dir1,
                    boundary,
                },
            );
        // One task per block; rayon hands the next block to whichever core is free, and
        // each worker thread keeps its scratch sums from one block (and one call) to the next.
        let size = BLOCK.min(n);
        blocks.collect::<Vec<_>>().into_par_iter().for_each(|out| {
            // block_fields starts no parallel work, so no other task runs on this thread
            // while the scratch is borrowed.
            SCRATCH.with_borrow_mut(|scratch| {
                scratch.fit(size, directions);
                block_fields(mesh, &triangles, out, scratch, directions);
            })
        });
    }
    Curvature {
        k1,
        k2,
        dir1,
        degenerate: area.iter().filter(|a| **a <= 0.0).count(),
        boundary,
        gaussian,
        mean,
        area,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_argument_agrees_with_atan2() {
        let mut rng = crate::generate::rng::Rng::new(5);
        for _ in 0..100_000 {
            let (re, im) = (rng.unit() * 2.0 - 1.0, (rng.unit() * 2.0 - 1.0) * 0.02);
            let scale = 10f64.powi((rng.unit() * 40.0) as i32 - 20);
            let (re, im) = (re * scale, im * scale);
            let (a, b) = (argument(re, im), im.atan2(re));
            assert!(
                (a - b).abs() <= 4.0 * f64::EPSILON * b.abs(),
                "{re} {im}: {a} vs {b}"
            );
        }
        assert_eq!(argument(-1.0, 0.0), PI);
        assert_eq!(argument(1.0, 0.0), 0.0);
    }
}
