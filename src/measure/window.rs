//! The Measure window: the tools, the measurements list (rename, delete, export CSV), the
//! survey points (show, filter by code, the one under the cursor) and the density legend;
//! and the labels of measurements in the 3D view.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through the
//! measure and survey resources it edits.

use crate::navigation::{NavCamera, PointerOverUi};
use crate::scene::CurrentScene;
use crate::ui::{UiSystems, ViewRect};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::georef::format_mm;
use std::path::PathBuf;

/// Adds the Measure window to the UI.
pub struct MeasureWindowPlugin;

impl Plugin for MeasureWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_measure_ui.in_set(UiSystems::Windows),
        );
    }
}

/// The measuring and survey resources the Measure window shows and edits.
#[derive(bevy::ecs::system::SystemParam)]
pub struct MeasureUi<'w, 's> {
    tool: ResMut<'w, crate::measure::MeasureTool>,
    list: ResMut<'w, crate::measure::Measurements>,
    status: ResMut<'w, crate::measure::MeasureStatus>,
    survey: Res<'w, crate::survey::SceneSurvey>,
    display: ResMut<'w, crate::survey::SurveyDisplay>,
    legend: Res<'w, crate::survey::DensityLegend>,
    export: Local<'s, String>,
}

/// The Measure window, the labels of measurements in the 3D view and the survey point under
/// the cursor.
fn draw_measure_ui(
    mut contexts: EguiContexts,
    mut m: MeasureUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    cameras: Query<(&Transform, Option<&Projection>), With<NavCamera>>,
    view_rect: Res<ViewRect>,
) -> Result {
    use crate::measure::ToolMode;
    use cupola_core::visit::measurement::{MeasurementKind, PickedPoint};
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    let g = &scene.0.georeference;
    if m.export.is_empty() {
        *m.export = format!(
            "{}-measurements.csv",
            scene.0.name.replace(' ', "_").to_lowercase()
        );
    }
    egui::Window::new("Measure")
        .default_pos(egui::pos2(285.0, 40.0))
        .default_open(false)
        .resizable(true)
        .show(&ctx, |ui| {
            ui.horizontal(|ui| {
                for (mode, label) in [(ToolMode::Off, "Off"), (ToolMode::Point, "Point"), (ToolMode::Distance, "Distance")] {
                    if ui.selectable_label(m.tool.mode == mode, label).clicked() {
                        m.tool.mode = mode;
                        m.tool.pending = None;
                    }
                }
            });
            ui.checkbox(&mut m.tool.snapping, "Snap to survey points and vertices");
            ui.checkbox(&mut m.display.show, format!("Show survey points ({})", m.survey.points.len()));
            ui.checkbox(&mut m.display.density, "Density view: survey points per m²");
            if m.display.density {
                ui.horizontal(|ui| {
                    for k in 0..=4 {
                        let d = m.legend.full * k as f32 / 4.0;
                        let [r, g, b] = cupola_core::survey::density::colour(d, m.legend.full);
                        let c = egui::Color32::from_rgb(
                            (cupola_core::raster::mips::linear_to_srgb(r) * 255.0) as u8,
                            (cupola_core::raster::mips::linear_to_srgb(g) * 255.0) as u8,
                            (cupola_core::raster::mips::linear_to_srgb(b) * 255.0) as u8,
                        );
                        ui.colored_label(c, "■");
                        ui.small(format!("{d:.2}"));
                    }
                    ui.small("pts/m²");
                });
            }
            if !m.status.0.is_empty() {
                ui.label(egui::RichText::new(&m.status.0).italics());
            }
            ui.separator();
            let mut delete = None;
            egui::ScrollArea::vertical().max_height(260.0).show(ui, |ui| {
                for (i, item) in m.list.items.iter_mut().enumerate() {
                    ui.horizontal(|ui| {
                        ui.add(egui::TextEdit::singleline(&mut item.name).desired_width(120.0));
                        if ui.small_button("Delete").clicked() {
                            delete = Some(i);
                        }
                    });
                    let point = |ui: &mut egui::Ui, p: &PickedPoint| {
                        ui.monospace(format!(
                            "E {}  N {}  H {}  ±{:.0} mm",
                            format_mm(p.crs.e),
                            format_mm(p.crs.n),
                            format_mm(p.crs.h),
                            p.uncertainty_m * 1000.0
                        ));
                    };
                    match &item.kind {
                        MeasurementKind::Point(p) => point(ui, p),
                        MeasurementKind::Distance { a, b, reading: r } => {
                            ui.monospace(format!(
                                "3D {:.3} m   horizontal {:.3} m\nΔH {:+.3} m   depth {:+.3} m   ±{:.0} mm",
                                r.distance_3d,
                                r.horizontal,
                                r.delta_h,
                                r.depth,
                                r.uncertainty_m * 1000.0
                            ));
                            point(ui, a);
                            point(ui, b);
                        }
                    }
                    ui.separator();
                }
            });
            if let Some(i) = delete {
                m.list.items.remove(i);
            }
            ui.horizontal(|ui| {
                ui.add(egui::TextEdit::singleline(&mut *m.export).desired_width(180.0));
                if ui.button("Export CSV").clicked() {
                    let path = PathBuf::from(m.export.trim());
                    m.status.0 = match crate::measure::export_csv(&m.list, &path) {
                        Ok(()) => format!("Exported {} measurements to {}", m.list.items.len(), path.display()),
                        Err(e) => format!("Export failed: {e}"),
                    };
                }
            });
            egui::CollapsingHeader::new("Survey points").show(ui, |ui| {
                ui.horizontal(|ui| {
                    ui.label("Code contains:");
                    ui.text_edit_singleline(&mut m.display.code_filter);
                });
                egui::ScrollArea::vertical().max_height(200.0).show(ui, |ui| {
                    egui::Grid::new("survey_points").striped(true).show(ui, |ui| {
                        for p in m.survey.points.iter().filter(|p| m.display.shows(p)) {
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
            });
        });

    // Labels in the 3D view, and the survey point under the cursor.
    let Some((transform, projection)) = cameras.iter().next() else {
        return Ok(());
    };
    let viewport = ctx.content_rect();
    let size = bevy::math::Vec2::new(viewport.width(), viewport.height());
    let cam = transform.to_matrix();
    let fov = crate::picking::fov_y(projection);
    let screen = |p: cupola_core::georef::Enh| {
        cupola_core::visit::camera::project(&cam, fov, size, g.to_local(p))
            .map(|s| egui::pos2(s.x, s.y))
    };
    // Labels stay inside the 3D view, never over the panels.
    let painter = ctx
        .layer_painter(egui::LayerId::new(
            egui::Order::Background,
            egui::Id::new("measure_labels"),
        ))
        .with_clip_rect(view_rect.0.unwrap_or(viewport));
    let label = |at: egui::Pos2, text: String| {
        painter.text(
            at,
            egui::Align2::CENTER_BOTTOM,
            text,
            egui::FontId::monospace(14.0),
            egui::Color32::from_rgb(255, 220, 40),
        );
    };
    for item in &m.list.items {
        match &item.kind {
            MeasurementKind::Point(p) => {
                if let Some(s) = screen(p.crs) {
                    label(s, item.name.clone());
                }
            }
            MeasurementKind::Distance { a, b, reading } => {
                let mid = cupola_core::georef::Enh::new(
                    0.5 * (a.crs.e + b.crs.e),
                    0.5 * (a.crs.n + b.crs.n),
                    0.5 * (a.crs.h + b.crs.h),
                );
                if let Some(s) = screen(mid) {
                    label(s, format!("{:.3} m", reading.distance_3d));
                }
            }
        }
    }
    if m.display.show
        && let Some(pointer) = ctx.pointer_hover_pos()
        && !over.pointer
    {
        let near = m
            .survey
            .points
            .iter()
            .filter(|p| m.display.shows(p))
            .filter_map(|p| screen(p.position).map(|s| (p, s.distance(pointer))))
            .filter(|(_, d)| *d <= cupola_core::visit::picking::SNAP_PIXELS)
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((p, _)) = near {
            egui::Area::new(egui::Id::new("survey_hover"))
                .fixed_pos(pointer + egui::vec2(14.0, 10.0))
                .show(&ctx, |ui| {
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
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}
