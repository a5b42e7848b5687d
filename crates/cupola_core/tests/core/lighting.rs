//! The baker against light with known answers: the white furnace, a plane under the sun, a
//! shadow, a lamp, the sky; dilation at chart edges; a bake that depends on its seed only.

use cupola_core::geometry::Bvh;
use cupola_core::geometry::Mesh;
use cupola_core::lighting::{BakeOptions, Lightmap, Lights, PointLight, SunLight, Surface, bake};
use cupola_core::lighting::{Sky, SkyModel};
use cupola_core::lighting::{Texel, TexelMap, rasterize};
use cupola_core::progress::Progress;
use glam::{Vec2, Vec3};

/// A horizontal square of side `side` at height `y`, facing up, its UV1 filling `uv`.
fn square(centre: Vec3, side: f32, uv: (Vec2, Vec2)) -> Mesh {
    let h = side / 2.0;
    let (lo, hi) = uv;
    Mesh {
        positions: vec![
            centre + Vec3::new(-h, 0.0, -h),
            centre + Vec3::new(h, 0.0, -h),
            centre + Vec3::new(h, 0.0, h),
            centre + Vec3::new(-h, 0.0, h),
        ],
        normals: vec![Vec3::Y; 4],
        uv0: vec![],
        uv1: vec![lo, Vec2::new(hi.x, lo.y), hi, Vec2::new(lo.x, hi.y)],
        indices: vec![0, 2, 1, 0, 3, 2],
    }
}

/// Turns a mesh's faces the other way (winding and normals).
fn flip(m: &mut Mesh) {
    for t in m.indices.chunks_exact_mut(3) {
        t.swap(1, 2);
    }
    for n in &mut m.normals {
        *n = -*n;
    }
}

fn options(samples: u32, bounces: u32) -> BakeOptions {
    BakeOptions {
        samples,
        bounces,
        sun_samples: 8,
        seed: 7,
        denoise_radius: 0,
        dilate: 0,
    }
}

fn run(
    meshes: &[&Mesh],
    surfaces: &[Surface],
    map: &TexelMap,
    lights: &Lights,
    o: &BakeOptions,
) -> Lightmap {
    let bvh = Bvh::build(meshes);
    bake(&bvh, surfaces, map, lights, o, &Progress::default())
        .unwrap()
        .0
}

/// A bake of one surface of the default colour, alone in the world.
fn alone(mesh: &Mesh, map: &TexelMap, lights: &Lights, o: &BakeOptions) -> Lightmap {
    run(&[mesh], &[Surface::default()], map, lights, o)
}

/// Every texel's irradiance (green) within `tolerance` (relative) of `want`.
fn all_near(lm: &Lightmap, want: f32, tolerance: f32, what: &str) {
    for e in &lm.texels {
        assert!(
            (e.y - want).abs() < tolerance * want,
            "{what}: {} vs {want}",
            e.y
        );
    }
}

fn sun_at(elevation_deg: f32, lux: f32) -> SunLight {
    let el = elevation_deg.to_radians();
    SunLight {
        to_sun: Vec3::new(0.0, el.sin(), -el.cos()),
        illuminance: Vec3::splat(lux),
        angular_radius: cupola_core::lighting::SUN_ANGULAR_RADIUS,
    }
}

#[test]
fn the_white_furnace_converges_to_one_over_one_minus_the_albedo() {
    // A closed sphere, every surface emitting 1 cd/m² with albedo a: inside, L = 1/(1 − a)
    // everywhere, so each texel's irradiance is π/(1 − a).
    let (rings, segments, r) = (24, 48, 5.0f32);
    let mut sphere = Mesh::default();
    for i in 0..=rings {
        let theta = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let phi = std::f32::consts::TAU * j as f32 / segments as f32;
            let n = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            sphere.positions.push(n * r);
            sphere.normals.push(-n);
        }
    }
    for i in 0..rings {
        for j in 0..segments {
            let a = i * segments + j;
            let b = i * segments + (j + 1) % segments;
            let (c, d) = (a + segments, b + segments);
            sphere.indices.extend([a, c, b, b, c, d]);
        }
    }
    // Texels on the inside, at triangle centres, facing in.
    let texels: Vec<Option<Texel>> = (0..16)
        .map(|k| {
            let t = k * 97 % (sphere.indices.len() / 3);
            let p = (0..3)
                .map(|c| sphere.positions[sphere.indices[3 * t + c] as usize])
                .sum::<Vec3>()
                / 3.0;
            Some(Texel {
                position: p,
                normal: -p.normalize(),
                face_normal: -p.normalize(),
                mesh: 0,
                triangle: t as u32,
                inside: true,
            })
        })
        .collect();
    let map = TexelMap {
        width: 16,
        height: 1,
        texels,
    };
    for albedo in [0.3f32, 0.5, 0.8] {
        let surface = Surface {
            emission: Vec3::ONE,
            ..Surface::of(Vec3::splat(albedo))
        };
        let lm = run(
            &[&sphere],
            std::slice::from_ref(&surface),
            &map,
            &Lights::default(),
            &options(16, 60),
        );
        let want = std::f32::consts::PI / (1.0 - albedo);
        all_near(&lm, want, 1e-3, &format!("albedo {albedo}"));
        // Cut after `b` bounces, it is the series' first b + 1 terms: the glow met at a
        // path's last vertex counts.
        for b in [1, 2] {
            let lm = run(
                &[&sphere],
                std::slice::from_ref(&surface),
                &map,
                &Lights::default(),
                &options(4, b),
            );
            let series: f32 = (0..=b).map(|k| albedo.powi(k as i32)).sum();
            let want = std::f32::consts::PI * series;
            all_near(&lm, want, 1e-3, &format!("albedo {albedo}, {b} bounces"));
        }
    }
}

#[test]
fn a_plane_under_the_sun_receives_its_illuminance_times_the_sine_of_its_elevation() {
    let plane = square(Vec3::ZERO, 100.0, (Vec2::ZERO, Vec2::ONE));
    let map = rasterize(&[&plane], 8, 8);
    assert_eq!(map.covered(), 64);
    for elevation in [10.0f32, 30.0, 60.0, 90.0] {
        let lights = Lights {
            sun: Some(sun_at(elevation, 1000.0)),
            ..Default::default()
        };
        let lm = run(
            &[&plane],
            &[Surface::default()],
            &map,
            &lights,
            &BakeOptions {
                sun_samples: 64,
                ..options(4, 2)
            },
        );
        let want = 1000.0 * elevation.to_radians().sin();
        all_near(&lm, want, 2e-3, &format!("{elevation}°"));
    }
}

#[test]
fn a_texel_under_a_roof_is_in_shadow_and_one_beside_it_is_lit() {
    // Ground 16 m square; a black roof 8 m square at 2 m over its middle; the sun overhead.
    let ground = square(Vec3::ZERO, 16.0, (Vec2::ZERO, Vec2::ONE));
    // Its underside is its face (winding and normal down), as a ceiling's is.
    let mut roof = square(Vec3::new(0.0, 2.0, 0.0), 8.0, (Vec2::ZERO, Vec2::ZERO));
    flip(&mut roof);
    let map = rasterize(&[&ground], 16, 16);
    let black = Surface::of(Vec3::ZERO);
    let lights = Lights {
        sun: Some(sun_at(90.0, 1000.0)),
        ..Default::default()
    };
    let lm = run(
        &[&ground, &roof],
        &[Surface::default(), black],
        &map,
        &lights,
        &options(4, 1),
    );
    let at = |x: usize, y: usize| lm.texels[y * 16 + x].y;
    assert!(at(8, 8) < 1e-3, "under the roof: {}", at(8, 8));
    assert!(at(5, 10) < 1e-3, "under the roof: {}", at(5, 10));
    assert!((at(1, 1) - 1000.0).abs() < 1.0, "in the open: {}", at(1, 1));
    assert!(
        (at(14, 8) - 1000.0).abs() < 1.0,
        "in the open: {}",
        at(14, 8)
    );
}

#[test]
fn a_lamp_lights_by_the_inverse_square_and_the_sky_by_its_integral() {
    let ground = square(Vec3::ZERO, 2.0, (Vec2::ZERO, Vec2::ONE));
    let map = rasterize(&[&ground], 4, 4);
    let lamp = Lights {
        points: vec![PointLight {
            position: Vec3::new(0.25, 2.0, 0.25),
            intensity: Vec3::splat(100.0),
            spot: None,
        }],
        ..Default::default()
    };
    let lm = alone(&ground, &map, &lamp, &options(4, 1));
    // Texel (2, 2) stands for (0.25, 0, 0.25), straight under the lamp: 100 cd / 4 m².
    assert!(
        (lm.texels[2 * 4 + 2].y - 25.0).abs() < 1e-3,
        "{}",
        lm.texels[10].y
    );
    let corner = (Vec3::new(-0.75, 0.0, -0.75) - lamp.points[0].position).normalize();
    let d2 = (Vec3::new(-0.75, 0.0, -0.75) - lamp.points[0].position).length_squared();
    let want = 100.0 * (-corner.y) / d2;
    assert!(
        (lm.texels[0].y - want).abs() < 1e-3 * want,
        "{} vs {want}",
        lm.texels[0].y
    );
    // An open plane under a uniform sky of 1 cd/m² receives π lux; under the CIE overcast
    // sky 7π/9 times its zenith radiance.
    for (model, want) in [
        (SkyModel::Uniform, std::f32::consts::PI),
        (SkyModel::CieOvercast, 7.0 * std::f32::consts::PI / 9.0),
    ] {
        let sky = Lights {
            sky: Some(Sky {
                model,
                zenith: Vec3::ONE,
            }),
            ..Default::default()
        };
        let lm = alone(&ground, &map, &sky, &options(256, 1));
        all_near(&lm, want, 0.01, &format!("{model:?}"));
    }
}

#[test]
fn after_dilation_no_texel_sampled_at_a_chart_edge_is_black() {
    // A chart that covers the middle of the atlas only, its edges off the texel grid.
    let plane = square(
        Vec3::ZERO,
        10.0,
        (Vec2::new(0.23, 0.31), Vec2::new(0.71, 0.77)),
    );
    let map = rasterize(&[&plane], 32, 32);
    let lights = Lights {
        sun: Some(sun_at(50.0, 1000.0)),
        ..Default::default()
    };
    let o = BakeOptions {
        dilate: 2,
        ..options(4, 1)
    };
    let lm = run(&[&plane], &[Surface::default()], &map, &lights, &o);
    // Bilinear samples along the chart's edges (as the GPU reads them) all see its light.
    let bilinear = |uv: Vec2| {
        let p = uv * 32.0 - 0.5;
        let (x0, y0) = (p.x.floor() as i32, p.y.floor() as i32);
        let mut v = 0.0;
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (x, y) = ((x0 + dx).clamp(0, 31), (y0 + dy).clamp(0, 31));
            let wx = if dx == 0 {
                1.0 - (p.x - x0 as f32)
            } else {
                p.x - x0 as f32
            };
            let wy = if dy == 0 {
                1.0 - (p.y - y0 as f32)
            } else {
                p.y - y0 as f32
            };
            v += wx * wy * lm.texels[(y * 32 + x) as usize].y;
        }
        v
    };
    let want = 1000.0 * 50f32.to_radians().sin();
    for k in 0..=40 {
        let f = k as f32 / 40.0;
        for uv in [
            Vec2::new(0.23 + f * 0.48, 0.31),
            Vec2::new(0.23 + f * 0.48, 0.77),
            Vec2::new(0.23, 0.31 + f * 0.46),
            Vec2::new(0.71, 0.31 + f * 0.46),
        ] {
            let v = bilinear(uv);
            assert!((v - want).abs() < 1e-2 * want, "at {uv}: {v} vs {want}");
        }
    }
    // Without dilation the same samples read the black around the chart.
    let raw = alone(&plane, &map, &lights, &options(4, 1));
    let dark = raw.texels.iter().filter(|v| v.y == 0.0).count();
    assert!(dark > 0 && lm.texels.iter().filter(|v| v.y == 0.0).count() < dark);
}

/// A courtyard's ground, 10 m square, and a wall 10 m high standing on its far edge, each on
/// its half of the atlas.
fn courtyard() -> (Mesh, Mesh) {
    let ground = square(Vec3::ZERO, 10.0, (Vec2::ZERO, Vec2::new(0.5, 1.0)));
    let mut wall = square(
        Vec3::new(0.0, 5.0, -5.0),
        10.0,
        (Vec2::new(0.5, 0.0), Vec2::ONE),
    );
    for p in &mut wall.positions {
        *p = Vec3::new(p.x, 5.0 + (p.z + 5.0) - 5.0, -5.0);
    }
    wall.normals = vec![Vec3::Z; 4];
    (ground, wall)
}

/// A clear sky of 3000 cd/m² at the zenith.
fn clear_sky() -> Sky {
    Sky {
        model: SkyModel::CieClear,
        zenith: Vec3::splat(3000.0),
    }
}

#[test]
fn where_nothing_glows_the_last_bounce_by_the_any_hit_query_gives_the_same_light() {
    // A courtyard under a roof with the sky beyond: paths bounce off ground, wall and roof,
    // and their last vertex brings the sky's light where it gets out. The same bake with a
    // roof glowing too faintly to show takes every last vertex by the closest hit instead.
    let (ground, wall) = courtyard();
    let mut roof = square(Vec3::new(2.0, 3.0, 0.0), 6.0, (Vec2::ZERO, Vec2::ZERO));
    flip(&mut roof);
    let map = rasterize(&[&ground, &wall], 32, 16);
    // Under a clear sky, and at night under no sky at all.
    for sky in [Some(clear_sky()), None] {
        compare_glowing_and_not(&ground, &wall, &roof, &map, sky);
    }
}

fn compare_glowing_and_not(
    ground: &Mesh,
    wall: &Mesh,
    roof: &Mesh,
    map: &TexelMap,
    sky: Option<Sky>,
) {
    let lights = Lights {
        sun: Some(sun_at(35.0, 50_000.0)),
        sky,
        points: vec![],
        directional: vec![],
    };
    let with_roof = |glow: f32| {
        let roof_surface = Surface {
            emission: Vec3::splat(glow),
            ..Surface::of(Vec3::splat(0.6))
        };
        run(
            &[ground, wall, roof],
            &[Surface::default(), Surface::default(), roof_surface],
            map,
            &lights,
            &options(16, 2),
        )
    };
    let (dark, faint) = (with_roof(0.0), with_roof(1e-30));
    let mut lit = 0;
    for (a, b) in dark.texels.iter().zip(&faint.texels) {
        assert!(
            (*a - *b).abs().max_element() <= 1e-5 * a.max_element().max(1.0),
            "{a} against {b}"
        );
        lit += (a.max_element() > 0.0) as usize;
    }
    // The sun lights the open ground, and the sky every texel on a chart.
    let want = if sky.is_some() { 256 } else { 48 };
    assert!(lit > want, "{lit} texels lit under {sky:?}");
}

#[test]
fn a_bake_depends_on_its_seed_only_not_on_the_threads() {
    // A courtyard: ground and a wall, sun and clear sky, two bounces: noisy, so a change of
    // seed shows.
    let (ground, wall) = courtyard();
    let map = rasterize(&[&ground, &wall], 32, 16);
    let sun = sun_at(35.0, 50_000.0);
    let lights = Lights {
        sun: Some(sun),
        sky: Some(clear_sky()),
        points: vec![],
        directional: vec![],
    };
    let o = BakeOptions {
        denoise_radius: 2,
        dilate: 2,
        ..options(16, 2)
    };
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let courtyard = |o: &BakeOptions| {
        run(
            &[&ground, &wall],
            &[Surface::default(), Surface::default()],
            &map,
            &lights,
            o,
        )
    };
    let one = pool(1).install(|| courtyard(&o));
    let three = pool(3).install(|| courtyard(&o));
    assert_eq!(one, three);
    let other = courtyard(&BakeOptions { seed: 8, ..o });
    assert_ne!(one, other);
    assert!(one.texels.iter().all(|v| v.is_finite()));
}

#[test]
fn a_wall_s_foot_keeps_the_light_of_its_own_side() {
    // Ground 16 m square; a wall 1 m thick across it (two faces and a top, no bottom: the
    // ground runs under it, as a floor under a surveyed wall does), the sun low from +x.
    let ground = square(Vec3::ZERO, 16.0, (Vec2::ZERO, Vec2::ONE));
    let face = |x: f32, facing: f32| {
        let mut m = Mesh {
            positions: vec![
                Vec3::new(x, 0.0, -8.0),
                Vec3::new(x, 0.0, 8.0),
                Vec3::new(x, 4.0, 8.0),
                Vec3::new(x, 4.0, -8.0),
            ],
            normals: vec![Vec3::X; 4],
            uv0: vec![],
            uv1: vec![Vec2::ZERO; 4],
            indices: vec![0, 2, 1, 0, 3, 2],
        };
        let n = (m.positions[2] - m.positions[0]).cross(m.positions[1] - m.positions[0]);
        if n.x * facing < 0.0 {
            flip(&mut m);
        }
        m.normals = vec![Vec3::X * facing; 4];
        m
    };
    let outer = face(0.5, 1.0);
    let inner = face(-0.5, -1.0);
    let top = square(Vec3::new(0.0, 4.0, 0.0), 1.0, (Vec2::ZERO, Vec2::ZERO));
    let map = rasterize(&[&ground], 64, 64);
    let lights = Lights {
        sun: Some(SunLight {
            to_sun: Vec3::new(1.0, 1.0, 0.0).normalize(),
            illuminance: Vec3::splat(1000.0),
            angular_radius: cupola_core::lighting::SUN_ANGULAR_RADIUS,
        }),
        ..Default::default()
    };
    let o = BakeOptions {
        dilate: 3,
        ..options(64, 1)
    };
    let bvh = Bvh::build(&[&ground, &outer, &inner, &top]);
    let (lm, stats) = bake(
        &bvh,
        &vec![Surface::default(); 4],
        &map,
        &lights,
        &o,
        &Progress::default(),
    )
    .unwrap();
    // The four texels a row under the wall are inside it, and filled from either side.
    assert_eq!(stats.inside, 4 * 64, "{stats:?}");
    let at = |x: f32| {
        // Bilinear along a row, as the GPU samples it; x in metres.
        let u = (x + 8.0) / 16.0 * 64.0 - 0.5;
        let (i, f) = (u.floor() as usize, u.fract());
        let row = 32 * 64;
        lm.texels[row + i].y * (1.0 - f) + lm.texels[row + i + 1].y * f
    };
    let lit = 1000.0 * std::f32::consts::FRAC_1_SQRT_2;
    // Right at the sunlit foot, the light of the sunlit side; at the shaded foot, shade.
    assert!(at(0.55) > 0.9 * lit, "sunlit foot {} of {lit}", at(0.55));
    assert!(at(-0.55) < 0.1 * lit, "shaded foot {}", at(-0.55));
}

#[test]
fn the_bundled_hall_s_lightmap_atlas_uses_four_fifths_of_its_texels() {
    // Its charts are packed by MaxRects, each chart a rectangle (it was 0.45 on shelves).
    let hall =
        cupola_core::io::gltf::read_meshes(&super::root().join("assets/neoria/hall.glb")).unwrap();
    let meshes: Vec<&Mesh> = hall.iter().map(|m| &m.mesh).collect();
    let scene = cupola_core::scene::load(&super::root().join("scenes/neoria.ron")).unwrap();
    let tpm = scene.lighting.unwrap().texels_per_metre;
    let metres = cupola_core::lighting::atlas_metres(&meshes).unwrap();
    let side = cupola_core::lighting::lightmap_side(metres, tpm);
    let map = rasterize(&meshes, side, side);
    assert!(
        map.utilisation() >= 0.79,
        "{:.3} of {side}² texels",
        map.utilisation()
    );
    // The shipped lightmaps are of this atlas.
    let lm = cupola_core::lighting::read_lightmap(
        &super::root().join("assets/neoria/lightmaps/noon/hall.hdr"),
    )
    .unwrap();
    assert_eq!((lm.width, lm.height), (side, side));
}

#[test]
fn bounced_light_takes_the_colour_of_the_texture_where_it_bounces() {
    use cupola_core::lighting::{AlbedoTexture, LinearImage};
    // A floor under a ceiling painted red on its west half and blue on its east, a lamp
    // between them.
    let floor = square(Vec3::ZERO, 4.0, (Vec2::ZERO, Vec2::ONE));
    let mut ceiling = square(Vec3::new(0.0, 1.0, 0.0), 4.0, (Vec2::ZERO, Vec2::ZERO));
    ceiling.uv0 = vec![Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y];
    flip(&mut ceiling);
    let paint = std::sync::Arc::new(LinearImage::from_linear(
        2,
        1,
        &[Vec3::new(0.9, 0.05, 0.05), Vec3::new(0.05, 0.05, 0.9)],
    ));
    let painted = Surface {
        texture: AlbedoTexture::new(paint, &ceiling),
        ..Surface::of(Vec3::ONE)
    };
    let map = rasterize(&[&floor], 8, 8);
    let lamp = Lights {
        points: vec![PointLight {
            position: Vec3::new(0.0, 0.5, 0.0),
            intensity: Vec3::splat(100.0),
            spot: None,
        }],
        ..Default::default()
    };
    let lm = run(
        &[&floor, &ceiling],
        &[Surface::of(Vec3::ZERO), painted],
        &map,
        &lamp,
        &options(512, 1),
    );
    // Red over blue on the floor's west (x < 0, the first columns) and east.
    let ratio = |x: usize| {
        let e = lm.texels[3 * 8 + x] + lm.texels[4 * 8 + x];
        e.x / e.z
    };
    let (west, east) = (ratio(1), ratio(6));
    assert!(
        west > 1.2 && east < 1.0 / 1.2,
        "red / blue: {west:.2} west, {east:.2} east"
    );
}

#[test]
fn a_crown_rebuilt_in_stone_takes_the_sun_off_the_vault_beneath_the_gap() {
    use cupola_core::lighting::{
        Proposal, bake_scene_as, lightmap_path, lightmapped_model, lit_proposals,
    };
    let scene = cupola_core::scene::load(&super::root().join("scenes/neoria.ron")).unwrap();
    // Built proposals that change the fabric have light of their own; drawings do not.
    let lit = lit_proposals(&scene);
    let names: Vec<String> = lit
        .iter()
        .map(|p| {
            let h = &scene.hotspots[p.hotspot];
            format!("{}: {}", h.id, h.alternatives[p.state - 1].name)
        })
        .collect();
    assert_eq!(
        names,
        [
            "vault_crown: Rebuilt crown in stone",
            "west_door: Reopened, timber leaves",
            "east_patches: Stone masonry"
        ]
    );
    let lighting = scene.lighting.as_ref().unwrap();
    let morning = lighting.preset("Morning").unwrap();
    let crown = lit[0];
    let path = lightmap_path(&scene, morning, Some(crown), 0).unwrap();
    assert!(
        path.ends_with("morning/vault-crown--rebuilt-crown-in-stone/hall.hdr"),
        "{}",
        path.display()
    );
    // Direct light only, quickly: the vault's texels today and with the crown built.
    let options = BakeOptions {
        samples: 1,
        bounces: 0,
        sun_samples: 2,
        seed: 7,
        denoise_radius: 0,
        dilate: 0,
    };
    let bake = |p: Option<Proposal>| {
        bake_scene_as(&scene, morning, p, &options, &Progress::default()).unwrap()[0]
            .lightmap
            .clone()
    };
    let (today, built) = (bake(None), bake(Some(crown)));
    let model = lightmapped_model(
        &scene,
        &scene.models[0],
        lighting.texels_per_metre,
        &Progress::default(),
    )
    .unwrap();
    let vault = model.meshes.iter().position(|m| m.name == "vault").unwrap();
    let refs: Vec<&Mesh> = model.meshes.iter().map(|m| &m.mesh).collect();
    let map = rasterize(&refs, today.width, today.height);
    // The inside of the vault (its faces turned down): lit by the sun through the gap today,
    // by the doors' and windows' light only once the gap is closed.
    let inside_vault = |lm: &Lightmap| -> f32 {
        map.texels
            .iter()
            .zip(&lm.texels)
            .filter(|(t, _)| t.is_some_and(|t| t.mesh as usize == vault && t.normal.y < -0.2))
            .map(|(_, e)| e.y)
            .sum()
    };
    let (sunlit, closed) = (inside_vault(&today), inside_vault(&built));
    assert!(
        closed < 0.5 * sunlit,
        "{closed} lux·texels with the crown, {sunlit} today"
    );
    // A state the hotspot does not have is refused.
    assert!(
        bake_scene_as(
            &scene,
            morning,
            Some(Proposal {
                hotspot: 0,
                state: 9
            }),
            &options,
            &Progress::default()
        )
        .is_err()
    );
}
