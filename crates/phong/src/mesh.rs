//! Indexed triangle meshes, as every loader hands them to the renderer.

use std::collections::HashMap;
use std::sync::{Arc, Weak};

use glam::{Vec2, Vec3};

/// Triangles over shared vertices; each vertex has a position, a normal and,
/// when the file has them, texture coordinates (the vertex shader's
/// `position`, `normal` and `texCoord` attributes).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions, in model space.
    pub positions: Vec<Vec3>,
    /// One per position; not necessarily unit length (the shaders normalise).
    pub normals: Vec<Vec3>,
    /// One per position, or empty when the file has none: m_d then comes
    /// from the material's `diffuse`.
    pub texcoords: Vec<Vec2>,
    /// Counter-clockwise triangles, as indices into the vertex arrays.
    pub triangles: Vec<[u32; 3]>,
    /// One linear RGB colour per position, or empty when the file has
    /// none (scans, `v x y z r g b`, glTF's `COLOR_0`): m_d at each vertex
    /// where the object draws them ([`crate::scene::ObjectOptions::vertex_colours`]).
    pub colours: Vec<Vec3>,
}

impl Mesh {
    /// Whether every vertex has a texture coordinate.
    pub fn has_texcoords(&self) -> bool {
        !self.texcoords.is_empty()
    }

    /// Whether every vertex has a colour.
    pub fn has_colours(&self) -> bool {
        !self.colours.is_empty()
    }

    /// The smallest and largest corner of the box around the referenced
    /// vertices, or `None` for a mesh without triangles.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let mut it = self.triangles.iter().flatten().map(|&i| self.positions[i as usize]);
        let first = it.next()?;
        Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
    }

    /// Checks the invariants the renderer relies on: array lengths agree and
    /// every index is in range. Loaders call it; its message says what is off.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.positions.len();
        if self.normals.len() != n {
            return Err(format!("{} normals for {} vertices", self.normals.len(), n));
        }
        if !self.texcoords.is_empty() && self.texcoords.len() != n {
            return Err(format!("{} texture coordinates for {} vertices", self.texcoords.len(), n));
        }
        if !self.colours.is_empty() && self.colours.len() != n {
            return Err(format!("{} vertex colours for {} vertices", self.colours.len(), n));
        }
        if self.triangles.is_empty() {
            return Err("the mesh has no triangles".into());
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
                return Err(format!("triangle {t} uses vertex {i}, but there are only {n} vertices"));
            }
        }
        Ok(())
    }
}

/// Smooth, area-weighted vertex normals: at each vertex, the normalised sum of
/// the unnormalised face normals (edge cross products, whose length is twice
/// the triangle's area) of the triangles that use it. A vertex that no
/// triangle with area uses gets a zero normal.
pub fn smooth_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sum = vec![glam::DVec3::ZERO; positions.len()];
    for &[a, b, c] in triangles {
        let (pa, pb, pc) =
            (positions[a as usize].as_dvec3(), positions[b as usize].as_dvec3(), positions[c as usize].as_dvec3());
        let face = (pb - pa).cross(pc - pa);
        for i in [a, b, c] {
            sum[i as usize] += face;
        }
    }
    sum.into_iter().map(|s| s.normalize_or_zero().as_vec3()).collect()
}

/// Meshes' [`Mesh::bounds`], found once per mesh: a frame that asks for
/// every object's box would otherwise walk every triangle each time.
/// Keyed by the mesh's address, with a `Weak` that keeps the address from
/// being reused and the mesh from being changed (`Arc::get_mut` gives
/// nothing while a `Weak` exists; `Arc::make_mut` moves it).
#[derive(Debug, Default)]
pub struct KnownBounds {
    known: HashMap<usize, (Weak<Mesh>, Option<Bounds>)>,
    /// How many entries before those of dropped meshes are let go.
    prune_at: usize,
}

/// A box's smallest and largest corner.
type Bounds = (Vec3, Vec3);

impl KnownBounds {
    /// `mesh.bounds()`, found the first time it is asked for. (The `Weak`
    /// keeps the allocation, so an entry at a live mesh's address is that
    /// mesh's.)
    pub fn of(&mut self, mesh: &Arc<Mesh>) -> Option<Bounds> {
        let key = Arc::as_ptr(mesh) as usize;
        if let Some((_, bounds)) = self.known.get(&key) {
            return *bounds;
        }
        // (the entries of meshes dropped since, let go as the map doubles)
        if self.known.len() >= self.prune_at {
            self.known.retain(|_, (weak, _)| weak.strong_count() > 0);
            self.prune_at = 2 * self.known.len().max(32);
        }
        let bounds = mesh.bounds();
        self.known.insert(key, (Arc::downgrade(mesh), bounds));
        bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_normal_weights_by_area() {
        // A vertex shared by a big triangle in the z = 0 plane and a small one
        // in the x = 0 plane: the normal leans toward the big one's.
        let p = vec![
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let n = smooth_normals(&p, &[[0, 1, 2], [0, 4, 3]]);
        // face normals: (0,0,4) and (1,0,0)·1 → sum (1, 0, 4)
        let want = Vec3::new(1.0, 0.0, 4.0).normalize();
        assert!((n[0] - want).length() < 1e-6, "{:?}", n[0]);
        assert!((n[1] - Vec3::Z).length() < 1e-6);
    }
}
