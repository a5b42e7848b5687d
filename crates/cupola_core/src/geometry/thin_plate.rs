//! The thin-plate spline: the smoothest surface `f(x, y)` through scattered values, the
//! interpolant a free-form survey surface is refined on.
//!
//! `f(p) = a₀ + a₁·x + a₂·y + Σ wᵢ·φ(|p − pᵢ|)` with `φ(r) = r²·ln r`, the function of
//! least bending energy `∬ f_xx² + 2 f_xy² + f_yy²` that takes the given values
//! (Duchon 1976; Bookstein 1989 for the linear system). The weights solve
//! `[K + λI  P; Pᵀ 0] [w; a] = [v; 0]`, `Kᵢⱼ = φ(|pᵢ − pⱼ|)`, `P` the rows `(1, xᵢ, yᵢ)`;
//! `λ = 0` interpolates, a larger `λ` smooths.
//!
//! Use [`ThinPlate::fit`], then [`ThinPlate::value`]. Limits: the system is dense, `O(n³)` to
//! solve and `O(n)` per value, so it is meant for the hundreds of points a surveyor shoots on
//! one surface, not for scans (the caller decides how many is too many); points closer than
//! a micrometre are merged (their values averaged), and points on one line give no spline.

use glam::DVec2;

/// A fitted thin-plate spline.
#[derive(Clone, Debug, PartialEq)]
pub struct ThinPlate {
    /// The data points, shifted and scaled into about the unit square (conditioning).
    centres: Vec<DVec2>,
    weights: Vec<f64>,
    affine: [f64; 3],
    shift: DVec2,
    scale: f64,
}

/// `r² ln r`, written in `r²` to save a square root; 0 at 0, its limit.
fn kernel(r2: f64) -> f64 {
    if r2 <= 0.0 { 0.0 } else { 0.5 * r2 * r2.ln() }
}

impl ThinPlate {
    /// The spline through `values` at `points` (`smoothing` 0 interpolates); `None` for fewer
    /// than three distinct points, points on one line, or values that are not finite.
    pub fn fit(points: &[DVec2], values: &[f64], smoothing: f64) -> Option<ThinPlate> {
        if points.len() != values.len()
            || !values.iter().all(|v| v.is_finite())
            || !points.iter().all(|p| p.is_finite())
        {
            return None;
        }
        let (lo, hi) = points.iter().fold(
            (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        );
        let scale = (hi - lo).max_element();
        if scale.is_nan() || scale <= 0.0 {
            return None;
        }
        let shift = (lo + hi) * 0.5;
        // Merge coincident points, whose equal rows would make the system singular.
        let mut centres: Vec<DVec2> = Vec::new();
        let mut sums: Vec<(f64, usize)> = Vec::new();
        let mut order: Vec<usize> = (0..points.len()).collect();
        order.sort_by(|&a, &b| {
            points[a]
                .x
                .total_cmp(&points[b].x)
                .then(points[a].y.total_cmp(&points[b].y))
        });
        let merge = 1e-6 / scale;
        for &i in &order {
            let q = (points[i] - shift) / scale;
            match centres
                .iter()
                .rposition(|c| (q.x - c.x).abs() <= merge && c.distance(q) <= merge)
            {
                Some(k) => {
                    sums[k].0 += values[i];
                    sums[k].1 += 1;
                }
                None => {
                    centres.push(q);
                    sums.push((values[i], 1));
                }
            }
        }
        let n = centres.len();
        if n < 3 {
            return None;
        }
        let size = n + 3;
        let mut a = vec![0.0f64; size * size];
        let mut b = vec![0.0f64; size];
        for i in 0..n {
            for j in 0..n {
                a[i * size + j] = kernel(centres[i].distance_squared(centres[j]));
            }
            a[i * size + i] += smoothing;
            let row = [1.0, centres[i].x, centres[i].y];
            for (k, v) in row.into_iter().enumerate() {
                a[i * size + n + k] = v;
                a[(n + k) * size + i] = v;
            }
            b[i] = sums[i].0 / sums[i].1 as f64;
        }
        let x = solve(&mut a, &mut b, size)?;
        Some(ThinPlate {
            weights: x[..n].to_vec(),
            affine: [x[n], x[n + 1], x[n + 2]],
            centres,
            shift,
            scale,
        })
    }

    /// The spline's value at `p`.
    pub fn value(&self, p: DVec2) -> f64 {
        let q = (p - self.shift) / self.scale;
        let bend: f64 = self
            .centres
            .iter()
            .zip(&self.weights)
            .map(|(c, w)| w * kernel(c.distance_squared(q)))
            .sum();
        self.affine[0] + self.affine[1] * q.x + self.affine[2] * q.y + bend
    }
}

/// Solves the dense `size × size` system `a x = b` (row-major) by Gaussian elimination with
/// partial pivoting; `None` when it is singular.
pub(crate) fn solve(a: &mut [f64], b: &mut [f64], size: usize) -> Option<Vec<f64>> {
    let norm = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for col in 0..size {
        let pivot = (col..size)
            .max_by(|&i, &j| a[i * size + col].abs().total_cmp(&a[j * size + col].abs()))?;
        if a[pivot * size + col].abs() <= 1e-13 * norm.max(1e-300) {
            return None;
        }
        if pivot != col {
            for k in 0..size {
                a.swap(col * size + k, pivot * size + k);
            }
            b.swap(col, pivot);
        }
        let (head, tail) = a.split_at_mut((col + 1) * size);
        let pivot_row = &head[col * size..];
        for (r, row) in tail.chunks_exact_mut(size).enumerate() {
            let k = row[col] / pivot_row[col];
            if k == 0.0 {
                continue;
            }
            for (x, p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= k * p;
            }
            b[col + 1 + r] -= k * b[col];
        }
    }
    let mut x = vec![0.0; size];
    for row in (0..size).rev() {
        let s: f64 = (row + 1..size).map(|j| a[row * size + j] * x[j]).sum();
        x[row] = (b[row] - s) / a[row * size + row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn it_interpolates_reproduces_planes_and_bends_smoothly() {
        let pts: Vec<DVec2> = (0..30)
            .map(|k| DVec2::new((k % 6) as f64 * 1.7 + 100.0, (k / 6) as f64 * 1.3 - 40.0))
            .collect();
        // A plane is in the spline's null space: reproduced everywhere.
        let plane = |p: DVec2| 0.3 + 0.02 * p.x - 0.05 * p.y;
        let vals: Vec<f64> = pts.iter().map(|p| plane(*p)).collect();
        let s = ThinPlate::fit(&pts, &vals, 0.0).unwrap();
        for p in [DVec2::new(101.1, -39.0), DVec2::new(107.3, -35.2)] {
            assert!((s.value(p) - plane(p)).abs() < 1e-9);
        }
        // A bump: the values are taken, and between points the spline stays near the bump.
        let bump = |p: DVec2| 0.05 * ((p.x - 104.0) * 0.6).sin() * ((p.y + 37.0) * 0.5).cos();
        let vals: Vec<f64> = pts.iter().map(|p| bump(*p)).collect();
        let s = ThinPlate::fit(&pts, &vals, 0.0).unwrap();
        for (p, v) in pts.iter().zip(&vals) {
            assert!((s.value(*p) - v).abs() < 1e-9);
        }
        let mid = DVec2::new(104.0 + 0.85, -37.0 + 0.65);
        assert!((s.value(mid) - bump(mid)).abs() < 0.005, "{}", s.value(mid));
        // Duplicates merge; a line or too few points give nothing.
        let mut dup = pts.clone();
        dup.push(pts[3]);
        let mut dv = vals.clone();
        dv.push(vals[3]);
        assert!(ThinPlate::fit(&dup, &dv, 0.0).is_some());
        let line: Vec<DVec2> = (0..5).map(|k| DVec2::splat(k as f64)).collect();
        assert!(ThinPlate::fit(&line, &[0.0; 5], 0.0).is_none());
        assert!(ThinPlate::fit(&pts[..2], &vals[..2], 0.0).is_none());
        assert!(ThinPlate::fit(&pts, &vec![f64::NAN; 30], 0.0).is_none());
    }
}
