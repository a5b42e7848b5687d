//! Printed images: a software canvas, the false-colour scales, the font that letters them,
//! mip chains for textures, the sRGB transfer function and PNG encoding.

pub(crate) mod canvas;
pub(crate) mod colour;
pub(crate) mod font;
pub(crate) mod mips;
pub(crate) mod png;
pub(crate) mod srgb;

pub use canvas::{Canvas, format_value};
pub use colour::{ColourScale, rgba, zone_colour};
pub use mips::mip_chain_rgba8;
pub use png::encode_rgb;
pub use srgb::{linear_to_srgb, linear_to_srgb8, srgb_to_linear};
