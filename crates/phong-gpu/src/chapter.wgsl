// The chapter's two shaders (vertex.glsl and fragment.glsl of the
// lighting chapter) in WGSL, wgpu's own shading language: the same names,
// the same steps, in the same order. docs/GPU.md sets the chapter's lines
// beside these and explains every difference.

// The vertex shader's uniforms, and the fragment shader's material: one
// block per draw call (WGSL has no loose uniforms).
struct Object {
    worldMat: mat4x4<f32>,
    viewMat: mat4x4<f32>,
    projMat: mat4x4<f32>,
    // transpose(inverse(mat3(worldMat))), made once per object on the CPU
    // (in f64) instead of once per vertex
    normalMat: mat3x3<f32>,
    eyePos: vec3<f32>,
    matSh: f32,          // shininess, sh
    matDiff: vec3<f32>,  // m_d where the object has no texture
    useTexture: u32,
    matSpec: vec3<f32>,  // m_s
    terms: u32,          // which terms are summed: 1 diffuse, 2 specular, 4 ambient, 8 emissive
    matAmbi: vec3<f32>,  // m_a
    lightCount: u32,
    matEmit: vec3<f32>,  // m_e
    _pad: f32,
}

// One directional light: the fragment shader's lightDir, srcDiff, srcSpec
// and srcAmbi (s_d, s_s, s_a), for as many lights as the scene has.
struct Light {
    lightDir: vec3<f32>,
    srcDiff: vec3<f32>,
    srcSpec: vec3<f32>,
    srcAmbi: vec3<f32>,
}

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(0) @binding(2) var s_tex0: texture_2d<f32>;
@group(0) @binding(3) var s_tex0_sampler: sampler;

struct VertexOut {
    @builtin(position) gl_Position: vec4<f32>,
    @location(0) v_normal: vec3<f32>,
    @location(1) v_view: vec3<f32>,
    @location(2) v_texCoord: vec2<f32>,
}

// normalize(), but zero for a zero vector (GLSL's gives NaN; phong's CPU
// backend defines it as zero, and so does this one)
fn normalize0(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    return select(vec3<f32>(0.0), v * inverseSqrt(len2), len2 > 0.0);
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) texCoord: vec2<f32>,
) -> VertexOut {
    var out: VertexOut;
    out.v_normal = normalize0(object.normalMat * normal);
    let worldPos = (object.worldMat * vec4<f32>(position, 1.0)).xyz;
    out.v_view = normalize0(object.eyePos - worldPos);
    out.v_texCoord = texCoord;
    let clip = object.projMat * object.viewMat * object.worldMat * vec4<f32>(position, 1.0);
    // GL's clip depth runs from -w to w, wgpu's from 0 to w
    out.gl_Position = vec4<f32>(clip.xy, (clip.z + clip.w) * 0.5, clip.w);
    return out;
}

@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let normal = normalize0(in.v_normal);
    let view = normalize0(in.v_view);
    // the texture is sampled in uniform control flow (WGSL asks it), then
    // used where the object has one
    let texel = textureSample(s_tex0, s_tex0_sampler, in.v_texCoord).rgb;
    let matDiff = select(object.matDiff, texel, object.useTexture != 0u);
    var fragColor = vec3<f32>(0.0);
    for (var i = 0u; i < object.lightCount; i++) {
        let light = lights[i].lightDir; // normalised once, with the scene
        // diffuse term
        if (object.terms & 1u) != 0u {
            let diff = max(dot(normal, light), 0.0) * lights[i].srcDiff * matDiff;
            fragColor += diff;
        }
        // specular term
        if (object.terms & 2u) != 0u {
            let refl = 2.0 * normal * dot(normal, light) - light;
            // pow(0, 0) is 1, as GLSL's highp gives it on llvmpipe
            let base = max(dot(refl, view), 0.0);
            let power = select(pow(base, object.matSh), 1.0, object.matSh == 0.0);
            let spec = power * lights[i].srcSpec * object.matSpec;
            fragColor += spec;
        }
        // ambient term
        if (object.terms & 4u) != 0u {
            let ambi = lights[i].srcAmbi * object.matAmbi;
            fragColor += ambi;
        }
    }
    if (object.terms & 8u) != 0u {
        fragColor += object.matEmit;
    }
    return vec4<f32>(clamp(fragColor, vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}
