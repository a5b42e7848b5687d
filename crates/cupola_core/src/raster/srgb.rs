//! The sRGB transfer function (IEC 61966-2-1), the one implementation behind every image
//! Cupola decodes to linear light or encodes back: textures, mips, lightmaps, canvases and
//! development sheets.

/// Decoding: encoded 0..1 to linear light.
#[inline]
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Encoding: linear light to encoded 0..1, the light clamped to 0..1 first.
#[inline]
pub fn linear_to_srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The linear light of every 8-bit sRGB value, for decoding an image byte by byte without a
/// power per byte.
pub fn decode_table() -> [f32; 256] {
    std::array::from_fn(|i| srgb_to_linear(i as f32 / 255.0))
}

/// Linear light to an 8-bit sRGB value, rounded to the nearest (halves away from zero).
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    (linear_to_srgb(c) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_survive_decoding_and_encoding() {
        let table = decode_table();
        for (byte, &linear) in table.iter().enumerate() {
            assert_eq!(linear, srgb_to_linear(byte as f32 / 255.0));
            assert_eq!(linear_to_srgb8(linear) as usize, byte);
        }
        assert_eq!(table[0], 0.0);
        // Half the light of white is sRGB 188, not 128.
        assert_eq!(linear_to_srgb8(0.5), 188);
        assert_eq!(linear_to_srgb8(-1.0), 0);
        assert_eq!(linear_to_srgb8(2.0), 255);
    }
}
