//! `cupola develop`: segmentation and AMOP within the drawing's error budget
//! ([`cupola_core::dome::budget`]), then the printed outputs of the dome, each phase with a
//! progress bar and its time, then the accuracy summary. A dome whose zones cannot meet the
//! budget is refused, zone by zone, and nothing is written. The app's Dome and Development
//! windows run the same segmentation and development, once each, without the loop.

use super::dome_mesh;
use super::progress_bar::run_with_bar;
use cupola_core::dome::SegmentOptions;
use cupola_core::dome::budget::{WithinBudget, develop_within};
use cupola_core::dome::development::{DevelopOptions, Outputs, Print, write_development};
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
    /// The error allowed on any side of any zone, metres; the scale's graphic tolerance when
    /// `None`.
    pub max_error_m: Option<f64>,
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
        None => match cupola_core::io::gltf::base_color_texture(r.model, &name)
            .map_err(|e| format!("{}: {e}; name the fresco with --fresco", r.model.display()))?
        {
            Some(image) => image,
            // A dome rebuilt from a survey has geometry but no painting: its development is
            // drawn as blank plaster, the zones' outlines and figures still true.
            None => {
                eprintln!(
                    "warning: {}: node `{name}` has no base-colour texture and no --fresco was given: the sheets are drawn blank, with the zones' outlines",
                    r.model.display()
                );
                image::RgbImage::from_pixel(1, 1, image::Rgb([236, 230, 218]))
            }
        },
    };
    let painted = if fresco.width() * fresco.height() > 1 {
        format!("fresco {} × {} px", fresco.width(), fresco.height())
    } else {
        "no fresco (blank sheets)".to_owned()
    };
    println!(
        "{}: node `{name}`, {} vertices, {} triangles; {painted}; 1:{} at {} dpi ({:.0} px per metre)",
        r.model.display(),
        mesh.positions.len(),
        mesh.triangle_count(),
        r.print.scale,
        r.print.dpi,
        r.print.px_per_m()
    );
    let progress = Progress::default();
    let (outcome, develop_s) = run_with_bar(
        "develop",
        "curvature, zones, bands, projection, stitching; zones that miss the budget divided",
        &progress,
        || {
            develop_within(
                &mesh,
                &r.segment,
                &r.develop,
                r.max_error_m,
                &progress,
                |_| {},
            )
        },
    )?;
    let WithinBudget {
        segmentation: seg,
        development: dev,
        budget_m,
        rounds,
    } = outcome.map_err(|e| format!("{}: {e}; nothing was written", r.model.display()))?;
    for (k, round) in rounds.iter().enumerate() {
        let missed: Vec<String> = round.misses.iter().map(|m| m.why(budget_m)).collect();
        println!(
            "round {}: {} zones, worst side {:.1} mm against a budget of {:.1} mm{}",
            k + 1,
            round.zones,
            round.worst_m * 1e3,
            budget_m * 1e3,
            if missed.is_empty() {
                String::new()
            } else {
                format!("; their cells divided for {}", missed.join("; "))
            }
        );
    }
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
        "timings: segmentation and development {develop_s:.2} s in {} round(s) (the last: segmentation {}; development {}); writing {write_s:.2} s; {:.2} s in all",
        rounds.len(),
        timing(&seg.timings),
        timing(&dev.timings),
        start.elapsed().as_secs_f32()
    );
    for f in written {
        println!("wrote {}", f.display());
    }
    Ok(())
}
