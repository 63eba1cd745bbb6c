//! Clipping in homogeneous clip space, before the divide by w.
//!
//! A clip-space point (x, y, z, w) is kept when
//!
//! ```text
//!       −w ≤ z ≤ w        the near and far planes, as GL clips them
//!   −g·w ≤ x, y ≤ g·w     a guard band g viewports wide
//! ```
//!
//! The near plane is what makes triangles that cross or sit behind the eye
//! come out right: behind the eye w < 0, and dividing by it would fold the
//! triangle through infinity. The guard band is wider than the screen, so
//! triangles are almost never cut at the sides (the rasterizer's bounding box
//! does that for free), yet every window coordinate that reaches the
//! rasterizer fits its fixed-point format.
//!
//! Triangles wholly inside pass untouched; triangles wholly outside one plane
//! are dropped; the rest are cut by Sutherland–Hodgman into a convex polygon
//! of at most 9 vertices. Every varying is interpolated linearly in clip space
//! along the cut edges, which is exact: perspective-correct attributes are
//! linear in clip space.

use glam::Vec4;

use super::vertex::ClipVertex;

/// The clip planes as vectors P with P·(x, y, z, w) ≥ 0 inside.
#[derive(Clone, Copy, Debug)]
pub struct ClipPlanes {
    planes: [Vec4; 6],
}

impl ClipPlanes {
    /// Near, far, and the guard band `gx`, `gy` (in viewport widths and
    /// heights, measured from the centre) at the sides.
    pub fn new(gx: f32, gy: f32) -> ClipPlanes {
        ClipPlanes {
            planes: [
                Vec4::new(0.0, 0.0, 1.0, 1.0),  // near: z ≥ −w
                Vec4::new(0.0, 0.0, -1.0, 1.0), // far: z ≤ w
                Vec4::new(1.0, 0.0, 0.0, gx),   // left
                Vec4::new(-1.0, 0.0, 0.0, gx),  // right
                Vec4::new(0.0, 1.0, 0.0, gy),   // bottom
                Vec4::new(0.0, -1.0, 0.0, gy),  // top
            ],
        }
    }

    /// One bit per plane the point is outside of (all set for a point with
    /// a NaN or infinite coordinate).
    #[inline]
    pub fn outcode(&self, p: Vec4) -> u32 {
        if !p.is_finite() {
            return 0x3f;
        }
        let mut code = 0;
        for (i, plane) in self.planes.iter().enumerate() {
            // NaN compares as neither, and counts as outside
            if plane.dot(p).partial_cmp(&0.0).is_none_or(|o| o.is_lt()) {
                code |= 1 << i;
            }
        }
        code
    }
}

/// A convex polygon, the result of clipping one triangle.
#[derive(Clone, Debug)]
pub struct Polygon {
    vertices: [ClipVertex; Polygon::MAX],
    len: usize,
}

impl Default for Polygon {
    fn default() -> Self {
        Polygon { vertices: [ClipVertex::default(); Polygon::MAX], len: 0 }
    }
}

impl Polygon {
    /// A triangle cut by six planes has at most 3 + 6 vertices.
    pub const MAX: usize = 9;

    /// The clipped polygon's vertices, in order.
    pub fn vertices(&self) -> &[ClipVertex] {
        &self.vertices[..self.len]
    }

    fn push(&mut self, v: ClipVertex) {
        // Cannot overflow for a convex input; the check keeps it so even for
        // degenerate (NaN-free but collinear) ones.
        if self.len < Polygon::MAX {
            self.vertices[self.len] = v;
            self.len += 1;
        }
    }
}

/// Clips a triangle whose vertices have outcodes `codes`; the polygon that
/// remains (possibly empty) goes into `out`. Returns false when nothing
/// remains.
pub fn clip_triangle(tri: &[ClipVertex; 3], codes: [u32; 3], planes: &ClipPlanes, out: &mut Polygon) -> bool {
    out.len = 0;
    if tri.iter().any(|v| !v.position.is_finite()) {
        return false;
    }
    if codes[0] & codes[1] & codes[2] != 0 {
        return false; // all three outside the same plane
    }
    out.vertices[..3].copy_from_slice(tri);
    out.len = 3;
    if codes[0] | codes[1] | codes[2] == 0 {
        return true; // wholly inside: the common case
    }
    let mut scratch = Polygon::default();
    for (i, plane) in planes.planes.iter().enumerate() {
        if (codes[0] | codes[1] | codes[2]) & (1 << i) == 0 {
            continue;
        }
        std::mem::swap(out, &mut scratch);
        out.len = 0;
        let input = scratch.vertices();
        for (k, a) in input.iter().enumerate() {
            let b = &input[(k + 1) % input.len()];
            let (da, db) = (plane.dot(a.position), plane.dot(b.position));
            if da >= 0.0 {
                out.push(*a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                // The crossing, always computed from the inside vertex so
                // that a shared edge is cut at the same point in both
                // triangles.
                let v = if da >= 0.0 { a.lerp(b, da / (da - db)) } else { b.lerp(a, db / (db - da)) };
                out.push(v);
            }
        }
        if out.len < 3 {
            out.len = 0;
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32, w: f32) -> ClipVertex {
        ClipVertex { position: Vec4::new(x, y, z, w), ..Default::default() }
    }

    #[test]
    fn inside_passes_outside_vanishes() {
        let planes = ClipPlanes::new(2.0, 2.0);
        let mut p = Polygon::default();
        let inside = [v(0.0, 0.0, 0.0, 1.0), v(0.5, 0.0, 0.0, 1.0), v(0.0, 0.5, 0.0, 1.0)];
        assert!(clip_triangle(&inside, inside.map(|v| planes.outcode(v.position)), &planes, &mut p));
        assert_eq!(p.vertices(), &inside);
        let behind = [v(0.0, 0.0, 2.0, -1.0), v(0.5, 0.0, 2.0, -1.0), v(0.0, 0.5, 2.0, -1.0)];
        assert!(!clip_triangle(&behind, behind.map(|v| planes.outcode(v.position)), &planes, &mut p));
        let nan = [v(f32::NAN, 0.0, 0.0, 1.0), v(0.5, 0.0, 0.0, 1.0), v(0.0, 0.5, 0.0, 1.0)];
        assert!(!clip_triangle(&nan, nan.map(|v| planes.outcode(v.position)), &planes, &mut p));
    }

    #[test]
    fn near_plane_cut_keeps_z_at_minus_w() {
        let planes = ClipPlanes::new(2.0, 2.0);
        let mut p = Polygon::default();
        // one vertex behind the near plane: the result is a quad
        let t = [v(0.0, 0.0, 0.0, 1.0), v(0.5, 0.0, 0.0, 1.0), v(0.0, 0.0, -3.0, 1.0)];
        assert!(clip_triangle(&t, t.map(|v| planes.outcode(v.position)), &planes, &mut p));
        assert_eq!(p.vertices().len(), 4);
        for c in p.vertices() {
            assert!(c.position.z >= -c.position.w - 1e-6);
        }
    }
}
