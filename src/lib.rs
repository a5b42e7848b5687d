//! Cupola, the app: a thin Bevy ECS shell over the geometry core ([`cupola_core`]), one
//! plugin per user feature, and the command line that drives both.
//!
//! - [`scene::ScenePlugin`]: loads a scene's models, sun and collision world.
//! - [`clouds::PointCloudPlugin`]: point clouds drawn as points with levels of detail
//!   ([`cloud_pieces`]: read and drawn as one of the scene's models), picked point by point,
//!   and in the density view.
//! - [`navigation::NavigationPlugin`]: orbit, walk and fly; viewpoints.
//! - [`measure::MeasurePlugin`]: point and distance tools, snapping, measurements.
//! - [`session::SessionPlugin`]: each scene's measurements and hotspot states kept between
//!   runs, and where exports go.
//! - [`picking::BvhPickingPlugin`]: bevy_picking's pointer events from Cupola's BVH.
//! - [`survey::SurveyPlugin`]: the scene's survey points, drawn in green, and the density view
//!   ([`survey::window`] is the Survey window).
//! - [`reconstruction::ReconstructionPlugin`]: a survey CSV rebuilt into the model in the
//!   background and swapped in.
//! - [`dome::DomePlugin`]: curvature and zones of a dome in the background, false-colour
//!   overlays, contours and zone boundaries ([`dome::window`] is its window).
//! - [`dome::development::DevelopmentPlugin`]: the dome's development (AMOP) in the
//!   background, linked point for point to the dome ([`dome::development_window`]).
//! - [`hotspots::HotspotPlugin`]: today's fabric and the proposed restorations at each
//!   hotspot, shown in turn ([`hotspots::window`]: the Hotspots window and the markers).
//! - [`look::LookPlugin`]: the one owner of a surface's look; features ask it for overrides.
//! - [`ui::UiPlugin`]: panels, help, Open dialog, drag and drop; [`ui::widgets`], what every
//!   feature window shares.
//! - [`capture::CapturePlugin`]: screenshots once the scene is ready (render tests, `render`).
//! - [`textures::TextureMipsPlugin`]: mipmaps for textures loaded without them.
//! - [`tasks::Job`]: background work with progress, cancel and a contained panic.
//! - [`placement::WindowPlacementPlugin`]: the window within its screen, where it was left.
//!
//! [`run_walkthrough`] opens the window; [`render_to_png`] draws one frame offscreen, with no
//! window and no X server, on any Vulkan driver including Mesa's software lavapipe.

pub mod capture;
pub mod cli;
pub mod cloud_pieces;
pub mod clouds;
pub mod dome;
pub mod hotspots;
pub mod lighting;
pub mod look;
pub mod measure;
pub mod navigation;
pub mod picking;
pub mod placement;
pub mod reconstruction;
pub mod scene;
pub mod section;
pub mod session;
pub mod survey;
pub mod tasks;
pub mod textures;
pub mod ui;
mod walkthrough;

pub use walkthrough::{HotspotStart, RenderOverlays, ViewOptions, render_to_png, run_walkthrough};
