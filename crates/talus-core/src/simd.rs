//! The number types the sphere contact laws are generic over (as rapier's laws are over simba's
//! SIMD reals): [`Real`] for one contact, [`F64x4`] for four contacts at once, each with its
//! 3-vector ([`Vec3`], [`V3x4`]) and its per-lane booleans.
//!
//! A law is written once, with branches on per-contact values turned into
//! [`SimdReal::select`]s between values computed as the scalar code computes them (under
//! [`SimdReal::needs`], which makes them plain branches at one lane). Every lane of an
//! [`F64x4`] operation is the one IEEE 754 operation of the scalar code (exactly rounded lane by
//! lane, and nothing fused), and [`V3x4`] evaluates dot and cross products in glam's order, so
//! each lane of a batch gives the f64 instance's result bit for bit.

// Lane loops index several arrays by the lane number on purpose: that is the form that vectorises.
#![allow(clippy::needless_range_loop)]

use crate::{Real, Vec3};
use std::fmt::Debug;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

/// A real number, or a fixed number of them operated on lane by lane.
pub trait SimdReal:
    Copy
    + Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// One boolean per lane.
    type Mask: Copy + BitAnd<Output = Self::Mask>;
    /// A 3-vector of this number type.
    type Vec3: SimdVec3<Self>;
    /// `x` in every lane.
    fn splat(x: Real) -> Self;
    /// Square root per lane.
    fn sqrt(self) -> Self;
    /// Absolute value per lane.
    fn abs(self) -> Self;
    /// `self > o` per lane.
    fn simd_gt(self, o: Self) -> Self::Mask;
    /// `self != o` per lane.
    fn simd_ne(self, o: Self) -> Self::Mask;
    /// Per lane: `if m { a } else { b }`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// Whether some lane of `m` is set.
    fn any(m: Self::Mask) -> bool;
    /// Whether to evaluate a branch that is taken in the lanes of `m` (and select its result
    /// there): for one lane, whether it is taken, which makes it a plain branch; for a batch,
    /// always, which keeps the kernel free of branches on per-contact values.
    fn needs(m: Self::Mask) -> bool;
}

/// A 3-vector of a [`SimdReal`], with glam's `DVec3` evaluation order.
pub trait SimdVec3<N: SimdReal>:
    Copy + Debug + Default + PartialEq + Add<Output = Self> + Sub<Output = Self> + Neg<Output = Self>
{
    /// x·o, as (x·x') + (y·y') + (z·z').
    fn dot(self, o: Self) -> N;
    /// x × o.
    fn cross(self, o: Self) -> Self;
    /// Each component times `s`.
    fn scale(self, s: N) -> Self;
    /// Each component divided by `s`.
    fn unscale(self, s: N) -> Self;
    /// √(x·x).
    fn length(self) -> N;
    /// Per lane: `if m { a } else { b }`.
    fn select(m: N::Mask, a: Self, b: Self) -> Self;
}

impl SimdReal for Real {
    type Mask = bool;
    type Vec3 = Vec3;
    #[inline(always)]
    fn splat(x: Real) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Real::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Real::abs(self)
    }
    #[inline(always)]
    fn simd_gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn simd_ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn needs(m: bool) -> bool {
        m
    }
}

impl SimdVec3<Real> for Vec3 {
    #[inline(always)]
    fn dot(self, o: Self) -> Real {
        Vec3::dot(self, o)
    }
    #[inline(always)]
    fn cross(self, o: Self) -> Self {
        Vec3::cross(self, o)
    }
    #[inline(always)]
    fn scale(self, s: Real) -> Self {
        self * s
    }
    #[inline(always)]
    fn unscale(self, s: Real) -> Self {
        self / s
    }
    #[inline(always)]
    fn length(self) -> Real {
        Vec3::length(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

/// Lanes of an [`F64x4`].
pub const LANES: usize = 4;

/// Four f64 lanes (small fixed arrays, which the compiler turns into SIMD instructions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct F64x4(pub [Real; LANES]);

/// One boolean per lane of an [`F64x4`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Mask4(pub [bool; LANES]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F64x4 {
            type Output = F64x4;
            #[inline(always)]
            fn $f(self, o: F64x4) -> F64x4 {
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                F64x4(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F64x4 {
    type Output = F64x4;
    #[inline(always)]
    fn neg(self) -> F64x4 {
        F64x4(self.0.map(|x| -x))
    }
}

impl BitAnd for Mask4 {
    type Output = Mask4;
    #[inline(always)]
    fn bitand(self, o: Mask4) -> Mask4 {
        let mut r = [false; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] & o.0[l];
        }
        Mask4(r)
    }
}

impl SimdReal for F64x4 {
    type Mask = Mask4;
    type Vec3 = V3x4;
    #[inline(always)]
    fn splat(x: Real) -> Self {
        F64x4([x; LANES])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F64x4(self.0.map(Real::sqrt))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F64x4(self.0.map(Real::abs))
    }
    #[inline(always)]
    fn simd_gt(self, o: Self) -> Mask4 {
        let mut r = [false; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] > o.0[l];
        }
        Mask4(r)
    }
    #[inline(always)]
    fn simd_ne(self, o: Self) -> Mask4 {
        let mut r = [false; LANES];
        for l in 0..LANES {
            r[l] = self.0[l] != o.0[l];
        }
        Mask4(r)
    }
    #[inline(always)]
    fn select(m: Mask4, a: Self, b: Self) -> Self {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = if m.0[l] { a.0[l] } else { b.0[l] };
        }
        F64x4(r)
    }
    #[inline(always)]
    fn any(m: Mask4) -> bool {
        m.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn needs(_: Mask4) -> bool {
        true
    }
}

/// A 3-vector per lane: the x, y and z components of four vectors.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V3x4 {
    /// x components.
    pub x: F64x4,
    /// y components.
    pub y: F64x4,
    /// z components.
    pub z: F64x4,
}

impl V3x4 {
    /// Lane `l` set to `v`.
    #[inline(always)]
    pub fn set(&mut self, l: usize, v: Vec3) {
        self.x.0[l] = v.x;
        self.y.0[l] = v.y;
        self.z.0[l] = v.z;
    }
    /// Lane `l`.
    #[inline(always)]
    pub fn get(&self, l: usize) -> Vec3 {
        Vec3::new(self.x.0[l], self.y.0[l], self.z.0[l])
    }
}

impl Add for V3x4 {
    type Output = V3x4;
    #[inline(always)]
    fn add(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl Sub for V3x4 {
    type Output = V3x4;
    #[inline(always)]
    fn sub(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl Neg for V3x4 {
    type Output = V3x4;
    #[inline(always)]
    fn neg(self) -> V3x4 {
        V3x4 {
            x: -self.x,
            y: -self.y,
            z: -self.z,
        }
    }
}

impl SimdVec3<F64x4> for V3x4 {
    #[inline(always)]
    fn dot(self, o: V3x4) -> F64x4 {
        (self.x * o.x) + (self.y * o.y) + (self.z * o.z)
    }
    #[inline(always)]
    fn cross(self, o: V3x4) -> V3x4 {
        V3x4 {
            x: self.y * o.z - o.y * self.z,
            y: self.z * o.x - o.z * self.x,
            z: self.x * o.y - o.x * self.y,
        }
    }
    #[inline(always)]
    fn scale(self, s: F64x4) -> V3x4 {
        V3x4 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
    #[inline(always)]
    fn unscale(self, s: F64x4) -> V3x4 {
        V3x4 {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
    #[inline(always)]
    fn length(self) -> F64x4 {
        self.dot(self).sqrt()
    }
    #[inline(always)]
    fn select(m: Mask4, a: V3x4, b: V3x4) -> V3x4 {
        V3x4 {
            x: F64x4::select(m, a.x, b.x),
            y: F64x4::select(m, a.y, b.y),
            z: F64x4::select(m, a.z, b.z),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_are_the_f64_operations() {
        let (a, b) = (Vec3::new(0.3, -1.7, 2.9), Vec3::new(-4.1, 0.01, 7.3));
        let (mut va, mut vb) = (V3x4::default(), V3x4::default());
        for l in 0..LANES {
            va.set(l, a * (l as Real + 1.0));
            vb.set(l, b / (l as Real + 0.5));
        }
        let bits = |v: Vec3| v.to_array().map(Real::to_bits);
        for l in 0..LANES {
            let (x, y) = (va.get(l), vb.get(l));
            assert_eq!(va.dot(vb).0[l].to_bits(), x.dot(y).to_bits());
            assert_eq!(bits(va.cross(vb).get(l)), bits(x.cross(y)));
            assert_eq!(va.length().0[l].to_bits(), x.length().to_bits());
            assert_eq!(bits(va.unscale(vb.x).get(l)), bits(x / y.x));
        }
    }
}
