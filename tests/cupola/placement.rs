//! Headless ECS tests of the window's placement: MinimalPlugins + the plugin, with a monitor
//! and a window spawned as winit would.

use bevy::prelude::*;
use bevy::window::{Monitor, PrimaryMonitor, PrimaryWindow, WindowPosition, WindowResized};
use cupola::placement::{WindowPlacementPlugin, fit_window, state_path};
use cupola::session::SessionDir;

fn placed(session: &std::path::Path, monitor: (u32, u32)) -> (App, Entity) {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, WindowPlacementPlugin))
        .insert_resource(SessionDir(session.to_owned()));
    app.world_mut().spawn((
        Monitor {
            name: Some("test".into()),
            physical_width: monitor.0,
            physical_height: monitor.1,
            physical_position: IVec2::ZERO,
            refresh_rate_millihertz: None,
            scale_factor: 1.0,
            video_modes: Vec::new(),
        },
        PrimaryMonitor,
    ));
    let window = app
        .world_mut()
        .spawn((
            Window {
                resolution: bevy::window::WindowResolution::new(1600, 900),
                ..default()
            },
            PrimaryWindow,
        ))
        .id();
    (app, window)
}

fn size(app: &App, window: Entity) -> Vec2 {
    let w = app.world().get::<Window>(window).unwrap();
    Vec2::new(w.resolution.width(), w.resolution.height())
}

#[test]
fn a_large_window_fits_a_small_screen_centred() {
    let (fitted, at) = fit_window(
        Vec2::new(1600.0, 900.0),
        UVec2::new(1280, 720),
        IVec2::ZERO,
        1.0,
    );
    assert!(fitted.x <= 1152.0 && fitted.y <= 648.0, "{fitted}");
    assert_eq!(
        at,
        IVec2::new(
            ((1280.0 - fitted.x) / 2.0) as i32,
            ((720.0 - fitted.y) / 2.0) as i32
        )
    );
    // On a large screen the window keeps the size it asked for; on a HiDPI one its logical
    // size is fitted to the logical screen.
    let (kept, _) = fit_window(
        Vec2::new(1600.0, 900.0),
        UVec2::new(2560, 1440),
        IVec2::ZERO,
        1.0,
    );
    assert_eq!(kept, Vec2::new(1600.0, 900.0));
    let (hidpi, _) = fit_window(
        Vec2::new(1600.0, 900.0),
        UVec2::new(2560, 1440),
        IVec2::ZERO,
        2.0,
    );
    assert!(hidpi.x <= 1152.0, "{hidpi}");
}

#[test]
fn the_window_opens_on_screen_and_where_it_was_left() {
    let dir = super::temp_dir("placement");
    let (mut app, window) = placed(dir.path(), (1280, 720));
    app.update();
    let first = size(&app, window);
    assert!(first.x <= 1152.0 && first.y <= 648.0, "{first}");
    assert!(matches!(
        app.world().get::<Window>(window).unwrap().position,
        WindowPosition::At(p) if p.x >= 0 && p.y >= 0
    ));
    // The user makes it smaller and moves it: it is saved.
    {
        let mut w = app.world_mut().get_mut::<Window>(window).unwrap();
        w.resolution.set(1000.0, 600.0);
        w.position = WindowPosition::At(IVec2::new(40, 30));
    }
    app.world_mut().write_message(WindowResized {
        window,
        width: 1000.0,
        height: 600.0,
    });
    app.update();
    let saved = std::fs::read_to_string(state_path(dir.path())).expect("window.ron");
    assert!(saved.contains("1000") && saved.contains("40"), "{saved}");
    // The next run opens it there.
    let (mut again, window) = placed(dir.path(), (1280, 720));
    again.update();
    assert_eq!(size(&again, window), Vec2::new(1000.0, 600.0));
    assert_eq!(
        again.world().get::<Window>(window).unwrap().position,
        WindowPosition::At(IVec2::new(40, 30))
    );
    // On a screen it no longer fits, it is fitted instead.
    let (mut small, window) = placed(dir.path(), (800, 600));
    small.update();
    let s = size(&small, window);
    assert!(s.x <= 720.0 && s.y <= 540.0, "{s}");
}
