//! Scenes are data: a monument, where it stands, and how to look at it.
//!
//! A scene file (`scenes/*.ron`, RON via serde) names the models (glTF 2.0 files placed in the
//! scene's CRS), the georeference, the viewpoints, the spawn viewpoint, the hotspots (today's
//! nodes and each proposed restoration's: those start hidden, see
//! [`crate::restoration::hotspots`]), the survey point file and the sun.
//! Paths are relative to the scene file. [`load`] parses and validates in one go and every
//! error names the file, line, column and field:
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

use crate::georef::{Enh, Georef, finite};
use crate::restoration::hotspots::Presentation;
use serde::{Deserialize, Deserializer, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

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

/// One glTF model placed in the scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelDef {
    /// Path of the `.glb` or `.gltf` file, relative to the scene file.
    pub path: PathBuf,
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

/// A dome of the scene: its intrados node, segmented as soon as the scene is in place.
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

    /// Every mesh of model `m`, named by its node, placed as the scene places it.
    pub fn placed_model(&self, m: &ModelDef) -> Result<Vec<crate::io::gltf::NamedMesh>, String> {
        let path = self.resolve(&m.path);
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
                position: None,
                heading_deg: 0.0,
                scale: 1.0,
            }],
            viewpoints: Vec::new(),
            spawn: None,
            hotspots: Vec::new(),
            tour: Vec::new(),
            dome: None,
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
        "dome" => "`(node: \"…\", scale: 100.0)`",
        _ => return None,
    })
}

/// Checks what the parser cannot: references between fields and to files, and every model
/// through Cupola's reader ([`crate::io::gltf::check_model`]). Returns the models' warnings.
fn validate(scene: &SceneDef, text: &str, file: &Path) -> Result<Vec<String>, SceneError> {
    let fail = |field: String, needle: Option<&str>, message: String| SceneError {
        file: file.to_owned(),
        position: locate(text, &field, needle),
        field,
        message,
    };
    if scene.models.is_empty() {
        return Err(fail("models".into(), None, "the scene has no model".into()));
    }
    let mut node_names = std::collections::BTreeSet::new();
    let mut warnings = Vec::new();
    for (i, m) in scene.models.iter().enumerate() {
        let path = scene.resolve(&m.path);
        let shown = m.path.to_string_lossy();
        let field = format!("models[{i}].path");
        let checked = crate::io::gltf::check_model(&path).map_err(|e| {
            fail(
                field.clone(),
                Some(&shown),
                format!("model `{}`: {e}", path.display()),
            )
        })?;
        warnings.extend(
            checked
                .warnings
                .into_iter()
                .map(|w| format!("{}: {w}", path.display())),
        );
        node_names.extend(checked.node_names);
    }
    let mut seen = std::collections::BTreeSet::new();
    for (i, v) in scene.viewpoints.iter().enumerate() {
        if !seen.insert(v.name.as_str()) {
            return Err(fail(
                format!("viewpoints[{i}].name"),
                Some(&v.name),
                format!("viewpoint `{}` is defined twice", v.name),
            ));
        }
        if (v.eye.to_dvec3() - v.target.to_dvec3()).length() < 1e-3 {
            return Err(fail(
                format!("viewpoints[{i}].target"),
                None,
                format!("viewpoint `{}` looks at its own eye point", v.name),
            ));
        }
    }
    if let Some(spawn) = &scene.spawn
        && scene.viewpoint(spawn).is_none()
    {
        let known: Vec<&str> = scene.viewpoints.iter().map(|v| v.name.as_str()).collect();
        return Err(fail(
            "spawn".into(),
            Some(spawn),
            format!(
                "no viewpoint is named `{spawn}` (the scene has: {})",
                known.join(", ")
            ),
        ));
    }
    if let Some(l) = &scene.lighting {
        let mut names = std::collections::BTreeSet::new();
        for (i, p) in l.presets.iter().enumerate() {
            if p.file_name().is_empty() || !names.insert(p.file_name()) {
                return Err(fail(
                    format!("lighting.presets[{i}].name"),
                    Some(&p.name),
                    format!("preset `{}` is unnamed or named twice", p.name),
                ));
            }
            p.sun_position(l.site)
                .map_err(|e| fail(format!("lighting.presets[{i}].sun"), None, e))?;
        }
        if !(l.texels_per_metre > 0.0 && l.texels_per_metre <= 200.0) {
            return Err(fail(
                "lighting.texels_per_metre".into(),
                None,
                format!(
                    "expected 0 < texels per metre ≤ 200, found {}",
                    l.texels_per_metre
                ),
            ));
        }
    }
    let mut ids = std::collections::BTreeSet::new();
    for (i, h) in scene.hotspots.iter().enumerate() {
        // Errors inside a hotspot are located from its id on: the offending value, else the
        // field's key, else the id.
        let fail_at = |field: String, needle: Option<&str>, message: String| {
            let start = text.find(&format!("\"{}\"", h.id)).unwrap_or(0);
            let rest = &text[start..];
            let at_offset = |offset: usize| {
                let before = &text[..offset];
                let line = before.matches('\n').count() + 1;
                (line, offset - before.rfind('\n').map_or(0, |p| p + 1) + 1)
            };
            let position = needle
                .and_then(|n| rest.find(&format!("\"{n}\"")).map(|p| at_offset(start + p)))
                .or_else(|| {
                    let before = &text[..start];
                    let (line0, col0) = (
                        before.matches('\n').count(),
                        start - before.rfind('\n').map_or(0, |p| p + 1),
                    );
                    locate(rest, &field, None)
                        .map(|(l, c)| (l + line0, if l == 1 { c + col0 } else { c }))
                })
                .or(Some(at_offset(start)));
            SceneError {
                file: file.to_owned(),
                position,
                field,
                message,
            }
        };
        if !ids.insert(h.id.as_str()) {
            return Err(fail(
                format!("hotspots[{i}].id"),
                Some(&h.id),
                format!("hotspot `{}` is defined twice", h.id),
            ));
        }
        if h.alternatives.is_empty() {
            return Err(fail_at(
                format!("hotspots[{i}].alternatives"),
                None,
                format!(
                    "hotspot `{}` has no alternative to compare with today",
                    h.id
                ),
            ));
        }
        let mut names = std::collections::BTreeSet::new();
        for (k, a) in h.alternatives.iter().enumerate() {
            if a.nodes.is_empty() {
                return Err(fail_at(
                    format!("hotspots[{i}].alternatives[{k}].nodes"),
                    None,
                    format!(
                        "alternative `{}` of hotspot `{}` names no node",
                        a.name, h.id
                    ),
                ));
            }
            if a.name
                .eq_ignore_ascii_case(crate::restoration::hotspots::TODAY)
                || !names.insert(a.name.to_lowercase())
            {
                return Err(fail_at(
                    format!("hotspots[{i}].alternatives[{k}].name"),
                    Some(&a.name),
                    format!(
                        "hotspot `{}` has two states named `{}` (`today` is always the first)",
                        h.id, a.name
                    ),
                ));
            }
            if let Presentation::Highlighted { colour, opacity } = a.presentation
                && !(colour.iter().all(|c| (0.0..=1.0).contains(c))
                    && opacity > 0.0
                    && opacity <= 1.0)
            {
                return Err(fail_at(
                    format!("hotspots[{i}].alternatives[{k}].presentation"),
                    None,
                    format!(
                        "a highlight takes colour channels in 0–1 and an opacity in (0, 1], not {colour:?} and {opacity}"
                    ),
                ));
            }
        }
        let unknown: Vec<&str> = h
            .nodes()
            .into_iter()
            .filter(|n| !node_names.contains(*n))
            .collect();
        if let Some(first) = unknown.first() {
            let quoted: Vec<String> = unknown.iter().map(|n| format!("`{n}`")).collect();
            return Err(fail_at(
                format!("hotspots[{i}]"),
                Some(first),
                format!(
                    "hotspot `{}` names {} that no model of the scene has: {}",
                    h.id,
                    if unknown.len() == 1 {
                        "a node"
                    } else {
                        "nodes"
                    },
                    quoted.join(", ")
                ),
            ));
        }
        if (h.view.eye.to_dvec3() - h.view.target.to_dvec3()).length() < 1e-3 {
            return Err(fail_at(
                format!("hotspots[{i}].view.target"),
                None,
                format!("hotspot `{}` looks at its own eye point", h.id),
            ));
        }
    }
    for (i, stop) in scene.tour.iter().enumerate() {
        let field = format!("tour[{i}]");
        match (&stop.viewpoint, &stop.hotspot) {
            (Some(v), None) => {
                if scene.viewpoint(v).is_none() {
                    return Err(fail(
                        format!("{field}.viewpoint"),
                        Some(v),
                        format!("tour stop {}: no viewpoint is named `{v}`", i + 1),
                    ));
                }
                if stop.state.is_some() {
                    return Err(fail(
                        format!("{field}.state"),
                        None,
                        format!(
                            "tour stop {}: a state belongs to a hotspot, not a viewpoint",
                            i + 1
                        ),
                    ));
                }
            }
            (None, Some(id)) => {
                let Some(h) = scene.hotspot(id) else {
                    let known: Vec<&str> = scene.hotspots.iter().map(|h| h.id.as_str()).collect();
                    return Err(fail(
                        format!("{field}.hotspot"),
                        Some(id),
                        format!(
                            "tour stop {}: no hotspot is named `{id}` (the scene has: {})",
                            i + 1,
                            known.join(", ")
                        ),
                    ));
                };
                if let Some(state) = &stop.state
                    && h.state_index(state).is_none()
                {
                    return Err(fail(
                        format!("{field}.state"),
                        Some(state),
                        format!(
                            "tour stop {}: hotspot `{id}` has no state `{state}` (it has: {})",
                            i + 1,
                            h.state_names().join(", ")
                        ),
                    ));
                }
            }
            _ => {
                return Err(fail(
                    field.clone(),
                    None,
                    format!("tour stop {} must name one viewpoint or one hotspot", i + 1),
                ));
            }
        }
    }
    if let Some(dome) = &scene.dome {
        if !node_names.contains(&dome.node) {
            return Err(fail(
                "dome.node".into(),
                Some(&dome.node),
                format!("no node of the scene's models is named `{}`", dome.node),
            ));
        }
        if !(dome.scale.is_finite() && dome.scale >= 1.0) {
            return Err(fail(
                "dome.scale".into(),
                None,
                format!("the drawing scale 1:{} is not a scale", dome.scale),
            ));
        }
    }
    Ok(warnings)
}

/// Best-effort position of a field (and of a value inside it) in the scene text, for errors
/// found after parsing. With a value, prefers `key: "value"` (the last such, which is the
/// offending one for duplicates), then the value anywhere after the key; else the key.
fn locate(text: &str, field: &str, needle: Option<&str>) -> Option<(usize, usize)> {
    let key = field
        .rsplit('.')
        .next()
        .map(|k| k.split('[').next().unwrap_or(k))
        .filter(|k| !k.is_empty())?;
    let bytes = text.as_bytes();
    let keys: Vec<usize> = text
        .match_indices(key)
        .map(|(at, _)| at)
        .filter(|&at| {
            let boundary =
                at == 0 || !(bytes[at - 1].is_ascii_alphanumeric() || bytes[at - 1] == b'_');
            boundary && text[at + key.len()..].trim_start().starts_with(':')
        })
        .collect();
    let offset = match needle {
        Some(n) => {
            let quoted = format!("\"{n}\"");
            let value_after = |at: usize| {
                let rest = &text[at + key.len()..];
                let rest_trim = rest.trim_start().strip_prefix(':')?.trim_start();
                rest_trim
                    .starts_with(&quoted)
                    .then(|| text.len() - rest_trim.len())
            };
            keys.iter()
                .filter_map(|&at| value_after(at))
                .next_back()
                .or_else(|| {
                    keys.first()
                        .and_then(|&at| text[at..].find(&quoted).map(|p| at + p))
                })
                .or_else(|| keys.first().copied())?
        }
        None => *keys.first()?,
    };
    let line = text[..offset].matches('\n').count() + 1;
    let col = offset - text[..offset].rfind('\n').map_or(0, |p| p + 1) + 1;
    Some((line, col))
}

/// A scene for a path: a `.ron` scene file, or a default scene around a glTF model.
/// Errors name the file and what is wrong with it.
pub fn scene_for_path(path: &Path) -> Result<SceneDef, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("ron") => load(path).map_err(|e| e.to_string()),
        Some("glb") | Some("gltf") => {
            let checked = crate::io::gltf::check_model(path)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            let mut scene = SceneDef::for_model(path);
            scene.warnings = checked
                .warnings
                .into_iter()
                .map(|w| format!("{}: {w}", path.display()))
                .collect();
            Ok(scene)
        }
        _ => Err(format!(
            "{}: not a scene (.ron) or a glTF 2.0 model (.glb, .gltf)",
            path.display()
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn locate_finds_the_named_value() {
        let text = "(\n  spawn: \"x\",\n  viewpoints: [(name: \"a\"), (name: \"b\")],\n)";
        assert_eq!(locate(text, "spawn", Some("x")), Some((2, 10)));
        assert_eq!(locate(text, "viewpoints[1].name", Some("b")), Some((3, 36)));
        let dup = "(\n  viewpoints: [\n    (name: \"a\"),\n    (name: \"a\"),\n  ],\n)";
        assert_eq!(locate(dup, "viewpoints[1].name", Some("a")), Some((4, 12)));
    }
}
