//! A model's own lightmap coordinates (`TEXCOORD_1`), checked before anything is baked on
//! them, and the lightmap layout that follows.
//!
//! Models made elsewhere for baked light bring UV1 in one of two ways: one atlas for the
//! whole model (every chart in its own place, as Cupola's generator and most exporters
//! write), or one lightmap image per object, each object's UV1 spanning the whole square
//! (Bevy's lightmap example, Unity and Godot exports). Baked as one atlas, the second kind
//! puts every object on the same texels, each holding whichever object was drawn last. So
//! [`uv1_overlaps`] rasterises the charts at the lightmap's resolution and finds the texels
//! whose centre two triangles hold, and [`layout_of`] decides:
//! - no texel shared: one atlas ([`LightmapLayout::Atlas`]), as before;
//! - texels shared only between meshes: each node's mesh gets a lightmap of its own
//!   ([`LightmapLayout::PerMesh`]), square, sized from its surface at the scene's texels
//!   per metre, in a file named after its node and glTF mesh ([`mesh_lightmap_path`]); its
//!   primitives share it, as Bevy's example has them, unless their charts lie on each
//!   other too (then each primitive has one, named after it);
//! - texels shared within a mesh (charts laid over each other, mirrored or tiled UV1): the
//!   model is unwrapped as one that brings no UV1 ([`LightmapLayout::Unwrap`], with the
//!   meshes named so the user is told).
//!
//! The check reads every triangle once, so [`cached_layout`] keeps its answer beside the
//! lightmaps (`<model>.layout`, keyed like the unwrap), for the walkthrough to find the
//! per-mesh lightmaps again without reading the model twice.
//!
//! Limits: a texel is shared when two triangles hold its centre (a centre on an edge belongs
//! to one side only, by a fill rule); charts that only touch, or overlap between centres,
//! are not an overlap. The
//! check runs at most at [`CHECK_SIDE`] texels a side.

use super::texels::atlas_metres;
use crate::geometry::mesh::Mesh;
use crate::io::gltf::Primitive;
use glam::{Mat4, Vec2};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The largest side the overlap check rasterises at.
pub const CHECK_SIDE: u32 = 2048;

/// A primitive of a model, as both the bake and the walkthrough name it: its node's entity
/// name ([`Primitive::entity_name`]), its glTF mesh and its index in that mesh.
pub type PrimitiveKey = (String, usize, usize);

/// The key of primitive `p`.
pub fn primitive_key(p: &Primitive) -> PrimitiveKey {
    (p.entity_name(), p.mesh_index, p.primitive)
}

/// What a lightmap of its own belongs to: a node's mesh (all its primitives, whose charts
/// share no texel among themselves), or one primitive of it (where they do).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct LightmapOwner {
    /// The node's entity name ([`Primitive::entity_name`]).
    pub node: String,
    /// The node's glTF mesh.
    pub mesh: usize,
    /// The primitive, when the mesh's primitives have a lightmap each.
    pub primitive: Option<usize>,
}

impl LightmapOwner {
    /// Whether the primitive `key` is lit by this lightmap.
    pub fn holds(&self, key: &PrimitiveKey) -> bool {
        self.node == key.0 && self.mesh == key.1 && self.primitive.is_none_or(|p| p == key.2)
    }

    /// How the user knows it: the node, and the primitive where it has one of its own.
    pub fn describe(&self) -> String {
        match self.primitive {
            None => format!("node `{}` (mesh {})", self.node, self.mesh),
            Some(p) => format!("node `{}` (mesh {}, primitive {p})", self.node, self.mesh),
        }
    }
}

/// Texels whose centre two triangles' UV1 hold.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Uv1Overlaps {
    /// For each mesh, texels its own triangles hold twice.
    pub within: Vec<usize>,
    /// Pairs of meshes `(a, b)`, `a < b`, and the texels both hold.
    pub between: Vec<((usize, usize), usize)>,
    /// For each mesh, texels it holds.
    pub covered: Vec<usize>,
}

impl Uv1Overlaps {
    /// The meshes whose own charts overlap.
    pub fn self_overlapping(&self) -> Vec<usize> {
        (0..self.within.len())
            .filter(|&i| self.within[i] > 0)
            .collect()
    }
}

/// The texels of a `side` × `side` lightmap that the UV1 of `meshes` hold more than once,
/// within a mesh or between two. Meshes without UV1 hold none.
///
/// Each texel remembers the last mesh that held it, so a texel held by three meshes counts
/// for the two pairs met in order; `between` is a lower bound on the pairs sharing a texel,
/// exact for two.
pub fn uv1_overlaps(meshes: &[&Mesh], side: u32) -> Uv1Overlaps {
    let n = side as usize;
    let size = Vec2::splat(side as f32);
    // 0: no mesh yet; else the last mesh to hold it, plus one.
    let mut holder = vec![0u32; n * n];
    let mut out = Uv1Overlaps {
        within: vec![0; meshes.len()],
        between: Vec::new(),
        covered: vec![0; meshes.len()],
    };
    let mut pairs = std::collections::BTreeMap::<(usize, usize), usize>::new();
    for (mi, m) in meshes.iter().enumerate() {
        if m.uv1.len() != m.positions.len() {
            continue;
        }
        let me = mi as u32 + 1;
        for t in m.indices.chunks_exact(3) {
            let uv = [t[0], t[1], t[2]].map(|i| m.uv1[i as usize] * size);
            if !uv.iter().all(|u| u.is_finite()) {
                continue;
            }
            let det = (uv[1] - uv[0]).perp_dot(uv[2] - uv[0]);
            if det.abs() < 1e-12 {
                continue;
            }
            let lo = uv[0].min(uv[1]).min(uv[2]).floor().max(Vec2::ZERO);
            let hi = uv[0].max(uv[1]).max(uv[2]).ceil().min(size);
            for y in lo.y as usize..hi.y as usize {
                for x in lo.x as usize..hi.x as usize {
                    let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                    if !holds(uv, det.signum(), c) {
                        continue;
                    }
                    let slot = &mut holder[y * n + x];
                    match *slot {
                        0 => out.covered[mi] += 1,
                        h if h == me => out.within[mi] += 1,
                        h => {
                            out.covered[mi] += 1;
                            *pairs.entry(((h - 1) as usize, mi)).or_default() += 1;
                        }
                    }
                    *slot = me;
                }
            }
        }
    }
    out.between = pairs.into_iter().collect();
    out
}

/// Whether triangle `t` (its orientation `sign`) holds point `c`: inside, or on an edge that
/// the fill rule gives it. Of two triangles sharing an edge, exactly one holds a point on it
/// (the edge functions of the shared edge are exact negatives of each other), so a shared
/// edge is never a shared texel.
fn holds(t: [Vec2; 3], sign: f32, c: Vec2) -> bool {
    (0..3).all(|i| {
        let (a, b) = (t[(i + 1) % 3], t[(i + 2) % 3]);
        let w = (a - c).perp_dot(b - c) * sign;
        // On the edge: held when the edge, oriented as the triangle turns, runs up the v
        // axis, or along it to +u (its reverse then runs the other way).
        let d = (b - a) * sign;
        w > 0.0 || (w == 0.0 && (d.y > 0.0 || (d.y == 0.0 && d.x > 0.0)))
    })
}

/// How a model is lightmapped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LightmapLayout {
    /// Its own UV1, every mesh on one atlas of this width and height.
    Atlas { size: (u32, u32) },
    /// Its own UV1, each mesh on a lightmap of its own, of this size (a mesh's primitives
    /// share it unless their charts overlap each other: then each has one), in the order of
    /// their first primitive in [`crate::io::gltf::read_primitives`].
    PerMesh {
        sizes: Vec<(LightmapOwner, (u32, u32))>,
    },
    /// Unwrapped by Cupola ([`super::unwrap`]): the model brings no UV1 on some primitive,
    /// or (then `overlapping` names them) its meshes' charts overlap themselves.
    Unwrap { overlapping: Vec<String> },
}

impl LightmapLayout {
    /// What the user should be told about it, if anything.
    pub fn warning(&self) -> Option<String> {
        match self {
            LightmapLayout::Unwrap { overlapping } if !overlapping.is_empty() => Some(format!(
                "the lightmap coordinates (TEXCOORD_1) of {} overlap themselves, so texels would be shared: the model is unwrapped afresh",
                names(overlapping)
            )),
            _ => None,
        }
    }

    /// Whether the model's own UV1 is kept (in an atlas or per mesh).
    pub fn keeps_own_uv1(&self) -> bool {
        !matches!(self, LightmapLayout::Unwrap { .. })
    }

    /// Whether the model is unwrapped as if it brought no UV1, its own charts set aside
    /// because they overlap themselves.
    pub fn sets_aside_own_uv1(&self) -> bool {
        matches!(self, LightmapLayout::Unwrap { overlapping } if !overlapping.is_empty())
    }
}

/// `a`, `a and b`, `a, b and 3 more`.
fn names(list: &[String]) -> String {
    let quoted: Vec<String> = list.iter().map(|n| format!("`{n}`")).collect();
    match quoted.len() {
        0 => String::new(),
        1 => quoted[0].clone(),
        2 | 3 => format!(
            "{} and {}",
            quoted[..quoted.len() - 1].join(", "),
            quoted[quoted.len() - 1]
        ),
        n => format!("{} and {} more", quoted[..2].join(", "), n - 2),
    }
}

/// The layout of a model of primitives `prims`, placed in the scene by `placed`, at
/// `texels_per_metre`: see the module's doc. Fails when its UV1 covers no area.
pub fn layout_of(
    prims: &[Primitive],
    placed: &Mat4,
    texels_per_metre: f64,
) -> Result<LightmapLayout, String> {
    if !super::unwrap::brings_uv1(prims) {
        return Ok(LightmapLayout::Unwrap {
            overlapping: Vec::new(),
        });
    }
    let meshes: Vec<Mesh> = prims
        .iter()
        .map(|p| p.mesh.transformed(&(*placed * p.world)))
        .collect();
    let refs: Vec<&Mesh> = meshes.iter().collect();
    let metres = atlas_metres(&refs)
        .ok_or_else(|| "its lightmap coordinates (TEXCOORD_1) cover no area".to_owned())?;
    let side = super::atlas::lightmap_side(metres, texels_per_metre);
    let overlaps = uv1_overlaps(&refs, side.min(CHECK_SIDE));
    let within = overlaps.self_overlapping();
    if !within.is_empty() {
        return Ok(LightmapLayout::Unwrap {
            overlapping: within.iter().map(|&i| prim_name(&prims[i])).collect(),
        });
    }
    if overlaps.between.is_empty() {
        return Ok(LightmapLayout::Atlas { size: (side, side) });
    }
    let sizes = lightmap_owners(prims, &overlaps)
        .into_iter()
        .map(|(owner, members)| {
            let on: Vec<&Mesh> = members.iter().map(|&i| &meshes[i]).collect();
            // A mesh whose UV1 covers no area gets the smallest lightmap (and no texels).
            let side = atlas_metres(&on).map_or(16, |metres| {
                super::atlas::lightmap_side(metres, texels_per_metre)
            });
            (owner, (side, side))
        })
        .collect();
    Ok(LightmapLayout::PerMesh { sizes })
}

/// The lightmaps of a model whose meshes' charts lie on each other, and the primitives each
/// lights: one per node's mesh, or one per primitive of a node whose primitives' charts
/// overlap each other; in the order of their first primitive.
pub fn lightmap_owners(
    prims: &[Primitive],
    overlaps: &Uv1Overlaps,
) -> Vec<(LightmapOwner, Vec<usize>)> {
    let split: std::collections::HashSet<usize> = overlaps
        .between
        .iter()
        .filter(|((a, b), _)| prims[*a].node_index == prims[*b].node_index)
        .map(|((a, _), _)| prims[*a].node_index)
        .collect();
    let mut out: Vec<(LightmapOwner, Vec<usize>)> = Vec::new();
    let mut of_node = std::collections::HashMap::<usize, usize>::new();
    for (i, p) in prims.iter().enumerate() {
        let owner = LightmapOwner {
            node: p.entity_name(),
            mesh: p.mesh_index,
            primitive: split.contains(&p.node_index).then_some(p.primitive),
        };
        if owner.primitive.is_none()
            && let Some(&k) = of_node.get(&p.node_index)
        {
            out[k].1.push(i);
            continue;
        }
        of_node.insert(p.node_index, out.len());
        out.push((owner, vec![i]));
    }
    out
}

/// A primitive as the user knows it: its node, and which primitive when its mesh has several.
fn prim_name(p: &Primitive) -> String {
    if p.primitive == 0 {
        p.entity_name()
    } else {
        format!("{} (primitive {})", p.entity_name(), p.primitive)
    }
}

/// The lightmap of one mesh beside its model's: `<model>.<node>.<mesh>.hdr` (or
/// `<model>.<node>.<mesh>-<primitive>.hdr` for a primitive's own) next to `<model>.hdr`, the
/// node's name kept to letters, digits, `-` and `_`.
pub fn mesh_lightmap_path(model_lightmap: &Path, owner: &LightmapOwner) -> PathBuf {
    let stem = model_lightmap
        .file_stem()
        .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned());
    let node: String = owner
        .node
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let part = match owner.primitive {
        None => format!("{}", owner.mesh),
        Some(p) => format!("{}-{p}", owner.mesh),
    };
    model_lightmap.with_file_name(format!("{stem}.{node}.{part}.hdr"))
}

/// The file beside a model's lightmaps that keeps its layout.
pub fn layout_cache_path(lightmap_folder: &Path, model: &Path) -> PathBuf {
    lightmap_folder.join(format!("{}.layout", super::presets::model_stem(model)))
}

#[derive(Serialize, Deserialize)]
struct CachedLayout {
    key: u64,
    layout: LightmapLayout,
}

/// [`layout_of`] of model file `model` (whose bytes are `bytes`), read from the cache in
/// `lightmap_folder` when it holds this model's at this scale and density, else made and
/// written there (a cache that cannot be written is only slower next time). `prims` parses
/// the model, and is called only when the cache misses.
pub fn cached_layout(
    model: &Path,
    bytes: &[u8],
    prims: impl FnOnce() -> Result<Vec<Primitive>, String>,
    placed: &Mat4,
    texels_per_metre: f64,
    lightmap_folder: &Path,
) -> Result<LightmapLayout, String> {
    let mut transform = Vec::new();
    for v in placed.to_cols_array() {
        transform.extend_from_slice(&v.to_le_bytes());
    }
    transform.extend_from_slice(b"cupola layout 1");
    transform.extend_from_slice(bytes);
    let key = super::unwrap::unwrap_key(&transform, 1.0, texels_per_metre);
    let cache = layout_cache_path(lightmap_folder, model);
    if let Some(hit) = std::fs::read_to_string(&cache)
        .ok()
        .and_then(|s| ron::from_str::<CachedLayout>(&s).ok())
        .filter(|c| c.key == key)
    {
        return Ok(hit.layout);
    }
    let layout = layout_of(&prims()?, placed, texels_per_metre)?;
    let text = ron::ser::to_string(&CachedLayout {
        key,
        layout: layout.clone(),
    });
    if let Ok(text) = text {
        let _ = crate::io::atomic::write_atomic(&cache, text.as_bytes());
    }
    Ok(layout)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A unit quad in the plane z = 0 at `x`, its UV1 the square `uv` (corner, side).
    fn quad(x: f32, uv: (Vec2, f32)) -> Mesh {
        let (o, s) = uv;
        Mesh {
            positions: vec![
                Vec3::new(x, 0.0, 0.0),
                Vec3::new(x + 1.0, 0.0, 0.0),
                Vec3::new(x + 1.0, 1.0, 0.0),
                Vec3::new(x, 1.0, 0.0),
            ],
            normals: vec![Vec3::Z; 4],
            uv0: vec![],
            uv1: vec![o, o + Vec2::X * s, o + Vec2::splat(s), o + Vec2::Y * s],
            indices: vec![0, 1, 2, 0, 2, 3],
        }
    }

    #[test]
    fn charts_side_by_side_share_no_texel_and_charts_on_top_of_each_other_do() {
        let left = quad(0.0, (Vec2::ZERO, 0.5));
        let right = quad(1.0, (Vec2::new(0.5, 0.0), 0.5));
        let o = uv1_overlaps(&[&left, &right], 64);
        // Two triangles share each quad's diagonal, two quads an edge: nothing held twice,
        // every texel once.
        assert_eq!(o.within, [0, 0]);
        assert!(o.between.is_empty(), "{:?}", o.between);
        assert_eq!(o.covered, [32 * 32, 32 * 32]);
        // Both on the whole square: every texel held twice, counted once.
        let (a, b) = (quad(0.0, (Vec2::ZERO, 1.0)), quad(1.0, (Vec2::ZERO, 1.0)));
        let o = uv1_overlaps(&[&a, &b], 64);
        assert_eq!(o.between, [((0, 1), 64 * 64)]);
        // One mesh laying its two quads on one chart.
        let mut folded = quad(0.0, (Vec2::ZERO, 0.5));
        folded.append(&quad(1.0, (Vec2::splat(0.25), 0.5)));
        let o = uv1_overlaps(&[&folded, &right], 64);
        assert_eq!(o.within, [16 * 16, 0]);
        assert_eq!(o.self_overlapping(), [0]);
        // `right` covers [0.5, 1] × [0, 0.5]; `folded`'s second quad reaches into it.
        assert_eq!(o.between, [((0, 1), 16 * 16)]);
    }

    #[test]
    fn a_node_s_primitives_share_its_lightmap_unless_their_charts_overlap_each_other() {
        let prim = |node: &str, node_index: usize, primitive: usize, mesh: Mesh| Primitive {
            node: node.into(),
            node_index,
            mesh_index: node_index,
            primitive,
            mesh,
            world: Mat4::IDENTITY,
            material: None,
        };
        // The walls: three primitives (a material each) side by side on one square; the
        // boxes: two primitives laid on each other; everything over the whole square.
        let prims = [
            prim("walls", 0, 0, quad(0.0, (Vec2::ZERO, 0.5))),
            prim("walls", 0, 1, quad(1.0, (Vec2::new(0.5, 0.0), 0.5))),
            prim("walls", 0, 2, quad(2.0, (Vec2::new(0.0, 0.5), 0.5))),
            prim("boxes", 1, 0, quad(3.0, (Vec2::ZERO, 1.0))),
            prim("boxes", 1, 1, quad(4.0, (Vec2::ZERO, 1.0))),
        ];
        let meshes: Vec<&Mesh> = prims.iter().map(|p| &p.mesh).collect();
        let owners = lightmap_owners(&prims, &uv1_overlaps(&meshes, 32));
        let got: Vec<(Option<usize>, Vec<usize>)> = owners
            .iter()
            .map(|(o, members)| (o.primitive, members.clone()))
            .collect();
        assert_eq!(
            got,
            [
                (None, vec![0, 1, 2]),
                (Some(0), vec![3]),
                (Some(1), vec![4])
            ]
        );
        assert_eq!(owners[0].0.node, "walls");
        // Placed at 8 texels a metre: the walls' lightmap from their three square metres.
        let LightmapLayout::PerMesh { sizes } = layout_of(&prims, &Mat4::IDENTITY, 8.0).unwrap()
        else {
            panic!("one lightmap per mesh")
        };
        // Each wall is 1 m² on a quarter of the square: the square is 2 m, 16 texels.
        assert_eq!(sizes[0], (owners[0].0.clone(), (16, 16)));
        assert_eq!(sizes.len(), 3);
    }

    #[test]
    fn mesh_lightmaps_are_named_after_node_mesh_and_primitive() {
        let mut owner = LightmapOwner {
            node: "Left wall/2".into(),
            mesh: 3,
            primitive: None,
        };
        let at = |o: &LightmapOwner| mesh_lightmap_path(Path::new("lightmaps/noon/Box.hdr"), o);
        assert_eq!(
            at(&owner),
            Path::new("lightmaps/noon/Box.Left_wall_2.3.hdr")
        );
        assert!(owner.holds(&("Left wall/2".into(), 3, 1)));
        owner.primitive = Some(1);
        assert_eq!(
            at(&owner),
            Path::new("lightmaps/noon/Box.Left_wall_2.3-1.hdr")
        );
        assert!(!owner.holds(&("Left wall/2".into(), 3, 0)));
    }
}
