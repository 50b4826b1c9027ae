//! Descent governor (`navigator.altitude_descent_rate_mps`): where the floor drops away under
//! the vehicle (a ledge, a dip in a cave floor), the altitude above it jumps up, and the OCP
//! would dive at its full tracking speed into floor its lidar may not see yet (an OS0's cone
//! below -45 deg hides a rise that is nearer ahead than it is below). The governor raises the
//! altitude reference by the floor's drop and lets that offset run out at the set rate, so
//! the vehicle follows the floor down gently; a floor that rises is followed at once.
//!
//! The floor's step is the change of the estimated altitude that its vertical velocity does
//! not explain (`z_k - z_{k-1} - (vz_{k-1} + vz_k) dt / 2`): a thrust mismatch, a climb or a
//! descent of the vehicle itself moves both and leaves the offset at 0.

/// The part of the offset [m] left to the tracking: the estimator's corrections and the range
/// noise move the altitude by millimetres a step, so a flat floor flies as without the
/// governor (every shipped flight but the lava tube's is bitwise unchanged).
const DEADBAND_M: f64 = 0.05;

#[derive(Debug, Clone, Default)]
pub(crate) struct DescentGovernor {
    /// How far [m] the floor is still taken to be above where it is.
    offset_m: f64,
    /// The last step's altitude and vertical velocity.
    last: Option<(f64, f64)>,
}

impl DescentGovernor {
    /// The offset [m] to add to the altitude reference this step (`rate_mps` 0: off), from
    /// the estimate's altitude `z_m` and vertical velocity `vz_mps`.
    pub(crate) fn update(&mut self, rate_mps: f64, z_m: f64, vz_mps: f64, dt_s: f64) -> f64 {
        if !(rate_mps > 0.0 && z_m.is_finite() && vz_mps.is_finite()) {
            *self = DescentGovernor::default();
            return 0.0;
        }
        if let Some((z0, vz0)) = self.last {
            let floor_drop_m = (z_m - z0) - 0.5 * (vz0 + vz_mps) * dt_s;
            self.offset_m = (self.offset_m + floor_drop_m - rate_mps * dt_s).max(0.0);
        }
        self.last = Some((z_m, vz_mps));
        self.offset_m()
    }

    /// The offset [m] of the last update (0 before one, or after a reset).
    pub(crate) fn offset_m(&self) -> f64 {
        (self.offset_m - DEADBAND_M).max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_floor_step_runs_out_at_the_rate_and_a_climb_does_not_count() {
        let mut g = DescentGovernor::default();
        assert_eq!(g.update(0.5, 1.5, 0.0, 0.25), 0.0);
        // the floor drops 1.25 m: offset 1.25 - 0.5 * 0.25, less the deadband
        let first = g.update(0.5, 2.75, 0.0, 0.25);
        assert!((first - (1.125 - DEADBAND_M)).abs() < 1e-12, "{first}");
        let second = g.update(0.5, 2.75, 0.0, 0.25);
        assert!((first - second - 0.125).abs() < 1e-12, "{second}");
        let third = g.update(0.5, 2.75, 0.0, 0.25);
        assert!((second - third - 0.125).abs() < 1e-12, "{third}");
        // the floor rising 2 m: the offset is gone at once, and never negative
        assert_eq!(g.update(0.5, 1.0, 0.0, 0.25), 0.0);
        // the vehicle itself climbing at 1.5 m/s (a thrust mismatch, a take-off) or
        // descending at 1 m/s over a level floor: explained by vz, never an offset (a slow
        // rate, so that a wrong explanation could not run out within a step)
        for vz in [1.5, -1.0] {
            let mut g = DescentGovernor::default();
            for k in 0..8 {
                let z = 3.0 + vz * 0.25 * k as f64;
                assert_eq!(g.update(0.1, z, vz, 0.25), 0.0, "vz {vz}, step {k}");
            }
        }
        // off, or a non-finite estimate: 0 and forgotten
        assert_eq!(g.update(0.0, 5.0, 0.0, 0.25), 0.0);
        assert_eq!(g.update(0.5, 5.0, 0.0, 0.25), 0.0, "no last step after a reset");
        assert_eq!(g.update(0.5, f64::NAN, 0.0, 0.25), 0.0);
    }
}
