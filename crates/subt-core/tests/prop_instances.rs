//! Bad input at the instance reader (`subt_core::instances::parse`, `subt solve`'s input):
//! arbitrary text never panics; a shipped instance with one field replaced by an arbitrary
//! JSON value is either accepted with finite parameters or rejected with an error that names
//! the field. `PROPTEST_CASES` raises the case count.

use proptest::prelude::*;
use serde_json::{json, Value};
use subt_core::instances::{parse, InstanceError};
use subt_core::testing::anchors_path;

fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // failing inputs are kept as named regression cases in the tests, not in files
    c.failure_persistence = None;
    c
}

const FIELDS: [&str; 7] = ["id", "x0", "z_r", "vx_r", "vy_r", "u_prev", "d_s"];

fn first_instance() -> Value {
    let text = std::fs::read_to_string(anchors_path("instances.json")).unwrap();
    let root: Value = serde_json::from_str(&text).unwrap();
    root["instances"][0].clone()
}

fn json_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_filter("JSON numbers are finite", |f| f.is_finite())
            .prop_map(|f| json!(f)),
        any::<i64>().prop_map(|i| json!(i)),
        "\\PC{0,8}".prop_map(Value::String),
        prop::collection::vec(
            prop_oneof![(-1e3f64..1e3).prop_map(|f| json!(f)), Just(Value::Null)],
            0..14
        )
        .prop_map(Value::Array),
        Just(json!({"a": 1})),
    ]
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,120}") {
        let _ = parse(&text);
        let _ = subt_core::instances::parse_planes(&text);
    }

    #[test]
    fn one_bad_field_is_finite_or_named(field in 0usize..FIELDS.len(), v in json_value(), drop in any::<bool>()) {
        let mut inst = first_instance();
        let name = FIELDS[field];
        if drop {
            inst.as_object_mut().unwrap().remove(name);
        } else {
            inst[name] = v;
        }
        let text = json!({ "instances": [inst] }).to_string();
        match parse(&text) {
            Ok(list) => {
                prop_assert_eq!(list.len(), 1);
                prop_assert!(list[0].params.first_non_finite().is_none(), "{:?}", list[0].params);
            }
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains(name), "error does not name `{}`: {}", name, msg);
                if let InstanceError::Field { field, .. } = &e {
                    prop_assert_eq!(field.as_str(), name);
                }
            }
        }
    }
}
