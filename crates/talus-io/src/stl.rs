//! STL files (ASCII and binary) read into raw triangles, for
//! [`talus_core::mesh::repair::build`] to turn into a checked mesh.
//!
//! Binary is recognised by its size, 84 + 50·n bytes with n the little-endian count in bytes
//! 80..84, even when its free-form header starts with `solid` (many exporters write that). Any
//! other file must be ASCII: `solid [name]`, then `facet normal nx ny nz / outer loop / vertex x
//! y z` ×3 `/ endloop / endfacet` repeated, `endsolid [name]`; several solids may follow one
//! another. Keywords are case-insensitive, whitespace and CRLF are free, `endsolid` may be
//! missing at the end. Stored normals are ignored: orientation comes from the vertex order.

use crate::error::InputError;
use std::path::Path;
use talus_core::mesh::repair::{self, MeshError};
use talus_core::mesh::TriMesh;
use talus_core::Vec3;

const HEADER: usize = 80;
const RECORD: u64 = 50;
const KEYWORDS: [&str; 9] = [
    "solid", "endsolid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet",
];

/// Reads an STL file into raw triangles (corners in file order, f32 widened to f64).
pub fn read_stl(path: &Path) -> Result<Vec<[Vec3; 3]>, InputError> {
    read_stl_with_precision(path).map(|r| r.0)
}

/// [`read_stl`], with the relative precision of the file's numbers (see
/// [`parse_stl_with_precision`]).
pub fn read_stl_with_precision(path: &Path) -> Result<(Vec<[Vec3; 3]>, f64), InputError> {
    let bytes = std::fs::read(path).map_err(|e| {
        InputError::new(
            path,
            "",
            format!("cannot read STL file: {e}"),
            "check the path and the file's permissions",
        )
    })?;
    parse_stl_with_precision(&bytes, path)
}

/// Smallest and largest mesh size (bounding-box diagonal, after scaling) that Talus computes
/// with: volumes, inertias and tolerances stay far from f64 underflow and overflow.
pub const MESH_SIZE_RANGE: (f64, f64) = (1e-12, 1e12);

/// Reads an STL file, multiplies its coordinates by `scale`, and builds the checked, closed,
/// outward-oriented mesh; mesh defects become input errors naming the file, and so does a
/// surface that crosses itself ([`crate::intersect`]). Returns the mesh and the repair
/// warnings.
pub fn read_mesh(path: &Path, scale: f64) -> Result<(TriMesh, Vec<String>), InputError> {
    read_mesh_as(path, scale, "scale")
}

/// [`read_mesh`], with `scale_key` naming the scale in messages (`--scale`,
/// `shapes.NAME.scale`): a scale that makes the mesh smaller or larger than
/// [`MESH_SIZE_RANGE`] is blamed on the scale, not on the file.
pub fn read_mesh_as(path: &Path, scale: f64, scale_key: &str) -> Result<(TriMesh, Vec<String>), InputError> {
    read_mesh_file(path, scale, scale_key).map(|m| (m.mesh, m.warnings))
}

/// A checked mesh read from an STL file.
pub struct MeshFile {
    /// The closed, outward-oriented, scaled mesh.
    pub mesh: TriMesh,
    /// What the file's number format resolves, as a length after scaling: the rounding bound
    /// of its largest coordinate (half a float32 step for binary STL; half a unit of the last
    /// digit written for ASCII STL).
    pub precision: f64,
    /// Repairs made.
    pub warnings: Vec<String>,
}

/// [`read_mesh_as`], with the file's precision.
pub fn read_mesh_file(path: &Path, scale: f64, scale_key: &str) -> Result<MeshFile, InputError> {
    let (raw, rel) = read_stl_with_precision(path)?;
    if let Some(why) = scale_problem(&raw, scale) {
        let hint = if scale == 1.0 {
            format!("give the mesh a scale in metres ({scale_key}), e.g. 0.001 for a file in mm")
        } else {
            format!("check {scale_key}: e.g. 0.001 for a file in mm, 1 for a file in m")
        };
        return Err(InputError::new(path, scale_key, format!("{scale:e} {why}"), hint));
    }
    let scaled: Vec<[Vec3; 3]> = raw.iter().map(|t| t.map(|v| v * scale)).collect();
    let crossing_error = |x: crate::intersect::Crossing, mesh: &TriMesh| {
        let p = |v: Vec3| format!("({:.6e}, {:.6e}, {:.6e})", v.x, v.y, v.z);
        let (i, j) = x.triangles;
        InputError::new(
            path,
            "",
            format!(
                "mesh intersects itself near {}: the triangle with corners {} crosses the triangle with corners {}",
                p(x.point),
                mesh.corners(i).map(p).join(", "),
                mesh.corners(j).map(p).join(", ")
            ),
            "a particle must be the boundary of a solid: remove the self-intersections (Blender: 3D-Print Toolbox > \
             Intersections, then fix or remesh), or join overlapping parts with a Boolean union",
        )
    };
    let largest = raw.iter().flatten().map(|v| v.abs().max_element()).fold(0.0, f64::max);
    let precision = rel * largest * scale;
    match repair::build(&scaled) {
        Ok((mesh, warnings)) => match crate::intersect::self_intersection(&mesh) {
            Some(x) => Err(crossing_error(x, &mesh)),
            None => Ok(MeshFile {
                mesh,
                precision,
                warnings,
            }),
        },
        Err(e @ MeshError::ZeroVolume { .. }) => {
            // say where it crosses itself, if it does
            let mesh = exact_mesh(&scaled);
            match crate::intersect::self_intersection(&mesh) {
                Some(x) => Err(crossing_error(x, &mesh)),
                None => Err(mesh_error(path, &e)),
            }
        }
        Err(e) => Err(mesh_error(path, &e)),
    }
}

/// Reads a wall mesh: an STL surface, open or closed, in any orientation (walls are touched
/// from either side), scaled by `scale` (named `scale_key` in messages). Corners are merged
/// where they are equal; triangles without area are dropped with a warning. Returns the mesh
/// and the warnings.
pub fn read_wall_mesh(path: &Path, scale: f64, scale_key: &str) -> Result<(TriMesh, Vec<String>), InputError> {
    let raw = read_stl(path)?;
    if raw.is_empty() {
        return Err(InputError::new(
            path,
            "",
            "the STL file holds no triangles",
            "export the wall's surface as STL",
        ));
    }
    if let Some(why) = scale_problem(&raw, scale) {
        return Err(InputError::new(
            path,
            scale_key,
            format!("{scale:e} {why}"),
            format!("check {scale_key}: e.g. 0.001 for a file in mm, 1 for a file in m"),
        ));
    }
    let scaled: Vec<[Vec3; 3]> = raw.iter().map(|t| t.map(|v| v * scale)).collect();
    let kept: Vec<[Vec3; 3]> = scaled
        .iter()
        .copied()
        .filter(|[a, b, c]| (*b - *a).cross(*c - *a).length_squared() > 0.0)
        .collect();
    let mut warnings = Vec::new();
    if kept.is_empty() {
        return Err(InputError::new(
            path,
            "",
            "every triangle of the wall mesh has zero area",
            "check the file and its scale",
        ));
    }
    if kept.len() < scaled.len() {
        warnings.push(format!(
            "{} of its {} triangles have zero area and were dropped",
            scaled.len() - kept.len(),
            scaled.len()
        ));
    }
    Ok((exact_mesh(&kept), warnings))
}

/// The triangles as an indexed mesh, corners merged only where they are equal.
fn exact_mesh(tris: &[[Vec3; 3]]) -> TriMesh {
    let mut index: std::collections::HashMap<[u64; 3], u32> = std::collections::HashMap::new();
    let mut vertices = Vec::new();
    let triangles = tris
        .iter()
        .map(|t| {
            t.map(|v| {
                *index
                    .entry([v.x.to_bits(), v.y.to_bits(), v.z.to_bits()])
                    .or_insert_with(|| {
                        vertices.push(v);
                        (vertices.len() - 1) as u32
                    })
            })
        })
        .collect();
    TriMesh { vertices, triangles }
}

/// Why `scale` does not fit the triangles `raw` (see [`MESH_SIZE_RANGE`]), if it does not.
pub fn scale_problem(raw: &[[Vec3; 3]], scale: f64) -> Option<String> {
    let (lo, hi) = MESH_SIZE_RANGE;
    if !(scale > 0.0 && scale.is_finite()) {
        return Some("is not a positive finite scale".to_string());
    }
    let min = raw.iter().flatten().fold(Vec3::splat(f64::INFINITY), |a, b| a.min(*b));
    let max = raw
        .iter()
        .flatten()
        .fold(Vec3::splat(f64::NEG_INFINITY), |a, b| a.max(*b));
    let d = (max - min).length();
    if !(d > 0.0 && d.is_finite()) {
        return None; // empty or degenerate: the mesh check says what is wrong
    }
    let far = min.abs().max(max.abs()).max_element() * scale;
    let size = d * scale;
    if (lo..=hi).contains(&size) && far <= hi {
        return None;
    }
    Some(format!(
        "makes the mesh {size:.3e} across (bounding-box diagonal; {d:.3e} in the file{}), outside the sizes Talus \
         computes with, {lo:e} to {hi:e}",
        if far > hi && size <= hi {
            format!(", and {far:.3e} from the origin")
        } else {
            String::new()
        }
    ))
}

/// An input error for a mesh defect found in `path`.
pub fn mesh_error(path: &Path, e: &MeshError) -> InputError {
    InputError::new(path, "", e.message(), e.hint())
}

/// Parses the bytes of an STL file; `path` only names the file in errors.
pub fn parse_stl(bytes: &[u8], path: &Path) -> Result<Vec<[Vec3; 3]>, InputError> {
    parse_stl_with_precision(bytes, path).map(|r| r.0)
}

/// Relative rounding bound of binary STL's float32 coordinates: half a step, 2⁻²⁴ of the value.
pub const FLOAT32_PRECISION: f64 = f32::EPSILON as f64 / 2.0;

/// [`parse_stl`], with the relative precision of the file's coordinates: [`FLOAT32_PRECISION`]
/// for binary STL; for ASCII STL half a unit of the last of the most significant digits any
/// coordinate is written with (7 digits: 5e-7), relative to the largest coordinate (an
/// exporter writes every number in one format; those with fewer digits lost trailing zeros).
pub fn parse_stl_with_precision(bytes: &[u8], path: &Path) -> Result<(Vec<[Vec3; 3]>, f64), InputError> {
    if bytes.is_empty() {
        return Err(InputError::new(
            path,
            "",
            "STL file is empty",
            "export the mesh again (ASCII or binary STL)",
        ));
    }
    let len = bytes.len() as u64;
    let count = (bytes.len() >= HEADER + 4).then(|| {
        let n = u32::from_le_bytes(bytes[HEADER..HEADER + 4].try_into().expect("4 bytes"));
        (n, HEADER as u64 + 4 + RECORD * n as u64)
    });
    if let Some((n, expected)) = count {
        if expected == len {
            return parse_binary(bytes, n as usize, path).map(|t| (t, FLOAT32_PRECISION));
        }
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let start = text.iter().position(|b| !b.is_ascii_whitespace()).unwrap_or(text.len());
    let says_solid = text.len() >= start + 5
        && text[start..start + 5].eq_ignore_ascii_case(b"solid")
        && text.get(start + 5).is_none_or(|b| b.is_ascii_whitespace());
    let binary_bytes = bytes.contains(&0);
    if says_solid && !binary_bytes {
        return parse_ascii(text, path);
    }
    let printable = text.iter().all(|&b| b >= 0x20 || b.is_ascii_whitespace()) && std::str::from_utf8(text).is_ok();
    if !says_solid && printable {
        let first = text[start..]
            .split(|b| b.is_ascii_whitespace())
            .next()
            .unwrap_or_default();
        return Err(InputError::new(
            path,
            "line 1",
            format!(
                "not an STL file: text that does not start with 'solid' (found '{}')",
                show(first)
            ),
            "ASCII STL starts with 'solid NAME'; export the mesh again as ASCII or binary STL",
        ));
    }
    let what = if says_solid {
        "starts with 'solid' like ASCII STL but contains binary data, and"
    } else {
        "does not start with 'solid' (ASCII STL), and"
    };
    match count {
        None => Err(InputError::new(
            path,
            "",
            format!("not an STL file: it {what} at {len} bytes is too short for binary STL (at least 84 bytes)"),
            "export the mesh again as ASCII or binary STL",
        )),
        Some((n, expected)) => Err(InputError::new(
            path,
            "byte 80",
            format!(
                "binary STL is truncated or corrupt: it {what} its header says {n} triangles = {expected} bytes, \
                 file has {len}"
            ),
            "the file was cut short or is not an STL file; export it again (binary STL is 84 + 50 x triangles bytes)",
        )),
    }
}

fn parse_binary(bytes: &[u8], n: usize, path: &Path) -> Result<Vec<[Vec3; 3]>, InputError> {
    if n == 0 {
        return Err(InputError::new(
            path,
            "byte 80",
            "binary STL has no triangles (its triangle count is 0)",
            "export the mesh again, with the object selected",
        ));
    }
    let f = |at: usize| f32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as f64;
    let mut out = Vec::with_capacity(n);
    for t in 0..n {
        let rec = HEADER + 4 + 50 * t;
        let mut tri = [Vec3::ZERO; 3];
        for (c, corner) in tri.iter_mut().enumerate() {
            let at = rec + 12 + 12 * c; // after the stored normal
            *corner = Vec3::new(f(at), f(at + 4), f(at + 8));
            if !corner.is_finite() {
                return Err(InputError::new(
                    path,
                    format!("triangle {} (byte {at})", t + 1),
                    format!("vertex {} has a non-finite coordinate {}", c + 1, fmt_point(*corner)),
                    "the exporter wrote NaN or infinity; fix or delete this triangle and export again",
                ));
            }
        }
        out.push(tri);
    }
    Ok(out)
}

fn fmt_point(v: Vec3) -> String {
    format!("({}, {}, {})", v.x, v.y, v.z)
}

/// Whitespace-separated tokens with their 1-based line numbers.
struct Tokens<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
    /// The most significant digits of a coordinate read so far.
    digits: usize,
}

impl<'a> Tokens<'a> {
    /// The next token and its line, or `None` at the end.
    fn next(&mut self) -> Option<(&'a [u8], usize)> {
        self.skip_space(true);
        if self.pos >= self.text.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < self.text.len() && !self.text[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        Some((&self.text[start..self.pos], self.line))
    }

    fn skip_space(&mut self, newlines: bool) {
        while self.pos < self.text.len() && self.text[self.pos].is_ascii_whitespace() {
            if self.text[self.pos] == b'\n' {
                if !newlines {
                    return;
                }
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// Skips a `solid`/`endsolid` name: the rest of the current line, but stops before `stop`
    /// should the file put everything on one line.
    fn skip_name(&mut self, stop: &[u8]) {
        loop {
            self.skip_space(false);
            if self.pos >= self.text.len() || self.text[self.pos] == b'\n' {
                return;
            }
            let save = self.pos;
            let (tok, _) = self.next().expect("not at the end");
            if tok.eq_ignore_ascii_case(stop) {
                self.pos = save;
                return;
            }
        }
    }
}

fn show(tok: &[u8]) -> String {
    let s = String::from_utf8_lossy(tok);
    if s.chars().count() > 40 {
        format!("{}...", s.chars().take(40).collect::<String>())
    } else {
        s.into_owned()
    }
}

/// The three coordinates after a `vertex` keyword (at line `vline`, in the facet that starts
/// at `facet_line`).
fn vertex_coordinates(toks: &mut Tokens, path: &Path, vline: usize, facet_line: usize) -> Result<Vec3, InputError> {
    let err = |line: usize, message: String, hint: &str| InputError::new(path, format!("line {line}"), message, hint);
    let mut xyz = [0.0f64; 3];
    for (k, x) in xyz.iter_mut().enumerate() {
        let Some((t, l)) = toks.next() else {
            return Err(err(
                toks.line,
                format!("file ends inside the facet that starts at line {facet_line}"),
                "the file is truncated; export it again",
            ));
        };
        let s = String::from_utf8_lossy(t);
        let lower = s.to_ascii_lowercase();
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => {
                *x = v;
                toks.digits = toks.digits.max(significant_digits(t));
            }
            _ if lower.contains("nan") || lower.contains("inf") || lower.contains("#ind") => {
                return Err(err(
                    l,
                    format!("vertex coordinate '{}' is not finite", show(t)),
                    "the exporter wrote NaN or infinity; fix or delete this facet and export again",
                ))
            }
            Ok(_) => {
                return Err(err(
                    l,
                    format!("vertex coordinate '{}' is out of range", show(t)),
                    "coordinates must be finite numbers; rescale the mesh",
                ))
            }
            Err(_) if KEYWORDS.iter().any(|w| t.eq_ignore_ascii_case(w.as_bytes())) => {
                return Err(err(
                    vline,
                    format!("vertex has {k} coordinates, needs 3 (found '{}' at line {l})", show(t)),
                    "each vertex line needs three numbers, e.g. 'vertex 0.001 0 -0.002'",
                ))
            }
            Err(_) => {
                return Err(err(
                    l,
                    format!("vertex coordinate '{}' is not a number", show(t)),
                    "each vertex line needs three numbers, e.g. 'vertex 0.001 0 -0.002'",
                ))
            }
        }
    }
    Ok(Vec3::from(xyz))
}

/// Significant digits of a decimal number as written ("0.001230" has 4, "1.5e-3" 2).
fn significant_digits(t: &[u8]) -> usize {
    let mantissa = t.split(|&b| b == b'e' || b == b'E').next().unwrap_or_default();
    mantissa
        .iter()
        .filter(|b| b.is_ascii_digit())
        .skip_while(|&&b| b == b'0')
        .count()
}

/// Triangles and the relative precision (see [`parse_stl_with_precision`]).
fn parse_ascii(text: &[u8], path: &Path) -> Result<(Vec<[Vec3; 3]>, f64), InputError> {
    let err = |line: usize, message: String, hint: &str| InputError::new(path, format!("line {line}"), message, hint);
    let grammar = "ASCII STL is: solid NAME / facet normal nx ny nz / outer loop / vertex x y z (three times) / \
                   endloop / endfacet ... / endsolid NAME";
    let mut toks = Tokens {
        text,
        pos: 0,
        line: 1,
        digits: 0,
    };
    let mut out = Vec::new();
    let (first, _) = toks.next().expect("starts with 'solid'");
    debug_assert!(first.eq_ignore_ascii_case(b"solid"));
    toks.skip_name(b"facet");
    let mut last_line = 1;
    while let Some((tok, line)) = toks.next() {
        last_line = line;
        if tok.eq_ignore_ascii_case(b"endsolid") {
            toks.skip_name(b"solid");
            match toks.next() {
                None => break,
                Some((t, _)) if t.eq_ignore_ascii_case(b"solid") => {
                    toks.skip_name(b"facet");
                    continue;
                }
                Some((t, l)) => {
                    return Err(err(
                        l,
                        format!("expected 'solid' or the end of the file, found '{}'", show(t)),
                        grammar,
                    ))
                }
            }
        }
        if !tok.eq_ignore_ascii_case(b"facet") {
            return Err(err(
                line,
                format!("expected 'facet' or 'endsolid', found '{}'", show(tok)),
                grammar,
            ));
        }
        let facet_line = line;
        let truncated = |l: usize| {
            err(
                l,
                format!("file ends inside the facet that starts at line {facet_line}"),
                "the file is truncated; export it again",
            )
        };
        let expect = |toks: &mut Tokens, word: &str| -> Result<usize, InputError> {
            match toks.next() {
                Some((t, l)) if t.eq_ignore_ascii_case(word.as_bytes()) => Ok(l),
                Some((t, l)) => Err(err(l, format!("expected '{word}', found '{}'", show(t)), grammar)),
                None => Err(truncated(toks.line)),
            }
        };
        // `normal nx ny nz` (ignored), then `outer loop`.
        let mut skipped = 0;
        loop {
            match toks.next() {
                Some((t, _)) if t.eq_ignore_ascii_case(b"outer") => break,
                Some((t, l)) if skipped == 4 || t.eq_ignore_ascii_case(b"vertex") => {
                    return Err(err(l, format!("expected 'outer loop', found '{}'", show(t)), grammar))
                }
                Some(_) => skipped += 1,
                None => return Err(truncated(toks.line)),
            }
        }
        expect(&mut toks, "loop")?;
        let mut tri = [Vec3::ZERO; 3];
        for corner in tri.iter_mut() {
            let vline = expect(&mut toks, "vertex")?;
            *corner = vertex_coordinates(&mut toks, path, vline, facet_line)?;
        }
        match toks.next() {
            Some((t, _)) if t.eq_ignore_ascii_case(b"endloop") => {}
            Some((t, l)) if t.eq_ignore_ascii_case(b"vertex") => {
                return Err(err(
                    l,
                    format!("facet starting at line {facet_line} has more than three vertices"),
                    "STL facets are triangles; triangulate the mesh before export",
                ))
            }
            Some((t, l)) => return Err(err(l, format!("expected 'endloop', found '{}'", show(t)), grammar)),
            None => return Err(truncated(toks.line)),
        }
        last_line = expect(&mut toks, "endfacet")?;
        out.push(tri);
    }
    if out.is_empty() {
        return Err(err(
            last_line,
            "ASCII STL has no triangles (no 'facet' found)".to_string(),
            "export the mesh again, with the object selected",
        ));
    }
    // 17 digits hold any f64 exactly: below that, half a unit of the last digit
    let rel = if toks.digits >= 17 {
        f64::EPSILON / 2.0
    } else {
        0.5 * 10f64.powi(1 - toks.digits as i32)
    };
    Ok((out, rel))
}

/// The bytes of a binary STL holding `triangles` (normals from the vertex order, header not
/// starting with `solid`).
pub fn encode_stl_binary(triangles: &[[Vec3; 3]]) -> Vec<u8> {
    let mut out = Vec::with_capacity(84 + 50 * triangles.len());
    let mut header = [b' '; HEADER];
    let label = b"binary STL written by Talus";
    header[..label.len()].copy_from_slice(label);
    out.extend_from_slice(&header);
    out.extend_from_slice(&(triangles.len() as u32).to_le_bytes());
    for [a, b, c] in triangles {
        let n = (*b - *a).cross(*c - *a).normalize_or_zero();
        for v in [n, *a, *b, *c] {
            for x in [v.x, v.y, v.z] {
                out.extend_from_slice(&(x as f32).to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// Writes `triangles` as a binary STL file (for tests and tools).
pub fn write_stl_binary(path: &Path, triangles: &[[Vec3; 3]]) -> std::io::Result<()> {
    std::fs::write(path, encode_stl_binary(triangles))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn cube() -> Vec<[Vec3; 3]> {
        let m = talus_core::mesh::primitives::cuboid(0.002, 0.002, 0.002).map(|v| v - Vec3::splat(0.0005));
        (0..m.triangles.len()).map(|t| m.corners(t)).collect()
    }

    fn ascii(tris: &[[Vec3; 3]], eol: &str) -> String {
        let mut s = format!("solid cube{eol}");
        for t in tris {
            s += &format!("  facet normal 0 0 0{eol}    outer loop{eol}");
            for v in t {
                s += &format!("      vertex {} {} {}{eol}", v.x, v.y, v.z);
            }
            s += &format!("    endloop{eol}  endfacet{eol}");
        }
        s + &format!("endsolid cube{eol}")
    }

    fn path() -> &'static Path {
        Path::new("part.stl")
    }

    fn tmp(name: &str) -> PathBuf {
        std::env::temp_dir().join(format!("talus-stl-{}-{name}", std::process::id()))
    }

    fn err(bytes: &[u8]) -> InputError {
        parse_stl(bytes, path()).unwrap_err()
    }

    #[test]
    fn ascii_round_trip() {
        let c = cube();
        assert_eq!(parse_stl(ascii(&c, "\n").as_bytes(), path()).unwrap(), c);
        assert_eq!(parse_stl(ascii(&c, "\r\n").as_bytes(), path()).unwrap(), c);
        let file = tmp("ascii.stl");
        std::fs::write(&file, ascii(&c, "\n")).unwrap();
        let read = read_stl(&file).unwrap();
        std::fs::remove_file(&file).unwrap();
        assert_eq!(read, c);
        let (m, w) = repair::build(&read).unwrap();
        assert!(w.is_empty() && m.triangles.len() == 12 && m.vertices.len() == 8);
    }

    #[test]
    fn ascii_tolerates_layout_variants() {
        let c = cube();
        // No name, upper-case keywords, tabs, blank lines, two solids, no final endsolid.
        let mut s = String::from("\u{feff}  SOLID\n\n");
        for t in &c[..6] {
            s += "FACET NORMAL 1 0 0\n\tOUTER LOOP\n";
            for v in t {
                s += &format!("\t\tVERTEX   {:e}\t{:e}  {:e}   \n", v.x, v.y, v.z);
            }
            s += "ENDLOOP\r\nENDFACET\r\n\r\n";
        }
        s += "endsolid\nsolid second part\n";
        for t in &c[6..] {
            s += "facet normal nan nan nan outer loop";
            for v in t {
                s += &format!(" vertex {} {} {}", v.x, v.y, v.z);
            }
            s += " endloop endfacet ";
        }
        let got = parse_stl(s.as_bytes(), path()).unwrap();
        assert_eq!(got, c);
        // Everything on one line, name included.
        let one = ascii(&c, " ");
        assert_eq!(parse_stl(one.as_bytes(), path()).unwrap(), c);
    }

    #[test]
    fn binary_round_trip_widens_f32() {
        let c = cube();
        let file = tmp("binary.stl");
        write_stl_binary(&file, &c).unwrap();
        let bytes = std::fs::read(&file).unwrap();
        assert_eq!(bytes.len(), 84 + 50 * 12);
        let read = read_stl(&file).unwrap();
        std::fs::remove_file(&file).unwrap();
        for (a, b) in read.iter().zip(&c) {
            for k in 0..3 {
                assert_eq!(a[k], b[k].as_vec3().as_dvec3());
                assert!((a[k] - b[k]).length() < 1e-10);
            }
        }
        let (m, w) = repair::build(&read).unwrap();
        assert!(
            w.is_empty() && m.triangles.len() == 12 && m.vertices.len() == 8,
            "{w:?}"
        );
    }

    #[test]
    fn binary_whose_header_starts_with_solid() {
        let c = cube();
        let mut bytes = encode_stl_binary(&c);
        bytes[..HEADER].fill(b' ');
        bytes[..24].copy_from_slice(b"solid exported by CAD 1 ");
        assert_eq!(parse_stl(&bytes, path()).unwrap().len(), 12);
        // Even when the file has no zero bytes at all (so it looks like text).
        for b in bytes.iter_mut().skip(84) {
            if *b == 0 {
                *b = 1;
            }
        }
        assert_eq!(parse_stl(&bytes, path()).unwrap().len(), 12);
    }

    #[test]
    fn truncated_binary() {
        let bytes = encode_stl_binary(&cube());
        let e = err(&bytes[..bytes.len() - 7]);
        assert_eq!(e.location, "byte 80");
        assert!(
            e.message.contains("header says 12 triangles = 684 bytes, file has 677"),
            "{e}"
        );
        let text = e.to_string();
        assert!(
            text.starts_with("part.stl: byte 80: ") && text.contains("fix: "),
            "{text}"
        );
        // Truncated, with a header starting with 'solid': still reported as truncated binary.
        let mut bytes = bytes.clone();
        bytes[..5].copy_from_slice(b"solid");
        let e = err(&bytes[..300]);
        assert!(
            e.message.contains("header says 12 triangles = 684 bytes, file has 300"),
            "{e}"
        );
        // Too short for a header.
        let e = err(&bytes[..83]);
        assert!(e.message.contains("too short for binary STL"), "{e}");
    }

    #[test]
    fn nan_coordinates_are_rejected() {
        let c = cube();
        let s = ascii(&c, "\n").replacen("vertex 0.0015 -0.0005", "vertex nan -0.0005", 1);
        let e = err(s.as_bytes());
        assert!(e.message.contains("'nan' is not finite"), "{e}");
        let line = 1 + s.lines().position(|l| l.contains("nan")).unwrap();
        assert_eq!(e.location, format!("line {line}"));
        let s = ascii(&c, "\n").replacen("vertex 0.0015 -0.0005", "vertex 0.0015 -1.#INF", 1);
        assert!(err(s.as_bytes()).message.contains("not finite"));
        let s = ascii(&c, "\n").replacen("vertex 0.0015 -0.0005", "vertex 0.0015 1e999", 1);
        assert!(err(s.as_bytes()).message.contains("out of range"));

        let mut bad = c.clone();
        bad[4][1].z = f64::NAN;
        let e = err(&encode_stl_binary(&bad));
        assert_eq!(e.location, format!("triangle 5 (byte {})", 84 + 4 * 50 + 12 + 12));
        assert!(e.message.contains("vertex 2 has a non-finite coordinate"), "{e}");
        bad[4][1].z = f64::INFINITY;
        assert!(err(&encode_stl_binary(&bad)).message.contains("inf"));
    }

    #[test]
    fn garbage_and_malformed_text() {
        let e = err(b"hello, this is not a mesh\n");
        assert!(
            e.message.contains("not an STL file") && e.message.contains("'hello,'"),
            "{e}"
        );
        let e = err(&[7u8; 30]);
        assert!(e.message.contains("too short for binary STL"), "{e}");
        let e = err(
            "Lorem ipsum dolor sit amet, consectetur adipiscing elit, sed do eiusmod tempor incididunt ut \
                     labore et dolore magna aliqua."
                .as_bytes(),
        );
        assert!(e.message.contains("does not start with 'solid'"), "{e}");
        let e = err(b"solid x\nfacet normal 0 0 1\n outer loop\n  vertex 1 2 abc\n");
        assert_eq!(e.location, "line 4");
        assert!(e.message.contains("'abc' is not a number"), "{e}");
        let e = err(b"solid x\nfacet normal 0 0 1\n outer loop\n  vertex 1 2\n  vertex 1 2 3\n");
        assert_eq!(e.location, "line 4");
        assert!(e.message.contains("vertex has 2 coordinates, needs 3"), "{e}");
        let e = err(b"solid x\nfacet normal 0 0 1\n outer loop\n  vertex 1 2 3\n");
        assert!(
            e.message.contains("file ends inside the facet that starts at line 2"),
            "{e}"
        );
        let e = err(b"solid x\n  hello world\nendsolid x\n");
        assert_eq!(e.location, "line 2");
        assert!(
            e.message.contains("expected 'facet' or 'endsolid', found 'hello'"),
            "{e}"
        );
        let e = err(b"solid x\nendsolid x\n");
        assert!(e.message.contains("no triangles"), "{e}");
        let mut four = ascii(&cube()[..1], "\n");
        four = four.replacen("endloop", "vertex 0 0 0\nendloop", 1);
        assert!(err(four.as_bytes()).message.contains("more than three vertices"));
        let e = err(
            b"solid x\nfacet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n endloop\n \
                      endfacet\nendsolid x\ngarbage\n",
        );
        assert!(e.message.contains("expected 'solid' or the end of the file"), "{e}");
    }

    #[test]
    fn empty_and_unreadable_files() {
        let e = err(b"");
        assert!(e.message.contains("empty"), "{e}");
        let e = err(&encode_stl_binary(&[]));
        assert!(e.message.contains("no triangles"), "{e}");
        let missing = tmp("does-not-exist.stl");
        let e = read_stl(&missing).unwrap_err();
        assert_eq!(e.file, missing);
        assert!(e.message.starts_with("cannot read STL file"), "{e}");
        assert!(read_stl(&std::env::temp_dir()).is_err());
    }

    #[test]
    fn mesh_defects_become_input_errors() {
        let file = tmp("open.stl");
        write_stl_binary(&file, &cube()[1..]).unwrap();
        let e = read_mesh(&file, 1.0).unwrap_err();
        std::fs::remove_file(&file).unwrap();
        assert!(e.message.contains("not closed") && e.hint.contains("Fill"), "{e}");
    }

    fn shapes_dir() -> PathBuf {
        let here = Path::new(env!("CARGO_MANIFEST_DIR"));
        let candidates = [here.join("../../shapes")]; // the project's shapes/ directory
        candidates
            .iter()
            .find(|p| p.is_dir())
            .unwrap_or_else(|| panic!("shapes/ not found in the repository (tried {candidates:?})"))
            .clone()
    }

    #[test]
    fn shared_shapes_do_not_cross_themselves_and_a_crossing_mesh_is_named() {
        let dir = shapes_dir();
        for name in ["icosahedron", "polyhedron", "icoSphere", "Alumina", "Rock"] {
            let file = dir.join(format!("{name}.stl"));
            read_mesh(&file, 1.0).unwrap_or_else(|e| panic!("{e}"));
            read_mesh(&file, 1e-3).unwrap_or_else(|e| panic!("{e}"));
        }
        // two overlapping cubes in one file: closed and oriented, but not the boundary of a solid
        let mut two = cube();
        two.extend(cube().iter().map(|t| t.map(|v| v + Vec3::splat(0.0007))));
        let file = tmp("two-cubes.stl");
        write_stl_binary(&file, &two).unwrap();
        let e = read_mesh(&file, 1.0).unwrap_err();
        std::fs::remove_file(&file).unwrap();
        assert!(
            e.message.contains("intersects itself near") && e.hint.contains("Boolean"),
            "{e}"
        );
    }

    #[test]
    fn shared_shapes_read_and_repair() {
        let dir = shapes_dir();
        println!(
            "{:<12} {:>8} {:>8} {:>8} {:>14}  warnings",
            "shape", "tris in", "tris out", "vertices", "volume m^3"
        );
        for name in ["icosahedron", "polyhedron", "icoSphere", "Alumina", "Rock"] {
            let file = dir.join(format!("{name}.stl"));
            let raw = read_stl(&file).unwrap_or_else(|e| panic!("{e}"));
            let (m, w) = repair::build(&raw).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let volume: f64 = (0..m.triangles.len())
                .map(|t| {
                    let [a, b, c] = m.corners(t);
                    a.dot(b.cross(c)) / 6.0
                })
                .sum();
            println!(
                "{name:<12} {:>8} {:>8} {:>8} {volume:>14.6e}  {}",
                raw.len(),
                m.triangles.len(),
                m.vertices.len(),
                if w.is_empty() { "none".to_string() } else { w.join("; ") }
            );
            assert!(volume > 0.0);
            // Signed volume of the file as given (computed independently, in Python): the
            // files are already outward-oriented and clean, so build must change nothing.
            let expected = match name {
                "icosahedron" => 2.536618092e-9,
                "polyhedron" => 4.047714254e-9,
                "icoSphere" => 1.16077920709e-6,
                "Alumina" => 6.92035960258e-8,
                _ => 2.76799782112e-8,
            };
            assert!((volume / expected - 1.0).abs() < 1e-9, "{name}: volume {volume:e}");
            assert!(w.is_empty(), "{name}: {w:?}");
            assert_eq!(m.triangles.len(), raw.len());
            assert_eq!(
                m.vertices.len() + m.triangles.len() - m.triangles.len() * 3 / 2,
                2,
                "{name}: genus 0"
            );
            let (lo, hi) = m.bounds();
            assert!(!m.contains(hi + (hi - lo)), "{name}: far point outside");
        }
    }
}
