//! Wavefront OBJ import: [`Mesh::load_obj`].
//!
//! Why a pre-scan in front of tobj: tobj's errors carry no line number, and tobj accepts input that an
//! oracle should refuse (forward references to vertices declared later, `inf` and `NaN` coordinates,
//! one- and two-vertex faces and `l` polylines that it blows up into degenerate triangles, vertex
//! colours on only some `v` lines that make it fail later without saying where). So this module reads
//! the file once, checks every statement with the line it is on, and hands tobj only the statements it
//! checked (`v` `vt` `vn` `f`, comments stripped). tobj then does what it is good at: triangulating
//! polygons as fans and giving each distinct `v/vt/vn` triple of the file one vertex.
//!
//! Everything here is deterministic: the same file gives the same bytes on every run and platform
//! (tobj numbers vertices in order of first use; computed normals use the fixed-order IEEE arithmetic
//! of [`crate::math`]).

use std::io::Read;
use std::path::Path;

use glam::{Vec2, Vec3};

use crate::error::{Error, Result};
use crate::math::{dot3, normalize3};
use crate::render::mesh::Mesh;

/// The most vertices [`Mesh::load_obj`] accepts: per kind of statement (`v`, `vt`, `vn`) in the file,
/// and in the returned mesh (after splitting vertices whose corners have different `vt` or `vn`).
pub const MAX_OBJ_VERTICES: usize = 10_000_000;

/// The most triangles (after triangulating polygons) [`Mesh::load_obj`] accepts.
pub const MAX_OBJ_TRIANGLES: usize = 20_000_000;

/// Larger files are refused before they are read whole into memory.
const MAX_OBJ_BYTES: u64 = 2 << 30;

/// Longest piece of the file quoted in an error message.
const MAX_QUOTE_CHARS: usize = 32;

impl Mesh {
    /// Loads a Wavefront OBJ file as one indexed triangle mesh, with its texture coordinates if it has
    /// them for every vertex.
    ///
    /// - All objects and groups (`o`, `g`) of the file are merged into one mesh. A vertex is one
    ///   `v/vt/vn` combination of the file: corners that share it share one vertex of the mesh, even
    ///   across groups; corners with the same `v` but another `vt` or `vn` get separate vertices.
    /// - Polygons are triangulated as a fan from their first corner (right for convex polygons), which
    ///   keeps the file's winding: counter-clockwise seen from outside is the convention of
    ///   [`Mesh`], as it is OBJ's.
    /// - `v x y z w` divides by `w`; vertex colours (`v x y z r g b`) are ignored. Negative (relative)
    ///   indices count back from the last statement of their kind before the face.
    /// - Normals: when every vertex has a `vn`, they are returned exactly as written (not
    ///   renormalised). Otherwise all normals are computed, smooth: each triangle's unnormalised face
    ///   normal `(b - a) x (c - a)` (area-weighted) is added to its three vertices, triangles in file
    ///   order, then each sum is normalised with [`normalize3`]. A vertex whose sum is zero (it is only
    ///   in degenerate triangles) gets `(0, 1, 0)`; a sum too large or too small to square in `f32` is
    ///   first divided by its largest component. Smoothing groups (`s`) are ignored.
    /// - Texture coordinates (the second value) are returned with OBJ's `v` flipped to a top-left
    ///   origin, `v' = 1 - v` in `f32`: OBJ puts `v = 0` at the bottom of an image, skyrast stores
    ///   images top row first (row 0 at `v' = 0`). They are `None` unless every vertex has a `vt`;
    ///   one listed as `vt u` has `v = 0`, a third component (`w`) is ignored.
    /// - `mtllib`, `usemtl`, `s`, `l`, `p`, comments (`#` to the end of a line) and statements it does
    ///   not know are ignored; no material file is opened. A UTF-8 byte-order mark is skipped.
    ///
    /// # Errors
    ///
    /// - [`Error::Unreadable`] naming `path` when it cannot be read (absent, a folder...).
    /// - [`Error::Scene`] naming `path` for a malformed file, with `line N: ` and what is wrong where
    ///   there is a line: text that is not UTF-8; a `v`, `vt` or `vn` whose values are missing, too many
    ///   or not finite `f32` numbers (or `w = 0`); a face with fewer than 3 corners, or an index that is
    ///   not an integer, is 0, or is not among the statements of its kind declared so far (OBJ indices
    ///   count from 1; a face may not refer forward); more than [`MAX_OBJ_VERTICES`] vertices or
    ///   [`MAX_OBJ_TRIANGLES`] triangles; and a file with no triangles at all (no `f`).
    ///
    /// Both are input errors ([`Error::is_input_error`]). No input panics.
    pub fn load_obj(path: &Path) -> Result<(Mesh, Option<Vec<Vec2>>)> {
        Self::load_obj_within(path, MAX_OBJ_BYTES)
    }

    /// [`load_obj`](Self::load_obj), reading at most `max_bytes` (and never more than the 2 GiB every
    /// OBJ is held to). A NUL byte, which no text has, ends the read at once: `/dev/zero` is refused
    /// after its first block, not after gigabytes.
    pub fn load_obj_within(path: &Path, max_bytes: u64) -> Result<(Mesh, Option<Vec<Vec2>>)> {
        let max = max_bytes.min(MAX_OBJ_BYTES);
        let mut file = std::fs::File::open(path).map_err(|e| Error::unreadable(path, e))?;
        let mut bytes = Vec::new();
        let mut block = vec![0u8; 1 << 16];
        loop {
            let n = match file.read(&mut block) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(Error::unreadable(path, e)),
            };
            if let Some(at) = block[..n].iter().position(|&b| b == 0) {
                let line = 1 + bytes.iter().chain(&block[..at]).filter(|&&b| b == b'\n').count();
                return Err(Error::scene(path, format!("line {line}: a NUL byte: not OBJ text")));
            }
            if (bytes.len() + n) as u64 > max {
                return Err(Error::scene(
                    path,
                    format!("larger than {}: not loading it", crate::limits::format_bytes(max)),
                ));
            }
            bytes
                .try_reserve(n)
                .map_err(|_| Error::OutOfMemory { what: "OBJ text".into(), bytes: bytes.len() as u64 + n as u64 })?;
            bytes.extend_from_slice(&block[..n]);
        }
        let text = match std::str::from_utf8(&bytes) {
            Ok(text) => text,
            Err(e) => {
                let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
                return Err(Error::scene(path, format!("line {line}: not UTF-8 text")));
            }
        };
        let checked = prescan(path, text.strip_prefix('\u{feff}').unwrap_or(text))?;
        build(path, &checked)
    }
}

/// What tobj is given: only the statements [`prescan`] checked, one per line.
fn prescan(path: &Path, text: &str) -> Result<String> {
    let mut out = String::with_capacity(text.len());
    let mut counts = Counts::default();
    for (i, raw) in text.lines().enumerate() {
        let statement = raw.split_once('#').map_or(raw, |(before, _)| before);
        scan_statement(statement, &mut counts, &mut out)
            .map_err(|message| Error::scene(path, format!("line {}: {message}", i + 1)))?;
    }
    if counts.triangles == 0 {
        return Err(Error::scene(path, "no triangles: the file has no `f` statement"));
    }
    Ok(out)
}

/// Statements declared so far, for checking indices (a face may only refer back).
#[derive(Default)]
struct Counts {
    v: usize,
    vt: usize,
    vn: usize,
    triangles: usize,
}

/// Checks one statement (comment already stripped); appends what tobj needs of it to `out`.
fn scan_statement(statement: &str, counts: &mut Counts, out: &mut String) -> Result<(), String> {
    let mut words = statement.split_whitespace();
    let Some(keyword) = words.next() else { return Ok(()) };
    let fields: Vec<&str> = words.collect();
    match keyword {
        "v" => {
            let values = numbers("v", &fields)?;
            match values.len() {
                3 | 6 => {}
                4 => {
                    let w = values[3];
                    if w == 0.0 {
                        return Err("`v` with w = 0 (a point at infinity)".into());
                    }
                    // tobj divides the same way, in f32.
                    if !values[..3].iter().all(|&c| (c / w).is_finite()) {
                        return Err(format!("`v` divided by w = {w} is not finite in f32"));
                    }
                }
                n => return Err(format!("`v` needs x y z (then optionally w, or r g b), found {n} numbers")),
            }
            counts.v = bump(counts.v, "v")?;
            // Vertex colours are dropped: tobj fails on a file where only some `v` lines have them.
            let keep = if values.len() == 4 { 4 } else { 3 };
            push_line(out, "v", &fields[..keep]);
        }
        "vt" => {
            let values = numbers("vt", &fields)?;
            if !(1..=3).contains(&values.len()) {
                return Err(format!("`vt` needs u [v [w]], found {} numbers", values.len()));
            }
            counts.vt = bump(counts.vt, "vt")?;
            let v = fields.get(1).copied().unwrap_or("0");
            push_line(out, "vt", &[fields[0], v]);
        }
        "vn" => {
            let values = numbers("vn", &fields)?;
            if values.len() != 3 {
                return Err(format!("`vn` needs x y z, found {} numbers", values.len()));
            }
            counts.vn = bump(counts.vn, "vn")?;
            push_line(out, "vn", &fields);
        }
        "f" => {
            if fields.len() < 3 {
                return Err(format!("a face needs at least 3 vertices, found {}", fields.len()));
            }
            for corner in &fields {
                check_corner(corner, counts)?;
            }
            counts.triangles += fields.len() - 2;
            if counts.triangles > MAX_OBJ_TRIANGLES {
                return Err(format!("more than {MAX_OBJ_TRIANGLES} triangles"));
            }
            push_line(out, "f", &fields);
        }
        // o g s usemtl mtllib l p and anything unknown: not part of the mesh.
        _ => {}
    }
    Ok(())
}

/// Every field of a `v`, `vt` or `vn` statement as a finite `f32`.
fn numbers(keyword: &str, fields: &[&str]) -> Result<Vec<f32>, String> {
    fields
        .iter()
        .map(|field| match field.parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(format!("`{keyword}`: `{}` is not finite in f32", quote(field))),
            Err(_) => Err(format!("`{keyword}`: `{}` is not a number", quote(field))),
        })
        .collect()
}

/// One more statement of kind `keyword`, within [`MAX_OBJ_VERTICES`].
fn bump(count: usize, keyword: &str) -> Result<usize, String> {
    if count >= MAX_OBJ_VERTICES {
        return Err(format!("more than {MAX_OBJ_VERTICES} `{keyword}` statements"));
    }
    Ok(count + 1)
}

/// A face corner `v`, `v/vt`, `v//vn` or `v/vt/vn`: each index present must be valid.
fn check_corner(corner: &str, counts: &Counts) -> Result<(), String> {
    let mut parts = corner.split('/');
    let v = parts.next().unwrap_or("");
    let vt = parts.next().unwrap_or("");
    let vn = parts.next().unwrap_or("");
    if parts.next().is_some() {
        return Err(format!("face corner `{}` has more than v/vt/vn", quote(corner)));
    }
    if v.is_empty() {
        return Err(format!("face corner `{}` has no vertex index", quote(corner)));
    }
    check_index(v, counts.v, "v")?;
    if !vt.is_empty() {
        check_index(vt, counts.vt, "vt")?;
    }
    if !vn.is_empty() {
        check_index(vn, counts.vn, "vn")?;
    }
    Ok(())
}

/// An OBJ index: 1..=declared, or -declared..=-1 counting back from the last one declared.
fn check_index(index: &str, declared: usize, keyword: &str) -> Result<(), String> {
    let Ok(k) = index.parse::<i64>() else {
        return Err(format!("face index `{}` is not an integer", quote(index)));
    };
    if k == 0 {
        return Err(format!("face index 0 for `{keyword}`: OBJ indices count from 1"));
    }
    if k.unsigned_abs() > declared as u64 {
        return Err(format!(
            "face index {k} is out of range: {declared} `{keyword}` statement(s) declared before this line"
        ));
    }
    Ok(())
}

fn push_line(out: &mut String, keyword: &str, fields: &[&str]) {
    out.push_str(keyword);
    for field in fields {
        out.push(' ');
        out.push_str(field);
    }
    out.push('\n');
}

/// A piece of the file for an error message, cut short.
fn quote(s: &str) -> String {
    let mut chars = s.chars();
    let mut q: String = chars.by_ref().take(MAX_QUOTE_CHARS).collect();
    if chars.next().is_some() {
        q.push_str("...");
    }
    q
}

/// Runs tobj on the checked statements and merges its models into one mesh.
fn build(path: &Path, checked: &str) -> Result<(Mesh, Option<Vec<Vec2>>)> {
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    // No `mtllib` reaches tobj, so the material loader is never called.
    let (models, _) = tobj::load_obj_buf(&mut checked.as_bytes(), &options, |_| Err(tobj::LoadError::OpenFileFailed))
        .map_err(|e| Error::scene(path, format!("cannot read OBJ: {e}")))?;

    let mut mesh = Mesh::default();
    let mut uvs = Some(Vec::new());
    let mut all_normals = true;
    for model in &models {
        let m = &model.mesh;
        let n = m.positions.len() / 3;
        let base = mesh.positions.len();
        if base + n > MAX_OBJ_VERTICES {
            return Err(Error::scene(path, format!("more than {MAX_OBJ_VERTICES} vertices")));
        }
        mesh.positions.extend(m.positions.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        if m.normals.len() == 3 * n {
            mesh.normals.extend(m.normals.chunks_exact(3).map(|p| Vec3::new(p[0], p[1], p[2])));
        } else {
            all_normals = false;
        }
        match &mut uvs {
            Some(uvs) if m.texcoords.len() == 2 * n => {
                uvs.extend(m.texcoords.chunks_exact(2).map(|t| Vec2::new(t[0], 1.0 - t[1])));
            }
            _ => uvs = None,
        }
        for &i in &m.indices {
            if i as usize >= n {
                return Err(Error::scene(path, format!("tobj gave vertex index {i} of {n}")));
            }
            // base + i < MAX_OBJ_VERTICES, far below u32::MAX.
            mesh.indices.push((base + i as usize) as u32);
        }
    }
    if mesh.indices.is_empty() {
        return Err(Error::scene(path, "no triangles: the file has no `f` statement"));
    }
    if !all_normals {
        mesh.normals = smooth_normals(&mesh.positions, &mesh.indices);
    }
    Ok((mesh, uvs))
}

/// Per-vertex normals: the sum of the unnormalised normals of the triangles around each vertex,
/// added in triangle order, then normalised. Every operation is written out so the order is fixed.
fn smooth_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut sums = vec![[0.0f32; 3]; positions.len()];
    for t in indices.chunks_exact(3) {
        let a = positions[t[0] as usize];
        let b = positions[t[1] as usize];
        let c = positions[t[2] as usize];
        let (ux, uy, uz) = (b.x - a.x, b.y - a.y, b.z - a.z);
        let (vx, vy, vz) = (c.x - a.x, c.y - a.y, c.z - a.z);
        let n = [uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx];
        for &i in t {
            let s = &mut sums[i as usize];
            s[0] += n[0];
            s[1] += n[1];
            s[2] += n[2];
        }
    }
    sums.into_iter().map(|[x, y, z]| unit_or_up(Vec3::new(x, y, z))).collect()
}

/// `normalize3(s)`; a zero (or non-finite) sum gives +Y, one whose square over- or underflows is first
/// divided by its largest component so the direction survives.
fn unit_or_up(s: Vec3) -> Vec3 {
    if !(s.x.is_finite() && s.y.is_finite() && s.z.is_finite()) {
        return Vec3::Y;
    }
    let d = dot3(s, s);
    if d >= f32::MIN_POSITIVE && d.is_finite() {
        return normalize3(s);
    }
    let m = s.x.abs().max(s.y.abs()).max(s.z.abs());
    if !(m > 0.0) {
        return Vec3::Y;
    }
    normalize3(Vec3::new(s.x / m, s.y / m, s.z / m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_or_up_handles_zero_huge_tiny_and_infinite_sums() {
        assert_eq!(unit_or_up(Vec3::ZERO), Vec3::Y);
        assert_eq!(unit_or_up(Vec3::new(f32::INFINITY, 0.0, 0.0)), Vec3::Y);
        assert_eq!(unit_or_up(Vec3::new(f32::NAN, 1.0, 0.0)), Vec3::Y);
        assert_eq!(unit_or_up(Vec3::new(0.0, 0.0, 3e30)), Vec3::Z);
        assert_eq!(unit_or_up(Vec3::new(0.0, -1e-30, 0.0)), Vec3::NEG_Y);
        assert_eq!(unit_or_up(Vec3::new(2.0, 0.0, 0.0)), Vec3::X);
    }

    #[test]
    fn index_rules() {
        assert!(check_index("3", 3, "v").is_ok());
        assert!(check_index("-3", 3, "v").is_ok());
        assert!(check_index("4", 3, "v").is_err());
        assert!(check_index("-4", 3, "v").is_err());
        assert!(check_index("0", 3, "v").is_err());
        assert!(check_index("-9223372036854775808", 3, "v").is_err());
        assert!(check_index("99999999999999999999", 3, "v").is_err());
        assert!(check_index("1.0", 3, "v").is_err());
    }

    #[test]
    fn quote_cuts_long_text_on_char_boundaries() {
        assert_eq!(quote("abc"), "abc");
        let long = "é".repeat(40);
        assert_eq!(quote(&long), format!("{}...", "é".repeat(MAX_QUOTE_CHARS)));
    }
}
