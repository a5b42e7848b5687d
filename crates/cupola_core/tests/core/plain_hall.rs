//! A scene whose model is the hall as a user's model might come: `TEXCOORD_1` on a third of
//! its nodes only (and, if asked, half its nodes without normals), its lightmaps to go in a
//! directory of the test's. Shared with the app's tests (`#[path]`), so it uses only what both
//! have (`super::root`, `cupola_core`).

use super::root;
use cupola_core::io::gltf::{Document, Material, Node, read_meshes, write_glb};
use cupola_core::scene::SceneDef;

/// The scene in `dir` (`plain.ron`, its model `plain.glb`), nothing baked yet.
pub fn plain_hall_scene(dir: &std::path::Path, without_normals: bool) -> SceneDef {
    let hall = read_meshes(&root().join("assets/neoria/hall.glb")).unwrap();
    let nodes: Vec<Node> = hall
        .iter()
        .filter(|n| n.name != "sea")
        .enumerate()
        .map(|(i, n)| {
            let mut mesh = n.mesh.clone();
            // A third of the nodes keep their UV1: charts the unwrap must repack.
            if i % 3 != 1 {
                mesh.uv1.clear();
            }
            // Bevy then gives each triangle its own vertices.
            if without_normals && i % 2 == 0 {
                mesh.normals.clear();
            }
            Node {
                name: n.name.clone(),
                mesh,
                material: 0,
                colors: Vec::new(),
            }
        })
        .collect();
    let doc = Document {
        root_name: "hall".into(),
        nodes,
        materials: vec![Material::matte(
            "stone",
            [0.7, 0.65, 0.55, 1.0],
            None,
            false,
        )],
        images: Vec::new(),
    };
    let model = dir.join("plain.glb");
    std::fs::write(&model, write_glb(&doc)).unwrap();
    let text = std::fs::read_to_string(root().join("scenes/neoria.ron"))
        .unwrap()
        .replace("../assets/neoria/hall.glb", &model.display().to_string())
        .replace("../assets/neoria/lightmaps", &dir.display().to_string())
        .replace("\"../", &format!("\"{}/", root().display()));
    let scene_path = dir.join("plain.ron");
    std::fs::write(&scene_path, text).unwrap();
    cupola_core::scene::load(&scene_path).unwrap()
}
