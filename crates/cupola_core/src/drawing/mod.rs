//! Orthographic drawings of a scene at true scale: a **plan** cut at a height, a **section**
//! along a line, an **elevation** from a side, or a cut through three points — what a
//! restoration file asks of a survey, without a CAD program.
//!
//! [`drawing`] makes a [`Drawing`] from the scene's surfaces: the outline the cut plane
//! traces ([`section`]), drawn heavy; the fabric beyond it as lighter lines — the creases,
//! edges and silhouettes a viewer sees, each sampled along its length and kept where a ray
//! from the cut plane reaches it unhidden — and, when asked, as a shaded raster (light
//! from over the viewer's left shoulder, fading with depth). The solid the plane cuts
//! through is filled grey: inside the outline's closed loops that go round material, less
//! the loops round air within them.
//! Its coordinates are true metres in the CRS ([`view`]). [`sheet`] lays it out on ISO paper
//! at 1:N with a CRS grid, a north arrow, a scale bar, dimension lines and a title block,
//! and writes it as PDF, SVG, PNG or DXF (the DXF in the drawing's metres, not the paper's);
//! the cut and the dimensions also go out as GeoJSON, in the CRS's E, N, H.
//!
//! Limits: the lines beyond are the mesh's own edges (a crease is a turn of more than
//! [`CREASE_DEG`] between two faces), so a smooth surface shows only its silhouette; only
//! closed surfaces give closed loops, so an open one (a single sheet) is cut as a line
//! without fill; the DXF leaves the fill to CAD's hatch; the shading is a drawing's, not
//! the baked light's.

pub(crate) mod section;
pub(crate) mod sheet;
pub(crate) mod view;

pub use section::{CutPlane, Outline, section_outline};
pub use sheet::{Format, Sheet, SheetOptions, drawing_geojson, sheet, write_drawing};
pub use view::{Frame, View, compass, enu, heading, local};

use crate::geometry::{Bvh, Mesh, Ray};
use crate::georef::Georef;
use crate::progress::Progress;
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::HashMap;

/// Two faces turned by more than this meet at a crease, drawn beyond the cut.
pub const CREASE_DEG: f64 = 30.0;
/// A face turned further from the viewer than this cosine is edge on: it does not widen an
/// uncut drawing.
const EDGE_ON: f64 = 0.05;
/// Rays of the shaded raster at most, whatever the scale and paper.
pub const SHADE_PIXELS: usize = 8_000_000;

/// A polyline of the drawing, in its coordinates (metres).
#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    pub points: Vec<DVec2>,
    pub closed: bool,
    /// A closed loop of the cut round material ([`Outline::encloses_solid`]).
    pub solid: bool,
}

impl Line {
    /// Its length, metres (a closed loop's closing side included).
    pub fn length(&self) -> f64 {
        let open: f64 = self.points.windows(2).map(|w| w[0].distance(w[1])).sum();
        match (self.closed, self.points.first(), self.points.last()) {
            (true, Some(a), Some(b)) => open + a.distance(*b),
            _ => open,
        }
    }
}

/// The fabric beyond the cut as a raster: sRGB grey, rows from the top, over `min`–`max`.
#[derive(Clone, Debug, PartialEq)]
pub struct Shade {
    pub width: u32,
    pub height: u32,
    pub grey: Vec<u8>,
    pub min: DVec2,
    pub max: DVec2,
}

/// What to draw and how finely.
#[derive(Clone, Debug, PartialEq)]
pub struct DrawingOptions {
    /// The drawing's scale, 1:`scale`.
    pub scale: f64,
    /// Shade the fabric beyond as a raster.
    pub shaded: bool,
    /// Draw the fabric beyond as lines.
    pub lines: bool,
    /// How far beyond the cut the drawing looks, metres (`None`: all the way).
    pub depth: Option<f64>,
    /// The raster's resolution on paper, dots per inch (fewer where [`SHADE_PIXELS`] needs).
    pub dpi: f64,
    /// The part of the drawing shown (its coordinates), instead of what the cut crosses.
    pub window: Option<(DVec2, DVec2)>,
    /// Dimension lines between drawing points.
    pub dimensions: Vec<(DVec2, DVec2)>,
}

impl Default for DrawingOptions {
    fn default() -> Self {
        DrawingOptions {
            scale: 50.0,
            shaded: true,
            lines: true,
            depth: None,
            dpi: 150.0,
            window: None,
            dimensions: Vec::new(),
        }
    }
}

/// An orthographic drawing, in true metres.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawing {
    pub view: View,
    pub frame: Frame,
    pub scale: f64,
    /// What the cut plane traces.
    pub cut: Vec<Line>,
    /// The fabric beyond, as lines.
    pub beyond: Vec<Line>,
    pub shade: Option<Shade>,
    /// The part of the drawing shown.
    pub extent: (DVec2, DVec2),
    pub dimensions: Vec<(DVec2, DVec2)>,
    /// The CRS's name, for the title block.
    pub crs: String,
    /// The CRS's coordinates of the scene's local origin, which the frame's offsets are from.
    pub origin: crate::georef::Enh,
}

/// Why a drawing cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DrawingError {
    #[error("the view is degenerate: {0}")]
    Degenerate(String),
    #[error("nothing of the scene lies in the drawing: {0}")]
    Empty(String),
    #[error("the scale must be a positive number, not {0}")]
    Scale(f64),
    #[error("cancelled")]
    Cancelled,
}

/// The drawing of `meshes` (in the scene's local frame) in `view`.
pub fn drawing(
    meshes: &[&Mesh],
    georef: &Georef,
    view: &View,
    options: &DrawingOptions,
    progress: &Progress,
) -> Result<Drawing, DrawingError> {
    if !(options.scale.is_finite() && options.scale > 0.0) {
        return Err(DrawingError::Scale(options.scale));
    }
    let bounds = meshes
        .iter()
        .map(|m| m.bounds())
        .fold(crate::geometry::Aabb::EMPTY, |a, b| a.union(b));
    if bounds.is_empty() {
        return Err(DrawingError::Empty("the scene has no surface".into()));
    }
    let extent3 = {
        let (a, b) = (enu(bounds.min), enu(bounds.max));
        (a.min(b), a.max(b))
    };
    let mut frame = Frame::new(view, georef, extent3).ok_or_else(|| {
        DrawingError::Degenerate(match view {
            View::Section { .. } => "the section's two ends are the same point".into(),
            View::Plane { .. } => "the three points lie in a line".into(),
            _ => "no frame".into(),
        })
    })?;
    let within = |frame: &Frame, q: DVec3| {
        let d = frame.depth(q);
        (!frame.cut || d >= -1e-6) && options.depth.is_none_or(|limit| d <= limit)
    };

    // The cut.
    let mut cut = Vec::new();
    if frame.cut {
        let plane = CutPlane {
            point: local(frame.origin),
            normal: local(frame.toward),
        };
        for o in section_outline(meshes, &plane, 1e-4) {
            let pts: Vec<DVec2> = o
                .points
                .iter()
                .map(|&p| frame.to_drawing(enu_f64(p)))
                .collect();
            cut.extend(clip_x(&frame, pts, o.closed, o.encloses_solid));
        }
    }
    progress.set(0.1);
    if progress.is_cancelled() {
        return Err(DrawingError::Cancelled);
    }

    // What faces the viewer, for an uncut view's size: a sea or a ground plane seen edge on
    // would stretch the drawing to its horizon.
    let facing_bounds = |frame: &Frame| {
        let mut lo = DVec2::splat(f64::INFINITY);
        let mut hi = DVec2::splat(f64::NEG_INFINITY);
        for m in meshes {
            for t in 0..m.triangle_count() {
                let c = m.triangle(t).map(enu);
                let n = (c[1] - c[0]).cross(c[2] - c[0]).normalize_or_zero();
                if n.dot(frame.toward).abs() < EDGE_ON {
                    continue;
                }
                for q in c {
                    let xy = frame.to_drawing(q);
                    if within(frame, q) && frame.shows_x(xy.x) {
                        lo = lo.min(xy);
                        hi = hi.max(xy);
                    }
                }
            }
        }
        (lo, hi)
    };
    // Uncut, the drawing is sized by what faces the viewer; read once.
    let mut facing = cut.is_empty().then(|| facing_bounds(&frame));
    if matches!(view, View::Elevation { .. })
        && let Some((lo, hi)) = facing.as_mut()
        && lo.x.is_finite()
    {
        // An elevation's distances start at the left end of what faces the viewer.
        let shift = lo.x;
        frame.offset.x -= shift;
        lo.x -= shift;
        hi.x -= shift;
    }

    // What is shown: the window asked for, or round the cut (a plan, a section), or the
    // whole of what lies beyond (an elevation).
    let extent = match options.window {
        Some((a, b)) => (a.min(b), a.max(b)),
        None => {
            let mut lo = DVec2::splat(f64::INFINITY);
            let mut hi = DVec2::splat(f64::NEG_INFINITY);
            if let Some(bounds) = facing {
                (lo, hi) = bounds;
            } else {
                for p in cut.iter().flat_map(|l| &l.points) {
                    lo = lo.min(*p);
                    hi = hi.max(*p);
                }
                if let Some((a, b)) = frame.x_range {
                    (lo.x, hi.x) = (a + frame.offset.x, b + frame.offset.x);
                }
                if matches!(view, View::Section { .. }) {
                    // A section shows the fabric above and below the cut to its full height.
                    for m in meshes {
                        for &p in &m.positions {
                            let q = enu(p);
                            let xy = frame.to_drawing(q);
                            if within(&frame, q) && frame.shows_x(xy.x) {
                                lo.y = lo.y.min(xy.y);
                                hi.y = hi.y.max(xy.y);
                            }
                        }
                    }
                }
            }
            if !(lo.x <= hi.x && lo.y <= hi.y) {
                return Err(DrawingError::Empty(format!(
                    "{} crosses no surface",
                    view.title()
                )));
            }
            let pad = 0.04 * (hi - lo).max_element() + 0.5;
            (lo - DVec2::splat(pad), hi + DVec2::splat(pad))
        }
    };

    let bvh = Bvh::build(meshes);
    // Where rays start: on the cut plane, or in front of everything.
    let start = if frame.cut {
        0.0
    } else {
        meshes
            .iter()
            .flat_map(|m| &m.positions)
            .map(|&p| frame.depth(enu(p)))
            .fold(f64::INFINITY, f64::min)
            - 1.0
    };
    let beyond = if options.lines {
        beyond_lines(
            meshes,
            &bvh,
            &frame,
            extent,
            start,
            options,
            &progress.child(0.1, 0.4),
        )?
    } else {
        Vec::new()
    };
    let shade = if options.shaded {
        Some(shade(
            &bvh,
            &frame,
            extent,
            start,
            options,
            &progress.child(0.5, 0.5),
        )?)
    } else {
        None
    };
    progress.set(1.0);
    Ok(Drawing {
        view: view.clone(),
        frame,
        scale: options.scale,
        cut,
        beyond,
        shade,
        extent,
        dimensions: options.dimensions.clone(),
        crs: georef.crs.clone(),
        origin: georef.origin,
    })
}

fn enu_f64(local: DVec3) -> DVec3 {
    DVec3::new(local.x, -local.z, local.y)
}

/// `points` cut to the x range the frame shows, in pieces.
fn clip_x(frame: &Frame, points: Vec<DVec2>, closed: bool, solid: bool) -> Vec<Line> {
    let Some((a, b)) = frame.x_range else {
        return vec![Line {
            points,
            closed,
            solid,
        }];
    };
    let lo = DVec2::new(a + frame.offset.x, -f64::MAX);
    let hi = DVec2::new(b + frame.offset.x, f64::MAX);
    if points.iter().all(|p| p.x >= lo.x && p.x <= hi.x) {
        return vec![Line {
            points,
            closed,
            solid,
        }];
    }
    sheet::clip(&points, closed, lo, hi)
        .into_iter()
        .map(|points| Line {
            points,
            closed: false,
            solid: false,
        })
        .collect()
}

/// The meshes' creases, edges and silhouettes beyond the cut, where they can be seen.
fn beyond_lines(
    meshes: &[&Mesh],
    bvh: &Bvh,
    frame: &Frame,
    extent: (DVec2, DVec2),
    start: f64,
    options: &DrawingOptions,
    progress: &Progress,
) -> Result<Vec<Line>, DrawingError> {
    let crease = CREASE_DEG.to_radians().cos();
    let toward = frame.toward;
    // Every feature edge: its ends and the normal to nudge its samples off the surface by.
    let mut edges: Vec<(DVec3, DVec3, DVec3)> = Vec::new();
    for mesh in meshes {
        let (welded, _) = mesh.welded(1e-4);
        let normals: Vec<DVec3> = (0..welded.triangle_count())
            .map(|t| {
                let [a, b, c] = welded.triangle(t).map(enu);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let mut at: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
        for (t, n) in normals.iter().enumerate() {
            if *n == DVec3::ZERO {
                continue;
            }
            let i = &welded.indices[3 * t..3 * t + 3];
            for k in 0..3 {
                let (a, b) = (i[k], i[(k + 1) % 3]);
                at.entry((a.min(b), a.max(b))).or_default().push(t as u32);
            }
        }
        let mut keys: Vec<_> = at.into_iter().collect();
        keys.sort_unstable_by_key(|(k, _)| *k);
        for ((a, b), ts) in keys {
            let feature = match ts[..] {
                [s, t] => {
                    let (n1, n2) = (normals[s as usize], normals[t as usize]);
                    n1.dot(n2) < crease || n1.dot(toward).signum() != n2.dot(toward).signum()
                }
                _ => true,
            };
            if !feature {
                continue;
            }
            // Samples move off the surface along the faces that can be seen: a face turned
            // away is seen only as a sheet's edge (a single face, either side).
            let facing = |t: u32| {
                let n = normals[t as usize];
                if ts.len() == 1 && n.dot(toward) > 0.0 {
                    -n
                } else {
                    n
                }
            };
            let nudge: DVec3 = ts
                .iter()
                .map(|&t| facing(t))
                .filter(|n| n.dot(toward) <= 1e-9)
                .sum();
            if nudge == DVec3::ZERO {
                // Between faces turned away: the far side of a closed surface.
                continue;
            }
            let pa = enu(welded.positions[a as usize]);
            let pb = enu(welded.positions[b as usize]);
            edges.push((pa, pb, nudge.normalize_or(-toward)));
        }
    }
    progress.set(0.2);
    // Samples every 0.4 mm of paper.
    let step = 0.4e-3 * options.scale;
    let nudge = (0.25 * step).max(0.002);
    let (lo, hi) = extent;
    let lines: Vec<Vec<Line>> = edges
        .par_iter()
        .map(|&(a, b, n)| {
            if progress.is_cancelled() {
                return Vec::new();
            }
            let (da, db) = (frame.to_drawing(a), frame.to_drawing(b));
            if da.max(db).cmplt(lo).any() || da.min(db).cmpgt(hi).any() {
                return Vec::new();
            }
            let count = ((da.distance(db) / step).ceil() as usize).clamp(1, 4000);
            let seen = |q: DVec3| {
                let d = frame.depth(q);
                let xy = frame.to_drawing(q);
                if (frame.cut && d < -1e-6)
                    || options.depth.is_some_and(|limit| d > limit)
                    || !frame.shows_x(xy.x)
                {
                    return false;
                }
                let q = q + n * nudge;
                let reach = frame.depth(q) - start;
                if reach <= 0.0 {
                    return true;
                }
                let from = q - toward * reach;
                let ray = Ray::new(local(from).as_vec3(), local(toward).as_vec3());
                !bvh.occluded(&ray, 0.0, (reach - 0.5 * nudge) as f32)
            };
            let mut out = Vec::new();
            let mut run: Option<(DVec2, DVec2)> = None;
            for k in 0..=count {
                let t = k as f64 / count as f64;
                let q = a + (b - a) * t;
                if seen(q) {
                    let xy = frame.to_drawing(q);
                    run = Some(run.map_or((xy, xy), |(s, _)| (s, xy)));
                } else if let Some((s, e)) = run.take()
                    && s != e
                {
                    out.push(Line {
                        points: vec![s, e],
                        closed: false,
                        solid: false,
                    });
                }
            }
            if let Some((s, e)) = run
                && s != e
            {
                out.push(Line {
                    points: vec![s, e],
                    closed: false,
                    solid: false,
                });
            }
            out
        })
        .collect();
    if progress.is_cancelled() {
        return Err(DrawingError::Cancelled);
    }
    progress.set(1.0);
    Ok(lines.into_iter().flatten().collect())
}

/// The fabric beyond as a grey raster over `extent`.
fn shade(
    bvh: &Bvh,
    frame: &Frame,
    extent: (DVec2, DVec2),
    start: f64,
    options: &DrawingOptions,
    progress: &Progress,
) -> Result<Shade, DrawingError> {
    let (lo, hi) = extent;
    let size = hi - lo;
    let at_dpi = options.dpi / 25.4 * 1000.0 / options.scale;
    let ppm = at_dpi
        .min((SHADE_PIXELS as f64 / (size.x * size.y).max(1e-9)).sqrt())
        .max(1e-6);
    let width = ((size.x * ppm).ceil() as u32).max(1);
    let height = ((size.y * ppm).ceil() as u32).max(1);
    let toward = frame.toward;
    let light = (-toward + frame.up * 0.6 - frame.right * 0.4).normalize();
    // How deep the fabric goes, for the fade.
    let depth_range = options.depth.unwrap_or_else(|| {
        let b = bvh.bounds();
        (enu(b.max) - enu(b.min)).abs().dot(toward.abs()).max(1.0)
    });
    let dir = local(toward).as_vec3();
    let rows_done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<Vec<u8>> = (0..height)
        .into_par_iter()
        .map(|row| {
            if progress.is_cancelled() {
                return Vec::new();
            }
            let y = hi.y - (row as f64 + 0.5) / ppm;
            let line = (0..width)
                .map(|col| {
                    let x = lo.x + (col as f64 + 0.5) / ppm;
                    let xy = DVec2::new(x, y);
                    if !frame.shows_x(x) {
                        return 255;
                    }
                    let from = frame.from_drawing(xy, start);
                    let ray = Ray::new(local(from).as_vec3(), dir);
                    let t_max = options.depth.map_or(f32::INFINITY, |d| (d - start) as f32);
                    let Some(hit) = bvh.cast(&ray, 0.0, t_max) else {
                        return 255;
                    };
                    let n = enu(hit.normal).normalize_or_zero();
                    let lit = 0.3 + 0.65 * n.dot(light).max(0.0);
                    let fade = (hit.t as f64 / depth_range).clamp(0.0, 1.0) * 0.55;
                    let g = lit + (1.0 - lit) * fade;
                    (g.clamp(0.0, 1.0) * 255.0).round() as u8
                })
                .collect();
            let done = rows_done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if done.is_multiple_of(64) {
                progress.set(done as f32 / height as f32);
            }
            line
        })
        .collect();
    if progress.is_cancelled() {
        return Err(DrawingError::Cancelled);
    }
    Ok(Shade {
        width,
        height,
        grey: rows.concat(),
        min: DVec2::new(lo.x, hi.y - height as f64 / ppm),
        max: DVec2::new(lo.x + width as f64 / ppm, hi.y),
    })
}
