//! The hotspot plugin: today's fabric and each proposed restoration, shown in turn from the
//! same camera.
//!
//! The scene's hotspots ([`cupola_core::restoration::hotspots`]) name glTF nodes. The plugin
//! keeps the state chosen at each ([`HotspotStates`], 0 = today) and, whenever it changes or
//! a model's nodes appear, sets the visibility of exactly the nodes the hotspots name — in
//! the same frame — and asks the look plugin to draw highlighted alternatives in their colour
//! (the [`LookLayer::HotspotHighlight`] layer; see-through when their opacity is below 1).
//! [`ChooseState`] picks a state, [`AllStates`] sets every hotspot to today or to its first
//! alternative, [`FlyToHotspot`] glides the camera to a hotspot's view. The choices are kept
//! in the session file ([`crate::session::SessionHotspotStates`]) and restored when
//! the scene opens. [`deviation::ShowDeviation`] colours an alternative by how far it departs
//! from today's fabric ([`deviation`]); [`quantities`] measures how much of it is new work,
//! in square and cubic metres, as soon as its card shows it. [`compare`] splits the view between two states of a
//! hotspot, from one camera. Each hotspot's marker is a bevy_picking target ([`markers`]): a
//! click on it flies there. The Hotspots window and the drawing of the markers are in
//! [`window`]; the guided presentation of the scene's tour in [`tour`].
//!
//! Limits: a state shows or hides whole nodes; a node two hotspots name follows the later one.

pub mod compare;
pub mod deviation;
pub mod markers;
pub mod quantities;
pub mod tour;
pub mod window;

use crate::look::{LookLayer, LookRequest};
use crate::scene::CurrentScene;
use crate::session::SessionHotspotStates;
use bevy::prelude::*;
use cupola_core::restoration::{Presentation, visibility_for};
use std::collections::BTreeMap;

pub struct HotspotPlugin;

impl Plugin for HotspotPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<crate::look::LookPlugin>() {
            app.add_plugins(crate::look::LookPlugin);
        }
        crate::tasks::list_on_job_board::<deviation::Deviations>(app);
        crate::tasks::list_on_job_board::<quantities::ProposalQuantities>(app);
        app.add_message::<ChooseState>()
            .add_message::<crate::navigation::GlideTo>()
            .init_resource::<crate::navigation::NavigationKeys>()
            .add_message::<tour::StartTour>()
            .add_message::<tour::TourStep>()
            .add_message::<tour::EndTour>()
            .init_resource::<tour::Presentation>()
            .add_message::<deviation::ShowDeviation>()
            .add_message::<deviation::HideDeviation>()
            .init_resource::<deviation::Deviations>()
            .init_resource::<quantities::ProposalQuantities>()
            .add_message::<AllStates>()
            .add_message::<FlyToHotspot>()
            .init_resource::<HotspotStates>()
            .init_resource::<SessionHotspotStates>()
            .init_resource::<HotspotDisplay>()
            .init_resource::<HighlightMaterials>()
            .add_message::<compare::StartCompare>()
            .add_message::<compare::EndCompare>()
            .init_resource::<compare::Compare>()
            .add_systems(
                Update,
                (
                    tour::tour_keys,
                    tour::run_tour,
                    take_session_states,
                    choose_states,
                    apply_states,
                    fly_to_hotspot,
                    compare::start_end_compare,
                    compare::split_surfaces,
                )
                    .chain()
                    .after(crate::scene::SceneSystems),
            )
            .add_systems(
                PostUpdate,
                compare::follow_camera.before(bevy::transform::TransformSystems::Propagate),
            )
            .add_systems(Update, markers::place_markers)
            // Only where bevy_picking runs.
            .add_systems(
                PreUpdate,
                markers::marker_backend
                    .in_set(bevy::picking::PickingSystems::Backend)
                    .run_if(resource_exists::<Messages<bevy::picking::backend::PointerHits>>),
            )
            .add_observer(markers::click_marker)
            .add_systems(
                Update,
                (
                    hide_deviation_on_change,
                    deviation::start_deviation,
                    deviation::finish_deviation,
                    quantities::start_quantities,
                    quantities::finish_quantities,
                )
                    .chain()
                    .after(apply_states)
                    .run_if(resource_exists::<Assets<Mesh>>)
                    .run_if(resource_exists::<Assets<StandardMaterial>>),
            );
    }
}

/// The state shown at each of the scene's hotspots, in the scene's order (0 = today).
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct HotspotStates {
    pub choices: Vec<usize>,
    /// The hotspot whose card is open.
    pub open: Option<usize>,
}

/// Show state `state` (0 today) at hotspot `hotspot` (its index in the scene).
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct ChooseState {
    pub hotspot: usize,
    pub state: usize,
}

/// Every hotspot as it is today, or with its first proposal.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub enum AllStates {
    Today,
    Restored,
}

/// Glide to a hotspot's view and open its card.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct FlyToHotspot(pub usize);

/// Whether the numbered markers are drawn.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct HotspotDisplay {
    pub markers: bool,
}

impl Default for HotspotDisplay {
    fn default() -> Self {
        HotspotDisplay { markers: true }
    }
}

/// When a scene opens, its choices come from the session (by hotspot id and state name).
fn take_session_states(
    scene: Option<Res<CurrentScene>>,
    session: Res<SessionHotspotStates>,
    mut states: ResMut<HotspotStates>,
) {
    let Some(scene) = scene else { return };
    let n = scene.0.hotspots.len();
    if !(scene.is_changed() || session.is_changed()) && states.choices.len() == n {
        return;
    }
    let choices: Vec<usize> = scene
        .0
        .hotspots
        .iter()
        .map(|h| {
            session
                .0
                .get(&h.id)
                .and_then(|s| h.state_index(s))
                .unwrap_or(0)
        })
        .collect();
    if states.choices != choices {
        states.choices = choices;
    }
    if scene.is_changed() {
        states.open = None;
    }
}

fn choose_states(
    mut choose: MessageReader<ChooseState>,
    mut all: MessageReader<AllStates>,
    scene: Option<Res<CurrentScene>>,
    mut states: ResMut<HotspotStates>,
    mut session: ResMut<SessionHotspotStates>,
) {
    let Some(scene) = scene else { return };
    let hotspots = &scene.0.hotspots;
    let mut changed = false;
    for c in choose.read() {
        if let Some(h) = hotspots.get(c.hotspot)
            && c.state <= h.alternatives.len()
            && states.choices.get(c.hotspot) != Some(&c.state)
        {
            states.choices[c.hotspot] = c.state;
            changed = true;
        }
    }
    for a in all.read() {
        let want = match a {
            AllStates::Today => 0,
            AllStates::Restored => 1,
        };
        for c in &mut states.choices {
            if *c != want {
                *c = want;
                changed = true;
            }
        }
    }
    if changed {
        let kept: BTreeMap<String, String> = hotspots
            .iter()
            .zip(&states.choices)
            .map(|(h, &c)| (h.id.clone(), h.state_names()[c].to_owned()))
            .collect();
        if session.0 != kept {
            session.0 = kept;
        }
    }
}

/// A highlight's colour and opacity, as bits.
type HighlightKey = ([u32; 3], u32);

/// The highlight materials, by colour and opacity, made once.
#[derive(Resource, Default)]
pub struct HighlightMaterials(Vec<(HighlightKey, Handle<StandardMaterial>)>);

impl HighlightMaterials {
    fn get(
        &mut self,
        colour: [f32; 3],
        opacity: f32,
        materials: &mut Assets<StandardMaterial>,
    ) -> Handle<StandardMaterial> {
        let key = (colour.map(f32::to_bits), opacity.to_bits());
        if let Some((_, h)) = self.0.iter().find(|(k, _)| *k == key) {
            return h.clone();
        }
        let h = materials.add(StandardMaterial {
            base_color: Color::linear_rgba(colour[0], colour[1], colour[2], opacity),
            perceptual_roughness: 0.8,
            alpha_mode: if opacity < 1.0 {
                AlphaMode::Blend
            } else {
                AlphaMode::Opaque
            },
            double_sided: opacity < 1.0,
            cull_mode: if opacity < 1.0 {
                None
            } else {
                Some(bevy::render::render_resource::Face::Back)
            },
            ..default()
        });
        self.0.push((key, h.clone()));
        h
    }
}

/// Shows each hotspot's chosen state: the visibility of the nodes the hotspots name, and
/// the highlight of their surfaces. Runs when a choice changes, when nodes appear and when
/// the scene's loading moves on.
#[allow(clippy::too_many_arguments)]
fn apply_states(
    scene: Option<Res<CurrentScene>>,
    states: Res<HotspotStates>,
    status: Option<Res<crate::scene::SceneStatus>>,
    mut nodes: Query<(Entity, &Name, &mut Visibility)>,
    added: Query<(), Added<Name>>,
    children: Query<&Children>,
    surfaces: Query<(), With<Mesh3d>>,
    materials: Option<ResMut<Assets<StandardMaterial>>>,
    mut highlights: ResMut<HighlightMaterials>,
    mut looks: MessageWriter<LookRequest>,
) {
    let Some(scene) = scene else { return };
    // Also once the models are in place: the scene hides its proposals when each model's
    // instance is ready, which may come after its nodes appeared.
    let loaded = status.is_some_and(|s| s.is_changed());
    let nothing_new = !states.is_changed() && added.is_empty() && !loaded;
    if scene.0.hotspots.is_empty() || nothing_new {
        return;
    }
    let plan = visibility_for(&scene.0.hotspots, &states.choices);
    let mut materials = materials;
    for (e, name, mut vis) in &mut nodes {
        let Some(shown) = plan.get(name.as_str()) else {
            continue;
        };
        let want = if shown.is_some() {
            Visibility::Inherited
        } else {
            Visibility::Hidden
        };
        if *vis != want {
            *vis = want;
        }
        let meshes: Vec<Entity> = std::iter::once(e)
            .chain(children.iter_descendants(e))
            .filter(|c| surfaces.contains(*c))
            .collect();
        for m in meshes {
            match (shown, materials.as_deref_mut()) {
                (Some(Presentation::Highlighted { colour, opacity }), Some(mats)) => {
                    let h = highlights.get(*colour, *opacity, mats);
                    looks.write(LookRequest::set(m, LookLayer::HotspotHighlight, None, h));
                }
                _ => {
                    looks.write(LookRequest::clear(m, LookLayer::HotspotHighlight));
                }
            }
        }
    }
}

/// A map is of the state it was made for: another choice takes it off.
fn hide_deviation_on_change(
    states: Res<HotspotStates>,
    runs: Res<deviation::Deviations>,
    mut hide: MessageWriter<deviation::HideDeviation>,
) {
    if let Some(((h, s), _)) = &runs.shown
        && states.is_changed()
        && states.choices.get(*h) != Some(s)
    {
        hide.write(deviation::HideDeviation);
    }
}

fn fly_to_hotspot(
    mut requests: MessageReader<FlyToHotspot>,
    scene: Option<Res<CurrentScene>>,
    mut states: ResMut<HotspotStates>,
    mut glide: MessageWriter<crate::navigation::GlideTo>,
) {
    let Some(scene) = scene else { return };
    for FlyToHotspot(i) in requests.read() {
        let Some(h) = scene.0.hotspots.get(*i) else {
            continue;
        };
        glide.write(crate::navigation::GlideTo {
            eye: h.view.eye,
            target: h.view.target,
        });
        states.open = Some(*i);
    }
}
