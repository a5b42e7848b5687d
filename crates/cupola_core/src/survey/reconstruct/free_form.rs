//! The free-form fallback: a surface no fit describes within tolerance (a deformed vault, a
//! bulging wall) is triangulated over the smooth surface nearest it — its plane, or the vault
//! or dome a spline profile sweeps ([`super::swept`]) — and refined on a thin-plate spline
//! of the points' offsets from that surface ([`crate::geometry::ThinPlate`]), so new
//! vertices follow the surveyed bulges smoothly and the model still passes through every
//! surveyed point.
//!
//! Limits: beyond [`FreeForm::MAX_SPLINE_POINTS`] points the spline is not built (its dense
//! solve grows with the cube) and midpoints take the mean offset of their edge's ends; the
//! normals are the base surface's.

use super::fit::Plane;
use super::swept::Swept;
use crate::geometry::ThinPlate;
use glam::{DVec2, DVec3};

/// The smooth surface a free-form one is charted over.
#[derive(Clone, Debug, PartialEq)]
pub enum Base {
    Plane(Plane),
    Swept(Swept),
}

/// A free-form surface: its base and the spline of the points' offsets from it.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeForm {
    pub base: Base,
    offsets: Option<ThinPlate>,
}

impl FreeForm {
    pub const MAX_SPLINE_POINTS: usize = 1500;

    /// The free-form surface through `points` over `base`.
    pub fn new(base: Base, points: &[DVec3]) -> FreeForm {
        let mut f = FreeForm {
            base,
            offsets: None,
        };
        if points.len() <= Self::MAX_SPLINE_POINTS {
            let c: Vec<DVec3> = points.iter().map(|&p| f.coordinates(p)).collect();
            let chart: Vec<DVec2> = c.iter().map(|c| c.truncate()).collect();
            let w: Vec<f64> = c.iter().map(|c| c.z).collect();
            f.offsets = ThinPlate::fit(&chart, &w, 0.0);
        }
        f
    }

    /// `(chart x, chart y, offset from the base)` of `p`.
    fn coordinates(&self, p: DVec3) -> DVec3 {
        match &self.base {
            Base::Plane(pl) => pl.plane_coordinates(p).extend(pl.distance(p)),
            Base::Swept(s) => s.coordinates(p),
        }
    }

    fn point_at(&self, c: DVec3) -> DVec3 {
        match &self.base {
            Base::Plane(pl) => pl.origin + pl.u * c.x + pl.v * c.y + pl.normal * c.z,
            Base::Swept(s) => s.point_at(c),
        }
    }

    pub fn chart(&self, p: DVec3) -> DVec2 {
        self.coordinates(p).truncate()
    }

    /// The point between `a` and `b`: halfway in the chart, on the spline.
    pub fn between(&self, a: DVec3, b: DVec3) -> DVec3 {
        let (ca, cb) = (self.coordinates(a), self.coordinates(b));
        let mid = match &self.base {
            Base::Plane(_) => (ca + cb) * 0.5,
            Base::Swept(s) => s.midway(ca, cb),
        };
        let w = self
            .offsets
            .as_ref()
            .map_or(mid.z, |s| s.value(mid.truncate()));
        self.point_at(mid.truncate().extend(w))
    }

    /// `p` moved onto the free-form surface along the base's normal: its chart position kept,
    /// its offset the spline's there (the mean of `a`'s and `b`'s without a spline).
    pub fn project(&self, p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
        let c = self.coordinates(p);
        let w = match &self.offsets {
            Some(s) => s.value(c.truncate()),
            None => 0.5 * (self.coordinates(a).z + self.coordinates(b).z),
        };
        self.point_at(c.truncate().extend(w))
    }

    /// The base surface's unit normal at `p` (its plane's, or away from the star centre).
    pub fn normal(&self, p: DVec3) -> DVec3 {
        match &self.base {
            Base::Plane(pl) => pl.normal,
            Base::Swept(s) => s.normal(p),
        }
    }

    /// The signed distance of `p` from the free-form surface, along the base's normal.
    pub fn offset(&self, p: DVec3) -> f64 {
        let c = self.coordinates(p);
        let on = self.offsets.as_ref().map_or(0.0, |s| s.value(c.truncate()));
        match &self.base {
            Base::Plane(_) => c.z - on,
            // `w` runs along the star centre's ray; the difference is turned like the base's.
            Base::Swept(s) => {
                let d = s.distance(p);
                if c.z.abs() > 1e-12 {
                    d * (c.z - on) / c.z
                } else {
                    -on
                }
            }
        }
    }
}
