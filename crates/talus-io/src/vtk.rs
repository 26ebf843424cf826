//! VTK XML output for particle snapshots and surface meshes.
//!
//! This module writes the files ParaView (and any VTK >= 6 reader) opens
//! directly:
//!
//! * `.vtu` — [`write_points_vtu`]: an `UnstructuredGrid` of `N` points with
//!   one `VTK_VERTEX` cell per point, plus per-point data arrays (radius,
//!   velocity, particle id, flags, ...).
//! * `.vtp` — [`write_polydata_vtp`]: a `PolyData` surface made of triangles
//!   or general polygons (walls, mesh bodies), plus per-cell data arrays.
//! * `.vti` — [`write_image_vti`]: an `ImageData` grid of cubic cells
//!   (e.g. the solid volume fraction of a mesh body) with per-cell data
//!   arrays in VTK's order (x fastest, then y, then z).
//! * `.pvd` — [`write_pvd`] / [`PvdSeries`]: a `Collection` that ties
//!   snapshots to simulation times so ParaView shows them as one time series.
//!
//! # Why appended raw binary
//!
//! All array payloads go into a single `<AppendedData encoding="raw">`
//! section after the XML header: for every array an 8-byte little-endian
//! `UInt64` byte count followed by the array's little-endian bytes
//! (`header_type="UInt64"`, `byte_order="LittleEndian"`). Each `DataArray`
//! tag names its block by `offset`, counted from the byte right after the
//! `_` marker. Compared to ASCII this is exact (no float formatting) and far
//! smaller; compared to inline `base64` it is a third smaller and needs no
//! encoding pass, so writing a snapshot is essentially a `memcpy` to the
//! writer. The files are not well-formed XML any more (the raw bytes may
//! contain anything), which VTK and ParaView accept by design.
//!
//! Cell connectivity and offsets are written as `Int64` in the classic
//! (file version `1.0`) layout, where `offsets[i]` is the *end* of cell `i`
//! in the connectivity array.
//!
//! # Writers and errors
//!
//! The core functions write to any `&mut impl Write`; the `*_file` variants
//! take a path, write to `<path>.tmp` through a buffer and rename it into
//! place, so a crash never leaves a truncated file under the final name.
//! Nothing panics on bad input: length mismatches, out-of-range indices,
//! empty or duplicate array names and non-finite times give an
//! [`io::ErrorKind::InvalidInput`] error before anything is written.

use std::fmt::Write as _;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

/// VTK cell type id of a single point cell (`VTK_VERTEX`).
pub const VTK_VERTEX: u8 = 1;

/// Bytes gathered before each call to the underlying writer.
const CHUNK_BYTES: usize = 1 << 16;

/// One named data array attached to points (`.vtu`) or cells (`.vtp`).
///
/// The slice holds one entry per point or per cell; the writers check that
/// its length matches.
#[derive(Debug, Clone, Copy)]
pub enum DataArray<'a> {
    /// Scalar `Float64` (radius, mass, pressure, ...).
    F64 {
        /// Array name shown in ParaView.
        name: &'a str,
        /// One value per point/cell.
        data: &'a [f64],
    },
    /// 3-component `Float64` vector (velocity, force, ...).
    Vec3F64 {
        /// Array name shown in ParaView.
        name: &'a str,
        /// One vector per point/cell.
        data: &'a [[f64; 3]],
    },
    /// Scalar `Int64` (signed ids, counters).
    I64 {
        /// Array name shown in ParaView.
        name: &'a str,
        /// One value per point/cell.
        data: &'a [i64],
    },
    /// Scalar `UInt64` (particle ids).
    U64 {
        /// Array name shown in ParaView.
        name: &'a str,
        /// One value per point/cell.
        data: &'a [u64],
    },
    /// Scalar `Int32` (flags, material or group indices).
    I32 {
        /// Array name shown in ParaView.
        name: &'a str,
        /// One value per point/cell.
        data: &'a [i32],
    },
}

impl<'a> DataArray<'a> {
    /// The array name.
    pub fn name(&self) -> &'a str {
        match *self {
            DataArray::F64 { name, .. }
            | DataArray::Vec3F64 { name, .. }
            | DataArray::I64 { name, .. }
            | DataArray::U64 { name, .. }
            | DataArray::I32 { name, .. } => name,
        }
    }

    /// Number of tuples (points or cells) the array covers.
    pub fn len(&self) -> usize {
        match *self {
            DataArray::F64 { data, .. } => data.len(),
            DataArray::Vec3F64 { data, .. } => data.len(),
            DataArray::I64 { data, .. } => data.len(),
            DataArray::U64 { data, .. } => data.len(),
            DataArray::I32 { data, .. } => data.len(),
        }
    }

    /// Whether the array has no tuples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn payload(&self) -> Payload<'a> {
        match *self {
            DataArray::F64 { data, .. } => Payload::F64(data),
            DataArray::Vec3F64 { data, .. } => Payload::Vec3F64(data),
            DataArray::I64 { data, .. } => Payload::I64(data),
            DataArray::U64 { data, .. } => Payload::U64(data),
            DataArray::I32 { data, .. } => Payload::I32(data),
        }
    }
}

/// Polygon cells of a [`write_polydata_vtp`] surface.
#[derive(Debug, Clone, Copy)]
pub enum Polygons<'a> {
    /// Triangles given as three point indices each.
    Triangles(&'a [[u32; 3]]),
    /// General polygons in VTK's layout: polygon `i` uses the point indices
    /// `connectivity[offsets[i-1]..offsets[i]]` (with `offsets[-1] = 0`), so
    /// `offsets` holds one strictly increasing *end* offset per polygon and
    /// its last entry equals `connectivity.len()`.
    General {
        /// Point indices of all polygons, back to back.
        connectivity: &'a [u32],
        /// End offset of each polygon in `connectivity`.
        offsets: &'a [u64],
    },
}

impl Polygons<'_> {
    /// Number of polygons.
    pub fn len(&self) -> usize {
        match *self {
            Polygons::Triangles(t) => t.len(),
            Polygons::General { offsets, .. } => offsets.len(),
        }
    }

    /// Whether there are no polygons.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Writes an `UnstructuredGrid` (`.vtu`) of `points.len()` points, one
/// `VTK_VERTEX` cell per point, with the given per-point data arrays.
///
/// Every array in `point_data` must have `points.len()` tuples and a
/// unique, non-empty name. `points` may be empty: the result is a valid
/// empty grid.
pub fn write_points_vtu(w: &mut impl Write, points: &[[f64; 3]], point_data: &[DataArray<'_>]) -> io::Result<()> {
    let n = points.len();
    check_arrays(point_data, n, "point")?;
    to_i64(n)?;

    let mut doc = Doc::new("UnstructuredGrid");
    let _ = writeln!(doc.xml, "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">");
    doc.attribute_section("PointData", point_data);
    doc.xml.push_str("      <CellData>\n      </CellData>\n");
    doc.points(points);
    doc.xml.push_str("      <Cells>\n");
    doc.array(
        "connectivity",
        Payload::I64Steps {
            first: 0,
            step: 1,
            len: n,
        },
    );
    doc.array(
        "offsets",
        Payload::I64Steps {
            first: 1,
            step: 1,
            len: n,
        },
    );
    doc.array(
        "types",
        Payload::U8Fill {
            value: VTK_VERTEX,
            len: n,
        },
    );
    doc.xml.push_str("      </Cells>\n    </Piece>\n");
    doc.finish(w)
}

/// Writes a `PolyData` surface (`.vtp`) made of `polys`, with the given
/// per-cell data arrays (one tuple per polygon, e.g. the owning particle
/// id of each triangle).
///
/// All point indices must be `< points.len()`. Empty point and polygon
/// lists are allowed.
pub fn write_polydata_vtp(
    w: &mut impl Write,
    points: &[[f64; 3]],
    polys: Polygons<'_>,
    cell_data: &[DataArray<'_>],
) -> io::Result<()> {
    let n_points = points.len();
    let n_polys = polys.len();
    check_polygons(polys, n_points)?;
    check_arrays(cell_data, n_polys, "cell")?;

    let mut doc = Doc::new("PolyData");
    let _ = writeln!(
        doc.xml,
        "    <Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{n_polys}\">"
    );
    doc.xml.push_str("      <PointData>\n      </PointData>\n");
    doc.attribute_section("CellData", cell_data);
    doc.points(points);
    doc.xml.push_str("      <Polys>\n");
    match polys {
        Polygons::Triangles(tris) => {
            doc.array("connectivity", Payload::TrianglesAsI64(tris));
            doc.array(
                "offsets",
                Payload::I64Steps {
                    first: 3,
                    step: 3,
                    len: tris.len(),
                },
            );
        }
        Polygons::General { connectivity, offsets } => {
            doc.array("connectivity", Payload::U32AsI64(connectivity));
            doc.array("offsets", Payload::U64AsI64(offsets));
        }
    }
    doc.xml.push_str("      </Polys>\n    </Piece>\n");
    doc.finish(w)
}

/// Writes an `ImageData` grid (`.vti`) of `dims = [nx, ny, nz]` cubic cells
/// of edge `spacing` whose first point (the lower corner of cell `(0, 0, 0)`)
/// is at `origin`, with the given per-cell data arrays.
///
/// The extent is `0 nx 0 ny 0 nz` in points; every array in `cell_data`
/// must have `nx * ny * nz` tuples, cell `(i, j, k)` at index
/// `i + nx * (j + ny * k)`. `origin` and `spacing` are written with `{:?}`,
/// which round-trips every finite `f64`; non-finite values and a spacing
/// `<= 0` are rejected. A zero dimension gives a valid grid without cells.
pub fn write_image_vti(
    w: &mut impl Write,
    origin: [f64; 3],
    spacing: f64,
    dims: [usize; 3],
    cell_data: &[DataArray<'_>],
) -> io::Result<()> {
    if !origin.iter().all(|o| o.is_finite()) {
        return Err(invalid(format!("image origin must be finite, got {origin:?}")));
    }
    if !(spacing.is_finite() && spacing > 0.0) {
        return Err(invalid(format!(
            "image spacing must be positive and finite, got {spacing}"
        )));
    }
    let n_cells = dims
        .iter()
        .try_fold(1usize, |n, &d| n.checked_mul(d))
        .ok_or_else(|| invalid(format!("image of {dims:?} cells is too large")))?;
    to_i64(n_cells)?;
    check_arrays(cell_data, n_cells, "cell")?;

    let [nx, ny, nz] = dims;
    let extent = format!("0 {nx} 0 {ny} 0 {nz}");
    let [ox, oy, oz] = origin;
    let h = spacing;
    let mut doc = Doc::with_attributes(
        "ImageData",
        &format!(
            " WholeExtent=\"{extent}\" Origin=\"{ox:?} {oy:?} {oz:?}\" Spacing=\"{h:?} {h:?} {h:?}\" \
             Direction=\"1 0 0 0 1 0 0 0 1\""
        ),
    );
    let _ = writeln!(doc.xml, "    <Piece Extent=\"{extent}\">");
    doc.xml.push_str("      <PointData>\n      </PointData>\n");
    doc.attribute_section("CellData", cell_data);
    doc.xml.push_str("    </Piece>\n");
    doc.finish(w)
}

/// Writes a ParaView `.pvd` collection: one `DataSet` per entry
/// `(time, file, part)`, where `file` is the snapshot path relative to the
/// `.pvd` file and `part` distinguishes several files at the same time
/// (e.g. `0` particles, `1` walls).
///
/// Times are written with `{:?}`, which round-trips every finite `f64`;
/// non-finite times are rejected.
pub fn write_pvd(w: &mut impl Write, entries: &[(f64, &str, u32)]) -> io::Result<()> {
    let mut xml = String::with_capacity(128 + 80 * entries.len());
    xml.push_str(
        "<?xml version=\"1.0\"?>\n\
         <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for &(time, file, part) in entries {
        check_time(time)?;
        let _ = writeln!(
            xml,
            "    <DataSet timestep=\"{time:?}\" group=\"\" part=\"{part}\" file=\"{}\"/>",
            xml_escape(file)
        );
    }
    xml.push_str("  </Collection>\n</VTKFile>\n");
    w.write_all(xml.as_bytes())
}

/// [`write_points_vtu`] to a file at `path` (written as `<path>.tmp`, then
/// renamed into place).
pub fn write_points_vtu_file(
    path: impl AsRef<Path>,
    points: &[[f64; 3]],
    point_data: &[DataArray<'_>],
) -> io::Result<()> {
    write_file_atomic(path.as_ref(), |w| write_points_vtu(w, points, point_data))
}

/// [`write_polydata_vtp`] to a file at `path` (written as `<path>.tmp`,
/// then renamed into place).
pub fn write_polydata_vtp_file(
    path: impl AsRef<Path>,
    points: &[[f64; 3]],
    polys: Polygons<'_>,
    cell_data: &[DataArray<'_>],
) -> io::Result<()> {
    write_file_atomic(path.as_ref(), |w| write_polydata_vtp(w, points, polys, cell_data))
}

/// [`write_image_vti`] to a file at `path` (written as `<path>.tmp`, then
/// renamed into place).
pub fn write_image_vti_file(
    path: impl AsRef<Path>,
    origin: [f64; 3],
    spacing: f64,
    dims: [usize; 3],
    cell_data: &[DataArray<'_>],
) -> io::Result<()> {
    write_file_atomic(path.as_ref(), |w| write_image_vti(w, origin, spacing, dims, cell_data))
}

/// [`write_pvd`] to a file at `path` (written as `<path>.tmp`, then
/// renamed into place).
pub fn write_pvd_file(path: impl AsRef<Path>, entries: &[(f64, &str, u32)]) -> io::Result<()> {
    write_file_atomic(path.as_ref(), |w| write_pvd(w, entries))
}

/// A growing `.pvd` time series that is rewritten after every snapshot, so
/// the series on disk is always complete and readable, even if the run
/// crashes later.
///
/// ```no_run
/// # fn main() -> std::io::Result<()> {
/// use talus_io::vtk::{write_points_vtu_file, DataArray, PvdSeries};
/// let mut series = PvdSeries::new("out/particles.pvd");
/// let points = [[0.0, 0.0, 0.0]];
/// write_points_vtu_file("out/particles_000000.vtu", &points, &[])?;
/// series.push(0.0, "particles_000000.vtu", 0)?;
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone)]
pub struct PvdSeries {
    path: PathBuf,
    entries: Vec<(f64, String, u32)>,
}

impl PvdSeries {
    /// A series that will be written to `path`. Nothing is written until
    /// [`push`](Self::push) or [`write`](Self::write).
    pub fn new(path: impl Into<PathBuf>) -> Self {
        Self {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// A series at `path` that already holds `entries` (a run continued from a checkpoint).
    /// Nothing is written until [`push`](Self::push) or [`write`](Self::write).
    pub fn with_entries(path: impl Into<PathBuf>, entries: Vec<(f64, String, u32)>) -> Self {
        Self {
            path: path.into(),
            entries,
        }
    }

    /// Records snapshot `file` (relative to the `.pvd` file's directory) at
    /// `time` as `part`, then rewrites the `.pvd` file. A non-finite time
    /// is rejected and not recorded.
    pub fn push(&mut self, time: f64, file: impl Into<String>, part: u32) -> io::Result<()> {
        check_time(time)?;
        self.entries.push((time, file.into(), part));
        self.write()
    }

    /// Rewrites the `.pvd` file from the recorded entries.
    pub fn write(&self) -> io::Result<()> {
        let entries: Vec<(f64, &str, u32)> = self.entries.iter().map(|(t, f, p)| (*t, f.as_str(), *p)).collect();
        write_pvd_file(&self.path, &entries)
    }

    /// Path of the `.pvd` file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Directory the snapshot file names are relative to (the `.pvd`
    /// file's parent; empty for a bare file name).
    pub fn dir(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }

    /// The recorded `(time, file, part)` entries, in push order.
    pub fn entries(&self) -> &[(f64, String, u32)] {
        &self.entries
    }
}

// ---------------------------------------------------------------------------
// Internals
// ---------------------------------------------------------------------------

/// The bytes of one appended block, possibly generated on the fly.
#[derive(Debug, Clone, Copy)]
enum Payload<'a> {
    F64(&'a [f64]),
    Vec3F64(&'a [[f64; 3]]),
    I64(&'a [i64]),
    U64(&'a [u64]),
    I32(&'a [i32]),
    /// `Int64` values `first, first + step, ...` (`len` of them).
    I64Steps {
        first: i64,
        step: i64,
        len: usize,
    },
    /// `UInt8` array of `len` copies of `value`.
    U8Fill {
        value: u8,
        len: usize,
    },
    /// Triangle indices widened to `Int64`.
    TrianglesAsI64(&'a [[u32; 3]]),
    /// `u32` indices widened to `Int64`.
    U32AsI64(&'a [u32]),
    /// `u64` values (checked to fit) as `Int64`.
    U64AsI64(&'a [u64]),
}

impl Payload<'_> {
    fn vtk_type(&self) -> &'static str {
        match self {
            Payload::F64(_) | Payload::Vec3F64(_) => "Float64",
            Payload::I64(_)
            | Payload::I64Steps { .. }
            | Payload::TrianglesAsI64(_)
            | Payload::U32AsI64(_)
            | Payload::U64AsI64(_) => "Int64",
            Payload::U64(_) => "UInt64",
            Payload::I32(_) => "Int32",
            Payload::U8Fill { .. } => "UInt8",
        }
    }

    fn components(&self) -> usize {
        match self {
            Payload::Vec3F64(_) => 3,
            _ => 1,
        }
    }

    /// Total number of scalar values (tuples times components).
    fn values(&self) -> usize {
        match *self {
            Payload::F64(d) => d.len(),
            Payload::Vec3F64(d) => 3 * d.len(),
            Payload::I64(d) => d.len(),
            Payload::U64(d) => d.len(),
            Payload::I32(d) => d.len(),
            Payload::I64Steps { len, .. } | Payload::U8Fill { len, .. } => len,
            Payload::TrianglesAsI64(d) => 3 * d.len(),
            Payload::U32AsI64(d) => d.len(),
            Payload::U64AsI64(d) => d.len(),
        }
    }

    fn value_bytes(&self) -> usize {
        match self {
            Payload::I32(_) => 4,
            Payload::U8Fill { .. } => 1,
            _ => 8,
        }
    }

    fn byte_len(&self) -> u64 {
        (self.values() as u64) * (self.value_bytes() as u64)
    }

    /// Writes the `UInt64` byte count followed by the data bytes.
    fn write_block(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&self.byte_len().to_le_bytes())?;
        match *self {
            Payload::F64(d) => write_le(w, d.iter().map(|v| v.to_le_bytes())),
            Payload::Vec3F64(d) => write_le(w, d.iter().flatten().map(|v| v.to_le_bytes())),
            Payload::I64(d) => write_le(w, d.iter().map(|v| v.to_le_bytes())),
            Payload::U64(d) => write_le(w, d.iter().map(|v| v.to_le_bytes())),
            Payload::I32(d) => write_le(w, d.iter().map(|v| v.to_le_bytes())),
            Payload::I64Steps { first, step, len } => {
                write_le(w, (0..len as i64).map(|i| (first + i * step).to_le_bytes()))
            }
            Payload::U8Fill { value, len } => write_le(w, (0..len).map(|_| [value])),
            Payload::TrianglesAsI64(d) => write_le(w, d.iter().flatten().map(|&v| i64::from(v).to_le_bytes())),
            Payload::U32AsI64(d) => write_le(w, d.iter().map(|&v| i64::from(v).to_le_bytes())),
            // Values were checked to fit in i64 by `check_polygons`.
            Payload::U64AsI64(d) => write_le(w, d.iter().map(|&v| (v as i64).to_le_bytes())),
        }
    }
}

/// Writes fixed-size little-endian values through a local buffer.
fn write_le<const K: usize>(w: &mut impl Write, values: impl Iterator<Item = [u8; K]>) -> io::Result<()> {
    let mut buf = Vec::with_capacity(CHUNK_BYTES + K);
    for v in values {
        buf.extend_from_slice(&v);
        if buf.len() >= CHUNK_BYTES {
            w.write_all(&buf)?;
            buf.clear();
        }
    }
    if !buf.is_empty() {
        w.write_all(&buf)?;
    }
    Ok(())
}

/// A VTK XML document being assembled: the header text plus the list of
/// appended blocks its `DataArray` tags point at.
struct Doc<'a> {
    kind: &'static str,
    xml: String,
    blocks: Vec<Payload<'a>>,
    next_offset: u64,
}

impl<'a> Doc<'a> {
    fn new(kind: &'static str) -> Self {
        Self::with_attributes(kind, "")
    }

    /// A document whose dataset element carries `attributes` (text placed
    /// right after the element name, starting with a space).
    fn with_attributes(kind: &'static str, attributes: &str) -> Self {
        let mut xml = String::with_capacity(2048);
        let _ = write!(
            xml,
            "<?xml version=\"1.0\"?>\n\
             <VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  \
             <{kind}{attributes}>\n"
        );
        Self {
            kind,
            xml,
            blocks: Vec::new(),
            next_offset: 0,
        }
    }

    /// Adds a `DataArray` tag for `payload` and queues its block.
    fn array(&mut self, name: &str, payload: Payload<'a>) {
        let _ = write!(
            self.xml,
            "        <DataArray type=\"{}\" Name=\"{}\" ",
            payload.vtk_type(),
            xml_escape(name)
        );
        if payload.components() != 1 {
            let _ = write!(self.xml, "NumberOfComponents=\"{}\" ", payload.components());
        }
        let _ = writeln!(self.xml, "format=\"appended\" offset=\"{}\"/>", self.next_offset);
        self.next_offset += 8 + payload.byte_len();
        self.blocks.push(payload);
    }

    fn points(&mut self, points: &'a [[f64; 3]]) {
        self.xml.push_str("      <Points>\n");
        self.array("Points", Payload::Vec3F64(points));
        self.xml.push_str("      </Points>\n");
    }

    fn attribute_section(&mut self, tag: &str, arrays: &[DataArray<'a>]) {
        let _ = writeln!(self.xml, "      <{tag}>");
        for a in arrays {
            self.array(a.name(), a.payload());
        }
        let _ = writeln!(self.xml, "      </{tag}>");
    }

    /// Closes the header, then writes it and the appended section to `w`.
    fn finish(mut self, w: &mut impl Write) -> io::Result<()> {
        let kind = self.kind;
        let _ = write!(self.xml, "  </{kind}>\n  <AppendedData encoding=\"raw\">\n   _");
        w.write_all(self.xml.as_bytes())?;
        for b in &self.blocks {
            b.write_block(w)?;
        }
        w.write_all(b"\n  </AppendedData>\n</VTKFile>\n")
    }
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidInput, msg)
}

fn to_i64(n: usize) -> io::Result<i64> {
    i64::try_from(n).map_err(|_| invalid(format!("count {n} does not fit in Int64")))
}

fn check_time(time: f64) -> io::Result<()> {
    if time.is_finite() {
        Ok(())
    } else {
        Err(invalid(format!("pvd time must be finite, got {time}")))
    }
}

fn check_arrays(arrays: &[DataArray<'_>], n: usize, what: &str) -> io::Result<()> {
    for (i, a) in arrays.iter().enumerate() {
        let name = a.name();
        if name.is_empty() {
            return Err(invalid(format!("{what} data array #{i} has an empty name")));
        }
        if a.len() != n {
            return Err(invalid(format!(
                "{what} data array {name:?} has {} tuples, expected {n}",
                a.len()
            )));
        }
        if arrays[..i].iter().any(|b| b.name() == name) {
            return Err(invalid(format!("duplicate {what} data array name {name:?}")));
        }
    }
    Ok(())
}

fn check_index(v: u32, n_points: usize) -> io::Result<()> {
    if (v as usize) < n_points {
        Ok(())
    } else {
        Err(invalid(format!("point index {v} out of range for {n_points} points")))
    }
}

fn check_polygons(polys: Polygons<'_>, n_points: usize) -> io::Result<()> {
    match polys {
        Polygons::Triangles(tris) => {
            to_i64(tris.len().saturating_mul(3))?;
            for &v in tris.iter().flatten() {
                check_index(v, n_points)?;
            }
        }
        Polygons::General { connectivity, offsets } => {
            let mut prev = 0u64;
            for (i, &o) in offsets.iter().enumerate() {
                if o <= prev {
                    return Err(invalid(format!(
                        "polygon offsets must be strictly increasing end offsets; \
                         offsets[{i}] = {o} after {prev}"
                    )));
                }
                prev = o;
            }
            if prev != connectivity.len() as u64 {
                return Err(invalid(format!(
                    "last polygon offset {prev} != connectivity length {}",
                    connectivity.len()
                )));
            }
            to_i64(connectivity.len())?;
            for &v in connectivity {
                check_index(v, n_points)?;
            }
        }
    }
    Ok(())
}

/// Escapes the five XML special characters for use in an attribute value.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// Writes `<path>.tmp` via `f` and renames it to `path`.
fn write_file_atomic(path: &Path, f: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>) -> io::Result<()> {
    let file_name = path
        .file_name()
        .ok_or_else(|| invalid(format!("{} is not a file path", path.display())))?;
    if crate::output::is_special(path) {
        // a device or a pipe (/dev/stdout): written in place, never replaced by a rename
        let r = File::create(path).and_then(|file| {
            let mut w = BufWriter::with_capacity(CHUNK_BYTES, file);
            f(&mut w)?;
            w.flush()
        });
        return r.map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())));
    }
    let mut tmp_name = file_name.to_os_string();
    tmp_name.push(".tmp");
    let tmp = path.with_file_name(tmp_name);
    let result = (|| {
        let mut w = BufWriter::with_capacity(CHUNK_BYTES, File::create(&tmp)?);
        f(&mut w)?;
        w.flush()?;
        drop(w);
        fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result.map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Attributes of one `<DataArray .../>` tag.
    #[derive(Debug)]
    struct Tag {
        ty: String,
        name: String,
        comps: usize,
        offset: u64,
    }

    fn attr(tag: &str, key: &str) -> Option<String> {
        let pat = format!(" {key}=\"");
        let start = tag.find(&pat)? + pat.len();
        let end = start + tag[start..].find('"')?;
        Some(tag[start..end].to_owned())
    }

    /// Splits a file into header text, `DataArray` tags and appended bytes
    /// (starting right after `_`), checking the fixed framing.
    fn split(bytes: &[u8]) -> (String, Vec<Tag>, &[u8]) {
        let marker = b"<AppendedData encoding=\"raw\">\n   _";
        let pos = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .expect("appended marker");
        let header = std::str::from_utf8(&bytes[..pos]).expect("utf8 header").to_owned();
        let tail = b"\n  </AppendedData>\n</VTKFile>\n";
        assert!(bytes.ends_with(tail), "file tail");
        let data = &bytes[pos + marker.len()..bytes.len() - tail.len()];
        let tags = header
            .split("<DataArray ")
            .skip(1)
            .map(|t| {
                let t = format!(" {}", &t[..t.find("/>").expect("self-closing")]);
                assert_eq!(attr(&t, "format").as_deref(), Some("appended"));
                Tag {
                    ty: attr(&t, "type").expect("type"),
                    name: attr(&t, "Name").expect("Name"),
                    comps: attr(&t, "NumberOfComponents").map_or(1, |c| c.parse().unwrap()),
                    offset: attr(&t, "offset").expect("offset").parse().unwrap(),
                }
            })
            .collect();
        (header, tags, data)
    }

    /// Checks that the blocks tile the appended section exactly, in tag
    /// order, and returns each block's payload bytes.
    fn blocks<'b>(tags: &[Tag], data: &'b [u8]) -> Vec<&'b [u8]> {
        let mut pos = 0usize;
        let mut out = Vec::new();
        for t in tags {
            assert_eq!(t.offset as usize, pos, "offset of {}", t.name);
            let len = u64::from_le_bytes(data[pos..pos + 8].try_into().unwrap()) as usize;
            pos += 8;
            out.push(&data[pos..pos + len]);
            pos += len;
        }
        assert_eq!(pos, data.len(), "appended section fully used");
        out
    }

    fn f64s(b: &[u8]) -> Vec<f64> {
        b.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn i64s(b: &[u8]) -> Vec<i64> {
        b.chunks_exact(8)
            .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn u64s(b: &[u8]) -> Vec<u64> {
        b.chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }
    fn i32s(b: &[u8]) -> Vec<i32> {
        b.chunks_exact(4)
            .map(|c| i32::from_le_bytes(c.try_into().unwrap()))
            .collect()
    }

    fn vtu(points: &[[f64; 3]], data: &[DataArray<'_>]) -> Vec<u8> {
        let mut out = Vec::new();
        write_points_vtu(&mut out, points, data).unwrap();
        out
    }

    #[test]
    fn vtu_header_text() {
        let bytes = vtu(
            &[[1.0, 2.0, 3.0]],
            &[DataArray::F64 {
                name: "r",
                data: &[0.5],
            }],
        );
        let (header, tags, _) = split(&bytes);
        assert!(header.starts_with(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" \
             byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <UnstructuredGrid>\n"
        ));
        assert!(header.contains("<Piece NumberOfPoints=\"1\" NumberOfCells=\"1\">"));
        assert!(header.ends_with("    </Piece>\n  </UnstructuredGrid>\n  "));
        let names: Vec<_> = tags.iter().map(|t| (t.name.as_str(), t.ty.as_str(), t.comps)).collect();
        assert_eq!(
            names,
            [
                ("r", "Float64", 1),
                ("Points", "Float64", 3),
                ("connectivity", "Int64", 1),
                ("offsets", "Int64", 1),
                ("types", "UInt8", 1),
            ]
        );
    }

    #[test]
    fn vtu_round_trip_all_types() {
        let pts = [
            [0.0, -0.0, 1.5],
            [f64::MIN_POSITIVE, 5e-324, 1e300],
            [-7.25, 3.0, f64::MAX],
        ];
        let r = [0.1, 0.2, 0.3];
        let v = [[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]];
        let ids = [0u64, 1 << 40, u64::MAX];
        let sid = [i64::MIN, -1, i64::MAX];
        let flags = [i32::MIN, 0, i32::MAX];
        let bytes = vtu(
            &pts,
            &[
                DataArray::F64 {
                    name: "radius",
                    data: &r,
                },
                DataArray::Vec3F64 {
                    name: "velocity",
                    data: &v,
                },
                DataArray::U64 { name: "id", data: &ids },
                DataArray::I64 {
                    name: "sid",
                    data: &sid,
                },
                DataArray::I32 {
                    name: "flags",
                    data: &flags,
                },
            ],
        );
        let (_, tags, data) = split(&bytes);
        let b = blocks(&tags, data);
        assert_eq!(f64s(b[0]), r);
        assert_eq!(f64s(b[1]), v.iter().flatten().copied().collect::<Vec<_>>());
        assert_eq!(u64s(b[2]), ids);
        assert_eq!(i64s(b[3]), sid);
        assert_eq!(i32s(b[4]), flags);
        let p = f64s(b[5]);
        let want: Vec<f64> = pts.iter().flatten().copied().collect();
        // Bitwise, so -0.0 and subnormals are checked too.
        assert_eq!(
            p.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            want.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(i64s(b[6]), [0, 1, 2]);
        assert_eq!(i64s(b[7]), [1, 2, 3]);
        assert_eq!(b[8], [VTK_VERTEX; 3]);
    }

    #[test]
    fn vtu_empty() {
        let bytes = vtu(&[], &[DataArray::F64 { name: "r", data: &[] }]);
        let (header, tags, data) = split(&bytes);
        assert!(header.contains("<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\">"));
        let b = blocks(&tags, data);
        assert_eq!(b.len(), 5);
        assert!(b.iter().all(|x| x.is_empty()));
        assert_eq!(data.len(), 5 * 8);
    }

    #[test]
    fn vtu_large_crosses_chunks() {
        let n = 20_000; // 480 kB of points: several write chunks
        let pts: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, 0.5 * i as f64, -(i as f64)]).collect();
        let bytes = vtu(&pts, &[]);
        let (_, tags, data) = split(&bytes);
        let b = blocks(&tags, data);
        assert_eq!(f64s(b[0]), pts.iter().flatten().copied().collect::<Vec<_>>());
        assert_eq!(i64s(b[1]), (0..n as i64).collect::<Vec<_>>());
        assert_eq!(i64s(b[2]), (1..=n as i64).collect::<Vec<_>>());
    }

    #[test]
    fn vtu_rejects_bad_arrays() {
        let pts = [[0.0; 3]; 2];
        let mut out = Vec::new();
        let cases: [&[DataArray<'_>]; 3] = [
            &[DataArray::F64 {
                name: "r",
                data: &[1.0],
            }],
            &[DataArray::F64 {
                name: "",
                data: &[1.0, 2.0],
            }],
            &[
                DataArray::F64 {
                    name: "r",
                    data: &[1.0, 2.0],
                },
                DataArray::I32 {
                    name: "r",
                    data: &[1, 2],
                },
            ],
        ];
        for c in cases {
            let e = write_points_vtu(&mut out, &pts, c).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        }
        assert!(out.is_empty(), "nothing written on invalid input");
    }

    #[test]
    fn names_are_escaped() {
        let bytes = vtu(
            &[[0.0; 3]],
            &[DataArray::I32 {
                name: "a<b&\"c\"",
                data: &[1],
            }],
        );
        let (header, _, _) = split(&bytes);
        assert!(header.contains("Name=\"a&lt;b&amp;&quot;c&quot;\""));
    }

    #[test]
    fn vtp_triangles_round_trip() {
        let pts = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
        let tris = [[0u32, 1, 2], [0, 2, 3]];
        let owner = [7u64, 9];
        let mut out = Vec::new();
        write_polydata_vtp(
            &mut out,
            &pts,
            Polygons::Triangles(&tris),
            &[DataArray::U64 {
                name: "particle_id",
                data: &owner,
            }],
        )
        .unwrap();
        let (header, tags, data) = split(&out);
        assert!(header.contains("<VTKFile type=\"PolyData\" version=\"1.0\""));
        assert!(header.contains(
            "<Piece NumberOfPoints=\"4\" NumberOfVerts=\"0\" NumberOfLines=\"0\" \
             NumberOfStrips=\"0\" NumberOfPolys=\"2\">"
        ));
        assert!(header.contains("<Polys>"));
        let b = blocks(&tags, data);
        assert_eq!(tags[0].name, "particle_id");
        assert_eq!(u64s(b[0]), owner);
        assert_eq!(f64s(b[1]).len(), 12);
        assert_eq!(i64s(b[2]), [0, 1, 2, 0, 2, 3]);
        assert_eq!(i64s(b[3]), [3, 6]);
    }

    #[test]
    fn vtp_general_polygons_and_validation() {
        let pts = [[0.0; 3]; 5];
        let conn = [0u32, 1, 2, 3, 1, 2, 4];
        let offs = [4u64, 7];
        let mut out = Vec::new();
        let polys = Polygons::General {
            connectivity: &conn,
            offsets: &offs,
        };
        write_polydata_vtp(
            &mut out,
            &pts,
            polys,
            &[DataArray::I32 {
                name: "g",
                data: &[1, 2],
            }],
        )
        .unwrap();
        let (_, tags, data) = split(&out);
        let b = blocks(&tags, data);
        assert_eq!(i64s(b[2]), [0, 1, 2, 3, 1, 2, 4]);
        assert_eq!(i64s(b[3]), [4, 7]);

        let bad = [
            Polygons::Triangles(&[[0, 1, 5]]),
            Polygons::General {
                connectivity: &conn,
                offsets: &[4, 6],
            },
            Polygons::General {
                connectivity: &conn,
                offsets: &[4, 4, 7],
            },
            Polygons::General {
                connectivity: &[0, 9],
                offsets: &[2],
            },
        ];
        let mut out = Vec::new();
        for p in bad {
            let e = write_polydata_vtp(&mut out, &pts, p, &[]).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        }
        // Cell data must match the number of polygons, not points.
        let e = write_polydata_vtp(
            &mut out,
            &pts,
            Polygons::Triangles(&[[0, 1, 2]]),
            &[DataArray::F64 {
                name: "x",
                data: &[0.0; 5],
            }],
        )
        .unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(out.is_empty());
    }

    #[test]
    fn vtp_empty() {
        let mut out = Vec::new();
        write_polydata_vtp(&mut out, &[], Polygons::Triangles(&[]), &[]).unwrap();
        let (_, tags, data) = split(&out);
        assert!(blocks(&tags, data).iter().all(|b| b.is_empty()));
    }

    #[test]
    fn vti_round_trip_and_validation() {
        let dims = [3usize, 2, 4];
        let n = 24usize;
        let lambda: Vec<f64> = (0..n).map(|i| (i as f64).sqrt() / 7.0).collect();
        let vel: Vec<[f64; 3]> = (0..n).map(|i| [i as f64, -0.5 * i as f64, 1e-300]).collect();
        let ids: Vec<i32> = (0..n).map(|i| (i * i) as i32 - 50).collect();
        let arrays = [
            DataArray::F64 {
                name: "lambda",
                data: &lambda,
            },
            DataArray::Vec3F64 { name: "v", data: &vel },
            DataArray::I32 { name: "id", data: &ids },
        ];
        let origin = [-0.1, 0.2 + 0.1, 1e-7];
        let mut out = Vec::new();
        write_image_vti(&mut out, origin, 0.25, dims, &arrays).unwrap();
        let (header, tags, data) = split(&out);
        assert!(header.contains(
            "<VTKFile type=\"ImageData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
        ));
        assert!(header.contains(
            "<ImageData WholeExtent=\"0 3 0 2 0 4\" Origin=\"-0.1 0.30000000000000004 1e-7\" \
             Spacing=\"0.25 0.25 0.25\" Direction=\"1 0 0 0 1 0 0 0 1\">"
        ));
        assert!(header.contains("<Piece Extent=\"0 3 0 2 0 4\">"));
        assert!(header.contains("<PointData>\n      </PointData>\n      <CellData>\n"));
        assert!(header.ends_with("    </Piece>\n  </ImageData>\n  "));
        let names: Vec<_> = tags.iter().map(|t| (t.name.as_str(), t.ty.as_str(), t.comps)).collect();
        assert_eq!(
            names,
            [("lambda", "Float64", 1), ("v", "Float64", 3), ("id", "Int32", 1)]
        );
        let b = blocks(&tags, data);
        assert_eq!(f64s(b[0]), lambda);
        assert_eq!(f64s(b[1]), vel.iter().flatten().copied().collect::<Vec<_>>());
        assert_eq!(i32s(b[2]), ids);

        // Empty grid, then invalid inputs: nothing written.
        let mut out = Vec::new();
        write_image_vti(
            &mut out,
            [0.0; 3],
            1.0,
            [0, 5, 5],
            &[DataArray::F64 { name: "l", data: &[] }],
        )
        .unwrap();
        let (header, tags, data) = split(&out);
        assert!(header.contains("WholeExtent=\"0 0 0 5 0 5\""));
        assert!(blocks(&tags, data)[0].is_empty());
        let mut out = Vec::new();
        let short = [DataArray::F64 {
            name: "l",
            data: &lambda[..23],
        }];
        type Case<'a> = ([f64; 3], f64, [usize; 3], &'a [DataArray<'a>]);
        let bad: [Case<'_>; 5] = [
            ([0.0; 3], 0.25, dims, &short),
            ([f64::NAN, 0.0, 0.0], 0.25, dims, &arrays),
            ([0.0; 3], 0.0, dims, &arrays),
            ([0.0; 3], f64::INFINITY, dims, &arrays),
            ([0.0; 3], 1.0, [usize::MAX, 2, 1], &[]),
        ];
        for (o, h, d, a) in bad {
            let e = write_image_vti(&mut out, o, h, d, a).unwrap_err();
            assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        }
        assert!(out.is_empty());

        // File variant: atomic write, same bytes.
        let dir = std::env::temp_dir().join(format!("talus_vti_test_{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let path = dir.join("lambda.vti");
        write_image_vti_file(&path, origin, 0.25, dims, &arrays).unwrap();
        let mut want = Vec::new();
        write_image_vti(&mut want, origin, 0.25, dims, &arrays).unwrap();
        assert_eq!(fs::read(&path).unwrap(), want);
        assert!(!dir.join("lambda.vti.tmp").exists());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn pvd_text() {
        let mut out = Vec::new();
        write_pvd(
            &mut out,
            &[(0.0, "a_0.vtu", 0), (0.1, "w&0.vtp", 1), (1e-7, "a_1.vtu", 0)],
        )
        .unwrap();
        let s = String::from_utf8(out).unwrap();
        assert_eq!(
            s,
            "<?xml version=\"1.0\"?>\n\
             <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  \
             <Collection>\n    \
             <DataSet timestep=\"0.0\" group=\"\" part=\"0\" file=\"a_0.vtu\"/>\n    \
             <DataSet timestep=\"0.1\" group=\"\" part=\"1\" file=\"w&amp;0.vtp\"/>\n    \
             <DataSet timestep=\"1e-7\" group=\"\" part=\"0\" file=\"a_1.vtu\"/>\n  \
             </Collection>\n</VTKFile>\n"
        );
        let mut out = Vec::new();
        assert!(write_pvd(&mut out, &[(f64::NAN, "x", 0)]).is_err());
    }

    #[test]
    fn pvd_times_round_trip() {
        for t in [0.1 + 0.2, 1.0 / 3.0, 123456.789e-300, f64::MAX, -2.5e-9] {
            let mut out = Vec::new();
            write_pvd(&mut out, &[(t, "f", 0)]).unwrap();
            let s = String::from_utf8(out).unwrap();
            let v: f64 = attr(&s, "timestep").unwrap().parse().unwrap();
            assert_eq!(v.to_bits(), t.to_bits());
        }
    }

    #[test]
    fn pvd_series_rewrites_file() {
        let dir = std::env::temp_dir().join(format!("talus_vtk_test_{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let mut s = PvdSeries::new(dir.join("run.pvd"));
        assert_eq!(s.dir(), dir);
        write_points_vtu_file(dir.join("p_0.vtu"), &[[0.0; 3]], &[]).unwrap();
        s.push(0.0, "p_0.vtu", 0).unwrap();
        let one = fs::read_to_string(s.path()).unwrap();
        assert_eq!(one.matches("<DataSet").count(), 1);
        s.push(0.5, "p_1.vtu", 0).unwrap();
        assert!(s.push(f64::INFINITY, "p_2.vtu", 0).is_err());
        let two = fs::read_to_string(s.path()).unwrap();
        assert_eq!(two.matches("<DataSet").count(), 2);
        assert_eq!(s.entries().len(), 2);
        assert!(!dir.join("run.pvd.tmp").exists());
        let vtu_bytes = fs::read(dir.join("p_0.vtu")).unwrap();
        let (_, tags, data) = split(&vtu_bytes);
        blocks(&tags, data);
        fs::remove_dir_all(&dir).unwrap();
    }
}
