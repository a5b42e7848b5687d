//! Lighting of a monument: the lightmap atlas (UV1 charts packed into one texture, or
//! unwrapped for a model that brings none), a model's own UV1 checked for shared texels
//! (one lightmap per mesh where its meshes' charts lie on each other), the
//! sun and sky, the texels of a lightmap on the model, and the baker that fills them with
//! direct and bounced light; and the exposure an eye or a camera takes of it.

pub(crate) mod atlas;
pub(crate) mod bake;
pub(crate) mod exposure;
pub(crate) mod files;
pub(crate) mod own_uv1;
pub(crate) mod presets;
pub(crate) mod scene_bake;
pub(crate) mod sky;
pub(crate) mod sun;
pub(crate) mod texels;
pub(crate) mod unwrap;

pub use atlas::lightmap_side;
pub use bake::{
    AlbedoTexture, BakeOptions, Lightmap, Lights, LinearImage, PointLight, SunLight, Surface, bake,
    bake_threads,
};
pub use exposure::{
    BRIGHTENING_SECS, DARKENING_SECS, EV100_RANGE, KEY, ShownLights, adapt, direct_luminance,
    ev100_for, key, luminance, meter, metering_pattern,
};
pub use files::{lightmap_size, read_lightmap, write_lightmap};
pub use own_uv1::{
    CHECK_SIDE, LightmapLayout, LightmapOwner, PrimitiveKey, Uv1Overlaps, cached_layout,
    layout_cache_path, layout_of, lightmap_owners, mesh_lightmap_path, primitive_key, uv1_overlaps,
};
pub use presets::{LightingPreset, SunDef, slug};
pub use scene_bake::{
    LightmapTarget, LightmappedModel, ModelLightmap, Proposal, bake_scene, bake_scene_as,
    lightmap_path, lightmapped_model, lit_proposals, unwrap_input,
};
pub use sky::{Sky, SkyModel};
pub use sun::SUN_ANGULAR_RADIUS;
pub use texels::{Texel, TexelMap, atlas_metres, rasterize};
pub use unwrap::{
    LightmapUv, MAX_CHART_TEXELS, PADDING_TEXELS, brings_uv1, cache_path, cached_unwrap,
    corner_vertices, from_cache_bytes, unwrap, unwrap_key, with_corner_uv1,
};
