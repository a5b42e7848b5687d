//! How far a proposed restoration departs from today's fabric: the signed distance from each
//! vertex of the proposal to the nearest point of today's triangles (found through the core
//! [`Bvh`]), positive on the side today's surface faces, and the figures a card shows.
//!
//! The figures weight each triangle by its area: the mean is of |d| over the proposal's
//! surface; the area changed is that of the triangles whose vertices lie, on average, more
//! than [`CHANGED_M`] from today's surface. Farther than [`SEARCH_M`] counts as that far (a
//! crown rebuilt over a gap has nothing of today's within reach above the floor).

use crate::geometry::bvh::Bvh;
use crate::geometry::mesh::Mesh;
use crate::progress::Progress;
use crate::raster::colour::ColourScale;
use rayon::prelude::*;

/// A departure larger than this counts as changed: the order of a survey's accuracy.
pub const CHANGED_M: f64 = 0.01;
/// How far today's surface is looked for.
pub const SEARCH_M: f32 = 50.0;

/// The card's figures, metres and square metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeviationFigures {
    pub max_m: f64,
    pub mean_m: f64,
    pub area_m2: f64,
    pub changed_m2: f64,
}

impl DeviationFigures {
    /// The figures in words, for a card or a report: "by up to 1.5 cm, 1.5 cm on average;
    /// 4.6 of 4.6 m² changed by more than 1 cm".
    pub fn summary(&self) -> String {
        format!(
            "by up to {:.1} cm, {:.1} cm on average; {:.1} of {:.1} m² changed by more than {:.0} cm",
            self.max_m * 100.0,
            self.mean_m * 100.0,
            self.changed_m2,
            self.area_m2,
            CHANGED_M * 100.0
        )
    }
}

/// Signed distances of every vertex of every proposal mesh, their figures and a colour scale.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviationMap {
    pub per_vertex: Vec<Vec<f32>>,
    pub figures: DeviationFigures,
    pub scale: ColourScale,
}

/// The deviation of `proposal` (meshes in the frame of `today`) from `today`; `None` when
/// cancelled.
pub fn deviation_map(proposal: &[Mesh], today: &Bvh, progress: &Progress) -> Option<DeviationMap> {
    let total: usize = proposal
        .iter()
        .map(|m| m.positions.len())
        .sum::<usize>()
        .max(1);
    let mut done = 0usize;
    let mut per_vertex = Vec::with_capacity(proposal.len());
    for m in proposal {
        if progress.is_cancelled() {
            return None;
        }
        let d: Vec<f32> = m
            .positions
            .par_iter()
            .map(|&p| match today.closest_point(p, SEARCH_M) {
                Some(n) => {
                    let side = (p - n.point).dot(n.normal);
                    if side < 0.0 { -n.distance } else { n.distance }
                }
                None => SEARCH_M,
            })
            .collect();
        done += m.positions.len();
        progress.set(done as f32 / total as f32);
        per_vertex.push(d);
    }
    let (mut area, mut sum, mut changed, mut max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut values = Vec::new();
    let mut weights = Vec::new();
    for (m, d) in proposal.iter().zip(&per_vertex) {
        for t in 0..m.triangle_count() {
            let [a, b, c] = m.triangle(t);
            let w = 0.5 * (b - a).cross(c - a).length() as f64;
            let ids = [0, 1, 2].map(|k| m.indices[3 * t + k] as usize);
            let mean = ids.iter().map(|&i| d[i].abs() as f64).sum::<f64>() / 3.0;
            area += w;
            sum += w * mean;
            if mean > CHANGED_M {
                changed += w;
            }
            for &i in &ids {
                values.push(d[i] as f64);
                weights.push(w / 3.0);
            }
        }
        max = d.iter().fold(max, |acc, v| acc.max(v.abs() as f64));
    }
    Some(DeviationMap {
        per_vertex,
        figures: DeviationFigures {
            max_m: max,
            mean_m: if area > 0.0 { sum / area } else { 0.0 },
            area_m2: area,
            changed_m2: changed,
        },
        scale: ColourScale::for_values(&values, &weights),
    })
}

/// Every mesh of the scene's models, named by its node and placed as the scene places its
/// model: read once, then given to [`scene_deviation`] for each alternative.
pub fn placed_meshes(
    scene: &crate::scene::SceneDef,
) -> Result<Vec<crate::io::gltf::NamedMesh>, String> {
    let mut out = Vec::new();
    for m in scene.surface_models() {
        out.extend(scene.placed_model(m)?);
    }
    Ok(out)
}

/// The scene's [`placed_meshes`] as they show with every hotspot today, or with hotspot
/// `state.0` in its state `state.1` (0 is today): what a drawing of that state draws.
pub fn shown_meshes<'a>(
    scene: &crate::scene::SceneDef,
    meshes: &'a [crate::io::gltf::NamedMesh],
    state: Option<(usize, usize)>,
) -> Vec<&'a crate::io::gltf::NamedMesh> {
    let hidden = scene.hidden_at_start();
    let chosen = state.and_then(|(h, s)| Some(scene.hotspots.get(h)?.visibility(s)));
    meshes
        .iter()
        .filter(
            |m| match chosen.as_ref().and_then(|v| v.get(m.name.as_str())) {
                Some(shown) => shown.is_some(),
                None => !hidden.contains(&m.name),
            },
        )
        .collect()
}

/// An alternative's surfaces among the scene's [`placed_meshes`]: what it proposes, today's
/// fabric that stays, and the hotspot's today nodes, which the proposal takes away (even where
/// an alternative shows them for reference).
pub struct AlternativeSurfaces<'a> {
    pub proposal: Vec<&'a Mesh>,
    pub kept: Vec<&'a Mesh>,
    pub taken: Vec<&'a Mesh>,
}

/// The surfaces of alternative `state` (≥ 1) of hotspot `hotspot`: today's fabric is every
/// node shown at start, the hotspot's today nodes included, less the nodes only the
/// alternative names.
pub fn alternative_surfaces<'a>(
    scene: &crate::scene::SceneDef,
    meshes: &'a [crate::io::gltf::NamedMesh],
    hotspot: usize,
    state: usize,
) -> Result<AlternativeSurfaces<'a>, String> {
    let h = scene
        .hotspots
        .get(hotspot)
        .ok_or_else(|| format!("the scene has no hotspot {hotspot}"))?;
    let alt = h
        .alternative(state)
        .ok_or_else(|| format!("hotspot `{}` has no alternative {state}", h.id))?;
    let hidden = scene.hidden_at_start();
    let is_today = |n: &str| h.today.iter().any(|t| t == n);
    let mut out = AlternativeSurfaces {
        proposal: Vec::new(),
        kept: Vec::new(),
        taken: Vec::new(),
    };
    for named in meshes {
        if is_today(&named.name) {
            out.taken.push(&named.mesh);
        } else if alt.nodes.contains(&named.name) {
            out.proposal.push(&named.mesh);
        } else if !hidden.contains(&named.name) {
            out.kept.push(&named.mesh);
        }
    }
    if out.proposal.is_empty() {
        return Err(format!(
            "`{}` of hotspot `{}` has no surface",
            alt.name, h.id
        ));
    }
    Ok(out)
}

/// The deviation of alternative `state` (≥ 1) of hotspot `hotspot` among the scene's
/// [`placed_meshes`]: what `cupola report` colours each alternative by.
pub fn scene_deviation(
    scene: &crate::scene::SceneDef,
    meshes: &[crate::io::gltf::NamedMesh],
    hotspot: usize,
    state: usize,
) -> Result<DeviationMap, String> {
    let s = alternative_surfaces(scene, meshes, hotspot, state)?;
    let today: Vec<&Mesh> = s.kept.iter().chain(&s.taken).copied().collect();
    let proposal: Vec<Mesh> = s.proposal.into_iter().cloned().collect();
    deviation_map(&proposal, &Bvh::build(&today), &Progress::default())
        .ok_or_else(|| "cancelled".to_owned())
}

/// The [`Quantities`](super::quantities::Quantities) of alternative `state` (≥ 1) of hotspot
/// `hotspot`: what the report and `cupola hotspots` give for each alternative.
pub fn scene_quantities(
    scene: &crate::scene::SceneDef,
    meshes: &[crate::io::gltf::NamedMesh],
    hotspot: usize,
    state: usize,
) -> Result<super::quantities::Quantities, String> {
    let s = alternative_surfaces(scene, meshes, hotspot, state)?;
    super::quantities::quantities(&s.proposal, &s.kept, &s.taken, &Progress::default())
        .ok_or_else(|| "cancelled".to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn square(z: f32, flip: bool) -> Mesh {
        Mesh {
            positions: vec![
                Vec3::new(0.0, 0.0, z),
                Vec3::new(2.0, 0.0, z),
                Vec3::new(2.0, 2.0, z),
                Vec3::new(0.0, 2.0, z),
            ],
            indices: if flip {
                vec![0, 2, 1, 0, 3, 2]
            } else {
                vec![0, 1, 2, 0, 2, 3]
            },
            ..Default::default()
        }
    }

    #[test]
    fn a_proposal_in_front_of_today_reads_its_offset_with_the_sign_of_the_side() {
        // Today faces +z (counter-clockwise seen from +z).
        let today = Bvh::build(&[&square(0.0, false)]);
        let map = deviation_map(&[square(0.03, false)], &today, &Progress::default()).unwrap();
        assert!(map.per_vertex[0].iter().all(|d| (d - 0.03).abs() < 1e-6));
        assert!((map.figures.max_m - 0.03).abs() < 1e-6);
        assert!((map.figures.mean_m - 0.03).abs() < 1e-6);
        assert!((map.figures.changed_m2 - 4.0).abs() < 1e-6);
        let behind = deviation_map(&[square(-0.005, false)], &today, &Progress::default()).unwrap();
        assert!(
            behind.per_vertex[0]
                .iter()
                .all(|d| (d + 0.005).abs() < 1e-6)
        );
        assert_eq!(behind.figures.changed_m2, 0.0);
        let p = Progress::default();
        p.cancel();
        assert!(deviation_map(&[square(1.0, false)], &today, &p).is_none());
    }
}
