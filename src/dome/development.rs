//! The development plugin: the segmented dome developed within the drawing's budget in the
//! background, and the link between each point of the development and its point on the dome.
//!
//! Send [`RunDevelopment`] once the dome plugin has a segmentation ([`DomeAnalysis`]): the
//! plugin takes the segmented surface, its fresco (the base-colour texture of the surface's
//! own material, when it has one in memory) and, on the `AsyncComputeTaskPool`, develops it as
//! `cupola develop` does: a drum, cone or frustum unrolled exactly in one zone
//! ([`cupola_core::dome::cone::develop_cone`]), any other dome segmented and developed in one
//! loop ([`cupola_core::dome::budget::develop_within`]) that divides the cells of the zones
//! missing the budget until none does. The budget is [`Developments::max_error_m`] on a side
//! and [`Developments::max_distortion`] on an edge, the drawing's graphic tolerance and 10 %
//! unless set. Where the loop divided cells, the dome's analysis takes the segmentation it
//! ended with, so the zones shown on the dome are the zones developed. The collage for the
//! screen is rendered in the same task. [`Developments`] holds the options, the run's
//! progress and the last finished result; [`CancelDevelopment`] stops a run, and a cancelled
//! or failed run (one whose zones cannot meet the budget among them: it says which and why)
//! keeps the previous result, never a partial one.
//!
//! [`DevelopmentHover`] links the two views: the Development window
//! ([`crate::dome::development_window`]) sets the point of the dome under the pointer on the
//! development, and pointing at the dome sets the point of the development under it; both are
//! marked, on the dome by a sphere and on the development by a ring.
//!
//! A scene that names another painted surface to develop (`develop: (node: "vault", …)`,
//! a vault, a wall, a conical roof) has [`RunDevelopment`] develop that one instead, with no
//! segmentation first: unrolled whole where it is a drum or cone, else web by web
//! ([`cupola_core::dome::vault::develop_vault`]), within the same budget; the window, the link
//! between the views and the export are the same.
//!
//! Limits: one development at a time, of the last segmentation or of the scene's surface;
//! the loop reads the mesh again rather than starting from the dome's segmentation; without a
//! fresco in memory the zones are shown in their colours.

use crate::dome::DomeAnalysis;
use crate::tasks::{Run, RunStatus};
use bevy::prelude::*;
use cupola_core::dome::Segmentation;
use cupola_core::dome::budget::{Budget, BudgetError, Round, budget, develop_within};
use cupola_core::dome::cone::{develop_cone, reads_as_developable};
use cupola_core::dome::development::corner_uvs;
use cupola_core::dome::development::{DevelopError, DevelopOptions, Development};
use cupola_core::dome::development::{Fresco, Layout, Print, collage_layout, render_image};
use cupola_core::dome::vault::{ZoneMethod, develop_vault};
use cupola_core::progress::Progress;
use glam::DVec2;
use std::sync::Arc;

pub struct DevelopmentPlugin;

impl Plugin for DevelopmentPlugin {
    fn build(&self, app: &mut App) {
        crate::tasks::list_on_job_board::<Developments>(app);
        app.add_message::<RunDevelopment>()
            .add_message::<CancelDevelopment>()
            .init_resource::<Developments>()
            .init_resource::<DevelopmentHover>()
            .add_observer(hover_on_dome)
            .add_observer(leave_dome)
            .add_systems(
                Update,
                (
                    forget_stale,
                    develop_on_start,
                    start_development,
                    cancel_development,
                    finish_development,
                    mark_on_dome.run_if(resource_exists::<GizmoConfigStore>),
                )
                    .chain(),
            );
    }
}

/// Develop the last segmentation (with [`Developments::options`]); a run in progress is
/// replaced.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct RunDevelopment;

/// Stop the run in progress; its partial work is dropped.
#[derive(Message, Clone, Copy, Debug, Default)]
pub struct CancelDevelopment;

/// Pixels per metre of the on-screen collage.
pub const SCREEN_PX_PER_M: f64 = 60.0;

/// A finished development, with the collage rendered for the screen.
pub struct DevelopedDome {
    pub development: Development,
    /// The segmentation it was made from ([`DomeAnalysis::generation`]); `None` for the
    /// scene's surface to develop, which no segmentation makes stale.
    pub of_segmentation: Option<u64>,
    pub layout: Layout,
    /// The print the screen image stands for (its pixels per metre).
    pub screen: Print,
    /// The collage: width, height, sRGB bytes.
    pub image: (u32, u32, Vec<u8>),
    /// Whether the image shows the fresco (else the zones' colours).
    pub textured: bool,
    pub seconds: f32,
    /// The budget every zone met, and the rounds it took.
    pub budget: Budget,
    pub rounds: Vec<Round>,
    /// The segmentation the loop ended with, where it divided cells: handed to the dome's
    /// analysis when the run finishes (and `None` from then on).
    pub divided: Option<Segmentation>,
    /// The developed surface and its fresco, for exports.
    pub surface: DevelopedSurface,
    pub fresco: Option<Arc<image::RgbImage>>,
}

/// The surface a development was made of.
#[derive(Clone, Debug)]
pub struct DevelopedSurface {
    /// Its entities (a glTF node's primitives) and its node's name.
    pub entities: Vec<Entity>,
    pub name: String,
    /// The surface as it was developed (local frame).
    pub mesh: Arc<cupola_core::geometry::Mesh>,
    /// The drawing scale's denominator it was developed for.
    pub scale: f64,
    /// How: a dome's segmentation, or a vault's webs.
    pub kind: SurfaceKind,
}

/// How a surface was developed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum SurfaceKind {
    /// Segmented and developed (AMOP) in the budget's loop.
    Dome,
    /// Web by web within the budget: so many webs, and zones unrolled exactly.
    Vault { webs: usize, unrolled: usize },
    /// A drum, cone or frustum unrolled exactly in one zone: what it was read as.
    Cone { shape: String },
}

/// The development: options, the run in progress, the last result.
#[derive(Resource, Default)]
pub struct Developments {
    pub options: DevelopOptions,
    /// The error allowed on any side of any zone, metres; the drawing's graphic tolerance at
    /// its scale when `None` (`cupola develop --max-error-mm`).
    pub max_error_m: Option<f64>,
    /// The most an edge may stretch, a fraction; 10 % when `None` (`--max-distortion`).
    pub max_distortion: Option<f64>,
    pub run: Run<DevelopedDome, DevelopError>,
    pub result: Option<Arc<DevelopedDome>>,
    /// Counts finished results, so views know when to redraw.
    pub generation: u64,
}

/// The point both views mark: on the development (metres on the collage's drawing) and on
/// the dome (the scene's local frame).
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct DevelopmentHover {
    pub on_plan: Option<DVec2>,
    pub on_dome: Option<Vec3>,
}

impl DevelopmentHover {
    /// The point of the dome under drawing point `p` of `result`'s collage, if `p` is on an
    /// island.
    pub fn dome_point(result: &DevelopedDome, p: DVec2) -> Option<Vec3> {
        let dev = &result.development;
        let (island, local) = result.layout.island_at(dev, p)?;
        let i = &dev.islands[island];
        let (t, w) = i.locate(local)?;
        Some(i.to_dome(t, w).as_vec3())
    }

    /// The drawing point of `result`'s collage over point `p` of the dome.
    pub fn plan_point(result: &DevelopedDome, p: Vec3) -> Option<DVec2> {
        let (island, local) = result.development.plan_point(p.as_dvec3())?;
        result.layout.on_drawing(island, local)
    }
}

/// With this resource the dome is developed as soon as it is first segmented, or the scene's
/// own surface as soon as the scene is in place (`cupola view --develop`); the flag turns
/// true once asked.
#[derive(Resource, Clone, Copy, Debug, Default)]
pub struct DevelopOnStart(pub bool);

fn develop_on_start(
    start: Option<ResMut<DevelopOnStart>>,
    analysis: Res<DomeAnalysis>,
    target: SurfaceTarget,
    status: Option<Res<crate::scene::SceneStatus>>,
    mut run: MessageWriter<RunDevelopment>,
) {
    // The dome once it is segmented; the scene's own surface once the scene is in place.
    let ready = analysis.result.is_some()
        || (target.scene_surface().is_some() && status.is_some_and(|s| s.is_ready()));
    if let Some(mut start) = start
        && !start.0
        && ready
    {
        start.0 = true;
        run.write(RunDevelopment);
    }
}

/// A new segmentation makes the development of the old one stale: it is dropped.
fn forget_stale(
    analysis: Res<DomeAnalysis>,
    mut developments: ResMut<Developments>,
    mut hover: ResMut<DevelopmentHover>,
) {
    let stale = developments
        .result
        .as_ref()
        .is_some_and(|r| r.of_segmentation.is_some_and(|g| g != analysis.generation));
    if stale {
        developments.result = None;
        developments.generation += 1;
        developments.run.status = RunStatus::Idle;
        *hover = DevelopmentHover::default();
    }
}

/// The fresco of the dome's surface: the base-colour texture of its own material, level 0,
/// as 8-bit RGB; `None` when it has none in memory in that format.
fn fresco_of(
    entity: Entity,
    surfaces: &Query<(
        Option<&MeshMaterial3d<StandardMaterial>>,
        Option<&crate::look::Look>,
    )>,
    materials: Option<&Assets<StandardMaterial>>,
    images: Option<&Assets<Image>>,
) -> Option<image::RgbImage> {
    let (material, look) = surfaces.get(entity).ok()?;
    let handle = match look {
        Some(l) => l.original_material().clone(),
        None => material?.0.clone(),
    };
    let texture = materials?.get(&handle)?.base_color_texture.clone()?;
    let image = images?.get(&texture)?;
    let (w, h) = (image.width(), image.height());
    let data = image.data.as_ref().filter(|_| w > 0 && h > 0)?;
    use bevy::render::render_resource::TextureFormat as F;
    if !matches!(
        image.texture_descriptor.format,
        F::Rgba8UnormSrgb | F::Rgba8Unorm
    ) || data.len() < (w * h * 4) as usize
    {
        return None;
    }
    let rgb: Vec<u8> = data[..(w * h * 4) as usize]
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    image::RgbImage::from_raw(w, h, rgb)
}

/// What a start needs besides the request: the surface's look and the assets.
#[derive(bevy::ecs::system::SystemParam)]
struct FrescoSource<'w, 's> {
    surfaces: Query<
        'w,
        's,
        (
            Option<&'static MeshMaterial3d<StandardMaterial>>,
            Option<&'static crate::look::Look>,
        ),
    >,
    materials: Option<Res<'w, Assets<StandardMaterial>>>,
    images: Option<Res<'w, Assets<Image>>>,
}

fn start_development(
    mut requests: MessageReader<RunDevelopment>,
    analysis: Res<DomeAnalysis>,
    mut developments: ResMut<Developments>,
    source: FrescoSource,
    target: SurfaceTarget,
) {
    if requests.read().count() == 0 {
        return;
    }
    if let Some(def) = target.scene_surface() {
        start_surface(&def, &target, &mut developments, &source);
        return;
    }
    let Some(dome) = analysis.result.clone() else {
        developments.run.fail("segment the dome first");
        return;
    };
    let fresco = fresco_of(
        dome.entity,
        &source.surfaces,
        source.materials.as_deref(),
        source.images.as_deref(),
    )
    .filter(|_| dome.mesh.uv0.len() == dome.mesh.positions.len())
    .map(Arc::new);
    let options = developments.options.clone();
    let asked = (developments.max_error_m, developments.max_distortion);
    let of_segmentation = Some(analysis.generation);
    let progress = Progress::default();
    let shared = progress.clone();
    developments.run.start(progress, move || {
        let start = std::time::Instant::now();
        let segment = &dome.segmentation.options;
        let budget = budget(segment, asked.0, asked.1).map_err(develop_error)?;
        let made = match as_cone(&dome.mesh, segment, &budget, &shared)? {
            Some(made) => made,
            None => {
                let within =
                    develop_within(&dome.mesh, segment, &options, &budget, &shared, |_| {})
                        .map_err(develop_error)?;
                Made {
                    kind: SurfaceKind::Dome,
                    budget: within.budget,
                    // The first round is the dome's own segmentation.
                    divided: (within.rounds.len() > 1).then_some(within.segmentation),
                    development: within.development,
                    rounds: within.rounds,
                }
            }
        };
        let surface = DevelopedSurface {
            entities: vec![dome.entity],
            name: dome.name.clone(),
            mesh: dome.mesh.clone(),
            scale: segment.scale,
            kind: made.kind.clone(),
        };
        on_screen(made, of_segmentation, surface, fresco, &shared, start)
    });
}

/// A development made within its budget, before the screen's collage.
struct Made {
    development: Development,
    kind: SurfaceKind,
    budget: Budget,
    rounds: Vec<Round>,
    divided: Option<Segmentation>,
}

/// A run's error as the window says it: a cancel as a cancel, the rest with its reasons (the
/// zones that miss the budget, by how much and why).
fn develop_error(e: BudgetError) -> DevelopError {
    match e {
        BudgetError::Segment(cupola_core::dome::SegmentError::Cancelled)
        | BudgetError::Develop(DevelopError::Cancelled) => DevelopError::Cancelled,
        e => DevelopError::Input(e.to_string()),
    }
}

/// The surface unrolled whole where it reads as a drum, cone or frustum and so meets the
/// budget in one zone, as `cupola develop` does first; `None` where it is none of those or
/// its one zone misses, for the other way to develop it.
fn as_cone(
    mesh: &cupola_core::geometry::Mesh,
    segment: &cupola_core::dome::SegmentOptions,
    budget: &Budget,
    progress: &Progress,
) -> Result<Option<Made>, DevelopError> {
    if reads_as_developable(mesh, budget.side_m).is_none() {
        return Ok(None);
    }
    match develop_cone(mesh, segment, budget, progress).map_err(develop_error) {
        Ok(cone) => Ok(Some(Made {
            kind: SurfaceKind::Cone {
                shape: cone.shape.describe(),
            },
            development: cone.development,
            budget: cone.budget,
            rounds: cone.rounds,
            divided: None,
        })),
        Err(DevelopError::Cancelled) => Err(DevelopError::Cancelled),
        Err(_) => {
            progress.set(0.0);
            Ok(None)
        }
    }
}

/// A finished development with its collage rendered for the screen.
fn on_screen(
    made: Made,
    of_segmentation: Option<u64>,
    surface: DevelopedSurface,
    fresco: Option<Arc<image::RgbImage>>,
    progress: &Progress,
    start: std::time::Instant,
) -> Result<DevelopedDome, DevelopError> {
    let Made {
        development,
        budget,
        rounds,
        divided,
        ..
    } = made;
    // A print whose pixels per metre are the screen's.
    let screen = Print {
        scale: 300.0 / 0.0254 / SCREEN_PX_PER_M,
        dpi: 300.0,
    };
    let layout = collage_layout(&development, &screen);
    let corner_uv = corner_uvs(&surface.mesh);
    let painted = fresco
        .as_deref()
        .map(|image| Fresco::new(image, &corner_uv));
    let image = render_image(&development, &layout, painted.as_ref(), &screen)
        .map_err(|e| DevelopError::Input(e.to_string()))?;
    if progress.is_cancelled() {
        return Err(DevelopError::Cancelled);
    }
    Ok(DevelopedDome {
        development,
        of_segmentation,
        layout,
        screen,
        image,
        textured: painted.is_some(),
        seconds: start.elapsed().as_secs_f32(),
        budget,
        rounds,
        divided,
        surface,
        fresco,
    })
}

/// The surface a scene names to develop, where it is not its dome (a vault): developed web
/// by web, with no segmentation.
pub fn own_surface(scene: &cupola_core::scene::SceneDef) -> Option<&cupola_core::scene::DomeDef> {
    let def = scene.develop.as_ref()?;
    let same_as_dome = scene.dome.as_ref().is_some_and(|d| d.node == def.node);
    (!same_as_dome).then_some(def)
}

/// What finds the scene's own surface to develop: the scene, and the meshes by name.
#[derive(bevy::ecs::system::SystemParam)]
struct SurfaceTarget<'w, 's> {
    scene: Option<Res<'w, crate::scene::CurrentScene>>,
    surfaces: Query<'w, 's, (Entity, &'static Mesh3d, &'static GlobalTransform)>,
    names: Query<'w, 's, &'static Name>,
    parents: Query<'w, 's, &'static ChildOf>,
    meshes: Option<Res<'w, Assets<Mesh>>>,
}

impl SurfaceTarget<'_, '_> {
    /// The scene's surface to develop, where it names one other than its dome.
    fn scene_surface(&self) -> Option<cupola_core::scene::DomeDef> {
        own_surface(&self.scene.as_ref()?.0).cloned()
    }

    /// The node's primitives, in the scene's local frame, as one mesh.
    fn mesh_of(&self, node: &str) -> Option<(Vec<Entity>, cupola_core::geometry::Mesh)> {
        let meshes = self.meshes.as_deref()?;
        let mut entities = Vec::new();
        let mut all = cupola_core::geometry::Mesh::default();
        for (e, mesh, transform) in &self.surfaces {
            let Some(core) = crate::dome::is_node(e, node, &self.names, &self.parents)
                .then(|| meshes.get(&mesh.0))
                .flatten()
                .and_then(|m| crate::dome::local_mesh(m, transform))
            else {
                continue;
            };
            all.append(&core);
            entities.push(e);
        }
        (!entities.is_empty()).then_some((entities, all))
    }
}

/// Develops the scene's own surface (a vault) web by web within its scale's budget.
fn start_surface(
    def: &cupola_core::scene::DomeDef,
    target: &SurfaceTarget,
    developments: &mut Developments,
    source: &FrescoSource,
) {
    let Some((entities, mesh)) = target.mesh_of(&def.node) else {
        developments
            .run
            .fail(format!("no surface named `{}` in the scene", def.node));
        return;
    };
    let fresco = fresco_of(
        entities[0],
        &source.surfaces,
        source.materials.as_deref(),
        source.images.as_deref(),
    )
    .filter(|_| mesh.uv0.len() == mesh.positions.len())
    .map(Arc::new);
    let (name, scale) = (def.node.clone(), def.scale);
    let asked = (developments.max_error_m, developments.max_distortion);
    let progress = Progress::default();
    let shared = progress.clone();
    developments.run.start(progress, move || {
        let start = std::time::Instant::now();
        let options = cupola_core::dome::SegmentOptions {
            scale,
            ..Default::default()
        };
        let budget = budget(&options, asked.0, asked.1).map_err(develop_error)?;
        let made = match as_cone(&mesh, &options, &budget, &shared)? {
            Some(made) => made,
            None => {
                let vault = develop_vault(&mesh, &options, &budget, &shared, |_| {})
                    .map_err(develop_error)?;
                Made {
                    kind: SurfaceKind::Vault {
                        webs: vault.webs.len(),
                        unrolled: vault
                            .zones
                            .iter()
                            .filter(|z| z.method == ZoneMethod::Unrolled)
                            .count(),
                    },
                    development: vault.development,
                    budget: vault.budget,
                    rounds: vault.rounds,
                    divided: None,
                }
            }
        };
        let surface = DevelopedSurface {
            entities,
            name,
            mesh: Arc::new(mesh),
            scale,
            kind: made.kind.clone(),
        };
        on_screen(made, None, surface, fresco, &shared, start)
    });
}

fn cancel_development(
    mut requests: MessageReader<CancelDevelopment>,
    mut developments: ResMut<Developments>,
) {
    if requests.read().count() > 0 {
        developments.run.cancel();
    }
}

/// A finished run becomes the result; where its loop divided cells of the segmentation it
/// started from, and that is still the dome's, the dome's analysis takes the loop's.
fn finish_development(mut developments: ResMut<Developments>, mut analysis: ResMut<DomeAnalysis>) {
    if let Some(mut result) = developments.run.finish() {
        if let (Some(segmentation), Some(of)) = (result.divided.take(), result.of_segmentation)
            && of == analysis.generation
        {
            result.of_segmentation = Some(analysis.adopt(segmentation));
        }
        developments.result = Some(Arc::new(result));
        developments.generation += 1;
    }
}

/// Pointing at the dome marks the point of the development under it.
fn hover_on_dome(
    moved: On<bevy::picking::events::Pointer<bevy::picking::events::Move>>,
    developments: Res<Developments>,
    mut hover: ResMut<DevelopmentHover>,
) {
    let Some(result) = &developments.result else {
        return;
    };
    if !result.surface.entities.contains(&moved.entity) {
        return;
    }
    let Some(p) = moved.hit.position else {
        return;
    };
    hover.on_dome = Some(p);
    hover.on_plan = DevelopmentHover::plan_point(result, p);
}

fn leave_dome(
    out: On<bevy::picking::events::Pointer<bevy::picking::events::Out>>,
    developments: Res<Developments>,
    mut hover: ResMut<DevelopmentHover>,
) {
    if developments
        .result
        .as_ref()
        .is_some_and(|r| r.surface.entities.contains(&out.entity))
    {
        *hover = DevelopmentHover::default();
    }
}

/// The marked point on the dome: a small sphere, drawn each frame it is set.
fn mark_on_dome(hover: Res<DevelopmentHover>, mut gizmos: Gizmos) {
    if let Some(p) = hover.on_dome {
        gizmos.sphere(
            Isometry3d::from_translation(p),
            0.06,
            Color::srgb(1.0, 0.1, 0.6),
        );
        gizmos.sphere(Isometry3d::from_translation(p), 0.12, Color::WHITE);
    }
}

/// How an export prints: the scale and resolution, the PDF's paper, and what its title block
/// names.
pub struct Export {
    pub print: Print,
    pub paper: cupola_core::dome::development::Paper,
    pub source: String,
}

/// Writes the development's report, model, collage, zone sheets, PDF and DXF into `dir` on
/// the async compute pool; `status` says where it stands ("writing…", what was written, or
/// the error).
pub fn export_development(
    result: Arc<DevelopedDome>,
    export: Export,
    dir: std::path::PathBuf,
    status: Arc<std::sync::Mutex<String>>,
) {
    let say = |s: String| {
        if let Ok(mut status) = status.lock() {
            *status = s;
        }
    };
    let Some(fresco) = result.fresco.clone() else {
        say("no fresco in memory to print: use `cupola develop` on the model".into());
        return;
    };
    crate::tasks::export_in_background(dir, status, move |dir| {
        let outputs = cupola_core::dome::development::Outputs {
            zone_sheets: true,
            collage: true,
            paper: export.paper,
            source: export.source.clone(),
        };
        cupola_core::dome::development::write_development(
            &result.development,
            &result.surface.mesh,
            &fresco,
            &export.print,
            outputs,
            dir,
            |_, _, _, _| {},
        )
    });
}

crate::tasks::board_run!(Developments, "Development");
