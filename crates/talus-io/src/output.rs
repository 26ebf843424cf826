//! The output directory of a run (interface.md "Output directory"): `scene.toml`, `stats.csv`,
//! `trace.csv`, the `vtk/` series, and at the end `final.csv` and `summary.json`.
//! Rows are sorted by particle id so that files do not depend on storage order.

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
    /// Every step ran.
    Completed,
    /// Stopped as unstable (exit 3).
    Unstable,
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
}

fn create(path: &Path) -> io::Result<BufWriter<File>> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))
}

impl Output {
    /// Creates the directory and the files that grow during the run; writes `scene.toml`.
    pub fn create(
        dir: &Path,
        scene_toml: &str,
        sim: &Simulation,
        shape_names: &[String],
        trace: Option<(&[u64], u64)>,
        vtk_on: bool,
    ) -> io::Result<Self> {
        std::fs::create_dir_all(dir).map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", dir.display())))?;
        std::fs::write(dir.join("scene.toml"), scene_toml)?;
        let mut stats = create(&dir.join("stats.csv"))?;
        writeln!(stats, "time,step,particles,removed,contacts,kinetic_energy,max_overlap")?;
        let trace = match trace {
            Some((ids, every)) => {
                let mut w = create(&dir.join("trace.csv"))?;
                writeln!(w, "time,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz")?;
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
        };
        if vtk_on {
            let vdir = dir.join("vtk");
            std::fs::create_dir_all(&vdir)?;
            if !sim.walls().is_empty() {
                out.write_walls(&vdir, sim)?;
            }
            out.series = Some(PvdSeries::new(vdir.join("particles.pvd")));
        }
        Ok(out)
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
        writeln!(
            self.stats,
            "{:?},{},{},{},{},{:?},{:?}",
            tidy(sim.time()),
            sim.step,
            sim.particles().len(),
            sim.counters().removed,
            st.contacts,
            sim.particles().kinetic_energy(),
            st.max_overlap
        )?;
        self.stats.flush()?;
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
        for (k, &id) in ids.iter().enumerate() {
            let idx = match cache[k] {
                Some(i) if i < p.len() && p.id[i] == id => Some(i),
                _ => p.index_of(id),
            };
            cache[k] = idx;
            if let Some(i) = idx {
                let (x, v, om, f) = (p.pos[i], p.vel[i], p.omega[i], p.force[i]);
                writeln!(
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
                )?;
            }
        }
        Ok(())
    }

    /// `final.csv` and `summary.json`; flushes everything.
    pub fn finish(&mut self, sim: &Simulation, info: &RunInfo) -> io::Result<()> {
        if let Some((w, ..)) = &mut self.trace {
            w.flush()?;
        }
        self.stats.flush()?;
        let mut f = create(&self.dir.join("final.csv"))?;
        writeln!(f, "id,shape,fixed,x,y,z,vx,vy,vz,wx,wy,wz,qw,qx,qy,qz,radius")?;
        let p = &sim.particles();
        for i in Self::id_order(sim) {
            let (x, v, w) = (p.pos[i], p.vel[i], p.omega[i]);
            let (q, radius) = file_orientation_and_radius(sim, i);
            writeln!(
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
            )?;
        }
        f.flush()?;
        let steps = sim.step;
        let pps = if info.wall_seconds > 0.0 {
            sim.counters().particle_steps as f64 / info.wall_seconds
        } else {
            0.0
        };
        let t = &sim.timers();
        let summary = serde_json::json!({
            "status": info.status,
            "message": info.message,
            "steps": steps,
            "time": tidy(sim.time()),
            "particles": sim.particles().len(),
            "removed": sim.counters().removed,
            "wall_seconds": info.wall_seconds,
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
                "output": info.output_seconds,
            },
        });
        std::fs::write(
            self.dir.join("summary.json"),
            serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n",
        )
    }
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
