//! Shapes the corpora build their inputs from: triangles wound to face a side, patches of a
//! surface triangulated regularly or irregularly, rectangles and closed boxes.

use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use glam::Vec3;

/// Adds the triangle wound so that its normal looks along `outward`.
pub fn triangle(m: &mut Mesh, a: Vec3, b: Vec3, c: Vec3, outward: Vec3) {
    let base = m.positions.len() as u32;
    m.positions.extend([a, b, c]);
    if (b - a).cross(c - a).dot(outward) >= 0.0 {
        m.indices.extend([base, base + 1, base + 2]);
    } else {
        m.indices.extend([base, base + 2, base + 1]);
    }
}

/// A surface `point(s, t)` over the unit square in `n × n` cells, each cut along a random
/// diagonal and its inner vertices moved by up to a third of a cell when `rng` is given:
/// an irregular triangulation of the same surface. `outward(s, t)` is its front.
pub fn patch(
    m: &mut Mesh,
    n: usize,
    point: impl Fn(f32, f32) -> Vec3,
    outward: impl Fn(f32, f32) -> Vec3,
    mut rng: Option<&mut Rng>,
) {
    let mut uv = vec![(0.0f32, 0.0f32); (n + 1) * (n + 1)];
    for j in 0..=n {
        for i in 0..=n {
            let (mut s, mut t) = (i as f32 / n as f32, j as f32 / n as f32);
            if let Some(r) = rng.as_deref_mut()
                && i > 0
                && i < n
                && j > 0
                && j < n
            {
                s += ((r.unit() as f32) - 0.5) / (1.5 * n as f32);
                t += ((r.unit() as f32) - 0.5) / (1.5 * n as f32);
            }
            uv[j * (n + 1) + i] = (s, t);
        }
    }
    let at = |i: usize, j: usize| uv[j * (n + 1) + i];
    for j in 0..n {
        for i in 0..n {
            let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            let flip = rng.as_deref_mut().is_some_and(|r| (r.unit() as f32) < 0.5);
            let tris = if flip {
                [[0, 1, 3], [1, 2, 3]]
            } else {
                [[0, 1, 2], [0, 2, 3]]
            };
            for [a, b, c] in tris {
                let mid = (
                    (q[a].0 + q[b].0 + q[c].0) / 3.0,
                    (q[a].1 + q[b].1 + q[c].1) / 3.0,
                );
                let p = |k: usize| point(q[k].0, q[k].1);
                triangle(m, p(a), p(b), p(c), outward(mid.0, mid.1));
            }
        }
    }
}

/// A flat rectangle from `corner` along `u` and `v`, facing `outward`.
pub fn rect(m: &mut Mesh, corner: Vec3, u: Vec3, v: Vec3, outward: Vec3, rng: Option<&mut Rng>) {
    patch(m, 6, |s, t| corner + u * s + v * t, |_, _| outward, rng);
}

/// A closed box, its faces looking out.
pub fn cuboid(lo: Vec3, hi: Vec3) -> Mesh {
    cuboid_with(lo, hi, None)
}

/// A closed box, its faces looking out, each face triangulated irregularly (and still flat)
/// when `rng` is given.
pub fn cuboid_with(lo: Vec3, hi: Vec3, mut rng: Option<&mut Rng>) -> Mesh {
    let mut m = Mesh::default();
    let d = hi - lo;
    for axis in 0..3 {
        let (u, v) = match axis {
            0 => (Vec3::Y * d.y, Vec3::Z * d.z),
            1 => (Vec3::X * d.x, Vec3::Z * d.z),
            _ => (Vec3::X * d.x, Vec3::Y * d.y),
        };
        let mut n = Vec3::ZERO;
        n[axis] = 1.0;
        rect(&mut m, lo, u, v, -n, rng.as_deref_mut());
        let mut far = lo;
        far[axis] = hi[axis];
        rect(&mut m, far, u, v, n, rng.as_deref_mut());
    }
    m
}
