//! End-to-end checks of `subt solve` against the shared anchors (data/anchors/):
//!
//! * every answer of `subt solve` on instances.json, re-evaluated by the independent pure-Python
//!   evaluator (tools/check_solutions.py, which uses data/anchors/ocp_eval.py), is within the
//!   criteria against the IPOPT reference (gap <= 1e-4, violation <= 1e-4 m, box; infeasible
//!   instances reported `infeasible`; reported cost/violation = recomputed);
//! * a malformed instances file makes `subt solve` fail with a message naming the instance id
//!   and the field, and write no output file;
//! * the checker itself passes IPOPT's own answers and fails perturbed ones (no `subt` needed).
//!
//! Needs `python3` (standard library only) on the PATH.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

mod support;
use support::{failed_lines, repo_root, scratch, subt, text};

/// `subt solve` without the solver's wall-clock budget (`[solver.sqp] max_time_us = 0`): the
/// answers must not depend on how loaded the machine is (with the default 20 ms a preempted
/// solve on a busy machine returns `out_of_time`).
fn run_solve(instances: &Path, output: &Path) -> Output {
    let config = output.with_extension("toml");
    std::fs::write(&config, "[solver.sqp]\nmax_time_us = 0\n").expect("write config");
    subt()
        .arg("--config")
        .arg(&config)
        .arg("solve")
        .arg("--instances")
        .arg(instances)
        .arg("--output")
        .arg(output)
        .output()
        .expect("run subt")
}

#[test]
fn solve_on_anchor_instances_passes_independent_check() {
    let root = repo_root();
    let dir = scratch("solve");
    let results = dir.join("r.json");
    let solve = run_solve(&root.join("data/anchors/instances.json"), &results);
    assert!(
        solve.status.success(),
        "subt solve failed ({}):\n{}",
        solve.status,
        text(&solve.stderr)
    );
    assert!(results.exists(), "subt solve wrote no {}", results.display());

    let check = check_solutions(&results);
    assert!(
        check.status.success(),
        "tools/check_solutions.py rejected the results of subt solve ({}):\n{}\n{}",
        check.status,
        text(&check.stdout),
        text(&check.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_solutions(results: &Path) -> Output {
    let root = repo_root();
    Command::new("python3")
        .arg(root.join("tools/check_solutions.py"))
        .arg(results)
        .current_dir(&root)
        .output()
        .expect("run python3 tools/check_solutions.py (is python3 on the PATH?)")
}

/// The checker itself (no `subt` involved): IPOPT's own answers from reference.json pass, and
/// the same answers with one feasible instance's thrust changed, or an infeasible one reported
/// as solved, fail, naming exactly those ids.
#[test]
fn checker_accepts_reference_and_rejects_perturbed_answers() {
    let root = repo_root();
    let dir = scratch("checker");
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("data/anchors/reference.json")).expect("read reference.json"),
    )
    .expect("parse reference.json");
    let answers: Vec<Value> = reference["results"]
        .as_array()
        .expect("reference results")
        .iter()
        .map(|r| {
            serde_json::json!({
                "id": r["id"], "status": r["status"], "u": r["u"], "cost": r["J"],
                "max_violation": r["max_viol"], "iterations": r["iters"],
                "solve_time_us": r["ipopt_wall_s"].as_f64().unwrap_or(0.0) * 1e6,
            })
        })
        .collect();
    let write = |name: &str, answers: &[Value]| -> PathBuf {
        let path = dir.join(name);
        let doc = serde_json::json!({ "solver": { "name": "ipopt-reference" }, "results": answers });
        std::fs::write(&path, serde_json::to_string(&doc).unwrap()).expect("write results");
        path
    };

    let good = check_solutions(&write("good.json", &answers));
    assert!(
        good.status.success(),
        "the checker rejects IPOPT's own answers:\n{}\n{}",
        text(&good.stdout),
        text(&good.stderr)
    );

    let mut bad = answers.clone();
    let feasible = bad
        .iter()
        .position(|a| a["status"] == "optimal")
        .expect("a feasible instance");
    let infeasible = bad
        .iter()
        .position(|a| a["status"] == "infeasible")
        .expect("an infeasible one");
    let t0 = bad[feasible]["u"][2].as_f64().unwrap();
    bad[feasible]["u"][2] = Value::from(t0 + 0.5);
    bad[infeasible]["status"] = Value::from("optimal");
    let out = check_solutions(&write("bad.json", &bad));
    let stdout = text(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(1),
        "the checker accepts perturbed answers:\n{stdout}"
    );
    let failing: Vec<&str> = failed_lines(&stdout)
        .filter_map(|l| l.split(':').next())
        .collect();
    let expected = [
        bad[feasible]["id"].as_str().unwrap(),
        bad[infeasible]["id"].as_str().unwrap(),
    ];
    assert_eq!(failing, expected, "failing ids listed by the checker:\n{stdout}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A two-instance file: a valid anchor instance, then a copy of it with id `bad_id` broken by
/// `spoil`.
fn malformed_file(dir: &Path, bad_id: &str, spoil: impl Fn(&mut serde_json::Map<String, Value>)) -> PathBuf {
    let root = repo_root();
    let doc: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("data/anchors/instances.json")).expect("read instances.json"),
    )
    .expect("parse instances.json");
    let good = doc["instances"][0].clone();
    let mut bad = good.clone();
    let obj = bad.as_object_mut().expect("instance is an object");
    obj.insert("id".into(), Value::String(bad_id.into()));
    spoil(obj);
    let path = dir.join(format!("{bad_id}.json"));
    let out = serde_json::json!({ "instances": [good, bad] });
    std::fs::write(&path, serde_json::to_string_pretty(&out).unwrap()).expect("write instances");
    path
}

#[test]
fn solve_rejects_malformed_instances() {
    let dir = scratch("malformed");
    type Spoil = fn(&mut serde_json::Map<String, Value>);
    let cases: [(&str, &str, Spoil); 3] = [
        ("900_malformed", "x0", |o| {
            o.remove("x0");
        }),
        ("901_malformed", "d_s", |o| {
            o.insert("d_s".into(), Value::String("1.0".into()));
        }),
        ("902_malformed", "x0", |o| {
            let x0: Vec<Value> = o["x0"].as_array().unwrap()[..10].to_vec();
            o.insert("x0".into(), Value::Array(x0));
        }),
    ];
    let mut problems = Vec::new();
    for (id, field, spoil) in cases {
        let instances = malformed_file(&dir, id, spoil);
        let output = dir.join(format!("{id}.out.json"));
        let _ = std::fs::remove_file(&output);
        let r = run_solve(&instances, &output);
        let err = text(&r.stderr);
        if r.status.success() {
            problems.push(format!("{id}: subt solve succeeded on a bad `{field}`"));
        } else if !err.contains(id) || !err.contains(field) {
            problems.push(format!(
                "{id}: the error does not name the instance id and the field `{field}`:\n{err}"
            ));
        }
        if output.exists() {
            problems.push(format!("{id}: subt solve wrote {} anyway", output.display()));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}
