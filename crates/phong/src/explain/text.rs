//! An explanation as text: one pixel's story in the chapter's symbols, each
//! colour with a swatch where the terminal shows colours (`phong explain`'s
//! table, the viewer's panel).

use std::fmt::Write;

use super::{Explanation, Fragment};

/// The table for `e`; `colour`: draw swatches (24-bit ANSI background).
pub fn table(e: &Explanation, colour: bool) -> String {
    let mut t = String::new();
    let sw = |c: [f32; 3]| swatch(c, colour);
    let _ = writeln!(t, "pixel ({}, {})  rgb8 = {:?} {}", e.x, e.y, e.rgb8, swatch8(e.rgb8, colour));
    if e.samples > 1 {
        let _ = writeln!(t, "  {} samples a pixel: rgb8 is their resolve; explained: {}", e.samples, e.sample);
    }
    let Some(f) = &e.fragment else {
        let _ = writeln!(t, "  background: no fragment covers the pixel's centre");
        others(&mut t, e);
        t.push('\n');
        return t;
    };
    fragment(&mut t, f, &sw);
    others(&mut t, e);
    t.push('\n');
    t
}

fn fragment(t: &mut String, f: &Fragment, sw: &dyn Fn([f32; 3]) -> String) {
    let mut mesh = f.mesh.as_deref().unwrap_or("(unnamed)").to_string();
    if let Some(m) = &f.material {
        mesh = format!("{mesh}, material {m}");
    }
    let _ = writeln!(t, "  object {} ({mesh}), triangle {} (vertices {:?})", f.object, f.triangle, f.vertices);
    let b = f.barycentric;
    let _ = writeln!(t, "  barycentric  ({:.4}, {:.4}, {:.4})   depth {:.6}", b[0], b[1], b[2], f.depth);
    let _ = writeln!(t, "  p (world)    {}", v3(f.position));
    let _ = writeln!(t, "  shading      {}", f.shading);
    if let Some(g) = &f.gouraud_vertices {
        for (i, v) in g.iter().enumerate() {
            let _ = writeln!(t, "  vertex {i}     D = {} {}  S = {} {}", v3(v.d), sw(v.d), v3(v.s), sw(v.s));
        }
        let _ = writeln!(t, "  D (interp.)  {} {}", v3(f.normal_interpolated), sw(f.normal_interpolated));
        let _ = writeln!(t, "  S (interp.)  {} {}", v3(f.view_interpolated), sw(f.view_interpolated));
    } else {
        let _ = writeln!(t, "  v_normal     {}  →  n = {}", v3(f.normal_interpolated), v3(f.normal));
        if f.normal == [0.0; 3] {
            // (GL's normalize of such a normal is NaN, which lights nothing)
            let _ = writeln!(t, "               n has no direction: no diffuse, no specular (r = 0)");
        }
        let _ = writeln!(t, "  v_view       {}  →  v = {}", v3(f.view_interpolated), v3(f.view));
    }
    if let Some(uv) = f.texcoord {
        let _ = writeln!(t, "  v_texCoord   ({:.4}, {:.4})", uv[0], uv[1]);
        for x in &f.texels {
            let _ = writeln!(t, "    texel ({}, {}) × {:.4} = {:?}", x.x, x.y, x.weight, x.rgb8);
        }
    }
    if let Some(c) = f.vertex_colour {
        let _ = writeln!(t, "  colour       {} {}  (vertex colour, interpolated; m_d's factor)", v3(c), sw(c));
    }
    let _ = writeln!(t, "  m_d          {} {}", v3(f.m_d), sw(f.m_d));
    if f.gouraud_vertices.is_none() {
        let _ = writeln!(t, "  m_s {}  m_a {}  sh {}", v3(f.m_s), v3(f.m_a), f.shininess);
    }
    for (i, l) in f.lights.iter().enumerate() {
        let _ = writeln!(t, "  light {i} ({}):", l.kind);
        let _ = writeln!(t, "    l = {}   n·l = {:.5}", v3(l.l), l.n_dot_l);
        if l.specular_model == "phong" {
            let _ = writeln!(t, "    r = 2n(n·l) − l = {}   r·v = {:.5}", v3(l.r), l.r_dot_v);
        } else {
            let _ = writeln!(t, "    h = normalize(l + v) = {}   n·h = {:.5}", v3(l.r), l.r_dot_v);
        }
        if l.kind != "directional" {
            let cone = l.cone.map(|c| format!(" (cone {c:.4})")).unwrap_or_default();
            let _ = writeln!(t, "    attenuation × cone = {:.5}{cone}", l.factor);
        }
        let _ = writeln!(t, "    diffuse   max(n·l, 0) s_d ⊗ m_d    = {} {}", v3(l.diffuse), sw(l.diffuse));
        let _ = writeln!(t, "    specular  max(r·v, 0)^sh s_s ⊗ m_s = {} {}", v3(l.specular), sw(l.specular));
        let _ = writeln!(t, "    ambient   s_a ⊗ m_a                = {} {}", v3(l.ambient), sw(l.ambient));
        if let Some(s) = &l.shadow {
            let stored = s.stored_depth.map_or("none (nothing drawn there)".into(), |d| format!("{d:.5}"));
            let _ = writeln!(
                t,
                "    shadow ({}): depth from the light d = {:.5}, stored d_s = {stored}, bias {:.5}",
                s.mode, s.light_depth, s.bias
            );
            let _ = writeln!(
                t,
                "      lit where d − bias ≤ d_s: {} of {} samples → diffuse and specular × {:.4}",
                s.lit_samples, s.samples, s.lit
            );
        }
    }
    if f.gouraud_vertices.is_none() {
        let _ = writeln!(t, "  emissive     m_e = {} {}", v3(f.emissive), sw(f.emissive));
    }
    let _ = writeln!(t, "  sum          {} {}", v3(f.sum), sw(f.sum));
    if f.transformed != f.sum {
        let _ = writeln!(t, "  output transform → {}", v3(f.transformed));
    }
    let _ = writeln!(t, "  clamped      {}  →  8 bits {:?}", v3(f.clamped), f.computed_rgb8);
}

fn others(t: &mut String, e: &Explanation) {
    for o in &e.others {
        let depth = o.depth.map(|d| format!("depth {d:.6}, ")).unwrap_or_default();
        let _ = writeln!(t, "  also covered by object {} triangle {} ({depth}lost: {})", o.object, o.triangle, o.lost);
    }
}

fn v3(c: [f32; 3]) -> String {
    format!("({:.4}, {:.4}, {:.4})", c[0], c[1], c[2])
}

fn swatch(c: [f32; 3], colour: bool) -> String {
    swatch8(c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8), colour)
}

fn swatch8(c: [u8; 3], colour: bool) -> String {
    if colour {
        format!("\x1b[48;2;{};{};{}m    \x1b[0m", c[0], c[1], c[2])
    } else {
        String::new()
    }
}
