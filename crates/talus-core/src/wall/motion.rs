//! Prescribed wall motion (LIGGGHTS `fix move/mesh`: linear, rotate, wiggle): a function of
//! time only, so a run's state needs nothing beyond its step. A wall in motion is a rigid
//! transform of the wall as built (its *reference*): meshes are queried in their reference
//! frame, never moved node by node.

use crate::{Quat, Real, Vec3};
use std::f64::consts::TAU;

/// How a wall moves while its motion is on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// At a constant velocity [m/s].
    Translate {
        /// Velocity.
        velocity: Vec3,
    },
    /// About the axis through `origin` along the unit `axis`, at `omega` rad/s
    /// (right-handed about `axis`).
    Rotate {
        /// A point of the axis.
        origin: Vec3,
        /// Unit direction of the axis.
        axis: Vec3,
        /// Angular speed [rad/s].
        omega: Real,
    },
    /// Back and forth along the unit `direction`: offset A sin(2π f τ).
    Oscillate {
        /// Unit direction.
        direction: Vec3,
        /// Amplitude A [m].
        amplitude: Real,
        /// Frequency f [Hz].
        frequency: Real,
    },
}

/// A motion and when it is on: from `start` to `stop` [s] (`stop` may be infinite). Before
/// `start` the wall is where it was built; after `stop` it stays where the motion left it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallMotion {
    /// The motion.
    pub motion: Motion,
    /// Time it starts [s].
    pub start: Real,
    /// Time it stops [s].
    pub stop: Real,
}

/// Where a wall is at one instant and how its points move: world = origin + R (ref − origin) +
/// offset; the velocity of the wall's material point at world position x is
/// `velocity + omega × (x − (origin + offset))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Rotation R from the reference to the world.
    pub rot: Quat,
    /// The point R turns about (in the reference).
    pub origin: Vec3,
    /// Translation after the rotation.
    pub offset: Vec3,
    /// Velocity of the point `origin + offset` [m/s].
    pub velocity: Vec3,
    /// Angular velocity [rad/s].
    pub omega: Vec3,
    /// Never moved: the reference is the world (no arithmetic is done, so fixed walls keep
    /// their bits).
    pub fixed: bool,
}

impl Pose {
    /// The pose of a wall that does not move.
    pub const FIXED: Pose = Pose {
        rot: Quat::IDENTITY,
        origin: Vec3::ZERO,
        offset: Vec3::ZERO,
        velocity: Vec3::ZERO,
        omega: Vec3::ZERO,
        fixed: true,
    };

    /// A reference point in the world.
    #[inline]
    pub fn to_world(&self, p: Vec3) -> Vec3 {
        if self.fixed {
            return p;
        }
        self.origin + self.rot * (p - self.origin) + self.offset
    }

    /// A world point in the reference.
    #[inline]
    pub fn to_reference(&self, x: Vec3) -> Vec3 {
        if self.fixed {
            return x;
        }
        self.origin + self.rot.inverse() * (x - self.offset - self.origin)
    }

    /// A reference direction in the world.
    #[inline]
    pub fn turn(&self, v: Vec3) -> Vec3 {
        if self.fixed {
            return v;
        }
        self.rot * v
    }

    /// The velocity of the wall's material point at world position `x`.
    #[inline]
    pub fn velocity_at(&self, x: Vec3) -> Vec3 {
        if self.fixed {
            return Vec3::ZERO;
        }
        self.velocity + self.omega.cross(x - (self.origin + self.offset))
    }
}

/// Why `m` cannot be run, if it cannot: finite numbers, a non-zero axis or direction (unit
/// length to 1e-9), start ≥ 0 and stop > start, amplitude and frequency ≥ 0.
pub fn check(m: &WallMotion) -> Result<(), String> {
    let unit = |v: Vec3, what: &str| {
        if v.is_finite() && (v.length() - 1.0).abs() < 1e-9 {
            Ok(())
        } else {
            Err(format!("the {what} must be a unit vector, not {v}"))
        }
    };
    if !(m.start.is_finite() && m.start >= 0.0) {
        return Err(format!("start {} must be a time >= 0", m.start));
    }
    if m.stop.is_nan() || m.stop <= m.start {
        return Err(format!("stop {} must come after start {}", m.stop, m.start));
    }
    match m.motion {
        Motion::Translate { velocity } if !velocity.is_finite() => Err(format!("velocity {velocity} is not finite")),
        Motion::Translate { .. } => Ok(()),
        Motion::Rotate { origin, axis, omega } => {
            unit(axis, "axis")?;
            if origin.is_finite() && omega.is_finite() {
                Ok(())
            } else {
                Err("the rotation needs a finite origin and angular speed".into())
            }
        }
        Motion::Oscillate {
            direction,
            amplitude,
            frequency,
        } => {
            unit(direction, "direction")?;
            if amplitude.is_finite() && amplitude >= 0.0 && frequency.is_finite() && frequency >= 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "amplitude {amplitude} and frequency {frequency} must be finite and >= 0"
                ))
            }
        }
    }
}

impl WallMotion {
    /// Time the motion has run by `t`.
    fn elapsed(&self, t: Real) -> Real {
        t.clamp(self.start, self.stop.max(self.start)) - self.start
    }

    /// The pose at time `t`.
    pub fn pose(&self, t: Real) -> Pose {
        let on = t >= self.start && t < self.stop;
        let tau = self.elapsed(t);
        let mut p = Pose {
            fixed: false,
            ..Pose::FIXED
        };
        match self.motion {
            Motion::Translate { velocity } => {
                p.offset = velocity * tau;
                p.velocity = if on { velocity } else { Vec3::ZERO };
            }
            Motion::Rotate { origin, axis, omega } => {
                p.origin = origin;
                p.rot = Quat::from_axis_angle(axis, omega * tau);
                p.omega = if on { axis * omega } else { Vec3::ZERO };
            }
            Motion::Oscillate {
                direction,
                amplitude,
                frequency,
            } => {
                let phase = TAU * frequency * tau;
                p.offset = direction * (amplitude * phase.sin());
                p.velocity = if on {
                    direction * (amplitude * TAU * frequency * phase.cos())
                } else {
                    Vec3::ZERO
                };
            }
        }
        p
    }

    /// A bound on how far any point of the wall within `reach` of the rotation axis moves
    /// between times `t0` and `t1` (the neighbour lists' rebuild test).
    pub fn max_displacement(&self, t0: Real, t1: Real, reach: Real) -> Real {
        let (a, b) = (self.elapsed(t0), self.elapsed(t1));
        match self.motion {
            Motion::Translate { velocity } => velocity.length() * (b - a).abs(),
            Motion::Rotate { omega, .. } => {
                let turn = (omega * (b - a)).abs();
                reach * turn.min(2.0)
            }
            Motion::Oscillate { .. } => (self.pose(t1).offset - self.pose(t0).offset).length(),
        }
    }

    /// Whether `t0` and `t1` see the wall in the same place.
    pub fn still_between(&self, t0: Real, t1: Real) -> bool {
        self.elapsed(t0) == self.elapsed(t1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn poses_follow_the_motion_and_stop_where_it_stops() {
        let m = WallMotion {
            motion: Motion::Rotate {
                origin: Vec3::new(1.0, 0.0, 0.0),
                axis: Vec3::Z,
                omega: std::f64::consts::PI,
            },
            start: 1.0,
            stop: 1.5,
        };
        // before the start: where it was built, at rest
        let p = m.pose(0.5);
        assert!(close(p.to_world(Vec3::new(2.0, 0.0, 0.0)), Vec3::new(2.0, 0.0, 0.0)));
        assert_eq!(p.velocity_at(Vec3::new(2.0, 0.0, 0.0)), Vec3::ZERO);
        // a quarter turn later, and its velocity ω × r
        let p = m.pose(1.5 - 1e-15);
        let x = p.to_world(Vec3::new(2.0, 0.0, 0.0));
        assert!(close(x, Vec3::new(1.0, 1.0, 0.0)), "{x}");
        assert!((p.velocity_at(x) - Vec3::new(-std::f64::consts::PI, 0.0, 0.0)).length() < 1e-12);
        assert!(close(p.to_reference(x), Vec3::new(2.0, 0.0, 0.0)));
        // after the stop: stays there, at rest
        let p = m.pose(3.0);
        assert!(close(p.to_world(Vec3::new(2.0, 0.0, 0.0)), Vec3::new(1.0, 1.0, 0.0)));
        assert_eq!(p.velocity_at(x), Vec3::ZERO);
        // the displacement bound covers the true chord
        let (a, b) = (m.pose(1.1), m.pose(1.3));
        let moved = (a.to_world(Vec3::new(2.0, 0.0, 0.0)) - b.to_world(Vec3::new(2.0, 0.0, 0.0))).length();
        assert!(m.max_displacement(1.1, 1.3, 1.0) >= moved);
    }

    #[test]
    fn oscillation_and_translation() {
        let o = WallMotion {
            motion: Motion::Oscillate {
                direction: Vec3::Y,
                amplitude: 0.01,
                frequency: 5.0,
            },
            start: 0.0,
            stop: Real::INFINITY,
        };
        let p = o.pose(0.05);
        assert!(close(p.offset, Vec3::new(0.0, 0.01, 0.0)));
        assert!(p.velocity.length() < 1e-12);
        assert!(close(o.pose(0.0).velocity, Vec3::new(0.0, 0.01 * TAU * 5.0, 0.0)));
        assert!((o.max_displacement(0.0, 0.05, 0.0) - 0.01).abs() < 1e-15);
        let t = WallMotion {
            motion: Motion::Translate {
                velocity: Vec3::new(0.0, 0.0, 2.0),
            },
            start: 0.0,
            stop: 1.0,
        };
        assert!(close(t.pose(2.0).to_world(Vec3::ZERO), Vec3::new(0.0, 0.0, 2.0)));
        assert!(t.still_between(1.0, 2.0) && !t.still_between(0.5, 0.6));
    }
}
