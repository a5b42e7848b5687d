//! Invariant: results do not depend on the number of threads. Each computation runs on a
//! one-thread rayon pool and on a pool of several, on meshes large enough to be split into
//! many tasks, and the results are compared bit for bit.

use cupola_core::dome::curvature::{Curvature, CurvatureOptions, GaussianEstimator, curvature};
use cupola_core::dome::{SegmentOptions, segment_dome};
use cupola_core::generate::dome::{DomeSpec, Variant, shell_with};
use cupola_core::geometry::Mesh;
use cupola_core::geometry::{Bvh, Ray};
use cupola_core::progress::Progress;
use glam::Vec3;

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

/// Every field as bits, so that NaN and −0 compare too.
fn bits(k: &Curvature) -> Vec<u64> {
    let mut out = Vec::new();
    for field in [&k.gaussian, &k.mean, &k.k1, &k.k2, &k.area] {
        out.extend(field.iter().map(|v| v.to_bits()));
    }
    out.extend(
        k.dir1
            .iter()
            .flat_map(|d| d.to_array().map(|c| c.to_bits() as u64)),
    );
    out.extend(k.boundary.iter().map(|b| *b as u64));
    out.push(k.degenerate as u64);
    out
}

/// About 150 k vertices: more than two blocks, runs and BVH tasks each.
fn dome(variant: Variant) -> Mesh {
    shell_with(&DomeSpec::default(), variant, 600, 250)
}

#[test]
fn curvature_is_the_same_on_one_thread_and_on_several() {
    for (variant, options) in [
        (Variant::Quads, CurvatureOptions::default()),
        (
            Variant::Noisy,
            CurvatureOptions {
                smoothing_m: 0.3,
                gaussian: GaussianEstimator::Fitted,
                directions: true,
            },
        ),
    ] {
        let m = dome(variant);
        assert!(m.positions.len() > 100_000);
        let one = on_threads(1, || curvature(&m, &options).unwrap());
        let many = on_threads(5, || curvature(&m, &options).unwrap());
        assert!(bits(&one) == bits(&many), "{variant:?}: results differ");
    }
}

#[test]
fn segmentation_is_the_same_on_one_thread_and_on_several() {
    let m = dome(Variant::Irregular);
    let options = SegmentOptions::default();
    let run = || {
        let s = segment_dome(&m, &options, &Progress::default()).unwrap();
        // The zone file holds every result but the timings.
        let text = ron::to_string(&s).unwrap();
        (text, bits(&s.curvature))
    };
    let one = on_threads(1, run);
    let many = on_threads(3, run);
    assert!(one == many, "the segmentations differ");
}

#[test]
fn the_development_is_the_same_on_one_thread_and_on_several() {
    use cupola_core::dome::development::{DevelopOptions, develop};
    let m = dome(Variant::Irregular);
    let seg = segment_dome(&m, &SegmentOptions::default(), &Progress::default()).unwrap();
    let run = || {
        let d = develop(&m, &seg, &DevelopOptions::default(), &Progress::default()).unwrap();
        d.islands
            .iter()
            .flat_map(|i| i.plane.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]))
            .collect::<Vec<u64>>()
    };
    assert!(
        on_threads(1, run) == on_threads(3, run),
        "the developments differ"
    );
}

#[test]
fn the_bvh_answers_the_same_built_on_one_thread_or_several() {
    let m = dome(Variant::Irregular);
    let one = on_threads(1, || Bvh::build(&[&m]));
    let many = on_threads(4, || Bvh::build(&[&m]));
    let mut rng = cupola_core::generate::Rng::new(7);
    for _ in 0..2000 {
        let origin = Vec3::new(0.0, 8.0, 0.0);
        let dir = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-0.2, 1.0),
            rng.range(-1.0, 1.0),
        )
        .normalize();
        let ray = Ray::new(origin, dir);
        let (a, b) = (
            one.cast(&ray, 0.0, f32::INFINITY),
            many.cast(&ray, 0.0, f32::INFINITY),
        );
        assert_eq!(
            a.map(|h| (h.triangle, h.t.to_bits())),
            b.map(|h| (h.triangle, h.t.to_bits()))
        );
    }
}

#[test]
fn the_reconstruction_and_its_deviation_are_the_same_on_one_thread_and_on_several() {
    let survey =
        cupola_core::survey::read_csv(&super::root().join("assets/neoria/survey.csv")).unwrap();
    let georef = cupola_core::generate::neoria_georef();
    let run = || {
        let rec = cupola_core::survey::reconstruct::reconstruct(
            &survey,
            &georef,
            &Default::default(),
            &Progress::default(),
        )
        .unwrap();
        let meshes: Vec<&Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
        let bvh = Bvh::build(&meshes);
        let d = cupola_core::geometry::deviation(&meshes, &bvh, 0.5, 1.0);
        (rec, d.rms.to_bits(), d.area.to_bits())
    };
    let one = on_threads(1, run);
    let three = on_threads(3, run);
    assert!(one.0 == three.0, "the reconstruction differs");
    assert_eq!((one.1, one.2), (three.1, three.2));
}
