//! Cupola's integration tests, one binary (every test binary links Bevy again).

mod cli;
mod development;
mod dome_plugin;
mod hotspots;
mod loader;
mod look;
mod measure;
mod navigation;
mod placement;
mod reconstruction;
mod render;
mod scene_plugin;
mod survey;
mod tasks;

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory for one test (its name starts with `name`), removed when
/// dropped.
pub fn temp_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("cupola-{name}-"))
        .tempdir()
        .expect("a temporary directory")
}

/// Where render tests keep their PNGs for people to look at.
pub fn render_dir() -> PathBuf {
    let d = root().join("target/render-tests");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The bundled hall as it stands today (proposed restorations left out), as one BVH: what
/// the app walks on and picks against.
pub fn hall_today() -> cupola_core::geometry::bvh::Bvh {
    cupola_core::survey::reconstruct::truth_today(&root().join("assets/neoria/hall.glb")).unwrap()
}
