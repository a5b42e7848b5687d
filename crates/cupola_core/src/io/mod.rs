//! Files: glTF models, scene files, and the atomic write every file Cupola writes goes
//! through.

pub mod atomic;
pub mod gltf;
pub mod scene;
