//! The study's false-colour scales and zone colours, shared by printed images and the app.
//!
//! [`ColourScale`] is the diverging map of the dome study: negative values in blues,
//! positive in reds, and |v| within the developable band (a share of the range,
//! [`DEVELOPABLE_SHARE`]) in green, the "locally developable" areas of the study's Figure 6.
//! The range is the 95th percentile of |v| by area, so a few wild vertices at the rims do not
//! wash the map out. [`zone_colour`] gives neighbouring zones distinct hues.

/// Share of the range around zero drawn green, as developable.
pub const DEVELOPABLE_SHARE: f64 = 0.04;

/// The smallest |v| below which the share `q` of the weight of `values` lies (finite values
/// with a positive weight only); `None` when there are none.
pub fn abs_percentile(values: &[f64], weights: &[f64], q: f64) -> Option<f64> {
    let mut pairs: Vec<(f64, f64)> = values
        .iter()
        .zip(weights)
        .filter(|(v, w)| v.is_finite() && **w > 0.0)
        .map(|(v, w)| (v.abs(), *w))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let total: f64 = pairs.iter().map(|p| p.1).sum();
    let mut acc = 0.0;
    for (v, w) in &pairs {
        acc += w;
        if acc >= q * total {
            return Some(*v);
        }
    }
    pairs.last().map(|p| p.0)
}

/// A diverging colour scale for a signed field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColourScale {
    /// |v| at which the colours saturate.
    pub max: f64,
    /// |v| up to which a value counts as zero (green).
    pub developable: f64,
}

impl ColourScale {
    /// The scale for `values` weighted by `weights` (vertex areas): 95th percentile of |v|.
    pub fn for_values(values: &[f64], weights: &[f64]) -> ColourScale {
        let max = abs_percentile(values, weights, 0.95).unwrap_or(1.0);
        let max = if max > 0.0 { max } else { 1.0 };
        ColourScale {
            max,
            developable: DEVELOPABLE_SHARE * max,
        }
    }

    /// Linear RGB in [0, 1].
    pub fn colour(&self, v: f64) -> [f32; 3] {
        if !v.is_finite() {
            return [0.5, 0.5, 0.5];
        }
        if v.abs() <= self.developable {
            return [0.10, 0.62, 0.18];
        }
        let t = ((v.abs() - self.developable) / (self.max - self.developable).max(1e-30))
            .clamp(0.0, 1.0) as f32;
        let (light, dark) = if v > 0.0 {
            ([1.0, 0.85, 0.62], [0.70, 0.02, 0.02])
        } else {
            ([0.70, 0.85, 1.0], [0.02, 0.10, 0.62])
        };
        [0, 1, 2].map(|i| light[i] + (dark[i] - light[i]) * t)
    }
}

/// A distinct hue per zone (golden-ratio steps round the colour wheel), linear RGB.
pub fn zone_colour(zone: usize) -> [f32; 3] {
    let h = (zone as f32 * 0.618_034).fract();
    let s = if zone.is_multiple_of(2) { 0.55 } else { 0.38 };
    let v = if zone.is_multiple_of(3) { 0.92 } else { 0.78 };
    hsv(h, s, v)
}

fn hsv(h: f32, s: f32, v: f32) -> [f32; 3] {
    let i = (h * 6.0).floor();
    let f = h * 6.0 - i;
    let (p, q, t) = (v * (1.0 - s), v * (1.0 - s * f), v * (1.0 - s * (1.0 - f)));
    match i as i32 % 6 {
        0 => [v, t, p],
        1 => [q, v, p],
        2 => [p, v, t],
        3 => [p, q, v],
        4 => [t, p, v],
        _ => [v, p, q],
    }
}

/// Turns a linear colour into the `[f32; 4]` vertex colour the app uploads.
pub fn rgba(c: [f32; 3]) -> [f32; 4] {
    [c[0], c[1], c[2], 1.0]
}
