//! Ray queries and BVH builds on the arsenal demo and on a dense dome-like grid, and Bevy's
//! `MeshRayCast` (brute force per triangle) on the same dome for comparison.
//! Curvature of domes of 250 k, 1 M and 4 M vertices (all cores), of a noisy 1 M-vertex scan
//! with its smoothing, and the whole segmentation
//! of the demo dome at those sizes, to check that both grow linearly; segmentation and AMOP
//! together at 250 k, 1 M and 4 M quads; survey reconstruction and the distance to a ground
//! truth; the baker's closest-hit and any-hit rays, incoherent, one by one and as streams, on
//! the arsenal and a 2 M-triangle oval dome (its streams on all cores too), and draft bakes of the arsenal and of that dome's
//! inside (`cargo bench --bench geometry -- lighting` / `-- bake`), beside Embree 4 on the
//! same dome and rays when
//! `CUPOLA_EMBREE_PYTHON` names a Python with embreex; the lightmap unwrap of an oval dome and
//! of the hall without its UV1 (`-- unwrap`), beside xatlas on the same meshes (and on the
//! shipped dome) when `CUPOLA_XATLAS_PYTHON` names a Python with its bindings; the quantities
//! of the hall's three proposals and a region measured on its west door (`-- measuring`); a
//! scanned dome's point cloud made ready for the walkthrough and picked (`-- clouds`). Run with
//! `cargo bench --bench geometry`; ray figures are per ray, one thread, unless they say all
//! cores.

use bevy::camera::primitives::MeshAabb;
use bevy::prelude::AssetApp;
use criterion::{Criterion, criterion_group, criterion_main};
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::geometry::{Bvh, Ray, Segment};
use cupola_core::io::gltf::Primitive;
use cupola_core::lighting::{Lights, SunLight, Surface};
use cupola_core::lighting::{Sky, SkyModel};
use glam::Vec3;
use rayon::prelude::*;
use std::hint::black_box;

/// A hemisphere of radius 10 m as an n × n grid of quads (2·n² triangles).
fn dome(n: usize) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=n {
        for j in 0..=n {
            let (theta, phi) = (
                std::f32::consts::FRAC_PI_2 * i as f32 / n as f32,
                std::f32::consts::TAU * j as f32 / n as f32,
            );
            m.positions.push(
                Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                ) * 10.0,
            );
        }
    }
    for i in 0..n {
        for j in 0..n {
            let a = (i * (n + 1) + j) as u32;
            let b = a + (n + 1) as u32;
            m.indices.extend([a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    m
}

/// The BVH of the bundled hall, every node.
fn hall_bvh(root: &std::path::Path) -> Bvh {
    let hall: Vec<Mesh> = cupola_core::io::gltf::read_meshes(&root.join("assets/neoria/hall.glb"))
        .expect("the bundled hall")
        .into_iter()
        .map(|m| m.mesh)
        .collect();
    let refs: Vec<&Mesh> = hall.iter().collect();
    Bvh::build(&refs)
}

fn rays(count: usize, seed: u64) -> Vec<Ray> {
    let mut rng = Rng::new(seed);
    (0..count)
        .map(|_| {
            let o = Vec3::new(
                rng.range(-2.0, 2.0),
                rng.range(0.5, 3.0),
                rng.range(-2.0, 2.0),
            );
            let d = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-0.2, 1.0),
                rng.range(-1.0, 1.0),
            );
            Ray::new(o, d.normalize())
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let hall_bvh = hall_bvh(root);
    let hall_rays: Vec<Ray> = rays(4096, 1)
        .into_iter()
        .map(|r| Ray::new(r.origin + Vec3::new(0.0, 0.0, -25.0), r.dir))
        .collect();
    let mut i = 0;
    c.bench_function(
        &format!("ray/arsenal ({} triangles)", hall_bvh.triangle_count()),
        |b| {
            b.iter(|| {
                i = (i + 1) % hall_rays.len();
                black_box(hall_bvh.cast(&hall_rays[i], 0.0, f32::INFINITY))
            })
        },
    );
    let dome_rays = rays(4096, 2);
    for n in [707, 1414] {
        let m = dome(n);
        let bvh = Bvh::build(&[&m]);
        c.bench_function(
            &format!("ray/dome ({} triangles)", bvh.triangle_count()),
            |b| {
                b.iter(|| {
                    i = (i + 1) % dome_rays.len();
                    black_box(bvh.cast(&dome_rays[i], 0.0, f32::INFINITY))
                })
            },
        );
    }
    let big = dome(1000);
    let big_bvh = Bvh::build(&[&big]);
    c.bench_function(
        &format!("ray/dome ({} triangles)", big_bvh.triangle_count()),
        |b| {
            b.iter(|| {
                i = (i + 1) % dome_rays.len();
                black_box(big_bvh.cast(&dome_rays[i], 0.0, f32::INFINITY))
            })
        },
    );
    // Bevy's MeshRayCast on the same dome: one entity, the same rays.
    let mut app = bevy::app::App::new();
    app.add_plugins((bevy::MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<bevy::mesh::Mesh>();
    let bevy_mesh = bevy::mesh::Mesh::new(
        bevy::mesh::PrimitiveTopology::TriangleList,
        bevy::asset::RenderAssetUsages::default(),
    )
    .with_inserted_attribute(bevy::mesh::Mesh::ATTRIBUTE_POSITION, big.positions.clone())
    .with_inserted_indices(bevy::mesh::Indices::U32(big.indices.clone()));
    let aabb = bevy_mesh.compute_aabb().expect("the dome has positions");
    let handle = app
        .world_mut()
        .resource_mut::<bevy::asset::Assets<bevy::mesh::Mesh>>()
        .add(bevy_mesh);
    app.world_mut().spawn((
        bevy::mesh::Mesh3d(handle),
        bevy::transform::components::GlobalTransform::IDENTITY,
        bevy::camera::visibility::InheritedVisibility::VISIBLE,
        bevy::camera::visibility::ViewVisibility::default(),
        aabb,
    ));
    let shared = std::sync::Arc::new(dome_rays.clone());
    let system = app.world_mut().register_system(
        move |mut ray_cast: bevy::picking::mesh_picking::ray_cast::MeshRayCast,
              mut k: bevy::ecs::system::Local<usize>| {
            *k = (*k + 1) % shared.len();
            let r = shared[*k];
            let ray = bevy::math::Ray3d::new(
                r.origin,
                bevy::math::Dir3::new(r.dir).expect("unit direction"),
            );
            let settings = bevy::picking::mesh_picking::ray_cast::MeshRayCastSettings::default()
                .with_visibility(bevy::picking::mesh_picking::ray_cast::RayCastVisibility::Any);
            ray_cast
                .cast_ray(ray, &settings)
                .first()
                .map(|h| h.1.distance)
        },
    );
    let mut group = c.benchmark_group("bevy");
    group.sample_size(10);
    group.bench_function(
        format!("MeshRayCast/dome ({} triangles)", big_bvh.triangle_count()),
        |b| b.iter(|| black_box(app.world_mut().run_system(system).expect("the system runs"))),
    );
    group.finish();

    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    group.bench_function("dome 2M triangles", |b| {
        b.iter(|| black_box(Bvh::build(&[&big])))
    });
    group.finish();
}

/// Curvature of `m` with `options`, once with the principal directions and once without.
fn bench_fields(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    m: &Mesh,
    options: cupola_core::dome::curvature::CurvatureOptions,
) {
    for directions in [true, false] {
        let options = cupola_core::dome::curvature::CurvatureOptions {
            directions,
            ..options
        };
        let what = if directions {
            "K, H, k1, k2, directions"
        } else {
            "K, H, k1, k2"
        };
        group.bench_function(format!("{name}, {what}"), |b| {
            b.iter(|| {
                black_box(
                    cupola_core::dome::curvature::curvature(m, &options).expect("a valid dome"),
                )
            })
        });
    }
}

fn bench_curvature(c: &mut Criterion) {
    let mut group = c.benchmark_group("curvature");
    group.sample_size(10);
    for n in [500, 1000, 2000] {
        let m = dome(n);
        let name = format!("dome {} vertices", m.positions.len());
        bench_fields(&mut group, &name, &m, Default::default());
    }
    // A noisy scan of the demo dome (2 mm) at 1 M vertices, with the smoothing radius
    // `for_mesh` chooses for it (8 edge lengths: 64 rounds of one-ring averaging).
    let noisy = cupola_core::generate::dome::shell_with(
        &cupola_core::generate::dome::DomeSpec::default(),
        cupola_core::generate::dome::Variant::Noisy,
        2000,
        500,
    );
    let (smoothed, _) =
        cupola_core::dome::curvature::CurvatureOptions::for_mesh(&noisy).expect("a valid dome");
    let name = format!(
        "noisy dome {} vertices smoothed over {:.2} m",
        noisy.positions.len(),
        smoothed.smoothing_m
    );
    bench_fields(&mut group, &name, &noisy, smoothed);
    group.finish();
}

/// The whole segmentation (curvature, sectors, zones at 1:100) of the demo dome on finer
/// grids: about 250 k, 1 M and 4 M vertices.
fn bench_segmentation(c: &mut Criterion) {
    use cupola_core::generate::dome::{DomeSpec, Variant, shell_with};
    let mut group = c.benchmark_group("segmentation");
    group.sample_size(10);
    let spec = DomeSpec::default();
    let options = cupola_core::dome::SegmentOptions::default();
    for (columns, rows) in [(1000, 250), (2000, 500), (4000, 1000)] {
        let m = shell_with(&spec, Variant::Quads, columns, rows);
        let progress = cupola_core::progress::Progress::default();
        group.bench_function(format!("demo dome {} vertices", m.positions.len()), |b| {
            b.iter(|| {
                black_box(
                    cupola_core::dome::segment_dome(&m, &options, &progress)
                        .expect("the demo dome segments"),
                )
            })
        });
    }
    group.finish();
}

/// Segmentation and AMOP together (`cupola develop` without the printing) of the demo dome
/// as quad grids of about 250 k, 1 M and 4 M quads, to check the growth is linear; and the
/// development alone at 1 M.
fn bench_development(c: &mut Criterion) {
    use cupola_core::dome::development::{DevelopOptions, develop};
    use cupola_core::dome::{SegmentOptions, segment_dome};
    use cupola_core::generate::dome::{DomeSpec, Variant, shell_with};
    let mut group = c.benchmark_group("development");
    group.sample_size(10);
    let spec = DomeSpec::default();
    let progress = cupola_core::progress::Progress::default();
    for (columns, rows) in [(1000, 250), (2000, 500), (4000, 1000)] {
        let m = shell_with(&spec, Variant::Quads, columns, rows);
        let quads = columns * rows;
        group.bench_function(format!("segmentation + AMOP, {quads} quads"), |b| {
            b.iter(|| {
                let seg = segment_dome(&m, &SegmentOptions::default(), &progress)
                    .expect("the demo dome segments");
                black_box(
                    develop(&m, &seg, &DevelopOptions::default(), &progress)
                        .expect("the demo dome develops"),
                )
            })
        });
        if quads == 1_000_000 {
            let seg = segment_dome(&m, &SegmentOptions::default(), &progress).unwrap();
            group.bench_function(format!("AMOP alone, {quads} quads"), |b| {
                b.iter(|| black_box(develop(&m, &seg, &DevelopOptions::default(), &progress)))
            });
        }
    }
    group.finish();
}

/// Survey reconstruction of the bundled hall (810 points) at 0, 2 and 3 levels of
/// subdivision, of a dense survey (a 100 × 100 grid of points on one wall), and the hall's
/// distance to its ground truth as `cupola reconstruct --truth` measures it.
fn bench_reconstruction(c: &mut Criterion) {
    use cupola_core::survey::SurveyPoint;
    use cupola_core::survey::reconstruct::{ReconstructOptions, reconstruct};
    let mut group = c.benchmark_group("reconstruction");
    group.sample_size(20);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let survey = cupola_core::survey::read_csv(&root.join("assets/neoria/survey.csv"))
        .expect("the bundled survey");
    let georef = cupola_core::generate::neoria_georef();
    let progress = cupola_core::progress::Progress::default();
    let options = |subdivide| ReconstructOptions {
        subdivide,
        ..ReconstructOptions::default()
    };
    for levels in [0, 2, 3] {
        group.bench_function(format!("hall, 810 points, {levels} levels"), |b| {
            b.iter(|| black_box(reconstruct(&survey, &georef, &options(levels), &progress)))
        });
    }
    let mut rng = Rng::new(5);
    let dense: Vec<SurveyPoint> = (0..10_000)
        .map(|k| SurveyPoint {
            id: format!("D{k}"),
            position: cupola_core::georef::Enh::new(
                (k % 100) as f64 * 0.2 + 0.001 * rng.unit(),
                0.002 * rng.unit(),
                (k / 100) as f64 * 0.1 + 0.001 * rng.unit(),
            ),
            code: "WALL_DENSE_IN".to_owned(),
        })
        .collect();
    group.bench_function("one wall, 10 000 points, 0 levels", |b| {
        b.iter(|| {
            black_box(reconstruct(
                &dense,
                &cupola_core::georef::Georef::local(),
                &options(0),
                &progress,
            ))
        })
    });
    let rec = reconstruct(&survey, &georef, &options(2), &progress).expect("the hall");
    let bvh =
        cupola_core::survey::reconstruct::truth_today(&root.join("assets/neoria/hall_truth.glb"))
            .expect("the truth");
    let model: Vec<&Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
    group.bench_function("hall against its truth, every 10 cm", |b| {
        b.iter(|| black_box(cupola_core::geometry::deviation(&model, &bvh, 0.1, 1.0)))
    });
    group.finish();
}

/// An oval dome of `n` × `n` quads (2·n² triangles), semi-axes 12 × 9 m, 10 m high.
fn oval_dome(n: usize) -> Mesh {
    let mut m = dome(n);
    for p in &mut m.positions {
        *p = Vec3::new(p.x * 1.2, p.y, p.z * 0.9);
    }
    m
}

/// Incoherent rays as a baker casts them: from random points inside the dome (or round the
/// hall), in random directions over the whole sphere.
fn incoherent_rays(count: usize, seed: u64, lo: Vec3, hi: Vec3) -> Vec<Ray> {
    let mut rng = Rng::new(seed);
    (0..count)
        .map(|_| {
            let o = Vec3::new(
                rng.range(lo.x, hi.x),
                rng.range(lo.y, hi.y),
                rng.range(lo.z, hi.z),
            );
            let d = loop {
                let d = Vec3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                );
                if d.length_squared() > 1e-3 && d.length_squared() <= 1.0 {
                    break d.normalize();
                }
            };
            Ray::new(o, d)
        })
        .collect()
}

/// The rays as whole segments (`0 < t < ∞`), for the streams.
fn segments_of(rays: &[Ray]) -> Vec<Segment> {
    rays.iter()
        .map(|&ray| Segment {
            ray,
            t_min: 0.0,
            t_max: f32::INFINITY,
        })
        .collect()
}

/// Writes 4-byte little-endian words to `path`: the anchor scripts' input.
fn write_words(path: &std::path::Path, words: impl Iterator<Item = [u8; 4]>) {
    let bytes: Vec<u8> = words.flatten().collect();
    std::fs::write(path, bytes).expect("the anchor's input");
}

/// The coordinates of `points` as little-endian `f32` words, x, y, z in turn.
fn vec3_words(points: &[Vec3]) -> impl Iterator<Item = [u8; 4]> + '_ {
    points
        .iter()
        .flat_map(|p| p.to_array())
        .map(f32::to_le_bytes)
}

/// A mesh for an anchor script: `positions.f32` and `indices.u32` in `folder`.
fn write_anchor_mesh(folder: &std::path::Path, mesh: &Mesh) {
    write_words(&folder.join("positions.f32"), vec3_words(&mesh.positions));
    write_words(
        &folder.join("indices.u32"),
        mesh.indices.iter().map(|i| i.to_le_bytes()),
    );
}

/// Runs the anchor script `script` on `folder` with `python`: the one line of JSON it prints,
/// or `None`, said on standard error, when it cannot run or fails.
fn run_anchor(
    anchor: &str,
    python: &std::ffi::OsStr,
    script: &std::path::Path,
    folder: &std::path::Path,
) -> Option<serde_json::Value> {
    match std::process::Command::new(python)
        .arg(script)
        .arg(folder)
        .output()
    {
        Ok(out) if out.status.success() => {
            let json = serde_json::from_slice(&out.stdout).ok();
            if json.is_none() {
                eprintln!("{anchor} anchor: no JSON from {}", script.display());
            }
            json
        }
        Ok(out) => {
            eprintln!(
                "{anchor} anchor: {} failed: {}",
                script.display(),
                String::from_utf8_lossy(&out.stderr)
            );
            None
        }
        Err(e) => {
            eprintln!(
                "{anchor} anchor: cannot run {}: {e}",
                python.to_string_lossy()
            );
            None
        }
    }
}

/// The oval dome's rays through Embree 4 (`benches/embree_anchor.py`, run by the Python that
/// `CUPOLA_EMBREE_PYTHON` names) and through the BVH, in the same run, one thread each and
/// timed alike (best of five passes over every ray, in three rounds of both): the ratio to the
/// issue's anchor.
fn embree_anchor(python: &std::ffi::OsStr, mesh: &Mesh, bvh: &Bvh, rays: &[Ray]) {
    let folder = tempfile::tempdir().expect("a temporary folder");
    write_anchor_mesh(folder.path(), mesh);
    let origins: Vec<Vec3> = rays.iter().map(|r| r.origin).collect();
    let directions: Vec<Vec3> = rays.iter().map(|r| r.dir).collect();
    write_words(&folder.path().join("origins.f32"), vec3_words(&origins));
    write_words(
        &folder.path().join("directions.f32"),
        vec3_words(&directions),
    );
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/embree_anchor.py");
    let embree_once = || run_anchor("Embree", python, &script, folder.path());
    let best_of_five = |query: &dyn Fn(&Ray) -> bool| {
        (0..5)
            .map(|_| {
                let start = std::time::Instant::now();
                black_box(rays.iter().filter(|r| query(r)).count());
                rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6
            })
            .fold(0.0, f64::max)
    };
    let segments = segments_of(rays);
    let mut stream_hits = vec![None; rays.len()];
    let mut stream_blocked = vec![false; rays.len()];
    let best_stream = |query: &mut dyn FnMut()| {
        (0..5)
            .map(|_| {
                let start = std::time::Instant::now();
                query();
                rays.len() as f64 / start.elapsed().as_secs_f64() / 1e6
            })
            .fold(0.0, f64::max)
    };
    let hits = rays
        .iter()
        .filter(|r| bvh.cast(r, 0.0, f32::INFINITY).is_some())
        .count();
    println!(
        "Embree anchor: oval dome of {} triangles, {} incoherent rays, one thread, best of 5 \
         passes; Embree then Cupola, three rounds (this VM's speed drifts within a run)",
        bvh.triangle_count(),
        rays.len()
    );
    // (ours, Embree's, our streams') best over the rounds, closest hit then any hit.
    let mut best = [(0.0f64, 0.0f64, 0.0f64); 2];
    for round in 1..=3 {
        let Some(embree) = embree_once() else { return };
        let ours = [
            best_of_five(&|r| bvh.cast(r, 0.0, f32::INFINITY).is_some()),
            best_of_five(&|r| bvh.occluded(r, 0.0, f32::INFINITY)),
        ];
        let streams = [
            best_stream(&mut || {
                bvh.cast_stream(&segments, &mut stream_hits);
                black_box(&stream_hits);
            }),
            best_stream(&mut || {
                bvh.occluded_stream(&segments, &mut stream_blocked);
                black_box(&stream_blocked);
            }),
        ];
        for (k, (name, key)) in [("closest hit", "closest"), ("any hit", "any")]
            .into_iter()
            .enumerate()
        {
            let theirs = embree[key].as_f64().unwrap_or(f64::NAN);
            best[k] = (
                best[k].0.max(ours[k]),
                best[k].1.max(theirs),
                best[k].2.max(streams[k]),
            );
            println!(
                "  round {round}  {name:<11}  Cupola {:.3} M rays/s  Embree {theirs:.3} M rays/s \
                 (threads {})  ratio {:.2}; Cupola's streams {:.3} M rays/s, ratio {:.2}",
                ours[k],
                embree[format!("{key}_threads")],
                ours[k] / theirs,
                streams[k],
                streams[k] / theirs
            );
        }
        if round == 1 {
            println!("  rays hit  Cupola {hits}  Embree {}", embree["hits"]);
        }
    }
    for (k, name) in ["closest hit", "any hit"].into_iter().enumerate() {
        println!(
            "  best       {name:<11}  Cupola {:.3} M rays/s  Embree {:.3} M rays/s  ratio {:.2}; \
             Cupola's streams {:.3} M rays/s, ratio {:.2}",
            best[k].0,
            best[k].1,
            best[k].0 / best[k].1,
            best[k].2,
            best[k].2 / best[k].1
        );
    }
}

/// Rays per second of the baker's two queries, one thread: closest hit (paths) and any hit
/// (shadow rays), incoherent, on the arsenal and on a 2 M-triangle oval dome; and a whole
/// draft bake of the arsenal at noon on all cores (rays counted by the baker).
fn bench_lighting(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let hall_bvh = hall_bvh(root);
    let b = hall_bvh.bounds();
    let hall_rays = incoherent_rays(1 << 16, 3, b.min, b.max);
    let oval = oval_dome(1000);
    let oval_bvh = Bvh::build(&[&oval]);
    let oval_rays = incoherent_rays(
        1 << 16,
        4,
        Vec3::new(-6.0, 0.5, -4.5),
        Vec3::new(6.0, 8.0, 4.5),
    );
    if let Some(python) = std::env::var_os("CUPOLA_EMBREE_PYTHON") {
        embree_anchor(&python, &oval, &oval_bvh, &oval_rays);
    }
    let mut group = c.benchmark_group("lighting");
    group.throughput(criterion::Throughput::Elements(1024));
    for (name, bvh, rays) in [
        (
            format!("arsenal ({} triangles)", hall_bvh.triangle_count()),
            &hall_bvh,
            &hall_rays,
        ),
        (
            format!("oval dome ({} triangles)", oval_bvh.triangle_count()),
            &oval_bvh,
            &oval_rays,
        ),
    ] {
        // 1024 rays an iteration, through one of the four queries.
        type Query = fn(&Bvh, &Ray) -> bool;
        let queries: [(&str, Query); 4] = [
            ("closest hit, 1024 incoherent rays", |b, r| {
                b.cast(r, 0.0, f32::INFINITY).is_some()
            }),
            ("any hit, 1024 incoherent rays", |b, r| {
                b.occluded(r, 0.0, f32::INFINITY)
            }),
            // The same rays down the two-way tree, for the ratio.
            ("closest hit, two-way tree", |b, r| {
                b.cast_binary(r, 0.0, f32::INFINITY).is_some()
            }),
            ("any hit, two-way tree", |b, r| {
                b.occluded_binary(r, 0.0, f32::INFINITY)
            }),
        ];
        for (what, query) in queries {
            let mut k = 0;
            group.bench_function(format!("{what}, {name}"), |b| {
                b.iter(|| {
                    let mut hits = 0;
                    for _ in 0..1024 {
                        k = (k + 1) % rays.len();
                        hits += query(bvh, &rays[k]) as u32;
                    }
                    black_box(hits)
                })
            });
        }
    }
    // The same rays as streams of 1024 (`Bvh::cast_stream`), each walk taking turns with
    // eleven others.
    for (name, bvh, rays) in [
        ("arsenal", &hall_bvh, &hall_rays),
        ("oval dome", &oval_bvh, &oval_rays),
    ] {
        let segments = segments_of(rays);
        let chunks: Vec<&[Segment]> = segments.chunks(1024).collect();
        let mut hits = vec![None; 1024];
        let mut blocked = vec![false; 1024];
        let mut k = 0;
        group.bench_function(format!("closest hit, streams of 1024, {name}"), |b| {
            b.iter(|| {
                k = (k + 1) % chunks.len();
                bvh.cast_stream(chunks[k], &mut hits);
                black_box(&hits);
            })
        });
        group.bench_function(format!("any hit, streams of 1024, {name}"), |b| {
            b.iter(|| {
                k = (k + 1) % chunks.len();
                bvh.occluded_stream(chunks[k], &mut blocked);
                black_box(&blocked);
            })
        });
    }
    group.finish();
    // The oval dome's streams on all cores: every ray once an iteration, a stream of 1024
    // each rayon task.
    let mut group = c.benchmark_group("lighting, all cores");
    group.throughput(criterion::Throughput::Elements(oval_rays.len() as u64));
    let segments = segments_of(&oval_rays);
    group.bench_function("closest hit, streams of 1024, oval dome", |b| {
        b.iter(|| {
            segments.par_chunks(1024).for_each(|chunk| {
                let mut hits = vec![None; chunk.len()];
                oval_bvh.cast_stream(chunk, &mut hits);
                black_box(&hits);
            })
        })
    });
    group.bench_function("any hit, streams of 1024, oval dome", |b| {
        b.iter(|| {
            segments.par_chunks(1024).for_each(|chunk| {
                let mut blocked = vec![false; chunk.len()];
                oval_bvh.occluded_stream(chunk, &mut blocked);
                black_box(&blocked);
            })
        })
    });
    group.finish();
    let scene =
        cupola_core::scene::load(&root.join("scenes/neoria.ron")).expect("the bundled scene");
    let lighting = scene.lighting.clone().expect("the hall has presets");
    let noon = lighting.preset("noon").expect("a noon preset");
    let options = cupola_core::lighting::BakeOptions::draft();
    let progress = cupola_core::progress::Progress::default();
    let rays = cupola_core::lighting::bake_scene(&scene, noon, &options, &progress)
        .expect("the bake")
        .iter()
        .map(|m| m.stats.rays)
        .sum::<u64>();
    let mut group = c.benchmark_group("bake");
    group.sample_size(10);
    group.throughput(criterion::Throughput::Elements(rays));
    group.bench_function("arsenal at noon, draft, all cores (rays)", |b| {
        b.iter(|| {
            black_box(
                cupola_core::lighting::bake_scene(&scene, noon, &options, &progress)
                    .expect("the bake"),
            )
        })
    });
    // A large model: the 2 M-triangle oval dome, lightmapped inside (its UV1 the grid's,
    // 512² texels), under a high sun that only its shadow rays meet and a clear sky seen
    // through its open base. Its tree outgrows the caches, so the rays go as streams.
    let oval = lit_oval_dome(1000);
    let oval_bvh = Bvh::build(&[&oval]);
    let map = cupola_core::lighting::rasterize(&[&oval], 512, 512);
    let lights = Lights {
        sun: Some(SunLight {
            to_sun: Vec3::new(0.3, 0.7, 0.2).normalize(),
            illuminance: Vec3::splat(100_000.0),
            angular_radius: cupola_core::lighting::SUN_ANGULAR_RADIUS,
        }),
        sky: Some(Sky {
            model: SkyModel::CieClear,
            zenith: Vec3::splat(3000.0),
        }),
        points: vec![],
        directional: vec![],
    };
    let surfaces = [Surface::of(Vec3::splat(0.6))];
    let bake_dome = || {
        cupola_core::lighting::bake(&oval_bvh, &surfaces, &map, &lights, &options, &progress)
            .expect("the bake")
    };
    group.throughput(criterion::Throughput::Elements(bake_dome().1.rays));
    group.bench_function(
        "oval dome of 2 M triangles, inside, draft, all cores (rays)",
        |b| b.iter(|| black_box(bake_dome())),
    );
    group.finish();
}

/// [`oval_dome`] with lightmap coordinates from its grid and normals facing in, as it is
/// wound, for a bake of its inside.
fn lit_oval_dome(n: usize) -> Mesh {
    let mut m = oval_dome(n);
    m.uv1 = (0..=n)
        .flat_map(|i| (0..=n).map(move |j| glam::Vec2::new(j as f32, i as f32) / n as f32))
        .map(|uv| uv * 0.98 + 0.01)
        .collect();
    m.compute_normals();
    m
}

/// The models the unwrap is benched on: (name, its primitives with no UV1, texels a metre).
fn unwrap_cases(root: &std::path::Path, shipped_dome: bool) -> Vec<(String, Vec<Primitive>, f64)> {
    use cupola_core::generate::dome::{DomeSpec, Variant, shell_with};
    let bare = |mut prims: Vec<Primitive>| {
        for p in &mut prims {
            p.mesh.uv1.clear();
        }
        prims
    };
    let read = |path: &str| {
        bare(cupola_core::io::gltf::read_primitives(&root.join(path)).expect("a bundled model"))
    };
    let oval = Primitive {
        node: "dome".into(),
        node_index: 0,
        mesh_index: 0,
        primitive: 0,
        mesh: shell_with(&DomeSpec::default(), Variant::Quads, 96, 24),
        world: glam::Mat4::IDENTITY,
        material: None,
    };
    let mut cases = vec![
        ("oval dome 96 × 24 cells".to_owned(), bare(vec![oval]), 8.0),
        ("hall".to_owned(), read("assets/neoria/hall.glb"), 5.0),
    ];
    if shipped_dome {
        cases.push((
            "shipped dome".to_owned(),
            read("assets/pisa/dome_quads.glb"),
            8.0,
        ));
    }
    cases
}

/// One mesh of every primitive, placed in the scene, for xatlas and for counting texels.
fn placed(prims: &[Primitive]) -> Mesh {
    let mut all = Mesh::default();
    for p in prims {
        all.append(&p.mesh.transformed(&p.world));
    }
    all
}

/// The shares of an atlas of `width × height` that a model's charts (`corners`: one UV1 per
/// entry of the index list) take: their area, and the texels the baker lights (those a chart
/// touches, as [`cupola_core::lighting::rasterize`] finds them).
fn atlas_shares(mesh: &Mesh, corners: &[glam::Vec2], width: u32, height: u32) -> (f64, f64) {
    let size = glam::Vec2::new(width as f32, height as f32);
    let area: f64 = corners
        .chunks_exact(3)
        .map(|t| {
            let [a, b, c] = [t[0] * size, t[1] * size, t[2] * size];
            ((b - a).perp_dot(c - a).abs() / 2.0) as f64
        })
        .sum();
    let charted =
        cupola_core::lighting::with_corner_uv1(mesh, corners).expect("one coordinate a corner");
    let lit = cupola_core::lighting::rasterize(&[&charted], width, height).utilisation();
    (area / (width as f64 * height as f64), lit as f64)
}

/// The unwrap beside xatlas (`benches/xatlas_anchor.py`, run by the Python that
/// `CUPOLA_XATLAS_PYTHON` names) on the same meshes, at the same density, padding and largest
/// chart: the atlas each makes, the share of it their charts cover (by area, and in texels
/// the baker lights, counted alike for both) and the time each took, both on all cores.
/// xatlas's own utilisation is printed too: it counts its own way, and reads higher than
/// either count here.
fn xatlas_anchor(python: &std::ffi::OsStr, root: &std::path::Path) {
    use cupola_core::lighting::{MAX_CHART_TEXELS, PADDING_TEXELS, unwrap};
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/xatlas_anchor.py");
    println!(
        "xatlas anchor: the same meshes, density, padding ({PADDING_TEXELS} texels) and largest \
         chart ({MAX_CHART_TEXELS} texels); shares of the atlas by chart area, and in texels lit \
         (counted alike)"
    );
    for (name, prims, tpm) in unwrap_cases(root, true) {
        let mesh = placed(&prims);
        let start = std::time::Instant::now();
        let ours = unwrap(
            &prims,
            1.0,
            tpm,
            &cupola_core::progress::Progress::default(),
        )
        .expect("the unwrap");
        let seconds = start.elapsed().as_secs_f64();
        let corners: Vec<glam::Vec2> = ours.corners.concat();
        let (area, lit) = atlas_shares(&mesh, &corners, ours.width, ours.height);
        println!(
            "  {name}, {} triangles, {tpm} texels a metre",
            mesh.triangle_count()
        );
        println!(
            "    Cupola  {:>4} charts  {:>4} × {:<4}  area {area:.3}  lit {lit:.3}  {seconds:.2} s",
            ours.charts, ours.width, ours.height
        );
        let folder = tempfile::tempdir().expect("a temporary folder");
        write_anchor_mesh(folder.path(), &mesh);
        for brute_force in [false, true] {
            let settings = serde_json::json!({
                "texels_per_metre": tpm,
                "padding": PADDING_TEXELS,
                "max_chart_size": MAX_CHART_TEXELS,
                "brute_force": brute_force,
            });
            std::fs::write(folder.path().join("settings.json"), settings.to_string())
                .expect("the anchor's input");
            let Some(theirs) = run_anchor("xatlas", python, &script, folder.path()) else {
                return;
            };
            let corners: Vec<glam::Vec2> = std::fs::read(folder.path().join("corners.f32"))
                .expect("xatlas's coordinates")
                .chunks_exact(8)
                .map(|c| {
                    let f = |k: usize| f32::from_le_bytes(c[k..k + 4].try_into().unwrap());
                    glam::Vec2::new(f(0), f(4))
                })
                .collect();
            let (w, h) = (
                theirs["width"].as_u64().unwrap_or(0) as u32,
                theirs["height"].as_u64().unwrap_or(0) as u32,
            );
            let (their_area, their_lit) = atlas_shares(&mesh, &corners, w, h);
            println!(
                "    xatlas  {:>4} charts  {w:>4} × {h:<4}  area {their_area:.3}  lit {their_lit:.3}  \
                 {:.2} s  (its own figure {:.3}{})  Cupola ÷ xatlas: area {:.2}, lit {:.2}",
                theirs["charts"],
                theirs["seconds"].as_f64().unwrap_or(f64::NAN),
                theirs["utilization"].as_f64().unwrap_or(f64::NAN),
                if brute_force {
                    ", brute-force packing"
                } else {
                    ""
                },
                area / their_area,
                lit / their_lit
            );
        }
    }
}

/// The lightmap unwrap of models without UV1 (uvunwrap, on all cores), beside xatlas when
/// `CUPOLA_XATLAS_PYTHON` is set.
fn bench_unwrap(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    if let Some(python) = std::env::var_os("CUPOLA_XATLAS_PYTHON") {
        xatlas_anchor(&python, root);
    }
    let mut group = c.benchmark_group("unwrap");
    group.sample_size(10);
    for (name, prims, tpm) in unwrap_cases(root, false) {
        group.bench_function(format!("{name}, {tpm} texels a metre, all cores"), |b| {
            b.iter(|| {
                black_box(
                    cupola_core::lighting::unwrap(
                        &prims,
                        1.0,
                        tpm,
                        &cupola_core::progress::Progress::default(),
                    )
                    .expect("the unwrap"),
                )
            })
        });
    }
    group.finish();
}

fn bench_measuring(c: &mut Criterion) {
    use cupola_core::restoration::{placed_meshes, scene_quantities};
    let mut group = c.benchmark_group("measuring");
    group.sample_size(10);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = cupola_core::scene::load(&root.join("scenes/neoria.ron")).expect("the hall");
    let meshes = placed_meshes(&scene).expect("its model");
    for (h, name) in [(0, "crown"), (1, "west door"), (2, "east patches")] {
        group.bench_function(format!("quantities of the {name} (all cores)"), |b| {
            b.iter(|| black_box(scene_quantities(&scene, &meshes, h, 1).expect("figures")))
        });
    }
    let refs: Vec<&Mesh> = meshes.iter().map(|m| &m.mesh).collect();
    let bvh = Bvh::build(&refs);
    let g = &scene.georeference;
    let corners: Vec<_> = [(1.0, 260.5), (1.0, 259.5), (2.2, 259.5), (2.2, 260.5)]
        .iter()
        .map(|&(h, n)| cupola_core::georef::Enh::new(502_124.9, 3_929_000.0 + n, h))
        .collect();
    group.bench_function(
        "a 1.2 m² region on the west door, 40 000 rays (all cores)",
        |b| {
            b.iter(|| {
                black_box(
                    cupola_core::visit::region(&bvh, g, &corners, glam::DVec3::X)
                        .expect("a region"),
                )
            })
        },
    );
    group.finish();
}

/// A point cloud of `n` points scanned off a 10 m hemisphere with 2 mm of noise, in GGRS87.
fn dome_cloud(n: usize) -> cupola_core::io::cloud::Cloud {
    let mut rng = Rng::new(0xC10D);
    let points = (0..n)
        .map(|_| {
            let z = rng.unit() * 10.0;
            let lambda = rng.unit() * std::f64::consts::TAU;
            let rho = (100.0 - z * z).sqrt();
            let r = 1.0 + 0.0002 * rng.gaussian();
            glam::DVec3::new(
                502_130.0 + rho * lambda.cos() * r,
                3_929_240.0 + rho * lambda.sin() * r,
                12.0 + z * r,
            )
        })
        .collect();
    cupola_core::io::cloud::Cloud {
        points,
        ..Default::default()
    }
}

/// A scanned dome's cloud made ready for the walkthrough (placed, indexed, its colours and
/// pieces), its pieces' meshes, and a pick of the point under the cursor, at 1 M and 5 M
/// points (`-- clouds`).
fn bench_clouds(c: &mut Criterion) {
    use cupola_core::georef::{Enh, Georef};
    use cupola_core::visit::{CameraView, ScanPoints, cloud_spread};
    let mut group = c.benchmark_group("clouds");
    group.sample_size(10);
    let georef = Georef {
        crs: "GGRS87".into(),
        origin: Enh::new(502_130.0, 3_929_240.0, 12.0),
    };
    for n in [1_000_000, 5_000_000] {
        let cloud = dome_cloud(n);
        let prepare = || {
            ScanPoints::prepare(
                cloud.clone(),
                "dome.laz".into(),
                cupola_core::io::model::Coordinates::Crs,
                &georef,
                glam::Mat4::IDENTITY,
            )
        };
        group.bench_function(
            format!("prepare {} M points (all cores)", n / 1_000_000),
            |b| b.iter(|| black_box(prepare())),
        );
        let scan = prepare();
        group.bench_function(format!("piece meshes of {} M points", n / 1_000_000), |b| {
            b.iter(|| black_box(cupola::cloud_pieces::piece_meshes(&scan)))
        });
        // From the floor's middle, 1.6 m up, looking up at the dome through the cursor.
        let view = CameraView {
            camera: bevy::math::Mat4::look_at_rh(
                Vec3::new(0.0, 1.6, 0.0),
                Vec3::new(3.0, 8.0, -2.0),
                Vec3::Y,
            )
            .inverse(),
            fov_y: std::f32::consts::FRAC_PI_4,
            viewport: glam::Vec2::new(1920.0, 1080.0),
        };
        let spread = cloud_spread(&view);
        let mut rng = Rng::new(7);
        let pixels: Vec<glam::Vec2> = (0..256)
            .map(|_| glam::Vec2::new(rng.unit() as f32 * 1920.0, rng.unit() as f32 * 1080.0))
            .collect();
        let mut k = 0;
        group.bench_function(format!("pick a point of {} M", n / 1_000_000), |b| {
            b.iter(|| {
                k = (k + 1) % pixels.len();
                black_box(scan.pick(&view.ray(pixels[k]), spread, f32::INFINITY))
            })
        });
    }
    group.finish();
}

/// Drawings of the bundled hall: a plan's cut alone, its lines beyond, and the shaded raster.
fn bench_drawing(c: &mut Criterion) {
    use cupola_core::drawing::{DrawingOptions, View, drawing, section_outline};
    use cupola_core::restoration::{placed_meshes, shown_meshes};
    let mut group = c.benchmark_group("drawing");
    group.sample_size(10);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = cupola_core::scene::load(&root.join("scenes/neoria.ron")).expect("the hall");
    let placed = placed_meshes(&scene).expect("its model");
    let shown = shown_meshes(&scene, &placed, None);
    let meshes: Vec<&Mesh> = shown.iter().map(|m| &m.mesh).collect();
    let plane = cupola_core::drawing::CutPlane {
        point: glam::DVec3::new(0.0, 0.9, 0.0),
        normal: glam::DVec3::Y,
    };
    group.bench_function("the hall's outline at H 1.5 m", |b| {
        b.iter(|| black_box(section_outline(&meshes, &plane, 1e-4)))
    });
    let view = View::Plan { height: 1.5 };
    let progress = cupola_core::progress::Progress::default();
    for (name, shaded) in [("lines", false), ("lines and raster", true)] {
        let options = DrawingOptions {
            shaded,
            ..Default::default()
        };
        group.bench_function(
            format!("the hall's plan at 1:50, {name} (all cores)"),
            |b| {
                b.iter(|| {
                    black_box(
                        drawing(&meshes, &scene.georeference, &view, &options, &progress)
                            .expect("a plan"),
                    )
                })
            },
        );
    }
    group.finish();
}

/// One reading of the exposure meter in the hall, from the quay and from inside: the rays of
/// the metering pattern, each lit in real time by the noon sun with its shadow ray (the
/// walkthrough's most expensive reading; a baked one looks a texel up instead).
fn bench_exposure(c: &mut Criterion) {
    use cupola_core::lighting::{ShownLights, SunLight, direct_luminance, meter};
    use cupola_core::visit::CameraView;
    let mut group = c.benchmark_group("exposure");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = cupola_core::scene::load(&root.join("scenes/neoria.ron")).expect("the hall");
    let bvh = hall_bvh(root);
    let g = &scene.georeference;
    let lights = ShownLights {
        suns: vec![SunLight {
            to_sun: Vec3::new(0.2, 0.8, 0.5).normalize(),
            illuminance: Vec3::splat(85_000.0),
            angular_radius: 0.0,
        }],
        lamps: Vec::new(),
        ambient: 5000.0,
    };
    for name in ["quay", "west door"] {
        let vp = scene.viewpoint(name).expect("a viewpoint");
        let camera =
            glam::Mat4::look_at_rh(g.to_local(vp.eye), g.to_local(vp.target), Vec3::Y).inverse();
        let view = CameraView {
            camera,
            fov_y: std::f32::consts::FRAC_PI_4,
            viewport: glam::Vec2::new(1280.0, 720.0),
        };
        group.bench_function(format!("a reading from the {name}, real time"), |b| {
            b.iter(|| {
                black_box(meter(&view, |ray| {
                    let hit = bvh.cast(ray, 0.0, f32::INFINITY)?;
                    let n = if hit.normal.dot(ray.dir) > 0.0 {
                        -hit.normal
                    } else {
                        hit.normal
                    };
                    Some(direct_luminance(&bvh, ray.at(hit.t), n, &lights))
                }))
            })
        });
    }
    group.finish();
}

criterion_group!(
    benches,
    bench,
    bench_exposure,
    bench_drawing,
    bench_curvature,
    bench_segmentation,
    bench_development,
    bench_reconstruction,
    bench_lighting,
    bench_unwrap,
    bench_measuring,
    bench_clouds
);
criterion_main!(benches);
