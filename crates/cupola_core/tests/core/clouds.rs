//! Point clouds as scanners write them (LAS, LAZ, E57, a face-less PLY): coordinates read back
//! to the file's own step in the CRS, colours and intensities kept; a dome's or a vault's cloud
//! meshed into its surface with its oculus and the holes of the scan left open; broken files
//! refused with the place, never a panic or a hang.

use super::temp_dir;
use cupola_core::generate::Rng;
use cupola_core::geometry::cloud_surface;
use cupola_core::io::cloud;
use glam::DVec3;
use std::path::Path;

/// A GGRS87 position near Chania, where f32 cannot hold millimetres.
const E0: f64 = 502_000.0;
const N0: f64 = 3_929_000.0;

/// Writes `points` as LAS (or LAZ, by the extension) with `scale` and an offset at the CRS
/// origin, with 16-bit colours and intensities.
pub fn write_las(path: &Path, points: &[DVec3], scale: f64) {
    let mut b = las::Builder::from((1, 4));
    b.point_format = las::point::Format::new(2).unwrap();
    let t = |offset: f64| las::Transform { scale, offset };
    b.transforms = las::Vector {
        x: t(E0),
        y: t(N0),
        z: t(0.0),
    };
    let mut w = las::Writer::from_path(path, b.into_header().unwrap()).unwrap();
    for (k, p) in points.iter().enumerate() {
        let c = (k % 256) as u16 * 257;
        w.write_point(las::Point {
            x: p.x,
            y: p.y,
            z: p.z,
            intensity: (k % 1000) as u16 * 60,
            color: Some(las::Color::new(c, 65535 - c, 32896)),
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();
}

/// `n` points spread evenly over a hemisphere of radius `r` from its springing up to
/// `top_deg` (an oculus above), `noise` metres off it along the normal, z up, in the CRS
/// about (E0, N0, 10 m); points inside `hole` (a box in local x, y) left out.
pub fn sampled_dome(
    n: usize,
    r: f64,
    top_deg: f64,
    noise: f64,
    hole: Option<(DVec3, DVec3)>,
    rng: &mut Rng,
) -> Vec<DVec3> {
    let top = r * top_deg.to_radians().sin();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        // Archimedes: height uniform is area uniform on a sphere.
        let z = rng.unit() * top;
        let lambda = rng.unit() * std::f64::consts::TAU;
        let rho = (r * r - z * z).sqrt();
        let normal = DVec3::new(rho * lambda.cos(), rho * lambda.sin(), z) / r;
        let p = normal * (r + noise * rng.gaussian());
        if let Some((lo, hi)) = hole
            && p.cmpge(lo).all()
            && p.cmple(hi).all()
        {
            continue;
        }
        out.push(p + DVec3::new(E0, N0, 10.0));
    }
    out
}

#[test]
fn las_and_laz_read_back_to_the_file_s_step_in_the_crs() {
    let dir = temp_dir("clouds-las");
    let mut rng = Rng::new(0x1A5);
    let points: Vec<DVec3> = (0..5000)
        .map(|_| {
            DVec3::new(
                E0 + 341.0 + rng.unit() * 30.0,
                N0 + 207.0 + rng.unit() * 20.0,
                rng.unit() * 12.0,
            )
        })
        .collect();
    for (file, scale) in [("hall.las", 0.001), ("hall.laz", 0.0001)] {
        let path = dir.path().join(file);
        write_las(&path, &points, scale);
        let c = cloud::read(&path).unwrap();
        assert_eq!(c.points.len(), points.len(), "{file}");
        assert!(
            c.format.starts_with(if file.ends_with("laz") {
                "LAZ 1.4"
            } else {
                "LAS 1.4"
            }),
            "{}",
            c.format
        );
        assert_eq!(c.scale_offset.unwrap()[0], (scale, E0), "{file}");
        let mut worst = 0.0f64;
        for (got, want) in c.points.iter().zip(&points) {
            // Exactly the file's integer times its scale plus its offset, in f64.
            for (g, w, off) in [
                (got.x, want.x, E0),
                (got.y, want.y, N0),
                (got.z, want.z, 0.0),
            ] {
                let n = ((w - off) / scale).round();
                assert_eq!(g, scale * n + off, "{file}: {g} against {w}");
                worst = worst.max((g - w).abs());
            }
        }
        assert!(worst <= scale / 2.0 + 1e-9, "{file}: {worst}");
        // 16-bit colours come down to 8 bits; intensities to 0..1.
        assert_eq!(c.colors.len(), points.len());
        assert_eq!(c.colors[3], [3, 252, 128], "{file}");
        assert!((c.intensity[7] - 420.0 / 65535.0).abs() < 1e-6, "{file}");
        println!(
            "{file}: worst departure {:.6} mm at a step of {} mm",
            worst * 1e3,
            scale * 1e3
        );
        // A scene opened on it takes its bounds from the header; one whose header's box was
        // left at zero by its writer (so it would read as local metres) from its points.
        let (lo, hi) = cloud::bounds(&path).unwrap();
        assert!(lo.x > E0 + 340.0 && hi.y < N0 + 228.0, "{lo} {hi}");
        if file.ends_with("las") {
            let mut bytes = std::fs::read(&path).unwrap();
            // Max and min of x, y, z: six doubles from byte 179.
            bytes[179..179 + 48].fill(0);
            let zeroed = dir.path().join("zeroed.las");
            std::fs::write(&zeroed, bytes).unwrap();
            let (lo, hi) = cloud::bounds(&zeroed).unwrap();
            let want = c
                .points
                .iter()
                .fold((c.points[0], c.points[0]), |(lo, hi), p| {
                    (lo.min(*p), hi.max(*p))
                });
            assert_eq!((lo, hi), want);
        }
    }
}

/// Writes `points` as an E57 scan of doubles with an intensity each.
pub fn write_e57(path: &Path, points: &[DVec3]) {
    use e57::{Record, RecordDataType, RecordName, RecordValue};
    let mut w = e57::E57Writer::from_file(path, "cupola-test").unwrap();
    let double = |name| Record {
        name,
        data_type: RecordDataType::F64,
    };
    let proto = vec![
        double(RecordName::CartesianX),
        double(RecordName::CartesianY),
        double(RecordName::CartesianZ),
        Record {
            name: RecordName::Intensity,
            data_type: RecordDataType::UNIT_F32,
        },
    ];
    let mut pc = w.add_pointcloud("scan-0", proto).unwrap();
    for (k, p) in points.iter().enumerate() {
        pc.add_point(vec![
            RecordValue::Double(p.x),
            RecordValue::Double(p.y),
            RecordValue::Double(p.z),
            RecordValue::Single((k % 100) as f32 / 100.0),
        ])
        .unwrap();
    }
    pc.finalize().unwrap();
    w.finalize().unwrap();
}

#[test]
fn an_e57_and_a_face_less_ply_read_as_clouds() {
    let dir = temp_dir("clouds-e57");
    let path = dir.path().join("scan.e57");
    {
        use e57::{Record, RecordDataType, RecordName, RecordValue};
        let mut w = e57::E57Writer::from_file(&path, "cupola-test").unwrap();
        let proto = vec![
            Record {
                name: RecordName::CartesianX,
                data_type: RecordDataType::F64,
            },
            Record {
                name: RecordName::CartesianY,
                data_type: RecordDataType::F64,
            },
            Record {
                name: RecordName::CartesianZ,
                data_type: RecordDataType::F64,
            },
            Record {
                name: RecordName::Intensity,
                data_type: RecordDataType::UNIT_F32,
            },
        ];
        let mut pc = w.add_pointcloud("scan-0", proto).unwrap();
        for k in 0..300 {
            let k = k as f64;
            pc.add_point(vec![
                RecordValue::Double(E0 + k * 0.01),
                RecordValue::Double(N0 + 0.5),
                RecordValue::Double(2.0 + k * 0.001),
                RecordValue::Single(0.5),
            ])
            .unwrap();
        }
        pc.finalize().unwrap();
        w.finalize().unwrap();
    }
    let c = cloud::read(&path).unwrap();
    assert_eq!((c.format.as_str(), c.points.len()), ("E57", 300));
    assert_eq!(c.points[123], DVec3::new(E0 + 1.23, N0 + 0.5, 2.123));
    assert_eq!(c.intensity.len(), 300);
    // Its box, from its header, is its points' own.
    let tight = |points: &[DVec3]| {
        points.iter().fold((points[0], points[0]), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        })
    };
    assert_eq!(cloud::bounds(&path).unwrap(), tight(&c.points));
    // A scan registered by a pose (turned 45° about the vertical, moved into the CRS) has its
    // header's box in its own frame: placed by the pose, it holds the placed points, and is
    // the header's, not the points' (the box of a line in its own frame, turned, is wider
    // than the box of the turned line).
    let posed = dir.path().join("posed.e57");
    {
        use e57::{Record, RecordDataType, RecordName, RecordValue};
        let mut w = e57::E57Writer::from_file(&posed, "cupola-test").unwrap();
        let proto: Vec<Record> = [
            RecordName::CartesianX,
            RecordName::CartesianY,
            RecordName::CartesianZ,
        ]
        .into_iter()
        .map(|name| Record {
            name,
            data_type: RecordDataType::F64,
        })
        .collect();
        let mut pc = w.add_pointcloud("scan-0", proto).unwrap();
        let half = 22.5f64.to_radians();
        pc.set_transform(Some(e57::Transform {
            rotation: e57::Quaternion {
                w: half.cos(),
                x: 0.0,
                y: 0.0,
                z: half.sin(),
            },
            translation: e57::Translation {
                x: E0,
                y: N0,
                z: 10.0,
            },
        }));
        for k in 0..100 {
            let k = k as f64;
            pc.add_point(vec![
                RecordValue::Double(k * 0.1),
                RecordValue::Double(k * 0.05),
                RecordValue::Double(1.0),
            ])
            .unwrap();
        }
        pc.finalize().unwrap();
        w.finalize().unwrap();
    }
    let placed = cloud::read(&posed).unwrap().points;
    let (lo, hi) = cloud::bounds(&posed).unwrap();
    let (tlo, thi) = tight(&placed);
    assert!(
        (tlo - lo).min_element() > -1e-6 && (hi - thi).min_element() > -1e-6,
        "{lo} {hi} against {tlo} {thi}"
    );
    // Its own box, 9.9 × 4.95 m, turned: its corners at 45°.
    let r = std::f64::consts::FRAC_1_SQRT_2;
    assert!(
        (lo - DVec3::new(E0 - 4.95 * r, N0, 11.0)).length() < 1e-6
            && (hi - DVec3::new(E0 + 9.9 * r, N0 + 14.85 * r, 11.0)).length() < 1e-6,
        "{lo} {hi}"
    );
    assert!(lo.x < tlo.x - 3.0 && hi.x > thi.x + 3.0, "{lo} {hi}");
    let ply = dir.path().join("cloud.ply");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
         property double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
         end_header\n502000.001 3929000.002 1.5 10 20 30\n502001 3929000 1.5 0 0 0\n\
         502000 3929001 1.5 0 0 0\n",
    )
    .unwrap();
    let c = cloud::read(&ply).unwrap();
    assert_eq!(c.points[0], DVec3::new(502000.001, 3929000.002, 1.5));
    assert_eq!(c.colors[0], [10, 20, 30]);
    // Opened alone, either is a scene of one cloud in its CRS, its points as the file has them.
    for path in [&path, &ply] {
        let scene = cupola_core::scene::scene_for_path(path).unwrap();
        assert!(scene.is_cloud(&scene.models[0]), "{}", path.display());
        let scan = scene.placed_cloud(&scene.models[0]).unwrap();
        let c = cloud::read(path).unwrap();
        assert_eq!(scan.len(), c.points.len());
        for (slot, &i) in scan.index.order.iter().enumerate() {
            let p = c.points[i as usize];
            assert_eq!(scan.crs[slot], cupola_core::georef::Enh::new(p.x, p.y, p.z));
        }
        let o = scene.georeference.origin;
        assert!((o.e - E0).abs() < 3.0 && (o.n - N0).abs() < 3.0, "{o:?}");
        // A cloud in a CRS's coordinates is placed by them: a position besides is refused.
        let mut placed = scene.clone();
        placed.models[0].position = Some(o);
        placed.models[0].heading_deg = 10.0;
        let e = placed.placed_cloud(&placed.models[0]).unwrap_err();
        assert!(
            e.contains("remove its `position`") && e.contains(&path.display().to_string()),
            "{e}"
        );
    }
}

/// The sphere's centre for [`sampled_dome`].
fn centre() -> DVec3 {
    DVec3::new(E0, N0, 10.0)
}

#[test]
fn a_dome_s_cloud_is_meshed_into_its_surface_with_its_oculus_and_holes_open() {
    let mut rng = Rng::new(0xD0E);
    let (r, top) = (6.0, 60.0);
    let hole = (DVec3::new(4.0, -0.5, 1.0), DVec3::new(7.0, 0.5, 2.0));
    for (what, noise, hole) in [
        ("clean", 0.0, None),
        ("2 mm of noise", 0.002, None),
        ("2 mm of noise and a missing patch", 0.002, Some(hole)),
    ] {
        let points = sampled_dome(20_000, r, top, noise, hole, &mut rng);
        let s = cloud_surface(&points).unwrap();
        let area: f64 = s
            .triangles
            .iter()
            .map(|&[a, b, c]| {
                let [pa, pb, pc] = [a, b, c].map(|i| points[i as usize]);
                (pb - pa).cross(pc - pa).length() / 2.0
            })
            .sum();
        let true_area = std::f64::consts::TAU * r * r * top.to_radians().sin();
        // The patch's area on the sphere: ∫∫ dy dz / n_x over its box.
        let patch = match hole {
            None => 0.0,
            Some((lo, hi)) => {
                let k = 200;
                let (dy, dz) = ((hi.y - lo.y) / k as f64, (hi.z - lo.z) / k as f64);
                (0..k * k)
                    .map(|i| {
                        let (y, z) = (
                            lo.y + (i % k) as f64 * dy + dy / 2.0,
                            lo.z + (i / k) as f64 * dz + dz / 2.0,
                        );
                        r / (r * r - y * y - z * z).sqrt() * dy * dz
                    })
                    .sum()
            }
        };
        let mut off_surface = 0.0f64;
        for &[a, b, c] in &s.triangles {
            let [pa, pb, pc] = [a, b, c].map(|i| points[i as usize]);
            let mid = (pa + pb + pc) / 3.0;
            // No triangle across the oculus or the hole: every one lies on the sphere.
            off_surface = off_surface.max(((mid - centre()).length() - r).abs());
            // Wound to face the centre, as a dome's intrados is seen.
            let n = (pb - pa).cross(pc - pa);
            assert!(n.dot(centre() - mid) > 0.0, "{what}: a triangle faces away");
            if let Some((lo, hi)) = hole {
                let local = mid - centre();
                let inside = local.cmpge(lo + 0.1).all() && local.cmple(hi - 0.1).all();
                assert!(!inside, "{what}: a triangle across the missing patch");
            }
        }
        let deficit = (true_area - patch - area) / true_area;
        println!(
            "{what}: {} triangles, spacing {:.1} mm, {} across gaps left out, area {:.2} m² \
             against {:.2} ({:+.2} %), worst triangle {:.2} mm off the sphere",
            s.triangles.len(),
            s.spacing * 1e3,
            s.gaps,
            area,
            true_area - patch,
            -deficit * 100.0,
            off_surface * 1e3
        );
        assert!(
            deficit.abs() < 0.02,
            "{what}: area {area} against {true_area}"
        );
        assert!(
            off_surface < 0.5 * s.spacing.min(0.01) + 3.0 * noise + 0.001,
            "{what}: {off_surface}"
        );
        assert!(s.gaps > 0, "{what}: the oculus was closed over");
    }
}

#[test]
fn broken_clouds_are_refused_never_a_panic() {
    let dir = temp_dir("clouds-broken");
    let mut rng = Rng::new(0xC10D);
    let points = sampled_dome(2000, 6.0, 60.0, 0.0, None, &mut rng);
    let (mut read, mut refused) = (0, 0);
    for file in ["seed.las", "seed.laz", "seed.e57"] {
        let seed = dir.path().join(file);
        if file.ends_with("e57") {
            write_e57(&seed, &points);
        } else {
            write_las(&seed, &points, 0.001);
        }
        let bytes = std::fs::read(&seed).unwrap();
        let ext = file.rsplit('.').next().unwrap();
        let mut cases: Vec<(String, Vec<u8>)> = (1..30)
            .map(|k| {
                let cut = bytes.len() * k / 30;
                (format!("{file} cut at {cut}"), bytes[..cut].to_vec())
            })
            .collect();
        // The header's point counts (legacy at 107, 1.4's at 247) made to lie.
        let counts: &[(usize, usize)] = if ext == "e57" {
            &[]
        } else {
            &[(107, 4), (247, 8)]
        };
        for &(at, width) in counts {
            let mut b = bytes.clone();
            b[at..at + width].fill(0xEE);
            cases.push((format!("{file} claiming too many points at byte {at}"), b));
        }
        for k in 0..200 {
            let mut b = bytes.clone();
            for _ in 0..4 {
                let at = (rng.next_u64() as usize) % b.len();
                b[at] = rng.next_u64() as u8;
            }
            cases.push((format!("{file} edit {k}"), b));
        }
        for (what, b) in cases {
            let path = dir.path().join(format!("case.{ext}"));
            std::fs::write(&path, &b).unwrap();
            // The bounds a scene is opened with survive it too, and agree with the points.
            let bounds = super::mutations::survive(&what, || cloud::bounds(&path));
            match super::mutations::survive(&what, || cloud::read(&path)) {
                Ok(c) => {
                    assert!(c.points.iter().all(|p| p.is_finite()), "{what}");
                    if ext == "e57" {
                        let (lo, hi) = bounds.unwrap();
                        assert!(
                            c.points
                                .iter()
                                .all(|p| p.cmpge(lo).all() && p.cmple(hi).all())
                        );
                    }
                    read += 1;
                }
                Err(e) => {
                    assert!(!e.is_empty(), "{what}");
                    refused += 1;
                }
            }
        }
    }
    println!("broken clouds (LAS, LAZ, E57): {read} read, {refused} refused");
    assert!(refused > 50, "{refused}");
}
