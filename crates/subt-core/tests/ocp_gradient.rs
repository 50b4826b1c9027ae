//! The adjoint gradient of the OCP against central finite differences, and the cost and
//! violation against the anchors' IPOPT/CasADi values.

use subt_core::model::{NU, NX};
use subt_core::ocp::{Ocp, OcpParams};
use subt_core::Settings;

/// A small deterministic generator (xorshift64*), so the test needs no dependency.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = (self.0.wrapping_mul(0x2545F4914F6CDD1D) >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * x
    }
}

fn random_point(rng: &mut Rng, n: usize) -> (OcpParams, Vec<f64>) {
    let mut x0 = [0.0; NX];
    x0[0] = rng.uniform(0.5, 2.5);
    for v in &mut x0[1..4] {
        *v = rng.uniform(-1.0, 1.0);
    }
    for v in &mut x0[4..6] {
        *v = rng.uniform(-0.3, 0.3);
    }
    for v in &mut x0[6..11] {
        *v = rng.uniform(0.8, 2.0); // close walls: many constraints active
    }
    let p = OcpParams {
        x0,
        z_ref_m: rng.uniform(0.5, 2.0),
        vx_ref_mps: rng.uniform(-1.5, 1.5),
        vy_ref_mps: rng.uniform(-1.0, 1.0),
        u_prev: [
            rng.uniform(-0.4, 0.4),
            rng.uniform(-0.4, 0.4),
            rng.uniform(5.0, 15.0),
        ],
        safety_distance_m: 1.0,
    };
    let u = (0..n)
        .map(|i| {
            if i % NU == 2 {
                rng.uniform(2.0, 18.0)
            } else {
                rng.uniform(-0.4, 0.4)
            }
        })
        .collect();
    (p, u)
}

#[test]
fn adjoint_gradient_matches_central_differences_at_random_points() {
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let (n, m) = (s.ocp.n_decision(), s.ocp.n_constraints());
    let mut rng = Rng(0x9E3779B97F4A7C15);
    let mut grad = vec![0.0; n];
    let mut g = vec![0.0; m];
    let mut worst = 0.0f64;
    for trial in 0..20 {
        let (p, mut u) = random_point(&mut rng, n);
        ocp.constraints(&p, &u, &mut g);
        let active = g.iter().filter(|v| **v > 0.0).count();
        assert!(active > 0, "trial {trial}: the test wants active constraints");
        let multipliers: Vec<f64> = (0..m).map(|_| rng.uniform(0.0, 50.0)).collect();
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
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/anchors");
    let read = |f: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(f)).unwrap()).unwrap()
    };
    let (inst, reference) = (read("instances.json"), read("reference.json"));
    let s = Settings::default();
    let mut ocp = Ocp::new(&s.model, &s.ocp);
    let by_id: std::collections::HashMap<&str, &serde_json::Value> = inst["instances"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| (i["id"].as_str().unwrap(), i))
        .collect();
    let mut checked = 0;
    for r in reference["results"].as_array().unwrap() {
        let i = by_id[r["id"].as_str().unwrap()];
        let f = |k: &str| i[k].as_f64().unwrap();
        let arr = |k: &str| {
            i[k].as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
                .collect::<Vec<_>>()
        };
        let mut x0 = [0.0; NX];
        x0.copy_from_slice(&arr("x0"));
        let up = arr("u_prev");
        let p = OcpParams {
            x0,
            z_ref_m: f("z_r"),
            vx_ref_mps: f("vx_r"),
            vy_ref_mps: f("vy_r"),
            u_prev: [up[0], up[1], up[2]],
            safety_distance_m: f("d_s"),
        };
        let u: Vec<f64> = r["u"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let (cost, viol) = ocp.cost_and_violation(&p, &u);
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
