//! The hotspot markers as bevy_picking targets.
//!
//! Each hotspot has a [`HotspotMarker`] entity at its anchor. [`marker_backend`] reports, for
//! each pointer, the markers whose disc ([`MARKER_RADIUS_PX`] round the anchor's pixel)
//! holds it — above the model, so a click on a marker never measures the wall behind it,
//! and under the UI, so a window over a marker takes the click. A `Pointer<Click>` on a
//! marker glides to the hotspot's view and opens its card ([`FlyToHotspot`]). The numbered
//! discs themselves are drawn by the Hotspots window ([`super::window`]), at a fixed size on
//! screen.
//!
//! Limits: the markers pick while they are drawn ([`markers_shown`]): not while hidden, in a
//! presentation or in a side-by-side comparison (whose halves do not frame the anchors as the
//! window does).

use super::FlyToHotspot;
use super::compare::{Compare, CompareLayout};
use super::tour::Presentation;
use crate::picking::{DragDistance, Picking, camera_view, pointers_on_windows, view_area};
use crate::scene::CurrentScene;
use bevy::picking::backend::{HitData, PointerHits};
use bevy::picking::events::{Click, Pointer};
use bevy::picking::pointer::{PointerButton, PointerId, PointerLocation};
use bevy::prelude::*;

/// The radius of a marker's disc on screen, logical pixels.
pub const MARKER_RADIUS_PX: f32 = 13.0;

/// The marker of the scene's hotspot `hotspot` (its index), at its anchor.
#[derive(Component, Clone, Copy, Debug, PartialEq, Eq)]
pub struct HotspotMarker {
    pub hotspot: usize,
}

/// Whether the markers are drawn and picked.
pub fn markers_shown(
    display: &super::HotspotDisplay,
    presentation: &Presentation,
    compare: &Compare,
) -> bool {
    display.markers
        && !presentation.is_on()
        && compare
            .on
            .is_none_or(|c| c.layout != CompareLayout::SideBySide)
}

/// One marker per hotspot, placed again when a scene opens.
pub(super) fn place_markers(
    mut commands: Commands,
    scene: Option<Res<CurrentScene>>,
    markers: Query<Entity, With<HotspotMarker>>,
) {
    let Some(scene) = scene else { return };
    if !scene.is_changed() {
        return;
    }
    for m in &markers {
        commands.entity(m).despawn();
    }
    for (i, h) in scene.0.hotspots.iter().enumerate() {
        commands.spawn((
            HotspotMarker { hotspot: i },
            Transform::from_translation(scene.0.georeference.to_local(h.anchor)),
        ));
    }
}

type MarkerCamera = (
    Option<&'static Camera>,
    &'static Transform,
    Option<&'static Projection>,
);

/// Reports the markers under each pointer, nearest first.
#[allow(clippy::too_many_arguments)]
pub fn marker_backend(
    pointers: Query<(&PointerId, &PointerLocation)>,
    cameras: Query<(Entity, MarkerCamera), Picking>,
    windows: Query<&Window>,
    markers: Query<(Entity, &Transform), With<HotspotMarker>>,
    display: Res<super::HotspotDisplay>,
    presentation: Res<Presentation>,
    compare: Res<Compare>,
    mut hits: MessageWriter<PointerHits>,
) {
    if markers.is_empty() || !markers_shown(&display, &presentation, &compare) {
        return;
    }
    for (pointer, position, window) in pointers_on_windows(&pointers, &windows) {
        for (camera_entity, (camera, eye, projection)) in &cameras {
            if camera.is_some_and(|c| !c.is_active) {
                continue;
            }
            let Some((pixel, size)) = view_area(camera, window).pixel(position) else {
                continue;
            };
            let view = camera_view(eye.to_matrix(), projection, size);
            let mut under: Vec<(Entity, HitData)> = markers
                .iter()
                .filter_map(|(m, at)| {
                    let s = view.project(at.translation)?;
                    (s.distance(pixel) <= MARKER_RADIUS_PX).then(|| {
                        let depth = at.translation.distance(eye.translation);
                        (m, HitData::new(camera_entity, depth, None, None))
                    })
                })
                .collect();
            if under.is_empty() {
                continue;
            }
            under.sort_by(|a, b| a.1.depth.total_cmp(&b.1.depth));
            // Above the model the same camera reports (its order), under the UI's.
            let order = camera.map_or(0, |c| c.order) as f32 + 0.5;
            hits.write(PointerHits::new(pointer, under, order));
        }
    }
}

/// A click on a marker flies to its hotspot.
pub(super) fn click_marker(
    click: On<Pointer<Click>>,
    markers: Query<&HotspotMarker>,
    drags: Option<Res<DragDistance>>,
    mut fly: MessageWriter<FlyToHotspot>,
) {
    if click.entity != click.original_event_target() || click.button != PointerButton::Primary {
        return;
    }
    let Ok(marker) = markers.get(click.entity) else {
        return;
    };
    if drags.is_none_or(|d| d.is_click(click.pointer_id)) {
        fly.write(FlyToHotspot(marker.hotspot));
    }
}
