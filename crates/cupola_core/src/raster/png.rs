//! PNG files of the images Cupola makes, 8-bit RGB: in memory ([`encode_rgb`]: canvases,
//! generated textures, screenshots), or streamed strip by strip ([`write_srgb_strips`]:
//! development sheets, too large to hold at once). Both keep their encoder's default
//! compression and filtering, so the same pixels always give the same bytes; only the
//! streamed file carries an sRGB chunk.

use image::RgbImage;
use std::io::Write;

/// `rgb` as PNG bytes.
pub fn encode_rgb(rgb: &RgbImage) -> Vec<u8> {
    let len = 3 * rgb.width() as usize * rgb.height() as usize;
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    image::ImageEncoder::write_image(
        encoder,
        &rgb.as_raw()[..len],
        rgb.width(),
        rgb.height(),
        image::ExtendedColorType::Rgb8,
    )
    .expect("encoding an in-memory RGB image cannot fail");
    out
}

/// Writes a PNG of `width` × `height` pixels to `out`, marked as sRGB (perceptual intent),
/// its rows coming from `strips`: whole rows of RGB bytes each, top first, `height` rows in
/// all. Only one strip is held at a time.
pub fn write_srgb_strips<W: Write>(
    out: W,
    width: u32,
    height: u32,
    strips: impl IntoIterator<Item = Vec<u8>>,
) -> std::io::Result<()> {
    let mut encoder = ::png::Encoder::new(out, width, height);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    encoder.set_source_srgb(::png::SrgbRenderingIntent::Perceptual);
    let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
    let mut stream = writer.stream_writer().map_err(std::io::Error::other)?;
    for strip in strips {
        stream.write_all(&strip)?;
    }
    stream.finish().map_err(std::io::Error::other)?;
    writer.finish().map_err(std::io::Error::other)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_encoders_give_back_the_pixels() {
        let rgb = RgbImage::from_fn(5, 3, |x, y| image::Rgb([x as u8 * 50, y as u8 * 100, 7]));
        let decoded = image::load_from_memory(&encode_rgb(&rgb))
            .unwrap()
            .to_rgb8();
        assert_eq!(
            (decoded.dimensions(), decoded.as_raw()),
            ((5, 3), rgb.as_raw())
        );
        let mut streamed = Vec::new();
        let rows = rgb.as_raw().chunks(2 * 5 * 3).map(<[u8]>::to_vec);
        write_srgb_strips(&mut streamed, 5, 3, rows).unwrap();
        let decoded = image::load_from_memory(&streamed).unwrap().to_rgb8();
        assert_eq!(
            (decoded.dimensions(), decoded.as_raw()),
            ((5, 3), rgb.as_raw())
        );
    }
}
