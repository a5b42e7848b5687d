//! Survey density: how many surveyed points support each part of a model.
//!
//! A model reconstructed from total-station points is only as good as the points under it.
//! [`survey_density`] gives, for every vertex, the number of survey points within `radius`
//! of it divided by the disc area π·radius² (points per m²); [`colour`] maps that onto a
//! perceptually ordered ramp (dark blue: none, yellow: dense), so restorers see at a glance
//! where the model rests on few measurements. Points are bucketed in a uniform grid of cell
//! `radius`, so the cost is linear in vertices and points.

use glam::{IVec3, Vec3};
use std::collections::HashMap;

/// Survey points per m² around each vertex.
pub fn survey_density(vertices: &[Vec3], points: &[Vec3], radius: f32) -> Vec<f32> {
    let cell = |p: Vec3| (p / radius).floor().as_ivec3();
    let mut grid: HashMap<IVec3, Vec<Vec3>> = HashMap::new();
    for &p in points {
        grid.entry(cell(p)).or_default().push(p);
    }
    let area = std::f32::consts::PI * radius * radius;
    let r2 = radius * radius;
    vertices
        .iter()
        .map(|&v| {
            let c = cell(v);
            let mut n = 0usize;
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(bucket) = grid.get(&(c + IVec3::new(dx, dy, dz))) {
                            n += bucket
                                .iter()
                                .filter(|p| p.distance_squared(v) <= r2)
                                .count();
                        }
                    }
                }
            }
            n as f32 / area
        })
        .collect()
}

/// Linear RGB colour for a density, `full` points per m² and above being the top of the ramp.
pub fn density_colour(density: f32, full: f32) -> [f32; 3] {
    // A few stops of a viridis-like ramp, interpolated.
    const STOPS: [[f32; 3]; 5] = [
        [0.05, 0.03, 0.25],
        [0.15, 0.25, 0.55],
        [0.10, 0.55, 0.50],
        [0.45, 0.80, 0.25],
        [0.99, 0.90, 0.15],
    ];
    let t = (density / full.max(1e-6)).clamp(0.0, 1.0) * (STOPS.len() - 1) as f32;
    let i = (t.floor() as usize).min(STOPS.len() - 2);
    let f = t - i as f32;
    [0, 1, 2].map(|k| STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn density_counts_points_within_the_radius() {
        // A 1 m grid of points on the plane y = 0 over [0, 10]²: one point per m².
        let points: Vec<Vec3> = (0..=10)
            .flat_map(|i| (0..=10).map(move |j| Vec3::new(i as f32, 0.0, j as f32)))
            .collect();
        let vertices = [
            Vec3::new(5.0, 0.0, 5.0),
            Vec3::new(50.0, 0.0, 50.0),
            Vec3::new(5.0, 0.5, 5.0),
        ];
        let d = survey_density(&vertices, &points, 2.0);
        // 13 grid points lie within 2 m of (5, 5): the disc holds about π·4 ≈ 12.6.
        assert!(
            (d[0] - 13.0 / (std::f32::consts::PI * 4.0)).abs() < 1e-6,
            "{}",
            d[0]
        );
        assert_eq!(d[1], 0.0);
        assert!(d[2] < d[0] && d[2] > 0.0);
        assert_eq!(density_colour(0.0, 1.0), [0.05, 0.03, 0.25]);
        assert_eq!(density_colour(5.0, 1.0), [0.99, 0.90, 0.15]);
    }
}
