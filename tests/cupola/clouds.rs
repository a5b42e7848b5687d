//! Headless ECS tests of point clouds in the walkthrough: a LAZ scan opened as a scene, drawn
//! in pieces with levels of detail, hovered and clicked through bevy_picking, measured with
//! the file's own coordinates, and coloured by the density view.

use super::temp_dir;
use bevy::anti_alias::fxaa::Fxaa;
use bevy::asset::AssetPlugin;
use bevy::camera::visibility::VisibilityRange;
use bevy::mesh::{PrimitiveTopology, VertexAttributeValues};
use bevy::picking::pointer::{PointerAction, PointerButton, PointerId, PointerInput};
use bevy::prelude::*;
use cupola::cloud_pieces::{CloudPiece, SceneCloud};
use cupola::clouds::PointCloudPlugin;
use cupola::look::{Look, LookLayer};
use cupola::measure::{MeasurePlugin, MeasureTool, Measurements, ToolMode};
use cupola::navigation::NavCamera;
use cupola::scene::{CollisionWorld, CurrentScene, OpenScene, ScenePlugin, SceneStatus};
use cupola::session::{SessionDir, SessionPlugin};
use cupola::survey::{SceneSurvey, SurveyDisplay, SurveyPlugin};
use cupola_core::georef::Enh;
use cupola_core::visit::{MeasurementKind, PointSource};
use glam::DVec3;
use std::path::Path;

const E0: f64 = 502_341.0;
const N0: f64 = 3_929_207.0;
const H0: f64 = 12.0;
/// Points across and up the wall, 1 cm apart.
const ACROSS: usize = 400;
const UP: usize = 200;

/// A wall facing south in GGRS87, 4 m × 2 m, scanned every centimetre (80 000 points) at a
/// millimetre's step, its west half orange and its east half blue, as LAZ.
fn write_wall(path: &Path) {
    let mut w = super::las_writer(path, 2, 0.001, [E0, N0, H0]);
    for i in 0..ACROSS {
        for j in 0..UP {
            let (red, green, blue) = if i < ACROSS / 2 {
                (0xF000, 0x8000, 0x1000)
            } else {
                (0x2000, 0x4000, 0xE000)
            };
            w.write_point(las::Point {
                x: E0 - 2.0 + i as f64 * 0.01,
                y: N0 + 5.0,
                z: H0 + j as f64 * 0.01,
                color: Some(las::Color { red, green, blue }),
                ..Default::default()
            })
            .unwrap();
        }
    }
    w.close().unwrap();
}

const VIEWPORT: Vec2 = Vec2::new(1280.0, 720.0);

/// The same wall as an E57 scan, its coordinates as doubles and its intensities.
fn write_wall_e57(path: &Path) {
    use e57::{Record, RecordDataType, RecordName, RecordValue};
    let mut w = e57::E57Writer::from_file(path, "cupola-test").unwrap();
    let record = |name| Record {
        name,
        data_type: RecordDataType::F64,
    };
    let proto = vec![
        record(RecordName::CartesianX),
        record(RecordName::CartesianY),
        record(RecordName::CartesianZ),
        Record {
            name: RecordName::Intensity,
            data_type: RecordDataType::UNIT_F32,
        },
    ];
    let mut pc = w.add_pointcloud("wall", proto).unwrap();
    for i in 0..ACROSS {
        for j in 0..UP {
            pc.add_point(vec![
                RecordValue::Double(E0 - 2.0 + i as f64 * 0.01),
                RecordValue::Double(N0 + 5.0),
                RecordValue::Double(H0 + j as f64 * 0.01),
                RecordValue::Single((j % 10) as f32 / 10.0),
            ])
            .unwrap();
        }
    }
    pc.finalize().unwrap();
    w.finalize().unwrap();
}

/// The scene plugin, the survey, measure and point-cloud plugins and bevy_picking, with a
/// window, a pointer and a camera 5 m south of the wall's middle, looking at it; the wall
/// opened as a scene and loaded.
fn open_wall(dir: &Path) -> App {
    let laz = dir.join("wall.laz");
    write_wall(&laz);
    open(dir, &laz)
}

/// [`open_wall`] of the scan at `file`.
fn open(dir: &Path, file: &Path) -> App {
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, AssetPlugin::default(), TransformPlugin))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins((
            ScenePlugin,
            PointCloudPlugin,
            SurveyPlugin,
            MeasurePlugin,
            SessionPlugin,
            bevy::picking::PickingPlugin,
            bevy::picking::InteractionPlugin,
        ))
        .insert_resource(SessionDir(dir.join("session")));
    super::window_with_pointer(&mut app);
    app.world_mut().write_message(OpenScene(file.to_owned()));
    let mut frames = 0;
    while !app.world().resource::<SceneStatus>().is_ready() {
        app.update();
        frames += 1;
        let status = app.world().resource::<SceneStatus>().clone();
        assert!(
            frames < 2000 && !matches!(status, SceneStatus::Failed(_)),
            "{status:?}"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    // The origin is the plan's middle, rounded to the metre: the wall is the local z = 0 plane.
    super::spawn_nav_camera(&mut app, Vec3::new(0.0, 1.0, 5.0), Vec3::new(0.0, 1.0, 0.0));
    app.update();
    app
}

/// The file's points, as Cupola reads them.
fn file_points(file: &Path) -> Vec<DVec3> {
    cupola_core::io::cloud::read(file).unwrap().points
}

fn click(app: &mut App, window: Entity, at: Vec2) {
    let location = super::pointer_at(window, at);
    for action in [
        PointerAction::Move { delta: Vec2::X },
        PointerAction::Press(PointerButton::Primary),
        PointerAction::Release(PointerButton::Primary),
    ] {
        app.world_mut().write_message(PointerInput::new(
            PointerId::Mouse,
            location.clone(),
            action,
        ));
        app.update();
    }
    app.update();
}

fn window(app: &mut App) -> Entity {
    let mut q = app
        .world_mut()
        .query_filtered::<Entity, With<bevy::window::PrimaryWindow>>();
    q.single(app.world()).unwrap()
}

#[test]
fn a_laz_scan_opens_as_points_in_pieces_with_levels_of_detail_in_its_crs() {
    let dir = temp_dir("cloud-open");
    let mut app = open_wall(dir.path());
    let n = ACROSS * UP;
    assert_eq!(
        *app.world().resource::<SceneStatus>(),
        SceneStatus::Ready {
            triangles: 0,
            points: n
        }
    );
    let scene = &app.world().resource::<CurrentScene>().0;
    assert_eq!(scene.georeference.origin, Enh::new(E0, N0 + 5.0, H0));
    // Every point drawn once at the finest level, in pieces of at most 65 536; coarser
    // levels keep a quarter each, seen from farther.
    let mut q = app.world_mut().query::<(
        &CloudPiece,
        &Mesh3d,
        &VisibilityRange,
        Option<&MeshMaterial3d<StandardMaterial>>,
    )>();
    let meshes = app.world().resource::<Assets<Mesh>>();
    let mut finest = 0;
    let mut by_piece = std::collections::BTreeMap::<usize, Vec<(usize, usize, f32)>>::new();
    for (piece, mesh, range, material) in q.iter(app.world()) {
        assert!(material.is_some(), "a piece without the points' material");
        let m = meshes.get(&mesh.0).unwrap();
        assert_eq!(m.primitive_topology(), PrimitiveTopology::PointList);
        let count = m.count_vertices();
        if piece.level == 0 {
            finest += count;
            assert!(count <= cupola_core::visit::PIECE_POINTS);
            assert_eq!(range.start_margin.end, 0.0);
        }
        let Some(VertexAttributeValues::Unorm16x4(colours)) = m.attribute(Mesh::ATTRIBUTE_COLOR)
        else {
            panic!("no colours")
        };
        // The scan's own colours: orange or blue, nothing else.
        for c in colours.iter().step_by(97) {
            let c = c.map(|v| v as f32 / 65535.0);
            let orange = c[0] > 0.8 && c[2] < 0.01;
            let blue = c[2] > 0.7 && c[0] < 0.02;
            assert!(orange || blue, "{c:?}");
        }
        by_piece
            .entry(piece.piece)
            .or_default()
            .push((piece.level, count, range.start_margin.end));
    }
    assert_eq!(finest, n);
    assert!(by_piece.len() >= 2, "{} pieces", by_piece.len());
    for levels in by_piece.values_mut() {
        levels.sort_by_key(|l| l.0);
        assert!(levels.len() >= 3, "{levels:?}");
        for w in levels.windows(2) {
            assert!(
                w[1].1 * 4 <= w[0].1 + 4 && w[1].1 * 4 + 4 >= w[0].1,
                "{levels:?}"
            );
            assert!(w[1].2 > w[0].2, "{levels:?}");
        }
    }
    // The collision world holds the cloud, its box the wall's.
    let world = app.world().resource::<CollisionWorld>();
    assert_eq!(world.clouds.len(), 1);
    let b = world.bounds();
    assert!(
        (b.min.x + 2.0).abs() < 1e-4 && (b.max.y - 1.99).abs() < 1e-4,
        "{b:?}"
    );
}

#[test]
fn a_click_on_a_scan_reads_its_point_s_file_coordinates_and_two_give_their_distance() {
    let dir = temp_dir("cloud-pick");
    let mut app = open_wall(dir.path());
    let window = window(&mut app);
    let cloud = {
        let mut q = app.world_mut().query_filtered::<Entity, With<SceneCloud>>();
        q.single(app.world()).unwrap()
    };
    app.world_mut().resource_mut::<MeasureTool>().mode = ToolMode::Distance;
    let centre = VIEWPORT / 2.0;
    click(&mut app, window, centre);
    // The pointer is over the cloud: bevy_picking's hover names it.
    let hovered = app
        .world()
        .resource::<bevy::picking::hover::HoverMap>()
        .get(&PointerId::Mouse)
        .is_some_and(|hits| hits.contains_key(&cloud));
    assert!(hovered, "the cloud is not hovered");
    // 100 pixels to the right: 57.5 cm at 5 m under a 45° field on 720 lines.
    click(&mut app, window, centre + Vec2::new(100.0, 0.0));
    let list = app.world().resource::<Measurements>().clone();
    assert_eq!(
        list.items.len(),
        1,
        "{:?}",
        app.world().resource::<cupola::measure::MeasureStatus>()
    );
    let MeasurementKind::Distance { a, b, reading } = &list.items[0].kind else {
        panic!("not a distance: {:?}", list.items[0].kind)
    };
    let points = file_points(&dir.path().join("wall.laz"));
    // The first is the point at the wall's middle, 1 m up: its index and its coordinates
    // exactly as the file gives them.
    let k = ACROSS / 2 * UP + UP / 2;
    assert_eq!(
        a.source,
        PointSource::ScanPoint {
            cloud: "wall.laz".into(),
            index: k as u64
        }
    );
    assert_eq!(a.crs, Enh::new(points[k].x, points[k].y, points[k].z));
    let PointSource::ScanPoint { index, .. } = b.source.clone() else {
        panic!("{:?}", b.source)
    };
    let q = points[index as usize];
    assert_eq!(b.crs, Enh::new(q.x, q.y, q.z));
    // 57 or 58 points east on the same row: the one nearest the cursor's ray.
    let east = (q.x - points[k].x) / 0.01;
    assert!(
        (east - 57.5).abs() <= 1.0 && q.z == points[k].z,
        "{east} {q}"
    );
    assert!((reading.distance_3d - (q - points[k]).length()).abs() < 1e-9);
    assert!(
        reading.delta_h.abs() < 1e-9 && (reading.horizontal - reading.distance_3d).abs() < 1e-9
    );
}

#[test]
fn the_density_view_colours_a_scan_s_points_and_gives_them_back() {
    let dir = temp_dir("cloud-density");
    let mut app = open_wall(dir.path());
    // Survey points on the west half of the wall only.
    let georef = app
        .world()
        .resource::<CurrentScene>()
        .0
        .georeference
        .clone();
    let points = (0..20)
        .map(|i| cupola_core::survey::SurveyPoint {
            id: format!("P{i}"),
            position: Enh::new(E0 - 1.5 + 0.05 * i as f64, N0 + 5.0, H0 + 1.0),
            code: String::new(),
        })
        .collect();
    app.insert_resource(SceneSurvey::new(points, 5.0, &georef));
    // A view of a scene with a cloud draws without multisampling (FXAA instead), so each
    // point is a whole pixel; without the cloud it multisamples again.
    let view = app
        .world_mut()
        .spawn((Camera3d::default(), NavCamera::default()))
        .id();
    app.update();
    assert_eq!(app.world().get::<Msaa>(view), Some(&Msaa::Off));
    assert!(app.world().get::<Fxaa>(view).is_some());
    let coloured = |app: &mut App| {
        let mut q = app
            .world_mut()
            .query_filtered::<Option<&Look>, With<CloudPiece>>();
        q.iter(app.world())
            .all(|l| l.is_some_and(|l| l.has(LookLayer::Density)))
    };
    // Cancelled (as the status bar does), the colouring stays off until the view comes on
    // again.
    app.world_mut().resource_mut::<SurveyDisplay>().density = true;
    app.update();
    app.world_mut()
        .resource_mut::<cupola::clouds::CloudDensities>()
        .run
        .cancel();
    for _ in 0..20 {
        app.update();
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    assert!(!coloured(&mut app));
    app.world_mut().resource_mut::<SurveyDisplay>().density = false;
    app.update();
    app.world_mut().resource_mut::<SurveyDisplay>().density = true;
    // Worked out in the background: the first frame starts it and colours nothing, the
    // frames go on meanwhile, then every piece is coloured.
    app.update();
    assert!(
        app.world()
            .resource::<cupola::clouds::CloudDensities>()
            .run
            .is_running()
    );
    assert!(!coloured(&mut app));
    for _ in 0..2000 {
        app.update();
        if coloured(&mut app) {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    app.update();
    let mut q = app.world_mut().query::<(&CloudPiece, Option<&Look>)>();
    let all: Vec<_> = q.iter(app.world()).map(|(p, l)| (*p, l.cloned())).collect();
    assert!(!all.is_empty());
    for (p, look) in &all {
        assert!(
            look.as_ref().is_some_and(|l| l.has(LookLayer::Density)),
            "piece {p:?} is not coloured"
        );
    }
    // Points near the survey points take the ramp's upper colours, the east half its bottom.
    let mut q = app.world_mut().query::<(&CloudPiece, &Mesh3d)>();
    let meshes = app.world().resource::<Assets<Mesh>>();
    let full = app.world().resource::<cupola::survey::DensityLegend>().full;
    let none = cupola_core::survey::density_colour(0.0, full);
    let (mut bare, mut covered) = (0, 0);
    for (_, mesh) in q.iter(app.world()) {
        let m = meshes.get(&mesh.0).unwrap();
        let Some(VertexAttributeValues::Unorm16x4(colours)) = m.attribute(Mesh::ATTRIBUTE_COLOR)
        else {
            panic!("no colours")
        };
        for c in colours {
            let c = c.map(|v| v as f32 / 65535.0);
            if (c[0] - none[0]).abs() + (c[1] - none[1]).abs() + (c[2] - none[2]).abs() < 1e-4 {
                bare += 1;
            } else {
                covered += 1;
            }
        }
    }
    assert!(full > 0.05, "the ramp's top: {full}");
    assert!(bare > 0 && covered > 0, "{bare} bare, {covered} covered");
    app.world_mut().resource_mut::<SurveyDisplay>().density = false;
    app.update();
    app.update();
    let mut q = app.world_mut().query::<(&CloudPiece, Option<&Look>)>();
    for (p, look) in q.iter(app.world()) {
        assert!(
            !look.is_some_and(|l| l.has(LookLayer::Density)),
            "piece {p:?} is still coloured"
        );
    }
    let mut q = app.world_mut().query_filtered::<Entity, With<SceneCloud>>();
    let cloud = q.single(app.world()).unwrap();
    app.world_mut().despawn(cloud);
    app.update();
    assert_eq!(app.world().get::<Msaa>(view), Some(&Msaa::default()));
    assert!(app.world().get::<Fxaa>(view).is_none());
}

#[test]
fn an_e57_scan_opens_the_same_way_and_a_click_reads_its_point_exactly() {
    let dir = temp_dir("cloud-e57");
    let e57 = dir.path().join("wall.e57");
    write_wall_e57(&e57);
    let mut app = open(dir.path(), &e57);
    assert_eq!(
        *app.world().resource::<SceneStatus>(),
        SceneStatus::Ready {
            triangles: 0,
            points: ACROSS * UP
        }
    );
    // Its intensities drawn as greys.
    let world = app.world().resource::<CollisionWorld>();
    let greys: std::collections::BTreeSet<[u8; 3]> =
        world.clouds[0].1.colors.iter().copied().collect();
    assert_eq!(greys.len(), 10, "{greys:?}");
    assert!(greys.iter().all(|c| c[0] == c[1] && c[1] == c[2]));
    app.world_mut().resource_mut::<MeasureTool>().mode = ToolMode::Point;
    let window = window(&mut app);
    click(&mut app, window, VIEWPORT / 2.0);
    let list = app.world().resource::<Measurements>().clone();
    let MeasurementKind::Point(p) = &list.items[0].kind else {
        panic!("not a point: {:?}", list.items)
    };
    let k = ACROSS / 2 * UP + UP / 2;
    let points = file_points(&e57);
    assert_eq!(
        p.source,
        PointSource::ScanPoint {
            cloud: "wall.e57".into(),
            index: k as u64
        }
    );
    assert_eq!(p.crs, Enh::new(points[k].x, points[k].y, points[k].z));
    // Doubles in the file: the numbers written, to the last bit.
    assert_eq!(p.crs, Enh::new(E0, N0 + 5.0, H0 + 1.0));
}
