//! The OpEn backends (`open-alm`, `open-penalty`, crates/subt-core/src/solver/open.rs) against
//! the shared anchors, re-checked by the independent evaluator (tools/check_solutions.py, which
//! uses data/anchors/ocp_eval.py), on the instances where the outer loop matters: the 79
//! feasible ones with active collision constraints at the IPOPT optimum (`n_active > 0` in
//! data/anchors/reference.json) and the 12 infeasible ones. On the others no constraint is
//! active and any inner solver that converges passes, so they cannot tell a working augmented
//! Lagrangian from a plain penalty method.
//!
//! The assertion is the README's "Accuracy and speed" claim restricted to that subset:
//! * `open-alm`: every instance ok (gap <= 1e-4, violation <= 1e-4 m, box; infeasible ones
//!   reported `infeasible`);
//! * `open-penalty`: every instance ok except at most the README's 3 cold misses, which are
//!   all on this subset (`111_c_side`, `114_c_side`, `115_c_side`) and misses by the cost gap
//!   only, never by the violation or the status.
//!
//! Freezing the ALM multipliers at 0 in `update_multipliers` (open-alm becomes a penalty
//! method) fails the first test. One timed repeat per instance; about 30-40 s per backend on
//! the 2-core CI machine. Needs `python3` (standard library only) on the PATH.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

mod support;
use support::{failed_lines, repo_root, scratch, subt, text};

// the README's cold misses of `open-penalty` (all among the active-constraint instances)
use subt_core::testing::OPEN_PENALTY_KNOWN_MISSES as PENALTY_KNOWN_MISSES;

fn read_json(path: &Path) -> Value {
    serde_json::from_str(
        &std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display())),
    )
    .unwrap_or_else(|e| panic!("parse {}: {e}", path.display()))
}

/// Writes the active-constraint and infeasible instances to `dir/active.json`; returns the
/// path and the number of instances.
fn active_instances(dir: &Path) -> (PathBuf, usize) {
    let root = repo_root();
    let reference = read_json(&root.join("data/anchors/reference.json"));
    let keep: BTreeSet<&str> = reference["results"]
        .as_array()
        .expect("reference results")
        .iter()
        .filter(|r| r["status"] == "infeasible" || r["n_active"].as_u64().expect("n_active") > 0)
        .map(|r| r["id"].as_str().expect("id"))
        .collect();
    let mut doc = read_json(&root.join("data/anchors/instances.json"));
    let all = doc["instances"].as_array().expect("instances").clone();
    let chosen: Vec<Value> = all
        .into_iter()
        .filter(|i| keep.contains(i["id"].as_str().expect("instance id")))
        .collect();
    assert_eq!(chosen.len(), keep.len(), "every reference id is an instance");
    assert_eq!(
        chosen.len(),
        79 + 12,
        "the anchors have 79 active feasible + 12 infeasible"
    );
    let n = chosen.len();
    doc["instances"] = Value::Array(chosen);
    let path = dir.join("active.json");
    std::fs::write(&path, serde_json::to_string(&doc).unwrap()).expect("write active.json");
    (path, n)
}

/// Solves the subset with `solver` and re-checks it; returns the failing ids with their
/// reasons (empty: all ok) and the checker's report.
fn solve_and_check(solver: &str) -> (Vec<(String, String)>, String) {
    let root = repo_root();
    let dir = scratch(solver);
    let (instances, n) = active_instances(&dir);
    let results = dir.join("r.json");
    let solve = subt()
        .args(["solve", "--solver", solver, "--repeats", "1", "--instances"])
        .arg(&instances)
        .arg("--output")
        .arg(&results)
        .output()
        .expect("run subt solve");
    assert!(
        solve.status.success(),
        "subt solve --solver {solver} failed:\n{}",
        text(&solve.stderr)
    );
    let check = Command::new("python3")
        .arg(root.join("tools/check_solutions.py"))
        .arg(&results)
        .arg("--instances")
        .arg(&instances)
        .current_dir(&root)
        .output()
        .expect("run python3 tools/check_solutions.py (is python3 on the PATH?)");
    let report = format!("{}{}", text(&check.stdout), text(&check.stderr));
    let failing: Vec<(String, String)> = failed_lines(&report)
        .filter_map(|l| l.split_once(": "))
        .map(|(id, why)| (id.to_string(), why.to_string()))
        .collect();
    match check.status.code() {
        Some(0) => assert!(failing.is_empty(), "exit 0 but failures listed:\n{report}"),
        Some(1) => assert!(!failing.is_empty(), "exit 1 without failing ids:\n{report}"),
        other => panic!("check_solutions.py crashed ({other:?}):\n{report}"),
    }
    assert!(
        report.contains(&format!("({n})")),
        "the checker did not check the {n} instances:\n{report}"
    );
    let _ = std::fs::remove_dir_all(&dir);
    (failing, report)
}

#[test]
fn open_alm_solves_every_active_and_infeasible_anchor() {
    let (failing, report) = solve_and_check("open-alm");
    assert!(
        failing.is_empty(),
        "open-alm misses {failing:?} (README: 188/188 + 12/12):\n{report}"
    );
}

#[test]
fn open_penalty_misses_at_most_the_known_three_and_only_by_the_gap() {
    let (failing, report) = solve_and_check("open-penalty");
    let mut problems = Vec::new();
    for (id, why) in &failing {
        if !PENALTY_KNOWN_MISSES.contains(&id.as_str()) {
            problems.push(format!("{id} is not one of the README's misses: {why}"));
        } else if !why.starts_with("gap ") || why.contains(';') {
            problems.push(format!("{id} fails by more than the cost gap: {why}"));
        }
    }
    assert!(problems.is_empty(), "{}\n{report}", problems.join("\n"));
}
