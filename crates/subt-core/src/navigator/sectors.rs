//! The paper's five sectors between scans (Section 4): the distances measured now, a
//! sector that goes unknown held and dead-reckoned with the velocity, a wet wall's
//! vanished sector held instead of read as free space.

use super::{Navigator, StepInput};
use crate::model::{obstacle, obstacle_rates, N_OBSTACLES};
use crate::perception::{obstacle_distances, upward_distance};

/// A vanished sector is held only while the vehicle does not move away from it faster than
/// this [m/s] (`navigator.vanished_hold_s`): noise around a hover, not a flight away.
pub const VANISH_MAX_RECEDE_MPS: f64 = 0.1;

/// What perception measured in one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Perceived {
    /// The five distances measured now (`None`: no usable beam or reading).
    pub(super) measured_m: [Option<f64>; N_OBSTACLES],
    /// The scan could not be interpreted ([`crate::perception::ScanError`]).
    pub(super) scan_rejected: bool,
    /// Sectors read far (at least `near_m`) with no-return beams among their usable ones:
    /// free as far as a beam that saw nothing says.
    pub(super) no_return_only: [bool; N_OBSTACLES],
    /// A return nearer than this is *near* (`dropout_guard_range_fraction * range_max`) [m].
    pub(super) near_m: f64,
    /// A scan came (and could be read): the sectors' evidence is new.
    pub(super) scanned: bool,
}

impl Navigator {
    /// Perception: the five distances measured now (paper Section 4); without a scan only
    /// `z+`, from the upward reading.
    pub(super) fn perceive(&self, input: &StepInput<'_>) -> Perceived {
        let settings = &self.settings.perception;
        let Some(scan) = input.scan else {
            let mut measured_m = [None; N_OBSTACLES];
            if let Some(up) = &input.range_up {
                measured_m[obstacle::Z_PLUS] = upward_distance(up, settings).distance_m;
            }
            return Perceived {
                measured_m,
                scan_rejected: false,
                no_return_only: [false; N_OBSTACLES],
                near_m: 0.0,
                scanned: false,
            };
        };
        let near_m = settings.dropout_guard_range_fraction * scan.range_max_m;
        match obstacle_distances(scan, input.range_up.as_ref(), settings) {
            Ok(d) => Perceived {
                measured_m: d.distances_m,
                scan_rejected: false,
                no_return_only: std::array::from_fn(|a| {
                    d.beams[a].no_returns > 0 && d.distances_m[a].is_some_and(|m| m >= near_m)
                }),
                near_m,
                scanned: true,
            },
            Err(_) => Perceived {
                measured_m: [None; N_OBSTACLES],
                scan_rejected: true,
                no_return_only: [false; N_OBSTACLES],
                near_m,
                scanned: false,
            },
        }
    }

    /// Wet walls (`navigator.vanished_hold_s`): a horizontal sector that saw a near return
    /// (held, dead-reckoned nearer than `near_m`) and now reads far on the word of beams
    /// that saw nothing (no-returns; at least `near_m`) has dropped out: it is measured `None` and held, dead-reckoned with
    /// the velocity like an unknown sector, not read as free space; for `vanished_hold_s`
    /// (instead of `unknown_hold_s`) while it keeps seeing nothing: a vehicle that braked in
    /// front of a wet wall must not fly into it once `unknown_hold_s` is over. Once the hold
    /// is over, or the vehicle moves away from it (faster than [`VANISH_MAX_RECEDE_MPS`]: the
    /// wall behind a vehicle flying on leaves the lidar's range), the no-returns count as
    /// free again; any return ends it.
    pub(super) fn hold_vanished_sectors(
        &mut self,
        measured: &mut [Option<f64>; N_OBSTACLES],
        p: &Perceived,
        state: &[f64; 6],
    ) {
        let nav = &self.settings.navigator;
        let rates = obstacle_rates(state);
        if !p.scanned {
            // between scans a held sector stays as it is (vanished or not)
            return;
        }
        for (a, m) in measured.iter_mut().enumerate().take(N_OBSTACLES - 1) {
            let limit_s = if self.vanished[a] {
                nav.vanished_hold_s.max(nav.unknown_hold_s)
            } else {
                nav.unknown_hold_s
            };
            // the vehicle has not moved away from it (`ddot^a` below VANISH_MAX_RECEDE_MPS)
            let not_receding = rates[a] < VANISH_MAX_RECEDE_MPS;
            let was_near = self.held_age_s[a] <= limit_s && self.held_m[a] < p.near_m && not_receding;
            self.vanished[a] = nav.vanished_hold_s > 0.0 && p.no_return_only[a] && m.is_some() && was_near;
            if self.vanished[a] {
                *m = None;
                self.vanished_sector_steps += 1;
            }
        }
    }

    /// Sector-steps held as dropped out instead of free (`navigator.vanished_hold_s`).
    pub fn vanished_sector_steps(&self) -> u64 {
        self.vanished_sector_steps
    }

    /// A sector without a measurement keeps its last distance, dead-reckoned with the
    /// estimated velocity (`d^a' = ddot^a`), for `unknown_hold_s`; then it counts as free.
    pub(super) fn hold_or_age(
        &mut self,
        measured: &[Option<f64>; N_OBSTACLES],
        state: &[f64; 6],
        dt_s: f64,
    ) -> [f64; N_OBSTACLES] {
        let nav = &self.settings.navigator;
        let rates = obstacle_rates(state);
        for a in 0..N_OBSTACLES {
            match measured[a] {
                Some(d) if d.is_finite() => {
                    self.held_m[a] = d.max(0.0);
                    self.held_age_s[a] = 0.0;
                }
                _ => {
                    self.held_age_s[a] += dt_s;
                    let hold_s = if self.vanished[a] {
                        nav.vanished_hold_s.max(nav.unknown_hold_s)
                    } else {
                        nav.unknown_hold_s
                    };
                    if self.held_age_s[a] <= hold_s {
                        let rate = if rates[a].is_finite() { rates[a] } else { 0.0 };
                        self.held_m[a] = (self.held_m[a] + rate * dt_s).max(0.0);
                    } else {
                        self.held_m[a] = nav.unknown_distance_m;
                    }
                }
            }
        }
        self.held_m
    }
}
