//! `cupola generate`: the bundled demo monuments, rebuilt deterministically.
//!
//! No real scan ships with Cupola, so the demos are synthetic with known ground truth; the
//! same code paths load a user's real glTF and survey files. [`outputs`] is a pure function
//! from nothing to the exact bytes of every file, so tests can check that the committed
//! assets are current and that generation is reproducible byte for byte.

pub mod arsenal;
pub mod dome;
pub(crate) mod lit_room;
pub(crate) mod rng;
pub(crate) mod surface;
pub(crate) mod texture;

pub use lit_room::{LitRoom, ROOM_ORIGIN};
pub use rng::Rng;
pub use surface::TEXTURE_TILE_M;

use crate::georef::{Enh, Georef};
use crate::io::gltf::{self, Document, Image, Material, Node};
use std::path::{Path, PathBuf};

/// The georeference of the arsenal demo: GGRS87 / Greek Grid, the floor 0.6 m above sea level.
pub fn neoria_georef() -> Georef {
    Georef {
        crs: "GGRS87 / Greek Grid (EPSG:2100)".to_owned(),
        origin: Enh::new(502_130.0, 3_929_240.0, 0.6),
    }
}

/// One generated file: its path relative to the repository root and its bytes.
pub struct Output {
    pub path: PathBuf,
    pub bytes: Vec<u8>,
}

/// Every demo file, computed in memory. `step` is told what is being made.
pub fn outputs(step: &mut dyn FnMut(usize, &str)) -> Vec<Output> {
    let dir = PathBuf::from("assets/neoria");
    let mut out = Vec::new();
    step(0, "ashlar texture");
    let (ashlar_c, ashlar_n) = texture::render(&texture::ashlar());
    step(1, "paving texture");
    let (paving_c, paving_n) = texture::render(&texture::paving());
    for (name, img) in [
        ("ashlar_color.png", &ashlar_c),
        ("ashlar_normal.png", &ashlar_n),
        ("paving_color.png", &paving_c),
        ("paving_normal.png", &paving_n),
    ] {
        out.push(Output {
            path: dir.join(name),
            bytes: crate::raster::png::encode_rgb(img),
        });
    }
    let spec = arsenal::HallSpec::default();
    step(2, "survey");
    let survey_csv =
        crate::survey::points::to_csv(&arsenal::survey_points(&spec, &neoria_georef()));
    // The model is reconstructed from the survey as written, so `cupola reconstruct` on the
    // shipped file rebuilds exactly the shipped fabric.
    let survey = crate::survey::points::parse_csv(&survey_csv, Path::new("survey.csv"))
        .expect("the generated survey reads back");
    step(3, "hall model, reconstructed from the survey");
    let (parts, _) = arsenal::model(&spec, &survey, &neoria_georef())
        .expect("the generated survey reconstructs");
    out.push(Output {
        path: dir.join("hall.glb"),
        bytes: gltf::write_glb(&hall_document(parts, true)),
    });
    step(4, "hall ground truth");
    out.push(Output {
        path: dir.join("hall_truth.glb"),
        bytes: gltf::write_glb(&hall_document(
            arsenal::build(&spec, arsenal::TRUTH_DETAIL),
            false,
        )),
    });
    out.push(Output {
        path: dir.join("survey.csv"),
        bytes: survey_csv.into_bytes(),
    });
    step(5, "dome fresco");
    let dome_spec = dome::DomeSpec::default();
    let pisa = PathBuf::from("assets/pisa");
    out.push(Output {
        path: pisa.join("dome_survey.csv"),
        bytes: crate::survey::points::to_csv(&dome::survey(
            &dome_spec,
            &pisa_georef(),
            DOME_SURVEY_AROUND,
            DOME_SURVEY_RINGS,
            0.003,
            0xD0_5E,
        ))
        .into_bytes(),
    });
    out.push(Output {
        path: pisa.join("fresco.png"),
        bytes: crate::raster::png::encode_rgb(&dome::fresco(&dome_spec, FRESCO_PX)),
    });
    for (i, (variant, name)) in [
        (dome::Variant::Quads, "dome_quads.glb"),
        (dome::Variant::Irregular, "dome_irregular.glb"),
        (dome::Variant::Noisy, "dome_noisy.glb"),
    ]
    .into_iter()
    .enumerate()
    {
        step(6 + i, name);
        out.push(Output {
            path: pisa.join(name),
            bytes: gltf::write_glb(&dome_document(&dome_spec, variant)),
        });
    }
    step(STEPS, "done");
    out
}

/// The surveyed dome demo: points round each ring (about one a metre at the impost, which
/// the oval's tight end arcs need) and rings above the impost (about one a metre).
pub const DOME_SURVEY_AROUND: usize = 48;
pub const DOME_SURVEY_RINGS: usize = 12;

/// Width of the dome's fresco texture, pixels.
pub const FRESCO_PX: u32 = 4096;

/// Number of steps [`outputs`] reports.
pub const STEPS: usize = 9;

/// The georeference of the dome demo: ETRS89 / UTM 32N, about the crossing of Pisa Cathedral.
pub fn pisa_georef() -> Georef {
    Georef {
        crs: "ETRS89 / UTM zone 32N (EPSG:25832)".to_owned(),
        origin: Enh::new(612_560.0, 4_843_830.0, 3.0),
    }
}

/// One variant of the dome with its drum and floor.
fn dome_document(spec: &dome::DomeSpec, variant: dome::Variant) -> Document {
    let (drum, floor) = dome::drum_and_floor(spec);
    Document {
        root_name: "pisa_dome".into(),
        nodes: vec![
            Node {
                name: "dome_intrados".into(),
                mesh: dome::shell(spec, variant),
                material: 0,
                colors: Vec::new(),
            },
            Node {
                name: "drum".into(),
                mesh: drum,
                material: 1,
                colors: Vec::new(),
            },
            Node {
                name: "floor".into(),
                mesh: floor,
                material: 2,
                colors: Vec::new(),
            },
        ],
        materials: vec![
            // The fresco is seen from inside and the shell has no thickness: both faces show.
            Material::matte("fresco", [1.0; 4], Some(0), true),
            Material::matte("drum", [0.80, 0.76, 0.68, 1.0], None, true),
            Material::matte("floor", [0.55, 0.52, 0.48, 1.0], None, false),
        ],
        images: vec![Image::Uri("fresco.png".into())],
    }
}

/// The hall's parts as a glTF document; the ground truth keeps positions only.
fn hall_document(parts: Vec<surface::Part>, textured: bool) -> Document {
    let material = |name: &str, base: [f32; 4], rough: f32, tex: Option<(usize, usize)>| Material {
        name: name.to_owned(),
        base_color: base,
        metallic: 0.0,
        roughness: rough,
        base_color_texture: tex.map(|t| t.0),
        normal_texture: tex.map(|t| t.1),
        double_sided: false,
        emissive: [0.0; 3],
    };
    let (stone, paving) = if textured {
        (Some((0, 1)), Some((2, 3)))
    } else {
        (None, None)
    };
    let materials = vec![
        material(arsenal::MATERIALS[0], [1.0, 1.0, 1.0, 1.0], 0.85, stone),
        material(arsenal::MATERIALS[1], [1.0, 1.0, 1.0, 1.0], 0.9, paving),
        material(arsenal::MATERIALS[2], [0.62, 0.62, 0.60, 1.0], 0.95, None),
        material(arsenal::MATERIALS[3], [0.06, 0.20, 0.30, 1.0], 0.12, None),
        // New masonry: the same stone, a shade fresher than the old.
        material(arsenal::MATERIALS[4], [1.0, 0.97, 0.92, 1.0], 0.8, stone),
        material(arsenal::MATERIALS[5], [0.42, 0.27, 0.15, 1.0], 0.7, None),
    ];
    let images = if textured {
        [
            "ashlar_color.png",
            "ashlar_normal.png",
            "paving_color.png",
            "paving_normal.png",
        ]
        .map(|s| Image::Uri(s.to_owned()))
        .to_vec()
    } else {
        Vec::new()
    };
    let nodes = parts
        .into_iter()
        // The truth is the built fabric and its quay; the sea is scenery.
        .filter(|p| textured || p.name != "sea")
        .map(|p| {
            let mut mesh = p.mesh;
            if !textured {
                mesh.normals.clear();
                mesh.uv0.clear();
                mesh.uv1.clear();
            }
            Node {
                name: p.name,
                mesh,
                material: p.material,
                colors: Vec::new(),
            }
        })
        .collect();
    Document {
        root_name: if textured {
            "neoria_hall".into()
        } else {
            "neoria_hall_truth".into()
        },
        nodes,
        materials,
        images,
    }
}

/// Writes every demo file under `root` (atomically); returns the paths. `step(done, what)` is
/// told each step as it starts, out of [`STEPS`], for a progress bar.
pub fn write_all(root: &Path, step: &mut dyn FnMut(usize, &str)) -> std::io::Result<Vec<PathBuf>> {
    let files = outputs(step);
    let mut written = Vec::new();
    for f in files {
        let path = root.join(&f.path);
        crate::io::atomic::write_atomic(&path, &f.bytes)?;
        written.push(path);
    }
    Ok(written)
}
