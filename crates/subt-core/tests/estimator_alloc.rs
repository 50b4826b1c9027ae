//! `predict`, `update_flow`, `update_range_down`, `estimate` and the self-reset allocate
//! nothing: a counting global allocator (counting only on the test's own thread) sees zero
//! allocations over a flight's worth of calls, including refused, gated, re-initializing and
//! resetting ones.

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

use counting_alloc::counted;

use subt_core::estimator::{Ekf, EstimatorSettings, PredictOutcome, Prior, UpdateOutcome};

#[test]
fn predict_and_updates_do_not_allocate() {
    let mut ekf = Ekf::new(&EstimatorSettings::default(), 9.8).unwrap();
    ekf.reset(&Prior {
        z_m: 1.0,
        ..Default::default()
    })
    .unwrap();
    let hover = [0.0, 0.0, 9.8];
    let (mut fused, mut gated, mut rejected, mut reinit, mut resets) = (0, 0, 0, 0, 0);
    let mut tally = |o: UpdateOutcome| match o {
        UpdateOutcome::Fused { .. } => fused += 1,
        UpdateOutcome::Gated { .. } => gated += 1,
        UpdateOutcome::Rejected(_) => rejected += 1,
        UpdateOutcome::Reinitialized => reinit += 1,
        UpdateOutcome::Reset(_) => resets += 1,
    };
    let (sum, allocs) = counted(|| {
        let mut sum = 0.0;
        for k in 0..20_000usize {
            let wobble = 0.01 * ((k as f64) * 0.01).sin();
            let _ = ekf.predict([wobble, -wobble, 0.1 * wobble], hover, 0.005);
            let _ = ekf.predict([f64::NAN, 0.0, 0.0], hover, 0.005);
            let _ = ekf.predict([0.0; 3], hover, -1.0);
            if k.is_multiple_of(4) {
                // A flow that jumps to 2 m/s for a while: gated, then re-initialized (twice).
                let flow_x = if (12_000..13_000).contains(&k) {
                    2.0
                } else {
                    wobble
                };
                tally(ekf.update_flow([flow_x, 0.0], 0.05));
                tally(ekf.update_flow([f64::NAN, 0.0], 0.05));
                // A floor that rises by 0.5 m half-way: gated, then re-initialized.
                let range = if k < 10_000 { 1.0 } else { 0.5 };
                tally(ekf.update_range_down(if k.is_multiple_of(40) { 5.0 } else { range }));
                tally(ekf.update_range_down(f64::INFINITY));
            }
            if k == 15_000 {
                // An absurd gyro sample: the filter diverges (tilt) and resets itself.
                assert!(matches!(
                    ekf.predict([0.0, 30.0, 0.0], hover, 0.1),
                    PredictOutcome::Reset(_)
                ));
            }
            let e = ekf.estimate();
            sum += e.z_m + e.variance[0] + e.std()[4] + e.model_state()[1];
        }
        sum
    });
    assert!(sum.is_finite());
    assert_eq!(ekf.estimate().resets, 1);
    assert!(fused > 1000 && gated > 100 && rejected > 1000 && reinit >= 3 && resets == 0);
    assert_eq!(allocs, 0, "the filter allocated {allocs} times");
}
