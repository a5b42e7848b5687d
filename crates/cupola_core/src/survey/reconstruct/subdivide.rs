//! Midpoint subdivision: every triangle into four, the new vertices at its edges' midpoints,
//! `n` times over.
//!
//! Measured points are never moved: a vertex, once made, keeps its position bit for bit, so
//! the model still passes through every point the surveyor shot. What a midpoint is depends on
//! the surface ([`Midpoint`]): on a plane it is the straight midpoint, so the surface does not
//! change at all and only gains vertices (for lightmaps and deformation); on a vault it is the
//! midpoint in the fitted cylinder's own coordinates (angle, length, distance from the axis),
//! or a swept vault's or dome's (arc length, along, offset), so the facets of a sparse TIN
//! round out towards the vault they sample; on a free-form surface it is on the spline of the
//! points' offsets.
//!
//! Patches share vertices. An edge two patches share (the springing of a vault on its wall,
//! a window's outline on its reveal) gets one midpoint, made by the first patch in the list
//! that has it: callers put curved surfaces first, so a wall meeting a vault follows the
//! vault's curve and neither opens a crack. Where two curved surfaces share an edge (the
//! groin between two webs of a cross vault) the midpoint is put on both, where they meet, by
//! projecting it onto each in turn; on one of them only, it would stray from the groin by
//! the groin's own curvature.

use super::fit::Cylinder;
use super::free_form::FreeForm;
use super::swept::Swept;
use glam::{DVec2, DVec3};
use std::collections::HashMap;
use std::sync::Arc;

/// How a patch places the midpoint of one of its edges.
#[derive(Clone, Debug, PartialEq)]
pub enum Midpoint {
    /// The straight midpoint: the piecewise-planar surface is unchanged.
    Linear,
    /// The midpoint in the cylinder's coordinates.
    Cylinder(Cylinder),
    /// The midpoint in the swept surface's coordinates.
    Swept(Arc<Swept>),
    /// Halfway in the chart, on the spline of offsets.
    Free(Arc<FreeForm>),
}

impl Midpoint {
    /// `p` moved onto this surface as the edge `a`–`b` sees it (its offset from the fitted
    /// surface the mean of theirs); `None` on a plane, which has no surface of its own here.
    fn project(&self, p: DVec3, a: DVec3, b: DVec3) -> Option<DVec3> {
        match self {
            Midpoint::Linear => None,
            Midpoint::Cylinder(c) => {
                let r = 0.5 * (c.cylinder_coordinates(a).z + c.cylinder_coordinates(b).z);
                let q = c.cylinder_coordinates(p);
                Some(c.point_at(DVec3::new(q.x, q.y, r)))
            }
            Midpoint::Swept(s) => {
                let w = 0.5 * (s.coordinates(a).z + s.coordinates(b).z);
                Some(s.point_at(s.coordinates(p).truncate().extend(w)))
            }
            Midpoint::Free(f) => Some(f.project(p, a, b)),
        }
    }

    /// The midpoint of `a`–`b` on this surface and, where `other` is a curved surface too, on
    /// both: alternately projected onto each, which settles where they meet.
    fn between_both(&self, other: Option<&Midpoint>, a: DVec3, b: DVec3) -> DVec3 {
        let mut m = self.between(a, b);
        let Some(other) = other.filter(|o| **o != Midpoint::Linear && *o != self) else {
            return m;
        };
        if *self == Midpoint::Linear {
            return m;
        }
        for _ in 0..12 {
            let (Some(on_other), true) = (other.project(m, a, b), m.is_finite()) else {
                break;
            };
            match self.project(on_other, a, b) {
                Some(q) if q.is_finite() => m = q,
                _ => break,
            }
        }
        m
    }

    pub fn between(&self, a: DVec3, b: DVec3) -> DVec3 {
        match self {
            Midpoint::Linear => (a + b) * 0.5,
            Midpoint::Cylinder(c) => {
                let (ca, mut cb) = (c.cylinder_coordinates(a), c.cylinder_coordinates(b));
                // Across the seam of a drum: the short way round.
                cb.x += ((ca.x - cb.x) / std::f64::consts::TAU).round() * std::f64::consts::TAU;
                c.point_at((ca + cb) * 0.5)
            }
            Midpoint::Swept(s) => s.between(a, b),
            Midpoint::Free(f) => f.between(a, b),
        }
    }
}

/// Triangles over shared vertices, with each vertex's chart coordinates in this patch
/// (metres: texture and lightmap coordinates are made from them).
#[derive(Clone, Debug, PartialEq)]
pub struct Patch {
    pub triangles: Vec<[u32; 3]>,
    pub rule: Midpoint,
    pub chart: HashMap<u32, DVec2>,
    /// The chart's `x` wraps round with this period (a reveal unrolled round its opening):
    /// a midpoint across the seam is placed by the shorter way, in `[0, period)`.
    pub period: Option<f64>,
}

/// Subdivides every patch `levels` times, adding vertices to `vertices`.
pub fn subdivide(vertices: &mut Vec<DVec3>, patches: &mut [Patch], levels: u32) {
    for _ in 0..levels {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        // Which patch's surface, other than the first, each edge also lies on.
        let mut second: HashMap<(u32, u32), usize> = HashMap::new();
        let mut first: HashMap<(u32, u32), usize> = HashMap::new();
        for (k, patch) in patches.iter().enumerate() {
            for t in &patch.triangles {
                for j in 0..3 {
                    let (x, y) = (t[j], t[(j + 1) % 3]);
                    let key = (x.min(y), x.max(y));
                    let owner = *first.entry(key).or_insert(k);
                    if owner != k && patch.rule != Midpoint::Linear {
                        second.entry(key).or_insert(k);
                    }
                }
            }
        }
        let rules: Vec<Midpoint> = patches.iter().map(|p| p.rule.clone()).collect();
        for patch in patches.iter_mut() {
            let mut out = Vec::with_capacity(patch.triangles.len() * 4);
            for &[a, b, c] in &patch.triangles {
                let mut mid = |x: u32, y: u32| {
                    let key = (x.min(y), x.max(y));
                    let m = *midpoints.entry(key).or_insert_with(|| {
                        let (p, q) = (vertices[key.0 as usize], vertices[key.1 as usize]);
                        let other = second.get(&key).map(|&k| &rules[k]);
                        vertices.push(patch.rule.between_both(other, p, q));
                        (vertices.len() - 1) as u32
                    });
                    if !patch.chart.contains_key(&m) {
                        let (cx, mut cy) = (patch.chart[&x], patch.chart[&y]);
                        let mut at = (cx + cy) * 0.5;
                        if let Some(t) = patch.period.filter(|t| *t > 0.0) {
                            cy.x += ((cx.x - cy.x) / t).round() * t;
                            at = (cx + cy) * 0.5;
                            at.x = at.x.rem_euclid(t);
                        }
                        patch.chart.insert(m, at);
                    }
                    m
                };
                let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
                out.extend([[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
            }
            patch.triangles = out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn measured_vertices_stay_and_shared_edges_get_one_midpoint() {
        let mut v = vec![
            DVec3::new(0.1, 0.0, 0.0),
            DVec3::new(1.0, 0.3, 0.0),
            DVec3::new(0.0, 1.0, 0.7),
            DVec3::new(1.0, 1.0, 1.0),
        ];
        let original = v.clone();
        let chart: HashMap<u32, DVec2> = (0..4).map(|i| (i, DVec2::new(i as f64, 0.0))).collect();
        let mut patches = vec![
            Patch {
                triangles: vec![[0, 1, 2]],
                rule: Midpoint::Linear,
                chart: chart.clone(),
                period: None,
            },
            Patch {
                triangles: vec![[1, 3, 2]],
                rule: Midpoint::Linear,
                chart,
                period: None,
            },
        ];
        subdivide(&mut v, &mut patches, 2);
        assert_eq!(&v[..4], &original[..]);
        assert_eq!(patches[0].triangles.len(), 16);
        // Each triangle is now a grid of 15 vertices; the shared edge's 5 exist once.
        let mut used: Vec<u32> = patches.iter().flat_map(|p| p.triangles.concat()).collect();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used.len(), v.len());
        assert_eq!(v.len(), 15 + 15 - 5);
    }
}
