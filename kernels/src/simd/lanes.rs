//! The `wide` operations the SIMD kernel needs, behind one trait for 4 and 8 lanes.

use core::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};

use wide::{f64x4, f64x8};

/// Four `f64` of one particle, aligned so that one aligned 256-bit load fetches them.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub struct Quad(pub [f64; 4]);

/// The `wide` operations the kernel needs, for `N` lanes of `f64`.
pub(super) trait Lanes<const N: usize>:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + BitAnd<Output = Self>
    + Not<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn from_array(a: [f64; N]) -> Self;
    fn to_array(self) -> [f64; N];
    /// The four columns of the records `records[idx[l]]` (a transpose).
    ///
    /// # Safety
    /// Every `idx[l] < records.len()`.
    unsafe fn columns(records: &[Quad], idx: &[u32; N]) -> [Self; 4];
    fn sqrt(self) -> Self;
    /// `self > rhs ? self : rhs` (`vmaxpd`): `rhs` where `self` is NaN, so `f64::max` for a
    /// non-NaN `rhs` (up to the sign of a zero result).
    fn max(self, rhs: Self) -> Self;
    fn eq(self, rhs: Self) -> Self;
    fn gt(self, rhs: Self) -> Self;
    fn le(self, rhs: Self) -> Self;
    /// Lane-wise `self ? t : f` for a mask `self`.
    fn select(self, t: Self, f: Self) -> Self;
    /// Bit `l` set where lane `l` of the mask `self` is true.
    fn bitmask(self) -> u32;
}

macro_rules! lanes_common {
    ($t:ty, $n:literal) => {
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
            <$t>::fast_max(self, rhs)
        }
        #[inline(always)]
        fn eq(self, rhs: Self) -> Self {
            self.simd_eq(rhs)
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
            <$t>::select(self, t, f)
        }
        #[inline(always)]
        fn bitmask(self) -> u32 {
            self.to_bitmask()
        }
    };
}

impl Lanes<4> for f64x4 {
    lanes_common!(f64x4, 4);
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 4]) -> [Self; 4] {
        // SAFETY: the caller guarantees `idx[l] < records.len()`.
        let load = |l: usize| f64x4::new(unsafe { records.get_unchecked(idx[l] as usize) }.0);
        f64x4::transpose([load(0), load(1), load(2), load(3)])
    }
}

impl Lanes<8> for f64x8 {
    lanes_common!(f64x8, 8);
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 8]) -> [Self; 4] {
        // SAFETY: the caller guarantees `idx[l] < records.len()`.
        let load = |l: usize| f64x4::new(unsafe { records.get_unchecked(idx[l] as usize) }.0);
        let lo = f64x4::transpose([load(0), load(1), load(2), load(3)]);
        let hi = f64x4::transpose([load(4), load(5), load(6), load(7)]);
        let join = |c: usize| {
            let (a, b) = (lo[c].to_array(), hi[c].to_array());
            f64x8::new([a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]])
        };
        [join(0), join(1), join(2), join(3)]
    }
}

/// `[f(0), f(1), …, f(N − 1)]`, as a loop that always inlines (`core::array::from_fn` and
/// `map` are not always inlined in the hot loops).
#[inline(always)]
pub(super) fn per_lane<const N: usize, T: Copy + Default>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut a = [T::default(); N];
    for (l, x) in a.iter_mut().enumerate() {
        *x = f(l);
    }
    a
}
