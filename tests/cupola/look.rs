//! Headless ECS tests of the look plugin: overrides by layer, the highest shown, each
//! removed on its own, the surface's own look back whatever the order.

use bevy::prelude::*;
use cupola::look::{Look, LookLayer, LookPlugin, LookRequest};

struct Surface {
    entity: Entity,
    mesh: Handle<Mesh>,
    material: Handle<StandardMaterial>,
}

fn app() -> (App, Surface) {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins(LookPlugin);
    let mesh = app
        .world_mut()
        .resource_mut::<Assets<Mesh>>()
        .add(Mesh::from(Cuboid::default()));
    let material = app
        .world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::default());
    let entity = app
        .world_mut()
        .spawn((Mesh3d(mesh.clone()), MeshMaterial3d(material.clone())))
        .id();
    (
        app,
        Surface {
            entity,
            mesh,
            material,
        },
    )
}

fn material(app: &mut App, colour: Color) -> Handle<StandardMaterial> {
    app.world_mut()
        .resource_mut::<Assets<StandardMaterial>>()
        .add(StandardMaterial::from(colour))
}

fn shown(app: &App, s: &Surface) -> (Handle<Mesh>, Handle<StandardMaterial>) {
    (
        app.world().get::<Mesh3d>(s.entity).unwrap().0.clone(),
        app.world()
            .get::<MeshMaterial3d<StandardMaterial>>(s.entity)
            .unwrap()
            .0
            .clone(),
    )
}

fn ask(app: &mut App, requests: Vec<LookRequest>) {
    for r in requests {
        app.world_mut().write_message(r);
    }
    app.update();
}

#[test]
fn the_highest_layer_shows_and_each_clears_on_its_own_in_any_order() {
    let (mut app, s) = app();
    let red = material(&mut app, Color::srgb(1.0, 0.0, 0.0));
    let green = material(&mut app, Color::srgb(0.0, 1.0, 0.0));
    let coloured = app
        .world_mut()
        .resource_mut::<Assets<Mesh>>()
        .add(Mesh::from(Sphere::default()));
    // A low layer, then a high one over it.
    ask(
        &mut app,
        vec![LookRequest::set(
            s.entity,
            LookLayer::Density,
            Some(coloured.clone()),
            green.clone(),
        )],
    );
    assert_eq!(shown(&app, &s), (coloured.clone(), green.clone()));
    ask(
        &mut app,
        vec![LookRequest::set(
            s.entity,
            LookLayer::DomeOverlay,
            None,
            red.clone(),
        )],
    );
    assert_eq!(
        shown(&app, &s),
        (s.mesh.clone(), red.clone()),
        "no mesh: the own mesh"
    );
    // Clearing the low one changes nothing on screen; clearing the high one, the own look.
    ask(
        &mut app,
        vec![LookRequest::clear(s.entity, LookLayer::Density)],
    );
    assert_eq!(shown(&app, &s), (s.mesh.clone(), red.clone()));
    ask(
        &mut app,
        vec![LookRequest::clear(s.entity, LookLayer::DomeOverlay)],
    );
    assert_eq!(shown(&app, &s), (s.mesh.clone(), s.material.clone()));
    assert!(app.world().get::<Look>(s.entity).is_none());

    // The high one first, then the low one under it: the high one still shows.
    ask(
        &mut app,
        vec![
            LookRequest::set(s.entity, LookLayer::DomeOverlay, None, red.clone()),
            LookRequest::set(
                s.entity,
                LookLayer::Density,
                Some(coloured.clone()),
                green.clone(),
            ),
        ],
    );
    assert_eq!(shown(&app, &s), (s.mesh.clone(), red.clone()));
    let look = app.world().get::<Look>(s.entity).unwrap();
    assert_eq!(
        *look.original_mesh(),
        s.mesh,
        "the original survives two requests in a frame"
    );
    assert_eq!(*look.original_material(), s.material);
    ask(
        &mut app,
        vec![LookRequest::clear(s.entity, LookLayer::DomeOverlay)],
    );
    assert_eq!(shown(&app, &s), (coloured, green));
    // A layer cleared everywhere at once.
    ask(&mut app, vec![LookRequest::clear_layer(LookLayer::Density)]);
    assert_eq!(shown(&app, &s), (s.mesh.clone(), s.material.clone()));
    assert!(app.world().get::<Look>(s.entity).is_none());
}

#[test]
fn clearing_what_was_never_set_touches_nothing() {
    let (mut app, s) = app();
    ask(
        &mut app,
        vec![
            LookRequest::clear(s.entity, LookLayer::Density),
            LookRequest::clear_layer(LookLayer::DomeOverlay),
        ],
    );
    assert_eq!(shown(&app, &s), (s.mesh.clone(), s.material.clone()));
    assert!(app.world().get::<Look>(s.entity).is_none());
    // A request for an entity that is gone is dropped, not a panic.
    let gone = app.world_mut().spawn_empty().id();
    app.world_mut().despawn(gone);
    let red = material(&mut app, Color::srgb(1.0, 0.0, 0.0));
    ask(
        &mut app,
        vec![LookRequest::set(gone, LookLayer::Density, None, red)],
    );
}
