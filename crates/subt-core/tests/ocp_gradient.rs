//! The adjoint gradient of the OCP against central finite differences, and the cost and
//! violation against the anchors' IPOPT/CasADi values.

use subt_core::ocp::{Ocp, OcpParams};
use subt_core::rng::SplitMix64;
use subt_core::testing::{anchor_instances, anchors_path, random_inputs, random_params, ParamRanges};
use subt_core::Settings;

/// A random point with close walls (many constraints active) and random inputs.
fn random_point(rng: &mut SplitMix64, n: usize) -> (OcpParams, Vec<f64>) {
    let p = random_params(rng, &ParamRanges::CLOSE_WALLS);
    let mut u = vec![0.0; n];
    random_inputs(rng, &mut u, [2.0, 18.0]);
    (p, u)
}

#[test]
fn adjoint_gradient_matches_central_differences_at_random_points() {
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let (n, m) = (s.ocp.n_decision(), s.ocp.n_constraints());
    let mut rng = SplitMix64(0x9E37_79B9_7F4A_7C15);
    let mut grad = vec![0.0; n];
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
            let value = ocp.augmented_cost_grad(&p, &u, penalty, y, &mut grad);
            assert!(value.is_finite());
            for k in 0..n {
                let h = 1e-5 * u[k].abs().max(1.0);
                let uk = u[k];
                u[k] = uk + h;
                let fp = ocp.augmented_cost(&p, &u, penalty, y);
                u[k] = uk - h;
                let fm = ocp.augmented_cost(&p, &u, penalty, y);
                u[k] = uk;
                let fd = (fp - fm) / (2.0 * h);
                // Rounding noise of the difference quotient is ~ eps |f| / h; a wrong
                // gradient term is off by O(|grad|).
                let noise = 100.0 * f64::EPSILON * value.abs() / h;
                let err = (fd - grad[k]).abs() / (1e-6 * grad[k].abs().max(1.0) + noise);
                worst = worst.max(err);
                assert!(
                    err < 1.0,
                    "trial {trial} ({active} active), c = {penalty}, y = {}: d/du[{k}] adjoint {} vs fd {fd}",
                    y.is_some(),
                    grad[k]
                );
            }
        }
    }
    eprintln!("worst gradient error relative to its bound: {worst:.2e}");
}

#[test]
fn cost_and_violation_agree_with_the_ipopt_reference() {
    let reference: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(anchors_path("reference.json")).unwrap()).unwrap();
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
