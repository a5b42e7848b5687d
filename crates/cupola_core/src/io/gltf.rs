//! Reading and writing glTF 2.0 binary files (`.glb`) for the geometry core.
//!
//! The app loads models through Bevy's asset server; the core reads them here to validate
//! scenes (node names), to measure against ground truth and to build acceleration structures
//! in tests and on the command line. [`write_glb`] is how `cupola generate` ships the demo
//! monuments: one mesh per named node, PBR materials, external or embedded PNG textures,
//! `TEXCOORD_0` for materials and `TEXCOORD_1` for lightmaps. The output is byte-for-byte
//! deterministic (JSON keys are sorted, buffers laid out in node order).

use crate::geometry::mesh::Mesh;
use glam::{Mat4, Vec2, Vec3};
use serde_json::{Value, json};
use std::path::Path;

/// A named node with one mesh and one material.
#[derive(Clone, Debug)]
pub struct Node {
    pub name: String,
    pub mesh: Mesh,
    /// Index into [`Document::materials`].
    pub material: usize,
    /// sRGB vertex colours with alpha, one per position, or none: written as `COLOR_0`
    /// (linear, 16 bits a channel, as glTF wants it), which a renderer multiplies into the
    /// material's colour.
    pub colors: Vec<[u8; 4]>,
}

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    /// Index into [`Document::images`].
    pub base_color_texture: Option<usize>,
    pub normal_texture: Option<usize>,
    pub double_sided: bool,
    /// Light the surface gives off, cd/m² (linear RGB): written as `emissiveFactor` and,
    /// above 1, `KHR_materials_emissive_strength`, as Bevy and Blender read them.
    pub emissive: [f32; 3],
}

impl Material {
    /// A rough, non-metallic material of colour `base_color`, painted with image
    /// `base_color_texture` where given.
    pub fn matte(
        name: &str,
        base_color: [f32; 4],
        base_color_texture: Option<usize>,
        double_sided: bool,
    ) -> Material {
        Material {
            name: name.to_owned(),
            base_color,
            metallic: 0.0,
            roughness: 0.9,
            base_color_texture,
            normal_texture: None,
            double_sided,
            emissive: [0.0; 3],
        }
    }
}

#[derive(Clone, Debug)]
pub enum Image {
    /// A PNG file beside the `.glb`, by relative URI.
    Uri(String),
    /// PNG bytes stored in the binary chunk.
    Embedded(Vec<u8>),
    /// JPEG bytes stored in the binary chunk.
    EmbeddedJpeg(Vec<u8>),
}

#[derive(Clone, Debug, Default)]
pub struct Document {
    /// Name of the scene's root node, parent of every node.
    pub root_name: String,
    pub nodes: Vec<Node>,
    pub materials: Vec<Material>,
    pub images: Vec<Image>,
}

/// Serialises a document as a `.glb`.
pub fn write_glb(doc: &Document) -> Vec<u8> {
    let mut buffer = Buffer::default();
    let meshes: Vec<Value> = doc.nodes.iter().map(|n| buffer.mesh(n)).collect();
    let images: Vec<Value> = doc
        .images
        .iter()
        .map(|img| match img {
            Image::Uri(uri) => json!({ "uri": uri }),
            Image::Embedded(png) => {
                json!({ "bufferView": buffer.view(png, None), "mimeType": "image/png" })
            }
            Image::EmbeddedJpeg(jpeg) => {
                json!({ "bufferView": buffer.view(jpeg, None), "mimeType": "image/jpeg" })
            }
        })
        .collect();
    let textures: Vec<Value> = (0..doc.images.len())
        .map(|i| json!({ "sampler": 0, "source": i }))
        .collect();
    let materials: Vec<Value> = doc.materials.iter().map(material).collect();
    let mut nodes: Vec<Value> = doc
        .nodes
        .iter()
        .enumerate()
        .map(|(i, n)| json!({ "name": n.name, "mesh": i }))
        .collect();
    nodes.push(
        json!({ "name": doc.root_name, "children": (0..doc.nodes.len()).collect::<Vec<_>>() }),
    );
    buffer.align();
    let mut root = json!({
        "asset": { "version": "2.0", "generator": "cupola" },
        "scene": 0,
        "scenes": [{ "name": doc.root_name, "nodes": [doc.nodes.len()] }],
        "nodes": nodes,
        "meshes": meshes,
        "accessors": buffer.accessors,
        "bufferViews": buffer.views,
        "buffers": [{ "byteLength": buffer.bin.len() }],
        "materials": materials,
    });
    if doc
        .materials
        .iter()
        .any(|m| m.emissive.iter().any(|&c| c > 1.0))
    {
        root["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
    }
    if !images.is_empty() {
        root["images"] = json!(images);
        root["textures"] = json!(textures);
        // Repeat wrapping (the default) with trilinear filtering.
        root["samplers"] =
            json!([{ "magFilter": 9729, "minFilter": 9987, "wrapS": 10497, "wrapT": 10497 }]);
    }
    container(&root, &buffer.bin)
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;
const FLOAT: u32 = 5126;
const UNSIGNED_INT: u32 = 5125;
const UNSIGNED_SHORT: u32 = 5123;

/// The binary chunk being laid out, with its buffer views and accessors.
#[derive(Default)]
struct Buffer {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Buffer {
    /// Pads the chunk to four bytes, as glTF requires of every view's start and of its end.
    fn align(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// A buffer view of `bytes`; its index.
    fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        self.align();
        let mut v = json!({ "buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len() });
        if let Some(t) = target {
            v["target"] = json!(t);
        }
        self.bin.extend_from_slice(bytes);
        self.views.push(v);
        self.views.len() - 1
    }

    /// An accessor over a new view of `bytes`, with `fields` added; its index.
    fn accessor(&mut self, bytes: &[u8], target: u32, mut fields: Value) -> usize {
        fields["bufferView"] = json!(self.view(bytes, Some(target)));
        self.accessors.push(fields);
        self.accessors.len() - 1
    }

    /// A float attribute (`VEC2`, `VEC3`) of `count` elements; its accessor's index.
    fn attribute(&mut self, floats: impl Iterator<Item = f32>, ty: &str, count: usize) -> usize {
        let bytes: Vec<u8> = floats.flat_map(f32::to_le_bytes).collect();
        self.accessor(
            &bytes,
            ARRAY_BUFFER,
            json!({ "componentType": FLOAT, "count": count, "type": ty }),
        )
    }

    /// The mesh of a node: its attributes and indices in the chunk, one primitive.
    fn mesh(&mut self, node: &Node) -> Value {
        let m = &node.mesh;
        let mut attributes = serde_json::Map::new();
        let b = m.bounds();
        let positions = self.attribute(
            m.positions.iter().flat_map(|p| p.to_array()),
            "VEC3",
            m.positions.len(),
        );
        self.accessors[positions]["min"] = json!(b.min.to_array());
        self.accessors[positions]["max"] = json!(b.max.to_array());
        attributes.insert("POSITION".into(), json!(positions));
        if m.normals.len() == m.positions.len() {
            let normals = self.attribute(
                m.normals.iter().flat_map(|p| p.to_array()),
                "VEC3",
                m.normals.len(),
            );
            attributes.insert("NORMAL".into(), json!(normals));
        }
        for (name, uv) in [("TEXCOORD_0", &m.uv0), ("TEXCOORD_1", &m.uv1)] {
            if uv.len() == m.positions.len() {
                let uvs = self.attribute(uv.iter().flat_map(|p| p.to_array()), "VEC2", uv.len());
                attributes.insert(name.into(), json!(uvs));
            }
        }
        if node.colors.len() == m.positions.len() {
            let linear = |c: u8| {
                let v = super::imported::srgb_to_linear(c as f32 / 255.0);
                (v * 65535.0).round() as u16
            };
            let bytes: Vec<u8> = node
                .colors
                .iter()
                .flat_map(|c| [linear(c[0]), linear(c[1]), linear(c[2]), c[3] as u16 * 257])
                .flat_map(u16::to_le_bytes)
                .collect();
            let colors = self.accessor(
                &bytes,
                ARRAY_BUFFER,
                json!({ "componentType": UNSIGNED_SHORT, "normalized": true, "count": m.positions.len(), "type": "VEC4" }),
            );
            attributes.insert("COLOR_0".into(), json!(colors));
        }
        let idx_bytes: Vec<u8> = m.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let indices = self.accessor(
            &idx_bytes,
            ELEMENT_ARRAY_BUFFER,
            json!({ "componentType": UNSIGNED_INT, "count": m.indices.len(), "type": "SCALAR" }),
        );
        json!({
            "name": node.name,
            "primitives": [{ "attributes": attributes, "indices": indices, "material": node.material, "mode": 4 }],
        })
    }
}

/// A PBR metallic-roughness material, its textures read through UV0.
fn material(m: &Material) -> Value {
    let mut pbr = json!({ "baseColorFactor": m.base_color, "metallicFactor": m.metallic, "roughnessFactor": m.roughness });
    if let Some(t) = m.base_color_texture {
        pbr["baseColorTexture"] = json!({ "index": t, "texCoord": 0 });
    }
    let mut mat =
        json!({ "name": m.name, "pbrMetallicRoughness": pbr, "doubleSided": m.double_sided });
    if let Some(t) = m.normal_texture {
        mat["normalTexture"] = json!({ "index": t, "texCoord": 0 });
    }
    let strength = m.emissive.iter().fold(0.0f32, |a, &c| a.max(c));
    if strength > 0.0 {
        mat["emissiveFactor"] = json!(m.emissive.map(|c| c / strength.max(1.0)));
        if strength > 1.0 {
            mat["extensions"] =
                json!({ "KHR_materials_emissive_strength": { "emissiveStrength": strength } });
        }
    }
    mat
}

/// The `.glb` container: header, JSON chunk (padded with spaces), binary chunk.
pub(crate) fn container(root: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_bytes = serde_json::to_vec(root).expect("glTF JSON is always serialisable");
    while !json_bytes.len().is_multiple_of(4) {
        json_bytes.push(b' ');
    }
    let total = 12 + 8 + json_bytes.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_bytes);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(bin);
    out
}

/// Names of every node in a glTF file; fails with a message saying what is wrong with it.
pub fn node_names(path: &Path) -> Result<Vec<String>, String> {
    Ok(names_of(&open(path)?))
}

fn names_of(gltf: &gltf::Gltf) -> Vec<String> {
    gltf.nodes()
        .filter_map(|n| n.name().map(str::to_owned))
        .collect()
}

fn open(path: &Path) -> Result<gltf::Gltf, String> {
    if !path.exists() {
        return Err("the file does not exist".into());
    }
    gltf::Gltf::open(path).map_err(|e| format!("not a valid glTF 2.0 file: {e}"))
}

/// What [`check_model`] found in a model that can be shown.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelCheck {
    pub node_names: Vec<String>,
    /// Its meshes as [`read_meshes`] reads them.
    pub meshes: Vec<NamedMesh>,
    pub triangles: usize,
    /// Faults a user can live with, each in a sentence: degenerate triangles, textures that
    /// are not there.
    pub warnings: Vec<String>,
}

/// Reads a model through Cupola's own reader before anything else does (the app's asset
/// server included): accessor bounds, index ranges, finite positions, the buffers, at least
/// one triangle with an area. Fails with what is wrong and where; what a user can live with
/// comes back as warnings.
pub fn check_model(path: &Path) -> Result<ModelCheck, String> {
    // Parsed once for all three looks.
    let gltf = open(path)?;
    let node_names = names_of(&gltf);
    let meshes = node_meshes(&primitives_of(&gltf, path)?, |_, p| p.mesh.clone());
    let (mut triangles, mut degenerate) = (0, 0);
    for m in &meshes {
        for t in 0..m.mesh.triangle_count() {
            let [a, b, c] = m.mesh.triangle(t);
            triangles += 1;
            degenerate += ((b - a).cross(c - a).length_squared() <= 0.0) as usize;
        }
    }
    let mut warnings: Vec<String> = super::imported::degenerate_triangles(triangles, degenerate)?
        .into_iter()
        .collect();
    let base = path.parent().unwrap_or(Path::new("."));
    for image in gltf.images() {
        if let gltf::image::Source::Uri { uri, .. } = image.source()
            && !uri.starts_with("data:")
            && !base.join(uri).is_file()
        {
            warnings.push(format!(
                "texture `{uri}` is not there: the surfaces it paints show their base colour"
            ));
        }
    }
    Ok(ModelCheck {
        node_names,
        meshes,
        triangles,
        warnings,
    })
}

/// A mesh read from a file, in the file's scene frame, with the name of its node.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NamedMesh {
    pub name: String,
    pub mesh: Mesh,
}

/// Every triangle mesh of the file's default scene, with node transforms applied (a node's
/// primitives merged into one mesh), sorted by node name. Fails on broken files,
/// out-of-range indices and non-finite positions, naming the node.
pub fn read_meshes(path: &Path) -> Result<Vec<NamedMesh>, String> {
    Ok(node_meshes(&read_primitives(path)?, |_, p| p.mesh.clone()))
}

/// One triangle primitive of a node, as the file holds it: the unit a renderer draws
/// (Bevy spawns an entity for each, its mesh labelled `Mesh{mesh}/Primitive{primitive}`).
#[derive(Clone, Debug, PartialEq)]
pub struct Primitive {
    /// The node's name (empty when it has none).
    pub node: String,
    pub node_index: usize,
    /// The glTF mesh and the primitive's index in it.
    pub mesh_index: usize,
    pub primitive: usize,
    /// The primitive in its node's frame.
    pub mesh: Mesh,
    /// The node's transform to the file's scene frame.
    pub world: Mat4,
    /// Its material: an index into the file's materials ([`surface_materials`]); `None` for
    /// glTF's default material.
    pub material: Option<usize>,
}

/// Every triangle primitive of the file's default scene, node by node in the order of the
/// scene's hierarchy, with the same checks as [`read_meshes`].
pub fn read_primitives(path: &Path) -> Result<Vec<Primitive>, String> {
    primitives_of(&open(path)?, path)
}

/// [`read_primitives`] of a file already read into `bytes` (`path` locates the files beside
/// it), for a caller that needs the bytes too.
pub fn primitives_from_bytes(bytes: &[u8], path: &Path) -> Result<Vec<Primitive>, String> {
    let gltf =
        gltf::Gltf::from_slice(bytes).map_err(|e| format!("not a valid glTF 2.0 file: {e}"))?;
    primitives_of(&gltf, path)
}

/// One mesh per node in the scene frame, sorted by name: each primitive made by `part`
/// (from the primitive's index and itself, in its node's frame), then transformed and merged.
pub fn node_meshes(
    prims: &[Primitive],
    part: impl Fn(usize, &Primitive) -> Mesh,
) -> Vec<NamedMesh> {
    let mut out: Vec<NamedMesh> = Vec::new();
    let mut last = None;
    for (i, p) in prims.iter().enumerate() {
        if last != Some(p.node_index) {
            out.push(NamedMesh {
                name: p.node.clone(),
                mesh: Mesh::default(),
            });
            last = Some(p.node_index);
        }
        let m = part(i, p).transformed(&p.world);
        out.last_mut().expect("pushed above").mesh.append(&m);
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

impl Primitive {
    /// The name Bevy gives the node's entity: its own, or `GltfNode{index}`.
    pub fn entity_name(&self) -> String {
        if self.node.is_empty() {
            format!("GltfNode{}", self.node_index)
        } else {
            self.node.clone()
        }
    }
}

/// [`read_primitives`] of a parsed file; `path` locates its external buffers.
fn primitives_of(gltf: &gltf::Gltf, path: &Path) -> Result<Vec<Primitive>, String> {
    let base = path.parent();
    let buffers = gltf::import_buffers(&gltf.document, base, gltf.blob.clone())
        .map_err(|e| format!("cannot read the buffers: {e}"))?;
    let mut out = Vec::new();
    walk_nodes(gltf, |node, world| {
        let Some(mesh) = node.mesh() else {
            return Ok(());
        };
        let name = node.name().unwrap_or("").to_owned();
        for prim in mesh.primitives() {
            if prim.mode() != gltf::mesh::Mode::Triangles {
                continue;
            }
            // The spec's vertex formats, which renderers rely on (Bevy's loader panics on
            // positions of bytes, for one): POSITION and NORMAL three floats a vertex.
            for (semantic, what) in [
                (gltf::Semantic::Positions, "POSITION"),
                (gltf::Semantic::Normals, "NORMAL"),
            ] {
                let accessor = prim.get(&semantic);
                let required = semantic == gltf::Semantic::Positions;
                match accessor {
                    None if required => {
                        return Err(format!("node `{name}`: a primitive has no {what}"));
                    }
                    Some(a)
                        if a.data_type() != gltf::accessor::DataType::F32
                            || a.dimensions() != gltf::accessor::Dimensions::Vec3 =>
                    {
                        return Err(format!(
                            "node `{name}`: {what} must be three floats a vertex, not {:?} {:?}",
                            a.dimensions(),
                            a.data_type()
                        ));
                    }
                    _ => {}
                }
            }
            // The glTF crate's reader stops the program on any other type of these.
            use gltf::accessor::{DataType, Dimensions};
            if let Some(a) = prim.indices()
                && (!matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
                    || a.dimensions() != Dimensions::Scalar)
            {
                return Err(format!(
                    "node `{name}`: indices must be unsigned integers, not {:?} {:?}",
                    a.dimensions(),
                    a.data_type()
                ));
            }
            for set in 0..2 {
                if let Some(a) = prim.get(&gltf::Semantic::TexCoords(set))
                    && (!matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::F32)
                        || a.dimensions() != Dimensions::Vec2)
                {
                    return Err(format!(
                        "node `{name}`: TEXCOORD_{set} must be two floats or unsigned normalized \
                         integers a vertex, not {:?} {:?}",
                        a.dimensions(),
                        a.data_type()
                    ));
                }
            }
            let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
            let Some(pos) = reader.read_positions() else {
                return Err(format!("node `{name}`: its positions cannot be read"));
            };
            let mut part = Mesh {
                positions: pos.map(Vec3::from).collect(),
                ..Default::default()
            };
            if let Some(n) = reader.read_normals() {
                part.normals = n.map(Vec3::from).collect();
            }
            if let Some(uv) = reader.read_tex_coords(0) {
                part.uv0 = uv.into_f32().map(Vec2::from).collect();
            }
            if let Some(uv) = reader.read_tex_coords(1) {
                part.uv1 = uv.into_f32().map(Vec2::from).collect();
            }
            part.indices = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..part.positions.len() as u32).collect(),
            };
            part.validate().map_err(|e| format!("node `{name}`: {e}"))?;
            out.push(Primitive {
                node: name.clone(),
                node_index: node.index(),
                mesh_index: mesh.index(),
                primitive: prim.index(),
                mesh: part,
                world,
                material: prim.material().index(),
            });
        }
        Ok(())
    })?;
    Ok(out)
}

/// Calls `visit` with every node of the file's default scene (or its first) and the node's
/// transform to the scene's frame, parents before children. A node met twice is a cycle (or
/// a node shared by two parents): refused, not walked forever.
fn walk_nodes(
    gltf: &gltf::Gltf,
    mut visit: impl FnMut(&gltf::Node, Mat4) -> Result<(), String>,
) -> Result<(), String> {
    let Some(scene) = gltf.default_scene().or_else(|| gltf.scenes().next()) else {
        return Ok(());
    };
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    let mut seen = vec![false; gltf.nodes().len()];
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(format!(
                "node {} (`{}`) appears twice in the scene's hierarchy",
                node.index(),
                node.name().unwrap_or("")
            ));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for child in node.children() {
            stack.push((child, world));
        }
        visit(&node, world)?;
    }
    Ok(())
}

/// The base-colour texture of the material on node `node`'s mesh, decoded: from a file beside
/// the model or from its binary chunk. `None` when the material has no texture.
pub fn base_color_texture(path: &Path, node: &str) -> Result<Option<image::RgbImage>, String> {
    texture_of(&open(path)?, path, node)
}

/// [`base_color_texture`] of an open file; `path` locates the files beside it.
fn texture_of(
    gltf: &gltf::Gltf,
    path: &Path,
    node: &str,
) -> Result<Option<image::RgbImage>, String> {
    let Some(found) = gltf.nodes().find(|n| n.name() == Some(node)) else {
        return Err(format!("no node named `{node}`"));
    };
    let texture = found.mesh().and_then(|m| {
        m.primitives().find_map(|p| {
            p.material()
                .pbr_metallic_roughness()
                .base_color_texture()
                .map(|t| t.texture().source())
        })
    });
    match texture {
        None => Ok(None),
        Some(image) => decode_image(gltf, path, &image, &format!("node `{node}`")).map(Some),
    }
}

/// Image `image` of an open file, decoded: from a file beside the model (`path`) or from its
/// binary chunk; `whose` names its user in errors.
fn decode_image(
    gltf: &gltf::Gltf,
    path: &Path,
    image: &gltf::Image,
    whose: &str,
) -> Result<image::RgbImage, String> {
    let bytes = match image.source() {
        gltf::image::Source::Uri { uri, .. } if uri.starts_with("data:") => {
            return Err(format!(
                "the texture of {whose} is embedded as a data URI, which Cupola does not read"
            ));
        }
        gltf::image::Source::Uri { uri, .. } => {
            let file = path.parent().unwrap_or(Path::new(".")).join(uri);
            std::fs::read(&file).map_err(|e| format!("texture {}: {e}", file.display()))?
        }
        gltf::image::Source::View { view, .. } => {
            let blob = gltf.blob.as_deref().unwrap_or(&[]);
            let (start, len) = (view.offset(), view.length());
            blob.get(start..start.saturating_add(len))
                .ok_or_else(|| {
                    format!(
                        "texture in buffer view {}: outside the binary chunk",
                        view.index()
                    )
                })?
                .to_vec()
        }
    };
    image::load_from_memory(&bytes)
        .map(|i| i.to_rgb8())
        .map_err(|e| format!("the texture of {whose} is not an image Cupola can read: {e}"))
}

/// A material as the baker bounces light off it: its base colour factor (linear RGB), its
/// base-colour texture (sRGB, decoded once for every material that shares it), if it has
/// one, and the light it gives off.
#[derive(Clone, Debug)]
pub struct SurfaceMaterial {
    pub base_colour: [f32; 3],
    pub texture: Option<std::sync::Arc<image::RgbImage>>,
    /// Emitted luminance, cd/m² (linear RGB): `emissiveFactor` × `emissiveStrength`
    /// (`KHR_materials_emissive_strength`), as Bevy shows it, times `emissive_texture`.
    pub emission: [f32; 3],
    /// The emissive texture (sRGB), if it has one, read on the base colour's coordinates
    /// (`TEXCOORD_0`).
    pub emissive_texture: Option<std::sync::Arc<image::RgbImage>>,
}

/// A lamp a model brings (`KHR_lights_punctual`): a point light, or a spot, in the file's
/// scene frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelLight {
    /// The node's name.
    pub node: String,
    pub position: Vec3,
    /// Where a spot points: its node's −Z (unit).
    pub direction: Vec3,
    /// Luminous intensity, candela (the extension's unit for point and spot lights), times
    /// its colour (linear RGB).
    pub intensity_cd: [f32; 3],
    /// A spot's inner and outer half-angles, radians.
    pub spot: Option<(f32, f32)>,
}

/// A directional light a model brings (`KHR_lights_punctual`), in the file's scene frame.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelSun {
    /// The node's name.
    pub node: String,
    /// The way its light travels: its node's −Z (unit).
    pub direction: Vec3,
    /// Illuminance on a surface facing it, lux (the extension's unit for directional
    /// lights), times its colour (linear RGB).
    pub illuminance_lux: [f32; 3],
}

/// The lights of the file's default scene: its point and spot lights, and its directional
/// lights.
pub fn model_lights(path: &Path) -> Result<(Vec<ModelLight>, Vec<ModelSun>), String> {
    let gltf = open(path)?;
    // The crate unwraps the extension's indices, which its validation has checked; a file
    // that slips past is an error, not a crash.
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| lights_of(&gltf)))
        .map_err(|_| "its KHR_lights_punctual lights cannot be read".to_owned())?
}

fn lights_of(gltf: &gltf::Gltf) -> Result<(Vec<ModelLight>, Vec<ModelSun>), String> {
    let (mut out, mut directional) = (Vec::new(), Vec::new());
    walk_nodes(gltf, |node, world| {
        let Some(light) = node.light() else {
            return Ok(());
        };
        let spot = match light.kind() {
            gltf::khr_lights_punctual::Kind::Directional => {
                let lux = light.intensity().max(0.0);
                directional.push(ModelSun {
                    node: node.name().unwrap_or("").to_owned(),
                    direction: world
                        .transform_vector3(Vec3::NEG_Z)
                        .normalize_or(Vec3::NEG_Y),
                    illuminance_lux: light.color().map(|c| c.max(0.0) * lux),
                });
                return Ok(());
            }
            gltf::khr_lights_punctual::Kind::Point => None,
            gltf::khr_lights_punctual::Kind::Spot {
                inner_cone_angle,
                outer_cone_angle,
            } => Some((inner_cone_angle, outer_cone_angle)),
        };
        let intensity = light.intensity().max(0.0);
        out.push(ModelLight {
            node: node.name().unwrap_or("").to_owned(),
            position: world.transform_point3(Vec3::ZERO),
            direction: world
                .transform_vector3(Vec3::NEG_Z)
                .normalize_or(Vec3::NEG_Y),
            intensity_cd: light.color().map(|c| c.max(0.0) * intensity),
            spot,
        });
        Ok(())
    })?;
    Ok((out, directional))
}

/// The file's materials, in its order ([`Primitive::material`] indexes them).
pub fn surface_materials(path: &Path) -> Result<Vec<SurfaceMaterial>, String> {
    let gltf = open(path)?;
    let mut decoded: std::collections::BTreeMap<usize, std::sync::Arc<image::RgbImage>> =
        std::collections::BTreeMap::new();
    let mut out = Vec::new();
    for material in gltf.materials() {
        let pbr = material.pbr_metallic_roughness();
        let f = pbr.base_color_factor();
        let whose = format!("material `{}`", material.name().unwrap_or("(unnamed)"));
        // Each image decoded once, whichever materials and slots share it.
        let mut decode = |t: Option<gltf::texture::Info>| -> Result<_, String> {
            let Some(t) = t else { return Ok(None) };
            let image = t.texture().source();
            Ok(Some(match decoded.entry(image.index()) {
                std::collections::btree_map::Entry::Occupied(e) => e.get().clone(),
                std::collections::btree_map::Entry::Vacant(e) => e
                    .insert(std::sync::Arc::new(decode_image(
                        &gltf, path, &image, &whose,
                    )?))
                    .clone(),
            }))
        };
        let texture = decode(pbr.base_color_texture())?;
        let emissive_texture = decode(material.emissive_texture())?;
        let strength = material.emissive_strength().unwrap_or(1.0);
        out.push(SurfaceMaterial {
            base_colour: [f[0], f[1], f[2]].map(|c| c.clamp(0.0, 1.0)),
            texture,
            emission: material
                .emissive_factor()
                .map(|c| (c * strength).max(0.0))
                .map(|c| if c.is_finite() { c } else { 0.0 }),
            emissive_texture,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_nodes_base_colour_texture_is_read_from_beside_the_file_or_from_inside_it() {
        let png = {
            let mut bytes = Vec::new();
            image::RgbImage::from_pixel(3, 2, image::Rgb([200, 100, 50]))
                .write_to(
                    &mut std::io::Cursor::new(&mut bytes),
                    image::ImageFormat::Png,
                )
                .unwrap();
            bytes
        };
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uv0: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
            indices: vec![0, 1, 2],
            ..Default::default()
        };
        let material = |texture: Option<usize>| Material::matte("m", [1.0; 4], texture, true);
        let node = |name: &str, material: usize| Node {
            name: name.into(),
            mesh: mesh.clone(),
            material,
            colors: Vec::new(),
        };
        let doc = Document {
            root_name: "root".into(),
            nodes: vec![node("inside", 0), node("beside", 1), node("bare", 2)],
            materials: vec![material(Some(0)), material(Some(1)), material(None)],
            images: vec![Image::Embedded(png.clone()), Image::Uri("tex.png".into())],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.glb");
        std::fs::write(&path, write_glb(&doc)).unwrap();
        let inside = base_color_texture(&path, "inside").unwrap().unwrap();
        assert_eq!(
            (inside.dimensions(), inside.get_pixel(1, 1).0),
            ((3, 2), [200, 100, 50])
        );
        // The file beside it is missing, then there.
        let missing = base_color_texture(&path, "beside").unwrap_err();
        assert!(missing.contains("tex.png"), "{missing}");
        std::fs::write(dir.path().join("tex.png"), &png).unwrap();
        assert!(base_color_texture(&path, "beside").unwrap().is_some());
        assert!(base_color_texture(&path, "bare").unwrap().is_none());
        assert!(
            base_color_texture(&path, "nowhere")
                .unwrap_err()
                .contains("no node")
        );
    }

    #[test]
    fn written_glb_reads_back() {
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: vec![Vec3::Z; 3],
            uv0: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
            uv1: vec![Vec2::ZERO, Vec2::X, Vec2::Y],
            indices: vec![0, 1, 2],
        };
        let doc = Document {
            root_name: "root".into(),
            nodes: vec![Node {
                name: "wall".into(),
                mesh: mesh.clone(),
                material: 0,
                colors: Vec::new(),
            }],
            materials: vec![Material::matte("stone", [1.0; 4], None, false)],
            images: vec![],
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.glb");
        std::fs::write(&path, write_glb(&doc)).unwrap();
        let back = read_meshes(&path).unwrap();
        assert_eq!(back.len(), 1);
        assert_eq!(back[0].name, "wall");
        assert_eq!(back[0].mesh, mesh);
        assert_eq!(
            node_names(&path).unwrap(),
            vec!["wall".to_string(), "root".to_string()]
        );
        std::fs::write(&path, b"glTF\x02\0\0\0garbage").unwrap();
        assert!(read_meshes(&path).unwrap_err().contains("not a valid glTF"));
    }
}
