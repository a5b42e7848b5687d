//! Reading Wavefront OBJ models with their MTL materials and textures, as photogrammetry
//! (Metashape, RealityCapture) and MeshLab export them.
//!
//! Parsing is [tobj](https://docs.rs/tobj)'s, in `f64` (its `use_f64`), polygons fanned into
//! triangles and every corner's position, normal and texture coordinate made one vertex. What
//! tobj does not tell, Cupola adds: the line a fault is on (tobj stops at the first bad line
//! and names only the kind of fault), non-finite coordinates, a material library or texture
//! that is not there (a warning: the surfaces show their base colour). Points and lines are
//! left out. `v x y z r g b` vertex colours (MeshLab's extension) are read.

use super::imported::{Imported, ImportedMaterial, ImportedMesh, check_triangles, texture_fault};
use glam::{DVec3, Vec2, Vec3};
use std::cell::Cell;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};

/// Reads an OBJ file and the material libraries it names. Fails with the line of the first
/// fault; what a user can live with comes back in [`Imported::warnings`].
pub fn read(path: &Path) -> Result<Imported, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))?;
    from_bytes(&bytes, path.parent().unwrap_or(Path::new(".")))
}

/// [`read`] of a file's bytes; `base` is its folder, where its material libraries are.
pub fn from_bytes(bytes: &[u8], base: &Path) -> Result<Imported, String> {
    let base = base.to_owned();
    let lines = Cell::new(0usize);
    let mut reader = Counting {
        inner: bytes,
        newlines: &lines,
    };
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let missing_libraries = std::cell::RefCell::new(Vec::new());
    let libraries = std::cell::RefCell::new(Vec::new());
    let loaded = tobj::load_obj_buf(&mut reader, &options, |lib| {
        let file = base.join(lib);
        libraries.borrow_mut().push(file.clone());
        let result = tobj::load_mtl(&file);
        if let Err(e) = &result {
            missing_libraries
                .borrow_mut()
                .push(format!("material library `{}`: {e}", lib.display()));
        }
        result
    });
    let (models, materials) = match loaded {
        Ok(l) => l,
        Err(e) => {
            let total = bytes.iter().filter(|&&b| b == b'\n').count();
            let at = lines.get();
            let line = if at >= total && !bytes.ends_with(b"\n") {
                total + 1
            } else {
                at.max(1)
            };
            return Err(format!("line {line}: {}", describe(e)));
        }
    };
    let mut model = Imported {
        format: "OBJ".into(),
        uses: libraries.into_inner(),
        ..Default::default()
    };
    for w in missing_libraries.into_inner() {
        model
            .warnings
            .push(format!("{w}: the surfaces show a plain grey"));
    }
    let materials = materials.unwrap_or_default();
    for m in &materials {
        model
            .materials
            .push(material(m, &base, &mut model.warnings, &mut model.uses));
    }
    for (k, m) in models.iter().enumerate() {
        let mesh = &m.mesh;
        let positions: Vec<DVec3> = mesh
            .positions
            .chunks_exact(3)
            .map(|p| DVec3::new(p[0], p[1], p[2]))
            .collect();
        if let Some(bad) = positions.iter().position(|p| !p.is_finite()) {
            let line = first_line(bytes, |l| l.starts_with("v ") && !finite_fields(&l[2..]))
                .map_or_else(String::new, |l| format!("line {l}: "));
            return Err(format!(
                "{line}object `{}`: vertex {bad} is not a finite number",
                m.name
            ));
        }
        let n = positions.len();
        let per_vertex = |len: usize, width: usize| len == n * width;
        let normals = if per_vertex(mesh.normals.len(), 3) {
            mesh.normals
                .chunks_exact(3)
                .map(|v| Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32))
                .collect()
        } else {
            Vec::new()
        };
        let uv = if per_vertex(mesh.texcoords.len(), 2) {
            mesh.texcoords
                .chunks_exact(2)
                // OBJ's v runs up the image, glTF's down.
                .map(|t| Vec2::new(t[0] as f32, 1.0 - t[1] as f32))
                .collect()
        } else {
            Vec::new()
        };
        let colors = if per_vertex(mesh.vertex_color.len(), 3) {
            mesh.vertex_color
                .chunks_exact(3)
                .map(|c| {
                    let q = |v: f64| (v.clamp(0.0, 1.0) * 255.0).round() as u8;
                    [q(c[0]), q(c[1]), q(c[2]), 255]
                })
                .collect()
        } else {
            Vec::new()
        };
        let name = if m.name.is_empty() || m.name == "unnamed_object" {
            format!("object {k}")
        } else {
            m.name.clone()
        };
        model.meshes.push(ImportedMesh {
            name,
            positions,
            normals,
            uv,
            colors,
            indices: mesh.indices.clone(),
            material: mesh.material_id.filter(|&i| i < model.materials.len()),
        });
    }
    check_triangles(&mut model)?;
    Ok(model)
}

fn material(
    m: &tobj::Material,
    base: &Path,
    warnings: &mut Vec<String>,
    uses: &mut Vec<PathBuf>,
) -> ImportedMaterial {
    let kd = m.diffuse.unwrap_or([0.8, 0.8, 0.8]);
    let alpha = m.dissolve.unwrap_or(1.0).clamp(0.0, 1.0);
    let texture = m.diffuse_texture.as_deref().and_then(|t| {
        let file = texture_file(base, t);
        uses.push(file.clone());
        match texture_fault(&file, t) {
            Some(fault) => {
                warnings.push(format!(
                    "material `{}`: {fault}: its surfaces show their base colour",
                    m.name
                ));
                None
            }
            None => Some(file),
        }
    });
    ImportedMaterial {
        name: m.name.clone(),
        base_color: [kd[0] as f32, kd[1] as f32, kd[2] as f32, alpha as f32],
        texture,
    }
}

/// The file a `map_Kd` names: its last word (options such as `-s 1 1 1` come first),
/// Windows separators read as `/`, against the material library's folder.
fn texture_file(base: &Path, statement: &str) -> PathBuf {
    let name = if statement.starts_with('-') {
        statement.split_whitespace().last().unwrap_or(statement)
    } else {
        statement
    };
    base.join(name.replace('\\', "/"))
}

fn finite_fields(fields: &str) -> bool {
    fields
        .split_whitespace()
        .all(|f| f.parse::<f64>().is_ok_and(f64::is_finite))
}

/// The number (from 1) of the first line that `bad` picks.
fn first_line(bytes: &[u8], bad: impl Fn(&str) -> bool) -> Option<usize> {
    bytes
        .split(|&b| b == b'\n')
        .position(|l| bad(String::from_utf8_lossy(l).trim()))
        .map(|k| k + 1)
}

fn describe(e: tobj::LoadError) -> String {
    use tobj::LoadError as E;
    match e {
        E::PositionParseError => "a vertex position (`v`) is not three or four numbers".into(),
        E::NormalParseError => "a normal (`vn`) is not three numbers".into(),
        E::TexcoordParseError => "a texture coordinate (`vt`) is not one to three numbers".into(),
        E::ColorParseError => "a vertex colour is not three numbers".into(),
        E::FaceParseError => "a face (`f`) is not a list of vertex indices".into(),
        E::InvalidPolygon => "a face (`f`) has fewer than three vertices".into(),
        E::FaceVertexOutOfBounds => "a face uses a vertex that is not defined before it".into(),
        E::FaceTexCoordOutOfBounds => {
            "a face uses a texture coordinate that is not defined before it".into()
        }
        E::FaceNormalOutOfBounds => "a face uses a normal that is not defined before it".into(),
        E::FaceColorOutOfBounds => "a face uses a vertex colour that is not defined".into(),
        E::ReadError | E::UnrecognizedCharacter => "the text is not UTF-8".into(),
        other => format!("not a valid OBJ file ({other})"),
    }
}

/// A reader that counts the lines handed out, so a parser's fault has its line.
struct Counting<'a, R> {
    inner: R,
    newlines: &'a Cell<usize>,
}

impl<R: BufRead> Read for Counting<'_, R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.newlines
            .set(self.newlines.get() + buf[..n].iter().filter(|&&b| b == b'\n').count());
        Ok(n)
    }
}

impl<R: BufRead> BufRead for Counting<'_, R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }

    fn consume(&mut self, amt: usize) {
        if let Ok(buf) = self.inner.fill_buf() {
            let k = buf[..amt.min(buf.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count();
            self.newlines.set(self.newlines.get() + k);
        }
        self.inner.consume(amt);
    }
}
