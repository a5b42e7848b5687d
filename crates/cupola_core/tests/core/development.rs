//! AMOP developments: of surfaces with known geometry, of the demo dome, and what
//! `cupola develop` writes.

use super::analytic::{revolution, segment, spheroid};
use super::temp_dir;
use cupola_core::dome::development::CapProjection;
use cupola_core::dome::development::Method;
use cupola_core::dome::development::Print;
use cupola_core::dome::development::{
    CapOptions, DevelopError, DevelopOptions, Development, develop,
};
use cupola_core::dome::development::{DevelopmentFile, Outputs, Paper, write_development};
use cupola_core::generate::dome::{self, DomeSpec, Variant};
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use glam::DVec2;

fn developed(mesh: &Mesh, method: Method) -> Development {
    let seg = segment(mesh);
    let options = DevelopOptions {
        method,
        ..Default::default()
    };
    develop(mesh, &seg, &options, &Progress::default()).unwrap()
}

/// The table of a development, for a person reading the test's output.
fn print(name: &str, d: &Development) {
    println!(
        "{name}: {} islands, worst |ΔL| {:.2} mm, {:?}",
        d.islands.len(),
        d.worst_boundary_error() * 1e3,
        d.distortion()
    );
    for i in &d.islands {
        let l = i.lengths;
        println!(
            "  {:7} bands {:3} La {:7.3} Las {:7.3} Δ {:+6.2} mm  Ld {:6.3} Lds {:6.3} Δ {:+6.2} mm  {:?}",
            i.name,
            i.stitching.bands,
            l.la,
            l.las,
            (l.la - l.las) * 1e3,
            l.ld,
            l.lds,
            (l.ld - l.lds) * 1e3,
            i.check
        );
    }
}

#[test]
fn a_cylindrical_band_develops_with_no_length_error() {
    let (radius, height) = (5.0, 8.0);
    let cylinder = revolution(|t| (radius, height * t), 360, 80);
    let d = developed(&cylinder, Method::TrueLength);
    print("cylinder, true length", &d);
    assert!(d.islands.len() > 4);
    for i in &d.islands {
        let l = i.lengths;
        assert!((l.la - height).abs() < 1e-6, "{}: {l:?}", i.name);
        assert!((l.la - l.las).abs() < 1e-4, "{}: {l:?}", i.name);
        assert!((l.ld - l.lds).abs() < 1e-4, "{}: {l:?}", i.name);
        assert!(
            i.distortion.max_linear < 1e-4 && i.check.is_clean(),
            "{}",
            i.name
        );
    }
    // The study's orthographic projection shortens each bottom arc to its projection on the
    // tangent plane at its middle: 2R·sin(Ld / 2R). Its sides, the cylinder's straight
    // generators, stay exact.
    let study = developed(&cylinder, Method::Study);
    for i in &study.islands {
        let l = i.lengths;
        let chord = 2.0 * radius * (l.ld / (2.0 * radius)).sin();
        assert!((l.lds - chord).abs() < 2e-4, "{}: {l:?} {chord}", i.name);
        assert!((l.la - l.las).abs() < 1e-4, "{}: {l:?}", i.name);
    }
}

/// A dome of revolution whose true side lengths are known: its profile by a parameter `t`
/// (distance from the axis, height), and the meridian's arc length between two of them.
struct KnownDome {
    name: &'static str,
    mesh: Mesh,
    /// (ρ, y) at t.
    profile: Box<dyn Fn(f64) -> (f64, f64)>,
    /// The parameter at height y.
    t_at: Box<dyn Fn(f64) -> f64>,
}

impl KnownDome {
    /// Meridian arc length between heights `y0` and `y1` (Simpson's rule, fine enough to be
    /// exact at a micrometre).
    fn meridian(&self, y0: f64, y1: f64) -> f64 {
        super::analytic::arc_length(&self.profile, (self.t_at)(y0), (self.t_at)(y1))
    }

    /// The parallel's radius at height `y`.
    fn radius_at(&self, y: f64) -> f64 {
        (self.profile)((self.t_at)(y)).0
    }
}

/// Domes of revolution on structured grids, intrados and extrados wound, spherical,
/// oblate and prolate, from the equator or from a higher rim, with an open summit.
fn known_domes() -> Vec<KnownDome> {
    use std::f64::consts::FRAC_PI_2;
    let mut out = Vec::new();
    // (name, horizontal semi-axis, vertical semi-axis, rim latitude, top latitude, grid).
    type Shape = (&'static str, f64, f64, f64, f64, (usize, usize));
    let shapes: [Shape; 4] = [
        (
            "sphere R 10 m, equator to 55°",
            10.0,
            10.0,
            0.0,
            0.96,
            (400, 200),
        ),
        (
            "sphere R 16 m, 20° to 70°",
            16.0,
            16.0,
            0.35,
            1.22,
            (360, 160),
        ),
        ("oblate spheroid 9 × 6 m", 9.0, 6.0, 0.0, 1.2, (480, 160)),
        ("prolate spheroid 5 × 8 m", 5.0, 8.0, 0.0, 1.25, (300, 240)),
    ];
    for (name, a, c, lo, hi, (columns, rows)) in shapes {
        // Parametric latitude t: (a cos t, c sin t).
        let profile = move |t: f64| (a * t.cos(), c * t.sin());
        let t_at = move |y: f64| (y / c).clamp(-1.0, 1.0).asin();
        let mesh = revolution(|u| profile(lo + (hi - lo) * u), columns, rows);
        assert!(hi < FRAC_PI_2);
        out.push(KnownDome {
            name,
            mesh,
            profile: Box::new(profile),
            t_at: Box::new(t_at),
        });
    }
    // The first again, wound the other way (its normals away from the axis, as some scans
    // come): the development is then seen from the other side, its sides the same.
    let mut flipped = revolution(
        |u| (10.0 * (0.96 * u).cos(), 10.0 * (0.96 * u).sin()),
        400,
        200,
    );
    for t in flipped.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    flipped.compute_normals();
    out.push(KnownDome {
        name: "sphere R 10 m, wound outwards",
        mesh: flipped,
        profile: Box::new(|t: f64| (10.0 * t.cos(), 10.0 * t.sin())),
        t_at: Box::new(|y: f64| (y / 10.0).clamp(-1.0, 1.0).asin()),
    });
    out
}

/// Azimuth of `p` about Y, as [`revolution`] turns (x = ρ cos θ, z = −ρ sin θ), unwrapped
/// next to `near`.
fn azimuth(p: glam::DVec3, near: f64) -> f64 {
    let a = (-p.z).atan2(p.x);
    near + (a - near + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
        - std::f64::consts::PI
}

#[test]
fn every_zone_s_four_sides_are_its_meridians_and_sections_to_a_millimetre() {
    let mut worst: f64 = 0.0;
    for dome in known_domes() {
        let d = developed(&dome.mesh, Method::TrueLength);
        let mut zones = 0;
        for i in d.islands.iter().filter(|i| i.zone.is_some()) {
            let p = &i.mesh.positions;
            let near = azimuth(p[i.sides.bottom[0] as usize], 0.0);
            let (mut a0, mut a1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for q in p {
                let a = azimuth(*q, near);
                (a0, a1, y0, y1) = (a0.min(a), a1.max(a), y0.min(q.y), y1.max(q.y));
            }
            // The zone spans [a0, a1] around and [y0, y1] up: its meridians, and its
            // sections at the bottom and the top, have their lengths in closed form.
            let meridian = dome.meridian(y0, y1);
            let (bottom, top) = (
                dome.radius_at(y0) * (a1 - a0),
                dome.radius_at(y1) * (a1 - a0),
            );
            let l = i.lengths;
            for (side, measured, truth) in [
                ("La", l.la, meridian),
                ("Lr", l.lr, meridian),
                ("Ld", l.ld, bottom),
                ("Lt", l.lt, top),
            ] {
                let off = (measured - truth).abs();
                worst = worst.max(off);
                assert!(
                    off < 1e-3,
                    "{}, {}: {side} {measured:.4} m, true {truth:.4} m",
                    dome.name,
                    i.name
                );
            }
            // Bottom left to right, seen from inside: it ends where the right side starts.
            assert_eq!(i.sides.bottom.last(), i.sides.right.first(), "{}", i.name);
            assert_eq!(i.sides.top.last(), i.sides.left.first(), "{}", i.name);
            zones += 1;
        }
        assert!(zones >= 4, "{}: {zones} zones", dome.name);
        let dist = d.distortion();
        println!(
            "{}: {zones} zones, sides true within {:.3} mm; developed by default: La/Ld {:.2} mm, all four sides {:.2} mm, distortion {:.1} %, angle {:.1}°",
            dome.name,
            worst * 1e3,
            d.worst_boundary_error() * 1e3,
            d.worst_side_error() * 1e3,
            dist.max_linear * 100.0,
            dist.max_angle_deg
        );
    }
}

#[test]
fn a_hole_in_the_scan_across_a_zone_s_side_leaves_its_corners_where_they_are() {
    let (columns, rows) = (400, 200);
    let mut dome = revolution(
        |u| (10.0 * (0.96 * u).cos(), 10.0 * (0.96 * u).sin()),
        columns,
        rows,
    );
    // Holes 6 columns wide and 30 rows high half way up, one every 37 columns: narrower
    // than a fuse (about 14 columns), so each leaves its zones whole, and some lie across the
    // boundary between two fuses.
    let in_hole = |i: usize, j: usize| i % 37 < 6 && (80..110).contains(&j);
    let faces: Vec<u32> = dome
        .indices
        .chunks_exact(3)
        .enumerate()
        .filter(|(f, _)| !in_hole(f / 2 / rows, f / 2 % rows))
        .flat_map(|(_, t)| t.to_vec())
        .collect();
    dome.indices = faces;
    let d = developed(&dome, Method::TrueLength);
    let mut holed = 0;
    for i in d.islands.iter().filter(|i| i.zone.is_some()) {
        let p = &i.mesh.positions;
        let (y0, y1) = p.iter().fold((f64::MAX, f64::MIN), |(lo, hi), q| {
            (lo.min(q.y), hi.max(q.y))
        });
        let y = |v: &u32| p[*v as usize].y;
        let s = &i.sides;
        // The bottom and the top are sections; the meridians run from one to the other.
        assert!(
            s.bottom.iter().all(|v| (y(v) - y0).abs() < 1e-6),
            "{}",
            i.name
        );
        assert!(
            s.top.iter().all(|v| (y(v) - y1).abs() < 1e-6),
            "{}: {y0}–{y1}, top {:?}, right {:?}, left {:?}",
            i.name,
            s.top.iter().map(y).collect::<Vec<_>>(),
            s.right.iter().map(y).collect::<Vec<_>>(),
            s.left.iter().map(y).collect::<Vec<_>>()
        );
        for side in [&s.left, &s.right] {
            let ends = [side.first().unwrap(), side.last().unwrap()].map(y);
            assert!(
                ends.contains(&y0) && ends.contains(&y1),
                "{}: {ends:?} of {y0}–{y1}",
                i.name
            );
        }
        // A side the hole cuts into runs round its rim.
        holed += (s.left.len().max(s.right.len()) > rows + 1) as usize;
    }
    assert!(holed >= 1, "no zone met the hole");
}

#[test]
fn zones_that_miss_the_budget_are_divided_until_every_one_meets_it() {
    use cupola_core::dome::SegmentOptions;
    use cupola_core::dome::budget::{BudgetError, budget, develop_within, misses};
    let dome = spheroid(9.0, 6.0, 0.93, 480, 160);
    let options = SegmentOptions::default();
    let (none, plain) = (Progress::default(), DevelopOptions::default());
    // Sides only: the edges' stretch is another test's.
    let sides = |m: Option<f64>| budget(&options, m, Some(1.0)).unwrap();
    let first = develop_within(&dome, &options, &plain, &sides(None), &none, |_| {}).unwrap();
    let worst = first.development.worst_side_error();
    // Half the error the prediction's zones reach (on their top sides): the loop divides the
    // cells of the zones that miss it, and measures again, until none does.
    let budget = 0.5 * worst;
    let mut heard = 0;
    let tight = develop_within(&dome, &options, &plain, &sides(Some(budget)), &none, |_| {
        heard += 1
    })
    .unwrap();
    println!(
        "oblate spheroid 9 × 6 m: {} zones at {:.2} mm; within {:.2} mm: {} zones in {} rounds, worst {:.2} mm",
        first.segmentation.zones.len(),
        worst * 1e3,
        budget * 1e3,
        tight.segmentation.zones.len(),
        tight.rounds.len(),
        tight.development.worst_side_error() * 1e3
    );
    assert!(tight.rounds.len() >= 2 && heard == tight.rounds.len());
    assert!(!tight.rounds[0].misses.is_empty());
    assert!(tight.segmentation.zones.len() > first.segmentation.zones.len());
    assert!(tight.development.worst_side_error() <= budget);
    assert!(misses(&tight.development, &sides(Some(budget))).is_empty());
    let print = Print {
        scale: 100.0,
        dpi: 50.0,
    };
    let report = cupola_core::dome::development::report_markdown(&tight.development, &print);
    assert!(
        report.contains(&format!("Budget: **{:.1} mm**", budget * 1e3)),
        "{report}"
    );
    // A budget no number of fuses can meet ends with the zones that miss it, by name.
    let few = SegmentOptions {
        max_fuses: 24,
        ..Default::default()
    };
    let err = develop_within(&dome, &few, &plain, &sides(Some(1e-6)), &none, |_| {}).unwrap_err();
    let BudgetError::Unmet { misses, .. } = &err else {
        panic!("{err}")
    };
    assert!(!misses.is_empty());
    let said = err.to_string();
    let named = misses
        .iter()
        .filter(|m| said.contains(&format!("{}: a side off by", m.zone)))
        .count();
    assert!(
        named == misses.len().min(8) && said.contains("the most fuses allowed, 24"),
        "{said}"
    );
}

#[test]
fn a_spherical_zone_loses_what_equation_3_predicts() {
    // A hemisphere of 10 m with an eye; the zones of its lowest tier stand on the equator,
    // so each bottom side is an arc of a great circle of angle 2β, projected by the study's
    // method onto the plane tangent at its middle: the loss is 2R(β − sin β) exactly, and
    // eq. (3) at the arc's end, R·sin β·(1 − cos β), bounds each half of it.
    let radius = 10.0;
    let sphere = spheroid(radius, radius, 0.95, 720, 160);
    let seg = segment(&sphere);
    let options = DevelopOptions {
        method: Method::Study,
        ..Default::default()
    };
    let d = develop(&sphere, &seg, &options, &Progress::default()).unwrap();
    print("sphere, the study's method", &d);
    let lowest = d.islands.iter().filter(|i| {
        i.sides
            .bottom
            .iter()
            .all(|&v| i.mesh.positions[v as usize].y.abs() < 1e-6)
    });
    let mut checked = 0;
    for i in lowest {
        let l = i.lengths;
        let beta = l.ld / (2.0 * radius);
        let loss = 2.0 * radius * (beta - beta.sin());
        let measured = l.ld - l.lds;
        assert!(
            (measured - loss).abs() <= 0.03 * loss + 2e-5,
            "{}: {measured} vs {loss}",
            i.name
        );
        let eq3 = cupola_core::dome::projection_error(radius, beta);
        assert!(
            measured / 2.0 <= eq3,
            "{}: {measured} vs eq. 3 {eq3}",
            i.name
        );
        // And the segmentation's own prediction for the zone bounds it too.
        let zone = &seg.zones[i.zone.unwrap()];
        assert!(
            measured / 2.0 <= zone.delta_max_mm * 1e-3,
            "{}: {zone:?}",
            i.name
        );
        checked += 1;
    }
    assert!(checked >= 4, "{checked} zones on the equator");
}

#[test]
fn the_demo_dome_develops_within_two_millimetres_at_1_100() {
    let spec = DomeSpec::default();
    for (variant, target_mm) in [(Variant::Quads, 2.0), (Variant::Noisy, 5.0)] {
        let shell = dome::shell(&spec, variant);
        let d = developed(&shell, Method::TrueLength);
        print(&format!("{variant:?}"), &d);
        assert!(
            d.worst_boundary_error() * 1e3 <= target_mm,
            "{variant:?}: {:.2} mm",
            d.worst_boundary_error() * 1e3
        );
        // The sides the study's table leaves out keep their lengths too.
        if variant == Variant::Quads {
            assert!(d.worst_side_error() <= 0.002, "{}", d.worst_side_error());
            // Sewn from the middle, the same zones shear a third as much.
            let balanced = developed(&shell, Method::Balanced);
            let (sewn, mid) = (d.distortion(), balanced.distortion());
            println!(
                "shear: {:.1}° sewn from the impost, {:.1}° from the middle",
                sewn.max_angle_deg, mid.max_angle_deg
            );
            assert!(
                mid.max_angle_deg < 0.5 * sewn.max_angle_deg,
                "{sewn:?} {mid:?}"
            );
            assert!(
                balanced.worst_side_error() <= 0.005,
                "{}",
                balanced.worst_side_error()
            );
        }
        // Every zone is there, once.
        assert_eq!(d.islands.len(), segment(&shell).zones.len());
        let area: f64 = d.islands.iter().map(|i| i.area_m2).sum();
        let total: f64 = (0..shell.triangle_count())
            .map(|t| {
                let [a, b, c] = shell.triangle(t);
                0.5 * (b - a).cross(c - a).length() as f64
            })
            .sum();
        assert!((area - total).abs() < 1e-6 * total, "{area} {total}");
    }
}

#[test]
fn stitched_islands_never_overlap_and_their_shared_vertices_are_one() {
    let spec = DomeSpec::default();
    for variant in [Variant::Quads, Variant::Irregular, Variant::Noisy] {
        let shell = dome::shell(&spec, variant);
        for method in [Method::Study, Method::TrueLength, Method::Balanced] {
            let d = developed(&shell, method);
            for i in &d.islands {
                assert!(
                    i.check.is_clean(),
                    "{variant:?} {method:?} {}: {:?}",
                    i.name,
                    i.check
                );
                assert_eq!(i.stitching.unlinked, 0, "{}", i.name);
                // Merged: no two vertices of an island at one point of the dome, and the bands
                // below and above a contour use the same vertices on it.
                let mut keys = i.mesh.keys.clone();
                keys.sort_unstable();
                keys.dedup();
                assert_eq!(keys.len(), i.mesh.keys.len(), "{}", i.name);
                let mut points: Vec<[u64; 3]> = i
                    .mesh
                    .positions
                    .iter()
                    .map(|p| p.to_array().map(f64::to_bits))
                    .collect();
                points.sort_unstable();
                points.dedup();
                assert_eq!(points.len(), i.mesh.positions.len(), "{}", i.name);
                let bands: Vec<Vec<u32>> = (0..=*i.mesh.band.iter().max().unwrap())
                    .map(|b| {
                        let mut v: Vec<u32> = i
                            .mesh
                            .triangles
                            .iter()
                            .zip(&i.mesh.band)
                            .filter(|(_, band)| **band == b)
                            .flat_map(|(t, _)| *t)
                            .collect();
                        v.sort_unstable();
                        v.dedup();
                        v
                    })
                    .filter(|v| !v.is_empty())
                    .collect();
                for pair in bands.windows(2) {
                    assert!(
                        pair[1].iter().any(|v| pair[0].binary_search(v).is_ok()),
                        "{}: two bands without a shared contour",
                        i.name
                    );
                }
            }
        }
    }
}

#[test]
fn the_report_agrees_with_the_files_it_describes() {
    let shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let d = developed(&shell, Method::TrueLength);
    let image = image::open(super::root().join("assets/pisa/fresco.png"))
        .unwrap()
        .to_rgb8();
    let dir = temp_dir("develop-files");
    let print = Print {
        scale: 100.0,
        dpi: 100.0,
    };
    let outputs = Outputs {
        zone_sheets: true,
        collage: true,
        paper: Paper::A3,
        source: "the demo dome".into(),
    };
    let mut reported = 0;
    let written = write_development(
        &d,
        &shell,
        &image,
        &print,
        outputs,
        dir.path(),
        |_, k, n, _| {
            assert!(k <= n);
            reported += 1;
        },
    )
    .unwrap();
    assert_eq!(reported, written.len());
    assert_eq!(written.len(), 7 + d.islands.len());
    for name in [
        "development.csv",
        "development.md",
        "development.ron",
        "developed.glb",
        "development.pdf",
        "development.dxf",
        "collage.png",
    ] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
    // Lengths measured again from the model (positions, TEXCOORD_1) and the sides named in
    // the development file, against the CSV.
    let file: DevelopmentFile =
        ron::from_str(&std::fs::read_to_string(dir.path().join("development.ron")).unwrap())
            .unwrap();
    let model = cupola_core::io::gltf::read_meshes(&dir.path().join("developed.glb")).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("development.csv")).unwrap();
    let mut rows = csv::Reader::from_reader(csv.as_bytes());
    let header = rows.headers().unwrap().clone();
    assert_eq!(
        &header.iter().take(7).collect::<Vec<_>>(),
        &["zone", "La", "Las", "La-Las", "Ld", "Lds", "Ld-Lds"]
    );
    let mut checked = 0;
    for record in rows.records() {
        let record = record.unwrap();
        let zone = &record[0];
        let island = file.islands.iter().find(|i| i.name == zone).unwrap();
        let node = model.iter().find(|m| m.name == zone).unwrap();
        let length = |chain: &[u32]| {
            chain.windows(2).fold((0.0, 0.0), |(a, b), w| {
                let (p, q) = (w[0] as usize, w[1] as usize);
                let m = &node.mesh;
                (
                    a + m.positions[p]
                        .as_dvec3()
                        .distance(m.positions[q].as_dvec3()),
                    b + m.uv1[p].as_dvec2().distance(m.uv1[q].as_dvec2()) * island.metres_per_uv,
                )
            })
        };
        let (la, las) = length(&island.left);
        let (ld, lds) = length(&island.bottom);
        let value = |k: usize| record[k].parse::<f64>().unwrap();
        // f32 in the model: within a tenth of a millimetre.
        for (mine, theirs) in [
            (la, value(1)),
            (las, value(2)),
            (ld, value(4)),
            (lds, value(5)),
        ] {
            assert!((mine - theirs).abs() < 1e-4, "{zone}: {mine} vs {theirs}");
        }
        assert!((value(1) - value(2) - value(3)).abs() < 2e-4);
        checked += 1;
    }
    assert_eq!(checked, d.islands.len());
    let markdown = std::fs::read_to_string(dir.path().join("development.md")).unwrap();
    assert!(markdown.contains("| S1-A1 |") && markdown.contains("no island overlaps itself"));
}

#[test]
fn a_development_is_written_whole_or_not_at_all() {
    let shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let d = developed(&shell, Method::TrueLength);
    let image = image::open(super::root().join("assets/pisa/fresco.png"))
        .unwrap()
        .to_rgb8();
    let dir = temp_dir("develop-whole");
    let outputs = Outputs {
        zone_sheets: true,
        collage: true,
        paper: Paper::A4,
        source: "the demo dome".into(),
    };
    let write = |d: &Development, print: Print| {
        write_development(
            d,
            &shell,
            &image,
            &print,
            outputs.clone(),
            dir.path(),
            |_, _, _, _| {},
        )
    };
    let fine = Print {
        scale: 100.0,
        dpi: 50.0,
    };
    let listing = || {
        let mut names: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let first = write(&d, fine).unwrap();
    let notes = dir.path().join("notes.txt");
    std::fs::write(&notes, "the user's own file").unwrap();
    let before = listing();
    let report = std::fs::read(dir.path().join("development.md")).unwrap();
    // At 1:1 and 20 000 dpi the first sheet is far too large: the report, the development
    // file and the model were made before it, yet none of them replaces the first run's.
    let failed = write(
        &d,
        Print {
            scale: 1.0,
            dpi: 20_000.0,
        },
    )
    .unwrap_err();
    assert!(failed.contains("too large"), "{failed}");
    assert_eq!(listing(), before, "a failed run changed the folder");
    assert_eq!(
        std::fs::read(dir.path().join("development.md")).unwrap(),
        report
    );
    // A development of fewer zones replaces the whole set: the sheets of the zones it no
    // longer has go, the user's own file stays.
    let mut fewer = d.clone();
    let gone: Vec<String> = fewer
        .islands
        .split_off(2)
        .into_iter()
        .map(|i| i.name)
        .collect();
    let second = write(&fewer, fine).unwrap();
    assert_eq!(second.len(), first.len() - gone.len());
    for name in &gone {
        assert!(
            !dir.path().join(format!("zone_{name}.png")).exists(),
            "{name}"
        );
    }
    let mut expected: Vec<String> = second
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .chain(["notes.txt".to_string()])
        .collect();
    expected.sort();
    assert_eq!(listing(), expected);
}

/// The sheet of island `k` of `d` (of the demo dome `shell`, with the bundled fresco) as
/// printed at `print`, and its layout.
fn zone_sheet(
    shell: &Mesh,
    d: &Development,
    k: usize,
    print: &Print,
) -> (cupola_core::dome::development::Layout, image::RgbImage) {
    use cupola_core::dome::development::{Fresco, write_sheet, zone_layout};
    let image = image::open(super::root().join("assets/pisa/fresco.png"))
        .unwrap()
        .to_rgb8();
    let corner_uv = cupola_core::dome::development::corner_uvs(shell);
    let fresco = Fresco::new(&image, &corner_uv);
    let layout = zone_layout(d, k, print);
    let dir = temp_dir("develop-sheet");
    let path = dir.path().join("zone.png");
    write_sheet(&path, d, &layout, &fresco, print).unwrap();
    (layout, image::open(&path).unwrap().to_rgb8())
}

/// Centres of the dark runs along a line of pixels, where `dark` says a pixel is a grid line.
fn line_centres(dark: impl Fn(u32) -> bool, len: u32) -> Vec<f64> {
    let mut out = Vec::new();
    let mut start = None;
    for k in 0..=len {
        match (k < len && dark(k), start) {
            (true, None) => start = Some(k),
            (false, Some(s)) => {
                out.push(0.5 * (s + k - 1) as f64);
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[test]
fn the_fresco_grid_keeps_ten_centimetres_in_the_developed_sheet() {
    // The zone across the east meridian, where the fresco's vertical grid lines (constant arc
    // length along the section from east) run along the meridians, printed large: 1:10 at
    // 150 dpi is 590 px per metre, 59 px per 10 cm.
    let shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let d = developed(&shell, Method::TrueLength);
    let k = d
        .islands
        .iter()
        .position(|i| i.tier == 0 && i.angle.abs() < 0.2)
        .expect("a zone across east");
    let island = &d.islands[k];
    let print = Print {
        scale: 10.0,
        dpi: 150.0,
    };
    let (layout, sheet) = zone_sheet(&shell, &d, k, &print);
    let corner_uv = cupola_core::dome::development::corner_uvs(&shell);

    let ppm = print.px_per_m();
    // A point inside a cell (off the 1 m lines) 2 m up the island, at its middle.
    let middle = cupola_core::dome::development::drawing_to_px(
        DVec2::new(0.5 * island.size_m.x + 0.05, 2.05),
        &layout,
        ppm,
    );
    // Grid lines are darker than the paint around them (the fine ones × 0.7, bold × 0.35);
    // the figures are soft, so a line is a pixel darker than both pixels 12 px away (a line is
    // some 7 px wide here, a cell 59 px).
    let luma = |x: u32, y: u32| {
        let p = sheet.get_pixel(x, y).0;
        0.3 * p[0] as f64 + 0.59 * p[1] as f64 + 0.11 * p[2] as f64
    };
    let (cx, cy) = (middle.x as u32, middle.y as u32);
    let dark_row = |y: u32| {
        move |x: u32| {
            let x = cx - 200 + x;
            luma(x, y) < 0.85 * luma(x - 12, y).min(luma(x + 12, y))
        }
    };
    let dark_column = |x: u32| {
        move |y: u32| {
            let y = cy - 200 + y;
            luma(x, y) < 0.85 * luma(x, y - 12).min(luma(x, y + 12))
        }
    };
    let (row, column) = (
        line_centres(dark_row(cy), 400),
        line_centres(dark_column(cx), 400),
    );
    let spacing = |c: &[f64]| {
        assert!(c.len() >= 5, "{c:?}");
        (c[c.len() - 1] - c[0]) / (c.len() - 1) as f64 / ppm
    };
    let (across, up) = (spacing(&row), spacing(&column));
    // Square as on the dome: how far each family of lines moves between two crossings 30 cm
    // apart gives its slope, the two slopes the angle between the families.
    let step = 0.3 * ppm;
    let shift = |a: &[f64], b: &[f64]| {
        let moved: Vec<f64> = a
            .iter()
            .map(|c| {
                b.iter()
                    .map(|d| d - c)
                    .min_by(|x, y| x.abs().total_cmp(&y.abs()))
                    .unwrap()
            })
            .collect();
        moved.iter().sum::<f64>() / moved.len() as f64
    };
    let vertical = shift(&row, &line_centres(dark_row(cy - step as u32), 400)) / step;
    let horizontal = shift(&column, &line_centres(dark_column(cx + step as u32), 400)) / step;
    // The angle between the two families of lines in the image: vertical lines go up by
    // `step` and across by `vertical·step`; horizontal ones go across by `step` and down
    // the image by `horizontal·step`.
    let acute = |a: DVec2, b: DVec2| {
        let c = (a.dot(b) / (a.length() * b.length())).abs().min(1.0);
        c.acos().to_degrees()
    };
    let in_image = acute(DVec2::new(vertical, 1.0), DVec2::new(1.0, -horizontal));
    // The same angle on the dome: in the dome's triangle under that point, the directions
    // along which the fresco's v (a horizontal line) and u (a vertical one) stay constant.
    let (t, _) = island
        .locate(DVec2::new(0.5 * island.size_m.x + 0.05, 2.05))
        .unwrap();
    let parent = island.mesh.parent[t] as usize;
    let [p0, p1, p2] = shell.triangle(parent).map(|p| p.as_dvec3());
    let uv = &corner_uv[3 * parent..3 * parent + 3];
    let (d1, d2) = ((uv[1] - uv[0]).as_dvec2(), (uv[2] - uv[0]).as_dvec2());
    let (e1, e2) = (p1 - p0, p2 - p0);
    let along_v = e1 * d2.y - e2 * d1.y; // v constant
    let along_u = e1 * d2.x - e2 * d1.x; // u constant
    let on_dome = (along_v.dot(along_u) / (along_v.length() * along_u.length()))
        .abs()
        .min(1.0)
        .acos()
        .to_degrees();
    println!(
        "grid: {across:.4} m across, {up:.4} m up ({} and {} lines); lines at {in_image:.2}° \
         in the sheet, {on_dome:.2}° on the dome",
        row.len(),
        column.len()
    );
    assert!((across - 0.1).abs() < 0.002, "{across} m across");
    assert!((up - 0.1).abs() < 0.002, "{up} m up");
    assert!(
        (in_image - on_dome).abs() < 1.0,
        "{in_image:.2}° in the sheet, {on_dome:.2}° on the dome"
    );
}

#[test]
fn the_summit_cap_develops_in_one_piece() {
    // A sphere of 10 m up to 0.95 of its height: the cap above 9 m is a ring round the eye.
    let radius = 10.0;
    let sphere = spheroid(radius, radius, 0.95, 720, 160);
    let seg = segment(&sphere);
    for projection in [CapProjection::Orthographic, CapProjection::Stereographic] {
        let options = DevelopOptions {
            cap: Some(CapOptions {
                above_m: 9.0,
                projection,
            }),
            ..Default::default()
        };
        let d = develop(&sphere, &seg, &options, &Progress::default()).unwrap();
        let cap = d.islands.last().unwrap();
        assert_eq!(cap.name, "CAP");
        assert!(cap.check.is_clean(), "{projection:?}: {:?}", cap.check);
        // Nothing above the cap's line is left in a zone.
        for i in &d.islands[..d.islands.len() - 1] {
            assert!(
                i.mesh.positions.iter().all(|p| p.y <= 9.0 + 0.07),
                "{}",
                i.name
            );
        }
        // The outer circle, at colatitude θ: its length 2πR·sin θ on the sphere; orthographic
        // keeps it (the circle lies in a plane parallel to the projection's), stereographic
        // makes it 2π·2R·tan(θ/2).
        let l = cap.lengths;
        let theta = (cap
            .mesh
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f64::MAX, f64::min)
            / radius)
            .acos();
        let (outer, inner) = (l.ld, l.la);
        assert!(outer > inner, "{l:?}");
        let circle = std::f64::consts::TAU * radius * theta.sin();
        assert!((outer - circle).abs() < 0.01 * circle, "{outer} {circle}");
        // The eye: the circle at the top, 0.95 R high.
        let top = cap
            .mesh
            .positions
            .iter()
            .map(|p| p.y)
            .fold(f64::MIN, f64::max);
        let eye = std::f64::consts::TAU * (radius * radius - top * top).sqrt();
        assert!((inner - eye).abs() < 0.01 * eye, "{inner} {eye}");
        let expected = match projection {
            CapProjection::Orthographic => outer,
            CapProjection::Stereographic => outer * 2.0 * (theta / 2.0).tan() / theta.sin(),
        };
        assert!(
            (l.lds - expected).abs() < 0.005 * expected,
            "{projection:?}: {l:?} {expected}"
        );
    }
}

/// A triaxial semi-ellipsoid: semi-axes `a` (x) and `b` (z) in plan, `c` high, from its
/// springing up to `top` of its height (an oculus above; 1: a closed summit).
fn ellipsoid(a: f64, b: f64, c: f64, top: f64, columns: usize, rows: usize) -> Mesh {
    let mut m = spheroid(1.0, c, top, columns, rows);
    for p in &mut m.positions {
        p.x *= a as f32;
        p.z *= b as f32;
    }
    m.compute_normals();
    m
}

/// The perimeter of an ellipse of semi-axes `a`, `b` (Ramanujan's second formula: within
/// 1e-8 of it for these shapes).
fn ellipse_perimeter(a: f64, b: f64) -> f64 {
    let h = ((a - b) / (a + b)).powi(2);
    std::f64::consts::PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
}

#[test]
fn a_cap_on_a_dome_that_is_no_sphere_keeps_its_rim_and_eye_within_the_budget() {
    use cupola_core::dome::budget::{MAX_DISTORTION, budget, develop_within};
    // Caps nobody tuned the projection on: the oval semi-ellipsoid of Pisa's proportions
    // (semi-axes 8.62 × 6.26 m, 10.4 m high) with an oculus, an oblate spheroid closed at
    // its summit, a prolate one, and an onion dome whose cap stands over its bulge.
    let onion = revolution(
        |t| {
            let bulge = 1.0 + 0.3 * (std::f64::consts::PI * t).sin();
            (4.0 * bulge * (1.0 - t).powf(1.5) + 0.4, 9.0 * t)
        },
        240,
        120,
    );
    let oval = |top: f64| ellipsoid(8.62, 6.26, 10.4, top, 400, 160);
    // Each with the cap's height and, where it has one, the ellipsoid's semi-axes, whose
    // level section at the cap's line is the rim.
    type Case = (&'static str, Mesh, f64, Option<(f64, f64, f64)>);
    let cases: Vec<Case> = vec![
        (
            "oval semi-ellipsoid, oculus",
            oval(0.98),
            8.5,
            Some((8.62, 6.26, 10.4)),
        ),
        (
            "oblate spheroid 9 × 6 m, closed",
            spheroid(9.0, 6.0, 1.0, 240, 120),
            5.0,
            Some((9.0, 9.0, 6.0)),
        ),
        (
            "prolate spheroid 5 × 8 m",
            spheroid(5.0, 8.0, 0.97, 240, 120),
            6.5,
            Some((5.0, 5.0, 8.0)),
        ),
        ("onion dome over its bulge", onion, 6.0, None),
    ];
    let budget_m = 0.005;
    for (name, mesh, above_m, plan) in cases {
        let options = DevelopOptions {
            cap: Some(CapOptions {
                above_m,
                projection: CapProjection::default(),
            }),
            ..Default::default()
        };
        let seg = segment(&mesh);
        let d = develop(&mesh, &seg, &options, &Progress::default())
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let cap = d.islands.iter().find(|i| i.zone.is_none()).unwrap();
        let l = cap.lengths;
        println!(
            "{name}: cap rim {:.4} → {:.4} m, eye {:.4} → {:.4} m, {:?}, {:?}",
            l.ld, l.lds, l.la, l.las, cap.check, cap.distortion
        );
        assert!(cap.check.is_clean(), "{name}: {:?}", cap.check);
        assert!(
            (l.ld - l.lds).abs() <= budget_m && (l.la - l.las).abs() <= budget_m,
            "{name}: {l:?}"
        );
        // The rim is the level section at the cap's line: its length from its closed form.
        if let Some((a, b, c)) = plan {
            let lowest = cap
                .mesh
                .positions
                .iter()
                .map(|p| p.y)
                .fold(f64::MAX, f64::min);
            let k = (1.0 - (lowest / c).powi(2)).sqrt();
            let rim = ellipse_perimeter(a * k, b * k);
            assert!(
                (l.ld - rim).abs() < 0.002 * rim,
                "{name}: rim {} vs {rim}",
                l.ld
            );
        }
        if name.starts_with("oblate") {
            assert!(
                l.la == 0.0 && l.las == 0.0,
                "{name}: a closed summit has no eye: {l:?}"
            );
        }
        // The report says what the cap's inside gives up, and advises a higher cap where
        // it shrinks by more than a tenth.
        let report = cupola_core::dome::development::report_markdown(
            &d,
            &Print {
                scale: 100.0,
                dpi: 100.0,
            },
        );
        let inside = cap.distortion;
        assert!(
            report.contains(&format!("up to {:.1} %", inside.max_linear * 100.0)),
            "{name}: {report}"
        );
        assert_eq!(
            report.contains("a cap starting higher"),
            inside.max_linear > 0.1,
            "{name}"
        );
    }
    // A sphere fitted to an oval cap is no projection for it: refused with its reason, not
    // developed into folds.
    let oval_mesh = oval(0.98);
    let stereographic = DevelopOptions {
        cap: Some(CapOptions {
            above_m: 8.5,
            projection: CapProjection::Stereographic,
        }),
        ..Default::default()
    };
    let e = develop(
        &oval_mesh,
        &segment(&oval_mesh),
        &stereographic,
        &Progress::default(),
    )
    .unwrap_err();
    assert!(e.to_string().contains("sphere"), "{e}");
    // `cupola develop --cap-above 8.5` on it: the cap keeps its rim and eye but stretches
    // its edges by a third, beyond the default budget's 10 %, which no one piece can meet
    // (its ∫K dA is Gauss's): it is developed in gores with the rest, every zone within the
    // budget, and the result says so.
    let with_cap = DevelopOptions {
        cap: Some(CapOptions {
            above_m: 8.5,
            projection: CapProjection::default(),
        }),
        ..Default::default()
    };
    let options = cupola_core::dome::SegmentOptions::default();
    let within = |distortion: Option<f64>| {
        develop_within(
            &oval_mesh,
            &options,
            &with_cap,
            &budget(&options, None, distortion).unwrap(),
            &Progress::default(),
            |_| {},
        )
        .unwrap_or_else(|e| panic!("the oval dome with its cap: {e}"))
    };
    let gores = within(None);
    let missed = gores.cap_in_gores.as_ref().expect("the cap in gores");
    assert!(
        missed.distortion > 0.3 && missed.zone == "CAP",
        "{missed:?}"
    );
    assert!(gores.development.islands.iter().all(|i| i.zone.is_some()));
    assert!(gores.development.distortion().max_linear <= MAX_DISTORTION);
    assert!(gores.development.worst_side_error() <= gores.budget.side_m);
    assert!(gores.rounds[0].misses.iter().any(|m| m.zone == "CAP"));
    // A user who takes the cap's stretch (`--max-distortion 40`) keeps it in one piece.
    let one_piece = within(Some(0.4));
    assert!(one_piece.cap_in_gores.is_none());
    assert!(
        one_piece
            .development
            .islands
            .iter()
            .any(|i| i.zone.is_none())
    );
}

#[test]
fn holes_single_face_bands_and_non_manifold_edges_give_results_or_errors() {
    let spec = DomeSpec::default();
    let mut shell = dome::shell(&spec, Variant::Irregular);
    let seg0 = segment(&shell);
    let progress = Progress::default();
    // A window in the fresco: a hole in some zone.
    let tris = shell.indices.len() / 3;
    shell.indices.drain(3 * (tris / 3)..3 * (tris / 3 + 60));
    // A fin on an edge: a third triangle on an edge of the first, non-manifold.
    let (a, b) = (shell.indices[0], shell.indices[1]);
    shell
        .positions
        .push(shell.positions[a as usize] + glam::Vec3::new(0.0, 0.05, 0.3));
    let fin = shell.positions.len() as u32 - 1;
    shell.indices.extend([b, a, fin]);
    let seg = segment(&shell);
    let d = develop(&shell, &seg, &DevelopOptions::default(), &progress).unwrap();
    assert_eq!(d.islands.len(), seg.zones.len());
    // A segmentation of another mesh is refused with its reason.
    let e = develop(&shell, &seg0, &DevelopOptions::default(), &progress).unwrap_err();
    assert!(e.to_string().contains("triangles"), "{e}");
    // Bands as tall as the dome: every zone is one band; bands so thin that many hold a single
    // row or face.
    for band_m in [20.0, 0.05] {
        let options = DevelopOptions {
            band_m: Some(band_m),
            ..Default::default()
        };
        let d = develop(&shell, &seg, &options, &progress).unwrap();
        assert!(
            d.islands
                .iter()
                .all(|i| i.plane.iter().all(|p| p.is_finite()))
        );
    }
    let bad = DevelopOptions {
        band_m: Some(f64::NAN),
        ..Default::default()
    };
    assert!(matches!(
        develop(&shell, &seg, &bad, &progress),
        Err(DevelopError::Input(_))
    ));
    // A single triangle, as a zone of its own, develops.
    let one = Mesh {
        positions: vec![glam::Vec3::ZERO, glam::Vec3::X, glam::Vec3::Y],
        indices: vec![0, 1, 2],
        ..Default::default()
    };
    let mut tiny = seg.clone();
    tiny.zone_of_face = vec![0];
    tiny.zones.truncate(1);
    // Without its meridians (a zone file from before they were kept), so developed as its
    // faces are: the triangle lies outside the dome's zone it is given.
    tiny.zones[0].meridians = None;
    let d = develop(&one, &tiny, &DevelopOptions::default(), &progress).unwrap();
    let i = &d.islands[0];
    assert!(!i.mesh.triangles.is_empty());
    assert!((i.area_m2 - 0.5).abs() < 1e-9 && i.check.is_clean());
    assert!(
        i.distortion.max_linear < 1e-9,
        "a flat triangle develops as it is"
    );
    // A NaN is named.
    let mut nan = one.clone();
    nan.positions[1].x = f32::NAN;
    assert!(matches!(
        develop(&nan, &tiny, &DevelopOptions::default(), &progress),
        Err(DevelopError::Mesh(_))
    ));
}

#[test]
fn a_cancelled_development_returns_nothing() {
    let shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let seg = segment(&shell);
    let cancelled = Progress::default();
    cancelled.cancel();
    assert_eq!(
        develop(&shell, &seg, &DevelopOptions::default(), &cancelled).unwrap_err(),
        DevelopError::Cancelled
    );
}

#[test]
fn a_point_of_the_development_and_its_point_on_the_dome_find_each_other() {
    use cupola_core::dome::development::{collage_layout, drawing_to_px, px_to_drawing};
    // The scan with noise: no two triangles of it overlap on the dome (the irregular mesh has
    // folds, where one point of the dome has two places).
    let shell = dome::shell(&DomeSpec::default(), Variant::Noisy);
    let d = developed(&shell, Method::TrueLength);
    let print = Print {
        scale: 100.0,
        dpi: 150.0,
    };
    let layout = collage_layout(&d, &print);
    let mut checked = 0;
    for (k, island) in d.islands.iter().enumerate() {
        for t in (0..island.mesh.triangles.len()).step_by(97) {
            let w = glam::DVec3::new(0.2, 0.3, 0.5);
            let (plan, dome) = (island.to_plane(t, w), island.to_dome(t, w));
            // Dome → development.
            let (found, at) = d.plan_point(dome).unwrap();
            assert_eq!(found, k);
            assert!(at.distance(plan) < 1e-6, "{}: {at} vs {plan}", island.name);
            // Development → the sheet's pixels → the drawing → the island again.
            let on_sheet = layout.on_drawing(k, plan).unwrap();
            let px = drawing_to_px(on_sheet, &layout, print.px_per_m());
            let back = px_to_drawing(px, &layout, print.px_per_m());
            let (again, local) = layout.island_at(&d, back).unwrap();
            assert_eq!(again, k);
            assert!(local.distance(plan) < 1e-9);
            checked += 1;
        }
    }
    assert!(checked > 100);
}

#[test]
fn a_coarse_print_averages_the_fresco_instead_of_aliasing_its_grid() {
    // At 1:100 and 40 dpi a pixel covers about six texels of the fresco across: the 10 cm
    // grid's lines (a texel wide, every 8.7 texels) must blur into the paint, not come out as
    // scattered dark pixels.
    let shell = dome::shell(&DomeSpec::default(), Variant::Quads);
    let d = developed(&shell, Method::TrueLength);
    let print = Print {
        scale: 100.0,
        dpi: 40.0,
    };
    let k = d.islands.iter().position(|i| i.name == "S3-B1").unwrap();
    let (layout, sheet) = zone_sheet(&shell, &d, k, &print);
    // The island's lower third, inside its outline: ochre paint under the grid.
    let ppm = print.px_per_m();
    let island = &d.islands[k];
    let luma: Vec<f64> = (0..40)
        .flat_map(|j| (0..12).map(move |i| (i, j)))
        .map(|(i, j)| {
            let p = DVec2::new(
                island.size_m.x * (0.3 + 0.4 * i as f64 / 12.0),
                1.0 + 2.0 * j as f64 / 40.0,
            );
            let px = cupola_core::dome::development::drawing_to_px(p, &layout, ppm);
            let c = sheet.get_pixel(px.x as u32, px.y as u32).0;
            0.3 * c[0] as f64 + 0.59 * c[1] as f64 + 0.11 * c[2] as f64
        })
        .collect();
    let mut sorted = luma.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[sorted.len() / 2];
    let dark = luma.iter().filter(|l| **l < 0.85 * median).count() as f64 / luma.len() as f64;
    assert!(
        dark < 0.03,
        "{:.1} % of the pixels are grid-dark",
        dark * 100.0
    );
}

#[test]
fn the_issue_s_two_million_triangle_oval_dome_develops_within_five_millimetres_and_ten_percent() {
    use cupola_core::dome::budget::{MAX_DISTORTION, budget, develop_within};
    // The semi-ellipsoid of Pisa's proportions with an oculus on 1000 × 1000 quads, as a user
    // brought it (issue 31: 75.4 mm and 60 overlap faults by default; with `--cap-above 8.5`
    // 734 000 triangles turned over in the cap): at 1:100 within 5 mm on every side and the
    // default stretch, the cap asked for included.
    let mesh = ellipsoid(8.62, 6.26, 10.4, 0.98, 1000, 1000);
    assert_eq!(mesh.triangle_count(), 2_000_000);
    let options = cupola_core::dome::SegmentOptions::default();
    let with_cap = DevelopOptions {
        cap: Some(CapOptions {
            above_m: 8.5,
            projection: CapProjection::default(),
        }),
        ..Default::default()
    };
    let asked = budget(&options, Some(5e-3), None).unwrap();
    let w = develop_within(
        &mesh,
        &options,
        &with_cap,
        &asked,
        &Progress::default(),
        |_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let d = w.development.distortion();
    let faults: usize = w
        .development
        .islands
        .iter()
        .map(|i| i.check.inverted + i.check.crossings)
        .sum();
    println!(
        "2 M oval dome: {} zones in {} rounds, worst side {:.2} mm, stretch {:.2} %, angle {:.1}°, cap in gores: {:?}",
        w.segmentation.zones.len(),
        w.rounds.len(),
        w.development.worst_side_error() * 1e3,
        d.max_linear * 100.0,
        d.max_angle_deg,
        w.cap_in_gores.as_ref().map(|m| m.distortion)
    );
    assert!(w.development.worst_side_error() <= 5e-3);
    assert!(
        d.max_linear <= MAX_DISTORTION && faults == 0,
        "{d:?} {faults}"
    );
    assert!(w.cap_in_gores.is_some());
}
