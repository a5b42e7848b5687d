//! glTF packed for delivery — quantized, meshopt-compressed, texture coordinates mapped by
//! `KHR_texture_transform` — reads as the model that was packed: the same nodes by name,
//! positions within the quantization grid, texture coordinates and normals within their
//! bits; broken packed files are refused with the place, never a panic or a hang.
//!
//! The files in `tests/data/packed/` were made by gltfpack 1.3 from [`source_model`]
//! (`cargo test --release -p cupola_core --test core remake_the_gltfpack_files -- --ignored`
//! writes the source and runs gltfpack through npx again).

use super::temp_dir;
use cupola_core::generate::Rng;
use cupola_core::geometry::Mesh;
use cupola_core::georef::Enh;
use cupola_core::io::gltf::{self, Document, Image, Material, NamedMesh, Node};
use cupola_core::io::{model, unpack};
use glam::{Vec2, Vec3};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

const ZERO: Enh = Enh::new(0.0, 0.0, 0.0);

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/packed")
        .join(name)
}

/// The three packings gltfpack was asked for, and the file each made (the last keeps the
/// lightmap coordinates no texture reads, `-kv`).
const PACKED: [(&str, &str); 3] = [
    ("meshopt_ext.glb", "-kn -km -c"),
    ("meshopt_khr_normalized.glb", "-kn -km -cc -ce khr -vpn"),
    ("quantized.glb", "-kn -km -kv"),
];

/// A painted dome over a paved floor (20 m across, so gltfpack's 14-bit positions fall on a
/// grid over a millimetre) with texture coordinates that repeat, seams and all.
pub fn source_model() -> Document {
    let (r, rings, segments) = (6.0f32, 12, 32);
    let mut dome = Mesh::default();
    for i in 0..=rings {
        let polar = std::f32::consts::FRAC_PI_2 * i as f32 / rings as f32;
        for j in 0..=segments {
            let az = std::f32::consts::TAU * j as f32 / segments as f32;
            let n = Vec3::new(polar.sin() * az.cos(), polar.cos(), polar.sin() * az.sin());
            dome.positions.push(n * r + Vec3::Y * 2.0);
            // Inside faces: the normals look to the centre.
            dome.normals.push(-n);
            // A lightmap's chart: the dome in the left half of the atlas.
            dome.uv1.push(Vec2::new(
                0.02 + 0.46 * j as f32 / segments as f32,
                0.02 + 0.96 * i as f32 / rings as f32,
            ));
            dome.uv0.push(Vec2::new(
                3.0 * j as f32 / segments as f32,
                i as f32 / rings as f32,
            ));
        }
    }
    let w = segments + 1;
    for i in 0..rings {
        for j in 0..segments {
            let (a, b) = ((i * w + j) as u32, (i * w + j + 1) as u32);
            let (c, d) = (a + w as u32, b + w as u32);
            dome.indices.extend([a, b, c, b, d, c]);
        }
    }
    let mut floor = Mesh::default();
    for (x, z) in [(-10.0, -10.0), (10.0, -10.0), (10.0, 10.0), (-10.0, 10.0)] {
        floor.positions.push(Vec3::new(x, 0.0, z));
        floor.normals.push(Vec3::Y);
        floor.uv0.push(Vec2::new(x / 2.0, z / 2.0));
        floor
            .uv1
            .push(Vec2::new(0.75 + x / 10.0 * 0.23, 0.5 + z / 10.0 * 0.48));
    }
    floor.indices = vec![0, 2, 1, 0, 3, 2];
    let mut png = Vec::new();
    image::RgbImage::from_fn(16, 16, |x, y| image::Rgb([x as u8 * 16, y as u8 * 16, 128]))
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .unwrap();
    Document {
        root_name: "chapel".into(),
        nodes: vec![
            Node {
                name: "dome".into(),
                mesh: dome,
                material: 0,
                colors: Vec::new(),
            },
            Node {
                name: "floor".into(),
                mesh: floor,
                material: 1,
                colors: Vec::new(),
            },
        ],
        materials: vec![
            Material::matte("fresco", [1.0; 4], Some(0), true),
            Material::matte("paving", [0.6, 0.55, 0.5, 1.0], None, false),
        ],
        images: vec![Image::Embedded(png)],
    }
}

#[test]
#[ignore = "needs npx and the network; run by hand to make tests/data/packed again"]
fn remake_the_gltfpack_files() {
    let dir = data("");
    std::fs::create_dir_all(&dir).unwrap();
    let source = dir.join("source.glb");
    std::fs::write(&source, gltf::write_glb(&source_model())).unwrap();
    for (file, args) in PACKED {
        let status = std::process::Command::new("npx")
            .args(["--yes", "gltfpack@1.3", "-i"])
            .arg(&source)
            .arg("-o")
            .arg(dir.join(file))
            .args(args.split(' '))
            .status()
            .unwrap();
        assert!(status.success(), "gltfpack {args}");
    }
    std::fs::remove_file(source).unwrap();
}

/// The source's vertex at `p` (within `tol`) whose texture coordinates are nearest `uv`
/// (seams hold two vertices at one place): its distance, and its texture coordinates' and
/// normal's departures.
fn nearest(source: &Mesh, p: Vec3, uv: Vec2, tol: f32) -> Option<(f32, f32, f32, usize)> {
    source
        .positions
        .iter()
        .enumerate()
        .filter(|(_, q)| q.distance(p) <= tol)
        .map(|(k, q)| (q.distance(p), source.uv0[k].distance(uv), k))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(d, duv, k)| (d, duv, 0.0, k))
}

#[test]
fn gltfpack_files_read_as_the_model_that_was_packed() {
    let cache = temp_dir("packed-cache");
    let source = source_model();
    for (file, args) in PACKED {
        let path = data(file);
        let used = unpack::packing(&path).unwrap();
        assert!(
            used.iter().any(|e| e == "KHR_mesh_quantization"),
            "{file}: {used:?}"
        );
        // The packed file is what neither the glTF crate nor Bevy opens as it is.
        assert!(gltf::read_meshes(&path).is_err(), "{file}");
        let converted = model::glb_in(cache.path(), &path, None, ZERO).unwrap();
        assert_ne!(converted.glb, path, "{file}: read through a plain copy");
        let plain = super::scans::glb_json(&converted.glb);
        assert!(
            plain.get("extensionsRequired").is_none(),
            "{file}: {:?}",
            plain["extensionsRequired"]
        );
        // The dequantization children are gone, and the meshes they held with them: each
        // vertex is in the copy once.
        assert_eq!(plain["nodes"].as_array().unwrap().len(), 3, "{file}");
        assert_eq!(plain["meshes"].as_array().unwrap().len(), 2, "{file}");
        let meshes = gltf::read_meshes(&converted.glb).unwrap();
        let names: Vec<&str> = meshes.iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names, ["dome", "floor"], "{file}: nodes found by name");
        // gltfpack's grid: the scene's largest extent over 2^14 − 1 steps (unnormalized) or
        // 2^16 − 1 (normalized), whichever it chose; the warning names it.
        let grid: f32 = converted
            .warnings
            .iter()
            .find_map(|w| {
                let (_, rest) = w.split_once("grid of ")?;
                rest.split_once(" mm")?.0.parse::<f32>().ok()
            })
            .unwrap_or_else(|| panic!("{file}: no grid warning in {:?}", converted.warnings))
            / 1000.0;
        assert!(
            (0.0005..0.003).contains(&grid),
            "{file}: a grid of {grid} m"
        );
        let mut worst = (0.0f32, 0.0f32, 0.0f32);
        for (NamedMesh { name, mesh }, node) in meshes.iter().zip(&source.nodes) {
            assert_eq!(name, &node.name);
            assert_eq!(
                mesh.triangle_count(),
                node.mesh.triangle_count(),
                "{file} {name}: triangles"
            );
            let (a, b) = (
                super::unwrap::surface_area(mesh),
                super::unwrap::surface_area(&node.mesh),
            );
            assert!(
                (a - b).abs() < 2e-3 * b,
                "{file} {name}: area {a} against {b}"
            );
            // gltfpack keeps texture coordinates only where a texture uses them, unless told
            // to keep them all (`-kv`).
            let kept = args.contains("-kv");
            let textured = source.materials[node.material].base_color_texture.is_some();
            assert_eq!(
                mesh.uv0.len(),
                if textured || kept {
                    mesh.positions.len()
                } else {
                    0
                },
                "{file} {name}: texture coordinates"
            );
            assert_eq!(
                mesh.uv1.len(),
                if kept { mesh.positions.len() } else { 0 },
                "{file} {name}: lightmap coordinates"
            );
            for (k, &p) in mesh.positions.iter().enumerate() {
                // Half a grid step in each axis, plus f32 rounding at 10 m.
                let tol = grid * 0.87 + 1e-5;
                let uv = mesh.uv0.get(k).copied().unwrap_or(node.mesh.uv0[0]);
                let (d, mut duv, _, s) = nearest(&node.mesh, p, uv, tol)
                    .unwrap_or_else(|| panic!("{file} {name}: vertex {k} at {p} is off the model"));
                // An untextured material's coordinates kept by `-kv` are quantized with no
                // transform to say how to read them back: nobody can.
                if !textured {
                    duv = 0.0;
                } else if let Some(uv1) = mesh.uv1.get(k) {
                    // The lightmap's set, quantized with the material's transform though no
                    // texture reads it.
                    duv = duv.max(uv1.distance(node.mesh.uv1[s]));
                }
                let angle = mesh.normals[k]
                    .angle_between(node.mesh.normals[s])
                    .to_degrees();
                worst = (worst.0.max(d), worst.1.max(duv), worst.2.max(angle));
            }
        }
        println!(
            "{file} (gltfpack {args}): grid {:.2} mm; worst position {:.2} mm, texture \
             coordinate {:.5}, normal {:.2}°",
            grid * 1000.0,
            worst.0 * 1000.0,
            worst.1,
            worst.2
        );
        // 12-bit texture coordinates over a range of 3 (the dome's repeats), 8-bit normals.
        assert!(
            worst.1 < 3.0 / 4095.0,
            "{file}: texture coordinates {}",
            worst.1
        );
        assert!(worst.2 < 2.0, "{file}: normals {}°", worst.2);
        // The texture came through, embedded in the copy.
        let t = gltf::base_color_texture(&converted.glb, "dome")
            .unwrap()
            .unwrap();
        assert_eq!((t.width(), t.height()), (16, 16), "{file}");
    }
}

/// A hand-made `.gltf` beside its `.bin` and its texture: 16-bit normalized positions with a
/// dequantization node, 8-bit normals, texture coordinates of bytes mapped by a rotated,
/// scaled and offset `KHR_texture_transform` — each value known exactly.
fn hand_packed(dir: &Path, texture: Option<&str>) -> PathBuf {
    let mut bin = Vec::new();
    // Positions: a quad 0..1 in x and z, as i16 normalized (32767 = 1).
    for [x, y, z] in [
        [0i16, 0, 0],
        [32767, 0, 0],
        [32767, 0, 32767],
        [0, 0, 32767],
    ] {
        for c in [x, y, z, 0] {
            bin.extend(c.to_le_bytes());
        }
    }
    // Normals: +y as i8 normalized, padded to 4 bytes.
    for _ in 0..4 {
        bin.extend([0u8, 127, 0, 0]);
    }
    // Texture coordinates: u8 normalized (255 = 1).
    for [u, v] in [[0u8, 0], [255, 0], [255, 255], [0, 255]] {
        bin.extend([u, v, 0, 0]);
    }
    for i in [0u16, 2, 1, 0, 3, 2] {
        bin.extend(i.to_le_bytes());
    }
    std::fs::write(dir.join("quad.bin"), &bin).unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 30, 30]))
        .save(dir.join("red.png"))
        .unwrap();
    let root = json!({
        "asset": { "version": "2.0" },
        "extensionsUsed": ["KHR_mesh_quantization", "KHR_texture_transform"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "scene": 0,
        "scenes": [{ "nodes": [1] }],
        "nodes": [
            // The dequantization: 4 m × 4 m, raised 1 m.
            { "mesh": 0, "scale": [4.0, 4.0, 4.0], "translation": [0.0, 1.0, 0.0] },
            { "name": "slab", "children": [0] }
        ],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 },
            "indices": 3, "material": 0
        }]}],
        "materials": [{ "name": "red", "pbrMetallicRoughness": { "baseColorTexture": {
            "index": 0,
            "extensions": { "KHR_texture_transform": {
                "offset": [0.5, 0.25], "rotation": std::f64::consts::FRAC_PI_2, "scale": [2.0, 3.0]
            }}
        }}}],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": texture.unwrap_or("red.png") }],
        "buffers": [{ "uri": "quad.bin", "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 32, "byteStride": 8 },
            { "buffer": 0, "byteOffset": 32, "byteLength": 16, "byteStride": 4 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 16, "byteStride": 4 },
            { "buffer": 0, "byteOffset": 64, "byteLength": 12 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5122, "normalized": true, "count": 4,
              "type": "VEC3", "min": [0, 0, 0], "max": [32767, 0, 32767] },
            { "bufferView": 1, "componentType": 5120, "normalized": true, "count": 4, "type": "VEC3" },
            { "bufferView": 2, "componentType": 5121, "normalized": true, "count": 4, "type": "VEC2" },
            { "bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR" }
        ]
    });
    let path = dir.join("slab.gltf");
    std::fs::write(&path, serde_json::to_vec_pretty(&root).unwrap()).unwrap();
    path
}

#[test]
fn quantized_values_and_texture_transforms_read_exactly() {
    let dir = temp_dir("packed-hand");
    let cache = temp_dir("packed-hand-cache");
    let path = hand_packed(dir.path(), None);
    let converted = model::glb_in(cache.path(), &path, None, ZERO).unwrap();
    // A 4 m quad on a 16-bit normalized grid: 0.12 mm, finer than is worth a word.
    assert!(converted.warnings.is_empty(), "{:?}", converted.warnings);
    let meshes = gltf::read_meshes(&converted.glb).unwrap();
    assert_eq!(meshes.len(), 1);
    let slab = &meshes[0];
    assert_eq!(
        slab.name, "slab",
        "the dequantization node folded into its named parent"
    );
    let expect = [
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(4.0, 1.0, 0.0),
        Vec3::new(4.0, 1.0, 4.0),
        Vec3::new(0.0, 1.0, 4.0),
    ];
    for (p, e) in slab.mesh.positions.iter().zip(expect) {
        assert!(p.distance(e) < 1e-6, "{p} against {e}");
    }
    for n in &slab.mesh.normals {
        assert!(n.distance(Vec3::Y) < 1e-6, "normal {n} made unit");
    }
    // u' = cos r·sx·u + sin r·sy·v + ox, v' = −sin r·sx·u + cos r·sy·v + oy, r = 90°.
    let uv = |u: f32, v: f32| Vec2::new(3.0 * v + 0.5, -2.0 * u + 0.25);
    for (got, want) in
        slab.mesh
            .uv0
            .iter()
            .zip([uv(0.0, 0.0), uv(1.0, 0.0), uv(1.0, 1.0), uv(0.0, 1.0)])
    {
        assert!(got.distance(want) < 1e-5, "{got} against {want}");
    }
    let json = super::scans::glb_json(&converted.glb);
    assert!(
        json.get("extensionsUsed").is_none(),
        "{:?}",
        json["extensionsUsed"]
    );
    // The texture, external in the source, is inside the copy.
    let t = gltf::base_color_texture(&converted.glb, "slab")
        .unwrap()
        .unwrap();
    assert_eq!(t.get_pixel(1, 1).0, [200, 30, 30]);
    // Opened again, the copy is found; the texture changed, it is made anew.
    let again = model::glb_in(cache.path(), &path, None, ZERO).unwrap();
    assert_eq!(again.glb, converted.glb);
    let made = std::fs::metadata(&converted.glb)
        .unwrap()
        .modified()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(20));
    image::RgbImage::from_pixel(4, 4, image::Rgb([30, 200, 30]))
        .save(dir.path().join("red.png"))
        .unwrap();
    let remade = model::glb_in(cache.path(), &path, None, ZERO).unwrap();
    assert!(std::fs::metadata(&remade.glb).unwrap().modified().unwrap() > made);
    let t = gltf::base_color_texture(&remade.glb, "slab")
        .unwrap()
        .unwrap();
    assert_eq!(t.get_pixel(1, 1).0, [30, 200, 30]);
}

#[test]
fn a_missing_texture_or_draco_is_said_plainly() {
    let dir = temp_dir("packed-missing");
    let cache = temp_dir("packed-missing-cache");
    let path = hand_packed(dir.path(), Some("gone%20away.png"));
    let converted = model::glb_in(cache.path(), &path, None, ZERO).unwrap();
    assert!(
        converted
            .warnings
            .iter()
            .any(|w| w.contains("gone%20away.png") && w.contains("base colour")),
        "{:?}",
        converted.warnings
    );
    // It appears: the copy is made again, with it.
    image::RgbImage::from_pixel(2, 2, image::Rgb([9, 9, 9]))
        .save(dir.path().join("gone away.png"))
        .unwrap();
    let found = model::glb_in(cache.path(), &path, None, ZERO).unwrap();
    assert!(found.warnings.is_empty(), "{:?}", found.warnings);
    let mut json: Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    json["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    std::fs::write(&path, serde_json::to_vec(&json).unwrap()).unwrap();
    let e = model::glb_in(cache.path(), &path, None, ZERO).unwrap_err();
    assert!(e.contains("Draco"), "{e}");
}

/// The `.glb` with its JSON replaced by `json`.
fn with_json(glb: &[u8], json: &Value) -> Vec<u8> {
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let bin = &glb[20 + len..];
    let mut text = serde_json::to_vec(json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut out = Vec::new();
    out.extend(b"glTF");
    out.extend(2u32.to_le_bytes());
    out.extend(((12 + 8 + text.len() + bin.len()) as u32).to_le_bytes());
    out.extend((text.len() as u32).to_le_bytes());
    out.extend(b"JSON");
    out.extend(&text);
    out.extend(bin);
    out
}

/// Broken packed files with a known fault, each with what its refusal must name.
fn packed_cases() -> Vec<(String, Vec<u8>, String)> {
    let glb = std::fs::read(data("meshopt_ext.glb")).unwrap();
    let json = super::scans::glb_json(&data("meshopt_ext.glb"));
    // The compressed views (the first ones hold the embedded texture, stored plain).
    let packed: Vec<usize> = (0..json["bufferViews"].as_array().unwrap().len())
        .filter(|&k| json["bufferViews"][k]["extensions"]["EXT_meshopt_compression"].is_object())
        .collect();
    assert!(packed.len() >= 3, "{packed:?}");
    let (v0, v1, v2) = (packed[0], packed[1], packed[2]);
    let (at0, at1, at2) = (
        format!("bufferView {v0}"),
        format!("bufferView {v1}"),
        format!("bufferView {v2}"),
    );
    let mut cases = Vec::new();
    let mut edit = |what: &str, expect: &str, f: &dyn Fn(&mut Value)| {
        let mut j = json.clone();
        f(&mut j);
        cases.push((what.to_owned(), with_json(&glb, &j), expect.to_owned()));
    };
    let ext = |j: &mut Value, k: usize| -> Value {
        j["bufferViews"][k]["extensions"]["EXT_meshopt_compression"].take()
    };
    let set = |j: &mut Value, k: usize, key: &str, v: Value| {
        j["bufferViews"][k]["extensions"]["EXT_meshopt_compression"][key] = v;
    };
    edit("a count of three billion", &at0, &|j| {
        set(j, v0, "count", json!(3_000_000_000u64))
    });
    edit("compressed data past the buffer", &at1, &|j| {
        set(j, v1, "byteLength", json!(100_000_000))
    });
    edit("an offset past the buffer", &at2, &|j| {
        set(j, v2, "byteOffset", json!(u32::MAX))
    });
    edit("a stride of 6", &at0, &|j| {
        set(j, v0, "byteStride", json!(6))
    });
    edit("a stride of 512", &at0, &|j| {
        set(j, v0, "byteStride", json!(512))
    });
    edit("no mode", &at0, &|j| set(j, v0, "mode", Value::Null));
    edit("an unknown mode", &at0, &|j| {
        set(j, v0, "mode", json!("SPIRALS"))
    });
    edit("an unknown filter", &at0, &|j| {
        set(j, v0, "filter", json!("WAVELET"))
    });
    edit("the quaternion filter on 4 bytes", &at0, &|j| {
        set(j, v0, "filter", json!("QUATERNION"))
    });
    edit("a buffer that is not there", &at0, &|j| {
        set(j, v0, "buffer", json!(7))
    });
    edit("a view into the fallback", "fallback", &|j| {
        let _ = ext(j, v0);
        j["bufferViews"][v0]["extensions"] = json!({});
    });
    edit("an accessor past its view", "accessor 1", &|j| {
        j["accessors"][1]["count"] = json!(1_000_000)
    });
    edit("an accessor of no known type", "accessor 1", &|j| {
        j["accessors"][1]["type"] = json!("MAT9")
    });
    edit("a component type of 5127", "accessor 0", &|j| {
        j["accessors"][0]["componentType"] = json!(5127)
    });
    edit("an attribute naming no accessor", "accessor 999", &|j| {
        j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(999)
    });
    edit("a node cycle", "node", &|j| {
        let last = j["nodes"].as_array().unwrap().len() - 1;
        j["nodes"][0]["children"] = json!([last]);
    });
    edit("a JSON that is not an object", "not an object", &|j| {
        *j = json!([1, 2])
    });
    edit("no materials, textures or images", "", &|j| {
        let o = j.as_object_mut().unwrap();
        for key in ["materials", "textures", "images", "samplers"] {
            o.remove(key);
        }
        for mesh in j["meshes"].as_array_mut().unwrap() {
            for prim in mesh["primitives"].as_array_mut().unwrap() {
                prim.as_object_mut().unwrap().remove("material");
            }
        }
    });
    edit("Draco", "Draco", &|j| {
        j["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])
    });
    // The compressed bytes themselves scrambled, and the file cut short.
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let bin_at = 20 + len + 8;
    let mut rng = Rng::new(0x9AC);
    for k in 0..20 {
        let mut b = glb.clone();
        for _ in 0..8 {
            let at = bin_at + (rng.next_u64() as usize) % (b.len() - bin_at);
            b[at] = rng.next_u64() as u8;
        }
        cases.push((format!("scrambled compressed bytes {k}"), b, String::new()));
    }
    for k in 1..=20 {
        let cut = glb.len() * k / 21;
        cases.push((
            format!("cut at byte {cut}"),
            glb[..cut].to_vec(),
            String::new(),
        ));
    }
    cases
}

/// Unpacks `bytes` ([`super::mutations::survive`]: no panic, no hang); what is read is a
/// plain glTF whose meshes are whole.
fn survive(what: &str, bytes: &[u8], dir: &Path) -> Result<(), String> {
    let path = dir.join("case.glb");
    super::mutations::survive(what, || {
        let plain = unpack::unpack(bytes, &path)?;
        std::fs::write(&path, &plain.glb).unwrap();
        let meshes = gltf::read_meshes(&path)?;
        for m in &meshes {
            m.mesh
                .validate()
                .unwrap_or_else(|e| panic!("{what}: read invalid: {e}"));
        }
        Ok(())
    })
    .inspect_err(|e: &String| assert!(!e.is_empty(), "{what}: an empty message"))
}

#[test]
fn broken_packed_files_are_refused_with_the_place_never_a_panic() {
    let dir = temp_dir("packed-broken");
    let cases = packed_cases();
    let (mut read, mut refused) = (0, 0);
    for (what, bytes, expect) in &cases {
        match survive(what, bytes, dir.path()) {
            Ok(()) => {
                assert!(expect.is_empty(), "{what}: read, though broken");
                read += 1;
            }
            Err(e) => {
                assert!(
                    e.contains(expect.as_str()),
                    "{what}: `{e}` does not name {expect}"
                );
                refused += 1;
            }
        }
    }
    println!(
        "packed corpus: {} cases, {read} read, {refused} refused",
        cases.len()
    );
    assert!(refused >= 18, "{refused} refused");
}

#[test]
fn fuzzed_packed_files_never_panic_or_hang() {
    const INPUTS: usize = 1500;
    let dir = temp_dir("packed-fuzz");
    let mut rng = Rng::new(0x9A0C);
    for file in ["meshopt_ext.glb", "meshopt_khr_normalized.glb"] {
        let seed = std::fs::read(data(file)).unwrap();
        let (mut read, mut refused) = (0, 0);
        for k in 0..INPUTS {
            let mut b = seed.clone();
            for _ in 0..1 + rng.next_u64() % 4 {
                let at = (rng.next_u64() as usize) % b.len();
                match rng.next_u64() % 3 {
                    0 => b[at] ^= 1 << (rng.next_u64() % 8),
                    1 => b[at] = b"0123456789[]{},\":-e."[(rng.next_u64() % 20) as usize],
                    _ => b.truncate(at.max(1)),
                }
            }
            match survive(&format!("{file} input {k}"), &b, dir.path()) {
                Ok(()) => read += 1,
                Err(_) => refused += 1,
            }
        }
        println!("fuzz, {file}: {INPUTS} inputs, {read} read, {refused} refused");
        assert!(
            read > 0 && refused > 0,
            "{file}: {read} read, {refused} refused"
        );
    }
}
