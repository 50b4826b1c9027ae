//! Bad input at the scenario parser (`Scenario::from_toml_str`, `subt sim --scenario FILE`):
//! arbitrary text never panics; a shipped scenario, written out in full, with one value
//! replaced by an arbitrary one is either accepted (and validates) or rejected with an error
//! that names the key. `PROPTEST_CASES` raises the case counts.

use std::path::Path;

use proptest::prelude::*;
use subt_core::Settings;
use subt_sim::runner::{shipped_scenario, Scenario};

fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // failing inputs are kept as named regression cases in the tests, not in files
    c.failure_persistence = None;
    c
}

fn parse(text: &str) -> Result<Scenario, subt_sim::SimError> {
    Scenario::from_toml_str(
        text,
        "prop",
        "prop.toml",
        Path::new("/nonexistent"),
        &Settings::default(),
    )
}

/// Every leaf `(path, value)` of a TOML table, arrays (and arrays of tables) as leaves.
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

fn value(old: toml::Value) -> impl Strategy<Value = toml::Value> {
    let scaled = (-3.0f64..3.0).prop_map(move |k| match &old {
        toml::Value::Float(f) => toml::Value::Float(f * k),
        toml::Value::Integer(i) => toml::Value::Integer((*i as f64 * k) as i64),
        other => other.clone(),
    });
    prop_oneof![
        3 => scaled,
        1 => any::<f64>().prop_map(toml::Value::Float),
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(-1e300), Just(0.0)].prop_map(toml::Value::Float),
        1 => any::<i64>().prop_map(toml::Value::Integer),
        1 => "[a-z_]{0,10}".prop_map(toml::Value::String),
        1 => any::<bool>().prop_map(toml::Value::Boolean),
        1 => prop::collection::vec(-50.0f64..50.0, 0..5)
            .prop_map(|v| toml::Value::Array(v.into_iter().map(toml::Value::Float).collect())),
    ]
}

fn mutated() -> impl Strategy<Value = (String, String)> {
    let full = shipped_scenario("paper_tunnel_6x4")
        .expect("shipped")
        .to_toml_string()
        .unwrap();
    let table: toml::Table = toml::from_str(&full).unwrap();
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

proptest! {
    #![proptest_config(config(96))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
        let _ = parse(&text);
    }

    #[test]
    fn one_bad_value_is_accepted_or_named((path, text) in mutated()) {
        match parse(&text) {
            Ok(s) => prop_assert!(s.validate("prop.toml").is_ok()),
            Err(e) => {
                let leaf = path.rsplit('.').next().unwrap();
                let msg = e.to_string();
                prop_assert!(msg.contains(leaf), "error for `{}` does not name it: {}", path, msg);
            }
        }
    }
}

/// Found by this property test: a cross-section too small for the roughness, or too large
/// for the profile spacing, was blamed on `roughness.amplitude_m` or `profile_spacing_m`
/// alone; the errors now name the cross-section's fields too.
#[test]
fn cross_field_limits_name_both_keys() {
    let full = shipped_scenario("paper_tunnel_6x4")
        .unwrap()
        .to_toml_string()
        .unwrap();
    let mut table: toml::Table = toml::from_str(&full).unwrap();
    for (key, v) in [("width_m", 0.06), ("height_m", 0.04), ("height_m", 1e4)] {
        let mut t = table.clone();
        set(
            &mut t,
            &format!("world.tunnel.cross_section.{key}"),
            toml::Value::Float(v),
        );
        let e = parse(&toml::to_string(&t).unwrap()).expect_err("accepted");
        assert!(e.to_string().contains(key), "{key} = {v}: {e}");
    }
    set(
        &mut table,
        "world.tunnel.ring_spacing_m",
        toml::Value::Float(1e-9),
    );
    let e = parse(&toml::to_string(&table).unwrap()).expect_err("accepted");
    assert!(e.to_string().contains("ring_spacing_m"), "{e}");
}
