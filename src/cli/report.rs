//! `cupola report`: a self-contained HTML report of a scene's hotspots for the authority that
//! decides on them — for every hotspot its description and each state rendered from its view,
//! side by side, each proposal with its quantities (area new and over today's fabric, volume
//! added and taken away); and the notes pinned in the scene's session (title, text, place in
//! the CRS, photo). Every image is rendered by one offscreen app (the renderer of `cupola
//! render`), which switches the hotspot states, their lightmaps and the camera in place
//! between shots and meters each view for its own exposure, under a progress bar. The page
//! references only the files written beside it (a note's photo is copied there), so the
//! folder opens offline in any browser; `report.pdf` beside it holds the same text and images
//! on A4 pages, for a commission's file.

use super::progress_bar::Bar;
use crate::capture::Shot;
use crate::walkthrough::{RenderOverlays, render_to_png};
use cupola_core::io::{Block, Document, Figure};
use cupola_core::restoration::{placed_meshes, scene_quantities};
use cupola_core::scene::SceneDef;
use std::collections::BTreeMap;
use std::path::Path;

/// What the report says, once, for the page and the PDF alike.
enum Part {
    /// A hotspot's heading, or the notes'.
    Section(String),
    /// A note's title.
    Subsection(String),
    Place(String),
    Paragraph(String),
    /// Images beside the page (file name, caption).
    Figures(Vec<(String, String)>),
}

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
    let start = std::time::Instant::now();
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
    let file = |i: usize, k: usize| format!("{}-{k}.png", scene.hotspots[i].id);
    render_states(scene, out, size, &shots, &file)?;
    let rendered = start.elapsed().as_secs_f32();
    let meshes = placed_meshes(scene)?;
    let crs = &scene.georeference.crs;
    let mut parts = Vec::new();
    for (i, h) in scene.hotspots.iter().enumerate() {
        let mut figures = Vec::new();
        for (k, state) in h.state_names().iter().enumerate() {
            let caption = if k == 0 {
                "Today".to_owned()
            } else {
                let q = scene_quantities(scene, &meshes, i, k)?;
                format!("{state} — {}", q.summary())
            };
            figures.push((file(i, k), caption));
        }
        let a = h.anchor;
        parts.push(Part::Section(format!("{}. {}", i + 1, h.title)));
        parts.push(Part::Place(format!(
            "At E {:.3}, N {:.3}, H {:.3} ({crs})",
            a.e, a.n, a.h
        )));
        parts.extend(
            h.paragraphs()
                .iter()
                .map(|p| Part::Paragraph(p.to_string())),
        );
        parts.push(Part::Figures(figures));
    }
    let (notes, note_files) = notes_parts(scene, out)?;
    if !notes.is_empty() {
        parts.push(Part::Section("Notes".into()));
    }
    parts.extend(notes);
    let intro = format!(
        "{} hotspots, each shown as it is today and as each proposal would make it, from the same camera. Proposals drawn in red are new work. Under each proposal: the area it fills where today has no fabric, the area it lays over today's fabric and how far from it, and the volume of fabric it adds and takes away (what today's nodes of the hotspot, such as cement or rubble, amount to).",
        scene.hotspots.len()
    );
    let title = format!("{}: restoration proposals", scene.name);
    let index = out.join("index.html");
    let html = page(&title, &intro, &parts, size);
    cupola_core::io::write_atomic(&index, html.as_bytes())
        .map_err(|e| format!("{}: {e}", index.display()))?;
    let pdf = out.join("report.pdf");
    let bytes = cupola_core::io::document_pdf(&document(&title, &intro, &parts, out)?);
    cupola_core::io::write_atomic(&pdf, &bytes).map_err(|e| format!("{}: {e}", pdf.display()))?;
    println!(
        "wrote {} and {} images in {:.1} s ({} states rendered in one app in {rendered:.1} s), and {}",
        index.display(),
        shots.len() + note_files,
        start.elapsed().as_secs_f32(),
        shots.len(),
        pdf.display(),
    );
    Ok(())
}

/// Every state of every hotspot rendered from its view by one offscreen app, switching the
/// states (and their lightmaps) and the camera in place between shots, each metered for its
/// own view; a bar follows the shots written.
fn render_states(
    scene: &SceneDef,
    out: &Path,
    size: (u32, u32),
    shots: &[(usize, usize, String)],
    file: &dyn Fn(usize, usize) -> String,
) -> Result<(), String> {
    let mut shown = scene.clone();
    let (i0, k0, state0) = &shots[0];
    let first = &scene.hotspots[*i0];
    let viewpoint = super::hotspot_view(&mut shown, &first.id, state0)?;
    let states_of =
        |i: usize, state: &str| BTreeMap::from([(scene.hotspots[i].id.clone(), state.to_owned())]);
    let progress = cupola_core::progress::Progress::default();
    let overlays = RenderOverlays {
        hotspot_states: states_of(*i0, state0),
        shots: shots[1..]
            .iter()
            .map(|(i, k, state)| Shot {
                file: out.join(file(*i, *k)),
                lighting: None,
                hotspot_states: Some(states_of(*i, state)),
                view: Some((scene.hotspots[*i].view.eye, scene.hotspots[*i].view.target)),
            })
            .collect(),
        progress: Some(progress.clone()),
        ..Default::default()
    };
    let bar = Bar::new("report", shots.len());
    let done = std::sync::atomic::AtomicBool::new(false);
    let result = std::thread::scope(|s| {
        s.spawn(|| {
            while !done.load(std::sync::atomic::Ordering::Relaxed) {
                let n = (progress.fraction() * shots.len() as f32).round() as usize;
                let what = shots
                    .get(n.min(shots.len() - 1))
                    .map_or(String::new(), |(i, _, state)| {
                        format!("{} — {state}", scene.hotspots[*i].id)
                    });
                bar.step(n, &what);
                std::thread::sleep(std::time::Duration::from_millis(100));
            }
        });
        let r = render_to_png(
            shown,
            Some(viewpoint),
            size,
            out.join(file(*i0, *k0)),
            overlays,
        );
        done.store(true, std::sync::atomic::Ordering::Relaxed);
        r
    });
    bar.finish();
    result
}

/// The page: the parts as HTML, images beside it.
fn page(title: &str, intro: &str, parts: &[Part], size: (u32, u32)) -> String {
    let shown_w = size.0.min(480);
    let shown_h = size.1 * shown_w / size.0.max(1);
    let mut body = String::new();
    let (mut section, mut article) = (false, false);
    // Closes the open article, and the open section too when asked.
    let close = |body: &mut String, section: &mut bool, article: &mut bool, section_too: bool| {
        if std::mem::take(article) {
            body.push_str("</article>\n");
        }
        if section_too && std::mem::take(section) {
            body.push_str("</section>\n");
        }
    };
    for part in parts {
        match part {
            Part::Section(h) => {
                close(&mut body, &mut section, &mut article, true);
                body.push_str(&format!("<section>\n<h2>{}</h2>\n", escape(h)));
                section = true;
            }
            Part::Subsection(h) => {
                close(&mut body, &mut section, &mut article, false);
                body.push_str(&format!("<article>\n<h3>{}</h3>\n", escape(h)));
                article = true;
            }
            Part::Place(p) => body.push_str(&format!("<p class=\"at\">{}</p>\n", escape(p))),
            Part::Paragraph(p) => body.push_str(&format!("<p>{}</p>\n", escape(p))),
            Part::Figures(figures) => {
                body.push_str("<div class=\"states\">\n");
                for (file, caption) in figures {
                    let alt = caption.split(" — ").next().unwrap_or(caption);
                    let (w, h) = if file.starts_with("note-") {
                        (480, None)
                    } else {
                        (shown_w, Some(shown_h))
                    };
                    let height = h.map_or(String::new(), |h| format!(" height=\"{h}\""));
                    // A note's photo is captioned by the note's title above it.
                    let figcaption = if h.is_none() {
                        String::new()
                    } else {
                        format!("<figcaption>{}</figcaption>", escape(caption))
                    };
                    body.push_str(&format!(
                        "<figure><img src=\"{file}\" width=\"{w}\"{height} alt=\"{}\">{figcaption}</figure>\n",
                        escape(alt)
                    ));
                }
                body.push_str("</div>\n");
            }
        }
    }
    close(&mut body, &mut section, &mut article, true);
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{t}</title>\n<style>\nbody {{ font-family: sans-serif; margin: 2em auto; max-width: 1000px; color: #222; }}\nh1 {{ font-weight: normal; }} h2 {{ color: #a01c12; font-weight: normal; border-bottom: 1px solid #ccc; }}\n.at {{ color: #666; font-size: 90%; }}\n.states {{ display: flex; flex-wrap: wrap; gap: 1em; }}\nfigure {{ margin: 0; max-width: 480px; }} img {{ border: 1px solid #999; }}\nfigcaption {{ font-size: 90%; }}\n@media print {{ section {{ page-break-inside: avoid; }} }}\n</style>\n</head>\n<body>\n<h1>{t}</h1>\n<p>{i}</p>\n{body}</body>\n</html>\n",
        t = escape(title),
        i = escape(intro),
    )
}

/// The same parts as a printable document, its images read back from `out`.
fn document(title: &str, intro: &str, parts: &[Part], out: &Path) -> Result<Document, String> {
    let mut blocks = vec![Block::Paragraph(intro.to_owned())];
    for part in parts {
        blocks.push(match part {
            Part::Section(h) => Block::Heading(h.clone()),
            Part::Subsection(h) => Block::Subheading(h.clone()),
            Part::Place(p) => Block::Aside(p.clone()),
            Part::Paragraph(p) => Block::Paragraph(p.clone()),
            Part::Figures(figures) => Block::Figures(
                figures
                    .iter()
                    .map(|(file, caption)| {
                        let path = out.join(file);
                        image::open(&path)
                            .map(|i| Figure {
                                image: i.to_rgb8(),
                                caption: caption.clone(),
                            })
                            .map_err(|e| format!("{}: {e}", path.display()))
                    })
                    .collect::<Result<_, _>>()?,
            ),
        });
    }
    Ok(Document {
        title: title.to_owned(),
        blocks,
    })
}

/// The notes of the scene's session (title, place, paragraphs, photo copied beside the page as
/// `note-K.ext`), and the number of photos copied. None when the session has no note; a
/// session that cannot be read is an error naming it.
fn notes_parts(scene: &SceneDef, out: &Path) -> Result<(Vec<Part>, usize), String> {
    use cupola_core::visit::MeasurementKind;
    let path = crate::session::session_path(&crate::session::session_dir(), &scene.name);
    let session =
        crate::session::read_session(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let Some(list) = session else {
        return Ok((Vec::new(), 0));
    };
    let mut parts = Vec::new();
    let mut copied = 0;
    for (k, m) in list.items.iter().enumerate() {
        let MeasurementKind::Note { point, text, photo } = &m.kind else {
            continue;
        };
        parts.push(Part::Subsection(m.name.clone()));
        parts.push(Part::Place(format!(
            "At E {:.3}, N {:.3}, H {:.3} ({})",
            point.crs.e, point.crs.n, point.crs.h, scene.georeference.crs
        )));
        parts.extend(
            text.split("\n\n")
                .filter(|p| !p.trim().is_empty())
                .map(|p| Part::Paragraph(p.trim().to_owned())),
        );
        if let Some(f) = photo {
            let from = Path::new(f);
            let ext = from.extension().map_or_else(
                || "jpg".into(),
                |e| e.to_string_lossy().to_ascii_lowercase(),
            );
            let name = format!("note-{k}.{ext}");
            // A photo that is not an image the PDF can hold is said so, like a missing one.
            match std::fs::copy(from, out.join(&name))
                .map_err(|e| e.to_string())
                .and_then(|_| {
                    image::open(out.join(&name))
                        .map(|_| ())
                        .map_err(|e| e.to_string())
                }) {
                Ok(()) => {
                    copied += 1;
                    parts.push(Part::Figures(vec![(name, m.name.clone())]));
                }
                Err(e) => parts.push(Part::Place(format!("Photo {f} not found: {e}"))),
            }
        }
    }
    Ok((parts, copied))
}

/// Text as HTML.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
