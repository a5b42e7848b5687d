//! One triangle on its own: the point of it nearest to a given point.

use glam::Vec3;

/// The point of triangle `t` nearest to `p`, by the Voronoi regions of its corners, edges and
/// face (Ericson, *Real-Time Collision Detection*, 5.1.5). A degenerate triangle gives the
/// nearest point of its longest edge's region, never NaN for finite input.
pub fn closest_point(p: Vec3, t: [Vec3; 3]) -> Vec3 {
    let [a, b, c] = t;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = va + vb + vc;
    if denom.abs() < f32::MIN_POSITIVE {
        return a;
    }
    a + ab * (vb / denom) + ac * (vc / denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_voronoi_region_gives_its_own_nearest_point() {
        let t = [Vec3::ZERO, Vec3::X, Vec3::Y];
        assert_eq!(
            closest_point(Vec3::new(0.2, 0.3, 5.0), t),
            Vec3::new(0.2, 0.3, 0.0)
        );
        assert_eq!(closest_point(Vec3::new(-1.0, -1.0, 0.0), t), Vec3::ZERO);
        assert_eq!(closest_point(Vec3::new(3.0, -0.5, 1.0), t), Vec3::X);
        assert_eq!(
            closest_point(Vec3::new(0.5, -2.0, 0.0), t),
            Vec3::new(0.5, 0.0, 0.0)
        );
        let hyp = closest_point(Vec3::new(1.0, 1.0, 0.0), t);
        assert!((hyp - Vec3::new(0.5, 0.5, 0.0)).length() < 1e-6);
        let flat = closest_point(Vec3::new(0.5, 1.0, 0.0), [Vec3::ZERO, Vec3::X, Vec3::X]);
        assert!(flat.is_finite());
    }
}
