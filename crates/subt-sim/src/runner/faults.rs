//! Faults of the loop itself (`[faults]` of a scenario file) and the fault counts of a run
//! (`metrics.json` `faults`).
//!
//! The sensors' and the plant's faults are keys of their own sections (`[sensors.*]`,
//! `[plant]`; `crates/subt-sim/README.md`, "Faults", lists them all). Here:
//!
//! - **A control period that jitters** (`control_period_jitter_s`,
//!   `control_period_jitter`): every control step holds its command for `Ts + e` instead of
//!   `Ts`, `e` uniform in `[-j, j]` or normal with standard deviation `j` (cut at `3 j`), drawn
//!   from the stream [`JITTER_STREAM`] of the run seed; the period never goes below
//!   `MIN_PERIOD_FRACTION Ts`. The plant integrates the jittered period in sub-steps of at most
//!   `1 / integration_rate_hz`, the sensors see the true times, and the navigator is still told
//!   the nominal `Ts` (it has no clock of its own: a flight computer whose timer jitters).
//! - **A solver given too little time**: `solver_max_iterations` caps the active backend's
//!   iterations (`solver.sqp.max_iterations`, or `solver.open.max_inner_iterations` for the
//!   OpEn backends): deterministic, independent of the machine. `solver_max_time_us` sets the
//!   active backend's wall-clock budget `max_time_us` and turns on `run.wall_clock_budget`: as
//!   on a vehicle, but the flight then depends on the load of the machine (not bitwise
//!   repeatable). Both are applied to the controller's settings when the scenario is read, so
//!   the effective `scenario.toml` shows them in `[controller.solver.*]` too.
//!
//! Off by default (`j = 0`, caps 0): with every `[faults]` key at its default a run is bitwise
//! the run without the section.

use serde::{Deserialize, Serialize};
use subt_core::solver::SolverBackend;
use subt_core::validate::check_non_negative;
use subt_core::Settings;

use super::scenario::RunSpec;
use crate::error::SimError;
use crate::rng::SimRng;
use crate::sensors::SensorFaultCounts;

/// Stream of the control-period jitter ("JITT"), beside the sensors' and the wind's streams.
pub const JITTER_STREAM: u64 = 0x4A49_5454;

/// The shortest jittered period, as a fraction of `Ts`.
pub const MIN_PERIOD_FRACTION: f64 = 0.1;

/// Largest jitter, as a fraction of `Ts` (`control_period_jitter_s <= 0.5 Ts`).
pub const MAX_JITTER_FRACTION: f64 = 0.5;

/// Largest iteration cap `solver_max_iterations` may set.
pub const MAX_SOLVER_ITERATIONS: usize = 1_000_000;

/// How the control period's jitter is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum JitterDistribution {
    /// Uniform in `[-j, j]`.
    #[default]
    Uniform,
    /// Normal with standard deviation `j`, cut at `+-3 j`.
    Normal,
}

/// The loop's faults (`[faults]`), all off by default.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LoopFaults {
    /// Jitter of the control period `j`, s, in `[0, 0.5 Ts]` (0: every period is `Ts`).
    pub control_period_jitter_s: f64,
    /// Its distribution: `uniform` (in `[-j, j]`, default) or `normal` (std `j`).
    pub control_period_jitter: JitterDistribution,
    /// Iteration cap of the active solver backend, `0..=1000000` (0: the controller's own).
    pub solver_max_iterations: usize,
    /// Wall-clock budget of the active backend, us (0: the controller's own); turns on
    /// `run.wall_clock_budget`.
    pub solver_max_time_us: u64,
}

impl LoopFaults {
    /// Checks every field against the control period `ts_s`; errors name `faults.<field>`.
    pub fn validate(&self, ts_s: f64) -> Result<(), SimError> {
        let j = self.control_period_jitter_s;
        check_non_negative("faults.control_period_jitter_s", j)?;
        if j > MAX_JITTER_FRACTION * ts_s {
            return Err(SimError::bad(
                "faults.control_period_jitter_s",
                format!(
                    "must be at most {MAX_JITTER_FRACTION} Ts = {} s, got {j}",
                    MAX_JITTER_FRACTION * ts_s
                ),
            ));
        }
        if self.solver_max_iterations > MAX_SOLVER_ITERATIONS {
            return Err(SimError::bad(
                "faults.solver_max_iterations",
                format!(
                    "must be in 0..={MAX_SOLVER_ITERATIONS}, got {}",
                    self.solver_max_iterations
                ),
            ));
        }
        Ok(())
    }

    /// Puts the solver caps into the controller's settings (the active backend's) and turns
    /// on the wall-clock budget when `solver_max_time_us` is set. Idempotent.
    pub fn apply_to_solver(&self, controller: &mut Settings, run: &mut RunSpec) {
        let solver = &mut controller.solver;
        let sqp = solver.backend == SolverBackend::Sqp;
        if self.solver_max_iterations > 0 {
            if sqp {
                solver.sqp.max_iterations = self.solver_max_iterations;
            } else {
                solver.open.max_inner_iterations = self.solver_max_iterations;
            }
        }
        if self.solver_max_time_us > 0 {
            if sqp {
                solver.sqp.max_time_us = self.solver_max_time_us;
            } else {
                solver.open.max_time_us = self.solver_max_time_us;
            }
            run.wall_clock_budget = true;
        }
    }
}

/// What the control period did in a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ControlPeriodCounts {
    /// Steps whose period was jittered.
    pub jittered_steps: u64,
    /// Shortest period flown, s (`Ts` without jitter).
    pub min_period_s: f64,
    /// Longest period flown, s.
    pub max_period_s: f64,
}

impl ControlPeriodCounts {
    /// No jitter: every period `ts_s`.
    pub fn nominal(ts_s: f64) -> Self {
        ControlPeriodCounts {
            jittered_steps: 0,
            min_period_s: ts_s,
            max_period_s: ts_s,
        }
    }
}

/// Every fault count of a run (`metrics.json` `faults`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FaultMetrics {
    /// The sum of every sensor event below (beams, readings, samples, scans, bias steps) and
    /// of the jittered steps: 0 when no fault was active.
    pub faults_injected: u64,
    /// Per sensor.
    #[serde(flatten)]
    pub sensors: SensorFaultCounts,
    /// The control period.
    pub control_period: ControlPeriodCounts,
}

impl FaultMetrics {
    /// The counts of a run.
    pub fn new(sensors: SensorFaultCounts, control_period: ControlPeriodCounts) -> Self {
        FaultMetrics {
            faults_injected: sensors.total() + control_period.jittered_steps,
            sensors,
            control_period,
        }
    }
}

/// The loop's clock: each step's time and the period its command is held. Without jitter
/// the times are `k Ts` and every period `Ts` in the same sub-steps as before the faults
/// existed (bitwise).
#[derive(Debug, Clone)]
pub(crate) struct ControlClock {
    ts_s: f64,
    substeps: usize,
    substep_s: f64,
    integration_rate_hz: f64,
    jitter_s: f64,
    distribution: JitterDistribution,
    rng: SimRng,
    now_s: f64,
    counts: ControlPeriodCounts,
}

impl ControlClock {
    /// The clock of a loop at `ts_s` whose plant integrates at `integration_rate_hz`.
    pub(crate) fn new(ts_s: f64, integration_rate_hz: f64, faults: &LoopFaults, seed: u64) -> Self {
        let substeps = (ts_s * integration_rate_hz).ceil().max(1.0) as usize;
        ControlClock {
            ts_s,
            substeps,
            substep_s: ts_s / substeps as f64,
            integration_rate_hz,
            jitter_s: faults.control_period_jitter_s,
            distribution: faults.control_period_jitter,
            rng: SimRng::new(seed, JITTER_STREAM),
            now_s: 0.0,
            counts: ControlPeriodCounts::nominal(ts_s),
        }
    }

    /// Simulated time of control step `step_index`, s.
    pub(crate) fn time_s(&self, step_index: u64) -> f64 {
        if self.jitter_s > 0.0 {
            self.now_s
        } else {
            step_index as f64 * self.ts_s
        }
    }

    /// The period of the step starting now as `(sub-steps, sub-step length)`; moves the
    /// clock to its end.
    pub(crate) fn next_period(&mut self) -> (usize, f64) {
        if self.jitter_s <= 0.0 {
            return (self.substeps, self.substep_s);
        }
        let j = self.jitter_s;
        let e = match self.distribution {
            JitterDistribution::Uniform => (2.0 * self.rng.uniform() - 1.0) * j,
            JitterDistribution::Normal => self.rng.normal(j).clamp(-3.0 * j, 3.0 * j),
        };
        let period = (self.ts_s + e).max(MIN_PERIOD_FRACTION * self.ts_s);
        let c = &mut self.counts;
        c.jittered_steps += 1;
        c.min_period_s = c.min_period_s.min(period);
        c.max_period_s = c.max_period_s.max(period);
        self.now_s += period;
        let n = (period * self.integration_rate_hz).ceil().max(1.0) as usize;
        (n, period / n as f64)
    }

    /// What the period did so far.
    pub(crate) fn counts(&self) -> ControlPeriodCounts {
        self.counts
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn without_jitter_the_clock_is_k_ts() {
        let mut c = ControlClock::new(0.05, 400.0, &LoopFaults::default(), 1);
        for k in 0..100 {
            assert_eq!(c.time_s(k), k as f64 * 0.05);
            assert_eq!(c.next_period(), (20, 0.05 / 20.0));
        }
        assert_eq!(c.counts().jittered_steps, 0);
    }

    #[test]
    fn jittered_periods_stay_in_their_band() {
        for distribution in [JitterDistribution::Uniform, JitterDistribution::Normal] {
            let faults = LoopFaults {
                control_period_jitter_s: 0.01,
                control_period_jitter: distribution,
                ..LoopFaults::default()
            };
            let mut c = ControlClock::new(0.05, 400.0, &faults, 3);
            let mut t = 0.0;
            for k in 0..1000 {
                assert!((c.time_s(k) - t).abs() < 1e-9);
                let (n, h) = c.next_period();
                let period = n as f64 * h;
                assert!((0.02 - 1e-12..=0.08 + 1e-12).contains(&period), "{period}");
                assert!(h <= 1.0 / 400.0 + 1e-15);
                t += period;
            }
            let counts = c.counts();
            assert_eq!(counts.jittered_steps, 1000);
            assert!(counts.max_period_s - counts.min_period_s > 0.015, "{counts:?}");
        }
    }

    #[test]
    fn bad_jitter_names_the_key() {
        let faults = LoopFaults {
            control_period_jitter_s: 0.03,
            ..LoopFaults::default()
        };
        let e = faults.validate(0.05).unwrap_err().to_string();
        assert!(e.contains("faults.control_period_jitter_s"), "{e}");
        assert!(faults.validate(0.06).is_ok());
    }
}
