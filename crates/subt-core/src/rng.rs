//! The project's deterministic random number generators, one of each: [`SimRng`] (PCG32,
//! O'Neill 2014, with Gaussian samples) for the simulator's noise and worlds, and
//! [`SplitMix64`] (Steele, Lea and Flood 2014) with its output function [`splitmix64_mix`]
//! for hashing (lattice noise) and for the tests' and examples' random inputs.
//!
//! Two normal samplers: [`SimRng::normal`] (Box-Muller, two libm calls per pair; the shipped
//! scenarios' 2D sensors, IMU and optical flow draw from it, so it stays as it is) and
//! [`Bits64::ziggurat_normal`] (Marsaglia and Tsang's Ziggurat: a table look-up and a
//! comparison for 99 % of the samples) over either generator: the 3D lidar's tens of
//! thousands of ranges per sweep draw it from a [`SplitMix64`] (where Box-Muller's `ln` and
//! `sincos` were a fifth of a cave flight, and then PCG32's two dependent multiplications per
//! 64 bits a tenth).
//!
//! Hand-written so that a seed gives the same stream on every platform and every version of
//! the crate (the `rand` crates do not promise stable streams across versions); the shipped
//! scenarios' logs depend on these streams bit for bit (`docs/log_fingerprints.txt`).

/// PCG-XSH-RR 32-bit generator with a 64-bit state; `Clone` copies the stream position.
#[derive(Debug, Clone)]
pub struct SimRng {
    state: u64,
    increment: u64,
    /// Second Box-Muller sample, kept for the next call.
    spare_normal: Option<f64>,
}

const PCG_MULTIPLIER: u64 = 6_364_136_223_846_793_005;

mod ziggurat_tables;
use ziggurat_tables::{ZIG_F, ZIG_R, ZIG_X};

impl SimRng {
    /// A generator for `seed`; `stream` selects one of 2^63 independent sequences, so each
    /// sensor can draw from its own stream of the same run seed.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut rng = SimRng {
            state: 0,
            increment: (stream << 1) | 1,
            spare_normal: None,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    /// The next 32 uniformly distributed bits.
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(PCG_MULTIPLIER).wrapping_add(self.increment);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        let hi = u64::from(self.next_u32()) << 21;
        let lo = u64::from(self.next_u32()) >> 11;
        ((hi | lo) as f64) * (1.0 / (1u64 << 53) as f64)
    }

    /// `true` with probability `p` (no draw when `p <= 0`, so a zero setting costs nothing).
    pub fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.uniform() < p
    }

    /// A standard normal sample (Box-Muller, the second value cached).
    pub fn standard_normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // in (0, 1]
        let u2 = self.uniform();
        let radius = (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        self.spare_normal = Some(radius * angle.sin());
        radius * angle.cos()
    }

    /// A normal sample with standard deviation `std` (exactly 0 without a draw if `std == 0`).
    pub fn normal(&mut self, std: f64) -> f64 {
        if std > 0.0 {
            std * self.standard_normal()
        } else {
            0.0
        }
    }

    /// The next 64 uniformly distributed bits (two 32-bit outputs, the first high).
    pub fn next_u64(&mut self) -> u64 {
        let hi = u64::from(self.next_u32());
        (hi << 32) | u64::from(self.next_u32())
    }
}

impl Bits64 for SimRng {
    fn next_u64(&mut self) -> u64 {
        SimRng::next_u64(self)
    }

    fn uniform(&mut self) -> f64 {
        SimRng::uniform(self)
    }
}

impl Bits64 for SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        SplitMix64::next_u64(self)
    }

    fn uniform(&mut self) -> f64 {
        SplitMix64::uniform(self)
    }
}

/// A generator's 64-bit words and uniform samples, and the Ziggurat's normal samples drawn
/// from them.
pub trait Bits64 {
    /// The next 64 uniformly distributed bits.
    fn next_u64(&mut self) -> u64;

    /// Uniform in [0, 1) with 53 random bits.
    fn uniform(&mut self) -> f64;

    /// `true` with probability `p` (no draw when `p <= 0`, so a zero setting costs nothing).
    #[inline]
    fn chance(&mut self, p: f64) -> bool {
        p > 0.0 && self.uniform() < p
    }

    /// A standard normal sample by the 256-layer Ziggurat (Marsaglia and Tsang 2000, the
    /// symmetric form of Doornik 2005): one 64-bit draw whose low 8 bits pick a layer and
    /// whose top 53 a point `x = u x_i`, `u` in [-1, 1); accepted at once if `|x| < x_{i+1}`
    /// (inside the layer's rectangle under the curve, 98.8 % of draws), else by the exact
    /// density test of the wedge, or from the tail beyond `R` (Marsaglia 1964). Exact in
    /// distribution like Box-Muller, a different sequence; does not touch the Box-Muller
    /// spare of [`SimRng::standard_normal`].
    #[inline]
    fn standard_ziggurat_normal(&mut self) -> f64 {
        let bits = self.next_u64();
        let (i, u, x) = ziggurat_point(bits);
        if x.abs() < ZIG_X[i + 1] {
            return x;
        }
        self.ziggurat_beyond_rectangle(i, u, x)
    }

    /// The rest of [`Bits64::standard_ziggurat_normal`] for the 1.2 % of draws outside their
    /// layer's rectangle: the wedge's density test or the tail, then new draws, as one loop
    /// would (the same draws in the same order). Out of line and cold, so that the caller's
    /// loop keeps its registers across the rare calls to `exp` and `ln` (inlined, the spills
    /// around them sat on every draw's path).
    #[cold]
    #[inline(never)]
    fn ziggurat_beyond_rectangle(&mut self, mut i: usize, mut u: f64, mut x: f64) -> f64 {
        loop {
            if i == 0 {
                // the tail |x| > R: x = R - ln(u1) / R, kept with probability exp(-x'^2 / 2)
                loop {
                    let t = (1.0 - self.uniform()).ln() / ZIG_R; // <= 0
                    let y = (1.0 - self.uniform()).ln();
                    if -2.0 * y >= t * t {
                        return if u < 0.0 { t - ZIG_R } else { ZIG_R - t };
                    }
                }
            }
            if ZIG_F[i + 1] + (ZIG_F[i] - ZIG_F[i + 1]) * self.uniform() < (-0.5 * x * x).exp() {
                return x;
            }
            (i, u, x) = ziggurat_point(self.next_u64());
            if x.abs() < ZIG_X[i + 1] {
                return x;
            }
        }
    }

    /// A normal sample with standard deviation `std` by the Ziggurat (exactly 0 without a
    /// draw if `std == 0`).
    #[inline]
    fn ziggurat_normal(&mut self, std: f64) -> f64 {
        if std > 0.0 {
            std * self.standard_ziggurat_normal()
        } else {
            0.0
        }
    }
}

/// A Ziggurat draw's layer `i` (its low 8 bits), its `u` in [-1, 1) (its top 53) and the point
/// `x = u x_i`.
#[inline(always)]
fn ziggurat_point(bits: u64) -> (usize, f64, f64) {
    let i = (bits & 0xff) as usize;
    let u = 2.0 * ((bits >> 11) as f64 * (1.0 / (1u64 << 53) as f64)) - 1.0;
    (i, u, u * ZIG_X[i])
}

/// SplitMix64's increment (the golden ratio times 2^64, odd).
pub const SPLITMIX64_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijective 64-bit mix, also a good hash of `z`.
#[inline]
pub fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// SplitMix64 generator: the state advances by [`SPLITMIX64_GAMMA`] and each output is
/// [`splitmix64_mix`] of it. The state is public so that a test can name its seed inline.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 uniformly distributed bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(SPLITMIX64_GAMMA);
        splitmix64_mix(self.0)
    }

    /// Uniform in [0, 1) with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [`lo`, `hi`).
    #[inline]
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// [`Bits64::ziggurat_normal`] of the generator at `state`, by value: the sample and the
    /// state after it (the same draws, the same bits). For a loop of draws: its state stays
    /// a register, where a `&mut` generator, whose address the rare slow path takes, is
    /// stored and loaded again on every draw's chain of dependent instructions.
    #[inline(always)]
    pub fn ziggurat_normal_at(state: u64, std: f64) -> (f64, u64) {
        if std > 0.0 {
            let state = state.wrapping_add(SPLITMIX64_GAMMA);
            let (i, u, x) = ziggurat_point(splitmix64_mix(state));
            if x.abs() < ZIG_X[i + 1] {
                return (std * x, state);
            }
            let (x, state) = beyond_rectangle_at(state, i, u, x);
            (std * x, state)
        } else {
            (0.0, state) // no draw, as `ziggurat_normal`
        }
    }
}

/// [`Bits64::ziggurat_beyond_rectangle`] of a [`SplitMix64`] at `state`, by value (see
/// [`SplitMix64::ziggurat_normal_at`]).
#[cold]
#[inline(never)]
fn beyond_rectangle_at(state: u64, i: usize, u: f64, x: f64) -> (f64, u64) {
    let mut g = SplitMix64(state);
    let x = g.ziggurat_beyond_rectangle(i, u, x);
    (x, g.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_streams_differ() {
        let mut a = SimRng::new(7, 1);
        let mut b = SimRng::new(7, 1);
        let mut c = SimRng::new(7, 2);
        let xa: Vec<u32> = (0..8).map(|_| a.next_u32()).collect();
        let xb: Vec<u32> = (0..8).map(|_| b.next_u32()).collect();
        let xc: Vec<u32> = (0..8).map(|_| c.next_u32()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn normal_has_unit_variance() {
        let mut rng = SimRng::new(1, 0);
        let n = 20_000;
        let samples: Vec<f64> = (0..n).map(|_| rng.standard_normal()).collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let var = samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "var {var}");
        assert!((0..1000).map(|_| rng.uniform()).all(|u| (0.0..1.0).contains(&u)));
    }

    /// Standard normal CDF, `erfc` by Numerical Recipes' Chebyshev fit (|error| < 1.2e-7).
    fn phi(x: f64) -> f64 {
        let z = x.abs() / std::f64::consts::SQRT_2;
        let t = 1.0 / (1.0 + 0.5 * z);
        let poly = -z * z - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
        let erfc = t * poly.exp();
        if x >= 0.0 {
            1.0 - 0.5 * erfc
        } else {
            0.5 * erfc
        }
    }

    #[test]
    fn ziggurat_tables_have_equal_layers() {
        // every layer i >= 1 (from x[i+1] up to x[i], between f(x[i]) and f(x[i+1])) has the
        // area V, and so has the base strip: x[0] f(R) = R f(R) + the tail beyond R
        let f = |x: f64| (-0.5 * x * x).exp();
        let v = ziggurat_tables::ZIG_V;
        assert!((ZIG_X[0] * ZIG_F[1] - v).abs() < 1e-15, "x[0] = V / f(R)");
        let tail = (1.0 - phi(ZIG_R)) * (2.0 * std::f64::consts::PI).sqrt();
        assert!((ZIG_R * f(ZIG_R) + tail - v).abs() < 1e-9, "base strip");
        for i in 1..256 {
            let area = ZIG_X[i] * (ZIG_F[i + 1] - ZIG_F[i]);
            assert!((area - v).abs() < 1e-12 * v, "layer {i}: area {area}, V {v}");
            assert!(ZIG_X[i + 1] < ZIG_X[i] && (ZIG_F[i] - f(ZIG_X[i])).abs() < 1e-15);
        }
        assert_eq!((ZIG_X[256], ZIG_F[256]), (0.0, 1.0));
    }

    #[test]
    fn ziggurat_normal_by_value_is_the_same_stream() {
        // through the slow paths too (wedges and tail: 1.2 % of draws) and a zero std
        let mut g = SplitMix64(0xdead_beef);
        let mut state = g.0;
        for k in 0..200_000 {
            let std = if k % 7 == 0 { 0.0 } else { 0.015 };
            let (x, next) = SplitMix64::ziggurat_normal_at(state, std);
            assert_eq!(x.to_bits(), g.ziggurat_normal(std).to_bits(), "draw {k}");
            state = next;
            assert_eq!(state, g.0, "draw {k}");
        }
    }

    #[test]
    fn ziggurat_normal_is_standard_normal() {
        ziggurat_is_standard_normal(&mut SimRng::new(3, 9));
        ziggurat_is_standard_normal(&mut SplitMix64(0x5eed));
        // zero std: no draw
        let mut a = SimRng::new(5, 1);
        let mut b = a.clone();
        assert_eq!(a.ziggurat_normal(0.0), 0.0);
        assert_eq!(a.next_u32(), b.next_u32());
        let mut a = SplitMix64(9);
        assert_eq!(a.ziggurat_normal(0.0), 0.0);
        assert_eq!(a.0, 9);
    }

    fn ziggurat_is_standard_normal(rng: &mut impl Bits64) {
        // Kolmogorov-Smirnov against Phi: D < 1.95 / sqrt(n) fails a correct sampler once in
        // a thousand seeds; a wrong layer table, a one-sided wedge or a lost tail fails it
        let n = 2_000_000;
        let mut x: Vec<f64> = (0..n).map(|_| rng.standard_ziggurat_normal()).collect();
        x.sort_by(f64::total_cmp);
        let d = x
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let c = phi(v);
                (c - k as f64 / n as f64)
                    .abs()
                    .max(((k + 1) as f64 / n as f64 - c).abs())
            })
            .fold(0.0, f64::max);
        assert!(d < 1.95 / (n as f64).sqrt(), "KS distance {d}");
        // the mass within +-c, where the top layers' wedges are (a wedge accepted without its
        // density test puts 0.1 % too many samples within x[255]: 5 standard deviations)
        for c in [ZIG_X[255], ZIG_X[253], ZIG_X[248], ZIG_X[230], 0.5, 1.0, 2.0, 3.0] {
            let k = x.partition_point(|&v| v < c) - x.partition_point(|&v| v <= -c);
            let p = 2.0 * phi(c) - 1.0;
            let sd = (n as f64 * p * (1.0 - p)).sqrt();
            let z = (k as f64 - n as f64 * p) / sd;
            assert!(
                z.abs() < 4.5,
                "within +-{c}: {k} samples, {z:.1} sd from the normal's"
            );
        }
        // the tail beyond R (the base strip's zero case): 2 (1 - Phi(R)) n = 516 expected
        let tail = x.iter().filter(|v| v.abs() > ZIG_R).count();
        assert!((430..=600).contains(&tail), "{tail} samples beyond R");
        assert!(x.iter().filter(|&&v| v > ZIG_R).count() > 150 && x[0] < -ZIG_R);
    }

    #[test]
    fn splitmix64_matches_the_reference_stream() {
        // First outputs of the reference implementation (Vigna's splitmix64.c) from seed 0.
        let mut r = SplitMix64(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(r.next_u64(), 0x06C4_5D18_8009_454F);
        let mut r = SplitMix64(3);
        assert!((0..1000)
            .map(|_| r.uniform_in(-2.0, 5.0))
            .all(|u| (-2.0..5.0).contains(&u)));
    }

    #[test]
    fn pcg32_stream_is_pinned() {
        // The simulator's logs depend on this stream: it must never change.
        let mut r = SimRng::new(42, 54);
        let x: Vec<u32> = (0..3).map(|_| r.next_u32()).collect();
        // O'Neill's pcg32-demo, seed 42, sequence 54.
        assert_eq!(x, [0xa15c_02b7, 0x7b47_f409, 0xba1d_3330]);
    }
}
