//! The command line refuses bad input with a message naming the file, and never panics.

use super::temp_dir;
use std::process::Command;

fn cupola(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "cupola panicked: {err}");
    (out.status.success(), err)
}

#[test]
fn bad_files_are_refused_by_name() {
    let dir = temp_dir("cli");
    let broken = dir.join("broken.glb");
    std::fs::write(&broken, b"not a model at all").unwrap();
    let (ok, err) = cupola(&["view", broken.to_str().unwrap()]);
    assert!(
        !ok && err.contains("broken.glb") && err.contains("not a valid glTF"),
        "{err}"
    );

    let bad_scene = dir.join("bad.ron");
    std::fs::write(
        &bad_scene,
        "(name: \"x\", georeference: (crs: \"c\", origin: (e: 1.0, n: 2.0, h: oops)))",
    )
    .unwrap();
    let (ok, err) = cupola(&["render", bad_scene.to_str().unwrap(), "-o", "/tmp/x.png"]);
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
        "/tmp/x.png",
    ]);
    assert!(!ok && err.contains("outside"), "{err}");
}

#[test]
fn generate_writes_the_demo_files() {
    let dir = temp_dir("generate-cli");
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(["generate", "--root"])
        .arg(&dir)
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
        let p = dir.join("assets/neoria").join(f);
        assert!(
            p.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{} missing",
            p.display()
        );
    }
    // Nothing half-written is left behind.
    let leftovers: Vec<_> = std::fs::read_dir(dir.join("assets/neoria"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn the_readme_lists_every_control_of_the_help_overlay() {
    let readme = std::fs::read_to_string(super::root().join("README.md")).unwrap();
    for (keys, what) in cupola::app::ui::CONTROLS {
        let row = format!("| {keys} | {what} |");
        assert!(
            readme.contains(&row),
            "README lacks the control row `{row}`"
        );
    }
}
