//! The `sqp` backend on the K-plane OCP (docs/ocp_planes.md): every instance of
//! data/anchors_planes/ solved cold from hover within the anchors' criteria against IPOPT's
//! optimum (gap <= 1e-4, violation <= 1e-4 m, box; status `infeasible` exactly where IPOPT
//! had to solve the soft problem, with the soft objective within 1e-4), re-scored by
//! `PlanesOcp` (which agrees with tools/ocp_planes_eval.py, tests/ocp_planes.rs); and warm
//! from its own answer shifted one stage on the successor (one Euler step along the answer).

use serde_json::Value;
use subt_core::instances::parse_planes;
use subt_core::model::{euler_step, NX};
use subt_core::ocp::planes::PlanesOcp;
use subt_core::ocp::shift_warm_start;
use subt_core::solver::{SolveStatus, SqpSolver};
use subt_core::Settings;

fn read(name: &str) -> String {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/anchors_planes")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn sqp_solves_every_plane_instance_to_the_ipopt_optimum() {
    let mut s = Settings::default();
    s.solver.sqp.max_time_us = 0; // accuracy, not the wall-clock budget of a shared machine
    let insts = parse_planes(&read("instances.json")).unwrap();
    let refs: Value = serde_json::from_str(&read("reference.json")).unwrap();
    let refs = refs["results"].as_array().unwrap();
    let mut solver = SqpSolver::new(&s.model, &s.ocp, &s.solver.sqp);
    let mut ocp = PlanesOcp::new(&s.model, &s.ocp);
    let n = s.ocp.n_decision();
    let (lo, hi) = (s.ocp.input_min(), s.ocp.input_max());
    let rho = s.solver.sqp.soft_penalty;
    let (mut worst_gap, mut worst_viol, mut bad) = (0.0f64, 0.0f64, Vec::new());
    let mut u = vec![0.0; n];
    for (inst, rec) in insts.iter().zip(refs) {
        solver.reset();
        for uj in u.chunks_exact_mut(3) {
            uj.copy_from_slice(&[0.0, 0.0, s.model.gravity_mps2]);
        }
        let rep = solver.solve_planes(&inst.params, &mut u).expect("solve");
        let (j, v) = ocp.cost_and_violation(&inst.params, &u);
        assert!(j.is_finite() && u.iter().all(|x| x.is_finite()), "{}", inst.id);
        for (k, x) in u.iter().enumerate() {
            assert!(
                *x >= lo[k % 3] && *x <= hi[k % 3],
                "{}: u[{k}] = {x} outside the box",
                inst.id
            );
        }
        assert!(
            (rep.cost - j).abs() <= 1e-9 * j.abs().max(1.0),
            "{}: reported cost",
            inst.id
        );
        let j_ref = rec["J"].as_f64().unwrap();
        if rec["status"] == "infeasible" {
            let mut g = vec![0.0; ocp.n_constraints(&inst.params)];
            ocp.constraints(&inst.params, &u, &mut g);
            let soft = j + 0.5 * rho * g.iter().map(|x| x.max(0.0).powi(2)).sum::<f64>();
            let soft_ref = rec["soft_obj"].as_f64().unwrap();
            let gap = (soft - soft_ref) / soft_ref.abs().max(1.0);
            if rep.status != SolveStatus::Infeasible || gap > 1e-4 {
                bad.push(format!(
                    "{} (infeasible): status {:?}, soft gap {gap:.1e}",
                    inst.id, rep.status
                ));
            }
        } else {
            let gap = (j - j_ref) / j_ref.abs().max(1.0);
            worst_gap = worst_gap.max(gap);
            worst_viol = worst_viol.max(v);
            if rep.status != SolveStatus::Converged || gap > 1e-4 || v > 1e-4 {
                bad.push(format!(
                    "{}: status {:?}, gap {gap:.1e}, viol {v:.1e}",
                    inst.id, rep.status
                ));
            }
        }
        // warm: the successor instance, from this answer shifted one stage
        let mut next = inst.params;
        let mut x = [0.0; NX];
        x[..6].copy_from_slice(&next.x0);
        let x1 = euler_step(&s.model, s.ocp.sample_time_s, &x, &[u[0], u[1], u[2]]);
        next.x0.copy_from_slice(&x1[..6]);
        let mut rows = subt_core::ocp::planes::PlaneRows::new();
        for r in inst.params.rows.as_slice() {
            let v0 = &inst.params.x0[1..4];
            let mut r1 = *r;
            r1.distance_m = r.distance_m + s.ocp.sample_time_s * -r.along_normal(v0);
            rows.push(r1);
        }
        next.rows = rows;
        next.u_prev = [u[0], u[1], u[2]];
        shift_warm_start(&mut u);
        let warm = solver.solve_planes(&next, &mut u).expect("warm solve");
        assert!(u.iter().all(|x| x.is_finite()), "{} warm", inst.id);
        if !next.starts_inside() {
            let (_, v) = ocp.cost_and_violation(&next, &u);
            if !matches!(warm.status, SolveStatus::Converged | SolveStatus::Acceptable) || v > 1e-4 {
                bad.push(format!(
                    "{} warm: status {:?}, viol {v:.1e}",
                    inst.id, warm.status
                ));
            }
        }
    }
    eprintln!(
        "{} instances: worst gap {worst_gap:.1e}, worst violation {worst_viol:.1e} m",
        insts.len()
    );
    assert!(bad.is_empty(), "{} misses:\n{}", bad.len(), bad.join("\n"));
}

/// The paper's problem through `solve` (axis rows: the axis form of the row kernels) and
/// through `solve_planes` with the general form forced: the same bits, cold and warm.
#[test]
fn axis_and_general_row_kernels_give_the_same_bits_on_the_anchors() {
    use subt_core::ocp::planes::PlanesParams;
    use subt_core::solver::Solver;
    use subt_core::testing::anchor_instances;
    let mut s = Settings::default();
    s.solver.sqp.max_time_us = 0;
    let mut axis = SqpSolver::new(&s.model, &s.ocp, &s.solver.sqp);
    let mut general = SqpSolver::new(&s.model, &s.ocp, &s.solver.sqp);
    general.set_general_rows_only(true);
    let n = s.ocp.n_decision();
    let (mut ua, mut ug) = (vec![0.0; n], vec![0.0; n]);
    for inst in anchor_instances("instances.json") {
        for uj in ua.chunks_exact_mut(3) {
            uj.copy_from_slice(&[0.0, 0.0, s.model.gravity_mps2]);
        }
        ug.copy_from_slice(&ua);
        for _ in 0..2 {
            let ra = axis.solve(&inst.params, &mut ua).unwrap();
            let rg = general
                .solve_planes(&PlanesParams::from_axes(&inst.params), &mut ug)
                .unwrap();
            assert_eq!(ua, ug, "{}", inst.id);
            assert_eq!(
                (ra.cost, ra.max_violation_m, ra.iterations),
                (rg.cost, rg.max_violation_m, rg.iterations)
            );
            shift_warm_start(&mut ua);
            shift_warm_start(&mut ug);
        }
    }
}
