//! A corpus of broken files made from the bundled ones by deterministic mutations: every one
//! is either read or refused with an error — never a panic, never a hang, never an
//! allocation of what a lying size declares.

use super::corpus::model_cases;
use super::{root, temp_dir};
use cupola_core::generate::Rng;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::{Duration, Instant};

/// Each case within this long (the bundled hall reads in well under a second).
const PER_CASE: Duration = Duration::from_secs(5);

/// Runs `read` on a case; fails the test, naming the case, on a panic or a case too slow.
pub(super) fn survive<T>(what: &str, read: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = catch_unwind(AssertUnwindSafe(read))
        .unwrap_or_else(|_| panic!("{what}: the reader panicked"));
    assert!(
        start.elapsed() < PER_CASE,
        "{what}: took {:?}",
        start.elapsed()
    );
    out
}

#[test]
fn broken_models_are_read_or_refused_never_a_panic_or_a_hang() {
    let dir = temp_dir("mutations-glb");
    let cases = model_cases();
    assert!(cases.len() >= 250, "{} cases", cases.len());
    let (mut read, mut refused) = (0, 0);
    for (k, (what, bytes)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("case{k}.glb"));
        std::fs::write(&path, bytes).unwrap();
        if std::env::var_os("CUPOLA_MUTATION_TRACE").is_some() {
            eprintln!("case {k}: {what}");
        }
        let outcome = survive(what, || cupola_core::io::gltf::read_meshes(&path));
        match outcome {
            Ok(meshes) => {
                // What is read is a valid mesh.
                for m in &meshes {
                    m.mesh
                        .validate()
                        .unwrap_or_else(|e| panic!("{what}: read invalid: {e}"));
                }
                read += 1;
            }
            Err(e) => {
                assert!(!e.is_empty(), "{what}: an empty message");
                refused += 1;
            }
        }
        let _ = survive(what, || cupola_core::io::gltf::node_names(&path));
    }
    // Positions of bytes are no glTF positions (and Bevy's loader panics on them).
    let k = cases
        .iter()
        .position(|(what, _)| what == "float components read as bytes")
        .unwrap();
    let e =
        cupola_core::io::gltf::read_meshes(&dir.path().join(format!("case{k}.glb"))).unwrap_err();
    assert!(e.contains("three floats"), "{e}");
    println!(
        "{} broken models: {read} read, {refused} refused",
        cases.len()
    );
    assert!(refused > 50 && read > 10, "{read} read, {refused} refused");
}

#[test]
fn broken_scenes_are_read_or_refused_never_a_panic() {
    let original = std::fs::read_to_string(root().join("scenes/neoria.ron")).unwrap();
    // The copy resolves its paths where the bundled scene does.
    let dir = temp_dir("mutations-ron");
    let base = root().join("scenes");
    let text = original.replace("\"../", &format!("\"{}/../", base.display()));
    let mut rng = Rng::new(0x52_4F_4E);
    let mut cases: Vec<(String, String)> = Vec::new();
    let chars: Vec<char> = text.chars().collect();
    for _ in 0..60 {
        let at = (rng.unit() * chars.len() as f64) as usize;
        cases.push((format!("cut at char {at}"), chars[..at].iter().collect()));
    }
    for _ in 0..120 {
        let at = (rng.unit() * chars.len() as f64) as usize;
        let to = ['(', ')', ',', ':', '"', '0', '-', 'e', ' ', '\n', 'x', '[']
            [(rng.next_u64() % 12) as usize];
        let mut c = chars.clone();
        c[at] = to;
        cases.push((format!("char {at} set to {to:?}"), c.into_iter().collect()));
    }
    for (what, from, to) in [
        ("a NaN easting", "e: 502130.0,", "e: NaN,"),
        ("an infinite height", "h: 0.6)", "h: inf)"),
        ("a missing model", "hall.glb", "nowhere.glb"),
        ("a missing survey", "survey.csv", "nowhere.csv"),
        (
            "the origin as a tuple",
            "origin: (e: 502130.0, n: 3929240.0, h: 0.6)",
            "origin: (502130.0, 3929240.0, 0.6)",
        ),
    ] {
        cases.push((what.to_string(), text.replacen(from, to, 1)));
    }
    let (mut read, mut refused) = (0, 0);
    for (k, (what, t)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("case{k}.ron"));
        std::fs::write(&path, t).unwrap();
        match survive(what, || cupola_core::scene::load(&path)) {
            Ok(_) => read += 1,
            Err(e) => {
                let shown = e.to_string();
                assert!(shown.contains(&format!("case{k}.ron")), "{what}: {shown}");
                refused += 1;
            }
        }
    }
    println!(
        "{} broken scenes: {read} read, {refused} refused",
        cases.len()
    );
    assert!(refused > 100, "{read} read, {refused} refused");
}
