//! Eight `f64` lanes in one AVX-512 register for the default x86-64-v3 build, where `wide`'s
//! `f64x8` is two AVX2 registers (`wide` fixes its instruction set when it is compiled). The
//! contact stage runs on it only through its copy compiled with AVX-512 enabled
//! (`kernel::dispatch`, on a CPU where [`super::wide_registers`] found AVX-512F and VL), so
//! every operation below is inlined into code that may use it. Each is the IEEE operation
//! `wide` performs per lane (the same rounding, the same NaN and sign rules: negation flips
//! the sign bit, `max` is `vmaxpd`, `select` takes each mask lane's sign bit, comparisons are
//! ordered), so the results are `f64x4`'s and `f64x8`'s bit for bit.

use core::arch::x86_64::*;
use core::ops::{Add, BitAnd, Div, Mul, Neg, Not, Sub};

use super::lanes::{eight_columns, Lanes, Near, Quad};

/// Eight `f64` lanes in a `zmm` register. Only the AVX-512 copy of the contact stage makes
/// or uses one (module documentation).
#[derive(Clone, Copy, Debug)]
#[repr(transparent)]
pub(super) struct Zmm(__m512d);

/// Evaluates an expression of AVX-512F intrinsics. Every `Zmm` operation is reached only
/// from the contact stage's AVX-512 copy, which runs only where the CPU has AVX-512F and VL
/// ([`super::wide_registers`]).
macro_rules! avx512 {
    ($e:expr) => {
        // SAFETY: see the macro's documentation: AVX-512F is available wherever a `Zmm`
        // operation runs.
        unsafe { $e }
    };
}

/// A mask lane (all ones or all zeros) from a `k` mask, as `wide`'s comparisons give.
#[inline(always)]
fn from_mask(k: __mmask8) -> Zmm {
    Zmm(avx512!(_mm512_castsi512_pd(_mm512_maskz_set1_epi64(k, -1))))
}

/// The sign bits of the lanes as a `k` mask (what `blendvpd` and `movmskpd` read).
#[inline(always)]
fn signs(x: Zmm) -> __mmask8 {
    avx512!(_mm512_cmplt_epi64_mask(_mm512_castpd_si512(x.0), _mm512_setzero_si512()))
}

macro_rules! binary {
    ($trait:ident, $method:ident, $intrinsic:ident) => {
        impl $trait for Zmm {
            type Output = Zmm;
            #[inline(always)]
            fn $method(self, rhs: Zmm) -> Zmm {
                Zmm(avx512!($intrinsic(self.0, rhs.0)))
            }
        }
    };
}

binary!(Add, add, _mm512_add_pd);
binary!(Sub, sub, _mm512_sub_pd);
binary!(Mul, mul, _mm512_mul_pd);
binary!(Div, div, _mm512_div_pd);

impl BitAnd for Zmm {
    type Output = Zmm;
    /// Through the integer form: `_mm512_and_pd` is AVX-512DQ, which the copy does not enable.
    #[inline(always)]
    fn bitand(self, rhs: Zmm) -> Zmm {
        Zmm(avx512!(_mm512_castsi512_pd(_mm512_and_si512(_mm512_castpd_si512(self.0), _mm512_castpd_si512(rhs.0)))))
    }
}

impl Neg for Zmm {
    type Output = Zmm;
    #[inline(always)]
    fn neg(self) -> Zmm {
        Zmm(avx512!(_mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(i64::MIN)))))
    }
}

impl Not for Zmm {
    type Output = Zmm;
    #[inline(always)]
    fn not(self) -> Zmm {
        Zmm(avx512!(_mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(self.0), _mm512_set1_epi64(-1)))))
    }
}

impl Lanes<8> for Zmm {
    const WIDE_COPY: bool = true;
    const PLAIN_COPY: bool = false;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Zmm(avx512!(_mm512_set1_pd(x)))
    }
    #[inline(always)]
    fn from_array(a: [f64; 8]) -> Self {
        Zmm(avx512!(_mm512_loadu_pd(a.as_ptr())))
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 8] {
        let mut a = [0.0; 8];
        avx512!(_mm512_storeu_pd(a.as_mut_ptr(), self.0));
        a
    }
    #[inline(always)]
    unsafe fn columns(records: &[Quad], idx: &[u32; 8]) -> [Self; 4] {
        // SAFETY: the caller's guarantee.
        let [a, b, c, d] = unsafe { eight_columns(records, idx) };
        [Zmm::from_array(a), Zmm::from_array(b), Zmm::from_array(c), Zmm::from_array(d)]
    }
    /// Eight slots from `idx[0]`: one 512-bit load of the run and `vpermpd` by each lane's
    /// offset (the offsets kept as 32-bit indices, widened to 64 at the permutation).
    #[inline(always)]
    fn near(idx: &[u32; 8], slots: usize) -> Option<Near> {
        #[cfg(target_feature = "avx2")]
        {
            let (start, d) = super::lanes::run_offsets(idx, slots)?;
            let offsets = avx512!(_mm256_loadu_si256(d.as_ptr().cast()));
            Some(Near { start, permutation: offsets })
        }
        #[cfg(not(target_feature = "avx2"))]
        {
            let _ = (idx, slots);
            None
        }
    }
    #[inline(always)]
    unsafe fn near_column(column: &[f64], near: Near) -> Self {
        #[cfg(target_feature = "avx2")]
        {
            // SAFETY: `near.start + 8 <= slots <= column.len()` (`near`'s and the caller's
            // guarantees); AVX-512F is available wherever a `Zmm` operation runs.
            unsafe {
                let run = _mm512_loadu_pd(column.as_ptr().add(near.start));
                Zmm(_mm512_permutexvar_pd(_mm512_cvtepu32_epi64(near.permutation), run))
            }
        }
        #[cfg(not(target_feature = "avx2"))]
        {
            // `near` never returns a run without AVX2.
            let _ = (column, near);
            unreachable!()
        }
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Zmm(avx512!(_mm512_sqrt_pd(self.0)))
    }
    #[inline(always)]
    fn max(self, rhs: Self) -> Self {
        Zmm(avx512!(_mm512_max_pd(self.0, rhs.0)))
    }
    #[inline(always)]
    fn eq(self, rhs: Self) -> Self {
        from_mask(avx512!(_mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn gt(self, rhs: Self) -> Self {
        from_mask(avx512!(_mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn le(self, rhs: Self) -> Self {
        from_mask(avx512!(_mm512_cmp_pd_mask::<_CMP_LE_OQ>(self.0, rhs.0)))
    }
    #[inline(always)]
    fn select(self, t: Self, f: Self) -> Self {
        Zmm(avx512!(_mm512_mask_blend_pd(signs(self), f.0, t.0)))
    }
    #[inline(always)]
    fn bitmask(self) -> u32 {
        u32::from(signs(self))
    }
}

#[cfg(test)]
mod tests {
    use super::super::lanes::assert_near_reads;
    use super::*;

    /// As the four-lane test in `lanes`: chunks of eight slots from one below to eight above
    /// their first (a fixed pseudo-random sample for every first slot): a run is found
    /// exactly when all lie in the eight slots from the first and those eight exist (with
    /// AVX2; never without), and its lanes are the slots' values bit for bit. Skipped on a
    /// CPU without AVX-512F and VL, where no `Zmm` is made.
    #[test]
    fn near_runs_of_eight_are_found_exactly_and_read_each_lanes_slot() {
        if !super::super::wide_registers() {
            return;
        }
        let column: Vec<f64> = (0..21).map(|k| (k as f64 + 0.5).sqrt()).collect();
        let slots = column.len();
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut offset = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) as i64 % 10 - 1
        };
        for start in 0..slots as i64 {
            for _ in 0..4000 {
                let idx: [i64; 8] = core::array::from_fn(|l| if l == 0 { start } else { start + offset() });
                if idx.iter().any(|&s| s < 0 || s >= slots as i64) {
                    continue;
                }
                let idx = idx.map(|s| s as u32);
                let expected = cfg!(target_feature = "avx2") && idx.iter().all(|&s| (0..8).contains(&(s as i64 - start))) && start as usize + 8 <= slots;
                assert_near_reads::<8, Zmm>(&column, &idx, expected);
            }
        }
    }
}
