//! Restoration proposals: hotspots on the monument, the states an authority compares, and how
//! far each proposal departs from today's fabric, and how much new work it is (areas and
//! volumes).

pub(crate) mod deviation;
pub(crate) mod hotspots;
pub(crate) mod quantities;

pub use deviation::{
    AlternativeSurfaces, DeviationMap, alternative_surfaces, deviation_map, placed_meshes,
    scene_deviation, scene_quantities, shown_meshes,
};
pub use hotspots::{Hotspot, Presentation, visibility_for};
pub use quantities::{COLUMNS, PARALLEL_DEG, Quantities, REACH_M, quantities};
