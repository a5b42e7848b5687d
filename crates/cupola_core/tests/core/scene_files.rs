//! Scene files: the bundled ones load, and each kind of bad file gets a precise message.

use super::{root, temp_dir};
use cupola_core::scene::{self, SceneError};
use std::path::PathBuf;

#[test]
fn the_bundled_scene_loads_and_matches_the_generator() {
    let s = scene::load(&root().join("scenes/neoria.ron")).unwrap();
    assert_eq!(s.name, "Neoria arsenal hall");
    assert_eq!(s.georeference, cupola_core::generate::neoria_georef());
    assert_eq!(s.spawn_viewpoint().unwrap().name, "entrance");
    assert!(s.viewpoints.len() >= 5);
    assert!(s.resolve(&s.models[0].path).exists());
    // What starts hidden follows from the hotspots: every proposal, and nothing else.
    assert_eq!(
        s.hidden_at_start(),
        [
            "restoration_masonry_patches_east",
            "restoration_vault_crown",
            "restoration_west_door"
        ]
        .map(String::from)
        .into()
    );
    assert_eq!(s.hotspots.len(), 3);
    for h in &s.hotspots {
        assert!(h.description.contains("\n\n"), "{}: one paragraph", h.id);
        assert!(h.state_names().len() >= 3, "{}", h.id);
    }
    assert_eq!(s.survey.as_ref().unwrap().accuracy_mm, 5.0);
}

/// A valid scene text with `{model}` for the model path; tests break one thing in it.
fn template() -> String {
    let model = root().join("assets/neoria/hall.glb");
    format!(
        r#"(
    name: "test",
    georeference: (crs: "GGRS87", origin: (e: 502130.0, n: 3929240.0, h: 0.6)),
    models: [(path: "{}")],
    viewpoints: [
        (name: "a", eye: (e: 502130.0, n: 3929243.0, h: 2.3), target: (e: 502130.0, n: 3929290.0, h: 5.1)),
        (name: "b", eye: (e: 502144.0, n: 3929224.0, h: 2.3), target: (e: 502130.0, n: 3929240.0, h: 5.6)),
    ],
    spawn: "a",
)"#,
        model.display()
    )
}

fn load_text(name: &str, text: &str) -> Result<scene::SceneDef, SceneError> {
    let dir = temp_dir(&format!("scene-{name}"));
    let path = dir.path().join(format!("{name}.ron"));
    std::fs::write(&path, text).unwrap();
    scene::load(&path)
}

fn expect_error(name: &str, text: &str) -> SceneError {
    let e = load_text(name, text).expect_err("the scene should be rejected");
    let shown = e.to_string();
    assert!(
        shown.contains(&format!("{name}.ron")),
        "the message must name the file: {shown}"
    );
    e
}

#[test]
fn the_template_is_valid() {
    load_text("valid", &template()).unwrap();
}

#[test]
fn a_syntax_error_names_line_and_column() {
    let text = template().replace("spawn: \"a\",", "spawn: \"a\" name2");
    let e = expect_error("syntax", &text);
    assert_eq!(e.position.map(|p| p.0), Some(9), "{e}");
}

#[test]
fn an_unknown_field_is_named_where_it_stands() {
    let text = template().replace("name: \"test\",", "name: \"test\",\n    colour: \"red\",");
    let e = expect_error("unknown", &text);
    assert!(e.message.contains("colour"), "{e}");
    assert_eq!(e.position.map(|p| p.0), Some(3), "{e}");
}

#[test]
fn a_missing_field_is_named() {
    let text = template().replace(
        "georeference: (crs: \"GGRS87\", origin: (e: 502130.0, n: 3929240.0, h: 0.6)),",
        "",
    );
    let e = expect_error("missing", &text);
    assert!(e.message.contains("georeference"), "{e}");
}

#[test]
fn a_wrong_type_names_the_field_path() {
    let text = template().replace(".glb\")]", ".glb\", scale: \"big\")]");
    let e = expect_error("wrongtype", &text);
    assert_eq!(e.field, "models[0].scale", "{e}");
    assert_eq!(e.position.map(|p| p.0), Some(4), "{e}");
}

#[test]
fn a_malformed_field_says_what_it_takes_in_the_users_words() {
    // The origin written as a tuple: RON would speak of identifiers.
    let text = template().replace(
        "origin: (e: 502130.0, n: 3929240.0, h: 0.6)",
        "origin: (502130.0, 3929240.0, 0.6)",
    );
    let e = expect_error("tuple", &text);
    assert_eq!(e.field, "georeference.origin", "{e}");
    assert!(
        e.message.starts_with("expected a point in the scene's CRS"),
        "{e}"
    );
    assert!(
        e.message.contains("(e: 502130.0, n: 3929240.0, h: 0.6)"),
        "{e}"
    );
    assert_eq!(e.position.map(|p| p.0), Some(3), "{e}");
    // A path that is no text, and an angle that is no number.
    let text = template().replace(
        &format!(
            "(path: \"{}\")",
            root().join("assets/neoria/hall.glb").display()
        ),
        "(path: 12)",
    );
    let e = expect_error("path", &text);
    assert!(
        e.message.starts_with("expected a file path in quotes"),
        "{e}"
    );
    let text = template().replace("spawn: \"a\",", "spawn: \"a\", sun: (azimuth_deg: west),");
    let e = expect_error("angle", &text);
    assert_eq!(e.field, "sun.azimuth_deg", "{e}");
    assert!(e.message.starts_with("expected an angle in degrees"), "{e}");
    // Every field of the scene has its form.
    for field in [
        "georeference.origin",
        "models[0].position",
        "viewpoints[1].eye",
        "viewpoints[1].target",
        "survey.file",
        "models[0].heading_deg",
        "dome.scale",
        "spawn",
    ] {
        assert!(scene::expected_form(field).is_some(), "{field}");
    }
}

#[test]
fn a_non_finite_coordinate_is_rejected_with_its_path() {
    let text = template().replace("n: 3929243.0", "n: NaN");
    let e = expect_error("nan", &text);
    assert_eq!(e.field, "viewpoints[0].eye.n", "{e}");
    assert!(e.message.contains("finite"), "{e}");
    assert_eq!(e.position.map(|p| p.0), Some(6), "{e}");
}

#[test]
fn a_negative_scale_is_rejected() {
    let text = template().replace(".glb\")]", ".glb\", scale: -2.0)]");
    let e = expect_error("negscale", &text);
    assert_eq!(e.field, "models[0].scale", "{e}");
    assert!(e.message.contains("positive"), "{e}");
}

#[test]
fn an_unknown_spawn_viewpoint_is_located() {
    let text = template().replace("spawn: \"a\"", "spawn: \"nowhere\"");
    let e = expect_error("spawn", &text);
    assert_eq!(e.field, "spawn");
    assert!(
        e.message.contains("nowhere") && e.message.contains("a, b"),
        "{e}"
    );
    assert_eq!(e.position, Some((9, 12)), "{e}");
}

#[test]
fn duplicate_viewpoints_are_rejected() {
    let text = template().replace("(name: \"b\"", "(name: \"a\"");
    let e = expect_error("dup", &text);
    assert_eq!(e.field, "viewpoints[1].name");
    assert_eq!(e.position.map(|p| p.0), Some(7), "{e}");
}

#[test]
fn a_missing_model_file_is_named() {
    let text = template().replace("hall.glb", "no_such_model.glb");
    let e = expect_error("nomodel", &text);
    assert_eq!(e.field, "models[0].path");
    assert!(
        e.message.contains("no_such_model.glb") && e.message.contains("does not exist"),
        "{e}"
    );
    assert_eq!(e.position.map(|p| p.0), Some(4), "{e}");
}

#[test]
fn a_malformed_gltf_is_named() {
    let dir = temp_dir("badglb");
    let bad = dir.path().join("broken.glb");
    std::fs::write(&bad, b"glTF\x02\x00\x00\x00this is not a model").unwrap();
    let text = template().replace(
        &root().join("assets/neoria/hall.glb").display().to_string(),
        &bad.display().to_string(),
    );
    let e = expect_error("badglb", &text);
    assert!(
        e.message.contains("broken.glb") && e.message.contains("not a valid glTF"),
        "{e}"
    );
}

/// The template with one hotspot; `today` and `alternatives` as given.
fn with_hotspot(id: &str, today: &str, alternatives: &str) -> String {
    template().replace(
        "spawn: \"a\",",
        &format!(
            r#"spawn: "a",
    hotspots: [
        (
            id: "crown",
            title: "Crown",
            anchor: (e: 502130.0, n: 3929269.0, h: 12.6),
            view: (eye: (e: 502133.0, n: 3929262.0, h: 2.3), target: (e: 502130.0, n: 3929269.0, h: 11.6)),
            today: ["damage_vault_collapse"],
            alternatives: [(name: "Rebuilt", nodes: ["restoration_vault_crown"])],
        ),
        (
            id: "{id}",
            title: "Second",
            anchor: (e: 502130.0, n: 3929269.0, h: 1.0),
            view: (eye: (e: 502133.0, n: 3929262.0, h: 2.3), target: (e: 502130.0, n: 3929269.0, h: 1.6)),
            today: {today},
            alternatives: {alternatives},
        ),
    ],"#
        ),
    )
}

#[test]
fn hotspots_must_name_nodes_that_exist_once_each_with_an_alternative() {
    let good = with_hotspot(
        "door",
        r#"["damage_cement_west_door"]"#,
        r#"[(name: "Open", nodes: ["restoration_west_door"], presentation: AsBuilt)]"#,
    );
    let s = load_text("hotspots-good", &good).unwrap();
    assert_eq!(s.hotspots[1].state_names(), ["today", "Open"]);
    // Unknown nodes: every one named, at the line of the first.
    let text = with_hotspot(
        "door",
        r#"["damage_cement_west_door", "no_such_infill"]"#,
        r#"[(name: "Open", nodes: ["restoration_west_door", "no_such_leaf"])]"#,
    );
    let e = expect_error("hotspots-nodes", &text);
    assert_eq!(e.field, "hotspots[1]");
    assert!(
        e.message.contains("`no_such_infill`, `no_such_leaf`") && e.message.contains("door"),
        "{e}"
    );
    let line = text
        .lines()
        .position(|l| l.contains("no_such_infill"))
        .unwrap()
        + 1;
    assert_eq!(e.position.map(|p| p.0), Some(line), "{e}");
    // A second hotspot with the same id.
    let e = expect_error(
        "hotspots-dup",
        &with_hotspot("crown", "[]", r#"[(name: "X", nodes: ["vault"])]"#),
    );
    assert!(e.message.contains("`crown` is defined twice"), "{e}");
    assert_eq!(e.field, "hotspots[1].id");
    // No alternative, or one that names nothing, or one called `today`.
    let e = expect_error("hotspots-none", &with_hotspot("door", "[]", "[]"));
    assert!(e.message.contains("no alternative"), "{e}");
    let e = expect_error(
        "hotspots-empty",
        &with_hotspot("door", "[]", r#"[(name: "Open", nodes: [])]"#),
    );
    assert!(
        e.message.contains("names no node") && e.field.ends_with("nodes"),
        "{e}"
    );
    let e = expect_error(
        "hotspots-today",
        &with_hotspot("door", "[]", r#"[(name: "Today", nodes: ["vault"])]"#),
    );
    assert!(e.message.contains("two states named"), "{e}");
    // A colour out of range.
    let e = expect_error(
        "hotspots-colour",
        &with_hotspot(
            "door",
            "[]",
            r#"[(name: "Open", nodes: ["vault"], presentation: Highlighted(colour: (2.0, 0.0, 0.0), opacity: 1.0))]"#,
        ),
    );
    assert!(e.message.contains("colour"), "{e}");
    // `hidden_nodes` is gone: one way to say what starts hidden.
    let e = expect_error(
        "hidden",
        &template().replace(
            "spawn: \"a\",",
            "spawn: \"a\",\n    hidden_nodes: [\"vault\"],",
        ),
    );
    assert!(e.message.contains("hidden_nodes"), "{e}");
}

#[test]
fn an_empty_survey_loads_with_a_warning_naming_its_file() {
    let dir = temp_dir("emptysurvey");
    let csv = dir.path().join("none.csv");
    std::fs::write(&csv, "id,E,N,H,code\n").unwrap();
    let text = template().replace(
        "spawn: \"a\",",
        &format!(
            "spawn: \"a\",\n    survey: (file: \"{}\", accuracy_mm: 5.0),",
            csv.display()
        ),
    );
    let scene = load_text("emptysurvey", &text).unwrap();
    assert_eq!(scene.survey.as_ref().unwrap().points.len(), 0);
    assert_eq!(scene.warnings.len(), 1, "{:?}", scene.warnings);
    assert!(
        scene.warnings[0].contains("none.csv") && scene.warnings[0].contains("no points"),
        "{:?}",
        scene.warnings
    );
    // A scene with points warns of nothing.
    assert!(load_text("valid", &template()).unwrap().warnings.is_empty());
}

#[test]
fn a_broken_survey_file_names_its_line() {
    let dir = temp_dir("badsurvey");
    let csv = dir.path().join("points.csv");
    std::fs::write(
        &csv,
        "id,E,N,H,code\nP1,502130.0,3929240.0,1.0,W\nP2,oops,3929240.0,1.0,W\n",
    )
    .unwrap();
    let text = template().replace(
        "spawn: \"a\",",
        &format!(
            "spawn: \"a\",\n    survey: (file: \"{}\", accuracy_mm: 5.0),",
            csv.display()
        ),
    );
    let e = expect_error("survey", &text);
    assert_eq!(e.field, "survey.file");
    assert!(
        e.message.contains("points.csv:3") && e.message.contains("`E`"),
        "{e}"
    );
}

#[test]
fn a_missing_scene_file_is_named() {
    let e = scene::load(&PathBuf::from("/no/such/scene.ron")).unwrap_err();
    assert!(e.to_string().starts_with("/no/such/scene.ron"), "{e}");
    assert!(e.message.contains("cannot read"), "{e}");
}

#[test]
fn the_dome_node_must_exist_and_its_scale_be_a_scale() {
    let text = template().replace(
        "spawn: \"a\",",
        "spawn: \"a\",\n    dome: (node: \"no_dome_here\"),",
    );
    let e = expect_error("dome-node", &text);
    assert_eq!(e.field, "dome.node");
    assert!(e.message.contains("no_dome_here"), "{e}");
    let text = template().replace(
        "spawn: \"a\",",
        "spawn: \"a\",\n    dome: (node: \"vault\", scale: 0.0),",
    );
    let e = expect_error("dome-scale", &text);
    assert_eq!(e.field, "dome.scale");
    let pisa = scene::load(&root().join("scenes/pisa_dome.ron")).unwrap();
    let dome = pisa.dome.expect("the bundled dome scene names its dome");
    assert_eq!((dome.node.as_str(), dome.scale), ("dome_intrados", 100.0));
}

/// A scene of one model made of `mesh` (textured with `texture` when given), in its own
/// temporary folder; the folder and the scene file.
fn scene_of(
    name: &str,
    mesh: cupola_core::geometry::Mesh,
    texture: Option<&str>,
) -> (tempfile::TempDir, std::path::PathBuf) {
    use cupola_core::io::gltf::{Document, Image, Material, Node, write_glb};
    let dir = temp_dir(name);
    let doc = Document {
        root_name: "root".into(),
        nodes: vec![Node {
            name: "wall".into(),
            mesh,
            material: 0,
            colors: Vec::new(),
        }],
        materials: vec![Material::matte(
            "stone",
            [1.0; 4],
            texture.map(|_| 0),
            false,
        )],
        images: texture.map(|t| Image::Uri(t.into())).into_iter().collect(),
    };
    std::fs::write(dir.path().join("model.glb"), write_glb(&doc)).unwrap();
    let scene = dir.path().join(format!("{name}.ron"));
    std::fs::write(
        &scene,
        r#"(name: "t", georeference: (crs: "local", origin: (e: 0.0, n: 0.0, h: 0.0)), models: [(path: "model.glb")])"#,
    )
    .unwrap();
    (dir, scene)
}

fn triangles(points: &[[f32; 3]], indices: &[u32]) -> cupola_core::geometry::Mesh {
    cupola_core::geometry::Mesh {
        positions: points.iter().map(|p| glam::Vec3::from_array(*p)).collect(),
        uv0: points.iter().map(|_| glam::Vec2::ZERO).collect(),
        indices: indices.to_vec(),
        ..Default::default()
    }
}

#[test]
fn every_model_goes_through_cupolas_reader_when_the_scene_loads() {
    let square = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ];
    // A NaN vertex: refused, naming the model file, the node and the vertex.
    let mut nan = square;
    nan[1][0] = f32::NAN;
    let (_d, path) = scene_of("nanvertex", triangles(&nan, &[0, 1, 2, 0, 2, 3]), None);
    let e = scene::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("model.glb") && e.contains("`wall`") && e.contains("vertex 1"),
        "{e}"
    );
    // Only degenerate triangles: refused; some degenerate: a warning with the count.
    let line = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [3.0, 0.0, 0.0],
    ];
    let (_d, path) = scene_of("degenerate", triangles(&line, &[0, 1, 2, 1, 2, 3]), None);
    let e = scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("degenerate"), "{e}");
    let mut some = square.to_vec();
    some.push([2.0, 0.0, 0.0]);
    let (_d, path) = scene_of(
        "somedegenerate",
        triangles(&some, &[0, 1, 2, 0, 1, 4]),
        None,
    );
    let s = scene::load(&path).unwrap();
    assert!(
        s.warnings
            .iter()
            .any(|w| w.contains("1 of 2 triangles are degenerate")),
        "{:?}",
        s.warnings
    );
    // A texture that is not there: a warning naming it; the scene loads.
    let (_d, path) = scene_of(
        "notexture",
        triangles(&square, &[0, 1, 2, 0, 2, 3]),
        Some("gone.png"),
    );
    let s = scene::load(&path).unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("gone.png")),
        "{:?}",
        s.warnings
    );
    // The same checks for a bare model opened on its own.
    let model = path.with_file_name("model.glb");
    let bare = scene::scene_for_path(&model).unwrap();
    assert!(
        bare.warnings.iter().any(|w| w.contains("gone.png")),
        "{:?}",
        bare.warnings
    );
    // An accessor that claims more than its buffer holds (what made Bevy's loader panic):
    // refused before anything else reads it.
    let original = std::fs::read(root().join("assets/neoria/hall.glb")).unwrap();
    let json_len = u32::from_le_bytes(original[12..16].try_into().unwrap()) as usize;
    let mut json: serde_json::Value = serde_json::from_slice(&original[20..20 + json_len]).unwrap();
    for a in json["accessors"].as_array_mut().unwrap() {
        let c = a["count"].as_u64().unwrap();
        a["count"] = (c * 1000).into();
    }
    let mut text = serde_json::to_vec(&json).unwrap();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let bin = &original[20 + json_len..];
    let mut lying = Vec::new();
    lying.extend_from_slice(b"glTF");
    lying.extend_from_slice(&2u32.to_le_bytes());
    lying.extend_from_slice(&((12 + 8 + text.len() + bin.len()) as u32).to_le_bytes());
    lying.extend_from_slice(&(text.len() as u32).to_le_bytes());
    lying.extend_from_slice(b"JSON");
    lying.extend_from_slice(&text);
    lying.extend_from_slice(bin);
    std::fs::write(&model, &lying).unwrap();
    let e = scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("model.glb"), "{e}");
    assert!(scene::scene_for_path(&model).is_err());
}

#[test]
fn the_bundled_hotspots_depart_from_today_as_designed() {
    use cupola_core::restoration::{placed_meshes, scene_deviation};
    let s = scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let meshes = placed_meshes(&s).unwrap();
    // The new masonry 1.5 cm in front of today's cement, over the patches' 4.59 m².
    let f = scene_deviation(&s, &meshes, 2, 1).unwrap().figures;
    assert!(
        (f.max_m - 0.015).abs() < 0.002 && (f.area_m2 - 4.59).abs() < 0.01,
        "{f:?}"
    );
    // The rebuilt crown closes a gap: far from today's fabric in its middle, on it at its rim.
    let crown = scene_deviation(&s, &meshes, 0, 1).unwrap();
    assert!(crown.figures.max_m > 0.3, "{:?}", crown.figures);
    assert!(crown.per_vertex[0].iter().any(|d| d.abs() < 0.01));
    assert!(
        scene_deviation(&s, &meshes, 0, 0).is_err() && scene_deviation(&s, &meshes, 7, 1).is_err()
    );
}

#[test]
fn a_tour_names_viewpoints_and_hotspot_states_that_exist() {
    let s = scene::load(&root().join("scenes/neoria.ron")).unwrap();
    assert!(s.tour.len() >= 6 && s.tour.iter().all(|t| !t.caption.is_empty()));
    let with_tour = |stops: &str| {
        with_hotspot(
            "door",
            r#"["damage_cement_west_door"]"#,
            r#"[(name: "Open", nodes: ["restoration_west_door"])]"#,
        )
        .replace(
            "spawn: \"a\",",
            &format!("spawn: \"a\",\n    tour: [{stops}],"),
        )
    };
    let ok = load_text(
        "tour-ok",
        &with_tour(r#"(viewpoint: "b", caption: "x"), (hotspot: "door", state: "open")"#),
    )
    .unwrap();
    assert_eq!(ok.tour.len(), 2);
    for (stops, want) in [
        (
            r#"(viewpoint: "nowhere")"#,
            "no viewpoint is named `nowhere`",
        ),
        (r#"(hotspot: "nave")"#, "no hotspot is named `nave`"),
        (
            r#"(hotspot: "door", state: "Bricked")"#,
            "has no state `Bricked`",
        ),
        (
            r#"(viewpoint: "a", hotspot: "door")"#,
            "one viewpoint or one hotspot",
        ),
        (r#"(caption: "lost")"#, "one viewpoint or one hotspot"),
        (r#"(viewpoint: "a", state: "Open")"#, "belongs to a hotspot"),
    ] {
        let e = expect_error("tour", &with_tour(stops));
        assert!(
            e.message.contains(want) && e.field.starts_with("tour[0]"),
            "{stops}: {e}"
        );
    }
}

/// The template with a `lighting` block of these presets (and this site, if any).
fn with_lighting(site: &str, presets: &str) -> String {
    template().replace(
        "    spawn: \"a\",",
        &format!("    spawn: \"a\",\n    lighting: ({site}presets: [\n{presets}\n    ]),"),
    )
}

#[test]
fn bad_lighting_presets_are_named_with_their_reason() {
    let noon = r#"        (name: "Noon", sun: At((year: 2026, month: 10, day: 15, hour: 13, minute: 10, utc_offset_h: 3.0)))"#;
    let site = "site: (latitude: 35.5, longitude: 24.0), ";
    // A valid block: the sun placed by SPA over the site.
    let ok = load_text("lit", &with_lighting(site, noon)).unwrap();
    let l = ok.lighting.unwrap();
    let sun = l.presets[0].sun_position(l.site).unwrap().unwrap();
    assert!(
        sun.elevation_deg > 35.0 && sun.elevation_deg < 50.0,
        "{sun:?}"
    );
    assert_eq!(l.presets[0].file_name(), "noon");
    // A date and time with nowhere to stand.
    let e = expect_error("nosite", &with_lighting("", noon));
    assert_eq!(e.field, "lighting.presets[0].sun");
    assert!(e.message.contains("needs a `site`"), "{e}");
    // No such day.
    let bad_day = noon
        .replace("day: 15", "day: 31")
        .replace("month: 10", "month: 11");
    let e = expect_error("badday", &with_lighting(site, &bad_day));
    assert!(e.message.contains("not a date"), "{e}");
    // Two presets of one name.
    let twice = format!("{noon},\n{}", noon.replace("\"Noon\"", "\"noon\""));
    let e = expect_error("twice", &with_lighting(site, &twice));
    assert_eq!(e.field, "lighting.presets[1].name");
    // A resolution out of range.
    let e = expect_error(
        "tpm",
        &with_lighting(&format!("{site}texels_per_metre: 0.0, "), noon),
    );
    assert_eq!(e.field, "lighting.texels_per_metre");
    // A malformed lightmap file is refused with its name, not read as light.
    let dir = temp_dir("badhdr");
    let path = dir.path().join("hall.hdr");
    std::fs::write(
        &path,
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 4\n\x02",
    )
    .unwrap();
    let e = cupola_core::lighting::read_lightmap(&path).unwrap_err();
    assert!(e.contains("hall.hdr"), "{e}");
}
