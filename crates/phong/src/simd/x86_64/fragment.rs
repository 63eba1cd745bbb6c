//! The fragment stage's portable lanes ([`crate::pipeline::fragment`])
//! compiled for AVX2: the same source, wider registers, and the AVX2
//! gathers for bilinear textures.

use super::Avx2;
use crate::pipeline::fragment::{self, FragmentUniforms, TileTarget};
use crate::pipeline::output::TileRows;
use crate::pipeline::raster::TileFragments;
use crate::pipeline::setup::Triangles;
use crate::simd::Isa;

/// [`fragment::shade_tile_lanes`] with AVX2.
pub fn shade_tile(
    avx2: Avx2,
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    fragments: &TileFragments,
    target: TileTarget,
    rows: &mut TileRows,
) {
    // SAFETY: the token proves the CPU has AVX2.
    unsafe { shade_tile_avx2(avx2, uniforms, triangles, fragments, target, rows) }
}

#[target_feature(enable = "avx2")]
fn shade_tile_avx2(
    avx2: Avx2,
    uniforms: &[FragmentUniforms],
    triangles: &Triangles,
    fragments: &TileFragments,
    target: TileTarget,
    rows: &mut TileRows,
) {
    fragment::shade_tile_lanes(Isa::Avx2(avx2), uniforms, triangles, fragments, target, rows);
}
