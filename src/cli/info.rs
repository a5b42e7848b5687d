//! `cupola info FILE`: what a file Cupola reads holds, in plain lines — its kind, its
//! elements, its attributes, its bounds (in the file's frame, and in the CRS where the file
//! is a scene or is georeferenced), the files it needs found or missing, and its warnings.
//!
//! Kinds: a scene (`.ron`: its models, each with its triangles and bounds in the CRS, its
//! survey, viewpoints, hotspots, tour, and each lighting preset's lightmaps found or
//! missing), a glTF model (`.glb`, `.gltf`: nodes, vertices, triangles, the attributes its
//! meshes bring, materials and their textures, the lights it brings), a survey (`.csv`:
//! points, codes, bounds in the CRS, rows that cannot be read), a lightmap (`.hdr`: size and
//! the irradiance it holds). A file that cannot be read is an error naming it and the place.
//!
//! A scanned mesh (`.obj` with its MTL, `.ply`): its format, meshes, vertices, triangles,
//! the attributes it brings (normals, texture coordinates, vertex colours), its bounds in the
//! file's frame (`f64`, as written) and how Cupola reads that frame — CRS coordinates (E, N,
//! H) or local metres with z up — its materials and their textures found or missing.
//!
//! A point cloud (LAS, LAZ, E57, a PLY without faces): its points, colour and intensity,
//! bounds, LAS's scale and offset, and its frame.

use cupola_core::georef::Enh;
use cupola_core::scene::SceneDef;
use glam::{Mat4, Vec3};
use std::fmt::Write as _;
use std::path::Path;

/// What `path` holds, as `cupola info` prints it.
pub fn describe(path: &Path) -> Result<String, String> {
    if !path.exists() {
        return Err(format!("{}: no such file", path.display()));
    }
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "ron" => scene(path),
        "glb" | "gltf" => model(path),
        "ply" if !cupola_core::io::ply::has_faces(path).unwrap_or(true) => cloud(path),
        "obj" | "ply" => scan(path),
        "las" | "laz" | "e57" => cloud(path),
        "csv" => survey(path),
        "hdr" => lightmap(path),
        _ => Err(format!(
            "{}: not a file Cupola reads (a scene .ron, a model .glb, .gltf, .obj or .ply, a \
             point cloud .las, .laz or .e57, a survey .csv, a lightmap .hdr)",
            path.display()
        )),
    }
}

/// Bounds of points, as min and max.
fn bounds(points: impl IntoIterator<Item = Vec3>) -> Option<(Vec3, Vec3)> {
    points.into_iter().fold(None, |b, p| match b {
        None => Some((p, p)),
        Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
    })
}

/// Bounds of CRS points, as min and max.
fn enh_bounds(points: impl IntoIterator<Item = Enh>) -> Option<(Enh, Enh)> {
    points.into_iter().fold(None, |b, q| match b {
        None => Some((q, q)),
        Some((a, b)) => Some((
            Enh::new(a.e.min(q.e), a.n.min(q.n), a.h.min(q.h)),
            Enh::new(b.e.max(q.e), b.n.max(q.n), b.h.max(q.h)),
        )),
    })
}

/// A model's box in the file's own frame, and its size.
fn frame_bounds(lo: glam::DVec3, hi: glam::DVec3) -> String {
    let size = hi - lo;
    format!(
        "  bounds in the file's frame (m): x {:.3} – {:.3}, y {:.3} – {:.3}, z {:.3} – {:.3} ({:.3} × {:.3} × {:.3})",
        lo.x, hi.x, lo.y, hi.y, lo.z, hi.z, size.x, size.y, size.z
    )
}

fn enh_line(lo: Enh, hi: Enh) -> String {
    format!(
        "E {:.3} – {:.3}, N {:.3} – {:.3}, H {:.3} – {:.3}",
        lo.e, hi.e, lo.n, hi.n, lo.h, hi.h
    )
}

/// A glTF model's nodes, elements, attributes, bounds, materials and lights.
fn model(path: &Path) -> Result<String, String> {
    use cupola_core::io::gltf;
    let at = |e: String| format!("{}: {e}", path.display());
    let (converted, _) = cupola_core::io::model::alone(path).map_err(at)?;
    let check = cupola_core::io::model::check_converted(&converted).map_err(at)?;
    let glb = converted.glb.as_path();
    let mut out = String::new();
    let vertices: usize = check.meshes.iter().map(|m| m.mesh.positions.len()).sum();
    writeln!(out, "{}: glTF 2.0 model", path.display()).ok();
    if glb != path {
        let packing = cupola_core::io::unpack::packing(path).map_err(at)?;
        writeln!(
            out,
            "  packed ({}): read through its plain copy {}",
            packing.join(", "),
            glb.display()
        )
        .ok();
    }
    writeln!(
        out,
        "  {} nodes with meshes, {vertices} vertices, {} triangles",
        check.meshes.len(),
        check.triangles
    )
    .ok();
    let count = |f: &dyn Fn(&cupola_core::geometry::Mesh) -> bool| {
        check.meshes.iter().filter(|m| f(&m.mesh)).count()
    };
    let n = check.meshes.len();
    writeln!(
        out,
        "  attributes: POSITION on {n}, NORMAL on {}, TEXCOORD_0 on {}, TEXCOORD_1 on {} of {n} meshes",
        count(&|m| m.normals.len() == m.positions.len()),
        count(&|m| m.uv0.len() == m.positions.len()),
        count(&|m| m.uv1.len() == m.positions.len()),
    )
    .ok();
    if let Some((lo, hi)) = bounds(check.meshes.iter().flat_map(|m| m.mesh.positions.clone())) {
        writeln!(out, "{}", frame_bounds(lo.as_dvec3(), hi.as_dvec3())).ok();
    }
    let materials = gltf::surface_materials(glb).map_err(at)?;
    writeln!(out, "  {} materials", materials.len()).ok();
    for (k, m) in materials.iter().enumerate() {
        let c = m.base_colour;
        let mut line = format!(
            "    {k}: base colour ({:.2}, {:.2}, {:.2})",
            c[0], c[1], c[2]
        );
        if let Some(t) = &m.texture {
            line.push_str(&format!(", texture {}×{}", t.width(), t.height()));
        }
        if m.emission.iter().any(|&e| e > 0.0) {
            let e = m.emission;
            line.push_str(&format!(
                ", glows {:.1} {:.1} {:.1} cd/m²",
                e[0], e[1], e[2]
            ));
            if m.emissive_texture.is_some() {
                line.push_str(" × its texture");
            }
        }
        writeln!(out, "{line}").ok();
    }
    let (lamps, suns) = gltf::model_lights(glb).map_err(at)?;
    if !lamps.is_empty() || !suns.is_empty() {
        writeln!(
            out,
            "  lights (KHR_lights_punctual): {} point or spot, {} directional",
            lamps.len(),
            suns.len()
        )
        .ok();
    }
    for w in &check.warnings {
        writeln!(out, "  warning: {w}").ok();
    }
    Ok(out)
}

/// A point cloud as its file holds it: its points, attributes, bounds (to the millimetre in
/// the file's frame) and LAS's scale and offset.
fn cloud(path: &Path) -> Result<String, String> {
    let at = |e: String| format!("{}: {e}", path.display());
    let c = cupola_core::io::cloud::read(path).map_err(at)?;
    let mut out = String::new();
    writeln!(out, "{}: {} point cloud", path.display(), c.format).ok();
    let has = |n: usize| if n > 0 { "yes" } else { "no" };
    writeln!(
        out,
        "  {} points; colour: {}, intensity: {}",
        c.points.len(),
        has(c.colors.len()),
        has(c.intensity.len())
    )
    .ok();
    let (lo, hi) = c
        .points
        .iter()
        .fold((c.points[0], c.points[0]), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    writeln!(out, "{}", frame_bounds(lo, hi)).ok();
    if let Some(so) = c.scale_offset {
        writeln!(
            out,
            "  stored as integers: x {} × n + {}, y {} × n + {}, z {} × n + {} (read in f64)",
            so[0].0, so[0].1, so[1].0, so[1].1, so[2].0, so[2].1
        )
        .ok();
    }
    let crs =
        cupola_core::io::model::detect_bounds(lo, hi) == cupola_core::io::model::Coordinates::Crs;
    writeln!(
        out,
        "  coordinates: {}",
        if crs {
            "a CRS's (x, y, z = E, N, H)"
        } else {
            "local metres, z up"
        }
    )
    .ok();
    writeln!(
        out,
        "  the walkthrough draws it as points (`cupola view`, or a scene's `models`); `cupola \
         segment` and `cupola develop` mesh a dome's or a vault's cloud"
    )
    .ok();
    for w in &c.warnings {
        writeln!(out, "  warning: {w}").ok();
    }
    Ok(out)
}

/// A scanned mesh as its file holds it, and how Cupola places it.
fn scan(path: &Path) -> Result<String, String> {
    use cupola_core::io::model::{self, Coordinates};
    let at = |e: String| format!("{}: {e}", path.display());
    let m = model::read(path).map_err(at)?;
    let mut out = String::new();
    writeln!(out, "{}: {} mesh", path.display(), m.format).ok();
    let n = m.meshes.len();
    writeln!(
        out,
        "  {n} meshes, {} vertices, {} triangles",
        m.vertex_count(),
        m.triangle_count()
    )
    .ok();
    let count = |f: &dyn Fn(&cupola_core::io::imported::ImportedMesh) -> bool| {
        m.meshes.iter().filter(|x| f(x)).count()
    };
    writeln!(
        out,
        "  attributes: normals on {}, texture coordinates on {}, vertex colours on {} of {n} meshes",
        count(&|x| x.normals.len() == x.positions.len()),
        count(&|x| x.uv.len() == x.positions.len()),
        count(&|x| x.colors.len() == x.positions.len()),
    )
    .ok();
    if let Some((lo, hi)) = m.bounds() {
        writeln!(out, "{}", frame_bounds(lo, hi)).ok();
        match model::detect(&m) {
            Coordinates::Crs => {
                let o = model::origin_for(&m);
                writeln!(
                    out,
                    "  coordinates: a CRS's (x, y, z = E, N, H): {}; opened alone, its local \
                     origin is E {:.0} N {:.0} H {:.0}",
                    enh_line(Enh::new(lo.x, lo.y, lo.z), Enh::new(hi.x, hi.y, hi.z)),
                    o.e,
                    o.n,
                    o.h
                )
                .ok();
            }
            _ => {
                writeln!(
                    out,
                    "  coordinates: local metres, z up (a scene's `models` entry places them; \
                     `coordinates: Some(YUp)` if y is up)"
                )
                .ok();
            }
        }
    }
    writeln!(out, "  {} materials", m.materials.len()).ok();
    for (k, mat) in m.materials.iter().enumerate() {
        let c = mat.base_color;
        let mut line = format!(
            "    {k}: `{}`, base colour ({:.2}, {:.2}, {:.2})",
            mat.name, c[0], c[1], c[2]
        );
        if let Some(t) = &mat.texture {
            line.push_str(&format!(", texture {}", t.display()));
        }
        writeln!(out, "{line}").ok();
    }
    for w in &m.warnings {
        writeln!(out, "  warning: {w}").ok();
    }
    Ok(out)
}

/// A scene's CRS, models in the CRS, survey, viewpoints, hotspots and lightmaps.
fn scene(path: &Path) -> Result<String, String> {
    let s: SceneDef = cupola_core::scene::load(path).map_err(|e| e.to_string())?;
    let g = &s.georeference;
    let mut out = String::new();
    writeln!(out, "{}: scene `{}`", path.display(), s.name).ok();
    writeln!(
        out,
        "  CRS {}, local origin E {:.3} N {:.3} H {:.3}",
        g.crs, g.origin.e, g.origin.n, g.origin.h
    )
    .ok();
    for m in &s.models {
        let file = s.resolve(&m.path);
        if s.is_cloud(m) {
            match cupola_core::io::cloud::bounds(&file) {
                Ok((lo, hi)) => writeln!(
                    out,
                    "  model {}: a point cloud, drawn as points; bounds in its file's frame \
                     {:.3} {:.3} {:.3} to {:.3} {:.3} {:.3}",
                    file.display(),
                    lo.x,
                    lo.y,
                    lo.z,
                    hi.x,
                    hi.y,
                    hi.z
                ),
                Err(e) => writeln!(out, "  model {}: cannot be read: {e}", file.display()),
            }
            .ok();
            continue;
        }
        match s
            .model_file(m)
            .and_then(|glb| cupola_core::io::gltf::check_model(&glb))
        {
            Err(e) if !file.exists() => {
                writeln!(out, "  model {}: missing ({e})", file.display()).ok();
            }
            Err(e) => {
                writeln!(out, "  model {}: cannot be read: {e}", file.display()).ok();
            }
            Ok(check) => {
                let placed: Mat4 = s.placement(m);
                let crs = |p: Vec3| g.to_crs_f64(placed.transform_point3(p).as_dvec3());
                let corners = bounds(check.meshes.iter().flat_map(|n| n.mesh.positions.clone()));
                writeln!(
                    out,
                    "  model {}: {} nodes, {} triangles",
                    file.display(),
                    check.meshes.len(),
                    check.triangles
                )
                .ok();
                if let Some((lo, hi)) = corners {
                    let box_corners = (0..8).map(|k| {
                        Vec3::new(
                            if k & 1 == 0 { lo.x } else { hi.x },
                            if k & 2 == 0 { lo.y } else { hi.y },
                            if k & 4 == 0 { lo.z } else { hi.z },
                        )
                    });
                    if let Some((a, b)) = enh_bounds(box_corners.map(crs)) {
                        writeln!(out, "    bounds in the CRS: {}", enh_line(a, b)).ok();
                    }
                }
                for w in &check.warnings {
                    writeln!(out, "    warning: {w}").ok();
                }
            }
        }
    }
    if let Some(survey) = &s.survey {
        writeln!(
            out,
            "  survey {}: {} points, stated accuracy {} mm",
            s.resolve(&survey.file).display(),
            survey.points.len(),
            survey.accuracy_mm
        )
        .ok();
    }
    writeln!(
        out,
        "  {} viewpoints{}, {} hotspots, a tour of {} stops",
        s.viewpoints.len(),
        s.spawn
            .as_ref()
            .map_or(String::new(), |v| format!(" (spawn: {v})")),
        s.hotspots.len(),
        s.tour.len()
    )
    .ok();
    for (what, target) in [("dome", &s.dome), ("surface to develop", &s.develop)] {
        if let Some(d) = target {
            writeln!(out, "  {what}: node `{}` at 1:{}", d.node, d.scale).ok();
        }
    }
    if let Some(l) = &s.lighting {
        use cupola_core::lighting::{lightmap_path, lit_proposals};
        let proposals = lit_proposals(&s);
        for p in &l.presets {
            // Each model's lightmaps today, and with each proposal that changes the fabric.
            let baked_of = |proposal| {
                let files: Vec<_> = (0..s.models.len())
                    .filter_map(|mi| lightmap_path(&s, p, proposal, mi))
                    .collect();
                (files.iter().filter(|f| baked(f)).count(), files.len())
            };
            let (found, all) = baked_of(None);
            let mut line = format!(
                "  lighting preset `{}`: {found} of {all} model lightmaps baked",
                p.name
            );
            if !proposals.is_empty() {
                let done = proposals
                    .iter()
                    .filter(|q| {
                        let (f, a) = baked_of(Some(**q));
                        f == a
                    })
                    .count();
                line.push_str(&format!(
                    ", and the light of {done} of {} proposals built",
                    proposals.len()
                ));
            }
            if found < all {
                line.push_str(" (run `cupola bake`)");
            }
            writeln!(out, "{line}").ok();
        }
    }
    for w in &s.warnings {
        writeln!(out, "  warning: {w}").ok();
    }
    Ok(out)
}

/// Whether a model's lightmap `path` is baked: its one atlas, or a lightmap per mesh beside
/// it (`<model>.<node>.<mesh>.hdr`).
fn baked(path: &Path) -> bool {
    if path.exists() {
        return true;
    }
    let (Some(dir), Some(stem)) = (path.parent(), path.file_stem()) else {
        return false;
    };
    let prefix = format!("{}.", stem.to_string_lossy());
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.filter_map(Result::ok).any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with(&prefix) && name.ends_with(".hdr")
        })
    })
}

/// A survey's points, codes and bounds in the CRS, and the rows that cannot be read.
fn survey(path: &Path) -> Result<String, String> {
    let file = cupola_core::survey::read_survey(path, true).map_err(|e| e.to_string())?;
    let mut out = String::new();
    writeln!(
        out,
        "{}: survey CSV (id, E, N, H, code){}",
        path.display(),
        if file.had_header { "" } else { ", no header" }
    )
    .ok();
    let mut codes: Vec<&str> = file.points.iter().map(|p| p.code.as_str()).collect();
    codes.sort_unstable();
    codes.dedup();
    writeln!(out, "  {} points, {} codes", file.points.len(), codes.len()).ok();
    if let Some((a, b)) = enh_bounds(file.points.iter().map(|p| p.position)) {
        writeln!(out, "  bounds in the CRS: {}", enh_line(a, b)).ok();
    }
    for s in &file.skipped {
        writeln!(
            out,
            "  warning: line {}{}: {} (row left out)",
            s.line,
            s.column
                .map_or(String::new(), |c| format!(", column `{c}`")),
            s.message
        )
        .ok();
    }
    Ok(out)
}

/// A lightmap's size and the irradiance it holds.
fn lightmap(path: &Path) -> Result<String, String> {
    let map = cupola_core::lighting::read_lightmap(path)?;
    let lit: Vec<f32> = map
        .texels
        .iter()
        .map(|t| cupola_core::lighting::luminance(*t))
        .filter(|&l| l > 0.0)
        .collect();
    let mut out = String::new();
    writeln!(
        out,
        "{}: lightmap (Radiance .hdr, linear irradiance in lux)",
        path.display()
    )
    .ok();
    writeln!(
        out,
        "  {} × {} texels, {} lit ({:.0} %)",
        map.width,
        map.height,
        lit.len(),
        100.0 * lit.len() as f64 / map.texels.len().max(1) as f64
    )
    .ok();
    if !lit.is_empty() {
        let max = lit.iter().copied().fold(0.0f32, f32::max);
        let mean = lit.iter().sum::<f32>() / lit.len() as f32;
        writeln!(
            out,
            "  irradiance of the lit texels: mean {mean:.1} lux, brightest {max:.1} lux"
        )
        .ok();
    }
    Ok(out)
}
