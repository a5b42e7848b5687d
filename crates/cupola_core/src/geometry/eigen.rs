//! Eigen-decomposition of a symmetric 3 × 3 matrix, and the weighted second moments it is
//! taken of: the plane, axis and direction fits of the survey, of the vaults, of a measured
//! region and of a proposal's columns read their normals and spreads from it.

use glam::DVec3;

/// Eigenvalues (ascending) and unit eigenvectors of a symmetric 3 × 3 matrix, by cyclic
/// Jacobi rotations (Golub & Van Loan, 8.5).
pub fn symmetric_eigen(mut a: [[f64; 3]; 3]) -> ([f64; 3], [DVec3; 3]) {
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-30 * scale.max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q] == 0.0 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for row in a.iter_mut() {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = std::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = std::array::from_fn(|k| s * rp[k] + c * rq[k]);
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut order = [0usize, 1, 2];
    order.sort_by(|&i, &j| a[i][i].total_cmp(&a[j][j]));
    let values = order.map(|i| a[i][i]);
    let vectors = order.map(|i| DVec3::new(v[0][i], v[1][i], v[2][i]).normalize_or_zero());
    (values, vectors)
}

/// The weighted second moment Σ w·v·vᵀ of `vectors`: of unit normals, the axes they gather
/// round; of offsets from a centroid, their scatter.
pub fn second_moment(vectors: impl IntoIterator<Item = (DVec3, f64)>) -> [[f64; 3]; 3] {
    let mut m = [[0.0f64; 3]; 3];
    for (v, w) in vectors {
        let v = v.to_array();
        for (i, row) in m.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x += w * v[i] * v[j];
            }
        }
    }
    m
}

/// The weighted centroid of `points` and the axes of their scatter about it (eigenvalues
/// ascending, unit axes: the first is the normal of their least-squares plane); `None` when
/// they weigh nothing.
pub fn scatter(points: &[(DVec3, f64)]) -> Option<(DVec3, [f64; 3], [DVec3; 3])> {
    let weight: f64 = points.iter().map(|p| p.1).sum();
    if weight.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let centroid = points.iter().map(|(p, w)| *p * *w).sum::<DVec3>() / weight;
    let (values, axes) = symmetric_eigen(second_moment(
        points.iter().map(|(p, w)| (*p - centroid, *w)),
    ));
    Some((centroid, values, axes))
}
