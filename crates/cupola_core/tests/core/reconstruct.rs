//! Survey reconstruction: the bundled hall rebuilt from its survey against the procedural
//! truth, and synthetic surveys with known answers.

use super::root;
use cupola_core::generate::Rng;
use cupola_core::generate::{self, arsenal};
use cupola_core::geometry::Mesh;
use cupola_core::geometry::deviation;
use cupola_core::geometry::{Bvh, Ray};
use cupola_core::georef::{Enh, Georef};
use cupola_core::io::gltf;
use cupola_core::progress::Progress;
use cupola_core::survey::reconstruct::{
    FittedShape, ReconstructError, ReconstructOptions, Reconstruction, reconstruct,
};
use cupola_core::survey::{self, SurveyPoint};
use glam::{DVec3, Vec3};
use std::collections::HashMap;

/// Exactly `levels` of subdivision, whatever the facets.
fn options(levels: u32) -> ReconstructOptions {
    ReconstructOptions {
        subdivide: levels,
        facet_tolerance_m: None,
        ..ReconstructOptions::default()
    }
}

fn run(points: &[SurveyPoint], levels: u32) -> Result<Reconstruction, ReconstructError> {
    reconstruct(
        points,
        &Georef::local(),
        &options(levels),
        &Progress::default(),
    )
}

/// A survey point at local (x east, y up, z south) coordinates, in the local frame's CRS.
fn shot(id: usize, p: DVec3, code: &str) -> SurveyPoint {
    SurveyPoint {
        id: format!("S{id}"),
        position: Georef::local().to_crs_f64(p),
        code: code.to_owned(),
    }
}

fn node<'a>(rec: &'a Reconstruction, name: &str) -> &'a Mesh {
    &rec.nodes
        .iter()
        .find(|n| n.name == name)
        .unwrap_or_else(|| panic!("no node {name}"))
        .mesh
}

/// The area of `mesh`, m² (the surveyed corpus uses it too).
pub(super) fn area(mesh: &Mesh) -> f64 {
    (0..mesh.triangle_count())
        .map(|t| {
            let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
            0.5 * (b - a).cross(c - a).length()
        })
        .sum()
}

#[test]
fn the_bundled_hall_is_rebuilt_from_its_survey_within_a_centimetre() {
    let survey = survey::read_csv(&root().join("assets/neoria/survey.csv")).unwrap();
    let georef = generate::neoria_georef();
    let rec = reconstruct(
        &survey,
        &georef,
        &options(arsenal::MODEL_SUBDIVISION),
        &Progress::default(),
    )
    .unwrap();
    assert_eq!(rec.points_used, survey.len(), "{:?}", rec.left_out);
    assert!(
        rec.warnings.is_empty() && rec.merged.is_empty(),
        "{:?}",
        rec.warnings
    );
    for s in &rec.surfaces {
        match (s.surface.starts_with("VAULT"), s.shape) {
            (true, FittedShape::Cylinder { radius, rms, .. }) => {
                let r = if s.surface.ends_with("_IN") { 5.0 } else { 6.0 };
                assert!((radius - r).abs() < 0.003 && rms < 0.004, "{s:?}");
            }
            (false, FittedShape::Plane { rms, .. }) => assert!(rms < 0.004, "{s:?}"),
            _ => panic!("{} was fitted as {:?}", s.surface, s.shape),
        }
    }
    // Against the procedural truth (today: no restorations): the README's figures.
    let bvh =
        cupola_core::survey::reconstruct::truth_today(&root().join("assets/neoria/hall_truth.glb"))
            .unwrap();
    let meshes: Vec<&Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
    let d = deviation(&meshes, &bvh, 0.1, 1.0);
    assert!(d.rms <= 0.01, "{d:?}");
    assert!(
        d.rms <= 0.003 && d.max < 0.03,
        "the README says 1.7 mm / 14.8 mm: {d:?}"
    );
    for n in &rec.nodes {
        let d = deviation(&[&n.mesh], &bvh, 0.1, 1.0);
        assert!(d.rms < 0.006, "{}: {d:?}", n.name);
    }
    // The shipped model's surveyed nodes are this reconstruction (lightmap UVs apart).
    let shipped = gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let wall = shipped.iter().find(|m| m.name == "wall_east").unwrap();
    assert_eq!(wall.mesh.positions, node(&rec, "wall_east").positions);
}

#[test]
fn the_hall_is_closed_where_its_surfaces_meet() {
    let survey = survey::read_csv(&root().join("assets/neoria/survey.csv")).unwrap();
    let rec = reconstruct(
        &survey,
        &generate::neoria_georef(),
        &options(2),
        &Progress::default(),
    )
    .unwrap();
    // Weld every node exactly (shared points are one vertex) and count edges used once.
    let mut all = Mesh::default();
    for n in &rec.nodes {
        all.append(&n.mesh);
    }
    let (welded, _) = all.welded(1e-6);
    let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
    for t in welded.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *uses.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let open: Vec<(Vec3, Vec3)> = uses
        .iter()
        .filter(|(_, n)| **n == 1)
        .map(|((a, b), _)| (welded.positions[*a as usize], welded.positions[*b as usize]))
        .collect();
    assert!(!open.is_empty());
    // Only the outer faces' feet on the quay are open: walls, gables, vault, floor, reveals
    // and the collapse's edge all meet without a crack.
    for (a, b) in &open {
        for p in [a, b] {
            let outside = p.x.abs() > 5.9 || p.z < -50.9 || p.z > 0.9;
            assert!(p.y.abs() < 0.02 && outside, "open edge {a} – {b}");
        }
    }
    assert!(uses.values().all(|n| *n <= 2), "an edge has three faces");
}

#[test]
fn the_rebuilt_crown_closes_the_vault_s_hole_without_a_crack() {
    // Built as the shipped model is, and as shipped: the crown's outline is the hole's own,
    // edge for edge and bit for bit, in both shells, so neither the rasteriser nor a ray
    // finds a gap between them (a crown drawn on the design's outline left slivers open,
    // and the sun showed through them in dotted lines).
    let survey = survey::read_csv(&root().join("assets/neoria/survey.csv")).unwrap();
    let (parts, _) = arsenal::model(
        &arsenal::HallSpec::default(),
        &survey,
        &generate::neoria_georef(),
    )
    .unwrap();
    let part = |name: &str| &parts.iter().find(|p| p.name == name).unwrap().mesh;
    let shipped = gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let node = |name: &str| &shipped.iter().find(|m| m.name == name).unwrap().mesh;
    type Key = [u32; 3];
    let boundary = |m: &Mesh| {
        let key = |i: u32| m.positions[i as usize].to_array().map(f32::to_bits);
        let mut uses: HashMap<(Key, Key), u32> = HashMap::new();
        for t in m.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *uses.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        uses.into_iter()
            .filter(|(_, n)| *n == 1)
            .map(|(e, _)| e)
            .collect::<std::collections::HashSet<_>>()
    };
    for (crown, vault) in [
        (part("restoration_vault_crown"), part("vault")),
        (node("restoration_vault_crown"), node("vault")),
    ] {
        let (c, v) = (boundary(crown), boundary(vault));
        // Two outlines (intrados and extrados) of the ragged hole.
        assert!(c.len() >= 16, "{} edges round the crown", c.len());
        let open: Vec<_> = c.difference(&v).collect();
        assert!(
            open.is_empty(),
            "crown edges the vault does not share: {open:?}"
        );
        // And the crown covers the hole: no vault edge round it is left unmatched.
        let on_crown: std::collections::HashSet<Key> = crown
            .positions
            .iter()
            .map(|p| p.to_array().map(f32::to_bits))
            .collect();
        let unmatched = v
            .iter()
            .filter(|e| on_crown.contains(&e.0) && on_crown.contains(&e.1) && !c.contains(e))
            .count();
        assert_eq!(unmatched, 0);
    }
    assert_eq!(part("vault").positions, node("vault").positions);
}

/// A 6 × 4 m wall in the plane x = 2 (facing −x, inside), its outline every metre and a
/// 1.5 × 1.5 m window, noise-free.
fn wall_with_window(tilt: f64) -> Vec<SurveyPoint> {
    let mut pts = Vec::new();
    let at = |u: f64, v: f64| DVec3::new(2.0 + tilt * v, v, -u);
    for i in 0..=6 {
        pts.push((at(i as f64, 0.0), "WALL_A_IN"));
        pts.push((at(i as f64, 4.0), "WALL_A_IN"));
    }
    for j in 1..4 {
        pts.push((at(0.0, j as f64), "WALL_A_IN"));
        pts.push((at(6.0, j as f64), "WALL_A_IN"));
    }
    for (u, v) in [(2.0, 1.5), (3.5, 1.5), (3.5, 3.0), (2.0, 3.0)] {
        pts.push((at(u, v), "WALL_A_IN/WINDOW_1"));
    }
    pts.push((DVec3::new(-3.0, 2.0, -3.0), "MARK")); // a point inside the room, not a surface
    pts.into_iter()
        .enumerate()
        .map(|(i, (p, c))| shot(i, p, c))
        .collect()
}

#[test]
fn a_planar_wall_with_a_window_is_reconstructed_exactly() {
    let survey = wall_with_window(0.0);
    for levels in [0, 2] {
        let rec = run(&survey, levels).unwrap();
        let wall = node(&rec, "wall_a");
        assert!(
            (area(wall) - (24.0 - 2.25)).abs() < 1e-4,
            "area {}",
            area(wall)
        );
        // Flat: every vertex on the plane; facing the inside (−x, towards the mark).
        assert!(wall.positions.iter().all(|p| (p.x - 2.0).abs() < 1e-6));
        assert!(
            wall.normals
                .iter()
                .all(|n| (*n - Vec3::NEG_X).length() < 1e-6)
        );
        let bvh = Bvh::build(&[wall]);
        let through =
            |u: f32, v: f32| bvh.cast(&Ray::new(Vec3::new(0.0, v, -u), Vec3::X), 0.0, 10.0);
        assert!(through(2.75, 2.25).is_none(), "the window is closed");
        assert!(through(1.0, 2.25).is_some() && through(5.0, 0.5).is_some());
        // Every surveyed point is a vertex, bit for bit.
        for p in survey.iter().filter(|p| p.code.starts_with("WALL")) {
            let local = Georef::local().to_local(p.position);
            assert!(wall.positions.contains(&local), "{} is not a vertex", p.id);
        }
        assert_eq!(rec.points_used, survey.len() - 1);
        assert_eq!(rec.left_out.len(), 1, "{:?}", rec.left_out);
        assert!(rec.left_out[0].reason.contains("MARK"));
        // One face only: no reveal, and nothing to warn of (no other face named).
        assert!(rec.reveals.is_empty());
        // UV0 in metres, level courses: u along the wall, v up.
        let k = wall.positions.iter().position(|p| p.y == 4.0).unwrap();
        let k0 = wall.positions.iter().position(|p| p.y == 0.0).unwrap();
        assert!(((wall.uv0[k0].y - wall.uv0[k].y) - 4.0).abs() < 1e-4);
    }
}

#[test]
fn subdivision_keeps_every_measured_vertex_and_the_surface() {
    // A wall whose points are off its plane by millimetres: the TIN is not flat.
    let mut rng = Rng::new(7);
    let mut survey = wall_with_window(0.1);
    for p in &mut survey {
        p.position.e += 0.004 * (rng.unit() - 0.5);
    }
    let coarse = run(&survey, 0).unwrap();
    let fine = run(&survey, 3).unwrap();
    let (c, f) = (node(&coarse, "wall_a"), node(&fine, "wall_a"));
    assert_eq!(f.triangle_count(), 64 * c.triangle_count());
    for p in &c.positions {
        assert!(f.positions.contains(p), "{p} moved");
    }
    assert!((area(f) - area(c)).abs() < 1e-4 * area(c));
    let bvh = Bvh::build(&[c]);
    let d = deviation(&[f], &bvh, 0.05, 1.0);
    assert!(d.max < 1e-5, "the surface changed: {d:?}");
}

#[test]
fn a_vault_is_triangulated_on_its_cylinder_and_rounds_out_when_subdivided() {
    // Half a barrel vault of radius 5 m over 20 m, sections every 5 m, every 15°.
    let mut pts = Vec::new();
    let mut rng = Rng::new(11);
    for s in 0..=4 {
        for k in 0..=12 {
            let psi = std::f64::consts::PI * k as f64 / 12.0;
            let r = 5.0 + 0.002 * rng.gaussian();
            pts.push(DVec3::new(
                r * psi.cos(),
                7.0 + r * psi.sin(),
                -5.0 * s as f64,
            ));
        }
    }
    let survey: Vec<SurveyPoint> = pts
        .iter()
        .enumerate()
        .map(|(i, p)| shot(i, *p, "VAULT_IN"))
        .collect();
    let off_cylinder = |m: &Mesh| {
        let (mut worst, mut s2, mut n) = (0.0f64, 0.0, 0);
        for t in 0..m.triangle_count() {
            let [a, b, c] = m.triangle(t).map(|p| p.as_dvec3());
            let q = (a + b + c) / 3.0;
            let d = ((q.x).hypot(q.y - 7.0) - 5.0).abs();
            worst = worst.max(d);
            s2 += d * d;
            n += 1;
        }
        (worst, (s2 / n as f64).sqrt())
    };
    let coarse = run(&survey, 0).unwrap();
    let fine = run(&survey, 2).unwrap();
    assert!(
        matches!(coarse.surfaces[0].shape, FittedShape::Cylinder { radius, .. } if (radius - 5.0).abs() < 0.003)
    );
    let (c, f) = (
        off_cylinder(node(&coarse, "vault")),
        off_cylinder(node(&fine, "vault")),
    );
    // A 15° chord strays 43 mm from the arch at its middle; subdivided on the cylinder, a few.
    assert!(c.0 > 0.02, "{c:?}");
    assert!(f.0 < 0.008 && f.1 < 0.004, "{f:?}");
    // It faces the inside: towards the axis.
    let v = node(&fine, "vault");
    for (p, n) in v.positions.iter().zip(&v.normals) {
        let to_axis = Vec3::new(-p.x, 7.0 - p.y, 0.0).normalize();
        assert!(n.dot(to_axis) > 0.99, "normal {n} at {p}");
    }
}

#[test]
fn an_opening_on_both_faces_gets_its_reveal_and_corners_join_walls() {
    // A 1 m thick wall (inside x = 2, outside x = 3) with a window on both faces, and a second
    // wall meeting it at a corner whose points are shot once for both.
    let mut pts = Vec::new();
    for (x, face) in [(2.0, "IN"), (3.0, "OUT")] {
        let code = format!("WALL_A_{face}");
        for (u, v) in [(0.0, 0.0), (6.0, 0.0), (6.0, 4.0), (0.0, 4.0)] {
            let code = if u == 0.0 && face == "IN" {
                format!("{code}+WALL_B_IN")
            } else {
                code.clone()
            };
            pts.push((DVec3::new(x, v, -u), code));
        }
        for (u, v) in [(2.0, 1.5), (3.5, 1.5), (3.5, 3.0), (2.0, 3.0)] {
            pts.push((DVec3::new(x, v, -u), format!("{code}/WINDOW_1")));
        }
    }
    for (x, v) in [(-4.0, 0.0), (-4.0, 4.0)] {
        pts.push((DVec3::new(x, v, 0.0), "WALL_B_IN".to_owned()));
    }
    let survey: Vec<SurveyPoint> = pts
        .iter()
        .enumerate()
        .map(|(i, (p, c))| shot(i, *p, c))
        .collect();
    let rec = run(&survey, 1).unwrap();
    assert_eq!(rec.reveals, ["window_1"]);
    let reveal = node(&rec, "window_1");
    // Jambs, head and sill: (1.5 + 1.5) × 2 m² of reveal, 1 m deep.
    assert!(
        (area(reveal) - 6.0).abs() < 1e-4,
        "reveal area {}",
        area(reveal)
    );
    // Its normals face into the opening.
    for (p, n) in reveal.positions.iter().zip(&reveal.normals) {
        let centre = Vec3::new(p.x, 2.25, -2.75);
        assert!(n.dot((centre - *p).normalize()) > 0.6, "{n} at {p}");
    }
    // Both walls share the corner's two points.
    let (a, b) = (node(&rec, "wall_a"), node(&rec, "wall_b"));
    let shared = a
        .positions
        .iter()
        .filter(|p| b.positions.contains(p))
        .count();
    assert!(
        shared >= 3,
        "{shared} shared vertices (two points and their midpoint)"
    );
}

#[test]
fn bad_surveys_are_refused_with_their_reason() {
    assert!(matches!(
        run(&[shot(0, DVec3::ZERO, "note")], 0),
        Err(ReconstructError::NoSurfaces(1))
    ));
    // Three points on a line: nothing to build, and it says which surface.
    let line: Vec<SurveyPoint> = (0..3)
        .map(|i| shot(i, DVec3::new(i as f64, 0.0, 0.0), "WALL_X_IN"))
        .collect();
    let e = run(&line, 0).unwrap_err().to_string();
    assert!(e.contains("WALL_X_IN") && e.contains("no area"), "{e}");
    // An outline shot out of order crosses itself: named by the two points of the edge.
    let mut survey = wall_with_window(0.0);
    let n = survey.len();
    survey.swap(n - 4, n - 3);
    let e = run(&survey, 0).unwrap_err().to_string();
    assert!(
        e.contains("WALL_A_IN") && e.contains("WINDOW_1") && e.contains("crosses"),
        "{e}"
    );
}

#[test]
fn random_and_degenerate_surveys_never_panic_and_keep_every_point() {
    let mut rng = Rng::new(2026);
    let mut built = 0;
    for case in 0..300 {
        let n = (rng.unit() * 40.0) as usize;
        let kind = case % 5;
        let mut pts: Vec<DVec3> = Vec::new();
        let normal =
            DVec3::new(rng.unit() - 0.5, rng.unit() - 0.5, rng.unit() - 0.5).normalize_or(DVec3::X);
        let u = normal.any_orthonormal_vector();
        let v = normal.cross(u);
        for k in 0..n {
            let (a, b) = (rng.unit() * 10.0, rng.unit() * 10.0);
            let p = match kind {
                0 => u * a + v * b, // a plane
                1 => u * a,         // collinear
                2 => pts
                    .last()
                    .copied()
                    .filter(|_| k % 3 == 0)
                    .unwrap_or(u * a + v * b), // duplicates
                3 => DVec3::new(a, b, rng.unit() * 10.0), // a cloud
                _ => u * (k % 3) as f64 + v * ((k % 3) / 2) as f64 * 0.5, // three points again and again
            };
            pts.push(p);
        }
        if case % 7 == 0 {
            pts.truncate(3);
        }
        let survey: Vec<SurveyPoint> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let code = if i % 9 == 4 {
                    "WALL_R_IN/HOLE"
                } else {
                    "WALL_R_IN"
                };
                shot(i, *p, code)
            })
            .collect();
        let rec = match run(&survey, (case % 3) as u32) {
            Ok(r) => r,
            Err(
                ReconstructError::NothingBuilt(_)
                | ReconstructError::Surface { .. }
                | ReconstructError::NoSurfaces(0),
            ) => continue,
            Err(e) => panic!("case {case}: {e}"),
        };
        built += 1;
        let mesh = node(&rec, "wall_r");
        for t in 0..mesh.triangle_count() {
            let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
            assert!(
                (b - a).cross(c - a).length() > 1e-9,
                "case {case}: a degenerate triangle"
            );
        }
        let accounted = |p: &SurveyPoint| {
            let local = Georef::local().to_local(p.position);
            mesh.positions.contains(&local)
                || rec.left_out.iter().any(|l| l.id == p.id)
                || rec.merged.iter().any(|(m, _)| m == &p.id)
        };
        for p in &survey {
            assert!(
                accounted(p),
                "case {case}: {} is neither a vertex nor accounted for",
                p.id
            );
        }
    }
    // Most cases build something: the checks above were not vacuous.
    assert!(built > 100, "only {built} of 300 cases built a model");
}

#[test]
fn georeferenced_points_keep_their_millimetres() {
    // The same wall at E ≈ 502 000, N ≈ 3 929 000: read in f64, written relative to the origin.
    let origin = Enh::new(502_130.0, 3_929_240.0, 0.6);
    let g = Georef {
        crs: "GGRS87".into(),
        origin,
    };
    let survey: Vec<SurveyPoint> = wall_with_window(0.0)
        .into_iter()
        .map(|mut p| {
            p.position = Enh::new(
                p.position.e + origin.e + 0.0004,
                p.position.n + origin.n,
                p.position.h + origin.h,
            );
            p
        })
        .collect();
    let rec = reconstruct(&survey, &g, &options(0), &Progress::default()).unwrap();
    let wall = node(&rec, "wall_a");
    assert!(
        wall.positions.iter().all(|p| (p.x - 2.0004).abs() < 1e-6),
        "{:?}",
        wall.positions[0]
    );
}

#[test]
fn a_wall_of_three_points_is_one_triangle_at_any_level() {
    let survey: Vec<SurveyPoint> = [(0.0, 0.0), (3.0, 0.0), (1.0, 2.0)]
        .iter()
        .enumerate()
        .map(|(i, &(u, v))| shot(i, DVec3::new(u, v, 0.0), "WALL_T_OUT"))
        .collect();
    for levels in 0..4 {
        let rec = run(&survey, levels).unwrap();
        let m = node(&rec, "wall_t");
        assert_eq!(m.triangle_count(), 4usize.pow(levels));
        assert!((area(m) - 3.0).abs() < 1e-9);
        assert_eq!(rec.points_used, 3);
    }
}
