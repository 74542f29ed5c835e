//! What the CPU can do, for the kernels compiled a second time for AVX2 and FMA (the wheel's
//! baseline is SSE2, so those are chosen at run time).

/// Whether this x86-64 CPU has AVX2 and FMA (std caches the detection; the call is a load).
#[cfg(target_arch = "x86_64")]
pub(crate) fn has_avx2_fma() -> bool {
    std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
}
