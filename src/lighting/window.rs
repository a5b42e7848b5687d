//! The Lighting tab of the workspace ([`crate::ui::workspace`]): the scene's presets (one click swaps every lightmap), baked or real
//! time, the exposure (auto or the preset's, a lock, compensation), and Bake with its progress, Cancel and the rays per second of
//! the last bake.
//!
//! Part of the UI, so left out of headless tests; everything it does goes through the lighting
//! plugin's messages and resources.

use super::exposure::{CameraExposure, ExposureMode, LockExposure, SetExposure};
use super::{
    BakedLighting, Bakes, CancelBake, ChooseLighting, CompensateExposure, MAX_COMPENSATION, RunBake,
};
use crate::navigation::PointerOverUi;
use crate::scene::CurrentScene;
use crate::tasks::RunStatus;
use crate::ui::UiSystems;
use crate::ui::widgets::progress_with_cancel;
use crate::ui::workspace::{Tab, TabAreas, show_tab};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiPrimaryContextPass, egui};
use cupola_core::lighting::BakeOptions;
use cupola_core::lighting::Proposal;

/// Adds the Lighting tab to the UI.
pub struct LightingWindowPlugin;

impl Plugin for LightingWindowPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(
            EguiPrimaryContextPass,
            draw_lighting_window.in_set(UiSystems::Windows),
        );
    }
}

#[derive(bevy::ecs::system::SystemParam)]
pub struct LightingUi<'w> {
    lighting: Res<'w, BakedLighting>,
    bakes: Res<'w, Bakes>,
    choose: MessageWriter<'w, ChooseLighting>,
    run: MessageWriter<'w, RunBake>,
    cancel: MessageWriter<'w, CancelBake>,
    compensate: MessageWriter<'w, CompensateExposure>,
    exposure: Res<'w, CameraExposure>,
    set_exposure: MessageWriter<'w, SetExposure>,
    lock: MessageWriter<'w, LockExposure>,
}

/// Auto (metered, adapting) or the preset's exposure, the lock, what the meter reads, and the
/// compensation slider.
fn exposure_controls(ui: &mut egui::Ui, l: &mut LightingUi) {
    let x = &*l.exposure;
    ui.horizontal(|ui| {
        ui.label("Exposure");
        if ui
            .selectable_label(x.mode == ExposureMode::Auto, "auto")
            .on_hover_text("Metered from the view and adapting as an eye does, walking from the sun into a hall")
            .clicked()
        {
            l.set_exposure.write(SetExposure(ExposureMode::Auto));
        }
        if ui
            .selectable_label(x.mode == ExposureMode::Preset, "preset's")
            .on_hover_text("The lighting preset's own exposure, the same wherever you stand")
            .clicked()
        {
            l.set_exposure.write(SetExposure(ExposureMode::Preset));
        }
        let mut locked = x.locked;
        if ui
            .checkbox(&mut locked, "lock")
            .on_hover_text("Hold the exposure shown now")
            .changed()
        {
            l.lock.write(LockExposure(locked));
        }
    });
    let shown = x.shown.map(|ev| ev - l.lighting.exposure_compensation);
    let reading = match (shown, x.metered, x.mode) {
        (Some(ev), Some(m), ExposureMode::Auto) => format!("EV {ev:.1} (the meter reads {m:.1})"),
        (Some(ev), _, _) => format!("EV {ev:.1}"),
        (None, ..) => "EV: not yet metered".to_owned(),
    };
    ui.small(reading);
    let mut ev = l.lighting.exposure_compensation;
    let slider = egui::Slider::new(&mut ev, -MAX_COMPENSATION..=MAX_COMPENSATION)
        .step_by(0.5)
        .suffix(" EV")
        .text("compensation");
    if ui
        .add(slider)
        .on_hover_text("Brighter (+) or darker (−) than the exposure chosen")
        .changed()
    {
        l.compensate.write(CompensateExposure(ev));
    }
}

fn draw_lighting_window(
    tab_areas: Res<TabAreas>,
    mut contexts: EguiContexts,
    mut l: LightingUi,
    mut over: ResMut<PointerOverUi>,
    scene: Option<Res<CurrentScene>>,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let Some(scene) = scene else { return Ok(()) };
    let Some(lighting) = &scene.0.lighting else {
        return Ok(());
    };
    show_tab(&ctx, &tab_areas, Tab::Lighting, |ui| {
        let (shown, baked) = l.lighting.choice.unwrap_or((0, true));
        ui.horizontal_wrapped(|ui| {
            for (i, p) in lighting.presets.iter().enumerate() {
                if ui.selectable_label(shown == i, &p.name).clicked() {
                    l.choose.write(ChooseLighting { preset: i, baked });
                }
            }
        });
        ui.horizontal(|ui| {
            if ui.selectable_label(baked, "baked").clicked() {
                l.choose.write(ChooseLighting {
                    preset: shown,
                    baked: true,
                });
            }
            if ui
                .selectable_label(!baked, "real time")
                .on_hover_text("The same sun and sky, lit by Bevy's lights, to compare")
                .clicked()
            {
                l.choose.write(ChooseLighting {
                    preset: shown,
                    baked: false,
                });
            }
        });
        if let Some(p) = lighting.presets.get(shown)
            && let Ok(Some(sun)) = p.sun_position(lighting.site)
        {
            ui.small(format!(
                "Sun at azimuth {:.1}°, elevation {:.1}° · the preset's exposure EV {:.1}",
                sun.azimuth_deg, sun.elevation_deg, p.exposure_ev100
            ));
        }
        if let Some((h, a)) = l.lighting.proposal.and_then(|p| p.in_scene(&scene.0)) {
            ui.small(format!(
                "The light of the proposal built: {} ({})",
                a.name, h.title
            ));
        }
        exposure_controls(ui, &mut l);
        if let Some(m) = &l.lighting.message {
            ui.colored_label(egui::Color32::from_rgb(220, 160, 60), m);
        }
        ui.separator();
        match (l.bakes.run.progress(), &l.bakes.run.status) {
            (Some(fraction), _) => {
                ui.horizontal(|ui| {
                    if progress_with_cancel(ui, fraction, 220.0) {
                        l.cancel.write(CancelBake);
                    }
                });
            }
            (None, status) => {
                // What the hotspots show is what is baked: today's fabric or the one
                // proposal built.
                let proposal = l.lighting.proposal_built();
                let light_of = |p: Option<Proposal>| {
                    p.and_then(|p| p.in_scene(&scene.0)).map_or_else(
                        || "today's light".to_owned(),
                        |(h, a)| format!("the light of {} ({})", a.name, h.title),
                    )
                };
                let what = light_of(proposal);
                ui.horizontal(|ui| {
                    if ui
                        .button("Bake (draft)")
                        .on_hover_text(format!(
                            "This preset, {what}, quickly: enough to judge the light"
                        ))
                        .clicked()
                    {
                        l.run.write(RunBake {
                            preset: shown,
                            options: BakeOptions::draft(),
                            proposal,
                        });
                    }
                    if ui
                        .button("Bake (final)")
                        .on_hover_text(format!("This preset, {what}, as it ships"))
                        .clicked()
                    {
                        l.run.write(RunBake {
                            preset: shown,
                            options: BakeOptions::final_quality(),
                            proposal,
                        });
                    }
                });
                if proposal.is_some() {
                    ui.small(format!("Bake bakes {what}."));
                }
                match status {
                    RunStatus::Done => {
                        ui.label(format!(
                            "Baked {}: {}",
                            light_of(l.bakes.proposal),
                            l.bakes.summary.as_deref().unwrap_or("")
                        ));
                    }
                    RunStatus::Cancelled => {
                        ui.label("The bake was cancelled.");
                    }
                    RunStatus::Failed(e) => {
                        ui.colored_label(egui::Color32::from_rgb(200, 40, 30), e);
                    }
                    _ => {}
                }
            }
        }
    });
    over.pointer |= ctx.is_pointer_over_egui();
    Ok(())
}
