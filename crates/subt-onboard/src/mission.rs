//! The one mission state machine, driven by events rather than by anybody's truth:
//!
//! ```text
//! idle --Engaged(true)--> takeoff --(|z - z_r| < tol)--> cruise --Return--> turn --(yaw
//!   turned by turn_angle)--> return (cruise back)
//! any flying phase --Land--> land --(z_ref = 0 and on the ground)--> landed
//! any flying phase but land --Hold--> hover;  --Cruise--> resumes cruise (or return, if homebound)
//! any flying phase --Stop--> done
//! any phase --Engaged(false)--> idle (the pilot or the autopilot took over)
//! ```
//!
//! `Engaged` is the adapter's verdict "armed and in the offboard mode" (PX4 OFFBOARD,
//! ArduCopter GUIDED_NOGPS); `subt fly` (`crates/subt-mavlink/src/flight.rs`) sends it and
//! the MAVLink mission commands (`Return`, `Land`, `Hold`, `Cruise`). The simulator
//! (`crates/subt-sim/src/runner/mission.rs`) is another event source: engaged from the start,
//! its timed `[[command]]`s and its truth-based triggers (target reached, back home) become
//! `Return`/`Land`/`Hold`/`Stop`, its ground contact `OnGround`.
//!
//! An operator's route hint ([`Mission::set_direction_hint`], "take the left branch": a
//! body-frame direction) rides on the references of the cruise and return legs only
//! (`References::direction_hint_rad`); none is set by default (the paper's law).
//!
//! "On the ground" after a landing is `z < landed_altitude_m` (when set) or a reported
//! [`MissionEvent::OnGround`]. [`Mission::update`] makes at most one phase change per step,
//! after the events of that step.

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
    /// Stopped (a `Stop` event: the simulator's run ends).
    Done,
}

impl MissionPhase {
    /// Name as written in the log (`mission_phase`, the simulator's and `subt fly`'s).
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
            MissionPhase::Done => "done",
        }
    }

    /// Whether the NMPC's command is flown (engaged, not landed, not stopped).
    pub fn is_flying(&self) -> bool {
        !matches!(
            self,
            MissionPhase::Idle | MissionPhase::Landed | MissionPhase::Done
        )
    }

    /// Whether the mission is over (landed or stopped).
    pub fn is_final(&self) -> bool {
        matches!(self, MissionPhase::Landed | MissionPhase::Done)
    }

    /// Whether the vehicle is meant to be flying clear of every surface (not idle, taking
    /// off, landing or landed).
    pub fn is_in_flight(&self) -> bool {
        !matches!(
            self,
            MissionPhase::Idle | MissionPhase::Takeoff | MissionPhase::Land | MissionPhase::Landed
        )
    }

    /// Whether this is the turn or the cruise back of a `return`.
    pub fn is_homebound(&self) -> bool {
        matches!(self, MissionPhase::Turn | MissionPhase::Return)
    }
}

/// What moves the mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MissionEvent {
    /// Armed and in the offboard mode (`true`), or not (`false`).
    Engaged(bool),
    /// Turn 180 deg and fly back (MAVLink MAV_CMD_NAV_RETURN_TO_LAUNCH); once per mission.
    Return,
    /// Land (MAV_CMD_NAV_LAND).
    Land,
    /// Hold: hover in place.
    Hold,
    /// Resume the cruise after a hold.
    Cruise,
    /// End the mission now (the simulator's `stop`).
    Stop,
    /// Whether the vehicle rests on the ground (a landing detector; the simulator's contact).
    OnGround(bool),
}

/// What the mission asks of the navigator this step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionOutput {
    /// References for `Navigator::step`.
    pub references: References,
    /// Yaw-rate command replacing the heading correction's [rad/s] (turn, land).
    pub yaw_rate_override_rps: Option<f64>,
}

/// The mission's references and tolerances (from [`OnboardSettings`] for `subt fly`, from
/// the scenario's `[reference]` and `[mission]` for the simulator).
#[derive(Debug, Clone, PartialEq)]
pub struct MissionConfig {
    /// Altitude reference `z_r` of take-off and cruise [m].
    pub altitude_m: f64,
    /// Velocity references `[vx_r, vy_r]` of the cruise, heading frame [m/s].
    pub velocity_mps: [f64; 2],
    /// Take-off ends when the altitude is within this of `z_r` [m].
    pub takeoff_tolerance_m: f64,
    /// Yaw rate of the turn of a `return` [rad/s] (positive: CCW).
    pub turn_rate_rps: f64,
    /// Angle of the turn of a `return` [deg] (integrated gyro z).
    pub turn_angle_deg: f64,
    /// Descent rate of the altitude reference while landing [m/s].
    pub land_descent_rate_mps: f64,
    /// Below this altitude a landing counts as done [m]; `None`: only a reported
    /// [`MissionEvent::OnGround`] does.
    pub landed_altitude_m: Option<f64>,
}

impl From<&OnboardSettings> for MissionConfig {
    fn from(s: &OnboardSettings) -> Self {
        MissionConfig {
            altitude_m: s.altitude_m,
            velocity_mps: [s.velocity_mps, 0.0],
            takeoff_tolerance_m: s.takeoff_tolerance_m,
            turn_rate_rps: s.turn_rate_rps,
            turn_angle_deg: s.turn_angle_deg,
            land_descent_rate_mps: s.land_descent_rate_mps,
            landed_altitude_m: Some(s.landed_altitude_m),
        }
    }
}

/// The mission state machine.
#[derive(Debug, Clone)]
pub struct Mission {
    config: MissionConfig,
    phase: MissionPhase,
    engaged: bool,
    on_ground: bool,
    land_z_ref_m: f64,
    turned_rad: f64,
    homebound: bool,
    direction_hint_rad: Option<f64>,
}

impl Mission {
    /// A mission waiting in `idle`, with `subt fly`'s settings.
    pub fn new(settings: &OnboardSettings) -> Self {
        Self::with_config(MissionConfig::from(settings))
    }

    /// A mission waiting in `idle`.
    pub fn with_config(config: MissionConfig) -> Self {
        Mission {
            land_z_ref_m: config.altitude_m,
            config,
            phase: MissionPhase::Idle,
            engaged: false,
            on_ground: false,
            turned_rad: 0.0,
            homebound: false,
            direction_hint_rad: None,
        }
    }

    /// Sets (or clears, `None`) the operator's route hint \[rad\], body frame, counter-clockwise
    /// positive; the cruise and return legs pass it on (`References::direction_hint_rad`), a
    /// non-finite value counts as `None`.
    pub fn set_direction_hint(&mut self, hint_rad: Option<f64>) {
        self.direction_hint_rad = hint_rad.filter(|h| h.is_finite());
    }

    /// The current phase.
    pub fn phase(&self) -> MissionPhase {
        self.phase
    }

    /// Whether a `return` has been started (it stays so for the rest of the mission).
    pub fn homebound(&self) -> bool {
        self.homebound
    }

    /// The references and tolerances.
    pub fn config(&self) -> &MissionConfig {
        &self.config
    }

    /// Applies one event (`z_m`: the altitude now, for the start of a landing); returns
    /// whether the phase changed.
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
                        .unwrap_or(self.config.altitude_m)
                        .min(self.config.altitude_m);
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
            MissionEvent::Stop if flying => self.phase = MissionPhase::Done,
            MissionEvent::OnGround(on_ground) => self.on_ground = on_ground,
            _ => {}
        }
        self.phase != before
    }

    /// Advances the phase by one step: `z_m` is the altitude (None: unknown), `yaw_rate_rps`
    /// the gyro z rate (CCW) over `dt_s`.
    pub fn update(&mut self, z_m: Option<f64>, yaw_rate_rps: f64, dt_s: f64) -> MissionOutput {
        let c = &self.config;
        let dt_s = if dt_s.is_finite() && dt_s > 0.0 { dt_s } else { 0.0 };
        match self.phase {
            MissionPhase::Takeoff => {
                if matches!(z_m, Some(z) if (z - c.altitude_m).abs() < c.takeoff_tolerance_m) {
                    self.phase = MissionPhase::Cruise;
                }
            }
            MissionPhase::Turn => {
                if yaw_rate_rps.is_finite() {
                    self.turned_rad += yaw_rate_rps * dt_s;
                }
                if self.turned_rad.abs() >= c.turn_angle_deg.to_radians() {
                    self.phase = MissionPhase::Return;
                }
            }
            MissionPhase::Land => {
                self.land_z_ref_m = (self.land_z_ref_m - c.land_descent_rate_mps * dt_s).max(0.0);
                let low = matches!((z_m, c.landed_altitude_m), (Some(z), Some(h)) if z < h);
                if self.land_z_ref_m <= 0.0 && (low || self.on_ground) {
                    self.phase = MissionPhase::Landed;
                }
            }
            _ => {}
        }
        self.output()
    }

    /// The references of the current phase.
    pub fn output(&self) -> MissionOutput {
        let c = &self.config;
        let cruising = matches!(self.phase, MissionPhase::Cruise | MissionPhase::Return);
        let (altitude_m, [vx_mps, vy_mps], yaw) = match self.phase {
            MissionPhase::Cruise | MissionPhase::Return => (c.altitude_m, c.velocity_mps, None),
            MissionPhase::Turn => (c.altitude_m, [0.0, 0.0], Some(c.turn_rate_rps)),
            MissionPhase::Idle | MissionPhase::Takeoff | MissionPhase::Hover | MissionPhase::Done => {
                (c.altitude_m, [0.0, 0.0], None)
            }
            MissionPhase::Land | MissionPhase::Landed => (self.land_z_ref_m, [0.0, 0.0], Some(0.0)),
        };
        MissionOutput {
            references: References {
                altitude_m,
                vx_mps,
                vy_mps,
                direction_hint_rad: self.direction_hint_rad.filter(|_| cruising),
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

    #[test]
    fn stop_ends_the_mission_and_touchdown_can_be_reported() {
        let config = MissionConfig {
            velocity_mps: [0.4, 0.1],
            landed_altitude_m: None,
            ..MissionConfig::from(&OnboardSettings::default())
        };
        let mut m = Mission::with_config(config.clone());
        assert!(!m.handle(MissionEvent::Stop, Some(0.0)), "idle: nothing to stop");
        m.handle(MissionEvent::Engaged(true), Some(0.0));
        m.update(Some(1.0), 0.0, 0.05);
        let out = m.output();
        assert_eq!((out.references.vx_mps, out.references.vy_mps), (0.4, 0.1));
        m.handle(MissionEvent::Land, Some(1.0));
        for _ in 0..100 {
            m.update(Some(0.05), 0.0, 0.05);
        }
        assert_eq!(
            m.phase(),
            MissionPhase::Land,
            "no altitude rule: low is not landed"
        );
        m.handle(MissionEvent::OnGround(true), Some(0.05));
        m.update(Some(0.05), 0.0, 0.05);
        assert_eq!(m.phase(), MissionPhase::Landed);
        assert!(m.phase().is_final() && !m.phase().is_flying());

        let mut m = Mission::with_config(config);
        m.handle(MissionEvent::Engaged(true), Some(0.0));
        m.handle(MissionEvent::OnGround(true), Some(0.0));
        m.update(Some(1.0), 0.0, 0.05);
        assert!(m.handle(MissionEvent::Stop, Some(1.0)));
        assert_eq!(m.phase(), MissionPhase::Done);
        assert_eq!(m.phase().as_str(), "done");
        assert_eq!(m.update(Some(1.0), 0.0, 0.05).references.vx_mps, 0.0);
        assert!(
            !m.handle(MissionEvent::Return, Some(1.0)),
            "nothing after the end"
        );
        assert!(!m.handle(MissionEvent::Land, Some(1.0)));
    }

    #[test]
    fn a_return_after_a_hold_resumes_homebound_and_is_taken_once() {
        let mut m = Mission::new(&OnboardSettings::default());
        m.handle(MissionEvent::Engaged(true), Some(0.0));
        m.update(Some(1.0), 0.0, 0.05);
        m.handle(MissionEvent::Return, Some(1.0));
        while m.phase() == MissionPhase::Turn {
            m.update(Some(1.0), 0.5, 0.05);
        }
        assert!(m.homebound());
        m.handle(MissionEvent::Hold, Some(1.0));
        assert!(!m.handle(MissionEvent::Return, Some(1.0)));
        m.handle(MissionEvent::Cruise, Some(1.0));
        assert_eq!(m.phase(), MissionPhase::Return);
    }

    #[test]
    fn an_operator_hint_rides_on_the_cruise_legs_only() {
        let mut m = Mission::new(&OnboardSettings::default());
        m.handle(MissionEvent::Engaged(true), Some(0.0));
        m.set_direction_hint(Some(0.7));
        assert_eq!(m.output().references.direction_hint_rad, None, "take-off");
        m.update(Some(1.0), 0.0, 0.05);
        assert_eq!(m.phase(), MissionPhase::Cruise);
        assert_eq!(m.output().references.direction_hint_rad, Some(0.7));
        m.handle(MissionEvent::Hold, Some(1.0));
        assert_eq!(m.output().references.direction_hint_rad, None, "hover");
        m.handle(MissionEvent::Cruise, Some(1.0));
        m.set_direction_hint(Some(f64::NAN));
        assert_eq!(m.output().references.direction_hint_rad, None);
        m.set_direction_hint(Some(-0.2));
        m.set_direction_hint(None);
        assert_eq!(m.output().references.direction_hint_rad, None);
    }
}
