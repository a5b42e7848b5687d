//! Scene files: a monument, where it stands, and how to look at it.
//!
//! A scene file (`scenes/*.ron`, RON via serde) names the models (glTF 2.0 files placed in the
//! scene's CRS), the georeference, the viewpoints, the spawn viewpoint, the hotspots (today's
//! nodes and each proposed restoration's: those start hidden, see
//! [`crate::restoration::hotspots`]), the guided tour, the survey point file, the sun, the dome
//! to analyse and the baked lighting (see [`crate::lighting::presets`]). Paths are relative to
//! the scene file; optional fields are written bare (`spawn: "entrance"`, not
//! `Some("entrance")`) and a field the schema does not know is an error.
//!
//! Use: [`load`] reads, parses and validates a `.ron` file in one go, and reads the survey's
//! points with it; [`scene_for_path`] takes a `.ron` file or a bare glTF model, around which
//! it makes a default scene ([`SceneDef::for_model`]); [`parse`] parses text alone, without
//! touching the disk or checking references. A loaded [`SceneDef`] resolves its paths
//! ([`SceneDef::resolve`]) and places its models in the local frame
//! ([`SceneDef::placement`], [`SceneDef::placed_model`]). Every error names the file, line,
//! column and field:
//!
//! ```text
//! scenes/neoria.ron:12:20: field `viewpoints[1].eye.n`: expected a finite number, found NaN
//! ```
//!
//! Example:
//! ```ron
//! (
//!     name: "Neoria arsenal hall",
//!     georeference: (crs: "GGRS87 / Greek Grid", origin: (e: 502000.0, n: 3929000.0, h: 2.0)),
//!     models: [(path: "../assets/neoria/hall.glb")],
//!     viewpoints: [(name: "entrance", eye: (e: 502000.0, n: 3928998.0, h: 3.7),
//!                   target: (e: 502000.0, n: 3929020.0, h: 5.0))],
//!     spawn: "entrance",
//! )
//! ```
//!
//! Limits: loading stops at the first fault, so a file with several is mended one at a time.
//! The faults found after parsing (a name given twice, a node no model has, …) are located by
//! searching the text for the field's key and value: best effort, and without a value to look
//! for the place shown is where the key is first written, which may be in another entry.
//! Validation reads every model in full through Cupola's reader, so loading a scene costs a
//! read of each of its models. The fields that are not in the file ([`SceneDef::base_dir`],
//! [`SceneDef::warnings`], [`SurveyDef::points`]) are not written when a scene is serialised.

mod validate;

use crate::georef::{Enh, Georef, finite};
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};
use validate::{locate, validate};

/// A validated scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneDef {
    /// Name shown to users.
    pub name: String,
    pub georeference: Georef,
    /// At least one model.
    pub models: Vec<ModelDef>,
    #[serde(default)]
    pub viewpoints: Vec<Viewpoint>,
    /// The viewpoint the walkthrough starts at; the first viewpoint when absent.
    #[serde(default)]
    pub spawn: Option<String>,
    /// Places where today's fabric and proposed restorations are shown in turn.
    #[serde(default)]
    pub hotspots: Vec<crate::restoration::hotspots::Hotspot>,
    /// The guided presentation: viewpoints and hotspot states in order, with captions.
    #[serde(default)]
    pub tour: Vec<crate::restoration::hotspots::TourStop>,
    #[serde(default)]
    pub survey: Option<SurveyDef>,
    #[serde(default)]
    pub sun: Sun,
    /// The frescoed dome to analyse, when the scene has one.
    #[serde(default)]
    pub dome: Option<DomeDef>,
    /// A painted surface to develop — a vault, a wall, or a dome other than the one analysed
    /// in the walkthrough: `cupola develop SCENE` develops it (the dome when absent).
    #[serde(default)]
    pub develop: Option<DomeDef>,
    /// Baked lighting: the site and the presets (see [`crate::lighting::presets`]).
    #[serde(default)]
    pub lighting: Option<crate::lighting::presets::LightingDef>,
    /// The directory relative paths are resolved against (the scene file's); not in the file.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// What loading found that a user can live with (an empty survey, …), each naming its
    /// file; the CLI prints them and the app shows them in its status bar. Not in the file.
    #[serde(skip)]
    pub warnings: Vec<String>,
}

/// One model placed in the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelDef {
    /// Path of the `.glb`, `.gltf`, `.obj` or `.ply` file, relative to the scene file.
    pub path: PathBuf,
    /// How an OBJ's or PLY's coordinates are laid out (`Crs`, `ZUp`, `YUp`); read from the
    /// file when absent ([`crate::io::model::detect`]). A model in CRS coordinates is placed
    /// by them: it takes no `position`, `heading_deg` or `scale`.
    #[serde(default)]
    pub coordinates: Option<crate::io::model::Coordinates>,
    /// CRS position of the model's own origin; the scene's origin when absent.
    #[serde(default)]
    pub position: Option<Enh>,
    /// Rotation about the vertical, degrees, clockwise from north as surveyors count.
    #[serde(default, deserialize_with = "finite")]
    pub heading_deg: f64,
    #[serde(default = "one", deserialize_with = "positive")]
    pub scale: f64,
}

/// A named place to look from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Viewpoint {
    pub name: String,
    pub eye: Enh,
    pub target: Enh,
}

/// A dome of the scene: its intrados node, segmented as soon as the scene is in place; or
/// the painted surface the scene offers for development.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomeDef {
    /// The glTF node of the intrados (the frescoed surface).
    pub node: String,
    /// Drawing scale denominator N (1:N) of the development.
    #[serde(default = "default_dome_scale")]
    pub scale: f64,
}

fn default_dome_scale() -> f64 {
    100.0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurveyDef {
    /// CSV file `id,E,N,H,code` (see [`crate::survey`]).
    pub file: PathBuf,
    /// Stated accuracy of a survey point, millimetres.
    #[serde(deserialize_with = "positive")]
    pub accuracy_mm: f64,
    /// The points, read from `file` by [`load`]; not in the scene file.
    #[serde(skip)]
    pub points: Vec<crate::survey::points::SurveyPoint>,
}

/// The sun, for the walkthrough's direct light until baked lighting replaces it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sun {
    /// Degrees clockwise from north.
    #[serde(deserialize_with = "finite")]
    pub azimuth_deg: f64,
    /// Degrees above the horizon.
    #[serde(deserialize_with = "finite")]
    pub elevation_deg: f64,
    /// Illuminance on a surface facing the sun, lux.
    #[serde(deserialize_with = "positive")]
    pub illuminance_lux: f64,
}

impl Default for Sun {
    fn default() -> Self {
        Sun {
            azimuth_deg: 200.0,
            elevation_deg: 45.0,
            illuminance_lux: 20_000.0,
        }
    }
}

fn one() -> f64 {
    1.0
}

fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = finite(d)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "expected a positive number, found {v}"
        )))
    }
}

/// A scene file that cannot be used: where, which field, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneError {
    pub file: PathBuf,
    /// 1-based line and column; `None` when the fault is not at one place (e.g. unreadable file).
    pub position: Option<(usize, usize)>,
    /// Dotted path of the field, e.g. `viewpoints[1].eye.n`; empty for the whole file.
    pub field: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((l, c)) = self.position {
            write!(f, ":{l}:{c}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": field `{}`", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}

impl SceneDef {
    /// Where the scene puts model `m`, in the local frame: scaled, turned by its heading
    /// (clockwise from north, so negative about +Y) and moved to its position.
    pub fn placement(&self, m: &ModelDef) -> glam::Mat4 {
        glam::Mat4::from_scale_rotation_translation(
            glam::Vec3::splat(m.scale as f32),
            glam::Quat::from_rotation_y(-(m.heading_deg.to_radians() as f32)),
            m.position
                .map_or(glam::Vec3::ZERO, |p| self.georeference.to_local(p)),
        )
    }

    /// The glTF file every door reads for model `m`: the file itself, or an OBJ or PLY
    /// converted into the model cache in the scene's frame ([`crate::io::model`]). Errors
    /// name the model's file.
    pub fn model_file(&self, m: &ModelDef) -> Result<PathBuf, String> {
        let path = self.resolve(&m.path);
        crate::io::model::glb_for(&path, m.coordinates, self.georeference.origin)
            .map(|c| c.glb)
            .map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Whether model `m` is a point cloud ([`crate::io::cloud::is_cloud`]): drawn and picked
    /// as points ([`Self::placed_cloud`]), with no surface to bake, cut or develop.
    pub fn is_cloud(&self, m: &ModelDef) -> bool {
        crate::io::cloud::is_cloud(&self.resolve(&m.path))
    }

    /// The models that are surfaces, not point clouds: what is baked, lit by the lamps it
    /// brings, and measured against.
    pub fn surface_models(&self) -> impl Iterator<Item = &ModelDef> {
        self.models.iter().filter(|m| !self.is_cloud(m))
    }

    /// Point cloud `m` read and placed in the scene's frame, ready for the walkthrough. Errors
    /// name the file.
    pub fn placed_cloud(&self, m: &ModelDef) -> Result<crate::visit::ScanPoints, String> {
        use crate::io::model::{Coordinates, detect_bounds};
        let path = self.resolve(&m.path);
        let at = |e: String| format!("{}: {e}", path.display());
        let cloud = crate::io::cloud::read(&path).map_err(at)?;
        let coordinates = m.coordinates.unwrap_or_else(|| {
            let (lo, hi) = cloud.points.iter().fold(
                (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY),
                |(lo, hi), p| (lo.min(*p), hi.max(*p)),
            );
            detect_bounds(lo, hi)
        });
        let placement = self.placement(m);
        if coordinates == Coordinates::Crs && placement != glam::Mat4::IDENTITY {
            return Err(at(
                "a cloud in CRS coordinates is placed by them: remove its \
                 `position`, `heading_deg` and `scale`"
                    .into(),
            ));
        }
        Ok(crate::visit::ScanPoints::prepare(
            cloud,
            m.path.clone(),
            coordinates,
            &self.georeference,
            placement,
        ))
    }

    /// Every mesh of model `m`, named by its node, placed as the scene places it.
    pub fn placed_model(&self, m: &ModelDef) -> Result<Vec<crate::io::gltf::NamedMesh>, String> {
        let path = self.model_file(m)?;
        let placed = self.placement(m);
        Ok(crate::io::gltf::read_meshes(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .into_iter()
            .map(|named| crate::io::gltf::NamedMesh {
                mesh: named.mesh.transformed(&placed),
                name: named.name,
            })
            .collect())
    }

    /// Resolves a path from the scene file against the scene's directory.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_owned()
        } else {
            self.base_dir.join(p)
        }
    }

    /// The spawn viewpoint, if the scene has any viewpoint.
    pub fn spawn_viewpoint(&self) -> Option<&Viewpoint> {
        match &self.spawn {
            Some(name) => self.viewpoint(name),
            None => self.viewpoints.first(),
        }
    }

    pub fn viewpoint(&self, name: &str) -> Option<&Viewpoint> {
        self.viewpoints.iter().find(|v| v.name == name)
    }

    /// The glTF nodes hidden at start: the proposed restorations of every hotspot.
    pub fn hidden_at_start(&self) -> std::collections::BTreeSet<String> {
        crate::restoration::hotspots::hidden_at_start(&self.hotspots)
    }

    pub fn hotspot(&self, id: &str) -> Option<&crate::restoration::hotspots::Hotspot> {
        self.hotspots.iter().find(|h| h.id == id)
    }

    /// A default scene around a user's own glTF model: no CRS, no viewpoints (the app frames
    /// the model once it is loaded).
    pub fn for_model(model: &Path) -> SceneDef {
        let abs = std::path::absolute(model).unwrap_or_else(|_| model.to_owned());
        SceneDef {
            name: model
                .file_name()
                .map_or_else(|| "model".to_owned(), |n| n.to_string_lossy().into_owned()),
            georeference: Georef::local(),
            models: vec![ModelDef {
                path: abs.clone(),
                coordinates: None,
                position: None,
                heading_deg: 0.0,
                scale: 1.0,
            }],
            viewpoints: Vec::new(),
            spawn: None,
            hotspots: Vec::new(),
            tour: Vec::new(),
            dome: None,
            develop: None,
            lighting: None,
            survey: None,
            sun: Sun::default(),
            base_dir: abs.parent().map(Path::to_owned).unwrap_or_default(),
            warnings: Vec::new(),
        }
    }
}

/// Reads, parses and validates a scene file.
pub fn load(path: &Path) -> Result<SceneDef, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.to_owned(),
        position: None,
        field: String::new(),
        message: format!("cannot read the scene file: {e}"),
    })?;
    let mut scene = parse(&text, path)?;
    scene.base_dir = path.parent().map(Path::to_owned).unwrap_or_default();
    scene.warnings = validate(&scene, &text, path)?;
    // The survey is read once, here, and travels with the scene.
    let survey_path = scene
        .survey
        .as_ref()
        .map(|s| (scene.resolve(&s.file), s.file.clone()));
    if let (Some(survey), Some((resolved, written))) = (scene.survey.as_mut(), survey_path) {
        survey.points = crate::survey::points::read_csv(&resolved).map_err(|e| SceneError {
            file: path.to_owned(),
            position: locate(&text, "survey.file", Some(&written.to_string_lossy())),
            field: "survey.file".into(),
            message: e.to_string(),
        })?;
        if survey.points.is_empty() {
            scene.warnings.push(format!(
                "{}: the survey holds no points (a header and no rows)",
                resolved.display()
            ));
        }
    }
    Ok(scene)
}

/// Parses scene text; `file` names the source in errors. Does not touch the disk.
pub fn parse(text: &str, file: &Path) -> Result<SceneDef, SceneError> {
    let err = |pos: ron::error::Position, field: String, message: String| SceneError {
        file: file.to_owned(),
        position: Some((pos.line, pos.col)),
        field,
        message,
    };
    // Optional fields are written bare (`spawn: "entrance"`, not `Some("entrance")`).
    let options =
        ron::Options::default().with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
    let mut de = ron::Deserializer::from_str_with_options(text, &options)
        .map_err(|e| err(e.span.start, String::new(), e.code.to_string()))?;
    let parsed: Result<SceneDef, _> = serde_path_to_error::deserialize(&mut de);
    match parsed {
        Ok(scene) => {
            de.end().map_err(|e| {
                let spanned = de.span_error(e);
                err(spanned.span.start, String::new(), spanned.code.to_string())
            })?;
            Ok(scene)
        }
        Err(e) => {
            let field = e.path().to_string();
            // A key that could not be read at all shows as `?`: the field is the one above.
            let field = field.trim_end_matches(".?");
            let field = if field == "." || field == "?" {
                String::new()
            } else {
                field.to_owned()
            };
            let spanned = de.span_error(e.into_inner());
            let said = spanned.code.to_string();
            // RON's words name its grammar; say first what the field takes, in the user's.
            let message = match expected_form(&field) {
                Some(form) if !said.starts_with("expected a") => {
                    format!("expected {form} ({said})")
                }
                _ => said,
            };
            Err(err(spanned.span.start, field, message))
        }
    }
}

/// What a scene field takes, in one line, by its name (the last part of its path): the form
/// a parse error names when the text there is not of it.
pub fn expected_form(field: &str) -> Option<&'static str> {
    let leaf = field
        .rsplit('.')
        .next()
        .unwrap_or(field)
        .split('[')
        .next()
        .unwrap_or("");
    Some(match leaf {
        "origin" | "position" | "eye" | "target" => {
            "a point in the scene's CRS, in metres: `(e: 502130.0, n: 3929240.0, h: 0.6)`"
        }
        "georeference" => {
            "`(crs: \"GGRS87 / Greek Grid (EPSG:2100)\", origin: (e: …, n: …, h: …))`"
        }
        "path" | "file" => {
            "a file path in quotes, relative to the scene file: `\"../assets/neoria/hall.glb\"`"
        }
        "models" => "a list of models: `[(path: \"…\"), …]`",
        "viewpoints" => {
            "a list of viewpoints: `[(name: \"…\", eye: (e: …, n: …, h: …), target: (e: …, n: …, h: …)), …]`"
        }
        "today" | "nodes" => "a list of node names in quotes: `[\"restoration_west_door\", …]`",
        "hotspots" => {
            "a list of hotspots: `[(id: \"…\", title: \"…\", anchor: (e: …, n: …, h: …), view: (eye: …, target: …), today: [\"…\"], alternatives: [(name: \"…\", nodes: [\"…\"])]), …]`"
        }
        "alternatives" => {
            "a list of alternatives: `[(name: \"Restored\", nodes: [\"…\"], presentation: AsBuilt), …]`"
        }
        "presentation" => "`Highlighted(colour: (0.9, 0.08, 0.05), opacity: 1.0)` or `AsBuilt`",
        "anchor" => "a point in the scene's CRS, in metres: `(e: 502130.0, n: 3929240.0, h: 0.6)`",
        "view" => "`(eye: (e: …, n: …, h: …), target: (e: …, n: …, h: …))`",
        "id" | "title" | "description" | "caption" | "hotspot" | "state" | "viewpoint" => {
            "text in quotes: `\"west_door\"`"
        }
        "tour" => {
            "a list of stops: `[(viewpoint: \"entrance\", caption: \"…\"), (hotspot: \"…\", state: \"…\", caption: \"…\"), …]`"
        }
        "heading_deg" | "azimuth_deg" | "elevation_deg" => "an angle in degrees: `90.0`",
        "scale" => "a positive number: `1.0`",
        "accuracy_mm" => "a positive number of millimetres: `5.0`",
        "illuminance_lux" => "a positive number of lux: `22000.0`",
        "name" | "spawn" | "node" | "crs" => "text in quotes: `\"entrance\"`",
        "survey" => "`(file: \"…csv\", accuracy_mm: 5.0)`",
        "sun" => "`(azimuth_deg: 235.0, elevation_deg: 38.0, illuminance_lux: 22000.0)`",
        "dome" | "develop" => "`(node: \"…\", scale: 100.0)`",
        _ => return None,
    })
}

/// A scene for a path: a `.ron` scene file, or a default scene around a model file.
/// Errors name the file and what is wrong with it.
pub fn scene_for_path(path: &Path) -> Result<SceneDef, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("ron") => load(path).map_err(|e| e.to_string()),
        Some("ply") if crate::io::cloud::is_cloud(path) => cloud_scene(path),
        Some("glb" | "gltf" | "obj" | "ply") => {
            use crate::io::model::{self, Coordinates, Kind};
            let at = |e: String| format!("{}: {e}", path.display());
            // A packed glTF is read through its plain copy, a scan through its conversion.
            let (converted, origin) = model::alone(path).map_err(at)?;
            let mut scene = SceneDef::for_model(path);
            if converted.coordinates == Coordinates::Crs {
                scene.georeference = Georef {
                    crs: "the model's own (E, N, H)".into(),
                    origin,
                };
            }
            if model::kind(path) != Some(Kind::Gltf) {
                scene.models[0].coordinates = Some(converted.coordinates);
            }
            let checked = model::check_converted(&converted).map_err(at)?;
            scene.warnings = checked.warnings.into_iter().map(at).collect();
            Ok(scene)
        }
        Some("las" | "laz" | "e57") => cloud_scene(path),
        _ => Err(format!(
            "{}: not a scene (.ron) or {}",
            path.display(),
            crate::io::model::FORMATS
        )),
    }
}

/// A scene around a point cloud opened alone: in its CRS when its coordinates are a CRS's,
/// about the middle of its plan and its lowest point (rounded to the metre).
fn cloud_scene(path: &Path) -> Result<SceneDef, String> {
    use crate::io::model::{self, Coordinates};
    let (lo, hi) =
        crate::io::cloud::bounds(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut scene = SceneDef::for_model(path);
    let coordinates = model::detect_bounds(lo, hi);
    if coordinates == Coordinates::Crs {
        let c = (lo + hi) / 2.0;
        scene.georeference = Georef {
            crs: "the cloud's own (E, N, H)".into(),
            origin: Enh::new(c.x.round(), c.y.round(), lo.z.round()),
        };
    }
    scene.models[0].coordinates = Some(coordinates);
    Ok(scene)
}
