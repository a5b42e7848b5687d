//! Screenshots once the scene is really on screen: the base of `cupola render`, of
//! `cupola view --screenshot` and of every render test.
//!
//! "Ready" means: every model loaded and spawned, collision built, and the render world's
//! pipeline cache with nothing left to compile for [`SETTLE_FRAMES`] frames in a row. A fixed
//! frame count is not enough: software Vulkan (lavapipe) compiles pipelines for seconds and
//! draws black until it is done. The PNG is written atomically, then the app exits; a scene
//! that fails to load, or never gets ready within [`TIMEOUT_SECS`], exits with an error.

use crate::scene::SceneStatus;
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use bevy::render::render_resource::PipelineCache;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::render::{Render, RenderApp, RenderSystems};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

pub const SETTLE_FRAMES: u32 = 8;
/// Generous: the software renderer on a busy machine (the whole test suite beside it) can take
/// minutes to compile a scene's pipelines.
pub const TIMEOUT_SECS: f32 = 480.0;

/// Captures one screenshot of `target` to `path` when the scene is ready, then exits.
pub struct CapturePlugin {
    pub path: PathBuf,
}

/// More shots of the same view after the first, each under a lighting preset (its index and
/// whether baked), switched in place in the running app (`cupola render --lighting a,b`):
/// each shot's file, and the lighting to show for it.
#[derive(Resource, Clone, Debug, Default)]
pub struct LightingShots(pub Vec<LightingShot>);

/// A shot's file and its lighting preset (index, baked).
pub type LightingShot = (PathBuf, (usize, bool));

/// What to capture; the app inserts it (the primary window, or the offscreen image).
#[derive(Resource, Clone, Debug)]
pub struct CaptureTarget(pub RenderTarget);

/// Pipelines still compiling, mirrored from the render world.
#[derive(Resource, Clone, Default)]
struct PipelinesWaiting(Arc<AtomicUsize>);

#[derive(Resource)]
struct CaptureProgress {
    path: PathBuf,
    settled: u32,
    requested: bool,
    elapsed: f32,
    /// Shots written so far.
    done: usize,
}

impl Plugin for CapturePlugin {
    fn build(&self, app: &mut App) {
        let waiting = PipelinesWaiting::default();
        app.insert_resource(waiting.clone())
            .insert_resource(CaptureProgress {
                path: self.path.clone(),
                settled: 0,
                requested: false,
                elapsed: 0.0,
                done: 0,
            })
            .init_resource::<LightingShots>()
            .add_systems(
                Update,
                (switch_lighting_for_next_shot, capture_when_ready).chain(),
            );
        if let Some(render_app) = app.get_sub_app_mut(RenderApp) {
            render_app.insert_resource(waiting).add_systems(
                Render,
                count_waiting_pipelines.in_set(RenderSystems::Cleanup),
            );
        }
    }
}

fn count_waiting_pipelines(cache: Res<PipelineCache>, waiting: Res<PipelinesWaiting>) {
    waiting
        .0
        .store(cache.waiting_pipelines().count(), Ordering::Relaxed);
}

#[allow(clippy::too_many_arguments)]
fn capture_when_ready(
    mut commands: Commands,
    time: Res<Time<Real>>,
    status: Res<SceneStatus>,
    waiting: Res<PipelinesWaiting>,
    target: Option<Res<CaptureTarget>>,
    dome: Option<Res<crate::dome::DomeAnalysis>>,
    overlay: Option<Res<crate::dome::DomeOverlay>>,
    scene: Option<Res<crate::scene::CurrentScene>>,
    development: Option<(
        Res<crate::dome::development::Developments>,
        Res<crate::dome::development::DevelopOnStart>,
    )>,
    reconstruction: Option<(
        Res<crate::reconstruction::Reconstructions>,
        Res<crate::reconstruction::ReconstructOnStart>,
    )>,
    (mut progress, shots): (ResMut<CaptureProgress>, Res<LightingShots>),
    mut exit: MessageWriter<AppExit>,
) {
    progress.elapsed += time.delta_secs();
    if let SceneStatus::Failed(e) = &*status {
        error!("cannot render: {e}");
        exit.write(AppExit::error());
        return;
    }
    if progress.elapsed > TIMEOUT_SECS {
        error!("the scene was not ready after {TIMEOUT_SECS} s ({status:?})");
        exit.write(AppExit::error());
        return;
    }
    if progress.requested || !status.is_ready() {
        return;
    }
    // A dome view (or its principal directions) waits for the segmentation, a development
    // asked for at start for the development and the segmentation under it.
    let mut runs = Vec::new();
    if let Some(dome) = &dome {
        let shown = overlay.as_ref().is_some_and(|o| o.needs_segmentation());
        // The scene's own surface (a vault) is developed with no segmentation under it.
        let own = scene
            .as_ref()
            .is_some_and(|s| crate::dome::development::own_surface(&s.0).is_some());
        if shown || (development.is_some() && !own) {
            runs.push(run_done(
                &dome.run.status,
                dome.run.is_running() || dome.result.is_none(),
                "segment the dome",
            ));
        }
    }
    if let Some((developments, _)) = &development {
        runs.push(run_done(
            &developments.run.status,
            developments.run.is_running() || developments.result.is_none(),
            "develop the dome",
        ));
    }
    if let Some((r, _)) = &reconstruction {
        runs.push(run_done(
            &r.run.status,
            r.run.is_running() || !r.shown,
            "reconstruct the survey",
        ));
    }
    for run in runs {
        match run {
            Err(e) => {
                error!("{e}");
                exit.write(AppExit::error());
                return;
            }
            Ok(false) => return,
            Ok(true) => {}
        }
    }
    let Some(target) = target else { return };
    if waiting.0.load(Ordering::Relaxed) == 0 {
        progress.settled += 1;
    } else {
        progress.settled = 0;
    }
    if progress.settled < SETTLE_FRAMES {
        return;
    }
    progress.requested = true;
    let out = if progress.done == 0 {
        progress.path.clone()
    } else {
        shots.0[progress.done - 1].0.clone()
    };
    let last = progress.done == shots.0.len();
    commands.spawn(Screenshot(target.0.clone())).observe(
        move |shot: On<ScreenshotCaptured>,
              mut exit: MessageWriter<AppExit>,
              mut progress: ResMut<CaptureProgress>| match save_png(&shot.image, &out) {
            Ok(()) => {
                info!("wrote {}", out.display());
                if last {
                    exit.write(AppExit::Success);
                } else {
                    // The next shot once its light is in and has settled.
                    progress.done += 1;
                    progress.requested = false;
                    progress.settled = 0;
                }
            }
            Err(e) => {
                error!("{e}");
                exit.write(AppExit::error());
            }
        },
    );
}

/// Asks for the next shot's lighting as soon as the previous shot is written.
fn switch_lighting_for_next_shot(
    progress: Res<CaptureProgress>,
    shots: Res<LightingShots>,
    mut asked: Local<usize>,
    mut choose: MessageWriter<crate::lighting::ChooseLighting>,
) {
    if progress.done > *asked
        && let Some((_, (preset, baked))) = shots.0.get(progress.done - 1)
    {
        *asked = progress.done;
        choose.write(crate::lighting::ChooseLighting {
            preset: *preset,
            baked: *baked,
        });
    }
}

/// Whether a background run the shot waits for is done: what to say when it failed, else
/// whether it has finished with a result (`pending` while it runs or has none yet).
fn run_done(status: &crate::tasks::RunStatus, pending: bool, what: &str) -> Result<bool, String> {
    match status {
        crate::tasks::RunStatus::Failed(e) => Err(format!("cannot {what}: {e}")),
        _ => Ok(!pending),
    }
}

fn save_png(image: &Image, path: &std::path::Path) -> Result<(), String> {
    let rgb = image
        .clone()
        .try_into_dynamic()
        .map_err(|e| format!("cannot convert the screenshot: {e}"))?
        .to_rgb8();
    cupola_core::io::write_atomic(path, &cupola_core::raster::encode_rgb(&rgb))
        .map_err(|e| format!("cannot write the screenshot: {e}"))
}
