//! The two-ring quadric fit: a height field `h = a·x² + b·x·y + c·y² + d·x + e·y` fitted by
//! least squares around each vertex in the tangent frame of its area-weighted normal.
//!
//! It gives the [`GaussianEstimator::Fitted`](super::GaussianEstimator::Fitted) curvature,
//! which does not depend on how the surface is triangulated, and the residual that
//! [`mesh_character`](super::mesh_character) reads as scan noise. A vertex with fewer than
//! five distinct neighbours within two rings, no normal, or a singular fit has no fit (zero
//! curvature). Unsmoothed; on all cores.

use crate::geometry::incidence::{Incidence, rotated};
use crate::geometry::mesh::{Mesh, MeshError};
use glam::DVec3;
use rayon::prelude::*;

/// Gaussian curvature from a local height-field fit, for irregular triangulations.
///
/// The angle deficit is exact in total but biased point by point where valences vary; this
/// estimator does not depend on how the surface is triangulated. For each vertex, the
/// neighbours up to two rings away are expressed in the tangent frame of the area-weighted
/// normal and `h = a·x² + b·x·y + c·y² + d·x + e·y` is fitted by least squares; then
/// `K = (4ac − b²) / (1 + d² + e²)²` (the Gaussian curvature of the graph at the origin).
pub fn gaussian_curvature_fitted(mesh: &Mesh) -> Result<Vec<f64>, MeshError> {
    mesh.validate()?;
    let inc = Incidence::new(mesh);
    Ok(fitted(mesh, &inc))
}

pub(super) fn fitted(mesh: &Mesh, inc: &Incidence) -> Vec<f64> {
    (0..mesh.positions.len())
        .into_par_iter()
        .map(|v| {
            quadric_fit(mesh, inc, v).map_or(0.0, |([a, b, c, d, e], _)| {
                (4.0 * a * c - b * b) / (1.0 + d * d + e * e).powi(2)
            })
        })
        .collect()
}

/// The two-ring fit `h = a·x² + b·x·y + c·y² + d·x + e·y` around vertex `v` in the tangent
/// frame of its area-weighted normal: the coefficients and the RMS residual of `h`.
pub(super) fn quadric_fit(mesh: &Mesh, inc: &Incidence, v: usize) -> Option<([f64; 5], f64)> {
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
