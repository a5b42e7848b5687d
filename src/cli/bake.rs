//! `cupola bake`: a scene's lightmaps under one preset or all (and, with `--proposals`, with
//! each proposal built), on every core with a progress bar; prints each lightmap's size (one
//! per model, or one per mesh where a model's meshes bring charts that lie on each other),
//! the share of it the charts use, and the rays traced per second; names the lamps and
//! directional lights models bring (baked in every preset), and warns where a model's own
//! charts overlap themselves and it is unwrapped instead. The app's Bake action
//! runs the same core function.

use super::progress_bar::run_with_bar;
use cupola_core::lighting::BakeOptions;
use cupola_core::lighting::write_lightmap;
use cupola_core::lighting::{bake_scene_as, lit_proposals};
use cupola_core::progress::Progress;
use cupola_core::scene::SceneDef;

/// The quality of a bake.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Quality {
    Draft,
    Final,
}

impl Quality {
    pub fn options(self) -> BakeOptions {
        match self {
            Quality::Draft => BakeOptions::draft(),
            Quality::Final => BakeOptions::final_quality(),
        }
    }
}

/// Bakes the named preset (or every preset) of `scene` and writes its lightmaps; with
/// `proposals`, each proposal shown as built too.
pub fn run(
    scene: &SceneDef,
    preset: Option<&str>,
    quality: Quality,
    proposals: bool,
) -> Result<(), String> {
    let lighting = scene
        .lighting
        .as_ref()
        .ok_or_else(|| format!("scene `{}` has no `lighting` presets to bake", scene.name))?;
    let presets: Vec<_> = match preset {
        Some(name) => vec![lighting.preset(name).ok_or_else(|| {
            let known: Vec<&str> = lighting.presets.iter().map(|p| p.name.as_str()).collect();
            format!(
                "the scene has no lighting preset `{name}` (it has: {})",
                known.join(", ")
            )
        })?],
        None => lighting.presets.iter().collect(),
    };
    // The lamps the models bring light every preset; say so, and what is left out.
    for m in scene.surface_models() {
        let path = scene.model_file(m)?;
        let (lamps, directional) = cupola_core::io::gltf::model_lights(&path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if !lamps.is_empty() {
            println!(
                "{}: {} lamp(s) of its own (KHR_lights_punctual) light every preset",
                path.display(),
                lamps.len()
            );
        }
        if !directional.is_empty() {
            println!(
                "{}: {} directional light(s) of its own (KHR_lights_punctual) light every \
                 preset, beside its sun",
                path.display(),
                directional.len()
            );
        }
    }
    let options = quality.options();
    let mut total = 0.0;
    let mut variants = vec![None];
    if proposals {
        variants.extend(lit_proposals(scene).into_iter().map(Some));
    }
    for (p, proposal) in presets
        .iter()
        .flat_map(|p| variants.iter().map(move |v| (*p, *v)))
    {
        let progress = Progress::default();
        let label = match proposal {
            None => format!("bake {}", p.name),
            Some(v) => {
                let (h, a) = v.in_scene(scene).expect("one of the scene's proposals");
                format!("bake {}, {}: {}", p.name, h.id, a.name)
            }
        };
        let (baked, seconds) = run_with_bar(&label, "trace", &progress, || {
            bake_scene_as(scene, p, proposal, &options, &progress)
        })?;
        total += seconds;
        let baked = baked?;
        for m in &baked {
            write_lightmap(&m.path, &m.lightmap)?;
            let model = scene.models[m.model].path.display();
            if let Some(w) = &m.warning {
                eprintln!("warning: {model}: {w}");
            }
            if let Some(charts) = m.unwrapped_charts.filter(|_| m.warning.is_none()) {
                println!(
                    "{model}: lightmap coordinates unwrapped into {charts} charts (not every mesh brings its own)"
                );
            }
            let on = match &m.mesh {
                None => "the atlas".to_owned(),
                Some(owner) => format!("the lightmap of {}", owner.describe()),
            };
            println!(
                "{}: {}×{} texels, {:.0} % of {on} used, {} texels lit ({} inside the geometry, filled), {:.1} M rays{}",
                m.path.display(),
                m.lightmap.width,
                m.lightmap.height,
                100.0 * m.utilisation,
                m.stats.texels,
                m.stats.inside,
                m.stats.rays as f64 / 1e6,
                if m.stats.streams { ", as streams" } else { "" }
            );
        }
        let rays: u64 = baked.iter().map(|m| m.stats.rays).sum();
        println!(
            "{label}: {} lightmap{}, {:.1} M rays in {seconds:.1} s ({:.2} M rays/s)",
            baked.len(),
            if baked.len() == 1 { "" } else { "s" },
            rays as f64 / 1e6,
            rays as f64 / 1e6 / seconds.max(1e-3) as f64,
        );
    }
    let threads = cupola_core::lighting::bake_threads();
    println!(
        "baked in {total:.1} s on {threads} thread{} ({} samples a texel, {} bounces)",
        if threads == 1 { "" } else { "s" },
        options.samples,
        options.bounces
    );
    Ok(())
}
