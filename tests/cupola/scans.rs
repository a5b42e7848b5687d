//! Scans as offices hold them (OBJ, PLY) come in through the command line's doors: `info`
//! describes them, `develop` and `segment` read them — a dome exported in its CRS develops
//! as its glTF twin does — and a broken one is refused by name and line.

use super::temp_dir;
use cupola_core::geometry::Mesh;
use glam::DVec3;
use std::path::Path;

/// Runs `cupola` with its model cache in `cache`: success, what it printed, what it warned.
fn cupola_in(cache: &Path, args: &[&str]) -> (bool, String, String) {
    super::cli::cupola_with(&[("CUPOLA_CACHE_DIR", cache)], args)
}

/// `cupola develop MODEL` at 1:100 into `out`, on small A4 sheets at 20 dpi (quick).
fn develop_small(cache: &Path, model: &Path, out: &Path) -> (bool, String, String) {
    cupola_in(
        cache,
        &[
            "develop",
            model.to_str().unwrap(),
            "--scale",
            "100",
            "--dpi",
            "20",
            "--paper",
            "a4",
            "-o",
            out.to_str().unwrap(),
        ],
    )
}

/// A hemispherical dome of radius `r` open at 60° up (an oculus), `segments` round and `rings`
/// up, y up about the origin, in f64.
fn dome_cap(r: f64, segments: u32, rings: u32) -> (Vec<DVec3>, Vec<u32>) {
    let mut points = Vec::new();
    for i in 0..=rings {
        let phi = (60.0f64).to_radians() * i as f64 / rings as f64;
        for j in 0..segments {
            let lambda = std::f64::consts::TAU * j as f64 / segments as f64;
            points.push(DVec3::new(
                r * phi.cos() * lambda.cos(),
                r * phi.sin(),
                r * phi.cos() * lambda.sin(),
            ));
        }
    }
    let mut indices = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let a = i * segments + j;
            let b = i * segments + (j + 1) % segments;
            let (c, d) = (a + segments, b + segments);
            indices.extend([a, c, b, b, c, d]);
        }
    }
    (points, indices)
}

/// A binary little-endian PLY of doubles.
fn ply_bytes(points: &[DVec3], indices: &[u32]) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment a dome in GGRS87\nelement vertex {}\n\
         property double x\nproperty double y\nproperty double z\nelement face {}\n\
         property list uchar uint vertex_indices\nend_header\n",
        points.len(),
        indices.len() / 3
    )
    .into_bytes();
    for p in points {
        for c in p.to_array() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
    for t in indices.chunks_exact(3) {
        out.push(3);
        for &i in t {
            out.extend_from_slice(&i.to_le_bytes());
        }
    }
    out
}

#[test]
fn a_dome_scanned_in_its_crs_develops_as_its_gltf_twin_and_info_describes_it() {
    let dir = temp_dir("scan-dome");
    let cache = dir.path().join("cache");
    let (points, indices) = dome_cap(7.0, 96, 24);
    // The twin in glTF: local, y up.
    let mut mesh = Mesh {
        positions: points.iter().map(|p| p.as_vec3()).collect(),
        indices: indices.clone(),
        ..Default::default()
    };
    mesh.compute_normals();
    let doc = cupola_core::io::gltf::Document {
        root_name: "dome".into(),
        nodes: vec![cupola_core::io::gltf::Node {
            name: "dome_intrados".into(),
            mesh,
            material: 0,
            colors: Vec::new(),
        }],
        materials: vec![cupola_core::io::gltf::Material::matte(
            "plaster",
            [0.9, 0.9, 0.85, 1.0],
            None,
            true,
        )],
        images: Vec::new(),
    };
    let glb = dir.path().join("dome.glb");
    std::fs::write(&glb, cupola_core::io::gltf::write_glb(&doc)).unwrap();
    // The scan: the same dome in GGRS87, x y z = E N H.
    let (e0, n0, h0) = (502_130.0, 3_929_240.0, 12.0);
    let crs: Vec<DVec3> = points
        .iter()
        .map(|p| DVec3::new(e0 + p.x, n0 - p.z, h0 + p.y))
        .collect();
    let ply = dir.path().join("dome_scan.ply");
    std::fs::write(&ply, ply_bytes(&crs, &indices)).unwrap();

    let (ok, info, err) = cupola_in(&cache, &["info", ply.to_str().unwrap()]);
    assert!(ok, "{err}");
    for want in [
        "PLY binary little-endian mesh",
        &format!(
            "1 meshes, {} vertices, {} triangles",
            crs.len(),
            indices.len() / 3
        ),
        "coordinates: a CRS's (x, y, z = E, N, H): E 502123.000 – 502137.000",
        "its local origin is E 502130 N 3929240 H 12",
    ] {
        assert!(info.contains(want), "{want:?} missing:\n{info}");
    }

    let develop = |model: &Path, out: &str| {
        let out = dir.path().join(out);
        let (ok, said, err) = develop_small(&cache, model, &out);
        assert!(ok, "{}: {said}{err}", model.display());
        std::fs::read_to_string(out.join("development.csv")).unwrap()
    };
    let twin = develop(&glb, "from-gltf");
    let scan = develop(&ply, "from-ply");
    let (twin, scan): (Vec<&str>, Vec<&str>) = (twin.lines().collect(), scan.lines().collect());
    assert_eq!(
        twin.len(),
        scan.len(),
        "zones:\n{}\n--\n{}",
        twin.join("\n"),
        scan.join("\n")
    );
    assert!(twin.len() > 4, "{} rows", twin.len());
    for (a, b) in twin.iter().zip(&scan).skip(1) {
        for (x, y) in a.split(',').zip(b.split(',')) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                // Lengths in metres: the scan's millimetres survived the CRS.
                (Ok(x), Ok(y)) => assert!((x - y).abs() < 0.5e-3, "{a}\n{b}"),
                _ => assert_eq!(x, y, "{a}\n{b}"),
            }
        }
    }
}

#[test]
fn an_obj_is_described_and_a_broken_one_refused_by_name_and_line() {
    let dir = temp_dir("scan-obj");
    let cache = dir.path().join("cache");
    let obj = dir.path().join("niche.obj");
    std::fs::write(
        &obj,
        "mtllib niche.mtl\no niche\nv 0 0 0\nv 1 0 0\nv 1 0 2\nv 0 0 2\nusemtl fresco\nf 1 2 3 4\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("niche.mtl"),
        "newmtl fresco\nKd 0.7 0.2 0.2\nmap_Kd saint.jpg\n",
    )
    .unwrap();
    let (ok, info, err) = cupola_in(&cache, &["info", obj.to_str().unwrap()]);
    assert!(ok, "{err}");
    for want in [
        "niche.obj: OBJ mesh",
        "1 meshes, 4 vertices, 2 triangles",
        "bounds in the file's frame (m): x 0.000 – 1.000, y 0.000 – 0.000, z 0.000 – 2.000",
        "coordinates: local metres, z up",
        "0: `fresco`, base colour (0.70, 0.20, 0.20)",
        "warning: material `fresco`: texture `saint.jpg` is not there",
    ] {
        assert!(info.contains(want), "{want:?} missing:\n{info}");
    }
    let broken = dir.path().join("broken.obj");
    std::fs::write(&broken, "v 0 0 0\nv 1 0 0\nv 1 zero 2\nf 1 2 3\n").unwrap();
    for cmd in ["view", "info", "segment"] {
        let (ok, _, err) = cupola_in(&cache, &[cmd, broken.to_str().unwrap()]);
        assert!(
            !ok && err.contains("broken.obj") && err.contains("line 3"),
            "{cmd}: {err}"
        );
    }
    // A scan in its CRS is placed by its coordinates; glTF is always local, y up.
    let crs = dir.path().join("crs.ply");
    std::fs::write(
        &crs,
        ply_bytes(
            &[
                DVec3::new(502_000.0, 3_929_000.0, 1.0),
                DVec3::new(502_001.0, 3_929_000.0, 1.0),
                DVec3::new(502_000.0, 3_929_000.0, 2.0),
            ],
            &[0, 1, 2],
        ),
    )
    .unwrap();
    let glb = super::root().join("assets/neoria/hall_truth.glb");
    for (model, field, says) in [
        (
            "(path: \"crs.ply\", position: Some((e: 502000.0, n: 3929000.0, h: 0.0)))".to_owned(),
            "models[0].position",
            "in CRS coordinates",
        ),
        (
            format!("(path: \"{}\", coordinates: Some(ZUp))", glb.display()),
            "models[0].coordinates",
            "always local metres, y up",
        ),
    ] {
        let scene = dir.path().join("placed.ron");
        std::fs::write(
            &scene,
            format!(
                "(name: \"placed\", georeference: (crs: \"GGRS87\", origin: (e: 502000.0, n: 3929000.0, h: 0.0)), models: [{model}])"
            ),
        )
        .unwrap();
        let (ok, _, err) = cupola_in(&cache, &["info", scene.to_str().unwrap()]);
        assert!(!ok && err.contains(field) && err.contains(says), "{err}");
    }
    let lying = dir.path().join("lying.ply");
    std::fs::write(
        &lying,
        b"ply\nformat binary_little_endian 1.0\nelement vertex 3000000000\nproperty float x\n\
          property float y\nproperty float z\nend_header\n\0\0\0\0",
    )
    .unwrap();
    let (ok, _, err) = cupola_in(&cache, &["view", lying.to_str().unwrap()]);
    assert!(
        !ok && err.contains("lying.ply") && err.contains("declares 3000000000"),
        "{err}"
    );
}

#[test]
fn a_packed_gltf_is_described_and_a_scene_finds_its_nodes() {
    // gltfpack's output (quantized, meshopt-compressed, texture transforms): see the core's
    // `packed` tests for how it was made and how close it reads to its source.
    let dir = temp_dir("scan-packed");
    let cache = dir.path().join("cache");
    let packed = dir.path().join("chapel.glb");
    std::fs::copy(
        super::root().join("crates/cupola_core/tests/data/packed/meshopt_ext.glb"),
        &packed,
    )
    .unwrap();
    let (ok, info, err) = cupola_in(&cache, &["info", packed.to_str().unwrap()]);
    assert!(ok, "{err}");
    for want in [
        "chapel.glb: glTF 2.0 model",
        "packed (KHR_mesh_quantization, EXT_meshopt_compression, KHR_texture_transform): read \
         through its plain copy",
        "2 nodes with meshes, 433 vertices, 770 triangles",
        "TEXCOORD_0 on 1",
        "0: base colour (1.00, 1.00, 1.00), texture 16×16",
        "warning: positions are stored as integers on a grid of 1.2 mm in `dome`, `floor`",
    ] {
        assert!(info.contains(want), "{want:?} missing:\n{info}");
    }
    // A scene's surface is validated against the nodes of the plain copy.
    let scene = |node: &str| {
        let path = dir.path().join("chapel.ron");
        std::fs::write(
            &path,
            format!(
                "(name: \"chapel\", georeference: (crs: \"local\", origin: (e: 0.0, n: 0.0, h: 0.0)), \
                 models: [(path: \"chapel.glb\")], develop: (node: \"{node}\", scale: 50.0))"
            ),
        )
        .unwrap();
        cupola_in(&cache, &["info", path.to_str().unwrap()])
    };
    let (ok, info, err) = scene("dome");
    assert!(ok, "{err}");
    assert!(info.contains("2 nodes, 770 triangles"), "{info}");
    let (ok, _, err) = scene("nave");
    assert!(!ok && err.contains("nave"), "{err}");
}

#[test]
fn a_dome_s_point_cloud_is_meshed_and_developed_within_its_budget() {
    // A hemispherical dome of 7 m with an oculus at 60°, scanned as 24 000 points with 2 mm
    // of noise, in GGRS87, stored as LAZ at a tenth of a millimetre.
    let dir = temp_dir("scan-cloud");
    let cache = dir.path().join("cache");
    let (e0, n0, h0, r) = (502_130.0, 3_929_240.0, 12.0, 7.0f64);
    let mut rng = cupola_core::generate::Rng::new(0xC1D);
    let top = r * 60f64.to_radians().sin();
    let laz = dir.path().join("dome.laz");
    let mut w = super::las_writer(&laz, 0, 0.0001, [e0, n0, h0]);
    for _ in 0..24_000 {
        // Height uniform is area uniform on a sphere.
        let z = rng.unit() * top;
        let lambda = rng.unit() * std::f64::consts::TAU;
        let rho = (r * r - z * z).sqrt();
        let n = DVec3::new(rho * lambda.cos(), rho * lambda.sin(), z) / r;
        let p = n * (r + 0.002 * rng.gaussian());
        w.write_point(las::Point {
            x: e0 + p.x,
            y: n0 + p.y,
            z: h0 + p.z,
            ..Default::default()
        })
        .unwrap();
    }
    w.close().unwrap();

    let (ok, info, err) = cupola_in(&cache, &["info", laz.to_str().unwrap()]);
    assert!(ok, "{err}");
    for want in [
        "dome.laz: LAZ 1.4, point format 0 point cloud",
        "24000 points; colour: no, intensity: no",
        "stored as integers: x 0.0001 × n + 502130",
        "coordinates: a CRS's (x, y, z = E, N, H)",
    ] {
        assert!(info.contains(want), "{want:?} missing:\n{info}");
    }
    // The walkthrough does not draw points: said, not a surface made up; a PLY without faces
    // is a cloud too.
    let ply = dir.path().join("few.ply");
    std::fs::write(
        &ply,
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n\
         property double z\nend_header\n502130.5 3929240.25 12 \n502131 3929240 12\n502130 3929241 13\n",
    )
    .unwrap();
    // Drawn as points, alone: framed from above the south-east, each point a whole pixel of
    // its stone tone (no colour or intensity in the file) against the sky.
    let shot = super::render_dir().join("dome_cloud.png");
    let _ = std::fs::remove_file(&shot);
    let (ok, said, err) = cupola_in(
        &cache,
        &[
            "render",
            laz.to_str().unwrap(),
            "--size",
            "640x360",
            "-o",
            shot.to_str().unwrap(),
        ],
    );
    assert!(ok, "{said}{err}");
    let image = image::open(&shot).unwrap().to_rgb8();
    let stone = |x0: u32, y0: u32, x1: u32, y1: u32| {
        let (mut hit, mut all) = (0, 0);
        for y in y0..y1 {
            for x in x0..x1 {
                let [r, g, b] = image.get_pixel(x, y).0;
                hit += usize::from(r > g && g > b && r > b + 10 && r > 140);
                all += 1;
            }
        }
        hit as f32 / all as f32
    };
    let (middle, corner) = (stone(220, 120, 420, 240), stone(0, 0, 60, 40));
    assert!(
        middle > 0.15 && corner < 0.01,
        "stone: {middle:.2} mid, {corner:.2} corner"
    );
    let (ok, info, err) = cupola_in(&cache, &["info", ply.to_str().unwrap()]);
    assert!(
        ok && info.contains("few.ply: PLY point cloud") && info.contains("3 points"),
        "{info}{err}"
    );

    let out = dir.path().join("development");
    let (ok, said, err) = develop_small(&cache, &laz, &out);
    assert!(ok, "{said}{err}");
    assert!(err.contains("meshed from its 24000 points"), "{err}");
    let csv = std::fs::read_to_string(out.join("development.csv")).unwrap();
    println!("{said}\n{csv}");
    assert!(csv.lines().count() > 4, "{csv}");
    // The zones cover the dome: their areas add up to the cap's, 2πR·h, within the rim's
    // and the oculus's ragged edges.
    let area: f64 = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(10).unwrap().parse::<f64>().unwrap())
        .sum();
    let cap = std::f64::consts::TAU * r * top;
    assert!(
        (area - cap).abs() < 0.02 * cap,
        "zones {area:.2} m² against {cap:.2} m²"
    );
}
