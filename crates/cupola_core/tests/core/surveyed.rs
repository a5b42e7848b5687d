//! Surveys of buildings nobody tuned the reconstruction on: analytic designs — vaults, domes,
//! a cone, a chapel — shot as a total station would (sections, rings, 3 mm of noise on every
//! coordinate), rebuilt, and measured against the design both ways (model → design and
//! design → model, so a surface missing from the model shows).

use super::reconstruct::area;
use cupola_core::generate::Rng;
use cupola_core::geometry::{Bvh, Mesh, deviation};
use cupola_core::georef::{Enh, Georef};
use cupola_core::progress::Progress;
use cupola_core::survey::SurveyPoint;
use cupola_core::survey::reconstruct::{
    FittedShape, ReconstructOptions, Reconstruction, SweptKind, reconstruct,
};
use glam::{DVec3, Vec3};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

const NOISE: f64 = 0.003;

/// A georeferenced frame like the seed's (GGRS87), so millimetres must survive E ≈ 500 000.
fn georef() -> Georef {
    Georef {
        crs: "GGRS87 / Greek Grid".to_owned(),
        origin: Enh::new(502_310.0, 3_932_450.0, 4.0),
    }
}

/// One surveyed surface of a design: its code, the design as `f(u, v)` over `[0, 1]²`, and
/// the survey's grid over it (`nu × nv` shots, ends included).
struct Surface {
    code: &'static str,
    f: Box<dyn Fn(f64, f64) -> DVec3>,
    nu: usize,
    nv: usize,
}

impl Surface {
    fn new(
        code: &'static str,
        nu: usize,
        nv: usize,
        f: impl Fn(f64, f64) -> DVec3 + 'static,
    ) -> Surface {
        Surface {
            code,
            f: Box::new(f),
            nu,
            nv,
        }
    }

    /// The design as a fine mesh.
    fn design(&self, n: usize) -> Mesh {
        design_mesh(&*self.f, n)
    }
}

/// The design `f` over `[0, 1]²` as a fine mesh of `n × n` quads.
fn design_mesh(f: &dyn Fn(f64, f64) -> DVec3, n: usize) -> Mesh {
    let mut m = Mesh::default();
    for j in 0..=n {
        for i in 0..=n {
            let p = f(i as f64 / n as f64, j as f64 / n as f64);
            m.positions.push(p.as_vec3());
            m.normals.push(Vec3::Y);
            m.uv0.push(glam::Vec2::ZERO);
            m.uv1.push(glam::Vec2::ZERO);
        }
    }
    let at = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    for j in 0..n {
        for i in 0..n {
            m.indices.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1)]);
            m.indices.extend([at(i, j), at(i + 1, j + 1), at(i, j + 1)]);
        }
    }
    m
}

/// Shoots every surface's grid with `NOISE` on each coordinate; a point two surfaces share
/// (the same design point, to a micrometre) is shot once with both codes.
fn survey(surfaces: &[Surface], seed: u64) -> Vec<SurveyPoint> {
    survey_with(surfaces, seed, NOISE)
}

fn survey_with(surfaces: &[Surface], seed: u64, noise: f64) -> Vec<SurveyPoint> {
    let mut rng = Rng::new(seed);
    let mut shots: Vec<(DVec3, String)> = Vec::new();
    for s in surfaces {
        for j in 0..s.nv {
            for i in 0..s.nu {
                let p = (s.f)(i as f64 / (s.nu - 1) as f64, j as f64 / (s.nv - 1) as f64);
                match shots.iter_mut().find(|(q, _)| q.distance(p) < 1e-6) {
                    Some((_, code)) => {
                        if !code.split('+').any(|c| c == s.code) {
                            code.push('+');
                            code.push_str(s.code);
                        }
                    }
                    None => shots.push((p, s.code.to_owned())),
                }
            }
        }
    }
    let g = georef();
    shots
        .into_iter()
        .enumerate()
        .map(|(k, (p, code))| {
            let noisy = p + DVec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()) * noise;
            SurveyPoint {
                id: format!("P{k}"),
                position: g.to_crs_f64(noisy),
                code,
            }
        })
        .collect()
}

/// The figures one rebuilt design reaches.
#[derive(Debug)]
struct Figures {
    to_design_rms: f64,
    to_design_max: f64,
    from_design_rms: f64,
    from_design_max: f64,
}

/// Rebuilds `surfaces`' survey and measures it against the design both ways, checking
/// every point is a vertex and no figure is NaN; the reconstruction comes back too.
fn rebuild(name: &str, surfaces: &[Surface], seed: u64) -> (Figures, Reconstruction) {
    let points = survey(surfaces, seed);
    let designs: Vec<Mesh> = surfaces.iter().map(|s| s.design(240)).collect();
    measure(name, &points, &designs)
}

/// Rebuilds `points` in the test frame with the default options, checking every point is a
/// vertex and no figure is NaN.
fn rebuilt(name: &str, points: &[SurveyPoint]) -> Reconstruction {
    let rec = reconstruct(
        points,
        &georef(),
        &ReconstructOptions::default(),
        &Progress::default(),
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(
        rec.points_used + rec.merged.len(),
        points.len(),
        "{name}: every surveyed point a vertex ({:?})",
        rec.left_out
    );
    for s in &rec.surfaces {
        let (fit, rms, max) = s.shape.describe();
        assert!(
            rms.is_finite() && max.is_finite(),
            "{name}: {fit} {rms} {max}"
        );
        if let Some(d) = s.shape.details() {
            assert!(!d.contains("NaN"), "{name}: {d}");
        }
    }
    rec
}

/// Rebuilds `points` and measures the model against `designs` both ways (as [`rebuild`]).
fn measure(name: &str, points: &[SurveyPoint], designs: &[Mesh]) -> (Figures, Reconstruction) {
    let rec = rebuilt(name, points);
    // The model is in the local frame; so is the design.
    let design_refs: Vec<&Mesh> = designs.iter().collect();
    let model: Vec<&Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
    let (design_bvh, model_bvh) = (Bvh::build(&design_refs), Bvh::build(&model));
    let to = deviation(&model, &design_bvh, 0.05, 1.0);
    let from = deviation(&design_refs, &model_bvh, 0.05, 1.0);
    let figures = Figures {
        to_design_rms: to.rms,
        to_design_max: to.max,
        from_design_rms: from.rms,
        from_design_max: from.max,
    };
    println!(
        "{name}: model → design RMS {:.2} mm, max {:.2} mm; design → model RMS {:.2} mm, max {:.2} mm; {} triangles; fits: {}",
        figures.to_design_rms * 1e3,
        figures.to_design_max * 1e3,
        figures.from_design_rms * 1e3,
        figures.from_design_max * 1e3,
        rec.triangles,
        rec.surfaces
            .iter()
            .map(|s| format!(
                "{} {} ({:.1} mm)",
                s.surface,
                s.shape.describe().0,
                s.shape.rms() * 1e3
            ))
            .collect::<Vec<_>>()
            .join(", ")
    );
    (figures, rec)
}

/// The item's targets: RMS ≤ 3 mm both ways, max ≤ 15 mm.
fn assert_within_targets(name: &str, f: &Figures) {
    assert!(
        f.to_design_rms <= 0.003 && f.from_design_rms <= 0.003,
        "{name}: {f:?}"
    );
    assert!(
        f.to_design_max <= 0.015 && f.from_design_max <= 0.015,
        "{name}: {f:?}"
    );
}

fn shape_of<'a>(rec: &'a Reconstruction, surface: &str) -> &'a FittedShape {
    &rec.surfaces
        .iter()
        .find(|s| s.surface == surface)
        .unwrap_or_else(|| panic!("no surface {surface}"))
        .shape
}

/// A pointed (two-centred) barrel vault along `axis` (level), springing at `springing`:
/// each haunch an arc of `radius` about a centre `offset / 2` beyond the crown line.
fn pointed_vault(
    code: &'static str,
    radius: f64,
    offset: f64,
    length: f64,
    springing: f64,
    sections: usize,
    per_haunch: usize,
) -> Surface {
    let e = offset / 2.0;
    let top = (e / radius).acos();
    Surface::new(code, 2 * per_haunch + 1, sections, move |u, v| {
        // u: from the left springing (0) over the crown (½) to the right (1).
        let (side, k) = if u <= 0.5 {
            (-1.0, u * 2.0)
        } else {
            (1.0, (1.0 - u) * 2.0)
        };
        let phi = top * k;
        let x = side * (radius * phi.cos() - e);
        DVec3::new(length * v, springing + radius * phi.sin(), x)
    })
}

#[test]
fn a_pointed_vault_is_fitted_as_one_and_rebuilt_within_three_millimetres() {
    let vault = pointed_vault("VAULT_IN", 4.0, 1.6, 12.0, 5.0, 9, 7);
    let (f, rec) = rebuild("pointed vault", std::slice::from_ref(&vault), 1);
    match *shape_of(&rec, "VAULT_IN") {
        FittedShape::Swept {
            kind:
                SweptKind::PointedVault {
                    radius,
                    centres_offset,
                    span,
                    springing,
                    crown,
                    ..
                },
            ..
        } => {
            assert!((radius - 4.0).abs() < 0.02, "R {radius}");
            assert!(
                (centres_offset - 1.6).abs() < 0.04,
                "offset {centres_offset}"
            );
            assert!((span - 6.4).abs() < 0.02, "span {span}");
            // Heights in the CRS: the frame's origin is at H 4 m.
            assert!((springing - 9.0).abs() < 0.02, "springing {springing}");
            let want = 9.0 + (16.0f64 - 0.64).sqrt();
            assert!((crown - want).abs() < 0.01, "crown {crown} for {want}");
        }
        ref other => panic!("{other:?}"),
    }
    assert_within_targets("pointed vault", &f);
}

#[test]
fn an_elliptical_vault_and_domes_of_four_profiles_are_fitted_and_rebuilt() {
    // An elliptical vault, 7 m across and 2.2 m high.
    let ellipse = Surface::new("VAULT_IN", 15, 8, |u, v| {
        let t = PI * u;
        DVec3::new(3.5 * t.cos(), 3.0 + 2.2 * t.sin(), -10.0 * v)
    });
    // Domes shot every 15° of azimuth and in rings from the impost to the crown.
    let dome = |code: &'static str, rings: usize, profile: fn(f64) -> (f64, f64)| {
        Surface::new(code, 25, rings, move |u, v| {
            let (r, y) = profile(v);
            let lam = TAU * u;
            DVec3::new(20.0 + r * lam.cos(), 6.0 + y, -8.0 + r * lam.sin())
        })
    };
    let hemisphere = dome("DOME_IN", 9, |v| {
        let phi = FRAC_PI_2 * v;
        (5.0 * phi.cos(), 5.0 * phi.sin())
    });
    let spheroid = dome("DOME_IN", 9, |v| {
        let phi = FRAC_PI_2 * v;
        (5.0 * phi.cos(), 7.5 * phi.sin())
    });
    let cone = dome("ROOF_OUT", 9, |v| (4.0 * (1.0 - v), 6.0 * v));
    // An onion: a neck, a bulb wider than the drum, a pointed tip; shot more densely, as its
    // curvature asks.
    let onion = dome("DOME_OUT", 15, |v| {
        let y = 7.0 * v;
        let r = (3.0 + 1.6 * (PI * v).sin() - 3.0 * v.powf(1.6)).max(0.0);
        (r, y)
    });
    type Check = fn(&SweptKind) -> bool;
    let cases: [(&str, Surface, &str, Check); 5] = [
        ("elliptical vault", ellipse, "VAULT_IN", |k| {
            matches!(*k, SweptKind::EllipticalVault { span, rise, .. }
                if (span - 7.0).abs() < 0.02 && (rise - 2.2).abs() < 0.02)
        }),
        ("hemisphere", hemisphere, "DOME_IN", |k| {
            matches!(*k, SweptKind::Sphere { radius, springing, axis, .. }
                if (radius - 5.0).abs() < 0.01 && (springing - 10.0).abs() < 0.02
                    && (axis[0] - 502_330.0).abs() < 0.01 && (axis[1] - 3_932_458.0).abs() < 0.01)
        }),
        ("spheroid", spheroid, "DOME_IN", |k| {
            matches!(*k, SweptKind::Spheroid { horizontal_radius, vertical_radius, .. }
                if (horizontal_radius - 5.0).abs() < 0.02 && (vertical_radius - 7.5).abs() < 0.03)
        }),
        ("cone", cone, "ROOF_OUT", |k| {
            let want = (4.0f64 / 6.0).atan().to_degrees();
            matches!(*k, SweptKind::Cone { half_angle, base_radius, .. }
                if (half_angle - want).abs() < 0.2 && (base_radius - 4.0).abs() < 0.02)
        }),
        ("onion dome", onion, "DOME_OUT", |k| {
            matches!(*k, SweptKind::Revolution { .. })
        }),
    ];
    let mut worst: (f64, &str) = (0.0, "");
    for (k, (name, surface, code, check)) in cases.into_iter().enumerate() {
        let (f, rec) = rebuild(name, std::slice::from_ref(&surface), 10 + k as u64);
        match shape_of(&rec, code) {
            FittedShape::Swept { kind, .. } => assert!(check(kind), "{name}: {kind:?}"),
            other => panic!("{name}: {other:?}"),
        }
        assert_within_targets(name, &f);
        let w = f.to_design_rms.max(f.from_design_rms);
        if w > worst.0 {
            worst = (w, name);
        }
    }
    println!("worst RMS {:.2} mm ({})", worst.0 * 1e3, worst.1);
}

#[test]
fn a_deformed_vault_and_a_bulging_wall_are_free_form_through_every_point() {
    // A barrel vault sagging 80 mm at mid-length towards one haunch: no analytic fit. The
    // surveyor shoots the deformation every 0.8 m or so, as one does to draw it.
    let sag = Surface::new("VAULT_IN", 17, 15, |u, v| {
        let t = PI * u;
        let bump = 0.08 * (PI * v).sin() * (-(((u - 0.35) / 0.22).powi(2))).exp();
        let r = 4.0 - bump;
        DVec3::new(r * t.cos(), 4.0 + r * t.sin(), -12.0 * v)
    });
    // A wall 8 m long and 6 m high bulging 45 mm out of plumb in the middle.
    let wall = Surface::new("WALL_S_OUT", 11, 9, |u, v| {
        let bulge = 0.045 * (PI * u).sin() * (PI * v).sin();
        DVec3::new(8.0 * u, 6.0 * v, 3.0 + bulge)
    });
    for (name, surface, code, base, seed) in [
        (
            "deformed vault",
            sag,
            "VAULT_IN",
            cupola_core::survey::reconstruct::FreeBase::Vault,
            21,
        ),
        (
            "bulging wall",
            wall,
            "WALL_S_OUT",
            cupola_core::survey::reconstruct::FreeBase::Plane,
            22,
        ),
    ] {
        let (f, rec) = rebuild(name, std::slice::from_ref(&surface), seed);
        match shape_of(&rec, code) {
            FittedShape::Free { base: b, .. } => assert_eq!(*b, base, "{name}"),
            other => panic!("{name}: {other:?}"),
        }
        assert!(
            rec.warnings.iter().any(|w| w.contains("free-form")),
            "{name}: {:?}",
            rec.warnings
        );
        assert_within_targets(name, &f);
    }
}

#[test]
fn a_curved_surface_is_subdivided_until_its_facets_keep_to_the_tolerance() {
    // The hemisphere shot every 15°: two levels leave facets 3 mm off the sphere.
    let hemisphere = Surface::new("DOME_IN", 25, 9, |u, v| {
        let (phi, lam) = (FRAC_PI_2 * v, TAU * u);
        let (r, y) = (5.0 * phi.cos(), 5.0 * phi.sin());
        DVec3::new(r * lam.cos(), y, r * lam.sin())
    });
    let points = survey(std::slice::from_ref(&hemisphere), 3);
    let design = hemisphere.design(240);
    let truth = Bvh::build(&[&design]);
    let rms = |facets: Option<f64>| {
        let options = ReconstructOptions {
            subdivide: 2,
            facet_tolerance_m: facets,
            ..ReconstructOptions::default()
        };
        let rec = reconstruct(&points, &georef(), &options, &Progress::default()).unwrap();
        let model: Vec<&Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
        (deviation(&model, &truth, 0.05, 1.0).rms, rec.levels)
    };
    let (fixed, fixed_levels) = rms(None);
    let (adaptive, levels) = rms(Some(0.001));
    assert_eq!(fixed_levels, 2);
    assert!(levels > 2, "{levels}");
    assert!(
        adaptive < 0.0026 && fixed > adaptive + 0.0005,
        "{fixed} {adaptive}"
    );
}

#[test]
fn a_truth_in_another_frame_is_named_as_such() {
    let wall = Surface::new("WALL_IN", 6, 5, |u, v| DVec3::new(6.0 * u, 4.0 * v, 0.0));
    let points = survey(std::slice::from_ref(&wall), 4);
    let rec = reconstruct(
        &points,
        &georef(),
        &ReconstructOptions::default(),
        &Progress::default(),
    )
    .unwrap();
    let model: Vec<&Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
    let bounds = model
        .iter()
        .fold(cupola_core::geometry::Aabb::EMPTY, |b, m| {
            b.union(m.bounds())
        });
    let hint = |offset: DVec3| {
        let mut truth = wall.design(20);
        for p in &mut truth.positions {
            *p += offset.as_vec3();
        }
        let bvh = Bvh::build(&[&truth]);
        let d = deviation(&model, &bvh, 0.1, 1.0);
        cupola_core::survey::reconstruct::other_frame_hint(&d, 1.0, bounds, bvh.bounds())
    };
    assert_eq!(hint(DVec3::ZERO), None);
    assert_eq!(hint(DVec3::new(0.0, 0.0, 0.02)), None);
    // 120 m east and 35 m south: a truth made about another origin.
    let h = hint(DVec3::new(120.0, 0.0, 35.0)).expect("a hint");
    assert!(
        h.contains("120.0 m east") && h.contains("-35.0 m north"),
        "{h}"
    );
    assert!(h.contains("--scene") && h.contains("--origin"), "{h}");
}

/// Edges of the model, welded by position, that only one triangle has: open cracks or the
/// model's outer edge.
fn open_edges(rec: &Reconstruction) -> Vec<[Vec3; 2]> {
    let mut all = Mesh::default();
    for n in &rec.nodes {
        all.append(&n.mesh);
    }
    let (welded, _) = all.welded(1e-5);
    let mut count: std::collections::HashMap<(u32, u32), usize> = Default::default();
    for t in welded.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *count.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    count
        .iter()
        .filter(|&(_, &c)| c == 1)
        .map(|(&(a, b), _)| [welded.positions[a as usize], welded.positions[b as usize]])
        .collect()
}

#[test]
fn a_pointed_vault_chapel_is_closed_where_its_surfaces_meet() {
    // 10 m long, walls 5 m high carrying a pointed vault of R 4 m, centres 1.6 m apart (span
    // 6.4 m); gables under the vault's ends; the floor. Every meeting line is shot once, with
    // both surfaces' codes.
    let (length, wall_h, radius, offset): (f64, f64, f64, f64) = (10.0, 5.0, 4.0, 1.6);
    let per_haunch = 7;
    let nu = 2 * per_haunch + 1;
    let section = move |u: f64| -> (f64, f64) {
        let e = offset / 2.0;
        let top = (e / radius).acos();
        let (side, k) = if u <= 0.5 {
            (-1.0, u * 2.0)
        } else {
            (1.0, (1.0 - u) * 2.0)
        };
        let phi = top * k;
        (side * (radius * phi.cos() - e), wall_h + radius * phi.sin())
    };
    let half = 3.2;
    let surfaces = vec![
        Surface::new("WALL_N_IN", 6, 4, move |u, v| {
            DVec3::new(length * u, wall_h * v, -half)
        }),
        Surface::new("WALL_S_IN", 6, 4, move |u, v| {
            DVec3::new(length * u, wall_h * v, half)
        }),
        Surface::new("VAULT_IN", nu, 6, move |u, v| {
            let (z, y) = section(u);
            DVec3::new(length * v, y, z)
        }),
        Surface::new("GABLE_E_IN", nu, 4, move |u, v| {
            let (z, y) = section(u);
            DVec3::new(length, y * v, z)
        }),
        Surface::new("GABLE_W_IN", nu, 4, move |u, v| {
            let (z, y) = section(u);
            DVec3::new(0.0, y * v, z)
        }),
        Surface::new("FLOOR", nu, 6, move |u, v| {
            DVec3::new(length * v, 0.0, section(u).0)
        }),
    ];
    let (f, rec) = rebuild("pointed-vault chapel", &surfaces, 31);
    assert!(
        matches!(
            shape_of(&rec, "VAULT_IN"),
            FittedShape::Swept {
                kind: SweptKind::PointedVault { .. },
                ..
            }
        ),
        "{:?}",
        shape_of(&rec, "VAULT_IN")
    );
    for wall in [
        "WALL_N_IN",
        "WALL_S_IN",
        "GABLE_E_IN",
        "GABLE_W_IN",
        "FLOOR",
    ] {
        assert!(
            matches!(shape_of(&rec, wall), FittedShape::Plane { .. }),
            "{wall}: {:?}",
            shape_of(&rec, wall)
        );
    }
    assert_within_targets("pointed-vault chapel", &f);
    // A closed box: no edge of the welded model is open.
    assert_eq!(open_edges(&rec).len(), 0);
}

#[test]
fn a_surveyed_oval_dome_is_rebuilt_and_developed_within_its_budget() {
    use cupola_core::dome::SegmentOptions;
    use cupola_core::dome::budget::{budget, develop_within};
    use cupola_core::dome::development::DevelopOptions;
    use cupola_core::generate::dome::{DomeSpec, Variant, shell};
    // The shipped survey (`cupola generate`): the demo dome shot every metre or so round its
    // rings, 3 mm of noise; read as a user's file is.
    let path = super::root().join("assets/pisa/dome_survey.csv");
    let points = cupola_core::survey::read_survey(&path, false)
        .unwrap()
        .points;
    let rec = reconstruct(
        &points,
        &cupola_core::generate::pisa_georef(),
        &ReconstructOptions::default(),
        &Progress::default(),
    )
    .unwrap();
    assert_eq!(rec.points_used + rec.merged.len(), points.len());
    // An oval is no surface of revolution: free-form over the nearest one.
    assert!(
        matches!(
            shape_of(&rec, "DOME_INTRADOS_IN"),
            FittedShape::Free {
                base: cupola_core::survey::reconstruct::FreeBase::OvalDome,
                ..
            }
        ),
        "{:?}",
        shape_of(&rec, "DOME_INTRADOS_IN")
    );
    let model = &rec.nodes[0].mesh;
    // Against the design (the demo's fine shell), both ways.
    let design = shell(&DomeSpec::default(), Variant::Quads);
    let (to, from) = (
        deviation(&[model], &Bvh::build(&[&design]), 0.05, 1.0),
        deviation(&[&design], &Bvh::build(&[model]), 0.05, 1.0),
    );
    println!(
        "surveyed dome: {} points, {} triangles; model → design RMS {:.2} mm, max {:.2} mm; design → model RMS {:.2} mm, max {:.2} mm",
        points.len(),
        model.triangle_count(),
        to.rms * 1e3,
        to.max * 1e3,
        from.rms * 1e3,
        from.max * 1e3
    );
    assert!(to.rms <= 0.003 && from.rms <= 0.003, "{to:?} {from:?}");
    assert!(to.max <= 0.015 && from.max <= 0.015, "{to:?} {from:?}");
    // Segmented and developed at 1:100 within the drawing's tolerance.
    let within = develop_within(
        model,
        &SegmentOptions::default(),
        &DevelopOptions::default(),
        &budget(&SegmentOptions::default(), None, None).unwrap(),
        &Progress::default(),
        |_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let worst = within.development.worst_side_error();
    println!(
        "surveyed dome developed: {} zones in {} rounds, worst side {:.2} mm against {:.1} mm",
        within.segmentation.zones.len(),
        within.rounds.len(),
        worst * 1e3,
        within.budget.side_m * 1e3
    );
    assert!(worst <= within.budget.side_m);
    assert!(within.development.distortion().max_linear <= within.budget.distortion);
}

/// A surface shot along a polyline: `corners` joined by straight runs, `per_run` shots each
/// (the last corner back to the first where `closed`), lifted to 3D by `at`.
fn along(corners: &[(f64, f64)], per_run: usize, closed: bool) -> Vec<(f64, f64)> {
    let runs = if closed {
        corners.len()
    } else {
        corners.len() - 1
    };
    let mut out = Vec::new();
    for k in 0..runs {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        for j in 0..per_run {
            let t = j as f64 / per_run as f64;
            out.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
        }
    }
    if !closed {
        out.push(*corners.last().unwrap());
    }
    out
}

#[test]
fn an_l_shaped_room_keeps_its_concave_outline_where_the_survey_traces_it() {
    // Plan: an L of 12 × 4 m and 4 × 10 m (x east, z south), walls 3.5 m high.
    let plan = [
        (0.0, 0.0),
        (12.0, 0.0),
        (12.0, 4.0),
        (4.0, 4.0),
        (4.0, 10.0),
        (0.0, 10.0),
    ];
    let outline = along(&plan, 4, true);
    let mut rng = Rng::new(51);
    let g = georef();
    let mut points = Vec::new();
    let mut shoot = |p: DVec3, code: String, points: &mut Vec<SurveyPoint>| {
        let noisy = p + DVec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()) * NOISE;
        points.push(SurveyPoint {
            id: format!("L{}", points.len()),
            position: g.to_crs_f64(noisy),
            code,
        });
    };
    // The floor's edge shot round it in order, each point also the foot of its wall; inside,
    // a few points on the floor.
    let wall_of = |k: usize| format!("WALL_{}_IN", (b'A' + (k / 4) as u8) as char);
    for (k, &(x, z)) in outline.iter().enumerate() {
        let mut code = format!("FLOOR+{}", wall_of(k));
        if k % 4 == 0 {
            // A corner: the previous wall's too.
            code.push('+');
            code.push_str(&wall_of((k + outline.len() - 1) % outline.len()));
        }
        shoot(
            DVec3::new(x, 0.0, z),
            format!("{code}/OUTLINE"),
            &mut points,
        );
    }
    for &(x, z) in &[(2.0, 2.0), (8.0, 2.0), (2.0, 7.0)] {
        shoot(DVec3::new(x, 0.0, z), "FLOOR".into(), &mut points);
    }
    // Each wall: its run at two more heights.
    for (k, &(x, z)) in outline.iter().enumerate() {
        for h in [1.75, 3.5] {
            let mut code = wall_of(k);
            if k % 4 == 0 {
                code.push('+');
                code.push_str(&wall_of((k + outline.len() - 1) % outline.len()));
            }
            shoot(DVec3::new(x, h, z), code, &mut points);
        }
    }
    let rec = rebuilt("L-shaped room", &points);
    let floor = &rec.nodes.iter().find(|n| n.name == "floor").unwrap().mesh;
    let area = area(floor);
    // 12 × 4 + 4 × 6 = 72 m², not the hull's 96.
    assert!((area - 72.0).abs() < 0.3, "floor {area} m²");
    for s in &rec.surfaces {
        assert!(matches!(s.shape, FittedShape::Plane { .. }), "{s:?}");
    }
    // An outline shot out of order is refused, naming OUTLINE and the two points.
    let mut crossed = points.clone();
    let (a, b) = (2, 9);
    let (pa, pb) = (crossed[a].position, crossed[b].position);
    crossed[a].position = pb;
    crossed[b].position = pa;
    let e = reconstruct(
        &crossed,
        &g,
        &ReconstructOptions::default(),
        &Progress::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("OUTLINE") && e.contains("FLOOR"), "{e}");
}

/// A round wall of radius `r` and height `h` over `sweep` radians of azimuth (π an apse, 2π a
/// drum), shot every 15°, under the part of a sphere it carries, shot in `rings`: the wall's
/// and the dome's surfaces, coded `codes`.
fn wall_under_dome(
    codes: (&'static str, &'static str),
    sweep: f64,
    r: f64,
    h: f64,
    rings: usize,
) -> (Surface, Surface) {
    let columns = (sweep / 15f64.to_radians()).round() as usize + 1;
    let wall = Surface::new(codes.0, columns, 5, move |u, v| {
        let lam = sweep * u;
        DVec3::new(r * lam.cos(), h * v, -r * lam.sin())
    });
    let dome = Surface::new(codes.1, columns, rings, move |u, v| {
        let (lam, phi) = (sweep * u, FRAC_PI_2 * v);
        DVec3::new(
            r * phi.cos() * lam.cos(),
            h + r * phi.sin(),
            -r * phi.cos() * lam.sin(),
        )
    });
    (wall, dome)
}

#[test]
fn an_apse_with_its_semi_dome_is_rebuilt_round_and_closed() {
    // A semicircular apse of R 3 m, its wall 4 m high, under a quarter sphere; open on its
    // chord (the nave's side), shot every 15°.
    let (wall, dome) = wall_under_dome(("APSE_WALL_IN", "APSE_DOME_IN"), PI, 3.0, 4.0, 7);
    let (f, rec) = rebuild("apse", &[wall, dome], 61);
    assert!(
        matches!(shape_of(&rec, "APSE_WALL_IN"), FittedShape::Cylinder { radius, .. } if (radius - 3.0).abs() < 0.01),
        "{:?}",
        shape_of(&rec, "APSE_WALL_IN")
    );
    assert!(
        matches!(shape_of(&rec, "APSE_DOME_IN"), FittedShape::Swept { kind: SweptKind::Sphere { radius, .. }, .. } if (radius - 3.0).abs() < 0.01),
        "{:?}",
        shape_of(&rec, "APSE_DOME_IN")
    );
    assert_within_targets("apse", &f);
    // Wall and semi-dome meet along the springing without a crack: the only open edges are
    // on the chord (z = 0) and the floor (y = 0).
    let open = open_edges(&rec);
    assert!(!open.is_empty());
    for [a, b] in open {
        let edge = |p: Vec3| p.z.abs() < 0.02 || p.y.abs() < 0.02;
        assert!(edge(a) && edge(b), "open edge {a} – {b}");
    }
}

#[test]
fn a_surface_is_made_as_the_kind_the_user_asks_for_with_a_warning_where_it_fits_badly() {
    use cupola_core::survey::reconstruct::SurfaceKind;
    let vault = pointed_vault("VAULT_IN", 4.0, 1.6, 12.0, 5.0, 9, 7);
    let points = survey(std::slice::from_ref(&vault), 71);
    let made = |kind: SurfaceKind| {
        let options = ReconstructOptions {
            kinds: [("VAULT_IN".to_owned(), kind), ("NO_SUCH".to_owned(), kind)]
                .into_iter()
                .collect(),
            ..ReconstructOptions::default()
        };
        let rec = reconstruct(&points, &georef(), &options, &Progress::default()).unwrap();
        assert_eq!(rec.points_used + rec.merged.len(), points.len());
        assert!(
            rec.warnings.iter().any(|w| w.contains("NO_SUCH")),
            "{:?}",
            rec.warnings
        );
        (rec.surfaces[0].shape, rec.warnings)
    };
    let (shape, _) = made(SurfaceKind::FreeForm);
    assert!(matches!(shape, FittedShape::Free { .. }), "{shape:?}");
    let (shape, _) = made(SurfaceKind::Vault);
    assert!(
        matches!(
            shape,
            FittedShape::Swept {
                kind: SweptKind::PointedVault { .. },
                ..
            }
        ),
        "{shape:?}"
    );
    // A pointed vault is no cylinder: made one as asked, and told how far off it is.
    let (shape, warnings) = made(SurfaceKind::Cylinder);
    assert!(matches!(shape, FittedShape::Cylinder { .. }), "{shape:?}");
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("VAULT_IN: made a cylinder as asked") && w.contains("above the")),
        "{warnings:?}"
    );
    let (shape, warnings) = made(SurfaceKind::Plane);
    assert!(matches!(shape, FittedShape::Plane { .. }), "{shape:?}");
    assert!(
        warnings.iter().any(|w| w.contains("made a plane as asked")),
        "{warnings:?}"
    );
}

/// One web of a bay's vault: `f(s, v)` over `[0, 1]²`, its edges the square's (some shrink
/// to a point: a groin web's springing corners, a cloister web's crown).
type Web = (&'static str, Box<dyn Fn(f64, f64) -> DVec3>);

/// A bay whose vault is four `webs`, each shot as a surveyor traces one: round its edge in
/// order with `/OUTLINE` (a point two webs share shot once, for both), then its inside where
/// it is wider than a shot's spacing;
/// rebuilt and measured against the webs' design. `open_at` says where an open edge may be.
fn bay(name: &str, webs: &[Web], seed: u64, open_at: impl Fn(Vec3) -> bool) -> Reconstruction {
    let (along, up) = (12, 8);
    type Shot = (DVec3, Vec<&'static str>, bool);
    fn shoot(shots: &mut Vec<Shot>, p: DVec3, web: &'static str, outline: bool) {
        match shots.iter_mut().find(|s| s.0.distance(p) < 1e-6) {
            Some(s) => {
                if !s.1.contains(&web) {
                    s.1.push(web);
                }
                s.2 |= outline;
            }
            None => shots.push((p, vec![web], outline)),
        }
    }
    let mut shots: Vec<Shot> = Vec::new();
    for (web, f) in webs {
        let (s, v) = (
            |i: usize| i as f64 / along as f64,
            |j: usize| j as f64 / up as f64,
        );
        let edge = (0..along)
            .map(|i| (s(i), 0.0))
            .chain((0..up).map(|j| (1.0, v(j))))
            .chain((0..along).map(|i| (s(along - i), 1.0)))
            .chain((0..up).map(|j| (0.0, v(up - j))));
        for (a, b) in edge {
            shoot(&mut shots, f(a, b), web, true);
        }
        // Inside, a point every half metre or so: none where the web narrows to a sliver.
        for i in 1..along {
            for j in 1..up {
                let p = f(s(i), v(j));
                if shots.iter().all(|q| q.0.distance(p) > 0.25) {
                    shoot(&mut shots, p, web, false);
                }
            }
        }
    }
    let mut rng = Rng::new(seed);
    let g = georef();
    let points: Vec<SurveyPoint> = shots
        .iter()
        .enumerate()
        .map(|(k, (p, surfaces, outline))| {
            let noisy = *p + DVec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()) * NOISE;
            SurveyPoint {
                id: format!("G{k}"),
                position: g.to_crs_f64(noisy),
                code: format!(
                    "{}{}",
                    surfaces.join("+"),
                    if *outline { "/OUTLINE" } else { "" }
                ),
            }
        })
        .collect();
    let designs: Vec<Mesh> = webs.iter().map(|(_, f)| design_mesh(&**f, 240)).collect();
    let (f, rec) = measure(name, &points, &designs);
    for (web, _) in webs {
        assert!(
            matches!(shape_of(&rec, web), FittedShape::Cylinder { radius, .. } if (radius - 3.0).abs() < 0.01),
            "{name}, {web}: {:?}",
            shape_of(&rec, web)
        );
    }
    assert_within_targets(name, &f);
    // The webs meet along their groins without a crack.
    let open = open_edges(&rec);
    assert!(!open.is_empty());
    for [a, b] in open {
        assert!(open_at(a) && open_at(b), "{name}: open edge {a} – {b}");
    }
    rec
}

#[test]
fn groin_and_cloister_vaults_of_four_webs_meet_along_their_surveyed_groins() {
    // A square bay 6 m across, springing at 4 m, semicircular sections of R 3 m.
    let (r, y0) = (3.0f64, 4.0f64);
    // Groin vault: two barrels crossing. The north and south webs are of the barrel along z,
    // east and west of the one along x; each runs from its wall's arch (v = 0) to the groins.
    let groin: Vec<Web> = vec![
        (
            "VAULT_N_IN",
            Box::new(move |s: f64, v: f64| {
                let (x, y) = (-r * (PI * s).cos(), y0 + r * (PI * s).sin());
                DVec3::new(x, y, -r + v * (r - x.abs()))
            }),
        ),
        (
            "VAULT_E_IN",
            Box::new(move |s: f64, v: f64| {
                let (z, y) = (-r * (PI * s).cos(), y0 + r * (PI * s).sin());
                DVec3::new(r - v * (r - z.abs()), y, z)
            }),
        ),
        (
            "VAULT_S_IN",
            Box::new(move |s: f64, v: f64| {
                let (x, y) = (r * (PI * s).cos(), y0 + r * (PI * s).sin());
                DVec3::new(x, y, r - v * (r - x.abs()))
            }),
        ),
        (
            "VAULT_W_IN",
            Box::new(move |s: f64, v: f64| {
                let (z, y) = (r * (PI * s).cos(), y0 + r * (PI * s).sin());
                DVec3::new(-r + v * (r - z.abs()), y, z)
            }),
        ),
    ];
    bay("groin vault", &groin, 81, |p| {
        p.x.abs() > 2.98 || p.z.abs() > 2.98
    });
    // Cloister vault: each web rises from its wall's top (v = 0) to the crown, part of the
    // barrel along its wall, between the two groins over the bay's diagonals.
    let cloister: Vec<Web> = vec![
        (
            "VAULT_N_IN",
            Box::new(move |s: f64, v: f64| {
                let phi = FRAC_PI_2 * v;
                let h = r * phi.cos();
                DVec3::new((2.0 * s - 1.0) * h, y0 + r * phi.sin(), -h)
            }),
        ),
        (
            "VAULT_E_IN",
            Box::new(move |s: f64, v: f64| {
                let phi = FRAC_PI_2 * v;
                let h = r * phi.cos();
                DVec3::new(h, y0 + r * phi.sin(), (2.0 * s - 1.0) * h)
            }),
        ),
        (
            "VAULT_S_IN",
            Box::new(move |s: f64, v: f64| {
                let phi = FRAC_PI_2 * v;
                let h = r * phi.cos();
                DVec3::new((1.0 - 2.0 * s) * h, y0 + r * phi.sin(), h)
            }),
        ),
        (
            "VAULT_W_IN",
            Box::new(move |s: f64, v: f64| {
                let phi = FRAC_PI_2 * v;
                let h = r * phi.cos();
                DVec3::new(-h, y0 + r * phi.sin(), (1.0 - 2.0 * s) * h)
            }),
        ),
    ];
    bay("cloister vault", &cloister, 82, |p| p.y < y0 as f32 + 0.02);
}

#[test]
fn a_hemispherical_dome_on_its_drum_is_round_all_the_way_and_closed() {
    // A drum of R 5 m, 4 m high, shot every 15° all the way round, under a hemisphere whose
    // springing ring is the drum's top.
    let (drum, dome) = wall_under_dome(("DRUM_IN", "DOME_IN"), TAU, 5.0, 4.0, 9);
    let (f, rec) = rebuild("dome on a drum", &[drum, dome], 91);
    assert!(
        matches!(shape_of(&rec, "DRUM_IN"), FittedShape::Cylinder { radius, .. } if (radius - 5.0).abs() < 0.01),
        "{:?}",
        shape_of(&rec, "DRUM_IN")
    );
    assert!(
        matches!(
            shape_of(&rec, "DOME_IN"),
            FittedShape::Swept {
                kind: SweptKind::Sphere { .. },
                ..
            }
        ),
        "{:?}",
        shape_of(&rec, "DOME_IN")
    );
    assert_within_targets("dome on a drum", &f);
    // Round all the way, no seam: the only open edges are the drum's foot.
    let open = open_edges(&rec);
    assert!(!open.is_empty());
    for [a, b] in open {
        assert!(a.y.abs() < 0.02 && b.y.abs() < 0.02, "open edge {a} – {b}");
    }
}

#[test]
fn a_stepped_gable_traced_round_keeps_its_door_cut_into_its_foot() {
    // A wall 8 m long whose left half stands 3 m high and right half 6 m: its outline traced
    // (concave at the step), a door 1.2 × 2.2 m in its foot.
    let plan = [
        (0.0, 0.0),
        (8.0, 0.0),
        (8.0, 6.0),
        (4.0, 6.0),
        (4.0, 3.0),
        (0.0, 3.0),
    ];
    let mut rng = Rng::new(101);
    let g = georef();
    let mut points = Vec::new();
    let mut shoot = |u: f64, v: f64, code: &str, points: &mut Vec<SurveyPoint>| {
        let p = DVec3::new(u, v, -2.0)
            + DVec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian()) * NOISE;
        points.push(SurveyPoint {
            id: format!("W{}", points.len()),
            position: g.to_crs_f64(p),
            code: code.to_owned(),
        });
    };
    for (u, v) in along(&plan, 4, true) {
        shoot(u, v, "WALL_G_IN/OUTLINE", &mut points);
    }
    for (u, v) in [(1.0, 1.5), (7.2, 1.5), (6.0, 4.5), (1.5, 2.5)] {
        shoot(u, v, "WALL_G_IN", &mut points);
    }
    for (u, v) in [(5.0, 0.0), (5.0, 2.2), (6.2, 2.2), (6.2, 0.0)] {
        shoot(u, v, "WALL_G_IN/DOOR", &mut points);
    }
    let rec = rebuilt("stepped gable", &points);
    let wall = &rec.nodes.iter().find(|n| n.name == "wall_g").unwrap().mesh;
    let area = area(wall);
    // 8 × 3 + 4 × 3 less the door's 1.2 × 2.2.
    assert!((area - (36.0 - 2.64)).abs() < 0.15, "wall {area} m²");
}
