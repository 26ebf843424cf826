//! Streams in a running simulation ([`crate::insert`]): added before the first step, run by
//! [`Simulation::advance`] at their fixed insertion steps (before the step from that step on),
//! their state part of [`SimState`](super::SimState).

use super::Simulation;
use crate::insert::{Amount, Stream, StreamSpec, StreamState};
use crate::wall::Pose;
use crate::{Real, Vec3};

/// The insertion part of a simulation's state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InsertionState {
    /// The id the next inserted particle gets (at least one above every id in use).
    pub next_id: u64,
    /// One per stream, in the order added.
    pub streams: Vec<StreamState>,
}

/// What a stream has done so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamReport {
    /// The stream's amount is a mass flow: `requested` and `dropped` are in kg, else particles.
    pub by_mass: bool,
    /// Insertions made.
    pub batches: u64,
    /// Asked for by the insertions made (rate or mass flow times the time they cover).
    pub requested: Real,
    /// Particles inserted.
    pub inserted: u64,
    /// Their mass [kg].
    pub inserted_mass: Real,
    /// Insertions that found the inlet blocked.
    pub blocked: u64,
    /// What those could not insert (particles or kg).
    pub dropped: Real,
}

/// Why a stream was refused: the key below the stream's own, what is wrong, a fix.
pub type StreamError = (String, String, String);

impl Simulation {
    /// Adds a stream (before the first step). Checked: shape and material indices, the
    /// stream's values ([`Stream::new`]); returns its index.
    pub fn add_stream(&mut self, spec: StreamSpec) -> Result<usize, StreamError> {
        let e = |k: &str, m: String| Err((k.to_string(), m, String::new()));
        let Some(mat) = self
            .materials
            .get(spec.material as usize)
            .filter(|m| m.youngs_modulus.is_finite())
        else {
            return e(
                "material",
                format!("material {} does not exist or is rigid", spec.material),
            );
        };
        let density = mat.density;
        if spec.draw.shapes.is_empty() || spec.draw.shapes.iter().any(|s| s.0 as usize >= self.shapes.len()) {
            return e(
                "shape",
                "the stream names no shape, or one the scene does not have".into(),
            );
        }
        let s = Stream::new(spec, self.config.dt, self.config.gravity, &self.shapes, density)?;
        if self.insertion.next_id == 0 {
            self.insertion.next_id = self.particles.id.iter().max().map_or(1, |m| m.saturating_add(1));
        }
        self.insertion.streams.push(s.initial_state());
        self.streams.push(s);
        Ok(self.streams.len() - 1)
    }

    /// The streams, in the order added.
    pub fn streams(&self) -> &[Stream] {
        &self.streams
    }

    /// What each stream has done so far.
    pub fn stream_reports(&self) -> Vec<StreamReport> {
        self.streams
            .iter()
            .zip(&self.insertion.streams)
            .map(|(s, st)| StreamReport {
                by_mass: matches!(s.spec.amount, Amount::MassFlow(_)),
                batches: st.batches,
                requested: s.requested(st.batches),
                inserted: st.inserted,
                inserted_mass: st.inserted_mass,
                blocked: st.blocked,
                dropped: st.dropped,
            })
            .collect()
    }

    /// The step of the next insertion of any stream (at the current step: not made yet).
    pub fn next_insertion(&self) -> Option<u64> {
        self.streams
            .iter()
            .zip(&self.insertion.streams)
            .filter_map(|(s, st)| s.next_step(st.batches))
            .min()
    }

    /// Runs every stream whose insertion is due at the current step, in the order added
    /// ([`advance`](Self::advance) does this before its first step; call it to see the new
    /// particles before they move).
    pub fn insert_due(&mut self) {
        let t = self.time();
        for k in 0..self.streams.len() {
            if self.streams[k].next_step(self.insertion.streams[k].batches) != Some(self.step) {
                continue;
            }
            let walls: Vec<_> = self
                .walls
                .iter()
                .zip(&self.motions)
                .map(|(w, m)| (w, m.map_or(Pose::FIXED, |m| m.pose(t))))
                .collect();
            let s = &self.streams[k];
            let p = &self.particles;
            let reach = p.radius.iter().copied().fold(0.0, Real::max) + s.r_max;
            let b = s.bounds();
            let (lo, hi) = (b.min - Vec3::splat(reach), b.max + Vec3::splat(reach));
            let inside = |x: Vec3| x.cmpge(lo).all() && x.cmple(hi).all();
            let mut near: Vec<(Vec3, Real)> = (0..p.len())
                .filter(|&i| inside(p.pos[i]))
                .map(|i| (p.pos[i], p.radius[i]))
                .collect();
            // with periodic axes, the images of particles across the faces are obstacles too
            if let Some(per) = &self.periodic {
                for i in 0..p.len() {
                    for mask in 1..27u32 {
                        let (mut shift, mut ok) = (Vec3::ZERO, true);
                        for a in 0..3 {
                            let k = (mask / 3u32.pow(a as u32)) % 3;
                            if k != 0 {
                                ok &= per.axes[a];
                                shift[a] = if k == 1 { per.len[a] } else { -per.len[a] };
                            }
                        }
                        let x = p.pos[i] + shift;
                        if ok && inside(x) {
                            near.push((x, p.radius[i]));
                        }
                    }
                }
            }
            let density = self.materials[s.spec.material as usize].density;
            // past every id in use (the API may have added particles with larger ids)
            let mut next =
                p.id.iter()
                    .max()
                    .map_or(1, |m| m.saturating_add(1))
                    .max(self.insertion.next_id);
            let specs = s.insert(
                &mut self.insertion.streams[k],
                &near,
                &walls,
                &self.shapes,
                density,
                &mut next,
            );
            self.insertion.next_id = next;
            // inside the domain by construction (the builder checks the inlet)
            let added = self.add_particles(&specs);
            debug_assert!(added.is_ok(), "{added:?}");
        }
    }
}
