//! Restoration proposals: hotspots on the monument, the states an authority compares, and how
//! far each proposal departs from today's fabric.

pub(crate) mod deviation;
pub(crate) mod hotspots;

pub use deviation::{DeviationMap, deviation_map, placed_meshes, scene_deviation};
pub use hotspots::{Presentation, visibility_for};
