//! Test support shared by this crate's tests and examples and by the other crates' tests:
//! random OCP instances and initial guesses (drawn from [`crate::rng::SplitMix64`]),
//! synthetic scans of a box around the vehicle, and the anchor instances of `data/anchors/`.
//!
//! Hidden from the documentation and not part of the control loop. It is a plain module
//! rather than one behind a cargo feature because an example cannot import a `tests/` module
//! and a feature would have to be named on every `cargo run --example` line; the module is
//! small and has no dependency of its own.

use std::path::PathBuf;

use crate::instances::{parse, Instance};
use crate::model::NX;
use crate::ocp::{shift_warm_start, Ocp, OcpParams};
use crate::perception::LaserScan;
use crate::rng::SplitMix64;
use crate::solver::{SolveStatus, SqpSolver};

/// Ranges [lo, hi) of a random instance's parameters (uniform draws).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRanges {
    /// Altitude x0[0], m.
    pub z_m: [f64; 2],
    /// Each of the velocities x0[1..4], m/s.
    pub velocity_mps: [f64; 2],
    /// Each of roll and pitch x0[4..6], rad.
    pub angle_rad: [f64; 2],
    /// Each of the five distances x0[6..11], m.
    pub distance_m: [f64; 2],
    /// Altitude reference, m.
    pub z_ref_m: [f64; 2],
    /// Forward velocity reference, m/s.
    pub vx_ref_mps: [f64; 2],
    /// Lateral velocity reference, m/s.
    pub vy_ref_mps: [f64; 2],
}

impl ParamRanges {
    /// Around and beyond the anchors' ranges (the `sqp` stress test and example).
    pub const STRESS: ParamRanges = ParamRanges {
        z_m: [0.3, 3.0],
        velocity_mps: [-1.5, 1.5],
        angle_rad: [-0.35, 0.35],
        distance_m: [0.7, 6.0],
        z_ref_m: [0.3, 4.0],
        vx_ref_mps: [-1.5, 1.5],
        vy_ref_mps: [-1.5, 1.5],
    };
    /// Close walls, so that many constraints are active (the gradient check).
    pub const CLOSE_WALLS: ParamRanges = ParamRanges {
        z_m: [0.5, 2.5],
        velocity_mps: [-1.0, 1.0],
        angle_rad: [-0.3, 0.3],
        distance_m: [0.8, 2.0],
        z_ref_m: [0.5, 2.0],
        vx_ref_mps: [-1.5, 1.5],
        vy_ref_mps: [-1.0, 1.0],
    };
}

fn draw(rng: &mut SplitMix64, range: [f64; 2]) -> f64 {
    rng.uniform_in(range[0], range[1])
}

/// A random instance: the state and references from `ranges`, `u_prev` = (roll, pitch in
/// [-0.4, 0.4) rad, thrust in [5, 15) m/s^2), `d_s` = 1 m.
pub fn random_params(rng: &mut SplitMix64, ranges: &ParamRanges) -> OcpParams {
    let mut x0 = [0.0; NX];
    x0[0] = draw(rng, ranges.z_m);
    for v in &mut x0[1..4] {
        *v = draw(rng, ranges.velocity_mps);
    }
    for v in &mut x0[4..6] {
        *v = draw(rng, ranges.angle_rad);
    }
    for v in &mut x0[6..11] {
        *v = draw(rng, ranges.distance_m);
    }
    OcpParams {
        x0,
        z_ref_m: draw(rng, ranges.z_ref_m),
        vx_ref_mps: draw(rng, ranges.vx_ref_mps),
        vy_ref_mps: draw(rng, ranges.vy_ref_mps),
        u_prev: [
            rng.uniform_in(-0.4, 0.4),
            rng.uniform_in(-0.4, 0.4),
            rng.uniform_in(5.0, 15.0),
        ],
        safety_distance_m: 1.0,
    }
}

/// Fills `u` (stage-major roll, pitch, thrust) with random inputs: angles in [-0.4, 0.4)
/// rad, thrust in `thrust_mps2`.
pub fn random_inputs(rng: &mut SplitMix64, u: &mut [f64], thrust_mps2: [f64; 2]) {
    for (i, v) in u.iter_mut().enumerate() {
        *v = if i % 3 == 2 {
            draw(rng, thrust_mps2)
        } else {
            rng.uniform_in(-0.4, 0.4)
        };
    }
}

/// The stress runs' initial guess for their `k`-th solve, in `u`: hover (`k % 3 == 0`),
/// random inputs (`1`, thrust in [0, 19.6) m/s^2) or the previous answer shifted one stage
/// (`2`, keeping the solver's warm start); the solver is reset for the first two.
pub fn stress_guess(k: usize, rng: &mut SplitMix64, ocp: &Ocp, solver: &mut SqpSolver, u: &mut [f64]) {
    match k % 3 {
        0 => ocp.hover_guess(u),
        1 => random_inputs(rng, u, [0.0, 19.6]),
        _ => shift_warm_start(u),
    }
    if k % 3 != 2 {
        solver.reset();
    }
}

/// A 360-beam scan (1 deg apart from -180 deg, 0.1 to 15 m), every beam `inf` (no return).
pub fn scan360() -> LaserScan {
    LaserScan {
        angle_min_rad: -std::f64::consts::PI,
        angle_increment_rad: std::f64::consts::PI / 180.0,
        range_min_m: 0.1,
        range_max_m: 15.0,
        ranges: vec![f64::INFINITY; 360],
    }
}

/// Fills `scan` with the ranges of an axis-aligned box around the vehicle: walls at
/// `d = [x+, x-, y+, y-]` metres (a level vehicle, so the box is its body frame); beams that
/// reach `range_max_m` read `inf`.
pub fn box_scan(d: [f64; 4], scan: &mut LaserScan) {
    for (i, r) in scan.ranges.iter_mut().enumerate() {
        let a = scan.angle_min_rad + i as f64 * scan.angle_increment_rad;
        let (s, c) = a.sin_cos();
        let mut best = f64::INFINITY;
        if c > 1e-9 {
            best = best.min(d[0] / c);
        }
        if c < -1e-9 {
            best = best.min(d[1] / -c);
        }
        if s > 1e-9 {
            best = best.min(d[2] / s);
        }
        if s < -1e-9 {
            best = best.min(d[3] / -s);
        }
        *r = if best < scan.range_max_m {
            best
        } else {
            f64::INFINITY
        };
    }
}

/// The path of `data/anchors/NAME` in this repository.
pub fn anchors_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/anchors")
        .join(name)
}

/// The instances of `data/anchors/NAME` (`instances.json` or `instances_next.json`);
/// panics with the path and the parser's message when it cannot be read.
pub fn anchor_instances(name: &str) -> Vec<Instance> {
    let path = anchors_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The anchors' IPOPT record, `reference.json` (panics naming the file if unreadable).
pub fn anchor_reference() -> serde_json::Value {
    let path = anchors_path("reference.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The README's cold misses of `open-penalty` on the anchors (by the cost gap only; all
/// among the active-constraint instances): the one list `open_anchors.rs` and the CLI's
/// `anchors_open.rs` hold the backend to.
pub const OPEN_PENALTY_KNOWN_MISSES: [&str; 3] = ["111_c_side", "114_c_side", "115_c_side"];

/// The anchors' soft objective `J + (rho/2) sum max(0, g)^2` of `u`, from the crate's own cost
/// and constraints (the soft reference of an infeasible instance; a soft run's merit).
pub fn soft_objective(ocp: &mut Ocp, p: &OcpParams, u: &[f64], rho: f64) -> f64 {
    let mut g = vec![0.0; ocp.settings.n_constraints()];
    ocp.constraints(p, u, &mut g);
    ocp.cost(p, u) + 0.5 * rho * g.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>()
}

/// Checks a solver's answer `u` (with its `status`) to anchor instance `id` against its IPOPT
/// record `r` of `reference.json`, with the crate's own `Ocp::cost_and_violation`; returns a
/// failure description:
/// * feasible: `(J - J*) / max(1, |J*|) <= 1e-4`, violation <= 1e-4 m, and, if
///   `need_converged` (the `sqp` backend's claim; OpEn's PANOC may stop at its iteration limit
///   with an answer this accurate, and the README counts that as ok), status `Converged` or
///   `Acceptable` (a warm solve of the loop stopped at the acceptable level: the same gap);
/// * infeasible: status `Infeasible`, violation within 1e-3 m of the soft reference's and the
///   soft objective (`rho = 1e6`) within 1e-4 relative of it.
pub fn anchor_check(
    ocp: &mut Ocp,
    id: &str,
    p: &OcpParams,
    u: &[f64],
    status: SolveStatus,
    need_converged: bool,
    r: &serde_json::Value,
) -> Option<String> {
    assert!(u.iter().all(|v| v.is_finite()), "{id}: non-finite u");
    let (j, viol) = ocp.cost_and_violation(p, u);
    let j_ref = r["J"].as_f64().unwrap_or(f64::NAN);
    if r["status"].as_str() == Some("optimal") {
        let gap = (j - j_ref) / j_ref.abs().max(1.0);
        if !(gap <= 1e-4
            && viol <= 1e-4
            && (matches!(status, SolveStatus::Converged | SolveStatus::Acceptable) || !need_converged))
        {
            return Some(format!("{id}: {status:?} gap {gap:.2e} viol {viol:.2e}"));
        }
    } else {
        let soft = soft_objective(ocp, p, u, 1e6);
        let soft_ref = r["soft_obj"].as_f64().unwrap_or(f64::NAN);
        let viol_ref = r["max_viol"].as_f64().unwrap_or(f64::NAN);
        let soft_gap = (soft - soft_ref) / soft_ref.abs().max(1.0);
        if !(status == SolveStatus::Infeasible && (viol - viol_ref).abs() <= 1e-3 && soft_gap <= 1e-4) {
            return Some(format!(
                "{id}: {status:?} viol {viol:.4e} (soft ref {viol_ref:.4e}) soft objective gap {soft_gap:.2e}"
            ));
        }
    }
    None
}

/// The adjoint gradient `grad` of `f` at `u` (where `f(u) = value`) against central
/// differences, entry by entry (step `h = 1e-5 max(|u_k|, 1)`; `u` is restored): each error
/// relative to its bound `1e-6 max(|grad_k|, 1) + 100 eps |value| / h` (a wrong gradient term
/// is off by O(|grad|); the quotient's rounding noise is ~ eps |f| / h). Returns the worst
/// of those ratios and the first entry over 1 with its difference quotient, if any.
pub fn central_difference_check(
    u: &mut [f64],
    value: f64,
    grad: &[f64],
    mut f: impl FnMut(&[f64]) -> f64,
) -> (f64, Option<(usize, f64)>) {
    let mut worst = 0.0f64;
    let mut first_bad = None;
    for k in 0..u.len() {
        let h = 1e-5 * u[k].abs().max(1.0);
        let uk = u[k];
        u[k] = uk + h;
        let fp = f(u);
        u[k] = uk - h;
        let fm = f(u);
        u[k] = uk;
        let fd = (fp - fm) / (2.0 * h);
        let noise = 100.0 * f64::EPSILON * value.abs() / h;
        let err = (fd - grad[k]).abs() / (1e-6 * grad[k].abs().max(1.0) + noise);
        worst = worst.max(err);
        if err >= 1.0 && first_bad.is_none() {
            first_bad = Some((k, fd));
        }
    }
    (worst, first_bad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_stay_in_their_ranges_and_anchors_parse() {
        let mut rng = SplitMix64(1);
        let r = ParamRanges::CLOSE_WALLS;
        for _ in 0..100 {
            let p = random_params(&mut rng, &r);
            assert!((r.z_m[0]..r.z_m[1]).contains(&p.x0[0]));
            assert!(p.x0[6..].iter().all(|d| (0.8..2.0).contains(d)));
            assert!((5.0..15.0).contains(&p.u_prev[2]));
        }
        let mut u = vec![0.0; 9];
        random_inputs(&mut rng, &mut u, [2.0, 18.0]);
        assert!((2.0..18.0).contains(&u[5]) && (-0.4..0.4).contains(&u[4]));
        let mut scan = scan360();
        box_scan([4.0, 10.0, 1.5, 2.0], &mut scan);
        assert!((scan.ranges[180] - 4.0).abs() < 1e-12); // straight ahead (0 deg)
        assert!((scan.ranges[270] - 1.5).abs() < 1e-12); // left (+90 deg)
        assert!(scan.ranges[0].is_finite()); // behind: 10 m, within range
        let inst = anchor_instances("instances.json");
        assert_eq!(inst.len(), 200);
        assert!(inst.iter().all(|i| i.category.is_some()));
    }
}
