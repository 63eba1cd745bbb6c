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
    // beyond the chapter: 1 Blinn-Phong (n·h for r·v), 2 the gate (no
    // specular where n·l ≤ 0), 4 two-sided (n flipped on back faces), 8
    // vertex colours (m_d's factor)
    extensions: u32,
    // beyond the chapter: the output transform, as phong's
    // OutputTransform::apply: exposure, then tone map (0 none, 1 Reinhard,
    // 2 ACES), then sRGB encoding where `srgb` is 1
    exposure: f32,
    toneMap: u32,
    srgb: u32,
    _pad: u32,
    // beyond the chapter: glTF's alpha mask (extensions 256; 512 where it
    // reads s_alpha): alphaFactor × the texture's alpha below alphaCutoff
    // discards the fragment; blended (extensions 1024): the same α is the
    // fragment's alpha, which the pipeline's blend state takes
    alphaFactor: f32,
    alphaCutoff: f32,
    _pad2: vec2<f32>,
}

// One light: the fragment shader's lightDir, srcDiff, srcSpec and srcAmbi
// (s_d, s_s, s_a), for as many lights as the scene has; beyond the
// chapter, point (kind 1) and spot (kind 2) lights at `position`, their
// terms scaled by 1 / (k_c + k_l d + k_q d²) and the spot's cone.
struct Light {
    lightDir: vec3<f32>,   // toward the light (directional), or the spot's axis
    kind: u32,
    srcDiff: vec3<f32>,
    cosInner: f32,
    srcSpec: vec3<f32>,
    cosOuter: f32,
    srcAmbi: vec3<f32>,
    position: vec3<f32>,
    attenuation: vec3<f32>,
    // beyond the chapter: its shadow map, where it casts shadows: x its
    // first face in `faces` + 1 (0: none), y its faces (1, or 6 for a
    // point light's cube), z texels on a side, w 1 for PCF's 3×3
    shadow: vec4<u32>,
    // the bias, [constant, slope] in texels
    shadowBias: vec4<f32>,
}

// Beyond the chapter: one shadow camera (phong's pipeline::shadow::Face):
// world to its clip space, its eye o and axis a, and the constants that
// take a stored depth back to a distance along a.
struct ShadowFace {
    viewProj: mat4x4<f32>,
    origin: vec3<f32>,
    orthographic: u32,
    axis: vec3<f32>,
    near: f32,
    far: f32,
    texel: f32,     // a texel's width: world units, or at unit depth
}

// Beyond the chapter: what a pipeline may draw, fixed when it is made (a
// pipeline-overridable constant), so that the code its draw calls cannot
// use is compiled out (a software rasterizer such as lavapipe runs both
// sides of a branch it cannot prove uniform): 1 the diffuse texture, 2
// shadow maps, 4 a normal map, 8 specular or emissive maps, 16 an alpha
// mask, 32 point or spot lights, 64 Blinn-Phong or the gate, 128 flat
// shading, 256 two-sided lighting, 512 vertex colours, 1024 an output
// transform, 2048 PCF shadows. The object's own flags still decide within.
override FEATURES: u32 = 4095u;

@group(0) @binding(0) var<uniform> object: Object;
@group(0) @binding(1) var<storage, read> lights: array<Light>;
@group(0) @binding(2) var s_tex0: texture_2d<f32>;
@group(0) @binding(3) var s_tex0_sampler: sampler;
// beyond the chapter: the specular and emissive maps, read at v_texCoord
// with the same sampler (white where the object has none)
@group(0) @binding(4) var s_specular: texture_2d<f32>;
@group(0) @binding(5) var s_emissive: texture_2d<f32>;
// and the normal map: tangent-space normals, (r, g, b) = (x, y, z), 128 = 0
@group(0) @binding(6) var s_normal: texture_2d<f32>;
// and the alpha mask's alpha, as grey
@group(0) @binding(7) var s_alpha: texture_2d<f32>;
// and the shadow cameras, and their depth buffers (one layer a face; bound
// only in the frame's pass, the shadow passes draw into them)
@group(0) @binding(8) var<storage, read> faces: array<ShadowFace>;
@group(1) @binding(0) var s_shadow: texture_depth_2d_array;

struct VertexOut {
    @builtin(position) gl_Position: vec4<f32>,
    @location(0) v_normal: vec3<f32>,
    @location(1) v_view: vec3<f32>,
    @location(2) v_texCoord: vec2<f32>,
    // beyond the chapter: p, for point and spot lights, and the vertex
    // colour
    @location(3) v_world: vec3<f32>,
    @location(4) v_colour: vec3<f32>,
}

// normalize(), but zero for a zero vector (GLSL's gives NaN; phong's CPU
// backend defines it as zero, and so does this one)
fn normalize0(v: vec3<f32>) -> vec3<f32> {
    let len2 = dot(v, v);
    return select(vec3<f32>(0.0), v * inverseSqrt(len2), len2 > 0.0);
}

// A vertex normal without direction (zero, NaN, infinite): GL's normalize
// gives NaN, which interpolation spreads over the vertex's triangles and
// which lights nothing. WGSL has no NaN to rely on, so v_normal carries a
// huge vector instead, which outweighs the other corners' unit normals
// wherever the vertex has any weight, and the fragment takes it as n = 0
// (phong's CPU backend carries the NaN).
const NO_DIRECTION: f32 = 1e30;

fn vertex_normal(n: vec3<f32>) -> vec3<f32> {
    let len2 = dot(n, n);
    return select(vec3<f32>(NO_DIRECTION), n * inverseSqrt(len2), len2 > 0.0 && len2 <= 3.4028235e38);
}

fn fragment_normal(v_normal: vec3<f32>) -> vec3<f32> {
    return select(vec3<f32>(0.0), normalize0(v_normal), dot(v_normal, v_normal) < 1e20);
}

@vertex
fn vs_main(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) texCoord: vec2<f32>,
    @location(3) colour: vec3<f32>,
) -> VertexOut {
    return chapter_vertex(position, normal, texCoord, colour);
}

// The chapter's vertex shader (an entry point cannot be called, and the
// Gouraud one below starts with it).
fn chapter_vertex(position: vec3<f32>, normal: vec3<f32>, texCoord: vec2<f32>, colour: vec3<f32>) -> VertexOut {
    var out: VertexOut;
    out.v_normal = vertex_normal(object.normalMat * normal);
    let worldPos = (object.worldMat * vec4<f32>(position, 1.0)).xyz;
    out.v_view = normalize0(object.eyePos - worldPos);
    out.v_texCoord = texCoord;
    out.v_world = worldPos;
    out.v_colour = colour;
    let clip = object.projMat * object.viewMat * object.worldMat * vec4<f32>(position, 1.0);
    // GL's clip depth runs from -w to w, wgpu's from 0 to w. And y is
    // turned over: the frame is drawn bottom row first, as GL draws into a
    // framebuffer object, so that the rasterizer's top-left rule and the
    // standard sample positions (both in framebuffer rows) fall where GL
    // puts them; it is read back the right way up.
    out.gl_Position = vec4<f32>(clip.x, -clip.y, (clip.z + clip.w) * 0.5, clip.w);
    return out;
}

// Beyond the chapter: l at p and the factor a point or spot light's terms
// are scaled by (1 for a directional light), as phong's Light::toward.
fn toward(light: Light, p: vec3<f32>) -> vec4<f32> {
    if (FEATURES & 32u) == 0u || light.kind == 0u {
        return vec4<f32>(light.lightDir, 1.0);
    }
    let toLight = light.position - p;
    let d = length(toLight);
    let l = select(vec3<f32>(0.0), toLight / d, d > 0.0);
    let a = light.attenuation;
    var factor = 1.0 / max(a.x + a.y * d + a.z * d * d, 1e-6);
    if light.kind == 2u {
        let cosTheta = -dot(l, light.lightDir);
        let lo = light.cosOuter;
        let hi = light.cosInner;
        var cone = select(0.0, 1.0, cosTheta >= lo);
        if hi > lo {
            let t = (cosTheta - lo) / (hi - lo);
            cone = select(select(0.0, t * t * (3.0 - 2.0 * t), cosTheta >= lo), 1.0, cosTheta >= hi);
        }
        factor *= cone;
    }
    return vec4<f32>(l, factor);
}

// Beyond the chapter: the shadow test (phong's LightMap::lookup), the
// share of light i that reaches p, normal n: 1 where p is no farther along
// the light camera's axis than the stored depth plus a bias, 0 where it
// is (PCF: the mean of the 3×3 texels around), 1 outside the map.
//   d = (p − o)·a    bias = t (constant + slope tan θ)    cos θ = max(|n·l|, 0.1)
fn shadow_lit(i: u32, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let light = lights[i];
    if (FEATURES & 2u) == 0u || light.shadow.x == 0u {
        return 1.0;
    }
    // a point light's cube: the face of p − position's largest component
    var k = light.shadow.x - 1u;
    if light.shadow.y == 6u {
        let d = p - light.position;
        let a = abs(d);
        if a.x >= a.y && a.x >= a.z {
            k += select(0u, 1u, d.x < 0.0);
        } else if a.y >= a.z {
            k += select(2u, 3u, d.y < 0.0);
        } else {
            k += select(4u, 5u, d.z < 0.0);
        }
    }
    let face = faces[k];
    let clip = face.viewProj * vec4<f32>(p, 1.0);
    let depth = dot(p - face.origin, face.axis);
    var l = light.lightDir;
    if (FEATURES & 32u) != 0u && light.kind != 0u {
        l = normalize0(light.position - p);
    }
    let cosTheta = max(abs(dot(n, l)), 0.1);
    let tanTheta = sqrt(max(1.0 - cosTheta * cosTheta, 0.0)) / cosTheta;
    let texel = select(face.texel * max(depth, 0.0), face.texel, face.orthographic != 0u);
    let bias = texel * (light.shadowBias.x + light.shadowBias.y * tanTheta);
    let size = f32(light.shadow.z);
    let invW = 1.0 / clip.w;
    let u = (clip.x * invW + 1.0) * 0.5 * size;
    let v = (1.0 - clip.y * invW) * 0.5 * size;
    if !(clip.w > 0.0 && u >= 0.0 && v >= 0.0 && u < size && v < size) {
        return 1.0;
    }
    let threshold = depth - bias;
    let at = vec2<i32>(i32(u), i32(v));
    if (FEATURES & 2048u) == 0u || light.shadow.w == 0u {
        return select(0.0, 1.0, threshold <= stored_depth(face, k, at, light.shadow.z));
    }
    var count = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            count += select(0.0, 1.0, threshold <= stored_depth(face, k, at + vec2<i32>(dx, dy), light.shadow.z));
        }
    }
    return count / 9.0;
}

// d_s: the depth stored at texel t of face k, taken back to a distance
// along its axis; beyond any depth outside the map or where nothing was
// drawn.
fn stored_depth(face: ShadowFace, k: u32, t: vec2<i32>, size: u32) -> f32 {
    let nothing = 3.0e38;
    if any(t < vec2<i32>(0)) || any(t >= vec2<i32>(i32(size))) {
        return nothing;
    }
    let z = textureLoad(s_shadow, t, k, 0);
    if z >= 1.0 {
        return nothing;
    }
    let n = face.near;
    let f = face.far;
    if face.orthographic != 0u {
        return n + z * (f - n);
    }
    // z = f (d − n) / (d (f − n)), the perspective projection's
    return n * f / (f - z * (f - n));
}

// One light's terms at a surface point: the diffuse light max(n·l, 0) s_d
// (times m_d it is the diffuse term), the specular and ambient terms, and
// the factor they are scaled by (1 for a directional light). The chapter's
// fragment shader computes these for its one light; here they are written
// once for every light, and for the Gouraud vertex shader too.
struct Terms {
    diffuseLight: vec3<f32>,
    spec: vec3<f32>,
    ambi: vec3<f32>,
    factor: f32,
}

fn light_terms(i: u32, normal: vec3<f32>, view: vec3<f32>, p: vec3<f32>, matSpec: vec3<f32>) -> Terms {
    var t: Terms;
    // normalised once, with the scene (a directional light's)
    let toward_p = toward(lights[i], p);
    let light = toward_p.xyz;
    t.factor = toward_p.w;
    // diffuse term (its light; m_d is the caller's)
    if (object.terms & 1u) != 0u {
        t.diffuseLight = max(dot(normal, light), 0.0) * lights[i].srcDiff;
    }
    // specular term
    if (object.terms & 2u) != 0u {
        // (an n without direction reflects nothing: GL's NaN lights nothing)
        let refl = select(vec3<f32>(0.0), 2.0 * normal * dot(normal, light) - light, dot(normal, normal) > 0.0);
        var base = max(dot(refl, view), 0.0);
        if (FEATURES & 64u) != 0u && (object.extensions & 1u) != 0u {
            base = max(dot(normal, normalize0(light + view)), 0.0); // Blinn-Phong: n·h
        }
        // pow(0, 0) is 0, as GL's pow gives it on llvmpipe (WGSL leaves it
        // undefined): at sh = 0 the specular is 1 where the base is above 0
        let power = select(pow(base, object.matSh), select(0.0, 1.0, base > 0.0), object.matSh == 0.0);
        t.spec = power * lights[i].srcSpec * matSpec;
        if (FEATURES & 64u) != 0u && (object.extensions & 2u) != 0u && !(dot(normal, light) > 0.0) {
            t.spec = vec3<f32>(0.0); // the gate
        }
    }
    // ambient term
    if (object.terms & 4u) != 0u {
        t.ambi = lights[i].srcAmbi * object.matAmbi;
    }
    return t;
}

// m_d: the texture, or the material; times the vertex colour where drawn.
fn mat_diff(in: VertexOut) -> vec3<f32> {
    // the texture is sampled in uniform control flow (WGSL asks it), then
    // used where the object has one
    var matDiff = object.matDiff;
    if (FEATURES & 1u) != 0u {
        let texel = textureSample(s_tex0, s_tex0_sampler, in.v_texCoord).rgb;
        matDiff = select(object.matDiff, texel, object.useTexture != 0u);
    }
    if (FEATURES & 512u) != 0u && (object.extensions & 8u) != 0u {
        matDiff *= in.v_colour; // beyond the chapter: vertex colours
    }
    return matDiff;
}

// Beyond the chapter: glTF's MASK, GL's `discard` before the depth write.
fn alpha_test(in: VertexOut) {
    if (FEATURES & 16u) == 0u {
        return;
    }
    let a = textureSample(s_alpha, s_tex0_sampler, in.v_texCoord).r;
    if (object.extensions & 256u) != 0u {
        let alpha = select(object.alphaFactor, object.alphaFactor * a, (object.extensions & 512u) != 0u);
        if alpha < object.alphaCutoff {
            discard;
        }
    }
}

// Beyond the chapter: a blended surface's α (glTF's BLEND, an MTL's d);
// 1 for an opaque one.
fn opacity(in: VertexOut) -> f32 {
    if (FEATURES & 16u) == 0u || (object.extensions & 1024u) == 0u {
        return 1.0;
    }
    let a = textureSample(s_alpha, s_tex0_sampler, in.v_texCoord).r;
    return clamp(select(object.alphaFactor, object.alphaFactor * a, (object.extensions & 512u) != 0u), 0.0, 1.0);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    alpha_test(in);
    let matDiff = mat_diff(in);
    // beyond the chapter: m_s times the specular map's grey level, m_e
    // times the emissive map
    var matSpec = object.matSpec;
    var matEmit = object.matEmit;
    if (FEATURES & 8u) != 0u {
        let grey = textureSample(s_specular, s_tex0_sampler, in.v_texCoord).rgb;
        let glow = textureSample(s_emissive, s_tex0_sampler, in.v_texCoord).rgb;
        if (object.extensions & 32u) != 0u {
            matSpec *= (grey.r + grey.g + grey.b) / 3.0;
        }
        if (object.extensions & 64u) != 0u {
            matEmit *= glow;
        }
    }
    var normal = fragment_normal(in.v_normal);
    if (FEATURES & 128u) != 0u && (object.extensions & 16u) != 0u {
        // flat shading (beyond the chapter): the face's own normal, from
        // how p changes across the pixel quad, turned to the side the
        // vertex normals face (none where they have no direction)
        let face = normalize0(cross(dpdx(in.v_world), dpdy(in.v_world)));
        normal = select(select(face, -face, dot(face, normal) < 0.0), vec3<f32>(0.0), dot(normal, normal) == 0.0);
    }
    if (FEATURES & 4u) != 0u && (object.extensions & 128u) != 0u {
        // beyond the chapter: a normal map in the cotangent frame
        // (Schüler's) of p and v_texCoord; the frame is drawn bottom row
        // first, so dpdy is GL's dFdy
        let c = textureSample(s_normal, s_tex0_sampler, in.v_texCoord).rgb;
        let m = clamp((c * 255.0 - vec3<f32>(128.0)) / 127.0, vec3<f32>(-1.0), vec3<f32>(1.0));
        let dp1 = dpdx(in.v_world);
        let dp2 = dpdy(in.v_world);
        let duv1 = dpdx(in.v_texCoord);
        let duv2 = dpdy(in.v_texCoord);
        let dp2perp = cross(dp2, normal);
        let dp1perp = cross(normal, dp1);
        let t = dp2perp * duv1.x + dp1perp * duv2.x;
        let b = dp2perp * duv1.y + dp1perp * duv2.y;
        let scale = max(dot(t, t), dot(b, b));
        // (an n without direction gets none from the map)
        if scale > 0.0 && dot(normal, normal) > 0.0 {
            let inv = inverseSqrt(scale);
            normal = normalize0(t * inv * m.x + b * inv * m.y + normal * m.z);
        }
    }
    if (FEATURES & 256u) != 0u && (object.extensions & 4u) != 0u && !front {
        normal = -normal; // two-sided: a back face lit as its front
    }
    let view = normalize0(in.v_view);
    var fragColor = vec3<f32>(0.0);
    for (var i = 0u; i < object.lightCount; i++) {
        let t = light_terms(i, normal, view, in.v_world, matSpec);
        let diff = t.diffuseLight * matDiff;
        // beyond the chapter: a shadow takes the diffuse and specular
        // terms, never the ambient one
        let lit = shadow_lit(i, in.v_world, normal);
        fragColor += ((diff + t.spec) * lit + t.ambi) * t.factor;
    }
    if (object.terms & 8u) != 0u {
        fragColor += matEmit;
    }
    return vec4<f32>(to_target(fragColor).rgb, opacity(in));
}

// Beyond the chapter: Gouraud shading. The model at each vertex, its
// diffuse light D and the rest S carried in v_normal and v_view; per
// fragment D ⊗ m_d + S (GL_MODULATE).
@vertex
fn vs_gouraud(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) texCoord: vec2<f32>,
    @location(3) colour: vec3<f32>,
) -> VertexOut {
    var out = chapter_vertex(position, normal, texCoord, colour);
    out.v_normal = fragment_normal(out.v_normal); // 0 without direction
    var d = vec3<f32>(0.0);
    var rest = vec3<f32>(0.0);
    for (var i = 0u; i < object.lightCount; i++) {
        let t = light_terms(i, out.v_normal, out.v_view, out.v_world, object.matSpec);
        let lit = shadow_lit(i, out.v_world, out.v_normal);
        d += t.diffuseLight * lit * t.factor;
        rest += (t.spec * lit + t.ambi) * t.factor;
    }
    if (object.terms & 8u) != 0u {
        rest += object.matEmit;
    }
    out.v_normal = d;
    out.v_view = rest;
    return out;
}

// Beyond the chapter: the shadow pass, the casters' depth seen from light
// camera `face` (drawn as instance `face`): no colour, the alpha mask's
// discard only. Not turned over: the map's row 0 is its top, as the CPU's.
@vertex
fn vs_shadow(
    @location(0) position: vec3<f32>,
    @location(2) texCoord: vec2<f32>,
    @builtin(instance_index) face: u32,
) -> VertexOut {
    var out: VertexOut;
    out.v_texCoord = texCoord;
    let clip = faces[face].viewProj * object.worldMat * vec4<f32>(position, 1.0);
    out.gl_Position = vec4<f32>(clip.x, clip.y, (clip.z + clip.w) * 0.5, clip.w);
    return out;
}

@fragment
fn fs_shadow(in: VertexOut) {
    alpha_test(in);
}

@fragment
fn fs_gouraud(in: VertexOut) -> @location(0) vec4<f32> {
    alpha_test(in);
    let colour = in.v_normal * mat_diff(in) + in.v_view;
    return vec4<f32>(to_target(colour).rgb, opacity(in));
}

// fragColor as the RGBA8 target takes it: after the output transform,
// clamped to [0, 1] (the clamp a UNORM target makes anyway, written out).
fn to_target(colour: vec3<f32>) -> vec4<f32> {
    return vec4<f32>(clamp(output(colour), vec3<f32>(0.0), vec3<f32>(1.0)), 1.0);
}

// Beyond the chapter: exposure, tone map and sRGB encoding.
fn output(colour: vec3<f32>) -> vec3<f32> {
    if (FEATURES & 1024u) == 0u {
        return colour;
    }
    var c = colour * object.exposure;
    if object.toneMap == 1u {
        c = max(c, vec3<f32>(0.0));
        c = c / (vec3<f32>(1.0) + c);
    } else if object.toneMap == 2u {
        c = max(c, vec3<f32>(0.0));
        c = min((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14), vec3<f32>(1.0));
    }
    if object.srgb == 1u {
        c = clamp(c, vec3<f32>(0.0), vec3<f32>(1.0));
        c = select(1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055, 12.92 * c, c <= vec3<f32>(0.0031308));
    }
    return c;
}
