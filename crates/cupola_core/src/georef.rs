//! Georeference: how the scene's local render frame sits in the national grid.
//!
//! Survey coordinates are georeferenced (GGRS87 has E ≈ 500 000 m, N ≈ 3 900 000 m).
//! An `f32` has 24 bits of mantissa, so at N ≈ 3.9e6 m its spacing is 0.25 m: it cannot
//! hold millimetres. Everything georeferenced therefore stays in `f64`; the renderer works
//! in a local frame whose origin is the scene's [`Georef::origin`], where `f32` keeps
//! sub-millimetre precision over a monument-sized extent (spacing ≈ 4 µm at 50 m).
//!
//! Axes: the local frame is Bevy's (right-handed, Y up). East maps to +X, north to −Z and
//! height to +Y, a proper rotation, so nothing is mirrored.

use glam::{DVec3, Vec3};
use serde::{Deserialize, Deserializer, Serialize};

/// A point in the scene's coordinate reference system, in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Enh {
    /// Easting.
    #[serde(deserialize_with = "crate::georef::finite")]
    pub e: f64,
    /// Northing.
    #[serde(deserialize_with = "crate::georef::finite")]
    pub n: f64,
    /// Orthometric height.
    #[serde(deserialize_with = "crate::georef::finite")]
    pub h: f64,
}

impl Enh {
    pub const fn new(e: f64, n: f64, h: f64) -> Self {
        Self { e, n, h }
    }

    pub fn is_finite(&self) -> bool {
        self.e.is_finite() && self.n.is_finite() && self.h.is_finite()
    }

    /// The point as an `(E, N, H)` vector.
    pub fn to_dvec3(self) -> DVec3 {
        DVec3::new(self.e, self.n, self.h)
    }
}

/// The scene's coordinate reference system and the georeferenced position of the local origin.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Georef {
    /// Name of the coordinate reference system, shown to users (e.g. "GGRS87 / Greek Grid").
    pub crs: String,
    /// The CRS coordinates of the local frame's origin.
    pub origin: Enh,
}

impl Georef {
    /// A frame with no CRS: local coordinates are shown as they are.
    pub fn local() -> Self {
        Self {
            crs: "local (no georeference)".to_owned(),
            origin: Enh::new(0.0, 0.0, 0.0),
        }
    }

    /// Local render coordinates (f64 for exactness) of a CRS point.
    pub fn to_local_f64(&self, p: Enh) -> DVec3 {
        DVec3::new(
            p.e - self.origin.e,
            p.h - self.origin.h,
            -(p.n - self.origin.n),
        )
    }

    /// Local render coordinates of a CRS point, rounded to `f32` only after the origin is removed.
    pub fn to_local(&self, p: Enh) -> Vec3 {
        self.to_local_f64(p).as_vec3()
    }

    /// CRS coordinates of a local point; the sum is formed in `f64`.
    pub fn to_crs(&self, local: Vec3) -> Enh {
        self.to_crs_f64(local.as_dvec3())
    }

    /// CRS coordinates of a local point given in `f64`.
    pub fn to_crs_f64(&self, local: DVec3) -> Enh {
        Enh::new(
            self.origin.e + local.x,
            self.origin.n - local.z,
            self.origin.h + local.y,
        )
    }
}

/// Deserializes an `f64` that must be finite (RON accepts `inf` and `NaN`).
pub fn finite<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = f64::deserialize(d)?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(serde::de::Error::custom(format!(
            "expected a finite number, found {v}"
        )))
    }
}

/// Formats a coordinate in metres to the millimetre, e.g. `502345.679`.
pub fn format_mm(value: f64) -> String {
    format!("{value:.3}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_millimetres_at_ggrs87_magnitudes() {
        let g = Georef {
            crs: "GGRS87".into(),
            origin: Enh::new(502_000.0, 3_929_000.0, 2.0),
        };
        let p = Enh::new(502_345.678_9, 3_929_012.345_6, 7.891);
        let local = g.to_local(p);
        let back = g.to_crs(local);
        assert!((back.e - p.e).abs() < 5e-5, "{back:?}");
        assert!((back.n - p.n).abs() < 5e-5, "{back:?}");
        assert!((back.h - p.h).abs() < 5e-5, "{back:?}");
        assert_eq!(format_mm(back.e), "502345.679");
        // East is +X, north is −Z, height is +Y.
        let l = g.to_local_f64(Enh::new(502_001.0, 3_929_002.0, 5.0));
        assert_eq!(l, DVec3::new(1.0, 3.0, -2.0));
    }
}
