//! The output directory of a run (interface.md "Output directory"): `summary.json` (status
//! `running` from the start), `scene.toml`, `stats.csv`, `trace.csv`, the `vtk/` series, and at
//! the end `final.csv` and `summary.json` again. The directory is made ready by
//! [`crate::rundir::prepare`]. Rows are sorted by particle id so that files do not depend on
//! storage order. Every write error names the file.

use crate::checkpoint::OutputPosition;
use crate::vtk::{self, DataArray, Polygons, PvdSeries};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use talus_core::math::Aabb;
use talus_core::shape::Shape;
use talus_core::wall::{Pose, Wall};
use talus_core::Quat;
use talus_core::{Simulation, Vec3};

/// How a run ended (`summary.json` `status`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// The run has started and not ended (written when the run starts).
    Running,
    /// Every step ran.
    Completed,
    /// Stopped as unstable (exit 3).
    Unstable,
    /// Stopped by SIGINT or SIGTERM at a step boundary (exit 130).
    Interrupted,
    /// Stopped because an output file could not be written (exit 2).
    Failed,
}

/// What `summary.json` reports besides the simulation itself.
#[derive(Clone, Debug)]
pub struct RunInfo {
    /// Wall-clock seconds of the time loop (setup excluded).
    pub wall_seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// How the run ended.
    pub status: RunStatus,
    /// Instability message, if any.
    pub message: Option<String>,
    /// Seconds spent writing output.
    pub output_seconds: f64,
    /// Steps the scene asks for (round(end_time / dt)).
    pub planned_steps: u64,
    /// The checkpoint this run was resumed from (`--resume`), and its step.
    pub resumed_from: Option<(String, u64)>,
    /// The last checkpoint written by this run.
    pub last_checkpoint: Option<String>,
    /// The stream groups' names, in the simulation's stream order.
    pub stream_names: Vec<String>,
}

const STATS_HEADER: &str = "time,step,particles,removed,contacts,kinetic_energy,max_overlap\n";
const TRACE_HEADER: &str = "time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz\n";
const WALLS_HEADER: &str = "time,step,wall,fx,fy,fz,tx,ty,tz,px,py,pz\n";

/// The trace file, its ids, their cached storage indices, and its interval in steps.
type Trace = (BufWriter<File>, Vec<u64>, Vec<Option<usize>>, u64);

/// Writers for one run directory.
pub struct Output {
    dir: PathBuf,
    stats: BufWriter<File>,
    trace: Option<Trace>,
    series: Option<PvdSeries>,
    shape_names: Vec<String>,
    walls_file: Option<String>,
    snapshots: usize,
    last_snapshot: Option<u64>,
    /// The last row of `stats.csv` (for checkpoints).
    last_row: String,
    /// `walls.csv` and the walls' names, in wall order.
    walls_csv: Option<(BufWriter<File>, Vec<String>)>,
}

/// The file of a resumed run at `path`, cut back to `len` bytes and opened for appending.
fn append_at(path: &Path, len: u64) -> io::Result<BufWriter<File>> {
    let f = std::fs::OpenOptions::new().write(true).open(path).and_then(|mut f| {
        use std::io::Seek;
        f.set_len(len)?;
        f.seek(io::SeekFrom::End(0))?;
        Ok(BufWriter::new(f))
    });
    named(f, path)
}

fn create(path: &Path) -> io::Result<BufWriter<File>> {
    named(File::create(path).map(BufWriter::new), path)
}

/// `r` with the path in its error message.
pub fn named<T>(r: io::Result<T>, path: &Path) -> io::Result<T> {
    r.map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

/// Whether `path` exists and is neither a regular file nor a directory (a device such as
/// /dev/stdout or /dev/full, a pipe): such a path is written in place, never renamed over.
pub fn is_special(path: &Path) -> bool {
    std::fs::metadata(path).is_ok_and(|m| !m.is_file() && !m.is_dir())
}

/// Writes `bytes` to `<path>.tmp`, then renames it to `path`, so that a reader never sees a
/// half-written file; errors name `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    if is_special(path) {
        return named(std::fs::write(path, bytes), path);
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    let r = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path));
    if r.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    named(r, path)
}

impl Output {
    /// Creates the files that grow during the run in `dir` (made ready by
    /// [`crate::rundir::prepare`]): first `summary.json` (from `running`, status `running`), then
    /// `scene.toml`, `stats.csv`, `trace.csv` and `vtk/`.
    pub fn create(
        dir: &Path,
        scene_toml: &str,
        sim: &Simulation,
        shape_names: &[String],
        trace: Option<(&[u64], u64)>,
        vtk_on: bool,
        running: &RunInfo,
    ) -> io::Result<Self> {
        named(std::fs::create_dir_all(dir), dir)?;
        write_summary(dir, sim, running)?;
        let scene_path = dir.join("scene.toml");
        named(std::fs::write(&scene_path, scene_toml), &scene_path)?;
        let stats_path = dir.join("stats.csv");
        let mut stats = create(&stats_path)?;
        named(stats.write_all(STATS_HEADER.as_bytes()), &stats_path)?;
        let trace = match trace {
            Some((ids, every)) => {
                let path = dir.join("trace.csv");
                let mut w = create(&path)?;
                named(w.write_all(TRACE_HEADER.as_bytes()), &path)?;
                Some((w, ids.to_vec(), vec![None; ids.len()], every))
            }
            None => None,
        };
        let mut out = Output {
            dir: dir.to_path_buf(),
            stats,
            trace,
            series: None,
            shape_names: shape_names.to_vec(),
            walls_file: None,
            snapshots: 0,
            last_snapshot: None,
            last_row: STATS_HEADER.to_string(),
            walls_csv: None,
        };
        if vtk_on {
            let vdir = dir.join("vtk");
            named(std::fs::create_dir_all(&vdir), &vdir)?;
            if !sim.walls().is_empty() && !walls_move(sim) {
                out.write_walls(&vdir, sim.walls(), walls_box(sim))?;
            }
            out.series = Some(PvdSeries::new(vdir.join("particles.pvd")));
        }
        Ok(out)
    }

    /// The number of snapshots written so far.
    pub fn snapshots(&self) -> usize {
        self.snapshots
    }

    /// The step of the last snapshot, if any.
    pub fn last_snapshot_step(&self) -> Option<u64> {
        self.last_snapshot
    }

    fn write_walls(&mut self, vdir: &Path, walls: &[Wall], bbox: Aabb) -> io::Result<()> {
        let name = "walls.vtp".to_string();
        write_walls_file(&vdir.join(&name), walls, &vec![Pose::FIXED; walls.len()], bbox)?;
        self.walls_file = Some(name);
        Ok(())
    }

    /// Opens `walls.csv` for the walls `names` (in wall order): a new file with its header, or
    /// with `keep_len`, the file of a resumed run cut back to that length and appended to.
    pub fn with_wall_loads(mut self, names: &[String], keep_len: Option<u64>) -> io::Result<Self> {
        if names.is_empty() {
            return Ok(self);
        }
        let path = self.dir.join("walls.csv");
        let w = match keep_len {
            Some(len) => append_at(&path, len)?,
            None => {
                let mut w = create(&path)?;
                named(w.write_all(WALLS_HEADER.as_bytes()), &path)?;
                w
            }
        };
        self.walls_csv = Some((w, names.to_vec()));
        Ok(self)
    }

    /// Id order of the current storage (rows of every file are written by ascending id).
    fn id_order(sim: &Simulation) -> Vec<usize> {
        let mut order: Vec<usize> = (0..sim.particles().len()).collect();
        order.sort_unstable_by_key(|&i| sim.particles().id[i]);
        order
    }

    /// A stats row and, if enabled, a VTK snapshot.
    pub fn snapshot(&mut self, sim: &Simulation) -> io::Result<()> {
        let st = sim.stats();
        let stats_path = self.dir.join("stats.csv");
        self.last_row = format!(
            "{:?},{},{},{},{},{:?},{:?}\n",
            tidy(sim.time()),
            sim.step,
            sim.particles().len(),
            sim.counters().removed,
            st.contacts,
            sim.particles().kinetic_energy(),
            st.max_overlap
        );
        let row = self
            .stats
            .write_all(self.last_row.as_bytes())
            .and_then(|_| self.stats.flush());
        named(row, &stats_path)?;
        self.last_snapshot = Some(sim.step);
        if let Some((w, names)) = &mut self.walls_csv {
            let path = self.dir.join("walls.csv");
            let mut rows = String::new();
            for (k, l) in sim.wall_loads().iter().enumerate() {
                let [f, t, p] = [l.force, l.torque, l.point];
                rows += &format!(
                    "{:?},{},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
                    tidy(sim.time()),
                    sim.step,
                    names.get(k).map_or("", String::as_str),
                    f.x,
                    f.y,
                    f.z,
                    t.x,
                    t.y,
                    t.z,
                    p.x,
                    p.y,
                    p.z
                );
            }
            named(w.write_all(rows.as_bytes()).and_then(|_| w.flush()), &path)?;
        }
        if let Some(series) = &mut self.series {
            let p = &sim.particles();
            let order = Self::id_order(sim);
            let pick3 = |c: &[Vec3]| order.iter().map(|&i| c[i].to_array()).collect::<Vec<_>>();
            let pos = pick3(&p.pos);
            let vel = pick3(&p.vel);
            let omega = pick3(&p.omega);
            let force = pick3(&p.force);
            let id: Vec<u64> = order.iter().map(|&i| p.id[i]).collect();
            let radius: Vec<f64> = order.iter().map(|&i| file_orientation_and_radius(sim, i).1).collect();
            let fixed: Vec<i32> = order.iter().map(|&i| p.fixed[i] as i32).collect();
            let shape: Vec<i32> = order.iter().map(|&i| p.shape[i] as i32).collect();
            let name = format!("particles_{:06}.vtu", self.snapshots);
            vtk::write_points_vtu_file(
                series.dir().join(&name),
                &pos,
                &[
                    DataArray::U64 { name: "id", data: &id },
                    DataArray::F64 {
                        name: "radius",
                        data: &radius,
                    },
                    DataArray::Vec3F64 {
                        name: "velocity",
                        data: &vel,
                    },
                    DataArray::Vec3F64 {
                        name: "omega",
                        data: &omega,
                    },
                    DataArray::Vec3F64 {
                        name: "force",
                        data: &force,
                    },
                    DataArray::I32 {
                        name: "fixed",
                        data: &fixed,
                    },
                    DataArray::I32 {
                        name: "shape",
                        data: &shape,
                    },
                ],
            )?;
            series.push(tidy(sim.time()), name, 0)?;
            if walls_move(sim) {
                let name = format!("walls_{:06}.vtp", self.snapshots);
                let poses: Vec<Pose> = (0..sim.walls().len()).map(|w| sim.wall_pose(w)).collect();
                write_walls_file(&series.dir().join(&name), sim.walls(), &poses, walls_box(sim))?;
                series.push(tidy(sim.time()), name, 1)?;
            } else if let Some(w) = &self.walls_file {
                series.push(tidy(sim.time()), w.clone(), 1)?;
            }
            if sim.particles().rigid.iter().any(|&r| r) {
                let name = format!("bodies_{:06}.vtp", self.snapshots);
                write_bodies(&series.dir().join(&name), sim, &order)?;
                series.push(tidy(sim.time()), name, 2)?;
            }
        }
        self.snapshots += 1;
        Ok(())
    }

    /// Trace rows for the traced particles, if this step is due.
    pub fn trace(&mut self, sim: &Simulation) -> io::Result<()> {
        let Some((w, ids, cache, every)) = &mut self.trace else {
            return Ok(());
        };
        if sim.step % *every != 0 {
            return Ok(());
        }
        let p = &sim.particles();
        let path = self.dir.join("trace.csv");
        for (k, &id) in ids.iter().enumerate() {
            let idx = match cache[k] {
                Some(i) if i < p.len() && p.id[i] == id => Some(i),
                _ => p.index_of(id),
            };
            cache[k] = idx;
            if let Some(i) = idx {
                let (x, v, om, f) = (p.pos[i], p.vel[i], p.omega[i], p.force[i]);
                let row = writeln!(
                    w,
                    "{:?},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                    tidy(sim.time()),
                    id,
                    x.x,
                    x.y,
                    x.z,
                    v.x,
                    v.y,
                    v.z,
                    om.x,
                    om.y,
                    om.z,
                    f.x,
                    f.y,
                    f.z
                );
                named(row, &path)?;
            }
        }
        Ok(())
    }

    /// Flushes `stats.csv` and `trace.csv`, writes `final.csv` and then `summary.json` (each
    /// written whole, then renamed into place).
    pub fn finish(&mut self, sim: &Simulation, info: &RunInfo) -> io::Result<()> {
        if let Some((w, ..)) = &mut self.trace {
            named(w.flush(), &self.dir.join("trace.csv"))?;
        }
        named(self.stats.flush(), &self.dir.join("stats.csv"))?;
        self.write_final(sim)?;
        write_summary(&self.dir, sim, info)
    }

    /// Writes `summary.json` only (e.g. status `failed` after a write error).
    pub fn summary(&self, sim: &Simulation, info: &RunInfo) -> io::Result<()> {
        write_summary(&self.dir, sim, info)
    }

    /// `final.csv`: the current state, by ascending id.
    pub fn write_final(&self, sim: &Simulation) -> io::Result<()> {
        use std::fmt::Write as _;
        let mut f = String::from("id,shape,fixed,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz,radius\n");
        let p = &sim.particles();
        for i in Self::id_order(sim) {
            let (x, v, w) = (p.pos[i], p.vel[i], p.omega[i]);
            let (q, radius) = file_orientation_and_radius(sim, i);
            let _ = writeln!(
                f,
                "{},{},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
                p.id[i],
                self.shape_names.get(p.shape[i] as usize).map_or("?", |s| s.as_str()),
                p.fixed[i] as u8,
                x.x,
                x.y,
                x.z,
                v.x,
                v.y,
                v.z,
                w.x,
                w.y,
                w.z,
                q.w,
                q.x,
                q.y,
                q.z,
                radius
            );
        }
        write_atomic(&self.dir.join("final.csv"), f.as_bytes())
    }
}

/// Whether some wall of `sim` has a prescribed motion (then each snapshot has its own walls
/// file, `walls_NNNNNN.vtp`, instead of one `walls.vtp`).
fn walls_move(sim: &Simulation) -> bool {
    (0..sim.walls().len()).any(|w| sim.wall_motion(w).is_some())
}

/// The walls at `poses` as one surface (`wall` = the wall's index per triangle): planes drawn
/// as squares spanning `bbox`, meshes as they are.
fn write_walls_file(path: &Path, walls: &[Wall], poses: &[Pose], bbox: Aabb) -> io::Result<()> {
    let centre = 0.5 * (bbox.min + bbox.max);
    let half = 0.5 * (bbox.max - bbox.min).length();
    let mut pts = Vec::new();
    let mut tris = Vec::new();
    let mut ids = Vec::new();
    for (k, (w, pose)) in walls.iter().zip(poses).enumerate() {
        let (point, normal) = match w {
            Wall::Plane { point, normal, .. } => (pose.to_world(*point), pose.turn(*normal)),
            Wall::Mesh { mesh, .. } => {
                let b = pts.len() as u32;
                let sm = &mesh.surface;
                pts.extend(sm.nodes.iter().map(|v| pose.to_world(*v).to_array()));
                tris.extend(sm.tris.iter().map(|t| t.map(|i| b + i)));
                ids.extend(std::iter::repeat_n(k as i64, sm.tris.len()));
                continue;
            }
        };
        let c = centre - normal * (centre - point).dot(normal);
        let (u, v) = normal.any_orthonormal_pair();
        let b = pts.len() as u32;
        for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            pts.push((c + u * (su * half) + v * (sv * half)).to_array());
        }
        tris.push([b, b + 1, b + 2]);
        tris.push([b, b + 2, b + 3]);
        ids.extend([k as i64, k as i64]);
    }
    vtk::write_polydata_vtp_file(
        path,
        &pts,
        Polygons::Triangles(&tris),
        &[DataArray::I64 {
            name: "wall",
            data: &ids,
        }],
    )
}

/// The box the walls of `sim` are drawn across in `walls.vtp`: the domain, or the particles'
/// box with a margin (taken from the simulation as built, also for a resumed run).
pub fn walls_box(sim: &Simulation) -> Aabb {
    sim.config().domain.unwrap_or_else(|| {
        let p = &sim.particles().pos;
        let lo = p.iter().fold(Vec3::splat(f64::INFINITY), |a, b| a.min(*b));
        let hi = p.iter().fold(Vec3::splat(f64::NEG_INFINITY), |a, b| a.max(*b));
        if p.is_empty() {
            Aabb {
                min: Vec3::splat(-1.0),
                max: Vec3::splat(1.0),
            }
        } else {
            let pad = (hi - lo).max(Vec3::splat(0.1)) * 0.25;
            Aabb {
                min: lo - pad,
                max: hi + pad,
            }
        }
    })
}

/// `summary.json` for the state `sim` and the run `info`.
fn write_summary(dir: &Path, sim: &Simulation, info: &RunInfo) -> io::Result<()> {
    let steps = sim.step;
    let wall = info.wall_seconds.max(0.0);
    let pps = if wall > 0.0 {
        sim.counters().particle_steps as f64 / wall
    } else {
        0.0
    };
    let t = &sim.timers();
    let summary = serde_json::json!({
        "status": info.status,
        "message": info.message,
        "steps": steps,
        "planned_steps": info.planned_steps,
        "time": tidy(sim.time()),
        "particles": sim.particles().len(),
        "removed": sim.counters().removed,
        "wall_seconds": wall,
        "particle_steps_per_second": pps,
        "threads": info.threads,
        "version": env!("CARGO_PKG_VERSION"),
        "resumed_from": info.resumed_from.as_ref().map(|r| &r.0),
        "resumed_at_step": info.resumed_from.as_ref().map(|r| r.1),
        "last_checkpoint": info.last_checkpoint,
        "particle_steps": sim.counters().particle_steps,
        "neighbor_rebuilds": sim.counters().rebuilds,
        "candidate_checks": sim.counters().candidate_checks,
        "contact_evaluations": sim.counters().contact_evals,
        "streams": crate::build_insert::streams_json(sim, &info.stream_names),
        "stage_seconds": {
            "integrate": t.integrate.as_secs_f64(),
            "neighbor": t.neighbor.as_secs_f64(),
            "forces": t.forces.as_secs_f64(),
            "output": info.output_seconds.max(0.0),
        },
    });
    write_atomic(
        &dir.join("summary.json"),
        (serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n").as_bytes(),
    )
}

/// Orientation of particle `i` in the interface's convention (file frame to world) and the
/// radius reported for it (sphere radius, or the volume-equivalent radius of a mesh).
fn file_orientation_and_radius(sim: &Simulation, i: usize) -> (Quat, f64) {
    let p = &sim.particles();
    match sim.shapes().get(p.shape[i] as usize) {
        Some(Shape::Mesh(m)) if p.rigid[i] => (m.file_orientation(p.orient[i]), m.equivalent_radius()),
        _ => (p.orient[i], p.radius[i]),
    }
}

/// All mesh bodies of a snapshot as one surface, with the particle id of every triangle.
fn write_bodies(path: &Path, sim: &Simulation, order: &[usize]) -> io::Result<()> {
    let p = &sim.particles();
    let mut pts = Vec::new();
    let mut tris = Vec::new();
    let mut ids = Vec::new();
    for &i in order {
        let Some(Shape::Mesh(m)) = sim.shapes().get(p.shape[i] as usize) else {
            continue;
        };
        if !p.rigid[i] {
            continue;
        }
        let base = pts.len() as u32;
        pts.extend(
            m.body_mesh
                .vertices
                .iter()
                .map(|v| (p.pos[i] + p.orient[i] * *v).to_array()),
        );
        for t in &m.body_mesh.triangles {
            tris.push([base + t[0], base + t[1], base + t[2]]);
            ids.push(p.id[i]);
        }
    }
    vtk::write_polydata_vtp_file(
        path,
        &pts,
        Polygons::Triangles(&tris),
        &[DataArray::U64 { name: "id", data: &ids }],
    )
}

/// A time rounded to 15 significant digits, so that step × dt prints as 0.1, not
/// 0.09999999999999999 (the difference is below the last digit that dt itself carries).
fn tidy(t: f64) -> f64 {
    format!("{t:.14e}").parse().unwrap_or(t)
}

impl Output {
    /// Where the files stand now (flushed first), for a checkpoint.
    pub fn position(&mut self) -> io::Result<OutputPosition> {
        let stats_path = self.dir.join("stats.csv");
        named(self.stats.flush(), &stats_path)?;
        let stats_len = named(self.stats.get_ref().metadata(), &stats_path)?.len();
        let trace_len = match &mut self.trace {
            Some((w, ..)) => {
                let path = self.dir.join("trace.csv");
                named(w.flush(), &path)?;
                Some(named(w.get_ref().metadata(), &path)?.len())
            }
            None => None,
        };
        let walls_len = match &mut self.walls_csv {
            Some((w, _)) => {
                let path = self.dir.join("walls.csv");
                named(w.flush(), &path)?;
                Some(named(w.get_ref().metadata(), &path)?.len())
            }
            None => None,
        };
        Ok(OutputPosition {
            snapshots: self.snapshots as u64,
            last_snapshot: self.last_snapshot,
            series: self.series.as_ref().map_or(Vec::new(), |s| s.entries().to_vec()),
            stats_len,
            stats_last_row: self.last_row.clone(),
            trace_len,
            walls_len,
        })
    }

    /// [`create`](Self::create) for a run continued from a checkpoint whose files stood at
    /// `pos`. `keep`: `dir` holds the run up to the checkpoint (checked by
    /// [`check_continuable`]); `stats.csv` and `trace.csv` are cut back to where they stood and
    /// appended to, and the VTK series keeps its entries. Otherwise the files start anew with
    /// their headers and the snapshots go on with the checkpoint's numbering. `sim` is the
    /// restored simulation; `walls.vtp` is drawn across `walls_box` of the simulation as built,
    /// as in the uninterrupted run.
    #[allow(clippy::too_many_arguments)]
    pub fn resume(
        dir: &Path,
        scene_toml: &str,
        sim: &Simulation,
        walls_box: Aabb,
        shape_names: &[String],
        trace: Option<(&[u64], u64)>,
        vtk_on: bool,
        running: &RunInfo,
        pos: &OutputPosition,
        keep: bool,
    ) -> io::Result<Self> {
        let mut out = if keep {
            write_summary(dir, sim, running)?;
            let scene_path = dir.join("scene.toml");
            named(std::fs::write(&scene_path, scene_toml), &scene_path)?;
            let append = |name: &str, len: u64| append_at(&dir.join(name), len);
            let trace = match (trace, pos.trace_len) {
                (Some((ids, every)), Some(len)) => {
                    Some((append("trace.csv", len)?, ids.to_vec(), vec![None; ids.len()], every))
                }
                _ => None,
            };
            let mut out = Output {
                dir: dir.to_path_buf(),
                stats: append("stats.csv", pos.stats_len)?,
                trace,
                series: None,
                shape_names: shape_names.to_vec(),
                walls_file: None,
                snapshots: 0,
                last_snapshot: None,
                last_row: pos.stats_last_row.clone(),
                walls_csv: None,
            };
            if vtk_on {
                let vdir = dir.join("vtk");
                if !sim.walls().is_empty() && !walls_move(sim) {
                    out.write_walls(&vdir, sim.walls(), walls_box)?;
                }
                let series = PvdSeries::with_entries(vdir.join("particles.pvd"), pos.series.clone());
                series.write()?;
                out.series = Some(series);
            }
            out
        } else {
            let mut out = Self::create(dir, scene_toml, sim, shape_names, trace, false, running)?;
            if vtk_on {
                let vdir = dir.join("vtk");
                named(std::fs::create_dir_all(&vdir), &vdir)?;
                if !sim.walls().is_empty() && !walls_move(sim) {
                    out.write_walls(&vdir, sim.walls(), walls_box)?;
                }
                out.series = Some(PvdSeries::new(vdir.join("particles.pvd")));
            }
            out
        };
        out.snapshots = pos.snapshots as usize;
        out.last_snapshot = pos.last_snapshot;
        Ok(out)
    }
}

/// Whether `dir` holds the files of a run as they stood at a checkpoint's `pos` (a longer
/// `stats.csv` and `trace.csv` are fine: they are cut back); the reason when not.
pub fn check_continuable(dir: &Path, pos: &OutputPosition, vtk_on: bool) -> Result<(), String> {
    let stats = std::fs::read(dir.join("stats.csv")).map_err(|e| format!("cannot read stats.csv: {e}"))?;
    let (len, row) = (pos.stats_len as usize, pos.stats_last_row.as_bytes());
    if stats.len() < len {
        return Err(format!(
            "stats.csv holds {} bytes, fewer than the {len} it held at the checkpoint",
            stats.len()
        ));
    }
    if len < row.len() || &stats[len - row.len()..len] != row {
        return Err("stats.csv is not the one the checkpoint was written beside (its rows differ)".into());
    }
    for (name, len) in [("trace.csv", pos.trace_len), ("walls.csv", pos.walls_len)] {
        let Some(t) = len else { continue };
        let have = std::fs::metadata(dir.join(name)).map_or(0, |m| m.len());
        if have < t {
            return Err(format!(
                "{name} holds {have} bytes, fewer than the {t} it held at the checkpoint"
            ));
        }
    }
    if vtk_on {
        if let Some((_, f, _)) = pos.series.iter().find(|(_, f, _)| !dir.join("vtk").join(f).is_file()) {
            return Err(format!("vtk/{f}, written before the checkpoint, is missing"));
        }
    }
    Ok(())
}
