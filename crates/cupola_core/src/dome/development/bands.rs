//! Bands: the horizontal strips of a zone that AMOP projects one by one (the study's
//! `select.loop`).
//!
//! The band boundaries are horizontal levels shared by the whole dome ([`band_levels`]). On a
//! mesh whose vertices lie in horizontal rows (a structured quad grid), each level is moved to
//! the nearest row, so bands are whole loops of faces and no face is cut. On any other mesh
//! the faces that straddle a level are split along it ([`slice`]): the triangle's part within
//! each band becomes triangles of that band, and the points where edges cross a level are
//! shared by both sides, so neighbouring bands meet on one common contour. The same cutting
//! takes a zone's part out between its meridians ([`Region`], [`super::regions`]): [`Cuts`]
//! holds both kinds, and a vertex near a cut moves onto it ([`Cuts::place`]).

use crate::dome::contour::plan;
use crate::dome::zones::{plan_angle, wrap};
use crate::geometry::mesh::Mesh;
use glam::{DVec2, DVec3, Vec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::hash::{BuildHasherDefault, Hasher};

/// A vertex of a band mesh: a vertex of the (welded) input, the point where the edge
/// between two input vertices crosses a cut, or the point inside an input triangle where two
/// cuts cross.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Key {
    Vertex(u32),
    /// Edge `(low id, high id)` crossing cut `cut` of the [`Cuts`].
    Cut(u32, u32, u32),
    /// Inside triangle `t`, where cuts `(p, q)`, `p < q`, cross.
    Inner(u32, u32, u32),
}

/// What a development cuts the mesh along: horizontal `levels` (cuts `0..levels.len()`,
/// increasing) and, after them, vertical half-planes through the plan centre `centre` at
/// plan angles `meridians` (radians from east, anticlockwise about Y; plan = (x, −z)).
///
/// A vertex near a cut is moved onto it ([`Cuts::place`]) rather than cut off by a sliver,
/// so every side a cut makes lies on it: a vertex within its reach — [`SNAP_M`], or a
/// quarter of the least height of its triangles where that is less, so that the move turns
/// none of them over — moves by at most that, which no print shows. A meridian given the
/// heights of the tiers it bounds ([`Cuts::with_spans`]) moves no vertex of another tier.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cuts {
    levels: Vec<f64>,
    centre: DVec2,
    /// The meridians by angle in (−π, π]: (angle, index).
    round: Vec<(f64, usize)>,
    /// Each meridian's direction in plan, (cos, sin) of its angle.
    directions: Vec<DVec2>,
    /// Each meridian's heights: the lowest and highest of the tiers it bounds a zone of, a
    /// vertex further than its reach above or below is neither moved onto it nor on it;
    /// everywhere where empty.
    spans: Vec<(f64, f64)>,
    /// Per vertex of the mesh, how far it may move onto a cut; [`SNAP_M`] where empty.
    reach: Vec<f32>,
    /// Per vertex of the mesh, where it is cut from ([`Cuts::place`]); computed on demand
    /// where empty.
    placed: Vec<DVec3>,
}

impl Cuts {
    pub fn new(levels: Vec<f64>, meridians: Vec<f64>, centre: DVec2) -> Cuts {
        let mut round: Vec<(f64, usize)> = meridians
            .iter()
            .enumerate()
            .map(|(i, a)| (wrap(*a), i))
            .collect();
        round.sort_by(|a, b| a.0.total_cmp(&b.0));
        Cuts {
            directions: meridians.iter().map(|a| DVec2::from_angle(*a)).collect(),
            levels,
            centre,
            round,
            spans: Vec::new(),
            reach: Vec::new(),
            placed: Vec::new(),
        }
    }

    /// The same cuts, each meridian `i` cutting only between the heights `spans[i]` (the
    /// tiers whose zones it bounds): a vertex of another tier near it stays where it is.
    pub fn with_spans(mut self, spans: Vec<(f64, f64)>) -> Cuts {
        self.spans = spans;
        self
    }

    /// Whether meridian `i` cuts at height `y`, for a vertex of reach `reach`.
    fn spans(&self, i: usize, y: f64, reach: f64) -> bool {
        self.spans
            .get(i)
            .is_none_or(|&(lo, hi)| y >= lo - reach && y <= hi + reach)
    }

    /// Levels only: bands, no meridian cut.
    pub fn levels(levels: Vec<f64>) -> Cuts {
        Cuts::new(levels, Vec::new(), DVec2::ZERO)
    }

    /// The same cuts made on `mesh`: each of its vertices moving onto them by at most its
    /// [`reach`], and where it is cut from found once.
    pub fn for_mesh(mut self, mesh: &Mesh) -> Cuts {
        self.reach = reach(mesh);
        self.placed = (0..mesh.positions.len() as u32)
            .into_par_iter()
            .map(|v| self.place(mesh, v))
            .collect();
        self
    }

    /// Where each vertex of the mesh is cut from, as [`Cuts::for_mesh`] placed them.
    pub(crate) fn into_placed(self) -> Vec<DVec3> {
        self.placed
    }

    pub fn level_heights(&self) -> &[f64] {
        &self.levels
    }

    /// The cut id of meridian `i`.
    pub fn meridian(&self, i: usize) -> u32 {
        (self.levels.len() + i) as u32
    }

    fn reach_of(&self, v: u32) -> f64 {
        self.reach.get(v as usize).map_or(SNAP_M, |r| *r as f64)
    }

    /// Signed distance of vertex `v` of `mesh`, where it is cut from ([`Cuts::place`]), from
    /// cut `cut`, metres: above a level, anticlockwise of a meridian (seen from above) is
    /// positive; within the vertex's reach of the cut it is 0.
    pub fn distance(&self, cut: u32, mesh: &Mesh, v: u32) -> f64 {
        self.distance_at(cut, self.place(mesh, v), self.reach_of(v))
    }

    fn distance_at(&self, cut: u32, p: DVec3, reach: f64) -> f64 {
        let cut = cut as usize;
        let (d, here) = match self.levels.get(cut) {
            Some(h) => (p.y - h, true),
            None => {
                let i = cut - self.levels.len();
                (self.meridian_distance(i, p), self.spans(i, p.y, reach))
            }
        };
        if here && d.abs() <= reach { 0.0 } else { d }
    }

    fn meridian_distance(&self, i: usize, p: DVec3) -> f64 {
        self.directions[i].perp_dot(plan(p) - self.centre)
    }

    /// Where vertex `v` of `mesh` is cut from: on the level and the meridian it is within
    /// its reach of, if any, else where it is.
    pub fn place(&self, mesh: &Mesh, v: u32) -> DVec3 {
        match self.placed.get(v as usize) {
            Some(p) => *p,
            None => self.place_at(mesh.positions[v as usize].as_dvec3(), self.reach_of(v)),
        }
    }

    fn place_at(&self, p: DVec3, reach: f64) -> DVec3 {
        let mut q = DVec3::new(p.x, sliced_y(p.y, &self.levels, reach), p.z);
        if self.round.is_empty() {
            return q;
        }
        let angle = plan_angle(p, self.centre);
        let i = self.round.partition_point(|m| m.0 < angle);
        let n = self.round.len();
        // The nearest meridian that cuts at this height, each way round: past those that
        // do not, as long as they are within reach (the next one cannot be nearer then).
        let rho = (plan(p) - self.centre).length();
        let nearest_way = |step: usize, first: usize| {
            for s in 0..n {
                let k = (first + s * step) % n;
                let (a, m) = self.round[k];
                if self.spans(m, q.y, reach) {
                    return Some((m, self.meridian_distance(m, p)));
                }
                if rho * wrap(a - angle).abs().min(PI / 2.0).sin() > reach {
                    return None;
                }
            }
            None
        };
        let nearest = [nearest_way(n - 1, (i + n - 1) % n), nearest_way(1, i % n)]
            .into_iter()
            .flatten()
            .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        if let Some((m, d)) = nearest
            && d.abs() <= reach
        {
            // Across the plane, horizontally: d's gradient is (−sin, 0, −cos) in x, y, z.
            let DVec2 { x: cos, y: sin } = self.directions[m];
            q += DVec3::new(sin, 0.0, cos) * d;
        }
        q
    }
}

/// How far each vertex of `mesh` may move onto a cut: [`SNAP_M`], or a quarter of the least
/// height of its triangles over their opposite sides where that is less.
pub fn reach(mesh: &Mesh) -> Vec<f32> {
    let mut reach = vec![SNAP_M as f32; mesh.positions.len()];
    for t in mesh.indices.chunks_exact(3) {
        let p = [0, 1, 2].map(|k| mesh.positions[t[k] as usize].as_dvec3());
        let twice_area = (p[1] - p[0]).cross(p[2] - p[0]).length();
        if twice_area <= 1e-12 {
            continue;
        }
        for k in 0..3 {
            let opposite = p[(k + 1) % 3].distance(p[(k + 2) % 3]).max(1e-300);
            let r = &mut reach[t[k] as usize];
            *r = r.min((0.25 * twice_area / opposite) as f32);
        }
    }
    reach
}

/// The part of a mesh one zone takes: its bands from level `lo` up to level `hi` (cut ids),
/// within the meridian `wedges` — each `[a, b]` a pair of meridian cut ids less than half a
/// turn apart anticlockwise from `a` to `b` — or all the way round where there is none.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    pub lo: u32,
    pub hi: u32,
    pub wedges: Vec<[u32; 2]>,
}

/// A triangle of a band mesh: its corners, its band, the input triangle it lies in and the
/// barycentric coordinates of its corners in that triangle (to carry the texture over).
#[derive(Clone, Debug, PartialEq)]
pub struct Piece {
    pub keys: [Key; 3],
    pub band: u32,
    pub parent: u32,
    pub bary: [Vec3; 3],
}

/// The levels that bound the bands of `mesh`: from its lowest to its highest y, about
/// `band_m` apart, plus `extra` levels (the summit cap's, the tiers'), snapped to rows where
/// the mesh has them. Increasing, at least two.
pub fn band_levels(mesh: &Mesh, band_m: f64, extra: &[f64]) -> Vec<f64> {
    let mut heights: Vec<f32> = mesh.positions.iter().map(|p| p.y).collect();
    heights.sort_unstable_by(f32::total_cmp);
    heights.dedup();
    let (lo, hi) = match (heights.first(), heights.last()) {
        (Some(&lo), Some(&hi)) if hi > lo => (lo as f64, hi as f64),
        _ => return vec![0.0, 1.0],
    };
    let count = ((hi - lo) / band_m - 1e-9).ceil().max(1.0) as usize;
    let mut levels: Vec<f64> = (0..=count)
        .map(|k| lo + (hi - lo) * k as f64 / count as f64)
        .chain(extra.iter().copied().filter(|h| *h > lo && *h < hi))
        .collect();
    // Rows: far fewer distinct heights than vertices.
    if heights.len() * 4 <= mesh.positions.len() {
        for level in &mut levels {
            let i = heights.partition_point(|h| (*h as f64) < *level);
            let below = heights[i.saturating_sub(1)] as f64;
            let above = heights[i.min(heights.len() - 1)] as f64;
            *level = if (*level - below).abs() <= (above - *level).abs() {
                below
            } else {
                above
            };
        }
    }
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    levels
}

/// A vertex this close to a cut counts as on it, metres: cutting an edge that near its end
/// would leave a sliver no development can keep the right way up.
pub const SNAP_M: f64 = 0.005;

/// The height a vertex at `y` is sliced at: the level it is within `reach` of, or `y`.
fn sliced_y(y: f64, levels: &[f64], reach: f64) -> f64 {
    let i = levels.partition_point(|l| *l < y);
    [i.wrapping_sub(1), i]
        .into_iter()
        .filter_map(|k| levels.get(k))
        .copied()
        .find(|l| (l - y).abs() <= reach)
        .unwrap_or(y)
}

/// Where a [`Key`] lies, in the mesh's frame. A cut point is computed from its edge's
/// endpoints in id order, so every triangle that shares the edge gets the same point; an
/// inner point from its triangle's corners. `None` only for an inner point of cuts that do
/// not cross in its triangle.
pub fn position(mesh: &Mesh, cuts: &Cuts, key: Key) -> Option<DVec3> {
    let at = |v: u32| cuts.place(mesh, v);
    match key {
        Key::Vertex(v) => Some(at(v)),
        Key::Cut(u, v, cut) => {
            let (pu, pv) = (at(u), at(v));
            let (du, dv) = (cuts.distance(cut, mesh, u), cuts.distance(cut, mesh, v));
            Some(pu + (pv - pu) * (du / (du - dv)))
        }
        Key::Inner(t, p, q) => {
            let ids = [0, 1, 2].map(|k| mesh.indices[3 * t as usize + k]);
            let corners = ids.map(at);
            let (dp, dq) = (
                ids.map(|v| cuts.distance(p, mesh, v)),
                ids.map(|v| cuts.distance(q, mesh, v)),
            );
            // λ with Σλ = 1, Σλ·dp = 0, Σλ·dq = 0, by Cramer's rule.
            let cof = [
                dp[1] * dq[2] - dp[2] * dq[1],
                dp[2] * dq[0] - dp[0] * dq[2],
                dp[0] * dq[1] - dp[1] * dq[0],
            ];
            let det = cof[0] + cof[1] + cof[2];
            (det.abs() > 1e-300 && det.is_finite())
                .then(|| (0..3).fold(DVec3::ZERO, |s, k| s + corners[k] * (cof[k] / det)))
        }
    }
}

/// No cut: an unused slot of [`Corner::on`], a wedge round the whole turn.
pub const NO_CUT: u32 = u32::MAX;

/// A corner of a triangle's part while it is being cut: its key, barycentric coordinates in
/// the triangle and the cuts it lies on (a level and the meridians near it: three at most
/// where two meridians pass within a vertex's reach).
#[derive(Clone, Copy, Debug)]
struct Corner {
    key: Key,
    bary: DVec3,
    on: [u32; 3],
}

impl Corner {
    fn lies_on(&self, cut: u32) -> bool {
        self.on.contains(&cut)
    }

    fn mark(&mut self, cut: u32) {
        if !self.lies_on(cut)
            && let Some(slot) = self.on.iter_mut().find(|c| **c == NO_CUT)
        {
            *slot = cut;
        }
    }
}

/// The input edge `(low id, high id)` two corners of a triangle's part both lie on.
fn common_edge(a: Key, b: Key) -> Option<(u32, u32)> {
    match (a, b) {
        (Key::Vertex(u), Key::Vertex(v)) if u != v => Some((u.min(v), u.max(v))),
        (Key::Vertex(u), Key::Cut(p, q, _)) | (Key::Cut(p, q, _), Key::Vertex(u)) => {
            (u == p || u == q).then_some((p, q))
        }
        (Key::Cut(p, q, _), Key::Cut(r, s, _)) => (p == r && q == s).then_some((p, q)),
        _ => None,
    }
}

/// One triangle being cut: its id, corner ids, the mesh and the cuts.
struct Cutting<'a> {
    t: u32,
    ids: [u32; 3],
    mesh: &'a Mesh,
    cuts: &'a Cuts,
}

impl Cutting<'_> {
    fn distances(&self, cut: u32) -> [f64; 3] {
        self.ids.map(|v| self.cuts.distance(cut, self.mesh, v))
    }

    /// The part of `poly` where `sign × distance ≥ 0` from `cut`, into `out`. The part of a
    /// triangle that lies in the cut itself is kept by `sign` > 0 only, so it goes to one side.
    fn clip(&self, poly: &[Corner], out: &mut Vec<Corner>, cut: u32, sign: f64) {
        out.clear();
        let d = self.distances(cut);
        if d == [0.0; 3] && sign < 0.0 {
            return;
        }
        let dist = |c: &Corner| {
            if c.lies_on(cut) {
                0.0
            } else {
                sign * c.bary.dot(DVec3::from(d))
            }
        };
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let (da, db) = (dist(&a), dist(&b));
            if da >= 0.0 {
                let mut a = a;
                if da == 0.0 {
                    a.mark(cut);
                }
                out.push(a);
            }
            if (da > 0.0 && db < 0.0) || (da < 0.0 && db > 0.0) {
                out.push(self.crossing(a, b, da, db, cut, d));
            }
        }
    }

    /// Where the part's edge `a → b` crosses `cut`: on an input edge, keyed by it so that
    /// the neighbour across it finds the same point; inside, keyed by the two cuts.
    fn crossing(&self, a: Corner, b: Corner, da: f64, db: f64, cut: u32, d: [f64; 3]) -> Corner {
        if let Some((u, v)) = common_edge(a.key, b.key) {
            let at = |w: u32| self.ids.iter().position(|&x| x == w).unwrap_or(0);
            let (iu, iv) = (at(u), at(v));
            let s = d[iu] / (d[iu] - d[iv]);
            let mut bary = DVec3::ZERO;
            bary[iu] = 1.0 - s;
            bary[iv] = s;
            return Corner {
                key: Key::Cut(u, v, cut),
                bary,
                on: [cut, NO_CUT, NO_CUT],
            };
        }
        let along =
            a.on.into_iter()
                .find(|&c| c != NO_CUT && c != cut && b.lies_on(c));
        let other = along.unwrap_or(cut);
        Corner {
            key: Key::Inner(self.t, other.min(cut), other.max(cut)),
            bary: a.bary + (b.bary - a.bary) * (da / (da - db)),
            on: [cut, along.unwrap_or(NO_CUT), NO_CUT],
        }
    }
}

/// Splits triangles `triangles` of `mesh` into bands between the levels of `cuts`: every part
/// of a triangle within one band — and within `region`, where one is given — fanned into
/// triangles of that band, in input order. Parts with no area are left out.
pub fn slice(mesh: &Mesh, cuts: &Cuts, triangles: &[u32], region: Option<&Region>) -> Vec<Piece> {
    let levels = cuts.level_heights();
    let (lo, hi) = region.map_or((0, levels.len() - 1), |r| (r.lo as usize, r.hi as usize));
    let everywhere = [[NO_CUT; 2]];
    let wedges: &[[u32; 2]] = match region {
        Some(r) if !r.wedges.is_empty() => &r.wedges,
        _ => &everywhere,
    };
    let mut out = Vec::with_capacity(triangles.len() + triangles.len() / 4);
    let (mut poly, mut next, mut wedge) = (Vec::new(), Vec::new(), Vec::new());
    for &t in triangles {
        let ids = [0, 1, 2].map(|k| mesh.indices[3 * t as usize + k]);
        if ids[0] == ids[1] || ids[1] == ids[2] || ids[0] == ids[2] {
            continue;
        }
        let at = ids.map(|v| cuts.place(mesh, v));
        let cutting = Cutting { t, ids, mesh, cuts };
        // Heights as sliced: vertices near a level on it.
        let y = at.map(|q| q.y);
        let (ymin, ymax) = (y[0].min(y[1]).min(y[2]), y[0].max(y[1]).max(y[2]));
        let (first, last) = if ymax <= ymin && ymin.is_finite() {
            // A horizontal triangle lies in the band above its height (the last one at the top).
            let band = levels
                .partition_point(|l| *l <= ymin)
                .clamp(1, levels.len() - 1)
                - 1;
            (band, band + 1)
        } else {
            // Bands k with levels[k] < ymax and levels[k + 1] > ymin.
            (
                levels.partition_point(|l| *l <= ymin).saturating_sub(1),
                levels.partition_point(|l| *l < ymax).min(levels.len() - 1),
            )
        };
        let (first, last) = (first.max(lo), last.min(hi));
        if first >= last {
            continue;
        }
        let whole: Vec<Corner> = (0..3)
            .map(|i| Corner {
                key: Key::Vertex(ids[i]),
                bary: DVec3::from(unit(i)),
                on: [NO_CUT; 3],
            })
            .collect();
        for &[a, b] in wedges {
            wedge.clone_from(&whole);
            if a != NO_CUT {
                cutting.clip(&wedge, &mut next, a, 1.0);
                cutting.clip(&next, &mut wedge, b, -1.0);
            }
            if wedge.len() < 3 {
                continue;
            }
            for k in first..last {
                poly.clone_from(&wedge);
                if ymax > ymin {
                    cutting.clip(&poly, &mut next, k as u32, 1.0);
                    cutting.clip(&next, &mut poly, k as u32 + 1, -1.0);
                }
                push_fan(&mut out, t, k as u32, &poly, at);
            }
        }
    }
    out
}

fn unit(i: usize) -> Vec3 {
    let mut e = Vec3::ZERO;
    e[i] = 1.0;
    e
}

/// Fans a convex polygon (in the triangle's winding) from its first corner, leaving out
/// triangles with no area.
fn push_fan(out: &mut Vec<Piece>, parent: u32, band: u32, polygon: &[Corner], corners: [DVec3; 3]) {
    if polygon.len() < 3 {
        return;
    }
    let at = |c: &Corner| corners[0] * c.bary.x + corners[1] * c.bary.y + corners[2] * c.bary.z;
    for m in 1..polygon.len() - 1 {
        let (a, b, c) = (&polygon[0], &polygon[m], &polygon[m + 1]);
        if (at(b) - at(a)).cross(at(c) - at(a)).length_squared() <= 1e-24 {
            continue;
        }
        out.push(Piece {
            keys: [a.key, b.key, c.key],
            band,
            parent,
            bary: [a.bary, b.bary, c.bary].map(|w| w.as_vec3()),
        });
    }
}

/// A band mesh gathered from pieces: each key once, in the order first met.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BandMesh {
    pub keys: Vec<Key>,
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    pub band: Vec<u32>,
    pub parent: Vec<u32>,
    pub bary: Vec<[Vec3; 3]>,
}

impl BandMesh {
    pub fn gather<'a>(
        mesh: &Mesh,
        cuts: &Cuts,
        pieces: impl IntoIterator<Item = &'a Piece>,
    ) -> BandMesh {
        let mut out = BandMesh::default();
        let mut index: HashMap<Key, u32, BuildHasherDefault<KeyHasher>> = HashMap::default();
        for piece in pieces {
            let corners =
                [0, 1, 2].map(|k| cuts.place(mesh, mesh.indices[3 * piece.parent as usize + k]));
            let tri = [0, 1, 2].map(|c| {
                let k = piece.keys[c];
                *index.entry(k).or_insert_with(|| {
                    out.keys.push(k);
                    // An inner point where its cuts do not cross: where the piece has it.
                    let b = piece.bary[c].as_dvec3();
                    let own = corners[0] * b.x + corners[1] * b.y + corners[2] * b.z;
                    out.positions.push(position(mesh, cuts, k).unwrap_or(own));
                    out.keys.len() as u32 - 1
                })
            });
            out.triangles.push(tri);
            out.band.push(piece.band);
            out.parent.push(piece.parent);
            out.bary.push(piece.bary);
        }
        out
    }
}

/// A multiplicative hash for keys: they are mesh ids, not adversarial input, and the band
/// index is AMOP's busiest map (the README gives the gain over the standard SipHash).
#[derive(Default)]
pub struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.write_u64(*b as u64);
        }
    }
    fn write_u32(&mut self, v: u32) {
        self.write_u64(v as u64);
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = (self.0.rotate_left(5) ^ v).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, v: usize) {
        self.write_u64(v as u64);
    }
    fn write_isize(&mut self, v: isize) {
        self.write_u64(v as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tall_triangle() -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(0.3, 1.0, 0.0),
            ],
            indices: vec![0, 1, 2],
            ..Default::default()
        }
    }

    #[test]
    fn a_triangle_across_levels_is_cut_into_bands_of_the_same_area() {
        let mesh = tall_triangle();
        let levels = [0.0, 0.25, 0.5, 0.75, 1.0];
        let cuts = Cuts::levels(levels.to_vec());
        let pieces = slice(&mesh, &cuts, &[0], None);
        let bands = BandMesh::gather(&mesh, &cuts, &pieces);
        let area = |t: &[u32; 3]| {
            let p = t.map(|i| bands.positions[i as usize]);
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).z
        };
        let total: f64 = bands.triangles.iter().map(area).sum();
        assert!((total - 0.5).abs() < 1e-12, "{total}");
        assert!(
            bands.triangles.iter().all(|t| area(t) > 0.0),
            "winding kept"
        );
        for (t, &b) in bands.triangles.iter().zip(&bands.band) {
            for &v in t {
                let y = bands.positions[v as usize].y;
                assert!(y >= levels[b as usize] - 1e-12 && y <= levels[b as usize + 1] + 1e-12);
            }
        }
        // The barycentric coordinates give back the corner.
        for (t, bary) in bands.triangles.iter().zip(&bands.bary) {
            for k in 0..3 {
                let b = bary[k].as_dvec3();
                let p = mesh.positions.iter().map(|p| p.as_dvec3());
                let q: DVec3 = p.zip([b.x, b.y, b.z]).map(|(p, w)| p * w).sum();
                assert!(q.distance(bands.positions[t[k] as usize]) < 1e-6);
            }
        }
        assert_eq!(*bands.band.iter().max().unwrap(), 3);
    }

    #[test]
    fn neighbours_share_their_cut_points_and_rows_are_not_cut() {
        // Two triangles of a quad, from y = 0 to y = 1: the level at 0.5 cuts their shared
        // diagonal once.
        let mesh = Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, 0.0),
                Vec3::new(1.0, 0.0, 0.0),
                Vec3::new(1.0, 1.0, 0.0),
                Vec3::new(0.0, 1.0, 0.0),
            ],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Default::default()
        };
        let cuts = Cuts::levels(vec![0.0, 0.5, 1.0]);
        let bands = BandMesh::gather(&mesh, &cuts, &slice(&mesh, &cuts, &[0, 1], None));
        let cuts = bands
            .keys
            .iter()
            .filter(|k| matches!(k, Key::Cut(..)))
            .count();
        assert_eq!(cuts, 3, "{:?}", bands.keys);
        // A mesh in rows: the levels move onto the rows.
        let mut rows = Mesh::default();
        for j in 0..=10 {
            for i in 0..=10 {
                rows.positions
                    .push(Vec3::new(i as f32, 0.115 * j as f32, 0.0));
            }
        }
        let levels = band_levels(&rows, 0.25, &[]);
        let on_row = |l: f64| (0..=10).any(|j| (l - (0.115 * j as f32) as f64).abs() < 1e-9);
        assert!(levels.iter().all(|l| on_row(*l)), "{levels:?}");
        assert!(levels.len() >= 4 && levels.windows(2).all(|w| w[1] > w[0]));
    }

    #[test]
    fn a_meridian_moves_and_holds_only_the_vertices_of_the_tiers_it_bounds() {
        // Two vertices 2 mm from the meridian at plan angle 0.3 on a cylinder of radius 5:
        // one within the heights it cuts (0 to 1 m), one above them (2 m).
        let at =
            |a: f64, y: f64| Vec3::new((5.0 * a.cos()) as f32, y as f32, (-5.0 * a.sin()) as f32);
        let off = 0.3 + 0.002 / 5.0;
        let mesh = Mesh {
            positions: vec![at(off, 0.5), at(off, 2.0)],
            ..Default::default()
        };
        let everywhere = Cuts::new(vec![0.0, 1.0, 3.0], vec![0.3], DVec2::ZERO);
        let tiered = everywhere.clone().with_spans(vec![(0.0, 1.0)]);
        let m = everywhere.meridian(0);
        let on = |cuts: &Cuts, v: u32| {
            let p = cuts.place(&mesh, v);
            (cuts.distance(m, &mesh, v), plan_angle(p, DVec2::ZERO))
        };
        // Without heights it takes both onto it.
        for v in [0, 1] {
            let (d, a) = on(&everywhere, v);
            assert!(d == 0.0 && (a - 0.3).abs() < 1e-9, "{v}: {d} {a}");
        }
        // With them, only the one in its tiers; the other stays where it is, 2 mm off.
        let (d, a) = on(&tiered, 0);
        assert!(d == 0.0 && (a - 0.3).abs() < 1e-9, "{d} {a}");
        let (d, a) = on(&tiered, 1);
        assert!(
            (d.abs() - 0.002).abs() < 1e-6 && (a - off).abs() < 1e-6,
            "{d} {a}"
        );
    }

    #[test]
    fn meridians_cut_a_patch_into_wedges_that_tile_it_and_share_their_points() {
        // A patch of a cylinder of radius 5 about Y, from plan angle 0.1 to 0.5 and height 0
        // to 1, on an irregular-looking mesh of two fans; cut at 0.3 rad and at height 0.4.
        let mut mesh = Mesh::default();
        let at =
            |a: f64, y: f64| Vec3::new((5.0 * a.cos()) as f32, y as f32, (-5.0 * a.sin()) as f32);
        for (a, y) in [
            (0.1, 0.0),
            (0.5, 0.0),
            (0.5, 1.0),
            (0.1, 1.0),
            (0.27, 0.55),
            (0.33, 0.2),
        ] {
            mesh.positions.push(at(a, y));
        }
        mesh.indices = vec![0, 5, 4, 0, 4, 3, 0, 1, 5, 1, 2, 4, 1, 4, 5, 4, 2, 3];
        let cuts = Cuts::new(
            vec![0.0, 0.4, 1.0],
            vec![0.1 - 1e-2, 0.3, 0.5 + 1e-2],
            DVec2::ZERO,
        );
        let triangles: Vec<u32> = (0..6).collect();
        let (a, m, b) = (cuts.meridian(0), cuts.meridian(1), cuts.meridian(2));
        let mut total = 0.0;
        let mut all = Vec::new();
        for (w, wedge) in [[a, m], [m, b]].into_iter().enumerate() {
            let region = Region {
                lo: 0,
                hi: 2,
                wedges: vec![wedge],
            };
            let pieces = slice(&mesh, &cuts, &triangles, Some(&region));
            let bands = BandMesh::gather(&mesh, &cuts, &pieces);
            for (t, parent) in bands.triangles.iter().zip(&bands.parent) {
                let p = t.map(|v| bands.positions[v as usize]);
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                let q = [0, 1, 2].map(|k| {
                    mesh.positions[mesh.indices[3 * *parent as usize + k] as usize].as_dvec3()
                });
                assert!(
                    n.dot((q[1] - q[0]).cross(q[2] - q[0])) > 0.0,
                    "winding kept"
                );
                total += 0.5 * n.length();
                for q in p {
                    let angle = (-q.z).atan2(q.x);
                    let (lo, hi) = if w == 0 { (0.1, 0.3) } else { (0.3, 0.5) };
                    assert!(
                        angle > lo - 1e-9 && angle < hi + 1e-9,
                        "{angle} in wedge {w}"
                    );
                }
            }
            for (k, q) in bands.keys.iter().zip(&bands.positions) {
                if matches!(k, Key::Cut(_, _, c) if *c == m) || matches!(k, Key::Inner(..)) {
                    let level = (q.y - 0.4).abs();
                    assert!(cuts.meridian_distance(1, *q).abs() < 1e-9 || level < 1e-9);
                }
                all.push((*k, *q));
            }
        }
        // The patch's area on its facets, cut into four pieces that add up to it.
        let whole: f64 = mesh
            .indices
            .chunks_exact(3)
            .map(|t| {
                let p = [0, 1, 2].map(|k| mesh.positions[t[k] as usize].as_dvec3());
                0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
            })
            .sum();
        assert!((total - whole).abs() < 1e-9, "{total} of {whole}");
        // The wedges meet on the cut at 0.3 rad: the same keys, at the same points, on both
        // sides, and the inner point where the level crosses it once.
        all.sort_by_key(|x| x.0);
        let shared = all.windows(2).filter(|w| w[0].0 == w[1].0).count();
        assert!(shared >= 3, "{shared}");
        assert!(
            all.windows(2)
                .filter(|w| w[0].0 == w[1].0)
                .all(|w| w[0].1 == w[1].1)
        );
        assert!(
            all.iter()
                .any(|(k, _)| matches!(k, Key::Inner(_, 1, c) if *c == m))
        );
    }
}
