//! The K-plane OCP (`crates/subt-core/src/ocp/planes.rs`, docs/ocp_planes.md):
//! * its cost and violation agree with the independent evaluator's values stored in
//!   data/anchors_planes/reference.json for every IPOPT optimum (182 instances);
//! * its adjoint gradient matches central differences where rows are active (walls at
//!   diagonals, the floor, all 12 rows, infeasible starts);
//! * the paper's five axes as K = 5 rows give the same bits as `Ocp` (cost, rows, augmented
//!   cost and gradient) on the 200 anchors instances: the paper's problem is a special case.

use serde_json::Value;
use subt_core::instances::{parse_planes, PlanesInstance};
use subt_core::ocp::planes::{PlaneRow, PlaneRows, PlanesOcp, PlanesParams, SafetyRamp, K_MAX};
use subt_core::ocp::Ocp;
use subt_core::rng::SplitMix64;
use subt_core::testing::{anchor_instances, anchors_path, central_difference_check, random_inputs};
use subt_core::Settings;

fn planes_path(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/anchors_planes")
        .join(name)
}

fn planes_instances() -> Vec<PlanesInstance> {
    let path = planes_path("instances.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    parse_planes(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn reference(path: &std::path::Path) -> Vec<Value> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: Value = serde_json::from_str(&text).expect("reference JSON");
    v["results"].as_array().expect("results").clone()
}

fn u_of(rec: &Value) -> Vec<f64> {
    rec["u"]
        .as_array()
        .expect("u")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn cost_and_violation_agree_with_the_evaluator_on_every_reference_optimum() {
    let s = Settings::default();
    let mut ocp = PlanesOcp::new(&s.model, &s.ocp);
    let insts = planes_instances();
    let refs = reference(&planes_path("reference.json"));
    assert_eq!(insts.len(), refs.len());
    assert!(insts.len() >= 150);
    let (mut w_j, mut w_v) = (0.0f64, 0.0f64);
    let mut kmax_seen = false;
    for (inst, rec) in insts.iter().zip(&refs) {
        assert_eq!(rec["id"].as_str(), Some(inst.id.as_str()));
        assert_eq!(inst.params.first_invalid(), None, "{}", inst.id);
        kmax_seen |= inst.params.rows.len() == K_MAX;
        let (j, v) = ocp.cost_and_violation(&inst.params, &u_of(rec));
        let (j_ref, v_ref) = (rec["J"].as_f64().unwrap(), rec["max_viol"].as_f64().unwrap());
        let dj = (j - j_ref).abs() / j_ref.abs().max(1.0);
        w_j = w_j.max(dj);
        w_v = w_v.max((v - v_ref).abs());
        assert!(
            dj < 1e-12 && (v - v_ref).abs() < 1e-12,
            "{}: J {j} vs {j_ref}, viol {v} vs {v_ref}",
            inst.id
        );
        let infeasible = rec["status"] == "infeasible";
        assert_eq!(inst.params.starts_inside(), infeasible, "{}", inst.id);
    }
    assert!(kmax_seen, "some instance uses all K_MAX rows");
    eprintln!("worst |dJ|/max(1,|J|) = {w_j:.1e}, worst |d viol| = {w_v:.1e} m");
}

#[test]
fn adjoint_gradient_matches_central_differences_with_active_planes() {
    check_gradient(&Settings::default());
    // and for a model other than the paper's: attitude gains other than 1 (with 1, `Ts K /
    // tau` and `Ts / K / tau` agree), other time constants and drag
    let mut other = Settings::default();
    other.model.gain_roll = 0.8;
    other.model.gain_pitch = 1.3;
    other.model.tau_roll_s = 0.3;
    other.model.tau_pitch_s = 0.15;
    other.model.drag_per_s = [0.3, 0.05, 0.2];
    check_gradient(&other);
}

fn check_gradient(s: &Settings) {
    let mut ocp = PlanesOcp::new(&s.model, &s.ocp);
    let n = s.ocp.n_decision();
    let insts = planes_instances();
    let mut rng = SplitMix64(0x5EED_0F91_A4E5);
    let mut grad = vec![0.0; n];
    let mut g = vec![0.0; K_MAX * s.ocp.horizon];
    let mut tried = 0;
    for inst in insts.iter().step_by(7) {
        let p = &inst.params;
        let mut u = vec![0.0; n];
        random_inputs(&mut rng, &mut u, [2.0, 18.0]);
        let m = ocp.n_constraints(p);
        ocp.constraints(p, &u, &mut g[..m]);
        if !g[..m].iter().any(|v| *v > 0.0) {
            continue;
        }
        tried += 1;
        let y: Vec<f64> = (0..m).map(|_| rng.uniform_in(0.0, 50.0)).collect();
        for (penalty, y) in [(0.0, None), (10.0, None), (1e3, None), (100.0, Some(&y[..]))] {
            let value = ocp.augmented_cost_grad(p, &u, penalty, y, &mut grad);
            let (_, bad) =
                central_difference_check(&mut u, value, &grad, |u| ocp.augmented_cost(p, u, penalty, y));
            if let Some((k, fd)) = bad {
                panic!(
                    "{} c = {penalty}: d/du[{k}] adjoint {} vs fd {fd}",
                    inst.id, grad[k]
                );
            }
        }
    }
    assert!(tried >= 10, "only {tried} instances with active rows");
}

/// The paper's problem through the K-plane code: equal bits, not just close values.
#[test]
fn paper_axes_are_the_special_case_bit_for_bit() {
    let s = Settings::default();
    let mut axes = Ocp::new(&s.model, &s.ocp);
    let mut planes = PlanesOcp::new(&s.model, &s.ocp);
    let (n, m) = (s.ocp.n_decision(), s.ocp.n_constraints());
    let refs = reference(&anchors_path("reference.json"));
    let mut rng = SplitMix64(77);
    let (mut ga, mut gp) = (vec![0.0; m], vec![0.0; m]);
    let (mut da, mut dp) = (vec![0.0; n], vec![0.0; n]);
    for (inst, rec) in anchor_instances("instances.json").iter().zip(&refs) {
        let p = &inst.params;
        let q = PlanesParams::from_axes(p);
        let mut random = vec![0.0; n];
        random_inputs(&mut rng, &mut random, [2.0, 18.0]);
        for u in [u_of(rec), random] {
            assert_eq!(
                axes.cost_and_violation(p, &u),
                planes.cost_and_violation(&q, &u),
                "{}",
                inst.id
            );
            assert_eq!(axes.cost(p, &u), planes.cost(&q, &u), "{}", inst.id);
            // the same rollout: the core states (the planes keep their distances apart)
            assert_eq!(axes.states().len(), planes.states().len(), "{}", inst.id);
            for (a, b) in axes.states().iter().zip(planes.states()) {
                assert_eq!(a[..6], b[..6], "{}", inst.id);
            }
            axes.constraints(p, &u, &mut ga);
            planes.constraints(&q, &u, &mut gp);
            assert_eq!(ga, gp, "{}", inst.id);
            let y: Vec<f64> = (0..m).map(|_| rng.uniform_in(0.0, 50.0)).collect();
            for (c, y) in [(0.0, None), (1e3, None), (100.0, Some(&y[..]))] {
                let va = axes.augmented_cost_grad(p, &u, c, y, &mut da);
                let vp = planes.augmented_cost_grad(&q, &u, c, y, &mut dp);
                assert_eq!((va, &da), (vp, &dp), "{} c = {c}", inst.id);
            }
        }
    }
}

/// A params' rows named when bad, nothing named when good: a normal that is not a unit
/// vector (or NaN), a negative or non-finite safety distance, a ramp that starts at NaN or
/// minus infinity or runs at a negative or infinite rate.
#[test]
fn plane_params_name_their_first_bad_row_field() {
    let inst = &planes_instances()[0];
    let good = inst.params;
    assert_eq!(good.first_invalid(), None, "{}", inst.id);
    let with_row = |edit: &dyn Fn(&mut PlaneRow)| {
        let mut q = good;
        edit(&mut q.rows.as_mut_slice()[0]);
        q.first_invalid().unwrap_or_default()
    };
    assert!(with_row(&|r| r.normal = [2.0, 0.0, 0.0]).starts_with("rows[0].normal"));
    assert!(with_row(&|r| r.normal = [f64::NAN, 0.0, 0.0]).starts_with("rows[0].normal"));
    assert!(
        with_row(&|r| r.normal = [0.6, 0.8, 0.0]).is_empty(),
        "a unit normal is good"
    );
    for safety_m in [-0.1, f64::INFINITY, f64::NAN] {
        let named = with_row(&|r| r.safety_distance_m = safety_m);
        assert_eq!(named, "rows[0].safety_distance_m", "safety {safety_m}");
    }
    for start_m in [f64::NAN, f64::NEG_INFINITY] {
        let named = with_row(&|r| {
            r.ramp = SafetyRamp {
                start_m,
                rate_mps: 0.5,
            }
        });
        assert_eq!(named, "rows[0].ramp.start_m", "start {start_m}");
    }
    for rate_mps in [-0.5, f64::INFINITY] {
        let named = with_row(&|r| {
            r.ramp = SafetyRamp {
                start_m: 0.2,
                rate_mps,
            }
        });
        assert_eq!(named, "rows[0].ramp.rate_mps", "rate {rate_mps}");
    }
}

/// `PlaneRows` counts its rows and clears; a row exactly at its safety distance does not start inside
/// it (`g = s - d = 0` is feasible), a hair nearer does.
#[test]
fn rows_count_and_a_start_at_the_safety_distance_is_outside() {
    let mut rows = PlaneRows::new();
    assert!(rows.is_empty() && rows.as_slice().is_empty());
    assert!(rows.push(PlaneRow::new([1.0, 0.0, 0.0], 1.0, 1.0)));
    assert!(!rows.is_empty() && rows.len() == 1);
    let mut cleared = rows;
    cleared.clear();
    assert!(cleared.is_empty() && cleared.as_slice().is_empty());
    let inst = &planes_instances()[0];
    let mut q = inst.params;
    q.rows = rows;
    assert!(!q.starts_inside(), "at d = s");
    q.rows.as_mut_slice()[0].distance_m = 1.0 - 1e-9;
    assert!(q.starts_inside(), "at d < s");
}

/// A ramped row's constraint differs from the unramped one by exactly the ramp's shortfall
/// at each stage's time: `min(s, a + w t_{j+1}) - s` with `t_{j+1} = (j + 1) Ts`.
#[test]
fn a_ramped_row_is_held_to_its_ramp_at_each_stage_time() {
    let s = Settings::default();
    let mut ocp = PlanesOcp::new(&s.model, &s.ocp);
    let n = s.ocp.n_decision();
    let inst = &planes_instances()[0];
    let mut q = inst.params;
    let mut rows = PlaneRows::new();
    rows.push(PlaneRow::new([1.0, 0.0, 0.0], 0.6, 1.0));
    q.rows = rows;
    let mut u = vec![0.0; n];
    random_inputs(&mut SplitMix64(3), &mut u, [2.0, 18.0]);
    let horizon = s.ocp.horizon;
    let (mut plain, mut ramped) = (vec![0.0; horizon], vec![0.0; horizon]);
    ocp.constraints(&q, &u, &mut plain);
    let ramp = SafetyRamp {
        start_m: 0.5,
        rate_mps: 0.5,
    };
    q.rows.as_mut_slice()[0].ramp = ramp;
    ocp.constraints(&q, &u, &mut ramped);
    let ts = s.ocp.sample_time_s;
    for j in 0..horizon {
        let shortfall = (ramp.start_m + ramp.rate_mps * ts * (j + 1) as f64).min(1.0) - 1.0;
        assert!(
            (ramped[j] - plain[j] - shortfall).abs() < 1e-12,
            "stage {j}: {} vs {} + {shortfall}",
            ramped[j],
            plain[j]
        );
    }
    assert!(ramped[0] < plain[0] - 0.4 && ramped[horizon - 1] == plain[horizon - 1]);
}
