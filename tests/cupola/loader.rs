//! Bevy's own glTF loader on the mutation corpus: what Cupola's reader accepts, Bevy's loader
//! reads or refuses too — it never panics, so a model that passed Cupola's check cannot crash
//! the walkthrough as it loads. (What Cupola's reader refuses never reaches Bevy.)

use super::root;
use bevy::asset::{AssetPlugin, LoadState, UnapprovedPathMode};
use bevy::prelude::*;

#[path = "../../crates/cupola_core/tests/core/corpus.rs"]
pub mod corpus;

/// Panics on the threads that run asset loaders, counted while the test runs.
static LOADER_PANICS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

#[test]
fn bevys_gltf_loader_reads_or_refuses_every_model_cupola_accepts() {
    // Bevy catches a loader's panic and fails the load, but the panic is printed on the way:
    // a backtrace a user would see. Count those of the loader threads (other tests' panics,
    // on other threads, pass through).
    let previous = std::sync::Arc::new(std::panic::take_hook());
    let chained = previous.clone();
    std::panic::set_hook(Box::new(move |info| {
        let loader = std::thread::current()
            .name()
            .is_some_and(|n| n.starts_with("IO Task Pool"));
        if loader {
            LOADER_PANICS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        }
        chained(info);
    }));
    let dir = super::temp_dir("loader-corpus");
    let mut app = App::new();
    app.add_plugins((
        MinimalPlugins,
        AssetPlugin {
            file_path: dir.path().to_string_lossy().into_owned(),
            unapproved_path_mode: UnapprovedPathMode::Allow,
            ..default()
        },
    ))
    .init_asset::<Mesh>()
    .init_asset::<StandardMaterial>()
    .init_asset::<Image>()
    .init_asset::<bevy::world_serialization::WorldAsset>()
    .init_asset::<bevy::mesh::skinning::SkinnedMeshInverseBindposes>()
    .add_plugins(bevy::gltf::GltfPlugin::default());
    app.finish();
    app.cleanup();
    // The hall's textures sit beside it: copied, so cases that keep their images find them.
    for entry in std::fs::read_dir(root().join("assets/neoria")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "png") {
            std::fs::copy(&path, dir.path().join(path.file_name().unwrap())).unwrap();
        }
    }
    let (mut loaded, mut failed, mut accepted) = (0, 0, 0);
    for (k, (what, bytes)) in corpus::model_cases().iter().enumerate() {
        let name = format!("case{k}.glb");
        let path = dir.path().join(&name);
        std::fs::write(&path, bytes).unwrap();
        if cupola_core::io::gltf::check_model(&path).is_err() {
            continue;
        }
        accepted += 1;
        let handle: Handle<bevy::gltf::Gltf> = app.world().resource::<AssetServer>().load(name);
        let mut frames = 0;
        loop {
            app.update();
            let state = app.world().resource::<AssetServer>().load_state(&handle);
            match state {
                LoadState::Loaded => {
                    loaded += 1;
                    break;
                }
                LoadState::Failed(e) => {
                    println!("refused by Bevy: {what}: {e}");
                    failed += 1;
                    break;
                }
                _ => {}
            }
            frames += 1;
            // A loader that panicked never reports: it shows as a load that never ends.
            assert!(frames < 5000, "{what}: Bevy's loader never finished");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
    }
    println!("{accepted} accepted by Cupola: {loaded} loaded by Bevy, {failed} refused");
    assert!(accepted > 50 && loaded > 0, "{accepted} {loaded}");
    let panics = LOADER_PANICS.load(std::sync::atomic::Ordering::SeqCst);
    assert_eq!(
        panics, 0,
        "Bevy's loader panicked on {panics} models Cupola accepted"
    );
}
