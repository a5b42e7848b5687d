//! Widgets every feature window shares: a background run's row (start, progress, Cancel) and
//! how it stands, and colours of the core's scales in egui.
//!
//! Windows call these instead of drawing their own, so every run looks and answers alike:
//! a bar with its percentage and a Cancel button beside it while it runs, a line saying how
//! it ended, and the same diverging ramp wherever a false-colour map is explained.

use crate::tasks::RunStatus;
use bevy_egui::egui;
use cupola_core::raster::ColourScale;

/// A linear colour as egui's sRGB.
pub fn colour32(c: [f32; 3]) -> egui::Color32 {
    let s =
        c.map(|v| (cupola_core::raster::linear_to_srgb(v.clamp(0.0, 1.0)) * 255.0).round() as u8);
    egui::Color32::from_rgb(s[0], s[1], s[2])
}

/// The diverging ramp from −max to +max, `width` points wide (the labels are the caller's).
pub fn colour_ramp(ui: &mut egui::Ui, scale: &ColourScale, width: f32) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, 14.0), egui::Sense::hover());
    let steps = 120;
    for i in 0..steps {
        let v = scale.max * (2.0 * (i as f64 + 0.5) / steps as f64 - 1.0);
        let x0 = rect.left() + rect.width() * i as f32 / steps as f32;
        let x1 = rect.left() + rect.width() * (i + 1) as f32 / steps as f32;
        ui.painter().rect_filled(
            egui::Rect::from_min_max(
                egui::pos2(x0, rect.top()),
                egui::pos2(x1 + 0.5, rect.bottom()),
            ),
            0.0,
            colour32(scale.colour(v)),
        );
    }
}

/// A running job's progress bar, `width` points wide, with Cancel beside it. Returns whether
/// Cancel was clicked.
pub fn progress_with_cancel(ui: &mut egui::Ui, fraction: f32, width: f32) -> bool {
    ui.add(
        egui::ProgressBar::new(fraction)
            .desired_width(width)
            .show_percentage(),
    );
    ui.button("Cancel").clicked()
}

/// What the user asked of a background run's row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunRequest {
    None,
    Start,
    Cancel,
}

/// A background run's row: its progress bar and Cancel while it runs (`progress` is
/// `Some`), else the button `start`, enabled or not.
pub fn run_row(ui: &mut egui::Ui, progress: Option<f32>, start: &str, enabled: bool) -> RunRequest {
    ui.horizontal(|ui| match progress {
        Some(f) if progress_with_cancel(ui, f, 160.0) => RunRequest::Cancel,
        Some(_) => RunRequest::None,
        None if ui.add_enabled(enabled, egui::Button::new(start)).clicked() => RunRequest::Start,
        None => RunRequest::None,
    })
    .inner
}

/// How a background run stands or ended, in a line; `idle` is said before the first run.
pub fn run_status(ui: &mut egui::Ui, status: &RunStatus, idle: &str) {
    match status {
        RunStatus::Idle => {
            ui.weak(idle);
        }
        RunStatus::Running => {
            ui.weak("Working in the background; the walkthrough stays live.");
        }
        RunStatus::Cancelled => {
            ui.weak("Cancelled; nothing was kept from that run.");
        }
        RunStatus::Failed(e) => {
            ui.colored_label(egui::Color32::from_rgb(200, 60, 40), e);
        }
        RunStatus::Done => {}
    }
}

/// The navigated camera and the 3D view it draws in, for the labels drawn over that view.
#[derive(bevy::ecs::system::SystemParam)]
pub struct ViewCamera<'w, 's> {
    cameras: bevy::prelude::Query<
        'w,
        's,
        (
            &'static bevy::prelude::Transform,
            Option<&'static bevy::prelude::Projection>,
        ),
        bevy::prelude::With<crate::navigation::NavCamera>,
    >,
    view_rect: bevy::prelude::Res<'w, super::ViewRect>,
}

impl ViewCamera<'_, '_> {
    /// How the scene's points land on the screen this frame, if there is a navigated camera.
    pub fn in_view<'a>(
        &self,
        ctx: &'a egui::Context,
        georef: &'a cupola_core::georef::Georef,
    ) -> Option<InView<'a>> {
        let (transform, projection) = self.cameras.iter().next()?;
        Some(InView::new(
            ctx,
            georef,
            transform,
            projection,
            &self.view_rect,
        ))
    }
}

/// How CRS points land on the screen this frame, for labels drawn over the 3D view.
pub struct InView<'a> {
    pub ctx: &'a egui::Context,
    georef: &'a cupola_core::georef::Georef,
    camera: cupola_core::visit::CameraView,
    /// Where the camera is, in the scene's local metres.
    pub eye: bevy::math::Vec3,
    /// The 3D view between the panels, where the camera draws: labels stay inside it.
    pub clip: egui::Rect,
}

impl<'a> InView<'a> {
    /// The view of the navigated camera at `transform`, drawing in the 3D view `view` (the
    /// whole window when there is none).
    pub fn new(
        ctx: &'a egui::Context,
        georef: &'a cupola_core::georef::Georef,
        transform: &bevy::prelude::Transform,
        projection: Option<&bevy::prelude::Projection>,
        view: &super::ViewRect,
    ) -> Self {
        let clip = view.0.unwrap_or(ctx.content_rect());
        let size = bevy::math::Vec2::new(clip.width(), clip.height());
        InView {
            ctx,
            georef,
            camera: crate::picking::camera_view(transform.to_matrix(), projection, size),
            eye: transform.translation,
            clip,
        }
    }

    /// Where `p` is on the screen, if in front of the camera.
    pub fn screen(&self, p: cupola_core::georef::Enh) -> Option<egui::Pos2> {
        self.local(self.georef.to_local(p))
    }

    /// Where the scene's point `p` (local metres) is on the screen, if in front of the camera.
    pub fn local(&self, p: bevy::math::Vec3) -> Option<egui::Pos2> {
        self.camera
            .project(p)
            .map(|s| self.clip.min + egui::vec2(s.x, s.y))
    }
}
