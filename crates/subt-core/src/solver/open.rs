//! The paper's solver: OpEn's PANOC (crate `optimization_engine`) on the inner problems
//! of a quadratic-penalty method (`max(0, g) = 0`, OpEn's F2 form, as the paper) or of an
//! augmented Lagrangian method (`g <= 0`, OpEn's F1 form).
//!
//! The outer loop is written here rather than taken from OpEn's `AlmOptimizer`, because that
//! one allocates on every solve (`PANOCCache::set_akkt_tolerance` and the multiplier copy in
//! its status); the inner PANOC works out of one `PANOCCache` built in [`OpenSolver::new`].
//! Outer iteration `nu` (OpEn's ALM/PM scheme, Sathya et al. 2021, Alg. 2):
//! 1. PANOC on `psi(u) = J(u) + (c/2) sum max(0, g + y/c)^2` over the input box, to `eps_nu`;
//! 2. ALM: `y <- max(0, y + c g)`; penalty: `y = 0` always;
//! 3. stop when the infeasibility (`||max(0, g)||`, or `||y+ - y|| / c` for ALM) is at most
//!    `delta` and `eps_nu = eps`; otherwise grow `c` unless the infeasibility fell by the
//!    sufficient-decrease factor, and shrink `eps_nu`.

use std::cell::RefCell;
use std::time::{Duration, Instant};

use optimization_engine::constraints::Rectangle;
use optimization_engine::core::ExitStatus;
use optimization_engine::panoc::{PANOCCache, PANOCOptimizer};
use optimization_engine::{Problem, SolverError as OpenError};

use super::{SolveReport, SolveStatus, Solver, SolverBackend, SolverError, SolverSettings};
use crate::config::Settings;
use crate::model::{idx, N_OBSTACLES};
use crate::ocp::{project_to_box, Ocp, OcpParams};

/// OpEn PANOC inside a penalty or augmented Lagrangian method. Workspace built once.
pub struct OpenSolver {
    settings: SolverSettings,
    ocp: RefCell<Ocp>,
    panoc: PANOCCache,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// ALM multipliers `y` (5N), zero for the penalty method.
    multipliers: Vec<f64>,
    /// Constraint values `g` (5N) of the current iterate.
    g: Vec<f64>,
    /// The entry guess, kept to fall back on.
    u_entry: Vec<f64>,
}

impl OpenSolver {
    /// Builds the solver and its workspace for `settings` (assumed validated).
    pub fn new(settings: &Settings) -> Self {
        let ocp = Ocp::new(&settings.model, &settings.ocp);
        let n = settings.ocp.n_decision();
        let m = settings.ocp.n_constraints();
        let mut lower = Vec::with_capacity(n);
        let mut upper = Vec::with_capacity(n);
        for _ in 0..settings.ocp.horizon {
            lower.extend_from_slice(&settings.ocp.input_min());
            upper.extend_from_slice(&settings.ocp.input_max());
        }
        OpenSolver {
            settings: settings.solver.clone(),
            ocp: RefCell::new(ocp),
            panoc: PANOCCache::new(n, settings.solver.tolerance, settings.solver.lbfgs_memory),
            lower,
            upper,
            multipliers: vec![0.0; m],
            g: vec![0.0; m],
            u_entry: vec![0.0; n],
        }
    }

    fn is_alm(&self) -> bool {
        self.settings.backend == SolverBackend::OpenAlm
    }

    /// One PANOC solve of the inner problem at penalty `c`.
    fn inner_solve(
        &mut self,
        p: &OcpParams,
        u: &mut [f64],
        penalty: f64,
        tolerance: f64,
        time_left: Option<Duration>,
    ) -> Result<(ExitStatus, usize), OpenError> {
        let ocp = &self.ocp;
        let y = if self.settings.backend == SolverBackend::OpenAlm {
            Some(&self.multipliers[..])
        } else {
            None
        };
        let cost = |u: &[f64], c: &mut f64| -> Result<(), OpenError> {
            *c = ocp.borrow_mut().augmented_cost(p, u, penalty, y);
            Ok(())
        };
        let grad = |u: &[f64], g: &mut [f64]| -> Result<(), OpenError> {
            ocp.borrow_mut().augmented_cost_grad(p, u, penalty, y, g);
            Ok(())
        };
        let bounds = Rectangle::new(Some(&self.lower), Some(&self.upper));
        let problem = Problem::new(&bounds, grad, cost);
        self.panoc.reset();
        let mut optimizer = PANOCOptimizer::new(problem, &mut self.panoc)
            .with_tolerance(tolerance)
            .with_max_iter(self.settings.max_inner_iterations);
        if let Some(t) = time_left {
            optimizer = optimizer.with_max_duration(t);
        }
        let status = optimizer.solve(u)?;
        Ok((status.exit_status(), status.iterations()))
    }

    /// The infeasibility measure of the outer loop, after updating the ALM multipliers.
    fn update_multipliers(&mut self, p: &OcpParams, u: &[f64], penalty: f64) -> f64 {
        self.ocp.borrow_mut().constraints(p, u, &mut self.g);
        if self.is_alm() {
            let mut change_sq = 0.0;
            for (y, g) in self.multipliers.iter_mut().zip(self.g.iter()) {
                let y_next = (*y + penalty * g).max(0.0);
                change_sq += (y_next - *y) * (y_next - *y);
                *y = y_next;
            }
            change_sq.sqrt() / penalty
        } else {
            self.g.iter().map(|g| g.max(0.0).powi(2)).sum::<f64>().sqrt()
        }
    }

    /// Whether `x0` is already inside the safety distance on some axis.
    fn starts_inside_safety_distance(p: &OcpParams) -> bool {
        (0..N_OBSTACLES).any(|a| p.x0[idx::D0 + a] < p.safety_distance_m)
    }
}

impl Solver for OpenSolver {
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let started = Instant::now();
        let backend = self.name();
        if u.len() != self.lower.len() {
            return Err(SolverError::WrongDimension {
                got: u.len(),
                expected: self.lower.len(),
            });
        }
        if let Some(field) = p.first_non_finite() {
            self.ocp.borrow().hover_guess(u);
            return Err(SolverError::NonFiniteParameter(field));
        }
        if u.iter().any(|v| !v.is_finite()) {
            self.ocp.borrow().hover_guess(u);
        }
        project_to_box(&self.ocp.borrow().settings, u);
        self.u_entry.copy_from_slice(u);
        self.multipliers.fill(0.0);

        let s = self.settings.clone();
        let budget = (s.max_time_us > 0).then(|| Duration::from_micros(s.max_time_us));
        let mut penalty = s.initial_penalty;
        let mut tolerance = s.initial_tolerance.max(s.tolerance);
        let mut infeasibility_prev = f64::INFINITY;
        let mut status = SolveStatus::NotConverged;
        let (mut inner_total, mut outer) = (0usize, 0usize);
        let mut failure = None;
        while outer < s.max_outer_iterations {
            let time_left = match budget {
                Some(b) => match b.checked_sub(started.elapsed()) {
                    Some(t) => Some(t),
                    None => {
                        status = SolveStatus::OutOfTime;
                        break;
                    }
                },
                None => None,
            };
            outer += 1;
            let (exit, iters) = match self.inner_solve(p, u, penalty, tolerance, time_left) {
                Ok(r) => r,
                Err(e) => {
                    failure = Some(format!(
                        "{e:?} in outer iteration {outer} (penalty {penalty:.3e})"
                    ));
                    break;
                }
            };
            inner_total += iters;
            let infeasibility = self.update_multipliers(p, u, penalty);
            if exit == ExitStatus::NotConvergedOutOfTime {
                status = SolveStatus::OutOfTime;
                break;
            }
            if infeasibility <= s.constraint_tolerance_m
                && tolerance <= s.tolerance
                && exit == ExitStatus::Converged
            {
                status = SolveStatus::Converged;
                break;
            }
            if outer > 1 && infeasibility > s.sufficient_decrease_coefficient * infeasibility_prev {
                penalty *= s.penalty_update_factor;
            } else if outer == 1 && infeasibility > s.constraint_tolerance_m {
                penalty *= s.penalty_update_factor;
            }
            infeasibility_prev = infeasibility;
            tolerance = (tolerance * s.tolerance_update_factor).max(s.tolerance);
        }
        if failure.is_some() || u.iter().any(|v| !v.is_finite()) {
            u.copy_from_slice(&self.u_entry);
        }
        let (cost, max_violation_m) = self.ocp.borrow_mut().cost_and_violation(p, u);
        if let Some(reason) = failure {
            return Err(SolverError::Backend { backend, reason });
        }
        if status != SolveStatus::Converged
            && max_violation_m > s.constraint_tolerance_m
            && Self::starts_inside_safety_distance(p)
        {
            status = SolveStatus::Infeasible;
        }
        Ok(SolveReport {
            status,
            cost,
            max_violation_m,
            iterations: inner_total,
            outer_iterations: outer,
            penalty,
        })
    }

    fn name(&self) -> &'static str {
        self.settings.backend.as_str()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::NU;

    fn params() -> OcpParams {
        OcpParams {
            x0: [1.0, 0.8, 0.0, 0.0, 0.0, 0.0, 2.0, 8.0, 3.0, 3.0, 4.0],
            z_ref_m: 1.0,
            vx_ref_mps: 1.2,
            vy_ref_mps: 0.0,
            u_prev: [0.0, 0.0, 9.8],
            safety_distance_m: 1.0,
        }
    }

    #[test]
    fn nan_parameter_is_an_error_with_finite_fallback() {
        let settings = Settings::default();
        let mut solver = OpenSolver::new(&settings);
        let mut p = params();
        p.x0[3] = f64::NAN;
        let mut u = vec![0.0; settings.ocp.n_decision()];
        let err = solver.solve(&p, &mut u).unwrap_err();
        assert!(err.to_string().contains("x0[3]"), "{err}");
        assert!(u.iter().all(|v| v.is_finite()));
        assert_eq!(u[2], settings.model.gravity_mps2);
    }

    #[test]
    fn wall_ahead_is_respected() {
        for backend in [SolverBackend::OpenPenalty, SolverBackend::OpenAlm] {
            let mut settings = Settings::default();
            settings.solver.backend = backend;
            let mut solver = OpenSolver::new(&settings);
            let mut u = vec![0.0; settings.ocp.n_decision()];
            for uj in u.chunks_exact_mut(NU) {
                uj[2] = 9.8;
            }
            let report = solver.solve(&params(), &mut u).unwrap();
            assert_eq!(report.status, SolveStatus::Converged, "{backend:?}: {report:?}");
            assert!(report.max_violation_m <= 1e-5, "{backend:?}: {report:?}");
        }
    }
}
