//! What a visitor of the walkthrough does: walk (collision physics), look through a camera
//! (pixel ↔ ray), see a point cloud (placed, indexed, thinned with distance), pick points
//! with snapping, and read measurements between them: distances,
//! polylines, angles, heights, and regions of the surface (area, fitted plane), a surface's
//! lean and flatness against its best plane or cylinder; and the measurements as CSV,
//! GeoJSON and DXF.

pub(crate) mod camera;
pub(crate) mod exports;
pub(crate) mod flatness;
pub(crate) mod measurement;
pub(crate) mod picking;
pub(crate) mod point_cloud;
pub(crate) mod region;
pub(crate) mod walk;

pub use camera::{CameraView, project};
pub use exports::{
    MEASUREMENT_LAYERS, crs_urn, measurements_dxf, measurements_for_file, measurements_geojson,
};
pub use flatness::{
    Bin, FittedCylinder, Flatness, HISTOGRAM_BINS, Primitive, REGION_REACH_M, flatness,
    flatness_png,
};
pub use measurement::{
    AngleReading, AreaReading, DistanceReading, HeightReading, Level, Measurement,
    MeasurementCsvError, MeasurementKind, MeasurementRow, PickedPoint, PlaneOffsetReading,
    PointSource, PolylineReading, Units, angle, area, distance, height, measurements_to_csv,
    parse_measurements_csv, plane_offset, polyline,
};
pub use picking::{
    CLOUD_PICK_PIXELS, Pick, SNAP_PIXELS, SnapTargets, cloud_hit, cloud_spread, pick_at,
};
pub use point_cloud::{
    DetailLevel, MAX_LEVEL, PIECE_POINTS, PIXELS_PER_RADIAN, STONE, ScanHit, ScanPiece, ScanPoints,
};
pub use region::{FittedPlane, REGION_SAMPLES, Region, STEEPEST_DEG, region};
pub use walk::{CloudSolid, Solid, Solids, WalkParams, Walker, step};
