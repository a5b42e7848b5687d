//! The docked workspace, headless: the first layout of each bundled scene, the tabs' requests,
//! and the layout kept in the scene's session and read back.

use super::root;
use bevy::prelude::*;
use bevy_egui::egui;
use cupola::scene::CurrentScene;
use cupola::session::SessionDir;
use cupola::ui::workspace::{
    CloseTab, Layout, ResetLayout, ShowTab, Tab, TabAreas, Workspace, WorkspacePlugin,
    offered_tabs, show_tab,
};

fn scene(name: &str) -> cupola_core::scene::SceneDef {
    cupola_core::scene::load(&root().join("scenes").join(name)).unwrap()
}

fn open(dir: &std::path::Path, scene: cupola_core::scene::SceneDef) -> App {
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .insert_resource(SessionDir(dir.to_owned()))
        .add_plugins((cupola::session::SessionPlugin, WorkspacePlugin))
        .insert_resource(CurrentScene(scene));
    app.update();
    app
}

fn layout(app: &App) -> Layout {
    app.world()
        .resource::<Workspace>()
        .layout
        .clone()
        .expect("a layout once a scene is open")
}

fn docked(layout: &Layout) -> Vec<Tab> {
    let mut tabs: Vec<Tab> = layout.dock.iter_all_tabs().map(|(_, t)| *t).collect();
    tabs.sort();
    tabs
}

#[test]
fn each_scene_opens_with_its_own_tabs_in_two_stacks_and_the_help_shown() {
    let hall = scene("neoria.ron");
    let first = Layout::first(&hall);
    assert_eq!(docked(&first), offered_tabs(&hall));
    assert!(docked(&first).contains(&Tab::Hotspots) && !docked(&first).contains(&Tab::Dome));
    // Two stacks: the hotspots in front above, the help below; nothing else shown.
    let shown: Vec<Tab> = Tab::ALL.into_iter().filter(|t| first.shows(*t)).collect();
    assert_eq!(shown, [Tab::Hotspots, Tab::Help]);
    let dome = scene("pisa_dome.ron");
    let first = Layout::first(&dome);
    assert!(!docked(&first).contains(&Tab::Hotspots));
    let shown: Vec<Tab> = Tab::ALL.into_iter().filter(|t| first.shows(*t)).collect();
    assert_eq!(shown, [Tab::Scene, Tab::Dome]);
    assert!(docked(&first).contains(&Tab::Development));
    // A layout kept for the hall, fitted to the dome: the hall's tabs gone, the dome's added.
    let fitted = Layout::first(&hall).fitted(&dome);
    assert_eq!(docked(&fitted), offered_tabs(&dome));
}

#[test]
fn tabs_asked_for_come_to_the_front_and_the_layout_is_kept_in_the_session() {
    let dir = super::temp_dir("workspace-session");
    let hall = scene("neoria.ron");
    let mut app = open(dir.path(), hall.clone());
    assert!(layout(&app).shows(Tab::Help));
    app.world_mut().write_message(ShowTab(Tab::Section));
    app.world_mut().write_message(CloseTab(Tab::Measure));
    app.update();
    let l = layout(&app);
    // Section joins the lower stack, in front of the help; Measure is gone.
    assert!(l.shows(Tab::Section) && !l.shows(Tab::Help) && l.shows(Tab::Hotspots));
    assert!(!docked(&l).contains(&Tab::Measure));
    assert_eq!(l.closed, [Tab::Measure]);
    app.update();
    app.update();
    let file = cupola::session::session_path(dir.path(), &hall.name);
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(
        text.contains("layout") && text.contains("Section"),
        "{text}"
    );
    // The scene opened again (a new run): the same layout, Measure still closed.
    let mut again = open(dir.path(), hall.clone());
    let l = layout(&again);
    assert!(l.shows(Tab::Section) && !docked(&l).contains(&Tab::Measure));
    // Asked for again, it is back; Reset gives the first layout.
    again.world_mut().write_message(ShowTab(Tab::Measure));
    again.update();
    assert!(layout(&again).shows(Tab::Measure) && layout(&again).closed.is_empty());
    again.world_mut().write_message(ResetLayout);
    again.update();
    let l = layout(&again);
    assert!(l.shows(Tab::Help) && l.shows(Tab::Hotspots));
    assert_eq!(docked(&l), offered_tabs(&hall));
}

#[test]
fn a_session_whose_layout_is_unreadable_opens_the_first_layout_and_keeps_its_measurements() {
    let dir = super::temp_dir("workspace-bad-layout");
    let hall = scene("neoria.ron");
    let file = cupola::session::session_path(dir.path(), &hall.name);
    let kept = cupola::measure::Measurements {
        next: 7,
        ..Default::default()
    };
    cupola::session::write_session(&file, &hall.name, &kept).unwrap();
    // A layout of another version: a field of the wrong type.
    let text = std::fs::read_to_string(&file).unwrap();
    assert!(text.contains("layout: None"), "{text}");
    let text = text.replace("layout: None", "layout: Some((width: Some(\"wide\")))");
    std::fs::write(&file, &text).unwrap();
    let app = open(dir.path(), hall.clone());
    let l = layout(&app);
    assert_eq!(docked(&l), offered_tabs(&hall));
    // The session itself was read: its measurements kept, nothing set aside.
    assert_eq!(
        app.world().resource::<cupola::measure::Measurements>().next,
        7
    );
    assert!(!file.with_extension("ron.unreadable").exists());
}

/// One frame of the workspace alone in a 1280 × 720 screen: the stacks on the right, a
/// button drawn in the Measure tab's place by `show_tab`, as a feature draws it. Returns
/// whether it was clicked and where it is.
fn frame_with_a_button(
    ctx: &egui::Context,
    layout: &mut Layout,
    events: Vec<egui::Event>,
) -> (bool, Option<egui::Rect>) {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(1280.0, 720.0),
        )),
        events,
        ..Default::default()
    };
    let mut seen = (false, None);
    let _ = ctx.run_ui(input, |root| {
        let mut areas = TabAreas::default();
        egui::Panel::right("workspace")
            .default_size(380.0)
            .show(root, |ui| {
                cupola::ui::workspace::dock(ui, layout, &mut areas, |_, ui| {
                    ui.label("drawn by the workspace");
                });
            });
        if let Some(r) = show_tab(root.ctx(), &areas, Tab::Measure, |ui| ui.button("Pick")) {
            seen = (r.clicked(), Some(r.rect));
        }
    });
    seen
}

#[test]
fn a_feature_s_tab_drawn_in_its_place_takes_the_clicks_and_a_hidden_one_draws_nothing() {
    let ctx = egui::Context::default();
    let mut layout = Layout::first(&scene("neoria.ron"));
    // Measure is behind Hotspots: nothing drawn.
    let (_, rect) = frame_with_a_button(&ctx, &mut layout, vec![]);
    assert!(rect.is_none());
    layout.show(Tab::Measure);
    let (_, rect) = frame_with_a_button(&ctx, &mut layout, vec![]);
    let rect = rect.expect("the Measure tab in front draws its button");
    // In the stack on the right, under its tab bar.
    assert!(rect.min.x > 1280.0 - 390.0 && rect.min.y > 20.0, "{rect:?}");
    let at = rect.center();
    let press = |pressed| egui::Event::PointerButton {
        pos: at,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    frame_with_a_button(&ctx, &mut layout, vec![egui::Event::PointerMoved(at)]);
    frame_with_a_button(&ctx, &mut layout, vec![press(true)]);
    let (clicked, _) = frame_with_a_button(&ctx, &mut layout, vec![press(false)]);
    assert!(clicked, "the click on the tab's button did not reach it");
}

#[test]
fn a_hotspot_flown_to_and_a_tool_chosen_bring_their_tabs_to_the_front() {
    let dir = super::temp_dir("workspace-fronts");
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .insert_resource(SessionDir(dir.path().to_owned()))
        .add_plugins((cupola::session::SessionPlugin, WorkspacePlugin))
        .add_message::<cupola::hotspots::FlyToHotspot>()
        // Their tabs' drawing runs in egui's pass, which a headless app never runs.
        .add_plugins((
            cupola::hotspots::window::HotspotWindowPlugin,
            cupola::measure::window::MeasureWindowPlugin,
        ))
        .insert_resource(CurrentScene(scene("neoria.ron")));
    app.update();
    app.world_mut().write_message(ShowTab(Tab::Scene));
    app.update();
    assert!(layout(&app).shows(Tab::Scene) && !layout(&app).shows(Tab::Hotspots));
    app.world_mut()
        .write_message(cupola::hotspots::FlyToHotspot(1));
    app.update();
    app.update();
    assert!(layout(&app).shows(Tab::Hotspots));
    // The measure tool stepped on (M): its tab comes to the front of the same stack.
    app.world_mut()
        .resource_mut::<cupola::measure::MeasureTool>()
        .mode = cupola::measure::ToolMode::Distance;
    app.update();
    app.update();
    assert!(layout(&app).shows(Tab::Measure) && !layout(&app).shows(Tab::Hotspots));
}
