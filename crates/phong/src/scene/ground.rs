//! The ground (beyond the chapter: `[ground]` in a scene file, `--ground`
//! on the command line): a square just under the objects, for their
//! shadows to fall on.
//!
//! ```text
//! up     = the ground's `up`, or the camera's, normalised
//! height = min over the objects' vertices of p·up − offset
//! centre = the bounding sphere's centre, moved along up to that height
//! ```
//!
//! It is a draw call like any other, drawn last, with its own material and
//! no texture; it receives shadows but casts none, and is not part of the
//! bounding sphere that shadow maps and framing are fitted to.

use std::sync::Arc;

use glam::{DMat4, DVec3, Vec2, Vec3};

use super::{bounding_sphere, Object, Scene};
use crate::lighting::Material;
use crate::mesh::Mesh;

/// What the ground's object is called in messages and `explain`.
pub const GROUND_SOURCE: &str = "ground";

/// The `[ground]` table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ground {
    /// The side of the square, in world units; `None`: four times the
    /// radius of the objects' bounding sphere.
    pub size: Option<f64>,
    /// The gap under the lowest vertex, in world units; `None`: a
    /// thousandth of the radius (so that a flat-bottomed model does not
    /// fight the ground for depth).
    pub offset: Option<f64>,
    /// Which way is up; `None`: the camera's up.
    pub up: Option<DVec3>,
    /// Its material (no texture): grey and matte by default.
    pub material: Material,
}

impl Default for Ground {
    fn default() -> Ground {
        Ground {
            size: None,
            offset: None,
            up: None,
            material: Material {
                diffuse: Vec3::splat(0.7),
                specular: Vec3::ZERO,
                ambient: Vec3::splat(0.5),
                ..Material::default()
            },
        }
    }
}

impl Scene {
    /// Puts `ground` under the objects (replacing the ground the scene had),
    /// or takes the ground away with `None`.
    pub fn set_ground(&mut self, ground: Option<Ground>) {
        if self.ground.is_some() {
            self.objects.pop(); // the ground is the last object
        }
        self.ground = ground;
        let Some(g) = ground else { return };
        let object = ground_object(&g, &self.objects, g.up.unwrap_or(self.camera.up));
        self.objects.push(object);
    }
}

/// The ground's draw call under `objects`, `up` being the scene's up.
fn ground_object(g: &Ground, objects: &[Object], up: DVec3) -> Object {
    let up = up.normalize_or(DVec3::Y);
    let (centre, radius) = bounding_sphere(objects);
    let lowest = objects
        .iter()
        .flat_map(|o| o.mesh.positions.iter().map(move |p| o.world.transform_point3(p.as_dvec3()).dot(up)))
        .filter(|h| h.is_finite())
        .fold(f64::INFINITY, f64::min);
    let lowest = if lowest.is_finite() { lowest } else { centre.dot(up) - radius };
    let height = lowest - g.offset.unwrap_or(radius * 1e-3);
    let half = g.size.unwrap_or(4.0 * radius) / 2.0;
    let middle = centre + up * (height - centre.dot(up));
    // two axes in the plane, a × b = up: counter-clockwise seen from above
    let a = up.any_orthonormal_vector();
    let b = up.cross(a);
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let mesh = Mesh {
        positions: corners.iter().map(|&(s, t)| (middle + (a * s + b * t) * half).as_vec3()).collect(),
        normals: vec![up.as_vec3(); 4],
        texcoords: corners.iter().map(|&(s, t)| Vec2::new((s as f32 + 1.0) / 2.0, (t as f32 + 1.0) / 2.0)).collect(),
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        colours: Vec::new(),
    };
    let mut object = Object::new(Arc::new(mesh), DMat4::IDENTITY, g.material, None);
    object.options.casts_shadows = false;
    object.source = Some(GROUND_SOURCE.into());
    object
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ground_lies_under_the_lowest_vertex_facing_up() {
        let mesh = Mesh {
            positions: vec![Vec3::new(0.0, 1.0, 0.0), Vec3::new(1.0, 3.0, 0.0), Vec3::new(0.0, 2.0, 1.0)],
            normals: vec![Vec3::Z; 3],
            texcoords: Vec::new(),
            triangles: vec![[0, 1, 2]],
            colours: Vec::new(),
        };
        let world = DMat4::from_translation(DVec3::new(0.0, -5.0, 0.0));
        let object = Object::new(Arc::new(mesh), world, Material::default(), None);
        let mut scene = crate::Scene::framing(vec![object], DVec3::Y, 64, 64);
        let g = Ground { offset: Some(0.5), ..Ground::default() };
        scene.set_ground(Some(g));
        scene.set_ground(Some(g)); // replaced, not added twice
        assert_eq!(scene.objects.len(), 2);
        let ground = &scene.objects[1].mesh;
        assert!(ground.positions.iter().all(|p| (p.y - (-4.0 - 0.5)).abs() < 1e-6), "{:?}", ground.positions);
        let [p0, p1, p2] = ground.triangles[0].map(|i| ground.positions[i as usize]);
        assert!((p1 - p0).cross(p2 - p0).y > 0.0, "counter-clockwise from above");
        assert!(!scene.objects[1].options.casts_shadows);
        scene.set_ground(None);
        assert_eq!(scene.objects.len(), 1);
    }
}
