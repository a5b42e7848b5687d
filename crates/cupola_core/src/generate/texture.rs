//! Procedural masonry textures: colour and tangent-space normal maps of coursed ashlar and of
//! floor paving, seamlessly tileable so one tile covers a whole wall.
//!
//! A tile is `tile_m` metres square. Courses of height `course_m` are cut into blocks of
//! random length (rescaled so each course closes exactly on the tile), staggered course by
//! course. Each block has its own tint; stone grain is tileable value noise. The height field
//! is recessed in the joints with a bevel at the arrises, and the normal map is its gradient
//! (OpenGL convention, +Y up, as glTF expects).

use super::rng::{Rng, hash01};
use image::RgbImage;

#[derive(Clone, Debug, PartialEq)]
pub struct Masonry {
    pub tile_m: f32,
    pub pixels: u32,
    pub course_m: f32,
    pub block_m: (f32, f32),
    pub joint_m: f32,
    pub bevel_m: f32,
    /// Linear-ish sRGB base colour of the stone and of the mortar, 0..1.
    pub stone: [f32; 3],
    pub mortar: [f32; 3],
    /// Relative spread of block tints.
    pub tint: f32,
    pub seed: u64,
}

/// Limestone ashlar of the hall's walls: 3 m tile, 0.375 m courses.
pub fn ashlar() -> Masonry {
    Masonry {
        tile_m: super::surface::TEXTURE_TILE_M,
        pixels: 1024,
        course_m: 0.375,
        block_m: (0.45, 0.95),
        joint_m: 0.014,
        bevel_m: 0.02,
        stone: [0.74, 0.66, 0.53],
        mortar: [0.80, 0.77, 0.70],
        tint: 0.08,
        seed: 0xA5_4A1,
    }
}

/// Square-ish stone paving of the floor and the quay.
pub fn paving() -> Masonry {
    Masonry {
        tile_m: super::surface::TEXTURE_TILE_M,
        pixels: 512,
        course_m: 0.6,
        block_m: (0.5, 0.9),
        joint_m: 0.02,
        bevel_m: 0.015,
        stone: [0.55, 0.52, 0.47],
        mortar: [0.38, 0.36, 0.33],
        tint: 0.06,
        seed: 0x9A_71,
    }
}

/// Joint lines of one course: block start positions in [0, tile), sorted, after the stagger.
fn course_joints(m: &Masonry, course: i64) -> Vec<f32> {
    let mut rng = Rng::new(m.seed ^ (course as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
    let mut lengths = Vec::new();
    let mut total = 0.0;
    while total < m.tile_m - 0.5 * m.block_m.0 {
        let l = rng.range(m.block_m.0, m.block_m.1);
        lengths.push(l);
        total += l;
    }
    let scale = m.tile_m / total;
    let shift = rng.range(0.0, m.tile_m);
    let mut x = shift;
    let mut joints: Vec<f32> = lengths
        .iter()
        .map(|l| {
            let j = x.rem_euclid(m.tile_m);
            x += l * scale;
            j
        })
        .collect();
    joints.sort_by(f32::total_cmp);
    joints
}

/// Tileable value noise with `period` lattice cells per tile, in [0, 1).
fn value_noise(u: f32, v: f32, period: i64, seed: u64) -> f32 {
    let (x, y) = (u * period as f32, v * period as f32);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
    let h = |i: i64, j: i64| hash01(i.rem_euclid(period), j.rem_euclid(period), seed);
    let (i, j) = (x0 as i64, y0 as i64);
    let top = h(i, j) + (h(i + 1, j) - h(i, j)) * sx;
    let bottom = h(i, j + 1) + (h(i + 1, j + 1) - h(i, j + 1)) * sx;
    top + (bottom - top) * sy
}

fn grain(u: f32, v: f32, seed: u64) -> f32 {
    0.5 * value_noise(u, v, 24, seed)
        + 0.3 * value_noise(u, v, 64, seed + 1)
        + 0.2 * value_noise(u, v, 160, seed + 2)
}

/// Renders the colour and normal maps of a masonry tile.
pub fn render(m: &Masonry) -> (RgbImage, RgbImage) {
    let n = m.pixels as usize;
    let courses = (m.tile_m / m.course_m).round().max(1.0) as i64;
    let course_h = m.tile_m / courses as f32;
    let joints: Vec<Vec<f32>> = (0..courses).map(|c| course_joints(m, c)).collect();
    let px = m.tile_m / n as f32;
    let mut colour = vec![0u8; n * n * 3];
    let mut height = vec![0f32; n * n];
    for y in 0..n {
        let ym = (y as f32 + 0.5) * px;
        let course = ((ym / course_h) as i64).min(courses - 1);
        let dy = (ym - course as f32 * course_h).min((course + 1) as f32 * course_h - ym);
        let js = &joints[course as usize];
        for x in 0..n {
            let xm = (x as f32 + 0.5) * px;
            // Nearest joint in the course, with wrap-around, and the block the pixel is in.
            let mut dx = f32::INFINITY;
            let mut block = js.len() - 1;
            for (k, &j) in js.iter().enumerate() {
                let d = (xm - j).abs();
                dx = dx.min(d.min(m.tile_m - d));
                if j <= xm {
                    block = k;
                }
            }
            let d = dx.min(dy);
            let (u, v) = (xm / m.tile_m, ym / m.tile_m);
            let g = grain(u, v, m.seed);
            let i = y * n + x;
            let rgb = if d < 0.5 * m.joint_m {
                height[i] = -0.4 + 0.2 * g;
                m.mortar.map(|c| c * (0.9 + 0.2 * g))
            } else {
                let t = hash01(course, block as i64, m.seed ^ 0xB10C);
                let tint = 1.0 + m.tint * (t - 0.5) * 2.0;
                let warm = 0.04 * (hash01(block as i64, course, m.seed ^ 0x3A) - 0.5);
                // Arrises are worn a little darker; the face carries the grain.
                let edge = ((d - 0.5 * m.joint_m) / m.bevel_m).clamp(0.0, 1.0);
                let shade = tint * (0.86 + 0.14 * edge) * (0.82 + 0.3 * g);
                height[i] = edge * (0.85 + 0.15 * g);
                [
                    m.stone[0] * shade * (1.0 + warm),
                    m.stone[1] * shade,
                    m.stone[2] * shade * (1.0 - warm),
                ]
            };
            for c in 0..3 {
                colour[3 * i + c] = (rgb[c].clamp(0.0, 1.0) * 255.0).round() as u8;
            }
        }
    }
    // Normals from the height gradient; strength chosen so a joint reads as a few millimetres deep.
    let strength = 0.004 / px;
    let mut normal = vec![0u8; n * n * 3];
    for y in 0..n {
        for x in 0..n {
            let at = |x: usize, y: usize| height[(y % n) * n + (x % n)];
            let dhdx = (at(x + 1, y) - at(x + n - 1, y)) * 0.5 * strength;
            let dhdy_down = (at(x, y + 1) - at(x, y + n - 1)) * 0.5 * strength;
            let nrm = glam::Vec3::new(-dhdx, dhdy_down, 1.0).normalize();
            let i = 3 * (y * n + x);
            for c in 0..3 {
                normal[i + c] = ((nrm[c] * 0.5 + 0.5) * 255.0).round() as u8;
            }
        }
    }
    let tile = |data| RgbImage::from_raw(m.pixels, m.pixels, data).expect("n × n pixels");
    (tile(colour), tile(normal))
}
