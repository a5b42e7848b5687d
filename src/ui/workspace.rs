//! The workspace: every feature's panel docked as a tab beside the 3D view, so that nothing
//! covers the view or another panel unless the user drags a tab out to float it.
//!
//! Tabs ([`Tab`]): Scene (the camera's coordinates, the viewpoints), Hotspots, Measure,
//! Survey, Lighting, Section, Dome, Development and Help, in two stacks in a panel on the
//! right (egui_dock): a tab is dragged to another stack, split beside one, floated as a window
//! or closed; the View menu's *Panels* brings back a closed one and *Reset layout* the first.
//! A scene is offered the tabs it has something for ([`offered_tabs`]: Dome where it names a
//! dome); a feature asks for its tab with [`ShowTab`] (the command line's `--plan`,
//! `--develop`, `--reconstruct`), F1 shows or closes Help.
//!
//! The workspace only lays the tabs out. Each frame the UI's panel pass records where each
//! tab shown has its body ([`TabAreas`]), and each feature draws its own tab there with
//! [`show_tab`] in [`UiSystems::Windows`](super::UiSystems): the UI knows no feature's state.
//! The layout (stacks, tabs, floating windows, the panel's width, the tabs closed) is kept in
//! the scene's session ([`crate::session::SessionLayout`]) when it changes, and read back when
//! the scene opens again.
//!
//! Limits: a floating window is the user's choice and may cover the view; a tab hidden behind
//! another in its stack draws nothing (and costs nothing) until it is chosen.

use cupola_core::scene::SceneDef;
use egui_dock::{DockState, NodeIndex};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

use bevy::prelude::*;
use bevy_egui::egui;

/// A panel of the workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Tab {
    Scene,
    Hotspots,
    Measure,
    Survey,
    Lighting,
    Section,
    Dome,
    Development,
    Help,
}

impl Tab {
    pub const ALL: [Tab; 9] = [
        Tab::Scene,
        Tab::Hotspots,
        Tab::Measure,
        Tab::Survey,
        Tab::Lighting,
        Tab::Section,
        Tab::Dome,
        Tab::Development,
        Tab::Help,
    ];

    pub fn title(self) -> &'static str {
        match self {
            Tab::Scene => "Scene",
            Tab::Hotspots => "Hotspots",
            Tab::Measure => "Measure",
            Tab::Survey => "Survey",
            Tab::Lighting => "Lighting",
            Tab::Section => "Section",
            Tab::Dome => "Dome",
            Tab::Development => "Development",
            Tab::Help => "Help",
        }
    }

    /// In the lower stack of the first layout: the drawings, the dome's work and the help,
    /// which want height; the upper holds what is read and clicked while walking.
    fn lower(self) -> bool {
        matches!(
            self,
            Tab::Section | Tab::Dome | Tab::Development | Tab::Help
        )
    }
}

/// The tabs a scene has something for, in their order.
pub fn offered_tabs(scene: &SceneDef) -> Vec<Tab> {
    Tab::ALL
        .into_iter()
        .filter(|t| match t {
            Tab::Hotspots => !scene.hotspots.is_empty(),
            Tab::Survey => scene.survey.is_some(),
            Tab::Lighting => scene.lighting.is_some(),
            Tab::Dome => scene.dome.is_some(),
            Tab::Development => scene.dome.is_some() || scene.develop.is_some(),
            Tab::Scene | Tab::Measure | Tab::Section | Tab::Help => true,
        })
        .collect()
}

/// The panel's width on a first run, in logical pixels, for a window `width` wide: enough for
/// the Survey table and the Development's viewer, and the 3D view keeps two thirds.
pub fn first_width(width: f32) -> f32 {
    (0.3 * width).clamp(300.0, 560.0)
}

/// How the workspace is laid out: what the session keeps.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Layout {
    /// The docked panel's width, logical pixels (`None`: [`first_width`] of the window).
    pub width: Option<f32>,
    pub dock: DockState<Tab>,
    /// Tabs the user closed: not brought back when the scene opens again.
    #[serde(default)]
    pub closed: Vec<Tab>,
}

impl Layout {
    /// The first layout for `scene`: its tabs in two stacks, Hotspots (else Scene) shown above
    /// and Dome (else Help) below.
    pub fn first(scene: &SceneDef) -> Layout {
        let tabs = offered_tabs(scene);
        let (lower, upper): (Vec<Tab>, Vec<Tab>) = tabs.iter().partition(|t| t.lower());
        let mut dock = DockState::new(upper.clone());
        dock.main_surface_mut()
            .split_below(NodeIndex::root(), 0.5, lower.clone());
        let pick = |stack: &[Tab], first: Tab, then: Tab| {
            stack
                .iter()
                .position(|t| *t == first)
                .or_else(|| stack.iter().position(|t| *t == then))
                .unwrap_or(0)
        };
        let _ = dock.main_surface_mut().set_active_tab(
            NodeIndex::root().left(),
            pick(&upper, Tab::Hotspots, Tab::Scene),
        );
        let _ = dock.main_surface_mut().set_active_tab(
            NodeIndex::root().right(),
            pick(&lower, Tab::Dome, Tab::Help),
        );
        Layout {
            width: None,
            dock,
            closed: Vec::new(),
        }
    }

    /// A kept layout fitted to `scene`: tabs it does not offer left out, those it offers and
    /// the user did not close added to their stack.
    pub fn fitted(mut self, scene: &SceneDef) -> Layout {
        let offered = offered_tabs(scene);
        self.dock.retain_tabs(|t| offered.contains(t));
        self.closed.retain(|t| offered.contains(t));
        for t in offered {
            if self.dock.find_tab(&t).is_none() && !self.closed.contains(&t) {
                self.add(t);
            }
        }
        self
    }

    /// Whether `tab` is shown: the chosen tab of its stack or window.
    pub fn shows(&self, tab: Tab) -> bool {
        self.dock.iter_surfaces().any(|s| {
            s.iter_nodes().any(|n| {
                n.get_leaf()
                    .is_some_and(|l| l.tabs.get(l.active.0) == Some(&tab))
            })
        })
    }

    /// Brings `tab` to the front of its stack, adding it if it is not docked.
    pub fn show(&mut self, tab: Tab) {
        self.closed.retain(|t| *t != tab);
        if self.dock.find_tab(&tab).is_none() {
            self.add(tab);
        }
        if let Some(path) = self.dock.find_tab(&tab) {
            let _ = self.dock.set_active_tab(path);
            self.dock.set_focused_node_and_surface(path.node_path());
        }
    }

    /// Takes `tab` out, until asked for again.
    pub fn close(&mut self, tab: Tab) {
        if let Some(path) = self.dock.find_tab(&tab) {
            self.dock.remove_tab(path);
        }
        if !self.closed.contains(&tab) {
            self.closed.push(tab);
        }
    }

    /// Docks `tab` in the stack it belongs to: the last leaf for a lower tab, else the first.
    fn add(&mut self, tab: Tab) {
        let leaves: Vec<NodeIndex> = self
            .dock
            .main_surface()
            .iter()
            .enumerate()
            .filter(|(_, n)| n.is_leaf())
            .map(|(i, _)| NodeIndex(i))
            .collect();
        let target = if tab.lower() {
            leaves.last()
        } else {
            leaves.first()
        };
        match target {
            Some(&node) => {
                if let Ok(leaf) = self.dock.main_surface_mut().leaf_mut(node) {
                    leaf.append_tab(tab);
                }
            }
            None => self.dock.push_to_first_leaf(tab),
        }
    }
}

/// The workspace's layout, for the scene open.
#[derive(Resource, Clone, Debug, Default)]
pub struct Workspace {
    pub layout: Option<Layout>,
    /// Changed by a request or a scene opened: to be compared with the session's at once,
    /// not at the next look.
    asked: bool,
}

/// Brings a tab to the front of its stack (docking it if it was closed).
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShowTab(pub Tab);

/// Closes a tab.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct CloseTab(pub Tab);

/// Back to the first layout of the scene.
#[derive(Message, Clone, Copy, Debug, PartialEq, Eq)]
pub struct ResetLayout;

/// Where a tab's body is this frame: its rectangle, what of it shows, and the layer (the
/// panel's, or a floating window's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TabArea {
    pub rect: egui::Rect,
    pub clip: egui::Rect,
    pub layer: egui::LayerId,
}

/// The tabs shown this frame and where, filled by the UI's panel pass.
#[derive(Resource, Clone, Debug, Default)]
pub struct TabAreas(pub HashMap<Tab, TabArea>);

/// Draws `tab` where the workspace shows it this frame, scrolling when it is larger than its
/// place (text wraps first); nothing (and `None`) when it is not shown.
pub fn show_tab<R>(
    ctx: &egui::Context,
    areas: &TabAreas,
    tab: Tab,
    add: impl FnOnce(&mut egui::Ui) -> R,
) -> Option<R> {
    let area = areas.0.get(&tab)?;
    // Laid out within what shows of the tab's body, so that text wraps where it is cut.
    let mut ui = egui::Ui::new(
        ctx.clone(),
        egui::Id::new(("cupola_tab", tab)),
        egui::UiBuilder::new()
            .layer_id(area.layer)
            .max_rect(area.rect.intersect(area.clip)),
    );
    ui.set_clip_rect(area.clip);
    Some(
        egui::ScrollArea::both()
            .id_salt(("cupola_tab_scroll", tab))
            .auto_shrink(false)
            .show(&mut ui, add)
            .inner,
    )
}

/// How often a layout changed by hand is compared with the session's.
const LOOK_SECS: f32 = 0.5;

/// Lays the workspace out for each scene opened, takes the tabs' requests and keeps the
/// layout in the session.
pub struct WorkspacePlugin;

impl Plugin for WorkspacePlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Workspace>()
            .init_resource::<TabAreas>()
            .init_resource::<crate::session::SessionLayout>()
            .add_message::<ShowTab>()
            .add_message::<CloseTab>()
            .add_message::<ResetLayout>()
            .add_systems(
                Update,
                (
                    arrange_for_scene
                        .run_if(resource_exists_and_changed::<crate::scene::CurrentScene>)
                        .after(crate::session::SessionSystems::Restore),
                    take_requests,
                    keep_in_session,
                )
                    .chain(),
            );
    }
}

/// The session's layout of the scene just opened, fitted to it, else its first layout.
fn arrange_for_scene(
    scene: Res<crate::scene::CurrentScene>,
    kept: Res<crate::session::SessionLayout>,
    mut workspace: ResMut<Workspace>,
) {
    // A layout this version cannot read (another egui_dock's) gives the first one.
    let kept = kept.0.as_ref().and_then(|v| v.into_rust::<Layout>().ok());
    workspace.layout = Some(match kept {
        Some(layout) => layout.fitted(&scene.0),
        None => Layout::first(&scene.0),
    });
    workspace.asked = true;
}

fn take_requests(
    mut show: MessageReader<ShowTab>,
    mut close: MessageReader<CloseTab>,
    mut reset: MessageReader<ResetLayout>,
    scene: Option<Res<crate::scene::CurrentScene>>,
    mut workspace: ResMut<Workspace>,
) {
    if reset.read().count() > 0
        && let Some(scene) = &scene
    {
        let width = workspace.layout.as_ref().and_then(|l| l.width);
        workspace.layout = Some(Layout {
            width,
            ..Layout::first(&scene.0)
        });
    }
    let Some(layout) = workspace.layout.as_mut() else {
        show.clear();
        close.clear();
        return;
    };
    let mut asked = false;
    for CloseTab(t) in close.read() {
        layout.close(*t);
        asked = true;
    }
    for ShowTab(t) in show.read() {
        layout.show(*t);
        asked = true;
    }
    workspace.asked |= asked;
}

/// Hands a changed layout to the session: at once after a request, else a few times a second
/// once the pointer is released (a drag of the panel's edge is not a change per frame, and the
/// layout is not compared every frame).
fn keep_in_session(
    mut workspace: ResMut<Workspace>,
    mut kept: ResMut<crate::session::SessionLayout>,
    mouse: Option<Res<ButtonInput<MouseButton>>>,
    time: Res<Time<Real>>,
    (mut last, mut since): (Local<String>, Local<f32>),
) {
    *since += time.delta_secs();
    if mouse.is_some_and(|m| m.get_pressed().next().is_some())
        || (!workspace.asked && *since < LOOK_SECS)
    {
        return;
    }
    *since = 0.0;
    workspace.bypass_change_detection().asked = false;
    let Some(layout) = &workspace.layout else {
        return;
    };
    // Compared as text: egui_dock's state has no equality; it is a few hundred bytes.
    let Ok(text) = ron::to_string(layout) else {
        return;
    };
    if *last != text {
        let first = last.is_empty();
        // The layout as the scene opened is the session's already, or the first one.
        if (!first || kept.0.is_some())
            && let Ok(value) = ron::value::RawValue::from_boxed_ron(text.clone().into())
        {
            kept.0 = Some(value);
        }
        *last = text;
    }
}

/// The panel's tabs drawn by egui_dock: the tab bar, and for each tab shown its place in
/// [`TabAreas`] (the UI's own tabs, Scene and Help, drawn by `draw`).
struct Viewer<'a, F: FnMut(Tab, &mut egui::Ui)> {
    areas: &'a mut TabAreas,
    draw: F,
    /// The tabs the user closed this frame (from a tab's context menu), for [`Layout::closed`].
    closed: Vec<Tab>,
}

impl<F: FnMut(Tab, &mut egui::Ui)> egui_dock::TabViewer for Viewer<'_, F> {
    type Tab = Tab;

    fn id(&mut self, tab: &mut Tab) -> egui::Id {
        egui::Id::new(("cupola_dock_tab", *tab))
    }

    fn title(&mut self, tab: &mut Tab) -> egui::WidgetText {
        tab.title().into()
    }

    fn ui(&mut self, ui: &mut egui::Ui, tab: &mut Tab) {
        match tab {
            Tab::Scene | Tab::Help => (self.draw)(*tab, ui),
            _ => {
                self.areas.0.insert(
                    *tab,
                    TabArea {
                        rect: ui.max_rect(),
                        clip: ui.clip_rect(),
                        layer: ui.layer_id(),
                    },
                );
            }
        }
    }

    fn on_close(&mut self, tab: &mut Tab) -> egui_dock::tab_viewer::OnCloseResponse {
        self.closed.push(*tab);
        egui_dock::tab_viewer::OnCloseResponse::Close
    }

    fn scroll_bars(&self, tab: &Tab) -> [bool; 2] {
        // The features' tabs scroll in `show_tab`.
        [false, matches!(tab, Tab::Scene | Tab::Help)]
    }
}

/// Draws the workspace's stacks in `ui` (floating tabs as windows), the UI's own tabs by
/// `draw`, the others' places recorded in `areas`; the tabs the user closed.
pub fn dock(
    ui: &mut egui::Ui,
    layout: &mut Layout,
    areas: &mut TabAreas,
    draw: impl FnMut(Tab, &mut egui::Ui),
) -> Vec<Tab> {
    let style = egui_dock::Style::from_egui(ui.style().as_ref());
    let mut viewer = Viewer {
        areas,
        draw,
        closed: Vec::new(),
    };
    egui_dock::DockArea::new(&mut layout.dock)
        .id(egui::Id::new("cupola_workspace"))
        .style(style)
        .window_bounds(ui.ctx().viewport_rect())
        // Closed from a tab's context menu or the View menu's Panels: the tab bar keeps room
        // for more tabs.
        .show_close_buttons(false)
        .show_leaf_collapse_buttons(false)
        .show_leaf_close_all_buttons(false)
        .show_inside(ui, &mut viewer);
    viewer.closed
}

/// The stacks, docked or floating, each by the tab it shows, with their rectangles (tab bar
/// and body) as last drawn.
pub fn stacks(layout: &Layout) -> Vec<(String, egui::Rect)> {
    layout
        .dock
        .iter_surfaces()
        .flat_map(|s| s.iter_nodes())
        .filter_map(|n| n.get_leaf())
        .map(|leaf| {
            let name = leaf.tabs.get(leaf.active.0).map_or("", |t| t.title());
            (name.to_owned(), leaf.rect)
        })
        .collect()
}
