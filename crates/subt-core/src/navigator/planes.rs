//! `perception.mode = "planes"` in the navigator: the constraint rows of the K-plane OCP
//! (`docs/ocp_planes.md`, `crate::ocp::planes`) from the scan's wall planes
//! (`planes_from_scan`, levelled with the estimate's roll and pitch), the roof from the upward
//! range (`roof_from_range`) and the floor from the estimate's altitude (`d_s_floor`, or the
//! altitude itself below it, at take-off, or `z_r` below it, when landing).
//!
//! A scan that cannot be used keeps the last wall planes, each dead-reckoned along its normal
//! with the estimated velocity (`d_r' = -n_r . v`, the planes' form of the paper's
//! `ddot^a`) and its normal turned against the gyro's yaw rate (`n_r' = -w_z e_z x n_r`: the
//! body turns under a wall fixed in the world), for `navigator.unknown_hold_s`; then no wall
//! plane. The roof is held the same
//! way. Nothing here allocates after [`PlaneTracker::new`].
//!
//! With a 3D lidar (`StepInput::cloud`), each sweep goes through `planes_from_cloud`
//! (levelled like the scan). While the cloud's walls are younger than `unknown_hold_s`
//! (dead-reckoned between sweeps like the scan's), **the walls are the cloud's**: its band
//! holds the scan plane and what lies above and below it, and merging both would spend the
//! `K_MAX` slots twice on the same wall. The roof is the **nearer** of the cloud's roof and
//! the upward range's; the floor the **nearer** of the cloud's floor (the highest point below
//! the band inside `cloud_footprint_radius_m`) and the altitude, in flight only (altitude at
//! least `d_s_floor`: on the ground and at take-off the altitude alone, so the take-off rule
//! of [`PlaneTracker::rows`] holds). The cloud's roof and floor are each held for the hold
//! (dead-reckoned with `vz`) unless a newer one is nearer: a rock below leaves a lidar's field
//! of view (the cone under its lowest ring) as the vehicle comes over it, and must not vanish
//! with the next sweep. A cloud that goes missing for longer than the hold gives the walls
//! back to the scan. Without any cloud every number is computed exactly as before (the
//! 2D-only flights stay bitwise equal).

use crate::config::Settings;
use crate::model::idx;
use crate::ocp::planes::{PlaneRow, PlaneRows, FLOOR_NORMAL};
use crate::perception::{
    planes_from_cloud, planes_from_scan_cached, roof_from_range, BeamDirections, CloudPlanes, CloudScan,
    ConstraintPlane, LaserScan, Levelling, PlaneSet, PointCloud, RangeReading,
};

/// The levelling of the scan and the cloud: the estimate's roll and pitch.
fn levelling_of(state: &[f64; 6]) -> Levelling {
    Levelling {
        roll_rad: state[idx::PHI],
        pitch_rad: state[idx::THETA],
    }
}

/// The planes of the last point cloud, held between sweeps.
#[derive(Debug, Clone)]
struct CloudTrack {
    /// The reduction's buffers (`cloud_bins` beams, made once).
    reduction: CloudScan,
    /// The cloud's wall planes (dead-reckoned while they age).
    walls: PlaneSet,
    /// The cloud's roof and floor, if it showed them (each the nearer of the newest and the
    /// held one, see [`hold_nearer`]), with their ages \[s\].
    roof: Option<ConstraintPlane>,
    roof_age_s: f64,
    floor: Option<ConstraintPlane>,
    floor_age_s: f64,
    /// Time since the last usable cloud \[s\] (infinite before the first).
    age_s: f64,
    /// Clouds used and clouds rejected.
    used: u64,
    rejected: u64,
}

impl CloudTrack {
    /// Whether the cloud's planes are still held (`age <= hold`).
    fn live(&self, hold_s: f64) -> bool {
        self.age_s <= hold_s
    }
}

/// The wall and roof planes held between scans (and clouds), with their ages.
#[derive(Debug, Clone)]
pub(super) struct PlaneTracker {
    /// The last wall planes (dead-reckoned while they age).
    walls: PlaneSet,
    /// Time since `walls` was last measured [s] (infinite before the first scan).
    walls_age_s: f64,
    /// The last roof plane, if any.
    roof: Option<ConstraintPlane>,
    /// Time since `roof` was last measured [s].
    roof_age_s: f64,
    /// Workspace of `planes_from_scan` and `planes_from_cloud`.
    scratch: PlaneSet,
    /// The 2D scan's beam directions (`planes_from_scan_cached`).
    directions: BeamDirections,
    /// The point cloud's planes.
    cloud: CloudTrack,
    /// The last arrived cloud's reduction ([`PlaneTracker::reduce_cloud`]) waiting for a step
    /// (`Err`: it could not be reduced), and its planes.
    pending: Option<Result<CloudPlanes, ()>>,
    pending_planes: PlaneSet,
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

/// A held plane's normal as the body turns under it by the gyro's yaw rate: a wall fixed in
/// the world turns by `-w_z dt` in the (levelled) body frame; its distance, measured from the
/// body origin about which the body turns, stays. A vertical normal (roof, floor) does not
/// change. A non-finite rate or step turns nothing.
fn turn_with_yaw(plane: &mut ConstraintPlane, yaw_rate_rps: f64, dt_s: f64) {
    let angle_rad = -yaw_rate_rps * dt_s;
    if !angle_rad.is_finite() || angle_rad == 0.0 {
        return;
    }
    let (s, c) = angle_rad.sin_cos();
    let [x, y, z] = plane.normal;
    plane.normal = [c * x - s * y, s * x + c * y, z];
}

/// Held wall planes without a new measurement: they age by `dt_s`, dead-reckoned while
/// `age <= hold_s` (the distance with the velocity, then the normal turned with the yaw rate,
/// [`turn_with_yaw`]), then dropped.
fn age_walls(walls: &mut PlaneSet, age_s: &mut f64, hold_s: f64, motion: Motion, dt_s: f64) {
    *age_s += dt_s;
    if *age_s <= hold_s {
        for plane in walls.as_mut_slice() {
            dead_reckon(plane, motion.v_mps, dt_s);
            turn_with_yaw(plane, motion.yaw_rate_rps, dt_s);
        }
    } else {
        walls.clear();
    }
}

/// The body's motion over a step, for dead-reckoning held planes.
#[derive(Debug, Clone, Copy)]
struct Motion {
    /// Velocity `[vx, vy, vz]` (levelled body frame) [m/s].
    v_mps: [f64; 3],
    /// Gyro yaw rate `w_z` (CCW positive) [rad/s].
    yaw_rate_rps: f64,
}

/// The cloud's roof or floor: the held plane ages (dead-reckoned, dropped after `hold_s`);
/// a newly `seen` one replaces it when nearer or when none is held. A rock or a rise below
/// the vehicle leaves the lidar's field of view as the vehicle comes over it (a cone below
/// the lowest ring); so it stays a floor until the hold is over instead of vanishing with the
/// next sweep.
fn hold_nearer(
    plane: &mut Option<ConstraintPlane>,
    age_s: &mut f64,
    seen: Option<ConstraintPlane>,
    hold_s: f64,
    v_mps: [f64; 3],
    dt_s: f64,
) {
    *age_s += dt_s;
    if *age_s > hold_s {
        *plane = None;
    }
    if let Some(held) = plane.as_mut() {
        dead_reckon(held, v_mps, dt_s);
    }
    if let Some(new) = seen.filter(|n| n.distance_m.is_finite()) {
        if plane.is_none_or(|held| new.distance_m <= held.distance_m) {
            *plane = Some(new);
            *age_s = 0.0;
        }
    }
}

impl PlaneTracker {
    /// No planes yet; the cloud reduction's buffers for `perception.cloud_bins` (the one
    /// allocation).
    pub(super) fn new(settings: &Settings) -> Self {
        PlaneTracker {
            walls: PlaneSet::new(),
            walls_age_s: f64::INFINITY,
            roof: None,
            roof_age_s: f64::INFINITY,
            scratch: PlaneSet::new(),
            directions: BeamDirections::new(),
            pending: None,
            pending_planes: PlaneSet::new(),
            cloud: CloudTrack {
                reduction: CloudScan::new(&settings.perception),
                walls: PlaneSet::new(),
                roof: None,
                roof_age_s: f64::INFINITY,
                floor: None,
                floor_age_s: f64::INFINITY,
                age_s: f64::INFINITY,
                used: 0,
                rejected: 0,
            },
        }
    }

    /// Clouds whose planes were taken.
    pub(super) fn clouds_used(&self) -> u64 {
        self.cloud.used
    }

    /// Clouds that could not be reduced to planes.
    pub(super) fn clouds_rejected(&self) -> u64 {
        self.cloud.rejected
    }

    /// Takes a new cloud's planes, or ages (dead-reckons, then drops) the held ones.
    fn update_cloud(
        &mut self,
        settings: &Settings,
        cloud: Option<&PointCloud<'_>>,
        levelling: Levelling,
        motion: Motion,
        age_s: Option<f64>,
        dt_s: f64,
    ) {
        let v_mps = motion.v_mps;
        let track = &mut self.cloud;
        let pending = self.pending.take();
        let measured = cloud.and_then(|c| {
            // reduced on arrival already ([`PlaneTracker::reduce_cloud`])
            if let Some(done) = pending {
                return match done {
                    Ok(p) => {
                        self.scratch = self.pending_planes;
                        Some(p)
                    }
                    Err(()) => {
                        track.rejected += 1;
                        None
                    }
                };
            }
            match planes_from_cloud(
                c,
                &settings.perception,
                levelling,
                &mut track.reduction,
                &mut self.scratch,
            ) {
                Ok(p) => Some(p),
                Err(_) => {
                    track.rejected += 1;
                    None
                }
            }
        });
        let hold_s = settings.navigator.unknown_hold_s;
        let (mut roof, mut floor) = match measured {
            Some(_) => (track.reduction.roof, track.reduction.floor),
            None => (None, None),
        };
        if let Some(age_s) = age_s {
            for plane in roof.iter_mut().chain(floor.iter_mut()) {
                dead_reckon(plane, v_mps, age_s);
            }
        }
        hold_nearer(&mut track.roof, &mut track.roof_age_s, roof, hold_s, v_mps, dt_s);
        hold_nearer(
            &mut track.floor,
            &mut track.floor_age_s,
            floor,
            hold_s,
            v_mps,
            dt_s,
        );
        if let Some(p) = measured {
            track.walls.clear();
            for wall in &self.scratch.as_slice()[..p.walls.walls] {
                let mut wall = *wall;
                if let Some(age_s) = age_s {
                    dead_reckon(&mut wall, v_mps, age_s);
                }
                track.walls.push(wall);
            }
            track.age_s = 0.0;
            track.used += 1;
            return;
        }
        age_walls(&mut track.walls, &mut track.age_s, hold_s, motion, dt_s);
    }

    /// Reduces an arriving cloud now, levelled with the estimate `state` at arrival; the next
    /// step with a fresh cloud takes the result, a step without one drops it.
    pub(super) fn reduce_cloud(&mut self, settings: &Settings, cloud: &PointCloud<'_>, state: &[f64; 6]) {
        let r = planes_from_cloud(
            cloud,
            &settings.perception,
            levelling_of(state),
            &mut self.cloud.reduction,
            &mut self.pending_planes,
        );
        self.pending = Some(r.map_err(|_| ()));
    }

    /// The rows of this step from the scan, the cloud, the upward reading, the estimate
    /// `[z, vx, vy, vz, phi, theta]`, the gyro's yaw rate [rad/s] (held walls turn with it)
    /// and the mission's altitude reference `z_r` [m]; the scan's, the cloud's and the
    /// upward reading's planes are first moved over their compensated `ages` (`[scan, cloud,
    /// range_up]`, `navigator/latency.rs`) by `-(n . v) age`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn update(
        &mut self,
        settings: &Settings,
        scan: Option<&LaserScan>,
        cloud: Option<&PointCloud<'_>>,
        range_up: Option<&RangeReading>,
        state: &[f64; 6],
        yaw_rate_rps: f64,
        z_ref_m: f64,
        ages: [Option<f64>; 3],
        dt_s: f64,
    ) -> PlanesStep {
        let [scan_age_s, cloud_age_s, range_up_age_s] = ages;
        let perception = &settings.perception;
        let hold_s = settings.navigator.unknown_hold_s;
        let levelling = levelling_of(state);
        let v_mps = [state[idx::VX], state[idx::VY], state[idx::VZ]];
        let motion = Motion { v_mps, yaw_rate_rps };
        let mut scan_rejected = false;
        let measured = match scan {
            Some(scan) => match planes_from_scan_cached(
                scan,
                perception,
                levelling,
                &mut self.directions,
                &mut self.scratch,
            ) {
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
            if let Some(age_s) = scan_age_s {
                for plane in self.walls.as_mut_slice() {
                    dead_reckon(plane, v_mps, age_s);
                }
            }
            self.walls_age_s = 0.0;
        } else {
            age_walls(&mut self.walls, &mut self.walls_age_s, hold_s, motion, dt_s);
        }
        let roof = range_up.and_then(|up| roof_from_range(up, levelling, perception).ok().flatten());
        match roof {
            Some(mut plane) if plane.distance_m.is_finite() => {
                if let Some(age_s) = range_up_age_s {
                    dead_reckon(&mut plane, v_mps, age_s);
                }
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
        if cloud.is_none() {
            self.pending = None;
        }
        if cloud.is_some() || self.cloud.age_s.is_finite() {
            self.update_cloud(settings, cloud, levelling, motion, cloud_age_s, dt_s);
        }
        PlanesStep {
            rows: self.rows(settings, state, z_ref_m),
            scan_rejected,
        }
    }

    /// Walls, then the roof (both at `d_s`), then the floor at the estimate's altitude
    /// (`d_s_floor`, or the altitude or `z_r` when lower); with a live cloud its walls, the
    /// nearer roof and the nearer floor (see the module doc).
    fn rows(&self, settings: &Settings, state: &[f64; 6], z_ref_m: f64) -> PlaneRows {
        let d_s_m = settings.navigator.safety_distance_m;
        let mut rows = PlaneRows::new();
        let as_row = |p: &ConstraintPlane, safety_distance_m: f64| {
            PlaneRow::new(p.normal, p.distance_m, safety_distance_m)
        };
        let cloud = self
            .cloud
            .live(settings.navigator.unknown_hold_s)
            .then_some(&self.cloud);
        let walls = cloud.map_or(&self.walls, |c| &c.walls);
        for wall in walls.iter() {
            rows.push(as_row(wall, d_s_m));
        }
        let roof = match (self.roof, cloud.and_then(|c| c.roof)) {
            (Some(a), Some(b)) => Some(if b.distance_m < a.distance_m { b } else { a }),
            (a, b) => a.or(b),
        };
        if let Some(roof) = &roof {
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
        let d_s_floor_m = settings.perception.floor_safety_distance_m;
        // In flight (the altitude at least `d_s_floor`, neither taking off nor landing on
        // the floor), a cloud's floor nearer than the altitude (a rock or a rise inside the
        // footprint) is where the row sits: the OCP lifts the vehicle over it.
        let in_flight = z_m >= d_s_floor_m;
        let distance_m = cloud
            .and_then(|c| c.floor)
            .map(|f| f.distance_m.max(0.0))
            .filter(|d| in_flight && *d < z_m)
            .unwrap_or(z_m);
        rows.push(PlaneRow::new(
            FLOOR_NORMAL,
            distance_m,
            d_s_floor_m.min(z_m).min(z_ref_m),
        ));
        rows
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// A wall 2 m ahead (world x = 2), then no scan for 0.9 s while the vehicle turns left
    /// by 90 deg and moves at 0.4 m/s along world x (its body velocity turning under it):
    /// the held wall must be on the right (`(0, -1, 0)` in the body frame) at 2 - 0.36 m,
    /// as the geometry says, at every step.
    #[test]
    fn held_wall_turns_with_the_yaw() {
        let settings = Settings::default();
        assert!(settings.navigator.unknown_hold_s >= 0.9);
        let mut tracker = PlaneTracker::new(&settings);
        tracker.walls.push(ConstraintPlane {
            normal: [1.0, 0.0, 0.0],
            distance_m: 2.0,
        });
        tracker.walls_age_s = 0.0;
        let (dt_s, steps) = (0.02, 45);
        let yaw_rate_rps = FRAC_PI_2 / (dt_s * steps as f64);
        let v_world_mps = [0.4, 0.0];
        for k in 0..steps {
            let psi = yaw_rate_rps * dt_s * k as f64;
            let (s, c) = psi.sin_cos();
            // the world velocity in the body frame at this step
            let v_body = [
                c * v_world_mps[0] + s * v_world_mps[1],
                -s * v_world_mps[0] + c * v_world_mps[1],
            ];
            let state = [1.5, v_body[0], v_body[1], 0.0, 0.0, 0.0];
            let step = tracker.update(
                &settings,
                None,
                None,
                None,
                &state,
                yaw_rate_rps,
                1.5,
                [None; 3],
                dt_s,
            );
            assert!(!step.scan_rejected);
            let wall = tracker.walls.as_slice()[0];
            let psi_next = psi + yaw_rate_rps * dt_s;
            let expected = [psi_next.cos(), -psi_next.sin(), 0.0];
            let travelled_m = v_world_mps[0] * dt_s * (k + 1) as f64;
            for (a, b) in wall.normal.iter().zip(expected) {
                assert!(
                    (a - b).abs() < 1e-9,
                    "step {k}: normal {:?}, expected {expected:?}",
                    wall.normal
                );
            }
            assert!(
                (wall.distance_m - (2.0 - travelled_m)).abs() < 1e-9,
                "step {k}: {wall:?}"
            );
        }
        let wall = tracker.walls.as_slice()[0];
        assert!(
            (wall.normal[1] + 1.0).abs() < 1e-9 && wall.normal[0].abs() < 1e-9,
            "{wall:?}"
        );
        assert!((wall.distance_m - 1.64).abs() < 1e-9, "{wall:?}");
    }

    const ROOF: [f64; 3] = [0.0, 0.0, 1.0];

    fn roof_row(rows: &PlaneRows) -> Option<f64> {
        rows.as_slice()
            .iter()
            .find(|r| r.normal == ROOF)
            .map(|r| r.distance_m)
    }

    fn floor_row(rows: &PlaneRows) -> PlaneRow {
        *rows.as_slice().iter().find(|r| r.normal == FLOOR_NORMAL).unwrap()
    }

    /// The upward range's roof is held while the readings are missing, dead-reckoned with
    /// the climb rate, for `unknown_hold_s`; then dropped.
    #[test]
    fn the_roof_is_held_for_the_hold_time_then_dropped() {
        let settings = Settings::default();
        let hold_s = settings.navigator.unknown_hold_s;
        let mut tracker = PlaneTracker::new(&settings);
        let up = RangeReading {
            range_m: 2.0,
            range_min_m: 0.1,
            range_max_m: 10.0,
        };
        let (vz, dt_s) = (0.2, 0.05);
        let state = [1.0, 0.0, 0.0, vz, 0.0, 0.0];
        let step = |t: &mut PlaneTracker, up: Option<&RangeReading>| {
            t.update(&settings, None, None, up, &state, 0.0, 1.0, [None; 3], dt_s)
                .rows
        };
        let seen = roof_row(&step(&mut tracker, Some(&up))).unwrap();
        let mut held_s = 0.0;
        for _ in 0..200 {
            held_s += dt_s;
            let roof = roof_row(&step(&mut tracker, None));
            if held_s <= hold_s - 1e-9 {
                let d = roof.unwrap_or_else(|| panic!("dropped after {held_s} s"));
                assert!((d - (seen - vz * held_s)).abs() < 1e-9, "{d} after {held_s} s");
            } else if held_s > hold_s + 1e-9 {
                assert_eq!(roof, None, "still held after {held_s} s (hold {hold_s} s)");
            }
        }
    }

    /// With a live cloud the roof row is the nearer of the upward range's and the cloud's.
    #[test]
    fn the_roof_row_is_the_nearer_of_the_range_and_the_cloud() {
        let settings = Settings::default();
        let state = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let roof = |d: f64| ConstraintPlane {
            normal: ROOF,
            distance_m: d,
        };
        for (range_m, cloud_m) in [(2.0, 1.5), (1.5, 2.0), (1.7, 1.7)] {
            let mut tracker = PlaneTracker::new(&settings);
            tracker.roof = Some(roof(range_m));
            tracker.cloud.roof = Some(roof(cloud_m));
            tracker.cloud.age_s = 0.0;
            let rows = tracker.rows(&settings, &state, 1.0);
            assert_eq!(
                roof_row(&rows),
                Some(range_m.min(cloud_m)),
                "{range_m} / {cloud_m}"
            );
        }
    }

    /// A live cloud's floor sets the floor row only in flight (altitude at least `d_s_floor`)
    /// and when nearer than the altitude; otherwise the row is at the altitude.
    #[test]
    fn a_cloud_floor_counts_in_flight_when_nearer_than_the_altitude() {
        let settings = Settings::default();
        let d_s_floor = settings.perception.floor_safety_distance_m;
        let floor = |d: f64| ConstraintPlane {
            normal: FLOOR_NORMAL,
            distance_m: d,
        };
        for (z_m, cloud_floor_m, want_m) in [
            (1.0, 0.6, 0.6),                                     // a rock under the vehicle in flight
            (1.0, 1.3, 1.0),                                     // farther than the altitude: the altitude
            (0.5 * d_s_floor, 0.1 * d_s_floor, 0.5 * d_s_floor), // taking off: the altitude
        ] {
            let mut tracker = PlaneTracker::new(&settings);
            tracker.cloud.floor = Some(floor(cloud_floor_m));
            tracker.cloud.age_s = 0.0;
            let state = [z_m, 0.0, 0.0, 0.0, 0.0, 0.0];
            let row = floor_row(&tracker.rows(&settings, &state, 1.0));
            assert!(
                (row.distance_m - want_m).abs() < 1e-12,
                "z {z_m}, cloud floor {cloud_floor_m}: {row:?}"
            );
            assert_eq!(row.safety_distance_m, d_s_floor.min(z_m));
        }
    }

    /// Clouds that cannot be reduced are counted, and none is counted as used.
    #[test]
    fn rejected_clouds_are_counted() {
        let settings = Settings::default();
        let mut tracker = PlaneTracker::new(&settings);
        let state = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let bad = PointCloud {
            points_m: &[],
            sensor_offset_m: [0.0; 3],
            range_max_m: f64::NAN,
        };
        for n in 1..=2 {
            tracker.update(
                &settings,
                None,
                Some(&bad),
                None,
                &state,
                0.0,
                1.0,
                [None; 3],
                0.05,
            );
            assert_eq!((tracker.clouds_rejected(), tracker.clouds_used()), (n, 0));
        }
    }

    /// The roof and the floor (vertical normals) do not turn, and no rate turns nothing.
    #[test]
    fn vertical_normals_and_zero_rate_do_not_turn() {
        let mut roof = ConstraintPlane {
            normal: [0.0, 0.0, 1.0],
            distance_m: 1.0,
        };
        turn_with_yaw(&mut roof, 2.0, 0.1);
        assert_eq!(roof.normal, [0.0, 0.0, 1.0]);
        let mut wall = ConstraintPlane {
            normal: [0.6, 0.8, 0.0],
            distance_m: 1.0,
        };
        turn_with_yaw(&mut wall, 0.0, 0.1);
        turn_with_yaw(&mut wall, f64::NAN, 0.1);
        assert_eq!(wall.normal, [0.6, 0.8, 0.0]);
    }
}
