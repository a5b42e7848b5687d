//! `cupola drawing`: an orthographic drawing of a scene at 1:N — a plan cut at a height, a
//! section along a line, an elevation from a side, or a cut through three points — written
//! as PDF, SVG, PNG or DXF by each output's extension, and its cut as GeoJSON in the CRS ([`cupola_core::drawing`]). The scene
//! is drawn as it is today, or with one hotspot in one of its states.

use super::progress_bar::run_with_bar;
use cupola_core::drawing::{self, DrawingOptions, Format, SheetOptions, View};
use cupola_core::georef::Enh;
use cupola_core::progress::{Laps, Progress};
use cupola_core::scene::SceneDef;
use glam::DVec2;
use std::path::PathBuf;

/// What `cupola drawing` is asked for.
#[derive(Debug, Clone)]
pub struct Request {
    pub view: View,
    pub options: DrawingOptions,
    pub paper: Option<cupola_core::dome::development::Paper>,
    /// A hotspot's id and the state to draw it in.
    pub state: Option<(String, String)>,
    pub outputs: Vec<PathBuf>,
}

/// Numbers separated by commas: exactly `count` of them, finite.
pub fn parse_numbers(text: &str, count: usize, what: &str) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = text
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("`{text}` is not {what}"))?;
    if v.len() != count || v.iter().any(|x| !x.is_finite()) {
        return Err(format!("`{text}` is not {what}"));
    }
    Ok(v)
}

/// `--elevation`'s side: a compass word or an azimuth in degrees (the side's facing).
pub fn parse_side(text: &str) -> Result<f64, String> {
    match text.to_ascii_lowercase().as_str() {
        "north" | "n" => Ok(0.0),
        "east" | "e" => Ok(90.0),
        "south" | "s" => Ok(180.0),
        "west" | "w" => Ok(270.0),
        other => other
            .parse::<f64>()
            .ok()
            .filter(|a| a.is_finite())
            .ok_or_else(|| {
                format!("`{text}` is not a side: north, east, south, west or an azimuth in degrees")
            }),
    }
}

/// Three points `E,N,H` separated by spaces or `;`.
pub fn parse_three(text: &str) -> Result<[Enh; 3], String> {
    let p = super::measure::parse_points(text)?;
    p.try_into()
        .map_err(|_| format!("`{text}` is not three points E,N,H"))
}

/// A box or a segment `X1,Y1,X2,Y2` in the drawing's coordinates.
pub fn parse_pair(text: &str, what: &str) -> Result<(DVec2, DVec2), String> {
    let v = parse_numbers(text, 4, what)?;
    Ok((DVec2::new(v[0], v[1]), DVec2::new(v[2], v[3])))
}

/// Draws `scene` as asked and writes every output; prints what it drew and how long each
/// phase took.
pub fn run(scene: &SceneDef, r: &Request) -> Result<(), String> {
    if r.outputs.is_empty() {
        return Err("no output: give -o drawing.pdf (or .svg, .png, .dxf, .geojson)".into());
    }
    let formats: Vec<Format> = r
        .outputs
        .iter()
        .map(|p| {
            Format::of_path(p).ok_or_else(|| {
                format!(
                    "{}: a drawing is written as .pdf, .svg, .png, .dxf or .geojson",
                    p.display()
                )
            })
        })
        .collect::<Result<_, _>>()?;
    let mut laps = Laps::default();
    let placed = cupola_core::restoration::placed_meshes(scene)?;
    let state = match &r.state {
        None => None,
        Some((id, name)) => {
            let h = scene
                .hotspots
                .iter()
                .position(|h| h.id == *id)
                .ok_or_else(|| format!("the scene has no hotspot `{id}`"))?;
            let s = scene.hotspots[h].state_index(name).ok_or_else(|| {
                format!(
                    "hotspot `{id}` has no state `{name}`: {}",
                    scene.hotspots[h].state_names().join(", ")
                )
            })?;
            Some((h, s))
        }
    };
    let shown = cupola_core::restoration::shown_meshes(scene, &placed, state);
    let meshes: Vec<_> = shown.iter().map(|m| &m.mesh).collect();
    laps.lap("read");
    let progress = Progress::default();
    let (made, _) = run_with_bar("drawing", "cut, lines beyond, shade", &progress, || {
        drawing::drawing(&meshes, &scene.georeference, &r.view, &r.options, &progress)
    })?;
    let d = made.map_err(|e| format!("{}: {e}", r.view.title()))?;
    laps.lap("draw");
    let title = match &r.state {
        Some((id, name)) => format!("{} — hotspot `{id}`: {name}", scene.name),
        None => scene.name.clone(),
    };
    let sheet = drawing::sheet(
        &d,
        &SheetOptions {
            paper: r.paper,
            scene: title,
            dpi: r.options.dpi,
            ..SheetOptions::default()
        },
    )?;
    for (path, format) in r.outputs.iter().zip(formats) {
        let bytes = sheet.write(format, r.options.dpi);
        cupola_core::io::write_atomic(path, &bytes)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        println!("wrote {}", path.display());
    }
    laps.lap("write");
    let cut_m: f64 = d.cut.iter().map(drawing::Line::length).sum();
    let size = d.extent.1 - d.extent.0;
    let cut = if d.cut.is_empty() {
        "nothing cut".to_owned()
    } else {
        format!("{} cut lines ({cut_m:.2} m)", d.cut.len())
    };
    println!(
        "{}: {cut}, {} lines beyond, {:.2} × {:.2} m at 1:{} on {}",
        d.view.title(),
        d.beyond.len(),
        size.x,
        size.y,
        d.scale,
        sheet.paper_name()
    );
    let times: Vec<String> = laps
        .timings
        .iter()
        .map(|(what, s)| format!("{what} {s:.2} s"))
        .collect();
    println!("time: {}", times.join(", "));
    Ok(())
}
