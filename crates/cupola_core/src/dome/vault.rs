//! Vaults and the other painted surfaces that are not closed round a vertical axis — barrel
//! and pointed barrel vaults, cross (groin) and cloister vaults, cones, pendentives,
//! spandrels, a wall — developed within the drawing's error budget, zone by zone.
//!
//! Call [`develop_vault`] with the surface's mesh and the [`SegmentOptions`] of the drawing
//! (its scale sets the budget, as for a dome); the [`VaultDevelopment`] it returns holds the
//! webs, the zones and a [`Development`] that [`super::development::write_development`]
//! prints and reports like a dome's. It runs, in order:
//! 1. **Axes**: the level directions the surface is swept along. A face of a cylinder (any
//!    profile swept along a line) has its normal square to the line, so the plan bearings
//!    square to the faces' normals pile up on each axis; a bearing that holds, within 5°, a
//!    share of the surface's area no sphere could ([`AXIS_SHARE`]) is an axis, refined to the
//!    direction least seen by its faces' normals (which may tilt: a ramped vault).
//! 2. **Webs**: every face joins the axis its normal is most square to; faces square to two
//!    (the crowns where a cross vault's barrels meet) join their neighbours; each connected
//!    part is a web (a cross vault has four, a cloister vault four). A surface with thickness
//!    (intrados and extrados) keeps the faces that look towards the axis: its intrados, with
//!    every small run of faces (slivers, whose normals mean nothing) on the side round it.
//!    With no axis (a sail vault, a pendentive) the surface is one doubly curved web, along
//!    the level direction it spreads most.
//! 3. **Zones and their development**: a web of a cylinder is developable, and is unrolled
//!    exactly: along the axis by `t = p·d`, across by the length `s` up its profile, summed
//!    edge by edge over the mesh (each edge's part along the profile's tangent at its middle,
//!    square to the axis and to its ends' mean normal, or to its own faces' across a crease)
//!    and settled by Gauss–Seidel sweeps: the facets are unrolled as they are, so the
//!    development's lengths are the mesh's, chords and all. A doubly curved web, or a zone
//!    the unrolling does not keep within the budget (a deformed barrel), is projected onto
//!    the plane of its mean normal with every vertex at its true distance from the zone's
//!    middle, as AMOP does a band, and stretched along and across to its true lengths (least
//!    squares over its edges). The method that keeps the zone best is kept.
//! 4. **The loop**: every zone is measured as a dome's are (its four sides on the surface and
//!    in the plane, no triangle turned over, a boundary that does not cross itself); a zone
//!    that misses the budget has its cell of the web's chart halved across its longer side,
//!    until every zone meets it, or [`VAULT_ROUNDS`] rounds or [`SegmentOptions::max_fuses`]
//!    zones in a web say it cannot, naming the zones.
//!
//! A zone is named by its web and its place in it: `W2-B1`, web 2, second column along the
//! axis, first row up the profile (`W2` while the web is one zone). The development is seen
//! from inside (from below; a wall from the side its faces face), the axis across and the
//! profile up.
//!
//! Limits: axes are found among level bearings (a vault's axis may then tilt a little, not a
//! conical soffit's strongly); a cone with a level axis is developed by projection, zone by
//! zone, not unrolled (one with a plumb axis is [`super::cone`]'s);
//! a doubly curved web is divided along its plan's long direction, not along its principal
//! curvatures; zones follow mesh edges, so their sides step with the triangulation.

use super::budget::{Budget, BudgetError, Round, round_of};
use super::development::bands::{BandMesh, Key};
use super::development::quality::Across;
use super::development::stitch::Stitching;
use super::development::{DevelopOptions, Development, Flat, Island, Place, Surface, finish};
use super::zones::{SegmentError, SegmentOptions, fuse_letter};
use crate::geometry::eigen::{second_moment, symmetric_eigen};
use crate::geometry::mesh::Mesh;
use crate::progress::{Laps, Progress};
use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, VecDeque};
use std::f64::consts::PI;

/// The least share of the surface's area whose normals lie within 5° of square to a bearing
/// for it to count as an axis: a sphere puts sin 5° ≈ 9 % there, one web of an octagonal
/// cloister vault a quarter.
pub const AXIS_SHARE: f64 = 0.18;

/// The most axes looked for: an octagonal cloister vault has four.
const MOST_AXES: usize = 6;

/// Where the normals at an edge's two ends turn more than 5° apart, the edge lies across a
/// crease.
const CREASE_COS: f64 = 0.996_194_698;

/// The most rounds [`develop_vault`] runs: each halves the zones that missed, so a zone may
/// end a 2¹² th of its web (a sail vault's corner, where it stands upright).
pub const VAULT_ROUNDS: usize = 12;

/// How a web is shaped, and so how its zones are developed first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum WebKind {
    /// A profile swept along its axis: unrolled exactly.
    Cylindrical,
    /// Curved both ways: projected zone by zone.
    DoublyCurved,
}

/// One web of the surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Web {
    /// `W1`, `W2`, … in order of area, largest first.
    pub name: String,
    pub kind: WebKind,
    /// Its axis (the direction of its generators), or for a doubly curved web the level
    /// direction it spreads most along; unit, in the mesh's frame.
    pub axis: DVec3,
    /// Its triangles, as indices of the input mesh.
    pub faces: Vec<u32>,
    pub area_m2: f64,
    /// RMS angle of its normals out of the plane square to the axis, degrees (0 on a true
    /// cylinder).
    pub spread_deg: f64,
}

/// How a zone was developed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ZoneMethod {
    /// Unrolled along its cylinder: exact on a developable web.
    Unrolled,
    /// Projected onto the plane of its mean normal and stretched to true length.
    Projected,
}

/// One zone: a piece of a web.
#[derive(Clone, Debug, PartialEq)]
pub struct VaultZone {
    pub name: String,
    pub web: usize,
    /// Column along the web's axis and row up its profile, from 0.
    pub column: usize,
    pub row: usize,
    pub faces: usize,
    pub method: ZoneMethod,
}

/// A development of a vault every zone of which meets the budget.
#[derive(Clone, Debug)]
pub struct VaultDevelopment {
    pub webs: Vec<Web>,
    /// In the order of the development's islands.
    pub zones: Vec<VaultZone>,
    pub development: Development,
    pub budget: Budget,
    pub rounds: Vec<Round>,
    /// Triangles left out: those of a thick surface that look away from its axis (the
    /// extrados, the ends), and those with no area.
    pub left_out: usize,
}

/// Develops `mesh`, a vault or another painted surface, every zone within `budget`
/// ([`super::budget::budget`]).
/// `on_round` hears of each round as it ends. Reports through `progress` and stops with
/// [`SegmentError::Cancelled`] soon after it is cancelled.
pub fn develop_vault(
    mesh: &Mesh,
    segment: &SegmentOptions,
    budget: &Budget,
    progress: &Progress,
    mut on_round: impl FnMut(&Round),
) -> Result<VaultDevelopment, BudgetError> {
    mesh.validate().map_err(SegmentError::Mesh)?;
    let cancelled = || -> Result<(), BudgetError> {
        if progress.is_cancelled() {
            Err(SegmentError::Cancelled.into())
        } else {
            Ok(())
        }
    };
    let mut laps = Laps::default();
    progress.set(0.0);
    let (welded, _) = mesh.welded(1e-5);
    let surface = Faces::of(&welded);
    let edges = EdgeFaces::of(&welded);
    let (webs, left_out) = find_webs(&welded, &surface, &edges);
    if webs.is_empty() {
        return Err(SegmentError::NotADome(
            "the surface has no triangle with area to develop".into(),
        )
        .into());
    }
    let charts: Vec<Vec<DVec2>> = webs
        .par_iter()
        .map(|w| web_chart(&welded, &surface, w))
        .collect();
    laps.lap("axes, webs and charts");
    progress.set(0.1);
    cancelled()?;
    // Each web's cells: rectangles of its chart, the whole chart to begin with.
    let mut cells: Vec<Vec<Cell>> = webs
        .iter()
        .zip(&charts)
        .map(|(w, chart)| vec![chart_bounds(&welded, w, chart)])
        .collect();
    let sliver_m = segment.tolerance_m();
    let mut rounds = Vec::new();
    loop {
        let started = std::time::Instant::now();
        let zones = zones_of(&welded, &surface, &edges, &webs, &charts, &cells, sliver_m);
        let tiers = tiers_of(&zones);
        let mut zone_of = vec![u32::MAX; welded.triangle_count()];
        for (k, z) in zones.iter().enumerate() {
            for &t in &z.faces {
                zone_of[t as usize] = k as u32;
            }
        }
        let developed: Vec<(Island, ZoneMethod)> = zones
            .par_iter()
            .enumerate()
            .map(|(k, z)| {
                develop_zone(
                    &welded,
                    &surface,
                    &edges,
                    &webs[z.web],
                    &charts[z.web],
                    z,
                    k,
                    tiers[k],
                    &zones,
                    &zone_of,
                    segment.tolerance_m(),
                    budget,
                )
            })
            .collect();
        cancelled()?;
        let mut islands = Vec::with_capacity(developed.len());
        let mut named = Vec::with_capacity(developed.len());
        for (z, (island, method)) in zones.iter().zip(developed) {
            islands.push(island);
            named.push(VaultZone {
                name: z.name.clone(),
                web: z.web,
                column: z.column,
                row: z.row,
                faces: z.faces.len(),
                method,
            });
        }
        // The charts once, then this round's zones: the timings of the round returned.
        let mut round_laps = laps.clone();
        round_laps.lap("zones");
        let development = Development {
            surface: Surface::Vault,
            options: DevelopOptions::default(),
            band_m: 0.0,
            levels: Vec::new(),
            islands,
            timings: round_laps.timings,
            budget: Some(*budget),
            cap_in_gores: None,
        };
        let round = round_of(&development, named.len(), budget, started);
        on_round(&round);
        let missed = round.misses.clone();
        rounds.push(round);
        if missed.is_empty() {
            progress.set(1.0);
            return Ok(VaultDevelopment {
                webs,
                zones: named,
                development,
                budget: *budget,
                rounds,
                left_out,
            });
        }
        let stop = |reason: String, rounds: Vec<Round>| BudgetError::Unmet {
            budget: *budget,
            misses: missed.clone(),
            reason,
            rounds,
        };
        if rounds.len() >= VAULT_ROUNDS {
            return Err(stop(format!("after {VAULT_ROUNDS} rounds"), rounds));
        }
        // Each zone that missed has its cell halved across its longer side.
        for m in &missed {
            let Some(z) = zones.iter().find(|z| z.name == m.zone) else {
                continue;
            };
            let list = &mut cells[z.web];
            if let Some(k) = list.iter().position(|c| *c == z.cell) {
                let (a, b) = list[k].halves();
                list[k] = a;
                list.push(b);
            }
        }
        if let Some(w) = cells.iter().position(|c| c.len() > segment.max_fuses) {
            return Err(stop(
                format!(
                    "web {} would need more than {} zones",
                    webs[w].name, segment.max_fuses
                ),
                rounds,
            ));
        }
        progress.set(0.1 + 0.9 * (rounds.len() as f32 / VAULT_ROUNDS as f32));
        cancelled()?;
    }
}

/// Whether `mesh` reads as a vault rather than a dome: most of its area lies on cylinders
/// swept along level axes (a barrel, a cross or a cloister vault), which a dome's surface of
/// revolution never does.
pub fn reads_as_vault(mesh: &Mesh) -> bool {
    let (welded, _) = mesh.welded(1e-5);
    let surface = Faces::of(&welded);
    let axes = level_axes(&surface);
    if axes.is_empty() {
        return false;
    }
    let total: f64 = surface.area.iter().sum();
    let on_axes: f64 = (0..surface.area.len())
        .filter(|&f| {
            axes.iter()
                .any(|d| surface.normal[f].dot(*d).abs() < 5f64.to_radians().sin())
        })
        .map(|f| surface.area[f])
        .sum();
    total > 0.0 && on_axes >= 0.8 * total
}

/// Per triangle of a (welded) mesh: unit normal (zero where it has no area), area and
/// centroid.
struct Faces {
    normal: Vec<DVec3>,
    area: Vec<f64>,
    centroid: Vec<DVec3>,
}

impl Faces {
    fn of(mesh: &Mesh) -> Faces {
        let (normal, (area, centroid)) = (0..mesh.triangle_count())
            .into_par_iter()
            .map(|t| {
                let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
                let cross = (b - a).cross(c - a);
                let len = cross.length();
                let i = &mesh.indices[3 * t..3 * t + 3];
                let distinct = i[0] != i[1] && i[1] != i[2] && i[0] != i[2];
                let ok = distinct && len > 1e-12 && len.is_finite();
                let (normal, area) = if ok {
                    (cross / len, 0.5 * len)
                } else {
                    (DVec3::ZERO, 0.0)
                };
                (normal, (area, (a + b + c) / 3.0))
            })
            .unzip();
        Faces {
            normal,
            area,
            centroid,
        }
    }
}

/// The triangles on each side of every edge of a mesh.
struct EdgeFaces(HashMap<(u32, u32), [u32; 2]>);

impl EdgeFaces {
    fn of(mesh: &Mesh) -> EdgeFaces {
        let mut map: HashMap<(u32, u32), [u32; 2]> = HashMap::with_capacity(mesh.indices.len());
        for t in 0..mesh.triangle_count() {
            for k in 0..3 {
                let (a, b) = (mesh.indices[3 * t + k], mesh.indices[3 * t + (k + 1) % 3]);
                if a == b {
                    continue;
                }
                let e = map.entry((a.min(b), a.max(b))).or_insert([u32::MAX; 2]);
                if e[0] == u32::MAX {
                    e[0] = t as u32;
                } else if e[1] == u32::MAX {
                    e[1] = t as u32;
                }
            }
        }
        EdgeFaces(map)
    }

    /// The other triangle across edge `(a, b)` from `t`.
    fn across(&self, a: u32, b: u32, t: u32) -> Option<u32> {
        let pair = self.0.get(&(a.min(b), a.max(b)))?;
        pair.iter().copied().find(|&o| o != t && o != u32::MAX)
    }

    /// The triangles that share an edge with `t`.
    fn neighbours<'a>(&'a self, mesh: &'a Mesh, t: usize) -> impl Iterator<Item = u32> + 'a {
        (0..3).filter_map(move |k| {
            let (a, b) = (mesh.indices[3 * t + k], mesh.indices[3 * t + (k + 1) % 3]);
            self.across(a, b, t as u32)
        })
    }
}

/// The level axes of a surface (step 1 of the module doc), in order of the area they hold.
fn level_axes(surface: &Faces) -> Vec<DVec3> {
    const BINS: usize = 180;
    let mut histogram = vec![0.0; BINS];
    for (n, a) in surface.normal.iter().zip(&surface.area) {
        let h2 = n.x * n.x + n.z * n.z;
        if h2 < 0.01 {
            continue;
        }
        // The level bearing square to the normal's plan direction.
        let bearing = (n.z.atan2(n.x) + 0.5 * PI).rem_euclid(PI);
        histogram[((bearing / PI * BINS as f64) as usize).min(BINS - 1)] += a * h2;
    }
    let smooth: Vec<f64> = (0..BINS)
        .map(|i| {
            (-3i64..=3)
                .map(|k| {
                    let w = 4.0 - k.abs() as f64;
                    w * histogram[(i as i64 + k).rem_euclid(BINS as i64) as usize]
                })
                .sum()
        })
        .collect();
    let mut peaks: Vec<usize> = (0..BINS)
        .filter(|&i| {
            (1..=10).all(|k| {
                smooth[i] >= smooth[(i + k) % BINS] && smooth[i] > smooth[(i + BINS - k) % BINS]
            })
        })
        .collect();
    peaks.sort_by(|&a, &b| smooth[b].total_cmp(&smooth[a]));
    // Each peak tried costs passes over every face: the highest few, which on a dome (no
    // peak stands out) are as good as any and on a vault hold its axes.
    peaks.truncate(MOST_AXES);
    let total: f64 = surface.area.iter().sum();
    let square = 5f64.to_radians().sin();
    let mut axes: Vec<(f64, DVec3)> = Vec::new();
    for i in peaks {
        let bearing = (i as f64 + 0.5) / BINS as f64 * PI;
        let mut d = DVec3::new(bearing.cos(), 0.0, bearing.sin());
        // Refined twice: the direction least seen by the normals of the faces square to it.
        for _ in 0..2 {
            d = least_seen(surface, |n| n.dot(d).abs() < 2.0 * square).unwrap_or(d);
        }
        let share: f64 = (0..surface.area.len())
            .filter(|&f| surface.normal[f].dot(d).abs() < square)
            .map(|f| surface.area[f])
            .sum::<f64>()
            / total.max(1e-300);
        let distinct = axes
            .iter()
            .all(|(_, a)| a.dot(d).abs() < 20f64.to_radians().cos());
        if share >= AXIS_SHARE && distinct && d.y.abs() < 0.5 {
            axes.push((share, d));
        }
    }
    axes.sort_by(|a, b| b.0.total_cmp(&a.0));
    axes.into_iter().map(|(_, d)| canonical(d)).collect()
}

/// The unit direction least seen by the normals of the faces `keep` takes (the smallest
/// eigenvector of their area-weighted normal covariance).
fn least_seen(surface: &Faces, keep: impl Fn(DVec3) -> bool) -> Option<DVec3> {
    let seen: Vec<(DVec3, f64)> = surface
        .normal
        .iter()
        .zip(&surface.area)
        .filter(|(n, a)| **a > 0.0 && keep(**n))
        .map(|(n, a)| (*n, *a))
        .collect();
    if seen.is_empty() {
        return None;
    }
    let (_, vectors) = symmetric_eigen(second_moment(seen));
    Some(vectors[0]).filter(|v| v.is_finite() && v.length() > 0.5)
}

/// `d` or `−d`, whichever points east (or north where it points neither).
fn canonical(d: DVec3) -> DVec3 {
    if d.x > 1e-9 || (d.x.abs() <= 1e-9 && d.z < 0.0) {
        d
    } else {
        -d
    }
}

/// The webs of a welded mesh (step 2 of the module doc) and the triangles left out.
fn find_webs(mesh: &Mesh, surface: &Faces, edges: &EdgeFaces) -> (Vec<Web>, usize) {
    let n = surface.area.len();
    let axes = level_axes(surface);
    let square = 8f64.to_radians().sin();
    let margin = 5f64.to_radians().sin();
    // Each face's axis where it is clear which; the rest from their neighbours.
    let mut label: Vec<Option<usize>> = vec![None; n];
    let mut queue = VecDeque::new();
    for (f, slot) in label.iter_mut().enumerate() {
        if axes.is_empty() {
            *slot = Some(0);
            continue;
        }
        let mut m: Vec<(f64, usize)> = axes
            .iter()
            .enumerate()
            .map(|(k, d)| (surface.normal[f].dot(*d).abs(), k))
            .collect();
        m.sort_by(|a, b| a.0.total_cmp(&b.0));
        let clear = surface.area[f] > 0.0
            && m[0].0 < square
            && m.get(1).is_none_or(|s| s.0 - m[0].0 > margin);
        if clear {
            *slot = Some(m[0].1);
            queue.push_back(f);
        }
    }
    while let Some(f) = queue.pop_front() {
        for g in edges.neighbours(mesh, f) {
            let g = g as usize;
            if label[g].is_none() {
                label[g] = label[f];
                queue.push_back(g);
            }
        }
    }
    for (f, slot) in label.iter_mut().enumerate() {
        if slot.is_none() && !axes.is_empty() {
            *slot = (0..axes.len()).min_by(|&a, &b| {
                let m = |k: usize| surface.normal[f].dot(axes[k]).abs();
                m(a).total_cmp(&m(b))
            });
        }
    }
    let directions: Vec<DVec3> = if axes.is_empty() {
        vec![spread_direction(surface)]
    } else {
        axes.clone()
    };
    // A thick surface keeps the side of each axis's faces that looks towards it.
    let mut left_out = 0;
    for (k, d) in directions.iter().enumerate() {
        let members: Vec<usize> = (0..n).filter(|&f| label[f] == Some(k)).collect();
        let Some(towards) = looks_towards_axis(surface, &members, *d) else {
            continue;
        };
        // A face too thin to have a normal of its own (a sliver along a generator) takes the
        // side of the faces round it: every connected run of faces on one side that holds
        // under 1 % of the area goes over to the side round it.
        // Faces with no area have no side: they take their neighbours' afterwards, and join
        // no run (through them a run of slivers could reach the far side).
        let mut side = vec![0i8; n];
        for (&f, &t) in members.iter().zip(&towards) {
            if surface.area[f] > 0.0 {
                side[f] = if t { 1 } else { -1 };
            }
        }
        let total: f64 = members.iter().map(|&f| surface.area[f]).sum();
        // Runs settled smallest first can leave a run on the side of one that turned after
        // it: settled again until none turns.
        for _ in 0..4 {
            if !settle_small_runs(mesh, edges, surface, &members, &mut side, 0.01 * total) {
                break;
            }
        }
        for _ in 0..2 {
            for &f in &members {
                if side[f] == 0 {
                    let vote: f64 = edges
                        .neighbours(mesh, f)
                        .map(|g| side[g as usize] as f64)
                        .sum();
                    side[f] = if vote < 0.0 {
                        -1
                    } else if vote > 0.0 {
                        1
                    } else {
                        0
                    };
                }
            }
        }
        for &f in &members {
            if side[f] < 0 {
                label[f] = None;
                left_out += 1;
            }
        }
    }
    // Connected parts of each axis's faces.
    let mut part = vec![usize::MAX; n];
    let mut parts: Vec<(usize, Vec<u32>)> = Vec::new();
    for f in 0..n {
        let Some(k) = label[f] else { continue };
        if part[f] != usize::MAX {
            continue;
        }
        let id = parts.len();
        let mut faces = vec![f as u32];
        part[f] = id;
        let mut i = 0;
        while i < faces.len() {
            let g = faces[i] as usize;
            i += 1;
            for h in edges.neighbours(mesh, g) {
                let h = h as usize;
                if part[h] == usize::MAX && label[h] == Some(k) {
                    part[h] = id;
                    faces.push(h as u32);
                }
            }
        }
        parts.push((k, faces));
    }
    // Parts under 1 % of the area join the part they share most edges with.
    let total: f64 = surface.area.iter().sum();
    let area_of = |faces: &[u32]| faces.iter().map(|&f| surface.area[f as usize]).sum::<f64>();
    let mut order: Vec<usize> = (0..parts.len()).collect();
    order.sort_by(|&a, &b| area_of(&parts[a].1).total_cmp(&area_of(&parts[b].1)));
    for p in order {
        if area_of(&parts[p].1) >= 0.01 * total || parts[p].1.is_empty() {
            continue;
        }
        let mut shared: HashMap<usize, usize> = HashMap::new();
        for &f in &parts[p].1 {
            for g in edges.neighbours(mesh, f as usize) {
                let q = part[g as usize];
                if q != usize::MAX && q != p {
                    *shared.entry(q).or_default() += 1;
                }
            }
        }
        if let Some((&q, _)) = shared.iter().max_by_key(|(q, c)| (**c, usize::MAX - **q)) {
            let moved = std::mem::take(&mut parts[p].1);
            for &f in &moved {
                part[f as usize] = q;
            }
            parts[q].1.extend(moved);
        } else if area_of(&parts[p].1) < 0.001 * total {
            // A shred touching nothing it could join (slivers between faces left out).
            left_out += parts[p].1.len();
            parts[p].1.clear();
        }
    }
    // Faces with a corner twice (a row of the model welded into one point) joined the
    // labelling only to keep the surface connected; those with three corners in a line stay,
    // or the outline would show a slit along them.
    for (_, faces) in &mut parts {
        let before = faces.len();
        faces.retain(|&f| {
            let i = &mesh.indices[3 * f as usize..3 * f as usize + 3];
            i[0] != i[1] && i[1] != i[2] && i[0] != i[2]
        });
        left_out += before - faces.len();
    }
    let mut webs: Vec<Web> = parts
        .into_iter()
        .filter(|(_, faces)| !faces.is_empty())
        .map(|(k, mut faces)| {
            faces.sort_unstable();
            let axis = directions[k];
            let area = area_of(&faces);
            let spread = (faces
                .iter()
                .map(|&f| {
                    let f = f as usize;
                    surface.area[f] * surface.normal[f].dot(axis).clamp(-1.0, 1.0).asin().powi(2)
                })
                .sum::<f64>()
                / area.max(1e-300))
            .sqrt()
            .to_degrees();
            let kind = if !axes.is_empty() && spread <= 6.0 {
                WebKind::Cylindrical
            } else {
                WebKind::DoublyCurved
            };
            Web {
                name: String::new(),
                kind,
                axis,
                faces,
                area_m2: area,
                spread_deg: spread,
            }
        })
        .collect();
    webs.sort_by(|a, b| {
        b.area_m2
            .total_cmp(&a.area_m2)
            .then(a.faces[0].cmp(&b.faces[0]))
    });
    for (k, w) in webs.iter_mut().enumerate() {
        w.name = format!("W{}", k + 1);
    }
    (webs, left_out)
}

/// Gives every connected run of `faces` with one value of `value` that holds less than
/// `least_m2` the value of the area round it (the runs taken smallest first, each
/// settled before the next is looked at); whether any run changed.
fn settle_small_runs(
    mesh: &Mesh,
    edges: &EdgeFaces,
    surface: &Faces,
    faces: &[usize],
    value: &mut [i8],
    least_m2: f64,
) -> bool {
    let mut changed = false;
    let mut run_of = vec![usize::MAX; value.len()];
    let mut runs: Vec<Vec<usize>> = Vec::new();
    for &f in faces {
        if run_of[f] != usize::MAX {
            continue;
        }
        let id = runs.len();
        run_of[f] = id;
        let mut run = vec![f];
        let mut i = 0;
        while i < run.len() {
            let g = run[i];
            i += 1;
            for h in edges.neighbours(mesh, g) {
                let h = h as usize;
                if run_of[h] == usize::MAX && value[h] == value[f] && value[h] != 0 {
                    run_of[h] = id;
                    run.push(h);
                }
            }
        }
        runs.push(run);
    }
    let area = |run: &[usize]| run.iter().map(|&f| surface.area[f]).sum::<f64>();
    let mut order: Vec<usize> = (0..runs.len()).collect();
    order.sort_by(|&a, &b| area(&runs[a]).total_cmp(&area(&runs[b])).then(a.cmp(&b)));
    for r in order {
        if area(&runs[r]) >= least_m2 {
            continue;
        }
        let mine = value[runs[r][0]];
        let mut round: HashMap<i8, f64> = HashMap::new();
        for &f in &runs[r] {
            for g in edges.neighbours(mesh, f) {
                let g = g as usize;
                if value[g] != 0 && value[g] != mine {
                    *round.entry(value[g]).or_default() += surface.area[g].max(1e-12);
                }
            }
        }
        if let Some((&v, _)) = round
            .iter()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(a.0)))
        {
            for &f in &runs[r] {
                value[f] = v;
            }
            changed = true;
        }
    }
    changed
}

/// The level direction along which a surface spreads most in plan (the major axis of its
/// area-weighted plan centroids).
fn spread_direction(surface: &Faces) -> DVec3 {
    let total: f64 = surface.area.iter().sum::<f64>().max(1e-300);
    let mean = surface
        .centroid
        .iter()
        .zip(&surface.area)
        .map(|(c, a)| DVec2::new(c.x, c.z) * *a)
        .sum::<DVec2>()
        / total;
    let (mut xx, mut xz, mut zz) = (0.0, 0.0, 0.0);
    for (c, a) in surface.centroid.iter().zip(&surface.area) {
        let d = DVec2::new(c.x, c.z) - mean;
        xx += a * d.x * d.x;
        xz += a * d.x * d.y;
        zz += a * d.y * d.y;
    }
    // A plan as long as it is wide (a square bay) has no direction of its own: east.
    let spread = ((xx - zz).powi(2) + 4.0 * xz * xz).sqrt();
    if spread < 0.2 * (xx + zz) {
        return DVec3::X;
    }
    let angle = 0.5 * (2.0 * xz).atan2(xx - zz);
    canonical(DVec3::new(angle.cos(), 0.0, angle.sin()))
}

/// For the faces `members` of one axis `d`: whether each looks towards the axis, where the
/// surface has two sides (both looking towards it and away from it hold a fifth of the area
/// or more); `None` where it has one, whose every face is kept. The axis line is the circle
/// fitted (Kåsa) to the faces' centroids seen along it.
fn looks_towards_axis(surface: &Faces, members: &[usize], d: DVec3) -> Option<Vec<bool>> {
    if members.len() < 8 {
        return None;
    }
    let up = (DVec3::Y - d * d.y).normalize_or(DVec3::Z);
    let right = up.cross(d);
    let seen = |p: DVec3| DVec2::new(p.dot(right), p.dot(up));
    let points: Vec<(DVec2, f64)> = members
        .iter()
        .map(|&f| (seen(surface.centroid[f]), surface.area[f]))
        .collect();
    let centre = kasa_centre(&points)?;
    let mut area = [0.0, 0.0];
    let towards: Vec<bool> = members
        .iter()
        .zip(&points)
        .map(|(&f, (p, a))| {
            let n = seen(surface.normal[f]);
            let to_axis = (centre - *p).normalize_or_zero();
            let t = n.length() > 1e-9 && n.normalize().dot(to_axis) > 0.3;
            area[usize::from(t)] += a;
            t
        })
        .collect();
    let total = area[0] + area[1];
    (area[0] >= 0.2 * total && area[1] >= 0.2 * total).then_some(towards)
}

/// Centre of the circle fitted to weighted points by Kåsa's algebraic least squares;
/// `None` where they lie on a line.
fn kasa_centre(points: &[(DVec2, f64)]) -> Option<DVec2> {
    let w: f64 = points.iter().map(|p| p.1).sum();
    if w <= 0.0 {
        return None;
    }
    let mean = points.iter().map(|(p, a)| *p * *a).sum::<DVec2>() / w;
    let (mut suu, mut suv, mut svv, mut suuu, mut svvv, mut suvv, mut svuu) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (p, a) in points {
        let (u, v) = (p.x - mean.x, p.y - mean.y);
        suu += a * u * u;
        suv += a * u * v;
        svv += a * v * v;
        suuu += a * u * u * u;
        svvv += a * v * v * v;
        suvv += a * u * v * v;
        svuu += a * v * u * u;
    }
    let det = suu * svv - suv * suv;
    if det.abs() <= 1e-12 * (suu * svv).max(1e-300) {
        return None;
    }
    let (bu, bv) = (0.5 * (suuu + suvv), 0.5 * (svvv + svuu));
    let uc = (bu * svv - bv * suv) / det;
    let vc = (bv * suu - bu * suv) / det;
    Some(mean + DVec2::new(uc, vc)).filter(|c| c.is_finite())
}

/// Where every vertex of the mesh lies on web `web` (zero off it): along the axis and up
/// the profile, in metres — the exact unrolling of a cylindrical web (module doc, step 3),
/// the orthographic projection onto its mean plane of a doubly curved one.
fn web_chart(mesh: &Mesh, surface: &Faces, web: &Web) -> Vec<DVec2> {
    let mut chart = vec![DVec2::ZERO; mesh.positions.len()];
    let vertices = web_vertices(mesh, &web.faces);
    let d = web.axis;
    match web.kind {
        WebKind::Cylindrical => {
            let s = profile_lengths(mesh, surface, web, &vertices);
            for &v in &vertices {
                chart[v as usize] = DVec2::new(position(mesh, v).dot(d), s[&v]);
            }
        }
        WebKind::DoublyCurved => {
            let plane = ProjectionPlane::of(surface, web.faces.iter().copied(), d);
            for &v in &vertices {
                chart[v as usize] = plane.project(position(mesh, v));
            }
        }
    }
    chart
}

fn position(mesh: &Mesh, v: u32) -> DVec3 {
    mesh.positions[v as usize].as_dvec3()
}

/// The vertices of `faces`, sorted, once each.
fn web_vertices(mesh: &Mesh, faces: &[u32]) -> Vec<u32> {
    let mut v: Vec<u32> = faces
        .iter()
        .flat_map(|&t| {
            mesh.indices[3 * t as usize..3 * t as usize + 3]
                .iter()
                .copied()
        })
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The length up the profile of every vertex of a cylindrical web. Each edge's step is its
/// part along the profile's tangent at its middle (square to the axis and to the mean of its
/// ends' normals, or across a crease — a pointed vault's apex — to its own faces' normal): on
/// a cylinder an edge's chord lies along that tangent, so it keeps its length. The steps are
/// summed outwards from the vertex nearest the web's centroid (breadth first), then settled
/// by Gauss–Seidel sweeps of their least squares, so that no vertex keeps the error of the
/// one path that reached it first.
fn profile_lengths(mesh: &Mesh, surface: &Faces, web: &Web, vertices: &[u32]) -> HashMap<u32, f64> {
    let d = web.axis;
    let local: HashMap<u32, usize> = vertices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let n = vertices.len();
    // Vertex normals of the web alone (area-weighted) and its edges with their faces.
    let mut normal = vec![DVec3::ZERO; n];
    let mut edge_faces: HashMap<(usize, usize), DVec3> =
        HashMap::with_capacity(3 * web.faces.len());
    for &t in &web.faces {
        let t = t as usize;
        let nf = surface.normal[t] * surface.area[t];
        let tri = [0, 1, 2].map(|k| local[&mesh.indices[3 * t + k]]);
        for k in 0..3 {
            normal[tri[k]] += nf;
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if a != b {
                *edge_faces
                    .entry((a.min(b), a.max(b)))
                    .or_insert(DVec3::ZERO) += nf;
            }
        }
    }
    let seen = |n: DVec3| (n - d * n.dot(d)).normalize_or_zero();
    let at: Vec<DVec3> = vertices.iter().map(|&v| position(mesh, v)).collect();
    // Each edge's step from its lower to its higher end.
    let mut steps: Vec<(usize, usize, f64)> = edge_faces
        .iter()
        .map(|(&(a, b), &own)| {
            let (na, nb) = (seen(normal[a]), seen(normal[b]));
            let mean = if na.dot(nb) < CREASE_COS {
                seen(own)
            } else {
                na + nb
            };
            let tangent = d.cross(mean.normalize_or_zero());
            (a, b, (at[b] - at[a]).dot(tangent))
        })
        .collect();
    steps.sort_by_key(|e| (e.0, e.1));
    let mut around: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for &(a, b, step) in &steps {
        around[a].push((b, step));
        around[b].push((a, -step));
    }
    let centroid = at.iter().sum::<DVec3>() / n.max(1) as f64;
    let mut roots: Vec<usize> = (0..n).collect();
    roots.sort_by(|&a, &b| {
        at[a]
            .distance_squared(centroid)
            .total_cmp(&at[b].distance_squared(centroid))
            .then(a.cmp(&b))
    });
    let mut s = vec![f64::NAN; n];
    let mut queue = VecDeque::new();
    // Each connected part from its own root (a web is one part, but a hole may cut one off).
    for root in roots {
        if !s[root].is_nan() {
            continue;
        }
        s[root] = 0.0;
        queue.push_back(root);
        while let Some(a) = queue.pop_front() {
            for &(b, step) in &around[a] {
                if s[b].is_nan() {
                    s[b] = s[a] + step;
                    queue.push_back(b);
                }
            }
        }
    }
    for _ in 0..GAUSS_SEIDEL_SWEEPS {
        for v in 0..n {
            if around[v].is_empty() {
                continue;
            }
            let sum: f64 = around[v].iter().map(|&(u, step)| s[u] - step).sum();
            s[v] = sum / around[v].len() as f64;
        }
    }
    vertices.iter().copied().zip(s).collect()
}

/// Sweeps that settle the profile lengths ([`profile_lengths`]): each brings a vertex into
/// agreement with its ring, so the local disagreements of the first sum go within a few.
const GAUSS_SEIDEL_SWEEPS: usize = 30;

/// A plane to project a piece of surface onto: its mean normal, `x` the given direction laid
/// in it, `y = normal × x`, so that a face whose winding turns about the normal keeps it.
struct ProjectionPlane {
    origin: DVec3,
    x: DVec3,
    y: DVec3,
}

impl ProjectionPlane {
    fn of(surface: &Faces, faces: impl Iterator<Item = u32>, along: DVec3) -> Self {
        let (mut n, mut c, mut a) = (DVec3::ZERO, DVec3::ZERO, 0.0);
        for t in faces {
            let t = t as usize;
            n += surface.normal[t] * surface.area[t];
            c += surface.centroid[t] * surface.area[t];
            a += surface.area[t];
        }
        let normal = n.normalize_or(DVec3::NEG_Y);
        let mut x = (along - normal * along.dot(normal)).normalize_or_zero();
        if x == DVec3::ZERO {
            x = normal.any_orthonormal_vector();
        }
        ProjectionPlane {
            origin: c / a.max(1e-300),
            x,
            y: normal.cross(x),
        }
    }

    fn project(&self, p: DVec3) -> DVec2 {
        let q = p - self.origin;
        DVec2::new(q.dot(self.x), q.dot(self.y))
    }
}

/// A rectangle of a web's chart: where a zone's faces lie.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Cell {
    lo: DVec2,
    hi: DVec2,
}

impl Cell {
    /// The two halves of the cell across its longer side.
    fn halves(self) -> (Cell, Cell) {
        let size = self.hi - self.lo;
        let mid = 0.5 * (self.lo + self.hi);
        if size.x >= size.y {
            (
                Cell {
                    hi: DVec2::new(mid.x, self.hi.y),
                    ..self
                },
                Cell {
                    lo: DVec2::new(mid.x, self.lo.y),
                    ..self
                },
            )
        } else {
            (
                Cell {
                    hi: DVec2::new(self.hi.x, mid.y),
                    ..self
                },
                Cell {
                    lo: DVec2::new(self.lo.x, mid.y),
                    ..self
                },
            )
        }
    }

    fn holds(&self, p: DVec2, last: DVec2) -> bool {
        let upper = |v: f64, hi: f64, end: f64| v < hi || (hi >= end && v <= hi);
        p.x >= self.lo.x
            && p.y >= self.lo.y
            && upper(p.x, self.hi.x, last.x)
            && upper(p.y, self.hi.y, last.y)
    }
}

/// Where the centroid of face `t` lies on `chart`.
fn chart_at(mesh: &Mesh, chart: &[DVec2], t: u32) -> DVec2 {
    let i = &mesh.indices[3 * t as usize..3 * t as usize + 3];
    (chart[i[0] as usize] + chart[i[1] as usize] + chart[i[2] as usize]) / 3.0
}

/// The cell of a web's whole chart: the bounds of its faces' centroids.
fn chart_bounds(mesh: &Mesh, web: &Web, chart: &[DVec2]) -> Cell {
    let (lo, hi) = web.faces.iter().fold(
        (DVec2::splat(f64::MAX), DVec2::splat(f64::MIN)),
        |(lo, hi), &t| {
            let p = chart_at(mesh, chart, t);
            (lo.min(p), hi.max(p))
        },
    );
    Cell { lo, hi }
}

/// A zone to develop: its faces and where it lies in its web's chart.
struct ZoneCut {
    name: String,
    web: usize,
    column: usize,
    row: usize,
    faces: Vec<u32>,
    cell: Cell,
}

/// The zones of every web: the faces whose centroids lie in each of its cells, a face
/// narrower than `sliver_m` going with its widest neighbour. Empty cells make no zone. A
/// zone's row is the rank of its cell's bottom among the web's, its column the rank of its
/// left side among the cells of its row.
fn zones_of(
    mesh: &Mesh,
    surface: &Faces,
    edges: &EdgeFaces,
    webs: &[Web],
    charts: &[Vec<DVec2>],
    cells: &[Vec<Cell>],
    sliver_m: f64,
) -> Vec<ZoneCut> {
    let mut zones = Vec::new();
    for (w, web) in webs.iter().enumerate() {
        let chart = &charts[w];
        let whole = chart_bounds(mesh, web, chart);
        let list = &cells[w];
        let mut cell_of: HashMap<u32, usize> = HashMap::with_capacity(web.faces.len());
        for &t in &web.faces {
            let p = chart_at(mesh, chart, t);
            let k = list.iter().position(|c| c.holds(p, whole.hi)).unwrap_or(0);
            cell_of.insert(t, k);
        }
        for &t in &web.faces {
            let [a, b, c] = mesh.triangle(t as usize).map(|p| p.as_dvec3());
            let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
            if 2.0 * surface.area[t as usize] >= sliver_m * longest {
                continue;
            }
            let widest = edges
                .neighbours(mesh, t as usize)
                .filter(|g| cell_of.contains_key(g))
                .max_by(|x, y| {
                    surface.area[*x as usize]
                        .total_cmp(&surface.area[*y as usize])
                        .then(y.cmp(x))
                });
            if let Some(g) = widest {
                let k = cell_of[&g];
                cell_of.insert(t, k);
            }
        }
        let mut faces: Vec<Vec<u32>> = vec![Vec::new(); list.len()];
        for &t in &web.faces {
            faces[cell_of[&t]].push(t);
        }
        let mut bottoms: Vec<f64> = list.iter().map(|c| c.lo.y).collect();
        bottoms.sort_by(f64::total_cmp);
        bottoms.dedup();
        let mut order: Vec<usize> = (0..list.len()).collect();
        order.sort_by(|&a, &b| {
            (list[a].lo.y, list[a].lo.x)
                .partial_cmp(&(list[b].lo.y, list[b].lo.x))
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        for k in order {
            let cell = list[k];
            if faces[k].is_empty() {
                continue;
            }
            let row = bottoms.partition_point(|b| *b < cell.lo.y);
            let column = list
                .iter()
                .filter(|c| c.lo.y == cell.lo.y && c.lo.x < cell.lo.x)
                .count();
            let name = if list.len() == 1 {
                web.name.clone()
            } else {
                format!("{}-{}{}", web.name, fuse_letter(column), row + 1)
            };
            zones.push(ZoneCut {
                name,
                web: w,
                column,
                row,
                faces: std::mem::take(&mut faces[k]),
                cell,
            });
        }
    }
    zones
}

/// The collage's row of every zone: one per row of each web, in the webs' order.
fn tiers_of(zones: &[ZoneCut]) -> Vec<usize> {
    let mut keys: Vec<(usize, usize)> = zones.iter().map(|z| (z.web, z.row)).collect();
    keys.sort_unstable();
    keys.dedup();
    zones
        .iter()
        .map(|z| keys.binary_search(&(z.web, z.row)).unwrap_or(0))
        .collect()
}

/// One zone developed: unrolled where its web is cylindrical and that meets the budget,
/// else (or where it keeps the zone better) projected.
#[allow(clippy::too_many_arguments)]
fn develop_zone(
    mesh: &Mesh,
    surface: &Faces,
    edges: &EdgeFaces,
    web: &Web,
    chart: &[DVec2],
    zone: &ZoneCut,
    index: usize,
    tier: usize,
    zones: &[ZoneCut],
    zone_of: &[u32],
    resolution_m: f64,
    budget: &Budget,
) -> (Island, ZoneMethod) {
    let build = |method: ZoneMethod| {
        let (banded, local) = zone_mesh(mesh, &zone.faces);
        let plane: Vec<DVec2> = match method {
            ZoneMethod::Unrolled => local.iter().map(|&v| chart[v as usize]).collect(),
            ZoneMethod::Projected => projected(surface, web.axis, &zone.faces, &banded),
        };
        let island = island(
            surface,
            edges,
            zone,
            index,
            tier,
            zones,
            zone_of,
            banded,
            plane,
            resolution_m,
        );
        (island, method)
    };
    let score = |i: &Island| (i.check.inverted + i.check.crossings, i.lengths.worst_side());
    match web.kind {
        WebKind::Cylindrical => {
            let unrolled = build(ZoneMethod::Unrolled);
            if !budget.missed_by(&unrolled.0) {
                return unrolled;
            }
            let (faults, worst) = score(&unrolled.0);
            let projected = build(ZoneMethod::Projected);
            if score(&projected.0) < (faults, worst) {
                projected
            } else {
                unrolled
            }
        }
        WebKind::DoublyCurved => build(ZoneMethod::Projected),
    }
}

/// The band mesh of a zone's faces (one band, every piece a whole face) and, per vertex of
/// it, the welded mesh's vertex.
fn zone_mesh(mesh: &Mesh, faces: &[u32]) -> (BandMesh, Vec<u32>) {
    let mut out = BandMesh::default();
    let mut local = Vec::new();
    let mut index: HashMap<u32, u32> = HashMap::with_capacity(faces.len());
    let identity = [Vec3::X, Vec3::Y, Vec3::Z];
    for &t in faces {
        let tri = [0, 1, 2].map(|k| {
            let v = mesh.indices[3 * t as usize + k];
            *index.entry(v).or_insert_with(|| {
                out.keys.push(Key::Vertex(v));
                out.positions.push(position(mesh, v));
                local.push(v);
                local.len() as u32 - 1
            })
        });
        out.triangles.push(tri);
        out.band.push(0);
        out.parent.push(t);
        out.bary.push(identity);
    }
    (out, local)
}

/// The zone projected onto the plane of its mean normal, its axis along x, each vertex at its
/// true distance from the zone's middle, then stretched along x and y so that its edges keep
/// their lengths in least squares.
fn projected(surface: &Faces, axis: DVec3, faces: &[u32], banded: &BandMesh) -> Vec<DVec2> {
    let plane = ProjectionPlane::of(surface, faces.iter().copied(), axis);
    // About the vertex nearest the zone's centroid each vertex keeps its bearing in the plane
    // and its true (chord) distance: on a sphere's cap a quarter of the orthographic
    // projection's shortening.
    let centroid = plane.origin;
    let centre = (0..banded.positions.len())
        .min_by(|&a, &b| {
            banded.positions[a]
                .distance_squared(centroid)
                .total_cmp(&banded.positions[b].distance_squared(centroid))
        })
        .unwrap_or(0);
    let (c3, c2) = (
        banded.positions[centre],
        plane.project(banded.positions[centre]),
    );
    let flat: Vec<DVec2> = banded
        .positions
        .iter()
        .map(|p| {
            let q = plane.project(*p) - c2;
            let r = q.length();
            if r > 1e-12 {
                q * (p.distance(c3) / r)
            } else {
                q
            }
        })
        .collect();
    // |e|² ≈ a·x² + b·y² over the edges: a = sx², b = sy².
    let (mut xx, mut xy, mut yy, mut bx, mut by) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for t in &banded.triangles {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let e = flat[j] - flat[i];
            let l2 = banded.positions[j].distance_squared(banded.positions[i]);
            let (x2, y2) = (e.x * e.x, e.y * e.y);
            xx += x2 * x2;
            xy += x2 * y2;
            yy += y2 * y2;
            bx += x2 * l2;
            by += y2 * l2;
        }
    }
    let det = xx * yy - xy * xy;
    let (a, b) = if det.abs() > 1e-18 * (xx * yy).max(1e-300) {
        ((bx * yy - by * xy) / det, (by * xx - bx * xy) / det)
    } else {
        (1.0, 1.0)
    };
    // A stretch beyond 2 either way (or none found) is no true length: left as projected.
    let stretch = |v: f64| {
        if v.is_finite() {
            v.clamp(0.25, 4.0).sqrt()
        } else {
            1.0
        }
    };
    let scale = DVec2::new(stretch(a), stretch(b));
    flat.into_iter().map(|p| p * scale).collect()
}

/// A zone's island from its faces and their places in the plane: turned the right way up
/// (seen from inside), moved to the origin, its sides found against its neighbours.
#[allow(clippy::too_many_arguments)]
fn island(
    surface: &Faces,
    edges: &EdgeFaces,
    zone: &ZoneCut,
    index: usize,
    tier: usize,
    zones: &[ZoneCut],
    zone_of: &[u32],
    mut banded: BandMesh,
    mut plane: Vec<DVec2>,
    resolution_m: f64,
) -> Island {
    let normals: Vec<DVec3> = banded
        .parent
        .iter()
        .map(|&t| surface.normal[t as usize])
        .collect();
    // Turn the winding the normals' way, then see it from inside: from below, the side a
    // vault's faces are painted on (from the faces' own side on a wall).
    let signed: f64 = banded
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| plane[v as usize]);
            (b - a).perp_dot(c - a)
        })
        .sum();
    let mean = normals
        .iter()
        .zip(&banded.parent)
        .map(|(n, &t)| *n * surface.area[t as usize])
        .sum::<DVec3>()
        .normalize_or_zero();
    let from_above = mean.y > 0.3;
    if (signed < 0.0) != from_above {
        for p in &mut plane {
            p.x = -p.x;
        }
    }
    // Seen from the side the winding turns away from, each triangle is wound the other way,
    // and its fresco coordinates with it.
    if from_above {
        for (t, b) in banded.triangles.iter_mut().zip(&mut banded.bary) {
            t.swap(1, 2);
            b.swap(1, 2);
        }
    }
    let lo = plane.iter().fold(DVec2::splat(f64::MAX), |m, p| m.min(*p));
    for p in &mut plane {
        *p -= lo;
    }
    let facing: Vec<DVec3> = normals
        .iter()
        .map(|n| if from_above { -*n } else { *n })
        .collect();
    let across = |a: Key, b: Key| -> Across {
        let (Key::Vertex(u), Key::Vertex(v)) = (a, b) else {
            return Across::Section;
        };
        let Some(pair) = edges.0.get(&(u.min(v), u.max(v))) else {
            return Across::Section;
        };
        let other = pair
            .iter()
            .filter_map(|&t| zone_of.get(t as usize).filter(|&&k| k != u32::MAX))
            .map(|&k| k as usize)
            .find(|&k| k != index);
        match other {
            Some(k) if zones[k].web == zone.web && zones[k].row == zone.row => Across::SameTier,
            _ => Across::Section,
        }
    };
    let flat = Flat {
        mesh: banded,
        plane: plane.clone(),
        facing,
        stitching: Stitching {
            bands: 1,
            ..Default::default()
        },
        // A survey's subdivided TIN has slivers a millimetre wide and metres long along its
        // generators, which any unrolling turns over by a fraction of a millimetre.
        sliver_m: resolution_m,
    };
    let place = Place {
        frame: plane,
        // The collage orders a row by this key's distance before west (π): the columns.
        angle: PI - 1e-3 * (zone.column as f64 + 0.5),
    };
    finish(
        zone.name.clone(),
        Some(index),
        tier,
        flat,
        place,
        resolution_m,
        &across,
    )
}
