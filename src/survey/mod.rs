//! Survey points: the scene's total-station points, the measurements the model rests on.
//!
//! The plugin takes the survey points the scene was loaded with into [`SceneSurvey`]
//! (coordinates in `f64`, as surveyed) and, while [`SurveyDisplay::show`] is on, draws every
//! point as a green marker in the local frame. The Survey window ([`window`]) lists them
//! (filterable by code), names the one under the cursor and runs the reconstruction.
//!
//! The density view ([`SurveyDisplay::density`]) recolours every surface of the scene by
//! survey points per m² ([`cupola_core::survey::density`]) within [`DENSITY_RADIUS_M`],
//! unlit, as the [`LookLayer::Density`] layer of the look plugin ([`crate::look`]), which
//! puts each surface's own look back when the view is turned off and decides what shows
//! where other views colour the same surface (a dome overlay wins on the dome). A point
//! cloud's points are coloured on the same ramp by [`crate::clouds`].

pub mod window;

use crate::look::{Look, LookLayer, LookRequest, original_mesh};
use crate::scene::CurrentScene;
use bevy::gizmos::config::GizmoConfigStore;
use bevy::prelude::*;
use cupola_core::georef::Georef;
use cupola_core::survey::SurveyPoint;

/// Radius of the disc survey points are counted in for the density view, metres.
pub const DENSITY_RADIUS_M: f32 = 2.0;

pub struct SurveyPlugin;

impl Plugin for SurveyPlugin {
    fn build(&self, app: &mut App) {
        if !app.is_plugin_added::<crate::look::LookPlugin>() {
            app.add_plugins(crate::look::LookPlugin);
        }
        app.init_resource::<SceneSurvey>()
            .init_resource::<SurveyDisplay>()
            .init_resource::<DensityLegend>()
            .add_systems(
                Update,
                (
                    load_survey.run_if(resource_exists_and_changed::<CurrentScene>),
                    apply_density_view.run_if(resource_exists::<Assets<StandardMaterial>>),
                )
                    .chain()
                    .in_set(SurveySystems),
            )
            .add_systems(
                Update,
                draw_survey_points.run_if(resource_exists::<GizmoConfigStore>),
            );
    }
}

/// The survey plugin's systems: the points taken in, the density view's surfaces coloured
/// (and its ramp set).
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct SurveySystems;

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

/// Takes the points [`cupola_core::scene::load`] read with the scene.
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

impl DensityLegend {
    /// The ramp for these densities: its top their 95th percentile (at least 0.05 per m²).
    pub fn of(densities: impl Iterator<Item = f32>) -> DensityLegend {
        let mut all: Vec<f32> = densities.collect();
        all.sort_by(f32::total_cmp);
        DensityLegend {
            full: all
                .get(all.len() * 95 / 100)
                .copied()
                .unwrap_or(0.0)
                .max(0.05),
        }
    }

    /// Vertex colours (linear RGBA) of these densities on the ramp.
    pub fn colours(&self, densities: &[f32]) -> Vec<[f32; 4]> {
        densities
            .iter()
            .map(|d| {
                let [r, g, b] = cupola_core::survey::density_colour(*d, self.full);
                [r, g, b, 1.0]
            })
            .collect()
    }
}

#[allow(clippy::type_complexity)]
fn apply_density_view(
    display: Res<SurveyDisplay>,
    survey: Res<SceneSurvey>,
    mut legend: ResMut<DensityLegend>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    surfaces: Query<
        (Entity, &Mesh3d, Option<&Look>, &GlobalTransform),
        (
            With<MeshMaterial3d<StandardMaterial>>,
            Without<crate::cloud_pieces::CloudPiece>,
        ),
    >,
    mut looks: MessageWriter<LookRequest>,
) {
    // Requests take effect the frame they are sent, so the looks say what is coloured.
    let coloured = |look: Option<&Look>| look.is_some_and(|l| l.has(LookLayer::Density));
    let any_coloured = surfaces.iter().any(|(_, _, look, _)| coloured(look));
    if !display.density {
        if any_coloured {
            looks.write(LookRequest::clear_layer(LookLayer::Density));
        }
        return;
    }
    if surfaces.iter().all(|(_, _, look, _)| coloured(look)) {
        return;
    }
    // Densities of every surface first, so the ramp is shared; from each surface's own mesh,
    // whatever another view shows on it now.
    let mut found = Vec::new();
    for (e, mesh, look, transform) in &surfaces {
        if coloured(look) {
            continue;
        }
        let original = original_mesh(mesh, look);
        let Some(m) = meshes.get(original) else {
            continue;
        };
        let Some(core) = crate::scene::core_mesh(m) else {
            continue;
        };
        let world: Vec<Vec3> = core
            .positions
            .iter()
            .map(|p| transform.transform_point(*p))
            .collect();
        let density = cupola_core::survey::survey_density(&world, &survey.local, DENSITY_RADIUS_M);
        found.push((e, original.clone(), density));
    }
    // The ramp is set by the first surfaces coloured once the view is on; a surface that
    // appears later (a model still loading) joins it on the same ramp.
    if found.is_empty() {
        return;
    }
    if !any_coloured {
        *legend = DensityLegend::of(found.iter().flat_map(|(.., d)| d.iter().copied()));
    }
    let unlit = materials.add(StandardMaterial {
        base_color: Color::WHITE,
        unlit: true,
        ..default()
    });
    for (e, original, density) in found {
        let Some(original) = meshes.get(&original) else {
            continue;
        };
        let mut coloured = original.clone();
        coloured.insert_attribute(Mesh::ATTRIBUTE_COLOR, legend.colours(&density));
        let coloured = meshes.add(coloured);
        looks.write(LookRequest::set(
            e,
            LookLayer::Density,
            Some(coloured),
            unlit.clone(),
        ));
    }
}
