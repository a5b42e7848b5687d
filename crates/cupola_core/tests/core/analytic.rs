//! Surfaces with known geometry, made in the tests: spheres, spheroids and cylinders as
//! surfaces of revolution about Y, and what the analysis must read off them.

use cupola_core::dome::{SegmentOptions, Segmentation, segment_dome};
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use glam::{Vec2, Vec3};

/// A surface of revolution about Y: `profile(t)` gives (distance from the axis, height) for
/// t in [0, 1] from the rim up; `columns` around, `rows` up; normals face the axis (an
/// intrados), UV0 in metres of arc length around and up.
pub fn revolution(profile: impl Fn(f64) -> (f64, f64), columns: usize, rows: usize) -> Mesh {
    let mut m = Mesh::default();
    let mut up = vec![0.0; rows + 1];
    for j in 1..=rows {
        let (a, b) = (
            profile((j - 1) as f64 / rows as f64),
            profile(j as f64 / rows as f64),
        );
        up[j] = up[j - 1] + ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    }
    for i in 0..=columns {
        let theta = std::f64::consts::TAU * i as f64 / columns as f64;
        for (j, along) in up.iter().enumerate() {
            let (rho, y) = profile(j as f64 / rows as f64);
            m.positions.push(Vec3::new(
                (rho * theta.cos()) as f32,
                y as f32,
                (-rho * theta.sin()) as f32,
            ));
            m.uv0.push(Vec2::new((rho * theta) as f32, *along as f32));
        }
    }
    let id = |i: usize, j: usize| (i * (rows + 1) + j) as u32;
    for i in 0..columns {
        for j in 0..rows {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            m.indices.extend([a, d, c, a, c, b]);
        }
    }
    m.compute_normals();
    m
}

/// A spheroid dome, semi-axes `a` (horizontal) and `c` (vertical), from its equator up to
/// `top` of its height (an open eye above).
pub fn spheroid(a: f64, c: f64, top: f64, columns: usize, rows: usize) -> Mesh {
    let top_angle = (top).asin();
    revolution(
        |t| {
            let phi = t * top_angle; // latitude
            (a * phi.cos(), c * phi.sin())
        },
        columns,
        rows,
    )
}

/// Radius of the parallel's normal section on a spheroid at height `y`: the length of the
/// normal from the surface to the axis, `a²·√(x²/a⁴ + y²/c⁴)`.
pub fn spheroid_parallel_radius(a: f64, c: f64, y: f64) -> f64 {
    let x2 = a * a * (1.0 - (y / c).powi(2)).max(0.0);
    a * a * (x2 / a.powi(4) + y * y / c.powi(4)).sqrt()
}

pub fn segment(mesh: &Mesh) -> Segmentation {
    segment_dome(mesh, &SegmentOptions::default(), &Progress::default()).unwrap()
}

#[test]
fn a_sphere_zone_reads_its_radius_within_one_percent() {
    for (name, mesh) in [
        ("fine", spheroid(10.0, 10.0, 0.95, 720, 160)),
        ("coarse", spheroid(10.0, 10.0, 0.95, 240, 60)),
    ] {
        let seg = segment(&mesh);
        assert!(seg.zones.len() > 4, "{name}: {} zones", seg.zones.len());
        for z in &seg.zones {
            assert!(
                (z.radius_m - 10.0).abs() <= 0.1,
                "{name}: {} R {:.3} m",
                z.name,
                z.radius_m
            );
        }
        let (lo, hi) = seg.zones.iter().fold((f64::MAX, 0.0f64), |(a, b), z| {
            (a.min(z.radius_m), b.max(z.radius_m))
        });
        println!("sphere R 10 m, {name}: zones read {lo:.4}–{hi:.4} m");
    }
}

#[test]
fn a_spheroid_zone_reads_its_largest_radius_within_two_percent() {
    let (a, c) = (12.0, 8.0);
    let mesh = spheroid(a, c, 0.95, 720, 200);
    let seg = segment(&mesh);
    let mut worst: f64 = 0.0;
    for (zone, z) in seg.zones.iter().enumerate() {
        // The largest radius on the zone: that of its highest face's centroid.
        let top = (0..mesh.triangle_count())
            .filter(|&t| seg.zone_of_face[t] as usize == zone)
            .map(|t| {
                let [p, q, r] = mesh.triangle(t);
                ((p + q + r) / 3.0).y as f64
            })
            .fold(f64::MIN, f64::max);
        let truth = spheroid_parallel_radius(a, c, top);
        let error = (z.radius_m - truth).abs() / truth;
        worst = worst.max(error);
        assert!(
            error <= 0.02,
            "{}: R {:.3} m, largest on the surface {truth:.3} m",
            z.name,
            z.radius_m
        );
    }
    println!(
        "spheroid 12 × 8 m: {} zones, worst radius error {:.2} %",
        seg.zones.len(),
        worst * 100.0
    );
}

/// The arc length of a plane curve `profile` (ρ, y) from parameter `t0` to `t1` (Simpson's
/// rule over 2000 steps, exact at a micrometre on the corpus's domes); the curve is only
/// read between the two.
pub fn arc_length(profile: impl Fn(f64) -> (f64, f64), t0: f64, t1: f64) -> f64 {
    if t1 == t0 {
        return 0.0;
    }
    let (lo, hi) = (t0.min(t1), t0.max(t1));
    let n = 2000;
    let h = (t1 - t0) / n as f64;
    let speed = |t: f64| {
        let (a, b) = ((t - 1e-6).max(lo), (t + 1e-6).min(hi));
        let (p, q) = (profile(a), profile(b));
        ((q.0 - p.0).powi(2) + (q.1 - p.1).powi(2)).sqrt() / (b - a)
    };
    let weight = |k: usize| match k {
        0 => 1.0,
        k if k == n => 1.0,
        k if k % 2 == 1 => 4.0,
        _ => 2.0,
    };
    (0..=n)
        .map(|k| weight(k) * speed(t0 + h * k as f64))
        .sum::<f64>()
        * h
        / 3.0
}
