//! What a visitor of the walkthrough does: walk (collision physics), look through a camera
//! (pixel ↔ ray), pick points with snapping, and read measurements between them.

pub(crate) mod camera;
pub(crate) mod measurement;
pub(crate) mod picking;
pub(crate) mod walk;

pub use camera::{CameraView, project};
pub use measurement::{
    DistanceReading, Measurement, MeasurementCsvError, MeasurementKind, MeasurementRow,
    PickedPoint, PointSource, distance, measurements_to_csv, parse_measurements_csv,
};
pub use picking::{Pick, SNAP_PIXELS, SnapTargets, pick_at};
pub use walk::{WalkParams, Walker, step};
