//! The altitude reference shaping removes the steady altitude offset of a thrust mismatch
//! (the OCP's hover is `T = g`): with 5 % too much or too little thrust the vehicle still
//! cruises at the reference, and without the shaping (the paper's loop) it does not. Beyond
//! a few per cent the thrust-effectiveness estimate (`navigator/thrust_scale.rs`) takes over:
//! with 30 % too much or too little the cruise is still at the reference; with the estimate
//! off, 15 % flies the vehicle a metre high (and the integrator's limit cannot bring it down).

mod support;
use support::{repo_root, scratch, subt};

/// Flies the 6 x 4 m tunnel trial (60 s) with `extra` appended to its scenario file and
/// returns the mean and extremes of the true altitude in cruise after 20 s.
fn cruise_altitude(tag: &str, extra: &str) -> (f64, f64, f64) {
    let dir = scratch(tag);
    let base = std::fs::read_to_string(repo_root().join("scenarios/paper_tunnel_6x4.toml")).unwrap();
    let scenario = dir.join("scenario.toml");
    std::fs::write(&scenario, format!("{base}\n{extra}\n")).unwrap();
    let out = subt()
        .args(["sim", "--quiet", "--duration", "60", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(dir.join("run"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let log = std::fs::read_to_string(dir.join("run/log.csv")).unwrap();
    let mut lines = log.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (t, z, phase) = (col("t_s"), col("z_m"), col("mission_phase"));
    let zs: Vec<f64> = lines
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|f| f[phase] == "cruise" && f[t].parse::<f64>().unwrap() > 20.0)
        .map(|f| f[z].parse().unwrap())
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(zs.len() > 100, "{tag}: only {} cruise rows", zs.len());
    let mean = zs.iter().sum::<f64>() / zs.len() as f64;
    let (lo, hi) = zs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(*v), b.max(*v))
    });
    (mean, lo, hi)
}

/// Each mismatch cruises at the 1 m reference: mean within 3 cm, extremes within 10 cm.
fn assert_cruises_at_the_reference(tag: &str, mismatches: [f64; 2]) {
    for mismatch in mismatches {
        let (mean, lo, hi) = cruise_altitude(
            &format!("{tag}{mismatch}"),
            &format!("[plant]\nthrust_mismatch = {mismatch}"),
        );
        eprintln!("mismatch {mismatch}: cruise altitude {mean:.3} m ({lo:.3}..{hi:.3})");
        assert!(
            (mean - 1.0).abs() < 0.03,
            "mismatch {mismatch}: cruise altitude {mean:.3} m (ref 1 m)"
        );
        assert!(
            lo > 0.9 && hi < 1.1,
            "mismatch {mismatch}: altitude {lo:.3}..{hi:.3} m"
        );
    }
}

#[test]
fn a_five_percent_thrust_mismatch_leaves_no_altitude_offset() {
    assert_cruises_at_the_reference("", [1.05, 0.95]);
}

#[test]
fn a_thirty_percent_thrust_mismatch_is_learned() {
    assert_cruises_at_the_reference("learn-", [1.3, 0.7]);
}

#[test]
fn without_the_thrust_estimate_fifteen_percent_flies_high() {
    let extra = "[plant]\nthrust_mismatch = 1.15\n[controller.navigator]\nthrust_scale_time_constant_s = 0.0";
    let (mean, _, _) = cruise_altitude("no-estimate", extra);
    assert!(
        mean > 1.5,
        "without the estimate 15 % extra thrust should fly high, flew {mean:.3} m"
    );
}

#[test]
fn without_the_shaping_the_offset_is_there() {
    let extra = "[plant]\nthrust_mismatch = 1.05\n[controller.navigator]\naltitude_integral_gain_per_s = 0.0";
    let (mean, _, _) = cruise_altitude("off", extra);
    assert!(
        mean > 1.3,
        "the paper's loop should fly high with 5 % extra thrust, flew {mean:.3} m"
    );
}
