//! The mission of a real flight, driven by events rather than by a simulator's truth:
//!
//! ```text
//! idle --Engaged(true)--> takeoff --(|z - z_r| < tol)--> cruise --Return--> turn --(yaw
//!   turned by turn_angle)--> return (cruise back)
//! any flying phase --Land--> land --(z < landed_altitude)--> landed
//! any flying phase --Hold--> hover;  --Cruise--> resumes cruise (or return, if homebound)
//! any phase --Engaged(false)--> idle (the pilot or the autopilot took over)
//! ```
//!
//! `Engaged` is the adapter's verdict "armed and in the offboard mode" (PX4 OFFBOARD,
//! ArduCopter GUIDED_NOGPS). The simulator's mission (`crates/subt-sim/src/runner/mission.rs`)
//! has the same phases; its truth-based triggers (target reached, back home, on the ground)
//! map to the events `Return`/`Land`/`Hold` and can drive this machine.

use subt_core::navigator::References;

use crate::settings::OnboardSettings;

/// The mission's phase.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionPhase {
    /// Not engaged: neutral hover setpoints only, the NMPC's answer is not flown.
    Idle,
    /// Climbing to `z_r` at zero velocity reference.
    Takeoff,
    /// Outbound cruise at `vx_r`.
    Cruise,
    /// Turning back (the paper's `return`: yaw-rate override, zero velocity reference).
    Turn,
    /// Cruising back.
    Return,
    /// Holding at `z_r`, zero velocity reference.
    Hover,
    /// Descending.
    Land,
    /// Down after a landing.
    Landed,
}

impl MissionPhase {
    /// Name as written in the log (`mission_phase`, as the simulator's).
    pub fn as_str(&self) -> &'static str {
        match self {
            MissionPhase::Idle => "idle",
            MissionPhase::Takeoff => "takeoff",
            MissionPhase::Cruise => "cruise",
            MissionPhase::Turn => "turn",
            MissionPhase::Return => "return",
            MissionPhase::Hover => "hover",
            MissionPhase::Land => "land",
            MissionPhase::Landed => "landed",
        }
    }

    /// Whether the NMPC's command is flown (engaged and not landed).
    pub fn is_flying(&self) -> bool {
        !matches!(self, MissionPhase::Idle | MissionPhase::Landed)
    }
}

/// What moves the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionEvent {
    /// Armed and in the offboard mode (`true`), or not (`false`).
    Engaged(bool),
    /// Turn 180 deg and fly back (MAVLink MAV_CMD_NAV_RETURN_TO_LAUNCH).
    Return,
    /// Land (MAV_CMD_NAV_LAND).
    Land,
    /// Hold: hover in place.
    Hold,
    /// Resume the cruise.
    Cruise,
}

/// What the mission asks of the navigator this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOutput {
    /// References for `Navigator::step`.
    pub references: References,
    /// Yaw-rate command replacing the heading correction's [rad/s] (turn, land).
    pub yaw_rate_override_rps: Option<f64>,
}

/// The mission state machine.
#[derive(Debug, Clone)]
pub struct Mission {
    settings: OnboardSettings,
    phase: MissionPhase,
    engaged: bool,
    land_z_ref_m: f64,
    turned_rad: f64,
    homebound: bool,
}

impl Mission {
    /// A mission waiting in `idle`.
    pub fn new(settings: &OnboardSettings) -> Self {
        Mission {
            settings: settings.clone(),
            phase: MissionPhase::Idle,
            engaged: false,
            land_z_ref_m: settings.altitude_m,
            turned_rad: 0.0,
            homebound: false,
        }
    }

    /// The current phase.
    pub fn phase(&self) -> MissionPhase {
        self.phase
    }

    /// Applies one event; returns whether the phase changed.
    pub fn handle(&mut self, event: MissionEvent, z_m: Option<f64>) -> bool {
        let before = self.phase;
        let flying = self.phase.is_flying();
        match event {
            MissionEvent::Engaged(true) => {
                if !self.engaged {
                    self.phase = MissionPhase::Takeoff;
                    self.homebound = false;
                }
                self.engaged = true;
            }
            MissionEvent::Engaged(false) => {
                self.engaged = false;
                self.phase = MissionPhase::Idle;
            }
            MissionEvent::Return if flying && self.phase != MissionPhase::Land && !self.homebound => {
                self.phase = MissionPhase::Turn;
                self.turned_rad = 0.0;
                self.homebound = true;
            }
            MissionEvent::Land if flying => {
                if self.phase != MissionPhase::Land {
                    self.land_z_ref_m = z_m
                        .filter(|z| z.is_finite())
                        .unwrap_or(self.settings.altitude_m)
                        .min(self.settings.altitude_m);
                }
                self.phase = MissionPhase::Land;
            }
            MissionEvent::Hold if flying && self.phase != MissionPhase::Land => {
                self.phase = MissionPhase::Hover
            }
            MissionEvent::Cruise if self.phase == MissionPhase::Hover => {
                self.phase = if self.homebound {
                    MissionPhase::Return
                } else {
                    MissionPhase::Cruise
                };
            }
            _ => {}
        }
        self.phase != before
    }

    /// Advances the phase by one step: `z_m` is the altitude (None: unknown), `yaw_rate_rps`
    /// the gyro z rate (CCW) over `dt_s`.
    pub fn update(&mut self, z_m: Option<f64>, yaw_rate_rps: f64, dt_s: f64) -> MissionOutput {
        let s = &self.settings;
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 { dt_s } else { 0.0 };
        match self.phase {
            MissionPhase::Takeoff => {
                if matches!(z_m, Some(z) if (z - s.altitude_m).abs() < s.takeoff_tolerance_m) {
                    self.phase = MissionPhase::Cruise;
                }
            }
            MissionPhase::Turn => {
                if yaw_rate_rps.is_finite() {
                    self.turned_rad += yaw_rate_rps * dt_s;
                }
                if self.turned_rad.abs() >= s.turn_angle_deg.to_radians() {
                    self.phase = MissionPhase::Return;
                }
            }
            MissionPhase::Land => {
                self.land_z_ref_m = (self.land_z_ref_m - s.land_descent_rate_mps * dt_s).max(0.0);
                if self.land_z_ref_m <= 0.0 && matches!(z_m, Some(z) if z < s.landed_altitude_m) {
                    self.phase = MissionPhase::Landed;
                }
            }
            _ => {}
        }
        self.output()
    }

    /// The references of the current phase.
    pub fn output(&self) -> MissionOutput {
        let s = &self.settings;
        let (altitude_m, vx_mps, yaw) = match self.phase {
            MissionPhase::Cruise | MissionPhase::Return => (s.altitude_m, s.velocity_mps, None),
            MissionPhase::Turn => (s.altitude_m, 0.0, Some(s.turn_rate_rps)),
            MissionPhase::Idle | MissionPhase::Takeoff | MissionPhase::Hover => (s.altitude_m, 0.0, None),
            MissionPhase::Land | MissionPhase::Landed => (self.land_z_ref_m, 0.0, Some(0.0)),
        };
        MissionOutput {
            references: References {
                altitude_m,
                vx_mps,
                vy_mps: 0.0,
            },
            yaw_rate_override_rps: yaw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_mission_before_engaged_then_takeoff_cruise_return() {
        let s = OnboardSettings::default();
        let mut m = Mission::new(&s);
        for _ in 0..10 {
            m.update(Some(0.0), 0.0, 0.05);
        }
        assert_eq!(m.phase(), MissionPhase::Idle);
        assert!(!m.handle(MissionEvent::Return, Some(0.0)));
        assert!(m.handle(MissionEvent::Engaged(true), Some(0.0)));
        assert_eq!(m.phase(), MissionPhase::Takeoff);
        assert_eq!(m.update(Some(0.5), 0.0, 0.05).references.vx_mps, 0.0);
        let out = m.update(Some(0.95), 0.0, 0.05);
        assert_eq!(m.phase(), MissionPhase::Cruise);
        assert_eq!(out.references.vx_mps, 0.5);
        m.handle(MissionEvent::Return, Some(1.0));
        assert_eq!(m.phase(), MissionPhase::Turn);
        let mut steps = 0;
        while m.phase() == MissionPhase::Turn {
            let out = m.update(Some(1.0), 0.5, 0.05);
            assert!(out.yaw_rate_override_rps.is_some() || m.phase() == MissionPhase::Return);
            steps += 1;
            assert!(steps < 1000);
        }
        // pi / (0.5 rad/s * 0.05 s) = 125.7 steps
        assert!((125..=127).contains(&steps), "{steps}");
        assert_eq!(m.update(Some(1.0), 0.0, 0.05).references.vx_mps, 0.5);
        // a second return while homebound is ignored
        assert!(!m.handle(MissionEvent::Return, Some(1.0)));
    }

    #[test]
    fn hold_land_and_disengage() {
        let s = OnboardSettings::default();
        let mut m = Mission::new(&s);
        m.handle(MissionEvent::Engaged(true), Some(0.0));
        m.update(Some(1.0), 0.0, 0.05);
        m.handle(MissionEvent::Hold, Some(1.0));
        assert_eq!(m.update(Some(1.0), 0.0, 0.05).references.vx_mps, 0.0);
        m.handle(MissionEvent::Cruise, Some(1.0));
        assert_eq!(m.phase(), MissionPhase::Cruise);
        m.handle(MissionEvent::Land, Some(1.0));
        let mut z_ref = 1.0;
        for _ in 0..200 {
            z_ref = m.update(Some(0.1), 0.0, 0.05).references.altitude_m;
        }
        assert_eq!(z_ref, 0.0);
        assert_eq!(m.phase(), MissionPhase::Landed);
        m.handle(MissionEvent::Engaged(false), Some(0.1));
        assert_eq!(m.phase(), MissionPhase::Idle);
    }
}
