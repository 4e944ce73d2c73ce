//! The contact stage over lanes of `wide` vectors: the same signatures and results as
//! [`crate::reference`], for speed.

use core::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

use wide::{f64x4, f64x8};

use crate::particles::Particles;
use crate::reference::{LawTable, PairForces, StageTally};
use crate::vec3::Vec3;

/// Reusable buffers of the SIMD contact stage; nothing is allocated once they have grown to
/// the longest pair list seen.
#[derive(Clone, Debug, Default)]
pub struct SimdScratch {
    /// Candidates that pass the cheap distance test of the first pass, in list order.
    maybe: Vec<u32>,
}

/// The `wide` operations the kernel needs, for `N` lanes of `f64`.
trait Lanes<const N: usize>:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
    + BitAnd<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn from_array(a: [f64; N]) -> Self;
    fn to_array(self) -> [f64; N];
    fn sqrt(self) -> Self;
    /// `max(self, rhs)`, `rhs` if `self` is NaN (as `f64::max` for a non-NaN `rhs`).
    fn max(self, rhs: Self) -> Self;
    fn gt(self, rhs: Self) -> Self;
    fn le(self, rhs: Self) -> Self;
    /// Lane-wise `self ? t : f` for a mask `self`.
    fn select(self, t: Self, f: Self) -> Self;
    /// Bit `l` set where lane `l` of the mask `self` is true.
    fn bitmask(self) -> u32;
}

macro_rules! lanes {
    ($t:ty, $n:literal) => {
        impl Lanes<$n> for $t {
            #[inline(always)]
            fn splat(x: f64) -> Self {
                <$t>::splat(x)
            }
            #[inline(always)]
            fn from_array(a: [f64; $n]) -> Self {
                <$t>::new(a)
            }
            #[inline(always)]
            fn to_array(self) -> [f64; $n] {
                <$t>::to_array(self)
            }
            #[inline(always)]
            fn sqrt(self) -> Self {
                <$t>::sqrt(self)
            }
            #[inline(always)]
            fn max(self, rhs: Self) -> Self {
                <$t>::max(self, rhs)
            }
            #[inline(always)]
            fn gt(self, rhs: Self) -> Self {
                self.simd_gt(rhs)
            }
            #[inline(always)]
            fn le(self, rhs: Self) -> Self {
                self.simd_le(rhs)
            }
            #[inline(always)]
            fn select(self, t: Self, f: Self) -> Self {
                self.blend(t, f)
            }
            #[inline(always)]
            fn bitmask(self) -> u32 {
                self.to_bitmask()
            }
        }
    };
}
lanes!(f64x4, 4);
lanes!(f64x8, 8);
