//! Compare: two states of one hotspot side by side, from one camera.
//!
//! [`StartCompare`] splits the 3D view in two. The left shows the state chosen at the
//! hotspot (the card's choice, which the user can keep changing); the right shows the state
//! the comparison names. Both views follow the navigated camera, so walking, orbiting and
//! gliding keep working and both halves always look from the same eye.
//!
//! - [`CompareLayout::Swipe`]: one picture cut at a divider the user drags ([`Comparison::divide`]).
//!   Each camera draws its part of the same full-window frame (`Camera::sub_camera_view`), so
//!   the picture is continuous across the line and the markers stay on their anchors.
//! - [`CompareLayout::SideBySide`]: two whole views, each in half of the 3D view.
//!
//! How: the nodes the hotspot names are drawn on render layer [`LEFT`] only, showing the
//! left state as the hotspot plugin sets it. Their right-state look is a copy of each
//! surface that the right state shows ([`CompareCopy`], its mesh and, per the state's
//! presentation, its own material or the highlight), on layer [`RIGHT`]. Everything else
//! stays on layer 0, which both cameras see; the lights light every layer. [`EndCompare`],
//! a new scene or a tour puts every layer back.
//!
//! Limits: picking and measuring follow the left state's surfaces (the collision world is
//! the one the walkthrough has), on both sides of the divider.

use super::{HighlightMaterials, HotspotStates};
use crate::look::Look;
use crate::navigation::NavCamera;
use crate::scene::CurrentScene;
use crate::ui::ViewRect;
use bevy::camera::visibility::RenderLayers;
use bevy::camera::{SubCameraView, Viewport};
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use cupola_core::restoration::Presentation;

/// The render layer of the left state's nodes.
pub const LEFT: usize = 1;
/// The render layer of the right state's copies.
pub const RIGHT: usize = 2;

/// How the two states share the view.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CompareLayout {
    /// One picture, cut at a divider that can be dragged.
    #[default]
    Swipe,
    /// Two whole views, each in half of the view.
    SideBySide,
}

/// A comparison under way.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Comparison {
    /// The hotspot's index in the scene.
    pub hotspot: usize,
    /// The state on the right (0 today); the left is the hotspot's chosen state.
    pub right: usize,
    pub layout: CompareLayout,
    /// Where the divider stands across the view, 0 (left edge) to 1 (right edge).
    pub divide: f32,
}

/// The comparison shown, if any.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Compare {
    pub on: Option<Comparison>,
}

impl Compare {
    /// The left and right viewports in logical pixels, in the 3D view's `area`.
    pub fn viewports(&self, area: Rect) -> Option<(Rect, Rect)> {
        let c = self.on?;
        if area.width() < 2.0 || area.height() < 1.0 {
            return None;
        }
        let fraction = match c.layout {
            CompareLayout::Swipe => c.divide.clamp(0.0, 1.0),
            CompareLayout::SideBySide => 0.5,
        };
        // Each side keeps a pixel at least: a camera cannot draw an empty viewport.
        let x = (area.min.x + fraction * area.width()).clamp(area.min.x + 1.0, area.max.x - 1.0);
        Some((
            Rect::new(area.min.x, area.min.y, x, area.max.y),
            Rect::new(x, area.min.y, area.max.x, area.max.y),
        ))
    }
}

/// Compare the hotspot's chosen state (left) with `right`.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct StartCompare {
    pub hotspot: usize,
    pub right: usize,
    pub layout: CompareLayout,
}

/// Back to one view.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct EndCompare;

/// The camera of the left view; it follows the [`NavCamera`], which draws the right.
#[derive(Component, Clone, Copy, Debug)]
pub struct CompareCamera;

/// A copy of a surface as the right state shows it, drawn on layer [`RIGHT`] only.
#[derive(Component, Clone, Copy, Debug)]
pub struct CompareCopy {
    /// The surface it copies.
    pub of: Entity,
}

/// A surface moved to layer [`LEFT`] for the comparison (its layers go when it ends).
#[derive(Component, Clone, Copy, Debug)]
pub struct OnLeftLayer;

pub(super) fn start_end_compare(
    mut start: MessageReader<StartCompare>,
    mut end: MessageReader<EndCompare>,
    scene: Option<Res<CurrentScene>>,
    presentation: Res<super::tour::Presentation>,
    mut states: ResMut<HotspotStates>,
    mut compare: ResMut<Compare>,
) {
    let Some(scene) = scene else { return };
    for s in start.read() {
        let Some(h) = scene.0.hotspots.get(s.hotspot) else {
            continue;
        };
        if s.right > h.alternatives.len() {
            continue;
        }
        let divide = compare.on.map_or(0.5, |c| c.divide);
        compare.on = Some(Comparison {
            hotspot: s.hotspot,
            right: s.right,
            layout: s.layout,
            divide,
        });
        states.open = Some(s.hotspot);
    }
    let ended = end.read().count() > 0;
    // Flying to another hotspot leaves the comparison, as a new scene does.
    let stale = compare.on.is_some_and(|c| {
        scene.is_changed() || c.hotspot >= scene.0.hotspots.len() || states.open != Some(c.hotspot)
    });
    if compare.on.is_some() && (ended || stale || presentation.is_on()) {
        compare.on = None;
    }
}

/// Splits the hotspot's nodes between the layers whenever the comparison, the left state or
/// the nodes change; puts them back when it ends.
#[allow(clippy::too_many_arguments)]
pub(super) fn split_surfaces(
    mut commands: Commands,
    compare: Res<Compare>,
    states: Res<HotspotStates>,
    scene: Option<Res<CurrentScene>>,
    status: Option<Res<crate::scene::SceneStatus>>,
    nodes: Query<(Entity, &Name)>,
    added: Query<(), Added<Name>>,
    children: Query<&Children>,
    surfaces: Query<CopiedSurface>,
    on_left: Query<Entity, With<OnLeftLayer>>,
    copies: Query<Entity, With<CompareCopy>>,
    lights: Query<Entity, (Light, Without<RenderLayers>)>,
    materials: Option<ResMut<Assets<StandardMaterial>>>,
    mut highlights: ResMut<HighlightMaterials>,
    mut applied: Local<Option<(usize, usize)>>,
) {
    // Not on every move of the divider or of the panels: on what changes the surfaces.
    let want = compare.on.map(|c| (c.hotspot, c.right));
    let loaded = status.is_some_and(|s| s.is_changed());
    let moved = states.is_changed() || !added.is_empty() || loaded;
    if want == *applied && !(want.is_some() && moved) {
        return;
    }
    *applied = want;
    for e in &on_left {
        commands.entity(e).remove::<(RenderLayers, OnLeftLayer)>();
    }
    for e in &copies {
        commands.entity(e).despawn();
    }
    let (Some((hotspot, right)), Some(scene)) = (want, scene) else {
        return;
    };
    let Some(h) = scene.0.hotspots.get(hotspot) else {
        return;
    };
    for l in &lights {
        commands
            .entity(l)
            .insert(RenderLayers::from_layers(&[0, LEFT, RIGHT]));
    }
    let names = h.nodes();
    let shown = h.visibility(right);
    let mut materials = materials;
    for (node, name) in &nodes {
        if !names.contains(name.as_str()) {
            continue;
        }
        let right_look = shown.get(name.as_str()).copied().flatten();
        for s in std::iter::once(node).chain(children.iter_descendants(node)) {
            let Ok((mesh, material, at, look, lightmap)) = surfaces.get(s) else {
                continue;
            };
            commands
                .entity(s)
                .insert((RenderLayers::layer(LEFT), OnLeftLayer));
            let Some(presentation) = right_look else {
                continue;
            };
            let material = match (presentation, materials.as_deref_mut()) {
                (Presentation::Highlighted { colour, opacity }, Some(m)) => {
                    highlights.get(colour, opacity, m)
                }
                _ => look.map_or(material.0.clone(), |l| l.original_material().clone()),
            };
            let mut copy = commands.spawn((
                Mesh3d(crate::look::original_mesh(mesh, look).clone()),
                MeshMaterial3d(material),
                at.compute_transform(),
                RenderLayers::layer(RIGHT),
                CompareCopy { of: s },
            ));
            // Its baked light too, from its first frame (the only time Bevy takes it in).
            if let Some(lightmap) = lightmap {
                copy.insert(lightmap.clone());
            }
        }
    }
}

/// What a copy takes of the surface it copies.
type CopiedSurface = (
    &'static Mesh3d,
    &'static MeshMaterial3d<StandardMaterial>,
    &'static GlobalTransform,
    Option<&'static Look>,
    Option<&'static bevy::pbr::Lightmap>,
);

/// The lights, which light both sides.
type Light = Or<(With<DirectionalLight>, With<PointLight>, With<SpotLight>)>;

/// What the left camera follows of the navigated one, and what it sets there.
type NavView = (
    Entity,
    &'static Transform,
    Option<&'static Projection>,
    Option<&'static mut Camera>,
    Option<&'static RenderLayers>,
);

/// Where a camera draws: `rect` (logical pixels) of a window of `full` physical pixels at
/// `scale`, and in a swipe the part it shows of one frame spanning the 3D view `frame`.
fn place(camera: &mut Camera, rect: Rect, scale: f32, full: UVec2, frame: Option<Rect>) {
    let position = (rect.min * scale).round().as_uvec2().min(full - 1);
    let size = ((rect.max * scale).round().as_uvec2().min(full) - position).max(UVec2::ONE);
    let viewport = Viewport {
        physical_position: position,
        physical_size: size,
        ..default()
    };
    let sub = frame.map(|f| {
        let min = (f.min * scale).round();
        SubCameraView {
            full_size: ((f.max * scale).round() - min).max(Vec2::ONE).as_uvec2(),
            offset: position.as_vec2() - min,
            size,
        }
    });
    let same = camera.viewport.as_ref().is_some_and(|v| {
        v.physical_position == viewport.physical_position
            && v.physical_size == viewport.physical_size
    });
    if !same {
        camera.viewport = Some(viewport);
    }
    if camera.sub_camera_view != sub {
        camera.sub_camera_view = sub;
    }
}

/// Keeps the navigated camera on the 3D view between the panels ([`ViewRect`]; the whole
/// window without a UI), and in a comparison the left camera on its eye and lens and both on
/// their halves and layers. Runs before transforms propagate, after navigation moved the eye.
pub(super) fn follow_camera(
    mut commands: Commands,
    compare: Res<Compare>,
    view: Option<Res<ViewRect>>,
    window: Option<Single<&Window, With<PrimaryWindow>>>,
    mut nav: Query<NavView, (With<NavCamera>, Without<CompareCamera>)>,
    mut left: Query<(Entity, &mut Transform, &mut Projection, &mut Camera), With<CompareCamera>>,
) {
    let Ok((nav_entity, eye, projection, mut nav_camera, nav_layers)) = nav.single_mut() else {
        return;
    };
    // The 3D view in the window: logical rectangle, scale, physical size.
    let area = window.as_deref().and_then(|w| {
        let whole = Rect::new(0.0, 0.0, w.width(), w.height());
        let shown = view
            .as_ref()
            .and_then(|v| v.area())
            .map(|r| r.intersect(whole));
        let full = w.physical_size();
        (full.x > 1 && full.y > 1).then_some((shown, whole, w.scale_factor(), full))
    });
    if compare.on.is_none() {
        for (e, ..) in &left {
            commands.entity(e).despawn();
        }
        if nav_layers.is_some() {
            commands.entity(nav_entity).remove::<RenderLayers>();
        }
        let Some(camera) = nav_camera.as_deref_mut() else {
            return;
        };
        match area {
            Some((Some(shown), whole, scale, full)) if shown != whole && !shown.is_empty() => {
                place(camera, shown, scale, full, None);
            }
            _ if camera.viewport.is_some() || camera.sub_camera_view.is_some() => {
                camera.viewport = None;
                camera.sub_camera_view = None;
            }
            _ => {}
        }
        return;
    }
    let right_layers = RenderLayers::from_layers(&[0, RIGHT]);
    if nav_layers != Some(&right_layers) {
        commands.entity(nav_entity).insert(right_layers);
    }
    let projection = projection.cloned().unwrap_or_default();
    let views = area.and_then(|(shown, whole, scale, full)| {
        let shown = shown.unwrap_or(whole);
        compare.viewports(shown).map(|v| (v, scale, full, shown))
    });
    let swipe = compare.on.is_some_and(|c| c.layout == CompareLayout::Swipe);
    match left.single_mut() {
        Ok((_, mut t, mut p, mut camera)) => {
            if *t != *eye {
                *t = *eye;
            }
            *p = projection;
            if let Some(((l, _), scale, full, shown)) = views {
                place(&mut camera, l, scale, full, swipe.then_some(shown));
            }
        }
        Err(_) => {
            commands.spawn((
                Camera3d::default(),
                Camera {
                    // Before the navigated camera: each draws only its viewport.
                    order: -1,
                    ..default()
                },
                projection,
                *eye,
                RenderLayers::from_layers(&[0, LEFT]),
                CompareCamera,
                crate::picking::PickFrom,
            ));
        }
    }
    if let (Some(camera), Some(((_, r), scale, full, shown))) = (nav_camera.as_deref_mut(), views) {
        place(camera, r, scale, full, swipe.then_some(shown));
    }
}
