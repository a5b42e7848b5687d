//! The command line refuses bad input with a message naming the file, and never panics.

use super::{root, temp_dir};
use std::path::Path;
use std::process::Command;

fn cupola(args: &[&str]) -> (bool, String) {
    let (ok, _, err) = cupola_says(args);
    (ok, err)
}

/// Runs `cupola` with `args`: whether it succeeded, what it printed and what it warned of.
fn cupola_says(args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "cupola panicked: {err}");
    let said = String::from_utf8_lossy(&out.stdout).into_owned();
    (out.status.success(), said, err)
}

#[test]
fn bad_files_are_refused_by_name() {
    let dir = temp_dir("cli");
    let broken = dir.path().join("broken.glb");
    std::fs::write(&broken, b"not a model at all").unwrap();
    let (ok, err) = cupola(&["view", broken.to_str().unwrap()]);
    assert!(
        !ok && err.contains("broken.glb") && err.contains("not a valid glTF"),
        "{err}"
    );

    let bad_scene = dir.path().join("bad.ron");
    std::fs::write(
        &bad_scene,
        "(name: \"x\", georeference: (crs: \"c\", origin: (e: 1.0, n: 2.0, h: oops)))",
    )
    .unwrap();
    let (ok, err) = cupola(&[
        "render",
        bad_scene.to_str().unwrap(),
        "-o",
        dir.path().join("x.png").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("bad.ron:1:"), "{err}");

    let (ok, err) = cupola(&["view", "/no/such/model.glb"]);
    assert!(
        !ok && err.contains("/no/such/model.glb") && err.contains("does not exist"),
        "{err}"
    );

    let (ok, err) = cupola(&["view", "notes.txt"]);
    assert!(!ok && err.contains("notes.txt"), "{err}");

    let (ok, err) = cupola(&[
        "render",
        "scenes/neoria.ron",
        "--size",
        "12x9000",
        "-o",
        dir.path().join("x.png").to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("outside"), "{err}");
}

#[test]
fn generate_writes_the_demo_files() {
    let dir = temp_dir("generate-cli");
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(["generate", "--root"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "hall.glb",
        "hall_truth.glb",
        "survey.csv",
        "ashlar_color.png",
        "ashlar_normal.png",
    ] {
        let p = dir.path().join("assets/neoria").join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{} missing",
            p.display()
        );
    }
    // Nothing half-written is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.path().join("assets/neoria"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn the_readme_lists_every_control_of_the_help_overlay() {
    let readme = std::fs::read_to_string(super::root().join("README.md")).unwrap();
    for (keys, what) in cupola::ui::CONTROLS {
        let row = format!("| {keys} | {what} |");
        assert!(
            readme.contains(&row),
            "README lacks the control row `{row}`"
        );
    }
}

#[test]
fn cupola_segment_writes_the_zone_file_the_table_and_the_images() {
    let dir = temp_dir("segment");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(["segment"])
        .arg(root().join("assets/pisa/dome_irregular.glb"))
        .args(["--scale", "100", "-o"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("zones, largest predicted error"),
        "{stdout}"
    );
    let text = std::fs::read_to_string(dir.path().join("zones.ron")).unwrap();
    let seg: cupola_core::dome::Segmentation = ron::from_str(&text).unwrap();
    assert_eq!(seg.sectors.len(), 8);
    // The zone of every triangle comes back from its runs: as many as the dome has, each
    // zone with the triangles its row of the table counts.
    let dome = cupola_core::io::gltf::read_meshes(&root().join("assets/pisa/dome_irregular.glb"))
        .unwrap()
        .into_iter()
        .map(|m| m.mesh)
        .max_by_key(|m| m.triangle_count())
        .unwrap();
    assert_eq!(seg.zone_of_face.len(), dome.triangle_count());
    for (i, z) in seg.zones.iter().enumerate() {
        let faces = seg
            .zone_of_face
            .iter()
            .filter(|f| **f as usize == i)
            .count();
        assert_eq!(faces, z.faces, "{}", z.name);
    }
    assert!(text.len() < 1_000_000, "zone file of {} bytes", text.len());
    let csv = std::fs::read_to_string(dir.path().join("zones.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert!(rows[0].starts_with(
        "zone,sector,sector_kind,tier,faces,area_m2,radius_m,alpha_max_deg,delta_max_mm"
    ));
    assert_eq!(rows.len(), seg.zones.len() + 1);
    for (row, z) in rows[1..].iter().zip(&seg.zones) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[0], z.name);
        let delta: f64 = cells[8].parse().unwrap();
        assert!(delta <= 20.0, "{row}");
    }
    // The curvature map shows developable green, positive red and negative blue; the zone
    // map one colour per zone.
    let img = image::open(dir.path().join("gaussian_top.png"))
        .unwrap()
        .to_rgb8();
    let share = |f: &dyn Fn(&image::Rgb<u8>) -> bool| {
        img.pixels().filter(|p| f(p)).count() as f64 / (img.width() * img.height()) as f64
    };
    let green = share(&|p| p[1] as i32 > p[0] as i32 + 60 && p[1] as i32 > p[2] as i32 + 60);
    let red = share(&|p| p[0] as i32 > p[1] as i32 + 80 && p[0] as i32 > p[2] as i32 + 80);
    let blue = share(&|p| p[2] as i32 > p[0] as i32 + 60 && p[2] as i32 > p[1] as i32 + 20);
    assert!(
        green > 0.05 && red > 0.005 && blue > 0.01,
        "{green} {red} {blue}"
    );
    let zones = image::open(dir.path().join("zones_unrolled.png"))
        .unwrap()
        .to_rgb8();
    let mut counts = std::collections::HashMap::<[u8; 3], usize>::new();
    for p in zones.pixels() {
        *counts.entry(p.0).or_default() += 1;
    }
    let areas = counts.values().filter(|c| **c > 500).count();
    assert!(
        areas > seg.zones.len(),
        "{areas} colour areas for {} zones",
        seg.zones.len()
    );
    for name in [
        "gaussian_unrolled.png",
        "mean_top.png",
        "mean_unrolled.png",
        "zones_top.png",
    ] {
        assert!(dir.path().join(name).exists(), "{name}");
    }
}

#[test]
fn cupola_develop_writes_the_sheets_the_model_and_the_report_within_target() {
    let dir = temp_dir("develop");
    let (ok, stdout, stderr) = cupola_says(&[
        "develop",
        root().join("assets/pisa/dome_quads.glb").to_str().unwrap(),
        "--scale",
        "100",
        "--dpi",
        "60",
        "--paper",
        "a4",
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    assert!(ok, "{stdout}{stderr}");
    // The summary, with its phase timings; the fresco was found through the model.
    for said in [
        "largest |La − Las|",
        "overlaps: none",
        "timings: read ",
        "; segmentation and development ",
        "writing ",
        "fresco 4096",
        "round 1 (",
        "against a budget of 20.0 mm",
        "most stretched edge",
    ] {
        assert!(stdout.contains(said), "{said}: {stdout}");
    }
    // Every zone in the report, within 2 mm at 1:100.
    let csv = std::fs::read_to_string(dir.path().join("development.csv")).unwrap();
    let mut zones = 0;
    // Zone names have no commas: the rows split plainly.
    for row in csv.lines().skip(1) {
        let r: Vec<&str> = row.split(',').collect();
        let (dla, dld): (f64, f64) = (r[3].parse().unwrap(), r[6].parse().unwrap());
        assert!(dla.abs() <= 0.002 && dld.abs() <= 0.002, "{:?}", r);
        assert!(dir.path().join(format!("zone_{}.png", r[0])).is_file());
        zones += 1;
    }
    assert!(zones >= 18, "{zones} zones");
    let collage = image::open(dir.path().join("collage.png"))
        .unwrap()
        .to_rgb8();
    assert!(
        collage.width() > 2 * collage.height(),
        "{:?}",
        collage.dimensions()
    );
    let model = cupola_core::io::gltf::read_meshes(&dir.path().join("developed.glb")).unwrap();
    assert_eq!(model.len(), zones);
    // The vector prints beside the sheets: a PDF on the A4 asked for (its pages 595 × 842
    // points, either way up), the DXF of the outlines.
    let pdf = std::fs::read(dir.path().join("development.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-") && pdf.ends_with(b"%%EOF"));
    let text = String::from_utf8_lossy(&pdf);
    assert!(text.contains("/MediaBox [0 0 595.27") || text.contains("/MediaBox [0 0 841.88"));
    assert!(!text.contains("/MediaBox [0 0 1190"), "an A3 page");
    let dxf = std::fs::read_to_string(dir.path().join("development.dxf")).unwrap();
    assert!(dxf.contains("SIDE_LA") && dxf.contains("S1-A1"));
    assert!(
        model
            .iter()
            .all(|m| m.mesh.uv0.len() == m.mesh.positions.len())
    );
    // A model without a texture (a dome rebuilt from a survey, the drum here) develops onto
    // blank sheets, and says so.
    let (ok, err) = cupola(&[
        "develop",
        root().join("assets/pisa/dome_quads.glb").to_str().unwrap(),
        "--node",
        "drum",
        "--no-zone-sheets",
        "-o",
        dir.path().join("drum").to_str().unwrap(),
    ]);
    assert!(
        ok && err.contains("drawn blank") && err.contains("--fresco"),
        "{err}"
    );
    // A summit cap above 10.8 m (the lantern's flaring ring): seen along the axis, as by
    // default, its rim and eye keep their lengths but what runs up it shrinks by half, past
    // the budget's 10 %: it is developed in gores with the rest, and the run says why. Allowed
    // that stretch, it stays one piece. Asked for a stereographic projection, which it is no
    // sphere for, it is refused with the reason, and nothing is written.
    let capped = |distortion: Option<&str>| {
        let out = dir
            .path()
            .join(format!("capped{}", distortion.unwrap_or("")));
        let mut args = vec![
            "develop",
            root().join("assets/pisa/dome_quads.glb").to_str().unwrap(),
            "--dpi",
            "20",
            "--no-zone-sheets",
            "--cap-above",
            "10.8",
            "-o",
            out.to_str().unwrap(),
        ]
        .into_iter()
        .map(str::to_owned)
        .collect::<Vec<_>>();
        if let Some(d) = distortion {
            args.extend(["--max-distortion".to_owned(), d.to_owned()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (ok, stdout, stderr) = cupola_says(&args);
        assert!(ok, "{stdout}{stderr}");
        let csv = std::fs::read_to_string(out.join("development.csv")).unwrap();
        (stdout, csv.lines().any(|l| l.starts_with("CAP,")))
    };
    let (said, cap) = capped(None);
    assert!(
        !cap && said.contains("The summit cap asked for is developed in gores")
            && said.contains("CAP: edges stretched by"),
        "{said}"
    );
    let report = std::fs::read_to_string(dir.path().join("capped/development.md")).unwrap();
    assert!(report.contains("developed in gores"), "{report}");
    let (said, cap) = capped(Some("60"));
    assert!(cap && said.contains("against 60.0 %"), "{said}");
    let tight = dir.path().join("tight");
    let (ok, err) = cupola(&[
        "develop",
        root().join("assets/pisa/dome_quads.glb").to_str().unwrap(),
        "--dpi",
        "60",
        "--cap-above",
        "10.8",
        "--cap-projection",
        "stereographic",
        "-o",
        tight.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("the summit cap: the cap is no sphere"),
        "{err}"
    );
    assert!(!tight.exists(), "a refused development left a folder");
}

/// A frustum of a cone, R 5 m at its rim, 2.5 m at the top, 6 m high (its generator 6.5 m,
/// its apex at 12 m), painted inside: 180 × 40 quads.
pub fn conical_roof() -> cupola_core::geometry::Mesh {
    let (columns, rows) = (180u32, 40u32);
    let mut mesh = cupola_core::geometry::Mesh::default();
    for i in 0..=columns {
        let theta = std::f64::consts::TAU * i as f64 / columns as f64;
        for j in 0..=rows {
            let t = j as f64 / rows as f64;
            let (rho, y) = (5.0 - 2.5 * t, 6.0 * t);
            mesh.positions.push(glam::Vec3::new(
                (rho * theta.cos()) as f32,
                y as f32,
                (-rho * theta.sin()) as f32,
            ));
        }
    }
    let id = |i: u32, j: u32| i * (rows + 1) + j;
    for i in 0..columns {
        for j in 0..rows {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            mesh.indices.extend([a, d, c, a, c, b]);
        }
    }
    mesh.compute_normals();
    mesh
}

#[test]
fn cupola_develop_unrolls_a_conical_roof_whole_and_exactly() {
    let doc = cupola_core::io::gltf::Document {
        root_name: "roof".into(),
        nodes: vec![cupola_core::io::gltf::Node {
            name: "roof_intrados".into(),
            mesh: conical_roof(),
            material: 0,
            colors: Vec::new(),
        }],
        materials: vec![cupola_core::io::gltf::Material::matte(
            "plaster",
            [0.9, 0.9, 0.85, 1.0],
            None,
            true,
        )],
        images: Vec::new(),
    };
    let dir = temp_dir("develop-cone");
    let glb = dir.path().join("roof.glb");
    std::fs::write(&glb, cupola_core::io::gltf::write_glb(&doc)).unwrap();
    let out = dir.path().join("development");
    let (ok, stdout, stderr) = cupola_says(&[
        "develop",
        glb.to_str().unwrap(),
        "--scale",
        "50",
        "--dpi",
        "20",
        "--no-zone-sheets",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stdout}{stderr}");
    assert!(
        stdout.contains("1 zone: a cone, half-angle 22.6°, apex at 12.00 m")
            && stdout.contains("unrolled exactly"),
        "{stdout}"
    );
    // One row: the generator where it is cut (6.5 m) and the rim, the mesh's polygon of
    // 180 chords, both kept to a hundredth of a millimetre.
    let csv = std::fs::read_to_string(out.join("development.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 1, "{csv}");
    let number = |k: usize| rows[0][k].parse::<f64>().unwrap();
    let rim = 2.0 * 180.0 * 5.0 * (std::f64::consts::PI / 180.0).sin();
    assert!(
        (number(1) - 6.5).abs() < 1e-3 && (number(4) - rim).abs() < 1e-3,
        "{csv}"
    );
    assert!(number(3).abs() < 1e-5 && number(6).abs() < 1e-5, "{csv}");
    let report = std::fs::read_to_string(out.join("development.md")).unwrap();
    assert!(report.contains("unrolled exactly in one zone"), "{report}");
    // The Pisa dome is no cone: asked to unroll it as one, it is refused, nothing written.
    let refused = dir.path().join("refused");
    let (ok, stdout, stderr) = cupola_says(&[
        "develop",
        root().join("assets/pisa/dome_quads.glb").to_str().unwrap(),
        "--surface",
        "cone",
        "-o",
        refused.to_str().unwrap(),
    ]);
    assert!(
        !ok && stderr.contains("its profile is no straight line"),
        "{stdout}{stderr}"
    );
    assert!(!refused.exists());
}

#[test]
fn cupola_develop_of_the_neoria_scene_unrolls_its_vault() {
    // The scene names its vault as the surface to develop, at 1:50; `auto` reads it as a
    // vault (one level axis), keeps its intrados and unrolls it whole.
    let dir = temp_dir("develop-vault");
    let (ok, stdout, stderr) = cupola_says(&[
        "develop",
        root().join("scenes/neoria.ron").to_str().unwrap(),
        "--dpi",
        "20",
        "-o",
        dir.path().to_str().unwrap(),
    ]);
    assert!(ok, "{stdout}{stderr}");
    for said in [
        "node `vault`",
        "1:50 at 20 dpi",
        "web W1: a cylinder (developable)",
        "1 zones in 1 web(s): 1 unrolled exactly, 0 projected",
        "triangles left out",
        "against a budget of 10.0 mm",
        "overlaps: none",
    ] {
        assert!(stdout.contains(said), "{said}: {stdout}");
    }
    let csv = std::fs::read_to_string(dir.path().join("development.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|r| r.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 1, "{csv}");
    let r = &rows[0];
    // Up the profile the half turn of 5 m, along the axis the hall's 50 m.
    let (la, ld): (f64, f64) = (r[1].parse().unwrap(), r[4].parse().unwrap());
    assert!(
        (la - 5.0 * std::f64::consts::PI).abs() < 0.05 && (ld - 50.0).abs() < 0.05,
        "{r:?}"
    );
    let (dla, dld): (f64, f64) = (r[3].parse().unwrap(), r[6].parse().unwrap());
    assert!(dla.abs() <= 0.01 && dld.abs() <= 0.01, "{r:?}");
    let report = std::fs::read_to_string(dir.path().join("development.md")).unwrap();
    assert!(report.contains("# Development of the vault"), "{report}");
    for file in [
        "zone_W1.png",
        "collage.png",
        "developed.glb",
        "development.ron",
        "development.pdf",
        "development.dxf",
    ] {
        assert!(dir.path().join(file).is_file(), "{file}");
    }
    // Asked to read it as a dome, it is refused as one, and nothing is written.
    let refused = dir.path().join("as-dome");
    let (ok, err) = cupola(&[
        "develop",
        root().join("scenes/neoria.ron").to_str().unwrap(),
        "--surface",
        "dome",
        "-o",
        refused.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("nothing was written"), "{err}");
    assert!(!refused.exists());
}

#[test]
fn an_empty_survey_is_a_warning_that_names_the_file() {
    let dir = temp_dir("empty-survey");
    let csv = dir.path().join("none.csv");
    std::fs::write(&csv, "id,E,N,H,code\n").unwrap();
    let scene = dir.path().join("scene.ron");
    std::fs::write(
        &scene,
        format!(
            r#"(
    name: "empty survey",
    georeference: (crs: "GGRS87", origin: (e: 502130.0, n: 3929240.0, h: 0.6)),
    models: [(path: "{}")],
    survey: (file: "{}", accuracy_mm: 5.0),
)"#,
            root().join("assets/neoria/hall.glb").display(),
            csv.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("shot.png");
    let (ok, err) = cupola(&[
        "render",
        scene.to_str().unwrap(),
        "--size",
        "160x90",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("warning:") && err.contains("none.csv"),
        "{err}"
    );
    assert!(out.is_file());
}

fn cupola_out(args: &[&str]) -> (bool, String, String) {
    cupola_with(&[], args)
}

/// [`cupola_out`] with environment variables set (a model cache of the test's own).
pub(super) fn cupola_with(env: &[(&str, &Path)], args: &[&str]) -> (bool, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .current_dir(root())
        .envs(env.iter().copied())
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "cupola panicked: {err}");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        err,
    )
}

#[test]
fn cupola_reconstruct_rebuilds_the_hall_and_reports_its_accuracy() {
    let dir = temp_dir("cli-reconstruct");
    let model = dir.path().join("hall.glb");
    let (ok, out, err) = cupola_out(&[
        "reconstruct",
        "assets/neoria/survey.csv",
        "--scene",
        "scenes/neoria.ron",
        "--subdivide",
        "2",
        "--truth",
        "assets/neoria/hall_truth.glb",
        "-o",
        model.to_str().unwrap(),
    ]);
    assert!(ok, "{out}\n{err}");
    // Points, triangles, each wall's fit and the distance to the truth, with units.
    for want in [
        "810 points",
        "WALL_EAST_IN",
        "plane",
        "VAULT_IN",
        "cylinder R 5.000 m",
        "810 of 810 points are vertices",
        "triangles after 2 subdivision levels",
        "against assets/neoria/hall_truth.glb: RMS ",
    ] {
        assert!(out.contains(want), "{want:?} missing from:\n{out}");
    }
    let rms: f64 = out
        .split("RMS ")
        .last()
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .expect("an RMS figure");
    assert!(rms <= 10.0, "RMS {rms} mm");
    // Into a pipe, progress is lines, not a bar's frames.
    assert!(
        err.contains("reconstruct: fit, triangulate, subdivide\n")
            && err.contains("reconstruct: done in"),
        "no progress lines: {err}"
    );
    assert!(!err.contains('\r'), "progress frames in a log: {err:?}");
    let nodes = cupola_core::io::gltf::read_meshes(&model).unwrap();
    for want in [
        "wall_east",
        "gable_north",
        "vault",
        "floor",
        "window_west_3",
        "opening_west_door",
        "damage_vault_collapse",
    ] {
        assert!(nodes.iter().any(|n| n.name == want), "no node {want}");
    }
    // The model is in the scene's frame: the same vertices as the shipped hall's wall.
    let shipped =
        cupola_core::io::gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let wall = |m: &[cupola_core::io::gltf::NamedMesh]| {
        m.iter()
            .find(|n| n.name == "wall_east")
            .unwrap()
            .mesh
            .positions
            .clone()
    };
    assert_eq!(wall(&nodes), wall(&shipped));
}

#[test]
fn a_surveyed_dome_is_reconstructed_then_developed_within_budget_from_the_command_line() {
    let dir = temp_dir("cli-surveyed-dome");
    let model = dir.path().join("dome.glb");
    let (ok, out, err) = cupola_out(&[
        "reconstruct",
        "assets/pisa/dome_survey.csv",
        "--scene",
        "scenes/pisa_dome.ron",
        "-o",
        model.to_str().unwrap(),
    ]);
    assert!(ok, "{out}\n{err}");
    for want in [
        "free-form (over oval dome)",
        "spline meridian over an elliptical plan",
        "624 of 624 points are vertices",
    ] {
        assert!(out.contains(want), "{want:?} missing from:\n{out}");
    }
    assert!(!out.contains("NaN"), "{out}");
    let developed = dir.path().join("development");
    let (ok, out, err) = cupola_out(&[
        "develop",
        model.to_str().unwrap(),
        "--scale",
        "100",
        "--no-zone-sheets",
        "-o",
        developed.to_str().unwrap(),
    ]);
    assert!(ok, "{out}\n{err}");
    assert!(err.contains("drawn blank"), "{err}");
    assert!(
        !err.contains('\r') && err.contains("write: done in"),
        "progress frames in a log: {err:?}"
    );
    assert!(out.contains("against a budget of 20.0 mm"), "{out}");
    assert!(developed.join("collage.png").exists());
    // A truth in another frame is named as such: the hall's survey about its own middle.
    let (ok, out, err) = cupola_out(&[
        "reconstruct",
        "assets/neoria/survey.csv",
        "--truth",
        "assets/neoria/hall_truth.glb",
        "-o",
        dir.path().join("hall.glb").to_str().unwrap(),
    ]);
    assert!(ok, "{out}\n{err}");
    assert!(
        err.contains("probably in another frame") && err.contains("--scene"),
        "{err}"
    );
    // Its vault's 15° chords ask for a level more than the default two.
    assert!(
        out.contains("3 subdivision levels (2 by default; more for the curved surfaces' facets"),
        "{out}"
    );
    // A surface made as the kind asked for, and a kind that is none refused by name.
    let (ok, out, err) = cupola_out(&[
        "reconstruct",
        "assets/neoria/survey.csv",
        "--scene",
        "scenes/neoria.ron",
        "--kind",
        "VAULT_IN=free-form",
        "-o",
        dir.path().join("hall.glb").to_str().unwrap(),
    ]);
    assert!(ok && out.contains("free-form (over"), "{out}\n{err}");
    let (ok, _, err) = cupola_out(&[
        "reconstruct",
        "assets/neoria/survey.csv",
        "--kind",
        "VAULT_IN=gothic",
    ]);
    assert!(
        !ok && err.contains("gothic") && err.contains("free-form"),
        "{err}"
    );
}

#[test]
fn cupola_reconstruct_refuses_bad_surveys_by_line_unless_lenient() {
    let dir = temp_dir("cli-reconstruct-bad");
    let csv = dir.path().join("field.csv");
    std::fs::write(
        &csv,
        "id;E;N;H;code\nA1;0,0;0,0;0,0;WALL_A_IN\nA2;4,0;0,0;0,0;WALL_A_IN\nA3;4,0;0,0;3,0;WALL_A_IN\nA4;0,0;0,0;3,0;WALL_A_IN\nA5;2,0;x;1,0;WALL_A_IN\nA6;2,0;0,0\n",
    )
    .unwrap();
    let out = dir.path().join("m.glb");
    let (ok, _, err) = cupola_out(&[
        "reconstruct",
        csv.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("field.csv:6") && err.contains("line 7"),
        "{err}"
    );
    assert!(!out.exists(), "a failed run wrote a model");
    let (ok, stdout, err) = cupola_out(&[
        "reconstruct",
        csv.to_str().unwrap(),
        "--lenient",
        "--origin",
        "0,0,0",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{stdout}\n{err}");
    assert!(
        err.contains("field.csv:6: left out") && err.contains("field.csv:7: left out"),
        "{err}"
    );
    assert!(stdout.contains("4 of 4 points are vertices"), "{stdout}");
    let (ok, _, err) = cupola_out(&["reconstruct", "/no/such/survey.csv"]);
    assert!(!ok && err.contains("/no/such/survey.csv"), "{err}");
    let (ok, _, err) = cupola_out(&[
        "reconstruct",
        csv.to_str().unwrap(),
        "--lenient",
        "--origin",
        "1,2",
    ]);
    assert!(!ok && err.contains("--origin"), "{err}");
}

#[test]
fn cupola_hotspots_lists_ids_titles_and_states_and_render_checks_them() {
    let (ok, out, err) = cupola_out(&["hotspots", "scenes/neoria.ron"]);
    assert!(ok, "{err}");
    for want in [
        "vault_crown",
        "The collapsed vault crown",
        "state: today",
        "state: Rebuilt crown in stone",
        "west_door",
        "east_patches",
        "state: Stone masonry (drawing)",
        // Each proposal's quantities: the crown fills its gap, the masonry lies over the cement.
        "m² of new surface where today has none; adds ",
        "4.6 m² over today's fabric, 1.5 cm from it on average (up to 1.5 cm); adds 0.069 m³",
    ] {
        assert!(out.contains(want), "{want:?} missing from:\n{out}");
    }
    let dir = temp_dir("cli-hotspot");
    let png = dir.path().join("x.png");
    let (ok, _, err) = cupola_out(&[
        "render",
        "scenes/neoria.ron",
        "--hotspot",
        "nave",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("no hotspot `nave`") && err.contains("vault_crown"),
        "{err}"
    );
    let (ok, _, err) = cupola_out(&[
        "render",
        "scenes/neoria.ron",
        "--hotspot",
        "west_door",
        "--state",
        "bricked",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(
        !ok && err.contains("no state `bricked`") && err.contains("Reopened (drawing)"),
        "{err}"
    );
}

#[test]
fn cupola_report_writes_a_page_that_references_only_its_own_files() {
    let dir = temp_dir("cli-report");
    let out = dir.path().join("report");
    // A note pinned in the scene's session, with a photo: listed in the report, the photo
    // copied beside the page.
    let sessions = dir.path().join("sessions");
    let photo = root().join("assets/neoria/ashlar_color.png");
    let note = cupola_core::visit::Measurement {
        name: "Salt bloom <east>".into(),
        kind: cupola_core::visit::MeasurementKind::Note {
            point: cupola_core::visit::PickedPoint {
                crs: cupola_core::georef::Enh::new(502_135.0, 3_929_279.0, 2.4),
                normal: [-1.0, 0.0, 0.0],
                source: cupola_core::visit::PointSource::Surface,
                uncertainty_m: 0.01,
            },
            text: "White efflorescence round the patches.\n\nSampled on 3 March.".into(),
            photo: Some(photo.display().to_string()),
        },
    };
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    cupola::session::write_session(
        &cupola::session::session_path(&sessions, &scene.name),
        &scene.name,
        &cupola::measure::Measurements {
            items: vec![note],
            next: 1,
            ..Default::default()
        },
    )
    .unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .current_dir(root())
        .env("CUPOLA_SESSION_DIR", &sessions)
        .args(["report", "scenes/neoria.ron", "--size", "320x180", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    let (stdout, err) = (
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr),
    );
    assert!(run.status.success(), "{stdout}\n{err}");
    assert!(stdout.contains("10 images"), "{stdout}");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    // Every hotspot with its description, every state with its image.
    for want in [
        "The collapsed vault crown",
        "The west door, blocked with cement",
        "Cement repairs on the east wall",
        "trap moisture",
        "Rebuilt crown in stone",
        "4.6 m² over today's fabric, 1.5 cm from it on average",
        "adds 0.069 m³ of fabric",
        "<h2>Notes</h2>",
        "Salt bloom &lt;east&gt;",
        "<p>Sampled on 3 March.</p>",
        "At E 502135.000, N 3929279.000, H 2.400",
    ] {
        assert!(html.contains(want), "{want:?} missing from the report");
    }
    // Nothing from elsewhere: no address, no stylesheet or script file, no link.
    assert!(!html.contains("://") && !html.contains("href=") && !html.contains("<script"));
    let sources: Vec<&str> = html
        .split("src=\"")
        .skip(1)
        .filter_map(|s| s.split('"').next())
        .collect();
    assert_eq!(sources.len(), 10, "{sources:?}");
    for s in sources {
        assert!(
            !s.contains("://") && !s.contains('/') && !s.contains(".."),
            "{s} is not beside the page"
        );
        let img = image::open(out.join(s)).unwrap_or_else(|e| panic!("{s}: {e}"));
        if !s.starts_with("note-") {
            assert_eq!((img.width(), img.height()), (320, 180));
            // Each view metered for itself: none all but black (the built crown closes the
            // hall), none blown out.
            let rgb = img.to_rgb8();
            let mean = rgb
                .pixels()
                .map(|p| 0.2126 * p[0] as f32 + 0.7152 * p[1] as f32 + 0.0722 * p[2] as f32)
                .sum::<f32>()
                / (320.0 * 180.0);
            assert!((60.0..210.0).contains(&mean), "{s} reads {mean:.0} of 255");
        }
    }
    // The same report as a PDF: its title, every image (the note's photo too), on A4 pages.
    let pdf = std::fs::read(out.join("report.pdf")).unwrap();
    let text = String::from_utf8_lossy(&pdf);
    assert!(text.starts_with("%PDF-"));
    assert!(text.contains("Neoria arsenal hall: restoration proposals"));
    assert_eq!(text.matches("/Subtype /Image").count(), 10);
    let pages = text.matches("/MediaBox [0 0 595.").count();
    assert!(pages >= 3, "{pages} A4 pages");
    let written: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
    assert_eq!(
        written.len(),
        12,
        "index.html, report.pdf, nine images and the note's photo, nothing else"
    );
    let (ok, _, err) = cupola_out(&[
        "report",
        "scenes/pisa_dome.ron",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!ok && err.contains("no hotspots"), "{err}");
}

#[test]
fn render_lighting_takes_a_preset_whose_name_holds_a_comma_and_lists_of_presets() {
    let scene = cupola_core::scene::load(&super::root().join("scenes/pisa_dome.ron")).unwrap();
    let out = std::path::Path::new("/tmp/dome.png");
    let one = cupola::cli::lighting_shots(&scene, "Interior, lamps", out, true).unwrap();
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].0, out);
    assert_eq!(one[0].1, (1, true));
    let both =
        cupola::cli::lighting_shots(&scene, "interior-midday,interior-lamps", out, false).unwrap();
    let files: Vec<_> = both.iter().map(|s| s.0.display().to_string()).collect();
    assert_eq!(
        files,
        [
            "/tmp/dome-interior-midday.png",
            "/tmp/dome-interior-lamps.png"
        ]
    );
    let e = cupola::cli::lighting_shots(&scene, "Interior, moon", out, true).unwrap_err();
    assert!(e.contains("Interior"), "{e}");
}

#[test]
fn cupola_bake_writes_a_preset_s_lightmaps_and_with_proposals_theirs() {
    let dir = temp_dir("bake-cli");
    // The hall's scene, its lightmaps written here.
    let text = std::fs::read_to_string(root().join("scenes/neoria.ron"))
        .unwrap()
        .replace(
            "../assets/neoria/lightmaps",
            &dir.path().display().to_string(),
        )
        .replace("\"../", &format!("\"{}/", root().display()));
    let scene = dir.path().join("hall.ron");
    std::fs::write(&scene, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(["bake", scene.to_str().unwrap(), "--preset", "noon"])
        .args(["--quality", "draft", "--proposals"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{said}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Today's lightmap and one for each proposal built, each reported with its rays.
    let noon = dir.path().join("noon");
    let today = noon.join("hall.hdr");
    let crown = noon.join("vault-crown--rebuilt-crown-in-stone/hall.hdr");
    for f in [
        &today,
        &crown,
        &noon.join("west-door--reopened-timber-leaves/hall.hdr"),
        &noon.join("east-patches--stone-masonry/hall.hdr"),
    ] {
        assert!(f.is_file(), "{} missing", f.display());
        assert!(said.contains(&f.display().to_string()), "{said}");
    }
    assert_eq!(said.matches("M rays/s").count(), 4, "{said}");
    assert!(!noon.join("vault-crown--rebuilt-crown-drawing").exists());
    let read = |p: &std::path::Path| cupola_core::lighting::read_lightmap(p).unwrap();
    assert_ne!(read(&today).texels, read(&crown).texels);
}

#[test]
fn cupola_bake_names_the_lamps_and_directional_lights_a_model_brings() {
    use super::loader::corpus::{chunks, glb};
    let dir = temp_dir("bake-model-lamps");
    let room = cupola_core::generate::LitRoom {
        side_m: 4.0,
        lamp_cd: 500.0,
    };
    let (mut json, bin) = chunks(&cupola_core::io::gltf::write_glb(&room.pedestal()));
    json["extensionsUsed"] = serde_json::json!(["KHR_lights_punctual"]);
    json["extensions"] = serde_json::json!({ "KHR_lights_punctual": { "lights": [
        { "type": "spot", "intensity": 500.0, "spot": { "outerConeAngle": 0.6 } },
        { "type": "directional", "intensity": 5000.0 },
    ] } });
    let nodes = json["nodes"].as_array_mut().unwrap();
    // Over the pedestal, turned to look down (a spot shines along its node's −Z).
    let half = std::f32::consts::FRAC_1_SQRT_2;
    nodes.push(
        serde_json::json!({ "name": "lamp", "translation": [1.2, 3.0, -1.2],
        "rotation": [-half, 0.0, 0.0, half],
        "extensions": { "KHR_lights_punctual": { "light": 0 } } }),
    );
    nodes.push(serde_json::json!({ "name": "sun",
        "extensions": { "KHR_lights_punctual": { "light": 1 } } }));
    let count = nodes.len();
    let root_node = nodes
        .iter()
        .position(|n| n["name"] == "pedestal" && n.get("children").is_some())
        .unwrap();
    for k in [count - 2, count - 1] {
        json["nodes"][root_node]["children"]
            .as_array_mut()
            .unwrap()
            .push(k.into());
    }
    std::fs::write(dir.path().join("pedestal.glb"), glb(&json, &bin)).unwrap();
    let scene = dir.path().join("pedestal.ron");
    std::fs::write(
        &scene,
        r#"(
    name: "Pedestal under its own lamp",
    georeference: (crs: "local grid", origin: (e: 0.0, n: 0.0, h: 0.0)),
    models: [(path: "pedestal.glb")],
    lighting: (
        folder: "lightmaps",
        texels_per_metre: 8.0,
        presets: [(name: "Dark", sun: Off, lamps: [], exposure_ev100: 6.0)],
    ),
)"#,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(["bake", scene.to_str().unwrap(), "--quality", "draft"])
        .output()
        .unwrap();
    let (said, warned) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{said}{warned}");
    assert!(
        said.contains(
            "pedestal.glb: 1 lamp(s) of its own (KHR_lights_punctual) light every preset"
        ),
        "{said}"
    );
    assert!(
        said.contains(
            "pedestal.glb: 1 directional light(s) of its own (KHR_lights_punctual) light every preset"
        ),
        "{said}"
    );
    assert!(!warned.contains("directional"), "{warned}");
    // The spot lights the pedestal's top.
    let lightmap =
        cupola_core::lighting::read_lightmap(&dir.path().join("lightmaps/dark/pedestal.hdr"))
            .unwrap();
    assert!(lightmap.texels.iter().any(|t| t.y > 1.0), "nothing lit");
}

#[test]
fn cupola_measure_reads_an_area_a_plane_an_offset_an_angle_and_heights_from_crs_points() {
    let spec = cupola_core::generate::arsenal::HallSpec::default();
    let g = cupola_core::generate::neoria_georef();
    let crs = |x: f32, y: f32, z: f32| {
        let p = g.to_crs(bevy::math::Vec3::new(x, y, z));
        format!("{:.4},{:.4},{:.4}", p.e, p.n, p.h)
    };
    let door = spec.west_door;
    let x = -spec.half_width - 0.1;
    // The 1 m × 1.2 m rectangle on the west door's cement, as in the window's test.
    let cement: Vec<String> = [(0.4, -0.5), (0.4, 0.5), (1.6, 0.5), (1.6, -0.5)]
        .iter()
        .map(|&(y, dz)| crs(x, y, door.center + dz))
        .collect();
    let cement = cement.join(" ");
    let wall = crs(-spec.half_width, 1.0, door.center - door.half_width - 0.6);
    let corner = |dz: f32, y: f32| crs(spec.half_width, y, spec.windows[2] + dz);
    let (w, sill, spring) = (spec.window_half_width, spec.window_sill, spec.window_spring);
    let angle = [corner(-w, sill), corner(w, sill), corner(w, spring)].join(";");
    let dir = temp_dir("cli-measure");
    let csv = dir.path().join("m.csv");
    let (ok, out, err) = cupola_out(&[
        "measure",
        "scenes/neoria.ron",
        "--area",
        &cement,
        "--plane",
        &cement,
        "--offset",
        &wall,
        "--angle",
        &angle,
        "--height",
        &corner(w, sill),
        "--level",
        "0.6",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{out}\n{err}");
    assert!(
        out.contains("Area 1: 1.2000 m² on the surface, 1.2000 m² on its plane"),
        "{out}"
    );
    assert!(out.contains("faces 90.0°"), "{out}");
    let rows = cupola_core::visit::parse_measurements_csv(&std::fs::read_to_string(&csv).unwrap())
        .unwrap();
    let kinds: Vec<&str> = rows.iter().map(|r| r.kind.as_str()).collect();
    assert_eq!(kinds, ["area", "angle", "height", "plane_offset"]);
    // The wall's face stands 0.1 m in front of the cement (as rebuilt from a survey good to
    // 5 mm a point); the sill meets the jamb square; the sill is at its design height above
    // the floor (H 0.60).
    assert!(
        (rows[3].offset.unwrap() - 0.1).abs() < 3e-3,
        "{:?}",
        rows[3]
    );
    assert!(
        (rows[1].angle_deg.unwrap() - 90.0).abs() < 1.0,
        "{:?}",
        rows[1]
    );
    assert!(
        (rows[2].height.unwrap() - sill as f64).abs() < 0.01,
        "{:?}",
        rows[2]
    );
    // As GeoJSON, by the file's extension, in the scene's CRS.
    let geojson = dir.path().join("m.geojson");
    let (ok, _, err) = cupola_out(&[
        "measure",
        "scenes/neoria.ron",
        "--area",
        &cement,
        "-o",
        geojson.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&geojson).unwrap()).unwrap();
    assert_eq!(
        json["crs"]["properties"]["name"],
        "urn:ogc:def:crs:EPSG::2100"
    );
    assert_eq!(json["features"][0]["properties"]["area_plane"], 1.2);
    // A point off every surface, or not a point, is refused with what is wrong.
    let (ok, _, err) = cupola_out(&["measure", "scenes/neoria.ron", "--angle", "1,2 3,4,5"]);
    assert!(!ok && err.contains("`1,2` is not a point"), "{err}");
    let far = crs(0.0, 30.0, -20.0);
    let (ok, _, err) = cupola_out(&[
        "measure",
        "scenes/neoria.ron",
        "--height",
        &far,
        "--level",
        "0",
    ]);
    assert!(!ok && err.contains("from every surface"), "{err}");
    let (ok, _, err) = cupola_out(&["measure", "scenes/neoria.ron"]);
    assert!(!ok && err.contains("nothing to measure"), "{err}");
}

#[test]
fn cupola_drawing_writes_a_plan_in_every_format_and_refuses_what_it_cannot_draw() {
    let dir = temp_dir("cli-drawing");
    let out = |name: &str| dir.path().join(name).to_str().unwrap().to_owned();
    let (pdf, svg, png, dxf) = (out("p.pdf"), out("p.svg"), out("p.png"), out("p.dxf"));
    let geojson = out("p.geojson");
    let (ok, said, err) = cupola_out(&[
        "drawing",
        "scenes/neoria.ron",
        "--plan",
        "1.5",
        "--scale",
        "100",
        "-o",
        &pdf,
        "-o",
        &svg,
        "-o",
        &png,
        "-o",
        &dxf,
        "-o",
        &geojson,
    ]);
    assert!(ok, "{said}\n{err}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&geojson).unwrap()).unwrap();
    assert_eq!(
        json["crs"]["properties"]["name"],
        "urn:ogc:def:crs:EPSG::2100"
    );
    let first = &json["features"][0]["geometry"]["coordinates"][0];
    assert!(
        (first[2].as_f64().unwrap() - 1.5).abs() < 1e-4,
        "on the plan's plane: {first}"
    );
    assert!(
        said.contains("Plan cut at H 1.500 m") && said.contains("at 1:100 on"),
        "{said}"
    );
    assert!(std::fs::read(&pdf).unwrap().starts_with(b"%PDF"));
    assert!(
        std::fs::read_to_string(&svg)
            .unwrap()
            .contains(r#"<g id="CUT">"#)
    );
    assert!(image::open(&png).is_ok());
    let today = std::fs::read_to_string(&dxf).unwrap();
    assert!(
        today.contains("CUT") && today.contains("GGRS87"),
        "the DXF names its CRS"
    );
    // The west door reopened: its cement infill is no longer cut.
    let (ok, reopened, err) = cupola_out(&[
        "drawing",
        "scenes/neoria.ron",
        "--plan",
        "1.5",
        "--hotspot",
        "west_door",
        "--state",
        "Reopened, timber leaves",
        "--no-shade",
        "-o",
        &out("reopened.dxf"),
    ]);
    assert!(ok, "{err}");
    let cut = |said: &str| {
        said.split(" cut lines")
            .nth(1)
            .unwrap_or("")
            .split(')')
            .next()
            .unwrap_or("")
            .to_owned()
    };
    assert!(!cut(&said).is_empty(), "{said}");
    assert_ne!(
        cut(&said),
        cut(&reopened),
        "the reopened door's cut differs from today's"
    );
    // Bad requests are refused with what is wrong.
    let (ok, _, err) = cupola_out(&[
        "drawing",
        "scenes/neoria.ron",
        "--plan",
        "1.5",
        "-o",
        "x.txt",
    ]);
    assert!(
        !ok && err.contains(".pdf, .svg, .png, .dxf or .geojson"),
        "{err}"
    );
    let (ok, _, err) = cupola_out(&[
        "drawing",
        "scenes/neoria.ron",
        "--section",
        "502130,3929260,502130,3929260",
        "-o",
        &pdf,
    ]);
    assert!(
        !ok && err.contains("the section's two ends are the same point"),
        "{err}"
    );
    let (ok, _, err) = cupola_out(&[
        "drawing",
        "scenes/neoria.ron",
        "--elevation",
        "up",
        "-o",
        &pdf,
    ]);
    assert!(!ok && err.contains("is not a side"), "{err}");
    let (ok, _, err) = cupola_out(&[
        "drawing",
        "scenes/neoria.ron",
        "--plan",
        "1.5",
        "--paper",
        "a4",
        "-o",
        &pdf,
    ]);
    assert!(!ok && err.contains("does not fit A4"), "{err}");
}

#[test]
fn cupola_flatness_reads_a_wall_s_face_and_the_vault_against_its_cylinder() {
    let dir = temp_dir("cli-flatness");
    let png = dir.path().join("wall.png");
    let (ok, said, err) = cupola_out(&[
        "flatness",
        "scenes/neoria.ron",
        "--node",
        "wall_east",
        "--facing",
        "west",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        said.contains("faces 270.0°") && said.contains("leans 0.0 mm per m"),
        "{said}"
    );
    assert!(image::open(&png).is_ok());
    // The vault's intrados: the design's 5 m radius, once its rims are left out.
    let (ok, said, err) = cupola_out(&[
        "flatness",
        "scenes/neoria.ron",
        "--node",
        "vault",
        "--cylinder",
        "--facing",
        "down",
    ]);
    assert!(ok, "{err}");
    assert!(said.contains("cylinder of radius 5.000 m"), "{said}");
    // Both faces at once: warned.
    let (ok, _, err) = cupola_out(&["flatness", "scenes/neoria.ron", "--node", "wall_east"]);
    assert!(ok && err.contains("give --facing"), "{err}");
    let (ok, _, err) = cupola_out(&["flatness", "scenes/neoria.ron", "--node", "nothing"]);
    assert!(
        !ok && err.contains("no node `nothing`") && err.contains("wall_east"),
        "{err}"
    );
}

#[test]
fn cupola_info_says_what_a_scene_a_model_a_survey_and_a_lightmap_hold() {
    let info = |f: &str| {
        let (ok, out, err) = cupola_out(&["info", f]);
        assert!(ok, "{f}: {err}");
        out
    };
    let scene = info("scenes/neoria.ron");
    for want in [
        "scene `Neoria arsenal hall`",
        "CRS GGRS87 / Greek Grid (EPSG:2100), local origin E 502130.000 N 3929240.000 H 0.600",
        "hall.glb: 28 nodes, 32012 triangles",
        "survey.csv: 810 points, stated accuracy 5 mm",
        "6 viewpoints (spawn: entrance), 3 hotspots, a tour of 10 stops",
        "lighting preset `Noon`: 1 of 1 model lightmaps baked, and the light of 3 of 3 proposals built",
    ] {
        assert!(scene.contains(want), "{want:?} missing:\n{scene}");
    }
    // The survey's own bounds, to the millimetre, inside the model's in the CRS.
    let survey = info("assets/neoria/survey.csv");
    assert!(survey.contains("810 points"), "{survey}");
    let bounds = |text: &str| -> Vec<f64> {
        let line = text
            .lines()
            .find(|l| l.contains("bounds in the CRS"))
            .unwrap();
        line.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-'))
            .filter_map(|w| w.parse::<f64>().ok())
            .filter(|v| v.abs() > 0.5)
            .collect()
    };
    let points = cupola_core::survey::read_csv(&root().join("assets/neoria/survey.csv")).unwrap();
    let min_e = points.iter().map(|p| p.position.e).fold(f64::MAX, f64::min);
    let max_h = points.iter().map(|p| p.position.h).fold(f64::MIN, f64::max);
    let b = bounds(&survey);
    assert!(
        (b[0] - min_e).abs() < 5e-4 && (b[5] - max_h).abs() < 5e-4,
        "{b:?}"
    );
    let m = bounds(&scene);
    assert!(
        m[0] <= b[0] && m[1] >= b[1] && m[2] <= b[2] && m[3] >= b[3],
        "{m:?} ⊉ {b:?}"
    );
    let model = info("assets/neoria/hall.glb");
    for want in [
        "glTF 2.0 model",
        "28 nodes with meshes",
        "TEXCOORD_1 on 28 of 28 meshes",
        "6 materials",
        "texture 1024×1024",
    ] {
        assert!(model.contains(want), "{want:?} missing:\n{model}");
    }
    let lightmap = info("assets/neoria/lightmaps/noon/hall.hdr");
    assert!(lightmap.contains("396 × 396 texels"), "{lightmap}");
    // A model's lights and glow.
    let dir = temp_dir("cli-info");
    let room = cupola_core::generate::LitRoom {
        side_m: 4.0,
        lamp_cd: 0.0,
    };
    let glowing = dir.path().join("glowing.glb");
    std::fs::write(
        &glowing,
        cupola_core::io::gltf::write_glb(&room.glowing(3000.0)),
    )
    .unwrap();
    let lit = info(glowing.to_str().unwrap());
    assert!(lit.contains("glows 3000.0 3000.0 3000.0 cd/m²"), "{lit}");
    // Bad input: an error naming the file, no panic.
    let cut = dir.path().join("cut.glb");
    let bytes = std::fs::read(root().join("assets/neoria/hall.glb")).unwrap();
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let notes = dir.path().join("notes.txt");
    std::fs::write(&notes, "not a model").unwrap();
    let bad_csv = dir.path().join("bad.csv");
    std::fs::write(&bad_csv, "id,E,N,H,code\nP1,502130.0,north,1.0,W1\n").unwrap();
    for (f, says) in [
        (cut.to_str().unwrap(), "cut.glb"),
        (notes.to_str().unwrap(), "not a file Cupola reads"),
        ("no/such/file.ron", "no such file"),
    ] {
        let (ok, _, err) = cupola_out(&["info", f]);
        assert!(!ok && err.contains(says), "{f}: {err}");
    }
    // A survey row that cannot be read is left out and said, with its line.
    let (ok, out, _) = cupola_out(&["info", bad_csv.to_str().unwrap()]);
    assert!(
        ok && out.contains("0 points") && out.contains("line 2"),
        "{out}"
    );
}

#[test]
fn cupola_measure_snaps_to_today_s_fabric_not_to_a_hidden_proposal() {
    // A point 4 mm off the east wall's proposed masonry, which lies 1.5 cm from today's
    // cement: measured today, it falls on the cement, not on the hidden proposal.
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let placed = cupola_core::restoration::placed_meshes(&scene).unwrap();
    let proposal = placed
        .iter()
        .find(|m| m.name == "restoration_masonry_patches_east")
        .unwrap();
    let t = proposal.mesh.triangle(0);
    let centre = (t[0] + t[1] + t[2]) / 3.0;
    let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
    // Towards the hall's inside (−X: the east wall's inner face looks west).
    let n = if n.x > 0.0 { -n } else { n };
    let g = &scene.georeference;
    let at = |p: glam::Vec3| {
        let c = g.to_crs(p);
        format!("{:.4},{:.4},{:.4}", c.e, c.n, c.h)
    };
    let near = centre + n * 0.004;
    let line = vec![format!("{} {}", at(near), at(near + glam::Vec3::Y * 0.3))];
    let got = cupola::cli::measure::measure(
        &scene,
        &cupola::cli::measure::Request {
            polylines: &line,
            areas: &[],
            angles: &[],
            heights: &[],
            level: None,
            planes: &[],
            offsets: &[],
            output: None,
        },
    )
    .unwrap();
    let cupola_core::visit::MeasurementKind::Polyline { points, .. } = &got[0].kind else {
        panic!("{got:?}");
    };
    let picked = g.to_local_f64(points[0].crs).as_vec3();
    // On the proposal's face it would be 0 (the foot of the point 4 mm off it).
    let from_proposal = (picked - centre).dot(n);
    assert!(
        from_proposal.abs() > 0.005,
        "snapped {from_proposal:.4} m from the proposal's face: to the proposal, not today's cement"
    );
}
