//! The choices a scene file or the command line makes, which the scene
//! holds and the stages read: plain types, below both.

use glam::Vec3;

use crate::colour::srgb_encode;

/// Where lighting is computed (the chapter's is [`Shading::Phong`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Shading {
    /// Per fragment, from interpolated normals: the chapter's.
    #[default]
    Phong,
    /// Per vertex, the colours interpolated.
    Gouraud,
    /// Per fragment, with one face normal per triangle.
    Flat,
}

/// Which faces a draw call culls (glCullFace); none by default, as the
/// scene format says.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Cull {
    /// Nothing culled: the chapter's (and the format's default).
    #[default]
    None,
    /// Back faces (clockwise on screen) culled.
    Back,
    /// Front faces (counter-clockwise on screen) culled.
    Front,
}

/// How a texel value is read between texel centres.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Filter {
    /// GL_NEAREST: the texel the coordinate falls in.
    Nearest,
    /// GL_LINEAR on the base level: the scene format's default.
    #[default]
    Bilinear,
    /// GL_LINEAR_MIPMAP_LINEAR: bilinear in the two mip levels nearest the
    /// level of detail, blended (GL_LINEAR when magnified).
    Trilinear,
}

/// How the output colour is encoded (`[output] color`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ColourSpace {
    /// No conversion anywhere: the chapter's.
    #[default]
    Linear,
    /// Textures decoded from sRGB, shading in linear light, output encoded
    /// to sRGB.
    Srgb,
}

/// `[output] tone_map`: how colours above 1 are brought into range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ToneMap {
    /// Clamp, as the chapter does.
    #[default]
    None,
    /// c / (1 + c) per channel.
    Reinhard,
    /// The ACES filmic curve (Narkowicz's fit).
    Aces,
}

/// What happens to a shaded colour before it is written as 8 bits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutputTransform {
    /// Colours are multiplied by this first.
    pub exposure: f32,
    /// Then brought into range.
    pub tone_map: ToneMap,
    /// Then encoded.
    pub colour: ColourSpace,
}

impl Default for OutputTransform {
    fn default() -> Self {
        OutputTransform { exposure: 1.0, tone_map: ToneMap::None, colour: ColourSpace::Linear }
    }
}

impl OutputTransform {
    /// The chapter's: nothing before the clamp.
    pub fn is_identity(&self) -> bool {
        *self == OutputTransform::default()
    }

    /// Exposure, tone map and encoding of one linear colour.
    #[inline]
    pub fn apply(&self, c: Vec3) -> Vec3 {
        let c = c * self.exposure;
        let c = match self.tone_map {
            ToneMap::None => c,
            ToneMap::Reinhard => {
                let c = c.max(Vec3::ZERO);
                c / (Vec3::ONE + c)
            }
            ToneMap::Aces => {
                let c = c.max(Vec3::ZERO);
                // the fit rises a little past 1 (to 2.51 / 2.43): clamped
                ((c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14)).min(Vec3::ONE)
            }
        };
        match self.colour {
            ColourSpace::Linear => c,
            ColourSpace::Srgb => Vec3::new(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z)),
        }
    }
}
