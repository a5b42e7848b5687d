//! The core's integration tests, over the bundled demo files: no Bevy, so
//! `cargo test -p cupola_core` runs them without compiling it.

mod analytic;
mod corpus;
mod development;
mod dome;
mod dome_corpus;
mod generate;
mod glow;
mod lighting;
mod modules;
mod mutations;
mod no_bevy;
mod own_uv1;
mod plain_hall;
mod prints;
mod reconstruct;
mod scene_files;
mod surveyed;
mod threads;
mod unwrap;
mod vault_corpus;

use std::path::Path;

/// The repository root (the workspace's, where `assets/` and `scenes/` are).
pub fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// A fresh temporary directory for one test (its name starts with `name`), removed when
/// dropped.
pub fn temp_dir(name: &str) -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix(&format!("cupola-{name}-"))
        .tempdir()
        .expect("a temporary directory")
}
