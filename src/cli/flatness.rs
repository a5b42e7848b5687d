//! `cupola flatness`: a surface's lean and flatness against its best-fit plane or cylinder
//! ([`cupola_core::visit::flatness`]): a node of the scene's model, or the region of it inside
//! a polygon of CRS points; the fit and the distances printed with their histogram, and with
//! `-o` the false-colour map as a PNG with its legend in millimetres.

use cupola_core::scene::SceneDef;
use cupola_core::visit::{self, Primitive};
use std::path::Path;

/// Reads node `node` of `scene` (its state today) against `primitive`, inside `region` when
/// given; writes the map to `output` when given.
pub fn run(
    scene: &SceneDef,
    node: &str,
    primitive: Primitive,
    region: Option<&str>,
    facing: Option<&str>,
    output: Option<&Path>,
) -> Result<(), String> {
    let facing = facing.map(parse_facing).transpose()?;
    let placed = cupola_core::restoration::placed_meshes(scene)?;
    let meshes: Vec<_> = placed
        .iter()
        .filter(|m| m.name == node)
        .map(|m| &m.mesh)
        .collect();
    if meshes.is_empty() {
        let mut names: Vec<&str> = placed.iter().map(|m| m.name.as_str()).collect();
        names.dedup();
        return Err(format!(
            "the scene has no node `{node}`; it has: {}",
            names.join(", ")
        ));
    }
    let region = region.map(super::measure::parse_points).transpose()?;
    let f = visit::flatness(
        &meshes,
        &scene.georeference,
        primitive,
        region.as_deref(),
        facing,
    )
    .ok_or_else(|| format!("`{node}`: too little surface to fit a {primitive:?}"))?;
    println!("{node}: {}", f.describe());
    if facing.is_none() && f.rms_m > 0.1 {
        eprintln!(
            "warning: `{node}` lies {:.0} mm from its fit on average: it may hold faces looking \
             both ways (a wall's two faces, a vault's intrados and extrados); give --facing",
            f.rms_m * 1000.0
        );
    }
    for b in f.bins() {
        println!(
            "  {:+7.1} to {:+7.1} mm  {:8.3} m²  {}",
            b.lo_m * 1000.0,
            b.hi_m * 1000.0,
            b.area_m2,
            "#".repeat((b.share * 40.0).round() as usize)
        );
    }
    if let Some(path) = output {
        let png = visit::flatness_png(&meshes, &f, 1600);
        cupola_core::io::write_atomic(path, &png)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// `--facing`: the way the faces to read look — a compass word, an azimuth in degrees, `up`
/// or `down` — as a unit vector in the local frame (east +X, up +Y, north −Z).
pub fn parse_facing(text: &str) -> Result<glam::DVec3, String> {
    let level = |deg: f64| {
        let a = deg.to_radians();
        glam::DVec3::new(a.sin(), 0.0, -a.cos())
    };
    match text.to_ascii_lowercase().as_str() {
        "up" => Ok(glam::DVec3::Y),
        "down" => Ok(-glam::DVec3::Y),
        other => super::drawing::parse_side(other).map(level).map_err(|_| {
            format!("`{text}` is not a facing: north, east, south, west, up, down or an azimuth")
        }),
    }
}
