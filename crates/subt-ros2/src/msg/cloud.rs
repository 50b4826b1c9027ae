//! `sensor_msgs/PointCloud2` and `sensor_msgs/PointField`, fields in the order of their
//! `.msg` files. The cloud's `data` (`uint8[]`, often 0.5 MB) is a [`ByteSeq`]: read in one
//! piece where the CDR deserializer offers it (RustDDS's `cdr-encoding` 0.11 does), byte by
//! byte otherwise; written as a CDR `sequence<uint8>`.

use serde::de::{SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::common::Header;

/// `PointField.datatype` of a 32-bit float.
pub const POINT_FIELD_FLOAT32: u8 = 7;

/// `sensor_msgs/PointField`: one field of a point (`x`, `y`, `z`, `intensity`, ...).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointField {
    /// Name (`x`).
    pub name: String,
    /// Byte offset from the start of the point.
    pub offset: u32,
    /// 1 INT8, 2 UINT8, 3 INT16, 4 UINT16, 5 INT32, 6 UINT32, 7 FLOAT32, 8 FLOAT64.
    pub datatype: u8,
    /// Elements in the field (1 for a scalar).
    pub count: u32,
}

/// `sensor_msgs/PointCloud2`: `height` rows of `width` points (`height` 1: unorganized),
/// each `point_step` bytes, rows `row_step` bytes apart in `data`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointCloud2 {
    /// Header (the sensor's frame).
    pub header: Header,
    /// Rows.
    pub height: u32,
    /// Points per row.
    pub width: u32,
    /// The fields of a point.
    pub fields: Vec<PointField>,
    /// Whether `data` is big-endian.
    pub is_bigendian: bool,
    /// Bytes per point.
    pub point_step: u32,
    /// Bytes per row.
    pub row_step: u32,
    /// The points.
    pub data: ByteSeq,
    /// No invalid (NaN) points.
    pub is_dense: bool,
}

/// A CDR `sequence<uint8>` held as bytes.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ByteSeq(pub Vec<u8>);

impl Serialize for ByteSeq {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.0.len()))?;
        for b in &self.0 {
            seq.serialize_element(b)?;
        }
        seq.end()
    }
}

impl<'de> Deserialize<'de> for ByteSeq {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ByteSeq;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a sequence of bytes")
            }
            fn visit_bytes<E: serde::de::Error>(self, v: &[u8]) -> Result<ByteSeq, E> {
                Ok(ByteSeq(v.to_vec()))
            }
            fn visit_byte_buf<E: serde::de::Error>(self, v: Vec<u8>) -> Result<ByteSeq, E> {
                Ok(ByteSeq(v))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<ByteSeq, A::Error> {
                // the length is the sender's word: cap what it reserves
                let mut v = Vec::with_capacity(a.size_hint().unwrap_or(0).min(1 << 20));
                while let Some(b) = a.next_element::<u8>()? {
                    v.push(b);
                }
                Ok(ByteSeq(v))
            }
        }
        d.deserialize_byte_buf(V)
    }
}
