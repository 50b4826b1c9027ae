//! The `sqp` backend's driver: the interior-point loop (evaluate, convergence and acceptable
//! tests, factor, Mehrotra predictor and corrector, fraction-to-the-boundary step) and the
//! solve around it: the hard problem first (within its iteration budget), the anchors' soft
//! problem when the start is inside `d_s` or the hard problem fails ([`RowMode`]), then the
//! box clamp, the answer's cost and violation and the status.

use std::time::Instant;

use super::linearize::{Residuals, Rollout};
use super::newton::{HessianKind, StepLengths, Sweep};
use super::workspace::{ColdStart, RowAxes, RowMode, SqpSolver};
use crate::model::NU;
use crate::ocp::planes::PlanesParams;
use crate::ocp::{project_to_box, OcpParams};
use crate::solver::{SolveReport, SolveStatus, Solver, SolverError};

/// How one run of the interior-point loop ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RunEnd {
    Converged,
    /// Hard mode only: an iterate at the acceptable level, past `acceptable_after_iterations`.
    Acceptable,
    /// Hard mode with an `iteration_budget`: the budget spent; `u` is the last iterate, which
    /// violates no row by more than `acceptable_factor * tolerance_constraint_m`.
    Budget,
    MaxIterations,
    OutOfTime,
    /// Hard mode only: the collision multipliers grew beyond the soft penalty.
    Diverged,
    Failed,
}

impl SqpSolver {
    /// One run of the interior-point loop from the current `u` and `cur` (inlined into each
    /// compilation of [`SqpSolver::solve_rows`]).
    #[inline(always)]
    fn run(
        &mut self,
        p: &PlanesParams,
        u: &mut [f64],
        started: Instant,
        iters: &mut usize,
        limit: usize,
        realtime: bool,
    ) -> RunEnd {
        let first = *iters;
        let st = self.settings.clone();
        let n = self.n;
        let tau = st.fraction_to_boundary;
        let soft = self.irho[0] > 0.0;
        let nrow = self.nrow();
        self.best_merit = f64::INFINITY;
        loop {
            // the first evaluation of a run follows the caller's rollout
            let rollout = if *iters == first {
                Rollout::Done
            } else {
                Rollout::Fused
            };
            let Residuals {
                stationarity: gmax,
                cost,
                complementarity: mu,
                primal: rp,
            } = self.evaluate(p, u, rollout);
            let scale = cost.abs().max(1.0);
            if !(gmax.is_finite() && mu.is_finite() && rp.is_finite()) {
                return RunEnd::Failed;
            }
            let merit = cost + 0.5 * st.soft_penalty * self.violation_sq;
            if soft && merit < self.best_merit {
                self.best_merit = merit;
                self.best_u.copy_from_slice(u);
            }
            // a soft run that stops early returns its best iterate (by the soft objective)
            let stop = |this: &mut Self, u: &mut [f64], end: RunEnd| {
                if soft && merit > this.best_merit {
                    u.copy_from_slice(&this.best_u);
                }
                end
            };
            // the convergence test at level 1, the acceptable one at `acceptable_factor`
            let within = |level: f64| {
                gmax <= level * st.tolerance_stationarity * scale / n as f64
                    && rp <= level * st.tolerance_constraint_m
                    && mu <= level * st.tolerance_complementarity * scale
            };
            if within(1.0) {
                return RunEnd::Converged;
            }
            let done = *iters - first;
            let bounded = realtime && !soft;
            if bounded
                && st.acceptable_after_iterations > 0
                && done >= st.acceptable_after_iterations
                && self.last_eval.max_violation_m <= st.tolerance_constraint_m
                && within(st.acceptable_factor)
            {
                return RunEnd::Acceptable;
            }
            // the budget spent on a (nearly) feasible iterate: it is the answer; an infeasible
            // one goes on (the hard problem may have no feasible point: the soft re-solve)
            if bounded
                && st.iteration_budget > 0
                && done >= st.iteration_budget
                && self.last_eval.max_violation_m <= st.acceptable_factor * st.tolerance_constraint_m
            {
                return RunEnd::Budget;
            }
            if done >= limit {
                return stop(self, u, RunEnd::MaxIterations);
            }
            if self.irho[0] == 0.0 && self.zmax > st.soft_penalty {
                // hard multipliers beyond rho (per metre of violation): no feasible point
                // in sight, the soft problem takes over
                return RunEnd::Diverged;
            }
            if st.max_time_us > 0 && started.elapsed().as_micros() as u64 >= st.max_time_us {
                return stop(self, u, RunEnd::OutOfTime);
            }
            *iters += 1;
            let hessian = if st.exact_hessian {
                HessianKind::Exact
            } else {
                HessianKind::GaussNewton
            };
            // the exact Hessian, else Gauss-Newton (one call of the inlined factorization)
            let mut kind = hessian;
            while !self.factor(kind) {
                if kind == HessianKind::GaussNewton {
                    return RunEnd::Failed;
                }
                kind = HessianKind::GaussNewton;
            }
            // predictor
            self.backward(0.0, Sweep::Predictor);
            let affine = self.forward(Sweep::Predictor, 1.0);
            let mu_aff = self.affine_complementarity(affine);
            let sigma = (mu_aff / mu).powi(3).min(1.0);
            // corrector
            self.backward(sigma * mu, Sweep::Corrector);
            // fraction to the boundary max(tau, 1 - mu) (as IPOPT): a fixed tau would cap the
            // complementarity reduction at (1 - tau) per iteration
            let tau_k = tau.max(1.0 - mu);
            let StepLengths { primal: ap, dual: ad } = self.forward(Sweep::Corrector, tau_k);
            for j in 0..n {
                for i in 0..NU {
                    u[NU * j + i] += ap * self.du[j][i];
                }
                let (w, c) = (&self.work[j], &mut self.cur[j]);
                for r in 0..nrow {
                    c.t[r] += ap * w.dt[r];
                    c.z[r] += ad * w.dz[r];
                }
            }
        }
    }
}

impl SqpSolver {
    /// Solves the K-plane OCP of `docs/ocp_planes.md` (`ocp::planes`) with the same method;
    /// the paper's problem is the case of [`PlanesParams::from_axes`] ([`Solver::solve`]).
    pub fn solve_planes(&mut self, p: &PlanesParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let started = Instant::now();
        let invalid = p.first_invalid();
        self.solve_rows(p, u, invalid, started)
    }

    /// The solve of [`Solver::solve`] and [`SqpSolver::solve_planes`]; `invalid` names a bad
    /// parameter.
    ///
    /// On an x86-64 CPU with AVX2 (detected at run time) the same code is compiled for it
    /// (4 lanes instead of 2, bit-manipulation instructions; no FMA, so every result has the
    /// same bits: a test compares the two): about 20 % fewer instructions per solve.
    fn solve_rows(
        &mut self,
        p: &PlanesParams,
        u: &mut [f64],
        invalid: Option<String>,
        started: Instant,
    ) -> Result<SolveReport, SolverError> {
        #[cfg(target_arch = "x86_64")]
        if crate::cpu::has_avx2_set() {
            // SAFETY: the CPU has every feature the function is compiled for (`has_avx2_set`).
            return unsafe { self.solve_rows_avx2(p, u, invalid, started) };
        }
        self.solve_rows_portable(p, u, invalid, started)
    }

    /// [`SqpSolver::solve_rows`] compiled for AVX2 (and BMI1/2, LZCNT, POPCNT; not FMA).
    ///
    /// # Safety
    /// The CPU must have those features.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt")]
    unsafe fn solve_rows_avx2(
        &mut self,
        p: &PlanesParams,
        u: &mut [f64],
        invalid: Option<String>,
        started: Instant,
    ) -> Result<SolveReport, SolverError> {
        self.solve_rows_portable(p, u, invalid, started)
    }

    /// The body of [`SqpSolver::solve_rows`], inlined into each of its compilations (with the
    /// hot callees: the loop, evaluation, factorization and sweeps).
    #[inline(always)]
    fn solve_rows_portable(
        &mut self,
        p: &PlanesParams,
        u: &mut [f64],
        invalid: Option<String>,
        started: Instant,
    ) -> Result<SolveReport, SolverError> {
        let nd = NU * self.n;
        if u.len() != nd {
            return Err(SolverError::WrongDimension {
                got: u.len(),
                expected: nd,
            });
        }
        if let Some(field) = invalid {
            self.ocp.hover_guess(u);
            self.have_prev = false;
            return Err(SolverError::NonFiniteParameter(field));
        }
        self.rows = p.rows;
        self.axes = if self.general_rows_only {
            None
        } else {
            RowAxes::of(&p.rows)
        };
        if u.iter().any(|v| !v.is_finite()) {
            self.ocp.hover_guess(u);
        }
        project_to_box(&self.ocp_settings, u);
        self.u_entry.copy_from_slice(u);
        self.keep_inside_box(u);
        let mut rows = if Self::starts_inside(p) {
            RowMode::Soft
        } else {
            RowMode::Hard
        };
        self.set_rows(rows);
        self.rollout(p, u);
        // the real-time limits (acceptable level, iteration budget) bound the solves of the
        // loop, which continue the previous answer; any other start (hover, a guess, the
        // anchors' instances) runs to the tolerances
        let continuation = self.continuation();
        let realtime = continuation.is_some();
        self.init_duals(continuation);
        let mut iters = 0;
        let hard_limit = match rows {
            RowMode::Soft => self.settings.max_iterations,
            RowMode::Hard => self.settings.max_iterations / 2,
        };
        // one call of the (inlined) loop for both runs: one copy of its code
        let mut limit = hard_limit.max(1);
        let mut end = loop {
            let end = self.run(p, u, started, &mut iters, limit, realtime);
            if rows == RowMode::Hard
                && matches!(end, RunEnd::MaxIterations | RunEnd::Diverged | RunEnd::Failed)
            {
                // the hard problem was not solved (it may have no feasible point although the
                // start is outside d_s): the soft problem, cold from the entry guess
                rows = RowMode::Soft;
                self.set_rows(rows);
                u.copy_from_slice(&self.u_entry);
                self.keep_inside_box(u);
                self.rollout(p, u);
                self.init_cold(ColdStart::FromHover);
                limit = self.settings.max_iterations.saturating_sub(iters);
                continue;
            }
            break end;
        };
        if end == RunEnd::Failed {
            u.copy_from_slice(&self.u_entry);
        }
        // the box rows hold `u` inside the box up to their primal residual: clamp it away
        let mut clamped = false;
        for j in 0..self.n {
            for i in 0..NU {
                let v = u[NU * j + i].clamp(self.lo[i], self.hi[i]);
                clamped |= v != u[NU * j + i];
                u[NU * j + i] = v;
            }
        }
        // a converged run ends with the evaluation of the returned u (the same Euler rollout
        // and constraint formula as `Ocp`); otherwise evaluate it
        let (cost, max_violation_m) = if matches!(end, RunEnd::Converged | RunEnd::Acceptable) && !clamped {
            (self.last_eval.cost, self.last_eval.max_violation_m)
        } else {
            self.planes_ocp.cost_and_violation(p, u)
        };
        if !(cost.is_finite() && max_violation_m.is_finite()) {
            u.copy_from_slice(&self.u_entry);
            end = RunEnd::Failed;
        }
        if end == RunEnd::Failed {
            self.have_prev = false;
            return Err(SolverError::Backend {
                backend: "sqp",
                reason: format!("non-finite or indefinite Newton system after {iters} iterations"),
            });
        }
        self.prev.copy_from_slice(&self.cur);
        self.prev_u.copy_from_slice(u);
        self.have_prev = true;
        self.prev_k = self.k();
        let status = match end {
            RunEnd::Converged
                if rows == RowMode::Soft
                    && max_violation_m > self.settings.tolerance_constraint_m.max(1e-6) =>
            {
                SolveStatus::Infeasible
            }
            RunEnd::Converged => SolveStatus::Converged,
            RunEnd::Acceptable => SolveStatus::Acceptable,
            RunEnd::MaxIterations | RunEnd::Diverged | RunEnd::Budget => SolveStatus::NotConverged,
            _ => SolveStatus::OutOfTime,
        };
        Ok(SolveReport {
            status,
            cost,
            max_violation_m,
            iterations: iters,
            outer_iterations: iters,
            penalty: match rows {
                RowMode::Soft => self.settings.soft_penalty,
                RowMode::Hard => 0.0,
            },
        })
    }
}

impl Solver for SqpSolver {
    fn solve(&mut self, p: &OcpParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        let started = Instant::now();
        let invalid = p.first_non_finite();
        self.solve_rows(&PlanesParams::from_axes(p), u, invalid, started)
    }

    fn solve_planes(&mut self, p: &PlanesParams, u: &mut [f64]) -> Result<SolveReport, SolverError> {
        SqpSolver::solve_planes(self, p, u)
    }

    fn name(&self) -> &'static str {
        "sqp"
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::instances::parse_planes;
    use crate::ocp::shift_warm_start;
    use crate::testing::{anchor_instances, anchors_path};
    use crate::Settings;

    /// Every output bit of one solve: the report's fields and `u`.
    fn bits(rep: &Result<SolveReport, SolverError>, u: &[f64]) -> (String, Vec<u64>) {
        let rep = match rep {
            Ok(r) => format!(
                "{:?} {} {} {:x} {:x} {:x}",
                r.status,
                r.iterations,
                r.outer_iterations,
                r.cost.to_bits(),
                r.max_violation_m.to_bits(),
                r.penalty.to_bits()
            ),
            Err(e) => format!("{e}"),
        };
        (rep, u.iter().map(|v| v.to_bits()).collect())
    }

    #[test]
    fn the_real_time_limits_stop_near_the_converged_answer() {
        // every K-plane instance cold from hover, then warm from its answer shifted one
        // stage, by a solver with the default real-time limits and one without: the cold
        // solves are the same to the bit (the limits bound only continuations); a warm one
        // at the acceptable level is feasible and within 1e-3 of the converged cost, one
        // stopped by the budget violates no row by more than 1e-3 m
        let mut s = Settings::default();
        s.solver.sqp.max_time_us = 0;
        let mut exact_settings = s.solver.sqp.clone();
        exact_settings.iteration_budget = 0;
        exact_settings.acceptable_after_iterations = 0;
        let st = &s.solver.sqp;
        let text = std::fs::read_to_string(anchors_path("../anchors_planes/instances.json"))
            .expect("the K-plane instances");
        let problems = parse_planes(&text).expect("valid instances");
        let mut limited = SqpSolver::new(&s.model, &s.ocp, st);
        let mut exact = SqpSolver::new(&s.model, &s.ocp, &exact_settings);
        let n = s.ocp.n_decision();
        let (mut ul, mut ue) = (vec![0.0; n], vec![0.0; n]);
        let (mut acceptable, mut budget) = (0, 0);
        for inst in &problems {
            let (id, p) = (&inst.id, &inst.params);
            limited.reset();
            exact.reset();
            limited.ocp.hover_guess(&mut ul);
            ue.copy_from_slice(&ul);
            let rl = limited.solve_planes(p, &mut ul);
            let re = exact.solve_planes(p, &mut ue);
            assert_eq!(bits(&rl, &ul), bits(&re, &ue), "{id} cold");
            shift_warm_start(&mut ul);
            shift_warm_start(&mut ue);
            let rl = limited.solve_planes(p, &mut ul).expect("warm solve");
            let re = exact.solve_planes(p, &mut ue).expect("warm solve");
            match rl.status {
                SolveStatus::Acceptable => {
                    acceptable += 1;
                    assert!(rl.iterations >= st.acceptable_after_iterations, "{id}: {rl:?}");
                    assert!(rl.max_violation_m <= st.tolerance_constraint_m, "{id}: {rl:?}");
                    let gap = (rl.cost - re.cost).abs() / re.cost.abs().max(1.0);
                    assert!(gap <= 1e-3, "{id}: cost gap {gap:.1e} ({rl:?} against {re:?})");
                }
                SolveStatus::NotConverged if rl.penalty == 0.0 => {
                    budget += 1;
                    assert!(rl.iterations >= st.iteration_budget, "{id}: {rl:?}");
                    assert!(rl.max_violation_m <= 1e-3, "{id}: {rl:?}");
                }
                _ => assert_eq!(bits(&Ok(rl), &ul), bits(&Ok(re), &ue), "{id} warm"),
            }
        }
        assert!(
            acceptable + budget > 0,
            "the limits never acted on {} instances",
            problems.len()
        );
        eprintln!(
            "{} instances: {acceptable} acceptable, {budget} at the budget",
            problems.len()
        );
    }

    #[test]
    fn the_dispatched_solve_has_the_bits_of_the_portable_one() {
        // whichever compilation `solve_rows` picks on this CPU (AVX2 or not), every solve is
        // the portable body's to the bit: the anchors (axis rows, also in the general row
        // form) and the K-plane instances, each cold from hover and then warm from its answer
        // shifted one stage (the two solvers see the same sequence)
        let mut s = Settings::default();
        s.solver.sqp.max_time_us = 0; // no wall-clock budget: both runs take every iteration
        let mut problems: Vec<(String, PlanesParams)> = anchor_instances("instances.json")
            .into_iter()
            .step_by(4)
            .map(|i| (i.id, PlanesParams::from_axes(&i.params)))
            .collect();
        let planes_path = anchors_path("../anchors_planes/instances.json");
        let text = std::fs::read_to_string(&planes_path).expect("the K-plane instances");
        problems.extend(
            parse_planes(&text)
                .expect("valid instances")
                .into_iter()
                .step_by(4)
                .map(|i| (i.id, i.params)),
        );
        assert!(problems.len() > 50);
        for general in [false, true] {
            let mut dispatched = SqpSolver::new(&s.model, &s.ocp, &s.solver.sqp);
            let mut portable = SqpSolver::new(&s.model, &s.ocp, &s.solver.sqp);
            dispatched.set_general_rows_only(general);
            portable.set_general_rows_only(general);
            let n = s.ocp.n_decision();
            let (mut ud, mut up) = (vec![0.0; n], vec![0.0; n]);
            for (id, p) in &problems {
                dispatched.reset();
                portable.reset();
                dispatched.ocp.hover_guess(&mut ud);
                up.copy_from_slice(&ud);
                for warm in [false, true] {
                    if warm {
                        shift_warm_start(&mut ud);
                        shift_warm_start(&mut up);
                    }
                    let rd = dispatched.solve_rows(p, &mut ud, None, Instant::now());
                    let rp = portable.solve_rows_portable(p, &mut up, None, Instant::now());
                    assert!(rp.is_ok(), "{id}: {rp:?}");
                    assert_eq!(
                        bits(&rd, &ud),
                        bits(&rp, &up),
                        "{id} (general rows: {general}, warm: {warm})"
                    );
                }
            }
        }
    }
}
