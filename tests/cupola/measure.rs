//! Headless ECS tests of measuring: MinimalPlugins + the measure and survey plugins on the
//! bundled hall, picks sent as `PickAt` messages the way a click sends them.

use super::{root, temp_dir};
use bevy::prelude::*;
use cupola::measure::{MeasurePlugin, MeasureStatus, MeasureTool, Measurements, PickAt, ToolMode};
use cupola::navigation::NavCamera;
use cupola::scene::{CollisionWorld, CurrentScene};
use cupola::session::{SessionDir, SessionPlugin};
use cupola::survey::{SceneSurvey, SurveyPlugin};
use cupola_core::georef::format_mm;
use cupola_core::visit::{MeasurementKind, PointSource};
use std::path::Path;

const VIEWPORT: Vec2 = Vec2::new(1280.0, 720.0);

fn app(session: &Path, eye: Vec3, target: Vec3) -> App {
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let mut app = App::new();
    app.add_plugins(MinimalPlugins)
        .add_plugins((SurveyPlugin, MeasurePlugin, SessionPlugin))
        .insert_resource(SessionDir(session.to_owned()))
        .insert_resource(CurrentScene(scene))
        .insert_resource(CollisionWorld::new(super::hall_today()));
    super::spawn_nav_camera(&mut app, eye, target);
    app.update();
    app
}

fn camera_matrix(app: &mut App) -> Mat4 {
    let mut q = app
        .world_mut()
        .query_filtered::<&Transform, With<NavCamera>>();
    q.single(app.world()).unwrap().to_matrix()
}

fn click(app: &mut App, pixel: Vec2) {
    app.world_mut().write_message(PickAt {
        pixel,
        viewport: VIEWPORT,
    });
    app.update();
}

fn set_tool(app: &mut App, mode: ToolMode, snapping: bool) {
    let mut tool = app.world_mut().resource_mut::<MeasureTool>();
    tool.mode = mode;
    tool.snapping = snapping;
}

/// In front of the cemented west door, looking at it.
const DOOR_EYE: Vec3 = Vec3::new(-1.0, 1.7, -20.0);
const DOOR_TARGET: Vec3 = Vec3::new(-5.0, 1.6, -20.0);

#[test]
fn a_click_on_the_wall_stores_its_coordinates_to_the_millimetre() {
    let dir = temp_dir("measure-point");
    let mut app = app(dir.path(), DOOR_EYE, DOOR_TARGET);
    set_tool(&mut app, ToolMode::Point, false);
    click(&mut app, VIEWPORT / 2.0);
    let list = app.world().resource::<Measurements>().clone();
    assert_eq!(
        list.items.len(),
        1,
        "{:?}",
        app.world().resource::<MeasureStatus>()
    );
    let MeasurementKind::Point(p) = &list.items[0].kind else {
        panic!("not a point")
    };
    assert_eq!(p.source, PointSource::Surface);
    // The cement face stands 0.1 m inside the west wall's inner face, at local x = -5.1:
    // E = 502 130 - 5.1, exact to well under a millimetre.
    assert!((p.crs.e - 502_124.9).abs() < 1e-4, "E = {}", p.crs.e);
    assert_eq!(format_mm(p.crs.e), "502124.900");
    assert!((p.crs.n - 3_929_260.0).abs() < 1e-3, "N = {}", p.crs.n);
    // The mesh there is a 0.5 m grid: the reading says so.
    assert!(
        p.uncertainty_m > 0.1 && p.uncertainty_m < 0.5,
        "±{}",
        p.uncertainty_m
    );
}

#[test]
fn the_distance_between_two_survey_points_is_the_surveyed_one() {
    let dir = temp_dir("measure-distance");
    let mut app = app(dir.path(), DOOR_EYE, DOOR_TARGET);
    set_tool(&mut app, ToolMode::Distance, true);
    let survey = app.world().resource::<SceneSurvey>().clone();
    assert!(survey.points.len() > 700);
    let door: Vec<usize> = (0..survey.points.len())
        .filter(|&i| {
            let code = &survey.points[i].code;
            code.starts_with("WALL_WEST_IN") && code.ends_with("/OPENING_WEST_DOOR")
        })
        .collect();
    assert!(door.len() >= 4, "door survey points: {door:?}");
    let (ia, ib) = (door[0], door[door.len() / 2]);
    let cam = camera_matrix(&mut app);
    let fov = std::f32::consts::FRAC_PI_4;
    for i in [ia, ib] {
        let pixel =
            cupola_core::visit::project(&cam, fov, VIEWPORT, survey.local[i]).expect("in view");
        // A click a few pixels off still snaps.
        click(&mut app, pixel + Vec2::new(3.0, -2.0));
    }
    let list = app.world().resource::<Measurements>().clone();
    assert_eq!(
        list.items.len(),
        1,
        "{:?}",
        app.world().resource::<MeasureStatus>()
    );
    let MeasurementKind::Distance { a, b, reading } = &list.items[0].kind else {
        panic!("not a distance")
    };
    assert_eq!(
        a.source,
        PointSource::SurveyPoint {
            id: survey.points[ia].id.clone()
        }
    );
    assert_eq!(
        b.source,
        PointSource::SurveyPoint {
            id: survey.points[ib].id.clone()
        }
    );
    let (pa, pb) = (survey.points[ia].position, survey.points[ib].position);
    let want = ((pb.e - pa.e).powi(2) + (pb.n - pa.n).powi(2) + (pb.h - pa.h).powi(2)).sqrt();
    assert!(
        (reading.distance_3d - want).abs() < 1e-3,
        "{} vs {want}",
        reading.distance_3d
    );
    assert!((reading.delta_h - (pb.h - pa.h)).abs() < 1e-6);
    assert!(reading.horizontal <= reading.distance_3d);
    assert!(
        (reading.uncertainty_m - 0.005 * 2f64.sqrt()).abs() < 1e-9,
        "survey accuracy ±5 mm each"
    );
}

#[test]
fn a_pick_into_the_sky_stores_nothing_and_says_so() {
    let dir = temp_dir("measure-sky");
    // Under the collapsed crown, looking straight up through the hole.
    let mut app = app(
        dir.path(),
        Vec3::new(0.0, 1.7, -29.0),
        Vec3::new(0.0, 30.0, -29.01),
    );
    set_tool(&mut app, ToolMode::Point, true);
    click(&mut app, VIEWPORT / 2.0);
    assert!(app.world().resource::<Measurements>().items.is_empty());
    let status = app.world().resource::<MeasureStatus>().0.clone();
    assert!(status.contains("Nothing under the cursor"), "{status}");
}

#[test]
fn measurements_are_kept_in_the_session_and_exported_as_csv() {
    let dir = temp_dir("measure-session");
    {
        let mut app = app(dir.path(), DOOR_EYE, DOOR_TARGET);
        set_tool(&mut app, ToolMode::Distance, false);
        click(&mut app, Vec2::new(500.0, 300.0));
        click(&mut app, Vec2::new(800.0, 420.0));
        set_tool(&mut app, ToolMode::Point, false);
        click(&mut app, Vec2::new(640.0, 500.0));
        app.world_mut().resource_mut::<Measurements>().items[0].name = "door width".into();
        app.update();
        assert_eq!(app.world().resource::<Measurements>().items.len(), 2);
    }
    let session = dir.path().join("neoria_arsenal_hall.session.ron");
    assert!(
        session.exists(),
        "no session file in {}",
        dir.path().display()
    );
    // A new run on the same scene starts with the same measurements.
    let mut again = app(dir.path(), DOOR_EYE, DOOR_TARGET);
    let list = again.world().resource::<Measurements>().clone();
    assert_eq!(list.items.len(), 2);
    assert_eq!(list.items[0].name, "door width");
    // And they export with every value.
    let csv_path = dir.path().join("out/measurements.csv");
    cupola::measure::export_csv(&list, &csv_path).unwrap();
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 3, "{csv}");
    assert!(lines[0].starts_with("name,kind,distance_3d,horizontal,delta_h,depth"));
    assert!(
        lines[1].starts_with("door width,distance,") && lines[1].contains(",5021"),
        "{}",
        lines[1]
    );
    assert_eq!(lines[1].split(',').count(), 26);
    // A broken session file is set aside, not overwritten.
    std::fs::write(&session, "this is not RON").unwrap();
    again.insert_resource(CurrentScene(
        cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap(),
    ));
    again.update();
    assert!(
        dir.path()
            .join("neoria_arsenal_hall.session.ron.unreadable")
            .exists()
    );
    assert!(
        again
            .world()
            .resource::<MeasureStatus>()
            .0
            .contains("starting a new session")
    );
}

#[test]
fn a_pointer_click_through_bevy_picking_becomes_a_measurement_and_a_drag_does_not() {
    use bevy::picking::pointer::{PointerAction, PointerButton, PointerId, PointerInput};
    let dir = temp_dir("measure-click");
    let mut app = app(dir.path(), DOOR_EYE, DOOR_TARGET);
    app.add_plugins((
        bevy::picking::PickingPlugin,
        bevy::picking::InteractionPlugin,
    ));
    // One entity stands for every surface of the hall, so the backend's hits name it.
    let wall = app.world_mut().spawn(Mesh3d(Handle::default())).id();
    let bvh = super::hall_today();
    let meshes = bvh.mesh_count();
    app.insert_resource(CollisionWorld {
        bvh: std::sync::Arc::new(bvh),
        entities: vec![wall; meshes],
        clouds: Vec::new(),
    });
    let window = super::window_with_pointer(&mut app);
    let at = |position: Vec2| super::pointer_at(window, position);
    set_tool(&mut app, ToolMode::Point, false);
    let send = |app: &mut App, position: Vec2, action: PointerAction| {
        app.world_mut()
            .write_message(PointerInput::new(PointerId::Mouse, at(position), action));
        app.update();
    };
    let mv = |app: &mut App, from: Vec2, to: Vec2| {
        send(app, to, PointerAction::Move { delta: to - from });
        app.update();
    };
    let press_release = |app: &mut App, at: Vec2| {
        send(app, at, PointerAction::Press(PointerButton::Primary));
        send(app, at, PointerAction::Release(PointerButton::Primary));
        app.update();
    };
    // A click: press and release at the same place, over the hall.
    let centre = Vec2::new(640.0, 360.0);
    mv(&mut app, centre, centre + Vec2::X);
    mv(&mut app, centre + Vec2::X, centre);
    // The BVH backend reports the wall under the pointer (not only the window behind it).
    let hovered = app
        .world()
        .resource::<bevy::picking::hover::HoverMap>()
        .get(&PointerId::Mouse)
        .is_some_and(|hits| hits.contains_key(&wall));
    assert!(hovered, "the wall is not hovered");
    press_release(&mut app, centre);
    assert_eq!(app.world().resource::<Measurements>().items.len(), 1);
    let status = app.world().resource::<MeasureStatus>().0.clone();
    assert!(status.contains("Point 1"), "{status}");
    // A drag (looking around) is not a pick.
    let (from, to) = (Vec2::new(300.0, 300.0), Vec2::new(420.0, 330.0));
    mv(&mut app, centre, from);
    send(&mut app, from, PointerAction::Press(PointerButton::Primary));
    mv(&mut app, from, to);
    mv(&mut app, to, to + Vec2::ONE);
    send(
        &mut app,
        to + Vec2::ONE,
        PointerAction::Release(PointerButton::Primary),
    );
    app.update();
    assert_eq!(app.world().resource::<Measurements>().items.len(), 1);
    // With the tool off, a click picks nothing.
    set_tool(&mut app, ToolMode::Off, false);
    press_release(&mut app, to + Vec2::ONE);
    assert_eq!(app.world().resource::<Measurements>().items.len(), 1);
}

/// Inside the hall, facing the third east window, snapping to the model's vertices, not to
/// the (noisy) survey points: the session's folder, the app, the hall's design and the
/// window's z.
fn facing_the_third_east_window(
    name: &str,
) -> (
    tempfile::TempDir,
    App,
    cupola_core::generate::arsenal::HallSpec,
    f32,
) {
    let dir = temp_dir(name);
    let spec = cupola_core::generate::arsenal::HallSpec::default();
    let z = spec.windows[2];
    let mut app = app(
        dir.path(),
        Vec3::new(1.0, 1.7, z),
        Vec3::new(spec.half_width, 4.0, z),
    );
    app.insert_resource(SceneSurvey::default());
    (dir, app, spec, z)
}

#[test]
fn a_window_measured_corner_to_corner_has_the_designed_width_and_height() {
    let (_dir, mut app, spec, z) = facing_the_third_east_window("measure-window");
    set_tool(&mut app, ToolMode::Distance, true);
    let cam = camera_matrix(&mut app);
    let fov = std::f32::consts::FRAC_PI_4;
    let corner = |dz: f32, y: f32| Vec3::new(spec.half_width, y, z + dz);
    let (w, sill, spring) = (spec.window_half_width, spec.window_sill, spec.window_spring);
    for (a, b) in [
        (corner(-w, sill), corner(w, sill)),
        (corner(w, sill), corner(w, spring)),
    ] {
        for p in [a, b] {
            let pixel = cupola_core::visit::project(&cam, fov, VIEWPORT, p).expect("in view");
            click(&mut app, pixel + Vec2::new(2.0, 2.0));
        }
    }
    let list = app.world().resource::<Measurements>().clone();
    assert_eq!(
        list.items.len(),
        2,
        "{:?}",
        app.world().resource::<MeasureStatus>()
    );
    let readings: Vec<_> = list
        .items
        .iter()
        .map(|m| match &m.kind {
            MeasurementKind::Distance { a, b, reading } => {
                assert_eq!(
                    (&a.source, &b.source),
                    (&PointSource::Vertex, &PointSource::Vertex)
                );
                *reading
            }
            _ => panic!("not a distance"),
        })
        .collect();
    // The model is reconstructed from the survey, so each corner is a surveyed point: the
    // reading is the distance between the two surveyed corners to a tenth of a millimetre, and
    // the design's 1.2 m and 1.4 m within the survey's accuracy (5 mm a point).
    let survey =
        cupola_core::survey::read_csv(&super::root().join("assets/neoria/survey.csv")).unwrap();
    let g = cupola_core::generate::neoria_georef();
    let surveyed = |p: Vec3| {
        survey
            .iter()
            .map(|s| s.position)
            .min_by(|a, b| {
                let d = |e: cupola_core::georef::Enh| g.to_local(e).distance(p);
                d(*a).total_cmp(&d(*b))
            })
            .unwrap()
    };
    let between = |a: Vec3, b: Vec3| {
        let (a, b) = (surveyed(a), surveyed(b));
        (a.to_dvec3() - b.to_dvec3()).length()
    };
    let width = between(corner(-w, sill), corner(w, sill));
    let jamb = between(corner(w, sill), corner(w, spring));
    assert!(
        (readings[0].distance_3d - width).abs() < 1e-4,
        "width {:?} against the survey's {width}",
        readings[0]
    );
    assert!(
        (readings[1].distance_3d - jamb).abs() < 1e-4,
        "{:?}",
        readings[1]
    );
    assert!(
        (readings[0].distance_3d - 2.0 * w as f64).abs() < 0.01,
        "width {:?}",
        readings[0]
    );
    assert!(
        (readings[0].horizontal - 2.0 * w as f64).abs() < 0.01 && readings[0].delta_h.abs() < 0.01
    );
    assert!(
        (readings[1].delta_h - (spring - sill) as f64).abs() < 0.01,
        "height {:?}",
        readings[1]
    );
    assert!(readings[1].horizontal < 0.01);
    // The corner's coordinates are the surveyed point's.
    let MeasurementKind::Distance { a, .. } = &list.items[0].kind else {
        unreachable!()
    };
    let want = surveyed(corner(-w, sill));
    assert!(
        (a.crs.e - want.e).abs() < 1e-4 && (a.crs.h - want.h).abs() < 1e-4,
        "{:?} against {want:?}",
        a.crs
    );
    assert!((a.crs.e - (502_130.0 + spec.half_width as f64)).abs() < 0.008);
}

#[test]
fn an_angle_a_polyline_and_heights_round_a_window_read_its_design() {
    use cupola::measure::FinishPath;
    use cupola_core::visit::Level;
    let (_dir, mut app, spec, z) = facing_the_third_east_window("measure-angle");
    let cam = camera_matrix(&mut app);
    let fov = std::f32::consts::FRAC_PI_4;
    let (w, sill, spring) = (spec.window_half_width, spec.window_sill, spec.window_spring);
    let corner = |dz: f32, y: f32| Vec3::new(spec.half_width, y, z + dz);
    let pixel = |p: Vec3| cupola_core::visit::project(&cam, fov, VIEWPORT, p).expect("in view");
    let [left, right, top] = [corner(-w, sill), corner(w, sill), corner(w, spring)];
    // The sill and the jamb meet square, within the survey's 5 mm over arms of 1.2 m and 1.4 m.
    set_tool(&mut app, ToolMode::Angle, true);
    for p in [left, right, top] {
        click(&mut app, pixel(p) + Vec2::new(2.0, 2.0));
    }
    // The polyline along the sill and up the jamb: both lengths.
    set_tool(&mut app, ToolMode::Polyline, true);
    for p in [left, right, top] {
        click(&mut app, pixel(p) + Vec2::new(2.0, 2.0));
    }
    app.world_mut().write_message(FinishPath);
    app.update();
    // The sill's height above the floor (H 0.60), typed as the level.
    set_tool(&mut app, ToolMode::Height, true);
    app.world_mut().resource_mut::<MeasureTool>().level = Some(Level {
        name: "the floor".into(),
        h: 0.6,
        uncertainty_m: 0.0,
    });
    click(&mut app, pixel(right) + Vec2::new(2.0, 2.0));
    let list = app.world().resource::<Measurements>().clone();
    let status = app.world().resource::<MeasureStatus>().0.clone();
    assert_eq!(list.items.len(), 3, "{status}: {list:?}");
    let MeasurementKind::Angle {
        reading, vertex, ..
    } = &list.items[0].kind
    else {
        panic!("not an angle: {:?}", list.items[0])
    };
    assert_eq!(vertex.source, PointSource::Vertex);
    assert!(
        (reading.degrees - 90.0).abs() < 1.0 && reading.uncertainty_deg > 0.0,
        "{reading:?}"
    );
    let MeasurementKind::Polyline { points, reading } = &list.items[1].kind else {
        panic!("not a polyline: {:?}", list.items[1])
    };
    assert_eq!(points.len(), 3);
    let want = (2.0 * w + spring - sill) as f64;
    assert!(
        (reading.length_3d - want).abs() < 0.02,
        "{reading:?} against {want}"
    );
    assert!(
        (reading.delta_h - (spring - sill) as f64).abs() < 0.01,
        "{reading:?}"
    );
    let MeasurementKind::Height { reading, .. } = &list.items[2].kind else {
        panic!("not a height: {:?}", list.items[2])
    };
    assert!((reading.height - sill as f64).abs() < 0.01, "{reading:?}");
    // Too few points to finish: nothing stored, the points kept, and said why.
    set_tool(&mut app, ToolMode::Area, true);
    click(&mut app, pixel(left) + Vec2::new(2.0, 2.0));
    app.world_mut().write_message(FinishPath);
    app.update();
    assert_eq!(app.world().resource::<Measurements>().items.len(), 3);
    assert_eq!(app.world().resource::<MeasureTool>().pending.len(), 1);
    assert!(
        app.world()
            .resource::<MeasureStatus>()
            .0
            .contains("needs 3 points")
    );
}

#[test]
fn an_area_on_the_cement_and_the_wall_s_offset_from_its_plane() {
    use cupola::measure::FinishPath;
    let dir = temp_dir("measure-area");
    let spec = cupola_core::generate::arsenal::HallSpec::default();
    let door = spec.west_door;
    let mut app = app(dir.path(), DOOR_EYE, DOOR_TARGET);
    app.insert_resource(SceneSurvey::default());
    let cam = camera_matrix(&mut app);
    let fov = std::f32::consts::FRAC_PI_4;
    let pixel = |p: Vec3| cupola_core::visit::project(&cam, fov, VIEWPORT, p).expect("in view");
    // A rectangle on the cement infill, 0.1 m inside the wall's face at x = −5.1: 1 m × 1.2 m,
    // picked off the mesh's vertices.
    let x = -spec.half_width - 0.1;
    let corners = [
        Vec3::new(x, 0.4, door.center - 0.5),
        Vec3::new(x, 0.4, door.center + 0.5),
        Vec3::new(x, 1.6, door.center + 0.5),
        Vec3::new(x, 1.6, door.center - 0.5),
    ];
    for tool in [ToolMode::Area, ToolMode::Plane] {
        set_tool(&mut app, tool, false);
        for p in corners {
            click(&mut app, pixel(p));
        }
        app.world_mut().write_message(FinishPath);
        app.update();
    }
    let status = app.world().resource::<MeasureStatus>().0.clone();
    let list = app.world().resource::<Measurements>().clone();
    assert_eq!(list.items.len(), 1, "{status}");
    let MeasurementKind::Area { reading, plane, .. } = &list.items[0].kind else {
        panic!("not an area: {:?}", list.items[0])
    };
    // Picked through pixels, the corners are within a few millimetres of the design's.
    assert!((reading.plane_m2 - 1.2).abs() < 0.02, "{reading:?}");
    assert!(
        (reading.surface_m2 - reading.plane_m2).abs() < 0.002,
        "{reading:?}"
    );
    assert!(
        reading.coverage > 0.999 && (reading.perimeter_m - 4.4).abs() < 0.02,
        "{reading:?}"
    );
    let plane = plane.clone().expect("a plane");
    assert!(
        (plane.azimuth_deg().unwrap() - 90.0).abs() < 0.5,
        "{}",
        plane.describe()
    );
    assert!(plane.lean_mm_per_m() < 2.0, "{}", plane.describe());
    // The plane tool fitted the same plane; the wall's face beside the door stands 0.1 m in
    // front of it.
    let fitted = app.world().resource::<MeasureTool>().plane.clone();
    assert!(fitted.is_some(), "{status}");
    click(
        &mut app,
        pixel(Vec3::new(
            -spec.half_width,
            1.0,
            door.center - door.half_width - 0.6,
        )),
    );
    let list = app.world().resource::<Measurements>().clone();
    assert_eq!(
        list.items.len(),
        2,
        "{:?}",
        app.world().resource::<MeasureStatus>()
    );
    let MeasurementKind::PlaneOffset {
        reading, region, ..
    } = &list.items[1].kind
    else {
        panic!("not an offset: {:?}", list.items[1])
    };
    assert_eq!(region.len(), 4);
    assert!((reading.offset_m - 0.1).abs() < 0.003, "{reading:?}");
    // Kept and exported like the rest.
    let csv_path = dir.path().join("area.csv");
    cupola::measure::export_csv(&list, &csv_path).unwrap();
    let rows =
        cupola_core::visit::parse_measurements_csv(&std::fs::read_to_string(&csv_path).unwrap())
            .unwrap();
    assert_eq!(rows[0].kind, "area");
    assert_eq!(rows[1].kind, "plane_offset");
    assert!(rows[1].plane.contains("faces 90."), "{}", rows[1].plane);
    // And as GeoJSON in the scene's CRS and DXF, for GIS and CAD.
    let crs = app
        .world()
        .resource::<CurrentScene>()
        .0
        .georeference
        .crs
        .clone();
    let geojson = dir.path().join("area.geojson");
    cupola::measure::export(&list, &geojson, &crs).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&geojson).unwrap()).unwrap();
    assert_eq!(
        json["crs"]["properties"]["name"],
        "urn:ogc:def:crs:EPSG::2100"
    );
    assert_eq!(json["features"][0]["geometry"]["type"], "Polygon");
    assert_eq!(json["features"][1]["properties"]["kind"], "plane_offset");
    let dxf = dir.path().join("area.dxf");
    cupola::measure::export(&list, &dxf, &crs).unwrap();
    let text = std::fs::read_to_string(&dxf).unwrap();
    assert!(text.contains("AREA") && text.contains("OFFSET") && text.ends_with("EOF\n"));
    // Another tool drops the plane.
    app.world_mut()
        .resource_mut::<MeasureTool>()
        .choose(ToolMode::Plane);
    assert!(app.world().resource::<MeasureTool>().plane.is_none());
}

#[test]
fn a_note_pinned_on_the_wall_is_kept_in_the_session_and_exported() {
    let dir = temp_dir("measure-note");
    {
        let mut app = app(dir.path(), DOOR_EYE, DOOR_TARGET);
        set_tool(&mut app, ToolMode::Note, false);
        click(&mut app, VIEWPORT / 2.0);
        let mut list = app.world_mut().resource_mut::<Measurements>();
        let MeasurementKind::Note { text, photo, point } = &mut list.items[0].kind else {
            panic!("not a note")
        };
        assert!(
            (point.crs.e - 502_124.9).abs() < 1e-4,
            "on the cement: {:?}",
            point.crs
        );
        *text = "Cement, hard and grey; the\nreveal's stone behind it is sound.".into();
        *photo = Some("photos/door, west.jpg".into());
        list.items[0].name = "Infill".into();
        // Lengths in centimetres from now on, and for this scene's next session too.
        list.units = cupola_core::visit::Units::Centimetres;
        app.update();
    }
    let again = app(dir.path(), DOOR_EYE, DOOR_TARGET);
    assert_eq!(
        again.world().resource::<Measurements>().units,
        cupola_core::visit::Units::Centimetres
    );
    let list = again.world().resource::<Measurements>().clone();
    let MeasurementKind::Note { text, photo, .. } = &list.items[0].kind else {
        panic!("not a note after a restart: {:?}", list.items)
    };
    assert!(text.ends_with("is sound.") && photo.as_deref() == Some("photos/door, west.jpg"));
    let csv = dir.path().join("notes.csv");
    cupola::measure::export_csv(&list, &csv).unwrap();
    let rows = cupola_core::visit::parse_measurements_csv(&std::fs::read_to_string(&csv).unwrap())
        .unwrap();
    assert_eq!(
        (rows[0].name.as_str(), rows[0].kind.as_str()),
        ("Infill", "note")
    );
    assert_eq!(
        rows[0].text,
        "Cement, hard and grey; the\nreveal's stone behind it is sound."
    );
    assert_eq!(rows[0].photo, "photos/door, west.jpg");
    let geojson = dir.path().join("notes.geojson");
    cupola::measure::export(&list, &geojson, "GGRS87 / Greek Grid (EPSG:2100)").unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&geojson).unwrap()).unwrap();
    assert_eq!(json["features"][0]["geometry"]["type"], "Point");
    assert_eq!(
        json["features"][0]["properties"]["photo"],
        "photos/door, west.jpg"
    );
}

/// A session of `count` point measurements, each named by its number.
fn numbered_session(count: u32) -> Measurements {
    use cupola_core::visit::{Measurement, PickedPoint};
    Measurements {
        items: (0..count)
            .map(|k| Measurement {
                name: format!("P{k}"),
                kind: MeasurementKind::Point(PickedPoint {
                    crs: cupola_core::georef::Enh::new(502_130.0 + k as f64, 3_929_240.0, 1.0),
                    normal: [0.0, 1.0, 0.0],
                    source: PointSource::Surface,
                    uncertainty_m: 0.002,
                }),
            })
            .collect(),
        next: count,
        ..Default::default()
    }
}

/// Not a test of its own: the kill test runs it in a child process, where it saves a growing
/// session over and over until it is killed.
#[test]
#[ignore = "run by a_session_survives_a_kill_at_any_moment_of_a_save"]
fn session_writer_until_killed() {
    let Some(path) = std::env::var_os("CUPOLA_SESSION_WRITER") else {
        return;
    };
    for count in 1.. {
        cupola::session::write_session(Path::new(&path), "kill test", &numbered_session(count))
            .unwrap();
    }
}

#[test]
fn a_session_survives_a_kill_at_any_moment_of_a_save() {
    let dir = temp_dir("session-kill");
    let path = dir.path().join("kill.session.ron");
    cupola::session::write_session(&path, "kill test", &numbered_session(0)).unwrap();
    let mut seen = Vec::new();
    for round in 0..10u64 {
        let mut child = std::process::Command::new(std::env::current_exe().unwrap())
            .args([
                "--ignored",
                "--exact",
                "measure::session_writer_until_killed",
            ])
            .env("CUPOLA_SESSION_WRITER", &path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Killed at moments that fall anywhere in a save (each takes well under a millisecond
        // to a few milliseconds as the session grows).
        std::thread::sleep(std::time::Duration::from_millis(150 + 37 * round));
        child.kill().unwrap();
        child.wait().unwrap();
        // Whole, and consistent with itself: the last save that finished, never half of one.
        let m = cupola::session::read_session(&path)
            .expect("the session reads after a kill")
            .expect("the session is there");
        assert_eq!(m.next as usize, m.items.len());
        assert!(
            m.items
                .iter()
                .enumerate()
                .all(|(k, i)| i.name == format!("P{k}"))
        );
        seen.push(m.items.len());
    }
    // The writer got going between kills: the session grew.
    assert!(seen.iter().any(|n| *n > 0), "{seen:?}");
}
