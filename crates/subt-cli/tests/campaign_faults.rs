//! `subt campaign --faults`: a job's fault mix is drawn from its seed (the same mix and the
//! same flight on a rerun, another mix for another job), it is written into `metrics.json`
//! and into the run's `scenario.toml`, and `subt sim --scenario RUN/scenario.toml` flies that
//! run bitwise again.

use std::path::Path;

mod support;
use support::{scratch, subt};

/// Flies two random tunnels x two seeds for 4 s with `faults` into `out`.
fn campaign(out: &Path, faults: &str, extra: &[&str]) {
    let result = subt()
        .args([
            "campaign",
            "--random-tunnels",
            "2",
            "--seeds",
            "2",
            "--duration",
            "4",
        ])
        .args(["--threads", "2", "--quiet", "--faults", faults])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        result.status.success(),
        "subt campaign failed: {}",
        String::from_utf8_lossy(&result.stderr)
    );
}

fn read(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// `metrics.json` without the wall-clock fields (and, with `campaign_only`, without what only
/// `subt campaign` writes).
fn flight(mut v: serde_json::Value, campaign_only: bool) -> serde_json::Value {
    let obj = v.as_object_mut().unwrap();
    for timing in ["solver_us", "solver_cpu_us", "budget_misses"] {
        obj.remove(timing);
    }
    if campaign_only {
        for key in [
            "controller",
            "control_effort",
            "fault_mix",
            "perception",
            "tunnel",
        ] {
            obj.remove(key);
        }
    }
    v
}

const RUNS: [&str; 4] = [
    "runs/random_tunnel_001/seed-0001",
    "runs/random_tunnel_001/seed-0002",
    "runs/random_tunnel_002/seed-0001",
    "runs/random_tunnel_002/seed-0002",
];

#[test]
fn random_mixes_repeat_and_the_scenario_file_flies_the_same() {
    let root = scratch("campaign-faults");
    let (a, b) = (root.join("a"), root.join("b"));
    let blockages = ["--tunnel-widths", "2.5,6", "--blockage-probability", "1"];
    campaign(&a, "random", &blockages);
    campaign(&b, "random", &blockages);
    let mut mixes = Vec::new();
    for run in RUNS {
        let ma = read(&a.join(run).join("metrics.json"));
        let mb = read(&b.join(run).join("metrics.json"));
        assert_eq!(
            flight(ma.clone(), false),
            flight(mb, false),
            "{run} differs between reruns"
        );
        let mix = &ma["fault_mix"];
        assert_eq!(mix["mode"], "random", "{run}: {mix}");
        assert!(!mix["families"].as_array().unwrap().is_empty(), "{run}: {mix}");
        assert_eq!(ma["perception"], "planes", "{run}");
        let tunnel = &ma["tunnel"];
        assert_eq!(tunnel["blockage"], "partial", "{run}: {tunnel}");
        let (w, free) = (
            tunnel["width_m"].as_f64().unwrap(),
            tunnel["free_width_m"].as_f64().unwrap(),
        );
        assert!((2.5..=6.0).contains(&w) && free < w, "{run}: {tunnel}");
        assert_eq!(
            std::fs::read_to_string(a.join(run).join("scenario.toml")).unwrap(),
            std::fs::read_to_string(b.join(run).join("scenario.toml")).unwrap()
        );
        mixes.push(mix["keys"].clone());
    }
    // Every job its own mix.
    for i in 0..mixes.len() {
        for j in 0..i {
            assert_ne!(
                mixes[i], mixes[j],
                "{} and {} drew the same mix",
                RUNS[i], RUNS[j]
            );
        }
    }
    // The written scenario flies the campaign's run again.
    for run in [RUNS[0], RUNS[3]] {
        let replay = root.join(format!("replay-{}", run.replace('/', "_")));
        let result = subt()
            .args(["sim", "--scenario"])
            .arg(a.join(run).join("scenario.toml"))
            .arg("--out")
            .arg(&replay)
            .output()
            .unwrap();
        assert!(
            result.status.success(),
            "subt sim failed: {}",
            String::from_utf8_lossy(&result.stderr)
        );
        let campaign_run = flight(read(&a.join(run).join("metrics.json")), true);
        let sim_run = flight(read(&replay.join("metrics.json")), true);
        assert_eq!(
            campaign_run, sim_run,
            "{run}: the replay of scenario.toml differs"
        );
    }
    let _ = std::fs::remove_dir_all(&root);
}

#[test]
fn the_issue_mix_and_no_faults() {
    let root = scratch("campaign-issue-mix");
    let (issue, none) = (root.join("issue"), root.join("none"));
    campaign(&issue, "issue-mix", &["--floor-start"]);
    campaign(&none, "none", &["--perception", "paper-axes"]);
    for run in RUNS {
        let m = read(&issue.join(run).join("metrics.json"));
        let keys = &m["fault_mix"]["keys"];
        assert_eq!(keys["plant"]["thrust_mismatch"], 1.15, "{keys}");
        assert_eq!(keys["sensors"]["lidar"]["latency_s"], 0.1, "{keys}");
        assert!(
            m["faults"]["faults_injected"].as_u64().unwrap() > 0,
            "{run}: no fault injected"
        );
        let toml = std::fs::read_to_string(issue.join(run).join("scenario.toml")).unwrap();
        assert!(toml.contains("thrust_mismatch = 1.15"), "{toml}");
        // --floor-start: the path at the 1 m reference, the take-off from the floor.
        assert!(toml.contains("flight_height_m = 1.0"), "{toml}");
        let start: toml::Table = toml.parse().unwrap();
        assert_eq!(start["start"]["position"][2].as_float(), Some(0.0), "{toml}");
        let m = read(&none.join(run).join("metrics.json"));
        assert_eq!(m["fault_mix"]["mode"], "none");
        assert_eq!(m["perception"], "paper-axes");
        assert_eq!(m["faults"]["faults_injected"], 0, "{run}");
        assert_eq!(m["tunnel"]["blockage"], "none");
    }
    let md = std::fs::read_to_string(issue.join("campaign.md")).unwrap();
    assert!(
        md.contains("## Fault campaign") && md.contains("4 with the issue's mix"),
        "{md}"
    );
    assert!(issue.join("campaign_clearance.png").is_file());
    let _ = std::fs::remove_dir_all(&root);
}
