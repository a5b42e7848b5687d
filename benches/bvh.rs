//! Ray queries and BVH builds on the arsenal demo and on a dense dome-like grid.
//! Run with `cargo bench --bench bvh`; figures are per ray, one thread.

use criterion::{Criterion, criterion_group, criterion_main};
use cupola::bvh::{Bvh, Ray};
use cupola::generate::rng::Rng;
use cupola::mesh::Mesh;
use glam::Vec3;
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
    let hall: Vec<Mesh> = cupola::gltf_io::read_meshes(&root.join("assets/neoria/hall.glb"))
        .expect("the bundled hall")
        .into_iter()
        .map(|m| m.mesh)
        .collect();
    let refs: Vec<&Mesh> = hall.iter().collect();
    let hall_bvh = Bvh::build(&refs);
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
    let big = dome(1000);
    let big_bvh = Bvh::build(&[&big]);
    let dome_rays = rays(4096, 2);
    c.bench_function(
        &format!("ray/dome ({} triangles)", big_bvh.triangle_count()),
        |b| {
            b.iter(|| {
                i = (i + 1) % dome_rays.len();
                black_box(big_bvh.cast(&dome_rays[i], 0.0, f32::INFINITY))
            })
        },
    );
    let mut group = c.benchmark_group("build");
    group.sample_size(10);
    group.bench_function("dome 2M triangles", |b| {
        b.iter(|| black_box(Bvh::build(&[&big])))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
