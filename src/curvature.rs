//! Discrete curvature of a triangle mesh: Gaussian, mean, principal curvatures and
//! principal directions at every vertex.
//!
//! Formulas after Meyer, Desbrun, Schröder and Barr, "Discrete Differential-Geometry
//! Operators for Triangulated 2-Manifolds" (VisMath 2003):
//!
//! - mixed Voronoi area `A` of vertex i: Voronoi cell ⅛·Σ(cot γ·|e|²) in non-obtuse
//!   triangles, half (obtuse at i) or a quarter (obtuse elsewhere) of the area otherwise;
//! - Gaussian curvature (angle deficit) `K = (2π − Σθ) / A`, with `π` in place of `2π` at
//!   boundary vertices (the surface's boundary turns by π there, not 2π);
//! - mean curvature normal `𝐊 = 1/(2A)·Σ(cot α + cot β)(xᵢ − xⱼ) = 2H·n` (cotangent
//!   Laplacian), H signed by the vertex normal (positive on a sphere whose normals point
//!   outwards);
//! - the vertex normal after Max, "Weights for computing vertex normals from facet normals"
//!   (JGT 1999): `n ∝ Σ (a × b) / (|a|²·|b|²)` over the corners' edges a, b, exact on a
//!   sphere whatever the triangulation. Area weights tilt it by O(h·κ) on an irregular mesh,
//!   and every edge's normal curvature below reads that tilt divided by the edge's length
//!   (on a grid jittered by ±30 % of a cell the directions were 10° off on average with area
//!   weights, 2° with Max's);
//! - principal curvatures `κ₁,₂ = H ± √max(H² − K, 0)`;
//! - principal directions from a least-squares fit of the normal-curvature tensor to the
//!   edges' normal curvatures `κₙ = −2·(xⱼ − xᵢ)·n / |xⱼ − xᵢ|²` (Meyer et al. §5.3), each
//!   edge's equation weighted by how flat it lies in the tangent plane (see [`TensorSums`]);
//!   with smoothing, the directions are smoothed too (see [`smooth_directions`]).
//!
//! A vertex is on a boundary when one of its edges is used by an odd number of triangles
//! (once, at a hole or the rim). Degenerate (zero-area) triangles are skipped; vertices with
//! no area get zeros and are counted in [`Curvature::degenerate`]. Non-manifold edges and
//! holes give finite results. For noisy scans [`CurvatureOptions::smoothing_m`] averages each
//! field over a neighbourhood of about that radius (repeated area-weighted one-ring
//! averaging).
//!
//! How the work is laid out: the vertices are cut into blocks of a few thousand and each
//! block's triangles listed. A block is then one job on any free core: every triangle of
//! its list is computed once (cross product, cotangents, mixed areas) and added to those of
//! its corners in the block, with running sums small enough to stay in the core's cache;
//! the directions then go over the block's triangle edges, kept from that pass, once the
//! normals are known. Every vertex sums its triangles in triangle order, so the results do
//! not depend on the number of cores. Every step is linear in the mesh size.

use crate::mesh::Mesh;
use crate::topology::{Incidence, fill_per_vertex, per_run, per_vertex, rotated};
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurvatureOptions {
    /// Radius of the smoothing neighbourhood, metres; 0 for none.
    pub smoothing_m: f64,
    /// How the Gaussian curvature is estimated.
    pub gaussian: GaussianEstimator,
    /// Whether to fit the principal directions (about 40 % of the time with them; zero
    /// vectors when off).
    pub directions: bool,
}

impl Default for CurvatureOptions {
    fn default() -> Self {
        CurvatureOptions {
            smoothing_m: 0.0,
            gaussian: GaussianEstimator::AngleDeficit,
            directions: true,
        }
    }
}

/// The Gaussian curvature estimators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum GaussianEstimator {
    /// `K = (2π − Σθ) / A`: exact in total, sound on regular triangulations.
    AngleDeficit,
    /// The two-ring height-field fit of [`gaussian_curvature_fitted`], for irregular ones.
    Fitted,
}

/// What [`CurvatureOptions::for_mesh`] read off a mesh to choose its options.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshCharacter {
    /// Share of interior vertices whose valence is not the most common one.
    pub irregular_valence: f64,
    /// Median RMS residual of the two-ring quadric fits, metres: scan noise.
    pub roughness_m: f64,
    /// Mean edge length, metres.
    pub mean_edge_m: f64,
}

/// Above this share of off-valence vertices the angle deficit is biased (mixed valences).
pub const IRREGULAR_VALENCE: f64 = 0.2;
/// Above this fit residual a mesh is a noisy scan and its curvature is smoothed.
pub const NOISY_ROUGHNESS_M: f64 = 0.0008;
/// Smoothing radius for noisy scans, in mean edge lengths.
pub const NOISY_SMOOTHING_EDGES: f64 = 8.0;

impl CurvatureOptions {
    /// Options chosen from the mesh itself: the fitted estimator when valences are mixed,
    /// smoothing over [`NOISY_SMOOTHING_EDGES`] edge lengths when the surface is rough.
    pub fn for_mesh(mesh: &Mesh) -> Result<(CurvatureOptions, MeshCharacter), String> {
        let character = mesh_character(mesh)?;
        let options = CurvatureOptions {
            smoothing_m: if character.roughness_m > NOISY_ROUGHNESS_M {
                NOISY_SMOOTHING_EDGES * character.mean_edge_m
            } else {
                0.0
            },
            gaussian: if character.irregular_valence > IRREGULAR_VALENCE {
                GaussianEstimator::Fitted
            } else {
                GaussianEstimator::AngleDeficit
            },
            directions: true,
        };
        Ok((options, character))
    }
}

/// Valence spread, roughness (on a sample of about 20 000 vertices) and edge length.
pub fn mesh_character(mesh: &Mesh) -> Result<MeshCharacter, String> {
    mesh.validate()?;
    let inc = Incidence::new(mesh);
    let n = mesh.positions.len();
    // Valence = distinct neighbours; boundary vertices (an edge used once) are left out.
    let valences: Vec<usize> = per_vertex(n, |v| {
        let mut ring = Ring::default();
        for t in inc.of(v) {
            let [_, j, k] = rotated(mesh, t, v as u32);
            ring.push(j);
            ring.push(k);
        }
        let ring = ring.as_mut_slice();
        ring.sort_unstable();
        let interior = ring.chunk_by(|a, b| a == b).all(|run| run.len() == 2);
        if interior && !ring.is_empty() {
            ring.len() / 2
        } else {
            0
        }
    })
    .into_iter()
    .filter(|v| *v > 0)
    .collect();
    let mut counts = std::collections::BTreeMap::<usize, usize>::new();
    for v in &valences {
        *counts.entry(*v).or_default() += 1;
    }
    let mode = counts.values().copied().max().unwrap_or(0);
    let irregular_valence = if valences.is_empty() {
        0.0
    } else {
        1.0 - mode as f64 / valences.len() as f64
    };
    let stride = (n / 20_000).max(1);
    let sample: Vec<usize> = (0..n).step_by(stride).collect();
    let mut residuals: Vec<f64> = per_vertex(sample.len(), |i| {
        quadric_fit(mesh, &inc, sample[i]).map_or(f64::NAN, |f| f.1)
    })
    .into_iter()
    .filter(|r| r.is_finite())
    .collect();
    residuals.sort_by(f64::total_cmp);
    let roughness_m = residuals.get(residuals.len() / 2).copied().unwrap_or(0.0);
    let mean_edge_m = mesh.mean_edge_length();
    Ok(MeshCharacter {
        irregular_valence,
        roughness_m,
        mean_edge_m,
    })
}

/// Per-vertex curvature fields, in the mesh's units (1/m, 1/m²).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Curvature {
    pub gaussian: Vec<f64>,
    pub mean: Vec<f64>,
    /// Larger and smaller principal curvature.
    pub k1: Vec<f64>,
    pub k2: Vec<f64>,
    /// Unit tangent direction of `k1` (zero where it is undefined).
    pub dir1: Vec<Vec3>,
    /// Mixed Voronoi area of each vertex, m².
    pub area: Vec<f64>,
    /// Whether the vertex lies on a boundary: one of its edges is used by an odd number of
    /// triangles (one, at a hole or the rim).
    pub boundary: Vec<bool>,
    /// Number of vertices without area (isolated, or only in degenerate triangles).
    pub degenerate: usize,
}

/// A vertex's neighbours, without allocating for the usual valences.
#[derive(Default)]
struct Ring {
    fixed: [u32; 32],
    len: usize,
    spill: Vec<u32>,
}

impl Ring {
    fn push(&mut self, v: u32) {
        if self.len < self.fixed.len() {
            self.fixed[self.len] = v;
        } else {
            if self.spill.is_empty() {
                self.spill.extend_from_slice(&self.fixed);
            }
            self.spill.push(v);
        }
        self.len += 1;
    }

    fn as_mut_slice(&mut self) -> &mut [u32] {
        if self.spill.is_empty() {
            &mut self.fixed[..self.len]
        } else {
            &mut self.spill[..]
        }
    }
}

/// Vertices per block: a block's running sums (0.7 MB for the fields, 2 to 3 MB with the
/// directions' edges and fits) stay in one core's cache. Larger blocks measured no faster.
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
    // Max's normal weights 1/(|a|²·|b|²) of the three corners, from one division. (Folding
    // it into 1/|a × b| needs a range check, and measured slower.) With |a × b| ≥ 10⁻¹⁸,
    // every pair of edges is that long, so the product of all three is ≥ 10⁻⁵⁴.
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

/// The normal equations of one vertex's curvature-tensor fit: `a·x̂² + 2b·x̂ŷ + c·ŷ² = κₙ` for
/// every edge, (x̂, ŷ) the unit tangent of the edge's projection on the tangent plane in the
/// frame (u, w) of the vertex normal n, and `κₙ = −2·d·n / |d|²` (Meyer et al. §5.3).
///
/// Each edge's equation is weighted by `s = t²/|d|²`, t the length of the projection: the
/// equation times s reads `(a·x² + 2b·xy + c·y²)/|d|² = κₙ·s`, with (x, y) = t·(x̂, ŷ), so it
/// needs one division per edge instead of two, and it gives less say to an edge steep to the
/// tangent plane, whose tangent direction is the least certain. On a fine mesh s ≈ 1.
#[derive(Clone, Copy, Default)]
struct TensorSums {
    /// The vertex normal n and its tangent frame (u, w); all zero where there is no normal.
    frame: (DVec3, DVec3, DVec3),
    s: [f64; 6],
    r: [f64; 3],
    edges: u32,
}

impl TensorSums {
    /// Empty sums in the tangent frame of the unit normal `n` (or of none, when zero).
    fn at(n: DVec3) -> TensorSums {
        let frame = if n == DVec3::ZERO {
            (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO)
        } else {
            let u = n.any_orthonormal_vector();
            (n, u, n.cross(u))
        };
        TensorSums {
            frame,
            ..Default::default()
        }
    }

    /// Adds the edge `d` from the vertex.
    fn add(&mut self, d: DVec3) {
        let (n, u, w) = self.frame;
        let len2 = d.length_squared();
        if len2 < 1e-18 {
            return;
        }
        let inv_len2 = 1.0 / len2;
        let (x, y) = (d.dot(u), d.dot(w));
        let row = [x * x * inv_len2, 2.0 * x * y * inv_len2, y * y * inv_len2];
        // κₙ·s = −2·(d·n)/|d|² · (x² + y²)/|d|².
        let target = -2.0 * d.dot(n) * inv_len2 * (row[0] + row[2]);
        self.s[0] += row[0] * row[0];
        self.s[1] += row[0] * row[1];
        self.s[2] += row[0] * row[2];
        self.s[3] += row[1] * row[1];
        self.s[4] += row[1] * row[2];
        self.s[5] += row[2] * row[2];
        for (r, x) in self.r.iter_mut().zip(row) {
            *r += x * target;
        }
        self.edges += 1;
    }

    /// The unit direction of the larger principal curvature; zero when the fit is singular.
    fn direction(&self) -> Vec3 {
        let (n, u, w) = self.frame;
        if n == DVec3::ZERO {
            return Vec3::ZERO;
        }
        let Some([a, b, c]) = (self.edges >= 3)
            .then(|| solve_symmetric3(self.s, self.r))
            .flatten()
        else {
            return Vec3::ZERO;
        };
        major_axis([a, b, c], u, w)
    }
}

/// The unit eigenvector of the larger eigenvalue of the symmetric [[a, b], [b, c]] in the
/// frame (u, w): at half the angle φ with (cos 2φ, sin 2φ) ∝ (a − c, 2b), by the half-angle
/// formulas (no trigonometry). Any direction (u) where the two eigenvalues are equal.
fn major_axis([a, b, c]: [f64; 3], u: DVec3, w: DVec3) -> Vec3 {
    let (p, q) = (a - c, 2.0 * b);
    // p and q are curvatures (1/m): their squares neither overflow nor underflow.
    let h = (p * p + q * q).sqrt();
    if h < 1e-150 {
        return u.as_vec3();
    }
    let cos2 = p / h;
    let cos = (0.5 * (1.0 + cos2)).max(0.0).sqrt();
    let sin = (0.5 * (1.0 - cos2)).max(0.0).sqrt().copysign(q);
    (u * cos + w * sin).as_vec3()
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
        let threads = std::thread::available_parallelism().map_or(1, |t| t.get());
        let span = count.div_ceil(threads).max(1);
        let runs = std::thread::scope(|s| {
            let workers: Vec<_> = (0..count)
                .step_by(span)
                .map(|first| {
                    s.spawn(move || {
                        let run = first..(first + span).min(count);
                        // Room for an even share each; lists grow where a mesh is uneven.
                        let share = run.len() / blocks.max(1) + run.len() / (8 * blocks.max(1));
                        // (Built one by one: a cloned Vec would not keep the capacity.)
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
                })
                .collect();
            workers
                .into_iter()
                .map(|w| w.join().expect("a block worker panicked"))
                .collect()
        });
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

/// Curvature of every vertex of `mesh`, on all cores, block by block (see the module doc).
/// Fails only on an invalid mesh (indices out of range, non-finite positions), naming the
/// fault.
pub fn curvature(mesh: &Mesh, options: &CurvatureOptions) -> Result<Curvature, String> {
    mesh.validate()?;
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
        let work = std::sync::Mutex::new(blocks);
        let threads = std::thread::available_parallelism()
            .map_or(1, |t| t.get())
            .min(n.div_ceil(BLOCK));
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| {
                    let size = BLOCK.min(n);
                    let mut scratch = Scratch {
                        fans: vec![FanSums::EMPTY; size],
                        tensors: vec![
                            TensorSums::default();
                            if options.directions { size } else { 0 }
                        ],
                        edges: Vec::new(),
                    };
                    loop {
                        // Taking the next block, not a fixed share, keeps all cores busy.
                        let next = work.lock().map(|mut w| w.next());
                        let Ok(Some(out)) = next else { break };
                        block_fields(mesh, &triangles, out, &mut scratch, options.directions);
                    }
                });
            }
        });
    }
    if options.gaussian == GaussianEstimator::Fitted || options.smoothing_m > 0.0 {
        let inc = Incidence::new(mesh);
        if options.gaussian == GaussianEstimator::Fitted {
            gaussian = fitted(mesh, &inc);
        }
        if options.smoothing_m > 0.0 {
            let iterations = smoothing_iterations(mesh, options.smoothing_m);
            let averaging = Averaging::new(mesh, &inc, &area);
            if options.directions {
                dir1 = smooth_directions(mesh, &inc, &averaging, (&k1, &k2, &dir1), iterations);
            }
            let fields = (0..n)
                .map(|v| glam::DVec2::new(gaussian[v], mean[v]))
                .collect();
            let fields = averaging.repeat(fields, iterations);
            gaussian = fields.iter().map(|f| f.x).collect();
            mean = fields.iter().map(|f| f.y).collect();
        }
        let root = |v: usize| (mean[v] * mean[v] - gaussian[v]).max(0.0).sqrt();
        k1 = per_vertex(n, |v| mean[v] + root(v));
        k2 = per_vertex(n, |v| mean[v] - root(v));
    }
    Ok(Curvature {
        k1,
        k2,
        dir1,
        degenerate: area.iter().filter(|a| **a <= 0.0).count(),
        boundary,
        gaussian,
        mean,
        area,
    })
}

/// Gaussian curvature from a local height-field fit, for irregular triangulations.
///
/// The angle deficit is exact in total but biased point by point where valences vary; this
/// estimator does not depend on how the surface is triangulated. For each vertex, the
/// neighbours up to two rings away are expressed in the tangent frame of the area-weighted
/// normal and `h = a·x² + b·x·y + c·y² + d·x + e·y` is fitted by least squares; then
/// `K = (4ac − b²) / (1 + d² + e²)²` (the Gaussian curvature of the graph at the origin).
pub fn gaussian_curvature_fitted(mesh: &Mesh) -> Result<Vec<f64>, String> {
    mesh.validate()?;
    let inc = Incidence::new(mesh);
    Ok(fitted(mesh, &inc))
}

fn fitted(mesh: &Mesh, inc: &Incidence) -> Vec<f64> {
    per_vertex(mesh.positions.len(), |v| {
        quadric_fit(mesh, inc, v).map_or(0.0, |([a, b, c, d, e], _)| {
            (4.0 * a * c - b * b) / (1.0 + d * d + e * e).powi(2)
        })
    })
}

/// The two-ring fit `h = a·x² + b·x·y + c·y² + d·x + e·y` around vertex `v` in the tangent
/// frame of its area-weighted normal: the coefficients and the RMS residual of `h`.
fn quadric_fit(mesh: &Mesh, inc: &Incidence, v: usize) -> Option<([f64; 5], f64)> {
    let p = |i: u32| mesh.positions[i as usize].as_dvec3();
    let ring = |v: usize, out: &mut Vec<u32>| {
        for t in inc.of(v) {
            out.extend_from_slice(&mesh.indices[3 * t as usize..3 * t as usize + 3]);
        }
    };
    let xi = p(v as u32);
    let mut normal = DVec3::ZERO;
    for t in inc.of(v) {
        let [_, j, k] = rotated(mesh, t, v as u32);
        normal += (p(j) - xi).cross(p(k) - xi);
    }
    let n = normal.normalize_or_zero();
    if n == DVec3::ZERO {
        return None;
    }
    let mut near = Vec::with_capacity(64);
    ring(v, &mut near);
    let first: Vec<u32> = near.clone();
    for &j in &first {
        ring(j as usize, &mut near);
    }
    near.sort_unstable();
    near.dedup();
    near.retain(|&j| j as usize != v);
    if near.len() < 5 {
        return None;
    }
    let u = n.any_orthonormal_vector();
    let w = n.cross(u);
    let local = |j: u32| {
        let d = p(j) - xi;
        (d.dot(u), d.dot(w), d.dot(n))
    };
    let (mut m, mut r) = ([[0.0f64; 5]; 5], [0.0f64; 5]);
    for &j in &near {
        let (x, y, h) = local(j);
        let row = [x * x, x * y, y * y, x, y];
        for a in 0..5 {
            for b in 0..5 {
                m[a][b] += row[a] * row[b];
            }
            r[a] += row[a] * h;
        }
    }
    let c = solve5(m, r)?;
    let sq: f64 = near
        .iter()
        .map(|&j| {
            let (x, y, h) = local(j);
            let fit = c[0] * x * x + c[1] * x * y + c[2] * y * y + c[3] * x + c[4] * y;
            (h - fit).powi(2)
        })
        .sum();
    Some((c, (sq / near.len() as f64).sqrt()))
}

/// Gaussian elimination with partial pivoting for a 5×5 system; `None` when singular.
fn solve5(mut m: [[f64; 5]; 5], mut r: [f64; 5]) -> Option<[f64; 5]> {
    let scale = m
        .iter()
        .flatten()
        .map(|v| v.abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    for col in 0..5 {
        let pivot = (col..5).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[pivot][col].abs() < 1e-12 * scale {
            return None;
        }
        m.swap(col, pivot);
        r.swap(col, pivot);
        let (top, rest) = m.split_at_mut(col + 1);
        let pivot_row = top[col];
        for (offset, row) in rest.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(pivot_row).skip(col) {
                *x -= f * p;
            }
            r[col + 1 + offset] -= f * r[col];
        }
    }
    let mut x = [0.0; 5];
    for row in (0..5).rev() {
        let s: f64 = (row + 1..5).map(|k| m[row][k] * x[k]).sum();
        x[row] = (r[row] - s) / m[row][row];
    }
    Some(x)
}

/// Gaussian curvature only, unsmoothed: `K = (2π − Σθ) / A` at every vertex.
pub fn gaussian_curvature(mesh: &Mesh) -> Result<Vec<f64>, String> {
    curvature(mesh, &CurvatureOptions::default()).map(|c| c.gaussian)
}

/// Heights where a field changes sign: `values` are averaged, weighted by `weights` (the
/// vertices' areas), in horizontal bands `band` high, and the zero crossings between
/// neighbouring bands interpolated linearly. Used to find the contour where a dome's Gaussian
/// curvature changes sign: the area-weighted mean of the angle-deficit curvature is the band's
/// total curvature over its area, which by Gauss–Bonnet does not depend on how irregular the
/// triangles are and in which noise largely cancels.
pub fn sign_change_heights(
    heights: &[f64],
    values: &[f64],
    weights: &[f64],
    band: f64,
) -> Vec<f64> {
    let lo = heights.iter().copied().fold(f64::INFINITY, f64::min);
    // Per band: Σw·h, Σw·v, Σw.
    let mut bins: std::collections::BTreeMap<i64, (f64, f64, f64)> =
        std::collections::BTreeMap::new();
    for ((h, v), w) in heights.iter().zip(values).zip(weights) {
        let e = bins.entry(((h - lo) / band).floor() as i64).or_default();
        e.0 += w * h;
        e.1 += w * v;
        e.2 += w;
    }
    let means: Vec<(f64, f64)> = bins
        .values()
        .filter(|b| b.2 > 0.0)
        .map(|(h, v, w)| (h / w, v / w))
        .collect();
    means
        .windows(2)
        .filter(|w| w[0].1 * w[1].1 < 0.0)
        .map(|w| {
            let ((h0, v0), (h1, v1)) = (w[0], w[1]);
            h0 + (h1 - h0) * v0 / (v0 - v1)
        })
        .collect()
}

/// One-ring averaging passes for a smoothing radius: diffusion spreads about one mean edge
/// length times √(passes).
fn smoothing_iterations(mesh: &Mesh, radius: f64) -> usize {
    let edge = mesh.mean_edge_length().max(1e-9);
    ((radius / edge).powi(2).ceil() as usize).clamp(1, 400)
}

/// Area-weighted one-ring averaging, the smoothing step: a vertex's new value is
/// `Σ m·A·value / Σ m·A` over itself and its neighbours, A their mixed areas and m how many of
/// the vertex's triangles a neighbour shares (two across an interior edge, one at a boundary;
/// one for the vertex itself).
///
/// The neighbours are found once, so that each of the many rounds is one pass over a compact
/// list (five bytes a neighbour) rather than over the incidence and the triangles again.
struct Averaging<'a> {
    area: &'a [f64],
    /// Where each vertex's neighbours start (n + 1 entries).
    start: Vec<usize>,
    neighbour: Vec<u32>,
    /// m of each neighbour (at most 255: more triangles at one edge count as 255).
    shared: Vec<u8>,
    /// 1 / Σ m·A of each vertex; zero where there is no area around, and the value stays.
    inv_total: Vec<f64>,
}

impl<'a> Averaging<'a> {
    fn new(mesh: &Mesh, inc: &Incidence, area: &'a [f64]) -> Averaging<'a> {
        // Each core lists a run of vertices' neighbours, one vertex after another in one
        // scratch list (no allocation per vertex); the runs are then joined.
        let runs = per_run(area.len(), |run| {
            let mut count = Vec::with_capacity(run.len());
            let (mut neighbour, mut shared) = (Vec::new(), Vec::new());
            let mut list: Vec<(u32, u8)> = Vec::new();
            for v in run {
                list.clear();
                list.push((v as u32, 1));
                for t in inc.of(v) {
                    for &j in &mesh.indices[3 * t as usize..3 * t as usize + 3] {
                        if j as usize != v {
                            list.push((j, 1));
                        }
                    }
                }
                list.sort_unstable_by_key(|term| term.0);
                list.dedup_by(|next, kept| {
                    let same = next.0 == kept.0;
                    if same {
                        kept.1 = kept.1.saturating_add(next.1);
                    }
                    same
                });
                count.push(list.len());
                neighbour.extend(list.iter().map(|term| term.0));
                shared.extend(list.iter().map(|term| term.1));
            }
            (count, neighbour, shared)
        });
        let mut start = Vec::with_capacity(area.len() + 1);
        start.push(0);
        for (count, _, _) in &runs {
            for c in count {
                start.push(start[start.len() - 1] + c);
            }
        }
        let neighbour: Vec<u32> = runs.iter().flat_map(|r| r.1.iter().copied()).collect();
        let shared: Vec<u8> = runs.iter().flat_map(|r| r.2.iter().copied()).collect();
        let inv_total = per_vertex(area.len(), |v| {
            let terms = start[v]..start[v + 1];
            let total: f64 = neighbour[terms.clone()]
                .iter()
                .zip(&shared[terms])
                .map(|(&j, &m)| m as f64 * area[j as usize])
                .sum();
            if total > 0.0 { 1.0 / total } else { 0.0 }
        });
        Averaging {
            area,
            start,
            neighbour,
            shared,
            inv_total,
        }
    }

    /// `rounds` rounds of averaging of a field (on all cores).
    fn repeat<T>(&self, mut values: Vec<T>, rounds: usize) -> Vec<T>
    where
        T: Copy
            + Default
            + Send
            + Sync
            + std::ops::Add<Output = T>
            + std::ops::Mul<f64, Output = T>,
    {
        // Three lists for all rounds: fresh ones each round would cost more in page faults
        // than the averaging itself.
        let mut weighted = vec![T::default(); values.len()];
        let mut next = vec![T::default(); values.len()];
        for _ in 0..rounds {
            fill_per_vertex(&mut weighted, |v| values[v] * self.area[v]);
            fill_per_vertex(&mut next, |v| {
                if self.inv_total[v] == 0.0 {
                    return values[v];
                }
                let terms = self.start[v]..self.start[v + 1];
                let sum = self.neighbour[terms.clone()]
                    .iter()
                    .zip(&self.shared[terms])
                    .fold(T::default(), |sum, (&j, &m)| {
                        sum + weighted[j as usize] * m as f64
                    });
                sum * self.inv_total[v]
            });
            std::mem::swap(&mut values, &mut next);
        }
        values
    }
}

/// A symmetric 3 × 3 matrix by its entries xx, xy, xz, yy, yz, zz, to be averaged. In `f32`:
/// it only carries a direction, and the rounds of averaging, which stream the whole field
/// each time, measured a third faster at half the size.
#[derive(Clone, Copy, Default)]
struct Symmetric3([f32; 6]);

impl Symmetric3 {
    /// `weight·d dᵀ`.
    fn outer(d: DVec3, weight: f64) -> Symmetric3 {
        let a = d * weight;
        Symmetric3(
            [
                a.x * d.x,
                a.x * d.y,
                a.x * d.z,
                a.y * d.y,
                a.y * d.z,
                a.z * d.z,
            ]
            .map(|x| x as f32),
        )
    }

    fn times(&self, v: DVec3) -> DVec3 {
        let [xx, xy, xz, yy, yz, zz] = self.0.map(f64::from);
        DVec3::new(
            xx * v.x + xy * v.y + xz * v.z,
            xy * v.x + yy * v.y + yz * v.z,
            xz * v.x + yz * v.y + zz * v.z,
        )
    }
}

impl std::ops::Add for Symmetric3 {
    type Output = Symmetric3;
    fn add(self, other: Symmetric3) -> Symmetric3 {
        Symmetric3(std::array::from_fn(|i| self.0[i] + other.0[i]))
    }
}

impl std::ops::Mul<f64> for Symmetric3 {
    type Output = Symmetric3;
    fn mul(self, s: f64) -> Symmetric3 {
        let s = s as f32;
        Symmetric3(self.0.map(|x| x * s))
    }
}

/// The principal directions averaged over the smoothing neighbourhood, for noisy scans whose
/// one-ring directions are mostly noise.
///
/// A direction has no sign, so each vertex's is averaged as the tensor `(κ₁ − κ₂)·d dᵀ`: a
/// vertex bends the more clearly one way the more it counts, and d and −d count alike. The
/// average at a vertex is read in its tangent plane (of Max's normal), its major axis the
/// smoothed direction.
fn smooth_directions(
    mesh: &Mesh,
    inc: &Incidence,
    averaging: &Averaging,
    (k1, k2, dir1): (&[f64], &[f64], &[Vec3]),
    iterations: usize,
) -> Vec<Vec3> {
    let tensors = (0..dir1.len())
        .map(|v| Symmetric3::outer(dir1[v].as_dvec3(), k1[v] - k2[v]))
        .collect();
    let tensors = averaging.repeat(tensors, iterations);
    // The normals again, as the block pass sums them: keeping them from there would cost
    // every run, smoothed or not, another field written.
    let p = |i: u32| mesh.positions[i as usize].as_dvec3();
    per_vertex(dir1.len(), |v| {
        let mut normal = DVec3::ZERO;
        for t in inc.of(v) {
            let [i, j, k] = rotated(mesh, t, v as u32);
            let (a, b) = (p(j) - p(i), p(k) - p(i));
            let weight = 1.0 / (a.length_squared() * b.length_squared());
            if weight.is_finite() {
                normal += a.cross(b) * weight;
            }
        }
        let n = normal.normalize_or_zero();
        if n == DVec3::ZERO {
            return Vec3::ZERO;
        }
        let u = n.any_orthonormal_vector();
        let w = n.cross(u);
        let t = &tensors[v];
        let (tu, tw) = (t.times(u), t.times(w));
        major_axis([u.dot(tu), u.dot(tw), w.dot(tw)], u, w)
    })
}

/// Solves the symmetric system [[s0, s1, s2], [s1, s3, s4], [s2, s4, s5]]·x = r by its
/// adjugate (six cofactors, one division); `None` when it is singular.
fn solve_symmetric3(s: [f64; 6], r: [f64; 3]) -> Option<[f64; 3]> {
    let [a, b, c, d, e, f] = s;
    // Cofactors of [[a, b, c], [b, d, e], [c, e, f]].
    let (c00, c01, c02) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (c11, c12, c22) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let det = a * c00 + b * c01 + c * c02;
    let scale = a
        .abs()
        .max(d.abs())
        .max(f.abs())
        .max(b.abs())
        .max(c.abs())
        .max(e.abs());
    if det.is_nan() || det.abs() < 1e-12 * (1.0 + scale).powi(3) {
        return None;
    }
    let inv = 1.0 / det;
    Some([
        (c00 * r[0] + c01 * r[1] + c02 * r[2]) * inv,
        (c01 * r[0] + c11 * r[1] + c12 * r[2]) * inv,
        (c02 * r[0] + c12 * r[1] + c22 * r[2]) * inv,
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An icosphere of radius `r` subdivided `levels` times.
    pub fn icosphere(r: f32, levels: usize) -> Mesh {
        let t = (1.0 + 5f32.sqrt()) / 2.0;
        let mut pos: Vec<Vec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
        .collect();
        let mut tris: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid = std::collections::HashMap::new();
            let mut next = Vec::new();
            for [a, b, c] in tris {
                let mut m = |x: u32, y: u32| {
                    *mid.entry((x.min(y), x.max(y))).or_insert_with(|| {
                        pos.push(((pos[x as usize] + pos[y as usize]) * 0.5).normalize());
                        pos.len() as u32 - 1
                    })
                };
                let (ab, bc, ca) = (m(a, b), m(b, c), m(c, a));
                next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
            }
            tris = next;
        }
        Mesh {
            positions: pos.into_iter().map(|p| p * r).collect(),
            indices: tris.into_iter().flatten().collect(),
            ..Default::default()
        }
    }

    /// A height field z = f(x, y) over [-s, s]² sampled n × n.
    fn height_field(n: usize, s: f32, f: impl Fn(f32, f32) -> f32) -> Mesh {
        let mut m = Mesh::default();
        for i in 0..n {
            for j in 0..n {
                let (x, y) = (
                    -s + 2.0 * s * i as f32 / (n - 1) as f32,
                    -s + 2.0 * s * j as f32 / (n - 1) as f32,
                );
                m.positions.push(Vec3::new(x, y, f(x, y)));
            }
        }
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                let a = (i * n + j) as u32;
                let (b, c, d) = (a + n as u32, a + n as u32 + 1, a + 1);
                m.indices.extend([a, b, c, a, c, d]);
            }
        }
        m
    }

    #[test]
    fn a_sphere_has_k_one_over_r_squared_at_every_resolution() {
        for (levels, r) in [(3, 1.0f32), (4, 17.0), (5, 5.0)] {
            let c = curvature(&icosphere(r, levels), &CurvatureOptions::default()).unwrap();
            let want = 1.0 / (r as f64 * r as f64);
            for (v, k) in c.gaussian.iter().enumerate() {
                assert!(
                    (k - want).abs() / want < 0.01,
                    "level {levels}: K[{v}] = {k}, want {want}"
                );
                assert!(
                    (c.mean[v] - 1.0 / r as f64).abs() * r as f64 <= 0.01,
                    "H[{v}] = {}",
                    c.mean[v]
                );
            }
            assert!(c.boundary.iter().all(|b| !b));
            // Gauss–Bonnet: the total curvature of a sphere is 4π.
            let total: f64 = c.gaussian.iter().zip(&c.area).map(|(k, a)| k * a).sum();
            assert!((total - 4.0 * PI).abs() < 1e-6, "∫K = {total}");
        }
    }

    #[test]
    fn the_fitted_estimator_agrees_on_a_sphere_and_a_saddle() {
        let k = gaussian_curvature_fitted(&icosphere(5.0, 4)).unwrap();
        assert!(
            k.iter().all(|k| (k - 0.04).abs() < 0.04 * 0.02),
            "{:?}",
            &k[..5]
        );
        let m = height_field(41, 0.2, |x, y| x * x - y * y);
        let k = gaussian_curvature_fitted(&m).unwrap();
        let centre = 20 * 41 + 20;
        assert!((k[centre] + 4.0).abs() < 0.1, "K = {}", k[centre]);
    }

    /// A cylinder of radius `r` around y, 6 m long: `n` vertices around, `rings` + 1 rings.
    fn cylinder(r: f32, n: usize, rings: usize) -> Mesh {
        let len = 6.0f32;
        let mut m = Mesh::default();
        for i in 0..=rings {
            for j in 0..n {
                let a = std::f32::consts::TAU * j as f32 / n as f32;
                m.positions.push(Vec3::new(
                    r * a.cos(),
                    len * i as f32 / rings as f32,
                    r * a.sin(),
                ));
            }
        }
        for i in 0..rings {
            for j in 0..n {
                let (a, b) = ((i * n + j) as u32, (i * n + (j + 1) % n) as u32);
                let (c, d) = (b + n as u32, a + n as u32);
                m.indices.extend([a, d, c, a, c, b]);
            }
        }
        m
    }

    #[test]
    fn a_cylinder_is_developable_and_curves_around_its_axis() {
        for n in [24usize, 64] {
            let r = 2.0f32;
            let m = cylinder(r, n, 20);
            let c = curvature(&m, &CurvatureOptions::default()).unwrap();
            for v in 0..m.positions.len() {
                if c.boundary[v] {
                    continue;
                }
                assert!(c.gaussian[v].abs() < 1e-6, "K = {}", c.gaussian[v]);
                assert!(
                    (c.k1[v].abs() - 1.0 / r as f64).abs() < 0.02 / r as f64,
                    "k1 = {}",
                    c.k1[v]
                );
                assert!(c.k2[v].abs() < 1e-3, "k2 = {}", c.k2[v]);
                // The curved direction runs around the axis, not along it.
                assert!(c.dir1[v].y.abs() < 0.05, "dir1 = {}", c.dir1[v]);
            }
            assert_eq!(c.boundary.iter().filter(|b| **b).count(), 2 * n);
        }
    }

    /// The unit direction of the larger principal curvature (normals up, as [`curvature`]
    /// signs it) of the graph z = ½·pᵀA·p at p = (x, y): the eigenvector of the smaller
    /// eigenvalue of the shape operator I⁻¹·II, I = 1 + ∇z∇zᵀ and II = A/√(1 + |∇z|²), lifted
    /// onto the surface as (v, ∇z·v).
    fn graph_direction(a: [[f64; 2]; 2], x: f64, y: f64) -> glam::DVec3 {
        let g = [a[0][0] * x + a[0][1] * y, a[1][0] * x + a[1][1] * y];
        let g2 = 1.0 + g[0] * g[0] + g[1] * g[1];
        // I⁻¹ = 1 − ∇z∇zᵀ/(1 + |∇z|²); the common factor 1/√(1 + |∇z|²) keeps eigenvectors.
        let inv = |i: usize, j: usize| (i == j) as u8 as f64 - g[i] * g[j] / g2;
        let s = |i: usize, j: usize| inv(i, 0) * a[0][j] + inv(i, 1) * a[1][j];
        let (tr, det) = (s(0, 0) + s(1, 1), s(0, 0) * s(1, 1) - s(0, 1) * s(1, 0));
        let small = 0.5 * (tr - (tr * tr - 4.0 * det).max(0.0).sqrt());
        let (v0, v1) = if (s(0, 0) - small).abs() > (s(1, 1) - small).abs() {
            (s(0, 1), small - s(0, 0))
        } else {
            (small - s(1, 1), s(1, 0))
        };
        glam::DVec3::new(v0, v1, g[0] * v0 + g[1] * v1).normalize()
    }

    #[test]
    fn the_principal_direction_follows_the_surface_on_regular_and_irregular_grids() {
        // z = ½(κa·x′² + κb·y′²) in axes (x′, y′) turned by β: an ellipsoid-like and a
        // saddle-like patch, each on a regular grid and on one whose inner vertices moved by
        // up to ±30 % of a cell, compared with the exact direction at every vertex near the
        // middle.
        let beta = 0.5f64;
        let (cb, sb) = (beta.cos(), beta.sin());
        for (ka, kb) in [(2.0f64, 0.5f64), (1.5, -0.5)] {
            // A = R·diag(κa, κb)·Rᵀ.
            let a = [
                [ka * cb * cb + kb * sb * sb, (ka - kb) * cb * sb],
                [(ka - kb) * cb * sb, ka * sb * sb + kb * cb * cb],
            ];
            let z = move |x: f32, y: f32| {
                let (x, y) = (x as f64, y as f64);
                (0.5 * (a[0][0] * x * x + 2.0 * a[0][1] * x * y + a[1][1] * y * y)) as f32
            };
            for (jitter, mean_limit, worst_limit) in [(0.0f32, 0.1, 0.2), (0.3, 3.5, 25.0)] {
                let (n, s) = (61usize, 0.6f32);
                let mut m = height_field(n, s, z);
                let cell = 2.0 * s / (n - 1) as f32;
                let mut rng = crate::generate::rng::Rng::new(5);
                for (k, p) in m.positions.iter_mut().enumerate() {
                    let (i, j) = (k / n, k % n);
                    if i > 0 && j > 0 && i < n - 1 && j < n - 1 {
                        p.x += jitter * cell * rng.range(-1.0, 1.0);
                        p.y += jitter * cell * rng.range(-1.0, 1.0);
                        p.z = z(p.x, p.y);
                    }
                }
                let c = curvature(&m, &CurvatureOptions::default()).unwrap();
                let mut off = Vec::new();
                for (v, p) in m.positions.iter().enumerate() {
                    if p.truncate().length() > 0.3 {
                        continue;
                    }
                    let d = c.dir1[v];
                    assert!((d.length() - 1.0).abs() < 1e-5, "dir1 = {d}");
                    let want = graph_direction(a, p.x as f64, p.y as f64);
                    // A direction: either sign.
                    off.push(d.as_dvec3().dot(want).abs().min(1.0).acos().to_degrees());
                }
                let mean = off.iter().sum::<f64>() / off.len() as f64;
                let worst = off.iter().copied().fold(0.0, f64::max);
                assert!(
                    off.len() > 500 && mean < mean_limit && worst < worst_limit,
                    "κ = ({ka}, {kb}), jitter {jitter}: over {} vertices {mean:.2}° off on \
                     average, {worst:.2}° at worst",
                    off.len()
                );
            }
        }
    }

    #[test]
    fn a_saddle_has_negative_gaussian_curvature() {
        for n in [21usize, 41, 81] {
            // z = x² − y² has K = −4 at the origin.
            let m = height_field(n, 0.2, |x, y| x * x - y * y);
            let c = curvature(&m, &CurvatureOptions::default()).unwrap();
            let centre = (n / 2) * n + n / 2;
            assert!(
                (c.gaussian[centre] + 4.0).abs() < 0.2,
                "n {n}: K = {}",
                c.gaussian[centre]
            );
            assert!(
                c.k1[centre] > 1.8 && c.k2[centre] < -1.8,
                "{} {}",
                c.k1[centre],
                c.k2[centre]
            );
        }
    }

    /// The curvature of `m` as it is and smoothed over `radius_m`.
    fn raw_and_smoothed(m: &Mesh, radius_m: f64) -> (Curvature, Curvature) {
        let smoothed = CurvatureOptions {
            smoothing_m: radius_m,
            ..Default::default()
        };
        (
            curvature(m, &CurvatureOptions::default()).unwrap(),
            curvature(m, &smoothed).unwrap(),
        )
    }

    #[test]
    fn smoothing_tames_noise() {
        let mut m = icosphere(5.0, 4);
        let mut rng = crate::generate::rng::Rng::new(3);
        for p in &mut m.positions {
            *p *= 1.0 + 0.004 * (rng.unit() as f32 - 0.5);
        }
        let spread = |c: &Curvature| {
            let mean = c.gaussian.iter().sum::<f64>() / c.gaussian.len() as f64;
            (c.gaussian.iter().map(|k| (k - mean).powi(2)).sum::<f64>() / c.gaussian.len() as f64)
                .sqrt()
        };
        let (raw, smooth) = raw_and_smoothed(&m, 1.0);
        assert!(
            spread(&smooth) < 0.3 * spread(&raw),
            "{} vs {}",
            spread(&smooth),
            spread(&raw)
        );
        let mean = smooth.gaussian.iter().sum::<f64>() / smooth.gaussian.len() as f64;
        assert!((mean - 0.04).abs() < 0.004, "mean K {mean}");
    }

    #[test]
    fn averaging_keeps_a_constant_field_and_a_vertex_without_area() {
        // A sphere's vertices plus one in no triangle: a constant stays constant; a ramp is
        // pulled towards its neighbours; the lone vertex keeps its value.
        let mut m = icosphere(2.0, 3);
        m.positions.push(Vec3::new(9.0, 9.0, 9.0));
        let c = curvature(&m, &CurvatureOptions::default()).unwrap();
        let inc = Incidence::new(&m);
        let averaging = Averaging::new(&m, &inc, &c.area);
        let n = m.positions.len();
        let constant = averaging.repeat(vec![3.5f64; n], 10);
        assert!(constant.iter().all(|v| (v - 3.5).abs() < 1e-12));
        let ramp: Vec<f64> = (0..n).map(|v| m.positions[v].y as f64).collect();
        let smoothed = averaging.repeat(ramp.clone(), 10);
        assert_eq!(smoothed[n - 1], 9.0);
        let spread = |f: &[f64]| f[..n - 1].iter().map(|v| v * v).sum::<f64>();
        assert!(spread(&smoothed) < spread(&ramp));
    }

    #[test]
    fn smoothing_recovers_the_directions_of_a_noisy_scan() {
        // A cylinder of 10 cm cells with ±4 mm of radial noise: one ring's directions are
        // mostly noise; smoothed over half a metre they run around the axis again.
        let mut m = cylinder(2.0, 126, 60);
        let mut rng = crate::generate::rng::Rng::new(8);
        for p in &mut m.positions {
            let radial = Vec3::new(p.x, 0.0, p.z).normalize();
            *p += radial * 0.004 * rng.range(-1.0, 1.0);
        }
        // The share of vertices away from the rims whose direction leans over 10° off the
        // circle around the axis.
        let astray = |c: &Curvature| {
            let inner: Vec<usize> = (0..m.positions.len())
                .filter(|&v| (0.6..5.4).contains(&m.positions[v].y))
                .collect();
            // (Counted as the complement, so that a NaN counts as astray.)
            let around = inner
                .iter()
                .filter(|&&v| c.dir1[v].y.abs() < 10f32.to_radians().sin())
                .count();
            1.0 - around as f64 / inner.len() as f64
        };
        let (raw, smoothed) = raw_and_smoothed(&m, 0.5);
        let (raw, smoothed) = (astray(&raw), astray(&smoothed));
        assert!(
            raw > 0.3 && smoothed < 0.02,
            "{raw} astray raw, {smoothed} smoothed"
        );
    }

    #[test]
    fn the_angle_sum_holds_at_high_valence_on_tiny_triangles() {
        // A closed fan of 60 triangles, 0.1 mm across, on a cone of known angle deficit: the
        // product of the corners' (cos θ, sin θ)·|a||b| would underflow without rescaling.
        for (n, height) in [(60usize, 0.0f32), (60, 2e-5)] {
            let r = 1e-4f32;
            let mut m = Mesh {
                positions: vec![Vec3::new(0.0, height, 0.0)],
                ..Default::default()
            };
            for k in 0..n {
                let a = std::f32::consts::TAU * k as f32 / n as f32;
                m.positions.push(Vec3::new(r * a.cos(), 0.0, r * a.sin()));
            }
            for k in 0..n as u32 {
                m.indices.extend([0, 1 + (k + 1) % n as u32, 1 + k]);
            }
            let c = curvature(&m, &CurvatureOptions::default()).unwrap();
            let slant = ((r * r + height * height) as f64).sqrt();
            let chord = 2.0 * r as f64 * (PI / n as f64).sin();
            let theta = 2.0 * (0.5 * chord / slant).asin();
            let deficit = 2.0 * PI - n as f64 * theta;
            assert!(!c.boundary[0]);
            let got = c.gaussian[0] * c.area[0];
            assert!(
                (got - deficit).abs() < 1e-6 * (1.0 + deficit.abs()),
                "deficit {got} vs {deficit}"
            );
        }
    }

    #[test]
    fn two_fans_pinched_at_one_vertex_sum_both_fans_angles() {
        // Two flat hexagonal discs meeting only at their centre: Σθ = 4π there, so the
        // angle deficit is 2π − 4π, whatever order the corners come in.
        let mut m = Mesh {
            positions: vec![Vec3::ZERO],
            ..Default::default()
        };
        for plane in 0..2 {
            let base = m.positions.len() as u32;
            for k in 0..6 {
                let a = std::f32::consts::TAU * k as f32 / 6.0;
                m.positions.push(if plane == 0 {
                    Vec3::new(a.cos(), 0.0, a.sin())
                } else {
                    Vec3::new(a.cos(), a.sin(), 0.0)
                });
            }
            for k in 0..6u32 {
                m.indices.extend([0, base + (k + 1) % 6, base + k]);
            }
        }
        let c = curvature(&m, &CurvatureOptions::default()).unwrap();
        let deficit = c.gaussian[0] * c.area[0];
        assert!((deficit + 2.0 * PI).abs() < 1e-9, "{deficit}");
    }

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

    #[test]
    fn the_result_does_not_depend_on_vertex_or_triangle_order() {
        // 40 962 vertices, several blocks. Shuffled, nearly every triangle has its corners in
        // different blocks, and each vertex meets its triangles in another order.
        let m = icosphere(3.0, 6);
        let n = m.positions.len();
        let mut rng = crate::generate::rng::Rng::new(11);
        let mut order: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            order.swap(i, (rng.unit() * (i + 1) as f64) as usize % (i + 1));
        }
        // Vertex v of the original is vertex new_of[v] of the shuffled mesh.
        let mut new_of = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_of[old] = new as u32;
        }
        let mut triangles: Vec<[u32; 3]> = m
            .indices
            .chunks_exact(3)
            .map(|t| {
                [
                    new_of[t[1] as usize],
                    new_of[t[2] as usize],
                    new_of[t[0] as usize],
                ]
            })
            .collect();
        for i in (1..triangles.len()).rev() {
            triangles.swap(i, (rng.unit() * (i + 1) as f64) as usize % (i + 1));
        }
        let shuffled = Mesh {
            positions: order.iter().map(|&old| m.positions[old]).collect(),
            indices: triangles.into_iter().flatten().collect(),
            ..Default::default()
        };
        let (a, b) = (
            curvature(&m, &CurvatureOptions::default()).unwrap(),
            curvature(&shuffled, &CurvatureOptions::default()).unwrap(),
        );
        for (v, &w) in new_of.iter().enumerate() {
            let w = w as usize;
            assert!((a.gaussian[v] - b.gaussian[w]).abs() < 1e-9 * a.gaussian[v].abs());
            assert!((a.mean[v] - b.mean[w]).abs() < 1e-9 * a.mean[v].abs());
            assert!((a.area[v] - b.area[w]).abs() < 1e-12 * a.area[v]);
            assert_eq!(a.boundary[v], b.boundary[w]);
            // On a sphere the direction is arbitrary; it must still be a unit tangent (to the
            // vertex normal, within 2e-3 of the radius here).
            let (d, p) = (b.dir1[w], shuffled.positions[w].normalize());
            assert!(
                (d.length() - 1.0).abs() < 1e-5 && d.dot(p).abs() < 2e-3,
                "{d}"
            );
        }
    }

    #[test]
    fn holes_non_manifold_edges_and_degenerate_triangles_give_finite_results() {
        let mut m = icosphere(1.0, 2);
        // A hole: drop ten triangles.
        m.indices.drain(0..30);
        // A non-manifold fin on an existing edge and a degenerate (zero-area) triangle.
        let (a, b) = (m.indices[0], m.indices[1]);
        m.positions.push(Vec3::new(3.0, 3.0, 3.0));
        let fin = m.positions.len() as u32 - 1;
        m.indices.extend([a, b, fin, a, a, b]);
        // An isolated vertex.
        m.positions.push(Vec3::ZERO);
        let c = curvature(&m, &CurvatureOptions::default()).unwrap();
        for f in [&c.gaussian, &c.mean, &c.k1, &c.k2] {
            assert!(f.iter().all(|v| v.is_finite()));
        }
        assert!(c.boundary.iter().any(|b| *b), "the hole has a boundary");
        let isolated = m.positions.len() - 1;
        assert_eq!(c.area[isolated], 0.0);
        assert_eq!((c.gaussian[isolated], c.mean[isolated]), (0.0, 0.0));
        assert!(c.degenerate >= 1, "the isolated vertex is counted");
        // With or without directions, and with a flipped triangle, every field agrees.
        let mut flipped = m.clone();
        flipped.indices.swap(40, 41);
        for mesh in [&m, &flipped] {
            let with = curvature(mesh, &CurvatureOptions::default()).unwrap();
            let without = curvature(
                mesh,
                &CurvatureOptions {
                    directions: false,
                    ..Default::default()
                },
            )
            .unwrap();
            assert_eq!(with.boundary, without.boundary);
            assert_eq!(with.gaussian, without.gaussian);
            assert_eq!((&with.mean, &with.k1), (&without.mean, &without.k1));
            assert!(without.dir1.iter().all(|d| *d == Vec3::ZERO));
        }
        // Invalid meshes are refused with a reason, not a panic.
        let mut bad = m.clone();
        bad.indices.push(99_999);
        bad.indices.extend([0, 1]);
        assert!(
            curvature(&bad, &CurvatureOptions::default())
                .unwrap_err()
                .contains("refers to vertex")
        );
        let mut nan = m.clone();
        nan.positions[0].x = f32::NAN;
        assert!(
            curvature(&nan, &CurvatureOptions::default())
                .unwrap_err()
                .contains("non-finite")
        );
    }
}
