//! The main sectors of a dome, after the study of Pisa Cathedral (§3.4): the first step of
//! its segmentation into zones ([`crate::dome::zones`]).
//!
//! The horizontal contours of an oval dome are made of stretches of lower curvature, of
//! higher curvature and near-straight joints, and the builders' sectors run between them.
//! [`main_sectors`] takes the contours to read, a window for their plan curvature and the
//! shortest stretch that counts; it classifies each contour point by its plan curvature into
//! the three kinds (1-D k-means with three centres, [`kinds`]), finds where the kind changes
//! along each contour ([`contour_cuts`], which merges runs shorter than `min_run_m` into the
//! one before), and keeps the meridian cuts that recur at the same plan angle (cuts less
//! than 5° apart cluster) on at least half of the contours, so the sectors are consistent
//! over height.
//!
//! Limits: only the longest closed polyline of a contour is read, and a contour of fewer
//! than six points gives no cuts. The three kinds are relative to each contour (k-means
//! always finds three centres), so on a dome of constant plan curvature only `min_run_m`
//! and the vote over contours keep noise from making cuts.

use crate::dome::contour::{Contour, plan, plan_curvature};
use glam::DVec2;

/// A meridian cut between two main sectors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectorCut {
    /// Plan angle from east, anticlockwise, radians in (−π, π].
    pub angle: f64,
    /// On how many contours the cut was found.
    pub support: usize,
}

/// Which of the three centres `v` is nearest to.
fn nearest(v: f64, c: &[f64; 3]) -> usize {
    (0..3)
        .min_by(|&a, &b| (v - c[a]).abs().total_cmp(&(v - c[b]).abs()))
        .unwrap_or(0)
}

/// The three kinds' curvature centres of a contour, by 1-D k-means on |κ|.
fn centres(values: &[f64]) -> [f64; 3] {
    let mut sorted: Vec<f64> = values.iter().map(|v| v.abs()).collect();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let mut c = [sorted[0], sorted[n / 2], sorted[n - 1]];
    for _ in 0..50 {
        let mut acc = [(0.0, 0usize); 3];
        for v in &sorted {
            let k = nearest(*v, &c);
            acc[k].0 += v;
            acc[k].1 += 1;
        }
        let next = [0, 1, 2].map(|k| {
            if acc[k].1 > 0 {
                acc[k].0 / acc[k].1 as f64
            } else {
                c[k]
            }
        });
        if next == c {
            break;
        }
        c = next;
    }
    c
}

/// Each value's kind by 1-D k-means on |v| with three centres: 0 lowest, 2 highest.
pub fn kinds(values: &[f64]) -> Vec<usize> {
    if values.is_empty() {
        return Vec::new();
    }
    let c = centres(values);
    values.iter().map(|v| nearest(v.abs(), &c)).collect()
}

/// Plan angles where the kind of stretch changes along one closed contour.
pub fn contour_cuts(contour: &Contour, window_m: f64, min_run_m: f64) -> Vec<f64> {
    let Some(line) = contour
        .polylines
        .iter()
        .filter(|p| p.closed)
        .max_by(|a, b| a.length().total_cmp(&b.length()))
    else {
        return Vec::new();
    };
    let k = plan_curvature(line, window_m);
    if k.len() < 6 {
        return Vec::new();
    }
    let c = centres(&k);
    // 0: joint, 1: lower curvature, 2: higher curvature (the centres stay in ascending order).
    let kind: Vec<usize> = k.iter().map(|v| nearest(v.abs(), &c)).collect();
    let pts: Vec<DVec2> = line.points.iter().map(|p| plan(*p)).collect();
    let centre = pts.iter().fold(DVec2::ZERO, |a, p| a + *p) / pts.len() as f64;
    let n = pts.len();
    let seg = |i: usize| pts[i].distance(pts[(i + 1) % n]);
    // Runs of one kind around the loop, starting after a change so no run is split.
    let Some(first_change) = (0..n).find(|&i| kind[i] != kind[(i + n - 1) % n]) else {
        return Vec::new();
    };
    let mut runs: Vec<(usize, usize, f64)> = Vec::new(); // (start, kind, length)
    for step in 0..n {
        let i = (first_change + step) % n;
        match runs.last_mut() {
            Some(r) if r.1 == kind[i] => r.2 += seg(i),
            _ => runs.push((i, kind[i], seg(i))),
        }
    }
    // Short runs (blur at a transition, noise) join the run before them.
    let mut merged: Vec<(usize, usize, f64)> = Vec::new();
    for r in runs {
        match merged.last_mut() {
            Some(last) if r.2 < min_run_m || last.1 == r.1 => last.2 += r.2,
            _ => merged.push(r),
        }
    }
    if merged.len() > 1 && merged[0].1 == merged[merged.len() - 1].1 {
        merged.remove(0);
    }
    merged
        .iter()
        .map(|r| {
            // The cut sits halfway through the blur: between this run's start and the point
            // before it.
            let a = pts[r.0];
            let b = pts[(r.0 + n - 1) % n];
            let m = (a + b) * 0.5 - centre;
            m.y.atan2(m.x)
        })
        .collect()
}

/// Meridian cuts found on at least half of `contours`, each the median angle of its cluster.
pub fn main_sectors(contours: &[Contour], window_m: f64, min_run_m: f64) -> Vec<SectorCut> {
    let per: Vec<Vec<f64>> = contours
        .iter()
        .map(|c| contour_cuts(c, window_m, min_run_m))
        .collect();
    let mut all: Vec<f64> = per.iter().flatten().copied().collect();
    all.sort_by(f64::total_cmp);
    if all.is_empty() {
        return Vec::new();
    }
    let gap = 5f64.to_radians();
    let mut clusters: Vec<Vec<f64>> = vec![vec![all[0]]];
    for &a in &all[1..] {
        let last = clusters.last_mut().expect("one cluster at least");
        if a - last[last.len() - 1] < gap {
            last.push(a);
        } else {
            clusters.push(vec![a]);
        }
    }
    // The cluster at −π and the one at +π are the same cut.
    if clusters.len() > 1 {
        let (first, last) = (
            clusters[0][0],
            *clusters[clusters.len() - 1].last().expect("non-empty"),
        );
        if first + 2.0 * std::f64::consts::PI - last < gap {
            let tail = clusters.pop().expect("more than one");
            clusters[0].extend(tail.into_iter().map(|a| a - 2.0 * std::f64::consts::PI));
            clusters[0].sort_by(f64::total_cmp);
        }
    }
    let need = contours.len().div_ceil(2);
    clusters
        .into_iter()
        .filter(|c| c.len() >= need)
        .map(|c| {
            let mut angle = c[c.len() / 2];
            if angle <= -std::f64::consts::PI {
                angle += 2.0 * std::f64::consts::PI;
            }
            SectorCut {
                angle,
                support: c.len(),
            }
        })
        .collect()
}
