//! The K-plane anchors (data/anchors_planes/, docs/ocp_planes.md), end to end:
//! * the independent evaluator `tools/ocp_planes_eval.py` reproduces IPOPT's stored cost and
//!   violation of every reference optimum (CasADi's values of the same `u`);
//! * every answer of `subt solve --planes` (sqp), re-scored by `tools/ocp_planes_check.py`, is
//!   within the criteria against the IPOPT reference (gap <= 1e-4, violation <= 1e-4 m, box;
//!   infeasible instances reported `infeasible`);
//! * the checker passes IPOPT's own answers and fails perturbed ones, naming exactly those ids.
//!
//! Needs `python3` (standard library only) on the PATH.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod support;
use support::{failed_lines, repo_root, scratch, subt, text};

fn python(script: &str, args: &[&Path]) -> Output {
    let root = repo_root();
    Command::new("python3")
        .arg(root.join(script))
        .args(args)
        .current_dir(&root)
        .output()
        .unwrap_or_else(|e| panic!("run python3 {script} (is python3 on the PATH?): {e}"))
}

#[test]
fn evaluator_reproduces_the_ipopt_reference() {
    let out = python("tools/ocp_planes_eval.py", &[]);
    assert!(
        out.status.success() && text(&out.stdout).contains("agreement: OK"),
        "tools/ocp_planes_eval.py disagrees with reference.json:\n{}\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
}

#[test]
fn solve_planes_passes_the_independent_check() {
    let root = repo_root();
    let dir = scratch("planes_solve");
    let results = dir.join("r.json");
    // accuracy, not the wall-clock budget: this machine may be shared (a 20 ms budget ran out
    // on a loaded 2-core box)
    let config = dir.join("no_budget.toml");
    std::fs::write(&config, "[solver.sqp]\nmax_time_us = 0\n").expect("write config");
    let solve = subt()
        .arg("--config")
        .arg(&config)
        .args([
            "solve",
            "--planes",
            "--repeats",
            "1",
            "--solver",
            "sqp",
            "--instances",
        ])
        .arg(root.join("data/anchors_planes/instances.json"))
        .arg("--output")
        .arg(&results)
        .output()
        .expect("run subt");
    assert!(
        solve.status.success(),
        "subt solve --planes failed:\n{}",
        text(&solve.stderr)
    );
    let check = python("tools/ocp_planes_check.py", &[&results]);
    assert!(
        check.status.success(),
        "tools/ocp_planes_check.py rejected subt solve --planes:\n{}\n{}",
        text(&check.stdout),
        text(&check.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn checker_accepts_reference_and_rejects_perturbed_answers() {
    let root = repo_root();
    let dir = scratch("planes_checker");
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("data/anchors_planes/reference.json"))
            .expect("read reference.json"),
    )
    .expect("parse reference.json");
    let answers: Vec<Value> = reference["results"]
        .as_array()
        .expect("results")
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r["id"], "status": r["status"], "u": r["u"], "cost": r["J"],
                "max_violation": r["max_viol"], "iterations": r["iters"], "solve_time_us": 0.0,
            })
        })
        .collect();
    let write = |name: &str, answers: &[Value]| -> PathBuf {
        let path = dir.join(name);
        let doc = serde_json::json!({ "solver": { "backend": "ipopt-reference" }, "results": answers });
        std::fs::write(&path, serde_json::to_string(&doc).unwrap()).expect("write results");
        path
    };
    let good = python("tools/ocp_planes_check.py", &[&write("good.json", &answers)]);
    assert!(
        good.status.success(),
        "the checker rejects IPOPT's answers:\n{}",
        text(&good.stdout)
    );

    let mut bad = answers.clone();
    // a feasible instance with an active row: more thrust breaks its optimality
    let feasible = bad
        .iter()
        .position(|a| a["status"] == "optimal" && a["id"].as_str().unwrap().contains("b_diag"))
        .expect("a b_diag instance");
    let infeasible = bad
        .iter()
        .position(|a| a["status"] == "infeasible")
        .expect("an infeasible one");
    let t0 = bad[feasible]["u"][2].as_f64().unwrap();
    bad[feasible]["u"][2] = Value::from(t0 + 0.5);
    bad[infeasible]["status"] = Value::from("optimal");
    let out = python("tools/ocp_planes_check.py", &[&write("bad.json", &bad)]);
    let stdout = text(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(1),
        "the checker accepts perturbed answers:\n{stdout}"
    );
    let failing: Vec<&str> = failed_lines(&stdout)
        .filter_map(|l| l.split(':').next())
        .collect();
    let mut expected = [
        bad[feasible]["id"].as_str().unwrap(),
        bad[infeasible]["id"].as_str().unwrap(),
    ];
    expected.sort();
    let mut failing_sorted = failing.clone();
    failing_sorted.sort();
    assert_eq!(
        failing_sorted, expected,
        "failing ids listed by the checker:\n{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
