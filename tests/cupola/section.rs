//! The section plugin, headless: a plan and a section of the bundled hall cut in the
//! background from the surfaces that show, the same drawing the command line makes,
//! dimension lines, exports, a bad view, a cancel.

use super::{root, temp_dir};
use bevy::prelude::*;
use cupola::scene::{CurrentScene, SceneStatus};
use cupola::section::{AddDimension, CutSection, ExportSection, Section, SectionPlugin};
use cupola_core::drawing::{self, DrawingOptions, Format, View};
use cupola_core::progress::Progress;
use glam::DVec2;
use std::time::Duration;

/// The hall as it shows today (the proposals hidden), as mesh entities.
fn app() -> App {
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let mut app = App::new();
    app.add_plugins((MinimalPlugins, bevy::asset::AssetPlugin::default()))
        .init_asset::<Mesh>()
        .init_asset::<StandardMaterial>()
        .add_plugins(SectionPlugin)
        .insert_resource(SceneStatus::Ready {
            triangles: 0,
            points: 0,
        })
        .insert_resource(CurrentScene(scene));
    super::spawn_hall_today(&mut app);
    app.update();
    app
}

fn wait(app: &mut App) {
    let mut frames = 0;
    while app.world().resource::<Section>().run.is_running() {
        app.update();
        std::thread::sleep(Duration::from_millis(2));
        frames += 1;
        assert!(frames < 5000, "the section never came");
    }
    app.update();
}

fn cut_length(d: &cupola_core::drawing::Drawing) -> f64 {
    d.cut.iter().map(cupola_core::drawing::Line::length).sum()
}

#[test]
fn a_plan_of_what_shows_is_cut_in_the_background_dimensioned_and_exported() {
    let mut app = app();
    app.world_mut()
        .write_message(CutSection(View::Plan { height: 1.5 }));
    app.update();
    assert!(app.world().resource::<Section>().run.is_running());
    wait(&mut app);
    let section = app.world().resource::<Section>();
    let d = section.drawing.clone().expect("a drawing");
    assert!(
        section.status.contains("Plan cut at H 1.500 m"),
        "{}",
        section.status
    );

    // The same drawing as the command line's, from the scene file's own meshes.
    let scene = cupola_core::scene::load(&root().join("scenes/neoria.ron")).unwrap();
    let placed = cupola_core::restoration::placed_meshes(&scene).unwrap();
    let shown = cupola_core::restoration::shown_meshes(&scene, &placed, None);
    let meshes: Vec<_> = shown.iter().map(|m| &m.mesh).collect();
    let cli = drawing::drawing(
        &meshes,
        &scene.georeference,
        &View::Plan { height: 1.5 },
        &DrawingOptions {
            shaded: false,
            ..Default::default()
        },
        &Progress::default(),
    )
    .unwrap();
    assert_eq!(d.cut.len(), cli.cut.len());
    assert!((cut_length(&d) - cut_length(&cli)).abs() < 1e-6);

    // A dimension across the hall, inner face to inner face, and the exports.
    let east = scene.georeference.origin.e;
    let (a, b) = (
        DVec2::new(east - 5.0, scene.georeference.origin.n + 20.0),
        DVec2::new(east + 5.0, scene.georeference.origin.n + 20.0),
    );
    app.world_mut().write_message(AddDimension(a, b));
    app.world_mut().write_message(AddDimension(a, a));
    app.update();
    assert_eq!(app.world().resource::<Section>().dimensions, vec![(a, b)]);
    let dir = temp_dir("section");
    for (format, name) in [(Format::Dxf, "plan.dxf"), (Format::Pdf, "plan.pdf")] {
        app.world_mut().write_message(ExportSection {
            format,
            path: Some(dir.path().join(name)),
        });
        app.update();
        let status = &app.world().resource::<Section>().status;
        assert!(
            status.starts_with("wrote ") && status.contains("1:50"),
            "{status}"
        );
    }
    let dxf = std::fs::read_to_string(dir.path().join("plan.dxf")).unwrap();
    assert!(
        dxf.contains("DIMENSIONS") && dxf.contains("10.000 m"),
        "the dimension's label"
    );
    assert!(
        std::fs::read(dir.path().join("plan.pdf"))
            .unwrap()
            .starts_with(b"%PDF")
    );
}

#[test]
fn a_section_along_a_line_a_bad_line_and_a_cancel_each_say_what_happened() {
    let mut app = app();
    // Nothing to export before a cut.
    app.world_mut().write_message(ExportSection {
        format: Format::Svg,
        path: None,
    });
    app.update();
    assert!(
        app.world()
            .resource::<Section>()
            .status
            .contains("cut a section first")
    );
    let o = app.world().resource::<CurrentScene>().0.georeference.origin;
    let (from, to) = (
        DVec2::new(o.e - 8.0, o.n + 22.0),
        DVec2::new(o.e + 8.0, o.n + 22.0),
    );
    app.world_mut()
        .write_message(CutSection(View::Section { from, to }));
    app.update();
    wait(&mut app);
    let d = app.world().resource::<Section>().drawing.clone().unwrap();
    // Across the hall: both walls and the vault, 16 m of chainage.
    assert!(d.frame.cut && !d.cut.is_empty());
    assert!(
        d.cut
            .iter()
            .flat_map(|l| &l.points)
            .all(|p| p.x >= -1e-9 && p.x <= 16.0 + 1e-9)
    );
    let top = d
        .cut
        .iter()
        .flat_map(|l| &l.points)
        .map(|p| p.y)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(top > o.h + 12.0, "the vault's extrados at {top}");
    // A line of no length: the run fails and says why; the last drawing stays.
    app.world_mut()
        .write_message(CutSection(View::Section { from, to: from }));
    app.update();
    wait(&mut app);
    let section = app.world().resource::<Section>();
    assert!(
        section
            .status
            .contains("the section's two ends are the same point"),
        "{}",
        section.status
    );
    assert!(section.drawing.is_some());
    // Cancelled, nothing is kept of it.
    app.world_mut()
        .write_message(CutSection(View::Plan { height: 3.0 }));
    app.update();
    app.world_mut().resource_mut::<Section>().run.cancel();
    app.update();
    let section = app.world().resource::<Section>();
    assert_eq!(section.run.status, cupola::tasks::RunStatus::Cancelled);
    assert_eq!(
        section.drawing.as_ref().unwrap().view,
        View::Section { from, to }
    );
}
