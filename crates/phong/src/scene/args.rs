//! The camera and look options as command-line flags (`--view`,
//! `--azimuth`, `--size`, `--background`…), checked and turned into a
//! [`Look`]: one definition for the `phong` program and the viewer (the
//! `clap` feature).

use clap::Args;

use super::look::{self, Look};
use crate::lighting::ShadowMode;

/// The error of a bad flag: one line naming it.
type Result<T> = std::result::Result<T, String>;

macro_rules! bail {
    ($($t:tt)*) => { return Err(format!($($t)*)) };
}

macro_rules! anyhow {
    ($($t:tt)*) => { format!($($t)*) };
}

/// The camera and look flags.
#[derive(Args, Clone, Debug, Default)]
pub struct LookArgs {
    /// Image size WxH in pixels, for --width and --height together
    #[arg(long, value_name = "WxH")]
    pub size: Option<String>,
    /// Look from front, back, left, right, top, bottom or iso (the model
    /// framed to fill 90 % of the image)
    #[arg(long, value_name = "NAME")]
    pub view: Option<String>,
    /// Turn the camera DEG degrees around the model, counter-clockwise seen
    /// from above (90 is the right side)
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub azimuth: Option<f64>,
    /// Raise the camera DEG degrees above the model's equator (90 is the top)
    #[arg(long, value_name = "DEG", allow_negative_numbers = true)]
    pub elevation: Option<f64>,
    /// The model's up axis: +x, -x, +y, -y, +z or -z (default +y; +z for STL)
    #[arg(long, value_name = "AXIS", allow_hyphen_values = true)]
    pub up: Option<String>,
    /// Closer (> 1) or farther (< 1) than the framed distance
    #[arg(long, value_name = "F")]
    pub zoom: Option<f64>,
    /// The vertical field of view in degrees (default 40 for a bare mesh)
    #[arg(long, value_name = "DEG")]
    pub fov: Option<f64>,
    /// The background colour: #rrggbb, #rgb or r,g,b in 0–1
    #[arg(long, value_name = "COLOR")]
    pub background: Option<String>,
    /// m_d of every object: #rrggbb, #rgb or r,g,b in 0–1
    #[arg(long, value_name = "COLOR")]
    pub color: Option<String>,
    /// The direction towards the (first) light, in world space
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true)]
    pub light_dir: Option<String>,
    /// A transparent background: RGBA PNG, alpha 0 where no fragment covers
    #[arg(long)]
    pub transparent: bool,
    /// Shadows from every light: hard or pcf (soft-edged), or none
    #[arg(long, value_name = "MODE")]
    pub shadow: Option<String>,
    /// A ground under the model, for its shadow to fall on
    #[arg(long)]
    pub ground: bool,
    /// Draw the meshes' vertex colours as m_d (a mesh file alone does where it has them)
    #[arg(long, conflicts_with = "no_vertex_colors")]
    pub vertex_colors: bool,
    /// Leave the meshes' vertex colours out
    #[arg(long)]
    pub no_vertex_colors: bool,
}

impl LookArgs {
    /// The options given, checked.
    pub fn look(&self) -> Result<Look> {
        let direction = match (&self.view, self.azimuth, self.elevation) {
            (Some(v), None, None) => Some(
                look::named_view(v)
                    .ok_or_else(|| anyhow!("--view {v}: expected front, back, left, right, top, bottom or iso"))?,
            ),
            (Some(_), _, _) => bail!("--view: expected either --view or --azimuth/--elevation, not both"),
            (None, None, None) => None,
            (None, az, el) => Some((az.unwrap_or(0.0), el.unwrap_or(0.0))),
        };
        if let Some((az, el)) = direction {
            if !az.is_finite() {
                bail!("--azimuth {az}: expected a number of degrees");
            }
            if !(-90.0..=90.0).contains(&el) {
                bail!("--elevation {el}: expected -90 ..= 90 degrees");
            }
        }
        let up = match &self.up {
            Some(a) => Some(look::parse_axis(a).ok_or_else(|| anyhow!("--up {a}: expected +x, -x, +y, -y, +z or -z"))?),
            None => None,
        };
        if let Some(z) = self.zoom {
            if !(z.is_finite() && z > 0.0 && z <= 1e6) {
                bail!("--zoom {z}: expected a factor above 0 (1 frames the model, 2 is twice as close)");
            }
        }
        if let Some(f) = self.fov {
            if !(f > 0.0 && f < 180.0) {
                bail!("--fov {f}: expected degrees between 0 and 180");
            }
        }
        let colour = |flag: &str, v: &Option<String>| -> Result<Option<glam::Vec3>> {
            v.as_deref()
                .map(|c| {
                    look::parse_colour(c).ok_or_else(|| anyhow!("--{flag} {c}: expected #rrggbb, #rgb or r,g,b in 0–1"))
                })
                .transpose()
        };
        let light_dir = match &self.light_dir {
            Some(d) => {
                let bad = || anyhow!("--light-dir {d}: expected X,Y,Z, three numbers not all 0");
                let v: Vec<f32> = d
                    .split(',')
                    .map(|c| c.trim().parse::<f32>())
                    .collect::<std::result::Result<_, _>>()
                    .map_err(|_| bad())?;
                let v = glam::Vec3::from_slice(v.get(..3).filter(|_| v.len() == 3).ok_or_else(bad)?);
                if !(v.is_finite() && v.length() > 1e-6) {
                    return Err(bad());
                }
                Some(v)
            }
            None => None,
        };
        let shadow = match self.shadow.as_deref() {
            None => None,
            Some("none") => Some(ShadowMode::None),
            Some("hard") => Some(ShadowMode::Hard),
            Some("pcf") => Some(ShadowMode::Pcf),
            Some(other) => bail!("--shadow {other}: expected none, hard or pcf"),
        };
        Ok(Look {
            vertex_colours: match (self.vertex_colors, self.no_vertex_colors) {
                (true, _) => Some(true),
                (_, true) => Some(false),
                _ => None,
            },
            shadow,
            ground: self.ground,
            distance: None,
            direction,
            up,
            zoom: self.zoom,
            fov_y_deg: self.fov,
            background: colour("background", &self.background)?,
            colour: colour("color", &self.color)?,
            light_dir,
        })
    }

    /// `--size WxH`, checked.
    pub fn size(&self) -> Result<Option<(u32, u32)>> {
        let Some(s) = &self.size else { return Ok(None) };
        let bad = || anyhow!("--size {s}: expected WxH, two whole numbers such as 640x480");
        let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        Ok(Some((w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?)))
    }
}
