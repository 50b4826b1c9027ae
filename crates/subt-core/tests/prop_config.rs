//! Bad input at the settings door (`Settings::from_toml_str`, the `--config` file and a
//! scenario's `[controller]`): arbitrary text never panics; the default file with one value
//! replaced by an arbitrary one is either accepted, and then builds a navigator whose step
//! is finite, or rejected with an error that names the key; an unknown key is named too.
//! `PROPTEST_CASES` raises the case counts.

use proptest::prelude::*;
use subt_core::navigator::{Navigator, References, StepInput};
use subt_core::testing::scan360;
use subt_core::Settings;

fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // failing inputs are kept as named regression cases in the tests, not in files
    c.failure_persistence = None;
    c
}

/// Every leaf `(path, value)` of a TOML table, arrays counted as leaves.
fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => leaves(t, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

fn set(table: &mut toml::Table, path: &str, value: toml::Value) {
    let mut parts: Vec<&str> = path.split('.').collect();
    let last = parts.pop().unwrap();
    let mut t = table;
    for p in parts {
        t = t.get_mut(p).and_then(toml::Value::as_table_mut).unwrap();
    }
    t.insert(last.to_string(), value);
}

/// A replacement value: the old one scaled or shifted (often still valid), or any
/// number, string, boolean or array.
fn value(old: toml::Value) -> impl Strategy<Value = toml::Value> {
    let scaled = {
        let old = old.clone();
        (-3.0f64..3.0).prop_map(move |k| match &old {
            toml::Value::Float(f) => toml::Value::Float(f * k),
            toml::Value::Integer(i) => toml::Value::Integer((*i as f64 * k) as i64),
            other => other.clone(),
        })
    };
    prop_oneof![
        3 => scaled,
        1 => any::<f64>().prop_map(toml::Value::Float),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(-1e300), Just(0.0), Just(-0.0)]
            .prop_map(toml::Value::Float),
        1 => any::<i64>().prop_map(toml::Value::Integer),
        1 => "[a-z_-]{0,12}".prop_map(toml::Value::String),
        1 => any::<bool>().prop_map(toml::Value::Boolean),
        1 => prop::collection::vec(-100.0f64..100.0, 0..6)
            .prop_map(|v| toml::Value::Array(v.into_iter().map(toml::Value::Float).collect())),
    ]
}

/// One replaced key of the defaults: `(path, new file text)`.
fn mutated() -> impl Strategy<Value = (String, String)> {
    let table: toml::Table = toml::from_str(&Settings::default().to_toml_string()).unwrap();
    let mut all = Vec::new();
    leaves(&table, "", &mut all);
    (0..all.len()).prop_flat_map(move |i| {
        let (path, old) = all[i].clone();
        let table = table.clone();
        value(old).prop_map(move |v| {
            let mut t = table.clone();
            set(&mut t, &path, v);
            (path.clone(), toml::to_string(&t).unwrap())
        })
    })
}

/// The settings fly one step: the command is finite.
fn one_step(s: &Settings) {
    let mut nav = Navigator::new(s).expect("validated settings build a navigator");
    let scan = scan360();
    let input = StepInput {
        ages: Default::default(),
        scan: Some(&scan),
        cloud: None,
        range_up: None,
        yaw_rate_rps: 0.0,
        estimate: Some([1.0, 0.3, 0.0, 0.0, 0.0, 0.0]),
        references: References {
            altitude_m: 1.0,
            vx_mps: 0.5,
            vy_mps: 0.0,
            direction_hint_rad: None,
        },
    };
    let c = nav.step(&input, s.ocp.sample_time_s).command;
    assert!(
        [c.roll_rad, c.pitch_rad, c.thrust_mps2, c.yaw_rate_rps]
            .iter()
            .all(|v| v.is_finite()),
        "{c:?}"
    );
}

proptest! {
    #![proptest_config(config(64))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = Settings::from_toml_str(&text);
    }

    #[test]
    fn one_bad_value_is_accepted_and_flies_or_named((path, text) in mutated()) {
        match Settings::from_toml_str(&text) {
            Ok(s) => {
                // solver.open needs the generated solver; keep to the fast in-crate backends
                if s.solver.backend == subt_core::solver::SolverBackend::Sqp {
                    one_step(&s);
                } else {
                    Navigator::new(&s).expect("validated settings build a navigator");
                }
            }
            Err(e) => {
                let leaf = path.rsplit('.').next().unwrap();
                let msg = e.to_string();
                prop_assert!(msg.contains(leaf), "error for `{path}` does not name it: {msg}");
            }
        }
    }

    #[test]
    fn unknown_keys_are_named(section in 0usize..7, key in "[a-z]{3,10}_zz") {
        let sections = ["model", "ocp", "solver", "perception", "heading", "estimator", "navigator"];
        let text = format!("[{}]\n{key} = 1\n", sections[section]);
        let e = Settings::from_toml_str(&text).expect_err("unknown key accepted");
        prop_assert!(e.to_string().contains(&key), "{e}");
    }
}
