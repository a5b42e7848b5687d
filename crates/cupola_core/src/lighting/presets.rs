//! Lighting presets: the conditions a scene is baked under (morning, noon, evening,
//! overcast, lamps at night), as the scene file states them.
//!
//! ```ron
//! lighting: (
//!     site: (latitude: 35.517, longitude: 24.018),
//!     folder: "../assets/neoria/lightmaps",
//!     texels_per_metre: 6.0,
//!     presets: [
//!         (name: "Noon", sun: At((year: 2026, month: 6, day: 21, hour: 13, minute: 24, utc_offset_h: 3.0)),
//!          sun_lux: 90000.0, sky: (model: CieClear, horizontal_lux: 18000.0), exposure_ev100: 14.5),
//!         (name: "Overcast", sun: Off, sky: (model: CieOvercast, horizontal_lux: 12000.0), exposure_ev100: 12.0),
//!         (name: "Lamps", sun: Off, lamps: [(position: (e: …, n: …, h: …), intensity_cd: 800.0)]),
//!     ],
//! )
//! ```
//!
//! The sun stands where NREL's SPA puts it for the site and the local time (`At`), or where
//! the preset says (`Fixed`). A preset's lightmaps are `<folder>/<preset's file name>/<model
//! file stem>.hdr` ([`LightingDef::lightmap_path`]); `cupola bake` writes them.

use super::bake::{Lights, PointLight, SunLight};
use super::sky::{Sky, SkyModel};
use super::sun::{SUN_ANGULAR_RADIUS, SiteTime, SunPosition, direction, solar_position};
use crate::georef::{Enh, Georef};
use glam::Vec3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The scene's lighting: where it stands on the earth and its presets.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightingDef {
    /// Latitude and longitude of the site, for suns placed by date and time.
    #[serde(default)]
    pub site: Option<Site>,
    /// Where the lightmaps are, relative to the scene file.
    #[serde(default = "default_folder")]
    pub folder: PathBuf,
    /// Lightmap resolution on the walls.
    #[serde(default = "default_texels_per_metre")]
    pub texels_per_metre: f64,
    pub presets: Vec<LightingPreset>,
}

fn default_folder() -> PathBuf {
    PathBuf::from("lightmaps")
}

fn default_texels_per_metre() -> f64 {
    6.0
}

/// Latitude and longitude, degrees (north and east positive).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    pub latitude: f64,
    pub longitude: f64,
}

/// Where the sun is in a preset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum SunDef {
    /// No sun (overcast, night).
    Off,
    /// Azimuth (degrees clockwise from north) and elevation.
    Fixed {
        azimuth_deg: f64,
        elevation_deg: f64,
    },
    /// Where the sun stands over the site at this local time.
    At(SiteTime),
}

/// The sky of a preset: its luminance model and the illuminance it gives an open
/// horizontal surface (lux, without the sun).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkyDef {
    pub model: SkyModel,
    pub horizontal_lux: f64,
    /// Linear RGB tint of the sky's light.
    #[serde(default = "white")]
    pub colour: [f32; 3],
}

/// A lamp: a point light, or a spot when it has a target and cone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LampDef {
    pub position: Enh,
    pub intensity_cd: f64,
    #[serde(default = "white")]
    pub colour: [f32; 3],
    /// A spot: the point it aims at and its inner and outer half-angles, degrees.
    #[serde(default)]
    pub spot: Option<SpotDef>,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpotDef {
    pub target: Enh,
    pub inner_deg: f64,
    pub outer_deg: f64,
}

fn white() -> [f32; 3] {
    [1.0, 1.0, 1.0]
}

fn default_sun_lux() -> f64 {
    90_000.0
}

fn default_ev100() -> f64 {
    14.0
}

/// One lighting condition.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LightingPreset {
    pub name: String,
    pub sun: SunDef,
    /// Illuminance of the sun on a surface facing it, lux.
    #[serde(default = "default_sun_lux")]
    pub sun_lux: f64,
    #[serde(default = "white")]
    pub sun_colour: [f32; 3],
    #[serde(default)]
    pub sky: Option<SkyDef>,
    #[serde(default)]
    pub lamps: Vec<LampDef>,
    /// The camera's exposure for this light (EV at ISO 100).
    #[serde(default = "default_ev100")]
    pub exposure_ev100: f64,
}

impl LightingPreset {
    /// The folder name of the preset's lightmaps: its name in lower case, words joined by `-`.
    pub fn file_name(&self) -> String {
        slug(&self.name)
    }

    /// Where the sun stands, if the preset has one.
    pub fn sun_position(&self, site: Option<Site>) -> Result<Option<SunPosition>, String> {
        match self.sun {
            SunDef::Off => Ok(None),
            SunDef::Fixed {
                azimuth_deg,
                elevation_deg,
            } => Ok(Some(SunPosition {
                azimuth_deg,
                elevation_deg,
            })),
            SunDef::At(time) => {
                let site = site.ok_or_else(|| {
                    format!(
                        "preset `{}` places the sun by date and time: the lighting needs a `site`",
                        self.name
                    )
                })?;
                solar_position(site.latitude, site.longitude, time).map(Some)
            }
        }
    }

    /// What the baker lights the scene with (local frame of `georef`).
    pub fn lights(&self, site: Option<Site>, georef: &Georef) -> Result<Lights, String> {
        let sun = self.sun_position(site)?.filter(|p| p.elevation_deg > -1.0);
        let to_sun = sun.map_or(Vec3::Y, |p| p.direction());
        let sun = sun.map(|p| SunLight {
            to_sun: p.direction(),
            illuminance: Vec3::from(self.sun_colour) * self.sun_lux as f32,
            angular_radius: SUN_ANGULAR_RADIUS,
        });
        let sky = self.sky.map(|s| {
            Sky {
                model: s.model,
                zenith: Vec3::from(s.colour),
            }
            .with_horizontal_illuminance(s.horizontal_lux as f32, to_sun)
        });
        let points = self
            .lamps
            .iter()
            .map(|l| {
                let position = georef.to_local(l.position);
                PointLight {
                    position,
                    intensity: Vec3::from(l.colour) * l.intensity_cd as f32,
                    spot: l.spot.map(|s| {
                        let axis = (georef.to_local(s.target) - position).normalize_or(Vec3::NEG_Y);
                        (
                            axis,
                            s.inner_deg.to_radians() as f32,
                            s.outer_deg.to_radians() as f32,
                        )
                    }),
                }
            })
            .collect();
        Ok(Lights {
            sun,
            sky,
            points,
            directional: Vec::new(),
        })
    }
}

/// The name a model's lightmaps and unwrap take: its file's stem.
pub fn model_stem(model: &Path) -> String {
    model
        .file_stem()
        .map_or_else(|| "model".into(), |s| s.to_string_lossy().into_owned())
}

/// A name as a file name: lower case, words joined by `-`.
pub fn slug(name: &str) -> String {
    let mut out = String::new();
    for c in name.chars() {
        if c.is_alphanumeric() {
            out.extend(c.to_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_owned()
}

impl LightingDef {
    pub fn preset(&self, name: &str) -> Option<&LightingPreset> {
        self.presets
            .iter()
            .find(|p| p.name.eq_ignore_ascii_case(name) || p.file_name() == name)
    }

    /// The lightmap of model file `model` under `preset`, for a scene in `base_dir`.
    pub fn lightmap_path(&self, base_dir: &Path, preset: &LightingPreset, model: &Path) -> PathBuf {
        self.lightmap_folder(base_dir)
            .join(preset.file_name())
            .join(format!("{}.hdr", model_stem(model)))
    }

    /// The folder of the scene's lightmaps (and of its models' unwraps), for a scene in
    /// `base_dir`.
    pub fn lightmap_folder(&self, base_dir: &Path) -> PathBuf {
        base_dir.join(&self.folder)
    }

    /// The lightmap of model file `model` under `preset` with hotspot `hotspot` showing its
    /// alternative `alternative` (its name), every other hotspot as it is today:
    /// `<preset>/<hotspot id>--<alternative>/<model>.hdr`.
    pub fn proposal_lightmap_path(
        &self,
        base_dir: &Path,
        preset: &LightingPreset,
        hotspot: &str,
        alternative: &str,
        model: &Path,
    ) -> PathBuf {
        let today = self.lightmap_path(base_dir, preset, model);
        let file = today.file_name().map(ToOwned::to_owned).unwrap_or_default();
        today
            .with_file_name(format!("{}--{}", slug(hotspot), slug(alternative)))
            .join(file)
    }

    /// The direction towards a sun at azimuth/elevation (local frame), for the real-time light.
    pub fn sun_direction(p: SunPosition) -> Vec3 {
        direction(p.azimuth_deg, p.elevation_deg)
    }
}
