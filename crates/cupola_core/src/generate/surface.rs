//! Building blocks for procedural monuments: gridded surface patches with their texture
//! coordinates and lightmap charts.
//!
//! A [`Part`] is the mesh of one named glTF node. Its surfaces are added as structured grids;
//! each grid records a lightmap chart (a vertex range whose `uv1` holds chart-local metres
//! until [`layout_lightmaps`] packs every chart of a model into one atlas).

use crate::geometry::mesh::Mesh;
use crate::lighting::atlas;
use glam::{Vec2, Vec3};
use std::ops::Range;

/// Metres of wall per texture repeat.
pub const TEXTURE_TILE_M: f32 = 3.0;

/// The mesh of one named node while it is being built.
#[derive(Clone, Debug)]
pub struct Part {
    pub name: String,
    pub material: usize,
    pub mesh: Mesh,
    /// Vertex ranges of the lightmap charts.
    pub charts: Vec<Range<u32>>,
    /// Lightmap texels per metre relative to the walls (the ground and sea need fewer).
    pub lightmap_density: f32,
}

impl Part {
    pub fn new(name: &str, material: usize) -> Part {
        Part {
            name: name.to_owned(),
            material,
            mesh: Mesh::default(),
            charts: Vec::new(),
            lightmap_density: 1.0,
        }
    }

    /// Starts a new lightmap chart; vertices added until the next call belong to it.
    pub fn begin_chart(&mut self) {
        let n = self.mesh.positions.len() as u32;
        self.charts.push(n..n);
    }

    fn end_chart(&mut self) {
        let n = self.mesh.positions.len() as u32;
        if let Some(c) = self.charts.last_mut() {
            c.end = n;
        }
    }

    pub fn vertex(&mut self, p: Vec3, n: Vec3, uv0: Vec2, chart: Vec2) -> u32 {
        let i = self.mesh.positions.len() as u32;
        self.mesh.positions.push(p);
        self.mesh.normals.push(n);
        self.mesh.uv0.push(uv0);
        self.mesh.uv1.push(chart);
        self.end_chart();
        i
    }

    /// A triangle, wound counter-clockwise as seen from the side its vertex normals face.
    pub fn triangle(&mut self, a: u32, b: u32, c: u32) {
        let p = &self.mesh.positions;
        let face = (p[b as usize] - p[a as usize]).cross(p[c as usize] - p[a as usize]);
        let n = self.mesh.normals[a as usize]
            + self.mesh.normals[b as usize]
            + self.mesh.normals[c as usize];
        if face.length_squared() < 1e-14 {
            return;
        }
        if face.dot(n) >= 0.0 {
            self.mesh.indices.extend([a, b, c]);
        } else {
            self.mesh.indices.extend([a, c, b]);
        }
    }

    /// A grid of `cols × rows` vertices from `vertex(i, j)`, triangulated.
    pub fn grid(
        &mut self,
        cols: usize,
        rows: usize,
        mut vertex: impl FnMut(usize, usize) -> GridVertex,
    ) {
        let mut ids = Vec::with_capacity(cols * rows);
        for i in 0..cols {
            for j in 0..rows {
                let v = vertex(i, j);
                ids.push(self.vertex(v.position, v.normal, v.uv0, v.chart));
            }
        }
        for i in 0..cols.saturating_sub(1) {
            for j in 0..rows.saturating_sub(1) {
                let a = ids[i * rows + j];
                let b = ids[(i + 1) * rows + j];
                let c = ids[(i + 1) * rows + j + 1];
                let d = ids[i * rows + j + 1];
                self.triangle(a, b, c);
                self.triangle(a, c, d);
            }
        }
    }

    /// A flat quad `a b c d` (in order around it) facing `normal`, as one chart.
    pub fn quad(&mut self, corners: [Vec3; 4], normal: Vec3, cell: f32) {
        let [a, b, _, d] = corners;
        let (ux, vy) = (b - a, d - a);
        let (w, h) = (ux.length(), vy.length());
        let cols = (w / cell).ceil().max(1.0) as usize + 1;
        let rows = (h / cell).ceil().max(1.0) as usize + 1;
        self.begin_chart();
        self.grid(cols, rows, |i, j| {
            let (s, t) = (i as f32 / (cols - 1) as f32, j as f32 / (rows - 1) as f32);
            let local = Vec2::new(s * w, t * h);
            GridVertex {
                position: a + ux * s + vy * t,
                normal,
                uv0: Vec2::new(local.x, -local.y) / TEXTURE_TILE_M,
                chart: local,
            }
        });
    }
}

#[derive(Clone, Copy, Debug)]
pub struct GridVertex {
    pub position: Vec3,
    pub normal: Vec3,
    pub uv0: Vec2,
    /// Chart-local lightmap coordinates, metres.
    pub chart: Vec2,
}

/// The bottom or top edge of a wall panel as a function of the position `u` along the wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Curve {
    Flat(f32),
    /// A semicircle `v = spring + √(r² − (u − center)²)`, flat at `spring` outside it.
    Arch {
        center: f32,
        radius: f32,
        spring: f32,
    },
}

impl Curve {
    pub fn at(&self, u: f32) -> f32 {
        match *self {
            Curve::Flat(v) => v,
            Curve::Arch {
                center,
                radius,
                spring,
            } => {
                let d = (u - center).abs().min(radius);
                spring + (radius * radius - d * d).max(0.0).sqrt()
            }
        }
    }

    pub fn slope(&self, u: f32) -> f32 {
        match *self {
            Curve::Flat(_) => 0.0,
            Curve::Arch { center, radius, .. } => {
                let d = u - center;
                if d.abs() >= radius {
                    return 0.0;
                }
                -d / (radius * radius - d * d).max(1e-8).sqrt()
            }
        }
    }
}

/// Positions along `[a, b]` spaced so that neither curve moves more than about `cell` between
/// neighbours, which keeps steep arch flanks as finely sampled as flat stretches.
pub fn columns(a: f32, b: f32, curves: [Curve; 2], cell: f32) -> Vec<f32> {
    let step_at = |u: f32| {
        let s = curves
            .iter()
            .map(|c| c.slope(u).abs())
            .fold(0.0f32, f32::max)
            .min(1e4);
        (cell / (1.0 + s * s).sqrt()).max(cell * 0.02)
    };
    let mut us = vec![a];
    let mut u = a;
    loop {
        let first = step_at(u);
        let du = first.min(step_at((u + first).min(b)));
        if u + du >= b - 0.3 * du {
            us.push(b);
            return us;
        }
        u += du;
        us.push(u);
    }
}

/// A plane wall face: `origin + u·u_axis + v·Y`, facing `normal`.
#[derive(Clone, Copy, Debug)]
pub struct WallFrame {
    pub origin: Vec3,
    pub u_axis: Vec3,
    pub normal: Vec3,
}

impl WallFrame {
    pub fn at(&self, u: f32, v: f32) -> Vec3 {
        self.origin + self.u_axis * u + Vec3::Y * v
    }
}

/// An opening with a semicircular head of radius `half_width`, from `sill` (0 for a door)
/// to its springing line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opening {
    pub center: f32,
    pub half_width: f32,
    pub sill: f32,
    pub spring: f32,
}

impl Opening {
    pub fn head(&self) -> Curve {
        Curve::Arch {
            center: self.center,
            radius: self.half_width,
            spring: self.spring,
        }
    }

    pub fn top(&self) -> f32 {
        self.spring + self.half_width
    }

    /// Whether the point (u, v) of the wall lies inside the opening.
    pub fn contains(&self, u: f32, v: f32) -> bool {
        (u - self.center).abs() < self.half_width && v > self.sill && v < self.head().at(u)
    }
}

/// One face of a wall over `[u0, u1]`, from the ground to `top`, with the openings cut out.
/// The face is one lightmap chart in (u − u0, v).
pub fn wall_face(
    part: &mut Part,
    frame: &WallFrame,
    u0: f32,
    u1: f32,
    top: Curve,
    openings: &[Opening],
    cell: f32,
) {
    let mut cuts = vec![u0, u1];
    for o in openings {
        cuts.push((o.center - o.half_width).clamp(u0, u1));
        cuts.push((o.center + o.half_width).clamp(u0, u1));
    }
    cuts.sort_by(f32::total_cmp);
    cuts.dedup_by(|a, b| (*a - *b).abs() < 1e-5);
    part.begin_chart();
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let mid = 0.5 * (a + b);
        // Openings over this stretch, bottom to top (a door with an oculus above it, say):
        // the wall fills the gaps between them.
        let mut over: Vec<&Opening> = openings
            .iter()
            .filter(|o| (mid - o.center).abs() < o.half_width)
            .collect();
        over.sort_by(|x, y| x.sill.total_cmp(&y.sill));
        let mut bottom = Curve::Flat(0.0);
        for o in over {
            if o.sill > 0.0 {
                panel(part, frame, u0, a, b, bottom, Curve::Flat(o.sill), cell);
            }
            bottom = o.head();
        }
        panel(part, frame, u0, a, b, bottom, top, cell);
    }
}

/// A gridded strip of wall between two curves.
#[allow(clippy::too_many_arguments)]
pub fn panel(
    part: &mut Part,
    frame: &WallFrame,
    u0: f32,
    a: f32,
    b: f32,
    bottom: Curve,
    top: Curve,
    cell: f32,
) {
    let us = columns(a, b, [bottom, top], cell);
    let height = us
        .iter()
        .map(|&u| top.at(u) - bottom.at(u))
        .fold(0.0f32, f32::max);
    if height <= 1e-4 {
        return;
    }
    let rows = (height / cell).ceil().max(1.0) as usize + 1;
    part.grid(us.len(), rows, |i, j| {
        let u = us[i];
        let (lo, hi) = (bottom.at(u), top.at(u).max(bottom.at(u)));
        let v = lo + (hi - lo) * j as f32 / (rows - 1) as f32;
        GridVertex {
            position: frame.at(u, v),
            normal: frame.normal,
            uv0: Vec2::new(u, -v) / TEXTURE_TILE_M,
            chart: Vec2::new(u - u0, v),
        }
    });
}

/// The reveal of an opening through a wall of thickness `depth`: jambs, head and sill, with
/// normals facing into the opening; a door (sill 0) gets a threshold at floor level. One chart
/// laid out along the contour.
pub fn reveal(part: &mut Part, inner: &WallFrame, opening: &Opening, depth: f32, cell: f32) {
    let o = *opening;
    let through = -inner.normal;
    let u = inner.u_axis;
    // Contour pieces: points in (u, v) with their in-plane normals.
    let mut pieces: Vec<Vec<(Vec2, Vec2)>> = Vec::new();
    let jamb = |x: f32, n: f32| -> Vec<(Vec2, Vec2)> {
        let h = o.spring - o.sill;
        let k = (h / cell).ceil().max(1.0) as usize;
        (0..=k)
            .map(|i| {
                (
                    Vec2::new(x, o.sill + h * i as f32 / k as f32),
                    Vec2::new(n, 0.0),
                )
            })
            .collect()
    };
    pieces.push(jamb(o.center - o.half_width, 1.0));
    let k = ((std::f32::consts::PI * o.half_width / cell).ceil() as usize).max(8);
    pieces.push(
        (0..=k)
            .map(|i| {
                let phi = std::f32::consts::PI * (1.0 - i as f32 / k as f32);
                let dir = Vec2::new(phi.cos(), phi.sin());
                (Vec2::new(o.center, o.spring) + dir * o.half_width, -dir)
            })
            .collect(),
    );
    let mut right = jamb(o.center + o.half_width, -1.0);
    right.reverse();
    pieces.push(right);
    if o.sill > 0.0 {
        let w = 2.0 * o.half_width;
        let k = (w / cell).ceil().max(1.0) as usize;
        pieces.push(
            (0..=k)
                .map(|i| {
                    (
                        Vec2::new(o.center + o.half_width - w * i as f32 / k as f32, o.sill),
                        Vec2::Y,
                    )
                })
                .collect(),
        );
    }
    let rows = (depth / cell).ceil().max(1.0) as usize + 1;
    part.begin_chart();
    let mut along = 0.0f32;
    for piece in &pieces {
        let mut lengths = vec![along];
        for w in piece.windows(2) {
            along += (w[1].0 - w[0].0).length();
            lengths.push(along);
        }
        // Leave a gutter between pieces so their lightmap texels stay apart.
        along += 0.1;
        part.grid(piece.len(), rows, |i, j| {
            let (p, n) = piece[i];
            let d = depth * j as f32 / (rows - 1) as f32;
            GridVertex {
                position: inner.at(p.x, p.y) + through * d,
                normal: u * n.x + Vec3::Y * n.y,
                uv0: Vec2::new(lengths[i], d) / TEXTURE_TILE_M,
                chart: Vec2::new(lengths[i], d),
            }
        });
    }
    if o.sill <= 0.0 {
        let a = inner.at(o.center - o.half_width, 0.0);
        let b = inner.at(o.center + o.half_width, 0.0);
        part.quad(
            [a, b, b + through * depth, a + through * depth],
            Vec3::Y,
            cell,
        );
    }
}

/// A box with noise-displaced corners, each face a chart: rubble, door leaves.
pub fn cuboid(part: &mut Part, center: Vec3, half: Vec3, yaw: f32, jitter: impl Fn(Vec3) -> Vec3) {
    let rot = glam::Quat::from_rotation_y(yaw);
    let faces = [
        (Vec3::X, Vec3::Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::Z, Vec3::NEG_X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::X, Vec3::Y),
    ];
    for (n, a, b) in faces {
        let (ea, eb) = (a * half, b * half);
        let (wa, wb) = (2.0 * ea.length(), 2.0 * eb.length());
        part.begin_chart();
        part.grid(3, 3, |i, j| {
            let (s, t) = (i as f32 - 1.0, j as f32 - 1.0);
            let local = n * half + ea * s + eb * t;
            GridVertex {
                position: center + rot * (local + jitter(local)),
                normal: rot * n,
                uv0: Vec2::new((s + 1.0) * 0.5 * wa, (t + 1.0) * 0.5 * wb) / TEXTURE_TILE_M,
                chart: Vec2::new((s + 1.0) * 0.5 * wa, (t + 1.0) * 0.5 * wb),
            }
        });
    }
}

/// Packs every chart of `parts` into one lightmap atlas and rewrites their `uv1`.
pub fn layout_lightmaps(parts: &mut [Part]) {
    let mut charts: Vec<atlas::Charts<'_>> = parts
        .iter_mut()
        .map(|p| atlas::Charts {
            uv1: &mut p.mesh.uv1,
            ranges: &p.charts,
            density: p.lightmap_density,
        })
        .collect();
    atlas::layout(&mut charts);
}
