//! `cupola reconstruct`: a survey CSV to a model, with a progress bar, the account of every
//! surface (points, fit, RMS) and, given the true surface, the model's distance to it.
//! The same core function runs in the app's Survey window.

use super::progress_bar::run_with_bar;
use cupola_core::geometry::deviation;
use cupola_core::georef::{Enh, Georef};
use cupola_core::progress::Progress;
use cupola_core::survey::read_survey;
use cupola_core::survey::reconstruct::{ReconstructOptions, SurfaceKind, reconstruct};
use std::path::Path;

/// What `cupola reconstruct` was asked for.
pub struct Request<'a> {
    pub survey: &'a Path,
    pub output: &'a Path,
    /// Exactly these levels; `None`: the default, more on curved surfaces.
    pub subdivide: Option<u32>,
    pub truth: Option<&'a Path>,
    pub lenient: bool,
    /// The frame's origin: a scene's georeference, or given, or the survey's middle.
    pub scene: Option<&'a Path>,
    pub origin: Option<&'a str>,
    pub texture: Option<&'a Path>,
    pub tile_m: f64,
    /// `SURFACE=KIND`: surfaces made as a kind whatever their fit finds.
    pub kinds: &'a [String],
}

/// Sampling step of the distance to the truth, metres.
const TRUTH_STEP_M: f32 = 0.1;
/// Farther than this from the truth counts as this far (and is reported as such).
const TRUTH_SEARCH_M: f32 = 1.0;

pub fn run(r: &Request) -> Result<(), String> {
    let start = std::time::Instant::now();
    let file = read_survey(r.survey, r.lenient).map_err(|e| e.to_string())?;
    for s in &file.skipped {
        eprintln!(
            "warning: {}:{}: left out: {}{}",
            r.survey.display(),
            s.line,
            s.column
                .map_or(String::new(), |c| format!("column `{c}`: ")),
            s.message
        );
    }
    let georef = frame(r, &file.points)?;
    println!(
        "{}: {} points{}; frame {} with its origin at E {:.3}, N {:.3}, H {:.3}",
        r.survey.display(),
        file.points.len(),
        if file.skipped.is_empty() {
            String::new()
        } else {
            format!(" ({} rows left out)", file.skipped.len())
        },
        georef.crs,
        georef.origin.e,
        georef.origin.n,
        georef.origin.h
    );
    let defaults = ReconstructOptions::default();
    let options = ReconstructOptions {
        subdivide: r.subdivide.unwrap_or(defaults.subdivide),
        facet_tolerance_m: match r.subdivide {
            Some(_) => None,
            None => defaults.facet_tolerance_m,
        },
        texture_tile_m: r.tile_m,
        kinds: surface_kinds(r.kinds)?,
        ..defaults
    };
    let progress = Progress::default();
    let (rec, seconds) = run_with_bar(
        "reconstruct",
        "fit, triangulate, subdivide",
        &progress,
        || reconstruct(&file.points, &georef, &options, &progress),
    )?;
    let mut rec = rec.map_err(|e| format!("{}: {e}", r.survey.display()))?;
    for w in &rec.warnings {
        eprintln!("warning: {w}");
    }
    for l in &rec.left_out {
        eprintln!("warning: point {} left out: {}", l.id, l.reason);
    }
    for (m, k) in &rec.merged {
        eprintln!("warning: point {m} is within a millimetre of {k}: taken as {k}");
    }
    println!(
        "{:<22} {:>6}  {:<30} {:>9} {:>9} {:>6}",
        "surface", "points", "fit", "RMS", "max", "TIN"
    );
    for s in &rec.surfaces {
        let (fit, rms, max) = s.shape.describe();
        println!(
            "{:<22} {:>6}  {:<30} {:>6.1} mm {:>6.1} mm {:>6}",
            s.surface,
            s.points,
            fit,
            rms * 1e3,
            max * 1e3,
            s.tin_triangles
        );
        if let Some(details) = s.shape.details() {
            println!("{:<22} {:>6}  {details}", "", "");
        }
    }
    rec.lay_out_lightmaps();
    let texture = match r.texture {
        Some(path) => {
            let img = image::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
            let mut png = Vec::new();
            img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
                .map_err(|e| format!("{}: {e}", path.display()))?;
            Some(png)
        }
        None => None,
    };
    let root_name = r
        .output
        .file_stem()
        .map_or("reconstruction".to_owned(), |s| {
            s.to_string_lossy().into_owned()
        });
    let bytes = cupola_core::io::gltf::write_glb(&rec.to_document(&root_name, texture));
    cupola_core::io::write_atomic(r.output, &bytes)
        .map_err(|e| format!("{}: {e}", r.output.display()))?;
    println!(
        "wrote {}: {} nodes ({} reveals), {} triangles after {} subdivision level{}{}; {} of {} points are vertices; {:.2} s",
        r.output.display(),
        rec.nodes.len(),
        rec.reveals.len(),
        rec.triangles,
        rec.levels,
        if rec.levels == 1 { "" } else { "s" },
        if rec.levels > options.subdivide {
            format!(
                " ({} by default; more for the curved surfaces' facets to keep within {:.1} mm)",
                options.subdivide,
                options.facet_tolerance_m.unwrap_or_default() * 1e3
            )
        } else {
            String::new()
        },
        rec.points_used,
        file.points.len(),
        seconds
    );
    if let Some(truth) = r.truth {
        let bvh = cupola_core::survey::reconstruct::truth_today(truth)?;
        let model: Vec<&cupola_core::geometry::Mesh> = rec.nodes.iter().map(|n| &n.mesh).collect();
        let d = deviation(&model, &bvh, TRUTH_STEP_M, TRUTH_SEARCH_M);
        let at = georef.to_crs(d.max_at);
        println!(
            "against {}: RMS {:.1} mm, mean {:.1} mm, max {:.1} mm at E {:.3} N {:.3} H {:.3} ({:.0} m² sampled every {:.0} cm{})",
            truth.display(),
            d.rms * 1e3,
            d.mean * 1e3,
            d.max * 1e3,
            at.e,
            at.n,
            at.h,
            d.area,
            TRUTH_STEP_M * 100.0,
            if d.area_beyond > 0.0 {
                format!("; {:.1} m² farther than {TRUTH_SEARCH_M} m", d.area_beyond)
            } else {
                String::new()
            }
        );
        let bounds = model
            .iter()
            .fold(cupola_core::geometry::Aabb::EMPTY, |b, m| {
                b.union(m.bounds())
            });
        if let Some(hint) = cupola_core::survey::reconstruct::other_frame_hint(
            &d,
            TRUTH_SEARCH_M as f64,
            bounds,
            bvh.bounds(),
        ) {
            eprintln!("warning: {hint}");
        }
    }
    println!("done in {:.1} s", start.elapsed().as_secs_f32());
    Ok(())
}

/// The kinds `--kind SURFACE=KIND` asks for.
fn surface_kinds(
    asked: &[String],
) -> Result<std::collections::BTreeMap<String, SurfaceKind>, String> {
    asked
        .iter()
        .map(|a| {
            let (surface, kind) = a
                .split_once('=')
                .ok_or_else(|| format!("--kind must be SURFACE=KIND, not `{a}`"))?;
            let kind = SurfaceKind::ALL
                .into_iter()
                .find(|k| k.label() == kind.trim())
                .ok_or_else(|| {
                    format!(
                        "--kind {a}: the kind must be one of {}",
                        SurfaceKind::ALL.map(|k| k.label()).join(", ")
                    )
                })?;
            Ok((surface.trim().to_owned(), kind))
        })
        .collect()
}

/// The frame the model is written in.
fn frame(r: &Request, points: &[cupola_core::survey::SurveyPoint]) -> Result<Georef, String> {
    if let Some(scene) = r.scene {
        let def = cupola_core::scene::load(scene).map_err(|e| e.to_string())?;
        return Ok(def.georeference);
    }
    if let Some(text) = r.origin {
        let v: Vec<f64> = text
            .split(',')
            .map(|s| s.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("--origin must be E,N,H in metres, not `{text}`"))?;
        let [e, n, h] = v[..] else {
            return Err(format!("--origin must be E,N,H in metres, not `{text}`"));
        };
        if !(e.is_finite() && n.is_finite() && h.is_finite()) {
            return Err(format!("--origin must be finite, not `{text}`"));
        }
        return Ok(Georef {
            crs: "the survey's".to_owned(),
            origin: Enh::new(e, n, h),
        });
    }
    if points.is_empty() {
        return Err(format!("{}: the file has no points", r.survey.display()));
    }
    // The survey's middle, to the metre, so the origin is easy to write into a scene file.
    let n = points.len() as f64;
    let mean = points.iter().fold(Enh::new(0.0, 0.0, 0.0), |a, p| {
        Enh::new(
            a.e + p.position.e / n,
            a.n + p.position.n / n,
            a.h + p.position.h / n,
        )
    });
    let lowest = points
        .iter()
        .map(|p| p.position.h)
        .fold(f64::INFINITY, f64::min);
    Ok(Georef {
        crs: "the survey's".to_owned(),
        origin: Enh::new(mean.e.round(), mean.n.round(), lowest.floor()),
    })
}
