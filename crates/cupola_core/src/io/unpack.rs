//! glTF packed for delivery — meshes quantized (`KHR_mesh_quantization`), compressed with the
//! meshopt codec (`EXT_meshopt_compression`, `KHR_meshopt_compression`), texture coordinates
//! mapped by `KHR_texture_transform`, as gltfpack writes them — turned into the plain glTF
//! every door of Cupola reads.
//!
//! [`packing`] tells from the file's JSON alone whether a model needs it;
//! [`super::model::glb_for`] then keeps the [`unpack`]ed copy in the model cache, so the
//! walkthrough, the bake, `segment` and `develop` read floats and plain texture coordinates
//! without knowing packing exists. What unpacking does:
//! - **Compressed views** are decoded by meshoptimizer's own decoder (its author wrote both
//!   extensions) with the filters the view names (octahedral, quaternion, exponential,
//!   colour). Sizes are checked against the bytes that hold them before anything is decoded.
//! - **Quantized attributes** (`POSITION`, `NORMAL`, `TANGENT`, `TEXCOORD_n` as 8- or 16-bit
//!   integers, normalized or not) become floats by the spec's rules; normals and tangents are
//!   made unit again. A position grid coarser than half a millimetre is reported: the model is
//!   no finer than its grid, whatever Cupola measures on it.
//! - **Texture transforms** are applied to the texture coordinates of the primitives whose
//!   material maps with them, the base colour's first (it is the one Cupola's development and
//!   bake read, and Bevy draws every texture of a material with it); a texture of the same
//!   material mapped otherwise is named in a warning.
//! - **Dequantization nodes**: gltfpack keeps a named node's mesh on an unnamed child that
//!   carries the quantization's scale and offset; such a child's mesh is moved onto its named
//!   parent with the transform applied, so hotspots, drawings and the development find their
//!   nodes by name as in the file that was packed.
//! - External buffers and images are embedded; a missing image becomes a white one with a
//!   warning (its surfaces show their base colour, as in a plain glTF).
//!
//! Draco (`KHR_draco_mesh_compression`) is refused with a clear message: no well-kept Rust
//! decoder exists; the ones on crates.io wrap Google's C++ library through CMake.

use glam::{Mat4, Quat, Vec3};
use serde_json::{Map, Value, json};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The extensions [`unpack`] reads and takes out.
pub const PACKING: [&str; 4] = [
    "KHR_mesh_quantization",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
    "KHR_texture_transform",
];

const DRACO: &str = "KHR_draco_mesh_compression";

/// A position grid finer than this is not reported.
const GRID_NOTED_M: f32 = 0.0005;

/// A compressed view decodes to at most this many times its bytes (meshopt's densest mode
/// stores a run of zero bytes in two bits a 256-vertex block): a larger claim is a lie, refused
/// before memory is taken for it.
const MAX_RATIO: usize = 1024;

/// The packing extensions a glTF file uses, from its JSON (a `.glb`'s JSON chunk is read, not
/// its binary one). Empty for a plain file; an error for Draco, which Cupola does not read.
pub fn packing(path: &Path) -> Result<Vec<String>, String> {
    use std::io::Read as _;
    let mut file = std::fs::File::open(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => "the file does not exist".to_owned(),
        _ => format!("cannot open it: {e}"),
    })?;
    // A file that is not even a glTF's container is left to the glTF reader, whose message
    // says what is wrong and where.
    let plain = Ok(Vec::new());
    let mut head = [0u8; 20];
    let got = read_up_to(&mut file, &mut head)?;
    let json = if got >= 12 && &head[..4] == b"glTF" {
        let len = u32::from_le_bytes([head[12], head[13], head[14], head[15]]) as usize;
        let size = std::fs::metadata(path).map_or(0, |m| m.len() as usize);
        if got < 20 || &head[16..20] != b"JSON" || 20 + len > size {
            return plain;
        }
        let mut json = vec![0u8; len];
        file.read_exact(&mut json)
            .map_err(|e| format!("cannot read its JSON: {e}"))?;
        json
    } else {
        std::fs::read(path).map_err(|e| format!("cannot read it: {e}"))?
    };
    let Ok(root) = serde_json::from_slice::<Value>(&json) else {
        return plain;
    };
    used_packing(&root)
}

fn read_up_to(file: &mut std::fs::File, buf: &mut [u8]) -> Result<usize, String> {
    use std::io::Read as _;
    let mut got = 0;
    while got < buf.len() {
        match file.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) => return Err(format!("cannot read it: {e}")),
        }
    }
    Ok(got)
}

fn used_packing(root: &Value) -> Result<Vec<String>, String> {
    let names = |key: &str| -> Vec<String> {
        root[key]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|v| v.as_str().map(str::to_owned))
                    .collect()
            })
            .unwrap_or_default()
    };
    let (used, required) = (names("extensionsUsed"), names("extensionsRequired"));
    if required.iter().any(|e| e == DRACO) {
        return Err(format!(
            "its meshes are compressed with Draco ({DRACO}), which Cupola does not read: export \
             it again without Draco, or with meshopt compression (gltfpack -c)"
        ));
    }
    Ok(PACKING
        .iter()
        .filter(|p| used.iter().chain(&required).any(|e| e == *p))
        .map(|p| (*p).to_owned())
        .collect())
}

/// A packed glTF made plain.
#[derive(Clone, Debug, Default)]
pub struct Unpacked {
    /// The plain model as a `.glb`.
    pub glb: Vec<u8>,
    /// The files it was made from besides the model (external buffers and images, found or
    /// not), so a copy is made again when one changes or appears.
    pub uses: Vec<PathBuf>,
    /// What a user should know: coarse position grids, textures not there, transforms that
    /// could not be kept.
    pub warnings: Vec<String>,
}

/// The plain glTF of a packed one held in `bytes` (a `.glb` or a `.gltf`); `path` locates the
/// files beside it. Fails naming the buffer view, accessor, mesh or node that is wrong.
pub fn unpack(bytes: &[u8], path: &Path) -> Result<Unpacked, String> {
    let (mut root, bin) = parse(bytes)?;
    used_packing(&root)?;
    let base = path.parent().unwrap_or(Path::new(".")).to_owned();
    let mut out = Unpacked::default();
    let buffers = load_buffers(&root, bin, &base, &mut out.uses)?;
    let mut views = decode_views(&root, &buffers)?;
    let quantized = dequantize(&mut root, &mut views)?;
    note_grids(&root, &quantized.grids, &mut out.warnings)?;
    transform_texture_coordinates(&mut root, &mut views, &quantized, &mut out.warnings)?;
    let folded = fold_dequantization_nodes(&mut root, &mut views)?;
    prune(&mut root, &folded);
    embed_images(&mut root, &mut views, &base, &mut out)?;
    strip_packing(&mut root);
    out.glb = write(&mut root, views);
    Ok(out)
}

/// The JSON and the binary chunk of a `.glb`, or the JSON of a `.gltf`.
fn parse(bytes: &[u8]) -> Result<(Value, Option<Vec<u8>>), String> {
    // A chunk's kind and data.
    type Chunk<'a> = Option<(&'a [u8], &'a [u8])>;
    let chunk = |at: usize| -> Result<Chunk, String> {
        if at + 8 > bytes.len() {
            return Ok(None);
        }
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as usize;
        let kind = &bytes[at + 4..at + 8];
        let data = bytes
            .get(at + 8..at + 8 + len)
            .ok_or_else(|| format!("the chunk at byte {at} claims {len} bytes, past the end"))?;
        Ok(Some((kind, data)))
    };
    if bytes.len() >= 12 && &bytes[..4] == b"glTF" {
        let Some((b"JSON", json)) = chunk(12)? else {
            return Err("a .glb whose first chunk is not JSON".into());
        };
        let root = object(serde_json::from_slice(json).map_err(|e| format!("its JSON: {e}"))?)?;
        let next = 20 + json.len();
        let bin = match chunk(next)? {
            Some((b"BIN\0", data)) => Some(data.to_vec()),
            _ => None,
        };
        Ok((root, bin))
    } else {
        let root = object(serde_json::from_slice(bytes).map_err(|e| format!("its JSON: {e}"))?)?;
        Ok((root, None))
    }
}

fn object(root: Value) -> Result<Value, String> {
    if root.is_object() {
        Ok(root)
    } else {
        Err("its JSON is not an object".into())
    }
}

fn index(v: &Value, key: &str) -> Option<usize> {
    v.get(key)?.as_u64().map(|n| n as usize)
}

fn array<'a>(root: &'a Value, key: &str) -> &'a [Value] {
    root[key].as_array().map_or(&[], Vec::as_slice)
}

/// The meshopt extension of a buffer view, a buffer, whichever of the two names it uses.
fn meshopt(v: &Value) -> Option<&Value> {
    let ext = v.get("extensions")?;
    ext.get("KHR_meshopt_compression")
        .or_else(|| ext.get("EXT_meshopt_compression"))
}

/// Every buffer's bytes: the `.glb`'s binary chunk, a data URI, a file beside the model; a
/// meshopt fallback buffer with no data is empty (only compressed views point into it).
fn load_buffers(
    root: &Value,
    mut bin: Option<Vec<u8>>,
    base: &Path,
    uses: &mut Vec<PathBuf>,
) -> Result<Vec<Vec<u8>>, String> {
    let mut out = Vec::new();
    for (i, b) in array(root, "buffers").iter().enumerate() {
        let length =
            index(b, "byteLength").ok_or_else(|| format!("buffer {i} has no byteLength"))?;
        let data = match b.get("uri").and_then(Value::as_str) {
            Some(uri) if uri.starts_with("data:") => {
                data_uri(uri).ok_or_else(|| format!("buffer {i}: its data URI is not base64"))?
            }
            Some(uri) => {
                let file = base.join(percent_decoded(uri));
                uses.push(file.clone());
                std::fs::read(&file)
                    .map_err(|e| format!("buffer {i}: cannot read {}: {e}", file.display()))?
            }
            None if meshopt(b)
                .and_then(|m| m.get("fallback"))
                .and_then(Value::as_bool)
                == Some(true) =>
            {
                Vec::new()
            }
            None if i == 0 => bin
                .take()
                .ok_or_else(|| "buffer 0 has no URI and the file no binary chunk".to_owned())?,
            None => return Err(format!("buffer {i} has no URI")),
        };
        if !data.is_empty() && data.len() < length {
            return Err(format!(
                "buffer {i} claims {length} bytes but holds {}",
                data.len()
            ));
        }
        out.push(data);
    }
    Ok(out)
}

fn data_uri(uri: &str) -> Option<Vec<u8>> {
    use base64::Engine as _;
    let (_, payload) = uri.split_once(";base64,")?;
    base64::engine::general_purpose::STANDARD
        .decode(payload)
        .ok()
}

/// A URI's `%XX` escapes decoded (file names with spaces are written `%20`).
fn percent_decoded(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// A buffer view's bytes, decoded where it is compressed.
struct View {
    json: Value,
    data: Vec<u8>,
}

fn slice<'a>(
    buffers: &'a [Vec<u8>],
    v: &Value,
    what: &dyn Fn() -> String,
) -> Result<&'a [u8], String> {
    let buffer = index(v, "buffer").ok_or_else(|| format!("{} names no buffer", what()))?;
    let offset = index(v, "byteOffset").unwrap_or(0);
    let length = index(v, "byteLength").ok_or_else(|| format!("{} has no byteLength", what()))?;
    let data = buffers
        .get(buffer)
        .ok_or_else(|| format!("{} names buffer {buffer}, which is not there", what()))?;
    if data.is_empty() {
        return Err(format!(
            "{} points into buffer {buffer}, a fallback that holds no data",
            what()
        ));
    }
    offset
        .checked_add(length)
        .and_then(|end| data.get(offset..end))
        .ok_or_else(|| {
            format!(
                "{} spans bytes {offset}–{} of buffer {buffer}, which has {}",
                what(),
                offset.saturating_add(length),
                data.len()
            )
        })
}

fn decode_views(root: &Value, buffers: &[Vec<u8>]) -> Result<Vec<View>, String> {
    let mut out = Vec::new();
    for (i, v) in array(root, "bufferViews").iter().enumerate() {
        let at = || format!("bufferView {i}");
        let data = match meshopt(v) {
            Some(m) => decode(
                slice(buffers, m, &|| format!("bufferView {i}'s compressed data"))?,
                m,
            )
            .map_err(|e| format!("bufferView {i}: {e}"))?,
            None => slice(buffers, v, &at)?.to_vec(),
        };
        let mut json = v.clone();
        if let Some(ext) = json.get_mut("extensions").and_then(Value::as_object_mut) {
            ext.remove("EXT_meshopt_compression");
            ext.remove("KHR_meshopt_compression");
        }
        out.push(View { json, data });
    }
    Ok(out)
}

/// One compressed view decoded as its extension object `m` says.
fn decode(encoded: &[u8], m: &Value) -> Result<Vec<u8>, String> {
    let count = index(m, "count").ok_or("its compression names no count")?;
    let stride = index(m, "byteStride").ok_or("its compression names no byteStride")?;
    let mode = m["mode"].as_str().ok_or("its compression names no mode")?;
    let filter = m["filter"].as_str().unwrap_or("NONE");
    let size = count
        .checked_mul(stride)
        .filter(|&s| {
            s <= MAX_RATIO
                .saturating_mul(encoded.len())
                .saturating_add(1 << 16)
        })
        .ok_or_else(|| {
            format!(
                "{count} elements of {stride} bytes cannot come out of {} compressed bytes",
                encoded.len()
            )
        })?;
    let fault = |e: meshopt::Error| format!("its {mode} data do not decode ({e})");
    match mode {
        "ATTRIBUTES" => {
            if stride == 0 || !stride.is_multiple_of(4) || stride > 128 {
                return Err(format!(
                    "a compressed vertex stride of {stride} bytes (a multiple of 4 up to 128)"
                ));
            }
            let mut data = vertices(encoded, count, stride).map_err(fault)?;
            unfilter(&mut data, stride, filter)?;
            Ok(data)
        }
        "TRIANGLES" | "INDICES" => {
            if filter != "NONE" {
                return Err(format!("filter {filter} on indices"));
            }
            let least = if mode == "TRIANGLES" {
                if !count.is_multiple_of(3) {
                    return Err(format!("{count} triangle indices, not a multiple of 3"));
                }
                count / 3
            } else {
                count
            };
            if least > encoded.len() {
                return Err(format!(
                    "{count} indices cannot come out of {} compressed bytes",
                    encoded.len()
                ));
            }
            use meshopt::encoding::{decode_index_buffer, decode_index_sequence};
            let bytes: Vec<u8> = match (mode, stride) {
                ("TRIANGLES", 2) => decode_index_buffer::<u16>(encoded, count)
                    .map_err(fault)?
                    .iter()
                    .flat_map(|i| i.to_le_bytes())
                    .collect(),
                ("TRIANGLES", 4) => decode_index_buffer::<u32>(encoded, count)
                    .map_err(fault)?
                    .iter()
                    .flat_map(|i| i.to_le_bytes())
                    .collect(),
                ("INDICES", 2) => decode_index_sequence::<u16>(encoded, count)
                    .map_err(fault)?
                    .iter()
                    .flat_map(|i| i.to_le_bytes())
                    .collect(),
                ("INDICES", 4) => decode_index_sequence::<u32>(encoded, count)
                    .map_err(fault)?
                    .iter()
                    .flat_map(|i| i.to_le_bytes())
                    .collect(),
                _ => return Err(format!("indices of {stride} bytes (2 or 4)")),
            };
            debug_assert_eq!(bytes.len(), size);
            Ok(bytes)
        }
        other => Err(format!("compression mode {other}")),
    }
}

/// meshopt's vertex decoder for a stride known only at run time: its element type is a
/// fixed array of `stride / 4` words.
fn vertices(encoded: &[u8], count: usize, stride: usize) -> Result<Vec<u8>, meshopt::Error> {
    fn words<const K: usize>(encoded: &[u8], count: usize) -> Result<Vec<u8>, meshopt::Error>
    where
        [u32; K]: Default,
    {
        let v = meshopt::encoding::decode_vertex_buffer::<[u32; K]>(encoded, count)?;
        Ok(v.iter().flatten().flat_map(|w| w.to_ne_bytes()).collect())
    }
    macro_rules! by_words {
        ($($k:literal)*) => {
            match stride / 4 {
                $($k => words::<$k>(encoded, count),)*
                _ => unreachable!("stride checked by the caller"),
            }
        };
    }
    by_words!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32)
}

/// The view's filter undone in place.
fn unfilter(data: &mut [u8], stride: usize, filter: &str) -> Result<(), String> {
    use meshopt::encoding::{
        decode_filter_color, decode_filter_exp, decode_filter_oct, decode_filter_quat,
    };
    fn through<T: Copy, const N: usize>(
        data: &mut [u8],
        from: fn([u8; N]) -> T,
        to: fn(T) -> [u8; N],
        f: impl FnOnce(&mut [[T; 4]]),
    ) {
        let mut items: Vec<[T; 4]> = data
            .chunks_exact(4 * N)
            .map(|c| std::array::from_fn(|k| from(c[k * N..k * N + N].try_into().expect("N"))))
            .collect();
        f(&mut items);
        for (c, item) in data.chunks_exact_mut(4 * N).zip(items) {
            for (k, t) in item.into_iter().enumerate() {
                c[k * N..k * N + N].copy_from_slice(&to(t));
            }
        }
    }
    match (filter, stride) {
        ("NONE", _) => {}
        ("OCTAHEDRAL", 4) => {
            through::<i8, 1>(data, i8::from_ne_bytes, i8::to_ne_bytes, decode_filter_oct)
        }
        ("OCTAHEDRAL", 8) => through::<i16, 2>(
            data,
            i16::from_ne_bytes,
            i16::to_ne_bytes,
            decode_filter_oct,
        ),
        ("QUATERNION", 8) => through::<i16, 2>(
            data,
            i16::from_ne_bytes,
            i16::to_ne_bytes,
            decode_filter_quat,
        ),
        ("COLOR", 4) => through::<u8, 1>(
            data,
            u8::from_ne_bytes,
            u8::to_ne_bytes,
            decode_filter_color,
        ),
        ("COLOR", 8) => through::<u16, 2>(
            data,
            u16::from_ne_bytes,
            u16::to_ne_bytes,
            decode_filter_color,
        ),
        ("EXPONENTIAL", s) if s.is_multiple_of(4) && s <= 16 => {
            let mut words: Vec<u32> = data
                .chunks_exact(4)
                .map(|c| u32::from_ne_bytes(c.try_into().expect("4")))
                .collect();
            match s / 4 {
                1 => decode_filter_exp::<1>(words.as_chunks_mut::<1>().0),
                2 => decode_filter_exp::<2>(words.as_chunks_mut::<2>().0),
                3 => decode_filter_exp::<3>(words.as_chunks_mut::<3>().0),
                _ => decode_filter_exp::<4>(words.as_chunks_mut::<4>().0),
            }
            for (c, w) in data.chunks_exact_mut(4).zip(words) {
                c.copy_from_slice(&w.to_ne_bytes());
            }
        }
        (f, s) => return Err(format!("filter {f} on a stride of {s} bytes")),
    }
    Ok(())
}

/// The attributes quantization may store as integers.
fn quantizable(semantic: &str) -> bool {
    matches!(semantic, "POSITION" | "NORMAL" | "TANGENT") || semantic.starts_with("TEXCOORD_")
}

/// An accessor's elements as floats (the spec's rules for normalized integers), and how many
/// components each has.
fn read_floats(root: &Value, views: &[View], a: usize) -> Result<(Vec<f32>, usize), String> {
    let acc = &array(root, "accessors")[a];
    let at = |m: String| format!("accessor {a}: {m}");
    if acc.get("sparse").is_some() {
        return Err(at(
            "a sparse accessor on a packed attribute is not read".into()
        ));
    }
    let comps = match acc["type"].as_str() {
        Some("SCALAR") => 1,
        Some("VEC2") => 2,
        Some("VEC3") => 3,
        Some("VEC4") => 4,
        t => return Err(at(format!("type {t:?}"))),
    };
    let ty = index(acc, "componentType").ok_or_else(|| at("no componentType".into()))?;
    let size = match ty {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        5125 | 5126 => 4,
        t => return Err(at(format!("componentType {t}"))),
    };
    let normalized = acc["normalized"].as_bool().unwrap_or(false);
    let count = index(acc, "count").ok_or_else(|| at("no count".into()))?;
    let Some(v) = index(acc, "bufferView") else {
        return Ok((vec![0.0; count * comps], comps));
    };
    let view = views
        .get(v)
        .ok_or_else(|| at(format!("bufferView {v} is not there")))?;
    let element = comps * size;
    let stride = index(&view.json, "byteStride").unwrap_or(element);
    let offset = index(acc, "byteOffset").unwrap_or(0);
    let needed = count
        .checked_sub(1)
        .map_or(Some(0), |last| {
            last.checked_mul(stride)?
                .checked_add(offset)?
                .checked_add(element)
        })
        .ok_or_else(|| at("its size overflows".into()))?;
    if stride < element || needed > view.data.len() {
        return Err(at(format!(
            "{count} elements of {element} bytes every {stride} from byte {offset} need {needed} \
             bytes; bufferView {v} has {}",
            view.data.len()
        )));
    }
    let mut out = Vec::with_capacity(count * comps);
    for e in 0..count {
        let start = offset + e * stride;
        for c in 0..comps {
            let b = &view.data[start + c * size..start + (c + 1) * size];
            let x = match (ty, normalized) {
                (5120, false) => b[0] as i8 as f32,
                (5120, true) => (b[0] as i8 as f32 / 127.0).max(-1.0),
                (5121, false) => b[0] as f32,
                (5121, true) => b[0] as f32 / 255.0,
                (5122, n) => {
                    let s = i16::from_le_bytes([b[0], b[1]]) as f32;
                    if n { (s / 32767.0).max(-1.0) } else { s }
                }
                (5123, n) => {
                    let u = u16::from_le_bytes([b[0], b[1]]) as f32;
                    if n { u / 65535.0 } else { u }
                }
                (5125, _) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
                _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
            };
            out.push(x);
        }
    }
    Ok((out, comps))
}

/// A new view of floats and a float accessor over it, in the place of accessor `a` (in place)
/// or appended; its bounds written as the spec wants them for positions.
fn float_accessor(
    root: &mut Value,
    views: &mut Vec<View>,
    replace: Option<usize>,
    values: &[f32],
    comps: usize,
) -> usize {
    let count = values.len() / comps;
    let mut lo = vec![f32::INFINITY; comps];
    let mut hi = vec![f32::NEG_INFINITY; comps];
    for e in values.chunks_exact(comps) {
        for c in 0..comps {
            lo[c] = lo[c].min(e[c]);
            hi[c] = hi[c].max(e[c]);
        }
    }
    views.push(View {
        json: json!({ "target": 34962 }),
        data: values.iter().flat_map(|x| x.to_le_bytes()).collect(),
    });
    let ty = ["SCALAR", "VEC2", "VEC3", "VEC4"][comps - 1];
    let mut acc = json!({
        "bufferView": views.len() - 1,
        "componentType": 5126,
        "count": count,
        "type": ty,
    });
    if count > 0 {
        acc["min"] = json!(lo);
        acc["max"] = json!(hi);
    }
    let accessors = root["accessors"]
        .as_array_mut()
        .expect("accessors read above");
    match replace {
        Some(a) => {
            if let Some(name) = accessors[a].get("name").cloned() {
                acc["name"] = name;
            }
            accessors[a] = acc;
            a
        }
        None => {
            accessors.push(acc);
            accessors.len() - 1
        }
    }
}

/// Each primitive's attributes (and its morph targets'), as (mesh, primitive, semantic,
/// accessor).
fn attributes(root: &Value) -> Vec<(usize, usize, String, usize)> {
    let mut out = Vec::new();
    for (m, mesh) in array(root, "meshes").iter().enumerate() {
        for (p, prim) in array(mesh, "primitives").iter().enumerate() {
            let sets = std::iter::once(&prim["attributes"]).chain(array(prim, "targets"));
            for set in sets {
                for (semantic, a) in set.as_object().into_iter().flatten() {
                    if let Some(a) = a.as_u64() {
                        out.push((m, p, semantic.clone(), a as usize));
                    }
                }
            }
        }
    }
    out
}

/// What [`dequantize`] found: each quantized position accessor's grid step in its own units,
/// and the texture coordinate accessors that were integers.
#[derive(Default)]
struct Quantized {
    grids: HashMap<usize, f32>,
    texture_coordinates: std::collections::HashSet<usize>,
}

/// Quantized attributes made floats, in place.
fn dequantize(root: &mut Value, views: &mut Vec<View>) -> Result<Quantized, String> {
    let n = array(root, "accessors").len();
    let mut done = vec![false; n];
    let mut found = Quantized::default();
    for (m, p, semantic, a) in attributes(root) {
        if !quantizable(&semantic) || done.get(a).copied().unwrap_or(true) {
            if a >= n {
                return Err(format!(
                    "mesh {m}, primitive {p}: {semantic} names accessor {a}, which is not there"
                ));
            }
            continue;
        }
        done[a] = true;
        let acc = &array(root, "accessors")[a];
        let ty = index(acc, "componentType").unwrap_or(5126);
        if ty == 5126 {
            continue;
        }
        let normalized = acc["normalized"].as_bool().unwrap_or(false);
        let (mut values, comps) = read_floats(root, views, a)?;
        if semantic == "POSITION" {
            let step = match (ty, normalized) {
                (5120, true) => 1.0 / 127.0,
                (5121, true) => 1.0 / 255.0,
                (5122, true) => 1.0 / 32767.0,
                (5123, true) => 1.0 / 65535.0,
                _ => 1.0,
            };
            found.grids.insert(a, step);
        }
        if semantic.starts_with("TEXCOORD_") {
            found.texture_coordinates.insert(a);
        }
        if semantic == "NORMAL" || semantic == "TANGENT" {
            for e in values.chunks_exact_mut(comps) {
                let v = Vec3::new(e[0], e[1], e.get(2).copied().unwrap_or(0.0));
                let u = v.normalize_or_zero();
                e[..3.min(comps)].copy_from_slice(&u.to_array()[..3.min(comps)]);
            }
        }
        float_accessor(root, views, Some(a), &values, comps);
    }
    Ok(found)
}

/// A node's transform in its parent's frame.
fn local(node: &Value) -> Mat4 {
    if let Some(m) = node["matrix"].as_array().filter(|m| m.len() == 16) {
        let a: [f32; 16] = std::array::from_fn(|k| m[k].as_f64().unwrap_or(0.0) as f32);
        return Mat4::from_cols_array(&a);
    }
    let v = |key: &str, default: &[f32]| -> Vec<f32> {
        node[key]
            .as_array()
            .filter(|a| a.len() == default.len())
            .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(0.0) as f32).collect())
            .unwrap_or_else(|| default.to_vec())
    };
    let (t, r, s) = (
        v("translation", &[0.0; 3]),
        v("rotation", &[0.0, 0.0, 0.0, 1.0]),
        v("scale", &[1.0; 3]),
    );
    Mat4::from_scale_rotation_translation(
        Vec3::new(s[0], s[1], s[2]),
        Quat::from_xyzw(r[0], r[1], r[2], r[3]).normalize(),
        Vec3::new(t[0], t[1], t[2]),
    )
}

/// Calls `visit` with each node of every scene and its transform to the scene, parents first;
/// refuses cycles.
fn walk(root: &Value, mut visit: impl FnMut(usize, Mat4)) -> Result<(), String> {
    let nodes = array(root, "nodes");
    let mut seen = vec![false; nodes.len()];
    let mut stack: Vec<(usize, Mat4)> = array(root, "scenes")
        .iter()
        .flat_map(|s| array(s, "nodes").iter().filter_map(Value::as_u64))
        .map(|n| (n as usize, Mat4::IDENTITY))
        .collect();
    while let Some((n, parent)) = stack.pop() {
        let node = nodes
            .get(n)
            .ok_or_else(|| format!("node {n} is named but not there"))?;
        if std::mem::replace(&mut seen[n], true) {
            return Err(format!(
                "node {n} is reached twice (a cycle, or two parents)"
            ));
        }
        let world = parent * local(node);
        visit(n, world);
        for c in array(node, "children").iter().filter_map(Value::as_u64) {
            stack.push((c as usize, world));
        }
    }
    Ok(())
}

/// One warning for position grids coarser than [`GRID_NOTED_M`] in the scene's metres.
fn note_grids(
    root: &Value,
    grids: &HashMap<usize, f32>,
    warnings: &mut Vec<String>,
) -> Result<(), String> {
    if grids.is_empty() {
        return Ok(());
    }
    let nodes = array(root, "nodes");
    let meshes = array(root, "meshes");
    // The name a user knows a node by: its own, or its nearest named ancestor's.
    let mut parent = vec![None; nodes.len()];
    for (i, n) in nodes.iter().enumerate() {
        for c in array(n, "children").iter().filter_map(Value::as_u64) {
            if let Some(p) = parent.get_mut(c as usize) {
                *p = Some(i);
            }
        }
    }
    let name = |mut n: usize| -> String {
        for _ in 0..nodes.len() {
            if let Some(s) = nodes[n]["name"].as_str() {
                return s.to_owned();
            }
            match parent[n] {
                Some(p) => n = p,
                None => break,
            }
        }
        format!("node {n}")
    };
    let mut coarse: Vec<(f32, String)> = Vec::new();
    walk(root, |n, world| {
        let Some(mesh) = index(&nodes[n], "mesh").and_then(|m| meshes.get(m)) else {
            return;
        };
        let scale = [world.x_axis, world.y_axis, world.z_axis]
            .iter()
            .map(|c| c.truncate().length())
            .fold(0.0, f32::max);
        for prim in array(mesh, "primitives") {
            if let Some(step) = index(&prim["attributes"], "POSITION").and_then(|a| grids.get(&a))
                && step * scale > GRID_NOTED_M
            {
                coarse.push((step * scale, name(n)));
            }
        }
    })?;
    coarse.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    coarse.dedup_by(|a, b| a.1 == b.1);
    let Some(&(worst, _)) = coarse.first() else {
        return Ok(());
    };
    let mm = worst * 1000.0;
    let named = |list: &[(f32, String)]| {
        let mut s: Vec<String> = list.iter().take(3).map(|(_, n)| format!("`{n}`")).collect();
        if list.len() > 3 {
            s.push(format!("{} more", list.len() - 3));
        }
        s.join(", ")
    };
    let grid = if coarse.iter().all(|c| c.0 == worst) {
        format!("a grid of {mm:.1} mm in {}", named(&coarse))
    } else {
        let at_worst: Vec<_> = coarse.iter().filter(|c| c.0 == worst).cloned().collect();
        format!(
            "a grid of {mm:.1} mm in {} and finer ones in {} other nodes",
            named(&at_worst),
            coarse.len() - at_worst.len()
        )
    };
    warnings.push(format!(
        "positions are stored as integers on {grid} (KHR_mesh_quantization): the model is no \
         finer than that, whatever is measured on it"
    ));
    Ok(())
}

/// A texture reference's place in a material, for messages.
const TEXTURE_SLOTS: [(&str, &str); 5] = [
    ("pbrMetallicRoughness", "baseColorTexture"),
    ("pbrMetallicRoughness", "metallicRoughnessTexture"),
    ("", "normalTexture"),
    ("", "occlusionTexture"),
    ("", "emissiveTexture"),
];

/// `KHR_texture_transform` applied to texture coordinates: per material, the transform of
/// the base colour texture (else of the first texture that has one) on the coordinate set it
/// uses; the extension then taken out of every texture reference of the material. A quantized
/// set no texture of the material reads (a lightmap's `TEXCOORD_1`) is mapped alike: gltfpack
/// quantizes every set of a primitive by its material's one transform.
fn transform_texture_coordinates(
    root: &mut Value,
    views: &mut Vec<View>,
    quantized: &Quantized,
    warnings: &mut Vec<String>,
) -> Result<(), String> {
    // The set, the affine map u' = a·u + b·v + e, v' = c·u + d·v + f, and the sets its
    // textures read.
    type Mapping = (usize, [f32; 6], Vec<usize>);
    let mut maps: Vec<Option<Mapping>> = Vec::new();
    let Some(mut materials) = root
        .get_mut("materials")
        .and_then(Value::as_array_mut)
        .map(std::mem::take)
    else {
        return Ok(());
    };
    for (k, m) in materials.iter_mut().enumerate() {
        let label = m["name"]
            .as_str()
            .map_or_else(|| format!("material {k}"), |n| format!("material `{n}`"));
        let mut chosen: Option<(usize, [f32; 6], &str)> = None;
        let mut read: Vec<usize> = Vec::new();
        for (group, slot) in TEXTURE_SLOTS {
            let info = if group.is_empty() {
                m.get_mut(slot)
            } else {
                m.get_mut(group).and_then(|g| g.get_mut(slot))
            };
            let Some(info) = info.and_then(Value::as_object_mut) else {
                continue;
            };
            let own = info.get("texCoord").and_then(Value::as_u64).unwrap_or(0) as usize;
            let extensions = info.get_mut("extensions").and_then(Value::as_object_mut);
            let t = extensions.and_then(|e| e.remove("KHR_texture_transform"));
            if info
                .get("extensions")
                .and_then(Value::as_object)
                .is_some_and(Map::is_empty)
            {
                info.remove("extensions");
            }
            let (set, map) = match &t {
                Some(t) => {
                    let set = index(t, "texCoord").unwrap_or(own);
                    (set, affine(t))
                }
                None => (own, [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
            };
            info.insert("texCoord".into(), json!(set));
            read.push(set);
            match &chosen {
                None if t.is_some() || slot == "baseColorTexture" => {
                    chosen = Some((set, map, slot));
                }
                Some((s, c, first)) if (*s != set || *c != map) && t.is_some() => {
                    warnings.push(format!(
                        "{label}: its {slot} maps texture coordinates otherwise than its \
                         {first}; it is drawn with the {first}'s mapping"
                    ));
                }
                _ => {}
            }
        }
        maps.push(chosen.and_then(|(set, map, _)| {
            (map != [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]).then_some((set, map, read))
        }));
    }
    root["materials"] = Value::Array(materials);
    // Each primitive's coordinates mapped; a copy per accessor and map, so primitives of
    // other materials sharing the accessor keep theirs.
    let mut made: HashMap<(usize, [u32; 6]), usize> = HashMap::new();
    let meshes = array(root, "meshes").len();
    for m in 0..meshes {
        let prims = array(&root["meshes"][m], "primitives").len();
        for p in 0..prims {
            let prim = &root["meshes"][m]["primitives"][p];
            let Some((set, map, read)) =
                index(prim, "material").and_then(|k| maps.get(k).cloned().flatten())
            else {
                continue;
            };
            let sets: Vec<(String, usize)> = prim["attributes"]
                .as_object()
                .into_iter()
                .flatten()
                .filter_map(|(semantic, a)| {
                    let k: usize = semantic.strip_prefix("TEXCOORD_")?.parse().ok()?;
                    let a = a.as_u64()? as usize;
                    (k == set || (!read.contains(&k) && quantized.texture_coordinates.contains(&a)))
                        .then(|| (semantic.clone(), a))
                })
                .collect();
            for (semantic, a) in sets {
                let key = (a, map.map(f32::to_bits));
                let new = match made.get(&key) {
                    Some(&n) => n,
                    None => {
                        let (mut uv, comps) = read_floats(root, views, a)?;
                        if comps != 2 {
                            return Err(format!("accessor {a}: {semantic} is not two numbers"));
                        }
                        for e in uv.chunks_exact_mut(2) {
                            let (u, v) = (e[0], e[1]);
                            e[0] = map[0] * u + map[1] * v + map[4];
                            e[1] = map[2] * u + map[3] * v + map[5];
                        }
                        let n = float_accessor(root, views, None, &uv, 2);
                        made.insert(key, n);
                        n
                    }
                };
                root["meshes"][m]["primitives"][p]["attributes"][&semantic] = json!(new);
            }
        }
    }
    Ok(())
}

/// The spec's `translation · rotation · scale` as (a, b, c, d, e, f).
fn affine(t: &Value) -> [f32; 6] {
    let pair = |key: &str, default: [f32; 2]| -> [f32; 2] {
        t[key]
            .as_array()
            .filter(|a| a.len() == 2)
            .map(|a| [0, 1].map(|k| a[k].as_f64().unwrap_or(default[k] as f64) as f32))
            .unwrap_or(default)
    };
    let offset = pair("offset", [0.0, 0.0]);
    let scale = pair("scale", [1.0, 1.0]);
    let r = t["rotation"].as_f64().unwrap_or(0.0) as f32;
    let (s, c) = r.sin_cos();
    [
        c * scale[0],
        s * scale[1],
        -s * scale[0],
        c * scale[1],
        offset[0],
        offset[1],
    ]
}

/// Moves the mesh of every unnamed, childless child that a named node without a mesh holds
/// onto that node, with the child's transform applied to its positions, normals and
/// tangents: how gltfpack leaves a named node's mesh.
/// Returns the children folded away.
fn fold_dequantization_nodes(
    root: &mut Value,
    views: &mut Vec<View>,
) -> Result<Vec<usize>, String> {
    let mut folded = Vec::new();
    let n = array(root, "nodes").len();
    let mut parents = vec![0usize; n];
    for node in array(root, "nodes") {
        for c in array(node, "children").iter().filter_map(Value::as_u64) {
            if let Some(p) = parents.get_mut(c as usize) {
                *p += 1;
            }
        }
    }
    let mut made: HashMap<(usize, usize), usize> = HashMap::new();
    'parents: for parent in 0..n {
        let node = &root["nodes"][parent];
        let children: Vec<usize> = array(node, "children")
            .iter()
            .filter_map(|c| c.as_u64().map(|c| c as usize))
            .collect();
        let plain = |c: &usize| {
            let Some(child) = array(root, "nodes").get(*c) else {
                return false;
            };
            let own_keys = child.as_object().is_some_and(|o| {
                o.keys().all(|k| {
                    matches!(
                        k.as_str(),
                        "mesh" | "translation" | "rotation" | "scale" | "matrix"
                    )
                })
            });
            let mesh = index(child, "mesh").and_then(|m| array(root, "meshes").get(m));
            // Morph targets move with their node: left as the file has them; so is a
            // mirroring transform, which would turn the triangles' winding over.
            parents[*c] == 1
                && own_keys
                && mesh.is_some_and(|m| {
                    array(m, "primitives")
                        .iter()
                        .all(|p| p.get("targets").is_none())
                })
                && local(child).determinant() > 0.0
        };
        if node.get("name").is_none()
            || node.get("mesh").is_some()
            || children.is_empty()
            || !children.iter().all(plain)
        {
            continue 'parents;
        }
        let mut primitives = Vec::new();
        for &c in &children {
            let child = &root["nodes"][c];
            let matrix = local(child);
            let normal = matrix.inverse().transpose();
            let mesh = index(child, "mesh").expect("checked by `plain`");
            for mut prim in array(&root["meshes"][mesh], "primitives").to_vec() {
                let Some(attrs) = prim["attributes"].as_object().cloned() else {
                    continue;
                };
                for (semantic, a) in attrs {
                    let Some(a) = a.as_u64().map(|a| a as usize) else {
                        continue;
                    };
                    if !matches!(semantic.as_str(), "POSITION" | "NORMAL" | "TANGENT") {
                        continue;
                    }
                    let new = match made.get(&(a, c)) {
                        Some(&k) => k,
                        None => {
                            let (mut values, comps) = read_floats(root, views, a)?;
                            if comps < 3 {
                                return Err(format!(
                                    "accessor {a}: {semantic} has {comps} components"
                                ));
                            }
                            for e in values.chunks_exact_mut(comps) {
                                let v = Vec3::new(e[0], e[1], e[2]);
                                let t = match semantic.as_str() {
                                    "POSITION" => matrix.transform_point3(v),
                                    "NORMAL" => normal.transform_vector3(v).normalize_or_zero(),
                                    _ => matrix.transform_vector3(v).normalize_or_zero(),
                                };
                                e[..3].copy_from_slice(&t.to_array());
                            }
                            let k = float_accessor(root, views, None, &values, comps);
                            made.insert((a, c), k);
                            k
                        }
                    };
                    prim["attributes"][&semantic] = json!(new);
                }
                primitives.push(prim);
            }
        }
        let meshes = root["meshes"].as_array_mut().expect("meshes read above");
        meshes.push(json!({ "primitives": primitives }));
        let mesh = meshes.len() - 1;
        let node = root["nodes"][parent]
            .as_object_mut()
            .expect("a node is an object");
        node.insert("mesh".into(), json!(mesh));
        node.remove("children");
        folded.extend(children);
    }
    Ok(folded)
}

/// The folded children taken out of the nodes, the meshes no node holds any more out of the
/// meshes, the accessors nothing reads any more out of the accessors (each list renumbered
/// where it is named), so the copy carries each vertex once.
fn prune(root: &mut Value, folded: &[usize]) {
    if folded.is_empty() {
        return;
    }
    let renumbered = |keep: &[bool]| -> Vec<Option<usize>> {
        let mut next = 0;
        keep.iter()
            .map(|&k| {
                k.then(|| {
                    next += 1;
                    next - 1
                })
            })
            .collect()
    };
    let renumber = |v: &mut Value, map: &[Option<usize>]| {
        if let Some(new) = v
            .as_u64()
            .and_then(|i| map.get(i as usize).copied().flatten())
        {
            *v = json!(new);
        }
    };
    // Nodes.
    let n = array(root, "nodes").len();
    let mut keep = vec![true; n];
    for &c in folded {
        if let Some(k) = keep.get_mut(c) {
            *k = false;
        }
    }
    let nodes = renumbered(&keep);
    let mut kept_nodes: Vec<Value> = std::mem::take(root["nodes"].as_array_mut().expect("nodes"))
        .into_iter()
        .zip(&keep)
        .filter_map(|(node, &k)| k.then_some(node))
        .collect();
    for node in &mut kept_nodes {
        if let Some(children) = node["children"].as_array_mut() {
            children.iter_mut().for_each(|c| renumber(c, &nodes));
        }
    }
    root["nodes"] = Value::Array(kept_nodes);
    for scene in root["scenes"].as_array_mut().into_iter().flatten() {
        for n in scene["nodes"].as_array_mut().into_iter().flatten() {
            renumber(n, &nodes);
        }
    }
    for skin in root
        .get_mut("skins")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
    {
        for j in skin["joints"].as_array_mut().into_iter().flatten() {
            renumber(j, &nodes);
        }
        if skin.get("skeleton").is_some() {
            renumber(&mut skin["skeleton"], &nodes);
        }
    }
    for animation in root
        .get_mut("animations")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
    {
        for channel in animation["channels"].as_array_mut().into_iter().flatten() {
            if channel["target"].get("node").is_some() {
                renumber(&mut channel["target"]["node"], &nodes);
            }
        }
    }
    // Meshes.
    let mut held = vec![false; array(root, "meshes").len()];
    for node in array(root, "nodes") {
        if let Some(m) = index(node, "mesh").filter(|&m| m < held.len()) {
            held[m] = true;
        }
    }
    let meshes = renumbered(&held);
    let kept_meshes: Vec<Value> = std::mem::take(root["meshes"].as_array_mut().expect("meshes"))
        .into_iter()
        .zip(&held)
        .filter_map(|(mesh, &k)| k.then_some(mesh))
        .collect();
    root["meshes"] = Value::Array(kept_meshes);
    for node in root["nodes"].as_array_mut().into_iter().flatten() {
        if node.get("mesh").is_some() {
            renumber(&mut node["mesh"], &meshes);
        }
    }
    // Accessors: every place that names one, read, then renumbered.
    let places = |root: &mut Value, f: &mut dyn FnMut(&mut Value)| {
        for mesh in root
            .get_mut("meshes")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            for prim in mesh
                .get_mut("primitives")
                .and_then(Value::as_array_mut)
                .into_iter()
                .flatten()
            {
                if let Some(i) = prim.get_mut("indices") {
                    f(i);
                }
                let targets = prim
                    .get_mut("targets")
                    .and_then(Value::as_array_mut)
                    .map(|t| t.iter_mut().collect::<Vec<_>>())
                    .unwrap_or_default();
                for set in targets {
                    set.as_object_mut()
                        .into_iter()
                        .flatten()
                        .for_each(|(_, a)| f(a));
                }
                if let Some(set) = prim.get_mut("attributes").and_then(Value::as_object_mut) {
                    set.iter_mut().for_each(|(_, a)| f(a));
                }
            }
        }
        for skin in root
            .get_mut("skins")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            if let Some(a) = skin.get_mut("inverseBindMatrices") {
                f(a);
            }
        }
        for animation in root
            .get_mut("animations")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            for sampler in animation
                .get_mut("samplers")
                .and_then(Value::as_array_mut)
                .into_iter()
                .flatten()
            {
                for key in ["input", "output"] {
                    if let Some(a) = sampler.get_mut(key) {
                        f(a);
                    }
                }
            }
        }
        for node in root
            .get_mut("nodes")
            .and_then(Value::as_array_mut)
            .into_iter()
            .flatten()
        {
            let instancing = node
                .get_mut("extensions")
                .and_then(|e| e.get_mut("EXT_mesh_gpu_instancing"))
                .and_then(|e| e.get_mut("attributes"))
                .and_then(Value::as_object_mut);
            instancing.into_iter().flatten().for_each(|(_, a)| f(a));
        }
    };
    let mut read = vec![false; array(root, "accessors").len()];
    places(root, &mut |v| {
        if let Some(a) = v.as_u64().and_then(|a| read.get_mut(a as usize)) {
            *a = true;
        }
    });
    let accessors = renumbered(&read);
    places(root, &mut |v| renumber(v, &accessors));
    let kept: Vec<Value> = root
        .get_mut("accessors")
        .and_then(Value::as_array_mut)
        .map(std::mem::take)
        .unwrap_or_default()
        .into_iter()
        .zip(&read)
        .filter_map(|(a, &k)| k.then_some(a))
        .collect();
    root["accessors"] = Value::Array(kept);
}

/// External images embedded in the binary chunk (the copy lives in the cache, where the
/// files beside the model are not); a missing one made a white pixel, with a warning.
fn embed_images(
    root: &mut Value,
    views: &mut Vec<View>,
    base: &Path,
    out: &mut Unpacked,
) -> Result<(), String> {
    let Some(images) = root.get_mut("images").and_then(Value::as_array_mut) else {
        return Ok(());
    };
    for image in images.iter_mut() {
        let Some(uri) = image["uri"].as_str().map(str::to_owned) else {
            continue;
        };
        if uri.starts_with("data:") {
            continue;
        }
        let file = base.join(percent_decoded(&uri));
        out.uses.push(file.clone());
        let bytes = match std::fs::read(&file) {
            Ok(b) => b,
            Err(_) => {
                out.warnings.push(format!(
                    "texture `{uri}` is not there: the surfaces it paints show their base colour"
                ));
                white_png()
            }
        };
        let mime = if bytes.starts_with(&[0xFF, 0xD8]) {
            "image/jpeg"
        } else {
            "image/png"
        };
        views.push(View {
            json: json!({}),
            data: bytes,
        });
        let mut o = Map::new();
        o.insert("bufferView".into(), json!(views.len() - 1));
        o.insert("mimeType".into(), json!(mime));
        if let Some(name) = image.get("name") {
            o.insert("name".into(), name.clone());
        }
        *image = Value::Object(o);
    }
    Ok(())
}

fn white_png() -> Vec<u8> {
    let mut bytes = Vec::new();
    image::RgbaImage::from_pixel(1, 1, image::Rgba([255; 4]))
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .expect("a one-pixel PNG encodes");
    bytes
}

/// The packing extensions taken out of the lists, and every remaining `extensions` object
/// emptied of them.
fn strip_packing(root: &mut Value) {
    for key in ["extensionsUsed", "extensionsRequired"] {
        if let Some(list) = root.get_mut(key).and_then(Value::as_array_mut) {
            list.retain(|e| !e.as_str().is_some_and(|e| PACKING.contains(&e)));
            if list.is_empty() {
                root.as_object_mut().expect("root is an object").remove(key);
            }
        }
    }
}

/// The plain model: only the views still read, laid end to end in one binary chunk.
fn write(root: &mut Value, views: Vec<View>) -> Vec<u8> {
    let mut used = vec![false; views.len()];
    let mut mark = |v: &Value| {
        if let Some(i) = index(v, "bufferView").filter(|&i| i < used.len()) {
            used[i] = true;
        }
    };
    for a in array(root, "accessors") {
        mark(a);
        mark(&a["sparse"]["indices"]);
        mark(&a["sparse"]["values"]);
    }
    for i in array(root, "images") {
        mark(i);
    }
    let mut new_index = vec![usize::MAX; views.len()];
    let mut bin = Vec::new();
    let mut json_views = Vec::new();
    for (i, view) in views.into_iter().enumerate() {
        if !used[i] {
            continue;
        }
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let mut json = view.json;
        let o = json.as_object_mut().expect("a view is an object");
        o.insert("buffer".into(), json!(0));
        o.insert("byteOffset".into(), json!(bin.len()));
        o.insert("byteLength".into(), json!(view.data.len()));
        if o.get("extensions")
            .and_then(Value::as_object)
            .is_some_and(Map::is_empty)
        {
            o.remove("extensions");
        }
        bin.extend_from_slice(&view.data);
        new_index[i] = json_views.len();
        json_views.push(json);
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let renumber = |v: &mut Value| {
        if let Some(i) = index(v, "bufferView").filter(|&i| i < new_index.len()) {
            v["bufferView"] = json!(new_index[i]);
        }
    };
    if let Some(accessors) = root["accessors"].as_array_mut() {
        for a in accessors {
            renumber(a);
            if a.get("sparse").is_some() {
                renumber(&mut a["sparse"]["indices"]);
                renumber(&mut a["sparse"]["values"]);
            }
        }
    }
    if let Some(images) = root.get_mut("images").and_then(Value::as_array_mut) {
        images.iter_mut().for_each(renumber);
    }
    root["bufferViews"] = Value::Array(json_views);
    root["buffers"] = json!([{ "byteLength": bin.len() }]);
    super::gltf::container(root, &bin)
}
