//! The Survey window: choose a survey CSV, rebuild the model from it in the background (with
//! its progress and Cancel), read what each surface's fit found, and switch between the
//! reconstruction and the scene's own model.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through
//! [`Reconstructions`] and the plugin's messages.

use super::{CancelReconstruction, Reconstructions, RevertReconstruction, RunReconstruction};
use crate::dome::window::{progress_or_start, run_status};
use crate::navigation::PointerOverUi;
use crate::scene::CurrentScene;
use crate::ui::UiSystems;
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};

/// Adds the Survey window to the UI.
pub struct SurveyWindowPlugin;

impl Plugin for SurveyWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_survey_window.in_set(UiSystems::Windows),
        );
    }
}

/// The run's state and the requests the window sends.
#[derive(bevy::ecs::system::SystemParam)]
pub struct SurveyUi<'w, 's> {
    runs: ResMut<'w, Reconstructions>,
    run: MessageWriter<'w, RunReconstruction>,
    cancel: MessageWriter<'w, CancelReconstruction>,
    revert: MessageWriter<'w, RevertReconstruction>,
    /// The CSV path being edited, and the scene it was filled in for.
    path: Local<'s, (String, String)>,
}

fn draw_survey_window(
    mut contexts: EguiContexts,
    mut s: SurveyUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    on_start: Option<Res<super::ReconstructOnStart>>,
    status: Res<crate::scene::SceneStatus>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    // The scene's own survey file, until the user types another.
    if s.path.1 != scene.0.name {
        s.path.1 = scene.0.name.clone();
        s.path.0 = scene
            .0
            .survey
            .as_ref()
            .map(|v| tidy(&scene.0.resolve(&v.file)).display().to_string())
            .unwrap_or_default();
    }
    // Open from the start when the command line asked for a reconstruction. Its title sits
    // on the top row with Measure's and Lighting's, and open it clears the Hotspots and Dome
    // windows below them.
    egui::Window::new("Survey")
        .default_pos(egui::pos2(690.0, 40.0))
        .default_open(on_start.is_some())
        .resizable(true)
        .show(&ctx, |ui| {
            ui.set_min_width(500.0);
            ui.label("Rebuild the model from total-station points: a TIN per wall, openings as holes, reveals, midpoint subdivision.");
            ui.horizontal(|ui| {
                ui.label("Survey CSV:");
                ui.add(egui::TextEdit::singleline(&mut s.path.0).desired_width(300.0));
            });
            ui.horizontal(|ui| {
                ui.label("Subdivision levels:");
                ui.add(egui::Slider::new(&mut s.runs.options.subdivide, 0..=4));
                ui.checkbox(&mut s.runs.lenient, "leave out unreadable rows");
            });
            ui.horizontal(|ui| {
                let progress = s.runs.progress();
                let path = s.path.0.trim().to_owned();
                // The swap replaces the model's nodes: they must be in place.
                let ready = status.is_ready() && !path.is_empty();
                if progress_or_start(ui, progress, "Reconstruct", ready) {
                    s.run.write(RunReconstruction(path.into()));
                }
                if progress.is_some() && ui.button("Cancel").clicked() {
                    s.cancel.write(CancelReconstruction);
                }
            });
            run_status(ui, &s.runs.status, "The walkthrough shows the scene's own model.");
            if let Some(last) = s.runs.last.clone() {
                ui.separator();
                let m = &last.model;
                ui.label(format!(
                    "{}: {} of {} points are vertices; {} nodes ({} reveals), {} triangles; {:.2} s",
                    last.survey.display(),
                    m.points_used,
                    last.points.len(),
                    m.nodes.len(),
                    m.reveals.len(),
                    m.triangles,
                    last.seconds
                ));
                match &last.written {
                    Ok(p) => ui.weak(format!("written to {}", p.display())),
                    Err(e) => ui.colored_label(egui::Color32::from_rgb(200, 60, 40), e),
                };
                egui::ScrollArea::vertical()
                    .max_height(220.0)
                    .auto_shrink([false, true])
                    .show(ui, |ui| {
                    egui::Grid::new("surfaces").striped(true).show(ui, |ui| {
                        for h in ["surface", "points", "fit", "RMS", "max"] {
                            ui.strong(h);
                        }
                        ui.end_row();
                        for f in &m.surfaces {
                            let (fit, rms, max) = f.shape.describe();
                            ui.monospace(&f.surface);
                            ui.label(f.points.to_string());
                            ui.label(fit);
                            ui.label(format!("{:.1} mm", rms * 1e3));
                            ui.label(if max.is_finite() {
                                format!("{:.1} mm", max * 1e3)
                            } else {
                                "—".into()
                            });
                            ui.end_row();
                        }
                    });
                });
                let notes = m.warnings.len() + m.left_out.len() + last.skipped.len() + m.merged.len();
                if notes > 0 {
                    egui::CollapsingHeader::new(format!("{notes} notes")).show(ui, |ui| {
                        for w in &m.warnings {
                            ui.label(w);
                        }
                        for r in &last.skipped {
                            ui.label(format!("line {}: left out: {}", r.line, r.message));
                        }
                        for l in &m.left_out {
                            ui.label(format!("{} left out: {}", l.id, l.reason));
                        }
                        for (a, b) in &m.merged {
                            ui.label(format!("{a} taken as {b} (within a millimetre)"));
                        }
                    });
                }
                if s.runs.shown {
                    if ui.button("Show the scene's own model").clicked() {
                        s.revert.write(RevertReconstruction);
                    }
                } else if ui.button("Show the reconstruction again").clicked() {
                    s.run.write(RunReconstruction(last.survey.clone()));
                }
            }
        });
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// `scenes/../assets/x.csv` as `assets/x.csv`: `..` taken out against the folder before it.
fn tidy(path: &std::path::Path) -> std::path::PathBuf {
    use std::path::Component;
    let mut out = std::path::PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir
                if matches!(out.components().next_back(), Some(Component::Normal(_))) =>
            {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}
