//! How far one surface lies from another: the reconstruction against its ground truth, a
//! proposed restoration against today's fabric.
//!
//! Every triangle of the measured surface is cut into rows parallel to its longest edge and
//! each row into cells, neither wider than the sampling step; the distance from each cell's
//! middle to the reference (its nearest point, through the reference's [`Bvh`]) is weighted by
//! the cell's area. RMS and mean are therefore area means over the surface, not means
//! over vertices, which a finely meshed corner would dominate; the maximum also looks at every
//! vertex. Distances are unsigned and one-way (from the measured surface to the reference).

use super::bvh::Bvh;
use super::mesh::Mesh;
use glam::Vec3;
use rayon::prelude::*;

/// The corners reordered so that the first two span the longest edge.
fn longest_edge_first([a, b, c]: [Vec3; 3]) -> [Vec3; 3] {
    let (ab, bc, ca) = ((b - a).length(), (c - b).length(), (a - c).length());
    if ab >= bc && ab >= ca {
        [a, b, c]
    } else if bc >= ca {
        [b, c, a]
    } else {
        [c, a, b]
    }
}

/// Area statistics of the distance from a surface to a reference surface, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deviation {
    pub rms: f64,
    pub mean: f64,
    pub max: f64,
    /// Where the maximum is, in the measured surface's frame.
    pub max_at: Vec3,
    /// Area of the measured surface, m².
    pub area: f64,
    pub samples: usize,
    /// Area farther than `max_distance` from the reference (counted at `max_distance`).
    pub area_beyond: f64,
}

/// The deviation of `meshes` from `reference`, sampled every `step` metres or finer.
/// Samples farther than `max_distance` count as that far and add to `area_beyond`.
pub fn deviation(meshes: &[&Mesh], reference: &Bvh, step: f32, max_distance: f32) -> Deviation {
    let tris: Vec<[Vec3; 3]> = meshes
        .iter()
        .flat_map(|m| (0..m.triangle_count()).map(|t| m.triangle(t)))
        .filter(|t| t.iter().all(|p| p.is_finite()))
        .collect();
    let distance = |p: Vec3| {
        reference
            .closest_point(p, max_distance)
            .map_or(max_distance, |n| n.distance)
    };
    // Per triangle: (Σ w·d², Σ w·d, Σ w, samples, max, where, area beyond); summed in index
    // order so the figures do not depend on the number of threads.
    let per: Vec<(f64, f64, f64, usize, f64, Vec3, f64)> = tris
        .par_iter()
        .map(|&[a, b, c]| {
            let area = 0.5 * (b - a).cross(c - a).length() as f64;
            let (mut s2, mut s1, mut sw, mut n, mut beyond) = (0.0, 0.0, 0.0, 0usize, 0.0);
            let (mut worst, mut at) = (0.0f64, a);
            let mut visit = |p: Vec3, weight: f64| {
                let d = distance(p) as f64;
                s2 += weight * d * d;
                s1 += weight * d;
                sw += weight;
                if d >= max_distance as f64 {
                    beyond += weight;
                }
                if d > worst {
                    (worst, at) = (d, p);
                }
            };
            // Rows parallel to the longest edge, each cut into cells about `step` long: a sliver
            // gets as many samples as its area needs, not as its length squared.
            let [p, q, r] = longest_edge_first([a, b, c]);
            let base = (q - p).length();
            let height = if base > 0.0 {
                2.0 * area as f32 / base
            } else {
                0.0
            };
            let rows = ((height / step).ceil() as usize).clamp(1, 4096);
            for i in 0..rows {
                let (v0, v1) = (i as f32 / rows as f32, (i + 1) as f32 / rows as f32);
                let v = 0.5 * (v0 + v1);
                let row_area = area * ((1.0 - v0).powi(2) - (1.0 - v1).powi(2)) as f64;
                let cells = ((base * (1.0 - v) / step).ceil() as usize).clamp(1, 4096);
                for j in 0..cells {
                    let u = (j as f32 + 0.5) / cells as f32;
                    visit(
                        p + (r - p) * v + (q - p) * (u * (1.0 - v)),
                        row_area / cells as f64,
                    );
                    n += 1;
                }
            }
            for p in [a, b, c] {
                visit(p, 0.0);
            }
            (s2, s1, sw, n, worst, at, beyond)
        })
        .collect();
    let mut out = Deviation {
        rms: 0.0,
        mean: 0.0,
        max: 0.0,
        max_at: Vec3::ZERO,
        area: 0.0,
        samples: 0,
        area_beyond: 0.0,
    };
    let (mut s2, mut s1) = (0.0, 0.0);
    for (a2, a1, w, n, worst, at, beyond) in per {
        s2 += a2;
        s1 += a1;
        out.area += w;
        out.samples += n;
        out.area_beyond += beyond;
        if worst > out.max {
            (out.max, out.max_at) = (worst, at);
        }
    }
    if out.area > 0.0 {
        out.rms = (s2 / out.area).sqrt();
        out.mean = s1 / out.area;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(z: f32) -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, z),
                Vec3::new(2.0, 0.0, z),
                Vec3::new(2.0, 2.0, z),
                Vec3::new(0.0, 2.0, z),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        }
    }

    #[test]
    fn a_parallel_plane_is_its_offset_away_everywhere() {
        let reference = square(0.0);
        let bvh = Bvh::build(&[&reference]);
        let d = deviation(&[&square(0.01)], &bvh, 0.1, 1.0);
        assert!(
            (d.rms - 0.01).abs() < 1e-6 && (d.max - 0.01).abs() < 1e-6,
            "{d:?}"
        );
        assert!((d.area - 4.0).abs() < 1e-5 && d.samples >= 400, "{d:?}");
        // A tilted copy: one edge on the reference, the other 2 cm off; the area RMS of a
        // linear ramp from 0 to h is h/√3.
        let mut tilted = square(0.0);
        tilted.positions[1].z = 0.02;
        tilted.positions[2].z = 0.02;
        let d = deviation(&[&tilted], &bvh, 0.02, 1.0);
        assert!((d.rms - 0.02 / 3f64.sqrt()).abs() < 2e-4, "{d:?}");
        assert!((d.max - 0.02).abs() < 1e-5, "{d:?}");
        // Beyond the search radius counts at the radius.
        let far = deviation(&[&square(5.0)], &bvh, 0.5, 1.0);
        assert!((far.rms - 1.0).abs() < 1e-9 && (far.area_beyond - 4.0).abs() < 1e-5);
    }
}
