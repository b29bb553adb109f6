//! Eight f32 lanes and vectors of them: portable code that the compiler turns into SIMD (every
//! operation is a loop over a fixed `[f32; 8]` with no branch inside, which LLVM vectorizes:
//! two SSE instructions a lane group on the x86-64 baseline, one AVX instruction where the target
//! has it; `BENCHMARKS.md` has the disassembly check). No `unsafe`, no intrinsics.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes a group of vertices is computed in.
pub const LANES: usize = 8;

/// Eight f32 values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F8(pub [f32; LANES]);

/// Eight 3-vectors, one a lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct V8 {
    /// The lanes' x.
    pub x: F8,
    /// The lanes' y.
    pub y: F8,
    /// The lanes' z.
    pub z: F8,
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt) => {
        impl $trait for F8 {
            type Output = F8;
            #[inline(always)]
            fn $method(self, o: F8) -> F8 {
                let mut r = [0.0; LANES];
                for i in 0..LANES {
                    r[i] = self.0[i] $op o.0[i];
                }
                F8(r)
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F8 {
    type Output = F8;
    #[inline(always)]
    fn neg(self) -> F8 {
        self.map(|a| -a)
    }
}

impl F8 {
    /// Every lane `v`.
    #[inline(always)]
    #[must_use]
    pub fn splat(v: f32) -> Self {
        F8([v; LANES])
    }

    /// `f` of every lane.
    #[inline(always)]
    #[must_use]
    pub fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = f(self.0[i]);
        }
        F8(r)
    }

    /// The square root of every lane.
    #[inline(always)]
    #[must_use]
    pub fn sqrt(self) -> Self {
        self.map(f32::sqrt)
    }

    /// `a` where `self > 0`, else `b` (lane by lane).
    #[inline(always)]
    #[must_use]
    pub fn positive_or(self, a: F8, b: F8) -> F8 {
        let mut r = [0.0; LANES];
        for i in 0..LANES {
            r[i] = if self.0[i] > 0.0 { a.0[i] } else { b.0[i] };
        }
        F8(r)
    }

    /// Whether every lane is above zero (NaN is not).
    #[inline(always)]
    #[must_use]
    pub fn all_positive(self) -> bool {
        let mut all = true;
        for i in 0..LANES {
            all &= self.0[i] > 0.0;
        }
        all
    }

    /// Whether any lane of `self` is at most `limit`'s.
    #[inline(always)]
    #[must_use]
    pub fn any_le(self, limit: F8) -> bool {
        let mut any = false;
        for i in 0..LANES {
            any |= self.0[i] <= limit.0[i];
        }
        any
    }

    /// Whether any lane's magnitude exceeds `limit`.
    #[inline(always)]
    #[must_use]
    pub fn any_abs_above(self, limit: f32) -> bool {
        let mut any = false;
        for i in 0..LANES {
            any |= self.0[i].abs() > limit;
        }
        any
    }
}

impl V8 {
    /// Every lane `v`.
    #[inline(always)]
    #[must_use]
    pub fn splat(v: [f32; 3]) -> Self {
        V8 { x: F8::splat(v[0]), y: F8::splat(v[1]), z: F8::splat(v[2]) }
    }

    /// Lane-wise dot product.
    #[inline(always)]
    #[must_use]
    pub fn dot(self, o: V8) -> F8 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// Lane-wise cross product.
    #[inline(always)]
    #[must_use]
    pub fn cross(self, o: V8) -> V8 {
        V8 { x: self.y * o.z - self.z * o.y, y: self.z * o.x - self.x * o.z, z: self.x * o.y - self.y * o.x }
    }

    /// Every lane scaled by its `k`.
    #[inline(always)]
    #[must_use]
    pub fn scale(self, k: F8) -> V8 {
        V8 { x: self.x * k, y: self.y * k, z: self.z * k }
    }

    /// Lane-wise length.
    #[inline(always)]
    #[must_use]
    pub fn length(self) -> F8 {
        self.dot(self).sqrt()
    }

    /// Where `pick > 0` the lane of `a`, else of `b`.
    #[inline(always)]
    #[must_use]
    pub fn positive_or(pick: F8, a: V8, b: V8) -> V8 {
        V8 { x: pick.positive_or(a.x, b.x), y: pick.positive_or(a.y, b.y), z: pick.positive_or(a.z, b.z) }
    }

    /// Lane `i` as a vector.
    #[inline(always)]
    #[must_use]
    pub fn lane(&self, i: usize) -> glam::Vec3 {
        glam::Vec3::new(self.x.0[i], self.y.0[i], self.z.0[i])
    }

    /// Sets lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, v: glam::Vec3) {
        (self.x.0[i], self.y.0[i], self.z.0[i]) = (v.x, v.y, v.z);
    }
}

impl Add for V8 {
    type Output = V8;
    #[inline(always)]
    fn add(self, o: V8) -> V8 {
        V8 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl Sub for V8 {
    type Output = V8;
    #[inline(always)]
    fn sub(self, o: V8) -> V8 {
        V8 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_compute_what_scalars_do() {
        let a = F8([1.0, -2.0, 3.0, 4.0, 0.5, 0.0, -1.0, 9.0]);
        let b = F8::splat(2.0);
        assert_eq!((a * b + b).0[1], -2.0);
        assert_eq!((a / b).0[7], 4.5);
        assert_eq!(a.sqrt().0[7], 3.0);
        assert_eq!(a.positive_or(b, F8::splat(7.0)).0, [2.0, 7.0, 2.0, 2.0, 2.0, 7.0, 7.0, 2.0]);
        assert!(a.any_le(F8::splat(-1.5)) && !a.any_le(F8::splat(-3.0)));
        let (x, y) = (V8::splat([1.0, 0.0, 0.0]), V8::splat([0.0, 1.0, 0.0]));
        assert_eq!(x.cross(y).lane(3), glam::Vec3::Z);
        assert_eq!((x + y).length().0[0], 2f32.sqrt());
    }
}
