//! Smoothing of per-vertex fields: repeated area-weighted one-ring averaging ([`Averaging`]),
//! as many rounds as a smoothing radius needs ([`smoothing_iterations`]).
//!
//! Used for [`CurvatureOptions::smoothing_m`](super::CurvatureOptions::smoothing_m): the
//! Gaussian and mean curvatures are averaged as they are, the directions as tensors (see
//! `directions.rs`). Diffusion, not a fixed-radius kernel: the neighbourhood is about that
//! radius on a mesh of even edges, and the rounds are capped, so a very large radius on a
//! fine mesh smooths less than asked.

use crate::geometry::incidence::Incidence;
use crate::geometry::mesh::Mesh;
use rayon::prelude::*;

/// Vertices per task of the pass that lists the neighbours, run by run.
const RUN: usize = 1 << 16;
/// Fewest vertices per task of the cheap per-vertex passes (a smoothing round's averages).
const MIN_TASK: usize = 4096;

/// One-ring averaging passes for a smoothing radius: diffusion spreads about one mean edge
/// length times √(passes).
pub(super) fn smoothing_iterations(mesh: &Mesh, radius: f64) -> usize {
    let edge = mesh.mean_edge_length().max(1e-9);
    ((radius / edge).powi(2).ceil() as usize).clamp(1, 400)
}

/// Area-weighted one-ring averaging, the smoothing step: a vertex's new value is
/// `Σ m·A·value / Σ m·A` over itself and its neighbours, A their mixed areas and m how many of
/// the vertex's triangles a neighbour shares (two across an interior edge, one at a boundary;
/// one for the vertex itself).
///
/// The neighbours are found once, so that each of the many rounds is one pass over a compact
/// list (five bytes a neighbour) rather than over the incidence and the triangles again.
pub(super) struct Averaging<'a> {
    area: &'a [f64],
    /// Where each vertex's neighbours start (n + 1 entries).
    start: Vec<usize>,
    neighbour: Vec<u32>,
    /// m of each neighbour (at most 255: more triangles at one edge count as 255).
    shared: Vec<u8>,
    /// 1 / Σ m·A of each vertex; zero where there is no area around, and the value stays.
    inv_total: Vec<f64>,
}

impl<'a> Averaging<'a> {
    pub(super) fn new(mesh: &Mesh, inc: &Incidence, area: &'a [f64]) -> Averaging<'a> {
        // Each task lists a run of vertices' neighbours, one vertex after another in one
        // scratch list (no allocation per vertex); the runs are then joined in order.
        let n = area.len();
        let runs: Vec<_> = (0..n.div_ceil(RUN))
            .into_par_iter()
            .map(|r| r * RUN..(r * RUN + RUN).min(n))
            .map(|run| {
                let mut count = Vec::with_capacity(run.len());
                let (mut neighbour, mut shared) = (Vec::new(), Vec::new());
                let mut list: Vec<(u32, u8)> = Vec::new();
                for v in run {
                    list.clear();
                    list.push((v as u32, 1));
                    for t in inc.of(v) {
                        for &j in &mesh.indices[3 * t as usize..3 * t as usize + 3] {
                            if j as usize != v {
                                list.push((j, 1));
                            }
                        }
                    }
                    list.sort_unstable_by_key(|term| term.0);
                    list.dedup_by(|next, kept| {
                        let same = next.0 == kept.0;
                        if same {
                            kept.1 = kept.1.saturating_add(next.1);
                        }
                        same
                    });
                    count.push(list.len());
                    neighbour.extend(list.iter().map(|term| term.0));
                    shared.extend(list.iter().map(|term| term.1));
                }
                (count, neighbour, shared)
            })
            .collect();
        let mut start = Vec::with_capacity(area.len() + 1);
        start.push(0);
        for (count, _, _) in &runs {
            for c in count {
                start.push(start[start.len() - 1] + c);
            }
        }
        let neighbour: Vec<u32> = runs.iter().flat_map(|r| r.1.iter().copied()).collect();
        let shared: Vec<u8> = runs.iter().flat_map(|r| r.2.iter().copied()).collect();
        let inv_total = (0..area.len())
            .into_par_iter()
            .map(|v| {
                let terms = start[v]..start[v + 1];
                let total: f64 = neighbour[terms.clone()]
                    .iter()
                    .zip(&shared[terms])
                    .map(|(&j, &m)| m as f64 * area[j as usize])
                    .sum();
                if total > 0.0 { 1.0 / total } else { 0.0 }
            })
            .collect();
        Averaging {
            area,
            start,
            neighbour,
            shared,
            inv_total,
        }
    }

    /// `rounds` rounds of averaging of a field (on all cores).
    pub(super) fn repeat<T>(&self, mut values: Vec<T>, rounds: usize) -> Vec<T>
    where
        T: Copy
            + Default
            + Send
            + Sync
            + std::ops::Add<Output = T>
            + std::ops::Mul<f64, Output = T>,
    {
        // Three lists for all rounds: fresh ones each round would cost more in page faults
        // than the averaging itself.
        let mut weighted = vec![T::default(); values.len()];
        let mut next = vec![T::default(); values.len()];
        for _ in 0..rounds {
            weighted
                .par_iter_mut()
                .zip(values.par_iter().zip(self.area))
                .with_min_len(MIN_TASK)
                .for_each(|(w, (value, area))| *w = *value * *area);
            next.par_iter_mut()
                .enumerate()
                .with_min_len(MIN_TASK)
                .for_each(|(v, slot)| {
                    *slot = if self.inv_total[v] == 0.0 {
                        values[v]
                    } else {
                        let terms = self.start[v]..self.start[v + 1];
                        let sum = self.neighbour[terms.clone()]
                            .iter()
                            .zip(&self.shared[terms])
                            .fold(T::default(), |sum, (&j, &m)| {
                                sum + weighted[j as usize] * m as f64
                            });
                        sum * self.inv_total[v]
                    }
                });
            std::mem::swap(&mut values, &mut next);
        }
        values
    }
}
