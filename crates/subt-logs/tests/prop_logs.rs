//! Bad input at the log readers (`subt replay --carmen/--csv`): arbitrary text never panics;
//! a valid CARMEN `FLASER` log or CSV scan log with one token replaced by an arbitrary one is
//! either accepted, every scan interpretable, or rejected with an error that names the line
//! and the field; the CSV writer's output reads back as written. `PROPTEST_CASES` raises the
//! case counts.

use proptest::prelude::*;
use subt_logs::{
    parse_carmen, parse_csv_scans, write_csv_scans, CarmenOptions, LaserScan, LoggedScan, Pose2, RangeReading,
};

fn config(cases: u32) -> ProptestConfig {
    let mut c = ProptestConfig::default();
    if std::env::var_os("PROPTEST_CASES").is_none() {
        c.cases = cases;
    }
    // failing inputs are kept as named regression cases in the tests, not in files
    c.failure_persistence = None;
    c
}

/// A token a corrupted file may hold instead of a good one.
fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        Just(String::new()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e999".to_string()),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("18446744073709551616".to_string()),
        any::<f64>().prop_map(|f| f.to_string()),
        any::<i64>().prop_map(|i| i.to_string()),
        "[a-zA-Z#,. ]{1,6}",
    ]
}

fn flaser_log() -> impl Strategy<Value = Vec<Vec<String>>> {
    prop::collection::vec(
        (1usize..40).prop_flat_map(|n| {
            (
                prop::collection::vec(0.1f64..80.0, n),
                prop::collection::vec(-10.0f64..10.0, 6),
            )
                .prop_map(move |(ranges, pose)| {
                    let mut t = vec!["FLASER".to_string(), n.to_string()];
                    t.extend(ranges.iter().map(|r| format!("{r:.2}")));
                    t.extend(pose.iter().map(|p| format!("{p:.3}")));
                    t.extend(["1000.5".into(), "host".into(), "0.25".into()]);
                    t
                })
        }),
        1..6,
    )
}

fn check_scans(scans: &[LoggedScan]) -> Result<(), TestCaseError> {
    for s in scans {
        prop_assert!(
            s.scan.validate().is_ok(),
            "accepted an uninterpretable scan: {:?}",
            s.scan
        );
        prop_assert!(s.time_s.is_none_or(f64::is_finite));
        if let Some(p) = s.pose {
            prop_assert!(p.x_m.is_finite() && p.y_m.is_finite() && p.yaw_rad.is_finite());
        }
    }
    Ok(())
}

fn csv_scan() -> impl Strategy<Value = LoggedScan> {
    (
        prop::collection::vec(
            prop_oneof![0.05f64..30.0, Just(f64::INFINITY), Just(f64::NAN), Just(0.0)],
            1..30,
        ),
        proptest::option::of(0.0f64..100.0),
        proptest::option::of((-5.0f64..5.0, -5.0f64..5.0, -3.0f64..3.0)),
        proptest::option::of(-1.0f64..1.0),
        proptest::option::of(0.1f64..5.0),
    )
        .prop_map(|(ranges, time_s, pose, yaw_rate_rps, up)| LoggedScan {
            line: 0,
            time_s,
            pose: pose.map(|(x_m, y_m, yaw_rad)| Pose2 { x_m, y_m, yaw_rad }),
            yaw_rate_rps,
            upward: up.map(|range_m| RangeReading {
                range_m,
                range_min_m: 0.05,
                range_max_m: 8.0,
            }),
            scan: LaserScan {
                angle_min_rad: -1.5,
                angle_increment_rad: 0.1,
                range_min_m: 0.05,
                range_max_m: 30.0,
                ranges,
            },
        })
}

proptest! {
    #![proptest_config(config(128))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}", flaser in any::<bool>()) {
        let text = if flaser { format!("FLASER {text}") } else { text };
        let _ = parse_carmen(&text, &CarmenOptions::default());
        let _ = parse_csv_scans(&text);
    }

    #[test]
    fn carmen_one_bad_token_is_read_or_named(
        log in flaser_log(),
        pick in any::<prop::sample::Index>(),
        bad in token(),
        drop in any::<bool>(),
    ) {
        let mut lines = log;
        let li = pick.index(lines.len());
        let ti = 1 + pick.index(lines[li].len() - 1);
        if drop {
            lines[li].remove(ti);
        } else {
            lines[li][ti] = bad;
        }
        let text: String = lines.iter().map(|l| l.join(" ") + "\n").collect();
        match parse_carmen(&text, &CarmenOptions::default()) {
            Ok(log) => check_scans(&log.log.scans)?,
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(
                    msg.contains(&format!("line {}, field `", li + 1)) || msg.contains("option `range_max_m`"),
                    "{}", msg
                );
            }
        }
    }

    #[test]
    fn csv_round_trips_and_one_bad_cell_is_read_or_named(
        scans in prop::collection::vec(csv_scan(), 1..5),
        pick in any::<prop::sample::Index>(),
        bad in token(),
    ) {
        let mut out = Vec::new();
        write_csv_scans(&scans, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let back = parse_csv_scans(&text).expect("the writer's output reads back");
        prop_assert_eq!(back.scans.len(), scans.len());
        for (a, b) in back.scans.iter().zip(&scans) {
            prop_assert_eq!(a.time_s, b.time_s);
            prop_assert_eq!(a.pose, b.pose);
            prop_assert_eq!(a.scan.ranges.len(), b.scan.ranges.len());
        }
        // corrupt one cell of a data line
        let mut lines: Vec<Vec<String>> = text.lines().map(|l| l.split(',').map(str::to_string).collect()).collect();
        let data: Vec<usize> = (0..lines.len()).filter(|i| !lines[*i][0].starts_with('#') && !lines[*i][0].starts_with("t_s")).collect();
        let li = data[pick.index(data.len())];
        let ci = pick.index(lines[li].len());
        lines[li][ci] = bad;
        let text: String = lines.iter().map(|l| l.join(",") + "\n").collect();
        match parse_csv_scans(&text) {
            Ok(log) => check_scans(&log.scans)?,
            Err(e) => {
                let msg = e.to_string();
                prop_assert!(msg.contains(&format!("line {}, field `", li + 1)), "{}", msg);
            }
        }
    }
}
