//! Mipmaps for textures that arrive without them.
//!
//! glTF textures are usually PNG or JPEG, which carry one level only; sampled at a distance a
//! masonry texture then shimmers and shows moiré. [`mip_chain_rgba8`] builds the full chain
//! down to 1×1 by 2×2 box filtering. For sRGB textures the average is taken in linear light
//! (averaging encoded values darkens fine detail), and alpha is averaged linearly.

use super::srgb::{decode_table, linear_to_srgb};

/// The whole mip chain of an RGBA8 image, level 0 first, levels concatenated; returns the
/// bytes and the number of levels.
pub fn mip_chain_rgba8(width: u32, height: u32, level0: &[u8], srgb: bool) -> (Vec<u8>, u32) {
    assert_eq!(
        level0.len(),
        (width * height * 4) as usize,
        "RGBA8 data of the wrong size"
    );
    let to_linear: [f32; 256] = if srgb {
        decode_table()
    } else {
        std::array::from_fn(|v| v as f32 / 255.0)
    };
    let encode = |c: f32| -> u8 {
        let c = c.clamp(0.0, 1.0);
        let e = if srgb { linear_to_srgb(c) } else { c };
        (e * 255.0 + 0.5) as u8
    };
    let mut out = level0.to_vec();
    let (mut w, mut h) = (width, height);
    let mut prev_start = 0usize;
    let mut levels = 1;
    while w > 1 || h > 1 {
        let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
        let start = out.len();
        out.resize(start + (nw * nh * 4) as usize, 0);
        for y in 0..nh {
            for x in 0..nw {
                let mut acc = [0.0f32; 4];
                for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    let sx = (2 * x + dx).min(w - 1);
                    let sy = (2 * y + dy).min(h - 1);
                    let i = prev_start + ((sy * w + sx) * 4) as usize;
                    for c in 0..3 {
                        acc[c] += to_linear[out[i + c] as usize];
                    }
                    acc[3] += out[i + 3] as f32 / 255.0;
                }
                let o = start + ((y * nw + x) * 4) as usize;
                for c in 0..3 {
                    out[o + c] = encode(acc[c] * 0.25);
                }
                out[o + 3] = ((acc[3] * 0.25).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
            }
        }
        prev_start = start;
        w = nw;
        h = nh;
        levels += 1;
    }
    (out, levels)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_checkerboard_averages_to_mid_grey_in_linear_light() {
        // 4×2 black and white columns.
        let mut data = Vec::new();
        for _y in 0..2 {
            for x in 0..4 {
                let v = if x % 2 == 0 { 0 } else { 255 };
                data.extend([v, v, v, 255]);
            }
        }
        let (chain, levels) = mip_chain_rgba8(4, 2, &data, true);
        assert_eq!(levels, 3); // 4×2, 2×1, 1×1
        assert_eq!(chain.len(), (4 * 2 + 2 + 1) * 4);
        // Half the light of white is sRGB 188, not 128.
        assert_eq!(&chain[32..36], &[188, 188, 188, 255]);
        assert_eq!(&chain[40..44], &[188, 188, 188, 255]);
        let (plain, _) = mip_chain_rgba8(4, 2, &data, false);
        assert_eq!(plain[32], 128);
    }
}
