//! `cupola measure`: the Measure window's readings from points given in the scene's CRS, for
//! scripts and for figures to be checked again: polylines, areas on the surface and on their
//! plane, angles, heights above a level, a plane fitted to a region and points' offsets from
//! it. Each point is taken to the nearest surface of the scene (within [`SNAP_M`]), whose
//! triangle gives its normal and, as a pick's does, its uncertainty (half the triangle's
//! longest edge); the readings print, and `-o` writes them as the window's CSV, or as GeoJSON
//! or DXF by the file's extension.

use cupola_core::geometry::{Bvh, Mesh};
use cupola_core::georef::{Enh, Georef, format_mm};
use cupola_core::scene::SceneDef;
use cupola_core::visit::{self, Level, Measurement, MeasurementKind, PickedPoint};
use glam::DVec3;
use std::path::Path;

/// A given point farther than this from every surface is refused.
pub const SNAP_M: f32 = 0.5;

/// What `cupola measure` is asked for: each entry a list of points, `E,N,H` each, separated by
/// spaces or `;`.
#[derive(Debug, Default)]
pub struct Request<'a> {
    pub polylines: &'a [String],
    pub areas: &'a [String],
    pub angles: &'a [String],
    pub heights: &'a [String],
    /// The level heights are read from (H in the CRS).
    pub level: Option<f64>,
    pub planes: &'a [String],
    /// Points read against the plane of the last `planes` entry.
    pub offsets: &'a [String],
    pub output: Option<&'a Path>,
}

/// Points `E,N,H` separated by spaces or `;`.
pub fn parse_points(text: &str) -> Result<Vec<Enh>, String> {
    text.split(|c: char| c == ';' || c.is_whitespace())
        .filter(|s| !s.is_empty())
        .map(|p| {
            let v: Vec<f64> = p
                .split(',')
                .map(|x| x.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| format!("`{p}` is not a point E,N,H in metres"))?;
            match v[..] {
                [e, n, h] if v.iter().all(|x| x.is_finite()) => Ok(Enh::new(e, n, h)),
                _ => Err(format!("`{p}` is not a point E,N,H in metres")),
            }
        })
        .collect()
}

/// The scene's surfaces as they show today, for snapping and for regions.
struct Surface {
    meshes: Vec<Mesh>,
    bvh: Bvh,
    georef: Georef,
}

impl Surface {
    /// What shows with every hotspot today: a proposal the scene hides is not there to snap
    /// to, as in the walkthrough.
    fn of(scene: &SceneDef) -> Result<Surface, String> {
        let placed = cupola_core::restoration::placed_meshes(scene)?;
        let meshes: Vec<Mesh> = cupola_core::restoration::shown_meshes(scene, &placed, None)
            .into_iter()
            .map(|m| m.mesh.clone())
            .collect();
        let refs: Vec<&Mesh> = meshes.iter().collect();
        let bvh = Bvh::build(&refs);
        Ok(Surface {
            meshes,
            bvh,
            georef: scene.georeference.clone(),
        })
    }

    /// `p` on the nearest surface, as a pick there would read it.
    fn pick(&self, p: Enh) -> Result<PickedPoint, String> {
        let local = self.georef.to_local_f64(p);
        let near = self
            .bvh
            .closest_point(local.as_vec3(), SNAP_M)
            .ok_or_else(|| {
                format!(
                    "E {} N {} H {} is more than {SNAP_M} m from every surface of the scene",
                    format_mm(p.e),
                    format_mm(p.n),
                    format_mm(p.h)
                )
            })?;
        let corners = self.meshes[near.mesh as usize].triangle(near.triangle as usize);
        // The given point where it lies within a millimetre of the surface, else its foot.
        let on = if near.distance < 1e-3 {
            local
        } else {
            near.point.as_dvec3()
        };
        Ok(PickedPoint::on_triangle(
            &self.georef,
            on,
            near.normal,
            &corners,
        ))
    }

    fn picks(&self, text: &str) -> Result<Vec<PickedPoint>, String> {
        parse_points(text)?
            .into_iter()
            .map(|p| self.pick(p))
            .collect()
    }

    /// The region inside `points`, seen from the side their surfaces face.
    fn region(&self, points: &[PickedPoint]) -> Result<visit::Region, String> {
        let towards = points
            .iter()
            .map(|p| DVec3::from_array(p.normal))
            .sum::<DVec3>();
        let corners: Vec<Enh> = points.iter().map(|p| p.crs).collect();
        visit::region(&self.bvh, &self.georef, &corners, towards)
    }
}

/// Every reading asked for, in order: polylines, areas, angles, heights, planes' offsets.
pub fn measure(scene: &SceneDef, req: &Request) -> Result<Vec<Measurement>, String> {
    let surface = Surface::of(scene)?;
    let g = &surface.georef;
    let mut out = Vec::new();
    let mut push = |prefix: &str, kind: MeasurementKind| {
        let name = format!("{prefix} {}", out.len() + 1);
        out.push(Measurement { name, kind });
    };
    for text in req.polylines {
        let points = surface.picks(text)?;
        if points.len() < 2 {
            return Err(format!("--polyline `{text}`: two points or more"));
        }
        let reading = visit::polyline(&points);
        push("Polyline", MeasurementKind::Polyline { points, reading });
    }
    for text in req.areas {
        let points = surface.picks(text)?;
        let region = surface
            .region(&points)
            .map_err(|e| format!("--area `{text}`: {e}"))?;
        let reading = visit::area(g, &points, &region);
        push(
            "Area",
            MeasurementKind::Area {
                points,
                reading,
                plane: region.fitted,
            },
        );
    }
    for text in req.angles {
        let Ok([a, vertex, b]) = <[PickedPoint; 3]>::try_from(surface.picks(text)?) else {
            return Err(format!(
                "--angle `{text}`: three points, an arm's end, the vertex, the other end"
            ));
        };
        let reading = visit::angle(&a, &vertex, &b)
            .ok_or_else(|| format!("--angle `{text}`: an arm has no length"))?;
        push(
            "Angle",
            MeasurementKind::Angle {
                a,
                vertex,
                b,
                reading,
            },
        );
    }
    if !req.heights.is_empty() {
        let h = req
            .level
            .ok_or("--height needs --level H (the level's height in the CRS)")?;
        let level = Level {
            name: format!("the level H {}", format_mm(h)),
            h,
            uncertainty_m: 0.0,
        };
        for text in req.heights {
            for point in surface.picks(text)? {
                let reading = visit::height(&point, &level);
                push(
                    "Height",
                    MeasurementKind::Height {
                        point,
                        level: level.clone(),
                        reading,
                    },
                );
            }
        }
    }
    if !req.offsets.is_empty() && req.planes.is_empty() {
        return Err("--offset needs --plane (the region the plane is fitted to)".to_owned());
    }
    let mut plane = None;
    for text in req.planes {
        let region_points = surface.picks(text)?;
        let fitted = surface
            .region(&region_points)
            .map_err(|e| format!("--plane `{text}`: {e}"))?
            .fitted
            .ok_or_else(|| format!("--plane `{text}`: too little surface inside the region"))?;
        println!("Plane of `{text}`: {}", fitted.describe());
        plane = Some((region_points, fitted));
    }
    if let Some((region, fitted)) = plane {
        for text in req.offsets {
            for point in surface.picks(text)? {
                let reading = visit::plane_offset(g, &fitted, &point);
                push(
                    "Offset",
                    MeasurementKind::PlaneOffset {
                        region: region.clone(),
                        plane: fitted.clone(),
                        point,
                        reading,
                    },
                );
            }
        }
    }
    Ok(out)
}

/// `cupola measure`: the readings printed, and written as CSV with `-o`.
pub fn run(scene: &SceneDef, req: &Request) -> Result<(), String> {
    let items = measure(scene, req)?;
    if items.is_empty() {
        return Err(
            "nothing to measure: give --polyline, --area, --angle, --height or --plane".to_owned(),
        );
    }
    for m in &items {
        println!("{}: {}", m.name, describe(&m.kind));
    }
    if let Some(path) = req.output {
        let text = visit::measurements_for_file(&items, &scene.georeference.crs, path);
        cupola_core::io::write_atomic(path, text.as_bytes())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        println!("wrote {} measurements to {}", items.len(), path.display());
    }
    Ok(())
}

/// A reading in words, with its uncertainty.
fn describe(kind: &MeasurementKind) -> String {
    match kind {
        MeasurementKind::Polyline { reading: r, .. } => format!(
            "length {:.4} m, horizontal {:.4} m, ΔH {:+.4} m, ±{:.1} mm",
            r.length_3d,
            r.horizontal,
            r.delta_h,
            r.uncertainty_m * 1e3
        ),
        MeasurementKind::Area {
            reading: r, plane, ..
        } => format!(
            "{:.4} m² on the surface, {:.4} m² on its plane, perimeter {:.4} m, ±{:.4} m², surface over {:.1} % of it{}",
            r.surface_m2,
            r.plane_m2,
            r.perimeter_m,
            r.uncertainty_m2,
            r.coverage * 100.0,
            plane
                .as_ref()
                .map_or_else(String::new, |p| format!("; its plane {}", p.describe()))
        ),
        MeasurementKind::Angle { reading: r, .. } => {
            format!("{:.3}° ±{:.3}°", r.degrees, r.uncertainty_deg)
        }
        MeasurementKind::Height {
            reading: r, level, ..
        } => format!(
            "{:+.4} m above {}, ±{:.1} mm",
            r.height,
            level.name,
            r.uncertainty_m * 1e3
        ),
        MeasurementKind::PlaneOffset { reading: r, .. } => format!(
            "{:+.1} mm from the plane, ±{:.1} mm",
            r.offset_m * 1e3,
            r.uncertainty_m * 1e3
        ),
        other => other.headline(),
    }
}
