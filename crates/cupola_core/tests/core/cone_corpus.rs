//! Drums, cones and frustums nobody tuned Cupola on, clean, with 2 mm of scan noise, on an
//! irregular triangulation and with a hole: each unrolled whole, exactly, its sides against
//! their closed forms. The table it prints is the README's.

use super::analytic::revolution;
use super::dome_corpus::{Profile, holed, irregular, noisy};
use cupola_core::dome::SegmentOptions;
use cupola_core::dome::budget::budget;
use cupola_core::dome::cone::{develop_cone, reads_as_cone, straight_profile};
use cupola_core::generate::Rng;
use cupola_core::progress::Progress;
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
            let fit = reads_as_cone(&mesh, asked.side_m)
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
                fit.rms_m * 1e3,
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
            if variant == "clean" {
                // The rim is the mesh's polygon of `columns` chords; the cut its generator.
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
                // Unrolled, not projected: nothing to see but rounding.
                assert!(dev.worst_side_error() < 1e-4, "{name}: {l:?}");
                assert!(d.max_linear < 1e-4, "{name}: {d:?}");
                assert!((fit.rms_m) < 1e-5, "{name}: {fit:?}");
                let expected = if name.starts_with("drum") { 0.0 } else { 1.0 };
                assert_eq!(fit.apex_y().is_some() as i32 as f64, expected, "{name}");
            }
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
    assert!(reads_as_cone(&cap, 0.02).is_none());
    let barrel = revolution(|t| (5.0, 10.0 * t), 120, 40);
    let lying: cupola_core::geometry::Mesh = cupola_core::geometry::Mesh {
        positions: barrel
            .positions
            .iter()
            .map(|p| glam::Vec3::new(p.x, p.z, p.y))
            .collect(),
        ..barrel.clone()
    };
    assert!(reads_as_cone(&lying, 0.02).is_none());
    assert!((TAU * 5.0 - 31.4159).abs() < 1e-3);
}
