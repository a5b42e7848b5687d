//! The broken models of the mutation corpus, made from the bundled hall by deterministic
//! mutations. Shared by the core's tests (Cupola's reader) and the app's (Bevy's loader, on
//! what Cupola's reader accepts): included by path, so it names only what both test crates
//! have (`super::root`, `cupola_core`, `serde_json`).

use super::root;
use cupola_core::generate::Rng;
use serde_json::Value;

/// The JSON and binary chunks of a `.glb`.
pub fn chunks(glb: &[u8]) -> (Value, Vec<u8>) {
    let json_len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let json: Value = serde_json::from_slice(&glb[20..20 + json_len]).unwrap();
    let bin_start = 20 + json_len + 8;
    (json, glb[bin_start..].to_vec())
}

/// A `.glb` from a JSON chunk and a binary chunk (padded as the format wants).
pub fn glb(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut j = serde_json::to_vec(json).unwrap();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let mut out = Vec::new();
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&((12 + 8 + j.len() + 8 + b.len()) as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    out.extend_from_slice(&(b.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&b);
    out
}

/// A change made to a model's JSON.
type Edit = Box<dyn Fn(&mut Value)>;

/// The mutated models: (what was done, the file's bytes).
pub fn model_cases() -> Vec<(String, Vec<u8>)> {
    let original = std::fs::read(root().join("assets/neoria/hall.glb")).unwrap();
    let (json, bin) = chunks(&original);
    let json_len = u32::from_le_bytes(original[12..16].try_into().unwrap()) as usize;
    let mut rng = Rng::new(0x6D_75_74);
    let mut cases = Vec::new();
    // Truncated anywhere: the header, the JSON, the binary chunk.
    for k in 0..50 {
        let at = match k {
            0..=5 => k * 3,
            6..=20 => 20 + (rng.unit() * json_len as f64) as usize,
            _ => (rng.unit() * original.len() as f64) as usize,
        };
        cases.push((format!("truncated at byte {at}"), original[..at].to_vec()));
    }
    // Bytes flipped in the JSON chunk and in the binary chunk.
    for k in 0..180 {
        let mut bytes = original.clone();
        let at = if k < 90 {
            20 + (rng.unit() * json_len as f64) as usize
        } else {
            20 + json_len + 8 + (rng.unit() * bin.len() as f64) as usize
        };
        let to = (rng.next_u64() & 0xFF) as u8;
        bytes[at] = to;
        cases.push((format!("byte {at} set to {to:#04x}"), bytes));
    }
    // Edits of the JSON: lying counts and sizes, offsets past the end, bad types, non-finite
    // bounds, references to nothing, files that are not there.
    let accessors = json["accessors"].as_array().map_or(0, Vec::len);
    let views = json["bufferViews"].as_array().map_or(0, Vec::len);
    let edits: Vec<(String, Edit)> = vec![
        (
            "every count × 1000".into(),
            Box::new(|j: &mut Value| {
                for a in j["accessors"].as_array_mut().unwrap() {
                    let c = a["count"].as_u64().unwrap();
                    a["count"] = (c * 1000).into();
                }
            }),
        ),
        (
            "a count of 4 G".into(),
            Box::new(|j: &mut Value| {
                j["accessors"][0]["count"] = u32::MAX.into();
            }),
        ),
        (
            "a buffer of 8 GB declared".into(),
            Box::new(|j: &mut Value| {
                j["buffers"][0]["byteLength"] = (8u64 << 30).into();
            }),
        ),
        (
            "every view 4 GB long".into(),
            Box::new(|j: &mut Value| {
                for v in j["bufferViews"].as_array_mut().unwrap() {
                    v["byteLength"] = u32::MAX.into();
                }
            }),
        ),
        (
            "views past the buffer's end".into(),
            Box::new(|j: &mut Value| {
                for v in j["bufferViews"].as_array_mut().unwrap() {
                    v["byteOffset"] = (1u64 << 31).into();
                }
            }),
        ),
        (
            "accessor offsets past their views".into(),
            Box::new(|j: &mut Value| {
                for a in j["accessors"].as_array_mut().unwrap() {
                    a["byteOffset"] = 1_000_000_000.into();
                }
            }),
        ),
        (
            "float components read as bytes".into(),
            Box::new(|j: &mut Value| {
                for a in j["accessors"].as_array_mut().unwrap() {
                    a["componentType"] = 5121.into();
                }
            }),
        ),
        (
            "an unknown component type".into(),
            Box::new(|j: &mut Value| {
                j["accessors"][0]["componentType"] = 9999.into();
            }),
        ),
        (
            "NaN and infinite bounds".into(),
            Box::new(|j: &mut Value| {
                for a in j["accessors"].as_array_mut().unwrap() {
                    a["min"] = serde_json::json!([f64::MAX, -1e308, 0]);
                }
            }),
        ),
        (
            "accessors that point at no view".into(),
            Box::new(|j: &mut Value| {
                for a in j["accessors"].as_array_mut().unwrap() {
                    a["bufferView"] = 10_000.into();
                }
            }),
        ),
        (
            "meshes that point at no accessor".into(),
            Box::new(|j: &mut Value| {
                for m in j["meshes"].as_array_mut().unwrap() {
                    for p in m["primitives"].as_array_mut().unwrap() {
                        p["indices"] = 10_000.into();
                    }
                }
            }),
        ),
        (
            "nodes that point at no mesh".into(),
            Box::new(|j: &mut Value| {
                for n in j["nodes"].as_array_mut().unwrap() {
                    if n.get("mesh").is_some() {
                        n["mesh"] = 10_000.into();
                    }
                }
            }),
        ),
        (
            "a node its own child".into(),
            Box::new(|j: &mut Value| {
                j["nodes"][0]["children"] = serde_json::json!([0]);
            }),
        ),
        (
            "the buffer in a missing file".into(),
            Box::new(|j: &mut Value| {
                j["buffers"][0]["uri"] = "missing.bin".into();
            }),
        ),
        (
            "images in missing files".into(),
            Box::new(|j: &mut Value| {
                if let Some(images) = j["images"].as_array_mut() {
                    for i in images {
                        *i = serde_json::json!({"uri": "missing.png"});
                    }
                }
            }),
        ),
        (
            "no scenes at all".into(),
            Box::new(|j: &mut Value| {
                j.as_object_mut().unwrap().remove("scenes");
                j.as_object_mut().unwrap().remove("scene");
            }),
        ),
        (
            "a strided view shorter than its stride".into(),
            Box::new(|j: &mut Value| {
                for v in j["bufferViews"].as_array_mut().unwrap() {
                    v["byteStride"] = 252.into();
                }
            }),
        ),
    ];
    for (what, edit) in edits {
        let mut j = json.clone();
        edit(&mut j);
        cases.push((what, glb(&j, &bin)));
    }
    // One accessor or view at a time given a lying count, a huge offset or length.
    for k in 0..accessors.min(12) {
        let mut j = json.clone();
        let c = j["accessors"][k]["count"].as_u64().unwrap();
        j["accessors"][k]["count"] = (c + 1 + (rng.next_u64() % 1_000_000)).into();
        cases.push((format!("accessor {k} counts past its data"), glb(&j, &bin)));
    }
    for k in 0..views.min(12) {
        let mut j = json.clone();
        j["bufferViews"][k]["byteLength"] = (bin.len() as u64 * 3).into();
        cases.push((format!("view {k} longer than the buffer"), glb(&j, &bin)));
    }
    // Indices out of range, and NaN and infinite positions, written into the binary chunk.
    for (k, value) in [u32::MAX, 1 << 30].into_iter().enumerate() {
        let mut b = bin.clone();
        // The first index accessor's first element.
        let index_view = json["meshes"][0]["primitives"][0]["indices"]
            .as_u64()
            .and_then(|a| json["accessors"][a as usize]["bufferView"].as_u64())
            .unwrap_or(0) as usize;
        let at = json["bufferViews"][index_view]["byteOffset"]
            .as_u64()
            .unwrap_or(0) as usize;
        b[at..at + 4].copy_from_slice(&value.to_le_bytes());
        cases.push((format!("index {k} set to {value}"), glb(&json, &b)));
    }
    for (name, value) in [
        ("NaN", f32::NAN),
        ("∞", f32::INFINITY),
        ("−∞", f32::NEG_INFINITY),
    ] {
        let mut b = bin.clone();
        let position = json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
            .as_u64()
            .unwrap() as usize;
        let view = json["accessors"][position]["bufferView"].as_u64().unwrap() as usize;
        let at = json["bufferViews"][view]["byteOffset"]
            .as_u64()
            .unwrap_or(0) as usize
            + 4;
        b[at..at + 4].copy_from_slice(&value.to_le_bytes());
        cases.push((format!("a position set to {name}"), glb(&json, &b)));
    }
    cases
}
