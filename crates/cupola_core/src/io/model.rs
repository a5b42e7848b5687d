//! The one door every model file comes in by: plain glTF as it is, packed glTF made plain
//! ([`super::unpack`]), OBJ and PLY turned into glTF.
//!
//! Everything in Cupola that reads a model (the walkthrough through Bevy's asset server, the
//! bake, the deviation maps, `segment`, `develop`, `info`) reads glTF. An OBJ or PLY file is
//! read once ([`super::obj`], [`super::ply`]), placed in the scene's local frame — in `f64`
//! until the scene's origin is off, so a scan exported in its CRS keeps its millimetres — and
//! written as a `.glb` in Cupola's model cache ([`cache_dir`]), which every door then opens.
//! The cached file is made again when the scan, its material library or a texture changes
//! (their sizes and times are kept beside it), or the scene's origin moves.
//!
//! How the file's coordinates are laid out is [`Coordinates`]: given by the scene, or read
//! from the file — coordinates more than [`CRS_BEYOND_M`] from zero are a CRS's (x, y, z =
//! E, N, H), smaller ones local metres with z up, as scanners and photogrammetry write them.

use super::gltf::{Document, Image, Material, ModelCheck, Node};
use super::imported::Imported;
use crate::geometry::mesh::Mesh;
use crate::georef::Enh;
use glam::{DVec3, Vec3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// How an OBJ's or PLY's coordinates are laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Coordinates {
    /// x, y, z are easting, northing and height in the scene's CRS.
    Crs,
    /// Local metres, z up (scanners, Metashape, RealityCapture, CloudCompare, MeshLab).
    ZUp,
    /// Local metres, y up (glTF, Blender's OBJ export).
    YUp,
}

/// A file's coordinates farther than this from zero (in x or y) are read as a CRS's: no
/// monument's local frame reaches that far from its origin, and every projected CRS's
/// coordinates are far larger.
pub const CRS_BEYOND_M: f64 = 10_000.0;

/// The model formats Cupola opens, as a user reads them.
pub const FORMATS: &str = "a glTF 2.0 (.glb, .gltf), OBJ (.obj) or PLY (.ply) model";

/// What a model file is, by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Gltf,
    Obj,
    Ply,
    /// LAS, LAZ, E57: read by [`super::cloud`]; a model only as the surface meshed from it
    /// ([`cloud_surface`]).
    Cloud,
}

pub fn kind(path: &Path) -> Option<Kind> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    match ext.as_str() {
        "glb" | "gltf" => Some(Kind::Gltf),
        "obj" => Some(Kind::Obj),
        "ply" => Some(Kind::Ply),
        "las" | "laz" | "e57" => Some(Kind::Cloud),
        _ => None,
    }
}

/// Reads an OBJ or PLY file as it is (glTF files are read by [`super::gltf`]).
pub fn read(path: &Path) -> Result<Imported, String> {
    if !path.exists() {
        return Err("the file does not exist".into());
    }
    match kind(path) {
        Some(Kind::Obj) => super::obj::read(path),
        Some(Kind::Ply) => {
            // Read whole first, so a broken file is refused with its fault; one with no faces
            // is a point cloud.
            let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))?;
            let mut model = super::ply::points_and_faces(&bytes, path)?;
            if model.meshes.iter().all(|m| m.indices.is_empty()) {
                return Err(POINTS_NOT_DRAWN.into());
            }
            super::imported::check_triangles(&mut model)?;
            Ok(model)
        }
        Some(Kind::Cloud) => Err(POINTS_NOT_DRAWN.into()),
        _ => Err(format!("not {FORMATS}")),
    }
}

/// The layout a file's coordinates have when the scene does not say.
pub fn detect(model: &Imported) -> Coordinates {
    match model.bounds() {
        Some((lo, hi)) => detect_bounds(lo, hi),
        None => Coordinates::ZUp,
    }
}

/// [`detect`] of a box in the file's frame: a CRS's beyond [`CRS_BEYOND_M`] in x or y.
pub fn detect_bounds(lo: DVec3, hi: DVec3) -> Coordinates {
    if lo.x.abs().max(hi.x.abs()).max(lo.y.abs().max(hi.y.abs())) > CRS_BEYOND_M {
        Coordinates::Crs
    } else {
        Coordinates::ZUp
    }
}

/// A local origin for a model in CRS coordinates opened without a scene: its plan's centre
/// and its lowest point, rounded to the metre so local coordinates read as round offsets.
pub fn origin_for(model: &Imported) -> Enh {
    let (lo, hi) = model.bounds().unwrap_or_default();
    let c = (lo + hi) / 2.0;
    Enh::new(c.x.round(), c.y.round(), lo.z.round())
}

/// The point of the scene's local frame (y up, metres) of a file's point.
pub fn to_local(p: DVec3, coordinates: Coordinates, origin: Enh) -> Vec3 {
    // Taken off in f64, so millimetres at E ≈ 500 000 m survive the f32.
    to_local_f64(p, coordinates, origin).as_vec3()
}

/// [`to_local`] kept in `f64`.
pub fn to_local_f64(p: DVec3, coordinates: Coordinates, origin: Enh) -> DVec3 {
    match coordinates {
        Coordinates::Crs => DVec3::new(p.x - origin.e, p.z - origin.h, -(p.y - origin.n)),
        Coordinates::ZUp => DVec3::new(p.x, p.z, -p.y),
        Coordinates::YUp => p,
    }
}

fn direction_to_local(v: Vec3, coordinates: Coordinates) -> Vec3 {
    match coordinates {
        Coordinates::Crs | Coordinates::ZUp => Vec3::new(v.x, v.z, -v.y),
        Coordinates::YUp => v,
    }
}

/// The model as a glTF document in the scene's local frame: one node per mesh (named as the
/// file names it, made unique), its material, the textures embedded.
pub fn to_document(
    model: &Imported,
    coordinates: Coordinates,
    origin: Enh,
) -> Result<Document, String> {
    let mut doc = Document {
        root_name: "model".into(),
        ..Default::default()
    };
    for m in &model.materials {
        let texture = match &m.texture {
            Some(file) => {
                let bytes =
                    std::fs::read(file).map_err(|e| format!("texture {}: {e}", file.display()))?;
                let png = file
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("png"));
                doc.images.push(if png {
                    Image::Embedded(bytes)
                } else {
                    Image::EmbeddedJpeg(bytes)
                });
                Some(doc.images.len() - 1)
            }
            None => None,
        };
        let color = if texture.is_some() {
            [1.0, 1.0, 1.0, m.base_color[3]]
        } else {
            m.base_color
        };
        doc.materials
            .push(Material::matte(&m.name, color, texture, true));
    }
    // Meshes without a material: a light stone grey, white under vertex colours.
    let plain = doc.materials.len();
    doc.materials
        .push(Material::matte("plain", [0.8, 0.8, 0.8, 1.0], None, true));
    let coloured = doc.materials.len();
    doc.materials
        .push(Material::matte("vertex colours", [1.0; 4], None, true));
    let mut names = std::collections::HashSet::new();
    let mut untextured = std::collections::HashMap::new();
    for (k, m) in model.meshes.iter().enumerate() {
        let mut name = m.name.clone();
        if !names.insert(name.clone()) {
            name = format!("{} {k}", m.name);
            names.insert(name.clone());
        }
        let n = m.positions.len();
        let mut mesh = Mesh {
            positions: m
                .positions
                .iter()
                .map(|&p| to_local(p, coordinates, origin))
                .collect(),
            normals: m
                .normals
                .iter()
                .map(|&v| direction_to_local(v, coordinates))
                .collect(),
            uv0: if m.uv.len() == n {
                m.uv.clone()
            } else {
                Vec::new()
            },
            uv1: Vec::new(),
            indices: m.indices.clone(),
        };
        if mesh.normals.len() != n || mesh.normals.iter().any(|v| v.length_squared() < 1e-12) {
            mesh.compute_normals();
        } else {
            mesh.normals = mesh.normals.iter().map(|v| v.normalize()).collect();
        }
        let colors = if m.colors.len() == n {
            m.colors.clone()
        } else {
            Vec::new()
        };
        let mut material = m
            .material
            .unwrap_or(if colors.is_empty() { plain } else { coloured });
        // A texture needs coordinates to be drawn (a renderer refuses the mesh otherwise):
        // without them the mesh shows the material's colour.
        if mesh.uv0.is_empty() && doc.materials[material].base_color_texture.is_some() {
            material = *untextured.entry(material).or_insert_with(|| {
                let mut bare = doc.materials[material].clone();
                bare.base_color_texture = None;
                bare.base_color = model.materials[material].base_color;
                bare.name = format!("{} (no texture coordinates)", bare.name);
                doc.materials.push(bare);
                doc.materials.len() - 1
            });
        }
        doc.nodes.push(Node {
            name,
            mesh,
            material,
            colors,
        });
    }
    Ok(doc)
}

/// Where converted models are kept: `$CUPOLA_CACHE_DIR`, else `$XDG_CACHE_HOME/cupola/models`,
/// else `~/.cache/cupola/models`.
pub fn cache_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CUPOLA_CACHE_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_CACHE_HOME") {
        return PathBuf::from(d).join("cupola").join("models");
    }
    std::env::var_os("HOME")
        .map(|h| PathBuf::from(h).join(".cache"))
        .unwrap_or_else(std::env::temp_dir)
        .join("cupola")
        .join("models")
}

/// A model file ready for every door: a plain glTF file as it is; a packed glTF, an OBJ or a
/// PLY converted into the cache (made anew only when it or what it uses changed).
/// `coordinates` as the scene gives them, else read from the file; `origin`, the scene's, for
/// CRS coordinates. Also returns the layout used and the reader's warnings (none for a plain
/// glTF).
pub fn glb_for(
    path: &Path,
    coordinates: Option<Coordinates>,
    origin: Enh,
) -> Result<Converted, String> {
    glb_in(&cache_dir(), path, coordinates, origin)
}

/// [`glb_for`] with the cache in `dir`.
pub fn glb_in(
    dir: &Path,
    path: &Path,
    coordinates: Option<Coordinates>,
    origin: Enh,
) -> Result<Converted, String> {
    converted(dir, path, coordinates, origin, || read(path))
}

/// How a scan opened without a scene is placed, and the file to read: its layout read from
/// it ([`detect`]) and, for CRS coordinates, the local origin [`origin_for`] gives it. Both
/// are kept in the cache, so opening the scan again reads it no more than a scene would.
pub fn alone(path: &Path) -> Result<(Converted, Enh), String> {
    alone_in(&cache_dir(), path)
}

/// [`alone`] with the cache in `dir`.
pub fn alone_in(dir: &Path, path: &Path) -> Result<(Converted, Enh), String> {
    alone_with(dir, path, &|| read(path))
}

/// What a point cloud is refused with where a surface is wanted.
pub const POINTS_NOT_DRAWN: &str = "a point cloud, not a surface: the walkthrough draws it as \
     points, and `cupola segment` and `cupola develop` mesh a dome's or a vault's cloud";

/// The surface of a dome's or a vault's point cloud ([`crate::geometry::cloud_surface`]:
/// every point a vertex), placed and kept in the cache as a scan opened alone is ([`alone`]).
pub fn cloud_surface(path: &Path) -> Result<(Converted, Enh), String> {
    cloud_surface_in(&cache_dir(), path)
}

/// [`cloud_surface`] with the cache in `dir`.
pub fn cloud_surface_in(dir: &Path, path: &Path) -> Result<(Converted, Enh), String> {
    alone_with(dir, path, &|| meshed_cloud(path))
}

/// A cloud read and meshed, as a model of one mesh, `surface`.
fn meshed_cloud(path: &Path) -> Result<Imported, String> {
    let cloud = super::cloud::read(path)?;
    let surface = crate::geometry::cloud_surface(&cloud.points)?;
    let mut warnings = cloud.warnings;
    warnings.push(format!(
        "meshed from its {} points as a dome's or a vault's surface: {} triangles over a \
         typical spacing of {:.1} mm, {} left out across gaps",
        cloud.points.len(),
        surface.triangles.len(),
        surface.spacing * 1000.0,
        surface.gaps
    ));
    Ok(Imported {
        format: cloud.format,
        meshes: vec![super::imported::ImportedMesh {
            name: "surface".into(),
            colors: cloud
                .colors
                .iter()
                .map(|c| [c[0], c[1], c[2], 255])
                .collect(),
            positions: cloud.points,
            indices: surface.triangles.into_iter().flatten().collect(),
            ..Default::default()
        }],
        warnings,
        ..Default::default()
    })
}

/// [`alone_in`] with the model read by `read`.
fn alone_with(
    dir: &Path,
    path: &Path,
    read: &dyn Fn() -> Result<Imported, String>,
) -> Result<(Converted, Enh), String> {
    let zero = Enh::new(0.0, 0.0, 0.0);
    if kind(path) == Some(Kind::Gltf) {
        return Ok((glb_in(dir, path, None, zero)?, zero));
    }
    let source = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let own = stamp(&source).ok_or_else(|| "the file does not exist".to_owned())?;
    let record = dir.join(format!(
        "{}-{}.alone.ron",
        stem(&source),
        key(&(CONVERTER, &source, own))
    ));
    let kept = std::fs::read_to_string(&record)
        .ok()
        .and_then(|t| ron::from_str::<(Coordinates, Enh)>(&t).ok());
    if let Some((c, origin)) = kept
        && let Ok(converted) = converted(dir, path, Some(c), origin, read)
    {
        return Ok((converted, origin));
    }
    let scan = read()?;
    let c = detect(&scan);
    let origin = match c {
        Coordinates::Crs => origin_for(&scan),
        _ => zero,
    };
    let converted = converted(dir, path, Some(c), origin, move || Ok(scan))?;
    let text = ron::to_string(&(c, origin)).map_err(|e| e.to_string())?;
    super::atomic::write_atomic(&record, text.as_bytes())
        .map_err(|e| format!("cannot keep the converted model: {e}"))?;
    Ok((converted, origin))
}

/// The size and modification time of a file, to tell when a converted model is stale.
fn stamp(p: &Path) -> Option<(u64, u64)> {
    let m = std::fs::metadata(p).ok()?;
    let t = m
        .modified()
        .ok()?
        .duration_since(std::time::UNIX_EPOCH)
        .ok()?;
    Some((m.len(), t.as_nanos() as u64))
}

/// A cache file's name part for `parts`.
fn key(parts: &impl std::hash::Hash) -> String {
    use std::hash::Hasher;
    let mut h = std::collections::hash_map::DefaultHasher::new();
    parts.hash(&mut h);
    format!("{:016x}", h.finish())
}

fn stem(source: &Path) -> String {
    source
        .file_stem()
        .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned())
}

fn converted(
    dir: &Path,
    path: &Path,
    coordinates: Option<Coordinates>,
    origin: Enh,
    read: impl FnOnce() -> Result<Imported, String>,
) -> Result<Converted, String> {
    let kind = kind(path).ok_or_else(|| format!("not {FORMATS}"))?;
    let packing = match kind {
        Kind::Gltf => super::unpack::packing(path)?,
        _ => Vec::new(),
    };
    if kind == Kind::Gltf && packing.is_empty() {
        return Ok(Converted {
            glb: path.to_owned(),
            coordinates: Coordinates::YUp,
            warnings: Vec::new(),
        });
    }
    let source = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
    let own = stamp(&source).ok_or_else(|| "the file does not exist".to_owned())?;
    // The layout given (or `None`, read from the file) and the origin where it matters
    // name the converted file, so a file opened again is found without reading the scan.
    let origin_bits = [origin.e, origin.n, origin.h].map(f64::to_bits);
    let located =
        kind != Kind::Gltf && !matches!(coordinates, Some(Coordinates::ZUp | Coordinates::YUp));
    let key = key(&(
        CONVERTER,
        &source,
        own,
        (kind != Kind::Gltf).then_some(coordinates),
        located.then_some(origin_bits),
    ));
    let stem = stem(&source);
    let glb = dir.join(format!("{stem}-{key}.glb"));
    if let Some(manifest) = fresh(&glb) {
        return Ok(Converted {
            glb,
            coordinates: manifest.coordinates,
            warnings: manifest.warnings,
        });
    }
    let (bytes, used, warnings, c) = if kind == Kind::Gltf {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read it: {e}"))?;
        let plain = super::unpack::unpack(&bytes, path)
            .map_err(|e| format!("cannot unpack its {}: {e}", packing.join(", ")))?;
        (plain.glb, plain.uses, plain.warnings, Coordinates::YUp)
    } else {
        let model = read()?;
        let c = coordinates.unwrap_or_else(|| detect(&model));
        let doc = to_document(&model, c, origin)?;
        (super::gltf::write_glb(&doc), model.uses, model.warnings, c)
    };
    let mut uses = vec![source.clone()];
    uses.extend(used);
    let manifest = Manifest {
        uses: uses.iter().map(|p| (p.clone(), stamp(p))).collect(),
        coordinates: c,
        warnings: warnings.clone(),
    };
    let text = ron::to_string(&manifest).map_err(|e| e.to_string())?;
    super::atomic::write_atomic(&glb, &bytes)
        .and_then(|()| {
            super::atomic::write_atomic(&glb.with_extension("uses.ron"), text.as_bytes())
        })
        .map_err(|e| format!("cannot keep the converted model: {e}"))?;
    Ok(Converted {
        glb,
        coordinates: c,
        warnings,
    })
}

/// Bumped when the conversion changes, so older cached files are not used.
const CONVERTER: u32 = 1;

/// A converted model: the glTF to read, how the source's coordinates were read, and the
/// reader's warnings.
#[derive(Clone, Debug, PartialEq)]
pub struct Converted {
    pub glb: PathBuf,
    pub coordinates: Coordinates,
    pub warnings: Vec<String>,
}

/// What a converted file was made from, kept beside it.
#[derive(Serialize, Deserialize)]
struct Manifest {
    uses: Vec<(PathBuf, Option<(u64, u64)>)>,
    coordinates: Coordinates,
    warnings: Vec<String>,
}

/// The record of a converted file still up to date with everything it was made from.
fn fresh(glb: &Path) -> Option<Manifest> {
    if !glb.is_file() {
        return None;
    }
    let text = std::fs::read_to_string(glb.with_extension("uses.ron")).ok()?;
    let manifest: Manifest = ron::from_str(&text).ok()?;
    manifest
        .uses
        .iter()
        .all(|(p, s)| stamp(p) == *s)
        .then_some(manifest)
}

/// [`super::gltf::check_model`] of any model file, through [`glb_for`]: the reader's
/// warnings first.
pub fn check_model(
    path: &Path,
    coordinates: Option<Coordinates>,
    origin: Enh,
) -> Result<(Converted, ModelCheck), String> {
    let converted = glb_for(path, coordinates, origin)?;
    let check = check_converted(&converted)?;
    Ok((converted, check))
}

/// [`super::gltf::check_model`] of a converted model, the reader's warnings first.
pub fn check_converted(converted: &Converted) -> Result<ModelCheck, String> {
    let mut check = super::gltf::check_model(&converted.glb)?;
    let mut warnings = converted.warnings.clone();
    warnings.append(&mut check.warnings);
    check.warnings = warnings;
    Ok(check)
}
