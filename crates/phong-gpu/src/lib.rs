//! The chapter's shaders on a GPU: phong's wgpu backend.
//!
//! The same scene renders here as on the CPU (`phong::render`), through the
//! GPU's own pipeline: the meshes and textures go to the GPU once, each
//! frame sets the uniforms, draws every object into an RGBA8 texture with a
//! 32-bit depth buffer (GL_LESS, cleared to 1), copies it to a buffer
//! (rows padded to 256 bytes) and reads it back. The shaders are
//! `chapter.wgsl`, the chapter's GLSL written in WGSL (docs/GPU.md puts
//! them side by side).
//!
//! What it draws is the chapter's model: directional lights (any number),
//! the four terms and `--terms`, m_d from a bilinear, repeating texture or
//! the material, Phong shading. Anything else a scene asks for is refused
//! with a one-line error naming it ([`unsupported`]), never drawn
//! differently.

use std::collections::HashMap;
use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use phong::lighting::{LightKind, ShadowMode, SpecularModel};
use phong::options::{ColourSpace, Cull, Filter, Shading, ToneMap};
use phong::pipeline::shadow::LightMap;
use phong::{Framebuffer, Mesh, RenderOptions, Scene};
use wgpu::util::DeviceExt;

/// Why the GPU backend cannot render.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter: no GPU, and no software Vulkan or GL either.
    #[error("no GPU adapter found ({tried} tried); use --backend cpu")]
    NoAdapter {
        /// The backends asked for.
        tried: String,
    },
    /// The adapter refused a device.
    #[error("the GPU adapter {adapter} gave no device: {message}; use --backend cpu")]
    NoDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        message: String,
    },
    /// The scene asks for what this backend does not draw.
    #[error("{0} is not supported by --backend gpu yet: expected the chapter's model (use --backend cpu)")]
    Unsupported(String),
    /// The frame could not be read back.
    #[error("the GPU frame could not be read back: {0}")]
    Readback(String),
}

/// One vertex as the vertex shader reads it: `position`, `normal`, `texCoord`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    tex_coord: [f32; 2],
    colour: [f32; 3],
}

/// The shader's `Object` block (chapter.wgsl), laid out as WGSL lays it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ObjectBlock {
    world_mat: [f32; 16],
    view_mat: [f32; 16],
    proj_mat: [f32; 16],
    normal_mat: [[f32; 4]; 3],
    eye_pos: [f32; 3],
    mat_sh: f32,
    mat_diff: [f32; 3],
    use_texture: u32,
    mat_spec: [f32; 3],
    terms: u32,
    mat_ambi: [f32; 3],
    light_count: u32,
    mat_emit: [f32; 3],
    extensions: u32,
    exposure: f32,
    tone_map: u32,
    srgb: u32,
    _pad: u32,
    alpha_factor: f32,
    alpha_cutoff: f32,
    _pad2: [f32; 2],
}

/// The shader's `Light`: each vec3 takes 16 bytes.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct LightBlock {
    light_dir: [f32; 3],
    kind: u32,
    src_diff: [f32; 3],
    cos_inner: f32,
    src_spec: [f32; 3],
    cos_outer: f32,
    src_ambi: [f32; 4],
    position: [f32; 4],
    attenuation: [f32; 4],
    shadow: [u32; 4],
    shadow_bias: [f32; 4],
}

/// The shader's `ShadowFace`: one light camera of a shadow map.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct FaceBlock {
    view_proj: [f32; 16],
    origin: [f32; 3],
    orthographic: u32,
    axis: [f32; 3],
    near: f32,
    far: f32,
    texel: f32,
    _pad: [f32; 2],
}

/// A mesh on the GPU.
struct GpuMesh {
    /// Keeps the pointer the cache is keyed by alive.
    _mesh: Arc<Mesh>,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
}

/// A texture on the GPU.
struct GpuTexture {
    _texture: Arc<phong::texture::Texture>,
    view: wgpu::TextureView,
}

/// What one object's draw call binds, kept from frame to frame: its
/// uniform block, written each frame, and its bind group, made again only
/// when what it binds changes.
struct Binding {
    uniforms: wgpu::Buffer,
    group: wgpu::BindGroup,
    key: BindKey,
}

/// What a frame's shadow maps depend on: the lights, and each caster's
/// mesh (its address; the `Gpu` holds every mesh it has drawn, so an
/// address is never another mesh's) and world matrix.
type ShadowKey = (Vec<phong::Light>, Vec<(usize, glam::DMat4)>);

fn shadow_key(scene: &Scene) -> ShadowKey {
    let casters = scene.objects.iter().filter(|o| o.options.casts_shadows);
    (scene.lights.clone(), casters.map(|o| (Arc::as_ptr(&o.mesh) as usize, o.world)).collect())
}

/// A pipeline's culling, samples a pixel, whether it is Gouraud's, and its
/// FEATURES ([`features`]).
type PipelineKey = (Cull, u32, bool, u32);

/// What a bind group binds: the textures' cache keys (diffuse, specular,
/// emissive, normal, alpha; `None` for the blank one), the sampler, and the
/// storage buffers' generation.
type BindKey = ([Option<TextureKey>; 5], Filter, u64);

/// A texture's cache key: its address, whether it is read as sRGB, and
/// whether it has its mip levels.
type TextureKey = (usize, bool, bool);

/// The shadow maps' depth buffers: one layer a face, each map in its
/// layer's top-left `size` × `size` texels.
struct ShadowTarget {
    texture: wgpu::Texture,
    group: wgpu::BindGroup,
    size: u32,
    layers: u32,
}

/// Where the frame is drawn, for one image size and sample count.
struct Target {
    size: (u32, u32, u32),
    /// The single-sampled image (the multisampled one resolves into it).
    colour: wgpu::Texture,
    /// The multisampled colour, with more than one sample.
    samples: Option<wgpu::TextureView>,
    depth: wgpu::TextureView,
    readback: wgpu::Buffer,
    padded_row: u32,
}

/// The GPU, its pipeline, and what a scene has uploaded.
pub struct Gpu {
    device: wgpu::Device,
    queue: wgpu::Queue,
    module: wgpu::ShaderModule,
    layout: wgpu::BindGroupLayout,
    /// The frame pass's: the object's group, then the shadow maps'.
    pipeline_layout: wgpu::PipelineLayout,
    /// The shadow maps' group (the frame pass binds it, the shadow
    /// passes draw into its texture).
    shadow_layout: wgpu::BindGroupLayout,
    /// The shadow passes' pipelines, with the alpha test and without
    /// (made the first time a light casts shadows), whose layout has the
    /// object's group alone.
    shadow_pipelines: HashMap<bool, wgpu::RenderPipeline>,
    shadow_pipeline_layout: wgpu::PipelineLayout,
    /// The chapter's pipeline, one per face culling, sample count and
    /// shading (Gouraud has its own entry points).
    pipelines: HashMap<PipelineKey, wgpu::RenderPipeline>,
    /// The sample counts the adapter can draw RGBA8 and depth with.
    sample_counts: Vec<u32>,
    /// GL_LINEAR, GL_NEAREST and GL_LINEAR_MIPMAP_LINEAR, with GL_REPEAT.
    bilinear: wgpu::Sampler,
    nearest: wgpu::Sampler,
    trilinear: wgpu::Sampler,
    /// A 1×1 texture bound where an object has none (`useTexture` = 0).
    blank: wgpu::TextureView,
    /// Keyed by the mesh's address (each entry holds its `Arc`, so the
    /// address stays its own).
    meshes: HashMap<usize, GpuMesh>,
    /// Keyed by the texture's address, whether it is read as sRGB, and
    /// whether it has its mip levels (trilinear filtering).
    textures: HashMap<TextureKey, GpuTexture>,
    /// The lights' and the shadow cameras' storage buffers, each with the
    /// bytes it has room for.
    lights: (wgpu::Buffer, u64),
    faces: (wgpu::Buffer, u64),
    /// Counted up each time a storage buffer is made larger (the bind
    /// groups that bind them are made again).
    generation: u64,
    /// The shadow maps' depth texture, its group, and its size and layers.
    shadow: ShadowTarget,
    /// The largest texture side the adapter takes.
    max_texture: u32,
    /// What the shadow maps in `shadow` were drawn for ([`shadow_key`]).
    shadow_maps_of: Option<ShadowKey>,
    /// How many frames have drawn shadow maps, in all.
    shadow_map_frames: usize,
    /// Each object's binding, by its index in the scene.
    bindings: Vec<Binding>,
    /// How many bind groups have been made, in all.
    bind_groups_made: usize,
    target: Option<Target>,
    adapter: String,
    /// Two timestamps around the draw pass, and where they are resolved
    /// and read back: where the adapter has timestamp queries.
    timestamps: Option<(wgpu::QuerySet, wgpu::Buffer, wgpu::Buffer)>,
    /// The last frame's shadow and draw passes on the GPU, in ms
    /// (timestamp queries).
    pub last_gpu_ms: Option<f64>,
}

const COLOUR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

impl Gpu {
    /// The first adapter wgpu finds (a GPU, else a software one such as
    /// lavapipe), with the chapter's pipeline built. `PHONG_GPU=none` makes
    /// it find none (for tests of the error).
    pub fn new() -> Result<Gpu, GpuError> {
        let backends = wgpu::Backends::VULKAN | wgpu::Backends::GL | wgpu::Backends::METAL | wgpu::Backends::DX12;
        let tried = if cfg!(target_os = "macos") { "Metal" } else { "Vulkan, GL" }.to_string();
        if std::env::var("PHONG_GPU").is_ok_and(|v| v == "none") {
            return Err(GpuError::NoAdapter { tried });
        }
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor {
            backends,
            flags: wgpu::InstanceFlags::empty(),
            ..wgpu::InstanceDescriptor::new_without_display_handle()
        });
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|_| GpuError::NoAdapter { tried })?;
        let info = adapter.get_info();
        let name = format!("{} ({:?})", info.name, info.backend);
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("phong"),
            required_limits: adapter.limits(),
            required_features: if timestamps { wgpu::Features::TIMESTAMP_QUERY } else { wgpu::Features::empty() },
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoDevice { adapter: name.clone(), message: e.to_string() })?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("chapter.wgsl"),
            source: wgpu::ShaderSource::Wgsl(include_str!("chapter.wgsl").into()),
        });
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
            ty,
            count: None,
        };
        let buffer = |ty| wgpu::BindingType::Buffer { ty, has_dynamic_offset: false, min_binding_size: None };
        let texture2d = wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("object"),
            entries: &[
                entry(0, buffer(wgpu::BufferBindingType::Uniform)),
                entry(1, buffer(wgpu::BufferBindingType::Storage { read_only: true })),
                entry(2, texture2d),
                entry(3, wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering)),
                entry(4, texture2d),
                entry(5, texture2d),
                entry(6, texture2d),
                entry(7, texture2d),
                entry(8, buffer(wgpu::BufferBindingType::Storage { read_only: true })),
            ],
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow maps"),
            entries: &[entry(
                0,
                wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Depth,
                    view_dimension: wgpu::TextureViewDimension::D2Array,
                    multisampled: false,
                },
            )],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("chapter"),
            bind_group_layouts: &[Some(&layout), Some(&shadow_layout)],
            immediate_size: 0,
        });
        let shadow_pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow pass"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let (colour, depth) =
            (adapter.get_texture_format_features(COLOUR_FORMAT), adapter.get_texture_format_features(DEPTH_FORMAT));
        let sample_counts = [1, 2, 4, 8, 16]
            .into_iter()
            .filter(|&n| colour.flags.sample_count_supported(n) && depth.flags.sample_count_supported(n))
            .collect();
        // GL_LINEAR with GL_REPEAT, one level: the chapter's sampler
        let sampler = |filter, mipmap_filter| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("s_tex0"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::Repeat,
                mag_filter: filter,
                min_filter: filter,
                mipmap_filter,
                ..Default::default()
            })
        };
        let (linear, nearest) = (wgpu::FilterMode::Linear, wgpu::FilterMode::Nearest);
        let bilinear = sampler(linear, wgpu::MipmapFilterMode::Nearest);
        let trilinear = sampler(linear, wgpu::MipmapFilterMode::Linear);
        let nearest = sampler(nearest, wgpu::MipmapFilterMode::Nearest);
        let blank = upload_texture(&device, &queue, &[(1, 1, &[[255, 255, 255]])], false);
        let timestamps = timestamps.then(|| {
            let set = device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("draw pass"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            });
            let buffer = |usage| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("timestamps"),
                    size: 16,
                    usage,
                    mapped_at_creation: false,
                })
            };
            (
                set,
                buffer(wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
                buffer(wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ),
            )
        });
        let storage = |label| (storage_buffer(&device, label, 256), 256);
        let (lights, faces) = (storage("lights"), storage("shadow cameras"));
        let shadow = shadow_target(&device, &shadow_layout, 1, 1);
        let max_texture = device.limits().max_texture_dimension_2d;
        Ok(Gpu {
            device,
            queue,
            module,
            layout,
            pipeline_layout,
            shadow_layout,
            shadow_pipelines: HashMap::new(),
            shadow_pipeline_layout,
            pipelines: HashMap::new(),
            sample_counts,
            bilinear,
            nearest,
            trilinear,
            blank,
            meshes: HashMap::new(),
            textures: HashMap::new(),
            lights,
            faces,
            generation: 0,
            shadow,
            max_texture,
            shadow_maps_of: None,
            shadow_map_frames: 0,
            bindings: Vec::new(),
            bind_groups_made: 0,
            target: None,
            adapter: name,
            timestamps,
            last_gpu_ms: None,
        })
    }

    /// The chapter's pipeline culling `cull`, drawing `samples` samples a
    /// pixel, Gouraud's or not, compiled with `features` (chapter.wgsl's
    /// FEATURES): made the first time it is asked for.
    fn pipeline(&mut self, key: PipelineKey) -> &wgpu::RenderPipeline {
        let (device, module, layout) = (&self.device, &self.module, &self.pipeline_layout);
        let (cull, samples, gouraud, features) = key;
        let (vs, fs) = if gouraud { ("vs_gouraud", "fs_gouraud") } else { ("vs_main", "fs_main") };
        self.pipelines.entry(key).or_insert_with(|| {
            let constants = [("FEATURES", features as f64)];
            let compilation_options = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
            let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("chapter"),
                layout: Some(layout),
                vertex: wgpu::VertexState {
                    module,
                    entry_point: Some(vs),
                    compilation_options: compilation_options.clone(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: std::mem::size_of::<Vertex>() as u64,
                        step_mode: wgpu::VertexStepMode::Vertex,
                        attributes: &attributes,
                    })],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // counter-clockwise on screen is the front, as in GL:
                    // clockwise in the frame, which is drawn upside down
                    front_face: wgpu::FrontFace::Cw,
                    cull_mode: match cull {
                        Cull::None => None,
                        Cull::Back => Some(wgpu::Face::Back),
                        Cull::Front => Some(wgpu::Face::Front),
                    },
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState { count: samples, ..Default::default() },
                fragment: Some(wgpu::FragmentState {
                    module,
                    entry_point: Some(fs),
                    compilation_options,
                    targets: &[Some(wgpu::ColorTargetState {
                        format: COLOUR_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }

    /// The samples a pixel this adapter draws where `asked` are asked for:
    /// the fewest it has of at least `asked`, as GL's multisampled
    /// renderbuffers give (llvmpipe gives 4 for 2); `None` above its most.
    pub fn samples_for(&self, asked: u32) -> Option<u32> {
        self.sample_counts.iter().copied().find(|&n| n >= asked.max(1))
    }

    /// Draws the shadow maps anew next frame (what a frame whose light
    /// moved costs: `phong bench --fresh-shadows`).
    pub fn forget_shadow_maps(&mut self) {
        self.shadow_maps_of = None;
    }

    /// How many frames so far have drawn their shadow maps (the others
    /// had none, or kept the last frame's).
    pub fn shadow_map_frames(&self) -> usize {
        self.shadow_map_frames
    }

    /// How many meshes and textures are on the GPU.
    pub fn uploaded(&self) -> (usize, usize) {
        (self.meshes.len(), self.textures.len())
    }

    /// How many bind groups the frames so far have made: one per object,
    /// and one more each time what an object binds changes (a texture, the
    /// filter, more lights than before).
    pub fn bind_groups_made(&self) -> usize {
        self.bind_groups_made
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter(&self) -> &str {
        &self.adapter
    }

    /// One frame of `scene`: submitted, finished and read back. Meshes and
    /// textures already uploaded (by an earlier frame of the same scene)
    /// are not uploaded again.
    pub fn render(&mut self, scene: &Scene, options: &RenderOptions) -> Result<Framebuffer, GpuError> {
        Ok(self.draw(scene, options, false)?.0)
    }

    /// One frame of `scene` as 8-bit RGBA with a transparent background,
    /// as the CPU's `Renderer::render_rgba`: alpha is the share of each
    /// pixel's samples some fragment covers (every fragment writes alpha 1
    /// over a clear alpha of 0, and the resolve averages the samples), and
    /// a partly covered pixel's colour loses the clear colour's share
    /// (`phong::pipeline::output::with_alpha`).
    pub fn render_rgba(&mut self, scene: &Scene, options: &RenderOptions) -> Result<Vec<u8>, GpuError> {
        let (fb, alpha) = self.draw(scene, options, true)?;
        let background = scene.output.transform.apply(scene.output.background);
        Ok(phong::pipeline::output::with_alpha(&fb, &alpha, phong::colour::to_rgb8(background)))
    }

    /// The frame, and its alpha where `want_alpha`.
    fn draw(
        &mut self,
        scene: &Scene,
        options: &RenderOptions,
        want_alpha: bool,
    ) -> Result<(Framebuffer, Vec<u8>), GpuError> {
        let (w, h) = (scene.output.width, scene.output.height);
        let asked = scene.output.samples.max(1);
        let Some(samples) = self.samples_for(asked) else {
            return Err(GpuError::Unsupported(format!(
                "samples = {asked} on this adapter (it draws {:?})",
                self.sample_counts
            )));
        };
        self.upload(scene, options, scene.output.transform.colour == ColourSpace::Srgb);
        let shading = |o: &phong::scene::Object| options.shading.unwrap_or(o.options.shading);
        let shadows = scene.lights.iter().any(|l| l.shadow.mode != ShadowMode::None);
        let pipeline_key = |o: &phong::scene::Object| {
            (o.options.cull, samples, shading(o) == Shading::Gouraud, features(o, scene, shading(o)))
        };
        for o in &scene.objects {
            self.pipeline(pipeline_key(o));
        }
        if self.target.as_ref().is_none_or(|t| t.size != (w, h, samples)) {
            self.target = Some(make_target(&self.device, w, h, samples));
        }
        let target = self.target.as_ref().expect("made above");
        let view = scene.camera.view_matrix();
        let proj = scene.camera.projection_matrix(w as f64 / h as f64);
        // the shadow maps' cameras; each face a layer, in slot order
        let plan = if shadows { phong::pipeline::shadow::plan(scene) } else { Vec::new() };
        let mut first_face = HashMap::new();
        let mut faces = Vec::new();
        for map in &plan {
            if map.size > self.max_texture {
                return Err(GpuError::Unsupported(format!(
                    "light {}: shadow resolution {} on this adapter (its textures are at most {})",
                    map.light, map.size, self.max_texture
                )));
            }
            first_face.insert(map.light, faces.len() as u32);
            faces.extend(map.faces.iter().map(|f| FaceBlock {
                view_proj: f.view_proj.to_cols_array(),
                origin: f.origin.to_array(),
                orthographic: f.orthographic as u32,
                axis: f.axis.to_array(),
                near: f.near,
                far: f.far,
                texel: f.texel,
                _pad: [0.0; 2],
            }));
        }
        let map_of = |i: usize| plan.iter().find(|m| m.light == i);
        let mut lights: Vec<LightBlock> = scene
            .lights
            .iter()
            .enumerate()
            .map(|(i, l)| LightBlock {
                light_dir: l.direction.to_array(),
                kind: match l.kind {
                    LightKind::Directional => 0,
                    LightKind::Point => 1,
                    LightKind::Spot => 2,
                },
                src_diff: l.diffuse.to_array(),
                cos_inner: l.cos_inner,
                src_spec: l.specular.to_array(),
                cos_outer: l.cos_outer,
                src_ambi: l.ambient.extend(0.0).to_array(),
                position: l.position.extend(0.0).to_array(),
                attenuation: l.attenuation.extend(0.0).to_array(),
                shadow: map_of(i).map_or([0; 4], |m: &LightMap| {
                    [first_face[&i] + 1, m.faces.len() as u32, m.size, (m.mode == ShadowMode::Pcf) as u32]
                }),
                shadow_bias: map_of(i).map_or([0.0; 4], |m| [m.bias[0], m.bias[1], 0.0, 0.0]),
            })
            .collect();
        if lights.is_empty() {
            lights.push(LightBlock::zeroed()); // a storage buffer is never empty
        }
        if faces.is_empty() {
            faces.push(FaceBlock::zeroed());
        }
        let (device, queue) = (&self.device, &self.queue);
        for (buffer, label, data) in [
            (&mut self.lights, "lights", bytemuck::cast_slice::<_, u8>(&lights)),
            (&mut self.faces, "shadow cameras", bytemuck::cast_slice(&faces)),
        ] {
            if data.len() as u64 > buffer.1 {
                *buffer = (storage_buffer(device, label, data.len() as u64), data.len() as u64);
                self.generation += 1;
            }
            queue.write_buffer(&buffer.0, 0, data);
        }
        let layers = plan.iter().map(|m| m.faces.len() as u32).sum::<u32>();
        let side = plan.iter().map(|m| m.size).max().unwrap_or(1);
        if layers > self.shadow.layers || side > self.shadow.size {
            let (side, layers) = (side.max(self.shadow.size), layers.max(self.shadow.layers));
            self.shadow = shadow_target(&self.device, &self.shadow_layout, side, layers);
            self.shadow_maps_of = None; // (a new texture holds no maps)
        }
        for o in scene.objects.iter().filter(|o| !plan.is_empty() && o.options.casts_shadows) {
            let (device, module, layout) = (&self.device, &self.module, &self.shadow_pipeline_layout);
            let alpha = o.maps.alpha.is_some();
            self.shadow_pipelines.entry(alpha).or_insert_with(|| shadow_pipeline(device, module, layout, alpha));
        }
        let t = options.terms;
        let terms = t.diffuse as u32 | (t.specular as u32) << 1 | (t.ambient as u32) << 2 | (t.emissive as u32) << 3;
        let transform = scene.output.transform;
        let srgb = transform.colour == ColourSpace::Srgb;
        let mut draws = Vec::new();
        for (i, o) in scene.objects.iter().enumerate() {
            // the vertex stage's uniforms, made as the CPU backend makes them
            let u = phong::pipeline::vertex::Uniforms::new(o.world, view, proj, scene.camera.eye);
            let n = u.normal_matrix;
            let m = &o.material;
            let texture = o.texture.as_ref().filter(|_| o.mesh.has_texcoords());
            let mut maps = o.maps.clone();
            if !o.mesh.has_texcoords() {
                maps = Default::default(); // (as the CPU: maps need coordinates)
            }
            // the mask's texture needs coordinates; its factor does not
            let alpha_texture = o.maps.alpha.as_ref().and_then(|m| m.alpha.clone()).filter(|_| o.mesh.has_texcoords());
            let block = ObjectBlock {
                world_mat: u.world.to_cols_array(),
                view_mat: view.as_mat4().to_cols_array(),
                proj_mat: proj.as_mat4().to_cols_array(),
                normal_mat: [
                    n.x_axis.extend(0.0).to_array(),
                    n.y_axis.extend(0.0).to_array(),
                    n.z_axis.extend(0.0).to_array(),
                ],
                eye_pos: u.eye.to_array(),
                mat_sh: m.shininess,
                mat_diff: m.diffuse.to_array(),
                use_texture: texture.is_some() as u32,
                mat_spec: m.specular.to_array(),
                terms,
                mat_ambi: m.ambient.to_array(),
                light_count: scene.lights.len() as u32,
                mat_emit: m.emissive.to_array(),
                extensions: (m.specular_model == SpecularModel::BlinnPhong) as u32
                    | (m.gate_specular as u32) << 1
                    | (o.options.two_sided as u32) << 2
                    | (o.draws_colours() as u32) << 3
                    | ((shading(o) == Shading::Flat) as u32) << 4
                    | (maps.specular.is_some() as u32) << 5
                    | (maps.emissive.is_some() as u32) << 6
                    | (maps.normal.is_some() as u32) << 7
                    | (o.maps.alpha.is_some() as u32) << 8
                    | (alpha_texture.is_some() as u32) << 9,
                exposure: transform.exposure,
                tone_map: match transform.tone_map {
                    ToneMap::None => 0,
                    ToneMap::Reinhard => 1,
                    ToneMap::Aces => 2,
                },
                srgb: srgb as u32,
                _pad: 0,
                alpha_factor: o.maps.alpha.as_ref().map_or(1.0, |m| m.factor),
                alpha_cutoff: o.maps.alpha.as_ref().map_or(0.0, |m| m.cutoff),
                _pad2: [0.0; 2],
            };
            let filter = o.options.filter.unwrap_or(options.filter);
            let trilinear = filter == Filter::Trilinear;
            // a grey level is data, never sRGB; the emissive map is a colour
            let key_of = |t: Option<&Arc<phong::texture::Texture>>, srgb: bool, mipped: bool| {
                t.map(|t| (Arc::as_ptr(t) as usize, srgb, mipped))
            };
            let textures = [
                key_of(texture, srgb, trilinear),
                key_of(maps.specular.as_ref(), false, trilinear),
                key_of(maps.emissive.as_ref(), srgb, trilinear),
                key_of(maps.normal.as_ref(), false, trilinear),
                key_of(alpha_texture.as_ref(), false, false),
            ];
            let key = (textures, filter, self.generation);
            if self.bindings.get(i).is_none_or(|b| b.key != key) {
                let binding = self.binding(key);
                self.bind_groups_made += 1;
                match self.bindings.get_mut(i) {
                    Some(b) => *b = binding,
                    None => self.bindings.push(binding),
                }
            }
            self.queue.write_buffer(&self.bindings[i].uniforms, 0, bytemuck::bytes_of(&block));
            draws.push((Arc::as_ptr(&o.mesh) as usize, pipeline_key(o)));
        }
        let colour_view = target.colour.create_view(&Default::default());
        // the clear colour after the output transform, as the CPU's
        let bg = transform.apply(scene.output.background).clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
        let mut encoder = self.device.create_command_encoder(&Default::default());
        // the shadow passes: each face's casters into its layer, unless the
        // maps drawn last are this frame's (the same lights and casters:
        // only the camera moved), as the CPU backend keeps them
        let key = shadow_key(scene);
        let fresh = !plan.is_empty() && self.shadow_maps_of.as_ref() != Some(&key);
        self.shadow_maps_of = (!plan.is_empty()).then_some(key);
        self.shadow_map_frames += fresh as usize;
        let mut layer = 0;
        for map in plan.iter().filter(|_| fresh) {
            for _ in &map.faces {
                let view = self.shadow.texture.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                });
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("shadow pass"),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    // the GPU's time from the first pass on
                    timestamp_writes: self.timestamps.as_ref().filter(|_| layer == 0).map(|(set, _, _)| {
                        wgpu::RenderPassTimestampWrites {
                            query_set: set,
                            beginning_of_pass_write_index: Some(0),
                            end_of_pass_write_index: None,
                        }
                    }),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_viewport(0.0, 0.0, map.size as f32, map.size as f32, 0.0, 1.0);
                pass.set_scissor_rect(0, 0, map.size, map.size);
                for (i, (o, (mesh, _))) in scene.objects.iter().zip(&draws).enumerate() {
                    if o.options.casts_shadows {
                        let m = &self.meshes[mesh];
                        pass.set_pipeline(&self.shadow_pipelines[&o.maps.alpha.is_some()]);
                        pass.set_bind_group(0, &self.bindings[i].group, &[]);
                        pass.set_vertex_buffer(0, m.vertices.slice(..));
                        pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                        // the instance index names the face (vs_shadow)
                        pass.draw_indexed(0..m.index_count, 0, layer..layer + 1);
                    }
                }
                layer += 1;
            }
        }
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("frame"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    // with samples, drawn multisampled and resolved (each
                    // pixel the average of its samples) into the image
                    view: target.samples.as_ref().unwrap_or(&colour_view),
                    depth_slice: None,
                    resolve_target: target.samples.as_ref().map(|_| &colour_view),
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg.x as f64,
                            g: bg.y as f64,
                            b: bg.z as f64,
                            a: 0.0, // (alpha: coverage, for a transparent background)
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &target.depth,
                    depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                    stencil_ops: None,
                }),
                timestamp_writes: self.timestamps.as_ref().map(|(set, _, _)| wgpu::RenderPassTimestampWrites {
                    query_set: set,
                    beginning_of_pass_write_index: (!fresh).then_some(0),
                    end_of_pass_write_index: Some(1),
                }),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            for (i, (mesh, key)) in draws.iter().enumerate() {
                let m = &self.meshes[mesh];
                pass.set_pipeline(&self.pipelines[key]);
                pass.set_bind_group(0, &self.bindings[i].group, &[]);
                pass.set_bind_group(1, &self.shadow.group, &[]);
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.index_count, 0, 0..1);
            }
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.colour,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        if let Some((set, resolved, read)) = &self.timestamps {
            encoder.resolve_query_set(set, 0..2, resolved, 0);
            encoder.copy_buffer_to_buffer(resolved, 0, read, 0, 16);
        }
        self.queue.submit([encoder.finish()]);
        let slice = target.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        let (ttx, trx) = std::sync::mpsc::channel();
        if let Some((_, _, read)) = &self.timestamps {
            read.slice(..).map_async(wgpu::MapMode::Read, move |r| {
                let _ = ttx.send(r);
            });
        }
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
        let mut fb = Framebuffer::new(w, h, [0, 0, 0]);
        let mut alpha = vec![0u8; if want_alpha { (w * h) as usize } else { 0 }];
        {
            let data = slice.get_mapped_range().map_err(|e| GpuError::Readback(e.to_string()))?;
            // the frame's rows from the bottom up: the image's from the top
            for (y, row) in fb.rgb.chunks_exact_mut(w as usize * 3).rev().enumerate() {
                let src = &data[y * target.padded_row as usize..][..w as usize * 4];
                for (dst, px) in row.chunks_exact_mut(3).zip(src.chunks_exact(4)) {
                    dst.copy_from_slice(&px[..3]);
                }
                if want_alpha {
                    let row_alpha = &mut alpha[(h as usize - 1 - y) * w as usize..][..w as usize];
                    for (a, px) in row_alpha.iter_mut().zip(src.chunks_exact(4)) {
                        *a = px[3];
                    }
                }
            }
        }
        target.readback.unmap();
        self.last_gpu_ms = None;
        if let (Some((_, _, read)), Ok(Ok(()))) = (&self.timestamps, trx.recv()) {
            if let Ok(data) = read.slice(..).get_mapped_range() {
                let t: [u64; 2] = bytemuck::pod_read_unaligned(&data[..16]);
                let ns = t[1].saturating_sub(t[0]) as f64 * self.queue.get_timestamp_period() as f64;
                self.last_gpu_ms = Some(ns / 1e6);
            }
            read.unmap();
        }
        Ok((fb, alpha))
    }

    /// Uploads the meshes and textures of `scene` not yet on the GPU.
    fn upload(&mut self, scene: &Scene, options: &RenderOptions, srgb: bool) {
        for o in &scene.objects {
            let key = Arc::as_ptr(&o.mesh) as usize;
            if !self.meshes.contains_key(&key) {
                let m = &o.mesh;
                let vertices: Vec<Vertex> = (0..m.positions.len())
                    .map(|k| Vertex {
                        position: m.positions[k].to_array(),
                        normal: m.normals[k].to_array(),
                        tex_coord: m.texcoords.get(k).map_or([0.0; 2], |t| t.to_array()),
                        colour: m.colours.get(k).map_or([1.0; 3], |c| c.to_array()),
                    })
                    .collect();
                let indices: Vec<u32> = m.triangles.iter().flatten().copied().collect();
                let vertices = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("vertices"),
                    contents: bytemuck::cast_slice(&vertices),
                    usage: wgpu::BufferUsages::VERTEX,
                });
                let index_count = indices.len() as u32;
                let indices = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("indices"),
                    contents: bytemuck::cast_slice(&indices),
                    usage: wgpu::BufferUsages::INDEX,
                });
                self.meshes.insert(key, GpuMesh { _mesh: m.clone(), vertices, indices, index_count });
            }
            let trilinear = o.options.filter.unwrap_or(options.filter) == Filter::Trilinear;
            if o.mesh.has_texcoords() {
                // the maps with their mip levels under trilinear filtering (each
                // its own level of detail, as on the CPU); the alpha mask at
                // level 0, as the CPU's alpha test reads it
                let alpha = o.maps.alpha.as_ref().and_then(|m| m.alpha.clone());
                for (map, map_srgb, mipped) in [
                    (&o.maps.specular, false, trilinear),
                    (&o.maps.emissive, srgb, trilinear),
                    (&o.maps.normal, false, trilinear),
                    (&alpha, false, false),
                ] {
                    if let Some(t) = map {
                        self.upload_texture_once(t, map_srgb, mipped);
                    }
                }
            }
            if let Some(t) = &o.texture {
                self.upload_texture_once(t, srgb, trilinear);
            }
        }
    }

    /// Uploads `t` (read as sRGB or not, with its mip levels or not) unless
    /// it is on the GPU already.
    fn upload_texture_once(&mut self, t: &Arc<phong::texture::Texture>, srgb: bool, mipped: bool) {
        let key = (Arc::as_ptr(t) as usize, srgb, mipped);
        if !self.textures.contains_key(&key) {
            // the CPU's own box-filtered levels, so that both read the same texels
            let mut levels = vec![(t.width(), t.height(), t.texels())];
            if mipped {
                levels.extend(t.mip_levels(srgb));
            }
            let view = upload_texture(&self.device, &self.queue, &levels, srgb);
            self.textures.insert(key, GpuTexture { _texture: t.clone(), view });
        }
    }

    /// The view of the texture cached under `key` by
    /// [`Gpu::upload_texture_once`], or the blank white one for `None`.
    fn view_of(&self, key: Option<TextureKey>) -> &wgpu::TextureView {
        match key {
            Some(key) => &self.textures[&key].view,
            None => &self.blank,
        }
    }

    /// A uniform block and a bind group for what `key` names.
    fn binding(&self, key: BindKey) -> Binding {
        let ([diffuse, specular, emissive, normal, alpha], filter, _) = key;
        let uniforms = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("object"),
            size: std::mem::size_of::<ObjectBlock>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let sampler = match filter {
            Filter::Nearest => &self.nearest,
            Filter::Bilinear => &self.bilinear,
            Filter::Trilinear => &self.trilinear,
        };
        let view = |binding, key| wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::TextureView(self.view_of(key)),
        };
        let group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("object"),
            layout: &self.layout,
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: uniforms.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: self.lights.0.as_entire_binding() },
                view(2, diffuse),
                wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::Sampler(sampler) },
                view(4, specular),
                view(5, emissive),
                view(6, normal),
                view(7, alpha),
                wgpu::BindGroupEntry { binding: 8, resource: self.faces.0.as_entire_binding() },
            ],
        });
        Binding { uniforms, group, key }
    }
}

/// chapter.wgsl's FEATURES for object `o`'s draw call in `scene`, shaded
/// `shading`: what its pipeline compiles in (the diffuse texture, shadows
/// and point or spot lights where the frame has them, the maps it has —
/// maps need texture coordinates, a mask's factor does not — its specular
/// model, shading, two-sidedness, vertex colours, the output transform,
/// PCF where a light has it).
fn features(o: &phong::scene::Object, scene: &Scene, shading: Shading) -> u32 {
    let coords = o.mesh.has_texcoords();
    let (maps, m) = (&o.maps, &o.material);
    let lights = &scene.lights;
    (o.texture.is_some() && coords) as u32
        | (lights.iter().any(|l| l.shadow.mode != ShadowMode::None) as u32) << 1
        | ((maps.normal.is_some() && coords) as u32) << 2
        | (((maps.specular.is_some() || maps.emissive.is_some()) && coords) as u32) << 3
        | (maps.alpha.is_some() as u32) << 4
        | (lights.iter().any(|l| l.kind != LightKind::Directional) as u32) << 5
        | ((m.specular_model != SpecularModel::Phong || m.gate_specular) as u32) << 6
        | ((shading == Shading::Flat) as u32) << 7
        | (o.options.two_sided as u32) << 8
        | (o.draws_colours() as u32) << 9
        | (!scene.output.transform.is_identity() as u32) << 10
        | (lights.iter().any(|l| l.shadow.mode == ShadowMode::Pcf) as u32) << 11
}

/// A storage buffer of `bytes`, written each frame.
fn storage_buffer(device: &wgpu::Device, label: &str, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A depth texture of `layers` layers of `side` × `side`, and the group
/// that binds it.
fn shadow_target(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, side: u32, layers: u32) -> ShadowTarget {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("shadow maps"),
        size: wgpu::Extent3d { width: side, height: side, depth_or_array_layers: layers },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&wgpu::TextureViewDescriptor {
        dimension: Some(wgpu::TextureViewDimension::D2Array),
        ..Default::default()
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shadow maps"),
        layout,
        entries: &[wgpu::BindGroupEntry { binding: 0, resource: wgpu::BindingResource::TextureView(&view) }],
    });
    ShadowTarget { texture, group, size: side, layers }
}

/// The shadow passes' pipeline: depth only (GL_LESS, nothing culled, as
/// the CPU's depth pass), the alpha mask's discard (where `alpha`) its one
/// fragment work.
fn shadow_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layout: &wgpu::PipelineLayout,
    alpha: bool,
) -> wgpu::RenderPipeline {
    let constants = [("FEATURES", if alpha { 16.0 } else { 0.0 })];
    let compilation_options = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
    let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2, 3 => Float32x3];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow pass"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_shadow"),
            compilation_options: compilation_options.clone(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &attributes,
            })],
        },
        primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, ..Default::default() },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some("fs_shadow"),
            compilation_options,
            targets: &[],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// An RGBA8 texture of `texels` (RGB, rows from the bottom up: GL's
/// texture coordinate (0, 0) is the first texel, as wgpu's is).
/// With `srgb`, an sRGB texture: decoded to linear before it is filtered,
/// as GL's SRGB8_ALPHA8 and phong's CPU backend decode it. `levels`: level
/// 0, then the mip levels if any (width, height, texels).
fn upload_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    levels: &[(u32, u32, &[[u8; 3]])],
    srgb: bool,
) -> wgpu::TextureView {
    let (w, h) = (levels[0].0, levels[0].1);
    let rgba: Vec<u8> = levels.iter().flat_map(|l| l.2.iter()).flat_map(|&[r, g, b]| [r, g, b, 255]).collect();
    let texture = device.create_texture_with_data(
        queue,
        &wgpu::TextureDescriptor {
            label: Some("s_tex0"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: if srgb { wgpu::TextureFormat::Rgba8UnormSrgb } else { wgpu::TextureFormat::Rgba8Unorm },
            usage: wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        },
        // level after level, each whole
        wgpu::util::TextureDataOrder::LayerMajor,
        &rgba,
    );
    texture.create_view(&Default::default())
}

/// The colour and depth textures of a `w` × `h` frame and the buffer it is
/// read back through.
fn make_target(device: &wgpu::Device, w: u32, h: u32, samples: u32) -> Target {
    let texture = |format, usage, sample_count| {
        device.create_texture(&wgpu::TextureDescriptor {
            label: Some("frame"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let colour = texture(COLOUR_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC, 1);
    let multisampled = (samples > 1).then(|| {
        texture(COLOUR_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT, samples).create_view(&Default::default())
    });
    let depth = texture(DEPTH_FORMAT, wgpu::TextureUsages::RENDER_ATTACHMENT, samples).create_view(&Default::default());
    let padded_row = (w * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: padded_row as u64 * h as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    Target { size: (w, h, samples), colour, samples: multisampled, depth, readback, padded_row }
}

/// The viewer's frames from the GPU (`phong view --backend gpu`).
impl phong::view::Backend for Gpu {
    fn render(&mut self, scene: &Scene, options: &RenderOptions) -> Result<Framebuffer, String> {
        Gpu::render(self, scene, options).map_err(|e| e.to_string())
    }

    fn name(&self) -> String {
        format!("GPU: {}", self.adapter)
    }
}
