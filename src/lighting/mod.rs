//! Baked lighting in the walkthrough: the scene's lighting presets (morning, noon, evening,
//! overcast …) shown through Bevy's `Lightmap`, switched at once, compared with real-time
//! light, and baked again in the background.
//!
//! [`ChooseLighting`] picks a preset and whether its baked light or the real-time one shows
//! (the Lighting window, or L for the next preset and Shift+L for baked / real time).
//! Baked: every mesh of a model gets the model's lightmap for the preset (the `.hdr` files
//! `cupola bake` writes, read by the core, converted to Rgba16Float: the value is `E/π`, the
//! radiance a white Lambertian surface under `E` lux shows, which Bevy multiplies by the
//! surface's colour and the camera's exposure as it does its lights, so a lightmapped wall
//! reads as the same wall under the same sun in real time); a model without lightmap
//! coordinates takes the bake's unwrap first ([`unwrap`]). The sun stays, for specular
//! light, but does not light lightmapped diffuse (`affects_lightmapped_mesh_diffuse`), nor
//! does the ambient term. Real time: no lightmaps, the preset's sun as a shadowed directional
//! light and its sky as ambient light. The preset's lamps are Bevy point and spot lights
//! either way ([`PresetLamp`]; over baked light they add only their highlights). The camera
//! meters the view and adapts to it as an eye does, or takes the preset's exposure
//! ([`exposure`]), plus any [`CompensateExposure`]; the sky beyond the model follows the
//! preset ([`background`]).
//!
//! A proposal shown as built (the one proposal of the scene's hotspots that is, read from
//! [`crate::hotspots::HotspotStates`]) shows its own light where `cupola bake --proposals`
//! baked it ([`BakedLighting::proposal`]); a drawing keeps today's.
//!
//! Swapping: Bevy 0.19 takes a `Lightmap` in only when it first draws an entity; one changed
//! or inserted later is ignored, or worse, drawn with a pipeline made without it (bevy
//! issue 20299). So each model has one lightmap image from the moment its instance appears
//! ([`light_new_instance`]), even before any bake, and a switch of preset or proposal writes
//! the new light into that image in place, at the same size and format; real time is the same
//! image, black, with the sun and the ambient light lighting the lightmapped meshes again.
//!
//! [`RunBake`] bakes a preset on the `AsyncComputeTaskPool` ([`crate::tasks::Run`]) with
//! progress and cancel ([`CancelBake`]), today's light or a proposal's (the Bake buttons bake
//! what the hotspots show: [`BakedLighting::proposal_built`]); its lightmaps are written
//! where `cupola bake` writes them and appear when it ends.
//!
//! Lamps reach as far as their light can be seen at the exposure shown ([`lamp_reach`]), so
//! a lamp lights a hall hundreds of metres across in real time as the bake has it; the
//! point and spot lights a glTF brings without a range get the same ([`ModelLamp`]).
//!
//! Limits: one lightmap per model (its whole UV1 atlas), or one per mesh where the model's
//! meshes bring charts that lie on each other; one proposal's light at a time; a switch reads
//! the preset's `.hdr` files on the main thread (about 10 ms for the hall).

pub mod exposure;
pub mod unwrap;
pub mod window;

use crate::scene::{CurrentScene, SceneLight, SceneModel};
use crate::tasks::Run;
use bevy::asset::RenderAssetUsages;
use bevy::camera::Exposure;
use bevy::pbr::Lightmap;
use bevy::prelude::*;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat};
use cupola_core::lighting::LightingPreset;
use cupola_core::lighting::{BakeOptions, Lightmap as CoreLightmap};
use cupola_core::lighting::{Proposal, lightmap_path, lit_proposals, mesh_lightmap_path};
use cupola_core::progress::Progress;

pub struct LightingPlugin;

impl Plugin for LightingPlugin {
    fn build(&self, app: &mut App) {
        crate::tasks::list_on_job_board::<Bakes>(app);
        if !app.is_plugin_added::<exposure::ExposurePlugin>() {
            app.add_plugins(exposure::ExposurePlugin);
        }
        app.add_message::<ChooseLighting>()
            .add_message::<RunBake>()
            .add_message::<CancelBake>()
            .add_message::<CompensateExposure>()
            .init_resource::<BakedLighting>()
            .init_resource::<Bakes>()
            .add_observer(light_new_instance)
            .add_systems(
                Update,
                (
                    lighting_keys.run_if(resource_exists::<ButtonInput<KeyCode>>),
                    choose_lighting,
                    start_bake,
                    finish_bake,
                    swap_lightmaps,
                    place_lights,
                    reach_model_lights,
                )
                    .chain()
                    .in_set(LightingSystems)
                    .after(crate::scene::SceneSystems)
                    .run_if(resource_exists::<Assets<Image>>)
                    .run_if(resource_exists::<Assets<Mesh>>),
            );
    }
}

/// The lighting plugin's systems: the preset and its lightmaps in place, its lights placed.
#[derive(SystemSet, Clone, Debug, PartialEq, Eq, Hash)]
pub struct LightingSystems;

/// A lamp of the preset shown, as a Bevy light (replaced with the preset or the scene).
#[derive(Component, Clone, Copy, Debug)]
pub struct PresetLamp;

/// Show preset `preset` (its index in the scene's lighting), baked or in real time.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct ChooseLighting {
    pub preset: usize,
    pub baked: bool,
}

/// Bake preset `preset` again, in the background: today's light, or `proposal`'s (one of
/// the scene's [`lit_proposals`]).
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct RunBake {
    pub preset: usize,
    pub options: BakeOptions,
    pub proposal: Option<Proposal>,
}

#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct CancelBake;

/// Brighten (+) or darken (−) the picture by this many stops on every preset's exposure, as
/// a photographer exposes for the inside of a dark hall.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct CompensateExposure(pub f32);

/// The most exposure compensation, in stops either way.
pub const MAX_COMPENSATION: f32 = 5.0;

/// The lighting shown.
#[derive(Resource, Clone, Debug, Default)]
pub struct BakedLighting {
    /// The preset shown, and whether baked; `None` until the scene has presets.
    pub choice: Option<(usize, bool)>,
    /// Each model's lightmap images for the preset shown (baked), by model index.
    pub models: Vec<ModelLight>,
    /// What the user should know: a preset without lightmaps, a file that cannot be read.
    pub message: Option<String>,
    /// How many lightmap images show baked light (0 when any of the preset's lightmaps is
    /// missing: then everything is lit in real time, alike).
    pub baked_models: usize,
    /// The choice whose light the images hold.
    applied: Option<(usize, bool)>,
    /// The proposal whose light the images hold (`None`: today's fabric).
    pub proposal: Option<Proposal>,
    /// Stops added to every preset's exposure ([`CompensateExposure`]).
    pub exposure_compensation: f32,
    /// The proposal the hotspots call for when the images were last written
    /// ([`BakedLighting::proposal_built`]).
    wanted: Option<Proposal>,
    /// What each lightmap image shows, as luminance, kept here for the exposure meter: the
    /// images' own texels live only on the GPU once drawn.
    pub luminance: std::collections::HashMap<AssetId<Image>, LightmapLuminance>,
}

/// A lightmap as the exposure meter reads it: the luminance (cd/m²) a white diffuse surface
/// shows at each texel, `E/π`, row by row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LightmapLuminance {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<f32>,
}

impl LightmapLuminance {
    pub fn of(map: &CoreLightmap) -> LightmapLuminance {
        let shown = |e: &Vec3| cupola_core::lighting::luminance(*e) / std::f32::consts::PI;
        LightmapLuminance {
            width: map.width,
            height: map.height,
            texels: map.texels.iter().map(shown).collect(),
        }
    }

    /// The texel under lightmap coordinates `uv` (0–1 over the image, y down).
    pub fn at(&self, uv: Vec2) -> Option<f32> {
        let (w, h) = (self.width, self.height);
        if w == 0 || h == 0 || !uv.is_finite() {
            return None;
        }
        let x = ((uv.x * w as f32) as u32).min(w - 1);
        let y = ((uv.y * h as f32) as u32).min(h - 1);
        self.texels.get((y * w + x) as usize).copied()
    }
}

/// A model's lightmap images in the walkthrough, made when the scene opens.
#[derive(Clone, Debug, Default)]
pub struct ModelLight {
    /// The model's one atlas: its own UV1, or Cupola's unwrap.
    pub atlas: Option<Handle<Image>>,
    /// One image per primitive, where its meshes' own charts lie on each other
    /// ([`cupola_core::lighting::LightmapLayout::PerMesh`]).
    pub per_mesh: Vec<(cupola_core::lighting::LightmapOwner, Handle<Image>)>,
    /// The unwrap, for a model Cupola unwraps.
    unwrap: Option<std::sync::Arc<unwrap::ModelUnwrap>>,
    /// What the user should know of its lightmap coordinates.
    pub warning: Option<String>,
    /// Why it can show real-time light only.
    pub error: Option<String>,
}

impl ModelLight {
    /// Its images and the lightmap file each shows, for the model's lightmap at `path`.
    fn files(&self, path: &std::path::Path) -> Vec<(std::path::PathBuf, Handle<Image>)> {
        let atlas = self.atlas.iter().map(|h| (path.to_owned(), h.clone()));
        let meshes = self
            .per_mesh
            .iter()
            .map(|(k, h)| (mesh_lightmap_path(path, k), h.clone()));
        atlas.chain(meshes).collect()
    }
}

impl BakedLighting {
    /// Whether the preset shown is baked and its lightmaps hold it: the models' diffuse
    /// light, the sun's, the lamps' and the lamps the models bring, is in them.
    pub fn lightmapped(&self) -> bool {
        self.choice.is_some_and(|(_, baked)| baked) && self.baked_models > 0
    }

    /// The proposal the hotspots show built, whose light a bake would give: the one built
    /// proposal that changes the fabric, whether its light is baked yet or not.
    pub fn proposal_built(&self) -> Option<Proposal> {
        self.wanted
    }
}

/// The bake under way, and how the last one ended.
#[derive(Resource, Default)]
pub struct Bakes {
    pub run: Run<Vec<cupola_core::lighting::ModelLightmap>>,
    pub preset: Option<usize>,
    /// The proposal whose light it bakes (`None`: today's).
    pub proposal: Option<Proposal>,
    /// The last bake's summary (rays per second, texels, seconds).
    pub summary: Option<String>,
    started: Option<std::time::Instant>,
}

/// The scene's presets, if it has any.
fn presets(scene: &CurrentScene) -> &[LightingPreset] {
    scene.0.lighting.as_ref().map_or(&[], |l| &l.presets)
}

/// L steps to the next preset, Shift+L turns baked and real-time light over.
fn lighting_keys(
    keys: Res<ButtonInput<KeyCode>>,
    over_ui: Option<Res<crate::navigation::PointerOverUi>>,
    scene: Option<Res<CurrentScene>>,
    lighting: Res<BakedLighting>,
    mut choose: MessageWriter<ChooseLighting>,
) {
    let (Some(scene), Some((preset, baked))) = (scene, lighting.choice) else {
        return;
    };
    if over_ui.is_some_and(|o| o.keyboard) || !keys.just_pressed(KeyCode::KeyL) {
        return;
    }
    let shift = keys.any_pressed([KeyCode::ShiftLeft, KeyCode::ShiftRight]);
    let n = presets(&scene).len().max(1);
    choose.write(if shift {
        ChooseLighting {
            preset,
            baked: !baked,
        }
    } else {
        ChooseLighting {
            preset: (preset + 1) % n,
            baked,
        }
    });
}

fn choose_lighting(
    mut choose: MessageReader<ChooseLighting>,
    mut compensate: MessageReader<CompensateExposure>,
    scene: Option<Res<CurrentScene>>,
    mut lighting: ResMut<BakedLighting>,
) {
    for c in compensate.read() {
        let ev = c.0.clamp(-MAX_COMPENSATION, MAX_COMPENSATION);
        if lighting.exposure_compensation != ev {
            lighting.exposure_compensation = ev;
        }
    }
    let Some(scene) = scene else { return };
    let n = presets(&scene).len();
    if scene.is_changed() {
        // A scene's first preset, baked, is what it opens with.
        lighting.choice = (n > 0).then_some((0, true));
        lighting.applied = None;
        lighting.message = None;
    }
    for c in choose.read() {
        if c.preset < n && lighting.choice != Some((c.preset, c.baked)) {
            lighting.choice = Some((c.preset, c.baked));
        }
    }
}

/// A baked lightmap (irradiance, lux) as what Bevy multiplies by a surface's diffuse colour
/// (and then, as all light, by the camera's exposure): `E/π`, Rgba16Float texels.
pub fn lightmap_texels(map: &CoreLightmap) -> Vec<u8> {
    let scale = 1.0 / std::f32::consts::PI;
    let mut data = Vec::with_capacity(map.texels.len() * 8);
    for t in &map.texels {
        for c in [t.x * scale, t.y * scale, t.z * scale, 1.0] {
            data.extend_from_slice(&half::f16::from_f32(c).to_le_bytes());
        }
    }
    data
}

/// [`lightmap_texels`] as an image.
pub fn lightmap_image(map: &CoreLightmap) -> Image {
    Image::new(
        Extent3d {
            width: map.width,
            height: map.height,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        lightmap_texels(map),
        TextureFormat::Rgba16Float,
        RenderAssetUsages::RENDER_WORLD,
    )
}

/// The lightmap images of each model, made when the scene opens, at the size of any of its
/// baked presets (all are baked at the scene's resolution), or, for a model none is baked for
/// yet, at the size a bake will give it, so that a first bake shows without reopening the
/// scene: one atlas, or one image per mesh where the model's layout says so. They start
/// black: real-time light. The unwraps made on the way are kept for the meshes.
fn make_images(scene: &CurrentScene, lighting: &mut BakedLighting, images: &mut Assets<Image>) {
    use cupola_core::lighting::LightmapLayout;
    lighting.models.clear();
    // The meter's copies belong to the images made here; the last scene's go with them.
    lighting.luminance.clear();
    lighting.applied = None;
    let Some(l) = &scene.0.lighting else {
        return;
    };
    let mut black = |size: (u32, u32)| {
        images.add(lightmap_image(&CoreLightmap {
            width: size.0,
            height: size.1,
            texels: vec![Vec3::ZERO; (size.0 * size.1) as usize],
        }))
    };
    for (mi, m) in scene.0.models.iter().enumerate() {
        let model_file = |p: &LightingPreset| l.lightmap_path(&scene.0.base_dir, p, &m.path);
        let baked = |file: &dyn Fn(&LightingPreset) -> std::path::PathBuf| {
            l.presets
                .iter()
                .find_map(|p| cupola_core::lighting::lightmap_size(&file(p)).ok())
        };
        let mut light = ModelLight::default();
        match unwrap::model_lighting(&scene.0, mi) {
            Err(e) => light.error = Some(e),
            Ok(None) => {}
            Ok(Some((layout, unwrapped))) => {
                light.warning = layout.warning();
                match (&layout, unwrapped) {
                    (LightmapLayout::PerMesh { sizes }, _) => {
                        for (key, size) in sizes {
                            let size = baked(&|p| mesh_lightmap_path(&model_file(p), key))
                                .unwrap_or(*size);
                            light.per_mesh.push((key.clone(), black(size)));
                        }
                    }
                    (LightmapLayout::Atlas { size }, _) => {
                        light.atlas = Some(black(baked(&model_file).unwrap_or(*size)));
                    }
                    (LightmapLayout::Unwrap { .. }, Some(u)) => {
                        let size = baked(&model_file).unwrap_or((u.uv.width, u.uv.height));
                        light.atlas = Some(black(size));
                        light.unwrap = Some(std::sync::Arc::new(u));
                    }
                    (LightmapLayout::Unwrap { .. }, None) => {
                        light.error = Some("the model's unwrap is missing".into());
                    }
                }
            }
        }
        lighting.models.push(light);
    }
}

/// Gives every mesh of a model instance the model's lightmap, as it appears: before Bevy
/// first draws it, which is the only time Bevy 0.19 takes a `Lightmap` in (bevy issue
/// 20299). Presets change the image's texels, not the component. A model whose meshes' own
/// charts lie on each other gives each mesh its own image; a model Cupola unwraps gets the
/// coordinates `cupola bake` unwrapped it with first ([`unwrap`]).
#[allow(clippy::too_many_arguments)]
fn light_new_instance(
    ready: On<crate::scene::ModelInstanced>,
    mut commands: Commands,
    scene: Option<Res<CurrentScene>>,
    mut lighting: ResMut<BakedLighting>,
    models: Query<&SceneModel>,
    children: Query<&Children>,
    surfaces: Query<(&Mesh3d, Option<&ChildOf>)>,
    names: Query<&Name>,
    asset_server: Option<Res<AssetServer>>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
) {
    let (Some(scene), Ok(model)) = (scene, models.get(ready.entity)) else {
        return;
    };
    if lighting.models.len() != scene.0.models.len() {
        make_images(&scene, &mut lighting, &mut images);
    }
    let Some(light) = lighting.models.get(model.index).cloned() else {
        return;
    };
    if let Some(e) = &light.error {
        lighting.message = Some(format!("real-time light only: {e}"));
        return;
    }
    let on = |image: &Handle<Image>| Lightmap {
        image: image.clone(),
        uv_rect: Rect::new(0.0, 0.0, 1.0, 1.0),
        bicubic_sampling: true,
    };
    let drawn: Vec<(Entity, &Mesh3d, Option<&ChildOf>)> = children
        .iter_descendants(ready.entity)
        .filter_map(|e| surfaces.get(e).ok().map(|(m, p)| (e, m, p)))
        .collect();
    // A primitive Bevy drew, by its node's name and its `Mesh{m}/Primitive{p}` label.
    let key_of = |mesh: &Mesh3d, parent: Option<&ChildOf>| {
        parent
            .and_then(|p| names.get(p.parent()).ok())
            .zip(asset_server.as_ref().and_then(|s| s.get_path(mesh.0.id())))
            .and_then(|(node, path)| {
                let (mesh, primitive) = unwrap::primitive_indices(&path)?;
                Some((node.as_str().to_owned(), mesh, primitive))
            })
    };
    let mut left = 0;
    if !light.per_mesh.is_empty() {
        // Each primitive on its own lightmap; two of one key cannot be told apart.
        for (e, mesh, parent) in drawn {
            let mut mine = key_of(mesh, parent)
                .into_iter()
                .flat_map(|k| light.per_mesh.iter().filter(move |(o, _)| o.holds(&k)));
            match (mine.next(), mine.next()) {
                (Some((_, image)), None) => {
                    commands.entity(e).insert(on(image));
                }
                _ => left += 1,
            }
        }
    } else if let Some(image) = &light.atlas {
        match &light.unwrap {
            // The model's own UV1, on one atlas.
            None => {
                for (e, _, _) in &drawn {
                    commands.entity(*e).insert(on(image));
                }
            }
            // Cupola's unwrap on every mesh (the charts it brings repacked with the new).
            Some(model_uv) => {
                for (e, mesh, parent) in drawn {
                    let Some(m) = meshes.get(&mesh.0) else {
                        continue;
                    };
                    let made = key_of(mesh, parent)
                        .and_then(|k| model_uv.corners(&k))
                        .and_then(|corners| unwrap::with_corner_uv1(m, corners));
                    let Some(made) = made else {
                        left += 1;
                        continue;
                    };
                    commands
                        .entity(e)
                        .insert((Mesh3d(meshes.add(made)), on(image)));
                }
            }
        }
    }
    if left > 0 {
        lighting.message = Some(format!(
            "{left} meshes of {} could not be matched with their lightmap coordinates (two nodes of one name?): they are lit in real time",
            model.path.display()
        ));
    }
}

/// Puts the chosen preset's light into every model's lightmap image, in place (same size and
/// format), when the choice changes or a bake of it ends.
fn swap_lightmaps(
    scene: Option<Res<CurrentScene>>,
    states: Option<Res<crate::hotspots::HotspotStates>>,
    mut lighting: ResMut<BakedLighting>,
    mut images: ResMut<Assets<Image>>,
) {
    let Some(scene) = scene else { return };
    if scene.is_changed() {
        make_images(&scene, &mut lighting, &mut images);
    }
    let Some(choice) = lighting.choice else {
        return;
    };
    // The hotspots' states are read again only when they change.
    let states_changed = states.as_ref().is_none_or(|s| s.is_changed());
    if lighting.applied == Some(choice) && !states_changed {
        return;
    }
    let (wanted, note) = proposal_shown(&scene.0, states.as_deref());
    if lighting.applied == Some(choice) && lighting.wanted == wanted {
        return;
    }
    let Some(l) = &scene.0.lighting else { return };
    let preset = &l.presets[choice.0];
    // Each image with the file it shows, today or with `proposal`; a model without images
    // (that cannot be baked) with none.
    let models = lighting.models.clone();
    let files = |proposal: Option<Proposal>| -> Vec<(std::path::PathBuf, Option<Handle<Image>>)> {
        let mut out = Vec::new();
        for (mi, light) in models.iter().enumerate() {
            let Some(path) = lightmap_path(&scene.0, preset, proposal, mi) else {
                continue;
            };
            let shown = light.files(&path);
            if shown.is_empty() {
                out.push((path, None));
            }
            out.extend(shown.into_iter().map(|(p, h)| (p, Some(h))));
        }
        out
    };
    // The proposal's light where it is baked, today's otherwise.
    let proposal = wanted.filter(|p| files(Some(*p)).iter().all(|(path, _)| path.exists()));
    let note = note.or_else(|| {
        (wanted.is_some() && proposal.is_none() && choice.1).then(|| {
            "the light of the proposal shown is not baked (`cupola bake --proposals`): today's light"
                .to_owned()
        })
    });
    let mut missing = Vec::new();
    let mut shown = 0;
    for (path, handle) in files(proposal) {
        let id = handle.as_ref().map(Handle::id);
        let Some(mut image) = handle.and_then(|h| images.get_mut(&h)) else {
            if choice.1 {
                missing.push(format!("{} is not baked yet", path.display()));
            }
            continue;
        };
        let size = image.texture_descriptor.size;
        let texels = (size.width * size.height) as usize;
        let map = if choice.1 {
            match cupola_core::lighting::read_lightmap(&path) {
                Ok(map) if (map.width, map.height) == (size.width, size.height) => Some(map),
                Ok(map) => {
                    missing.push(format!(
                        "{} is {}×{}, the others {}×{}: reopen the scene",
                        path.display(),
                        map.width,
                        map.height,
                        size.width,
                        size.height
                    ));
                    None
                }
                Err(e) => {
                    missing.push(if path.exists() {
                        e
                    } else {
                        format!("{} is not baked yet", path.display())
                    });
                    None
                }
            }
        } else {
            None
        };
        let map = map.unwrap_or_else(|| CoreLightmap {
            width: size.width,
            height: size.height,
            texels: vec![Vec3::ZERO; texels],
        });
        shown += choice.1 as usize;
        image.data = Some(lightmap_texels(&map));
        if let Some(id) = id {
            lighting.luminance.insert(id, LightmapLuminance::of(&map));
        }
    }
    let warnings: Vec<String> = models.iter().filter_map(|m| m.warning.clone()).collect();
    let note = note.or_else(|| (!warnings.is_empty()).then(|| warnings.join("; ")));
    lighting.baked_models = if missing.is_empty() { shown } else { 0 };
    lighting.message = (!missing.is_empty())
        .then(|| {
            format!(
                "{}: run `cupola bake` or Bake (lit in real time meanwhile)",
                missing.join("; ")
            )
        })
        .or(note);
    lighting.applied = Some(choice);
    lighting.proposal = proposal;
    lighting.wanted = wanted;
}

/// The proposal whose light the hotspots' states call for: the one hotspot showing a built
/// proposal that changes the fabric ([`lit_proposals`]); `None` with none, or with two (and
/// then a note: one proposal's light at a time).
fn proposal_shown(
    scene: &cupola_core::scene::SceneDef,
    states: Option<&crate::hotspots::HotspotStates>,
) -> (Option<Proposal>, Option<String>) {
    let Some(states) = states else {
        return (None, None);
    };
    let lit = lit_proposals(scene);
    let shown: Vec<Proposal> = states
        .choices
        .iter()
        .enumerate()
        .map(|(hotspot, &state)| Proposal { hotspot, state })
        .filter(|p| lit.contains(p))
        .collect();
    match shown[..] {
        [] => (None, None),
        [one] => (Some(one), None),
        _ => (
            None,
            Some("two proposals are built: today's light (one proposal's light at a time)".into()),
        ),
    }
}

/// The clear sky of the walkthrough's days.
pub const DAY_SKY: Color = Color::srgb(0.56, 0.71, 0.86);

/// What shows beyond the model under `preset`: the day's blue under a clear sky, grey under
/// an overcast one (each tinted by the sky's colour), and the night's dark blue when neither
/// the sun is up nor a sky is given.
pub fn background(preset: &LightingPreset, sun_up: bool) -> Color {
    use cupola_core::lighting::SkyModel;
    let tint = |base: [f32; 3], c: [f32; 3]| {
        let m = c.iter().copied().fold(f32::MIN, f32::max).max(1e-3);
        Color::srgb(base[0] * c[0] / m, base[1] * c[1] / m, base[2] * c[2] / m)
    };
    match &preset.sky {
        None if !sun_up => Color::srgb(0.02, 0.025, 0.05),
        Some(s) if s.model != SkyModel::CieClear => tint([0.74, 0.75, 0.77], s.colour),
        _ => DAY_SKY,
    }
}

/// The sun, the ambient light and the lamps of the chosen preset (the camera's exposure is
/// [`exposure`]'s).
#[allow(clippy::too_many_arguments)]
fn place_lights(
    scene: Option<Res<CurrentScene>>,
    lighting: Res<BakedLighting>,
    mut suns: Query<(&mut DirectionalLight, &mut Transform), With<SceneLight>>,
    lamps: Query<Entity, With<PresetLamp>>,
    ambient: Option<ResMut<GlobalAmbientLight>>,
    clear: Option<ResMut<ClearColor>>,
    world: Option<Res<crate::scene::CollisionWorld>>,
    mut commands: Commands,
) {
    let Some(scene) = scene else { return };
    let world_changed = world.as_ref().is_some_and(|w| w.is_changed());
    if !(lighting.is_changed() || scene.is_changed() || world_changed) {
        return;
    }
    let Some((i, _)) = lighting.choice else {
        return;
    };
    let Some(l) = &scene.0.lighting else { return };
    let preset = &l.presets[i];
    let sun = preset.sun_position(l.site).ok().flatten();
    if let Some(mut clear) = clear {
        clear.0 = background(preset, sun.is_some_and(|p| p.elevation_deg > 0.0));
    }
    // Baked where the lightmaps hold the preset: the models' diffuse light is in them.
    let lightmapped = lighting.lightmapped();
    for (mut light, mut at) in &mut suns {
        match sun.filter(|p| p.elevation_deg > 0.0) {
            Some(p) => {
                let c = preset.sun_colour;
                light.illuminance = preset.sun_lux as f32;
                light.color = Color::linear_rgb(c[0], c[1], c[2]);
                *at = Transform::default().looking_to(-p.direction(), Vec3::Y);
            }
            None => light.illuminance = 0.0,
        }
        light.affects_lightmapped_mesh_diffuse = !lightmapped;
    }
    // The preset's lamps as Bevy's lights: all of their light in real time, only their
    // highlights over baked light. Bevy's intensity is the lumens of an isotropic source,
    // 4π × the candela.
    for e in &lamps {
        commands.entity(e).despawn();
    }
    let ev = shown_ev100(preset, &lighting);
    let bounds = world.map(|w| w.bounds()).filter(|b| !b.is_empty());
    for lamp in &preset.lamps {
        let at = scene.0.georeference.to_local(lamp.position);
        // Shadow maps' texels grow with distance: the depth bias grows with the farthest
        // fabric the lamp lights, or its shadows speckle a hall hundreds of metres across.
        let far = bounds.map_or(0.0, |b| at.distance(b.center()) + b.size().length() / 2.0);
        let bias = (far / SHADOW_BIAS_AT_M).max(1.0);
        let [r, g, b] = lamp.colour;
        let intensity = 4.0 * std::f32::consts::PI * lamp.intensity_cd as f32;
        let place = Transform::from_translation(at);
        match lamp.spot {
            Some(spot) => {
                let target = scene.0.georeference.to_local(spot.target);
                commands.spawn((
                    SpotLight {
                        intensity,
                        color: Color::linear_rgb(r, g, b),
                        range: lamp_reach(lamp.intensity_cd as f32, ev),
                        inner_angle: spot.inner_deg.to_radians() as f32,
                        outer_angle: spot.outer_deg.to_radians() as f32,
                        shadow_maps_enabled: true,
                        shadow_depth_bias: SpotLight::default().shadow_depth_bias * bias,
                        affects_lightmapped_mesh_diffuse: !lightmapped,
                        ..default()
                    },
                    place.looking_at(target, Vec3::Y),
                    PresetLamp,
                    SceneLight,
                ));
            }
            None => {
                commands.spawn((
                    PointLight {
                        intensity,
                        color: Color::linear_rgb(r, g, b),
                        range: lamp_reach(lamp.intensity_cd as f32, ev),
                        shadow_maps_enabled: true,
                        shadow_depth_bias: PointLight::default().shadow_depth_bias * bias,
                        affects_lightmapped_mesh_diffuse: !lightmapped,
                        ..default()
                    },
                    place,
                    PresetLamp,
                    SceneLight,
                ));
            }
        }
    }
    if let Some(mut ambient) = ambient {
        // Real time: the sky's light as an even ambient radiance, E/π.
        let sky = preset.sky.map_or(0.0, |s| s.horizontal_lux) as f32;
        ambient.brightness = sky / std::f32::consts::PI;
        ambient.affects_lightmapped_meshes = !lightmapped;
    }
}

/// The camera's exposure under `preset`: the preset's, less the compensation (one stop
/// brighter is one EV less).
fn shown_ev100(preset: &LightingPreset, lighting: &BakedLighting) -> f32 {
    preset.exposure_ev100 as f32 - lighting.exposure_compensation
}

/// The farthest fabric (metres from a lamp) Bevy's default shadow depth bias serves; beyond,
/// the bias grows in proportion.
const SHADOW_BIAS_AT_M: f32 = 20.0;

/// The share of display white below which a lamp's light no longer shows.
const FAINTEST_SHOWN: f32 = 1e-4;

/// How far a lamp of `candela` reaches with the camera at `ev100`: the distance at which a
/// white wall facing it shows [`FAINTEST_SHOWN`] of display white. Bevy dims a point or spot
/// light towards its `range` and cuts it there; at this range the dimming is within a few
/// percent wherever the lamp's light can be seen, so the real-time light matches the baked,
/// which has no range, at any scale.
pub fn lamp_reach(candela: f32, ev100: f32) -> f32 {
    // Bevy shows radiance L as L / (1.2 · 2^EV100) of white; a white wall under E lux has L = E/π.
    let faintest_lux = std::f32::consts::PI * 1.2 * 2f32.powf(ev100) * FAINTEST_SHOWN;
    (candela.max(0.0) / faintest_lux).sqrt().max(1.0)
}

/// The range Bevy's glTF loader gives a `KHR_lights_punctual` light whose file gives none.
const GLTF_UNSET_RANGE: f32 = 20.0;

/// A light a model brings (`KHR_lights_punctual`, spawned by Bevy's glTF loader) whose
/// range Cupola sets, as it sets its lamps' ([`lamp_reach`]).
#[derive(Component, Clone, Copy, Debug)]
pub struct ModelLamp;

/// Gives the point and spot lights models bring without a range of their own the reach of
/// Cupola's lamps, at the exposure shown, as they appear and when the exposure changes (a
/// light whose file gives a range keeps it), and lights lightmapped surfaces' diffuse with
/// them and with the models' directional lights only where the preset shown is not baked
/// (the bake holds their light).
#[allow(clippy::type_complexity)]
fn reach_model_lights(
    mut commands: Commands,
    scene: Option<Res<CurrentScene>>,
    lighting: Res<BakedLighting>,
    mut points: Query<(Entity, &mut PointLight, Has<ModelLamp>), Without<PresetLamp>>,
    mut spots: Query<(Entity, &mut SpotLight, Has<ModelLamp>), Without<PresetLamp>>,
    mut suns: Query<&mut DirectionalLight, Without<SceneLight>>,
) {
    let ev = scene
        .as_ref()
        .and_then(|s| {
            let (i, _) = lighting.choice?;
            Some(shown_ev100(
                s.0.lighting.as_ref()?.presets.get(i)?,
                &lighting,
            ))
        })
        .unwrap_or(Exposure::default().ev100);
    // Their diffuse light is in the lightmaps where the preset shown is baked (the baker
    // reads them from the file too): there they add only their highlights, as the preset's
    // own lamps do.
    let diffuse = !lighting.lightmapped();
    // Bevy's intensity is the lumens of an isotropic source, 4π × the candela.
    let mut reach = |e: Entity, range: f32, lumens: f32, marked: bool| {
        let due = (marked && lighting.is_changed()) || (!marked && range == GLTF_UNSET_RANGE);
        if due && !marked {
            commands.entity(e).insert(ModelLamp);
        }
        due.then(|| lamp_reach(lumens / (4.0 * std::f32::consts::PI), ev))
    };
    for (e, mut l, marked) in &mut points {
        if let Some(range) = reach(e, l.range, l.intensity, marked) {
            l.range = range;
        }
        if l.affects_lightmapped_mesh_diffuse != diffuse {
            l.affects_lightmapped_mesh_diffuse = diffuse;
        }
    }
    for (e, mut l, marked) in &mut spots {
        if let Some(range) = reach(e, l.range, l.intensity, marked) {
            l.range = range;
        }
        if l.affects_lightmapped_mesh_diffuse != diffuse {
            l.affects_lightmapped_mesh_diffuse = diffuse;
        }
    }
    // The directional lights a model brings are baked too.
    for mut l in &mut suns {
        if l.affects_lightmapped_mesh_diffuse != diffuse {
            l.affects_lightmapped_mesh_diffuse = diffuse;
        }
    }
}

fn start_bake(
    mut runs: MessageReader<RunBake>,
    mut cancel: MessageReader<CancelBake>,
    scene: Option<Res<CurrentScene>>,
    mut bakes: ResMut<Bakes>,
) {
    if cancel.read().count() > 0 {
        bakes.run.cancel();
    }
    let Some(scene) = scene else { return };
    for r in runs.read() {
        if bakes.run.is_running() || r.preset >= presets(&scene).len() {
            continue;
        }
        if let Some(p) = r.proposal
            && !lit_proposals(&scene.0).contains(&p)
        {
            let (hotspot, state) = (
                scene
                    .0
                    .hotspots
                    .get(p.hotspot)
                    .map_or_else(|| format!("hotspot {}", p.hotspot), |h| h.id.clone()),
                p.in_scene(&scene.0)
                    .map_or_else(|| format!("state {}", p.state), |(_, a)| a.name.clone()),
            );
            bakes.run.fail(format!(
                "`{hotspot}`: `{state}` is no proposal built that changes the fabric, so it has no light of its own to bake"
            ));
            continue;
        }
        let def = scene.0.clone();
        let (options, proposal) = (r.options, r.proposal);
        let i = r.preset;
        let progress = Progress::default();
        let p = progress.clone();
        bakes.run.start(progress, move || {
            let preset = &def.lighting.as_ref().expect("checked above").presets[i];
            let baked = cupola_core::lighting::bake_scene_as(&def, preset, proposal, &options, &p)?;
            for m in &baked {
                cupola_core::lighting::write_lightmap(&m.path, &m.lightmap)?;
            }
            Ok(baked)
        });
        bakes.preset = Some(i);
        bakes.proposal = proposal;
        bakes.started = Some(std::time::Instant::now());
    }
}

fn finish_bake(mut bakes: ResMut<Bakes>, mut lighting: ResMut<BakedLighting>) {
    let Some(models) = bakes.run.finish() else {
        return;
    };
    let seconds = bakes.started.map_or(0.0, |s| s.elapsed().as_secs_f64());
    let rays: u64 = models.iter().map(|m| m.stats.rays).sum();
    bakes.summary = Some(format!(
        "{:.1} M rays in {seconds:.1} s ({:.2} M rays/s)",
        rays as f64 / 1e6,
        rays as f64 / 1e6 / seconds.max(1e-3)
    ));
    // Shown at once if it is the preset on screen.
    if lighting.choice.map(|c| c.0) == bakes.preset {
        lighting.applied = None;
    }
}

crate::tasks::board_run!(Bakes, "Bake");
