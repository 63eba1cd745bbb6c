//! Where the camera stands and what the image looks like, chosen from the
//! command line rather than a scene file (`--view`, `--azimuth`, `--zoom`,
//! `--background`…): one thumbnail, a batch, a turntable's frames.
//!
//! ```text
//! front:      +z for a model whose up is ±x or ±y, −y·sign(up.z) for one whose up is ±z
//! right:      up × front
//! direction:  d = cos(el) (cos(az) front + sin(az) right) + sin(el) up
//! camera up:  ∂d/∂el = −sin(el) (cos(az) front + sin(az) right) + cos(el) up
//! fit:        for each vertex p, (x, y, z) = p − centre along (right, up, d);
//!             it projects inside ±a (a = 0.9 tan(fov_x / 2)) where D ≥ z + |x − s| / a,
//!             so D_x = (max(z + x/a) + max(z − x/a)) / 2 at the shift s = a (max(z + x/a) − max(z − x/a)) / 2,
//!             likewise D_y; D = max(D_x, D_y)
//! eye:        target + d · D / zoom,   target = centre + s_x right + s_y up
//! ```
//!
//! The model's vertices, projected, fill 90 % of the image along the axis
//! where they are widest for it (a 5 % margin on each side at zoom 1),
//! and fit inside that margin along the other: the camera looks along the
//! view direction at the point that centres them. A turntable keeps one
//! distance for all its frames, the largest any frame needs, about the
//! model's centre ([`Framing::turntable_distance`]), so that it does not
//! breathe. Azimuth turns counter-clockwise seen from above (from +up), so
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

/// How a camera frames a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Framing {
    /// (azimuth, elevation) in degrees; `None`: the three-quarter view a
    /// viewer opens a model with (a little above and to the right).
    pub direction: Option<(f64, f64)>,
    /// Closer (> 1) or farther (< 1) than the framed distance.
    pub zoom: f64,
    /// The vertical field of view, in degrees.
    pub fov_y_deg: f64,
    /// The distance from the model's centre, where it is held (a
    /// turntable's, [`Framing::turntable_distance`]); `None`: the distance
    /// at which the model fills the frame, looking at the point that centres it.
    pub distance: Option<f64>,
}

impl Default for Framing {
    fn default() -> Framing {
        Framing { direction: None, zoom: 1.0, fov_y_deg: FOV_Y_DEG, distance: None }
    }
}

/// The model's front and right for its `up` axis (unit vectors).
fn front_right(up: DVec3) -> (DVec3, DVec3) {
    // "front" is +z for a y-up model, −y for a z-up one
    let front = if up.z.abs() > 0.9 { DVec3::new(0.0, -up.z, 0.0) } else { DVec3::Z };
    (front, up.cross(front).normalize_or(DVec3::X))
}

/// Where the camera looks from: d (unit, from the model towards the eye),
/// the camera's right and up, and the direction towards a light from the
/// viewer's upper front right.
struct Orientation {
    dir: DVec3,
    right: DVec3,
    up: DVec3,
    /// The up the camera is given (the model's, for the default view: not
    /// square to d; gluLookAt squares it).
    camera_up: DVec3,
    light: DVec3,
}

/// How far along d the camera must stand, and where it looks, for every
/// vertex to project inside the 90 % frame.
struct Fit {
    target: DVec3,
    distance: f64,
}

impl Framing {
    /// The camera, as seen from this framing's direction, for a model
    /// whose up axis is `up`.
    fn orientation(&self, up: DVec3) -> Orientation {
        let up = up.normalize();
        let (front, right) = front_right(up);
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
        // (the camera's right, as gluLookAt makes it from d and up)
        let right = camera_up.cross(dir).normalize_or(right);
        let square_up = dir.cross(right).normalize_or(camera_up);
        Orientation { dir, right, up: square_up, camera_up, light }
    }

    /// tan of 90 % of the half field of view across and down.
    fn margins(&self, width: u32, height: u32) -> (f64, f64) {
        let tan_y = (self.fov_y_deg.to_radians() / 2.0).tan();
        (0.9 * tan_y * width as f64 / height as f64, 0.9 * tan_y)
    }

    /// The camera around the sphere (`centre`, `radius`) for an image of
    /// `width` × `height`, the sphere filling 90 % of the narrower field of
    /// view from any direction, and the direction of a light from the
    /// viewer's upper front right (towards the light, world space).
    pub fn camera(&self, centre: DVec3, radius: f64, up: DVec3, width: u32, height: u32) -> (Camera, Vec3) {
        let o = self.orientation(up);
        let half_y = self.fov_y_deg.to_radians() / 2.0;
        let half = half_y.tan().min(half_y.tan() * width as f64 / height as f64).atan();
        let distance = self.distance.unwrap_or(radius / (0.9 * half).sin());
        self.place(&o, Fit { target: centre, distance }, centre, radius)
    }

    /// The camera that frames `objects` (their vertices, projected, filling
    /// 90 % of the image along the axis where they are widest for it), and
    /// the light from the viewer's upper front right.
    pub fn camera_for(&self, objects: &[Object], up: DVec3, width: u32, height: u32) -> (Camera, Vec3) {
        let (centre, radius) = bounding_sphere(objects);
        let o = self.orientation(up);
        let (a, b) = self.margins(width, height);
        match (self.distance, fit(objects, centre, &o, a, b)) {
            (None, Some(fit)) => self.place(&o, fit, centre, radius),
            // held, or nothing to fit (no vertices): about the centre
            _ => self.camera(centre, radius, up, width, height),
        }
    }

    /// The distance from the model's centre at which every frame of a
    /// turntable (`azimuths`, at `elevation`) shows `objects` whole inside
    /// the 90 % frame: the largest any frame needs.
    pub fn turntable_distance(
        &self,
        objects: &[Object],
        up: DVec3,
        elevation: f64,
        azimuths: impl IntoIterator<Item = f64>,
        width: u32,
        height: u32,
    ) -> f64 {
        let (centre, radius) = bounding_sphere(objects);
        let (a, b) = self.margins(width, height);
        // the vertices once, about the centre; every frame reads them
        let mut points = Vec::new();
        vertices(objects, |p| points.push(p - centre));
        let mut distance: f64 = 0.0;
        for az in azimuths {
            let o = Framing { direction: Some((az, elevation)), ..*self }.orientation(up);
            let need = points.iter().fold(f64::NEG_INFINITY, |need, q| {
                let (x, y, z) = (q.dot(o.right), q.dot(o.up), q.dot(o.dir));
                need.max(z + x.abs() / a).max(z + y.abs() / b)
            });
            distance = distance.max(if points.is_empty() { radius } else { need });
        }
        distance.max(radius * 1e-3)
    }

    /// The camera at `fit`, zoomed, its clip planes around the sphere.
    fn place(&self, o: &Orientation, fit: Fit, centre: DVec3, radius: f64) -> (Camera, Vec3) {
        let eye = fit.target + o.dir * (fit.distance / self.zoom);
        let to_centre = (eye - centre).length();
        let camera = Camera {
            eye,
            target: fit.target,
            up: o.camera_up,
            fov_y_deg: self.fov_y_deg,
            near: (to_centre - radius * 1.05).max(to_centre * 1e-3),
            far: to_centre + radius * 1.05,
            intrinsics: None,
        };
        (camera, o.light.as_vec3())
    }
}

/// Where a camera looking along `dir` (from the model towards the eye,
/// unit), `up` above, frames `objects` as [`Framing::camera_for`] does
/// (90 % of the frame along their wider axis, centred): the point it looks
/// at and its distance; `None` where there is nothing to fit.
pub fn fit_along(
    objects: &[Object],
    dir: DVec3,
    up: DVec3,
    fov_y_deg: f64,
    width: u32,
    height: u32,
) -> Option<(DVec3, f64)> {
    let right = up.cross(dir).try_normalize()?;
    let o = Orientation { dir, right, up: dir.cross(right), camera_up: up, light: DVec3::ZERO };
    let framing = Framing { fov_y_deg, ..Framing::default() };
    let (a, b) = framing.margins(width, height);
    let (centre, _) = bounding_sphere(objects);
    fit(objects, centre, &o, a, b).map(|f| (f.target, f.distance))
}

/// Every vertex the objects' triangles use, in world space.
fn vertices(objects: &[Object], mut each: impl FnMut(DVec3)) {
    for ob in objects {
        let mut used = vec![false; ob.mesh.positions.len()];
        for &i in ob.mesh.triangles.iter().flatten() {
            if let Some(u) = used.get_mut(i as usize) {
                *u = true;
            }
        }
        for (p, _) in ob.mesh.positions.iter().zip(&used).filter(|(_, &u)| u) {
            each(ob.world.transform_point3(p.as_dvec3()));
        }
    }
}

/// The fit of the module comment: the distance and the shifted target at
/// which every vertex projects inside ±`a` across and ±`b` down; `None`
/// where there are no vertices or they are all one point.
fn fit(objects: &[Object], centre: DVec3, o: &Orientation, a: f64, b: f64) -> Option<Fit> {
    // max(z + x/a), max(z − x/a), max(z + y/b), max(z − y/b)
    let mut m = [f64::NEG_INFINITY; 4];
    let mut z_max = f64::NEG_INFINITY;
    vertices(objects, |p| {
        let q = p - centre;
        let (x, y, z) = (q.dot(o.right), q.dot(o.up), q.dot(o.dir));
        m = [m[0].max(z + x / a), m[1].max(z - x / a), m[2].max(z + y / b), m[3].max(z - y / b)];
        z_max = z_max.max(z);
    });
    let distance = ((m[0] + m[1]) / 2.0).max((m[2] + m[3]) / 2.0);
    let (sx, sy) = (a * (m[0] - m[1]) / 2.0, b * (m[2] - m[3]) / 2.0);
    // (all one point: the eye would stand on it)
    let ok = distance.is_finite() && distance - z_max > 1e-9 * (1.0 + distance.abs());
    ok.then(|| Fit { target: centre + sx * o.right + sy * o.up, distance })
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
    /// The camera's distance from the model's centre, held (a turntable's
    /// frames: [`Framing::turntable_distance`]); it re-frames the camera.
    pub distance: Option<f64>,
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
        if reframe || self.distance.is_some() || (framed && (self.zoom.is_some() || self.fov_y_deg.is_some())) {
            let framing = Framing { direction: self.direction, zoom, fov_y_deg, distance: self.distance };
            let (camera, light) = framing.camera_for(scene.models(), up, scene.output.width, scene.output.height);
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
    /// the camera looks at them from the front, a little above and to the
    /// right, filling the frame ([`Framing`]'s default), `up`
    /// being the model's up axis; one white directional light comes from
    /// the viewer's upper front right.
    pub fn framing(objects: Vec<Object>, up: DVec3, width: u32, height: u32) -> Scene {
        let (camera, light) = Framing::default().camera_for(&objects, up, width, height);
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

    /// A long, flat, off-centre box (a Parasaurolophus's proportions).
    fn long_box() -> Vec<Object> {
        let (lo, hi) = (glam::Vec3::new(-3.0, 0.5, -0.2), glam::Vec3::new(5.0, 1.5, 0.6));
        let positions: Vec<glam::Vec3> = (0..8)
            .map(|k| {
                glam::Vec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let triangles = vec![[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6]];
        let mesh = crate::Mesh { normals: vec![glam::Vec3::Y; 8], positions, triangles, ..Default::default() };
        vec![Object::new(std::sync::Arc::new(mesh), glam::DMat4::IDENTITY, crate::Material::default(), None)]
    }

    /// The largest |x|/w and |y|/w of the vertices' clip coordinates.
    fn extent(objects: &[Object], c: &Camera, w: u32, h: u32) -> (f64, f64) {
        let m = crate::camera::perspective(c.fov_y_deg, w as f64 / h as f64, c.near, c.far)
            * crate::camera::look_at(c.eye, c.target, c.up);
        let mut e = (0.0f64, 0.0f64);
        vertices(objects, |p| {
            let q = m * p.extend(1.0);
            assert!(q.w > 0.0);
            e = (e.0.max((q.x / q.w).abs()), e.1.max((q.y / q.w).abs()));
        });
        e
    }

    #[test]
    fn the_vertices_fill_90_percent_of_the_frame_along_their_wider_axis() {
        let objects = long_box();
        for (w, h) in [(200, 100), (100, 200), (128, 128)] {
            for direction in [None, Some((0.0, 0.0)), Some((90.0, 0.0)), Some((33.0, 20.0)), Some((200.0, -60.0))] {
                let f = Framing { direction, ..Framing::default() };
                let (c, _) = f.camera_for(&objects, DVec3::Y, w, h);
                let (x, y) = extent(&objects, &c, w, h);
                assert!(x <= 0.9 + 1e-9 && y <= 0.9 + 1e-9, "{direction:?} {w}x{h}: {x} {y}");
                assert!((x.max(y) - 0.9).abs() < 1e-9, "{direction:?} {w}x{h}: fills {x} {y}");
                // centred along the axis that fills it
                let m = crate::camera::perspective(c.fov_y_deg, w as f64 / h as f64, c.near, c.far)
                    * crate::camera::look_at(c.eye, c.target, c.up);
                let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
                vertices(&objects, |p| {
                    let q = m * p.extend(1.0);
                    let n = q.truncate() / q.w;
                    (lo, hi) = (lo.min(n), hi.max(n));
                });
                let k = if x > y { 0 } else { 1 };
                assert!((lo[k] + hi[k]).abs() < 1e-9, "{direction:?}: {} .. {}", lo[k], hi[k]);
                assert!(lo.z > -1.0 && hi.z < 1.0, "inside the clip planes");
            }
        }
    }

    #[test]
    fn a_turntable_holds_one_distance_that_fits_every_frame() {
        let objects = long_box();
        let (w, h) = (160, 120);
        let framing = Framing::default();
        let azimuths: Vec<f64> = (0..12).map(|i| i as f64 * 30.0).collect();
        let d = framing.turntable_distance(&objects, DVec3::Y, 15.0, azimuths.iter().copied(), w, h);
        let (centre, _) = bounding_sphere(&objects);
        let mut widest: f64 = 0.0;
        for &az in &azimuths {
            let f = Framing { direction: Some((az, 15.0)), distance: Some(d), ..framing };
            let (c, _) = f.camera_for(&objects, DVec3::Y, w, h);
            assert!(((c.eye - c.target).length() - d).abs() < 1e-9 && (c.target - centre).length() < 1e-12);
            let (x, y) = extent(&objects, &c, w, h);
            assert!(x <= 0.9 + 1e-9 && y <= 0.9 + 1e-9, "{az}: {x} {y}");
            widest = widest.max(x.max(y));
        }
        assert!((widest - 0.9).abs() < 1e-9, "the frame that needs it most is filled: {widest}");
    }
}
