//! Wavefront OBJ, parsed by `tobj`.
//!
//! `v`, `vt`, `vn` and `f` are read (polygons fan-triangulated, negative
//! indices relative). `mtllib` and `usemtl` are read here as names: which
//! material libraries the file names, and which material each triangle
//! is drawn with ([`super::mtl`] reads the libraries; the loader splits
//! the mesh into one part per material). Unique (position, texcoord, normal) corners become
//! vertices. A mesh without normals gets smooth area-weighted ones, computed
//! per `v` line before the corners are split, across the file's `o` and
//! `g` groups (tobj splits the groups, so a file without normals is read
//! again as one group: seams would show where groups meet). Vertex colours
//! (`v x y z r g b`) are kept, one per `v` line.
//!
//! A file whose face corners mix those that name a `vt` (or a `vn`) with
//! those that do not is read as the chapter's reference reads it: a corner
//! without a `vt` gets texture coordinate (0, 0), one without a `vn` the
//! smooth normal of its `v`; tobj would give it the previous corner's.
//! Where no corner names any, the `vt` (`vn`) lines are unused.

use std::collections::HashMap;
use std::io::{BufRead, Read};
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::error::{Error, Result};
use crate::limits::Limits;
use crate::mesh::{smooth_normals, Mesh};

/// An OBJ file read: its groups as one mesh, and the materials its
/// triangles name.
#[derive(Clone, Debug, Default)]
pub struct ObjFile {
    /// Every face of the file, in its order.
    pub mesh: Mesh,
    /// `mtllib` names, each with its line.
    pub libraries: Vec<(String, usize)>,
    /// The names `usemtl` gives, in the order of first use.
    pub materials: Vec<String>,
    /// Per triangle, its index in `materials` (`None` before any `usemtl`);
    /// empty where the file has no `usemtl`.
    pub triangle_material: Vec<Option<u32>>,
}

/// A Wavefront OBJ mesh (its groups as one mesh) from the file's `bytes`
/// (held to the limits as it was read: what tobj builds is a few times the
/// text's size at most).
pub fn load(path: &Path, bytes: &[u8], limits: &Limits) -> Result<Mesh> {
    Ok(load_file(path, bytes, limits)?.mesh)
}

/// [`load`], with the material names the file gives.
pub fn load_file(path: &Path, bytes: &[u8], _limits: &Limits) -> Result<ObjFile> {
    let (joined, lines) = join_continuations(bytes);
    let bytes = joined.as_deref().unwrap_or(bytes);
    let tidied = tidy(bytes);
    let bytes = tidied.as_deref().unwrap_or(bytes);
    // a line number of the joined text is the file's line where it began
    let original = |l: usize| lines.as_ref().and_then(|m| m.get(l.saturating_sub(1)).copied()).unwrap_or(l);
    let read = |bytes: &[u8]| {
        let mut reader = LineCounter::new(bytes);
        let options =
            tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
        match tobj::load_obj_buf(&mut reader, &options, |_| Err(tobj::LoadError::GenericFailure)) {
            Ok((models, _materials)) => Ok(models),
            Err(e) => Err(locate(path, bytes, e, reader.line(), original)),
        }
    };
    let corners = CornerKinds::of(bytes);
    let mut models = read(bytes)?;
    if models.len() > 1 && (corners.named.is_some() || !corners.any_vn || !models.iter().any(|m| has_normals(&m.mesh)))
    {
        // smooth normals shared across groups, or tobj's corners in the
        // file's order: the groups made one
        models = read(&ungrouped(bytes))?;
    }
    let mut mesh = Mesh::default();
    let any_texcoords = corners.any_vt && models.iter().any(|m| uses_texcoords(&m.mesh));
    let mut first_corner = 0;
    for model in &models {
        append(&mut mesh, &model.mesh, any_texcoords, &corners, first_corner);
        first_corner += model.mesh.indices.len();
    }
    if mesh.colours.len() != mesh.positions.len() {
        mesh.colours.clear(); // some groups without: none
    }
    let (libraries, materials, mut triangle_material) = material_names(bytes, original);
    if triangle_material.len() != mesh.triangles.len() || materials.is_empty() {
        triangle_material.clear();
    }
    Ok(ObjFile { mesh, libraries, materials, triangle_material })
}

/// The `mtllib` names (with the file's line), the `usemtl` names in the
/// order of first use, and per triangle the material it is drawn with, as
/// tobj gives the triangles: each face of 3 or more corners fanned into
/// corners − 2, in the file's order.
#[allow(clippy::type_complexity)]
fn material_names(
    bytes: &[u8],
    original: impl Fn(usize) -> usize,
) -> (Vec<(String, usize)>, Vec<String>, Vec<Option<u32>>) {
    let (mut libraries, mut names, mut of) = (Vec::new(), Vec::<String>::new(), Vec::new());
    let mut current: Option<u32> = None;
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let word = first_word(line);
        let rest = || String::from_utf8_lossy(&line.trim_ascii()[word.len()..]).trim().to_string();
        match word {
            b"mtllib" => libraries.push((rest(), original(i + 1))),
            b"usemtl" => {
                let name = rest();
                current = Some(match names.iter().position(|n| *n == name) {
                    Some(k) => k as u32,
                    None => {
                        names.push(name);
                        names.len() as u32 - 1
                    }
                });
            }
            b"f" => {
                let corners = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty()).count() - 1;
                if corners >= 3 {
                    of.extend(std::iter::repeat_n(current, corners - 2));
                }
            }
            _ => {}
        }
    }
    (libraries, names, of)
}

/// `mesh` split into `groups` meshes, triangle `t` going to
/// `group_of[t]`: each the vertices its triangles use, in the order they
/// first use them (as an OBJ file of those faces alone would give them).
pub fn split(mesh: &Mesh, group_of: &[u32], groups: usize) -> Vec<Mesh> {
    let mut order: Vec<Vec<usize>> = vec![Vec::new(); groups];
    for (t, &g) in group_of.iter().enumerate() {
        order[g as usize].push(t);
    }
    let mut index = vec![u32::MAX; mesh.positions.len()];
    let mut out = Vec::with_capacity(groups);
    for triangles in order {
        let mut part = Mesh::default();
        let mut used = Vec::new();
        for t in triangles {
            let tri = mesh.triangles[t].map(|v| {
                let v = v as usize;
                if index[v] == u32::MAX {
                    index[v] = part.positions.len() as u32;
                    used.push(v);
                    part.positions.push(mesh.positions[v]);
                    part.normals.push(mesh.normals[v]);
                    if let Some(&t) = mesh.texcoords.get(v) {
                        part.texcoords.push(t);
                    }
                    if let Some(&c) = mesh.colours.get(v) {
                        part.colours.push(c);
                    }
                }
                index[v]
            });
            part.triangles.push(tri);
        }
        // (only the entries this part set: the next starts clear)
        for v in used {
            index[v] = u32::MAX;
        }
        out.push(part);
    }
    out
}

/// OBJ's `\` at the end of a line continues it on the next (tobj does not
/// read them): the text with each such line joined to the next, and for
/// each line of it the file's line where it began; `None` for a file with
/// no continuation (the common case: nothing copied).
fn join_continuations(bytes: &[u8]) -> (Option<Vec<u8>>, Option<Vec<usize>>) {
    let continued =
        |i: usize| bytes[i] == b'\\' && (bytes.get(i + 1) == Some(&b'\n') || bytes.get(i + 1..i + 3) == Some(b"\r\n"));
    if !(0..bytes.len()).any(continued) {
        return (None, None);
    }
    let mut out = Vec::with_capacity(bytes.len());
    let mut starts = vec![1];
    let (mut line, mut i) = (1, 0);
    while i < bytes.len() {
        if continued(i) {
            // the backslash and the line break become one space
            out.push(b' ');
            i += if bytes[i + 1] == b'\r' { 3 } else { 2 };
            line += 1;
            continue;
        }
        out.push(bytes[i]);
        if bytes[i] == b'\n' {
            line += 1;
            starts.push(line);
        }
        i += 1;
    }
    (Some(out), Some(starts))
}

/// What tobj does not read but OBJ files have (and the chapter's reference
/// reads): a comment after a statement (`f 1 2 3 # a quad's half`), text
/// that is not UTF-8 (Latin-1 names and comments from older exporters: read
/// as Latin-1, as the reference does), and a `vt` with one coordinate
/// (v = 0). The text with those mended, line for line; `None` for a file
/// with none of them (the common case: nothing copied).
fn tidy(bytes: &[u8]) -> Option<Vec<u8>> {
    let lines = || bytes.split_inclusive(|&b| b == b'\n');
    let vt_u = |s: &[u8]| {
        first_word(s) == b"vt" && s.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty()).count() == 2
    };
    let statement = |line: &[u8]| -> usize { line.iter().position(|&b| b == b'#').unwrap_or(line.len()) };
    let untidy = |line: &[u8]| {
        let s = &line[..statement(line)];
        (s.len() < line.len() && !s.trim_ascii().is_empty()) || vt_u(s)
    };
    if std::str::from_utf8(bytes).is_ok() && !lines().any(untidy) {
        return None;
    }
    let mut out = Vec::with_capacity(bytes.len() + 64);
    for line in lines() {
        let end = line.len() - line.iter().rev().take_while(|&&b| b == b'\n' || b == b'\r').count();
        let s = &line[..statement(&line[..end])];
        if s.is_ascii() {
            out.extend_from_slice(s);
        } else {
            // Latin-1: each byte its code point, as UTF-8 (valid UTF-8 is kept)
            match std::str::from_utf8(s) {
                Ok(_) => out.extend_from_slice(s),
                Err(_) => out.extend(s.iter().map(|&b| b as char).collect::<String>().bytes()),
            }
        }
        if vt_u(s) {
            out.extend_from_slice(b" 0");
        }
        out.extend_from_slice(&line[end..]);
    }
    Some(out)
}

fn first_word(line: &[u8]) -> &[u8] {
    line.split(|b| b.is_ascii_whitespace()).find(|w| !w.is_empty()).unwrap_or_default()
}

/// The text with its `o`, `g` and `usemtl` lines made comments (the line
/// numbers kept), so that tobj reads one group.
fn ungrouped(bytes: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(bytes.len() + 64);
    for line in bytes.split_inclusive(|&b| b == b'\n') {
        if matches!(first_word(line), b"o" | b"g" | b"usemtl") {
            out.push(b'#');
        }
        out.extend_from_slice(line);
    }
    out
}

/// What the face corners of a file name (`f v`, `f v/vt`, `f v//vn`,
/// `f v/vt/vn`): tobj fills a corner's missing `vt` or `vn` with the
/// previous corner's, so where they are mixed, which corner named which is
/// read here, in the order tobj gives the corners (each face of 3 or more
/// fanned from its first corner, the file read as one group).
struct CornerKinds {
    /// Some corner names a `vt`.
    any_vt: bool,
    /// Some corner names a `vn`.
    any_vn: bool,
    /// Per corner, whether it names a `vt` and a `vn`: only where some do
    /// and some do not (the common file has none of this).
    named: Option<Vec<[bool; 2]>>,
}

impl CornerKinds {
    fn of(bytes: &[u8]) -> CornerKinds {
        // per face corner (not yet fanned): bit 0 a vt, bit 1 a vn
        let mut faces: Vec<u8> = Vec::new();
        let mut starts: Vec<usize> = Vec::new();
        for line in bytes.split(|&b| b == b'\n') {
            let mut words = line.split(|b| b.is_ascii_whitespace()).filter(|w| !w.is_empty());
            if words.next() != Some(b"f") {
                continue;
            }
            let start = faces.len();
            for corner in words {
                let mut fields = corner.split(|&b| b == b'/');
                fields.next();
                let vt = fields.next().is_some_and(|f| !f.is_empty());
                let vn = fields.next().is_some_and(|f| !f.is_empty());
                faces.push(vt as u8 | (vn as u8) << 1);
            }
            if faces.len() - start >= 3 {
                starts.push(start);
            } else {
                faces.truncate(start); // points and lines: not drawn
            }
        }
        let (any, all) = faces.iter().fold((0u8, 3u8), |(any, all), &k| (any | k, all & k));
        let named = (any != all).then(|| {
            let mut named = Vec::with_capacity(faces.len() * 3);
            for (i, &start) in starts.iter().enumerate() {
                let end = starts.get(i + 1).copied().unwrap_or(faces.len());
                let kind = |k: usize| [faces[k] & 1 != 0, faces[k] & 2 != 0];
                for c in start + 1..end - 1 {
                    named.extend([kind(start), kind(c), kind(c + 1)]);
                }
            }
            named
        });
        CornerKinds { any_vt: any & 1 != 0, any_vn: any & 2 != 0, named }
    }

    /// Whether corner `k` (in the file's order) names a vt and a vn.
    fn named(&self, k: usize) -> [bool; 2] {
        self.named.as_ref().and_then(|n| n.get(k).copied()).unwrap_or([true, true])
    }
}

fn has_normals(m: &tobj::Mesh) -> bool {
    !m.normals.is_empty() && m.normal_indices.len() == m.indices.len()
}

fn uses_texcoords(m: &tobj::Mesh) -> bool {
    !m.texcoords.is_empty() && m.texcoord_indices.len() == m.indices.len()
}

/// Adds one tobj model's triangles to `out`, one vertex per distinct corner.
/// `first_corner`: where its corners begin among the file's.
fn append(out: &mut Mesh, m: &tobj::Mesh, want_texcoords: bool, corners: &CornerKinds, first_corner: usize) {
    let positions: Vec<Vec3> = m.positions.chunks_exact(3).map(Vec3::from_slice).collect();
    let has_normals = corners.any_vn && has_normals(m);
    let has_texcoords = want_texcoords && uses_texcoords(m);
    let has_colours = m.vertex_color.len() == m.positions.len() && !m.positions.is_empty();
    let tris: Vec<[u32; 3]> = m.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    let smooth = if has_normals && corners.named.is_none() { Vec::new() } else { smooth_normals(&positions, &tris) };
    let mut corner_to_vertex: HashMap<(u32, u32, u32), u32> = HashMap::new();
    let mut tri = [0u32; 3];
    for (k, &p) in m.indices.iter().enumerate() {
        let [named_vt, named_vn] = corners.named(first_corner + k);
        // (u32::MAX: none, as (0, 0) or the smooth normal of p)
        let t = if has_texcoords && named_vt { m.texcoord_indices[k] } else { u32::MAX };
        let n = if has_normals && named_vn { m.normal_indices[k] } else { u32::MAX };
        let next = out.positions.len() as u32;
        let v = *corner_to_vertex.entry((p, t, n)).or_insert_with(|| {
            out.positions.push(positions[p as usize]);
            out.normals.push(if n != u32::MAX {
                Vec3::from_slice(&m.normals[n as usize * 3..n as usize * 3 + 3])
            } else {
                smooth[p as usize]
            });
            if has_colours {
                out.colours.push(Vec3::from_slice(&m.vertex_color[p as usize * 3..p as usize * 3 + 3]));
            }
            if want_texcoords {
                out.texcoords.push(if t != u32::MAX {
                    Vec2::from_slice(&m.texcoords[t as usize * 2..t as usize * 2 + 2])
                } else {
                    Vec2::ZERO
                });
            }
            next
        });
        tri[k % 3] = v;
        if k % 3 == 2 {
            out.triangles.push(tri);
        }
    }
}

/// Turns a tobj error into one naming the line. Parse errors stop tobj on
/// the line it just read; index errors are found at the end of an object, so
/// the face is looked for again here.
fn locate(path: &Path, bytes: &[u8], e: tobj::LoadError, line: usize, original: impl Fn(usize) -> usize) -> Error {
    use tobj::LoadError as E;
    let line = original(line);
    let what = match e {
        E::PositionParseError => "malformed `v`: expected 3 numbers",
        E::NormalParseError => "malformed `vn`: expected 3 numbers",
        E::TexcoordParseError => "malformed `vt`: expected 2 numbers",
        E::FaceParseError => "malformed `f`: expected vertex indices such as `1/2/3`",
        E::ColorParseError => "malformed vertex colour: expected 3 numbers",
        E::InvalidPolygon => "malformed face: expected at least 3 corners",
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds | E::FaceColorOutOfBounds => {
            return match find_bad_index(bytes) {
                Some((l, msg)) => Error::at_line(path, original(l), msg),
                None => Error::input(path, format!("{e}")),
            };
        }
        E::ReadError => return Error::at_line(path, line, "cannot read this line: expected UTF-8 text"),
        _ => return Error::at_line(path, line, format!("{e}")),
    };
    Error::at_line(path, line, what)
}

/// The first face corner whose index is 0 or past the data it refers to.
fn find_bad_index(bytes: &[u8]) -> Option<(usize, String)> {
    let text = std::str::from_utf8(bytes).ok()?;
    let (mut nv, mut nt, mut nn) = (0i64, 0i64, 0i64);
    let lines: Vec<&str> = text.lines().collect();
    // positive indices may point forward, so they are checked against totals
    let mut totals = (0i64, 0i64, 0i64);
    for l in &lines {
        match l.split_whitespace().next() {
            Some("v") => totals.0 += 1,
            Some("vt") => totals.1 += 1,
            Some("vn") => totals.2 += 1,
            _ => {}
        }
    }
    for (i, l) in lines.iter().enumerate() {
        let mut words = l.split_whitespace();
        match words.next() {
            Some("v") => nv += 1,
            Some("vt") => nt += 1,
            Some("vn") => nn += 1,
            Some("f") => {
                for corner in words {
                    for (k, s) in corner.split('/').enumerate() {
                        let (Ok(idx), Some((now, total, name))) = (
                            s.parse::<i64>(),
                            [(nv, totals.0, "v"), (nt, totals.1, "vt"), (nn, totals.2, "vn")].get(k).copied(),
                        ) else {
                            continue;
                        };
                        let ok = if idx > 0 { idx <= total } else { idx < 0 && -idx <= now };
                        if !ok {
                            return Some((
                                i + 1,
                                format!("face index {idx} is out of range: expected 1 ..= {total} or −1 ..= −{now} (`{name}` lines)"),
                            ));
                        }
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// A reader that counts the lines handed out, so that a parse error can name
/// its line.
struct LineCounter<R> {
    inner: R,
    newlines: usize,
    at_line_start: bool,
}

impl<R: BufRead> LineCounter<R> {
    fn new(inner: R) -> Self {
        LineCounter { inner, newlines: 0, at_line_start: true }
    }

    /// The 1-based number of the last line read (tobj reads a whole line,
    /// newline included, before parsing it).
    fn line(&self) -> usize {
        if self.at_line_start {
            self.newlines.max(1)
        } else {
            self.newlines + 1
        }
    }

    fn count(&mut self, bytes: &[u8]) {
        self.newlines += bytes.iter().filter(|&&b| b == b'\n').count();
        if let Some(&last) = bytes.last() {
            self.at_line_start = last == b'\n';
        }
    }
}

impl<R: BufRead> Read for LineCounter<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count(&buf[..n]);
        Ok(n)
    }
}

impl<R: BufRead> BufRead for LineCounter<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }

    fn consume(&mut self, amt: usize) {
        if let Ok(buf) = self.inner.fill_buf() {
            let bytes = &buf[..amt.min(buf.len())];
            let newlines = bytes.iter().filter(|&&b| b == b'\n').count();
            let last = bytes.last().copied();
            self.newlines += newlines;
            if let Some(last) = last {
                self.at_line_start = last == b'\n';
            }
        }
        self.inner.consume(amt);
    }
}
