//! Which way a drawing looks: a plan cut at a height, a section along a line, an elevation
//! from a side, or a cut through three points — and the frame that takes a point of the
//! scene to the drawing's coordinates.
//!
//! A drawing's coordinates are true metres a CAD program can take as they are: a plan's are
//! the CRS's easting and northing; a section's are the chainage from its first point and the
//! CRS height; an elevation's the distance from the model's left end, seen from its side,
//! and the height. The frame works in the local frame's offsets from the CRS origin, turned
//! to (east, north, up), in `f64`, and adds the origin only in the drawing's coordinates.

use crate::georef::{Enh, Georef};
use glam::{DVec2, DVec3, Vec3};
use serde::{Deserialize, Serialize};

/// What a drawing shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum View {
    /// Looking down on what lies below a level cut at CRS height `height`.
    Plan { height: f64 },
    /// Cut by the plumb plane through `from` and `to` (CRS easting, northing), looking to
    /// the left of the way from `from` to `to`, so the chainage runs left to right; only
    /// what lies between the two ends is drawn.
    Section { from: DVec2, to: DVec2 },
    /// The model from the side its `azimuth_deg` faces (clockwise from north: 90 is the
    /// east elevation, seen from the east), nothing cut; its distances run from the left
    /// end of what faces the viewer.
    Elevation { azimuth_deg: f64 },
    /// Cut by the plane through three CRS points, looking down on it when it lies within
    /// 45° of level, else along it with its up side up; the first two points give its x.
    Plane { points: [Enh; 3] },
}

impl View {
    /// A title for the drawing, in the user's words.
    pub fn title(&self) -> String {
        match self {
            View::Plan { height } => format!("Plan cut at H {height:.3} m"),
            View::Section { from, to } => format!(
                "Section from E {:.3} N {:.3} to E {:.3} N {:.3}, looking {}",
                from.x,
                from.y,
                to.x,
                to.y,
                compass(heading(left_of(*to - *from)))
            ),
            View::Elevation { azimuth_deg } => {
                format!("Elevation from {}", compass(*azimuth_deg))
            }
            View::Plane { .. } => "Section through three points".to_owned(),
        }
    }

    /// The drawing's axes, for grid labels: (x, y).
    pub fn axes(&self) -> (&'static str, &'static str) {
        match self {
            View::Plan { .. } => ("E", "N"),
            View::Section { .. } | View::Elevation { .. } => ("ch", "H"),
            View::Plane { .. } => ("x", "y"),
        }
    }
}

/// Heading clockwise from north of a plan direction, degrees in [0, 360).
pub fn heading(d: DVec2) -> f64 {
    // `+ 0.0` makes a negative zero positive, so due north reads 0°, not -0°.
    d.x.atan2(d.y).to_degrees().rem_euclid(360.0) + 0.0
}

fn left_of(d: DVec2) -> DVec2 {
    DVec2::new(-d.y, d.x)
}

/// A heading as a reader says it: `270° (W)`.
pub fn compass(deg: f64) -> String {
    const POINTS: [&str; 8] = ["N", "NE", "E", "SE", "S", "SW", "W", "NW"];
    let deg = deg.rem_euclid(360.0) + 0.0;
    let point = POINTS[((deg / 45.0).round() as usize) % 8];
    format!("{deg:.0}° ({point})")
}

/// How a point of the scene reaches the drawing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// On the cut plane, in (east, north, up) offsets from the CRS origin.
    pub origin: DVec3,
    pub right: DVec3,
    pub up: DVec3,
    /// The way the drawing looks, into the scene.
    pub toward: DVec3,
    /// Whether what lies in front of the plane through `origin` across `toward` is cut away.
    pub cut: bool,
    /// The drawing's coordinates of `origin`.
    pub offset: DVec2,
    /// The drawing's x range shown (a section's length), when the view limits it.
    pub x_range: Option<(f64, f64)>,
}

/// A local point as (east, north, up) offsets from the CRS origin.
pub fn enu(local: Vec3) -> DVec3 {
    let p = local.as_dvec3();
    DVec3::new(p.x, -p.z, p.y)
}

/// The local point of (east, north, up) offsets.
pub fn local(enu: DVec3) -> DVec3 {
    DVec3::new(enu.x, enu.z, -enu.y)
}

impl Frame {
    /// The frame of `view` in `georef`; `extent` is the scene's bounds in (east, north, up)
    /// offsets (an elevation starts at its left end). `None` when the view is degenerate:
    /// a section's two ends the same, three points in a line.
    pub fn new(view: &View, georef: &Georef, extent: (DVec3, DVec3)) -> Option<Frame> {
        let o = georef.origin;
        match view {
            View::Plan { height } => Some(Frame {
                origin: DVec3::new(0.0, 0.0, height - o.h),
                right: DVec3::X,
                up: DVec3::Y,
                toward: -DVec3::Z,
                cut: true,
                offset: DVec2::new(o.e, o.n),
                x_range: None,
            }),
            View::Section { from, to } => {
                let d = (*to - *from).try_normalize()?;
                let length = to.distance(*from);
                let right = DVec3::new(d.x, d.y, 0.0);
                let toward = DVec3::new(-d.y, d.x, 0.0);
                Some(Frame {
                    origin: DVec3::new(from.x - o.e, from.y - o.n, 0.0),
                    right,
                    up: DVec3::Z,
                    toward,
                    cut: true,
                    offset: DVec2::new(0.0, o.h),
                    x_range: Some((0.0, length)),
                })
            }
            View::Elevation { azimuth_deg } => {
                let a = azimuth_deg.to_radians();
                let toward = -DVec3::new(a.sin(), a.cos(), 0.0);
                let right = DVec3::new(-a.cos(), a.sin(), 0.0);
                let (lo, hi) = extent;
                let centre = 0.5 * (lo + hi);
                let reach = 0.5 * (hi - lo).length() + 1.0;
                let origin = DVec3::new(centre.x, centre.y, 0.0) - toward * reach;
                let corners = (0..8).map(|k| {
                    DVec3::new(
                        if k & 1 == 0 { lo.x } else { hi.x },
                        if k & 2 == 0 { lo.y } else { hi.y },
                        0.0,
                    )
                });
                let left = corners
                    .map(|c| (c - origin).dot(right))
                    .fold(f64::INFINITY, f64::min);
                Some(Frame {
                    origin,
                    right,
                    up: DVec3::Z,
                    toward,
                    cut: false,
                    offset: DVec2::new(-left, o.h),
                    x_range: None,
                })
            }
            View::Plane { points } => {
                let p = points.map(|q| q.to_dvec3() - o.to_dvec3());
                let n = (p[1] - p[0]).cross(p[2] - p[0]).try_normalize()?;
                let level = n.z.abs() > std::f64::consts::FRAC_1_SQRT_2;
                let (right, toward) = if level {
                    let toward = if n.z > 0.0 { -n } else { n };
                    let east = DVec3::X - toward * DVec3::X.dot(toward);
                    (east.try_normalize()?, toward)
                } else {
                    let along = p[1] - p[0];
                    let right = (along - n * along.dot(n)).try_normalize()?;
                    // Up the plane's own up side.
                    let toward = if (-n).cross(right).z >= 0.0 { n } else { -n };
                    (right, toward)
                };
                Some(Frame {
                    origin: p[0],
                    right,
                    up: (-toward).cross(right),
                    toward,
                    cut: true,
                    offset: DVec2::ZERO,
                    x_range: None,
                })
            }
        }
    }

    /// The drawing's coordinates of an (east, north, up) offset.
    pub fn to_drawing(&self, q: DVec3) -> DVec2 {
        let r = q - self.origin;
        self.offset + DVec2::new(r.dot(self.right), r.dot(self.up))
    }

    /// How far beyond the cut plane `q` lies (negative: in front, cut away).
    pub fn depth(&self, q: DVec3) -> f64 {
        (q - self.origin).dot(self.toward)
    }

    /// The (east, north, up) offset at drawing point `xy`, `depth` beyond the plane.
    pub fn from_drawing(&self, xy: DVec2, depth: f64) -> DVec3 {
        let d = xy - self.offset;
        self.origin + self.right * d.x + self.up * d.y + self.toward * depth
    }

    /// Whether drawing x lies in the range the view shows.
    pub fn shows_x(&self, x: f64) -> bool {
        self.x_range
            .is_none_or(|(lo, hi)| x >= lo + self.offset.x - 1e-9 && x <= hi + self.offset.x + 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn georef() -> Georef {
        Georef {
            crs: "test".into(),
            origin: Enh::new(500_000.0, 3_900_000.0, 10.0),
        }
    }

    #[test]
    fn a_plan_reads_easting_and_northing_and_looks_down() {
        let f = Frame::new(
            &View::Plan { height: 11.5 },
            &georef(),
            (DVec3::ZERO, DVec3::ONE),
        )
        .unwrap();
        let q = enu(Vec3::new(3.0, 0.5, -4.0));
        assert_eq!(f.to_drawing(q), DVec2::new(500_003.0, 3_900_004.0));
        assert!(
            (f.depth(q) - 1.0).abs() < 1e-12,
            "0.5 m above 10 m is 1 m below 11.5"
        );
        assert_eq!(f.right.cross(f.up), -f.toward);
    }

    #[test]
    fn a_section_runs_left_to_right_and_reads_height() {
        let from = DVec2::new(500_000.0, 3_900_000.0);
        let to = DVec2::new(500_010.0, 3_900_000.0);
        let f = Frame::new(
            &View::Section { from, to },
            &georef(),
            (DVec3::ZERO, DVec3::ONE),
        )
        .unwrap();
        // East along the line, looking north.
        assert_eq!(f.toward, DVec3::Y);
        let q = DVec3::new(4.0, 2.0, 1.5);
        assert_eq!(f.to_drawing(q), DVec2::new(4.0, 11.5));
        assert_eq!(f.depth(q), 2.0);
        assert!(f.shows_x(10.0) && !f.shows_x(10.1));
        assert!(
            View::Section { from, to }
                .title()
                .ends_with("looking 0° (N)")
        );
    }

    #[test]
    fn an_east_elevation_looks_west_with_north_on_the_right() {
        let f = Frame::new(
            &View::Elevation { azimuth_deg: 90.0 },
            &georef(),
            (DVec3::new(-5.0, -20.0, 0.0), DVec3::new(5.0, 20.0, 12.0)),
        )
        .unwrap();
        assert!((f.toward - -DVec3::X).length() < 1e-12);
        assert!((f.right - DVec3::Y).length() < 1e-12);
        assert!(!f.cut);
        let south_end = f.to_drawing(DVec3::new(5.0, -20.0, 0.0));
        assert!(
            south_end.x.abs() < 1e-9,
            "the left end is chainage 0: {south_end}"
        );
        assert!((south_end.y - 10.0).abs() < 1e-12);
    }

    #[test]
    fn three_points_on_a_wall_look_at_it_up_side_up() {
        let o = georef().origin;
        let at = |e: f64, n: f64, h: f64| Enh::new(o.e + e, o.n + n, o.h + h);
        let f = Frame::new(
            &View::Plane {
                points: [at(0.0, 0.0, 0.0), at(4.0, 0.0, 0.0), at(0.0, 0.0, 3.0)],
            },
            &georef(),
            (DVec3::ZERO, DVec3::ONE),
        )
        .unwrap();
        assert!(f.up.z > 0.99 && (f.right - DVec3::X).length() < 1e-12);
        let degenerate = View::Plane {
            points: [at(0.0, 0.0, 0.0), at(1.0, 0.0, 0.0), at(2.0, 0.0, 0.0)],
        };
        assert!(Frame::new(&degenerate, &georef(), (DVec3::ZERO, DVec3::ONE)).is_none());
    }
}
