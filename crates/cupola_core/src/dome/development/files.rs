//! What `cupola develop` writes: the accuracy report (CSV and Markdown, lengths in metres
//! as in the study's Table 1), the developed model (`.glb`), the development file (RON), the
//! printed sheets ([`super::sheets`]), the vector print at true scale ([`super::pdf`]) and
//! the outlines for CAD ([`super::dxf`]), written as one set: all of them or none
//! ([`write_development`]).
//!
//! The developed model has one node per zone: the zone's banded faces in the dome's frame,
//! TEXCOORD_0 mapping the collage image (so the model shows the printed development painted
//! back on the dome) and TEXCOORD_1 the zone's own development fitted into [0, 1]² with its
//! aspect kept (`uv.fit`): times `metres_per_uv` from the development file it gives back the
//! development in metres. The development file names, for every zone, the vertices of its
//! four sides in the model's vertex order, so anyone can measure La, Las, Ld and Lds again
//! (the report measures them smoothed at the drawing's resolution,
//! [`super::quality::side_lengths`]: on a smooth mesh the raw chains agree to a tenth of a
//! millimetre).

use super::dxf::development_dxf;
use super::pdf;
use super::pdf::{Paper, TitleBlock, development_pdf};
use super::sheets::{
    Fresco, Layout, Print, collage_layout, sheet_size, write_sheet, write_sheet_and_raster,
    zone_layout,
};
use super::{Development, Island, Surface};
use crate::geometry::mesh::Mesh;
use crate::io::atomic::write_atomic;
use crate::io::gltf::{Document, Image, Material, Node, write_glb};
use glam::Vec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One row of the report, as in the study's Table 1 plus the checks.
#[derive(Serialize)]
struct ReportRow<'a> {
    zone: &'a str,
    #[serde(rename = "La")]
    la: String,
    #[serde(rename = "Las")]
    las: String,
    #[serde(rename = "La-Las")]
    dla: String,
    #[serde(rename = "Ld")]
    ld: String,
    #[serde(rename = "Lds")]
    lds: String,
    #[serde(rename = "Ld-Lds")]
    dld: String,
    #[serde(rename = "Lr-Lrs")]
    dlr: String,
    #[serde(rename = "Lt-Lts")]
    dlt: String,
    bands: usize,
    area_m2: String,
    max_linear_pct: String,
    rms_linear_pct: String,
    area_ratio: String,
    max_angle_deg: String,
    stitch_rms_mm: String,
    inverted: usize,
    folded_on_dome: usize,
    crossings: usize,
}

const HEADER: [&str; 19] = [
    "zone",
    "La",
    "Las",
    "La-Las",
    "Ld",
    "Lds",
    "Ld-Lds",
    "Lr-Lrs",
    "Lt-Lts",
    "bands",
    "area_m2",
    "max_linear_pct",
    "rms_linear_pct",
    "area_ratio",
    "max_angle_deg",
    "stitch_rms_mm",
    "inverted",
    "folded_on_dome",
    "crossings",
];

fn row(i: &Island) -> ReportRow<'_> {
    let l = i.lengths;
    let d = i.distortion;
    ReportRow {
        zone: &i.name,
        la: format!("{:.4}", l.la),
        las: format!("{:.4}", l.las),
        dla: format!("{:.4}", l.la - l.las),
        ld: format!("{:.4}", l.ld),
        lds: format!("{:.4}", l.lds),
        dld: format!("{:.4}", l.ld - l.lds),
        dlr: format!("{:.4}", l.lr - l.lrs),
        dlt: format!("{:.4}", l.lt - l.lts),
        bands: i.stitching.bands,
        area_m2: format!("{:.3}", i.area_m2),
        max_linear_pct: format!("{:.3}", d.max_linear * 100.0),
        rms_linear_pct: format!("{:.3}", d.rms_linear * 100.0),
        area_ratio: format!("{:.5}", d.area_ratio),
        max_angle_deg: format!("{:.2}", d.max_angle_deg),
        stitch_rms_mm: format!("{:.2}", i.stitching.rms_m * 1e3),
        inverted: i.check.inverted,
        folded_on_dome: i.check.folded_on_dome,
        crossings: i.check.crossings,
    }
}

/// The report as CSV: one row per zone (the cap last, if developed).
pub fn report_csv(dev: &Development) -> String {
    crate::io::table::csv_text(dev.islands.iter().map(row), &HEADER)
}

/// The report as Markdown: the boundary table, then the distortion and the checks.
pub fn report_markdown(dev: &Development, print: &Print) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let tolerance_mm = 0.2 * print.scale;
    let worst = dev.worst_boundary_error();
    let d = dev.distortion();
    let noun = dev.surface.noun();
    let _ = writeln!(s, "# Development of the {noun}: accuracy\n");
    match dev.surface {
        Surface::Dome => {
            let _ = writeln!(
                s,
                "Method `{:?}`, bands {:.3} m, printed at 1:{} and {} dpi. Lengths in metres: La \
                 the left side of a zone along the meridian and Ld its bottom side along the \
                 section, on the dome; Las and Lds the same in the development.\n",
                dev.options.method, dev.band_m, print.scale, print.dpi
            );
        }
        Surface::Vault => {
            let _ = writeln!(
                s,
                "Each zone unrolled along its web's axis where the web is a cylinder, else \
                 projected onto the plane of its mean normal and stretched to true length; \
                 printed at 1:{} and {} dpi. Lengths in metres: La the left side of a zone up \
                 its profile and Ld its bottom side along the axis, on the vault; Las and Lds \
                 the same in the development.\n",
                print.scale, print.dpi
            );
        }
        Surface::Developable => {
            let _ = writeln!(
                s,
                "A drum, cone or frustum, developable: cut open along one generator and unrolled \
                 exactly in one zone (a cone about its apex, a drum along its plan); printed at \
                 1:{} and {} dpi. Lengths in \
                 metres: La the left side along the generator where it is cut, Ld the bottom \
                 side along the rim, on the surface; Las and Lds the same in the development.\n",
                print.scale, print.dpi
            );
        }
    }
    let _ = writeln!(
        s,
        "| Zone | La | Las | La−Las | Ld | Lds | Ld−Lds | Worst of 4 sides (mm) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|"
    );
    for i in &dev.islands {
        let l = i.lengths;
        let _ = writeln!(
            s,
            "| {} | {:.3} | {:.3} | {:+.4} | {:.3} | {:.3} | {:+.4} | {:.1} |",
            i.name,
            l.la,
            l.las,
            l.la - l.las,
            l.ld,
            l.lds,
            l.ld - l.lds,
            l.worst_side() * 1e3
        );
    }
    if let Some(budget) = dev.budget {
        let _ = writeln!(
            s,
            "\nBudget: **{:.1} mm** on the {noun} ({:.2} mm on paper at 1:{}) on every side of \
             every zone, edges stretched or shrunk by at most **{:.1} %**, with no overlap: every \
             zone meets it (its worst side is {:.1} mm off, its most stretched edge {:.1} %).",
            budget.side_m * 1e3,
            budget.side_m * 1e3 / print.scale,
            print.scale,
            budget.distortion * 100.0,
            dev.worst_side_error() * 1e3,
            dev.distortion().max_linear * 100.0
        );
    }
    if let Some(why) = &dev.cap_in_gores {
        let _ = writeln!(s, "\n{why}");
    }
    let _ = writeln!(
        s,
        "\nLargest |ΔL| over the zones: **{:.1} mm** ({:.2} mm on paper at 1:{}; a 0.2 mm line is \
         {:.0} mm on the {noun}). Over all four sides of every zone (the right and top sides too, \
         `Lr-Lrs` and `Lt-Lts` in the CSV): {:.1} mm.\n",
        worst * 1e3,
        worst * 1e3 / print.scale,
        print.scale,
        tolerance_mm,
        dev.worst_side_error() * 1e3
    );
    let _ = writeln!(
        s,
        "Over all {} edges: largest linear distortion {:.3} %, RMS {:.3} %; area in the plane \
         over area on the {noun} {:.5}; largest change of a corner angle {:.2}°.\n",
        d.edges,
        d.max_linear * 100.0,
        d.rms_linear * 100.0,
        d.area_ratio,
        d.max_angle_deg
    );
    let inverted: usize = dev.islands.iter().map(|i| i.check.inverted).sum();
    let crossings: usize = dev.islands.iter().map(|i| i.check.crossings).sum();
    let folded: usize = dev.islands.iter().map(|i| i.check.folded_on_dome).sum();
    let unlinked: usize = dev.islands.iter().map(|i| i.stitching.unlinked).sum();
    let _ = writeln!(
        s,
        "Checks: {inverted} triangles turned over by the development, {crossings} crossings of \
         an island's boundary ({}); {folded} triangles already folded on the {noun} itself; \
         {unlinked} bands that shared no vertex with the band below.",
        if inverted + crossings == 0 {
            "no island overlaps itself"
        } else {
            "see the CSV for the zones"
        }
    );
    if let Some(cap) = dev.islands.iter().find(|i| i.zone.is_none()) {
        let d = cap.distortion;
        let _ = writeln!(
            s,
            "\nThe row CAP is the summit cap, developed in one piece ({:?}); its La is its inner \
             (eye) boundary and its Ld its outer one (its rim). Inside it, edges change length by \
             up to {:.1} % (RMS {:.1} %) and its area in the plane is {:.0} % of its area on the \
             {noun}{}",
            dev.options.cap.map(|c| c.projection).unwrap_or_default(),
            d.max_linear * 100.0,
            d.rms_linear * 100.0,
            d.area_ratio * 100.0,
            if d.max_linear > 0.1 {
                ": what runs up the cap shrinks with its slope, so a cap starting higher is \
                 drawn truer inside."
            } else {
                "."
            }
        );
    }
    s
}

/// The development file: what a zone's lengths are measured along.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DevelopmentFile {
    pub scale: f64,
    pub dpi: f64,
    pub band_m: f64,
    pub islands: Vec<IslandFile>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IslandFile {
    /// The node of the developed model.
    pub name: String,
    /// TEXCOORD_1 × this = the development in metres.
    pub metres_per_uv: f64,
    pub size_m: (f64, f64),
    /// Vertices of the outer boundary's sides, in the node's vertex order.
    pub left: Vec<u32>,
    pub bottom: Vec<u32>,
    pub right: Vec<u32>,
    pub top: Vec<u32>,
    pub la: f64,
    pub las: f64,
    pub ld: f64,
    pub lds: f64,
}

pub fn development_file(dev: &Development, print: &Print) -> DevelopmentFile {
    DevelopmentFile {
        scale: print.scale,
        dpi: print.dpi,
        band_m: dev.band_m,
        islands: dev
            .islands
            .iter()
            .map(|i| IslandFile {
                name: i.name.clone(),
                metres_per_uv: metres_per_uv(i),
                size_m: (i.size_m.x, i.size_m.y),
                left: i.sides.left.clone(),
                bottom: i.sides.bottom.clone(),
                right: i.sides.right.clone(),
                top: i.sides.top.clone(),
                la: i.lengths.la,
                las: i.lengths.las,
                ld: i.lengths.ld,
                lds: i.lengths.lds,
            })
            .collect(),
    }
}

fn metres_per_uv(i: &Island) -> f64 {
    i.size_m.x.max(i.size_m.y).max(1e-9)
}

/// The developed model: one node per island, UV0 into the collage image `collage_png`
/// (laid out by `layout` over `size_px`), UV1 the island fitted into [0, 1]².
pub fn developed_model(
    dev: &Development,
    layout: &Layout,
    print: &Print,
    collage_png: &str,
) -> Vec<u8> {
    let (w, h) = sheet_size(layout, print);
    let ppm = print.px_per_m();
    let mut nodes = Vec::new();
    for place in &layout.placements {
        let i = &dev.islands[place.island];
        let fit = metres_per_uv(i);
        let mut mesh = Mesh {
            positions: i.mesh.positions.iter().map(|p| p.as_vec3()).collect(),
            uv0: i
                .plane
                .iter()
                .map(|p| {
                    let px = super::sheets::drawing_to_px(*p + place.offset, layout, ppm);
                    Vec2::new((px.x / w as f64) as f32, (px.y / h as f64) as f32)
                })
                .collect(),
            uv1: i.plane.iter().map(|p| (*p / fit).as_vec2()).collect(),
            indices: i.mesh.triangles.iter().flatten().copied().collect(),
            ..Default::default()
        };
        mesh.compute_normals();
        nodes.push(Node {
            name: i.name.clone(),
            mesh,
            material: 0,
            colors: Vec::new(),
        });
    }
    write_glb(&Document {
        root_name: "development".into(),
        nodes,
        materials: vec![Material {
            name: "development".into(),
            base_color: [1.0; 4],
            metallic: 0.0,
            roughness: 0.9,
            base_color_texture: Some(0),
            normal_texture: None,
            double_sided: true,
            emissive: [0.0; 3],
        }],
        images: vec![Image::Uri(collage_png.into())],
    })
}

/// The UV0 of every corner of every triangle of `mesh` (zero where it has none).
pub fn corner_uvs(mesh: &Mesh) -> Vec<Vec2> {
    mesh.indices
        .iter()
        .map(|&v| mesh.uv0.get(v as usize).copied().unwrap_or(Vec2::ZERO))
        .collect()
}

/// Which sheets to print, and how the PDF is laid out.
#[derive(Clone, Debug, PartialEq)]
pub struct Outputs {
    /// One image per zone.
    pub zone_sheets: bool,
    pub collage: bool,
    /// The paper of `development.pdf`.
    pub paper: Paper,
    /// What the prints say was developed: the model and its node.
    pub source: String,
}

impl Outputs {
    /// How many files [`write_development`] writes for `dev`.
    pub fn count(&self, dev: &Development) -> usize {
        6 + usize::from(self.collage)
            + if self.zone_sheets {
                dev.islands.len()
            } else {
                0
            }
    }
}

/// Writes the report, the development file, the developed model and the sheets into `dir`,
/// reporting each file to `wrote` as it is done, with how many are and the seconds that file
/// took (for a progress bar and the timings). The fresco is the texture `image` on `mesh`'s
/// UV0. The PDF, the collage and the zone sheets are made on all cores at once, so files are
/// reported in the order they are done.
///
/// The files are one set: they are written into a folder of their own inside `dir` and moved
/// in together once every one of them is whole, so a run that fails part way (a sheet too
/// large, a full disk) leaves the previous development as it was, or nothing, and says why.
/// The files of a previous development in `dir` that this one does not write (the sheets of
/// zones it no longer has) are then removed, so the folder never mixes two developments.
pub fn write_development(
    dev: &Development,
    mesh: &Mesh,
    image: &image::RgbImage,
    print: &Print,
    outputs: Outputs,
    dir: &Path,
    mut wrote: impl FnMut(&Path, usize, usize, f64) + Send,
) -> Result<Vec<PathBuf>, String> {
    let at = |path: &Path, e: std::io::Error| format!("{}: {e}", path.display());
    std::fs::create_dir_all(dir).map_err(|e| at(dir, e))?;
    let staging = dir.join(format!(".development.{}.tmp", std::process::id()));
    if staging.exists() {
        std::fs::remove_dir_all(&staging).map_err(|e| at(&staging, e))?;
    }
    std::fs::create_dir(&staging).map_err(|e| at(&staging, e))?;
    let names = match write_set(
        dev,
        mesh,
        image,
        print,
        outputs,
        &staging,
        |name, k, n, s| wrote(&dir.join(name), k, n, s),
    ) {
        Ok(names) => names,
        Err(e) => {
            std::fs::remove_dir_all(&staging).ok();
            return Err(e);
        }
    };
    let previous = previous_set(dir);
    let mut written = Vec::with_capacity(names.len());
    for name in &names {
        let to = dir.join(name);
        std::fs::rename(staging.join(name), &to).map_err(|e| at(&to, e))?;
        written.push(to);
    }
    std::fs::remove_dir(&staging).ok();
    for old in previous.iter().filter(|old| !names.contains(old)) {
        std::fs::remove_file(dir.join(old)).ok();
    }
    Ok(written)
}

/// The names of the files of the development in `dir`, as its development file lists them
/// (none where there is none, or it cannot be read).
fn previous_set(dir: &Path) -> Vec<String> {
    let Some(file) = std::fs::read_to_string(dir.join("development.ron"))
        .ok()
        .and_then(|text| ron::from_str::<DevelopmentFile>(&text).ok())
    else {
        return Vec::new();
    };
    let mut names: Vec<String> = [
        "development.csv",
        "development.md",
        "development.ron",
        "developed.glb",
        "development.pdf",
        "development.dxf",
        "collage.png",
    ]
    .map(String::from)
    .into();
    names.extend(file.islands.iter().map(|i| zone_sheet_name(&i.name)));
    names
}

/// The file name of the sheet of the zone (or cap) named `zone`.
fn zone_sheet_name(zone: &str) -> String {
    format!("zone_{zone}.png")
}

/// Writes the set into `dir`, each file as it is done to `wrote` by name; returns the names,
/// in the set's order.
fn write_set(
    dev: &Development,
    mesh: &Mesh,
    image: &image::RgbImage,
    print: &Print,
    outputs: Outputs,
    dir: &Path,
    wrote: impl FnMut(&str, usize, usize, f64) + Send,
) -> Result<Vec<String>, String> {
    let total = outputs.count(dev);
    let reported = std::sync::Mutex::new((0, wrote));
    // A file done, with the seconds since it was begun.
    let report = |name: &str, start: std::time::Instant| {
        let mut r = reported.lock().unwrap_or_else(|e| e.into_inner());
        r.0 += 1;
        let k = r.0;
        (r.1)(name, k, total, start.elapsed().as_secs_f64());
    };
    // Each file made and written, then reported.
    let put = |name: String, bytes: &dyn Fn() -> Result<Vec<u8>, String>| {
        let start = std::time::Instant::now();
        let path = dir.join(&name);
        // Flushed to disk before the set is moved in, as every file Cupola writes.
        write_atomic(&path, &bytes()?).map_err(|e| format!("{}: {e}", path.display()))?;
        report(&name, start);
        Ok::<String, String>(name)
    };
    let collage = collage_layout(dev, print);
    let mut written = vec![
        put("development.csv".into(), &|| {
            Ok(report_csv(dev).into_bytes())
        })?,
        put("development.md".into(), &|| {
            Ok(report_markdown(dev, print).into_bytes())
        })?,
        put("development.ron".into(), &|| {
            ron::ser::to_string_pretty(&development_file(dev, print), Default::default())
                .map(String::into_bytes)
                .map_err(|e| format!("the development file: {e}"))
        })?,
        put("developed.glb".into(), &|| {
            Ok(developed_model(dev, &collage, print, "collage.png"))
        })?,
        put("development.dxf".into(), &|| {
            Ok(development_dxf(dev, print).into_bytes())
        })?,
    ];
    let corner_uv = corner_uvs(mesh);
    let fresco = Fresco::new(image, &corner_uv);
    let title = TitleBlock {
        source: outputs.source.clone(),
        date: chrono::Local::now().format("%Y-%m-%d").to_string(),
    };
    // The rasters, each on a core of its own: the collage and the zone sheets, each sheet
    // drawn once for its PNG and the PDF's raster of the zone; the PDF's own where there are
    // no sheets.
    enum Raster {
        Pdf,
        Collage,
        Zone(usize),
    }
    let mut rasters = Vec::new();
    if !outputs.zone_sheets {
        rasters.push(Raster::Pdf);
    }
    if outputs.collage {
        rasters.push(Raster::Collage);
    }
    if outputs.zone_sheets {
        rasters.extend((0..dev.islands.len()).map(Raster::Zone));
    }
    let pdf = |zones: Option<Vec<Option<pdf::Raster>>>| {
        put("development.pdf".into(), &|| match &zones {
            Some(zones) => pdf::pdf_with_rasters(dev, zones, print, outputs.paper, &title),
            None => development_pdf(dev, Some(&fresco), print, outputs.paper, &title),
        })
    };
    let made: Vec<(String, Option<pdf::Raster>)> = rasters
        .par_iter()
        .map(|raster| match raster {
            Raster::Pdf => pdf(None).map(|name| (name, None)),
            Raster::Collage => {
                let start = std::time::Instant::now();
                let name = "collage.png";
                write_sheet(&dir.join(name), dev, &collage, &fresco, print)
                    .map_err(|e| e.to_string())?;
                report(name, start);
                Ok((name.to_string(), None))
            }
            Raster::Zone(k) => {
                let start = std::time::Instant::now();
                let name = zone_sheet_name(&dev.islands[*k].name);
                let layout = zone_layout(dev, *k, print);
                let raster = write_sheet_and_raster(&dir.join(&name), dev, &layout, &fresco, print)
                    .map_err(|e| format!("{name}: {e}"))?;
                report(&name, start);
                Ok((name, Some(raster)))
            }
        })
        .collect::<Result<_, String>>()?;
    let (names, zones): (Vec<String>, Vec<Option<pdf::Raster>>) = made.into_iter().unzip();
    let pdf_name = if outputs.zone_sheets {
        pdf(Some(
            zones
                .into_iter()
                .skip(usize::from(outputs.collage))
                .collect(),
        ))?
    } else {
        names[0].clone()
    };
    // In the set's order: the PDF after the model, the DXF after it.
    written.insert(4, pdf_name);
    written.extend(names.into_iter().skip(usize::from(!outputs.zone_sheets)));
    Ok(written)
}
