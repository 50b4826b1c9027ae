//! Smooth seeded value noise for the rough walls: a hash of each lattice point (SplitMix64's
//! mix, [`crate::rng::splitmix64_mix`]) interpolated with a smoothstep.

use crate::rng::splitmix64_mix;

/// `3 x^2 - 2 x^3` of `x` clamped to [0, 1].
pub(super) fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// A lattice point's hash, uniform in [-1, 1].
fn hash_unit(seed: u64, i: i64, j: i64) -> f64 {
    let z = splitmix64_mix(
        seed ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
            ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F),
    );
    (z >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// Smooth 2D value noise in [-1, 1] on a unit lattice.
pub(super) fn value_noise(seed: u64, x: f64, y: f64) -> f64 {
    let (xi, yi) = (x.floor(), y.floor());
    let (fx, fy) = (smoothstep(x - xi), smoothstep(y - yi));
    let (i, j) = (xi as i64, yi as i64);
    let a = hash_unit(seed, i, j);
    let b = hash_unit(seed, i + 1, j);
    let c = hash_unit(seed, i, j + 1);
    let d = hash_unit(seed, i + 1, j + 1);
    let top = a + fx * (b - a);
    let bottom = c + fx * (d - c);
    top + fy * (bottom - top)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn value_noise_is_bounded_and_seeded() {
        for k in 0..1000 {
            let (x, y) = (k as f64 * 0.173, k as f64 * 0.091);
            let v = value_noise(3, x, y);
            assert!((-1.0..=1.0).contains(&v));
            assert_eq!(v, value_noise(3, x, y));
        }
        assert_ne!(value_noise(1, 0.5, 0.5), value_noise(2, 0.5, 0.5));
    }

    /// The walls of every seeded tunnel depend on these bits: they must never change.
    #[test]
    fn lattice_hash_is_pinned() {
        assert_eq!(hash_unit(0, 0, 0), -1.0);
        assert_eq!(hash_unit(1, 2, 3), -0.38476859961468746);
        assert_eq!(hash_unit(7, -1, 5), 0.8224354525673065);
        assert_eq!(hash_unit(0x9e37_79b9, -4, -9), -0.4581294314505937);
    }
}
