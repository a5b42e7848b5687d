//! `cupola report`: a self-contained HTML report of a scene's hotspots for the authority that
//! decides on them — for every hotspot its description and each state rendered from its view,
//! side by side, with how far each proposal departs from today's fabric. The images are made
//! by `cupola render` (the same offscreen renderer), one process each, under a progress bar;
//! the page references only the files written beside it, so the folder opens offline in any
//! browser.

use super::progress_bar::Bar;
use cupola_core::restoration::{placed_meshes, scene_deviation};
use cupola_core::scene::SceneDef;
use std::path::Path;
use std::process::Command;

pub fn run(
    scene_path: &Path,
    scene: &SceneDef,
    out: &Path,
    size: (u32, u32),
) -> Result<(), String> {
    if scene.hotspots.is_empty() {
        return Err(format!(
            "{}: the scene has no hotspots to report on",
            scene_path.display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let exe = std::env::current_exe().map_err(|e| format!("cannot find cupola itself: {e}"))?;
    // Every state's image, rendered by as many `cupola render` processes at once as there
    // are cores (each is one offscreen frame: mostly start-up and shader compilation).
    let shots: Vec<(usize, usize, String)> = scene
        .hotspots
        .iter()
        .enumerate()
        .flat_map(|(i, h)| {
            h.state_names()
                .into_iter()
                .enumerate()
                .map(move |(k, s)| (i, k, s.to_owned()))
        })
        .collect();
    let bar = Bar::new("report", shots.len());
    let at_once = std::thread::available_parallelism().map_or(2, |n| n.get());
    let mut done = 0;
    for batch in shots.chunks(at_once) {
        let running: Vec<_> = batch
            .iter()
            .map(|(i, k, state)| {
                let h = &scene.hotspots[*i];
                Command::new(&exe)
                    .arg("render")
                    .arg(scene_path)
                    .args(["--hotspot", &h.id, "--state", state])
                    .args(["--size", &format!("{}x{}", size.0, size.1)])
                    .arg("-o")
                    .arg(out.join(format!("{}-{k}.png", h.id)))
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .map(|c| (h.id.clone(), state.clone(), c))
                    .map_err(|e| format!("cannot run cupola render: {e}"))
            })
            .collect::<Result<_, _>>()?;
        for (id, state, child) in running {
            let output = child
                .wait_with_output()
                .map_err(|e| format!("cupola render: {e}"))?;
            if !output.status.success() {
                return Err(format!(
                    "rendering {id} in state `{state}` failed: {}",
                    String::from_utf8_lossy(&output.stderr)
                        .lines()
                        .filter(|l| l.contains("error"))
                        .collect::<Vec<_>>()
                        .join("; ")
                ));
            }
            done += 1;
            bar.step(done, &format!("{id} — {state}"));
        }
    }
    let meshes = placed_meshes(scene)?;
    let shown_w = size.0.min(480);
    let shown_h = size.1 * shown_w / size.0.max(1);
    let mut sections = String::new();
    for (i, h) in scene.hotspots.iter().enumerate() {
        let mut figures = String::new();
        for (k, state) in h.state_names().iter().enumerate() {
            let file = format!("{}-{k}.png", h.id);
            let caption = if k == 0 {
                "Today".to_owned()
            } else {
                let d = scene_deviation(scene, &meshes, i, k)?.figures;
                format!("{} — departs from today {}", escape(state), d.summary())
            };
            figures.push_str(&format!(
                "<figure><img src=\"{file}\" width=\"{shown_w}\" height=\"{shown_h}\" alt=\"{}\"><figcaption>{caption}</figcaption></figure>\n",
                escape(state)
            ));
        }
        let paragraphs: String = h
            .paragraphs()
            .iter()
            .map(|p| format!("<p>{}</p>\n", escape(p)))
            .collect();
        let a = h.anchor;
        sections.push_str(&format!(
            "<section>\n<h2>{}. {}</h2>\n<p class=\"at\">At E {:.3}, N {:.3}, H {:.3} ({})</p>\n{paragraphs}<div class=\"states\">\n{figures}</div>\n</section>\n",
            i + 1,
            escape(&h.title),
            a.e,
            a.n,
            a.h,
            escape(&scene.georeference.crs)
        ));
    }
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name} — restoration proposals</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }}\nh1 {{ font-weight: normal; }} h2 {{ color: #a01c12; font-weight: normal; border-bottom: 1px solid #ccc; }}\n.at {{ color: #666; font-size: 90%; }}\n.states {{ display: flex; flex-wrap: wrap; gap: 1em; }}\nfigure {{ margin: 0; max-width: 480px; }} img {{ border: 1px solid #999; }}\nfigcaption {{ font-size: 90%; }}\n@media print {{ section {{ page-break-inside: avoid; }} }}\n</style>\n</head>\n<body>\n<h1>{name}: restoration proposals</h1>\n<p>{count} hotspots, each shown as it is today and as each proposal would make it, from the same camera. Proposals drawn in red are new work; distances are from each proposal's surface to the nearest point of today's fabric.</p>\n{sections}</body>\n</html>\n",
        name = escape(&scene.name),
        count = scene.hotspots.len(),
    );
    let index = out.join("index.html");
    cupola_core::io::write_atomic(&index, html.as_bytes())
        .map_err(|e| format!("{}: {e}", index.display()))?;
    let seconds = bar.finish();
    println!(
        "wrote {} and {} images in {seconds:.1} s",
        index.display(),
        shots.len()
    );
    Ok(())
}

/// Text as HTML.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
