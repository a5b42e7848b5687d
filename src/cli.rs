//! The command line: `cupola [SUBCOMMAND]`. With no subcommand it opens the walkthrough on
//! the bundled default scene, `scenes/neoria.ron`.

use crate::scene::{self, SceneDef};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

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

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the walkthrough on a scene (.ron) or on any glTF 2.0 model (.glb, .gltf).
    View {
        /// Scene or model; the bundled Neoria scene when absent.
        path: Option<PathBuf>,
        /// Capture the window to this PNG once the scene is ready, then exit.
        #[arg(long)]
        screenshot: Option<PathBuf>,
        /// Window size, e.g. 1600x900.
        #[arg(long, value_parser = parse_size)]
        size: Option<(u32, u32)>,
    },
    /// Rebuild the bundled demo assets deterministically (byte for byte).
    Generate {
        /// Repository root to write assets/ under.
        #[arg(long, default_value = ".")]
        root: PathBuf,
    },
    /// Render one frame of a scene offscreen (no window needed) to a PNG.
    Render {
        /// Scene (.ron) or model (.glb, .gltf).
        scene: PathBuf,
        /// Viewpoint name; the spawn viewpoint when absent.
        #[arg(long)]
        viewpoint: Option<String>,
        /// Image size, e.g. 1280x720.
        #[arg(long, default_value = "1280x720", value_parser = parse_size)]
        size: (u32, u32),
        /// Output PNG.
        #[arg(short, long)]
        output: PathBuf,
        /// Draw the survey points (green).
        #[arg(long)]
        survey_points: bool,
        /// Colour the surfaces by survey points per m².
        #[arg(long)]
        density: bool,
    },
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

/// A scene for a path: a `.ron` scene file, or a default scene around a glTF model.
/// Errors name the file and what is wrong with it.
pub fn scene_for_path(path: &Path) -> Result<SceneDef, String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("ron") => scene::load(path).map_err(|e| e.to_string()),
        Some("glb") | Some("gltf") => {
            crate::gltf_io::node_names(path).map_err(|e| format!("{}: {e}", path.display()))?;
            Ok(SceneDef::for_model(path))
        }
        _ => Err(format!(
            "{}: not a scene (.ron) or a glTF 2.0 model (.glb, .gltf)",
            path.display()
        )),
    }
}
