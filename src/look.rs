//! The look plugin: the one owner of how a surface looks.
//!
//! Several features recolour surfaces: lightmaps, hotspot highlights, the survey density
//! view, deviation maps and the dome's false-colour overlays. None of them touches a
//! mesh entity's `Mesh3d` or material, nor another feature's components: each asks this
//! plugin with a [`LookRequest`], naming itself as the [`LookLayer`] asking. The plugin keeps
//! every surface's original mesh and material in [`Look`] the first time anyone asks, and
//! shows on each surface the override of the highest layer that has one, or the original
//! when none has. Clearing a layer's override shows the next one down, so features can be
//! turned on and off in any order and a surface always ends with its own look.
//!
//! Usage: `looks.write(LookRequest::set(entity, LookLayer::Density, mesh, material))`, then
//! `LookRequest::clear(entity, LookLayer::Density)` or `LookRequest::clear_layer(..)` for all
//! surfaces. Read [`Look::original_mesh`] (or [`original_mesh`]) to compute an override
//! from the surface's own geometry whatever shows now. Requests take effect in
//! [`LookSystems`] in `PostUpdate`, the same frame.
//!
//! Limits: overrides replace the whole mesh and material of one entity (a `StandardMaterial`);
//! blending two layers is for a layer to do itself.

use bevy::prelude::*;

pub struct LookPlugin;

impl Plugin for LookPlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<LookRequest>()
            .add_systems(PostUpdate, apply_look_requests.in_set(LookSystems));
    }
}

/// The system set that applies [`LookRequest`]s.
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct LookSystems;

/// Who asks for a look, in the order they win: a higher layer shows over a lower one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LookLayer {
    /// Baked light (lowest: a view over it replaces it for as long as it shows).
    Lightmap,
    /// Hotspot alternatives drawn highlighted (red).
    HotspotHighlight,
    /// Colours by survey points per m².
    Density,
    /// A surface's signed distance from its best-fit plane or cylinder.
    LeanMap,
    /// Signed distance of a restoration to today's surface.
    DeviationMap,
    /// Curvature and zones on the dome (highest: the analysis is why the dome is looked at).
    DomeOverlay,
}

/// A replacement look: a mesh (`None`: the original mesh) and a material.
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub mesh: Option<Handle<Mesh>>,
    pub material: Handle<StandardMaterial>,
}

/// A feature's request to change a surface's look, applied in [`LookSystems`].
#[derive(Message, Clone, Debug)]
pub enum LookRequest {
    /// Shows `look` for `layer` on `entity` (replacing that layer's earlier one).
    Set {
        entity: Entity,
        layer: LookLayer,
        look: Override,
    },
    /// Drops `layer`'s override on `entity`.
    Clear { entity: Entity, layer: LookLayer },
    /// Drops `layer`'s overrides on every surface.
    ClearLayer(LookLayer),
}

impl LookRequest {
    pub fn set(
        entity: Entity,
        layer: LookLayer,
        mesh: Option<Handle<Mesh>>,
        material: Handle<StandardMaterial>,
    ) -> LookRequest {
        LookRequest::Set {
            entity,
            layer,
            look: Override { mesh, material },
        }
    }

    pub fn clear(entity: Entity, layer: LookLayer) -> LookRequest {
        LookRequest::Clear { entity, layer }
    }

    pub fn clear_layer(layer: LookLayer) -> LookRequest {
        LookRequest::ClearLayer(layer)
    }
}

/// A surface's own look and the overrides asked for it; owned by this plugin.
#[derive(Component, Clone, Debug)]
pub struct Look {
    original_mesh: Handle<Mesh>,
    original_material: Handle<StandardMaterial>,
    /// By layer, lowest first.
    overrides: Vec<(LookLayer, Override)>,
}

impl Look {
    /// The surface's own mesh, whatever shows now.
    pub fn original_mesh(&self) -> &Handle<Mesh> {
        &self.original_mesh
    }

    /// The surface's own material.
    pub fn original_material(&self) -> &Handle<StandardMaterial> {
        &self.original_material
    }

    /// The layer that shows now, if any.
    pub fn showing(&self) -> Option<LookLayer> {
        self.overrides.last().map(|(l, _)| *l)
    }

    /// Whether `layer` has an override here (shown or under a higher one).
    pub fn has(&self, layer: LookLayer) -> bool {
        self.overrides.iter().any(|(l, _)| *l == layer)
    }

    fn set(&mut self, layer: LookLayer, look: Override) {
        match self.overrides.binary_search_by(|(l, _)| l.cmp(&layer)) {
            Ok(i) => self.overrides[i].1 = look,
            Err(i) => self.overrides.insert(i, (layer, look)),
        }
    }

    fn clear(&mut self, layer: LookLayer) -> bool {
        let before = self.overrides.len();
        self.overrides.retain(|(l, _)| *l != layer);
        before != self.overrides.len()
    }

    /// The mesh and material to show.
    fn shown(&self) -> (&Handle<Mesh>, &Handle<StandardMaterial>) {
        match self.overrides.last() {
            Some((_, o)) => (o.mesh.as_ref().unwrap_or(&self.original_mesh), &o.material),
            None => (&self.original_mesh, &self.original_material),
        }
    }
}

/// The original mesh of a surface: from its [`Look`] when one was taken, else what it shows.
pub fn original_mesh<'a>(mesh: &'a Mesh3d, look: Option<&'a Look>) -> &'a Handle<Mesh> {
    look.map_or(&mesh.0, Look::original_mesh)
}

#[allow(clippy::type_complexity)]
fn apply_look_requests(
    mut requests: MessageReader<LookRequest>,
    mut commands: Commands,
    mut surfaces: Query<(
        Entity,
        &mut Mesh3d,
        &mut MeshMaterial3d<StandardMaterial>,
        Option<&mut Look>,
    )>,
) {
    // Each surface's requests in the order they came, so that a surface asked twice in one
    // frame keeps the original it had before the first.
    let mut asked: Vec<(Entity, Vec<&LookRequest>)> = Vec::new();
    let mut add = |entity: Entity, r| match asked.iter_mut().find(|(e, _)| *e == entity) {
        Some((_, list)) => list.push(r),
        None => asked.push((entity, vec![r])),
    };
    for request in requests.read() {
        match request {
            LookRequest::Set { entity, .. } | LookRequest::Clear { entity, .. } => {
                add(*entity, request)
            }
            LookRequest::ClearLayer(layer) => {
                for (e, .., look) in &surfaces {
                    if look.is_some_and(|l| l.has(*layer)) {
                        add(e, request);
                    }
                }
            }
        }
    }
    for (entity, list) in asked {
        let Ok((e, mut mesh, mut material, look)) = surfaces.get_mut(entity) else {
            continue;
        };
        let mut current = look.as_deref().cloned().unwrap_or_else(|| Look {
            original_mesh: mesh.0.clone(),
            original_material: material.0.clone(),
            overrides: Vec::new(),
        });
        for request in list {
            match request {
                LookRequest::Set { layer, look, .. } => current.set(*layer, look.clone()),
                LookRequest::Clear { layer, .. } | LookRequest::ClearLayer(layer) => {
                    current.clear(*layer);
                }
            }
        }
        let (m, mat) = current.shown();
        if mesh.0 != *m {
            mesh.0 = m.clone();
        }
        if material.0 != *mat {
            material.0 = mat.clone();
        }
        match (look, current.overrides.is_empty()) {
            (Some(_), true) => {
                commands.entity(e).remove::<Look>();
            }
            (Some(mut l), false) => *l = current,
            (None, false) => {
                commands.entity(e).insert(current);
            }
            (None, true) => {}
        }
    }
}
