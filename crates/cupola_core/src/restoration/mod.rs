//! Restoration proposals: hotspots on the monument, the states an authority compares, and how
//! far each proposal departs from today's fabric.

pub mod deviation;
pub mod hotspots;
