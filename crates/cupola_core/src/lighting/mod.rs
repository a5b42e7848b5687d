//! Lighting data of a monument: the lightmap atlas (UV1 charts packed into one texture).

pub mod atlas;
