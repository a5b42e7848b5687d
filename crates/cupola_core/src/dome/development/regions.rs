//! Zones cut out exactly: the part of the mesh each zone of a dome develops, bounded by its
//! own meridians and its tier's levels rather than by the mesh's edges.
//!
//! A segmentation divides each sector × tier cell into fuses between meridians (plan angles
//! about the dome's centre, [`crate::dome::Zone::meridians`]) and the tiers at levels. Its
//! zones are sets of whole triangles, so on an irregular triangulation their boundaries step
//! from triangle to triangle and a zone's sides measure the zigzag, not the meridian. Here every
//! triangle a zone's meridian or tier level runs through is cut along it, as bands are cut
//! at their levels ([`super::bands::slice`]): each zone takes exactly its part, neighbours
//! share the cut points, and a side is a section of the surface by the meridian's plane.
//!
//! Where the mesh stands in columns about the centre (a grid of revolution), each meridian is
//! moved onto the first column at or after it, where the segmentation's faces put the zone's
//! edge anyway: such a mesh is not cut along its meridians. Limits: a zone of half a turn or more is cut
//! in two wedges about its middle meridian (the wedges share their cut, so its island stays
//! whole); a triangle within a centimetre of the axis is offered to every zone of its tier.

use super::bands::{Cuts, NO_CUT, Region, SNAP_M};
use crate::dome::contour::plan;
use crate::dome::zones::{Segmentation, plan_angle, wrap};
use crate::geometry::mesh::Mesh;
use glam::DVec2;
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// The cuts a development of `seg`'s zones makes on `mesh` (its welded mesh), each zone's
/// region, its own two meridians, and the triangles that may hold part of it.
pub(crate) struct ZoneCuts {
    pub cuts: Cuts,
    pub regions: Vec<Region>,
    /// Per zone: its first and last meridian's cut ids, or [`NO_CUT`] round a ring.
    pub sides: Vec<[u32; 2]>,
    pub candidates: Vec<Vec<u32>>,
}

/// The zones of `seg` cut out of `mesh` between `levels` (the band levels, which hold the
/// tiers' heights): `None` when a zone has no meridians (a zone file from before they were
/// kept), whose zones are then developed along mesh edges.
pub(crate) fn zone_cuts(mesh: &Mesh, seg: &Segmentation, levels: Vec<f64>) -> Option<ZoneCuts> {
    let spans: Vec<[f64; 2]> = seg
        .zones
        .iter()
        .map(|z| z.meridians)
        .collect::<Option<_>>()?;
    if spans.is_empty() || seg.tiers.len() < 2 {
        return None;
    }
    let nearest = |h: f64| {
        (0..levels.len())
            .min_by(|&a, &b| (levels[a] - h).abs().total_cmp(&(levels[b] - h).abs()))
            .unwrap_or(0) as u32
    };
    let last = seg.tiers.len() - 1;
    let tier_levels: Vec<u32> = (0..=last)
        .map(|t| match t {
            0 => 0,
            t if t == last => levels.len() as u32 - 1,
            t => nearest(seg.tiers[t]),
        })
        .collect();
    let columns = columns(mesh, seg.centre);
    let snap = |a: f64| columns.as_deref().map_or(a, |c| next_column(c, a));
    let mut angles: Vec<f64> = Vec::new();
    let mut id_of = |a: f64| {
        let a = wrap(a);
        let i = angles
            .iter()
            .position(|&b| wrap(b - a).abs() < 1e-12)
            .unwrap_or_else(|| {
                angles.push(a);
                angles.len() - 1
            });
        (levels.len() + i) as u32
    };
    let mut regions = Vec::with_capacity(spans.len());
    let mut sides = Vec::with_capacity(spans.len());
    let mut wedge_angles = Vec::with_capacity(spans.len());
    for (zone, &[a, b]) in seg.zones.iter().zip(&spans) {
        let (lo, hi) = (tier_levels[zone.tier], tier_levels[zone.tier + 1]);
        let ring = b - a >= TAU - 1e-9;
        let (a, b) = if ring {
            (a, b)
        } else {
            // Both move forward by less than a column: b stays after a, or on it.
            let (sa, sb) = (snap(a), snap(b));
            (sa, sb.max(sa))
        };
        let wedges = if ring {
            Vec::new()
        } else if b - a < PI - 1e-6 {
            vec![[id_of(a), id_of(b)]]
        } else {
            let m = 0.5 * (a + b);
            let mid = id_of(m);
            vec![[id_of(a), mid], [mid, id_of(b)]]
        };
        sides.push(match wedges.as_slice() {
            [] => [NO_CUT; 2],
            w => [w[0][0], w[w.len() - 1][1]],
        });
        wedge_angles.push((!ring).then_some((a, b)));
        regions.push(Region { lo, hi, wedges });
    }
    // Each meridian cuts the tiers of the zones it bounds, not the others.
    let mut spans = vec![(f64::MAX, f64::MIN); angles.len()];
    for region in &regions {
        let (lo, hi) = (levels[region.lo as usize], levels[region.hi as usize]);
        for &id in region.wedges.iter().flatten() {
            let span = &mut spans[id as usize - levels.len()];
            *span = (span.0.min(lo), span.1.max(hi));
        }
    }
    let cuts = Cuts::new(levels, angles, seg.centre)
        .with_spans(spans)
        .for_mesh(mesh);
    let candidates = candidates(mesh, &cuts, seg, &regions, &wedge_angles);
    Some(ZoneCuts {
        cuts,
        regions,
        sides,
        candidates,
    })
}

/// The plan angles of the mesh's columns, increasing, where its vertices stand in vertical
/// columns about `centre` — a grid of revolution, scan noise along its normals allowed: each
/// column within [`COLUMN_M`] round the mean radius, four vertices or more a column on
/// average; `None` otherwise.
fn columns(mesh: &Mesh, centre: DVec2) -> Option<Vec<f64>> {
    let placed: Vec<(f64, f64)> = mesh
        .positions
        .par_iter()
        .map(|p| p.as_dvec3())
        .map(|p| ((plan(p) - centre).length(), plan_angle(p, centre)))
        .filter(|(rho, _)| *rho > 1e-3)
        .collect();
    let radius = placed.iter().map(|p| p.0).sum::<f64>() / placed.len().max(1) as f64;
    let tolerance = COLUMN_M / radius.max(1e-3);
    let mut angles: Vec<f64> = placed.into_iter().map(|p| p.1).collect();
    angles.par_sort_unstable_by(f64::total_cmp);
    let mut out = Vec::new();
    let mut start = 0;
    for i in 1..=angles.len() {
        if i == angles.len() || angles[i] - angles[i - 1] > 0.1 * tolerance {
            if angles[i - 1] - angles[start] > tolerance {
                return None;
            }
            out.push(angles[start + (i - start) / 2]);
            start = i;
        }
    }
    (!out.is_empty() && out.len() * 4 <= angles.len()).then_some(out)
}

/// How far round the vertices of one column may stand from each other, metres.
const COLUMN_M: f64 = 0.002;

/// The first of `columns` (increasing, within (−π, π]) at or anticlockwise after `a`,
/// unwrapped next to `a`.
fn next_column(columns: &[f64], a: f64) -> f64 {
    let w = wrap(a);
    let i = columns.partition_point(|&c| c < w - 1e-9);
    let c = columns.get(i).copied().unwrap_or(columns[0] + TAU);
    a + (c - w).max(0.0)
}

/// Buckets round a turn in which zones are looked up.
const BUCKETS: usize = 1024;

/// The triangles of `mesh` that may hold part of each zone: those whose heights meet its
/// tier's and whose plan angles meet its wedge (widened by what the snap to a cut allows).
fn candidates(
    mesh: &Mesh,
    cuts: &Cuts,
    seg: &Segmentation,
    regions: &[Region],
    wedges: &[Option<(f64, f64)>],
) -> Vec<Vec<u32>> {
    let levels = cuts.level_heights();
    let tiers = seg.tiers.len() - 1;
    // Per tier and bucket of angle: the zones whose wedge meets it; rings everywhere.
    let width = TAU / BUCKETS as f64;
    let mut buckets: Vec<Vec<Vec<u32>>> = vec![vec![Vec::new(); BUCKETS]; tiers];
    for (z, zone) in seg.zones.iter().enumerate() {
        let list = &mut buckets[zone.tier];
        match wedges[z] {
            None => list.iter_mut().for_each(|b| b.push(z as u32)),
            Some((a, b)) => {
                let first = ((a + PI) / width).floor() as i64;
                let last = ((b + PI) / width).floor() as i64;
                for k in first..=last.min(first + BUCKETS as i64 - 1) {
                    list[k.rem_euclid(BUCKETS as i64) as usize].push(z as u32);
                }
            }
        }
    }
    let tier_heights: Vec<(f64, f64)> = seg.zones.iter().map(|z| z.tier).zip(regions).fold(
        vec![(f64::MAX, f64::MIN); tiers],
        |mut h, (t, r)| {
            h[t] = (levels[r.lo as usize], levels[r.hi as usize]);
            h
        },
    );
    let pairs: Vec<(u32, u32)> = (0..mesh.triangle_count())
        .into_par_iter()
        .fold(Vec::new, |mut out, t| {
            let p = mesh.triangle(t).map(|q| q.as_dvec3());
            let (ymin, ymax) = p.iter().fold((f64::MAX, f64::MIN), |(lo, hi), q| {
                (lo.min(q.y), hi.max(q.y))
            });
            let rho = p.map(|q| (plan(q) - seg.centre).length());
            let near_axis = rho.iter().any(|r| *r < 0.01);
            let a0 = plan_angle(p[0], seg.centre);
            let rel = p.map(|q| wrap(plan_angle(q, seg.centre) - a0));
            let (lo, hi) = rel
                .iter()
                .fold((0.0f64, 0.0f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
            let slack = 2.0 * SNAP_M / rho.iter().fold(f64::MAX, |m, r| m.min(*r)).max(1e-9);
            let everywhere = near_axis || hi - lo + 2.0 * slack > 0.5 * PI;
            let (from, to) = (a0 + lo - slack, a0 + hi + slack);
            let mut seen: Vec<u32> = Vec::new();
            for (tier, &(h0, h1)) in tier_heights.iter().enumerate() {
                if ymax < h0 - 2.0 * SNAP_M || ymin > h1 + 2.0 * SNAP_M {
                    continue;
                }
                if everywhere {
                    for z in seg.zones.iter().enumerate().filter(|(_, z)| z.tier == tier) {
                        seen.push(z.0 as u32);
                    }
                    continue;
                }
                let (k0, k1) = (
                    ((from + PI) / width).floor() as i64,
                    ((to + PI) / width).floor() as i64,
                );
                for k in k0..=k1 {
                    seen.extend(&buckets[tier][k.rem_euclid(BUCKETS as i64) as usize]);
                }
            }
            seen.sort_unstable();
            seen.dedup();
            out.extend(seen.into_iter().map(|z| (z, t as u32)));
            out
        })
        .reduce(Vec::new, |mut a, mut b| {
            a.append(&mut b);
            a
        });
    let mut out: Vec<Vec<u32>> = vec![Vec::new(); seg.zones.len()];
    for (z, t) in pairs {
        out[z as usize].push(t);
    }
    // In input order, as a zone's own faces come.
    out.par_iter_mut().for_each(|list| list.sort_unstable());
    out
}
