//! Survey reconstruction: from a few hundred total-station points to a textured model with
//! one node per wall, as the seed study did in Civil 3D and 3ds Max.
//!
//! For every surface the points' codes name ([`crate::survey::codes`]):
//!
//! 1. **Fit** ([`fit`], [`swept`]): the PCA plane, and its RMS. A surface that is not flat
//!    within [`ReconstructOptions::flat_tolerance_m`] is tried as a cylinder (a barrel vault),
//!    then as a swept vault or dome — pointed, elliptical or any profile along a level axis;
//!    sphere, two-centred dome, spheroid, cone or any profile about a plumb one — the simplest
//!    within the tolerance. One that fits none is free-form ([`free_form`]): charted over its
//!    plane or the nearest swept surface, with a warning.
//! 2. **Triangulate** ([`tin`]): constrained Delaunay in the surface's own coordinates — the
//!    plane's, arc length × length on a vault, arc length from the crown × azimuth on a dome,
//!    so a vault is not flattened — each opening outline a hole.
//! 3. **Reveals**: an opening outlined on both faces of a wall gets its reveal, a strip zipped
//!    between the two outlines by arc length; outlined on one face only, the outline is pushed
//!    through the wall's thickness (the distance to the other face's surface).
//! 4. **Join**: points shot once for several surfaces are one vertex of each, so walls, floor and
//!    vault meet without cracks.
//! 5. **Subdivide** ([`subdivide`]) `n` levels, every measured vertex bit-exact; on a curved
//!    surface new vertices follow the fitted surface (on a free-form one, a thin-plate spline
//!    of the points' offsets), on a plane they stay in it.
//! 6. **Normals and UVs**: each face towards the side its name says (`_IN` the inside, `_OUT` the
//!    outside; a floor up), the fitted surface's normal on walls and vaults and crease-split face
//!    normals on reveals; UV0 in metres over [`ReconstructOptions::texture_tile_m`] for tiling
//!    textures; UV1 one lightmap chart per surface and reveal, in metres until
//!    [`crate::lighting::atlas::layout`] packs them.
//!
//! Coordinates stay `f64` in the scene's local frame until the mesh is written, in `f32`,
//! relative to the georeference's origin.
//!
//! Limits: a surface's outer edge is the outline shot round it (`/OUTLINE`), else its convex
//! hull in its chart; vault axes are level and dome axes plumb (others are free-form); rubble,
//! mouldings and anything the survey does not outline are not made.

pub(crate) mod fit;
pub(crate) mod free_form;
pub(crate) mod subdivide;
pub(crate) mod swept;
pub(crate) mod tin;

use crate::geometry::mesh::Mesh;
use crate::georef::Georef;
use crate::progress::Progress;
use crate::survey::codes::{self, Facing, PointCode};
use crate::survey::points::SurveyPoint;
use fit::{Cylinder, Plane};
use free_form::FreeForm;
use glam::{DVec2, DVec3, Vec2, Vec3};
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::ops::Range;
use std::sync::Arc;
use subdivide::{Midpoint, Patch};
use swept::{Model, Profile, Swept, SweptFit};

/// How to reconstruct.
#[derive(Clone, Debug, PartialEq)]
pub struct ReconstructOptions {
    /// Levels of midpoint subdivision.
    pub subdivide: u32,
    /// Metres of surface per unit of UV0 (1: UV0 in metres).
    pub texture_tile_m: f64,
    /// A surface whose plane fit has a larger RMS is tried as a cylinder.
    pub flat_tolerance_m: f64,
    /// Points this close to the surface's hull edge lie on it.
    pub edge_tolerance_m: f64,
    /// Points of one surface this close are one point.
    pub merge_distance_m: f64,
    /// Subdivide more than [`ReconstructOptions::subdivide`] levels (up to
    /// [`MAX_FACET_LEVELS`]) until the edges of curved surfaces stray from them by no more
    /// than this at their middles (all but the longest twentieth: a few long edges round an
    /// opening should not multiply the whole model); `None` keeps the levels asked for.
    pub facet_tolerance_m: Option<f64>,
    /// Surfaces (by code) made as a kind the user chose rather than the one the fit finds.
    pub kinds: BTreeMap<String, SurfaceKind>,
}

/// A kind of surface the user can ask a surface to be made as.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SurfaceKind {
    Plane,
    Cylinder,
    /// A vault swept along a level axis, its profile the best fitted.
    Vault,
    /// A dome (round or oval) swept round a plumb axis, its profile the best fitted.
    Dome,
    /// Free-form through every point.
    FreeForm,
}

impl SurfaceKind {
    pub const ALL: [SurfaceKind; 5] = [
        SurfaceKind::Plane,
        SurfaceKind::Cylinder,
        SurfaceKind::Vault,
        SurfaceKind::Dome,
        SurfaceKind::FreeForm,
    ];

    pub fn label(&self) -> &'static str {
        match self {
            SurfaceKind::Plane => "plane",
            SurfaceKind::Cylinder => "cylinder",
            SurfaceKind::Vault => "vault",
            SurfaceKind::Dome => "dome",
            SurfaceKind::FreeForm => "free-form",
        }
    }
}

/// The most levels [`ReconstructOptions::facet_tolerance_m`] subdivides to.
pub const MAX_FACET_LEVELS: u32 = 4;

impl Default for ReconstructOptions {
    fn default() -> Self {
        ReconstructOptions {
            subdivide: 2,
            texture_tile_m: 1.0,
            flat_tolerance_m: 0.01,
            edge_tolerance_m: 0.02,
            merge_distance_m: 0.001,
            facet_tolerance_m: Some(0.003),
            kinds: BTreeMap::new(),
        }
    }
}

/// One node of the reconstructed model: a wall (both its faces), the vault, the floor, a
/// reveal. `uv1` holds chart-local metres per chart until the lightmap atlas is laid out.
#[derive(Clone, Debug, PartialEq)]
pub struct ReconstructedNode {
    pub name: String,
    pub mesh: Mesh,
    pub charts: Vec<Range<u32>>,
}

/// The surface a fit found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FittedShape {
    Plane {
        rms: f64,
        max: f64,
    },
    Cylinder {
        radius: f64,
        rms: f64,
        max: f64,
        plane_rms: f64,
    },
    /// A vault or dome swept by a profile.
    Swept {
        kind: SweptKind,
        rms: f64,
        max: f64,
        plane_rms: f64,
    },
    /// No fit within tolerance: free-form over its `base` (`base_kind` in words where it is
    /// a vault or dome), through every point; `rms` and `max` are the points' distances from
    /// that base.
    Free {
        base: FreeBase,
        base_kind: Option<SweptKind>,
        rms: f64,
        max: f64,
        plane_rms: f64,
    },
}

/// A vault or a dome in the words of its design. Heights are in the CRS; `bearing` is the
/// vault axis's, degrees east of north (0–180); `axis` the dome axis's easting and northing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SweptKind {
    /// Two-centred: each haunch an arc of `radius` about a centre on the springing line on
    /// the other side of the crown, the centres `centres_offset` apart.
    PointedVault {
        radius: f64,
        centres_offset: f64,
        span: f64,
        springing: f64,
        crown: f64,
        bearing: f64,
    },
    /// Half an ellipse: `span` across, `rise` from the springing to the crown.
    EllipticalVault {
        span: f64,
        rise: f64,
        springing: f64,
        crown: f64,
        bearing: f64,
    },
    /// Any other section, a spline profile; `span` at the springing.
    ProfiledVault {
        span: f64,
        springing: f64,
        crown: f64,
        bearing: f64,
    },
    /// A spherical dome; `springing` is its centre's height.
    Sphere {
        radius: f64,
        springing: f64,
        crown: f64,
        axis: [f64; 2],
    },
    /// A pointed (two-centred) dome: its meridian arcs of `radius` centred `centres_offset`
    /// apart across the axis.
    PointedDome {
        radius: f64,
        centres_offset: f64,
        diameter: f64,
        springing: f64,
        crown: f64,
        axis: [f64; 2],
    },
    /// A spheroid about the plumb axis, centred at the springing.
    Spheroid {
        horizontal_radius: f64,
        vertical_radius: f64,
        springing: f64,
        crown: f64,
        axis: [f64; 2],
    },
    /// A cone: `half_angle` (degrees) between the axis and its side.
    Cone {
        half_angle: f64,
        base_radius: f64,
        springing: f64,
        apex: f64,
        axis: [f64; 2],
    },
    /// Any other profile about a plumb axis, a spline; `base_radius` at the springing.
    Revolution {
        base_radius: f64,
        springing: f64,
        crown: f64,
        axis: [f64; 2],
    },
    /// An oval dome as an ellipsoid: semi-axes `major` (along `bearing`), `minor` and
    /// `vertical`, centred at the springing.
    Ellipsoid {
        major: f64,
        minor: f64,
        vertical: f64,
        springing: f64,
        crown: f64,
        axis: [f64; 2],
        bearing: f64,
    },
    /// An oval dome of any profile (a spline) over an elliptical plan, `major` × `minor` at
    /// the springing.
    OvalDome {
        major: f64,
        minor: f64,
        springing: f64,
        crown: f64,
        axis: [f64; 2],
        bearing: f64,
    },
}

/// What a free-form surface is charted over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FreeBase {
    Plane,
    /// A vault with a spline profile.
    Vault,
    /// A surface of revolution with a spline profile.
    Revolution,
    /// An oval dome with a spline profile.
    OvalDome,
}

impl SweptKind {
    /// The kind in a few words, with its main dimension.
    fn name(&self) -> String {
        match *self {
            SweptKind::PointedVault { radius, .. } => format!("pointed vault R {radius:.3} m"),
            SweptKind::EllipticalVault { span, rise, .. } => {
                format!("elliptical vault {span:.2} × {rise:.2} m")
            }
            SweptKind::ProfiledVault { span, .. } => format!("vault, profile, span {span:.2} m"),
            SweptKind::Sphere { radius, .. } => format!("sphere R {radius:.3} m"),
            SweptKind::PointedDome { radius, .. } => format!("pointed dome R {radius:.3} m"),
            SweptKind::Spheroid {
                horizontal_radius,
                vertical_radius,
                ..
            } => format!("spheroid {horizontal_radius:.2} × {vertical_radius:.2} m"),
            SweptKind::Cone { half_angle, .. } => format!("cone {half_angle:.1}°"),
            SweptKind::Revolution { base_radius, .. } => {
                format!("revolution, profile, R {base_radius:.2} m")
            }
            SweptKind::Ellipsoid {
                major,
                minor,
                vertical,
                ..
            } => format!("ellipsoid {major:.2} × {minor:.2} × {vertical:.2} m"),
            SweptKind::OvalDome { major, minor, .. } => {
                format!("oval dome, profile, {major:.2} × {minor:.2} m")
            }
        }
    }

    /// Every parameter, in words.
    fn details(&self) -> String {
        let axis = |a: [f64; 2]| format!("axis at E {:.3}, N {:.3}", a[0], a[1]);
        match *self {
            SweptKind::PointedVault {
                radius,
                centres_offset,
                span,
                springing,
                crown,
                bearing,
            } => format!(
                "two-centred: arcs of R {radius:.3} m, centres {centres_offset:.3} m apart; span {span:.3} m; springing {springing:.3} m, crown {crown:.3} m; axis bearing {bearing:.1}°"
            ),
            SweptKind::EllipticalVault {
                span,
                rise,
                springing,
                crown,
                bearing,
            } => format!(
                "half-ellipse: span {span:.3} m, rise {rise:.3} m; springing {springing:.3} m, crown {crown:.3} m; axis bearing {bearing:.1}°"
            ),
            SweptKind::ProfiledVault {
                span,
                springing,
                crown,
                bearing,
            } => format!(
                "spline profile: span {span:.3} m at the springing {springing:.3} m, crown {crown:.3} m; axis bearing {bearing:.1}°"
            ),
            SweptKind::Sphere {
                radius,
                springing,
                crown,
                axis: a,
            } => format!(
                "R {radius:.3} m, centre at {springing:.3} m, crown {crown:.3} m; {}",
                axis(a)
            ),
            SweptKind::PointedDome {
                radius,
                centres_offset,
                diameter,
                springing,
                crown,
                axis: a,
            } => format!(
                "two-centred meridian: arcs of R {radius:.3} m, centres {centres_offset:.3} m apart; diameter {diameter:.3} m; springing {springing:.3} m, crown {crown:.3} m; {}",
                axis(a)
            ),
            SweptKind::Spheroid {
                horizontal_radius,
                vertical_radius,
                springing,
                crown,
                axis: a,
            } => format!(
                "radii {horizontal_radius:.3} m across, {vertical_radius:.3} m up; springing {springing:.3} m, crown {crown:.3} m; {}",
                axis(a)
            ),
            SweptKind::Cone {
                half_angle,
                base_radius,
                springing,
                apex,
                axis: a,
            } => format!(
                "half-angle {half_angle:.2}°, radius {base_radius:.3} m at {springing:.3} m, apex {apex:.3} m; {}",
                axis(a)
            ),
            SweptKind::Revolution {
                base_radius,
                springing,
                crown,
                axis: a,
            } => format!(
                "spline meridian: radius {base_radius:.3} m at the springing {springing:.3} m, crown {crown:.3} m; {}",
                axis(a)
            ),
            SweptKind::Ellipsoid {
                major,
                minor,
                vertical,
                springing,
                crown,
                axis: a,
                bearing,
            } => format!(
                "semi-axes {major:.3} m (bearing {bearing:.1}°), {minor:.3} m, {vertical:.3} m up; springing {springing:.3} m, crown {crown:.3} m; {}",
                axis(a)
            ),
            SweptKind::OvalDome {
                major,
                minor,
                springing,
                crown,
                axis: a,
                bearing,
            } => format!(
                "spline meridian over an elliptical plan {major:.3} × {minor:.3} m (major axis bearing {bearing:.1}°) at the springing {springing:.3} m, crown {crown:.3} m; {}",
                axis(a)
            ),
        }
    }
}

impl FittedShape {
    /// What was fitted, in words ("plane", "cylinder R 5.000 m", "pointed vault R 4.000 m"),
    /// the RMS and the largest distance of the points from it, metres.
    pub fn describe(&self) -> (String, f64, f64) {
        match *self {
            FittedShape::Plane { rms, max } => ("plane".to_owned(), rms, max),
            FittedShape::Cylinder {
                radius, rms, max, ..
            } => (format!("cylinder R {radius:.3} m"), rms, max),
            FittedShape::Swept { kind, rms, max, .. } => (kind.name(), rms, max),
            FittedShape::Free { base, rms, max, .. } => (
                match base {
                    FreeBase::Plane => "free-form (over plane)",
                    FreeBase::Vault => "free-form (over vault)",
                    FreeBase::Revolution => "free-form (over dome)",
                    FreeBase::OvalDome => "free-form (over oval dome)",
                }
                .to_owned(),
                rms,
                max,
            ),
        }
    }

    /// The fit's parameters in the user's words, where there are more than its name gives.
    pub fn details(&self) -> Option<String> {
        match self {
            FittedShape::Swept { kind, .. } => Some(kind.details()),
            FittedShape::Free { base_kind, .. } => Some(format!(
                "through every point; between them on a thin-plate spline of their offsets from the base{}",
                base_kind.map_or(String::new(), |k| format!(
                    ", {}: {}",
                    k.name(),
                    k.details()
                ))
            )),
            _ => None,
        }
    }

    /// RMS of the points about the surface the triangulation used (a free-form surface's
    /// base), metres.
    pub fn rms(&self) -> f64 {
        match *self {
            FittedShape::Plane { rms, .. }
            | FittedShape::Cylinder { rms, .. }
            | FittedShape::Swept { rms, .. }
            | FittedShape::Free { rms, .. } => rms,
        }
    }
}

/// What was made of one surface.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceReport {
    pub surface: String,
    pub node: String,
    pub points: usize,
    pub shape: FittedShape,
    pub openings: Vec<String>,
    /// Triangles of the TIN, before subdivision.
    pub tin_triangles: usize,
}

/// A survey point that is not part of the model, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct LeftOut {
    pub id: String,
    pub reason: String,
}

/// The reconstructed model and its account.
#[derive(Clone, Debug, PartialEq)]
pub struct Reconstruction {
    pub nodes: Vec<ReconstructedNode>,
    pub surfaces: Vec<SurfaceReport>,
    /// Names of the reveal nodes made.
    pub reveals: Vec<String>,
    /// Survey points that are vertices of the model.
    pub points_used: usize,
    pub left_out: Vec<LeftOut>,
    /// `(id, kept id)`: points merged into an earlier one of the same surface.
    pub merged: Vec<(String, String)>,
    pub warnings: Vec<String>,
    pub triangles: usize,
    /// Levels of subdivision made: those asked for, or more for the curved surfaces' facets.
    pub levels: u32,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReconstructError {
    #[error(
        "none of the {0} points has a surface code (such as WALL_EAST_IN): see \"Survey codes\" in the README"
    )]
    NoSurfaces(usize),
    #[error("surface {surface}: {message}")]
    Surface { surface: String, message: String },
    #[error("no surface could be triangulated ({0})")]
    NothingBuilt(String),
    #[error("cancelled")]
    Cancelled,
}

/// The points of one surface, in file order, and its openings' outlines.
#[derive(Default)]
struct SurfaceInput {
    members: Vec<usize>,
    openings: BTreeMap<String, Vec<usize>>,
    /// The points of the surface's outline ([`codes::OUTLINE`]), in file order.
    outline: Vec<usize>,
    /// Whether the surveyor traced this surface's outline (it is the first surface of one of
    /// those points); a surface that only shares outline points (a wall whose foot is on the
    /// floor's outline) keeps its convex hull.
    traced: bool,
}

/// A surface after its fit and triangulation.
struct Built {
    name: String,
    node: String,
    facing: Facing,
    shape: Shape,
    /// Members and their surface coordinates.
    members: Vec<usize>,
    params: Vec<DVec2>,
    openings: BTreeMap<String, Vec<usize>>,
    /// Triangles over global point indices.
    triangles: Vec<[usize; 3]>,
    merged: Vec<(usize, usize)>,
    /// Where the surface goes all the way round (a drum), its chart's period.
    period: Option<f64>,
    /// Normal sign: +1 when the surface faces along its shape's normal (plane normal, away from
    /// the cylinder's axis).
    sign: f64,
    report: SurfaceReport,
}

#[derive(Clone, Debug)]
enum Shape {
    Plane(Plane),
    Cylinder(Cylinder),
    Swept(Arc<Swept>),
    Free(Arc<FreeForm>),
}

impl Shape {
    fn param(&self, p: DVec3) -> DVec2 {
        match self {
            Shape::Plane(pl) => pl.plane_coordinates(p),
            Shape::Cylinder(c) => c.surface_coordinates(p),
            Shape::Swept(s) => s.chart(p),
            Shape::Free(f) => f.chart(p),
        }
    }

    /// The unoriented normal at `p` (the plane's, or away from the axis).
    fn normal(&self, p: DVec3) -> DVec3 {
        match self {
            Shape::Plane(pl) => pl.normal,
            Shape::Cylinder(c) => c.outward(p),
            Shape::Swept(s) => s.normal(p),
            Shape::Free(f) => f.normal(p),
        }
    }

    /// Signed distance of `p` from the surface along its normal.
    fn offset(&self, p: DVec3) -> f64 {
        match self {
            Shape::Plane(pl) => pl.distance(p),
            Shape::Cylinder(c) => c.cylinder_coordinates(p).z - c.radius,
            Shape::Swept(s) => s.distance(p),
            Shape::Free(f) => f.offset(p),
        }
    }

    /// How a subdivided edge's midpoint is placed on this surface.
    fn midpoint(&self) -> Midpoint {
        match self {
            Shape::Plane(_) => Midpoint::Linear,
            Shape::Cylinder(c) => Midpoint::Cylinder(*c),
            Shape::Swept(s) => Midpoint::Swept(s.clone()),
            Shape::Free(f) => Midpoint::Free(f.clone()),
        }
    }

    /// Whether its chart's `x` is arc length across a vault (so TIN edges should run along
    /// it, not across).
    fn is_vault(&self) -> bool {
        match self {
            Shape::Cylinder(_) => true,
            Shape::Swept(s) => !s.sweep.is_revolution(),
            Shape::Free(f) => {
                matches!(&f.base, free_form::Base::Swept(s) if !s.sweep.is_revolution())
            }
            Shape::Plane(_) => false,
        }
    }
}

/// Reconstructs the surfaces `points` outline; positions in the frame of `georef`.
pub fn reconstruct(
    points: &[SurveyPoint],
    georef: &Georef,
    options: &ReconstructOptions,
    progress: &Progress,
) -> Result<Reconstruction, ReconstructError> {
    let local: Vec<DVec3> = points
        .iter()
        .map(|p| georef.to_local_f64(p.position))
        .collect();
    let (inputs, mut left_out) = surfaces_from_codes(points);
    if inputs.is_empty() {
        return Err(ReconstructError::NoSurfaces(points.len()));
    }
    let centre = monument_centre(&inputs, &local);
    progress.set(0.05);
    let fitted = fit_surfaces(&inputs, &local, points, centre, georef, options, progress)?;
    progress.set(0.4);
    let (built, mut warnings) = surfaces_with_area(&inputs, fitted, points, &mut left_out)?;
    warnings.extend(free_surface_warnings(&built, options));
    warnings.extend(forced_kind_warnings(&built, options));
    let (representative, merged) = merged_points(&built, points);
    let mut vertices = Vertices::new(&local);
    let mut patches = surface_patches(&built, &mut vertices);
    let reveals = reveal_patches(&built, &representative, &mut vertices, &mut warnings);
    let reveal_names: Vec<String> = reveals.iter().map(|r| r.node.clone()).collect();
    patches.extend(reveals);
    if progress.is_cancelled() {
        return Err(ReconstructError::Cancelled);
    }
    wind_to_face(&mut patches, &vertices.positions, &built);
    progress.set(0.5);
    let levels = match options.facet_tolerance_m {
        Some(tolerance) => options
            .subdivide
            .max(levels_for_facets(&patches, &vertices.positions, tolerance).min(MAX_FACET_LEVELS)),
        None => options.subdivide,
    };
    subdivide_patches(&mut vertices.positions, &mut patches, levels);
    if progress.is_cancelled() {
        return Err(ReconstructError::Cancelled);
    }
    progress.set(0.8);
    let nodes = nodes_of(&patches, &vertices.positions, &built, options);
    let used = points_on_triangles(&patches, &vertices.by_point, points.len());
    leave_out_points_off_triangles(&built, &used, &representative, points, &mut left_out);
    let triangles = nodes.iter().map(|n| n.mesh.triangle_count()).sum();
    progress.set(1.0);
    Ok(Reconstruction {
        nodes,
        surfaces: surface_reports(&built),
        reveals: reveal_names,
        points_used: used.iter().filter(|u| **u).count(),
        left_out,
        merged,
        warnings,
        triangles,
        levels,
    })
}

/// The levels of subdivision after which the edges of curved patches, all but the longest
/// twentieth, are no farther from their surface than `tolerance`: each level halves an edge,
/// which quarters its sagitta (the distance between its straight and its surface midpoint).
fn levels_for_facets(patches: &[NodePatch], vertices: &[DVec3], tolerance: f64) -> u32 {
    let mut sagittas = Vec::new();
    for p in patches.iter().filter(|p| p.patch.rule != Midpoint::Linear) {
        for t in &p.patch.triangles {
            for k in 0..3 {
                let (a, b) = (vertices[t[k] as usize], vertices[t[(k + 1) % 3] as usize]);
                let sagitta = p.patch.rule.between(a, b).distance((a + b) * 0.5);
                if sagitta.is_finite() {
                    sagittas.push(sagitta);
                }
            }
        }
    }
    if sagittas.is_empty() || tolerance <= 0.0 {
        return 0;
    }
    sagittas.sort_by(f64::total_cmp);
    let typical = sagittas[(sagittas.len() * 19 / 20).min(sagittas.len() - 1)];
    if typical <= tolerance {
        return 0;
    }
    (typical / tolerance).log(4.0).ceil() as u32
}

/// The surfaces the points' codes name, in order of name, each with its points in file order
/// and its openings' outlines (an opening is in the first surface its points name, as
/// [`codes`] has it); a point whose code names no surface is left out.
fn surfaces_from_codes(points: &[SurveyPoint]) -> (Vec<(String, SurfaceInput)>, Vec<LeftOut>) {
    let mut left_out = Vec::new();
    let mut inputs: BTreeMap<String, SurfaceInput> = BTreeMap::new();
    for (i, p) in points.iter().enumerate() {
        let Some(code) = PointCode::parse(&p.code) else {
            left_out.push(LeftOut {
                id: p.id.clone(),
                reason: format!("its code `{}` names no surface", p.code),
            });
            continue;
        };
        for (k, s) in code.surfaces.iter().enumerate() {
            let input = inputs.entry(s.clone()).or_default();
            if input.members.last() != Some(&i) {
                input.members.push(i);
            }
            match &code.opening {
                // A point on the edge between surfaces (a groin) is on each one's outline.
                Some(o) if o == codes::OUTLINE => {
                    input.outline.push(i);
                    input.traced |= k == 0;
                }
                Some(o) if k == 0 => {
                    input.openings.entry(o.clone()).or_default().push(i);
                }
                _ => {}
            }
        }
    }
    (inputs.into_iter().collect(), left_out)
}

/// The monument's middle, which `_IN` faces look towards: the mean of the surfaces' points (a
/// point on several surfaces counts for each).
fn monument_centre(inputs: &[(String, SurfaceInput)], local: &[DVec3]) -> DVec3 {
    let coded: Vec<usize> = inputs
        .iter()
        .flat_map(|(_, s)| s.members.iter().copied())
        .collect();
    coded.iter().map(|&i| local[i]).sum::<DVec3>() / coded.len() as f64
}

/// Fits, orients and triangulates every surface ([`build_surface`]), on all cores; `None` for a
/// surface that spans no area. Where several fail, the first by name is the error, so the
/// message does not depend on the threads.
fn fit_surfaces(
    inputs: &[(String, SurfaceInput)],
    local: &[DVec3],
    points: &[SurveyPoint],
    centre: DVec3,
    georef: &Georef,
    options: &ReconstructOptions,
    progress: &Progress,
) -> Result<Vec<Option<Built>>, ReconstructError> {
    let results: Vec<Result<Option<Built>, ReconstructError>> = inputs
        .par_iter()
        .map(|(name, input)| {
            if progress.is_cancelled() {
                return Err(ReconstructError::Cancelled);
            }
            build_surface(name, input, local, points, centre, georef, options)
        })
        .collect();
    if progress.is_cancelled() {
        return Err(ReconstructError::Cancelled);
    }
    results.into_iter().collect()
}

/// The surfaces that span an area, and a warning for each that does not, whose points are left
/// out so the account still names every point. None spanning an area is an error.
fn surfaces_with_area(
    inputs: &[(String, SurfaceInput)],
    fitted: Vec<Option<Built>>,
    points: &[SurveyPoint],
    left_out: &mut Vec<LeftOut>,
) -> Result<(Vec<Built>, Vec<String>), ReconstructError> {
    let mut warnings = Vec::new();
    let mut built = Vec::new();
    for ((name, input), b) in inputs.iter().zip(fitted) {
        match b {
            Some(b) => built.push(b),
            None => {
                warnings.push(format!(
                    "surface {name}: its {} point{} span no area; left out",
                    input.members.len(),
                    if input.members.len() == 1 { "" } else { "s" }
                ));
                for &i in &input.members {
                    left_out.push(LeftOut {
                        id: points[i].id.clone(),
                        reason: format!("surface {name} spans no area"),
                    });
                }
            }
        }
    }
    if built.is_empty() {
        return Err(ReconstructError::NothingBuilt(warnings.join("; ")));
    }
    Ok((built, warnings))
}

/// A warning for each surface that no fit describes within tolerance: it is modelled
/// free-form, which the user should know.
fn free_surface_warnings(built: &[Built], options: &ReconstructOptions) -> Vec<String> {
    let mut warnings = Vec::new();
    for b in built {
        if let FittedShape::Free {
            base,
            rms,
            plane_rms,
            ..
        } = b.report.shape
        {
            let over = match base {
                FreeBase::Plane => "its plane",
                FreeBase::Vault => "the nearest vault",
                FreeBase::Revolution => "the nearest surface of revolution",
                FreeBase::OvalDome => "the nearest oval dome",
            };
            warnings.push(format!(
                "surface {}: no plane, cylinder, vault or dome within {:.1} mm (plane RMS {:.1} mm); modelled free-form over {over} (RMS {:.1} mm from it), through every point",
                b.name,
                options.flat_tolerance_m * 1e3,
                plane_rms * 1e3,
                rms * 1e3
            ));
        }
    }
    warnings
}

/// A warning for each surface made as the kind the user asked for where that kind does not
/// describe it within tolerance, or could not be fitted; and for each asked-for surface the
/// survey does not have.
fn forced_kind_warnings(built: &[Built], options: &ReconstructOptions) -> Vec<String> {
    let mut warnings = Vec::new();
    for (name, kind) in &options.kinds {
        let Some(b) = built.iter().find(|b| &b.name == name) else {
            warnings.push(format!(
                "surface {name} was asked to be a {} but the survey has no such surface",
                kind.label()
            ));
            continue;
        };
        let made = match b.report.shape {
            FittedShape::Plane { .. } => SurfaceKind::Plane,
            FittedShape::Cylinder { .. } => SurfaceKind::Cylinder,
            FittedShape::Swept { kind, .. } => match kind {
                SweptKind::PointedVault { .. }
                | SweptKind::EllipticalVault { .. }
                | SweptKind::ProfiledVault { .. } => SurfaceKind::Vault,
                _ => SurfaceKind::Dome,
            },
            FittedShape::Free { .. } => SurfaceKind::FreeForm,
        };
        let rms = b.report.shape.rms();
        if made != *kind {
            warnings.push(format!(
                "surface {name}: it cannot be fitted as a {}; made {} instead",
                kind.label(),
                b.report.shape.describe().0
            ));
        } else if *kind != SurfaceKind::FreeForm && rms > options.flat_tolerance_m {
            warnings.push(format!(
                "surface {name}: made a {} as asked, {:.1} mm RMS from it (above the {:.1} mm tolerance)",
                kind.label(),
                rms * 1e3,
                options.flat_tolerance_m * 1e3
            ));
        }
    }
    warnings
}

/// The points the surfaces' triangulations merged into an earlier one: each one's kept point,
/// and the pairs of their ids for the account, sorted, once each.
fn merged_points(
    built: &[Built],
    points: &[SurveyPoint],
) -> (HashMap<usize, usize>, Vec<(String, String)>) {
    let mut representative = HashMap::new();
    let mut ids = Vec::new();
    for b in built {
        for &(m, k) in &b.merged {
            representative.insert(m, k);
            ids.push((points[m].id.clone(), points[k].id.clone()));
        }
    }
    ids.sort();
    ids.dedup();
    (representative, ids)
}

/// The model's vertices, which all patches share so that surfaces shot at the same points meet
/// without cracks: one per survey point, in the order the patches first use them (triangles
/// use a merged point's kept point), and those made between them.
struct Vertices<'a> {
    /// The survey points in the local frame.
    local: &'a [DVec3],
    by_point: HashMap<usize, u32>,
    positions: Vec<DVec3>,
}

impl<'a> Vertices<'a> {
    fn new(local: &'a [DVec3]) -> Self {
        Vertices {
            local,
            by_point: HashMap::new(),
            positions: Vec::new(),
        }
    }

    /// The vertex of survey point `i`, made when first asked for.
    fn of_point(&mut self, i: usize) -> u32 {
        let (local, positions) = (self.local, &mut self.positions);
        *self.by_point.entry(i).or_insert_with(|| {
            positions.push(local[i]);
            (positions.len() - 1) as u32
        })
    }

    /// A vertex at `p` that is no survey point.
    fn add(&mut self, p: DVec3) -> u32 {
        self.positions.push(p);
        (self.positions.len() - 1) as u32
    }
}

/// One patch per surface, charted in the surface's own coordinates. Curved surfaces come first,
/// then planes (reveals follow): subdivided, a vault's midpoints then win on the edges it shares with
/// a wall, which follows the vault's curve instead of opening a crack.
fn surface_patches(built: &[Built], vertices: &mut Vertices<'_>) -> Vec<NodePatch> {
    let mut order: Vec<usize> = (0..built.len()).collect();
    order.sort_by_key(|&k| (matches!(built[k].shape, Shape::Plane(_)), k));
    let mut patches = Vec::new();
    for &k in &order {
        let b = &built[k];
        let mut chart = HashMap::new();
        let triangles: Vec<[u32; 3]> = b
            .triangles
            .iter()
            .map(|t| t.map(|i| vertices.of_point(i)))
            .collect();
        for (j, &i) in b.members.iter().enumerate() {
            chart.insert(vertices.of_point(i), b.params[j]);
        }
        let rule = b.shape.midpoint();
        patches.push(NodePatch {
            node: b.node.clone(),
            kind: Kind::Surface(k),
            patch: Patch {
                triangles,
                rule,
                chart,
                period: b.period,
            },
        });
    }
    patches
}

/// The reveal of every opening in a wall whose other face is surveyed, each its own node named
/// after the opening. Outlined on both faces, it is made once, from the inside face, between
/// the two outlines; outlined on one face only, through the wall from that outline. An opening
/// in a wall whose other face is not surveyed gets no reveal but a warning.
fn reveal_patches(
    built: &[Built],
    representative: &HashMap<usize, usize>,
    vertices: &mut Vertices<'_>,
    warnings: &mut Vec<String>,
) -> Vec<NodePatch> {
    let by_name: HashMap<&str, usize> = built
        .iter()
        .enumerate()
        .map(|(k, b)| (b.name.as_str(), k))
        .collect();
    let mut reveals = Vec::new();
    for (k, b) in built.iter().enumerate() {
        for (opening, ring) in &b.openings {
            let other = codes::other_face(&b.name).and_then(|o| by_name.get(o.as_str()).copied());
            let Some(o) = other else {
                if codes::other_face(&b.name).is_some() {
                    warnings.push(format!(
                        "opening {opening} in {}: its other face ({}) is not surveyed, so the opening has no reveal",
                        b.name,
                        codes::other_face(&b.name).unwrap_or_default()
                    ));
                }
                continue;
            };
            let other_ring = built[o].openings.get(opening);
            if other_ring.is_some() && b.facing == Facing::Outside {
                continue; // made from the inside face
            }
            let ring: Vec<usize> = dedup_ring(ring, representative);
            if ring.len() < 3 {
                continue;
            }
            let patch = match other_ring {
                Some(r2) => {
                    let r2 = dedup_ring(r2, representative);
                    if r2.len() < 3 {
                        continue;
                    }
                    reveal_between_outlines(&ring, &r2, &b.shape, vertices)
                }
                None => reveal_through_wall(&ring, b, &built[o], vertices),
            };
            let local = vertices.local;
            reveals.push(NodePatch {
                node: opening.to_ascii_lowercase(),
                kind: Kind::Reveal {
                    surface: k,
                    axis_through: ring.iter().map(|&i| local[i]).sum::<DVec3>() / ring.len() as f64,
                },
                patch,
            });
        }
    }
    reveals
}

/// The reveal of an opening outlined on both faces of its wall: a strip zipped between the
/// outline `ring` on this face (`shape`) and `other_ring` on the other.
fn reveal_between_outlines(
    ring: &[usize],
    other_ring: &[usize],
    shape: &Shape,
    vertices: &mut Vertices<'_>,
) -> Patch {
    let a: Vec<u32> = ring.iter().map(|&i| vertices.of_point(i)).collect();
    let c: Vec<u32> = other_ring.iter().map(|&i| vertices.of_point(i)).collect();
    loft(&vertices.positions, &a, &c, shape)
}

/// The reveal of an opening outlined on one face of its wall only: the outline `ring` on `face`
/// pushed through the wall by its mean distance from the other face's surface, the wall's
/// thickness there.
fn reveal_through_wall(
    ring: &[usize],
    face: &Built,
    other_face: &Built,
    vertices: &mut Vertices<'_>,
) -> Patch {
    let a: Vec<u32> = ring.iter().map(|&i| vertices.of_point(i)).collect();
    let local = vertices.local;
    let thickness = ring
        .iter()
        .map(|&i| other_face.shape.offset(local[i]).abs())
        .sum::<f64>()
        / ring.len() as f64;
    let c: Vec<u32> = ring
        .iter()
        .map(|&i| {
            let p = local[i];
            let n = face.shape.normal(p) * face.sign;
            vertices.add(p - n * thickness)
        })
        .collect();
    loft(&vertices.positions, &a, &c, &face.shape)
}

/// Winds every triangle to face its side ([`facing_at`]), so front faces are the ones the
/// normals say.
fn wind_to_face(patches: &mut [NodePatch], vertices: &[DVec3], built: &[Built]) {
    for p in patches {
        for t in &mut p.patch.triangles {
            let [a, b, c] = t.map(|i| vertices[i as usize]);
            let face = (b - a).cross(c - a);
            let want = facing_at(p.kind, built, (a + b + c) / 3.0);
            if face.dot(want) < 0.0 {
                t.swap(1, 2);
            }
        }
    }
}

/// Subdivides every patch `levels` times ([`subdivide`]), in the patches' order, which decides
/// whose midpoint a shared edge gets.
fn subdivide_patches(vertices: &mut Vec<DVec3>, patches: &mut [NodePatch], levels: u32) {
    let mut plain: Vec<Patch> = patches.iter().map(|p| p.patch.clone()).collect();
    subdivide::subdivide(vertices, &mut plain, levels);
    for (p, s) in patches.iter_mut().zip(plain) {
        p.patch = s;
    }
}

/// The model's nodes, in the order their first patch was made: each patch's mesh
/// ([`patch_mesh`]) appended to its node as one lightmap chart.
fn nodes_of(
    patches: &[NodePatch],
    vertices: &[DVec3],
    built: &[Built],
    options: &ReconstructOptions,
) -> Vec<ReconstructedNode> {
    let mut nodes: Vec<ReconstructedNode> = Vec::new();
    for p in patches {
        let mesh = patch_mesh(p.kind, &p.patch, vertices, built, options);
        let node = match nodes.iter_mut().position(|n| n.name == p.node) {
            Some(k) => &mut nodes[k],
            None => {
                nodes.push(ReconstructedNode {
                    name: p.node.clone(),
                    mesh: Mesh::default(),
                    charts: Vec::new(),
                });
                nodes.last_mut().expect("just pushed")
            }
        };
        let start = node.mesh.positions.len() as u32;
        node.mesh.append(&mesh);
        node.charts.push(start..node.mesh.positions.len() as u32);
    }
    nodes
}

/// What was made of each surface, its openings in order of name.
fn surface_reports(built: &[Built]) -> Vec<SurfaceReport> {
    let mut surfaces: Vec<SurfaceReport> = built.iter().map(|b| b.report.clone()).collect();
    for s in &mut surfaces {
        s.openings.sort();
    }
    surfaces
}

/// For each survey point, whether its vertex (`vertex_of`) is a corner of a triangle of the
/// model.
fn points_on_triangles(
    patches: &[NodePatch],
    vertex_of: &HashMap<usize, u32>,
    count: usize,
) -> Vec<bool> {
    let on_triangle: std::collections::HashSet<u32> = patches
        .iter()
        .flat_map(|p| p.patch.triangles.iter().flatten().copied())
        .collect();
    let mut used = vec![false; count];
    for (&i, &v) in vertex_of {
        used[i] = on_triangle.contains(&v);
    }
    used
}

/// Leaves out, once each, the points of a surface that are on no triangle (not `used`), other
/// than merged ones: points inside an opening's outline, or otherwise not on any triangle.
fn leave_out_points_off_triangles(
    built: &[Built],
    used: &[bool],
    representative: &HashMap<usize, usize>,
    points: &[SurveyPoint],
    left_out: &mut Vec<LeftOut>,
) {
    for b in built {
        for &i in &b.members {
            if !used[i]
                && !representative.contains_key(&i)
                && !left_out.iter().any(|l| l.id == points[i].id)
            {
                left_out.push(LeftOut {
                    id: points[i].id.clone(),
                    reason: format!(
                        "it lies inside an opening of {} (or outside its outline) and is on no triangle",
                        b.name
                    ),
                });
            }
        }
    }
}

/// What a patch is, for its normals.
#[derive(Clone, Copy, Debug)]
enum Kind {
    Surface(usize),
    Reveal { surface: usize, axis_through: DVec3 },
}

/// A patch and the node it is part of.
struct NodePatch {
    node: String,
    kind: Kind,
    patch: Patch,
}

/// The direction a triangle at `p` should face.
fn facing_at(kind: Kind, built: &[Built], p: DVec3) -> DVec3 {
    match kind {
        Kind::Surface(k) => built[k].shape.normal(p) * built[k].sign,
        Kind::Reveal {
            surface,
            axis_through,
        } => {
            // Into the opening: towards its axis, across the wall.
            let n = built[surface].shape.normal(p);
            let to_axis = axis_through - p;
            to_axis - n * to_axis.dot(n)
        }
    }
}

fn dedup_ring(ring: &[usize], representative: &HashMap<usize, usize>) -> Vec<usize> {
    let mut r: Vec<usize> = ring
        .iter()
        .map(|i| *representative.get(i).unwrap_or(i))
        .collect();
    r.dedup();
    while r.len() > 1 && r.first() == r.last() {
        r.pop();
    }
    r
}

/// A surface's outline from its outline points (file indices, in file order) at chart
/// positions `at`: the runs of rows shot one after another, each in the order shot, joined
/// from the first, each next run the one whose end is nearest the last point, entered from
/// that end.
fn outline_ring(points: &[usize], at: &dyn Fn(usize) -> DVec2) -> Vec<usize> {
    let mut runs: Vec<Vec<usize>> = Vec::new();
    for &i in points {
        match runs.last_mut() {
            Some(run) if run.last().is_some_and(|&l| l + 1 == i) => run.push(i),
            _ => runs.push(vec![i]),
        }
    }
    if runs.is_empty() {
        return Vec::new();
    }
    let mut ring = runs.remove(0);
    while !runs.is_empty() {
        let end = at(*ring.last().expect("runs are not empty"));
        let (k, reversed) = runs
            .iter()
            .enumerate()
            .flat_map(|(k, r)| {
                [
                    (k, false, at(r[0]).distance(end)),
                    (
                        k,
                        true,
                        at(*r.last().expect("runs are not empty")).distance(end),
                    ),
                ]
            })
            .min_by(|a, b| a.2.total_cmp(&b.2).then(a.0.cmp(&b.0)))
            .map(|(k, rev, _)| (k, rev))
            .expect("runs are not empty");
        let mut run = runs.remove(k);
        if reversed {
            run.reverse();
        }
        ring.extend(run);
    }
    ring
}

/// Fits, orients and triangulates one surface; `None` if it spans no area.
fn build_surface(
    name: &str,
    input: &SurfaceInput,
    local: &[DVec3],
    points: &[SurveyPoint],
    centre: DVec3,
    georef: &Georef,
    options: &ReconstructOptions,
) -> Result<Option<Built>, ReconstructError> {
    let pts: Vec<DVec3> = input.members.iter().map(|&i| local[i]).collect();
    let Some(mut plane) = fit::fit_plane(&pts) else {
        return Ok(None);
    };
    let (node, facing) = codes::node_of(name);
    let toward_centre = |n: DVec3, p: DVec3| n.dot(centre - p);
    let mut shape = Shape::Plane(plane);
    let mut fitted = FittedShape::Plane {
        rms: plane.rms,
        max: plane.max,
    };
    let forced = options.kinds.get(name).copied();
    let curved = match forced {
        Some(SurfaceKind::Plane) => false,
        Some(_) => true,
        None => plane.rms > options.flat_tolerance_m,
    };
    if curved {
        let cylinder = fit::fit_cylinder(&pts);
        let tolerance = match forced {
            Some(SurfaceKind::Cylinder) => f64::INFINITY,
            Some(_) => f64::NEG_INFINITY,
            None => options.flat_tolerance_m,
        };
        if let Some(c) = cylinder
            && c.rms <= tolerance
        {
            shape = Shape::Cylinder(c);
            fitted = FittedShape::Cylinder {
                radius: c.radius,
                rms: c.rms,
                max: c.max,
                plane_rms: plane.rms,
            };
        } else {
            (shape, fitted) = curved_surface(
                &pts,
                plane,
                cylinder.map(|c| c.axis),
                georef,
                options.flat_tolerance_m,
                forced,
            );
        }
    }
    // Which way the surface faces: summed over its points, so one odd point cannot turn it.
    let score: f64 = pts.iter().map(|&p| toward_centre(shape.normal(p), p)).sum();
    let mut sign = match facing {
        Facing::Inside => score.signum(),
        Facing::Outside => -score.signum(),
        Facing::Unsaid => match &shape {
            Shape::Plane(p) if p.normal.y.abs() > 0.7 => p.normal.y.signum(),
            _ => score.signum(),
        },
    };
    if sign == 0.0 {
        sign = 1.0;
    }
    if let Shape::Plane(p) = &shape
        && sign < 0.0
    {
        plane = p.flipped();
        shape = Shape::Plane(plane);
        sign = 1.0;
    }
    let params: Vec<DVec2> = pts.iter().map(|&p| shape.param(p)).collect();
    let index_of: HashMap<usize, usize> = input
        .members
        .iter()
        .enumerate()
        .map(|(j, &i)| (i, j))
        .collect();
    let openings: Vec<Vec<usize>> = input
        .openings
        .values()
        .map(|ring| ring.iter().map(|i| index_of[i]).collect())
        .collect();
    let period = match &shape {
        Shape::Cylinder(c) if goes_round(&params, c.radius) => {
            Some(std::f64::consts::TAU * c.radius)
        }
        _ => None,
    };
    let outer: Vec<usize> = if input.traced {
        outline_ring(&input.outline, &|i| params[index_of[&i]])
            .into_iter()
            .map(|i| index_of[&i])
            .collect()
    } else {
        Vec::new()
    };
    let tin = match period {
        Some(p) => tin::triangulate_round(
            &params,
            p,
            &openings,
            options.edge_tolerance_m,
            options.merge_distance_m,
        ),
        None => tin::triangulate(
            &params,
            (outer.len() >= 3).then_some(outer.as_slice()),
            &openings,
            options.edge_tolerance_m,
            options.merge_distance_m,
        ),
    }
    .map_err(|e| ReconstructError::Surface {
        surface: name.to_owned(),
        message: match e {
            tin::TinError::Crossing(a, b) => {
                let (ga, gb) = (input.members[a], input.members[b]);
                let of = if input.outline.contains(&ga) && input.outline.contains(&gb) {
                    format!(" of {}", codes::OUTLINE)
                } else {
                    input
                        .openings
                        .iter()
                        .find(|(_, r)| r.contains(&ga) && r.contains(&gb))
                        .map_or(String::new(), |(o, _)| format!(" of {o}"))
                };
                format!(
                    "the outline edge{of} from {} to {} crosses another outline or the surface's edge; check the order the points were shot in",
                    points[ga].id, points[gb].id
                )
            }
            tin::TinError::Coordinate(p) => format!("a point cannot be triangulated at {p:?}"),
        },
    })?;
    let mut tin = tin;
    if shape.is_vault() && period.is_none() {
        // On a vault a chord strays from the arch by its span across it (arc length), not
        // along it.
        tin::flip_edges(&params, &mut tin, &openings, |a, b| {
            (params[a].x - params[b].x).abs()
        });
    }
    if tin.triangles.is_empty() {
        return Ok(None);
    }
    let triangles: Vec<[usize; 3]> = tin
        .triangles
        .iter()
        .map(|t| t.map(|j| input.members[j]))
        .collect();
    let merged = tin
        .merged
        .iter()
        .map(|&(m, k)| (input.members[m], input.members[k]))
        .collect();
    Ok(Some(Built {
        name: name.to_owned(),
        report: SurfaceReport {
            surface: name.to_owned(),
            node: node.clone(),
            points: input.members.len(),
            shape: fitted,
            openings: input.openings.keys().cloned().collect(),
            tin_triangles: triangles.len(),
        },
        node,
        facing,
        shape,
        members: input.members.clone(),
        params,
        openings: input.openings.clone(),
        triangles,
        merged,
        period,
        sign,
    }))
}

/// Whether a cylinder's points go all the way round it (a drum, not a vault): the gap across
/// its chart's seam is no wider than twice the widest gap between its points' columns.
fn goes_round(params: &[DVec2], radius: f64) -> bool {
    let mut x: Vec<f64> = params.iter().map(|p| p.x).collect();
    if x.len() < 3 {
        return false;
    }
    x.sort_by(f64::total_cmp);
    let widest = x.windows(2).map(|w| w[1] - w[0]).fold(0.0f64, f64::max);
    let seam = std::f64::consts::TAU * radius - (x[x.len() - 1] - x[0]);
    seam <= 2.0 * widest
}

/// The surface of points that are neither flat nor a cylinder within `tolerance`: the simplest
/// swept vault or dome within it (fewest parameters, then least RMS), else free-form over the
/// nearest smooth surface — the spline-profiled sweep where it is clearly nearer than the
/// `plane`.
fn curved_surface(
    pts: &[DVec3],
    plane: Plane,
    cylinder_axis: Option<DVec3>,
    georef: &Georef,
    tolerance: f64,
    forced: Option<SurfaceKind>,
) -> (Shape, FittedShape) {
    let mut fits = swept::fit_swept(pts, cylinder_axis);
    // A vault or dome the user asked for is the best of its kind, within tolerance or not.
    fits.retain(|f| match forced {
        Some(SurfaceKind::Vault) => !f.swept.sweep.is_revolution(),
        Some(SurfaceKind::Dome) => f.swept.sweep.is_revolution(),
        _ => true,
    });
    let complexity = |m: Model| match m {
        Model::CentredCircle | Model::Line => 2,
        Model::Ellipse | Model::Circle => 3,
        Model::Spline => 4,
    };
    let by_simplicity = |a: &&SweptFit, b: &&SweptFit| {
        complexity(a.model)
            .cmp(&complexity(b.model))
            .then(a.rms.total_cmp(&b.rms))
    };
    let simplest = match forced {
        Some(SurfaceKind::FreeForm) => None,
        Some(SurfaceKind::Vault | SurfaceKind::Dome) => fits
            .iter()
            .filter(|f| f.rms <= tolerance)
            .min_by(by_simplicity)
            .or_else(|| fits.iter().min_by(|a, b| a.rms.total_cmp(&b.rms))),
        _ => fits
            .iter()
            .filter(|f| f.rms <= tolerance)
            .min_by(by_simplicity),
    };
    if let Some(f) = simplest {
        return (
            Shape::Swept(Arc::new(f.swept.clone())),
            FittedShape::Swept {
                kind: swept_kind(f, georef),
                rms: f.rms,
                max: f.max,
                plane_rms: plane.rms,
            },
        );
    }
    let nearest = fits
        .iter()
        .filter(|f| f.model == Model::Spline)
        .min_by(|a, b| a.rms.total_cmp(&b.rms))
        .filter(|f| f.rms < 0.5 * plane.rms || forced.is_some() && f.rms < plane.rms);
    let (base, kind, base_kind, rms, max) = match nearest {
        Some(f) => (
            free_form::Base::Swept(f.swept.clone()),
            match f.swept.sweep {
                _ if !f.swept.sweep.is_revolution() => FreeBase::Vault,
                s if s.squash() != 1.0 => FreeBase::OvalDome,
                _ => FreeBase::Revolution,
            },
            Some(swept_kind(f, georef)),
            f.rms,
            f.max,
        ),
        None => (
            free_form::Base::Plane(plane),
            FreeBase::Plane,
            None,
            plane.rms,
            plane.max,
        ),
    };
    (
        Shape::Free(Arc::new(FreeForm::new(base, pts))),
        FittedShape::Free {
            base: kind,
            base_kind,
            rms,
            max,
            plane_rms: plane.rms,
        },
    )
}

/// A swept fit in the words of its design, heights and plan positions in the CRS.
fn swept_kind(f: &SweptFit, georef: &Georef) -> SweptKind {
    let star = f.swept.springing_height();
    let height = |y: f64| georef.to_crs_f64(DVec3::new(0.0, star + y, 0.0)).h;
    // The crown is where the profile meets the axis, whatever its shape.
    let (spring_r, crown_y) = f.swept.springing_and_crown();
    match f.swept.sweep {
        swept::Sweep::Extrusion { axis, .. } => {
            let bearing = axis.x.atan2(-axis.z).to_degrees().rem_euclid(180.0);
            match (&f.swept.profile, f.model) {
                (Profile::Circle { centre, radius }, _) => SweptKind::PointedVault {
                    radius: *radius,
                    centres_offset: -2.0 * centre.x,
                    span: 2.0 * (centre.x + radius),
                    springing: height(centre.y),
                    crown: height(crown_y),
                    bearing,
                },
                (Profile::Ellipse { centre_y, a, b }, _) => SweptKind::EllipticalVault {
                    span: 2.0 * a,
                    rise: *b,
                    springing: height(*centre_y),
                    crown: height(crown_y),
                    bearing,
                },
                _ => SweptKind::ProfiledVault {
                    span: 2.0 * spring_r,
                    springing: height(0.0),
                    crown: height(crown_y),
                    bearing,
                },
            }
        }
        swept::Sweep::Revolution {
            origin, e1, squash, ..
        } if squash != 1.0 => {
            let en = georef.to_crs_f64(origin);
            let axis = [en.e, en.n];
            let bearing = e1.x.atan2(-e1.z).to_degrees().rem_euclid(180.0);
            match &f.swept.profile {
                Profile::Ellipse { centre_y, a, b } => SweptKind::Ellipsoid {
                    major: *a,
                    minor: a * squash,
                    vertical: *b,
                    springing: height(*centre_y),
                    crown: height(crown_y),
                    axis,
                    bearing,
                },
                _ => SweptKind::OvalDome {
                    major: spring_r,
                    minor: spring_r * squash,
                    springing: height(0.0),
                    crown: height(crown_y),
                    axis,
                    bearing,
                },
            }
        }
        swept::Sweep::Revolution { origin, .. } => {
            let en = georef.to_crs_f64(origin);
            let axis = [en.e, en.n];
            match (&f.swept.profile, f.model) {
                (Profile::Circle { centre, radius }, Model::CentredCircle) => SweptKind::Sphere {
                    radius: *radius,
                    springing: height(centre.y),
                    crown: height(crown_y),
                    axis,
                },
                (Profile::Circle { centre, radius }, _) => SweptKind::PointedDome {
                    radius: *radius,
                    centres_offset: -2.0 * centre.x,
                    diameter: 2.0 * (centre.x + radius),
                    springing: height(centre.y),
                    crown: height(crown_y),
                    axis,
                },
                (Profile::Ellipse { centre_y, a, b }, _) => SweptKind::Spheroid {
                    horizontal_radius: *a,
                    vertical_radius: *b,
                    springing: height(*centre_y),
                    crown: height(crown_y),
                    axis,
                },
                (Profile::Line { apex, slope }, _) => SweptKind::Cone {
                    half_angle: (1.0 / slope).atan().to_degrees(),
                    base_radius: apex / slope,
                    springing: height(0.0),
                    apex: height(*apex),
                    axis,
                },
                _ => SweptKind::Revolution {
                    base_radius: spring_r,
                    springing: height(0.0),
                    crown: height(crown_y),
                    axis,
                },
            }
        }
    }
}

/// The reveal between two closed outlines `a` (this face) and `b` (the other face), zipped by
/// arc length: at each step the outline whose next point is nearer, as a fraction of its
/// length, advances. Both are oriented alike in `shape`'s coordinates and `b` starts at its
/// point nearest `a`'s first.
fn loft(vertices: &[DVec3], a: &[u32], b: &[u32], shape: &Shape) -> Patch {
    let flat = |ring: &[u32]| -> Vec<DVec2> {
        ring.iter()
            .map(|&v| shape.param(vertices[v as usize]))
            .collect()
    };
    let area = |q: &[DVec2]| {
        (0..q.len())
            .map(|k| q[k].perp_dot(q[(k + 1) % q.len()]))
            .sum::<f64>()
    };
    let mut a = a.to_vec();
    let mut b = b.to_vec();
    if area(&flat(&a)) < 0.0 {
        a.reverse();
    }
    if area(&flat(&b)) < 0.0 {
        b.reverse();
    }
    let a0 = shape.param(vertices[a[0] as usize]);
    let start = flat(&b)
        .iter()
        .enumerate()
        .min_by(|x, y| x.1.distance(a0).total_cmp(&y.1.distance(a0)))
        .map_or(0, |(k, _)| k);
    b.rotate_left(start);
    let lengths = |ring: &[u32]| -> Vec<f64> {
        let mut acc = vec![0.0];
        for k in 0..ring.len() {
            let (p, q) = (
                vertices[ring[k] as usize],
                vertices[ring[(k + 1) % ring.len()] as usize],
            );
            acc.push(acc[k] + p.distance(q));
        }
        acc
    };
    let (la, lb) = (lengths(&a), lengths(&b));
    let (ta, tb) = (la[a.len()].max(1e-12), lb[b.len()].max(1e-12));
    let depth = a
        .iter()
        .zip(b.iter())
        .map(|(&x, &y)| vertices[x as usize].distance(vertices[y as usize]))
        .sum::<f64>()
        / a.len().min(b.len()) as f64;
    let mut chart = HashMap::new();
    for (k, &v) in a.iter().enumerate() {
        chart.insert(v, DVec2::new(la[k], 0.0));
    }
    for (k, &v) in b.iter().enumerate() {
        chart.entry(v).or_insert(DVec2::new(lb[k] * ta / tb, depth));
    }
    let (mut i, mut j) = (0usize, 0usize);
    let mut triangles = Vec::with_capacity(a.len() + b.len());
    let (n, m) = (a.len(), b.len());
    while i < n || j < m {
        let advance_a = j >= m || (i < n && la[i + 1] / ta <= lb[j + 1] / tb);
        let (ai, bj) = (a[i % n], b[j % m]);
        if advance_a {
            triangles.push([ai, a[(i + 1) % n], bj]);
            i += 1;
        } else {
            triangles.push([ai, b[(j + 1) % m], bj]);
            j += 1;
        }
    }
    triangles.retain(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2]);
    // The chart goes once round the opening: its `x` wraps at the ring's length.
    Patch {
        triangles,
        rule: Midpoint::Linear,
        chart,
        period: Some(ta),
    }
}

/// The patch's own vertices, normals and UVs.
fn patch_mesh(
    kind: Kind,
    patch: &Patch,
    vertices: &[DVec3],
    built: &[Built],
    options: &ReconstructOptions,
) -> Mesh {
    // A vertex, and whether it is the copy at the chart's far end (a wrapping chart's seam).
    let mut local_of: HashMap<(u32, bool), u32> = HashMap::new();
    let mut mesh = Mesh::default();
    let tile = options.texture_tile_m.max(1e-6);
    let chart_of = |v: u32| patch.chart.get(&v).copied().unwrap_or_default();
    for t in &patch.triangles {
        // A triangle across the seam of a wrapping chart takes its vertices near the start
        // at the far end instead, so that it does not span the chart backwards.
        let across = patch.period.filter(|&period| {
            let x = t.map(|v| chart_of(v).x);
            x.iter().copied().fold(f64::MIN, f64::max) - x.iter().copied().fold(f64::MAX, f64::min)
                > period / 2.0
        });
        for &v in t {
            let far = across.is_some_and(|period| chart_of(v).x < period / 2.0);
            local_of.entry((v, far)).or_insert_with(|| {
                let p = vertices[v as usize];
                let mut c = chart_of(v);
                if far {
                    c.x += across.unwrap_or_default();
                }
                mesh.positions.push(p.as_vec3());
                mesh.uv0
                    .push(Vec2::new((c.x / tile) as f32, (-c.y / tile) as f32));
                mesh.uv1.push(c.as_vec2());
                mesh.normals.push(match kind {
                    Kind::Surface(k) => (built[k].shape.normal(p) * built[k].sign).as_vec3(),
                    Kind::Reveal { .. } => Vec3::ZERO,
                });
                (mesh.positions.len() - 1) as u32
            });
        }
        mesh.indices.extend(t.iter().map(|&v| {
            let far = across.is_some_and(|period| chart_of(v).x < period / 2.0);
            local_of[&(v, far)]
        }));
    }
    if let Kind::Reveal { .. } = kind {
        mesh = crease_normals(&mesh, 35f32.to_radians().cos());
    }
    mesh
}

/// Face normals averaged over the faces round a vertex that bend less than the crease
/// (`cos_crease`) from each other; a vertex is split where they bend more (a jamb meeting a sill).
fn crease_normals(mesh: &Mesh, cos_crease: f32) -> Mesh {
    let faces: Vec<Vec3> = (0..mesh.triangle_count())
        .map(|t| {
            let [a, b, c] = mesh.triangle(t);
            (b - a).cross(c - a)
        })
        .collect();
    let mut around: Vec<Vec<usize>> = vec![Vec::new(); mesh.positions.len()];
    for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
        for &v in tri {
            around[v as usize].push(t);
        }
    }
    let mut out = Mesh::default();
    let mut made: HashMap<(u32, [i32; 3]), u32> = HashMap::new();
    for (t, tri) in mesh.indices.chunks_exact(3).enumerate() {
        let own = faces[t].normalize_or_zero();
        for &v in tri {
            let n = around[v as usize]
                .iter()
                .filter(|&&f| faces[f].normalize_or_zero().dot(own) >= cos_crease)
                .map(|&f| faces[f])
                .sum::<Vec3>()
                .normalize_or(own);
            let key = (v, (n * 1e4).round().as_ivec3().to_array());
            let id = *made.entry(key).or_insert_with(|| {
                out.positions.push(mesh.positions[v as usize]);
                out.normals.push(n);
                out.uv0.push(mesh.uv0[v as usize]);
                out.uv1.push(mesh.uv1[v as usize]);
                (out.positions.len() - 1) as u32
            });
            out.indices.push(id);
        }
    }
    out
}

/// The BVH of a true surface to measure a reconstruction against: every triangle of the
/// glTF file at `path` but those of proposed restorations (nodes named `restoration_…`),
/// which are not what was surveyed.
pub fn truth_today(path: &std::path::Path) -> Result<crate::geometry::bvh::Bvh, String> {
    let meshes =
        crate::io::gltf::read_meshes(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let today: Vec<&Mesh> = meshes
        .iter()
        .filter(|m| !m.name.starts_with("restoration_"))
        .map(|m| &m.mesh)
        .collect();
    Ok(crate::geometry::bvh::Bvh::build(&today))
}

/// When much of a reconstruction is far from its truth — a quarter of its area beyond the
/// search distance `search_m`, or an RMS of half of it — the truth is probably in another
/// frame (a survey is metres off only when its frame is): a hint that says how far apart
/// their middles are (the model's bounds `model`, the truth's `truth`, both in the local
/// frame) and how to write the model in the truth's frame. `d` is the model against the truth.
pub fn other_frame_hint(
    d: &crate::geometry::Deviation,
    search_m: f64,
    model: crate::geometry::Aabb,
    truth: crate::geometry::Aabb,
) -> Option<String> {
    let far = d.area > 0.0 && (d.area_beyond >= 0.25 * d.area || d.rms >= 0.5 * search_m);
    if !far {
        return None;
    }
    let apart = (truth.center() - model.center()).as_dvec3();
    Some(format!(
        "{:.0} of {:.0} m² of the model are farther than {search_m} m from the truth (RMS {:.0} mm), whose middle is {:.1} m east, {:.1} m north and {:.1} m up of the model's: the truth is probably in another frame. Write the model in the truth's frame: --scene SCENE.ron (the scene the truth belongs to) or --origin E,N,H (its frame's origin)",
        d.area_beyond,
        d.area,
        d.rms * 1e3,
        apart.x,
        -apart.z,
        apart.y
    ))
}

impl Reconstruction {
    /// Packs every node's lightmap charts into one atlas (`uv1` from chart metres to atlas
    /// coordinates). Call once, before writing.
    pub fn lay_out_lightmaps(&mut self) {
        let mut charts: Vec<crate::lighting::atlas::Charts<'_>> = self
            .nodes
            .iter_mut()
            .map(|n| crate::lighting::atlas::Charts {
                uv1: &mut n.mesh.uv1,
                ranges: &n.charts,
                density: 1.0,
            })
            .collect();
        crate::lighting::atlas::layout(&mut charts);
    }

    /// The model as a glTF document: one node per wall, vault, floor and reveal, in one matte
    /// stone material, textured by `texture_png` (through UV0) when given.
    pub fn to_document(
        &self,
        root_name: &str,
        texture_png: Option<Vec<u8>>,
    ) -> crate::io::gltf::Document {
        use crate::io::gltf::{Document, Image, Material, Node};
        let textured = texture_png.is_some();
        Document {
            root_name: root_name.to_owned(),
            nodes: self
                .nodes
                .iter()
                .map(|n| Node {
                    name: n.name.clone(),
                    mesh: n.mesh.clone(),
                    material: 0,
                    colors: Vec::new(),
                })
                .collect(),
            materials: vec![Material::matte(
                "surveyed",
                if textured {
                    [1.0; 4]
                } else {
                    [0.78, 0.74, 0.66, 1.0]
                },
                textured.then_some(0),
                false,
            )],
            images: texture_png.map(Image::Embedded).into_iter().collect(),
        }
    }
}
