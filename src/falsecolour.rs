//! False-colour maps of a dome's curvature and zones, and the printable images of them.
//!
//! [`ColourScale`] is the study's diverging map: negative values in blues, positive in reds,
//! and |v| within the developable band (a share of the range, [`DEVELOPABLE_SHARE`]) in
//! green, the "locally developable" areas of the study's Figure 6. The range is the 95th
//! percentile of |v| by area, so a few wild vertices at the rims do not wash the map out.
//! [`zone_colour`] gives neighbouring zones distinct hues.
//!
//! [`Canvas`] is a small software rasteriser (triangles with per-vertex colours and a depth
//! test, lines, a 3×5 pixel font for labels and legends) for the images `cupola segment`
//! writes: the top view (plan, north up) and the unrolled view (arc length along the lowest
//! contour across, height up). Pure Rust over plain data; the app colours meshes with the
//! same maps on the GPU.

use glam::DVec2;

/// Share of the range around zero drawn green, as developable.
pub const DEVELOPABLE_SHARE: f64 = 0.04;

/// A diverging colour scale for a signed field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourScale {
    /// |v| at which the colours saturate.
    pub max: f64,
    /// |v| up to which a value counts as zero (green).
    pub developable: f64,
}

impl ColourScale {
    /// The scale for `values` weighted by `weights` (vertex areas): 95th percentile of |v|.
    pub fn for_values(values: &[f64], weights: &[f64]) -> ColourScale {
        let mut pairs: Vec<(f64, f64)> = values
            .iter()
            .zip(weights)
            .filter(|(v, w)| v.is_finite() && **w > 0.0)
            .map(|(v, w)| (v.abs(), *w))
            .collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let total: f64 = pairs.iter().map(|p| p.1).sum();
        let mut acc = 0.0;
        let mut max = pairs.last().map_or(1.0, |p| p.0);
        for (v, w) in &pairs {
            acc += w;
            if acc >= 0.95 * total {
                max = *v;
                break;
            }
        }
        let max = if max > 0.0 { max } else { 1.0 };
        ColourScale {
            max,
            developable: DEVELOPABLE_SHARE * max,
        }
    }

    /// Linear RGB in [0, 1].
    pub fn colour(&self, v: f64) -> [f32; 3] {
        if !v.is_finite() {
            return [0.5, 0.5, 0.5];
        }
        if v.abs() <= self.developable {
            return [0.10, 0.62, 0.18];
        }
        let t = ((v.abs() - self.developable) / (self.max - self.developable).max(1e-30))
            .clamp(0.0, 1.0) as f32;
        let (light, dark) = if v > 0.0 {
            ([1.0, 0.85, 0.62], [0.70, 0.02, 0.02])
        } else {
            ([0.70, 0.85, 1.0], [0.02, 0.10, 0.62])
        };
        [0, 1, 2].map(|i| light[i] + (dark[i] - light[i]) * t)
    }
}

/// A distinct hue per zone (golden-ratio steps round the colour wheel), linear RGB.
pub fn zone_colour(zone: usize) -> [f32; 3] {
    let h = (zone as f32 * 0.618_034).fract();
    let s = if zone.is_multiple_of(2) { 0.55 } else { 0.38 };
    let v = if zone.is_multiple_of(3) { 0.92 } else { 0.78 };
    hsv(h, s, v)
}

fn hsv(h: f32, s: f32, v: f32) -> [f32; 3] {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match i as i32 % 6 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// An RGB image being drawn, with a depth buffer for triangles.
pub struct Canvas {
    pub width: u32,
    pub height: u32,
    pixels: Vec<[f32; 3]>,
    depth: Vec<f32>,
}

impl Canvas {
    pub fn new(width: u32, height: u32, background: [f32; 3]) -> Canvas {
        let n = (width * height) as usize;
        Canvas {
            width,
            height,
            pixels: vec![background; n],
            depth: vec![f32::NEG_INFINITY; n],
        }
    }

    fn put(&mut self, x: i64, y: i64, c: [f32; 3]) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            self.pixels[(y as u32 * self.width + x as u32) as usize] = c;
        }
    }

    /// Fills a triangle (pixel coordinates), colours interpolated, keeping the greatest depth.
    pub fn triangle(&mut self, p: [DVec2; 3], depth: [f32; 3], colour: [[f32; 3]; 3]) {
        let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
        if area.abs() < 1e-12 || p.iter().any(|q| !q.is_finite()) {
            return;
        }
        let min = p[0].min(p[1]).min(p[2]).floor().max(DVec2::ZERO);
        let max = p[0].max(p[1]).max(p[2]).ceil().min(DVec2::new(
            self.width as f64 - 1.0,
            self.height as f64 - 1.0,
        ));
        for y in min.y as i64..=max.y as i64 {
            for x in min.x as i64..=max.x as i64 {
                let q = DVec2::new(x as f64 + 0.5, y as f64 + 0.5);
                let w0 = (p[2] - p[1]).perp_dot(q - p[1]) / area;
                let w1 = (p[0] - p[2]).perp_dot(q - p[2]) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9 {
                    continue;
                }
                let w = [w0 as f32, w1 as f32, w2 as f32];
                let d = w[0] * depth[0] + w[1] * depth[1] + w[2] * depth[2];
                let i = (y as u32 * self.width + x as u32) as usize;
                if d >= self.depth[i] {
                    self.depth[i] = d;
                    self.pixels[i] = [0, 1, 2]
                        .map(|k| w[0] * colour[0][k] + w[1] * colour[1][k] + w[2] * colour[2][k]);
                }
            }
        }
    }

    /// A line `thickness` pixels wide; `dash` pixels on and off when non-zero.
    pub fn line(&mut self, a: DVec2, b: DVec2, thickness: u32, dash: u32, c: [f32; 3]) {
        let len = a.distance(b);
        let steps = (len * 2.0).ceil().max(1.0) as usize;
        let r = thickness as i64 / 2;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            if dash > 0 && ((t * len) as u32 / dash) % 2 == 1 {
                continue;
            }
            let q = a + (b - a) * t;
            for dy in -r..=r.max(thickness as i64 - 1 - r) {
                for dx in -r..=r.max(thickness as i64 - 1 - r) {
                    self.put(q.x as i64 + dx, q.y as i64 + dy, c);
                }
            }
        }
    }

    pub fn rect(&mut self, min: DVec2, max: DVec2, c: [f32; 3]) {
        for y in min.y as i64..max.y as i64 {
            for x in min.x as i64..max.x as i64 {
                self.put(x, y, c);
            }
        }
    }

    /// Text in the 3×5 font, `scale` pixels per font pixel, centred on `at` when `centred`.
    /// A one-pixel halo in `halo` keeps labels readable on any colour.
    pub fn text(
        &mut self,
        at: DVec2,
        s: &str,
        scale: u32,
        centred: bool,
        c: [f32; 3],
        halo: Option<[f32; 3]>,
    ) {
        let scale = scale.max(1) as i64;
        let advance = 4 * scale;
        let width = s.chars().count() as i64 * advance - scale;
        let (x0, y0) = if centred {
            (at.x as i64 - width / 2, at.y as i64 - 5 * scale / 2)
        } else {
            (at.x as i64, at.y as i64)
        };
        let mut draw = |colour: [f32; 3], offset: (i64, i64)| {
            for (i, ch) in s.chars().enumerate() {
                let bits = glyph(ch);
                for (row, bits) in bits.iter().enumerate() {
                    for col in 0..3 {
                        if bits >> (2 - col) & 1 == 1 {
                            for dy in 0..scale {
                                for dx in 0..scale {
                                    self.put(
                                        x0 + i as i64 * advance
                                            + col as i64 * scale
                                            + dx
                                            + offset.0,
                                        y0 + row as i64 * scale + dy + offset.1,
                                        colour,
                                    );
                                }
                            }
                        }
                    }
                }
            }
        };
        if let Some(h) = halo {
            for o in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, 1),
                (-1, 1),
                (1, -1),
            ] {
                draw(h, (o.0 * scale.min(2), o.1 * scale.min(2)));
            }
        }
        draw(c, (0, 0));
    }

    /// A horizontal legend for `scale` at `origin` (top left), `size` pixels, with the
    /// range's ends, the developable band and `title` written under it.
    pub fn legend(&mut self, origin: DVec2, size: DVec2, scale: &ColourScale, title: &str) {
        let w = size.x.max(2.0);
        for i in 0..w as i64 {
            let v = scale.max * (2.0 * i as f64 / (w - 1.0) - 1.0);
            let c = scale.colour(v);
            self.rect(
                DVec2::new(origin.x + i as f64, origin.y),
                DVec2::new(origin.x + i as f64 + 1.0, origin.y + size.y),
                c,
            );
        }
        let black = [0.0, 0.0, 0.0];
        let ticks = [
            (-scale.max, 0.0),
            (-scale.developable, 0.5 - 0.5 * DEVELOPABLE_SHARE),
            (scale.developable, 0.5 + 0.5 * DEVELOPABLE_SHARE),
            (scale.max, 1.0),
        ];
        for (i, (v, f)) in ticks.iter().enumerate() {
            let x = origin.x + f * (w - 1.0);
            self.line(
                DVec2::new(x, origin.y + size.y),
                DVec2::new(x, origin.y + size.y + 6.0),
                1,
                0,
                black,
            );
            // The band's two ticks sit close: write them above and below.
            let y = if i == 1 || i == 2 {
                origin.y - 14.0
            } else {
                origin.y + size.y + 14.0
            };
            let label = format_value(*v);
            let at = if i == 1 {
                DVec2::new(x - 4.0 * 2.0 * label.len() as f64 / 2.0 - 4.0, y)
            } else if i == 2 {
                DVec2::new(x + 4.0 * 2.0 * label.len() as f64 / 2.0 + 4.0, y)
            } else {
                DVec2::new(x, y)
            };
            self.text(at, &label, 2, true, black, None);
        }
        self.text(
            DVec2::new(origin.x + w / 2.0, origin.y + size.y + 32.0),
            title,
            2,
            true,
            black,
            None,
        );
    }

    /// 8-bit sRGB PNG bytes.
    pub fn png(&self) -> Vec<u8> {
        let mut rgb = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for c in p {
                rgb.push((crate::mips::linear_to_srgb(c.clamp(0.0, 1.0)) * 255.0).round() as u8);
            }
        }
        let mut out = Vec::new();
        let encoder = image::codecs::png::PngEncoder::new(&mut out);
        image::ImageEncoder::write_image(
            encoder,
            &rgb,
            self.width,
            self.height,
            image::ExtendedColorType::Rgb8,
        )
        .expect("encoding an in-memory RGB image cannot fail");
        out
    }

    /// The colour at a pixel (for tests).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }
}

/// A value in 4 significant digits, upper case (the font has no lower case).
pub fn format_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (0.001..1000.0).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3E}")
    }
}

/// Rows of a 3×5 glyph, high bit on the left. Unknown characters draw as blanks.
fn glyph(c: char) -> [u8; 5] {
    let rows: &str = match c.to_ascii_uppercase() {
        '0' => "111101101101111",
        '1' => "010110010010111",
        '2' => "111001111100111",
        '3' => "111001111001111",
        '4' => "101101111001001",
        '5' => "111100111001111",
        '6' => "111100111101111",
        '7' => "111001001010010",
        '8' => "111101111101111",
        '9' => "111101111001111",
        'A' => "010101111101101",
        'B' => "110101110101110",
        'C' => "011100100100011",
        'D' => "110101101101110",
        'E' => "111100110100111",
        'F' => "111100110100100",
        'G' => "011100101101011",
        'H' => "101101111101101",
        'I' => "111010010010111",
        'J' => "001001001101010",
        'K' => "101101110101101",
        'L' => "100100100100111",
        'M' => "101111111101101",
        'N' => "110101101101101",
        'O' => "010101101101010",
        'P' => "110101110100100",
        'Q' => "010101101110011",
        'R' => "110101110101101",
        'S' => "011100010001110",
        'T' => "111010010010010",
        'U' => "101101101101111",
        'V' => "101101101101010",
        'W' => "101101111111101",
        'X' => "101101010101101",
        'Y' => "101101010010010",
        'Z' => "111001010100111",
        '-' => "000000111000000",
        '+' => "000010111010000",
        '.' => "000000000000010",
        '/' => "001001010100100",
        ':' => "000010000010000",
        '(' => "010100100100010",
        ')' => "010001001001010",
        '²' => "110010100110000",
        '|' => "010010010010010",
        _ => "000000000000000",
    };
    let b = rows.as_bytes();
    [0, 1, 2, 3, 4].map(|r| (0..3).fold(0u8, |acc, c| acc << 1 | (b[r * 3 + c] - b'0')))
}

/// Turns a linear colour into the `[f32; 4]` vertex colour the app uploads.
pub fn rgba(c: [f32; 3]) -> [f32; 4] {
    [c[0], c[1], c[2], 1.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_diverging_map_is_green_at_zero_red_above_blue_below() {
        let s = ColourScale {
            max: 1.0,
            developable: 0.04,
        };
        let [r, g, b] = s.colour(0.0);
        assert!(g > r && g > b);
        let [r, g, b] = s.colour(1.0);
        assert!(r > 0.5 && g < 0.1 && b < 0.1);
        let [r, g, b] = s.colour(-1.0);
        assert!(b > 0.5 && r < 0.1 && g < 0.2);
        // Saturates beyond the range, is grey for NaN.
        assert_eq!(s.colour(5.0), s.colour(1.0));
        assert_eq!(s.colour(f64::NAN), [0.5, 0.5, 0.5]);
    }

    #[test]
    fn the_scale_is_the_95th_percentile_by_area() {
        let values: Vec<f64> = (0..100).map(|i| i as f64).collect();
        let weights = vec![1.0; 100];
        let s = ColourScale::for_values(&values, &weights);
        assert_eq!(s.max, 94.0);
        assert!((s.developable - 94.0 * DEVELOPABLE_SHARE).abs() < 1e-12);
    }

    #[test]
    fn triangles_fill_with_depth_and_text_draws() {
        let mut c = Canvas::new(40, 40, [1.0; 3]);
        let p = [
            DVec2::new(0.0, 0.0),
            DVec2::new(40.0, 0.0),
            DVec2::new(0.0, 40.0),
        ];
        c.triangle(p, [0.0; 3], [[1.0, 0.0, 0.0]; 3]);
        c.triangle(p, [-1.0; 3], [[0.0, 0.0, 1.0]; 3]);
        assert_eq!(
            c.pixel(5, 5),
            [1.0, 0.0, 0.0],
            "the nearer (higher) one stays"
        );
        assert_eq!(c.pixel(35, 35), [1.0; 3]);
        c.text(DVec2::new(30.0, 30.0), "8", 1, false, [0.0; 3], None);
        assert_eq!(c.pixel(30, 30), [0.0; 3]);
        assert_eq!(format_value(0.012345), "0.01235");
        assert_eq!(format_value(-12.5), "-12.50");
    }
}
