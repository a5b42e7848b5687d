//! What a visitor of the walkthrough does: walk (collision physics), look through a camera
//! (pixel ↔ ray), pick points with snapping, and read measurements between them.

pub mod camera;
pub mod measurement;
pub mod picking;
pub mod walk;
