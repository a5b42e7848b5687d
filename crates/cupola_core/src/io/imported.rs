//! A scanned or exported model as its file holds it, before Cupola places it: what the OBJ
//! and PLY readers ([`super::obj`], [`super::ply`]) give and [`super::model`] turns into the
//! glTF every part of Cupola reads.
//!
//! Positions stay in `f64` in the file's own frame: a scan exported in its CRS (E ≈ 500 000 m)
//! keeps its millimetres until the scene's origin is taken off, and only then becomes `f32`.

use glam::{DVec3, Vec2, Vec3};
use std::path::{Path, PathBuf};

/// One mesh of the file: an OBJ object or group with one material, or a PLY file's faces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImportedMesh {
    pub name: String,
    /// In the file's frame and units, as written.
    pub positions: Vec<DVec3>,
    /// One per position, or none (then computed from the faces).
    pub normals: Vec<Vec3>,
    /// One per position, or none.
    pub uv: Vec<Vec2>,
    /// sRGB with alpha, one per position, or none.
    pub colors: Vec<[u8; 4]>,
    /// Triangles, three indices each.
    pub indices: Vec<u32>,
    /// Index into [`Imported::materials`].
    pub material: Option<usize>,
}

/// A material of the file: its colour and the image that paints it, where found.
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedMaterial {
    pub name: String,
    /// Linear RGBA.
    pub base_color: [f32; 4],
    /// The texture file, resolved against the file's folder; `None` when the file names none
    /// or the one it names is not there (a warning says which).
    pub texture: Option<PathBuf>,
}

/// Everything a model file holds that Cupola shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Imported {
    /// The file's format as a user names it ("OBJ", "PLY binary little-endian").
    pub format: String,
    pub meshes: Vec<ImportedMesh>,
    pub materials: Vec<ImportedMaterial>,
    /// Faults a user can live with, each in a sentence.
    pub warnings: Vec<String>,
    /// The other files the reader read or looked for (material libraries, textures), found
    /// or not: a copy made from the model is stale once any of them changes or appears.
    pub uses: Vec<PathBuf>,
}

impl Imported {
    pub fn vertex_count(&self) -> usize {
        self.meshes.iter().map(|m| m.positions.len()).sum()
    }

    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().map(|m| m.indices.len() / 3).sum()
    }

    /// The corners of the box round every vertex, in the file's frame; `None` without one.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let mut all = self.meshes.iter().flat_map(|m| m.positions.iter().copied());
        let first = all.next()?;
        Some(all.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }
}

/// Fails on an index past the vertices and on a triangle with no area everywhere, naming the
/// mesh and the triangle; counts the degenerate ones as a warning otherwise.
pub(super) fn check_triangles(model: &mut Imported) -> Result<(), String> {
    let (mut triangles, mut degenerate) = (0usize, 0usize);
    for m in &model.meshes {
        let n = m.positions.len();
        if let Some(k) = m.indices.iter().position(|&i| i as usize >= n) {
            return Err(format!(
                "mesh `{}`: triangle {} uses vertex {} of {n}",
                m.name,
                k / 3,
                m.indices[k]
            ));
        }
        for t in m.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| m.positions[t[k] as usize]);
            triangles += 1;
            degenerate += ((b - a).cross(c - a).length_squared() <= 0.0) as usize;
        }
    }
    model
        .warnings
        .extend(degenerate_triangles(triangles, degenerate)?);
    Ok(())
}

/// What `degenerate` triangles of `triangles` mean for a model: a refusal when it has no
/// triangle with an area, a warning when some have none.
pub(super) fn degenerate_triangles(
    triangles: usize,
    degenerate: usize,
) -> Result<Option<String>, String> {
    if triangles == 0 {
        return Err("the model has no triangles".into());
    }
    if degenerate == triangles {
        return Err(format!(
            "all {triangles} triangles of the model are degenerate (no area)"
        ));
    }
    Ok((degenerate > 0).then(|| {
        format!(
            "{degenerate} of {triangles} triangles are degenerate (no area): they show nothing \
             and cannot be picked"
        )
    }))
}

/// Why the texture file `file` (named `named` in the model) cannot paint its surfaces, if it
/// cannot: not there, or not a PNG or JPEG, the images Cupola reads.
pub(super) fn texture_fault(file: &Path, named: &str) -> Option<String> {
    let readable = matches!(
        file.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("png" | "jpg" | "jpeg")
    );
    if !file.is_file() {
        Some(format!("texture `{named}` is not there"))
    } else if !readable {
        Some(format!(
            "texture `{named}` is not PNG or JPEG, which Cupola reads"
        ))
    } else {
        None
    }
}

/// The linear value of an sRGB-encoded channel (IEC 61966-2-1).
pub(super) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
