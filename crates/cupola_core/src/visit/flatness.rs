//! Lean and flatness maps: the signed distance of a surface from its best-fit plane (a
//! wall, a floor) or level-or-not cylinder (a barrel vault), for a whole surface or for a
//! region picked on it — what a restorer reads a wall's out-of-plumb and bulges, or a
//! vault's sag, from.
//!
//! [`flatness`] fits the primitive by area-weighted least squares over the surface's
//! vertices (each weighted by a third of its triangles' areas, so a finely meshed patch does
//! not pull the fit), turns it to face the side the surface faces, and reads every vertex's
//! signed distance: positive proud of the primitive (towards the side the surface faces),
//! negative behind it. A region is a polygon of points on the surface: the triangles whose
//! centroid's projection on the polygon's plane falls inside it, within [`REGION_REACH_M`]
//! of that plane (so a wall's far face stays out). The map carries its fit (a plane's facing and
//! lean, in mm per m of height; a cylinder's axis and radius), its RMS and extremes, an
//! area-weighted histogram and the diverging colour scale of the study's maps.
//!
//! A cylinder is fitted ([`crate::survey`]'s fit, the points unweighted) three times: to the
//! faces asked for, again to those that run round its axis (not a shell's rims or a hole's
//! edges), and again without the points more than three RMS off it.
//!
//! Limits: a surface that folds back on itself round the primitive (a whole tower) is not
//! one wall; a region is read by whole triangles, so on a coarse mesh its area is the
//! triangles' whose centroids it holds.

use crate::geometry::Mesh;
use crate::geometry::boundary::encloses;
use crate::geometry::eigen::scatter;
use crate::georef::Georef;
use crate::raster::colour::{ColourScale, abs_percentile};
use crate::survey::reconstruct::fit::fit_cylinder;
use glam::{DVec2, DVec3};

use super::region::FittedPlane;

/// How far from a region's plane a vertex may lie and still belong to it, metres.
pub const REGION_REACH_M: f64 = 0.5;
/// A face turned further than this cosine from the direction to a cylinder's axis is not
/// part of its shell (a rim, a hole's edge).
const RADIAL_COS: f64 = 0.866;
/// Bins of the histogram.
pub const HISTOGRAM_BINS: usize = 24;

/// What the surface is read against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Primitive {
    Plane,
    Cylinder,
}

/// The cylinder fitted to a vault, in the local frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FittedCylinder {
    pub point: DVec3,
    /// Unit direction of the axis.
    pub axis: DVec3,
    pub radius_m: f64,
}

impl FittedCylinder {
    /// The axis's slope from level, degrees.
    pub fn slope_deg(&self) -> f64 {
        self.axis.y.abs().clamp(0.0, 1.0).asin().to_degrees()
    }

    /// The axis's bearing in plan, degrees clockwise from grid north (0–180).
    pub fn bearing_deg(&self) -> f64 {
        self.axis
            .x
            .atan2(-self.axis.z)
            .to_degrees()
            .rem_euclid(180.0)
    }
}

/// A surface's distances from its primitive.
#[derive(Clone, Debug, PartialEq)]
pub struct Flatness {
    pub primitive: Primitive,
    /// The plane (also for a cylinder: the plane of the surface's chord, for its facing).
    pub plane: FittedPlane,
    pub cylinder: Option<FittedCylinder>,
    /// The plane's centroid in the local frame.
    pub centre: DVec3,
    /// Every vertex's signed distance, metres, mesh by mesh; NaN outside the region.
    pub per_vertex: Vec<Vec<f32>>,
    /// Area-weighted RMS, and the extremes, of the distances, metres.
    pub rms_m: f64,
    pub min_m: f64,
    pub max_m: f64,
    /// The surface read, square metres.
    pub area_m2: f64,
    /// Bins from `-range` to `range` (metres; 99 % of the area, the rest in the end bins):
    /// each bin's low edge and the area in it.
    pub histogram: Vec<(f64, f64)>,
    pub range_m: f64,
    pub scale: ColourScale,
}

/// One bin of a [`Flatness`]'s histogram, as the displays draw it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    pub lo_m: f64,
    pub hi_m: f64,
    pub area_m2: f64,
    /// Its area over the largest bin's, for the bar's height.
    pub share: f64,
}

impl Bin {
    pub fn mid_m(&self) -> f64 {
        0.5 * (self.lo_m + self.hi_m)
    }
}

impl Flatness {
    /// The histogram's bins, lowest first.
    pub fn bins(&self) -> Vec<Bin> {
        let most = self
            .histogram
            .iter()
            .map(|b| b.1)
            .fold(0.0, f64::max)
            .max(1e-12);
        let width = 2.0 * self.range_m / self.histogram.len().max(1) as f64;
        self.histogram
            .iter()
            .map(|&(lo_m, area_m2)| Bin {
                lo_m,
                hi_m: lo_m + width,
                area_m2,
                share: area_m2 / most,
            })
            .collect()
    }

    /// The fit and the distances in words, in millimetres.
    pub fn describe(&self) -> String {
        let fit = match (&self.primitive, &self.cylinder) {
            (Primitive::Cylinder, Some(c)) => format!(
                "cylinder of radius {:.3} m, axis bearing {:.1}°, sloping {:.2}°",
                c.radius_m,
                c.bearing_deg(),
                c.slope_deg()
            ),
            _ => self
                .plane
                .describe()
                .split(", RMS")
                .next()
                .unwrap_or_default()
                .to_owned(),
        };
        format!(
            "{fit}; RMS {:.1} mm, from {:+.1} to {:+.1} mm over {:.2} m²",
            self.rms_m * 1000.0,
            self.min_m * 1000.0,
            self.max_m * 1000.0,
            self.area_m2
        )
    }
}

/// Whether a point (local frame) belongs to the polygon `region` (local points): its
/// projection on the polygon's plane inside it, within [`REGION_REACH_M`] of the plane.
/// `None` when the polygon spans no plane.
fn region_test(region: &[DVec3]) -> Option<impl Fn(DVec3) -> bool> {
    let weighed: Vec<(DVec3, f64)> = region.iter().map(|p| (*p, 1.0)).collect();
    let (c, values, axes) = scatter(&weighed)?;
    if region.len() < 3 || values[1] <= 1e-12 * values[2].max(1e-300) {
        return None;
    }
    let (n, e1) = (axes[0], axes[2]);
    let e2 = n.cross(e1);
    let flat = move |p: DVec3| DVec2::new((p - c).dot(e1), (p - c).dot(e2));
    let ring: Vec<DVec2> = region.iter().map(|&p| flat(p)).collect();
    Some(move |p: DVec3| (p - c).dot(n).abs() <= REGION_REACH_M && encloses(&ring, flat(p)))
}

/// The flatness of `meshes` (the scene's local frame), or of the region of them inside the
/// polygon `region` (CRS points on the surface), against `primitive`. `None` when there is
/// too little surface to fit (fewer than three vertices, or six for a cylinder, with area).
///
/// `looking` (a unit vector in the local frame) keeps only the faces that look its way — a
/// wall's outer face, not its inner one, of a node that holds both; a vault's intrados
/// (`-Y`) and not its extrados: within 60° of it against a plane, in its half of the
/// sphere against a cylinder.
pub fn flatness(
    meshes: &[&Mesh],
    georef: &Georef,
    primitive: Primitive,
    region: Option<&[crate::georef::Enh]>,
    looking: Option<DVec3>,
) -> Option<Flatness> {
    let least = match primitive {
        Primitive::Plane => 0.5,
        Primitive::Cylinder => 0.0,
    };
    let region_local: Option<Vec<DVec3>> =
        region.map(|r| r.iter().map(|&p| georef.to_local_f64(p)).collect());
    let in_region = match &region_local {
        Some(r) => Some(region_test(r)?),
        None => None,
    };
    // Vertex weights (a third of each triangle's area), the area-weighted facing and the
    // area, of the triangles `keep` takes (a triangle's centroid and unit normal).
    let gather = |keep: &dyn Fn(DVec3, DVec3) -> bool| {
        let mut weights: Vec<Vec<f64>> = meshes
            .iter()
            .map(|m| vec![0.0; m.positions.len()])
            .collect();
        let mut facing = DVec3::ZERO;
        let mut area = 0.0;
        for (k, m) in meshes.iter().enumerate() {
            for t in 0..m.triangle_count() {
                let i = &m.indices[3 * t..3 * t + 3];
                let [a, b, c] = m.triangle(t).map(|p| p.as_dvec3());
                // A triangle belongs to a region by its centroid.
                if in_region.as_ref().is_some_and(|r| !r((a + b + c) / 3.0)) {
                    continue;
                }
                let cross = (b - a).cross(c - a);
                let twice = cross.length();
                if !twice.is_finite() || twice == 0.0 {
                    continue;
                }
                let n = cross / twice;
                if looking.is_some_and(|f| n.dot(f) <= least) || !keep((a + b + c) / 3.0, n) {
                    continue;
                }
                for &v in i {
                    weights[k][v as usize] += twice / 6.0;
                }
                facing += cross * 0.5;
                area += 0.5 * twice;
            }
        }
        let points: Vec<(DVec3, f64)> = meshes
            .iter()
            .enumerate()
            .flat_map(|(k, m)| {
                let weights = &weights[k];
                m.positions
                    .iter()
                    .enumerate()
                    .filter(move |(v, _)| weights[*v] > 0.0)
                    .map(move |(v, p)| (p.as_dvec3(), weights[v]))
            })
            .collect::<Vec<_>>();
        (weights, facing, area, points)
    };
    let (mut weights, mut facing, mut area, mut points) = gather(&|_, _| true);
    let cylinder = match primitive {
        Primitive::Plane => None,
        Primitive::Cylinder => {
            let fit = |points: &[(DVec3, f64)]| {
                let raw: Vec<DVec3> = points.iter().map(|(p, _)| *p).collect();
                fit_cylinder(&raw).map(|c| FittedCylinder {
                    point: c.origin,
                    axis: c.axis.normalize(),
                    radius_m: c.radius,
                })
            };
            let first = fit(&points)?;
            // Again without the faces that do not run round the axis (a shell's rims, the
            // edges of a hole), which pulled the first fit.
            let radial = |p: DVec3| {
                let d = p - first.point;
                (d - first.axis * d.dot(first.axis)).normalize_or_zero()
            };
            (weights, facing, area, points) = gather(&|c, n| n.dot(radial(c)).abs() > RADIAL_COS);
            // And once more without the points far off it (a corner of the shell's end
            // caught in a face that runs round the axis): a least-squares fit follows them.
            let mut c = fit(&points)?;
            for _ in 0..2 {
                let off = |p: DVec3| {
                    let d = p - c.point;
                    ((d - c.axis * d.dot(c.axis)).length() - c.radius_m).abs()
                };
                let rms = (points.iter().map(|(p, _)| off(*p).powi(2)).sum::<f64>()
                    / points.len() as f64)
                    .sqrt();
                let near: Vec<(DVec3, f64)> = points
                    .iter()
                    .filter(|(p, _)| off(*p) <= (3.0 * rms).max(0.005))
                    .copied()
                    .collect();
                if near.len() == points.len() || near.len() < 6 {
                    break;
                }
                c = fit(&near)?;
            }
            Some(c)
        }
    };
    if points.len() < 3 {
        return None;
    }
    let (centroid, _, axes) = scatter(&points)?;
    let mut normal = axes[0].normalize();
    if normal.dot(facing) < 0.0 {
        normal = -normal;
    }
    // Positive where the surface stands proud towards the side it faces.
    let signed = |p: DVec3| -> f64 {
        match &cylinder {
            None => (p - centroid).dot(normal),
            Some(c) => {
                let d = p - c.point;
                let radial = d - c.axis * d.dot(c.axis);
                let out = radial.length() - c.radius_m;
                // A surface facing its axis (an intrados) is proud towards it.
                let faces_out = radial.dot(facing) >= 0.0;
                if faces_out { out } else { -out }
            }
        }
    };
    let per_vertex: Vec<Vec<f32>> = meshes
        .iter()
        .enumerate()
        .map(|(k, m)| {
            m.positions
                .iter()
                .enumerate()
                .map(|(v, p)| {
                    if weights[k][v] > 0.0 {
                        signed(p.as_dvec3()) as f32
                    } else {
                        f32::NAN
                    }
                })
                .collect()
        })
        .collect();
    let (mut sum2, mut total) = (0.0, 0.0);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut values = Vec::with_capacity(points.len());
    let mut value_weights = Vec::with_capacity(points.len());
    for (p, w) in &points {
        let d = signed(*p);
        sum2 += w * d * d;
        total += w;
        lo = lo.min(d);
        hi = hi.max(d);
        values.push(d);
        value_weights.push(*w);
    }
    let rms = (sum2 / total).sqrt();
    let scale = ColourScale::for_values(&values, &value_weights);
    // The histogram spans 99 % of the area; the rest falls in its end bins.
    let range = abs_percentile(&values, &value_weights, 0.99)
        .unwrap_or(0.0)
        .max(1e-6);
    let width = 2.0 * range / HISTOGRAM_BINS as f64;
    let mut histogram: Vec<(f64, f64)> = (0..HISTOGRAM_BINS)
        .map(|b| (-range + b as f64 * width, 0.0))
        .collect();
    for (d, w) in values.iter().zip(&value_weights) {
        let b = (((d + range) / width).max(0.0) as usize).min(HISTOGRAM_BINS - 1);
        histogram[b].1 += w;
    }
    let plane = FittedPlane {
        centroid: georef.to_crs_f64(centroid),
        normal: normal.to_array(),
        rms_m: match cylinder {
            None => rms,
            Some(_) => {
                let s: f64 = points
                    .iter()
                    .map(|(p, w)| w * (p - centroid).dot(normal).powi(2))
                    .sum();
                (s / total).sqrt()
            }
        },
        max_m: points
            .iter()
            .map(|(p, _)| (p - centroid).dot(normal).abs())
            .fold(0.0, f64::max),
        samples: points.len(),
    };
    Some(Flatness {
        primitive,
        plane,
        cylinder,
        centre: centroid,
        per_vertex,
        rms_m: rms,
        min_m: lo,
        max_m: hi,
        area_m2: area,
        histogram,
        range_m: range,
        scale,
    })
}

/// Where a point of the surface lies on the map, metres: on the plane, its horizontal and
/// its up (a floor: east and north); on a cylinder, unrolled — the arc from the crown on the
/// fitted radius, and the length along the axis.
fn map_coordinates(f: &Flatness) -> impl Fn(DVec3) -> DVec2 + '_ {
    let n = DVec3::from_array(f.plane.normal);
    let across = DVec3::Y.cross(n);
    // Seen from the side the surface faces, up the page.
    let u = if across.length() > 1e-6 {
        across.normalize()
    } else {
        DVec3::X
    };
    let v = n.cross(u);
    let centre = f.centre;
    move |p: DVec3| match &f.cylinder {
        Some(c) => {
            let up = (DVec3::Y - c.axis * DVec3::Y.dot(c.axis)).normalize_or(DVec3::X);
            let side = c.axis.cross(up);
            let d = p - c.point;
            let theta = d.dot(side).atan2(d.dot(up));
            DVec2::new(theta * c.radius_m, d.dot(c.axis))
        }
        None => {
            let d = p - centre;
            DVec2::new(d.dot(u), d.dot(v))
        }
    }
}

/// The map as a PNG `width` pixels wide: the surface read in false colour, seen square on
/// its plane from the side it faces or unrolled off its cylinder, its legend in millimetres,
/// its histogram, and the fit in words.
pub fn flatness_png(meshes: &[&Mesh], f: &Flatness, width: u32) -> Vec<u8> {
    use crate::raster::canvas::{Canvas, LABEL_SIZE};
    let at = map_coordinates(f);
    let mut lo = DVec2::splat(f64::INFINITY);
    let mut hi = DVec2::splat(f64::NEG_INFINITY);
    for (k, m) in meshes.iter().enumerate() {
        for (p, d) in m.positions.iter().zip(&f.per_vertex[k]) {
            if d.is_nan() {
                continue;
            }
            let q = at(p.as_dvec3());
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    let size = (hi - lo).max(DVec2::splat(1e-6));
    let margin = 40.0;
    let map_w = width as f64 - 2.0 * margin;
    let ppm = map_w / size.x;
    let map_h = (size.y * ppm).min(4.0 * map_w);
    let ppm = ppm.min(map_h / size.y);
    let footer = 250.0;
    let height = (map_h + 2.0 * margin + footer) as u32;
    let mut canvas = Canvas::new(width, height, [1.0; 3]);
    let px = |q: DVec2| DVec2::new(margin + (q.x - lo.x) * ppm, margin + (hi.y - q.y) * ppm);
    for (k, m) in meshes.iter().enumerate() {
        let d = &f.per_vertex[k];
        for t in 0..m.triangle_count() {
            let i = &m.indices[3 * t..3 * t + 3];
            let pts = [0, 1, 2].map(|j| px(at(m.positions[i[j] as usize].as_dvec3())));
            // Only what was read: the other faces of the node would hide it.
            if i.iter().any(|&v| d[v as usize].is_nan()) {
                continue;
            }
            let colours = [0, 1, 2].map(|j| f.scale.colour(d[i[j] as usize] as f64));
            canvas.triangle(pts, [0.0; 3], colours);
        }
    }
    let black = [0.0; 3];
    let top = margin + map_h + 30.0;
    let mm = ColourScale {
        max: f.scale.max * 1000.0,
        developable: f.scale.developable * 1000.0,
    };
    let legend_w = (width as f64 - 2.0 * margin).min(600.0);
    let title = match f.primitive {
        Primitive::Plane => "distance from the best-fit plane, mm (+ proud)",
        Primitive::Cylinder => "distance from the best-fit cylinder, mm (+ proud)",
    };
    canvas.legend(
        DVec2::new(margin, top + 16.0),
        DVec2::new(legend_w, 18.0),
        &mm,
        title,
    );
    // The histogram: the area in each bin, over the whole range.
    let hist_top = top + 110.0;
    let hist_h = 70.0;
    let bins = f.bins();
    let bin_w = legend_w / bins.len() as f64;
    for (k, b) in bins.iter().enumerate() {
        let h = b.share * hist_h;
        let x = margin + k as f64 * bin_w;
        canvas.rect(
            DVec2::new(x + 1.0, hist_top + hist_h - h),
            DVec2::new(x + bin_w - 1.0, hist_top + hist_h),
            f.scale.colour(b.mid_m()),
        );
    }
    canvas.line(
        DVec2::new(margin, hist_top + hist_h),
        DVec2::new(margin + legend_w, hist_top + hist_h),
        1,
        0,
        black,
    );
    for (v, f_x) in [(-f.range_m, 0.0), (0.0, 0.5), (f.range_m, 1.0)] {
        canvas.text(
            DVec2::new(margin + f_x * legend_w, hist_top + hist_h + 14.0),
            &format!("{:+.1}", v * 1000.0),
            LABEL_SIZE * 0.8,
            true,
            black,
            None,
        );
    }
    canvas.text(
        DVec2::new(margin, 8.0),
        &f.describe(),
        LABEL_SIZE,
        false,
        black,
        None,
    );
    canvas.png()
}
