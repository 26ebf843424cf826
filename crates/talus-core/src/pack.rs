//! Random non-overlapping placement of equal spheres in a region (`kind = "pack"`), with a
//! seeded generator: the same seed gives the same positions on every machine.
//!
//! Centres are drawn uniformly in the region shrunk by the radius (whole spheres inside, like
//! LIGGGHTS `insert/pack ... all_in yes`) and rejected when they overlap an existing sphere,
//! an earlier placed one, or a wall.

use crate::neighbor::IntMap;
use crate::rng::Rng;
use crate::wall::Wall;
use crate::{Real, Vec3};

/// Where to place.
#[derive(Clone, Debug, PartialEq)]
pub enum Region {
    /// An axis-aligned box.
    Box {
        /// Lower corner.
        min: Vec3,
        /// Upper corner.
        max: Vec3,
    },
    /// A solid cylinder from `base` along `axis` (any length; normalised here).
    Cylinder {
        /// Centre of the base disc.
        base: Vec3,
        /// Axis direction.
        axis: Vec3,
        /// Radius.
        radius: Real,
        /// Height along the axis.
        height: Real,
    },
}

impl Region {
    /// Volume of the region.
    pub fn volume(&self) -> Real {
        match self {
            Region::Box { min, max } => {
                let e = (*max - *min).max(Vec3::ZERO);
                e.x * e.y * e.z
            }
            Region::Cylinder { radius, height, .. } => std::f64::consts::PI * radius * radius * height,
        }
    }
}

/// The largest solid fraction a pack may ask for; random sequential addition jams near 0.38,
/// so a request above this is refused up front.
pub const MAX_PACK_FRACTION: Real = 0.5;

/// Placement failed: the region is too small or too full.
#[derive(Clone, Debug, PartialEq)]
pub struct PackError {
    /// How many were placed before giving up.
    pub placed: usize,
    /// How many were asked for.
    pub requested: usize,
    /// Why.
    pub reason: String,
}

/// Places `count` spheres of `radius`. `existing` are spheres already in the scene
/// (centre, radius); `walls` must not be crossed.
pub fn pack(
    region: &Region,
    count: usize,
    radius: Real,
    seed: u64,
    existing: &[(Vec3, Real)],
    walls: &[Wall],
) -> Result<Vec<Vec3>, PackError> {
    let volume = count as Real * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
    place(region, count, &|_| radius, radius, volume, seed, existing, walls)
}

/// Places spheres of the radii `radii`, in that order (a size distribution's draws), with the
/// rules of [`pack`]; one radius for all gives [`pack`]'s positions.
pub fn pack_sized(
    region: &Region,
    radii: &[Real],
    seed: u64,
    existing: &[(Vec3, Real)],
    walls: &[Wall],
) -> Result<Vec<Vec3>, PackError> {
    let rmax = radii.iter().copied().fold(0.0, Real::max);
    let volume = radii.iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)).sum();
    place(region, radii.len(), &|k| radii[k], rmax, volume, seed, existing, walls)
}

/// Random sequential addition of `count` spheres, the k-th of radius `radius_of(k)` (at most
/// `rmax`; `volume` in all).
#[allow(clippy::too_many_arguments)]
fn place(
    region: &Region,
    count: usize,
    radius_of: &dyn Fn(usize) -> Real,
    rmax_new: Real,
    volume_asked: Real,
    seed: u64,
    existing: &[(Vec3, Real)],
    walls: &[Wall],
) -> Result<Vec<Vec3>, PackError> {
    let fail = |placed, reason: String| PackError {
        placed,
        requested: count,
        reason,
    };
    let rmax = existing.iter().map(|e| e.1).fold(rmax_new, Real::max);
    let cell = 2.0 * rmax;
    let key = |p: Vec3| {
        let c = (p / cell).floor();
        (c.x as i64, c.y as i64, c.z as i64)
    };
    let mut grid: IntMap<(i64, i64, i64), Vec<(Vec3, Real)>> = IntMap::default();
    for &(c, r) in existing {
        grid.entry(key(c)).or_default().push((c, r));
    }
    let mut radius = if count > 0 { radius_of(0) } else { rmax_new };
    let mut sample = sampler(region, rmax_new)
        .and_then(|_| sampler(region, radius))
        .map_err(|r| fail(0, r))?;
    // random sequential addition jams near a solid fraction of 0.38: a count far beyond that
    // cannot be placed, and is refused before anything is allocated for it
    let volume = region.volume();
    let asked = volume_asked / volume;
    if asked.is_nan() || asked > MAX_PACK_FRACTION {
        return Err(fail(
            0,
            format!(
                "{count} particles of diameter {}{} would fill {:.3} of the region's volume {volume:.3e} m3; \
                 random placement jams near 0.38",
                if radius == rmax_new { "" } else { "up to " },
                2.0 * rmax_new,
                asked
            ),
        ));
    }
    let mut rng = Rng::new(seed);
    let mut out = Vec::with_capacity(count.min(1 << 16));
    // give up after this many failed tries in a row (random sequential addition jams near a
    // solid fraction of 0.38)
    let max_tries = 200_000u64;
    let mut tries = 0u64;
    let mut placed_volume = 0.0;
    while out.len() < count {
        tries += 1;
        if tries > max_tries {
            let frac = placed_volume / region.volume();
            return Err(fail(
                out.len(),
                format!(
                    "no free space found in {max_tries} random tries in a row (solid fraction reached {frac:.3}); \
                     enlarge the region or lower the count"
                ),
            ));
        }
        let c = sample(&mut rng);
        if walls.iter().any(|w| w.signed_distance(c) < radius) {
            continue;
        }
        let (kx, ky, kz) = key(c);
        let mut free = true;
        'search: for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(list) = grid.get(&(kx + dx, ky + dy, kz + dz)) {
                        for &(q, rq) in list {
                            let s = radius + rq;
                            if c.distance_squared(q) < s * s {
                                free = false;
                                break 'search;
                            }
                        }
                    }
                }
            }
        }
        if free {
            grid.entry((kx, ky, kz)).or_default().push((c, radius));
            out.push(c);
            placed_volume += 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
            tries = 0;
            if out.len() < count {
                let next = radius_of(out.len());
                if next != radius {
                    radius = next;
                    sample = sampler(region, radius).map_err(|r| fail(out.len(), r))?;
                }
            }
        }
    }
    Ok(out)
}

/// Draws one centre.
type Sampler = Box<dyn Fn(&mut Rng) -> Vec3>;

/// Uniform samples of the centres that keep a sphere of `radius` inside the region.
fn sampler(region: &Region, radius: Real) -> Result<Sampler, String> {
    Ok(match region {
        Region::Box { min, max } => {
            let (lo, hi) = (*min + Vec3::splat(radius), *max - Vec3::splat(radius));
            if lo.x > hi.x || lo.y > hi.y || lo.z > hi.z {
                return Err(format!(
                    "the box is smaller than one particle (diameter {})",
                    2.0 * radius
                ));
            }
            Box::new(move |rng: &mut Rng| {
                Vec3::new(
                    lo.x + (hi.x - lo.x) * rng.uniform(),
                    lo.y + (hi.y - lo.y) * rng.uniform(),
                    lo.z + (hi.z - lo.z) * rng.uniform(),
                )
            })
        }
        Region::Cylinder {
            base,
            axis,
            radius: rc,
            height,
        } => {
            let a = axis.normalize();
            let (u, v) = a.any_orthonormal_pair();
            let (rr, h) = (rc - radius, height - 2.0 * radius);
            if rr < 0.0 || h < 0.0 {
                return Err(format!(
                    "the cylinder is smaller than one particle (diameter {})",
                    2.0 * radius
                ));
            }
            let b = *base;
            Box::new(move |rng: &mut Rng| {
                let r = rr * rng.uniform().sqrt();
                let th = 2.0 * std::f64::consts::PI * rng.uniform();
                let s = radius + h * rng.uniform();
                b + a * s + u * (r * th.cos()) + v * (r * th.sin())
            })
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylinder_pack_is_inside_non_overlapping_and_seeded() {
        let reg = Region::Cylinder {
            base: Vec3::new(0.0, 0.05, 0.0),
            axis: Vec3::Y,
            radius: 0.15,
            height: 0.75,
        };
        let r = 0.0125;
        let a = pack(&reg, 1700, r, 1, &[], &[]).unwrap();
        let b = pack(&reg, 1700, r, 1, &[], &[]).unwrap();
        let c = pack(&reg, 1700, r, 2, &[], &[]).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        for (k, p) in a.iter().enumerate() {
            assert!((p.x * p.x + p.z * p.z).sqrt() <= 0.15 - r + 1e-12);
            assert!(p.y >= 0.05 + r - 1e-12 && p.y <= 0.8 - r + 1e-12);
            for q in &a[k + 1..] {
                assert!(p.distance(*q) >= 2.0 * r);
            }
        }
    }

    #[test]
    fn respects_existing_particles_and_walls_and_reports_overfill() {
        let reg = Region::Box {
            min: Vec3::ZERO,
            max: Vec3::splat(0.1),
        };
        let existing = [(Vec3::splat(0.05), 0.03)];
        let wall = Wall::plane(Vec3::new(0.0, 0.02, 0.0), Vec3::Y, 0);
        let pts = pack(&reg, 50, 0.005, 3, &existing, std::slice::from_ref(&wall)).unwrap();
        for p in &pts {
            assert!(p.distance(Vec3::splat(0.05)) >= 0.035);
            assert!(wall.signed_distance(*p) >= 0.005);
        }
        // beyond jamming (0.38) but below the up-front limit: placement runs and gives up
        let err = pack(&reg, 900, 0.005, 3, &[], &[]).unwrap_err();
        assert!(err.placed > 0 && err.placed < 900, "{err:?}");
        // far beyond: refused before anything is placed or allocated
        let err = pack(&reg, 100_000, 0.005, 3, &[], &[]).unwrap_err();
        assert!(err.placed == 0 && err.reason.contains("jams"), "{err:?}");
        let err = pack(&reg, usize::MAX, 0.005, 3, &[], &[]).unwrap_err();
        assert_eq!(err.placed, 0);
        assert!(pack(&reg, 1, 0.2, 3, &[], &[]).is_err());
    }
}
