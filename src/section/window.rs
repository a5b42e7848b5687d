//! The Section tab of the workspace ([`crate::ui::workspace`]): choose the cutting plane (a plan at a height, a section along the
//! last distance measured, a cut through the last three points), see the drawing in 2D — the
//! cut heavy, the fabric beyond light, a scale bar and the CRS's ticks —, pan it (drag) and
//! zoom it (wheel), read the drawing's coordinates under the pointer, pick dimension lines
//! (two clicks, snapped to the drawing's points within a few pixels) and export it at 1:N.
//!
//! Opened from View → Section window. Part of the UI, so left out of headless tests;
//! everything it does goes through the section plugin's messages and resource.

use super::{AddDimension, CutSection, ExportSection, Section};
use crate::measure::Measurements;
use crate::scene::{CollisionWorld, CurrentScene};
use crate::ui::UiSystems;
use crate::ui::widgets::progress_with_cancel;
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::drawing::{Drawing, Format, View};
use cupola_core::visit::MeasurementKind;
use glam::DVec2;
use std::sync::Arc;

/// Adds the Section tab to the UI.
pub struct SectionWindowPlugin;

impl Plugin for SectionWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_section_window.in_set(UiSystems::Windows),
        );
    }
}

/// Pixels within which a click takes the drawing's nearest point.
const SNAP_PX: f32 = 8.0;

/// How the 2D view shows the drawing: what it shows, its centre and zoom, and the first end
/// of a dimension being picked.
#[derive(Default)]
pub struct DrawingView {
    shown: Option<Arc<Drawing>>,
    centre: DVec2,
    px_per_m: f64,
    first: Option<DVec2>,
    plan_h: Option<f64>,
}

#[derive(bevy::ecs::system::SystemParam)]
pub struct SectionUi<'w> {
    section: ResMut<'w, Section>,
    cut: MessageWriter<'w, CutSection>,
    dimension: MessageWriter<'w, AddDimension>,
    export: MessageWriter<'w, ExportSection>,
    measurements: Option<Res<'w, Measurements>>,
    world: Option<Res<'w, CollisionWorld>>,
}

fn draw_section_window(
    tab_areas: Res<TabAreas>,
    mut contexts: EguiContexts,
    mut s: SectionUi,
    scene: Option<Res<CurrentScene>>,
    mut view: Local<DrawingView>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    let georef = &scene.0.georeference;
    // The plan's height: the last plan's, else a conventional cut 0.8 m under the eye of
    // the spawn viewpoint (1.5 m over a floor), else 1.5 m over the lowest surface.
    if let Some(d) = &s.section.drawing
        && let View::Plan { height } = d.view
        && view.shown.as_ref().is_none_or(|v| !Arc::ptr_eq(v, d))
    {
        view.plan_h = Some(height);
    }
    let default_h = scene
        .0
        .spawn_viewpoint()
        .map(|v| v.eye.h - 0.8)
        .or_else(|| {
            s.world
                .as_ref()
                .map(|w| w.bounds().min.y as f64 + georef.origin.h + 1.5)
        })
        .unwrap_or(georef.origin.h + 1.5);
    let mut height = *view.plan_h.get_or_insert(default_h);
    let items = s
        .measurements
        .as_ref()
        .map(|m| m.items.as_slice())
        .unwrap_or(&[]);
    let last_distance = items.iter().rev().find_map(|m| match &m.kind {
        MeasurementKind::Distance { a, b, .. } => Some((a.crs, b.crs)),
        _ => None,
    });
    let last_three: Vec<_> = items
        .iter()
        .flat_map(|m| m.kind.points())
        .map(|p| p.crs)
        .collect::<Vec<_>>()
        .into_iter()
        .rev()
        .take(3)
        .collect();
    show_tab(&ctx, &tab_areas, Tab::Section, |ui| {
        ui.horizontal(|ui| {
            ui.label("Plan at H");
            ui.add(
                egui::DragValue::new(&mut height)
                    .speed(0.05)
                    .suffix(" m")
                    .max_decimals(3),
            );
            if ui.button("Cut").clicked() {
                s.cut.write(CutSection(View::Plan { height }));
            }
        });
        ui.horizontal(|ui| {
            let along = ui
                .add_enabled(
                    last_distance.is_some(),
                    egui::Button::new("Section along the last distance"),
                )
                .on_disabled_hover_text(
                    "Measure a distance first: its ends give the section's line",
                );
            if along.clicked()
                && let Some((a, b)) = last_distance
            {
                s.cut.write(CutSection(View::Section {
                    from: DVec2::new(a.e, a.n),
                    to: DVec2::new(b.e, b.n),
                }));
            }
            let through = ui
                .add_enabled(
                    last_three.len() == 3,
                    egui::Button::new("Through the last three points"),
                )
                .on_disabled_hover_text("Pick three points first (any measuring tool)");
            if through.clicked() {
                s.cut.write(CutSection(View::Plane {
                    points: [last_three[2], last_three[1], last_three[0]],
                }));
            }
        });
        ui.horizontal(|ui| {
            ui.label("Scale 1:");
            ui.add(
                egui::DragValue::new(&mut s.section.scale)
                    .range(1.0..=5000.0)
                    .speed(1.0),
            );
            for (label, format) in [
                ("PDF", Format::Pdf),
                ("SVG", Format::Svg),
                ("DXF", Format::Dxf),
                ("PNG", Format::Png),
                ("GeoJSON", Format::GeoJson),
            ] {
                if ui
                    .add_enabled(s.section.drawing.is_some(), egui::Button::new(label))
                    .on_hover_text("Export the drawing at the scale, with its dimensions")
                    .clicked()
                {
                    s.export.write(ExportSection { format, path: None });
                }
            }
        });
        if let Some(f) = s.section.run.progress()
            && progress_with_cancel(ui, f, 200.0)
        {
            s.section.run.cancel();
        }
        if !s.section.status.is_empty() {
            ui.weak(&s.section.status);
        }
        if let Some(d) = s.section.drawing.clone() {
            drawing_view(ui, &d, &mut view, &mut s);
        }
    });
    if let Some(h) = view.plan_h.as_mut() {
        *h = height;
    }
    Ok(())
}

/// The drawing in 2D, with its interaction.
fn drawing_view(ui: &mut egui::Ui, d: &Arc<Drawing>, view: &mut DrawingView, s: &mut SectionUi) {
    let size = egui::vec2(ui.available_width().clamp(320.0, 900.0), 340.0);
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
    let (lo, hi) = d.extent;
    if !view.shown.as_ref().is_some_and(|v| Arc::ptr_eq(v, d)) {
        view.shown = Some(d.clone());
        view.centre = 0.5 * (lo + hi);
        let span = hi - lo;
        view.px_per_m = (rect.width() as f64 / span.x).min(rect.height() as f64 / span.y) * 0.95;
        view.first = None;
    }
    let c = rect.center();
    let to_px = |p: DVec2, v: &DrawingView| {
        let q = (p - v.centre) * v.px_per_m;
        egui::pos2(c.x + q.x as f32, c.y - q.y as f32)
    };
    let to_m = |px: egui::Pos2, v: &DrawingView| {
        v.centre + DVec2::new((px.x - c.x) as f64, (c.y - px.y) as f64) / v.px_per_m
    };
    if response.dragged() {
        let delta = response.drag_delta();
        view.centre -= DVec2::new(delta.x as f64, -delta.y as f64) / view.px_per_m;
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0
            && let Some(at) = response.hover_pos()
        {
            let before = to_m(at, view);
            view.px_per_m *= (scroll as f64 * 0.003).exp();
            let after = to_m(at, view);
            view.centre += before - after;
        }
    }
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::WHITE);
    let stroke = |w: f32, g: u8| egui::Stroke::new(w, egui::Color32::from_gray(g));
    for (lines, st) in [(&d.beyond, stroke(1.0, 120)), (&d.cut, stroke(2.0, 0))] {
        for l in lines.iter() {
            let mut pts: Vec<egui::Pos2> = l.points.iter().map(|&p| to_px(p, view)).collect();
            if l.closed
                && let Some(&first) = pts.first()
            {
                pts.push(first);
            }
            painter.add(egui::Shape::line(pts, st));
        }
    }
    // The CRS's ticks along the edges, about 80 px apart.
    let (ax, ay) = d.view.axes();
    let step = [0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0]
        .into_iter()
        .find(|g| g * view.px_per_m >= 80.0)
        .unwrap_or(100.0);
    let (m_lo, m_hi) = (to_m(rect.left_bottom(), view), to_m(rect.right_top(), view));
    let font = egui::FontId::proportional(10.0);
    let ink = egui::Color32::from_gray(60);
    let mut x = (m_lo.x / step).ceil() * step;
    while x <= m_hi.x {
        let px = to_px(DVec2::new(x, m_lo.y), view).x;
        painter.line_segment(
            [
                egui::pos2(px, rect.bottom()),
                egui::pos2(px, rect.bottom() - 6.0),
            ],
            stroke(1.0, 60),
        );
        painter.text(
            egui::pos2(px, rect.bottom() - 8.0),
            egui::Align2::CENTER_BOTTOM,
            format!("{ax} {x:.1}"),
            font.clone(),
            ink,
        );
        x += step;
    }
    let mut y = (m_lo.y / step).ceil() * step;
    while y <= m_hi.y {
        let py = to_px(DVec2::new(m_lo.x, y), view).y;
        painter.line_segment(
            [
                egui::pos2(rect.left(), py),
                egui::pos2(rect.left() + 6.0, py),
            ],
            stroke(1.0, 60),
        );
        painter.text(
            egui::pos2(rect.left() + 8.0, py),
            egui::Align2::LEFT_CENTER,
            format!("{ay} {y:.1}"),
            font.clone(),
            ink,
        );
        y += step;
    }
    // The scale bar: one step, bottom right.
    let bar = step as f32 * view.px_per_m as f32;
    let right = rect.right_bottom() + egui::vec2(-10.0, -24.0);
    painter.line_segment([right - egui::vec2(bar, 0.0), right], stroke(3.0, 0));
    painter.text(
        right - egui::vec2(bar / 2.0, 4.0),
        egui::Align2::CENTER_BOTTOM,
        format!("{step} m"),
        font.clone(),
        ink,
    );
    // Dimension lines.
    let red = egui::Color32::from_rgb(200, 40, 30);
    for &(a, b) in &s.section.dimensions {
        let (pa, pb) = (to_px(a, view), to_px(b, view));
        painter.line_segment([pa, pb], egui::Stroke::new(1.5, red));
        for p in [pa, pb] {
            painter.circle_filled(p, 2.5, red);
        }
        painter.text(
            pa + (pb - pa) * 0.5 - egui::vec2(0.0, 4.0),
            egui::Align2::CENTER_BOTTOM,
            format!("{:.3} m", a.distance(b)),
            egui::FontId::proportional(12.0),
            red,
        );
    }
    // The pointer: snapped to the nearest point of the drawing within a few pixels.
    let snap = |at: egui::Pos2, v: &DrawingView| -> DVec2 {
        d.cut
            .iter()
            .chain(&d.beyond)
            .flat_map(|l| &l.points)
            .map(|&p| (p, to_px(p, v).distance(at)))
            .filter(|(_, px)| *px <= SNAP_PX)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map_or_else(|| to_m(at, v), |(p, _)| p)
    };
    if let Some(at) = response.hover_pos() {
        let p = snap(at, view);
        painter.circle_stroke(to_px(p, view), 4.0, egui::Stroke::new(1.0, red));
        if let Some(first) = view.first {
            painter.line_segment(
                [to_px(first, view), to_px(p, view)],
                egui::Stroke::new(1.0, red),
            );
        }
        painter.text(
            rect.left_top() + egui::vec2(6.0, 6.0),
            egui::Align2::LEFT_TOP,
            format!("{ax} {:.3}   {ay} {:.3}", p.x, p.y),
            egui::FontId::monospace(11.0),
            ink,
        );
    }
    if response.clicked()
        && let Some(at) = response.interact_pointer_pos()
    {
        let p = snap(at, view);
        match view.first.take() {
            Some(a) => {
                s.dimension.write(AddDimension(a, p));
            }
            None => view.first = Some(p),
        }
    }
    ui.horizontal_wrapped(|ui| {
        ui.weak("Click two points for a dimension; drag to pan, wheel to zoom.");
        let mut drop = None;
        for (k, &(a, b)) in s.section.dimensions.iter().enumerate() {
            if ui
                .small_button(format!("{:.3} m ✕", a.distance(b)))
                .on_hover_text("Remove this dimension")
                .clicked()
            {
                drop = Some(k);
            }
        }
        if let Some(k) = drop {
            s.section.dimensions.remove(k);
        }
    });
}
