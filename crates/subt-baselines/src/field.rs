//! The artificial potential field (Khatib 1986, IJRR 5(1), "Real-time obstacle avoidance
//! for manipulators and mobile robots"), as a velocity field in the body frame: the
//! attractive term is the mission's reference velocity (`k_a [vx_r, vy_r]`, the negative
//! gradient of a potential that falls along the tunnel), the repulsive term the sum over the
//! lidar's returns of Khatib's FIRAS gradient,
//!
//! `v_rep = - sum_i k (1/d_i - 1/d0) / d_i^2 * |dxi| * u_i`  over the returns with `d_i < d0`,
//!
//! where `u_i` is the unit vector toward return `i` and `|dxi|` its beam's angular width (so
//! the sum approximates an integral over the scan and `k` does not depend on the lidar's
//! resolution). `d_i` is floored at `min_distance_m`; the sum is saturated at `max_speed_mps`.
//!
//! This is the scheme the paper argues against: in front of a blockage the attraction and the
//! repulsion cancel (a local minimum: the vehicle stops short of it and stays, unless the
//! heading correction turns it), and in a narrow bend the two walls' repulsions pass through
//! zero on the centreline and the inner loop lags them (an oscillation); the README's
//! "Against reactive baselines" says where the campaign found which.

use subt_core::perception::{beam_classes, BeamClass, LaserScan, PerceptionSettings};

use crate::settings::PotentialFieldSettings;

/// The potential field with its gains.
#[derive(Debug, Clone, PartialEq)]
pub struct PotentialField {
    settings: PotentialFieldSettings,
}

impl PotentialField {
    /// A field with `settings` (validate them first: [`PotentialFieldSettings::validate`]).
    pub fn new(settings: &PotentialFieldSettings) -> Self {
        PotentialField {
            settings: settings.clone(),
        }
    }

    /// The gains.
    pub fn settings(&self) -> &PotentialFieldSettings {
        &self.settings
    }

    /// The repulsive velocity [m/s, body x-y] of `scan` (zero without a usable scan). No
    /// allocation.
    pub fn repulsion(&self, scan: &LaserScan, perception: &PerceptionSettings) -> [f64; 2] {
        let s = &self.settings;
        if scan.validate().is_err() {
            return [0.0, 0.0];
        }
        let width = scan.angle_increment_rad.abs();
        let mut v = [0.0, 0.0];
        for (i, class) in beam_classes(scan, perception) {
            let BeamClass::Return(r) = class else { continue };
            if !(r.is_finite() && r < s.influence_distance_m) {
                continue;
            }
            let d = r.max(s.min_distance_m);
            let magnitude =
                s.repulsive_gain_m3ps * (1.0 / d - 1.0 / s.influence_distance_m).max(0.0) / (d * d) * width;
            let (sin, cos) = scan.beam_angle_rad(i).sin_cos();
            v[0] -= magnitude * cos;
            v[1] -= magnitude * sin;
        }
        if v.iter().all(|x| x.is_finite()) {
            v
        } else {
            [0.0, 0.0]
        }
    }

    /// The desired velocity [m/s, body x-y]: attraction along `reference_mps` plus the
    /// repulsion of `scan` (if any), saturated. Always finite.
    pub fn desired(
        &self,
        reference_mps: [f64; 2],
        scan: Option<&LaserScan>,
        perception: &PerceptionSettings,
    ) -> [f64; 2] {
        let s = &self.settings;
        let attract = if reference_mps.iter().all(|x| x.is_finite()) {
            [
                s.attractive_gain * reference_mps[0],
                s.attractive_gain * reference_mps[1],
            ]
        } else {
            [0.0, 0.0]
        };
        let rep = scan.map_or([0.0, 0.0], |scan| self.repulsion(scan, perception));
        let v = [attract[0] + rep[0], attract[1] + rep[1]];
        let speed = v[0].hypot(v[1]);
        if !speed.is_finite() {
            return [0.0, 0.0];
        }
        if speed > s.max_speed_mps {
            let k = s.max_speed_mps / speed;
            [v[0] * k, v[1] * k]
        } else {
            v
        }
    }
}
