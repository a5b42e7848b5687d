//! Projection and stitching: AMOP proper (the study's §3.5), and how Cupola goes beyond it.
//!
//! Each band is projected orthographically onto the plane of its area-weighted mean normal
//! (`workPlane.fitSelect`, then `tool.setuv.viewProj`), seen from the side the normals face —
//! from inside the dome, as the fresco is seen. Band after band, upwards, each new island is
//! moved rigidly onto the ones below (`uv.sewMove`): the rotation and translation that best
//! fit, in least squares, its vertices on the shared contour to where they already lie.
//! Finally the whole island is turned so that its meridians point up on average. Lengths stay
//! in metres throughout.
//!
//! The [`Method`]s differ in two steps:
//! - [`Method::Study`] does what the study's script does: the orthographic projection as it
//!   is, and the shared vertices merged at the mean of their two places. Across a band the
//!   projection shortens the section by eq. (3); along the meridian, because a doubly curved
//!   band's contour projects with a different sag onto each of its two planes, every seam
//!   stretches the zone's sides a little, and the sides of a tall zone come out centimetres
//!   long (Gauss: no map of a curved fuse keeps both its sides and its middle at length).
//! - [`Method::TrueLength`] unrolls each band across: the band's section (its depth behind
//!   the plane against the place across it) is fitted with a circle and each point moved to
//!   its arc length along it, so a cylindrical band develops exactly. And it sews rather than
//!   merges: after the shift that best fits the shared vertices, what is left between their two
//!   places up the meridian is carried by the whole meridian of the new band through it
//!   (interpolated along the contour by plan angle), and across the two places meet half way.
//!   Every band keeps its lengths up every meridian and along every contour, the seam closes,
//!   and what the surface's curvature forbids goes into a shear and bending of the contours
//!   instead of into the lengths of the zone's sides.
//! - [`Method::Balanced`] sews the same way from the zone's middle band, upwards and then
//!   downwards, so the shear builds up half as far each way.

use super::bands::BandMesh;
use glam::{DMat2, DVec2, DVec3};
use serde::{Deserialize, Serialize};

/// How bands are projected and joined (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Method {
    /// Orthographic projection, rigid fit, shared vertices merged at their mean.
    Study,
    /// Each band unrolled across to true length, rigid fit, the seam sewn meridian by
    /// meridian, from the impost up.
    #[default]
    TrueLength,
    /// As [`Method::TrueLength`], sewn from the zone's middle band up and then down: a third
    /// of the shear, at the cost of a few millimetres on the sides.
    Balanced,
}

/// A projection plane: where it is, its normal and its axes (right, up) as seen from the side
/// the normal points to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plane {
    pub origin: DVec3,
    pub normal: DVec3,
    pub right: DVec3,
    pub up: DVec3,
}

impl Plane {
    /// The plane through `origin` with normal `normal`, its `up` the projection of +Y (of −Z,
    /// north, where the normal is vertical).
    pub fn new(origin: DVec3, normal: DVec3) -> Plane {
        let toward = |d: DVec3| d - normal * d.dot(normal);
        let up = if toward(DVec3::Y).length() > 1e-6 {
            toward(DVec3::Y).normalize()
        } else {
            toward(DVec3::NEG_Z).normalize()
        };
        Plane {
            origin,
            normal,
            right: up.cross(normal),
            up,
        }
    }

    /// Orthographic projection of `p`, metres in the plane.
    pub fn project(&self, p: DVec3) -> DVec2 {
        let d = p - self.origin;
        DVec2::new(d.dot(self.right), d.dot(self.up))
    }
}

/// The plane of some triangles: through their area centroid, normal to their area-weighted
/// mean normal. `None` when they have no area.
pub fn fit_plane(mesh: &BandMesh, triangles: impl Iterator<Item = usize>) -> Option<Plane> {
    let (mut n, mut c, mut area) = (DVec3::ZERO, DVec3::ZERO, 0.0);
    for t in triangles {
        let p = mesh.triangles[t].map(|v| mesh.positions[v as usize]);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        let a = cross.length();
        n += cross;
        c += (p[0] + p[1] + p[2]) / 3.0 * a;
        area += a;
    }
    (area > 0.0 && n.length() > 0.0).then(|| Plane::new(c / area, n.normalize()))
}

/// How well the bands fitted onto each other.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stitching {
    /// Bands projected.
    pub bands: usize,
    /// RMS and largest distance between a shared vertex's two places before merging, metres.
    pub rms_m: f64,
    pub max_m: f64,
    /// Bands that share no vertex with the bands below (placed through the plane below).
    pub unlinked: usize,
}

/// A rigid motion of the plane.
#[derive(Clone, Copy, Debug)]
struct Rigid {
    rotation: DMat2,
    angle: f64,
    offset: DVec2,
}

impl Rigid {
    fn apply(&self, p: DVec2) -> DVec2 {
        self.rotation * p + self.offset
    }

    /// The translation taking `from` onto `to` in least squares.
    fn shift(from: &[DVec2], to: &[DVec2]) -> Rigid {
        let n = from.len() as f64;
        let d = to.iter().zip(from).map(|(t, f)| *t - *f).sum::<DVec2>() / n;
        Rigid {
            rotation: DMat2::IDENTITY,
            angle: 0.0,
            offset: d,
        }
    }

    /// The rotation and translation taking `from` onto `to` in least squares (2-D Procrustes
    /// without scale); a translation alone for a single pair.
    fn fit(from: &[DVec2], to: &[DVec2]) -> Rigid {
        let n = from.len() as f64;
        let cf = from.iter().copied().sum::<DVec2>() / n;
        let ct = to.iter().copied().sum::<DVec2>() / n;
        let (mut dot, mut cross) = (0.0, 0.0);
        for (f, t) in from.iter().zip(to) {
            let (f, t) = (*f - cf, *t - ct);
            dot += f.dot(t);
            cross += f.perp_dot(t);
        }
        let angle = if from.len() >= 2 && (dot != 0.0 || cross != 0.0) {
            cross.atan2(dot)
        } else {
            0.0
        };
        let rotation = DMat2::from_angle(angle);
        Rigid {
            rotation,
            angle,
            offset: ct - rotation * cf,
        }
    }
}

/// Develops a banded zone: every band onto its own plane, stitched into one island (from the
/// impost up for [`Method::Study`], from the middle band up and then down for
/// [`Method::TrueLength`]).
/// `around` gives the meridian of every vertex (its plan angle about the dome's axis,
/// unwrapped): [`Method::TrueLength`] moves each meridian of a band as one when it sews.
/// Returns the place of every vertex in the development (metres, meridian up, the lower left
/// of its bounds at the origin), each band's plane, and how the stitching went.
pub fn develop_bands(
    mesh: &BandMesh,
    around: &[f64],
    method: Method,
) -> (Vec<DVec2>, Vec<(u32, Plane)>, Stitching) {
    let mut by_band: Vec<(u32, usize)> = mesh.band.iter().copied().zip(0..).collect();
    by_band.sort_unstable();
    let mut placed: Vec<Option<DVec2>> = vec![None; mesh.positions.len()];
    let mut planes: Vec<(u32, Plane)> = Vec::new();
    let mut stitching = Stitching::default();
    let (mut sum_sq, mut shared_count) = (0.0, 0usize);
    let mut previous: Option<(Plane, Rigid)> = None;
    let mut turns: Vec<(f64, f64)> = Vec::new();
    let mut vertices: Vec<u32> = Vec::new();
    let groups: Vec<&[(u32, usize)]> = by_band.chunk_by(|a, b| a.0 == b.0).collect();
    // From the impost up, as the study goes; balanced, from the middle up, then down, so that
    // what the sewing carries from band to band builds up half as far each way.
    let middle = match method {
        Method::Study | Method::TrueLength => 0,
        Method::Balanced => groups.len() / 2,
    };
    let order = (middle..groups.len()).chain((0..middle).rev());
    let mut first: Option<(Plane, Rigid)> = None;
    for (k, g) in order.enumerate() {
        if k > 0 && g + 1 == middle {
            // Turning down: the band next above is the middle one.
            previous = first;
        }
        let group = groups[g];
        let band = group[0].0;
        let triangles = || group.iter().map(|g| g.1);
        let Some(plane) = fit_plane(mesh, triangles()).or(previous.map(|p| p.0)) else {
            continue;
        };
        vertices.clear();
        vertices.extend(triangles().flat_map(|t| mesh.triangles[t]));
        vertices.sort_unstable();
        vertices.dedup();
        let mut local: Vec<DVec2> = vertices
            .iter()
            .map(|&v| plane.project(mesh.positions[v as usize]))
            .collect();
        let sewn = method != Method::Study;
        if sewn {
            unroll(&plane, &vertices, mesh, &mut local);
        }
        let (from, to): (Vec<DVec2>, Vec<DVec2>) = vertices
            .iter()
            .zip(&local)
            .filter_map(|(&v, l)| placed[v as usize].map(|q| (*l, q)))
            .unzip();
        let motion = match (&previous, from.is_empty()) {
            (None, _) => Rigid::fit(&[DVec2::ZERO], &[DVec2::ZERO]),
            // The planes' axes already agree (up is up); sewing takes what a turn would.
            (Some(_), false) if sewn => Rigid::shift(&from, &to),
            (Some(_), false) => Rigid::fit(&from, &to),
            (Some((below, motion)), true) => {
                // Nothing shared: through the plane next to it, as if it were part of it.
                stitching.unlinked += 1;
                let offset = motion.apply(below.project(plane.origin));
                Rigid { offset, ..*motion }
            }
        };
        let area: f64 = triangles().map(|t| triangle_area(mesh, t)).sum();
        turns.push((motion.angle, area));
        let moved: Vec<DVec2> = local.iter().map(|l| motion.apply(*l)).collect();
        // What is left between the two places of each shared vertex, along the contour.
        let mut seam: Vec<(f64, DVec2)> = Vec::new();
        for (&v, p) in vertices.iter().zip(&moved) {
            if let Some(q) = placed[v as usize] {
                let d = p.distance(q);
                sum_sq += d * d;
                shared_count += 1;
                stitching.max_m = stitching.max_m.max(d);
                seam.push((around[v as usize], q - *p));
            }
        }
        seam.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (&v, p) in vertices.iter().zip(&moved) {
            let slot = &mut placed[v as usize];
            *slot = Some(match (*slot, sewn) {
                (Some(q), false) => (*p + q) * 0.5,
                // Up the meridians the new band follows the seam; across, both bands' true
                // lengths meet half way, which moves a meridian's vertices sideways only.
                (Some(q), true) => DVec2::new(0.5 * (p.x + q.x), q.y),
                (None, false) => *p,
                (None, true) => *p + DVec2::new(0.0, along(&seam, around[v as usize]).y),
            });
        }
        planes.push((band, plane));
        previous = Some((plane, motion));
        if first.is_none() {
            first = previous;
        }
        stitching.bands += 1;
    }
    planes.sort_by_key(|p| p.0);
    if shared_count > 0 {
        stitching.rms_m = (sum_sq / shared_count as f64).sqrt();
    }
    // Meridian up: undo the bands' mean turn.
    let total: f64 = turns.iter().map(|t| t.1).sum();
    let mean_turn = if total > 0.0 {
        turns.iter().map(|t| t.0 * t.1).sum::<f64>() / total
    } else {
        0.0
    };
    let back = DMat2::from_angle(-mean_turn);
    let mut out: Vec<DVec2> = placed
        .into_iter()
        .map(|p| back * p.unwrap_or(DVec2::ZERO))
        .collect();
    let min = out.iter().fold(DVec2::splat(f64::MAX), |m, p| m.min(*p));
    if min.is_finite() {
        for p in &mut out {
            *p -= min;
        }
    }
    (out, planes, stitching)
}

/// The seam's residual on meridian `x` (a place around the dome): linear between shared
/// vertices, constant beyond the ends; nothing without a seam.
fn along(seam: &[(f64, DVec2)], x: f64) -> DVec2 {
    let Some(first) = seam.first() else {
        return DVec2::ZERO;
    };
    let i = seam.partition_point(|s| s.0 < x);
    if i == 0 {
        return first.1;
    }
    if i == seam.len() {
        return seam[i - 1].1;
    }
    let (a, b) = (seam[i - 1], seam[i]);
    if b.0 - a.0 <= 1e-12 {
        return b.1;
    }
    a.1 + (b.1 - a.1) * ((x - a.0) / (b.0 - a.0))
}

/// Unrolls a band across: its surface — the depth `h` of its points behind the plane as a
/// function of their place `x` across and `y` up — is fitted in least squares by a
/// polynomial (degree four across, two up), and every point's place across becomes its arc
/// length along the section at its own height, from the plane's origin. Four degrees follow a
/// circular section to a tenth of a millimetre of arc over ±0.4 rad; a band too small to fit is
/// left as projected. Across only, not up the band too: within a band the meridian turns too
/// little for that to gain length, and the twist its fit would add bends the zones' sides.
fn unroll(plane: &Plane, vertices: &[u32], mesh: &BandMesh, local: &mut [DVec2]) {
    let depth: Vec<f64> = vertices
        .iter()
        .map(|&v| (mesh.positions[v as usize] - plane.origin).dot(plane.normal))
        .collect();
    let Some(section) = Section::fit(local, &depth) else {
        return;
    };
    for l in local.iter_mut() {
        l.x = section.across(l.x, l.y);
    }
}

/// A band's section: `h(x, y)` as a polynomial in scaled coordinates.
struct Section {
    scale: DVec2,
    /// Coefficients of 1, X, X², X³, X⁴, Y, X·Y, Y².
    c: [f64; 8],
}

impl Section {
    fn fit(points: &[DVec2], depth: &[f64]) -> Option<Section> {
        let scale = points
            .iter()
            .fold(DVec2::ZERO, |m, p| m.max(p.abs()))
            .max(DVec2::splat(1e-9));
        // Up terms only where the band has some height.
        let terms = if scale.y > 1e-6 { 8 } else { 5 };
        if points.len() < 2 * terms || scale.x < 1e-6 {
            return None;
        }
        let basis = |p: DVec2| {
            let (x, y) = (p.x / scale.x, p.y / scale.y);
            [1.0, x, x * x, x * x * x, x * x * x * x, y, x * y, y * y]
        };
        let mut a = [[0.0; 9]; 8];
        for (p, h) in points.iter().zip(depth) {
            let b = basis(*p);
            for i in 0..terms {
                for j in 0..terms {
                    a[i][j] += b[i] * b[j];
                }
                a[i][8] += b[i] * h;
            }
        }
        let c = solve(&mut a, terms)?;
        Some(Section { scale, c })
    }

    /// ∂h/∂x at (x, y).
    fn slope(&self, x: f64, y: f64) -> f64 {
        let (x, y, c) = (x / self.scale.x, y / self.scale.y, &self.c);
        (c[1] + 2.0 * c[2] * x + 3.0 * c[3] * x * x + 4.0 * c[4] * x * x * x + c[6] * y)
            / self.scale.x
    }

    /// Arc length along the section at height `y` from x = 0 to `x` (signed).
    fn across(&self, x: f64, y: f64) -> f64 {
        gauss_legendre(x, |t| (1.0 + self.slope(t, y).powi(2)).sqrt())
    }
}

/// ∫₀ᵃ f by five-point Gauss–Legendre quadrature.
#[allow(clippy::excessive_precision)]
fn gauss_legendre(a: f64, f: impl Fn(f64) -> f64) -> f64 {
    const NODES: [(f64, f64); 5] = [
        (0.0, 0.568_888_888_888_888_9),
        (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
        (0.906_179_845_938_664_0, 0.236_926_885_056_189_1),
        (-0.906_179_845_938_664_0, 0.236_926_885_056_189_1),
    ];
    let half = 0.5 * a;
    NODES
        .iter()
        .map(|(t, w)| w * f(half * (1.0 + t)))
        .sum::<f64>()
        * half
}

/// Solves the first `n` rows of the augmented system `a` (column 8 the right-hand side) by
/// Gaussian elimination with partial pivoting; `None` when it is singular.
fn solve(a: &mut [[f64; 9]; 8], n: usize) -> Option<[f64; 8]> {
    let norm = (0..n).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() <= 1e-12 * norm.max(1e-300) {
            return None;
        }
        a.swap(col, pivot);
        let pivot_row = a[col];
        for row in a.iter_mut().take(n).skip(col + 1) {
            let f = row[col] / pivot_row[col];
            for (x, p) in row.iter_mut().zip(pivot_row).skip(col) {
                *x -= f * p;
            }
        }
    }
    let mut x = [0.0; 8];
    for row in (0..n).rev() {
        let sum: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (a[row][8] - sum) / a[row][row];
    }
    Some(x)
}

fn triangle_area(mesh: &BandMesh, t: usize) -> f64 {
    let p = mesh.triangles[t].map(|v| mesh.positions[v as usize]);
    0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plane_is_seen_from_the_side_its_normal_faces_with_y_up() {
        // A wall facing −X (seen from x < 0 looking east): up is +Y, right is south (+Z).
        let plane = Plane::new(DVec3::ZERO, DVec3::NEG_X);
        assert!(plane.up.distance(DVec3::Y) < 1e-12);
        assert!(plane.right.distance(DVec3::Z) < 1e-12);
        // Counter-clockwise seen from the normal's side stays counter-clockwise.
        let p = [DVec3::ZERO, DVec3::Z, DVec3::Y].map(|q| plane.project(q));
        assert!((p[1] - p[0]).perp_dot(p[2] - p[0]) > 0.0);
        // A ceiling facing down gets north up.
        let ceiling = Plane::new(DVec3::ZERO, DVec3::NEG_Y);
        assert!(ceiling.up.distance(DVec3::NEG_Z) < 1e-12);
    }

    #[test]
    fn a_circular_section_unrolls_to_its_arc_length() {
        // A band of a vertical cylinder of radius 5 m seen from inside, ±0.4 rad: depth
        // h = 5 − 5·cos θ at x = 5·sin θ, the same at every height.
        let mut points = Vec::new();
        let mut depth = Vec::new();
        for j in 0..3 {
            for i in 0..=40 {
                let t = -0.4 + 0.02 * i as f64;
                points.push(DVec2::new(5.0 * t.sin(), 0.1 * j as f64));
                depth.push(5.0 - 5.0 * t.cos());
            }
        }
        let section = Section::fit(&points, &depth).unwrap();
        for (p, i) in points.iter().zip(0..) {
            let t = -0.4 + 0.02 * (i % 41) as f64;
            let e = (section.across(p.x, p.y) - 5.0 * t).abs();
            assert!(e < 1e-4, "{t}: {e}");
        }
        // Too few points to fit: none.
        assert!(Section::fit(&points[..5], &depth[..5]).is_none());
    }

    #[test]
    fn a_rigid_fit_recovers_a_rotation_and_translation() {
        let from = [
            DVec2::new(0.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(1.0, 3.0),
        ];
        let r = DMat2::from_angle(0.3);
        let to: Vec<DVec2> = from
            .iter()
            .map(|p| r * *p + DVec2::new(5.0, -1.0))
            .collect();
        let fit = Rigid::fit(&from, &to);
        assert!((fit.angle - 0.3).abs() < 1e-12);
        for (f, t) in from.iter().zip(&to) {
            assert!(fit.apply(*f).distance(*t) < 1e-12);
        }
    }
}
