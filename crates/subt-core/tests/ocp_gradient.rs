//! The adjoint gradient of the OCP against central finite differences, and the cost and
//! violation against the anchors' IPOPT/CasADi values.

use subt_core::model::NU;
use subt_core::ocp::{project_to_box, shift_warm_start, Ocp, OcpParams};
use subt_core::rng::SplitMix64;
use subt_core::testing::{
    anchor_instances, anchor_reference, central_difference_check, random_inputs, random_params, ParamRanges,
};
use subt_core::Settings;

/// A random point with close walls (many constraints active) and random inputs.
fn random_point(rng: &mut SplitMix64, n: usize) -> (OcpParams, Vec<f64>) {
    let p = random_params(rng, &ParamRanges::CLOSE_WALLS);
    let mut u = vec![0.0; n];
    random_inputs(rng, &mut u, [2.0, 18.0]);
    (p, u)
}

/// The adjoint gradient of `psi` at `u` against central differences; returns the worst
/// error relative to its bound (< 1 passes).
fn gradient_error(
    ocp: &mut Ocp,
    p: &OcpParams,
    u: &mut [f64],
    penalty: f64,
    y: Option<&[f64]>,
    what: &str,
) -> f64 {
    let mut grad = vec![0.0; u.len()];
    let value = ocp.augmented_cost_grad(p, u, penalty, y, &mut grad);
    assert!(value.is_finite());
    let (worst, bad) = central_difference_check(u, value, &grad, |u| ocp.augmented_cost(p, u, penalty, y));
    if let Some((k, fd)) = bad {
        panic!(
            "{what}, c = {penalty}, y = {}: d/du[{k}] adjoint {} vs fd {fd}",
            y.is_some(),
            grad[k]
        );
    }
    worst
}

#[test]
fn adjoint_gradient_matches_central_differences_at_random_points() {
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let (n, m) = (s.ocp.n_decision(), s.ocp.n_constraints());
    let mut rng = SplitMix64(0x9E37_79B9_7F4A_7C15);
    let mut g = vec![0.0; m];
    let mut worst = 0.0f64;
    for trial in 0..20 {
        let (p, mut u) = random_point(&mut rng, n);
        ocp.constraints(&p, &u, &mut g);
        let active = g.iter().filter(|v| **v > 0.0).count();
        assert!(active > 0, "trial {trial}: the test wants active constraints");
        let multipliers: Vec<f64> = (0..m).map(|_| rng.uniform_in(0.0, 50.0)).collect();
        for (penalty, y) in [
            (0.0, None),
            (10.0, None),
            (1e3, None),
            (100.0, Some(&multipliers[..])),
        ] {
            let what = format!("trial {trial} ({active} active)");
            worst = worst.max(gradient_error(&mut ocp, &p, &mut u, penalty, y, &what));
        }
    }
    eprintln!("worst gradient error relative to its bound: {worst:.2e}");
}

/// The same for models other than the paper's: attitude gains `K_phi`, `K_theta` other than 1
/// (with 1, `Ts K / tau` and `Ts / K / tau` agree), other time constants and drag.
#[test]
fn adjoint_gradient_holds_for_other_models() {
    let mut rng = SplitMix64(0x5EED_0F0D);
    for trial in 0..6 {
        let mut s = Settings::default();
        s.model.gain_roll = rng.uniform_in(0.6, 1.5);
        s.model.gain_pitch = rng.uniform_in(0.6, 1.5);
        s.model.tau_roll_s = rng.uniform_in(0.1, 0.4);
        s.model.tau_pitch_s = rng.uniform_in(0.1, 0.4);
        s.model.drag_per_s = [0; 3].map(|_| rng.uniform_in(0.05, 0.5));
        let mut ocp = Ocp::new(&s.model, &s.ocp);
        let (p, mut u) = random_point(&mut rng, s.ocp.n_decision());
        let what = format!("model trial {trial} ({:?})", s.model);
        gradient_error(&mut ocp, &p, &mut u, 10.0, None, &what);
    }
}

#[test]
fn cost_and_violation_agree_with_the_ipopt_reference() {
    let reference = anchor_reference();
    let instances = anchor_instances("instances.json");
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let by_id: std::collections::HashMap<&str, &OcpParams> =
        instances.iter().map(|i| (i.id.as_str(), &i.params)).collect();
    let mut checked = 0;
    for r in reference["results"].as_array().unwrap() {
        let p = by_id[r["id"].as_str().unwrap()];
        let u: Vec<f64> = r["u"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let (cost, viol) = ocp.cost_and_violation(p, &u);
        let j_casadi = r["J_casadi"].as_f64().unwrap_or(r["J"].as_f64().unwrap());
        assert!(
            (cost - j_casadi).abs() / j_casadi.abs().max(1.0) < 1e-12,
            "{}: J {cost} vs {j_casadi}",
            r["id"]
        );
        let gmax = r["gmax_casadi"]
            .as_f64()
            .unwrap_or(r["max_viol"].as_f64().unwrap())
            .max(0.0);
        assert!(
            (viol - gmax).abs() < 1e-12,
            "{}: violation {viol} vs {gmax}",
            r["id"]
        );
        checked += 1;
    }
    assert_eq!(checked, 200);
}

#[test]
fn params_round_trip_through_the_anchors_vector_form() {
    let mut rng = SplitMix64(11);
    for _ in 0..20 {
        let p = random_params(&mut rng, &ParamRanges::CLOSE_WALLS);
        let v = p.to_vector();
        assert_eq!(OcpParams::from_vector(&v), p);
        assert_eq!((v[11], v[17]), (p.z_ref_m, p.safety_distance_m));
    }
}

#[test]
fn constraint_jacobian_matches_its_directional_differences() {
    // J v against (g(u + e v) - g(u - e v)) / 2e with a step ten times the Jacobian's own
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let (n, m) = (s.ocp.n_decision(), s.ocp.n_constraints());
    let mut rng = SplitMix64(12);
    let (p, u) = random_point(&mut rng, n);
    let jac = ocp.constraint_jacobian(&p, &u);
    assert_eq!(jac.len(), m * n);
    let v: Vec<f64> = (0..n).map(|_| rng.uniform_in(-1.0, 1.0)).collect();
    let e = 1e-5;
    let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
    let up: Vec<f64> = u.iter().zip(&v).map(|(a, b)| a + e * b).collect();
    let um: Vec<f64> = u.iter().zip(&v).map(|(a, b)| a - e * b).collect();
    ocp.constraints(&p, &up, &mut gp);
    ocp.constraints(&p, &um, &mut gm);
    let mut moved = 0;
    for i in 0..m {
        let jv: f64 = (0..n).map(|k| jac[i * n + k] * v[k]).sum();
        let fd = (gp[i] - gm[i]) / (2.0 * e);
        assert!(
            (jv - fd).abs() <= 1e-5 * (1.0 + fd.abs()),
            "row {i}: J v {jv}, differences {fd}"
        );
        moved += usize::from(fd.abs() > 1e-3);
    }
    assert!(
        moved > m / 4,
        "only {moved} of {m} rows move: the test would prove little"
    );
}

#[test]
fn constraint_scales_take_only_finite_positive_values() {
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    assert!(ocp.constraint_scale().iter().all(|w| *w == 1.0));
    ocp.set_constraint_scale(&[2.0, f64::NAN, -1.0, 0.0, f64::INFINITY, 0.5]);
    assert_eq!(&ocp.constraint_scale()[..7], &[2.0, 1.0, 1.0, 1.0, 1.0, 0.5, 1.0]);
}

#[test]
fn a_rollout_keeps_its_states_from_x0_over_the_horizon() {
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    assert_eq!(ocp.horizon(), s.ocp.horizon);
    let mut rng = SplitMix64(13);
    let (p, u) = random_point(&mut rng, s.ocp.n_decision());
    ocp.rollout(&p, &u);
    let xs = ocp.states();
    assert_eq!(xs.len(), s.ocp.horizon + 1);
    assert_eq!(xs[0], p.x0);
    // the inputs move the state: not a copy of x0
    assert!(xs[s.ocp.horizon]
        .iter()
        .zip(&p.x0)
        .any(|(a, b)| (a - b).abs() > 1e-3));
}

/// The warm start moves every stage one earlier and repeats the last; a one-stage plan (a
/// horizon of 1 is valid) and an empty one are left as they are.
#[test]
fn the_warm_start_shift_moves_stages_earlier_and_keeps_short_plans() {
    let mut u: Vec<f64> = (0..4 * NU).map(|k| k as f64).collect();
    shift_warm_start(&mut u);
    let want: Vec<f64> = (NU..4 * NU).chain(3 * NU..4 * NU).map(|k| k as f64).collect();
    assert_eq!(u, want);
    let mut one = vec![1.0, 2.0, 3.0];
    shift_warm_start(&mut one);
    assert_eq!(one, [1.0, 2.0, 3.0]);
    shift_warm_start(&mut []);
}

/// A warm start is projected onto the input box stage by stage: inside it unchanged, outside
/// it onto the nearest bound.
#[test]
fn warm_starts_are_projected_onto_the_input_box() {
    let s = Settings::default().ocp;
    let (lo, hi) = (s.input_min(), s.input_max());
    let inside: Vec<f64> = (0..NU).map(|i| 0.5 * (lo[i] + hi[i])).collect();
    let mut u: Vec<f64> = (0..NU)
        .map(|i| lo[i] - 1.0)
        .chain(inside.iter().copied())
        .chain((0..NU).map(|i| hi[i] + 2.0))
        .collect();
    project_to_box(&s, &mut u);
    let want: Vec<f64> = lo.iter().chain(&inside).chain(hi.iter()).copied().collect();
    assert_eq!(u, want);
}
