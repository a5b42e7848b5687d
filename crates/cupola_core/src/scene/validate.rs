//! Validation of a parsed scene: what the parser cannot check, one function per part of the
//! scene in the order [`validate`] takes them. The first fault found is the error; each names
//! the field and, as best it can, its place in the text ([`locate`]).

use super::{DomeDef, SceneDef, SceneError};
use crate::lighting::presets::LightingDef;
use crate::restoration::hotspots::{Hotspot, Presentation, TODAY};
use std::collections::BTreeSet;
use std::path::Path;

/// The scene file under validation, which errors name and are located in.
struct Source<'a> {
    file: &'a Path,
    text: &'a str,
}

impl Source<'_> {
    /// An error at `field`, located by its key (and the value `needle`) in the text.
    fn fail(&self, field: String, needle: Option<&str>, message: String) -> SceneError {
        SceneError {
            file: self.file.to_owned(),
            position: locate(self.text, &field, needle),
            field,
            message,
        }
    }

    /// An error inside hotspot `id`, located from its id on: the offending value, else the
    /// field's key, else the id.
    fn fail_in_hotspot(
        &self,
        id: &str,
        field: String,
        needle: Option<&str>,
        message: String,
    ) -> SceneError {
        let text = self.text;
        let start = text.find(&format!("\"{id}\"")).unwrap_or(0);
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
            file: self.file.to_owned(),
            position,
            field,
            message,
        }
    }
}

/// Checks what the parser cannot: references between fields and to files, and every model
/// through Cupola's reader ([`crate::io::model::check_model`]). Returns the models' warnings.
pub(super) fn validate(
    scene: &SceneDef,
    text: &str,
    file: &Path,
) -> Result<Vec<String>, SceneError> {
    let src = Source { file, text };
    let (node_names, warnings) = check_models(scene, &src)?;
    check_viewpoints(scene, &src)?;
    check_spawn(scene, &src)?;
    if let Some(lighting) = &scene.lighting {
        check_lighting(lighting, &src)?;
    }
    check_hotspots(scene, &node_names, &src)?;
    check_tour(scene, &src)?;
    if let Some(dome) = &scene.dome {
        check_dome("dome", dome, &node_names, &src)?;
    }
    if let Some(develop) = &scene.develop {
        check_dome("develop", develop, &node_names, &src)?;
    }
    Ok(warnings)
}

/// At least one model, and every model read through Cupola's reader: returns the names of
/// their nodes, and their warnings, each naming its file.
fn check_models(
    scene: &SceneDef,
    src: &Source,
) -> Result<(BTreeSet<String>, Vec<String>), SceneError> {
    if scene.models.is_empty() {
        return Err(src.fail("models".into(), None, "the scene has no model".into()));
    }
    let mut node_names = BTreeSet::new();
    let mut warnings = Vec::new();
    for (i, m) in scene.models.iter().enumerate() {
        let path = scene.resolve(&m.path);
        let shown = m.path.to_string_lossy();
        let field = format!("models[{i}].path");
        if crate::io::cloud::is_cloud(&path) {
            // Read when the walkthrough draws it; its header is checked here (where its bounds
            // need its points, that read is kept for the drawing: `io::cloud::bounds`).
            crate::io::cloud::bounds(&path).map_err(|e| {
                src.fail(
                    field.clone(),
                    Some(&shown),
                    format!("point cloud `{}`: {e}", path.display()),
                )
            })?;
            continue;
        }
        let (converted, checked) =
            crate::io::model::check_model(&path, m.coordinates, scene.georeference.origin)
                .map_err(|e| {
                    src.fail(
                        field.clone(),
                        Some(&shown),
                        format!("model `{}`: {e}", path.display()),
                    )
                })?;
        if m.coordinates.is_some()
            && crate::io::model::kind(&path) == Some(crate::io::model::Kind::Gltf)
        {
            return Err(src.fail(
                format!("models[{i}].coordinates"),
                None,
                format!(
                    "model `{}` is glTF, whose coordinates are always local metres, y up: \
                     remove its `coordinates`",
                    path.display()
                ),
            ));
        }
        let placed = m.position.is_some() || m.heading_deg != 0.0 || m.scale != 1.0;
        if converted.coordinates == crate::io::model::Coordinates::Crs && placed {
            return Err(src.fail(
                format!("models[{i}].position"),
                None,
                format!(
                    "model `{}` is in CRS coordinates, which place it: remove its \
                     `position`, `heading_deg` and `scale`",
                    path.display()
                ),
            ));
        }
        warnings.extend(
            checked
                .warnings
                .into_iter()
                .map(|w| format!("{}: {w}", path.display())),
        );
        node_names.extend(checked.node_names);
    }
    Ok((node_names, warnings))
}

/// Viewpoints: each named once, and none looking at its own eye point.
fn check_viewpoints(scene: &SceneDef, src: &Source) -> Result<(), SceneError> {
    let mut seen = BTreeSet::new();
    for (i, v) in scene.viewpoints.iter().enumerate() {
        if !seen.insert(v.name.as_str()) {
            return Err(src.fail(
                format!("viewpoints[{i}].name"),
                Some(&v.name),
                format!("viewpoint `{}` is defined twice", v.name),
            ));
        }
        if (v.eye.to_dvec3() - v.target.to_dvec3()).length() < 1e-3 {
            return Err(src.fail(
                format!("viewpoints[{i}].target"),
                None,
                format!("viewpoint `{}` looks at its own eye point", v.name),
            ));
        }
    }
    Ok(())
}

/// The spawn, when the scene names one, is one of its viewpoints.
fn check_spawn(scene: &SceneDef, src: &Source) -> Result<(), SceneError> {
    if let Some(spawn) = &scene.spawn
        && scene.viewpoint(spawn).is_none()
    {
        let known: Vec<&str> = scene.viewpoints.iter().map(|v| v.name.as_str()).collect();
        return Err(src.fail(
            "spawn".into(),
            Some(spawn),
            format!(
                "no viewpoint is named `{spawn}` (the scene has: {})",
                known.join(", ")
            ),
        ));
    }
    Ok(())
}

/// Baked lighting: each preset named once, with a sun its site can place, and a density of
/// texels the atlas can hold.
fn check_lighting(l: &LightingDef, src: &Source) -> Result<(), SceneError> {
    let mut names = BTreeSet::new();
    for (i, p) in l.presets.iter().enumerate() {
        if p.file_name().is_empty() || !names.insert(p.file_name()) {
            return Err(src.fail(
                format!("lighting.presets[{i}].name"),
                Some(&p.name),
                format!("preset `{}` is unnamed or named twice", p.name),
            ));
        }
        p.sun_position(l.site)
            .map_err(|e| src.fail(format!("lighting.presets[{i}].sun"), None, e))?;
    }
    if !(l.texels_per_metre > 0.0 && l.texels_per_metre <= 200.0) {
        return Err(src.fail(
            "lighting.texels_per_metre".into(),
            None,
            format!(
                "expected 0 < texels per metre ≤ 200, found {}",
                l.texels_per_metre
            ),
        ));
    }
    Ok(())
}

/// Hotspots: each id once, then, hotspot by hotspot, its alternatives, its nodes and its view.
fn check_hotspots(
    scene: &SceneDef,
    node_names: &BTreeSet<String>,
    src: &Source,
) -> Result<(), SceneError> {
    let mut ids = BTreeSet::new();
    for (i, h) in scene.hotspots.iter().enumerate() {
        if !ids.insert(h.id.as_str()) {
            return Err(src.fail(
                format!("hotspots[{i}].id"),
                Some(&h.id),
                format!("hotspot `{}` is defined twice", h.id),
            ));
        }
        check_alternatives(i, h, src)?;
        check_hotspot_nodes(i, h, node_names, src)?;
        check_hotspot_view(i, h, src)?;
    }
    Ok(())
}

/// The alternatives of hotspot `i`: at least one, each naming nodes, the states' names apart
/// (whatever the case, `today` included), and each highlight in colours and an opacity that
/// can be drawn.
fn check_alternatives(i: usize, h: &Hotspot, src: &Source) -> Result<(), SceneError> {
    if h.alternatives.is_empty() {
        return Err(src.fail_in_hotspot(
            &h.id,
            format!("hotspots[{i}].alternatives"),
            None,
            format!(
                "hotspot `{}` has no alternative to compare with today",
                h.id
            ),
        ));
    }
    let mut names = BTreeSet::new();
    for (k, a) in h.alternatives.iter().enumerate() {
        if a.nodes.is_empty() {
            return Err(src.fail_in_hotspot(
                &h.id,
                format!("hotspots[{i}].alternatives[{k}].nodes"),
                None,
                format!(
                    "alternative `{}` of hotspot `{}` names no node",
                    a.name, h.id
                ),
            ));
        }
        if a.name.eq_ignore_ascii_case(TODAY) || !names.insert(a.name.to_lowercase()) {
            return Err(src.fail_in_hotspot(
                &h.id,
                format!("hotspots[{i}].alternatives[{k}].name"),
                Some(&a.name),
                format!(
                    "hotspot `{}` has two states named `{}` (`today` is always the first)",
                    h.id, a.name
                ),
            ));
        }
        if let Presentation::Highlighted { colour, opacity } = a.presentation
            && !(colour.iter().all(|c| (0.0..=1.0).contains(c)) && opacity > 0.0 && opacity <= 1.0)
        {
            return Err(src.fail_in_hotspot(
                &h.id,
                format!("hotspots[{i}].alternatives[{k}].presentation"),
                None,
                format!(
                    "a highlight takes colour channels in 0–1 and an opacity in (0, 1], not {colour:?} and {opacity}"
                ),
            ));
        }
    }
    Ok(())
}

/// Every node hotspot `i` names, today's and its alternatives', is a node of a model of the
/// scene.
fn check_hotspot_nodes(
    i: usize,
    h: &Hotspot,
    node_names: &BTreeSet<String>,
    src: &Source,
) -> Result<(), SceneError> {
    let unknown: Vec<&str> = h
        .nodes()
        .into_iter()
        .filter(|n| !node_names.contains(*n))
        .collect();
    if let Some(first) = unknown.first() {
        let quoted: Vec<String> = unknown.iter().map(|n| format!("`{n}`")).collect();
        return Err(src.fail_in_hotspot(
            &h.id,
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
    Ok(())
}

/// The view of hotspot `i` does not look at its own eye point.
fn check_hotspot_view(i: usize, h: &Hotspot, src: &Source) -> Result<(), SceneError> {
    if (h.view.eye.to_dvec3() - h.view.target.to_dvec3()).length() < 1e-3 {
        return Err(src.fail_in_hotspot(
            &h.id,
            format!("hotspots[{i}].view.target"),
            None,
            format!("hotspot `{}` looks at its own eye point", h.id),
        ));
    }
    Ok(())
}

/// The guided tour: each stop names one viewpoint or one hotspot of the scene, and a state
/// only with a hotspot, and one that hotspot has.
fn check_tour(scene: &SceneDef, src: &Source) -> Result<(), SceneError> {
    for (i, stop) in scene.tour.iter().enumerate() {
        let field = format!("tour[{i}]");
        match (&stop.viewpoint, &stop.hotspot) {
            (Some(v), None) => {
                if scene.viewpoint(v).is_none() {
                    return Err(src.fail(
                        format!("{field}.viewpoint"),
                        Some(v),
                        format!("tour stop {}: no viewpoint is named `{v}`", i + 1),
                    ));
                }
                if stop.state.is_some() {
                    return Err(src.fail(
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
                    return Err(src.fail(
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
                    return Err(src.fail(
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
                return Err(src.fail(
                    field.clone(),
                    None,
                    format!("tour stop {} must name one viewpoint or one hotspot", i + 1),
                ));
            }
        }
    }
    Ok(())
}

/// The dome: a node of the scene's models, drawn at a scale of at least 1:1.
fn check_dome(
    field: &str,
    dome: &DomeDef,
    node_names: &BTreeSet<String>,
    src: &Source,
) -> Result<(), SceneError> {
    if !node_names.contains(&dome.node) {
        return Err(src.fail(
            format!("{field}.node"),
            Some(&dome.node),
            format!("no node of the scene's models is named `{}`", dome.node),
        ));
    }
    if !(dome.scale.is_finite() && dome.scale >= 1.0) {
        return Err(src.fail(
            format!("{field}.scale"),
            None,
            format!("the drawing scale 1:{} is not a scale", dome.scale),
        ));
    }
    Ok(())
}

/// Best-effort position of a field (and of a value inside it) in the scene text, for errors
/// found after parsing. With a value, prefers `key: "value"` (the last such, which is the
/// offending one for duplicates), then the value anywhere after the key; else the key.
pub(super) fn locate(text: &str, field: &str, needle: Option<&str>) -> Option<(usize, usize)> {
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
