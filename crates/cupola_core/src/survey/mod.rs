//! Total-station survey points: reading and writing their CSV files, their codes, how densely
//! they cover a model's surfaces, and the model reconstructed from them.

pub(crate) mod codes;
pub(crate) mod density;
pub(crate) mod points;
pub mod reconstruct;

pub use density::{density_colour, survey_density};
pub use points::{SkippedRow, SurveyError, SurveyFile, SurveyPoint, read_csv, read_survey};
