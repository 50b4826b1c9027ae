//! `sensor_msgs/PointCloud2` -> the core's point cloud (`subt_core::perception::PointCloud`,
//! taken by `Onboard::on_cloud`).
//!
//! What is read: the fields named `x`, `y` and `z`, each `FLOAT32` with `count` 1, at any
//! offsets inside `point_step` (Ouster's 48-byte points, Velodyne's 22 or 32, a plain
//! `x y z` 12 or 16), `height` rows of `width` points `row_step` bytes apart, little- or
//! big-endian (`is_bigendian`). Every other field is ignored. Points with a NaN coordinate
//! (no return, as drivers write them whether or not `is_dense` says so) are skipped;
//! `(0, 0, 0)` (Ouster's no return) and infinite points are passed on and ignored by the
//! core. A message that does not fit its own layout (a missing or non-`FLOAT32` field, a
//! field beyond `point_step`, `row_step` below `width * point_step`, `data` shorter than
//! `height * row_step`) or has more points than `onboard.cloud_max_points` is rejected with
//! an error naming the field ([`CloudMsgError`]); nothing here panics on a sender's numbers.
//!
//! Frame: the cloud's axes are taken as the body's (FLU, REP-103: a lidar mounted level,
//! x forward, as an Ouster's `os_sensor` frame on a level mount), its origin at
//! `ros2.cloud_offset_m` in the body frame; `header.frame_id` is not looked up (no TF here).
//! The points go into one buffer of `onboard.cloud_max_points` made on the first cloud
//! ([`CloudDecoder`]); the core copies them into its own.

use crate::msg::{PointCloud2, PointField, POINT_FIELD_FLOAT32};

/// A `PointCloud2` that cannot be read; each names the field at fault.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CloudMsgError {
    /// No field of that name.
    #[error("PointCloud2.fields has no `{0}` field (x, y and z are needed)")]
    MissingField(&'static str),
    /// The field is not one `FLOAT32`.
    #[error(
        "PointCloud2.fields `{name}` has datatype {datatype} and count {count}: only FLOAT32 \
         (datatype 7) with count 1 is read"
    )]
    FieldType {
        /// `x`, `y` or `z`.
        name: &'static str,
        /// Its `datatype`.
        datatype: u8,
        /// Its `count`.
        count: u32,
    },
    /// The field's 4 bytes do not fit in a point.
    #[error("PointCloud2.fields `{name}` at offset {offset} does not fit in point_step {point_step} (4 bytes needed)")]
    FieldOutsidePoint {
        /// `x`, `y` or `z`.
        name: &'static str,
        /// Its `offset`.
        offset: u32,
        /// The message's `point_step`.
        point_step: u32,
    },
    /// Rows overlap.
    #[error("PointCloud2.row_step {row_step} is less than width {width} x point_step {point_step}")]
    RowStep {
        /// The message's `row_step`.
        row_step: u32,
        /// Its `width`.
        width: u32,
        /// Its `point_step`.
        point_step: u32,
    },
    /// `data` is too short for `height` rows.
    #[error("PointCloud2.data has {len} bytes, but height {height} x row_step {row_step} = {needed}")]
    DataLength {
        /// Bytes in `data`.
        len: usize,
        /// The message's `height`.
        height: u32,
        /// Its `row_step`.
        row_step: u32,
        /// `height * row_step`.
        needed: u64,
    },
    /// More points than the buffer holds.
    #[error("PointCloud2.width x height = {points} points, more than onboard.cloud_max_points = {max}")]
    TooManyPoints {
        /// `width * height`.
        points: u64,
        /// `onboard.cloud_max_points`.
        max: usize,
    },
}

/// Where `x`, `y` and `z` are in a point, checked against the message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CloudLayout {
    /// Byte offsets of `x`, `y`, `z` in a point.
    pub offsets: [usize; 3],
    /// Bytes per point.
    pub point_step: usize,
    /// Bytes per row.
    pub row_step: usize,
    /// Points per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Big-endian data.
    pub big_endian: bool,
}

fn field(fields: &[PointField], name: &'static str, point_step: u32) -> Result<usize, CloudMsgError> {
    let f = fields
        .iter()
        .find(|f| f.name == name)
        .ok_or(CloudMsgError::MissingField(name))?;
    if f.datatype != POINT_FIELD_FLOAT32 || f.count != 1 {
        return Err(CloudMsgError::FieldType {
            name,
            datatype: f.datatype,
            count: f.count,
        });
    }
    if u64::from(f.offset) + 4 > u64::from(point_step) {
        return Err(CloudMsgError::FieldOutsidePoint {
            name,
            offset: f.offset,
            point_step,
        });
    }
    Ok(f.offset as usize)
}

/// The layout of `msg`, or why it cannot be read (at most `max_points` points).
///
/// # Errors
/// [`CloudMsgError`], naming the field.
pub fn layout(msg: &PointCloud2, max_points: usize) -> Result<CloudLayout, CloudMsgError> {
    let offsets = [
        field(&msg.fields, "x", msg.point_step)?,
        field(&msg.fields, "y", msg.point_step)?,
        field(&msg.fields, "z", msg.point_step)?,
    ];
    let points = u64::from(msg.width) * u64::from(msg.height);
    if points > max_points as u64 {
        return Err(CloudMsgError::TooManyPoints {
            points,
            max: max_points,
        });
    }
    if u64::from(msg.row_step) < u64::from(msg.width) * u64::from(msg.point_step) {
        return Err(CloudMsgError::RowStep {
            row_step: msg.row_step,
            width: msg.width,
            point_step: msg.point_step,
        });
    }
    let needed = u64::from(msg.height) * u64::from(msg.row_step);
    if (msg.data.0.len() as u64) < needed {
        return Err(CloudMsgError::DataLength {
            len: msg.data.0.len(),
            height: msg.height,
            row_step: msg.row_step,
            needed,
        });
    }
    Ok(CloudLayout {
        offsets,
        point_step: msg.point_step as usize,
        row_step: msg.row_step as usize,
        width: msg.width as usize,
        height: msg.height as usize,
        big_endian: msg.is_bigendian,
    })
}

/// Points of the last decoded cloud.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Decoded {
    /// Points kept (`width * height` less the NaN ones).
    pub points: usize,
    /// Points skipped for a NaN coordinate.
    pub nan_points: usize,
}

/// The node's cloud buffer: `onboard.cloud_max_points` points, made on the first cloud
/// (none for a 2D-only flight), never grown after.
#[derive(Debug, Clone, Default)]
pub struct CloudDecoder {
    points_m: Vec<[f32; 3]>,
    max_points: usize,
}

impl CloudDecoder {
    /// A decoder for clouds of at most `max_points` points (`onboard.cloud_max_points`).
    pub fn new(max_points: usize) -> Self {
        CloudDecoder {
            points_m: Vec::new(),
            max_points,
        }
    }

    /// The points of the last cloud decoded (sensor frame, FLU axes) [m].
    pub fn points_m(&self) -> &[[f32; 3]] {
        &self.points_m
    }

    /// Reads `msg`'s points into the buffer (NaN points skipped).
    ///
    /// # Errors
    /// [`CloudMsgError`]; the buffer is then empty.
    pub fn decode(&mut self, msg: &PointCloud2) -> Result<Decoded, CloudMsgError> {
        self.points_m.clear();
        let l = layout(msg, self.max_points)?;
        if self.points_m.capacity() < self.max_points {
            self.points_m.reserve_exact(self.max_points);
        }
        let data = &msg.data.0;
        let read = |at: usize| {
            let b = [data[at], data[at + 1], data[at + 2], data[at + 3]];
            if l.big_endian {
                f32::from_be_bytes(b)
            } else {
                f32::from_le_bytes(b)
            }
        };
        let mut nan_points = 0;
        for row in 0..l.height {
            for col in 0..l.width {
                // in bounds: layout() checked height * row_step <= len, width * point_step
                // <= row_step and offset + 4 <= point_step
                let base = row * l.row_step + col * l.point_step;
                let p = l.offsets.map(|o| read(base + o));
                if p.iter().any(|c| c.is_nan()) {
                    nan_points += 1;
                } else {
                    self.points_m.push(p);
                }
            }
        }
        Ok(Decoded {
            points: self.points_m.len(),
            nan_points,
        })
    }
}
