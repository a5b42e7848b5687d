//! The camera's exposure, taken as an eye or a camera takes it: the light in view metered
//! several times a second and the exposure adapting towards it, so walking from the sunlit
//! quay into a closed hall stays readable without touching a slider.
//!
//! [`CameraExposure`] holds the mode ([`ExposureMode`]): *Auto* meters the view
//! ([`cupola_core::lighting::meter`]: incident light, centre-weighted) and adapts like an eye
//! ([`cupola_core::lighting::adapt`]) — at once in renders ([`CameraExposure::instant`]), so
//! every image of `cupola render` and `cupola report` is metered for its own view —; *Preset*
//! takes the lighting preset's exposure, as before metering existed; *Fixed* an EV100 given
//! on the command line. [`LockExposure`] holds the exposure shown while the meter goes on
//! reading. The compensation of the Lighting window's slider and `--compensate`
//! ([`super::CompensateExposure`]) is added in every mode.
//!
//! What a ray meters: where the preset shown is baked and the surface has a lightmap, the
//! lightmap's texel under it (the light Bevy shows there); elsewhere the lights Bevy shows in
//! real time — directional, point and spot lights and the ambient light — with their shadows
//! through the collision world ([`cupola_core::lighting::direct_luminance`]). A hit on a
//! surface hidden now (a hotspot's state) is passed through.
//!
//! Limits: surfaces missing from the collision world (a proposal hidden when the scene
//! opened) are not metered; their light is metered on what lies behind them.

use super::BakedLighting;
use crate::navigation::NavCamera;
use crate::scene::{CollisionWorld, CurrentScene};
use bevy::camera::Exposure;
use bevy::mesh::{Indices, VertexAttributeValues};
use bevy::pbr::Lightmap;
use bevy::prelude::*;
use cupola_core::geometry::Ray;
use cupola_core::lighting::{PointLight as CoreLamp, ShownLights, SunLight};

pub struct ExposurePlugin;

impl Plugin for ExposurePlugin {
    fn build(&self, app: &mut App) {
        app.add_message::<SetExposure>()
            .add_message::<LockExposure>()
            .init_resource::<CameraExposure>()
            .add_systems(
                Update,
                (set_exposure, meter_view, expose_camera)
                    .chain()
                    .after(crate::navigation::NavigationSystems)
                    .after(super::LightingSystems),
            );
    }
}

/// How the camera's exposure is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum ExposureMode {
    /// Metered from the view, adapting like an eye.
    #[default]
    Auto,
    /// The lighting preset's own exposure.
    Preset,
    /// This EV100.
    Fixed(f32),
}

impl std::str::FromStr for ExposureMode {
    type Err = String;

    /// `auto`, `preset`, or an EV100 (the command line's `--exposure`).
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(ExposureMode::Auto),
            "preset" => Ok(ExposureMode::Preset),
            other => match other.parse::<f32>() {
                Ok(ev) if ev.is_finite() => Ok(ExposureMode::Fixed(ev)),
                _ => Err(format!(
                    "`{s}` is not an exposure: give `auto`, `preset` or an EV100 such as 12.5"
                )),
            },
        }
    }
}

/// Choose how the exposure is set.
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct SetExposure(pub ExposureMode);

/// Hold the exposure shown (true) or let it follow its mode again (false).
#[derive(Message, Clone, Copy, Debug, PartialEq)]
pub struct LockExposure(pub bool);

/// The camera's exposure and what the meter reads.
#[derive(Resource, Clone, Debug)]
pub struct CameraExposure {
    pub mode: ExposureMode,
    /// The exposure shown is held where it is.
    pub locked: bool,
    /// No adaptation: the metered exposure at once (renders, captures).
    pub instant: bool,
    /// The exposure the meter last read, EV100 (`None` before any reading, or when the view
    /// holds only sky).
    pub metered: Option<f32>,
    /// The exposure shown before compensation, EV100 (`None` until one is known).
    pub shown: Option<f32>,
    /// Seconds since the last reading.
    pub(crate) since_reading: f32,
}

impl Default for CameraExposure {
    fn default() -> Self {
        CameraExposure {
            mode: ExposureMode::Auto,
            locked: false,
            instant: false,
            metered: None,
            shown: None,
            since_reading: f32::INFINITY,
        }
    }
}

/// How often the walkthrough meters the view.
const READING_EVERY_SECS: f32 = 0.1;

/// Passes through this many surfaces hidden now before giving a ray up.
const HIDDEN_PASSES: usize = 4;

fn set_exposure(
    mut set: MessageReader<SetExposure>,
    mut lock: MessageReader<LockExposure>,
    mut exposure: ResMut<CameraExposure>,
) {
    for SetExposure(mode) in set.read() {
        exposure.mode = *mode;
        exposure.locked = false;
    }
    for LockExposure(on) in lock.read() {
        exposure.locked = *on;
    }
}

/// What one meter reading needs of the lights Bevy shows.
type Lights<'w, 's> = (
    Query<'w, 's, (&'static DirectionalLight, &'static GlobalTransform)>,
    Query<'w, 's, (&'static PointLight, &'static GlobalTransform)>,
    Query<'w, 's, (&'static SpotLight, &'static GlobalTransform)>,
    Option<Res<'w, GlobalAmbientLight>>,
);

/// Reads the meter: at once in instant mode, else every [`READING_EVERY_SECS`].
#[allow(clippy::too_many_arguments)]
fn meter_view(
    time: Res<Time>,
    mut exposure: ResMut<CameraExposure>,
    world: Option<Res<CollisionWorld>>,
    lighting: Option<Res<BakedLighting>>,
    cameras: Query<(&NavCamera, Option<&Camera>, Option<&Projection>)>,
    surfaces: Query<(
        Option<&InheritedVisibility>,
        Option<&Mesh3d>,
        Option<&Lightmap>,
    )>,
    meshes: Option<Res<Assets<Mesh>>>,
    (suns, points, spots, ambient): Lights,
) {
    exposure.since_reading += time.delta_secs();
    if exposure.mode != ExposureMode::Auto
        || (!exposure.instant && exposure.since_reading < READING_EVERY_SECS)
    {
        return;
    }
    let (Some(world), Some((cam, camera, projection))) = (world, cameras.iter().next()) else {
        return;
    };
    exposure.since_reading = 0.0;
    let size = camera
        .and_then(Camera::logical_viewport_size)
        .unwrap_or(Vec2::new(16.0, 9.0));
    let view = crate::picking::camera_view(cam.transform().to_matrix(), projection, size);
    let shown = ShownLights {
        suns: suns
            .iter()
            .filter(|(l, _)| l.illuminance > 0.0)
            .map(|(l, at)| {
                let c = l.color.to_linear();
                SunLight {
                    to_sun: -at.forward().as_vec3(),
                    illuminance: Vec3::new(c.red, c.green, c.blue) * l.illuminance,
                    angular_radius: 0.0,
                }
            })
            .collect(),
        // Bevy's intensity is the lumens of an isotropic source: candela × 4π.
        lamps: points
            .iter()
            .map(|(l, at)| lamp(l.color, l.intensity, at, None))
            .chain(spots.iter().map(|(l, at)| {
                let axis = at.forward().as_vec3();
                lamp(
                    l.color,
                    l.intensity,
                    at,
                    Some((axis, l.inner_angle, l.outer_angle)),
                )
            }))
            .collect(),
        ambient: ambient.map_or(0.0, |a| a.brightness),
    };
    let luminance = |ray: &Ray| -> Option<f32> {
        let mut from = 0.0;
        for _ in 0..=HIDDEN_PASSES {
            let hit = world.bvh.cast(ray, from, f32::INFINITY)?;
            let surface = world.entity(&hit).and_then(|e| surfaces.get(e).ok());
            if let Some((Some(visible), ..)) = surface
                && !visible.get()
            {
                from = hit.t + 1e-3;
                continue;
            }
            if let Some(lighting) = lighting.as_ref().filter(|l| l.lightmapped())
                && let Some((_, Some(mesh), Some(lightmap))) = surface
                && let Some(l) = lightmap_luminance(&hit, mesh, lightmap, &meshes, lighting)
            {
                return Some(l);
            }
            let normal = if hit.normal.dot(ray.dir) > 0.0 {
                -hit.normal
            } else {
                hit.normal
            };
            return Some(cupola_core::lighting::direct_luminance(
                &world.bvh,
                ray.at(hit.t),
                normal,
                &shown,
            ));
        }
        None
    };
    if let Some(ev) = cupola_core::lighting::meter(&view, luminance) {
        exposure.metered = Some(ev);
    }
}

fn lamp(
    colour: Color,
    lumens: f32,
    at: &GlobalTransform,
    spot: Option<(Vec3, f32, f32)>,
) -> CoreLamp {
    let c = colour.to_linear();
    CoreLamp {
        position: at.translation(),
        intensity: Vec3::new(c.red, c.green, c.blue) * lumens / (4.0 * std::f32::consts::PI),
        spot,
    }
}

/// The lightmap's luminance under a hit: its texel at the triangle's UV1 (nearest texel),
/// from the copy [`BakedLighting::luminance`] keeps.
fn lightmap_luminance(
    hit: &cupola_core::geometry::Hit,
    mesh: &Mesh3d,
    lightmap: &Lightmap,
    meshes: &Option<Res<Assets<Mesh>>>,
    lighting: &BakedLighting,
) -> Option<f32> {
    let mesh = meshes.as_ref()?.get(&mesh.0)?;
    let image = lighting.luminance.get(&lightmap.image.id())?;
    let Some(VertexAttributeValues::Float32x2(uv1)) = mesh.attribute(Mesh::ATTRIBUTE_UV_1) else {
        return None;
    };
    let t = hit.triangle as usize;
    let corner = |k: usize| -> Option<usize> {
        match mesh.indices() {
            Some(Indices::U32(i)) => i.get(3 * t + k).map(|&i| i as usize),
            Some(Indices::U16(i)) => i.get(3 * t + k).map(|&i| i as usize),
            None => Some(3 * t + k),
        }
    };
    let (a, b, c) = (corner(0)?, corner(1)?, corner(2)?);
    let uv = |i: usize| uv1.get(i).map(|u| Vec2::from_array(*u));
    let (ua, ub, uc) = (uv(a)?, uv(b)?, uv(c)?);
    let at = ua * (1.0 - hit.u - hit.v) + ub * hit.u + uc * hit.v;
    let r = lightmap.uv_rect;
    image.at(r.min + at * r.size())
}

/// Sets the exposure of every camera that shows the scene (the navigated one, and the other
/// half of a comparison) from the mode, the reading and the preset, less the compensation.
fn expose_camera(
    time: Res<Time>,
    scene: Option<Res<CurrentScene>>,
    lighting: Option<Res<BakedLighting>>,
    mut exposure: ResMut<CameraExposure>,
    mut cameras: Query<(Entity, Option<&mut Exposure>), crate::picking::Picking>,
    mut commands: Commands,
) {
    let preset_ev = scene.as_ref().zip(lighting.as_ref()).and_then(|(s, l)| {
        let (i, _) = l.choice?;
        Some(s.0.lighting.as_ref()?.presets.get(i)?.exposure_ev100 as f32)
    });
    let compensation = lighting.as_ref().map_or(0.0, |l| l.exposure_compensation);
    let want = match exposure.mode {
        ExposureMode::Fixed(ev) => Some(ev),
        ExposureMode::Preset => preset_ev,
        ExposureMode::Auto => match (exposure.metered, exposure.shown) {
            (Some(m), Some(shown)) if !exposure.instant => {
                Some(cupola_core::lighting::adapt(shown, m, time.delta_secs()))
            }
            (Some(m), _) => Some(m),
            // Until the first reading: the preset's.
            (None, shown) => preset_ev.or(shown),
        },
    };
    if !exposure.locked && want.is_some() && want != exposure.shown {
        exposure.shown = want;
    }
    let Some(ev) = exposure.shown.map(|ev| ev - compensation) else {
        return;
    };
    for (e, current) in &mut cameras {
        match current {
            Some(mut x) if x.ev100 != ev => x.ev100 = ev,
            Some(_) => {}
            None => {
                commands.entity(e).insert(Exposure { ev100: ev });
            }
        }
    }
}
