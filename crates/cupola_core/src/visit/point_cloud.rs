//! A point cloud in the walkthrough: its points placed in the scene's local frame, indexed
//! for picks, and cut into pieces drawn with levels of detail.
//!
//! [`ScanPoints::prepare`] takes a [`Cloud`] as its file holds it (f64, the file's frame) and
//! keeps, in the order of its [`PointIndex`], each point's place in the local frame (`f32`,
//! taken off the origin in `f64`), its CRS coordinates (`f64`, as the file gives them for a
//! cloud in CRS coordinates: a pick reads back the file's numbers exactly), and its colour
//! (the scan's, else its intensity as grey, else a stone tone).
//!
//! The pieces ([`ScanPiece`]) are subtrees of at most [`PIECE_POINTS`] points: one mesh
//! each, culled by its box. Each has levels of detail: level `k` draws every `4^k`-th point
//! (an even sample, as a piece's points are in the tree's order), from the distance at which
//! the level's spacing — `2^k` times the piece's — spans one pixel of a 1080-line view at 45°
//! ([`PIXELS_PER_RADIAN`]): farther, a finer level would draw more points than pixels. What a
//! frame draws is thus bounded by what the screen shows, not by the cloud's size.
//!
//! Limits: points are drawn one pixel wide, unlit, and have no normal; a pick's normal faces
//! the camera.

use crate::geometry::Ray;
use crate::geometry::mesh::Aabb;
use crate::geometry::point_index::{Piece, PointHit, PointIndex};
use crate::georef::{Enh, Georef};
use crate::io::cloud::Cloud;
use crate::io::model::{Coordinates, to_local_f64};
use crate::visit::walk::CloudSolid;
use glam::{DMat4, Mat4, Vec3};
use rayon::prelude::*;
use std::path::PathBuf;

/// Points of a piece, at most.
pub const PIECE_POINTS: usize = 1 << 16;
/// Pixels a radian spans on the reference view: 1080 lines over a 45° field.
pub const PIXELS_PER_RADIAN: f32 = 1303.6;
/// The coarsest level keeps one point in `4^MAX_LEVEL`.
pub const MAX_LEVEL: u32 = 3;
/// A level is kept only while it draws at least this many of a piece's points.
const LEVEL_POINTS: usize = 64;
/// Points whose nearest neighbours give the cloud's spacing.
const SPACING_SAMPLE: usize = 4096;
/// The colour of points a scan gives no colour or intensity: a light stone.
pub const STONE: [u8; 3] = [196, 188, 172];

/// One level of detail of a piece: every `stride`-th point, seen from `near_m` to `far_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetailLevel {
    pub stride: usize,
    pub near_m: f32,
    pub far_m: f32,
}

/// A piece of a cloud, drawn as one mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanPiece {
    pub piece: Piece,
    /// The points' typical spacing, metres: the side of the square each covers on the piece's
    /// two longest sides.
    pub spacing_m: f32,
    /// Finest first; the last is seen to any distance.
    pub levels: Vec<DetailLevel>,
}

/// A cloud ready for the walkthrough.
#[derive(Clone, Debug)]
pub struct ScanPoints {
    /// The file, as the scene names it.
    pub file: PathBuf,
    /// The format, as `info` names it.
    pub format: String,
    pub coordinates: Coordinates,
    /// The points in the local frame, in the index's order.
    pub index: PointIndex,
    /// Each point's CRS coordinates, in the index's order.
    pub crs: Vec<Enh>,
    /// Each point's sRGB colour, in the index's order.
    pub colors: Vec<[u8; 3]>,
    pub pieces: Vec<ScanPiece>,
    /// The points' typical spacing, metres ([`PointIndex::spacing`]; 0 below two points).
    pub spacing_m: f32,
    pub warnings: Vec<String>,
}

/// A point of a cloud a ray designates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScanHit {
    pub hit: PointHit,
    /// The point in the local frame.
    pub local: Vec3,
    pub crs: Enh,
    /// Its index in the file.
    pub index: u32,
}

impl ScanPoints {
    /// `cloud` (read from `file`) in the frame of `georef`, laid out as `coordinates` says and
    /// placed by `placement` (the scene's, for a cloud in local coordinates; identity for one
    /// in a CRS's).
    pub fn prepare(
        cloud: Cloud,
        file: PathBuf,
        coordinates: Coordinates,
        georef: &Georef,
        placement: Mat4,
    ) -> ScanPoints {
        let origin = georef.origin;
        let placed = DMat4::from_cols_array(&placement.to_cols_array().map(f64::from));
        let local_f64 =
            |p: glam::DVec3| placed.transform_point3(to_local_f64(p, coordinates, origin));
        let local: Vec<Vec3> = cloud
            .points
            .par_iter()
            .map(|p| local_f64(*p).as_vec3())
            .collect();
        let index = PointIndex::build(&local);
        drop(local);
        let crs: Vec<Enh> = index
            .order
            .par_iter()
            .map(|&i| {
                let p = cloud.points[i as usize];
                match coordinates {
                    Coordinates::Crs if placement == Mat4::IDENTITY => Enh::new(p.x, p.y, p.z),
                    _ => georef.to_crs_f64(local_f64(p)),
                }
            })
            .collect();
        let colors = point_colours(&cloud, &index.order);
        let pieces = index.pieces(PIECE_POINTS).into_iter().map(detail).collect();
        let spacing_m = index.spacing(SPACING_SAMPLE).unwrap_or(0.0);
        ScanPoints {
            file,
            format: cloud.format,
            coordinates,
            index,
            crs,
            colors,
            pieces,
            spacing_m,
            warnings: cloud.warnings,
        }
    }

    pub fn len(&self) -> usize {
        self.index.len()
    }

    pub fn is_empty(&self) -> bool {
        self.index.is_empty()
    }

    pub fn bounds(&self) -> Aabb {
        self.index.bounds()
    }

    /// The point `ray` designates within `spread` of its axis, nearer than `t_max`
    /// ([`PointIndex::pick`]).
    pub fn pick(&self, ray: &Ray, spread: f32, t_max: f32) -> Option<ScanHit> {
        let hit = self.index.pick(ray, spread, t_max)?;
        Some(ScanHit {
            hit,
            local: self.index.points[hit.slot],
            crs: self.crs[hit.slot],
            index: self.index.order[hit.slot],
        })
    }

    /// The cloud as something to walk on and bump into.
    pub fn solid(&self) -> CloudSolid<'_> {
        CloudSolid::new(&self.index, self.spacing_m)
    }

    /// Bytes held in main memory.
    pub fn bytes(&self) -> usize {
        self.index.bytes() + self.crs.len() * size_of::<Enh>() + self.colors.len() * 3
    }
}

/// Each point's colour in `order`: the scan's, else its intensity as grey (stretched over
/// the cloud's own range, as a scanner's viewer shows it), else [`STONE`].
fn point_colours(cloud: &Cloud, order: &[u32]) -> Vec<[u8; 3]> {
    if cloud.colors.len() == cloud.points.len() {
        return order.iter().map(|&i| cloud.colors[i as usize]).collect();
    }
    if cloud.intensity.len() == cloud.points.len() {
        let (lo, hi) = cloud
            .intensity
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        let span = (hi - lo).max(1e-6);
        return order
            .iter()
            .map(|&i| {
                let g = (40.0 + 215.0 * (cloud.intensity[i as usize] - lo) / span) as u8;
                [g, g, g]
            })
            .collect();
    }
    vec![STONE; order.len()]
}

/// A piece's spacing and its levels of detail (module documentation).
fn detail(piece: Piece) -> ScanPiece {
    let n = piece.end - piece.start;
    let e = piece.bounds.max - piece.bounds.min;
    let mut sides = [e.x, e.y, e.z];
    sides.sort_by(|a, b| b.total_cmp(a));
    let spacing_m = (sides[0] * sides[1].max(sides[0] * 1e-3) / n.max(1) as f32).sqrt();
    let mut levels = vec![DetailLevel {
        stride: 1,
        near_m: 0.0,
        far_m: f32::MAX,
    }];
    for k in 1..=MAX_LEVEL {
        let stride = 4usize.pow(k);
        if n / stride < LEVEL_POINTS {
            break;
        }
        let from = (1u32 << k) as f32 * spacing_m * PIXELS_PER_RADIAN;
        if !from.is_finite() || from <= 0.0 {
            break;
        }
        levels.last_mut().expect("level 0").far_m = from;
        levels.push(DetailLevel {
            stride,
            near_m: from,
            far_m: f32::MAX,
        });
    }
    ScanPiece {
        piece,
        spacing_m,
        levels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A wall 20 m × 10 m in GGRS87 sampled every 2 cm, at a millimetre's step.
    fn wall() -> Cloud {
        let (e0, n0) = (502_341.0, 3_929_207.0);
        let mut points = Vec::new();
        for i in 0..1000 {
            for j in 0..500 {
                points.push(DVec3::new(
                    e0 + i as f64 * 0.02 + 0.001,
                    n0 + 0.007,
                    12.0 + j as f64 * 0.02,
                ));
            }
        }
        Cloud {
            format: "test".into(),
            intensity: (0..points.len()).map(|i| (i % 7) as f32 / 7.0).collect(),
            points,
            ..Default::default()
        }
    }

    /// [`wall`], its frame and its scan made ready.
    fn wall_scan() -> (Cloud, Georef, ScanPoints) {
        let cloud = wall();
        let georef = Georef {
            crs: "GGRS87".into(),
            origin: Enh::new(502_350.0, 3_929_200.0, 10.0),
        };
        let scan = ScanPoints::prepare(
            cloud.clone(),
            "wall.laz".into(),
            Coordinates::Crs,
            &georef,
            Mat4::IDENTITY,
        );
        (cloud, georef, scan)
    }

    #[test]
    fn points_keep_their_file_coordinates_and_levels_thin_them_with_distance() {
        let (cloud, georef, scan) = wall_scan();
        assert_eq!(scan.len(), cloud.points.len());
        for slot in (0..scan.len()).step_by(997) {
            let p = cloud.points[scan.index.order[slot] as usize];
            // Bit for bit, and the local point within a few micrometres of it.
            assert_eq!(scan.crs[slot], Enh::new(p.x, p.y, p.z));
            let back = georef.to_crs(scan.index.points[slot]);
            assert!((back.to_dvec3() - p).length() < 1e-5, "{back:?} {p}");
        }
        // Pieces tile the points; the spacing is the wall's 2 cm.
        let drawn: usize = scan
            .pieces
            .iter()
            .map(|p| p.piece.end - p.piece.start)
            .sum();
        assert_eq!(drawn, scan.len());
        for p in &scan.pieces {
            assert!((p.spacing_m - 0.02).abs() < 0.004, "{}", p.spacing_m);
            assert_eq!(p.levels.len(), MAX_LEVEL as usize + 1);
            for w in p.levels.windows(2) {
                assert_eq!(w[0].far_m, w[1].near_m);
                assert_eq!(w[1].stride, w[0].stride * 4);
            }
            // At 2 cm a point spans a pixel from 26 m: the first coarser level starts at 52 m.
            assert!((p.levels[1].near_m - 2.0 * p.spacing_m * PIXELS_PER_RADIAN).abs() < 1e-3);
        }
        // Intensities shown as greys over their range.
        let greys: std::collections::BTreeSet<u8> = scan.colors.iter().map(|c| c[0]).collect();
        assert_eq!(greys.len(), 7);
        assert_eq!(*greys.first().unwrap(), 40);
    }

    #[test]
    fn a_pick_names_the_point_of_the_file_and_its_exact_coordinates() {
        let (cloud, georef, scan) = wall_scan();
        // Looking north at the point 200 × 2 cm east and 100 × 2 cm up, from 10 m south.
        let k = 200 * 500 + 100;
        let target = georef.to_local(Enh::new(
            cloud.points[k].x,
            cloud.points[k].y,
            cloud.points[k].z,
        ));
        let eye = target + Vec3::new(0.0, 0.0, 10.0);
        let hit = scan
            .pick(&Ray::new(eye, target - eye), 0.0005, f32::INFINITY)
            .unwrap();
        assert_eq!(hit.index as usize, k);
        assert_eq!(
            hit.crs,
            Enh::new(cloud.points[k].x, cloud.points[k].y, cloud.points[k].z)
        );
        assert!((hit.hit.t - 1.0).abs() < 1e-4);
    }

    #[test]
    fn a_cloud_in_local_metres_is_placed_by_its_scene() {
        let cloud = Cloud {
            points: vec![DVec3::new(1.0, 2.0, 3.0), DVec3::new(0.0, 0.0, 0.0)],
            colors: vec![[255, 0, 0], [0, 255, 0]],
            ..Default::default()
        };
        let georef = Georef {
            crs: "GGRS87".into(),
            origin: Enh::new(500_000.0, 3_900_000.0, 0.0),
        };
        // Placed 10 m east of the origin.
        let placement = Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0));
        let scan = ScanPoints::prepare(cloud, "x.ply".into(), Coordinates::ZUp, &georef, placement);
        let slot = scan.index.order.iter().position(|&i| i == 0).unwrap();
        // z up in the file: x east, y north, z up.
        assert_eq!(scan.crs[slot], Enh::new(500_011.0, 3_900_002.0, 3.0));
        assert_eq!(scan.index.points[slot], Vec3::new(11.0, 3.0, -2.0));
        assert_eq!(scan.colors[slot], [255, 0, 0]);
    }
}
