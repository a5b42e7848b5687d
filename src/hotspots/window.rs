//! The Hotspots window and the numbered markers: the list of the scene's hotspots, the card
//! of the open one (its title, description and states), the global toggles, and a numbered
//! marker at each anchor in the 3D view — a fixed size on screen, so readable at any
//! distance, dimmed when the fabric hides it. Clicking a marker or a list entry glides to the
//! hotspot's view and opens its card.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through the hotspot
//! plugin's messages and resources.

use super::deviation::{Deviations, HideDeviation, ShowDeviation};
use super::tour::{Presentation, StartTour};
use super::{AllStates, ChooseState, FlyToHotspot, HotspotDisplay, HotspotStates};
use crate::navigation::{NavCamera, PointerOverUi};
use crate::scene::{CollisionWorld, CurrentScene};
use crate::ui::{UiSystems, ViewRect};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};

/// Adds the Hotspots window and the markers to the UI.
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
        );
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
    show_map: MessageWriter<'w, ShowDeviation>,
    hide_map: MessageWriter<'w, HideDeviation>,
    start_tour: MessageWriter<'w, StartTour>,
}

/// Restoration red for the markers and the card's accent.
const RED: egui::Color32 = egui::Color32::from_rgb(200, 40, 30);

fn draw_hotspots_ui(
    mut contexts: EguiContexts,
    mut h: HotspotUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
    cameras: Query<(&Transform, Option<&Projection>), With<NavCamera>>,
    world: Option<Res<CollisionWorld>>,
    view_rect: Res<ViewRect>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    let hotspots = &scene.0.hotspots;
    if hotspots.is_empty() {
        return Ok(());
    }
    // Open from the start: hotspots are what a scene that has them is presented for.
    egui::Window::new("Hotspots")
        .default_pos(egui::pos2(285.0, 160.0))
        .default_open(true)
        .resizable(true)
        .show(&ctx, |ui| {
            ui.set_min_width(380.0);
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
                    deviation_row(ui, &mut h, i, current);
                }
            }
        });
    if h.display.markers
        && let Some((transform, projection)) = cameras.iter().next()
    {
        let viewport = ctx.content_rect();
        let size = Vec2::new(viewport.width(), viewport.height());
        let camera = crate::picking::camera_view(transform.to_matrix(), projection, size);
        let eye = transform.translation;
        let clip = view_rect.0.unwrap_or(viewport);
        for (i, spot) in hotspots.iter().enumerate() {
            let anchor = scene.0.georeference.to_local(spot.anchor);
            let Some(s) = camera.project(anchor) else {
                continue;
            };
            let at = egui::pos2(s.x, s.y);
            if !clip.contains(at) {
                continue;
            }
            // Hidden behind the fabric (a little short of the anchor, which sits on it).
            let hidden = world.as_deref().is_some_and(|w| {
                let to = anchor - eye;
                let d = to.length();
                d > 0.5
                    && w.bvh
                        .cast(
                            &cupola_core::geometry::bvh::Ray::new(eye, to / d),
                            0.0,
                            d - 0.3,
                        )
                        .is_some()
            });
            let clicked = egui::Area::new(egui::Id::new(("hotspot_marker", i)))
                .fixed_pos(at - egui::vec2(13.0, 13.0))
                // Under the windows: a marker never covers a panel.
                .order(egui::Order::Background)
                .show(&ctx, |ui| {
                    let (rect, response) =
                        ui.allocate_exact_size(egui::vec2(26.0, 26.0), egui::Sense::click());
                    let alpha = if hidden { 90 } else { 255 };
                    let fill = egui::Color32::from_rgba_unmultiplied(200, 40, 30, alpha);
                    ui.painter().circle(
                        rect.center(),
                        12.0,
                        fill,
                        egui::Stroke::new(2.0, egui::Color32::from_white_alpha(alpha)),
                    );
                    ui.painter().text(
                        rect.center(),
                        egui::Align2::CENTER_CENTER,
                        (i + 1).to_string(),
                        egui::FontId::proportional(15.0),
                        egui::Color32::from_white_alpha(alpha),
                    );
                    response.on_hover_text(&spot.title).clicked()
                })
                .inner;
            if clicked {
                h.fly.write(FlyToHotspot(i));
            }
        }
    }
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}

/// The deviation map of the state shown: the button (or the run's progress), the figures and
/// the legend in centimetres.
fn deviation_row(ui: &mut egui::Ui, h: &mut HotspotUi, hotspot: usize, state: usize) {
    let key = (hotspot, state);
    ui.horizontal(|ui| match h.deviations.progress() {
        Some((k, f)) if k == key => {
            ui.add(
                egui::ProgressBar::new(f)
                    .desired_width(160.0)
                    .show_percentage(),
            );
            if ui.button("Cancel").clicked() {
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
    if let crate::tasks::RunStatus::Failed(e) = &h.deviations.status {
        ui.colored_label(RED, e);
    }
    let Some((k, map)) = &h.deviations.shown else {
        return;
    };
    if *k != key {
        return;
    }
    ui.label(format!("Departs from today {}.", map.figures.summary()));
    crate::dome::window::colour_ramp(ui, &map.scale, 260.0);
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
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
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
