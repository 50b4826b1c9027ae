//! Which compilation of a hot loop this CPU can run: the solver's `solve_rows` and the
//! simulator's `SweepRaster::cast` are each compiled twice, once for the x86-64 baseline and
//! once with `#[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]` (not FMA, so both give
//! the same bits), and pick one at run time with [`has_avx2_set`].

/// Whether the CPU has every feature of the AVX2 compilations: AVX2, BMI1, BMI2, LZCNT and
/// POPCNT (detected once, then cached by the standard library). Always `false` off x86-64.
#[inline]
pub fn has_avx2_set() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("bmi1")
            && std::arch::is_x86_feature_detected!("bmi2")
            && std::arch::is_x86_feature_detected!("lzcnt")
            && std::arch::is_x86_feature_detected!("popcnt")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
