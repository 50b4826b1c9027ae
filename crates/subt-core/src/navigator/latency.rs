//! Latency compensation: inputs that arrive late are predicted to now before the step uses
//! them (issue 11: "latency compensated where it is known").
//!
//! The host tells each input's age ([`InputAges`]: now minus the time it was measured; the
//! simulator fills in its sensors' latencies, the onboard core `now - stamp`). Then, with
//! `age = min(age, navigator.max_compensated_age_s)`:
//! - the state estimate `[z, vx, vy, vz, phi, theta]` is integrated with the prediction
//!   model (`crate::model::euler_step`, sub-steps of at most [`MAX_SUBSTEP_S`]) under the
//!   commands flown over the last `age` seconds, which [`CommandRing`] keeps (a fixed ring
//!   of [`RING`] commands with the time each was held; older than the ring: its oldest
//!   command);
//! - an obstacle distance `d^a` (paper-axes) moves by `ddot^a age` with the now-velocity
//!   (`ddot^a = sign_a v_a`, `crate::model::OBSTACLE_RATE`), a plane row's distance by
//!   `-(n . v) age` (planes mode, `navigator/planes.rs`).
//!
//! An age of 0 (the default of [`InputAges`]), negative or not finite changes nothing:
//! the flights without latency stay bitwise as before. Nothing here allocates.

use crate::model::{euler_step, obstacle_rates, ModelSettings, NU, NX, N_OBSTACLES};

/// Commands the ring keeps (0.8 s at the paper's `Ts = 0.05 s`).
pub const RING: usize = 16;

/// Longest sub-step of the state prediction [s].
pub const MAX_SUBSTEP_S: f64 = 0.01;

/// How old each input of a step is when the step runs [s]: now minus the time it was
/// measured. All 0 by default (no compensation, the paper's loop).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InputAges {
    /// Age of `StepInput::scan`.
    pub scan_s: f64,
    /// Age of `StepInput::cloud`.
    pub cloud_s: f64,
    /// Age of `StepInput::range_up`.
    pub range_up_s: f64,
    /// Age of the state estimate (`StepInput::estimate`, or the navigator's own EKF: the
    /// age of its newest IMU sample).
    pub estimate_s: f64,
}

/// The age to compensate: `min(age, max)`, or `None` for 0, negative or non-finite.
pub fn compensated_age_s(age_s: f64, max_s: f64) -> Option<f64> {
    (age_s.is_finite() && age_s > 0.0 && max_s > 0.0).then(|| age_s.min(max_s))
}

/// The last [`RING`] commands `[phi_d, theta_d, T]`, each with how long it was flown [s].
#[derive(Debug, Clone)]
pub struct CommandRing {
    slots: [([f64; NU], f64); RING],
    /// Index of the newest entry.
    newest: usize,
    /// Entries held.
    len: usize,
}

impl Default for CommandRing {
    fn default() -> Self {
        CommandRing {
            slots: [([0.0; NU], 0.0); RING],
            newest: 0,
            len: 0,
        }
    }
}

impl CommandRing {
    /// Records that `u` was flown for `held_s` (a non-finite entry is not recorded).
    pub fn push(&mut self, u: [f64; NU], held_s: f64) {
        if !(held_s.is_finite() && held_s > 0.0 && u.iter().all(|v| v.is_finite())) {
            return;
        }
        self.newest = (self.newest + 1) % RING;
        self.slots[self.newest] = (u, held_s);
        self.len = (self.len + 1).min(RING);
    }

    /// Entry `k` back from the newest (`k < len`).
    fn back(&self, k: usize) -> ([f64; NU], f64) {
        self.slots[(self.newest + RING - k) % RING]
    }

    /// `state` measured `age_s` ago, predicted to now with `model` under the commands flown
    /// since (before the first command: `hover`). A non-finite result gives `state` back.
    pub fn predict(&self, model: &ModelSettings, state: &[f64; 6], age_s: f64, hover: [f64; NU]) -> [f64; 6] {
        // walk back until the age is covered; then integrate forward from there
        let mut covered_s = 0.0;
        let mut k = 0;
        while k < self.len && covered_s < age_s {
            covered_s += self.back(k).1;
            k += 1;
        }
        let mut x = [0.0; NX];
        x[..6].copy_from_slice(state);
        // the part older than the ring (or than the first command)
        let oldest_u = if k > 0 { self.back(k - 1).0 } else { hover };
        if covered_s < age_s {
            x = integrate(model, &x, &oldest_u, age_s - covered_s);
        }
        for j in (0..k).rev() {
            let (u, held_s) = self.back(j);
            // the oldest segment only partly lies within the age
            let span_s = if j == k - 1 {
                held_s - (covered_s - age_s).max(0.0)
            } else {
                held_s
            };
            x = integrate(model, &x, &u, span_s);
        }
        let mut out = *state;
        out.copy_from_slice(&x[..6]);
        if out.iter().all(|v| v.is_finite()) {
            out
        } else {
            *state
        }
    }
}

/// `x` integrated over `span_s` with `u` held (Euler sub-steps of at most [`MAX_SUBSTEP_S`]).
fn integrate(model: &ModelSettings, x: &[f64; NX], u: &[f64; NU], span_s: f64) -> [f64; NX] {
    if !(span_s.is_finite() && span_s > 0.0) {
        return *x;
    }
    let n = (span_s / MAX_SUBSTEP_S).ceil().max(1.0) as usize;
    let h = span_s / n as f64;
    let mut x = *x;
    for _ in 0..n {
        x = euler_step(model, h, &x, u);
    }
    x
}

/// The measured distances `[x+, x-, y+, y-, z+]` predicted to now: the four scan sectors by
/// `scan_age_s`, `z+` by `range_up_age_s` (`None` stays `None`), never below 0.
pub fn compensate_distances(
    measured: &mut [Option<f64>; N_OBSTACLES],
    state_now: &[f64; 6],
    scan_age_s: Option<f64>,
    range_up_age_s: Option<f64>,
) {
    let rates = obstacle_rates(state_now);
    for (a, d) in measured.iter_mut().enumerate() {
        let age_s = if a == N_OBSTACLES - 1 {
            range_up_age_s
        } else {
            scan_age_s
        };
        if let (Some(d), Some(age_s)) = (d.as_mut(), age_s) {
            if d.is_finite() && rates[a].is_finite() {
                *d = (*d + rates[a] * age_s).max(0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_and_bad_ages_compensate_nothing() {
        assert_eq!(compensated_age_s(0.0, 0.3), None);
        assert_eq!(compensated_age_s(-0.1, 0.3), None);
        assert_eq!(compensated_age_s(f64::NAN, 0.3), None);
        assert_eq!(compensated_age_s(0.1, 0.0), None);
        assert_eq!(compensated_age_s(0.1, 0.3), Some(0.1));
        assert_eq!(compensated_age_s(0.5, 0.3), Some(0.3));
    }

    #[test]
    fn prediction_flies_the_commands_since() {
        let model = ModelSettings::default();
        let g = model.gravity_mps2;
        let mut ring = CommandRing::default();
        // level hover for a while, then pitched forward for the last 0.1 s
        for _ in 0..10 {
            ring.push([0.0, 0.0, g], 0.05);
        }
        ring.push([0.0, 0.2, g], 0.05);
        ring.push([0.0, 0.2, g], 0.05);
        let state = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let hover = [0.0, 0.0, g];
        let old = ring.predict(&model, &state, 0.0, hover);
        assert_eq!(old, state);
        let p = ring.predict(&model, &state, 0.1, hover);
        assert!((p[0] - 1.0).abs() < 1e-3, "z stays with vz = 0: {p:?}");
        assert!(p[5] > 0.0, "pitch follows the command: {p:?}");
        assert!(p[1] > state[1], "the pitched thrust beats the drag: {p:?}");
        // a longer age also flies the hover part first, where the drag slows vx
        let q = ring.predict(&model, &state, 0.3, hover);
        assert!(q[1] < p[1], "{q:?} vs {p:?}");
    }

    /// The prediction is the model integrated under the ring's commands, oldest first, the
    /// oldest only over its part inside the age, and before the ring its oldest command:
    /// the same numbers as integrating those segments by hand.
    #[test]
    fn prediction_integrates_the_ring_segments_in_order() {
        let model = ModelSettings::default();
        let g = model.gravity_mps2;
        let cmds: Vec<[f64; NU]> = (0..20)
            .map(|i| [0.01 * i as f64, -0.02 * i as f64, g + 0.1 * i as f64])
            .collect();
        let mut ring = CommandRing::default();
        for (i, u) in cmds.iter().enumerate() {
            ring.push(*u, 0.04 + 0.001 * i as f64);
        }
        let state = [1.0, 0.5, -0.2, 0.1, 0.02, -0.03];
        let mut x0 = [0.0; NX];
        x0[..6].copy_from_slice(&state);
        let held = |i: usize| 0.04 + 0.001 * i as f64;
        // ages inside the ring (across 1, 3 and 10 entries) and beyond it (16 entries kept)
        for age_s in [0.03, 0.15, 0.5, 1.2] {
            let mut want = x0;
            // the newest entries back to the age, oldest first
            let (mut covered_s, mut k) = (0.0, 0);
            while k < RING && covered_s < age_s {
                covered_s += held(19 - k);
                k += 1;
            }
            if covered_s < age_s {
                want = integrate(&model, &want, &cmds[19 - (k - 1)], age_s - covered_s);
            }
            for j in (0..k).rev() {
                let span_s = if j == k - 1 {
                    held(19 - j) - (covered_s - age_s).max(0.0)
                } else {
                    held(19 - j)
                };
                want = integrate(&model, &want, &cmds[19 - j], span_s);
            }
            let got = ring.predict(&model, &state, age_s, [0.0, 0.0, g]);
            assert_eq!(got[..], want[..6], "age {age_s}");
        }
    }

    #[test]
    fn a_bad_or_empty_command_is_not_recorded() {
        let model = ModelSettings::default();
        let g = model.gravity_mps2;
        let state = [1.0, 0.5, 0.0, 0.0, 0.0, 0.0];
        let mut good = CommandRing::default();
        for i in 0..RING {
            good.push([0.0, 0.01 * i as f64, g], 0.05);
        }
        let mut bad = good.clone();
        bad.push([f64::NAN, 0.0, g], 0.05);
        bad.push([0.0, 0.3, g], 0.0);
        bad.push([0.0, 0.3, g], -0.05);
        bad.push([0.0, 0.3, g], f64::INFINITY);
        for age_s in [0.05, 0.4, 0.8] {
            assert_eq!(
                bad.predict(&model, &state, age_s, [0.0, 0.0, g]),
                good.predict(&model, &state, age_s, [0.0, 0.0, g]),
                "age {age_s}"
            );
        }
    }

    #[test]
    fn distances_move_with_the_velocity_over_their_age() {
        let mut d = [Some(3.0), Some(3.0), Some(1.0), None, Some(2.0)];
        let state = [1.0, 1.2, -0.5, 0.2, 0.0, 0.0];
        compensate_distances(&mut d, &state, Some(0.1), None);
        assert!((d[0].unwrap() - (3.0 - 0.12)).abs() < 1e-12);
        assert!((d[1].unwrap() - (3.0 + 0.12)).abs() < 1e-12);
        assert!((d[2].unwrap() - (1.0 + 0.05)).abs() < 1e-12);
        assert_eq!(d[3], None);
        assert_eq!(d[4], Some(2.0));
        compensate_distances(&mut d, &state, None, Some(0.2));
        assert!((d[4].unwrap() - (2.0 - 0.04)).abs() < 1e-12);
    }
}
