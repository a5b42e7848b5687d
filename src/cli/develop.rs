//! `cupola develop`: a painted surface's development within the drawing's error budget —
//! a dome by segmentation and AMOP ([`cupola_core::dome::budget`]), a vault or any other
//! surface web by web ([`cupola_core::dome::vault`]) — then its printed outputs, each phase
//! with a progress bar and its time, then the accuracy summary. A surface whose zones cannot
//! meet the budget is refused, zone by zone, and nothing is written. The app's Development
//! tab runs the same loop ([`crate::dome::development`]).

use super::dome_mesh;
use super::progress_bar::run_with_bar;
use cupola_core::dome::budget::{Budget, BudgetError, Round, WithinBudget, budget, develop_within};
use cupola_core::dome::cone::{ConeDevelopment, develop_cone, reads_as_developable};
use cupola_core::dome::development::{
    DevelopOptions, Development, Outputs, Print, write_development,
};
use cupola_core::dome::vault::{
    VaultDevelopment, WebKind, ZoneMethod, develop_vault, reads_as_vault,
};
use cupola_core::dome::{SegmentError, SegmentOptions};
use cupola_core::geometry::Mesh;
use cupola_core::progress::Progress;
use std::path::Path;

/// What kind of surface to develop it as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceChoice {
    /// A drum, cone or frustum where its profile is straight and it unrolls within the
    /// budget; else a vault where most of it lies on level cylinders or it has no closed
    /// horizontal section; a dome otherwise.
    Auto,
    Dome,
    Vault,
    Cone,
}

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
    /// The most a length may stretch, a fraction; 10 % (`budget::MAX_DISTORTION`) when `None`.
    pub max_distortion: Option<f64>,
    pub surface: SurfaceChoice,
}

/// A development made within its budget, whichever way, and what to say of it.
struct Made {
    development: Development,
    rounds: Vec<Round>,
    budget: Budget,
    /// The zones' line of the summary.
    zones: String,
    /// Why the summit cap asked for was developed in gores, where it was.
    cap_in_gores: Option<String>,
    /// The last round's segmentation phases (a dome's).
    segment_timings: Vec<(String, f64)>,
}

pub fn run(r: &Request) -> Result<(), String> {
    let start = std::time::Instant::now();
    if !(r.print.dpi.is_finite() && r.print.dpi > 0.0) {
        return Err(format!(
            "--dpi must be a positive number, not {}",
            r.print.dpi
        ));
    }
    let super::DomeMesh { glb, name, mesh } = dome_mesh(r.model, r.node)?;
    let read_s = start.elapsed().as_secs_f64();
    let fresco = match r.fresco {
        Some(path) => image::open(path)
            .map(|i| i.to_rgb8())
            .map_err(|e| format!("{}: {e}", path.display()))?,
        None => match cupola_core::io::gltf::base_color_texture(&glb, &name)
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
    let fail = |e: BudgetError| format!("{}: {e}; nothing was written", r.model.display());
    let budget = budget(&r.segment, r.max_error_m, r.max_distortion).map_err(fail)?;
    let choosing = std::time::Instant::now();
    let cone_first = match r.surface {
        SurfaceChoice::Cone => true,
        SurfaceChoice::Auto => reads_as_developable(&mesh, budget.side_m).is_some(),
        _ => false,
    };
    // What the surface is, for `auto`: a cone's reading of the mesh, then a vault's.
    let mut surface_s = choosing.elapsed().as_secs_f64();
    if cone_first {
        let (outcome, s) = run_with_bar("develop", CONE_PHASES, &progress, || {
            cone(&mesh, r, &budget, &progress)
        })?;
        match outcome {
            Ok(made) => {
                let before = [("read", read_s), ("surface", surface_s)];
                return write(r, &mesh, &fresco, made, before, s, start);
            }
            Err(e) if r.surface == SurfaceChoice::Auto => {
                println!("a drum, cone or frustum, but not in one piece: {e}; developed as a dome")
            }
            Err(e) => return Err(fail(e)),
        }
    }
    let choosing = std::time::Instant::now();
    let as_vault = match r.surface {
        SurfaceChoice::Vault => true,
        SurfaceChoice::Dome | SurfaceChoice::Cone => false,
        SurfaceChoice::Auto => reads_as_vault(&mesh),
    };
    surface_s += choosing.elapsed().as_secs_f64();
    let before = [("read", read_s), ("surface", surface_s)];
    let (outcome, mut develop_s) = if as_vault {
        run_with_bar("develop", VAULT_PHASES, &progress, || {
            vault(&mesh, r, &budget, &progress)
        })?
    } else {
        run_with_bar("develop", DOME_PHASES, &progress, || {
            dome(&mesh, r, &budget, &progress)
        })?
    };
    let made = match outcome {
        Ok(made) => made,
        Err(BudgetError::Segment(SegmentError::NotADome(why)))
            if !as_vault && r.surface == SurfaceChoice::Auto =>
        {
            println!("not a dome ({why}): developed as a vault, web by web");
            let progress = Progress::default();
            let (made, s) = run_with_bar("develop", VAULT_PHASES, &progress, || {
                vault(&mesh, r, &budget, &progress)
            })?;
            develop_s += s;
            made.map_err(fail)?
        }
        Err(e) => return Err(fail(e)),
    };
    write(r, &mesh, &fresco, made, before, develop_s, start)
}

/// Writes a development made, and says what it is and how long each part took.
fn write(
    r: &Request,
    mesh: &Mesh,
    fresco: &image::RgbImage,
    made: Made,
    before: [(&str, f64); 2],
    develop_s: f32,
    start: std::time::Instant,
) -> Result<(), String> {
    let Made {
        development: dev,
        rounds,
        budget,
        zones,
        cap_in_gores,
        segment_timings,
    } = made;
    for (k, round) in rounds.iter().enumerate() {
        let missed: Vec<String> = round.misses.iter().map(|m| m.why(&budget)).collect();
        println!(
            "round {} ({:.1} s): {} zones{}, worst side {:.1} mm against a budget of {:.1} mm, most stretched edge {:.1} % against {:.1} %{}",
            k + 1,
            round.seconds,
            round.zones,
            if round.taken > 0 {
                format!(" ({} as the last round developed them)", round.taken)
            } else {
                String::new()
            },
            round.worst_m * 1e3,
            budget.side_m * 1e3,
            round.distortion * 100.0,
            budget.distortion * 100.0,
            if missed.is_empty() {
                String::new()
            } else {
                format!("; their cells divided for {}", missed.join("; "))
            }
        );
    }
    if let Some(why) = cap_in_gores {
        println!("{why}");
    }
    let bar = super::progress_bar::Bar::new("write", r.outputs.count(&dev));
    // Each file's time: from the one before it to its own end.
    let mut each = FileTimes::default();
    let written = write_development(
        &dev,
        mesh,
        fresco,
        &r.print,
        r.outputs.clone(),
        r.output,
        |path, k, _, seconds| {
            let name = path.file_name().unwrap_or_default().to_string_lossy();
            each.done(&name, seconds);
            bar.step(k, &name);
        },
    )?;
    let write_s = bar.finish();
    let d = dev.distortion();
    println!("{zones}");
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
    let last = if segment_timings.is_empty() {
        format!("development {}", timing(&dev.timings))
    } else {
        format!(
            "segmentation {}; development {}",
            timing(&segment_timings),
            timing(&dev.timings)
        )
    };
    println!(
        "timings: {}; segmentation and development {develop_s:.2} s in {} round(s) (the last: {last}); writing {write_s:.2} s on {} cores (each file's own time: {}); {:.2} s in all",
        before
            .iter()
            .map(|(what, s)| format!("{what} {s:.2} s"))
            .collect::<Vec<_>>()
            .join(", "),
        rounds.len(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        each.summary(),
        start.elapsed().as_secs_f32()
    );
    for f in written {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// How long the files of a development took to make and write, each on its core: the zone
/// sheets together, the PDF, the collage, and the rest.
#[derive(Default)]
struct FileTimes {
    /// (what, seconds), in the order first written.
    spent: Vec<(&'static str, f64)>,
}

impl FileTimes {
    /// `name` was just written, in `s` seconds.
    fn done(&mut self, name: &str, s: f64) {
        let what = match name {
            n if n.starts_with("zone_") => "zone sheets with the PDF's rasters",
            "development.pdf" => "PDF",
            "collage.png" => "collage",
            "developed.glb" => "model",
            _ => "report, RON and DXF",
        };
        match self.spent.iter_mut().find(|(w, _)| *w == what) {
            Some((_, t)) => *t += s,
            None => self.spent.push((what, s)),
        }
    }

    fn summary(&self) -> String {
        self.spent
            .iter()
            .map(|(what, s)| format!("{what} {s:.2} s"))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// What the bar says a dome's and a vault's developments go through.
const DOME_PHASES: &str =
    "curvature, zones, bands, projection, stitching; zones that miss the budget divided";
const CONE_PHASES: &str = "axis and straight profile, unrolled, measured";
const VAULT_PHASES: &str =
    "axes, webs, zones unrolled or projected; zones that miss the budget divided";

/// A dome: segmentation and AMOP in the budget's loop.
fn dome(
    mesh: &Mesh,
    r: &Request,
    budget: &Budget,
    progress: &Progress,
) -> Result<Made, BudgetError> {
    let outcome = develop_within(mesh, &r.segment, &r.develop, budget, progress, |_| {});
    outcome.map(|w| {
        let WithinBudget {
            segmentation: seg,
            development,
            budget,
            rounds,
            cap_in_gores,
        } = w;
        // Said in the report too.
        let cap_in_gores = cap_in_gores.and(development.cap_in_gores.clone());
        let zones = format!(
            "{} zones{}; method {:?}, bands {} m",
            seg.zones.len(),
            if development.islands.len() > seg.zones.len() {
                " and the summit cap"
            } else {
                ""
            },
            r.develop.method,
            development.band_m
        );
        Made {
            development,
            rounds,
            budget,
            zones,
            cap_in_gores,
            segment_timings: seg.timings,
        }
    })
}

/// A drum, cone or frustum: unrolled whole.
fn cone(
    mesh: &Mesh,
    r: &Request,
    budget: &Budget,
    progress: &Progress,
) -> Result<Made, BudgetError> {
    develop_cone(mesh, &r.segment, budget, progress).map(|c| {
        let ConeDevelopment {
            shape,
            development,
            budget,
            rounds,
        } = c;
        Made {
            zones: format!(
                "1 zone: {}, its vertices {:.1} mm RMS off it, unrolled exactly",
                shape.describe(),
                shape.rms_m() * 1e3
            ),
            development,
            rounds,
            budget,
            cap_in_gores: None,
            segment_timings: Vec::new(),
        }
    })
}

/// A vault or another painted surface: its webs, unrolled or projected zone by zone.
fn vault(
    mesh: &Mesh,
    r: &Request,
    budget: &Budget,
    progress: &Progress,
) -> Result<Made, BudgetError> {
    let outcome = develop_vault(mesh, &r.segment, budget, progress, |_| {});
    outcome.map(|v| {
        let VaultDevelopment {
            webs,
            zones,
            development,
            budget,
            rounds,
            left_out,
        } = v;
        for (k, w) in webs.iter().enumerate() {
            // Clockwise from north (−Z), as surveyors count.
            let bearing = w.axis.x.atan2(-w.axis.z).to_degrees().rem_euclid(180.0);
            let count = zones.iter().filter(|z| z.web == k).count();
            println!(
                "web {}: {}, {} m², {} along bearing {bearing:.1}° (normals {:.2}° off square to it), {count} zone(s)",
                w.name,
                match w.kind {
                    WebKind::Cylindrical => "a cylinder (developable)",
                    WebKind::DoublyCurved => "curved both ways",
                },
                format_args!("{:.2}", w.area_m2),
                match w.kind {
                    WebKind::Cylindrical => "axis",
                    WebKind::DoublyCurved => "spread",
                },
                w.spread_deg,
            );
        }
        let unrolled = zones.iter().filter(|z| z.method == ZoneMethod::Unrolled).count();
        let summary = format!(
            "{} zones in {} web(s): {unrolled} unrolled exactly, {} projected{}",
            zones.len(),
            webs.len(),
            zones.len() - unrolled,
            if left_out > 0 {
                format!("; {left_out} triangles left out (the far side of a thick model, or no area)")
            } else {
                String::new()
            }
        );
        Made {
            development,
            rounds,
            budget,
            zones: summary,
            cap_in_gores: None,
            segment_timings: Vec::new(),
        }
    })
}
