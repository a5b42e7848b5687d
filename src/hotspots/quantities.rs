//! The quantities of the alternative a hotspot's card shows ([`cupola_core::restoration::quantities`]):
//! the area it fills where today has no fabric, the area it lays over today's fabric and by how
//! far, and the volume of fabric it adds and takes away. Computed in the background as soon as
//! the card shows an alternative, kept for the scene (a choice made again is answered at once),
//! and read on the card.
//!
//! The surfaces are those of [`super::deviation::alternative_surfaces`]: the hotspot's today
//! nodes are what the proposal takes away, every other surface that shows is today's fabric
//! that stays. Other hotspots count as they are shown when the run starts.

use super::HotspotStates;
use super::deviation::{Surfaces, alternative_surfaces};
use crate::scene::CurrentScene;
use crate::tasks::Run;
use bevy::prelude::*;
use cupola_core::geometry::Mesh as CoreMesh;
use cupola_core::progress::Progress;
use cupola_core::restoration::{Quantities, quantities};
use std::collections::BTreeMap;

/// The run and what is known, by `(hotspot, state)`.
#[derive(Resource, Default)]
pub struct ProposalQuantities {
    pub run: Run<Quantities>,
    pub known: BTreeMap<(usize, usize), Quantities>,
    /// Alternatives that could not be measured, and why (cancelled among them): not tried
    /// again until the card asks ([`ProposalQuantities::retry`]) or the scene changes.
    pub failed: BTreeMap<(usize, usize), String>,
    pending: Option<(usize, usize)>,
}

impl ProposalQuantities {
    /// The run's progress, and which alternative it is for.
    pub fn progress(&self) -> Option<((usize, usize), f32)> {
        let key = self.pending?;
        self.run.progress().map(|f| (key, f))
    }

    /// Measure `key` again, after a failure or a cancel.
    pub fn retry(&mut self, key: (usize, usize)) {
        self.failed.remove(&key);
    }
}

/// Starts the quantities of the alternative the open card shows, unless known or running; only
/// once every model is in place (today's fabric half loaded would give wrong figures, kept).
pub(super) fn start_quantities(
    scene: Option<Res<CurrentScene>>,
    status: Option<Res<crate::scene::SceneStatus>>,
    states: Res<HotspotStates>,
    mut runs: ResMut<ProposalQuantities>,
    surfaces: Surfaces,
) {
    let Some(scene) = scene else { return };
    if scene.is_changed() {
        runs.run.reset();
        runs.known.clear();
        runs.failed.clear();
        runs.pending = None;
    }
    if status.is_some_and(|s| !matches!(*s, crate::scene::SceneStatus::Ready { .. })) {
        return;
    }
    let Some(i) = states.open else { return };
    let state = states.choices.get(i).copied().unwrap_or(0);
    let key = (i, state);
    let Some(h) = scene.0.hotspots.get(i) else {
        return;
    };
    if state == 0
        || runs.known.contains_key(&key)
        || runs.failed.contains_key(&key)
        || runs.pending == Some(key)
    {
        return;
    }
    // Another card or state: the run for the old one gives way.
    let Ok(found) = alternative_surfaces(h, state, &surfaces) else {
        // Not loaded yet: asked again next frame.
        return;
    };
    let progress = Progress::default();
    let p = progress.clone();
    runs.run.start(progress, move || {
        let proposal: Vec<&CoreMesh> = found.proposal.iter().collect();
        let kept: Vec<&CoreMesh> = found.kept.iter().collect();
        let taken: Vec<&CoreMesh> = found.taken.iter().collect();
        quantities(&proposal, &kept, &taken, &p).ok_or_else(|| "cancelled".to_owned())
    });
    runs.pending = Some(key);
}

pub(super) fn finish_quantities(mut runs: ResMut<ProposalQuantities>) {
    let finished = runs.run.finish();
    let Some(key) = runs.pending else { return };
    match finished {
        Some(q) => {
            runs.known.insert(key, q);
            runs.pending = None;
        }
        None => {
            let why = match &runs.run.status {
                crate::tasks::RunStatus::Failed(e) => e.clone(),
                crate::tasks::RunStatus::Cancelled => "cancelled".to_owned(),
                _ => return,
            };
            runs.failed.insert(key, why);
            runs.pending = None;
        }
    }
}

crate::tasks::board_run!(ProposalQuantities, "Quantities of a proposal");
