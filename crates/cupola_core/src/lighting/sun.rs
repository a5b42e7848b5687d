//! The sun: where it stands for a site and a time, and the light it sends.
//!
//! [`solar_position`] is NREL's Solar Position Algorithm (Reda & Andreas 2004, ±0.0003°)
//! through the `solar-positioning` crate, with ΔT estimated from the date and standard
//! refraction. Azimuth is in degrees clockwise from north, elevation above the horizon; the
//! local frame is Cupola's (x east, y up, −z north).

use glam::Vec3;
use serde::{Deserialize, Serialize};
use solar_positioning::{
    Location, RefractionCorrection, SolarPositions, delta_t, time::JulianDate,
};

/// The sun's disc seen from the earth, radians of radius (0.53° across).
pub const SUN_ANGULAR_RADIUS: f32 = 0.265 * std::f32::consts::PI / 180.0;

/// A moment at the site: a calendar date and a local clock time, with the clock's offset
/// from UTC in hours (e.g. +2 for Crete in winter, +3 in summer).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SiteTime {
    pub year: i32,
    pub month: u32,
    pub day: u32,
    pub hour: u32,
    pub minute: u32,
    pub utc_offset_h: f64,
}

/// The sun's place in the sky, degrees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunPosition {
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

impl SunPosition {
    /// The unit vector towards the sun, local frame.
    pub fn direction(&self) -> Vec3 {
        direction(self.azimuth_deg, self.elevation_deg)
    }
}

/// The unit vector towards a point of the sky at `azimuth_deg` (clockwise from north) and
/// `elevation_deg`, in the local frame.
pub fn direction(azimuth_deg: f64, elevation_deg: f64) -> Vec3 {
    let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
    Vec3::new(
        (az.sin() * el.cos()) as f32,
        el.sin() as f32,
        (-az.cos() * el.cos()) as f32,
    )
}

/// The sun seen from latitude/longitude (degrees, east positive) at `time`.
pub fn solar_position(
    latitude: f64,
    longitude: f64,
    time: SiteTime,
) -> Result<SunPosition, String> {
    let minutes = time.hour as f64 * 60.0 + time.minute as f64 - time.utc_offset_h * 60.0;
    // The UTC date may be the day before or after the local one.
    let day_shift = minutes.div_euclid(24.0 * 60.0) as i64;
    let minutes = minutes.rem_euclid(24.0 * 60.0);
    let (year, month, day) = shift_date(time.year, time.month, time.day, day_shift)?;
    let dt = delta_t::estimate_from_date(year, month).map_err(|e| format!("ΔT: {e}"))?;
    let hour = (minutes / 60.0).floor();
    let minute = (minutes - hour * 60.0).floor();
    let second = (minutes - hour * 60.0 - minute) * 60.0;
    let jd = JulianDate::from_utc(year, month, day, hour as u32, minute as u32, second, dt)
        .map_err(|e| {
            format!(
                "the date {}-{:02}-{:02}: {e}",
                time.year, time.month, time.day
            )
        })?;
    let location = Location {
        latitude,
        longitude,
    };
    let p = SolarPositions::new()
        .at_from_julian(jd, location, 0.0, Some(RefractionCorrection::standard()))
        .map_err(|e| format!("the sun's position: {e}"))?;
    Ok(SunPosition {
        azimuth_deg: p.azimuth(),
        elevation_deg: p.elevation_angle(),
    })
}

fn shift_date(year: i32, month: u32, day: u32, by: i64) -> Result<(i32, u32, u32), String> {
    let days_in = |y: i32, m: u32| match m {
        1 | 3 | 5 | 7 | 8 | 10 | 12 => 31,
        4 | 6 | 9 | 11 => 30,
        2 if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 => 29,
        2 => 28,
        _ => 0,
    };
    if !(1..=12).contains(&month) || day == 0 || day > days_in(year, month) {
        return Err(format!("{year}-{month:02}-{day:02} is not a date"));
    }
    let (mut y, mut m, mut d) = (year, month, day as i64 + by);
    while d < 1 {
        m = if m == 1 { 12 } else { m - 1 };
        y -= (m == 12) as i32;
        d += days_in(y, m) as i64;
    }
    while d > days_in(y, m) as i64 {
        d -= days_in(y, m) as i64;
        m = if m == 12 { 1 } else { m + 1 };
        y += (m == 1) as i32;
    }
    Ok((y, m, d as u32))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sun_over_chania_at_the_june_solstice() {
        // Chania, 21 June 2026: local noon (UTC+3) is near 13:24, the sun then ~78° high
        // (90° − 35.5° + 23.44°) and due south.
        let at = |hour, minute| SiteTime {
            year: 2026,
            month: 6,
            day: 21,
            hour,
            minute,
            utc_offset_h: 3.0,
        };
        let noon = solar_position(35.517, 24.018, at(13, 24)).unwrap();
        assert!((noon.elevation_deg - 77.9).abs() < 0.3, "{noon:?}");
        assert!((noon.azimuth_deg - 180.0).abs() < 5.0, "{noon:?}");
        let morning = solar_position(35.517, 24.018, at(8, 0)).unwrap();
        assert!(
            morning.azimuth_deg < 100.0 && morning.elevation_deg < 35.0,
            "{morning:?}"
        );
        let evening = solar_position(35.517, 24.018, at(19, 0)).unwrap();
        assert!(
            evening.azimuth_deg > 260.0 && evening.elevation_deg < 25.0,
            "{evening:?}"
        );
        // After midnight local time is the day before in UTC.
        let late = solar_position(35.517, 24.018, at(1, 0)).unwrap();
        assert!(late.elevation_deg < -20.0, "{late:?}");
        assert!(
            solar_position(
                35.5,
                24.0,
                SiteTime {
                    day: 31,
                    ..at(12, 0)
                }
            )
            .is_err()
        );
        let up = direction(180.0, 90.0);
        assert!((up - Vec3::Y).length() < 1e-6);
        let south_low = direction(180.0, 0.0);
        assert!((south_low - Vec3::Z).length() < 1e-6, "{south_low}");
    }
}
