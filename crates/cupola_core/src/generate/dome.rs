//! The Pisa-like oval dome: a frescoed shell on a polycentric oval plan.
//!
//! Plan (after Sanpaolesi's reading of Pisa Cathedral): the impost oval is 17 m × 12.5 m
//! (axes along east and north), its major axis divided into five modules of 3.4 m. Arcs of a
//! small radius (one module) turn around the ends of the major axis, arcs of a large radius
//! (8 m) around the ends of the minor axis, and four straight joints join them with tangent
//! (G1) but not curvature (G2) continuity: eight sectors in all.
//!
//! Elevation: every horizontal section is the impost oval scaled by `s(z)` about the centre,
//! with `s''(z) = −k·(z_i − z)`: the meridians curve inwards up to `z_i` = 8.70 m above the
//! impost and outwards above it, into the lantern ring, so the Gaussian curvature changes sign
//! on that contour. The shell stands on a drum over a floor; its lantern eye is open.
//!
//! The fresco is a procedural painting overlaid with a metric grid every 10 cm (1 m lines
//! bolder), laid out in surface arc length: texture u is arc length along the section from
//! the east end of the major axis, v arc length along the meridian from the impost, so any
//! distortion of a development shows in the grid. Three variants of the shell: a structured
//! quad grid, irregular triangles, and the quad grid with 2 mm of scan noise. And the shell as
//! a total station surveys it ([`survey`]), for `cupola reconstruct` to rebuild.

use super::rng::Rng;
use crate::geometry::mesh::Mesh;
use glam::{DVec2, Vec2, Vec3};
use std::f64::consts::PI;

/// The dome's design, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct DomeSpec {
    /// Half axes of the impost oval (east, north).
    pub half_major: f64,
    pub half_minor: f64,
    /// Radius of the arcs at the ends of the major axis (one module) and of the minor axis.
    pub small_radius: f64,
    pub large_radius: f64,
    /// Height of the contour where the meridians inflect, above the impost.
    pub inflection: f64,
    /// Height of the lantern ring above the impost, and its scale relative to the impost.
    pub height: f64,
    pub top_scale: f64,
    /// Height of the impost above the floor (the drum).
    pub impost: f64,
}

impl Default for DomeSpec {
    fn default() -> Self {
        DomeSpec {
            half_major: 8.5,
            half_minor: 6.25,
            small_radius: 3.4,
            large_radius: 8.0,
            inflection: 8.70,
            height: 11.5,
            top_scale: 0.16,
            impost: 12.0,
        }
    }
}

/// One piece of the plan outline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Piece {
    Arc {
        center: DVec2,
        radius: f64,
        from: f64,
        to: f64,
    },
    Line {
        from: DVec2,
        to: DVec2,
    },
}

impl Piece {
    pub fn length(&self) -> f64 {
        match *self {
            Piece::Arc {
                radius, from, to, ..
            } => radius * (to - from),
            Piece::Line { from, to } => from.distance(to),
        }
    }

    /// Point, unit tangent and signed curvature at arc length `s` into the piece.
    fn at(&self, s: f64) -> (DVec2, DVec2, f64) {
        match *self {
            Piece::Arc {
                center,
                radius,
                from,
                ..
            } => {
                let a = from + s / radius;
                let dir = DVec2::new(a.cos(), a.sin());
                (center + dir * radius, dir.perp(), 1.0 / radius)
            }
            Piece::Line { from, to } => {
                let t = (to - from).normalize();
                (from + t * s, t, 0.0)
            }
        }
    }
}

/// The impost oval: eight pieces anticlockwise, starting at the south end of the east arc.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub pieces: Vec<Piece>,
}

impl Plan {
    pub fn new(spec: &DomeSpec) -> Plan {
        let (a, b, r1, r2) = (
            spec.half_major,
            spec.half_minor,
            spec.small_radius,
            spec.large_radius,
        );
        let c1 = DVec2::new(a - r1, 0.0);
        let c2 = DVec2::new(0.0, b - r2);
        // The joints' normal: tangent to both circles, (c1 − c2)·n = r2 − r1.
        let d = c1 - c2;
        let t = d.y.atan2(d.x) + ((r2 - r1) / d.length()).acos();
        let n = |ang: f64| DVec2::new(ang.cos(), ang.sin());
        let mx = |p: DVec2| DVec2::new(-p.x, p.y);
        let my = |p: DVec2| DVec2::new(p.x, -p.y);
        let (p1, p2) = (c1 + n(t) * r1, c2 + n(t) * r2);
        Plan {
            pieces: vec![
                Piece::Arc {
                    center: c1,
                    radius: r1,
                    from: -t,
                    to: t,
                },
                Piece::Line { from: p1, to: p2 },
                Piece::Arc {
                    center: c2,
                    radius: r2,
                    from: t,
                    to: PI - t,
                },
                Piece::Line {
                    from: mx(p2),
                    to: mx(p1),
                },
                Piece::Arc {
                    center: mx(c1),
                    radius: r1,
                    from: PI - t,
                    to: PI + t,
                },
                Piece::Line {
                    from: my(mx(p1)),
                    to: my(mx(p2)),
                },
                Piece::Arc {
                    center: my(c2),
                    radius: r2,
                    from: PI + t,
                    to: 2.0 * PI - t,
                },
                Piece::Line {
                    from: my(p2),
                    to: my(p1),
                },
            ],
        }
    }

    pub fn length(&self) -> f64 {
        self.pieces.iter().map(Piece::length).sum()
    }

    /// Arc-length positions where the pieces (the eight sectors) begin.
    pub fn sector_starts(&self) -> Vec<f64> {
        let mut s = 0.0;
        self.pieces
            .iter()
            .map(|p| {
                let start = s;
                s += p.length();
                start
            })
            .collect()
    }

    /// Point, tangent and curvature at arc length `s` (taken modulo the perimeter).
    pub fn at(&self, s: f64) -> (DVec2, DVec2, f64) {
        let mut s = s.rem_euclid(self.length());
        for p in &self.pieces {
            let l = p.length();
            if s <= l {
                return p.at(s);
            }
            s -= l;
        }
        let last = self.pieces[self.pieces.len() - 1];
        last.at(last.length())
    }
}

impl DomeSpec {
    fn k(&self) -> f64 {
        let (zi, h) = (self.inflection, self.height);
        (1.0 - self.top_scale) / (zi * h * h / 2.0 - h * h * h / 6.0)
    }

    /// Scale of the section at height `z` above the impost.
    pub fn scale(&self, z: f64) -> f64 {
        1.0 - self.k() * (self.inflection * z * z / 2.0 - z * z * z / 6.0)
    }

    pub fn scale_slope(&self, z: f64) -> f64 {
        -self.k() * (self.inflection * z - z * z / 2.0)
    }

    /// The point of the shell above plan position `s` at height `z` above the impost, in the
    /// local frame (x east, y up, z south).
    pub fn point(&self, plan: &Plan, s: f64, z: f64) -> Vec3 {
        let p = plan.at(s).0 * self.scale(z);
        Vec3::new(p.x as f32, (self.impost + z) as f32, -p.y as f32)
    }

    /// Length of the meridian above plan point `p` from the impost to height `z`.
    pub fn meridian_length(&self, rho: f64, z: f64) -> f64 {
        let steps = 200;
        let h = z / steps as f64;
        (0..steps)
            .map(|i| {
                let zm = (i as f64 + 0.5) * h;
                (1.0 + (rho * self.scale_slope(zm)).powi(2)).sqrt() * h
            })
            .sum()
    }
}

/// The shell's intrados as a total station shoots it: `around` points round each ring, at
/// equal steps of the oval's perimeter, `rings + 1` rings at equal heights from the impost to
/// the lantern ring, which is coded as the outline of the lantern's eye; the surface is
/// `DOME_INTRADOS_IN`, so its node is the demo scene's `dome_intrados`;
/// `noise_m` of normal noise on every coordinate; CRS coordinates through `georef`.
pub fn survey(
    spec: &DomeSpec,
    georef: &crate::georef::Georef,
    around: usize,
    rings: usize,
    noise_m: f64,
    seed: u64,
) -> Vec<crate::survey::SurveyPoint> {
    let plan = Plan::new(spec);
    let mut rng = Rng::new(seed);
    let mut points = Vec::with_capacity(around * (rings + 1));
    for j in 0..=rings {
        let z = spec.height * j as f64 / rings as f64;
        for i in 0..around {
            let s = plan.length() * i as f64 / around as f64;
            let noise = glam::DVec3::new(rng.gaussian(), rng.gaussian(), rng.gaussian());
            let p = spec.point(&plan, s, z).as_dvec3() + noise * noise_m;
            points.push(crate::survey::SurveyPoint {
                id: format!("D{j:02}-{i:02}"),
                position: georef.to_crs_f64(p),
                code: if j == rings {
                    "DOME_INTRADOS_IN/LANTERN".to_owned()
                } else {
                    "DOME_INTRADOS_IN".to_owned()
                },
            });
        }
    }
    points
}

/// Which shell to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    Quads,
    Irregular,
    Noisy,
}

/// Columns around and rows up the shell's grid.
pub const COLUMNS: usize = 360;
pub const ROWS: usize = 100;

/// Metres of texture: the plan perimeter across, the longest meridian up.
pub fn texture_extent(spec: &DomeSpec) -> (f64, f64) {
    (
        Plan::new(spec).length(),
        spec.meridian_length(spec.half_major, spec.height),
    )
}

/// The shell (intrados), UV0 in arc length, normals facing the centre (the fresco is seen
/// from inside).
pub fn shell(spec: &DomeSpec, variant: Variant) -> Mesh {
    shell_with(spec, variant, COLUMNS, ROWS)
}

/// The shell on a grid of `columns` × `rows` cells (benchmarks use finer grids).
pub fn shell_with(spec: &DomeSpec, variant: Variant, columns: usize, rows: usize) -> Mesh {
    let plan = Plan::new(spec);
    let (tex_w, tex_h) = texture_extent(spec);
    let perimeter = plan.length();
    let mut m = Mesh::default();
    // Per grid point, so that the seam column (which repeats column 0 for the texture) moves
    // exactly as column 0 does.
    let random = |i: usize, j: usize, salt: u64| {
        Rng::new(0xD0_4E ^ salt ^ ((i % columns) as u64) << 20 ^ j as u64)
    };
    for i in 0..=columns {
        for j in 0..=rows {
            // Irregular: interior vertices move within their cell (the rim rows stay exact).
            let (di, dj) = if variant == Variant::Irregular && j > 0 && j < rows {
                let mut r = random(i, j, 1);
                (0.7 * (r.unit() - 0.5), 0.7 * (r.unit() - 0.5))
            } else {
                (0.0, 0.0)
            };
            let s = perimeter * (i as f64 + di) / columns as f64;
            let z = spec.height * (j as f64 + dj) / rows as f64;
            let (q, _, _) = plan.at(s);
            let mut p = spec.point(&plan, s, z);
            if variant == Variant::Noisy {
                // 2 mm of scan noise, radial in plan.
                let dir = Vec3::new(q.x as f32, 0.0, -q.y as f32).normalize_or_zero();
                p += dir * (0.002 * random(i, j, 2).gaussian()) as f32;
            }
            let u = spec.scale(z) * s / tex_w;
            let v = spec.meridian_length(q.length(), z) / tex_h;
            m.positions.push(p);
            m.uv0.push(Vec2::new(u as f32, (1.0 - v) as f32));
        }
    }
    let mut rng = Rng::new(0xD0_4F);
    let id = |i: usize, j: usize| (i * (rows + 1) + j) as u32;
    for i in 0..columns {
        for j in 0..rows {
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            // Facing the centre: anticlockwise seen from inside.
            if variant == Variant::Irregular && rng.unit() < 0.5 {
                m.indices.extend([a, d, b, b, d, c]);
            } else {
                m.indices.extend([a, d, c, a, c, b]);
            }
        }
    }
    m.compute_normals();
    m.uv1 = lightmap_uv(&m);
    m
}

/// UV1 for the shell: its UV0 layout scaled into the unit square (one chart).
fn lightmap_uv(m: &Mesh) -> Vec<Vec2> {
    let max = m
        .uv0
        .iter()
        .fold(Vec2::ZERO, |a, b| a.max(*b))
        .max(Vec2::splat(1e-6));
    m.uv0
        .iter()
        .map(|uv| *uv / max * 0.998 + Vec2::splat(0.001))
        .collect()
}

/// The drum (the wall below the impost, following the oval) and the floor, as one mesh each.
pub fn drum_and_floor(spec: &DomeSpec) -> (Mesh, Mesh) {
    let plan = Plan::new(spec);
    let perimeter = plan.length();
    let mut drum = Mesh::default();
    let rows = 12;
    for i in 0..=COLUMNS / 4 {
        let s = perimeter * i as f64 / (COLUMNS / 4) as f64;
        let (p, _, _) = plan.at(s);
        for j in 0..=rows {
            let y = spec.impost * j as f64 / rows as f64;
            drum.positions
                .push(Vec3::new(p.x as f32, y as f32, -p.y as f32));
            drum.uv0.push(Vec2::new(s as f32, -y as f32) / 3.0);
        }
    }
    for i in 0..COLUMNS / 4 {
        for j in 0..rows as u32 {
            let a = (i * (rows + 1)) as u32 + j;
            let b = a + rows as u32 + 1;
            drum.indices.extend([a, a + 1, b + 1, a, b + 1, b]);
        }
    }
    drum.compute_normals();
    let mut floor = Mesh::default();
    let (a, b) = (spec.half_major as f32 + 0.5, spec.half_minor as f32 + 0.5);
    for (x, z) in [(-a, -b), (a, -b), (a, b), (-a, b)] {
        floor.positions.push(Vec3::new(x, 0.0, z));
        floor.normals.push(Vec3::Y);
        floor.uv0.push(Vec2::new(x, z) / 3.0);
    }
    floor.indices = vec![0, 2, 1, 0, 3, 2];
    (drum, floor)
}

/// The fresco: a painted sky of figures over an ornamental band, with the metric grid.
pub fn fresco(spec: &DomeSpec, width_px: u32) -> image::RgbImage {
    let (w_m, h_m) = texture_extent(spec);
    let px_m = w_m / width_px as f64;
    let height_px = (h_m / px_m).ceil() as u32;
    let mut data = vec![0u8; (width_px * height_px * 3) as usize];
    // A few dozen painted figures: soft discs of colour, placed deterministically.
    let mut rng = Rng::new(0xF2E5C0);
    let figures: Vec<(f64, f64, f64, [f64; 3])> = (0..60)
        .map(|_| {
            let palette = [
                [0.72, 0.30, 0.22],
                [0.25, 0.35, 0.62],
                [0.85, 0.70, 0.35],
                [0.35, 0.52, 0.38],
                [0.80, 0.62, 0.55],
            ];
            let c = palette[(rng.unit() * palette.len() as f64) as usize % palette.len()];
            (
                rng.unit() * w_m,
                (0.15 + 0.7 * rng.unit()) * h_m,
                0.4 + 1.2 * rng.unit(),
                c,
            )
        })
        .collect();
    for y in 0..height_px {
        let ym = (height_px - 1 - y) as f64 * px_m; // metres up the meridian from the impost
        for x in 0..width_px {
            let xm = x as f64 * px_m;
            // Sky: ochre at the impost fading to blue towards the lantern.
            let t = (ym / h_m).clamp(0.0, 1.0);
            let mut c = [0.86 - 0.45 * t, 0.74 - 0.25 * t, 0.52 + 0.25 * t];
            for f in &figures {
                let d = ((xm - f.0).powi(2) + (ym - f.1).powi(2)).sqrt() / f.2;
                if d < 1.0 {
                    let k = (1.0 - d * d).powi(2);
                    for (ch, fc) in c.iter_mut().zip(f.3) {
                        *ch = *ch * (1.0 - k) + fc * k;
                    }
                }
            }
            // An ornamental band just above the impost.
            if ym < 0.6 {
                let wave = ((xm * 2.0 * PI / 0.8).sin() * 0.15 + 0.3 - ym).abs() < 0.04;
                c = if wave {
                    [0.55, 0.12, 0.10]
                } else {
                    [0.78, 0.66, 0.42]
                };
            }
            // The metric grid: every 10 cm, bolder every metre.
            let on = |m: f64, step: f64, half_width: f64| {
                let r = m.rem_euclid(step);
                r < half_width || step - r < half_width
            };
            let bold = on(xm, 1.0, 1.2 * px_m) || on(ym, 1.0, 1.2 * px_m);
            let fine = on(xm, 0.1, 0.5 * px_m) || on(ym, 0.1, 0.5 * px_m);
            let shade = if bold {
                0.35
            } else if fine {
                0.7
            } else {
                1.0
            };
            let i = ((y * width_px + x) * 3) as usize;
            for k in 0..3 {
                data[i + k] = ((c[k] * shade).clamp(0.0, 1.0) * 255.0).round() as u8;
            }
        }
    }
    image::RgbImage::from_raw(width_px, height_px, data).expect("three bytes a pixel")
}
