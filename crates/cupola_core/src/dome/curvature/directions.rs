//! Principal directions: the per-vertex least-squares fit of the normal-curvature tensor to
//! the edges' normal curvatures ([`TensorSums`], fed by the one-ring pass), and their
//! smoothing for noisy scans ([`smooth_directions`]).
//!
//! A direction is a unit tangent without sign; it is zero where the fit is singular (fewer
//! than three usable edges, no normal), and arbitrary where the two principal curvatures are
//! equal (an umbilic, as everywhere on a sphere).

use super::smoothing::Averaging;
use crate::geometry::incidence::{Incidence, rotated};
use crate::geometry::mesh::Mesh;
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// The normal equations of one vertex's curvature-tensor fit: `a·x̂² + 2b·x̂ŷ + c·ŷ² = κₙ` for
/// every edge, (x̂, ŷ) the unit tangent of the edge's projection on the tangent plane in the
/// frame (u, w) of the vertex normal n, and `κₙ = −2·d·n / |d|²` (Meyer et al. §5.3).
///
/// Each edge's equation is weighted by `s = t²/|d|²`, t the length of the projection: the
/// equation times s reads `(a·x² + 2b·xy + c·y²)/|d|² = κₙ·s`, with (x, y) = t·(x̂, ŷ), so it
/// needs one division per edge instead of two, and it gives less say to an edge steep to the
/// tangent plane, whose tangent direction is the least certain. On a fine mesh s ≈ 1.
#[derive(Clone, Copy, Default)]
pub(super) struct TensorSums {
    /// The vertex normal n and its tangent frame (u, w); all zero where there is no normal.
    frame: (DVec3, DVec3, DVec3),
    s: [f64; 6],
    r: [f64; 3],
    edges: u32,
}

impl TensorSums {
    /// Empty sums in the tangent frame of the unit normal `n` (or of none, when zero).
    pub(super) fn at(n: DVec3) -> TensorSums {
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
    pub(super) fn add(&mut self, d: DVec3) {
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
    pub(super) fn direction(&self) -> Vec3 {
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

/// A symmetric 3 × 3 matrix by its entries xx, xy, xz, yy, yz, zz, to be averaged. In `f32`:
/// it only carries a direction, and the rounds of averaging stream the whole field each
/// time, so half the size is worth more than the precision.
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
pub(super) fn smooth_directions(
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
    (0..dir1.len())
        .into_par_iter()
        .map(|v| {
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
        .collect()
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
