//! The simulator's mission: `subt_onboard::Mission` (`crates/subt-onboard/src/mission.rs`,
//! the one state machine `subt fly` also runs) with the simulator as its event source, and
//! what only the simulator needs: timed `[[command]]`s, `stop`, the `on_target`/`on_home`
//! actions, the target of the outbound leg.
//!
//! ```text
//! takeoff --(|z_est - z_r| < tol)--> cruise --(target reached | `return`)--> turn --(yaw turned
//!   by turn_angle)--> return --(back at the start)--> on_home action
//! any flying phase --`land`--> land --(z_ref = 0 and on the ground)--> landed (the run ends)
//! any flying phase but land --`hover`--> hover;  `cruise` resumes the leg it interrupted
//! any flying phase --`stop`--> done (the run ends)
//! ```
//!
//! Take-off tracks `z_r` with `vx_r = vy_r = 0`; cruise uses the `[reference] velocity`; the
//! heading-correction law of the navigator makes the yaw rate in every phase but the turn.
//! Progress along the path (`along_m`) is the simulator's truth (an operator's view of where
//! the vehicle is); the controller never sees it. A `return` is taken once per run; `land`
//! while landing keeps the descent going.
//!
//! **Route hints** (`[[mission.route]]`): inside a declared stretch of the world's path
//! (`from_along_m..=to_along_m`, e.g. around a junction), the operator points at the path
//! ahead: the hint is the direction of the chord from the vehicle's progress on the path to
//! the point `lookahead_m` further on (back along the path on the return leg), minus the
//! true yaw, i.e. a body-frame direction (`References::direction_hint_rad`; the heading
//! correction takes the free direction around it, `subt_core::heading`). Outside every
//! stretch, and without a path, there is no hint (the paper's law). Like the progress, this is
//! the operator's view of the truth; the navigator only ever sees a direction.

use serde::{Deserialize, Serialize};
use subt_onboard::mission::MissionConfig;
pub use subt_onboard::mission::MissionOutput;
use subt_onboard::MissionEvent;
pub use subt_onboard::MissionPhase;

pub use super::route::RouteStretch;
use super::route::{route_hint_rad, PathGeometry};
use crate::error::SimError;

/// What a `[[command]]` asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionAction {
    /// Turn back 180 deg (yaw-rate override) and cruise back to the start.
    Return,
    /// Descend and stop on the floor.
    Land,
    /// Hold position (zero velocity reference) at the reference altitude.
    Hover,
    /// Resume the outbound cruise.
    Cruise,
    /// End the run now.
    Stop,
}

impl MissionAction {
    /// Name as written in scenario files.
    pub fn as_str(&self) -> &'static str {
        match self {
            MissionAction::Return => "return",
            MissionAction::Land => "land",
            MissionAction::Hover => "hover",
            MissionAction::Cruise => "cruise",
            MissionAction::Stop => "stop",
        }
    }
}

/// A timed mission command (`[[command]] at = 40.0, action = "return"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionCommand {
    /// Simulated time at which it takes effect, s.
    pub at: f64,
    /// What to do.
    pub action: MissionAction,
}

/// Mission tolerances and end conditions (`[mission]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MissionSettings {
    /// Take-off ends when the estimated altitude is within this of `z_r`, m. Default 0.05.
    pub takeoff_tolerance_m: f64,
    /// Yaw rate of the turn of a `return`, rad/s (positive: to the left). Default 0.5.
    pub turn_rate_rps: f64,
    /// Angle of the turn of a `return`, degrees (integrated gyro z). Default 180.
    pub turn_angle_deg: f64,
    /// Arc length along the world's path that the outbound leg aims for, m (default: the
    /// path's end). Coverage is measured between the start and this point.
    pub target_along_m: Option<f64>,
    /// The target (or the start, on the way back) counts as reached within this, m.
    /// Default 1.5.
    pub arrival_margin_m: f64,
    /// What to do at the target: `stop` (default), `return`, `land` or `hover`.
    pub on_target: MissionAction,
    /// What to do back at the start after a `return`: `stop` (default), `land` or `hover`.
    pub on_home: MissionAction,
    /// Descent rate of the altitude reference while landing, m/s. Default 0.3.
    pub land_descent_rate_mps: f64,
    /// Bin length of the coverage measure along the path, m. Default 1.
    pub coverage_bin_m: f64,
    /// A position counts for coverage only this close to the path (horizontal), m.
    /// Default 3.
    pub coverage_max_off_path_m: f64,
    /// Stretches of the path with a route hint (`[[mission.route]]`; default none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub route: Vec<RouteStretch>,
}

impl Default for MissionSettings {
    fn default() -> Self {
        MissionSettings {
            takeoff_tolerance_m: 0.05,
            turn_rate_rps: 0.5,
            turn_angle_deg: 180.0,
            target_along_m: None,
            arrival_margin_m: 1.5,
            on_target: MissionAction::Stop,
            on_home: MissionAction::Stop,
            land_descent_rate_mps: 0.3,
            coverage_bin_m: 1.0,
            coverage_max_off_path_m: 3.0,
            route: Vec::new(),
        }
    }
}

impl MissionSettings {
    /// Checks every field; errors name it as `mission.<field>`.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = [
            ("mission.takeoff_tolerance_m", self.takeoff_tolerance_m),
            ("mission.turn_angle_deg", self.turn_angle_deg),
            ("mission.arrival_margin_m", self.arrival_margin_m),
            ("mission.land_descent_rate_mps", self.land_descent_rate_mps),
            ("mission.coverage_bin_m", self.coverage_bin_m),
            ("mission.coverage_max_off_path_m", self.coverage_max_off_path_m),
        ];
        for (field, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(SimError::bad(field, format!("must be finite and > 0, got {v}")));
            }
        }
        if !(self.turn_rate_rps.is_finite() && self.turn_rate_rps != 0.0) {
            return Err(SimError::bad(
                "mission.turn_rate_rps",
                format!("must be finite and non-zero, got {}", self.turn_rate_rps),
            ));
        }
        if let Some(t) = self.target_along_m {
            if !(t.is_finite() && t > 0.0) {
                return Err(SimError::bad(
                    "mission.target_along_m",
                    format!("must be finite and > 0, got {t}"),
                ));
            }
        }
        for (k, r) in self.route.iter().enumerate() {
            r.validate(k)?;
        }
        if self.on_target == MissionAction::Cruise {
            return Err(SimError::bad("mission.on_target", "cannot be `cruise`"));
        }
        if matches!(self.on_home, MissionAction::Cruise | MissionAction::Return) {
            return Err(SimError::bad("mission.on_home", "must be stop, land or hover"));
        }
        Ok(())
    }
}

/// What the mission sees each control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionInput {
    /// Simulated time, s.
    pub t_s: f64,
    /// Estimated altitude above the floor, m.
    pub z_est_m: f64,
    /// Mean gyro z rate over the last control period, rad/s.
    pub gyro_z_rps: f64,
    /// Time since the previous control step, s.
    pub dt_s: f64,
    /// Progress along the world's path, m (`None` without a path).
    pub along_m: Option<f64>,
    /// Whether the vehicle rests on the floor.
    pub on_ground: bool,
    /// True yaw, rad, counter-clockwise from world +x (for the route hint: the operator
    /// turns the path's direction into a body-frame one).
    pub yaw_rad: f64,
}

/// The simulator's mission: the one state machine of `subt_onboard::Mission`
/// (`crates/subt-onboard/src/mission.rs`) with the simulator as its event source. Engaged
/// from the start (take-off); each step, in this order: the due `[[command]]`s, the ground
/// contact, then either the truth-based trigger of the phase (cruise: the target reached ->
/// `on_target`; return: back at the start -> `on_home`) or the machine's own transition
/// (take-off altitude, the turn's angle, touchdown): one phase change per step.
#[derive(Debug, Clone)]
pub struct Mission {
    inner: subt_onboard::Mission,
    commands: Vec<MissionCommand>,
    next_command: usize,
    arrival_margin_m: f64,
    on_target: MissionAction,
    on_home: MissionAction,
    start_along_m: Option<f64>,
    target_along_m: Option<f64>,
    route: Vec<RouteStretch>,
    path: PathGeometry,
}

impl Mission {
    /// A mission starting in take-off (`commands` in any order); `start_along_m`
    /// and `path_length_m` come from the world's path (`None` without one), `path_world_m`
    /// is that path (empty without one; the route hints need it).
    pub fn new(
        settings: &MissionSettings,
        commands: &[MissionCommand],
        altitude_m: f64,
        velocity_mps: [f64; 2],
        start_along_m: Option<f64>,
        path_length_m: Option<f64>,
        path_world_m: &[[f64; 3]],
    ) -> Self {
        let mut commands = commands.to_vec();
        commands.sort_by(|a, b| a.at.total_cmp(&b.at));
        let mut inner = subt_onboard::Mission::with_config(MissionConfig {
            altitude_m,
            velocity_mps,
            takeoff_tolerance_m: settings.takeoff_tolerance_m,
            turn_rate_rps: settings.turn_rate_rps,
            turn_angle_deg: settings.turn_angle_deg,
            land_descent_rate_mps: settings.land_descent_rate_mps,
            // landed is the plant's ground contact, not an altitude
            landed_altitude_m: None,
        });
        inner.handle(MissionEvent::Engaged(true), None);
        Mission {
            inner,
            commands,
            next_command: 0,
            arrival_margin_m: settings.arrival_margin_m,
            on_target: settings.on_target,
            on_home: settings.on_home,
            start_along_m,
            target_along_m: settings.target_along_m.or(path_length_m),
            route: settings.route.clone(),
            path: PathGeometry::new(path_world_m),
        }
    }

    /// The route hint for this step \[rad\], body frame: inside a `[[mission.route]]`
    /// stretch, the bearing of the path ahead minus the true yaw; otherwise `None`. No
    /// allocation.
    pub fn route_hint_rad(&self, input: &MissionInput) -> Option<f64> {
        let along = input.along_m?;
        route_hint_rad(
            &self.route,
            &self.path,
            along,
            self.inner.homebound(),
            input.yaw_rad,
        )
    }

    /// The current phase.
    pub fn phase(&self) -> MissionPhase {
        self.inner.phase()
    }

    /// Whether a `return` has been started.
    pub fn returned(&self) -> bool {
        self.inner.homebound()
    }

    /// Where the outbound leg aims, m along the path.
    pub fn target_along_m(&self) -> Option<f64> {
        self.target_along_m
    }

    /// Advances the state machine and gives this step's references.
    pub fn update(&mut self, input: &MissionInput) -> MissionOutput {
        let hint = self.route_hint_rad(input);
        self.inner.set_direction_hint(hint);
        while let Some(c) = self.commands.get(self.next_command) {
            if c.at > input.t_s + 1e-9 {
                break;
            }
            self.next_command += 1;
            self.apply(c.action, input);
        }
        self.inner
            .handle(MissionEvent::OnGround(input.on_ground), Some(input.z_est_m));
        if let Some(action) = self.arrival(input) {
            self.apply(action, input);
            return self.inner.output();
        }
        self.inner
            .update(Some(input.z_est_m), input.gyro_z_rps, input.dt_s)
    }

    /// The action of a truth-based arrival this step (the target in cruise, the start on
    /// the way back), if any.
    fn arrival(&self, input: &MissionInput) -> Option<MissionAction> {
        let along = input.along_m?;
        match self.inner.phase() {
            MissionPhase::Cruise => {
                let target = self.target_along_m?;
                (along >= target - self.arrival_margin_m).then_some(self.on_target)
            }
            MissionPhase::Return => {
                let start = self.start_along_m?;
                (along <= start + self.arrival_margin_m).then_some(self.on_home)
            }
            _ => None,
        }
    }

    fn apply(&mut self, action: MissionAction, input: &MissionInput) {
        let event = match action {
            MissionAction::Return => MissionEvent::Return,
            MissionAction::Land => MissionEvent::Land,
            MissionAction::Hover => MissionEvent::Hold,
            MissionAction::Cruise => MissionEvent::Cruise,
            MissionAction::Stop => MissionEvent::Stop,
        };
        self.inner.handle(event, Some(input.z_est_m));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn input(t_s: f64, z: f64, along: f64) -> MissionInput {
        MissionInput {
            t_s,
            z_est_m: z,
            gyro_z_rps: 0.0,
            dt_s: 0.05,
            along_m: Some(along),
            on_ground: false,
            yaw_rad: 0.0,
        }
    }

    #[test]
    fn takeoff_then_cruise_then_stop_at_the_target() {
        let mut m = Mission::new(
            &MissionSettings::default(),
            &[],
            1.0,
            [0.5, 0.0],
            Some(2.0),
            Some(60.0),
            &[],
        );
        let out = m.update(&input(0.0, 0.3, 2.0));
        assert_eq!(m.phase(), MissionPhase::Takeoff);
        assert_eq!(out.references.vx_mps, 0.0);
        let out = m.update(&input(3.0, 0.98, 2.0));
        assert_eq!(m.phase(), MissionPhase::Cruise);
        assert_eq!(out.references.vx_mps, 0.5);
        m.update(&input(100.0, 1.0, 59.0));
        assert_eq!(m.phase(), MissionPhase::Done);
    }

    #[test]
    fn return_turns_by_the_gyro_then_cruises_home() {
        let cmd = [MissionCommand {
            at: 10.0,
            action: MissionAction::Return,
        }];
        let mut m = Mission::new(
            &MissionSettings::default(),
            &cmd,
            1.0,
            [0.5, 0.0],
            Some(2.0),
            None,
            &[],
        );
        m.update(&input(5.0, 1.0, 5.0));
        let out = m.update(&input(10.0, 1.0, 7.0));
        assert_eq!(m.phase(), MissionPhase::Turn);
        assert_eq!(out.yaw_rate_override_rps, Some(0.5));
        assert_eq!(out.references.vx_mps, 0.0);
        let mut t = 10.0;
        while m.phase() == MissionPhase::Turn && t < 30.0 {
            t += 0.05;
            m.update(&MissionInput {
                gyro_z_rps: 0.5,
                ..input(t, 1.0, 7.0)
            });
        }
        // pi / 0.5 rad/s = 6.3 s
        assert!((t - 16.3).abs() < 0.1, "turn took until {t}");
        assert_eq!(m.phase(), MissionPhase::Return);
        m.update(&input(t + 1.0, 1.0, 3.0));
        assert_eq!(m.phase(), MissionPhase::Done);
    }

    #[test]
    fn land_descends_and_ends_on_the_ground() {
        let cmd = [MissionCommand {
            at: 1.0,
            action: MissionAction::Land,
        }];
        let mut m = Mission::new(
            &MissionSettings::default(),
            &cmd,
            1.0,
            [0.5, 0.0],
            None,
            None,
            &[],
        );
        let out = m.update(&input(1.0, 1.0, 0.0));
        assert_eq!(m.phase(), MissionPhase::Land);
        assert!(out.references.altitude_m < 1.0);
        for k in 0..100 {
            m.update(&input(1.0 + k as f64 * 0.05, 0.4, 0.0));
        }
        assert_eq!(m.phase(), MissionPhase::Land);
        m.update(&MissionInput {
            on_ground: true,
            ..input(7.0, 0.35, 0.0)
        });
        assert_eq!(m.phase(), MissionPhase::Landed);
    }

    #[test]
    fn route_hint_points_at_the_path_ahead_inside_its_stretch_only() {
        // east 20 m, then north 20 m: a left turn at along 20
        let path = [[0.0, 0.0, 1.0], [20.0, 0.0, 1.0], [20.0, 20.0, 1.0]];
        let settings = MissionSettings {
            route: vec![RouteStretch {
                from_along_m: 15.0,
                to_along_m: 25.0,
                lookahead_m: 5.0,
            }],
            ..MissionSettings::default()
        };
        settings.validate().unwrap();
        let mut m = Mission::new(&settings, &[], 1.0, [0.5, 0.0], Some(0.0), Some(40.0), &path);
        let out = m.update(&input(0.0, 0.5, 16.0));
        assert_eq!(m.phase(), MissionPhase::Takeoff);
        assert_eq!(out.references.direction_hint_rad, None, "no hint in take-off");
        m.update(&input(0.0, 1.0, 16.0));
        assert_eq!(m.phase(), MissionPhase::Cruise);
        let hint = |m: &mut Mission, along: f64, yaw: f64| {
            m.update(&MissionInput {
                yaw_rad: yaw,
                ..input(1.0, 1.0, along)
            })
            .references
            .direction_hint_rad
        };
        assert_eq!(hint(&mut m, 10.0, 0.0), None, "before the stretch");
        // at 20 (the corner): the chord to (20, 5) points north
        assert!((hint(&mut m, 20.0, 0.0).unwrap() - FRAC_PI_2).abs() < 1e-12);
        // at 17.5: chord from (17.5, 0) to (20, 2.5), 45 deg; yawed 30 deg left already: 15 deg
        let h = hint(&mut m, 17.5, 30f64.to_radians()).unwrap();
        assert!((h - 15f64.to_radians()).abs() < 1e-12, "{}", h.to_degrees());
        // body frame wraps: yaw 170 deg, path north: -80 deg
        let h = hint(&mut m, 22.0, 170f64.to_radians()).unwrap();
        assert!((h + 80f64.to_radians()).abs() < 1e-12, "{}", h.to_degrees());
        assert_eq!(hint(&mut m, 30.0, 0.0), None, "after the stretch");
        // no path: no hint
        let mut m = Mission::new(&settings, &[], 1.0, [0.5, 0.0], None, None, &[]);
        m.update(&input(0.0, 1.0, 16.0));
        assert_eq!(hint(&mut m, 20.0, 0.0), None);
    }
}
