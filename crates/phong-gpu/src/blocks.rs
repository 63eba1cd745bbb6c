//! The uniform blocks and vertices as chapter.wgsl lays them out, made
//! from phong's scene: the `Object` block of one draw call, the `Light`
//! and `ShadowFace` arrays, and the FEATURES a draw call's pipeline is
//! compiled with.

use bytemuck::{Pod, Zeroable};
use glam::DMat4;
use phong::lighting::{LightKind, ShadowMode, SpecularModel};
use phong::options::{ColourSpace, Shading, ToneMap};
use phong::pipeline::shadow::{Face, LightMap};
use phong::scene::Object;
use phong::{Light, Scene, Terms};

/// One vertex as the vertex shader reads it: `position`, `normal`, `texCoord`.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    tex_coord: [f32; 2],
    colour: [f32; 3],
}

/// The shader's `Object` block (chapter.wgsl), laid out as WGSL lays it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct ObjectBlock {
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
pub(crate) struct LightBlock {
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
pub(crate) struct FaceBlock {
    view_proj: [f32; 16],
    origin: [f32; 3],
    orthographic: u32,
    axis: [f32; 3],
    near: f32,
    far: f32,
    texel: f32,
    _pad: [f32; 2],
}

impl Vertex {
    /// Vertex `k` of mesh `m` (texture coordinates (0, 0) and the colour
    /// white where it has none).
    pub(crate) fn of(m: &phong::Mesh, k: usize) -> Vertex {
        Vertex {
            position: m.positions[k].to_array(),
            normal: m.normals[k].to_array(),
            tex_coord: m.texcoords.get(k).map_or([0.0; 2], |t| t.to_array()),
            colour: m.colours.get(k).map_or([1.0; 3], |c| c.to_array()),
        }
    }
}

impl ObjectBlock {
    /// Object `o`'s block in `scene` seen through `view` and `proj`,
    /// summing `terms`, shaded `shading`.
    pub(crate) fn of(
        o: &Object,
        scene: &Scene,
        view: DMat4,
        proj: DMat4,
        terms: Terms,
        shading: Shading,
    ) -> ObjectBlock {
        // the vertex stage's uniforms, made as the CPU backend makes them
        let u = phong::pipeline::vertex::Uniforms::new(o.world, view, proj, scene.camera.eye);
        let n = u.normal_matrix;
        let m = &o.material;
        let coords = o.mesh.has_texcoords();
        // (as the CPU: textures and maps need coordinates; a mask's factor does not)
        let maps = if coords { o.maps.clone() } else { Default::default() };
        let alpha_texture = (o.maps.alpha.as_ref().is_some_and(|m| m.alpha.is_some())
            || o.maps.opacity.as_ref().is_some_and(|m| m.alpha.is_some()))
            && coords;
        let transform = scene.output.transform;
        let t = terms;
        ObjectBlock {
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
            use_texture: (o.texture.is_some() && coords) as u32,
            mat_spec: m.specular.to_array(),
            terms: t.diffuse as u32 | (t.specular as u32) << 1 | (t.ambient as u32) << 2 | (t.emissive as u32) << 3,
            mat_ambi: m.ambient.to_array(),
            light_count: scene.lights.len() as u32,
            mat_emit: m.emissive.to_array(),
            extensions: (m.specular_model == SpecularModel::BlinnPhong) as u32
                | (m.gate_specular as u32) << 1
                | (o.options.two_sided as u32) << 2
                | (o.draws_colours() as u32) << 3
                | ((shading == Shading::Flat) as u32) << 4
                | (maps.specular.is_some() as u32) << 5
                | (maps.emissive.is_some() as u32) << 6
                | (maps.normal.is_some() as u32) << 7
                | (o.maps.alpha.is_some() as u32) << 8
                | (alpha_texture as u32) << 9
                | (o.maps.opacity.is_some() as u32) << 10,
            exposure: transform.exposure,
            tone_map: match transform.tone_map {
                ToneMap::None => 0,
                ToneMap::Reinhard => 1,
                ToneMap::Aces => 2,
            },
            srgb: (transform.colour == ColourSpace::Srgb) as u32,
            _pad: 0,
            alpha_factor: match (&o.maps.alpha, &o.maps.opacity) {
                (Some(m), _) => m.factor,
                (None, Some(o)) => o.factor,
                (None, None) => 1.0,
            },
            alpha_cutoff: o.maps.alpha.as_ref().map_or(0.0, |m| m.cutoff),
            _pad2: [0.0; 2],
        }
    }
}

impl LightBlock {
    /// Light `l`, with its shadow map where it has one (and the index of
    /// the map's first face in the frame's `faces`).
    pub(crate) fn of(l: &Light, map: Option<(u32, &LightMap)>) -> LightBlock {
        LightBlock {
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
            shadow: map.map_or([0; 4], |(first, m)| {
                [first + 1, m.faces.len() as u32, m.size, (m.mode == ShadowMode::Pcf) as u32]
            }),
            shadow_bias: map.map_or([0.0; 4], |(_, m)| [m.bias[0], m.bias[1], 0.0, 0.0]),
        }
    }
}

impl FaceBlock {
    /// One light camera of a shadow map.
    pub(crate) fn of(f: &Face) -> FaceBlock {
        FaceBlock {
            view_proj: f.view_proj.to_cols_array(),
            origin: f.origin.to_array(),
            orthographic: f.orthographic as u32,
            axis: f.axis.to_array(),
            near: f.near,
            far: f.far,
            texel: f.texel,
            _pad: [0.0; 2],
        }
    }
}

/// chapter.wgsl's FEATURES for object `o`'s draw call in `scene`, shaded
/// `shading`: what its pipeline compiles in (the diffuse texture, shadows
/// and point or spot lights where the frame has them, the maps it has —
/// maps need texture coordinates, a mask's factor does not — its specular
/// model, shading, two-sidedness, vertex colours, the output transform,
/// PCF where a light has it).
pub(crate) fn features(o: &Object, scene: &Scene, shading: Shading) -> u32 {
    let coords = o.mesh.has_texcoords();
    let (maps, m) = (&o.maps, &o.material);
    let lights = &scene.lights;
    (o.texture.is_some() && coords) as u32
        | (lights.iter().any(|l| l.shadow.mode != ShadowMode::None) as u32) << 1
        | ((maps.normal.is_some() && coords) as u32) << 2
        | (((maps.specular.is_some() || maps.emissive.is_some()) && coords) as u32) << 3
        | ((maps.alpha.is_some() || maps.opacity.is_some()) as u32) << 4
        | (lights.iter().any(|l| l.kind != LightKind::Directional) as u32) << 5
        | ((m.specular_model != SpecularModel::Phong || m.gate_specular) as u32) << 6
        | ((shading == Shading::Flat) as u32) << 7
        | (o.options.two_sided as u32) << 8
        | (o.draws_colours() as u32) << 9
        | (!scene.output.transform.is_identity() as u32) << 10
        | (lights.iter().any(|l| l.shadow.mode == ShadowMode::Pcf) as u32) << 11
}
