//! `perception.mode = "planes"` in the navigator: the constraint rows of the K-plane OCP
//! (`docs/ocp_planes.md`, `crate::ocp::planes`) from the scan's wall planes
//! (`planes_from_scan`, levelled with the estimate's roll and pitch), the roof from the upward
//! range (`roof_from_range`) and the floor from the estimate's altitude (`d_s_floor`, or the
//! altitude itself below it, at take-off, or `z_r` below it, when landing).
//!
//! A scan that cannot be used keeps the last wall planes, each dead-reckoned along its normal
//! with the estimated velocity (`d_r' = -n_r . v`, the planes' form of the paper's
//! `ddot^a`), for `navigator.unknown_hold_s`; then no wall plane. The roof is held the same
//! way. Nothing here allocates.

use crate::config::Settings;
use crate::model::idx;
use crate::ocp::planes::{PlaneRow, PlaneRows, FLOOR_NORMAL};
use crate::perception::{
    planes_from_scan, roof_from_range, ConstraintPlane, LaserScan, Levelling, PlaneSet, RangeReading,
};

/// The wall and roof planes held between scans, with their ages.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlaneTracker {
    /// The last wall planes (dead-reckoned while they age).
    walls: PlaneSet,
    /// Time since `walls` was last measured [s] (infinite before the first scan).
    walls_age_s: f64,
    /// The last roof plane, if any.
    roof: Option<ConstraintPlane>,
    /// Time since `roof` was last measured [s].
    roof_age_s: f64,
    /// Workspace of `planes_from_scan`.
    scratch: PlaneSet,
}

/// What the tracker made of one step.
#[derive(Debug, Clone, Copy)]
pub(super) struct PlanesStep {
    /// The OCP's rows: walls and roof at `d_s`, the floor at `d_s_floor`.
    pub rows: PlaneRows,
    /// A scan came and could not be turned into planes.
    pub scan_rejected: bool,
}

/// `d - (n . v) dt`, never below zero (a plane the vehicle moves toward comes closer).
fn dead_reckon(plane: &mut ConstraintPlane, v_mps: [f64; 3], dt_s: f64) {
    let rate = -plane.along_normal_m(v_mps);
    let rate = if rate.is_finite() { rate } else { 0.0 };
    plane.distance_m = (plane.distance_m + rate * dt_s).max(0.0);
}

impl PlaneTracker {
    /// No planes yet.
    pub(super) const fn new() -> Self {
        PlaneTracker {
            walls: PlaneSet::new(),
            walls_age_s: f64::INFINITY,
            roof: None,
            roof_age_s: f64::INFINITY,
            scratch: PlaneSet::new(),
        }
    }

    /// The rows of this step from the scan, the upward reading, the estimate
    /// `[z, vx, vy, vz, phi, theta]` and the mission's altitude reference `z_r` [m].
    pub(super) fn update(
        &mut self,
        settings: &Settings,
        scan: Option<&LaserScan>,
        range_up: Option<&RangeReading>,
        state: &[f64; 6],
        z_ref_m: f64,
        dt_s: f64,
    ) -> PlanesStep {
        let perception = &settings.perception;
        let hold_s = settings.navigator.unknown_hold_s;
        let levelling = Levelling {
            roll_rad: state[idx::PHI],
            pitch_rad: state[idx::THETA],
        };
        let v_mps = [state[idx::VX], state[idx::VY], state[idx::VZ]];
        let mut scan_rejected = false;
        let measured = match scan {
            Some(scan) => match planes_from_scan(scan, perception, levelling, &mut self.scratch) {
                Ok(_) => true,
                Err(_) => {
                    scan_rejected = true;
                    false
                }
            },
            None => false,
        };
        if measured {
            self.walls = self.scratch;
            self.walls_age_s = 0.0;
        } else {
            self.walls_age_s += dt_s;
            if self.walls_age_s <= hold_s {
                for plane in self.walls.as_mut_slice() {
                    dead_reckon(plane, v_mps, dt_s);
                }
            } else {
                self.walls.clear();
            }
        }
        let roof = range_up.and_then(|up| roof_from_range(up, levelling, perception).ok().flatten());
        match roof {
            Some(plane) if plane.distance_m.is_finite() => {
                self.roof = Some(plane);
                self.roof_age_s = 0.0;
            }
            _ => {
                self.roof_age_s += dt_s;
                if self.roof_age_s <= hold_s {
                    if let Some(plane) = self.roof.as_mut() {
                        dead_reckon(plane, v_mps, dt_s);
                    }
                } else {
                    self.roof = None;
                }
            }
        }
        PlanesStep {
            rows: self.rows(settings, state, z_ref_m),
            scan_rejected,
        }
    }

    /// Walls, then the roof (both at `d_s`), then the floor at the estimate's altitude
    /// (`d_s_floor`, or the altitude or `z_r` when lower).
    fn rows(&self, settings: &Settings, state: &[f64; 6], z_ref_m: f64) -> PlaneRows {
        let d_s_m = settings.navigator.safety_distance_m;
        let mut rows = PlaneRows::new();
        let as_row = |p: &ConstraintPlane, safety_distance_m: f64| {
            PlaneRow::new(p.normal, p.distance_m, safety_distance_m)
        };
        for wall in self.walls.iter() {
            rows.push(as_row(wall, d_s_m));
        }
        if let Some(roof) = &self.roof {
            rows.push(as_row(roof, d_s_m));
        }
        // Below `d_s_floor` (take-off from the ground) the floor row keeps the vehicle from
        // going lower instead of making the OCP infeasible (whose least-violating answer
        // jumps up): its safety distance is the altitude itself until it climbs past it.
        // Nor does it hold the vehicle above the altitude the mission asks for (landing).
        let z_m = state[idx::Z].max(0.0);
        let z_ref_m = if z_ref_m.is_finite() {
            z_ref_m.max(0.0)
        } else {
            z_m
        };
        rows.push(PlaneRow::new(
            FLOOR_NORMAL,
            z_m,
            settings.perception.floor_safety_distance_m.min(z_m).min(z_ref_m),
        ));
        rows
    }
}
