//! Shadow maps on the GPU (beyond the chapter): the CPU backend's light
//! cameras (`phong::pipeline::shadow::plan`), each face's casters drawn
//! depth-only into a layer of one Depth32Float array texture before the
//! frame's pass; chapter.wgsl's `shadow_lit` reads them as the CPU's
//! `LightMap::lookup` does.

use std::sync::Arc;

use phong::lighting::ShadowMode;
use phong::pipeline::shadow::LightMap;
use phong::Scene;

use crate::blocks::Vertex;
use crate::{Gpu, GpuError, PipelineKey, DEPTH_FORMAT};

/// The shadow maps' depth buffers: one layer a face, each map in its
/// layer's top-left `size` × `size` texels.
pub(crate) struct ShadowTarget {
    texture: wgpu::Texture,
    pub(crate) group: wgpu::BindGroup,
    size: u32,
    layers: u32,
}

/// What a frame's shadow maps depend on: the lights, and each caster's
/// mesh (its address; the `Gpu` holds every mesh it has drawn, so an
/// address is never another mesh's) and world matrix.
pub(crate) type ShadowKey = (Vec<phong::Light>, Vec<(usize, glam::DMat4)>);

fn shadow_key(scene: &Scene) -> ShadowKey {
    let casters = scene.objects.iter().filter(|o| o.options.casts_shadows);
    (scene.lights.clone(), casters.map(|o| (Arc::as_ptr(&o.mesh) as usize, o.world)).collect())
}

impl Gpu {
    /// The shadow maps `scene` asks for, by slot, with the texture and
    /// the pipelines they are drawn with made ready (a map larger than the
    /// adapter's largest texture is refused).
    pub(crate) fn plan_shadows(&mut self, scene: &Scene) -> Result<Vec<LightMap>, GpuError> {
        if scene.lights.iter().all(|l| l.shadow.mode == ShadowMode::None) {
            return Ok(Vec::new());
        }
        let plan = phong::pipeline::shadow::plan(scene);
        if let Some(map) = plan.iter().find(|m| m.size > self.max_texture) {
            return Err(GpuError::Unsupported(format!(
                "light {}: shadow resolution {} on this adapter (its textures are at most {})",
                map.light, map.size, self.max_texture
            )));
        }
        let layers = plan.iter().map(|m| m.faces.len() as u32).sum::<u32>();
        let side = plan.iter().map(|m| m.size).max().unwrap_or(1);
        if layers > self.shadow.layers || side > self.shadow.size {
            let (side, layers) = (side.max(self.shadow.size), layers.max(self.shadow.layers));
            self.shadow = shadow_target(&self.device, &self.shadow_layout, side, layers);
            self.shadow_maps_of = None; // (a new texture holds no maps)
        }
        for o in scene.objects.iter().filter(|o| o.options.casts_shadows) {
            let (device, module, layout) = (&self.device, &self.module, &self.shadow_pipeline_layout);
            let alpha = o.maps.alpha.is_some();
            self.shadow_pipelines.entry(alpha).or_insert_with(|| shadow_pipeline(device, module, layout, alpha));
        }
        Ok(plan)
    }

    /// The shadow passes of `plan` (each face's casters into its layer),
    /// unless the maps drawn last are this frame's (the same lights and
    /// casters: only the camera moved), as the CPU backend keeps them.
    /// `draws`: each object's mesh and pipeline. Whether it drew them.
    pub(crate) fn encode_shadow_passes(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        plan: &[LightMap],
        draws: &[(usize, PipelineKey)],
    ) -> bool {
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
                for (i, (o, (mesh, _))) in scene.objects.iter().zip(draws).enumerate() {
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
        fresh
    }
}

/// A depth texture of `layers` layers of `side` × `side`, and the group
/// that binds it.
pub(crate) fn shadow_target(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    side: u32,
    layers: u32,
) -> ShadowTarget {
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
