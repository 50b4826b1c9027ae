//! The OpEn backends (`open-alm`, `open-penalty`) on the K-plane OCP (docs/ocp_planes.md):
//! one instance with active rows of every category of data/anchors_planes/ (diagonal wall,
//! corner, junction, floor, sloped roof, all 12 rows, a start inside the floor's safety
//! distance, the paper's axes), cold from hover, within the anchors' criteria against IPOPT
//! (gap <= 1e-4, violation <= 1e-4 m; status `infeasible` with the soft objective within 1e-4
//! where IPOPT solved the soft problem). The full set is scored by `subt solve --planes` and
//! tools/ocp_planes_check.py (README); PANOC is slow there (median ~0.1 s), so only these run
//! here.

use serde_json::Value;
use subt_core::instances::parse_planes;
use subt_core::ocp::planes::PlanesOcp;
use subt_core::solver::{OpenMethod, OpenSolver, SolveStatus, Solver};
use subt_core::Settings;

const IDS: [&str; 8] = [
    "020_b_diag",
    "050_c_corner",
    "075_d_junction",
    "102_e_floor",
    "125_f_slope_up",
    "144_g_kmax",
    "157_h_floor",
    "174_i_axes_101_c_side",
];

fn read(name: &str) -> String {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../data/anchors_planes")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn open_backends_solve_plane_instances_of_every_category() {
    let mut s = Settings::default();
    s.solver.open.max_time_us = 0; // accuracy, not the budget of a shared machine
    let insts = parse_planes(&read("instances.json")).unwrap();
    let refs: Value = serde_json::from_str(&read("reference.json")).unwrap();
    let refs = refs["results"].as_array().unwrap();
    let mut ocp = PlanesOcp::new(&s.model, &s.ocp);
    let mut bad = Vec::new();
    for method in [OpenMethod::Alm, OpenMethod::Penalty] {
        let mut solver = OpenSolver::new(&s.model, &s.ocp, method, &s.solver.open);
        for id in IDS {
            let k = insts.iter().position(|i| i.id == id).expect(id);
            let (inst, rec) = (&insts[k], &refs[k]);
            let mut u = vec![0.0; s.ocp.n_decision()];
            for uj in u.chunks_exact_mut(3) {
                uj.copy_from_slice(&[0.0, 0.0, s.model.gravity_mps2]);
            }
            let rep = solver.solve_planes(&inst.params, &mut u).expect("solve");
            let (j, v) = ocp.cost_and_violation(&inst.params, &u);
            assert_eq!(
                (rep.cost, rep.max_violation_m),
                (j, v),
                "{id}: reported cost/violation"
            );
            let j_ref = rec["J"].as_f64().unwrap();
            if rec["status"] == "infeasible" {
                let mut g = vec![0.0; ocp.n_constraints(&inst.params)];
                ocp.constraints(&inst.params, &u, &mut g);
                let soft = j + 0.5 * 1e6 * g.iter().map(|x| x.max(0.0).powi(2)).sum::<f64>();
                let soft_ref = rec["soft_obj"].as_f64().unwrap();
                let gap = (soft - soft_ref) / soft_ref.abs().max(1.0);
                if rep.status != SolveStatus::Infeasible || gap > 1e-4 {
                    bad.push(format!("{method:?} {id}: {:?}, soft gap {gap:.1e}", rep.status));
                }
            } else {
                let gap = (j - j_ref) / j_ref.abs().max(1.0);
                if gap > 1e-4 || v > 1e-4 {
                    bad.push(format!(
                        "{method:?} {id}: {:?}, gap {gap:.1e}, viol {v:.1e}",
                        rep.status
                    ));
                }
            }
        }
        assert!(solver.name().starts_with("open-"));
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
