//! The dome plugin: curvature and zones of a frescoed dome, computed in the background and
//! shown on the model.
//!
//! A scene that names its dome (`dome: (node: "…", scale: 100.0)`) is segmented as soon as
//! its models are in place. Otherwise send [`RunSegmentation`] and the plugin takes the
//! dome's surface (the entity marked [`DomeSurface`], else the mesh with the most
//! triangles: the shell, not its drum), copies
//! it into the scene's local frame and runs [`cupola_core::dome::segment_dome`] on the
//! `AsyncComputeTaskPool`, so the walkthrough keeps its frame rate. [`DomeAnalysis`] holds
//! the options, the task's progress and the last finished result; [`CancelSegmentation`]
//! stops a run, and a cancelled or failed run leaves the previous result as it was, never a
//! partial one.
//!
//! [`DomeOverlay`] chooses what the surface shows: its own material, the Gaussian or mean
//! curvature in the study's diverging map ([`cupola_core::raster::ColourScale`], |v|≈0 in
//! green), or the zones in distinct colours; and whether the contours, the sign-change
//! contour and the zone boundaries are drawn (retained gizmos, no per-frame cost). The
//! Dome window in [`crate::dome::window`] drives all of it and writes the zone names.
//!
//! The overlay is the [`LookLayer::DomeOverlay`] layer of the look plugin ([`crate::look`]),
//! the highest: over the density view on the dome, and handing the surface back to whatever
//! lies under it (the density view, or the surface's own look) when set back to the surface.
//!
//! [`development`] develops the segmented dome (AMOP) in the background and links the
//! development to the dome; [`development_window`] is its window.
//!
//! A dome rebuilt from a survey ([`crate::reconstruction`]) whose node is the scene's dome
//! takes its place here too: it is marked and segmented as soon as it is swapped in, and when
//! the reconstruction is put away the scene's own dome is segmented again; a surface hidden by
//! a reconstruction is never the one segmented.
//!
//! Limits: one dome at a time; colours are per vertex, so the curvature map is as fine as
//! the mesh.

pub mod development;
pub mod development_window;
pub mod window;

use crate::look::{Look, LookLayer, LookRequest, original_mesh};
use crate::scene::SceneSystems;
use crate::tasks::Run;
use bevy::prelude::*;
use cupola_core::dome::{SegmentError, SegmentOptions, Segmentation, segment_dome};
use cupola_core::progress::Progress;
use cupola_core::raster::{ColourScale, rgba, zone_colour};
use std::sync::Arc;

pub struct DomePlugin;

impl Plugin for DomePlugin {
    fn build(&self, app: &mut App) {
        crate::tasks::list_on_job_board::<DomeAnalysis>(app);
        if !app.is_plugin_added::<crate::look::LookPlugin>() {
            app.add_plugins(crate::look::LookPlugin);
        }
        app.add_message::<RunSegmentation>()
            .add_message::<CancelSegmentation>()
            .init_resource::<DomeAnalysis>()
            .init_resource::<DomeOverlay>()
            .add_systems(
                Update,
                (
                    follow_scene_dome,
                    follow_reconstructed_dome,
                    start_segmentation,
                    cancel_segmentation,
                    finish_segmentation,
                    apply_overlay.run_if(resource_exists::<Assets<StandardMaterial>>),
                    draw_lines.run_if(resource_exists::<Assets<GizmoAsset>>),
                )
                    .chain()
                    .after(SceneSystems),
            );
    }
}

/// Marks the surface to segment when a scene has several large meshes.
#[derive(Component, Clone, Copy, Debug, Default)]
pub struct DomeSurface;

/// Segment the dome (with [`DomeAnalysis::options`]); a run in progress is replaced.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct RunSegmentation;

/// Stop the run in progress; its partial work is dropped.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct CancelSegmentation;

/// A finished analysis, in the scene's local frame.
#[derive(Debug)]
pub struct DomeResult {
    /// The entity whose mesh was segmented, and its name.
    pub entity: Entity,
    pub name: String,
    pub segmentation: Segmentation,
    pub gaussian_scale: ColourScale,
    pub mean_scale: ColourScale,
    /// Seconds the background task took.
    pub seconds: f32,
    /// The surface as it was segmented (local frame), for exports.
    pub mesh: Arc<cupola_core::geometry::Mesh>,
}

/// The analysis: options, the run in progress, the last result.
#[derive(Resource, Default)]
pub struct DomeAnalysis {
    pub options: SegmentOptions,
    pub run: Run<DomeResult, SegmentError>,
    pub result: Option<Arc<DomeResult>>,
    /// Counts finished results, so views know when to redraw.
    pub generation: u64,
}

impl DomeAnalysis {
    /// Takes `segmentation` of the same surface in place of the last result's (the zones a
    /// development's budget loop ended with: the curvature is the same, some cells have more
    /// fuses), so the overlays and the zone table show it; returns the new generation.
    /// Nothing changes without a result.
    pub fn adopt(&mut self, segmentation: Segmentation) -> u64 {
        if let Some(old) = self.result.take() {
            self.result = Some(Arc::new(DomeResult {
                entity: old.entity,
                name: old.name.clone(),
                segmentation,
                gaussian_scale: old.gaussian_scale,
                mean_scale: old.mean_scale,
                seconds: old.seconds,
                mesh: old.mesh.clone(),
            }));
            self.generation += 1;
        }
        self.generation
    }
}

/// Writes the result's zone file, zone table and images into `dir` on the async compute
/// pool; `status` says where it stands ("writing…", the folder, or the error).
pub fn export_zones(
    result: Arc<DomeResult>,
    dir: std::path::PathBuf,
    status: Arc<std::sync::Mutex<String>>,
) {
    crate::tasks::export_in_background(dir, status, move |dir| {
        cupola_core::dome::write_zone_report(&result.mesh, &result.segmentation, dir)
    });
}

/// What the dome's surface shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DomeView {
    /// Its own material (the fresco).
    #[default]
    Surface,
    Gaussian,
    Mean,
    Zones,
}

#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct DomeOverlay {
    pub view: DomeView,
    pub contours: bool,
    pub boundaries: bool,
    pub labels: bool,
    /// Short strokes along the principal direction of strongest bending.
    pub directions: bool,
}

impl DomeOverlay {
    /// Whether it shows anything of a segmentation (a curvature or zone view, the
    /// directions), so that a render or a start-up view has to wait for one.
    pub fn needs_segmentation(&self) -> bool {
        self.view != DomeView::Surface || self.directions
    }
}

impl Default for DomeOverlay {
    fn default() -> Self {
        DomeOverlay {
            view: DomeView::Surface,
            contours: true,
            boundaries: true,
            labels: true,
            directions: false,
        }
    }
}

/// The lines drawn over the dome.
#[derive(Component)]
pub struct DomeLines;

/// A scene that names its dome has it marked and segmented once its models are in place,
/// at the scene's drawing scale.
#[allow(clippy::too_many_arguments)]
fn follow_scene_dome(
    mut commands: Commands,
    scene: Option<Res<crate::scene::CurrentScene>>,
    status: Option<Res<crate::scene::SceneStatus>>,
    mut analysis: ResMut<DomeAnalysis>,
    mut run: MessageWriter<RunSegmentation>,
    mut started: Local<bool>,
    surfaces: Query<Entity, (With<Mesh3d>, Without<DomeSurface>)>,
    names: Query<&Name>,
    parents: Query<&ChildOf>,
) {
    let (Some(scene), Some(status)) = (scene, status) else {
        return;
    };
    if scene.is_changed() {
        // Another scene: the last one's dome analysis no longer applies.
        analysis.run.reset();
        if analysis.result.take().is_some() {
            analysis.generation += 1;
        }
        *started = false;
    }
    let Some(dome) = &scene.0.dome else {
        return;
    };
    if !status.is_ready() || *started {
        return;
    }
    for e in &surfaces {
        if is_node(e, &dome.node, &names, &parents) {
            commands.entity(e).insert(DomeSurface);
        }
    }
    analysis.options.scale = dome.scale;
    *started = true;
    run.write(RunSegmentation);
}

/// A reconstructed node named as the scene's dome is the dome now: marked and segmented when
/// it is swapped in. When the reconstruction goes (its parts despawned, the scene's dome shown
/// again), the scene's dome is segmented again.
fn follow_reconstructed_dome(
    mut commands: Commands,
    scene: Option<Res<crate::scene::CurrentScene>>,
    added: Query<(Entity, &Name), Added<crate::reconstruction::ReconstructedPart>>,
    mut restored: RemovedComponents<crate::reconstruction::ReplacedByReconstruction>,
    marked: Query<(), With<DomeSurface>>,
    children: Query<&Children>,
    mut run: MessageWriter<RunSegmentation>,
) {
    let Some(dome) = scene.as_ref().and_then(|s| s.0.dome.as_ref()) else {
        restored.clear();
        return;
    };
    let mut segment = false;
    for (e, name) in &added {
        if name.as_str() == dome.node {
            commands.entity(e).insert(DomeSurface);
            segment = true;
        }
    }
    for e in restored.read() {
        let holds_dome = std::iter::once(e)
            .chain(children.iter_descendants(e))
            .any(|d| marked.contains(d));
        segment |= holds_dome;
    }
    if segment {
        run.write(RunSegmentation);
    }
}

/// Whether entity `e` is, or lies under, the glTF node named `node` (a node's primitives
/// are its children).
pub(crate) fn is_node(
    e: Entity,
    node: &str,
    names: &Query<&Name>,
    parents: &Query<&ChildOf>,
) -> bool {
    std::iter::once(e)
        .chain(parents.iter_ancestors(e))
        .any(|a| names.get(a).is_ok_and(|n| n.as_str() == node))
}

/// A Bevy mesh as the core's, placed by `transform` in the scene's local frame.
pub(crate) fn local_mesh(
    mesh: &Mesh,
    transform: &GlobalTransform,
) -> Option<cupola_core::geometry::Mesh> {
    let mut core = crate::scene::core_mesh(mesh)?;
    for p in &mut core.positions {
        *p = transform.transform_point(*p);
    }
    Some(core)
}

/// The surface to segment: the marked one, else the mesh with the most triangles; never one
/// a reconstruction hides (`hidden`).
fn dome_surface(
    surfaces: &Query<(Entity, &Mesh3d, &GlobalTransform, Has<DomeSurface>)>,
    meshes: &Assets<Mesh>,
    hidden: impl Fn(Entity) -> bool,
) -> Option<(Entity, cupola_core::geometry::Mesh)> {
    let mut best: Option<(Entity, cupola_core::geometry::Mesh, bool)> = None;
    for (e, mesh, transform, marked) in surfaces {
        if hidden(e) {
            continue;
        }
        let Some(m) = meshes.get(&mesh.0) else {
            continue;
        };
        let Some(core) = local_mesh(m, transform) else {
            continue;
        };
        let better = match &best {
            None => true,
            Some((_, b, b_marked)) => {
                (marked && !b_marked)
                    || (marked == *b_marked && core.triangle_count() > b.triangle_count())
            }
        };
        if better {
            best = Some((e, core, marked));
        }
    }
    best.map(|(e, m, _)| (e, m))
}

fn start_segmentation(
    mut requests: MessageReader<RunSegmentation>,
    mut analysis: ResMut<DomeAnalysis>,
    surfaces: Query<(Entity, &Mesh3d, &GlobalTransform, Has<DomeSurface>)>,
    names: Query<&Name>,
    parents: Query<&ChildOf>,
    replaced: Query<(), With<crate::reconstruction::ReplacedByReconstruction>>,
    meshes: Option<Res<Assets<Mesh>>>,
) {
    if requests.read().count() == 0 {
        return;
    }
    let hidden = |e: Entity| {
        std::iter::once(e)
            .chain(parents.iter_ancestors(e))
            .any(|a| replaced.contains(a))
    };
    let Some((entity, mesh)) = meshes
        .as_deref()
        .and_then(|m| dome_surface(&surfaces, m, hidden))
    else {
        analysis.run.fail("no surface to segment in this scene");
        return;
    };
    // glTF primitives are children of the named node ("node.material" names the primitive).
    let name = parents
        .iter_ancestors(entity)
        .chain(std::iter::once(entity))
        .find_map(|e| names.get(e).ok())
        .map_or_else(|| format!("{entity}"), |n| n.as_str().to_owned());
    // With the principal directions, for the Dome window to show.
    let options = SegmentOptions {
        directions: true,
        ..analysis.options.clone()
    };
    let progress = Progress::default();
    let shared = progress.clone();
    analysis.run.start(progress, move || {
        let start = std::time::Instant::now();
        let segmentation = segment_dome(&mesh, &options, &shared)?;
        let area = &segmentation.curvature.area;
        Ok(DomeResult {
            entity,
            name,
            gaussian_scale: ColourScale::for_values(&segmentation.curvature.gaussian, area),
            mean_scale: ColourScale::for_values(&segmentation.curvature.mean, area),
            segmentation,
            seconds: start.elapsed().as_secs_f32(),
            mesh: Arc::new(mesh),
        })
    });
}

fn cancel_segmentation(
    mut requests: MessageReader<CancelSegmentation>,
    mut analysis: ResMut<DomeAnalysis>,
) {
    if requests.read().count() > 0 {
        analysis.run.cancel();
    }
}

fn finish_segmentation(mut analysis: ResMut<DomeAnalysis>) {
    if let Some(result) = analysis.run.finish() {
        analysis.result = Some(Arc::new(result));
        analysis.generation += 1;
    }
}

/// Vertex colours of the mesh for a view; zones are per triangle, so the mesh is unshared.
fn coloured(original: &Mesh, result: &DomeResult, view: DomeView) -> Option<Mesh> {
    let seg = &result.segmentation;
    let field = |values: &[f64], scale: &ColourScale| -> Vec<[f32; 4]> {
        values.iter().map(|v| rgba(scale.colour(*v))).collect()
    };
    let mut mesh = original.clone();
    let count = mesh.count_vertices();
    match view {
        DomeView::Surface => return None,
        DomeView::Gaussian | DomeView::Mean => {
            let colours = if view == DomeView::Gaussian {
                field(&seg.curvature.gaussian, &result.gaussian_scale)
            } else {
                field(&seg.curvature.mean, &result.mean_scale)
            };
            if colours.len() != count {
                return None;
            }
            mesh.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
        }
        DomeView::Zones => {
            mesh.duplicate_vertices();
            let colours: Vec<[f32; 4]> = (0..mesh.count_vertices())
                .map(|v| {
                    let zone = seg.zone_of_face.get(v / 3).copied().unwrap_or(0);
                    rgba(zone_colour(zone as usize))
                })
                .collect();
            mesh.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
        }
    }
    Some(mesh)
}

/// What the overlay last showed, and on which surface.
#[derive(Default)]
struct Applied {
    view: Option<(DomeView, u64)>,
    shown_on: Option<Entity>,
}

fn apply_overlay(
    analysis: Res<DomeAnalysis>,
    overlay: Res<DomeOverlay>,
    mut applied: Local<Applied>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    surfaces: Query<(&Mesh3d, Option<&Look>)>,
    mut looks: MessageWriter<LookRequest>,
) {
    let want = (overlay.view, analysis.generation);
    if applied.view == Some(want) {
        return;
    }
    // Hand back the surface shown before (the result may be of another surface now).
    if let Some(e) = applied.shown_on.take() {
        looks.write(LookRequest::clear(e, LookLayer::DomeOverlay));
    }
    let Some(result) = &analysis.result else {
        applied.view = Some(want);
        return;
    };
    let Ok((mesh, look)) = surfaces.get(result.entity) else {
        applied.view = Some(want);
        return;
    };
    if overlay.view == DomeView::Surface {
        applied.view = Some(want);
        return;
    }
    let Some(original) = meshes.get(original_mesh(mesh, look)) else {
        // Still loading: try again next frame.
        return;
    };
    let Some(colours) = coloured(original, result, overlay.view) else {
        applied.view = Some(want);
        return;
    };
    let colours = meshes.add(colours);
    // Unlit and two-sided: the colours read the same from inside and from above.
    let material = materials.add(StandardMaterial {
        base_color: Color::WHITE,
        unlit: true,
        double_sided: true,
        cull_mode: None,
        ..default()
    });
    looks.write(LookRequest::set(
        result.entity,
        LookLayer::DomeOverlay,
        Some(colours),
        material,
    ));
    applied.shown_on = Some(result.entity);
    applied.view = Some(want);
}

fn draw_lines(
    mut commands: Commands,
    analysis: Res<DomeAnalysis>,
    overlay: Res<DomeOverlay>,
    mut drawn: Local<Option<(DomeOverlay, u64)>>,
    mut gizmo_assets: ResMut<Assets<GizmoAsset>>,
    old: Query<Entity, With<DomeLines>>,
) {
    let want = (*overlay, analysis.generation);
    if *drawn == Some(want) {
        return;
    }
    *drawn = Some(want);
    for e in &old {
        commands.entity(e).despawn();
    }
    let Some(result) = &analysis.result else {
        return;
    };
    let seg = &result.segmentation;
    let strip = |g: &mut GizmoAsset, points: &[glam::DVec3], closed: bool, colour: Color| {
        let mut pts: Vec<Vec3> = points.iter().map(|p| p.as_vec3()).collect();
        if closed && let Some(first) = pts.first().copied() {
            pts.push(first);
        }
        g.linestrip(pts, colour);
    };
    let mut spawn = |g: GizmoAsset, width: f32| {
        commands.spawn((
            Gizmo {
                handle: gizmo_assets.add(g),
                line_config: GizmoLineConfig { width, ..default() },
                depth_bias: -0.02,
            },
            DomeLines,
        ));
    };
    if overlay.contours {
        let mut g = GizmoAsset::default();
        for c in &seg.contours {
            for l in &c.polylines {
                strip(&mut g, &l.points, l.closed, Color::srgb(0.2, 0.2, 0.2));
            }
        }
        spawn(g, 1.5);
        let mut g = GizmoAsset::default();
        for l in &seg.sign_change_lines {
            strip(&mut g, &l.points, l.closed, Color::WHITE);
        }
        spawn(g, 4.0);
    }
    if overlay.boundaries {
        let mut g = GizmoAsset::default();
        for z in &seg.zones {
            for l in &z.boundary {
                strip(&mut g, l, true, Color::BLACK);
            }
        }
        spawn(g, 2.5);
    }
    if overlay.directions {
        spawn(direction_strokes(&result.mesh, &seg.curvature), 2.0);
    }
}

/// About this many strokes show the principal directions, whatever the mesh's size.
pub const DIRECTION_STROKES: usize = 3000;

/// A stroke through every so many vertices along the principal direction of strongest
/// bending (the larger |κ|), as long as about two thirds of the spacing between strokes.
/// Near-umbilic vertices (|κ₁ − κ₂| under a tenth of |κ₁| + |κ₂|), where the direction means
/// nothing, get none.
fn direction_strokes(
    mesh: &cupola_core::geometry::Mesh,
    k: &cupola_core::dome::curvature::Curvature,
) -> GizmoAsset {
    let mut g = GizmoAsset::default();
    let n = k.dir1.len().min(mesh.positions.len());
    let stride = (n / DIRECTION_STROKES).max(1);
    // Normals of the vertices with a stroke, to turn a stroke a right angle where the other
    // principal curvature is the stronger one.
    let mut normals = vec![Vec3::ZERO; n];
    let sampled: Vec<bool> = (0..n).map(|v| v % stride == 0).collect();
    for t in mesh.indices.chunks_exact(3) {
        let v = [t[0], t[1], t[2]].map(|v| v as usize);
        if !v.iter().any(|v| sampled.get(*v) == Some(&true)) {
            continue;
        }
        let p = v.map(|v| mesh.positions[v]);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        for v in v.into_iter().filter(|v| *v < n) {
            normals[v] += cross;
        }
    }
    let area: f64 = k.area.iter().sum();
    let half = (0.35 * (area * stride as f64 / n.max(1) as f64).sqrt()) as f32;
    let orange = Color::srgb(1.0, 0.55, 0.1);
    for v in (0..n).step_by(stride) {
        let (d, k1, k2) = (k.dir1[v], k.k1[v], k.k2[v]);
        if d == Vec3::ZERO || (k1 - k2).abs() < 0.1 * (k1.abs() + k2.abs()) {
            continue;
        }
        let d = if k2.abs() > k1.abs() {
            normals[v].cross(d).normalize_or_zero()
        } else {
            d
        };
        let p = mesh.positions[v];
        g.line(p - d * half, p + d * half, orange);
    }
    g
}

crate::tasks::board_run!(DomeAnalysis, "Segmentation");
