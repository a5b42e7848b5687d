//! Triangle meshes and what is built over them: the vertex → triangle incidence, boundary
//! loops, the bounding-volume hierarchy that picking, walking and the dome labels cast rays
//! against (and that finds nearest points), one triangle's nearest point, and the deviation
//! of one surface from another; the eigen-decomposition of a symmetric 3 × 3 matrix; the
//! thin-plate spline, the smooth interpolant of scattered
//! values; the surface of a dome's or vault's point cloud, and the k-d tree its points are
//! picked and drawn by.

pub(crate) mod boundary;
pub(crate) mod bvh;
pub(crate) mod cloud_surface;
pub(crate) mod deviation;
pub(crate) mod eigen;
pub(crate) mod incidence;
pub(crate) mod mesh;
pub(crate) mod point_index;
pub(crate) mod thin_plate;
pub(crate) mod triangle;

pub use bvh::{Bvh, Hit, Ray, Segment};
pub use cloud_surface::{CloudSurface, GAP_FACTOR, cloud_surface};
pub use deviation::{Deviation, deviation};
pub use mesh::{Aabb, Mesh, MeshError};
pub use point_index::{LEAF, Piece, PointHit, PointIndex};
pub use thin_plate::ThinPlate;
pub use triangle::closest_point;
