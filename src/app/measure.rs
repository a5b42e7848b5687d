//! Measuring: the point tool and the distance tool, snapping, the measurements list and the
//! session that keeps it.
//!
//! Choose a [`ToolMode`]; a click on the model (a press and release without dragging, outside
//! the UI) becomes a [`PickAt`] message, which is cast against the scene's BVH
//! ([`crate::measure`]). With snapping on, a pick within [`SNAP_PIXELS`] of a survey point
//! takes the surveyed coordinates, else within reach of a vertex of the triangle hit takes
//! the vertex. The point tool stores each pick; the distance tool pairs them. A pick into the
//! sky stores nothing and says so in [`MeasureStatus`].
//!
//! Measurements are kept in a session file (RON, written atomically) per scene under the
//! user's state directory (`$CUPOLA_SESSION_DIR`, else `$XDG_STATE_HOME/cupola`, else
//! `~/.local/state/cupola`) and restored when the scene opens again.

use super::navigation::NavCamera;
use super::scene::{CollisionWorld, CurrentScene};
use super::survey::SceneSurvey;
use crate::measure::{self, Measurement, MeasurementKind, PickedPoint, PointSource};
use bevy::gizmos::config::GizmoConfigStore;
use bevy::prelude::*;
use bevy::window::PrimaryWindow;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub struct MeasurePlugin;

impl Plugin for MeasurePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<PickAt>()
            .init_resource::<MeasureTool>()
            .init_resource::<Measurements>()
            .init_resource::<MeasureStatus>()
            .init_resource::<super::navigation::PointerOverUi>()
            .insert_resource(SessionDir(session_dir()))
            .add_systems(
                Update,
                (
                    restore_session.run_if(resource_exists_and_changed::<CurrentScene>),
                    measure_shortcuts.run_if(resource_exists::<ButtonInput<KeyCode>>),
                    detect_clicks.run_if(resource_exists::<ButtonInput<MouseButton>>),
                    pick_points,
                    save_session.run_if(resource_changed::<Measurements>),
                )
                    .chain(),
            )
            .add_systems(
                Update,
                draw_measurements.run_if(resource_exists::<GizmoConfigStore>),
            );
    }
}

/// How close on screen, in pixels, a pick must be to snap to a survey point or vertex.
pub const SNAP_PIXELS: f32 = 10.0;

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
    over_ui: Res<super::navigation::PointerOverUi>,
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

/// Where a mouse press started, to tell a click from a drag.
#[derive(Default)]
struct PressStart(Option<Vec2>);

fn detect_clicks(
    buttons: Res<ButtonInput<MouseButton>>,
    tool: Res<MeasureTool>,
    over_ui: Res<super::navigation::PointerOverUi>,
    windows: Query<&Window, With<PrimaryWindow>>,
    mut start: Local<PressStart>,
    mut picks: MessageWriter<PickAt>,
) {
    let Some(window) = windows.iter().next() else {
        return;
    };
    let cursor = window.cursor_position();
    if buttons.just_pressed(MouseButton::Left) {
        start.0 = if over_ui.pointer { None } else { cursor };
    }
    if buttons.just_released(MouseButton::Left)
        && let (Some(from), Some(at)) = (start.0.take(), cursor)
        && from.distance(at) < 4.0
        && tool.mode != ToolMode::Off
    {
        picks.write(PickAt {
            pixel: at,
            viewport: Vec2::new(window.width(), window.height()),
        });
    }
}

/// Vertical field of view of a camera's projection (Bevy's default when not perspective).
pub fn fov_y(projection: Option<&Projection>) -> f32 {
    match projection {
        Some(Projection::Perspective(p)) => p.fov,
        _ => std::f32::consts::FRAC_PI_4,
    }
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
        let georef = &scene.0.georeference;
        let cam = transform.to_matrix();
        let fov = fov_y(projection);
        let ray = measure::pixel_ray(&cam, fov, pick.viewport, pick.pixel);
        let hit = measure::pick(&world.bvh, georef, &ray);
        let mut point = hit.as_ref().map(|(p, _)| p.clone());
        if tool.snapping {
            let hit_t = hit.as_ref().map_or(f32::INFINITY, |(_, h)| h.t);
            let on_screen = |p: Vec3| {
                measure::project(&cam, fov, pick.viewport, p).map(|s| s.distance(pick.pixel))
            };
            // A survey point in reach and not hidden behind the surface hit.
            let snap_survey = survey
                .local
                .iter()
                .enumerate()
                .filter(|(_, p)| (**p - ray.origin).dot(ray.dir) <= hit_t + 0.1)
                .filter_map(|(i, p)| on_screen(*p).filter(|d| *d <= SNAP_PIXELS).map(|d| (i, d)))
                .min_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((i, _)) = snap_survey {
                let sp = &survey.points[i];
                point = Some(PickedPoint {
                    crs: sp.position,
                    normal: hit
                        .as_ref()
                        .map_or((-ray.dir).as_dvec3().to_array(), |(_, h)| {
                            h.normal.as_dvec3().to_array()
                        }),
                    source: PointSource::SurveyPoint { id: sp.id.clone() },
                    uncertainty_m: survey.accuracy_mm / 1000.0,
                });
            } else if let Some((p, _)) = &hit
                && let Some(corner) = {
                    // Vertices of every triangle seen within the snap radius, not only of the
                    // one under the cursor: a corner is shared by triangles on all its sides.
                    let ring = (0..8).map(|k| {
                        let a = k as f32 * std::f32::consts::FRAC_PI_4;
                        Vec2::new(a.cos(), a.sin()) * SNAP_PIXELS * 0.7
                    });
                    std::iter::once(Vec2::ZERO)
                        .chain(ring)
                        .filter_map(|o| {
                            let r = measure::pixel_ray(&cam, fov, pick.viewport, pick.pixel + o);
                            world.bvh.cast(&r, 0.0, f32::INFINITY)
                        })
                        .flat_map(|h| h.corners)
                        .filter_map(|c| on_screen(c).filter(|d| *d <= SNAP_PIXELS).map(|d| (c, d)))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                }
            {
                point = Some(PickedPoint {
                    crs: georef.to_crs(corner.0),
                    source: PointSource::Vertex,
                    ..p.clone()
                });
            }
        }
        let Some(point) = point else {
            status.0 = "Nothing under the cursor: pick a point on the model".into();
            continue;
        };
        let on = hit
            .as_ref()
            .and_then(|(_, h)| world.entity(h))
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
                    let reading = measure::distance(&a, &point);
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

/// The session file: what Cupola keeps of a scene between runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Session {
    scene: String,
    measurements: Measurements,
}

/// Where session files are kept; tests point it at a temporary directory.
#[derive(Resource, Clone, Debug)]
pub struct SessionDir(pub PathBuf);

/// The user's directory for session files.
pub fn session_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CUPOLA_SESSION_DIR") {
        return PathBuf::from(d);
    }
    if let Some(d) = std::env::var_os("XDG_STATE_HOME") {
        return PathBuf::from(d).join("cupola");
    }
    let home = std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(std::env::temp_dir);
    home.join(".local/state/cupola")
}

/// The session file of a scene, named after it.
pub fn session_path(dir: &std::path::Path, scene_name: &str) -> PathBuf {
    let stem: String = scene_name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    dir.join(format!("{stem}.session.ron"))
}

fn restore_session(
    scene: Res<CurrentScene>,
    dir: Res<SessionDir>,
    mut list: ResMut<Measurements>,
    mut tool: ResMut<MeasureTool>,
    mut status: ResMut<MeasureStatus>,
) {
    tool.pending = None;
    let path = session_path(&dir.0, &scene.0.name);
    *list = match std::fs::read_to_string(&path) {
        Ok(text) => match ron::from_str::<Session>(&text) {
            Ok(s) => s.measurements,
            Err(e) => {
                // Keep the unreadable file for the user instead of saving over it.
                let aside = path.with_extension("ron.unreadable");
                let kept = std::fs::rename(&path, &aside).is_ok();
                status.0 = format!(
                    "{}: {e}; {}starting a new session",
                    path.display(),
                    if kept {
                        format!("kept it as {}, ", aside.display())
                    } else {
                        String::new()
                    }
                );
                Measurements::default()
            }
        },
        Err(_) => Measurements::default(),
    };
}

fn save_session(
    scene: Option<Res<CurrentScene>>,
    dir: Res<SessionDir>,
    list: Res<Measurements>,
    mut status: ResMut<MeasureStatus>,
) {
    let Some(scene) = scene else { return };
    if list.is_added() {
        return;
    }
    let session = Session {
        scene: scene.0.name.clone(),
        measurements: list.clone(),
    };
    let text = match ron::ser::to_string_pretty(&session, ron::ser::PrettyConfig::default()) {
        Ok(t) => t,
        Err(e) => {
            status.0 = format!("cannot save the session: {e}");
            return;
        }
    };
    if let Err(e) =
        crate::files::write_atomic(&session_path(&dir.0, &scene.0.name), text.as_bytes())
    {
        status.0 = format!("cannot save the session: {e}");
    }
}

/// Writes the measurements as CSV (atomically).
pub fn export_csv(list: &Measurements, path: &std::path::Path) -> Result<(), String> {
    crate::files::write_atomic(path, measure::to_csv(&list.items).as_bytes())
        .map_err(|e| e.to_string())
}
