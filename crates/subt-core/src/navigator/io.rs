//! The navigator's plain messages: what a host passes in each step ([`References`],
//! [`StepInput`]) and what it gets back ([`StepOutput`], its [`Command`] and [`Fallback`]).

use serde::{Deserialize, Serialize};

use super::latency::InputAges;
use crate::model::N_OBSTACLES;
use crate::ocp::planes::PlaneRows;
use crate::perception::{LaserScan, PointCloud, RangeReading};
use crate::solver::SolveReport;

/// References of one step, set by the mission layer.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct References {
    /// Altitude reference `z_r` [m].
    pub altitude_m: f64,
    /// Body-frame forward velocity reference `vx_r` [m/s].
    pub vx_mps: f64,
    /// Body-frame lateral velocity reference `vy_r` [m/s].
    pub vy_mps: f64,
    /// Route hint: the preferred direction of travel [rad], body frame, counter-clockwise
    /// positive (an operator's "take the left branch"); the heading correction then takes
    /// the free direction over the beams around it (`heading::free_direction_hinted`).
    /// `None`: the paper's law, unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub direction_hint_rad: Option<f64>,
}

/// Inputs of one control step (the slow-rate sensors; the IMU and flow go to `on_*`).
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// The newest 2D scan, if one arrived since the last step.
    pub scan: Option<&'a LaserScan>,
    /// The newest 3D lidar sweep, if one arrived since the last step. Used in `planes` mode
    /// (walls from the swept band, roof and floor from the footprint: see
    /// `navigator/planes.rs`); ignored in `paper-axes` mode, whose five axes stay the 2D
    /// scan's as in the paper.
    pub cloud: Option<PointCloud<'a>>,
    /// The newest upward range reading (z+), if any.
    pub range_up: Option<RangeReading>,
    /// Gyro z rate `w_z` [rad/s] for the heading filter (body, CCW positive).
    pub yaw_rate_rps: f64,
    /// An external state estimate `[z, vx, vy, vz, phi, theta]` (e.g. the flight
    /// controller's EKF); `None` uses the navigator's own estimator.
    pub estimate: Option<[f64; 6]>,
    /// References.
    pub references: References,
    /// How old each input is [s] (latency compensation, `navigator/latency.rs`); all 0 by
    /// default: used as if measured now.
    pub ages: InputAges,
}

/// The command to the attitude controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Command {
    /// Desired roll `phi_d` [rad].
    pub roll_rad: f64,
    /// Desired pitch `theta_d` [rad].
    pub pitch_rad: f64,
    /// Mass-normalized thrust `T` [m/s^2].
    pub thrust_mps2: f64,
    /// Yaw-rate reference [rad/s] (heading correction).
    pub yaw_rate_rps: f64,
}

impl Command {
    pub(super) fn is_finite(&self) -> bool {
        self.roll_rad.is_finite()
            && self.pitch_rad.is_finite()
            && self.thrust_mps2.is_finite()
            && self.yaw_rate_rps.is_finite()
    }
}

/// Why the step did not use the NMPC's answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fallback {
    /// The solver returned an error (non-finite parameter, backend failure).
    SolverError,
    /// The solver's answer was not finite.
    NonFiniteSolution,
    /// The state estimate was not finite.
    NonFiniteEstimate,
    /// The solver spent its time budget (`SolveStatus::OutOfTime`) before its answer was ready.
    OutOfTime,
    /// The solver spent its iteration budget (`SolveStatus::NotConverged`) on an answer that
    /// still violates the constraints by more than `navigator.max_unconverged_violation_m`
    /// (a not-converged but feasible answer is flown).
    NotConverged,
}

impl Fallback {
    /// Name as written in logs (`fallback` column).
    pub fn as_str(&self) -> &'static str {
        match self {
            Fallback::SolverError => "solver_error",
            Fallback::NonFiniteSolution => "non_finite_solution",
            Fallback::NonFiniteEstimate => "non_finite_estimate",
            Fallback::OutOfTime => "out_of_time",
            Fallback::NotConverged => "not_converged",
        }
    }

    /// The log name when the shifted previous plan was flown for this reason.
    pub fn held_plan_str(&self) -> &'static str {
        match self {
            Fallback::SolverError => "held_plan:solver_error",
            Fallback::NonFiniteSolution => "held_plan:non_finite_solution",
            Fallback::NonFiniteEstimate => "held_plan:non_finite_estimate",
            Fallback::OutOfTime => "held_plan:out_of_time",
            Fallback::NotConverged => "held_plan:not_converged",
        }
    }
}

/// What one step did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The command (always finite).
    pub command: Command,
    /// The five distances [m] (x+, x-, y+, y-, z+): what the OCP used in `paper-axes` mode;
    /// in `planes` mode computed the same way for the log only.
    pub distances_m: [f64; N_OBSTACLES],
    /// The constraint rows the K-plane OCP used (`perception.mode = "planes"`; walls, roof,
    /// floor); empty in `paper-axes` mode.
    pub planes: PlaneRows,
    /// The five distances perception measured in this step (`None`: no usable beam).
    pub measured_m: [Option<f64>; N_OBSTACLES],
    /// Free-space direction `psi_k` [rad], when the scan gave one.
    pub free_direction_rad: Option<f64>,
    /// Filtered heading `h` [rad].
    pub heading_rad: f64,
    /// The solver's report, when it returned one.
    pub report: Option<SolveReport>,
    /// Set when the command is not this step's NMPC answer, with the reason: the shifted
    /// previous plan (`held_plan`) or the braking fallback command.
    pub fallback: Option<Fallback>,
    /// The command is the next input of the last good plan, shifted (a failed or late solve
    /// within `navigator.plan_hold_steps` of it); `false` with a `fallback`: the brake.
    pub held_plan: bool,
    /// Whether the scan was rejected as uninterpretable.
    pub scan_rejected: bool,
}

impl StepOutput {
    /// The `fallback` column of the log: empty, the reason, or `held_plan:<reason>`.
    pub fn fallback_name(&self) -> &'static str {
        match (self.fallback, self.held_plan) {
            (None, _) => "",
            (Some(f), false) => f.as_str(),
            (Some(f), true) => f.held_plan_str(),
        }
    }
}
