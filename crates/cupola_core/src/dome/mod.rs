//! Analysis of a frescoed dome for its planar development: curvature of the surface,
//! horizontal contours, the main sectors, the zones fit for the drawing scale, and the
//! report (`zones.ron`, `zones.csv`, false-colour images) of them; and the development of
//! vaults and the other painted surfaces not closed round a vertical axis ([`vault`]), and
//! of drums, cones and frustums, unrolled exactly ([`cone`]).

pub mod budget;
pub mod cone;
pub(crate) mod contour;
pub mod curvature;
pub mod development;
pub(crate) mod report;
pub(crate) mod sectors;
pub mod vault;
pub(crate) mod zones;

pub use contour::{contours, plan_curvature};
pub use report::write_zone_report;
pub use sectors::main_sectors;
pub use zones::{
    CellFuses, SectorKind, SegmentError, SegmentOptions, Segmentation, projection_error,
    segment_dome,
};
