//! Four `f64` lanes, the element passes' arithmetic type: written once over [`Simd4`], compiled
//! for plain arrays (any CPU) and for AVX2 registers (`__m256d`, inside the passes'
//! `#[target_feature(enable = "avx2,fma")]` entry points, where these `#[inline(always)]` methods
//! inline to single instructions). Left to the auto-vectoriser, the arrays became a mix of 128-bit
//! and scalar instructions with many spills.

/// Lane-wise `f64` arithmetic, comparisons and selection on four lanes.
pub(super) trait Simd4: Copy {
    /// One truth value per lane.
    type Mask: Copy;

    fn splat(value: f64) -> Self;
    fn from_array(values: [f64; 4]) -> Self;
    fn to_array(self) -> [f64; 4];
    fn add(self, other: Self) -> Self;
    fn sub(self, other: Self) -> Self;
    fn mul(self, other: Self) -> Self;
    fn div(self, other: Self) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    /// `self * b + c`, fused where the CPU has FMA.
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// `self < other` (false for NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other` (false for NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// `self > other` (false for NaN).
    fn gt(self, other: Self) -> Self::Mask;
    /// `self != other` (true for NaN).
    fn ne(self, other: Self) -> Self::Mask;
    /// Per lane: `a` where `mask` holds, else `b`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// `a & !b`.
    fn and_not(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    fn any(mask: Self::Mask) -> bool;
    fn bools(mask: Self::Mask) -> [bool; 4];
    fn mask_from(bools: [bool; 4]) -> Self::Mask;
}

/// Plain arrays: the portable build, written so the compiler may vectorise what it can.
impl Simd4 for [f64; 4] {
    type Mask = [bool; 4];

    #[inline(always)]
    fn splat(value: f64) -> Self {
        [value; 4]
    }
    #[inline(always)]
    fn from_array(values: [f64; 4]) -> Self {
        values
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] + o[l])
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] - o[l])
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] * o[l])
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        std::array::from_fn(|l| self[l] / o[l])
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(f64::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(f64::abs)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // Unfused: a separate multiply and add, as without FMA.
        std::array::from_fn(|l| self[l] * b[l] + c[l])
    }
    #[inline(always)]
    fn lt(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|l| self[l] < o[l])
    }
    #[inline(always)]
    fn le(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|l| self[l] <= o[l])
    }
    #[inline(always)]
    fn gt(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|l| self[l] > o[l])
    }
    #[inline(always)]
    fn ne(self, o: Self) -> [bool; 4] {
        std::array::from_fn(|l| self[l] != o[l])
    }
    #[inline(always)]
    fn select(mask: [bool; 4], a: Self, b: Self) -> Self {
        std::array::from_fn(|l| if mask[l] { a[l] } else { b[l] })
    }
    #[inline(always)]
    fn and(a: [bool; 4], b: [bool; 4]) -> [bool; 4] {
        std::array::from_fn(|l| a[l] & b[l])
    }
    #[inline(always)]
    fn or(a: [bool; 4], b: [bool; 4]) -> [bool; 4] {
        std::array::from_fn(|l| a[l] | b[l])
    }
    #[inline(always)]
    fn and_not(a: [bool; 4], b: [bool; 4]) -> [bool; 4] {
        std::array::from_fn(|l| a[l] & !b[l])
    }
    #[inline(always)]
    fn any(mask: [bool; 4]) -> bool {
        mask.iter().any(|&m| m)
    }
    #[inline(always)]
    fn bools(mask: [bool; 4]) -> [bool; 4] {
        mask
    }
    #[inline(always)]
    fn mask_from(bools: [bool; 4]) -> [bool; 4] {
        bools
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Simd4;
    use std::arch::x86_64::*;

    // SAFETY (every method): these are only called from functions compiled with
    // `#[target_feature(enable = "avx2,fma")]`, entered after `crate::cpu::has_avx2_fma()`.
    impl Simd4 for __m256d {
        type Mask = __m256d;

        #[inline(always)]
        fn splat(value: f64) -> Self {
            unsafe { _mm256_set1_pd(value) }
        }
        #[inline(always)]
        fn from_array(values: [f64; 4]) -> Self {
            unsafe { _mm256_loadu_pd(values.as_ptr()) }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut out = [0.0; 4];
            unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self) };
            out
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            unsafe { _mm256_add_pd(self, o) }
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            unsafe { _mm256_sub_pd(self, o) }
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            unsafe { _mm256_mul_pd(self, o) }
        }
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            unsafe { _mm256_div_pd(self, o) }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            unsafe { _mm256_sqrt_pd(self) }
        }
        #[inline(always)]
        fn abs(self) -> Self {
            unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self) }
        }
        #[inline(always)]
        fn mul_add(self, b: Self, c: Self) -> Self {
            unsafe { _mm256_fmadd_pd(self, b, c) }
        }
        #[inline(always)]
        fn lt(self, o: Self) -> Self {
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self, o) }
        }
        #[inline(always)]
        fn le(self, o: Self) -> Self {
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self, o) }
        }
        #[inline(always)]
        fn gt(self, o: Self) -> Self {
            unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self, o) }
        }
        #[inline(always)]
        fn ne(self, o: Self) -> Self {
            unsafe { _mm256_cmp_pd::<_CMP_NEQ_UQ>(self, o) }
        }
        #[inline(always)]
        fn select(mask: Self, a: Self, b: Self) -> Self {
            unsafe { _mm256_blendv_pd(b, a, mask) }
        }
        #[inline(always)]
        fn and(a: Self, b: Self) -> Self {
            unsafe { _mm256_and_pd(a, b) }
        }
        #[inline(always)]
        fn or(a: Self, b: Self) -> Self {
            unsafe { _mm256_or_pd(a, b) }
        }
        #[inline(always)]
        fn and_not(a: Self, b: Self) -> Self {
            unsafe { _mm256_andnot_pd(b, a) }
        }
        #[inline(always)]
        fn any(mask: Self) -> bool {
            unsafe { _mm256_movemask_pd(mask) != 0 }
        }
        #[inline(always)]
        fn bools(mask: Self) -> [bool; 4] {
            let bits = unsafe { _mm256_movemask_pd(mask) };
            std::array::from_fn(|l| bits & (1 << l) != 0)
        }
        #[inline(always)]
        fn mask_from(bools: [bool; 4]) -> Self {
            let m = bools.map(|b| if b { -1_i64 } else { 0 });
            unsafe { _mm256_castsi256_pd(_mm256_set_epi64x(m[3], m[2], m[1], m[0])) }
        }
    }
}
