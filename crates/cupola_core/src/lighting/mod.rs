//! Lighting of a monument: the lightmap atlas (UV1 charts packed into one texture, or
//! unwrapped for a model that brings none), the
//! sun and sky, the texels of a lightmap on the model, and the baker that fills them with
//! direct and bounced light.

pub mod atlas;
pub mod bake;
pub mod files;
pub mod presets;
pub mod scene_bake;
pub mod sky;
pub mod sun;
pub mod texels;
pub mod unwrap;
