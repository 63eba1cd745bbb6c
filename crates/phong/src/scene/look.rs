//! Where the camera stands and what the image looks like, chosen from the
//! command line rather than a scene file (`--view`, `--azimuth`, `--zoom`,
//! `--background`…): one thumbnail, a batch, a turntable's frames.
//!
//! ```text
//! front:      +z for a model whose up is ±x or ±y, −y·sign(up.z) for one whose up is ±z
//! right:      up × front
//! direction:  d = cos(el) (cos(az) front + sin(az) right) + sin(el) up
//! eye:        centre + d · distance / zoom,   distance = radius / sin(0.9 · fov_min / 2)
//! camera up:  ∂d/∂el = −sin(el) (cos(az) front + sin(az) right) + cos(el) up
//! ```
//!
//! The bounding sphere of the objects fills 90 % of the narrower field of
//! view (a 5 % margin on each side at zoom 1), whatever the direction: a
//! model framed this way stays whole from every side, which a turntable
//! needs. Azimuth turns counter-clockwise seen from above (from +up), so
//! azimuth 90 looks at the model's right side.

use glam::{DVec3, Vec3};

use super::{bounding_sphere, Camera, Object, Scene};

/// The named views of `--view`: (azimuth, elevation) in degrees.
pub const VIEWS: [(&str, f64, f64); 7] = [
    ("front", 0.0, 0.0),
    ("back", 180.0, 0.0),
    ("left", -90.0, 0.0),
    ("right", 90.0, 0.0),
    ("top", 0.0, 90.0),
    ("bottom", 0.0, -90.0),
    // the elevation at which a cube's three visible faces look alike: atan(1/√2)
    ("iso", 45.0, 35.264),
];

/// The azimuth and elevation of a named view.
pub fn named_view(name: &str) -> Option<(f64, f64)> {
    VIEWS.iter().find(|v| v.0.eq_ignore_ascii_case(name)).map(|v| (v.1, v.2))
}

/// The default field of view of a framed model, in degrees.
pub const FOV_Y_DEG: f64 = 40.0;

/// How a camera frames a model's bounding sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Framing {
    /// (azimuth, elevation) in degrees; `None`: the three-quarter view a
    /// viewer opens a model with (a little above and to the right).
    pub direction: Option<(f64, f64)>,
    /// Closer (> 1) or farther (< 1) than the framed distance.
    pub zoom: f64,
    /// The vertical field of view, in degrees.
    pub fov_y_deg: f64,
}

impl Default for Framing {
    fn default() -> Framing {
        Framing { direction: None, zoom: 1.0, fov_y_deg: FOV_Y_DEG }
    }
}

/// The model's front and right for its `up` axis (unit vectors).
fn front_right(up: DVec3) -> (DVec3, DVec3) {
    // "front" is +z for a y-up model, −y for a z-up one
    let front = if up.z.abs() > 0.9 { DVec3::new(0.0, -up.z, 0.0) } else { DVec3::Z };
    (front, up.cross(front).normalize_or(DVec3::X))
}

impl Framing {
    /// The camera around the sphere (`centre`, `radius`) for an image of
    /// `width` × `height`, and the direction of a light from the viewer's
    /// upper front right (towards the light, world space).
    pub fn camera(&self, centre: DVec3, radius: f64, up: DVec3, width: u32, height: u32) -> (Camera, Vec3) {
        let up = up.normalize();
        let (front, right) = front_right(up);
        let fov_y_deg = self.fov_y_deg;
        let aspect = width as f64 / height as f64;
        let half = (fov_y_deg.to_radians() / 2.0).tan().min((fov_y_deg.to_radians() / 2.0).tan() * aspect);
        let distance = radius / (0.9 * half.atan()).sin() / self.zoom;
        let (dir, camera_up, light) = match self.direction {
            None => {
                let dir = (front + 0.35 * up + 0.45 * right).normalize();
                (dir, up, (0.5 * right + 0.6 * up + 0.6 * dir).normalize())
            }
            Some((az, el)) => {
                let (az, el) = (az.to_radians(), el.to_radians());
                let around = az.cos() * front + az.sin() * right;
                let dir = el.cos() * around + el.sin() * up;
                let camera_up = -el.sin() * around + el.cos() * up;
                let camera_right = camera_up.cross(dir).normalize();
                (dir, camera_up, (0.5 * camera_right + 0.6 * camera_up + 0.6 * dir).normalize())
            }
        };
        let camera = Camera {
            eye: centre + dir * distance,
            target: centre,
            up: camera_up,
            fov_y_deg,
            near: (distance - radius * 1.05).max(distance * 1e-3),
            far: distance + radius * 1.05,
            intrinsics: None,
        };
        (camera, light.as_vec3())
    }
}

/// The command line's camera and look options; each one `None` unless given.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Look {
    /// (azimuth, elevation) in degrees.
    pub direction: Option<(f64, f64)>,
    /// The model's up axis.
    pub up: Option<DVec3>,
    /// Closer (> 1) or farther (< 1).
    pub zoom: Option<f64>,
    /// The vertical field of view, in degrees.
    pub fov_y_deg: Option<f64>,
    /// The clear colour.
    pub background: Option<Vec3>,
    /// m_d of every object.
    pub colour: Option<Vec3>,
    /// The direction towards the (first) light.
    pub light_dir: Option<Vec3>,
    /// Shadows from every light, hard or PCF (`--shadow`).
    pub shadow: Option<crate::lighting::ShadowMode>,
    /// A ground under the objects where the scene has none (`--ground`).
    pub ground: bool,
    /// Draw the meshes' vertex colours, or not (`--vertex-colors`,
    /// `--no-vertex-colors`).
    pub vertex_colours: Option<bool>,
}

impl Look {
    /// Applies the options given to `scene`. `framed`: the scene was built
    /// around a bare mesh ([`Scene::framing`]), so its camera and light are
    /// framed anew from the options; a scene file's camera is re-framed only
    /// for a direction or an up axis, and otherwise moved (`zoom`) or
    /// widened (`fov`) where it stands, and its lights are its own.
    pub fn apply(&self, scene: &mut Scene, framed: bool) {
        self.apply_framed(scene, framed, framed)
    }

    /// [`Look::apply`] to a scene whose camera alone was framed around a
    /// bare model (`framed`), and whose lights are its own unless
    /// `framed_light` (then the first is placed anew with the camera).
    pub fn apply_framed(&self, scene: &mut Scene, framed: bool, framed_light: bool) {
        let up = self.up.unwrap_or(scene.camera.up);
        let fov_y_deg = self.fov_y_deg.unwrap_or(if framed { FOV_Y_DEG } else { scene.camera.fov_y_deg });
        let zoom = self.zoom.unwrap_or(1.0);
        let reframe = self.direction.is_some() || self.up.is_some();
        if reframe || (framed && (self.zoom.is_some() || self.fov_y_deg.is_some())) {
            let (centre, radius) = bounding_sphere(scene.models());
            let framing = Framing { direction: self.direction, zoom, fov_y_deg };
            let (camera, light) = framing.camera(centre, radius, up, scene.output.width, scene.output.height);
            scene.camera = camera;
            if framed_light {
                if let Some(l) = scene.lights.first_mut() {
                    l.direction = light;
                }
            }
        } else {
            // moved along its line of sight, the clip planes with it (a
            // camera not zoomed is left as it is, not rounded by the move)
            let c = &mut scene.camera;
            if self.zoom.is_some() {
                let (d0, d1) = ((c.eye - c.target).length(), (c.eye - c.target).length() / zoom);
                c.eye = c.target + (c.eye - c.target) / zoom;
                c.near = (c.near + d1 - d0).max(d1 * 1e-3);
                c.far += d1 - d0;
            }
            c.fov_y_deg = fov_y_deg;
        }
        if let Some(b) = self.background {
            scene.output.background = b;
        }
        if let Some(m_d) = self.colour {
            let models = scene.models().len();
            for o in &mut scene.objects[..models] {
                o.material.diffuse = m_d;
            }
        }
        if let (Some(d), Some(l)) = (self.light_dir, scene.lights.first_mut()) {
            l.direction = d.normalize();
        }
        if let Some(on) = self.vertex_colours {
            let models = scene.models().len();
            for o in &mut scene.objects[..models] {
                o.options.vertex_colours = on;
                // a bare mesh's white m_d under its colours goes back to
                // the default grey without them
                if framed && !on && self.colour.is_none() && o.mesh.has_colours() && o.material.diffuse == Vec3::ONE {
                    o.material.diffuse = crate::Material::default().diffuse;
                }
            }
        }
        if let Some(mode) = self.shadow {
            for l in &mut scene.lights {
                l.shadow.mode = mode;
            }
        }
        // placed anew: the camera's up may have changed
        let ground = scene.ground.or(self.ground.then(super::ground::Ground::default));
        scene.set_ground(ground.map(|g| super::ground::Ground { up: Some(g.up.unwrap_or(up)), ..g }));
    }
}

impl Scene {
    /// A scene that shows `objects` whole, as a viewer opening a model would:
    /// the camera looks at the centre of their bounding sphere from the
    /// front, a little above and to the right ([`Framing`]'s default), `up`
    /// being the model's up axis; one white directional light comes from
    /// the viewer's upper front right.
    pub fn framing(objects: Vec<Object>, up: DVec3, width: u32, height: u32) -> Scene {
        let (centre, radius) = bounding_sphere(&objects);
        let (camera, light) = Framing::default().camera(centre, radius, up, width, height);
        Scene {
            notes: Vec::new(),
            ground: None,
            output: super::Output::new(width, height, Vec3::splat(0.1)),
            camera,
            objects,
            lights: vec![crate::Light {
                direction: light,
                diffuse: Vec3::ONE,
                specular: Vec3::ONE,
                ambient: Vec3::splat(0.2),
                ..crate::Light::default()
            }],
        }
    }
}

/// A colour as `#rrggbb`, `#rgb` or `r,g,b` (each 0–1).
pub fn parse_colour(s: &str) -> Option<Vec3> {
    let s = s.trim();
    if let Some(hex) = s.strip_prefix('#') {
        let digits: Vec<u32> = hex.chars().map(|c| c.to_digit(16)).collect::<Option<_>>()?;
        let channels: Vec<u32> = match digits.len() {
            3 => digits.iter().map(|d| d * 17).collect(),
            6 => digits.chunks(2).map(|p| p[0] * 16 + p[1]).collect(),
            _ => return None,
        };
        return Some(Vec3::new(channels[0] as f32, channels[1] as f32, channels[2] as f32) / 255.0);
    }
    let v: Vec<f32> = s.split(',').map(|c| c.trim().parse::<f32>().ok()).collect::<Option<_>>()?;
    (v.len() == 3 && v.iter().all(|c| (0.0..=1.0).contains(c))).then(|| Vec3::new(v[0], v[1], v[2]))
}

/// An axis as `+x`, `-x`, `+y`, `-y`, `+z` or `-z` (the sign may be left out).
pub fn parse_axis(s: &str) -> Option<DVec3> {
    let s = s.trim().to_ascii_lowercase();
    let (sign, axis) = match s.strip_prefix('-') {
        Some(a) => (-1.0, a),
        None => (1.0, s.strip_prefix('+').unwrap_or(&s)),
    };
    let v = match axis {
        "x" => DVec3::X,
        "y" => DVec3::Y,
        "z" => DVec3::Z,
        _ => return None,
    };
    Some(v * sign)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_parse_in_three_forms() {
        assert_eq!(parse_colour("#ff0000"), Some(Vec3::new(1.0, 0.0, 0.0)));
        assert_eq!(parse_colour("#0f0"), Some(Vec3::new(0.0, 1.0, 0.0)));
        assert_eq!(parse_colour("0.5, 0.25,1"), Some(Vec3::new(0.5, 0.25, 1.0)));
        for bad in ["#ff00", "#gg0000", "1,2,3", "0.5,0.5", "red", ""] {
            assert_eq!(parse_colour(bad), None, "{bad}");
        }
    }

    #[test]
    fn axes_parse_with_or_without_a_sign() {
        assert_eq!(parse_axis("+z"), Some(DVec3::Z));
        assert_eq!(parse_axis("-Y"), Some(-DVec3::Y));
        assert_eq!(parse_axis("x"), Some(DVec3::X));
        assert_eq!(parse_axis("w"), None);
    }

    #[test]
    fn named_views_stand_where_the_issue_says() {
        let (camera, _) = Framing { direction: named_view("right"), ..Framing::default() }.camera(
            DVec3::ZERO,
            1.0,
            DVec3::Y,
            100,
            100,
        );
        let d = camera.eye.normalize();
        assert!((d - DVec3::X).length() < 1e-12, "right is +x for a y-up model: {d}");
        let (camera, _) =
            Framing { direction: named_view("top"), ..Framing::default() }.camera(DVec3::ZERO, 1.0, DVec3::Y, 100, 100);
        assert!((camera.eye.normalize() - DVec3::Y).length() < 1e-12);
        // looking down, the model's back is at the top of the image
        assert!((camera.up - -DVec3::Z).length() < 1e-12, "{}", camera.up);
        let (camera, _) = Framing { direction: named_view("front"), ..Framing::default() }.camera(
            DVec3::ZERO,
            1.0,
            DVec3::Z,
            100,
            100,
        );
        assert!((camera.eye.normalize() - -DVec3::Y).length() < 1e-12, "a z-up model's front is −y");
    }

    #[test]
    fn the_sphere_fits_the_narrower_field_of_view_from_every_side() {
        for (w, h) in [(200, 100), (100, 200)] {
            for az in [0.0, 33.0, 90.0, 200.0] {
                for el in [-90.0, -20.0, 0.0, 60.0, 90.0] {
                    let f = Framing { direction: Some((az, el)), ..Framing::default() };
                    let (c, _) = f.camera(DVec3::new(1.0, 2.0, 3.0), 2.0, DVec3::Y, w, h);
                    let distance = (c.eye - c.target).length();
                    let half_y = (c.fov_y_deg.to_radians() / 2.0).tan();
                    let half = half_y.min(half_y * w as f64 / h as f64).atan();
                    // the sphere's angular radius is 90 % of the half angle
                    assert!(((2.0 / distance).asin() / half - 0.9).abs() < 1e-9);
                    assert!(c.near < distance - 2.0 && c.far > distance + 2.0);
                }
            }
        }
    }
}
