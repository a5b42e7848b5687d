//! Files: glTF models, scene files, the CSV tables Cupola writes, and the atomic write every
//! file Cupola writes goes through.

pub mod atomic;
pub mod gltf;
pub mod scene;
pub mod table;
