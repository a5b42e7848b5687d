//! Lightmap files: Radiance RGBE (`.hdr`), linear irradiance in lux, written atomically and
//! read back with errors that name the file.

use super::bake::Lightmap;
use glam::Vec3;
use std::path::Path;

/// Writes `lightmap` to `path` (Radiance `.hdr`) through a temporary file and a rename.
pub fn write_lightmap(path: &Path, lightmap: &Lightmap) -> Result<(), String> {
    let pixels: Vec<image::Rgb<f32>> = lightmap
        .texels
        .iter()
        .map(|v| image::Rgb([v.x.max(0.0), v.y.max(0.0), v.z.max(0.0)]))
        .collect();
    let mut bytes = Vec::new();
    image::codecs::hdr::HdrEncoder::new(&mut bytes)
        .encode(&pixels, lightmap.width as usize, lightmap.height as usize)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    crate::io::atomic::write_atomic(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// The width and height of a lightmap file, from its header alone.
pub fn lightmap_size(path: &Path) -> Result<(u32, u32), String> {
    use image::ImageDecoder;
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let decoder = image::codecs::hdr::HdrDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| format!("{}: not a Radiance .hdr lightmap: {e}", path.display()))?;
    Ok(decoder.dimensions())
}

/// Reads a lightmap written by [`write_lightmap`] (or any Radiance `.hdr`).
pub fn read_lightmap(path: &Path) -> Result<Lightmap, String> {
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let decoder = image::codecs::hdr::HdrDecoder::new(std::io::BufReader::new(file))
        .map_err(|e| format!("{}: not a Radiance .hdr lightmap: {e}", path.display()))?;
    let image = image::DynamicImage::from_decoder(decoder)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_rgb32f();
    let (width, height) = image.dimensions();
    let texels: Vec<Vec3> = image.pixels().map(|p| Vec3::from(p.0)).collect();
    if let Some(i) = texels.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "{}: texel ({}, {}) is not a finite value",
            path.display(),
            i as u32 % width,
            i as u32 / width
        ));
    }
    Ok(Lightmap {
        width,
        height,
        texels,
    })
}
