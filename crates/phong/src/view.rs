//! The viewer's state and what the user does to it, with no window: the
//! scene being looked at, the camera as an orbit around a target, the
//! terms shown, the pixel clicked and its explanation. A window (the native
//! viewer, the web page) draws [`View::render`]'s image and turns mouse
//! and keys into these calls; the tests drive them directly.
//!
//! The camera orbits as f3d's and most model viewers' do: dragging turns it
//! about the target, `ORBIT_DEG_PER_PIXEL` degrees per pixel of mouse
//! motion, azimuth around the up axis (a drag to the right turns the model
//! to the right) and elevation toward it (stopping short of the poles);
//! panning moves the target in the view plane by what the pixels cover at
//! the target's distance; the wheel zooms by a factor per step.

use glam::DVec3;

use crate::error::Result;
use crate::explain::{explain, Explanation};
use crate::pipeline::output::Framebuffer;
use crate::pipeline::{RenderOptions, Renderer};
use crate::scene::{Camera, Scene};

/// Degrees the camera turns per pixel dragged.
pub const ORBIT_DEG_PER_PIXEL: f64 = 0.4;

/// The distance's factor per wheel step toward the target.
pub const ZOOM_PER_STEP: f64 = 0.9;

/// The farthest the elevation goes from the horizontal, in degrees: short of
/// the pole, where the up vector and the view would be parallel.
pub const MAX_ELEVATION_DEG: f64 = 89.0;

/// A camera as a point on a sphere around its target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// What the camera looks at.
    pub target: DVec3,
    /// The eye's distance from the target.
    pub distance: f64,
    /// Turn about `up` from the reference direction, in degrees.
    pub azimuth_deg: f64,
    /// Angle above the plane perpendicular to `up`, in degrees.
    pub elevation_deg: f64,
    /// The up axis (unit).
    pub up: DVec3,
    /// The horizontal reference direction (unit, perpendicular to `up`):
    /// azimuth 0.
    pub front: DVec3,
}

impl Orbit {
    /// The orbit through `camera`'s eye: azimuth 0 where the eye is.
    pub fn of(camera: &Camera) -> Orbit {
        let up = camera.up.normalize_or(DVec3::Y);
        let offset = camera.eye - camera.target;
        let distance = offset.length().max(1e-12);
        let horizontal = offset - up * offset.dot(up);
        let front = horizontal.try_normalize().unwrap_or_else(|| up.any_orthonormal_vector());
        let elevation_deg = (offset.dot(up) / distance).clamp(-1.0, 1.0).asin().to_degrees();
        Orbit { target: camera.target, distance, azimuth_deg: 0.0, elevation_deg, up, front }
    }

    /// The unit vector from the target to the eye.
    pub fn direction(&self) -> DVec3 {
        let (az, el) = (self.azimuth_deg.to_radians(), self.elevation_deg.to_radians());
        let side = self.up.cross(self.front);
        (self.front * az.cos() + side * az.sin()) * el.cos() + self.up * el.sin()
    }

    /// The eye.
    pub fn eye(&self) -> DVec3 {
        self.target + self.direction() * self.distance
    }
}

/// What the viewer shows and what the user has done to it.
pub struct View {
    /// The scene being looked at and edited.
    pub scene: Scene,
    /// Terms, filter, shading override.
    pub options: RenderOptions,
    /// The camera, as an orbit.
    pub orbit: Orbit,
    /// The scene's own camera, for [`View::reset`].
    home: Camera,
    /// A sphere around the objects (for framing and the clip planes),
    /// found once: the meshes do not change.
    centre: DVec3,
    radius: f64,
    /// The pixel last clicked, and its explanation.
    pub selected: Option<Explanation>,
    /// Whether the camera is the scene's own (then its near and far planes
    /// are kept as the file gives them, so the first image is `phong
    /// render`'s).
    at_home: bool,
    renderer: Renderer,
    /// Another backend's frames (the GPU's), where one is set.
    backend: Option<Box<dyn Backend>>,
    /// Why the last frame is the CPU's though another backend is set (an
    /// option it does not draw): for the viewer to say.
    pub backend_error: Option<String>,
}

/// Where a [`View`] can have its frames rendered instead of phong's CPU
/// pipeline (phong-gpu's `Gpu`): an error names what it cannot draw.
pub trait Backend: Send {
    /// One frame of `scene`.
    fn render(&mut self, scene: &Scene, options: &RenderOptions) -> std::result::Result<Framebuffer, String>;
    /// Its name, for the viewer's status line.
    fn name(&self) -> String;
}

impl View {
    /// A view of `scene` from its own camera.
    pub fn new(scene: Scene, options: RenderOptions) -> View {
        let home = scene.camera;
        let (centre, radius) = crate::scene::bounding_sphere(scene.models());
        View {
            orbit: Orbit::of(&home),
            home,
            centre,
            radius,
            scene,
            options,
            selected: None,
            at_home: true,
            renderer: Renderer::default(),
            backend: None,
            backend_error: None,
        }
    }

    /// Renders with `backend` from now on (explanations stay the CPU's:
    /// they are its pipeline's own record of a pixel).
    pub fn set_backend(&mut self, backend: Box<dyn Backend>) {
        self.backend = Some(backend);
    }

    /// The backend's name, where one is set.
    pub fn backend_name(&self) -> Option<String> {
        self.backend.as_ref().map(|b| b.name())
    }

    /// Puts the ground under the model (under the orbit's up axis), or
    /// takes it away.
    pub fn set_ground(&mut self, on: bool) {
        let ground = on
            .then(|| crate::scene::ground::Ground { up: Some(self.orbit.up), ..self.scene.ground.unwrap_or_default() });
        self.scene.set_ground(ground);
        self.selected = None;
    }

    /// Turns the camera for a drag of (dx, dy) pixels (x to the right, y
    /// down): the model turns with the mouse.
    pub fn orbit(&mut self, dx: f64, dy: f64) {
        self.orbit.azimuth_deg -= dx * ORBIT_DEG_PER_PIXEL;
        self.orbit.elevation_deg =
            (self.orbit.elevation_deg + dy * ORBIT_DEG_PER_PIXEL).clamp(-MAX_ELEVATION_DEG, MAX_ELEVATION_DEG);
        self.moved();
    }

    /// Moves the target (and the eye with it) for a drag of (dx, dy)
    /// pixels: what lay under the mouse stays under it at the target's
    /// depth.
    pub fn pan(&mut self, dx: f64, dy: f64) {
        let c = self.camera();
        let f = (c.target - c.eye).normalize();
        let s = f.cross(c.up).normalize_or_zero();
        let u = s.cross(f);
        let per_pixel =
            2.0 * self.orbit.distance * (c.fov_y_deg.to_radians() / 2.0).tan() / self.scene.output.height as f64;
        self.orbit.target += (-s * dx + u * dy) * per_pixel;
        self.moved();
    }

    /// Moves the eye toward the target by `steps` wheel steps (negative:
    /// away).
    pub fn zoom(&mut self, steps: f64) {
        self.orbit.distance =
            (self.orbit.distance * ZOOM_PER_STEP.powf(steps)).clamp(self.radius * 1e-3, self.radius * 1e3);
        self.moved();
    }

    /// Back to the scene's own camera.
    pub fn reset(&mut self) {
        self.orbit = Orbit::of(&self.home);
        self.at_home = true;
        self.scene.camera = self.home;
    }

    /// Keeps the direction and frames the objects as a model opens: their
    /// projected vertices fill 90 % of the frame along their wider axis
    /// (the bounding sphere 90 % of the narrower field of view, where there
    /// are none).
    pub fn frame(&mut self) {
        let dir = (self.orbit.eye() - self.orbit.target).normalize_or(DVec3::Z);
        let (w, h) = (self.scene.output.width, self.scene.output.height);
        let fit = crate::scene::look::fit_along(self.scene.models(), dir, self.orbit.up, self.home.fov_y_deg, w, h);
        if let Some((target, distance)) = fit {
            self.orbit.target = target;
            self.orbit.distance = distance;
            self.moved();
            return;
        }
        let (centre, radius) = (self.centre, self.radius);
        let fov = self.home.fov_y_deg.to_radians() / 2.0;
        let aspect = self.scene.output.width as f64 / self.scene.output.height as f64;
        let half = fov.tan().min(fov.tan() * aspect).atan();
        self.orbit.target = centre;
        self.orbit.distance = radius / (0.9 * half).sin();
        self.moved();
    }

    /// The camera the orbit gives (the scene's own before any move).
    pub fn camera(&self) -> Camera {
        if self.at_home {
            return self.home;
        }
        let eye = self.orbit.eye();
        let d = self.orbit.distance;
        // the clip planes around the objects' sphere, seen from here
        let to_centre = (self.centre - eye).length();
        let near = (to_centre - self.radius * 1.05).max(d * 1e-3).max(1e-6);
        let far = (to_centre + self.radius * 1.05).max(near * 2.0);
        Camera { eye, target: self.orbit.target, up: self.orbit.up, near, far, ..self.home }
    }

    fn moved(&mut self) {
        self.at_home = false;
        self.scene.camera = self.camera();
        self.selected = None;
    }

    /// The image of the current state (the renderer keeps its buffers from
    /// frame to frame; meshes and textures are shared, never reloaded).
    ///
    /// With a backend set, it renders; where it cannot draw the state (an
    /// option it does not have), the frame is the CPU's and
    /// [`View::backend_error`] says why.
    pub fn render(&mut self) -> Framebuffer {
        let mut fb = Framebuffer::default();
        self.render_into(&mut fb);
        fb
    }

    /// [`View::render`] into `fb`, reusing its memory: what a viewer that
    /// draws frame after frame does (a 1280×720 image is 2.7 MB to allocate
    /// and clear otherwise), and what `phong bench` times.
    pub fn render_into(&mut self, fb: &mut Framebuffer) {
        self.scene.camera = self.camera();
        if let Some(b) = self.backend.as_mut() {
            match b.render(&self.scene, &self.options) {
                Ok(image) => {
                    self.backend_error = None;
                    *fb = image;
                    return;
                }
                Err(e) => self.backend_error = Some(e),
            }
        }
        self.renderer.render_into(&self.scene, &self.options, fb)
    }

    /// Explains pixel (x, y) of the current image (top-left origin) and
    /// keeps it as the selection.
    pub fn click(&mut self, x: u32, y: u32) -> Result<&Explanation> {
        self.scene.camera = self.camera();
        let e = explain(&self.scene, &self.options, &[(x, y)])?.remove(0);
        Ok(self.selected.insert(e))
    }
}

impl View {
    /// The current state as a scene file that `phong render` reproduces
    /// byte for byte (with `--terms LIST` where a term is off: the file
    /// says so in its first line). Refused, with what stands in the way,
    /// where the format cannot name a mesh or texture without a companion
    /// file: [`View::scene_toml_with`] writes those.
    pub fn scene_toml(&self) -> std::result::Result<String, String> {
        self.scene_toml_with(&mut crate::scene::write::NoCompanions)
    }

    /// [`View::scene_toml`], each mesh and texture that no file holds
    /// (the demo's meshes, a glTF file's parts, texture maps made in
    /// memory) written to `companions`: whatever the view shows, the file
    /// and its companions render it (the viewer's Save scene, with
    /// [`crate::scene::write::Folder`] beside the file saved).
    pub fn scene_toml_with(
        &self,
        companions: &mut dyn crate::scene::write::Companions,
    ) -> std::result::Result<String, String> {
        let mut scene = self.scene.clone();
        scene.camera = self.camera();
        for o in &mut scene.objects {
            if let Some(shading) = self.options.shading {
                o.options.shading = shading;
            }
            if o.options.filter.is_none() && self.options.filter != crate::options::Filter::Bilinear {
                o.options.filter = Some(self.options.filter);
            }
        }
        let mut text = crate::scene::write::to_toml_with(&scene, companions)?;
        let t = self.options.terms;
        if t != crate::lighting::Terms::ALL {
            let names: Vec<&str> = crate::lighting::Terms::NAMES
                .into_iter()
                .zip([t.diffuse, t.specular, t.ambient, t.emissive])
                .filter_map(|(n, on)| on.then_some(n))
                .collect();
            text = format!("# render with: phong render FILE --terms {}\n{text}", names.join(","));
        }
        Ok(text)
    }
}
