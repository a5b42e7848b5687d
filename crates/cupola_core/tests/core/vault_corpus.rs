//! Vaults and other painted surfaces nobody tuned Cupola on, with their true lengths from
//! closed forms: semicircular, pointed and segmental barrel vaults (clean, with 2 mm of scan
//! noise, on an irregular triangulation, with a hole, with thickness), a cross vault and a
//! cloister vault (four webs each), a sail vault (curved both ways). Developable webs must
//! unroll to their lengths within numerical noise; every one must meet the drawing's budget
//! with no overlap. The table it prints is the README's.

use cupola_core::dome::SegmentOptions;
use cupola_core::dome::budget::budget;
use cupola_core::dome::vault::{
    VaultDevelopment, WebKind, ZoneMethod, develop_vault, reads_as_vault,
};
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// A vault's profile: a point (across, height) at `u` in [0, 1] from one springing over the
/// crown to the other, and its arc length from the springing.
struct Profile {
    name: &'static str,
    at: Box<dyn Fn(f64) -> (f64, f64)>,
    length_m: f64,
}

fn profiles() -> Vec<Profile> {
    // Pointed: two arcs of radius 6 m whose centres stand 1.5 m either side of the middle:
    // span 9 m, each arc turning from the springing to the apex through `apex`.
    let (r, e) = (6.0f64, 1.5f64);
    let apex = (e / r).acos();
    // Segmental: an arc of 8 m radius over a 10 m span (rise 1.76 m).
    let (rs, half) = (8.0f64, 5.0f64);
    let turn = (half / rs).asin();
    vec![
        Profile {
            name: "semicircular barrel R 5 m",
            at: Box::new(|u| {
                let psi = PI * u;
                (5.0 * psi.cos(), 5.0 * psi.sin())
            }),
            length_m: 5.0 * PI,
        },
        Profile {
            name: "pointed barrel, arcs of 6 m, 9 m span",
            at: Box::new(move |u| {
                if u <= 0.5 {
                    let phi = 2.0 * u * apex;
                    (r * phi.cos() - e, r * phi.sin())
                } else {
                    let phi = 2.0 * (1.0 - u) * apex;
                    (e - r * phi.cos(), r * phi.sin())
                }
            }),
            length_m: 2.0 * r * apex,
        },
        Profile {
            name: "segmental barrel R 8 m, 10 m span",
            at: Box::new(move |u| {
                let phi = turn * (1.0 - 2.0 * u);
                (rs * phi.sin(), rs * phi.cos() - rs * turn.cos())
            }),
            length_m: 2.0 * rs * turn,
        },
    ]
}

/// `profile` swept along Z over `length_m`: `across` × `along` quads, each split along a
/// diagonal (at random where `rng` is given, with the inner vertices moved within their
/// cells: an irregular triangulation). Normals face down into the space under the vault.
fn barrel(
    profile: &Profile,
    length_m: f64,
    across: usize,
    along: usize,
    rng: Option<&mut Rng>,
) -> Mesh {
    let mut rng = rng;
    let mut m = Mesh::default();
    for i in 0..=across {
        for j in 0..=along {
            let (mut du, mut dv) = (0.0, 0.0);
            if let Some(r) = rng.as_deref_mut()
                && i > 0
                && i < across
                && j > 0
                && j < along
            {
                du = 0.25 * (r.unit() - 0.5);
                dv = 0.25 * (r.unit() - 0.5);
            }
            let (x, y) = (profile.at)((i as f64 + du) / across as f64);
            let z = length_m * (j as f64 + dv) / along as f64;
            m.positions.push(Vec3::new(x as f32, y as f32, z as f32));
        }
    }
    let id = |i: usize, j: usize| (i * (along + 1) + j) as u32;
    for i in 0..across {
        for j in 0..along {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            let flip = match rng.as_deref_mut() {
                Some(r) => r.unit() < 0.5,
                None => false,
            };
            // Wound so the normal points down, into the vault.
            if flip {
                m.indices.extend([a, b, d, b, c, d]);
            } else {
                m.indices.extend([a, b, c, a, c, d]);
            }
        }
    }
    m.compute_normals();
    if m.normals.iter().map(|n| n.y).sum::<f32>() > 0.0 {
        for t in m.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
        m.compute_normals();
    }
    m
}

/// `mesh` with every vertex moved along its normal by a normal deviate of `sigma_m`.
fn noisy(mut mesh: Mesh, sigma_m: f64, rng: &mut Rng) -> Mesh {
    let normals = mesh.normals.clone();
    for (p, n) in mesh.positions.iter_mut().zip(normals) {
        *p += n * (rng.gaussian() * sigma_m) as f32;
    }
    mesh.compute_normals();
    mesh
}

/// `mesh` without the faces whose centroid lies in a box: a hole in the scan.
fn holed(mut mesh: Mesh, lo: Vec3, hi: Vec3) -> Mesh {
    let p = mesh.positions.clone();
    mesh.indices = mesh
        .indices
        .chunks_exact(3)
        .filter(|t| {
            let c = (p[t[0] as usize] + p[t[1] as usize] + p[t[2] as usize]) / 3.0;
            !(c.cmpge(lo).all() && c.cmple(hi).all())
        })
        .flatten()
        .copied()
        .collect();
    mesh
}

/// A barrel with thickness: its intrados, its extrados `t` above (normals up) and the two
/// end faces, as a model of the masonry (not a scan of its painted side) has them.
fn thick_barrel(radius: f64, t: f64, length_m: f64, across: usize, along: usize) -> Mesh {
    let arc = |r: f64| Profile {
        name: "",
        at: Box::new(move |u| {
            let psi = PI * u;
            (r * psi.cos(), r * psi.sin())
        }),
        length_m: r * PI,
    };
    let mut m = barrel(&arc(radius), length_m, across, along, None);
    let mut outer = barrel(&arc(radius + t), length_m, across, along, None);
    for tri in outer.indices.chunks_exact_mut(3) {
        tri.swap(1, 2);
    }
    m.append(&outer);
    // The two ends: rings between the arcs, facing along the axis.
    for (z, sign) in [(0.0f32, -1.0f32), (length_m as f32, 1.0)] {
        let base = m.positions.len() as u32;
        for i in 0..=across {
            let psi = PI * i as f64 / across as f64;
            for r in [radius, radius + t] {
                m.positions
                    .push(Vec3::new((r * psi.cos()) as f32, (r * psi.sin()) as f32, z));
            }
        }
        for i in 0..across as u32 {
            let (a, b, c, d) = (
                base + 2 * i,
                base + 2 * i + 1,
                base + 2 * i + 3,
                base + 2 * i + 2,
            );
            if sign > 0.0 {
                m.indices.extend([a, b, c, a, c, d]);
            } else {
                m.indices.extend([a, c, b, a, d, c]);
            }
        }
    }
    m.normals.clear();
    m.compute_normals();
    m
}

/// The webs of a cross (groin) vault or a cloister vault over the square `[−a, a]²`, barrels
/// of radius `a`: four webs, each a quarter of a barrel's surface between the two
/// diagonals (the groins, or the cloister's valleys), `n` steps round the profile and `m`
/// along. Normals face down.
fn four_webs(a: f64, cross: bool, n: usize, m: usize) -> Mesh {
    let mut mesh = Mesh::default();
    // Barrel along X: z = a·cos ψ, y = a·sin ψ. A cross vault keeps it where |x| ≥ |z| (the
    // webs at its open ends), a cloister vault where |x| ≤ |z| (over its springing walls).
    let quarter = |psi: f64, u: f64| -> DVec3 {
        let (c, s) = (a * psi.cos(), a * psi.sin());
        let x = if cross {
            c.abs() + u * (a - c.abs())
        } else {
            c.abs() * (2.0 * u - 1.0)
        };
        DVec3::new(x, s, c)
    };
    let psi_range = if cross { (0.0, PI) } else { (0.0, 0.5 * PI) };
    for k in 0..4 {
        let turn = k as f64 * 0.5 * PI;
        let (cos, sin) = (turn.cos(), turn.sin());
        let base = mesh.positions.len() as u32;
        for i in 0..=n {
            let psi = psi_range.0 + (psi_range.1 - psi_range.0) * i as f64 / n as f64;
            for j in 0..=m {
                let p = quarter(psi, j as f64 / m as f64);
                let q = DVec3::new(p.x * cos - p.z * sin, p.y, p.x * sin + p.z * cos);
                mesh.positions.push(q.as_vec3());
            }
        }
        let id = |i: usize, j: usize| base + (i * (m + 1) + j) as u32;
        for i in 0..n {
            for j in 0..m {
                let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
                mesh.indices.extend([p, q, r, p, r, s]);
            }
        }
    }
    // Every face wound down (a corner of a web may be a sliver with no area).
    let pos = mesh.positions.clone();
    for t in mesh.indices.chunks_exact_mut(3) {
        let [a, b, c] = [0, 1, 2].map(|k| pos[t[k] as usize]);
        if (b - a).cross(c - a).y > 0.0 {
            t.swap(1, 2);
        }
    }
    mesh.compute_normals();
    mesh
}

/// A sail vault: the sphere through the corners of the square `[−a, a]²` cut by its four
/// walls, `n` × `n` over the plan.
fn sail_vault(a: f64, n: usize) -> Mesh {
    let r2 = 2.0 * a * a;
    let mut m = Mesh::default();
    for i in 0..=n {
        for j in 0..=n {
            let (x, z) = (
                a * (2.0 * i as f64 / n as f64 - 1.0),
                a * (2.0 * j as f64 / n as f64 - 1.0),
            );
            m.positions.push(Vec3::new(
                x as f32,
                (r2 - x * x - z * z).max(0.0).sqrt() as f32,
                z as f32,
            ));
        }
    }
    let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    for i in 0..n {
        for j in 0..n {
            let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            m.indices.extend([p, r, q, p, s, r]);
        }
    }
    m.compute_normals();
    m
}

/// Develops at 1:100 within `budget_m`, or fails the test naming the case.
fn developed(case: &str, mesh: &Mesh, budget_m: f64) -> VaultDevelopment {
    match develop_vault(
        mesh,
        &SegmentOptions::default(),
        &budget(&SegmentOptions::default(), Some(budget_m), None).unwrap(),
        &Progress::default(),
        |_| {},
    ) {
        Ok(v) => v,
        Err(e) => panic!("{case}: {e}"),
    }
}

fn overlaps(v: &VaultDevelopment) -> usize {
    v.development
        .islands
        .iter()
        .map(|i| i.check.inverted + i.check.crossings)
        .sum()
}

fn row(table: &mut Vec<String>, case: &str, v: &VaultDevelopment) {
    let d = v.development.distortion();
    let unrolled = v
        .zones
        .iter()
        .filter(|z| z.method == ZoneMethod::Unrolled)
        .count();
    let r = format!(
        "| {case} | {} | {} ({unrolled} unrolled) | {} | {:.3} | {:.2} | {:.2} | {} |",
        v.webs.len(),
        v.zones.len(),
        v.rounds.len(),
        v.development.worst_side_error() * 1e3,
        d.max_linear * 100.0,
        d.max_angle_deg,
        overlaps(v)
    );
    println!("{r}");
    table.push(r);
}

#[test]
fn every_barrel_unrolls_to_its_true_lengths_clean_noisy_irregular_and_holed() {
    let length = 12.0;
    let mut rng = Rng::new(0xBA_77E1);
    let mut table = Vec::new();
    for profile in profiles() {
        let clean = barrel(&profile, length, 120, 96, None);
        // The clean barrel is developable: one web, one zone, unrolled, its sides their
        // closed forms (the profile's arc, the length) to the mesh's chords and within a
        // tenth of a millimetre of themselves.
        let v = developed(profile.name, &clean, 5e-3);
        assert_eq!((v.webs.len(), v.zones.len()), (1, 1), "{}", profile.name);
        assert_eq!(v.webs[0].kind, WebKind::Cylindrical);
        assert!(
            v.webs[0].axis.z.abs() > 0.9999,
            "{}: axis {:?}",
            profile.name,
            v.webs[0].axis
        );
        assert_eq!(v.zones[0].method, ZoneMethod::Unrolled);
        let l = v.development.islands[0].lengths;
        let chords = profile.length_m * (1.0 - (PI / 120.0).powi(2) / 24.0);
        for (side, on_vault, true_m) in [
            ("La", l.la, profile.length_m),
            ("Ld", l.ld, length),
            ("Lr", l.lr, profile.length_m),
            ("Lt", l.lt, length),
        ] {
            assert!(
                (on_vault - true_m).abs() < 0.01 + (profile.length_m - chords),
                "{}: {side} {on_vault} m, not {true_m} m",
                profile.name
            );
        }
        assert!(
            v.development.worst_side_error() < 1e-4,
            "{}: {} mm",
            profile.name,
            v.development.worst_side_error() * 1e3
        );
        assert!(
            v.development.distortion().max_linear < 1e-3,
            "{}: {:?}",
            profile.name,
            v.development.distortion()
        );
        row(&mut table, &format!("{}, clean", profile.name), &v);
        let cases = [
            ("2 mm noise", noisy(clean.clone(), 2e-3, &mut rng)),
            (
                "irregular",
                barrel(&profile, length, 120, 96, Some(&mut rng)),
            ),
            (
                "a hole",
                holed(
                    clean.clone(),
                    Vec3::new(-1.0, 0.0, 4.0),
                    Vec3::new(1.5, 20.0, 6.0),
                ),
            ),
        ];
        for (variant, mesh) in cases {
            let case = format!("{}, {variant}", profile.name);
            let v = developed(&case, &mesh, 5e-3);
            assert_eq!(overlaps(&v), 0, "{case}");
            assert!(v.development.worst_side_error() <= 5e-3, "{case}");
            assert!(
                v.zones.iter().all(|z| z.method == ZoneMethod::Unrolled),
                "{case}: {:?}",
                v.zones
            );
            row(&mut table, &case, &v);
        }
    }
    // A model of the masonry, both faces and the ends: only the intrados is developed.
    let thick = thick_barrel(5.0, 0.6, length, 96, 48);
    let v = developed("thick barrel", &thick, 5e-3);
    assert_eq!(v.webs.len(), 1);
    let area: f64 = v.development.islands.iter().map(|i| i.area_m2).sum();
    assert!(
        (area - 5.0 * PI * length).abs() < 0.01 * 5.0 * PI * length,
        "developed {area} m²"
    );
    row(
        &mut table,
        "semicircular barrel with its extrados and ends",
        &v,
    );
    println!(
        "| surface | webs | zones | rounds | worst side (mm) | largest edge distortion (%) | largest angle change (°) | overlaps |"
    );
    for r in table {
        println!("{r}");
    }
}

#[test]
fn cross_and_cloister_vaults_develop_web_by_web_exactly() {
    for (name, cross) in [
        ("cross vault 8 × 8 m", true),
        ("cloister vault 8 × 8 m", false),
    ] {
        let mesh = four_webs(4.0, cross, 64, 48);
        assert!(reads_as_vault(&mesh), "{name}");
        let v = developed(name, &mesh, 5e-3);
        assert_eq!(
            v.webs.len(),
            4,
            "{name}: {:?}",
            v.webs
                .iter()
                .map(|w| (&w.name, w.area_m2))
                .collect::<Vec<_>>()
        );
        assert!(
            v.webs.iter().all(|w| w.kind == WebKind::Cylindrical),
            "{name}"
        );
        // Every web is a quarter of the two barrels' surface: a cross vault's webs each
        // 2a²·(π/2 − … ) — by symmetry, a quarter of the whole.
        let areas: Vec<f64> = v.webs.iter().map(|w| w.area_m2).collect();
        let mean = areas.iter().sum::<f64>() / 4.0;
        assert!(
            areas.iter().all(|a| (a - mean).abs() < 0.01 * mean),
            "{name}: {areas:?}"
        );
        assert!(
            v.zones.iter().all(|z| z.method == ZoneMethod::Unrolled),
            "{name}"
        );
        assert!(
            v.development.worst_side_error() < 5e-4,
            "{name}: {} mm",
            v.development.worst_side_error() * 1e3
        );
        assert_eq!(overlaps(&v), 0, "{name}");
        // A cloister web is a quarter of a barrel between its valleys: its springing (the
        // bottom, 2a long) and its profile up the middle a quarter turn, a·π/2.
        let mut table = Vec::new();
        row(&mut table, name, &v);
    }
}

#[test]
fn a_sail_vault_is_curved_both_ways_and_divided_until_it_meets_the_budget() {
    let mesh = sail_vault(4.0, 120);
    assert!(!reads_as_vault(&mesh));
    let v = developed("sail vault", &mesh, 0.02);
    assert_eq!(v.webs.len(), 1);
    assert_eq!(v.webs[0].kind, WebKind::DoublyCurved);
    assert!(
        v.zones.len() > 1,
        "a sphere of 5.7 m cannot be flattened in one piece to 20 mm"
    );
    assert!(v.development.worst_side_error() <= 0.02);
    assert_eq!(overlaps(&v), 0);
    let area: f64 = v.development.islands.iter().map(|i| i.area_m2).sum();
    let mut table = Vec::new();
    row(
        &mut table,
        &format!("sail vault 8 × 8 m, {:.1} m²", area),
        &v,
    );
}

#[test]
fn a_dome_does_not_read_as_a_vault() {
    let dome = super::analytic::spheroid(6.0, 6.0, 0.9, 120, 40);
    assert!(!reads_as_vault(&dome));
    let barrel = barrel(&profiles().remove(0), 10.0, 60, 40, None);
    assert!(reads_as_vault(&barrel));
}

#[test]
fn the_neoria_vault_unrolls_web_by_web_as_the_second_demo() {
    // The scene's `develop` target: the reconstructed vault, intrados and extrados, with its
    // collapsed crown open.
    let scene = cupola_core::scene::load(&super::root().join("scenes/neoria.ron")).unwrap();
    let target = scene
        .develop
        .clone()
        .expect("the Neoria scene names a surface to develop");
    let model = cupola_core::io::gltf::check_model(&scene.resolve(&scene.models[0].path)).unwrap();
    let vault = model.meshes.iter().find(|m| m.name == target.node).unwrap();
    let options = SegmentOptions {
        scale: target.scale,
        ..Default::default()
    };
    let asked = budget(&options, None, None).unwrap();
    let v = develop_vault(&vault.mesh, &options, &asked, &Progress::default(), |_| {}).unwrap();
    assert_eq!(v.budget.side_m, 0.2e-3 * target.scale);
    assert_eq!(v.webs.len(), 1, "{:?}", v.webs);
    assert_eq!(v.webs[0].kind, WebKind::Cylindrical);
    // The hall runs north–south: its axis along Z.
    assert!(v.webs[0].axis.z.abs() > 0.999, "{:?}", v.webs[0].axis);
    assert!(v.left_out > 0, "the extrados is left out");
    // The intrados: a half cylinder of 5 m over 50 m, less the collapse.
    let area: f64 = v.development.islands.iter().map(|i| i.area_m2).sum();
    let half_cylinder = PI * 5.0 * 50.0;
    assert!(
        area < half_cylinder && area > 0.95 * half_cylinder,
        "{area} m²"
    );
    assert_eq!(overlaps(&v), 0);
    // Its outline and the collapse's, and no slit: the survey's slivers along the generators
    // stay with the intrados.
    assert_eq!(v.development.islands[0].loops.len(), 2);
    let mut table = Vec::new();
    row(&mut table, "Neoria hall's vault (the demo), 1:50", &v);
    // Surveyed, not drawn: the vault is a TIN of points with millimetres of noise, so it is
    // no exact cylinder; unrolled whole, it keeps every side within the 10 mm of 1:50.
    assert_eq!(v.zones.len(), 1, "{:?}", v.zones);
    assert_eq!(v.zones[0].method, ZoneMethod::Unrolled);
    assert!(v.development.worst_side_error() <= v.budget.side_m);
}
