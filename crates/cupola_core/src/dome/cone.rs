//! Drums, cones and frustums: developable surfaces with plumb generators or a plumb axis,
//! unrolled exactly in one zone.
//!
//! Two shapes are read ([`reads_as_developable`]): a straight profile swept about a plumb
//! axis — a cone, a frustum, a round drum ([`straight_profile`]) — and a drum of any plan,
//! round, oval or any other curve seen from the axis's middle, its generators plumb
//! ([`plan_curve`]: the plan's radius as a Fourier series of the angle about it). Then
//! [`develop_cone`] unrolls it within a [`Budget`]. On a cone every vertex at distance `s`
//! from the apex along its generator and at angle `θ` about the axis goes to the point at
//! distance `s` and angle `θ·sin β` from the apex in the plane (β the half-angle at the apex,
//! the profile's slope from the axis); on a drum to `(u, height)`, `u` the length of the plan
//! curve from the cut to its angle. The surface is cut open along a generator: in the middle
//! of its opening, where no face spans it; on a whole revolution, through the vertex after the
//! widest gap between the vertices' angles (on a grid a column, which cuts no face), the faces
//! across it cut along its plane (the faces about the axis of a closed apex excepted: they
//! keep their corners, a turn on), so that both edges of the cut are the generator whatever
//! the triangulation; a cone's sector is turned so that its middle generator stands plumb.
//! The map keeps every length on the fitted shape; the angles are then scaled by the share
//! the mesh's chords round the axis take of their arcs, so that a clean grid's facets lie
//! flat exactly. The result is one [`Island`] in a [`Development`] of kind
//! [`Surface::Developable`], measured like any zone (four sides — the rim, the two
//! edges of the cut, the top ring or the apex —, stretch, overlaps) against the budget.
//!
//! Limits: the axis or generators must be plumb (a dome's frame); an oval cone is no shape
//! read here (it goes through the dome's segmentation); a flat ring (a level ceiling) is left
//! to [`super::vault`]; a drum's plan must be seen whole from its middle (star-shaped); a
//! surface that misses the budget unrolled (too rough for its scale) is refused here so the
//! caller can segment it as a dome; the whole surface is one zone, so a drum 40 m round is one
//! strip 40 m long, tiled over pages by the PDF.

use super::budget::{Budget, BudgetError, Round, round_of};
use super::development::bands::{BandMesh, Key};
use super::development::quality::Across;
use super::development::stitch::Stitching;
use super::development::{DevelopOptions, Development, Flat, Island, Place, Surface, finish};
use super::zones::{SegmentError, SegmentOptions};
use crate::geometry::mesh::Mesh;
use crate::geometry::thin_plate;
use crate::progress::{Laps, Progress};
use glam::{DVec2, DVec3};
use std::collections::{HashMap, HashSet};
use std::f64::consts::{PI, TAU};

/// A straight profile swept about a plumb axis, fitted to a surface's vertices.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StraightProfile {
    /// Where the axis meets the level `y = 0`: `(x, z)`, metres.
    pub axis: DVec2,
    /// A point of the profile line, `(ρ, y)`: distance from the axis and height.
    pub through: DVec2,
    /// The line's unit direction, rising (`y ≥ 0`): `(sin β, cos β)`, β its half-angle at
    /// the apex.
    pub direction: DVec2,
    /// RMS and largest distance of the vertices from the fitted surface, metres.
    pub rms_m: f64,
    pub max_m: f64,
}

impl StraightProfile {
    /// The half-angle at the apex, degrees: 0 for a drum.
    pub fn half_angle_deg(&self) -> f64 {
        self.direction.x.abs().asin().to_degrees()
    }

    /// The apex's height, where the line meets the axis; `None` for a drum.
    pub fn apex_y(&self) -> Option<f64> {
        (self.direction.x.abs() > DRUM)
            .then(|| self.through.y - self.through.x / self.direction.x * self.direction.y)
    }

    /// In the words of a report: "a drum R 6.000 m" or "a cone, half-angle 36.9°, apex at
    /// 8.00 m".
    pub fn describe(&self) -> String {
        match self.apex_y().filter(|_| self.half_angle_deg() >= 0.05) {
            None => format!("a drum R {:.3} m", self.through.x),
            Some(apex) => format!(
                "a cone, half-angle {:.1}°, apex at {apex:.2} m",
                self.half_angle_deg()
            ),
        }
    }
}

/// A drum of any plan: plumb generators over a plan curve `r(θ)` about `centre`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanCurve {
    /// The plan's middle, `(x, z)`, metres: the vertices' mean.
    pub centre: DVec2,
    /// `r(θ) = a₀ + Σₖ aₖ cos kθ + bₖ sin kθ`: `[(a₀, 0), (a₁, b₁), …]`, metres, θ from +x
    /// towards +z.
    pub harmonics: Vec<(f64, f64)>,
    /// RMS and largest distance of the vertices from the fitted surface, in plan, metres.
    pub rms_m: f64,
    pub max_m: f64,
}

impl PlanCurve {
    /// The plan's radius at `theta` and its derivative.
    fn radius(&self, theta: f64) -> (f64, f64) {
        let (mut r, mut dr) = (self.harmonics[0].0, 0.0);
        for (k, (a, b)) in self.harmonics.iter().enumerate().skip(1) {
            let (s, c) = (k as f64 * theta).sin_cos();
            r += a * c + b * s;
            dr += k as f64 * (b * c - a * s);
        }
        (r, dr)
    }

    /// The plan's point at `theta`, about the centre.
    fn point(&self, theta: f64) -> DVec2 {
        let (s, c) = theta.sin_cos();
        DVec2::new(c, s) * self.radius(theta).0
    }

    /// The outward normal of the plan at `theta`, in 3D.
    fn normal(&self, theta: f64) -> DVec3 {
        let (r, dr) = self.radius(theta);
        let (s, c) = theta.sin_cos();
        let tangent = DVec2::new(dr * c - r * s, dr * s + r * c);
        let n = DVec2::new(tangent.y, -tangent.x).normalize_or_zero();
        DVec3::new(n.x, 0.0, n.y)
    }

    /// The plan's widest and narrowest breadth through its middle.
    fn breadths(&self) -> (f64, f64) {
        (0..720)
            .map(|i| {
                let theta = std::f64::consts::PI * i as f64 / 720.0;
                self.radius(theta).0 + self.radius(theta + std::f64::consts::PI).0
            })
            .fold((f64::MIN, f64::MAX), |(hi, lo), w| (hi.max(w), lo.min(w)))
    }
}

/// What developable shape a surface was read as.
#[derive(Clone, Debug, PartialEq)]
pub enum Developable {
    /// A cone, a frustum or a round drum: a straight profile about a plumb axis.
    Revolution(StraightProfile),
    /// A drum of any plan.
    Drum(PlanCurve),
}

impl Developable {
    /// The axis (or the plan's middle), `(x, z)`.
    fn centre(&self) -> DVec2 {
        match self {
            Developable::Revolution(p) => p.axis,
            Developable::Drum(c) => c.centre,
        }
    }

    /// RMS distance of the vertices from the shape, metres.
    pub fn rms_m(&self) -> f64 {
        match self {
            Developable::Revolution(p) => p.rms_m,
            Developable::Drum(c) => c.rms_m,
        }
    }

    /// In the words of a report.
    pub fn describe(&self) -> String {
        match self {
            Developable::Revolution(p) => p.describe(),
            Developable::Drum(c) => {
                let (wide, narrow) = c.breadths();
                format!("a drum of oval plan, {wide:.3} × {narrow:.3} m across")
            }
        }
    }
}

/// The plan curve that fits `mesh`'s vertices best as a drum with plumb generators, or `None`
/// where none does (too few vertices, no plan to speak of). Least squares of the vertices'
/// distance from their mean in plan against their angle about it, by a Fourier series of
/// [`PLAN_HARMONICS`] terms (fewer where the vertices span too little of the round to fix
/// them): an ellipse of Pisa's proportions to a micrometre, heights ignored, so a cone or a
/// dome reads far off.
pub fn plan_curve(mesh: &Mesh) -> Option<PlanCurve> {
    let points = sample(mesh);
    if points.len() < 4 * PLAN_HARMONICS + 2 || !points.iter().all(|p| p.is_finite()) {
        return None;
    }
    let n = points.len() as f64;
    let centre = points.iter().map(|p| DVec2::new(p.x, p.z)).sum::<DVec2>() / n;
    let polar: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            let d = DVec2::new(p.x, p.z) - centre;
            (d.y.atan2(d.x), d.length())
        })
        .collect();
    let fitted = fit_harmonics::<{ 2 * PLAN_HARMONICS + 1 }>(&polar)
        .or_else(|| fit_harmonics::<9>(&polar))
        .or_else(|| fit_harmonics::<5>(&polar))?;
    let curve = PlanCurve {
        centre,
        harmonics: fitted,
        rms_m: 0.0,
        max_m: 0.0,
    };
    let off: Vec<f64> = polar
        .iter()
        .map(|&(theta, r)| r - curve.radius(theta).0)
        .collect();
    let rms_m = (off.iter().map(|d| d * d).sum::<f64>() / n).sqrt();
    let max_m = off.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    (curve.harmonics[0].0 > 0.0).then_some(PlanCurve {
        rms_m,
        max_m,
        ..curve
    })
}

/// The vertices the shapes are fitted to: every one, or on a large mesh an even stride of
/// [`FITTED`] of them, so that reading whether a scan of millions is a cone costs little.
fn sample(mesh: &Mesh) -> Vec<DVec3> {
    let stride = mesh.positions.len().div_ceil(FITTED).max(1);
    mesh.positions
        .iter()
        .step_by(stride)
        .map(|p| p.as_dvec3())
        .collect()
}

/// The most vertices a shape is fitted to.
const FITTED: usize = 200_000;

/// Terms of a drum's plan curve beyond the mean radius.
pub const PLAN_HARMONICS: usize = 12;

/// The Fourier series of `N` = 2K + 1 terms fitted to `(θ, r)` in least squares, as
/// `[(a₀, 0), (a₁, b₁), …, (a_K, b_K)]`.
fn fit_harmonics<const N: usize>(polar: &[(f64, f64)]) -> Option<Vec<(f64, f64)>> {
    let mut ata = [[0.0f64; N]; N];
    let mut atb = [0.0f64; N];
    let mut row = [0.0f64; N];
    for &(theta, r) in polar {
        row[0] = 1.0;
        for k in 1..=N / 2 {
            let (s, c) = (k as f64 * theta).sin_cos();
            row[2 * k - 1] = c;
            row[2 * k] = s;
        }
        for i in 0..N {
            for j in 0..N {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * r;
        }
    }
    let x = solve(ata, atb)?;
    Some(
        std::iter::once((x[0], 0.0))
            .chain((1..=N / 2).map(|k| (x[2 * k - 1], x[2 * k])))
            .collect(),
    )
}

/// Below this |sin β| a profile is a drum's: a cone so slender that the flat development
/// of a drum differs from its own by less than a micrometre over 10 m.
const DRUM: f64 = 1e-7;

/// The axis and straight profile that fit `mesh`'s vertices best, or `None` where none
/// does: a level surface (its profile no steeper than 1 in 20 from the level, left to
/// [`super::vault`]), an axis farther than twice the surface's plan extent (a plane wall
/// reads as a cylinder of enormous radius), or too few vertices. Least squares twice: the
/// axis from `x² + z² = 2ax + 2cz + α + βy + γy²` (a level circle at every height whose
/// radius squared is quadratic in it, as a cone's is), then the line through the vertices'
/// `(ρ, y)` by principal axes.
pub fn straight_profile(mesh: &Mesh) -> Option<StraightProfile> {
    let points = sample(mesh);
    if points.len() < 6 || !points.iter().all(|p| p.is_finite()) {
        return None;
    }
    let n = points.len() as f64;
    let mean = points.iter().sum::<DVec3>() / n;
    let (lo, hi) = points.iter().fold(
        (DVec3::splat(f64::MAX), DVec3::splat(f64::MIN)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let extent = (hi - lo).length().max(1e-9);
    // In units of the extent about the mean, so the normal equations stay well scaled.
    let mut ata = [[0.0f64; 5]; 5];
    let mut atb = [0.0f64; 5];
    for p in &points {
        let q = (*p - mean) / extent;
        let row = [2.0 * q.x, 2.0 * q.z, 1.0, q.y, q.y * q.y];
        let rhs = q.x * q.x + q.z * q.z;
        for i in 0..5 {
            for j in 0..5 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * rhs;
        }
    }
    let [a, c, ..] = solve(ata, atb)?;
    let axis = DVec2::new(mean.x + a * extent, mean.z + c * extent);
    let profile: Vec<DVec2> = points
        .iter()
        .map(|p| DVec2::new(DVec2::new(p.x, p.z).distance(axis), p.y))
        .collect();
    let through = profile.iter().sum::<DVec2>() / n;
    if through.x > 2.0 * extent {
        return None;
    }
    let (mut xx, mut xy, mut yy) = (0.0, 0.0, 0.0);
    for q in &profile {
        let d = *q - through;
        xx += d.x * d.x;
        xy += d.x * d.y;
        yy += d.y * d.y;
    }
    // The larger eigenvector of [[xx, xy], [xy, yy]].
    let half = 0.5 * (xx - yy);
    let root = (half * half + xy * xy).sqrt();
    let mut direction = if xy.abs() > 1e-300 {
        DVec2::new(xy, root - half).normalize()
    } else if xx >= yy {
        DVec2::X
    } else {
        DVec2::Y
    };
    if direction.y < 0.0 {
        direction = -direction;
    }
    if direction.y < 0.05 {
        return None;
    }
    let across = direction.perp();
    let off: Vec<f64> = profile.iter().map(|q| (*q - through).dot(across)).collect();
    let rms_m = (off.iter().map(|d| d * d).sum::<f64>() / n).sqrt();
    let max_m = off.iter().fold(0.0f64, |m, d| m.max(d.abs()));
    Some(StraightProfile {
        axis,
        through,
        direction,
        rms_m,
        max_m,
    })
}

/// `x` with `a x = b` for the normal equations of a fit ([`thin_plate::solve`]).
fn solve<const N: usize>(a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    let mut flat: Vec<f64> = a.iter().flatten().copied().collect();
    let x = thin_plate::solve(&mut flat, &mut b, N)?;
    x.try_into().ok()
}

/// Whether `mesh` reads as a drum, cone or frustum for a budget of `side_m` on its sides:
/// its vertices within `side_m / 2` RMS of a [`straight_profile`], else of a [`plan_curve`].
pub fn reads_as_developable(mesh: &Mesh, side_m: f64) -> Option<Developable> {
    let fits = |rms_m: f64| rms_m <= 0.5 * side_m;
    match straight_profile(mesh) {
        Some(p) if fits(p.rms_m) => Some(Developable::Revolution(p)),
        _ => plan_curve(mesh)
            .filter(|c| fits(c.rms_m))
            .map(Developable::Drum),
    }
}

/// A drum, cone or frustum unrolled within its budget.
#[derive(Clone, Debug)]
pub struct ConeDevelopment {
    pub shape: Developable,
    /// One island, the whole surface.
    pub development: Development,
    pub budget: Budget,
    /// The one round, as the other developments report theirs.
    pub rounds: Vec<Round>,
}

/// Unrolls `mesh`, a drum, cone or frustum about a plumb axis (Y up), in one zone
/// (module doc). Refused with [`SegmentError::NotADome`] where it is none of those
/// ([`reads_as_developable`] for `budget`), and with [`BudgetError::Unmet`] where the unrolled
/// zone misses `budget`. `segment.scale` gives the drawing's resolution the zone is
/// measured at.
pub fn develop_cone(
    mesh: &Mesh,
    segment: &SegmentOptions,
    budget: &Budget,
    progress: &Progress,
) -> Result<ConeDevelopment, BudgetError> {
    let started = std::time::Instant::now();
    mesh.validate().map_err(SegmentError::Mesh)?;
    let mut laps = Laps::default();
    progress.set(0.0);
    let (welded, _) = mesh.welded(1e-5);
    let shape = reads_as_developable(&welded, budget.side_m).ok_or_else(|| {
        let drum = plan_curve(&welded)
            .map(|c| format!("; {:.1} mm from the best drum", c.rms_m * 1e3))
            .unwrap_or_default();
        SegmentError::NotADome(match straight_profile(&welded) {
            Some(p) => format!(
                "its profile is no straight line: the vertices lie {:.1} mm RMS from the best \
                 cone ({}){drum}",
                p.rms_m * 1e3,
                p.describe()
            ),
            None => format!("it is no drum, cone or frustum with a plumb axis{drum}"),
        })
    })?;
    laps.lap("axis and profile");
    progress.set(0.3);
    let resolution_m = segment.tolerance_m();
    let Unrolled {
        banded,
        plane,
        frame,
        facing,
        on_cut,
    } = unrolled(&welded, &shape);
    laps.lap("unrolled");
    if progress.is_cancelled() {
        return Err(SegmentError::Cancelled.into());
    }
    let island = island(&welded, banded, plane, frame, facing, &on_cut, resolution_m);
    laps.lap("zone measured");
    let development = Development {
        surface: Surface::Developable,
        options: DevelopOptions::default(),
        band_m: 0.0,
        levels: Vec::new(),
        islands: vec![island],
        timings: laps.timings,
        budget: Some(*budget),
        cap_in_gores: None,
    };
    let round = round_of(&development, 1, budget, started);
    progress.set(1.0);
    if !round.misses.is_empty() {
        return Err(BudgetError::Unmet {
            budget: *budget,
            misses: round.misses.clone(),
            reason: "unrolled in one piece".into(),
            rounds: vec![round],
        });
    }
    Ok(ConeDevelopment {
        shape,
        development,
        budget: *budget,
        rounds: vec![round],
    })
}

/// The surface cut open and unrolled.
struct Unrolled {
    /// One band: the faces, those across the cut in two; a vertex on the cut twice.
    banded: BandMesh,
    /// Each vertex's place in the development.
    plane: Vec<DVec2>,
    /// Each vertex's place on the surface: the angle past the cut and the distance up the
    /// generator, which order the zone's sides however far round the development turns.
    frame: Vec<DVec2>,
    /// Each face's normal of the fitted surface, on the side the mesh's faces look to.
    facing: Vec<DVec3>,
    /// The vertices on the cut where it cuts faces: the cut points, the mesh's own and an
    /// apex (on every generator).
    on_cut: HashSet<Key>,
}

fn unrolled(mesh: &Mesh, shape: &Developable) -> Unrolled {
    let at = |v: u32| mesh.positions[v as usize].as_dvec3();
    let centre = shape.centre();
    let about = |p: DVec3| DVec2::new(p.x - centre.x, p.z - centre.y);
    let azimuth = |p: DVec3| {
        let d = about(p);
        d.y.atan2(d.x).rem_euclid(TAU)
    };
    // The widest gap between the vertices' azimuths (of those off the axis, where the
    // azimuth means something): an open surface's opening, or any gap of a whole one.
    let mut around: Vec<f64> = (0..mesh.positions.len() as u32)
        .map(at)
        .filter(|p| about(*p).length() > 1e-6)
        .map(azimuth)
        .collect();
    around.sort_by(f64::total_cmp);
    let (gap_start, gap) = match around.len() {
        0 => (0.0, TAU),
        k => {
            let (mut widest, mut start) = (TAU - around[k - 1] + around[0], around[k - 1]);
            for w in around.windows(2) {
                if w[1] - w[0] > widest {
                    (widest, start) = (w[1] - w[0], w[0]);
                }
            }
            (start, widest)
        }
    };
    let faces: Vec<[u32; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .collect();
    let spread = |angles: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = angles.fold((TAU, 0.0f64), |(lo, hi), a| (lo.min(a), hi.max(a)));
        hi - lo
    };
    // Where no face spans the gap's middle, the surface is cut open there and no face is cut;
    // else (a whole revolution) it is cut along the generator through the vertex after the
    // gap — on a grid a column of vertices, which cuts no face — and the faces across that
    // generator are cut along its plane, so both edges of the cut are the generator whatever
    // the triangulation.
    let middle = gap_start + 0.5 * gap;
    let whole = faces.iter().any(|t| {
        let off = t
            .map(at)
            .map(|p| (about(p).length() > 1e-6).then(|| azimuth(p)));
        spread(&mut off.iter().flatten().map(|a| (a - middle).rem_euclid(TAU))) > PI
    });
    let cut = if whole {
        (gap_start + gap).rem_euclid(TAU)
    } else {
        middle
    };
    let seam = Seam::new(cut, centre, whole);
    let along = Along::new(shape, cut);
    let mut out = BandMesh::default();
    let mut angle = Vec::new();
    // A band vertex by its key and, on the cut, the edge it is on: its start (false) or its
    // end, a turn on.
    let mut index: HashMap<(Key, bool), u32> = HashMap::new();
    let mut facing = Vec::with_capacity(mesh.triangle_count());
    let mut agree = 0.0;
    let mut pieces = Vec::new();
    for (t, tri) in faces.iter().enumerate() {
        // A face whose corners the welding merged (a grid's row meeting at an apex) is none.
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            continue;
        }
        let p = tri.map(|v| seam.onto(at(v)));
        let c = (p[0] + p[1] + p[2]) / 3.0;
        let n = along.normal(about(c), azimuth(c));
        seam.pieces(tri, p, &mut pieces);
        for piece in pieces.drain(..) {
            let corners = [0, 1, 2].map(|k| {
                let corner = &piece[k];
                // An apex is one vertex, whatever angle its pieces give it.
                let on_axis = seam.about(corner.at).length() <= 1e-6;
                *index
                    .entry((corner.key, corner.theta >= TAU && !on_axis))
                    .or_insert_with(|| {
                        out.keys.push(corner.key);
                        out.positions.push(corner.at);
                        angle.push(corner.theta);
                        out.keys.len() as u32 - 1
                    })
            });
            out.triangles.push(corners);
            out.band.push(0);
            out.parent.push(t as u32);
            out.bary.push(piece.map(|c| c.bary.as_vec3()));
            facing.push(n);
        }
        agree += (p[1] - p[0]).cross(p[2] - p[0]).dot(n);
    }
    // Seen from the side the faces look to, as every development is.
    if agree < 0.0 {
        for n in &mut facing {
            *n = -*n;
        }
    }
    // The mesh's edges round the axis are chords, shorter than the arcs the map keeps (by
    // Δθ²/24 on a round drum): the angles are scaled by the chords' share of the arcs, so that
    // on a round grid of equal steps the development is that of its facets (isosceles
    // trapezoids, laid flat exactly) — from the fitted shape at the steps' angles, which scan
    // noise across the surface leaves alone, not from the edges' lengths, which it lengthens.
    let (mut chords, mut arcs) = (0.0, 0.0);
    for t in &out.triangles {
        for k in 0..3 {
            let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let (pa, pb) = (out.positions[a], out.positions[b]);
            let step = (angle[b] - angle[a]).abs();
            let rho = 0.5 * (about(pa).length() + about(pb).length());
            // Edges mostly round the axis.
            if step > 1e-12 && (pb.y - pa.y).abs() < 0.3 * rho * step {
                let (chord, arc) = along.chord_and_arc(rho, angle[a], angle[b]);
                chords += chord;
                arcs += arc;
            }
        }
    }
    let k = if arcs > 0.0 && chords > 0.0 {
        chords / arcs
    } else {
        1.0
    };
    // A cone's development turned so that its middle generator stands plumb, apex up (down
    // for a funnel), as a dome's fuses stand.
    let (lo, hi) = angle
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), a| (lo.min(*a), hi.max(*a)));
    let middle = if lo <= hi { 0.5 * (lo + hi) } else { 0.0 };
    let plane = (0..angle.len())
        .map(|v| {
            along.place(
                out.positions[v],
                about(out.positions[v]),
                angle[v],
                k,
                middle,
            )
        })
        .collect();
    let frame = (0..angle.len())
        .map(|v| {
            let p = out.positions[v];
            DVec2::new(angle[v], along.up(p, about(p)))
        })
        .collect();
    let on_cut = out
        .keys
        .iter()
        .zip(&out.positions)
        .filter(|(k, p)| {
            matches!(k, Key::Cut(..))
                || seam.on_cut(**p)
                || (seam.cuts_faces && seam.about(**p).length() <= 1e-6)
        })
        .map(|(k, _)| *k)
        .collect();
    Unrolled {
        banded: out,
        plane,
        frame,
        facing,
        on_cut,
    }
}

/// Where a surface is cut open: the generator at azimuth `cut` about `centre` (in `(x, z)`),
/// and on a whole revolution the faces across it cut along its plane.
struct Seam {
    cut: f64,
    centre: DVec2,
    /// The cut's direction from the axis, and the normal of its plane towards the angles
    /// past it.
    direction: DVec2,
    normal: DVec2,
    /// Whether faces span it (a whole revolution), so that it cuts them.
    cuts_faces: bool,
}

/// A corner of a piece of a face: its key, place, barycentric coordinates in the face and
/// angle past the cut (`TAU` on the cut's far edge).
#[derive(Clone, Copy)]
struct Corner {
    key: Key,
    at: DVec3,
    bary: DVec3,
    theta: f64,
}

/// Vertices this close to the cut's plane, metres, are taken onto it rather than cut off by
/// a sliver: a tenth of a millimetre, which no print shows and which holds the rounding of
/// single-precision positions tens of metres from the origin.
const ON_SEAM_M: f64 = 1e-4;

impl Seam {
    fn new(cut: f64, centre: DVec2, cuts_faces: bool) -> Seam {
        let direction = DVec2::from_angle(cut);
        Seam {
            cut,
            centre,
            direction,
            normal: direction.perp(),
            cuts_faces,
        }
    }

    fn about(&self, p: DVec3) -> DVec2 {
        DVec2::new(p.x - self.centre.x, p.z - self.centre.y)
    }

    /// Signed distance from the cut's plane, positive past it.
    fn side(&self, p: DVec3) -> f64 {
        self.normal.dot(self.about(p))
    }

    /// Whether `p` is on the cut: on its plane and its side of the axis, where it cuts faces.
    fn on_cut(&self, p: DVec3) -> bool {
        self.cuts_faces && self.about(p).dot(self.direction) > 1e-6 && self.side(p).abs() <= 1e-12
    }

    /// `p`, taken onto the cut's plane where it is within [`ON_SEAM_M`] of the cut.
    fn onto(&self, p: DVec3) -> DVec3 {
        let d = self.side(p);
        if self.cuts_faces && self.about(p).dot(self.direction) > 1e-6 && d.abs() <= ON_SEAM_M {
            p - DVec3::new(self.normal.x, 0.0, self.normal.y) * d
        } else {
            p
        }
    }

    /// The angle past the cut of a point off the axis and off the cut.
    fn past(&self, p: DVec3) -> f64 {
        let d = self.about(p);
        (d.y.atan2(d.x) - self.cut).rem_euclid(TAU)
    }

    /// Face `tri` at `p` (its corners taken onto the cut) as pieces on either side of the
    /// cut: itself where it does not cross it, else its parts past the cut's plane and
    /// before it, fanned. A corner on the cut gets angle 0 in a piece past it and `TAU` in
    /// one before it; a corner on the axis, the mean of its piece's others.
    fn pieces(&self, tri: &[u32; 3], p: [DVec3; 3], out: &mut Vec<[Corner; 3]>) {
        let on_axis = p.map(|q| self.about(q).length() <= 1e-6);
        let on_cut = p.map(|q| self.on_cut(q));
        let past = p.map(|q| self.past(q));
        let off: Vec<f64> = (0..3)
            .filter(|&k| !on_axis[k] && !on_cut[k])
            .map(|k| past[k])
            .collect();
        if off.is_empty() {
            // All its corners on the cut or the axis: no area unrolled.
            return;
        }
        let (lo, hi) = off
            .iter()
            .fold((TAU, 0.0f64), |(l, h), a| (l.min(*a), h.max(*a)));
        let unit = |k: usize| {
            let mut e = DVec3::ZERO;
            e[k] = 1.0;
            e
        };
        // A piece's corners: a corner on the cut at 0 past it, at a turn before it.
        let theta = |k: usize, before: bool| match (on_cut[k], before) {
            (true, true) => TAU,
            (true, false) => 0.0,
            _ => past[k],
        };
        let corner = |k: usize, before: bool| Corner {
            key: Key::Vertex(tri[k]),
            at: p[k],
            bary: unit(k),
            theta: theta(k, before),
        };
        let mut polygons: Vec<Vec<Corner>> = Vec::with_capacity(2);
        // Only a face on the cut's side of the axis is cut along the plane, which runs on
        // through the axis; one about the axis (a cone's apex under noise) takes its corners
        // just past the cut a turn on instead, whole.
        let beside = (0..3).all(|k| on_axis[k] || self.about(p[k]).dot(self.direction) > 0.0);
        if hi - lo > PI && !beside {
            polygons.push(
                (0..3)
                    .map(|k| Corner {
                        theta: if on_cut[k] || past[k] < PI {
                            past[k] + TAU
                        } else {
                            past[k]
                        },
                        ..corner(k, false)
                    })
                    .collect(),
            );
        } else if hi - lo > PI {
            // Across the cut: its part past the cut's plane, then its part before it.
            let side = |k: usize| {
                if on_axis[k] || on_cut[k] {
                    0.0
                } else {
                    self.side(p[k])
                }
            };
            for before in [false, true] {
                let d = |k: usize| if before { -side(k) } else { side(k) };
                let mut poly = Vec::with_capacity(4);
                for k in 0..3 {
                    let j = (k + 1) % 3;
                    if d(k) >= 0.0 {
                        poly.push(corner(k, before));
                    }
                    if d(k) * d(j) < 0.0 {
                        let w = d(k) / (d(k) - d(j));
                        poly.push(Corner {
                            key: Key::Cut(tri[k].min(tri[j]), tri[k].max(tri[j]), 0),
                            at: p[k] + (p[j] - p[k]) * w,
                            bary: unit(k) + (unit(j) - unit(k)) * w,
                            theta: if before { TAU } else { 0.0 },
                        });
                    }
                }
                polygons.push(poly);
            }
        } else {
            let before = lo > PI;
            polygons.push((0..3).map(|k| corner(k, before)).collect());
        }
        for mut poly in polygons {
            if poly.len() < 3 {
                continue;
            }
            // On the axis the development is the apex whatever the angle: the mean of the
            // piece's other corners.
            let axis = |c: &Corner| self.about(c.at).length() <= 1e-6;
            let others: Vec<f64> = poly.iter().filter(|c| !axis(c)).map(|c| c.theta).collect();
            let mean = others.iter().sum::<f64>() / others.len().max(1) as f64;
            for c in poly.iter_mut().filter(|c| axis(c)) {
                c.theta = mean;
            }
            for m in 1..poly.len() - 1 {
                let (a, b, c) = (poly[0], poly[m], poly[m + 1]);
                if (b.at - a.at).cross(c.at - a.at).length_squared() > 1e-24 {
                    out.push([a, b, c]);
                }
            }
        }
    }
}

/// The unrolling of a shape cut open at angle `cut`: where each point goes.
enum Along<'a> {
    /// A cone (`apex_s` its apex's place along the profile line) or a round drum (`None`).
    Revolution {
        profile: &'a StraightProfile,
        apex_s: Option<f64>,
    },
    /// A drum of any plan, with the length of its plan curve from the cut at `STEPS`
    /// angles round.
    Drum {
        curve: &'a PlanCurve,
        cut: f64,
        length: Vec<f64>,
    },
}

/// Steps a drum's plan curve is measured in from the cut round.
const STEPS: usize = 8192;

impl<'a> Along<'a> {
    fn new(shape: &'a Developable, cut: f64) -> Along<'a> {
        match shape {
            Developable::Revolution(profile) => {
                let sin_beta = profile.direction.x;
                Along::Revolution {
                    profile,
                    apex_s: (sin_beta.abs() > DRUM).then(|| -profile.through.x / sin_beta),
                }
            }
            Developable::Drum(curve) => {
                let h = TAU / STEPS as f64;
                let speed = |psi: f64| {
                    let (r, dr) = curve.radius(cut + psi);
                    r.hypot(dr)
                };
                let mut length = vec![0.0; STEPS + 1];
                for i in 1..=STEPS {
                    // Simpson's rule on each step.
                    let a = (i - 1) as f64 * h;
                    length[i] = length[i - 1]
                        + h / 6.0 * (speed(a) + 4.0 * speed(a + 0.5 * h) + speed(a + h));
                }
                Along::Drum { curve, cut, length }
            }
        }
    }

    /// The length of a drum's plan curve from the cut to `psi` past it (up to two rounds).
    fn plan_length(length: &[f64], psi: f64) -> f64 {
        let round = length[STEPS];
        let (laps, rest) = if psi >= TAU {
            (round, psi - TAU)
        } else {
            (0.0, psi.max(0.0))
        };
        let x = rest / TAU * STEPS as f64;
        let i = (x.floor() as usize).min(STEPS - 1);
        let f = x - i as f64;
        laps + length[i] * (1.0 - f) + length[i + 1] * f
    }

    /// How far up the surface a point is: along the generator from the profile's point, or
    /// its height on a drum.
    fn up(&self, p: DVec3, about: DVec2) -> f64 {
        match self {
            Along::Revolution { profile, .. } => {
                (DVec2::new(about.length(), p.y) - profile.through).dot(profile.direction)
            }
            Along::Drum { .. } => p.y,
        }
    }

    /// The development of point `p` (`about` the axis) at angle `psi` past the cut, the
    /// angles scaled by `k`, a cone's generator at `middle` plumb.
    fn place(&self, p: DVec3, about: DVec2, psi: f64, k: f64, middle: f64) -> DVec2 {
        let t = self.up(p, about);
        match self {
            // ρ = s·sin β on the line: a parallel of length ρθ is an arc of radius |s|.
            Along::Revolution {
                profile,
                apex_s: Some(apex),
            } => {
                let s = t - apex;
                let phi = k * (psi - middle) * profile.direction.x.abs();
                DVec2::new(s * phi.sin(), s * phi.cos())
            }
            Along::Revolution {
                profile,
                apex_s: None,
            } => DVec2::new(profile.through.x * k * psi, t),
            Along::Drum { length, .. } => DVec2::new(k * Self::plan_length(length, psi), t),
        }
    }

    /// The shape's outward normal at a point `about` the axis at azimuth `theta`.
    fn normal(&self, about: DVec2, theta: f64) -> DVec3 {
        match self {
            Along::Revolution { profile, .. } => {
                let radial = about.normalize_or_zero();
                DVec3::new(radial.x, 0.0, radial.y) * profile.direction.y
                    - DVec3::Y * profile.direction.x
            }
            Along::Drum { curve, .. } => curve.normal(theta),
        }
    }

    /// An edge round the axis, `rho` from it, from `psi_a` past the cut to `psi_b`, on the
    /// fitted shape: its chord and the arc the development gives it (at `k` = 1).
    fn chord_and_arc(&self, rho: f64, psi_a: f64, psi_b: f64) -> (f64, f64) {
        let step = (psi_b - psi_a).abs();
        match self {
            Along::Revolution { profile, apex_s } => {
                let sin_beta = profile.direction.x.abs();
                let half = 0.5 * step;
                let factor = if apex_s.is_some() {
                    (sin_beta * half.sin()).asin() / (sin_beta * half)
                } else {
                    half.sin() / half
                };
                (rho * step * factor, rho * step)
            }
            Along::Drum { curve, cut, length } => {
                let chord = curve.point(cut + psi_a).distance(curve.point(cut + psi_b));
                let arc =
                    (Self::plan_length(length, psi_b) - Self::plan_length(length, psi_a)).abs();
                (chord, arc)
            }
        }
    }
}

/// The one island: turned so that the faces keep their winding seen from the side they
/// look to, moved to the origin, its sides the rim, the two edges of the cut and the top.
fn island(
    mesh: &Mesh,
    banded: BandMesh,
    mut plane: Vec<DVec2>,
    mut frame: Vec<DVec2>,
    facing: Vec<DVec3>,
    on_cut: &HashSet<Key>,
    resolution_m: f64,
) -> Island {
    let signed = |points: &[DVec2]| -> f64 {
        banded
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| points[v as usize]);
                (b - a).perp_dot(c - a)
            })
            .sum()
    };
    // The faces keep their winding in the plane, and the frame runs round the same way.
    for points in [&mut plane, &mut frame] {
        if signed(points) < 0.0 {
            for p in points.iter_mut() {
                p.x = -p.x;
            }
        }
    }
    let lo = plane.iter().fold(DVec2::splat(f64::MAX), |m, p| m.min(*p));
    for p in &mut plane {
        *p -= lo;
    }
    // An edge of the model's own boundary is the rim, the top or a hole's; an edge inside
    // the model on the island's boundary (or along the cut, where it cuts faces) is the cut,
    // the zone's left and right sides.
    let mut faces_of: HashMap<(u32, u32), u8> = HashMap::new();
    for tri in mesh.indices.chunks_exact(3) {
        if tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0] {
            continue;
        }
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            *faces_of.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let across = |a: Key, b: Key| -> Across {
        if on_cut.contains(&a) && on_cut.contains(&b) {
            return Across::SameTier;
        }
        match (a, b) {
            (Key::Vertex(u), Key::Vertex(v)) if faces_of.get(&(u.min(v), u.max(v))) == Some(&2) => {
                Across::SameTier
            }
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
        sliver_m: 0.0,
    };
    let place = Place { frame, angle: 0.0 };
    finish(
        "S1-A1".to_string(),
        Some(0),
        0,
        flat,
        place,
        resolution_m,
        &across,
    )
}
