//! Surfaces fitted to a wall's survey points: the plane of a wall, the cylinder of a barrel
//! vault.
//!
//! * **Plane** by principal component analysis: the normal is the eigenvector of the points'
//!   covariance with the smallest eigenvalue, which minimises the sum of squared distances
//!   (Pearson 1901). RMS is of the orthogonal distances.
//! * **Cylinder** as a search over axis directions: for a direction `d` the points are projected
//!   onto the plane normal to `d` and a circle is fitted algebraically (Kåsa 1976, linear
//!   least squares on `x² + y² + Dx + Ey + F = 0`); Nelder–Mead on two angles minimises the
//!   RMS of the radial residuals, started from each principal axis. The algebraic fit is
//!   biased on short arcs with large noise; with millimetre noise on a vault of metres it is
//!   not measurable, and it needs no starting radius.

use crate::geometry::eigen::scatter;
use glam::{DVec2, DVec3};

/// A fitted plane with an in-plane frame: `v` is the steepest-ascent direction (up the wall),
/// or north on a horizontal surface, `u = v × normal`, so texture courses run level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub origin: DVec3,
    pub normal: DVec3,
    pub u: DVec3,
    pub v: DVec3,
    /// RMS of the points' distances to the plane, metres.
    pub rms: f64,
    pub max: f64,
}

impl Plane {
    /// Plane coordinates of `p` (metres).
    pub fn plane_coordinates(&self, p: DVec3) -> DVec2 {
        let d = p - self.origin;
        DVec2::new(d.dot(self.u), d.dot(self.v))
    }

    pub fn distance(&self, p: DVec3) -> f64 {
        (p - self.origin).dot(self.normal)
    }

    /// The same plane facing the other way (the frame stays right-handed).
    pub fn flipped(&self) -> Plane {
        Plane {
            normal: -self.normal,
            u: -self.u,
            ..*self
        }
    }
}

/// The local frame's up axis (see [`crate::georef`]: Y up, north −Z).
const UP: DVec3 = DVec3::Y;
const NORTH: DVec3 = DVec3::NEG_Z;

/// The least-squares plane of `points`; `None` for fewer than three points or points on a
/// line (the plane is then not determined).
pub fn fit_plane(points: &[DVec3]) -> Option<Plane> {
    if points.len() < 3 {
        return None;
    }
    let weighed: Vec<(DVec3, f64)> = points.iter().map(|p| (*p, 1.0)).collect();
    let (origin, values, vectors) = scatter(&weighed)?;
    let extent = values[2].max(0.0).sqrt();
    // Points on a line: the middle spread vanishes next to the largest.
    if extent.is_nan() || extent <= 0.0 || values[1].max(0.0).sqrt() < 1e-6 * extent.max(1e-3) {
        return None;
    }
    let normal = vectors[0];
    let up_in_plane = UP - normal * UP.dot(normal);
    let v = if up_in_plane.length() > 0.2 {
        up_in_plane.normalize()
    } else {
        (NORTH - normal * NORTH.dot(normal)).normalize()
    };
    let u = v.cross(normal);
    let mut plane = Plane {
        origin,
        normal,
        u,
        v,
        rms: 0.0,
        max: 0.0,
    };
    let (mut s2, mut max) = (0.0, 0.0f64);
    for p in points {
        let d = plane.distance(*p).abs();
        s2 += d * d;
        max = max.max(d);
    }
    plane.rms = (s2 / points.len() as f64).sqrt();
    plane.max = max;
    Some(plane)
}

/// A fitted circular cylinder: axis through `origin` along `axis`, `e1`, `e2` completing a
/// right-handed frame; angles are measured from `e1` towards `e2`, from `theta0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    pub origin: DVec3,
    pub axis: DVec3,
    pub e1: DVec3,
    pub e2: DVec3,
    pub radius: f64,
    /// Where the angle starts: the middle of the widest gap between the points, so a vault
    /// maps to one unbroken strip.
    pub theta0: f64,
    /// RMS of the radial residuals, metres.
    pub rms: f64,
    pub max: f64,
}

impl Cylinder {
    /// (angle from `theta0`, position along the axis, distance from the axis) of `p`.
    pub fn cylinder_coordinates(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        let t = d.dot(self.axis);
        let (x, y) = (d.dot(self.e1), d.dot(self.e2));
        let theta = (y.atan2(x) - self.theta0).rem_euclid(std::f64::consts::TAU);
        DVec3::new(theta, t, x.hypot(y))
    }

    /// The point at cylinder coordinates `c` ([`Cylinder::cylinder_coordinates`]).
    pub fn point_at(&self, c: DVec3) -> DVec3 {
        let a = c.x + self.theta0;
        self.origin + self.axis * c.y + (self.e1 * a.cos() + self.e2 * a.sin()) * c.z
    }

    /// Surface coordinates in metres: arc length on the fitted radius, and length.
    pub fn surface_coordinates(&self, p: DVec3) -> DVec2 {
        let c = self.cylinder_coordinates(p);
        DVec2::new(c.x * self.radius, c.y)
    }

    /// Unit normal pointing away from the axis at `p`.
    pub fn outward(&self, p: DVec3) -> DVec3 {
        let d = p - self.origin;
        (d - self.axis * d.dot(self.axis)).normalize_or_zero()
    }
}

/// The least-squares cylinder of `points` (at least six, not on one plane), or `None`.
pub fn fit_cylinder(points: &[DVec3]) -> Option<Cylinder> {
    if points.len() < 6 {
        return None;
    }
    let weighed: Vec<(DVec3, f64)> = points.iter().map(|p| (*p, 1.0)).collect();
    let (centroid, _, axes) = scatter(&weighed)?;
    let mut best: Option<(f64, DVec3)> = None;
    for start in axes {
        let (f1, f2) = frame(start);
        let cost = |x: [f64; 2]| {
            let d = (start + f1 * x[0] + f2 * x[1]).normalize();
            circle_about(points, centroid, d).map_or(f64::INFINITY, |c| c.rms)
        };
        let x = nelder_mead(cost, [0.0, 0.0], 0.15, 300);
        let d = (start + f1 * x[0] + f2 * x[1]).normalize();
        let rms = cost(x);
        if rms.is_finite() && best.is_none_or(|b| rms < b.0) {
            best = Some((rms, d));
        }
    }
    let (_, axis) = best?;
    circle_about(points, centroid, axis)
}

/// The circle fit of the points projected along `axis`, as a cylinder.
fn circle_about(points: &[DVec3], centroid: DVec3, axis: DVec3) -> Option<Cylinder> {
    let (e1, e2) = frame(axis);
    // Normal equations of x² + y² + D·x + E·y + F = 0.
    let mut a = [[0.0f64; 3]; 3];
    let mut b = [0.0f64; 3];
    let xy: Vec<DVec2> = points
        .iter()
        .map(|p| {
            let d = *p - centroid;
            DVec2::new(d.dot(e1), d.dot(e2))
        })
        .collect();
    for q in &xy {
        let row = [q.x, q.y, 1.0];
        let rhs = -(q.x * q.x + q.y * q.y);
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i] * rhs;
        }
    }
    let [d, e, f] = solve3(a, b)?;
    let centre = DVec2::new(-d / 2.0, -e / 2.0);
    let r2 = centre.length_squared() - f;
    if r2.is_nan() || r2 <= 0.0 || !r2.is_finite() {
        return None;
    }
    let radius = r2.sqrt();
    let (mut s2, mut max) = (0.0, 0.0f64);
    let mut angles: Vec<f64> = Vec::with_capacity(xy.len());
    for q in &xy {
        let r = (*q - centre).length();
        s2 += (r - radius) * (r - radius);
        max = max.max((r - radius).abs());
        let w = *q - centre;
        angles.push(w.y.atan2(w.x));
    }
    angles.sort_by(f64::total_cmp);
    let mut theta0 = 0.0;
    let mut widest = -1.0;
    for k in 0..angles.len() {
        let (a0, a1) = (
            angles[k],
            angles
                .get(k + 1)
                .copied()
                .unwrap_or(angles[0] + std::f64::consts::TAU),
        );
        if a1 - a0 > widest {
            widest = a1 - a0;
            theta0 = 0.5 * (a0 + a1);
        }
    }
    let origin = centroid + e1 * centre.x + e2 * centre.y;
    Some(Cylinder {
        origin,
        axis,
        e1,
        e2,
        radius,
        theta0,
        rms: (s2 / xy.len() as f64).sqrt(),
        max,
    })
}

/// Two unit vectors completing `d` to a right-handed orthonormal frame `(e1, e2, d)`.
pub(super) fn frame(d: DVec3) -> (DVec3, DVec3) {
    let helper = if d.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let e1 = helper.cross(d).normalize();
    (e1, d.cross(e1))
}

/// Nelder–Mead on two variables (Nelder & Mead 1965; standard coefficients).
pub(super) fn nelder_mead(
    f: impl Fn([f64; 2]) -> f64,
    start: [f64; 2],
    step: f64,
    iterations: usize,
) -> [f64; 2] {
    let mut s = [
        start,
        [start[0] + step, start[1]],
        [start[0], start[1] + step],
    ];
    let mut v = s.map(&f);
    for _ in 0..iterations {
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let [b, m, w] = order;
        if (v[w] - v[b]).abs() <= 1e-13 * (1.0 + v[b].abs()) {
            break;
        }
        let c = [(s[b][0] + s[m][0]) / 2.0, (s[b][1] + s[m][1]) / 2.0];
        let at = |t: f64| [c[0] + t * (s[w][0] - c[0]), c[1] + t * (s[w][1] - c[1])];
        let r = at(-1.0);
        let fr = f(r);
        if fr < v[b] {
            let e = at(-2.0);
            let fe = f(e);
            (s[w], v[w]) = if fe < fr { (e, fe) } else { (r, fr) };
        } else if fr < v[m] {
            (s[w], v[w]) = (r, fr);
        } else {
            let k = at(0.5);
            let fk = f(k);
            if fk < v[w] {
                (s[w], v[w]) = (k, fk);
            } else {
                for i in [m, w] {
                    s[i] = [(s[i][0] + s[b][0]) / 2.0, (s[i][1] + s[b][1]) / 2.0];
                    v[i] = f(s[i]);
                }
            }
        }
    }
    let best = (0..3).min_by(|&a, &b| v[a].total_cmp(&v[b])).unwrap_or(0);
    s[best]
}

/// Solves a 3 × 3 system by Gaussian elimination with partial pivoting.
pub(super) fn solve3(mut a: [[f64; 3]; 3], mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < 1e-300 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..3 {
            let k = a[row][col] / a[col][col];
            let pivot_row = a[col];
            for (x, p) in a[row].iter_mut().zip(pivot_row).skip(col) {
                *x -= k * p;
            }
            b[row] -= k * b[col];
        }
    }
    let mut x = [0.0; 3];
    for row in (0..3).rev() {
        let s: f64 = (row + 1..3).map(|j| a[row][j] * x[j]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_plane_and_a_vault_are_recovered() {
        let n = DVec3::new(1.0, 0.2, -0.3).normalize();
        let (a, b) = frame(n);
        let pts: Vec<DVec3> = (0..40)
            .map(|k| {
                let (s, t) = ((k % 7) as f64 * 0.9, (k / 7) as f64 * 1.3);
                let bump = if k % 2 == 0 { 0.002 } else { -0.002 };
                DVec3::new(500.0, 3.0, -20.0) + a * s + b * t + n * bump
            })
            .collect();
        let p = fit_plane(&pts).unwrap();
        assert!(p.normal.dot(n).abs() > 1.0 - 1e-5, "{p:?}");
        assert!((p.rms - 0.002).abs() < 1e-4, "{p:?}");
        // v runs up the wall, u level.
        assert!(p.u.y.abs() < 1e-9 && p.v.y > 0.0);
        let line: Vec<DVec3> = (0..5).map(|k| DVec3::splat(k as f64)).collect();
        assert!(fit_plane(&line).is_none());
        // A half barrel vault of radius 5 along z: sections of 13 points.
        let mut vault = Vec::new();
        for s in 0..6 {
            for k in 0..=12 {
                let psi = std::f64::consts::PI * k as f64 / 12.0;
                let wobble = 0.003 * ((s * 13 + k) as f64).sin();
                let r = 5.0 + wobble;
                vault.push(DVec3::new(
                    r * psi.cos(),
                    7.0 + r * psi.sin(),
                    -4.0 * s as f64,
                ));
            }
        }
        let c = fit_cylinder(&vault).unwrap();
        assert!((c.radius - 5.0).abs() < 2e-3, "{c:?}");
        assert!(c.axis.z.abs() > 1.0 - 1e-6, "{c:?}");
        assert!(c.rms < 0.003, "{c:?}");
        // The crown maps to the middle of one unbroken strip of arc length 5π.
        let ends: Vec<f64> = [vault[0], vault[6], vault[12]]
            .iter()
            .map(|p| c.surface_coordinates(*p).x)
            .collect();
        let span = (ends[2] - ends[0]).abs();
        assert!((span - 5.0 * std::f64::consts::PI).abs() < 0.05, "{ends:?}");
        assert!(
            (ends[1] - 0.5 * (ends[0] + ends[2])).abs() < 0.05,
            "{ends:?}"
        );
        let back = c.point_at(c.cylinder_coordinates(vault[20]));
        assert!(back.distance(vault[20]) < 1e-9);
    }
}
