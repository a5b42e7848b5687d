//! Where the walkthrough's window opens: within the screen it is on, at the size and place the
//! user last left it.
//!
//! On the first frames that know the primary monitor, [`WindowPlacementPlugin`] restores the
//! size and position saved in `window.ron` under the session folder, if they still fit that
//! monitor, and otherwise fits the window inside it ([`fit_window`]: at most nine tenths of
//! its width and height, centred), so a 1600 × 900 window never spills off a 1280 × 720
//! screen. Each resize or move is saved (atomically, at most twice a second).
//!
//! Limits: the OS's work area (taskbars, docks) is not known through winit, so the margin is
//! a fixed share of the monitor; a size asked for on the command line (`--size`) is taken as
//! it is and neither fitted nor saved.

use crate::session::SessionDir;
use bevy::prelude::*;
use bevy::window::{
    Monitor, PrimaryMonitor, PrimaryWindow, WindowMoved, WindowPosition, WindowResized,
};
use serde::{Deserialize, Serialize};

pub struct WindowPlacementPlugin;

impl Plugin for WindowPlacementPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Placement>()
            .add_message::<WindowResized>()
            .add_message::<WindowMoved>()
            .add_systems(Update, (place_window, remember_window).chain());
    }
}

/// The window's last size (logical pixels) and position (physical pixels), as saved.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindowState {
    pub size: (f32, f32),
    pub position: Option<(i32, i32)>,
}

/// Where the plugin stands: placed yet, and what to save.
#[derive(Resource, Default)]
pub struct Placement {
    placed: bool,
    pending: Option<WindowState>,
    last_save: Option<std::time::Instant>,
}

/// The file the window's state is kept in.
pub fn state_path(dir: &std::path::Path) -> std::path::PathBuf {
    dir.join("window.ron")
}

/// The size and position of a window asked to be `wanted` (logical pixels) on a monitor of
/// `monitor` physical pixels at `origin` with `scale` physical pixels per logical one: the
/// size within nine tenths of the monitor each way, centred on it.
pub fn fit_window(wanted: Vec2, monitor: UVec2, origin: IVec2, scale: f32) -> (Vec2, IVec2) {
    let logical = monitor.as_vec2() / scale.max(0.1);
    let size = wanted
        .min(logical * 0.9)
        .max(Vec2::new(320.0, 240.0).min(logical));
    let physical = (size * scale).as_ivec2();
    let position = origin + (monitor.as_ivec2() - physical) / 2;
    (size, position)
}

/// Whether a saved state lies within the monitor.
fn fits(state: &WindowState, monitor: UVec2, origin: IVec2, scale: f32) -> bool {
    let size = Vec2::new(state.size.0, state.size.1) * scale;
    let Some((x, y)) = state.position else {
        return size.x <= monitor.x as f32 && size.y <= monitor.y as f32;
    };
    let (min, max) = (origin, origin + monitor.as_ivec2());
    x >= min.x && y >= min.y && x + size.x as i32 <= max.x && y + size.y as i32 <= max.y
}

/// Once the primary monitor is known: the saved state if it fits, else the window fitted.
fn place_window(
    mut placement: ResMut<Placement>,
    dir: Option<Res<SessionDir>>,
    monitors: Query<&Monitor, With<PrimaryMonitor>>,
    mut windows: Query<&mut Window, With<PrimaryWindow>>,
) {
    if placement.placed {
        return;
    }
    let (Ok(monitor), Ok(mut window)) = (monitors.single(), windows.single_mut()) else {
        return;
    };
    placement.placed = true;
    let (size, origin, scale) = (
        monitor.physical_size(),
        monitor.physical_position,
        monitor.scale_factor as f32,
    );
    let saved = dir
        .and_then(|d| std::fs::read_to_string(state_path(&d.0)).ok())
        .and_then(|t| ron::from_str::<WindowState>(&t).ok())
        .filter(|s| fits(s, size, origin, scale));
    match saved {
        Some(s) => {
            window.resolution.set(s.size.0, s.size.1);
            if let Some((x, y)) = s.position {
                window.position = WindowPosition::At(IVec2::new(x, y));
            }
        }
        None => {
            let wanted = Vec2::new(window.resolution.width(), window.resolution.height());
            let (fitted, at) = fit_window(wanted, size, origin, scale);
            if fitted != wanted {
                window.resolution.set(fitted.x, fitted.y);
            }
            window.position = WindowPosition::At(at);
        }
    }
}

/// Each resize or move of the primary window is kept, and saved at most twice a second.
fn remember_window(
    mut placement: ResMut<Placement>,
    dir: Option<Res<SessionDir>>,
    mut resized: MessageReader<WindowResized>,
    mut moved: MessageReader<WindowMoved>,
    windows: Query<(Entity, &Window), With<PrimaryWindow>>,
) {
    let Ok((primary, window)) = windows.single() else {
        return;
    };
    let changed =
        resized.read().any(|r| r.window == primary) | moved.read().any(|m| m.window == primary);
    if changed && placement.placed {
        placement.pending = Some(WindowState {
            size: (window.resolution.width(), window.resolution.height()),
            position: match window.position {
                WindowPosition::At(p) => Some((p.x, p.y)),
                _ => None,
            },
        });
    }
    let due = placement
        .last_save
        .is_none_or(|t| t.elapsed() > std::time::Duration::from_millis(500));
    let (Some(state), Some(dir), true) = (placement.pending, dir, due) else {
        return;
    };
    if let Ok(text) = ron::to_string(&state) {
        // A failed save only loses the window's place; the next change tries again.
        let _ = cupola_core::io::write_atomic(&state_path(&dir.0), text.as_bytes());
    }
    placement.pending = None;
    placement.last_save = Some(std::time::Instant::now());
}
