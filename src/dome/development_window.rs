//! The Development tab of the workspace ([`crate::ui::workspace`]): the Develop action with its options, progress and Cancel; the
//! accuracy summary; a viewer of the development (scroll to zoom, drag to pan) with the zone
//! names and a scale bar, where the point under the pointer is marked on the dome and the
//! point pointed at on the dome is ringed; distances measured on it in true metres; export.

use crate::dome::DomeAnalysis;
use crate::dome::development::{
    CancelDevelopment, DevelopedDome, DevelopmentHover, Developments, Export, RunDevelopment,
    SCREEN_PX_PER_M, SurfaceKind, export_development,
};
use crate::navigation::PointerOverUi;
use crate::session::export_folder;
use crate::ui::UiSystems;
use crate::ui::widgets::{RunRequest, run_row, run_status};
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::dome::budget::MAX_DISTORTION;
use cupola_core::dome::development::CapProjection;
use cupola_core::dome::development::Method;
use cupola_core::dome::development::{CapOptions, DevelopOptions};
use cupola_core::dome::development::{Paper, Print, drawing_to_px, px_to_drawing};
use glam::DVec2;

/// Adds the Development tab to the UI.
pub struct DevelopmentWindowPlugin;

impl Plugin for DevelopmentWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_development_ui.in_set(UiSystems::Windows),
        );
    }
}

/// The viewer's state: its texture, zoom and pan, the points measured, the print options.
struct Viewer {
    texture: Option<(u64, egui::TextureHandle)>,
    /// 1: the whole collage fits the viewer's width.
    zoom: f32,
    /// Screen offset of the image's top left from the viewer's, points.
    pan: egui::Vec2,
    /// Points measured, on the drawing, metres.
    measured: Vec<DVec2>,
    /// Whether the pointer marked the dome from here last frame.
    hovering: bool,
    dpi: f64,
    /// The paper the exported PDF is laid out on.
    paper: Paper,
    export: std::sync::Arc<std::sync::Mutex<String>>,
}

impl Default for Viewer {
    fn default() -> Self {
        Viewer {
            texture: None,
            zoom: 1.0,
            pan: egui::Vec2::ZERO,
            measured: Vec::new(),
            hovering: false,
            dpi: 300.0,
            paper: Paper::default(),
            export: Default::default(),
        }
    }
}

/// The development's state the window shows and edits, and the requests it sends.
#[derive(bevy::ecs::system::SystemParam)]
struct DevelopmentUi<'w> {
    analysis: Res<'w, DomeAnalysis>,
    developments: ResMut<'w, Developments>,
    hover: ResMut<'w, DevelopmentHover>,
    run: MessageWriter<'w, RunDevelopment>,
    cancel: MessageWriter<'w, CancelDevelopment>,
}

fn draw_development_ui(
    tab_areas: Res<TabAreas>,
    mut contexts: EguiContexts,
    mut viewer: Local<Viewer>,
    mut dev: DevelopmentUi,
    session: Option<Res<crate::session::SessionDir>>,
    scene: Option<Res<crate::scene::CurrentScene>>,
    mut over: ResMut<PointerOverUi>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    // A surface of its own to develop (a vault), other than its dome.
    let surface = scene
        .as_ref()
        .and_then(|s| crate::dome::development::own_surface(&s.0))
        .map(|d| (d.node.clone(), d.scale));
    let export_dir = export_folder(session.as_deref(), scene.as_deref(), "development");
    show_tab(&ctx, &tab_areas, Tab::Development, |ui| {
        controls(
            ui,
            &mut dev,
            surface.as_ref().map(|(n, s)| (n.as_str(), *s)),
        );
        let Some(result) = dev.developments.result.clone() else {
            return;
        };
        summary(ui, &result);
        ui.horizontal(|ui| {
            ui.label("Print at");
            ui.add(
                egui::DragValue::new(&mut viewer.dpi)
                    .range(30.0..=1200.0)
                    .speed(10.0)
                    .suffix(" dpi"),
            );
            egui::ComboBox::from_id_salt("development paper")
                .selected_text(format!("PDF on {}", viewer.paper.name()))
                .show_ui(ui, |ui| {
                    for paper in [Paper::A4, Paper::A3, Paper::A2, Paper::A1, Paper::A0] {
                        ui.selectable_value(&mut viewer.paper, paper, paper.name());
                    }
                });
            let scale = result.surface.scale;
            if ui
                .button("Export development")
                .on_hover_text(
                    "Report (CSV, Markdown), developed model, collage, zone sheets, the PDF \
                         at true scale and the DXF of the outlines",
                )
                .clicked()
            {
                let print = Print {
                    scale,
                    dpi: viewer.dpi,
                };
                let status = viewer.export.clone();
                let source = match scene.as_deref() {
                    Some(scene) => format!("{}, node {}", scene.0.name, result.surface.name),
                    None => format!("node {}", result.surface.name),
                };
                export_development(
                    result.clone(),
                    Export {
                        print,
                        paper: viewer.paper,
                        source,
                    },
                    export_dir.clone(),
                    status,
                );
            }
            if let Ok(s) = viewer.export.lock() {
                ui.small(s.as_str());
            }
        });
        let generation = dev.developments.generation;
        view(ui, &mut viewer, &result, generation, &mut dev.hover);
    });
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// Method, summit cap and the budget under one header that says what they are set to; the
/// Develop action with its progress and Cancel, how the run ended. For the scene's own
/// `surface` (a vault), the budget and the action.
fn controls(ui: &mut egui::Ui, dev: &mut DevelopmentUi, surface: Option<(&str, f64)>) {
    // The drawing the budget's default is the tolerance of: the scene's surface's, or the
    // last segmentation's (which the run develops), else the next one's.
    let segment = match surface {
        Some((_, scale)) => cupola_core::dome::SegmentOptions {
            scale,
            ..Default::default()
        },
        None => dev
            .analysis
            .result
            .as_ref()
            .map_or(&dev.analysis.options, |r| &r.segmentation.options)
            .clone(),
    };
    let tolerance = (segment.scale, segment.tolerance_m());
    egui::CollapsingHeader::new(options_header(
        &dev.developments,
        tolerance,
        surface.is_none(),
    ))
    .id_salt("development options")
    .default_open(false)
    .show(ui, |ui| {
        if surface.is_none() {
            method_and_cap(ui, &mut dev.developments.options);
        }
        budget_controls(ui, &mut dev.developments, tolerance);
    });
    // The scene's own surface is always there to develop; the dome once it is segmented.
    let (action, ready, idle) = match surface {
        Some((node, _)) => (
            format!("Develop `{node}`"),
            true,
            "Within the budget, in the background: a drum or cone unrolled exactly in one \
             zone, other surfaces web by web, cylinders unrolled exactly, the rest projected \
             zone by zone.",
        ),
        None if dev.analysis.result.is_some() => (
            "Develop the dome".to_string(),
            true,
            "Each zone developed band by band into one true-size island, and the cells of the \
             zones that miss the budget divided until none does, in the background; a drum or \
             cone unrolled exactly in one zone.",
        ),
        None => (
            "Develop the dome".to_string(),
            false,
            "Segment the dome first (Dome window).",
        ),
    };
    let progress = dev.developments.run.progress();
    match run_row(ui, progress, &action, ready) {
        RunRequest::Start => {
            dev.run.write(RunDevelopment);
        }
        RunRequest::Cancel => {
            dev.cancel.write(CancelDevelopment);
        }
        RunRequest::None => {}
    }
    run_status(ui, &dev.developments.run.status, idle);
}

/// What the options are set to, for their header; `tolerance` is the drawing's scale and its
/// graphic tolerance, metres.
fn options_header(developments: &Developments, tolerance: (f64, f64), dome: bool) -> String {
    let side_m = developments.max_error_m.unwrap_or(tolerance.1);
    let budget = format!(
        "{:.1} mm, {:.1} %",
        side_m * 1e3,
        developments.max_distortion.unwrap_or(MAX_DISTORTION) * 100.0
    );
    if !dome {
        return format!("Budget: {budget}");
    }
    let options = &developments.options;
    let method = match options.method {
        Method::TrueLength => "true length",
        Method::Balanced => "balanced",
        Method::Study => "as in the study",
    };
    let cap = match options.cap {
        Some(c) => format!("a cap above {:.2} m", c.above_m),
        None => "no cap".to_string(),
    };
    format!("Options: {method}, {cap}, budget {budget}")
}

/// The bands' method and the summit cap.
fn method_and_cap(ui: &mut egui::Ui, options: &mut DevelopOptions) {
    ui.horizontal(|ui| {
        ui.label("Bands:");
        ui.radio_value(&mut options.method, Method::TrueLength, "true length")
            .on_hover_text("Each band unrolled to true length and sewn meridian by meridian");
        ui.radio_value(&mut options.method, Method::Balanced, "balanced")
            .on_hover_text("True length, sewn from each zone's middle band: less shear");
        ui.radio_value(&mut options.method, Method::Study, "as in the study")
            .on_hover_text("Orthographic projection, rigid fit, shared vertices merged");
    });
    ui.horizontal_wrapped(|ui| {
        let mut cap = options.cap.is_some();
        ui.checkbox(&mut cap, "Summit cap in one piece above");
        let mut c = options.cap.unwrap_or(CapOptions {
            above_m: 9.5,
            projection: CapProjection::default(),
        });
        ui.add(
            egui::DragValue::new(&mut c.above_m)
                .range(0.5..=100.0)
                .speed(0.05)
                .suffix(" m"),
        );
        ui.radio_value(
            &mut c.projection,
            CapProjection::Orthographic,
            "orthographic",
        )
        .on_hover_text("Along the dome's axis: the rim and the eye keep their lengths");
        ui.radio_value(
            &mut c.projection,
            CapProjection::Stereographic,
            "stereographic",
        )
        .on_hover_text("Conformal, for a spherical cap only");
        options.cap = cap.then_some(c);
    });
}

/// The budget every zone is developed within: the error on a side (the graphic tolerance of
/// the drawing at `scale`, `tolerance_m`, until set) and the stretch of an edge.
fn budget_controls(
    ui: &mut egui::Ui,
    developments: &mut Developments,
    (scale, tolerance_m): (f64, f64),
) {
    ui.horizontal_wrapped(|ui| {
        ui.label("Budget: sides within");
        let mut mm = developments.max_error_m.unwrap_or(tolerance_m) * 1e3;
        let side = ui
            .add(
                egui::DragValue::new(&mut mm)
                    .range(0.1..=1000.0)
                    .speed(0.1)
                    .max_decimals(1)
                    .suffix(" mm"),
            )
            .on_hover_text(
                "The most any side of any zone may differ from its length on the surface",
            );
        if side.changed() {
            developments.max_error_m = Some(mm * 1e-3);
        }
        match developments.max_error_m {
            None => {
                ui.small(format!("(the 1:{scale} drawing's tolerance)"));
            }
            Some(_) => {
                if ui
                    .small_button(format!("1:{scale} tolerance"))
                    .on_hover_text("Back to the drawing's graphic tolerance")
                    .clicked()
                {
                    developments.max_error_m = None;
                }
            }
        }
        ui.label("edges stretched at most");
        let mut percent = developments.max_distortion.unwrap_or(MAX_DISTORTION) * 100.0;
        if ui
            .add(
                egui::DragValue::new(&mut percent)
                    .range(0.5..=100.0)
                    .speed(0.1)
                    .max_decimals(1)
                    .suffix(" %"),
            )
            .changed()
        {
            developments.max_distortion = Some(percent / 100.0);
        }
    });
}

/// What the last run found: the budget and the rounds it took, the largest boundary error,
/// distortion, checks.
fn summary(ui: &mut egui::Ui, result: &DevelopedDome) {
    let dev = &result.development;
    let d = dev.distortion();
    let faults: usize = dev
        .islands
        .iter()
        .map(|i| i.check.inverted + i.check.crossings)
        .sum();
    ui.separator();
    let how = match &result.surface.kind {
        SurfaceKind::Dome => format!("{:?}", dev.options.method),
        SurfaceKind::Vault { webs, unrolled } => {
            format!("{webs} webs, {unrolled} zones unrolled exactly")
        }
        SurfaceKind::Cone { shape } => format!("{shape}, unrolled exactly"),
    };
    ui.label(rounds_text(result));
    if let Some(why) = &dev.cap_in_gores {
        ui.small(why);
    }
    ui.label(format!(
        "{} islands ({how}); largest |La − Las|, |Ld − Lds| {:.1} mm (all sides {:.1} mm); {} ({:.2} s)",
        dev.islands.len(),
        dev.worst_boundary_error() * 1e3,
        dev.worst_side_error() * 1e3,
        if faults == 0 {
            "no overlaps".to_string()
        } else {
            format!("{faults} overlap faults")
        },
        result.seconds
    ));
    ui.small(format!(
        "Edges: largest linear distortion {:.2} %, RMS {:.2} %; area ratio {:.4}; largest angle change {:.1}°.{}",
        d.max_linear * 100.0,
        d.rms_linear * 100.0,
        d.area_ratio,
        d.max_angle_deg,
        if result.textured {
            ""
        } else {
            " No fresco in memory: zones in their colours."
        }
    ));
}

/// The budget the development met and the rounds it took, in words.
pub fn rounds_text(result: &DevelopedDome) -> String {
    let budget = &result.budget;
    let rounds = match result.rounds.len() {
        0 | 1 => "in one round".to_string(),
        n => format!(
            "in {n} rounds: {} zones, then {} (the cells of the zones that missed divided)",
            result.rounds[0].zones,
            result.rounds[1..]
                .iter()
                .map(|r| r.zones.to_string())
                .collect::<Vec<_>>()
                .join(", then ")
        ),
    };
    format!(
        "Every zone within the budget of {:.1} mm on a side and {:.1} % on an edge, {rounds}.",
        budget.side_m * 1e3,
        budget.distortion * 100.0
    )
}

/// A length for a scale bar at least `min` long: 1, 2 or 5 × a power of ten.
fn nice_length(min: f64) -> f64 {
    let p = 10f64.powf(min.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|k| k * p)
        .find(|l| *l >= min)
        .unwrap_or(10.0 * p)
}

/// The viewer: the collage, names, scale bar, both hover marks and the measurement.
fn view(
    ui: &mut egui::Ui,
    viewer: &mut Viewer,
    result: &DevelopedDome,
    generation: u64,
    hover: &mut DevelopmentHover,
) {
    let (w, h, bytes) = &result.image;
    if viewer.texture.as_ref().is_none_or(|t| t.0 != generation) {
        let image = egui::ColorImage::from_rgb([*w as usize, *h as usize], bytes);
        let texture = ui
            .ctx()
            .load_texture("development", image, egui::TextureOptions::LINEAR);
        viewer.texture = Some((generation, texture));
        viewer.measured.clear();
    }
    let Some((_, texture)) = &viewer.texture else {
        return;
    };
    // A resizable window offers all the screen below it: the viewer keeps a fixed height.
    let size = egui::vec2(ui.available_width().max(200.0), 190.0);
    let (rect, response) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
    let fit = rect.width() / *w as f32;
    // Scroll zooms about the pointer; dragging pans.
    if let Some(pointer) = response.hover_pos() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll != 0.0 {
            let old = fit * viewer.zoom;
            viewer.zoom = (viewer.zoom * (scroll / 200.0).exp()).clamp(0.5, 40.0);
            let new = fit * viewer.zoom;
            let at = pointer - rect.min - viewer.pan;
            viewer.pan = pointer - rect.min - at * (new / old);
        }
    }
    if response.dragged() {
        viewer.pan += response.drag_delta();
    }
    let s = fit * viewer.zoom;
    let to_screen = |px: DVec2| rect.min + viewer.pan + egui::vec2(px.x as f32, px.y as f32) * s;
    let to_image = |p: egui::Pos2| {
        let q = (p - rect.min - viewer.pan) / s;
        DVec2::new(q.x as f64, q.y as f64)
    };
    let ppm = SCREEN_PX_PER_M;
    let layout = &result.layout;
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 0.0, egui::Color32::from_gray(235));
    let image_rect = egui::Rect::from_min_size(
        to_screen(DVec2::ZERO),
        egui::vec2(*w as f32 * s, *h as f32 * s),
    );
    painter.image(
        texture.id(),
        image_rect,
        egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
        egui::Color32::WHITE,
    );
    let drawing_screen = |p: DVec2| to_screen(drawing_to_px(p, layout, ppm));
    let dev = &result.development;
    for place in &layout.placements {
        let island = &dev.islands[place.island];
        let centre = drawing_screen(place.offset + island.size_m * 0.5);
        if island.size_m.x * ppm * s as f64 > 24.0 {
            painter.text(
                centre,
                egui::Align2::CENTER_CENTER,
                &island.name,
                egui::FontId::proportional(13.0),
                egui::Color32::BLACK,
            );
        }
    }
    // Scale bar: at least 80 points long.
    let metres = nice_length(80.0 / (ppm * s as f64));
    let bar = egui::pos2(rect.left() + 12.0, rect.bottom() - 16.0);
    let length = (metres * ppm * s as f64) as f32;
    painter.rect_filled(
        egui::Rect::from_min_max(
            bar - egui::vec2(6.0, 10.0),
            bar + egui::vec2(length + 52.0, 10.0),
        ),
        3.0,
        egui::Color32::from_white_alpha(220),
    );
    painter.line_segment(
        [bar, bar + egui::vec2(length, 0.0)],
        egui::Stroke::new(3.0, egui::Color32::BLACK),
    );
    painter.text(
        bar + egui::vec2(length + 6.0, 0.0),
        egui::Align2::LEFT_CENTER,
        format!("{metres} m"),
        egui::FontId::proportional(12.0),
        egui::Color32::BLACK,
    );
    // The pointer on the development marks the dome.
    let under = response
        .hover_pos()
        .map(|p| px_to_drawing(to_image(p), layout, ppm));
    match under.and_then(|p| DevelopmentHover::dome_point(result, p).map(|d| (p, d))) {
        Some((p, d)) => {
            hover.on_plan = Some(p);
            hover.on_dome = Some(d);
            viewer.hovering = true;
        }
        None if viewer.hovering => {
            *hover = DevelopmentHover::default();
            viewer.hovering = false;
        }
        None => {}
    }
    if let Some(p) = hover.on_plan {
        let c = drawing_screen(p);
        painter.circle_stroke(c, 7.0, egui::Stroke::new(2.0, egui::Color32::WHITE));
        painter.circle_stroke(
            c,
            5.0,
            egui::Stroke::new(2.0, egui::Color32::from_rgb(255, 25, 150)),
        );
    }
    // Clicks measure: two points of one zone, in true metres.
    if response.clicked()
        && let Some(p) = under
        && layout.island_at(dev, p).is_some()
    {
        if viewer.measured.len() >= 2 {
            viewer.measured.clear();
        }
        viewer.measured.push(p);
    }
    for p in &viewer.measured {
        painter.circle_filled(
            drawing_screen(*p),
            4.0,
            egui::Color32::from_rgb(20, 90, 220),
        );
    }
    if let [a, b] = viewer.measured[..] {
        painter.line_segment(
            [drawing_screen(a), drawing_screen(b)],
            egui::Stroke::new(2.0, egui::Color32::from_rgb(20, 90, 220)),
        );
    }
    ui.horizontal(|ui| {
        ui.small(measurement_text(result, &viewer.measured));
        if !viewer.measured.is_empty() && ui.small_button("Clear").clicked() {
            viewer.measured.clear();
        }
        if ui.small_button("Fit").clicked() {
            viewer.zoom = 1.0;
            viewer.pan = egui::Vec2::ZERO;
        }
    });
}

/// The measurement's reading: the distance on the development and between the same points
/// on the dome.
pub fn measurement_text(result: &DevelopedDome, measured: &[DVec2]) -> String {
    let dev = &result.development;
    match measured {
        [] => "Click two points of a zone to measure on the development.".into(),
        [_] => "Click a second point of the same zone.".into(),
        [a, b, ..] => {
            let (za, zb) = (
                result.layout.island_at(dev, *a),
                result.layout.island_at(dev, *b),
            );
            match (za, zb) {
                (Some((ia, _)), Some((ib, _))) if ia == ib => {
                    let on_dome = DevelopmentHover::dome_point(result, *a)
                        .zip(DevelopmentHover::dome_point(result, *b))
                        .map(|(p, q)| p.distance(q));
                    format!(
                        "{}: {:.3} m on the development{}",
                        dev.islands[ia].name,
                        a.distance(*b),
                        on_dome.map_or(String::new(), |d| format!(
                            ", {d:.3} m in a straight line on the dome"
                        ))
                    )
                }
                _ => "The two points lie in different zones: the collage's gaps are not the dome's; measure within one zone.".into(),
            }
        }
    }
}
