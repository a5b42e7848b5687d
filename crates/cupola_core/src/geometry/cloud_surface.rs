//! The surface of a dome or a vault from a point cloud of it: every point a vertex, the
//! triangles a Delaunay triangulation of the points' directions seen from the surface's
//! centre.
//!
//! The inside of a dome or a vault, seen from the middle of its springing, is star-shaped:
//! every ray from that centre leaves the surface once (spheres, ellipsoids, pointed and most
//! onion domes, barrel, cross and cloister vaults, whose intrados bound convex or star-shaped
//! rooms). So each point has one direction, and directions do not fold: [`cloud_surface`]
//! maps them onto a disc by the azimuthal equidistant projection about the zenith (radius
//! proportional to the angle from the zenith; no seam, and a closed summit is the disc's
//! centre, not a pole) and triangulates the disc (spade's Delaunay). Triangles the disc's
//! convex hull adds across gaps of the scan — an oculus, a missing patch, the outside of an
//! oval's plan — are taken out by their length on the surface: an edge longer than
//! [`GAP_FACTOR`] times the cloud's typical spacing is a hole, left open.
//!
//! Limits: a surface that is not star-shaped from its centre (a whole building, a dome with
//! its drum and the floor under it) folds; points are not smoothed, so a cloud's noise is the
//! mesh's; and a cloud denser in one place than another keeps holes where the spacing is more
//! than [`GAP_FACTOR`] times the typical.

use glam::{DVec2, DVec3};
use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

/// A point's place in the chart, and which point it is.
struct ChartPoint {
    at: Point2<f64>,
    point: u32,
}

impl HasPosition for ChartPoint {
    type Scalar = f64;

    fn position(&self) -> Point2<f64> {
        self.at
    }
}

/// An edge longer than this many typical spacings spans a gap of the scan.
pub const GAP_FACTOR: f64 = 4.0;

/// What [`cloud_surface`] made.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CloudSurface {
    /// Triangles over the cloud's points, wound to face the centre (the intrados seen from
    /// inside, as a dome's mesh is).
    pub triangles: Vec<[u32; 3]>,
    /// The typical spacing (the median edge of the triangulation), metres.
    pub spacing: f64,
    /// Triangles left out across gaps.
    pub gaps: usize,
    /// Points at the same place in the chart as another, not used.
    pub duplicates: usize,
}

/// Triangles over `points` (a dome's or a vault's cloud, z up, metres), as the module says.
/// Fails when fewer than three points or no triangle remain.
pub fn cloud_surface(points: &[DVec3]) -> Result<CloudSurface, String> {
    if points.len() < 3 {
        return Err(format!("{} points make no surface", points.len()));
    }
    if let Some(k) = points.iter().position(|p| !p.is_finite()) {
        return Err(format!("point {k} is not a number ({})", points[k]));
    }
    // The centre: the middle of the plan's box at the springing (the lowest point).
    let (lo, hi) = points.iter().fold((points[0], points[0]), |(lo, hi), &p| {
        (lo.min(p), hi.max(p))
    });
    let centre = DVec3::new((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0, lo.z);
    let chart: Vec<DVec2> = points
        .iter()
        .map(|&p| {
            let d = p - centre;
            let from_zenith = d.truncate().length().atan2(d.z);
            let plan = d.truncate();
            if plan.length_squared() == 0.0 {
                DVec2::ZERO
            } else {
                plan.normalize() * from_zenith
            }
        })
        .collect();
    // Bulk loading sorts the points first: inserting a scan's million points one by one,
    // each walking from the last, took minutes.
    let vertices: Vec<ChartPoint> = chart
        .iter()
        .enumerate()
        .map(|(i, c)| ChartPoint {
            at: Point2::new(c.x, c.y),
            point: i as u32,
        })
        .collect();
    let dt: DelaunayTriangulation<ChartPoint> = DelaunayTriangulation::bulk_load(vertices)
        .map_err(|e| format!("the points cannot be triangulated ({e:?})"))?;
    // Points at one place in the chart are one vertex: one of them kept.
    let duplicates = points.len() - dt.num_vertices();
    let faces: Vec<[u32; 3]> = dt
        .inner_faces()
        .map(|f| f.vertices().map(|v| v.data().point))
        .collect();
    let length = |a: u32, b: u32| points[a as usize].distance(points[b as usize]);
    let mut edges: Vec<f64> = faces
        .iter()
        .flat_map(|&[a, b, c]| [length(a, b), length(b, c), length(c, a)])
        .collect();
    if edges.is_empty() {
        return Err("the points lie on one line seen from their centre".into());
    }
    let mid = edges.len() / 2;
    let spacing = *edges.select_nth_unstable_by(mid, f64::total_cmp).1;
    let longest = GAP_FACTOR * spacing;
    let mut gaps = 0;
    let mut triangles = Vec::with_capacity(faces.len());
    for [a, b, c] in faces {
        if length(a, b) > longest || length(b, c) > longest || length(c, a) > longest {
            gaps += 1;
            continue;
        }
        let (pa, pb, pc) = (points[a as usize], points[b as usize], points[c as usize]);
        let normal = (pb - pa).cross(pc - pa);
        if normal.length_squared() == 0.0 {
            continue;
        }
        // Facing the centre: the normal points from the triangle towards it.
        let towards = centre - (pa + pb + pc) / 3.0;
        triangles.push(if normal.dot(towards) >= 0.0 {
            [a, b, c]
        } else {
            [a, c, b]
        });
    }
    if triangles.is_empty() {
        return Err("no triangle is left once the gaps are taken out".into());
    }
    Ok(CloudSurface {
        triangles,
        spacing,
        gaps,
        duplicates,
    })
}
