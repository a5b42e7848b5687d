//! Restoration proposals: hotspots on the monument and the states an authority compares.

pub mod hotspots;
