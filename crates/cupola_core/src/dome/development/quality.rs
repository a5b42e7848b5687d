//! How faithful a development is: the boundary lengths of the study's Table 1, the
//! distortion over every edge and corner, and the check that the island lies flat without
//! overlapping itself.
//!
//! An island is free of overlaps when no triangle is turned over and its boundary does not
//! cross itself: a map of a surface that keeps every triangle's orientation is locally one to
//! one, and with a simple boundary it is one to one everywhere. Both are checked rather than
//! every pair of triangles.

pub use crate::geometry::boundary::boundary_loops;
use glam::{DVec2, DVec3};

/// Signed area of a closed polygon.
pub fn signed_area(points: &[DVec2]) -> f64 {
    let n = points.len();
    0.5 * (0..n)
        .map(|i| points[i].perp_dot(points[(i + 1) % n]))
        .sum::<f64>()
}

/// Triangles turned over: `(on the dome, by the development)`. On the dome: the triangle
/// faces away from the side its band is seen from (`facing[t]`, its band's normal), a fold
/// the model itself has — or, turned over by the development, is narrower than `sliver_m`
/// on the model and overlaps its neighbours by less (a sliver along a line of the model,
/// narrower than the drawing's resolution, whose overlap no print shows). By
/// the development: any other triangle with area that the development turns over or
/// flattens to nothing.
pub fn inverted(
    positions: &[DVec3],
    plane: &[DVec2],
    triangles: &[[u32; 3]],
    facing: impl Fn(usize) -> DVec3,
    sliver_m: f64,
) -> (usize, usize) {
    let (mut on_dome, mut by_development) = (0, 0);
    for (i, t) in triangles.iter().enumerate() {
        let p = t.map(|v| positions[v as usize]);
        let q = t.map(|v| plane[v as usize]);
        let cross = (p[1] - p[0]).cross(p[2] - p[0]);
        let area3 = 0.5 * cross.length();
        let area2 = 0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]);
        if area3 <= 1e-12 {
            continue;
        }
        if cross.dot(facing(i)) < 0.0 {
            on_dome += 1;
        } else if area2 <= 1e-9 * area3 {
            let longest3 = (0..3)
                .map(|k| p[k].distance(p[(k + 1) % 3]))
                .fold(0.0, f64::max);
            let longest2 = (0..3)
                .map(|k| q[k].distance(q[(k + 1) % 3]))
                .fold(0.0, f64::max)
                .max(1e-300);
            let (width, overlap) = (2.0 * area3 / longest3, -2.0 * area2 / longest2);
            if width < sliver_m && overlap < sliver_m {
                on_dome += 1;
            } else {
                by_development += 1;
            }
        }
    }
    (on_dome, by_development)
}

/// Pairs of boundary segments that cross, over all loops (segments that share a vertex
/// excepted). Sweeps the segments in order of their least x.
///
/// Two segments that cross by less than `touch_m` (an end within it of the other segment)
/// only touch: a sliver of the model on the boundary, turned over, makes no overlap a drawing
/// shows. 0 counts every crossing.
pub fn boundary_crossings(plane: &[DVec2], loops: &[Vec<u32>], touch_m: f64) -> usize {
    let mut segments: Vec<(u32, u32)> = loops
        .iter()
        .flat_map(|l| (0..l.len()).map(move |i| (l[i], l[(i + 1) % l.len()])))
        .filter(|(a, b)| a != b)
        .collect();
    let min_x = |s: &(u32, u32)| plane[s.0 as usize].x.min(plane[s.1 as usize].x);
    segments.sort_by(|a, b| min_x(a).total_cmp(&min_x(b)));
    let mut count = 0;
    for (i, s) in segments.iter().enumerate() {
        let max_x = plane[s.0 as usize].x.max(plane[s.1 as usize].x);
        for t in &segments[i + 1..] {
            if min_x(t) > max_x {
                break;
            }
            if s.0 == t.0 || s.0 == t.1 || s.1 == t.0 || s.1 == t.1 {
                continue;
            }
            let [a, b, c, d] = [s.0, s.1, t.0, t.1].map(|v| plane[v as usize]);
            if segments_cross(a, b, c, d) && !touch(a, b, c, d, touch_m) {
                count += 1;
            }
        }
    }
    count
}

/// Whether an end of segment `ab` or `cd` lies within `within` of the other segment.
fn touch(a: DVec2, b: DVec2, c: DVec2, d: DVec2, within: f64) -> bool {
    if within <= 0.0 {
        return false;
    }
    let off = |p: DVec2, q: DVec2, r: DVec2| {
        let e = r - q;
        let t = ((p - q).dot(e) / e.length_squared().max(1e-300)).clamp(0.0, 1.0);
        p.distance(q + e * t)
    };
    off(a, c, d)
        .min(off(b, c, d))
        .min(off(c, a, b))
        .min(off(d, a, b))
        < within
}

fn segments_cross(a: DVec2, b: DVec2, c: DVec2, d: DVec2) -> bool {
    let side = |p: DVec2, q: DVec2, r: DVec2| (q - p).perp_dot(r - p);
    let (d1, d2) = (side(a, b, c), side(a, b, d));
    let (d3, d4) = (side(c, d, a), side(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// The four sides of an island's outer boundary, as vertex chains counter-clockwise in a
/// frame that says where each vertex lies on the zone — for a zone of a dome its place around
/// (growing to the right as seen from inside) and its height: bottom (left to right), right
/// (upwards), top (right to left), left (downwards). The frame, not the development, orders
/// them, so they do not move with how the development bends or which side it is seen from.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Sides {
    pub bottom: Vec<u32>,
    pub right: Vec<u32>,
    pub top: Vec<u32>,
    pub left: Vec<u32>,
}

/// What lies across an edge of a zone's boundary.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Across {
    /// A zone of the same tier: the edge is on a meridian side (left or right).
    SameTier,
    /// A zone of another tier, an open edge of the mesh (its rim, its eye, a hole) or the
    /// summit cap's line: the edge is on a section side (bottom or top).
    Section,
}

impl Sides {
    /// The sides of `outer`, a boundary loop of a zone, with `frame` the place of each vertex
    /// and `across` what lies across each of its edges.
    ///
    /// The corners are where the zone's sector and tier boundaries meet: a left or right side
    /// is a run of edges shared with zones of the same tier (rising for the right, falling
    /// for the left), the bottom and top run between them, whatever the triangulation. A
    /// hole in the scan that cuts into a side leaves it one side. Where the zone has no two
    /// such runs (a tier of one zone, a boundary the holes break up), the corners are the
    /// boundary vertices nearest the corners of the loop's bounds in the frame
    /// ([`Sides::by_bounds`]).
    pub fn of_zone(frame: &[DVec2], outer: &[u32], across: impl Fn(u32, u32) -> Across) -> Sides {
        let ring = counter_clockwise(frame, outer);
        by_neighbours(frame, &ring, across).unwrap_or_else(|| Sides::by_bounds(frame, &ring))
    }

    /// The sides of `outer` with its corners at the boundary vertices nearest the corners of
    /// its bounds in `frame`.
    pub fn by_bounds(frame: &[DVec2], outer: &[u32]) -> Sides {
        if outer.len() < 4 {
            return Sides::default();
        }
        let ring = counter_clockwise(frame, outer);
        let pts: Vec<DVec2> = ring.iter().map(|&v| frame[v as usize]).collect();
        let min = pts.iter().fold(DVec2::splat(f64::MAX), |m, p| m.min(*p));
        let max = pts.iter().fold(DVec2::splat(f64::MIN), |m, p| m.max(*p));
        let size = (max - min).max(DVec2::splat(1e-12));
        let corner = |c: DVec2| {
            (0..pts.len())
                .min_by(|&i, &j| {
                    let d = |k: usize| ((pts[k] - min) / size - c).length_squared();
                    d(i).total_cmp(&d(j))
                })
                .unwrap_or(0)
        };
        let [bl, br, tr, tl] = [
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(1.0, 1.0),
            DVec2::new(0.0, 1.0),
        ]
        .map(corner);
        Sides::between(&ring, [bl, br, tr, tl])
    }

    /// The sides of `ring` between its corners `[bl, br, tr, tl]` (positions in it).
    fn between(ring: &[u32], [bl, br, tr, tl]: [usize; 4]) -> Sides {
        let chain = |from: usize, to: usize| {
            let n = ring.len();
            let steps = (to + n - from) % n;
            (0..=steps)
                .map(|k| ring[(from + k) % n])
                .collect::<Vec<u32>>()
        };
        Sides {
            bottom: chain(bl, br),
            right: chain(br, tr),
            top: chain(tr, tl),
            left: chain(tl, bl),
        }
    }
}

/// `outer` as it runs counter-clockwise in `frame`.
fn counter_clockwise(frame: &[DVec2], outer: &[u32]) -> Vec<u32> {
    let pts: Vec<DVec2> = outer.iter().map(|&v| frame[v as usize]).collect();
    let mut ring = outer.to_vec();
    if signed_area(&pts) < 0.0 {
        ring.reverse();
    }
    ring
}

/// The sides of `ring` (counter-clockwise in `frame`) from the runs of its edges that other
/// zones of the same tier share: the rising ones make the right side, the falling ones the
/// left. `None` unless they form one block of each.
fn by_neighbours(
    frame: &[DVec2],
    ring: &[u32],
    across: impl Fn(u32, u32) -> Across,
) -> Option<Sides> {
    let n = ring.len();
    if n < 4 {
        return None;
    }
    let meridian: Vec<bool> = (0..n)
        .map(|i| across(ring[i], ring[(i + 1) % n]) == Across::SameTier)
        .collect();
    // Start where a run starts, so no run wraps past the end.
    let first = (0..n).find(|&i| meridian[i] != meridian[(i + n - 1) % n])?;
    let at = |k: usize| (first + k) % n;
    let height = |k: usize| frame[ring[at(k)] as usize].y;
    let (lo, hi) = (0..n).fold((f64::MAX, f64::MIN), |(lo, hi), k| {
        (lo.min(height(k)), hi.max(height(k)))
    });
    // Runs of meridian edges as (first vertex, last vertex), offsets from `first`; a run
    // that hardly rises or falls (a neighbour's corner touching the bottom or top) is not a
    // side.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut k = 0;
    while k < n {
        if !meridian[at(k)] {
            k += 1;
            continue;
        }
        let start = k;
        while k < n && meridian[at(k)] {
            k += 1;
        }
        // Up one side and down the other with no top between (a closed apex or summit,
        // where both meet in one point): two runs, split at the point.
        let top = (start..=k).max_by(|&i, &j| height(i).total_cmp(&height(j)))?;
        let sides = if height(top) - height(start).max(height(k)) > 0.05 * (hi - lo) {
            vec![(start, top), (top, k)]
        } else {
            vec![(start, k)]
        };
        for (s, e) in sides {
            if (height(e) - height(s)).abs() > 0.05 * (hi - lo) {
                runs.push((s, e));
            }
        }
    }
    let up: Vec<bool> = runs.iter().map(|&(s, e)| height(e) > height(s)).collect();
    let m = runs.len();
    let changes = (0..m).filter(|&i| up[i] != up[(i + 1) % m]).count();
    if changes != 2 {
        return None;
    }
    let opens = |rising: bool| (0..m).find(|&i| up[i] == rising && up[(i + m - 1) % m] != rising);
    let closes = |rising: bool| (0..m).find(|&i| up[i] == rising && up[(i + 1) % m] != rising);
    let (r0, r1) = (opens(true)?, closes(true)?);
    let (l0, l1) = (opens(false)?, closes(false)?);
    Some(Sides::between(
        ring,
        [
            at(runs[l1].1),
            at(runs[r0].0),
            at(runs[r1].1),
            at(runs[l0].0),
        ],
    ))
}

/// The scale a development is measured at: five times the drawing's resolution
/// `resolution_m` (10 cm on the monument at 1:100, a millimetre on the print).
pub fn measure_window(resolution_m: f64) -> f64 {
    5.0 * resolution_m
}

/// The half-width of the window a side is measured over ([`side_lengths`]): the
/// [`measure_window`], and at least four of the side's mean edges.
pub fn side_window(on_dome: &[DVec3], resolution_m: f64) -> f64 {
    let n = on_dome.len().saturating_sub(1).max(1);
    let mean = on_dome.windows(2).map(|w| w[0].distance(w[1])).sum::<f64>() / n as f64;
    measure_window(resolution_m).max(4.0 * mean)
}

/// The length of one side on the dome and in the development, measured at a resolution:
/// every inner vertex of each chain is replaced by the value at it of a quadratic fitted by
/// least squares, over arc length on the dome, to the vertices within `half_window` of it
/// (a window shrunk near the ends, so the corners stay where they are, and left alone with
/// fewer than five vertices in it); the lengths are those of the smoothed chains.
///
/// Why: noise across a side adds length, about σ²/spacing per edge for a deviation σ at a
/// vertex spacing — on a scan at 1 cm with 2 mm of noise a third of a metre over 10 m —
/// which no development can keep, while a local quadratic follows a smooth side (a circle of
/// radius R to about h⁴/R³ over a window h), so smooth sides keep their length.
/// (Savitzky & Golay 1964, over arc length rather than a uniform step.) A crease the side
/// runs over (a pointed vault's apex: the chain turns by more than [`CREASE_DEG`] between the
/// chords of the window either side) is a corner too: the chain is measured in pieces
/// between its creases, or a quadratic would cut each one short.
pub fn side_lengths(on_dome: &[DVec3], in_plane: &[DVec2], half_window: f64) -> (f64, f64) {
    let creases = creases(on_dome, half_window);
    if creases.is_empty() || in_plane.len() != on_dome.len() {
        return smoothed_lengths(on_dome, in_plane, half_window);
    }
    let mut total = (0.0, 0.0);
    let mut from = 0;
    for k in creases.into_iter().chain([on_dome.len() - 1]) {
        let (a, b) = smoothed_lengths(&on_dome[from..=k], &in_plane[from..=k], half_window);
        total = (total.0 + a, total.1 + b);
        from = k;
    }
    total
}

/// The turn, degrees, between the chords either side of a vertex of a side beyond which the
/// side has a crease there ([`side_lengths`]): noise of millimetres over a window of
/// decimetres turns them by a degree or two.
pub const CREASE_DEG: f64 = 20.0;

/// The inner vertices of a chain where it creases: where the chords to the ends of the
/// window either side turn by more than [`CREASE_DEG`], the vertex of the largest turn
/// within a window.
fn creases(chain: &[DVec3], half_window: f64) -> Vec<usize> {
    let n = chain.len();
    if n < 3 {
        return Vec::new();
    }
    let mut arc = vec![0.0; n];
    for k in 1..n {
        arc[k] = arc[k - 1] + chain[k].distance(chain[k - 1]);
    }
    // The window either side of each vertex: the first vertices half a window away.
    let reach: Vec<(usize, usize)> = (0..n)
        .map(|k| {
            let back = (0..k)
                .rev()
                .find(|&j| arc[k] - arc[j] >= half_window)
                .unwrap_or(0);
            let ahead = (k + 1..n)
                .find(|&j| arc[j] - arc[k] >= half_window)
                .unwrap_or(n - 1);
            (back, ahead)
        })
        .collect();
    let turn: Vec<f64> = (0..n)
        .map(|k| {
            let (back, ahead) = reach[k];
            let (u, v) = (chain[k] - chain[back], chain[ahead] - chain[k]);
            if k == 0 || k == n - 1 || u.length() <= 0.0 || v.length() <= 0.0 {
                0.0
            } else {
                u.angle_between(v).to_degrees()
            }
        })
        .collect();
    (1..n - 1)
        .filter(|&k| {
            let (back, ahead) = reach[k];
            turn[k] > CREASE_DEG
                && (back..=ahead)
                    .filter(|&j| j != k)
                    .all(|j| turn[j] < turn[k] || (turn[j] == turn[k] && j > k))
        })
        .collect()
}

/// [`side_lengths`] of a chain without creases.
fn smoothed_lengths(on_dome: &[DVec3], in_plane: &[DVec2], half_window: f64) -> (f64, f64) {
    let n = on_dome.len();
    let lengths = |dome: &[DVec3], plane: &[DVec2]| {
        (
            dome.windows(2).map(|w| w[0].distance(w[1])).sum(),
            plane.windows(2).map(|w| w[0].distance(w[1])).sum(),
        )
    };
    if n < 3 || in_plane.len() != n {
        return lengths(on_dome, in_plane);
    }
    let mut arc = vec![0.0; n];
    for k in 1..n {
        arc[k] = arc[k - 1] + on_dome[k].distance(on_dome[k - 1]);
    }
    let total = arc[n - 1];
    let mut dome = on_dome.to_vec();
    let mut plane = in_plane.to_vec();
    let (mut lo, mut hi) = (0, 0);
    for k in 1..n - 1 {
        let h = half_window.min(arc[k]).min(total - arc[k]);
        while arc[lo] < arc[k] - h {
            lo += 1;
        }
        while hi + 1 < n && arc[hi + 1] <= arc[k] + h {
            hi += 1;
        }
        let (from, to) = (lo.min(k), hi.max(k));
        if to - from + 1 < 5 {
            continue;
        }
        // The constant of the quadratic fitted to the window: a weighted sum of its vertices.
        let mut m = [0.0f64; 5];
        for j in from..=to {
            let t = arc[j] - arc[k];
            let mut p = 1.0;
            for mk in &mut m {
                *mk += p;
                p *= t;
            }
        }
        let normal =
            glam::DMat3::from_cols_array(&[m[0], m[1], m[2], m[1], m[2], m[3], m[2], m[3], m[4]]);
        let det = normal.determinant();
        if !(det.is_finite() && det.abs() > 1e-12 * (m[0] * m[2] * m[4]).abs().max(1e-300)) {
            continue;
        }
        let row = normal.inverse().row(0);
        let (mut p3, mut p2) = (DVec3::ZERO, DVec2::ZERO);
        for j in from..=to {
            let t = arc[j] - arc[k];
            let w = row.x + row.y * t + row.z * t * t;
            p3 += on_dome[j] * w;
            p2 += in_plane[j] * w;
        }
        dome[k] = p3;
        plane[k] = p2;
    }
    lengths(&dome, &plane)
}

/// Distortion of a development over all its edges and corners.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Distortion {
    /// Largest and RMS |l₂/l₃ − 1| over the distances measured at the drawing's resolution
    /// ([`distortion`]).
    pub max_linear: f64,
    pub rms_linear: f64,
    /// Area in the plane over area on the surface.
    pub area_ratio: f64,
    /// Largest change of a triangle's corner angle, degrees.
    pub max_angle_deg: f64,
    /// Distances measured.
    pub edges: usize,
}

/// How much a development stretches or shrinks the surface, as a print at the drawing's
/// resolution can show it: the change |l₂/l₃ − 1| of lengths about `window_m` long, and
/// every corner's change of angle (but a sliver's, [`SLIVER_WIDTH_M`]).
///
/// The lengths are every edge at least `window_m` long, and chords about a cube of side
/// `window_m` long: the surface is cut into such cubes, each represented by its triangle
/// nearest its centre of area, and the chord between the centres of the representatives of
/// two neighbouring cubes (at least half a cube long) counts by the smaller of two stretches
/// along it: the chord's own in the plane, and the mean of its two end triangles' stretches
/// in its direction (each triangle's linear map applied to the chord's direction laid into
/// its plane). Why: an edge shorter than the drawing can show reads what no print shows —
/// scan noise tilts a triangle across the surface, and across an edge of 1 cm a 2 mm step
/// adds a fifth to its length that a projection drops — while a straight chord reads short
/// across a crease that the development unrolls exactly (a pointed vault's apex). A stretch
/// or shear of the zone shows in both; noise only in its triangles; a crease only in the
/// chord. No chord is measured from a cube the surface turns through (its triangles' normals
/// summed by area less than 0.7 of its area: a cone's tip), between cubes that face more than
/// 30° apart (through the air, not along the surface), nor where the chord lands in the plane
/// more than half its length from where its ends' triangles take it (across a cut the
/// development opened, a cone's seam). With `window_m` 0 every edge is measured as it is.
pub fn distortion(
    positions: &[DVec3],
    plane: &[DVec2],
    triangles: &[[u32; 3]],
    window_m: f64,
) -> Distortion {
    let mut d = Distortion::default();
    let mut sum_sq = 0.0;
    let mut measure = |e: f64| {
        d.max_linear = d.max_linear.max(e);
        sum_sq += e * e;
        d.edges += 1;
    };
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
        .map(|(a, b)| (a.min(b), a.max(b)))
        .filter(|(a, b)| a != b)
        .collect();
    edges.sort_unstable();
    edges.dedup();
    for &(a, b) in &edges {
        let l3 = positions[a as usize].distance(positions[b as usize]);
        if l3 > 1e-12 && l3 >= window_m {
            measure((plane[a as usize].distance(plane[b as usize]) / l3 - 1.0).abs());
        }
    }
    if window_m.is_finite() && window_m > 0.0 {
        for e in chord_stretches(positions, plane, triangles, window_m) {
            measure(e);
        }
    }
    if d.edges > 0 {
        d.rms_linear = (sum_sq / d.edges as f64).sqrt();
    }
    let (mut a3, mut a2) = (0.0, 0.0);
    // The sine of half the largest angle change so far, less a margin for rounding: a
    // triangle whose map cannot turn an angle by more is not looked at corner by corner.
    let mut skip_below = -1.0;
    for t in triangles {
        let p = t.map(|v| positions[v as usize]);
        let q = t.map(|v| plane[v as usize]);
        let area3 = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
        a3 += area3;
        a2 += 0.5 * (q[1] - q[0]).perp_dot(q[2] - q[0]);
        let longest = (0..3)
            .map(|k| p[k].distance(p[(k + 1) % 3]))
            .fold(0.0, f64::max);
        if 2.0 * area3 < SLIVER_WIDTH_M * longest {
            continue;
        }
        if most_turn_sin(p, q) < skip_below {
            continue;
        }
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            let u3 = (p[i] - p[k], p[j] - p[k]);
            let u2 = (q[i] - q[k], q[j] - q[k]);
            if u3.0.length() <= 1e-12 || u3.1.length() <= 1e-12 {
                continue;
            }
            let angle3 = u3.0.angle_between(u3.1);
            let angle2 = u2.0.angle_to(u2.1).abs();
            d.max_angle_deg = d.max_angle_deg.max((angle2 - angle3).abs().to_degrees());
        }
        skip_below = (0.5 * d.max_angle_deg.to_radians() - 1e-9).sin();
    }
    d.area_ratio = if a3 > 0.0 { a2 / a3 } else { 0.0 };
    d
}

/// The sine of half the most a triangle's map from the surface (corners `p`) to the plane
/// (corners `q`) can change an angle between two directions: with σ₁ ≥ σ₂ its singular
/// values, an angle changes by at most 2·asin((σ₁ − σ₂)/(σ₁ + σ₂)), so this is
/// (σ₁ − σ₂)/(σ₁ + σ₂); 1 where the map collapses the triangle. The σ² are the eigenvalues of
/// G₃⁻¹·G₂, the Gram matrices of the two edges from the first corner on the surface and in
/// the plane.
fn most_turn_sin(p: [DVec3; 3], q: [DVec2; 3]) -> f64 {
    let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
    let (f1, f2) = (q[1] - q[0], q[2] - q[0]);
    let g3 = [e1.dot(e1), e1.dot(e2), e2.dot(e2)];
    let g2 = [f1.dot(f1), f1.dot(f2), f2.dot(f2)];
    let det3 = g3[0] * g3[2] - g3[1] * g3[1];
    if det3 <= 0.0 {
        return 1.0;
    }
    let product = (g2[0] * g2[2] - g2[1] * g2[1]) / det3;
    let sum = (g3[2] * g2[0] - 2.0 * g3[1] * g2[1] + g3[0] * g2[2]) / det3;
    let root = (0.25 * sum * sum - product).max(0.0).sqrt();
    let (l1, l2) = (0.5 * sum + root, (0.5 * sum - root).max(0.0));
    let (s1, s2) = (l1.sqrt(), l2.sqrt());
    if s2 > 0.0 { (s1 - s2) / (s1 + s2) } else { 1.0 }
}

/// Triangles narrower than this, metres, have no corner angles [`distortion`] reads: the
/// slivers a cut leaves next to a vertex or where two cuts cross near an edge, whose
/// angles no print shows (and a sliver of a millimetre turns its angles by tens of degrees
/// for a tenth of a millimetre).
pub const SLIVER_WIDTH_M: f64 = 0.001;

/// The chords' stretches of [`distortion`], in a fixed order.
fn chord_stretches(
    positions: &[DVec3],
    plane: &[DVec2],
    triangles: &[[u32; 3]],
    window_m: f64,
) -> Vec<f64> {
    use std::collections::BTreeMap;
    let centre3 = |t: &[u32; 3]| t.iter().map(|&v| positions[v as usize]).sum::<DVec3>() / 3.0;
    let centre2 = |t: &[u32; 3]| t.iter().map(|&v| plane[v as usize]).sum::<DVec2>() / 3.0;
    /// One cube of the surface: Σ area·centre and Σ area, then its representative triangle
    /// and how far its centre lies from the cube's centre of area.
    #[derive(Default)]
    struct Cube {
        moment: DVec3,
        area: f64,
        /// Σ area·normal.
        facing: DVec3,
        nearest: Option<(f64, usize)>,
    }
    let mut cubes: BTreeMap<(i64, i64, i64), Cube> = BTreeMap::new();
    let cube_of = |c: DVec3| {
        let at = (c / window_m).floor();
        (at.x as i64, at.y as i64, at.z as i64)
    };
    let area = |t: &[u32; 3]| {
        let p = t.map(|v| positions[v as usize]);
        0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
    };
    for t in triangles {
        let a = area(t);
        if a > 1e-18 {
            let c = centre3(t);
            let p = t.map(|v| positions[v as usize]);
            let e = cubes.entry(cube_of(c)).or_default();
            e.moment += c * a;
            e.area += a;
            e.facing += 0.5 * (p[1] - p[0]).cross(p[2] - p[0]);
        }
    }
    for (k, t) in triangles.iter().enumerate() {
        if area(t) > 1e-18 {
            let c = centre3(t);
            let e = cubes.get_mut(&cube_of(c)).expect("every cube was made");
            let off = c.distance(e.moment / e.area);
            if e.nearest.is_none_or(|(best, _)| off < best) {
                e.nearest = Some((off, k));
            }
        }
    }
    // Triangle `k`'s linear map applied to 3D vector `d` laid into its plane, and the
    // stretch along it; None where `d` has next to nothing in its plane.
    let image = |k: usize, d: DVec3| -> Option<(DVec2, f64)> {
        let t = &triangles[k];
        let p = t.map(|v| positions[v as usize]);
        let q = t.map(|v| plane[v as usize]);
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let n = e1.cross(e2).normalize_or_zero();
        let along = d - n * d.dot(n);
        if along.length() < 0.5 * d.length() {
            return None;
        }
        let (g11, g12, g22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
        let det = g11 * g22 - g12 * g12;
        if det.abs() <= 1e-24 {
            return None;
        }
        let (b1, b2) = (along.dot(e1), along.dot(e2));
        let (x, y) = ((g22 * b1 - g12 * b2) / det, (g11 * b2 - g12 * b1) / det);
        let image = (q[1] - q[0]) * x + (q[2] - q[0]) * y;
        Some((image, (image.length() / along.length() - 1.0).abs()))
    };
    // A cube the surface turns through (the tip of a cone, a ridge) has no one tangent
    // plane: a chord from it cuts through the air, not along the surface; so has a chord
    // between cubes whose surfaces face apart by more than this.
    let flat = |c: &Cube| c.facing.length() >= 0.7 * c.area;
    let apart = 30f64.to_radians().cos();
    let mut out = Vec::new();
    for (&(x, y, z), cube) in &cubes {
        let Some((_, a)) = cube.nearest.filter(|_| flat(cube)) else {
            continue;
        };
        // Each pair once: the neighbours after this cube in the lexicographic order.
        for (dx, dy, dz) in (-1..=1)
            .flat_map(|dx| (-1..=1).flat_map(move |dy| (-1..=1).map(move |dz| (dx, dy, dz))))
            .filter(|&o| o > (0, 0, 0))
        {
            let Some((_, b)) = cubes
                .get(&(x + dx, y + dy, z + dz))
                .filter(|c| flat(c) && c.facing.normalize().dot(cube.facing.normalize()) >= apart)
                .and_then(|c| c.nearest)
            else {
                continue;
            };
            let (a3, b3) = (centre3(&triangles[a]), centre3(&triangles[b]));
            let l3 = a3.distance(b3);
            if l3 < 0.5 * window_m {
                continue;
            }
            let in_plane = centre2(&triangles[b]) - centre2(&triangles[a]);
            let chord = (in_plane.length() / l3 - 1.0).abs();
            let d = b3 - a3;
            let (image, local) = match (image(a, d), image(b, d)) {
                (Some(u), Some(v)) => (0.5 * (u.0 + v.0), 0.5 * (u.1 + v.1)),
                (Some(u), None) | (None, Some(u)) => u,
                (None, None) => continue,
            };
            // Where the chord lands in the plane nowhere near where its ends' triangles take
            // it, it crosses a cut the development opened (a cone's seam): no length of it.
            if in_plane.distance(image) > 0.5 * image.length() {
                continue;
            }
            out.push(chord.min(local));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_corner_of_a_triangle_turns_more_than_its_map_allows() {
        let mut rng = crate::generate::Rng::new(31);
        let mut r = || rng.unit() * 2.0 - 1.0;
        let mut tight = 0.0f64;
        for _ in 0..20_000 {
            let p = [0, 1, 2].map(|_| DVec3::new(r(), r(), r()));
            let q = [0, 1, 2].map(|_| DVec2::new(r(), r()));
            let most = 2.0 * most_turn_sin(p, q).clamp(-1.0, 1.0).asin();
            for k in 0..3 {
                let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                let angle3 = (p[i] - p[k]).angle_between(p[j] - p[k]);
                let angle2 = (q[i] - q[k]).angle_to(q[j] - q[k]).abs();
                let turn = (angle2 - angle3).abs();
                assert!(turn <= most + 1e-9, "{turn} > {most}: {p:?} {q:?}");
                tight = tight.max(turn / most.max(1e-12));
            }
        }
        // The bound is the map's, not loose: some corner comes near it.
        assert!(tight > 0.99, "{tight}");
        // A rigid motion turns nothing; a shear of a fifth at most 2·asin(0.0995).
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let q = [DVec2::ZERO, DVec2::X, DVec2::Y];
        assert!(most_turn_sin(p, q).abs() < 1e-12);
        let sheared = [DVec2::ZERO, DVec2::X, DVec2::new(0.2, 1.0)];
        assert!((most_turn_sin(p, sheared) - 0.099_503_7).abs() < 1e-6);
    }

    /// A 2 × 2 grid of squares, counter-clockwise.
    fn grid() -> (Vec<DVec2>, Vec<[u32; 3]>) {
        let mut pts = Vec::new();
        for j in 0..3 {
            for i in 0..3 {
                pts.push(DVec2::new(i as f64, j as f64));
            }
        }
        let mut tris = Vec::new();
        for j in 0..2u32 {
            for i in 0..2u32 {
                let a = j * 3 + i;
                tris.push([a, a + 1, a + 4]);
                tris.push([a, a + 4, a + 3]);
            }
        }
        (pts, tris)
    }

    #[test]
    fn a_grid_has_one_loop_four_sides_and_no_fault() {
        let (pts, tris) = grid();
        let loops = boundary_loops(&tris);
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 8);
        let outer: Vec<DVec2> = loops[0].iter().map(|&v| pts[v as usize]).collect();
        assert!((signed_area(&outer) - 4.0).abs() < 1e-12);
        let sides = Sides::by_bounds(&pts, &loops[0]);
        assert_eq!(sides.bottom, vec![0, 1, 2]);
        assert_eq!(sides.right, vec![2, 5, 8]);
        assert_eq!(sides.top, vec![8, 7, 6]);
        assert_eq!(sides.left, vec![6, 3, 0]);
        // The loop's own direction does not matter: the frame orders the sides.
        let mut reversed = loops[0].clone();
        reversed.reverse();
        assert_eq!(Sides::by_bounds(&pts, &reversed), sides);
        let flat: Vec<DVec3> = pts.iter().map(|p| p.extend(0.0)).collect();
        assert_eq!(inverted(&flat, &pts, &tris, |_| DVec3::Z, 0.0), (0, 0));
        assert_eq!(boundary_crossings(&pts, &loops, 0.0), 0);
        let d = distortion(&flat, &pts, &tris, 0.0);
        assert!(d.max_linear < 1e-12 && (d.area_ratio - 1.0).abs() < 1e-12);
        assert!(d.max_angle_deg < 1e-9 && d.edges == 16);
    }

    /// A square of `n` × `n` cells of `cell` metres, counter-clockwise: corners and triangles.
    fn fine_grid(n: u32, cell: f64) -> (Vec<DVec2>, Vec<[u32; 3]>) {
        let pts = (0..=n)
            .flat_map(|j| (0..=n).map(move |i| DVec2::new(i as f64, j as f64) * cell))
            .collect();
        let id = |i: u32, j: u32| j * (n + 1) + i;
        let tris = (0..n)
            .flat_map(|j| {
                (0..n).flat_map(move |i| {
                    [
                        [id(i, j), id(i + 1, j), id(i + 1, j + 1)],
                        [id(i, j), id(i + 1, j + 1), id(i, j + 1)],
                    ]
                })
            })
            .collect();
        (pts, tris)
    }

    #[test]
    fn distortion_reads_what_a_print_shows_not_the_noise_nor_a_crease() {
        // A metre of wall at 1 cm with 2 mm of scan noise across it, projected flat: edge by
        // edge it reads the noise; at 10 cm nearly nothing.
        let (flat, tris) = fine_grid(100, 0.01);
        let mut rng = crate::generate::Rng::new(7);
        let noisy: Vec<DVec3> = flat
            .iter()
            .map(|p| p.extend(0.002 * rng.gaussian()))
            .collect();
        let raw = distortion(&noisy, &flat, &tris, 0.0);
        let seen = distortion(&noisy, &flat, &tris, 0.1);
        assert!(raw.max_linear > 0.2, "{raw:?}");
        assert!(seen.max_linear < 0.01, "{seen:?}");
        // A shear of a fifth in the plane is a stretch of a tenth along its diagonal: read.
        let sheared: Vec<DVec2> = flat
            .iter()
            .map(|p| DVec2::new(p.x + 0.2 * p.y, p.y))
            .collect();
        let on_wall: Vec<DVec3> = flat.iter().map(|p| p.extend(0.0)).collect();
        let shear = distortion(&on_wall, &sheared, &tris, 0.1);
        assert!(
            shear.max_linear > 0.09 && shear.max_linear < 0.11,
            "{shear:?}"
        );
        // Folded by 30° along its middle (a pointed vault's apex) and unrolled exactly: the
        // straight chords across the fold read short, the development keeps every length.
        let fold = 15f64.to_radians();
        let folded: Vec<DVec3> = flat
            .iter()
            .map(|p| {
                let d = p.x - 0.5;
                DVec3::new(0.5 + d * fold.cos(), p.y, -d.abs() * fold.sin())
            })
            .collect();
        let crease = distortion(&folded, &flat, &tris, 0.1);
        assert!(crease.max_linear < 1e-9, "{crease:?}");
    }

    #[test]
    fn the_corners_are_where_the_meridian_sides_meet_the_sections_on_any_outline() {
        // The grid sheared to the right as it rises (a fuse of an oval dome, whose meridian
        // sides lean): the bounds' corners would put the bottom right corner on the right
        // side's middle vertex. The zones beside it put it where it is.
        let (pts, tris) = grid();
        let sheared: Vec<DVec2> = pts
            .iter()
            .map(|p| DVec2::new(p.x + 1.5 * p.y, p.y))
            .collect();
        let loops = boundary_loops(&tris);
        let column = |v: u32| v % 3;
        let across = |a: u32, b: u32| {
            if column(a) == column(b) && column(a) != 1 {
                Across::SameTier
            } else {
                Across::Section
            }
        };
        assert_ne!(Sides::by_bounds(&sheared, &loops[0]).right, vec![2, 5, 8]);
        let mut reversed = loops[0].clone();
        reversed.reverse();
        for outer in [&loops[0], &reversed] {
            let sides = Sides::of_zone(&sheared, outer, across);
            assert_eq!(sides.bottom, vec![0, 1, 2]);
            assert_eq!(sides.right, vec![2, 5, 8]);
            assert_eq!(sides.top, vec![8, 7, 6]);
            assert_eq!(sides.left, vec![6, 3, 0]);
        }
        // With no zone beside it, the bounds decide.
        let alone = Sides::of_zone(&pts, &loops[0], |_, _| Across::Section);
        assert_eq!(alone, Sides::by_bounds(&pts, &loops[0]));
    }

    #[test]
    fn a_fold_and_a_crossing_are_found() {
        let (mut pts, tris) = grid();
        let flat: Vec<DVec3> = pts.iter().map(|p| p.extend(0.0)).collect();
        // Pull the middle vertex beyond the right edge: triangles turn over.
        pts[4] = DVec2::new(2.5, 1.0);
        let (on_dome, by_development) = inverted(&flat, &pts, &tris, |_| DVec3::Z, 0.0);
        assert!(on_dome == 0 && by_development > 0);
        // A fold of the model is the model's, not the development's.
        let (on_dome, by_development) = inverted(&flat, &pts, &tris, |_| DVec3::NEG_Z, 0.0);
        assert!(on_dome == tris.len() && by_development == 0);
        // Push a boundary vertex across the opposite side.
        let (mut pts, _) = grid();
        pts[3] = DVec2::new(2.5, 1.0);
        assert!(boundary_crossings(&pts, &boundary_loops(&tris), 0.0) > 0);
    }
}
