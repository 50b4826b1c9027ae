//! `sensor_msgs/PointCloud2` decoding (`subt_ros2::cloud`): the same points from either
//! byte order and any field offsets, padded rows, NaN points skipped; each malformed layout
//! rejected with an error naming the field; arbitrary messages (random fields, steps and
//! lengths) and arbitrary CDR bytes never panic; the message survives a CDR round trip.

use proptest::prelude::*;
use subt_ros2::bag::cdr::{decode, encode};
use subt_ros2::cloud::{CloudDecoder, CloudMsgError};
use subt_ros2::msg::{ByteSeq, Header, PointCloud2, PointField, POINT_FIELD_FLOAT32};

fn f32_field(name: &str, offset: u32) -> PointField {
    PointField {
        name: name.into(),
        offset,
        datatype: POINT_FIELD_FLOAT32,
        count: 1,
    }
}

/// A `height x width` cloud of `pts` with x y z at `offsets`, `step`-byte points and rows
/// padded by `pad` bytes, in the byte order asked for.
fn make(pts: &[[f32; 3]], width: u32, offsets: [u32; 3], step: u32, pad: u32, big: bool) -> PointCloud2 {
    let height = pts.len() as u32 / width;
    let row_step = width * step + pad;
    let mut data = vec![0xAB; (height * row_step) as usize];
    for (i, p) in pts.iter().enumerate() {
        let (row, col) = (i as u32 / width, i as u32 % width);
        for (c, o) in p.iter().zip(offsets) {
            let at = (row * row_step + col * step + o) as usize;
            let b = if big { c.to_be_bytes() } else { c.to_le_bytes() };
            data[at..at + 4].copy_from_slice(&b);
        }
    }
    PointCloud2 {
        header: Header::new(1.0, "os_sensor"),
        height,
        width,
        fields: vec![
            f32_field("intensity", 12),
            f32_field("z", offsets[2]),
            f32_field("x", offsets[0]),
            f32_field("y", offsets[1]),
        ],
        is_bigendian: big,
        point_step: step,
        row_step,
        data: ByteSeq(data),
        is_dense: false,
    }
}

fn points(n: usize) -> Vec<[f32; 3]> {
    (0..n)
        .map(|i| {
            if i % 7 == 3 {
                [f32::NAN, 1.0, 2.0]
            } else if i % 11 == 5 {
                [0.0; 3]
            } else {
                [i as f32 * 0.25, -(i as f32) * 0.5, 1.0 / (1.0 + i as f32)]
            }
        })
        .collect()
}

#[test]
fn either_byte_order_and_any_offsets_give_the_points() {
    let pts = points(4 * 64);
    let kept: Vec<[f32; 3]> = pts.iter().copied().filter(|p| !p[0].is_nan()).collect();
    for (offsets, step, pad) in [([0, 4, 8], 16, 0), ([0, 4, 8], 48, 16), ([20, 4, 40], 44, 3)] {
        for big in [false, true] {
            let msg = make(&pts, 64, offsets, step, pad, big);
            let mut dec = CloudDecoder::new(pts.len());
            let d = dec.decode(&msg).unwrap();
            assert_eq!(
                dec.points_m(),
                &kept[..],
                "offsets {offsets:?} step {step} big {big}"
            );
            assert_eq!(d.points, kept.len());
            assert_eq!(d.nan_points, pts.len() - kept.len());
            // after a CDR round trip (the bag's encoder)
            let back: PointCloud2 = decode(&encode(&msg).unwrap()).unwrap();
            assert_eq!(back, msg);
        }
    }
}

#[test]
fn malformed_clouds_are_rejected_naming_the_field() {
    let pts = points(2 * 16);
    let good = make(&pts, 16, [0, 4, 8], 16, 0, false);
    let mut dec = CloudDecoder::new(1000);
    assert!(dec.decode(&good).is_ok());
    let cases: Vec<(PointCloud2, &str)> = vec![
        (
            PointCloud2 {
                fields: good.fields.iter().filter(|f| f.name != "y").cloned().collect(),
                ..good.clone()
            },
            "no `y` field",
        ),
        (
            PointCloud2 {
                fields: vec![
                    f32_field("x", 0),
                    f32_field("y", 4),
                    PointField {
                        datatype: 8,
                        ..f32_field("z", 8)
                    },
                ],
                ..good.clone()
            },
            "`z` has datatype 8",
        ),
        (
            PointCloud2 {
                fields: vec![f32_field("x", 0), f32_field("y", 4), f32_field("z", 13)],
                ..good.clone()
            },
            "`z` at offset 13 does not fit in point_step 16",
        ),
        (
            PointCloud2 {
                row_step: 16 * 16 - 1,
                ..good.clone()
            },
            "PointCloud2.row_step 255",
        ),
        (
            PointCloud2 {
                data: ByteSeq(good.data.0[..good.data.0.len() - 1].to_vec()),
                ..good.clone()
            },
            "PointCloud2.data has 511 bytes",
        ),
        (
            PointCloud2 {
                height: 100,
                ..good.clone()
            },
            "onboard.cloud_max_points = 1000",
        ),
    ];
    for (msg, names) in cases {
        let e = dec.decode(&msg).unwrap_err();
        assert!(e.to_string().contains(names), "{names}: {e}");
        assert!(dec.points_m().is_empty(), "a rejected cloud leaves no points");
    }
    assert_eq!(
        dec.decode(&PointCloud2 {
            fields: vec![],
            ..good
        }),
        Err(CloudMsgError::MissingField("x"))
    );
}

fn any_cloud() -> impl Strategy<Value = PointCloud2> {
    let field = (
        prop_oneof![
            Just("x".to_string()),
            Just("y".to_string()),
            Just("z".to_string()),
            Just("i".to_string())
        ],
        prop_oneof![0u32..64, Just(u32::MAX - 2)],
        prop_oneof![Just(7u8), 0u8..10],
        prop_oneof![Just(1u32), 0u32..3],
    )
        .prop_map(|(name, offset, datatype, count)| PointField {
            name,
            offset,
            datatype,
            count,
        });
    (
        prop_oneof![0u32..8, Just(u32::MAX)],
        prop_oneof![0u32..64, Just(u32::MAX)],
        prop::collection::vec(field, 0..6),
        any::<bool>(),
        prop_oneof![0u32..64, Just(u32::MAX)],
        prop_oneof![0u32..2048, Just(u32::MAX)],
        prop::collection::vec(any::<u8>(), 0..4096),
    )
        .prop_map(
            |(height, width, fields, is_bigendian, point_step, row_step, data)| PointCloud2 {
                header: Header::default(),
                height,
                width,
                fields,
                is_bigendian,
                point_step,
                row_step,
                data: ByteSeq(data),
                is_dense: false,
            },
        )
}

proptest! {
    #[test]
    fn arbitrary_clouds_never_panic(msg in any_cloud()) {
        let mut dec = CloudDecoder::new(4096);
        if let Ok(d) = dec.decode(&msg) {
            let n = u64::from(msg.width) * u64::from(msg.height);
            prop_assert_eq!((d.points + d.nan_points) as u64, n);
            prop_assert!(dec.points_m().iter().all(|p| p.iter().all(|c| !c.is_nan())));
        }
    }

    #[test]
    fn arbitrary_cdr_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        if let Ok(msg) = decode::<PointCloud2>(&bytes) {
            let _ = CloudDecoder::new(1 << 16).decode(&msg);
        }
    }
}
