//! Lean and flatness maps against surfaces with known answers, at GGRS87 magnitudes: a wall
//! leaning 20 mm per m with ±2 mm of noise on an irregular mesh, a plumb wall with a 15 mm
//! bulge, a region of it clear of the bulge, and a barrel vault whose crown sags 30 mm.

use super::shapes::patch;
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::georef::{Enh, Georef};
use cupola_core::visit::{Primitive, flatness};
use glam::Vec3;

fn georef() -> Georef {
    Georef {
        crs: "GGRS87".into(),
        origin: Enh::new(502_130.0, 3_929_240.0, 0.6),
    }
}

/// A wall 6 m long (north) and 4 m high facing east (local +x), its face at x = `lean`·y
/// plus `bump`(y, z) plus noise up to `noise`, triangulated irregularly.
fn wall(lean: f32, noise: f32, bump: impl Fn(f32, f32) -> f32, rng: &mut Rng) -> Mesh {
    let mut m = Mesh::default();
    let mut shaken = Rng::new(99);
    let mut jitter: Vec<f32> = (0..10_000)
        .map(|_| noise * (2.0 * shaken.unit() as f32 - 1.0))
        .collect();
    patch(
        &mut m,
        40,
        |s, t| {
            let (y, z) = (4.0 * t, -6.0 * s);
            Vec3::new(lean * y + bump(y, z), y, z)
        },
        |_, _| Vec3::X,
        Some(rng),
    );
    // The noise across the face, vertex by vertex.
    for (k, p) in m.positions.iter_mut().enumerate() {
        p.x += jitter[k % jitter.len()];
    }
    jitter.clear();
    m
}

/// The vertex standing proudest of the fit.
fn proudest(m: &Mesh, f: &cupola_core::visit::Flatness) -> Vec3 {
    *m.positions
        .iter()
        .zip(&f.per_vertex[0])
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap()
        .0
}

fn bulge(y: f32, z: f32) -> f32 {
    let r2 = (y - 2.0).powi(2) + (z + 3.0).powi(2);
    0.015 * (-r2 / (2.0 * 0.4f32.powi(2))).exp()
}

#[test]
fn a_leaning_noisy_wall_reads_its_lean_its_facing_and_its_noise() {
    let mut rng = Rng::new(1);
    let m = wall(0.020, 0.002, |_, _| 0.0, &mut rng);
    let f = flatness(&[&m], &georef(), Primitive::Plane, None, None).unwrap();
    let lean = f.plane.lean_mm_per_m();
    let azimuth = f.plane.azimuth_deg().unwrap();
    assert!((lean - 20.0).abs() < 0.3, "lean {lean} mm per m");
    assert!((azimuth - 90.0).abs() < 0.5, "faces {azimuth}°");
    // Uniform noise of ±2 mm: RMS 2/√3 = 1.15 mm.
    assert!(f.rms_m > 0.0009 && f.rms_m < 0.0014, "RMS {}", f.rms_m);
    assert!(
        f.max_m < 0.0022 && f.min_m > -0.0022,
        "{} to {}",
        f.min_m,
        f.max_m
    );
    let binned: f64 = f.histogram.iter().map(|b| b.1).sum();
    assert!(
        (binned - f.area_m2).abs() < 1e-6,
        "{binned} m² binned of {}",
        f.area_m2
    );
    assert!(f.area_m2 > 24.0 && f.area_m2 < 24.05, "{} m²", f.area_m2);
    println!("leaning wall: {}", f.describe());
}

#[test]
fn a_bulge_reads_its_height_where_it_is_and_a_region_beside_it_is_flat() {
    let mut rng = Rng::new(2);
    let m = wall(0.0, 0.0, bulge, &mut rng);
    let f = flatness(&[&m], &georef(), Primitive::Plane, None, None).unwrap();
    // The fit moves towards the bulge by its mean over the wall; its rise stays 15 mm.
    let rise = f.max_m - f.min_m;
    assert!((rise - 0.015).abs() < 0.0005, "rise {rise}");
    let at = proudest(&m, &f);
    assert!(
        (at.y - 2.0).abs() < 0.25 && (at.z + 3.0).abs() < 0.25,
        "the highest at {at}"
    );
    assert!(f.plane.lean_mm_per_m() < 0.5);
    // A 1.5 m square at the wall's south end, clear of the bulge: flat, and NaN elsewhere.
    let g = georef();
    let corner = |y: f64, z: f64| g.to_crs_f64(glam::DVec3::new(0.0, y, z));
    let square = [
        corner(0.5, -0.2),
        corner(0.5, -1.7),
        corner(2.0, -1.7),
        corner(2.0, -0.2),
    ];
    let r = flatness(&[&m], &g, Primitive::Plane, Some(&square), None).unwrap();
    assert!(r.max_m - r.min_m < 0.0003, "{} to {}", r.min_m, r.max_m);
    // The triangles whose centroids it holds.
    assert!((r.area_m2 - 2.25).abs() < 0.1, "{} m²", r.area_m2);
    let outside = r.per_vertex[0].iter().filter(|d| d.is_nan()).count();
    assert!(outside > m.positions.len() / 2);
    println!(
        "bulged wall: {}; its south end: {}",
        f.describe(),
        r.describe()
    );
}

#[test]
fn a_vault_s_sagging_crown_reads_proud_against_its_cylinder() {
    let mut rng = Rng::new(3);
    let r = 5.0f32;
    let mut m = Mesh::default();
    // Intrados of a barrel along z (10 m), its faces looking at the axis; the crown sags
    // (towards the axis) by up to 30 mm round z = −5.
    let sag = |a: f32, z: f32| {
        let d2 = (a - std::f32::consts::FRAC_PI_2).powi(2) * r * r + (z + 5.0).powi(2);
        0.030 * (-d2 / (2.0 * 0.8f32.powi(2))).exp()
    };
    patch(
        &mut m,
        48,
        |s, t| {
            let a = std::f32::consts::PI * s;
            let z = -10.0 * t;
            let rr = r - sag(a, z);
            Vec3::new(rr * a.cos(), rr * a.sin() + 7.0, z)
        },
        |s, _| {
            let a = std::f32::consts::PI * s;
            -Vec3::new(a.cos(), a.sin(), 0.0)
        },
        Some(&mut rng),
    );
    let f = flatness(
        &[&m],
        &georef(),
        Primitive::Cylinder,
        None,
        Some(-glam::DVec3::Y),
    )
    .unwrap();
    let c = f.cylinder.unwrap();
    assert!((c.radius_m - 5.0).abs() < 0.01, "radius {}", c.radius_m);
    assert!(
        c.slope_deg() < 0.1 && (c.bearing_deg() - 0.0).abs() < 0.5
            || (c.bearing_deg() - 180.0).abs() < 0.5
    );
    let rise = f.max_m - f.min_m;
    assert!((rise - 0.030).abs() < 0.003, "sag {rise}");
    let at = proudest(&m, &f);
    assert!(
        at.y > 11.5 && (at.z + 5.0).abs() < 0.5,
        "the sag is proud at the crown: {at}"
    );
    println!("sagging vault: {}", f.describe());
}
