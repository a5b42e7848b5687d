//! The reconstruction plugin: a survey CSV rebuilt into the monument's model in the
//! background, and swapped into the walkthrough without a restart.
//!
//! Send [`RunReconstruction`] with a CSV path: the plugin reads it, runs
//! [`cupola_core::survey::reconstruct::reconstruct`] in the scene's georeference on the
//! `AsyncComputeTaskPool` (a [`crate::tasks::Run`], with progress and [`CancelReconstruction`])
//! and writes the model beside the session files (`<scene>-reconstruction.glb`, atomically).
//! When it is done every node it made replaces the scene's node of the same name — the old one
//! is hidden, the new one takes its material, so a reconstructed wall keeps its stone — the
//! survey markers become the CSV's points, and the collision world is rebuilt, so walking,
//! picking and measuring use the new surface at once. [`RevertReconstruction`] puts the
//! scene's own model back. [`Reconstructions`] holds the options, the run and the last result.
//!
//! The Survey window ([`window`]) is the user's way in.
//!
//! Limits: nodes are matched by name (the survey's codes name them); a node the model does not
//! have is added in a plain stone material; a cancelled or failed run changes nothing.

use crate::scene::{CurrentScene, SceneStatus};
use crate::survey::SceneSurvey;
use crate::tasks::Run;
use bevy::prelude::*;
use cupola_core::progress::Progress;
use cupola_core::survey::reconstruct::{ReconstructOptions, Reconstruction, reconstruct};
use cupola_core::survey::{SkippedRow, SurveyPoint, read_survey};
use std::path::PathBuf;
use std::sync::Arc;

pub struct ReconstructionPlugin;

impl Plugin for ReconstructionPlugin {
    fn build(&self, app: &mut App) {
        crate::tasks::list_on_job_board::<Reconstructions>(app);
        app.add_message::<RunReconstruction>()
            .add_message::<CancelReconstruction>()
            .add_message::<RevertReconstruction>()
            .init_resource::<Reconstructions>()
            .init_resource::<SceneSurvey>()
            .init_resource::<SceneStatus>()
            .add_systems(
                Update,
                (
                    forget_on_new_scene.run_if(resource_exists_and_changed::<CurrentScene>),
                    reconstruct_on_start.run_if(resource_exists::<ReconstructOnStart>),
                    start_reconstruction,
                    cancel_reconstruction,
                    finish_reconstruction,
                    revert_reconstruction,
                )
                    .chain()
                    .after(crate::scene::SceneSystems),
            );
    }
}

/// Rebuild the model from this survey file (a run in progress is replaced).
#[derive(Message, Clone, Debug)]
pub struct RunReconstruction(pub PathBuf);

/// Stop the run in progress; nothing of it is kept.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct CancelReconstruction;

/// Put the scene's own model back.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct RevertReconstruction;

/// Reconstruct this survey once the scene is in place (`cupola view --reconstruct`, and
/// `render`); a screenshot waits for it.
#[derive(Resource, Clone, Debug)]
pub struct ReconstructOnStart(pub PathBuf);

fn reconstruct_on_start(
    status: Res<SceneStatus>,
    start: Res<ReconstructOnStart>,
    mut sent: Local<bool>,
    mut run: MessageWriter<RunReconstruction>,
) {
    if !*sent && status.is_ready() {
        *sent = true;
        run.write(RunReconstruction(start.0.clone()));
    }
}

/// What a finished run made.
#[derive(Clone, Debug)]
pub struct ReconstructionResult {
    pub survey: PathBuf,
    pub points: Vec<SurveyPoint>,
    pub skipped: Vec<SkippedRow>,
    pub model: Reconstruction,
    /// Where the model was written, or why it could not be.
    pub written: Result<PathBuf, String>,
    pub seconds: f32,
}

/// The options, the run and the last result.
#[derive(Resource, Default)]
pub struct Reconstructions {
    pub options: ReconstructOptions,
    /// Leave out unreadable rows instead of failing.
    pub lenient: bool,
    pub run: Run<ReconstructionResult>,
    pub last: Option<Arc<ReconstructionResult>>,
    /// Whether the last result is what the walkthrough shows.
    pub shown: bool,
}

/// Marks the entities a reconstruction added; they go when it is reverted or replaced.
#[derive(Component)]
pub struct ReconstructedPart;

/// Marks a scene node hidden because a reconstructed node replaces it.
#[derive(Component)]
pub struct ReplacedByReconstruction;

/// A new scene drops the last one's reconstruction (its replaced nodes go with it).
fn forget_on_new_scene(
    mut runs: ResMut<Reconstructions>,
    mut commands: Commands,
    added: Query<Entity, With<ReconstructedPart>>,
) {
    runs.run.reset();
    for e in &added {
        commands.entity(e).despawn();
    }
    runs.shown = false;
    runs.last = None;
}

fn start_reconstruction(
    mut requests: MessageReader<RunReconstruction>,
    mut runs: ResMut<Reconstructions>,
    scene: Option<Res<CurrentScene>>,
    status: Res<SceneStatus>,
    session: Option<Res<crate::session::SessionDir>>,
) {
    let Some(RunReconstruction(path)) = requests.read().last().cloned() else {
        return;
    };
    let Some(scene) = scene else { return };
    // The swap replaces nodes that exist: the model must be in place first.
    if !status.is_ready() {
        runs.run
            .fail("wait until the scene is ready (its models loaded and its collision built)");
        return;
    }
    let georef = scene.0.georeference.clone();
    let options = ReconstructOptions {
        texture_tile_m: cupola_core::generate::TEXTURE_TILE_M as f64,
        ..runs.options.clone()
    };
    let lenient = runs.lenient;
    let out = crate::session::export_folder(session.as_deref(), Some(&scene), "reconstruction")
        .with_extension("glb");
    let progress = Progress::default();
    let p = progress.clone();
    runs.run.start(progress, move || {
        let start = std::time::Instant::now();
        let file = read_survey(&path, lenient).map_err(|e| e.to_string())?;
        let mut model = reconstruct(&file.points, &georef, &options, &p)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        model.lay_out_lightmaps();
        let name = out.file_stem().map_or("reconstruction".into(), |s| {
            s.to_string_lossy().into_owned()
        });
        let bytes = cupola_core::io::gltf::write_glb(&model.to_document(&name, None));
        let written = cupola_core::io::write_atomic(&out, &bytes)
            .map(|_| out.clone())
            .map_err(|e| format!("{}: {e}", out.display()));
        Ok(ReconstructionResult {
            survey: path,
            points: file.points,
            skipped: file.skipped,
            model,
            written,
            seconds: start.elapsed().as_secs_f32(),
        })
    });
}

fn cancel_reconstruction(
    mut requests: MessageReader<CancelReconstruction>,
    mut runs: ResMut<Reconstructions>,
) {
    if requests.read().last().is_none() {
        return;
    }
    runs.run.cancel();
}

/// The scene's nodes and what the swap needs of them.
#[derive(bevy::ecs::system::SystemParam)]
pub struct SwapTargets<'w, 's> {
    commands: Commands<'w, 's>,
    meshes: ResMut<'w, Assets<Mesh>>,
    materials: ResMut<'w, Assets<StandardMaterial>>,
    named: Query<'w, 's, (Entity, &'static Name), Without<ReconstructedPart>>,
    children: Query<'w, 's, &'static Children>,
    surfaces: Query<'w, 's, &'static MeshMaterial3d<StandardMaterial>>,
    added: Query<'w, 's, Entity, With<ReconstructedPart>>,
    replaced: Query<'w, 's, Entity, With<ReplacedByReconstruction>>,
    visibility: Query<'w, 's, &'static mut Visibility>,
    survey: ResMut<'w, SceneSurvey>,
    status: ResMut<'w, SceneStatus>,
}

fn finish_reconstruction(
    mut runs: ResMut<Reconstructions>,
    scene: Option<Res<CurrentScene>>,
    mut targets: SwapTargets,
) {
    let Some(result) = runs.run.finish() else {
        return;
    };
    let Some(scene) = scene else { return };
    show(&result, &scene, &mut targets);
    runs.shown = true;
    runs.last = Some(Arc::new(result));
}

/// Puts the scene's own nodes back and removes what a reconstruction added.
fn restore(targets: &mut SwapTargets) {
    for e in &targets.added {
        targets.commands.entity(e).despawn();
    }
    for e in &targets.replaced {
        if let Ok(mut v) = targets.visibility.get_mut(e) {
            *v = Visibility::Inherited;
        }
        targets
            .commands
            .entity(e)
            .remove::<ReplacedByReconstruction>();
    }
}

fn show(result: &ReconstructionResult, scene: &CurrentScene, targets: &mut SwapTargets) {
    restore(targets);
    let stone = targets.materials.add(StandardMaterial {
        base_color: Color::srgb(0.78, 0.74, 0.66),
        perceptual_roughness: 0.9,
        ..default()
    });
    for node in &result.model.nodes {
        // The scene's node of that name: hidden, its material taken over.
        let mut material = None;
        let olds: Vec<Entity> = targets
            .named
            .iter()
            .filter(|(_, n)| n.as_str() == node.name)
            .map(|(e, _)| e)
            .collect();
        for old in olds {
            if material.is_none() {
                material = std::iter::once(old)
                    .chain(targets.children.iter_descendants(old))
                    .find_map(|e| targets.surfaces.get(e).ok().map(|m| m.0.clone()));
            }
            if let Ok(mut v) = targets.visibility.get_mut(old) {
                *v = Visibility::Hidden;
            }
            targets
                .commands
                .entity(old)
                .insert(ReplacedByReconstruction);
        }
        targets.commands.spawn((
            Mesh3d(targets.meshes.add(crate::scene::bevy_mesh(&node.mesh))),
            MeshMaterial3d(material.unwrap_or_else(|| stone.clone())),
            Transform::IDENTITY,
            Name::new(node.name.clone()),
            ReconstructedPart,
        ));
    }
    let accuracy = scene.0.survey.as_ref().map_or(5.0, |s| s.accuracy_mm);
    *targets.survey = SceneSurvey::new(result.points.clone(), accuracy, &scene.0.georeference);
    rebuild_collision(&mut targets.status);
}

/// Walking, picking and measuring follow the surfaces now shown (a build under way picks
/// them up anyway).
fn rebuild_collision(status: &mut SceneStatus) {
    if status.is_ready() {
        *status = SceneStatus::BuildingCollision;
    }
}

fn revert_reconstruction(
    mut requests: MessageReader<RevertReconstruction>,
    mut runs: ResMut<Reconstructions>,
    scene: Option<Res<CurrentScene>>,
    mut targets: SwapTargets,
) {
    if requests.read().last().is_none() || !runs.shown {
        return;
    }
    restore(&mut targets);
    if let Some(scene) = scene {
        *targets.survey = match &scene.0.survey {
            Some(s) => SceneSurvey::new(s.points.clone(), s.accuracy_mm, &scene.0.georeference),
            None => SceneSurvey::default(),
        };
    }
    runs.shown = false;
    rebuild_collision(&mut targets.status);
}

crate::tasks::board_run!(Reconstructions, "Reconstruction");
