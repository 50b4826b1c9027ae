//! CDR as rosbag2 stores a message: a 4-byte encapsulation header (`00 01 00 00`: plain CDR,
//! little endian; `00 00`: big endian) and the CDR body (XCDR1, alignment from the body's
//! start), via `cdr-encoding`, the serializer RustDDS uses.

use byteorder::{BigEndian, LittleEndian};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// Encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Serializes `m` as rosbag2 stores it (little endian).
pub fn encode<T: Serialize>(m: &T) -> anyhow::Result<Vec<u8>> {
    let body =
        cdr_encoding::to_vec::<T, LittleEndian>(m).map_err(|e| anyhow::anyhow!("CDR encoding: {e}"))?;
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(&body);
    Ok(out)
}

/// Deserializes a rosbag2 message (either byte order; trailing bytes, such as a later
/// distro's extra fields, are ignored).
pub fn decode<T: DeserializeOwned>(data: &[u8]) -> anyhow::Result<T> {
    anyhow::ensure!(
        data.len() >= 4,
        "a CDR message needs a 4-byte header, got {} bytes",
        data.len()
    );
    let body = &data[4..];
    let r = match data[1] {
        0x01 | 0x03 => cdr_encoding::from_bytes::<T, LittleEndian>(body),
        0x00 | 0x02 => cdr_encoding::from_bytes::<T, BigEndian>(body),
        k => anyhow::bail!("unknown CDR encapsulation kind 0x{:02x}{k:02x}", data[0]),
    };
    r.map(|(m, _)| m)
        .map_err(|e| anyhow::anyhow!("CDR decoding: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msg::{Header, LaserScan, RangeHumble, RangeJazzy};

    #[test]
    fn round_trip_and_layout() {
        let s = LaserScan {
            header: Header::new(12.5, "laser"),
            angle_min: -1.0,
            angle_increment: 0.5,
            ranges: vec![1.0, f32::INFINITY],
            ..LaserScan::default()
        };
        let bytes = encode(&s).unwrap();
        assert_eq!(&bytes[..4], &CDR_LE_HEADER);
        // stamp (8) + frame_id length (4) + "laser\0" (6) = 18, then pad to 4 for f32
        assert_eq!(&bytes[4..8], &12i32.to_le_bytes());
        assert_eq!(&bytes[12..16], &6u32.to_le_bytes());
        assert_eq!(&bytes[16..22], b"laser\0");
        assert_eq!(&bytes[24..28], &(-1.0f32).to_le_bytes());
        let back: LaserScan = decode(&bytes).unwrap();
        assert_eq!(back, s);
        // a Jazzy Range reads as the Humble fields
        let r = RangeJazzy {
            range: 2.5,
            variance: 0.1,
            ..RangeJazzy::default()
        };
        let h: RangeHumble = decode(&encode(&r).unwrap()).unwrap();
        assert_eq!(h.range, 2.5);
        assert!(decode::<LaserScan>(&[0, 1]).is_err());
    }
}
