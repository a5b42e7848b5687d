//! Cupola's integration tests, one binary (every test binary links Bevy again).

mod cli;
mod dome;
mod dome_plugin;
mod generate;
mod measure;
mod navigation;
mod render;
mod scene_files;
mod scene_plugin;
mod survey;

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cupola-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Where render tests keep their PNGs for people to look at.
pub fn render_dir() -> PathBuf {
    let d = root().join("target/render-tests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The bundled hall as it stands today (proposed restorations left out), as one BVH: what
/// the app walks on and picks against.
pub fn hall_today() -> cupola::bvh::Bvh {
    let meshes = cupola::gltf_io::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let refs: Vec<&cupola::mesh::Mesh> = meshes
        .iter()
        .filter(|m| !m.name.starts_with("restoration_"))
        .map(|m| &m.mesh)
        .collect();
    cupola::bvh::Bvh::build(&refs)
}
