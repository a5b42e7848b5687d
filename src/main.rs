//! The `cupola` binary: parses the command line ([`cupola::cli`]) and runs the walkthrough,
//! an offscreen render, or one of the core's jobs with a progress bar and a summary.

use clap::Parser;
use cupola::cli::progress_bar::Bar;
use cupola::cli::{Cli, Command, default_scene_path};
use cupola::{RenderOverlays, ViewOptions, render_to_png, run_walkthrough};
use cupola_core::io::scene::scene_for_path;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => view(None, ViewOptions::default(), None, None),
        Some(Command::View {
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
            light: cupola::cli::LightArgs { realtime, exposure },
        }) => view(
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
            },
            lighting.map(|name| (name, !realtime)),
            hotspot.map(|id| StartAt {
                id,
                state,
                compare,
                side_by_side,
            }),
        ),
        Some(Command::Generate { root }) => {
            let bar = Bar::new("generate", cupola_core::generate::STEPS);
            let written = cupola_core::generate::write_all(&root, &mut |i, what| bar.step(i, what));
            bar.finish();
            written
                .map(|files| {
                    for f in files {
                        println!("wrote {}", f.display());
                    }
                })
                .map_err(|e| e.to_string())
        }
        Some(Command::Segment {
            model,
            scale,
            tolerance_mm,
            band,
            node,
            output,
        }) => {
            let options = cupola_core::dome::zones::SegmentOptions {
                scale,
                graphic_tolerance_mm: tolerance_mm,
                band_m: band,
                ..Default::default()
            };
            cupola::cli::segment(&model, node.as_deref(), &options, &output).map(|_| ())
        }
        Some(Command::Develop {
            model,
            scale,
            dpi,
            tolerance_mm,
            band,
            method,
            cap_above,
            cap_projection,
            fresco,
            node,
            no_zone_sheets,
            output,
        }) => {
            use cupola_core::dome::development::{CapOptions, DevelopOptions};
            cupola::cli::develop::run(&cupola::cli::develop::Request {
                model: &model,
                node: node.as_deref(),
                fresco: fresco.as_deref(),
                segment: cupola_core::dome::zones::SegmentOptions {
                    scale,
                    graphic_tolerance_mm: tolerance_mm,
                    band_m: band,
                    ..Default::default()
                },
                develop: DevelopOptions {
                    band_m: None,
                    method: method.into(),
                    cap: cap_above.map(|above_m| CapOptions {
                        above_m,
                        projection: cap_projection.into(),
                    }),
                },
                print: cupola_core::dome::development::sheets::Print { scale, dpi },
                outputs: cupola_core::dome::development::files::Outputs {
                    zone_sheets: !no_zone_sheets,
                    collage: true,
                },
                output: &output,
            })
        }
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
        Some(Command::Hotspots { scene }) => {
            scene_with_warnings(&scene).map(|s| print!("{}", cupola::cli::hotspot_list(&s)))
        }
        Some(Command::Render {
            scene,
            viewpoint,
            size,
            output,
            survey_points,
            density,
            dome,
            directions,
            reconstruct,
            hotspot,
            state,
            lighting,
            light: cupola::cli::LightArgs { realtime, exposure },
        }) => {
            let start = std::time::Instant::now();
            let mut overlays = RenderOverlays {
                survey_points,
                density,
                dome: dome.map(Into::into),
                directions,
                reconstruct,
                exposure,
                ..Default::default()
            };
            scene_with_warnings(&scene)
                .and_then(|mut s| {
                    if let Some(names) = &lighting {
                        overlays.lighting =
                            cupola::cli::lighting_shots(&s, names, &output, !realtime)?;
                    }
                    let viewpoint = match &hotspot {
                        Some(id) => {
                            let name = cupola::cli::hotspot_view(&mut s, id, &state)?;
                            overlays.hotspot_states.insert(id.clone(), state.clone());
                            Some(name)
                        }
                        None => viewpoint,
                    };
                    // Under several presets, each shot has its own file, the first included.
                    let files: Vec<std::path::PathBuf> = match overlays.lighting.len() {
                        0 => vec![output.clone()],
                        _ => overlays.lighting.iter().map(|(p, _)| p.clone()).collect(),
                    };
                    render_to_png(s, viewpoint, size, files[0].clone(), overlays)?;
                    Ok(files)
                })
                .map(|files| {
                    for f in files {
                        println!(
                            "wrote {} in {:.1} s",
                            f.display(),
                            start.elapsed().as_secs_f32()
                        );
                    }
                })
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `view --hotspot ID --state S [--compare T [--side-by-side]]`, before the scene is read.
struct StartAt {
    id: String,
    state: String,
    compare: Option<String>,
    side_by_side: bool,
}

fn view(
    path: Option<std::path::PathBuf>,
    mut options: ViewOptions,
    lighting: Option<(String, bool)>,
    start: Option<StartAt>,
) -> Result<(), String> {
    let path = path.unwrap_or_else(default_scene_path);
    let mut scene = scene_with_warnings(&path)?;
    if let Some((name, baked)) = lighting {
        options.lighting = Some((cupola::cli::lighting_preset(&scene, &name)?, baked));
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
fn scene_with_warnings(path: &std::path::Path) -> Result<cupola_core::io::scene::SceneDef, String> {
    let scene = scene_for_path(path)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok(scene)
}
