//! Continuous insertion (`kind = "stream"`): particles enter through an inlet — a planar face
//! (rectangle or disc) or a box — at a number rate or a mass flow, with an initial velocity,
//! between a start and a stop time, never overlapping a particle or a wall.
//!
//! Insertions happen at fixed steps: the first at round(start / dt), then every `k` steps
//! (k = round(every / dt), at least 1), so the particles a run gets do not depend on how
//! [`Simulation::advance`](crate::Simulation::advance) is batched, on the output interval or on
//! the thread count. Each insertion adds what the stream owes (rate · k dt particles, or
//! mass_flow · k dt kg, plus what the last one left over) one particle at a time: a shape and
//! size drawn from the stream's [`Draw`], a centre drawn uniformly in the inlet's volume (whole
//! spheres inside: bounding spheres for mesh shapes) until it is clear of every particle and
//! wall, at most [`TRIES`] times. A particle that finds no room ends the insertion: the inlet is
//! blocked, and what was still owed is dropped and counted (the stream never makes up for it
//! later, so the flow never exceeds the one asked for). The stream keeps its own generator; its
//! state, the insertions made, what is owed and the counts are part of the simulation state
//! ([`StreamState`]), so a run resumed from a checkpoint inserts the same particles.
//!
//! A face inlet's volume is the slab that the face sweeps along its normal (the direction the
//! particles enter in) over one insertion interval at the stream's normal speed, and at least
//! one largest diameter deep: what one insertion puts there has left it by the next at the
//! initial speed (LIGGGHTS's `fix insert/stream` extrudes its face the same way).

use crate::dist::Draw;
use crate::math::Aabb;
use crate::rng::Rng;
use crate::shape::Shape;
use crate::simulation::ParticleSpec;
use crate::wall::{Pose, Wall};
use crate::{Quat, Real, Vec3};

/// Random centres tried for one particle before the inlet counts as blocked.
pub const TRIES: u32 = 200;
/// The largest solid fraction one insertion may ask of the inlet's volume (random sequential
/// addition jams near 0.38 and the inlet may still hold particles of the last insertion).
pub const MAX_INLET_FRACTION: Real = 0.3;

/// Where particles enter.
#[derive(Clone, Debug, PartialEq)]
pub enum Inlet {
    /// A rectangle with centre `center`, unit `normal` (the direction particles enter in),
    /// side lengths `size`, the first along `along` (projected into the face).
    Rectangle {
        /// Centre of the face.
        center: Vec3,
        /// Direction of entry (any length but zero).
        normal: Vec3,
        /// Side lengths [m].
        size: [Real; 2],
        /// Direction of the first side (any vector not along the normal).
        along: Vec3,
    },
    /// A disc.
    Disc {
        /// Centre of the face.
        center: Vec3,
        /// Direction of entry (any length but zero).
        normal: Vec3,
        /// Radius [m].
        radius: Real,
    },
    /// An axis-aligned box filled at each insertion.
    Box {
        /// Lower corner.
        min: Vec3,
        /// Upper corner.
        max: Vec3,
    },
}

/// How much a stream inserts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Amount {
    /// Particles per second.
    Rate(Real),
    /// Kilograms per second.
    MassFlow(Real),
}

/// A stream as given.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamSpec {
    /// Where particles enter.
    pub inlet: Inlet,
    /// Rate or mass flow.
    pub amount: Amount,
    /// Shapes and sizes of the new particles.
    pub draw: Draw,
    /// Material index.
    pub material: u32,
    /// Initial velocity [m/s].
    pub velocity: Vec3,
    /// Time of the first insertion [s].
    pub start: Real,
    /// No insertion at or after this time [s] (infinite: never stops).
    pub stop: Real,
    /// Time between insertions [s]; `None`: the time the stream takes to move one largest
    /// diameter at its speed (normal speed for a face), or to fall one from rest when the
    /// speed is 0.
    pub every: Option<Real>,
    /// Generator seed.
    pub seed: u64,
    /// Mesh shapes: uniformly random orientations.
    pub random_orientation: bool,
}

/// A stream's dynamic state (saved in checkpoints).
#[derive(Clone, Debug, PartialEq)]
pub struct StreamState {
    /// The stream's generator.
    pub rng: [u64; 4],
    /// Insertions made so far (the next is at step first + batches · k).
    pub batches: u64,
    /// Owed to the next insertion, in particles or kg (negative: the last particle overshot).
    pub owed: Real,
    /// Particles inserted.
    pub inserted: u64,
    /// Their mass [kg].
    pub inserted_mass: Real,
    /// Insertions that found the inlet blocked.
    pub blocked: u64,
    /// What those dropped, in particles or kg.
    pub dropped: Real,
}

/// A stream prepared for a simulation: its spec, its steps, its inlet geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct Stream {
    /// As given.
    pub spec: StreamSpec,
    /// Step of the first insertion.
    pub first_step: u64,
    /// Steps between insertions.
    pub every_steps: u64,
    /// No insertion at or after this step.
    pub stop_step: u64,
    /// Particles or kg per insertion.
    pub per_batch: Real,
    geom: Geom,
    /// Largest placement radius of the particles it makes.
    pub r_max: Real,
}

/// The inlet volume in its own frame: centre, unit axes, half extents along them.
#[derive(Clone, Debug, PartialEq)]
struct Geom {
    origin: Vec3,
    axes: [Vec3; 3],
    half: Vec3,
    disc: bool,
}

/// The placement radius (bounding radius for a mesh) and mass of a particle of shape `s` with
/// sphere diameter `d` (`None`: the shape's own) and density `rho`.
pub fn size_and_mass(s: &Shape, d: Option<Real>, rho: Real) -> (Real, Real) {
    match s {
        Shape::Sphere { radius } => {
            let r = d.map_or(*radius, |d| 0.5 * d);
            (r, crate::particles::sphere_mass(r, rho))
        }
        Shape::Mesh(m) => (m.bounding_radius, rho * m.volume),
    }
}

/// The largest placement radius a particle of `draw` can have.
pub fn largest_radius(draw: &Draw, shapes: &[Shape]) -> Real {
    extreme_radius(draw, shapes, true)
}

/// The smallest volume-equivalent radius a particle of `draw` can have (spheres: the smallest
/// diameter's half).
pub fn smallest_radius(draw: &Draw, shapes: &[Shape]) -> Real {
    extreme_radius(draw, shapes, false)
}

fn extreme_radius(draw: &Draw, shapes: &[Shape], largest: bool) -> Real {
    let b = draw.diameter.as_ref().map(|s| s.dist.bounds());
    let (lo, hi) = draw.scale_bounds();
    let f = if largest { hi } else { lo };
    let radii = draw.shapes.iter().filter(|s| s.1 > 0.0).filter_map(|&(si, _)| {
        Some(match shapes.get(si as usize)? {
            Shape::Sphere { radius } => f * b.map_or(*radius, |b| 0.5 * if largest { b.1 } else { b.0 }),
            Shape::Mesh(m) if largest => f * m.bounding_radius,
            Shape::Mesh(m) => f * m.equivalent_radius(),
        })
    });
    if largest {
        radii.fold(0.0, Real::max)
    } else {
        radii.fold(Real::INFINITY, Real::min)
    }
}

impl Stream {
    /// Prepares `spec` for time step `dt` and gravity `g`; the error names the key at fault
    /// (`inlet`, `rate`, `every`, ...), what is wrong and a fix. `shapes` and `densities` are
    /// the scene's (indices checked by the caller).
    pub fn new(
        spec: StreamSpec,
        dt: Real,
        g: Vec3,
        shapes: &[Shape],
        density: Real,
    ) -> Result<Stream, (String, String, String)> {
        let bad = |k: &str, m: String, h: &str| Err((k.to_string(), m, h.to_string()));
        let (r_max, vol, mass) = draw_sizes(&spec.draw, shapes, density)?;
        let v = spec.velocity;
        if !v.is_finite() {
            return bad(
                "velocity",
                format!("velocity {v} must be finite"),
                "give three finite numbers [m/s]",
            );
        }
        if !(spec.start.is_finite() && spec.start >= 0.0 && !spec.stop.is_nan()) {
            return bad(
                "start",
                format!("start {} must be finite and >= 0", spec.start),
                "e.g. start = 0.0 (s)",
            );
        }
        if spec.stop <= spec.start {
            return bad(
                "stop",
                format!("stop {} must be after start {}", spec.stop, spec.start),
                "give a later stop, or leave it out",
            );
        }
        let geom = geom(&spec.inlet)?;
        let speed = match spec.inlet {
            Inlet::Box { .. } => v.length(),
            _ => v.dot(geom.axes[2]),
        };
        let t = interval(spec.every, speed, r_max, g)?;
        let k = ((t / dt).round() as u64).max(1);
        let period = k as Real * dt;
        // the key that gives the amount
        let key = if matches!(spec.amount, Amount::Rate(_)) {
            "rate"
        } else {
            "mass_flow"
        };
        let per_batch = match spec.amount {
            Amount::Rate(r) | Amount::MassFlow(r) if !(r > 0.0 && r.is_finite()) => {
                return bad(
                    key,
                    format!("{key} = {r} must be positive"),
                    "give particles per second (rate) or kg/s (mass_flow)",
                );
            }
            Amount::Rate(r) => r * period,
            Amount::MassFlow(q) => q * period,
        };
        let mut geom = geom;
        if !matches!(spec.inlet, Inlet::Box { .. }) {
            // the slab swept in one interval, at least one largest diameter deep
            geom.half.z = 0.5 * (2.0 * r_max).max(speed.max(0.0) * period);
            geom.origin += geom.axes[2] * geom.half.z;
        }
        let lateral = if geom.disc {
            geom.half.x
        } else {
            geom.half.x.min(geom.half.y)
        };
        if lateral < r_max || geom.half.z < r_max * (1.0 - 1e-12) {
            return bad(
                "inlet",
                format!(
                    "the inlet is smaller than one particle (largest diameter {:e} m)",
                    2.0 * r_max
                ),
                "enlarge the inlet",
            );
        }
        let count = match spec.amount {
            Amount::Rate(_) => per_batch,
            Amount::MassFlow(_) => per_batch / mass,
        };
        let inlet_vol =
            8.0 * geom.half.x * geom.half.y * geom.half.z * if geom.disc { std::f64::consts::PI / 4.0 } else { 1.0 };
        let frac = count * vol / inlet_vol;
        if frac > MAX_INLET_FRACTION {
            return bad(
                key,
                format!(
                    "each insertion ({count:.1} particles every {period:e} s) would fill {frac:.2} of the inlet's volume \
                     {inlet_vol:.3e} m3; random placement needs at most {MAX_INLET_FRACTION}"
                ),
                "lower the rate, enlarge the inlet, or give the particles a faster velocity along the inlet normal",
            );
        }
        let first_step = (spec.start / dt).round() as u64;
        let stop_step = if spec.stop.is_finite() {
            (spec.stop / dt).round() as u64
        } else {
            u64::MAX
        };
        Ok(Stream {
            spec,
            first_step,
            every_steps: k,
            stop_step,
            per_batch,
            geom,
            r_max,
        })
    }

    /// The state at the start of a run.
    pub fn initial_state(&self) -> StreamState {
        StreamState {
            rng: Rng::new(self.spec.seed).state(),
            batches: 0,
            owed: 0.0,
            inserted: 0,
            inserted_mass: 0.0,
            blocked: 0,
            dropped: 0.0,
        }
    }

    /// The step of the next insertion after `batches` of them, if the stream still runs then.
    pub fn next_step(&self, batches: u64) -> Option<u64> {
        let s = batches.checked_mul(self.every_steps)?.checked_add(self.first_step)?;
        (s < self.stop_step).then_some(s)
    }

    /// What has been asked for after `batches` insertions (particles or kg).
    pub fn requested(&self, batches: u64) -> Real {
        batches as Real * self.per_batch
    }

    /// The box that holds the inlet's volume.
    pub fn bounds(&self) -> Aabb {
        let g = &self.geom;
        let ext = g.axes[0].abs() * g.half.x + g.axes[1].abs() * g.half.y + g.axes[2].abs() * g.half.z;
        Aabb {
            min: g.origin - ext,
            max: g.origin + ext,
        }
    }

    /// A centre for a sphere of radius `r` inside the inlet's volume, uniformly.
    fn sample(&self, rng: &mut Rng, r: Real) -> Vec3 {
        let g = &self.geom;
        let (a, b) = if g.disc {
            let rr = (g.half.x - r).max(0.0) * rng.uniform().sqrt();
            let th = std::f64::consts::TAU * rng.uniform();
            (rr * th.cos(), rr * th.sin())
        } else {
            let (hx, hy) = ((g.half.x - r).max(0.0), (g.half.y - r).max(0.0));
            (hx * (2.0 * rng.uniform() - 1.0), hy * (2.0 * rng.uniform() - 1.0))
        };
        let hz = (g.half.z - r).max(0.0);
        let c = hz * (2.0 * rng.uniform() - 1.0);
        g.origin + g.axes[0] * a + g.axes[1] * b + g.axes[2] * c
    }

    /// One insertion: adds what is owed to `st`, then draws particles until it is paid or the
    /// inlet is blocked. `obstacles` are the particles near the inlet (centre, placement
    /// radius), `walls` the walls at their poses now; ids from `next_id` on.
    pub(crate) fn insert(
        &self,
        st: &mut StreamState,
        obstacles: &[(Vec3, Real)],
        walls: &[(&Wall, Pose)],
        shapes: &[Shape],
        density: Real,
        next_id: &mut u64,
    ) -> Vec<ParticleSpec> {
        let mut rng = Rng::from_state(st.rng).unwrap_or_else(|| Rng::new(self.spec.seed));
        st.batches += 1;
        st.owed += self.per_batch;
        let mut grid = Grid::new(2.0 * obstacles.iter().map(|o| o.1).fold(self.r_max, Real::max));
        for &(c, r) in obstacles {
            grid.add(c, r);
        }
        let mut out = Vec::new();
        while st.owed > 0.0 {
            let (shape, d) = self.spec.draw.sample(&mut rng);
            let sh = &shapes[shape as usize];
            let (r, m) = size_and_mass(sh, d, density);
            let orient = match sh {
                Shape::Mesh(_) if self.spec.random_orientation => crate::builder::random_quat(&mut rng),
                _ => Quat::IDENTITY,
            };
            let clear = |c: Vec3| {
                walls
                    .iter()
                    .all(|(w, pose)| w.signed_distance(pose.to_reference(c)) >= r)
                    && grid.clear(c, r)
            };
            let found = (0..TRIES).map(|_| self.sample(&mut rng, r)).find(|&c| clear(c));
            let (Some(c), Some(id)) = (found, Some(*next_id).filter(|&i| i < u64::MAX)) else {
                st.blocked += 1;
                st.dropped += st.owed;
                st.owed = 0.0;
                break;
            };
            *next_id += 1;
            grid.add(c, r);
            st.owed -= match self.spec.amount {
                Amount::Rate(_) => 1.0,
                Amount::MassFlow(_) => m,
            };
            st.inserted += 1;
            st.inserted_mass += m;
            out.push(ParticleSpec {
                orient,
                vel: self.spec.velocity,
                radius: d.map(|d| 0.5 * d),
                ..ParticleSpec::new(id, shape, self.spec.material, c)
            });
        }
        st.rng = rng.state();
        out
    }
}

/// The largest placement radius, the mean volume and the mean mass of the particles `draw`
/// makes (weighted by number).
fn draw_sizes(draw: &Draw, shapes: &[Shape], density: Real) -> Result<(Real, Real, Real), (String, String, String)> {
    let bad = |m: String, h: &str| Err(("shape".to_string(), m, h.to_string()));
    let (mut r_max, mut vol, mut wsum) = (0.0 as Real, 0.0, 0.0);
    // the draws' estimates, once: the mean of d³ over the diameters and of s³ over the scale
    // factors (1 without a scale)
    let hi = draw.diameter.as_ref().map(|s| s.dist.bounds().1);
    let d3 = draw.diameter.as_ref().map(|s| s.mean_cube());
    let s3 = draw.scale.as_ref().map_or(1.0, |s| s.sizes.mean_cube());
    for &(si, w) in &draw.shapes {
        let Some(sh) = shapes.get(si as usize) else {
            return bad(
                format!("there is no shape {si}"),
                "give the index of a shape of the scene",
            );
        };
        r_max = r_max.max(draw.scale_bounds().1 * size_and_mass(sh, hi, density).0);
        let v = s3
            * match (sh, d3) {
                (Shape::Sphere { .. }, Some(d3)) => std::f64::consts::PI / 6.0 * d3,
                (Shape::Sphere { radius }, None) => 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3),
                (Shape::Mesh(m), _) => m.volume,
            };
        vol += w * v;
        wsum += w;
    }
    if !(r_max > 0.0 && r_max.is_finite() && wsum > 0.0) {
        return bad("the stream's shapes have no usable size".into(), "check the shapes");
    }
    Ok((r_max, vol / wsum, density * vol / wsum))
}

/// Seconds between insertions: `every`, or the time to move one largest diameter at `speed`,
/// or to fall one from rest under `g`.
fn interval(every: Option<Real>, speed: Real, r_max: Real, g: Vec3) -> Result<Real, (String, String, String)> {
    let bad = |m: String, h: &str| Err(("every".to_string(), m, h.to_string()));
    match every {
        Some(t) if t > 0.0 && t.is_finite() => Ok(t),
        Some(t) => bad(
            format!("every = {t} must be positive"),
            "give the time between insertions in s, or leave it out",
        ),
        None if speed > 0.0 => Ok(2.0 * r_max / speed),
        // h = g t² / 2 for h one diameter
        None if g.length() > 0.0 => Ok((4.0 * r_max / g.length()).sqrt()),
        None => bad(
            "the stream neither moves nor falls: no insertion interval follows from its speed".into(),
            "give a velocity, gravity, or every = T (s between insertions)",
        ),
    }
}

/// The inlet's frame and half extents (for a face: the face itself; its depth is set later).
fn geom(inlet: &Inlet) -> Result<Geom, (String, String, String)> {
    let bad = |m: &str, h: &str| Err(("inlet".to_string(), m.to_string(), h.to_string()));
    let unit = |n: Vec3| (n.is_finite() && n.length() > 0.0).then(|| n.normalize());
    match *inlet {
        Inlet::Box { min, max } => {
            if !(min.is_finite() && max.is_finite() && min.cmplt(max).all()) {
                return bad(
                    "the box needs min below max on every axis (a volume above zero)",
                    "give finite min and max corners",
                );
            }
            Ok(Geom {
                origin: 0.5 * (min + max),
                axes: [Vec3::X, Vec3::Y, Vec3::Z],
                half: 0.5 * (max - min),
                disc: false,
            })
        }
        Inlet::Rectangle {
            center,
            normal,
            size,
            along,
        } => {
            let Some(n) = unit(normal) else {
                return bad(
                    "the rectangle's normal must be finite and non-zero",
                    "e.g. normal = [0.0, -1.0, 0.0] (the direction particles enter in)",
                );
            };
            let u = unit(along.reject_from_normalized(n));
            let (Some(u), true) = (u, center.is_finite()) else {
                return bad(
                    "the rectangle's `along` must not be parallel to its normal",
                    "give along = a direction in the face, e.g. [1.0, 0.0, 0.0]",
                );
            };
            if !(size[0] > 0.0 && size[1] > 0.0 && size[0].is_finite() && size[1].is_finite()) {
                return bad(
                    "the rectangle has zero area: both sizes must be positive",
                    "e.g. size = [0.1, 0.05] (m)",
                );
            }
            Ok(Geom {
                origin: center,
                axes: [u, n.cross(u), n],
                half: Vec3::new(0.5 * size[0], 0.5 * size[1], 0.0),
                disc: false,
            })
        }
        Inlet::Disc { center, normal, radius } => {
            let Some(n) = unit(normal) else {
                return bad(
                    "the disc's normal must be finite and non-zero",
                    "e.g. normal = [0.0, -1.0, 0.0] (the direction particles enter in)",
                );
            };
            if !(radius > 0.0 && radius.is_finite() && center.is_finite()) {
                return bad(
                    "the disc has zero area: its radius must be positive",
                    "e.g. radius = 0.05 (m)",
                );
            }
            let (u, v) = n.any_orthonormal_pair();
            Ok(Geom {
                origin: center,
                axes: [u, v, n],
                half: Vec3::new(radius, radius, 0.0),
                disc: true,
            })
        }
    }
}

/// Spheres by cell (hashing), for the overlap test of new particles.
struct Grid {
    cell: Real,
    map: crate::neighbor::IntMap<(i64, i64, i64), Vec<(Vec3, Real)>>,
}

impl Grid {
    fn new(cell: Real) -> Self {
        Grid {
            cell,
            map: Default::default(),
        }
    }
    fn key(&self, p: Vec3) -> (i64, i64, i64) {
        let c = (p / self.cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    }
    fn add(&mut self, c: Vec3, r: Real) {
        let k = self.key(c);
        self.map.entry(k).or_default().push((c, r));
    }
    /// No sphere overlaps a sphere of radius `r` at `c` (cells are at least two largest radii).
    fn clear(&self, c: Vec3, r: Real) -> bool {
        let (kx, ky, kz) = self.key(c);
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(list) = self.map.get(&(kx + dx, ky + dy, kz + dz)) {
                        if list.iter().any(|&(q, rq)| c.distance_squared(q) < (r + rq) * (r + rq)) {
                            return false;
                        }
                    }
                }
            }
        }
        true
    }
}
