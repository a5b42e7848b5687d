//! Sky luminance models: how bright the sky is in each direction.
//!
//! - [`SkyModel::Uniform`]: the same radiance everywhere (the white furnace, ambient tests).
//! - [`SkyModel::CieOvercast`]: the CIE standard overcast sky (Moon & Spencer 1942, CIE S 011),
//!   `L(θ) = Lz · (1 + 2 cos θ) / 3`, three times brighter at the zenith than at the horizon,
//!   independent of the sun.
//! - [`SkyModel::CieClear`]: the CIE clear sky (CIE 1973; Kittler), with `θ` the element's
//!   zenith angle, `γ` its angle to the sun and `Zs` the sun's zenith angle:
//!   `L / Lz = f(γ)·φ(θ) / (f(Zs)·φ(0))`, `f(x) = 0.91 + 10 e^(−3x) + 0.45 cos²x`,
//!   `φ(θ) = 1 − e^(−0.32 / cos θ)`.
//!
//! Radiance is in cd/m² per colour channel (linear RGB); the ground below the horizon is
//! black, as the model's own fabric and quay bounce the light that reaches them.

use glam::Vec3;
use serde::{Deserialize, Serialize};

/// Which distribution of the sky's luminance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum SkyModel {
    Uniform,
    CieOvercast,
    CieClear,
}

/// A sky: its model and the radiance at the zenith (cd/m², linear RGB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    pub model: SkyModel,
    pub zenith: Vec3,
}

impl Sky {
    /// Radiance seen along `dir` (unit, +Y up); `to_sun` (unit) places the clear sky's
    /// brightening round the sun.
    pub fn radiance(&self, dir: Vec3, to_sun: Vec3) -> Vec3 {
        let cos_theta = dir.y;
        if cos_theta <= 0.0 {
            return Vec3::ZERO;
        }
        let relative = match self.model {
            SkyModel::Uniform => 1.0,
            SkyModel::CieOvercast => (1.0 + 2.0 * cos_theta) / 3.0,
            SkyModel::CieClear => {
                // The indicatrix of an angle given by its cosine: the cosine is at hand, so
                // only the exponential asks for the angle (a bake calls this for every ray
                // that gets out).
                let f = |cos: f32| {
                    let cos = cos.clamp(-1.0, 1.0);
                    0.91 + 10.0 * (-3.0 * cos.acos()).exp() + 0.45 * cos * cos
                };
                let phi = |c: f32| 1.0 - (-0.32 / c.max(1e-3)).exp();
                f(dir.dot(to_sun)) * phi(cos_theta) / (f(to_sun.y) * phi(1.0))
            }
        };
        self.zenith * relative
    }

    /// The horizontal illuminance of the unobstructed sky (lux), `∫ L cos θ dω`, by
    /// quadrature: to set a sky from a measured or standard diffuse illuminance.
    pub fn horizontal_illuminance(&self, to_sun: Vec3) -> Vec3 {
        let (nt, np) = (64, 128);
        let mut sum = Vec3::ZERO;
        for i in 0..nt {
            let theta = (i as f32 + 0.5) / nt as f32 * std::f32::consts::FRAC_PI_2;
            let d_theta = std::f32::consts::FRAC_PI_2 / nt as f32;
            for j in 0..np {
                let phi = (j as f32 + 0.5) / np as f32 * std::f32::consts::TAU;
                let d_phi = std::f32::consts::TAU / np as f32;
                let dir = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    theta.sin() * phi.sin(),
                );
                sum += self.radiance(dir, to_sun) * theta.cos() * theta.sin() * d_theta * d_phi;
            }
        }
        sum
    }

    /// This sky scaled so its horizontal illuminance (green channel) is `lux`.
    pub fn with_horizontal_illuminance(self, lux: f32, to_sun: Vec3) -> Sky {
        let now = self.horizontal_illuminance(to_sun).y.max(1e-9);
        Sky {
            zenith: self.zenith * (lux / now),
            ..self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_uniform_sky_gives_pi_times_its_radiance_on_the_ground() {
        let sky = Sky {
            model: SkyModel::Uniform,
            zenith: Vec3::ONE,
        };
        let e = sky.horizontal_illuminance(Vec3::Y).y;
        assert!((e - std::f32::consts::PI).abs() < 1e-3, "{e}");
    }

    #[test]
    fn the_overcast_sky_is_three_times_brighter_overhead_and_the_clear_sky_round_the_sun() {
        let overcast = Sky {
            model: SkyModel::CieOvercast,
            zenith: Vec3::ONE,
        };
        let horizon = overcast
            .radiance(Vec3::new(1.0, 1e-4, 0.0).normalize(), Vec3::Y)
            .y;
        assert!((horizon - 1.0 / 3.0).abs() < 1e-3, "{horizon}");
        // Its ground illuminance is 7π/9 Lz (the analytic integral).
        let e = overcast.horizontal_illuminance(Vec3::Y).y;
        assert!((e - 7.0 * std::f32::consts::PI / 9.0).abs() < 2e-3, "{e}");
        let clear = Sky {
            model: SkyModel::CieClear,
            zenith: Vec3::ONE,
        };
        let sun = Vec3::new(0.0, 0.5, -0.866).normalize();
        let zenith = clear.radiance(Vec3::Y, sun).y;
        assert!((zenith - 1.0).abs() < 1e-4, "{zenith}");
        let near_sun = clear
            .radiance((sun + Vec3::new(0.05, 0.0, 0.0)).normalize(), sun)
            .y;
        let away = clear
            .radiance(Vec3::new(0.0, 0.5, 0.866).normalize(), sun)
            .y;
        assert!(near_sun > 3.0 * away, "{near_sun} {away}");
    }
}
