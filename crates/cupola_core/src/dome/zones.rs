//! Zones of a dome fit for a drawing scale: the segmentation of the Pisa study (§3.4), from
//! a mesh to named zones.
//!
//! Call [`segment_dome`] with the mesh of the intrados and [`SegmentOptions`] (above all the
//! scale 1:N); the [`Segmentation`] it returns holds the main sectors, the tiers, every
//! [`Zone`] with its predicted error and boundary loops, and the zone of every triangle of
//! the input mesh. [`crate::dome::report`] writes it out. The segmentation runs, in order:
//! 1. curvature, with the estimator and smoothing chosen from the mesh
//!    ([`CurvatureOptions::for_mesh`]) unless the caller fixes them;
//! 2. the horizontal cut(s) where the area-weighted Gaussian curvature changes sign
//!    ([`sign_change_heights`]), which split the dome into tiers;
//! 3. the main sectors from the contours' plan curvature ([`main_sectors`]), each of a kind:
//!    joint, lower or higher curvature;
//! 4. the division of every sector × tier cell into fuses of equal contour arc length, as few
//!    as keep every fuse within the tolerance of the drawing scale: `0.2 mm × N` at 1:N;
//! 5. the zone of every triangle, each zone's boundary along mesh edges, and the meridians
//!    it runs between.
//!
//! The error of a fuse is predicted with the study's equation (3), `Δ = R·sin α·(1 − cos α)`,
//! for an orthographic projection onto the plane of a mean normal. AMOP projects each band
//! of a zone (a horizontal slab `band_m` high) onto the plane of the band's own mean normal,
//! so the prediction is made band by band: across the band, a least-squares fit over all its
//! faces of how their normals turn with their place gives the radius R of the section and the
//! tangent point ([`band_section`]); the farthest face from the tangent point gives α by
//! eq. (1), `w = R·sin α`, and eq. (3) the loss Δ. Along the meridian the band's own height
//! bounds α the same way; the two are added. A zone's Δ max is that of its worst band, its R
//! the largest of its bands' radii.
//!
//! Limits: Y is up and the dome is star-shaped in plan about the centre of its lowest
//! contour (each ray from the centre meets each contour once), as a dome on an oval or
//! polygonal drum is. A cell that needs more than [`SegmentOptions::max_fuses`] fuses fails
//! the whole segmentation. A zone's faces follow mesh edges, so their boundaries step with
//! the triangulation; its [`Zone::meridians`] do not, and the development cuts the mesh
//! along them ([`crate::dome::development`]).

use crate::dome::contour::{Contour, Polyline, contours, plan, plan_curvature};
use crate::dome::curvature::{
    Curvature, CurvatureOptions, IRREGULAR_VALENCE, MeshCharacter, curvature, mesh_character,
    sign_change_heights,
};
use crate::dome::sectors::{SectorCut, kinds, main_sectors};
use crate::geometry::boundary::chain_loops;
use crate::geometry::incidence::{Incidence, rotated};
use crate::geometry::mesh::{Mesh, MeshError};
use crate::progress::Progress;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// What the user asks of a segmentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentOptions {
    /// The drawing scale's denominator N (1:N).
    pub scale: f64,
    /// Graphic tolerance on paper, millimetres (0.2 mm: a fine pen line).
    pub graphic_tolerance_mm: f64,
    /// Height of AMOP's bands, metres.
    pub band_m: f64,
    /// Spacing of the contours read for the main sectors, metres.
    pub contour_spacing_m: f64,
    /// Curvature estimator and smoothing; chosen from the mesh when `None`.
    pub curvature: Option<CurvatureOptions>,
    /// Most fuses in one sector × tier cell.
    pub max_fuses: usize,
    /// Also fit the principal directions, to show them; the zones do not need them.
    #[serde(default)]
    pub directions: bool,
    /// Cells to divide into at least so many fuses: what a measured development asked for
    /// where the prediction fell short ([`crate::dome::budget`]).
    #[serde(default)]
    pub fuses_at_least: Vec<CellFuses>,
}

/// At least `fuses` fuses in the cell of sector `sector` (from 0) and tier `tier`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellFuses {
    pub sector: usize,
    pub tier: usize,
    pub fuses: usize,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        SegmentOptions {
            scale: 100.0,
            graphic_tolerance_mm: 0.2,
            band_m: 0.25,
            contour_spacing_m: 1.0,
            curvature: None,
            max_fuses: 64,
            directions: false,
            fuses_at_least: Vec::new(),
        }
    }
}

impl SegmentOptions {
    /// The tolerance on the monument, metres: `graphic tolerance × N`.
    pub fn tolerance_m(&self) -> f64 {
        self.graphic_tolerance_mm * 1e-3 * self.scale
    }

    fn check(&self) -> Result<(), String> {
        let positive = |v: f64, what: &str| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!("{what} must be a positive number, not {v}"))
            }
        };
        positive(self.scale, "the scale")?;
        positive(self.graphic_tolerance_mm, "the graphic tolerance")?;
        positive(self.band_m, "the band height")?;
        positive(self.contour_spacing_m, "the contour spacing")?;
        if self.max_fuses == 0 {
            return Err("at least one fuse per sector is needed".into());
        }
        Ok(())
    }
}

/// The three kinds of main sector the study reads in the contours.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SectorKind {
    /// Contours close to straight lines.
    Joint,
    LowerCurvature,
    HigherCurvature,
}

/// A main sector: the plan angles (from east, anticlockwise, radians) it runs between.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sector {
    pub kind: SectorKind,
    pub from_angle: f64,
    pub to_angle: f64,
}

/// One zone: a fuse of a sector within a tier.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Zone {
    /// `S<sector>-<fuse letter><tier>`, e.g. `S2-B1`: sector 2, its second fuse, lowest tier.
    pub name: String,
    pub sector: usize,
    pub tier: usize,
    pub fuse: usize,
    pub faces: usize,
    pub area_m2: f64,
    /// Section radius at the point that governs Δ, metres (infinite where flat).
    pub radius_m: f64,
    /// Largest deviation of a normal from its band's projection normal, degrees.
    pub alpha_max_deg: f64,
    /// Predicted largest projection error, millimetres.
    pub delta_max_mm: f64,
    /// Where to write the zone's name: the centre of its face nearest its centroid.
    pub label_at: DVec3,
    /// Boundary loops along mesh edges, in the mesh's frame.
    pub boundary: Vec<Vec<DVec3>>,
    /// The plan angles (radians from east, anticlockwise, about [`Segmentation::centre`])
    /// of the meridians the zone runs between, the second the greater: its fuse's cuts.
    /// The development cuts the mesh along them, so a zone's sides are meridians whatever
    /// the triangulation. Equal but for a turn where the zone rings its tier; `None` in zone
    /// files written before they were kept (their zones are developed along mesh edges).
    #[serde(default)]
    pub meridians: Option<[f64; 2]>,
}

/// `zone_of_face` as runs of equal zones, `[(zone, count), …]`, in the zone file.
pub mod face_runs {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(zones: &[u32], s: S) -> Result<S::Ok, S::Error> {
        let mut runs: Vec<(u32, u32)> = Vec::new();
        for &z in zones {
            match runs.last_mut() {
                Some((zone, count)) if *zone == z && *count < u32::MAX => *count += 1,
                _ => runs.push((z, 1)),
            }
        }
        runs.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<u32>, D::Error> {
        let runs = Vec::<(u32, u32)>::deserialize(d)?;
        let total: u64 = runs.iter().map(|r| r.1 as u64).sum();
        // A corrupt count must not ask for more memory than any mesh could need.
        if total > u32::MAX as u64 {
            return Err(serde::de::Error::custom(format!(
                "zone runs cover {total} triangles, more than a mesh can hold"
            )));
        }
        let mut zones = Vec::with_capacity(total as usize);
        for (zone, count) in runs {
            zones.extend(std::iter::repeat_n(zone, count as usize));
        }
        Ok(zones)
    }
}

/// A finished segmentation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Segmentation {
    pub options: SegmentOptions,
    /// The options the curvature was computed with, and what they were chosen from.
    pub curvature_options: CurvatureOptions,
    pub mesh_character: MeshCharacter,
    pub tolerance_mm: f64,
    /// Plan centre (east, north in the local frame: x, −z).
    pub centre: DVec2,
    /// Heights (local y) of the contours where the Gaussian curvature changes sign.
    pub sign_change_heights: Vec<f64>,
    /// Heights of the tier boundaries: the mesh's lowest y, the sign changes, its highest y.
    pub tiers: Vec<f64>,
    pub sectors: Vec<Sector>,
    pub zones: Vec<Zone>,
    /// Zone of every triangle of the input mesh. The zone file holds it as runs
    /// `(zone, triangles)` in triangle order ([`face_runs`]): meshes list neighbouring
    /// triangles together, so a dome of millions of triangles takes some thousands of runs,
    /// not millions of numbers.
    #[serde(with = "face_runs")]
    pub zone_of_face: Vec<u32>,
    /// Curvature per vertex of the input mesh (not written to the zone file).
    #[serde(skip)]
    pub curvature: Curvature,
    /// Contours every `contour_spacing_m` (not written to the zone file).
    #[serde(skip)]
    pub contours: Vec<Contour>,
    /// The contours where the Gaussian curvature changes sign (not written to the zone file).
    #[serde(skip)]
    pub sign_change_lines: Vec<Polyline>,
    /// Seconds each phase took (not written to the zone file).
    #[serde(skip)]
    pub timings: Vec<(String, f64)>,
}

/// Why a segmentation gave no result.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SegmentError {
    /// Cancelled through its [`Progress`]; nothing partial is kept.
    #[error("cancelled")]
    Cancelled,
    /// The mesh cannot be read as a surface.
    #[error(transparent)]
    Mesh(#[from] MeshError),
    /// An option is out of range.
    #[error("{0}")]
    Options(String),
    /// The surface is no dome this analysis can read (too low, no contours, …).
    #[error("{0}")]
    NotADome(String),
}

/// `Δ = R·sin α·(1 − cos α)`: the study's equation (3).
pub fn projection_error(radius_m: f64, alpha: f64) -> f64 {
    radius_m * alpha.sin() * (1.0 - alpha.cos())
}

/// Segments `mesh` (a dome's intrados, Y up) into zones. Reports through `progress` and stops
/// with [`SegmentError::Cancelled`] soon after it is cancelled.
pub fn segment_dome(
    mesh: &Mesh,
    options: &SegmentOptions,
    progress: &Progress,
) -> Result<Segmentation, SegmentError> {
    let analysis = analyse(mesh, options, progress)?;
    segment_analysed(&analysis, options, progress)
}

/// What a segmentation reads from the mesh before it divides the cells into fuses: its
/// curvature, contours, sectors, tiers and cells. It depends on the options but for the
/// fuses asked of each cell ([`SegmentOptions::fuses_at_least`]), so a development within a
/// budget reads it once for all its rounds ([`crate::dome::budget::develop_within`]).
pub(crate) struct Analysis {
    welded: Mesh,
    map: Vec<u32>,
    curvature_options: CurvatureOptions,
    character: MeshCharacter,
    k: Curvature,
    signs: Vec<f64>,
    sign_change_lines: Vec<Polyline>,
    contours: Vec<Contour>,
    centre: DVec2,
    sectors: Vec<Sector>,
    tiers: Vec<f64>,
    faces: Vec<FaceSample>,
    params: Vec<ArcParam>,
    cells: Cells,
    /// The seconds each phase took.
    timings: Vec<(String, f64)>,
}

impl Analysis {
    /// The mesh as it was read: coincident vertices welded, triangles in the input's order.
    pub(crate) fn welded(&self) -> &Mesh {
        &self.welded
    }
}

/// The first phases of [`segment_dome`], to 0.55 of `progress`.
pub(crate) fn analyse(
    mesh: &Mesh,
    options: &SegmentOptions,
    progress: &Progress,
) -> Result<Analysis, SegmentError> {
    check_input(mesh, options)?;
    let mut phases = Phases::new(progress);
    phases.step(0.0)?;
    // Curvature and contours need shared vertices; seams and split normals are welded.
    let (welded, map) = mesh.welded(1e-5);
    phases.lap("weld");
    let (curvature_options, character) = choose_curvature(&welded, options)?;
    let (lo, hi) = height_range(&welded, options.band_m)?;
    phases.end("read the mesh", 0.05)?;
    let k = curvature(&welded, &curvature_options)?;
    phases.end("curvature", 0.4)?;
    let signs = sign_changes(&welded, &k, lo, hi);
    let sign_change_lines = sign_change_contours(&welded, &signs, lo, hi);
    phases.end("sign change", 0.45)?;
    let spacing = options.contour_spacing_m;
    let contours = contours(&welded, lo + 0.5 * spacing, spacing);
    let lowest = lowest_section(&contours)?;
    let centre = plan_centroid(&lowest.points);
    let window = plan_window(&curvature_options, &character);
    let cuts = sector_cuts(&welded, &signs, lo, hi, spacing, window);
    phases.end("contours and main sectors", 0.5)?;
    let sectors = sectors_from_cuts(&cuts, lowest, centre, window);
    let tiers = tier_heights(lo, &signs, hi);
    let faces = face_samples(&welded, centre, lo, options.band_m);
    phases.lap("face samples");
    let params = tier_params(&welded, &tiers, lowest, centre);
    let cells = faces_by_cell(&faces, &sectors, &tiers, &params);
    phases.end("cells", 0.55)?;
    Ok(Analysis {
        welded,
        map,
        curvature_options,
        character,
        k,
        signs,
        sign_change_lines,
        contours,
        centre,
        sectors,
        tiers,
        faces,
        params,
        cells,
        timings: phases.timings,
    })
}

/// The last phases of [`segment_dome`] on what [`analyse`] read, from 0.55 of `progress`:
/// the cells divided into fuses as `options` asks, the zones and their boundaries.
pub(crate) fn segment_analysed(
    analysis: &Analysis,
    options: &SegmentOptions,
    progress: &Progress,
) -> Result<Segmentation, SegmentError> {
    let mut phases = Phases::new(progress);
    phases.timings = analysis.timings.clone();
    phases.step(0.55)?;
    let Analysis {
        welded,
        map,
        faces,
        cells,
        ..
    } = analysis;
    let tolerance = options.tolerance_m();
    let fuses = divide_cells(faces, cells, options, tolerance, progress);
    let (mut zones, mut zone_of_face) = zones_of_fuses(analysis, fuses)?;
    phases.step(0.9)?;
    // Degenerate triangles (no area) join the zone of a neighbour, or the first zone.
    fill_unassigned(welded, &mut zone_of_face);
    phases.end("zones", 0.92)?;
    attach_boundaries(welded, &zone_of_face, &mut zones);
    let mut sectors = analysis.sectors.clone();
    wrap_angles(&mut sectors);
    let curvature = unwelded(&analysis.k, map);
    phases.end("boundaries", 1.0)?;
    Ok(Segmentation {
        timings: phases.timings,
        options: options.clone(),
        curvature_options: analysis.curvature_options,
        mesh_character: analysis.character,
        tolerance_mm: tolerance * 1e3,
        centre: analysis.centre,
        sign_change_heights: analysis.signs.clone(),
        tiers: analysis.tiers.clone(),
        sectors,
        zones,
        zone_of_face,
        curvature,
        contours: analysis.contours.clone(),
        sign_change_lines: analysis.sign_change_lines.clone(),
    })
}

/// A segmentation's progress steps, which are its cancellation points, and the time each
/// phase takes.
struct Phases<'a> {
    progress: &'a Progress,
    timings: Vec<(String, f64)>,
    clock: Instant,
}

impl<'a> Phases<'a> {
    fn new(progress: &'a Progress) -> Self {
        Phases {
            progress,
            timings: Vec::new(),
            clock: Instant::now(),
        }
    }

    /// Reports `fraction` done; fails once the segmentation is cancelled.
    fn step(&self, fraction: f32) -> Result<(), SegmentError> {
        self.progress.set(fraction);
        if self.progress.is_cancelled() {
            Err(SegmentError::Cancelled)
        } else {
            Ok(())
        }
    }

    /// Records the time since the last lap as phase `what`.
    fn lap(&mut self, what: &str) {
        self.timings
            .push((what.to_owned(), self.clock.elapsed().as_secs_f64()));
        self.clock = Instant::now();
    }

    /// Ends phase `what`, then reports `fraction` done.
    fn end(&mut self, what: &str, fraction: f32) -> Result<(), SegmentError> {
        self.lap(what);
        self.step(fraction)
    }
}

/// Fails on options out of range, a mesh that is no surface, or no triangles.
fn check_input(mesh: &Mesh, options: &SegmentOptions) -> Result<(), SegmentError> {
    options.check().map_err(SegmentError::Options)?;
    mesh.validate()?;
    if mesh.triangle_count() == 0 {
        return Err(SegmentError::NotADome("the mesh has no triangles".into()));
    }
    Ok(())
}

/// The curvature's options (the caller's, or chosen from the mesh) and the mesh's character.
fn choose_curvature(
    mesh: &Mesh,
    options: &SegmentOptions,
) -> Result<(CurvatureOptions, MeshCharacter), SegmentError> {
    let (mut curvature_options, character) = match options.curvature {
        Some(c) => (c, mesh_character(mesh)?),
        None => CurvatureOptions::for_mesh(mesh)?,
    };
    // The zones need no principal directions, and fitting them is costly: only on request.
    curvature_options.directions = options.directions;
    Ok((curvature_options, character))
}

/// Lowest and highest y of the mesh. Fails when it is too low for four bands.
fn height_range(mesh: &Mesh, band_m: f64) -> Result<(f64, f64), SegmentError> {
    let (lo, hi) = mesh
        .positions
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), p| {
            (a.min(p.y as f64), b.max(p.y as f64))
        });
    if hi - lo < 4.0 * band_m {
        return Err(SegmentError::NotADome(format!(
            "the mesh is {:.2} m high: too low to be a dome read in bands of {} m",
            hi - lo,
            band_m
        )));
    }
    Ok((lo, hi))
}

/// The contours at the sign-change heights, to draw.
fn sign_change_contours(mesh: &Mesh, signs: &[f64], lo: f64, hi: f64) -> Vec<Polyline> {
    // A spacing taller than the mesh gives the one contour at each height.
    signs
        .iter()
        .flat_map(|&h| contours(mesh, h, 10.0 * (hi - lo)))
        .flat_map(|c| c.polylines)
        .collect()
}

/// The lowest horizontal section that closes (a hole at the springing opens the first ones).
fn lowest_section(contours: &[Contour]) -> Result<&Polyline, SegmentError> {
    contours.iter().find_map(longest_closed).ok_or_else(|| {
        SegmentError::NotADome("no closed horizontal section: is Y up, and is this a dome?".into())
    })
}

/// Window of the contours' plan curvature, metres. Plan curvature is a second difference:
/// noise and irregular sections need a wider window.
fn plan_window(curvature_options: &CurvatureOptions, character: &MeshCharacter) -> f64 {
    let clean =
        curvature_options.smoothing_m == 0.0 && character.irregular_valence <= IRREGULAR_VALENCE;
    if clean { 0.5 } else { 1.0 }
}

/// The cuts between main sectors, read on the closed contours below the first sign change
/// (below three quarters of the height where there is none).
fn sector_cuts(
    mesh: &Mesh,
    signs: &[f64],
    lo: f64,
    hi: f64,
    spacing: f64,
    window: f64,
) -> Vec<SectorCut> {
    let top = signs.first().copied().unwrap_or(lo + 0.75 * (hi - lo));
    let below: Vec<Contour> = contours(mesh, lo + 0.05 * (hi - lo), spacing)
        .into_iter()
        .filter(|c| c.height < top && longest_closed(c).is_some())
        .collect();
    main_sectors(&below, window, 0.3)
}

/// Heights of the tier boundaries: the lowest y, the sign changes, the highest y.
fn tier_heights(lo: f64, signs: &[f64], hi: f64) -> Vec<f64> {
    let mut tiers = vec![lo];
    tiers.extend(signs.iter().copied());
    tiers.push(hi);
    tiers
}

/// One arc-length parametrisation per tier, from its middle section, or from the lowest
/// section where the middle one does not close.
fn tier_params(mesh: &Mesh, tiers: &[f64], lowest: &Polyline, centre: DVec2) -> Vec<ArcParam> {
    let height = tiers[tiers.len() - 1] - tiers[0];
    tiers
        .windows(2)
        .map(|w| {
            let at = 0.5 * (w[0] + w[1]);
            // A spacing taller than the mesh gives the one contour at `at`.
            contours(mesh, at, 10.0 * height)
                .first()
                .and_then(longest_closed)
                .map(|l| ArcParam::new(&l.points, centre))
                .unwrap_or_else(|| ArcParam::new(&lowest.points, centre))
        })
        .collect()
}

/// The faces of every sector × tier cell, sector-major, each with its place along the
/// sector's arc in [0, 1].
struct Cells {
    tier_count: usize,
    members: Vec<Vec<(usize, f64)>>,
}

impl Cells {
    /// Sector and tier of cell `cell`.
    fn sector_tier(&self, cell: usize) -> (usize, usize) {
        (cell / self.tier_count, cell % self.tier_count)
    }
}

/// Places every face that has an area in its cell, by the angle and height of its
/// [`FaceSample`].
fn faces_by_cell(
    faces: &[FaceSample],
    sectors: &[Sector],
    tiers: &[f64],
    params: &[ArcParam],
) -> Cells {
    let tier_of = |y: f64| tiers[1..tiers.len() - 1].iter().filter(|h| y > **h).count();
    let tier_count = tiers.len() - 1;
    let cells = sectors.len() * tier_count;
    let spans: Vec<(f64, f64)> = (0..cells)
        .map(|c| {
            let (sector, tier) = (c / tier_count, c % tier_count);
            params[tier].span(sectors[sector].from_angle, sectors[sector].to_angle)
        })
        .collect();
    let placed: Vec<Option<(usize, f64)>> = (0..faces.len())
        .into_par_iter()
        .map(|i| {
            let f = &faces[i];
            if f.area <= 0.0 {
                return None;
            }
            let tier = tier_of(f.anchor_y);
            let sector = sectors
                .iter()
                .position(|s| within(f.angle, s.from_angle, s.to_angle))?;
            let cell = sector * tier_count + tier;
            let param = &params[tier];
            let (l0, span) = spans[cell];
            let t = (param.at(f.angle) - l0).rem_euclid(param.length) / span;
            Some((cell, t.min(1.0)))
        })
        .collect();
    let mut members: Vec<Vec<(usize, f64)>> = vec![Vec::new(); cells];
    for (i, p) in placed.into_iter().enumerate() {
        if let Some((cell, t)) = p {
            members[cell].push((i, t));
        }
    }
    Cells {
        tier_count,
        members,
    }
}

/// Divides every cell into fuses ([`divide_cell`]), reporting progress from 0.55 towards
/// 0.9. `None` for an empty cell.
fn divide_cells(
    faces: &[FaceSample],
    cells: &Cells,
    options: &SegmentOptions,
    tolerance: f64,
    progress: &Progress,
) -> Vec<Option<Result<Fuses, SegmentError>>> {
    let count = cells.members.len();
    // Cells are independent: all cores take them in turn.
    let done = AtomicUsize::new(0);
    (0..count)
        .into_par_iter()
        .map(|cell| {
            let members = &cells.members[cell];
            if members.is_empty() {
                return None;
            }
            if progress.is_cancelled() {
                return Some(Err(SegmentError::Cancelled));
            }
            let (sector, tier) = cells.sector_tier(cell);
            let least = options
                .fuses_at_least
                .iter()
                .filter(|c| (c.sector, c.tier) == (sector, tier))
                .map(|c| c.fuses)
                .max()
                .unwrap_or(1);
            let out = divide_cell(faces, members, options, tolerance, least).map_err(|n| {
                SegmentError::NotADome(format!(
                    "sector {} (tier {}) needs more than {n} fuses to stay within {:.1} mm",
                    sector + 1,
                    tier + 1,
                    tolerance * 1e3
                ))
            });
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress.set(0.55 + 0.35 * d as f32 / count as f32);
            Some(out)
        })
        .collect()
}

/// The zone table and the zone of every face, fuse by fuse in cell order; the first cell
/// that failed gives the error. Faces in no fuse keep `u32::MAX`.
fn zones_of_fuses(
    analysis: &Analysis,
    fuses: Vec<Option<Result<Fuses, SegmentError>>>,
) -> Result<(Vec<Zone>, Vec<u32>), SegmentError> {
    let (faces, cells) = (&analysis.faces, &analysis.cells);
    let mut zone_of_face = vec![u32::MAX; faces.len()];
    let mut zones: Vec<Zone> = Vec::new();
    for (cell, outcome) in fuses.into_iter().enumerate() {
        let Some(outcome) = outcome else { continue };
        let (sector, tier) = cells.sector_tier(cell);
        let outcome = outcome?;
        let cuts = fuse_meridians(
            &analysis.sectors[sector],
            &analysis.params[tier],
            outcome.len(),
        );
        for (fuse, (group, error)) in outcome.into_iter().enumerate() {
            if group.is_empty() {
                continue;
            }
            let id = zones.len() as u32;
            for &f in &group {
                zone_of_face[f] = id;
            }
            let mut zone = fuse_zone(faces, &group, error, sector, tier, fuse);
            zone.meridians = Some([cuts[fuse], cuts[fuse + 1]]);
            zones.push(zone);
        }
    }
    Ok((zones, zone_of_face))
}

/// The plan angles of the `n + 1` meridians that divide `sector` into `n` fuses of equal arc
/// length on `param` (as [`faces_by_cell`] places faces), increasing from the sector's first.
fn fuse_meridians(sector: &Sector, param: &ArcParam, n: usize) -> Vec<f64> {
    let from = sector.from_angle;
    let span = (sector.to_angle - from).rem_euclid(TAU);
    let to = from + if span > 1e-12 { span } else { TAU };
    let (l0, arc) = param.span(sector.from_angle, sector.to_angle);
    let mut cuts = Vec::with_capacity(n + 1);
    cuts.push(from);
    for k in 1..n {
        let a = param.angle_at(l0 + arc * k as f64 / n as f64);
        // Unwrapped next to where an even division would put it.
        let guess = from + (to - from) * k as f64 / n as f64;
        let a = guess + ((a - guess + PI).rem_euclid(TAU) - PI);
        cuts.push(a.clamp(cuts[k - 1], to));
    }
    cuts.push(to);
    cuts
}

/// The zone of one fuse, its boundary still empty.
fn fuse_zone(
    faces: &[FaceSample],
    group: &[usize],
    error: FuseError,
    sector: usize,
    tier: usize,
    fuse: usize,
) -> Zone {
    let area: f64 = group.iter().map(|&f| faces[f].area).sum();
    let mean = group
        .iter()
        .fold(DVec3::ZERO, |a, &f| a + faces[f].centroid * faces[f].area)
        / area;
    let label_at = group
        .iter()
        .map(|&f| faces[f].centroid)
        .min_by(|a, b| a.distance(mean).total_cmp(&b.distance(mean)))
        .unwrap_or(mean);
    Zone {
        name: format!("S{}-{}{}", sector + 1, fuse_letter(fuse), tier + 1),
        sector,
        tier,
        fuse,
        faces: group.len(),
        area_m2: area,
        radius_m: error.radius,
        alpha_max_deg: error.alpha_max.to_degrees(),
        delta_max_mm: error.delta * 1e3,
        label_at,
        boundary: Vec::new(),
        meridians: None,
    }
}

/// Gives every zone its boundary loops ([`zone_boundaries`]).
fn attach_boundaries(mesh: &Mesh, zone_of_face: &[u32], zones: &mut [Zone]) {
    for (z, loops) in zone_boundaries(mesh, zone_of_face, zones.len())
        .into_iter()
        .enumerate()
    {
        zones[z].boundary = loops;
    }
}

/// Sectors' angles into (−π, π], for the zone file: faces were placed on unwrapped spans.
fn wrap_angles(sectors: &mut [Sector]) {
    for s in sectors {
        s.from_angle = wrap(s.from_angle);
        s.to_angle = wrap(s.to_angle);
    }
}

/// The welded mesh's curvature back on the input's vertices, through the weld's `map`.
fn unwelded(k: &Curvature, map: &[u32]) -> Curvature {
    let unweld = |v: &[f64]| map.iter().map(|&w| v[w as usize]).collect::<Vec<f64>>();
    Curvature {
        gaussian: unweld(&k.gaussian),
        mean: unweld(&k.mean),
        k1: unweld(&k.k1),
        k2: unweld(&k.k2),
        dir1: map.iter().map(|&w| k.dir1[w as usize]).collect(),
        area: unweld(&k.area),
        boundary: map.iter().map(|&w| k.boundary[w as usize]).collect(),
        degenerate: k.degenerate,
    }
}

/// A cell's fuses: each one's triangles and predicted error.
type Fuses = Vec<(Vec<usize>, FuseError)>;

/// The fewest fuses of equal arc length, `least` or more, that keep a cell within
/// `tolerance`: each fuse's faces and predicted error. Fails with the most fuses tried.
fn divide_cell(
    faces: &[FaceSample],
    members: &[(usize, f64)],
    options: &SegmentOptions,
    tolerance: f64,
    least: usize,
) -> Result<Fuses, usize> {
    // In band order once, so every fuse's faces come out in band order too.
    let mut members = members.to_vec();
    members.sort_unstable_by_key(|&(i, _)| faces[i].band);
    for n in least.max(1)..=options.max_fuses {
        let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n];
        for &(i, t) in &members {
            groups[((t * n as f64).floor() as usize).min(n - 1)].push(i);
        }
        let errors: Vec<FuseError> = groups
            .iter()
            .map(|g| fuse_error(faces, g, options.band_m))
            .collect();
        if errors.iter().all(|e| e.delta <= tolerance) {
            return Ok(groups.into_iter().zip(errors).collect());
        }
    }
    Err(options.max_fuses)
}

/// The letter(s) of fuse `i` in a zone's name: A to Z, then AA, AB, ….
pub(crate) fn fuse_letter(i: usize) -> String {
    let letters = b"ABCDEFGHIJKLMNOPQRSTUVWXYZ";
    if i < 26 {
        (letters[i] as char).to_string()
    } else {
        format!("{}{}", fuse_letter(i / 26 - 1), letters[i % 26] as char)
    }
}

/// Angle into (−π, π].
pub(crate) fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// Whether angle `x` lies in the anticlockwise span from `lo` to `hi`.
fn within(x: f64, lo: f64, hi: f64) -> bool {
    let span = (hi - lo).rem_euclid(TAU);
    let span = if span == 0.0 { TAU } else { span };
    (x - lo).rem_euclid(TAU) < span
}

pub(crate) fn longest_closed(c: &Contour) -> Option<&Polyline> {
    c.polylines
        .iter()
        .filter(|p| p.closed && p.points.len() >= 3)
        .max_by(|a, b| a.length().total_cmp(&b.length()))
}

/// Area centroid of a closed polygon in plan (x, −z).
fn plan_centroid(points: &[DVec3]) -> DVec2 {
    let pts: Vec<DVec2> = points.iter().map(|p| plan(*p)).collect();
    let (mut a, mut c) = (0.0, DVec2::ZERO);
    for i in 0..pts.len() {
        let (p, q) = (pts[i], pts[(i + 1) % pts.len()]);
        let cross = p.perp_dot(q);
        a += cross;
        c += (p + q) * cross;
    }
    if a.abs() < 1e-12 {
        pts.iter().fold(DVec2::ZERO, |s, p| s + *p) / pts.len() as f64
    } else {
        c / (3.0 * a)
    }
}

pub(crate) fn plan_angle(p: DVec3, centre: DVec2) -> f64 {
    let d = plan(p) - centre;
    d.y.atan2(d.x)
}

/// Sign changes of the area-weighted Gaussian curvature by height, half a metre clear of
/// the rims (where boundary vertices and the lantern ring disturb it).
fn sign_changes(mesh: &Mesh, k: &Curvature, lo: f64, hi: f64) -> Vec<f64> {
    let (mut hs, mut ks, mut ws) = (Vec::new(), Vec::new(), Vec::new());
    for (v, p) in mesh.positions.iter().enumerate() {
        let y = p.y as f64;
        if y > lo + 0.5 && y < hi - 0.5 && !k.boundary[v] && k.area[v] > 0.0 {
            hs.push(y);
            ks.push(k.gaussian[v]);
            ws.push(k.area[v]);
        }
    }
    if hs.is_empty() {
        return Vec::new();
    }
    sign_change_heights(&hs, &ks, &ws, 0.2)
}

/// Sectors between consecutive cuts, each classified by the mean |plan curvature| of the
/// lowest contour over it. No cuts: one sector all round.
fn sectors_from_cuts(
    cuts: &[SectorCut],
    lowest: &Polyline,
    centre: DVec2,
    window: f64,
) -> Vec<Sector> {
    let mut angles: Vec<f64> = cuts.iter().map(|c| c.angle).collect();
    angles.sort_by(f64::total_cmp);
    // Sector 1 is the one the east (angle 0) lies in; the rest follow anticlockwise.
    match angles.iter().rposition(|a| *a <= 0.0) {
        Some(first) => angles.rotate_left(first),
        None if !angles.is_empty() => angles.rotate_right(1),
        None => {}
    }
    if angles.len() < 2 {
        let a = angles.first().copied().unwrap_or(0.0);
        return vec![Sector {
            kind: SectorKind::LowerCurvature,
            from_angle: a,
            to_angle: a + TAU,
        }];
    }
    let kappa = plan_curvature(lowest, window);
    let spans: Vec<(f64, f64)> = (0..angles.len())
        .map(|i| {
            let next = angles[(i + 1) % angles.len()];
            (angles[i], if next > angles[i] { next } else { next + TAU })
        })
        .collect();
    let means: Vec<f64> = spans
        .iter()
        .map(|&(a0, a1)| {
            let vals: Vec<f64> = lowest
                .points
                .iter()
                .zip(&kappa)
                .filter(|(p, _)| within(plan_angle(**p, centre), a0, a1))
                .map(|(_, k)| k.abs())
                .collect();
            vals.iter().sum::<f64>() / vals.len().max(1) as f64
        })
        .collect();
    let kind = if means.len() >= 3 {
        kinds(&means)
    } else {
        vec![1; means.len()]
    };
    spans
        .iter()
        .zip(kind)
        .map(|(&(from_angle, to_angle), k)| Sector {
            kind: match k {
                0 => SectorKind::Joint,
                1 => SectorKind::LowerCurvature,
                _ => SectorKind::HigherCurvature,
            },
            from_angle,
            to_angle,
        })
        .collect()
}

/// Arc length along a closed contour as a function of plan angle about the centre.
pub(crate) struct ArcParam {
    /// (unwrapped angle, arc length from the first point), angles increasing.
    table: Vec<(f64, f64)>,
    pub(crate) length: f64,
}

impl ArcParam {
    pub(crate) fn new(points: &[DVec3], centre: DVec2) -> ArcParam {
        let mut table = Vec::with_capacity(points.len() + 1);
        let (mut s, mut prev_angle) = (0.0, plan_angle(points[0], centre));
        table.push((prev_angle, 0.0));
        for i in 1..=points.len() {
            let p = points[i % points.len()];
            s += p.distance(points[i - 1]);
            let mut a = plan_angle(p, centre);
            // Contours run anticlockwise: unwrap so angles keep increasing.
            while a < prev_angle - PI {
                a += TAU;
            }
            while a > prev_angle + PI {
                a -= TAU;
            }
            table.push((a, s));
            prev_angle = a;
        }
        ArcParam { table, length: s }
    }

    /// Arc length at plan angle `a`, in [0, length).
    pub(crate) fn at(&self, a: f64) -> f64 {
        let first = self.table[0].0;
        let a = first + (a - first).rem_euclid(TAU);
        let i = self.table.partition_point(|e| e.0 <= a);
        let s = if i == 0 {
            0.0
        } else if i >= self.table.len() {
            self.length
        } else {
            let ((a0, s0), (a1, s1)) = (self.table[i - 1], self.table[i]);
            if a1 > a0 {
                s0 + (s1 - s0) * (a - a0) / (a1 - a0)
            } else {
                s0
            }
        };
        s.rem_euclid(self.length.max(1e-12))
    }

    /// The plan angle at arc length `s` (taken round the contour), the inverse of [`Self::at`].
    pub(crate) fn angle_at(&self, s: f64) -> f64 {
        let s = s.rem_euclid(self.length.max(1e-12));
        let i = self
            .table
            .partition_point(|e| e.1 <= s)
            .clamp(1, self.table.len() - 1);
        let ((a0, s0), (a1, s1)) = (self.table[i - 1], self.table[i]);
        if s1 > s0 {
            a0 + (a1 - a0) * (s - s0) / (s1 - s0)
        } else {
            a0
        }
    }

    /// Start and length of the arc from angle `a0` anticlockwise to `a1`.
    fn span(&self, a0: f64, a1: f64) -> (f64, f64) {
        let l0 = self.at(a0);
        if (a1 - a0 - TAU).abs() < 1e-9 {
            return (l0, self.length);
        }
        let span = (self.at(a1) - l0).rem_euclid(self.length);
        (l0, if span > 0.0 { span } else { self.length })
    }
}

/// What the segmentation needs of each triangle.
#[derive(Clone, Default)]
struct FaceSample {
    centroid: DVec3,
    normal: DVec3,
    area: f64,
    /// Plan angle and height the triangle is placed by.
    angle: f64,
    anchor_y: f64,
    band: i64,
}

/// Samples every triangle of `mesh`: where it lies, its normal and area, and its band.
fn face_samples(mesh: &Mesh, centre: DVec2, lo: f64, band_m: f64) -> Vec<FaceSample> {
    (0..mesh.triangle_count())
        .into_par_iter()
        .map(|t| {
            let corners = mesh.triangle(t).map(|p| p.as_dvec3());
            let [a, b, c] = corners;
            let cross = (b - a).cross(c - a);
            let centroid = (a + b + c) / 3.0;
            // A triangle is placed by its most clockwise and its lowest corner, not by its
            // centroid: the two triangles of a quad then fall on the same side of a cut, and
            // zone boundaries run along mesh lines instead of zigzagging across them. The
            // most clockwise corner has the least sine of its angle from the centroid's
            // direction (triangles are small next to the dome: that angle stays under 90°).
            let from_centre = |p: DVec3| plan(p) - centre;
            let mid = from_centre(centroid).normalize_or_zero();
            let sin = corners.map(|p| mid.perp_dot(from_centre(p).normalize_or_zero()));
            let clockwise = (0..3)
                .min_by(|&a, &b| sin[a].total_cmp(&sin[b]))
                .map_or(centroid, |k| corners[k]);
            let angle = plan_angle(clockwise, centre);
            let lowest = corners.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
            FaceSample {
                centroid,
                normal: cross.normalize_or_zero(),
                area: 0.5 * cross.length(),
                angle: wrap(angle + 1e-9),
                anchor_y: lowest + 1e-6,
                band: ((centroid.y - lo) / band_m).floor() as i64,
            }
        })
        .collect()
}

/// A fuse's predicted projection error at its worst point.
#[derive(Clone, Copy, Debug, Default)]
struct FuseError {
    delta: f64,
    alpha_max: f64,
    /// The largest of its bands' fitted section radii ([`band_section`]).
    radius: f64,
}

/// Mean normal of some faces, area-weighted.
fn mean_normal(faces: &[FaceSample], of: impl Iterator<Item = usize>) -> DVec3 {
    of.fold(DVec3::ZERO, |a, f| a + faces[f].normal * faces[f].area)
        .normalize_or_zero()
}

/// The predicted error of a fuse, band by band (see the module doc); `group` is in band
/// order.
fn fuse_error(faces: &[FaceSample], group: &[usize], band_m: f64) -> FuseError {
    let mut worst = FuseError::default();
    for members in group.chunk_by(|a, b| faces[*a].band == faces[*b].band) {
        let n = mean_normal(faces, members.iter().copied());
        if n == DVec3::ZERO {
            continue;
        }
        let (across, along) = band_axes(n);
        let Some(section) = band_section(faces, members, across) else {
            continue;
        };
        if section.radius.is_finite() {
            worst.radius = worst.radius.max(section.radius);
        } else if worst.radius == 0.0 {
            worst.radius = f64::INFINITY;
        }
        let (alpha, across_delta) = section.worst();
        worst.alpha_max = worst.alpha_max.max(alpha);
        let mut total = across_delta;
        if let Some(alpha) = meridian_alpha(faces, members, along) {
            total += projection_error(band_m / (2.0 * alpha.sin().max(1e-12)), alpha);
        }
        worst.delta = worst.delta.max(total);
    }
    worst
}

/// The horizontal direction in the plane of normal `n` (across the band), and the one up
/// that plane (along the meridian).
fn band_axes(n: DVec3) -> (DVec3, DVec3) {
    let t = DVec3::Y.cross(n);
    let across = if t.length() < 1e-6 {
        n.any_orthonormal_vector()
    } else {
        t.normalize()
    };
    (across, n.cross(across))
}

/// A band's section across it, fitted over all its faces.
#[derive(Clone, Copy, Debug)]
struct BandSection {
    /// Radius of the section, metres (infinite where it is straight).
    radius: f64,
    /// Greatest projected distance of a face from the tangent point, metres.
    reach: f64,
}

impl BandSection {
    /// Deviation α of the normal at the band's farthest point, and its Δ (eq. 3), from
    /// eq. (1) on the fitted circle: `reach = R·sin α`.
    fn worst(&self) -> (f64, f64) {
        if !self.radius.is_finite() {
            return (0.0, 0.0);
        }
        if self.reach >= self.radius {
            return (PI / 2.0, f64::INFINITY);
        }
        let alpha = (self.reach / self.radius).asin();
        (alpha, projection_error(self.radius, alpha))
    }
}

/// The circle that best explains how the normals of a band's faces turn across it.
///
/// On a circle of radius R tangent to the projection plane at place `s0`, the point whose
/// normal has turned by β lies at `s = s0 + R·sin β`, and `sin β` is the normal's component
/// `q = n·across`. So `q` is linear in the place `s` with slope 1/R: an area-weighted
/// least-squares line of `q` on `s` over every face of the band gives R and `s0` at once.
/// The relation holds exactly on any surface of revolution (R is then the length of the
/// normal to the axis) and is linear in the normals, so averaging over faces loses nothing;
/// noise in the normals (scan noise) falls in `q` and leaves the slope unbiased. Reading R
/// from single points instead, as the extreme of a per-point estimate, inflates it.
/// `None` for a band without area.
fn band_section(faces: &[FaceSample], members: &[usize], across: DVec3) -> Option<BandSection> {
    let (mut a, mut ms, mut mq) = (0.0, 0.0, 0.0);
    for &f in members {
        let w = faces[f].area;
        a += w;
        ms += w * faces[f].centroid.dot(across);
        mq += w * faces[f].normal.dot(across);
    }
    if a <= 0.0 {
        return None;
    }
    let (ms, mq) = (ms / a, mq / a);
    let (mut sss, mut ssq) = (0.0, 0.0);
    for &f in members {
        let w = faces[f].area;
        let ds = faces[f].centroid.dot(across) - ms;
        sss += w * ds * ds;
        ssq += w * ds * (faces[f].normal.dot(across) - mq);
    }
    // Slope of q on s: the section's curvature. A band one face wide has no spread to fit.
    let curvature = if sss > 0.0 { (ssq / sss).abs() } else { 0.0 };
    let (radius, tangent) = if curvature > 1e-9 {
        (1.0 / curvature, ms - mq / (ssq / sss))
    } else {
        (f64::INFINITY, ms)
    };
    let reach = members
        .iter()
        .map(|&f| (faces[f].centroid.dot(across) - tangent).abs())
        .fold(0.0, f64::max);
    Some(BandSection { radius, reach })
}

/// The angle between the mean normals of the band's upper and lower halves along the
/// meridian `along`; `None` when a half has no normal.
fn meridian_alpha(faces: &[FaceSample], members: &[usize], along: DVec3) -> Option<f64> {
    let mid = members
        .iter()
        .map(|&f| faces[f].centroid.dot(along))
        .sum::<f64>()
        / members.len() as f64;
    let half = |upper: bool| {
        mean_normal(
            faces,
            members
                .iter()
                .copied()
                .filter(|&f| (faces[f].centroid.dot(along) > mid) == upper),
        )
    };
    let (nu, nl) = (half(true), half(false));
    (nu != DVec3::ZERO && nl != DVec3::ZERO).then(|| nu.dot(nl).clamp(-1.0, 1.0).acos())
}

/// Triangles left without a zone (degenerate ones) take a neighbour's.
fn fill_unassigned(mesh: &Mesh, zone_of_face: &mut [u32]) {
    if !zone_of_face.contains(&u32::MAX) {
        return;
    }
    let mut by_vertex = vec![u32::MAX; mesh.positions.len()];
    for (t, z) in zone_of_face.iter().enumerate() {
        if *z != u32::MAX {
            for &v in &mesh.indices[3 * t..3 * t + 3] {
                by_vertex[v as usize] = *z;
            }
        }
    }
    for (t, zone) in zone_of_face.iter_mut().enumerate() {
        if *zone == u32::MAX {
            *zone = mesh.indices[3 * t..3 * t + 3]
                .iter()
                .map(|&v| by_vertex[v as usize])
                .find(|z| *z != u32::MAX)
                .unwrap_or(0);
        }
    }
}

/// Boundary loops of every zone: the edges of its triangles that no other triangle of the
/// zone shares, chained in the triangles' winding.
pub fn zone_boundaries(mesh: &Mesh, zone_of_face: &[u32], zones: usize) -> Vec<Vec<Vec<DVec3>>> {
    let inc = Incidence::new(mesh);
    let tri = |t: u32| &mesh.indices[3 * t as usize..3 * t as usize + 3];
    // Edge a→b of triangle t is inner when a triangle of the same zone around a has b→a.
    let edges_of = |t: usize| -> Vec<(u32, u32)> {
        let z = zone_of_face[t];
        let i = tri(t as u32);
        (0..3)
            .filter_map(|k| {
                let (a, b) = (i[k], i[(k + 1) % 3]);
                if a == b {
                    return None;
                }
                let inner = inc.of(a as usize).any(|u| {
                    u as usize != t && zone_of_face[u as usize] == z && rotated(mesh, u, a)[2] == b
                });
                (!inner).then_some((a, b))
            })
            .collect()
    };
    let found: Vec<Vec<(u32, u32)>> = (0..zone_of_face.len())
        .into_par_iter()
        .map(edges_of)
        .collect();
    let mut per_zone: Vec<Vec<(u32, u32)>> = vec![Vec::new(); zones];
    for (t, list) in found.into_iter().enumerate() {
        if let Some(z) = per_zone.get_mut(zone_of_face[t] as usize) {
            z.extend(list);
        }
    }
    per_zone
        .into_iter()
        .map(|list| edge_loops(mesh, list))
        .collect()
}

/// Chains directed boundary edges into loops of points ([`chain_loops`]).
fn edge_loops(mesh: &Mesh, list: Vec<(u32, u32)>) -> Vec<Vec<DVec3>> {
    chain_loops(list)
        .into_iter()
        .map(|l| {
            l.into_iter()
                .map(|v| mesh.positions[v as usize].as_dvec3())
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_formula_is_the_studys() {
        // R = 17 m, α = 0.1 rad: 17·sin 0.1·(1 − cos 0.1).
        let d = projection_error(17.0, 0.1);
        assert!((d - 17.0 * 0.1f64.sin() * (1.0 - 0.1f64.cos())).abs() < 1e-15);
    }

    #[test]
    fn a_band_on_a_circle_gives_its_radius_and_reach() {
        // Faces on a vertical cylinder of radius 5 m, normals inward, spanning ±0.3 rad about
        // the x axis, unevenly spaced and weighted.
        let faces: Vec<FaceSample> = (0..40)
            .map(|i| {
                let t = -0.3 + 0.6 * (i as f64 / 39.0).powf(1.3);
                let radial = DVec3::new(t.cos(), 0.0, t.sin());
                FaceSample {
                    centroid: radial * 5.0,
                    normal: -radial,
                    area: 1.0 + (i % 3) as f64,
                    ..Default::default()
                }
            })
            .collect();
        let members: Vec<usize> = (0..faces.len()).collect();
        let n = mean_normal(&faces, members.iter().copied());
        let (across, _) = band_axes(n);
        let section = band_section(&faces, &members, across).unwrap();
        assert!((section.radius - 5.0).abs() < 1e-9, "{section:?}");
        // The tangent point is where the mean normal meets the circle, not the middle face.
        let tangent = (n.dot(DVec3::Z) / -1.0).asin();
        let reach = 5.0 * (0.3 + tangent.abs()).sin();
        assert!((section.reach - reach).abs() < 1e-3, "{section:?} {reach}");
        let (alpha, delta) = section.worst();
        assert!((delta - projection_error(5.0, alpha)).abs() < 1e-12);
        // A straight band has no radius and no loss across.
        let flat: Vec<FaceSample> = (0..5)
            .map(|i| FaceSample {
                centroid: DVec3::new(0.0, 0.0, i as f64),
                normal: -DVec3::X,
                area: 1.0,
                ..Default::default()
            })
            .collect();
        let s = band_section(&flat, &[0, 1, 2, 3, 4], DVec3::Z).unwrap();
        assert!(s.radius.is_infinite() && s.worst() == (0.0, 0.0));
    }

    #[test]
    fn angles_wrap_and_spans_go_anticlockwise() {
        assert!(within(3.0, 2.5, -2.5));
        assert!(within(-3.0, 2.5, -2.5));
        assert!(!within(0.0, 2.5, -2.5));
        assert!(within(0.1, 0.0, TAU));
        assert!((wrap(3.0 * PI) - PI).abs() < 1e-12);
        assert_eq!(fuse_letter(0), "A");
        assert_eq!(fuse_letter(27), "AB");
    }

    #[test]
    fn zone_runs_round_trip_and_refuse_impossible_counts() {
        #[derive(Debug, PartialEq, Serialize, Deserialize)]
        struct File {
            #[serde(with = "face_runs")]
            zones: Vec<u32>,
        }
        let file = File {
            zones: vec![3, 3, 3, 1, 1, 2, 3],
        };
        let text = ron::to_string(&file).unwrap();
        assert_eq!(text, "(zones:[(3,3),(1,2),(2,1),(3,1)])");
        assert_eq!(ron::from_str::<File>(&text).unwrap(), file);
        let empty = File { zones: Vec::new() };
        assert_eq!(
            ron::from_str::<File>(&ron::to_string(&empty).unwrap()).unwrap(),
            empty
        );
        let corrupt = "(zones:[(1,4294967295),(2,4294967295)])";
        let error = ron::from_str::<File>(corrupt).unwrap_err().to_string();
        assert!(error.contains("more than a mesh can hold"), "{error}");
    }
}
