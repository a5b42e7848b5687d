//! The `cupola` binary: parses the command line ([`cupola::cli`]) and runs the walkthrough,
//! an offscreen render, or one of the core's jobs with a progress bar and a summary.

use clap::Parser;
use cupola::cli::progress_bar::Bar;
use cupola::cli::{
    Cli, Command, DevelopArgs, LightArgs, RenderArgs, SegmentArgs, ViewArgs, default_scene_path,
};
use cupola::{RenderOverlays, ViewOptions, render_to_png, run_walkthrough};
use cupola_core::scene::scene_for_path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        None => view(None, ViewOptions::default(), None, None),
        Some(Command::View(args)) => view_command(args),
        Some(Command::Generate { root }) => generate(&root),
        Some(Command::Segment(args)) => segment(args),
        Some(Command::Develop(args)) => develop(args),
        Some(Command::Reconstruct {
            survey,
            output,
            subdivide,
            truth,
            lenient,
            scene,
            origin,
            texture,
            tile,
            kinds,
        }) => cupola::cli::reconstruct::run(&cupola::cli::reconstruct::Request {
            survey: &survey,
            output: &output,
            subdivide,
            truth: truth.as_deref(),
            lenient,
            scene: scene.as_deref(),
            origin: origin.as_deref(),
            texture: texture.as_deref(),
            tile_m: tile,
            kinds: &kinds,
        }),
        Some(Command::Report {
            scene,
            output,
            size,
        }) => scene_with_warnings(&scene)
            .and_then(|s| cupola::cli::report::run(&scene, &s, &output, size)),
        Some(Command::Bake {
            scene,
            preset,
            all: _,
            quality,
            proposals,
        }) => scene_with_warnings(&scene)
            .and_then(|s| cupola::cli::bake::run(&s, preset.as_deref(), quality, proposals)),
        Some(Command::Info { file }) => {
            cupola::cli::info::describe(&file).map(|text| print!("{text}"))
        }
        Some(Command::Hotspots { scene }) => {
            scene_with_warnings(&scene).map(|s| print!("{}", cupola::cli::hotspot_list(&s)))
        }
        Some(Command::Measure(a)) => scene_with_warnings(&a.scene).and_then(|s| {
            cupola::cli::measure::run(
                &s,
                &cupola::cli::measure::Request {
                    polylines: &a.polyline,
                    areas: &a.area,
                    angles: &a.angle,
                    heights: &a.height,
                    level: a.level,
                    planes: &a.plane,
                    offsets: &a.offset,
                    output: a.output.as_deref(),
                },
            )
        }),
        Some(Command::Drawing(a)) => scene_with_warnings(&a.scene)
            .and_then(|s| a.request().and_then(|r| cupola::cli::drawing::run(&s, &r))),
        Some(Command::Flatness {
            scene,
            node,
            cylinder,
            region,
            facing,
            output,
        }) => scene_with_warnings(&scene).and_then(|s| {
            let primitive = if cylinder {
                cupola_core::visit::Primitive::Cylinder
            } else {
                cupola_core::visit::Primitive::Plane
            };
            cupola::cli::flatness::run(
                &s,
                &node,
                primitive,
                region.as_deref(),
                facing.as_deref(),
                output.as_deref(),
            )
        }),
        Some(Command::Render(args)) => render(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `cupola view`: the walkthrough, started as the arguments ask.
fn view_command(args: ViewArgs) -> Result<(), String> {
    let ViewArgs {
        path,
        screenshot,
        size,
        dome,
        directions,
        develop,
        reconstruct,
        tour,
        hotspot,
        state,
        compare,
        side_by_side,
        lighting,
        plan,
        light:
            LightArgs {
                realtime,
                exposure,
                compensate,
            },
    } = args;
    view(
        path,
        ViewOptions {
            screenshot,
            size,
            dome: dome.map(Into::into),
            directions,
            develop,
            reconstruct,
            tour,
            hotspot: None,
            lighting: None,
            exposure,
            compensation: compensate,
            plan,
        },
        lighting
            .map(|name| (Some(name), !realtime))
            .or(realtime.then_some((None, false))),
        hotspot.map(|id| StartAt {
            id,
            state,
            compare,
            side_by_side,
        }),
    )
}

/// `cupola generate`: the bundled demos rebuilt under `root`.
fn generate(root: &std::path::Path) -> Result<(), String> {
    let bar = Bar::new("generate", cupola_core::generate::STEPS);
    let written = cupola_core::generate::write_all(root, &mut |i, what| bar.step(i, what));
    bar.finish();
    for f in written.map_err(|e| e.to_string())? {
        println!("wrote {}", f.display());
    }
    Ok(())
}

/// `cupola segment`: a dome's zones and their report.
fn segment(args: SegmentArgs) -> Result<(), String> {
    let options = args.zones.segment_options();
    cupola::cli::segment(&args.model, args.node.as_deref(), &options, &args.output).map(|_| ())
}

/// `cupola develop`: a painted surface's development, printed at its scale. A scene gives
/// the model holding its `develop` (else its `dome`) node, and that surface's scale.
fn develop(args: DevelopArgs) -> Result<(), String> {
    use cupola_core::dome::development::{CapOptions, DevelopOptions};
    let (model, node, scale) = develop_target(&args)?;
    let mut segment = args.zones.segment_options();
    segment.scale = scale;
    cupola::cli::develop::run(&cupola::cli::develop::Request {
        model: &model,
        node: node.as_deref(),
        fresco: args.fresco.as_deref(),
        segment,
        develop: DevelopOptions {
            band_m: None,
            method: args.method.into(),
            cap: args.cap_above.map(|above_m| CapOptions {
                above_m,
                projection: args.cap_projection.into(),
            }),
        },
        print: cupola_core::dome::development::Print {
            scale,
            dpi: args.dpi,
        },
        outputs: cupola_core::dome::development::Outputs {
            zone_sheets: !args.no_zone_sheets,
            collage: true,
            paper: args.paper.into(),
            source: develop_source(&model, node.as_deref()),
        },
        output: &args.output,
        max_error_m: args.max_error_mm.map(|mm| mm * 1e-3),
        max_distortion: args.max_distortion.map(|percent| percent / 100.0),
        surface: args.surface.into(),
    })
}

/// What a development's prints name as their source: the model's file, and the node when
/// one is named.
fn develop_source(model: &std::path::Path, node: Option<&str>) -> String {
    let file = model.file_name().map_or_else(
        || model.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    );
    match node {
        Some(node) => format!("{file}, node {node}"),
        None => file,
    }
}

/// The model, node and scale `develop` is asked for: the arguments' own, or a scene's
/// surface to develop, found among its models.
fn develop_target(args: &DevelopArgs) -> Result<(std::path::PathBuf, Option<String>, f64), String> {
    let is_scene = args
        .model
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("ron"));
    if !is_scene {
        return Ok((
            args.model.clone(),
            args.node.clone(),
            args.zones.scale.unwrap_or(100.0),
        ));
    }
    let scene = cupola_core::scene::load(&args.model).map_err(|e| e.to_string())?;
    let target = scene.develop.clone().or(scene.dome.clone()).ok_or_else(|| {
        format!(
            "{}: the scene names no surface to develop: add `develop: (node: \"…\", scale: 50.0)`",
            args.model.display()
        )
    })?;
    let node = args.node.clone().unwrap_or(target.node);
    let model = scene
        .models
        .iter()
        .filter_map(|m| scene.model_file(m).ok())
        .find(|path| {
            cupola_core::io::gltf::check_model(path)
                .is_ok_and(|c| c.meshes.iter().any(|m| m.name == node))
        })
        .ok_or_else(|| {
            format!(
                "{}: no model of the scene has a node named `{node}`",
                args.model.display()
            )
        })?;
    Ok((model, Some(node), args.zones.scale.unwrap_or(target.scale)))
}

/// `cupola render`: one frame (or one a preset) offscreen, its files and time printed.
fn render(args: RenderArgs) -> Result<(), String> {
    let start = std::time::Instant::now();
    let mut overlays = RenderOverlays {
        survey_points: args.survey_points,
        density: args.density,
        dome: args.dome.map(Into::into),
        directions: args.directions,
        reconstruct: args.reconstruct,
        exposure: args.light.exposure,
        compensation: args.light.compensate,
        ..Default::default()
    };
    let mut scene = scene_with_warnings(&args.scene)?;
    if let Some(names) = &args.lighting {
        overlays.lighting =
            cupola::cli::lighting_shots(&scene, names, &args.output, !args.light.realtime)?;
    } else if args.light.realtime && has_presets(&scene) {
        // `--realtime` alone: the first preset, in real time.
        overlays.lighting = vec![(args.output.clone(), (0, false))];
    }
    // Several viewpoints: a shot from each, in turn, by one app (a walk from one to the next).
    let views = match &args.viewpoint {
        Some(names) if args.hotspot.is_none() => {
            cupola::cli::viewpoint_shots(&scene, names, &args.output)?
        }
        _ => Vec::new(),
    };
    if views.len() > 1 && overlays.lighting.len() > 1 {
        return Err("give several viewpoints or several lighting presets, not both".into());
    }
    let viewpoint = match &args.hotspot {
        Some(id) => {
            let name = cupola::cli::hotspot_view(&mut scene, id, &args.state)?;
            overlays
                .hotspot_states
                .insert(id.clone(), args.state.clone());
            Some(name)
        }
        None => views.first().map(|(_, name)| name.clone()),
    };
    for (file, name) in views.iter().skip(1) {
        let vp = scene.viewpoint(name).expect("checked by viewpoint_shots");
        overlays.shots.push(cupola::capture::Shot {
            file: file.clone(),
            view: Some((vp.eye, vp.target)),
            ..Default::default()
        });
    }
    // Under several presets or from several viewpoints, each shot has its own file, the first
    // included.
    let files: Vec<std::path::PathBuf> = if views.len() > 1 {
        views.iter().map(|(f, _)| f.clone()).collect()
    } else if overlays.lighting.is_empty() {
        vec![args.output.clone()]
    } else {
        overlays.lighting.iter().map(|(p, _)| p.clone()).collect()
    };
    render_to_png(scene, viewpoint, args.size, files[0].clone(), overlays)?;
    for f in files {
        println!(
            "wrote {} in {:.1} s",
            f.display(),
            start.elapsed().as_secs_f32()
        );
    }
    Ok(())
}

/// `view --hotspot ID --state S [--compare T [--side-by-side]]`, before the scene is read.
struct StartAt {
    id: String,
    state: String,
    compare: Option<String>,
    side_by_side: bool,
}

/// Whether `scene` has lighting presets.
fn has_presets(scene: &cupola_core::scene::SceneDef) -> bool {
    scene
        .lighting
        .as_ref()
        .is_some_and(|l| !l.presets.is_empty())
}

fn view(
    path: Option<std::path::PathBuf>,
    mut options: ViewOptions,
    lighting: Option<(Option<String>, bool)>,
    start: Option<StartAt>,
) -> Result<(), String> {
    let path = path.unwrap_or_else(default_scene_path);
    let mut scene = scene_with_warnings(&path)?;
    // A preset by name; `--realtime` alone is the scene's first preset in real time.
    match lighting {
        Some((Some(name), baked)) => {
            options.lighting = Some((cupola::cli::lighting_preset(&scene, &name)?, baked));
        }
        Some((None, baked)) if has_presets(&scene) => options.lighting = Some((0, baked)),
        _ => {}
    }
    if let Some(at) = start {
        // Starts at the hotspot's view (a viewpoint made for it), then opens its card.
        let name = cupola::cli::hotspot_view(&mut scene, &at.id, &at.state)?;
        scene.spawn = Some(name);
        let hotspot = scene
            .hotspots
            .iter()
            .position(|h| h.id == at.id)
            .ok_or_else(|| format!("the scene has no hotspot `{}`", at.id))?;
        let h = &scene.hotspots[hotspot];
        let index = |s: &str| {
            h.state_index(s).ok_or_else(|| {
                format!(
                    "hotspot `{}` has no state `{s}` (it has: {})",
                    at.id,
                    h.state_names().join(", ")
                )
            })
        };
        let layout = if at.side_by_side {
            cupola::hotspots::compare::CompareLayout::SideBySide
        } else {
            cupola::hotspots::compare::CompareLayout::Swipe
        };
        options.hotspot = Some(cupola::HotspotStart {
            hotspot,
            state: index(&at.state)?,
            compare: match &at.compare {
                Some(c) => Some((index(c)?, layout)),
                None => None,
            },
        });
    }
    match run_walkthrough(scene, options) {
        bevy::app::AppExit::Success => Ok(()),
        bevy::app::AppExit::Error(code) => {
            Err(format!("the walkthrough stopped with exit code {code}"))
        }
    }
}

/// The scene or model at `path`, its warnings printed on stderr.
fn scene_with_warnings(path: &std::path::Path) -> Result<cupola_core::scene::SceneDef, String> {
    let scene = scene_for_path(path)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok(scene)
}
