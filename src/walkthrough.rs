//! Starting the app: the windowed walkthrough ([`run_walkthrough`]) and one frame drawn
//! offscreen with no window and no X server ([`render_to_png`]), on any Vulkan driver
//! including Mesa's software lavapipe. Both add the same feature plugins.

use crate::lighting::exposure::{CameraExposure, ExposureMode};
use crate::navigation::{NavCamera, NavMode};
use crate::{
    capture, clouds, dome, hotspots, lighting, measure, navigation, reconstruction, scene, section,
    session, survey, textures, ui,
};
use bevy::app::ScheduleRunnerPlugin;
use bevy::asset::{AssetMetaCheck, UnapprovedPathMode};
use bevy::camera::RenderTarget;
use bevy::prelude::*;
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::window::{ExitCondition, WindowResolution};
use bevy::winit::WinitPlugin;
use bevy_egui::PrimaryEguiContext;
use cupola_core::scene::SceneDef;
use std::path::PathBuf;
use std::time::Duration;

/// What `render` draws over the model.
#[derive(Clone, Debug, Default)]
pub struct RenderOverlays {
    /// The survey points, in green.
    pub survey_points: bool,
    /// Surfaces coloured by survey points per m².
    pub density: bool,
    /// Segment the dome first and show this view of it.
    pub dome: Option<dome::DomeView>,
    /// Segment the dome first and draw its principal directions.
    pub directions: bool,
    /// Rebuild the model from this survey CSV first and show the reconstruction.
    pub reconstruct: Option<PathBuf>,
    /// The state shown at each hotspot, by id (the others show today).
    pub hotspot_states: std::collections::BTreeMap<String, String>,
    /// The lighting presets (index, baked) to render under, in turn, each to its file (the
    /// first to the output itself); the scene's first, baked, when empty.
    pub lighting: Vec<capture::LightingShot>,
    /// More shots after those, each with its own file, states and view (`cupola report`).
    pub shots: Vec<capture::Shot>,
    /// Told the share of the shots written.
    pub progress: Option<cupola_core::progress::Progress>,
    /// How the exposure is chosen (metered for each shot's own view by default).
    pub exposure: ExposureMode,
    /// Exposure compensation, stops (+ brighter).
    pub compensation: f32,
}

/// Options of the windowed walkthrough.
#[derive(Clone, Debug, Default)]
pub struct ViewOptions {
    /// Capture the window to this PNG once the scene is ready, then exit.
    pub screenshot: Option<PathBuf>,
    pub size: Option<(u32, u32)>,
    /// Start on this view of the dome (segmenting it once the scene is in place).
    pub dome: Option<dome::DomeView>,
    /// Start with the dome's principal directions drawn (segmenting it likewise).
    pub directions: bool,
    /// Develop the dome once it is segmented (segmenting it likewise).
    pub develop: bool,
    /// Rebuild the model from this survey CSV once the scene is in place.
    pub reconstruct: Option<PathBuf>,
    /// Play the scene's tour full screen once the scene is in place.
    pub tour: bool,
    /// Open this hotspot's card in a state, perhaps compared with another.
    pub hotspot: Option<HotspotStart>,
    /// The lighting preset (its index) and whether baked; the scene's first, baked, if `None`.
    pub lighting: Option<(usize, bool)>,
    /// How the exposure is chosen (metered, adapting as an eye, by default).
    pub exposure: ExposureMode,
    /// Exposure compensation, stops (+ brighter).
    pub compensation: f32,
    /// Open the Section window on a plan cut at this height once the scene is in place.
    pub plan: Option<f64>,
}

/// The exposure and its compensation asked for on the command line, from the first frame;
/// `instant` meters without adapting (renders).
fn expose_at_start(app: &mut App, mode: ExposureMode, stops: f32, instant: bool) {
    app.insert_resource(CameraExposure {
        mode,
        instant,
        ..default()
    });
    if stops != 0.0 {
        app.add_systems(
            Startup,
            move |mut m: MessageWriter<lighting::CompensateExposure>| {
                m.write(lighting::CompensateExposure(stops));
            },
        );
    }
}

/// The lighting asked for on the command line.
#[derive(Resource, Clone, Copy, Debug)]
struct StartLighting(usize, bool);

fn lighting_at_start(
    start: Res<StartLighting>,
    mut sent: Local<bool>,
    mut choose: MessageWriter<lighting::ChooseLighting>,
) {
    if !*sent {
        *sent = true;
        choose.write(lighting::ChooseLighting {
            preset: start.0,
            baked: start.1,
        });
    }
}

/// `cupola view --hotspot ID --state S [--compare T]`: the hotspot (its index), the state
/// chosen, and the state compared with it, and how.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct HotspotStart {
    pub hotspot: usize,
    pub state: usize,
    pub compare: Option<(usize, hotspots::compare::CompareLayout)>,
}

/// Opens the hotspot's card in its state (and the comparison) once the scene is in place.
fn hotspot_once_ready(
    status: Res<scene::SceneStatus>,
    start: Res<HotspotStart>,
    mut sent: Local<bool>,
    mut choose: MessageWriter<hotspots::ChooseState>,
    mut fly: MessageWriter<hotspots::FlyToHotspot>,
    mut compare: MessageWriter<hotspots::compare::StartCompare>,
) {
    if *sent || !status.is_ready() {
        return;
    }
    *sent = true;
    choose.write(hotspots::ChooseState {
        hotspot: start.hotspot,
        state: start.state,
    });
    fly.write(hotspots::FlyToHotspot(start.hotspot));
    if let Some((right, layout)) = start.compare {
        compare.write(hotspots::compare::StartCompare {
            hotspot: start.hotspot,
            right,
            layout,
        });
    }
}

/// Asks for a segmentation once the scene is in place, for `--dome` views of scenes that do
/// not name their dome (those that do are segmented by the dome plugin itself), and for
/// `--develop` unless the scene names its own surface to develop (a vault needs none).
fn segment_once_ready(
    status: Res<scene::SceneStatus>,
    scene: Res<scene::CurrentScene>,
    overlay: Option<Res<dome::DomeOverlay>>,
    mut sent: Local<bool>,
    mut run: MessageWriter<dome::RunSegmentation>,
) {
    let shown = overlay.is_some_and(|o| o.needs_segmentation());
    let wanted = shown || dome::development::own_surface(&scene.0).is_none();
    if !*sent && status.is_ready() && scene.0.dome.is_none() && wanted {
        *sent = true;
        run.write(dome::RunSegmentation);
    }
}

/// Starts the tour once the scene is in place (`cupola view --tour`).
fn tour_once_ready(
    status: Res<scene::SceneStatus>,
    mut sent: Local<bool>,
    mut start: MessageWriter<hotspots::tour::StartTour>,
) {
    if !*sent && status.is_ready() {
        *sent = true;
        start.write(hotspots::tour::StartTour);
    }
}

/// Sky and ambient light shared by the window and offscreen renders.
fn environment(app: &mut App) {
    app.add_plugins(CpuLightClustering)
        .insert_resource(ClearColor(crate::lighting::DAY_SKY))
        .insert_resource(GlobalAmbientLight {
            // Warm: until baked lighting lands, ambient stands in for light bounced off limestone.
            color: Color::srgb(1.0, 0.95, 0.88),
            brightness: 900.0,
            ..default()
        });
}

/// Assigns lights to clusters on the CPU, not with Bevy's compute passes. Under Mesa's
/// software Vulkan a window whose 3D view changed size (a presentation starting) now and
/// then read cluster lists the compute pass had not written, and the fragment shaders looped
/// over them without end (both rasteriser threads spinning in shader code, the frame never
/// done: one tour in six with two running at once). The scenes have few lights, whose
/// clustering costs the CPU next to nothing.
struct CpuLightClustering;

impl Plugin for CpuLightClustering {
    fn build(&self, _: &mut App) {}

    /// After the PBR plugin's `finish`, which chooses GPU clustering where it can run.
    fn finish(&self, app: &mut App) {
        if let Some(mut settings) = app
            .world_mut()
            .get_resource_mut::<bevy::light::cluster::GlobalClusterSettings>()
        {
            settings.gpu_clustering = None;
        }
    }
}

fn asset_plugin() -> AssetPlugin {
    AssetPlugin {
        // Scenes and models are opened by absolute path from anywhere on disk.
        unapproved_path_mode: UnapprovedPathMode::Allow,
        meta_check: AssetMetaCheck::Never,
        ..default()
    }
}

/// Opens the walkthrough window on `scene`.
pub fn run_walkthrough(scene: SceneDef, options: ViewOptions) -> AppExit {
    let (w, h) = options.size.unwrap_or((1600, 900));
    let overlay = dome::DomeOverlay {
        view: options.dome.unwrap_or_default(),
        directions: options.directions,
        ..default()
    };
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: Some(Window {
                    title: format!("Cupola — {}", scene.name),
                    resolution: WindowResolution::new(w, h),
                    ..default()
                }),
                ..default()
            })
            .set(asset_plugin()),
    );
    environment(&mut app);
    let start_mode = if scene.viewpoints.is_empty() {
        NavMode::Orbit
    } else {
        NavMode::Walk
    };
    app.add_plugins((
        scene::ScenePlugin,
        clouds::PointCloudPlugin,
        navigation::NavigationPlugin,
        survey::SurveyPlugin,
        measure::MeasurePlugin,
        session::SessionPlugin,
        dome::DomePlugin,
        dome::development::DevelopmentPlugin,
        reconstruction::ReconstructionPlugin,
        hotspots::HotspotPlugin,
        lighting::LightingPlugin,
        textures::TextureMipsPlugin,
        section::SectionPlugin,
        measure::lean::LeanMapPlugin,
    ))
    // The windows, over the 3D view.
    .add_plugins((
        ui::UiPlugin,
        measure::window::MeasureWindowPlugin,
        survey::window::SurveyWindowPlugin,
        hotspots::window::HotspotWindowPlugin,
        dome::window::DomeWindowPlugin,
        dome::development_window::DevelopmentWindowPlugin,
        lighting::window::LightingWindowPlugin,
        section::window::SectionWindowPlugin,
    ))
    .insert_resource(scene::CurrentScene(scene))
    .insert_resource(overlay);
    if let Some((preset, baked)) = options.lighting {
        app.insert_resource(StartLighting(preset, baked))
            .add_systems(Update, lighting_at_start);
    }
    expose_at_start(&mut app, options.exposure, options.compensation, false);
    app.add_systems(Startup, move |mut commands: Commands| {
        commands.spawn((
            Camera3d::default(),
            NavCamera {
                mode: start_mode,
                ..default()
            },
            Transform::default(),
        ));
        // The UI has a camera of its own, drawn over every 3D view and drawing no model:
        // the 3D view may be split (a comparison) while the panels span the window.
        commands.spawn((
            Camera3d::default(),
            Camera {
                order: 10,
                output_mode: bevy::camera::CameraOutputMode::Write {
                    blend_state: Some(
                        bevy::render::render_resource::BlendState::PREMULTIPLIED_ALPHA_BLENDING,
                    ),
                    clear_color: ClearColorConfig::None,
                },
                clear_color: ClearColorConfig::Custom(Color::NONE),
                ..default()
            },
            bevy::camera::visibility::RenderLayers::none(),
            bevy::core_pipeline::tonemapping::Tonemapping::None,
            Msaa::Off,
            PrimaryEguiContext,
        ));
    });
    // What the command line asks for, in front in the workspace once the scene is ready.
    let mut tabs = Vec::new();
    if let Some(start) = options.hotspot {
        app.insert_resource(start)
            .add_systems(Update, hotspot_once_ready);
        tabs.push(ui::workspace::Tab::Hotspots);
    }
    if overlay.needs_segmentation() || options.develop {
        app.add_systems(Update, segment_once_ready);
    }
    if options.develop {
        app.insert_resource(dome::development::DevelopOnStart::default());
        tabs.push(ui::workspace::Tab::Development);
    }
    if let Some(csv) = options.reconstruct {
        app.insert_resource(reconstruction::ReconstructOnStart(csv));
        tabs.push(ui::workspace::Tab::Survey);
    }
    if options.tour {
        app.add_systems(Update, tour_once_ready);
    }
    if let Some(height) = options.plan {
        tabs.push(ui::workspace::Tab::Section);
        app.add_systems(
            Update,
            move |status: Res<scene::SceneStatus>,
                  mut sent: Local<bool>,
                  mut cut: MessageWriter<section::CutSection>| {
                if !*sent && status.is_ready() {
                    *sent = true;
                    cut.write(section::CutSection(cupola_core::drawing::View::Plan {
                        height,
                    }));
                }
            },
        );
    }
    if !tabs.is_empty() {
        app.add_systems(
            Update,
            move |status: Res<scene::SceneStatus>,
                  mut sent: Local<bool>,
                  mut show: MessageWriter<ui::workspace::ShowTab>| {
                if !*sent && status.is_ready() {
                    *sent = true;
                    show.write_batch(tabs.iter().map(|t| ui::workspace::ShowTab(*t)));
                }
            },
        );
    }
    // A size asked for is taken as it is; the default one is fitted to the screen and kept.
    if options.size.is_none() {
        app.add_plugins(crate::placement::WindowPlacementPlugin);
    }
    if let Some(path) = options.screenshot {
        app.add_plugins(capture::CapturePlugin { path })
            .insert_resource(capture::CaptureTarget(RenderTarget::Window(
                bevy::window::WindowRef::Primary,
            )));
    }
    app.run()
}

/// What to say of a viewpoint `name` the scene does not have: the ones it has.
pub fn unknown_viewpoint(scene: &SceneDef, name: &str) -> String {
    let known: Vec<&str> = scene.viewpoints.iter().map(|v| v.name.as_str()).collect();
    format!(
        "the scene has no viewpoint `{name}` (it has: {})",
        known.join(", ")
    )
}

/// Renders the scene from a viewpoint (the spawn viewpoint when `None`; a framing of the
/// whole scene when it has none) to a PNG, offscreen.
pub fn render_to_png(
    mut scene: SceneDef,
    viewpoint: Option<String>,
    size: (u32, u32),
    out: PathBuf,
    overlays: RenderOverlays,
) -> Result<(), String> {
    let overlay = dome::DomeOverlay {
        view: overlays.dome.unwrap_or_default(),
        directions: overlays.directions,
        ..default()
    };
    if let Some(name) = viewpoint {
        if scene.viewpoint(&name).is_none() {
            return Err(unknown_viewpoint(&scene, &name));
        }
        // The camera is placed at the spawn viewpoint, so make the requested one the spawn.
        scene.spawn = Some(name);
    }
    let mut app = App::new();
    app.add_plugins((
        DefaultPlugins
            .set(WindowPlugin {
                primary_window: None,
                primary_cursor_options: None,
                exit_condition: ExitCondition::DontExit,
                close_when_requested: false,
            })
            .set(asset_plugin())
            .disable::<WinitPlugin>(),
        ScheduleRunnerPlugin::run_loop(Duration::from_secs_f64(1.0 / 60.0)),
    ));
    environment(&mut app);
    app.add_plugins((
        scene::ScenePlugin,
        clouds::PointCloudPlugin,
        navigation::NavigationPlugin,
        textures::TextureMipsPlugin,
        survey::SurveyPlugin,
        capture::CapturePlugin { path: out },
    ))
    .insert_resource(survey::SurveyDisplay {
        show: overlays.survey_points,
        density: overlays.density,
        ..default()
    })
    .add_plugins((
        dome::DomePlugin,
        reconstruction::ReconstructionPlugin,
        hotspots::HotspotPlugin,
        lighting::LightingPlugin,
    ))
    .insert_resource(session::SessionHotspotStates(
        overlays.hotspot_states.clone(),
    ))
    .insert_resource(overlay)
    .insert_resource(scene::CurrentScene(scene));
    if let Some((_, (preset, baked))) = overlays.lighting.first() {
        app.insert_resource(StartLighting(*preset, *baked))
            .add_systems(Update, lighting_at_start)
            .insert_resource(capture::Shots(
                overlays.lighting[1..]
                    .iter()
                    .map(capture::Shot::from)
                    .collect(),
            ));
    }
    if let Some(p) = &overlays.progress {
        app.insert_resource(capture::ShotProgress(p.clone()));
    }
    if !overlays.shots.is_empty() {
        let mut shots = app.world().resource::<capture::Shots>().clone();
        shots.0.extend(overlays.shots.iter().cloned());
        app.insert_resource(shots);
    }
    expose_at_start(&mut app, overlays.exposure, overlays.compensation, true);
    app.add_systems(
        Startup,
        move |mut commands: Commands, mut images: ResMut<Assets<Image>>| {
            let mut image =
                Image::new_target_texture(size.0, size.1, TextureFormat::Rgba8UnormSrgb, None);
            image.texture_descriptor.usage |= TextureUsages::COPY_SRC;
            let handle = images.add(image);
            let target = RenderTarget::Image(handle.into());
            // Orbit mode holds the camera exactly where the viewpoint puts it.
            commands.spawn((
                Camera3d::default(),
                target.clone(),
                NavCamera {
                    mode: NavMode::Orbit,
                    ..default()
                },
            ));
            commands.insert_resource(capture::CaptureTarget(target));
        },
    );
    if overlay.needs_segmentation() {
        // The capture waits for the result.
        app.add_systems(Update, segment_once_ready);
    }
    if let Some(csv) = overlays.reconstruct {
        app.insert_resource(reconstruction::ReconstructOnStart(csv));
    }
    match app.run() {
        AppExit::Success => Ok(()),
        AppExit::Error(code) => Err(format!(
            "rendering failed (exit code {code}); see the log above"
        )),
    }
}
