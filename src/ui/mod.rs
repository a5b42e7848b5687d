//! The user interface: menu bar, status bar (loading, warnings, and every feature's
//! background job with its progress and Cancel), the docked [`workspace`] beside the 3D view
//! with the Scene tab (georeferenced camera coordinates, viewpoints) and the Help tab, and the
//! Open dialog; dropping a `.glb`/`.gltf`/`.ron` file on the window opens it.
//!
//! Built with egui (bevy_egui). The UI only reads state and sends messages
//! ([`OpenScene`], [`GoToViewpoint`], [`SetNavMode`]); it owns no behaviour a headless test
//! would need. It tells navigation when it holds the pointer or keyboard ([`PointerOverUi`]),
//! because bevy_egui does not report pointers over panels, and it tells the cameras where the
//! 3D view is between the panels ([`ViewRect`]).

use crate::navigation::{FrameScene, GoToViewpoint, NavCamera, NavMode, PointerOverUi, SetNavMode};
use crate::scene::{CurrentScene, OpenScene, SceneStatus};
use bevy::prelude::*;
use bevy_egui::{EguiContexts, EguiGlobalSettings, EguiPlugin, EguiPrimaryContextPass, egui};
use cupola_core::georef::format_mm;
use cupola_core::scene::SceneDef;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

pub mod widgets;
pub mod workspace;

use workspace::{CloseTab, ResetLayout, ShowTab, Tab, TabAreas, Workspace};

pub struct UiPlugin;

impl Plugin for UiPlugin {
    fn build(&self, app: &mut App) {
        app.add_plugins((EguiPlugin::default(), workspace::WorkspacePlugin))
            // The walkthrough camera gets the context explicitly (`PrimaryEguiContext` in
            // `walkthrough::run_walkthrough`).
            .insert_resource(EguiGlobalSettings {
                auto_create_primary_context: false,
                ..default()
            })
            .init_resource::<UiState>()
            .init_resource::<ViewRect>()
            .init_resource::<UiLayout>()
            // The status bar lists the features' jobs (see `tasks::JobBoard`).
            .add_message::<crate::tasks::CancelJob>()
            .add_systems(Update, (open_dropped_files, ui_shortcuts))
            .configure_sets(
                EguiPrimaryContextPass,
                (UiSystems::Panels, UiSystems::Windows).chain(),
            )
            .add_systems(EguiPrimaryContextPass, draw_ui.in_set(UiSystems::Panels));
    }
}

/// The order the UI is drawn in: the panels first (they set [`ViewRect`] and
/// [`TabAreas`]), then each feature's tab and its labels over the 3D view, each feature
/// scheduling its own.
#[derive(SystemSet, Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UiSystems {
    Panels,
    Windows,
}

/// The part of the window the 3D view has, between the panels, in logical pixels (`None`:
/// the whole window, as in a presentation). The cameras draw there.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct ViewRect(pub Option<egui::Rect>);

impl ViewRect {
    /// The view's rectangle as Bevy has rectangles, if the panels left one.
    pub fn area(&self) -> Option<Rect> {
        self.0
            .map(|r| Rect::new(r.min.x, r.min.y, r.max.x, r.max.y))
    }
}

/// Where the UI's parts were drawn in the last frame, logical pixels: the window, the 3D view,
/// and each panel (menu bar, status bar, each stack of tabs and each window by its title).
/// Written beside a `--screenshot`, for the tests that check nothing covers anything.
#[derive(Resource, Clone, Debug, Default, Serialize, Deserialize)]
pub struct UiLayout {
    pub window: [f32; 4],
    pub view: [f32; 4],
    pub panels: Vec<(String, [f32; 4])>,
}

impl UiLayout {
    /// A presentation's: no panels, the 3D view is the whole window.
    pub fn no_panels(window: egui::Rect) -> Self {
        UiLayout {
            window: corners(window),
            view: corners(window),
            panels: Vec::new(),
        }
    }
}

fn corners(r: egui::Rect) -> [f32; 4] {
    [r.min.x, r.min.y, r.max.x, r.max.y]
}

#[derive(Resource, Clone, Debug, Default)]
pub struct UiState {
    pub show_open: bool,
    pub open_path: String,
}

/// Every control, shown in the Help tab (and in the README).
pub const CONTROLS: &[(&str, &str)] = &[
    ("1 / 2 / 3, Tab", "Orbit / Walk / Fly mode; Tab cycles"),
    ("W A S D", "Move (orbit: move the target)"),
    ("E / Space, Q / C", "Up, down (fly and orbit)"),
    ("Shift", "Run / fly faster"),
    (
        "Left drag, arrow keys",
        "Look around (orbit: turn around the target)",
    ),
    ("Right or middle drag", "Pan (orbit)"),
    ("Mouse wheel", "Zoom (orbit)"),
    ("Page Down / Page Up", "Next / previous viewpoint"),
    ("Home", "Back to the spawn viewpoint"),
    ("F", "Frame the whole scene (orbit)"),
    ("M", "Next measuring tool (point, distance, area, …)"),
    (
        "Enter, Backspace, Esc",
        "Finish a path; drop its last point; drop all",
    ),
    ("L, Shift+L", "Next lighting preset; baked / real time"),
    ("Click", "Pick a point (with a measuring tool on)"),
    (
        "Ctrl+O, drop a file",
        "Open a scene (.ron), a model (.glb, .gltf, .obj, .ply) or a cloud (.las, .laz, .e57)",
    ),
    ("F1 or H", "Show or hide the help"),
    ("Page Down / Page Up (tour)", "Next / previous stop"),
    ("Esc (tour)", "Leave the tour"),
    ("Ctrl+Q", "Quit"),
];

fn open_dropped_files(
    mut drops: MessageReader<FileDragAndDrop>,
    mut open: MessageWriter<OpenScene>,
) {
    for d in drops.read() {
        if let FileDragAndDrop::DroppedFile { path_buf, .. } = d {
            open.write(OpenScene(path_buf.clone()));
        }
    }
}

fn ui_shortcuts(
    keys: Res<ButtonInput<KeyCode>>,
    over: Res<PointerOverUi>,
    mut state: ResMut<UiState>,
    workspace: Res<Workspace>,
    mut tabs: (MessageWriter<ShowTab>, MessageWriter<CloseTab>),
    mut exit: MessageWriter<AppExit>,
) {
    let ctrl = keys.any_pressed([KeyCode::ControlLeft, KeyCode::ControlRight]);
    if keys.just_pressed(KeyCode::F1)
        || (!over.keyboard && !ctrl && keys.just_pressed(KeyCode::KeyH))
    {
        if workspace
            .layout
            .as_ref()
            .is_some_and(|l| l.shows(Tab::Help))
        {
            tabs.1.write(CloseTab(Tab::Help));
        } else {
            tabs.0.write(ShowTab(Tab::Help));
        }
    }
    if ctrl && keys.just_pressed(KeyCode::KeyO) {
        state.show_open = true;
    }
    if ctrl && keys.just_pressed(KeyCode::KeyQ) {
        exit.write(AppExit::Success);
    }
    if keys.just_pressed(KeyCode::Escape) {
        state.show_open = false;
    }
}

/// Scene files and models a user is likely to want, for the Open dialog.
fn bundled_files() -> Vec<PathBuf> {
    let mut out = Vec::new();
    for dir in [
        PathBuf::from("scenes"),
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes"),
    ] {
        if let Ok(rd) = std::fs::read_dir(&dir) {
            let mut found: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|e| e == "ron"))
                .collect();
            found.sort();
            if !found.is_empty() {
                out = found;
                break;
            }
        }
    }
    out
}

/// What the panels change: messages to the other features (no state of theirs), and where
/// the 3D view and the pointer are for the features drawn after them.
#[derive(bevy::ecs::system::SystemParam)]
pub struct UiRequests<'w> {
    over: ResMut<'w, PointerOverUi>,
    view_rect: ResMut<'w, ViewRect>,
    open: MessageWriter<'w, OpenScene>,
    goto: MessageWriter<'w, GoToViewpoint>,
    modes: MessageWriter<'w, SetNavMode>,
    frame: MessageWriter<'w, FrameScene>,
    exit: MessageWriter<'w, AppExit>,
    jobs: Option<Res<'w, crate::tasks::JobBoard>>,
    cancel_job: MessageWriter<'w, crate::tasks::CancelJob>,
    workspace: ResMut<'w, Workspace>,
    areas: ResMut<'w, TabAreas>,
    layout: ResMut<'w, UiLayout>,
    show_tab: MessageWriter<'w, ShowTab>,
    close_tab: MessageWriter<'w, CloseTab>,
    reset_layout: MessageWriter<'w, ResetLayout>,
}

/// The menu bar, status bar and the workspace (the Scene and Help tabs drawn here, the
/// others' places recorded); the Open window. Sets [`ViewRect`], [`TabAreas`], [`UiLayout`]
/// and [`PointerOverUi`] for the features drawn after it.
fn draw_ui(
    mut contexts: EguiContexts,
    mut state: ResMut<UiState>,
    scene: Option<Res<CurrentScene>>,
    status: Res<SceneStatus>,
    cameras: Query<&NavCamera>,
    mut requests: UiRequests,
) -> Result {
    let ctx = contexts.ctx_mut()?.clone();
    let mut root = egui::Ui::new(
        ctx.clone(),
        egui::Id::new("cupola_root"),
        egui::UiBuilder::new()
            .layer_id(egui::LayerId::background())
            .max_rect(ctx.viewport_rect()),
    );
    let cam = cameras.iter().next();
    let scene = scene.as_deref().map(|s| &s.0);
    let menu = egui::Panel::top("menu").show(&mut root, |ui| {
        menu_bar(ui, &mut state, cam, scene, &mut requests)
    });
    let warnings = scene.map_or(&[][..], |s| &s.warnings[..]);
    let status = egui::Panel::bottom("status").show(&mut root, |ui| {
        ui.horizontal(|ui| {
            status_bar(ui, &status, warnings);
            let running = requests.jobs.as_ref().map(|j| j.running.clone());
            for (job, fraction) in running.unwrap_or_default() {
                ui.separator();
                ui.label(job);
                if crate::ui::widgets::progress_with_cancel(ui, fraction, 120.0) {
                    requests.cancel_job.write(crate::tasks::CancelJob(job));
                }
            }
        });
    });
    let mut panels = vec![
        ("menu".to_owned(), menu.response.rect),
        ("status".to_owned(), status.response.rect),
    ];
    requests.areas.0.clear();
    let window = ctx.viewport_rect();
    let mut workspace = std::mem::take(&mut *requests.workspace);
    if let Some(layout) = workspace.layout.as_mut() {
        panels.extend(dock_panel(
            &mut root,
            &ctx,
            layout,
            scene,
            cam,
            &mut requests,
        ));
    }
    *requests.workspace = workspace;
    let free = root.available_rect_before_wrap();
    requests.view_rect.0 = Some(free);
    if let Some((path, rect)) = open_window(&ctx, &mut state) {
        panels.push(("Open".to_owned(), rect));
        if let Some(path) = path {
            requests.open.write(OpenScene(path));
        }
    }
    *requests.layout = UiLayout {
        window: corners(window),
        view: corners(free),
        panels: panels.into_iter().map(|(n, r)| (n, corners(r))).collect(),
    };
    requests.over.pointer = ctx.egui_wants_pointer_input()
        || ctx.is_pointer_over_egui()
        || ctx.pointer_latest_pos().is_some_and(|p| !free.contains(p));
    requests.over.keyboard = ctx.egui_wants_keyboard_input();
    Ok(())
}

/// The workspace's panel on the right: its stacks of tabs, the Scene and Help tabs drawn, the
/// others' places recorded in [`TabAreas`]; floating tabs as windows. The stacks' rectangles,
/// for [`UiLayout`].
fn dock_panel(
    root: &mut egui::Ui,
    ctx: &egui::Context,
    layout: &mut workspace::Layout,
    scene: Option<&SceneDef>,
    cam: Option<&NavCamera>,
    requests: &mut UiRequests,
) -> Vec<(String, egui::Rect)> {
    let window = ctx.viewport_rect();
    let width = layout
        .width
        .unwrap_or_else(|| workspace::first_width(window.width()));
    let frame = egui::Frame::side_top_panel(root.style()).inner_margin(0.0);
    // One panel per scene, so that egui's memory of a width does not carry over to a scene
    // whose session kept another.
    let id = egui::Id::new(("workspace", scene.map(|s| s.name.as_str())));
    let panel = egui::Panel::right(id)
        .default_size(width)
        .size_range(220.0..=(0.7 * window.width()).max(220.0))
        .resizable(true)
        .frame(frame)
        .show(root, |ui| {
            let (goto, modes) = (&mut requests.goto, &mut requests.modes);
            workspace::dock(
                ui,
                layout,
                &mut requests.areas,
                |tab, ui: &mut egui::Ui| match tab {
                    Tab::Help => help_tab(ui),
                    _ => scene_tab(ui, ctx, scene, cam, goto, modes),
                },
            )
        });
    for tab in panel.inner {
        if !layout.closed.contains(&tab) {
            layout.closed.push(tab);
        }
    }
    // Kept once the user has moved the edge; until then it follows the window's size.
    let drawn = panel.response.rect.width();
    if (drawn - width).abs() > 0.5 {
        layout.width = Some(drawn);
    }
    workspace::stacks(layout)
}

fn menu_bar(
    ui: &mut egui::Ui,
    state: &mut UiState,
    cam: Option<&NavCamera>,
    scene: Option<&SceneDef>,
    requests: &mut UiRequests,
) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            if ui.button("Open…  (Ctrl+O)").clicked() {
                state.show_open = true;
            }
            if ui.button("Quit  (Ctrl+Q)").clicked() {
                requests.exit.write(AppExit::Success);
            }
        });
        ui.menu_button("View", |ui| {
            for m in NavMode::ALL {
                if ui
                    .selectable_label(cam.is_some_and(|c| c.mode == m), m.label())
                    .clicked()
                {
                    requests.modes.write(SetNavMode(m));
                }
            }
            ui.separator();
            if ui.button("Frame all  (F)").clicked() {
                requests.frame.write(FrameScene);
            }
            if ui.button("Help  (F1)").clicked() {
                requests.show_tab.write(ShowTab(Tab::Help));
            }
            ui.separator();
            ui.menu_button("Panels", |ui| panels_menu(ui, scene, requests));
        });
        if let Some(scene) = scene {
            ui.menu_button("Viewpoints", |ui| {
                for v in &scene.viewpoints {
                    if ui.button(&v.name).clicked() {
                        requests.goto.write(GoToViewpoint(v.name.clone()));
                    }
                }
                if scene.viewpoints.is_empty() {
                    ui.weak("This scene has no viewpoints");
                }
            });
        }
    });
}

/// Each tab the scene offers, ticked where it is docked (a click docks or closes it), and
/// the first layout back.
fn panels_menu(ui: &mut egui::Ui, scene: Option<&SceneDef>, requests: &mut UiRequests) {
    let Some(scene) = scene else {
        ui.weak("No scene open");
        return;
    };
    for tab in workspace::offered_tabs(scene) {
        let docked = requests
            .workspace
            .layout
            .as_ref()
            .is_some_and(|l| l.dock.find_tab(&tab).is_some());
        let mut ticked = docked;
        if ui.checkbox(&mut ticked, tab.title()).changed() {
            if ticked {
                requests.show_tab.write(ShowTab(tab));
            } else {
                requests.close_tab.write(CloseTab(tab));
            }
        }
    }
    ui.separator();
    if ui
        .button("Reset layout")
        .on_hover_text("Every panel back where it was on the first run")
        .clicked()
    {
        requests.reset_layout.write(ResetLayout);
    }
}

/// Where loading stands, and what it warned of (the first warning in full, the rest counted).
fn status_bar(ui: &mut egui::Ui, status: &SceneStatus, warnings: &[String]) {
    ui.horizontal(|ui| {
        let text = match status {
            SceneStatus::Empty => "No scene".to_owned(),
            SceneStatus::Loading { ready, total } => format!("Loading models… {ready}/{total}"),
            SceneStatus::BuildingCollision => "Preparing collision geometry…".to_owned(),
            SceneStatus::Ready {
                triangles,
                points: 0,
            } => format!("Ready · {triangles} triangles"),
            SceneStatus::Ready {
                triangles: 0,
                points,
            } => format!("Ready · {points} points"),
            SceneStatus::Ready { triangles, points } => {
                format!("Ready · {triangles} triangles, {points} points")
            }
            SceneStatus::Failed(e) => format!("Error: {e}"),
        };
        if matches!(status, SceneStatus::Failed(_)) {
            ui.colored_label(egui::Color32::from_rgb(230, 90, 80), text);
        } else {
            ui.label(text);
        }
        if let Some(first) = warnings.first() {
            let more = match warnings.len() {
                1 => String::new(),
                n => format!(" (and {} more)", n - 1),
            };
            ui.colored_label(
                egui::Color32::from_rgb(230, 180, 60),
                format!("· warning: {first}{more}"),
            )
            .on_hover_text(warnings.join("\n"));
        }
    });
}

/// The Scene tab: the scene, its CRS, the camera's position in it (to the millimetre, with
/// Copy), the navigation mode and the viewpoints.
fn scene_tab(
    ui: &mut egui::Ui,
    ctx: &egui::Context,
    scene: Option<&SceneDef>,
    cam: Option<&NavCamera>,
    goto: &mut MessageWriter<GoToViewpoint>,
    modes: &mut MessageWriter<SetNavMode>,
) {
    let Some(def) = scene else {
        ui.label("No scene open");
        return;
    };
    ui.heading(&def.name);
    ui.label(egui::RichText::new(&def.georeference.crs).weak());
    ui.separator();
    if let Some(cam) = cam {
        ui.strong("Camera position");
        let p = def.georeference.to_crs(cam.eye);
        egui::Grid::new("camera_grid")
            .num_columns(2)
            .show(ui, |ui| {
                for (axis, v) in [("E", p.e), ("N", p.n), ("H", p.h)] {
                    ui.label(axis);
                    ui.monospace(format!("{} m", format_mm(v)));
                    ui.end_row();
                }
            });
        if ui.button("Copy coordinates").clicked() {
            ctx.copy_text(format!(
                "{}\t{}\t{}",
                format_mm(p.e),
                format_mm(p.n),
                format_mm(p.h)
            ));
        }
        ui.separator();
        ui.horizontal(|ui| {
            ui.label("Mode:");
            for m in NavMode::ALL {
                if ui.selectable_label(cam.mode == m, m.label()).clicked() {
                    modes.write(SetNavMode(m));
                }
            }
        });
    }
    ui.separator();
    ui.strong("Viewpoints");
    for v in &def.viewpoints {
        if ui.button(&v.name).clicked() {
            goto.write(GoToViewpoint(v.name.clone()));
        }
    }
    ui.separator();
    ui.small(format!(
        "Local origin: E {} N {} H {}",
        format_mm(def.georeference.origin.e),
        format_mm(def.georeference.origin.n),
        format_mm(def.georeference.origin.h)
    ));
    ui.small("F1: help");
}

/// The Help tab: every control, the keys above what they do (the tab may be narrow).
fn help_tab(ui: &mut egui::Ui) {
    for (k, what) in CONTROLS {
        ui.add(egui::Label::new(egui::RichText::new(*k).monospace().strong()).wrap());
        ui.indent(k, |ui| ui.add(egui::Label::new(*what).wrap()));
    }
}

/// The Open dialog, where it is drawn, and the file chosen, if any (the dialog then closes).
fn open_window(ctx: &egui::Context, state: &mut UiState) -> Option<(Option<PathBuf>, egui::Rect)> {
    let mut show_open = state.show_open;
    let mut chosen: Option<PathBuf> = None;
    let shown = egui::Window::new("Open")
        .open(&mut show_open)
        .collapsible(false)
        .show(ctx, |ui| {
            ui.label(
                "A scene (.ron), a model (.glb, .gltf, .obj, .ply) or a point cloud \
                 (.las, .laz, .e57):",
            );
            let edit = ui.text_edit_singleline(&mut state.open_path);
            let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui.button("Open").clicked() || enter) && !state.open_path.trim().is_empty() {
                chosen = Some(PathBuf::from(state.open_path.trim()));
            }
            let files = bundled_files();
            if !files.is_empty() {
                ui.separator();
                ui.label("Bundled scenes:");
                for f in files {
                    if ui.button(f.display().to_string()).clicked() {
                        chosen = Some(f);
                    }
                }
            }
            ui.separator();
            ui.weak("You can also drop a file on the window.");
        });
    if chosen.is_some() {
        show_open = false;
    }
    state.show_open = show_open;
    shown.map(|r| (chosen, r.response.rect))
}
