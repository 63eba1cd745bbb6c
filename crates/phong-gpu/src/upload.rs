//! Meshes and textures on the GPU: uploaded once per scene, kept by the
//! `Gpu` and keyed by their `Arc` (each entry holds its `Arc`, so the
//! address stays its own).

use std::sync::Arc;

use phong::options::Filter;
use phong::{Mesh, RenderOptions, Scene};
use wgpu::util::DeviceExt;

use crate::blocks::Vertex;
use crate::{Gpu, GpuError};

/// A mesh on the GPU.
pub(crate) struct GpuMesh {
    /// Keeps the pointer the cache is keyed by alive.
    _mesh: Arc<Mesh>,
    pub(crate) vertices: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) index_count: u32,
}

/// A texture on the GPU.
pub(crate) struct GpuTexture {
    _texture: Arc<phong::texture::Texture>,
    pub(crate) view: wgpu::TextureView,
}

/// A texture's cache key: its address, whether it is read as sRGB, and
/// whether it has its mip levels.
pub(crate) type TextureKey = (usize, bool, bool);

impl Gpu {
    /// Uploads the meshes and textures of `scene` not yet on the GPU.
    /// A texture larger than the adapter's largest is refused, naming it.
    pub(crate) fn upload(&mut self, scene: &Scene, options: &RenderOptions, srgb: bool) -> Result<(), GpuError> {
        for (i, o) in scene.objects.iter().enumerate() {
            let alpha = o.maps.alpha.as_ref().and_then(|m| m.alpha.as_ref());
            let textures =
                [o.texture.as_ref(), o.maps.specular.as_ref(), o.maps.emissive.as_ref(), o.maps.normal.as_ref(), alpha];
            if let Some(t) = textures.into_iter().flatten().find(|t| t.width().max(t.height()) > self.max_texture) {
                return Err(GpuError::Unsupported(format!(
                    "object {i}: a {}×{} texture on this adapter (its textures are at most {})",
                    t.width(),
                    t.height(),
                    self.max_texture
                )));
            }
        }
        for o in &scene.objects {
            let key = Arc::as_ptr(&o.mesh) as usize;
            if !self.meshes.contains_key(&key) {
                let m = &o.mesh;
                let vertices: Vec<Vertex> = (0..m.positions.len()).map(|k| Vertex::of(m, k)).collect();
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
        Ok(())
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
    pub(crate) fn view_of(&self, key: Option<TextureKey>) -> &wgpu::TextureView {
        match key {
            Some(key) => &self.textures[&key].view,
            None => &self.blank,
        }
    }
}

/// An RGBA8 texture of `texels` (RGB, rows from the bottom up: GL's
/// texture coordinate (0, 0) is the first texel, as wgpu's is).
/// With `srgb`, an sRGB texture: decoded to linear before it is filtered,
/// as GL's SRGB8_ALPHA8 and phong's CPU backend decode it. `levels`: level
/// 0, then the mip levels if any (width, height, texels).
pub(crate) fn upload_texture(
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
