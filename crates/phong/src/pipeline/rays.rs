//! The ray through each pixel, which gives the fragment stage its world
//! position p without a varying (point and spot lights, shadows, `explain`
//! and the attachments need it):
//!
//! ```text
//! p = eye + w · (origin + x·dx + y·dy)     w the interpolated clip-space w
//! ```
//!
//! For gluPerspective's camera x_ndc = 2(x + ½)/W − 1 and y_ndc = 1 −
//! 2(y + ½)/H; for a calibrated one (OpenCV's K) u = fx X/Z + cx,
//! v = fy Y/Z + cy.

use glam::Vec3;

use crate::simd::{Simd, V3};

/// The world position of a fragment from its pixel and clip-space w:
/// p = eye + w · (origin + x·dx + y·dy) for pixel (x, y) (row 0 at the
/// top). For a perspective camera w is the depth along the view axis, and
/// the bracket is the ray through the pixel's centre scaled to unit depth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PixelRays {
    /// The eye, in world space.
    pub eye: Vec3,
    /// The ray through pixel (0, 0) at unit depth, less the eye.
    pub origin: Vec3,
    /// The ray's step from one column to the next.
    pub dx: Vec3,
    /// The ray's step from one row to the next (down).
    pub dy: Vec3,
}

impl PixelRays {
    /// For the camera `c` and an image `width` × `height`.
    pub fn new(c: &crate::scene::Camera, width: u32, height: u32) -> PixelRays {
        let f = (c.target - c.eye).normalize_or_zero();
        let s = f.cross(c.up).normalize_or_zero();
        let u = s.cross(f);
        if let Some(k) = c.intrinsics {
            // a calibrated camera: pixel (x, y) at unit depth is
            // f + s (x − cx)/fx − u (y − cy)/fy
            let k = k.for_size(width, height);
            let origin = f - s * (k.cx / k.fx) + u * (k.cy / k.fy);
            return PixelRays {
                eye: c.eye.as_vec3(),
                origin: origin.as_vec3(),
                dx: (s / k.fx).as_vec3(),
                dy: (-u / k.fy).as_vec3(),
            };
        }
        let t = (c.fov_y_deg.to_radians() / 2.0).tan();
        let aspect = width as f64 / height as f64;
        // x_ndc = 2(x + ½)/W − 1, y_ndc = 1 − 2(y + ½)/H
        let sx = s * (t * aspect);
        let uy = u * t;
        let origin = f + sx * (1.0 / width as f64 - 1.0) + uy * (1.0 - 1.0 / height as f64);
        PixelRays {
            eye: c.eye.as_vec3(),
            origin: origin.as_vec3(),
            dx: (sx * (2.0 / width as f64)).as_vec3(),
            dy: (uy * (-2.0 / height as f64)).as_vec3(),
        }
    }

    /// p at pixel (x, y) for clip-space w.
    #[inline]
    pub fn position(&self, x: f32, y: f32, w: f32) -> Vec3 {
        let p = self.position_at(crate::simd::Scalar, x, y, w);
        Vec3::new(p.x, p.y, p.z)
    }

    /// p at pixels (x, y) for clip-space w, one per lane: the one place
    /// the formula is written (the scalar [`PixelRays::position`] and the
    /// fused pass's shadow test give the same bits).
    #[inline(always)]
    pub fn position_at<S: Simd>(&self, s: S, x: S::F, y: S::F, w: S::F) -> V3<S::F> {
        let (e, o, dx, dy) = (self.eye, self.origin, self.dx, self.dy);
        V3 {
            x: s.splat(e.x) + (s.splat(o.x) + s.splat(dx.x) * x + s.splat(dy.x) * y) * w,
            y: s.splat(e.y) + (s.splat(o.y) + s.splat(dx.y) * x + s.splat(dy.y) * y) * w,
            z: s.splat(e.z) + (s.splat(o.z) + s.splat(dx.z) * x + s.splat(dy.z) * y) * w,
        }
    }
}
