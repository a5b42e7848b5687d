//! What `cupola segment` writes: the zone file (RON), the zone table (CSV) and the
//! false-colour images (Gaussian and mean curvature, zones; top view and unrolled).
//!
//! The zone file is the whole [`Segmentation`] but the per-vertex fields: options, sectors,
//! sign-change heights, tiers, every zone with its boundary loops, and the zone of every
//! triangle of the input mesh, so AMOP (or another program) can take the zones without
//! segmenting again. Every file is written atomically.

use crate::dome::zones::{ArcParam, Segmentation, longest_closed, plan_angle};
use crate::geometry::mesh::Mesh;
use crate::io::atomic::write_atomic;
use crate::raster::canvas::{Canvas, LABEL_SIZE};
use crate::raster::colour::{ColourScale, zone_colour};
use glam::{DVec2, DVec3};
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};

/// One row of the zone table (`zones.csv`), as written: lengths in metres, angles in
/// degrees, errors in millimetres.
#[derive(serde::Serialize)]
struct ZoneRow<'a> {
    zone: &'a str,
    /// Counted from 1, as the zone names count.
    sector: usize,
    sector_kind: String,
    tier: usize,
    faces: usize,
    area_m2: String,
    /// `inf` where the zone is flat.
    radius_m: String,
    alpha_max_deg: String,
    delta_max_mm: String,
    tolerance_mm: String,
}

/// The zone table: one row per zone ([`crate::io::table`]).
pub fn zone_table_csv(seg: &Segmentation) -> String {
    let rows = seg.zones.iter().map(|z| ZoneRow {
        zone: &z.name,
        sector: z.sector + 1,
        sector_kind: seg
            .sectors
            .get(z.sector)
            .map_or("?".to_string(), |s| format!("{:?}", s.kind)),
        tier: z.tier + 1,
        faces: z.faces,
        area_m2: format!("{:.3}", z.area_m2),
        radius_m: if z.radius_m.is_finite() {
            format!("{:.3}", z.radius_m)
        } else {
            "inf".into()
        },
        alpha_max_deg: format!("{:.3}", z.alpha_max_deg),
        delta_max_mm: format!("{:.3}", z.delta_max_mm),
        tolerance_mm: format!("{:.3}", seg.tolerance_mm),
    });
    crate::io::table::csv_text(
        rows,
        &[
            "zone",
            "sector",
            "sector_kind",
            "tier",
            "faces",
            "area_m2",
            "radius_m",
            "alpha_max_deg",
            "delta_max_mm",
            "tolerance_mm",
        ],
    )
}

/// The zone file's text.
pub fn zone_file_ron(seg: &Segmentation) -> Result<String, String> {
    // Lists on one line each: a boundary loop's points or the zone runs would otherwise
    // take a line per number.
    let config = ron::ser::PrettyConfig::default().compact_arrays(true);
    ron::ser::to_string_pretty(seg, config).map_err(|e| format!("cannot write the zone file: {e}"))
}

/// Which picture an image shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Picture {
    Gaussian,
    Mean,
    Zones,
}

/// Which way it is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// Plan seen from above, north up.
    Top,
    /// Arc length along the lowest contour across (from the east), and up the length along
    /// the meridian from the impost ([`MeridianLength`]): the surface unrolled as a map,
    /// tall where the dome leans over, not squashed as heights would draw it.
    Unrolled,
}

/// Azimuths the meridian lengths are read along.
const MERIDIANS: usize = 720;

/// Length along the meridian from the impost, as a function of plan angle and height, read
/// off the closed contours: at each contour's height the plan radius r along each of
/// [`MERIDIANS`] azimuths, and the chords √(Δr² + Δh²) between successive contours summed
/// upwards (below the first contour along its slope). A point between two contours adds the
/// chord from the one below to itself, at its own radius. A chord c across a meridian of
/// radius R falls short of its arc by about c²/(24·R²) of it: 0.2 % for 1 m chords at
/// R = 5 m.
pub struct MeridianLength {
    centre: DVec2,
    lo: f64,
    /// The contours' heights, rising.
    heights: Vec<f64>,
    /// Per azimuth: the plan radius and the length from the impost at each contour.
    meridians: Vec<(Vec<f64>, Vec<f64>)>,
}

impl MeridianLength {
    /// From closed contours `(height, points)` about `centre`, above the impost `lo`; `None`
    /// with fewer than two contours.
    pub fn new(contours: &[(f64, &[DVec3])], centre: DVec2, lo: f64) -> Option<Self> {
        let mut levels: Vec<(f64, Vec<f64>)> = contours
            .iter()
            .filter(|(h, points)| *h > lo && points.len() >= 3)
            .map(|(h, points)| (*h, radii(points, centre)))
            .collect();
        levels.sort_by(|a, b| a.0.total_cmp(&b.0));
        levels.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-9);
        if levels.len() < 2 {
            return None;
        }
        let heights: Vec<f64> = levels.iter().map(|l| l.0).collect();
        let meridians = (0..MERIDIANS)
            .map(|b| {
                let radius: Vec<f64> = levels.iter().map(|l| l.1[b]).collect();
                let slope = (radius[1] - radius[0]) / (heights[1] - heights[0]);
                let mut length = vec![(heights[0] - lo) * slope.hypot(1.0)];
                for i in 1..heights.len() {
                    let chord = (heights[i] - heights[i - 1]).hypot(radius[i] - radius[i - 1]);
                    length.push(length[i - 1] + chord);
                }
                (radius, length)
            })
            .collect();
        Some(MeridianLength {
            centre,
            lo,
            heights,
            meridians,
        })
    }

    /// Length along the meridian from the impost up to `p`, at its azimuth.
    pub fn at(&self, p: DVec3) -> f64 {
        let r = (crate::dome::contour::plan(p) - self.centre).length();
        let step = TAU / MERIDIANS as f64;
        let f = (plan_angle(p, self.centre) + PI) / step;
        let b0 = (f.floor() as usize) % MERIDIANS;
        let t = f - f.floor();
        let h = p.y.max(self.lo);
        // The last contour at or below the point (the first, for points below it).
        let j = self.heights.partition_point(|x| *x <= h).max(1) - 1;
        let along = |b: usize| {
            let (radius, length) = &self.meridians[b];
            let chord = (h - self.heights[j]).hypot(r - radius[j]);
            if h < self.heights[j] {
                (length[j] - chord).max(0.0)
            } else {
                length[j] + chord
            }
        };
        along(b0) + t * (along((b0 + 1) % MERIDIANS) - along(b0))
    }
}

/// Plan radius of a closed contour about `centre` along each meridian azimuth
/// (−π + k·2π/[`MERIDIANS`]), interpolated between the contour's points by angle.
fn radii(points: &[DVec3], centre: DVec2) -> Vec<f64> {
    // (angle, radius) for every point, sorted by angle, with the first repeated a turn on so
    // that every azimuth falls between two entries.
    let mut polar: Vec<(f64, f64)> = points
        .iter()
        .map(|p| {
            let r = (crate::dome::contour::plan(*p) - centre).length();
            (plan_angle(*p, centre), r)
        })
        .collect();
    polar.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (a0, r0) = polar[0];
    let (an, rn) = polar[polar.len() - 1];
    polar.insert(0, (an - TAU, rn));
    polar.push((a0 + TAU, r0));
    (0..MERIDIANS)
        .map(|k| {
            let a = -PI + k as f64 * TAU / MERIDIANS as f64;
            let i = polar
                .partition_point(|e| e.0 <= a)
                .clamp(1, polar.len() - 1);
            let ((a0, r0), (a1, r1)) = (polar[i - 1], polar[i]);
            if a1 > a0 {
                r0 + (r1 - r0) * (a - a0) / (a1 - a0)
            } else {
                r0
            }
        })
        .collect()
}

const MARGIN: f64 = 40.0;
const LEGEND: f64 = 110.0;

/// Draws one picture of `mesh` (the mesh that was segmented) and its segmentation.
pub fn draw(mesh: &Mesh, seg: &Segmentation, picture: Picture, view: View, width: u32) -> Canvas {
    let positions: Vec<DVec3> = mesh.positions.iter().map(|p| p.as_dvec3()).collect();
    let frame = Frame::new(seg, view, &positions, width);
    let mut canvas = Canvas::new(width, frame.height, [1.0, 1.0, 1.0]);
    let scale = |values: &[f64]| ColourScale::for_values(values, &seg.curvature.area);
    let (field, colour_scale): (Option<&[f64]>, Option<ColourScale>) = match picture {
        Picture::Gaussian => (
            Some(&seg.curvature.gaussian),
            Some(scale(&seg.curvature.gaussian)),
        ),
        Picture::Mean => (Some(&seg.curvature.mean), Some(scale(&seg.curvature.mean))),
        Picture::Zones => (None, None),
    };
    let colours = |t: usize, idx: [usize; 3]| match (field, colour_scale) {
        (Some(f), Some(s)) => idx.map(|v| s.colour(f[v])),
        _ => [zone_colour(seg.zone_of_face[t] as usize); 3],
    };
    fill_surface(&mut canvas, mesh, &positions, &frame, colours);
    draw_lines(&mut canvas, seg, &frame, picture);
    draw_legend(&mut canvas, seg, &frame, picture, colour_scale);
    canvas
}

/// Where a point of the dome lands in the picture: the plan (top view), or arc length along
/// the lowest contour across and length along the meridian up (unrolled view).
struct Frame {
    view: View,
    centre: DVec2,
    lo: f64,
    param: Option<ArcParam>,
    /// Arc length round the lowest contour, metres.
    perimeter: f64,
    /// Arc length of the east (the unrolled view's left edge).
    east: f64,
    meridian: Option<MeridianLength>,
    /// The unrolled view's height, metres.
    top: f64,
    /// Plan extent of the mesh (top view).
    min: DVec2,
    max: DVec2,
    /// Pixels per metre.
    scale: f64,
    width: u32,
    height: u32,
}

impl Frame {
    fn new(seg: &Segmentation, view: View, positions: &[DVec3], width: u32) -> Frame {
        let lo = seg.tiers[0];
        let param = seg
            .contours
            .iter()
            .find_map(longest_closed)
            .map(|l| ArcParam::new(&l.points, seg.centre));
        let perimeter = param.as_ref().map_or(1.0, |p| p.length);
        // From the east, anticlockwise.
        let east = param.as_ref().map_or(0.0, |a| a.at(0.0));
        let closed: Vec<(f64, &[DVec3])> = seg
            .contours
            .iter()
            .filter_map(|c| longest_closed(c).map(|l| (c.height, l.points.as_slice())))
            .collect();
        let meridian = MeridianLength::new(&closed, seg.centre, lo);
        let mut frame = Frame {
            view,
            centre: seg.centre,
            lo,
            param,
            perimeter,
            east,
            meridian,
            top: 0.0,
            min: DVec2::splat(f64::MAX),
            max: DVec2::splat(f64::MIN),
            scale: 1.0,
            width,
            height: 0,
        };
        if view == View::Unrolled {
            frame.top = positions.iter().map(|p| frame.up(*p)).fold(0.0, f64::max);
        }
        for p in positions {
            let q = crate::dome::contour::plan(*p);
            frame.min = frame.min.min(q);
            frame.max = frame.max.max(q);
        }
        let extent = match view {
            View::Top => (frame.max - frame.min).max(DVec2::splat(1e-6)),
            View::Unrolled => DVec2::new(perimeter, frame.top.max(1e-6)),
        };
        frame.scale = (width as f64 - 2.0 * MARGIN) / extent.x;
        frame.height = (extent.y * frame.scale + 2.0 * MARGIN + LEGEND).ceil() as u32;
        frame
    }

    /// Arc length across, from the east, anticlockwise.
    fn u(&self, p: DVec3) -> f64 {
        self.param.as_ref().map_or(0.0, |a| {
            (a.at(plan_angle(p, self.centre)) - self.east).rem_euclid(a.length)
        })
    }

    /// Up the unrolled view: length along the meridian (height where it cannot be read).
    fn up(&self, p: DVec3) -> f64 {
        self.meridian.as_ref().map_or(p.y - self.lo, |m| m.at(p))
    }

    /// A point in pixels, given its arc `u` across and (unrolled) its length `v` up.
    fn px(&self, p: DVec3, u: f64, v: f64) -> DVec2 {
        match self.view {
            View::Top => DVec2::new(
                MARGIN + (p.x - self.min.x) * self.scale,
                MARGIN + (self.max.y - -p.z) * self.scale,
            ),
            View::Unrolled => DVec2::new(
                MARGIN + u * self.scale,
                MARGIN + (self.top - v) * self.scale,
            ),
        }
    }

    /// A point in pixels, wherever it is on the dome.
    fn at(&self, p: DVec3) -> DVec2 {
        self.px(p, self.u(p), self.up(p))
    }
}

/// The surface, each triangle in `colours(triangle, corners)`: depth-tested from above in
/// the top view; in the unrolled view kept together across the seam and drawn on both sides
/// of it, the copies cut off at the frame.
fn fill_surface(
    canvas: &mut Canvas,
    mesh: &Mesh,
    positions: &[DVec3],
    frame: &Frame,
    colours: impl Fn(usize, [usize; 3]) -> [[f32; 3]; 3],
) {
    let (us, ups): (Vec<f64>, Vec<f64>) = match frame.view {
        View::Top => (Vec::new(), Vec::new()),
        View::Unrolled => positions
            .iter()
            .map(|p| (frame.u(*p), frame.up(*p)))
            .unzip(),
    };
    let perimeter = frame.perimeter;
    for t in 0..mesh.triangle_count() {
        let idx = [0, 1, 2].map(|k| mesh.indices[3 * t + k] as usize);
        let colours = colours(t, idx);
        match frame.view {
            View::Top => {
                let depth = idx.map(|v| positions[v].y as f32);
                canvas.triangle(
                    idx.map(|v| frame.px(positions[v], 0.0, 0.0)),
                    depth,
                    colours,
                );
            }
            View::Unrolled => {
                let u0 = us[idx[0]];
                let u = idx.map(|v| {
                    let d = us[v] - u0;
                    us[v] - perimeter * (d / perimeter).round()
                });
                for shift in [0.0, perimeter, -perimeter] {
                    let px =
                        [0, 1, 2].map(|k| frame.px(positions[idx[k]], u[k] + shift, ups[idx[k]]));
                    canvas.triangle(px, [0.0; 3], colours);
                }
            }
        }
    }
    if frame.view == View::Unrolled {
        let (width, height) = (frame.width as f64, frame.height as f64);
        let white = [1.0, 1.0, 1.0];
        canvas.rect(DVec2::ZERO, DVec2::new(MARGIN, height), white);
        canvas.rect(
            DVec2::new(width - MARGIN, 0.0),
            DVec2::new(width, height),
            white,
        );
    }
}

/// Contours (on the curvature maps), zone boundaries, the dashed sign-change contour, and
/// the zone names (on the zone map).
fn draw_lines(canvas: &mut Canvas, seg: &Segmentation, frame: &Frame, picture: Picture) {
    let black = [0.0, 0.0, 0.0];
    let path = |canvas: &mut Canvas, points: &[DVec3], closed: bool, thick: u32, dash: u32, c| {
        let n = points.len();
        let segments = if closed { n } else { n.saturating_sub(1) };
        for i in 0..segments {
            let (a, b) = (points[i], points[(i + 1) % n]);
            let (ua, ub) = (frame.u(a), frame.u(b));
            // A segment across the unrolled view's seam would cross the whole picture.
            if frame.view == View::Unrolled && (ua - ub).abs() > 0.5 * frame.perimeter {
                continue;
            }
            let (pa, pb) = (frame.px(a, ua, frame.up(a)), frame.px(b, ub, frame.up(b)));
            canvas.line(pa, pb, thick, dash, c);
        }
    };
    if picture != Picture::Zones {
        for c in &seg.contours {
            for l in &c.polylines {
                path(canvas, &l.points, l.closed, 1, 0, [0.25, 0.25, 0.25]);
            }
        }
    }
    let thick = if picture == Picture::Zones { 2 } else { 1 };
    for z in &seg.zones {
        for l in &z.boundary {
            path(canvas, l, true, thick, 0, black);
        }
    }
    for l in &seg.sign_change_lines {
        path(canvas, &l.points, l.closed, 3, 6, [1.0, 1.0, 1.0]);
    }
    if picture == Picture::Zones {
        for z in &seg.zones {
            let at = frame.at(z.label_at);
            canvas.text(at, &z.name, LABEL_SIZE, true, black, Some([1.0, 1.0, 1.0]));
        }
    }
}

/// The colour scale's legend under a curvature map, or the zone count and tolerance under
/// the zone map.
fn draw_legend(
    canvas: &mut Canvas,
    seg: &Segmentation,
    frame: &Frame,
    picture: Picture,
    colour_scale: Option<ColourScale>,
) {
    let (width, height) = (frame.width as f64, frame.height as f64);
    let origin = DVec2::new(MARGIN, height - LEGEND + 30.0);
    let size = DVec2::new(width - 2.0 * MARGIN, 18.0);
    match (picture, colour_scale) {
        (Picture::Gaussian, Some(s)) => canvas.legend(
            origin,
            size,
            &s,
            "Gaussian curvature K (m⁻²) · green: |K| near 0, developable · dashed: K changes sign",
        ),
        (Picture::Mean, Some(s)) => canvas.legend(
            origin,
            size,
            &s,
            "Mean curvature H (m⁻¹) · dashed: K changes sign",
        ),
        _ => canvas.text(
            DVec2::new(width / 2.0, origin.y + 20.0),
            &format!(
                "{} zones at 1:{} · every predicted error within {:.1} mm",
                seg.zones.len(),
                seg.options.scale,
                seg.tolerance_mm
            ),
            LABEL_SIZE,
            true,
            [0.0, 0.0, 0.0],
            None,
        ),
    }
}

/// Writes the zone file, the zone table and the six images into `dir`; returns the paths.
pub fn write_zone_report(
    mesh: &Mesh,
    seg: &Segmentation,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut written = Vec::new();
    let mut put = |name: &str, bytes: &[u8]| -> Result<(), String> {
        let path = dir.join(name);
        write_atomic(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(path);
        Ok(())
    };
    put("zones.ron", zone_file_ron(seg)?.as_bytes())?;
    put("zones.csv", zone_table_csv(seg).as_bytes())?;
    for (picture, name) in [
        (Picture::Gaussian, "gaussian"),
        (Picture::Mean, "mean"),
        (Picture::Zones, "zones"),
    ] {
        for (view, suffix, width) in [(View::Top, "top", 1600), (View::Unrolled, "unrolled", 2400)]
        {
            let canvas = draw(mesh, seg, picture, view, width);
            put(&format!("{name}_{suffix}.png"), &canvas.png())?;
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Circles of plan radius `r(h)` about the origin at heights 1, 2, … 9 m.
    fn rings(r: impl Fn(f64) -> f64) -> Vec<(f64, Vec<DVec3>)> {
        (1..10)
            .map(|i| {
                let h = i as f64;
                let points = (0..200)
                    .map(|k| {
                        let a = TAU * k as f64 / 200.0;
                        // Plan (x, −z): anticlockwise in plan.
                        DVec3::new(r(h) * a.cos(), h, -r(h) * a.sin())
                    })
                    .collect();
                (h, points)
            })
            .collect()
    }

    fn length_of(rings: &[(f64, Vec<DVec3>)]) -> MeridianLength {
        let closed: Vec<(f64, &[DVec3])> = rings.iter().map(|(h, p)| (*h, p.as_slice())).collect();
        MeridianLength::new(&closed, DVec2::ZERO, 0.0).unwrap()
    }

    #[test]
    fn meridian_length_is_the_arc_on_a_sphere_and_the_height_on_a_cylinder() {
        let r = 10.0;
        let sphere = length_of(&rings(|h| (r * r - h * h).sqrt()));
        for (h, azimuth) in [(3.0f64, 0.3f64), (5.0, 2.0), (8.5, -2.7)] {
            let at = DVec3::new(
                (r * r - h * h).sqrt() * azimuth.cos(),
                h,
                -(r * r - h * h).sqrt() * azimuth.sin(),
            );
            let want = r * (h / r).asin();
            let got = sphere.at(at);
            assert!((got - want).abs() < 0.005 * want, "h {h}: {got} vs {want}");
        }
        // Above the last contour, up to the point itself.
        let h = 9.4f64;
        let near_top = DVec3::new((r * r - h * h).sqrt(), h, 0.0);
        let want = r * (h / r).asin();
        assert!((sphere.at(near_top) - want).abs() < 0.005 * want);
        let cylinder = length_of(&rings(|_| 4.0));
        for h in [0.5, 4.2, 9.3] {
            let got = cylinder.at(DVec3::new(4.0, h, 0.0));
            assert!((got - h).abs() < 1e-9, "{got} vs {h}");
        }
        // Fewer than two contours: nothing to read.
        let one = rings(|_| 4.0);
        assert!(MeridianLength::new(&[(1.0, one[0].1.as_slice())], DVec2::ZERO, 0.0).is_none());
    }
}
