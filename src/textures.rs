//! Texture mipmaps: every loaded 2D RGBA8 image that came with a single level (PNG and JPEG
//! textures of glTF models, ours and users') gets its full mip chain from
//! [`cupola_core::raster::mip_chain_rgba8`], so distant masonry does not shimmer, and linear
//! samplers get 16× anisotropic filtering so walls seen at grazing angles stay sharp.
//! Render targets and compressed or already mipmapped textures are left as they are.

use bevy::image::{ImageFilterMode, ImageSampler, ImageSamplerDescriptor};
use bevy::prelude::*;
use bevy::render::render_resource::{TextureDimension, TextureFormat, TextureUsages};

pub struct TextureMipsPlugin;

impl Plugin for TextureMipsPlugin {
    fn build(&self, app: &mut App) {
        app.add_systems(PostUpdate, add_mipmaps);
    }
}

fn add_mipmaps(mut events: MessageReader<AssetEvent<Image>>, mut images: ResMut<Assets<Image>>) {
    for event in events.read() {
        let AssetEvent::LoadedWithDependencies { id } = event else {
            continue;
        };
        let Some(image) = images.get(*id) else {
            continue;
        };
        let d = &image.texture_descriptor;
        let srgb = match d.format {
            TextureFormat::Rgba8UnormSrgb => true,
            TextureFormat::Rgba8Unorm => false,
            _ => continue,
        };
        if d.mip_level_count != 1
            || d.dimension != TextureDimension::D2
            || d.size.depth_or_array_layers != 1
            || d.usage.contains(TextureUsages::RENDER_ATTACHMENT)
            || d.size.width < 2
            || d.size.height < 2
        {
            continue;
        }
        let Some(data) = image.data.as_ref() else {
            continue;
        };
        let (w, h) = (d.size.width, d.size.height);
        if data.len() != (w * h * 4) as usize {
            continue;
        }
        let (chain, levels) = cupola_core::raster::mip_chain_rgba8(w, h, data, srgb);
        let mut sampler = match &image.sampler {
            ImageSampler::Descriptor(d) => d.clone(),
            ImageSampler::Default => ImageSamplerDescriptor::linear(),
        };
        let linear = [
            sampler.mag_filter,
            sampler.min_filter,
            sampler.mipmap_filter,
        ]
        .iter()
        .all(|f| *f == ImageFilterMode::Linear);
        if linear {
            sampler.anisotropy_clamp = 16;
        }
        if let Some(mut image) = images.get_mut(*id) {
            image.data = Some(chain);
            image.texture_descriptor.mip_level_count = levels;
            image.sampler = ImageSampler::Descriptor(sampler);
        }
    }
}
