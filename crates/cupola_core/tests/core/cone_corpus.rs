//! Drums, cones and frustums nobody tuned Cupola on, clean, with 2 mm of scan noise, on an
//! irregular triangulation and with a hole: each unrolled whole, exactly, its sides against
//! their closed forms. The table it prints is the README's.

use super::analytic::revolution;
use super::dome_corpus::{Profile, holed, irregular, noisy};
use cupola_core::dome::SegmentOptions;
use cupola_core::dome::budget::budget;
use cupola_core::dome::cone::{
    Developable, develop_cone, plan_curve, reads_as_developable, straight_profile,
};
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use glam::Vec3;
use std::f64::consts::{PI, TAU};

/// The shapes: name, profile, the generator's length from the rim up and the rim's radius.
fn shapes() -> Vec<(&'static str, Profile, f64, f64)> {
    vec![
        ("drum R 6 m, 4 m high", |t| (6.0, 4.0 * t), 4.0, 6.0),
        // To nine tenths of its height: a lantern's ring at the top.
        (
            "cone R 6 m, 8 m high, open at 0.9",
            |t| (6.0 * (1.0 - 0.9 * t), 7.2 * t),
            9.0,
            6.0,
        ),
        // A spire closed at its apex: the grid's top row meets in one point.
        (
            "spire R 3 m, 12 m high, to its apex",
            |t| (3.0 * (1.0 - t), 12.0 * t),
            153f64.sqrt(),
            3.0,
        ),
        (
            "shallow frustum R 6 → 3 m, 2 m high",
            |t| (6.0 - 3.0 * t, 2.0 * t),
            13f64.sqrt(),
            6.0,
        ),
    ]
}

#[test]
fn every_drum_cone_and_frustum_unrolls_whole_within_its_budget_and_exactly_when_clean() {
    let (columns, rows) = (240, 120);
    let segment = SegmentOptions::default();
    let asked = budget(&segment, Some(5e-3), None).unwrap();
    let mut rng = Rng::new(0xC0_4E);
    let mut table = Vec::new();
    for (name, profile, generator_m, rim_r) in shapes() {
        let clean = revolution(profile, columns, rows);
        let cases = [
            ("clean", clean.clone()),
            ("2 mm noise", noisy(clean.clone(), 2e-3, &mut rng)),
            ("irregular", irregular(profile, columns, rows, &mut rng)),
            ("a hole", holed(clean, columns, rows)),
        ];
        for (variant, mesh) in cases {
            let fit = reads_as_developable(&mesh, asked.side_m)
                .unwrap_or_else(|| panic!("{name}, {variant}: {:?}", straight_profile(&mesh)));
            let c = develop_cone(&mesh, &segment, &asked, &Progress::default())
                .unwrap_or_else(|e| panic!("{name}, {variant}: {e}"));
            let dev = &c.development;
            let island = &dev.islands[0];
            let l = island.lengths;
            let d = dev.distortion();
            let row = format!(
                "| {name} | {variant} | {} | {:.1} | {:.3} | {:.3} | {:.4} | {:.4} | {} |",
                fit.describe(),
                fit.rms_m() * 1e3,
                l.la,
                l.ld,
                dev.worst_side_error() * 1e3,
                d.max_linear * 100.0,
                island.check.inverted + island.check.crossings,
            );
            println!("{row}");
            table.push(row);
            assert_eq!(dev.islands.len(), 1);
            assert!(
                island.check.is_clean(),
                "{name}, {variant}: {:?}",
                island.check
            );
            assert!(
                dev.worst_side_error() <= asked.side_m,
                "{name}, {variant}: {l:?}"
            );
            assert!(d.max_linear <= asked.distortion, "{name}, {variant}: {d:?}");
            if variant == "clean" || variant == "irregular" {
                // The rim is the mesh's polygon of `columns` chords (an irregular mesh's rim
                // is the clean one's); the cut, both its edges, the generator, whatever the
                // triangulation.
                let polygon = 2.0 * columns as f64 * rim_r * (PI / columns as f64).sin();
                assert!(
                    (l.ld - polygon).abs() < 1e-3,
                    "{name}: Ld {} vs {polygon}",
                    l.ld
                );
                assert!(
                    (l.la - generator_m).abs() < 1e-3,
                    "{name}: La {} vs {generator_m}",
                    l.la
                );
                assert!((l.lr - generator_m).abs() < 1e-3, "{name}: Lr {}", l.lr);
            }
            if variant == "clean" {
                // Unrolled, not projected: nothing to see but rounding.
                assert!(dev.worst_side_error() < 1e-4, "{name}: {l:?}");
                assert!(d.max_linear < 1e-4, "{name}: {d:?}");
                let Developable::Revolution(profile) = &fit else {
                    panic!("{name}: {fit:?}")
                };
                assert!(profile.rms_m < 1e-5, "{name}: {fit:?}");
                assert_eq!(
                    profile.apex_y().is_none(),
                    name.starts_with("drum"),
                    "{name}"
                );
            }
        }
    }
    // A drum 40 m across whose axis stands 29 m from the origin, where single-precision
    // positions round by micrometres: the cut still runs through a column of the grid, and
    // along the generator on an irregular mesh.
    for (variant, mut mesh) in [
        ("clean", revolution(|t| (20.0, 4.0 * t), 480, 40)),
        (
            "irregular",
            irregular(|t| (20.0, 4.0 * t), 480, 40, &mut Rng::new(0xD2_0E)),
        ),
    ] {
        for p in &mut mesh.positions {
            *p += Vec3::new(25.0, 0.0, -15.0);
        }
        let c = develop_cone(&mesh, &segment, &asked, &Progress::default())
            .unwrap_or_else(|e| panic!("the wide drum, {variant}: {e}"));
        let island = &c.development.islands[0];
        let l = island.lengths;
        assert!(island.check.is_clean(), "{variant}: {:?}", island.check);
        assert!(
            (l.la - 4.0).abs() < 1e-3 && (l.lr - 4.0).abs() < 1e-3,
            "{variant}: {l:?}"
        );
        if variant == "clean" {
            assert!(c.development.worst_side_error() < 1e-4, "{l:?}");
        }
    }
    // An oval drum of Pisa's proportions, 18 × 13.5 m, 5 m high: no surface of revolution,
    // but developable all the same.
    let (a, b, height) = (9.0, 6.75, 5.0);
    let clean = oval_drum(a, b, height, columns, rows / 2);
    let rim = polygon(a, b, columns);
    for (variant, mesh) in [
        ("clean", clean.clone()),
        ("2 mm noise", noisy(clean.clone(), 2e-3, &mut rng)),
        ("a hole", holed(clean, columns, rows / 2)),
    ] {
        let name = "oval drum 18 × 13.5 m, 5 m high";
        let fit = reads_as_developable(&mesh, asked.side_m)
            .unwrap_or_else(|| panic!("{variant}: {:?}", plan_curve(&mesh)));
        assert!(matches!(fit, Developable::Drum(_)), "{variant}: {fit:?}");
        let c = develop_cone(&mesh, &segment, &asked, &Progress::default())
            .unwrap_or_else(|e| panic!("{name}, {variant}: {e}"));
        let dev = &c.development;
        let island = &dev.islands[0];
        let (l, d) = (island.lengths, dev.distortion());
        let row = format!(
            "| {name} | {variant} | {} | {:.1} | {:.3} | {:.3} | {:.4} | {:.4} | {} |",
            fit.describe(),
            fit.rms_m() * 1e3,
            l.la,
            l.ld,
            dev.worst_side_error() * 1e3,
            d.max_linear * 100.0,
            island.check.inverted + island.check.crossings,
        );
        println!("{row}");
        table.push(row);
        assert!(island.check.is_clean(), "{variant}: {:?}", island.check);
        assert!(dev.worst_side_error() <= asked.side_m, "{variant}: {l:?}");
        assert!(d.max_linear <= asked.distortion, "{variant}: {d:?}");
        if variant == "clean" {
            assert!((l.ld - rim).abs() < 1e-3, "Ld {} vs {rim}", l.ld);
            assert!((l.la - height).abs() < 1e-3, "La {}", l.la);
            assert!(dev.worst_side_error() < 1e-4, "{l:?}");
            assert!(d.max_linear < 1e-4, "{d:?}");
        }
    }
    println!(
        "| surface | mesh | read as | RMS off (mm) | La (m) | Ld (m) | worst side (mm) | stretch (%) | overlaps |"
    );
    for row in table {
        println!("{row}");
    }
    // Domes and vaults are no cones: a sphere's cap, a barrel (its axis level).
    let cap = revolution(
        |t| (10.0 * (0.96 * t).cos(), 10.0 * (0.96 * t).sin()),
        240,
        120,
    );
    assert!(reads_as_developable(&cap, 0.02).is_none());
    let barrel = revolution(|t| (5.0, 10.0 * t), 120, 40);
    let lying: cupola_core::geometry::Mesh = cupola_core::geometry::Mesh {
        positions: barrel
            .positions
            .iter()
            .map(|p| glam::Vec3::new(p.x, p.z, p.y))
            .collect(),
        ..barrel.clone()
    };
    assert!(reads_as_developable(&lying, 0.02).is_none());
    assert!((TAU * 5.0 - 31.4159).abs() < 1e-3);
}

/// An elliptic drum of semi-axes `a` (x) and `b` (z), `height` high, on a grid of
/// `columns` × `rows` laid out as [`revolution`]'s (columns of `rows + 1` vertices), its
/// columns at equal steps of the ellipse's parameter.
fn oval_drum(a: f64, b: f64, height: f64, columns: usize, rows: usize) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=columns {
        let t = TAU * i as f64 / columns as f64;
        for j in 0..=rows {
            m.positions.push(Vec3::new(
                (a * t.cos()) as f32,
                (height * j as f64 / rows as f64) as f32,
                (-b * t.sin()) as f32,
            ));
        }
    }
    let id = |i: usize, j: usize| (i * (rows + 1) + j) as u32;
    for i in 0..columns {
        for j in 0..rows {
            let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            m.indices.extend([p, s, r, p, r, q]);
        }
    }
    m.compute_normals();
    m
}

/// The perimeter of the polygon of `columns` chords of the ellipse at equal steps of its
/// parameter: the rim of [`oval_drum`] as its mesh has it.
fn polygon(a: f64, b: f64, columns: usize) -> f64 {
    let at = |i: usize| {
        let t = TAU * i as f64 / columns as f64;
        glam::DVec2::new(a * t.cos(), b * t.sin())
    };
    (0..columns).map(|i| at(i).distance(at(i + 1))).sum()
}
