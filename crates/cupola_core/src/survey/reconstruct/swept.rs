//! Vaults and domes as swept surfaces: a profile in a vertical half-plane, extruded along a
//! horizontal axis (a barrel vault of any section) or revolved about a vertical axis (a dome,
//! an apse's semi-dome, a cone).
//!
//! The profile is a curve seen from a point on the axis at the springing (the lowest point's
//! height), the *star centre*: `ρ(θ)`, its distance at elevation `θ` (0 level, π/2 up the
//! axis). Every historic profile is such a curve, and it makes one set of coordinates serve
//! all of them: a point is `(σ, along, w)` — `σ` the arc length down the profile from the
//! crown, `along` the length along the vault's axis or the azimuth round the dome's, `w` its
//! distance beyond the profile along the ray from the star centre. The chart a TIN is made in
//! is `(±σ, along)` on a vault (left haunch negative) and the azimuthal equidistant
//! `σ·(cos λ, sin λ)` on a dome, whose crown is then an ordinary point.
//!
//! Profiles ([`Profile`]), fitted to the points in the half-plane (a vault's two haunches
//! mirrored onto one, so the fit is symmetric about the crown):
//!
//! * a circle centred on the axis — a hemisphere or a segmental dome;
//! * a circle centred across the axis — two-centred: the pointed vault or dome, each haunch an
//!   arc whose centre lies on the springing line on the other side (Kåsa's algebraic circle);
//! * an ellipse centred on the axis — the elliptical vault, the spheroid dome;
//! * a line — the cone (domes only);
//! * a cubic B-spline of `ρ(θ)`, lightly smoothed — any other profile.
//!
//! The axis itself is found by Nelder–Mead: a vault's azimuth and offset across, a dome's
//! plan position, minimising the RMS of the spline profile, which favours no shape.
//!
//! Limits: vault axes are level and dome axes plumb (a ramped vault or a leaning dome is
//! left to the free-form fallback); a profile must be seen whole from its star centre (true
//! of round, pointed, elliptical and onion profiles); the two haunches of a vault are taken
//! alike.

use super::fit::{nelder_mead, solve3};
use crate::geometry::thin_plate::solve;
use glam::{DVec2, DVec3};
use std::f64::consts::FRAC_PI_2;

const UP: DVec3 = DVec3::Y;

/// How the profile is swept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sweep {
    /// Along the level `axis` through `origin` (on the crown line at the springing height),
    /// `across` the level direction the haunches lie along.
    Extrusion {
        origin: DVec3,
        axis: DVec3,
        across: DVec3,
    },
    /// Round the plumb axis through `origin` (at the springing height); azimuth from `e1`
    /// towards `e2 = up × e1`. An oval dome's plan is squashed by `squash` (its minor
    /// over its major axis, `e1`) before it is revolved; 1 for a round one.
    Revolution {
        origin: DVec3,
        e1: DVec3,
        e2: DVec3,
        squash: f64,
    },
}

impl Sweep {
    /// `p` in the profile's half-plane (distance from the axis, height above the star
    /// centre), its place along the sweep (length or azimuth) and its side of a vault's
    /// crown (±1).
    fn split(&self, p: DVec3) -> (DVec2, f64, f64) {
        match *self {
            Sweep::Extrusion {
                origin,
                axis,
                across,
            } => {
                let d = p - origin;
                let x = d.dot(across);
                (
                    DVec2::new(x.abs(), d.dot(UP)),
                    d.dot(axis),
                    if x < 0.0 { -1.0 } else { 1.0 },
                )
            }
            Sweep::Revolution {
                origin,
                e1,
                e2,
                squash,
            } => {
                let d = p - origin;
                let (x, z) = (d.dot(e1), d.dot(e2) / squash);
                (DVec2::new(x.hypot(z), d.dot(UP)), z.atan2(x), 1.0)
            }
        }
    }

    /// The level vector a unit of the half-plane's distance from the axis is at `along`,
    /// `side` (unit but on an oval).
    fn outward(&self, along: f64, side: f64) -> DVec3 {
        match *self {
            Sweep::Extrusion { across, .. } => across * side,
            Sweep::Revolution { e1, e2, squash, .. } => {
                e1 * along.cos() + e2 * (squash * along.sin())
            }
        }
    }

    /// The unit normal of the surface whose half-plane normal is `n` at `along`, `side`
    /// (normals take the inverse of an oval's squash).
    fn normal_from(&self, n: DVec2, along: f64, side: f64) -> DVec3 {
        let level = match *self {
            Sweep::Extrusion { across, .. } => across * side,
            Sweep::Revolution { e1, e2, squash, .. } => {
                e1 * along.cos() + e2 * (along.sin() / squash)
            }
        };
        (level * n.x + UP * n.y).normalize_or_zero()
    }

    /// An oval's squash; 1 for a vault or a round dome.
    pub fn squash(&self) -> f64 {
        match *self {
            Sweep::Revolution { squash, .. } => squash,
            Sweep::Extrusion { .. } => 1.0,
        }
    }

    /// The point at half-plane position `q`, `along`, `side`.
    fn join(&self, q: DVec2, along: f64, side: f64) -> DVec3 {
        let origin = match *self {
            Sweep::Extrusion { origin, axis, .. } => origin + axis * along,
            Sweep::Revolution { origin, .. } => origin,
        };
        origin + self.outward(along, side) * q.x + UP * q.y
    }

    fn chart(&self, sigma: f64, along: f64, side: f64) -> DVec2 {
        match self {
            Sweep::Extrusion { .. } => DVec2::new(side * sigma, along),
            Sweep::Revolution { .. } => DVec2::new(sigma * along.cos(), sigma * along.sin()),
        }
    }

    /// `(σ, along, side)` of a chart position.
    fn unchart(&self, c: DVec2) -> (f64, f64, f64) {
        match self {
            Sweep::Extrusion { .. } => (c.x.abs(), c.y, if c.x < 0.0 { -1.0 } else { 1.0 }),
            Sweep::Revolution { .. } => (c.length(), c.y.atan2(c.x), 1.0),
        }
    }

    pub fn is_revolution(&self) -> bool {
        matches!(self, Sweep::Revolution { .. })
    }
}

/// A profile in the half-plane, about the star centre at its origin.
#[derive(Clone, Debug, PartialEq)]
pub enum Profile {
    /// A circle; `centre.x < 0` lies across the axis (two-centred).
    Circle { centre: DVec2, radius: f64 },
    /// An ellipse centred on the axis at `centre_y`, semi-axes `a` across and `b` up.
    Ellipse { centre_y: f64, a: f64, b: f64 },
    /// The line from the apex `(0, apex)` falling by `slope` per metre from the axis.
    Line { apex: f64, slope: f64 },
    /// `ρ(θ)` as a uniform cubic B-spline over `[lo, hi]`.
    Spline {
        lo: f64,
        hi: f64,
        coefficients: Vec<f64>,
    },
}

/// The four uniform cubic B-spline weights at `t ∈ [0, 1]`.
fn cubic_weights(t: f64) -> [f64; 4] {
    let s = 1.0 - t;
    [
        s * s * s / 6.0,
        (3.0 * t * t * t - 6.0 * t * t + 4.0) / 6.0,
        (-3.0 * t * t * t + 3.0 * t * t + 3.0 * t + 1.0) / 6.0,
        t * t * t / 6.0,
    ]
}

/// The first coefficient and weights of the spline over `[lo, hi]` with `k` coefficients at
/// `theta` (clamped into the span).
fn spline_span(lo: f64, hi: f64, k: usize, theta: f64) -> (usize, [f64; 4]) {
    let segments = (k - 3) as f64;
    let u = ((theta - lo) / (hi - lo) * segments).clamp(0.0, segments);
    let i = (u.floor() as usize).min(k - 4);
    (i, cubic_weights(u - i as f64))
}

impl Profile {
    /// The distance of the profile from the star centre at elevation `theta` (NaN where the
    /// ray misses it).
    pub fn rho(&self, theta: f64) -> f64 {
        let (c, s) = (theta.cos(), theta.sin());
        match self {
            Profile::Circle { centre, radius } => {
                let dc = c * centre.x + s * centre.y;
                let disc = dc * dc - centre.length_squared() + radius * radius;
                dc + disc.sqrt()
            }
            Profile::Ellipse { centre_y, a, b } => {
                let qa = c * c / (a * a) + s * s / (b * b);
                let qb = -2.0 * s * centre_y / (b * b);
                let qc = centre_y * centre_y / (b * b) - 1.0;
                (-qb + (qb * qb - 4.0 * qa * qc).sqrt()) / (2.0 * qa)
            }
            Profile::Line { apex, slope } => apex / (s + slope * c),
            Profile::Spline {
                lo,
                hi,
                coefficients,
            } => {
                let (i, w) = spline_span(*lo, *hi, coefficients.len(), theta);
                (0..4).map(|j| w[j] * coefficients[i + j]).sum()
            }
        }
    }

    /// `dρ/dθ`, by central differences.
    fn slope(&self, theta: f64) -> f64 {
        let h = 1e-5;
        (self.rho(theta + h) - self.rho(theta - h)) / (2.0 * h)
    }

    /// The profile's point at `theta`.
    fn point(&self, theta: f64) -> DVec2 {
        DVec2::new(theta.cos(), theta.sin()) * self.rho(theta)
    }
}

/// Arc length down the profile from the crown, tabulated in `θ`, and its inverse.
#[derive(Clone, Debug, PartialEq)]
struct ArcTable {
    lo: f64,
    step: f64,
    /// `σ` at `lo + k·step`; the last is the crown, 0.
    sigma: Vec<f64>,
}

impl ArcTable {
    const SAMPLES: usize = 2048;

    fn new(profile: &Profile, lo: f64) -> ArcTable {
        let step = (FRAC_PI_2 - lo) / (Self::SAMPLES - 1) as f64;
        let points: Vec<DVec2> = (0..Self::SAMPLES)
            .map(|k| profile.point(lo + k as f64 * step))
            .collect();
        let mut sigma = vec![0.0; Self::SAMPLES];
        for k in (0..Self::SAMPLES - 1).rev() {
            sigma[k] = sigma[k + 1] + points[k].distance(points[k + 1]);
        }
        ArcTable { lo, step, sigma }
    }

    /// `σ` beyond the table's low end grows at its last rate.
    fn low_rate(&self) -> f64 {
        ((self.sigma[0] - self.sigma[1]) / self.step).max(1e-9)
    }

    fn sigma_of(&self, theta: f64) -> f64 {
        if theta <= self.lo {
            return self.sigma[0] + (self.lo - theta) * self.low_rate();
        }
        let u = ((theta - self.lo) / self.step).min((self.sigma.len() - 1) as f64);
        let k = (u.floor() as usize).min(self.sigma.len() - 2);
        let t = u - k as f64;
        self.sigma[k] * (1.0 - t) + self.sigma[k + 1] * t
    }

    fn theta_of(&self, sigma: f64) -> f64 {
        if sigma >= self.sigma[0] {
            return self.lo - (sigma - self.sigma[0]) / self.low_rate();
        }
        // σ falls with k: the last k whose σ is at least `sigma`.
        let k = self
            .sigma
            .partition_point(|&s| s >= sigma)
            .saturating_sub(1)
            .min(self.sigma.len() - 2);
        let span = self.sigma[k] - self.sigma[k + 1];
        let t = if span > 0.0 {
            (self.sigma[k] - sigma) / span
        } else {
            0.0
        };
        self.lo + (k as f64 + t.clamp(0.0, 1.0)) * self.step
    }
}

/// A fitted swept surface.
#[derive(Clone, Debug, PartialEq)]
pub struct Swept {
    pub sweep: Sweep,
    pub profile: Profile,
    arc: ArcTable,
}

impl Swept {
    /// `profile` swept by `sweep`, charted from elevation `lo` up.
    fn new(sweep: Sweep, profile: Profile, lo: f64) -> Swept {
        let arc = ArcTable::new(&profile, lo);
        Swept {
            sweep,
            profile,
            arc,
        }
    }

    /// `(chart x, chart y, w)` of `p`: see the module's doc.
    pub fn coordinates(&self, p: DVec3) -> DVec3 {
        let (q, along, side) = self.sweep.split(p);
        let theta = q.y.atan2(q.x);
        let w = q.length() - self.profile.rho(theta);
        let c = self.sweep.chart(self.arc.sigma_of(theta), along, side);
        DVec3::new(c.x, c.y, w)
    }

    /// The point at coordinates `c` ([`Swept::coordinates`]).
    pub fn point_at(&self, c: DVec3) -> DVec3 {
        let (sigma, along, side) = self.sweep.unchart(c.truncate());
        let theta = self.arc.theta_of(sigma);
        let rho = self.profile.rho(theta) + c.z;
        self.sweep
            .join(DVec2::new(theta.cos(), theta.sin()) * rho, along, side)
    }

    /// The coordinates halfway between those of `a` and `b` (as [`Swept::coordinates`]). On
    /// a dome the chart's radius is the mean of theirs and its direction their chart
    /// midpoint's, so an edge along a ring stays on it; an edge across the crown, whose chart
    /// midpoint falls near the axis, keeps the plain midpoint.
    pub fn midway(&self, ca: DVec3, cb: DVec3) -> DVec3 {
        let mid = (ca + cb) * 0.5;
        if !self.sweep.is_revolution() {
            return mid;
        }
        let mean = 0.5 * (ca.truncate().length() + cb.truncate().length());
        let m = mid.truncate();
        if m.length() >= 0.5 * mean && m.length() > 0.0 {
            (m.normalize() * mean).extend(mid.z)
        } else {
            mid
        }
    }

    /// The point on the surface between `a` and `b` ([`Swept::midway`]).
    pub fn between(&self, a: DVec3, b: DVec3) -> DVec3 {
        self.point_at(self.midway(self.coordinates(a), self.coordinates(b)))
    }

    /// The chart position of `p`, metres.
    pub fn chart(&self, p: DVec3) -> DVec2 {
        self.coordinates(p).truncate()
    }

    /// The unit normal at `p`'s place on the profile, away from the star centre.
    pub fn normal(&self, p: DVec3) -> DVec3 {
        let (q, along, side) = self.sweep.split(p);
        let theta = q.y.atan2(q.x);
        let (rho, d) = (self.profile.rho(theta), self.profile.slope(theta));
        let (c, s) = (theta.cos(), theta.sin());
        let tangent = DVec2::new(d * c - rho * s, d * s + rho * c);
        let mut n = DVec2::new(tangent.y, -tangent.x).normalize_or_zero();
        if n.dot(DVec2::new(c, s)) < 0.0 {
            n = -n;
        }
        self.sweep.normal_from(n, along, side)
    }

    /// The signed distance of `p` from the surface (positive away from the star centre):
    /// `w` turned onto the profile's normal.
    pub fn distance(&self, p: DVec3) -> f64 {
        let (q, along, side) = self.sweep.split(p);
        if self.sweep.squash() == 1.0 {
            return profile_distance(&self.profile, q);
        }
        // On an oval the half-plane is not to scale: measure from the foot of `p`'s ray.
        let theta = q.y.atan2(q.x);
        let foot = self.sweep.join(
            DVec2::new(theta.cos(), theta.sin()) * self.profile.rho(theta),
            along,
            side,
        );
        (p - foot).dot(self.normal(foot))
    }

    /// The profile's distance from the axis at the springing (θ = 0) and its height at the
    /// crown (θ = π/2), above the star centre.
    pub fn springing_and_crown(&self) -> (f64, f64) {
        (self.profile.rho(0.0), self.profile.rho(FRAC_PI_2))
    }

    /// The height of the star centre (the springing) in the local frame.
    pub fn springing_height(&self) -> f64 {
        match self.sweep {
            Sweep::Extrusion { origin, .. } | Sweep::Revolution { origin, .. } => origin.y,
        }
    }
}

/// The profile a fit used, simplest first.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Model {
    /// A circle centred on the axis (domes only: on a vault it is the cylinder).
    CentredCircle,
    Ellipse,
    /// A circle centred off the axis: two-centred.
    Circle,
    /// Domes only: a cone.
    Line,
    Spline,
}

/// One swept fit and how well the points follow it.
#[derive(Clone, Debug, PartialEq)]
pub struct SweptFit {
    pub swept: Swept,
    pub model: Model,
    /// RMS and largest of the points' distances from the surface, metres.
    pub rms: f64,
    pub max: f64,
}

/// The points in a sweep's half-plane: `(distance from the axis, height)`.
fn half_plane(sweep: &Sweep, points: &[DVec3]) -> Vec<DVec2> {
    points.iter().map(|&p| sweep.split(p).0).collect()
}

/// The spline profile through half-plane points `q` (coefficient count from their number).
fn spline_profile(q: &[DVec2]) -> Option<(Profile, f64)> {
    let theta: Vec<f64> = q.iter().map(|p| p.y.atan2(p.x)).collect();
    let lo = theta.iter().copied().fold(f64::INFINITY, f64::min) - 0.02;
    if !lo.is_finite() || lo >= FRAC_PI_2 {
        return None;
    }
    let k = (q.len() / 10).clamp(4, 12);
    let mut a = vec![0.0f64; k * k];
    let mut b = vec![0.0f64; k];
    for (p, &t) in q.iter().zip(&theta) {
        let (i, w) = spline_span(lo, FRAC_PI_2, k, t);
        for r in 0..4 {
            for c in 0..4 {
                a[(i + r) * k + i + c] += w[r] * w[c];
            }
            b[i + r] += w[r] * p.length();
        }
    }
    // A light second-difference penalty keeps coefficients no point pins down in line.
    let lambda = 1e-3 * q.len() as f64 / k as f64;
    for i in 1..k - 1 {
        let row = [(i - 1, 1.0), (i, -2.0), (i + 1, 1.0)];
        for &(r, x) in &row {
            for &(c, y) in &row {
                a[r * k + c] += lambda * x * y;
            }
        }
    }
    let coefficients = solve(&mut a, &mut b, k)?;
    Some((
        Profile::Spline {
            lo,
            hi: FRAC_PI_2,
            coefficients,
        },
        lo,
    ))
}

/// The analytic profile of `model` through half-plane points `q` (algebraic least squares);
/// `None` where the points do not determine it, or it is a dome's only (a centred circle, a
/// line) and `revolution` is false. The spline is not analytic: see [`spline_profile`].
fn analytic_profile(model: Model, q: &[DVec2], revolution: bool) -> Option<Profile> {
    match model {
        Model::CentredCircle if revolution => centred_circle(q),
        Model::Circle => kasa_circle(q),
        Model::Ellipse => centred_ellipse(q),
        Model::Line if revolution => cone_line(q),
        _ => None,
    }
}

/// The circle centred on the axis: `r² + y² + D·y + F = 0`.
fn centred_circle(q: &[DVec2]) -> Option<Profile> {
    let (mut syy, mut sy, mut n, mut sry, mut sr) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in q {
        let s = p.length_squared();
        syy += p.y * p.y;
        sy += p.y;
        n += 1.0;
        sry += s * p.y;
        sr += s;
    }
    let det = syy * n - sy * sy;
    if det.abs() <= 1e-12 {
        return None;
    }
    let d = (-sry * n + sr * sy) / det;
    let f = (-sr * syy + sry * sy) / det;
    let cy = -d / 2.0;
    let r2 = cy * cy - f;
    (r2 > 0.0).then(|| Profile::Circle {
        centre: DVec2::new(0.0, cy),
        radius: r2.sqrt(),
    })
}

/// Kåsa's circle: `r² + y² + D·r + E·y + F = 0`.
fn kasa_circle(q: &[DVec2]) -> Option<Profile> {
    let (mut a, mut b) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
    for p in q {
        let row = [p.x, p.y, 1.0];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] -= row[i] * p.length_squared();
        }
    }
    let [d, e, f] = solve3(a, b)?;
    let centre = DVec2::new(-d / 2.0, -e / 2.0);
    let r2 = centre.length_squared() - f;
    (r2 > 0.0).then(|| Profile::Circle {
        centre,
        radius: r2.sqrt(),
    })
}

/// The ellipse centred on the axis: `A·r² + B·y² + C·y = 1`.
fn centred_ellipse(q: &[DVec2]) -> Option<Profile> {
    let (mut a, mut b) = ([[0.0f64; 3]; 3], [0.0f64; 3]);
    for p in q {
        let row = [p.x * p.x, p.y * p.y, p.y];
        for i in 0..3 {
            for j in 0..3 {
                a[i][j] += row[i] * row[j];
            }
            b[i] += row[i];
        }
    }
    let [ca, cb, cc] = solve3(a, b)?;
    if ca <= 0.0 || cb <= 0.0 {
        return None;
    }
    let centre_y = -cc / (2.0 * cb);
    let k = 1.0 + cb * centre_y * centre_y;
    Some(Profile::Ellipse {
        centre_y,
        a: (k / ca).sqrt(),
        b: (k / cb).sqrt(),
    })
}

/// A cone's side: `y = apex − slope·r`, falling away from the axis.
fn cone_line(q: &[DVec2]) -> Option<Profile> {
    let (mut sxx, mut sx, mut sxy, mut syv, mut m) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for p in q {
        sxx += p.x * p.x;
        sx += p.x;
        sxy += p.x * p.y;
        syv += p.y;
        m += 1.0;
    }
    let det = sxx * m - sx * sx;
    if det.abs() <= 1e-12 {
        return None;
    }
    let k = (sxy * m - sx * syv) / det;
    let apex = (syv - k * sx) / m;
    (k < 0.0 && apex > 0.0).then_some(Profile::Line { apex, slope: -k })
}

/// The signed distance of half-plane point `q` from `profile` (positive beyond it): its
/// distance along the star centre's ray turned onto the profile's normal.
fn profile_distance(profile: &Profile, q: DVec2) -> f64 {
    let theta = q.y.atan2(q.x);
    let (rho, d) = (profile.rho(theta), profile.slope(theta));
    (q.length() - rho) * rho / rho.hypot(d)
}

/// RMS and largest distance of half-plane points `q` from `profile`; `None` where the
/// profile misses a point's ray or passes behind the star centre.
fn residuals(profile: &Profile, q: &[DVec2]) -> Option<(f64, f64)> {
    let (mut s2, mut max) = (0.0, 0.0f64);
    for &p in q {
        let rho = profile.rho(p.y.atan2(p.x));
        if rho.is_nan() || rho <= 0.0 {
            return None;
        }
        let d = profile_distance(profile, p);
        if !d.is_finite() {
            return None;
        }
        s2 += d * d;
        max = max.max(d.abs());
    }
    Some(((s2 / q.len().max(1) as f64).sqrt(), max))
}

/// The profile of `model` through half-plane points `q`, and the elevation its chart starts
/// from.
fn profile_of(model: Model, q: &[DVec2], revolution: bool) -> Option<(Profile, f64)> {
    let lowest = q
        .iter()
        .map(|p| p.y.atan2(p.x))
        .fold(f64::INFINITY, f64::min);
    if model == Model::Spline {
        return spline_profile(q);
    }
    analytic_profile(model, q, revolution).map(|p| (p, (lowest - 0.1).max(-FRAC_PI_2 + 0.01)))
}

/// The RMS of `points` about the best profile of `model` swept by `sweep` (infinite where it
/// cannot be fitted): the cost the axis search minimises.
fn model_rms(sweep: &Sweep, model: Model, points: &[DVec3]) -> f64 {
    let q = half_plane(sweep, points);
    profile_of(model, &q, sweep.is_revolution())
        .and_then(|(profile, _)| residuals(&profile, &q))
        .map_or(f64::INFINITY, |r| r.0)
}

/// A vault's sweep from its search variables: the axis's azimuth (scaled by the points'
/// extent, so one step size suits both) and the crown line's offset across.
fn extrusion(x: [f64; 2], extent: f64, base: DVec3) -> Sweep {
    let azimuth = x[0] / extent;
    let axis = DVec3::new(azimuth.cos(), 0.0, azimuth.sin());
    let across = UP.cross(axis);
    Sweep::Extrusion {
        origin: base + across * x[1],
        axis,
        across,
    }
}

/// A dome's sweep from its axis's plan position, its plan's major axis `e1` and squash.
fn revolution(x: [f64; 2], height: f64, e1: DVec3, squash: f64) -> Sweep {
    Sweep::Revolution {
        origin: DVec3::new(x[0], height, x[1]),
        e1,
        e2: UP.cross(e1),
        squash,
    }
}

/// The plan's major axis (level, unit) and its squash (minor over major), from the spread of
/// the points in plan: an oval's rings spread as its axes.
fn plan_oval(spread: &Spread) -> (DVec3, f64) {
    let [cxx, cxz, czz] = spread.plan;
    let angle = spread.principal_azimuth();
    let mean = 0.5 * (cxx + czz);
    let half = (0.25 * (cxx - czz).powi(2) + cxz * cxz).sqrt();
    let (major, minor) = (mean + half, (mean - half).max(0.0));
    let squash = if major > 0.0 {
        (minor / major).sqrt()
    } else {
        1.0
    };
    (DVec3::new(angle.cos(), 0.0, angle.sin()), squash)
}

/// Where the points are and how far they spread.
struct Spread {
    mean: DVec3,
    extent: f64,
    springing: f64,
    /// Their covariance in plan: `[xx, xz, zz]`.
    plan: [f64; 3],
}

impl Spread {
    fn of(points: &[DVec3]) -> Spread {
        let mean = points.iter().copied().sum::<DVec3>() / points.len() as f64;
        let mut plan = [0.0; 3];
        for p in points {
            let d = *p - mean;
            plan[0] += d.x * d.x;
            plan[1] += d.x * d.z;
            plan[2] += d.z * d.z;
        }
        Spread {
            mean,
            extent: points
                .iter()
                .map(|p| (*p - mean).length())
                .fold(0.0f64, f64::max)
                .max(1e-3),
            springing: points.iter().map(|p| p.y).fold(f64::INFINITY, f64::min),
            plan,
        }
    }

    /// The azimuth of the points' widest spread in plan.
    fn principal_azimuth(&self) -> f64 {
        let [cxx, cxz, czz] = self.plan;
        0.5 * (2.0 * cxz).atan2(cxx - czz)
    }
}

/// Starting search variables for a vault: the azimuth of `hint` (a fitted cylinder's axis)
/// and of the points' level principal directions, each with the crown line over the middle
/// of the span.
fn extrusion_starts(points: &[DVec3], hint: Option<DVec3>, spread: &Spread) -> Vec<[f64; 2]> {
    let principal = spread.principal_azimuth();
    let mut azimuths = vec![principal, principal + FRAC_PI_2];
    if let Some(h) = hint.filter(|h| h.y.abs() < 0.5) {
        azimuths.insert(0, h.z.atan2(h.x));
    }
    let base = DVec3::new(spread.mean.x, spread.springing, spread.mean.z);
    azimuths
        .into_iter()
        .map(|azimuth| {
            let across = UP.cross(DVec3::new(azimuth.cos(), 0.0, azimuth.sin()));
            let (lo, hi) = points
                .iter()
                .map(|p| (*p - base).dot(across))
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x), b.max(x))
                });
            [azimuth * spread.extent, 0.5 * (lo + hi)]
        })
        .collect()
}

/// The starting plan position of a dome's axis: the centre of the algebraic sphere through
/// the points (`x² + y² + z² + D·x + E·y + F·z + G = 0`), or their mean.
fn revolution_start(points: &[DVec3], spread: &Spread) -> [f64; 2] {
    let mean = spread.mean;
    let mut a = vec![0.0f64; 16];
    let mut b = vec![0.0f64; 4];
    for p in points {
        let d = *p - mean;
        let row = [d.x, d.y, d.z, 1.0];
        for i in 0..4 {
            for j in 0..4 {
                a[i * 4 + j] += row[i] * row[j];
            }
            b[i] -= row[i] * d.length_squared();
        }
    }
    solve(&mut a, &mut b, 4)
        .map(|x| [mean.x - x[0] / 2.0, mean.z - x[2] / 2.0])
        .filter(|c| c.iter().all(|v| v.is_finite()))
        .unwrap_or([mean.x, mean.z])
}

/// Whether the sweep's axis lies among the points (within a tenth of their extent of their
/// plan's bounds, across a vault's span): a vault or dome is swept about an axis over it, and
/// a gently bulging wall is not a sphere of 300 m.
fn axis_among(sweep: &Sweep, points: &[DVec3], spread: &Spread) -> bool {
    let margin = 0.1 * spread.extent;
    let within = |values: &mut dyn Iterator<Item = f64>, at: f64| {
        let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
        at >= lo - margin && at <= hi + margin
    };
    match *sweep {
        Sweep::Extrusion { origin, across, .. } => {
            within(&mut points.iter().map(|p| (*p - origin).dot(across)), 0.0)
        }
        Sweep::Revolution { origin, .. } => {
            within(&mut points.iter().map(|p| p.x), origin.x)
                && within(&mut points.iter().map(|p| p.z), origin.z)
        }
    }
}

/// Every swept fit of `points` (at least eight): as a vault and as a dome, each with every
/// profile that can be fitted, its axis searched for that profile. `hint` is a fitted
/// cylinder's axis.
pub fn fit_swept(points: &[DVec3], hint: Option<DVec3>) -> Vec<SweptFit> {
    if points.len() < 8 || !points.iter().all(|p| p.is_finite()) {
        return Vec::new();
    }
    let spread = Spread::of(points);
    let base = DVec3::new(spread.mean.x, spread.springing, spread.mean.z);
    let step = 0.05 * spread.extent;
    let vault = |x: [f64; 2]| extrusion(x, spread.extent, base);
    let dome = |x: [f64; 2]| revolution(x, spread.springing, DVec3::X, 1.0);
    let (major, squash) = plan_oval(&spread);
    let oval = |x: [f64; 2]| revolution(x, spread.springing, major, squash);
    type Family<'a> = (&'a dyn Fn([f64; 2]) -> Sweep, Vec<[f64; 2]>, &'a [Model]);
    let mut families: Vec<Family> = vec![
        (
            &vault,
            extrusion_starts(points, hint, &spread),
            &[Model::Ellipse, Model::Circle, Model::Spline],
        ),
        (
            &dome,
            vec![revolution_start(points, &spread)],
            &[
                Model::CentredCircle,
                Model::Ellipse,
                Model::Circle,
                Model::Line,
                Model::Spline,
            ],
        ),
    ];
    // An oval dome: revolved after its plan is squashed (an ellipsoid, or any profile).
    if squash < 0.97 && squash > 0.2 {
        families.push((
            &oval,
            vec![revolution_start(points, &spread)],
            &[Model::Ellipse, Model::Spline],
        ));
    }
    let mut fits = Vec::new();
    for (make, starts, models) in families {
        // The axis that the spline, which favours no shape, sweeps best; then each profile's.
        let search = |model: Model, from: [f64; 2]| {
            let cost = |x: [f64; 2]| model_rms(&make(x), model, points);
            let x = nelder_mead(cost, from, step, 200);
            (cost(x), x)
        };
        let Some((_, shape_free)) = starts
            .iter()
            .map(|&s| search(Model::Spline, s))
            .filter(|(c, _)| c.is_finite())
            .min_by(|a, b| a.0.total_cmp(&b.0))
        else {
            continue;
        };
        for &model in models {
            let (rms, x) = if model == Model::Spline {
                (0.0, shape_free)
            } else {
                search(model, shape_free)
            };
            if !rms.is_finite() {
                continue;
            }
            let sweep = make(x);
            if !axis_among(&sweep, points, &spread) {
                continue;
            }
            let q = half_plane(&sweep, points);
            let Some((profile, lo)) = profile_of(model, &q, sweep.is_revolution()) else {
                continue;
            };
            if residuals(&profile, &q).is_none() {
                continue;
            }
            let swept = Swept::new(sweep, profile, lo);
            let (mut s2, mut max) = (0.0, 0.0f64);
            for &p in points {
                let d = swept.distance(p);
                s2 += d * d;
                max = max.max(d.abs());
            }
            let rms = (s2 / points.len() as f64).sqrt();
            if rms.is_finite() && swept.arc.sigma.iter().all(|s| s.is_finite()) {
                fits.push(SweptFit {
                    swept,
                    model,
                    rms,
                    max,
                });
            }
        }
    }
    fits
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn best(fits: &[SweptFit], model: Model, revolution: bool) -> &SweptFit {
        fits.iter()
            .filter(|f| f.model == model && f.swept.sweep.is_revolution() == revolution)
            .min_by(|a, b| a.rms.total_cmp(&b.rms))
            .unwrap_or_else(|| panic!("no {model:?} fit"))
    }

    #[test]
    fn a_pointed_vault_and_a_spheroid_are_recovered_and_their_coordinates_invert() {
        // A pointed vault: span 6 m, arcs of R 4 m centred 1 m either side of the crown
        // line, springing at 3 m; axis at 30° azimuth.
        let (r, e): (f64, f64) = (4.0, 1.0);
        let axis = DVec3::new(30f64.to_radians().cos(), 0.0, 30f64.to_radians().sin());
        let across = UP.cross(axis);
        let base = DVec3::new(500.0, 3.0, -40.0);
        let mut pts = Vec::new();
        for s in 0..5 {
            for k in 0..=12 {
                // The left haunch is the arc about the right centre, and mirrored.
                let phi_top = (e / r).acos();
                let kk = if k <= 6 { k } else { 12 - k } as f64;
                let phi = phi_top * kk / 6.0;
                let x = e - r * phi.cos();
                let x = if k <= 6 { x } else { -x };
                pts.push(base + axis * (1.5 * s as f64) + across * x + UP * (r * phi.sin()));
            }
        }
        let fits = fit_swept(&pts, None);
        let f = best(&fits, Model::Circle, false);
        assert!(f.rms < 1e-4, "{}", f.rms);
        let Profile::Circle { centre, radius } = f.swept.profile else {
            unreachable!()
        };
        assert!(
            (radius - r).abs() < 1e-4 && (centre.x + e).abs() < 1e-4,
            "{f:?}"
        );
        // Coordinates invert, and the crown is the chart's middle.
        for &p in &pts {
            let c = f.swept.coordinates(p);
            assert!(f.swept.point_at(c).distance(p) < 1e-6, "{p} {c}");
        }
        assert!(f.swept.chart(pts[6]).x.abs() < 1e-3);
        // A spheroid dome, 9 m across and 6 m high, over a quarter of its azimuths.
        let mut dome = Vec::new();
        for ring in 0..8 {
            let phi = ring as f64 / 8.0 * FRAC_PI_2;
            for k in 0..=6 {
                let lam = k as f64 / 6.0 * PI / 2.0;
                let (rr, y) = (4.5 * phi.cos(), 6.0 * phi.sin());
                dome.push(DVec3::new(
                    10.0 + rr * lam.cos(),
                    2.0 + y,
                    3.0 + rr * lam.sin(),
                ));
            }
        }
        dome.push(DVec3::new(10.0, 8.0, 3.0));
        let fits = fit_swept(&dome, None);
        let f = best(&fits, Model::Ellipse, true);
        assert!(f.rms < 1e-4, "{}", f.rms);
        let Profile::Ellipse { a, b, centre_y } = f.swept.profile else {
            unreachable!()
        };
        assert!(
            (a - 4.5).abs() < 1e-3 && (b - 6.0).abs() < 1e-3 && centre_y.abs() < 1e-3,
            "{a} {b} {centre_y}"
        );
        let crown = f.swept.chart(DVec3::new(10.0, 8.0, 3.0));
        assert!(crown.length() < 1e-3, "{crown}");
        for &p in &dome {
            let c = f.swept.coordinates(p);
            assert!(f.swept.point_at(c).distance(p) < 1e-6, "{p} {c}");
            assert!(f.swept.normal(p).dot(p - DVec3::new(10.0, 2.0, 3.0)) > 0.0);
        }
    }
}
