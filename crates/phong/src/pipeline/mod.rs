//! The pipeline of the chapter, stage by stage, one file each:
//!
//! ```text
//! scene objects ─▶ vertex ─▶ clip ─▶ setup ─▶ bins ─▶ raster ─▶ fragment ─▶ output
//!   meshes,        vertex     near/far  edges,   tiles   coverage,  Phong      depth test,
//!   textures       shader     guard     planes           depth      shader     8-bit colour
//! ```
//!
//! Data flows one way. The vertex stage runs over every vertex, and the
//! perspective divide once per vertex; clipping and triangle setup over
//! every triangle, in draw order; binning sorts the set-up triangles into
//! screen tiles; then each tile, independently and in parallel, is
//! rasterized (coverage and the depth test, so that each pixel keeps the
//! nearest fragment), the winning fragments' varyings are interpolated, and
//! each covered pixel is shaded once and written to the framebuffer.
//! Because every tile sees its triangles in draw order, the image does not
//! depend on the number of threads.
//!
//! The hot loops run many pixels at once (`crate::simd`), with AVX2 where
//! the CPU has it; the lighting model is one generic source
//! ([`crate::lighting`]) for every path, so the image does not depend on
//! the CPU either. docs/ARCHITECTURE.md says which path a draw call takes
//! ([`fragment::FragmentUniforms::path`]) and how the paths are held to
//! the same bytes.

pub mod attachments;
pub mod bins;
pub mod blend;
pub mod clip;
pub mod fragment;
pub mod limits;
pub mod multisample;
pub mod output;
pub mod raster;
pub mod rays;
pub mod setup;
pub mod shadow;
pub mod vertex;

use std::sync::Mutex;

#[cfg(not(target_arch = "wasm32"))]
use std::time::Instant;
#[cfg(target_arch = "wasm32")]
use web_time::Instant;

use rayon::prelude::*;

use crate::lighting::{Model, Terms};
use crate::options::Filter;
use crate::options::Shading;
use crate::scene::Scene;
use crate::simd::{fused, Isa};
use bins::Bins;
use clip::{ClipPlanes, Polygon};
use fragment::{FragmentUniforms, PixelRays};
use output::{to_rgb8, Framebuffer};
use raster::TileFragments;
use setup::{Draw, ProjectedVertex, Triangles, TILE};
use shadow::ShadowMaps;
use vertex::ClipVertex;

/// Choices the scene file does not make.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderOptions {
    /// Which of the Phong terms are summed (all by default).
    pub terms: Terms,
    /// How `s_tex0` is filtered where an object does not say (bilinear by
    /// default, as the format says).
    pub filter: Filter,
    /// Every object shaded this way, whatever the scene says (`--shading`).
    pub shading: Option<Shading>,
}

/// The renderer, holding the buffers that one frame fills so that the next
/// frame reuses their memory.
#[derive(Default)]
pub struct Renderer {
    /// The vertex stage's output, per object.
    pub(crate) clip_vertices: Vec<Vec<ClipVertex>>,
    /// The same after the perspective divide, per object.
    projected: Vec<Vec<ProjectedVertex>>,
    pub(crate) triangles: Triangles,
    pub(crate) bins: Bins,
    /// The blended draw calls' triangles ([`blend`]), binned apart from
    /// the opaque ones in `bins`.
    pub(crate) blend_bins: Bins,
    /// The first setup chunk of a blended draw call (they come last).
    pub(crate) first_blended_chunk: usize,
    /// The last frame's transmittance Π(1 − α) per pixel, where it drew
    /// blended surfaces (empty otherwise): a transparent background's alpha.
    transmittance: Vec<f32>,
    /// Per-tile buffers, one per task in flight, kept from frame to frame:
    /// fresh memory costs a page fault per 4 KiB, which at 1080p is
    /// milliseconds.
    tile_buffers: Mutex<Vec<Box<TileFragments>>>,
    /// Every tile through the general path, stage by stage (interpolation,
    /// then the fragment stage), never the fused pass: the same bytes,
    /// slower; for comparing the two, and for reading one stage's output.
    pub general_path_only: bool,
    /// How long the last frame's stages took.
    pub last_frame: FrameTimes,
    /// Each set-up triangle's mesh triangle kept ([`setup::Chunk::sources`]),
    /// for `explain`, which reads the frame's triangles and bins after it.
    pub(crate) record_sources: bool,
    /// The last frame's shadow maps, kept while the lights and casters
    /// stay the same (the camera may move).
    pub(crate) shadows: Option<ShadowMaps>,
    /// The shadow maps' own pass (its buffers kept for the next frame).
    shadow_pass: Option<Box<Renderer>>,
    /// What the last frame's geometry and bins were made from: kept while
    /// the next frame's is the same (only lights, materials, textures or
    /// terms changed).
    geometry_of: Option<GeometryKey>,
    /// How many frames so far kept the last frame's geometry.
    pub kept_geometry_frames: usize,
    /// The meshes' boxes, which the shadow maps' reach reads each frame.
    bounds: crate::mesh::KnownBounds,
}

/// What the vertex stage, clipping, setup and binning read. Under Phong
/// and flat shading none of them reads a light, a material or a texture,
/// so a frame that changes only those keeps them; under Gouraud the vertex
/// stage lights the vertices, so nothing is kept.
#[derive(Clone)]
struct GeometryKey {
    camera: crate::scene::Camera,
    size: (u32, u32, u32),
    shading: Option<Shading>,
    sources: bool,
    /// Each draw call's mesh (held weakly: a mesh changed in place is a
    /// new one), world matrix, options, and whether it is blended.
    objects: Vec<(std::sync::Weak<crate::Mesh>, glam::DMat4, crate::scene::ObjectOptions, bool)>,
}

impl GeometryKey {
    /// The key of a frame of `scene`; `None` where a Gouraud-shaded object
    /// makes the geometry depend on the lights.
    fn of(scene: &Scene, options: &RenderOptions, sources: bool) -> Option<GeometryKey> {
        let gouraud = |o: &crate::scene::Object| options.shading.unwrap_or(o.options.shading) == Shading::Gouraud;
        if scene.objects.iter().any(gouraud) {
            return None;
        }
        let o = &scene.output;
        Some(GeometryKey {
            camera: scene.camera,
            size: (o.width, o.height, o.samples),
            shading: options.shading,
            sources,
            objects: scene
                .objects
                .iter()
                .map(|ob| (std::sync::Arc::downgrade(&ob.mesh), ob.world, ob.options, ob.maps.opacity.is_some()))
                .collect(),
        })
    }

    fn matches(&self, other: &GeometryKey) -> bool {
        self.camera == other.camera
            && self.size == other.size
            && self.shading == other.shading
            && self.sources == other.sources
            && self.objects.len() == other.objects.len()
            && self.objects.iter().zip(&other.objects).all(|(a, b)| {
                std::sync::Weak::ptr_eq(&a.0, &b.0) && a.0.strong_count() > 0 && a.1 == b.1 && a.2 == b.2 && a.3 == b.3
            })
    }
}

/// Where a pass looks from: the image's camera, or a light's.
pub(crate) struct Viewpoint {
    pub view: glam::DMat4,
    pub proj: glam::DMat4,
    pub eye: glam::DVec3,
    pub width: u32,
    pub height: u32,
    pub samples: u32,
    /// A shadow map's pass: only the objects that cast shadows, both faces
    /// of every triangle, no per-vertex lighting.
    pub depth_only: bool,
}

impl Viewpoint {
    /// The scene's own camera and image.
    fn of(scene: &Scene) -> Viewpoint {
        let (width, height) = (scene.output.width, scene.output.height);
        Viewpoint {
            view: scene.camera.view_matrix(),
            proj: scene.camera.projection_matrix(width, height),
            eye: scene.camera.eye,
            width,
            height,
            samples: scene.output.samples,
            depth_only: false,
        }
    }
}

/// The wall-clock time of a frame's stages (`phong bench --phases`): where
/// to look first when a frame is slow.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimes {
    /// The shadow maps (zero where they were kept from the last frame, or
    /// no light casts shadows).
    pub shadows: std::time::Duration,
    /// Vertex stage, clipping, perspective divide and triangle setup.
    pub geometry: std::time::Duration,
    /// Sorting the set-up triangles into tiles.
    pub binning: std::time::Duration,
    /// Rasterization, depth test, interpolation, shading and output, tile
    /// by tile.
    pub tiles: std::time::Duration,
}

/// Renders `scene` into a new framebuffer with a fresh [`Renderer`].
pub fn render(scene: &Scene, options: &RenderOptions) -> Framebuffer {
    Renderer::default().render(scene, options)
}

/// Input triangles per setup task: small enough to spread over threads, and
/// small enough that their clipped output (at most 7 triangles each) fits a
/// chunk of [`Triangles`].
const SETUP_CHUNK: usize = 8192;

/// How many triangles ahead setup asks for a triangle's vertices.
const VERTEX_PREFETCH_AHEAD: usize = 8;

impl Renderer {
    /// Renders one frame of `scene` into a new framebuffer.
    pub fn render(&mut self, scene: &Scene, options: &RenderOptions) -> Framebuffer {
        let mut fb = Framebuffer::default();
        self.render_into(scene, options, &mut fb);
        fb
    }

    /// Renders one frame of `scene` into `fb`, reusing its memory (resized
    /// to the scene's output size): what an application that draws frame
    /// after frame, or `phong bench`, does.
    pub fn render_into(&mut self, scene: &Scene, options: &RenderOptions, fb: &mut Framebuffer) {
        let (width, height) = (scene.output.width, scene.output.height);
        let begin = Instant::now();
        self.update_shadows(scene);
        let start = Instant::now();
        // the last frame's geometry where only lights, materials,
        // textures or terms changed
        let key = GeometryKey::of(scene, options, self.record_sources);
        let kept = matches!((&key, &self.geometry_of), (Some(k), Some(last)) if k.matches(last));
        if kept {
            self.kept_geometry_frames += 1;
        } else {
            self.geometry(scene, options, self.record_sources);
        }
        let set_up = Instant::now();
        if !kept {
            self.bin(width, height);
            self.geometry_of = key;
        }
        let binned = Instant::now();
        self.tiles(scene, options, fb);
        self.last_frame = FrameTimes {
            shadows: start - begin,
            geometry: set_up - start,
            binning: binned - set_up,
            tiles: binned.elapsed(),
        };
    }

    /// Bins the frame's triangles: the opaque draw calls' into `bins`, the
    /// blended ones' into `blend_bins`.
    pub(crate) fn bin(&mut self, width: u32, height: u32) {
        let (opaque, blended) = (0..self.first_blended_chunk, self.first_blended_chunk..self.triangles.chunks.len());
        self.bins.reset(width, height);
        self.bins.insert_chunks(&self.triangles, opaque);
        self.blend_bins.reset(width, height);
        if !blended.is_empty() {
            self.blend_bins.insert_chunks(&self.triangles, blended);
        }
    }

    /// The shadow maps `scene` needs (none without shadowing lights), made
    /// unless the last frame's are still right.
    pub(crate) fn update_shadows(&mut self, scene: &Scene) {
        if !scene.lights.iter().any(|l| l.shadow.is_on()) {
            self.shadows = None;
            return;
        }
        if self.shadows.as_ref().is_some_and(|s| s.matches(scene)) {
            return;
        }
        let pass = self.shadow_pass.get_or_insert_with(Default::default);
        self.shadows = Some(shadow::render_maps(scene, pass, self.shadows.take()));
    }

    /// Vertex stage, clipping and triangle setup for every object, in draw
    /// order; with `sources`, each set-up triangle's index in its mesh is
    /// kept too ([`setup::Chunk::sources`]).
    pub(crate) fn geometry(&mut self, scene: &Scene, options: &RenderOptions, sources: bool) {
        self.geometry_from(scene, options, &Viewpoint::of(scene), sources);
    }

    /// [`Renderer::geometry`] seen from `from`.
    pub(crate) fn geometry_from(&mut self, scene: &Scene, options: &RenderOptions, from: &Viewpoint, sources: bool) {
        // (made anew: no longer a frame's that may be kept)
        self.geometry_of = None;
        let (width, height) = (from.width, from.height);
        let (view, proj) = (from.view, from.proj);
        // Guard band: window coordinates stay within ±MAX_COORD pixels.
        let gx = 2.0 * setup::MAX_COORD / width as f32 - 1.0;
        let gy = 2.0 * setup::MAX_COORD / height as f32 - 1.0;
        let planes = ClipPlanes::new(gx, gy);
        self.clip_vertices.resize_with(scene.objects.len(), Vec::new);
        self.projected.resize_with(scene.objects.len(), Vec::new);
        let shading = |o: &crate::scene::Object| options.shading.unwrap_or(o.options.shading);
        // a shadow map's pass reads no varying unless an alpha test reads
        // the texture coordinates (as in `shadow::render_maps`)
        let coverage_only = from.depth_only && alpha_masks(scene, options).is_none();
        let mut normal_matrices = Vec::with_capacity(scene.objects.len());
        let shadows = self.shadows.as_ref();
        for ((object, out), projected) in scene.objects.iter().zip(&mut self.clip_vertices).zip(&mut self.projected) {
            let uniforms = vertex::Uniforms::new(object.world, view, proj, from.eye);
            if from.depth_only && !object.options.casts_shadows {
                out.clear();
                projected.clear();
                normal_matrices.push((uniforms.normal_matrix, false));
                continue;
            }
            let gouraud = shading(object) == Shading::Gouraud && !from.depth_only;
            let model = gouraud.then(|| Model::new(&object.material, &scene.lights, options.terms));
            if coverage_only {
                vertex::run_positions(&uniforms, &object.mesh, out);
            } else {
                vertex::run_gouraud(&uniforms, model.as_ref(), shadows, &object.mesh, out);
            }
            setup::project_vertices(out, &planes, width, height, projected);
            normal_matrices.push((uniforms.normal_matrix, uniforms.world.determinant() < 0.0));
        }
        // (object, first triangle) of every setup task, in draw order
        let order = draw_order(scene, from);
        let tasks: Vec<(usize, usize)> = order
            .iter()
            .map(|&o| (o, &scene.objects[o]))
            .filter(|(_, ob)| !from.depth_only || ob.options.casts_shadows)
            .flat_map(|(o, ob)| (0..ob.mesh.triangles.len()).step_by(SETUP_CHUNK).map(move |start| (o, start)))
            .collect();
        self.first_blended_chunk = match from.depth_only {
            // (a shadow map's pass draws blended surfaces as opaque)
            true => tasks.len(),
            false => tasks.iter().position(|&(o, _)| scene.objects[o].maps.opacity.is_some()).unwrap_or(tasks.len()),
        };
        self.triangles.chunks.resize_with(tasks.len(), Default::default);
        let clip_vertices = &self.clip_vertices;
        let projected = &self.projected;
        let normal_matrices = &normal_matrices;
        self.triangles.chunks.par_iter_mut().zip(tasks).for_each(|(out, (o, start))| {
            out.clear();
            let object = &scene.objects[o];
            let mesh = &object.mesh;
            let cull = if from.depth_only { crate::options::Cull::None } else { object.options.cull };
            let colours = object.draws_colours() && !from.depth_only;
            let draw = Draw { call: o as u32, cull, multisample: from.samples > 1, colours, coverage_only };
            let flat = shading(object) == Shading::Flat && !from.depth_only;
            // A face's own normal needs corners of its own, so a mesh with
            // fewer vertices than triangles shares its corners between
            // faces: smooth (or nearly all smooth). Only other meshes are
            // looked at for faces with one normal. (Not under Gouraud, whose
            // v_normal is the vertex's diffuse light D: equal normals do not
            // make it equal where a point or spot light, or a shadow, is
            // nearer one corner than another.)
            let gouraud = shading(object) == Shading::Gouraud;
            let maybe_flat = mesh.positions.len() >= mesh.triangles.len() && !from.depth_only && !gouraud;
            let (verts, projected) = (&clip_vertices[o], &projected[o]);
            let mut poly = Polygon::default();
            let end = (start + SETUP_CHUNK).min(mesh.triangles.len());
            // the last triangle with three distinct corners: a copy of it
            // right after (degenerate ones between) has the same depth
            // everywhere and a later id, so it loses every GL_LESS tie in
            // either pass and is left out (a fan of one triangle's copies
            // would otherwise be rasterized copy by copy); `explain`
            // keeps them, to list every fragment that lost
            let mut last = [u32::MAX; 3];
            for (index, tri) in (start..).zip(&mesh.triangles[start..end]) {
                // the vertices of a triangle further on (in a large mesh's
                // order, mostly not in cache)
                if let Some(ahead) = mesh.triangles.get(index + VERTEX_PREFETCH_AHEAD) {
                    ahead.iter().filter_map(|&i| projected.get(i as usize)).for_each(crate::simd::prefetch);
                }
                if tri[0] != tri[1] && tri[1] != tri[2] && tri[0] != tri[2] {
                    if *tri == last && !sources {
                        continue;
                    }
                    last = *tri;
                }
                let p = tri.map(|i| &projected[i as usize]);
                let codes = p.map(|v| v.outcode);
                if codes[0] & codes[1] & codes[2] != 0 {
                    continue; // wholly outside one plane
                }
                // one normal over the face: flat shading's, or the one its
                // vertices share
                let face = if flat {
                    Some(face_normal(mesh, tri, normal_matrices[o], verts))
                } else if maybe_flat {
                    // (the mesh's normals, the same bit for bit, give the
                    // same world normals; they are denser in memory)
                    flat_in(mesh, tri).then(|| verts[tri[0] as usize].varyings.normal)
                } else {
                    None
                };
                if codes[0] | codes[1] | codes[2] == 0 {
                    // inside every plane: the common case, no clipping
                    setup::setup_projected(p, face, draw, width, height, out);
                } else {
                    // (a face normal replaces the corners' in setup)
                    let corners = tri.map(|i| verts[i as usize]);
                    if clip::clip_triangle(&corners, codes, &planes, &mut poly) {
                        setup::setup_polygon(poly.vertices(), face, draw, width, height, out);
                    }
                }
                if sources {
                    out.sources.resize(out.len(), index as u32);
                }
            }
            out.finish();
        });
    }

    /// One frame of `scene` as 8-bit RGBA with a transparent background
    /// (alpha from [`Renderer::coverage`], the colours of partly covered
    /// pixels without the clear colour's share: [`output::with_alpha`]).
    pub fn render_rgba(&mut self, scene: &Scene, options: &RenderOptions) -> Vec<u8> {
        let fb = self.render(scene, options);
        let mut alpha = self.coverage(scene, options);
        // over blended surfaces: 1 − (1 − a)·Π(1 − α), GL's
        // glBlendFuncSeparate(SRC_ALPHA, ONE_MINUS_SRC_ALPHA, ONE, ONE_MINUS_SRC_ALPHA)
        if self.transmittance.len() == alpha.len() {
            for (a, &t) in alpha.iter_mut().zip(&self.transmittance) {
                let covered = 1.0 - (1.0 - *a as f32 / 255.0) * t;
                *a = (covered * 255.0).round_ties_even().clamp(0.0, 255.0) as u8;
            }
        }
        output::with_alpha(&fb, &alpha, to_rgb8(self.background(scene)))
    }

    /// One frame's pixels: RGB, or with `rgba` [`Renderer::render_rgba`]'s.
    pub fn render_pixels(&mut self, scene: &Scene, options: &RenderOptions, rgba: bool) -> Vec<u8> {
        if rgba {
            self.render_rgba(scene, options)
        } else {
            self.render(scene, options).rgb
        }
    }

    /// The clear colour after the output transform.
    fn background(&self, scene: &Scene) -> glam::Vec3 {
        let t = &scene.output.transform;
        if t.is_identity() {
            scene.output.background
        } else {
            t.apply(scene.output.background)
        }
    }

    /// Rasterizes, shades and writes every tile, a row of tiles per task.
    fn tiles(&mut self, scene: &Scene, options: &RenderOptions, fb: &mut Framebuffer) {
        let (width, height) = (scene.output.width as usize, scene.output.height as usize);
        let rays = PixelRays::new(&scene.camera, scene.output.width, scene.output.height);
        let uniforms = fragment_uniforms(scene, options, rays, self.shadows.as_ref());
        let masks = alpha_masks(scene, options);
        let alpha_test = masks.as_deref().map(|masks| fragment::AlphaTest { masks });
        let triangles = &self.triangles;
        let bins = &self.bins;
        let samples = scene.output.samples;
        let isa = Isa::detect();
        // the chapter's case, interpolated and shaded in one pass
        let kernels = match samples == 1 && !self.general_path_only {
            true => fused::kernels(isa, &uniforms),
            false => None,
        };
        let kernels = kernels.as_deref();
        // where a fragment can fall inside a shadow map (elsewhere the fused
        // pass leaves the test out)
        let reach = match &self.shadows {
            Some(maps) if kernels.is_some() => {
                let v = Viewpoint::of(scene);
                maps.reach(scene, &mut self.bounds, v.proj * v.view, scene.output.width, scene.output.height)
            }
            _ => shadow::Reach(None),
        };
        // the fused pass writes every pixel, the clear colour included
        let clear = to_rgb8(self.background(scene));
        if kernels.is_some() {
            fb.resize(scene.output.width, scene.output.height);
        } else {
            fb.clear(scene.output.width, scene.output.height, clear);
        }
        // only point and spot lights need the fragments' w
        let want_w = fragment::needs_position(&scene.lights);
        // what a sample no triangle covers holds, for the resolve
        let background = self.background(scene).clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
        // blended draw calls, drawn over each tile's opaque ones
        let opacities = blend::opacities(scene, options);
        let blend =
            opacities.as_deref().map(|opacities| blend::Blend { isa, uniforms: &uniforms, triangles, opacities });
        let blend_bins = &self.blend_bins;
        let transmittance = Mutex::new(Vec::new());
        fb.par_for_each_tile(
            TILE,
            || TileState {
                fragments: self.take_tile_buffer(),
                scratch: bins::TileScratch::default(),
                sample_buffers: (samples > 1).then(|| multisample::SampleBuffers::new(samples)),
                layer: None,
                blend_scratch: bins::TileScratch::default(),
            },
            |state, tx, ty, mut rows| {
                let ids = bins.tile(tx, ty, &mut state.scratch);
                let (ox, oy) = (tx * TILE, ty * TILE);
                let target =
                    fragment::TileTarget { ox, oy, tile_w: TILE.min(width - ox), tile_h: TILE.min(height - oy) };
                let blended = match &blend {
                    Some(_) => blend_bins.tile(tx, ty, &mut state.blend_scratch),
                    None => bins::TileFaces::default(),
                };
                if let (Some(blend), false) = (&blend, blended.is_empty()) {
                    // the opaque draw calls through the general path, which
                    // keeps their depths (with multisampling, at the
                    // pixels' centres, over its resolved colours)
                    if let Some(buffers) = state.sample_buffers.as_mut() {
                        multisample::render_tile(
                            isa, &uniforms, triangles, ids, samples, target, background, want_w, alpha_test, buffers,
                            &mut rows,
                        );
                    } else {
                        if kernels.is_some() {
                            fused::clear_tile(target, clear, &mut rows);
                        }
                    }
                    let fragments = state.fragments.get();
                    fragments.clear();
                    fragments.want_w = want_w;
                    raster::rasterize_tested(isa, triangles, ids, (ox as i32, oy as i32), alpha_test, fragments);
                    if state.sample_buffers.is_none() {
                        raster::interpolate(isa, triangles, fragments);
                        fragment::shade_tile(isa, &uniforms, triangles, fragments, target, &mut rows);
                    }
                    let layer = state.layer.get_or_insert_with(blend::Layer::new);
                    let mut t = vec![1.0f32; TILE * TILE];
                    blend.tile(blended, fragments, target, &mut rows, layer, &mut t);
                    if let Ok(mut all) = transmittance.lock() {
                        all.push((ox, oy, target, t));
                    }
                    return;
                }
                if ids.is_empty() {
                    if kernels.is_some() {
                        fused::clear_tile(target, clear, &mut rows);
                    }
                    return; // otherwise already the clear colour
                }
                if let Some(buffers) = state.sample_buffers.as_mut() {
                    multisample::render_tile(
                        isa, &uniforms, triangles, ids, samples, target, background, want_w, alpha_test, buffers,
                        &mut rows,
                    );
                    return;
                }
                let fragments = state.fragments.get();
                fragments.clear();
                fragments.want_w = want_w;
                if let Some(kernels) = kernels {
                    raster::rasterize_tested(isa, triangles, ids, (ox as i32, oy as i32), alpha_test, fragments);
                    let in_reach = reach.meets(ox, oy, ox + target.tile_w, oy + target.tile_h);
                    fused::shade_tile(kernels, triangles, fragments, target, clear, &mut rows, in_reach);
                    return;
                }
                raster::rasterize_tested(isa, triangles, ids, (ox as i32, oy as i32), alpha_test, fragments);
                raster::interpolate(isa, triangles, fragments);
                fragment::shade_tile(isa, &uniforms, triangles, fragments, target, &mut rows);
            },
        );
        // the transmittance of the tiles that blended, as one image
        self.transmittance.clear();
        let tiles = transmittance.into_inner().unwrap_or_default();
        if !tiles.is_empty() {
            self.transmittance.resize(width * height, 1.0);
            for (ox, oy, target, t) in tiles {
                for y in 0..target.tile_h {
                    let row = (oy + y) * width + ox;
                    self.transmittance[row..row + target.tile_w]
                        .copy_from_slice(&t[y * TILE..y * TILE + target.tile_w]);
                }
            }
        }
    }

    /// The alpha of each pixel of the last frame rendered of `scene`: the
    /// share of its samples that some fragment covers (255 where every
    /// sample is covered, 0 where none is), for a transparent background.
    /// It reads the frame's set-up triangles and bins, so the frame must
    /// be the last one rendered (with `options`: alpha-masked fragments
    /// are tested with its texture filter).
    pub fn coverage(&self, scene: &Scene, options: &RenderOptions) -> Vec<u8> {
        let masks = alpha_masks(scene, options);
        let alpha_test = masks.as_deref().map(|masks| fragment::AlphaTest { masks });
        let (width, height) = (scene.output.width as usize, scene.output.height as usize);
        let samples = scene.output.samples.max(1);
        let s_count = multisample::sample_offsets(samples).len();
        let mut alpha = vec![0u8; width * height];
        let rows: Vec<(usize, &mut [u8])> = alpha.chunks_mut(width * TILE).enumerate().collect();
        rows.into_par_iter().for_each(|(ty, band)| {
            let mut scratch = bins::TileScratch::default();
            let mut depth = vec![1.0f32; s_count * TILE * TILE];
            let mut counts = vec![0u8; TILE * TILE];
            for tx in 0..self.bins.tiles_x {
                let (ox, oy) = (tx * TILE, ty * TILE);
                let target =
                    fragment::TileTarget { ox, oy, tile_w: TILE.min(width - ox), tile_h: TILE.min(height - oy) };
                let ids = self.bins.tile(tx, ty, &mut scratch);
                if ids.is_empty() {
                    continue;
                }
                multisample::covered_samples(
                    &self.triangles,
                    ids,
                    samples,
                    target,
                    alpha_test,
                    &mut depth,
                    &mut counts,
                );
                for y in 0..target.tile_h {
                    for x in 0..target.tile_w {
                        let n = counts[y * TILE + x] as usize;
                        band[y * width + ox + x] = ((n * 255 + s_count / 2) / s_count) as u8;
                    }
                }
            }
        });
        alpha
    }

    /// Drops the geometry kept from the last frame, so that the next frame
    /// runs the vertex stage, setup and binning anew (`phong bench`, whose
    /// frames are the same scene: each is timed whole, as GL draws it).
    pub fn forget_geometry(&mut self) {
        self.geometry_of = None;
    }

    /// Lets go of the shadow maps kept, so that the next frame makes them
    /// anew, into their buffers: what a frame whose light moved costs
    /// (`phong bench --fresh-shadows`).
    pub fn forget_shadow_maps(&mut self) {
        if let Some(maps) = &mut self.shadows {
            maps.expire();
        }
    }

    /// The shadow maps of the last frame (`None` where no light casts
    /// shadows).
    pub fn shadow_maps(&self) -> Option<&ShadowMaps> {
        self.shadows.as_ref()
    }

    fn take_tile_buffer(&self) -> PooledTileBuffer<'_> {
        let spare = self.tile_buffers.lock().ok().and_then(|mut pool| pool.pop());
        PooledTileBuffer(Some(spare.unwrap_or_else(TileFragments::new)), &self.tile_buffers)
    }
}

/// Each draw call's fragment uniforms for `scene` under `options`.
pub(crate) fn fragment_uniforms<'a>(
    scene: &'a Scene,
    options: &RenderOptions,
    rays: PixelRays,
    shadows: Option<&'a ShadowMaps>,
) -> Vec<FragmentUniforms<'a>> {
    scene
        .objects
        .iter()
        .map(|o| FragmentUniforms {
            material: &o.material,
            model: Model::new(&o.material, &scene.lights, options.terms),
            texture: o.texture.as_deref(),
            filter: o.options.filter.unwrap_or(options.filter),
            lights: &scene.lights,
            shading: options.shading.unwrap_or(o.options.shading),
            two_sided: o.options.two_sided,
            rays,
            output: scene.output.transform,
            specular_map: o.maps.specular.as_deref(),
            emissive_map: o.maps.emissive.as_deref(),
            normal_map: o.maps.normal.as_deref(),
            shadows,
            vertex_colours: o.draws_colours(),
        })
        .collect()
}

/// The order the draw calls are drawn in ([`blend::order`]); a shadow
/// map's pass, the scene's order.
fn draw_order(scene: &Scene, from: &Viewpoint) -> Vec<usize> {
    if from.depth_only {
        return (0..scene.objects.len()).collect();
    }
    blend::order(scene, from.view)
}

/// Each draw call's alpha mask and filter, or `None` where no object of
/// the scene has one (the frame then runs no alpha test).
pub(crate) fn alpha_masks<'a>(
    scene: &'a Scene,
    options: &RenderOptions,
) -> Option<Vec<Option<(&'a crate::texture::AlphaMask, crate::options::Filter)>>> {
    per_draw(scene, options, |o| o.maps.alpha.as_deref())
}

/// Each draw call's `map` (an alpha mask, an opacity) with the filter it
/// is read with, or `None` where no object of the scene has one.
pub(crate) fn per_draw<'a, T>(
    scene: &'a Scene,
    options: &RenderOptions,
    map: impl Fn(&'a crate::scene::Object) -> Option<&'a T>,
) -> Option<Vec<Option<(&'a T, crate::options::Filter)>>> {
    let all: Vec<_> =
        scene.objects.iter().map(|o| map(o).map(|m| (m, o.options.filter.unwrap_or(options.filter)))).collect();
    all.iter().any(Option::is_some).then_some(all)
}

/// What a thread keeps from one tile to the next.
struct TileState<'a> {
    fragments: PooledTileBuffer<'a>,
    /// Room for a tile's triangle ids where they are merged from several lists.
    scratch: bins::TileScratch,
    sample_buffers: Option<multisample::SampleBuffers>,
    /// The blended triangles' buffers, made where a tile has some.
    layer: Option<blend::Layer>,
    /// Room for a tile's blended triangle ids.
    blend_scratch: bins::TileScratch,
}

/// A tile buffer that goes back to the renderer's pool when dropped, for
/// the next frame.
struct PooledTileBuffer<'a>(Option<Box<TileFragments>>, &'a Mutex<Vec<Box<TileFragments>>>);

impl PooledTileBuffer<'_> {
    fn get(&mut self) -> &mut TileFragments {
        self.0.get_or_insert_with(TileFragments::new)
    }
}

impl Drop for PooledTileBuffer<'_> {
    fn drop(&mut self) {
        if let (Some(buffer), Ok(mut pool)) = (self.0.take(), self.1.lock()) {
            pool.push(buffer);
        }
    }
}

/// Whether the mesh's normals at the triangle's three vertices are the
/// same, bit for bit.
#[inline]
fn flat_in(mesh: &crate::Mesh, tri: &[u32; 3]) -> bool {
    let bits = |i: u32| mesh.normals.get(i as usize).map(|n| n.to_array().map(f32::to_bits));
    let n = bits(tri[0]);
    n.is_some() && n == bits(tri[1]) && n == bits(tri[2])
}

/// Flat shading's one normal for triangle `tri`: the world-space face
/// normal, the cross product of two edges taken through the normal matrix
/// (for a linear map M, Ma × Mb = det(M) M⁻ᵀ (a × b)), turned to the side
/// its vertex normals face so that the mesh's winding does not matter.
/// Where one of them has no direction (NaN: see the vertex stage), the
/// face has none either: 0, unlit, as Phong shading leaves it.
fn face_normal(
    mesh: &crate::Mesh,
    tri: &[u32; 3],
    (normal_matrix, flips): (glam::Mat3, bool),
    verts: &[ClipVertex],
) -> glam::Vec3 {
    let [a, b, c] = tri.map(|i| mesh.positions[i as usize]);
    let n = normal_matrix * (b - a).cross(c - a);
    let n = if flips { -n } else { n };
    let smooth: glam::Vec3 = tri.iter().map(|&i| verts[i as usize].varyings.normal).sum();
    if smooth.is_nan() {
        return glam::Vec3::ZERO;
    }
    let n = if n.dot(smooth) < 0.0 { -n } else { n };
    n.normalize_or_zero()
}
