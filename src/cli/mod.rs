//! The command line: `cupola [SUBCOMMAND]`. With no subcommand it opens the walkthrough on
//! the bundled default scene, `scenes/neoria.ron`.

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

pub mod bake;
pub mod develop;
pub mod drawing;
pub mod flatness;
pub mod info;
pub mod measure;
pub mod progress_bar;
pub mod reconstruct;
pub mod report;

#[derive(Parser, Debug)]
#[command(
    name = "cupola",
    version,
    about = "Walkthroughs of surveyed monuments and planar developments of frescoed domes"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// How the walkthrough and its renders are lit, beside the preset: what `view` and `render`
/// share.
#[derive(clap::Args, Debug, Clone, Copy, PartialEq)]
pub struct LightArgs {
    /// Light the preset (the scene's first, without `--lighting`) in real time instead of
    /// with its baked lightmaps.
    #[arg(long)]
    pub realtime: bool,
    /// Exposure: `auto` (metered from the view, as an eye or a camera does: the inside of a
    /// hall as readable as the sunlit quay), `preset` (the lighting preset's own), or an EV100.
    #[arg(long, default_value = "auto", allow_negative_numbers = true)]
    pub exposure: crate::lighting::exposure::ExposureMode,
    /// Exposure compensation in stops, on any exposure: + brighter, − darker.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub compensate: f32,
}

/// How a dome is cut into zones at a drawing scale: what `segment` and `develop` share.
#[derive(clap::Args, Debug, Clone, Copy, PartialEq)]
pub struct ZoneArgs {
    /// Drawing scale denominator N (1:N): 100 when absent, or the scale a scene gives its
    /// surface.
    #[arg(long)]
    pub scale: Option<f64>,
    /// Graphic tolerance on paper, mm; each zone's projection error on the dome keeps within
    /// this × N.
    #[arg(long, default_value_t = 0.2)]
    pub tolerance_mm: f64,
    /// Height of the projection bands, m.
    #[arg(long, default_value_t = 0.25)]
    pub band: f64,
}

impl ZoneArgs {
    /// The segmentation these arguments ask for.
    pub fn segment_options(&self) -> cupola_core::dome::SegmentOptions {
        cupola_core::dome::SegmentOptions {
            scale: self.scale.unwrap_or(100.0),
            graphic_tolerance_mm: self.tolerance_mm,
            band_m: self.band,
            ..Default::default()
        }
    }
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the walkthrough on a scene (.ron) or on a model (glTF 2.0 .glb or .gltf, OBJ,
    /// PLY).
    View(ViewArgs),
    /// Rebuild the bundled demo assets deterministically (byte for byte).
    Generate {
        /// Repository root to write assets/ under.
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
    /// Reconstruct a model from total-station points: a TIN per wall, openings as holes,
    /// reveals, midpoint subdivision; one glTF node per wall.
    Reconstruct {
        /// Survey CSV (id, E, N, H, code; see "Survey codes" in the README).
        survey: PathBuf,
        /// The model to write (.glb).
        #[arg(short, long, default_value = "reconstruction.glb")]
        output: PathBuf,
        /// Levels of midpoint subdivision (each triangle into four), exactly; by default 2,
        /// and more on curved surfaces until no facet strays 1 mm from its surface.
        #[arg(long)]
        subdivide: Option<u32>,
        /// Report the model's distance (RMS, max) to this true surface (.glb, same frame).
        #[arg(long)]
        truth: Option<PathBuf>,
        /// Leave out rows that cannot be read (they are listed) instead of failing.
        #[arg(long)]
        lenient: bool,
        /// Write the model in this scene's frame (its georeference's origin).
        #[arg(long, conflicts_with = "origin")]
        scene: Option<PathBuf>,
        /// The frame's origin as E,N,H in metres; the survey's middle when neither is given.
        #[arg(long)]
        origin: Option<String>,
        /// An image tiled over every surface through UV0 (embedded in the .glb).
        #[arg(long)]
        texture: Option<PathBuf>,
        /// Metres of surface per repeat of the texture (UV0 = metres / this).
        #[arg(long, default_value_t = 1.0)]
        tile: f64,
        /// Make a surface as this kind whatever its fit finds: SURFACE=plane|cylinder|vault|
        /// dome|free-form (repeat for several).
        #[arg(long = "kind", value_name = "SURFACE=KIND")]
        kinds: Vec<String>,
    },
    /// Write an HTML report of a scene's hotspots: each state rendered from its view, each
    /// proposal with its quantities (area new and over today's fabric, volume added and taken
    /// away).
    Report {
        /// Scene (.ron).
        scene: PathBuf,
        /// Output folder (index.html and the images).
        #[arg(short, long, default_value = "report")]
        output: PathBuf,
        /// Size of each image, e.g. 960x540.
        #[arg(long, default_value = "960x540", value_parser = parse_size)]
        size: (u32, u32),
    },
    /// Bake a scene's lightmaps: sun, sky, lamps and bounced light, for one lighting preset
    /// or all of them.
    Bake {
        /// Scene (.ron) with `lighting` presets.
        scene: PathBuf,
        /// The preset to bake (its name); every preset when absent.
        #[arg(long, conflicts_with = "all")]
        preset: Option<String>,
        /// Bake every preset (the default).
        #[arg(long)]
        all: bool,
        /// Draft (quick, noisier) or final (what ships).
        #[arg(long, value_enum, default_value = "final")]
        quality: bake::Quality,
        /// Also bake each proposal shown as built (one at a time, the rest as today), for
        /// the light it changes round it.
        #[arg(long)]
        proposals: bool,
    },
    /// List a scene's hotspots: ids, titles, state names and each proposal's quantities (area
    /// new and over today's fabric, volume added and taken away).
    Hotspots {
        /// Scene (.ron).
        scene: PathBuf,
    },
    /// What a file holds: its kind, elements, attributes, bounds (in the CRS too), the files
    /// it needs found or missing, and its warnings. A scene (.ron), a model (.glb, .gltf,
    /// .obj, .ply), a point cloud (.las, .laz, .e57), a survey (.csv) or a lightmap (.hdr).
    Info { file: PathBuf },
    /// Measure on a scene's surfaces from points given in its CRS (E,N,H each, separated by
    /// spaces or `;`): polylines, areas, angles, heights, offsets from a fitted plane.
    Measure(MeasureArgs),
    /// Draw a scene orthographically at 1:N: a plan cut at a height, a section along a line,
    /// an elevation from a side or a cut through three points, with its CRS grid, north arrow,
    /// scale bar and title block, as PDF, SVG, PNG or DXF.
    Drawing(DrawingArgs),
    /// A surface's lean and flatness: the signed distance of a node (or a region of it) from
    /// its best-fit plane or cylinder, with the fit, a histogram and a false-colour map.
    Flatness {
        /// Scene (.ron) or model.
        scene: PathBuf,
        /// The node of the model to read (a wall, a vault).
        #[arg(long)]
        node: String,
        /// Against the best-fit cylinder (a vault) instead of the plane.
        #[arg(long)]
        cylinder: bool,
        /// Only the region inside this polygon of points "E,N,H E,N,H …" on the surface.
        #[arg(long, value_name = "POINTS")]
        region: Option<String>,
        /// Only the faces looking this way: north, east, south, west, an azimuth, up or down
        /// (a wall's outer face; a vault's intrados is `down`).
        #[arg(long)]
        facing: Option<String>,
        /// Write the map as a PNG.
        #[arg(short, long)]
        output: Option<PathBuf>,
    },
    /// Render one frame of a scene offscreen (no window needed) to a PNG.
    Render(RenderArgs),
    /// Segment a dome into zones fit for a drawing scale: curvature maps, sectors, zones.
    Segment(SegmentArgs),
    /// Develop a dome (AMOP) or a vault into a true-size, printable plan: zone sheets, the
    /// collage, the developed model and the accuracy report.
    Develop(DevelopArgs),
}

/// `cupola measure`: what to read, each option repeatable.
#[derive(clap::Args, Debug, Clone)]
pub struct MeasureArgs {
    /// Scene (.ron) or model.
    pub scene: PathBuf,
    /// A polyline's points: its length in 3D and in plan, and its rise.
    #[arg(long, value_name = "POINTS")]
    pub polyline: Vec<String>,
    /// A polygon's corners: its area on the surface and on its best plane, and that plane.
    #[arg(long, value_name = "POINTS")]
    pub area: Vec<String>,
    /// Three points, an arm's end, the vertex, the other end: the angle at the vertex.
    #[arg(long, value_name = "POINTS")]
    pub angle: Vec<String>,
    /// Points whose height above --level is read.
    #[arg(long, value_name = "POINTS")]
    pub height: Vec<String>,
    /// The level of --height, H in the CRS.
    #[arg(long, allow_negative_numbers = true)]
    pub level: Option<f64>,
    /// A region's corners: the plane fitted to the surface inside it (its facing, lean, RMS).
    #[arg(long, value_name = "POINTS")]
    pub plane: Vec<String>,
    /// Points whose offset from the last --plane is read (a wall's out-of-plumb, a sag).
    #[arg(long, value_name = "POINTS")]
    pub offset: Vec<String>,
    /// Also write the readings: .csv (the Measure window's columns), .geojson (in the scene's
    /// CRS) or .dxf (in its metres).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
}

/// `cupola drawing`: the view, the scale, what to draw and where it goes.
#[derive(clap::Args, Debug, Clone)]
#[command(group(clap::ArgGroup::new("view").required(true).args(["plan", "section", "elevation", "through"])))]
pub struct DrawingArgs {
    /// Scene (.ron) or model.
    pub scene: PathBuf,
    /// A plan: the level cut at this height (H in the CRS, metres), looking down.
    #[arg(long, allow_negative_numbers = true, value_name = "H")]
    pub plan: Option<f64>,
    /// A section: the plumb cut along E1,N1,E2,N2 (CRS), looking to the left of the way
    /// from the first point to the second.
    #[arg(long, value_name = "E1,N1,E2,N2", allow_negative_numbers = true)]
    pub section: Option<String>,
    /// An elevation from a side: east, west, north, south or the side's azimuth in degrees.
    #[arg(long, value_name = "SIDE")]
    pub elevation: Option<String>,
    /// A cut through three points "E,N,H E,N,H E,N,H".
    #[arg(long, value_name = "POINTS")]
    pub through: Option<String>,
    /// The scale, 1:N.
    #[arg(long, default_value_t = 50.0)]
    pub scale: f64,
    /// The output files; each one's extension gives its format (.pdf, .svg, .png, .dxf).
    #[arg(short, long, required = true)]
    pub output: Vec<PathBuf>,
    /// The paper; the smallest that holds the drawing when absent.
    #[arg(long, value_enum)]
    pub paper: Option<PaperArg>,
    /// Draw the fabric beyond as lines only, without the shaded raster.
    #[arg(long)]
    pub no_shade: bool,
    /// Draw the fabric beyond shaded only, without its lines.
    #[arg(long)]
    pub no_lines: bool,
    /// How far beyond the cut to look, metres.
    #[arg(long)]
    pub depth: Option<f64>,
    /// The part to draw, X1,Y1,X2,Y2 in the drawing's coordinates (a plan's E,N; a
    /// section's chainage and H); round what the cut crosses when absent.
    #[arg(long, value_name = "X1,Y1,X2,Y2", allow_negative_numbers = true)]
    pub window: Option<String>,
    /// A dimension line X1,Y1,X2,Y2 in the drawing's coordinates (repeatable).
    #[arg(long, value_name = "X1,Y1,X2,Y2", allow_negative_numbers = true)]
    pub dimension: Vec<String>,
    /// Resolution of the shaded raster and of a PNG, dots per inch.
    #[arg(long, default_value_t = 150.0)]
    pub dpi: f64,
    /// Draw this hotspot (its id) in --state instead of as it is today.
    #[arg(long)]
    pub hotspot: Option<String>,
    /// The hotspot's state (`today` or an alternative's name).
    #[arg(long, requires = "hotspot", default_value = "today")]
    pub state: String,
}

impl DrawingArgs {
    /// The request these arguments make.
    pub fn request(&self) -> Result<crate::cli::drawing::Request, String> {
        use crate::cli::drawing::{parse_numbers, parse_pair, parse_side, parse_three};
        use cupola_core::drawing::View;
        let view = if let Some(height) = self.plan {
            View::Plan { height }
        } else if let Some(s) = &self.section {
            let v = parse_numbers(s, 4, "a section E1,N1,E2,N2")?;
            View::Section {
                from: glam::DVec2::new(v[0], v[1]),
                to: glam::DVec2::new(v[2], v[3]),
            }
        } else if let Some(side) = &self.elevation {
            View::Elevation {
                azimuth_deg: parse_side(side)?,
            }
        } else if let Some(t) = &self.through {
            View::Plane {
                points: parse_three(t)?,
            }
        } else {
            return Err("give --plan, --section, --elevation or --through".into());
        };
        let options = cupola_core::drawing::DrawingOptions {
            scale: self.scale,
            shaded: !self.no_shade,
            lines: !self.no_lines,
            depth: self.depth,
            dpi: self.dpi,
            window: self
                .window
                .as_deref()
                .map(|w| parse_pair(w, "a window X1,Y1,X2,Y2"))
                .transpose()?,
            dimensions: self
                .dimension
                .iter()
                .map(|d| parse_pair(d, "a dimension X1,Y1,X2,Y2"))
                .collect::<Result<_, _>>()?,
        };
        Ok(crate::cli::drawing::Request {
            view,
            options,
            paper: self.paper.map(Into::into),
            state: self.hotspot.clone().map(|h| (h, self.state.clone())),
            outputs: self.output.clone(),
        })
    }
}

/// `cupola view`: the walkthrough's scene and how it starts.
#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// Scene or model; the bundled Neoria scene when absent.
    pub path: Option<PathBuf>,
    /// Capture the window to this PNG once the scene is ready, then exit.
    #[arg(long)]
    pub screenshot: Option<PathBuf>,
    /// Window size, e.g. 1600x900.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// Start on the dome's Gaussian or mean curvature, or its zones.
    #[arg(long, value_enum)]
    pub dome: Option<DomeViewArg>,
    /// Start with strokes along the dome's principal directions (strongest bending).
    #[arg(long)]
    pub directions: bool,
    /// Develop the dome (AMOP) once it is segmented, and show the development.
    #[arg(long)]
    pub develop: bool,
    /// Rebuild the model from this survey CSV once the scene is in place (as the Survey
    /// window's Reconstruct does).
    #[arg(long)]
    pub reconstruct: Option<PathBuf>,
    /// Play the scene's tour, full screen, once the scene is in place.
    #[arg(long)]
    pub tour: bool,
    /// Start at this hotspot's view with its card open (its id; `cupola hotspots SCENE`
    /// lists them).
    #[arg(long)]
    pub hotspot: Option<String>,
    /// The state to show at the hotspot (`today` or an alternative's name).
    #[arg(long, requires = "hotspot", default_value = "today")]
    pub state: String,
    /// Compare the state with this one: the view split at a divider (a swipe).
    #[arg(long, requires = "hotspot")]
    pub compare: Option<String>,
    /// Show the comparison as two whole views side by side instead of a swipe.
    #[arg(long, requires = "compare")]
    pub side_by_side: bool,
    /// Start under this lighting preset (its name; the scene's first when absent).
    #[arg(long)]
    pub lighting: Option<String>,
    /// Open the Section window on a plan cut at this height (H in the CRS, metres) once the
    /// scene is in place.
    #[arg(long, allow_negative_numbers = true, value_name = "H")]
    pub plan: Option<f64>,
    #[command(flatten)]
    pub light: LightArgs,
}

/// `cupola segment`: the dome and where its zones go.
#[derive(clap::Args, Debug, Clone)]
pub struct SegmentArgs {
    /// The dome (.glb, .gltf, Y up; .obj, .ply, z up or in CRS coordinates; a point cloud,
    /// .las, .laz, .e57, meshed into its surface).
    pub model: PathBuf,
    #[command(flatten)]
    pub zones: ZoneArgs,
    /// The mesh node to segment; the one with the most triangles when absent.
    #[arg(long)]
    pub node: Option<String>,
    /// Output folder for zones.ron, zones.csv and the images.
    #[arg(short, long, default_value = "zones")]
    pub output: PathBuf,
}

/// `cupola develop`: the painted surface, its fresco, the development's options and its
/// print.
#[derive(clap::Args, Debug, Clone)]
pub struct DevelopArgs {
    /// The painted surface (.glb, .gltf, .obj, .ply, or a .las, .laz, .e57 cloud meshed;
    /// textured with its fresco), or a scene (.ron)
    /// that names one (its `develop`, else its `dome`).
    pub model: PathBuf,
    /// Develop it as a dome (segmentation and AMOP), as a vault (web by web: cylinders
    /// unrolled exactly, other surfaces projected zone by zone) or as a drum, cone or
    /// frustum (its straight profile unrolled exactly, whole); `auto` reads which.
    #[arg(long, value_enum, default_value = "auto")]
    pub surface: SurfaceArg,
    #[command(flatten)]
    pub zones: ZoneArgs,
    /// Print resolution, dots per inch.
    #[arg(long, default_value_t = 300.0)]
    pub dpi: f64,
    /// How bands are projected and joined.
    #[arg(long, value_enum, default_value = "true-length")]
    pub method: MethodArg,
    /// Develop the summit cap above this height over the impost (m) in one piece.
    #[arg(long)]
    pub cap_above: Option<f64>,
    /// The cap's projection: orthographic along the dome's axis keeps every level section
    /// (the rim, the eye) at its length on any plan; stereographic is conformal and only
    /// for a spherical cap.
    #[arg(long, value_enum, default_value = "orthographic")]
    pub cap_projection: CapArg,
    /// The fresco image; the model's own base-colour texture when absent.
    #[arg(long)]
    pub fresco: Option<PathBuf>,
    /// The mesh node to develop; the one with the most triangles when absent.
    #[arg(long)]
    pub node: Option<String>,
    /// Write only the collage, not one sheet per zone.
    #[arg(long)]
    pub no_zone_sheets: bool,
    /// The paper of `development.pdf`: each zone at the scale, tiled over as many pages as
    /// it needs.
    #[arg(long, value_enum, default_value = "a3")]
    pub paper: PaperArg,
    /// The error allowed on any side of any zone, in millimetres on the dome; zones that miss
    /// it are divided until none does. The scale's graphic tolerance when absent (0.2 mm on
    /// paper: 20 mm at 1:100).
    #[arg(long)]
    pub max_error_mm: Option<f64>,
    /// The most an edge may be stretched or shrunk, in percent of its length on the dome
    /// (measured at the drawing's resolution); zones that miss it are divided, and a summit
    /// cap that misses it is developed in gores. 10 when absent.
    #[arg(long)]
    pub max_distortion: Option<f64>,
    /// Output folder.
    #[arg(short, long, default_value = "development")]
    pub output: PathBuf,
}

/// `cupola render`: the scene, the view, the overlays and the image.
#[derive(clap::Args, Debug, Clone)]
pub struct RenderArgs {
    /// Scene (.ron) or model (.glb, .gltf, .obj, .ply).
    pub scene: PathBuf,
    /// Viewpoint name, or several split at commas (each to its own file, rendered by one app,
    /// as a walk from one to the next); the spawn viewpoint when absent.
    #[arg(long)]
    pub viewpoint: Option<String>,
    /// Image size, e.g. 1280x720.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Draw the survey points (green).
    #[arg(long)]
    pub survey_points: bool,
    /// Colour the surfaces by survey points per m².
    #[arg(long)]
    pub density: bool,
    /// Segment the dome and show its Gaussian or mean curvature, or its zones.
    #[arg(long, value_enum)]
    pub dome: Option<DomeViewArg>,
    /// Segment the dome and draw strokes along its principal directions.
    #[arg(long)]
    pub directions: bool,
    /// Rebuild the model from this survey CSV first and render the reconstruction.
    #[arg(long)]
    pub reconstruct: Option<PathBuf>,
    /// Render from this hotspot's view (its id; `cupola hotspots SCENE` lists them).
    #[arg(long)]
    pub hotspot: Option<String>,
    /// The state to show at the hotspot (`today` or an alternative's name).
    #[arg(long, requires = "hotspot", default_value = "today")]
    pub state: String,
    /// Render under this lighting preset (its name; the scene's first when absent); several,
    /// comma-separated, render one after another in the same run, switched in place, each
    /// to `OUTPUT-<preset>.png`.
    #[arg(long)]
    pub lighting: Option<String>,
    #[command(flatten)]
    pub light: LightArgs,
}

/// What `develop` takes the surface for.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SurfaceArg {
    Auto,
    Dome,
    Vault,
    Cone,
}

impl From<SurfaceArg> for develop::SurfaceChoice {
    fn from(s: SurfaceArg) -> Self {
        match s {
            SurfaceArg::Auto => develop::SurfaceChoice::Auto,
            SurfaceArg::Dome => develop::SurfaceChoice::Dome,
            SurfaceArg::Vault => develop::SurfaceChoice::Vault,
            SurfaceArg::Cone => develop::SurfaceChoice::Cone,
        }
    }
}

/// How `develop` projects and joins the bands.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum MethodArg {
    /// Each band unrolled to true length and sewn meridian by meridian (Cupola's).
    TrueLength,
    /// True length, sewn from each zone's middle band: a third of the shear, sides within a few
    /// millimetres.
    Balanced,
    /// Orthographic projection, rigid fit, shared vertices merged at their mean (the study's).
    Study,
}

impl From<MethodArg> for cupola_core::dome::development::Method {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::TrueLength => Self::TrueLength,
            MethodArg::Balanced => Self::Balanced,
            MethodArg::Study => Self::Study,
        }
    }
}

/// The paper sizes `develop --paper` lays the PDF out on (ISO 216).
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PaperArg {
    A4,
    A3,
    A2,
    A1,
    A0,
}

impl From<PaperArg> for cupola_core::dome::development::Paper {
    fn from(p: PaperArg) -> Self {
        match p {
            PaperArg::A4 => Self::A4,
            PaperArg::A3 => Self::A3,
            PaperArg::A2 => Self::A2,
            PaperArg::A1 => Self::A1,
            PaperArg::A0 => Self::A0,
        }
    }
}

/// How `develop --cap-above` develops the summit cap.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum CapArg {
    Stereographic,
    Orthographic,
}

impl From<CapArg> for cupola_core::dome::development::CapProjection {
    fn from(c: CapArg) -> Self {
        match c {
            CapArg::Stereographic => Self::Stereographic,
            CapArg::Orthographic => Self::Orthographic,
        }
    }
}

/// The dome views `render --dome` can show.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum DomeViewArg {
    Gaussian,
    Mean,
    Zones,
}

impl From<DomeViewArg> for crate::dome::DomeView {
    fn from(v: DomeViewArg) -> Self {
        match v {
            DomeViewArg::Gaussian => crate::dome::DomeView::Gaussian,
            DomeViewArg::Mean => crate::dome::DomeView::Mean,
            DomeViewArg::Zones => crate::dome::DomeView::Zones,
        }
    }
}

/// The glTF file a model is read as: a plain glTF itself, a packed glTF's plain copy, an OBJ
/// or PLY converted as the walkthrough opens it alone (its own layout; CRS coordinates about
/// its middle), a point cloud's surface meshed; the reader's warnings printed.
pub fn model_glb(path: &Path) -> Result<std::path::PathBuf, String> {
    use cupola_core::io::model::{self, Kind};
    let (converted, _) = match model::kind(path) {
        None => return Ok(path.to_owned()),
        // A dome's or a vault's cloud is meshed into its surface.
        Some(Kind::Cloud) => model::cloud_surface(path),
        Some(Kind::Ply) if !cupola_core::io::ply::has_faces(path).unwrap_or(true) => {
            model::cloud_surface(path)
        }
        Some(_) => model::alone(path),
    }
    .map_err(|e| format!("{}: {e}", path.display()))?;
    for w in &converted.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(converted.glb)
}

/// A dome's mesh as `segment` and `develop` read it: the glTF it is read from
/// ([`model_glb`]), its node's name and its mesh.
pub struct DomeMesh {
    pub glb: std::path::PathBuf,
    pub name: String,
    pub mesh: cupola_core::geometry::Mesh,
}

/// Reads the dome mesh to segment from a model (glTF, OBJ, PLY, a cloud's surface): the node named `node`,
/// else the mesh with the most triangles (the shell, not its drum or floor).
pub fn dome_mesh(path: &Path, node: Option<&str>) -> Result<DomeMesh, String> {
    let glb = model_glb(path)?;
    // The model as a whole first, as the walkthrough reads it: its faults, and its warnings
    // (the reader's were printed with its reading).
    let checked =
        cupola_core::io::gltf::check_model(&glb).map_err(|e| format!("{}: {e}", path.display()))?;
    for w in &checked.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    let meshes = checked.meshes;
    let chosen = match node {
        Some(name) => meshes
            .into_iter()
            .find(|m| m.name == name)
            .ok_or_else(|| format!("{}: no mesh node named `{name}`", path.display()))?,
        None => meshes
            .into_iter()
            .max_by_key(|m| m.mesh.triangle_count())
            .ok_or_else(|| format!("{}: the file has no triangle mesh", path.display()))?,
    };
    Ok(DomeMesh {
        glb,
        name: chosen.name,
        mesh: chosen.mesh,
    })
}

/// `cupola segment`: segments the dome, draws the progress bar, writes the outputs and a
/// summary. Returns the segmentation for callers that go on with it.
pub fn segment(
    model: &Path,
    node: Option<&str>,
    options: &cupola_core::dome::SegmentOptions,
    out: &Path,
) -> Result<cupola_core::dome::Segmentation, String> {
    let start = std::time::Instant::now();
    let DomeMesh { name, mesh, .. } = dome_mesh(model, node)?;
    println!(
        "{}: node `{name}`, {} vertices, {} triangles; 1:{} → tolerance {:.1} mm",
        model.display(),
        mesh.positions.len(),
        mesh.triangle_count(),
        options.scale,
        options.tolerance_m() * 1e3
    );
    let progress = cupola_core::progress::Progress::default();
    let (seg, seconds) =
        progress_bar::run_with_bar("segment", "curvature, sectors, zones", &progress, || {
            cupola_core::dome::segment_dome(&mesh, options, &progress)
        })?;
    let seg = seg.map_err(|e| format!("{}: {e}", model.display()))?;
    let written = cupola_core::dome::write_zone_report(&mesh, &seg, out)?;
    let c = &seg.curvature_options;
    println!(
        "curvature: {:?}, smoothing {:.2} m; {} main sectors; K changes sign at {}",
        c.gaussian,
        c.smoothing_m,
        seg.sectors.len(),
        if seg.sign_change_heights.is_empty() {
            "no height".to_string()
        } else {
            seg.sign_change_heights
                .iter()
                .map(|h| format!("y = {h:.3} m"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    let worst = seg.zones.iter().map(|z| z.delta_max_mm).fold(0.0, f64::max);
    println!(
        "{} zones, largest predicted error {worst:.2} mm of {:.1} mm; segmented in {seconds:.2} s, {:.2} s in all",
        seg.zones.len(),
        seg.tolerance_mm,
        start.elapsed().as_secs_f32()
    );
    println!(
        "timings: {}",
        seg.timings
            .iter()
            .map(|(what, s)| format!("{what} {s:.3} s"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for f in written {
        println!("wrote {}", f.display());
    }
    Ok(seg)
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT"))?;
    let parse = |v: &str| -> Result<u32, String> {
        let n: u32 = v
            .trim()
            .parse()
            .map_err(|_| format!("`{v}` is not a whole number"))?;
        if (16..=8192).contains(&n) {
            Ok(n)
        } else {
            Err(format!("{n} is outside 16..8192"))
        }
    };
    Ok((parse(w)?, parse(h)?))
}

/// The bundled default scene: `scenes/neoria.ron` under the working directory, else under the
/// source tree the binary was built from.
pub fn default_scene_path() -> PathBuf {
    let local = PathBuf::from("scenes/neoria.ron");
    if local.exists() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/neoria.ron")
    }
}

/// The index of lighting preset `name` in `scene` (`--lighting`), or why there is none.
pub fn lighting_preset(scene: &cupola_core::scene::SceneDef, name: &str) -> Result<usize, String> {
    let presets = scene.lighting.as_ref().map_or(&[][..], |l| &l.presets);
    presets
        .iter()
        .position(|p| p.name.eq_ignore_ascii_case(name) || p.file_name() == name)
        .ok_or_else(|| {
            let known: Vec<&str> = presets.iter().map(|p| p.name.as_str()).collect();
            format!(
                "the scene has no lighting preset `{name}` (it has: {})",
                if known.is_empty() {
                    "none".to_owned()
                } else {
                    known.join(", ")
                }
            )
        })
}

/// `render --lighting a,b,…` (a name, or names split at commas): each preset's index and its
/// file ([`shot_file`]).
pub fn lighting_shots(
    scene: &cupola_core::scene::SceneDef,
    names: &str,
    output: &std::path::Path,
    baked: bool,
) -> Result<Vec<crate::capture::LightingShot>, String> {
    // A preset's own name may hold a comma ("Interior, lamps").
    let names = names_in(names, |n| lighting_preset(scene, n).is_ok());
    let one = names.len() == 1;
    names
        .into_iter()
        .map(|name| {
            let i = lighting_preset(scene, name)?;
            let preset = &scene.lighting.as_ref().expect("found above").presets[i];
            Ok((shot_file(output, one, &preset.file_name()), (i, baked)))
        })
        .collect()
}

/// The names one argument gives: the whole text when it is itself a name (a name may hold a
/// comma), else its parts split at commas.
fn names_in(text: &str, is_name: impl Fn(&str) -> bool) -> Vec<&str> {
    if is_name(text.trim()) {
        vec![text.trim()]
    } else {
        text.split(',').map(str::trim).collect()
    }
}

/// A shot's file: `output` itself when it is the `one` shot, else `output` with `-<part>`
/// before its extension.
fn shot_file(output: &std::path::Path, one: bool, part: &str) -> std::path::PathBuf {
    if one {
        return output.to_owned();
    }
    let stem = output
        .file_stem()
        .map_or_else(|| "shot".into(), |s| s.to_string_lossy().into_owned());
    let ext = output
        .extension()
        .map_or_else(|| "png".into(), |e| e.to_string_lossy().into_owned());
    output.with_file_name(format!("{stem}-{part}.{ext}"))
}

/// `render --viewpoint a,b,…` (a name, or names split at commas): each viewpoint's name and
/// its file ([`shot_file`]).
pub fn viewpoint_shots(
    scene: &cupola_core::scene::SceneDef,
    names: &str,
    output: &std::path::Path,
) -> Result<Vec<(std::path::PathBuf, String)>, String> {
    let names = names_in(names, |n| scene.viewpoint(n).is_some());
    let one = names.len() == 1;
    names
        .into_iter()
        .map(|name| {
            if scene.viewpoint(name).is_none() {
                return Err(crate::walkthrough::unknown_viewpoint(scene, name));
            }
            let file = shot_file(output, one, &cupola_core::lighting::slug(name));
            Ok((file, name.to_owned()))
        })
        .collect()
}

/// The hotspots of a scene as `cupola hotspots` prints them: number, id, title, and each state
/// with, for an alternative, its quantities (what it fills, what it lays over today's fabric,
/// the fabric it adds and takes away). A scene whose models cannot be read is listed without
/// them, with the reason.
pub fn hotspot_list(scene: &cupola_core::scene::SceneDef) -> String {
    use cupola_core::restoration::{placed_meshes, scene_quantities};
    if scene.hotspots.is_empty() {
        return format!("{}: no hotspots\n", scene.name);
    }
    let meshes = placed_meshes(scene);
    let mut out = String::new();
    for (i, h) in scene.hotspots.iter().enumerate() {
        out.push_str(&format!("{:>2}  {:<16} {}\n", i + 1, h.id, h.title));
        for (k, s) in h.state_names().iter().enumerate() {
            out.push_str(&format!("      state: {s}\n"));
            if k == 0 {
                continue;
            }
            let figures = match &meshes {
                Ok(m) => scene_quantities(scene, m, i, k).map(|q| q.summary()),
                Err(e) => Err(e.clone()),
            };
            match figures {
                Ok(f) => out.push_str(&format!("             {f}\n")),
                Err(e) => out.push_str(&format!("             (not measured: {e})\n")),
            }
        }
    }
    out
}

/// Adds hotspot `id`'s view to the scene as a viewpoint and checks `state` is one of its
/// states; returns the viewpoint's name.
pub fn hotspot_view(
    scene: &mut cupola_core::scene::SceneDef,
    id: &str,
    state: &str,
) -> Result<String, String> {
    let Some(h) = scene.hotspot(id) else {
        let known: Vec<&str> = scene.hotspots.iter().map(|h| h.id.as_str()).collect();
        return Err(format!(
            "the scene has no hotspot `{id}` (it has: {})",
            if known.is_empty() {
                "none".to_owned()
            } else {
                known.join(", ")
            }
        ));
    };
    if h.state_index(state).is_none() {
        return Err(format!(
            "hotspot `{id}` has no state `{state}` (it has: {})",
            h.state_names().join(", ")
        ));
    }
    let name = format!("hotspot {id}");
    let view = cupola_core::scene::Viewpoint {
        name: name.clone(),
        eye: h.view.eye,
        target: h.view.target,
    };
    scene.viewpoints.push(view);
    Ok(name)
}
