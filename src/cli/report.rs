//! `cupola report`: a self-contained HTML report of a scene's hotspots for the authority that
//! decides on them — for every hotspot its description and each state rendered from its view,
//! side by side, each proposal with its quantities (area new and over today's fabric, volume
//! added and taken away); and the notes pinned in the scene's session (title, text, place in
//! the CRS, photo). The images are made by `cupola render` (the same offscreen renderer), one
//! process each, under a progress bar; the page references only the files written beside it
//! (a note's photo is copied there), so the folder opens offline in any browser.

use super::progress_bar::Bar;
use cupola_core::restoration::{placed_meshes, scene_quantities};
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
                let q = scene_quantities(scene, &meshes, i, k)?;
                format!("{} — {}", escape(state), escape(&q.summary()))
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
    let (notes, note_files) = notes_section(scene, out)?;
    sections.push_str(&notes);
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{name} — restoration proposals</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }}\nh1 {{ font-weight: normal; }} h2 {{ color: #a01c12; font-weight: normal; border-bottom: 1px solid #ccc; }}\n.at {{ color: #666; font-size: 90%; }}\n.states {{ display: flex; flex-wrap: wrap; gap: 1em; }}\nfigure {{ margin: 0; max-width: 480px; }} img {{ border: 1px solid #999; }}\nfigcaption {{ font-size: 90%; }}\n@media print {{ section {{ page-break-inside: avoid; }} }}\n</style>\n</head>\n<body>\n<h1>{name}: restoration proposals</h1>\n<p>{count} hotspots, each shown as it is today and as each proposal would make it, from the same camera. Proposals drawn in red are new work. Under each proposal: the area it fills where today has no fabric, the area it lays over today's fabric and how far from it, and the volume of fabric it adds and takes away (what today's nodes of the hotspot, such as cement or rubble, amount to).</p>\n{sections}</body>\n</html>\n",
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
        shots.len() + note_files
    );
    Ok(())
}

/// The notes of the scene's session as a section of the page, their photos copied beside it
/// (`note-K.ext`); the section and the number of photos copied. None when the session has no
/// note; a session that cannot be read is an error naming it.
fn notes_section(scene: &SceneDef, out: &Path) -> Result<(String, usize), String> {
    use cupola_core::visit::MeasurementKind;
    let path = crate::session::session_path(&crate::session::session_dir(), &scene.name);
    let session =
        crate::session::read_session(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let Some(list) = session else {
        return Ok((String::new(), 0));
    };
    let mut items = String::new();
    let mut copied = 0;
    for (k, m) in list.items.iter().enumerate() {
        let MeasurementKind::Note { point, text, photo } = &m.kind else {
            continue;
        };
        let paragraphs: String = text
            .split("\n\n")
            .filter(|p| !p.trim().is_empty())
            .map(|p| format!("<p>{}</p>\n", escape(p.trim())))
            .collect();
        let image = match photo {
            Some(f) => {
                let from = Path::new(f);
                let ext = from.extension().map_or_else(
                    || "jpg".into(),
                    |e| e.to_string_lossy().to_ascii_lowercase(),
                );
                let name = format!("note-{k}.{ext}");
                match std::fs::copy(from, out.join(&name)) {
                    Ok(_) => {
                        copied += 1;
                        format!(
                            "<figure><img src=\"{name}\" width=\"480\" alt=\"{}\"></figure>\n",
                            escape(&m.name)
                        )
                    }
                    Err(e) => format!("<p class=\"at\">Photo {} not found: {e}</p>\n", escape(f)),
                }
            }
            None => String::new(),
        };
        items.push_str(&format!(
            "<article>\n<h3>{}</h3>\n<p class=\"at\">At E {:.3}, N {:.3}, H {:.3} ({})</p>\n{paragraphs}{image}</article>\n",
            escape(&m.name),
            point.crs.e,
            point.crs.n,
            point.crs.h,
            escape(&scene.georeference.crs)
        ));
    }
    if items.is_empty() {
        return Ok((String::new(), 0));
    }
    Ok((
        format!("<section>\n<h2>Notes</h2>\n{items}</section>\n"),
        copied,
    ))
}

/// Text as HTML.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
