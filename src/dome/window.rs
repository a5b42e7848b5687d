//! The Dome tab of the workspace ([`crate::ui::workspace`]): scale and tolerance, the segmentation run with its progress and Cancel,
//! the overlay with its legend, the zone table, and the zone names written on the model.

use crate::dome::{CancelSegmentation, DomeAnalysis, DomeOverlay, DomeView, RunSegmentation};
use crate::navigation::PointerOverUi;
use crate::session::export_folder;
use crate::ui::UiSystems;
use crate::ui::widgets::{RunRequest, colour_ramp, run_row, run_status};
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::raster::ColourScale;

/// Adds the Dome tab to the UI.
pub struct DomeWindowPlugin;

impl Plugin for DomeWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_dome_ui.in_set(UiSystems::Windows),
        );
    }
}

/// The diverging ramp with its ends and the developable band.
fn legend(ui: &mut egui::Ui, scale: &ColourScale, unit: &str) {
    colour_ramp(ui, scale, 240.0);
    ui.horizontal(|ui| {
        ui.small(cupola_core::raster::format_value(-scale.max));
        ui.add_space(40.0);
        ui.small(format!(
            "green |v| ≤ {}",
            cupola_core::raster::format_value(scale.developable)
        ));
        ui.add_space(20.0);
        ui.small(format!(
            "{} {unit}",
            cupola_core::raster::format_value(scale.max)
        ));
    });
}

/// Where the last export stands, shown under the Export button.
#[derive(Default)]
pub struct ExportStatus(std::sync::Arc<std::sync::Mutex<String>>);

/// The dome's state the window shows and edits, and the requests it sends.
#[derive(bevy::ecs::system::SystemParam)]
pub struct DomeUi<'w> {
    analysis: ResMut<'w, DomeAnalysis>,
    overlay: ResMut<'w, DomeOverlay>,
    run: MessageWriter<'w, RunSegmentation>,
    cancel: MessageWriter<'w, CancelSegmentation>,
}

/// What the zone names drawn on the model need: the camera, the dome's BVH (to hide names
/// behind the dome) and the part of the window the 3D view shows through.
#[derive(bevy::ecs::system::SystemParam)]
pub struct ZoneNameView<'w, 's> {
    camera: crate::ui::widgets::ViewCamera<'w, 's>,
    collision: Option<Res<'w, crate::scene::CollisionWorld>>,
}

fn draw_dome_ui(
    // The egui context and where the workspace shows this feature's tab.
    (mut contexts, tab_areas): (EguiContexts, Res<TabAreas>),
    export: Local<ExportStatus>,
    session: Option<Res<crate::session::SessionDir>>,
    scene: Option<Res<crate::scene::CurrentScene>>,
    mut dome: DomeUi,
    names: ZoneNameView,
    mut over: ResMut<PointerOverUi>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let export_dir = export_folder(session.as_deref(), scene.as_deref(), "zones");
    show_tab(&ctx, &tab_areas, Tab::Dome, |ui| {
        segmentation_controls(ui, &mut dome);
        let Some(result) = dome.analysis.result.clone() else {
            return;
        };
        result_summary(ui, &result);
        view_controls(ui, &mut dome.overlay, &result);
        ui.horizontal(|ui| {
            if ui
                .button("Export zones")
                .on_hover_text("zones.ron, zones.csv and the false-colour images")
                .clicked()
            {
                crate::dome::export_zones(result.clone(), export_dir.clone(), export.0.clone());
            }
            if let Ok(s) = export.0.lock() {
                ui.small(s.as_str());
            }
        });
        egui::CollapsingHeader::new("Zone table").show(ui, |ui| zone_table(ui, &result));
    });
    if dome.overlay.labels
        && dome.overlay.view != DomeView::Surface
        && let Some(result) = &dome.analysis.result
        && let Some(scene) = &scene
    {
        zone_names(&ctx, &names, result, &scene.0.georeference);
    }
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// Scale, tolerance, the run with its progress and Cancel, and how the last run ended.
fn segmentation_controls(ui: &mut egui::Ui, dome: &mut DomeUi) {
    let analysis = &mut dome.analysis;
    ui.horizontal(|ui| {
        ui.label("Drawing scale 1:");
        ui.add(
            egui::DragValue::new(&mut analysis.options.scale)
                .range(1.0..=10000.0)
                .speed(1.0),
        );
        ui.label("graphic tolerance");
        ui.add(
            egui::DragValue::new(&mut analysis.options.graphic_tolerance_mm)
                .range(0.01..=5.0)
                .speed(0.01)
                .suffix(" mm"),
        );
    });
    ui.small(format!(
        "Every zone's projection error Δ = R·sin α·(1 − cos α) stays within {:.1} mm on the dome.",
        analysis.options.tolerance_m() * 1e3
    ));
    let (progress, status) = (analysis.run.progress(), analysis.run.status.clone());
    match run_row(ui, progress, "Segment the dome", true) {
        RunRequest::Start => {
            dome.run.write(RunSegmentation);
        }
        RunRequest::Cancel => {
            dome.cancel.write(CancelSegmentation);
        }
        RunRequest::None => {}
    }
    run_status(
        ui,
        &status,
        "Curvature, sectors and zones of the largest surface, in the background.",
    );
}

/// What the last run found: zones, sectors, the largest error, the estimator, the sign change.
fn result_summary(ui: &mut egui::Ui, result: &crate::dome::DomeResult) {
    let seg = &result.segmentation;
    let worst = seg.zones.iter().map(|z| z.delta_max_mm).fold(0.0, f64::max);
    ui.separator();
    ui.label(format!(
        "{}: {} zones in {} sectors at 1:{}; largest Δ {worst:.1} mm of {:.1} mm ({:.2} s)",
        result.name,
        seg.zones.len(),
        seg.sectors.len(),
        seg.options.scale,
        seg.tolerance_mm,
        result.seconds
    ));
    ui.small(format!(
        "Curvature: {:?}, smoothing {:.2} m. K changes sign at {}.",
        seg.curvature_options.gaussian,
        seg.curvature_options.smoothing_m,
        if seg.sign_change_heights.is_empty() {
            "no height".to_string()
        } else {
            seg.sign_change_heights
                .iter()
                .map(|h| format!("{:.2} m above the springing", h - seg.tiers[0]))
                .collect::<Vec<_>>()
                .join(", ")
        }
    ));
}

/// The overlay's view, lines, names and strokes, with the legend of the map shown.
fn view_controls(ui: &mut egui::Ui, overlay: &mut DomeOverlay, result: &crate::dome::DomeResult) {
    ui.horizontal(|ui| {
        for (view, label) in [
            (DomeView::Surface, "Fresco"),
            (DomeView::Gaussian, "Gaussian K"),
            (DomeView::Mean, "Mean H"),
            (DomeView::Zones, "Zones"),
        ] {
            if ui.selectable_label(overlay.view == view, label).clicked() {
                overlay.view = view;
            }
        }
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut overlay.contours, "Contours");
        ui.checkbox(&mut overlay.boundaries, "Zone boundaries");
        ui.checkbox(&mut overlay.labels, "Zone names");
    });
    ui.checkbox(&mut overlay.directions, "Principal directions")
        .on_hover_text("Strokes along the principal direction of strongest bending");
    match overlay.view {
        DomeView::Gaussian => legend(ui, &result.gaussian_scale, "1/m²"),
        DomeView::Mean => legend(ui, &result.mean_scale, "1/m"),
        _ => {}
    }
}

/// Every zone's sector kind, area, radius, largest angle and predicted error.
fn zone_table(ui: &mut egui::Ui, result: &crate::dome::DomeResult) {
    let seg = &result.segmentation;
    egui::ScrollArea::vertical()
        .max_height(240.0)
        .show(ui, |ui| {
            egui::Grid::new("zones").striped(true).show(ui, |ui| {
                for h in ["zone", "sector", "area m²", "R m", "α max °", "Δ max mm"] {
                    ui.strong(h);
                }
                ui.end_row();
                for z in &seg.zones {
                    ui.monospace(&z.name);
                    ui.monospace(format!("{:?}", seg.sectors[z.sector].kind));
                    ui.monospace(format!("{:.2}", z.area_m2));
                    ui.monospace(if z.radius_m.is_finite() {
                        format!("{:.2}", z.radius_m)
                    } else {
                        "∞".into()
                    });
                    ui.monospace(format!("{:.2}", z.alpha_max_deg));
                    ui.monospace(format!("{:.2}", z.delta_max_mm));
                    ui.end_row();
                }
            });
        });
}

/// The zone names written on the model, inside the 3D view only, and only where the dome
/// itself does not hide the zone.
fn zone_names(
    ctx: &egui::Context,
    names: &ZoneNameView,
    result: &crate::dome::DomeResult,
    georef: &cupola_core::georef::Georef,
) {
    let Some(view) = names.camera.in_view(ctx, georef) else {
        return;
    };
    let painter = ctx
        .layer_painter(egui::LayerId::new(
            egui::Order::Background,
            egui::Id::new("zone_labels"),
        ))
        .with_clip_rect(view.clip);
    let eye = view.eye;
    let visible = |p: Vec3| {
        let Some(world) = &names.collision else {
            return true;
        };
        let d = p - eye;
        let ray = cupola_core::geometry::Ray::new(eye, d);
        // Hit distances are in units of d: anything before 0.98 of the way is in front.
        world
            .bvh
            .cast(&ray, 1e-4, 1.0)
            .is_none_or(|h| h.t > 1.0 - 0.05 / d.length().max(0.05))
    };
    for z in &result.segmentation.zones {
        let at = z.label_at.as_vec3();
        if !visible(at) {
            continue;
        }
        if let Some(s) = view.local(at) {
            painter.text(
                s,
                egui::Align2::CENTER_CENTER,
                &z.name,
                egui::FontId::monospace(13.0),
                egui::Color32::BLACK,
            );
        }
    }
}
