//! Printed images: a software canvas, the false-colour scales, the font that letters them,
//! and mip chains for textures.

pub mod canvas;
pub mod colour;
pub mod font;
pub mod mips;
