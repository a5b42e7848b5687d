//! Tests of the curvature fields against meshes of known curvature (spheres, cylinders,
//! saddles, quadric patches on regular and jittered grids), of smoothing on noisy ones, and
//! of the awkward cases: tiny triangles at high valence, pinched fans, shuffled vertex and
//! triangle order, holes, non-manifold edges, degenerate triangles and invalid meshes.

use super::smoothing::Averaging;
use super::*;
use std::f64::consts::PI;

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
    assert!(matches!(
        curvature(&bad, &CurvatureOptions::default()).unwrap_err(),
        MeshError::IndexOutOfRange { vertex: 99_999, .. }
    ));
    let mut nan = m.clone();
    nan.positions[0].x = f32::NAN;
    assert!(matches!(
        curvature(&nan, &CurvatureOptions::default()).unwrap_err(),
        MeshError::NonFinite { vertex: 0, .. }
    ));
}
