//! The closed-loop simulator: scenario files, missions, the fixed-step loop around
//! `subt_core::navigator::Navigator`, the run log, metrics and the tunnel map.
//!
//! ```no_run
//! use subt_sim::runner::{shipped_scenario, ClosedLoop};
//!
//! let scenario = shipped_scenario("paper_tunnel_6x4")?;
//! let outcome = ClosedLoop::new(&scenario)?.finish();
//! assert!(!outcome.metrics.collided);
//! # Ok::<(), subt_sim::SimError>(())
//! ```

mod baseline;
mod closed_loop;
mod controller;
mod cpu_time;
mod faults;
mod log;
mod metrics;
mod mission;
mod outline;
mod progress;
mod route;
mod scenario;
mod shipped;

pub use baseline::{Baseline, Selected};
pub use closed_loop::{ClosedLoop, EndReason, RunOutcome, FLOW_STD_FLOOR_MPS};
pub use controller::{ControlContext, Controller, InProcess};
pub use cpu_time::thread_cpu_time_s;
pub use faults::{
    ControlPeriodCounts, FaultMetrics, JitterDistribution, LoopFaults, JITTER_STREAM, MAX_JITTER_FRACTION,
    MAX_SOLVER_ITERATIONS, MIN_PERIOD_FRACTION,
};
pub use log::{write_log_csv, LogRow, LOG_COLUMNS};
pub use metrics::{
    AxesMetrics, AxisMetrics, CoverageMetrics, EstimatorMetrics, InputMetrics, RunMetrics, SolverTimes,
    StatusCounts, AXIS_NAMES,
};
pub use mission::{
    Mission, MissionAction, MissionCommand, MissionInput, MissionOutput, MissionPhase, MissionSettings,
    RouteStretch,
};
pub use outline::{world_outline, write_outline_csv, OutlineSegment};
pub use progress::PathTracker;
pub use scenario::{merge_onto, ReferenceSpec, RunSpec, Scenario, StartSpec, WorldSource, MAX_DURATION_S};
pub use shipped::{shipped_scenario, SHIPPED_SCENARIOS};
pub use subt_baselines::{BaselineSettings, ControllerKind};
