//! Vertex stage: the chapter's per-fragment-lighting vertex shader, run once
//! per vertex.
//!
//! ```text
//! gl_Position = projMat · viewMat · worldMat · (p, 1)
//! v_normal    = normalize(transpose(inverse(mat3(worldMat))) · n)
//! v_view      = normalize(eyePos − (worldMat · (p, 1)).xyz)
//! v_texCoord  = texCoord
//! ```
//!
//! The normal goes by the inverse transpose so that it stays perpendicular to
//! the surface under non-uniform scaling. Both matrices depend only on the
//! scene, so [`Uniforms`] computes them once (in f64), not per vertex.
//!
//! A normal without direction (zero, NaN or infinite, or any normal under a
//! singular world matrix) has no `normalize`: GL's is NaN, and interpolation
//! spreads it over every fragment of the vertex's triangles, which the
//! model then leaves unlit (ambient and emissive only: both `max(…, 0.0)`
//! give 0). phong does the same: `v_normal` is NaN, the fragment stage's
//! normalize makes n = 0, and an n of 0 reflects nothing
//! ([`lighting::facing`]).
//!
//! For Gouraud shading (not the chapter's) the lighting is done here, per
//! vertex: `v_normal` and `v_view` then carry D and S of
//! [`lighting::phong_split`], and the fragment stage computes D ⊗ m_d + S.
//!
//! A mesh's vertex colours (not the chapter's) pass through like
//! `v_texCoord`, as the varying `colour`.

use std::ops::{Add, Mul};

use glam::{DMat3, DMat4, DVec3, Mat3, Mat4, Vec2, Vec3, Vec4};
use rayon::prelude::*;

use super::shadow::ShadowMaps;
use crate::lighting::{self, Model, Surface};
use crate::mesh::Mesh;
use crate::simd::Scalar;

/// The vertex shader's outputs that the rasterizer interpolates (`out` in
/// GLSL, `in` in the fragment shader).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Varyings {
    /// `v_normal`: world-space normal.
    pub normal: Vec3,
    /// `v_view`: world-space view vector, toward the eye.
    pub view: Vec3,
    /// `v_texCoord`.
    pub uv: Vec2,
    /// Beyond the chapter: the vertex colour (m_d's factor), where the
    /// draw call has them; zero otherwise.
    pub colour: Vec3,
}

impl Add for Varyings {
    type Output = Varyings;
    #[inline]
    fn add(self, o: Varyings) -> Varyings {
        Varyings {
            normal: self.normal + o.normal,
            view: self.view + o.view,
            uv: self.uv + o.uv,
            colour: self.colour + o.colour,
        }
    }
}

impl Mul<f32> for Varyings {
    type Output = Varyings;
    #[inline]
    fn mul(self, k: f32) -> Varyings {
        Varyings { normal: self.normal * k, view: self.view * k, uv: self.uv * k, colour: self.colour * k }
    }
}

/// A vertex after the vertex stage: `gl_Position` in clip space and its
/// varyings.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClipVertex {
    /// `gl_Position`: the vertex in clip space.
    pub position: Vec4,
    /// What the fragment stage interpolates.
    pub varyings: Varyings,
}

impl ClipVertex {
    /// The point a fraction `t` of the way from `self` to `o`, every
    /// component linear in clip space.
    #[inline]
    pub fn lerp(&self, o: &ClipVertex, t: f32) -> ClipVertex {
        ClipVertex { position: self.position.lerp(o.position, t), varyings: self.varyings * (1.0 - t) + o.varyings * t }
    }
}

/// The vertex shader's uniforms, with the products it needs made once.
#[derive(Clone, Copy, Debug)]
pub struct Uniforms {
    /// `worldMat`.
    pub world: Mat4,
    /// transpose(inverse(mat3(worldMat))).
    pub normal_matrix: Mat3,
    /// projMat · viewMat · worldMat.
    pub world_view_proj: Mat4,
    /// EYE, `eyePos`.
    pub eye: Vec3,
}

impl Uniforms {
    /// The uniforms of an object with world matrix `world`, seen by `view` and `proj` from `eye`.
    pub fn new(world: DMat4, view: DMat4, proj: DMat4, eye: DVec3) -> Uniforms {
        let m3 = DMat3::from_mat4(world);
        // A singular world matrix (a zero scale) has no inverse; its
        // normals are then undefined: zero, which has no direction.
        let normal_matrix = if m3.determinant().abs() > 0.0 { m3.inverse().transpose() } else { DMat3::ZERO };
        Uniforms {
            world: world.as_mat4(),
            normal_matrix: normal_matrix.as_mat3(),
            world_view_proj: (proj * view * world).as_mat4(),
            eye: eye.as_vec3(),
        }
    }
}

/// The vertex shader for one vertex.
#[inline]
pub fn shade_vertex(u: &Uniforms, position: Vec3, normal: Vec3, uv: Vec2) -> ClipVertex {
    let p = position.extend(1.0);
    let world_pos = (u.world * p).truncate();
    ClipVertex {
        position: u.world_view_proj * p,
        varyings: Varyings {
            normal: (u.normal_matrix * normal).try_normalize().unwrap_or(Vec3::NAN),
            view: (u.eye - world_pos).normalize_or_zero(),
            uv,
            colour: Vec3::ZERO,
        },
    }
}

/// The vertex shader of Gouraud shading: the chapter's outputs, then the
/// lighting at the vertex, its D and S in place of the normal and view.
#[inline]
pub fn shade_vertex_gouraud(
    u: &Uniforms,
    model: &Model,
    shadows: Option<&ShadowMaps>,
    position: Vec3,
    normal: Vec3,
    uv: Vec2,
) -> ClipVertex {
    let mut v = shade_vertex(u, position, normal, uv);
    let p = (u.world * position.extend(1.0)).truncate();
    // (a vertex normal without direction: n = 0 here, unlit but finite)
    if v.varyings.normal.is_nan() {
        v.varyings.normal = Vec3::ZERO;
    }
    let one = glam::Vec3::ONE.into();
    // shadows, where lights cast them, tested at the vertex too
    let lit = match shadows {
        Some(maps) if model.shadowed() => Some(maps.lit(model, p, v.varyings.normal)),
        _ => None,
    };
    let at = Surface {
        n: v.varyings.normal.into(),
        v: v.varyings.view.into(),
        p: Some(p.into()),
        m_d: one,
        maps: None,
        lit,
    };
    let (d, s) = lighting::phong_split(Scalar, model, &at);
    v.varyings.normal = d.into();
    v.varyings.view = s.into();
    v
}

/// Runs the vertex stage over every vertex of `mesh`, in parallel, into
/// `out`; the model evaluated per vertex when `gouraud` is given (Gouraud
/// shading), with the frame's shadow maps where lights cast shadows.
pub fn run_gouraud(
    u: &Uniforms,
    gouraud: Option<&Model>,
    shadows: Option<&ShadowMaps>,
    mesh: &Mesh,
    out: &mut Vec<ClipVertex>,
) {
    let Some(model) = gouraud else {
        return run(u, mesh, out);
    };
    fill_parallel(out, mesh.positions.len(), |k| {
        let uv = mesh.texcoords.get(k).copied().unwrap_or(Vec2::ZERO);
        let mut v = shade_vertex_gouraud(u, model, shadows, mesh.positions[k], mesh.normals[k], uv);
        v.varyings.colour = mesh.colours.get(k).copied().unwrap_or_default();
        v
    });
}

/// Runs the vertex stage over every vertex of `mesh`, in parallel, into `out`.
pub fn run(u: &Uniforms, mesh: &Mesh, out: &mut Vec<ClipVertex>) {
    fill_parallel(out, mesh.positions.len(), |k| {
        let uv = mesh.texcoords.get(k).copied().unwrap_or(Vec2::ZERO);
        let mut v = shade_vertex(u, mesh.positions[k], mesh.normals[k], uv);
        // beyond the chapter: a vertex colour, passed through as uv is
        v.varyings.colour = mesh.colours.get(k).copied().unwrap_or_default();
        v
    });
}

/// The vertex stage's `gl_Position` alone for every vertex of `mesh`, in
/// parallel, into `out` (the varyings left zero): what a shadow map's
/// depth pass needs of it.
pub fn run_positions(u: &Uniforms, mesh: &Mesh, out: &mut Vec<ClipVertex>) {
    fill_parallel(out, mesh.positions.len(), |k| ClipVertex {
        position: u.world_view_proj * mesh.positions[k].extend(1.0),
        varyings: Varyings::default(),
    });
}

/// `out` = `f(0), f(1), …, f(n − 1)`, computed in parallel chunks, each
/// element written once (not first cleared to a default and then
/// overwritten: at a few nanoseconds per vertex, that doubled the
/// memory written).
pub fn fill_parallel<T: Send>(out: &mut Vec<T>, n: usize, f: impl Fn(usize) -> T + Sync) {
    const CHUNK: usize = 4096;
    out.clear();
    out.reserve(n);
    out.spare_capacity_mut()[..n].par_chunks_mut(CHUNK).enumerate().for_each(|(c, chunk)| {
        for (i, v) in chunk.iter_mut().enumerate() {
            v.write(f(c * CHUNK + i));
        }
    });
    // SAFETY: the loop above wrote each of the first n elements (a panic in
    // `f` propagates before this line, leaving the length at 0).
    unsafe { out.set_len(n) };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normals_use_the_inverse_transpose() {
        // Squash y by 4: a 45° slope's normal must tilt toward y, not away.
        let world = DMat4::from_scale(DVec3::new(1.0, 0.25, 1.0));
        let u = Uniforms::new(world, DMat4::IDENTITY, DMat4::IDENTITY, DVec3::ZERO);
        let n = Vec3::new(1.0, 1.0, 0.0).normalize();
        let v = shade_vertex(&u, Vec3::ZERO, n, Vec2::ZERO);
        let want = Vec3::new(1.0, 4.0, 0.0).normalize();
        assert!((v.varyings.normal - want).length() < 1e-6, "{:?}", v.varyings.normal);
    }

    #[test]
    fn view_vector_points_from_the_surface_to_the_eye() {
        let u = Uniforms::new(
            DMat4::from_translation(DVec3::new(0.0, 0.0, -2.0)),
            DMat4::IDENTITY,
            DMat4::IDENTITY,
            DVec3::new(0.0, 3.0, 2.0),
        );
        let v = shade_vertex(&u, Vec3::ZERO, Vec3::Z, Vec2::new(0.25, 0.5));
        assert!((v.varyings.view - Vec3::new(0.0, 0.6, 0.8)).length() < 1e-6);
        assert_eq!(v.varyings.uv, Vec2::new(0.25, 0.5));
        assert_eq!(v.position, Vec4::new(0.0, 0.0, -2.0, 1.0));
    }
}
