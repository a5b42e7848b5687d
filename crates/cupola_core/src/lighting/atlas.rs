//! Lightmap atlas layout (the `TEXCOORD_1` set): every chart of a model gets its own
//! rectangle in one square atlas, so baked light never bleeds between surfaces.
//!
//! Charts are rectangles in metres (scaled by a per-chart texel density) packed with a shelf
//! packer: tallest first, left to right, a new shelf when a row is full. The atlas side is
//! grown until everything fits; a gutter of [`GUTTER_TEXELS`] texels separates charts at the
//! intended resolution so bilinear filtering stays inside each chart.

/// Texels of empty space around each chart at [`ATLAS_TEXELS`]: dilation fills half of it
/// from either side, and Bevy's bicubic lightmap filter reads two texels past a chart's edge.
pub const GUTTER_TEXELS: f32 = 4.0;
/// The atlas resolution the gutters are sized for (the bundled hall bakes at 476 texels).
pub const ATLAS_TEXELS: f32 = 512.0;

/// A chart's placement: UV1 = (offset + local metres × density) / side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub x: f32,
    pub y: f32,
    pub scale: f32,
}

/// Packs charts of the given sizes (metres × density) and returns, for each, the transform
/// from chart-local coordinates to atlas UV.
pub fn pack(sizes: &[(f32, f32)]) -> Vec<Placement> {
    if sizes.is_empty() {
        return Vec::new();
    }
    let area: f32 = sizes.iter().map(|(w, h)| w * h).sum();
    let mut side = area
        .sqrt()
        .max(sizes.iter().map(|s| s.0.max(s.1)).fold(0.0, f32::max));
    let mut order: Vec<usize> = (0..sizes.len()).collect();
    order.sort_by(|&a, &b| sizes[b].1.total_cmp(&sizes[a].1).then(a.cmp(&b)));
    loop {
        let gutter = GUTTER_TEXELS * side / ATLAS_TEXELS;
        if let Some(offsets) = try_pack(sizes, &order, side, gutter) {
            return offsets
                .into_iter()
                .map(|(x, y)| Placement {
                    x: x / side,
                    y: y / side,
                    scale: 1.0 / side,
                })
                .collect();
        }
        side *= 1.05;
    }
}

/// One model's charts: a mesh's `uv1` in chart-local metres, the vertex range of each chart
/// (disjoint), and the texel density relative to the model's walls.
pub struct Charts<'a> {
    pub uv1: &'a mut [glam::Vec2],
    pub ranges: &'a [std::ops::Range<u32>],
    pub density: f32,
}

/// Packs every chart of every mesh into one atlas and rewrites their `uv1` from chart-local
/// metres to atlas coordinates.
pub fn layout(meshes: &mut [Charts<'_>]) {
    use glam::Vec2;
    let mut sizes = Vec::new();
    let mut origins = Vec::new();
    for m in meshes.iter() {
        for c in m.ranges {
            let uv = &m.uv1[c.start as usize..c.end as usize];
            let lo = uv.iter().fold(Vec2::splat(f32::INFINITY), |a, p| a.min(*p));
            let hi = uv
                .iter()
                .fold(Vec2::splat(f32::NEG_INFINITY), |a, p| a.max(*p));
            let size = if c.is_empty() {
                Vec2::ZERO
            } else {
                (hi - lo) * m.density
            };
            sizes.push((size.x, size.y));
            origins.push(if c.is_empty() { Vec2::ZERO } else { lo });
        }
    }
    let placements = pack(&sizes);
    let mut k = 0;
    for m in meshes.iter_mut() {
        for c in m.ranges {
            let (p, lo) = (placements[k], origins[k]);
            for uv in &mut m.uv1[c.start as usize..c.end as usize] {
                *uv = (Vec2::new(p.x, p.y) / p.scale + (*uv - lo) * m.density) * p.scale;
            }
            k += 1;
        }
    }
}

fn try_pack(
    sizes: &[(f32, f32)],
    order: &[usize],
    side: f32,
    gutter: f32,
) -> Option<Vec<(f32, f32)>> {
    let mut out = vec![(0.0, 0.0); sizes.len()];
    let (mut x, mut y, mut shelf) = (gutter, gutter, 0.0f32);
    for &i in order {
        let (w, h) = sizes[i];
        if x + w + gutter > side {
            x = gutter;
            y += shelf + gutter;
            shelf = 0.0;
        }
        if x + w + gutter > side || y + h + gutter > side {
            return None;
        }
        out[i] = (x, y);
        x += w + gutter;
        shelf = shelf.max(h);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_do_not_overlap_and_stay_inside() {
        let sizes: Vec<(f32, f32)> = (0..200)
            .map(|i| (1.0 + (i % 7) as f32, 0.5 + (i % 5) as f32))
            .collect();
        let p = pack(&sizes);
        let rects: Vec<[f32; 4]> = p
            .iter()
            .zip(&sizes)
            .map(|(p, (w, h))| [p.x, p.y, p.x + w * p.scale, p.y + h * p.scale])
            .collect();
        for (i, a) in rects.iter().enumerate() {
            assert!(
                a[0] >= 0.0 && a[1] >= 0.0 && a[2] <= 1.0 && a[3] <= 1.0,
                "{a:?}"
            );
            for b in &rects[i + 1..] {
                let apart = a[2] <= b[0] || b[2] <= a[0] || a[3] <= b[1] || b[3] <= a[1];
                assert!(apart, "{a:?} overlaps {b:?}");
            }
        }
    }
}
