//! Helpers shared by the integration tests: scenes built in code and an f64
//! ray caster to check the rasterizer against.
#![allow(dead_code)]

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec3};
use phong::scene::{Camera, Object, Output};
use phong::{Light, Material, Mesh, Scene};

pub fn camera(eye: DVec3, target: DVec3, fov_y_deg: f64, near: f64, far: f64) -> Camera {
    Camera { eye, target, up: DVec3::Y, fov_y_deg, near, far, intrinsics: None }
}

pub fn scene(width: u32, height: u32, camera: Camera, objects: Vec<Object>, lights: Vec<Light>) -> Scene {
    Scene { output: Output::new(width, height, Vec3::ZERO), camera, objects, lights, notes: Vec::new(), ground: None }
}

pub fn object(mesh: Mesh, material: Material) -> Object {
    Object::new(Arc::new(mesh), DMat4::IDENTITY, material, None)
}

/// A material that shows only m_e: flat colour, for coverage tests.
pub fn flat(colour: Vec3) -> Material {
    Material {
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        ambient: Vec3::ZERO,
        emissive: colour,
        shininess: 1.0,
        ..Material::default()
    }
}

pub fn white_light(direction: Vec3) -> Light {
    Light::directional(direction, Vec3::ONE, Vec3::ONE, Vec3::ZERO).unwrap()
}

/// The f64 ray through the centre of pixel (x, y), row 0 at the top, as
/// gluLookAt and gluPerspective define the camera: (origin, unit direction).
pub fn pixel_ray(c: &Camera, width: u32, height: u32, x: u32, y: u32) -> (DVec3, DVec3) {
    let f = (c.target - c.eye).normalize();
    let s = f.cross(c.up).normalize();
    let u = s.cross(f);
    let t = (c.fov_y_deg.to_radians() / 2.0).tan();
    let aspect = width as f64 / height as f64;
    let nx = (x as f64 + 0.5) / width as f64 * 2.0 - 1.0;
    let ny = 1.0 - (y as f64 + 0.5) / height as f64 * 2.0;
    (c.eye, (f + s * (nx * t * aspect) + u * (ny * t)).normalize())
}

/// Möller–Trumbore: distance along the ray and barycentrics (of b and c).
pub fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<(f64, f64, f64)> {
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-15 {
        return None;
    }
    let s = o - a;
    let u = s.dot(p) / det;
    let q = s.cross(e1);
    let v = d.dot(q) / det;
    if u < 0.0 || v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some((e2.dot(q) / det, u, v))
}

/// Eye-space depth (distance along the view axis) of a point.
pub fn view_depth(c: &Camera, p: DVec3) -> f64 {
    (p - c.eye).dot((c.target - c.eye).normalize())
}
