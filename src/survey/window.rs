//! The Survey tab of the workspace ([`crate::ui::workspace`]): the scene's survey points (shown or not, the density view and its
//! legend, the list filtered by code, the point under the cursor named in a tooltip); a survey
//! CSV rebuilt into the model in the background (with its progress and Cancel), what each
//! surface's fit found (its parameters on hover) and the kind to make it as instead, and the
//! switch between the reconstruction and the scene's own model.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through
//! [`SurveyDisplay`], [`Reconstructions`] and the plugins' messages.

use crate::navigation::PointerOverUi;
use crate::reconstruction::{
    CancelReconstruction, Reconstructions, RevertReconstruction, RunReconstruction,
};
use crate::scene::CurrentScene;
use crate::survey::{DensityLegend, SceneSurvey, SurveyDisplay};
use crate::ui::UiSystems;
use crate::ui::widgets::{InView, ViewCamera, colour32};
use crate::ui::widgets::{RunRequest, run_row, run_status};
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::georef::format_mm;
use cupola_core::survey::reconstruct::SurfaceKind;

/// Adds the Survey tab to the UI.
pub struct SurveyWindowPlugin;

impl Plugin for SurveyWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_survey_window.in_set(UiSystems::Windows),
        );
    }
}

/// The survey's display, the run's state and the requests the window sends.
#[derive(bevy::ecs::system::SystemParam)]
pub struct SurveyUi<'w, 's> {
    survey: Res<'w, SceneSurvey>,
    display: ResMut<'w, SurveyDisplay>,
    legend: Res<'w, DensityLegend>,
    runs: ResMut<'w, Reconstructions>,
    run: MessageWriter<'w, RunReconstruction>,
    cancel: MessageWriter<'w, CancelReconstruction>,
    revert: MessageWriter<'w, RevertReconstruction>,
    /// The CSV path being edited, and the scene it was filled in for.
    path: Local<'s, (String, String)>,
}

/// The kind a surface is to be made as — as its fit finds, or one the user picks; whether the
/// user changed it.
fn make_as(
    ui: &mut egui::Ui,
    kinds: &mut std::collections::BTreeMap<String, SurfaceKind>,
    surface: &str,
) -> bool {
    let current = kinds.get(surface).copied();
    let mut chosen = current;
    egui::ComboBox::from_id_salt(("make-as", surface))
        .selected_text(chosen.map_or("as fitted", |k| k.label()))
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut chosen, None, "as fitted");
            for k in SurfaceKind::ALL {
                ui.selectable_value(&mut chosen, Some(k), k.label());
            }
        })
        .response
        .on_hover_text("Make this surface as this kind whatever its fit finds, and rebuild");
    if chosen == current {
        return false;
    }
    match chosen {
        Some(k) => kinds.insert(surface.to_owned(), k),
        None => kinds.remove(surface),
    };
    true
}

fn draw_survey_window(
    // The egui context and where the workspace shows this feature's tab.
    (mut contexts, tab_areas): (EguiContexts, Res<TabAreas>),
    mut s: SurveyUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    status: Res<crate::scene::SceneStatus>,
    camera: ViewCamera,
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
    show_tab(&ctx, &tab_areas, Tab::Survey, |ui| {
        // Closed at first, so a reconstruction's account shows without scrolling.
        egui::CollapsingHeader::new(format!("Survey points ({})", s.survey.points.len()))
            .show(ui, |ui| survey_points(ui, &mut s));
        ui.separator();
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
        let path = s.path.0.trim().to_owned();
        // The swap replaces the model's nodes: they must be in place.
        let ready = status.is_ready() && !path.is_empty();
        match run_row(ui, s.runs.run.progress(), "Reconstruct", ready) {
            RunRequest::Start => {
                s.run.write(RunReconstruction(path.clone().into()));
            }
            RunRequest::Cancel => {
                s.cancel.write(CancelReconstruction);
            }
            RunRequest::None => {}
        }
        run_status(
            ui,
            &s.runs.run.status,
            "The walkthrough shows the scene's own model.",
        );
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
                    let mut rebuild = false;
                    egui::Grid::new("surfaces").striped(true).show(ui, |ui| {
                        for h in ["surface", "points", "fit", "RMS", "max", "make as"] {
                            ui.strong(h);
                        }
                        ui.end_row();
                        for f in &m.surfaces {
                            let (fit, rms, max) = f.shape.describe();
                            ui.monospace(&f.surface);
                            ui.label(f.points.to_string());
                            let fit = ui.label(fit);
                            if let Some(details) = f.shape.details() {
                                fit.on_hover_text(details);
                            }
                            ui.label(format!("{:.1} mm", rms * 1e3));
                            ui.label(if max.is_finite() {
                                format!("{:.1} mm", max * 1e3)
                            } else {
                                "—".into()
                            });
                            rebuild |= make_as(ui, &mut s.runs.options.kinds, &f.surface);
                            ui.end_row();
                        }
                    });
                    // A kind chosen for a surface rebuilds the model with it at once.
                    if rebuild && ready {
                        s.run.write(RunReconstruction(path.clone().into()));
                    }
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
    if s.display.show
        && let Some(pointer) = ctx.pointer_hover_pos()
        && !over.pointer
        && let Some(view) = camera.in_view(&ctx, &scene.0.georeference)
    {
        survey_point_under(&view, &s, pointer);
    }
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// The survey points' display, the density view with its legend, and the points whose code
/// contains the filter, with their coordinates.
fn survey_points(ui: &mut egui::Ui, s: &mut SurveyUi) {
    ui.checkbox(&mut s.display.show, "Show survey points");
    ui.checkbox(&mut s.display.density, "Density view: survey points per m²");
    if s.display.density {
        ui.horizontal(|ui| {
            for k in 0..=4 {
                let d = s.legend.full * k as f32 / 4.0;
                let c = cupola_core::survey::density_colour(d, s.legend.full);
                ui.colored_label(colour32(c), "■");
                ui.small(format!("{d:.2}"));
            }
            ui.small("pts/m²");
        });
    }
    ui.horizontal(|ui| {
        ui.label("Code contains:");
        ui.text_edit_singleline(&mut s.display.code_filter);
    });
    egui::ScrollArea::vertical()
        .id_salt("survey_points")
        .max_height(200.0)
        .show(ui, |ui| {
            egui::Grid::new("survey_points")
                .striped(true)
                .show(ui, |ui| {
                    for p in s.survey.points.iter().filter(|p| s.display.shows(p)) {
                        ui.monospace(&p.id);
                        ui.label(&p.code);
                        ui.monospace(format!(
                            "{} {} {}",
                            format_mm(p.position.e),
                            format_mm(p.position.n),
                            format_mm(p.position.h)
                        ));
                        ui.end_row();
                    }
                });
        });
}

/// The id, code and coordinates of the survey point under the cursor, in a tooltip.
fn survey_point_under(view: &InView, s: &SurveyUi, pointer: egui::Pos2) {
    let near = s
        .survey
        .points
        .iter()
        .filter(|p| s.display.shows(p))
        .filter_map(|p| view.screen(p.position).map(|at| (p, at.distance(pointer))))
        .filter(|(_, d)| *d <= cupola_core::visit::SNAP_PIXELS)
        .min_by(|a, b| a.1.total_cmp(&b.1));
    if let Some((p, _)) = near {
        egui::Area::new(egui::Id::new("survey_hover"))
            .fixed_pos(pointer + egui::vec2(14.0, 10.0))
            .show(view.ctx, |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.strong(format!("{} · {}", p.id, p.code));
                    ui.monospace(format!(
                        "E {}\nN {}\nH {}",
                        format_mm(p.position.e),
                        format_mm(p.position.n),
                        format_mm(p.position.h)
                    ));
                });
            });
    }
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
