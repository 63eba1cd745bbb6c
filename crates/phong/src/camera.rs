//! The camera: `viewMat` by gluLookAt and `projMat` by gluPerspective,
//! computed in f64 as the GLU man pages give them.

use glam::{DMat4, DVec3, DVec4};

/// gluLookAt(eye, target, up): world space to eye space, the camera at the
/// origin looking down −z with `up` projected to +y.
pub fn look_at(eye: DVec3, target: DVec3, up: DVec3) -> DMat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    // rows s, u, −f; then translate by −eye
    DMat4::from_cols(
        DVec4::new(s.x, u.x, -f.x, 0.0),
        DVec4::new(s.y, u.y, -f.y, 0.0),
        DVec4::new(s.z, u.z, -f.z, 0.0),
        DVec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// gluPerspective(fovy, aspect, near, far): eye space to clip space, with
/// clip z in [−w, w] between the near and far planes.
pub fn perspective(fov_y_deg: f64, aspect: f64, near: f64, far: f64) -> DMat4 {
    let f = 1.0 / (fov_y_deg.to_radians() / 2.0).tan();
    DMat4::from_cols(
        DVec4::new(f / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, (far + near) / (near - far), -1.0),
        DVec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
    )
}

/// The projection of a calibrated camera (OpenCV's K: fx, fy, cx, cy in
/// pixels, pixel centres at whole numbers) for an image of `width` ×
/// `height`, with gluPerspective's depth mapping: eye-space x, y (y up,
/// looking down −z) land at NDC x = 2(fx x/(−z) + cx + ½)/W − 1 and
/// y = 1 − 2(fy (−y)/(−z) + cy + ½)/H, rows counted from the top.
#[allow(clippy::too_many_arguments)]
pub fn from_intrinsics(fx: f64, fy: f64, cx: f64, cy: f64, width: u32, height: u32, near: f64, far: f64) -> DMat4 {
    let (w, h) = (width as f64, height as f64);
    DMat4::from_cols(
        DVec4::new(2.0 * fx / w, 0.0, 0.0, 0.0),
        DVec4::new(0.0, 2.0 * fy / h, 0.0, 0.0),
        DVec4::new(1.0 - 2.0 * (cx + 0.5) / w, 2.0 * (cy + 0.5) / h - 1.0, (far + near) / (near - far), -1.0),
        DVec4::new(0.0, 0.0, 2.0 * far * near / (near - far), 0.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_at_puts_target_on_the_negative_z_axis() {
        let v = look_at(DVec3::new(1.0, 2.0, 3.0), DVec3::new(1.0, 2.0, -1.0), DVec3::Y);
        let t = v.transform_point3(DVec3::new(1.0, 2.0, -1.0));
        assert!((t - DVec3::new(0.0, 0.0, -4.0)).length() < 1e-12);
    }

    #[test]
    fn perspective_maps_near_and_far_to_minus_and_plus_one() {
        let p = perspective(60.0, 1.5, 0.5, 10.0);
        for (z, want) in [(-0.5, -1.0), (-10.0, 1.0)] {
            let c = p * DVec4::new(0.0, 0.0, z, 1.0);
            assert!((c.z / c.w - want).abs() < 1e-12);
        }
        // the top of the frustum at the near plane maps to y = 1
        let top = 0.5 * (30f64).to_radians().tan();
        let c = p * DVec4::new(0.0, top, -0.5, 1.0);
        assert!((c.y / c.w - 1.0).abs() < 1e-12);
    }

    #[test]
    fn intrinsics_put_a_point_where_opencv_does() {
        let (fx, fy, cx, cy, w, h) = (500.0, 420.0, 300.2, 190.7, 640, 400);
        let p = from_intrinsics(fx, fy, cx, cy, w, h, 0.1, 100.0);
        // camera frame (x right, y down, z forward) = eye (x, −y, −z)
        let (x, y, z) = (0.3, -0.2, 2.5);
        let c = p * DVec4::new(x, -y, -z, 1.0);
        let (u, v) = (fx * x / z + cx, fy * y / z + cy);
        // window x = (ndc + 1) W/2 is the pixel's centre plus ½
        let wx = (c.x / c.w + 1.0) * w as f64 / 2.0 - 0.5;
        let wy = (1.0 - c.y / c.w) * h as f64 / 2.0 - 0.5;
        assert!((wx - u).abs() < 1e-9 && (wy - v).abs() < 1e-9, "{wx} {wy} vs {u} {v}");
        // with a centred principal point and fx = fy, gluPerspective's
        let f = 1.0 / (25f64).to_radians().tan();
        let fy = f * h as f64 / 2.0;
        let k = from_intrinsics(fy, fy, w as f64 / 2.0 - 0.5, h as f64 / 2.0 - 0.5, w, h, 0.1, 100.0);
        let g = perspective(50.0, w as f64 / h as f64, 0.1, 100.0);
        assert!(k.abs_diff_eq(g, 1e-12), "{k} {g}");
    }
}
