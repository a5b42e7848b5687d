//! The deviation map of a hotspot's alternative: its surfaces coloured by their signed
//! distance to today's fabric ([`cupola_core::restoration::deviation`]), computed as a
//! background job with progress, shown as the [`LookLayer::DeviationMap`] look layer, its
//! figures and colour scale kept for the card.
//!
//! Today's fabric is every surface that shows when the hotspot shows today: the hotspot's own
//! today nodes and every other visible surface, less the nodes only its alternatives name.

use crate::look::{Look, LookLayer, LookRequest, original_mesh};
use crate::scene::CurrentScene;
use crate::tasks::Run;
use bevy::prelude::*;
use cupola_core::geometry::Bvh;
use cupola_core::geometry::Mesh as CoreMesh;
use cupola_core::progress::Progress;
use cupola_core::restoration::{DeviationMap, deviation_map};

/// Colour an alternative by its distance to today (`state` ≥ 1 of hotspot `hotspot`).
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct ShowDeviation {
    pub hotspot: usize,
    pub state: usize,
}

/// Take the deviation colours off (and stop a run).
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct HideDeviation;

/// The run and the map shown.
#[derive(Resource, Default)]
pub struct Deviations {
    pub run: Run<DeviationMap>,
    /// `(hotspot, state)` of the map shown, and the map.
    pub shown: Option<((usize, usize), DeviationMap)>,
    /// The run's alternative and the surfaces it colours.
    pending: Option<((usize, usize), Vec<Entity>)>,
}

impl Deviations {
    /// The run's progress, and which alternative it is for.
    pub fn progress(&self) -> Option<((usize, usize), f32)> {
        let (key, _) = self.pending.as_ref()?;
        self.run.progress().map(|f| (*key, f))
    }
}

/// The node a surface belongs to among `names`: itself or its nearest named ancestor.
fn node_of<'a>(
    e: Entity,
    names: &'a Query<&Name>,
    parents: &Query<&ChildOf>,
    wanted: &std::collections::BTreeSet<&str>,
) -> Option<&'a str> {
    let mut at = Some(e);
    while let Some(x) = at {
        if let Ok(n) = names.get(x)
            && wanted.contains(n.as_str())
        {
            return Some(n.as_str());
        }
        at = parents.get(x).ok().map(|p| p.parent());
    }
    None
}

/// The loaded surfaces of alternative `state` of hotspot `hotspot`, in world space: what it
/// proposes (and their entities), the fabric that stays, and the hotspot's today nodes, which
/// the proposal takes away.
pub(super) struct AlternativeSurfaces {
    pub proposal: Vec<CoreMesh>,
    pub entities: Vec<Entity>,
    pub kept: Vec<CoreMesh>,
    pub taken: Vec<CoreMesh>,
}

/// What [`alternative_surfaces`] reads: every surface with its look, place and visibility.
#[derive(bevy::ecs::system::SystemParam)]
pub(super) struct Surfaces<'w, 's> {
    meshes: Res<'w, Assets<Mesh>>,
    #[allow(clippy::type_complexity)]
    surfaces: Query<
        'w,
        's,
        (
            Entity,
            &'static Mesh3d,
            Option<&'static Look>,
            Option<&'static GlobalTransform>,
            Option<&'static InheritedVisibility>,
        ),
    >,
    names: Query<'w, 's, &'static Name>,
    parents: Query<'w, 's, &'static ChildOf>,
}

/// Today's fabric is every surface that shows, less the nodes only the hotspot's alternatives
/// name; the hotspot's today nodes count as today's whether shown or not. `Err` with the reason
/// when the alternative has no surface loaded (yet).
pub(super) fn alternative_surfaces(
    h: &cupola_core::restoration::Hotspot,
    state: usize,
    s: &Surfaces,
) -> Result<AlternativeSurfaces, String> {
    let Some(alt) = h.alternative(state) else {
        return Err("choose an alternative: today is not a proposal".to_owned());
    };
    let today_nodes: std::collections::BTreeSet<&str> =
        h.today.iter().map(String::as_str).collect();
    let proposal: std::collections::BTreeSet<&str> = alt
        .nodes
        .iter()
        .map(String::as_str)
        .filter(|n| !today_nodes.contains(n))
        .collect();
    let named = h.nodes();
    let mut out = AlternativeSurfaces {
        proposal: Vec::new(),
        entities: Vec::new(),
        kept: Vec::new(),
        taken: Vec::new(),
    };
    // Sorted first, converted after: a proposal not loaded yet costs no copy of the scene.
    let mut sorted = Vec::new();
    for (e, _, _, _, visible) in &s.surfaces {
        let visible = visible.is_none_or(|v| v.get());
        match node_of(e, &s.names, &s.parents, &named) {
            Some(n) if proposal.contains(n) => sorted.push((e, 0)),
            Some(n) if today_nodes.contains(n) => sorted.push((e, 2)),
            None if visible => sorted.push((e, 1)),
            _ => {}
        }
    }
    if !sorted.iter().any(|(_, k)| *k == 0) {
        return Err(format!("`{}` has no surface loaded", alt.name));
    }
    for (e, kind) in sorted {
        let Ok((_, mesh, look, transform, _)) = s.surfaces.get(e) else {
            continue;
        };
        let Some(core) = s
            .meshes
            .get(original_mesh(mesh, look))
            .and_then(crate::scene::core_mesh)
        else {
            continue;
        };
        let world = match transform {
            Some(t) => core.transformed(&t.to_matrix()),
            None => core,
        };
        match kind {
            0 => {
                out.proposal.push(world);
                out.entities.push(e);
            }
            1 => out.kept.push(world),
            _ => out.taken.push(world),
        }
    }
    if out.proposal.is_empty() {
        return Err(format!("`{}` has no surface loaded", alt.name));
    }
    Ok(out)
}

pub(super) fn start_deviation(
    mut requests: MessageReader<ShowDeviation>,
    mut hide: MessageReader<HideDeviation>,
    scene: Option<Res<CurrentScene>>,
    mut runs: ResMut<Deviations>,
    surfaces: Surfaces,
    mut looks: MessageWriter<LookRequest>,
) {
    if hide.read().last().is_some() {
        runs.run.reset();
        runs.pending = None;
        runs.shown = None;
        looks.write(LookRequest::clear_layer(LookLayer::DeviationMap));
    }
    let Some(&ShowDeviation { hotspot, state }) = requests.read().last() else {
        return;
    };
    let Some(scene) = scene else { return };
    let Some(h) = scene.0.hotspots.get(hotspot) else {
        return;
    };
    let found = match alternative_surfaces(h, state, &surfaces) {
        Ok(found) => found,
        Err(e) => {
            runs.run.fail(e);
            return;
        }
    };
    let AlternativeSurfaces {
        proposal,
        entities,
        mut kept,
        taken,
    } = found;
    kept.extend(taken);
    let progress = Progress::default();
    let p = progress.clone();
    runs.run.start(progress, move || {
        let refs: Vec<&CoreMesh> = kept.iter().collect();
        let bvh = Bvh::build(&refs);
        deviation_map(&proposal, &bvh, &p).ok_or_else(|| "cancelled".to_owned())
    });
    runs.pending = Some(((hotspot, state), entities));
}

pub(super) fn finish_deviation(
    mut runs: ResMut<Deviations>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut materials: ResMut<Assets<StandardMaterial>>,
    surfaces: Query<(&Mesh3d, Option<&Look>)>,
    mut looks: MessageWriter<LookRequest>,
) {
    // A run that ended without a map leaves `pending` to the next start, which replaces it.
    let Some(map) = runs.run.finish() else {
        return;
    };
    let Some((key, entities)) = runs.pending.take() else {
        return;
    };
    looks.write(LookRequest::clear_layer(LookLayer::DeviationMap));
    let unlit = materials.add(StandardMaterial {
        base_color: Color::WHITE,
        unlit: true,
        ..default()
    });
    for (e, d) in entities.iter().zip(&map.per_vertex) {
        let Ok((mesh, look)) = surfaces.get(*e) else {
            continue;
        };
        let Some(original) = meshes.get(original_mesh(mesh, look)) else {
            continue;
        };
        let colours: Vec<[f32; 4]> = d
            .iter()
            .map(|v| cupola_core::raster::rgba(map.scale.colour(*v as f64)))
            .collect();
        let mut coloured = original.clone();
        coloured.insert_attribute(Mesh::ATTRIBUTE_COLOR, colours);
        let coloured = meshes.add(coloured);
        looks.write(LookRequest::set(
            *e,
            LookLayer::DeviationMap,
            Some(coloured),
            unlit.clone(),
        ));
    }
    runs.shown = Some((key, map));
}

crate::tasks::board_run!(Deviations, "Deviation map");
