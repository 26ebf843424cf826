//! Checkpoint files (`checkpoints/step-NNNNNNNNN.ckpt`): the whole [`SimState`] of a run, where
//! its output files stood, and the scene it was made from, so that `talus run --resume`
//! continues with the same bits as the uninterrupted run.
//!
//! # Format (version 1)
//!
//! ```text
//! header   8 bytes  magic "TALUSCKP"
//!          u32      format version
//!          u64      payload length in bytes
//!          u64      CRC-64/XZ of the payload
//! payload  str      version of the Talus that wrote it
//!          str      the scene key (scene_key)
//!          state    SimState, every field, in declaration order (its last, the insertion
//!                   state: next id, then per stream its generator's 4 words, insertions,
//!                   owed, inserted, inserted mass, blocked insertions, dropped)
//!          output   OutputPosition
//! ```
//!
//! Everything is little-endian; floats are stored as their IEEE-754 bits, so values come back
//! exactly. A `str` is a u64 byte length and UTF-8 bytes; a list is a u64 count and its items;
//! a bool is one byte 0 or 1; an `Option` is a bool and, if set, the value. Reading checks the
//! magic, the version, the length and the checksum before decoding anything, and every read
//! is bounds-checked: a truncated, extended or corrupt file is an error, never a panic or a
//! silent misread.

use crate::error::InputError;
use crate::scene::LoadedScene;
use std::path::{Path, PathBuf};
use talus_core::contact::History;
use talus_core::insert::StreamState;
use talus_core::particles::Particles;
use talus_core::simulation::monitor::Monitor;
use talus_core::simulation::state::{NeighborState, PairContact, RegionContact, WallContact};
use talus_core::simulation::{InsertionState, Instability, RunCounters, SimState};
use talus_core::{Quat, Vec3};

/// The first bytes of every checkpoint file.
pub const MAGIC: [u8; 8] = *b"TALUSCKP";
/// The format version this Talus writes; it reads this one and [`VERSION_1`].
pub const VERSION: u32 = 2;
/// The first version (no contact regions: written before non-convex bodies), still read.
pub const VERSION_1: u32 = 1;
/// Bytes before the payload: magic, version, payload length, checksum.
pub const HEADER_LEN: usize = 8 + 4 + 8 + 8;
/// The directory of a run directory that holds its checkpoints.
pub const DIR: &str = "checkpoints";

/// Where a run's output files stood when the checkpoint was written (what the CLI needs to
/// continue them).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct OutputPosition {
    /// VTK snapshots written (the index of the next one).
    pub snapshots: u64,
    /// Step of the last snapshot.
    pub last_snapshot: Option<u64>,
    /// Entries of `vtk/particles.pvd`: time, file, part.
    pub series: Vec<(f64, String, u32)>,
    /// Length of `stats.csv` in bytes.
    pub stats_len: u64,
    /// The last line of `stats.csv` (with its newline), to recognise the file on resume.
    pub stats_last_row: String,
    /// Length of `trace.csv` in bytes, when the run traces.
    pub trace_len: Option<u64>,
    /// Length of `walls.csv` in bytes, when the scene has walls.
    pub walls_len: Option<u64>,
}

/// The contents of a checkpoint file.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// The Talus version that wrote it.
    pub talus_version: String,
    /// The scene it was made from ([`scene_key`]).
    pub scene: String,
    /// The simulation state.
    pub state: SimState,
    /// Where the output files stood.
    pub output: OutputPosition,
}

/// The file name of the checkpoint at `step`: `step-NNNNNNNNN.ckpt` (at least 9 digits).
pub fn file_name(step: u64) -> String {
    format!("step-{step:09}.ckpt")
}

/// CRC-64/XZ (ECMA-182 polynomial, reflected): detects every error burst up to 64 bits.
pub fn crc64(bytes: &[u8]) -> u64 {
    const POLY: u64 = 0xC96C_5795_D787_0F42;
    static TABLE: std::sync::OnceLock<[u64; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut t = [0u64; 256];
        for (k, e) in t.iter_mut().enumerate() {
            let mut c = k as u64;
            for _ in 0..8 {
                c = if c & 1 == 1 { (c >> 1) ^ POLY } else { c >> 1 };
            }
            *e = c;
        }
        t
    });
    let mut crc = !0u64;
    for &b in bytes {
        crc = table[((crc ^ b as u64) & 0xff) as usize] ^ (crc >> 8);
    }
    !crc
}

/// The scene as far as a checkpoint depends on it: the scene as loaded (`--set` applied), with
/// every input file replaced by its length and checksum (so that a moved copy still matches
/// and an edited one does not), and without what may change between a run and its resumption:
/// the output directory, `end_time` and `checkpoint_every`.
pub fn scene_key(ls: &LoadedScene) -> String {
    let mut s = ls.scene.clone();
    s.map_input_files(|p| match std::fs::read(ls.resolve(p)) {
        Ok(b) => PathBuf::from(format!("content {} bytes, crc64 {:016x}", b.len(), crc64(&b))),
        Err(_) => ls.resolve(p),
    });
    s.output.dir = PathBuf::new();
    s.output.checkpoint_every = None;
    s.simulation.end_time = 0.0;
    crate::scene::to_toml(&s)
}

/// Where two scene keys differ: the dotted key of the first differing line (its table and
/// top-level key) and that line in both; `None` when they are the same.
pub fn scene_difference(now: &str, then: &str) -> Option<String> {
    if now == then {
        return None;
    }
    let (a, b): (Vec<&str>, Vec<&str>) = (now.lines().collect(), then.lines().collect());
    let k = (0..a.len().max(b.len())).find(|&k| a.get(k) != b.get(k)).unwrap_or(0);
    let (mut table, mut key) = (String::new(), String::new());
    for l in a.iter().take(k + 1) {
        if let Some(t) = l.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
            (table, key) = (t.to_string(), String::new());
        } else if let Some((name, _)) = l.split_once(" = ").filter(|_| !l.starts_with([' ', '\t'])) {
            key = name.to_string();
        }
    }
    let path = [table, key]
        .iter()
        .filter(|s| !s.is_empty())
        .cloned()
        .collect::<Vec<_>>()
        .join(".");
    let line = |v: &Vec<&str>| v.get(k).map_or("nothing".to_string(), |l| format!("`{}`", l.trim()));
    let at = if path.is_empty() {
        String::new()
    } else {
        format!("{path}: ")
    };
    Some(format!(
        "{at}the scene has {} where the checkpoint's has {}",
        line(&a),
        line(&b)
    ))
}

/// The file bytes of `c`: header and payload.
pub fn encode(c: &Checkpoint) -> Vec<u8> {
    let mut w = Writer(Vec::new());
    w.str(&c.talus_version);
    w.str(&c.scene);
    put_state(&mut w, &c.state);
    put_output(&mut w, &c.output);
    let payload = w.0;
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(&MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc64(&payload).to_le_bytes());
    out.extend_from_slice(&payload);
    out
}

/// Why a file is not a checkpoint this Talus can read.
#[derive(Clone, Debug, PartialEq)]
pub enum DecodeError {
    /// It does not start with [`MAGIC`].
    NotACheckpoint,
    /// Another format version.
    Version(u32),
    /// Shorter or longer than its header says, or its checksum does not match.
    Damaged(String),
}

/// Reads the bytes of a checkpoint file: header checks first, then the payload, every read
/// bounds-checked.
pub fn decode(bytes: &[u8]) -> Result<Checkpoint, DecodeError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(DecodeError::NotACheckpoint);
    }
    let mut h = Reader {
        b: bytes,
        at: MAGIC.len(),
        version: VERSION,
    };
    let damaged = |m: String| DecodeError::Damaged(m);
    let version = h.u32().map_err(|_| {
        damaged(format!(
            "truncated: {} bytes, the header alone has {HEADER_LEN}",
            bytes.len()
        ))
    })?;
    if version != VERSION && version != VERSION_1 {
        return Err(DecodeError::Version(version));
    }
    let (len, sum) = match (h.u64(), h.u64()) {
        (Ok(l), Ok(s)) => (l, s),
        _ => {
            return Err(damaged(format!(
                "truncated: {} bytes, the header alone has {HEADER_LEN}",
                bytes.len()
            )))
        }
    };
    let payload = &bytes[HEADER_LEN..];
    if len != payload.len() as u64 {
        let how = if len > payload.len() as u64 {
            "truncated"
        } else {
            "longer than written"
        };
        return Err(damaged(format!(
            "{how}: the header announces {len} bytes of data, the file holds {}",
            payload.len()
        )));
    }
    if crc64(payload) != sum {
        return Err(damaged("corrupt: the checksum of its data does not match".into()));
    }
    let mut r = Reader {
        b: payload,
        at: 0,
        version,
    };
    let c = (|| {
        Ok(Checkpoint {
            talus_version: r.str()?,
            scene: r.str()?,
            state: get_state(&mut r)?,
            output: get_output(&mut r)?,
        })
    })()
    .map_err(|e: String| damaged(format!("unreadable data: {e}")))?;
    if r.at != payload.len() {
        return Err(damaged(format!(
            "{} bytes after the end of its data",
            payload.len() - r.at
        )));
    }
    Ok(c)
}

/// Writes `c` to `path` whole (a temporary file renamed into place); the error names the file.
pub fn write(path: &Path, c: &Checkpoint) -> std::io::Result<()> {
    crate::output::write_atomic(path, &encode(c))
}

/// Reads the checkpoint at `path`; the error says what is wrong and what to do.
pub fn read(path: &Path) -> Result<Checkpoint, InputError> {
    let err = |m: String, fix: &str| InputError::new(path, "", m, fix);
    let rerun = "resume from another checkpoint of the run, or run the scene from its start";
    let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read the checkpoint: {e}"), "check the path"))?;
    decode(&bytes).map_err(|e| match e {
        DecodeError::NotACheckpoint => err(
            format!(
                "not a Talus checkpoint (it does not start with {:?})",
                String::from_utf8_lossy(&MAGIC)
            ),
            &format!("give a file that talus run wrote in OUT/{DIR}/"),
        ),
        DecodeError::Version(v) => err(
            format!(
                "checkpoint format version {v}; this Talus ({}) reads versions {VERSION_1} and {VERSION}",
                env!("CARGO_PKG_VERSION")
            ),
            &format!("resume it with the Talus that wrote it, or {rerun}"),
        ),
        DecodeError::Damaged(m) => err(
            format!("damaged checkpoint: {m}"),
            &format!("the file was cut short or changed after it was written; {rerun}"),
        ),
    })
}

struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    fn bool(&mut self, v: bool) {
        self.u8(v as u8);
    }
    fn v3(&mut self, v: Vec3) {
        for x in v.to_array() {
            self.f64(x);
        }
    }
    fn quat(&mut self, q: Quat) {
        for x in q.to_array() {
            self.f64(x);
        }
    }
    fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    fn str(&mut self, s: &str) {
        self.len(s.len());
        self.0.extend_from_slice(s.as_bytes());
    }
    fn history(&mut self, h: &History) {
        self.v3(h.shear);
        self.v3(h.roll);
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
    /// The format version being read.
    version: u32,
}

type R<T> = Result<T, String>;

impl Reader<'_> {
    fn take(&mut self, n: usize) -> R<&[u8]> {
        match self.at.checked_add(n) {
            Some(end) if end <= self.b.len() => {
                let s = &self.b[self.at..end];
                self.at = end;
                Ok(s)
            }
            _ => Err(format!("it ends inside a value at byte {}", self.at)),
        }
    }
    fn u8(&mut self) -> R<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> R<u32> {
        let mut a = [0u8; 4];
        a.copy_from_slice(self.take(4)?);
        Ok(u32::from_le_bytes(a))
    }
    fn u64(&mut self) -> R<u64> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(a))
    }
    fn f64(&mut self) -> R<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn bool(&mut self) -> R<bool> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("byte {} is {b}, not a flag (0 or 1)", self.at - 1)),
        }
    }
    fn v3(&mut self) -> R<Vec3> {
        Ok(Vec3::new(self.f64()?, self.f64()?, self.f64()?))
    }
    fn quat(&mut self) -> R<Quat> {
        Ok(Quat::from_xyzw(self.f64()?, self.f64()?, self.f64()?, self.f64()?))
    }
    /// A count of items of at least `item` bytes each, checked against the bytes left so
    /// that a bad count can neither overrun nor allocate beyond the file.
    fn len(&mut self, what: &str, item: usize) -> R<usize> {
        let at = self.at;
        let n = self.u64()?;
        let left = (self.b.len() - self.at) as u64;
        if n.checked_mul(item.max(1) as u64).is_none_or(|b| b > left) {
            return Err(format!(
                "{what} counts {n} at byte {at}, more than the {left} bytes left hold"
            ));
        }
        Ok(n as usize)
    }
    fn str(&mut self) -> R<String> {
        let n = self.len("a text", 1)?;
        let at = self.at;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| format!("the text at byte {at} is not UTF-8"))
    }
    fn history(&mut self) -> R<History> {
        Ok(History {
            shear: self.v3()?,
            roll: self.v3()?,
        })
    }
    fn list<T>(&mut self, what: &str, item: usize, mut f: impl FnMut(&mut Self) -> R<T>) -> R<Vec<T>> {
        let n = self.len(what, item)?;
        (0..n).map(|_| f(self)).collect()
    }
}

/// One particle's bytes: id, 3 + 3 + 3 vectors, quaternion, 2 vectors, radius, mass, material,
/// shape, 2 flags, 4 vectors.
const PARTICLE_BYTES: usize = 8 + 72 + 32 + 48 + 16 + 8 + 2 + 96;
const PAIR_BYTES: usize = 16 + 4 + 48 + 2 + 4;
const WALL_BYTES: usize = 8 + 4 + 4 + 48 + 1;
/// One contact region without its tags: flag, entry, tag count, history.
const REGION_BYTES: usize = 1 + 4 + 8 + 48;
/// One stream: generator state, batches, owed, inserted, mass, blocked, dropped.
const STREAM_BYTES: usize = 32 + 6 * 8;

fn put_state(w: &mut Writer, s: &SimState) {
    // destructured, so that a field added to SimState cannot be left out of the format
    let SimState {
        dt,
        step,
        particles,
        counters,
        instability,
        neighbors,
        pending_removal,
        stale,
        monitor,
        insertion,
    } = s;
    w.f64(*dt);
    w.u64(*step);
    put_particles(w, particles);
    let RunCounters {
        removed,
        rebuilds,
        particle_steps,
        candidate_checks,
        contact_evals,
    } = *counters;
    for c in [removed, rebuilds, particle_steps, candidate_checks, contact_evals] {
        w.u64(c);
    }
    w.bool(instability.is_some());
    if let Some(Instability { step, ids, reason }) = instability {
        w.u64(*step);
        w.len(ids.len());
        ids.iter().for_each(|&i| w.u64(i));
        w.str(reason);
    }
    w.bool(neighbors.is_some());
    if let Some(nb) = neighbors {
        put_neighbors(w, nb);
    }
    w.len(pending_removal.len());
    pending_removal.iter().for_each(|&i| w.u64(i));
    w.bool(*stale);
    let Monitor {
        armed,
        budget,
        scale,
        c_pair,
        c_wall,
    } = *monitor;
    w.bool(armed);
    for x in [budget, scale, c_pair, c_wall] {
        w.f64(x);
    }
    put_insertion(w, insertion);
}

fn put_insertion(w: &mut Writer, s: &InsertionState) {
    let InsertionState { next_id, streams } = s;
    w.u64(*next_id);
    w.len(streams.len());
    for st in streams {
        let StreamState {
            rng,
            batches,
            owed,
            inserted,
            inserted_mass,
            blocked,
            dropped,
        } = st;
        rng.iter().for_each(|&x| w.u64(x));
        w.u64(*batches);
        w.f64(*owed);
        w.u64(*inserted);
        w.f64(*inserted_mass);
        w.u64(*blocked);
        w.f64(*dropped);
    }
}

fn get_insertion(r: &mut Reader) -> R<InsertionState> {
    Ok(InsertionState {
        next_id: r.u64()?,
        streams: r.list("the streams", STREAM_BYTES, |r| {
            Ok(StreamState {
                rng: [r.u64()?, r.u64()?, r.u64()?, r.u64()?],
                batches: r.u64()?,
                owed: r.f64()?,
                inserted: r.u64()?,
                inserted_mass: r.f64()?,
                blocked: r.u64()?,
                dropped: r.f64()?,
            })
        })?,
    })
}

fn get_state(r: &mut Reader) -> R<SimState> {
    let dt = r.f64()?;
    let step = r.u64()?;
    let particles = get_particles(r)?;
    let counters = RunCounters {
        removed: r.u64()?,
        rebuilds: r.u64()?,
        particle_steps: r.u64()?,
        candidate_checks: r.u64()?,
        contact_evals: r.u64()?,
    };
    let instability = if r.bool()? {
        Some(Instability {
            step: r.u64()?,
            ids: r.list("the unstable ids", 8, |r| r.u64())?,
            reason: r.str()?,
        })
    } else {
        None
    };
    let neighbors = if r.bool()? { Some(get_neighbors(r)?) } else { None };
    Ok(SimState {
        dt,
        step,
        particles,
        counters,
        instability,
        neighbors,
        pending_removal: r.list("the pending removals", 8, |r| r.u64())?,
        stale: r.bool()?,
        monitor: Monitor {
            armed: r.bool()?,
            budget: r.f64()?,
            scale: r.f64()?,
            c_pair: r.f64()?,
            c_wall: r.f64()?,
        },
        insertion: get_insertion(r)?,
    })
}

fn put_particles(w: &mut Writer, p: &Particles) {
    let Particles {
        id,
        pos,
        vel,
        omega,
        orient,
        force,
        torque,
        radius,
        mass,
        material,
        shape,
        fixed,
        rigid,
        inertia,
        angmom,
        ext_force,
        ext_torque,
    } = p;
    w.len(p.len());
    // one record per particle; restore checks that every column has the same length
    for i in 0..p.len() {
        w.u64(id[i]);
        for v in [pos[i], vel[i], omega[i]] {
            w.v3(v);
        }
        w.quat(orient[i]);
        for v in [force[i], torque[i]] {
            w.v3(v);
        }
        w.f64(radius[i]);
        w.f64(mass[i]);
        w.u32(material[i]);
        w.u32(shape[i]);
        w.bool(fixed[i]);
        w.bool(rigid[i]);
        for v in [inertia[i], angmom[i], ext_force[i], ext_torque[i]] {
            w.v3(v);
        }
    }
}

fn get_particles(r: &mut Reader) -> R<Particles> {
    let n = r.len("the particles", PARTICLE_BYTES)?;
    let mut p = Particles::default();
    for _ in 0..n {
        p.id.push(r.u64()?);
        p.pos.push(r.v3()?);
        p.vel.push(r.v3()?);
        p.omega.push(r.v3()?);
        p.orient.push(r.quat()?);
        p.force.push(r.v3()?);
        p.torque.push(r.v3()?);
        p.radius.push(r.f64()?);
        p.mass.push(r.f64()?);
        p.material.push(r.u32()?);
        p.shape.push(r.u32()?);
        p.fixed.push(r.bool()?);
        p.rigid.push(r.bool()?);
        p.inertia.push(r.v3()?);
        p.angmom.push(r.v3()?);
        p.ext_force.push(r.v3()?);
        p.ext_torque.push(r.v3()?);
    }
    Ok(p)
}

fn put_neighbors(w: &mut Writer, nb: &NeighborState) {
    let NeighborState {
        x_hold,
        last_sort,
        last_build,
        pairs,
        walls,
        regions,
    } = nb;
    w.len(x_hold.len());
    x_hold.iter().for_each(|&x| w.v3(x));
    w.u64(*last_sort);
    w.u64(*last_build);
    w.len(pairs.len());
    for c in pairs {
        let PairContact {
            ids,
            region,
            history,
            touched,
            active,
            witness,
        } = c;
        for i in ids {
            w.u64(*i);
        }
        w.u32(*region);
        w.history(history);
        w.bool(*touched);
        w.bool(*active);
        w.u32(*witness);
    }
    w.len(walls.len());
    for c in walls {
        let WallContact {
            id,
            wall,
            feature,
            history,
            active,
        } = c;
        w.u64(*id);
        w.u32(*wall);
        w.u32(*feature);
        w.history(history);
        w.bool(*active);
    }
    w.len(regions.len());
    for c in regions {
        let RegionContact {
            wall,
            entry,
            tags,
            history,
        } = c;
        w.bool(*wall);
        w.u32(*entry);
        w.len(tags.len());
        for t in tags {
            w.u32(t[0]);
            w.u32(t[1]);
        }
        w.history(history);
    }
}

fn get_neighbors(r: &mut Reader) -> R<NeighborState> {
    Ok(NeighborState {
        x_hold: r.list("the rebuild positions", 24, |r| r.v3())?,
        last_sort: r.u64()?,
        last_build: r.u64()?,
        pairs: r.list("the pair list", PAIR_BYTES, |r| {
            Ok(PairContact {
                ids: [r.u64()?, r.u64()?],
                region: r.u32()?,
                history: r.history()?,
                touched: r.bool()?,
                active: r.bool()?,
                witness: r.u32()?,
            })
        })?,
        walls: r.list("the wall list", WALL_BYTES, |r| {
            Ok(WallContact {
                id: r.u64()?,
                wall: r.u32()?,
                feature: r.u32()?,
                history: r.history()?,
                active: r.bool()?,
            })
        })?,
        regions: if r.version == VERSION_1 {
            Vec::new()
        } else {
            r.list("the contact regions", REGION_BYTES, |r| {
                Ok(RegionContact {
                    wall: r.bool()?,
                    entry: r.u32()?,
                    tags: r.list("a region's tags", 8, |r| Ok([r.u32()?, r.u32()?]))?,
                    history: r.history()?,
                })
            })?
        },
    })
}

fn put_output(w: &mut Writer, o: &OutputPosition) {
    let OutputPosition {
        snapshots,
        last_snapshot,
        series,
        stats_len,
        stats_last_row,
        trace_len,
        walls_len,
    } = o;
    w.u64(*snapshots);
    w.bool(last_snapshot.is_some());
    if let Some(s) = last_snapshot {
        w.u64(*s);
    }
    w.len(series.len());
    for (t, f, part) in series {
        w.f64(*t);
        w.str(f);
        w.u32(*part);
    }
    w.u64(*stats_len);
    w.str(stats_last_row);
    for len in [trace_len, walls_len] {
        w.bool(len.is_some());
        if let Some(t) = len {
            w.u64(*t);
        }
    }
}

fn get_output(r: &mut Reader) -> R<OutputPosition> {
    Ok(OutputPosition {
        snapshots: r.u64()?,
        last_snapshot: if r.bool()? { Some(r.u64()?) } else { None },
        series: r.list("the VTK series", 20, |r| Ok((r.f64()?, r.str()?, r.u32()?)))?,
        stats_len: r.u64()?,
        stats_last_row: r.str()?,
        trace_len: if r.bool()? { Some(r.u64()?) } else { None },
        walls_len: if r.bool()? { Some(r.u64()?) } else { None },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc64_is_the_xz_check_value() {
        assert_eq!(crc64(b"123456789"), 0x995D_C9BB_DF19_39FA);
    }

    #[test]
    fn file_names_have_nine_digits() {
        assert_eq!(file_name(1200), "step-000001200.ckpt");
    }

    #[test]
    fn scene_difference_names_the_key_and_both_lines() {
        let a = "[simulation]\ndt = 1e-5\ngravity = [\n    0.0,\n    -9.81,\n]\n";
        let b = "[simulation]\ndt = 1e-5\ngravity = [\n    0.0,\n    -1.0,\n]\n";
        assert_eq!(scene_difference(a, a), None);
        let d = scene_difference(a, b).unwrap();
        assert!(
            d.starts_with("simulation.gravity: ") && d.contains("`-9.81,`") && d.contains("`-1.0,`"),
            "{d}"
        );
    }
}
