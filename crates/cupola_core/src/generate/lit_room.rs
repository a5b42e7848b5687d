//! A room made the way other tools make models for baked light, to try how Cupola takes
//! lightmap coordinates it is given: a Cornell-style room (floor, back wall, a red wall on
//! the left, a green one on the right, open to the front and above) with a box on the floor,
//! every object bringing `TEXCOORD_1` over the whole unit square because each expects a
//! lightmap of its own (as Bevy's lightmap example, Unity and Godot exports do); beside it a
//! pedestal whose six faces all lie on the one square (tiled UV1, charts overlapping within
//! the mesh); and a scene that lights them with one lamp.
//!
//! Everything scales with the room's side, so the same room tests a lamp a few metres from
//! its walls or hundreds. Known answers come from the layout: the lamp hangs at
//! [`LitRoom::lamp`], the box's shadow falls on the floor at [`LitRoom::in_shadow`], and
//! [`LitRoom::beside_shadow`] is a floor point as far from the lamp, in its light.

use crate::geometry::mesh::Mesh;
use crate::io::gltf::{Document, Material, Node};
use glam::{Vec2, Vec3};

/// The room's size and light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LitRoom {
    /// The side of the floor and the height of the walls, in metres.
    pub side_m: f32,
    /// The lamp's luminous intensity, candela.
    pub lamp_cd: f64,
}

/// The CRS origin of the room's scene (the floor's centre): east, north, height.
pub const ROOM_ORIGIN: (f64, f64, f64) = (1000.0, 2000.0, 0.0);

impl LitRoom {
    /// The box on the floor: its side.
    pub fn box_side(&self) -> f32 {
        0.2 * self.side_m
    }

    /// The lamp, in the room's frame (y up, the floor's centre at the origin).
    pub fn lamp(&self) -> Vec3 {
        Vec3::new(-0.25, 0.6, 0.0) * self.side_m
    }

    /// A floor point in the box's shadow.
    pub fn in_shadow(&self) -> Vec3 {
        Vec3::new(0.18, 0.0, 0.0) * self.side_m
    }

    /// A floor point as far from the lamp as [`Self::in_shadow`], in its light.
    pub fn beside_shadow(&self) -> Vec3 {
        Vec3::new(-0.25, 0.0, 0.43) * self.side_m
    }

    /// Where the scene's viewpoint stands, at the open front, and what it looks at.
    pub fn eye_and_target(&self) -> (Vec3, Vec3) {
        (
            Vec3::new(0.0, 0.5, 1.45) * self.side_m,
            Vec3::new(0.0, 0.3, 0.0) * self.side_m,
        )
    }

    /// The direct illuminance (lux) of the lamp on floor point `p` it sees: I·cos θ / d².
    pub fn direct_on_floor(&self, p: Vec3) -> f64 {
        let to = (self.lamp() - p).as_dvec3();
        self.lamp_cd * to.y / to.length().powi(3)
    }

    /// The room's objects, each its own node: `floor`, `back_wall`, `red_wall`,
    /// `green_wall`, `box` (its six faces laid side by side over the square), every one with
    /// UV1 over the whole unit square.
    pub fn room(&self) -> Document {
        let s = self.side_m;
        let h = s / 2.0;
        let full =
            |corners: [Vec3; 4], normal: Vec3| face(corners, normal, (Vec2::ZERO, Vec2::ONE));
        let floor = full(
            [
                Vec3::new(-h, 0.0, -h),
                Vec3::new(h, 0.0, -h),
                Vec3::new(h, 0.0, h),
                Vec3::new(-h, 0.0, h),
            ],
            Vec3::Y,
        );
        let back = full(
            [
                Vec3::new(-h, s, -h),
                Vec3::new(h, s, -h),
                Vec3::new(h, 0.0, -h),
                Vec3::new(-h, 0.0, -h),
            ],
            Vec3::Z,
        );
        let red = full(
            [
                Vec3::new(-h, s, h),
                Vec3::new(-h, s, -h),
                Vec3::new(-h, 0.0, -h),
                Vec3::new(-h, 0.0, h),
            ],
            Vec3::X,
        );
        let green = full(
            [
                Vec3::new(h, s, -h),
                Vec3::new(h, s, h),
                Vec3::new(h, 0.0, h),
                Vec3::new(h, 0.0, -h),
            ],
            -Vec3::X,
        );
        let b = self.box_side();
        // Six cells of a 3 × 2 grid: the box's charts fill the square without overlapping.
        let cell = |k: usize| {
            let at = Vec2::new((k % 3) as f32 / 3.0, (k / 3) as f32 / 2.0);
            (at, at + Vec2::new(1.0 / 3.0, 0.5))
        };
        let the_box = cube(Vec3::new(0.0, b / 2.0, 0.0), b, cell);
        let matte =
            |name: &str, c: [f32; 3]| Material::matte(name, [c[0], c[1], c[2], 1.0], None, false);
        Document {
            root_name: "lit_room".into(),
            nodes: vec![
                node("floor", floor, 0),
                node("back_wall", back, 0),
                node("red_wall", red, 1),
                node("green_wall", green, 2),
                node("box", the_box, 0),
            ],
            materials: vec![
                matte("white", [0.6, 0.6, 0.6]),
                matte("red", [0.6, 0.06, 0.05]),
                matte("green", [0.08, 0.5, 0.08]),
            ],
            images: Vec::new(),
        }
    }

    /// The room closed (a ceiling and a front wall added, nothing brings UV1) and lit by a
    /// square panel under the ceiling's middle, [`Self::panel`] wide, facing down and glowing
    /// with `luminance` cd/m² (`emissiveFactor` × `KHR_materials_emissive_strength`): a
    /// Cornell box whose only light is a surface's own.
    pub fn glowing(&self, luminance: f32) -> Document {
        let mut doc = self.room();
        let (s, h) = (self.side_m, self.side_m / 2.0);
        let square = |corners: [Vec3; 4], normal: Vec3| {
            let mut m = face(corners, normal, (Vec2::ZERO, Vec2::ONE));
            m.uv1.clear();
            m
        };
        let ceiling = square(
            [
                Vec3::new(-h, s, -h),
                Vec3::new(h, s, -h),
                Vec3::new(h, s, h),
                Vec3::new(-h, s, h),
            ],
            -Vec3::Y,
        );
        let front = square(
            [
                Vec3::new(-h, s, h),
                Vec3::new(h, s, h),
                Vec3::new(h, 0.0, h),
                Vec3::new(-h, 0.0, h),
            ],
            -Vec3::Z,
        );
        let (p, y) = (self.panel() / 2.0, self.panel_height());
        let panel = square(
            [
                Vec3::new(-p, y, -p),
                Vec3::new(p, y, -p),
                Vec3::new(p, y, p),
                Vec3::new(-p, y, p),
            ],
            -Vec3::Y,
        );
        for n in &mut doc.nodes {
            n.mesh.uv1.clear();
        }
        doc.nodes.push(node("ceiling", ceiling, 0));
        doc.nodes.push(node("front_wall", front, 0));
        doc.nodes.push(node("panel", panel, doc.materials.len()));
        doc.materials.push(Material {
            emissive: [luminance; 3],
            ..Material::matte("panel", [0.8, 0.8, 0.8, 1.0], None, false)
        });
        doc.root_name = "glowing_room".into();
        doc
    }

    /// The glowing panel's side.
    pub fn panel(&self) -> f32 {
        0.3 * self.side_m
    }

    /// The glowing panel's height over the floor: just under the ceiling.
    pub fn panel_height(&self) -> f32 {
        0.99 * self.side_m
    }

    /// The illuminance (lux) the panel of [`Self::glowing`] gives floor point `p` directly,
    /// nothing in the way: `π L F`, with F the form factor from a point to a parallel
    /// rectangle, summed over the rectangles from the point's foot to each corner (Howell's
    /// catalogue of configuration factors, B-3).
    pub fn panel_on_floor(&self, luminance: f64, p: Vec3) -> f64 {
        let h = (self.panel_height() - p.y) as f64;
        // From a point under one corner of an a × b rectangle, both signed.
        let f = |a: f64, b: f64| {
            let (x, y) = (a / h, b / h);
            let (sx, sy) = ((1.0 + x * x).sqrt(), (1.0 + y * y).sqrt());
            (x / sx * (y / sx).atan() + y / sy * (x / sy).atan()) / std::f64::consts::TAU
        };
        let q = self.panel() as f64 / 2.0;
        let (x0, x1) = (-q - p.x as f64, q - p.x as f64);
        let (z0, z1) = (-q - p.z as f64, q - p.z as f64);
        let form = f(x1, z1) - f(x0, z1) - f(x1, z0) + f(x0, z0);
        std::f64::consts::PI * luminance * form
    }

    /// The pedestal beside the box: a cube whose six faces all take the whole square.
    pub fn pedestal(&self) -> Document {
        let b = 0.1 * self.side_m;
        let centre = Vec3::new(0.3 * self.side_m, b / 2.0, -0.3 * self.side_m);
        Document {
            root_name: "pedestal".into(),
            nodes: vec![node(
                "pedestal",
                cube(centre, b, |_| (Vec2::ZERO, Vec2::ONE)),
                0,
            )],
            materials: vec![Material::matte(
                "stone",
                [0.7, 0.68, 0.62, 1.0],
                None,
                false,
            )],
            images: Vec::new(),
        }
    }

    /// The scene of the room and the pedestal (model files `room` and `pedestal`, relative to
    /// the scene file), lit by the lamp alone at `texels_per_metre`, its lightmaps in
    /// `lightmaps`, seen from the open front.
    pub fn scene(&self, room: &str, pedestal: &str, texels_per_metre: f64) -> String {
        let (e0, n0, h0) = ROOM_ORIGIN;
        let s = self.side_m as f64;
        let crs = |p: Vec3| {
            format!(
                "(e: {:.3}, n: {:.3}, h: {:.3})",
                e0 + p.x as f64,
                n0 - p.z as f64,
                h0 + p.y as f64
            )
        };
        let (eye, target) = self.eye_and_target();
        let (eye, target) = (crs(eye), crs(target));
        // Exposed so that the back wall, facing the lamp, reads light grey.
        let facing = self.lamp_cd / (self.lamp().z as f64 + s / 2.0).powi(2);
        let ev100 = (facing * 0.6 / std::f64::consts::PI / 1.2 / 0.45).log2();
        format!(
            r#"// A room lit by one lamp, each object on a lightmap of its own (Cupola's lit_room).
(
    name: "Lit room ({s} m)",
    georeference: (crs: "local grid", origin: (e: {e0:.1}, n: {n0:.1}, h: {h0:.1})),
    models: [(path: "{room}"), (path: "{pedestal}")],
    viewpoints: [(name: "front", eye: {eye}, target: {target})],
    spawn: "front",
    lighting: (
        folder: "lightmaps",
        texels_per_metre: {texels_per_metre},
        presets: [
            (name: "Lamp", sun: Off, lamps: [(position: {lamp}, intensity_cd: {cd:.1}, colour: (1.0, 1.0, 1.0))],
             exposure_ev100: {ev100:.2}),
        ],
    ),
)
"#,
            lamp = crs(self.lamp()),
            cd = self.lamp_cd,
        )
    }
}

fn node(name: &str, mesh: Mesh, material: usize) -> Node {
    Node {
        name: name.into(),
        mesh,
        material,
        colors: Vec::new(),
    }
}

/// A quad (corners in order round it, `normal` its side), its UV1 the rectangle `uv`
/// (corner, corner) and UV0 the same.
fn face(corners: [Vec3; 4], normal: Vec3, uv: (Vec2, Vec2)) -> Mesh {
    let (a, b) = uv;
    let uvs = vec![a, Vec2::new(b.x, a.y), b, Vec2::new(a.x, b.y)];
    let (p, q) = (corners[1] - corners[0], corners[3] - corners[0]);
    // Wound so that the quad faces `normal`.
    let indices = if p.cross(q).dot(normal) > 0.0 {
        vec![0, 1, 2, 0, 2, 3]
    } else {
        vec![0, 3, 2, 0, 2, 1]
    };
    Mesh {
        positions: corners.to_vec(),
        normals: vec![normal; 4],
        uv0: uvs.clone(),
        uv1: uvs,
        indices,
    }
}

/// A cube of side `side` about `centre`, face `k` (+x, −x, +y, −y, +z, −z) on UV1 `uv(k)`.
fn cube(centre: Vec3, side: f32, uv: impl Fn(usize) -> (Vec2, Vec2)) -> Mesh {
    let h = side / 2.0;
    let mut out = Mesh::default();
    for (k, n) in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z]
        .into_iter()
        .enumerate()
    {
        // Two axes across the face.
        let u = if n.x.abs() > 0.5 { Vec3::Z } else { Vec3::X };
        let v = n.cross(u);
        let c = centre + n * h;
        let corners = [
            c - u * h - v * h,
            c + u * h - v * h,
            c + u * h + v * h,
            c - u * h + v * h,
        ];
        out.append(&face(corners, n, uv(k)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_face_turns_to_its_normal_and_the_shadow_point_is_behind_the_box() {
        let room = LitRoom {
            side_m: 10.0,
            lamp_cd: 1000.0,
        };
        for n in room.room().nodes.iter().chain(&room.pedestal().nodes) {
            let m = &n.mesh;
            for t in m.indices.chunks_exact(3) {
                let [a, b, c] = [t[0], t[1], t[2]].map(|i| m.positions[i as usize]);
                let face = (b - a).cross(c - a);
                assert!(face.dot(m.normals[t[0] as usize]) > 0.0, "{}", n.name);
            }
        }
        // The line from the shadow point to the lamp passes through the box; the other's not.
        let (lamp, b) = (room.lamp(), room.box_side());
        let through = |p: Vec3| {
            (0..=1000).any(|k| {
                let q = p + (lamp - p) * (k as f32 / 1000.0);
                q.x.abs() < b / 2.0 && q.z.abs() < b / 2.0 && q.y < b
            })
        };
        assert!(through(room.in_shadow()));
        assert!(!through(room.beside_shadow()));
        let d = |p: Vec3| p.distance(lamp);
        assert!((d(room.in_shadow()) - d(room.beside_shadow())).abs() < 1e-3 * room.side_m);
    }
}
