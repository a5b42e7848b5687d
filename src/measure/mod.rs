//! Measuring: the point tool and the distance tool, snapping, and the measurements list.
//!
//! Choose a [`ToolMode`]; a click on the model (bevy_picking's `Pointer<Click>`, fed by the
//! BVH backend of [`crate::picking`]; a drag is not a click, and the UI blocks clicks under
//! it) becomes a [`PickAt`] message, which [`cupola_core::visit::pick_at`] resolves:
//! with snapping on, a pick within `SNAP_PIXELS` of a survey point takes the surveyed
//! coordinates, else within reach of a vertex takes the vertex. The point tool stores each pick; the distance tool pairs them. A pick into the
//! sky stores nothing and says so in [`MeasureStatus`].
//!
//! [`crate::session::SessionPlugin`] keeps the measurements of each scene between runs.

use crate::navigation::NavCamera;
use crate::picking::{BvhPickingPlugin, DragDistance, camera_view};
use crate::scene::{CollisionWorld, CurrentScene};
use crate::survey::SceneSurvey;
use bevy::camera::NormalizedRenderTarget;
use bevy::ecs::entity::ContainsEntity;
use bevy::gizmos::config::GizmoConfigStore;
use bevy::picking::events::{Click, Pointer};
use bevy::picking::pointer::PointerButton;
use bevy::prelude::*;
use cupola_core::visit::{
    self, Measurement, MeasurementKind, PickedPoint, PointSource, measurements_to_csv,
};
use cupola_core::visit::{Pick, SnapTargets, pick_at};
use serde::{Deserialize, Serialize};

pub mod window;

pub struct MeasurePlugin;

impl Plugin for MeasurePlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<BvhPickingPlugin>() {
            app.add_plugins(BvhPickingPlugin);
        }
        app.add_message::<PickAt>()
            .init_resource::<MeasureTool>()
            .init_resource::<Measurements>()
            .init_resource::<MeasureStatus>()
            .init_resource::<crate::navigation::PointerOverUi>()
            .add_observer(click_to_pick)
            .add_systems(
                Update,
                (
                    measure_shortcuts.run_if(resource_exists::<ButtonInput<KeyCode>>),
                    pick_points,
                )
                    .chain()
                    .in_set(MeasureSystems),
            )
            .add_systems(
                Update,
                draw_measurements.run_if(resource_exists::<GizmoConfigStore>),
            );
    }
}

/// The systems that take picks into measurements; the session is read before them and
/// written after them.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeasureSystems;

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ToolMode {
    #[default]
    Off,
    Point,
    Distance,
}

#[derive(Resource, Clone, Debug)]
pub struct MeasureTool {
    pub mode: ToolMode,
    pub snapping: bool,
    /// The first point of a distance being measured.
    pub pending: Option<PickedPoint>,
}

impl Default for MeasureTool {
    fn default() -> Self {
        MeasureTool {
            mode: ToolMode::Off,
            snapping: true,
            pending: None,
        }
    }
}

/// The measurements of the current scene, in the order they were taken.
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    pub items: Vec<Measurement>,
    /// Number of the next measurement's default name.
    pub next: u32,
}

/// What the last pick did, in words for the status bar.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct MeasureStatus(pub String);

/// A pick at a pixel of the viewport (from the top-left corner), `viewport` pixels in size.
#[derive(Message, Clone, Copy, Debug)]
pub struct PickAt {
    pub pixel: Vec2,
    pub viewport: Vec2,
}

/// M cycles the tool (off, point, distance); Escape drops a half-measured distance.
fn measure_shortcuts(
    keys: Res<ButtonInput<KeyCode>>,
    over_ui: Res<crate::navigation::PointerOverUi>,
    mut tool: ResMut<MeasureTool>,
    mut status: ResMut<MeasureStatus>,
) {
    if over_ui.keyboard {
        return;
    }
    if keys.just_pressed(KeyCode::KeyM) {
        tool.mode = match tool.mode {
            ToolMode::Off => ToolMode::Point,
            ToolMode::Point => ToolMode::Distance,
            ToolMode::Distance => ToolMode::Off,
        };
        tool.pending = None;
        status.0 = match tool.mode {
            ToolMode::Off => "Measuring off".into(),
            ToolMode::Point => "Point tool: click a point on the model".into(),
            ToolMode::Distance => "Distance tool: click the first point".into(),
        };
    }
    if keys.just_pressed(KeyCode::Escape) && tool.pending.take().is_some() {
        status.0 = "Distance cancelled".into();
    }
}

/// A click on the model (or into the sky) with a measuring tool on becomes a [`PickAt`].
/// Clicks on the UI never reach here: bevy_egui's hits block the model under its windows.
fn click_to_pick(
    click: On<Pointer<Click>>,
    tool: Res<MeasureTool>,
    drags: Res<DragDistance>,
    windows: Query<&Window>,
    cameras: Query<&Camera>,
    surfaces: Query<(), With<Mesh3d>>,
    mut picks: MessageWriter<PickAt>,
) {
    // Observers see the click once per entity it bubbles through; take it once.
    if click.entity != click.original_event_target()
        || click.button != PointerButton::Primary
        || tool.mode == ToolMode::Off
        || !drags.is_click(click.pointer_id)
    {
        return;
    }
    let NormalizedRenderTarget::Window(window_ref) = &click.pointer_location.target else {
        return;
    };
    let Ok(window) = windows.get(window_ref.entity()) else {
        return;
    };
    // The model, or the window itself (a click into the sky, said to be one).
    if !(surfaces.contains(click.entity) || click.entity == window_ref.entity()) {
        return;
    }
    // Through the part of the window the clicked view draws (one side of a comparison).
    let area = crate::picking::view_area(cameras.get(click.hit.camera).ok(), window);
    let Some((pixel, viewport)) = area.pixel(click.pointer_location.position) else {
        return;
    };
    picks.write(PickAt { pixel, viewport });
}

#[allow(clippy::too_many_arguments)]
fn pick_points(
    mut picks: MessageReader<PickAt>,
    cameras: Query<(&Transform, Option<&Projection>), With<NavCamera>>,
    world: Option<Res<CollisionWorld>>,
    scene: Option<Res<CurrentScene>>,
    survey: Res<SceneSurvey>,
    mut tool: ResMut<MeasureTool>,
    mut list: ResMut<Measurements>,
    mut status: ResMut<MeasureStatus>,
    names: Query<(&Name, Option<&ChildOf>)>,
) {
    // The glTF node a primitive belongs to (its parent), in the users' words: `wall_west`.
    let node_name = |e: Entity| -> Option<String> {
        let (own, parent) = names.get(e).ok()?;
        let parent_name = parent
            .and_then(|p| names.get(p.parent()).ok())
            .map(|(n, _)| n.as_str().to_owned());
        Some(parent_name.unwrap_or_else(|| own.as_str().to_owned()))
    };
    for pick in picks.read() {
        let (Some(world), Some(scene), Some((transform, projection))) =
            (&world, &scene, cameras.iter().next())
        else {
            status.0 = "The scene is still loading".into();
            continue;
        };
        let view = camera_view(transform.to_matrix(), projection, pick.viewport);
        let snap = tool.snapping.then_some(SnapTargets {
            points: &survey.points,
            local: &survey.local,
            accuracy_mm: survey.accuracy_mm,
        });
        let Some(Pick { point, hit }) =
            pick_at(&world.bvh, &scene.0.georeference, &view, pick.pixel, snap)
        else {
            status.0 = "Nothing under the cursor: pick a point on the model".into();
            continue;
        };
        let on = hit
            .as_ref()
            .and_then(|h| world.entity(h))
            .and_then(node_name)
            .map_or_else(String::new, |n| format!(" on {n}"));
        let what = match &point.source {
            PointSource::Surface => format!("surface{on}"),
            PointSource::Vertex => "snapped to a vertex".to_owned(),
            PointSource::SurveyPoint { id } => format!("snapped to survey point {id}"),
        };
        match tool.mode {
            ToolMode::Off => {}
            ToolMode::Point => {
                list.next += 1;
                let name = format!("Point {}", list.next);
                status.0 = format!("{name}: {what}");
                list.items.push(Measurement {
                    name,
                    kind: MeasurementKind::Point(point),
                });
            }
            ToolMode::Distance => match tool.pending.take() {
                None => {
                    status.0 = format!("First point ({what}); pick the second");
                    tool.pending = Some(point);
                }
                Some(a) => {
                    let reading = visit::distance(&a, &point);
                    list.next += 1;
                    let name = format!("Distance {}", list.next);
                    status.0 = format!("{name}: {:.3} m ({what})", reading.distance_3d);
                    list.items.push(Measurement {
                        name,
                        kind: MeasurementKind::Distance {
                            a,
                            b: point,
                            reading,
                        },
                    });
                }
            },
        }
    }
}

fn draw_measurements(
    list: Res<Measurements>,
    tool: Res<MeasureTool>,
    scene: Option<Res<CurrentScene>>,
    mut gizmos: Gizmos,
) {
    let Some(scene) = scene else { return };
    let g = &scene.0.georeference;
    let yellow = Color::srgb(1.0, 0.85, 0.1);
    let dot = |gizmos: &mut Gizmos, p: &PickedPoint| {
        gizmos
            .sphere(
                Isometry3d::from_translation(g.to_local(p.crs)),
                0.05,
                yellow,
            )
            .resolution(12);
    };
    for m in &list.items {
        match &m.kind {
            MeasurementKind::Point(p) => dot(&mut gizmos, p),
            MeasurementKind::Distance { a, b, .. } => {
                dot(&mut gizmos, a);
                dot(&mut gizmos, b);
                gizmos.line(g.to_local(a.crs), g.to_local(b.crs), yellow);
            }
        }
    }
    if let Some(p) = &tool.pending {
        dot(&mut gizmos, p);
    }
}

/// Writes the measurements as CSV (atomically).
pub fn export_csv(list: &Measurements, path: &std::path::Path) -> Result<(), String> {
    cupola_core::io::write_atomic(path, measurements_to_csv(&list.items).as_bytes())
        .map_err(|e| e.to_string())
}
