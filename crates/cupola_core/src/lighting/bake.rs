//! The baker: direct and bounced light on every texel of a lightmap.
//!
//! For each texel ([`super::texels`]) it estimates the irradiance `E` (lux) arriving at the
//! surface point it stands for:
//!
//! - **the sun**: shadow rays towards points spread over its 0.53° disc
//!   ([`super::sun::SUN_ANGULAR_RADIUS`]), so shadows have their true penumbra;
//!   `E = E⊥ · cos θ` where unoccluded;
//! - **point and spot lights**: one shadow ray each, `E = I cos θ / d²` (spots fade between
//!   their inner and outer cone);
//! - **the sky and the bounced light**: paths traced from the texel, cosine-weighted
//!   (`E ≈ π/N Σ L`). A path that escapes sees the sky ([`super::sky`]); one that meets the
//!   model gathers there the surface's emission and, by its albedo, the light arriving at
//!   that point (`L = Le + ρ/π · E`: the sun and the lights by shadow rays, the rest by the
//!   next bounce), for [`BakeOptions::bounces`] bounces.
//!
//! The first direction of each path is stratified across the texel's samples (the R2
//! low-discrepancy sequence, Roberts 2018, turned by a hash of the texel), later ones drawn
//! from a PCG stream seeded by the texel and the sample, so a bake depends on its seed only:
//! not on the number of threads or their order. Rows of texels run in parallel on rayon.
//!
//! Within a row, texels are traced in batches of about [`BATCH_PATHS`] paths that advance
//! together, a ray each a round, so that each round's rays, and at the end the batch's
//! shadow rays, go down the BVH together: as streams ([`Bvh::cast_stream`]) where the tree is
//! too large for a core's caches, one by one where it fits. Each path keeps its own random
//! numbers and arithmetic, in its own order, so a batch gives the light the same to the bit
//! as tracing each path alone.
//!
//! Then the bounced part (indirect light is the noisy one) is filtered with a joint
//! bilateral filter that only averages texels of the same surface with like normals and
//! positions, so creases and shadow edges stay sharp ([`denoise`]); and every chart is
//! dilated into the empty texels round it ([`dilate`]), so filtering across a chart's edge
//! never reads black.
//!
//! Each surface reflects with its base colour times its texture at the point a path meets
//! it ([`Surface::albedo_at`]), so a fresco's colours tint the light it bounces.
//!
//! Limits: surfaces are Lambertian; no participating media.

use super::sky::Sky;
use super::texels::TexelMap;
use crate::geometry::bvh::{Bvh, Hit, Ray, Segment};
use crate::progress::Progress;
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

/// How a mesh reflects and emits light.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Diffuse reflectance per channel, linear, 0–1: the base colour, times the texture at
    /// the point when there is one.
    pub albedo: Vec3,
    /// Emitted radiance, cd/m²: the emissive factor, times the emissive texture at the point
    /// when there is one.
    pub emission: Vec3,
    pub texture: Option<AlbedoTexture>,
    /// The emissive texture (glTF's `emissiveTexture`), over the mesh as the base colour's.
    pub emission_texture: Option<AlbedoTexture>,
}

impl Default for Surface {
    fn default() -> Self {
        Surface {
            albedo: Vec3::splat(0.5),
            emission: Vec3::ZERO,
            texture: None,
            emission_texture: None,
        }
    }
}

impl Surface {
    /// A surface of one colour that emits nothing.
    pub fn of(albedo: Vec3) -> Surface {
        Surface {
            albedo,
            ..Surface::default()
        }
    }

    /// The emitted radiance at barycentric `(u, v)` of triangle `triangle`.
    pub fn emission_at(&self, triangle: u32, u: f32, v: f32) -> Vec3 {
        match &self.emission_texture {
            Some(t) if self.emission != Vec3::ZERO => self.emission * t.at(triangle, u, v),
            _ => self.emission,
        }
    }

    /// The reflectance at barycentric `(u, v)` of triangle `triangle`.
    pub fn albedo_at(&self, triangle: u32, u: f32, v: f32) -> Vec3 {
        match &self.texture {
            Some(t) => self.albedo * t.at(triangle, u, v),
            None => self.albedo,
        }
    }
}

/// A base-colour texture as reflectance over a mesh: the image in linear light, and the
/// texture coordinates of each triangle's corners. Sampled at the nearest texel, repeating
/// (the bounce's many paths average it).
#[derive(Clone, Debug, PartialEq)]
pub struct AlbedoTexture {
    pub image: std::sync::Arc<LinearImage>,
    /// `TEXCOORD_0` of the mesh's triangle corners, three a triangle.
    pub corners: Vec<Vec2>,
}

/// A base-colour image as the baker reads it: sRGB bytes, row by row from the top, read
/// in linear light through a table.
///
/// Four bytes a texel, where linear `f32` colours took twelve: a bounce's texel fetch is a
/// cache miss into a random place of the image, and the smaller image misses less. Eight
/// bits of sRGB are what the texture brought, and what any mip level of it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    width: u32,
    height: u32,
    /// R, G, B (and one unused byte) of each texel.
    texels: Vec<[u8; 4]>,
    /// Linear value of each sRGB byte.
    table: [f32; 256],
}

/// The longest side of a texture as the baker reads it: bounced light needs the texture's
/// colours, not its finest detail, and a small image stays in the cache.
pub const ALBEDO_TEXELS: u32 = 256;

impl LinearImage {
    /// An sRGB image, box-filtered in linear light down to at most [`ALBEDO_TEXELS`] a side.
    pub fn from_srgb(img: &image::RgbImage) -> LinearImage {
        let table = crate::raster::srgb::decode_table();
        let (w, h) = (img.width().max(1), img.height().max(1));
        let step = w.max(h).div_ceil(ALBEDO_TEXELS).max(1);
        let (width, height) = (w.div_ceil(step), h.div_ceil(step));
        let mut sums = vec![Vec3::ZERO; (width * height) as usize];
        let mut counts = vec![0u32; sums.len()];
        for (x, y, p) in img.enumerate_pixels() {
            let k = ((y / step) * width + x / step) as usize;
            sums[k] += Vec3::new(
                table[p[0] as usize],
                table[p[1] as usize],
                table[p[2] as usize],
            );
            counts[k] += 1;
        }
        for (t, n) in sums.iter_mut().zip(counts) {
            *t /= n.max(1) as f32;
        }
        LinearImage::from_linear(width, height, &sums)
    }

    /// An image of `width × height` linear colours (0–1, clamped), row by row from the top.
    ///
    /// # Panics
    /// If `colours` does not hold `width × height` of them.
    pub fn from_linear(width: u32, height: u32, colours: &[Vec3]) -> LinearImage {
        assert_eq!(
            colours.len(),
            (width * height) as usize,
            "one colour a texel"
        );
        let byte = |c: f32| (crate::raster::srgb::linear_to_srgb(c) * 255.0 + 0.5) as u8;
        LinearImage {
            width,
            height,
            texels: colours
                .iter()
                .map(|c| [byte(c.x), byte(c.y), byte(c.z), 0])
                .collect(),
            table: crate::raster::srgb::decode_table(),
        }
    }

    /// The linear colour of texel `(x, y)`.
    pub fn texel(&self, x: u32, y: u32) -> Vec3 {
        let [r, g, b, _] = self.texels[(y * self.width + x) as usize];
        Vec3::new(
            self.table[r as usize],
            self.table[g as usize],
            self.table[b as usize],
        )
    }
}

/// The fractional part of a non-negative `x` below 2⁶³, without a call to the maths library.
#[inline]
fn fract64(x: f64) -> f64 {
    x - (x as u64) as f64
}

/// `x − ⌊x⌋` without a call to the maths library (baseline x86-64 has no rounding instruction).
#[inline]
fn fract(x: f32) -> f32 {
    if x.is_nan() || x.abs() >= 8.0e6 {
        return if x.is_finite() { 0.0 } else { 0.5 };
    }
    let f = x - (x as i32) as f32;
    if f < 0.0 { f + 1.0 } else { f }
}

impl AlbedoTexture {
    /// The texture for a mesh with `TEXCOORD_0` (`None` without).
    pub fn new(
        image: std::sync::Arc<LinearImage>,
        mesh: &crate::geometry::mesh::Mesh,
    ) -> Option<Self> {
        if mesh.uv0.len() != mesh.positions.len() || image.texels.is_empty() {
            return None;
        }
        let corners = mesh.indices.iter().map(|&i| mesh.uv0[i as usize]).collect();
        Some(AlbedoTexture { image, corners })
    }

    /// The texel under barycentric `(u, v)` of triangle `triangle` (white past the mesh).
    pub fn at(&self, triangle: u32, u: f32, v: f32) -> Vec3 {
        let k = 3 * triangle as usize;
        let Some(c) = self.corners.get(k..k + 3) else {
            return Vec3::ONE;
        };
        let uv = c[0] * (1.0 - u - v) + c[1] * u + c[2] * v;
        let img = &*self.image;
        let x = fract(uv.x) * img.width as f32;
        let y = fract(uv.y) * img.height as f32;
        img.texel(
            (x as u32).min(img.width - 1),
            (y as u32).min(img.height - 1),
        )
    }
}

/// The sun as a light: the unit vector towards it and the illuminance it gives a surface
/// facing it (lux, linear RGB).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunLight {
    pub to_sun: Vec3,
    pub illuminance: Vec3,
    /// Radius of its disc, radians.
    pub angular_radius: f32,
}

/// A point light (a lamp), or a spot when it has a cone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    pub position: Vec3,
    /// Luminous intensity, candela, linear RGB.
    pub intensity: Vec3,
    /// A spot's axis (unit) and its inner and outer half-angles (radians).
    pub spot: Option<(Vec3, f32, f32)>,
}

/// Everything that lights a bake.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Lights {
    pub sun: Option<SunLight>,
    pub sky: Option<Sky>,
    pub points: Vec<PointLight>,
    /// Directional lights other than the sun (those a model brings): parallel light of their
    /// illuminance towards `to_sun`, hard-edged (their disc is not sampled).
    pub directional: Vec<SunLight>,
}

/// How hard the baker works.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeOptions {
    /// Paths per texel (sky and bounced light).
    pub samples: u32,
    /// Bounces after the first hit of a path.
    pub bounces: u32,
    /// Shadow rays to the sun's disc per texel.
    pub sun_samples: u32,
    pub seed: u64,
    /// Joint bilateral filter of the bounced light (texels of radius); 0 leaves it raw.
    pub denoise_radius: u32,
    /// Rings of empty texels filled round each chart.
    pub dilate: u32,
}

impl BakeOptions {
    /// A quick look: enough to judge the light, noisy in the shade.
    pub fn draft() -> BakeOptions {
        BakeOptions {
            samples: 32,
            bounces: 2,
            sun_samples: 4,
            seed: 1,
            denoise_radius: 3,
            dilate: 3,
        }
    }

    /// What ships.
    pub fn final_quality() -> BakeOptions {
        BakeOptions {
            samples: 256,
            bounces: 3,
            sun_samples: 16,
            ..BakeOptions::draft()
        }
    }
}

/// A baked lightmap: irradiance per texel (lux, linear RGB), row by row from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Lightmap {
    pub width: u32,
    pub height: u32,
    pub texels: Vec<Vec3>,
}

/// What a bake cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BakeStats {
    pub rays: u64,
    /// Texels lit.
    pub texels: usize,
    /// Texels found inside the geometry (under a wall's foot, say), filled from their
    /// neighbours instead.
    pub inside: usize,
    /// Whether the rays went down the BVH as streams ([`Bvh::cast_stream`]): the tree was
    /// too large for a core's caches.
    pub streams: bool,
}

/// The bake was cancelled through its [`Progress`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the bake was cancelled")]
pub struct Cancelled;

/// Ray origins are lifted this far off the surface (metres), so a ray does not meet the
/// triangle it leaves.
const EPSILON: f32 = 1e-3;

/// A texel more than this share of whose paths meet the back of a surface first is inside the
/// geometry (Unity's "backface tolerance" is the same idea).
pub const INSIDE_SHARE: f32 = 0.25;

/// The threads a bake runs on: rayon's pool, all cores unless `RAYON_NUM_THREADS` says less.
pub fn bake_threads() -> usize {
    rayon::current_num_threads()
}

/// Bakes the lightmap of `map` (texels over meshes of `bvh`, `surfaces` by mesh index).
pub fn bake(
    bvh: &Bvh,
    surfaces: &[Surface],
    map: &TexelMap,
    lights: &Lights,
    options: &BakeOptions,
    progress: &Progress,
) -> Result<(Lightmap, BakeStats), Cancelled> {
    let interleave = bvh.walked_bytes() > STREAM_ABOVE_BYTES;
    bake_with(bvh, surfaces, map, lights, options, progress, interleave)
}

/// Above this many bytes of nodes and triangles a tree no longer sits in a core's own
/// caches, and rays go down it as streams ([`Bvh::cast_stream`]): the light is the same
/// either way, only the speed differs. Where the tree fits, one ray at a time is faster,
/// as the stream's turns cost more than the memory waits they hide.
const STREAM_ABOVE_BYTES: usize = 4 << 20;

/// [`bake`], with rays cast as streams (`interleave`) or one at a time.
fn bake_with(
    bvh: &Bvh,
    surfaces: &[Surface],
    map: &TexelMap,
    lights: &Lights,
    options: &BakeOptions,
    progress: &Progress,
    interleave: bool,
) -> Result<(Lightmap, BakeStats), Cancelled> {
    let w = map.width as usize;
    let rays = AtomicU64::new(0);
    let rows_done = AtomicUsize::new(0);
    let rows = map.height as usize;
    let tracer = Tracer {
        bvh,
        surfaces,
        lights,
        options,
        glows: surfaces.iter().any(|s| s.emission.max_element() > 0.0),
        sun_frame: lights
            .sun
            .map(|s| (Frame::new(s.to_sun), -s.angular_radius.sin() - 1e-4)),
        interleave,
    };
    // Each row (`None` once cancelled) of texels (`None` inside the geometry).
    type Row = Option<Vec<Option<(Vec3, Vec3)>>>;
    let parts: Vec<Row> = (0..rows)
        .into_par_iter()
        .map(|y| {
            if progress.is_cancelled() {
                return None;
            }
            let mut n = 0u64;
            let mut row: Vec<Option<(Vec3, Vec3)>> = vec![None; w];
            // The row's texels in batches of about [`BATCH_PATHS`] paths.
            let covered: Vec<(u64, &super::texels::Texel)> = (0..w)
                .filter_map(|x| Some(((y * w + x) as u64, map.texels[y * w + x].as_ref()?)))
                .collect();
            let per_batch = (BATCH_PATHS / options.samples.max(1) as usize).max(1);
            for batch in covered.chunks(per_batch) {
                for (&(index, _), light) in batch.iter().zip(tracer.texels(batch, &mut n)) {
                    row[index as usize - y * w] = light;
                }
            }
            rays.fetch_add(n, Ordering::Relaxed);
            let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
            progress.set(0.95 * done as f32 / rows as f32);
            Some(row)
        })
        .collect();
    let mut direct = Vec::with_capacity(w * rows);
    let mut indirect = Vec::with_capacity(w * rows);
    let mut valid = Vec::with_capacity(w * rows);
    for row in parts {
        for texel in row.ok_or(Cancelled)? {
            let (d, i) = texel.unwrap_or((Vec3::ZERO, Vec3::ZERO));
            direct.push(d);
            indirect.push(i);
            valid.push(texel.is_some());
        }
    }
    let indirect = denoise(map, &valid, &indirect, options.denoise_radius);
    let mut lightmap = Lightmap {
        width: map.width,
        height: map.height,
        texels: direct.iter().zip(&indirect).map(|(d, i)| *d + *i).collect(),
    };
    dilate(&valid, &mut lightmap, options.dilate);
    progress.set(1.0);
    let lit = valid.iter().filter(|v| **v).count();
    Ok((
        lightmap,
        BakeStats {
            rays: rays.into_inner(),
            texels: lit,
            inside: map.covered() - lit,
            streams: interleave,
        },
    ))
}

struct Tracer<'a> {
    bvh: &'a Bvh,
    surfaces: &'a [Surface],
    lights: &'a Lights,
    options: &'a BakeOptions,
    /// Whether any surface emits light.
    glows: bool,
    /// The frame round the direction to the sun, where its disc is sampled, and the cosine
    /// to the sun below which a normal faces away from the whole disc (by a margin past
    /// rounding).
    sun_frame: Option<(Frame, f32)>,
    /// Whether rays go down the BVH as streams ([`Bvh::cast_stream`]).
    interleave: bool,
}

/// Paths a batch of texels traces together: each round's rays go down the BVH as one
/// stream ([`Bvh::cast_stream`]), so that one ray's wait for memory is spent on others.
const BATCH_PATHS: usize = 256;

/// A batch's shadow rays waiting for their answers, and what each brings where nothing
/// blocks it; side by side, so the rays go to the BVH as they are.
#[derive(Default)]
struct Shadows {
    segments: Vec<Segment>,
    gains: Vec<Gain>,
}

enum Gain {
    /// A sample of the sun's disc, at this cosine to the normal.
    Sun(f32),
    /// A lamp's irradiance.
    Lamp(Vec3),
}

/// The shadow rays of one point's direct light ([`Tracer::direct_rays`]): those at
/// `first..first + count` of the batch's [`Shadows`], over `sun_samples` samples of the
/// sun's disc.
#[derive(Clone, Copy)]
struct Direct {
    first: usize,
    count: usize,
    sun_samples: u32,
}

/// A point a path met, and what it gives back once the light arriving from beyond it is
/// known: `L = Le + ρ/π · (E_direct + π L_beyond)`.
struct Vertex {
    emission: Vec3,
    albedo: Vec3,
    direct: Direct,
    /// The path's vertex before it.
    before: Option<usize>,
}

/// A path of a texel's sample, traced a ray a round.
struct Path {
    /// The texel's place in its batch.
    texel: usize,
    rng: Pcg,
    /// Bounces so far: the depth of the point its ray leaves.
    depth: u32,
    ray: Ray,
    /// What its ray asks, or the light it ended with.
    state: PathState,
    /// Its last vertex.
    last: Option<usize>,
    /// Whether its first ray met the back of a surface.
    back: bool,
}

#[derive(Clone, Copy)]
enum PathState {
    /// The closest hit along the ray.
    Cast,
    /// Only whether the ray gets out to the sky.
    Escapes,
    Ended(Vec3),
}

impl Tracer<'_> {
    /// Each texel's direct (sun and lamps) and bounced (sky and surfaces) irradiance, for
    /// the texels `(index, texel)` of a batch; `None` for a texel inside the geometry: one
    /// more than [`INSIDE_SHARE`] of whose paths meet the back of a surface first (a
    /// floor's texel under a wall, say), whose light would leak into its neighbours'.
    ///
    /// The batch's paths advance together, a ray each a round, and every round's rays go
    /// down the BVH together ([`Tracer::cast_all`]); shadow rays wait to the end and go
    /// together too. Each path's arithmetic and random numbers are those of tracing it
    /// alone, in the same order, so the light is the same to the bit whatever the batch.
    fn texels(
        &self,
        batch: &[(u64, &super::texels::Texel)],
        rays: &mut u64,
    ) -> Vec<Option<(Vec3, Vec3)>> {
        let o = self.options;
        let n = o.samples.max(1);
        let mut shadows = Shadows::default();
        let mut directs = Vec::with_capacity(batch.len());
        let mut paths = Vec::with_capacity(batch.len() * n as usize);
        for (k, &(index, t)) in batch.iter().enumerate() {
            let origin = t.position + t.face_normal * EPSILON;
            let mut rng = Pcg::new(o.seed, index);
            let lift = t.face_normal * EPSILON;
            let sun_samples = o.sun_samples.max(1);
            directs.push(self.direct_rays(
                t.position,
                lift,
                t.normal,
                &mut rng,
                sun_samples,
                &mut shadows,
            ));
            let turn = Vec2::new(rng.next_f32(), rng.next_f32());
            let frame = Frame::new(t.normal);
            for s in 0..n {
                let dir = frame.to_world(cosine_hemisphere(r2(s, turn)));
                // Below the face (a shading normal tilted past it): no light from there.
                if dir.dot(t.face_normal) <= 0.0 {
                    continue;
                }
                paths.push(Path {
                    texel: k,
                    rng: Pcg::new(o.seed ^ 0x9e37_79b9_7f4a_7c15, index * 65_537 + s as u64),
                    depth: 0,
                    ray: Ray::new(origin, dir),
                    state: PathState::Cast,
                    last: None,
                    back: false,
                });
            }
        }
        let mut vertices = Vec::new();
        // This round's rays: the paths that cast, their rays and hits; the paths that ask
        // whether they escape, their rays and answers.
        let (mut casting, mut casts, mut hits) = (vec![], vec![], vec![]);
        let (mut escaping, mut escapes, mut stopped) = (vec![], vec![], vec![]);
        let mut albedos = Vec::new();
        loop {
            casting.clear();
            casts.clear();
            escaping.clear();
            escapes.clear();
            for (i, p) in paths.iter().enumerate() {
                let (paths, segments) = match p.state {
                    PathState::Cast => (&mut casting, &mut casts),
                    PathState::Escapes => (&mut escaping, &mut escapes),
                    PathState::Ended(_) => continue,
                };
                paths.push(i);
                segments.push(Segment {
                    ray: p.ray,
                    t_min: 0.0,
                    t_max: f32::INFINITY,
                });
            }
            if casts.is_empty() && escapes.is_empty() {
                break;
            }
            *rays += (casts.len() + escapes.len()) as u64;
            stopped.resize(escapes.len(), false);
            self.occluded_all(&escapes, &mut stopped);
            for (&i, &blocked) in escaping.iter().zip(&stopped) {
                let p = &mut paths[i];
                let light = if blocked {
                    Vec3::ZERO
                } else {
                    self.sky(p.ray.dir)
                };
                p.state = PathState::Ended(light);
            }
            hits.resize(casts.len(), None);
            self.cast_all(&casts, &mut hits);
            // The reflectance at every hit first, in a loop of its own: each is a texture
            // fetch that misses the cache, and there the misses overlap instead of waiting
            // one by one inside the paths' longer work.
            albedos.clear();
            albedos.extend(hits.iter().map(|h| {
                h.as_ref().map_or(Vec3::ZERO, |h| {
                    self.surface(h.mesh).albedo_at(h.triangle, h.u, h.v)
                })
            }));
            for ((&i, hit), &albedo) in casting.iter().zip(&hits).zip(&albedos) {
                let hit = hit.as_ref().map(|h| (h, albedo));
                self.advance(&mut paths[i], hit, &mut vertices, &mut shadows);
            }
        }
        // Every shadow ray of the batch together, now that the paths have ended.
        *rays += shadows.segments.len() as u64;
        let mut blocked = vec![false; shadows.segments.len()];
        self.occluded_all(&shadows.segments, &mut blocked);
        let mut bounced = vec![Vec3::ZERO; batch.len()];
        let mut backs = vec![0u32; batch.len()];
        // Paths are in their texel's sample order, so each texel sums them as one loop would.
        for p in &paths {
            let PathState::Ended(mut light) = p.state else {
                unreachable!("every path ends before its texel is summed");
            };
            let mut at = p.last;
            while let Some(v) = at {
                let v = &vertices[v];
                let e =
                    self.direct_sum(&v.direct, &shadows, &blocked) + light * std::f32::consts::PI;
                light = v.emission + v.albedo * e * std::f32::consts::FRAC_1_PI;
                at = v.before;
            }
            bounced[p.texel] += light;
            backs[p.texel] += p.back as u32;
        }
        (0..batch.len())
            .map(|k| {
                if backs[k] as f32 > INSIDE_SHARE * n as f32 {
                    return None;
                }
                let direct = self.direct_sum(&directs[k], &shadows, &blocked);
                Some((direct, bounced[k] * (std::f32::consts::PI / n as f32)))
            })
            .collect()
    }

    /// The closest hit of each segment: as one stream on a tree too large for the caches,
    /// else one by one, which is faster where the tree's nodes are at hand.
    fn cast_all(&self, segments: &[Segment], hits: &mut [Option<Hit>]) {
        if self.interleave {
            self.bvh.cast_stream(segments, hits);
        } else {
            for (s, h) in segments.iter().zip(hits) {
                *h = self.bvh.cast(&s.ray, s.t_min, s.t_max);
            }
        }
    }

    /// Whether something blocks each segment, as [`Tracer::cast_all`] goes.
    fn occluded_all(&self, segments: &[Segment], blocked: &mut [bool]) {
        if self.interleave {
            self.bvh.occluded_stream(segments, blocked);
        } else {
            for (s, b) in segments.iter().zip(blocked) {
                *b = self.bvh.occluded(&s.ray, s.t_min, s.t_max);
            }
        }
    }

    /// The surface of mesh `mesh`; a grey one for a mesh the scene gave none.
    fn surface(&self, mesh: u32) -> &Surface {
        const GREY: Surface = Surface {
            albedo: Vec3::splat(0.5),
            emission: Vec3::ZERO,
            texture: None,
            emission_texture: None,
        };
        self.surfaces.get(mesh as usize).unwrap_or(&GREY)
    }

    /// The sky's radiance from direction `dir`.
    fn sky(&self, dir: Vec3) -> Vec3 {
        let to_sun = self.lights.sun.map_or(Vec3::Y, |s| s.to_sun);
        self.lights
            .sky
            .map_or(Vec3::ZERO, |s| s.radiance(dir, to_sun))
    }

    /// Takes a path's cast ray to what it met (`hit`, with the reflectance there). A path
    /// that meets the back of a surface (its winding's back; glTF's front faces are
    /// counter-clockwise) is inside the geometry: no light, and `back` is set if that was
    /// its first ray. At a surface it gathers the emission, and unless it has bounced
    /// enough, the direct light (shadow rays for later) and its next ray. A path's last ray
    /// past the first, where nothing glows, brings only the sky's light, if the ray gets
    /// out: the any-hit query answers that, and costs less than the closest hit; under no
    /// sky (a night) it brings nothing, and no ray is cast.
    fn advance(
        &self,
        p: &mut Path,
        hit: Option<(&Hit, Vec3)>,
        vertices: &mut Vec<Vertex>,
        shadows: &mut Shadows,
    ) {
        let dir = p.ray.dir;
        let Some((hit, albedo)) = hit else {
            p.state = PathState::Ended(self.sky(dir));
            return;
        };
        let [a, b, c] = hit.corners;
        if (b - a).cross(c - a).dot(dir) > 0.0 {
            p.back |= p.depth == 0;
            p.state = PathState::Ended(Vec3::ZERO);
            return;
        }
        let surface = self.surface(hit.mesh);
        let emission = surface.emission_at(hit.triangle, hit.u, hit.v);
        if p.depth >= self.options.bounces || surface.albedo.max_element() <= 0.0 {
            p.state = PathState::Ended(emission);
            return;
        }
        let n = hit.normal;
        let point = p.ray.at(hit.t);
        let at = point + n * EPSILON;
        let direct = self.direct_rays(point, n * EPSILON, n, &mut p.rng, 1, shadows);
        let d = Frame::new(n).to_world(cosine_hemisphere(Vec2::new(
            p.rng.next_f32(),
            p.rng.next_f32(),
        )));
        vertices.push(Vertex {
            emission,
            albedo,
            direct,
            before: p.last,
        });
        p.last = Some(vertices.len() - 1);
        p.depth += 1;
        p.ray = Ray::new(at, d);
        p.state = if p.depth >= self.options.bounces && !self.glows {
            if self.lights.sky.is_none() {
                PathState::Ended(Vec3::ZERO)
            } else {
                PathState::Escapes
            }
        } else {
            PathState::Cast
        };
    }

    /// The shadow rays of the irradiance at surface point `p` (normal `n`) from the sun
    /// (over `sun_samples` points of its disc) and from the lamps, leaving from `p + lift`,
    /// onto `shadows`; [`Tracer::direct_sum`] adds their light once they are answered.
    fn direct_rays(
        &self,
        p: Vec3,
        lift: Vec3,
        n: Vec3,
        rng: &mut Pcg,
        sun_samples: u32,
        shadows: &mut Shadows,
    ) -> Direct {
        let first = shadows.segments.len();
        let origin = p + lift;
        let mut shadow = |d: Vec3, t_max: f32, gain: Gain| {
            shadows.segments.push(Segment {
                ray: Ray::new(origin, d),
                t_min: 0.0,
                t_max,
            });
            shadows.gains.push(gain);
        };
        if let (Some(sun), Some((frame, away))) = (&self.lights.sun, &self.sun_frame) {
            // Drawn even where the sun cannot reach, so that the path's later numbers (and so
            // the bake) do not depend on it.
            let turn = Vec2::new(rng.next_f32(), rng.next_f32());
            // A point that faces away from the whole disc has no sample with a positive
            // cosine: none is drawn.
            let drawn = if n.dot(sun.to_sun) < *away {
                0
            } else {
                sun_samples
            };
            for s in 0..drawn {
                let d = frame.to_world(disc_direction(r2(s, turn), sun.angular_radius));
                let cos = n.dot(d);
                if cos > 0.0 {
                    shadow(d, f32::INFINITY, Gain::Sun(cos));
                }
            }
        }
        for l in &self.lights.directional {
            let cos = n.dot(l.to_sun);
            if cos > 0.0 {
                shadow(l.to_sun, f32::INFINITY, Gain::Lamp(l.illuminance * cos));
            }
        }
        for l in &self.lights.points {
            let to = l.position - p;
            let d2 = to.length_squared();
            if d2 < 1e-8 {
                continue;
            }
            let d = to / d2.sqrt();
            let cos = n.dot(d);
            if cos <= 0.0 {
                continue;
            }
            let cone = match l.spot {
                Some((axis, inner, outer)) => {
                    let a = (-d).dot(axis).clamp(-1.0, 1.0).acos();
                    ((outer - a) / (outer - inner).max(1e-6)).clamp(0.0, 1.0)
                }
                None => 1.0,
            };
            if cone <= 0.0 {
                continue;
            }
            let gain = l.intensity * (cos * cone / d2);
            shadow(d, d2.sqrt() - 2.0 * EPSILON, Gain::Lamp(gain));
        }
        Direct {
            first,
            count: shadows.segments.len() - first,
            sun_samples,
        }
    }

    /// The irradiance of a point's shadow rays ([`Tracer::direct_rays`]), `blocked` holding
    /// each shadow ray's answer.
    fn direct_sum(&self, direct: &Direct, shadows: &Shadows, blocked: &[bool]) -> Vec3 {
        let range = direct.first..direct.first + direct.count;
        // The gains of the point's shadow rays that nothing blocks, in the order cast.
        let open = || {
            shadows.gains[range.clone()]
                .iter()
                .zip(&blocked[range.clone()])
                .filter_map(|(gain, blocked)| (!blocked).then_some(gain))
        };
        let mut e = Vec3::ZERO;
        if let Some(sun) = &self.lights.sun {
            let mut sum = 0.0;
            for gain in open() {
                if let Gain::Sun(cos) = gain {
                    sum += cos;
                }
            }
            e += sun.illuminance * (sum / direct.sun_samples as f32);
        }
        for gain in open() {
            if let Gain::Lamp(gain) = gain {
                e += *gain;
            }
        }
        e
    }
}

/// An orthonormal frame round a unit normal.
struct Frame {
    t: Vec3,
    b: Vec3,
    n: Vec3,
}

impl Frame {
    fn new(n: Vec3) -> Frame {
        let (t, b) = n.any_orthonormal_pair();
        Frame { t, b, n }
    }

    fn to_world(&self, v: Vec3) -> Vec3 {
        self.t * v.x + self.b * v.y + self.n * v.z
    }
}

/// A cosine-weighted direction about +Z for a point of the unit square (Malley's method).
fn cosine_hemisphere(u: Vec2) -> Vec3 {
    let r = u.x.sqrt();
    let (sin, cos) = turn_sin_cos(u.y);
    Vec3::new(r * cos, r * sin, (1.0 - u.x).max(0.0).sqrt())
}

/// A direction about +Z uniform over a disc of angular radius `radius`.
fn disc_direction(u: Vec2, radius: f32) -> Vec3 {
    let r = radius * u.x.sqrt();
    let (sin, cos) = turn_sin_cos(u.y);
    Vec3::new(r * cos, r * sin, 1.0).normalize()
}

/// `(sin 2πt, cos 2πt)` for `t` in `[0, 1]`, to a few units in the last place of an `f32`.
///
/// Every path vertex turns a sample by an angle, so this is on the bake's hottest path, where a
/// call of the maths library's `sincosf` costs more than a short polynomial inlined. Here the turn
/// is cut into quarters, and each quarter's angle is taken about its middle (`x` within ±π/4),
/// where the Taylor series of degree 9 (sine) and 8 (cosine) leave less than 3·10⁻⁸ out; then
/// `sin(x + π/4) = (sin x + cos x)/√2`, and so on. Plain arithmetic, so a bake is the same on every
/// machine.
fn turn_sin_cos(t: f32) -> (f32, f32) {
    let q = 4.0 * t.clamp(0.0, 1.0);
    let quarter = (q as u32).min(3);
    let x = (q - quarter as f32 - 0.5) * std::f32::consts::FRAC_PI_2;
    let x2 = x * x;
    let s = x * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0))));
    let c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0)));
    let h = std::f32::consts::FRAC_1_SQRT_2;
    // The angle within its quarter, x + π/4, in [0, π/2].
    let (sin, cos) = ((s + c) * h, (c - s) * h);
    match quarter {
        0 => (sin, cos),
        1 => (cos, -sin),
        2 => (-sin, -cos),
        _ => (-cos, sin),
    }
}

/// Point `i` of the R2 sequence (Roberts 2018), turned by `turn` (Cranley–Patterson).
fn r2(i: u32, turn: Vec2) -> Vec2 {
    const A1: f64 = 0.754_877_666_246_692_7;
    const A2: f64 = 0.569_840_290_998_053_3;
    let i = i as f64 + 1.0;
    Vec2::new(
        fract64(turn.x as f64 + i * A1) as f32,
        fract64(turn.y as f64 + i * A2) as f32,
    )
}

/// PCG32 (O'Neill 2014): a small, fast stream of random numbers, one per (seed, stream).
struct Pcg {
    state: u64,
    inc: u64,
}

impl Pcg {
    fn new(seed: u64, stream: u64) -> Pcg {
        let mut p = Pcg {
            state: 0,
            inc: (stream << 1) | 1,
        };
        p.next_u32();
        p.state = p.state.wrapping_add(seed);
        p.next_u32();
        p
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform in [0, 1).
    fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

/// Joint bilateral filter of `values` over the texels of `map`: each covered texel becomes
/// the weighted mean of the covered texels within `radius` on the same mesh, weighted by
/// distance in the atlas, by how alike their normals are and by how far one lies off the
/// other's plane — so light does not leak across a crease or between surfaces that meet.
pub fn denoise(map: &TexelMap, valid: &[bool], values: &[Vec3], radius: u32) -> Vec<Vec3> {
    if radius == 0 {
        return values.to_vec();
    }
    let (w, h) = (map.width as i64, map.height as i64);
    let r = radius as i64;
    let sigma_s = (radius as f32 / 2.0).max(0.5);
    // The spatial weight of each offset in the window, row by row.
    let side = 2 * r + 1;
    let spatial: Vec<f32> = (0..side * side)
        .map(|k| {
            let (dx, dy) = (k % side - r, k / side - r);
            (-((dx * dx + dy * dy) as f32) / (2.0 * sigma_s * sigma_s)).exp()
        })
        .collect();
    (0..map.texels.len())
        .into_par_iter()
        .map(|i| {
            let Some(c) = map.texels[i].as_ref().filter(|_| valid[i]) else {
                return values[i];
            };
            let (x, y) = (i as i64 % w, i as i64 / w);
            // The texel's size on the surface, from its neighbour's distance (or 1 cm).
            let mut sum = Vec3::ZERO;
            let mut total = 0.0;
            for dy in -r..=r {
                for dx in -r..=r {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    let j = (ny * w + nx) as usize;
                    let Some(t) = map.texels[j].as_ref().filter(|_| valid[j]) else {
                        continue;
                    };
                    if t.mesh != c.mesh {
                        continue;
                    }
                    let alike = c.normal.dot(t.normal);
                    if alike < 0.9 {
                        continue;
                    }
                    let off_plane = c.normal.dot(t.position - c.position).abs();
                    let apart = t.position.distance(c.position).max(1e-6);
                    if off_plane > 0.2 * apart + 0.01 {
                        continue;
                    }
                    let weight = spatial[((dy + r) * side + dx + r) as usize]
                        * ((alike - 0.9) / 0.1).powi(2);
                    sum += values[j] * weight;
                    total += weight;
                }
            }
            if total > 0.0 { sum / total } else { values[i] }
        })
        .collect()
}

/// Fills `rings` rings of texels round every chart — empty, or inside the geometry (not
/// `valid`) — with the mean of their lit (or already filled) neighbours, so bilinear and
/// bicubic filtering at a chart's edge read the chart's own light.
pub fn dilate(valid: &[bool], lightmap: &mut Lightmap, rings: u32) {
    let (w, h) = (lightmap.width as i64, lightmap.height as i64);
    let mut filled: Vec<bool> = valid.to_vec();
    for _ in 0..rings {
        let mut next = Vec::new();
        for i in 0..filled.len() {
            if filled[i] {
                continue;
            }
            let (x, y) = (i as i64 % w, i as i64 / w);
            let mut sum = Vec3::ZERO;
            let mut n = 0;
            for (dx, dy) in [
                (-1, 0),
                (1, 0),
                (0, -1),
                (0, 1),
                (-1, -1),
                (1, -1),
                (-1, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                if filled[j] {
                    sum += lightmap.texels[j];
                    n += 1;
                }
            }
            if n > 0 {
                next.push((i, sum / n as f32));
            }
        }
        if next.is_empty() {
            break;
        }
        for (i, v) in next {
            lightmap.texels[i] = v;
            filled[i] = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::mesh::Mesh;

    /// A 10 m square at height `y`, facing up, its UV1 spread over `uv` (left, right).
    fn square(y: f32, uv: (f32, f32)) -> Mesh {
        let corner = |x: f32, z: f32| Vec3::new(x, y, z);
        Mesh {
            positions: vec![
                corner(-5.0, -5.0),
                corner(5.0, -5.0),
                corner(5.0, 5.0),
                corner(-5.0, 5.0),
            ],
            normals: vec![Vec3::Y; 4],
            uv0: vec![],
            uv1: vec![
                Vec2::new(uv.0, 0.0),
                Vec2::new(uv.1, 0.0),
                Vec2::new(uv.1, 1.0),
                Vec2::new(uv.0, 1.0),
            ],
            indices: vec![0, 2, 1, 0, 3, 2],
        }
    }

    #[test]
    fn a_bake_casting_its_rays_as_streams_gives_the_light_of_one_ray_at_a_time() {
        // A floor under a roof half as large, seen from both sides (the roof's top is
        // lightmapped too): sun shadows with their penumbra, a lamp and a spot under the roof,
        // the sky past its edge, bounces between the two; then the roof's underside glowing,
        // so that every last vertex is found by the closest hit, not the any-hit query.
        let floor = square(0.0, (0.0, 0.5));
        let mut roof = square(3.0, (0.5, 1.0));
        for p in &mut roof.positions {
            p.x *= 0.5;
        }
        let mut underside = roof.clone();
        underside.uv1.clear();
        underside.positions.iter_mut().for_each(|p| p.y -= 0.01);
        underside.normals = vec![Vec3::NEG_Y; 4];
        for t in underside.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
        let meshes = [&floor, &roof, &underside];
        let bvh = Bvh::build(&meshes);
        let map = crate::lighting::texels::rasterize(&meshes, 48, 24);
        let lights = Lights {
            sun: Some(SunLight {
                to_sun: Vec3::new(0.6, 0.7, 0.2).normalize(),
                illuminance: Vec3::splat(100_000.0),
                angular_radius: super::super::sun::SUN_ANGULAR_RADIUS,
            }),
            sky: Some(Sky {
                model: super::super::sky::SkyModel::CieClear,
                zenith: Vec3::splat(3000.0),
            }),
            points: vec![
                PointLight {
                    position: Vec3::new(0.5, 2.5, 1.0),
                    intensity: Vec3::splat(800.0),
                    spot: None,
                },
                PointLight {
                    position: Vec3::new(-1.0, 2.5, -1.0),
                    intensity: Vec3::splat(2000.0),
                    spot: Some((Vec3::NEG_Y, 0.3, 0.6)),
                },
            ],
            directional: vec![SunLight {
                to_sun: Vec3::new(-0.3, 0.8, 0.5).normalize(),
                illuminance: Vec3::splat(2000.0),
                angular_radius: 0.0,
            }],
        };
        let options = BakeOptions {
            samples: 24,
            bounces: 3,
            sun_samples: 6,
            seed: 5,
            denoise_radius: 0,
            dilate: 0,
        };
        for glow in [Vec3::ZERO, Vec3::splat(0.5)] {
            let surfaces = [
                Surface::of(Vec3::splat(0.6)),
                Surface::of(Vec3::new(0.7, 0.4, 0.3)),
                Surface {
                    emission: glow,
                    ..Surface::of(Vec3::splat(0.5))
                },
            ];
            let bake = |interleave| {
                let progress = Progress::default();
                bake_with(
                    &bvh, &surfaces, &map, &lights, &options, &progress, interleave,
                )
                .expect("not cancelled")
            };
            let (streamed, streamed_stats) = bake(true);
            let (alone, alone_stats) = bake(false);
            assert!(streamed_stats.streams && !alone_stats.streams);
            let cost = |s: BakeStats| (s.rays, s.texels, s.inside);
            assert_eq!(cost(streamed_stats), cost(alone_stats), "glow {glow}");
            assert_eq!(streamed, alone, "glow {glow}");
            // A real bake: lit texels, shade under the roof, light from both lamps.
            let lux: Vec<f32> = streamed.texels.iter().map(|t| t.x).collect();
            let brightest = lux.iter().copied().fold(0.0, f32::max);
            let darkest = lux.iter().copied().fold(f32::INFINITY, f32::min);
            assert!(
                brightest > 50_000.0 && darkest < 0.2 * brightest,
                "{darkest}–{brightest}"
            );
            assert!(streamed_stats.rays > 40 * map.covered() as u64);
        }
    }

    #[test]
    fn a_texture_is_read_in_linear_light_to_within_a_step_of_its_bytes() {
        // Black and white columns, twice the largest side: each texel the baker reads is the
        // mean of one of each in linear light (0.5), not in sRGB (0.21).
        let w = 2 * ALBEDO_TEXELS;
        let img = image::RgbImage::from_fn(w, 2, |x, _| image::Rgb([255 * (x % 2) as u8; 3]));
        let read = LinearImage::from_srgb(&img);
        assert_eq!((read.width, read.height), (ALBEDO_TEXELS, 1));
        for x in [0, 1, ALBEDO_TEXELS - 1] {
            let c = read.texel(x, 0);
            assert!((c - Vec3::splat(0.5)).abs().max_element() < 0.003, "{c}");
        }
        // A linear colour comes back within half a step of its sRGB byte.
        for v in [0.0, 0.002, 0.05, 0.18, 0.5, 0.9, 1.0] {
            let back = LinearImage::from_linear(1, 1, &[Vec3::splat(v)])
                .texel(0, 0)
                .x;
            let step = crate::raster::srgb::srgb_to_linear(
                (crate::raster::srgb::linear_to_srgb(v) + 1.0 / 255.0).min(1.0),
            ) - v;
            assert!(
                (back - v).abs() <= step.max(1e-4),
                "{v} read back as {back}"
            );
        }
    }

    #[test]
    fn a_turn_s_sine_and_cosine_agree_with_the_maths_library() {
        let mut worst = 0.0f64;
        for k in 0..=100_000 {
            let t = k as f32 / 100_000.0;
            let (s, c) = turn_sin_cos(t);
            let a = std::f64::consts::TAU * t as f64;
            worst = worst
                .max((s as f64 - a.sin()).abs())
                .max((c as f64 - a.cos()).abs());
            assert!((s * s + c * c - 1.0).abs() < 1e-6, "t = {t}");
        }
        assert!(worst < 3e-7, "worst error {worst}");
        // The quarters meet where they should.
        assert!(turn_sin_cos(0.25).1.abs() < 1e-7);
        assert!((turn_sin_cos(0.5).1 + 1.0).abs() < 1e-7);
    }
}
