//! [`Engagement`]: "armed and in the offboard mode", as the autopilot last reported it, with
//! the timeout after which a silent autopilot counts as disengaged. The adapters decide what
//! a report says (MAVLink HEARTBEAT, MAVROS `State`); this turns the reports into the
//! mission's `Engaged` events (`crate::mission`).

use crate::mission::MissionEvent;

/// The engagement state of a flight.
#[derive(Debug, Clone, PartialEq)]
pub struct Engagement {
    timeout_s: f64,
    engaged: bool,
    last_report_s: Option<f64>,
}

impl Engagement {
    /// Not engaged; reports older than `timeout_s` [s] disengage.
    pub fn new(timeout_s: f64) -> Self {
        Engagement {
            timeout_s,
            engaged: false,
            last_report_s: None,
        }
    }

    /// Whether the mission is engaged.
    pub fn engaged(&self) -> bool {
        self.engaged
    }

    /// A report at `t_s`: `engaged` = armed and in the offboard mode. Returns the event to
    /// hand to `Onboard::event` when the state changed.
    pub fn report(&mut self, engaged: bool, t_s: f64) -> Option<MissionEvent> {
        self.last_report_s = Some(t_s);
        self.set(engaged)
    }

    /// The check at `now_s`: disengages when the last report is older than the timeout.
    pub fn check(&mut self, now_s: f64) -> Option<MissionEvent> {
        match self.last_report_s {
            Some(t) if self.engaged && now_s - t > self.timeout_s => self.set(false),
            _ => None,
        }
    }

    fn set(&mut self, engaged: bool) -> Option<MissionEvent> {
        (engaged != self.engaged).then(|| {
            self.engaged = engaged;
            MissionEvent::Engaged(engaged)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_and_timeout() {
        let mut e = Engagement::new(3.0);
        assert_eq!(e.check(10.0), None);
        assert_eq!(e.report(false, 0.0), None);
        assert_eq!(e.report(true, 1.0), Some(MissionEvent::Engaged(true)));
        assert_eq!(e.report(true, 2.0), None);
        assert_eq!(e.check(4.9), None);
        assert_eq!(e.check(5.1), Some(MissionEvent::Engaged(false)));
        assert!(!e.engaged());
        assert_eq!(e.check(6.0), None);
        assert_eq!(e.report(true, 7.0), Some(MissionEvent::Engaged(true)));
    }
}
