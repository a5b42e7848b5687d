//! The guided presentation: the scene's tour played stop by stop, full screen with the UI
//! hidden — each stop glides to its viewpoint or hotspot view and shows the hotspot's state,
//! with its caption at the foot of the screen.
//!
//! [`StartTour`] begins at the first stop; [`TourStep`] moves on or back (Page Down / Page Up,
//! the arrows or the space bar, as a presentation clicker sends them); [`EndTour`] or Esc
//! leaves and gives the window, the panels and Page Down / Page Up back to the walkthrough.
//! Hotspot states the tour shows stay as it left them.

use super::{ChooseState, HotspotStates};
use crate::navigation::{GlideTo, NavigationKeys};
use crate::scene::CurrentScene;
use bevy::prelude::*;
use bevy::window::{MonitorSelection, PrimaryWindow, WindowMode};

/// Start the tour at its first stop.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct StartTour;

/// Move through the tour: +1 the next stop, −1 the previous.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct TourStep(pub i32);

/// Leave the presentation.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct EndTour;

/// The stop the presentation shows; `None` when not presenting.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Presentation {
    pub stop: Option<usize>,
    /// The window mode to give back.
    windowed: Option<WindowMode>,
}

impl Presentation {
    pub fn is_on(&self) -> bool {
        self.stop.is_some()
    }
}

/// Whether the walkthrough's panels and windows draw: not while presenting.
pub fn not_presenting(p: Option<Res<Presentation>>) -> bool {
    p.is_none_or(|p| !p.is_on())
}

pub(super) fn tour_keys(
    keys: Option<Res<ButtonInput<KeyCode>>>,
    presentation: Res<Presentation>,
    mut step: MessageWriter<TourStep>,
    mut end: MessageWriter<EndTour>,
) {
    let Some(keys) = keys else { return };
    if !presentation.is_on() {
        return;
    }
    let next = [KeyCode::PageDown, KeyCode::ArrowRight, KeyCode::Space];
    let back = [KeyCode::PageUp, KeyCode::ArrowLeft];
    if keys.any_just_pressed(next) {
        step.write(TourStep(1));
    }
    if keys.any_just_pressed(back) {
        step.write(TourStep(-1));
    }
    if keys.just_pressed(KeyCode::Escape) {
        end.write(EndTour);
    }
}

#[allow(clippy::too_many_arguments)]
pub(super) fn run_tour(
    mut start: MessageReader<StartTour>,
    mut steps: MessageReader<TourStep>,
    mut end: MessageReader<EndTour>,
    scene: Option<Res<CurrentScene>>,
    mut presentation: ResMut<Presentation>,
    mut navigation_keys: ResMut<NavigationKeys>,
    mut window: Option<Single<&mut Window, With<PrimaryWindow>>>,
    mut glide: MessageWriter<GlideTo>,
    mut choose: MessageWriter<ChooseState>,
    mut states: ResMut<HotspotStates>,
) {
    let Some(scene) = scene else { return };
    let tour = &scene.0.tour;
    let before = presentation.stop;
    if start.read().last().is_some() && !tour.is_empty() {
        presentation.stop = Some(0);
        if before.is_none()
            && let Some(w) = window.as_deref_mut()
        {
            presentation.windowed = Some(w.mode);
            w.mode = WindowMode::BorderlessFullscreen(MonitorSelection::Current);
        }
    }
    for TourStep(d) in steps.read() {
        if let Some(s) = presentation.stop {
            presentation.stop = Some((s as i32 + d).clamp(0, tour.len() as i32 - 1) as usize);
        }
    }
    if end.read().last().is_some() && presentation.stop.is_some() {
        presentation.stop = None;
        if let (Some(w), Some(mode)) = (window.as_deref_mut(), presentation.windowed.take()) {
            w.mode = mode;
        }
    }
    navigation_keys.0 = presentation.stop.is_none();
    let Some(s) = presentation.stop else { return };
    if Some(s) == before {
        return;
    }
    let stop = &tour[s];
    if let Some(v) = stop.viewpoint.as_deref().and_then(|v| scene.0.viewpoint(v)) {
        glide.write(GlideTo {
            eye: v.eye,
            target: v.target,
        });
        states.open = None;
    }
    if let Some((i, h)) = stop.hotspot.as_deref().and_then(|id| {
        scene
            .0
            .hotspots
            .iter()
            .enumerate()
            .find(|(_, h)| h.id == id)
    }) {
        glide.write(GlideTo {
            eye: h.view.eye,
            target: h.view.target,
        });
        let state = stop
            .state
            .as_deref()
            .and_then(|n| h.state_index(n))
            .unwrap_or(0);
        choose.write(ChooseState { hotspot: i, state });
        states.open = Some(i);
    }
}
