//! Triangle meshes and what is built over them: the vertex → triangle incidence, boundary
//! loops, the bounding-volume hierarchy that picking, walking and the dome labels cast rays
//! against (and that finds nearest points), one triangle's nearest point, and the deviation
//! of one surface from another.

pub mod boundary;
pub mod bvh;
pub mod deviation;
pub mod incidence;
pub mod mesh;
pub mod triangle;
