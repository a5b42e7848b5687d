//! The demo dome: its design, and what the curvature and contour analysis read off it.

use super::root;
use cupola_core::dome::curvature::{
    CurvatureOptions, GaussianEstimator, curvature, sign_change_heights,
};
use cupola_core::dome::{contours, plan_curvature};
use cupola_core::generate::dome::{self, DomeSpec, Plan, Variant};

#[test]
fn the_plan_is_the_designed_polycentric_oval() {
    let spec = DomeSpec::default();
    let plan = Plan::new(&spec);
    let n = 4000;
    let pts: Vec<_> = (0..n)
        .map(|i| plan.at(plan.length() * i as f64 / n as f64))
        .collect();
    let max_x = pts.iter().map(|p| p.0.x.abs()).fold(0.0, f64::max);
    let max_y = pts.iter().map(|p| p.0.y.abs()).fold(0.0, f64::max);
    assert!(
        (2.0 * max_x - 17.0).abs() < 1e-3 && (2.0 * max_y - 12.5).abs() < 1e-3,
        "{max_x} {max_y}"
    );
    // Tangent (G1) but not curvature (G2) continuous at every sector boundary.
    let starts = plan.sector_starts();
    assert_eq!(starts.len(), 8);
    for &s in &starts {
        let (p0, t0, k0) = plan.at(s - 1e-7);
        let (p1, t1, k1) = plan.at(s + 1e-7);
        assert!(
            p0.distance(p1) < 1e-5 && t0.distance(t1) < 1e-5,
            "kink at {s}"
        );
        assert!((k0 - k1).abs() > 0.1, "no curvature jump at {s}");
    }
    let (w, h) = dome::texture_extent(&spec);
    assert!((13.0..15.0).contains(&h), "meridian length {h}");
    assert!((40.0..50.0).contains(&w), "perimeter {w}");
}

#[test]
fn the_committed_dome_models_and_fresco_are_there() {
    for name in ["dome_quads.glb", "dome_irregular.glb", "dome_noisy.glb"] {
        let meshes =
            cupola_core::io::gltf::read_meshes(&root().join("assets/pisa").join(name)).unwrap();
        let shell = meshes
            .iter()
            .find(|m| m.name == "dome_intrados")
            .expect("the shell node");
        assert_eq!(
            shell.mesh.positions.len(),
            (dome::COLUMNS + 1) * (dome::ROWS + 1)
        );
        assert_eq!(shell.mesh.uv0.len(), shell.mesh.positions.len());
    }
    let fresco = image::open(root().join("assets/pisa/fresco.png")).unwrap();
    assert!(
        fresco.width() >= 4096,
        "fresco {}×{}",
        fresco.width(),
        fresco.height()
    );
    cupola_core::scene::load(&root().join("scenes/pisa_dome.ron")).unwrap();
}

/// Mean Gaussian curvature by height over the arc sectors of a variant, and the height above
/// the impost where it changes sign.
/// The curvature options are the ones Cupola chooses from the mesh itself.
fn sign_change(variant: Variant, band: f64) -> f64 {
    let spec = DomeSpec::default();
    let plan = Plan::new(&spec);
    let (shell, _) = dome::shell(&spec, variant).welded(1e-5);
    let (options, _) = CurvatureOptions::for_mesh(&shell).unwrap();
    let c = curvature(&shell, &options).unwrap();
    // Vertices over the middle of the four arcs (sectors 0, 2, 4, 6), away from the rims.
    let starts = plan.sector_starts();
    let ends: Vec<f64> = starts
        .iter()
        .skip(1)
        .copied()
        .chain([plan.length()])
        .collect();
    let in_arc = |p: glam::Vec3, z: f64| {
        let s = spec.scale(z);
        let ang = (-p.z as f64).atan2(p.x as f64);
        // Plan position of the vertex, by its direction from the centre.
        let pos = (0..8).find(|&k| {
            let (a0, a1) = (plan.at(starts[k]).0 * s, plan.at(ends[k]).0 * s);
            let (b0, b1) = (a0.y.atan2(a0.x), a1.y.atan2(a1.x));
            let within = |x: f64, lo: f64, hi: f64| {
                if lo <= hi {
                    x > lo && x < hi
                } else {
                    x > lo || x < hi
                }
            };
            within(ang, b0, b1)
        });
        pos.is_some_and(|k| k % 2 == 0)
    };
    let (mut hs, mut ks, mut ws) = (Vec::new(), Vec::new(), Vec::new());
    for (v, p) in shell.positions.iter().enumerate() {
        let z = p.y as f64 - spec.impost;
        if z > 0.5 && z < spec.height - 0.5 && !c.boundary[v] && in_arc(*p, z) {
            hs.push(z);
            ks.push(c.gaussian[v]);
            ws.push(c.area[v]);
        }
    }
    let found = sign_change_heights(&hs, &ks, &ws, band);
    assert_eq!(found.len(), 1, "{variant:?}: sign changes at {found:?}");
    found[0]
}

#[test]
fn gaussian_curvature_changes_sign_at_the_designed_contour() {
    let want = DomeSpec::default().inflection;
    for (variant, band) in [
        (Variant::Quads, 0.1),
        (Variant::Noisy, 0.2),
        (Variant::Irregular, 0.2),
    ] {
        let h = sign_change(variant, band);
        assert!(
            (h - want).abs() <= 0.05,
            "{variant:?}: sign change at {h:.3} m, designed {want} m"
        );
    }
}

#[test]
fn the_curvature_estimator_is_chosen_from_the_mesh() {
    // The noisy scan needs a smoothing scale of about a metre; the irregular triangles the
    // fitted estimator (the angle deficit is biased on their mixed valences).
    let spec = DomeSpec::default();
    for (variant, estimator, smoothed) in [
        (Variant::Quads, GaussianEstimator::AngleDeficit, false),
        (Variant::Irregular, GaussianEstimator::Fitted, false),
        (Variant::Noisy, GaussianEstimator::AngleDeficit, true),
    ] {
        let (shell, _) = dome::shell(&spec, variant).welded(1e-5);
        let (options, character) = CurvatureOptions::for_mesh(&shell).unwrap();
        println!("{variant:?}: {character:?} -> {options:?}");
        assert_eq!(options.gaussian, estimator, "{variant:?}: {character:?}");
        if smoothed {
            assert!(
                (0.7..1.5).contains(&options.smoothing_m),
                "{variant:?}: {options:?}"
            );
        } else {
            assert_eq!(options.smoothing_m, 0.0, "{variant:?}: {character:?}");
        }
    }
}

#[test]
fn contours_read_the_arcs_and_the_straight_joints() {
    let spec = DomeSpec::default();
    let plan = Plan::new(&spec);
    let (shell, _) = dome::shell(&spec, Variant::Quads).welded(1e-5);
    for c in contours(&shell, spec.impost + 1.05, 2.0) {
        let z = c.height - spec.impost;
        let s = spec.scale(z);
        assert_eq!(c.polylines.len(), 1, "at {z}");
        let line = &c.polylines[0];
        assert!(line.closed);
        assert!((line.length() - plan.length() * s).abs() / (plan.length() * s) < 0.002);
        let k = plan_curvature(line, 0.5);
        let (small, large) = (1.0 / (spec.small_radius * s), 1.0 / (spec.large_radius * s));
        let near = |v: f64, want: f64| (v - want).abs() < 0.08 * small;
        let share =
            |want: f64| k.iter().filter(|v| near(**v, want)).count() as f64 / k.len() as f64;
        // Each of the three curvatures holds over a good part of the contour, as designed.
        assert!(
            share(small) > 0.15 && share(large) > 0.25 && share(0.0) > 0.1,
            "at {z}: {} {} {}",
            share(small),
            share(large),
            share(0.0)
        );
    }
}

#[test]
fn the_main_sectors_are_found_at_the_designed_transitions() {
    let spec = DomeSpec::default();
    let plan = Plan::new(&spec);
    let designed: Vec<f64> = plan
        .sector_starts()
        .iter()
        .map(|&s| {
            let p = plan.at(s).0;
            p.y.atan2(p.x)
        })
        .collect();
    for (variant, window) in [
        (Variant::Quads, 0.5),
        (Variant::Noisy, 1.0),
        (Variant::Irregular, 1.0),
    ] {
        let (shell, _) = dome::shell(&spec, variant).welded(1e-5);
        // Contours from 1 m above the impost to just below the sign change.
        let cs = contours(&shell, spec.impost + 1.05, 1.0);
        let cs: Vec<_> = cs
            .into_iter()
            .filter(|c| c.height - spec.impost < spec.inflection)
            .collect();
        let cuts = cupola_core::dome::main_sectors(&cs, window, 0.3);
        assert_eq!(cuts.len(), 8, "{variant:?}: {cuts:?}");
        for d in &designed {
            let nearest = cuts
                .iter()
                .map(|c| {
                    let e = (c.angle - d).rem_euclid(std::f64::consts::TAU);
                    e.min(std::f64::consts::TAU - e)
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                nearest < 2f64.to_radians(),
                "{variant:?}: no cut near {:.1}°: {cuts:?}",
                d.to_degrees()
            );
        }
    }
}

#[test]
fn every_variant_segments_into_zones_within_the_tolerance_of_1_100() {
    let spec = DomeSpec::default();
    let options = cupola_core::dome::SegmentOptions::default();
    for variant in [Variant::Quads, Variant::Noisy, Variant::Irregular] {
        let shell = dome::shell(&spec, variant);
        let progress = cupola_core::progress::Progress::default();
        let seg = cupola_core::dome::segment_dome(&shell, &options, &progress).unwrap();
        println!(
            "{variant:?}: {} zones, options {:?}",
            seg.zones.len(),
            seg.curvature_options
        );
        for z in &seg.zones {
            println!(
                "  {:7} {:4} faces {:6.2} m² R {:6.2} m α {:5.2}° Δ {:5.2} mm",
                z.name, z.faces, z.area_m2, z.radius_m, z.alpha_max_deg, z.delta_max_mm
            );
        }
        // The sign-change contour, within ±5 cm of the design.
        assert_eq!(seg.sign_change_heights.len(), 1, "{variant:?}");
        let h = seg.sign_change_heights[0] - spec.impost;
        assert!((h - spec.inflection).abs() <= 0.05, "{variant:?}: {h}");
        // The eight main sectors: four joints, two of each curvature.
        let kinds: Vec<_> = seg.sectors.iter().map(|s| s.kind).collect();
        assert_eq!(kinds.len(), 8, "{variant:?}: {kinds:?}");
        use cupola_core::dome::SectorKind::*;
        for (kind, count) in [(Joint, 4), (LowerCurvature, 2), (HigherCurvature, 2)] {
            assert_eq!(
                kinds.iter().filter(|k| **k == kind).count(),
                count,
                "{variant:?}: {kinds:?}"
            );
        }
        // Every zone within tolerance; every face in a zone; areas add up.
        assert!((seg.tolerance_mm - 20.0).abs() < 1e-9);
        for z in &seg.zones {
            assert!(z.delta_max_mm <= seg.tolerance_mm, "{variant:?}: {z:?}");
            assert!(!z.boundary.is_empty(), "{}", z.name);
        }
        assert_eq!(seg.zone_of_face.len(), shell.triangle_count());
        assert!(
            seg.zone_of_face
                .iter()
                .all(|z| (*z as usize) < seg.zones.len())
        );
        let total: f64 = (0..shell.triangle_count())
            .map(|t| {
                let [a, b, c] = shell.triangle(t);
                0.5 * (b - a).cross(c - a).length() as f64
            })
            .sum();
        let zoned: f64 = seg.zones.iter().map(|z| z.area_m2).sum();
        assert!((total - zoned).abs() < 1e-6 * total, "{total} {zoned}");
        assert!(
            (18..=40).contains(&seg.zones.len()),
            "{variant:?}: {} zones",
            seg.zones.len()
        );
    }
}

#[test]
fn a_coarser_scale_needs_fewer_zones_and_each_stays_within_its_tolerance() {
    let spec = DomeSpec::default();
    let shell = dome::shell(&spec, Variant::Quads);
    let progress = cupola_core::progress::Progress::default();
    let count = |scale: f64| {
        let options = cupola_core::dome::SegmentOptions {
            scale,
            ..Default::default()
        };
        let seg = cupola_core::dome::segment_dome(&shell, &options, &progress).unwrap();
        assert!((seg.tolerance_mm - 0.2 * scale).abs() < 1e-9);
        for z in &seg.zones {
            assert!(z.delta_max_mm <= seg.tolerance_mm, "1:{scale}: {z:?}");
            // The table's Δ is eq. (3) at the zone's worst point.
            if z.radius_m.is_finite() && z.delta_max_mm > 1.0 {
                let alpha = z.alpha_max_deg.to_radians();
                let bound = cupola_core::dome::projection_error(z.radius_m, alpha) * 1e3;
                assert!(bound > 0.0 && z.delta_max_mm <= 1.5 * bound + 0.5, "{z:?}");
            }
        }
        seg.zones.len()
    };
    let (fine, standard, coarse) = (count(50.0), count(100.0), count(200.0));
    println!("zones at 1:50 {fine}, 1:100 {standard}, 1:200 {coarse}");
    assert!(
        fine > standard && standard > coarse,
        "{fine} {standard} {coarse}"
    );
}

#[test]
fn bad_meshes_give_errors_or_results_never_a_panic() {
    use cupola_core::dome::{SegmentOptions, segment_dome};
    let progress = cupola_core::progress::Progress::default();
    let options = SegmentOptions::default();
    // A flat floor is no dome.
    let (_, floor) = dome::drum_and_floor(&DomeSpec::default());
    let e = segment_dome(&floor, &options, &progress).unwrap_err();
    assert!(e.to_string().contains("too low"), "{e}");
    // NaN and bad indices are named.
    let mut shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let mut nan = shell.clone();
    nan.positions[10].x = f32::NAN;
    assert!(segment_dome(&nan, &options, &progress).is_err());
    let mut bad = shell.clone();
    bad.indices[5] = 10_000_000;
    assert!(segment_dome(&bad, &options, &progress).is_err());
    // Bad options are refused.
    let zero = SegmentOptions {
        scale: 0.0,
        ..Default::default()
    };
    assert!(segment_dome(&shell, &zero, &progress).is_err());
    // A hole (a window in the fresco), and degenerate triangles, still segment.
    let tris = shell.indices.len() / 3;
    shell.indices.drain(3 * (tris / 3)..3 * (tris / 3 + 40));
    let k = shell.indices[0];
    shell.indices.extend([k, k, k]);
    let seg = segment_dome(&shell, &options, &progress).unwrap();
    assert_eq!(seg.zone_of_face.len(), shell.triangle_count());
    assert!(seg.zones.iter().all(|z| z.delta_max_mm <= seg.tolerance_mm));
    // Cancelled before it starts: no result.
    let cancelled = cupola_core::progress::Progress::default();
    cancelled.cancel();
    assert_eq!(
        segment_dome(&shell, &options, &cancelled).unwrap_err(),
        cupola_core::dome::SegmentError::Cancelled
    );
}
