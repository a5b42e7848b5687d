//! The core's integration tests, over the bundled demo files: no Bevy, so
//! `cargo test -p cupola_core` runs them without compiling it.

mod analytic;
mod clouds;
mod corpus;
mod development;
mod dome;
mod dome_corpus;
mod drawings;
mod flatness;
mod generate;
mod glow;
mod lighting;
mod measuring;
mod modules;
mod mutations;
mod no_bevy;
mod own_uv1;
mod packed;
mod plain_hall;
mod prints;
mod quantities;
mod reconstruct;
mod scans;
mod scene_files;
mod shapes;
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

/// A DXF's records as any reader splits them: each group `0` starts one (its value the
/// record's type), the pairs after it are its own. Checks that the file is pairs of lines
/// ending in `EOF`.
pub fn dxf_records(text: &str) -> Vec<(String, Vec<(u16, String)>)> {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    assert!(lines.len().is_multiple_of(2), "a DXF is pairs of lines");
    let mut records: Vec<(String, Vec<(u16, String)>)> = Vec::new();
    for pair in lines.chunks(2) {
        let code: u16 = pair[0].parse().expect("a group code");
        if code == 0 {
            records.push((pair[1].to_owned(), Vec::new()));
        } else if let Some(last) = records.last_mut() {
            last.1.push((code, pair[1].to_owned()));
        }
    }
    assert_eq!(records.last().map(|r| r.0.as_str()), Some("EOF"));
    records
}

/// The number at group `code` of a DXF record's pairs (a coordinate, a height).
pub fn dxf_number(pairs: &[(u16, String)], code: u16) -> f64 {
    pairs
        .iter()
        .find(|(c, _)| *c == code)
        .unwrap_or_else(|| panic!("no group {code} in {pairs:?}"))
        .1
        .parse()
        .unwrap()
}
mod cone_corpus;
