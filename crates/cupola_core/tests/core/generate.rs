//! `cupola generate`: deterministic, committed, and true to its own ground truth.

use super::root;
use cupola_core::generate::{self, arsenal};
use cupola_core::geometry::{Bvh, Ray};
use cupola_core::io::gltf;
use glam::Vec3;

#[test]
fn generation_is_deterministic_and_the_committed_assets_are_current() {
    let a = generate::outputs(&mut |_, _| {});
    let b = generate::outputs(&mut |_, _| {});
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.path, y.path);
        assert!(
            x.bytes == y.bytes,
            "{} differs between two runs",
            x.path.display()
        );
        let committed = std::fs::read(root().join(&x.path))
            .unwrap_or_else(|e| panic!("{} is not committed: {e}", x.path.display()));
        assert!(
            committed == x.bytes,
            "{} is stale: run `cargo run --release -- generate` and commit the result",
            x.path.display()
        );
    }
}

#[test]
fn the_hall_has_every_named_node_with_lightmap_uvs() {
    let meshes = gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let names: Vec<&str> = meshes.iter().map(|m| m.name.as_str()).collect();
    for want in [
        "floor",
        "quay",
        "sea",
        "wall_east",
        "wall_west",
        "gable_north",
        "gable_south",
        "vault",
        "opening_sea_arch",
        "opening_south_door",
        "opening_west_door",
        "window_east_1",
        "window_west_5",
        "damage_vault_collapse",
        "damage_cement_west_door",
        "restoration_vault_crown",
        "restoration_west_door",
        "damage_cement_patches_east",
        "restoration_masonry_patches_east",
    ] {
        assert!(
            names.contains(&want),
            "node {want} is missing from {names:?}"
        );
    }
    for m in &meshes {
        let n = m.mesh.positions.len();
        assert!(n > 0, "{} is empty", m.name);
        assert_eq!(m.mesh.uv0.len(), n, "{} lacks UV0", m.name);
        assert_eq!(m.mesh.uv1.len(), n, "{} lacks UV1", m.name);
        assert!(
            m.mesh
                .uv1
                .iter()
                .all(|uv| (0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y)),
            "{} has UV1 outside the atlas",
            m.name
        );
    }
}

fn bvh_of(meshes: &[gltf::NamedMesh], keep: impl Fn(&str) -> bool) -> Bvh {
    let refs: Vec<&cupola_core::geometry::Mesh> = meshes
        .iter()
        .filter(|m| keep(&m.name))
        .map(|m| &m.mesh)
        .collect();
    Bvh::build(&refs)
}

#[test]
fn the_vault_is_open_where_it_collapsed_and_closed_when_restored() {
    let meshes = gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let spec = arsenal::HallSpec::default();
    let today = bvh_of(&meshes, |n| !n.starts_with("restoration_"));
    let restored = bvh_of(&meshes, |n| !n.starts_with("damage_"));
    let up = |z: f32| Ray::new(Vec3::new(0.0, 2.0, z), Vec3::Y);
    // Away from the collapse the crown is at spring + radius.
    let crown = today
        .cast(&up(-10.0), 0.0, 100.0)
        .expect("the vault is there at z = -10");
    assert!((up(-10.0).at(crown.t).y - (spec.spring + spec.half_width)).abs() < 0.01);
    // Under the collapse one sees the sky today, the rebuilt crown once restored.
    assert!(
        today.cast(&up(spec.collapse_z), 0.0, 100.0).is_none(),
        "the crown should be open"
    );
    let patch = restored
        .cast(&up(spec.collapse_z), 0.0, 100.0)
        .expect("restored crown");
    assert!((up(spec.collapse_z).at(patch.t).y - 12.0).abs() < 0.01);
    // The west door is blocked today and open when restored.
    let through_door = Ray::new(Vec3::new(-3.0, 1.0, spec.west_door.center), Vec3::NEG_X);
    let hit = today
        .cast(&through_door, 0.0, 10.0)
        .expect("cement blocks the door");
    assert!(
        (through_door.at(hit.t).x + 5.1).abs() < 0.01,
        "cement face at x = -5.1"
    );
    assert!(
        restored.cast(&through_door, 0.0, 30.0).is_none(),
        "the restored door is open"
    );
    // Windows are open right through the wall: from outside the east wall one sees the west
    // wall's inner face (slantwise, to miss the west window opposite).
    let y = 0.5 * (spec.window_sill + spec.window_spring);
    for &z in &spec.windows {
        let ray = Ray::new(Vec3::new(7.0, y, z), Vec3::new(-1.0, 0.0, 0.15));
        let hit = today
            .cast(&ray, 0.0, 100.0)
            .expect("the west wall is behind the window");
        let x = ray.at(hit.t).x;
        assert!(
            (x + spec.half_width).abs() < 0.01,
            "the window at z = {z} is closed: hit at x = {x}"
        );
    }
    // The oculus above the south door is open too (two openings over one stretch of wall).
    let o = spec.south_oculus;
    let ray = Ray::new(Vec3::new(0.0, 0.5 * (o.sill + o.spring), 5.0), Vec3::NEG_Z);
    assert!(
        today.cast(&ray, 0.0, 40.0).is_none(),
        "the oculus is walled up"
    );
}

#[test]
fn the_survey_measures_the_hall_within_its_stated_accuracy() {
    let points = cupola_core::survey::read_csv(&root().join("assets/neoria/survey.csv")).unwrap();
    assert!(
        (700..=860).contains(&points.len()),
        "{} survey points",
        points.len()
    );
    let g = generate::neoria_georef();
    assert!(
        points
            .iter()
            .all(|p| (p.position.e - 502_130.0).abs() < 100.0
                && (p.position.n - 3_929_265.0).abs() < 100.0)
    );
    let truth = gltf::read_meshes(&root().join("assets/neoria/hall_truth.glb")).unwrap();
    let tris: Vec<[Vec3; 3]> = truth
        .iter()
        .filter(|m| !m.name.starts_with("restoration_"))
        .flat_map(|m| (0..m.mesh.triangle_count()).map(|t| m.mesh.triangle(t)))
        .collect();
    let mut worst = 0.0f64;
    for p in &points {
        let local = g.to_local_f64(p.position).as_vec3();
        let d = tris
            .iter()
            .filter(|t| {
                let lo = t[0].min(t[1]).min(t[2]) - Vec3::splat(0.05);
                let hi = t[0].max(t[1]).max(t[2]) + Vec3::splat(0.05);
                local.cmpge(lo).all() && local.cmple(hi).all()
            })
            .map(|t| point_triangle_distance(local, t))
            .fold(f32::INFINITY, f32::min);
        assert!(
            d < 0.0125 + 0.002,
            "{} ({}) is {d} m off the surface",
            p.id,
            p.code
        );
        worst = worst.max(d as f64);
    }
    // Noise is real: the points are not exactly on the surface.
    assert!(worst > 0.002, "survey noise missing (worst {worst})");
}

/// Distance from `p` to a triangle.
fn point_triangle_distance(p: Vec3, t: &[Vec3; 3]) -> f32 {
    cupola_core::geometry::closest_point(p, *t).distance(p)
}
