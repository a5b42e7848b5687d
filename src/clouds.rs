//! Point clouds in the walkthrough: a scene's LAS, LAZ, E57 or face-less PLY model drawn as
//! points ([`crate::cloud_pieces`]: read in the background, one point-list mesh per level of
//! detail of each piece, so what a frame draws is bounded by the pixels it covers), picked
//! point by point, and coloured by the density view.
//!
//! The collision world keeps each cloud's index beside the BVH
//! ([`crate::scene::CollisionWorld::clouds`]): picks and pointer hits meet its points, and a
//! measurement on a cloud reads the point's own CRS coordinates, and Walk mode stands on its
//! points as on a surface ([`crate::scene::CollisionWorld::solids`]). This module's
//! [`PointCloudPlugin`] adds what the walkthrough does with the points: while a cloud shows,
//! the views draw without MSAA ([`PointsAntiAliasing`]), and with the density view on
//! ([`crate::survey::SurveyDisplay::density`]) every level of every piece is recoloured by
//! survey points per m² on the ramp surfaces share, through the look plugin's density layer:
//! worked out in the background ([`CloudDensities`], "Density view" on the status bar,
//! cancellable there), the points keep their own colours until it is done.
//!
//! Limits: points are one pixel wide; a cloud casts no shadow and takes no baked light.

use crate::cloud_pieces::{
    CloudMaterial, CloudPiece, SceneCloud, level_slots, point_mesh, unorm16,
};
use crate::look::{LookLayer, LookRequest};
use crate::scene::CurrentScene;
use crate::survey::{DENSITY_RADIUS_M, DensityLegend, SceneSurvey, SurveyDisplay};
use crate::tasks::Run;
use bevy::prelude::*;
use cupola_core::progress::Progress;
use std::collections::HashSet;

pub struct PointCloudPlugin;

impl Plugin for PointCloudPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<crate::look::LookPlugin>() {
            app.add_plugins(crate::look::LookPlugin);
        }
        app.init_resource::<CloudDensities>();
        crate::tasks::list_on_job_board::<CloudDensities>(app);
        app.add_systems(Update, points_without_msaa).add_systems(
            Update,
            colour_by_density
                .after(crate::survey::SurveySystems)
                .after(crate::scene::SceneSystems)
                .run_if(resource_exists::<CloudMaterial>)
                .run_if(resource_exists::<SurveyDisplay>),
        );
    }
}

/// The cameras that draw the scene: the navigated one and a comparison's other side.
type ViewCameras = (
    With<Camera3d>,
    Or<(
        With<crate::navigation::NavCamera>,
        With<crate::picking::PickFrom>,
    )>,
);

/// Marks a camera whose multisampling [`points_without_msaa`] turned off.
#[derive(Component)]
pub struct PointsAntiAliasing;

/// While the scene has a point cloud, its views draw without multisampling, anti-aliased by
/// FXAA instead: under MSAA a one-pixel point covers a part of each of the pixels it
/// straddles and a sparse scan reads as a haze; without it every point is a whole pixel.
fn points_without_msaa(
    mut commands: Commands,
    clouds: Query<(), With<SceneCloud>>,
    cameras: Query<(Entity, Has<PointsAntiAliasing>), ViewCameras>,
) {
    let points = !clouds.is_empty();
    for (camera, ours) in &cameras {
        if points && !ours {
            commands.entity(camera).insert((
                Msaa::Off,
                bevy::anti_alias::fxaa::Fxaa::default(),
                PointsAntiAliasing,
            ));
        } else if !points && ours {
            commands
                .entity(camera)
                .insert(Msaa::default())
                .remove::<(bevy::anti_alias::fxaa::Fxaa, PointsAntiAliasing)>();
        }
    }
}

/// A level of a piece coloured by the density view: its entity, points and densities.
pub type PieceDensity = (Entity, Vec<Vec3>, Vec<f32>);

/// The density view's colouring of the clouds' points, in the background (millions of points
/// would hold the frames), shown and cancellable on the status bar as "Density view".
#[derive(Resource, Default)]
pub struct CloudDensities {
    pub run: Run<Vec<PieceDensity>>,
    /// The pieces asked for since the view came on: in flight or coloured.
    asked: HashSet<Entity>,
    /// Whether no piece was coloured when the run in flight started: the ramp is then the
    /// clouds' own, unless the surfaces set it.
    fresh: bool,
}

crate::tasks::board_run!(CloudDensities, "Density view");

/// The density view on clouds: each level's points coloured by survey points per m², worked
/// out in the background and applied when done. Pieces are asked for once while the view is
/// on, so a run cancelled from the status bar stays cancelled until the view comes on again.
#[allow(clippy::too_many_arguments)]
fn colour_by_density(
    display: Res<SurveyDisplay>,
    survey: Res<SceneSurvey>,
    scene: Option<Res<CurrentScene>>,
    mut legend: ResMut<DensityLegend>,
    mut densities: ResMut<CloudDensities>,
    mut meshes: ResMut<Assets<Mesh>>,
    material: Res<CloudMaterial>,
    clouds: Query<&SceneCloud>,
    pieces: Query<(Entity, &CloudPiece, &ChildOf, Option<&crate::look::Look>)>,
    surfaces: Query<&crate::look::Look, Without<CloudPiece>>,
    mut looks: MessageWriter<LookRequest>,
) {
    let coloured =
        |look: Option<&crate::look::Look>| look.is_some_and(|l| l.has(LookLayer::Density));
    if !display.density || scene.is_none() {
        densities.run.reset();
        densities.asked.clear();
        for (e, _, _, look) in &pieces {
            if coloured(look) {
                looks.write(LookRequest::clear(e, LookLayer::Density));
            }
        }
        return;
    }
    let Some(found) = densities.run.finish() else {
        if densities.run.is_running() {
            return;
        }
        let fresh = pieces.iter().all(|(.., look)| !coloured(look));
        let todo: Vec<_> = pieces
            .iter()
            .filter(|(e, .., look)| !coloured(*look) && !densities.asked.contains(e))
            .filter_map(|(e, p, parent, _)| {
                let scan = clouds.get(parent.parent()).ok()?.points.clone()?;
                Some((e, *p, scan))
            })
            .collect();
        if todo.is_empty() {
            return;
        }
        densities.asked.extend(todo.iter().map(|(e, ..)| *e));
        densities.fresh = fresh;
        let survey = survey.local.clone();
        let progress = Progress::default();
        let report = progress.clone();
        densities.run.start(progress, move || {
            let mut out = Vec::with_capacity(todo.len());
            for (k, (e, p, scan)) in todo.iter().enumerate() {
                if report.is_cancelled() {
                    return Err("cancelled".to_string());
                }
                let points: Vec<Vec3> = level_slots(scan, p.piece, p.level)
                    .map(|s| scan.index.points[s])
                    .collect();
                let d = cupola_core::survey::survey_density(&points, &survey, DENSITY_RADIUS_M);
                out.push((*e, points, d));
                report.set((k + 1) as f32 / todo.len() as f32);
            }
            Ok(out)
        });
        return;
    };
    // Pieces gone meanwhile (another scene, a cloud read again) are passed by.
    let found: Vec<PieceDensity> = found
        .into_iter()
        .filter(|(e, ..)| pieces.contains(*e))
        .collect();
    // The ramp is the surfaces' where they have set it (this frame, or coloured before);
    // else the clouds set it from their points, as surfaces do, each time the view comes on.
    let surfaces_set = legend.is_changed() || surfaces.iter().any(|l| l.has(LookLayer::Density));
    if legend.full <= 0.0 || (densities.fresh && !surfaces_set) {
        *legend = DensityLegend::of(found.iter().flat_map(|(_, _, d)| d.iter().copied()));
    }
    // The points' own material: white and unlit, so they show the colours given them.
    for (e, points, d) in found {
        let colours = legend.colours(&d).iter().map(|c| c.map(unorm16)).collect();
        let mesh = meshes.add(point_mesh(points, colours));
        looks.write(LookRequest::set(
            e,
            LookLayer::Density,
            Some(mesh),
            material.0.clone(),
        ));
    }
}
