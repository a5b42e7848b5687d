//! Lightmap atlas layout (the `TEXCOORD_1` set): every chart of a model gets its own
//! rectangle in one square atlas, so baked light never bleeds between surfaces.
//!
//! Charts are rectangles in metres (scaled by a per-chart texel density) packed by MaxRects
//! with the best-short-side-fit rule (Jylänki 2010, "A Thousand Ways to Pack the Bin"):
//! largest first, each into the free rectangle it leaves least room in, turned a quarter
//! (its axes swapped) when that fits better; the free space is kept as the maximal empty
//! rectangles. The atlas side is grown half a percent at a time until everything fits (a
//! coarser step can leave the atlas a whole step larger than it needs); a gutter of
//! [`GUTTER_TEXELS`] texels separates charts at the intended resolution so filtering stays
//! inside each chart.

/// Texels of empty space around each chart at [`ATLAS_TEXELS`]: dilation fills half of it
/// from either side, and Bevy's bicubic lightmap filter reads two texels past a chart's edge.
pub const GUTTER_TEXELS: f32 = 4.0;
/// The atlas resolution the gutters are sized for.
pub const ATLAS_TEXELS: f32 = 512.0;

/// The largest lightmap side Cupola bakes.
pub const MAX_SIDE: u32 = 4096;

/// The lightmap side for an atlas `metres` across at `texels_per_metre` (a multiple of 4).
pub fn lightmap_side(metres: f32, texels_per_metre: f64) -> u32 {
    let side = (metres as f64 * texels_per_metre).ceil() as u32;
    side.clamp(16, MAX_SIDE).next_multiple_of(4)
}

/// A chart's placement: UV1 = (offset + local metres × density) / side, the local axes
/// swapped first when `swapped`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub x: f32,
    pub y: f32,
    pub scale: f32,
    pub swapped: bool,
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
    let long = |i: usize| sizes[i].0.max(sizes[i].1);
    order.sort_by(|&a, &b| long(b).total_cmp(&long(a)).then(a.cmp(&b)));
    loop {
        let gutter = GUTTER_TEXELS * side / ATLAS_TEXELS;
        if let Some(offsets) = try_pack(sizes, &order, side, gutter) {
            return offsets
                .into_iter()
                .map(|(x, y, swapped)| Placement {
                    x: x / side,
                    y: y / side,
                    scale: 1.0 / side,
                    swapped,
                })
                .collect();
        }
        side *= 1.005;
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
                let local = (*uv - lo) * m.density;
                let local = if p.swapped {
                    Vec2::new(local.y, local.x)
                } else {
                    local
                };
                *uv = (Vec2::new(p.x, p.y) / p.scale + local) * p.scale;
            }
            k += 1;
        }
    }
}

/// MaxRects, best short side fit: each chart's corner (and whether its axes are swapped) in
/// an atlas of side `side`, or `None` if they do not all fit. Each chart takes its size plus
/// a gutter, inside a border of one gutter.
fn try_pack(
    sizes: &[(f32, f32)],
    order: &[usize],
    side: f32,
    gutter: f32,
) -> Option<Vec<(f32, f32, bool)>> {
    #[derive(Clone, Copy)]
    struct R {
        x: f32,
        y: f32,
        w: f32,
        h: f32,
    }
    let inner = side - gutter;
    let mut free = vec![R {
        x: gutter,
        y: gutter,
        w: inner - gutter,
        h: inner - gutter,
    }];
    let mut out = vec![(0.0, 0.0, false); sizes.len()];
    for &i in order {
        let (cw, ch) = sizes[i];
        // (short side left, long side left, free rect, swapped)
        let mut best: Option<(f32, f32, usize, bool)> = None;
        for (k, f) in free.iter().enumerate() {
            for swapped in [false, true] {
                let (w, h) = if swapped { (ch, cw) } else { (cw, ch) };
                let (w, h) = (w + gutter, h + gutter);
                if w <= f.w && h <= f.h {
                    let (a, b) = (f.w - w, f.h - h);
                    let fit = (a.min(b), a.max(b), k, swapped);
                    if best.is_none_or(|(s, l, ..)| (fit.0, fit.1) < (s, l)) {
                        best = Some(fit);
                    }
                }
            }
        }
        let (_, _, k, swapped) = best?;
        let f = free[k];
        let (w, h) = if swapped { (ch, cw) } else { (cw, ch) };
        let used = R {
            x: f.x,
            y: f.y,
            w: w + gutter,
            h: h + gutter,
        };
        out[i] = (f.x, f.y, swapped);
        // Split every free rectangle the chart overlaps into the maximal ones round it.
        let mut next = Vec::with_capacity(free.len() + 4);
        for f in free {
            let apart = used.x >= f.x + f.w
                || used.x + used.w <= f.x
                || used.y >= f.y + f.h
                || used.y + used.h <= f.y;
            if apart {
                next.push(f);
                continue;
            }
            if used.x > f.x {
                next.push(R {
                    w: used.x - f.x,
                    ..f
                });
            }
            if used.x + used.w < f.x + f.w {
                next.push(R {
                    x: used.x + used.w,
                    w: f.x + f.w - (used.x + used.w),
                    ..f
                });
            }
            if used.y > f.y {
                next.push(R {
                    h: used.y - f.y,
                    ..f
                });
            }
            if used.y + used.h < f.y + f.h {
                next.push(R {
                    y: used.y + used.h,
                    h: f.y + f.h - (used.y + used.h),
                    ..f
                });
            }
        }
        // Drop the free rectangles another one contains.
        let contains = |a: &R, b: &R| {
            a.x <= b.x && a.y <= b.y && a.x + a.w >= b.x + b.w && a.y + a.h >= b.y + b.h
        };
        let mut kept: Vec<R> = Vec::with_capacity(next.len());
        for (k, r) in next.iter().enumerate() {
            let inside = next
                .iter()
                .enumerate()
                .any(|(j, o)| j != k && contains(o, r) && (!contains(r, o) || j < k));
            if !inside && r.w > 0.0 && r.h > 0.0 {
                kept.push(*r);
            }
        }
        free = kept;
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
        // MaxRects packs them tight: what the charts leave is mostly their gutters (4 texels
        // round charts of 10 to 50 texels here).
        let filled: f32 = sizes.iter().map(|(w, h)| w * h).sum::<f32>() * p[0].scale * p[0].scale;
        assert!(filled > 0.65, "the charts fill {filled:.2} of the atlas");
        let rects: Vec<[f32; 4]> = p
            .iter()
            .zip(&sizes)
            .map(|(p, &(w, h))| {
                let (w, h) = if p.swapped { (h, w) } else { (w, h) };
                [p.x, p.y, p.x + w * p.scale, p.y + h * p.scale]
            })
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
