//! `cupola develop`: segmentation, AMOP and the printed outputs of a dome, each phase with a
//! progress bar and its time, then the accuracy summary. The same core functions run in the
//! app's Dome window.

use super::dome_mesh;
use super::progress_bar::run_with_bar;
use cupola_core::dome::development::{DevelopOptions, Outputs, Print, develop, write_development};
use cupola_core::dome::{SegmentOptions, segment_dome};
use cupola_core::progress::Progress;
use std::path::Path;

/// What `cupola develop` was asked for.
pub struct Request<'a> {
    pub model: &'a Path,
    pub node: Option<&'a str>,
    pub fresco: Option<&'a Path>,
    pub segment: SegmentOptions,
    pub develop: DevelopOptions,
    pub print: Print,
    pub outputs: Outputs,
    pub output: &'a Path,
}

pub fn run(r: &Request) -> Result<(), String> {
    let start = std::time::Instant::now();
    if !(r.print.dpi.is_finite() && r.print.dpi > 0.0) {
        return Err(format!(
            "--dpi must be a positive number, not {}",
            r.print.dpi
        ));
    }
    let (name, mesh) = dome_mesh(r.model, r.node)?;
    let fresco = match r.fresco {
        Some(path) => image::open(path)
            .map(|i| i.to_rgb8())
            .map_err(|e| format!("{}: {e}", path.display()))?,
        None => cupola_core::io::gltf::base_color_texture(r.model, &name)
            .map_err(|e| format!("{}: {e}; name the fresco with --fresco", r.model.display()))?
            .ok_or_else(|| {
                format!(
                    "{}: node `{name}` has no base-colour texture; name the fresco with --fresco",
                    r.model.display()
                )
            })?,
    };
    println!(
        "{}: node `{name}`, {} vertices, {} triangles; fresco {} × {} px; 1:{} at {} dpi ({:.0} px per metre)",
        r.model.display(),
        mesh.positions.len(),
        mesh.triangle_count(),
        fresco.width(),
        fresco.height(),
        r.print.scale,
        r.print.dpi,
        r.print.px_per_m()
    );
    let progress = Progress::default();
    let (seg, segment_s) = run_with_bar("segment", "curvature, sectors, zones", &progress, || {
        segment_dome(&mesh, &r.segment, &progress)
    })?;
    let seg = seg.map_err(|e| format!("{}: {e}", r.model.display()))?;
    let progress = Progress::default();
    let (dev, develop_s) =
        run_with_bar("develop", "bands, projection, stitching", &progress, || {
            develop(&mesh, &seg, &r.develop, &progress)
        })?;
    let dev = dev.map_err(|e| format!("{}: {e}", r.model.display()))?;
    let bar = super::progress_bar::Bar::new("write", r.outputs.count(&dev));
    let written = write_development(
        &dev,
        &mesh,
        &fresco,
        &r.print,
        r.outputs,
        r.output,
        |path, k, _| {
            bar.step(k, &path.file_name().unwrap_or_default().to_string_lossy());
        },
    )?;
    let write_s = bar.finish();
    let d = dev.distortion();
    println!(
        "{} zones{}; method {:?}, bands {} m",
        seg.zones.len(),
        if dev.islands.len() > seg.zones.len() {
            " and the summit cap"
        } else {
            ""
        },
        r.develop.method,
        dev.band_m
    );
    println!(
        "largest |La − Las| or |Ld − Lds| {:.2} mm ({:.3} mm on paper), over all four sides {:.2} mm; edges: largest linear distortion {:.3} %, RMS {:.3} %; area ratio {:.5}; largest angle change {:.2}°",
        dev.worst_boundary_error() * 1e3,
        dev.worst_boundary_error() * 1e3 / r.print.scale,
        dev.worst_side_error() * 1e3,
        d.max_linear * 100.0,
        d.rms_linear * 100.0,
        d.area_ratio,
        d.max_angle_deg
    );
    let faults: usize = dev
        .islands
        .iter()
        .map(|i| i.check.inverted + i.check.crossings)
        .sum();
    let folded: usize = dev.islands.iter().map(|i| i.check.folded_on_dome).sum();
    println!(
        "overlaps: {}; {folded} triangles folded on the model itself",
        if faults == 0 {
            "none".to_string()
        } else {
            format!("{faults} faults (see development.csv)")
        }
    );
    let timing = |t: &[(String, f64)]| {
        t.iter()
            .map(|(what, s)| format!("{what} {s:.3} s"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "timings: segmentation {segment_s:.2} s ({}); development {develop_s:.2} s ({}); writing {write_s:.2} s; {:.2} s in all",
        timing(&seg.timings),
        timing(&dev.timings),
        start.elapsed().as_secs_f32()
    );
    for f in written {
        println!("wrote {}", f.display());
    }
    Ok(())
}
