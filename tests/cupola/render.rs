//! Rendering for real: the binary draws the bundled scene on the machine's Vulkan driver
//! (Mesa's software lavapipe in CI) and the tests read the pixels. The PNGs stay under
//! target/render-tests/ for people to look at.

use super::{render_dir, root};
use std::path::Path;
use std::process::Command;

struct Shot {
    w: u32,
    h: u32,
    rgb: Vec<u8>,
}

impl Shot {
    fn load(path: &Path) -> Shot {
        let img = image::open(path)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
            .to_rgb8();
        Shot {
            w: img.width(),
            h: img.height(),
            rgb: img.into_raw(),
        }
    }

    fn px(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y * self.w + x) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The pixels in a rectangle given in fractions of the frame.
    fn pixels_in(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> Vec<[u8; 3]> {
        let (xa, xb) = ((x0 * self.w as f32) as u32, (x1 * self.w as f32) as u32);
        let (ya, yb) = ((y0 * self.h as f32) as u32, (y1 * self.h as f32) as u32);
        (ya..yb)
            .flat_map(|y| (xa..xb).map(move |x| (x, y)))
            .map(|(x, y)| self.px(x, y))
            .collect()
    }

    /// Fraction of the pixels in the rectangle (fractions of the frame) for which `f` holds.
    fn fraction(&self, x0: f32, y0: f32, x1: f32, y1: f32, f: impl Fn([u8; 3]) -> bool) -> f32 {
        let px = self.pixels_in(x0, y0, x1, y1);
        px.iter().filter(|c| f(**c)).count() as f32 / px.len().max(1) as f32
    }

    /// The mean step in luminance from a pixel to the next across, in a rectangle (fractions
    /// of the frame): a smooth wall steps by a level or two, shadow acne by tens.
    fn roughness(&self, x0: f32, y0: f32, x1: f32, y1: f32) -> f32 {
        let l = |x: u32, y: u32| {
            let c = self.px(x, y);
            0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32
        };
        let (xa, xb) = ((x0 * self.w as f32) as u32, (x1 * self.w as f32) as u32);
        let (ya, yb) = ((y0 * self.h as f32) as u32, (y1 * self.h as f32) as u32);
        let steps: Vec<f32> = (ya..yb)
            .flat_map(|y| (xa..xb - 1).map(move |x| (x, y)))
            .map(|(x, y)| (l(x + 1, y) - l(x, y)).abs())
            .collect();
        steps.iter().sum::<f32>() / steps.len().max(1) as f32
    }

    fn luminance_spread(&self) -> f32 {
        let l: Vec<f32> = self
            .rgb
            .chunks(3)
            .map(|c| 0.3 * c[0] as f32 + 0.59 * c[1] as f32 + 0.11 * c[2] as f32)
            .collect();
        let mean = l.iter().sum::<f32>() / l.len() as f32;
        (l.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / l.len() as f32).sqrt()
    }
}

/// The sky: the clear colour, sRGB (143, 181, 219).
fn sky(c: [u8; 3]) -> bool {
    (c[0] as i32 - 143).abs() < 12
        && (c[1] as i32 - 181).abs() < 12
        && (c[2] as i32 - 219).abs() < 12
}

/// Lit limestone or paving: warm, neither black nor blown out.
fn stone(c: [u8; 3]) -> bool {
    let (r, g, b) = (c[0] as i32, c[1] as i32, c[2] as i32);
    r >= b && r + g + b > 60 && r + g + b < 740 && !sky(c)
}

/// Proposed restorations are drawn in red.
fn restoration_red(c: [u8; 3]) -> bool {
    c[0] as f32 > 1.5 * c[1] as f32 + 20.0 && c[0] as f32 > 1.5 * c[2] as f32 + 20.0
}

fn render_file(scene: &str, viewpoint: Option<&str>, name: &str) -> Shot {
    render_with(scene, viewpoint, name, &[])
}

fn render_with(scene: &str, viewpoint: Option<&str>, name: &str, extra: &[&str]) -> Shot {
    let out = render_dir().join(name);
    let _ = std::fs::remove_file(&out);
    // Several presets write one file each (`name-<preset>.png`), not `name` itself.
    let several = extra.iter().any(|a| a.contains(','));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_cupola"));
    cmd.current_dir(root())
        .args(["render", scene, "--size", "640x360", "-o"])
        .arg(&out);
    if let Some(v) = viewpoint {
        cmd.args(["--viewpoint", v]);
    }
    cmd.args(extra);
    let status = cmd.status().expect("run cupola render");
    assert!(status.success(), "cupola render failed: {status}");
    if several {
        return Shot {
            w: 0,
            h: 0,
            rgb: Vec::new(),
        };
    }
    Shot::load(&out)
}

fn render(viewpoint: &str, name: &str) -> Shot {
    render_file("scenes/neoria.ron", Some(viewpoint), name)
}

#[test]
fn the_density_view_shows_where_the_model_rests_on_few_points() {
    let shot = render_with(
        "scenes/neoria.ron",
        Some("entrance"),
        "neoria_density.png",
        &["--density", "--survey-points"],
    );
    // Sparse: the dark blue bottom of the ramp; dense (around the openings): yellow.
    let sparse = shot.fraction(0.0, 0.0, 1.0, 1.0, |c| {
        c[2] as i32 > c[0] as i32 + 30 && c[0] < 110 && !sky(c)
    });
    let dense = shot.fraction(0.0, 0.0, 1.0, 1.0, |c| {
        c[0] > 150 && c[1] > 150 && c[2] < 120
    });
    let markers = shot.fraction(0.0, 0.0, 1.0, 1.0, |c| {
        c[1] > 200 && c[0] < 120 && c[2] < 140
    });
    assert!(sparse > 0.3, "sparse areas: {sparse:.3}");
    assert!(dense > 0.01, "dense areas: {dense:.3}");
    assert!(markers > 0.0005, "survey point markers: {markers:.4}");
    // No stone colours remain: every surface is on the ramp.
    let stone_left = shot.fraction(0.0, 0.3, 0.15, 0.7, |c| {
        c[0] as i32 > c[2] as i32 + 25 && c[1] < 150
    });
    assert!(stone_left < 0.05, "stone still shows: {stone_left:.3}");
}

#[test]
fn the_collapsed_crown_shows_the_sky_and_the_restorations_stay_hidden() {
    let shot = render("collapse", "neoria_collapse.png");
    let sky_up = shot.fraction(0.2, 0.0, 0.8, 0.5, sky);
    assert!(
        sky_up > 0.03,
        "no sky through the collapsed crown: {sky_up:.3}"
    );
    let red = shot.fraction(0.0, 0.0, 1.0, 1.0, restoration_red);
    assert!(
        red < 0.001,
        "a hidden restoration is drawn: {red:.4} of the frame is red"
    );
}

#[test]
fn a_bare_gltf_model_is_framed_in_a_default_scene() {
    let shot = render_file("assets/neoria/hall_truth.glb", None, "bare_model.png");
    assert!(
        shot.luminance_spread() > 12.0,
        "the frame is nearly one colour"
    );
    let model = shot.fraction(0.3, 0.3, 0.7, 0.7, |c| !sky(c));
    assert!(
        model > 0.5,
        "the model is not in the middle of the frame: {model:.2}"
    );
    let around = shot.fraction(0.0, 0.0, 1.0, 0.05, sky);
    assert!(
        around > 0.3,
        "the model should be framed with sky around it: {around:.2}"
    );
}

#[test]
fn a_textured_obj_and_a_coloured_ply_in_its_crs_stand_side_by_side_in_a_scene() {
    // Two walls 4 m wide, 3 m high, 0.5 m apart, facing south: an OBJ in local metres (z up)
    // painted with a green texture, placed by the scene; a PLY in the CRS itself, blue by
    // its vertex colours; and a point cloud beside them.
    let dir = super::temp_dir("render-scans");
    let d = dir.path();
    std::fs::write(
        d.join("left.obj"),
        "mtllib left.mtl\no left\nv 0 0 0\nv 4 0 0\nv 4 0 3\nv 0 0 3\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl painted\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        d.join("left.mtl"),
        "newmtl painted\nKd 1 1 1\nmap_Kd green.png\n",
    )
    .unwrap();
    image::RgbImage::from_pixel(8, 8, image::Rgb([30, 190, 40]))
        .save(d.join("green.png"))
        .unwrap();
    let (e0, n0) = (502_000.0f64, 3_929_000.0f64);
    let mut ply = String::from(
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\n\
         property double z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n",
    );
    for (x, z) in [(4.5, 0.0), (8.5, 0.0), (8.5, 3.0), (4.5, 3.0)] {
        ply.push_str(&format!("{:.4} {:.4} {z} 40 60 220\n", e0 + x, n0));
    }
    ply.push_str("4 0 1 2 3\n");
    std::fs::write(d.join("right.ply"), ply).unwrap();
    packed_lintel(d);
    // West of them, a scan of a third wall as an orange point cloud in the CRS (LAZ, 1 cm
    // apart, 45 600 points).
    let mut w = super::las_writer(&d.join("scan.laz"), 2, 0.001, [e0, n0, 0.0]);
    for i in 0..190 {
        for j in 0..240 {
            w.write_point(las::Point {
                x: e0 - 2.3 + i as f64 * 0.01,
                y: n0,
                z: 0.3 + j as f64 * 0.01,
                color: Some(las::Color {
                    red: 0xF000,
                    green: 0x8C00,
                    blue: 0x1400,
                }),
                ..Default::default()
            })
            .unwrap();
        }
    }
    w.close().unwrap();
    std::fs::write(
        d.join("walls.ron"),
        format!(
            "(name: \"Two scans\", georeference: (crs: \"GGRS87\", origin: (e: {e0}, n: {n0}, h: 0.0)),\n\
             models: [(path: \"left.obj\", position: Some((e: {e0}, n: {n0}, h: 0.0))), (path: \"right.ply\"),\n\
             (path: \"lintel.gltf\", position: Some((e: {}, n: {n0}, h: 3.3))), (path: \"scan.laz\")],\n\
             viewpoints: [(name: \"front\", eye: (e: {}, n: {}, h: 1.5), target: (e: {}, n: {n0}, h: 1.5))])",
            e0 + 1.5,
            e0 + 4.25,
            n0 - 9.0,
            e0 + 4.25
        ),
    )
    .unwrap();
    let out = render_dir().join("scans_side_by_side.png");
    let _ = std::fs::remove_file(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .env("CUPOLA_CACHE_DIR", d.join("cache"))
        .args(["render"])
        .arg(d.join("walls.ron"))
        .args(["--size", "640x360", "-o"])
        .arg(&out)
        .status()
        .expect("run cupola render");
    assert!(status.success(), "cupola render failed: {status}");
    let shot = Shot::load(&out);
    let green = |c: [u8; 3]| c[1] as i32 > c[0] as i32 + 40 && c[1] as i32 > c[2] as i32 + 40;
    let blue = |c: [u8; 3]| c[2] as i32 > c[0] as i32 + 60 && c[2] as i32 > c[1] as i32 + 40;
    let (lg, lb) = (
        shot.fraction(0.22, 0.35, 0.44, 0.65, green),
        shot.fraction(0.22, 0.35, 0.44, 0.65, blue),
    );
    let (rg, rb) = (
        shot.fraction(0.56, 0.35, 0.78, 0.65, green),
        shot.fraction(0.56, 0.35, 0.78, 0.65, blue),
    );
    assert!(lg > 0.6 && lb < 0.05, "left: green {lg:.2}, blue {lb:.2}");
    assert!(rb > 0.6 && rg < 0.05, "right: blue {rb:.2}, green {rg:.2}");
    // The gap between them, half a metre, shows the sky: the CRS scan stands where its
    // coordinates put it, not a few decimetres off.
    let gap = shot.fraction(0.49, 0.35, 0.51, 0.65, |c| !green(c) && !blue(c));
    assert!(gap > 0.8, "the gap between the walls: {gap:.2}");
    // Above them the packed lintel shows only the red half of its texture, as its texture
    // transform maps it (drawn plain, half of it would be white).
    let red = |c: [u8; 3]| c[0] as i32 > c[1] as i32 + 60 && c[0] as i32 > c[2] as i32 + 60;
    let lintel = shot.fraction(0.42, 0.13, 0.66, 0.23, red);
    assert!(lintel > 0.8, "the packed lintel: {lintel:.2} of it red");
    // The scanned wall's points cover it in their own orange, where its coordinates put it,
    // and the sky shows between it and the textured wall.
    let orange =
        |c: [u8; 3]| c[0] as i32 > c[1] as i32 + 50 && c[1] as i32 > c[2] as i32 + 50 && c[0] > 180;
    let scan = shot.fraction(0.02, 0.37, 0.13, 0.63, orange);
    assert!(scan > 0.9, "the scanned wall: {scan:.2} of it orange");
    let between = shot.fraction(0.16, 0.37, 0.17, 0.63, |c| !orange(c) && !green(c));
    assert!(between > 0.9, "between the scan and the wall: {between:.2}");
}

/// A lintel 5.5 m × 1.2 m facing south, packed as gltfpack would: 16-bit normalized
/// positions scaled by its node (KHR_mesh_quantization) and texture coordinates that a
/// texture transform maps onto the left, red half of its texture.
fn packed_lintel(d: &std::path::Path) {
    let mut bin = Vec::new();
    for [x, y] in [[0i16, 0], [32767, 0], [32767, 32767], [0, 32767]] {
        for c in [x, y, 0, 0] {
            bin.extend(c.to_le_bytes());
        }
    }
    for [u, v] in [[0u16, 65535], [65535, 65535], [65535, 0], [0, 0]] {
        bin.extend(u.to_le_bytes());
        bin.extend(v.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    std::fs::write(d.join("lintel.bin"), &bin).unwrap();
    image::RgbImage::from_fn(16, 4, |x, _| {
        image::Rgb(if x < 8 {
            [220, 30, 30]
        } else {
            [250, 250, 250]
        })
    })
    .save(d.join("half_red.png"))
    .unwrap();
    let gltf = serde_json::json!({
        "asset": { "version": "2.0" },
        "extensionsUsed": ["KHR_mesh_quantization", "KHR_texture_transform"],
        "extensionsRequired": ["KHR_mesh_quantization"],
        "scene": 0,
        "scenes": [{ "nodes": [1] }],
        "nodes": [
            { "mesh": 0, "scale": [5.5, 1.2, 1.0] },
            { "name": "lintel", "children": [0] }
        ],
        "meshes": [{ "primitives": [{
            "attributes": { "POSITION": 0, "TEXCOORD_0": 1 }, "indices": 2, "material": 0
        }]}],
        "materials": [{ "pbrMetallicRoughness": { "baseColorTexture": { "index": 0,
            "extensions": { "KHR_texture_transform": { "offset": [0.05, 0.0], "scale": [0.4, 1.0] } } },
            "metallicFactor": 0.0 } }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": "half_red.png" }],
        "buffers": [{ "uri": "lintel.bin", "byteLength": bin.len() }],
        "bufferViews": [
            { "buffer": 0, "byteOffset": 0, "byteLength": 32, "byteStride": 8 },
            { "buffer": 0, "byteOffset": 32, "byteLength": 16, "byteStride": 4 },
            { "buffer": 0, "byteOffset": 48, "byteLength": 12 }
        ],
        "accessors": [
            { "bufferView": 0, "componentType": 5122, "normalized": true, "count": 4,
              "type": "VEC3", "min": [0, 0, 0], "max": [32767, 32767, 0] },
            { "bufferView": 1, "componentType": 5123, "normalized": true, "count": 4, "type": "VEC2" },
            { "bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR" }
        ]
    });
    std::fs::write(d.join("lintel.gltf"), serde_json::to_vec(&gltf).unwrap()).unwrap();
}

#[test]
fn the_entrance_view_shows_the_hall_down_its_length() {
    // The hall's shape and fabric, lit in real time (the baked light has its own test below:
    // inside it is, rightly, much darker than the quay).
    let shot = render_with(
        "scenes/neoria.ron",
        Some("entrance"),
        "neoria_entrance.png",
        &["--lighting", "noon", "--realtime"],
    );
    assert_eq!((shot.w, shot.h), (640, 360));
    assert!(
        shot.luminance_spread() > 12.0,
        "the frame is nearly one colour"
    );
    // Inside the hall: walls fill the sides, the vault the top, the floor the bottom.
    for (what, rect) in [
        ("left wall", (0.0, 0.3, 0.15, 0.7)),
        ("right wall", (0.85, 0.3, 1.0, 0.7)),
        ("vault", (0.3, 0.0, 0.7, 0.12)),
        ("floor", (0.3, 0.88, 0.7, 1.0)),
    ] {
        let f = shot.fraction(rect.0, rect.1, rect.2, rect.3, stone);
        assert!(f > 0.8, "{what}: only {f:.2} of it looks like stone");
    }
    // Far down the hall the sea arch opens onto the sky: some sky near the centre, little overall.
    let centre = shot.fraction(0.4, 0.3, 0.6, 0.6, sky);
    let all = shot.fraction(0.0, 0.0, 1.0, 1.0, sky);
    assert!(all < 0.2, "too much sky inside a hall: {all:.2}");
    assert!(
        centre > 0.1,
        "the sea arch is not visible: {centre:.2} of the centre is sky"
    );
}

#[test]
fn the_quay_view_shows_the_building_against_the_sky() {
    let shot = render("quay", "neoria_quay.png");
    let top_sky = shot.fraction(0.0, 0.0, 1.0, 0.08, sky);
    assert!(
        top_sky > 0.6,
        "the sky is missing above the hall: {top_sky:.2}"
    );
    let building = shot.fraction(0.35, 0.35, 0.65, 0.75, stone);
    assert!(
        building > 0.8,
        "the gable is missing in the centre: {building:.2}"
    );
}

#[test]
fn a_bad_viewpoint_is_an_error_not_a_crash() {
    let dir = super::temp_dir("bad-viewpoint");
    let never = dir.path().join("never.png");
    let out = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .current_dir(root())
        .args([
            "render",
            "scenes/neoria.ron",
            "--viewpoint",
            "nowhere",
            "-o",
            never.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no viewpoint `nowhere`") && err.contains("entrance"),
        "{err}"
    );
}

/// The real window under Xvfb at `size` (e.g. `1280x720`), captured once the scene is ready,
/// and where its panels were ([`cupola::ui::UiLayout`], written beside the PNG).
fn window_shot(scene: &str, name: &str, size: &str, extra: &[&str]) -> (Shot, UiLayout) {
    let out = render_dir().join(name);
    let layout = cupola::capture::layout_file(&out);
    let _ = std::fs::remove_file(&out);
    let _ = std::fs::remove_file(&layout);
    let session = super::temp_dir(&format!("window-{name}"));
    let (w, h) = size.split_once('x').unwrap();
    let screen = format!("-screen 0 {w}x{}x24", h.parse::<u32>().unwrap() + 120);
    let status = Command::new("xvfb-run")
        .current_dir(root())
        .env("CUPOLA_SESSION_DIR", session.path())
        .args(["-a", "-s", &screen])
        // A software renderer that stops in a draw never reaches the app's own readiness
        // timeout: ended here, so a hang is a failure and not a stalled suite.
        .args(["timeout", "--kill-after=10", "600"])
        .arg(env!("CARGO_BIN_EXE_cupola"))
        .args(["view", scene])
        .args(extra)
        .args(["--size", size, "--screenshot"])
        .arg(&out)
        .status()
        .expect("xvfb-run is needed for this test: apt-get install xvfb xauth");
    assert!(
        status.success(),
        "cupola view --screenshot failed: {status}"
    );
    let text =
        std::fs::read_to_string(&layout).unwrap_or_else(|e| panic!("{}: {e}", layout.display()));
    let layout: UiLayout = ron::from_str(&text).unwrap();
    (Shot::load(&out), layout)
}

use cupola::ui::UiLayout;

/// egui's dark grey panels.
fn egui_grey(c: [u8; 3]) -> bool {
    c.iter().all(|&v| v < 70) && (c[0] as i32 - c[2] as i32).abs() < 8
}

/// The rectangle of the panel `name` (a stack by the tab it shows), in fractions of the
/// window, for [`Shot::fraction`].
fn panel(l: &UiLayout, name: &str) -> [f32; 4] {
    let (_, r) = l
        .panels
        .iter()
        .find(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("no {name} panel in {:?}", l.panels));
    let [_, _, w, h] = l.window;
    [r[0] / w, r[1] / h, r[2] / w, r[3] / h]
}

/// A part of the 3D view given in fractions of it, in fractions of the window.
fn in_view(l: &UiLayout, x0: f32, y0: f32, x1: f32, y1: f32) -> [f32; 4] {
    let [a, b, c, d] = l.view;
    let [_, _, w, h] = l.window;
    let x = |f: f32| (a + f * (c - a)) / w;
    let y = |f: f32| (b + f * (d - b)) / h;
    [x(x0), y(y0), x(x1), y(y1)]
}

impl Shot {
    fn share(&self, r: [f32; 4], f: impl Fn([u8; 3]) -> bool) -> f32 {
        self.fraction(r[0], r[1], r[2], r[3], f)
    }
}

/// No panel covers another or the 3D view, each lies inside the window, and the view keeps
/// most of it.
fn assert_nothing_covers(l: &UiLayout) {
    let area = |r: &[f32; 4]| (r[2] - r[0]).max(0.0) * (r[3] - r[1]).max(0.0);
    let overlap = |a: &[f32; 4], b: &[f32; 4]| {
        area(&[
            a[0].max(b[0]),
            a[1].max(b[1]),
            a[2].min(b[2]),
            a[3].min(b[3]),
        ])
    };
    let w = l.window;
    let mut all: Vec<(&str, &[f32; 4])> = l.panels.iter().map(|(n, r)| (n.as_str(), r)).collect();
    all.push(("3D view", &l.view));
    for (i, (a, ra)) in all.iter().enumerate() {
        assert!(area(ra) > 0.0, "{a} is empty: {ra:?}");
        assert!(
            ra[0] >= w[0] && ra[1] >= w[1] && ra[2] <= w[2] && ra[3] <= w[3],
            "{a} {ra:?} leaves the window {w:?}"
        );
        for (b, rb) in &all[i + 1..] {
            // A shared edge (a pixel's antialiasing) is no cover.
            assert!(overlap(ra, rb) < 1.0, "{a} {ra:?} covers {b} {rb:?}");
        }
    }
    let share = area(&l.view) / area(&w);
    assert!(share > 0.6, "the 3D view keeps {share:.2} of the window");
}

#[test]
fn the_window_shows_the_panels_beside_the_view_and_the_help_under_xvfb() {
    let (shot, layout) = window_shot("scenes/neoria.ron", "neoria_window.png", "1280x720", &[]);
    assert_eq!((shot.w, shot.h), (1280, 720));
    assert_nothing_covers(&layout);
    // Two stacks docked beside the view: the hotspots above, the help below, in egui's grey.
    for name in ["Hotspots", "Help"] {
        let grey = shot.share(panel(&layout, name), egui_grey);
        assert!(grey > 0.6, "no {name} panel: {grey:.2}");
    }
    let view = shot.share(in_view(&layout, 0.3, 0.4, 0.7, 0.95), stone);
    assert!(view > 0.5, "no hall in the 3D view: {view:.2}");
    // The numbered markers stand in the view, which the camera fills: the crown's in the
    // gap at the top middle, the west door's and the east wall's lower down.
    let marker = |c: [u8; 3]| c[0] > 170 && c[1] < 70 && c[2] < 60;
    let upper = shot.share(in_view(&layout, 0.4, 0.02, 0.6, 0.18), marker);
    let lower = shot.share(in_view(&layout, 0.15, 0.5, 0.75, 0.7), marker);
    assert!(
        upper > 0.01 && lower > 0.001,
        "markers: {upper:.4} {lower:.4}"
    );
}

#[test]
fn the_dome_shows_its_curvature_map_and_its_zones() {
    // Looking up into the east arc: developable green joints either side of the arc's red
    // (positive K), blue above the sign-change contour.
    let k = render_with(
        "scenes/pisa_dome.ron",
        Some("east arc"),
        "dome_gaussian.png",
        &["--dome", "gaussian"],
    );
    let green = k.fraction(0.0, 0.0, 1.0, 1.0, |c| {
        c[1] as i32 > c[0] as i32 + 40 && c[1] as i32 > c[2] as i32 + 40
    });
    let red = k.fraction(0.0, 0.0, 1.0, 1.0, |c| {
        c[0] as i32 > c[1] as i32 + 60 && c[0] as i32 > c[2] as i32 + 60
    });
    assert!(green > 0.05 && red > 0.02, "green {green}, red {red}");
    // Looking up to the lantern: the zones in distinct colours with black boundaries.
    let z = render_with(
        "scenes/pisa_dome.ron",
        Some("lantern"),
        "dome_zones.png",
        &["--dome", "zones"],
    );
    let mut counts = std::collections::HashMap::<[u8; 3], usize>::new();
    for y in 0..z.h {
        for x in 0..z.w {
            let c = z.px(x, y).map(|v| v >> 3);
            *counts.entry(c).or_default() += 1;
        }
    }
    let areas = counts.values().filter(|n| **n > 300).count();
    let lines = z.fraction(0.0, 0.0, 1.0, 1.0, |c| c.iter().all(|v| *v < 40));
    assert!(areas >= 20, "{areas} colour areas");
    assert!(lines > 0.005, "boundary lines {lines}");
}

#[test]
fn the_dome_shows_its_principal_directions_as_strokes() {
    // The strokes' orange, which the fresco's ochres do not reach.
    let orange = |c: [u8; 3]| c[0] > 220 && (110..175).contains(&c[1]) && c[2] < 70;
    let with = render_with(
        "scenes/pisa_dome.ron",
        Some("east arc"),
        "dome_directions.png",
        &["--directions"],
    );
    let without = render_with(
        "scenes/pisa_dome.ron",
        Some("east arc"),
        "dome_fresco.png",
        &[],
    );
    let (a, b) = (
        with.fraction(0.0, 0.0, 1.0, 1.0, orange),
        without.fraction(0.0, 0.0, 1.0, 1.0, orange),
    );
    assert!(
        a > 0.01 && b < 0.1 * a,
        "orange with strokes {a}, without {b}"
    );
}

#[test]
fn the_dome_tab_and_the_zones_show_in_the_walkthrough_at_1920_by_1080_under_xvfb() {
    let (shot, layout) = window_shot(
        "scenes/pisa_dome.ron",
        "dome_window.png",
        "1920x1080",
        &["--dome", "zones"],
    );
    assert_eq!((shot.w, shot.h), (1920, 1080));
    assert_nothing_covers(&layout);
    // The Dome tab in front below the Scene tab, for a scene that names its dome, and the
    // 3D view beside them shows the zones in their colours.
    let dome = shot.share(panel(&layout, "Dome"), egui_grey);
    assert!(dome > 0.6, "no Dome panel: {dome:.2}");
    let [x0, y0, x1, y1] = in_view(&layout, 0.0, 0.5, 1.0, 1.0);
    let mut counts = std::collections::HashMap::<[u8; 3], usize>::new();
    for y in (y0 * shot.h as f32) as u32..(y1 * shot.h as f32) as u32 {
        for x in (x0 * shot.w as f32) as u32..(x1 * shot.w as f32) as u32 {
            *counts.entry(shot.px(x, y).map(|v| v >> 3)).or_default() += 1;
        }
    }
    let areas = counts.values().filter(|n| **n > 400).count();
    assert!(areas >= 12, "{areas} zone colours in the lower view");
}

#[test]
fn the_development_tab_shows_the_unrolled_fresco_under_xvfb() {
    let (shot, layout) = window_shot(
        "scenes/pisa_dome.ron",
        "development_window.png",
        "1280x720",
        &["--develop"],
    );
    assert_nothing_covers(&layout);
    // The Development tab's viewer in the lower half of its stack: the collage on white
    // paper, its zones painted with the fresco (ochre near the impost, blue towards the
    // lantern).
    let [x0, y0, x1, y1] = panel(&layout, "Development");
    let viewer = [x0, (y0 + y1) / 2.0, x1, y1];
    let paper = shot.share(viewer, |c| c.iter().all(|&v| v > 245));
    let ochre = shot.share(viewer, |c| {
        c[0] as i32 > c[2] as i32 + 40 && c[1] as i32 > c[2] as i32 + 20
    });
    let blue = shot.share(viewer, |c| c[2] as i32 > c[0] as i32 + 30);
    assert!(
        paper > 0.05 && ochre > 0.05 && blue > 0.01,
        "paper {paper:.2}, ochre {ochre:.2}, blue {blue:.3}"
    );
}

#[test]
fn the_section_tab_draws_the_hall_s_plan_and_the_cut_shows_in_the_view_under_xvfb() {
    let (shot, layout) = window_shot(
        "scenes/neoria.ron",
        "section_window.png",
        "1280x720",
        &["--plan", "1.5"],
    );
    assert_nothing_covers(&layout);
    // The Section tab's drawing in the lower half of its stack: white paper with the walls'
    // cut lines in black.
    let [x0, y0, x1, y1] = panel(&layout, "Section");
    let drawing = [x0, (y0 + y1) / 2.0, x1, y1];
    let paper = shot.share(drawing, |c| c.iter().all(|&v| v > 240));
    let ink = shot.share(drawing, |c| c.iter().all(|&v| v < 60));
    assert!(paper > 0.6 && ink > 0.005, "paper {paper:.2}, ink {ink:.4}");
    // The cut in the 3D view beside it: an orange line along the walls at 1.5 m.
    let orange = shot.share(in_view(&layout, 0.6, 0.55, 1.0, 0.75), |c| {
        c[0] > 200 && c[1] > 100 && c[1] < 180 && c[2] < 90
    });
    assert!(orange > 0.001, "the cut's outline in the view: {orange:.4}");
}

#[test]
fn a_survey_whose_crown_stands_closes_the_sky_once_reconstructed() {
    // The bundled survey as if the crown had not fallen: the collapse's outline left out and
    // the crown shot where the hole is, on the vault's true surfaces.
    let dir = super::temp_dir("reconstruct-render");
    let text = std::fs::read_to_string(root().join("assets/neoria/survey.csv")).unwrap();
    let mut csv: String = text
        .lines()
        .filter(|l| !l.contains("/DAMAGE_VAULT_COLLAPSE"))
        .map(|l| format!("{l}\n"))
        .collect();
    let g = cupola_core::generate::neoria_georef();
    let spec = cupola_core::generate::arsenal::HallSpec::default();
    let mut id = 0;
    for (r, code) in [(5.0f32, "VAULT_IN"), (6.0, "VAULT_OUT")] {
        for z in (0..6).map(|k| -34.0 + 2.0 * k as f32) {
            for k in 3..=9 {
                let psi = std::f32::consts::PI * k as f32 / 12.0;
                let p = g.to_crs(spec.vault_point(psi, z, r));
                id += 1;
                csv.push_str(&format!("C{id},{:.4},{:.4},{:.4},{code}\n", p.e, p.n, p.h));
            }
        }
    }
    let survey = dir.path().join("crown_standing.csv");
    std::fs::write(&survey, csv).unwrap();
    let out = render_dir().join("neoria_reconstructed_crown.png");
    let _ = std::fs::remove_file(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .current_dir(root())
        .env("CUPOLA_SESSION_DIR", dir.path())
        .args(["render", "scenes/neoria.ron", "--viewpoint", "collapse"])
        .args(["--size", "640x360", "--survey-points", "--reconstruct"])
        .arg(&survey)
        .arg("-o")
        .arg(&out)
        .status()
        .expect("run cupola render");
    assert!(
        status.success(),
        "cupola render --reconstruct failed: {status}"
    );
    let shot = Shot::load(&out);
    // The same view shows the sky through the crown on the shipped model (test above); the
    // reconstruction of this survey closes it, and its points sit on the new crown.
    let sky_up = shot.fraction(0.2, 0.0, 0.8, 0.5, sky);
    assert!(sky_up < 0.002, "the sky still shows: {sky_up:.4}");
    let vault = shot.fraction(0.2, 0.0, 0.8, 0.5, stone);
    assert!(vault > 0.7, "no vault where the crown was: {vault:.3}");
    let markers = shot.fraction(0.2, 0.0, 0.8, 0.5, |c| {
        c[1] > 200 && c[0] < 120 && c[2] < 140
    });
    assert!(
        markers > 0.0005,
        "no survey markers on the crown: {markers:.4}"
    );
    assert!(
        dir.path()
            .join("neoria_arsenal_hall-reconstruction.glb")
            .exists()
    );
}

#[test]
fn the_survey_tab_shows_the_reconstruction_under_xvfb() {
    let (shot, layout) = window_shot(
        "scenes/neoria.ron",
        "survey_window.png",
        "1280x720",
        &["--reconstruct", "assets/neoria/survey.csv"],
    );
    assert_nothing_covers(&layout);
    // The Survey tab in front of the Hotspots in its stack, with its table of surfaces, and
    // the reconstructed hall's floor in the view.
    let survey = shot.share(panel(&layout, "Survey"), egui_grey);
    assert!(survey > 0.6, "no Survey panel: {survey:.2}");
    assert!(!layout.panels.iter().any(|(n, _)| n == "Hotspots"));
    let floor = shot.share(in_view(&layout, 0.1, 0.8, 0.9, 0.98), stone);
    assert!(floor > 0.5, "no hall floor in the view: {floor:.2}");
}

#[test]
fn the_rebuilt_crown_shows_red_where_the_sky_showed_through_the_gap() {
    let today = render_with(
        "scenes/neoria.ron",
        None,
        "hotspot_crown_today.png",
        &[
            "--hotspot",
            "vault_crown",
            "--state",
            "today",
            "--exposure",
            "preset",
        ],
    );
    let drawn = render_with(
        "scenes/neoria.ron",
        None,
        "hotspot_crown_drawing.png",
        &[
            "--hotspot",
            "vault_crown",
            "--state",
            "Rebuilt crown (drawing)",
            "--exposure",
            "preset",
        ],
    );
    let built = render_with(
        "scenes/neoria.ron",
        None,
        "hotspot_crown_stone.png",
        &[
            "--exposure",
            "preset",
            "--hotspot",
            "vault_crown",
            "--state",
            "Rebuilt crown in stone",
        ],
    );
    let (mut gap, mut filled_red, mut filled_stone, mut red_elsewhere) = (0, 0, 0, 0);
    for y in 0..today.h {
        for x in 0..today.w {
            let (t, d, s) = (today.px(x, y), drawn.px(x, y), built.px(x, y));
            if sky(t) {
                gap += 1;
                filled_red += restoration_red(d) as u32;
                filled_stone += (!sky(s) && !restoration_red(s)) as u32;
            } else if restoration_red(d) {
                red_elsewhere += 1;
            }
        }
    }
    let n = (today.w * today.h) as f32;
    assert!(gap as f32 / n > 0.03, "no gap in today's crown");
    assert!(
        filled_red as f32 > 0.95 * gap as f32,
        "{filled_red} of {gap} gap pixels red"
    );
    // Built, the crown closes the gap (no sky, no red), in the dark its own light leaves the
    // hall in at the preset's exposure.
    assert!(
        filled_stone as f32 > 0.95 * gap as f32,
        "{filled_stone} of {gap} filled"
    );
    // Off the gap only the broken edge, which the new crown covers too.
    assert!(
        (red_elsewhere as f32) < 0.5 * gap as f32,
        "{red_elsewhere} red pixels off a gap of {gap}"
    );
    // The morning sun falls through the gap onto the vault's west side. Built in stone, the
    // crown stops it (its own baked light, `cupola bake --proposals`); drawn, it does not.
    let patch = |shot: &Shot| luminance(shot, 0.33, 0.62, 0.40, 0.80);
    let (sunlit, drawing, closed) = (patch(&today), patch(&drawn), patch(&built));
    assert!(
        closed < 0.5 * sunlit && drawing > 0.8 * sunlit,
        "the patch of sun: {sunlit:.0} today, {drawing:.0} drawn, {closed:.0} built"
    );
}

#[test]
fn the_tour_plays_full_screen_with_its_caption_and_no_panels_under_xvfb() {
    let (shot, layout) = window_shot("scenes/neoria.ron", "tour.png", "1280x720", &["--tour"]);
    // No panels: the 3D view fills the window.
    assert!(layout.panels.is_empty(), "{:?}", layout.panels);
    assert_eq!(layout.view, layout.window);
    let panel = shot.fraction(0.72, 0.2, 0.98, 0.8, egui_grey);
    assert!(
        panel < 0.05,
        "the panels show during the presentation: {panel:.2}"
    );
    // The caption: white text on a dark band at the foot of the screen.
    let band = shot.fraction(0.2, 0.86, 0.8, 0.92, |c| c.iter().all(|&v| v < 150));
    let text = shot.fraction(0.2, 0.86, 0.8, 0.92, |c| c.iter().all(|&v| v > 220));
    assert!(
        band > 0.4 && text > 0.01,
        "no caption: band {band:.2}, text {text:.3}"
    );
}

#[test]
fn the_compare_view_shows_both_states_with_their_labels_under_xvfb() {
    let args = |layout: &'static [&'static str]| {
        let mut a = vec![
            "--hotspot",
            "vault_crown",
            "--state",
            "today",
            "--compare",
            "Rebuilt crown (drawing)",
        ];
        a.extend_from_slice(layout);
        a
    };
    let (side, layout) = window_shot(
        "scenes/neoria.ron",
        "compare_side_by_side.png",
        "1280x720",
        &args(&["--side-by-side"]),
    );
    assert_nothing_covers(&layout);
    // Left, today: the sky through the gap. Right, the drawing: red where the gap is, no sky.
    // The 3D view is split in halves, each a whole view of the crown.
    let sky_left = side.share(in_view(&layout, 0.15, 0.26, 0.3, 0.41), sky);
    let sky_right = side.share(in_view(&layout, 0.51, 0.02, 0.99, 0.9), sky);
    let red_right = side.share(in_view(&layout, 0.6, 0.19, 0.85, 0.56), restoration_red);
    assert!(
        sky_left > 0.3 && sky_right < 0.005 && red_right > 0.2,
        "sky left {sky_left:.2}, sky right {sky_right:.3}, red right {red_right:.2}"
    );
    let white = |c: [u8; 3]| c.iter().all(|&v| v > 220);
    let divider = side.share(in_view(&layout, 0.4995, 0.1, 0.5005, 0.9), white);
    assert!(divider > 0.8, "no divider: {divider:.2}");
    // Each side's label at its foot: white words on a dark tag.
    let label = |shot: &Shot, x0: f32, x1: f32| {
        let [a, _, b, _] = in_view(&layout, x0, 0.0, x1, 1.0);
        let white = shot.fraction(a, 0.91, b, 0.95, |c| c.iter().all(|&v| v > 200));
        let dark = shot.fraction(a, 0.91, b, 0.95, |c| c.iter().all(|&v| v < 90));
        white > 0.05 && dark > 0.3
    };
    assert!(label(&side, 0.02, 0.1), "no label on the left");
    assert!(label(&side, 0.75, 0.97), "no label on the right");
    // A swipe: one picture of the 3D view cut at the divider, the gap's sky on its left and
    // the new crown's red on its right, in the same rows.
    let (swipe, layout) = window_shot(
        "scenes/neoria.ron",
        "compare_swipe.png",
        "1280x720",
        &args(&[]),
    );
    let sky_before = swipe.share(in_view(&layout, 0.42, 0.19, 0.49, 0.4), sky);
    let red_after = swipe.share(in_view(&layout, 0.505, 0.19, 0.56, 0.4), restoration_red);
    assert!(
        sky_before > 0.3 && red_after > 0.2,
        "sky before the divider {sky_before:.2}, red after it {red_after:.2}"
    );
    assert!(
        label(&swipe, 0.02, 0.1) && label(&swipe, 0.75, 0.97),
        "no labels"
    );
}

/// Mean luminance (0–255) over a rectangle given in fractions of the frame.
fn luminance(shot: &Shot, x0: f32, y0: f32, x1: f32, y1: f32) -> f32 {
    let px = shot.pixels_in(x0, y0, x1, y1);
    let sum: f32 = px
        .iter()
        .map(|c| 0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32)
        .sum();
    sum / px.len().max(1) as f32
}

/// Mean luminance (0–255) of what is not sky.
fn fabric_luminance(shot: &Shot) -> f32 {
    let px: Vec<[u8; 3]> = shot
        .pixels_in(0.0, 0.0, 1.0, 1.0)
        .into_iter()
        .filter(|c| !sky(*c))
        .collect();
    let sum: f32 = px
        .iter()
        .map(|c| 0.2126 * c[0] as f32 + 0.7152 * c[1] as f32 + 0.0722 * c[2] as f32)
        .sum();
    sum / px.len().max(1) as f32
}

#[test]
fn a_walk_from_the_sunlit_quay_into_the_hall_stays_readable_with_auto_exposure() {
    // One app, its camera moved from the quay in the noon sun to the west door inside the
    // hall, each view metered (the default exposure).
    let walk = |name: &str, extra: &[&str]| {
        let out = render_dir().join(name);
        let status = Command::new(env!("CARGO_BIN_EXE_cupola"))
            .current_dir(root())
            .args(["render", "scenes/neoria.ron", "--size", "640x360"])
            .args(["--viewpoint", "quay,west door", "--lighting", "noon", "-o"])
            .arg(&out)
            .args(extra)
            .status()
            .unwrap();
        assert!(status.success());
        let stem = name.trim_end_matches(".png");
        (
            Shot::load(&render_dir().join(format!("{stem}-quay.png"))),
            Shot::load(&render_dir().join(format!("{stem}-west-door.png"))),
        )
    };
    let (quay, hall) = walk("walk_auto.png", &[]);
    let (q, h) = (fabric_luminance(&quay), fabric_luminance(&hall));
    // Readable: neither dark nor blown out, outside and in. (At the noon preset's exposure the
    // hall is 7 stops darker than metered: the lighting tests' headless walk.)
    for (what, l) in [("the quay", q), ("the hall", h)] {
        assert!((70.0..200.0).contains(&l), "{what} reads {l:.0} of 255");
    }
}

#[test]
fn baked_light_shows_the_sun_of_the_hour_and_the_shade_inside_the_hall() {
    // The light compared between shots, at the presets' own exposures (not metered).
    let quay = |name: &str, extra: &[&str]| {
        let extra = [extra, &["--exposure", "preset"]].concat();
        render_with("scenes/neoria.ron", Some("quay"), name, &extra)
    };
    // Noon, then evening switched in place in the same run (the lightmap image rewritten, as
    // the Lighting window does), and evening alone from the start: the switch shows the same.
    quay("lit_quay.png", &["--lighting", "noon,evening"]);
    let noon = Shot::load(&render_dir().join("lit_quay-noon.png"));
    let evening = Shot::load(&render_dir().join("lit_quay-evening.png"));
    let alone = quay("lit_quay_evening_alone.png", &["--lighting", "evening"]);
    let differ = |a: &Shot, b: &Shot| {
        let d: f32 = a
            .rgb
            .iter()
            .zip(&b.rgb)
            .map(|(x, y)| (*x as f32 - *y as f32).abs())
            .sum();
        d / a.rgb.len() as f32
    };
    let (switched, apart) = (differ(&evening, &alone), differ(&noon, &evening));
    assert!(
        switched < 1.0,
        "the switched evening differs from a fresh one by {switched:.2}"
    );
    assert!(apart > 5.0, "noon and evening look alike: {apart:.2}");
    let realtime = quay(
        "lit_quay_noon_realtime.png",
        &["--lighting", "noon", "--realtime"],
    );
    let inside = render_with(
        "scenes/neoria.ron",
        Some("entrance"),
        "lit_entrance_noon.png",
        &["--lighting", "noon", "--exposure", "preset"],
    );
    // The south gable, left of the door: in the noon sun, in the evening sun grazing it.
    let gable = |s: &Shot| luminance(s, 0.37, 0.55, 0.44, 0.75);
    let (g_noon, g_evening, g_realtime) = (gable(&noon), gable(&evening), gable(&realtime));
    assert!(
        g_noon > 1.2 * g_evening,
        "the gable at noon {g_noon:.0}, in the evening {g_evening:.0}"
    );
    // Baked and real-time light read alike on a sunlit wall (same sun, same exposure).
    assert!(
        (g_noon - g_realtime).abs() < 0.25 * g_realtime,
        "the gable baked {g_noon:.0}, in real time {g_realtime:.0}"
    );
    // Inside the hall, at noon, it is darker than on the quay in the sun.
    let ground = luminance(&noon, 0.05, 0.85, 0.3, 0.98);
    let hall = luminance(&inside, 0.3, 0.55, 0.7, 0.95);
    assert!(
        hall < 0.5 * ground,
        "inside {hall:.0}, the quay {ground:.0}"
    );
}

/// Where point `p` of the lit room shows in a render from its scene's viewpoint (Bevy's
/// 45° vertical field of view, 16:9), as fractions of the frame across and down.
fn in_room_frame(room: &cupola_core::generate::LitRoom, p: glam::Vec3) -> (f32, f32) {
    let (eye, target) = room.eye_and_target();
    let forward = (target - eye).normalize();
    let right = forward.cross(glam::Vec3::Y).normalize();
    let up = right.cross(forward);
    let d = p - eye;
    let t = (std::f32::consts::FRAC_PI_4 / 2.0).tan();
    let (x, y) = (
        d.dot(right) / d.dot(forward) / (t * 16.0 / 9.0),
        d.dot(up) / d.dot(forward) / t,
    );
    ((x + 1.0) / 2.0, (1.0 - y) / 2.0)
}

#[test]
fn a_lamp_lights_a_room_hundreds_of_metres_across_baked_as_in_real_time_each_mesh_on_its_lightmap()
{
    use cupola_core::generate::LitRoom;
    use cupola_core::io::gltf::write_glb;
    use glam::Vec3;
    let dir = super::temp_dir("lit-room");
    let room = LitRoom {
        side_m: 500.0,
        lamp_cd: 6.25e6,
    };
    std::fs::write(dir.path().join("room.glb"), write_glb(&room.room())).unwrap();
    std::fs::write(dir.path().join("pedestal.glb"), write_glb(&room.pedestal())).unwrap();
    let scene = dir.path().join("room.ron");
    std::fs::write(&scene, room.scene("room.glb", "pedestal.glb", 0.25)).unwrap();
    // Each object on a lightmap of its own; the pedestal, whose charts overlap, unwrapped.
    let bake = Command::new(env!("CARGO_BIN_EXE_cupola"))
        .args(["bake", "--quality", "draft"])
        .arg(&scene)
        .output()
        .expect("run cupola bake");
    let (out, err) = (
        String::from_utf8_lossy(&bake.stdout),
        String::from_utf8_lossy(&bake.stderr),
    );
    assert!(bake.status.success(), "{out}{err}");
    assert!(
        out.contains("of the lightmap of node `floor` (mesh 0) used"),
        "{out}"
    );
    assert!(
        err.contains("warning:") && err.contains("`pedestal`"),
        "{err}"
    );
    let lightmaps = dir.path().join("lightmaps/lamp");
    for file in ["room.floor.0.hdr", "room.box.4.hdr", "pedestal.hdr"] {
        assert!(lightmaps.join(file).exists(), "{file}");
    }
    let scene = scene.to_str().unwrap();
    let baked = render_with(scene, None, "lit_room_baked.png", &["--exposure", "preset"]);
    let realtime = render_with(
        scene,
        None,
        "lit_room_realtime.png",
        &["--realtime", "--exposure", "preset"],
    );
    // Metered, a room nobody tuned an exposure for (300 m across, one lamp) reads well too.
    let auto = render_with(scene, None, "lit_room_auto.png", &[]);
    let metered = fabric_luminance(&auto);
    assert!(
        (70.0..200.0).contains(&metered),
        "the lamp-lit room metered reads {metered:.0} of 255"
    );
    let around = |shot: &Shot, p: Vec3| {
        let (x, y) = in_room_frame(&room, p * room.side_m);
        luminance(shot, x - 0.02, y - 0.02, x + 0.02, y + 0.02)
    };
    // The back wall, 250 m from the lamp: lit in real time (a lamp's range reaches it), and
    // as the bake has it.
    let wall = Vec3::new(0.15, 0.75, -0.5);
    let (wall_baked, wall_realtime) = (around(&baked, wall), around(&realtime, wall));
    assert!(
        wall_realtime > 60.0,
        "the wall in real time {wall_realtime:.0}"
    );
    assert!(
        (wall_baked - wall_realtime).abs() < 0.25 * wall_realtime,
        "the wall baked {wall_baked:.0}, in real time {wall_realtime:.0}"
    );
    // Real-time shadows from a lamp 300 m off, without acne: the back wall's far side (where
    // Bevy's default depth bias speckles it) is smooth.
    let rough = realtime.roughness(0.6, 0.1, 0.66, 0.55);
    assert!(
        rough < 1.5,
        "the back wall in real time steps by {rough:.2} a pixel"
    );
    // The floor, baked: the box's shadow, and as far from the lamp beside it. The shadow is
    // lit by the room's bounced light where real time (no sky here) leaves it dark.
    let shadow = around(&baked, room.in_shadow() / room.side_m);
    let beside = around(&baked, room.beside_shadow() / room.side_m);
    assert!(
        shadow < 0.6 * beside && beside > 40.0,
        "the floor in the box's shadow {shadow:.0}, beside it {beside:.0}"
    );
    let dark = around(&realtime, room.in_shadow() / room.side_m);
    assert!(
        shadow > dark + 8.0,
        "the box's shadow baked {shadow:.0}, in real time {dark:.0}: is the bake shown?"
    );
    // The pedestal's top, on its unwrap.
    let top = around(&baked, Vec3::new(0.3, 0.1, -0.3));
    assert!(top > 40.0, "the pedestal's top {top:.0}");
}
