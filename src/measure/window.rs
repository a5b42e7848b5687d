//! The Measure window: the tools, snapping, the measurements list (rename, delete, export
//! CSV); and the labels of measurements in the 3D view.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through the
//! measure resources it edits.

use crate::measure::ToolMode;
use crate::navigation::{NavCamera, PointerOverUi};
use crate::scene::CurrentScene;
use crate::ui::widgets::InView;
use crate::ui::{UiSystems, ViewRect};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::georef::format_mm;
use cupola_core::visit::{MeasurementKind, PickedPoint};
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

/// The measuring resources the Measure window shows and edits.
#[derive(bevy::ecs::system::SystemParam)]
pub struct MeasureUi<'w, 's> {
    tool: ResMut<'w, crate::measure::MeasureTool>,
    list: ResMut<'w, crate::measure::Measurements>,
    status: ResMut<'w, crate::measure::MeasureStatus>,
    export: Local<'s, String>,
}

/// The Measure window and the labels of measurements in the 3D view.
fn draw_measure_ui(
    mut contexts: EguiContexts,
    mut m: MeasureUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    cameras: Query<(&Transform, Option<&Projection>), With<NavCamera>>,
    view_rect: Res<ViewRect>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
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
            tool_controls(ui, &mut m);
            if !m.status.0.is_empty() {
                ui.label(egui::RichText::new(&m.status.0).italics());
            }
            ui.separator();
            measurement_list(ui, &mut m);
            export_row(ui, &mut m);
        });
    if let Some((transform, projection)) = cameras.iter().next() {
        let view = InView::new(&ctx, &scene.0.georeference, transform, projection);
        measurement_labels(&view, &m, view_rect.0);
    }
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// The tool and snapping.
fn tool_controls(ui: &mut egui::Ui, m: &mut MeasureUi) {
    ui.horizontal(|ui| {
        for (mode, label) in [
            (ToolMode::Off, "Off"),
            (ToolMode::Point, "Point"),
            (ToolMode::Distance, "Distance"),
        ] {
            if ui.selectable_label(m.tool.mode == mode, label).clicked() {
                m.tool.mode = mode;
                m.tool.pending = None;
            }
        }
    });
    ui.checkbox(&mut m.tool.snapping, "Snap to survey points and vertices");
}

/// Every measurement: its name (editable), its readings and points, Delete.
fn measurement_list(ui: &mut egui::Ui, m: &mut MeasureUi) {
    let mut delete = None;
    egui::ScrollArea::vertical()
        .max_height(260.0)
        .show(ui, |ui| {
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
}

/// The CSV export: a path and the button.
fn export_row(ui: &mut egui::Ui, m: &mut MeasureUi) {
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut *m.export).desired_width(180.0));
        if ui.button("Export CSV").clicked() {
            let path = PathBuf::from(m.export.trim());
            m.status.0 = match crate::measure::export_csv(&m.list, &path) {
                Ok(()) => format!(
                    "Exported {} measurements to {}",
                    m.list.items.len(),
                    path.display()
                ),
                Err(e) => format!("Export failed: {e}"),
            };
        }
    });
}

/// Each measurement's name, or a distance's length at its middle, in the 3D view (never
/// over the panels).
fn measurement_labels(view: &InView, m: &MeasureUi, view_rect: Option<egui::Rect>) {
    let viewport = view.ctx.content_rect();
    let painter = view
        .ctx
        .layer_painter(egui::LayerId::new(
            egui::Order::Background,
            egui::Id::new("measure_labels"),
        ))
        .with_clip_rect(view_rect.unwrap_or(viewport));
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
                if let Some(s) = view.screen(p.crs) {
                    label(s, item.name.clone());
                }
            }
            MeasurementKind::Distance { a, b, reading } => {
                let mid = cupola_core::georef::Enh::new(
                    0.5 * (a.crs.e + b.crs.e),
                    0.5 * (a.crs.n + b.crs.n),
                    0.5 * (a.crs.h + b.crs.h),
                );
                if let Some(s) = view.screen(mid) {
                    label(s, format!("{:.3} m", reading.distance_3d));
                }
            }
        }
    }
}
