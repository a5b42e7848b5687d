//! File formats: glTF models (packed ones made plain by [`unpack`]), the OBJ and PLY meshes
//! scans come in (turned into glTF by [`model`]), point clouds ([`cloud`]), the CSV tables, DXF drawings, PDF pages and documents Cupola
//! writes, and the atomic
//! write every file
//! Cupola writes goes through. Helpers only, below the rooms that use them: the scene file,
//! whose fields name those rooms, is [`crate::scene`].

pub(crate) mod atomic;
pub mod cloud;
pub(crate) mod document;
pub(crate) mod dxf;
pub mod gltf;
pub mod imported;
pub mod model;
pub mod obj;
pub(crate) mod pdf;
pub mod ply;
pub(crate) mod table;
pub mod unpack;

pub use atomic::{write_atomic, write_atomic_with};
pub use document::{Block, Document, Figure, document_pdf, wrap};
pub use table::csv_text;
