//! The paper's solver: OpEn's PANOC (crate `optimization_engine`) on the inner problems of
//! a quadratic-penalty method (`max(0, g) = 0`, OpEn's F2 form, as the paper) or of an
//! augmented Lagrangian method (`g <= 0`, OpEn's F1 form).
//!
//! The outer loop is written here rather than taken from OpEn's `AlmOptimizer`, because that
//! one allocates on every solve (`PANOCCache::set_akkt_tolerance` and the multiplier copy in
//! its status); the inner PANOC works out of one `PANOCCache` built in [`OpenSolver::new`].
//! Outer iteration `nu` (OpEn's ALM/PM scheme, Sathya et al. 2021, Alg. 2):
//! 1. PANOC on `psi(u) = J(u) + (c/2) sum max(0, w g + y/c)^2`, to tolerance `eps_nu`;
//! 2. ALM: `y <- max(0, y + c w g)`; penalty method: `y = 0` always;
//! 3. stop when the largest violation (and for ALM the largest multiplier change `|dy|/(c w)`)
//!    is at most `delta` and `eps_nu = eps`; otherwise grow `c` unless the infeasibility fell
//!    by the sufficient-decrease factor, and shrink `eps_nu`.
//!
//! Two preconditioners, both settings (neither changes the solution):
//! * `constraint_scaling`: each constraint row is scaled to unit gradient norm (`w_i`);
//! * `preconditioning`: PANOC runs in the variables `w` of [`Preconditioner`] (`u = u_bar +
//!   L^{-T} w`, unit cost Hessian at hover). The input box is then no longer a box in `w`, so
//!   it joins the penalty/ALM terms (two rows per input) and the answer is projected onto
//!   the box at the end. Off, PANOC projects onto the box itself (the paper's form).

use std::cell::RefCell;
use std::time::{Duration, Instant};

use optimization_engine::constraints::{NoConstraints, Rectangle};
use optimization_engine::core::ExitStatus;
use optimization_engine::panoc::{PANOCCache, PANOCOptimizer};
use optimization_engine::{Problem, SolverError as OpenError};

use super::open_problem::{Params, Problems};
use super::open_settings::{OpenMethod, OpenSettings};
use super::precondition::{hover_params, Preconditioner};
use super::{SolveReport, SolveStatus, Solver, SolverError};
use crate::model::ModelSettings;
use crate::ocp::planes::{PlanesOcp, PlanesParams, K_MAX};
use crate::ocp::{project_to_box, Ocp, OcpParams, OcpSettings};

/// What the cost closures need, behind one `RefCell` (OpEn takes `Fn` closures).
struct Workspace {
    prob: Problems,
    /// `u` of the current `w` (preconditioned mode).
    u: Vec<f64>,
    /// Gradient in `u` before the change of variables.
    grad_u: Vec<f64>,
}

/// The input box as penalty rows: bounds, row scales and multipliers.
struct BoxRows {
    lower: Vec<f64>,
    upper: Vec<f64>,
    scale: Vec<f64>,
    y_lower: Vec<f64>,
    y_upper: Vec<f64>,
}

impl BoxRows {
    /// `(c/2) sum max(0, s (u - hi) + y/c)^2 + max(0, s (lo - u) + y/c)^2`, gradient added.
    fn penalty(&self, u: &[f64], c: f64, alm: bool, grad: Option<&mut [f64]>) -> f64 {
        let mut value = 0.0;
        let mut grad = grad;
        for i in 0..u.len() {
            let s = self.scale[i];
            let (yh, yl) = if alm {
                (self.y_upper[i], self.y_lower[i])
            } else {
                (0.0, 0.0)
            };
            let rh = (s * (u[i] - self.upper[i]) + yh / c).max(0.0);
            let rl = (s * (self.lower[i] - u[i]) + yl / c).max(0.0);
            value += 0.5 * c * (rh * rh + rl * rl);
            if let Some(g) = grad.as_deref_mut() {
                g[i] += c * s * (rh - rl);
            }
        }
        value
    }
}

/// OpEn PANOC inside a penalty or augmented Lagrangian method. Workspace built once.
pub struct OpenSolver {
    method: OpenMethod,
    settings: OpenSettings,
    ws: RefCell<Workspace>,
    precond: Option<Preconditioner>,
    panoc: PANOCCache,
    bounds: BoxRows,
    /// ALM multipliers `y` of the collision rows (5N, or K N of a K-plane solve; sized for
    /// `K_MAX`), zero for the penalty method.
    multipliers: Vec<f64>,
    /// Constraint values `g` of the current iterate (the first 5N or K N).
    g: Vec<f64>,
    /// PANOC's decision vector (`w`, or `u` without preconditioning).
    z: Vec<f64>,
    /// `z` after the last inner solve that succeeded.
    z_good: Vec<f64>,
    /// The entry guess, kept to fall back on.
    u_entry: Vec<f64>,
    /// Constraint scales of the ALM/penalty rows, and ones for the soft problem.
    scale_rows: Vec<f64>,
    ones: Vec<f64>,
    /// This solve is the soft problem (the start is inside the safety distance).
    soft_mode: bool,
}

impl OpenSolver {
    /// Builds the solver and its workspace for the OCP of `model` and `ocp_settings`, with
    /// the outer `method` and the `[solver.open]` settings `s` (all assumed validated).
    pub fn new(
        model: &ModelSettings,
        ocp_settings: &OcpSettings,
        method: OpenMethod,
        s: &OpenSettings,
    ) -> Self {
        let mut ocp = Ocp::new(model, ocp_settings);
        let n = ocp_settings.n_decision();
        let m = ocp_settings.n_constraints();
        let mut lower = Vec::with_capacity(n);
        let mut upper = Vec::with_capacity(n);
        for _ in 0..ocp_settings.horizon {
            lower.extend_from_slice(&ocp_settings.input_min());
            upper.extend_from_slice(&ocp_settings.input_max());
        }
        let precond = s.preconditioning.then(|| Preconditioner::at_hover(&mut ocp));
        let box_scale = match &precond {
            Some(pc) => pc
                .input_gradient_norms()
                .iter()
                .map(|v| (1.0 / v).min(s.constraint_scale_max))
                .collect(),
            None => vec![1.0; n],
        };
        if s.constraint_scaling {
            let p = hover_params(&ocp);
            let mut u = vec![0.0; n];
            ocp.hover_guess(&mut u);
            let jac = ocp.constraint_jacobian(&p, &u);
            let mut row = vec![0.0; n];
            let scale: Vec<f64> = (0..m)
                .map(|i| {
                    row.copy_from_slice(&jac[i * n..(i + 1) * n]);
                    if let Some(pc) = &precond {
                        pc.gradient_to_w(&mut row);
                    }
                    let norm = row.iter().map(|v| v * v).sum::<f64>().sqrt();
                    (1.0 / norm.max(1e-300)).min(s.constraint_scale_max)
                })
                .collect();
            ocp.set_constraint_scale(&scale);
        }
        let scale_rows = ocp.constraint_scale().to_vec();
        let m = m.max(K_MAX * ocp_settings.horizon);
        let planes = PlanesOcp::new(model, ocp_settings);
        OpenSolver {
            method,
            settings: s.clone(),
            ws: RefCell::new(Workspace {
                prob: Problems { ocp, planes },
                u: vec![0.0; n],
                grad_u: vec![0.0; n],
            }),
            precond,
            panoc: PANOCCache::new(n, s.tolerance, s.lbfgs_memory),
            bounds: BoxRows {
                lower,
                upper,
                scale: box_scale,
                y_lower: vec![0.0; n],
                y_upper: vec![0.0; n],
            },
            multipliers: vec![0.0; m],
            g: vec![0.0; m],
            z: vec![0.0; n],
            z_good: vec![0.0; n],
            u_entry: vec![0.0; n],
            scale_rows,
            ones: vec![1.0; m],
            soft_mode: false,
        }
    }

    fn is_alm(&self) -> bool {
        self.method == OpenMethod::Alm && !self.soft_mode
    }

    /// One PANOC solve of the inner problem at penalty `c`, over `self.z`.
    fn inner_solve(
        &mut self,
        p: Params,
        penalty: f64,
        tolerance: f64,
        time_left: Option<Duration>,
    ) -> Result<(ExitStatus, usize), OpenError> {
        let alm = self.is_alm();
        let ws = &self.ws;
        let y = if alm { Some(&self.multipliers[..]) } else { None };
        let max_iter = self.settings.max_inner_iterations;
        self.panoc.reset();
        let status = match &self.precond {
            Some(pc) => {
                let bounds = &self.bounds;
                let cost = |w: &[f64], c: &mut f64| -> Result<(), OpenError> {
                    let mut guard = ws.borrow_mut();
                    let Workspace { prob, u, .. } = &mut *guard;
                    pc.to_u(w, u);
                    *c = prob.augmented_cost(p, u, penalty, y) + bounds.penalty(u, penalty, alm, None);
                    Ok(())
                };
                let grad = |w: &[f64], g: &mut [f64]| -> Result<(), OpenError> {
                    let mut guard = ws.borrow_mut();
                    let Workspace { prob, u, grad_u } = &mut *guard;
                    pc.to_u(w, u);
                    prob.augmented_cost_grad(p, u, penalty, y, grad_u);
                    bounds.penalty(u, penalty, alm, Some(grad_u));
                    g.copy_from_slice(grad_u);
                    pc.gradient_to_w(g);
                    Ok(())
                };
                let free = NoConstraints::new();
                let problem = Problem::new(&free, grad, cost);
                run_panoc(
                    problem,
                    &mut self.panoc,
                    &mut self.z,
                    tolerance,
                    max_iter,
                    time_left,
                )?
            }
            None => {
                let cost = |u: &[f64], c: &mut f64| -> Result<(), OpenError> {
                    *c = ws.borrow_mut().prob.augmented_cost(p, u, penalty, y);
                    Ok(())
                };
                let grad = |u: &[f64], g: &mut [f64]| -> Result<(), OpenError> {
                    ws.borrow_mut().prob.augmented_cost_grad(p, u, penalty, y, g);
                    Ok(())
                };
                let rect = Rectangle::new(Some(&self.bounds.lower), Some(&self.bounds.upper));
                let problem = Problem::new(&rect, grad, cost);
                run_panoc(
                    problem,
                    &mut self.panoc,
                    &mut self.z,
                    tolerance,
                    max_iter,
                    time_left,
                )?
            }
        };
        Ok(status)
    }

    /// Writes the `u` of the current `z` into `u`.
    fn current_u(&self, u: &mut [f64]) {
        match &self.precond {
            Some(pc) => pc.to_u(&self.z, u),
            None => u.copy_from_slice(&self.z),
        }
    }

    /// Updates the ALM multipliers (`y <- max(0, y + c w g)`) and returns the outer loop's
    /// infeasibility: the largest violation `max(0, g)` [m] (and of the box, where it is a
    /// penalty row), and for ALM also the largest multiplier change `|y+ - y| / (c w)`.
    #[allow(clippy::needless_range_loop)] // u, bounds and multipliers share the index
    fn update_multipliers(&mut self, p: Params, u: &[f64], penalty: f64) -> f64 {
        let alm = self.is_alm();
        let mut ws = self.ws.borrow_mut();
        let m = ws.prob.constraints(p, u, &mut self.g);
        let mut infeasibility = self.g[..m].iter().fold(0.0f64, |m, g| m.max(*g));
        if alm {
            let scale = match p {
                Params::Axes(_) => ws.prob.ocp.constraint_scale(),
                Params::Planes(_) => &self.ones[..m],
            };
            for ((y, g), w) in self.multipliers[..m]
                .iter_mut()
                .zip(self.g[..m].iter())
                .zip(scale)
            {
                let y_next = (*y + penalty * w * g).max(0.0);
                infeasibility = infeasibility.max((y_next - *y).abs() / (penalty * w));
                *y = y_next;
            }
        }
        if self.precond.is_some() {
            let b = &mut self.bounds;
            for i in 0..u.len() {
                let (over, under) = (u[i] - b.upper[i], b.lower[i] - u[i]);
                infeasibility = infeasibility.max(over).max(under);
                if alm {
                    let s = b.scale[i];
                    let yh = (b.y_upper[i] + penalty * s * over).max(0.0);
                    let yl = (b.y_lower[i] + penalty * s * under).max(0.0);
                    infeasibility = infeasibility
                        .max((yh - b.y_upper[i]).abs() / (penalty * s))
                        .max((yl - b.y_lower[i]).abs() / (penalty * s));
                    b.y_upper[i] = yh;
                    b.y_lower[i] = yl;
                }
            }
        }
        infeasibility
    }
}

/// Runs PANOC from `z` and returns its exit status and iteration count.
fn run_panoc<G, C, S>(
    problem: Problem<'_, G, S, C>,
    cache: &mut PANOCCache,
    z: &mut [f64],
    tolerance: f64,
    max_iter: usize,
    time_left: Option<Duration>,
) -> Result<(ExitStatus, usize), OpenError>
where
    G: Fn(&[f64], &mut [f64]) -> Result<(), OpenError>,
    C: Fn(&[f64], &mut f64) -> Result<(), OpenError>,
    S: optimization_engine::constraints::Constraint,
{
    let mut optimizer = PANOCOptimizer::new(problem, cache)
        .with_tolerance(tolerance)
        .with_max_iter(max_iter);
    if let Some(t) = time_left {
        optimizer = optimizer.with_max_duration(t);
    }
    let status = optimizer.solve(z)?;
    Ok((status.exit_status(), status.iterations()))
}

impl Solver for OpenSolver {
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        self.solve_params(Params::Axes(p), p.first_non_finite(), u)
    }

    fn solve_planes(&mut self, p: &PlanesParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        self.solve_params(Params::Planes(p), p.first_invalid(), u)
    }

    fn name(&self) -> &'static str {
        self.method.backend().as_str()
    }
}

impl OpenSolver {
    /// The solve of [`Solver::solve`] and [`Solver::solve_planes`]; `invalid` names a bad
    /// parameter.
    fn solve_params(
        &mut self,
        p: Params,
        invalid: Option<String>,
        u: &mut [f64],
    ) -> Result<SolveReport, SolverError> {
        let started = Instant::now();
        let backend = self.name();
        let n = self.z.len();
        if u.len() != n {
            return Err(SolverError::WrongDimension {
                got: u.len(),
                expected: n,
            });
        }
        if let Some(field) = invalid {
            self.ws.borrow().prob.ocp.hover_guess(u);
            return Err(SolverError::NonFiniteParameter(field));
        }
        if u.iter().any(|v| !v.is_finite()) {
            self.ws.borrow().prob.ocp.hover_guess(u);
        }
        project_to_box(&self.ws.borrow().prob.ocp.settings, u);
        self.u_entry.copy_from_slice(u);
        match &self.precond {
            Some(pc) => pc.to_w(u, &mut self.z),
            None => self.z.copy_from_slice(u),
        }
        self.multipliers.fill(0.0);
        // A start already inside d_s has no feasible point: solve the anchors' soft problem
        // J + (rho/2) sum max(0, g)^2 (unscaled rows, fixed rho) for the least-violating answer.
        self.soft_mode = p.starts_inside();
        let rows = if self.soft_mode {
            &self.ones
        } else {
            &self.scale_rows
        };
        self.ws.borrow_mut().prob.ocp.set_constraint_scale(rows);
        self.bounds.y_lower.fill(0.0);
        self.bounds.y_upper.fill(0.0);

        let s = self.settings.clone();
        let budget = (s.max_time_us > 0).then(|| Duration::from_micros(s.max_time_us));
        let mut penalty = if self.soft_mode {
            s.soft_penalty
        } else {
            s.initial_penalty
        };
        let mut tolerance = s.initial_tolerance.max(s.tolerance);
        let mut infeasibility_prev = f64::INFINITY;
        let mut status = SolveStatus::NotConverged;
        let (mut inner_total, mut outer) = (0usize, 0usize);
        let mut failure = None;
        while outer < s.max_outer_iterations {
            let time_left = match budget.map(|b| b.checked_sub(started.elapsed())) {
                Some(None) => {
                    status = SolveStatus::OutOfTime;
                    break;
                }
                Some(t) => t,
                None => None,
            };
            outer += 1;
            let (exit, iters) = match self.inner_solve(p, penalty, tolerance, time_left) {
                Ok(r) => r,
                Err(_) if outer > 1 => {
                    // A late inner solve failed (OpEn can hit a non-finite line search at a
                    // large penalty): keep the last good iterate, report not converged.
                    self.z.copy_from_slice(&self.z_good);
                    self.current_u(u);
                    break;
                }
                Err(e) => {
                    failure = Some(format!(
                        "{e:?} in outer iteration {outer} (penalty {penalty:.3e})"
                    ));
                    break;
                }
            };
            self.z_good.copy_from_slice(&self.z);
            inner_total += iters;
            self.current_u(u);
            let infeasibility = self.update_multipliers(p, u, penalty);
            if exit == ExitStatus::NotConvergedOutOfTime {
                status = SolveStatus::OutOfTime;
                break;
            }
            if self.soft_mode {
                if exit == ExitStatus::Converged && tolerance <= s.tolerance {
                    status = SolveStatus::Converged;
                    break;
                }
                tolerance = s.tolerance;
                continue;
            }
            if infeasibility <= s.tolerance_constraint_m
                && tolerance <= s.tolerance
                && exit == ExitStatus::Converged
            {
                status = SolveStatus::Converged;
                break;
            }
            if infeasibility > s.tolerance_constraint_m
                && infeasibility > s.sufficient_decrease_coefficient * infeasibility_prev
            {
                penalty *= s.penalty_update_factor;
            }
            infeasibility_prev = infeasibility;
            // Shrink the inner tolerance (OpEn's schedule); once the constraints hold, go
            // straight to the final one: the remaining work is optimality alone.
            tolerance = if infeasibility <= s.tolerance_constraint_m {
                s.tolerance
            } else {
                (tolerance * s.tolerance_update_factor).max(s.tolerance)
            };
        }
        if failure.is_some() || u.iter().any(|v| !v.is_finite()) {
            u.copy_from_slice(&self.u_entry);
        }
        let mut ws = self.ws.borrow_mut();
        project_to_box(&ws.prob.ocp.settings, u);
        let (cost, max_violation_m) = ws.prob.cost_and_violation(p, u);
        if let Some(reason) = failure {
            return Err(SolverError::Backend { backend, reason });
        }
        // The soft problem's answer is the least-violating one: infeasible if it violates.
        if self.soft_mode && max_violation_m > s.tolerance_constraint_m {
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::NU;
    use crate::Settings;

    fn solver(settings: &Settings, method: OpenMethod) -> OpenSolver {
        OpenSolver::new(&settings.model, &settings.ocp, method, &settings.solver.open)
    }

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
        let mut solver = solver(&settings, OpenMethod::Penalty);
        let mut p = params();
        p.x0[3] = f64::NAN;
        let mut u = vec![0.0; settings.ocp.n_decision()];
        let err = solver.solve(&p, &mut u).unwrap_err();
        assert!(err.to_string().contains("x0[3]"), "{err}");
        assert!(u.iter().all(|v| v.is_finite()));
        assert_eq!(u[2], settings.model.gravity_mps2);
    }

    #[test]
    fn wall_ahead_is_respected_by_every_variant() {
        for method in [OpenMethod::Penalty, OpenMethod::Alm] {
            for preconditioning in [false, true] {
                let mut settings = Settings::default();
                settings.solver.open.preconditioning = preconditioning;
                let mut solver = solver(&settings, method);
                let mut u = vec![0.0; settings.ocp.n_decision()];
                for uj in u.chunks_exact_mut(NU) {
                    uj[2] = 9.8;
                }
                let report = solver.solve(&params(), &mut u).unwrap();
                let tag = format!("{method:?} preconditioning={preconditioning}: {report:?}");
                assert_eq!(report.status, SolveStatus::Converged, "{tag}");
                assert!(report.max_violation_m <= 1e-5, "{tag}");
            }
        }
    }
}
