//! The core's invariant that the compiler cannot see across crates: no Bevy crate anywhere in
//! its dependency tree (normal and build dependencies), as `cargo tree` resolves it.

use super::root;

#[test]
fn the_core_depends_on_no_bevy_crate() {
    let out = std::process::Command::new(env!("CARGO"))
        .current_dir(root())
        .args([
            "tree",
            "--offline",
            "--locked",
            "-p",
            "cupola_core",
            "-e",
            "normal,build",
            "--prefix",
            "none",
            "--format",
            "{p}",
        ])
        .output()
        .expect("cargo runs");
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let crates: Vec<&str> = tree.lines().filter(|l| !l.trim().is_empty()).collect();
    assert!(
        crates.iter().any(|l| l.starts_with("cupola_core ")) && crates.len() > 10,
        "cargo tree listed too little to judge: {tree}"
    );
    let bevy: Vec<&&str> = crates
        .iter()
        .filter(|l| l.starts_with("bevy") || l.starts_with("wgpu") || l.starts_with("winit"))
        .collect();
    assert!(bevy.is_empty(), "the core depends on {bevy:?}");
}
