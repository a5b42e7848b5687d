//! Total-station survey points: reading and writing their CSV files, and how densely they
//! cover a model's surfaces.

pub mod density;
pub mod points;
