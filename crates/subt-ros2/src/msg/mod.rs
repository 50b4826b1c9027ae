//! ROS 2 message types as serde structs in the field order of their `.msg` files, so that
//! RustDDS's CDR (XCDR1, plain) puts them on the wire as ROS 2 does, and [`RosType`]: the
//! package and name of each (`pkg/msg/Type`, on the wire `pkg::msg::dds_::Type_`).

pub mod cloud;
pub mod common;
pub mod diag;
pub mod sensor;
pub mod types;

pub use cloud::*;
pub use common::*;
pub use diag::*;
pub use sensor::*;
pub use types::RosType;
