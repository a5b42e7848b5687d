//! The quantities of a proposal against inputs with known answers: a breach in a wall closed
//! by a plug, facings laid on walls with and without a back, a cement render taken off, a
//! barrel vault's fallen crown rebuilt (irregularly triangulated), a canopy in the air; and the
//! bundled hall's hotspots.

use super::root;
use super::shapes::{cuboid, patch, rect};
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use cupola_core::restoration::{Quantities, quantities};
use glam::Vec3;
use std::f32::consts::PI;

fn q(proposal: &[&Mesh], kept: &[&Mesh], taken: &[&Mesh]) -> Quantities {
    quantities(proposal, kept, taken, &Progress::default()).unwrap()
}

fn near(got: f64, want: f64, tolerance: f64) -> bool {
    (got - want).abs() <= tolerance
}

/// A wall 6 m long, 0.6 m thick and 4 m high with a breach 1.5 × 2 m through it: a closed
/// solid whose breach has its four reveals.
fn breached_wall(rng: &mut Rng) -> Mesh {
    let mut m = Mesh::default();
    let (t, x, z) = (0.6, Vec3::X, Vec3::Z);
    let y = Vec3::Y * t;
    // Front (y = 0, looking −y) and back (y = t, looking +y), each as four rectangles round
    // the breach (x 2–3.5, z 1–3).
    for (face_y, out) in [(Vec3::ZERO, Vec3::NEG_Y), (y, Vec3::Y)] {
        for (corner, u, v) in [
            (Vec3::ZERO, x * 2.0, z * 4.0),
            (x * 3.5, x * 2.5, z * 4.0),
            (x * 2.0, x * 1.5, z * 1.0),
            (x * 2.0 + z * 3.0, x * 1.5, z * 1.0),
        ] {
            rect(&mut m, face_y + corner, u, v, out, Some(rng));
        }
    }
    // The ends, the foot and the top.
    rect(&mut m, Vec3::ZERO, y, z * 4.0, Vec3::NEG_X, None);
    rect(&mut m, x * 6.0, y, z * 4.0, Vec3::X, None);
    rect(&mut m, Vec3::ZERO, x * 6.0, y, Vec3::NEG_Z, None);
    rect(&mut m, z * 4.0, x * 6.0, y, Vec3::Z, None);
    // The reveals look into the breach.
    rect(&mut m, x * 2.0 + z, y, z * 2.0, Vec3::X, None);
    rect(&mut m, x * 3.5 + z, y, z * 2.0, Vec3::NEG_X, None);
    rect(&mut m, x * 2.0 + z, x * 1.5, y, Vec3::Z, None);
    rect(&mut m, x * 2.0 + z * 3.0, x * 1.5, y, Vec3::NEG_Z, None);
    m
}

#[test]
fn a_breach_closed_by_a_plug_is_new_area_and_the_plug_s_volume() {
    let mut rng = Rng::new(7);
    let wall = breached_wall(&mut rng);
    let mut plug = Mesh::default();
    rect(
        &mut plug,
        Vec3::new(2.0, 0.0, 1.0),
        Vec3::X * 1.5,
        Vec3::Z * 2.0,
        Vec3::NEG_Y,
        Some(&mut rng),
    );
    rect(
        &mut plug,
        Vec3::new(2.0, 0.6, 1.0),
        Vec3::X * 1.5,
        Vec3::Z * 2.0,
        Vec3::Y,
        Some(&mut rng),
    );
    let f = q(&[&plug], &[&wall], &[]);
    // Two faces of 1.5 × 2 m, nothing of today behind them; 1.5 × 2 × 0.6 m³ of masonry.
    assert!(near(f.new_m2, 6.0, 1e-3) && f.over_today_m2 == 0.0, "{f:?}");
    assert!(near(f.added_m3, 1.8, 0.018) && f.removed_m3 < 1e-3, "{f:?}");
    println!("breach: {}", f.summary());
}

#[test]
fn a_facing_lies_over_the_wall_and_adds_the_layer_between_whether_the_wall_has_a_back_or_not() {
    let solid = cuboid(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(5.0, 0.8, 4.0));
    let mut sheet = Mesh::default();
    rect(
        &mut sheet,
        Vec3::new(-1.0, 0.0, -1.0),
        Vec3::X * 6.0,
        Vec3::Z * 5.0,
        Vec3::NEG_Y,
        None,
    );
    let mut rng = Rng::new(11);
    let mut facing = Mesh::default();
    rect(
        &mut facing,
        Vec3::new(1.0, -0.03, 0.5),
        Vec3::X * 2.0,
        Vec3::Z * 1.5,
        Vec3::NEG_Y,
        Some(&mut rng),
    );
    for (name, wall) in [("solid", &solid), ("sheet", &sheet)] {
        let f = q(&[&facing], &[wall], &[]);
        assert!(
            near(f.over_today_m2, 3.0, 1e-3) && f.new_m2 < 1e-3,
            "{name}: {f:?}"
        );
        assert!(
            near(f.departure_mean_m, 0.03, 1e-4) && near(f.departure_max_m, 0.03, 1e-4),
            "{name}: {f:?}"
        );
        assert!(
            near(f.added_m3, 0.09, 0.002) && f.removed_m3 < 1e-4,
            "{name}: {f:?}"
        );
    }
    // Set 2 cm into the wall instead, it is behind today's face: the same area, departing by
    // 2 cm, and the wall's own fabric already there.
    let mut sunk = Mesh::default();
    rect(
        &mut sunk,
        Vec3::new(1.0, 0.02, 0.5),
        Vec3::X * 2.0,
        Vec3::Z * 1.5,
        Vec3::NEG_Y,
        None,
    );
    let f = q(&[&sunk], &[&solid], &[]);
    assert!(
        near(f.over_today_m2, 3.0, 1e-3) && near(f.departure_max_m, 0.02, 1e-4),
        "{f:?}"
    );
    assert!(f.added_m3 < 1e-4 && f.removed_m3 < 1e-4, "{f:?}");
}

#[test]
fn a_render_taken_off_is_removed_volume_and_the_stone_behind_it_what_it_lies_over() {
    let wall = cuboid(Vec3::new(-1.0, 0.0, -1.0), Vec3::new(5.0, 0.8, 4.0));
    // Cement render 2 cm thick over 2 × 1.5 m, a closed slab on the wall's face.
    let render = cuboid(Vec3::new(1.0, -0.02, 0.5), Vec3::new(3.0, 0.0, 2.0));
    // The new stone face 5 mm proud of the wall where the render was.
    let mut stone = Mesh::default();
    rect(
        &mut stone,
        Vec3::new(1.0, -0.005, 0.5),
        Vec3::X * 2.0,
        Vec3::Z * 1.5,
        Vec3::NEG_Y,
        None,
    );
    let f = q(&[&stone], &[&wall], &[&render]);
    assert!(near(f.over_today_m2, 3.0, 1e-3), "{f:?}");
    assert!(f.departure_max_m <= 0.015 + 1e-4, "{f:?}");
    // 1.5 cm of the render's 2 cm go; the new face's 5 mm stand where render was.
    assert!(
        near(f.removed_m3, 0.045, 0.002) && f.added_m3 < 1e-3,
        "{f:?}"
    );
}

/// A barrel vault (intrados 5 m, extrados 5.8 m, 20 m long, axis along z at the origin) as a
/// closed solid with its crown fallen over ψ 80°–100°, z 8–12 m: (the standing vault, the
/// broken edges round the gap, the rebuilt crown's two shells).
fn fallen_vault(rng: &mut Rng) -> (Mesh, Mesh, Mesh) {
    let (r1, r2, l) = (5.0f32, 5.8f32, 20.0f32);
    let (gap_psi, gap_z) = ((80f32.to_radians(), 100f32.to_radians()), (8.0f32, 12.0f32));
    let on = |r: f32, psi: f32, z: f32| Vec3::new(r * psi.cos(), r * psi.sin(), z);
    let radial = |psi: f32| Vec3::new(psi.cos(), psi.sin(), 0.0);
    let tangent = |psi: f32| Vec3::new(-psi.sin(), psi.cos(), 0.0);
    let mut vault = Mesh::default();
    // The shells in pieces round the gap: (ψ from, ψ to, z from, z to).
    let pieces = [
        (0.0, gap_psi.0, 0.0, l),
        (gap_psi.1, PI, 0.0, l),
        (gap_psi.0, gap_psi.1, 0.0, gap_z.0),
        (gap_psi.0, gap_psi.1, gap_z.1, l),
    ];
    for (p0, p1, z0, z1) in pieces {
        for (r, sign) in [(r1, -1.0), (r2, 1.0)] {
            patch(
                &mut vault,
                24,
                |s, t| on(r, p0 + (p1 - p0) * s, z0 + (z1 - z0) * t),
                |s, _| radial(p0 + (p1 - p0) * s) * sign,
                None,
            );
        }
    }
    // Springings (looking down) and the two ends.
    for psi in [0.0, PI] {
        rect(
            &mut vault,
            on(r1, psi, 0.0),
            on(r2 - r1, psi, 0.0),
            Vec3::Z * l,
            Vec3::NEG_Y,
            None,
        );
    }
    for (z, out) in [(0.0, Vec3::NEG_Z), (l, Vec3::Z)] {
        patch(
            &mut vault,
            48,
            |s, t| on(r1 + (r2 - r1) * t, PI * s, z),
            |_, _| out,
            None,
        );
    }
    // The broken edges look into the gap.
    let mut broken = Mesh::default();
    for (psi, out) in [
        (gap_psi.0, tangent(gap_psi.0)),
        (gap_psi.1, -tangent(gap_psi.1)),
    ] {
        patch(
            &mut broken,
            4,
            |s, t| on(r1 + (r2 - r1) * s, psi, gap_z.0 + (gap_z.1 - gap_z.0) * t),
            |_, _| out,
            None,
        );
    }
    for (z, out) in [(gap_z.0, Vec3::Z), (gap_z.1, Vec3::NEG_Z)] {
        patch(
            &mut broken,
            8,
            |s, t| {
                on(
                    r1 + (r2 - r1) * t,
                    gap_psi.0 + (gap_psi.1 - gap_psi.0) * s,
                    z,
                )
            },
            |_, _| out,
            None,
        );
    }
    let mut crown = Mesh::default();
    for (r, sign) in [(r1, -1.0), (r2, 1.0)] {
        patch(
            &mut crown,
            20,
            |s, t| {
                on(
                    r,
                    gap_psi.0 + (gap_psi.1 - gap_psi.0) * s,
                    gap_z.0 + (gap_z.1 - gap_z.0) * t,
                )
            },
            |s, _| radial(gap_psi.0 + (gap_psi.1 - gap_psi.0) * s) * sign,
            Some(&mut *rng),
        );
    }
    (vault, broken, crown)
}

#[test]
fn a_vault_s_rebuilt_crown_is_new_area_and_the_masonry_of_the_gap() {
    let mut rng = Rng::new(3);
    let (vault, broken, crown) = fallen_vault(&mut rng);
    let f = q(&[&crown], &[&vault], &[&broken]);
    // The gap's intrados and extrados, Δψ·(r1 + r2)·Δz; its masonry Δψ/2·(r2² − r1²)·Δz.
    let dpsi = 20f64.to_radians();
    let area = dpsi * (5.0 + 5.8) * 4.0;
    let volume = dpsi / 2.0 * (5.8f64.powi(2) - 25.0) * 4.0;
    assert!(
        near(f.new_m2, area, area * 2e-3) && f.over_today_m2 < 1e-3,
        "{f:?}"
    );
    assert!(
        near(f.added_m3, volume, volume * 0.01),
        "{f:?} against {volume}"
    );
    assert!(f.removed_m3 < volume * 0.005, "{f:?}");
    println!("vault crown: {} (true volume {volume:.3} m³)", f.summary());
}

#[test]
fn a_canopy_in_the_air_has_area_but_no_volume() {
    let ground = cuboid(Vec3::new(-5.0, -1.0, -5.0), Vec3::new(5.0, 0.0, 5.0));
    let mut canopy = Mesh::default();
    rect(
        &mut canopy,
        Vec3::new(-1.0, 3.0, -1.0),
        Vec3::X * 2.0,
        Vec3::Z * 2.0,
        Vec3::Y,
        None,
    );
    let f = q(&[&canopy], &[&ground], &[]);
    assert!(
        near(f.new_m2, 4.0, 1e-3) && f.added_m3 == 0.0 && f.removed_m3 == 0.0,
        "{f:?}"
    );
    // Cancelled, nothing.
    let p = Progress::default();
    p.cancel();
    assert!(quantities(&[&canopy], &[&ground], &[], &p).is_none());
}

#[test]
fn the_bundled_hotspots_give_the_areas_and_volumes_of_their_proposals() {
    use cupola_core::restoration::{alternative_surfaces, placed_meshes, scene_quantities};
    let s = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let meshes = placed_meshes(&s).unwrap();
    // The new masonry stands 1.5 cm in front of today's cement over the patches' 4.59 m²:
    // it lies over today's fabric and adds that layer; both alternatives say the same.
    for state in [1, 2] {
        let f = scene_quantities(&s, &meshes, 2, state).unwrap();
        assert!(
            near(f.over_today_m2, 4.59, 0.01) && f.new_m2 < 0.01,
            "{state}: {f:?}"
        );
        assert!(near(f.departure_mean_m, 0.015, 0.001), "{f:?}");
        assert!(near(f.added_m3, 4.59 * 0.015, 0.003), "{f:?}");
        println!("east patches {state}: {}", f.summary());
    }
    // The crown fills its gap: all of it new; its masonry is the shells' mean area times the
    // vault's thickness (the shells' radii differ by it).
    let crown = scene_quantities(&s, &meshes, 0, 1).unwrap();
    let surfaces = alternative_surfaces(&s, &meshes, 0, 1).unwrap();
    println!("crown: {} ({crown:?})", crown.summary());
    assert!(crown.over_today_m2 < 0.02 * crown.new_m2, "{crown:?}");
    let area: f64 = surfaces
        .proposal
        .iter()
        .map(|m| {
            (0..m.triangle_count())
                .map(|t| {
                    let [a, b, c] = m.triangle(t);
                    0.5 * (b - a).cross(c - a).length() as f64
                })
                .sum::<f64>()
        })
        .sum();
    assert!(near(crown.new_m2, area, area * 0.02), "{crown:?} of {area}");
    // Its shells 1 m apart (the wall's thickness): the mean of their areas times 1 m, to the
    // few per cent their outlines differ by (each is the surveyed hole in its own shell).
    assert!(
        near(crown.added_m3, area / 2.0, area / 2.0 * 0.05),
        "{crown:?} of {area}"
    );
    // The rubble under the gap goes with the proposal: some removed volume, less than the
    // crown's masonry.
    assert!(
        crown.removed_m3 > 0.5 && crown.removed_m3 < crown.added_m3,
        "{crown:?}"
    );
    for k in 1..=2 {
        println!(
            "west door {k}: {}",
            scene_quantities(&s, &meshes, 1, k).unwrap().summary()
        );
    }
    assert!(scene_quantities(&s, &meshes, 0, 0).is_err());
}
