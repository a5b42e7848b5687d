//! Triangle meshes and what is built over them: the vertex → triangle incidence, boundary
//! loops, and the bounding-volume hierarchy that picking, walking and the dome labels cast rays against.

pub mod boundary;
pub mod bvh;
pub mod incidence;
pub mod mesh;
