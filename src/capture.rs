//! Screenshots once the scene is really on screen: the base of `cupola render`, of
//! `cupola view --screenshot` and of every render test.
//!
//! "Ready" means: every model loaded and spawned, collision built, and the render world's
//! pipeline cache with nothing left to compile for [`SETTLE_FRAMES`] frames in a row. A fixed
//! frame count is not enough: software Vulkan (lavapipe) compiles pipelines for seconds and
//! draws black until it is done. More shots ([`Shots`]: another preset, other hotspot
//! states, another view) follow in the same app, each switched in place and taken once
//! [`LATER_SETTLE_FRAMES`] frames have nothing compiling; the next is set up while the last is
//! read back. Each PNG is written atomically, then the app exits; a scene that fails to load,
//! or a shot that never gets ready within [`TIMEOUT_SECS`], exits with an error.

use crate::scene::SceneStatus;
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use bevy::render::render_resource::PipelineCache;
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::render::{Render, RenderApp, RenderSystems};
use cupola_core::georef::Enh;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

pub const SETTLE_FRAMES: u32 = 8;
/// Frames with nothing compiling before a later shot of the same app ([`Shots`]).
pub const LATER_SETTLE_FRAMES: u32 = 3;
/// Generous: the software renderer on a busy machine (the whole test suite beside it) can take
/// minutes to compile a scene's pipelines.
pub const TIMEOUT_SECS: f32 = 480.0;

/// Captures one screenshot of `target` to `path` when the scene is ready, then exits.
pub struct CapturePlugin {
    pub path: PathBuf,
}

/// More shots after the first, each switched in place in the running app: under another
/// lighting preset (`cupola render --lighting a,b`), another hotspot state, from another
/// view (`cupola report`: every state of every hotspot from one app).
#[derive(Resource, Clone, Debug, Default)]
pub struct Shots(pub Vec<Shot>);

/// A shot's file and its lighting preset (index, baked).
pub type LightingShot = (PathBuf, (usize, bool));

/// Told the share of the shots written, as each is (`cupola report`'s progress bar).
#[derive(Resource, Clone, Debug)]
pub struct ShotProgress(pub cupola_core::progress::Progress);

/// One shot after the first: its file and what changes before it is taken.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shot {
    pub file: PathBuf,
    /// The lighting preset (index, baked); `None` keeps the one shown.
    pub lighting: Option<(usize, bool)>,
    /// The state shown at each hotspot, by id and state name, the others today; `None` keeps
    /// the states shown.
    pub hotspot_states: Option<std::collections::BTreeMap<String, String>>,
    /// The camera's eye and target in the CRS; `None` keeps the camera where it is.
    pub view: Option<(Enh, Enh)>,
}

impl From<&LightingShot> for Shot {
    fn from((file, lighting): &LightingShot) -> Shot {
        Shot {
            file: file.clone(),
            lighting: Some(*lighting),
            ..Default::default()
        }
    }
}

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
    /// Shots asked for so far (the one being set up is `done`).
    done: usize,
    /// Shots written so far.
    written: usize,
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
                written: 0,
            })
            .init_resource::<Shots>()
            // The next shot is set up before the frame's features run, so they show it at once.
            .add_systems(PreUpdate, switch_for_next_shot)
            .add_systems(Update, capture_when_ready);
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
    (mut progress, shots): (ResMut<CaptureProgress>, Res<Shots>),
    ui: Option<Res<crate::ui::UiLayout>>,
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
    // The first shot waits out the scene's pipelines compiling; a later one, drawn with them,
    // only for its own changes (a material first shown) to be queued and none left waiting.
    let settle = if progress.done == 0 {
        SETTLE_FRAMES
    } else {
        LATER_SETTLE_FRAMES
    };
    if progress.settled < settle {
        return;
    }
    let out = if progress.done == 0 {
        progress.path.clone()
    } else {
        shots.0[progress.done - 1].file.clone()
    };
    let total = shots.0.len() + 1;
    // A window's shot says where its panels are, for the tests that check nothing covers
    // anything.
    if let Some(ui) = ui.filter(|u| u.window[2] > 0.0) {
        let text = ron::ser::to_string_pretty(&*ui, ron::ser::PrettyConfig::default());
        let written = text.map_err(|e| e.to_string()).and_then(|t| {
            cupola_core::io::write_atomic(&layout_file(&out), t.as_bytes())
                .map_err(|e| e.to_string())
        });
        if let Err(e) = written {
            warn!("cannot write the layout beside {}: {e}", out.display());
        }
    }
    // Each shot has the whole time to get ready: a report of many shots is not cut short.
    progress.elapsed = 0.0;
    // The screenshot holds the frame drawn now: the next shot is set up at once, while this
    // one is read back and written.
    if progress.done + 1 == total {
        progress.requested = true;
    } else {
        progress.done += 1;
        progress.settled = 0;
    }
    commands.spawn(Screenshot(target.0.clone())).observe(
        move |shot: On<ScreenshotCaptured>,
              mut exit: MessageWriter<AppExit>,
              mut progress: ResMut<CaptureProgress>,
              told: Option<Res<ShotProgress>>| match save_png(&shot.image, &out) {
            Ok(()) => {
                info!("wrote {}", out.display());
                progress.written += 1;
                if let Some(told) = told {
                    told.0.set(progress.written as f32 / total as f32);
                }
                if progress.written == total {
                    exit.write(AppExit::Success);
                }
            }
            Err(e) => {
                error!("{e}");
                exit.write(AppExit::error());
            }
        },
    );
}

/// Where a window's shot `png` has its panels' layout written: `<name>.layout.ron`.
pub fn layout_file(png: &std::path::Path) -> PathBuf {
    png.with_extension("layout.ron")
}

/// Sets up the next shot as soon as the previous one is taken: its lighting, its hotspot
/// states and its view, at once (no glide).
fn switch_for_next_shot(
    progress: Res<CaptureProgress>,
    shots: Res<Shots>,
    scene: Option<Res<crate::scene::CurrentScene>>,
    mut asked: Local<usize>,
    mut choose: MessageWriter<crate::lighting::ChooseLighting>,
    states: Option<ResMut<crate::session::SessionHotspotStates>>,
    mut cameras: Query<&mut crate::navigation::NavCamera>,
) {
    if progress.done <= *asked {
        return;
    }
    *asked = progress.done;
    let Some(shot) = shots.0.get(progress.done - 1) else {
        return;
    };
    if let Some((preset, baked)) = shot.lighting {
        choose.write(crate::lighting::ChooseLighting { preset, baked });
    }
    if let (Some(wanted), Some(mut states)) = (&shot.hotspot_states, states) {
        states.0 = wanted.clone();
    }
    if let (Some((eye, target)), Some(scene)) = (shot.view, scene) {
        let g = &scene.0.georeference;
        for mut cam in &mut cameras {
            cam.look(g.to_local(eye), g.to_local(target));
            cam.walker = None;
            cam.placed = true;
        }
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
