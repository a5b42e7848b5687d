//! Survey points: the scene's total-station points, the measurements the model rests on.
//!
//! The plugin loads the scene's survey file into [`SceneSurvey`] (coordinates in `f64`, as
//! surveyed) and, while [`SurveyDisplay::show`] is on, draws every point as a green marker in
//! the local frame. The UI lists them (filterable by code) and names the one under the cursor.

use super::scene::CurrentScene;
use crate::georef::Georef;
use crate::survey::SurveyPoint;
use bevy::gizmos::config::GizmoConfigStore;
use bevy::prelude::*;

pub struct SurveyPlugin;

impl Plugin for SurveyPlugin {
    fn build(&self, app: &mut App) {
        app.init_resource::<SceneSurvey>()
            .init_resource::<SurveyDisplay>()
            .add_systems(
                Update,
                load_survey.run_if(resource_exists_and_changed::<CurrentScene>),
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

fn load_survey(scene: Res<CurrentScene>, mut survey: ResMut<SceneSurvey>) {
    let def = &scene.0;
    *survey = match &def.survey {
        Some(s) => match crate::survey::read_csv(&def.resolve(&s.file)) {
            Ok(points) => SceneSurvey::new(points, s.accuracy_mm, &def.georeference),
            Err(e) => {
                error!("{e}");
                SceneSurvey::default()
            }
        },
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
