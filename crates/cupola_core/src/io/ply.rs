//! Reading PLY meshes, ASCII and binary, as scanners, MeshLab and CloudCompare write them:
//! positions in `float` or `double`, normals, vertex colours, texture coordinates per vertex
//! (`u v`, `s t`, `texture_u texture_v`) or per face corner (MeshLab's `texcoord` list, with its
//! `comment TextureFile`), polygons fanned into triangles. Elements other than `vertex` and
//! `face` (edges, materials, range grids) are read past.
//!
//! The header is parsed by [ply-rs](https://docs.rs/ply-rs-bw); the payload is read here.
//! ply-rs's payload reader reserves room for as many elements, and as long a list, as the
//! file says before reading them, so a file that lies about a count stops the process for
//! want of memory instead of failing; here every count is checked against the bytes the file
//! has left before anything is reserved, and a fault names the element, its number and the
//! line (ASCII) or byte (binary) it is at. Binary vertices that hold no list (as scanners
//! write their clouds) are fixed-size records, decoded on all cores; any fault among them is
//! found again one by one, for its place.

use super::imported::{Imported, ImportedMaterial, ImportedMesh, check_triangles, texture_fault};
use glam::{DVec3, Vec2, Vec3};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, ElementDef, Encoding, PropertyType, ScalarType};
use std::collections::HashMap;
use std::path::Path;

/// Reads a PLY file. Fails with the place of the first fault; what a user can live with comes
/// back in [`Imported::warnings`].
pub fn read(path: &Path) -> Result<Imported, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))?;
    from_bytes(&bytes, path)
}

/// Whether a PLY file has faces (a mesh) or none (a point cloud), from its header alone.
pub fn has_faces(path: &Path) -> Result<bool, String> {
    use std::io::Read as _;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(1 << 16).read_to_end(&mut head))
        .map_err(|e| format!("cannot read the file: {e}"))?;
    let Some(end) = head.windows(10).position(|w| w == b"end_header") else {
        // Left to the reader, whose message says what is wrong.
        return Ok(true);
    };
    let mut header = head[..end + 10].to_vec();
    header.push(b'\n');
    let mut text: &[u8] = &header;
    Ok(Parser::<DefaultElement>::new()
        .read_header(&mut text)
        .map(|h| h.elements.get("face").is_some_and(|f| f.count > 0))
        .unwrap_or(true))
}

/// [`read`] of a file's bytes; `path` names the mesh and locates its texture.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Imported, String> {
    let mut model = points_and_faces(bytes, path)?;
    check_triangles(&mut model)?;
    Ok(model)
}

/// A PLY file's vertices and faces, whether it has faces or not (a point cloud).
pub(crate) fn points_and_faces(bytes: &[u8], path: &Path) -> Result<Imported, String> {
    if !bytes.starts_with(b"ply") {
        return Err("not a PLY file: it does not begin with `ply`".into());
    }
    let mut rest: &[u8] = bytes;
    let header = Parser::<DefaultElement>::new()
        .read_header(&mut rest)
        .map_err(|e| format!("the header: {}", first_line_of(&e.to_string())))?;
    let start = bytes.len() - rest.len();
    repeated_property(&bytes[..start])?;
    let header_lines = bytes[..start].iter().filter(|&&b| b == b'\n').count();
    let mut payload = Payload {
        bytes,
        at: start,
        line: header_lines + 1,
        encoding: header.encoding,
    };
    let mut model = Imported {
        format: match header.encoding {
            Encoding::Ascii => "PLY ASCII",
            Encoding::BinaryLittleEndian => "PLY binary little-endian",
            Encoding::BinaryBigEndian => "PLY binary big-endian",
        }
        .into(),
        ..Default::default()
    };
    let name = path
        .file_stem()
        .map_or_else(|| "mesh".to_owned(), |s| s.to_string_lossy().into_owned());
    let mut mesh = ImportedMesh {
        name,
        ..Default::default()
    };
    let mut wedge_uv: Vec<Vec2> = Vec::new();
    let mut wedge_corners: Vec<u32> = Vec::new();
    let mut saw_vertices = false;
    for (_, element) in &header.elements {
        payload.fits(element)?;
        match element.name.as_str() {
            "vertex" => {
                saw_vertices = true;
                if !read_vertex_records(&mut payload, element, &mut mesh) {
                    read_vertices(&mut payload, element, &mut mesh)?;
                }
            }
            "face" => read_faces(
                &mut payload,
                element,
                mesh.positions.len(),
                &mut mesh.indices,
                &mut wedge_uv,
                &mut wedge_corners,
            )?,
            _ => {
                for k in 0..element.count {
                    for p in element.properties.values() {
                        payload.skip(&p.data_type).map_err(|e| {
                            format!("{} {k} of {}: {e}", element.name, element.count)
                        })?;
                    }
                }
            }
        }
    }
    if !saw_vertices {
        return Err("the header declares no `vertex` element".into());
    }
    if mesh.uv.is_empty() && !wedge_uv.is_empty() {
        corners_to_vertices(&mut mesh, &wedge_uv, &wedge_corners);
    }
    if !mesh.normals.iter().all(|n| n.is_finite()) {
        mesh.normals.clear();
        model
            .warnings
            .push("some normals are not finite numbers: normals are computed instead".into());
    }
    let base = path.parent().unwrap_or(Path::new("."));
    let texture = header.comments.iter().find_map(|c| {
        let c = c.trim();
        c.strip_prefix("TextureFile").map(|f| f.trim().to_owned())
    });
    if let Some(t) = texture.filter(|_| !mesh.uv.is_empty()) {
        let file = base.join(t.replace('\\', "/"));
        model.uses.push(file.clone());
        match texture_fault(&file, &t) {
            Some(fault) => model
                .warnings
                .push(format!("{fault}: the surface shows its base colour")),
            None => {
                model.materials.push(ImportedMaterial {
                    name: t.clone(),
                    base_color: [1.0; 4],
                    texture: Some(file),
                });
                mesh.material = Some(0);
            }
        }
    }
    model.meshes.push(mesh);
    Ok(model)
}

/// Fails where an element names a property twice: ply-rs keeps one of the two, so every
/// value after it would be read as the next property's.
fn repeated_property(header: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(header);
    let mut element = "";
    let mut names: Vec<&str> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["element", name, ..] => {
                element = name;
                names.clear();
            }
            ["property", .., name] => {
                if names.contains(name) {
                    return Err(format!(
                        "the header, line {}: the `{element}` element names its property                          `{name}` twice",
                        k + 1
                    ));
                }
                names.push(name);
            }
            _ => {}
        }
    }
    Ok(())
}

/// A place in the payload ([`Payload::mark`]).
#[derive(Clone, Copy)]
struct Mark {
    at: usize,
    line: usize,
}

/// Where the payload reader is.
struct Payload<'a> {
    bytes: &'a [u8],
    at: usize,
    /// The line `at` is on (ASCII).
    line: usize,
    encoding: Encoding,
}

impl<'a> Payload<'a> {
    /// Fails when `element.count` of the element cannot fit in what the file has left: each
    /// takes at least its scalars' bytes (binary) or a character and a separator per
    /// property (ASCII).
    fn fits(&self, element: &ElementDef) -> Result<(), String> {
        let least: usize = element
            .properties
            .values()
            .map(|p| match (&self.encoding, &p.data_type) {
                (Encoding::Ascii, _) => 2,
                (_, PropertyType::Scalar(s)) => size(s),
                (_, PropertyType::List(i, _)) => size(i),
            })
            .sum::<usize>()
            .max(1);
        let left = self.bytes.len() - self.at;
        if element.count > left / least {
            return Err(format!(
                "the header declares {} `{}` elements, but the {left} bytes after it hold at \
                 most {}",
                element.count,
                element.name,
                left / least
            ));
        }
        Ok(())
    }

    fn place(&self) -> String {
        self.place_of(self.mark())
    }

    /// Where the reader stands, kept cheaply: a place is written out only for an error
    /// (writing it for every number took a quarter of a large file's reading).
    fn mark(&self) -> Mark {
        Mark {
            at: self.at,
            line: self.line,
        }
    }

    fn place_of(&self, mark: Mark) -> String {
        match self.encoding {
            Encoding::Ascii => format!("line {}", mark.line),
            _ => format!("byte {}", mark.at),
        }
    }

    /// The next number, as `f64` whatever its type.
    fn scalar(&mut self, ty: &ScalarType) -> Result<f64, String> {
        match self.encoding {
            Encoding::Ascii => {
                let word = self.word()?;
                word.parse::<f64>()
                    .ok()
                    .filter(|v| is_float(ty) || v.fract() == 0.0)
                    .ok_or_else(|| format!("{}: `{word}` is not a {}", self.place(), type_name(ty)))
            }
            _ => {
                let n = size(ty);
                let Some(raw) = self.bytes.get(self.at..self.at + n) else {
                    return Err(format!(
                        "byte {}: the file ends inside the data",
                        self.bytes.len()
                    ));
                };
                self.at += n;
                Ok(decode(
                    raw,
                    ty,
                    matches!(self.encoding, Encoding::BinaryBigEndian),
                ))
            }
        }
    }

    /// The next ASCII word, counting lines as it passes them.
    fn word(&mut self) -> Result<&'a str, String> {
        while let Some(&c) = self.bytes.get(self.at) {
            if c == b'\n' {
                self.line += 1;
            } else if !c.is_ascii_whitespace() {
                break;
            }
            self.at += 1;
        }
        let start = self.at;
        while self
            .bytes
            .get(self.at)
            .is_some_and(|c| !c.is_ascii_whitespace())
        {
            self.at += 1;
        }
        if start == self.at {
            return Err(format!("line {}: the file ends inside the data", self.line));
        }
        let bytes: &'a [u8] = self.bytes;
        std::str::from_utf8(&bytes[start..self.at])
            .map_err(|_| format!("line {}: the data is not text", self.line))
    }

    /// A list's length, checked against what the file has left.
    fn list_len(&mut self, index: &ScalarType, item: &ScalarType) -> Result<usize, String> {
        let mark = self.mark();
        let len = self.scalar(index)?;
        let least = match self.encoding {
            Encoding::Ascii => 2,
            _ => size(item),
        };
        let left = self.bytes.len() - self.at;
        if len < 0.0 || len as usize > left / least {
            return Err(format!(
                "{}: a list of {len} entries, more than the file has left",
                self.place_of(mark)
            ));
        }
        Ok(len as usize)
    }

    fn skip(&mut self, ty: &PropertyType) -> Result<(), String> {
        match ty {
            PropertyType::Scalar(s) => self.scalar(s).map(drop),
            PropertyType::List(i, s) => {
                let n = self.list_len(i, s)?;
                (0..n).try_for_each(|_| self.scalar(s).map(drop))
            }
        }
    }
}

/// A binary scalar of type `ty` from its `size(ty)` bytes, as `f64`.
fn decode(raw: &[u8], ty: &ScalarType, big: bool) -> f64 {
    let n = size(ty);
    let mut b = [0u8; 8];
    b[..n].copy_from_slice(&raw[..n]);
    if big {
        b[..n].reverse();
    }
    match ty {
        ScalarType::Char => b[0] as i8 as f64,
        ScalarType::UChar => b[0] as f64,
        ScalarType::Short => i16::from_le_bytes([b[0], b[1]]) as f64,
        ScalarType::UShort => u16::from_le_bytes([b[0], b[1]]) as f64,
        ScalarType::Int => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        ScalarType::UInt => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        ScalarType::Float => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
        ScalarType::Double => f64::from_le_bytes(b),
    }
}

/// A binary `vertex` element of scalars only (as scanners write their clouds): every record
/// the same size and each property at its own offset in it, so the records are decoded on
/// all cores, with no reader's state between them.
struct Records {
    stride: usize,
    /// Each property's role, type and offset in its record, in the header's order.
    fields: Vec<(Role, ScalarType, usize)>,
    big: bool,
}

impl Records {
    /// The layout of `element`'s records, if they are binary and hold no list.
    fn of(element: &ElementDef, encoding: Encoding) -> Option<Records> {
        if matches!(encoding, Encoding::Ascii) {
            return None;
        }
        let mut fields = Vec::new();
        let mut stride = 0;
        for p in element.properties.values() {
            let PropertyType::Scalar(ty) = &p.data_type else {
                return None;
            };
            fields.push((role(&p.name), ty.clone(), stride));
            stride += size(ty);
        }
        Some(Records {
            stride,
            fields,
            big: matches!(encoding, Encoding::BinaryBigEndian),
        })
    }

    /// Every record's value of each field whose role `pick` maps to a slot, in `D` slots
    /// starting from `init` (a later property of the same role wins, as one by one).
    fn values<const D: usize, T: Copy + Send + Sync, U: Send>(
        &self,
        records: &[u8],
        init: [T; D],
        pick: impl Fn(Role) -> Option<usize> + Sync,
        convert: impl Fn(f64, &ScalarType) -> T + Sync,
        make: impl Fn([T; D]) -> U + Sync,
    ) -> Vec<U> {
        use rayon::prelude::*;
        let fields: Vec<(usize, &ScalarType, usize)> = self
            .fields
            .iter()
            .filter_map(|(r, ty, at)| pick(*r).map(|slot| (slot, ty, *at)))
            .collect();
        records
            .par_chunks_exact(self.stride.max(1))
            .with_min_len(4096)
            .map(|record| {
                let mut v = init;
                for &(slot, ty, at) in &fields {
                    v[slot] = convert(decode(&record[at..], ty, self.big), ty);
                }
                make(v)
            })
            .collect()
    }
}

/// [`read_vertices`] on all cores, for a binary element of scalars only ([`Records`]).
/// Returns `false`, having read nothing, where the element is not such or a position is not a
/// finite number: [`read_vertices`] then reads it one by one and says where.
fn read_vertex_records(
    payload: &mut Payload,
    element: &ElementDef,
    mesh: &mut ImportedMesh,
) -> bool {
    use rayon::prelude::*;
    let Some(layout) = Records::of(element, payload.encoding) else {
        return false;
    };
    let roles: Vec<Role> = layout.fields.iter().map(|f| f.0).collect();
    let has = |f: fn(&Role) -> bool| roles.iter().any(f);
    if (0..3).any(|a| !roles.contains(&Role::Position(a))) || layout.stride == 0 {
        return false;
    }
    let Some(records) = element
        .count
        .checked_mul(layout.stride)
        .and_then(|len| payload.bytes.get(payload.at..payload.at + len))
    else {
        return false;
    };
    let positions = layout.values(
        records,
        [0.0f64; 3],
        |r| match r {
            Role::Position(a) => Some(a),
            _ => None,
        },
        |v, _| v,
        DVec3::from_array,
    );
    if positions.par_iter().any(|p| !p.is_finite()) {
        return false;
    }
    put(&mut mesh.positions, positions);
    if has(|r| matches!(r, Role::Normal(_))) {
        let pick = |r| match r {
            Role::Normal(a) => Some(a),
            _ => None,
        };
        let normals = layout.values(records, [0.0; 3], pick, |v, _| v as f32, Vec3::from_array);
        put(&mut mesh.normals, normals);
    }
    if has(|r| matches!(r, Role::Color(_))) {
        let pick = |r| match r {
            Role::Color(a) => Some(a),
            _ => None,
        };
        let colours = layout.values(records, [255u8; 4], pick, color_channel, |c| c);
        put(&mut mesh.colors, colours);
    }
    if has(|r| matches!(r, Role::Uv(_))) {
        let pick = |r| match r {
            Role::Uv(a) => Some(a),
            _ => None,
        };
        // PLY's v runs up the image, glTF's down.
        let flip = |[u, v]: [f32; 2]| Vec2::new(u, 1.0 - v);
        let uv = layout.values(records, [0.0; 2], pick, |v, _| v as f32, flip);
        put(&mut mesh.uv, uv);
    }
    payload.at += records.len();
    true
}

/// `values` after what `into` holds, moved where it holds nothing (a file's one vertex element).
fn put<T>(into: &mut Vec<T>, values: Vec<T>) {
    if into.is_empty() {
        *into = values;
    } else {
        into.extend(values);
    }
}

/// What a vertex property is to Cupola.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    Position(usize),
    Normal(usize),
    Color(usize),
    Uv(usize),
    Other,
}

fn role(name: &str) -> Role {
    match name {
        "x" => Role::Position(0),
        "y" => Role::Position(1),
        "z" => Role::Position(2),
        "nx" => Role::Normal(0),
        "ny" => Role::Normal(1),
        "nz" => Role::Normal(2),
        "red" | "r" | "diffuse_red" => Role::Color(0),
        "green" | "g" | "diffuse_green" => Role::Color(1),
        "blue" | "b" | "diffuse_blue" => Role::Color(2),
        "alpha" | "a" => Role::Color(3),
        "u" | "s" | "texture_u" | "texture_s" => Role::Uv(0),
        "v" | "t" | "texture_v" | "texture_t" => Role::Uv(1),
        _ => Role::Other,
    }
}

fn read_vertices(
    payload: &mut Payload,
    element: &ElementDef,
    mesh: &mut ImportedMesh,
) -> Result<(), String> {
    let props: Vec<(Role, &PropertyType)> = element
        .properties
        .values()
        .map(|p| (role(&p.name), &p.data_type))
        .collect();
    let has = |f: fn(Role) -> bool| props.iter().any(|(r, _)| f(*r));
    for axis in 0..3 {
        if !props.iter().any(|(r, _)| *r == Role::Position(axis)) {
            return Err(format!(
                "the `vertex` element has no `{}` property",
                ["x", "y", "z"][axis]
            ));
        }
    }
    let (normals, colors, uvs) = (
        has(|r| matches!(r, Role::Normal(_))),
        has(|r| matches!(r, Role::Color(_))),
        has(|r| matches!(r, Role::Uv(_))),
    );
    let n = element.count;
    mesh.positions.reserve(n);
    for k in 0..n {
        let (mut p, mut nrm, mut c, mut uv) = ([0.0f64; 3], [0.0f32; 3], [255u8; 4], [0.0f32; 2]);
        for (r, ty) in &props {
            let at = |e: String| format!("vertex {k} of {n}: {e}");
            match (r, ty) {
                (_, PropertyType::List(i, s)) => {
                    let len = payload.list_len(i, s).map_err(at)?;
                    for _ in 0..len {
                        payload.scalar(s).map_err(at)?;
                    }
                }
                (Role::Position(a), PropertyType::Scalar(s)) => {
                    let mark = payload.mark();
                    p[*a] = payload.scalar(s).map_err(at)?;
                    if !p[*a].is_finite() {
                        return Err(at(format!(
                            "{}: the position is not a finite number",
                            payload.place_of(mark)
                        )));
                    }
                }
                (Role::Normal(a), PropertyType::Scalar(s)) => {
                    nrm[*a] = payload.scalar(s).map_err(at)? as f32
                }
                (Role::Color(a), PropertyType::Scalar(s)) => {
                    let v = payload.scalar(s).map_err(at)?;
                    c[*a] = color_channel(v, s);
                }
                (Role::Uv(a), PropertyType::Scalar(s)) => {
                    uv[*a] = payload.scalar(s).map_err(at)? as f32
                }
                (Role::Other, PropertyType::Scalar(s)) => {
                    payload.scalar(s).map_err(at)?;
                }
            }
        }
        mesh.positions.push(DVec3::from_array(p));
        if normals {
            mesh.normals.push(Vec3::from_array(nrm));
        }
        if colors {
            mesh.colors.push(c);
        }
        if uvs {
            // PLY's v runs up the image, glTF's down.
            mesh.uv.push(Vec2::new(uv[0], 1.0 - uv[1]));
        }
    }
    Ok(())
}

fn read_faces(
    payload: &mut Payload,
    element: &ElementDef,
    vertices: usize,
    indices: &mut Vec<u32>,
    wedge_uv: &mut Vec<Vec2>,
    wedge_corners: &mut Vec<u32>,
) -> Result<(), String> {
    let n = element.count;
    let mut has_indices = false;
    let mut polygon: Vec<u32> = Vec::new();
    let mut corner_uv: Vec<Vec2> = Vec::new();
    indices.reserve(3 * n);
    for k in 0..n {
        polygon.clear();
        corner_uv.clear();
        let at = |e: String| format!("face {k} of {n}: {e}");
        for p in element.properties.values() {
            match (p.name.as_str(), &p.data_type) {
                ("vertex_indices" | "vertex_index", PropertyType::List(i, s)) => {
                    has_indices = true;
                    let mark = payload.mark();
                    let len = payload.list_len(i, s).map_err(at)?;
                    for _ in 0..len {
                        let v = payload.scalar(s).map_err(at)?;
                        if v < 0.0 || v as usize >= vertices {
                            return Err(at(format!(
                                "{}: vertex {v} of a file with {vertices} vertices",
                                payload.place_of(mark)
                            )));
                        }
                        polygon.push(v as u32);
                    }
                }
                ("texcoord", PropertyType::List(i, s)) => {
                    let len = payload.list_len(i, s).map_err(at)?;
                    let mut uv = [0.0f32; 2];
                    for j in 0..len {
                        uv[j % 2] = payload.scalar(s).map_err(at)? as f32;
                        if j % 2 == 1 {
                            corner_uv.push(Vec2::new(uv[0], 1.0 - uv[1]));
                        }
                    }
                }
                (_, ty) => payload.skip(ty).map_err(at)?,
            }
        }
        let wedges = corner_uv.len() == polygon.len();
        for j in 1..polygon.len().saturating_sub(1) {
            for c in [0, j, j + 1] {
                indices.push(polygon[c]);
                if wedges {
                    wedge_uv.push(corner_uv[c]);
                    wedge_corners.push(polygon[c]);
                }
            }
        }
    }
    if n > 0 && !has_indices {
        return Err("the `face` element has no `vertex_indices` list".into());
    }
    Ok(())
}

/// Gives every distinct (vertex, texture coordinate) pair of the face corners its own vertex,
/// so per-corner texture coordinates become per-vertex ones.
fn corners_to_vertices(mesh: &mut ImportedMesh, uv: &[Vec2], corners: &[u32]) {
    if corners.len() != mesh.indices.len() {
        return;
    }
    let mut seen: HashMap<(u32, [u32; 2]), u32> = HashMap::new();
    let mut out = ImportedMesh {
        name: std::mem::take(&mut mesh.name),
        material: mesh.material,
        ..Default::default()
    };
    for (&v, t) in corners.iter().zip(uv) {
        let key = (v, [t.x.to_bits(), t.y.to_bits()]);
        let next = out.positions.len() as u32;
        let i = *seen.entry(key).or_insert_with(|| {
            let s = v as usize;
            out.positions.push(mesh.positions[s]);
            if let Some(n) = mesh.normals.get(s) {
                out.normals.push(*n);
            }
            if let Some(c) = mesh.colors.get(s) {
                out.colors.push(*c);
            }
            out.uv.push(*t);
            next
        });
        out.indices.push(i);
    }
    *mesh = out;
}

fn color_channel(v: f64, ty: &ScalarType) -> u8 {
    let unit = match ty {
        // Already a byte: the same as the division and rounding below, without them.
        ScalarType::UChar => return v as u8,
        ScalarType::Float | ScalarType::Double => v,
        ScalarType::UShort | ScalarType::Short => v / 65535.0,
        _ => v / 255.0,
    };
    (unit.clamp(0.0, 1.0) * 255.0).round() as u8
}

fn size(ty: &ScalarType) -> usize {
    match ty {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

fn is_float(ty: &ScalarType) -> bool {
    matches!(ty, ScalarType::Float | ScalarType::Double)
}

fn type_name(ty: &ScalarType) -> &'static str {
    match ty {
        ScalarType::Char => "char",
        ScalarType::UChar => "uchar",
        ScalarType::Short => "short",
        ScalarType::UShort => "ushort",
        ScalarType::Int => "int",
        ScalarType::UInt => "uint",
        ScalarType::Float => "float",
        ScalarType::Double => "double",
    }
}

/// ply-rs's messages spread over lines with the offending text; the first says what.
fn first_line_of(message: &str) -> String {
    message.lines().next().unwrap_or(message).trim().to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::rng::Rng;

    /// A random binary PLY of `n` vertices: positions of any type, and some of normals,
    /// colours (bytes, shorts or floats), texture coordinates and other properties, in any
    /// order; a position now and then not a number.
    fn random_ply(rng: &mut Rng, n: usize) -> Vec<u8> {
        let types = [
            "char", "uchar", "short", "ushort", "int", "uint", "float", "double",
        ];
        let pick =
            |rng: &mut Rng, of: &[&'static str]| of[(rng.next_u64() % of.len() as u64) as usize];
        let mut props: Vec<(&str, &str)> = Vec::new();
        for axis in ["x", "y", "z"] {
            props.push((
                axis,
                pick(rng, &["float", "double", "int", "short", "uchar"]),
            ));
        }
        if rng.unit() < 0.5 {
            props.extend([("nx", "float"), ("ny", "float"), ("nz", "float")]);
        }
        if rng.unit() < 0.7 {
            let ty = pick(rng, &["uchar", "ushort", "float"]);
            props.extend([("red", ty), ("green", ty), ("blue", ty)]);
            if rng.unit() < 0.5 {
                props.push(("alpha", ty));
            }
        }
        if rng.unit() < 0.4 {
            props.extend([("u", "float"), ("v", "float")]);
        }
        for k in 0..(rng.next_u64() % 3) {
            props.push((
                ["confidence", "intensity", "scalar_x"][k as usize],
                pick(rng, &types),
            ));
        }
        if rng.unit() < 0.2 {
            // Two of the same role: the later wins, either way.
            props.push((pick(rng, &["r", "s", "diffuse_red"]), "uchar"));
        }
        for i in (1..props.len()).rev() {
            props.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
        }
        let big = rng.unit() < 0.3;
        let mut out = format!(
            "ply\nformat binary_{}_endian 1.0\nelement vertex {n}\n",
            if big { "big" } else { "little" }
        );
        for (name, ty) in &props {
            out += &format!("property {ty} {name}\n");
        }
        out += "end_header\n";
        let mut bytes = out.into_bytes();
        let faulty = rng.unit() < 0.2;
        for _ in 0..n {
            for (name, ty) in &props {
                let v = rng.unit() * 2.0 - 1.0;
                let mut raw: Vec<u8> = match *ty {
                    "char" => vec![(v * 127.0) as i8 as u8],
                    "uchar" => vec![(rng.unit() * 255.0) as u8],
                    "short" => ((v * 30000.0) as i16).to_le_bytes().to_vec(),
                    "ushort" => ((rng.unit() * 65535.0) as u16).to_le_bytes().to_vec(),
                    "int" => ((v * 2e9) as i32).to_le_bytes().to_vec(),
                    "uint" => ((rng.unit() * 4e9) as u32).to_le_bytes().to_vec(),
                    "float" if faulty && name.len() == 1 && rng.unit() < 0.05 => {
                        f32::NAN.to_le_bytes().to_vec()
                    }
                    "float" => ((v * 1e3) as f32).to_le_bytes().to_vec(),
                    _ if faulty && name.len() == 1 && rng.unit() < 0.05 => {
                        f64::INFINITY.to_le_bytes().to_vec()
                    }
                    _ => (v * 5e5 + 3.9e6).to_le_bytes().to_vec(),
                };
                if big {
                    raw.reverse();
                }
                bytes.extend(raw);
            }
        }
        bytes
    }

    #[test]
    fn an_element_that_names_a_property_twice_is_refused_with_its_line() {
        let ply = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\n\
                    property float y\nproperty float z\nproperty double x\nend_header\n\
                    aaaabbbbccccdddddddd";
        let e = points_and_faces(ply, Path::new("twice.ply")).unwrap_err();
        assert!(
            e.contains("line 7") && e.contains("`vertex`") && e.contains("`x` twice"),
            "{e}"
        );
        // The same name in two elements is two properties.
        let ply = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n\
                    property float y\nproperty float z\nelement marker 1\nproperty float x\n\
                    end_header\n0 0 0\n1\n";
        let m = points_and_faces(ply, Path::new("two.ply")).unwrap();
        assert_eq!(m.meshes[0].positions.len(), 1);
    }

    #[test]
    fn records_read_on_all_cores_are_what_reading_them_one_by_one_gives() {
        let mut rng = Rng::new(11);
        let (mut fast, mut declined) = (0, 0);
        for case in 0..300 {
            let n = [0, 1, 7, 100, 5000][case % 5];
            let bytes = random_ply(&mut rng, n);
            let mut rest: &[u8] = &bytes;
            let header = Parser::<DefaultElement>::new()
                .read_header(&mut rest)
                .unwrap();
            let element = &header.elements["vertex"];
            let start = bytes.len() - rest.len();
            let payload = || Payload {
                bytes: &bytes,
                at: start,
                line: 1,
                encoding: header.encoding,
            };
            let (mut one, mut all) = (payload(), payload());
            let (mut by_one, mut by_all) = (ImportedMesh::default(), ImportedMesh::default());
            let one_by_one = read_vertices(&mut one, element, &mut by_one);
            if read_vertex_records(&mut all, element, &mut by_all) {
                fast += 1;
                assert_eq!(one_by_one, Ok(()), "case {case}");
                // Compared as printed, so a texture coordinate not a number equals itself.
                assert_eq!(format!("{by_all:?}"), format!("{by_one:?}"), "case {case}");
                assert_eq!(all.at, one.at, "case {case}");
                assert_eq!(all.at, bytes.len(), "case {case}");
            } else {
                // Declined only where a position is not a number, having read nothing.
                declined += 1;
                assert!(
                    one_by_one
                        .as_ref()
                        .is_err_and(|e| e.contains("not a finite number")),
                    "case {case}: {one_by_one:?}"
                );
                assert_eq!((all.at, by_all), (start, ImportedMesh::default()));
            }
        }
        assert!(
            fast > 200 && declined > 10,
            "{fast} read on all cores, {declined} declined"
        );
    }
}
