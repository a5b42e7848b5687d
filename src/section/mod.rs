//! Sections and plans in the walkthrough: a cutting plane through what shows — level at a
//! height (a plan), plumb along the last distance measured (a section), or through the last
//! three points measured — drawn in the 3D view, and as a 2D drawing in the Section window
//! ([`window`]) where dimension lines are picked and which exports it at 1:N as PDF, SVG,
//! DXF or PNG, and its cut as GeoJSON in the CRS ([`cupola_core::drawing`]).
//!
//! Ask with [`CutSection`]; the cut and the lines beyond it are drawn in the background
//! (a [`Run`] on the job board: progress, cancel), from the surfaces shown at that moment
//! (a hotspot's state included; the comparison's copies left out), in the scene's local
//! frame. [`AddDimension`] adds a dimension line between two drawing points, [`ExportSection`]
//! writes the sheet where the session's exports go. The cut shows in the 3D view as an
//! orange outline with the plane's edge round it.
//!
//! Limits: the drawing is of the moment it was asked for; a hotspot switched after it is
//! not redrawn until asked again. The 2D view draws lines only; the shaded fabric beyond is
//! in the exports.

pub mod window;

use crate::look::{Look, original_mesh};
use crate::scene::{CurrentScene, SceneStatus};
use crate::tasks::Run;
use bevy::gizmos::config::GizmoConfigStore;
use bevy::prelude::*;
use cupola_core::drawing::{self, Drawing, DrawingOptions, Format, SheetOptions, View};
use cupola_core::geometry::Mesh as CoreMesh;
use cupola_core::progress::Progress;
use glam::DVec2;
use std::path::PathBuf;
use std::sync::Arc;

pub struct SectionPlugin;

impl Plugin for SectionPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<Section>()
            .add_message::<CutSection>()
            .add_message::<AddDimension>()
            .add_message::<ExportSection>()
            .add_systems(
                Update,
                (
                    start_section,
                    finish_section,
                    add_dimensions,
                    export_section,
                )
                    .chain(),
            )
            .add_systems(
                Update,
                draw_section_in_3d.run_if(resource_exists::<GizmoConfigStore>),
            );
        crate::tasks::list_on_job_board::<Section>(app);
    }
}

/// The section asked for, its drawing and its dimension lines.
#[derive(Resource)]
pub struct Section {
    pub run: Run<Drawing>,
    /// The last drawing made, and its dimensions (drawing coordinates).
    pub drawing: Option<Arc<Drawing>>,
    pub dimensions: Vec<(DVec2, DVec2)>,
    /// The scale of the exports, 1:N.
    pub scale: f64,
    /// What the last export or run did, in words.
    pub status: String,
}

impl Default for Section {
    fn default() -> Self {
        Section {
            run: Run::default(),
            drawing: None,
            dimensions: Vec::new(),
            scale: 50.0,
            status: String::new(),
        }
    }
}

crate::tasks::board_run!(Section, "Section");

/// Cut the scene as it shows by `View`.
#[derive(Message, Clone, Debug)]
pub struct CutSection(pub View);

/// A dimension line between two points of the drawing.
#[derive(Message, Clone, Copy, Debug)]
pub struct AddDimension(pub DVec2, pub DVec2);

/// Write the drawing, at the section's scale, in `format`: to `path`, or where the session's
/// exports go when `None`.
#[derive(Message, Clone, Debug)]
pub struct ExportSection {
    pub format: Format,
    pub path: Option<PathBuf>,
}

/// Every surface that shows, as core meshes in the local frame.
#[derive(bevy::ecs::system::SystemParam)]
pub struct ShownSurfaces<'w, 's> {
    meshes: Res<'w, Assets<Mesh>>,
    #[allow(clippy::type_complexity)]
    surfaces: Query<
        'w,
        's,
        (
            &'static Mesh3d,
            Option<&'static Look>,
            Option<&'static GlobalTransform>,
            Option<&'static InheritedVisibility>,
        ),
        Without<crate::hotspots::compare::CompareCopy>,
    >,
}

impl ShownSurfaces<'_, '_> {
    pub fn collect(&self) -> Vec<CoreMesh> {
        self.surfaces
            .iter()
            .filter(|(_, _, _, v)| v.is_none_or(|v| v.get()))
            .filter_map(|(mesh, look, at, _)| {
                let core = self
                    .meshes
                    .get(original_mesh(mesh, look))
                    .and_then(crate::scene::core_mesh)?;
                Some(match at {
                    Some(t) => core.transformed(&t.to_matrix()),
                    None => core,
                })
            })
            .collect()
    }
}

fn start_section(
    mut asks: MessageReader<CutSection>,
    scene: Option<Res<CurrentScene>>,
    status: Option<Res<SceneStatus>>,
    mut section: ResMut<Section>,
    surfaces: ShownSurfaces,
) {
    let Some(CutSection(view)) = asks.read().last().cloned() else {
        return;
    };
    let Some(scene) = scene else { return };
    if status.is_some_and(|s| !matches!(*s, SceneStatus::Ready { .. })) {
        section.status = "the scene is still loading".into();
        return;
    }
    let meshes = surfaces.collect();
    let georef = scene.0.georeference.clone();
    let options = DrawingOptions {
        scale: section.scale,
        shaded: false,
        ..Default::default()
    };
    let progress = Progress::default();
    let p = progress.clone();
    section.run.start(progress, move || {
        let refs: Vec<&CoreMesh> = meshes.iter().collect();
        drawing::drawing(&refs, &georef, &view, &options, &p)
            .map_err(|e| format!("{}: {e}", view.title()))
    });
    section.status = "cutting…".into();
}

fn finish_section(mut section: ResMut<Section>) {
    if let Some(d) = section.run.finish() {
        section.status = format!(
            "{}: {} cut lines, {} lines beyond",
            d.view.title(),
            d.cut.len(),
            d.beyond.len()
        );
        section.drawing = Some(Arc::new(d));
        section.dimensions.clear();
    } else if let crate::tasks::RunStatus::Failed(e) = &section.run.status {
        let e = e.clone();
        if section.status != e {
            section.status = e;
        }
    }
}

fn add_dimensions(mut adds: MessageReader<AddDimension>, mut section: ResMut<Section>) {
    for &AddDimension(a, b) in adds.read() {
        if a != b {
            section.dimensions.push((a, b));
        }
    }
}

fn export_section(
    mut asks: MessageReader<ExportSection>,
    mut section: ResMut<Section>,
    scene: Option<Res<CurrentScene>>,
    session: Option<Res<crate::session::SessionDir>>,
) {
    for ask in asks.read() {
        let Some(d) = section.drawing.clone() else {
            section.status = "nothing to export: cut a section first".into();
            continue;
        };
        let mut d = (*d).clone();
        d.dimensions = section.dimensions.clone();
        d.scale = section.scale;
        let path = ask.path.clone().unwrap_or_else(|| {
            let dir =
                crate::session::export_folder(session.as_deref(), scene.as_deref(), "drawings");
            let ext = match ask.format {
                Format::Pdf => "pdf",
                Format::Svg => "svg",
                Format::Png => "png",
                Format::Dxf => "dxf",
                Format::GeoJson => "geojson",
            };
            dir.join(format!("section.{ext}"))
        });
        let options = SheetOptions {
            scene: scene.as_ref().map(|s| s.0.name.clone()).unwrap_or_default(),
            ..SheetOptions::default()
        };
        let written = drawing::sheet(&d, &options).and_then(|sheet| {
            if let Some(dir) = path.parent() {
                std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            }
            let bytes = sheet.write(ask.format, options.dpi);
            cupola_core::io::write_atomic(&path, &bytes)
                .map_err(|e| format!("{}: {e}", path.display()))
                .map(|_| sheet.paper_name())
        });
        section.status = match written {
            Ok(paper) => format!("wrote {} (1:{} on {paper})", path.display(), section.scale),
            Err(e) => format!("could not export: {e}"),
        };
    }
}

/// The cut as an orange outline in the 3D view, and the plane's edge round it.
fn draw_section_in_3d(section: Res<Section>, mut gizmos: Gizmos) {
    let Some(d) = &section.drawing else { return };
    let at = |p: DVec2| drawing::local(d.frame.from_drawing(p, 0.0)).as_vec3();
    let cut = Color::srgb(1.0, 0.55, 0.1);
    for line in &d.cut {
        let pts: Vec<Vec3> = line.points.iter().map(|&p| at(p)).collect();
        if line.closed && pts.len() > 2 {
            gizmos.linestrip(pts.iter().copied().chain(std::iter::once(pts[0])), cut);
        } else {
            gizmos.linestrip(pts, cut);
        }
    }
    if d.frame.cut {
        let (lo, hi) = d.extent;
        let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y), lo];
        gizmos.linestrip(
            corners.into_iter().map(at),
            Color::srgba(1.0, 0.55, 0.1, 0.5),
        );
    }
}
