//! OBJ and PLY models as offices hold them: read with their materials, colours and texture
//! coordinates, placed in the scene's frame without losing millimetres at CRS coordinates,
//! and broken ones refused with the place of the fault — never a panic, never a hang.

use super::temp_dir;
use cupola_core::generate::Rng;
use cupola_core::georef::Enh;
use cupola_core::io::model::{self, Coordinates};
use cupola_core::io::{obj, ply};
use glam::{DVec3, Vec2, Vec3};
use std::path::Path;
use std::time::Duration;

/// A wall painted with a texture and a step under it, as photogrammetry exports them (z up).
const WALL_OBJ: &str = "# a wall and a step\n\
mtllib wall.mtl\n\
o wall\n\
v 0 0 0\n\
v 2 0 0\n\
v 2 0 3\n\
v 0 0 3\n\
vt 0 0\n\
vt 1 0\n\
vt 1 1\n\
vt 0 1\n\
vn 0 -1 0\n\
usemtl stone\n\
f 1/1/1 2/2/1 3/3/1 4/4/1\n\
o step\n\
v 0 -1 0\n\
v 2 -1 0\n\
v 2 0 0\n\
f 5 6 7\n";

const WALL_MTL: &str = "newmtl stone\nKd 0.6 0.5 0.4\nmap_Kd stone.png\n";

fn write_wall(dir: &Path) -> std::path::PathBuf {
    std::fs::write(dir.join("wall.obj"), WALL_OBJ).unwrap();
    std::fs::write(dir.join("wall.mtl"), WALL_MTL).unwrap();
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 150, 100]))
        .save(dir.join("stone.png"))
        .unwrap();
    dir.join("wall.obj")
}

/// A quad with colours and texture coordinates per vertex, as MeshLab writes it.
const QUAD_PLY: &str = "ply\n\
format ascii 1.0\n\
comment TextureFile stone.png\n\
element vertex 4\n\
property float x\n\
property float y\n\
property float z\n\
property uchar red\n\
property uchar green\n\
property uchar blue\n\
property float s\n\
property float t\n\
element face 1\n\
property list uchar int vertex_indices\n\
end_header\n\
0 0 0 255 0 0 0 0\n\
1 0 0 0 255 0 1 0\n\
1 1 0 0 0 255 1 1\n\
0 1 0 255 255 255 0 1\n\
4 0 1 2 3\n";

/// A binary PLY of `points` (doubles) and triangles, little- or big-endian, with per-corner
/// texture coordinates (MeshLab's `texcoord`) when `wedges`.
fn binary_ply(points: &[DVec3], triangles: &[[u32; 3]], big: bool, wedges: bool) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_{}_endian 1.0\nelement vertex {}\nproperty double x\n\
         property double y\nproperty double z\nelement face {}\n\
         property list uchar int vertex_indices\n{}end_header\n",
        if big { "big" } else { "little" },
        points.len(),
        triangles.len(),
        if wedges {
            "property list uchar float texcoord\n"
        } else {
            ""
        }
    )
    .into_bytes();
    let f64b = |v: f64| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let i32b = |v: i32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let f32b = |v: f32| {
        if big {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    for p in points {
        for c in p.to_array() {
            out.extend_from_slice(&f64b(c));
        }
    }
    for (k, t) in triangles.iter().enumerate() {
        out.push(3);
        for &i in t {
            out.extend_from_slice(&i32b(i as i32));
        }
        if wedges {
            out.push(6);
            for j in 0..6 {
                out.extend_from_slice(&f32b((k * 6 + j) as f32 / 100.0));
            }
        }
    }
    out
}

#[test]
fn an_obj_comes_with_its_materials_texture_and_objects() {
    let dir = temp_dir("obj-wall");
    let path = write_wall(dir.path());
    let m = obj::read(&path).unwrap();
    assert_eq!(m.format, "OBJ");
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    let wall = m.meshes.iter().find(|x| x.name == "wall").unwrap();
    let step = m.meshes.iter().find(|x| x.name == "step").unwrap();
    assert_eq!((wall.positions.len(), wall.indices.len() / 3), (4, 2));
    assert_eq!((step.positions.len(), step.indices.len() / 3), (3, 1));
    // OBJ's texture v runs up, glTF's down.
    let top_left = wall
        .positions
        .iter()
        .position(|p| *p == DVec3::new(0.0, 0.0, 3.0))
        .unwrap();
    assert_eq!(wall.uv[top_left], Vec2::new(0.0, 0.0));
    assert_eq!(wall.normals[top_left], Vec3::new(0.0, -1.0, 0.0));
    let stone = &m.materials[wall.material.unwrap()];
    assert_eq!(stone.name, "stone");
    assert_eq!(
        stone.texture.as_deref(),
        Some(dir.path().join("stone.png").as_path())
    );
    // OBJ keeps the material in use across objects.
    assert_eq!(step.material, wall.material);

    // Converted: z up becomes the scene's y up, the texture travels inside the file.
    let cache = temp_dir("obj-wall-cache");
    let c = model::glb_in(cache.path(), &path, None, Enh::new(0.0, 0.0, 0.0)).unwrap();
    assert_eq!(c.coordinates, Coordinates::ZUp);
    let check = cupola_core::io::gltf::check_model(&c.glb).unwrap();
    assert_eq!(check.triangles, 3);
    assert!(check.warnings.is_empty(), "{:?}", check.warnings);
    let meshes = cupola_core::io::gltf::read_meshes(&c.glb).unwrap();
    let wall = meshes.iter().find(|n| n.name == "wall").unwrap();
    assert!(wall.mesh.positions.contains(&Vec3::new(2.0, 3.0, 0.0)));
    let b = wall.mesh.bounds();
    assert_eq!((b.min.y, b.max.y), (0.0, 3.0), "the wall stands 3 m up");
    let doc: serde_json::Value = glb_json(&c.glb);
    assert_eq!(doc["images"][0]["mimeType"], "image/png");
    assert_eq!(
        doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"],
        0
    );
    // The step keeps the wall's material but has no texture coordinates: it is drawn in the
    // material's colour, as a renderer refuses a textured mesh without them.
    let material_of = |name: &str| {
        let node = doc["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|n| n["name"] == name)
            .unwrap();
        let mesh = node["mesh"].as_u64().unwrap() as usize;
        let k = doc["meshes"][mesh]["primitives"][0]["material"]
            .as_u64()
            .unwrap() as usize;
        doc["materials"][k].clone()
    };
    assert!(material_of("wall")["pbrMetallicRoughness"]["baseColorTexture"].is_object());
    let step = material_of("step");
    assert!(
        step["pbrMetallicRoughness"]["baseColorTexture"].is_null(),
        "{step}"
    );
    assert_eq!(
        step["pbrMetallicRoughness"]["baseColorFactor"][0],
        0.6f32 as f64
    );
    // Opened again, the cached file is used; a changed texture makes it anew.
    let again = model::glb_in(cache.path(), &path, None, Enh::new(0.0, 0.0, 0.0)).unwrap();
    assert_eq!(again, c);
    let before = std::fs::metadata(&c.glb).unwrap().modified().unwrap();
    std::thread::sleep(Duration::from_millis(20));
    image::RgbImage::from_pixel(8, 8, image::Rgb([10, 20, 30]))
        .save(dir.path().join("stone.png"))
        .unwrap();
    let remade = model::glb_in(cache.path(), &path, None, Enh::new(0.0, 0.0, 0.0)).unwrap();
    assert!(std::fs::metadata(&remade.glb).unwrap().modified().unwrap() > before);
}

#[test]
fn a_texture_or_material_library_that_is_not_there_is_a_warning() {
    let dir = temp_dir("obj-missing");
    let path = write_wall(dir.path());
    std::fs::remove_file(dir.path().join("stone.png")).unwrap();
    let m = obj::read(&path).unwrap();
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("stone.png") && w.contains("not there")),
        "{:?}",
        m.warnings
    );
    // The converted copy keeps the warning until the texture appears, then is made anew.
    let cache = temp_dir("obj-missing-cache");
    let zero = Enh::new(0.0, 0.0, 0.0);
    let without = model::glb_in(cache.path(), &path, None, zero).unwrap();
    assert_eq!(without.warnings, m.warnings);
    let kept = model::glb_in(cache.path(), &path, None, zero).unwrap();
    assert_eq!(kept, without);
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 150, 100]))
        .save(dir.path().join("stone.png"))
        .unwrap();
    let with = model::glb_in(cache.path(), &path, None, zero).unwrap();
    assert!(with.warnings.is_empty(), "{:?}", with.warnings);
    std::fs::remove_file(dir.path().join("stone.png")).unwrap();
    std::fs::remove_file(dir.path().join("wall.mtl")).unwrap();
    let m = obj::read(&path).unwrap();
    assert!(
        m.warnings.iter().any(|w| w.contains("wall.mtl")),
        "{:?}",
        m.warnings
    );
    assert_eq!(m.triangle_count(), 3);
}

#[test]
fn a_ply_brings_colours_and_texture_coordinates() {
    let dir = temp_dir("ply-quad");
    let path = dir.path().join("quad.ply");
    std::fs::write(&path, QUAD_PLY).unwrap();
    image::RgbImage::new(2, 2)
        .save(dir.path().join("stone.png"))
        .unwrap();
    let m = ply::read(&path).unwrap();
    assert_eq!(m.format, "PLY ASCII");
    let q = &m.meshes[0];
    assert_eq!(q.name, "quad");
    assert_eq!((q.positions.len(), q.indices.len()), (4, 6));
    assert_eq!(q.colors[1], [0, 255, 0, 255]);
    assert_eq!(q.uv[2], Vec2::new(1.0, 0.0));
    assert_eq!(
        m.materials[0].texture.as_deref(),
        Some(dir.path().join("stone.png").as_path())
    );
    let cache = temp_dir("ply-quad-cache");
    let c = model::glb_in(cache.path(), &path, None, Enh::new(0.0, 0.0, 0.0)).unwrap();
    let doc = glb_json(&c.glb);
    let attributes = &doc["meshes"][0]["primitives"][0]["attributes"];
    assert!(attributes["COLOR_0"].is_number(), "{attributes}");
    assert!(attributes["TEXCOORD_0"].is_number(), "{attributes}");

    // Big-endian, per-corner texture coordinates: each corner its own vertex.
    let points = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ONE];
    let bytes = binary_ply(&points, &[[0, 1, 2], [1, 3, 2]], true, true);
    let m = ply::from_bytes(&bytes, Path::new("wedges.ply")).unwrap();
    assert_eq!(m.format, "PLY binary big-endian");
    let w = &m.meshes[0];
    assert_eq!((w.positions.len(), w.uv.len(), w.indices.len()), (6, 6, 6));
    assert_eq!(w.positions[w.indices[4] as usize], DVec3::ONE);
    assert!((w.uv[w.indices[4] as usize] - Vec2::new(0.08, 1.0 - 0.09)).length() < 1e-6);
}

#[test]
fn a_scan_in_its_crs_keeps_its_millimetres() {
    // A 30 m building surveyed in GGRS87, every vertex a tenth of a millimetre off the grid:
    // in f32 at these coordinates the spacing is 6 cm in E and 25 cm in N.
    let mut rng = Rng::new(0x5CA7);
    let truth: Vec<DVec3> = (0..600)
        .map(|_| {
            DVec3::new(
                502_341.0 + 30.0 * rng.unit(),
                3_911_207.0 + 30.0 * rng.unit(),
                12.0 + 15.0 * rng.unit(),
            ) + DVec3::splat(0.000_1)
        })
        .collect();
    let triangles: Vec<[u32; 3]> = (0..200).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
    let dir = temp_dir("ply-crs");
    let path = dir.path().join("survey.ply");
    std::fs::write(&path, binary_ply(&truth, &triangles, false, false)).unwrap();
    let scan = model::read(&path).unwrap();
    assert_eq!(model::detect(&scan), Coordinates::Crs);
    let origin = model::origin_for(&scan);
    assert_eq!(
        (origin.e, origin.n, origin.h),
        (502_356.0, 3_911_222.0, 12.0)
    );
    let cache = temp_dir("ply-crs-cache");
    let c = model::glb_in(cache.path(), &path, None, origin).unwrap();
    assert_eq!(c.coordinates, Coordinates::Crs);
    let local = &cupola_core::io::gltf::read_meshes(&c.glb).unwrap()[0].mesh;
    let georef = cupola_core::georef::Georef {
        crs: "GGRS87".into(),
        origin,
    };
    let (mut worst, mut naive) = (0.0f64, 0.0f64);
    for (p, t) in local.positions.iter().zip(&truth) {
        let back = georef.to_crs(*p).to_dvec3();
        worst = worst.max((back - *t).abs().max_element());
        naive = naive.max((t.as_vec3().as_dvec3() - *t).abs().max_element());
    }
    println!(
        "CRS scan read back: worst {:.4} mm (f32 before the origin: {naive:.3} m)",
        worst * 1e3
    );
    assert!(worst < 0.01e-3, "worst {worst} m");
    assert!(
        naive > 0.01,
        "the test's coordinates are large enough to matter"
    );
    // Opened alone, the layout and origin are found once and kept: opened again, the scan is
    // not read (here it was spoiled behind the cache's back, its size and time kept), until
    // it changes.
    let alone = temp_dir("ply-crs-alone");
    let (first, o) = model::alone_in(alone.path(), &path).unwrap();
    assert_eq!((first.coordinates, o), (Coordinates::Crs, origin));
    let time = std::fs::metadata(&path).unwrap().modified().unwrap();
    let size = std::fs::metadata(&path).unwrap().len() as usize;
    std::fs::write(&path, vec![b'x'; size]).unwrap();
    let file = std::fs::File::options().write(true).open(&path).unwrap();
    file.set_modified(time).unwrap();
    drop(file);
    assert_eq!(model::alone_in(alone.path(), &path).unwrap(), (first, o));
    std::fs::write(&path, vec![b'x'; size + 1]).unwrap();
    let e = model::alone_in(alone.path(), &path).unwrap_err();
    assert!(e.contains("not a PLY"), "{e}");
    std::fs::write(&path, binary_ply(&truth, &triangles, false, false)).unwrap();
    // The scene's origin moved: the file is placed again.
    let moved = Enh::new(origin.e + 100.0, origin.n, origin.h);
    let c2 = model::glb_in(cache.path(), &path, None, moved).unwrap();
    assert_ne!(c2.glb, c.glb);
    let local2 = &cupola_core::io::gltf::read_meshes(&c2.glb).unwrap()[0].mesh;
    assert!((local2.positions[0].x - (local.positions[0].x - 100.0)).abs() < 1e-4);
}

#[test]
fn the_layout_of_a_file_s_axes_is_read_or_given() {
    let p = DVec3::new(1.0, 2.0, 3.0);
    let o = Enh::new(0.0, 0.0, 0.0);
    // Z up: north (y) is the scene's −z, up (z) its y.
    assert_eq!(
        model::to_local(p, Coordinates::ZUp, o),
        Vec3::new(1.0, 3.0, -2.0)
    );
    assert_eq!(
        model::to_local(p, Coordinates::YUp, o),
        Vec3::new(1.0, 2.0, 3.0)
    );
    let crs = Enh::new(1.0, 1.0, 1.0);
    assert_eq!(
        model::to_local(p, Coordinates::Crs, crs),
        Vec3::new(0.0, 2.0, -1.0)
    );
    // Given by the scene, the layout is used as it is.
    let dir = temp_dir("obj-yup");
    let path = write_wall(dir.path());
    let cache = temp_dir("obj-yup-cache");
    let c = model::glb_in(cache.path(), &path, Some(Coordinates::YUp), o).unwrap();
    let meshes = cupola_core::io::gltf::read_meshes(&c.glb).unwrap();
    let wall = meshes.iter().find(|n| n.name == "wall").unwrap();
    assert_eq!(wall.mesh.bounds().max.z, 3.0);
}

/// The file a glTF binary holds as JSON.
pub(super) fn glb_json(path: &Path) -> serde_json::Value {
    let bytes = std::fs::read(path).unwrap();
    let len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    serde_json::from_slice(&bytes[20..20 + len]).unwrap()
}

/// Reads a case ([`super::mutations::survive`]: no panic, no hang); a refusal says something;
/// what is read is whole.
fn survive(
    what: &str,
    read: impl FnOnce() -> Result<cupola_core::io::imported::Imported, String>,
) -> Result<(), String> {
    match super::mutations::survive(what, read) {
        Ok(m) => {
            for mesh in &m.meshes {
                let n = mesh.positions.len();
                assert!(
                    mesh.indices.iter().all(|&i| (i as usize) < n),
                    "{what}: an index past the vertices"
                );
                assert!(
                    mesh.positions.iter().all(|p| p.is_finite()),
                    "{what}: a position not finite"
                );
                assert!(mesh.indices.len().is_multiple_of(3), "{what}");
            }
            Ok(())
        }
        Err(e) => {
            assert!(!e.is_empty(), "{what}: an empty message");
            Err(e)
        }
    }
}

/// Random byte edits of `original`: flips, insertions, deletions, cut-offs.
fn fuzzed(original: &[u8], rng: &mut Rng, n: usize) -> Vec<Vec<u8>> {
    (0..n)
        .map(|_| {
            let mut b = original.to_vec();
            for _ in 0..1 + (rng.next_u64() % 4) {
                let at = (rng.next_u64() as usize) % b.len().max(1);
                match rng.next_u64() % 4 {
                    0 if !b.is_empty() => b[at] ^= 1 << (rng.next_u64() % 8),
                    1 => b.insert(at, rng.next_u64() as u8),
                    2 if !b.is_empty() => {
                        b.remove(at);
                    }
                    _ => b.truncate(at),
                }
            }
            b
        })
        .collect()
}

/// Mutations with a known fault, each with what its refusal must name.
fn obj_cases() -> Vec<(String, String, &'static str)> {
    let base = WALL_OBJ.to_owned();
    let mut cases = vec![
        (
            "a coordinate that is not a number".into(),
            base.replace("v 2 0 3", "v 2 zero 3"),
            "line 6",
        ),
        ("NaN".into(), base.replace("v 2 0 3", "v 2 nan 3"), "line 6"),
        (
            "infinity".into(),
            base.replace("v 2 0 3", "v 2 0 inf"),
            "line 6",
        ),
        (
            "a face past the vertices".into(),
            base.replace("f 5 6 7", "f 5 6 99"),
            "line 19",
        ),
        (
            "a face of two vertices".into(),
            base.replace("f 5 6 7", "f 5 6"),
            "line 19",
        ),
        (
            "a face of words".into(),
            base.replace("f 5 6 7", "f a b c"),
            "line 19",
        ),
        (
            "a normal of two numbers".into(),
            base.replace("vn 0 -1 0", "vn 0 -1"),
            "line 12",
        ),
        (
            "not text".into(),
            base.replace("o step", "o st\u{0}\u{ff}ep"),
            "",
        ),
        (
            "no faces".into(),
            base.lines()
                .filter(|l| !l.starts_with('f'))
                .collect::<Vec<_>>()
                .join("\n"),
            "no triangles",
        ),
    ];
    for k in 0..30 {
        let at = k * base.len() / 30;
        cases.push((format!("cut at byte {at}"), base[..at].to_owned(), ""));
    }
    cases
}

fn ply_cases() -> Vec<(String, Vec<u8>, &'static str)> {
    let ascii = QUAD_PLY.to_owned();
    let points = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ONE];
    let binary = binary_ply(&points, &[[0, 1, 2], [1, 3, 2]], false, false);
    let header_end = binary
        .windows(11)
        .position(|w| w == b"end_header\n")
        .unwrap()
        + 11;
    let mut cases: Vec<(String, Vec<u8>, &'static str)> = vec![
        (
            "ASCII: a lying vertex count".into(),
            ascii.replace("vertex 4", "vertex 4000000000").into(),
            "declares 4000000000",
        ),
        (
            "ASCII: one vertex more than there is".into(),
            ascii.replace("vertex 4", "vertex 5").into(),
            "",
        ),
        (
            "ASCII: a lying face count".into(),
            ascii.replace("face 1", "face 99999999").into(),
            "declares 99999999",
        ),
        (
            "ASCII: NaN".into(),
            ascii.replace("1 1 0 0 0 255", "1 nan 0 0 0 255").into(),
            "line 18",
        ),
        (
            "ASCII: a word for a number".into(),
            ascii.replace("1 1 0 0 0 255", "1 one 0 0 0 255").into(),
            "line 18",
        ),
        (
            "ASCII: a colour that is not a byte".into(),
            ascii.replace("0 255 0 1 0", "0 2.5 0 1 0").into(),
            "line 17",
        ),
        (
            "ASCII: a face past the vertices".into(),
            ascii.replace("4 0 1 2 3", "4 0 1 2 9").into(),
            "face 0",
        ),
        (
            "ASCII: a list longer than the file".into(),
            ascii.replace("4 0 1 2 3", "200 0 1 2 3").into(),
            "face 0",
        ),
        (
            "ASCII: no z".into(),
            ascii.replace("property float z\n", "").into(),
            "no `z`",
        ),
        (
            "ASCII: a type that is not one".into(),
            ascii
                .replace("property float x", "property string x")
                .into(),
            "header",
        ),
        (
            "ASCII: no end of header".into(),
            ascii.replace("end_header", "end").into(),
            "",
        ),
        ("not a PLY".into(), b"PK\x03\x04 zip".to_vec(), "not a PLY"),
    ];
    let mut lying = binary.clone();
    let text =
        String::from_utf8_lossy(&binary[..header_end]).replace("vertex 4", "vertex 4294967295");
    lying.splice(..header_end, text.into_bytes());
    cases.push((
        "binary: a lying vertex count".into(),
        lying,
        "declares 4294967295",
    ));
    let mut list = binary.clone();
    list[header_end + 4 * 24] = 255;
    cases.push(("binary: a list count past the file".into(), list, "face 0"));
    let mut nan = binary.clone();
    nan[header_end + 8..header_end + 16].copy_from_slice(&f64::NAN.to_le_bytes());
    cases.push(("binary: NaN".into(), nan, "vertex 0"));
    let mut index = binary.clone();
    index[header_end + 4 * 24 + 1..header_end + 4 * 24 + 5].copy_from_slice(&(-7i32).to_le_bytes());
    cases.push(("binary: a negative index".into(), index, "face 0"));
    for k in 0..30 {
        let at = header_end + k * (binary.len() - header_end) / 30;
        cases.push((
            format!("binary: cut at byte {at}"),
            binary[..at].to_vec(),
            "",
        ));
        let at = k * ascii.len() / 30;
        cases.push((
            format!("ASCII: cut at byte {at}"),
            ascii.as_bytes()[..at].to_vec(),
            "",
        ));
    }
    cases
}

#[test]
fn broken_obj_and_ply_files_are_refused_with_the_place_never_a_panic() {
    let dir = temp_dir("scan-mutations");
    std::fs::write(dir.path().join("wall.mtl"), WALL_MTL).unwrap();
    let (mut read, mut refused) = (0, 0);
    for (what, text, names) in obj_cases() {
        match survive(&what, || obj::from_bytes(text.as_bytes(), dir.path())) {
            Ok(()) => read += 1,
            Err(e) => {
                assert!(
                    e.contains(names),
                    "OBJ, {what}: `{e}` does not name `{names}`"
                );
                refused += 1;
            }
        }
    }
    for (what, bytes, names) in ply_cases() {
        match survive(&what, || {
            ply::from_bytes(&bytes, &dir.path().join("case.ply"))
        }) {
            Ok(()) => read += 1,
            Err(e) => {
                assert!(
                    e.contains(names),
                    "PLY, {what}: `{e}` does not name `{names}`"
                );
                refused += 1;
            }
        }
    }
    println!(
        "{} broken OBJ and PLY files: {read} read, {refused} refused",
        read + refused
    );
    assert!(refused >= 60, "{refused} refused");
}

/// The readers' fuzz harness: seeded random edits of a valid file of each kind.
#[test]
fn fuzzed_obj_and_ply_files_never_panic_or_hang() {
    const PER_READER: usize = 3000;
    let dir = temp_dir("scan-fuzz");
    std::fs::write(dir.path().join("wall.mtl"), WALL_MTL).unwrap();
    let mut rng = Rng::new(0xF022);
    let points: Vec<DVec3> = (0..40)
        .map(|k| DVec3::new(k as f64, (k * k) as f64 * 0.1, 1.0))
        .collect();
    let triangles: Vec<[u32; 3]> = (0..38).map(|k| [k, k + 1, k + 2]).collect();
    let binary = binary_ply(&points, &triangles, false, true);
    let seeds: [(&str, &[u8]); 3] = [
        ("OBJ", WALL_OBJ.as_bytes()),
        ("PLY ASCII", QUAD_PLY.as_bytes()),
        ("PLY binary", &binary),
    ];
    for (kind, seed) in seeds {
        let (mut read, mut refused) = (0, 0);
        for (k, bytes) in fuzzed(seed, &mut rng, PER_READER).iter().enumerate() {
            let what = format!("{kind} input {k}");
            let out = if kind == "OBJ" {
                survive(&what, || obj::from_bytes(bytes, dir.path()))
            } else {
                survive(&what, || ply::from_bytes(bytes, &dir.path().join("f.ply")))
            };
            match out {
                Ok(()) => read += 1,
                Err(_) => refused += 1,
            }
        }
        println!("fuzz, {kind}: {PER_READER} inputs, {read} read, {refused} refused");
        assert!(
            refused > 0 && read > 0,
            "{kind}: {read} read, {refused} refused"
        );
    }
}
