//! Measuring: the tools (point, distance, polyline, area, angle, height, plane offset),
//! snapping, and the measurements list.
//!
//! Choose a [`ToolMode`]; a click on the model (bevy_picking's `Pointer<Click>`, fed by the
//! BVH backend of [`crate::picking`]; a drag is not a click, and the UI blocks clicks under
//! it) becomes a [`PickAt`] message, which [`cupola_core::visit::pick_at`] resolves:
//! with snapping on, a pick within `SNAP_PIXELS` of a survey point takes the surveyed
//! coordinates, else within reach of a vertex takes the vertex. The point tool stores each
//! pick; the distance tool pairs them; the angle tool takes three (an arm's end, the vertex,
//! the other end). The polyline, area and plane tools gather points until [`FinishPath`]
//! (Enter, or the window's *Finish*): a polyline's length, a polygon's area on the surface
//! and on its plane ([`cupola_core::visit::region`], over the collision world's BVH), or the
//! plane fitted to the surface inside the polygon, after which every pick reads its offset
//! from that plane. The height tool reads each pick above the [`MeasureTool::level`] (typed,
//! or the first pick's); the note tool pins a note (its title, text and a photo's path, written
//! in the window) where it is clicked. Backspace drops the last point gathered, Escape all of them. A pick
//! into the sky stores nothing and says so in [`MeasureStatus`].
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
    self, FittedPlane, Level, Measurement, MeasurementKind, PickedPoint, PointSource,
};
use cupola_core::visit::{Pick, SnapTargets, pick_at};
use serde::{Deserialize, Serialize};

pub mod lean;
pub mod window;

pub struct MeasurePlugin;

impl Plugin for MeasurePlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<BvhPickingPlugin>() {
            app.add_plugins(BvhPickingPlugin);
        }
        app.add_message::<PickAt>()
            .add_message::<FinishPath>()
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
                    finish_path,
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
    /// Points until finished: the length along them.
    Polyline,
    /// Points until finished: the polygon's area on the surface and on its plane.
    Area,
    /// Three points: an arm's end, the vertex, the other arm's end.
    Angle,
    /// Each point's height above the tool's level.
    Height,
    /// Points until finished fit a plane to the surface inside them; then each point's offset.
    Plane,
    /// A note pinned where the click lands, written in the Measure window.
    Note,
}

impl ToolMode {
    /// Every tool, in the order M steps through them.
    pub const ALL: [ToolMode; 9] = [
        ToolMode::Off,
        ToolMode::Point,
        ToolMode::Distance,
        ToolMode::Polyline,
        ToolMode::Area,
        ToolMode::Angle,
        ToolMode::Height,
        ToolMode::Plane,
        ToolMode::Note,
    ];

    pub fn label(self) -> &'static str {
        match self {
            ToolMode::Off => "Off",
            ToolMode::Point => "Point",
            ToolMode::Distance => "Distance",
            ToolMode::Polyline => "Polyline",
            ToolMode::Area => "Area",
            ToolMode::Angle => "Angle",
            ToolMode::Height => "Height",
            ToolMode::Plane => "Plane",
            ToolMode::Note => "Note",
        }
    }

    /// What to do first, in words for the status bar.
    pub fn prompt(self) -> &'static str {
        match self {
            ToolMode::Off => "Measuring off",
            ToolMode::Point => "Point tool: click a point on the model",
            ToolMode::Distance => "Distance tool: click the first point",
            ToolMode::Polyline => "Polyline tool: click its points, Enter to finish",
            ToolMode::Area => "Area tool: click the polygon's corners, Enter to finish",
            ToolMode::Angle => "Angle tool: click an arm's end, the vertex, the other end",
            ToolMode::Height => "Height tool: click the level, or type it, then the points",
            ToolMode::Plane => "Plane tool: click round the region to fit, Enter to fit",
            ToolMode::Note => "Note tool: click where the note belongs, then write it",
        }
    }

    /// Whether the tool gathers points until [`FinishPath`].
    pub fn gathers(self) -> bool {
        matches!(self, ToolMode::Polyline | ToolMode::Area | ToolMode::Plane)
    }
}

#[derive(Resource, Clone, Debug)]
pub struct MeasureTool {
    pub mode: ToolMode,
    pub snapping: bool,
    /// The points of the measurement being taken (a distance's first, an angle's first two,
    /// a polyline's, polygon's or region's so far).
    pub pending: Vec<PickedPoint>,
    /// The level the height tool reads from.
    pub level: Option<Level>,
    /// The plane the plane tool reads offsets from, and the region it was fitted to.
    pub plane: Option<(Vec<PickedPoint>, FittedPlane)>,
}

impl Default for MeasureTool {
    fn default() -> Self {
        MeasureTool {
            mode: ToolMode::Off,
            snapping: true,
            pending: Vec::new(),
            level: None,
            plane: None,
        }
    }
}

impl MeasureTool {
    /// Switch to `mode`, dropping what the last tool had gathered (a level stays).
    pub fn choose(&mut self, mode: ToolMode) {
        self.mode = mode;
        self.pending.clear();
        self.plane = None;
    }
}

/// Finish the polyline, polygon or region being gathered.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct FinishPath;

/// The measurements of the current scene, in the order they were taken.
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurements {
    pub items: Vec<Measurement>,
    /// Number of the next measurement's default name.
    pub next: u32,
    /// The unit lengths read in, kept with the scene's measurements.
    #[serde(default)]
    pub units: visit::Units,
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

/// M steps through the tools; Enter finishes a path; Backspace drops its last point, Escape
/// all of them (and a fitted plane).
fn measure_shortcuts(
    keys: Res<ButtonInput<KeyCode>>,
    over_ui: Res<crate::navigation::PointerOverUi>,
    mut tool: ResMut<MeasureTool>,
    mut status: ResMut<MeasureStatus>,
    mut finish: MessageWriter<FinishPath>,
) {
    if over_ui.keyboard {
        return;
    }
    if keys.just_pressed(KeyCode::KeyM) {
        let at = ToolMode::ALL
            .iter()
            .position(|m| *m == tool.mode)
            .unwrap_or(0);
        let next = ToolMode::ALL[(at + 1) % ToolMode::ALL.len()];
        tool.choose(next);
        status.0 = next.prompt().into();
    }
    if keys.just_pressed(KeyCode::Enter) && tool.mode.gathers() {
        finish.write(FinishPath);
    }
    if keys.just_pressed(KeyCode::Backspace) && tool.pending.pop().is_some() {
        status.0 = format!("{} points so far", tool.pending.len());
    }
    if keys.just_pressed(KeyCode::Escape) {
        let had = !tool.pending.is_empty() || tool.plane.is_some();
        tool.pending.clear();
        tool.plane = None;
        if had {
            status.0 = "Measurement cancelled".into();
        }
    }
}

/// What a click may land on to pick: a surface or a point cloud.
type ClickTarget = Or<(With<Mesh3d>, With<crate::cloud_pieces::SceneCloud>)>;

/// A click on the model (or into the sky) with a measuring tool on becomes a [`PickAt`].
/// Clicks on the UI never reach here: bevy_egui's hits block the model under its windows.
fn click_to_pick(
    click: On<Pointer<Click>>,
    tool: Res<MeasureTool>,
    drags: Res<DragDistance>,
    windows: Query<&Window>,
    cameras: Query<&Camera>,
    surfaces: Query<(), ClickTarget>,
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
    // The model (a surface or a point cloud), or the window itself (a click into the sky,
    // said to be one).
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
        let Some(Pick { point, hit }) = pick_at(
            &world.bvh,
            &world.scans(),
            &scene.0.georeference,
            &view,
            pick.pixel,
            snap,
        ) else {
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
            PointSource::ScanPoint { cloud, index } => format!("point {index} of {cloud}"),
        };
        let store = |list: &mut Measurements, prefix: &str, kind: MeasurementKind| {
            list.next += 1;
            let name = format!("{prefix} {}", list.next);
            let said = format!("{name}: {} ({what})", kind.headline_in(list.units));
            list.items.push(Measurement { name, kind });
            said
        };
        status.0 = match tool.mode {
            ToolMode::Off => continue,
            ToolMode::Point => store(&mut list, "Point", MeasurementKind::Point(point)),
            ToolMode::Note => {
                let kind = MeasurementKind::Note {
                    point,
                    text: String::new(),
                    photo: None,
                };
                let said = store(&mut list, "Note", kind);
                format!("{said}: write it in the Measure window")
            }
            ToolMode::Distance => match tool.pending.pop() {
                None => {
                    tool.pending.push(point);
                    format!("First point ({what}); pick the second")
                }
                Some(a) => {
                    let reading = visit::distance(&a, &point);
                    let kind = MeasurementKind::Distance {
                        a,
                        b: point,
                        reading,
                    };
                    store(&mut list, "Distance", kind)
                }
            },
            ToolMode::Angle => {
                tool.pending.push(point);
                match <[PickedPoint; 3]>::try_from(std::mem::take(&mut tool.pending)) {
                    Ok([a, vertex, b]) => match visit::angle(&a, &vertex, &b) {
                        Some(reading) => {
                            let kind = MeasurementKind::Angle {
                                a,
                                vertex,
                                b,
                                reading,
                            };
                            store(&mut list, "Angle", kind)
                        }
                        None => "An arm of the angle has no length: pick three distinct points"
                            .to_owned(),
                    },
                    Err(gathered) => {
                        let next = if gathered.len() == 1 {
                            "the vertex"
                        } else {
                            "the other arm's end"
                        };
                        tool.pending = gathered;
                        format!("Point {} ({what}); pick {next}", tool.pending.len())
                    }
                }
            }
            ToolMode::Height => match tool.level.clone() {
                None => {
                    let h = point.crs.h;
                    tool.level = Some(Level {
                        name: format!(
                            "the level picked at H {}",
                            cupola_core::georef::format_mm(h)
                        ),
                        h,
                        uncertainty_m: point.uncertainty_m,
                    });
                    format!(
                        "Level set at H {} ({what}); pick the points to read",
                        cupola_core::georef::format_mm(h)
                    )
                }
                Some(level) => {
                    let reading = visit::height(&point, &level);
                    let kind = MeasurementKind::Height {
                        point,
                        level,
                        reading,
                    };
                    store(&mut list, "Height", kind)
                }
            },
            ToolMode::Plane if tool.plane.is_some() => {
                let (region, plane) = tool.plane.clone().expect("checked");
                let reading = visit::plane_offset(&scene.0.georeference, &plane, &point);
                let kind = MeasurementKind::PlaneOffset {
                    region,
                    plane,
                    point,
                    reading,
                };
                store(&mut list, "Offset", kind)
            }
            ToolMode::Polyline | ToolMode::Area | ToolMode::Plane => {
                tool.pending.push(point);
                format!(
                    "Point {} ({what}); Enter to finish, Backspace drops the last",
                    tool.pending.len()
                )
            }
        };
    }
}

/// Ends the polyline, polygon or region gathered: stores the polyline or the area, or fits
/// the plane the next picks read their offsets from.
fn finish_path(
    mut requests: MessageReader<FinishPath>,
    world: Option<Res<CollisionWorld>>,
    scene: Option<Res<CurrentScene>>,
    mut tool: ResMut<MeasureTool>,
    mut list: ResMut<Measurements>,
    mut status: ResMut<MeasureStatus>,
) {
    if requests.read().last().is_none() {
        return;
    }
    let (Some(world), Some(scene)) = (world, scene) else {
        status.0 = "The scene is still loading".into();
        return;
    };
    let g = &scene.0.georeference;
    let points = std::mem::take(&mut tool.pending);
    let need = if tool.mode == ToolMode::Polyline {
        2
    } else {
        3
    };
    if points.len() < need {
        status.0 = format!(
            "{} needs {need} points or more ({} picked)",
            tool.mode.label(),
            points.len()
        );
        tool.pending = points;
        return;
    }
    // The side the points were picked from: their normals face the camera.
    let towards = points
        .iter()
        .map(|p| bevy::math::DVec3::from_array(p.normal))
        .sum::<bevy::math::DVec3>();
    let region = || {
        let corners: Vec<_> = points.iter().map(|p| p.crs).collect();
        visit::region(&world.bvh, g, &corners, towards)
    };
    let kind = match tool.mode {
        ToolMode::Polyline => MeasurementKind::Polyline {
            reading: visit::polyline(&points),
            points,
        },
        ToolMode::Area => match region() {
            Ok(r) => MeasurementKind::Area {
                reading: visit::area(g, &points, &r),
                plane: r.fitted,
                points,
            },
            Err(e) => {
                status.0 = format!("No area: {e}");
                return;
            }
        },
        ToolMode::Plane => {
            status.0 = match region().map(|r| r.fitted) {
                Ok(Some(plane)) => {
                    let said = format!(
                        "Plane fitted: {}; pick points to read their offset",
                        plane.describe()
                    );
                    tool.plane = Some((points, plane));
                    said
                }
                Ok(None) => "No plane: too little surface inside the region".to_owned(),
                Err(e) => format!("No plane: {e}"),
            };
            return;
        }
        _ => return,
    };
    let prefix = tool.mode.label();
    list.next += 1;
    let name = format!("{prefix} {}", list.next);
    status.0 = format!("{name}: {}", kind.headline_in(list.units));
    list.items.push(Measurement { name, kind });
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
    let line = |gizmos: &mut Gizmos, a: &PickedPoint, b: &PickedPoint| {
        gizmos.line(g.to_local(a.crs), g.to_local(b.crs), yellow);
    };
    let path = |gizmos: &mut Gizmos, points: &[&PickedPoint], closed: bool| {
        for p in points {
            dot(gizmos, p);
        }
        for w in points.windows(2) {
            line(gizmos, w[0], w[1]);
        }
        if closed && points.len() > 2 {
            line(gizmos, points[points.len() - 1], points[0]);
        }
    };
    for m in &list.items {
        match &m.kind {
            MeasurementKind::Area { points, .. } => {
                path(&mut gizmos, &points.iter().collect::<Vec<_>>(), true)
            }
            MeasurementKind::PlaneOffset { region, point, .. } => {
                path(&mut gizmos, &region.iter().collect::<Vec<_>>(), true);
                dot(&mut gizmos, point);
            }
            MeasurementKind::Point(p)
            | MeasurementKind::Height { point: p, .. }
            | MeasurementKind::Note { point: p, .. } => dot(&mut gizmos, p),
            other => path(&mut gizmos, &other.points(), false),
        }
    }
    let closed = matches!(tool.mode, ToolMode::Area | ToolMode::Plane);
    path(
        &mut gizmos,
        &tool.pending.iter().collect::<Vec<_>>(),
        closed,
    );
    if let Some((region, _)) = &tool.plane {
        path(&mut gizmos, &region.iter().collect::<Vec<_>>(), true);
    }
}

/// Writes the measurements as CSV (atomically).
pub fn export_csv(list: &Measurements, path: &std::path::Path) -> Result<(), String> {
    export(list, path, "")
}

/// Writes the measurements (atomically) in the format the file's extension names: GeoJSON
/// (`.geojson`, `.json`) in `crs`, DXF (`.dxf`) in the CRS's metres, else CSV.
pub fn export(list: &Measurements, path: &std::path::Path, crs: &str) -> Result<(), String> {
    let text = visit::measurements_for_file(&list.items, crs, path);
    cupola_core::io::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}
