//! The CDR layouts of every message type of `crates/subt-ros2/src/msg/` against an
//! independent definition: Python `rosbags`' own ROS 2 Humble and Jazzy typestores
//! (`mavros_msgs` from MAVROS's `.msg` text), through `tests/py/check_layouts.py`. Each
//! message, with fields set to odd sizes and values so that a missing, extra or misordered
//! field shifts the alignment, must deserialize there and serialize back to the same bytes.
//! Skips without Python `rosbags`, except with CI=true.

use std::process::Command;

use serde::Serialize;
use subt_ros2::bag::cdr::encode;
use subt_ros2::msg::*;

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn case<M: Serialize + RosType>(store: &str, m: &M) -> serde_json::Value {
    serde_json::json!({"type": M::ros_name(), "store": store, "hex": hex(&encode(m).unwrap())})
}

fn header() -> Header {
    Header::new(1234.5, "odd")
}

fn marker() -> Marker {
    Marker {
        header: header(),
        ns: "ns1".into(),
        id: 7,
        r#type: 1,
        pose: Pose {
            position: Vector3::from_array([1.0, 2.0, 3.0]),
            ..Pose::default()
        },
        scale: Vector3::from_array([0.1, 0.2, 0.3]),
        color: ColorRgba {
            r: 1.0,
            g: 0.5,
            b: 0.25,
            a: 0.75,
        },
        frame_locked: true,
        points: vec![Vector3::from_array([4.0, 5.0, 6.0])],
        colors: vec![ColorRgba::default()],
        text: "t".into(),
        mesh_resource: "m2".into(),
        mesh_use_embedded_materials: true,
        ..Marker::default()
    }
}

#[test]
fn every_layout_matches_rosbags_definitions() {
    let ok = Command::new("python3")
        .args(["-c", "import rosbags.typesys"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var("CI").as_deref() != Ok("true"),
            "CI=true and Python rosbags is not installed (tools/ci_python.sh)"
        );
        eprintln!("SKIPPED: Python rosbags is not installed");
        return;
    }
    let range = RangeHumble {
        header: header(),
        radiation_type: 1,
        field_of_view: 0.1,
        min_range: 0.2,
        max_range: 8.0,
        range: 1.5,
    };
    let scan = LaserScan {
        header: header(),
        angle_min: -1.0,
        angle_max: 1.0,
        angle_increment: 0.5,
        range_min: 0.1,
        range_max: 9.0,
        ranges: vec![1.0, 2.0, f32::INFINITY, 3.0, 4.0],
        intensities: vec![7.0],
        ..LaserScan::default()
    };
    let mut textured = marker();
    textured.texture_resource = "tx".into();
    textured.texture.format = "png".into();
    textured.texture.data = vec![1, 2, 3];
    textured.uv_coordinates = vec![UvCoordinate { u: 0.5, v: 0.25 }];
    textured.mesh_file.filename = "f.stl".into();
    let imu = Imu {
        header: header(),
        orientation: Quaternion {
            x: 0.1,
            y: 0.2,
            z: 0.3,
            w: 0.9,
        },
        orientation_covariance: [1.0; 9],
        angular_velocity: Vector3::from_array([0.1, 0.2, 0.3]),
        linear_acceleration: Vector3::from_array([0.0, 0.0, 9.81]),
        ..Imu::default()
    };
    let pose = Pose {
        position: Vector3::from_array([1.0, 2.0, 3.0]),
        ..Pose::default()
    };
    let cloud = PointCloud2 {
        header: header(),
        height: 1,
        width: 3,
        fields: vec![
            PointField {
                name: "x".into(),
                offset: 0,
                datatype: POINT_FIELD_FLOAT32,
                count: 1,
            },
            PointField {
                name: "ring".into(),
                offset: 4,
                datatype: 4,
                count: 1,
            },
        ],
        is_bigendian: false,
        point_step: 6,
        row_step: 18,
        data: ByteSeq((0..18).collect()),
        is_dense: true,
    };
    let mut cases = vec![
        case("humble", &range),
        case("jazzy", &RangeJazzy::from(range.clone())),
    ];
    for store in ["humble", "jazzy"] {
        cases.extend([
            case(
                store,
                &MarkerArray {
                    markers: vec![marker(), textured.clone()],
                },
            ),
            case(store, &scan),
            case(store, &cloud),
            case(store, &imu),
            case(
                store,
                &TwistStamped {
                    header: header(),
                    twist: Twist {
                        linear: Vector3::from_array([0.3, 0.0, 0.1]),
                        angular: Vector3::from_array([0.0, 0.0, 0.5]),
                    },
                },
            ),
            case(
                store,
                &StringMsg {
                    data: "return".into(),
                },
            ),
            case(
                store,
                &MavrosState {
                    header: header(),
                    connected: true,
                    armed: true,
                    guided: false,
                    manual_input: true,
                    mode: "OFFBOARD".into(),
                    system_status: 4,
                },
            ),
            case(
                store,
                &AttitudeTarget {
                    header: header(),
                    type_mask: 3,
                    orientation: Quaternion::default(),
                    body_rate: Vector3::from_array([0.0, 0.0, 0.2]),
                    thrust: 0.5,
                },
            ),
            case(
                store,
                &DiagnosticArray {
                    header: header(),
                    status: vec![DiagnosticStatus {
                        level: 1,
                        name: "subt: navigator".into(),
                        message: "m".into(),
                        hardware_id: "hw".into(),
                        values: vec![KeyValue {
                            key: "k".into(),
                            value: "vv".into(),
                        }],
                    }],
                },
            ),
            case(
                store,
                &Odometry {
                    header: header(),
                    child_frame_id: "base_link".into(),
                    pose: (pose, [[0.5; 6]; 6]),
                    twist: (Twist::default(), [[0.25; 6]; 6]),
                },
            ),
            case(
                store,
                &TfMessage {
                    transforms: vec![TransformStamped {
                        header: header(),
                        child_frame_id: "b".into(),
                        transform: Transform::default(),
                    }],
                },
            ),
            case(
                store,
                &PathMsg {
                    header: header(),
                    poses: vec![PoseStamped {
                        header: header(),
                        pose,
                    }],
                },
            ),
        ]);
    }
    // the check can fail: Jazzy's Range (with `variance`) is not Humble's
    let mut wrong = case("humble", &RangeJazzy::from(range.clone()));
    wrong["label"] = serde_json::json!("wrong");
    cases.push(wrong);
    let dir = std::env::temp_dir().join(format!("subt-ros2-layouts-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let input = dir.join("cases.json");
    std::fs::write(&input, serde_json::to_string(&cases).unwrap()).unwrap();
    let script = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_layouts.py");
    let out = Command::new("timeout")
        .args(["120", "python3"])
        .arg(script)
        .arg(&input)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let result: serde_json::Map<String, serde_json::Value> = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result.len(), cases.len(), "{result:?}");
    for (k, v) in &result {
        if k == "wrong" {
            assert_ne!(
                v,
                &serde_json::Value::Bool(true),
                "a Jazzy Range must not pass as Humble's"
            );
        } else {
            assert_eq!(v, &serde_json::Value::Bool(true), "{k}: {v}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
