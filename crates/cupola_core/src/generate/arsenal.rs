//! The Neoria-like arsenal hall: a long barrel-vaulted stone hall on a harbour quay.
//!
//! Local frame (see [`crate::georef`]): x east, y up, z south. The hall's long axis runs
//! north–south; its great arched opening faces the sea to the north, as the Venetian
//! arsenals of Chania do. Interior 10 m × 50 m, walls 1 m thick, vault springing at 7 m with
//! a semicircular intrados of 5 m radius (crown at 12 m). Side walls have five arched windows
//! each; the south gable a door and an oculus; the west wall a door.
//!
//! Today's state carries two damages, each its own node so a hotspot can swap it for its
//! restoration: a collapsed stretch of the vault crown (the hole is in `vault`, the broken
//! edges and the rubble under it in `damage_vault_collapse`, the rebuilt masonry in
//! `restoration_vault_crown`), and the west door blocked with modern cement
//! (`damage_cement_west_door`, reopened with new timber leaves in `restoration_west_door`).
//!
//! Everything is a pure function of [`HallSpec`]; [`survey_points`] measures the same
//! analytic surfaces the meshes are built from, so tests know the ground truth. [`build`] makes
//! that truth procedurally; the shipped model ([`model`]) is reconstructed from the survey, as
//! a user's would be, with only what a survey does not outline made procedurally (the rebuilt
//! crown among them, fitted to the hole the survey left in the vault).

use super::rng::{Rng, hash01};
use super::surface::{
    Curve, Opening, Part, TEXTURE_TILE_M, WallFrame, cuboid, layout_lightmaps, reveal, wall_face,
};
use crate::geometry::boundary::{boundary_loops, encloses};
use crate::geometry::mesh::Mesh;
use crate::georef::Georef;
use crate::progress::Progress;
use crate::survey::points::SurveyPoint;
use crate::survey::reconstruct::{
    ReconstructError, ReconstructOptions, Reconstruction, reconstruct,
};
use glam::{DVec2, Vec2, Vec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
use std::collections::{HashMap, HashSet};
use std::f32::consts::PI;

/// Material slots of the hall's glTF, in order. Proposed restorations are in the materials they
/// would be built in (new stone, timber); the app draws them red when a hotspot says so.
pub const MATERIALS: [&str; 6] = ["stone", "paving", "cement", "sea", "restoration", "timber"];
const STONE: usize = 0;
const PAVING: usize = 1;
const CEMENT: usize = 2;
const SEA: usize = 3;
const RESTORATION: usize = 4;
const TIMBER: usize = 5;

/// The hall's dimensions, metres.
#[derive(Clone, Debug, PartialEq)]
pub struct HallSpec {
    pub half_width: f32,
    pub length: f32,
    pub wall: f32,
    pub spring: f32,
    pub sea_arch: Opening,
    pub south_door: Opening,
    pub south_oculus: Opening,
    pub west_door: Opening,
    /// Window centres along z, both side walls.
    pub windows: Vec<f32>,
    pub window_half_width: f32,
    pub window_sill: f32,
    pub window_spring: f32,
    /// Centre (z) and half extents (z, angle from the crown in radians) of the vault collapse.
    pub collapse_z: f32,
    pub collapse_half_z: f32,
    pub collapse_half_angle: f32,
    /// Water level below the quay.
    pub sea_level: f32,
}

impl Default for HallSpec {
    fn default() -> Self {
        HallSpec {
            half_width: 5.0,
            length: 50.0,
            wall: 1.0,
            spring: 7.0,
            sea_arch: Opening {
                center: 0.0,
                half_width: 3.5,
                sill: 0.0,
                spring: 4.5,
            },
            south_door: Opening {
                center: 0.0,
                half_width: 1.2,
                sill: 0.0,
                spring: 2.6,
            },
            south_oculus: Opening {
                center: 0.0,
                half_width: 0.8,
                sill: 6.4,
                spring: 7.2,
            },
            west_door: Opening {
                center: -20.0,
                half_width: 1.0,
                sill: 0.0,
                spring: 2.4,
            },
            windows: vec![-45.0, -35.0, -25.0, -15.0, -5.0],
            window_half_width: 0.6,
            window_sill: 3.4,
            window_spring: 4.8,
            collapse_z: -29.0,
            collapse_half_z: 3.2,
            collapse_half_angle: 0.42,
            sea_level: -0.6,
        }
    }
}

/// Mesh resolution of the shipped model and of the ground truth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detail {
    /// Grid spacing of walls and vault, metres.
    pub cell: f32,
    /// Grid spacing of the floor and the quay.
    pub ground_cell: f32,
}

pub const MODEL_DETAIL: Detail = Detail {
    cell: 0.5,
    ground_cell: 2.0,
};
pub const TRUTH_DETAIL: Detail = Detail {
    cell: 0.25,
    ground_cell: 2.0,
};

/// A side or gable wall: its faces and openings.
struct WallDef {
    name: &'static str,
    inner: WallFrame,
    outer: WallFrame,
    inner_range: (f32, f32),
    outer_range: (f32, f32),
    inner_top: Curve,
    outer_top: Curve,
    openings: Vec<(String, Opening)>,
}

impl HallSpec {
    fn walls(&self) -> Vec<WallDef> {
        let (hw, t, l, s) = (self.half_width, self.wall, self.length, self.spring);
        let window = |z: f32| Opening {
            center: z,
            half_width: self.window_half_width,
            sill: self.window_sill,
            spring: self.window_spring,
        };
        let side = |name: &'static str, sign: f32, extra: Vec<(String, Opening)>| {
            let mut openings: Vec<(String, Opening)> = self
                .windows
                .iter()
                .enumerate()
                .map(|(i, &z)| {
                    (
                        format!(
                            "window_{}_{}",
                            if sign > 0.0 { "east" } else { "west" },
                            i + 1
                        ),
                        window(z),
                    )
                })
                .collect();
            openings.extend(extra);
            WallDef {
                name,
                inner: WallFrame {
                    origin: Vec3::new(sign * hw, 0.0, 0.0),
                    u_axis: Vec3::Z,
                    normal: Vec3::X * -sign,
                },
                outer: WallFrame {
                    origin: Vec3::new(sign * (hw + t), 0.0, 0.0),
                    u_axis: Vec3::Z,
                    normal: Vec3::X * sign,
                },
                inner_range: (-l, 0.0),
                outer_range: (-l - t, t),
                inner_top: Curve::Flat(s),
                outer_top: Curve::Flat(s),
                openings,
            }
        };
        let vault_top = |r: f32| Curve::Arch {
            center: 0.0,
            radius: r,
            spring: s,
        };
        let gable = |name: &'static str,
                     z_inner: f32,
                     dir: f32,
                     openings: Vec<(String, Opening)>| WallDef {
            name,
            inner: WallFrame {
                origin: Vec3::new(0.0, 0.0, z_inner),
                u_axis: Vec3::X,
                normal: Vec3::Z * -dir,
            },
            outer: WallFrame {
                origin: Vec3::new(0.0, 0.0, z_inner + dir * t),
                u_axis: Vec3::X,
                normal: Vec3::Z * dir,
            },
            inner_range: (-hw, hw),
            outer_range: (-hw - t, hw + t),
            inner_top: vault_top(hw),
            outer_top: vault_top(hw + t),
            openings,
        };
        vec![
            side("wall_east", 1.0, vec![]),
            side(
                "wall_west",
                -1.0,
                vec![("opening_west_door".into(), self.west_door)],
            ),
            gable(
                "gable_north",
                -l,
                -1.0,
                vec![("opening_sea_arch".into(), self.sea_arch)],
            ),
            gable(
                "gable_south",
                0.0,
                1.0,
                vec![
                    ("opening_south_door".into(), self.south_door),
                    ("opening_south_oculus".into(), self.south_oculus),
                ],
            ),
        ]
    }

    /// Point on the vault: `psi` from the east springing (0) over the crown (π/2) to the west.
    pub fn vault_point(&self, psi: f32, z: f32, r: f32) -> Vec3 {
        Vec3::new(r * psi.cos(), self.spring + r * psi.sin(), z)
    }

    /// The (`psi`, z) of a point on the vault, `psi` as [`HallSpec::vault_point`] has it.
    fn vault_coordinates(&self, p: Vec3) -> Vec2 {
        Vec2::new((p.y - self.spring).atan2(p.x), p.z)
    }

    /// Whether the masonry of collapse cell `(i, j)` has fallen: `i` counts [`COLLAPSE_ARC_CELLS`]
    /// steps of the vault's angle from the east springing, `j` metres along z from the north
    /// gable. The hole's edge is ragged but deterministic, and lies on this coarse grid at every
    /// mesh detail, so the model, the ground truth and the surveyor see the same hole.
    pub fn collapse_cell_fallen(&self, i: i64, j: i64) -> bool {
        if i < 0 || j < 0 || i >= COLLAPSE_ARC_CELLS as i64 || j >= self.length as i64 {
            return false;
        }
        let psi = PI * (i as f32 + 0.5) / COLLAPSE_ARC_CELLS as f32;
        let z = -self.length + j as f32 + 0.5;
        let a = (psi - PI / 2.0) / self.collapse_half_angle;
        let b = (z - self.collapse_z) / self.collapse_half_z;
        let phi = b.atan2(a);
        let rho = 1.0 + 0.14 * (3.0 * phi + 0.7).sin() + 0.08 * (5.0 * phi + 2.1).sin();
        a * a + b * b < rho * rho
    }

    /// The collapse cell holding the point (psi, z) of the vault.
    pub fn collapse_cell(&self, psi: f32, z: f32) -> (i64, i64) {
        (
            (psi / PI * COLLAPSE_ARC_CELLS as f32).floor() as i64,
            (z + self.length).floor() as i64,
        )
    }

    fn collapsed(&self, psi: f32, z: f32) -> bool {
        let (i, j) = self.collapse_cell(psi, z);
        self.collapse_cell_fallen(i, j)
    }

    /// The edge of the collapse: the corners of its staircase outline on the collapse grid, as
    /// (psi, z), in order around it (counter-clockwise in (psi, z)).
    pub fn collapse_outline(&self) -> Vec<(f32, f32)> {
        // Directed boundary edges with the fallen cell on their left, in grid corners.
        let mut next: std::collections::BTreeMap<(i64, i64), (i64, i64)> = Default::default();
        for i in 0..COLLAPSE_ARC_CELLS as i64 {
            for j in 0..self.length as i64 {
                if !self.collapse_cell_fallen(i, j) {
                    continue;
                }
                for (nb, from, to) in [
                    ((i, j - 1), (i, j), (i + 1, j)),
                    ((i + 1, j), (i + 1, j), (i + 1, j + 1)),
                    ((i, j + 1), (i + 1, j + 1), (i, j + 1)),
                    ((i - 1, j), (i, j + 1), (i, j)),
                ] {
                    if !self.collapse_cell_fallen(nb.0, nb.1) {
                        next.insert(from, to);
                    }
                }
            }
        }
        let Some(&start) = next.keys().next() else {
            return Vec::new();
        };
        let mut ring = vec![start];
        let mut at = next[&start];
        while at != start && ring.len() <= next.len() {
            ring.push(at);
            at = next[&at];
        }
        // Only the corners: a surveyor shoots where the edge turns.
        let n = ring.len();
        let corners: Vec<(i64, i64)> = (0..n)
            .filter(|&k| {
                let (p, c, q) = (ring[(k + n - 1) % n], ring[k], ring[(k + 1) % n]);
                (c.0 - p.0, c.1 - p.1) != (q.0 - c.0, q.1 - c.1)
            })
            .map(|k| ring[k])
            .collect();
        corners
            .into_iter()
            .map(|(i, j)| {
                (
                    PI * i as f32 / COLLAPSE_ARC_CELLS as f32,
                    -self.length + j as f32,
                )
            })
            .collect()
    }
}

/// Steps of the collapse grid over the vault's half turn (the grid is 1 m along z).
pub const COLLAPSE_ARC_CELLS: usize = 16;

/// Builds the hall's nodes at the given detail, with lightmap UVs laid out: the ground truth.
pub fn build(spec: &HallSpec, detail: Detail) -> Vec<Part> {
    let mut parts = procedural_parts(spec, detail);
    layout_lightmaps(&mut parts);
    parts
}

/// Levels of midpoint subdivision of the shipped model's survey TIN.
pub const MODEL_SUBDIVISION: u32 = 2;

/// The shipped model: today's fabric reconstructed from the survey (walls, gables, vault, floor,
/// reveals, the collapse's broken edge), and, made procedurally, what a survey does not outline:
/// the quay and the sea, the rubble, the cement in the west door, and the proposed restorations.
/// Lightmap UVs laid out over all of it.
pub fn model(
    spec: &HallSpec,
    survey: &[SurveyPoint],
    georef: &Georef,
) -> Result<(Vec<Part>, Reconstruction), ReconstructError> {
    let options = ReconstructOptions {
        subdivide: MODEL_SUBDIVISION,
        texture_tile_m: TEXTURE_TILE_M as f64,
        // The shipped model keeps its one level everywhere, so its lightmaps stay baked for it.
        facet_tolerance_m: None,
        ..ReconstructOptions::default()
    };
    let rec = reconstruct(survey, georef, &options, &Progress::default())?;
    let mut parts: Vec<Part> = rec
        .nodes
        .iter()
        .map(|n| Part {
            name: n.name.clone(),
            material: if n.name == "floor" { PAVING } else { STONE },
            mesh: n.mesh.clone(),
            charts: n.charts.clone(),
            lightmap_density: 1.0,
        })
        .collect();
    let mut rubble_part = Part::new("damage_vault_collapse", STONE);
    rubble(&mut rubble_part, spec);
    match parts.iter_mut().find(|p| p.name == rubble_part.name) {
        Some(edge) => {
            let offset = edge.mesh.positions.len() as u32;
            edge.mesh.append(&rubble_part.mesh);
            edge.charts.extend(
                rubble_part
                    .charts
                    .iter()
                    .map(|c| c.start + offset..c.end + offset),
            );
        }
        None => parts.push(rubble_part),
    }
    let keep = [
        "quay",
        "sea",
        "damage_cement_west_door",
        "restoration_west_door",
        "damage_cement_patches_east",
        "restoration_masonry_patches_east",
    ];
    parts.extend(
        procedural_parts(spec, MODEL_DETAIL)
            .into_iter()
            .filter(|p| keep.contains(&p.name.as_str())),
    );
    let vault = parts
        .iter()
        .find(|p| p.name == "vault")
        .ok_or_else(|| ReconstructError::NothingBuilt("the survey outlines no vault".to_owned()))?;
    let crown = crown_in_hole(spec, &vault.mesh, MODEL_DETAIL.cell).map_err(|message| {
        ReconstructError::Surface {
            surface: "restoration_vault_crown".to_owned(),
            message,
        }
    })?;
    parts.push(crown);
    layout_lightmaps(&mut parts);
    Ok((parts, rec))
}

/// The rebuilt crown of the shipped model, fitted to the hole the survey left in its
/// reconstructed `vault`: each outline of the hole (the intrados's and the extrados's) is
/// taken as it is, vertex for vertex, and filled by a constrained Delaunay triangulation of
/// the outline and the design grid's points within it, on the vault's cylinder.
///
/// The surveyed hole only approaches the design's outline, so a crown made to the design would
/// leave slivers between crown and vault for the sun to shine through. Sharing the hole's
/// vertices, the crown closes it exactly, for the rasteriser and for the baker's rays. It is not
/// the survey's TIN ([`crate::survey::reconstruct::tin`]), which bounds a surface by its convex
/// hull: here the outline itself, which is not convex, is the edge.
fn crown_in_hole(spec: &HallSpec, vault: &Mesh, cell: f32) -> Result<Part, String> {
    let triangles = welded_triangles(vault);
    let [intrados, extrados] = hole_outlines(spec, vault, &triangles)?;
    let mut crown = Part::new("restoration_vault_crown", RESTORATION);
    for (ring, shell) in [
        (intrados, Shell::intrados(spec, cell)),
        (extrados, Shell::extrados(spec, cell)),
    ] {
        fill_shell(&mut crown, spec, vault, &ring, &shell)?;
    }
    Ok(crown)
}

/// The vault's triangles over its vertices welded by position, bit for bit, so that a vertex
/// split in two (a seam) makes no outline of its own. The first vertex at a position stands for
/// the others, so its index still reaches the vault's normals.
fn welded_triangles(vault: &Mesh) -> Vec<[u32; 3]> {
    let key = |p: Vec3| p.to_array().map(f32::to_bits);
    let mut first = HashMap::new();
    let welded: Vec<u32> = vault
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| *first.entry(key(*p)).or_insert(i as u32))
        .collect();
    vault
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|i| welded[i as usize]))
        .collect()
}

/// The outlines of the hole in the vault's intrados and extrados, in that order, as vertices of
/// `vault`. Of the outlines of `triangles` round the collapse's centre, each shell's smallest is
/// its hole (the others run round the whole vault).
fn hole_outlines(
    spec: &HallSpec,
    vault: &Mesh,
    triangles: &[[u32; 3]],
) -> Result<[Vec<u32>; 2], String> {
    let (hw, t) = (spec.half_width, spec.wall);
    let centre = DVec2::new(std::f64::consts::FRAC_PI_2, spec.collapse_z as f64);
    let radius = |i: u32| {
        let p = vault.positions[i as usize];
        Vec2::new(p.x, p.y - spec.spring).length()
    };
    let mut holes: [Option<(f64, Vec<u32>)>; 2] = [None, None];
    for ring in boundary_loops(triangles) {
        let flat: Vec<DVec2> = ring
            .iter()
            .map(|&i| spec.vault_coordinates(vault.positions[i as usize]))
            .map(|q| q.as_dvec2())
            .collect();
        if ring.len() < 3 || !encloses(&flat, centre) {
            continue;
        }
        // Its extent in (ψ, z): a loop round the whole vault need not be a simple polygon.
        let (lo, hi) = flat
            .iter()
            .fold((flat[0], flat[0]), |(lo, hi), q| (lo.min(*q), hi.max(*q)));
        let area = (hi - lo).x * (hi - lo).y;
        let shell = (radius(ring[0]) >= hw + t / 2.0) as usize;
        if holes[shell].as_ref().is_none_or(|(a, _)| area < *a) {
            holes[shell] = Some((area, ring));
        }
    }
    let [Some((_, intrados)), Some((_, extrados))] = holes else {
        return Err(
            "the reconstructed vault has no hole round the collapse in both its shells".to_owned(),
        );
    };
    Ok([intrados, extrados])
}

/// One shell of the rebuilt crown, and the design grid over it.
struct Shell {
    /// Radius of the shell's cylinder, metres.
    radius: f32,
    /// Where the design grid starts along the hall (z), metres.
    z0: f32,
    /// Where it ends.
    z1: f32,
    /// The design grid's columns over the half turn.
    n_psi: usize,
    /// The design grid's spacing along z, metres.
    cell: f32,
    /// The side the normals face: -1 the axis, 1 away from it.
    sign: f32,
}

impl Shell {
    /// The intrados: it faces the hall and runs between the gables' inner faces.
    fn intrados(spec: &HallSpec, cell: f32) -> Shell {
        Shell {
            radius: spec.half_width,
            z0: -spec.length,
            z1: 0.0,
            n_psi: vault_columns(spec, cell),
            cell,
            sign: -1.0,
        }
    }

    /// The extrados: it faces the sky and runs over the gables.
    fn extrados(spec: &HallSpec, cell: f32) -> Shell {
        Shell {
            radius: spec.half_width + spec.wall,
            z0: -spec.length - spec.wall,
            z1: spec.wall,
            n_psi: vault_columns(spec, cell),
            cell,
            sign: 1.0,
        }
    }

    /// A point (ψ, z) of the shell flattened in metres, (r ψ, z), so that Delaunay's angles are
    /// the surface's.
    fn flat(&self, q: Vec2) -> DVec2 {
        Vec2::new(self.radius * q.x, q.y).as_dvec2()
    }

    /// The lightmap chart's coordinates of a point (ψ, z) of the shell, metres.
    fn chart(&self, q: Vec2) -> Vec2 {
        Vec2::new(self.radius * q.x, q.y - self.z0)
    }
}

/// Fills the hole's outline `ring` (vertices of `vault`, in order) in one shell of the crown, as
/// one lightmap chart: the outline and the design grid's points within it, triangulated
/// flattened.
fn fill_shell(
    crown: &mut Part,
    spec: &HallSpec,
    vault: &Mesh,
    ring: &[u32],
    shell: &Shell,
) -> Result<(), String> {
    let outline: Vec<DVec2> = ring
        .iter()
        .map(|&i| shell.flat(spec.vault_coordinates(vault.positions[i as usize])))
        .collect();
    let grid = design_grid_inside(&outline, shell);
    let flat_grid: Vec<DVec2> = grid.iter().map(|&q| shell.flat(q)).collect();
    let faces = triangulate_inside(&outline, &flat_grid)?;
    crown.begin_chart();
    let ids = crown_vertices(crown, spec, vault, ring, &grid, shell);
    for [a, b, c] in faces {
        crown.triangle(ids[a], ids[b], ids[c]);
    }
    Ok(())
}

/// The design grid's points (ψ, z) well inside the flattened `outline`: none within 0.3 cells
/// of it, where it would make a sliver against it.
fn design_grid_inside(outline: &[DVec2], shell: &Shell) -> Vec<Vec2> {
    let (z0, z1, n_psi, cell) = (shell.z0, shell.z1, shell.n_psi, shell.cell);
    let nz = ((z1 - z0) / cell).round().max(1.0) as usize;
    let near_outline = |q: DVec2| {
        (0..outline.len()).any(|k| {
            let (a, b) = (outline[k], outline[(k + 1) % outline.len()]);
            let ab = b - a;
            let s = ((q - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
            (a + ab * s - q).length() < 0.3 * cell as f64
        })
    };
    let mut grid = Vec::new();
    for i in 0..=n_psi {
        for j in 0..=nz {
            let q = Vec2::new(
                PI * i as f32 / n_psi as f32,
                z0 + (z1 - z0) * j as f32 / nz as f32,
            );
            if encloses(outline, shell.flat(q)) && !near_outline(shell.flat(q)) {
                grid.push(q);
            }
        }
    }
    grid
}

/// The crown's triangulation, in a shell's flattened metres.
type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;

/// A face of the crown's triangulation.
type Face = spade::handles::FixedFaceHandle<spade::handles::InnerTag>;

/// The constrained Delaunay triangulation of the closed, flattened `outline` and the `inner`
/// points within it: triangles over the indices of the outline's points and then the inner
/// ones', in the triangulation's order. Two points in one place, or an outline that crosses
/// itself, are refused.
fn triangulate_inside(outline: &[DVec2], inner: &[DVec2]) -> Result<Vec<[usize; 3]>, String> {
    let mut cdt = Cdt::new();
    let mut handles = Vec::new();
    for &q in outline.iter().chain(inner) {
        let h = cdt
            .insert(Point2::new(q.x, q.y))
            .map_err(|e| format!("point {q:?} of the crown: {e:?}"))?;
        handles.push(h);
    }
    if cdt.num_vertices() != handles.len() {
        return Err("two points of the crown's outline coincide".to_owned());
    }
    for k in 0..outline.len() {
        let (a, b) = (handles[k], handles[(k + 1) % outline.len()]);
        if !cdt.can_add_constraint(a, b) {
            return Err(format!(
                "the crown's outline crosses itself at its point {k}"
            ));
        }
        cdt.add_constraint(a, b);
    }
    let index_of: HashMap<_, usize> = handles.iter().enumerate().map(|(k, h)| (*h, k)).collect();
    let outside = faces_outside(&cdt);
    let faces: Vec<[usize; 3]> = cdt
        .inner_faces()
        .filter(|f| !outside.contains(&f.fix()))
        .map(|f| f.vertices().map(|v| index_of[&v.fix()]))
        .collect();
    Ok(faces)
}

/// The faces of `cdt` outside its outline. The triangulation covers the points' convex hull:
/// the faces outside the outline are those reached from the hull without crossing it. Told
/// apart by the outline's edges, not by a point test, which a sliver along a straight run of
/// the outline fails.
fn faces_outside(cdt: &Cdt) -> HashSet<Face> {
    let mut outside = HashSet::new();
    let mut todo: Vec<_> = cdt
        .inner_faces()
        .filter(|f| {
            f.adjacent_edges()
                .iter()
                .any(|e| e.rev().face().is_outer() && !e.is_constraint_edge())
        })
        .map(|f| f.fix())
        .collect();
    while let Some(f) = todo.pop() {
        if !outside.insert(f) {
            continue;
        }
        for e in cdt.face(f).adjacent_edges() {
            if let Some(next) = e.rev().face().as_inner()
                && !e.is_constraint_edge()
            {
                todo.push(next.fix());
            }
        }
    }
    outside
}

/// The crown's vertices of one shell: the hole's outline `ring`, then the design `grid`'s
/// points.
fn crown_vertices(
    crown: &mut Part,
    spec: &HallSpec,
    vault: &Mesh,
    ring: &[u32],
    grid: &[Vec2],
    shell: &Shell,
) -> Vec<u32> {
    (0..ring.len() + grid.len())
        .map(|k| {
            let (p, n, q) = if k < ring.len() {
                // The vault's own vertex, bit for bit, and its normal, so the two shade alike
                // across the seam.
                let i = ring[k] as usize;
                let p = vault.positions[i];
                let n = vault.normals.get(i).copied().unwrap_or(Vec3::Y);
                (p, n, spec.vault_coordinates(p))
            } else {
                let q = grid[k - ring.len()];
                let n = Vec3::new(q.x.cos(), q.x.sin(), 0.0) * shell.sign;
                (spec.vault_point(q.x, q.y, shell.radius), n, q)
            };
            let chart = shell.chart(q);
            crown.vertex(p, n, chart / TEXTURE_TILE_M, chart)
        })
        .collect()
}

/// The hall made procedurally at the given detail, charts not yet packed.
fn procedural_parts(spec: &HallSpec, detail: Detail) -> Vec<Part> {
    let cell = detail.cell;
    let mut parts = Vec::new();
    for w in spec.walls() {
        let mut part = Part::new(w.name, STONE);
        let openings: Vec<Opening> = w.openings.iter().map(|o| o.1).collect();
        wall_face(
            &mut part,
            &w.inner,
            w.inner_range.0,
            w.inner_range.1,
            w.inner_top,
            &openings,
            cell,
        );
        wall_face(
            &mut part,
            &w.outer,
            w.outer_range.0,
            w.outer_range.1,
            w.outer_top,
            &openings,
            cell,
        );
        parts.push(part);
        for (name, o) in &w.openings {
            let mut part = Part::new(name, STONE);
            reveal(&mut part, &w.inner, o, spec.wall, cell);
            parts.push(part);
        }
    }
    let [vault, patch, mut damage] = vault(spec, cell);
    rubble(&mut damage, spec);
    parts.extend([vault, patch, damage]);
    parts.push(floor(spec, detail.ground_cell));
    parts.extend(quay_and_sea(spec, detail.ground_cell));
    parts.extend(west_door_states(spec, cell));
    parts.extend(cement_patches(spec));
    parts
}

/// The vault's mesh columns over its half turn at grid spacing `cell`: a whole number per
/// collapse cell, so the hole's edge is a mesh edge.
fn vault_columns(spec: &HallSpec, cell: f32) -> usize {
    let hw = spec.half_width;
    (PI * hw / cell / COLLAPSE_ARC_CELLS as f32).ceil().max(1.0) as usize * COLLAPSE_ARC_CELLS
}

/// Vault intrados and extrados with the collapse cut out; its broken edges; its restoration.
fn vault(spec: &HallSpec, cell: f32) -> [Part; 3] {
    let (hw, t, l) = (spec.half_width, spec.wall, spec.length);
    let n_psi = vault_columns(spec, cell);
    let psi = |i: usize| PI * i as f32 / n_psi as f32;
    // The intrados runs between the gables' inner faces, the extrados over them.
    let z_cells = |z0: f32, z1: f32| ((z1 - z0) / cell).round().max(1.0) as usize;
    let mut vault = Part::new("vault", STONE);
    let mut patch = Part::new("restoration_vault_crown", RESTORATION);
    for (r, z0, z1, sign) in [(hw, -l, 0.0, -1.0), (hw + t, -l - t, t, 1.0)] {
        let nz = z_cells(z0, z1);
        let z = |j: usize| z0 + (z1 - z0) * j as f32 / nz as f32;
        for target in [&mut vault, &mut patch] {
            target.begin_chart();
        }
        for i in 0..n_psi {
            for j in 0..nz {
                let (pc, zc) = (0.5 * (psi(i) + psi(i + 1)), 0.5 * (z(j) + z(j + 1)));
                let target = if spec.collapsed(pc, zc) {
                    &mut patch
                } else {
                    &mut vault
                };
                let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)].map(|(a, b)| {
                    let p = spec.vault_point(psi(a), z(b), r);
                    let n = Vec3::new(psi(a).cos(), psi(a).sin(), 0.0) * sign;
                    let local = Vec2::new(r * psi(a), z(b) - z0);
                    target.vertex(p, n, local / TEXTURE_TILE_M, local)
                });
                target.triangle(corners[0], corners[1], corners[2]);
                target.triangle(corners[0], corners[2], corners[3]);
            }
        }
    }
    // Broken edges: wherever a fallen cell of the intrados meets a standing one, the wall of
    // the vault shows between intrados and extrados.
    let mut damage = Part::new("damage_vault_collapse", STONE);
    let nz = z_cells(-l, 0.0);
    let z = |j: usize| -l + l * j as f32 / nz as f32;
    let fallen = |i: i64, j: i64| {
        if i < 0 || j < 0 || i >= n_psi as i64 || j >= nz as i64 {
            return false;
        }
        let (i, j) = (i as usize, j as usize);
        let (pc, zc) = (0.5 * (psi(i) + psi(i + 1)), 0.5 * (z(j) + z(j + 1)));
        spec.collapsed(pc, zc)
    };
    damage.begin_chart();
    let mut along = 0.0f32;
    for i in 0..n_psi as i64 {
        for j in 0..nz as i64 {
            if !fallen(i, j) {
                continue;
            }
            // (neighbour, edge endpoints in grid coordinates)
            let edges = [
                ((i - 1, j), (i, j), (i, j + 1)),
                ((i + 1, j), (i + 1, j), (i + 1, j + 1)),
                ((i, j - 1), (i, j), (i + 1, j)),
                ((i, j + 1), (i, j + 1), (i + 1, j + 1)),
            ];
            for (nb, a, b) in edges {
                if fallen(nb.0, nb.1) {
                    continue;
                }
                let (a, b) = ((a.0 as usize, a.1 as usize), (b.0 as usize, b.1 as usize));
                let inward = {
                    let here = spec.vault_point(
                        0.5 * (psi(i as usize) + psi(i as usize + 1)),
                        0.5 * (z(j as usize) + z(j as usize + 1)),
                        hw,
                    );
                    let mid = 0.5
                        * (spec.vault_point(psi(a.0), z(a.1), hw)
                            + spec.vault_point(psi(b.0), z(b.1), hw));
                    (here - mid).normalize_or_zero()
                };
                let pa_in = spec.vault_point(psi(a.0), z(a.1), hw);
                let pb_in = spec.vault_point(psi(b.0), z(b.1), hw);
                let pa_out = spec.vault_point(psi(a.0), z(a.1), hw + t);
                let pb_out = spec.vault_point(psi(b.0), z(b.1), hw + t);
                let len = (pb_in - pa_in).length();
                let v = [
                    damage.vertex(
                        pa_in,
                        inward,
                        Vec2::new(along, 0.0) / TEXTURE_TILE_M,
                        Vec2::new(along, 0.0),
                    ),
                    damage.vertex(
                        pb_in,
                        inward,
                        Vec2::new(along + len, 0.0) / TEXTURE_TILE_M,
                        Vec2::new(along + len, 0.0),
                    ),
                    damage.vertex(
                        pb_out,
                        inward,
                        Vec2::new(along + len, t) / TEXTURE_TILE_M,
                        Vec2::new(along + len, t),
                    ),
                    damage.vertex(
                        pa_out,
                        inward,
                        Vec2::new(along, t) / TEXTURE_TILE_M,
                        Vec2::new(along, t),
                    ),
                ];
                damage.triangle(v[0], v[1], v[2]);
                damage.triangle(v[0], v[2], v[3]);
                along += len + 0.1;
            }
        }
    }
    [vault, patch, damage]
}

fn floor(spec: &HallSpec, cell: f32) -> Part {
    let mut part = Part::new("floor", PAVING);
    let (hw, l) = (spec.half_width, spec.length);
    part.quad(
        [
            Vec3::new(-hw, 0.0, -l),
            Vec3::new(hw, 0.0, -l),
            Vec3::new(hw, 0.0, 0.0),
            Vec3::new(-hw, 0.0, 0.0),
        ],
        Vec3::Y,
        cell,
    );
    part
}

/// Quay edges (metres): the building footprint is cut out of the quay to avoid z-fighting.
const QUAY_X: f32 = 30.0;
const QUAY_SOUTH: f32 = 25.0;
const QUAY_NORTH_MARGIN: f32 = 5.0;

fn quay_and_sea(spec: &HallSpec, cell: f32) -> Vec<Part> {
    let (hw, t, l) = (spec.half_width + spec.wall, spec.wall, spec.length);
    let north = -l - t - QUAY_NORTH_MARGIN;
    let mut quay = Part::new("quay", PAVING);
    quay.lightmap_density = 0.25;
    let rect = |quay: &mut Part, x0: f32, x1: f32, z0: f32, z1: f32| {
        quay.quad(
            [
                Vec3::new(x0, 0.0, z0),
                Vec3::new(x1, 0.0, z0),
                Vec3::new(x1, 0.0, z1),
                Vec3::new(x0, 0.0, z1),
            ],
            Vec3::Y,
            cell,
        );
    };
    rect(&mut quay, -QUAY_X, QUAY_X, t, QUAY_SOUTH);
    rect(&mut quay, -QUAY_X, QUAY_X, north, -l - t);
    rect(&mut quay, -QUAY_X, -hw, -l - t, t);
    rect(&mut quay, hw, QUAY_X, -l - t, t);
    let low = spec.sea_level - 0.9;
    let side = |quay: &mut Part, a: Vec3, b: Vec3, n: Vec3| {
        quay.quad([a, b, b + Vec3::Y * -low, a + Vec3::Y * -low], n, cell);
    };
    side(
        &mut quay,
        Vec3::new(-QUAY_X, low, north),
        Vec3::new(QUAY_X, low, north),
        Vec3::NEG_Z,
    );
    side(
        &mut quay,
        Vec3::new(-QUAY_X, low, QUAY_SOUTH),
        Vec3::new(-QUAY_X, low, north),
        Vec3::NEG_X,
    );
    side(
        &mut quay,
        Vec3::new(QUAY_X, low, north),
        Vec3::new(QUAY_X, low, QUAY_SOUTH),
        Vec3::X,
    );
    let mut sea = Part::new("sea", SEA);
    sea.lightmap_density = 0.02;
    let y = spec.sea_level;
    sea.quad(
        [
            Vec3::new(-400.0, y, -500.0),
            Vec3::new(400.0, y, -500.0),
            Vec3::new(400.0, y, 150.0),
            Vec3::new(-400.0, y, 150.0),
        ],
        Vec3::Y,
        50.0,
    );
    vec![quay, sea]
}

/// The collapsed masonry heaped on the floor under the hole, deterministic.
fn rubble(part: &mut Part, spec: &HallSpec) {
    let mut rng = Rng::new(0x5EED_0001);
    for k in 0..48 {
        let ang = rng.range(0.0, 2.0 * PI);
        let rad = rng.unit().sqrt() as f32;
        let x = ang.cos() * rad * 2.4;
        let z = spec.collapse_z + ang.sin() * rad * spec.collapse_half_z * 0.8;
        let mound = 0.55 * (1.0 - rad * rad);
        let half = Vec3::new(
            rng.range(0.18, 0.4),
            rng.range(0.1, 0.22),
            rng.range(0.15, 0.3),
        );
        let centre = Vec3::new(x, mound + half.y * 0.6, z);
        let seed = k as i64;
        cuboid(part, centre, half, rng.range(0.0, PI), |p| {
            let h = |s: u64| {
                hash01(
                    (p.x * 97.0) as i64 + seed * 13,
                    (p.y * 89.0 + p.z * 83.0) as i64,
                    s,
                ) - 0.5
            };
            Vec3::new(h(1), h(2), h(3)) * 0.12
        });
    }
}

/// Patches of cement on the east wall's inner face (today) and the stone masonry that would
/// replace them (restored), each a few centimetres proud of the wall so neither fights it.
fn cement_patches(spec: &HallSpec) -> Vec<Part> {
    // (z centre, bottom, width, height), metres.
    let patches = [
        (-41.2, 0.9, 1.6, 1.1),
        (-39.0, 2.2, 1.1, 0.8),
        (-37.4, 0.5, 1.3, 1.5),
    ];
    let x = spec.half_width;
    let mut today = Part::new("damage_cement_patches_east", CEMENT);
    let mut restored = Part::new("restoration_masonry_patches_east", RESTORATION);
    // The new masonry stands in front of the cement, so a see-through drawing of it shows over
    // the patches it replaces.
    for (part, proud) in [(&mut today, 0.015), (&mut restored, 0.03)] {
        for &(z, y0, w, h) in &patches {
            let (z0, z1) = (z - w / 2.0, z + w / 2.0);
            part.quad(
                [
                    Vec3::new(x - proud, y0, z1),
                    Vec3::new(x - proud, y0, z0),
                    Vec3::new(x - proud, y0 + h, z0),
                    Vec3::new(x - proud, y0 + h, z1),
                ],
                Vec3::NEG_X,
                0.5,
            );
        }
    }
    vec![today, restored]
}

/// The west door today (blocked with cement) and restored (reopened, new timber leaves).
fn west_door_states(spec: &HallSpec, cell: f32) -> Vec<Part> {
    let o = spec.west_door;
    let (hw, t) = (spec.half_width, spec.wall);
    let mut cement = Part::new("damage_cement_west_door", CEMENT);
    let recess = 0.1;
    let faces = [
        WallFrame {
            origin: Vec3::new(-hw - recess, 0.0, 0.0),
            u_axis: Vec3::Z,
            normal: Vec3::X,
        },
        WallFrame {
            origin: Vec3::new(-hw - t + recess, 0.0, 0.0),
            u_axis: Vec3::Z,
            normal: Vec3::NEG_X,
        },
    ];
    for f in &faces {
        wall_face(
            &mut cement,
            f,
            o.center - o.half_width,
            o.center + o.half_width,
            o.head(),
            &[],
            cell,
        );
    }
    let mut leaves = Part::new("restoration_west_door", TIMBER);
    let leaf = o.half_width - 0.02;
    for side in [-1.0f32, 1.0] {
        // Each leaf hinges at the inner face and stands open against the hall.
        let hinge_z = o.center + side * (o.half_width - 0.03);
        let centre = Vec3::new(-hw + leaf * 0.5, o.spring * 0.5, hinge_z);
        cuboid(
            &mut leaves,
            centre,
            Vec3::new(leaf * 0.5, o.spring * 0.5, 0.03),
            0.0,
            |_| Vec3::ZERO,
        );
    }
    vec![cement, leaves]
}

/// A total-station survey of the hall as a surveyor would shoot it, coded as
/// [`crate::survey::codes`] reads: every wall face's outline, every opening's outline on both
/// faces in the order it was walked round, vault sections every 5 m inside and 10 m outside,
/// the corners of the collapse's edge on both faces, a few floor points. A point where
/// surfaces meet — a corner, a wall's foot on the floor, the springing of the vault, a gable's
/// arch — is shot once with every surface's code, so the reconstruction joins them there.
/// Coordinates in the CRS of `georef`, with the instrument's noise: each point gets a standard
/// deviation between 2 and 5 mm (3D), truncated at 2.5σ.
pub fn survey_points(spec: &HallSpec, georef: &Georef) -> Vec<SurveyPoint> {
    let (hw, t, l, s) = (spec.half_width, spec.wall, spec.length, spec.spring);
    let mut shots: Vec<(Vec3, String)> = Vec::new();
    let mut shoot = |p: Vec3, code: String| shots.push((p, code));
    let join = |codes: &[&str]| codes.join("+");
    // Vault sections: inside every 5 m (the gables' arches at the ends), outside every 10 m and
    // every 5 m around the collapse, as a surveyor densifies round a damage.
    let inner_z: Vec<f32> = (0..=10).map(|k| -l + 5.0 * k as f32).collect();
    let outer_z: Vec<f32> = [-l - t, -40.0, -35.0, -30.0, -25.0, -20.0, -10.0, t].to_vec();
    let arc = |k: usize| PI * k as f32 / 12.0;
    for w in spec.walls() {
        let is_gable = w.name.starts_with("gable");
        let tag = w
            .name
            .trim_start_matches("wall_")
            .trim_start_matches("gable_")
            .to_uppercase();
        let kind = if is_gable { "GABLE" } else { "WALL" };
        for (face, frame, range) in [
            ("IN", &w.inner, w.inner_range),
            ("OUT", &w.outer, w.outer_range),
        ] {
            let code = format!("{kind}_{tag}_{face}");
            let vault = format!("VAULT_{face}");
            let floor_too = face == "IN";
            // Neighbouring faces at this face's two ends (u = range.0 and range.1).
            let ends = neighbours(w.name, face);
            let inside_opening = |u: f32| w.openings.iter().any(|(_, o)| o.contains(u, 0.01));
            let on_floor = |u: f32| floor_too && !inside_opening(u);
            // Along the bottom and the top: the side walls' samples match the vault's sections
            // and springing points; the gables' top is the vault's end section.
            let us: Vec<f32> = if is_gable {
                vec![range.0, range.0 * 0.5, 0.0, range.1 * 0.5, range.1]
            } else if face == "IN" {
                (0..=20).map(|k| range.0 + 2.5 * k as f32).collect()
            } else {
                let mut v = vec![range.0];
                v.extend((0..=10).map(|k| -l + 5.0 * k as f32));
                v.push(range.1);
                v
            };
            for (k, &u) in us.iter().enumerate() {
                let end = if k == 0 {
                    Some(ends.0)
                } else if k + 1 == us.len() {
                    Some(ends.1)
                } else {
                    None
                };
                // The side walls shoot the corners they share with the gables.
                let shot_by_wall = is_gable && end.is_some();
                if !inside_opening(u) && !shot_by_wall {
                    let mut codes = vec![code.as_str()];
                    codes.extend(end);
                    if on_floor(u) {
                        codes.push("FLOOR");
                    }
                    shoot(frame.at(u, 0.0), join(&codes));
                }
                if !is_gable {
                    let mut codes = vec![code.as_str(), vault.as_str()];
                    codes.extend(end);
                    shoot(frame.at(u, s), join(&codes));
                }
            }
            if is_gable {
                // The gable's arch is the vault's end section (its springing points are the
                // side walls' top corners, shot with them).
                let r = if face == "IN" { hw } else { hw + t };
                for k in 1..12 {
                    let p = Vec3::new(r * arc(k).cos(), s + r * arc(k).sin(), frame.origin.z);
                    shoot(p, join(&[&code, &vault]));
                }
            }
            for (name, o) in &w.openings {
                let opening = name.trim_start_matches("opening_").to_uppercase();
                let opening = if name.starts_with("opening_") {
                    format!("OPENING_{opening}")
                } else {
                    opening
                };
                let outline = contour(o);
                for p in outline {
                    let mut codes = vec![code.as_str()];
                    if p.y <= 0.0 && floor_too {
                        codes.push("FLOOR");
                    }
                    shoot(frame.at(p.x, p.y), format!("{}/{opening}", join(&codes)));
                }
            }
        }
    }
    // Vault sections between the walls (their springing points are the walls' tops, their
    // ends the gables' arches); none where the vault has fallen.
    for (r, zs, code) in [(hw, &inner_z, "VAULT_IN"), (hw + t, &outer_z, "VAULT_OUT")] {
        for &z in &zs[1..zs.len() - 1] {
            for k in 1..12 {
                if !spec.collapsed(arc(k), z) {
                    shoot(spec.vault_point(arc(k), z, r), code.to_owned());
                }
            }
        }
    }
    // The collapse's edge, corner by corner, inside and out.
    for (r, code) in [(hw, "VAULT_IN"), (hw + t, "VAULT_OUT")] {
        for (psi, z) in spec.collapse_outline() {
            shoot(
                spec.vault_point(psi, z, r),
                format!("{code}/DAMAGE_VAULT_COLLAPSE"),
            );
        }
    }
    for k in 0..5 {
        shoot(
            Vec3::new(0.0, 0.0, -45.0 + 10.0 * k as f32),
            "FLOOR".to_owned(),
        );
    }
    let mut rng = Rng::new(0x5_0EE4);
    shots
        .into_iter()
        .enumerate()
        .map(|(i, (p, code))| {
            let sigma = 0.002 + 0.003 * rng.unit();
            let mut noise = || rng.gaussian().clamp(-2.5, 2.5) * sigma / 3f64.sqrt();
            let exact = georef.to_crs(p);
            SurveyPoint {
                id: format!("P{:04}", i + 1),
                position: crate::georef::Enh::new(
                    exact.e + noise(),
                    exact.n + noise(),
                    exact.h + noise(),
                ),
                code,
            }
        })
        .collect()
}

/// The faces that meet a wall face at its two ends (`u` low, `u` high).
fn neighbours(wall: &str, face: &str) -> (&'static str, &'static str) {
    match (wall, face) {
        ("wall_east", "IN") | ("wall_west", "IN") => ("GABLE_NORTH_IN", "GABLE_SOUTH_IN"),
        ("wall_east", _) | ("wall_west", _) => ("GABLE_NORTH_OUT", "GABLE_SOUTH_OUT"),
        (_, "IN") => ("WALL_WEST_IN", "WALL_EAST_IN"),
        _ => ("WALL_WEST_OUT", "WALL_EAST_OUT"),
    }
}

/// An opening's outline as a surveyor shoots it, in order: the foot of the left jamb (on the
/// sill, or the floor for a door), round the semicircular head from springing to springing
/// every 15° (7.5° on a head wider than 3 m, so no chord strays more than a centimetre from
/// the arch), down to the right jamb's foot. Jambs are straight: their ends are enough. The
/// sill (or the floor) closes it.
fn contour(o: &Opening) -> Vec<Vec2> {
    let steps = if o.half_width > 1.5 { 24 } else { 12 };
    let mut pts = vec![Vec2::new(o.center - o.half_width, o.sill)];
    for i in 0..=steps {
        let phi = PI * (1.0 - i as f32 / steps as f32);
        pts.push(Vec2::new(
            o.center + o.half_width * phi.cos(),
            o.spring + o.half_width * phi.sin(),
        ));
    }
    pts.push(Vec2::new(o.center + o.half_width, o.sill));
    pts
}
