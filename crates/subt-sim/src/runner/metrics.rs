//! Run metrics (`metrics.json`): safety (collision, clearance, per-axis distances), progress
//! (distance, speed, path coverage), solver time and budget.
//!
//! **Path coverage.** The world's centreline path between the start's projection on it and
//! the mission's target (`mission.target_along_m`, default the path's end) is cut into bins of
//! `mission.coverage_bin_m`. A bin is covered when the true position, projected on the path
//! (horizontally), falls in it while no more than `mission.coverage_max_off_path_m` from
//! the path. Outbound and homebound bins are counted apart; a one-way mission's coverage is
//! `outbound / bins`, a mission with a `return` is `(outbound + homebound) / (2 bins)` (there
//! and back). Worlds without a path have no coverage (`null`).
//!
//! **Walls told from the floor.** `min_clearance_m` is the distance to the whole mesh, and in
//! a tunnel flown at 1 m that is the floor below (the OCP has no floor constraint: the paper's
//! five planes are x+, x-, y+, y-, z+). `min_wall_clearance_m` is the clearance to the walls
//! and the roof only ([`wall_clearance_m`]): what the collision constraints `d^a >= d_s` are
//! about, so it is the number that shows whether `d_s` was kept.

use serde::Serialize;
use subt_core::stats::quantile_sorted;

use super::faults::{ControlPeriodCounts, FaultMetrics};
use super::log::LogRow;
use crate::world::World;

/// Rays of [`wall_clearance_m`]: straight up, a world-horizontal ring every 5 degrees and a
/// ring 45 degrees up every 15 degrees.
const WALL_RING_RAYS: usize = 72;
const WALL_UPPER_RAYS: usize = 24;
const WALL_RAYS: usize = 1 + WALL_RING_RAYS + WALL_UPPER_RAYS;

/// Direction of ray `k` of [`wall_clearance_m`] (0: up, then the level ring, then the upper).
fn wall_ray(k: usize) -> [f64; 3] {
    let up = std::f64::consts::FRAC_1_SQRT_2;
    let (k, n, horizontal, vertical) = match k {
        0 => return [0.0, 0.0, 1.0],
        k if k <= WALL_RING_RAYS => (k - 1, WALL_RING_RAYS, 1.0, 0.0),
        k => (k - 1 - WALL_RING_RAYS, WALL_UPPER_RAYS, up, up),
    };
    let (s, c) = (std::f64::consts::TAU * k as f64 / n as f64).sin_cos();
    [horizontal * c, horizontal * s, vertical]
}

/// True clearance to the walls and the roof, never the floor below, m: the shortest hit of
/// rays from the body centre straight up, in a world-horizontal ring (every 5 degrees) and a
/// ring 45 degrees up (every 15 degrees), within `max_range_m` (`inf` when nothing is hit).
/// Every ray is level or points up, so the floor under the vehicle is never seen; on a flat
/// wall the ring's 5-degree spacing overestimates the perpendicular distance by at most
/// `1/cos(2.5 deg) - 1` = 0.1 %. No allocation.
///
/// Each ray looks only for a hit nearer than the shortest so far ([`World::cast_ray_nearer`]),
/// so the BVH prunes more of its nodes: the same minimum as every ray cast to `max_range_m`
/// (a test compares the two bit for bit), 40 % fewer instructions.
pub(crate) fn wall_clearance_m(world: &World, position_world_m: [f64; 3], max_range_m: f64) -> f64 {
    let mut best = f64::INFINITY;
    for k in 0..WALL_RAYS {
        if let Some(d) = world.cast_ray_nearer(position_world_m, wall_ray(k), max_range_m, best) {
            best = best.min(d);
        }
    }
    best
}

/// Axis names in the order of the OCP's distances.
pub const AXIS_NAMES: [&str; 5] = ["dxp", "dxm", "dyp", "dym", "dzp"];

/// One obstacle axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxisMetrics {
    /// Smallest distance perception measured, m (`null` if never measured).
    pub min_measured_m: Option<f64>,
    /// Smallest true distance along the axis, m (`null` if never within range).
    pub min_true_m: Option<f64>,
    /// Time the true distance was below `d_s`, s.
    pub time_closer_than_ds_s: f64,
    /// Time the measured distance was below `d_s`, s.
    pub time_measured_closer_than_ds_s: f64,
}

/// The five axes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AxesMetrics {
    /// Forward, x+.
    pub dxp: AxisMetrics,
    /// Backward, x-.
    pub dxm: AxisMetrics,
    /// Left, y+.
    pub dyp: AxisMetrics,
    /// Right, y-.
    pub dym: AxisMetrics,
    /// Up, z+.
    pub dzp: AxisMetrics,
}

/// Median, 99th percentile and maximum of the step time, us.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverTimes {
    /// Median, us.
    pub median: f64,
    /// 99th percentile (nearest rank), us.
    pub p99: f64,
    /// 99.9th percentile (nearest rank), us.
    pub p999: f64,
    /// Maximum, us.
    pub max: f64,
}

/// Median, p99, p99.9 and max of step times (nearest rank, `subt_core::stats`); entries that
/// are not finite are skipped; all 0 when none is left.
pub(crate) fn step_times(values: impl Iterator<Item = f64>) -> SolverTimes {
    let mut times: Vec<f64> = values.filter(|v| v.is_finite()).collect();
    times.sort_by(f64::total_cmp);
    let pick = |q: f64| quantile_sorted(&times, q).unwrap_or(0.0);
    SolverTimes {
        median: pick(0.5),
        p99: pick(0.99),
        p999: pick(0.999),
        max: times.last().copied().unwrap_or(0.0),
    }
}

/// Coverage details.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CoverageMetrics {
    /// Length of the world's path, m.
    pub path_length_m: f64,
    /// Start of the measured stretch (the start's projection), m along the path.
    pub from_m: f64,
    /// End of the measured stretch (the mission's target), m along the path.
    pub to_m: f64,
    /// Bin length, m.
    pub bin_m: f64,
    /// Number of bins.
    pub bins: usize,
    /// Bins covered outbound.
    pub outbound_bins: usize,
    /// Bins covered on the way back (after a `return`).
    pub homebound_bins: usize,
    /// Whether the mission had a `return` (coverage counts both ways).
    pub there_and_back: bool,
}

/// Step counts by solver status.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StatusCounts {
    /// Converged.
    pub converged: u64,
    /// Stopped at the acceptable level (`sqp`'s real-time limit; flown like converged).
    pub acceptable: u64,
    /// Infeasible (least-violating answer).
    pub infeasible: u64,
    /// Iteration budget spent (`sqp`: the real-time budget on a feasible iterate, or the
    /// iteration limit).
    pub not_converged: u64,
    /// Time budget spent.
    pub out_of_time: u64,
    /// No report (fallback before or instead of a solve).
    pub none: u64,
}

/// Estimator error against the truth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EstimatorMetrics {
    /// RMS error of the altitude above the floor, m.
    pub rms_z_error_m: f64,
    /// RMS error of the horizontal velocity (heading frame, both axes), m/s.
    pub rms_v_error_mps: f64,
    /// Largest altitude error, m.
    pub max_z_error_m: f64,
}

/// Everything `metrics.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunMetrics {
    /// Scenario name.
    pub scenario: String,
    /// World name.
    pub world: String,
    /// Seed.
    pub seed: u64,
    /// Hash of the effective scenario (`scenario.toml`).
    pub settings_hash: String,
    /// Solver backend.
    pub solver_backend: String,
    /// Why the run ended: `mission_done`, `duration` or `collision`.
    pub end_reason: String,
    /// Final mission phase.
    pub final_phase: String,
    /// Simulated time flown, s.
    pub simulated_s: f64,
    /// Control steps.
    pub steps: usize,
    /// Whether the body ever touched the mesh.
    pub collided: bool,
    /// Time of the first contact, s.
    pub first_collision_s: Option<f64>,
    /// Safety distance `d_s`, m.
    pub safety_distance_m: f64,
    /// Smallest true clearance (body centre to mesh), m, in flight: over the steps whose
    /// mission phase is not `takeoff`, `land` or `landed` (standing on the floor, the floor
    /// is `body_radius + landing_gear` away by construction). A run that never left the
    /// take-off takes the minimum over every step (so the value is always a number).
    pub min_clearance_m: f64,
    /// When it occurred, s.
    pub min_clearance_at_s: f64,
    /// Smallest true clearance over every step, take-off and landing included, m.
    pub min_clearance_all_m: f64,
    /// Smallest true clearance to the walls and the roof (never the floor below,
    /// `wall_clearance_m`) in flight (same phases as `min_clearance_m`), m; `null` when no
    /// wall or roof was ever within range.
    pub min_wall_clearance_m: Option<f64>,
    /// When it occurred, s.
    pub min_wall_clearance_at_s: f64,
    /// Per obstacle axis.
    pub axes: AxesMetrics,
    /// Length of the true trajectory, m.
    pub distance_travelled_m: f64,
    /// `distance_travelled_m / simulated_s`, m/s.
    pub mean_speed_mps: f64,
    /// Fraction of the path covered (module docs), `null` without a path.
    pub path_coverage: Option<f64>,
    /// Coverage details.
    pub coverage: Option<CoverageMetrics>,
    /// Wall time of `Navigator::step` (estimate, perception, heading, solve), us.
    pub solver_us: SolverTimes,
    /// Thread CPU time of `Navigator::step`, us: the wall time less the time the thread was
    /// preempted (on a shared machine the wall-time tail is the scheduler's, not the solver's).
    pub solver_cpu_us: SolverTimes,
    /// Thread CPU time of handing each 3D lidar sweep to the controller as it arrived, us: the
    /// onboard core's checks and copy and the navigator's reduction of the cloud to planes
    /// (`Navigator::on_cloud`), which the step then does not spend; absent without a 3D lidar.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cloud_cpu_us: Option<SolverTimes>,
    /// Solver iterations per solve (`solver_iterations` in the log), the same quantiles as
    /// the times (counts, not us; all 0 without a solve).
    pub solver_iterations: SolverTimes,
    /// Budget per step, us (`solver.max_time_us`, or `Ts`).
    pub solve_budget_us: f64,
    /// Steps over the budget.
    pub budget_misses: u64,
    /// Steps that did not fly this step's NMPC answer (the shifted previous plan or the brake).
    pub fallbacks: u64,
    /// Of `fallbacks`, the steps that flew the last good plan, shifted (`held_plan:*` in the log).
    #[serde(default)]
    pub held_plans: u64,
    /// Steps by solver status.
    pub solver_status: StatusCounts,
    /// Estimator error.
    pub estimator: EstimatorMetrics,
    /// Plant commands refused as non-finite (should be 0).
    pub rejected_commands: u64,
    /// What the faults did (`runner/faults.rs`; all 0 without faults).
    pub faults: FaultMetrics,
    /// What the navigator did against late, spiky and vanished inputs.
    pub inputs: InputMetrics,
}

/// What the navigator did against late, spiky and vanished inputs (issue 11; all 0 for a
/// controller without the navigator, and without latency, spikes or wet walls).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct InputMetrics {
    /// Steps that predicted an input to now (latency compensation).
    pub compensated_steps: u64,
    /// Largest age compensated \[s\].
    pub compensated_age_max_s: f64,
    /// Scan beams rejected as range spikes (`perception.spike_filter`).
    pub spikes_rejected: u64,
    /// Upward range readings rejected as spikes.
    pub range_spikes_rejected: u64,
    /// Sector-steps held as dropped out (a wet wall) instead of free
    /// (`navigator.vanished_hold_s`).
    pub vanished_sector_steps: u64,
}

impl InputMetrics {
    /// The navigator's counts.
    pub fn of(navigator: &subt_core::navigator::Navigator) -> Self {
        InputMetrics {
            compensated_steps: navigator.compensated_steps(),
            compensated_age_max_s: navigator.compensated_age_max_s(),
            spikes_rejected: navigator.scan_spikes_rejected(),
            range_spikes_rejected: navigator.range_spikes_rejected(),
            vanished_sector_steps: navigator.vanished_sector_steps(),
        }
    }
}

/// Running minima and sums, updated per log row; no allocation after set-up.
#[derive(Debug, Clone)]
pub(crate) struct MetricsAccumulator {
    safety_distance_m: f64,
    dt_s: f64,
    min_clearance: (f64, f64),
    min_clearance_all_m: f64,
    min_wall_clearance: (f64, f64),
    min_measured: [Option<f64>; 5],
    min_true: [f64; 5],
    time_closer: [f64; 5],
    time_measured_closer: [f64; 5],
    distance_m: f64,
    last_position: Option<[f64; 3]>,
    outbound: Vec<bool>,
    homebound: Vec<bool>,
    coverage_from_m: f64,
    coverage_to_m: f64,
    coverage_bin_m: f64,
    coverage_max_off_m: f64,
    status: StatusCounts,
    fallbacks: u64,
    held_plans: u64,
    budget_misses: u64,
    budget_us: f64,
    z_err_sq: f64,
    v_err_sq: f64,
    max_z_err: f64,
    rows: usize,
}

impl MetricsAccumulator {
    /// `coverage`: `(from_m, to_m, bin_m, max_off_path_m)` along the path, or `None`.
    pub(crate) fn new(
        safety_distance_m: f64,
        dt_s: f64,
        budget_us: f64,
        coverage: Option<(f64, f64, f64, f64)>,
    ) -> Self {
        let (from, to, bin, off) = coverage.unwrap_or((0.0, 0.0, 1.0, 0.0));
        let bins = if coverage.is_some() && to > from {
            ((to - from) / bin).ceil() as usize
        } else {
            0
        };
        MetricsAccumulator {
            safety_distance_m,
            dt_s,
            min_clearance: (f64::INFINITY, 0.0),
            min_clearance_all_m: f64::INFINITY,
            min_wall_clearance: (f64::INFINITY, 0.0),
            min_measured: [None; 5],
            min_true: [f64::INFINITY; 5],
            time_closer: [0.0; 5],
            time_measured_closer: [0.0; 5],
            distance_m: 0.0,
            last_position: None,
            outbound: vec![false; bins],
            homebound: vec![false; bins],
            coverage_from_m: from,
            coverage_to_m: to,
            coverage_bin_m: bin,
            coverage_max_off_m: off,
            status: StatusCounts::default(),
            fallbacks: 0,
            held_plans: 0,
            budget_misses: 0,
            budget_us,
            z_err_sq: 0.0,
            v_err_sq: 0.0,
            max_z_err: 0.0,
            rows: 0,
        }
    }

    /// Adds one control step. `along` is the path projection `(along_m, off_path_m)`,
    /// `homebound` whether the mission is on its way back, `true_z_m` the true height above
    /// the floor, `in_flight` whether the phase is one of flight (not take-off or landing).
    pub(crate) fn add(
        &mut self,
        row: &LogRow,
        along: Option<(f64, f64)>,
        homebound: bool,
        in_flight: bool,
        true_z_m: Option<f64>,
    ) {
        self.rows += 1;
        self.min_clearance_all_m = self.min_clearance_all_m.min(row.clearance_m);
        if in_flight && row.clearance_m < self.min_clearance.0 {
            self.min_clearance = (row.clearance_m, row.t_s);
        }
        if in_flight && row.wall_clearance_m < self.min_wall_clearance.0 {
            self.min_wall_clearance = (row.wall_clearance_m, row.t_s);
        }
        let ds = self.safety_distance_m;
        for a in 0..5 {
            if let Some(m) = row.measured_m[a] {
                self.min_measured[a] = Some(self.min_measured[a].map_or(m, |v: f64| v.min(m)));
                if m < ds {
                    self.time_measured_closer[a] += self.dt_s;
                }
            }
            self.min_true[a] = self.min_true[a].min(row.true_m[a]);
            if row.true_m[a] < ds {
                self.time_closer[a] += self.dt_s;
            }
        }
        let p = row.position_world_m;
        if let Some(q) = self.last_position {
            self.distance_m += ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        }
        self.last_position = Some(p);
        if let Some((along_m, off_m)) = along {
            let bins = if homebound {
                &mut self.homebound
            } else {
                &mut self.outbound
            };
            let rel = along_m - self.coverage_from_m;
            if off_m <= self.coverage_max_off_m && rel >= 0.0 && along_m <= self.coverage_to_m {
                let k = (rel / self.coverage_bin_m) as usize;
                if let Some(b) = bins.get_mut(k) {
                    *b = true;
                }
            }
        }
        match row.solver_status {
            "converged" => self.status.converged += 1,
            "acceptable" => self.status.acceptable += 1,
            "infeasible" => self.status.infeasible += 1,
            "not_converged" => self.status.not_converged += 1,
            "out_of_time" => self.status.out_of_time += 1,
            _ => self.status.none += 1,
        }
        if !row.fallback.is_empty() {
            self.fallbacks += 1;
            if row.fallback.starts_with("held_plan") {
                self.held_plans += 1;
            }
        }
        if row.solve_us > self.budget_us {
            self.budget_misses += 1;
        }
        if let Some(z) = true_z_m {
            let e = (row.estimate[0] - z).abs();
            self.z_err_sq += e * e;
            self.max_z_err = self.max_z_err.max(e);
        }
        let ev = [
            row.estimate[1] - row.v_heading_mps[0],
            row.estimate[2] - row.v_heading_mps[1],
        ];
        self.v_err_sq += ev[0] * ev[0] + ev[1] * ev[1];
    }

    /// Closes the books. `rows` gives the step times (sorted here, once).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn finish(
        &self,
        rows: &[LogRow],
        header: MetricsHeader,
        collided: bool,
        first_collision_s: Option<f64>,
        there_and_back: bool,
        path_length_m: Option<f64>,
        rejected_commands: u64,
    ) -> RunMetrics {
        let solver_us = step_times(rows.iter().map(|r| r.solve_us));
        let solver_cpu_us = step_times(rows.iter().map(|r| r.solve_cpu_us));
        let solver_iterations = step_times(rows.iter().filter_map(|r| r.solver_iterations).map(|k| k as f64));
        let axis = |a: usize| AxisMetrics {
            min_measured_m: self.min_measured[a],
            min_true_m: self.min_true[a].is_finite().then_some(self.min_true[a]),
            time_closer_than_ds_s: self.time_closer[a],
            time_measured_closer_than_ds_s: self.time_measured_closer[a],
        };
        let simulated_s = rows.last().map_or(0.0, |r| r.t_s + self.dt_s);
        let bins = self.outbound.len();
        let outbound_bins = self.outbound.iter().filter(|b| **b).count();
        let homebound_bins = self.homebound.iter().filter(|b| **b).count();
        let coverage = path_length_m.map(|len| CoverageMetrics {
            path_length_m: len,
            from_m: self.coverage_from_m,
            to_m: self.coverage_to_m,
            bin_m: self.coverage_bin_m,
            bins,
            outbound_bins,
            homebound_bins,
            there_and_back,
        });
        let path_coverage = coverage.filter(|c| c.bins > 0).map(|c| {
            if there_and_back {
                (c.outbound_bins + c.homebound_bins) as f64 / (2 * c.bins) as f64
            } else {
                c.outbound_bins as f64 / c.bins as f64
            }
        });
        let n = self.rows.max(1) as f64;
        RunMetrics {
            scenario: header.scenario,
            world: header.world,
            seed: header.seed,
            settings_hash: header.settings_hash,
            solver_backend: header.solver_backend,
            end_reason: header.end_reason,
            final_phase: header.final_phase,
            simulated_s,
            steps: rows.len(),
            collided,
            first_collision_s,
            safety_distance_m: self.safety_distance_m,
            min_clearance_m: if self.min_clearance.0.is_finite() {
                self.min_clearance.0
            } else {
                self.min_clearance_all_m
            },
            min_clearance_at_s: self.min_clearance.1,
            min_clearance_all_m: self.min_clearance_all_m,
            min_wall_clearance_m: self
                .min_wall_clearance
                .0
                .is_finite()
                .then_some(self.min_wall_clearance.0),
            min_wall_clearance_at_s: self.min_wall_clearance.1,
            axes: AxesMetrics {
                dxp: axis(0),
                dxm: axis(1),
                dyp: axis(2),
                dym: axis(3),
                dzp: axis(4),
            },
            distance_travelled_m: self.distance_m,
            mean_speed_mps: if simulated_s > 0.0 {
                self.distance_m / simulated_s
            } else {
                0.0
            },
            path_coverage,
            coverage,
            solver_us,
            solver_cpu_us,
            cloud_cpu_us: None,
            solver_iterations,
            solve_budget_us: self.budget_us,
            budget_misses: self.budget_misses,
            fallbacks: self.fallbacks,
            held_plans: self.held_plans,
            solver_status: self.status,
            estimator: EstimatorMetrics {
                rms_z_error_m: (self.z_err_sq / n).sqrt(),
                rms_v_error_mps: (self.v_err_sq / (2.0 * n)).sqrt(),
                max_z_error_m: self.max_z_err,
            },
            rejected_commands,
            faults: FaultMetrics::new(Default::default(), ControlPeriodCounts::nominal(self.dt_s)),
            inputs: InputMetrics::default(),
        }
    }
}

/// The names that go at the top of [`RunMetrics`].
#[derive(Debug, Clone)]
pub(crate) struct MetricsHeader {
    pub(crate) scenario: String,
    pub(crate) world: String,
    pub(crate) seed: u64,
    pub(crate) settings_hash: String,
    pub(crate) solver_backend: String,
    pub(crate) end_reason: String,
    pub(crate) final_phase: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rays cast only as far as the shortest hit so far give the minimum
    /// of every ray cast to the full range, bit for bit: at 500 points along and about the
    /// path of each SubT mesh (0.5-1.2 m off it sideways and 0.3-1.2 m up), and with a range
    /// shorter than the nearest wall (no hit: infinite either way).
    #[test]
    fn bounded_rays_give_the_minimum_of_full_rays() {
        const POINTS: usize = 500;
        for name in [
            "subt_indian_tunnel",
            "subt_cave_straight_80m",
            "subt_simple_tunnel_02",
            "subt_tunnel_tile_1",
        ] {
            let world = World::builtin(name).expect("a built-in mesh");
            let path = world.path_world_m();
            assert!(path.len() >= 2, "{name} has a path");
            let mut finite = 0;
            for k in 0..POINTS {
                let x = (k as f64 + 0.5) / POINTS as f64 * (path.len() - 1) as f64;
                let i = (x as usize).min(path.len() - 2);
                let g = x - i as f64;
                let (a, b) = (path[i], path[i + 1]);
                let off = [
                    0.5 + 0.7 * ((k % 7) as f64 / 6.0),
                    0.0,
                    0.3 + 0.9 * ((k % 5) as f64 / 4.0),
                ];
                let side = if k % 2 == 0 { 1.0 } else { -0.5 };
                let p = [0, 1, 2].map(|j| a[j] + g * (b[j] - a[j]) + off[j] * side);
                for range_m in [15.0, 0.2] {
                    let full = (0..WALL_RAYS)
                        .filter_map(|r| world.cast_ray(p, wall_ray(r), range_m))
                        .fold(f64::INFINITY, f64::min);
                    let bounded = wall_clearance_m(&world, p, range_m);
                    assert_eq!(
                        full.to_bits(),
                        bounded.to_bits(),
                        "{name} at {p:?}, range {range_m}"
                    );
                    finite += usize::from(full.is_finite());
                }
            }
            assert!(finite >= POINTS, "{name}: most points see a wall ({finite})");
        }
    }
}
