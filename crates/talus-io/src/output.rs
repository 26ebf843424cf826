//! The output directory of a run (interface.md "Output directory"): `summary.json` (status
//! `running` from the start), `scene.toml`, `stats.csv`, `trace.csv`, the `vtk/` series, and at
//! the end `final.csv` and `summary.json` again. The directory is made ready by
//! [`crate::rundir::prepare`]. Rows are sorted by particle id so that files do not depend on
//! storage order. Every write error names the file.

use crate::vtk::{self, DataArray, Polygons, PvdSeries};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use talus_core::math::Aabb;
use talus_core::shape::Shape;
use talus_core::wall::Wall;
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
}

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
        named(
            writeln!(stats, "time,step,particles,removed,contacts,kinetic_energy,max_overlap"),
            &stats_path,
        )?;
        let trace = match trace {
            Some((ids, every)) => {
                let path = dir.join("trace.csv");
                let mut w = create(&path)?;
                named(writeln!(w, "time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz"), &path)?;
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
        };
        if vtk_on {
            let vdir = dir.join("vtk");
            named(std::fs::create_dir_all(&vdir), &vdir)?;
            if !sim.walls().is_empty() {
                out.write_walls(&vdir, sim)?;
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

    fn write_walls(&mut self, vdir: &Path, sim: &Simulation) -> io::Result<()> {
        // planes drawn as squares spanning the domain (or the particles' box)
        let bbox = sim.config().domain.unwrap_or_else(|| {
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
        });
        let centre = 0.5 * (bbox.min + bbox.max);
        let half = 0.5 * (bbox.max - bbox.min).length();
        let mut pts = Vec::new();
        let mut tris = Vec::new();
        let mut ids = Vec::new();
        for (k, w) in sim.walls().iter().enumerate() {
            let Wall::Plane { point, normal, .. } = w;
            let c = centre - *normal * (centre - *point).dot(*normal);
            let (u, v) = normal.any_orthonormal_pair();
            let b = pts.len() as u32;
            for (su, sv) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                pts.push((c + u * (su * half) + v * (sv * half)).to_array());
            }
            tris.push([b, b + 1, b + 2]);
            tris.push([b, b + 2, b + 3]);
            ids.extend([k as i64, k as i64]);
        }
        let name = "walls.vtp".to_string();
        vtk::write_polydata_vtp_file(
            vdir.join(&name),
            &pts,
            Polygons::Triangles(&tris),
            &[DataArray::I64 {
                name: "wall",
                data: &ids,
            }],
        )?;
        self.walls_file = Some(name);
        Ok(())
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
        let row = writeln!(
            self.stats,
            "{:?},{},{},{},{},{:?},{:?}",
            tidy(sim.time()),
            sim.step,
            sim.particles().len(),
            sim.counters().removed,
            st.contacts,
            sim.particles().kinetic_energy(),
            st.max_overlap
        )
        .and_then(|_| self.stats.flush());
        named(row, &stats_path)?;
        self.last_snapshot = Some(sim.step);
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
            if let Some(w) = &self.walls_file {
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
        "particle_steps": sim.counters().particle_steps,
        "neighbor_rebuilds": sim.counters().rebuilds,
        "candidate_checks": sim.counters().candidate_checks,
        "contact_evaluations": sim.counters().contact_evals,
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
