//! The Measure tab of the workspace ([`crate::ui::workspace`]): the tools, snapping, the level of the height tool, *Finish* for the
//! tools that gather points, the measurements list (rename, delete, export CSV); and the
//! labels of measurements in the 3D view, and each note's pin (its text shown while the
//! pointer is on it).
//!
//! Part of the UI, so left out of headless tests; everything it does goes through the
//! measure resources it edits.

use crate::measure::{FinishPath, ToolMode};
use crate::navigation::PointerOverUi;
use crate::scene::CurrentScene;
use crate::ui::UiSystems;
use crate::ui::widgets::{InView, ViewCamera};
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::georef::format_mm;
use cupola_core::visit::{MeasurementKind, PickedPoint};
use std::path::PathBuf;

/// Adds the Measure tab to the UI.
pub struct MeasureWindowPlugin;

impl Plugin for MeasureWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_measure_ui.in_set(UiSystems::Windows),
        )
        .add_systems(Update, show_the_tool);
    }
}

/// A tool chosen (M steps through them) has its tab in front, with what it reads.
fn show_the_tool(
    tool: Res<crate::measure::MeasureTool>,
    mut last: Local<Option<ToolMode>>,
    mut show: MessageWriter<crate::ui::workspace::ShowTab>,
) {
    if last.is_some_and(|m| m != tool.mode) && tool.mode != ToolMode::Off {
        show.write(crate::ui::workspace::ShowTab(Tab::Measure));
    }
    *last = Some(tool.mode);
}

/// The measuring resources the Measure window shows and edits.
#[derive(bevy::ecs::system::SystemParam)]
pub struct MeasureUi<'w, 's> {
    tool: ResMut<'w, crate::measure::MeasureTool>,
    list: ResMut<'w, crate::measure::Measurements>,
    status: ResMut<'w, crate::measure::MeasureStatus>,
    finish: MessageWriter<'w, FinishPath>,
    lean: MessageWriter<'w, crate::measure::lean::ShowLeanMap>,
    hide_lean: MessageWriter<'w, crate::measure::lean::HideLeanMap>,
    maps: Option<Res<'w, crate::measure::lean::LeanMaps>>,
    export: Local<'s, String>,
    level_text: Local<'s, String>,
}

/// The Measure window and the labels of measurements in the 3D view.
fn draw_measure_ui(
    tab_areas: Res<TabAreas>,
    mut contexts: EguiContexts,
    mut m: MeasureUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    camera: ViewCamera,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    if m.export.is_empty() {
        *m.export = format!(
            "{}-measurements.csv",
            scene.0.name.replace(' ', "_").to_lowercase()
        );
    }
    show_tab(&ctx, &tab_areas, Tab::Measure, |ui| {
        tool_controls(ui, &mut m);
        if !m.status.0.is_empty() {
            ui.label(egui::RichText::new(&m.status.0).italics());
        }
        ui.separator();
        measurement_list(ui, &mut m);
        export_row(ui, &mut m, &scene.0.georeference.crs);
    });
    if let Some(view) = camera.in_view(&ctx, &scene.0.georeference) {
        measurement_labels(&view, &m);
    }
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// The tool and snapping; the height tool's level; what a gathering tool has so far.
fn tool_controls(ui: &mut egui::Ui, m: &mut MeasureUi) {
    ui.horizontal_wrapped(|ui| {
        for mode in ToolMode::ALL {
            if ui
                .selectable_label(m.tool.mode == mode, mode.label())
                .clicked()
            {
                m.tool.choose(mode);
                m.status.0 = mode.prompt().into();
            }
        }
    });
    ui.horizontal(|ui| {
        ui.checkbox(&mut m.tool.snapping, "Snap to survey points and vertices");
        egui::ComboBox::from_id_salt("measure_units")
            .selected_text(m.list.units.symbol())
            .show_ui(ui, |ui| {
                for u in cupola_core::visit::Units::ALL {
                    ui.selectable_value(&mut m.list.units, u, u.symbol());
                }
            })
            .response
            .on_hover_text("The unit lengths read in (the exports keep metres)");
    });
    if m.tool.mode == ToolMode::Height {
        ui.horizontal(|ui| {
            ui.label("Level H");
            if m.level_text.is_empty()
                && let Some(l) = &m.tool.level
            {
                *m.level_text = format_mm(l.h);
            }
            ui.add(egui::TextEdit::singleline(&mut *m.level_text).desired_width(90.0));
            if ui.button("Set").clicked() {
                match m.level_text.trim().parse::<f64>() {
                    Ok(h) if h.is_finite() => {
                        m.tool.level = Some(cupola_core::visit::Level {
                            name: format!("the level H {}", format_mm(h)),
                            h,
                            uncertainty_m: 0.0,
                        });
                        m.status.0 = format!("Level set at H {}", format_mm(h));
                    }
                    _ => {
                        m.status.0 = format!("`{}` is not a height in metres", m.level_text.trim())
                    }
                }
            }
            if ui
                .button("Pick it")
                .on_hover_text("The next click on the model sets the level")
                .clicked()
            {
                m.tool.level = None;
                m.level_text.clear();
                m.status.0 = "Click the level on the model".into();
            }
        });
        if let Some(l) = &m.tool.level {
            ui.small(format!("Heights above {}", l.name));
        }
    }
    if m.tool.mode.gathers() && m.tool.plane.is_none() {
        ui.horizontal(|ui| {
            ui.label(format!("{} points", m.tool.pending.len()));
            let label = if m.tool.mode == ToolMode::Plane {
                "Fit the plane"
            } else {
                "Finish"
            };
            if ui.button(label).on_hover_text("Enter").clicked() {
                m.finish.write(FinishPath);
            }
            if ui
                .button("Drop the last")
                .on_hover_text("Backspace")
                .clicked()
            {
                m.tool.pending.pop();
            }
        });
    }
    if let Some((region, plane)) = m.tool.plane.clone() {
        ui.label(format!("Plane: {}", plane.describe()));
        ui.horizontal_wrapped(|ui| {
            use cupola_core::visit::Primitive;
            for (label, only_region, primitive, hover) in [
                (
                    "Lean map: region",
                    true,
                    Primitive::Plane,
                    "The region's distances from its plane",
                ),
                (
                    "whole face",
                    false,
                    Primitive::Plane,
                    "The whole face of the surface that looks the region's way, against its plane",
                ),
                (
                    "vault (cylinder)",
                    false,
                    Primitive::Cylinder,
                    "The whole face against its best-fit cylinder: a vault's sag",
                ),
            ] {
                if ui.button(label).on_hover_text(hover).clicked() {
                    m.lean.write(crate::measure::lean::ShowLeanMap {
                        region: region.iter().map(|p| p.crs).collect(),
                        facing: plane.normal,
                        only_region,
                        primitive,
                    });
                }
            }
        });
        if ui.button("Fit another plane").clicked() {
            m.tool.plane = None;
            m.tool.pending.clear();
        }
    }
    lean_map(ui, m);
}

/// The lean map shown: its fit, legend and histogram, and Hide; or its progress.
fn lean_map(ui: &mut egui::Ui, m: &mut MeasureUi) {
    let Some(maps) = &m.maps else { return };
    if let Some(f) = maps.run.progress() {
        ui.add(
            egui::ProgressBar::new(f)
                .desired_width(200.0)
                .text("lean map…"),
        );
    }
    if !maps.status.is_empty() {
        ui.weak(&maps.status);
    }
    let Some((_, f)) = &maps.shown else { return };
    ui.label(f.describe());
    let width = 260.0;
    crate::ui::widgets::colour_ramp(ui, &f.scale, width);
    ui.horizontal(|ui| {
        ui.small(format!("{:+.1} mm", -f.scale.max * 1000.0));
        ui.add_space(width - 110.0);
        ui.small(format!("{:+.1} mm (proud)", f.scale.max * 1000.0));
    });
    // The histogram: area by distance.
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, 50.0), egui::Sense::hover());
    let bins = f.bins();
    let bin = width / bins.len() as f32;
    for (k, b) in bins.iter().enumerate() {
        let h = b.share as f32 * rect.height();
        ui.painter().rect_filled(
            egui::Rect::from_min_max(
                egui::pos2(rect.left() + k as f32 * bin + 0.5, rect.bottom() - h),
                egui::pos2(rect.left() + (k + 1) as f32 * bin - 0.5, rect.bottom()),
            ),
            0.0,
            crate::ui::widgets::colour32(f.scale.colour(b.mid_m())),
        );
    }
    ui.small(format!(
        "area by distance, {:+.1} to {:+.1} mm",
        -f.range_m * 1000.0,
        f.range_m * 1000.0
    ));
    if ui.button("Hide the lean map").clicked() {
        m.hide_lean.write(crate::measure::lean::HideLeanMap);
    }
}

/// Every measurement: its name (editable), its readings and points, Delete.
fn measurement_list(ui: &mut egui::Ui, m: &mut MeasureUi) {
    let mut delete = None;
    let u = m.list.units;
    egui::ScrollArea::vertical()
        .max_height(260.0)
        .show(ui, |ui| {
            for (i, item) in m.list.items.iter_mut().enumerate() {
                ui.horizontal(|ui| {
                    ui.add(egui::TextEdit::singleline(&mut item.name).desired_width(120.0));
                    ui.small(item.kind.label());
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
                match &mut item.kind {
                    MeasurementKind::Point(p) => point(ui, p),
                    MeasurementKind::Distance { a, b, reading: r } => {
                        ui.monospace(format!(
                            "3D {}   horizontal {}\nΔH {}   depth {}   ±{:.0} mm",
                            u.length(r.distance_3d),
                            u.length(r.horizontal),
                            u.signed(r.delta_h),
                            u.signed(r.depth),
                            r.uncertainty_m * 1000.0
                        ));
                        point(ui, a);
                        point(ui, b);
                    }
                    MeasurementKind::Polyline { points, reading: r } => {
                        ui.monospace(format!(
                            "length {}   horizontal {}\nΔH {}   ±{:.0} mm   {} points",
                            u.length(r.length_3d),
                            u.length(r.horizontal),
                            u.signed(r.delta_h),
                            r.uncertainty_m * 1000.0,
                            points.len()
                        ));
                    }
                    MeasurementKind::Area {
                        points,
                        reading: r,
                        plane,
                    } => {
                        ui.monospace(format!(
                            "on the surface {:.3} m²   on its plane {:.3} m²\nperimeter {}   ±{:.3} m²   {} corners",
                            r.surface_m2,
                            r.plane_m2,
                            u.length(r.perimeter_m),
                            r.uncertainty_m2,
                            points.len()
                        ));
                        if r.coverage < 0.999 {
                            ui.small(format!(
                                "surface found over {:.1} % of the polygon (openings, holes)",
                                r.coverage * 100.0
                            ));
                        }
                        if let Some(p) = plane {
                            ui.small(format!("its plane {}", p.describe()));
                        }
                    }
                    MeasurementKind::Angle {
                        vertex, reading: r, ..
                    } => {
                        ui.monospace(format!(
                            "{:.2}°   ±{:.2}°   at",
                            r.degrees, r.uncertainty_deg
                        ));
                        point(ui, vertex);
                    }
                    MeasurementKind::Height {
                        point: p,
                        level,
                        reading: r,
                    } => {
                        ui.monospace(format!(
                            "{} above {}   ±{:.0} mm",
                            u.signed(r.height),
                            level.name,
                            r.uncertainty_m * 1000.0
                        ));
                        point(ui, p);
                    }
                    MeasurementKind::Note { point: p, text, photo } => {
                        ui.add(
                            egui::TextEdit::multiline(text)
                                .hint_text("What is seen here")
                                .desired_rows(2)
                                .desired_width(300.0),
                        );
                        ui.horizontal(|ui| {
                            ui.label("Photo");
                            let mut path = photo.clone().unwrap_or_default();
                            if ui
                                .add(
                                    egui::TextEdit::singleline(&mut path)
                                        .hint_text("a file's path")
                                        .desired_width(220.0),
                                )
                                .changed()
                            {
                                *photo = (!path.trim().is_empty()).then(|| path.trim().to_owned());
                            }
                        });
                        if let Some(f) = photo
                            && !std::path::Path::new(f).is_file()
                        {
                            ui.colored_label(egui::Color32::from_rgb(230, 120, 60), "no such file");
                        }
                        point(ui, p);
                    }
                    MeasurementKind::PlaneOffset {
                        plane,
                        point: p,
                        reading: r,
                        ..
                    } => {
                        ui.monospace(format!(
                            "{:+.1} mm from the plane   ±{:.1} mm",
                            r.offset_m * 1000.0,
                            r.uncertainty_m * 1000.0
                        ));
                        ui.small(format!("the plane {}", plane.describe()));
                        point(ui, p);
                    }
                }
                ui.separator();
            }
        });
    if let Some(i) = delete {
        m.list.items.remove(i);
    }
}

/// The export: a path, and a button for each format (CSV, GeoJSON in the scene's CRS, DXF),
/// each writing the path with its extension.
fn export_row(ui: &mut egui::Ui, m: &mut MeasureUi, crs: &str) {
    ui.horizontal(|ui| {
        ui.add(egui::TextEdit::singleline(&mut *m.export).desired_width(180.0));
        for (label, ext) in [("CSV", "csv"), ("GeoJSON", "geojson"), ("DXF", "dxf")] {
            if ui
                .button(label)
                .on_hover_text(format!("Export the measurements as .{ext}"))
                .clicked()
            {
                let path = PathBuf::from(m.export.trim()).with_extension(ext);
                m.status.0 = match crate::measure::export(&m.list, &path, crs) {
                    Ok(()) => format!(
                        "Exported {} measurements to {}",
                        m.list.items.len(),
                        path.display()
                    ),
                    Err(e) => format!("Export failed: {e}"),
                };
            }
        }
    });
}

/// Each measurement's name, or a distance's length at its middle, in the 3D view (never
/// over the panels).
fn measurement_labels(view: &InView, m: &MeasureUi) {
    let painter = view
        .ctx
        .layer_painter(egui::LayerId::new(
            egui::Order::Background,
            egui::Id::new("measure_labels"),
        ))
        .with_clip_rect(view.clip);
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
        if item.kind.points().is_empty() {
            continue;
        }
        // A point's name at it; a distance's or a polyline's reading at its middle; an area's,
        // an angle's or an offset's at the point it reads.
        let at = match &item.kind {
            MeasurementKind::Point(p) => {
                if let Some(s) = view.screen(p.crs) {
                    label(s, item.name.clone());
                }
                continue;
            }
            MeasurementKind::Distance { a, b, .. } => cupola_core::georef::Enh::new(
                0.5 * (a.crs.e + b.crs.e),
                0.5 * (a.crs.n + b.crs.n),
                0.5 * (a.crs.h + b.crs.h),
            ),
            MeasurementKind::Polyline { points, .. } => points[points.len() / 2].crs,
            MeasurementKind::Area { points, .. } => {
                let n = points.len() as f64;
                let sum = points.iter().fold((0.0, 0.0, 0.0), |s, p| {
                    (s.0 + p.crs.e, s.1 + p.crs.n, s.2 + p.crs.h)
                });
                cupola_core::georef::Enh::new(sum.0 / n, sum.1 / n, sum.2 / n)
            }
            MeasurementKind::Angle { vertex, .. } => vertex.crs,
            MeasurementKind::Height { point, .. } | MeasurementKind::PlaneOffset { point, .. } => {
                point.crs
            }
            MeasurementKind::Note { point, text, .. } => {
                if let Some(s) = view.screen(point.crs) {
                    note_pin(&painter, view.ctx, s, &item.name, text);
                }
                continue;
            }
        };
        if let Some(s) = view.screen(at) {
            label(s, item.kind.headline_in(m.list.units));
        }
    }
}

/// A note's pin: an orange disc with its title beside it, and its text while the pointer is
/// on the disc.
fn note_pin(painter: &egui::Painter, ctx: &egui::Context, at: egui::Pos2, title: &str, text: &str) {
    const RADIUS: f32 = 7.0;
    let orange = egui::Color32::from_rgb(240, 140, 30);
    painter.circle(
        at,
        RADIUS,
        orange,
        egui::Stroke::new(2.0, egui::Color32::WHITE),
    );
    painter.text(
        at + egui::vec2(RADIUS + 4.0, 0.0),
        egui::Align2::LEFT_CENTER,
        title,
        egui::FontId::proportional(14.0),
        orange,
    );
    let hovered = ctx
        .input(|i| i.pointer.hover_pos())
        .is_some_and(|p| p.distance(at) <= RADIUS + 2.0);
    if hovered && !text.is_empty() {
        let galley = painter.layout(
            text.to_owned(),
            egui::FontId::proportional(14.0),
            egui::Color32::WHITE,
            320.0,
        );
        let corner = at + egui::vec2(RADIUS + 4.0, 10.0);
        let back = egui::Rect::from_min_size(corner, galley.size()).expand(5.0);
        painter.rect_filled(back, 4.0, egui::Color32::from_black_alpha(200));
        painter.galley(corner, galley, egui::Color32::WHITE);
    }
}
