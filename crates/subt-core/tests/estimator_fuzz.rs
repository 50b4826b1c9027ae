//! Whatever it is fed, the EKF's state stays finite and its covariance symmetric positive
//! definite: random IMU samples (in and beyond the plausible range, NaN, inf), random `dt`
//! (valid, zero, negative, too large, NaN), random flow and range readings (wild values,
//! zero or negative std, NaN, inf). Afterwards good data brings it back.
#![allow(clippy::needless_range_loop)] // 9x9 matrix loops read as the formulas

use subt_core::estimator::{Ekf, EstimatorSettings, PredictOutcome, UpdateOutcome, N_STATES};
use subt_core::rng::SplitMix64 as Rng;

/// The fuzz's distributions, drawn from the shared SplitMix64 (`subt_core::rng`).
trait Draws {
    /// Uniform in `[-a, a]`.
    fn sym(&mut self, a: f64) -> f64;
    /// Mostly a plausible value around `center` of spread `a`; sometimes wild or non-finite.
    fn value(&mut self, center: f64, a: f64) -> f64;
}

impl Draws for Rng {
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.uniform() - 1.0)
    }
    fn value(&mut self, center: f64, a: f64) -> f64 {
        match self.next_u64() % 20 {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            3 => self.sym(1e6),
            4 => self.sym(1e300),
            5 => 0.0,
            _ => center + self.sym(a),
        }
    }
}

fn assert_sane(ekf: &Ekf, what: &str) {
    let x = ekf.state();
    assert!(x.iter().all(|v| v.is_finite()), "{what}: state {x:?}");
    let p = ekf.covariance();
    let mut l = [[0.0; N_STATES]; N_STATES];
    for i in 0..N_STATES {
        for j in 0..N_STATES {
            assert!(p[i][j].is_finite() && p[i][j] == p[j][i], "{what}: P[{i}][{j}]");
        }
    }
    for j in 0..N_STATES {
        let d = p[j][j] - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        assert!(d > 0.0, "{what}: P not positive definite (pivot {j}: {d})");
        l[j][j] = d.sqrt();
        for i in (j + 1)..N_STATES {
            l[i][j] = (p[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / l[j][j];
        }
    }
}

#[test]
fn random_and_hostile_input_never_breaks_the_filter() {
    let settings = EstimatorSettings::default();
    let (mut resets, mut propagated, mut fused) = (0usize, 0usize, 0usize);
    for seed in 0..8u64 {
        let mut rng = Rng(seed);
        let mut ekf = Ekf::new(&settings, 9.8).unwrap();
        for _ in 0..20_000 {
            let gyro = [rng.value(0.0, 40.0), rng.value(0.0, 40.0), rng.value(0.0, 40.0)];
            let accel = [rng.value(0.0, 30.0), rng.value(0.0, 30.0), rng.value(9.8, 30.0)];
            let dt = match rng.next_u64() % 6 {
                0 => rng.value(0.0, 1.0),
                _ => 0.12 * rng.uniform(),
            };
            match ekf.predict(gyro, accel, dt) {
                PredictOutcome::Propagated => propagated += 1,
                PredictOutcome::Reset(_) => resets += 1,
                PredictOutcome::Rejected(_) => {}
            }
            assert_sane(&ekf, "predict");
            if rng.next_u64().is_multiple_of(3) {
                let o = ekf.update_flow([rng.value(0.0, 5.0), rng.value(0.0, 5.0)], rng.value(0.2, 0.3));
                fused += o.is_used() as usize;
                resets += matches!(o, UpdateOutcome::Reset(_)) as usize;
                assert_sane(&ekf, "flow");
            }
            if rng.next_u64().is_multiple_of(3) {
                let o = ekf.update_range_down(rng.value(1.0, 3.0));
                fused += o.is_used() as usize;
                resets += matches!(o, UpdateOutcome::Reset(_)) as usize;
                assert_sane(&ekf, "range");
            }
        }
        // Good data afterwards: hover at 1 m, level, at rest.
        for k in 0..4000u32 {
            let _ = ekf.predict([0.0; 3], [0.0, 0.0, 9.8], 0.005);
            if k.is_multiple_of(4) {
                let _ = ekf.update_flow([0.0, 0.0], 0.05);
                let _ = ekf.update_range_down(1.0);
            }
        }
        let e = ekf.estimate();
        assert!((e.z_m - 1.0).abs() < 0.02, "seed {seed}: z {}", e.z_m);
        assert!(
            e.v_body_mps.iter().all(|v| v.abs() < 0.05),
            "seed {seed}: {:?}",
            e.v_body_mps
        );
        assert!(
            e.roll_rad.abs() < 0.02 && e.pitch_rad.abs() < 0.02,
            "seed {seed}: {e:?}"
        );
    }
    println!("fuzz: {propagated} propagations, {fused} fusions, {resets} self-resets");
    assert!(propagated > 5_000 && fused > 5_000 && resets > 100);
}
