//! AMOP: the automatic multicentre orthographic projection of the Pisa study (§3.5), from a
//! segmented dome to a true-size planar development, zone by zone.
//!
//! Call [`develop`] with the dome's mesh, its [`Segmentation`] and [`DevelopOptions`]; every
//! zone becomes one [`Island`]: its part of the mesh cut out along its meridians and tier
//! levels ([`regions`]) and into horizontal bands ([`bands`]), each band
//! projected onto the plane of its own mean normal and the bands stitched upwards into one
//! island, meridian up, in metres ([`stitch`]); optionally the summit cap above a height is
//! developed in one piece by an azimuthal projection ([`cap`]). Each island carries its checks
//! and accuracy ([`quality`]): no triangle turned over, a boundary that does not cross itself,
//! the boundary lengths La, Las, Ld, Lds of the study's Table 1, and the distortion of every
//! edge and corner. [`sheets`] prints them as images, [`pdf`] as a vector print at true
//! scale, [`dxf`] as outlines for CAD, and [`files`] writes the report and the model; every island keeps, for each of its
//! vertices, the point of the dome it came from, so a point of the development and a point of
//! the dome can always be found from each other.
//!
//! Limits: a zone from a zone file without meridians follows the segmentation's mesh edges,
//! so its left and right sides step with the triangulation; a band that shares no vertex with
//! those below is placed through the plane below and counted in [`Stitching::unlinked`].

pub(crate) mod bands;
pub(crate) mod cap;
pub(crate) mod dxf;
pub(crate) mod files;
pub(crate) mod pdf;
pub(crate) mod quality;
pub(crate) mod regions;
pub(crate) mod sheets;
pub(crate) mod stitch;

pub use cap::CapProjection;
pub use dxf::{LAYERS, development_dxf};
pub use files::{DevelopmentFile, Outputs, corner_uvs, report_markdown, write_development};
pub use pdf::{
    OVERLAP_MM, PT_PER_MM, Paper, Tiling, TitleBlock, development_pdf, tile_name, zone_tiling,
};
pub use sheets::{
    Fresco, Layout, Print, collage_layout, drawing_to_px, px_to_drawing, render_image, write_sheet,
    zone_layout,
};
pub use stitch::Method;

use crate::dome::zones::{Segmentation, Zone, plan_angle};
use crate::geometry::incidence::Incidence;
use crate::geometry::mesh::{Mesh, MeshError};
use crate::progress::{Laps, Progress};
use bands::Key;
use bands::{BandMesh, Cuts, Piece, band_levels, slice};
use cap::develop_cap;
use glam::{DVec2, DVec3};
use quality::{
    Across, Distortion, Sides, boundary_crossings, boundary_loops, distortion, inverted,
    measure_window, side_lengths, side_window, signed_area,
};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicUsize, Ordering};
use stitch::{Stitching, develop_bands};

/// What the user asks of a development.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DevelopOptions {
    /// Height of the bands, metres; the segmentation's `band_m` when `None`.
    pub band_m: Option<f64>,
    /// The study's projection and merge, or Cupola's true-length one ([`stitch`]).
    #[serde(default)]
    pub method: Method,
    /// Develop the summit cap in one piece.
    pub cap: Option<CapOptions>,
}

impl Default for DevelopOptions {
    fn default() -> Self {
        DevelopOptions {
            band_m: None,
            method: Method::TrueLength,
            cap: None,
        }
    }
}

/// The summit cap: everything above `above_m` over the dome's lowest point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CapOptions {
    pub above_m: f64,
    pub projection: CapProjection,
}

/// Why a development gave no result.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DevelopError {
    #[error("cancelled")]
    Cancelled,
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// The segmentation was made for another mesh, or an option is out of range.
    #[error("{0}")]
    Input(String),
}

/// The boundary lengths of the study's Table 1, metres: the left side along the meridian (La
/// on the dome, Las in the development) and the bottom side along the section (Ld, Lds);
/// and the two sides the study left out, right (Lr, Lrs) and top (Lt, Lts).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Lengths {
    pub la: f64,
    pub las: f64,
    pub ld: f64,
    pub lds: f64,
    pub lr: f64,
    pub lrs: f64,
    pub lt: f64,
    pub lts: f64,
}

impl Lengths {
    /// Largest |on the dome − in the development| of the four sides, metres.
    pub fn worst_side(&self) -> f64 {
        [
            self.la - self.las,
            self.ld - self.lds,
            self.lr - self.lrs,
            self.lt - self.lts,
        ]
        .iter()
        .fold(0.0, |m, d| m.max(d.abs()))
    }
}

/// Whether the island lies flat without overlapping itself ([`quality`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Check {
    /// Triangles the development turned over or flattened to nothing.
    pub inverted: usize,
    /// Triangles already turned over on the dome (folds of the model), left as they are.
    pub folded_on_dome: usize,
    /// Pairs of boundary segments that cross.
    pub crossings: usize,
}

impl Check {
    /// Whether the development itself introduced no fault.
    pub fn is_clean(&self) -> bool {
        self.inverted == 0 && self.crossings == 0
    }
}

/// One zone (or the cap) developed.
#[derive(Clone, Debug)]
pub struct Island {
    /// The zone's name, or `CAP`.
    pub name: String,
    /// Index into the segmentation's zones; `None` for the cap.
    pub zone: Option<usize>,
    /// Tier of the zone (the cap: one above the last).
    pub tier: usize,
    /// Plan angle of the island's centre about the dome's axis, radians.
    pub angle: f64,
    /// The banded faces, in the dome's frame.
    pub mesh: BandMesh,
    /// The development of every vertex of `mesh`, metres, meridian up, from the origin.
    pub plane: Vec<DVec2>,
    /// Width and height of the development, metres.
    pub size_m: DVec2,
    pub stitching: Stitching,
    pub check: Check,
    /// Boundary loops (the outer one and any holes), as vertex chains.
    pub loops: Vec<Vec<u32>>,
    /// Sides of the outer boundary, as chains of vertices.
    pub sides: Sides,
    pub lengths: Lengths,
    pub distortion: Distortion,
    /// Area on the dome, m².
    pub area_m2: f64,
}

impl Island {
    /// The place in the development of a point of the dome on triangle `t` with barycentric
    /// coordinates `w`, and back.
    pub fn to_plane(&self, t: usize, w: DVec3) -> DVec2 {
        let [a, b, c] = self.mesh.triangles[t].map(|v| self.plane[v as usize]);
        a * w.x + b * w.y + c * w.z
    }

    pub fn to_dome(&self, t: usize, w: DVec3) -> DVec3 {
        let [a, b, c] = self.mesh.triangles[t].map(|v| self.mesh.positions[v as usize]);
        a * w.x + b * w.y + c * w.z
    }

    /// [`Development::plan_point`] within this island: how well it holds `p` (how far outside
    /// its best triangle, then how far off its plane), and the place.
    fn plan_point(&self, p: DVec3) -> Option<((f64, f64), DVec2)> {
        let (vertex, _) = self
            .mesh
            .positions
            .iter()
            .enumerate()
            .map(|(v, q)| (v, q.distance_squared(p)))
            .min_by(|a, b| a.1.total_cmp(&b.1))?;
        let touching = |vertices: &[u32]| -> Vec<usize> {
            (0..self.mesh.triangles.len())
                .filter(|&t| self.mesh.triangles[t].iter().any(|v| vertices.contains(v)))
                .collect()
        };
        let mut ring: Vec<u32> = touching(&[vertex as u32])
            .into_iter()
            .flat_map(|t| self.mesh.triangles[t])
            .collect();
        ring.sort_unstable();
        ring.dedup();
        let mut best: Option<((f64, f64), usize, DVec3)> = None;
        for t in touching(&ring) {
            let [a, b, c] = self.mesh.triangles[t].map(|v| self.mesh.positions[v as usize]);
            let Some(w) = barycentric_3d(a, b, c, p) else {
                continue;
            };
            let outside = (-w.min_element()).max(0.0);
            let off_plane = (p - (a * w.x + b * w.y + c * w.z)).length();
            let key = (if outside <= 1e-9 { 0.0 } else { outside }, off_plane);
            if best.is_none_or(|b| key < b.0) {
                let clamped = w.max(DVec3::ZERO);
                best = Some((key, t, clamped / clamped.element_sum()));
            }
        }
        best.map(|(key, t, w)| (key, self.to_plane(t, w)))
    }

    /// The triangle of the development under `p` (metres) and its barycentric coordinates.
    pub fn locate(&self, p: DVec2) -> Option<(usize, DVec3)> {
        self.mesh.triangles.iter().enumerate().find_map(|(t, tri)| {
            let [a, b, c] = tri.map(|v| self.plane[v as usize]);
            let w = barycentric(a, b, c, p)?;
            (w.min_element() >= -1e-9).then_some((t, w))
        })
    }
}

/// Barycentric coordinates of `p` in triangle `abc`; `None` when it has no area.
pub fn barycentric(a: DVec2, b: DVec2, c: DVec2, p: DVec2) -> Option<DVec3> {
    let area = (b - a).perp_dot(c - a);
    if area.abs() < 1e-18 {
        return None;
    }
    let w0 = (c - b).perp_dot(p - b) / area;
    let w1 = (a - c).perp_dot(p - c) / area;
    Some(DVec3::new(w0, w1, 1.0 - w0 - w1))
}

/// Barycentric coordinates of the foot of `p` on the plane of triangle `abc`; `None` when it
/// has no area.
fn barycentric_3d(a: DVec3, b: DVec3, c: DVec3, p: DVec3) -> Option<DVec3> {
    let (e1, e2, d) = (b - a, c - a, p - a);
    let (d11, d12, d22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
    let det = d11 * d22 - d12 * d12;
    if det.abs() <= 1e-24 {
        return None;
    }
    let (d1, d2) = (d.dot(e1), d.dot(e2));
    let v = (d22 * d1 - d12 * d2) / det;
    let w = (d11 * d2 - d12 * d1) / det;
    Some(DVec3::new(1.0 - v - w, v, w))
}

/// What kind of painted surface a development is of: the words its report and sheets use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Surface {
    /// A dome: zones are fuses of sectors in tiers, La runs up a meridian.
    #[default]
    Dome,
    /// A vault or another painted surface not closed round a vertical axis
    /// ([`crate::dome::vault`]): zones are pieces of its webs, La runs along the profile.
    Vault,
    /// A drum, cone or frustum ([`crate::dome::cone`]): one zone unrolled exactly, La along
    /// the generator where it is cut open.
    Developable,
}

impl Surface {
    /// The surface in the report's words.
    pub fn noun(self) -> &'static str {
        match self {
            Surface::Dome => "dome",
            Surface::Vault => "vault",
            Surface::Developable => "surface",
        }
    }
}

/// A finished development.
#[derive(Clone, Debug)]
pub struct Development {
    pub surface: Surface,
    pub options: DevelopOptions,
    pub band_m: f64,
    /// Heights of the band boundaries.
    pub levels: Vec<f64>,
    /// One island per zone, in the segmentation's order, then the cap.
    pub islands: Vec<Island>,
    /// Seconds each phase took.
    pub timings: Vec<(String, f64)>,
    /// What every zone was held to, where the development was made within a budget
    /// ([`crate::dome::budget::develop_within`]).
    pub budget: Option<Budget>,
    /// Why the summit cap asked for was developed in gores, where it was.
    pub cap_in_gores: Option<String>,
}

/// What a development within a budget holds every zone to ([`crate::dome::budget`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// The largest error of any of a zone's four sides, metres on the monument.
    pub side_m: f64,
    /// The largest change of an edge's length, measured at the drawing's resolution
    /// ([`quality::distortion`]), as a fraction (0.1 is 10 %).
    pub distortion: f64,
}

impl Budget {
    /// Whether a zone (or the cap) misses it: a side off by more, edges stretched or
    /// shrunk by more, or any overlap.
    pub fn missed_by(&self, island: &Island) -> bool {
        island.lengths.worst_side() > self.side_m
            || island.distortion.max_linear > self.distortion
            || island.check.inverted + island.check.crossings > 0
    }
}

impl Development {
    /// Distortion over every island together.
    pub fn distortion(&self) -> Distortion {
        let mut d = Distortion::default();
        let (mut sum_sq, mut a2, mut a3) = (0.0, 0.0, 0.0);
        for i in &self.islands {
            d.max_linear = d.max_linear.max(i.distortion.max_linear);
            d.max_angle_deg = d.max_angle_deg.max(i.distortion.max_angle_deg);
            sum_sq += i.distortion.rms_linear.powi(2) * i.distortion.edges as f64;
            d.edges += i.distortion.edges;
            a3 += i.area_m2;
            a2 += i.area_m2 * i.distortion.area_ratio;
        }
        if d.edges > 0 {
            d.rms_linear = (sum_sq / d.edges as f64).sqrt();
        }
        d.area_ratio = if a3 > 0.0 { a2 / a3 } else { 0.0 };
        d
    }

    /// Where a point of the dome (on or near its surface, in the mesh's frame) lies in the
    /// development: the island and the place in it. In every island the triangles within two
    /// rings of its vertex nearest the point are tried; the one that holds the point (nearest
    /// its plane among those), else the one it lies least outside of, carries it over. Islands
    /// share their boundary vertices on the dome, so each is tried.
    pub fn plan_point(&self, p: DVec3) -> Option<(usize, DVec2)> {
        let mut best: Option<((f64, f64), usize, DVec2)> = None;
        for (k, i) in self.islands.iter().enumerate() {
            if let Some((key, at)) = i.plan_point(p)
                && best.is_none_or(|b| key < b.0)
            {
                best = Some((key, k, at));
            }
        }
        best.map(|(_, k, at)| (k, at))
    }

    /// Largest error of any of the four sides of any zone (the cap left out), metres.
    pub fn worst_side_error(&self) -> f64 {
        self.islands
            .iter()
            .filter(|i| i.zone.is_some())
            .map(|i| i.lengths.worst_side())
            .fold(0.0, f64::max)
    }

    /// Largest |La − Las| and |Ld − Lds| over the zones (the cap left out), metres.
    pub fn worst_boundary_error(&self) -> f64 {
        self.islands
            .iter()
            .filter(|i| i.zone.is_some())
            .map(|i| {
                (i.lengths.la - i.lengths.las)
                    .abs()
                    .max((i.lengths.ld - i.lengths.lds).abs())
            })
            .fold(0.0, f64::max)
    }
}

/// Develops every zone of `seg`, made from `mesh`. Reports through `progress` and stops with
/// [`DevelopError::Cancelled`] soon after it is cancelled; nothing partial is returned.
pub fn develop(
    mesh: &Mesh,
    seg: &Segmentation,
    options: &DevelopOptions,
    progress: &Progress,
) -> Result<Development, DevelopError> {
    mesh.validate()?;
    if seg.zone_of_face.len() != mesh.triangle_count() {
        return Err(DevelopError::Input(format!(
            "the segmentation is of a mesh of {} triangles, this one has {}",
            seg.zone_of_face.len(),
            mesh.triangle_count()
        )));
    }
    progress.set(0.0);
    let (welded, _) = mesh.welded(1e-5);
    develop_welded(&welded, seg, options, None, progress).map(|r| r.development)
}

/// What a round of the budget's loop ([`crate::dome::budget`]) keeps for the next: its
/// zones' islands, the triangles each was cut from and where every vertex was cut from, so
/// that a zone the next round leaves as it was is taken back, not developed again. Kept only
/// where zones are cut out along their meridians and there is no summit cap.
pub(crate) struct LastRound {
    levels: Vec<f64>,
    placed: Vec<DVec3>,
    zones: std::collections::HashMap<ZoneKey, (Vec<u32>, Island)>,
}

/// A zone as one round and the next know it: its cell, its meridians, its name.
#[derive(PartialEq, Eq, Hash)]
struct ZoneKey {
    sector: usize,
    tier: usize,
    meridians: [u64; 2],
    name: String,
}

impl ZoneKey {
    fn of(zone: &Zone) -> Option<ZoneKey> {
        zone.meridians.map(|m| ZoneKey {
            sector: zone.sector,
            tier: zone.tier,
            meridians: m.map(f64::to_bits),
            name: zone.name.clone(),
        })
    }
}

/// A round's development by [`develop_welded`].
pub(crate) struct Developed {
    pub development: Development,
    /// What its zones were cut out by, where they were cut along their meridians and there
    /// is no cap.
    pub cutout: Option<Cutout>,
    /// How many of its zones were taken from the last round.
    pub taken: usize,
}

/// What [`develop_welded`] cut a round's zones out by, for [`LastRound::keep`].
pub(crate) struct Cutout {
    levels: Vec<f64>,
    placed: Vec<DVec3>,
    candidates: Vec<Vec<u32>>,
}

impl LastRound {
    /// The islands of `dev`, developed from `seg` as `cutout` says, of the zones `again`
    /// may see again, kept for the next round; `None` where there is none.
    pub(crate) fn keep(
        seg: &Segmentation,
        dev: Development,
        cutout: Cutout,
        again: impl Fn(&Zone) -> bool,
    ) -> Option<LastRound> {
        let mut candidates = cutout.candidates;
        let zones: std::collections::HashMap<_, _> = dev
            .islands
            .into_iter()
            .filter_map(|island| {
                let zone = seg.zones.get(island.zone?).filter(|z| again(z))?;
                let key = ZoneKey::of(zone)?;
                let triangles = std::mem::take(candidates.get_mut(island.zone?)?);
                Some((key, (triangles, island)))
            })
            .collect();
        (!zones.is_empty()).then_some(LastRound {
            levels: cutout.levels,
            placed: cutout.placed,
            zones,
        })
    }

    /// Zone `zone`'s island of the last round, where it was cut from the same triangles of
    /// `welded` at the same levels with every vertex cut from the same place: what this
    /// round would develop again, bit for bit (the island's keys name the last round's cuts).
    fn take(
        &mut self,
        zone: &Zone,
        candidates: &[u32],
        levels: &[f64],
        cuts: &Cuts,
        welded: &Mesh,
    ) -> Option<Island> {
        let key = ZoneKey::of(zone)?;
        let (kept, _) = self.zones.get(&key)?;
        let same = self.levels == levels
            && kept.as_slice() == candidates
            && candidates.iter().all(|&t| {
                (0..3).all(|k| {
                    let v = welded.indices[3 * t as usize + k];
                    self.placed.get(v as usize) == Some(&cuts.place(welded, v))
                })
            });
        if !same {
            return None;
        }
        self.zones.remove(&key).map(|(_, island)| island)
    }
}

/// [`develop`] on the welded mesh the segmentation read (the budget's loop develops each
/// round's zones from the one weld), its triangles in the same order; the zones the `last`
/// round developed as this one would are taken from it.
pub(crate) fn develop_welded(
    welded: &Mesh,
    seg: &Segmentation,
    options: &DevelopOptions,
    last: Option<LastRound>,
    progress: &Progress,
) -> Result<Developed, DevelopError> {
    let band_m = options.band_m.unwrap_or(seg.options.band_m);
    if !(band_m.is_finite() && band_m > 0.0) {
        return Err(DevelopError::Input(format!(
            "the band height must be a positive number, not {band_m}"
        )));
    }
    let mut laps = Laps::default();
    let lo = welded
        .positions
        .iter()
        .map(|p| p.y as f64)
        .fold(f64::MAX, f64::min);
    let cap_height = options.cap.map(|c| lo + c.above_m);
    // Zones are cut out along their meridians and tier levels where the segmentation kept
    // them ([`regions`]), along mesh edges where it did not.
    let exact = !seg.zones.is_empty() && seg.zones.iter().all(|z| z.meridians.is_some());
    let mut extra: Vec<f64> = cap_height.into_iter().collect();
    if exact && seg.tiers.len() > 2 {
        extra.extend_from_slice(&seg.tiers[1..seg.tiers.len() - 1]);
    }
    let levels = band_levels(welded, band_m, &extra);
    // The cap starts at the level nearest its height (a row, on a quad grid).
    let cap_band = cap_height.map(|h| {
        (0..levels.len())
            .min_by(|&a, &b| (levels[a] - h).abs().total_cmp(&(levels[b] - h).abs()))
            .unwrap_or(levels.len() - 1) as u32
    });
    let zoned = if exact {
        regions::zone_cuts(welded, seg, levels.clone())
    } else {
        None
    };
    let along_faces;
    let (cuts, by_zone): (&Cuts, &[Vec<u32>]) = match &zoned {
        Some(z) => (&z.cuts, &z.candidates),
        None => {
            let mut by_zone: Vec<Vec<u32>> = vec![Vec::new(); seg.zones.len()];
            for (t, &z) in seg.zone_of_face.iter().enumerate() {
                if let Some(list) = by_zone.get_mut(z as usize) {
                    list.push(t as u32);
                }
            }
            along_faces = (Cuts::levels(levels.clone()).for_mesh(welded), by_zone);
            (&along_faces.0, &along_faces.1)
        }
    };
    // Zones cut out along mesh edges are told their sides by the triangles round each edge.
    let incidence = std::sync::OnceLock::new();
    let mut last = last.filter(|_| zoned.is_some() && cap_band.is_none());
    let again: Vec<Option<Island>> = (0..seg.zones.len())
        .map(|z| {
            let last = last.as_mut()?;
            last.take(&seg.zones[z], &by_zone[z], &levels, cuts, welded)
        })
        .collect();
    let taken = again.iter().flatten().count();
    laps.lap("bands");
    let done = AtomicUsize::new(0);
    let count = seg.zones.len();
    // Per zone: its island, and its pieces above the cap's line.
    type ZoneDeveloped = Result<(Option<Island>, Vec<Piece>), DevelopError>;
    let results: Vec<ZoneDeveloped> = again
        .into_par_iter()
        .enumerate()
        .map(|(z, again)| {
            if progress.is_cancelled() {
                return Err(DevelopError::Cancelled);
            }
            let zone = &seg.zones[z];
            if let Some(island) = again {
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress.set(0.95 * d as f32 / count.max(1) as f32);
                let island = Island {
                    zone: Some(z),
                    ..island
                };
                return Ok((Some(island), Vec::new()));
            }
            let region = zoned.as_ref().map(|c| &c.regions[z]);
            let pieces = slice(welded, cuts, &by_zone[z], region);
            let (zone_pieces, cap_pieces): (Vec<Piece>, Vec<Piece>) = match cap_band {
                Some(b) => pieces.into_iter().partition(|p| p.band < b),
                None => (pieces, Vec::new()),
            };
            let island = (!zone_pieces.is_empty()).then(|| {
                let banded = BandMesh::gather(welded, cuts, &zone_pieces);
                let around = meridians(&banded, seg.centre);
                let (plane, planes, stitching) = develop_bands(&banded, &around, options.method);
                let facing = band_normals(&banded, &planes);
                let raw = Flat {
                    mesh: banded,
                    plane,
                    facing,
                    stitching,
                    sliver_m: if zoned.is_some() { CUT_SLIVER_M } else { 0.0 },
                };
                let across = |a: Key, b: Key| match &zoned {
                    Some(c) => across_cut(welded, &c.cuts, c.sides[z], a, b),
                    None => {
                        let incidence = incidence.get_or_init(|| Incidence::new(welded));
                        across(welded, incidence, seg, z, a, b)
                    }
                };
                let place = dome_place(&raw.mesh, seg.centre);
                finish(
                    zone.name.clone(),
                    Some(z),
                    zone.tier,
                    raw,
                    place,
                    seg.options.tolerance_m(),
                    &across,
                )
            });
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress.set(0.95 * d as f32 / count.max(1) as f32);
            Ok((island, cap_pieces))
        })
        .collect();
    let mut islands = Vec::with_capacity(count + 1);
    let mut cap_pieces = Vec::new();
    for r in results {
        let (island, pieces) = r?;
        islands.extend(island);
        cap_pieces.extend(pieces);
    }
    laps.lap("zones");
    if let (Some(cap), false) = (options.cap, cap_pieces.is_empty()) {
        let banded = BandMesh::gather(welded, cuts, &cap_pieces);
        let (plane, at) = develop_cap(&banded, cap.projection)
            .map_err(|e| DevelopError::Input(format!("the summit cap: {e}")))?;
        let tier = seg.tiers.len().saturating_sub(1);
        let stitching = Stitching {
            bands: 1,
            ..Default::default()
        };
        let raw = Flat {
            facing: vec![at.normal; banded.triangles.len()],
            mesh: banded,
            plane,
            stitching,
            sliver_m: 0.0,
        };
        let across = |_: Key, _: Key| Across::Section;
        let at = seg.options.tolerance_m();
        let place = dome_place(&raw.mesh, seg.centre);
        islands.push(finish("CAP".into(), None, tier, raw, place, at, &across));
        laps.lap("cap");
    }
    if progress.is_cancelled() {
        return Err(DevelopError::Cancelled);
    }
    progress.set(1.0);
    let cutout = match (zoned, cap_band) {
        (Some(z), None) => Some(Cutout {
            levels: levels.clone(),
            placed: z.cuts.into_placed(),
            candidates: z.candidates,
        }),
        _ => None,
    };
    let development = Development {
        surface: Surface::Dome,
        options: options.clone(),
        band_m,
        levels,
        islands,
        timings: laps.timings,
        budget: None,
        cap_in_gores: None,
    };
    Ok(Developed {
        development,
        cutout,
        taken,
    })
}

/// Plan angle of the area centroid of a band mesh about `centre`.
fn mesh_angle(mesh: &BandMesh, centre: DVec2) -> f64 {
    let (mut area, mut centroid) = (0.0, DVec3::ZERO);
    for t in &mesh.triangles {
        let p = t.map(|v| mesh.positions[v as usize]);
        let a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        area += a;
        centroid += (p[0] + p[1] + p[2]) / 3.0 * a;
    }
    if area > 0.0 {
        plan_angle(centroid / area, centre)
    } else {
        0.0
    }
}

/// The meridian of every vertex: its plan angle about `centre`, unwrapped about the mesh's
/// own so that a zone across west (±π) gets no jump.
fn meridians(mesh: &BandMesh, centre: DVec2) -> Vec<f64> {
    let angle = mesh_angle(mesh, centre);
    mesh.positions
        .iter()
        .map(|p| angle + wrap_pi(plan_angle(*p, centre) - angle))
        .collect()
}

/// Angle into [−π, π).
fn wrap_pi(a: f64) -> f64 {
    (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
}

/// The normal each triangle's band was projected along.
fn band_normals(mesh: &BandMesh, planes: &[(u32, stitch::Plane)]) -> Vec<DVec3> {
    mesh.band
        .iter()
        .map(|b| {
            planes
                .binary_search_by_key(b, |p| p.0)
                .map(|i| planes[i].1.normal)
                .unwrap_or(DVec3::ZERO)
        })
        .collect()
}

/// A developed island before its checks: the banded mesh, where each vertex went, the
/// normal each triangle was seen along, and how the stitching went.
pub(crate) struct Flat {
    pub mesh: BandMesh,
    pub plane: Vec<DVec2>,
    pub facing: Vec<DVec3>,
    pub stitching: Stitching,
    /// Triangles narrower than this on the surface (the drawing's resolution), turned over by
    /// less, count with the model's own folds ([`quality::inverted`]), and boundaries that
    /// cross by less only touch ([`quality::boundary_crossings`]); 0 counts every one.
    pub sliver_m: f64,
}

/// Where each vertex of an island lies on the surface (the frame its sides are found in)
/// and the island's place in the collage.
pub(crate) struct Place {
    /// Per vertex: for a dome its place around (clockwise seen from above, to the right seen
    /// from inside) and its height.
    pub frame: Vec<DVec2>,
    /// The collage's order key within a tier: a dome's plan angle of the island's centre.
    pub angle: f64,
}

/// The place of a dome's island about the dome's plan centre.
fn dome_place(mesh: &BandMesh, centre: DVec2) -> Place {
    Place {
        frame: meridians(mesh, centre)
            .iter()
            .zip(&mesh.positions)
            .map(|(a, p)| DVec2::new(-a, p.y))
            .collect(),
        angle: mesh_angle(mesh, centre),
    }
}

/// What lies across the boundary edge of zone `zone` between the band mesh's vertices `a`
/// and `b`: the face on the other side of the input edge it runs along, or nothing.
fn across(
    welded: &Mesh,
    incidence: &Incidence,
    seg: &Segmentation,
    zone: usize,
    a: Key,
    b: Key,
) -> Across {
    let edge = match (a, b) {
        (Key::Vertex(u), Key::Vertex(v)) => Some((u, v)),
        (Key::Vertex(u), Key::Cut(p, q, _)) | (Key::Cut(p, q, _), Key::Vertex(u)) => {
            (u == p || u == q).then_some((p, q))
        }
        (Key::Cut(p, q, _), Key::Cut(r, s, _)) => (p == r && q == s).then_some((p, q)),
        (Key::Inner(..), _) | (_, Key::Inner(..)) => None,
    };
    // An edge across a face runs along a band's level: the summit cap's line.
    let Some((u, v)) = edge else {
        return Across::Section;
    };
    let tier = seg.zones.get(zone).map(|z| z.tier);
    let other = incidence.of(u as usize).find(|&t| {
        let corners = &welded.indices[3 * t as usize..3 * t as usize + 3];
        corners.contains(&v) && seg.zone_of_face.get(t as usize) != Some(&(zone as u32))
    });
    match other.and_then(|t| seg.zone_of_face.get(t as usize)) {
        Some(&z) if seg.zones.get(z as usize).map(|z| z.tier) == tier => Across::SameTier,
        _ => Across::Section,
    }
}

/// Where a level and a meridian cross next to an edge of the mesh, cutting leaves pieces a
/// few micrometres wide that rounding may turn over: they overlap their neighbours by less
/// than their width, so a piece narrower than this, metres, counts as a sliver of the model
/// ([`Flat::sliver_m`]), not as a fault of the development.
const CUT_SLIVER_M: f64 = quality::SLIVER_WIDTH_M;

/// What lies across the boundary edge between the band mesh's vertices `a` and `b` of a
/// zone cut out between meridians `sides` ([`regions`]): another zone of its tier where both
/// lie on one of them, else a section (a level, the rim, a hole's edge).
fn across_cut(welded: &Mesh, cuts: &Cuts, sides: [u32; 2], a: Key, b: Key) -> Across {
    let vertex_on = |cut: u32, v: u32| cuts.distance(cut, welded, v) == 0.0;
    // A cut point on an edge that lies in the meridian (both its ends moved onto it) is on
    // it too.
    let on = |cut: u32, key: Key| match key {
        Key::Vertex(v) => vertex_on(cut, v),
        Key::Cut(u, v, c) => c == cut || (vertex_on(cut, u) && vertex_on(cut, v)),
        Key::Inner(_, p, q) => p == cut || q == cut,
    };
    let meridian = sides
        .into_iter()
        .any(|m| m != bands::NO_CUT && on(m, a) && on(m, b));
    if meridian {
        Across::SameTier
    } else {
        Across::Section
    }
}

/// An island from its developed bands: its checks, sides, lengths and distortion.
pub(crate) fn finish(
    name: String,
    zone: Option<usize>,
    tier: usize,
    flat: Flat,
    place: Place,
    resolution_m: f64,
    across: &dyn Fn(Key, Key) -> Across,
) -> Island {
    let Flat {
        mesh,
        plane,
        facing,
        stitching,
        sliver_m,
    } = flat;
    let loops = boundary_loops(&mesh.triangles);
    // Loops by the area they enclose, largest first: the outer boundary, then holes (which
    // wind the other way, so by magnitude).
    let mut by_area: Vec<(f64, &Vec<u32>)> = loops
        .iter()
        .map(|l| {
            let pts: Vec<DVec2> = l.iter().map(|&v| plane[v as usize]).collect();
            (signed_area(&pts), l)
        })
        .collect();
    by_area.sort_by(|a, b| b.0.abs().total_cmp(&a.0.abs()));
    let outer = by_area
        .iter()
        .find(|(a, _)| *a > 0.0)
        .map(|(_, l)| (*l).clone())
        .unwrap_or_default();
    let (folded_on_dome, turned) = inverted(
        &mesh.positions,
        &plane,
        &mesh.triangles,
        |t| facing[t],
        sliver_m,
    );
    let check = Check {
        inverted: turned,
        folded_on_dome,
        crossings: boundary_crossings(&plane, &loops, sliver_m),
    };
    let Place { frame, angle } = place;
    let sides = if zone.is_some() {
        Sides::of_zone(&frame, &outer, |a, b| {
            across(mesh.keys[a as usize], mesh.keys[b as usize])
        })
    } else {
        // The cap has no meridian sides: its outer circle stands for Ld, its eye for La.
        let closed = |l: &Vec<u32>| l.iter().chain(l.first()).copied().collect::<Vec<u32>>();
        let eye = by_area
            .iter()
            .find(|(a, l)| *a < 0.0 && **l != outer)
            .map(|(_, l)| closed(l))
            .unwrap_or_default();
        Sides {
            bottom: closed(&outer),
            left: eye,
            ..Default::default()
        }
    };
    // Each side measured at the drawing's resolution, so that scan noise across it does not
    // count as length ([`side_lengths`]).
    let measure = |chain: &[u32]| {
        let on_dome: Vec<DVec3> = chain.iter().map(|&v| mesh.positions[v as usize]).collect();
        let in_plane: Vec<DVec2> = chain.iter().map(|&v| plane[v as usize]).collect();
        side_lengths(&on_dome, &in_plane, side_window(&on_dome, resolution_m))
    };
    let ((la, las), (ld, lds)) = (measure(&sides.left), measure(&sides.bottom));
    let ((lr, lrs), (lt, lts)) = (measure(&sides.right), measure(&sides.top));
    let lengths = Lengths {
        la,
        las,
        ld,
        lds,
        lr,
        lrs,
        lt,
        lts,
    };
    // At the scale the sides are measured at, for the same reason.
    let distortion = distortion(
        &mesh.positions,
        &plane,
        &mesh.triangles,
        measure_window(resolution_m),
    );
    let area = mesh
        .triangles
        .iter()
        .map(|t| {
            let p = t.map(|v| mesh.positions[v as usize]);
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
        })
        .sum();
    let size_m = plane.iter().fold(DVec2::ZERO, |m, p| m.max(*p));
    Island {
        name,
        zone,
        tier,
        angle,
        mesh,
        plane,
        size_m,
        stitching,
        check,
        loops,
        sides,
        lengths,
        distortion,
        area_m2: area,
    }
}
