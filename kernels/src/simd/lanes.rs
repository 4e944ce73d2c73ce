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
    /// Whether the contact pass is compiled for this lane type with AVX-512 enabled (32
    /// vector registers; `dispatch`).
    const WIDE_COPY: bool;
    /// Whether it is compiled for it without. A copy that can never run is not compiled:
    /// `f64x8` runs only where its eight lanes are not one AVX-512 register (or in a build for
    /// AVX-512, whose plain copy has it), `Zmm` only where the CPU has AVX-512, so each needs
    /// one copy, `f64x4` both.
    const PLAIN_COPY: bool;
    fn splat(x: f64) -> Self;
    fn from_array(a: [f64; N]) -> Self;
    fn to_array(self) -> [f64; N];
    /// The four columns of the records `records[idx[l]]` (a transpose).
    ///
    /// # Safety
    /// Every `idx[l] < records.len()`.
    unsafe fn columns(records: &[Quad], idx: &[u32; N]) -> [Self; 4];
    /// Where the slots `idx` lie within `N` consecutive slots from `idx[0]` (which then
    /// holds the lowest) and that run ends below `slots`: the run's start and the lanes'
    /// offsets in it, so that a column's values at `idx` are one load of the run and a lane
    /// permutation ([`Lanes::near_column`]) instead of one load per lane. `None` otherwise,
    /// or where the lane width has no such permutation.
    fn near(idx: &[u32; N], slots: usize) -> Option<Near>;
    /// `column[idx[l]]` in lane `l` for the `idx` that gave `near`.
    ///
    /// # Safety
    /// `near` came from [`Lanes::near`] for a `slots` at most `column.len()`.
    unsafe fn near_column(column: &[f64], near: Near) -> Self;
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
            <$t>::from(a)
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

/// A run of `N` slots that a chunk's slots lie in: its first slot, and the index vector of
/// a lane permutation of the run's `N` `f64`: for four lanes each lane's offset `d < 4` in
/// the run as the pair of 32-bit halves `2 d, 2 d + 1` (a 32-bit permutation), for eight
/// lanes (`Zmm`) each lane's offset `d < 8` as one 32-bit index.
#[derive(Clone, Copy, Debug)]
pub(super) struct Near {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    pub(super) start: usize,
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    pub(super) permutation: core::arch::x86_64::__m256i,
}

/// Where the slots `idx` lie within the `N` slots from `idx[0]` and those end below `slots`:
/// that first slot and each lane's offset `d < N` from it (what [`Lanes::near`] builds its
/// permutation from); `None` otherwise.
#[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
#[inline(always)]
pub(super) fn run_offsets<const N: usize>(idx: &[u32; N], slots: usize) -> Option<(usize, [u32; N])> {
    // The OR of the offsets is below `N` exactly when each is, for a power of two.
    const { assert!(N.is_power_of_two(), "runs are of a power of two slots") };
    let start = idx[0];
    // Unsigned: a slot below `start` wraps to a large offset.
    let d = idx.map(|s| s.wrapping_sub(start));
    (d.iter().fold(0, |a, &x| a | x) < N as u32 && start as usize + N <= slots).then_some((start as usize, d))
}

impl Lanes<4> for f64x4 {
    const WIDE_COPY: bool = true;
    const PLAIN_COPY: bool = true;
    lanes_common!(f64x4, 4);
    #[inline(always)]
    fn near(idx: &[u32; 4], slots: usize) -> Option<Near> {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            use core::arch::x86_64::*;
            let (start, d) = run_offsets(idx, slots)?;
            let h = |l: usize| (2 * d[l]) as i32;
            // SAFETY: AVX2 is enabled at compile time.
            let halves = unsafe { _mm256_setr_epi32(h(0), h(0) + 1, h(1), h(1) + 1, h(2), h(2) + 1, h(3), h(3) + 1) };
            Some(Near { start, permutation: halves })
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            let _ = (idx, slots);
            None
        }
    }
    #[inline(always)]
    unsafe fn near_column(column: &[f64], near: Near) -> Self {
        #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
        {
            use core::arch::x86_64::*;
            // SAFETY: `near.start + 4 <= slots <= column.len()` (`near`'s and the caller's
            // guarantees); AVX2 is enabled at compile time.
            unsafe {
                let run = _mm256_castpd_ps(_mm256_loadu_pd(column.as_ptr().add(near.start)));
                f64x4::from(_mm256_castps_pd(_mm256_permutevar8x32_ps(run, near.permutation)))
            }
        }
        #[cfg(not(all(target_arch = "x86_64", target_feature = "avx2")))]
        {
            // `near` never returns a run without AVX2.
            let _ = (column, near);
            unreachable!()
        }
    }
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 4]) -> [Self; 4] {
        // SAFETY: the caller guarantees `idx[l] < records.len()`.
        let load = |l: usize| f64x4::from(unsafe { records.get_unchecked(idx[l] as usize) }.0);
        f64x4::transpose([load(0), load(1), load(2), load(3)])
    }
}

impl Lanes<8> for f64x8 {
    const WIDE_COPY: bool = false;
    const PLAIN_COPY: bool = true;
    lanes_common!(f64x8, 8);
    #[inline(always)]
    fn near(_: &[u32; 8], _: usize) -> Option<Near> {
        None
    }
    #[inline(always)]
    unsafe fn near_column(_: &[f64], _: Near) -> Self {
        unreachable!("f64x8 has no near runs")
    }
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 8]) -> [Self; 4] {
        // SAFETY: the caller's guarantee.
        let [a, b, c, d] = unsafe { eight_columns(records, idx) };
        [f64x8::from(a), f64x8::from(b), f64x8::from(c), f64x8::from(d)]
    }
}

/// The four columns of the records `records[idx[l]]` for eight lanes, as arrays: two
/// four-lane transposes joined (the `columns` of both eight-lane types).
///
/// # Safety
/// Every `idx[l] < records.len()`.
#[inline(always)]
pub(super) unsafe fn eight_columns(records: &[Quad], idx: &[u32; 8]) -> [[f64; 8]; 4] {
    // SAFETY: the caller guarantees `idx[l] < records.len()`.
    let load = |l: usize| f64x4::from(unsafe { records.get_unchecked(idx[l] as usize) }.0);
    let lo = f64x4::transpose([load(0), load(1), load(2), load(3)]);
    let hi = f64x4::transpose([load(4), load(5), load(6), load(7)]);
    let join = |c: usize| {
        let (a, b) = (lo[c].to_array(), hi[c].to_array());
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
    };
    [join(0), join(1), join(2), join(3)]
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

/// Asserts that [`Lanes::near`] finds a run for the slots `idx` of `column` exactly when
/// `expected`, and that the run's lanes are the slots' values bit for bit (the check of
/// both lane widths' tests).
#[cfg(test)]
pub(super) fn assert_near_reads<const N: usize, V: Lanes<N>>(column: &[f64], idx: &[u32; N], expected: bool) {
    let near = V::near(idx, column.len());
    assert_eq!(near.is_some(), expected, "slots {idx:?} of {}", column.len());
    if let Some(near) = near {
        // SAFETY: `near` is from `Lanes::near` for `slots == column.len()`.
        let lanes = unsafe { V::near_column(column, near) }.to_array();
        let gathered = idx.map(|s| column[s as usize]);
        assert_eq!(lanes.map(f64::to_bits), gathered.map(f64::to_bits), "slots {idx:?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every chunk of four slots within one slot below to four above its first: a run is
    /// found exactly when all lie in the four slots from the first and those four exist (with
    /// AVX2; never without), and its lanes are the slots' values bit for bit.
    #[test]
    fn near_runs_are_found_exactly_and_read_each_lanes_slot() {
        let column: Vec<f64> = (0..11).map(|k| (k as f64 + 0.5).sqrt()).collect();
        let slots = column.len();
        let offsets = -1i64..=4;
        for start in 0..slots as i64 {
            for a in offsets.clone() {
                for b in offsets.clone() {
                    for c in offsets.clone() {
                        let idx = [0, a, b, c].map(|d| start + d);
                        if idx.iter().any(|&s| s < 0 || s >= slots as i64) {
                            continue;
                        }
                        let idx = idx.map(|s| s as u32);
                        let expected = cfg!(all(target_arch = "x86_64", target_feature = "avx2"))
                            && [a, b, c].iter().all(|d| (0..=3).contains(d))
                            && start as usize + 4 <= slots;
                        assert_near_reads::<4, f64x4>(&column, &idx, expected);
                    }
                }
            }
        }
        assert!(<f64x8 as Lanes<8>>::near(&[0, 1, 2, 3, 4, 5, 6, 7], 16).is_none());
    }
}
