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
//!   and every edge's normal curvature below reads that tilt divided by the edge's length;
//! - principal curvatures `κ₁,₂ = H ± √max(H² − K, 0)`;
//! - principal directions from a least-squares fit of the normal-curvature tensor to the
//!   edges' normal curvatures `κₙ = −2·(xⱼ − xᵢ)·n / |xⱼ − xᵢ|²` (Meyer et al. §5.3), each
//!   edge's equation weighted by how flat it lies in the tangent plane (see
//!   [`TensorSums`](directions::TensorSums)); with smoothing, the directions are smoothed too
//!   (see [`smooth_directions`]).
//!
//! A vertex is on a boundary when one of its edges is used by an odd number of triangles
//! (once, at a hole or the rim). Degenerate (zero-area) triangles are skipped; vertices with
//! no area get zeros and are counted in [`Curvature::degenerate`]. Non-manifold edges and
//! holes give finite results. For noisy scans [`CurvatureOptions::smoothing_m`] averages each
//! field over a neighbourhood of about that radius (repeated area-weighted one-ring
//! averaging).
//!
//! The work is laid out in blocks of vertices, one job per block on any free core (see
//! `blocks.rs`). Every vertex sums its triangles in triangle order, so the results do not
//! depend on the number of cores. Every step is linear in the mesh size.
//!
//! The parts: `blocks` (the one-ring sums, block by block), `directions` (the principal
//! directions' fit and their smoothing), `fitted` (the two-ring quadric fit), `smoothing`
//! (area-weighted one-ring averaging).

mod blocks;
mod directions;
mod fitted;
mod smoothing;
#[cfg(test)]
mod tests;

pub use fitted::gaussian_curvature_fitted;

use crate::geometry::incidence::{Incidence, rotated};
use crate::geometry::mesh::{Mesh, MeshError};
use directions::smooth_directions;
use fitted::{fitted, quadric_fit};
use glam::Vec3;
use rayon::prelude::*;
use smoothing::{Averaging, smoothing_iterations};

#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurvatureOptions {
    /// Radius of the smoothing neighbourhood, metres; 0 for none.
    pub smoothing_m: f64,
    /// How the Gaussian curvature is estimated.
    pub gaussian: GaussianEstimator,
    /// Whether to fit the principal directions (zero vectors when off).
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
    pub fn for_mesh(mesh: &Mesh) -> Result<(CurvatureOptions, MeshCharacter), MeshError> {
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
pub fn mesh_character(mesh: &Mesh) -> Result<MeshCharacter, MeshError> {
    mesh.validate()?;
    let inc = Incidence::new(mesh);
    let n = mesh.positions.len();
    // Valence = distinct neighbours; boundary vertices (an edge used once) are left out.
    let valences: Vec<usize> = (0..n)
        .into_par_iter()
        .map(|v| {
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
    let mut residuals: Vec<f64> = (0..sample.len())
        .into_par_iter()
        .map(|i| quadric_fit(mesh, &inc, sample[i]).map_or(f64::NAN, |f| f.1))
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

/// Curvature of every vertex of `mesh`, on all cores, block by block (see the module doc).
/// Fails only on an invalid mesh (indices out of range, non-finite positions), naming the
/// fault.
pub fn curvature(mesh: &Mesh, options: &CurvatureOptions) -> Result<Curvature, MeshError> {
    mesh.validate()?;
    let n = mesh.positions.len();
    let Curvature {
        mut gaussian,
        mut mean,
        mut k1,
        mut k2,
        mut dir1,
        area,
        boundary,
        degenerate,
    } = blocks::one_ring_fields(mesh, options.directions);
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
        k1 = (0..n).into_par_iter().map(|v| mean[v] + root(v)).collect();
        k2 = (0..n).into_par_iter().map(|v| mean[v] - root(v)).collect();
    }
    Ok(Curvature {
        k1,
        k2,
        dir1,
        degenerate,
        boundary,
        gaussian,
        mean,
        area,
    })
}

/// Gaussian curvature only, unsmoothed: `K = (2π − Σθ) / A` at every vertex.
pub fn gaussian_curvature(mesh: &Mesh) -> Result<Vec<f64>, MeshError> {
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
