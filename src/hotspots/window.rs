//! The Hotspots tab of the workspace ([`crate::ui::workspace`]) and the numbered markers: the list of the scene's hotspots, the card
//! of the open one (its title, description, states, deviation map and comparison), the
//! global toggles, and a numbered marker at each anchor in the 3D view — a fixed size on
//! screen, so readable at any distance, dimmed when the fabric hides it. Clicking a list
//! entry, or a marker (through bevy_picking, [`super::markers`]), glides to the hotspot's view
//! and opens its card. A comparison draws its divider (dragged in a swipe) and each side's
//! label.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through the hotspot
//! plugin's messages and resources.

use super::compare::{Compare, CompareLayout, EndCompare, StartCompare};
use super::deviation::{Deviations, HideDeviation, ShowDeviation};
use super::quantities::ProposalQuantities;
use super::tour::{Presentation, StartTour};
use super::{AllStates, ChooseState, FlyToHotspot, HotspotDisplay, HotspotStates};
use crate::navigation::PointerOverUi;
use crate::scene::{CollisionWorld, CurrentScene};
use crate::ui::widgets::progress_with_cancel;
use crate::ui::widgets::{InView, ViewCamera};
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use crate::ui::{UiSystems, ViewRect};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};

/// Adds the Hotspots tab and the markers to the UI.
pub struct HotspotWindowPlugin;

impl Plugin for HotspotWindowPlugin {
    fn build(&self, app: &mut App) {
        // A presentation hides the walkthrough's panels and windows, and shows its caption.
        app.configure_sets(
            EguiPrimaryContextPass,
            (UiSystems::Panels, UiSystems::Windows).run_if(super::tour::not_presenting),
        )
        .add_systems(
            EguiPrimaryContextPass,
            (
                draw_hotspots_ui.in_set(UiSystems::Windows),
                draw_caption.run_if(|p: Res<Presentation>| p.is_on()),
            ),
        )
        .add_systems(Update, show_the_card);
    }
}

/// A hotspot flown to (its marker or its entry clicked) has its card in front.
fn show_the_card(
    mut fly: MessageReader<super::FlyToHotspot>,
    mut show: MessageWriter<crate::ui::workspace::ShowTab>,
) {
    if fly.read().count() > 0 {
        show.write(crate::ui::workspace::ShowTab(Tab::Hotspots));
    }
}

/// What the window shows and the requests it sends.
#[derive(bevy::ecs::system::SystemParam)]
pub struct HotspotUi<'w> {
    states: Res<'w, HotspotStates>,
    display: ResMut<'w, HotspotDisplay>,
    choose: MessageWriter<'w, ChooseState>,
    all: MessageWriter<'w, AllStates>,
    fly: MessageWriter<'w, FlyToHotspot>,
    deviations: Res<'w, Deviations>,
    quantities: ResMut<'w, ProposalQuantities>,
    show_map: MessageWriter<'w, ShowDeviation>,
    hide_map: MessageWriter<'w, HideDeviation>,
    start_tour: MessageWriter<'w, StartTour>,
    presentation: Res<'w, Presentation>,
    compare: ResMut<'w, Compare>,
    start_compare: MessageWriter<'w, StartCompare>,
    end_compare: MessageWriter<'w, EndCompare>,
}

/// Restoration red for the markers and the card's accent.
const RED: egui::Color32 = egui::Color32::from_rgb(200, 40, 30);

fn draw_hotspots_ui(
    // The egui context and where the workspace shows this feature's tab.
    (mut contexts, tab_areas): (EguiContexts, Res<TabAreas>),
    mut h: HotspotUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    camera: ViewCamera,
    world: Option<Res<CollisionWorld>>,
    view_rect: Res<ViewRect>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    let hotspots = &scene.0.hotspots;
    if hotspots.is_empty() {
        return Ok(());
    }
    show_tab(&ctx, &tab_areas, Tab::Hotspots, |ui| {
        if !scene.0.tour.is_empty()
            && ui
                .button(format!(
                    "▶ Play the tour ({} stops, full screen)",
                    scene.0.tour.len()
                ))
                .on_hover_text("Page Down / Page Up (or a clicker) to move, Esc to leave")
                .clicked()
        {
            h.start_tour.write(StartTour);
        }
        ui.horizontal(|ui| {
            ui.checkbox(&mut h.display.markers, "markers");
            if ui.button("Everything as today").clicked() {
                h.all.write(AllStates::Today);
            }
            if ui.button("Everything restored").clicked() {
                h.all.write(AllStates::Restored);
            }
        });
        ui.separator();
        for (i, spot) in hotspots.iter().enumerate() {
            let state = h.states.choices.get(i).copied().unwrap_or(0);
            let label = format!(
                "{}  {}  — {}",
                i + 1,
                spot.title,
                spot.state_names()[state.min(spot.alternatives.len())]
            );
            if ui
                .selectable_label(h.states.open == Some(i), label)
                .clicked()
            {
                h.fly.write(FlyToHotspot(i));
            }
        }
        if let Some(i) = h.states.open
            && let Some(spot) = hotspots.get(i)
        {
            ui.separator();
            ui.heading(egui::RichText::new(&spot.title).color(RED));
            for paragraph in spot.paragraphs() {
                ui.label(paragraph);
            }
            let current = h.states.choices.get(i).copied().unwrap_or(0);
            ui.horizontal_wrapped(|ui| {
                for (k, name) in spot.state_names().iter().enumerate() {
                    let label = if k == 0 { "Today" } else { name };
                    if ui.selectable_label(current == k, label).clicked() {
                        h.choose.write(ChooseState {
                            hotspot: i,
                            state: k,
                        });
                    }
                }
            });
            if current > 0 {
                quantities_rows(ui, &mut h, i, current);
                deviation_row(ui, &mut h, i, current);
            }
            compare_row(ui, &mut h, i, current, &spot.state_names());
        }
    });
    let markers = super::markers::markers_shown(&h.display, &h.presentation, &h.compare);
    if markers && let Some(view) = camera.in_view(&ctx, &scene.0.georeference) {
        draw_markers(&view, &scene.0, world.as_deref());
    }
    if h.compare.on.is_some() {
        draw_compare(&ctx, &mut h, &scene.0, &view_rect);
    }
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// The numbered disc at each anchor, painted under every window and taking no input: the
/// clicks are bevy_picking's ([`super::markers`]). The title shows while the pointer is on it.
fn draw_markers(
    view: &InView,
    scene: &cupola_core::scene::SceneDef,
    world: Option<&CollisionWorld>,
) {
    let ctx = view.ctx;
    let eye = view.eye;
    let clip = view.clip;
    let painter = ctx.layer_painter(egui::LayerId::background());
    let pointer = ctx.input(|i| i.pointer.hover_pos());
    let radius = super::markers::MARKER_RADIUS_PX;
    for (i, spot) in scene.hotspots.iter().enumerate() {
        let anchor = scene.georeference.to_local(spot.anchor);
        let Some(at) = view.local(anchor) else {
            continue;
        };
        if !clip.contains(at) {
            continue;
        }
        // Hidden behind the fabric (a little short of the anchor, which sits on it).
        let hidden = world.is_some_and(|w| {
            let to = anchor - eye;
            let d = to.length();
            d > 0.5
                && w.bvh
                    .cast(&cupola_core::geometry::Ray::new(eye, to / d), 0.0, d - 0.3)
                    .is_some()
        });
        let alpha = if hidden { 90 } else { 255 };
        let fill = egui::Color32::from_rgba_unmultiplied(200, 40, 30, alpha);
        let white = egui::Color32::from_white_alpha(alpha);
        painter.circle(at, radius - 1.0, fill, egui::Stroke::new(2.0, white));
        painter.text(
            at,
            egui::Align2::CENTER_CENTER,
            (i + 1).to_string(),
            egui::FontId::proportional(15.0),
            white,
        );
        if pointer.is_some_and(|p| p.distance(at) <= radius) {
            let text = painter.layout_no_wrap(
                spot.title.clone(),
                egui::FontId::proportional(14.0),
                egui::Color32::WHITE,
            );
            let corner = at + egui::vec2(radius + 6.0, -text.size().y / 2.0);
            let back = egui::Rect::from_min_size(corner, text.size()).expand(4.0);
            painter.rect_filled(back, 4.0, egui::Color32::from_black_alpha(190));
            painter.galley(corner, text, egui::Color32::WHITE);
        }
    }
}

/// The card's comparison: the state to set beside the chosen one, the layout, start and end.
fn compare_row(
    ui: &mut egui::Ui,
    h: &mut HotspotUi,
    hotspot: usize,
    current: usize,
    states: &[&str],
) {
    let label = |k: usize| if k == 0 { "Today" } else { states[k] };
    let on = h.compare.on.filter(|c| c.hotspot == hotspot);
    let mut right = on.map_or(if current == 0 { 1 } else { 0 }, |c| c.right);
    let mut layout = on.map_or(CompareLayout::Swipe, |c| c.layout);
    ui.horizontal_wrapped(|ui| {
        ui.label("Compare with");
        egui::ComboBox::from_id_salt(("compare_with", hotspot))
            .selected_text(label(right))
            .show_ui(ui, |ui| {
                for k in 0..states.len() {
                    ui.selectable_value(&mut right, k, label(k));
                }
            });
        ui.selectable_value(&mut layout, CompareLayout::Swipe, "swipe");
        ui.selectable_value(&mut layout, CompareLayout::SideBySide, "side by side");
        let start = StartCompare {
            hotspot,
            right,
            layout,
        };
        match on {
            Some(c) => {
                if ui.button("End compare").clicked() {
                    h.end_compare.write(EndCompare);
                } else if c.right != right || c.layout != layout {
                    h.start_compare.write(start);
                }
            }
            None => {
                if ui
                    .button("Compare")
                    .on_hover_text(
                        "Split the view: the chosen state on the left, this one on the right",
                    )
                    .clicked()
                {
                    h.start_compare.write(start);
                }
            }
        }
    });
}

/// The comparison's divider (dragged in a swipe) and each side's label.
fn draw_compare(
    ctx: &egui::Context,
    h: &mut HotspotUi,
    scene: &cupola_core::scene::SceneDef,
    view_rect: &ViewRect,
) {
    let Some(c) = h.compare.on else { return };
    let Some(spot) = scene.hotspots.get(c.hotspot) else {
        return;
    };
    let screen = ctx.content_rect();
    let whole = Rect::new(screen.min.x, screen.min.y, screen.max.x, screen.max.y);
    let Some((left, right)) = h.compare.viewports(view_rect.area().unwrap_or(whole)) else {
        return;
    };
    let names = spot.state_names();
    let name = |k: usize| if k == 0 { "Today" } else { names[k] };
    let chosen = h.states.choices.get(c.hotspot).copied().unwrap_or(0);
    let x = left.max.x;
    let painter = ctx.layer_painter(egui::LayerId::background());
    painter.line_segment(
        [egui::pos2(x, left.min.y), egui::pos2(x, left.max.y)],
        egui::Stroke::new(3.0, egui::Color32::WHITE),
    );
    if c.layout == CompareLayout::Swipe {
        let grip = egui::Rect::from_center_size(
            egui::pos2(x, (left.min.y + left.max.y) / 2.0),
            egui::vec2(22.0, 56.0),
        );
        let dragged = egui::Area::new(egui::Id::new("compare_divider"))
            .fixed_pos(grip.min)
            .order(egui::Order::Middle)
            .show(ctx, |ui| {
                let (rect, response) = ui.allocate_exact_size(grip.size(), egui::Sense::drag());
                ui.painter()
                    .rect_filled(rect, 8.0, egui::Color32::from_black_alpha(200));
                ui.painter().text(
                    rect.center(),
                    egui::Align2::CENTER_CENTER,
                    "◀▶",
                    egui::FontId::proportional(12.0),
                    egui::Color32::WHITE,
                );
                let response = response.on_hover_cursor(egui::CursorIcon::ResizeHorizontal);
                response.dragged().then(|| response.drag_delta().x)
            })
            .inner;
        let width = right.max.x - left.min.x;
        if let (Some(dx), Some(on)) = (dragged, h.compare.on.as_mut())
            && width > 0.0
        {
            on.divide = (on.divide + dx / width).clamp(0.0, 1.0);
        }
    }
    let tag = |id: &str, at: egui::Pos2, pivot: egui::Align2, text: String| {
        egui::Area::new(egui::Id::new(("compare_label", id.to_owned())))
            .fixed_pos(at)
            .pivot(pivot)
            .order(egui::Order::Middle)
            .interactable(false)
            .show(ctx, |ui| {
                // Dark enough to read over a sunlit wall.
                egui::Frame::new()
                    .fill(egui::Color32::from_black_alpha(215))
                    .corner_radius(5.0)
                    .inner_margin(egui::Margin::symmetric(12, 6))
                    .show(ui, |ui| {
                        ui.label(
                            egui::RichText::new(text)
                                .size(18.0)
                                .color(egui::Color32::WHITE),
                        );
                    });
            });
    };
    // At the foot of each side, clear of the panels beside the view.
    tag(
        "left",
        egui::pos2(left.min.x + 12.0, left.max.y - 12.0),
        egui::Align2::LEFT_BOTTOM,
        format!("{}: {}", c.hotspot + 1, name(chosen)),
    );
    tag(
        "right",
        egui::pos2(right.max.x - 12.0, right.max.y - 12.0),
        egui::Align2::RIGHT_BOTTOM,
        format!("{}: {}", c.hotspot + 1, name(c.right)),
    );
}

/// How much of the state shown is new work: the area it fills and the area it lays over today's
/// fabric, the volume it adds and takes away; its progress while measured.
fn quantities_rows(ui: &mut egui::Ui, h: &mut HotspotUi, hotspot: usize, state: usize) {
    let key = (hotspot, state);
    if let Some((k, f)) = h.quantities.progress()
        && k == key
    {
        ui.horizontal(|ui| {
            ui.label("Measuring the proposal…");
            if progress_with_cancel(ui, f, 160.0) {
                h.quantities.run.cancel();
            }
        });
        return;
    }
    if let Some(why) = h.quantities.failed.get(&key).cloned() {
        ui.horizontal(|ui| {
            ui.colored_label(RED, format!("Not measured: {why}"));
            if ui.button("Measure").clicked() {
                h.quantities.retry(key);
            }
        });
        return;
    }
    let Some(q) = h.quantities.known.get(&key) else {
        return;
    };
    let reach_cm = cupola_core::restoration::REACH_M * 100.0;
    egui::Grid::new(("quantities", hotspot, state))
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            ui.label("New, where today has no fabric").on_hover_text(format!(
                "The proposal's surface with nothing of today's within {reach_cm:.0} cm behind or before it: a gap it fills"
            ));
            ui.label(format!("{:.2} m²", q.new_m2));
            ui.end_row();
            ui.label("Over today's fabric").on_hover_text(
                "The proposal's surface laid over today's (a new facing, a replaced block), and how far from it",
            );
            if q.over_today_m2 > 0.005 {
                ui.label(format!(
                    "{:.2} m², {:.1} cm from it on average, up to {:.1} cm",
                    q.over_today_m2,
                    q.departure_mean_m * 100.0,
                    q.departure_max_m * 100.0
                ));
            } else {
                ui.label(format!("{:.2} m²", q.over_today_m2));
            }
            ui.end_row();
            ui.label("Fabric added").on_hover_text(
                "Volume inside the proposal's faces that is not fabric today (the masonry to build)",
            );
            ui.label(format!("{:.3} m³", q.added_m3));
            ui.end_row();
            ui.label("Fabric taken away").on_hover_text(
                "Volume of today's fabric the proposal removes (the hotspot's today nodes: cement, rubble, infill)",
            );
            ui.label(format!("{:.3} m³", q.removed_m3));
            ui.end_row();
        });
}

/// The deviation map of the state shown: the button (or the run's progress), the figures and
/// the legend in centimetres.
fn deviation_row(ui: &mut egui::Ui, h: &mut HotspotUi, hotspot: usize, state: usize) {
    let key = (hotspot, state);
    ui.horizontal(|ui| match h.deviations.progress() {
        Some((k, f)) if k == key => {
            if progress_with_cancel(ui, f, 160.0) {
                h.hide_map.write(HideDeviation);
            }
        }
        _ => {
            let shown = h.deviations.shown.as_ref().is_some_and(|(k, _)| *k == key);
            if shown {
                if ui.button("Hide the deviation map").clicked() {
                    h.hide_map.write(HideDeviation);
                }
            } else if ui
                .button("Deviation map")
                .on_hover_text("Colour this proposal by its distance to today's fabric")
                .clicked()
            {
                h.show_map.write(ShowDeviation { hotspot, state });
            }
        }
    });
    if let crate::tasks::RunStatus::Failed(e) = &h.deviations.run.status {
        ui.colored_label(RED, e);
    }
    let Some((k, map)) = &h.deviations.shown else {
        return;
    };
    if *k != key {
        return;
    }
    ui.label(format!("Departs from today {}.", map.figures.summary()));
    crate::ui::widgets::colour_ramp(ui, &map.scale, 260.0);
    ui.horizontal(|ui| {
        ui.small(format!("−{:.1} cm (behind)", map.scale.max * 100.0));
        ui.add_space(30.0);
        ui.small(format!(
            "green within {:.1} cm",
            map.scale.developable * 100.0
        ));
        ui.add_space(20.0);
        ui.small(format!("+{:.1} cm (in front)", map.scale.max * 100.0));
    });
}

/// The stop's caption at the foot of the screen, and how to move on.
fn draw_caption(
    mut contexts: EguiContexts,
    presentation: Res<Presentation>,
    scene: Option<Res<CurrentScene>>,
    mut view_rect: ResMut<ViewRect>,
    mut layout: ResMut<crate::ui::UiLayout>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    // No panels: the 3D view has the whole screen.
    if view_rect.0.is_some() {
        view_rect.0 = None;
    }
    let bare = crate::ui::UiLayout::no_panels(ctx.viewport_rect());
    if layout.view != bare.view || !layout.panels.is_empty() {
        *layout = bare;
    }
    let (Some(scene), Some(s)) = (scene, presentation.stop) else {
        return Ok(());
    };
    let Some(stop) = scene.0.tour.get(s) else {
        return Ok(());
    };
    egui::Area::new(egui::Id::new("tour_caption"))
        .anchor(egui::Align2::CENTER_BOTTOM, egui::vec2(0.0, -40.0))
        .show(&ctx, |ui| {
            egui::Frame::new()
                .fill(egui::Color32::from_black_alpha(170))
                .corner_radius(6.0)
                .inner_margin(egui::Margin::symmetric(24, 14))
                .show(ui, |ui| {
                    ui.set_max_width(ctx.content_rect().width() * 0.7);
                    ui.label(
                        egui::RichText::new(&stop.caption)
                            .size(24.0)
                            .color(egui::Color32::WHITE),
                    );
                    ui.label(
                        egui::RichText::new(format!(
                            "{} of {} · Page Down next · Page Up back · Esc leaves",
                            s + 1,
                            scene.0.tour.len()
                        ))
                        .size(13.0)
                        .color(egui::Color32::from_gray(190)),
                    );
                });
        });
    Ok(())
}
