//! Headless ECS tests of the hotspot plugin: MinimalPlugins + assets + the plugin (with
//! navigation for the glide, the measure plugin for the session), over node entities named as
//! the hall's glTF nodes are.

use super::{root, temp_dir};
use bevy::camera::visibility::RenderLayers;
use bevy::prelude::*;
use bevy::time::TimeUpdateStrategy;
use cupola::hotspots::compare::{
    self, Compare, CompareCamera, CompareCopy, CompareLayout, Comparison, EndCompare, StartCompare,
};
use cupola::hotspots::deviation::{Deviations, ShowDeviation};
use cupola::hotspots::markers::MARKER_RADIUS_PX;
use cupola::hotspots::{AllStates, ChooseState, FlyToHotspot, HotspotPlugin, HotspotStates};
use cupola::navigation::{NavCamera, NavMode, NavigationPlugin, TRANSITION_SECS};
use cupola::scene::{CollisionWorld, CurrentScene, SceneStatus};
use cupola::session::SessionDir;
use std::collections::BTreeMap;
use std::time::Duration;

const DT: f32 = 1.0 / 60.0;

/// The app and each hall node's entity (a named node with one child surface).
fn app(session: Option<&std::path::Path>) -> (App, BTreeMap<String, Entity>) {
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .insert_resource(TimeUpdateStrategy::ManualDuration(Duration::from_secs_f32(
            DT,
        )))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins((HotspotPlugin, NavigationPlugin))
        .insert_resource(SceneStatus::Ready {
            triangles: 0,
            points: 0,
        })
        .insert_resource(CollisionWorld::new(super::hall_today()));
    if let Some(dir) = session {
        app.add_plugins((
            cupola::survey::SurveyPlugin,
            cupola::measure::MeasurePlugin,
            cupola::session::SessionPlugin,
        ))
        .insert_resource(SessionDir(dir.to_owned()));
    }
    app.insert_resource(CurrentScene(scene));
    app.world_mut().spawn((
        NavCamera {
            mode: NavMode::Orbit,
            ..default()
        },
        Transform::default(),
    ));
    let hall = cupola_core::io::gltf::read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let stone = app
        .world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    let mut nodes = BTreeMap::new();
    for m in hall {
        let name = m.name;
        let world = app.world_mut();
        let mesh = world
            .resource_mut::<Assets<Mesh>>()
            .add(cupola::scene::bevy_mesh(&m.mesh));
        let surface = world
            .spawn((Mesh3d(mesh), MeshMaterial3d(stone.clone())))
            .id();
        let node = world
            .spawn((Name::new(name.clone()), Visibility::Inherited))
            .add_child(surface)
            .id();
        nodes.insert(name, node);
    }
    app.update();
    app.update();
    (app, nodes)
}

fn visible(app: &App, nodes: &BTreeMap<String, Entity>) -> BTreeMap<String, bool> {
    nodes
        .iter()
        .map(|(n, e)| {
            (
                n.clone(),
                app.world().get::<Visibility>(*e) != Some(&Visibility::Hidden),
            )
        })
        .collect()
}

fn surface_material(app: &App, node: Entity) -> Handle<StandardMaterial> {
    let child = app.world().get::<Children>(node).unwrap()[0];
    app.world()
        .get::<MeshMaterial3d<StandardMaterial>>(child)
        .unwrap()
        .0
        .clone()
}

#[test]
fn choosing_a_state_changes_exactly_the_nodes_it_lists_in_one_frame() {
    let (mut app, nodes) = app(None);
    let today = visible(&app, &nodes);
    // Today: the damage shows, every proposal is hidden.
    assert!(today["damage_vault_collapse"] && today["damage_cement_west_door"]);
    assert!(!today["restoration_vault_crown"] && !today["restoration_west_door"]);
    assert!(!today["restoration_masonry_patches_east"]);
    let plain = surface_material(&app, nodes["restoration_vault_crown"]);
    // The crown rebuilt, drawn in red: two nodes change, in the next frame, nothing else.
    app.world_mut().write_message(ChooseState {
        hotspot: 0,
        state: 1,
    });
    app.update();
    let after = visible(&app, &nodes);
    let changed: Vec<&String> = after
        .iter()
        .filter(|(n, v)| today[*n] != **v)
        .map(|(n, _)| n)
        .collect();
    assert_eq!(
        changed,
        ["damage_vault_collapse", "restoration_vault_crown"],
        "{after:?}"
    );
    let red = surface_material(&app, nodes["restoration_vault_crown"]);
    assert_ne!(red, plain, "the drawing is not highlighted");
    let colour = app
        .world()
        .resource::<Assets<StandardMaterial>>()
        .get(&red)
        .unwrap()
        .base_color
        .to_linear();
    assert!(colour.red > 0.8 && colour.green < 0.2, "{colour:?}");
    // In stone: the same node, its own material.
    app.world_mut().write_message(ChooseState {
        hotspot: 0,
        state: 2,
    });
    app.update();
    app.update();
    assert_eq!(
        surface_material(&app, nodes["restoration_vault_crown"]),
        plain
    );
    assert!(visible(&app, &nodes)["restoration_vault_crown"]);
    // Everything restored, then everything as today again.
    app.world_mut().write_message(AllStates::Restored);
    app.update();
    let all = visible(&app, &nodes);
    assert!(all["restoration_west_door"] && !all["damage_cement_west_door"]);
    assert!(all["restoration_masonry_patches_east"] && !all["damage_cement_patches_east"]);
    app.world_mut().write_message(AllStates::Today);
    app.update();
    assert_eq!(visible(&app, &nodes), today);
    // A state that does not exist changes nothing.
    app.world_mut().write_message(ChooseState {
        hotspot: 0,
        state: 9,
    });
    app.update();
    assert_eq!(app.world().resource::<HotspotStates>().choices, [0, 0, 0]);
}

#[test]
fn flying_to_a_hotspot_glides_to_its_view_and_opens_its_card() {
    let (mut app, _) = app(None);
    app.world_mut().write_message(FlyToHotspot(1));
    for _ in 0..((TRANSITION_SECS + 0.2) / DT) as usize {
        app.update();
    }
    let scene = app.world().resource::<CurrentScene>().0.clone();
    let h = &scene.hotspots[1];
    let g = &scene.georeference;
    let mut q = app.world_mut().query::<(&NavCamera, &Transform)>();
    let (_, t) = q.single(app.world()).unwrap();
    assert!(
        t.translation.distance(g.to_local(h.view.eye)) < 1e-3,
        "{t:?}"
    );
    let want = (g.to_local(h.view.target) - g.to_local(h.view.eye)).normalize();
    assert!(t.forward().as_vec3().dot(want) > 0.9999, "{t:?}");
    assert_eq!(app.world().resource::<HotspotStates>().open, Some(1));
}

#[test]
fn the_chosen_states_survive_a_restart() {
    let dir = temp_dir("hotspot-session");
    {
        let (mut app, _) = app(Some(dir.path()));
        app.world_mut().write_message(ChooseState {
            hotspot: 1,
            state: 2,
        });
        app.update();
        app.update();
    }
    let session =
        std::fs::read_to_string(dir.path().join("neoria_arsenal_hall.session.ron")).unwrap();
    assert!(
        session.contains("\"west_door\": \"Reopened, timber leaves\""),
        "{session}"
    );
    let (app, nodes) = app(Some(dir.path()));
    assert_eq!(app.world().resource::<HotspotStates>().choices, [0, 2, 0]);
    let v = visible(&app, &nodes);
    assert!(v["restoration_west_door"] && !v["damage_cement_west_door"]);
}

#[test]
fn the_deviation_map_measures_how_far_the_new_masonry_stands_from_the_cement() {
    let (mut app, nodes) = app(None);
    app.world_mut().write_message(ChooseState {
        hotspot: 2,
        state: 1,
    });
    app.update();
    let plain = surface_material(&app, nodes["restoration_masonry_patches_east"]);
    app.world_mut().write_message(ShowDeviation {
        hotspot: 2,
        state: 1,
    });
    app.update();
    assert!(
        app.world().resource::<Deviations>().run.is_running(),
        "{:?}",
        app.world().resource::<Deviations>().run.status
    );
    let mut frames = 0;
    while app.world().resource::<Deviations>().run.is_running() {
        app.update();
        std::thread::sleep(Duration::from_millis(2));
        frames += 1;
        assert!(frames < 5000, "the deviation map never finished");
    }
    app.update();
    let runs = app.world().resource::<Deviations>();
    let ((h, s), map) = runs.shown.clone().expect("a map");
    assert_eq!((h, s), (2, 1));
    // The new masonry stands 3 cm proud of the wall, today's cement 1.5 cm: 1.5 cm in front.
    let f = map.figures;
    assert!((f.max_m - 0.015).abs() < 0.002, "{f:?}");
    assert!((f.mean_m - 0.015).abs() < 0.002, "{f:?}");
    // Three patches: 1.6 × 1.1 + 1.1 × 0.8 + 1.3 × 1.5 m², all changed by more than 1 cm.
    assert!(
        (f.area_m2 - 4.59).abs() < 0.01 && (f.changed_m2 - f.area_m2).abs() < 0.01,
        "{f:?}"
    );
    assert!(
        map.per_vertex.iter().flatten().all(|d| *d > 0.0),
        "in front of today, not behind"
    );
    // Drawn unlit in the map's colours, and taken off when another state is chosen.
    let coloured = surface_material(&app, nodes["restoration_masonry_patches_east"]);
    assert_ne!(coloured, plain);
    app.world_mut().write_message(ChooseState {
        hotspot: 2,
        state: 0,
    });
    app.update();
    app.update();
    assert!(app.world().resource::<Deviations>().shown.is_none());
}

#[test]
fn an_open_card_measures_its_proposal_in_the_background_and_keeps_the_figures() {
    use cupola::hotspots::quantities::ProposalQuantities;
    let (mut app, _) = app(None);
    let wait = |app: &mut App| {
        let mut frames = 0;
        while app
            .world()
            .resource::<ProposalQuantities>()
            .run
            .is_running()
        {
            app.update();
            std::thread::sleep(Duration::from_millis(2));
            frames += 1;
            assert!(frames < 5000, "the quantities never came");
        }
        app.update();
    };
    // Today's card has nothing to measure.
    app.world_mut().write_message(FlyToHotspot(2));
    app.update();
    app.update();
    assert!(
        !app.world()
            .resource::<ProposalQuantities>()
            .run
            .is_running()
    );
    app.world_mut().write_message(ChooseState {
        hotspot: 2,
        state: 1,
    });
    app.update();
    app.update();
    assert!(
        app.world()
            .resource::<ProposalQuantities>()
            .run
            .is_running()
    );
    wait(&mut app);
    let q = app.world().resource::<ProposalQuantities>().known[&(2, 1)];
    // The masonry lies 1.5 cm in front of the cement over 4.59 m², adding that layer.
    assert!(
        (q.over_today_m2 - 4.59).abs() < 0.01 && q.new_m2 < 0.01,
        "{q:?}"
    );
    assert!((q.added_m3 - 4.59 * 0.015).abs() < 0.003, "{q:?}");
    // Cancelled, it says so and waits for the card to ask again.
    app.world_mut().write_message(ChooseState {
        hotspot: 2,
        state: 2,
    });
    app.update();
    // Polled only by the next frame: still running, whatever the machine.
    app.world_mut()
        .resource_mut::<ProposalQuantities>()
        .run
        .cancel();
    app.update();
    app.update();
    let runs = app.world().resource::<ProposalQuantities>();
    assert_eq!(
        runs.failed.get(&(2, 2)).map(String::as_str),
        Some("cancelled")
    );
    assert!(!runs.run.is_running());
    app.world_mut()
        .resource_mut::<ProposalQuantities>()
        .retry((2, 2));
    app.update();
    wait(&mut app);
    let both = &app.world().resource::<ProposalQuantities>().known;
    assert_eq!(both.len(), 2);
    assert!(
        (both[&(2, 2)].added_m3 - q.added_m3).abs() < 1e-6,
        "{both:?}"
    );
}

#[test]
fn the_tour_steps_forwards_and_back_and_gives_the_keys_back() {
    use cupola::hotspots::tour::{EndTour, Presentation, StartTour, TourStep};
    use cupola::navigation::NavigationKeys;
    let (mut app, nodes) = app(None);
    let scene = app.world().resource::<CurrentScene>().0.clone();
    let g = scene.georeference.clone();
    let eye = |app: &mut App| {
        let mut q = app.world_mut().query::<(&NavCamera, &Transform)>();
        q.single(app.world()).unwrap().1.translation
    };
    let settle = |app: &mut App| {
        for _ in 0..((TRANSITION_SECS + 0.2) / DT) as usize {
            app.update();
        }
    };
    app.world_mut().write_message(StartTour);
    app.update();
    assert_eq!(app.world().resource::<Presentation>().stop, Some(0));
    assert!(
        !app.world().resource::<NavigationKeys>().0,
        "Page Down belongs to the tour"
    );
    settle(&mut app);
    let quay = scene.viewpoint("quay").unwrap();
    assert!(eye(&mut app).distance(g.to_local(quay.eye)) < 1e-3);
    // Page Down, as a clicker sends it, three times: the crown drawn in red, from its view.
    for _ in 0..3 {
        let mut keys = ButtonInput::<KeyCode>::default();
        keys.press(KeyCode::PageDown);
        app.insert_resource(keys);
        app.update();
        app.insert_resource(ButtonInput::<KeyCode>::default());
        app.update();
    }
    assert_eq!(app.world().resource::<Presentation>().stop, Some(3));
    assert_eq!(app.world().resource::<HotspotStates>().choices[0], 1);
    settle(&mut app);
    let crown = &scene.hotspots[0];
    assert!(eye(&mut app).distance(g.to_local(crown.view.eye)) < 1e-3);
    assert!(visible(&app, &nodes)["restoration_vault_crown"]);
    // Back one: the crown as it is today.
    app.world_mut().write_message(TourStep(-1));
    app.update();
    app.update();
    assert_eq!(app.world().resource::<Presentation>().stop, Some(2));
    assert_eq!(app.world().resource::<HotspotStates>().choices[0], 0);
    assert!(!visible(&app, &nodes)["restoration_vault_crown"]);
    // Past the end it stays at the last stop; Esc leaves.
    for _ in 0..20 {
        app.world_mut().write_message(TourStep(1));
    }
    app.update();
    assert_eq!(
        app.world().resource::<Presentation>().stop,
        Some(scene.tour.len() - 1)
    );
    app.world_mut().write_message(EndTour);
    app.update();
    assert_eq!(app.world().resource::<Presentation>().stop, None);
    assert!(app.world().resource::<NavigationKeys>().0);
}

/// The render layers of each surface of `node`.
fn surface_layers(app: &App, node: Entity) -> Vec<Option<RenderLayers>> {
    app.world()
        .get::<Children>(node)
        .unwrap()
        .iter()
        .map(|c| app.world().get::<RenderLayers>(c).cloned())
        .collect()
}

/// The copies the comparison made, by the node of the surface each copies.
fn copies(
    app: &mut App,
    nodes: &BTreeMap<String, Entity>,
) -> BTreeMap<String, Handle<StandardMaterial>> {
    let mut q = app.world_mut().query::<(
        &CompareCopy,
        &RenderLayers,
        &MeshMaterial3d<StandardMaterial>,
    )>();
    let world = app.world();
    q.iter(world)
        .map(|(c, layers, m)| {
            assert_eq!(*layers, RenderLayers::layer(compare::RIGHT));
            let parent = world.get::<ChildOf>(c.of).unwrap().parent();
            let name = nodes.iter().find(|(_, e)| **e == parent).unwrap().0;
            (name.clone(), m.0.clone())
        })
        .collect()
}

/// Compares the crown's chosen state with `right`, and lets two frames pass.
fn compare_crown(app: &mut App, right: usize, layout: CompareLayout) {
    app.world_mut().write_message(StartCompare {
        hotspot: 0,
        right,
        layout,
    });
    app.update();
    app.update();
}

#[test]
fn a_comparison_draws_each_state_on_its_own_layer_from_one_camera() {
    let (mut app, nodes) = app(None);
    let stone = surface_material(&app, nodes["restoration_vault_crown"]);
    compare_crown(&mut app, 1, CompareLayout::Swipe);
    let on = app.world().resource::<Compare>().on.unwrap();
    assert_eq!((on.hotspot, on.right, on.divide), (0, 1, 0.5));
    assert_eq!(app.world().resource::<HotspotStates>().open, Some(0));
    // The hotspot's nodes draw on the left layer only; every other surface stays on layer 0.
    for (name, &node) in &nodes {
        let layers = surface_layers(&app, node);
        let ours = ["damage_vault_collapse", "restoration_vault_crown"].contains(&name.as_str());
        let want = ours.then(|| RenderLayers::layer(compare::LEFT));
        assert!(layers.iter().all(|l| *l == want), "{name}: {layers:?}");
    }
    // The right (the crown rebuilt, in red) is a copy of exactly the nodes it shows.
    let right = copies(&mut app, &nodes);
    assert_eq!(
        right.keys().collect::<Vec<_>>(),
        ["restoration_vault_crown"]
    );
    let red = app
        .world()
        .resource::<Assets<StandardMaterial>>()
        .get(&right["restoration_vault_crown"])
        .unwrap()
        .base_color
        .to_linear();
    assert!(red.red > 0.8 && red.green < 0.2, "{red:?}");
    // Today stays on the left: the collapse shows, the crown is hidden there.
    let v = visible(&app, &nodes);
    assert!(v["damage_vault_collapse"] && !v["restoration_vault_crown"]);
    // One camera per side, the left following the navigated one.
    let mut cams = app
        .world_mut()
        .query_filtered::<(&Transform, &RenderLayers), With<CompareCamera>>();
    let (left_at, left_layers) = cams.single(app.world()).unwrap();
    assert_eq!(*left_layers, RenderLayers::from_layers(&[0, compare::LEFT]));
    let left_at = *left_at;
    let mut nav = app
        .world_mut()
        .query_filtered::<(&Transform, &RenderLayers), With<NavCamera>>();
    let (nav_at, nav_layers) = nav.single(app.world()).unwrap();
    assert_eq!(*nav_layers, RenderLayers::from_layers(&[0, compare::RIGHT]));
    assert_eq!(left_at, *nav_at);
    // Navigating moves both.
    app.world_mut().write_message(FlyToHotspot(0));
    for _ in 0..((TRANSITION_SECS + 0.2) / DT) as usize {
        app.update();
    }
    let mut nav = app
        .world_mut()
        .query_filtered::<&Transform, With<NavCamera>>();
    let nav_at = *nav.single(app.world()).unwrap();
    let mut cams = app
        .world_mut()
        .query_filtered::<&Transform, With<CompareCamera>>();
    assert_eq!(*cams.single(app.world()).unwrap(), nav_at);
    assert!(nav_at.translation.distance(left_at.translation) > 1.0);
    // The stone alternative on the right: the copy takes the node's own material.
    compare_crown(&mut app, 2, CompareLayout::SideBySide);
    let right = copies(&mut app, &nodes);
    assert_eq!(right["restoration_vault_crown"], stone);
    // A new choice on the left leaves the right as it is.
    app.world_mut().write_message(ChooseState {
        hotspot: 0,
        state: 1,
    });
    app.update();
    app.update();
    assert_eq!(copies(&mut app, &nodes).len(), 1);
    let v = visible(&app, &nodes);
    assert!(!v["damage_vault_collapse"] && v["restoration_vault_crown"]);
    // Ended: one view, every layer back.
    app.world_mut().write_message(EndCompare);
    app.update();
    app.update();
    assert!(app.world().resource::<Compare>().on.is_none());
    assert!(copies(&mut app, &nodes).is_empty());
    for &node in nodes.values() {
        assert!(surface_layers(&app, node).iter().all(Option::is_none));
    }
    let mut cams = app.world_mut().query_filtered::<(), With<CompareCamera>>();
    assert_eq!(cams.iter(app.world()).count(), 0);
    let mut nav = app
        .world_mut()
        .query_filtered::<Option<&RenderLayers>, With<NavCamera>>();
    assert!(nav.single(app.world()).unwrap().is_none());
}

#[test]
fn flying_to_another_hotspot_or_starting_the_tour_ends_the_comparison() {
    let (mut app, _) = app(None);
    let start = StartCompare {
        hotspot: 0,
        right: 1,
        layout: CompareLayout::Swipe,
    };
    app.world_mut().write_message(start);
    app.update();
    assert!(app.world().resource::<Compare>().on.is_some());
    app.world_mut().write_message(FlyToHotspot(1));
    app.update();
    assert!(app.world().resource::<Compare>().on.is_none());
    app.world_mut().write_message(start);
    app.update();
    app.world_mut()
        .write_message(cupola::hotspots::tour::StartTour);
    app.update();
    app.update();
    assert!(app.world().resource::<Compare>().on.is_none());
    // A state the hotspot does not have starts nothing.
    app.world_mut()
        .write_message(cupola::hotspots::tour::EndTour);
    app.world_mut()
        .write_message(StartCompare { right: 9, ..start });
    app.update();
    assert!(app.world().resource::<Compare>().on.is_none());
}

#[test]
fn the_divider_cuts_the_view_and_each_camera_draws_its_side_of_one_frame() {
    let mut compare = Compare {
        on: Some(Comparison {
            hotspot: 0,
            right: 1,
            layout: CompareLayout::Swipe,
            divide: 0.25,
        }),
    };
    let area = Rect::new(0.0, 22.0, 1010.0, 697.0);
    let (l, r) = compare.viewports(area).unwrap();
    assert_eq!(l, Rect::new(0.0, 22.0, 252.5, 697.0));
    assert_eq!(r, Rect::new(252.5, 22.0, 1010.0, 697.0));
    // Dragged to an edge, each side keeps a pixel.
    compare.on.as_mut().unwrap().divide = 0.0;
    let (l, _) = compare.viewports(area).unwrap();
    assert_eq!(l.width(), 1.0);
    compare.on.as_mut().unwrap().layout = CompareLayout::SideBySide;
    let (l, r) = compare.viewports(area).unwrap();
    assert_eq!(l.width(), r.width());
    // In the app: the 3D view between the panels, the cameras' viewports there and, in a
    // swipe, the one frame of that view each draws part of.
    let (mut app, _) = app(None);
    super::spawn_window(&mut app);
    let mut nav = app.world_mut().query_filtered::<Entity, With<NavCamera>>();
    let nav = nav.single(app.world()).unwrap();
    app.world_mut().entity_mut(nav).insert(Camera::default());
    app.update();
    // No UI: the whole window.
    assert!(app.world().get::<Camera>(nav).unwrap().viewport.is_none());
    app.insert_resource(cupola::ui::ViewRect(Some(
        bevy_egui::egui::Rect::from_min_max(
            bevy_egui::egui::pos2(200.0, 0.0),
            bevy_egui::egui::pos2(1280.0, 720.0),
        ),
    )));
    app.update();
    let alone = app.world().get::<Camera>(nav).unwrap().clone();
    let v = alone.viewport.unwrap();
    assert_eq!(
        (v.physical_position, v.physical_size),
        (UVec2::new(200, 0), UVec2::new(1080, 720))
    );
    assert!(alone.sub_camera_view.is_none());
    compare_crown(&mut app, 1, CompareLayout::Swipe);
    let right = app.world().get::<Camera>(nav).unwrap().clone();
    let viewport = right.viewport.clone().unwrap();
    assert_eq!(viewport.physical_position, UVec2::new(740, 0));
    assert_eq!(viewport.physical_size, UVec2::new(540, 720));
    let sub = right.sub_camera_view.unwrap();
    assert_eq!(sub.full_size, UVec2::new(1080, 720));
    assert_eq!(sub.offset, Vec2::new(540.0, 0.0));
    let mut left = app
        .world_mut()
        .query_filtered::<&Camera, With<CompareCamera>>();
    let left = left.single(app.world()).unwrap().clone();
    let lv = left.viewport.unwrap();
    assert_eq!(
        (lv.physical_position, lv.physical_size),
        (UVec2::new(200, 0), UVec2::new(540, 720))
    );
    assert_eq!(left.sub_camera_view.unwrap().offset, Vec2::ZERO);
    assert!(left.order < right.order);
    // Side by side: two whole views, no shared frame.
    compare_crown(&mut app, 1, CompareLayout::SideBySide);
    let right = app.world().get::<Camera>(nav).unwrap();
    assert!(right.sub_camera_view.is_none());
    assert_eq!(right.viewport.as_ref().unwrap().physical_position.x, 740);
    app.world_mut().write_message(EndCompare);
    app.update();
    app.update();
    // Back to the one view between the panels.
    let right = app.world().get::<Camera>(nav).unwrap();
    let v = right.viewport.as_ref().unwrap();
    assert_eq!(v.physical_position, UVec2::new(200, 0));
    assert!(right.sub_camera_view.is_none());
}

#[test]
fn a_click_on_a_marker_through_bevy_picking_flies_to_its_hotspot() {
    use bevy::picking::pointer::{PointerAction, PointerButton, PointerId, PointerInput};
    let (mut app, _) = app(None);
    app.add_plugins((
        bevy::picking::PickingPlugin,
        bevy::picking::InteractionPlugin,
        cupola::picking::BvhPickingPlugin,
    ));
    let window = super::window_with_pointer(&mut app);
    let at = |position: Vec2| super::pointer_at(window, position);
    // Stand at the west door's view, then find its marker on the screen.
    let scene = app.world().resource::<CurrentScene>().0.clone();
    let h = &scene.hotspots[1];
    app.world_mut().write_message(cupola::navigation::GlideTo {
        eye: h.view.eye,
        target: h.view.target,
    });
    for _ in 0..((TRANSITION_SECS + 0.2) / DT) as usize {
        app.update();
    }
    let mut q = app
        .world_mut()
        .query_filtered::<&Transform, With<NavCamera>>();
    let eye = *q.single(app.world()).unwrap();
    let view = cupola::picking::camera_view(eye.to_matrix(), None, Vec2::new(1280.0, 720.0));
    let marker = view
        .project(scene.georeference.to_local(h.anchor))
        .expect("the marker is in front of the camera");
    assert!(marker.x > 0.0 && marker.x < 1280.0 && marker.y > 0.0 && marker.y < 720.0);
    let click = |app: &mut App, p: Vec2| {
        for action in [
            PointerAction::Move { delta: Vec2::X },
            PointerAction::Press(PointerButton::Primary),
            PointerAction::Release(PointerButton::Primary),
        ] {
            app.world_mut()
                .write_message(PointerInput::new(PointerId::Mouse, at(p), action));
            app.update();
        }
        app.update();
    };
    // Beside the marker: nothing opens.
    let beside = marker + Vec2::new(3.0 * MARKER_RADIUS_PX, 0.0);
    click(&mut app, beside);
    assert_eq!(app.world().resource::<HotspotStates>().open, None);
    // On it (off its centre, within the disc): its card opens and the camera glides there.
    click(&mut app, marker + Vec2::new(0.6 * MARKER_RADIUS_PX, 0.0));
    assert_eq!(app.world().resource::<HotspotStates>().open, Some(1));
    // Hidden markers take no clicks.
    app.world_mut().resource_mut::<HotspotStates>().open = None;
    app.world_mut()
        .resource_mut::<cupola::hotspots::HotspotDisplay>()
        .markers = false;
    click(&mut app, marker);
    assert_eq!(app.world().resource::<HotspotStates>().open, None);
}
