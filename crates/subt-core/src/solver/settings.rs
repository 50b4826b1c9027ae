//! `[solver]`: the backend choice; each backend's knobs are in its own table
//! (`[solver.open]`: [`OpenSettings`], `[solver.sqp]`: [`SqpSettings`]).

use serde::{Deserialize, Serialize};

use super::open_settings::OpenSettings;
use super::sqp::SqpSettings;
use crate::settings_doc::{key, Allowed, KeyDoc};
use crate::validate::ConfigError;

/// Which solver backend runs the NMPC.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverBackend {
    /// The paper's solver: OpEn PANOC inside a quadratic penalty method on
    /// `max(0, g) = 0` (F2 form).
    OpenPenalty,
    /// OpEn PANOC inside the augmented Lagrangian method on `g in (-inf, 0]` (F1 form).
    OpenAlm,
    /// Riccati-based primal-dual interior-point SQP ([`super::SqpSolver`], `[solver.sqp]`).
    Sqp,
}

impl SolverBackend {
    /// Parses a backend name as written in settings and on the command line.
    pub fn parse(name: &str) -> Result<Self, ConfigError> {
        match name {
            "open-penalty" => Ok(SolverBackend::OpenPenalty),
            "open-alm" => Ok(SolverBackend::OpenAlm),
            "sqp" => Ok(SolverBackend::Sqp),
            other => Err(ConfigError::bad(
                "solver.backend",
                format!("unknown backend `{other}` (expected open-penalty, open-alm or sqp)"),
            )),
        }
    }

    /// Every backend, in the order benchmarks list them.
    pub fn all() -> &'static [SolverBackend] {
        &[
            SolverBackend::OpenPenalty,
            SolverBackend::OpenAlm,
            SolverBackend::Sqp,
        ]
    }

    /// The table that holds this backend's settings: `solver.open` or `solver.sqp`.
    pub fn settings_table(&self) -> &'static str {
        match self {
            SolverBackend::OpenPenalty | SolverBackend::OpenAlm => "solver.open",
            SolverBackend::Sqp => "solver.sqp",
        }
    }

    /// The name as written in settings.
    pub fn as_str(&self) -> &'static str {
        match self {
            SolverBackend::OpenPenalty => "open-penalty",
            SolverBackend::OpenAlm => "open-alm",
            SolverBackend::Sqp => "sqp",
        }
    }
}

/// `[solver]`: which backend runs, and each backend's own table. Nothing but `backend` sits
/// at this level, so that a knob always belongs to one backend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SolverSettings {
    /// Backend. Default: `sqp` (as accurate as `open-alm` on every anchor instance, ~10x faster).
    pub backend: SolverBackend,
    /// Settings of the `open-penalty` and `open-alm` backends (`[solver.open]`).
    pub open: OpenSettings,
    /// Settings of the `sqp` backend (`[solver.sqp]`).
    pub sqp: SqpSettings,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            backend: SolverBackend::Sqp,
            open: OpenSettings::default(),
            sqp: SqpSettings::default(),
        }
    }
}

impl SolverSettings {
    /// Key table of `[solver]` (see [`crate::settings_doc`]).
    pub const KEY_DOCS: &'static [KeyDoc] = &[key(
        "backend",
        "-",
        Allowed::OneOf(&["sqp", "open-alm", "open-penalty"]),
        "Solver backend of the NMPC: `sqp` (Riccati interior-point SQP, `[solver.sqp]`), `open-alm` or `open-penalty` (OpEn PANOC, `[solver.open]`)",
    )];

    /// Time budget of one solve of the active backend [us]; 0 means none. Whatever needs
    /// "the solver's budget" (the simulator's budget check, the reports) asks this.
    pub fn max_time_us(&self) -> u64 {
        match self.backend {
            SolverBackend::OpenPenalty | SolverBackend::OpenAlm => self.open.max_time_us,
            SolverBackend::Sqp => self.sqp.max_time_us,
        }
    }

    /// The same settings with every backend's wall-clock budget off (`max_time_us = 0`): the
    /// answer then depends on the iteration limits only, never on the machine's load (the
    /// simulator's default, `run.wall_clock_budget = false`).
    pub fn without_time_budget(&self) -> SolverSettings {
        let mut s = self.clone();
        s.open.max_time_us = 0;
        s.sqp.max_time_us = 0;
        s
    }

    /// The TOML table of the active backend's settings, e.g. `solver.sqp`.
    pub fn active_table(&self) -> &'static str {
        self.backend.settings_table()
    }

    /// Checks every field; names the first bad one.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.open.validate()?;
        self.sqp.validate()?;
        Ok(())
    }
}
