//! Domes nobody tuned Cupola on: spherical, oblate, prolate, pointed and onion-shaped, each
//! clean, with 2 mm of scan noise, on an irregular triangulation and with a hole, developed
//! at 1:100 within a budget. The table it prints is the README's.

use super::analytic::revolution;
use cupola_core::dome::SegmentOptions;
use cupola_core::dome::budget::{MAX_DISTORTION, WithinBudget, budget, develop_within};
use cupola_core::dome::development::DevelopOptions;
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use glam::Vec3;

/// A dome's profile: (distance from the axis, height) at t in [0, 1] from the rim up.
pub(super) type Profile = fn(f64) -> (f64, f64);

/// The shapes: name and profile.
fn shapes() -> Vec<(&'static str, Profile)> {
    vec![
        ("sphere R 10 m, open at 55°", |t| {
            let phi = 0.96 * t;
            (10.0 * phi.cos(), 10.0 * phi.sin())
        }),
        ("oblate spheroid 9 × 6 m", |t| {
            let phi = 1.2 * t;
            (9.0 * phi.cos(), 6.0 * phi.sin())
        }),
        ("prolate spheroid 5 × 8 m", |t| {
            let phi = 1.25 * t;
            (5.0 * phi.cos(), 8.0 * phi.sin())
        }),
        // Two arcs of radius 10 m whose centres stand 4 m either side of the axis, open
        // near the point.
        ("pointed dome, arcs of 10 m, 12 m span", |t| {
            let apex = (4.0f64 / 10.0).acos();
            let phi = 0.92 * apex * t;
            (10.0 * phi.cos() - 4.0, 10.0 * phi.sin())
        }),
        // A bulge over the drum, then a concave neck up to a lantern's eye: the Gaussian
        // curvature changes sign.
        ("onion dome 6 m, concave neck", |t| {
            let bulge = 1.0 + 0.3 * (std::f64::consts::PI * t).sin();
            (4.0 * bulge * (1.0 - t).powf(1.5) + 0.4, 9.0 * t)
        }),
    ]
}

/// `profile` on a grid of `columns` × `rows`, its vertices moved within their cells (up to
/// a quarter of a cell along and around, so every quad stays convex; rim and top rows kept) and each quad split along a
/// random diagonal: an irregular triangulation of the same surface.
pub(super) fn irregular(profile: Profile, columns: usize, rows: usize, rng: &mut Rng) -> Mesh {
    let mut jitter = vec![(0.0, 0.0); (columns + 1) * (rows + 1)];
    for i in 0..columns {
        for j in 1..rows {
            jitter[i * (rows + 1) + j] = (rng.unit() - 0.5, rng.unit() - 0.5);
        }
    }
    // The seam's last column is its first.
    for j in 0..=rows {
        jitter[columns * (rows + 1) + j] = jitter[j];
    }
    let mut m = Mesh::default();
    for i in 0..=columns {
        for j in 0..=rows {
            let (di, dj) = jitter[i * (rows + 1) + j];
            let theta = std::f64::consts::TAU * (i as f64 + 0.5 * di) / columns as f64;
            let (rho, y) = profile((j as f64 + 0.5 * dj) / rows as f64);
            m.positions.push(Vec3::new(
                (rho * theta.cos()) as f32,
                y as f32,
                (-rho * theta.sin()) as f32,
            ));
        }
    }
    let id = |i: usize, j: usize| (i * (rows + 1) + j) as u32;
    for i in 0..columns {
        for j in 0..rows {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if rng.unit() < 0.5 {
                m.indices.extend([a, d, c, a, c, b]);
            } else {
                m.indices.extend([a, d, b, d, c, b]);
            }
        }
    }
    m.compute_normals();
    m
}

/// `mesh` with every vertex moved along its normal by a normal deviate of `sigma_m`.
pub(super) fn noisy(mut mesh: Mesh, sigma_m: f64, rng: &mut Rng) -> Mesh {
    let (mut welded, map) = mesh.welded(1e-5);
    welded.compute_normals();
    // One displacement per welded vertex, along its normal there, so the seam stays closed.
    let shift: Vec<Vec3> = (0..welded.positions.len())
        .map(|v| welded.normals[v] * (rng.gaussian() * sigma_m) as f32)
        .collect();
    for (k, p) in mesh.positions.iter_mut().enumerate() {
        *p += shift[map[k] as usize];
    }
    mesh.compute_normals();
    mesh
}

/// `mesh` of a `columns` × `rows` grid without a patch of faces a tenth of it around and
/// up, half way up: a hole in the scan.
pub(super) fn holed(mut mesh: Mesh, columns: usize, rows: usize) -> Mesh {
    let (i0, j0) = (columns / 3, rows * 2 / 5);
    let hole = |f: usize| {
        let (i, j) = (f / 2 / rows, f / 2 % rows);
        (i0..i0 + columns / 10).contains(&i) && (j0..j0 + rows / 10).contains(&j)
    };
    mesh.indices = mesh
        .indices
        .chunks_exact(3)
        .enumerate()
        .filter(|(f, _)| !hole(*f))
        .flat_map(|(_, t)| t.to_vec())
        .collect();
    mesh
}

#[test]
fn every_dome_of_the_corpus_develops_within_five_millimetres_at_1_100() {
    let (columns, rows) = (240, 120);
    let budget_m = 5e-3;
    let mut rng = Rng::new(0xD0_3E);
    let mut table = Vec::new();
    for (name, profile) in shapes() {
        let clean = revolution(profile, columns, rows);
        let cases = [
            ("clean", clean.clone()),
            ("2 mm noise", noisy(clean.clone(), 2e-3, &mut rng)),
            ("irregular", irregular(profile, columns, rows, &mut rng)),
            ("a hole", holed(clean, columns, rows)),
        ];
        for (variant, mesh) in cases {
            let outcome = develop_within(
                &mesh,
                &SegmentOptions::default(),
                &DevelopOptions::default(),
                &budget(&SegmentOptions::default(), Some(budget_m), None).unwrap(),
                &Progress::default(),
                |_| {},
            );
            let WithinBudget {
                segmentation,
                development,
                rounds,
                ..
            } = match outcome {
                Ok(w) => w,
                Err(e) => panic!("{name}, {variant}: {e}"),
            };
            let d = development.distortion();
            let overlaps: usize = development
                .islands
                .iter()
                .map(|i| i.check.inverted + i.check.crossings)
                .sum();
            let row = format!(
                "| {name} | {variant} | {} | {} | {:.2} | {:.1} | {:.1} | {overlaps} |",
                segmentation.zones.len(),
                rounds.len(),
                development.worst_side_error() * 1e3,
                d.max_linear * 100.0,
                d.max_angle_deg
            );
            println!("{row}");
            table.push(row);
            assert!(development.worst_side_error() <= budget_m && overlaps == 0);
            assert!(d.max_linear <= MAX_DISTORTION, "{name}, {variant}: {d:?}");
        }
    }
    println!(
        "| dome | mesh | zones | rounds | worst side (mm) | largest edge distortion (%) | largest angle change (°) | overlaps |"
    );
    for row in table {
        println!("{row}");
    }
}

#[test]
fn the_demo_dome_s_table_every_variant_and_method_without_an_overlap() {
    use cupola_core::dome::development::{Method, develop};
    use cupola_core::generate::dome::{self, DomeSpec, Variant};
    println!(
        "| variant | method | La, Ld | all four sides | linear, max / RMS | largest angle change |"
    );
    for variant in [Variant::Quads, Variant::Noisy, Variant::Irregular] {
        let shell = dome::shell(&DomeSpec::default(), variant);
        let seg = super::analytic::segment(&shell);
        for method in [Method::Study, Method::TrueLength, Method::Balanced] {
            let options = DevelopOptions {
                method,
                ..Default::default()
            };
            let d = develop(&shell, &seg, &options, &Progress::default()).unwrap();
            let q = d.distortion();
            println!(
                "| {variant:?} | {method:?} | {:.1} mm | {:.1} mm | {:.1} % / {:.2} % | {:.1}° |",
                d.worst_boundary_error() * 1e3,
                d.worst_side_error() * 1e3,
                q.max_linear * 100.0,
                q.rms_linear * 100.0,
                q.max_angle_deg
            );
            assert!(
                d.islands.iter().all(|i| i.check.is_clean()),
                "{variant:?} {method:?}"
            );
        }
    }
}

/// The parameter of `profile` at height `y` (its heights rise with t), by bisection.
fn t_at(profile: Profile, y: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if profile(mid).1 < y {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The meridian's arc length of `profile` between heights `y0` and `y1`.
fn meridian(profile: Profile, y0: f64, y1: f64) -> f64 {
    super::analytic::arc_length(profile, t_at(profile, y0), t_at(profile, y1))
}

/// `mesh` developed by the default command's loop at 1:100 within 5 mm on every side.
fn within_five_millimetres(mesh: &Mesh, name: &str) -> WithinBudget {
    let options = SegmentOptions::default();
    develop_within(
        mesh,
        &options,
        &DevelopOptions::default(),
        &budget(&options, Some(5e-3), None).unwrap(),
        &Progress::default(),
        |_| {},
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn on_irregular_meshes_every_zone_s_sides_are_its_meridians_and_sections_to_a_millimetre() {
    // The development cuts each zone out along its meridians and tier levels, so its sides
    // are sections of the surface whatever the triangulation (structured grids: the test in
    // `development`).
    let (columns, rows) = (240, 120);
    let mut rng = Rng::new(0x51_DE);
    let mut worst: f64 = 0.0;
    for (name, profile) in shapes() {
        let mesh = irregular(profile, columns, rows, &mut rng);
        let outcome = within_five_millimetres(&mesh, name);
        let (seg, dev) = (&outcome.segmentation, &outcome.development);
        let mut zones = 0;
        for island in dev.islands.iter().filter(|i| i.zone.is_some()) {
            let zone = &seg.zones[island.zone.unwrap()];
            let [a0, a1] = zone
                .meridians
                .expect("a new segmentation keeps its meridians");
            // Rim and top rows are kept in `irregular`, tiers are cut at their levels: the
            // zone's heights are its island's.
            let (y0, y1) = island
                .mesh
                .positions
                .iter()
                .fold((f64::MAX, f64::MIN), |(lo, hi), q| {
                    (lo.min(q.y), hi.max(q.y))
                });
            let radius = |y: f64| profile(t_at(profile, y)).0;
            let l = island.lengths;
            for (side, measured, true_m) in [
                ("La", l.la, meridian(profile, y0, y1)),
                ("Lr", l.lr, meridian(profile, y0, y1)),
                ("Ld", l.ld, radius(y0) * (a1 - a0)),
                ("Lt", l.lt, radius(y1) * (a1 - a0)),
            ] {
                let off = (measured - true_m).abs();
                worst = worst.max(off);
                assert!(
                    off < 1e-3,
                    "{name}, {}: {side} {measured:.4} m, true {true_m:.4} m",
                    island.name
                );
            }
            zones += 1;
        }
        assert!(zones >= 4, "{name}: {zones} zones");
    }
    println!(
        "irregular meshes: every side within {:.2} mm of its closed form",
        worst * 1e3
    );
}

#[test]
fn the_budget_s_loop_takes_back_unchanged_zones_exactly_as_a_fresh_development_makes_them() {
    use cupola_core::dome::development::{Island, develop};
    // Each round develops only the zones of the cells it divided; the others are the last
    // round's islands. The loop's development must be the one its segmentation gives when
    // developed afresh: every figure and vertex the same (the keys aside, which name each
    // round's own cuts).
    let mut rng = Rng::new(0x7A_4E);
    let shape = |name: &str| {
        shapes()
            .into_iter()
            .find(|s| s.0.starts_with(name))
            .unwrap()
            .1
    };
    let cases = [
        (
            "irregular oblate",
            irregular(shape("oblate"), 240, 120, &mut rng),
        ),
        ("clean pointed", revolution(shape("pointed"), 240, 120)),
        (
            "noisy sphere",
            noisy(revolution(shape("sphere"), 240, 120), 2e-3, &mut rng),
        ),
    ];
    let but_keys = |i: &Island| {
        let mut i = i.clone();
        i.mesh.keys.clear();
        format!("{i:?}")
    };
    let mut taken = 0;
    for (name, mesh) in cases {
        let w = within_five_millimetres(&mesh, name);
        assert!(w.rounds.len() > 1, "{name}: one round only");
        taken += w.rounds.iter().map(|r| r.taken).sum::<usize>();
        let fresh = develop(
            &mesh,
            &w.segmentation,
            &DevelopOptions::default(),
            &Progress::default(),
        )
        .unwrap();
        assert_eq!(fresh.islands.len(), w.development.islands.len(), "{name}");
        for (a, b) in fresh.islands.iter().zip(&w.development.islands) {
            assert_eq!(but_keys(a), but_keys(b), "{name}: {}", a.name);
        }
        println!(
            "{name}: rounds {:?}",
            w.rounds
                .iter()
                .map(|r| (r.zones, r.taken))
                .collect::<Vec<_>>()
        );
    }
    assert!(taken > 0, "no zone was taken back: the test shows nothing");
}
