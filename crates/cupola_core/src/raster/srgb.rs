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

/// Linear light to an 8-bit sRGB value, rounded to the nearest (halves away from zero); 0
/// for NaN.
///
/// The byte is found among the 255 least values of light that encode to each byte above 0
/// (eight comparisons), not by a power per value: [`linear_to_srgb`] rises with the light,
/// so the two give the same byte (a test holds them equal at every switch and over a sweep).
#[inline]
pub fn linear_to_srgb8(c: f32) -> u8 {
    switches().partition_point(|&s| s <= c) as u8
}

/// The byte [`linear_to_srgb`] rounds `c` to.
fn encoded8(c: f32) -> u8 {
    (linear_to_srgb(c) * 255.0).round() as u8
}

/// For each byte `k` from 1 to 255, the least light that [`encoded8`] takes to `k` or more:
/// found by bisection over the floats' bit patterns, which order non-negative floats as
/// their values.
fn switches() -> &'static [f32; 255] {
    static SWITCHES: std::sync::OnceLock<[f32; 255]> = std::sync::OnceLock::new();
    SWITCHES.get_or_init(|| {
        std::array::from_fn(|k| {
            let byte = k as u8 + 1;
            let (mut lo, mut hi) = (0u32, 1f32.to_bits());
            // encoded8(lo) < byte <= encoded8(hi).
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if encoded8(f32::from_bits(mid)) >= byte {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            f32::from_bits(hi)
        })
    })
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
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(f32::INFINITY), 255);
        assert_eq!(linear_to_srgb8(f32::NEG_INFINITY), 0);
    }

    #[test]
    fn the_byte_found_among_the_switches_is_the_byte_the_power_gives() {
        // Either side of every switch, a few floats apart.
        for &s in switches() {
            for d in -16i64..=16 {
                let c = f32::from_bits((s.to_bits() as i64 + d).max(0) as u32);
                assert_eq!(linear_to_srgb8(c), encoded8(c), "{c:e}");
            }
        }
        // And a sweep of every 251st float from 0 to 1 (4.2 million of them), and beyond.
        let mut bits = 0u32;
        while bits <= 1.2f32.to_bits() {
            let c = f32::from_bits(bits);
            assert_eq!(linear_to_srgb8(c), encoded8(c), "{c:e}");
            bits += 251;
        }
    }
}
