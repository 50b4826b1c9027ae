//! Settings of the navigator (`[navigator]`): the per-solve parameters the paper fixes, the
//! unknown-sector rules, the fallback command and the altitude reference shaping of
//! [`crate::navigator::Navigator`]. Apart from `navigator.rs` so that [`crate::config`]
//! aggregates it without importing the navigator (which takes the whole `Settings`).

use serde::{Deserialize, Serialize};

use crate::settings_doc::{key, Allowed, KeyDoc, ANY_COUNT, NON_NEGATIVE, POSITIVE};

/// `(0, pi/2)`: a tilt whose tangent is finite and positive.
const TILT: Allowed = Allowed::open(0.0, std::f64::consts::FRAC_PI_2);
use crate::validate::{check_non_negative, check_positive, ConfigError};

/// Navigator settings: the per-solve parameters the paper fixes, and the fallbacks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NavigatorSettings {
    /// Safety distance `d_s` [m] of the collision constraints (paper Section 6: 1 m).
    pub safety_distance_m: f64,
    /// How long a sector whose beams all failed keeps its last distance (dead-reckoned with
    /// the estimated velocity) before it counts as `unknown_distance_m` [s].
    pub unknown_hold_s: f64,
    /// Distance used for a sector with no usable beam and no recent value [m] (free space).
    pub unknown_distance_m: f64,
    /// Fallback velocity gain [rad per m/s]: tilt against the velocity to brake.
    pub fallback_velocity_gain_rad_per_mps: f64,
    /// Fallback altitude gain [1/s^2] and vertical-velocity gain [1/s] of the thrust law.
    pub fallback_altitude_gain_per_s2: f64,
    /// See `fallback_altitude_gain_per_s2`.
    pub fallback_vertical_velocity_gain_per_s: f64,
    /// Integral gain `k_i` [1/s] of the altitude reference shaping: the OCP's `z_r` becomes
    /// `z_r + b`, `b' = k_i (z_r - z)`, so that a thrust mismatch (the OCP's hover is `T = g`)
    /// leaves no steady altitude offset; 0 turns it off (the paper's loop).
    pub altitude_integral_gain_per_s: f64,
    /// Largest `|b|` [m] of the altitude reference shaping.
    pub altitude_integral_limit_m: f64,
    /// The integrator runs only while `|vz|` is below this [m/s] (near a steady state), so
    /// that climbs and descents do not wind it up.
    pub altitude_integral_max_vz_mps: f64,
    /// Descent governor (`navigator/descent.rs`): where the floor drops away under the
    /// vehicle (a ledge, a dip in a cave), the altitude reference is raised by the drop and
    /// lowered back at this rate [m/s], so the vehicle follows the floor down gently instead
    /// of diving at the tracking's full speed into floor the lidar may not see yet; a rising
    /// floor is followed at once. 0 turns it off (the paper's loop).
    pub altitude_descent_rate_mps: f64,
    /// Gentle recovery (`planes` mode, docs/ocp_planes.md "Recovery"): the rate `w` [m/s] at
    /// which a row that braking cannot keep at its safety distance is pushed back out; 0 turns
    /// it off (such a row makes the OCP infeasible, its least-violating answer is flown).
    pub recovery_speed_mps: f64,
    /// Gentle recovery: the tilt [rad] of the backing-out reference manoeuvre (`a_w = g tan`).
    pub recovery_tilt_rad: f64,
    /// Gentle recovery: how far [m] the ramp stays below the reference manoeuvre's distance.
    pub recovery_margin_m: f64,
    /// After a solve that fails or runs out of time, the last good plan's next input (shifted
    /// by one stage per step) is flown for at most this many steps; then the braking fallback
    /// command. 0: brake at once.
    pub plan_hold_steps: usize,
    /// A solve that spends its iteration budget (`not_converged`) with a constraint violation
    /// above this [m] counts as failed: the held plan, then the brake. A feasible
    /// not-converged answer is flown.
    pub max_unconverged_violation_m: f64,
    /// Thrust-effectiveness estimate (`navigator/thrust_scale.rs`; cf. PX4's hover thrust
    /// estimator): time constant [s] of its filter; 0 turns it off (the paper's loop).
    pub thrust_scale_time_constant_s: f64,
    /// The part of `|k_hat - 1|` left to the altitude integrator (not corrected) [-].
    pub thrust_scale_deadband: f64,
    /// Largest correction `|s - 1|` of the sent thrust `T_ocp / s` [-] (issue 11's model
    /// mismatch goes to 30 %).
    pub thrust_scale_max_error: f64,
    /// The estimate learns only above this altitude [m] (on the floor the thrust does not
    /// accelerate the vehicle).
    pub thrust_scale_min_altitude_m: f64,
    /// Latency compensation (`navigator/latency.rs`): an input older than this [s] is
    /// predicted to now over this age only (its staleness is the host's to judge, as
    /// before); 0 turns the compensation off.
    pub max_compensated_age_s: f64,
    /// Wet walls: a sector that saw a near return and now sees no return at all (every
    /// beam a no-return) is held and dead-reckoned like an unknown sector, for this long
    /// [s] (at least `unknown_hold_s`) while it sees nothing, instead of read as free space
    /// (paper-axes mode); 0 turns it off. Default 0: it does not stop the measured wet-wall
    /// collisions (the heading correction turns toward the blank) and it also holds a
    /// sector that turns from a near wall into a long straight beyond the lidar's range in
    /// a bend (`crates/subt-sim/README.md`, "Faults"); 5 s is the value measured.
    pub vanished_hold_s: f64,
}

impl Default for NavigatorSettings {
    fn default() -> Self {
        NavigatorSettings {
            safety_distance_m: 1.0,
            unknown_hold_s: 1.0,
            unknown_distance_m: 10.0,
            fallback_velocity_gain_rad_per_mps: 0.3,
            fallback_altitude_gain_per_s2: 2.0,
            fallback_vertical_velocity_gain_per_s: 2.5,
            altitude_integral_gain_per_s: 0.2,
            altitude_integral_limit_m: 1.0,
            altitude_integral_max_vz_mps: 0.2,
            altitude_descent_rate_mps: 0.5,
            recovery_speed_mps: 0.5,
            recovery_tilt_rad: 0.15,
            recovery_margin_m: 0.05,
            plan_hold_steps: 10,
            max_unconverged_violation_m: 0.01,
            thrust_scale_time_constant_s: 1.0,
            thrust_scale_deadband: 0.03,
            thrust_scale_max_error: 0.3,
            thrust_scale_min_altitude_m: 0.3,
            max_compensated_age_s: 0.3,
            vanished_hold_s: 0.0,
        }
    }
}

impl NavigatorSettings {
    /// Key table of `[navigator]` (see [`crate::settings_doc`]).
    #[rustfmt::skip]
    pub const KEY_DOCS: &'static [KeyDoc] = &[
        key("safety_distance_m", "m", NON_NEGATIVE, "Safety distance `d_s` of the collision constraints (Section 6: 1 m)"),
        key("unknown_hold_s", "s", NON_NEGATIVE, "How long a sector with no usable beam keeps its last distance, dead-reckoned"),
        key("unknown_distance_m", "m", POSITIVE, "Distance of a sector with no usable beam and no recent value (free space)"),
        key("fallback_velocity_gain_rad_per_mps", "rad/(m/s)", NON_NEGATIVE, "Fallback command: tilt against the velocity to brake"),
        key("fallback_altitude_gain_per_s2", "1/s^2", NON_NEGATIVE, "Fallback command: altitude gain of the thrust law"),
        key("fallback_vertical_velocity_gain_per_s", "1/s", NON_NEGATIVE, "Fallback command: vertical-velocity gain of the thrust law"),
        key("altitude_integral_gain_per_s", "1/s", NON_NEGATIVE, "Integral gain `k_i` of the altitude reference shaping `z_r + b`, `b' = k_i (z_r - z)`; 0 = the paper's loop"),
        key("altitude_integral_limit_m", "m", NON_NEGATIVE, "Largest `|b|` of the altitude reference shaping"),
        key("altitude_integral_max_vz_mps", "m/s", NON_NEGATIVE, "The altitude integrator runs only while `|vz|` is below this"),
        key("altitude_descent_rate_mps", "m/s", NON_NEGATIVE, "Descent governor: a floor dropping away raises `z_r` by the drop, lowered back at this rate (followed down gently); 0 = off"),
        key("recovery_speed_mps", "m/s", NON_NEGATIVE, "Gentle recovery (planes mode): rate `w` at which a row braking cannot keep at `d_s` is pushed back out; 0 = off"),
        key("recovery_tilt_rad", "rad", TILT, "Gentle recovery: tilt of the backing-out manoeuvre (`a_w = g tan`)"),
        key("plan_hold_steps", "steps", ANY_COUNT, "After a failed or late solve: steps the last good plan (shifted) is flown before the braking fallback; 0 = brake at once"),
        key("recovery_margin_m", "m", NON_NEGATIVE, "Gentle recovery: how far the safety ramp stays below that manoeuvre's distance"),
        key("max_unconverged_violation_m", "m", NON_NEGATIVE, "A solve out of iterations whose answer violates the constraints by more than this counts as failed (held plan, then brake)"),
        key("thrust_scale_time_constant_s", "s", NON_NEGATIVE, "Thrust-effectiveness estimate `k_hat` (cf. PX4's hover thrust estimator): filter time constant; the sent thrust is `T_ocp / s`; 0 = off"),
        key("thrust_scale_deadband", "-", Allowed::closed(0.0, 1.0), "Part of `|k_hat - 1|` left to the altitude integrator: `s = 1 + dead(k_hat - 1)`"),
        key("thrust_scale_max_error", "-", Allowed::closed(0.0, 1.0), "Largest correction `|s - 1|` of the sent thrust"),
        key("thrust_scale_min_altitude_m", "m", NON_NEGATIVE, "The thrust estimate learns only above this altitude (on the floor thrust does not accelerate)"),
        key("vanished_hold_s", "s", NON_NEGATIVE, "Wet walls: a sector whose near return turns into no return at all is held (dead-reckoned) this long while it sees nothing, not read as free; 0 = off (default)"),
        key("max_compensated_age_s", "s", NON_NEGATIVE, "Latency compensation: inputs are predicted to now (state with the model and the commands flown since, distances with the velocity) over at most this age; 0 = off"),
    ];

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_non_negative("navigator.safety_distance_m", self.safety_distance_m)?;
        check_non_negative("navigator.unknown_hold_s", self.unknown_hold_s)?;
        check_positive("navigator.unknown_distance_m", self.unknown_distance_m)?;
        check_non_negative(
            "navigator.fallback_velocity_gain_rad_per_mps",
            self.fallback_velocity_gain_rad_per_mps,
        )?;
        check_non_negative(
            "navigator.fallback_altitude_gain_per_s2",
            self.fallback_altitude_gain_per_s2,
        )?;
        check_non_negative(
            "navigator.fallback_vertical_velocity_gain_per_s",
            self.fallback_vertical_velocity_gain_per_s,
        )?;
        check_non_negative(
            "navigator.altitude_integral_gain_per_s",
            self.altitude_integral_gain_per_s,
        )?;
        check_non_negative(
            "navigator.altitude_integral_limit_m",
            self.altitude_integral_limit_m,
        )?;
        check_non_negative(
            "navigator.altitude_integral_max_vz_mps",
            self.altitude_integral_max_vz_mps,
        )?;
        check_non_negative(
            "navigator.altitude_descent_rate_mps",
            self.altitude_descent_rate_mps,
        )?;
        check_non_negative("navigator.recovery_speed_mps", self.recovery_speed_mps)?;
        check_positive("navigator.recovery_tilt_rad", self.recovery_tilt_rad)?;
        if self.recovery_tilt_rad >= std::f64::consts::FRAC_PI_2 {
            return Err(ConfigError::bad(
                "navigator.recovery_tilt_rad",
                format!("must be below pi/2, got {}", self.recovery_tilt_rad),
            ));
        }
        check_non_negative("navigator.recovery_margin_m", self.recovery_margin_m)?;
        check_non_negative(
            "navigator.max_unconverged_violation_m",
            self.max_unconverged_violation_m,
        )?;
        check_non_negative(
            "navigator.thrust_scale_time_constant_s",
            self.thrust_scale_time_constant_s,
        )?;
        for (field, v) in [
            ("navigator.thrust_scale_deadband", self.thrust_scale_deadband),
            ("navigator.thrust_scale_max_error", self.thrust_scale_max_error),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(ConfigError::bad(field, format!("must be in [0, 1], got {v}")));
            }
        }
        check_non_negative(
            "navigator.thrust_scale_min_altitude_m",
            self.thrust_scale_min_altitude_m,
        )?;
        check_non_negative("navigator.max_compensated_age_s", self.max_compensated_age_s)?;
        check_non_negative("navigator.vanished_hold_s", self.vanished_hold_s)?;
        Ok(())
    }
}
