//! The chapter's shaders on a GPU: phong's wgpu backend.
//!
//! The same scene renders here as on the CPU (`phong::render`), through the
//! GPU's own pipeline. A frame, in the order [`Gpu::render`] runs it:
//!
//! ```text
//! upload         meshes and textures, once per scene          (upload.rs)
//! uniforms       the lights, the shadow cameras, each object's block (blocks.rs)
//! shadow passes  each light camera's depth, where lights cast shadows (shadow.rs)
//! frame pass     chapter.wgsl: vs_main / fs_main into RGBA8 + depth (GL_LESS)
//! read back      copied to a buffer (rows padded to 256 bytes), mapped,
//!                its rows turned the right way up
//! ```
//!
//! The shaders are `chapter.wgsl`, the chapter's GLSL written in WGSL
//! (docs/GPU.md puts them side by side). It draws the chapter's model and
//! every extension of the CPU backend; what the adapter cannot draw (more
//! samples than it has, a shadow map above its largest texture) is refused
//! with a one-line error naming it, never drawn differently.

mod blocks;
mod shadow;
mod upload;

use std::collections::HashMap;
use std::sync::Arc;

use bytemuck::Zeroable;
use phong::options::{ColourSpace, Cull, Filter, Shading};
use phong::pipeline::shadow::LightMap;
use phong::{Framebuffer, RenderOptions, Scene};

use blocks::{features, FaceBlock, LightBlock, ObjectBlock, Vertex};
use shadow::{shadow_target, ShadowKey, ShadowTarget};
use upload::{upload_texture, GpuMesh, GpuTexture, TextureKey};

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
    /// wgpu reported an error (validation, out of memory) while the frame
    /// was made: a message, never a panic.
    #[error("the GPU refused the frame: {0}; use --backend cpu")]
    Device(String),
}

/// What one object's draw call binds, kept from frame to frame: its
/// uniform block, written each frame, and its bind group, made again only
/// when what it binds changes.
struct Binding {
    uniforms: wgpu::Buffer,
    group: wgpu::BindGroup,
    key: BindKey,
}

/// A pipeline's culling, samples a pixel, whether it is Gouraud's, and its
/// FEATURES ([`features`]).
type PipelineKey = (Cull, u32, bool, u32, bool);

/// What a bind group binds: the textures' cache keys (diffuse, specular,
/// emissive, normal, alpha; `None` for the blank one), the sampler, and the
/// storage buffers' generation.
type BindKey = ([Option<TextureKey>; 5], Filter, u64);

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
    /// The first error wgpu reported since the last frame began.
    device_error: Arc<std::sync::Mutex<Option<String>>>,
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
        // not GL: its shading language cannot read a depth texture texel by
        // texel (`textureLoad`), which the shadow lookup does, so every
        // frame would fail; a machine with GL alone is told no adapter
        // instead (Mesa's lavapipe is the software Vulkan)
        let backends = wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12;
        let tried = if cfg!(target_os = "macos") { "Metal" } else { "Vulkan" }.to_string();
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
        // wgpu's errors kept for the frame to report, instead of its
        // default handler's panic
        let device_error = Arc::new(std::sync::Mutex::new(None::<String>));
        let kept = device_error.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut first) = kept.lock() {
                first.get_or_insert_with(|| e.to_string().split_whitespace().collect::<Vec<_>>().join(" "));
            }
        }));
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
            device_error,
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
        let (cull, samples, gouraud, features, blended) = key;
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
                    // a blended surface is depth-tested, and writes no depth
                    depth_write_enabled: Some(!blended),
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
                        // GL's glBlendFuncSeparate(SRC_ALPHA, ONE_MINUS_SRC_ALPHA,
                        // ONE, ONE_MINUS_SRC_ALPHA), as the CPU's pipeline::blend
                        blend: blended.then_some(wgpu::BlendState {
                            color: wgpu::BlendComponent {
                                src_factor: wgpu::BlendFactor::SrcAlpha,
                                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                                operation: wgpu::BlendOperation::Add,
                            },
                            alpha: wgpu::BlendComponent {
                                src_factor: wgpu::BlendFactor::One,
                                dst_factor: wgpu::BlendFactor::OneMinusSrcAlpha,
                                operation: wgpu::BlendOperation::Add,
                            },
                        }),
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

    /// Makes wgpu report a validation error (a buffer both mapped for
    /// reading and for writing, which no adapter allows without a
    /// feature phong does not ask for), as a driver's refusal would come:
    /// the next frame must return it as [`GpuError::Device`], and the one
    /// after must draw again. For tests of that path only.
    #[doc(hidden)]
    pub fn provoke_device_error(&self) {
        let _ = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("refused on purpose"),
            size: 4,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
            mapped_at_creation: false,
        });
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

    /// The frame, and its alpha where `want_alpha`: the stages in order.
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
        let plan = self.plan_shadows(scene)?;
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let readback = ((w * 4).div_ceil(align) * align) as u64 * h as u64;
        if w.max(h) > self.max_texture || readback > self.device.limits().max_buffer_size {
            return Err(GpuError::Unsupported(format!(
                "a {w}×{h} image on this adapter (its textures are at most {} on a side, its buffers {} bytes)",
                self.max_texture,
                self.device.limits().max_buffer_size
            )));
        }
        self.upload(scene, options, scene.output.transform.colour == ColourSpace::Srgb)?;
        self.write_lights(scene, &plan);
        let draws = self.write_objects(scene, options, samples);
        if self.target.as_ref().is_none_or(|t| t.size != (w, h, samples)) {
            self.target = Some(make_target(&self.device, w, h, samples));
        }
        let mut encoder = self.device.create_command_encoder(&Default::default());
        let fresh = self.encode_shadow_passes(&mut encoder, scene, &plan, &draws);
        self.encode_frame_pass(&mut encoder, scene, &draws, fresh);
        self.read_back(encoder, want_alpha)
    }

    /// The lights' and the shadow cameras' storage buffers for this frame
    /// (made larger where they have no room).
    fn write_lights(&mut self, scene: &Scene, plan: &[LightMap]) {
        // each face a layer, in slot order
        let mut first_face = HashMap::new();
        let mut faces = Vec::new();
        for map in plan {
            first_face.insert(map.light, faces.len() as u32);
            faces.extend(map.faces.iter().map(FaceBlock::of));
        }
        let map_of = |i: usize| Some((*first_face.get(&i)?, plan.iter().find(|m| m.light == i)?));
        let mut lights: Vec<LightBlock> =
            scene.lights.iter().enumerate().map(|(i, l)| LightBlock::of(l, map_of(i))).collect();
        // a storage buffer is never empty
        if lights.is_empty() {
            lights.push(LightBlock::zeroed());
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
    }

    /// Each object's uniform block written, its bind group and pipeline
    /// made where they are not yet: the draw calls, each a mesh and a
    /// pipeline.
    fn write_objects(&mut self, scene: &Scene, options: &RenderOptions, samples: u32) -> Vec<(usize, PipelineKey)> {
        let (w, h) = (scene.output.width, scene.output.height);
        let view = scene.camera.view_matrix();
        let proj = scene.camera.projection_matrix(w, h);
        let srgb = scene.output.transform.colour == ColourSpace::Srgb;
        let mut draws = Vec::new();
        for (i, o) in scene.objects.iter().enumerate() {
            let shading = options.shading.unwrap_or(o.options.shading);
            let block = ObjectBlock::of(o, scene, view, proj, options.terms, shading);
            let coords = o.mesh.has_texcoords();
            let filter = o.options.filter.unwrap_or(options.filter);
            let trilinear = filter == Filter::Trilinear;
            // (textures and maps need coordinates; a grey level is data,
            // never sRGB; the emissive map is a colour)
            let key_of = |t: Option<&Arc<phong::texture::Texture>>, srgb: bool, mipped: bool| {
                t.filter(|_| coords).map(|t| (Arc::as_ptr(t) as usize, srgb, mipped))
            };
            let alpha = o.maps.alpha.as_ref().and_then(|m| m.alpha.as_ref());
            let alpha = alpha.or(o.maps.opacity.as_ref().and_then(|m| m.alpha.as_ref()));
            let textures = [
                key_of(o.texture.as_ref(), srgb, trilinear),
                key_of(o.maps.specular.as_ref(), false, trilinear),
                key_of(o.maps.emissive.as_ref(), srgb, trilinear),
                key_of(o.maps.normal.as_ref(), false, trilinear),
                key_of(alpha, false, false),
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
            let blended = o.maps.opacity.is_some();
            let pipeline = (o.options.cull, samples, shading == Shading::Gouraud, features(o, scene, shading), blended);
            self.pipeline(pipeline);
            draws.push((Arc::as_ptr(&o.mesh) as usize, pipeline));
        }
        draws
    }

    /// The frame's pass: the clear, then every object with the chapter's
    /// shaders (`fresh`: whether the shadow passes wrote the first
    /// timestamp).
    fn encode_frame_pass(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        draws: &[(usize, PipelineKey)],
        fresh: bool,
    ) {
        let target = self.target.as_ref().expect("made for the frame");
        let colour_view = target.colour.create_view(&Default::default());
        // the clear colour after the output transform, as the CPU's
        let bg = scene.output.transform.apply(scene.output.background).clamp(glam::Vec3::ZERO, glam::Vec3::ONE);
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
        // the opaque draw calls, then the blended ones back to front, as the CPU's
        for i in phong::pipeline::blend::draw_order(scene) {
            let (mesh, key) = &draws[i];
            let m = &self.meshes[mesh];
            pass.set_pipeline(&self.pipelines[key]);
            pass.set_bind_group(0, &self.bindings[i].group, &[]);
            pass.set_bind_group(1, &self.shadow.group, &[]);
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
            pass.draw_indexed(0..m.index_count, 0, 0..1);
        }
    }

    /// Copies the frame to the readback buffer, submits `encoder`, waits,
    /// and reads the image (and its alpha where `want_alpha`) the right
    /// way up, and the timestamps where there are some.
    fn read_back(
        &mut self,
        mut encoder: wgpu::CommandEncoder,
        want_alpha: bool,
    ) -> Result<(Framebuffer, Vec<u8>), GpuError> {
        let target = self.target.as_ref().expect("made for the frame");
        let (w, h, _) = target.size;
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
        let mapped = rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?;
        let timestamps_mapped = matches!(trx.try_recv(), Ok(Ok(())));
        if let Some(e) = self.device_error.lock().ok().and_then(|mut e| e.take()) {
            // (a frame wgpu refused: its target and its pipelines made anew
            // next time, the timestamps' buffer unmapped for the next submit)
            if let (Some((_, _, read)), true) = (&self.timestamps, timestamps_mapped) {
                read.unmap();
            }
            self.target = None;
            self.pipelines.clear();
            return Err(GpuError::Device(e));
        }
        mapped.map_err(|e| GpuError::Readback(e.to_string()))?;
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
        if let (Some((_, _, read)), true) = (&self.timestamps, timestamps_mapped) {
            if let Ok(data) = read.slice(..).get_mapped_range() {
                let t: [u64; 2] = bytemuck::pod_read_unaligned(&data[..16]);
                let ns = t[1].saturating_sub(t[0]) as f64 * self.queue.get_timestamp_period() as f64;
                self.last_gpu_ms = Some(ns / 1e6);
            }
            read.unmap();
        }
        Ok((fb, alpha))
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

/// A storage buffer of `bytes`, written each frame.
fn storage_buffer(device: &wgpu::Device, label: &str, bytes: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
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
