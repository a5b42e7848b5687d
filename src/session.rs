//! The session: what Cupola keeps of a scene between runs — its measurements, the state
//! chosen at each of its hotspots and the workspace's layout — and where a scene's exports go.
//!
//! Add [`SessionPlugin`]: when a scene opens it reads that scene's session file back into
//! [`Measurements`], [`SessionHotspotStates`] and [`SessionLayout`], and it writes the file
//! again whenever one changes. One RON file per scene (`<scene>.session.ron`) under the user's state
//! directory ([`session_dir`]: `$CUPOLA_SESSION_DIR`, else `$XDG_STATE_HOME/cupola`, else
//! `~/.local/state/cupola`), written atomically, so a crash leaves the previous session or the
//! new one, never half of one. An unreadable file is set aside (`.ron.unreadable`) rather than
//! saved over, and the user is told in the Measure window's status line.
//!
//! Limits: one session per scene name; the session keeps choices, measurements and the
//! panels' layout, not the camera or the lighting preset ([`crate::placement`] keeps the
//! window).

use crate::measure::{MeasureStatus, MeasureSystems, MeasureTool, Measurements};
use crate::scene::CurrentScene;
use bevy::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Reads a scene's session when it opens and writes it when it changes.
pub struct SessionPlugin;

impl Plugin for SessionPlugin {
    fn build(&self, app: &mut App) {
        // A test or the command line may have chosen the folder already.
        if !app.world().contains_resource::<SessionDir>() {
            app.insert_resource(SessionDir(session_dir()));
        }
        app.init_resource::<Measurements>()
            .init_resource::<MeasureTool>()
            .init_resource::<MeasureStatus>()
            .init_resource::<SessionHotspotStates>()
            .init_resource::<SessionLayout>()
            .add_systems(
                Update,
                restore_session
                    .run_if(resource_exists_and_changed::<CurrentScene>)
                    .in_set(SessionSystems::Restore)
                    .before(MeasureSystems),
            )
            .add_systems(
                Update,
                save_session
                    .run_if(
                        resource_changed::<Measurements>
                            .or_eager(resource_changed::<SessionHotspotStates>)
                            .or_eager(resource_changed::<SessionLayout>),
                    )
                    .after(MeasureSystems),
            );
    }
}

/// Where a scene's session is read back, for the features that take from it.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SessionSystems {
    Restore,
}

/// The session file: what Cupola keeps of a scene between runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Session {
    scene: String,
    measurements: Measurements,
    /// The state shown at each hotspot, by hotspot id (older sessions have none).
    #[serde(default)]
    hotspot_states: std::collections::BTreeMap<String, String>,
    /// The workspace's layout (older sessions have none: the first layout), kept as plain
    /// RON: a layout the workspace cannot read is its business, never the measurements' loss.
    #[serde(default)]
    layout: Option<Box<ron::value::RawValue>>,
}

/// The state chosen at each hotspot (id → state name), kept in the session file with the
/// measurements; the hotspot plugin reads and sets it.
#[derive(Resource, Clone, Debug, Default, PartialEq)]
pub struct SessionHotspotStates(pub std::collections::BTreeMap<String, String>);

/// The workspace's layout as the session keeps it, as RON the session does not read; the
/// workspace reads and sets it.
#[derive(Resource, Clone, Debug, Default)]
pub struct SessionLayout(pub Option<Box<ron::value::RawValue>>);

/// Writes the session of scene `scene` with `measurements` to `path`, atomically: a crash or
/// a kill at any moment leaves the previous session or this one, never half of one.
pub fn write_session(
    path: &std::path::Path,
    scene: &str,
    measurements: &Measurements,
) -> Result<(), String> {
    write_session_with(path, scene, measurements, &SessionHotspotStates::default())
}

/// [`write_session`] with the hotspots' states.
pub fn write_session_with(
    path: &std::path::Path,
    scene: &str,
    measurements: &Measurements,
    hotspots: &SessionHotspotStates,
) -> Result<(), String> {
    write_whole_session(
        path,
        &Session {
            scene: scene.to_owned(),
            measurements: measurements.clone(),
            hotspot_states: hotspots.0.clone(),
            layout: None,
        },
    )
}

fn write_whole_session(path: &std::path::Path, session: &Session) -> Result<(), String> {
    let text = ron::ser::to_string_pretty(session, ron::ser::PrettyConfig::default())
        .map_err(|e| e.to_string())?;
    cupola_core::io::write_atomic(path, text.as_bytes()).map_err(|e| e.to_string())
}

/// The measurements of the session file at `path`; `Ok(None)` when there is none, an error
/// saying why when it cannot be read.
pub fn read_session(path: &std::path::Path) -> Result<Option<Measurements>, String> {
    read_session_with(path).map(|s| s.map(|s| s.0))
}

/// The measurements and hotspot states of the session file at `path`.
pub fn read_session_with(
    path: &std::path::Path,
) -> Result<Option<(Measurements, SessionHotspotStates)>, String> {
    read_whole_session(path)
        .map(|s| s.map(|s| (s.measurements, SessionHotspotStates(s.hotspot_states))))
}

fn read_whole_session(path: &std::path::Path) -> Result<Option<Session>, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => ron::from_str::<Session>(&text)
            .map(Some)
            .map_err(|e| e.to_string()),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e.to_string()),
    }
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
    mut hotspots: ResMut<SessionHotspotStates>,
    mut layout: ResMut<SessionLayout>,
    mut tool: ResMut<MeasureTool>,
    mut status: ResMut<MeasureStatus>,
) {
    tool.pending.clear();
    tool.plane = None;
    tool.level = None;
    let path = session_path(&dir.0, &scene.0.name);
    let found = read_whole_session(&path);
    *hotspots = match &found {
        Ok(Some(s)) => SessionHotspotStates(s.hotspot_states.clone()),
        _ => SessionHotspotStates::default(),
    };
    *layout = SessionLayout(found.as_ref().ok().and_then(|s| s.as_ref()?.layout.clone()));
    *list = match found.map(|f| f.map(|f| f.measurements)) {
        Ok(found) => found.unwrap_or_default(),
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
    };
}

fn save_session(
    scene: Option<Res<CurrentScene>>,
    dir: Res<SessionDir>,
    list: Res<Measurements>,
    hotspots: Res<SessionHotspotStates>,
    layout: Res<SessionLayout>,
    mut status: ResMut<MeasureStatus>,
) {
    let Some(scene) = scene else { return };
    if list.is_added() && hotspots.is_added() && layout.is_added() {
        return;
    }
    let path = session_path(&dir.0, &scene.0.name);
    let session = Session {
        scene: scene.0.name.clone(),
        measurements: list.clone(),
        hotspot_states: hotspots.0.clone(),
        layout: layout.0.clone(),
    };
    if let Err(e) = write_whole_session(&path, &session) {
        status.0 = format!("cannot save the session: {e}");
    }
}

/// Where a window's exports go: `<session folder>/<scene>-<what>`.
pub fn export_folder(
    session: Option<&SessionDir>,
    scene: Option<&CurrentScene>,
    what: &str,
) -> PathBuf {
    let base = session.map_or_else(session_dir, |d| d.0.clone());
    let name = scene.map_or("dome".to_string(), |s| {
        s.0.name.replace([' ', '/'], "_").to_lowercase()
    });
    base.join(format!("{name}-{what}"))
}
