//! Checks that a run's numbers can still be trusted, made at every neighbour rebuild (one pass
//! over the particles; a second over the lists only when the first finds a suspect):
//!
//! * **Energy.** Contacts store energy elastically or dissipate it (e ≤ 1), gravity is
//!   conservative, so without external loads the mechanical energy of the particles — kinetic
//!   plus potential, −m g·x — cannot exceed what they started with plus the elastic energy
//!   stored in the initial overlaps. A gain beyond [`ENERGY_TOLERANCE`] of the energy scale
//!   (initial kinetic energy plus M g times the initial height range) means the integration is
//!   pumping energy in: the time step is too large for the contacts.
//! * **Contact resolution.** A Hertz contact between spheres lasts
//!   t_c = 2.87 (m*² / (R* E*² v))^(1/5) at approach speed v (docs/sphere-physics.md §11). Below
//!   [`MIN_STEPS_PER_CONTACT`] steps per contact the law is not resolved and rebounds come out
//!   faster than they went in; the fastest approaching listed pair or wall contact is checked.
//!
//! Either check flags the run as unstable (the CLI exits 3).

use super::Simulation;
use crate::particles::Particles;
use crate::{Real, Vec3};

/// Energy gain, as a fraction of the run's energy scale, that counts as instability.
pub const ENERGY_TOLERANCE: Real = 0.05;

/// Fewest time steps a contact must last at the fastest approach speed in the run.
pub const MIN_STEPS_PER_CONTACT: Real = 8.0;

/// What the checks compare with (part of the state, so that a resumed run checks alike).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Monitor {
    /// The energy check is on: no external loads, and a non-zero energy scale.
    pub armed: bool,
    /// Mechanical energy the particles may have at most [J]: initial energy and stored elastic
    /// energy, plus that of particles added, minus that of particles removed.
    pub budget: Real,
    /// Scale of the tolerance [J].
    pub scale: Real,
    /// min over free spheres of 2.87 (m*² / (R* E*²))^(1/5) against another sphere of its kind
    /// and against each wall [s (m/s)^(1/5)]; infinite without spheres.
    pub c_pair: Real,
    /// The same against walls.
    pub c_wall: Real,
}

/// Kinetic plus potential energy (−m g·x) of the free particles among `which`.
pub(super) fn mechanical_energy(p: &Particles, g: Vec3, which: impl IntoIterator<Item = usize>) -> Real {
    let mut e = 0.0;
    for i in which {
        if p.fixed[i] {
            continue;
        }
        let m = p.mass[i];
        let rot = if p.rigid[i] {
            0.5 * p.omega[i].dot(p.angmom[i])
        } else {
            0.5 * 0.4 * m * p.radius[i] * p.radius[i] * p.omega[i].length_squared()
        };
        e += 0.5 * m * p.vel[i].length_squared() + rot - m * g.dot(p.pos[i]);
    }
    e
}

/// Hertz elastic energy (8/15) E* sqrt(R*) δ^(5/2) of a sphere contact of overlap δ.
fn hertz_energy(yeff: Real, reff: Real, delta: Real) -> Real {
    8.0 / 15.0 * yeff * reff.sqrt() * delta.powf(2.5)
}

impl Simulation {
    /// Sets the monitor up from the state after setup (forces evaluated, lists built).
    pub(super) fn arm_monitor(&mut self) {
        let p = &self.particles;
        let g = self.gravity_acc;
        let n = p.len();
        let e0 = mechanical_energy(p, g, 0..n);
        let (mut lo, mut hi, mut mass, mut ke) = (Real::INFINITY, Real::NEG_INFINITY, 0.0, 0.0);
        let (mut c_pair, mut c_wall) = (Real::INFINITY, Real::INFINITY);
        let gdir = if g == Vec3::ZERO { Vec3::ZERO } else { g.normalize() };
        for i in (0..n).filter(|&i| !p.fixed[i]) {
            let h = -gdir.dot(p.pos[i]);
            (lo, hi) = (lo.min(h), hi.max(h));
            mass += p.mass[i];
            ke += 0.5 * p.mass[i] * p.vel[i].length_squared();
            if p.rigid[i] {
                continue;
            }
            let (m, r, mi) = (p.mass[i], p.radius[i], p.material[i] as usize);
            let t = |meff: Real, reff: Real, yeff: Real| 2.87 * (meff * meff / (reff * yeff * yeff)).powf(0.2);
            c_pair = c_pair.min(t(0.5 * m, 0.5 * r, self.pair_params.get(mi, mi).yeff));
            for w in &self.walls {
                c_wall = c_wall.min(t(m, r, self.pair_params.get(mi, w.material() as usize).yeff));
            }
        }
        // the smallest spheres the streams will insert
        for st in &self.streams {
            let mi = st.spec.material as usize;
            for &(si, _) in &st.spec.draw.shapes {
                if !matches!(self.shapes.get(si as usize), Some(crate::shape::Shape::Sphere { .. })) {
                    continue;
                }
                let one = st.spec.draw.only(si);
                let r = crate::insert::smallest_radius(&one, &self.shapes);
                let m = crate::particles::sphere_mass(r, self.materials[mi].density);
                let t = |meff: Real, reff: Real, yeff: Real| 2.87 * (meff * meff / (reff * yeff * yeff)).powf(0.2);
                c_pair = c_pair.min(t(0.5 * m, 0.5 * r, self.pair_params.get(mi, mi).yeff));
                for w in &self.walls {
                    c_wall = c_wall.min(t(m, r, self.pair_params.get(mi, w.material() as usize).yeff));
                }
            }
        }
        let scale = ke + if hi > lo { mass * g.length() * (hi - lo) } else { 0.0 };
        self.monitor = Monitor {
            armed: !self.external && scale > 0.0,
            budget: e0 + self.stored_elastic_energy(),
            scale,
            c_pair,
            c_wall,
        };
    }

    /// The Hertz elastic energy of the sphere contacts in the lists now (mesh contacts count 0).
    fn stored_elastic_energy(&self) -> Real {
        let p = &self.particles;
        let mut e = 0.0;
        for &[i, j] in &self.nb.pairs.pairs {
            let (i, j) = (i as usize, j as usize);
            if p.rigid[i] || p.rigid[j] {
                continue;
            }
            let xj = crate::math::Periodic::image_of(self.periodic.as_ref(), p.pos[i], p.pos[j]);
            let delta = p.radius[i] + p.radius[j] - p.pos[i].distance(xj);
            if delta > 0.0 {
                let reff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
                let yeff = self
                    .pair_params
                    .get(p.material[i] as usize, p.material[j] as usize)
                    .yeff;
                e += hertz_energy(yeff, reff, delta);
            }
        }
        for (&[i, w], &f) in self.nb.walls.entries.iter().zip(&self.nb.walls.feature) {
            let (i, wall) = (i as usize, &self.walls[w as usize]);
            let delta = wall
                .feature_distance(&self.poses[w as usize], f, p.pos[i])
                .map_or(0.0, |(d, _)| p.radius[i] - d);
            if !p.rigid[i] && delta > 0.0 {
                let yeff = self
                    .pair_params
                    .get(p.material[i] as usize, wall.material() as usize)
                    .yeff;
                e += hertz_energy(yeff, p.radius[i], delta);
            }
        }
        e
    }

    /// Both checks, after a rebuild.
    pub(super) fn check_run(&mut self) {
        let p = &self.particles;
        let n = p.len();
        let m = self.monitor;
        if m.armed {
            let e = mechanical_energy(p, self.gravity_acc, 0..n);
            if e > m.budget + ENERGY_TOLERANCE * m.scale {
                let gain = (e - m.budget) / m.scale;
                self.flag(
                    Vec::new(),
                    format!(
                        "the particles' energy grew by {:.0} % of the run's energy scale ({:.3e} J): the time \
                         step is too large for the contacts",
                        100.0 * gain,
                        m.scale
                    ),
                );
                return;
            }
        }
        if m.c_pair.is_infinite() && m.c_wall.is_infinite() {
            return;
        }
        let vmax = (0..n)
            .filter(|&i| !p.fixed[i] && !p.rigid[i])
            .map(|i| p.vel[i].length_squared())
            .fold(0.0, Real::max)
            .sqrt();
        let dt = self.config.dt;
        let t_c = |c: Real, v: Real| if v > 0.0 { c * v.powf(-0.2) } else { Real::INFINITY };
        let need = MIN_STEPS_PER_CONTACT * dt;
        if t_c(m.c_pair, 2.0 * vmax).min(t_c(m.c_wall, vmax)) >= need {
            return;
        }
        // a suspect: the fastest approach among the listed contacts
        let (v_pair, v_wall) = self.fastest_approach();
        let t = t_c(m.c_pair, v_pair).min(t_c(m.c_wall, v_wall));
        if t < need {
            let v = v_pair.max(v_wall);
            self.flag(
                Vec::new(),
                format!(
                    "a contact approaching at {v:.3} m/s lasts about {:.1} steps of dt = {dt:e} s: at least {} are \
                     needed for the contact law to be resolved (rebounds would come out too fast); use dt <= {:.2e} s",
                    t / dt,
                    MIN_STEPS_PER_CONTACT,
                    t / MIN_STEPS_PER_CONTACT
                ),
            );
        }
    }

    /// The fastest normal approach speed among listed sphere pairs and sphere–wall entries.
    fn fastest_approach(&self) -> (Real, Real) {
        let p = &self.particles;
        let mut v_pair: Real = 0.0;
        for &[i, j] in &self.nb.pairs.pairs {
            let (i, j) = (i as usize, j as usize);
            if p.rigid[i] || p.rigid[j] {
                continue;
            }
            let xj = crate::math::Periodic::image_of(self.periodic.as_ref(), p.pos[i], p.pos[j]);
            let n = (xj - p.pos[i]).normalize_or_zero();
            v_pair = v_pair.max((p.vel[i] - p.vel[j]).dot(n));
        }
        let mut v_wall: Real = 0.0;
        for (&[i, w], &f) in self.nb.walls.entries.iter().zip(&self.nb.walls.feature) {
            let i = i as usize;
            if !p.rigid[i] {
                let pose = &self.poses[w as usize];
                if let Some((_, n)) = self.walls[w as usize].feature_distance(pose, f, p.pos[i]) {
                    v_wall = v_wall.max(-(p.vel[i] - pose.velocity_at(p.pos[i])).dot(n));
                }
            }
        }
        (v_pair, v_wall)
    }
}
