//! Analysis of a frescoed dome for its planar development: curvature of the surface,
//! horizontal contours, the main sectors, the zones fit for the drawing scale, and the
//! report (`zones.ron`, `zones.csv`, false-colour images) of them.

pub mod contour;
pub mod curvature;
pub mod development;
pub mod report;
pub mod sectors;
pub mod zones;
