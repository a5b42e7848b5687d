//! Survey points: the scene's total-station points, the measurements the model rests on.
//!
//! The plugin takes the survey points the scene was loaded with into [`SceneSurvey`]
//! (coordinates in `f64`, as surveyed) and, while [`SurveyDisplay::show`] is on, draws every
//! point as a green marker in the local frame. The UI lists them (filterable by code) and
//! names the one under the cursor.
//!
//! The density view ([`SurveyDisplay::density`]) recolours every surface of the scene by
//! survey points per m² ([`crate::density`]) within [`DENSITY_RADIUS_M`], unlit, and puts
//! the original meshes and materials back when it is turned off. A dome overlay
//! ([`super::dome::DomeOverlay`]) comes first on the dome: the density view leaves that
//! surface alone while the overlay shows, and colours it, on the ramp it started with, once
//! the overlay hands it back.

use super::dome::DomeOriginal;
use super::scene::CurrentScene;
use crate::georef::Georef;
use crate::survey::SurveyPoint;
use bevy::gizmos::config::GizmoConfigStore;
use bevy::prelude::*;

/// Radius of the disc survey points are counted in for the density view, metres.
pub const DENSITY_RADIUS_M: f32 = 2.0;

pub struct SurveyPlugin;

impl Plugin for SurveyPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<SceneSurvey>()
            .init_resource::<SurveyDisplay>()
            .init_resource::<DensityLegend>()
            .add_systems(
                Update,
                (
                    load_survey.run_if(resource_exists_and_changed::<CurrentScene>),
                    apply_density_view.run_if(resource_exists::<Assets<StandardMaterial>>),
                )
                    .chain(),
            )
            .add_systems(
                Update,
                draw_survey_points.run_if(resource_exists::<GizmoConfigStore>),
            );
    }
}

/// The current scene's survey points and their stated accuracy.
#[derive(Resource, Clone, Debug, Default)]
pub struct SceneSurvey {
    pub points: Vec<SurveyPoint>,
    pub accuracy_mm: f64,
    /// Local positions, for drawing and snapping.
    pub local: Vec<Vec3>,
}

impl SceneSurvey {
    pub fn new(points: Vec<SurveyPoint>, accuracy_mm: f64, georef: &Georef) -> SceneSurvey {
        let local = points.iter().map(|p| georef.to_local(p.position)).collect();
        SceneSurvey {
            points,
            accuracy_mm,
            local,
        }
    }
}

#[derive(Resource, Clone, Debug, Default)]
pub struct SurveyDisplay {
    pub show: bool,
    /// Colour the surfaces by survey density.
    pub density: bool,
    /// Only points whose code contains this text are listed and drawn.
    pub code_filter: String,
}

impl SurveyDisplay {
    pub fn shows(&self, p: &SurveyPoint) -> bool {
        self.code_filter.is_empty()
            || p.code
                .to_lowercase()
                .contains(&self.code_filter.to_lowercase())
    }
}

/// Takes the points [`crate::scene::load`] read with the scene.
fn load_survey(scene: Res<CurrentScene>, mut survey: ResMut<SceneSurvey>) {
    let def = &scene.0;
    *survey = match &def.survey {
        Some(s) => SceneSurvey::new(s.points.clone(), s.accuracy_mm, &def.georeference),
        None => SceneSurvey::default(),
    };
}

fn draw_survey_points(survey: Res<SceneSurvey>, display: Res<SurveyDisplay>, mut gizmos: Gizmos) {
    if !display.show {
        return;
    }
    let green = Color::srgb(0.1, 0.95, 0.2);
    for (p, local) in survey.points.iter().zip(&survey.local) {
        if display.shows(p) {
            gizmos
                .sphere(Isometry3d::from_translation(*local), 0.04, green)
                .resolution(8);
        }
    }
}

/// The top of the density colour ramp, points per m² (the 95th percentile of the scene's
/// vertex densities, so a few dense corners do not wash out the rest).
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct DensityLegend {
    pub full: f32,
}

/// What a surface showed before the density view replaced it.
#[derive(Component, Clone, Debug)]
pub struct DensityOriginal {
    pub mesh: Handle<Mesh>,
    pub material: Handle<StandardMaterial>,
}

#[allow(clippy::type_complexity, clippy::too_many_arguments)]
fn apply_density_view(
    mut commands: Commands,
    display: Res<SurveyDisplay>,
    survey: Res<SceneSurvey>,
    mut legend: ResMut<DensityLegend>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    mut plain: Query<
        (
            Entity,
            &mut Mesh3d,
            &mut MeshMaterial3d<StandardMaterial>,
            &GlobalTransform,
        ),
        (Without<DensityOriginal>, Without<DomeOriginal>),
    >,
    mut shown: Query<(
        Entity,
        &mut Mesh3d,
        &mut MeshMaterial3d<StandardMaterial>,
        &DensityOriginal,
    )>,
) {
    if !display.density {
        for (e, mut mesh, mut material, original) in &mut shown {
            mesh.0 = original.mesh.clone();
            material.0 = original.material.clone();
            commands.entity(e).remove::<DensityOriginal>();
        }
        return;
    }
    if plain.is_empty() {
        return;
    }
    // Densities of every surface first, so the ramp is shared.
    let mut found = Vec::new();
    for (e, mesh, _, transform) in &plain {
        let Some(m) = meshes.get(&mesh.0) else {
            continue;
        };
        let Some(core) = super::scene::core_mesh(m) else {
            continue;
        };
        let world: Vec<Vec3> = core
            .positions
            .iter()
            .map(|p| transform.transform_point(*p))
            .collect();
        found.push((
            e,
            crate::density::survey_density(&world, &survey.local, DENSITY_RADIUS_M),
        ));
    }
    // The ramp is set when the view is turned on; a surface coloured later (the dome, handed
    // back by its overlay) joins it on the same ramp.
    let full = if shown.is_empty() {
        let mut all: Vec<f32> = found.iter().flat_map(|(_, d)| d.iter().copied()).collect();
        all.sort_by(f32::total_cmp);
        all.get(all.len() * 95 / 100)
            .copied()
            .unwrap_or(0.0)
            .max(0.05)
    } else {
        legend.full
    };
    legend.full = full;
    let unlit = materials.add(StandardMaterial {
        base_color: Color::WHITE,
        unlit: true,
        ..default()
    });
    for (e, density) in found {
        let Ok((_, mut mesh, mut material, _)) = plain.get_mut(e) else {
            continue;
        };
        let Some(original) = meshes.get(&mesh.0) else {
            continue;
        };
        let colours: Vec<[f32; 4]> = density
            .iter()
            .map(|d| {
                let [r, g, b] = crate::density::colour(*d, full);
                [r, g, b, 1.0]
            })
            .collect();
        let mut coloured = original.clone();
        coloured.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
        let original = DensityOriginal {
            mesh: mesh.0.clone(),
            material: material.0.clone(),
        };
        mesh.0 = meshes.add(coloured);
        material.0 = unlit.clone();
        commands.entity(e).insert(original);
    }
}
