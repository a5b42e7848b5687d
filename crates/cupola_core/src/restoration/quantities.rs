//! How much of a proposal is new work, and how much fabric it adds and takes away: the
//! quantities an authority reads on a hotspot's card, in `cupola hotspots` and in the report,
//! where a distance to the nearest old fabric would mislead (a crown rebuilt over a gap is
//! metres from the nearest standing masonry, yet what matters is how much masonry it is).
//!
//! - **Area.** The proposal's surface is sampled every few centimetres; each sample looks along
//!   its normal, both ways, for today's fabric within [`REACH_M`] that runs the same way
//!   (within [`PARALLEL_DEG`]). Found, the sample *lies over today's fabric* (a new facing, a
//!   replaced block) and departs from it by the distance found, positive in front. Not found,
//!   it *fills a gap* (a rebuilt crown, a closed breach): that is the new area.
//! - **Volume.** Fabric is what lies between a surface's front and its back (glTF's winding:
//!   counter-clockwise seen from outside). Along columns a centimetre or two apart across the
//!   footprint of the proposal and of the fabric it takes away, parallel to the main axis of
//!   their normals and through the whole scene, the fabric *before* (today's kept fabric and
//!   the hotspot's today nodes) and *after* (the kept fabric and the proposal) is counted as
//!   intervals: a back face closes the latest front face still open, so nested and
//!   overlapping solids come out whole. A face left without its pair is a single sheet (a
//!   facing, a scanned wall with no back): it stands for fabric as far as the next surface
//!   behind it, if that is within [`REACH_M`] (a facing laid on a wall joins the wall; a
//!   canopy over the ground is no solid). Added volume is fabric after and not before;
//!   removed, the reverse.
//!
//! Limits: the winding must be consistent (a double-sided model wound at random reads wrong);
//! a proposal that is one sheet in open air (a canopy) has area but no volume, and one sheet
//! more than [`REACH_M`] in front of today's has no volume between them; detail finer than
//! the column spacing (the footprint shared among [`COLUMNS`] columns) is averaged.

use crate::geometry::bvh::{Bvh, Ray};
use crate::geometry::eigen::{second_moment, symmetric_eigen};
use crate::geometry::mesh::Mesh;
use crate::progress::Progress;
use glam::Vec3;
use rayon::prelude::*;

/// How far from a proposal today's fabric is looked for: nearer, the proposal lies over it
/// (refaces or replaces it); farther or nowhere, the proposal fills a gap.
pub const REACH_M: f32 = 0.25;
/// How far from parallel today's fabric may run and still be what a proposal lies over.
pub const PARALLEL_DEG: f32 = 30.0;
/// About this many columns are laid over the footprint.
pub const COLUMNS: usize = 160_000;
/// The spacing of the area's samples, widened on very large proposals to [`MAX_SAMPLES`].
const SAMPLE_M: f64 = 0.05;
const MAX_SAMPLES: f64 = 400_000.0;
/// Surfaces closer than this along a column count as one.
const SAME_HIT_M: f32 = 1e-4;
/// A column meets at most this many surfaces of one kind (a guard, not a limit reached).
const MAX_HITS: usize = 4096;

/// A proposal's quantities: square metres, metres and cubic metres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Quantities {
    /// Surface where today has no fabric within reach: new work filling a gap.
    pub new_m2: f64,
    /// Surface lying over today's fabric (a new facing, a replaced block).
    pub over_today_m2: f64,
    /// Mean and largest |departure| from today's fabric over [`Quantities::over_today_m2`].
    pub departure_mean_m: f64,
    pub departure_max_m: f64,
    /// Fabric the proposal adds, and fabric it takes away (the hotspot's today nodes: cement,
    /// rubble, infill) or cuts back.
    pub added_m3: f64,
    pub removed_m3: f64,
}

impl Quantities {
    /// The proposal's whole surface.
    pub fn area_m2(&self) -> f64 {
        self.new_m2 + self.over_today_m2
    }

    /// The figures in words, for a card or a report: "43.2 m² of new surface where today has
    /// none; adds 21.56 m³ of fabric, takes away 3.06 m³".
    pub fn summary(&self) -> String {
        let mut parts = Vec::new();
        if self.new_m2 > 0.005 || self.over_today_m2 <= 0.005 {
            parts.push(format!(
                "{:.1} m² of new surface where today has none",
                self.new_m2
            ));
        }
        if self.over_today_m2 > 0.005 {
            parts.push(format!(
                "{:.1} m² over today's fabric, {:.1} cm from it on average (up to {:.1} cm)",
                self.over_today_m2,
                self.departure_mean_m * 100.0,
                self.departure_max_m * 100.0
            ));
        }
        format!(
            "{}; adds {} of fabric, takes away {}",
            parts.join("; "),
            volume(self.added_m3),
            volume(self.removed_m3)
        )
    }
}

/// Cubic metres to a precision that reads: 9.84 m³, 0.069 m³.
fn volume(m3: f64) -> String {
    if m3 >= 0.1 {
        format!("{m3:.2} m³")
    } else {
        format!("{m3:.3} m³")
    }
}

/// The quantities of `proposal` set among today's `kept` fabric, taking away `taken` (the
/// hotspot's today nodes); every mesh in one frame, in metres. `None` when cancelled.
pub fn quantities(
    proposal: &[&Mesh],
    kept: &[&Mesh],
    taken: &[&Mesh],
    progress: &Progress,
) -> Option<Quantities> {
    let today: Vec<&Mesh> = kept.iter().chain(taken).copied().collect();
    let today_bvh = Bvh::build(&today);
    let (new_m2, over_today_m2, departure_sum, departure_max) =
        areas(proposal, &today_bvh, &progress.child(0.0, 0.4))?;
    let (added_m3, removed_m3) = volumes(proposal, kept, taken, &progress.child(0.4, 0.6))?;
    Some(Quantities {
        new_m2,
        over_today_m2,
        departure_mean_m: if over_today_m2 > 0.0 {
            departure_sum / over_today_m2
        } else {
            0.0
        },
        departure_max_m: departure_max,
        added_m3,
        removed_m3,
    })
}

/// A triangle's corners and unit normal as wound, and its area; `None` when degenerate.
fn face(m: &Mesh, t: usize) -> Option<([Vec3; 3], Vec3, f64)> {
    let c = m.triangle(t);
    let n = (c[1] - c[0]).cross(c[2] - c[0]);
    let len = n.length();
    (len.is_finite() && len > 1e-12).then(|| (c, n / len, 0.5 * len as f64))
}

/// (new m², over today m², Σ |departure|·area, max |departure|).
fn areas(proposal: &[&Mesh], today: &Bvh, progress: &Progress) -> Option<(f64, f64, f64, f64)> {
    let faces: Vec<(usize, usize)> = proposal
        .iter()
        .enumerate()
        .flat_map(|(i, m)| (0..m.triangle_count()).map(move |t| (i, t)))
        .collect();
    let total: f64 = faces
        .iter()
        .filter_map(|&(i, t)| face(proposal[i], t).map(|f| f.2))
        .sum();
    let spacing = SAMPLE_M.max((total / MAX_SAMPLES).sqrt()) as f32;
    let cos_parallel = PARALLEL_DEG.to_radians().cos();
    let chunk = faces.len().div_ceil(64).max(1);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let parts: Vec<(f64, f64, f64, f64)> = faces
        .par_chunks(chunk)
        .map(|chunk_faces| {
            let mut acc = (0.0, 0.0, 0.0, 0.0f64);
            if progress.is_cancelled() {
                return acc;
            }
            for &(i, t) in chunk_faces {
                let Some(([a, b, c], n, area)) = face(proposal[i], t) else {
                    continue;
                };
                // By area, not by the longest edge: a long sliver gets few samples, not
                // thousands (a right isosceles triangle of leg L has √(2A) = L).
                let k = (((2.0 * area).sqrt() as f32 / spacing).ceil() as usize).clamp(1, 64);
                let w = area / (k * k) as f64;
                for (s, r) in sub_centroids(k) {
                    let p = a + (b - a) * s + (c - a) * r;
                    match departure(today, p, n, cos_parallel) {
                        Some(d) => {
                            acc.1 += w;
                            acc.2 += w * d.abs() as f64;
                            acc.3 = acc.3.max(d.abs() as f64);
                        }
                        None => acc.0 += w,
                    }
                }
            }
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress.set(n as f32 * chunk as f32 / faces.len().max(1) as f32);
            acc
        })
        .collect();
    if progress.is_cancelled() {
        return None;
    }
    // Summed in chunk order: the same figures whatever the number of threads.
    Some(parts.iter().fold((0.0, 0.0, 0.0, 0.0), |s, p| {
        (s.0 + p.0, s.1 + p.1, s.2 + p.2, s.3.max(p.3))
    }))
}

/// Barycentric weights (of the second and third corners) of the centroids of the `k²` equal
/// triangles a triangle splits into when each side is cut in `k`.
fn sub_centroids(k: usize) -> impl Iterator<Item = (f32, f32)> {
    let kf = k as f32;
    (0..k).flat_map(move |i| {
        (0..k - i).flat_map(move |j| {
            let up = ((i as f32 + 1.0 / 3.0) / kf, (j as f32 + 1.0 / 3.0) / kf);
            let down =
                (i + j + 1 < k).then(|| ((i as f32 + 2.0 / 3.0) / kf, (j as f32 + 2.0 / 3.0) / kf));
            std::iter::once(up).chain(down)
        })
    })
}

/// The signed distance along `n` from `p` to today's fabric running parallel to it within
/// [`REACH_M`] (positive when `p` stands in front of it), the nearer of the two ways.
fn departure(today: &Bvh, p: Vec3, n: Vec3, cos_parallel: f32) -> Option<f32> {
    // Started a hair behind, so fabric exactly under the proposal is found.
    const BACK: f32 = 1e-3;
    let look = |dir: Vec3| {
        let ray = Ray::new(p - dir * BACK, dir);
        let mut from = 0.0;
        while let Some(hit) = today.cast(&ray, from, REACH_M + BACK) {
            if hit.normal.dot(n).abs() >= cos_parallel {
                return Some((hit.t - BACK).max(0.0));
            }
            from = hit.t + SAME_HIT_M;
        }
        None
    };
    match (look(-n), look(n)) {
        (Some(behind), Some(ahead)) if ahead < behind => Some(-ahead),
        (Some(behind), _) => Some(behind),
        (None, Some(ahead)) => Some(-ahead),
        (None, None) => None,
    }
}

/// (added m³, removed m³), counted along columns (see the module's doc).
fn volumes(
    proposal: &[&Mesh],
    kept: &[&Mesh],
    taken: &[&Mesh],
    progress: &Progress,
) -> Option<(f64, f64)> {
    // The main axis of the changed surfaces' normals: columns cross them squarely.
    let mut normals = Vec::new();
    let mut changed_points = Vec::new();
    for mesh in proposal.iter().chain(taken) {
        for t in 0..mesh.triangle_count() {
            let Some((c, n, area)) = face(mesh, t) else {
                continue;
            };
            normals.push((n.as_dvec3(), area));
            changed_points.extend(c);
        }
    }
    if changed_points.is_empty() {
        return Some((0.0, 0.0));
    }
    let (_, axes) = symmetric_eigen(second_moment(normals));
    let u = axes[2].as_vec3().normalize();
    let e1 = u.any_orthonormal_vector();
    let e2 = u.cross(e1);
    let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
    for p in &changed_points {
        let q = Vec3::new(p.dot(e1), p.dot(e2), p.dot(u));
        lo = lo.min(q);
        hi = hi.max(q);
    }
    // Along u the columns run through the whole scene, so their ends are outside all fabric.
    let (mut z0, mut z1) = (lo.z, hi.z);
    for mesh in kept.iter().chain(taken).chain(proposal) {
        for p in &mesh.positions {
            if p.is_finite() {
                z0 = z0.min(p.dot(u));
                z1 = z1.max(p.dot(u));
            }
        }
    }
    let (z0, length) = (z0 - 1.0, z1 - z0 + 2.0);
    let footprint = ((hi.x - lo.x).max(1e-3) * (hi.y - lo.y).max(1e-3)) as f64;
    let cell = ((footprint / COLUMNS as f64).sqrt() as f32).max(1e-3);
    // A cell's margin each side; samples off the cells' centres, where a test's grid of
    // triangles would put them on an edge.
    let nx = ((hi.x - lo.x) / cell).ceil() as usize + 2;
    let ny = ((hi.y - lo.y) / cell).ceil() as usize + 2;
    let (x0, y0) = (lo.x - cell, lo.y - cell);
    let bvhs = [Bvh::build(kept), Bvh::build(taken), Bvh::build(proposal)];
    let sets = [kept, taken, proposal];
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<(f64, f64)> = (0..ny)
        .into_par_iter()
        .map(|j| {
            let mut acc = (0.0, 0.0);
            if progress.is_cancelled() {
                return acc;
            }
            for i in 0..nx {
                let x = x0 + (i as f32 + 0.618_034) * cell;
                let y = y0 + (j as f32 + 0.414_214) * cell;
                let ray = Ray::new(e1 * x + e2 * y + u * z0, u);
                let [kept_hits, taken_hits, new_hits] =
                    [0, 1, 2].map(|k| crossings(&bvhs[k], sets[k], &ray, length));
                if taken_hits.is_empty() && new_hits.is_empty() {
                    continue;
                }
                let before = fabric(&merged(&kept_hits, &taken_hits));
                let after = fabric(&merged(&kept_hits, &new_hits));
                let common = overlap(&before, &after);
                acc.0 += (total(&after) - common) as f64;
                acc.1 += (total(&before) - common) as f64;
            }
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress.set(n as f32 / ny as f32);
            acc
        })
        .collect();
    if progress.is_cancelled() {
        return None;
    }
    let area = (cell as f64).powi(2);
    let (added, removed) = rows.iter().fold((0.0, 0.0), |s, r| (s.0 + r.0, s.1 + r.1));
    Some((added * area, removed * area))
}

/// Where a column crosses the surfaces of one kind, in order: (distance along it, whether the
/// surface's front faces the column's start, so the column enters fabric there).
fn crossings(bvh: &Bvh, meshes: &[&Mesh], ray: &Ray, length: f32) -> Vec<(f32, bool)> {
    let mut out = Vec::new();
    let mut from = 0.0;
    while out.len() < MAX_HITS
        && let Some(hit) = bvh.cast(ray, from, length)
    {
        let mesh = meshes[hit.mesh as usize];
        if let Some((_, n, _)) = face(mesh, hit.triangle as usize) {
            out.push((hit.t, n.dot(ray.dir) < 0.0));
        }
        from = hit.t + SAME_HIT_M;
    }
    out
}

/// Two lists of crossings as one, in order along the column.
fn merged(a: &[(f32, bool)], b: &[(f32, bool)]) -> Vec<(f32, bool)> {
    let mut all: Vec<(f32, bool)> = a.iter().chain(b).copied().collect();
    all.sort_by(|x, y| x.0.total_cmp(&y.0));
    all
}

/// The stretches of a column inside fabric, in order and disjoint (see the module's doc).
///
/// Each back face closes the latest front still open, so nested and overlapping solids come
/// out whole. A face left without its pair is a single sheet (a facing, a scanned wall): it
/// stands for fabric only as far as the next surface behind it (before it, for a back), and
/// only if that is within [`REACH_M`] — a facing laid on a wall joins the wall; a canopy over
/// the ground is no solid.
fn fabric(hits: &[(f32, bool)]) -> Vec<(f32, f32)> {
    let mut spans = Vec::new();
    let mut open: Vec<usize> = Vec::new();
    let mut lone = Vec::new();
    for (i, &(t, enters)) in hits.iter().enumerate() {
        if enters {
            open.push(i);
        } else if let Some(front) = open.pop() {
            spans.push((hits[front].0, t));
        } else {
            lone.push(i);
        }
    }
    lone.extend(open);
    for i in lone {
        let (t, enters) = hits[i];
        let neighbour = if enters {
            hits.get(i + 1)
        } else {
            i.checked_sub(1).map(|k| &hits[k])
        };
        if let Some(&(u, _)) = neighbour
            && (u - t).abs() <= REACH_M
        {
            spans.push((t.min(u), t.max(u)));
        }
    }
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut joined: Vec<(f32, f32)> = Vec::new();
    for s in spans {
        match joined.last_mut() {
            Some(last) if s.0 <= last.1 => last.1 = last.1.max(s.1),
            _ => joined.push(s),
        }
    }
    joined
}

fn total(spans: &[(f32, f32)]) -> f32 {
    spans.iter().map(|s| s.1 - s.0).sum()
}

/// The length two sets of ordered, disjoint stretches share.
fn overlap(a: &[(f32, f32)], b: &[(f32, f32)]) -> f32 {
    let (mut i, mut j, mut sum) = (0, 0, 0.0);
    while i < a.len() && j < b.len() {
        let lo = a[i].0.max(b[j].0);
        let hi = a[i].1.min(b[j].1);
        if hi > lo {
            sum += hi - lo;
        }
        if a[i].1 < b[j].1 {
            i += 1;
        } else {
            j += 1;
        }
    }
    sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sub_centroids_tile_the_triangle_evenly() {
        for k in [1, 2, 5] {
            let c: Vec<_> = sub_centroids(k).collect();
            assert_eq!(c.len(), k * k);
            // Their mean is the triangle's centroid.
            let (s, r) = c.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
            let n = c.len() as f32;
            assert!((s / n - 1.0 / 3.0).abs() < 1e-5 && (r / n - 1.0 / 3.0).abs() < 1e-5);
            assert!(c.iter().all(|&(s, r)| s > 0.0 && r > 0.0 && s + r < 1.0));
        }
    }

    #[test]
    fn a_column_reads_fabric_between_front_and_back() {
        // A closed slab from 2 to 3; two overlapping ones, and one inside another, whole.
        assert_eq!(fabric(&[(2.0, true), (3.0, false)]), [(2.0, 3.0)]);
        let overlapping = [(1.0, true), (2.0, true), (3.0, false), (4.0, false)];
        assert_eq!(fabric(&overlapping), [(1.0, 4.0)]);
        // A lone sheet is fabric only up to a surface within reach behind it.
        assert_eq!(fabric(&[(4.0, true)]), []);
        assert_eq!(fabric(&[(1.9, true), (2.0, true)]), [(1.9, 2.0)]);
        assert_eq!(
            fabric(&[(1.0, true), (5.0, false), (5.1, false)]),
            [(1.0, 5.1)]
        );
        assert_eq!(overlap(&[(0.0, 4.0), (6.0, 8.0)], &[(3.0, 7.0)]), 2.0);
    }

    #[test]
    fn a_facing_adds_the_layer_before_a_wall_with_or_without_a_back_and_a_canopy_nothing() {
        let closed_wall = [(2.0, true), (3.0, false)];
        let sheet_wall = [(2.0, true)];
        for wall in [&closed_wall[..], &sheet_wall[..]] {
            let b = fabric(wall);
            let a = fabric(&merged(wall, &[(1.97, true)]));
            let added = total(&a) - overlap(&a, &b);
            assert!((added - 0.03).abs() < 1e-5, "{wall:?}: {a:?} after {b:?}");
        }
        // A sheet 3 m over closed ground, facing up: a back seen from below, nothing within
        // reach before it.
        let ground = [(-1.0, true), (0.0, false)];
        let b = fabric(&ground);
        let a = fabric(&merged(&ground, &[(3.0, false)]));
        assert_eq!(a, b);
    }
}
