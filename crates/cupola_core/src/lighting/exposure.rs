//! Exposure as an eye or a camera takes it: the light in view metered, the exposure that
//! shows it well, and the eye's adaptation towards it over a second or two.
//!
//! Metering ([`meter`]) casts a centre-weighted pattern of rays through the view
//! ([`metering_pattern`]) and asks the caller for the luminance a white diffuse surface shows
//! where each ray lands (`E/π`, cd/m² — what a lightmap holds, or [`direct_luminance`] of the
//! lights a real-time renderer shows). It meters incident light, as a hand-held meter does, not the surfaces' tones: a
//! limestone wall comes out pale and a cement patch dark under the same light, instead of
//! both being pulled to one grey. Rays that reach the sky are not metered (the sky behind the
//! model is a backdrop, not light). The exposure ([`ev100_for`]) is the one that shows the
//! log-average of those luminances at [`KEY`] × [`key`] of display white (the key a little
//! lower in the dark, as an eye sees a dim hall), in Bevy's convention: a radiance `L` shows
//! as `L / (1.2 · 2^EV100)` of white. Deep shadow counts no darker than
//! [`SHADOW_FLOOR_STOPS`] below the brightest light metered, so a black corner cannot flood
//! the picture.
//!
//! [`adapt`] moves the exposure shown towards the metered one as an eye does: quickly when
//! the view gets brighter ([`BRIGHTENING_SECS`]), more slowly into the dark
//! ([`DARKENING_SECS`]). Exposures stay within [`EV100_RANGE`].
//!
//! Limits: a view that shows only sky keeps the exposure it had; the meter samples the view
//! with [`PATTERN_COLUMNS`] × [`PATTERN_ROWS`] rays, so a small bright window in a dark view
//! counts by the share of rays it catches.

use crate::geometry::bvh::{Bvh, Ray};
use crate::lighting::bake::{PointLight, SunLight};
use crate::visit::CameraView;
use glam::{Vec2, Vec3};

/// What the log-average light metered shows at on a white surface, as a share of display
/// white before tone mapping, times [`key`]. Above 1 because the tone mapping (Bevy's
/// TonyMcMapface) rolls the highlights off; chosen so that a sunlit quay meters as the
/// exposures the bundled presets were given by eye (EV 12.5 at noon), which a stone wall
/// takes unclipped.
pub const KEY: f32 = 3.2;

/// The key of a view whose log-average luminance is `l` (cd/m²): lower in the dark, so a dim
/// hall is shown a little darker than the sunlit quay, as an eye sees it, instead of equally
/// bright — Krawczyk, Myszkowski and Seidel's automatic key, `1.03 − 2 / (2 + log₁₀(L + 1))`
/// ("Lightness perception in tone reproduction for high dynamic range images", Eurographics
/// 2005, eq. 11).
pub fn key(l: f32) -> f32 {
    1.03 - 2.0 / (2.0 + (l.max(0.0) + 1.0).log10())
}

/// Stops below the brightest light metered under which a sample counts as that floor.
pub const SHADOW_FLOOR_STOPS: f32 = 8.0;

/// The exposures an eye or camera can take: a night lit by lamps to a sunlit quay.
pub const EV100_RANGE: (f32, f32) = (-2.0, 17.0);

/// Time constant (s) of adapting to a brighter view (the exposure rises).
pub const BRIGHTENING_SECS: f32 = 0.35;

/// Time constant (s) of adapting to a darker view (the exposure falls): walking from the
/// sun into a hall, most of the way in about two seconds.
pub const DARKENING_SECS: f32 = 0.8;

/// Rays across and down the metering pattern.
pub const PATTERN_COLUMNS: u32 = 32;
pub const PATTERN_ROWS: u32 = 18;

/// The metering pattern over a viewport: pixel positions (from the top-left) and weights,
/// centre-weighted as a camera meters (the middle counts about four times the corners).
pub fn metering_pattern(viewport: Vec2) -> Vec<(Vec2, f32)> {
    let mut out = Vec::with_capacity((PATTERN_COLUMNS * PATTERN_ROWS) as usize);
    for j in 0..PATTERN_ROWS {
        for i in 0..PATTERN_COLUMNS {
            let s = (i as f32 + 0.5) / PATTERN_COLUMNS as f32;
            let t = (j as f32 + 0.5) / PATTERN_ROWS as f32;
            // Distance from the centre, 1 at the middle of each edge.
            let r2 = (2.0 * s - 1.0).powi(2) + (2.0 * t - 1.0).powi(2);
            let weight = 0.25 + (-r2 / 0.5).exp();
            out.push((Vec2::new(s * viewport.x, t * viewport.y), weight));
        }
    }
    out
}

/// The exposure (EV100) that shows the weighted luminances `samples` (cd/m² of a white
/// diffuse surface, with their weights) as the module doc says; `None` when none is metered.
pub fn ev100_for(samples: &[(f32, f32)]) -> Option<f32> {
    let brightest = samples
        .iter()
        .filter(|(w, l)| *w > 0.0 && l.is_finite())
        .map(|(_, l)| *l)
        .fold(0.0f32, f32::max);
    if brightest <= 0.0 {
        return None;
    }
    let floor = brightest * (-SHADOW_FLOOR_STOPS).exp2();
    let (mut sum, mut weights) = (0.0f64, 0.0f64);
    for &(w, l) in samples {
        if w > 0.0 && l.is_finite() {
            sum += w as f64 * (l.max(floor) as f64).log2();
            weights += w as f64;
        }
    }
    let log_average = (sum / weights) as f32;
    // L̄ / (1.2 · 2^EV) = KEY · key(L̄).
    let ev = log_average - (1.2 * KEY * key(log_average.exp2())).log2();
    Some(ev.clamp(EV100_RANGE.0, EV100_RANGE.1))
}

/// Meters `view`: each ray of the [`metering_pattern`] given to `luminance`, which says what
/// a white diffuse surface shows where it lands (`None` where it reaches the sky); the
/// exposure of [`ev100_for`].
pub fn meter(view: &CameraView, mut luminance: impl FnMut(&Ray) -> Option<f32>) -> Option<f32> {
    let samples: Vec<(f32, f32)> = metering_pattern(view.viewport)
        .into_iter()
        .filter_map(|(pixel, w)| luminance(&view.ray(pixel)).map(|l| (w, l)))
        .collect();
    ev100_for(&samples)
}

/// The exposure shown `dt` seconds after `shown`, adapting towards `target` as an eye does.
pub fn adapt(shown: f32, target: f32, dt: f32) -> f32 {
    if !shown.is_finite() {
        return target;
    }
    let tau = if target > shown {
        BRIGHTENING_SECS
    } else {
        DARKENING_SECS
    };
    let k = 1.0 - (-dt.max(0.0) / tau).exp();
    shown + (target - shown) * k
}

/// The luminance of a linear RGB colour: its Rec. 709 weighting.
pub fn luminance(c: Vec3) -> f32 {
    c.dot(Vec3::new(0.2126, 0.7152, 0.0722))
}

/// The lights a real-time renderer shows, as the meter reads them: directional lights (the
/// sun, and any a model brings), point and spot lamps, and an even ambient light.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ShownLights {
    pub suns: Vec<SunLight>,
    pub lamps: Vec<PointLight>,
    /// The luminance the ambient light gives a white diffuse surface, cd/m².
    pub ambient: f32,
}

/// The luminance (cd/m², `E/π`) a white diffuse surface at `p` with unit normal `n` shows
/// under `lights` as a real-time renderer lights it: the directional lights and the lamps
/// direct, with their shadows (rays through `bvh`), and the ambient light even ([`luminance`]
/// of their colour).
pub fn direct_luminance(bvh: &Bvh, p: Vec3, n: Vec3, lights: &ShownLights) -> f32 {
    // Off the surface, so the ray does not hit the face it leaves.
    let reach = bvh.bounds().size().length().max(1.0);
    let from = p + n * (1e-4 * reach).max(1e-3);
    let mut lux = 0.0f32;
    for sun in &lights.suns {
        let cos = n.dot(sun.to_sun);
        if cos > 0.0 && !bvh.occluded(&Ray::new(from, sun.to_sun), 0.0, 2.0 * reach) {
            lux += cos * luminance(sun.illuminance);
        }
    }
    for lamp in &lights.lamps {
        let d = lamp.position - from;
        let r = d.length().max(1e-3);
        let dir = d / r;
        let cos = n.dot(dir);
        if cos <= 0.0 || bvh.occluded(&Ray::new(from, dir), 0.0, r - 1e-3) {
            continue;
        }
        let cone = lamp.spot.map_or(1.0, |(axis, inner, outer)| {
            let a = (-dir).dot(axis).clamp(-1.0, 1.0).acos();
            ((outer - a) / (outer - inner).max(1e-6)).clamp(0.0, 1.0)
        });
        lux += luminance(lamp.intensity) * cos * cone / (r * r);
    }
    lux / std::f32::consts::PI + lights.ambient
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_even_light_is_shown_at_the_key() {
        for l in [0.5f32, 30.0, 4000.0] {
            let ev = ev100_for(&[(1.0, l), (2.0, l)]).unwrap();
            let shown = l / (1.2 * ev.exp2());
            assert!((shown - KEY * key(l)).abs() < 1e-3, "{l}: {shown}");
        }
        // The dark a little darker than the bright, not pulled to one grey.
        assert!(key(100.0) < 0.8 * key(30000.0));
        assert_eq!(ev100_for(&[]), None);
        assert_eq!(ev100_for(&[(1.0, 0.0)]), None);
    }

    #[test]
    fn deep_shadow_counts_no_darker_than_the_floor() {
        let lit = ev100_for(&[(1.0, 1000.0), (1.0, 1000.0 / 256.0)]).unwrap();
        let black = ev100_for(&[(1.0, 1000.0), (1.0, 0.0)]).unwrap();
        assert!((lit - black).abs() < 1e-4, "{lit} {black}");
    }

    #[test]
    fn adapting_goes_most_of_the_way_in_two_seconds_and_never_past() {
        let (sun, hall) = (12.5f32, 8.0f32);
        let mut ev = sun;
        for _ in 0..120 {
            ev = adapt(ev, hall, 1.0 / 60.0);
            assert!(ev >= hall);
        }
        assert!(ev - hall < 0.4, "{ev}");
        // Back into the sun, faster.
        let mut back = hall;
        for _ in 0..60 {
            back = adapt(back, sun, 1.0 / 60.0);
        }
        assert!(sun - back < 0.3, "{back}");
    }

    #[test]
    fn direct_light_is_shadowed_and_falls_off() {
        use crate::geometry::Mesh;
        // A floor 10 m square at y = 0 and a roof over its west half at y = 3.
        let quad = |y: f32, x0: f32, x1: f32| Mesh {
            positions: vec![
                Vec3::new(x0, y, -5.0),
                Vec3::new(x1, y, -5.0),
                Vec3::new(x1, y, 5.0),
                Vec3::new(x0, y, 5.0),
            ],
            indices: vec![0, 2, 1, 0, 3, 2],
            ..Default::default()
        };
        let (floor, roof) = (quad(0.0, -5.0, 5.0), quad(3.0, -5.0, 0.0));
        let bvh = Bvh::build(&[&floor, &roof]);
        let lights = ShownLights {
            suns: vec![SunLight {
                to_sun: Vec3::Y,
                illuminance: Vec3::splat(1000.0),
                angular_radius: 0.0,
            }],
            lamps: vec![PointLight {
                position: Vec3::new(-2.0, 2.0, 0.0),
                intensity: Vec3::splat(400.0),
                spot: None,
            }],
            ambient: 5.0,
        };
        let pi = std::f32::consts::PI;
        let open = direct_luminance(&bvh, Vec3::new(3.0, 0.0, 0.0), Vec3::Y, &lights);
        let lamp_there = 400.0 * 2.0 / (29.0f32).powf(1.5);
        assert!(
            (open - (1000.0 + lamp_there) / pi - 5.0).abs() < 0.1,
            "{open}"
        );
        let covered = direct_luminance(&bvh, Vec3::new(-2.0, 0.0, 0.0), Vec3::Y, &lights);
        // The ray leaves a millimetre off the floor: within 0.2 %.
        assert!(
            (covered - (400.0 / 4.0) / pi - 5.0).abs() < 0.1,
            "{covered}"
        );
    }

    #[test]
    fn the_pattern_weighs_the_centre_most() {
        let p = metering_pattern(Vec2::new(1280.0, 720.0));
        assert_eq!(p.len(), (PATTERN_COLUMNS * PATTERN_ROWS) as usize);
        let centre = p
            .iter()
            .min_by(|a, b| {
                let d = |q: &(Vec2, f32)| q.0.distance(Vec2::new(640.0, 360.0));
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let corner = p[0];
        assert!(centre.1 > 3.0 * corner.1, "{} {}", centre.1, corner.1);
    }
}
