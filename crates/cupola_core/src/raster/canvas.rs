//! [`Canvas`]: a small software rasteriser for the images Cupola prints (zone reports,
//! legends): triangles with per-vertex colours and a depth test, lines, rectangles, text in
//! the bundled font ([`crate::raster::font`]) and legends of a [`ColourScale`]; encoded as an
//! 8-bit sRGB PNG. Colours are linear RGB in [0, 1] while drawing.
//!
//! Pure Rust over plain data; the app colours meshes with the same scales on the GPU.

use crate::raster::colour::{ColourScale, DEVELOPABLE_SHARE};
use crate::raster::font;
use crate::raster::srgb::linear_to_srgb8;
use glam::DVec2;
use image::RgbImage;

/// Em size of legend labels and titles, pixels.
pub const LABEL_SIZE: f32 = 18.0;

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

    /// One line of text in the bundled font ([`crate::raster::font`]), `size` pixels to the
    /// em, blended by coverage; `at` is its top left, or its centre when `centred`. A halo in
    /// `halo` (about a tenth of the size wide) keeps labels readable on any colour.
    pub fn text(
        &mut self,
        at: DVec2,
        s: &str,
        size: f32,
        centred: bool,
        c: [f32; 3],
        halo: Option<[f32; 3]>,
    ) {
        let line = font::layout(s, size);
        let (x0, baseline) = line.placed((at.x as f32, at.y as f32), centred);
        if let Some(h) = halo {
            let r = (size / 10.0).round().max(1.0) as i64;
            line.draw_halo(x0, baseline, r, |x, y, a| self.blend(x, y, h, a));
        }
        line.draw(x0, baseline, |x, y, a| self.blend(x, y, c, a));
    }

    /// Width in pixels of `s` as [`Canvas::text`] writes it at `size`.
    pub fn text_width(s: &str, size: f32) -> f64 {
        font::layout(s, size).width as f64
    }

    fn blend(&mut self, x: i64, y: i64, c: [f32; 3], a: f32) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            let p = &mut self.pixels[(y as u32 * self.width + x as u32) as usize];
            let a = a.clamp(0.0, 1.0);
            *p = [0, 1, 2].map(|k| p[k] + (c[k] - p[k]) * a);
        }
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
            let half = Canvas::text_width(&label, LABEL_SIZE) / 2.0;
            let at = if i == 1 {
                DVec2::new(x - half - 4.0, y)
            } else if i == 2 {
                DVec2::new(x + half + 4.0, y)
            } else {
                DVec2::new(x, y)
            };
            self.text(at, &label, LABEL_SIZE, true, black, None);
        }
        self.text(
            DVec2::new(origin.x + w / 2.0, origin.y + size.y + 32.0),
            title,
            LABEL_SIZE,
            true,
            black,
            None,
        );
    }

    /// The canvas as an 8-bit sRGB image.
    pub fn image(&self) -> RgbImage {
        let mut rgb = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for &c in p {
                rgb.push(linear_to_srgb8(c));
            }
        }
        RgbImage::from_raw(self.width, self.height, rgb).expect("three bytes a pixel")
    }

    /// 8-bit sRGB PNG bytes.
    pub fn png(&self) -> Vec<u8> {
        crate::raster::png::encode_rgb(&self.image())
    }

    /// The colour at a pixel (for tests).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }
}

/// A value in 4 significant digits (`0.01235`, `-12.50`, `1.235e-5`).
pub fn format_value(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (0.001..1000.0).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::colour::*;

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
        let mut t = Canvas::new(60, 30, [1.0; 3]);
        t.text(DVec2::new(2.0, 2.0), "8 mm", 20.0, false, [0.0; 3], None);
        let dark = (0..60)
            .flat_map(|x| (0..30).map(move |y| (x, y)))
            .filter(|&(x, y)| t.pixel(x, y)[0] < 0.2)
            .count();
        assert!(dark > 40, "{dark} dark pixels");
        assert!(
            t.pixel(59, 29) == [1.0; 3],
            "nothing drawn far from the text"
        );
        assert_eq!(format_value(0.012345), "0.01235");
        assert_eq!(format_value(-12.5), "-12.50");
    }
}
